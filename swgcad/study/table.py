"""The study's Parquet table, written so that an interruption never leaves it corrupt.

``<out>/results.parquet`` is the table: one row per design of the study.  While a study runs,
completed rows are appended as part files ``<out>/.parts/part-<time>-<n>.parquet``, each written
to a hidden temporary name and renamed into place, so a part is complete or absent.  At the end
(and when a run is interrupted) the table and the parts are consolidated into a new table that
replaces the old one by one atomic rename, and only then are the parts removed.  A run killed at
any moment therefore leaves the old table (whole) and whole parts; the next run reads both, and
a design found in either is done.  A key found twice (a part already consolidated before a kill)
keeps its newest row.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .._io import file_mode, write_atomic
from ..errors import ParameterError

__all__ = ["TABLE_NAME", "PARTS_DIR", "read_rows", "write_part", "consolidate", "rows_to_table"]

TABLE_NAME = "results.parquet"
PARTS_DIR = ".parts"


def rows_to_table(rows: Sequence[Mapping[str, Any]], metadata: Mapping[str, Any] | None = None):
    """A pyarrow Table of ``rows`` (columns: the union of their keys, sorted but for the first
    few; a missing value is null)."""
    import pyarrow as pa

    first = ["index", "key", "status", "error", "name"]
    names = sorted({k for r in rows for k in r} - set(first))
    cols = [c for c in first if any(c in r for r in rows)] + names
    data = {c: [r.get(c) for r in rows] for c in cols}
    table = pa.table({c: _array(c, v) for c, v in data.items()})
    if metadata is not None:
        table = table.replace_schema_metadata({"swgcad_study": json.dumps(metadata, sort_keys=True, default=str)})
    return table


def _array(name: str, values: list[Any]):
    import pyarrow as pa

    kinds = {type(v) for v in values if v is not None}
    if kinds == {int, float} or kinds == {float, int}:  # a whole-number float column stays float
        values = [None if v is None else float(v) for v in values]
    try:
        return pa.array(values)
    except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed types: keep them as text
        return pa.array([None if v is None else json.dumps(v) if not isinstance(v, str) else v for v in values])


def _atomic_parquet(table, path: Path) -> Path:
    """Write ``table`` to ``path`` through a hidden temporary file and one rename."""
    import pyarrow.parquet as pq

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        pq.write_table(table, tmp)
        os.chmod(tmp, file_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_part(out: Path, rows: Sequence[Mapping[str, Any]], seq: int) -> Path | None:
    """Append ``rows`` as one part file (atomic); None if there are none."""
    if not rows:
        return None
    name = f"part-{time.time_ns():020d}-{os.getpid()}-{seq:06d}.parquet"
    return _atomic_parquet(rows_to_table(rows), out / PARTS_DIR / name)


def _parts(out: Path) -> list[Path]:
    d = out / PARTS_DIR
    return sorted(d.glob("part-*.parquet")) if d.is_dir() else []


def _read(path: Path) -> list[dict[str, Any]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        return pq.read_table(path).to_pylist()
    except (OSError, pa.ArrowInvalid) as err:
        raise ParameterError("study table", str(path), f"a readable Parquet file ({' '.join(str(err).split())[:120]}); "
                             "remove it to recompute its rows") from err  # fmt: skip


def read_rows(out: Path) -> dict[str, dict[str, Any]]:
    """Every row in ``out``'s table and its parts, by key (the newest row of a key wins)."""
    rows: dict[str, dict[str, Any]] = {}
    sources = ([out / TABLE_NAME] if (out / TABLE_NAME).is_file() else []) + _parts(out)
    for src in sources:
        for r in _read(src):
            key = r.get("key")
            if not isinstance(key, str):
                raise ParameterError("study table", str(src), "a swgcad study table (a key column)")
            rows[key] = r
    return rows


def consolidate(out: Path, keys: Iterable[str], metadata: Mapping[str, Any]) -> tuple[Path, int]:
    """Write ``out/results.parquet`` with the rows of ``keys`` (in that order) found in the table
    and its parts, atomically, then remove the parts.  Returns (path, rows written)."""
    found = read_rows(out)
    parts = _parts(out)
    rows = [found[k] for k in keys if k in found]
    table = rows_to_table(rows, metadata)
    import pyarrow.parquet as pq

    path = write_atomic(out / TABLE_NAME, lambda tmp: pq.write_table(table, tmp))
    for p in parts:  # only after the new table is in place
        p.unlink(missing_ok=True)
    try:
        (out / PARTS_DIR).rmdir()
    except OSError:
        pass
    return path, len(rows)
