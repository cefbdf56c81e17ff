"""Writers for the numeric outputs: CSV point lists and JSON result files, all atomic.

(The CAD writers — STEP, STL, DXF — live with the kernel in ``swgcad/cad/``.)
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic

__all__ = ["write_csv", "write_json", "to_jsonable"]


def write_csv(path: str | Path, header: Sequence[str], columns: Sequence[Any], comments: Sequence[str] = ()) -> Path:
    """Write equal-length columns as CSV with a header row (floats with 12 significant digits,
    enough for 1e-9 mm at gear radii).  ``comments`` go first as ``# …`` lines."""
    cols = [np.asarray(c) for c in columns]
    n = {len(c) for c in cols}
    if len(n) != 1 or len(header) != len(cols):
        raise ValueError("write_csv: columns must have equal length and match the header")
    buf = io.StringIO()
    for c in comments:
        buf.write(f"# {c}\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in zip(*cols):
        w.writerow([_fmt(v) for v in row])
    return write_text_atomic(path, buf.getvalue())


def _fmt(v: Any) -> str:
    if isinstance(v, (float, np.floating)):
        return f"{float(v):.12g}"
    if isinstance(v, (np.integer, np.bool_)):
        return str(int(v))
    return str(v)


def to_jsonable(obj: Any) -> Any:
    """Convert numpy values, dataclasses and tuples to JSON types; NaN/inf become None."""
    if hasattr(obj, "__dataclass_fields__"):
        return {k: to_jsonable(getattr(obj, k)) for k in obj.__dataclass_fields__}
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def write_json(path: str | Path, data: Any) -> Path:
    return write_text_atomic(path, json.dumps(to_jsonable(data), indent=2, allow_nan=False) + "\n")
