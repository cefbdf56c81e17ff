"""Run a function in a forked child while this process goes on: the OCC kernel holds the GIL, so
threads do not overlap its work, and a forked child sees the shapes already built without
pickling them.  Where a fork is not safe (see :func:`can_fork`) or ``parallel`` is off, the
function runs in this process when its result is asked for.

Either way the result comes from :meth:`Forked.result`, and so does a failure, the same in both
modes: a swgcad error keeps its message (as a ``CadBuildError``), an ``OSError`` its errno and file
name, an interrupt stays a ``KeyboardInterrupt``, anything else is a ``CadBuildError`` naming it.
The child ignores SIGINT (the parent handles Ctrl-C and stops it) and dies at once on SIGTERM,
from its first instruction on (it is forked with both blocked until its handlers are set);
:meth:`Forked.cancel` stops it, then removes the temporary files it may have left next to its
``targets`` (``write_atomic`` names them ``.<name>.*``).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

from .errors import CadBuildError, SwgcadError

__all__ = ["Forked", "can_fork"]

_CANCEL_WAIT_S = 2.0


def can_fork() -> bool:
    """Whether a child may be forked here: on Linux, from a process with no other *Python* thread
    (a fork copies only the calling thread), and not switched off by ``SWGCAD_NO_FORK=1``.  The
    library forks only when a caller asks (``parallel=True``; the command line does): a GUI that
    embeds it may run native threads of its own that this test cannot see."""
    if os.environ.get("SWGCAD_NO_FORK", "") == "1" or not sys.platform.startswith("linux"):
        return False
    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1


_STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


def _child(conn, fn: Callable[..., Any], args: tuple, mask: Iterable[int]) -> None:
    # forked with SIGINT and SIGTERM blocked (Forked.__init__): until these two lines have run,
    # a signal waits instead of reaching the parent's Python handler, which would raise here and
    # print a traceback from the multiprocessing bootstrap
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent stops us
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # at once, even inside a kernel call
    signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a SIGTERM that waited kills us now
    try:
        conn.send(("ok", fn(*args)))
    except BaseException as err:  # noqa: BLE001 - everything goes back to the parent, as plain data
        if isinstance(err, OSError):
            conn.send(("os", err.errno, err.strerror or str(err), err.filename))
        elif isinstance(err, KeyboardInterrupt):
            conn.send(("interrupt",))
        else:
            conn.send(("error", isinstance(err, SwgcadError), str(err), type(err).__name__))
    finally:
        conn.close()


def _as_reported(err: BaseException) -> BaseException:
    """The exception :meth:`Forked.result` raises for ``err``, the same with or without a fork."""
    if isinstance(err, (OSError, KeyboardInterrupt, CadBuildError)):
        return err
    if isinstance(err, SwgcadError):
        return CadBuildError(str(err))
    return CadBuildError(f"the worker process failed ({type(err).__name__}: {err})")


def _raise(msg: tuple) -> None:
    if msg[0] == "os":
        raise OSError(msg[1], msg[2], msg[3])
    if msg[0] == "interrupt":
        raise KeyboardInterrupt
    raise CadBuildError(msg[2] if msg[1] else f"the worker process failed ({msg[3]}: {msg[2]})")


class Forked:
    """``fn(*args)`` in a forked child, or deferred to :meth:`result` in this process.

    ``targets`` : the files the call writes (for :meth:`cancel` to clean up after a stopped child).
    """

    def __init__(self, fn: Callable[..., Any], *args: Any, parallel: bool = False,
                 targets: Iterable[str | Path] = ()) -> None:  # fmt: skip
        self._fn, self._args = fn, args
        self.targets = [Path(t) for t in targets]
        self._proc = None
        self._done = False
        self._value: Any = None
        if parallel and can_fork():
            ctx = multiprocessing.get_context("fork")
            conn, child_conn = ctx.Pipe(duplex=False)
            mask = signal.pthread_sigmask(signal.SIG_BLOCK, _STOP_SIGNALS)  # the child unblocks them
            started = None
            try:
                proc = ctx.Process(target=_child, args=(child_conn, fn, args, mask), daemon=True)
                proc.start()
                started = proc
            except OSError:  # no fork today (EAGAIN, ENOMEM): run here instead
                conn.close()
            finally:
                child_conn.close()
            if started is not None:
                self._conn, self._proc = conn, started  # before a waiting signal can be handled
            try:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # a signal that waited is handled now
            except BaseException:
                # its handler raised (SIGTERM, Ctrl-C): the caller never gets this job, so stop the
                # child here, or it would go on writing and be killed at exit beside a temporary file
                self.cancel()
                raise

    @property
    def forked(self) -> bool:
        return self._proc is not None

    def result(self) -> Any:
        if self._done:
            return self._value
        if self._proc is None:
            self._done = True
            try:
                self._value = self._fn(*self._args)
            except BaseException as err:
                reported = _as_reported(err)
                if reported is err:
                    raise
                raise reported from err
            return self._value
        try:
            msg = self._conn.recv()
        except EOFError:
            msg = ("error", False, f"it stopped without a word (exit code {self._proc.exitcode})", "EOFError")
        self._proc.join()
        self._conn.close()
        self._done = True
        if msg[0] != "ok":
            _raise(msg)
        self._value = msg[1]
        return self._value

    def finished_result(self) -> Any | None:
        """The child's result if it has already sent it (without waiting), else None."""
        if self._proc is None or self._done:
            return self._value if self._done else None
        try:
            if self._conn.poll(0):
                return self.result()
        except BaseException:  # noqa: BLE001 - a failed child has nothing to record
            return None
        return None

    def cancel(self) -> None:
        """Stop the child if it still runs, then remove the temporary files of its targets."""
        if self._proc is None or self._done:
            return
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(_CANCEL_WAIT_S)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join()
        self._conn.close()
        self._done = True
        for t in self.targets:
            for tmp in t.parent.glob(f".{t.name}.*"):
                tmp.unlink(missing_ok=True)
