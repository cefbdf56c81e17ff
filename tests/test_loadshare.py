"""Load sharing, wind-up and torsional stiffness (swgcad.strength.loadshare, issue 14 §3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swgcad.errors import ParameterError
from swgcad.geometry.frames import apply_pose, rotate_cw
from swgcad.meshing.kinematics import kinematics
from swgcad.params import Design, Gear
from swgcad.strength import loadshare as ls
from swgcad.strength.loadshare import (
    CATALOGUE_CSF_20_100,
    catalogue_stiffness,
    default_compliance,
    load_sharing,
    stiffness_curve,
)

PAPER = Design()
# the class of a size-20 ratio-100 catalogue unit: pitch radius r1 = m·z1/2 = 25 mm
SIZE20 = Design(name="size20-ratio100", gear=Gear(module_mm=0.25, z_flex=200, z_circ=202, face_width_mm=8.0))


@pytest.fixture(scope="module")
def paper10():
    return load_sharing(PAPER, 10.0, n_psi=12)


def test_size20_design_is_the_catalogue_class():
    g = SIZE20.gear
    assert g.r1 == pytest.approx(25.0) and g.z_circ / (g.z_circ - g.z_flex) == 101  # CS fixed: 200/2 = 100
    assert g.z_flex / (g.z_circ - g.z_flex) == 100


@pytest.mark.parametrize("torque", [10.0, 0.37, 55.0, -7.3])
def test_tooth_loads_sum_to_the_torque(torque):
    r = load_sharing(PAPER, torque, n_psi=8)
    np.testing.assert_allclose(r.torque_check_Nm, torque, rtol=1e-9, atol=0)
    assert np.all(r.load_N >= 0) and np.all(np.sign(r.theta_rad) == np.sign(torque))


def test_zero_torque_gives_zero_load_and_no_wind_up():
    r = load_sharing(PAPER, 0.0, n_psi=6)
    assert np.all(r.load_N == 0) and np.all(r.theta_rad == 0) and np.all(r.n_loaded == 0)


def test_zero_gaps_constant_compliance_split_in_proportion_to_the_arms():
    rng = np.random.default_rng(7)
    arm = rng.uniform(5.0, 25.0, (3, 9))
    gap = np.zeros_like(arm)
    comp = np.full_like(arm, 2e-6)
    theta = ls._solve(gap, arm, comp, np.array([4000.0]))[:, 0]
    F = ls._loads(gap, arm, comp, theta)
    np.testing.assert_allclose(F / arm, np.broadcast_to((F / arm)[:, :1], F.shape), rtol=1e-12)
    np.testing.assert_allclose((F * arm).sum(axis=1), 4000.0, rtol=1e-12)
    np.testing.assert_allclose(theta, 4000.0 * 2e-6 / (arm**2).sum(axis=1), rtol=1e-12)


def test_two_teeth_by_hand():
    # tooth 1 touches, tooth 2 has a 1 µm gap; k = a²/c = 1e8 and 4e8 N·mm/rad
    arm, gap, comp = np.array([[10.0, 20.0]]), np.array([[0.0, 1e-3]]), np.array([[1e-6, 1e-6]])
    # tooth 2 closes at θ = 5e-5 rad, where T = 1e8·5e-5 = 5000 N·mm
    th = ls._solve(gap, arm, comp, np.array([2500.0, 5000.0, 10000.0]))[0]
    np.testing.assert_allclose(th, [2.5e-5, 5e-5, 5e-5 + 5000.0 / 5e8], rtol=1e-12)


def test_max_load_and_its_inverse_by_hand():
    """Tooth 1 touches, tooth 2 has a 1 µm gap (the two-teeth case above, one WG angle): the
    largest load at a torque, and the torque that first puts a load on a tooth."""
    arm, gap, comp = np.array([[10.0, 20.0]]), np.array([[0.0, 1e-3]]), np.array([[1e-6, 1e-6]])
    r = ls.LoadSharing(1.0, np.zeros(1), np.zeros((1, 2)), gap, arm, comp, np.zeros((1, 2)), np.zeros(1),
                       np.zeros(1, dtype=np.int64))  # fmt: skip
    # below 5 N·m tooth 1 alone: F = a·θ/c = 10·(T/1e8)/1e-6 = T·1e-1 N per N·mm
    assert r.max_load_at(2.5) == pytest.approx(250.0, rel=1e-12)
    assert r.torque_at_max_load(250.0) == pytest.approx(2.5, rel=1e-12)
    # above it both: θ = 5e-5 + (T − 5000)/5e8; tooth 1 carries 10θ/1e-6, tooth 2 (20θ − 1e-3)/1e-6
    th = 5e-5 + 5000.0 / 5e8
    assert r.max_load_at(10.0) == pytest.approx(max(10 * th, 20 * th - 1e-3) / 1e-6, rel=1e-12)
    assert r.torque_at_max_load(r.max_load_at(10.0)) == pytest.approx(10.0, rel=1e-12)
    assert r.torque_at_max_load(0.0) == 0.0
    # a compliance of its own for each tooth: the inverse against a bisection of the forward map
    c2 = np.array([[1e-6, 3e-6]])
    r2 = ls.LoadSharing(1.0, np.zeros(1), np.zeros((1, 2)), gap, arm, c2, np.zeros((1, 2)), np.zeros(1),
                        np.zeros(1, dtype=np.int64))  # fmt: skip
    for F in (100.0, 1500.0, 4000.0):
        lo, hi = 0.0, 1e3
        for _ in range(200):
            lo, hi = (0.5 * (lo + hi), hi) if r2.max_load_at(0.5 * (lo + hi)) < F else (lo, 0.5 * (lo + hi))
        assert r2.torque_at_max_load(F) == pytest.approx(hi, rel=1e-9)
    # a WG angle where no tooth can carry load is refused, as by the solve
    nobody = ls.LoadSharing(1.0, np.zeros(2), np.zeros((2, 2)), np.array([[0.0, 1e-3], [np.inf, np.inf]]),
                            np.vstack([arm, arm]), np.vstack([comp, comp]), np.zeros((2, 2)), np.zeros(2),
                            np.zeros(2, dtype=np.int64))  # fmt: skip
    with pytest.raises(ParameterError, match="carry load"):
        nobody.torque_at_max_load(10.0)
    with pytest.raises(ParameterError, match="sign"):
        r.max_load_at(-1.0)
    with pytest.raises(ParameterError, match="load_N"):
        r.torque_at_max_load(math.nan)


@pytest.mark.parametrize("shape", ["cosine", "elliptical"])
@pytest.mark.parametrize("teeth", [(160, 162), (161, 163)])
@pytest.mark.parametrize("sign", [1, -1])
def test_the_tooth_phases_repeat_after_one_phase_period(shape, teeth, sign):
    """ψ + phase_period puts every tooth where another one was (the rows' gaps and arms are a
    permutation of each other); half of it does not: the span "pitch" samples distinct phases."""
    d = PAPER.with_(**{"wave_generator.shape": shape, "gear.z_flex": teeth[0], "gear.z_circ": teeth[1]})
    p = ls.phase_period(d)
    assert p == pytest.approx((2 * math.pi if teeth[0] % 2 == 0 else math.pi) / teeth[1])
    m = ls._mesh(d, np.array([0.3 * p, 1.3 * p, 0.8 * p]), sign, 121, None)

    def row(w):
        order = np.lexsort((m.arm[w], m.gap[w]))
        return m.gap[w][order], m.arm[w][order]

    for a, b in zip(row(0), row(1)):
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12)
    assert not np.allclose(row(0)[1], row(2)[1], rtol=1e-6)
    np.testing.assert_allclose(ls.wg_angles(d, 4, "pitch"), np.arange(4) * p / 4)
    with pytest.raises(ParameterError, match="psi_span"):
        ls.wg_angles(d, 4, "turn")


@pytest.mark.parametrize("name", ["paper", "narrow zone"])
def test_max_load_at_other_torques_is_a_fresh_solve_and_inverts_exactly(name):
    """On real gaps: F_max(T) from one load sharing equals a fresh load sharing at T, and its
    inverse returns T.  Where few teeth have zero clearance (a design of the optimizer's space)
    F_max grows far more slowly than T: the loads at 1 N·m do not scale."""
    from swgcad.strength.reduced_fit import sample_designs

    d = PAPER if name == "paper" else sample_designs(PAPER, 1, seed=5)[0]
    one = load_sharing(d, 1.0, n_psi=6)
    for T in (0.4, 37.3, 500.0):
        F = one.max_load_at(T)
        assert F == pytest.approx(load_sharing(d, T, n_psi=6).max_load_N, rel=1e-12)
        assert one.torque_at_max_load(F) == pytest.approx(T, rel=1e-9)
    ratio = (one.max_load_at(300.0) / 300.0) / one.max_load_N
    if name == "paper":  # the whole first-conjugate zone (38 teeth) at zero clearance
        assert 0.85 < ratio < 1.0
    else:  # 4–6 teeth at 1 N·m, 24 at 300 N·m
        assert int(one.n_loaded.max()) <= 8 and ratio < 0.3


def test_arm_is_the_closing_rate_of_the_wind_up():
    """a = n2·∂r2/∂φ at fixed CS, against a finite difference of the posed point."""
    kin = kinematics(PAPER)
    phi1 = np.array([0.05, 0.3, 0.6])
    xy = np.array([[0.25, 0.9], [0.3, 0.7], [0.2, 1.0]])
    n1 = np.array([[math.cos(0.6), math.sin(0.6)], [math.cos(0.2), math.sin(0.2)], [math.cos(0.4), math.sin(0.4)]])
    a = ls._arm(kin, phi1, xy, n1)
    h = 1e-7
    phi2 = kin.ratio * kin.phi(phi1)  # the CS held where it is
    p1 = kin.phi1_of_phi(kin.phi(phi1) + h)
    r = kin.curve.r(p1)
    gamma = p1 - phi2
    beta = gamma + np.arctan2(-kin.curve.dr(p1), r)
    moved = apply_pose(xy, beta, r * np.sin(gamma), r * np.cos(gamma))
    beta0, ox, oy = kin.pose(phi1)
    here = apply_pose(xy, beta0, ox, oy)
    fd = ((moved - here) * rotate_cw(n1, beta0)).sum(axis=-1) / h
    np.testing.assert_allclose(a, fd, rtol=1e-5)
    # a rigid rotation about the centre would give r × n: the same to a few per cent
    rigid = (rotate_cw(n1, beta0) * np.stack([here[:, 1], -here[:, 0]], axis=-1)).sum(axis=-1)
    np.testing.assert_allclose(a, rigid, rtol=0.05)


def test_more_torque_loads_more_teeth():
    T = np.array([0.01, 0.3, 1.0, 3.0, 10.0, 30.0, 80.0])
    c = stiffness_curve(SIZE20, T, n_psi=6)
    assert np.all(np.diff(c.n_loaded, axis=1) >= 0)
    assert np.all(np.diff(c.theta_rad, axis=1) > 0)
    assert c.n_loaded[:, -1].min() > c.n_loaded[:, 0].max()


def test_negative_torque_loads_the_left_flanks_as_the_mirror():
    right = load_sharing(PAPER, 10.0, n_psi=1)
    left = load_sharing(PAPER, -10.0, n_psi=1)
    assert right.settings["loaded_flank"] == "right" and left.settings["loaded_flank"] == "left"
    assert left.theta_rad[0] == pytest.approx(-right.theta_rad[0], rel=1e-6)
    # at ψ = 0 the teeth sit symmetrically about the major axis: tooth φ's right flank carries
    # what tooth −φ's left flank carries
    phi = right.phi[0]
    mirror = np.array([int(np.argmin(np.abs(phi + p))) for p in phi])
    assert np.allclose(phi[mirror], -phi, atol=1e-9)
    np.testing.assert_allclose(left.load_N[0][mirror], right.load_N[0], rtol=1e-6, atol=1e-9)


def test_constant_or_callable_compliance_give_one_answer(paper10):
    c0 = default_compliance(PAPER)
    by_value = load_sharing(PAPER, 10.0, c0, n_psi=12)
    by_phi1 = load_sharing(PAPER, 10.0, lambda p: np.full(p.shape, c0), n_psi=12)
    by_s = load_sharing(PAPER, 10.0, lambda s: np.full(s.shape, c0), compliance_of="s", n_psi=12)
    for r in (by_value, by_phi1, by_s):
        np.testing.assert_allclose(r.load_N, paper10.load_N, rtol=1e-12)
    # twice as compliant everywhere: twice the wind-up, the same loads (zero-gap zone)
    soft = load_sharing(PAPER, 10.0, 2 * c0, n_psi=12)
    assert soft.theta_rad.mean() > 1.5 * paper10.theta_rad.mean()


def test_default_compliance_is_iso_6336_single_stiffness():
    # c' = 0.8 / (0.04723 + 0.15551/160) = 16.6 N/(mm·µm) at E = 206 GPa; b = 10 mm
    c = default_compliance(PAPER, E_MPa=206_000.0)
    assert 1e-3 / (c * 10.0) == pytest.approx(0.8 / (0.04723 + 0.15551 / 160), rel=1e-12)
    assert default_compliance(PAPER, E_MPa=103_000.0) == pytest.approx(2 * c, rel=1e-12)


def test_series_compliance_adds_to_the_wind_up(paper10):
    r = load_sharing(PAPER, 10.0, n_psi=12, series_compliance_rad_per_Nm=1e-5)
    np.testing.assert_allclose(r.theta_rad, paper10.theta_rad + 1e-4, rtol=1e-12)
    np.testing.assert_allclose(r.load_N, paper10.load_N, rtol=1e-12)


def test_paper_design_engages_the_whole_first_conjugate_zone(paper10):
    """Against the exact envelope CS the clearance is zero across a zone of teeth: at 10 N·m
    some 34–36 right flanks (both lobes) share the load, each under 12 N."""
    assert paper10.n_loaded.min() >= 30
    assert paper10.max_load_N < 15.0
    assert 0.3 < paper10.theta_rad.mean() * 180 / math.pi * 3600 < 1.0  # arcsec


@pytest.fixture(scope="module")
def size20_curve():
    T = np.r_[-np.linspace(0.25, 40.0, 24)[::-1], 0.0, np.linspace(0.25, 40.0, 24)]
    return stiffness_curve(SIZE20, T, rated_torque_Nm=CATALOGUE_CSF_20_100["rated_torque_Nm"], n_psi=12)


def test_catalogue_fit_is_consistent(size20_curve):
    cat = CATALOGUE_CSF_20_100
    k = catalogue_stiffness(size20_curve, cat["T1_Nm"], cat["T2_Nm"])
    assert k.theta1_rad == pytest.approx(cat["T1_Nm"] / k.K1_Nm_per_rad)
    th2 = size20_curve.theta_at(cat["T2_Nm"])[0] - size20_curve.backlash_rad[0]
    assert k.theta2_rad == pytest.approx(th2)
    assert k.K1_Nm_per_rad <= k.K2_Nm_per_rad <= k.K3_Nm_per_rad  # the drive stiffens as teeth close
    assert cat["K1_Nm_per_rad"] == pytest.approx(1.585e4, rel=1e-3)  # 0.47 kgf·m/arcmin
    # lost motion at ±4 % rated: the two wind-ups plus the (here ~0) backlash
    lm = size20_curve.theta_at([1.6])[0] - size20_curve.theta_at([-1.6])[0]
    assert size20_curve.lost_motion_arcsec == pytest.approx(lm * 180 / math.pi * 3600, rel=1e-9)


def test_size20_K1_with_the_cup_within_a_factor_2_of_the_catalogue():
    """The catalogue unit is a cup (CSF): with the default cup's torsion (rim, wall, diaphragm;
    swgcad.strength.cup, proportions as built, not fitted) in series with the teeth, K1 = 2.4e4
    N·m/rad against 1.58e4 (measured 1.52×).  Teeth alone give 8.3e5 (52×): the next test."""
    from swgcad.strength.cup import cup_strength

    cat = CATALOGUE_CSF_20_100
    series = cup_strength(SIZE20, model="shell").torsion["total"]
    T = np.r_[-np.linspace(0.25, 40.0, 24)[::-1], 0.0, np.linspace(0.25, 40.0, 24)]
    curve = stiffness_curve(SIZE20, T, rated_torque_Nm=cat["rated_torque_Nm"], n_psi=12,
                            series_compliance_rad_per_Nm=series)  # fmt: skip
    k = catalogue_stiffness(curve, cat["T1_Nm"], cat["T2_Nm"])
    assert 0.5 <= k.K1_Nm_per_rad / cat["K1_Nm_per_rad"] <= 2.0


def test_size20_K1_is_the_tooth_mesh_stiffness(size20_curve):
    """The honest number: K1 ≈ Σ a²/c over the zone of zero clearance, 5e5–2e6 N·m/rad."""
    k = catalogue_stiffness(size20_curve, CATALOGUE_CSF_20_100["T1_Nm"], CATALOGUE_CSF_20_100["T2_Nm"])
    assert 5e5 < k.K1_Nm_per_rad < 2e6


@pytest.mark.parametrize(
    "call",
    [
        lambda: load_sharing(PAPER, float("nan")),
        lambda: load_sharing(PAPER, "10"),
        lambda: load_sharing(PAPER, 10.0, -1e-6),
        lambda: load_sharing(PAPER, 10.0, lambda p: -np.ones_like(p)),
        lambda: load_sharing(PAPER, 10.0, lambda p: np.full_like(p, np.nan)),
        lambda: load_sharing(PAPER, 10.0, n_psi=0),
        lambda: load_sharing(PAPER, 10.0, compliance=lambda p: p, compliance_of="x"),
        lambda: load_sharing(PAPER, 10.0, E_MPa=-1.0),
        lambda: load_sharing(PAPER, 10.0, series_compliance_rad_per_Nm=-1.0),
        lambda: stiffness_curve(PAPER, [1.0, float("inf")]),
        lambda: stiffness_curve(PAPER, []),
        lambda: stiffness_curve(PAPER, [0.0]),
    ],
)
def test_bad_inputs_raise_one_line(call):
    with pytest.raises(ParameterError) as err:
        call()
    assert "\n" not in str(err.value)


def test_bad_catalogue_torques(size20_curve):
    for T1, T2 in ((0.0, 25.0), (7.0, 5.0), (7.0, 60.0), (float("nan"), 25.0)):
        with pytest.raises(ParameterError):
            catalogue_stiffness(size20_curve, T1, T2)


def test_results_are_frozen(paper10):
    with pytest.raises(ValueError):
        paper10.load_N[0, 0] = 1.0
    with pytest.raises(TypeError):
        paper10.settings["n_psi"] = 3  # type: ignore[index]


# --------------------------------------------------------------------------- the shared clearance and the fast solve
def test_a_given_grid_is_the_one_the_load_sharing_would_compute():
    """load_sharing(grid=flank_grid(…)) is the load sharing that computes its own grid: every array
    alike; a grid of another design, CS or size is refused."""
    from swgcad.analysis.backlash import flank_grid
    from swgcad.meshing.cs import cs_curve

    cs = cs_curve(PAPER)
    grid = flank_grid(PAPER, cs, 241)
    a = load_sharing(PAPER, 10.0, n_psi=12, psi_span="pitch", cs=cs, n_grid=241)
    b = load_sharing(PAPER, 10.0, n_psi=12, psi_span="pitch", grid=grid)
    for name in ("gap_mm", "arm_mm", "load_N", "theta_rad", "wg_push", "lobe"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert b.settings["n_grid"] == 241
    other = PAPER.with_(**{"tooth.addendum": 0.7})
    for call, what in ((lambda: load_sharing(other, 10.0, grid=grid), "another design"),
                       (lambda: load_sharing(PAPER, 10.0, grid=grid, cs=cs_curve(PAPER)), "another CS"),
                       (lambda: load_sharing(PAPER, 10.0, grid=grid, n_grid=721), "241 positions")):  # fmt: skip
        with pytest.raises(ParameterError, match="grid") as err:
            call()
        assert what in str(err.value)


@pytest.mark.parametrize(
    "design", [PAPER, SIZE20, PAPER.with_(**{"analysis.mapping": "seed"})], ids=["paper", "size20", "seed"]
)
def test_the_teeth_phi1_from_the_grid_is_the_newton_inverse(design):
    """The cubic Hermite interpolant of the grid's exact (φ, φ1) and slopes is within 1e-11 rad of
    Kinematics.phi1_of_phi at the teeth (a wrong slope or end condition is off by 1e-6 or more)."""
    from swgcad.analysis.backlash import flank_grid
    from swgcad.meshing.cs import cs_curve

    grid = flank_grid(design, cs_curve(design), 241)
    kin = kinematics(design)
    q = np.linspace(grid.phi[0], grid.phi[-1], 997)
    np.testing.assert_allclose(ls._phi1_at(kin, grid, q), kin.phi1_of_phi(q), rtol=0, atol=1e-11)


def test_the_mesh_arms_and_pushes_are_the_exact_poses():
    """The mesh's arms (from the curve's jet and β = γ + μ by cosines) against _arm from the pose
    itself at each tooth's exact φ1, and the push against (n·ŷ1)(−ŷ1) with ŷ1 = rotate_cw(ŷ, β)."""
    r = load_sharing(SIZE20, 40.0, n_psi=12, psi_span="pitch", n_grid=241)
    kin = kinematics(SIZE20)
    w, k = np.nonzero(np.isfinite(r.gap_mm))
    phi1 = kin.phi1_of_phi(r.phi[w, k])
    from swgcad.analysis.backlash import flank_grid
    from swgcad.meshing.cs import cs_curve

    grid = flank_grid(SIZE20, cs_curve(SIZE20), 241)
    idx = np.clip(np.searchsorted(grid.phi, r.phi[w, k]), 1, grid.n_grid - 1)
    idx = np.where(np.abs(grid.phi[idx - 1] - r.phi[w, k]) < np.abs(grid.phi[idx] - r.phi[w, k]), idx - 1, idx)
    xy, n1 = grid.outline.points(grid.u_mm[idx]), grid.outline.normals(grid.u_mm[idx])
    np.testing.assert_allclose(r.arm_mm[w, k], ls._arm(kin, phi1, xy, n1), rtol=1e-9, atol=1e-12)
    axis = rotate_cw(np.array([0.0, 1.0]), kin.pose(phi1)[0])
    np.testing.assert_allclose(r.wg_push[w, k], -n1[:, 1:2] * axis, atol=1e-10)


