import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from swgcad import ParameterError
from swgcad.geometry.profile import Arc, Line, flex_tooth, sample_segment
from swgcad.params import Design, Gear, Tooth, preset

# SPEC.md §3 reference values: initial / optimized
REF = {
    "paper-initial": dict(r_m=27.3350, y_p=0.6650, la=0.6025, ea=0.1971, lf=0.9951, ef=0.2735, tA=37.236,
                          tD=40.687, l1=0.2244, l2=0.2743, l3=0.6007, xA=0.1792, xD=0.4204),
    "paper-optimized": dict(r_m=27.3458, y_p=0.6542, la=0.6577, ea=0.2076, lf=0.9814, ef=0.2706, tA=34.587,
                            tD=39.646, l1=0.2098, l2=0.2599, l3=0.5724, xA=0.1894, xD=0.4120),
}  # fmt: skip


@pytest.mark.parametrize("name", sorted(REF))
def test_reference_values(name):
    d = preset(name)
    g, m, r = d.geometry(), d.m, REF[name]
    got = dict(r_m=d.r_m, y_p=d.y_p, la=g.l_a / m, ea=g.e_a / m, lf=g.l_f / m, ef=g.e_f / m,
               tA=math.degrees(g.theta_A), tD=math.degrees(g.theta_D), l1=g.l1, l2=g.l2, l3=g.l3, xA=g.x_A, xD=g.x_D)  # fmt: skip
    for k, v in r.items():
        # SPEC gives 4 decimals (3 for the angles in degrees): compare within half a unit of the last digit
        tol = 5e-4 if k in ("tA", "tD") else 5e-5
        assert got[k] == pytest.approx(v, abs=tol), k


def test_flank_ends_and_breakpoints(paper):
    t = flex_tooth(paper)
    g = t.geometry
    xy, n = t.points([0.0, g.l1, g.l2, g.l3])
    np.testing.assert_allclose(xy[0], g.A, atol=1e-14)
    np.testing.assert_allclose(xy[1], g.B, atol=1e-14)
    np.testing.assert_allclose(xy[2], g.C, atol=1e-14)
    np.testing.assert_allclose(xy[3], g.D, atol=1e-14)
    assert xy[0, 1] == pytest.approx(paper.y_p + paper.h_a, abs=1e-14)
    assert xy[3, 1] == pytest.approx(paper.y_p - paper.h_f, abs=1e-14)


def test_segments_exact_primitives(paper):
    t = flex_tooth(paper)
    segs = t.right_flank()
    assert [type(s) for s in segs] == [Arc, Line, Arc]
    for s in segs:
        if isinstance(s, Arc):
            for p in (s.start, s.mid, s.end):
                assert math.dist(p, s.center) == pytest.approx(s.radius, abs=1e-14)
    # outline closes: each segment starts where the previous ended, and pitch is 2π/z
    out = t.outline()
    for a, b in zip(out[:-1], out[1:]):
        assert math.dist(a.end, b.start) < 1e-12
    a0 = math.atan2(out[0].start[0], out[0].start[1] + t.r_m)
    a1 = math.atan2(out[-1].end[0], out[-1].end[1] + t.r_m)
    assert a0 - a1 == pytest.approx(2 * math.pi / t.z, abs=1e-13)


def test_ring_outline_has_z_teeth(paper):
    t = flex_tooth(paper)
    ring = t.ring_points(20, 4)
    R = np.hypot(ring[:, 0], ring[:, 1])
    tip = R > t.tip_radius - 1e-9
    # count runs of tip points around the ring
    runs = np.count_nonzero(tip & ~np.roll(tip, 1))
    assert runs == paper.gear.z_flex
    assert R.max() == pytest.approx(t.tip_radius, abs=1e-12)
    assert R.min() == pytest.approx(t.root_radius, abs=1e-12)


# ----------------------------------------------------------------------------- properties
tooth_box = st.builds(
    Tooth,
    addendum=st.floats(0.3, 1.0),
    clearance=st.floats(0.05, 0.5),
    rho_convex=st.floats(0.6, 4.0),
    rho_concave=st.floats(0.6, 4.0),
    line_height=st.floats(0.0, 0.5),
    profile_angle_deg=st.floats(0.0, 30.0),
    pitch_thickness=st.floats(1.2, 1.95),
    line_position=st.floats(0.0, 1.0),
)
gear_box = st.tuples(st.floats(0.1, 3.0), st.integers(30, 200).map(lambda z: 2 * z), st.floats(0.5, 4.0))


