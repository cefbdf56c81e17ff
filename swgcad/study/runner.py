"""Run a study: each design an independent task on Dask distributed (or in this process).

:func:`run_study` reads the table already in the output folder, skips the designs it holds (by
key, :func:`~.spec.design_key`), sends the others to the cluster as tasks of
:func:`~.tasks.run_job`, and appends their rows as they complete (:mod:`.table`).  The cluster is
an embedded ``distributed.LocalCluster`` (one single-threaded worker process per core, no
dashboard, its logging silenced) unless ``scheduler`` names a running one
(``tcp://host:8786``), reached within ``timeout_s`` or refused with a ParameterError.  At most
``in_flight`` tasks are submitted at a time, so a study of 10⁶ designs does not hold 10⁶ futures.
``serial=True`` runs the same function in this process, in order (the reference the Dask run is
compared with: every task is seeded by its settings, so both give the same table).

The library prints nothing: ``progress(done, total)`` is called as rows complete.
"""

from __future__ import annotations

import logging
import os
import re
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import ParameterError
from ..params import check_path, real_number, whole_number
from .spec import Job, Study, load_study
from .table import TABLE_NAME, consolidate, read_rows, write_part
from .tasks import run_job

__all__ = ["StudyResult", "run_study", "connect", "SCHEDULER_RE"]

SCHEDULER_RE = re.compile(r"(tcp|tls)://[A-Za-z0-9.\-\[\]:]+:\d{1,5}")


