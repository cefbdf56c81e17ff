"""Speed of design studies (issue 16; run by ``make bench``, not by ``make test``).

Throughput on 2 local worker processes against 1 (the clusters started and warmed up before the
clock runs), the cost of one design, and the scheduler's overhead per task: the wall time of a
1-worker run less the sum of its tasks' own times, per task, and the round trip of a no-op task.
"""

from __future__ import annotations

import logging
import os
import time

import pyarrow.parquet as pq
import pytest

from swgcad.study import run_study, study_from_dict

pytestmark = pytest.mark.benchmark

N = 8


def _study(name: str, n: int = N):
    """n designs of the meshing summary (n_psi 90) and the zones: about 0.8 s each here."""
    return study_from_dict({"name": name, "base": "paper-optimized", "compute": ["zones", "summary"],
                            "vary": {"method": "grid", "fields": {
                                "wave_generator.deflection_coeff": {"start": 0.97, "stop": 1.03, "num": n}}}})  # fmt: skip


def _cluster(n: int):
    from distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)  # fmt: skip
    return cluster, Client(cluster, set_as_default=False)


def _timed(client, out, tag: str) -> tuple[float, list[dict]]:
    t0 = time.perf_counter()
    res = run_study(_study(f"bench-{tag}"), out / tag, client=client)
    wall = time.perf_counter() - t0
    rows = pq.read_table(res.path).to_pylist()
    assert res.ran == N and all(r["status"] == "ok" for r in rows)
    return wall, rows


ROUNDS = 3


def test_bench_two_workers_vs_one(benchmark, tmp_path):
    """Issue 16: throughput with 2 local workers ≥ 1.6× one worker (2-core machine).  Both clusters
    are started and warmed up first, then the two are timed in turn, ``ROUNDS`` times, and the best
    time of each is compared (the machine is shared: the best is the least disturbed)."""
    assert len(os.sched_getaffinity(0)) >= 2, "needs 2 cores"
    c1, cl1 = _cluster(1)
    c2, cl2 = _cluster(2)
    try:
        for tag, cl in (("one", cl1), ("two", cl2)):
            run_study(_study(f"warm-{tag}", 2), tmp_path / f"warm-{tag}", client=cl)  # imports on every worker
        t1s, t2s, rows1 = [], [], []
        for r in range(ROUNDS):
            t, rows = _timed(cl1, tmp_path / f"r{r}", "one")
            t1s.append(t)
            rows1 += rows
            t2s.append(_timed(cl2, tmp_path / f"r{r}", "two")[0])
        benchmark.pedantic(lambda: None, rounds=1)  # the numbers are in extra_info
        # the scheduler's round trip of a no-op task, 500 of them on one worker
        t0 = time.perf_counter()
        cl1.gather(cl1.map(abs, range(500), pure=False))
        noop_ms = (time.perf_counter() - t0) / 500 * 1e3
    finally:
        for c in (cl1, cl2, c1, c2):
            c.close()
    t1, t2 = min(t1s), min(t2s)
    n_rows = len(rows1)
    cost = sum(r["run.elapsed_s"] for r in rows1) / n_rows
    cpu = sum(r["run.cpu_s"] for r in rows1) / n_rows  # below cost when other processes share the cores
    overhead_ms = (sum(t1s) - sum(r["run.elapsed_s"] for r in rows1)) / n_rows * 1e3
    load = os.getloadavg()[0]
    speedup = t1 / t2
    benchmark.extra_info.update({"designs": N, "rounds": ROUNDS, "one_worker_s": t1s, "two_workers_s": t2s,
                                 "speedup_best": speedup, "cost_per_design_s": cost, "cpu_per_design_s": cpu,
                                 "load_average_1min": load, "overhead_per_task_ms": overhead_ms,
                                 "noop_round_trip_ms": noop_ms,
                                 "estimate_1e6_designs_2_workers_h": 1e6 * (cost + overhead_ms / 1e3) / 2 / 3600})  # fmt: skip
    print(f"\n{N} designs, best of {ROUNDS}: 1 worker {t1:.2f} s {[round(t, 2) for t in t1s]}, 2 workers {t2:.2f} s "
          f"{[round(t, 2) for t in t2s]}, speed-up {speedup:.2f}; cost per design {cost:.3f} s ({cpu:.3f} s CPU); "
          f"overhead {overhead_ms:.1f} ms/task (study), no-op round trip {noop_ms:.2f} ms; load average {load:.2f}")  # fmt: skip
    assert speedup >= 1.6


def test_bench_serial_cost_per_design(benchmark, tmp_path):
    """The cost of one design (zones + summary at n_psi 90) in this process, no Dask."""
    count = iter(range(100))
    res = benchmark.pedantic(lambda: run_study(_study(f"serial-{next(count)}", 4), tmp_path / str(time.monotonic_ns()),
                                               serial=True), rounds=2)  # fmt: skip
    assert res.ran == 4
    assert benchmark.stats.stats.median / 4 < 5.0
