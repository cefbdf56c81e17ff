"""The strength objective of the optimizer (issue 14 §7): Objective(strength=…) and the
three-objective Pareto front (J, −h_e, −T_rated); tiny budgets."""

from __future__ import annotations

import numpy as np
import pytest

from swgcad.errors import ParameterError
from swgcad.optimize.search import DesignSpace, Objective, pareto_front
from swgcad.params import preset
from swgcad.strength.reduced import ReducedStrength

BASE = preset("paper-optimized")
CRIT = ReducedStrength(load="proxy", bearing="none")  # µs per design: the tests exercise the plumbing


@pytest.fixture(scope="module")
def objective():
    return Objective(DesignSpace(BASE), strength=CRIT)


def test_the_torque_is_the_criterion_value_and_the_default_is_unchanged(objective):
    x = objective.space.x0()
    e = objective.evaluate(x)
    assert e.feasible and e.torque_Nm == pytest.approx(CRIT(objective.space.design(x)
                                                            .with_(**{"analysis.n_profile": 300, "analysis.n_phi": 541})))  # fmt: skip
    plain = Objective(DesignSpace(BASE)).evaluate(x)
    assert np.isnan(plain.torque_Nm) and plain.F == e.F  # weight_torque = 0: the weighted sum is untouched
    w = Objective(DesignSpace(BASE), strength=CRIT, weight_torque=0.5, torque_ref_Nm=2 * e.torque_Nm).evaluate(x)
    assert w.F == pytest.approx(e.F + 0.25)


def test_refusals(objective):
    with pytest.raises(ParameterError, match="strength"):
        Objective(DesignSpace(BASE), strength="torque")
    with pytest.raises(ParameterError, match="objectives"):
        pareto_front(Objective(DesignSpace(BASE)), objectives=("backlash", "height", "torque"))
    with pytest.raises(ParameterError, match="objectives"):
        pareto_front(objective, objectives=("backlash", "mass"))
    with pytest.raises(ParameterError, match="algorithm"):
        pareto_front(objective, objectives=("backlash", "torque"), algorithm="moead")


def test_the_criterion_reads_the_one_clearance_grid_the_backlash_reads(objective, monkeypatch):
    """One flank_grid per evaluation, on strength_grid positions, for this design and its CS,
    handed to the criterion (which would otherwise compute its own); without a criterion the
    backlash keeps its 121 positions."""
    import importlib

    bl = importlib.import_module("swgcad.analysis.backlash")  # the package's name is the function
    made, seen = [], []
    real = bl.flank_grid
    monkeypatch.setattr(bl, "flank_grid", lambda *a, **k: made.append(real(*a, **k)) or made[-1])

    def criterion(design, grid=None):
        seen.append((design, grid))
        return 42.0

    x = objective.space.x0()
    for n in (241, 97):
        made.clear(), seen.clear()
        e = Objective(DesignSpace(BASE), strength=criterion, strength_grid=n).evaluate(x)
        assert e.torque_Nm == 42.0
        assert len(made) == 1 and len(seen) == 1 and seen[0][1] is made[0]
        d, g = seen[0]
        assert g.n_grid == n and g.design is d
        assert g.checked(d, g.cs, n) is g  # the design and CS the criterion is asked about
    made.clear()
    Objective(DesignSpace(BASE)).evaluate(x)
    assert [g.n_grid for g in made] == [121]


def test_a_criterion_without_the_grid_keyword_is_called_without_one(monkeypatch):
    """A plain design -> torque criterion is called as criterion(design); the backlash keeps its
    121 positions for it.  Bad strength_grid values are refused."""
    import importlib

    bl = importlib.import_module("swgcad.analysis.backlash")
    made = []
    real = bl.flank_grid
    monkeypatch.setattr(bl, "flank_grid", lambda *a, **k: made.append(real(*a, **k)) or made[-1])
    seen = []
    e = Objective(DesignSpace(BASE), strength=lambda design: seen.append(design) or 7.0).evaluate(
        DesignSpace(BASE).x0()
    )
    assert e.torque_Nm == 7.0 and len(seen) == 1
    assert [g.n_grid for g in made] == [121]
    with pytest.raises(ParameterError, match="strength"):
        Objective(DesignSpace(BASE), strength=3.0)
    for bad in (20, 0, 2.5, float("nan"), True):
        with pytest.raises(ParameterError, match="strength_grid"):
            Objective(DesignSpace(BASE), strength=CRIT, strength_grid=bad)


