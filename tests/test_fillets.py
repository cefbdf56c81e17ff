"""Fillets (issue 13 §1): the FS root fillet is an exact arc tangent to the concave arc and the
root circle, in the tooth, the clearance's outline, the B-rep and the DXF; sized by the clearance;
a fillet too large is caught by the check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swgcad import preset
from swgcad._dca import root_fillet
from swgcad.analysis.fillets import FILLET_MARGIN_M, fs_root_fillet_clearance, largest_fs_root_fillet
from swgcad.analysis.outlines import FsOutline
from swgcad.errors import ParameterError
from swgcad.geometry.outline import fs_ring_segments, outline_area
from swgcad.geometry.profile import Arc, flex_tooth
from swgcad.meshing.cs import cs_curve

PAPER = preset("paper-optimized")


def _tangent(seg, at_start: bool) -> np.ndarray:
    """Unit tangent of a segment in its direction of travel, at its start or end."""
    if not isinstance(seg, Arc):
        v = np.subtract(seg.end, seg.start)
        return v / np.hypot(*v)
    p = np.asarray(seg.start if at_start else seg.end)
    r = p - np.asarray(seg.center)
    t = np.array([-r[1], r[0]]) / np.hypot(*r)
    # travel sense: start → mid → end; the tangent at start points towards mid
    toward = np.asarray(seg.mid) - np.asarray(seg.start) if at_start else np.asarray(seg.end) - np.asarray(seg.mid)
    return t if np.dot(t, toward) > 0 else -t


def test_the_fillet_is_tangent_to_the_concave_arc_and_the_root_circle():
    g = PAPER.geometry()
    f = root_fillet(g, PAPER.r_m, 160, 0.1)
    assert not isinstance(f, str)
    P = np.asarray(f.center)
    assert math.dist(P, g.O_f) == pytest.approx(g.rho_f - 0.1, abs=1e-12)
    assert math.dist(P, (0.0, -PAPER.r_m)) == pytest.approx(f.root_radius + 0.1, abs=1e-12)
    # the tangent points lie on both circles and on the fillet
    assert math.dist(f.on_flank, g.O_f) == pytest.approx(g.rho_f, abs=1e-12)
    assert math.dist(f.on_root, (0.0, -PAPER.r_m)) == pytest.approx(f.root_radius, abs=1e-12)
    assert math.dist(f.on_flank, P) == pytest.approx(0.1, abs=1e-12)
    assert math.dist(f.on_root, P) == pytest.approx(0.1, abs=1e-12)
    # a vanishing fillet is the sharp corner D
    f0 = root_fillet(g, PAPER.r_m, 160, 1e-12)
    assert math.dist(f0.on_flank, g.D) < 1e-9 and math.dist(f0.on_root, g.D) < 1e-9


@pytest.mark.parametrize("coeff", [0.1, 0.3, 0.46])
def test_the_outline_is_g1_at_the_fillet_and_closed(coeff):
    d = PAPER.with_(**{"fillets.fs_root": coeff})
    segs = flex_tooth(d).outline()
    labels = [s.label for s in segs]
    assert labels.count("fillet") == 2
    for i, s in enumerate(segs[:-1]):
        nxt = segs[i + 1]
        assert math.dist(s.end, nxt.start) < 1e-12
        if "fillet" in (s.label, nxt.label):
            t0, t1 = _tangent(s, at_start=False), _tangent(nxt, at_start=True)
            assert abs(math.atan2(t0[0] * t1[1] - t0[1] * t1[0], np.dot(t0, t1))) < 1e-9, (s.label, nxt.label)
    # the fillet adds material: the ring's area grows by z times the two corner pieces
    area0 = outline_area(fs_ring_segments(PAPER))
    area1 = outline_area(fs_ring_segments(d))
    assert area1 > area0


def test_the_clearance_outline_holds_the_fillet_and_its_material():
    d = PAPER.with_(**{"fillets.fs_root": 0.4})
    t = flex_tooth(d)
    fs = FsOutline(t)
    assert "fillet" in fs.labels
    # a point in the filled corner (between the fillet arc's middle and D) is material now
    arc_mid = np.asarray([s for s in t.right_flank() if s.label == "fillet"][0].mid)
    q = arc_mid + 0.5 * (np.asarray(PAPER.geometry().D) - arc_mid)
    assert bool(fs.inside(q[None])[0])
    assert not bool(FsOutline(flex_tooth(PAPER)).inside(q[None])[0])
    # the arc points are on the outline (distance 0)
    a = np.linspace(0, 1, 7)
    arc = [s for s in t.right_flank() if s.label == "fillet"][0]
    c = np.asarray(arc.center)
    ang0 = math.atan2(arc.start[1] - c[1], arc.start[0] - c[0])
    ang1 = math.atan2(arc.end[1] - c[1], arc.end[0] - c[0])
    pts = c + arc.radius * np.stack([np.cos(ang0 + a * (ang1 - ang0)), np.sin(ang0 + a * (ang1 - ang0))], axis=1)
    dist, _ = fs.distance(pts)
    assert dist.max() < 1e-12


def test_a_fillet_that_does_not_fit_is_refused_with_the_reason():
    with pytest.raises(ParameterError, match=r"fillets\.fs_root.*tooth-space axis"):
        PAPER.with_(**{"fillets.fs_root": 0.9})
    with pytest.raises(ParameterError, match=r"fillets\.fs_root"):
        PAPER.with_(**{"fillets.fs_root": -0.1})
    with pytest.raises(ParameterError, match=r"fillets\.fs_root"):
        PAPER.with_(**{"fillets.fs_root": float("nan")})


def test_the_sized_fillet_keeps_the_margin_and_one_step_more_does_not():
    cs = cs_curve(PAPER)
    s = largest_fs_root_fillet(PAPER, cs=cs)
    margin = FILLET_MARGIN_M * PAPER.m
    assert s.limit == "margin" and s.radius_mm > 0.05
    assert s.clearance_mm >= margin
    c_more, _ = fs_root_fillet_clearance(PAPER, s.radius_mm + 0.002, cs=cs)
    assert c_more < margin
    # the clearance falls as the fillet grows (more material in the corner)
    cs_ = [fs_root_fillet_clearance(PAPER, r, cs=cs)[0] for r in (0.01, 0.05, 0.1, 0.15)]
    assert all(a > b for a, b in zip(cs_, cs_[1:]))
    # a tiny fillet sees about the bottom clearance c*·m (the CS tip passes the FS root corner)
    assert cs_[0] == pytest.approx(PAPER.tooth.clearance * PAPER.m, rel=0.15)


def test_the_analysis_sees_the_sized_fillet_clear_and_a_larger_one_interfere():
    """One clearance for the analysis and the manifold3d check: the sized fillet is clear, one
    well past it interferes in both."""
    from swgcad.analysis.backlash import backlash
    from swgcad.check.design import check_design

    cs = cs_curve(PAPER)
    s = largest_fs_root_fillet(PAPER, cs=cs)
    ok = PAPER.with_(**{"fillets.fs_root": s.coefficient})
    b_ok = backlash(ok, cs=cs, n_psi=72)
    assert b_ok.j_min > -1e-4  # the envelope's own contact, nothing more
    too_big = PAPER.with_(**{"fillets.fs_root": 0.7})  # 0.245 mm: past the sized 0.164 mm
    c_big, _ = fs_root_fillet_clearance(too_big, 0.7 * PAPER.m, cs=cs)
    assert c_big < -1e-3
    b_big = backlash(too_big, cs=cs, n_psi=72)
    # the one clearance also sees CS corners inside the fillet: at least as deep as the arc alone
    assert b_big.interferes and c_big - 1e-3 < b_big.j_min <= c_big + 1e-5
    r = check_design(too_big, cs=cs, n_psi=72)
    assert r.interferes


# --------------------------------------------------------------------------- the circular spline's fillets
def test_cs_fillets_are_exact_arcs_of_the_closing_and_opening():
    """cs_root fills every concave corner of the CS material (the pocket corners and the corner
    where the flank top meets the radial step) with an arc of that radius; cs_tip rounds the tip
    corners; nothing else moves."""
    from swgcad.geometry.offset import loop_distance

    base = cs_curve(PAPER)
    d = PAPER.with_(**{"fillets.cs_root": 0.1, "fillets.cs_tip": 0.05})
    c = cs_curve(d)
    P = list(c.pitch)
    lab = [s.label for s in P]
    # the tip lands end in tip fillets, the root land in pocket fillets, each of its radius
    assert lab[0] == lab[-1] == "CS tip land" and lab[1] == lab[-2] == "fillet"
    assert P[1].radius == pytest.approx(0.05 * PAPER.m) and P[-2].radius == pytest.approx(0.05 * PAPER.m)
    k = lab.index("CS root land")
    assert lab[k - 1] == lab[k + 1] == "fillet"
    assert P[k - 1].radius == pytest.approx(0.1 * PAPER.m) and P[k + 1].radius == pytest.approx(0.1 * PAPER.m)
    # every piece is G1 with the next where a fillet is involved
    from swgcad.manufacture.wire_edm import _turn

    for a, b in zip(P, P[1:]):
        if "fillet" in (a.label, b.label):
            assert abs(_turn(a, b)) < 1e-6, (a.label, b.label)
    # far from the corners the filleted CS is the conjugate one, within the arc spline's 0.01 µm
    th = np.linspace(0.0, math.pi / base.z, 4001)
    dR = np.abs(c.height(th)[0] - base.height(th)[0])
    assert np.median(dR) < 1e-5
    # the knots of R(Θ) lie on the exact pitch
    from swgcad.geometry.frames import polar_point

    P = polar_point(c.radius[1:-1], c.theta[1:-1])
    assert loop_distance(list(c.pitch), P).max() < 1e-7


@pytest.mark.cad
def test_cs_fillets_in_the_brep_are_tangent_and_match_the_analysis():
    """The B-rep's CS pitch: the conjugate B-spline trimmed, fillet arcs G1 to it and to the lands
    (edge tangents at every joint), within 0.05 µm of the analysed CS."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.BRepTools import BRepTools_WireExplorer
    from OCP.GeomAbs import GeomAbs_BSplineCurve
    from OCP.gp import gp_Pnt, gp_Vec
    from OCP.TopAbs import TopAbs_REVERSED

    from swgcad.cad.csring import filleted_pitch
    from swgcad.geometry.offset import loop_distance
    from swgcad.meshing.conjugate import solve
    from swgcad.meshing.cs import curve_from_solve, filleted

    d = PAPER.with_(**{"fillets.cs_root": 0.1, "fillets.cs_tip": 0.05})
    sol = solve(d)
    exact = filleted(curve_from_solve(sol), d).pitch
    pitch, _, _ = filleted_pitch(sol, list(exact))
    # the pitch's polygon lies on the exact filleted pitch
    P = pitch.polygon(2e-5)[: len(pitch.polygon(2e-5)) // sol.z]
    assert loop_distance(list(exact), P).max() < 5e-5
    # G1 at the joints next to a fillet: walk one pitch of the wire's edges
    wire = pitch.wire()
    ex = BRepTools_WireExplorer(wire)
    edges = []
    while ex.More() and len(edges) < 2 * len(pitch.pieces):
        c = BRepAdaptor_Curve(ex.Current())
        p0, v0, p1, v1 = gp_Pnt(), gp_Vec(), gp_Pnt(), gp_Vec()
        c.D1(c.FirstParameter(), p0, v0)
        c.D1(c.LastParameter(), p1, v1)
        if ex.Current().Orientation() == TopAbs_REVERSED:
            v0, v1 = v1.Reversed(), v0.Reversed()
        edges.append((v0, v1, c.GetType()))
        ex.Next()
    angles = [e0[1].Angle(e1[0]) for e0, e1 in zip(edges, edges[1:])]
    at_flank = [a for a, (e0, e1) in zip(angles, zip(edges, edges[1:])) if GeomAbs_BSplineCurve in (e0[2], e1[2])]
    # with both fillets every corner of the pitch is rounded: every joint is G1, the B-spline flank's
    # too (it is interpolated with the fillets' end tangents)
    assert len(at_flank) >= 4
    assert max(angles) < 1e-6, angles


@pytest.mark.cad
def test_the_fs_root_fillet_in_the_brep_is_tangent():
    """Edge tangents of the flexspline's B-rep wire: G1 (≤ 1e-9 rad) at both ends of every fillet."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.BRepTools import BRepTools_WireExplorer
    from OCP.gp import gp_Pnt, gp_Vec
    from OCP.TopAbs import TopAbs_REVERSED

    from swgcad.cad.parts import _segments_wire

    d = PAPER.with_(**{"fillets.fs_root": 0.4})
    segs = fs_ring_segments(d)
    wire = _segments_wire(segs, "flexspline")
    ex = BRepTools_WireExplorer(wire)
    edges = []
    while ex.More() and len(edges) < 30:
        c = BRepAdaptor_Curve(ex.Current())
        p0, v0, p1, v1 = gp_Pnt(), gp_Vec(), gp_Pnt(), gp_Vec()
        c.D1(c.FirstParameter(), p0, v0)
        c.D1(c.LastParameter(), p1, v1)
        if ex.Current().Orientation() == TopAbs_REVERSED:
            v0, v1 = v1.Reversed(), v0.Reversed()
        r = c.Circle().Radius() if c.GetType().name == "GeomAbs_Circle" else None
        edges.append((v0, v1, r))
        ex.Next()
    joints = [(e0[1].Angle(e1[0]), e0[2], e1[2]) for e0, e1 in zip(edges, edges[1:])]
    rf = 0.4 * PAPER.m
    at_fillet = [a for a, r0, r1 in joints if min(abs((r0 or 0) - rf), abs((r1 or 0) - rf)) < 1e-9]
    assert len(at_fillet) >= 4 and max(at_fillet) < 1e-9, joints


@pytest.mark.slow
def test_the_cs_root_fillet_is_sized_by_the_clearance_and_needs_an_allowance():
    """An envelope CS has no room for a root fillet (the flank-top corner is where the FS tip corner
    ends its contact); with a 10 µm flank allowance the sized fillet keeps the margin."""
    from swgcad.analysis.fillets import largest_cs_root_fillet
    from swgcad.tolerances import tolerances

    eps = tolerances(PAPER).clear_mm
    s0 = largest_cs_root_fillet(PAPER)
    assert s0.coefficient < 0.01 and s0.clearance_mm >= -eps
    d = PAPER.with_(**{"analysis.flank_allowance_um": 10.0})
    s1 = largest_cs_root_fillet(d)
    margin = FILLET_MARGIN_M * PAPER.m
    assert s1.coefficient > 0.5 and s1.clearance_mm >= margin - eps
    # one resolution step more and the margin is gone
    from swgcad.analysis.backlash import backlash

    more = d.with_(**{"fillets.cs_root": s1.coefficient + 0.01})
    assert backlash(more, cs=cs_curve(more), n_psi=8).j_min_exact < margin - eps
    assert s1.limit == "margin"


def test_a_cs_fillet_that_rounds_away_the_flank_is_refused():
    for key in ("fillets.cs_tip", "fillets.cs_root"):
        with pytest.raises(ParameterError, match=key.replace(".", r"\.") + ".*flank"):
            cs_curve(PAPER.with_(**{key: 2.0}))


def test_a_fillet_below_the_least_is_refused_not_degenerate():
    with pytest.raises(ParameterError, match=r"fillets\.fs_root.*at least"):
        PAPER.with_(**{"fillets.fs_root": 1e-200})
    with pytest.raises(ParameterError, match=r"fillets\.cs_tip.*at least"):
        PAPER.with_(**{"fillets.cs_tip": 1e-5})


def _bisected_largest(design, tol):
    """The largest fitting fillet by plain bisection on root_fillet: the reference."""
    g = design.geometry()
    lo, hi = 0.0, g.rho_f
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if isinstance(root_fillet(g, design.r_m, design.gear.z_flex, mid), str) else (mid, hi)
    return lo


def _random_designs(n, seed):
    from swgcad.strength.reduced_fit import sample_designs

    return [PAPER, preset("paper-initial"), *sample_designs(PAPER, n, seed)]


def test_the_fit_margin_is_non_negative_exactly_where_the_fillet_fits():
    """root_fillet_margin ≥ 0 ⟺ root_fillet fits, over radii 0 … 1.05·ρ_f on random designs,
    but for the limit θ ≤ θ_D it leaves out (it binds only at r → 0); ρ_f itself does not fit."""
    from swgcad._dca import root_fillet_margin

    seen = set()
    for d in _random_designs(24, 31):
        g, z = d.geometry(), d.gear.z_flex
        for r in np.r_[np.linspace(0.0, 1.05 * g.rho_f, 301), g.rho_f]:
            fit = root_fillet(g, d.r_m, z, r)
            m = root_fillet_margin(g, d.r_m, z, r)
            assert math.isfinite(m)
            if isinstance(fit, str):
                seen.add(fit.split(";")[0].split(":")[0][:40])
                assert m < 0 or "concave side of the root corner D" in fit, (d.name, r, fit, m)
            else:
                assert m >= 0, (d.name, r, m)
    assert len(seen) >= 2  # more than one limit was met on the way


@pytest.mark.parametrize("rtol", [1e-6, 1e-12])
def test_the_largest_fitting_fillet_is_the_bisections_and_fits(rtol):
    """Brent on the margin gives the bisection's largest fillet to rtol·ρ_f (and 1e-11·ρ_f: the
    fit's own conditions are that noisy at the boundary), from the side that fits."""
    from swgcad.analysis.fillets import _largest_fitting

    for d in _random_designs(12, 32):
        g = d.geometry()
        r = _largest_fitting(d, rtol)
        ref = _bisected_largest(d, 1e-15 * g.rho_f)
        assert not isinstance(root_fillet(g, d.r_m, d.gear.z_flex, r), str)
        assert abs(r - ref) <= (rtol + 1e-11) * g.rho_f
        assert isinstance(root_fillet(g, d.r_m, d.gear.z_flex, ref + (2 * rtol + 1e-10) * g.rho_f), str)


def test_the_outlines_normals_are_the_exact_turned_tangent():
    """points_normals: unit, outward (away from the tooth's material), the central difference of
    points() to 1e-6 away from the joints, the chord's normal across the tip corner A."""
    for d in (PAPER, PAPER.with_(**{"fillets.fs_root": 0.3})):
        fs = FsOutline(flex_tooth(d))
        u = np.linspace(0.0, fs.length, 4001)
        p, n = fs.points_normals(u)
        np.testing.assert_array_equal(p, fs.points(u))
        np.testing.assert_allclose(np.hypot(n[:, 0], n[:, 1]), 1.0, atol=1e-14)
        h = 1e-5 * fs.length
        inner = (u > h) & (u < fs.length - h) & (np.abs(u[:, None] - fs.breaks).min(axis=1) > 2 * h)
        t = fs.points(u[inner] + h) - fs.points(u[inner] - h)
        t /= np.hypot(t[:, 0], t[:, 1])[:, None]
        np.testing.assert_allclose(n[inner], np.stack([t[:, 1], -t[:, 0]], axis=1), atol=1e-6)
        # outward: radially out of the gear on the root and tip lands (centre (0, −r_m) in S1),
        # towards +x (the tooth space) on the right flank's line
        seg = np.array(fs.labels)[fs.segment_of(u)]
        radial = p - np.array([0.0, -d.r_m])
        lands = np.isin(seg, ["root land", "tip land"])
        assert np.all(np.einsum("ij,ij->i", n[lands], radial[lands]) > 0.999 * np.hypot(*radial[lands].T))
        assert np.all(n[seg == "line", 0] > 0.5)
        # the tip corner A: the chord across it
        a = fs.breaks[-2]
        c = fs.points(np.array([a + 1e-7 * fs.length])) - fs.points(np.array([a - 1e-7 * fs.length]))
        c /= np.hypot(*c[0])
        np.testing.assert_allclose(fs.normals(np.array([a]))[0], [c[0, 1], -c[0, 0]], atol=1e-12)
        assert fs.points_normals(0.3)[1].shape == (2,)
