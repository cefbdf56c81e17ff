import math

import numpy as np
import pytest

from swgcad.analysis.backlash import backlash, flank_clearance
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


@pytest.mark.slow
@pytest.mark.parametrize(
    "changes",
    [
        {},
        {"analysis.cs_definition": "dca"},
        {"analysis.design_mapping": "classical"},
        {"analysis.design_shape": "elliptical"},
    ],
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
    d = preset("paper-initial").with_(**{"analysis.cs_definition": "dca", "tooth.addendum": 0.72,
                                        "analysis.cs_tooth": preset("paper-initial").tooth})  # fmt: skip
    a = analyze(d)
    inter = a.summary()["interference"]
    assert inter is not None and inter["min_clearance_um"] < -1.0
    assert inter["phi1_from_deg"] < inter["at_phi1_deg"] < inter["phi1_to_deg"]
    assert not a.trajectory.clear and a.trajectory.max_overlap_mm > 1e-3
    # the same design with a generous allowance on the envelope is clear
    ok = analyze(preset("paper-initial").with_(**{"analysis.flank_allowance_um": 2.0}))
    assert ok.summary()["interference"] is None and ok.trajectory.clear


def test_lost_motion_is_twice_the_allowance_at_the_output():
    """With the envelope + allowance a, the drive turns a before the first right flank touches
    and a before the first left flank touches: the lost motion is 2a/r2 at every WG angle."""
    a_um = 1.0
    d = preset("paper-initial").with_(**{"analysis.flank_allowance_um": a_um})
    b = backlash(d)
    arcsec = 180 / math.pi * 3600
    np.testing.assert_allclose(b.lost_motion_arcsec, 2 * a_um * 1e-3 / d.gear.r2 * arcsec, rtol=0.01)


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


def _flank_gap(design, cs, phi1, side, n=4000, reach=0.03, step=2e-4):
    """Brute-force clearance of one half of the FS tooth posed at each ``phi1`` (side +1: the right
    half, x ≥ 0 in S1; −1: the left half, the right one mirrored in S1 — the DCA tooth is symmetric
    in its own frame): 4 000 exact outline points, each posed with the seed's M21, against the CS
    outline densified to 0.2 µm (nearest point, sign by the CS graph), capped at ``reach`` (mm).
    Only the FS → CS direction: where the two are apart (the case it is used for) the distance of
    the outlines is that, the CS → FS minimum being the same pair of points."""
    from scipy.spatial import cKDTree

    from swgcad.analysis.clearance import FsOutline

    k = kinematics(design)
    fs = FsOutline(flex_tooth(design))
    xy = fs.points(np.union1d(np.linspace(0.0, fs.length, n), fs.breaks)) * [side, 1.0]
    tree = cKDTree(_dense_cs(cs, step))
    P = k.transform(np.asarray(phi1, dtype=float)[:, None], xy[None])
    near = np.hypot(P[..., 0], P[..., 1]) >= cs.r_tip - reach  # the rest is further than reach
    dist = np.full(near.shape, np.inf)
    dist[near] = tree.query(P[near], distance_upper_bound=reach)[0]
    dist[near] = np.where(cs.signed_gap(P[near]) > 0, -dist[near], dist[near])
    return np.minimum(dist.min(axis=1), reach)


def _lopsided():
    """A drive whose left and right flanks see different clearances at most WG angles: few teeth
    (z 30/32, so the engaged teeth do not sit symmetrically about the major axis except at a few
    ψ) against an independent DCA CS with tooth spaces 0.5·m wider than the FS teeth need (apart
    everywhere: 6–8 µm)."""
    from swgcad.params import Tooth

    base = preset("paper-optimized")
    wide = Tooth(**{**base.tooth.__dict__, "pitch_thickness": base.tooth.pitch_thickness + 0.5})
    return base.with_(
        **{"gear.z_flex": 30, "gear.z_circ": 32, "analysis.cs_definition": "dca", "analysis.cs_tooth": wide}
    )


def test_left_and_right_backlash_at_every_wg_angle_match_a_brute_force_of_every_tooth():
    """J_left(ψ), J_right(ψ) and the lost motion at every ψ against a brute force that poses each
    tooth where it is (φ_k = 2πk/z1 − (z2/z1)ψ, SPEC §2), measures its real left and right halves
    against the CS and takes the minimum over the teeth.  The case is lopsided (J_left ≠ J_right
    by up to 1.3 µm), so a left flank that read the right flank's clearance would be caught."""
    d = _lopsided()
    cs = cs_curve(d)
    b = backlash(d, cs=cs, n_psi=60, n_grid=2001)
    kin = kinematics(d)
    z1, z2, reach = d.gear.z_flex, d.gear.z_circ, 0.03
    # every tooth at every ψ; the WG has two lobes, so φ is folded into [−π/2, π/2)
    phi = 2 * math.pi * np.arange(z1)[None, :] / z1 - (z2 / z1) * b.psi[:, None]
    phi = (phi + math.pi / 2) % math.pi - math.pi / 2
    where, idx = np.unique(np.round(phi, 12), return_inverse=True)  # 225 distinct positions
    idx = idx.reshape(phi.shape)
    phi1 = kin.phi1_of_phi(where)
    left, right = _flank_gap(d, cs, phi1, -1, reach=reach), _flank_gap(d, cs, phi1, +1, reach=reach)
    JL, JR = left[idx].min(axis=1), right[idx].min(axis=1)
    assert JL.min() > 4e-3 and JR.min() > 4e-3 and JL.max() < reach  # apart, and measured everywhere
    assert np.max(np.abs(JL - JR)) > 1e-3 and np.mean(np.abs(JL - JR) > 2e-4) > 0.5  # really lopsided
    # within 0.02 µm (the read-out's linear interpolation on the φ1 grid: 0.009 µm measured)
    assert np.max(np.abs(b.J_left - JL)) <= 2e-5
    assert np.max(np.abs(b.J_right - JR)) <= 2e-5
    # each direction stops at its own first contact: (J_R + J_L)/r2, never the per-tooth sum
    arcsec = 180 / math.pi * 3600
    np.testing.assert_allclose(b.lost_motion_arcsec * d.gear.r2 / arcsec, JL + JR, atol=4e-5)
    per_tooth = (left[idx] + right[idx]).min(axis=1)  # SPEC §7 as written: min over teeth of j_R + j_L
    assert np.all(per_tooth >= b.lost_motion_arcsec * d.gear.r2 / arcsec - 4e-5)
    assert np.max(per_tooth / (JL + JR)) > 1.5  # it overstates: no tooth is near both flanks at once
    # the per-tooth table reads the same left flank (the teeth within reach of the CS)
    rows = b.per_tooth(kin, float(b.psi[7]))
    ref = _flank_gap(d, cs, kin.phi1_of_phi(np.radians([r["phi_deg"] for r in rows])), -1, reach=reach)
    got = np.array([r["j_left_um"] * 1e-3 for r in rows])
    assert (ref < reach).sum() >= 4
    np.testing.assert_allclose(got[ref < reach], ref[ref < reach], atol=2e-5)


def test_j_left_on_the_grid_is_the_left_flank_posed_there():
    """j_left(φ1) is the clearance of the tooth's left half posed at φ1 itself (not at −φ1)."""
    d = _lopsided()
    cs = cs_curve(d)
    b = backlash(d, cs=cs, n_grid=401)
    pick = np.arange(0, len(b.phi1), 5)
    ref = _flank_gap(d, cs, b.phi1[pick], -1)
    near = ref < 0.03
    assert near.sum() >= 20
    assert np.max(np.abs(b.j_left[pick][near] - ref[near])) <= 1e-5
    # and it is not the right flank's: the two differ by micrometres at the same φ1
    assert np.max(np.abs(b.j_left[pick][near] - b.j_right[pick][near])) > 5e-3


def test_the_grid_keeps_the_outline_it_measured_on_and_a_foreign_outline_is_refused():
    from swgcad.analysis.backlash import flank_grid
    from swgcad.analysis.outlines import FsOutline
    from swgcad.errors import ParameterError
    from swgcad.tolerances import tolerances

    d = preset("paper-optimized")
    cs = cs_curve(d)
    g = flank_grid(d, cs, 61)
    tooth = g.outline.tooth
    assert tooth.geometry == flex_tooth(d).geometry
    kin = kinematics(d)
    j, u = flank_clearance(kin, tooth, cs, g.phi1, tolerances(d), outline=g.outline)
    np.testing.assert_array_equal(j, g.j_mm)
    np.testing.assert_array_equal(u, g.u_mm)
    with pytest.raises(ParameterError, match="outline"):
        flank_clearance(kin, flex_tooth(d), cs, g.phi1, tolerances(d), outline=FsOutline(flex_tooth(d)))
