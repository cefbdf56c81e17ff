"""Run a function in a forked child while this process goes on: the OCC kernel holds the GIL, so
threads do not overlap its work, and a forked child sees the shapes already built without
pickling them.  Where a fork is not safe (see :func:`can_fork`) or ``parallel`` is off, the call
runs at once, in this process.

The child's result comes back through a pipe (it must pickle: numbers, strings, small dicts); an
exception in the child is raised again in the parent as a ``CadBuildError`` with its message.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
from collections.abc import Callable
from typing import Any

from .errors import CadBuildError, SwgcadError

__all__ = ["Forked", "can_fork"]


def can_fork() -> bool:
    """Whether a child may be forked here: on Linux, from a process with no other Python thread
    (a fork copies only the calling thread), and not switched off by ``SWGCAD_NO_FORK=1``.  The
    library forks only when a caller asks (``parallel=True``; the command line does): a GUI that
    embeds it may run threads of its own that Python does not see."""
    if os.environ.get("SWGCAD_NO_FORK", "") == "1" or not sys.platform.startswith("linux"):
        return False
    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1


def _child(conn, fn: Callable[..., Any], args: tuple) -> None:
    try:
        conn.send(("ok", fn(*args)))
    except BaseException as err:  # noqa: BLE001 - everything goes back to the parent, as text
        conn.send(("error", isinstance(err, CadBuildError), str(err) if isinstance(err, SwgcadError)
                   else f"{type(err).__name__}: {err}"))  # fmt: skip
    finally:
        conn.close()


class Forked:
    """``fn(*args)`` in a forked child (or at once, serially); :meth:`result` waits for it."""

    def __init__(self, fn: Callable[..., Any], *args: Any, parallel: bool = False) -> None:
        self._proc = None
        self._done = False
        self._value: Any = None
        if parallel and can_fork():
            ctx = multiprocessing.get_context("fork")
            self._conn, child_conn = ctx.Pipe(duplex=False)
            self._proc = ctx.Process(target=_child, args=(child_conn, fn, args), daemon=True)
            self._proc.start()
            child_conn.close()
        else:
            self._value, self._done = fn(*args), True

    @property
    def forked(self) -> bool:
        return self._proc is not None

    def result(self) -> Any:
        if not self._done:
            assert self._proc is not None
            try:
                msg = self._conn.recv()
            except EOFError:
                msg = ("error", False, f"it stopped without a word (exit code {self._proc.exitcode})")
            self._proc.join()
            self._conn.close()
            self._done = True
            if msg[0] != "ok":
                raise CadBuildError(msg[2] if msg[1] else f"the worker process failed ({msg[2]})")
            self._value = msg[1]
        return self._value

    def cancel(self) -> None:
        """Stop the child if it still runs (on an error or an interrupt in the parent)."""
        if self._proc is not None and not self._done:
            if self._proc.is_alive():
                self._proc.terminate()
            self._proc.join()
            self._conn.close()
            self._done = True
