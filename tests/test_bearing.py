"""The wave generator's bearing: its load from the tooth loads, its life and the torque it rates
(swgcad.strength.bearing, issue 14 §5 and §6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swgcad.analysis.backlash import flank_grid
from swgcad.analysis.outlines import FsOutline
from swgcad.errors import ParameterError
from swgcad.geometry.profile import flex_tooth
from swgcad.meshing.cs import cs_curve
from swgcad.meshing.kinematics import kinematics
from swgcad.params import Design, Gear
from swgcad.strength import bearing as B
from swgcad.strength.loadshare import LoadSharing, load_sharing

PAPER = Design()
SIZE20 = Design(name="size20-ratio100", gear=Gear(module_mm=0.25, z_flex=200, z_circ=202, face_width_mm=8.0))


@pytest.fixture(scope="module")
def size20():
    return load_sharing(SIZE20, 40.0, n_psi=12, psi_span="pitch")


def _hand(push, lobe, loads):
    W, Z = loads.shape
    one = np.ones((W, Z))
    return LoadSharing(1.0, np.zeros(W), np.zeros((W, Z)), 0 * one, one, one, loads, np.zeros(W),
                       np.zeros(W, dtype=np.int64), {"E_MPa": 205_000.0}, push, lobe)  # fmt: skip


def test_lobe_loads_by_hand():
    """Two teeth on lobe 0 pushing down-left and down-right, one on lobe 1: the vector sums plus
    the rim's spring-back along the major axis."""
    push = np.array([[[-0.3, -0.4], [0.3, -0.4], [0.0, -0.5]]])
    lobe = np.array([[0, 0, 1]], dtype=np.int8)
    loads = np.array([[100.0, 50.0, 80.0]])
    R = B.lobe_loads(SIZE20, _hand(push, lobe, loads))
    sb = B.rim_spring_back_N(SIZE20, 205_000.0)
    assert R[0, 0] == pytest.approx(math.hypot(-30 + 15, -40 - 20 - sb), rel=1e-12)
    assert R[0, 1] == pytest.approx(40 + sb, rel=1e-12)


def test_rim_spring_back_is_roarks_two_point_load():
    g = SIZE20.gear
    EI = 205_000.0 * g.face_width_mm * g.rim_mm**3 / 12
    # Roark: the diameter along two opposite loads P shortens by 0.1488·P·R³/(EI); here 2·w0
    P = B.rim_spring_back_N(SIZE20, 205_000.0)
    assert 0.1488 * P * SIZE20.r_m**3 / EI == pytest.approx(2 * SIZE20.u0, rel=2e-4)


def test_the_push_is_the_tooth_loads_part_along_the_neutral_curves_normal(size20):
    """Against a recomputation by other means: the deformed neutral curve's normal from finite
    differences of the curve at that instant (not the pose's angle β), and the contact normal from
    finite differences of the FS outline at the clearance's own contact point."""
    kin = kinematics(SIZE20)
    fs = FsOutline(flex_tooth(SIZE20))
    fg = flank_grid(SIZE20, cs_curve(SIZE20), 721)
    gphi, u_right = fg.phi, fg.u_mm
    loaded = size20.load_N > 0
    assert loaded.sum() > 100
    w_idx, k_idx = np.nonzero(loaded)
    phi = size20.phi[w_idx, k_idx]
    phi1 = kin.phi1_of_phi(phi)
    h = 1e-6
    _, ox, oy = kin.pose(phi1)
    shift = phi1 - np.arctan2(ox, oy)  # the FS's turn at this instant: the tooth sits at φ1 − shift
    o = lambda a: kin.curve.r(a)[:, None] * np.stack([np.sin(a - shift), np.cos(a - shift)], axis=-1)  # noqa: E731
    tangent = o(phi1 + h) - o(phi1 - h)
    tangent /= np.linalg.norm(tangent, axis=-1, keepdims=True)
    outward = np.stack([-tangent[:, 1], tangent[:, 0]], axis=-1)  # φ1 runs clockwise: turned by +90°
    outward *= np.sign(np.sum(outward * o(phi1), axis=-1))[:, None]
    push = size20.wg_push[w_idx, k_idx]
    mag = np.linalg.norm(push, axis=-1)
    # along the curve's normal, inward
    np.testing.assert_allclose(push / mag[:, None], -outward, atol=1e-6)
    # its size: the contact normal's part along that normal (tooth frame: the y axis)
    j = np.array([np.argmin(np.abs(gphi - p)) for p in phi])
    u = u_right[j]
    du = 1e-5
    t1 = fs.points(u + du) - fs.points(u - du)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    # n = t turned by 90°: n_y = ∓t_x (7e-6 where the contact is the tip corner, whose normal the
    # differences over ±du and over the implementation's smaller step average differently)
    np.testing.assert_allclose(mag, np.abs(t1[:, 0]), atol=2e-5)
    # the DCA flank's pressure angles: the push is a fraction of the load
    assert 0.1 < mag.min() and mag.max() < 0.95