def _design(gear, tooth):
    module, z, rim = gear
    try:
        return Design(gear=Gear(module_mm=module, z_flex=z, z_circ=z + 2, rim_coeff=rim), tooth=tooth)
    except ParameterError:
        assume(False)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(gear_box, tooth_box)
def test_flank_is_c1_with_unit_normals_perpendicular_to_tangent(gear, tooth):
    t = flex_tooth(_design(gear, tooth))
    g = t.geometry
    eps = 1e-9 * g.l3
    for sb in (g.l1, g.l2):
        xy, n = t.points([sb - eps, sb + eps])
        assert np.linalg.norm(xy[0] - xy[1]) <= 2 * eps * (1 + 1e-9) + 1e-13  # C0: no gap beyond the step
        assert np.linalg.norm(n[0] - n[1]) < 1e-6  # C1: normals (hence tangents) agree
    s = np.linspace(0, g.l3, 301)
    xy, n = t.points(s)
    assert np.all(np.isfinite(xy)) and np.all(np.isfinite(n))
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-14)
    h = 1e-7 * g.l3
    si = s[1:-1]
    tangent = (t.points(si + h)[0] - t.points(si - h)[0]) / (2 * h)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    assert np.max(np.abs(np.sum(tangent * n[1:-1], axis=1))) < 1e-6
    # arc-length parameterisation: |dr/ds| = 1
    sp = np.linalg.norm(np.diff(xy, axis=0), axis=1) / np.diff(s)
    assert np.max(np.abs(sp - 1)) < 1e-4
    # outward normal points away from the tooth axis (right flank, x > 0 side)
    assert np.all(n[:, 0] > 0)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(gear_box, tooth_box)
def test_outline_symmetric_closed_no_nan(gear, tooth):
    t = flex_tooth(_design(gear, tooth))
    pts = t.outline_points(40, 6)
    assert np.all(np.isfinite(pts))
    # mirror symmetry about the tooth axis: the set of points maps onto itself
    mirrored = pts * np.array([-1.0, 1.0])
    from scipy.spatial import cKDTree

    d, _ = cKDTree(np.vstack([pts, t.outline()[-1].end])).query(mirrored)
    assert d.max() < 1e-9
    # top land and half-width function agree with the flank
    g = t.geometry
    y = np.linspace(g.D[1], g.A[1], 50)
    xw = t.half_width(y)
    assert np.all(np.isfinite(xw))
    s = np.linspace(0, g.l3, 400)
    xy, n = t.points(s)
    # x(y) is ill-conditioned where the flank turns horizontal (θ_A → 90°): skip those samples
    ok = n[:, 0] > 1e-3
    np.testing.assert_allclose(t.half_width(xy[ok, 1]), xy[ok, 0], atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(
    st.sampled_from(["addendum", "clearance", "rho_convex", "rho_concave", "line_height", "profile_angle_deg",
                     "pitch_thickness", "line_position"]),
    st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.just(-1.0), st.just(1e9)),
)  # fmt: skip
def test_outside_the_box_is_an_error_never_a_silent_answer(field, value):
    try:
        d = preset("paper-initial").with_(**{f"tooth.{field}": value})
    except ParameterError as err:
        # either the field's own range, or a §3 bound that names the coefficient to change
        assert err.field.startswith("tooth.") and "not allowed" in str(err)
        return
    # accepted: then the profile must be a real one
    t = flex_tooth(d)
    xy, n = t.points(np.linspace(0, t.length, 50))
    assert np.all(np.isfinite(xy)) and t.geometry.x_A > 0


def test_sample_segment_arc_goes_through_mid():
    a = Arc((0.0, 0.0), 1.0, (1.0, 0.0), (0.0, -1.0), (-1.0, 0.0))  # clockwise half circle
    pts = sample_segment(a, 5)
    assert np.all(pts[1:, 1] < 0)
