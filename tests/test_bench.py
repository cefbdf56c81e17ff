"""Speed targets (run by ``make bench``; not part of ``make test``)."""

import pytest

from swgcad.conjugate import solve
from swgcad.params import preset

pytestmark = pytest.mark.benchmark


@pytest.mark.parametrize("name", ["paper-initial", "paper-optimized"])
def test_bench_conjugate_solve(benchmark, name):
    """Issue 3: full conjugate solve, ≥ 1000 profile points, ≤ 20 ms median on one core."""
    d = preset(name)
    cs = benchmark(solve, d)
    assert cs.settings["n_profile"] >= 1000
    assert benchmark.stats.stats.median <= 0.020


def test_bench_conjugate_solve_elliptical(benchmark):
    d = preset("paper-initial").with_(**{"wave_generator.shape": "elliptical"})
    benchmark(solve, d)


@pytest.mark.parametrize("name", ["paper-initial", "paper-optimized"])
def test_bench_backlash_360(benchmark, name):
    """Issue 4: backlash distribution over 360 WG angles for one design ≤ 100 ms (CS given)."""
    from swgcad.backlash import backlash
    from swgcad.cs import cs_curve

    d = preset(name)
    cs = cs_curve(d)
    b = benchmark(backlash, d, cs=cs, n_psi=360)
    assert len(b.psi) == 360
    assert benchmark.stats.stats.median <= 0.100


def test_bench_backlash_360_with_cs(benchmark):
    """The same including the conjugate solve of the CS it is measured against."""
    from swgcad.backlash import backlash

    benchmark(backlash, preset("paper-initial"), n_psi=360)


def test_bench_objective_evaluation(benchmark):
    """Issue 5: one objective evaluation well under 20 ms (paper case, envelope / g2)."""
    from swgcad.optimize import DesignSpace, Objective

    sp = DesignSpace(preset("paper-initial"))
    ob = Objective(sp)
    x = sp.x0()
    e = benchmark(ob.evaluate, x)
    assert e.feasible
    assert benchmark.stats.stats.median <= 0.015


def test_bench_paper_optimization_two_workers(benchmark):
    """Issue 5: the paper-case optimization, default budget, two workers, ≤ 60 s wall."""
    from swgcad.optimize import DesignSpace, Objective, optimize

    ob = Objective(DesignSpace(preset("paper-initial")))
    res = benchmark.pedantic(optimize, args=(ob,), kwargs={"seed": 0, "workers": 2}, rounds=1, iterations=1)
    benchmark.extra_info["evaluations"] = res.n_evaluations
    benchmark.extra_info["evaluations_per_s"] = res.evaluations_per_s
    assert res.elapsed_s <= 60
