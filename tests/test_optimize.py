import math

import numpy as np
import pytest

from swgcad.analysis.summary import analyze
from swgcad.cli import main
from swgcad.optimize.search import PENALTY, DesignSpace, Objective, optimize, random_search
from swgcad.params import ParameterError, load_design, preset


@pytest.fixture(scope="module")
def objective():
    return Objective(DesignSpace(preset("paper-initial")))


def test_space_round_trip(objective):
    sp = objective.space
    x = sp.x0()
    np.testing.assert_array_equal(x, [0.65, 1.0, 1.4, 1.8, 0.14, 11.0])
    assert sp.design(x) == preset("paper-initial")
    frozen = DesignSpace(preset("paper-initial"), bounds={"addendum": (0.55, 0.7), "rho_convex": (1.2, 1.6)})
    d = frozen.design(np.array([0.6, 1.5]))
    assert (d.tooth.addendum, d.tooth.rho_convex, d.tooth.rho_concave) == (0.6, 1.5, 1.8)
    with pytest.raises(ParameterError, match="optimize variable"):
        DesignSpace(preset("paper-initial"), bounds={"module": (0.1, 1)})
    with pytest.raises(ParameterError, match="weights"):
        Objective(sp, weights=(-1, 0.5))


def test_invalid_candidates_are_penalised_never_nan(objective):
    # a convex arc too small to reach the tip (SPEC §3) and a deflection the tooth cannot mesh with
    bad = objective.space.x0().copy()
    bad[2] = 0.2  # rho_convex
    e = objective.evaluate(bad)
    assert e.F == PENALTY and not e.feasible and "rho_convex" in e.reason
    assert math.isfinite(objective(bad))
    e0 = objective.evaluate(objective.space.x0())
    assert e0.feasible and e0.F == pytest.approx(0.0, abs=1e-9)  # g2 = 0 and h_e = h_ref


@pytest.mark.slow
def test_same_seed_same_result(objective):
    a = optimize(objective, seed=3, maxiter=3, popsize=4)
    b = optimize(objective, seed=3, maxiter=3, popsize=4)
    assert np.array_equal(a.x, b.x) and a.evaluation.F == b.evaluation.F  # bitwise, one worker
    c = optimize(objective, seed=3, maxiter=3, popsize=4, workers=2)
    np.testing.assert_allclose(c.x, a.x, rtol=1e-9)
    assert c.evaluation.F == pytest.approx(a.evaluation.F, abs=1e-12)
    d = optimize(objective, seed=4, maxiter=3, popsize=4)
    assert not np.array_equal(d.x, a.x)


@pytest.mark.slow
def test_optimum_beats_the_initial_design_and_1000_random_candidates(objective):
    res = optimize(objective, seed=0)
    e0 = objective.evaluate(objective.space.x0())
    rs = random_search(objective, 1000, seed=11)
    best_random, n_feasible = rs.evaluation, rs.n_feasible
    assert n_feasible > 100
    assert res.evaluation.feasible
    assert res.evaluation.F <= e0.F
    assert res.evaluation.F <= best_random.F
    # and the returned design passes the full-resolution analysis without interference
    a = analyze(res.design)
    s = a.summary()
    assert s["interference"] is None and a.trajectory.clear
    assert s["effective_height_mm"] > 0.455


def test_cli_optimize_writes_a_loadable_design(tmp_path, capsys):
    assert main(["optimize", "--preset", "paper-initial", "--maxiter", "2", "--popsize", "3", "--seed", "1",
                 "--out", str(tmp_path)]) == 0  # fmt: skip
    out = capsys.readouterr().out
    assert "addendum" in out and "h_e (mm)" in out and "evaluations" in out
    d = load_design(tmp_path / "paper-initial-opt.toml")
    assert d.name == "paper-initial-opt"
    for f in ("optimize.md", "optimize.json", "convergence.csv", "convergence.png"):
        assert (tmp_path / f).stat().st_size > 100


def test_cli_optimize_bad_weights(capsys):
    with pytest.raises(SystemExit) as e:
        main(["optimize", "--preset", "paper-initial", "--weights", "0.7"])
    assert e.value.code == 2
    assert "two numbers" in capsys.readouterr().err


def test_the_g2_objective_checks_interference_against_the_filleted_cs():
    """J is g2, the bare envelope's; the interference constraint reads the CS the design has. A
    CS root fillet of 0.1·m with no allowance cuts into the FS tip's path (j_min −0.43 µm against
    the filleted CS, −0.0009 µm against the bare envelope): infeasible, as the analysis says."""
    from swgcad.analysis.backlash import backlash
    from swgcad.meshing.cs import cs_curve

    base = preset("paper-optimized").with_(**{"fillets.cs_root": 0.1})
    ob = Objective(DesignSpace(base))
    assert ob.resolved_metric == "g2"
    e = ob.evaluate(ob.space.x0())
    assert not e.feasible and "interference" in e.reason
    d = base.with_(**{"analysis.n_profile": 300, "analysis.n_phi": 541})
    assert backlash(d, cs=cs_curve(d), n_psi=90, n_grid=121, detail=False).j_min < -1e-4
    plain = Objective(DesignSpace(preset("paper-optimized"))).evaluate(ob.space.x0())
    assert plain.feasible
