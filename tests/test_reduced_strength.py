"""The reduced tooth-root strength model (swgcad.strength.reduced) against the full FE, load
sharing and ratings (issue 14 §7: "within 5 % of the full FE on a random sample")."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from swgcad.errors import ParameterError
from swgcad.optimize.search import VARIABLES
from swgcad.params import preset
from swgcad.strength.fatigue import rated_torque
from swgcad.strength.loadshare import load_sharing
from swgcad.strength.materials import material
from swgcad.strength.rating import tooth_root_rating
from swgcad.strength.reduced import (
    FIT_BOUNDS,
    REDUCED_MODEL,
    ReducedStrength,
    branch_stresses,
    in_fit_domain,
    reduced_rated_torque,
    reduced_rating,
    reduced_root_stress,
    root_features,
    root_sections,
)
from swgcad.strength.reduced_fit import reference_values, sample_designs
from swgcad.tolerances import tolerances

D = preset("paper-optimized").with_(**{"fillets.fs_root": 0.4684})  # its automatic fillet
MAT = material("4340")
FRESH_SEED = 1414  # the fit used seed 14
N_FRESH = 8


def test_fit_bounds_are_the_optimizer_space_and_the_table_is_recorded():
    assert {k: v[1] for k, v in FIT_BOUNDS.items()} == {k: v[2] for k, v in VARIABLES.items()}
    assert {k: v[0] for k, v in FIT_BOUNDS.items()} == {k: f"{v[0]}.{v[1]}" for k, v in VARIABLES.items()}
    rec = REDUCED_MODEL.record
    assert rec["seed"] == 14 and rec["n"] == 128 and rec["date"] and rec["fe_refine"] == 1
    assert rec["validation"]["seed"] == 2828 and rec["validation"]["in_domain"]["max_pct"] < 5.0
    assert len(REDUCED_MODEL.centers) == len(REDUCED_MODEL.residuals) == rec["n_k_points"] > 300
    for b, c in REDUCED_MODEL.branches.items():
        # physically sensible: a higher load line raises the stress, a thicker section lowers it (the
        # fillet branch near Lewis's s^-2, the concave arc's about s^-1: the rim takes a share there)
        assert c[1] > 0 and c[2] < -0.5, b
    # a larger fillet lowers the fillet branch's stress
    assert REDUCED_MODEL.branches["fillet"][3] < 0


def test_features_and_refusals():
    f = root_features(D)
    assert 1.5 < f.s_F < 3 and 0.3 < f.h_F < 1 and f.rho_F == 0.4684 and f.rim == 2.0
    with pytest.raises(ParameterError, match="singular"):
        root_features(preset("paper-optimized"))
    with pytest.raises(ParameterError, match="fillets.fs_root"):
        root_features(D, fillet_coeff=5.0)  # does not fit the tooth space
    with pytest.raises(ParameterError, match="s_min"):
        reduced_rated_torque(D, MAT, 1.0)
    with pytest.raises(ParameterError, match="load"):
        reduced_rating(D, MAT, load="fe")


def test_closed_forms_equal_the_bisections():
    """With k set to the FE's own value and the exact load sharing, the reduced rating's closed
    forms give the rim's and the root's bisected rated torques."""
    r = tooth_root_rating(D, MAT, 10.0)
    k_red = reduced_root_stress(D)
    shift = math.log(r.k_MPa_per_N_per_mm / k_red)  # every branch scaled alike scales k exactly
    exact = replace(REDUCED_MODEL, branches={b: (c[0] + shift, *c[1:]) for b, c in REDUCED_MODEL.branches.items()})
    red = reduced_rating(D, MAT, 1.5, load="exact", n_psi=12, model=exact)
    assert red.k_MPa_per_N_per_mm == pytest.approx(r.k_MPa_per_N_per_mm, rel=1e-12)
    assert red.F_max_per_Nm == pytest.approx(r.settings["F_max_per_Nm"], rel=1e-12)
    assert red.root_Nm == pytest.approx(r.rated_torque_Nm, rel=1e-6)
    assert red.rim_Nm == pytest.approx(rated_torque(D, MAT, 1.5).torque_Nm, rel=1e-6)
    assert red.torque_Nm == min(red.rim_Nm, red.root_Nm) and red.limited_by == "tooth root"


def test_a_fillet_coefficient_rates_the_root_with_it_and_the_contacts_on_the_tooth_as_designed():
    """A sharp design rated with a fillet coefficient takes the filleted design's k, and its load
    sharing reads the clearance of the tooth as designed (the one the backlash sees): the same
    gaps as the sharp design's own load sharing.  Where the fillet does not reach the CS tip's
    path the two clearances agree (0.012 % in the rating); a coefficient below the smallest
    fillet is refused on both paths."""
    sharp = preset("paper-optimized")
    a = reduced_rating(sharp, MAT, 1.5, fillet_coeff=0.4684, load="exact")
    b = reduced_rating(D, MAT, 1.5, load="exact")
    assert a.k_MPa_per_N_per_mm == b.k_MPa_per_N_per_mm
    own = load_sharing(sharp, 1.0, n_psi=12, psi_span="pitch")
    np.testing.assert_array_equal(a.load_sharing.gap_mm, own.gap_mm)
    assert a.root_Nm == pytest.approx(b.root_Nm, rel=2e-4)  # 1.2e-4 measured
    for load in ("proxy", "exact"):
        for bad in (5e-4, math.nan, "0.4"):
            with pytest.raises(ParameterError, match="fillets.fs_root"):
                reduced_rating(sharp, MAT, 1.5, fillet_coeff=bad, load=load)


def test_a_fitted_fillet_that_would_cut_into_the_cs_tip_path_is_not_loaded_as_a_contact():
    """The criterion's "fit" fillet is the largest that fits the tooth space, an upper bound: for
    the paper design it would cut 5 µm into the CS tip's path.  The rating takes its k, but the
    contacts from the tooth as designed (min gap ≥ −ε), not that interference as a zero gap — which
    put the load at the root and rated the paper design 52.0 N·m instead of 62.2."""
    d = preset("paper-optimized")
    crit = ReducedStrength()
    coeff = crit.fillet_coeff(d)
    filleted = d.with_(**{"fillets.fs_root": coeff})
    tol_um = tolerances(d).clear_mm * 1e3
    assert load_sharing(filleted, 1.0, n_psi=12, psi_span="pitch").settings["min_gap_um"] < -4.0
    r = reduced_rating(d, MAT, 1.5, fillet_coeff=coeff, load="exact")
    assert r.load_sharing.settings["min_gap_um"] > -tol_um
    assert r.settings["contact_on"].startswith("the tooth as designed")
    assert crit(d) == pytest.approx(62.22, abs=0.05)


def test_the_criterion_is_picklable_and_rates_a_sharp_design_with_the_fitting_fillet():
    import pickle

    crit = ReducedStrength(load="proxy", bearing="none")
    assert pickle.loads(pickle.dumps(crit)) == crit
    sharp = preset("paper-optimized")
    assert crit.fillet_coeff(D) is None  # its own
    c = crit.fillet_coeff(sharp)
    assert 0.4 < c < 1.0
    assert math.isfinite(crit(sharp)) and crit(sharp) > 0
    with pytest.raises(ParameterError, match="singular"):
        ReducedStrength(fillet="design")(sharp)


@pytest.fixture(scope="module")
def fresh():
    """A fresh random sample (seed 1414), each with its automatic fillet: the full references."""
    out = []
    for d in sample_designs(preset("paper-optimized"), N_FRESH, FRESH_SEED):
        try:
            out.append(reference_values(d, MAT))
        except ParameterError:
            continue
    return out


def _errors(fresh):
    """Per design: k's error, the rated torque's error, the rated torque's error that k's error
    implies through the exact load sharing, and the teeth loaded at 1 N·m."""
    from swgcad.strength.loadshare import load_sharing

    out = []
    for r in fresh:
        d = r["design"]
        ek = reduced_root_stress(d) / r["k_MPa_per_N_per_mm"] - 1
        root = tooth_root_rating(d, MAT, 0.0)
        rim = rated_torque(d, MAT, 1.5).torque_Nm
        full = min(root.rated_torque_Nm, rim)
        et = reduced_rated_torque(d, MAT, 1.5, load="exact") / full - 1
        # the root takes F·k_FE/k_reduced at S_min: the torque that puts that load on a tooth
        one = load_sharing(d, 1.0, n_psi=12, E_MPa=MAT.E_MPa, psi_span="pitch")
        implied = min(one.torque_at_max_load(root.settings["F_max_at_rated_N"] / (1 + ek)), rim) / full - 1
        out.append((ek, et, implied, int(one.n_loaded.max())))
    return out


@pytest.mark.slow
def test_reduced_k_within_5_percent_of_the_fe_and_the_rating_error_is_k_carried_through_the_load_sharing(fresh):
    """Seed 1414 is neither the fit's (14) nor the record's validation (2828).  The reduced model
    stands for the FE's k: within 5 % on every design.  The rated torque's error is k's, carried
    through the load sharing: where a few teeth carry the load at 1 N·m, F_max grows like T^0.6
    and the error grows by about 1.7 (measured −1.4 … +6.5 % on this sample); where the
    zero-clearance zone is wide it stays within 5 %."""
    inside = [r for r in fresh if in_fit_domain(r["design"])]
    assert len(inside) >= N_FRESH - 1
    rows = _errors(inside)
    assert max(abs(ek) for ek, *_ in rows) <= 0.05
    for ek, et, implied, n in rows:
        assert et == pytest.approx(implied, abs=1e-6)
        assert et * ek <= 0  # a k too low rates high, and the other way round
        # F_max grows at least like √T here (T^0.6 measured), so the error at most doubles
        assert abs(et) <= 2 * abs(ek) + 0.005
        if n >= 20:
            assert abs(et) <= 0.05


@pytest.mark.slow
def test_the_concave_branch_carries_a_design_whose_fe_peak_is_on_the_concave_arc(fresh):
    """The one-section model put every peak at the Lewis section and missed this design by 20 %."""
    peaks = [(r, r["k_segment"]) for r in fresh]
    concave = [r for r, seg in peaks if seg == "concave"]
    assert concave  # seed 1414 holds one (its automatic fillet is 0.219 m)
    for r in concave:
        b = branch_stresses(r["design"])
        assert b["concave"] > b["fillet"]
        assert r["k_by_segment"]["concave"] > r["k_by_segment"]["fillet"]


def test_the_table_round_trips_through_json(tmp_path):
    from swgcad.strength.reduced import ReducedModel, _residual, residual_inputs
    from swgcad.strength.reduced_fit import write_model

    path = tmp_path / "model.json"
    write_model(REDUCED_MODEL, path)
    back = ReducedModel.from_dict(__import__("json").loads(path.read_text()))
    assert back == REDUCED_MODEL
    assert reduced_root_stress(D, model=back) == reduced_root_stress(D)
    # the interpolant reproduces its table at the centres (no smoothing) ...
    z = residual_inputs(D, D.fillets.fs_root, REDUCED_MODEL)
    assert _residual(back, z) == pytest.approx(_residual(REDUCED_MODEL, z), abs=1e-12)
    assert abs(_residual(REDUCED_MODEL, np.asarray(REDUCED_MODEL.centers[5])) - REDUCED_MODEL.residuals[5]) < 1e-9
    # ... and the cache of interpolants stays small however many variants are made
    from swgcad.strength import reduced as red

    for i in range(8):
        v = replace(REDUCED_MODEL, rho_min=0.15 + i * 1e-3)
        reduced_root_stress(D, model=v)
    assert len(red._RBF) <= red._RBF_KEEP


def test_in_fit_domain_refuses_bad_fillets_and_bounds_the_largest():
    with pytest.raises(ParameterError, match="fillets.fs_root"):
        in_fit_domain(preset("paper-optimized"))  # sharp
    with pytest.raises(ParameterError, match="fillet_coeff"):
        in_fit_domain(D, "0.3")
    with pytest.raises(ParameterError, match="fillet_coeff"):
        in_fit_domain(D, float("nan"))
    assert not in_fit_domain(D, 5.0)  # larger than any in the fit sample (and than the space)


def test_outside_the_fit_domain_the_rating_says_so():
    small = REDUCED_MODEL.rho_min * 0.8
    assert in_fit_domain(D) and not in_fit_domain(D, small)
    assert reduced_rating(D, MAT, 1.5, fillet_coeff=small).settings["in_fit_domain"] is False
    assert reduced_rating(D, MAT, 1.5).settings["in_fit_domain"] is True
    assert set(root_sections(D)) == {"fillet", "concave"}


def test_the_criterion_rates_the_drive_with_its_wg_bearing_as_swgcad_strength_does():
    """By default the criterion is the lowest of the flexspline's reduced rating and the WG
    bearing's (the same load sharing); "none" is the flexspline alone; the proxy load cannot rate
    a bearing, and bad settings are refused where they enter."""
    from swgcad.strength.bearing import wg_bearing_rating

    d = preset("paper-optimized")
    crit = ReducedStrength()
    coeff = crit.fillet_coeff(d)
    r = reduced_rating(d, MAT, 1.5, fillet_coeff=coeff, load="exact")
    wg = wg_bearing_rating(d, r.load_sharing)
    assert wg["rated_torque_Nm"] < r.torque_Nm  # the bearing sets it for the paper design
    assert crit(d) == pytest.approx(wg["rated_torque_Nm"], rel=1e-6)  # the criterion's rtol
    assert ReducedStrength(bearing="none")(d) == pytest.approx(r.torque_Nm, rel=1e-12)
    faster = ReducedStrength(speed_rpm=4000.0)(d)  # twice the input speed: the same life at 2^(-1/3) the load
    assert faster < crit(d) and faster == pytest.approx(2 ** (-1 / 3) * crit(d), rel=0.03)
    assert crit.describe()["bearing"] == "auto"
    for kw, name in (({"bearing": "6205"}, "bearing"), ({"load": "proxy"}, "bearing"), ({"speed_rpm": 0.0}, "speed_rpm"),
                     ({"bearing_life_h": math.nan}, "bearing_life_h")):  # fmt: skip
        with pytest.raises(ParameterError, match=name):
            ReducedStrength(**kw)


def test_the_fit_recovers_a_model_it_is_given():
    """Fed FE values made by the fitted model itself (each branch's own stress, and k with its
    residual), the fit returns that model's branch coefficients and residuals."""
    from swgcad.strength.reduced import _residual, residual_inputs
    from swgcad.strength.reduced_fit import _fit

    crit = ReducedStrength()
    refs = []
    for d in sample_designs(preset("paper-optimized"), 24, 14):
        points = []
        for frac in (0.6, 0.8, 0.95):
            c = frac * crit.fillet_coeff(d)
            by = branch_stresses(d, c)
            k = reduced_root_stress(d, c)
            points.append((c, k, {"fillet": by["fillet"], "concave": by["concave"]}))
        refs.append({"design": d, "r_m": d.r_m, "F_max_per_Nm": 1.0, "points": points})
    m = _fit(refs, 0.0, {})
    for b, c in REDUCED_MODEL.branches.items():
        assert np.allclose(m.branches[b], c, rtol=1e-7, atol=1e-9), b
    r = refs[3]["points"][1]
    z = residual_inputs(refs[3]["design"], r[0], REDUCED_MODEL)
    i = 3 * 3 + 1
    assert m.residuals[i] == pytest.approx(_residual(REDUCED_MODEL, z), abs=1e-9)
    assert m.record["n_k_points"] == 72
