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
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import write_text_atomic

if TYPE_CHECKING:  # pragma: no cover
    from ..meshing.conjugate import CircularSpline

__all__ = ["write_csv", "write_cs_flank_csv", "CS_FLANK_COLUMNS", "write_json", "to_jsonable"]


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


CS_FLANK_COLUMNS = ("x_mm", "y_mm", "nx", "ny", "branch", "s_mm", "phi1_deg")
"""Columns of ``cs_flank.csv``, whichever command writes it (:func:`write_cs_flank_csv`)."""


def write_cs_flank_csv(path: str | Path, cs: CircularSpline, extra_comments: Sequence[str] = ()) -> Path:
    """``cs_flank.csv``: the right flank of the circular spline as it is built (``cs.flank``), in S2,
    ordered by radius from the tip circle, with the columns :data:`CS_FLANK_COLUMNS`.

    x_mm, y_mm : the flank point, mm; nx, ny : its unit normal (from FS material into the CS);
    branch : the conjugate branch of the point, 0 for a point of an A/B/C/D corner trajectory (or
    the point that closes the flank on the tip circle); s_mm, phi1_deg : the flank parameter s of
    the FS point (mm) and its conjugate angle φ1* (deg) for a conjugate point, ``nan`` for the others.
    The comment lines give ``cs.settings`` and then ``extra_comments``.
    """
    flank = np.asarray(cs.flank, dtype=float)
    s_mm = np.full(len(flank), math.nan)
    phi1_deg = np.full(len(flank), math.nan)
    v = np.asarray(cs.valid, dtype=bool)
    # the conjugate points of the flank are copies of valid points of the solve: match them exactly
    where = {(float(x), float(y)): i for i, (x, y) in zip(np.nonzero(v)[0], np.asarray(cs.points)[v])}
    for k, (x, y) in enumerate(flank):
        i = where.get((float(x), float(y)))
        if i is not None:
            s_mm[k], phi1_deg[k] = cs.s[i], math.degrees(cs.phi1[i])
    comments = ["swgcad circular_spline right flank in S2, ordered by radius; branch 0 = a corner-trajectory point "
                "(s_mm, phi1_deg nan)", *(f"{k}={val}" for k, val in cs.settings.items()), *extra_comments]  # fmt: skip
    columns = [flank[:, 0], flank[:, 1], cs.flank_normals[:, 0], cs.flank_normals[:, 1], cs.flank_branch, s_mm,
               phi1_deg]  # fmt: skip
    return write_csv(path, CS_FLANK_COLUMNS, columns, comments)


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