def test_both_torque_signs_load_the_bearing_alike(size20):
    """The mirror image (SPEC §2): the left flanks at ψ load the WG as the right flanks at −ψ,
    which over one phase period is the same WG angles in reverse order."""
    left = B.lobe_loads(SIZE20, load_sharing(SIZE20, -40.0, n_psi=12, psi_span="pitch"))
    right = B.lobe_loads(SIZE20, size20)
    np.testing.assert_allclose(left[0], right[0], rtol=1e-9)
    np.testing.assert_allclose(left[1:], right[1:][::-1], rtol=1e-9)
    assert np.ptp(right[:, 0]) > 1.0  # the order is seen


def test_lobe_loads_at_another_torque_are_the_load_sharing_there(size20):
    at20 = load_sharing(SIZE20, 20.0, n_psi=12, psi_span="pitch")
    np.testing.assert_allclose(B.lobe_loads(SIZE20, size20, 20.0), B.lobe_loads(SIZE20, at20), rtol=1e-9)
    # no torque: the spring-back alone
    np.testing.assert_allclose(B.lobe_loads(SIZE20, size20, 0.0), B.rim_spring_back_N(SIZE20, 205_000.0), rtol=1e-12)


def test_life_formula(size20):
    life = B.bearing_life(SIZE20, size20, 5000.0, 2000.0)
    R = B.lobe_loads(SIZE20, size20)
    P = np.mean(R**3) ** (1 / 3)
    assert life.P_N == pytest.approx(P, rel=1e-12)
    assert R.min() < P < R.max()
    n_rel = 2000.0 * 202 / 200  # the rings relative to each other, CS fixed
    assert life.l10_hours == pytest.approx((5000.0 / P) ** 3 * 1e6 / 2 / (60 * n_rel), rel=1e-12)
    assert life.settings["bearing_relative_speed_rpm"] == pytest.approx(n_rel)


def test_rated_torque_is_the_life_requirement_met_exactly(size20):
    T, life = B.bearing_rated_torque(SIZE20, size20, 5000.0, 2000.0, 7000.0)
    assert life.l10_hours >= 7000.0
    assert life.l10_hours == pytest.approx(7000.0, rel=1e-7)
    assert B.bearing_life(SIZE20, size20, 5000.0, 2000.0, 1.001 * T).l10_hours < 7000.0
    # P ∝ C at a given life, and the load grows about in proportion to T: twice the rating,
    # about twice the torque
    T2, _ = B.bearing_rated_torque(SIZE20, size20, 2 * 5000.0, 2000.0, 7000.0)
    assert 1.8 < T2 / T < 2.1
    # the load sharing's torque sign does not matter
    left = load_sharing(SIZE20, -40.0, n_psi=12, psi_span="pitch")
    assert B.bearing_rated_torque(SIZE20, left, 5000.0, 2000.0, 7000.0)[0] == pytest.approx(T, rel=1e-8)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"C_N": 0.0}, "C_N"), ({"C_N": math.nan}, "C_N"), ({"n_rpm": -5.0}, "n_rpm"), ({"life_hours": 0.0}, "life_hours"),
     ({"n_rpm": "fast"}, "n_rpm")],
)  # fmt: skip
def test_bad_bearing_input_is_refused(size20, kwargs, name):
    args = {"C_N": 5000.0, "n_rpm": 2000.0, "life_hours": 7000.0, **kwargs}
    with pytest.raises(ParameterError, match=name):
        B.bearing_rated_torque(SIZE20, size20, args["C_N"], args["n_rpm"], args["life_hours"])