@pytest.mark.parametrize(
    "design", [SIZE20, SIZE20.with_(**{"gear.z_flex": 199, "gear.z_circ": 201})], ids=["even", "odd"]
)
def test_the_solve_with_the_lobes_paired_is_the_full_solve(design):
    """An even ring's two lobes carry alike, so load_sharing solves one lobe at half the torque;
    loads_at from it equals the full rows' solve at every torque (an odd ring solves them all)."""
    r = load_sharing(design, 40.0, n_psi=12, psi_span="pitch", n_grid=241)
    for T in (0.0, 0.3, 7.0, 40.0, 150.0, 2000.0):
        theta = ls._solve(r.gap_mm, r.arm_mm, r.compliance_mm_per_N, np.array([T * 1e3]))[:, 0]
        full = ls._loads(r.gap_mm, r.arm_mm, r.compliance_mm_per_N, theta)
        np.testing.assert_allclose(r.loads_at(T), full, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(r.torque_check_Nm, 40.0, rtol=1e-12)


def test_capped_loads_are_the_loads_below_the_cap():
    r = load_sharing(SIZE20, 40.0, n_psi=12, psi_span="pitch", n_grid=241)
    cl = r.capped(60.0)
    for T in (0.0, 5.0, 33.3, 60.0):
        full = r.loads_at(T)
        np.testing.assert_allclose(cl.loads(T), full[cl.rows, cl.cols], rtol=1e-13, atol=0)
        rest = np.ones(full.shape, bool)
        rest[cl.rows, cl.cols] = False
        assert not full[rest].any()
    assert len(cl.rows) < np.isfinite(r.gap_mm).sum()  # teeth that close above the cap are left out
    with pytest.raises(ParameterError, match="cap"):
        cl.loads(61.0)


@pytest.mark.parametrize("T", [40.0, -25.0])
@pytest.mark.parametrize(
    "design", [SIZE20, SIZE20.with_(**{"gear.z_flex": 199, "gear.z_circ": 201})], ids=["even", "odd"]
)
def test_every_teeths_gap_is_the_clearance_at_its_own_angle(design, T):
    """Every column, the copied lobe of an even ring included: the gap is the grid's clearance
    interpolated at the tooth's own φ (−φ for the left flank), ≥ 0, +inf outside the window."""
    from swgcad.analysis.backlash import flank_grid
    from swgcad.meshing.cs import cs_curve

    grid = flank_grid(design, cs_curve(design), 241)
    r = load_sharing(design, T, n_psi=12, psi_span="pitch", grid=grid)
    p = r.phi if T > 0 else -r.phi
    inside = (p >= grid.phi[0]) & (p <= grid.phi[-1])
    assert inside.sum() > 0.2 * inside.size
    np.testing.assert_array_equal(r.gap_mm[~inside], np.inf)
    np.testing.assert_allclose(r.gap_mm[inside], np.maximum(np.interp(p[inside], grid.phi, grid.j_mm), 0.0),
                               rtol=0, atol=1e-15)  # fmt: skip


def test_the_row_by_row_theta_is_the_batched():
    """_theta_of row by row (the torque sets above 2**20 entries) equals its batched form."""
    r = load_sharing(SIZE20, 40.0, n_psi=12, psi_span="pitch", n_grid=241)
    bp = ls._breakpoints(r.gap_mm, r.arm_mm, r.compliance_mm_per_N)
    W, Z = bp.K.shape
    T = np.linspace(0.0, 3e5, (1 << 20) // (W * Z) + 50)  # above the batched size
    T = np.r_[T, bp.M[np.isfinite(bp.M)][:40]]  # and at breakpoints
    rows = ls._theta_of(bp, T)
    batched = np.concatenate([ls._theta_of(bp, T[i : i + 64]) for i in range(0, len(T), 64)], axis=1)
    np.testing.assert_allclose(rows, batched, rtol=1e-14, atol=0)
    assert np.all(np.diff(rows, axis=1)[:, : len(T) - 41] > 0)  # θ grows with T
