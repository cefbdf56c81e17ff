import math

import numpy as np
import pytest

from swgcad.analysis import analyze
from swgcad.backlash import backlash, flank_clearance, tooth_angles
from swgcad.conjugate import solve
from swgcad.cs import cs_curve, dca_curve, envelope_curve
from swgcad.kinematics import kinematics
from swgcad.params import preset
from swgcad.profile import flex_tooth


def _brute(design, cs, phi1, n=20000):
    k, t = kinematics(design), flex_tooth(design)
    s, xy, nn = t.sample(n)
    P, N = k.transform(phi1[:, None], xy[None], nn[None])
    D = cs.clearance(P, N, iters=40)
    return np.min(np.where(np.isnan(D), np.inf, D), axis=1)


def test_clearance_sign_and_value():
    """A point δ inside the tooth space has clearance +δ along the normal; δ inside the CS, −δ."""
    d = preset("paper-initial")
    cs = solve(d)
    curve = envelope_curve(d, cs)
    m = np.nonzero(cs.valid)[0][::40]
    P, N = cs.points[m], cs.normals[m]
    for delta in (1e-3, 1e-5):
        np.testing.assert_allclose(curve.clearance(P - delta * N, N), delta, atol=1e-9)
        np.testing.assert_allclose(curve.clearance(P + delta * N, N), -delta, atol=1e-9)


@pytest.mark.parametrize("name", ["paper-initial", "paper-optimized"])
def test_envelope_backlash_is_zero_across_the_first_conjugate_zone(name):
    d = preset(name)
    cs = solve(d)
    curve = envelope_curve(d, cs)
    zone = cs.phi1[cs.valid & (cs.branch == 1)]
    phi1 = np.linspace(zone.min(), zone.max(), 200)
    j, _ = flank_clearance(kinematics(d), flex_tooth(d), curve, phi1)
    assert np.max(np.abs(j)) <= 2e-5  # 0 ± 0.02 µm
    b = backlash(d, cs=curve)
    assert b.J.min() >= -2e-5  # J(ψ) ≥ 0 over the whole revolution, to the solver's resolution
    assert b.j_min <= 2e-5


@pytest.mark.parametrize("a_um", [0.5, 1.0, 3.0])
def test_flank_allowance_gives_j_min_equal_to_it(a_um):
    d = preset("paper-initial").with_(**{"analysis.flank_allowance_um": a_um})
    b = backlash(d)
    assert b.j_min * 1e3 == pytest.approx(a_um, abs=0.01)
    assert b.settings["flank_allowance_um"] == a_um


@pytest.mark.parametrize(
    "changes",
    [{}, {"analysis.cs": "dca"}, {"analysis.design_mapping": "classical"}, {"analysis.design_shape": "elliptical"}],
)
def test_flank_clearance_matches_a_dense_scan(changes):
    """j(φ1) to ≤ 0.01 µm of the exact clearance minimised over 20 000 flank samples, where it
    matters (j < 20 µm)."""
    d = preset("paper-optimized").with_(**changes)
    curve = cs_curve(d)
    b = backlash(d, cs=curve)
    pick = np.arange(0, len(b.phi1), 23)
    ref = _brute(d, curve, b.phi1[pick])
    near = ref < 0.02
    assert near.sum() >= 10
    assert np.max(np.abs(b.j_right[pick][near] - ref[near])) <= 1e-5


def test_interfering_design_is_reported_where_and_how_much():
    # an FS addendum too large for the independent DCA circular spline
    d = preset("paper-initial").with_(**{"analysis.cs": "dca", "tooth.addendum": 0.72,
                                        "analysis.cs_tooth": preset("paper-initial").tooth})  # fmt: skip
    a = analyze(d)
    inter = a.summary()["interference"]
    assert inter is not None and inter["min_clearance_um"] < -1.0
    assert inter["phi1_from_deg"] < inter["at_phi1_deg"] < inter["phi1_to_deg"]
    assert not a.trajectory.clear and a.trajectory.max_overlap_mm > 1e-3
    # the same design with a generous allowance on the envelope is clear
    ok = analyze(preset("paper-initial").with_(**{"analysis.flank_allowance_um": 2.0}))
    assert ok.summary()["interference"] is None and ok.trajectory.clear


def test_lost_motion_takes_each_direction_at_its_own_first_contact():
    """SPEC §7 writes min over teeth of (j_R + j_L)/r2.  With the envelope + allowance a, the
    drive turns a before the first right flank touches and a before the first left flank
    touches, so the lost motion is 2a/r2; a per-tooth sum can only overstate it, whenever no
    single tooth is in contact on both flanks at once."""
    a_um = 1.0
    d = preset("paper-initial").with_(**{"analysis.flank_allowance_um": a_um})
    b = backlash(d)
    r2 = d.gear.r2
    arcsec = 180 / math.pi * 3600
    np.testing.assert_allclose(b.lost_motion_arcsec, 2 * a_um * 1e-3 / r2 * arcsec, rtol=0.01)
    kin = kinematics(d)
    phi = tooth_angles(kin.z1, kin.z2, b.psi)
    lo, hi = (float(v) for v in kin.phi(np.array(b.window)))
    inside = (phi >= lo) & (phi <= hi)
    grid = kin.phi(b.phi1)
    jr = np.where(inside, np.interp(phi, grid, b.j_right), np.inf)
    jl = np.where(inside, np.interp(-phi, grid, b.j_right), np.inf)
    spec = (jr + jl).min(axis=1) / r2 * arcsec
    assert np.all(spec >= b.lost_motion_arcsec * (1 - 1e-9))
    assert np.max(spec / b.lost_motion_arcsec) > 1.05  # measured: up to 12 % more in this case


def test_dca_cs_geometry():
    d = preset("paper-initial")
    c = dca_curve(d)
    # tooth-space width s_p on the pitch circle: 2·R·Θ at R = r2 equals s_p (to the flat-frame
    # construction's x/r2 approximation of an arc: < 1 µm here)
    R = np.hypot(c.flank[:, 0], c.flank[:, 1])
    T = np.arctan2(c.flank[:, 0], c.flank[:, 1])
    width = 2 * d.gear.r2 * np.interp(d.gear.r2, R, T)
    assert width == pytest.approx(d.tooth.pitch_thickness * d.m, abs=1e-3)
    # the convex arc is at the CS tip (smaller radius): the flank curvature there bulges into the space
    assert R.min() == pytest.approx(d.gear.r2 - d.h_a, abs=1e-3)
    assert c.settings["cs_definition"] == "dca"


def test_j_left_is_the_mirror_of_j_right():
    b = backlash(preset("paper-initial").with_(**{"analysis.flank_allowance_um": 1.0}))
    np.testing.assert_allclose(b.j_left, b.j_right[::-1])
    np.testing.assert_allclose(b.phi1, -b.phi1[::-1], atol=1e-12)