def test_a_load_sharing_without_directions_is_refused():
    one = np.ones((1, 2))
    bare = LoadSharing(1.0, np.zeros(1), one, one, one, one, one, np.zeros(1), np.zeros(1, dtype=np.int64))
    with pytest.raises(ParameterError, match="wg_push"):
        B.lobe_loads(SIZE20, bare)
    with pytest.raises(ParameterError, match="LoadSharing"):
        B.lobe_loads(SIZE20, "loads")  # type: ignore[arg-type]


def test_the_catalogue_table():
    rows = list(B.BEARINGS.values())
    assert len(rows) >= 20 and all(r.name.startswith("618") for r in rows)
    assert [r.D_mm for r in rows] == sorted(r.D_mm for r in rows)
    for r in rows:  # series 18: a thin section, a quarter of D at most; ratings positive
        assert 0 < r.d_mm < r.D_mm and (r.D_mm - r.d_mm) / 2 <= 0.25 * r.D_mm and r.C_N > 0 and r.C0_N > 0
        assert "URB" in r.source
    assert B.BEARINGS["61807"].C_N == 4000.0 and B.BEARINGS["61807"].D_mm == 47.0


def test_auto_picks_the_largest_bearing_that_fits_the_bore():
    assert B.fs_bore_mm(SIZE20) == pytest.approx(2 * SIZE20.r_m - SIZE20.gear.rim_mm)
    for d, name in ((SIZE20, "61807"), (PAPER, "61808")):
        b = B.wg_bearing(d)
        assert b.name == name and b.D_mm <= B.fs_bore_mm(d)
        bigger = [r for r in B.BEARINGS.values() if r.D_mm > b.D_mm]
        assert bigger and bigger[0].D_mm > B.fs_bore_mm(d)
    assert B.wg_bearing(PAPER, "61806").name == "61806"
    with pytest.raises(ParameterError, match="FS bore"):
        B.wg_bearing(SIZE20, "61808")
    with pytest.raises(ParameterError, match="auto or one of"):
        B.wg_bearing(SIZE20, "6205")
    tiny = Design(gear=Gear(module_mm=0.05, z_flex=160, z_circ=162, face_width_mm=2.0))
    with pytest.raises(ParameterError, match="give its C"):
        B.wg_bearing(tiny)


def test_the_rating_record(size20):
    rec = B.wg_bearing_rating(SIZE20, size20)
    T, life = B.bearing_rated_torque(SIZE20, size20, 4000.0, 2000.0, 7000.0)
    assert rec["rated_torque_Nm"] == T and rec["P_at_rated_N"] == life.P_N
    assert rec["static_factor_at_rated"] == pytest.approx(3250.0 / life.max_lobe_load_N)
    own = B.wg_bearing_rating(SIZE20, size20, C_N=8000.0, n_rpm=1000.0, life_hours=20_000.0)
    assert own["bearing"]["name"] == "given" and own["static_factor_at_rated"] is None
    assert own["rated_torque_Nm"] == B.bearing_rated_torque(SIZE20, size20, 8000.0, 1000.0, 20_000.0)[0]
    lines = B.wg_bearing_lines(rec)
    assert "61807" in lines[0] and "the catalogue's rated speed" in lines[0] and f"{T:.4g} N·m" in lines[1]


def test_the_life_curve_is_the_life_at_each_torque(size20):
    T = np.array([0.0, 5.0, 40.0, 80.0])
    hours = B.life_curve(SIZE20, size20, 4000.0, 2000.0, T)
    for t, h in zip(T, hours, strict=True):
        assert h == pytest.approx(B.bearing_life(SIZE20, size20, 4000.0, 2000.0, t).l10_hours, rel=1e-12)
    assert np.all(np.diff(hours) < 0)
    with pytest.raises(ParameterError, match="torques_Nm"):
        B.life_curve(SIZE20, size20, 4000.0, 2000.0, [-1.0])