@pytest.mark.parametrize("fillets", [{}, {"fillets.cs_tip": 0.1, "fillets.cs_root": 0.1}], ids=["bare", "cs-fillets"])
def test_the_loop_rates_against_the_designs_own_cs_as_the_criterion_alone_does(fillets):
    """metric g2 measures J against the bare envelope; the criterion still rates the drive
    against the design's own CS (here its CS fillets), the number it gives called alone (before
    the fix the loop's was 2.5 % lower with these fillets)."""
    from swgcad.analysis.backlash import flank_grid
    from swgcad.meshing.cs import cs_curve

    crit = ReducedStrength(bearing="none")
    ob = Objective(DesignSpace(BASE.with_(**fillets)), strength=crit)
    assert ob.resolved_metric == "g2"
    x = ob.space.x0()
    d = ob.space.design(x).with_(**{"analysis.n_profile": 300, "analysis.n_phi": 541})
    alone = crit(d, grid=flank_grid(d, cs_curve(d), ob.strength_grid))
    assert ob.evaluate(x).torque_Nm == pytest.approx(alone, rel=1e-12)
    assert alone == pytest.approx(crit(d), rel=1e-12)  # its own grid: the same 721 positions


@pytest.mark.slow
def test_three_objective_front_is_seeded_non_dominated_and_rates_with_the_criterion(objective):
    kw = {"seed": 5, "pop_size": 8, "n_gen": 2, "objectives": ("backlash", "height", "torque")}
    a = pareto_front(objective, **kw)
    b = pareto_front(objective, **kw)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.torque_Nm, b.torque_Nm)
    c = pareto_front(objective, workers=2, **kw)
    np.testing.assert_array_equal(c.x, a.x)  # the pool evaluates the same rows
    assert len(a.x) >= 1
    F = np.stack([a.J_um, -a.h_e_mm, -a.torque_Nm], axis=1)
    for i in range(len(F)):
        dominated = np.all(F <= F[i], axis=1) & np.any(F < F[i], axis=1)
        assert not dominated.any()
    for x, T in zip(a.x, a.torque_Nm):
        d = objective.space.design(x).with_(**{"analysis.n_profile": 300, "analysis.n_phi": 541})
        assert T == pytest.approx(CRIT(d))
    n3 = pareto_front(objective, algorithm="nsga3", **kw)
    assert n3.settings["optimizer"] == "pymoo NSGA3" and len(n3.x) >= 1


@pytest.mark.slow
def test_the_loops_clearance_grid_rates_within_3_percent_of_a_converged_grid():
    """The criterion on the loop's 721 tooth positions (the default) against 5761 (within 0.1 %
    of 11521 on the worst design here), the exact load sharing and the WG bearing included:
    2.6 % on the worst of these six, 0.07 % on the median (241 positions: 4.3 %, 0.9 %).  The
    worst design's bearing rating moves with the tooth near the pitch point whose nearest
    contact point changes between the concave and the convex arc, both within nm of touching
    (README, "Reduced model and three objectives")."""
    assert Objective(DesignSpace(BASE), strength=CRIT).strength_grid == 721
    from swgcad.analysis.backlash import flank_grid
    from swgcad.meshing.cs import cs_curve
    from swgcad.strength.reduced_fit import sample_designs

    crit = ReducedStrength()
    errors = []
    for d in sample_designs(BASE, 6, 2026):
        d = d.with_(**{"analysis.n_profile": 300, "analysis.n_phi": 541})  # the loop's sampling
        cs = cs_curve(d)
        errors.append(crit(d, grid=flank_grid(d, cs, 721)) / crit(d, grid=flank_grid(d, cs, 5761)) - 1)
    errors = np.abs(errors)
    assert errors.max() <= 0.03
    assert np.median(errors) <= 0.005
