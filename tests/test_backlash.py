import math

import numpy as np
import pytest

from swgcad.analysis.backlash import backlash, flank_clearance, tooth_angles
from swgcad.analysis.summary import analyze
from swgcad.geometry.profile import flex_tooth
from swgcad.meshing.conjugate import solve
from swgcad.meshing.cs import cs_curve, dca_curve, envelope_curve
from swgcad.meshing.kinematics import kinematics
from swgcad.params import preset


def _dense_cs(cs, step=2e-5):
    """The CS outline around tooth space 0 (3 pitches) as points ≤ ``step`` apart (mm)."""
    from swgcad.check.design import cs_patch

    patch = cs_patch(cs)[:-64]  # drop the closing arc outside
    seg = np.diff(patch, axis=0)
    n = np.maximum(1, np.ceil(np.hypot(*seg.T) / step)).astype(int)
    return np.concatenate(
        [patch[i] + np.linspace(0, 1, n[i], endpoint=False)[:, None] * seg[i] for i in range(len(seg))]
    )


def _brute(design, cs, phi1, n=20000, reach=0.03):
    """Brute-force signed clearance of the right half of the tooth: 20 000 exact outline points
    (and the joints) against a CS densified to 0.02 µm (nearest point, sign by the CS graph),
    and the dense CS points against the exact FS outline.  Exact where it is below ``reach``
    (mm); beyond, only a bound."""
    from scipy.spatial import cKDTree

    from swgcad.analysis.clearance import FsOutline

    k, t = kinematics(design), flex_tooth(design)
    fs = FsOutline(t)
    xy = fs.points(np.union1d(np.linspace(0.0, fs.length, n), fs.breaks))
    dense = _dense_cs(cs)
    tree = cKDTree(dense)
    out = []
    for p in np.atleast_1d(phi1):
        P = k.transform(np.array(p), xy)
        near = np.hypot(P[:, 0], P[:, 1]) >= cs.r_tip - reach  # the rest is further than reach
        d1 = np.inf
        if near.any():
            dist, _ = tree.query(P[near])
            d1 = np.min(np.where(cs.signed_gap(P[near]) > 0, -dist, dist))
        lo, hi = P.min(axis=0) - reach, P.max(axis=0) + reach
        box = dense[np.all((dense >= lo) & (dense <= hi), axis=1)]
        beta, ox, oy = k.pose(np.array(p))
        dx, dy = box[:, 0] - ox, box[:, 1] - oy
        q = np.stack([dx * np.cos(beta) - dy * np.sin(beta), dx * np.sin(beta) + dy * np.cos(beta)], axis=1)
        q = q[q[:, 0] >= 0]
        d2 = np.min(np.where(fs.inside(q), -1, 1) * fs.distance(q)[0]) if len(q) else np.inf
        out.append(min(d1, d2, reach))
    return np.asarray(out)


def test_point_clearance_sign_and_value():
    """A point δ off the CS flank into the tooth space has clearance +δ; δ into the CS, −δ."""
    from swgcad.analysis.clearance import point_clearance
    from swgcad.tolerances import tolerances

    d = preset("paper-initial")
    cs = solve(d)
    curve = envelope_curve(d, cs)
    m = np.nonzero(cs.valid)[0][::40]
    P, N = cs.points[m], cs.normals[m]
    for delta in (1e-3, 1e-5):
        np.testing.assert_allclose(point_clearance(curve, P - delta * N, tolerances(d)), delta, atol=2e-9)
        np.testing.assert_allclose(point_clearance(curve, P + delta * N, tolerances(d)), -delta, atol=2e-9)


@pytest.mark.parametrize("name", ["paper-initial", "paper-optimized"])
def test_envelope_backlash_is_zero_across_the_first_conjugate_zone(name):
    from swgcad.tolerances import tolerances

    d = preset(name)
    tol = tolerances(d)
    cs = solve(d)
    curve = envelope_curve(d, cs)
    zone = cs.phi1[cs.valid & (cs.branch == 1)]
    phi1 = np.linspace(zone.min(), zone.max(), 200)
    j, _ = flank_clearance(kinematics(d), flex_tooth(d), curve, phi1, tol)
    assert np.max(np.abs(j)) <= tol.clear_mm  # 0 ± ε (0.021 µm)
    b = backlash(d, cs=curve)
    assert b.J.min() >= -tol.clear_mm and b.j_min >= -tol.clear_mm  # clear over the whole revolution
    assert b.j_min <= tol.clear_mm and not b.interferes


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
def test_flank_clearance_matches_a_brute_force_scan(changes):
    """j(φ1) to ≤ 0.01 µm of a brute-force clearance (20 000 outline points against the CS
    densified to 0.02 µm, both directions) wherever it matters (j < 20 µm)."""
    d = preset("paper-optimized").with_(**changes)
    curve = cs_curve(d)
    b = backlash(d, cs=curve)
    pick = np.arange(0, len(b.phi1), 37)
    ref = _brute(d, curve, b.phi1[pick])
    near = ref < 0.02
    assert near.sum() >= 6
    assert np.max(np.abs(b.j_right[pick][near] - ref[near])) <= 1e-5
    # the refined minimum is no higher than any grid value and agrees with brute force there
    assert b.j_min <= b.j_right.min() + 1e-12
    assert abs(_brute(d, curve, b.phi1_min)[0] - b.j_min_exact) <= 1e-5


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