@pytest.mark.parametrize("teeth", [(200, 202), (161, 163)])
def test_each_tooth_is_on_the_lobe_whose_major_axis_it_is_near(teeth):
    """The lobe of every engaged tooth against its undeformed angle computed here: tooth k sits at
    2πk/z1 − (z2/z1)·ψ (CS fixed, SPEC §2), lobe 0 within ±90° of the major axis at 0, lobe 1 of
    the one at 180°; both lobes carry teeth."""
    z1, z2 = teeth
    d = SIZE20.with_(**{"gear.z_flex": z1, "gear.z_circ": z2})
    ls = load_sharing(d, 40.0, n_psi=5, psi_span="pitch")
    k = np.arange(z1)
    angle = 2 * math.pi * k[None, :] / z1 - (z2 / z1) * ls.psi[:, None]
    near0 = np.cos(angle) > 0
    engaged = np.isfinite(ls.gap_mm)
    assert np.all((ls.lobe == 0)[engaged] == near0[engaged])
    loaded = ls.load_N > 0
    assert (loaded & (ls.lobe == 0)).sum() > 10 and (loaded & (ls.lobe == 1)).sum() > 10
    if z1 % 2 == 0:  # an even ring is symmetric under the half turn: both lobes alike
        R = B.lobe_loads(d, ls)
        np.testing.assert_allclose(R[:, 0], R[:, 1], rtol=1e-9)


def test_a_bearing_too_weak_for_the_spring_back_rates_zero_and_says_so(size20):
    rec = B.wg_bearing_rating(SIZE20, size20, C_N=10.0)
    assert rec["rated_torque_Nm"] == 0.0 and not rec["meets_life"] and rec["life_at_rated_h"] < 7000.0
    assert "spring-back alone" in B.wg_bearing_lines(rec)[1]
    named = B.wg_bearing_rating(SIZE20, size20, bearing="61806")
    assert named["meets_life"] and "as asked" in B.wg_bearing_lines(named)[0]
    line = B.wg_bearing_lines(B.wg_bearing_rating(SIZE20, size20))[0]
    assert "the largest series-18" in line and "fills only" not in line  # 47 mm in a 48.6 mm bore
    small = B.wg_bearing_lines(B.wg_bearing_rating(SIZE20, size20, bearing="61805"))[0]
    assert "fills only 76% of the bore" in small  # 37 mm in 48.55 mm
    with pytest.raises(ParameterError, match="bearing"):
        B.wg_bearing_rating(SIZE20, size20, bearing="61806", C_N=5000.0)


def test_the_ratings_equivalent_load_is_the_lobe_loads_cube_mean(size20):
    """The root finding's P(T) (the teeth that can load below a cap, lobe sums by bincount) is
    the cube mean of lobe_loads at every torque, also above the cap it started with."""
    P = B._EquivalentLoad(SIZE20, size20)
    assert P.of_own_loads() == pytest.approx(B._equivalent(B.lobe_loads(SIZE20, size20)), rel=1e-12)
    P.raise_cap(30.0)
    for T in (0.0, 1.0, 12.5, 30.0, 55.0, 400.0):
        assert P(T) == pytest.approx(B._equivalent(B.lobe_loads(SIZE20, size20, T)), rel=1e-12)
    assert P.capped.cap_Nm >= 400.0


@pytest.mark.parametrize("C", [4000.0, 40_000.0, 600.0])
def test_the_life_rating_is_a_bisection_on_the_public_life(size20, C, monkeypatch):
    """life_rated_torque (false position on the fast P) against a plain bisection on bearing_life
    itself: the same torque to 1e-9, and its life meets the requirement.  The Illinois step keeps
    it to a few evaluations of P (7 measured; a wrong step factor took 27–70)."""
    req = 7000.0
    calls = []
    real_call = B._EquivalentLoad.__call__
    monkeypatch.setattr(B._EquivalentLoad, "__call__", lambda self, T: calls.append(T) or real_call(self, T))

    def ok(T):
        return B.bearing_life(SIZE20, size20, C, 2000.0, T).l10_hours >= req

    lo, hi = 0.0, 1.0
    while ok(hi):
        lo, hi = hi, 2 * hi
    while hi - lo > 1e-11 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    T = B.life_rated_torque(SIZE20, size20, C, 2000.0, req)
    assert T == pytest.approx(lo, rel=2e-9)
    assert 2 <= len(calls) <= 10
    assert ok(T)
    assert B.life_rated_torque(SIZE20, size20, C, 2000.0, req, rtol=1e-6) == pytest.approx(lo, rel=2e-6)
