"""Speed targets of the reduced strength model (issue 14 §7; run by ``make bench``)."""

import time
from dataclasses import replace

import numpy as np
import pytest

from swgcad.optimize.search import DesignSpace, Objective, pareto_front
from swgcad.params import preset
from swgcad.strength.reduced import ReducedStrength, reduced_rated_torque

pytestmark = pytest.mark.benchmark


def test_bench_reduced_strength_evaluation(benchmark):
    """One reduced strength evaluation (features, k, the proxy load, rim and root closed forms) ≤ 2 ms."""
    d = preset("paper-optimized").with_(**{"fillets.fs_root": 0.4684})
    T = benchmark(reduced_rated_torque, d, "4340", 1.5, load="proxy")
    assert T > 0
    assert benchmark.stats.stats.median <= 2e-3


def test_bench_exact_criterion_in_the_loop(benchmark):
    """The optimizer's criterion as the loop calls it, ≤ 2 ms (issue 14): ReducedStrength() — the exact load sharing at 12 WG angles, the reduced
    root, the rim and the WG bearing's life — on the clearance grid the evaluation's backlash
    computed (721 positions, the default, not timed here: the backlash's).  Each round gets a fresh copy of
    the grid, so the nodes and the φ1 interpolant it derives are timed too."""
    from swgcad.analysis.backlash import flank_grid
    from swgcad.meshing.cs import cs_curve

    d = preset("paper-optimized").with_(**{"analysis.n_profile": 300, "analysis.n_phi": 541})
    grid = flank_grid(d, cs_curve(d), 721)
    crit = ReducedStrength()

    def fresh():  # a grid as flank_grid hands it over: the outline it measured on, nothing else derived
        g = replace(grid)
        g.__dict__["outline"] = grid.outline
        return (d,), {"grid": g}

    T = benchmark.pedantic(crit, setup=fresh, rounds=200, warmup_rounds=5)
    assert T == pytest.approx(crit(d, grid=grid), rel=1e-12) and T > 0
    assert benchmark.stats.stats.median <= 2e-3


def test_bench_three_objective_paper_design(benchmark):
    """The paper design's three-objective run (J, h_e, rated torque with the exact load sharing),
    a modest budget on 2 workers: ≤ 5 min."""
    ob = Objective(DesignSpace(preset("paper-optimized")), strength=ReducedStrength(load="exact"))
    t0 = time.perf_counter()
    front = benchmark.pedantic(pareto_front, args=(ob,), kwargs={"seed": 0, "pop_size": 16, "n_gen": 6, "workers": 2,
                               "objectives": ("backlash", "height", "torque")}, rounds=1, iterations=1)  # fmt: skip
    elapsed = time.perf_counter() - t0
    assert len(front.x) >= 1 and np.all(front.torque_Nm > 0)
    assert elapsed <= 300.0
