"""Atomic file writing: an output file is either complete or absent, never half-written.

Every writer of swgcad goes through :func:`write_atomic`: a temporary file beside the target
(removed on any failure, a signal included), its mode set from the umask as any other tool's
would be (``mkstemp`` alone gives 0600), then ``os.replace``.

While an :class:`OutputRun` is active (the CLI opens one per command), each file written is
recorded, and at the end of the run a manifest, :data:`MANIFEST_NAME`, in each folder written to
lists them.  The next run into that folder removes the files an earlier run of the same command,
or of another design, listed and this run did not write again, so a folder never mixes two
designs' outputs.  Nothing that no manifest lists is ever touched.
"""

from __future__ import annotations

import contextvars
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import ParameterError

__all__ = ["write_text_atomic", "write_atomic", "file_mode", "OutputRun", "current_run", "MANIFEST_NAME"]

MANIFEST_NAME = "swgcad-manifest.json"
_RUN: contextvars.ContextVar[OutputRun | None] = contextvars.ContextVar("swgcad_output_run", default=None)


def current_run() -> OutputRun | None:
    """The :class:`OutputRun` files are being recorded in, if any."""
    return _RUN.get()


def _umask() -> int:
    """The process umask, read without changing it where the OS allows (Linux /proc)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)  # elsewhere: set and restore at once
    os.umask(mask)
    return mask


def file_mode() -> int:
    """The mode a new file gets from ``open()``: 0o666 less the umask."""
    return 0o666 & ~_umask()


def _target(path: str | Path) -> Path:
    text = os.fspath(path)
    if not isinstance(text, str) or not text or "\0" in text:
        raise ParameterError("output file", text, "a non-empty path without NUL characters")
    return Path(text)


def write_atomic(path: str | Path, writer: Callable[[Path], object]) -> Path:
    """Call ``writer(tmp_path)`` then move the file into place; remove it on any failure."""
    p = _target(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    tmp_path: Path | None = None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=p.suffix, dir=p.parent)
        tmp_path = Path(tmp)
        mode = file_mode()
        try:
            os.fchmod(fd, mode)
        finally:
            os.close(fd)
        writer(tmp_path)
        os.chmod(tmp_path, mode)  # a writer may have replaced the file
        os.replace(tmp_path, p)
    except BaseException:  # SIGINT and SIGTERM (raised by the CLI's handler) included
        if tmp_path is not None:
            tmp_path.unlink(missing_ok=True)
        raise
    run = _RUN.get()
    if run is not None:
        run.add(p)
    return p


def write_text_atomic(path: str | Path, text: str) -> Path:
    return write_atomic(path, lambda t: t.write_text(text, encoding="utf-8"))


class OutputRun:
    """The files one command writes; a context manager that keeps each folder's manifest.

    Parameters
    ----------
    command : the command name (``design``, ``profile`` …): a rerun of it replaces its files
    design : the design name; may be set later (``run.design = …``).  A folder holds the outputs
        of one design: entries of another design are removed as well.
    """

    def __init__(self, command: str, design: str | None = None) -> None:
        self.command = command
        self.design = design
        self.written: dict[Path, set[str]] = {}
        self.removed: list[Path] = []
        self._token: contextvars.Token | None = None

    def add(self, path: Path) -> None:
        p = Path(os.path.abspath(path))
        if p.name != MANIFEST_NAME:
            self.written.setdefault(p.parent, set()).add(p.name)

    def __enter__(self) -> OutputRun:
        self._token = _RUN.set(self)
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._token is not None:
            _RUN.reset(self._token)
            self._token = None
        for folder, names in self.written.items():
            try:
                self._update(folder, names, ok=exc_type is None)
            except OSError:
                if exc_type is None:
                    raise

    # ------------------------------------------------------------------ manifest
    def _update(self, folder: Path, names: set[str], *, ok: bool) -> None:
        runs = _read_manifest(folder)
        mine = runs.pop(self.command, {"design": self.design, "files": []})
        if not ok:  # keep track of what was written; remove nothing
            runs[self.command] = {"design": self.design, "files": sorted(set(mine["files"]) | names)}
            _write_manifest(folder, runs)
            return
        stale = set(mine["files"])
        for cmd in [c for c, rec in runs.items() if rec.get("design") != self.design]:
            stale |= set(runs.pop(cmd)["files"])
        still_listed = set().union(*(rec["files"] for rec in runs.values())) if runs else set()
        for name in sorted(stale - names - still_listed):
            p = folder / name
            if p.is_symlink() or not p.is_file():
                continue
            p.unlink()
            self.removed.append(p)
        runs[self.command] = {"design": self.design, "files": sorted(names)}
        _write_manifest(folder, runs)


def _safe_name(name: Any) -> bool:
    """A manifest entry names a plain file directly in the folder: nothing else is ever removed."""
    return (
        isinstance(name, str)
        and bool(name)
        and name not in (".", "..", MANIFEST_NAME)
        and "/" not in name
        and "\\" not in name
        and "\0" not in name
        and not name.startswith(".")
    )


def _read_manifest(folder: Path) -> dict[str, dict[str, Any]]:
    """The runs listed in ``folder``'s manifest; an unreadable or foreign file counts as none."""
    try:
        with open(folder / MANIFEST_NAME, "rb") as f:
            data = json.loads(f.read(10_000_000).decode("utf-8"))
    except (OSError, ValueError, RecursionError):
        return {}
    if not isinstance(data, dict) or data.get("swgcad_manifest") != 1 or not isinstance(data.get("runs"), dict):
        return {}
    runs = {}
    for cmd, rec in data["runs"].items():
        if isinstance(rec, dict) and isinstance(rec.get("files"), list):
            runs[str(cmd)] = {"design": rec.get("design"), "files": [n for n in rec["files"] if _safe_name(n)]}
    return runs


def _write_manifest(folder: Path, runs: dict[str, dict[str, Any]]) -> None:
    data = {"swgcad_manifest": 1, "note": "files written by swgcad runs; a rerun replaces them", "runs": runs}
    token = _RUN.set(None)
    try:
        write_text_atomic(folder / MANIFEST_NAME, json.dumps(data, indent=1, sort_keys=True) + "\n")
    finally:
        _RUN.reset(token)
