"""The tooth-root rating joins the FE, the load sharing and the rim bending (swgcad.strength.rating)."""

from __future__ import annotations

import pytest

from swgcad import preset
from swgcad.errors import ParameterError
from swgcad.strength.fatigue import endurance_limit, goodman_factor, langer_factor, stress_cycle
from swgcad.strength.loadshare import load_sharing
from swgcad.strength.materials import material
from swgcad.strength.rating import tooth_root_rating
from swgcad.strength.rim import rim_bending

D = preset("paper-optimized").with_(**{"fillets.fs_root": 0.4684})


def test_the_root_cycle_and_the_rated_torque():
    mat = material("4340")
    r = tooth_root_rating(D, mat, 30.0, n_psi=6)
    bend = rim_bending(D, mat)
    b = D.gear.face_width_mm
    assert r.sigma_min_MPa == pytest.approx(bend.sigma_min_MPa)
    assert r.sigma_max_MPa == pytest.approx(bend.sigma_max_MPa + r.k_MPa_per_N_per_mm * r.F_max_N / b)
    assert 3.0 < r.k_MPa_per_N_per_mm < 12.0  # the FE root stress per N/mm, a 0.35-module tooth
    # at the rated torque the governing factor is S_min
    T = r.rated_torque_Nm
    F = load_sharing(D, T, n_psi=6, E_MPa=mat.E_MPa, psi_span="pitch").max_load_N  # a fresh solve there
    assert F == pytest.approx(r.settings["F_max_at_rated_N"], rel=1e-9)
    cyc = stress_cycle(bend.sigma_max_MPa + r.k_MPa_per_N_per_mm * F / b, bend.sigma_min_MPa)
    S_e = endurance_limit(mat)
    g = goodman_factor(cyc.amplitude_MPa, cyc.mean_MPa, S_e, mat.ultimate_MPa)
    y = langer_factor(cyc.amplitude_MPa, cyc.mean_MPa, mat.yield_MPa)
    assert min(g, y) == pytest.approx(1.5, rel=1e-6)
    # a weaker material rates lower
    assert tooth_root_rating(D, material("PA12"), 1.0, n_psi=6).rated_torque_Nm < T / 10


def test_the_rating_follows_the_load_sharing_as_teeth_close():
    """A design of the optimizer's space whose zero-clearance zone is a few teeth wide: at the
    rated torque many more teeth carry load than at 1 N·m, so the root rates several times what
    the 1 N·m loads scaled linearly give; and a fresh load sharing at that torque puts exactly the
    allowed load on a tooth (Goodman or first-cycle yield at S_min)."""
    from swgcad.analysis.fillets import largest_fs_root_fillet
    from swgcad.strength.reduced_fit import sample_designs

    mat = material("4340")
    d = sample_designs(preset("paper-optimized"), 1, seed=5)[0]
    d = d.with_(**{"fillets.fs_root": largest_fs_root_fillet(d).coefficient})
    r = tooth_root_rating(d, mat, 10.0, n_psi=6)
    T = r.rated_torque_Nm
    one = load_sharing(d, 1.0, n_psi=6, E_MPa=mat.E_MPa, psi_span="pitch")
    at_T = load_sharing(d, T, n_psi=6, E_MPa=mat.E_MPa, psi_span="pitch")
    F = r.settings["F_max_at_rated_N"]
    assert at_T.max_load_N == pytest.approx(F, rel=1e-9)
    assert at_T.n_loaded.min() > 2 * one.n_loaded.max()
    linear = F / one.max_load_N  # the torque that puts F on a tooth if the loads were linear in T
    assert T > 3 * linear
    bend = rim_bending(d, mat)
    cyc = stress_cycle(bend.sigma_max_MPa + r.k_MPa_per_N_per_mm * F / d.gear.face_width_mm, bend.sigma_min_MPa)
    g = goodman_factor(cyc.amplitude_MPa, cyc.mean_MPa, endurance_limit(mat), mat.ultimate_MPa)
    assert min(g, langer_factor(cyc.amplitude_MPa, cyc.mean_MPa, mat.yield_MPa)) == pytest.approx(1.5, rel=1e-6)


def test_a_sharp_root_is_not_rated():
    with pytest.raises(ParameterError, match=r"fillets\.fs_root.*singular"):
        tooth_root_rating(preset("paper-optimized"), material("4340"), 10.0)
    with pytest.raises(ParameterError, match="--torque"):
        tooth_root_rating(D, material("4340"), -1.0)