@dataclass(frozen=True)
class StudyResult:
    """What a run did.

    path : the table; n : designs in the study; skipped : already in the table; ran : computed
    now; failed : rows with status "failed" in the table; elapsed_s : wall time of the run;
    workers : worker processes used (0: in this process); scheduler : the address, or
    "local" / "serial"; files : every file written
    """

    path: Path
    n: int
    skipped: int
    ran: int
    failed: int
    elapsed_s: float
    workers: int
    scheduler: str
    files: tuple[Path, ...] = ()


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def connect(scheduler: str | None, *, workers: int | None = None, timeout_s: float = 10.0):
    """(client, cluster, n_workers): a Dask client on ``scheduler`` or on a new LocalCluster
    (``workers`` processes, default one per core).  An address that does not answer within
    ``timeout_s`` is a ParameterError naming it."""
    from distributed import Client, LocalCluster

    if scheduler is None:
        n = _cores() if workers is None else workers
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR, local_directory=tempfile.gettempdir(),
                               worker_dashboard_address=None)  # fmt: skip
        try:
            client = Client(cluster, set_as_default=False)
        except BaseException:
            cluster.close()
            raise
        return client, cluster, n
    if not isinstance(scheduler, str) or not SCHEDULER_RE.fullmatch(scheduler):
        raise ParameterError("--scheduler", scheduler, "a Dask scheduler address tcp://host:port")
    try:
        client = Client(scheduler, timeout=timeout_s, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as err:
        raise ParameterError("--scheduler", scheduler, f"a Dask scheduler that answers within {timeout_s:g} s "
                             f"(none did: {type(err).__name__}); start one with `dask scheduler`") from None  # fmt: skip
    n = len(client.scheduler_info(n_workers=-1).get("workers", {}))
    if n == 0:  # tasks would wait for ever
        try:
            client.wait_for_workers(1, timeout=timeout_s)
        except (OSError, TimeoutError):
            client.close()
            raise ParameterError("--scheduler", scheduler, f"a scheduler with at least one worker (none joined within "
                                 f"{timeout_s:g} s); start one with `dask worker {scheduler}`") from None  # fmt: skip
        n = len(client.scheduler_info(n_workers=-1).get("workers", {}))
    return client, None, n


def _serial(jobs: Sequence[Job]) -> Iterator[dict[str, Any]]:
    for job in jobs:
        yield run_job(job)


def _distributed(client, jobs: Sequence[Job], in_flight: int) -> Iterator[dict[str, Any]]:
    """Rows as their tasks complete, at most ``in_flight`` submitted at once.  A task the cluster
    loses (a worker killed, a pickling error) becomes a failed row; the study goes on."""
    from distributed import as_completed

    todo = iter(jobs)
    pending: dict[Any, Job] = {}

    def submit() -> None:
        job = next(todo, None)
        if job is not None:
            fut = client.submit(run_job, job, key=f"swgcad-study-{job.key}", pure=False, retries=0)
            pending[fut] = job

    for _ in range(in_flight):
        submit()
    ac = as_completed(list(pending), loop=client.loop)
    try:
        for fut in ac:
            job = pending.pop(fut)
            try:
                row = fut.result()
            except Exception as err:  # the infrastructure failed this task: record it
                row = _lost(job, err)
            fut.release()
            yield row
            before = set(pending)
            submit()
            for new in set(pending) - before:
                ac.add(new)
    finally:  # interrupted, or done: nothing of ours stays queued on the cluster
        if pending:
            client.cancel(list(pending))


def _lost(job: Job, err: BaseException) -> dict[str, Any]:
    from .spec import SCHEMA

    return {"index": job.index, "key": job.key, "name": job.name, "schema": SCHEMA, "status": "failed",
            "error": f"cluster: {type(err).__name__}: {' '.join(str(err).split())}", **dict(job.labels)}  # fmt: skip


def run_study(study: Study | str | Path, out: str | Path, *, scheduler: str | None = None,
              workers: int | None = None, timeout_s: float = 10.0, serial: bool = False,
              retry_failed: bool = False, progress: Callable[[int, int], None] | None = None,
              flush_every: int | None = None, flush_s: float = 10.0, in_flight: int | None = None,
              client: Any = None) -> StudyResult:  # fmt: skip
    """Run ``study`` (a :class:`Study` or a study file) into the folder ``out`` (module docstring).

    Parameters
    ----------
    scheduler : None (an embedded LocalCluster) or ``tcp://host:port`` of a running scheduler
    workers : LocalCluster processes (default: the study's ``workers``, else one per core)
    timeout_s : how long to wait for ``scheduler`` to answer, s
    serial : compute in this process, in order, without Dask
    retry_failed : compute again the designs whose rows say "failed" (default: they are done)
    progress : ``progress(done, total)`` after each row (done counts the skipped ones)
    flush_every, flush_s : a part file is written every ``flush_every`` rows (default about 2 %
        of the study, 1 to 200) or ``flush_s`` seconds, whichever comes first
    in_flight : most tasks submitted at once (default 4 per worker, at least 16)
    client : a ``distributed.Client`` to use (kept open: several studies can share a cluster);
        ``scheduler`` and ``workers`` are then not used
    """
    t0 = time.perf_counter()
    if not isinstance(study, Study):
        study = load_study(study)
    out = check_path(out, "--out")
    timeout_s = real_number(timeout_s, "--timeout-s", 0.1, 3600.0)
    if workers is not None:
        workers = whole_number(workers, "--workers", 1, 1024)
    if flush_every is not None:
        flush_every = whole_number(flush_every, "flush_every", 1, 10_000_000)
    if in_flight is not None:
        in_flight = whole_number(in_flight, "in_flight", 1, 1_000_000)
    flush_s = real_number(flush_s, "flush_s", 0.0, 1e6, lo_open=True)
    if progress is not None and not callable(progress):
        raise ParameterError("progress", progress, "None or a callable progress(done, total)")
    if serial and scheduler is not None:
        raise ParameterError("--scheduler", scheduler, "no scheduler with --serial (it runs in this process)")
    jobs = study.jobs()
    done = read_rows(out)
    if retry_failed:
        done = {k: r for k, r in done.items() if r.get("status") == "ok"}
    keys = {j.key for j in jobs}
    todo = [j for j in jobs if j.key not in done]
    skipped = len(jobs) - len(todo)
    total = len(jobs)
    every = flush_every if flush_every is not None else min(200, max(1, total // 50))
    meta = study.settings()
    own = client is None
    cluster = None
    n_workers = 0
    label = "serial" if serial else "none (nothing to compute)"
    files: list[Path] = []
    try:
        if todo and not serial and client is None:
            client, cluster, n_workers = connect(scheduler, workers=workers or study.workers, timeout_s=timeout_s)
            label = scheduler or "local"
        elif todo and not serial:
            n_workers = len(client.scheduler_info(n_workers=-1).get("workers", {}))
            label = str(client.scheduler.address)
        meta["run"] = {"scheduler": label, "workers": n_workers}
        if progress is not None:
            progress(skipped, total)
        buffer: list[dict[str, Any]] = []
        seq = 0
        last = time.monotonic()
        if not todo:
            rows: Iterator[dict[str, Any]] = iter(())
        elif serial:
            rows = _serial(todo)
        else:
            rows = _distributed(client, todo, in_flight or max(16, 4 * max(n_workers, 1)))
        count = skipped
        try:
            for row in rows:
                buffer.append(row)
                count += 1
                if progress is not None:
                    progress(count, total)
                if len(buffer) >= every or time.monotonic() - last >= flush_s:
                    write_part(out, buffer, seq)
                    seq += 1
                    buffer, last = [], time.monotonic()
        finally:  # an interruption keeps every completed row
            close = getattr(rows, "close", None)
            if close is not None:  # cancel the queued tasks now, while the client is open
                close()
            write_part(out, buffer, seq)
            files.append(consolidate(out, [j.key for j in jobs], meta)[0])
    finally:
        if own and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    table = read_rows(out)
    failed = sum(1 for k in keys if table.get(k, {}).get("status") == "failed")
    return StudyResult(out / TABLE_NAME, total, skipped, len(todo), failed, time.perf_counter() - t0, n_workers,
                       label, tuple(files))  # fmt: skip
