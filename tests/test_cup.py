"""The cup flexspline in 3-D (the cup issue): coning from the cup's proportions, meshing per section,
the longitudinal modification, the 3-D check and the lofted solid."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from swgcad.analysis.sections import Modification, compensate, section_designs, sections
from swgcad.cli import main
from swgcad.errors import ParameterError
from swgcad.geometry import cup as cupmod
from swgcad.geometry.cup import coning, cup_geometry, diaphragm_stiffness, parse_cup
from swgcad.params import preset

PAPER = preset("paper-optimized")


def _run(argv):
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


# --- coning ----------------------------------------------------------------------------------------


def test_linear_coning_is_pinned_at_the_diaphragm_and_one_at_the_wg_plane():
    c = coning(PAPER)
    cg = c.cup
    assert c.at(0.0) == 0.0 and c.at(cg.z_wg) == pytest.approx(1.0, abs=1e-12)
    # the open end of the paper cup: z_open / z_wg, from the proportions (length 0.8·bore diameter)
    bore = PAPER.r_m - PAPER.gear.rim_mm / 2
    z_open = 0.8 * 2 * bore - 1.5 * 0.8 * PAPER.gear.rim_mm / 2
    assert c.at(cg.z_open) == pytest.approx(z_open / (z_open - 0.5 * PAPER.gear.face_width_mm), rel=1e-12)
    assert c.tilt(cg.z_wg) == pytest.approx(PAPER.u0 / cg.z_wg, rel=1e-12)


def test_the_beam_solver_gives_the_rigid_rotation_and_the_cantilever_closed_forms():
    z = np.linspace(0.0, 40.0, 41)
    EI = np.full(40, 3.0)
    # no foundation, no diaphragm stiffness: the inextensional mode, a rigid rotation about z = 0
    zs, W, dW = cupmod._hermite_beam(z, EI, np.zeros(40), 0.0, 30.0)
    assert np.max(np.abs(W - zs / 30.0)) < 1e-9
    # a rigid diaphragm: a cantilever pushed to 1 at a = 30, the cubic (3a z² − z³)/(2a³), then straight
    zs, W, dW = cupmod._hermite_beam(z, EI, np.zeros(40), 1e12, 30.0)
    a = 30.0
    ref = np.where(zs <= a, (3 * a * zs**2 - zs**3) / (2 * a**3), 1.0 + 1.5 / a * (zs - a))
    assert np.max(np.abs(W - ref)) < 1e-6


def test_the_beam_solver_matches_a_beam_on_an_elastic_foundation():
    # EI·W⁗ + k·W = 0 on [0, L], W(0) = 0, W″(0) = 0, W(L) = 1, W″(L) = 0: the closed form on
    # e^{±βz}(cos βz, sin βz), β = (k/4EI)^(1/4), against the Hermite elements with the foundation
    L, EI, k = 40.0, 2.0, 0.05
    b = (k / (4 * EI)) ** 0.25

    def basis(z, d2=False):
        ep, em, c, s_ = np.exp(b * z), np.exp(-b * z), np.cos(b * z), np.sin(b * z)
        if not d2:
            return np.array([ep * c, ep * s_, em * c, em * s_])
        return 2 * b * b * np.array([-ep * s_, ep * c, em * s_, -em * c])

    A = np.array([basis(0.0), basis(0.0, True), basis(L), basis(L, True)])
    coef = np.linalg.solve(A, [0.0, 0.0, 1.0, 0.0])
    z = np.linspace(0.0, L, 161)
    zs, W, _ = cupmod._hermite_beam(z, np.full(160, EI), np.full(160, k), 0.0, L)
    ref = coef @ basis(zs)
    assert np.max(np.abs(W - ref)) < 1e-6 and np.max(np.abs(W - zs / L)) > 0.05  # the foundation matters here


def test_the_beam_solver_matches_a_rotational_spring_at_the_diaphragm():
    # no foundation, a spring k_r at z = 0: EI·W″(0) = k_r·W′(0), W(a) = 1, W″(a) = 0, straight beyond
    a, EI, kr = 30.0, 3.0, 0.4
    z = np.linspace(0.0, 40.0, 41)
    zs, W, _ = cupmod._hermite_beam(z, np.full(40, EI), np.zeros(40), kr, a)
    c1 = 1.0 / (a + kr * a * a / (3 * EI))
    c2 = kr * c1 / (2 * EI)
    c3 = -c2 / (3 * a)
    inner = zs <= a
    ref = c1 * zs + c2 * zs**2 + c3 * zs**3
    slope_a = c1 + 2 * c2 * a + 3 * c3 * a * a
    ref = np.where(inner, ref, 1.0 + slope_a * (zs - a))
    assert np.max(np.abs(W - ref)) < 1e-9


def test_diaphragm_energy_equals_the_work_of_the_kirchhoff_edge_shear():
    r0, r1, t, nu, n = 8.0, 27.0, 0.84, 0.3, 2
    k = diaphragm_stiffness(r0, r1, t, nu, n)
    # independent of the energy quadrature: ½·k·a² = ½ ∮ V_r·w R dθ = ½·|V_r(R)|·a·π·R (M_r = 0 there)
    D = t**3 / (12 * (1 - nu * nu))
    pw = np.array([n, n + 2, -n, 2 - n], float)

    def f_rows(r, order):
        c = np.ones(4)
        for j in range(order):
            c = c * (pw - j)
        return c * r ** (pw - order)

    mr = f_rows(r1, 2) + nu * (f_rows(r1, 1) / r1 - n * n * f_rows(r1, 0) / r1**2)
    A = np.array([f_rows(r0, 0), f_rows(r0, 1), f_rows(r1, 0), mr])
    c = np.linalg.solve(A, [0, 0, 1, 0])
    f, f1, f2, f3 = (f_rows(r1, j) @ c for j in range(4))
    dlap = f3 + f2 / r1 - f1 / r1**2 - n * n * (f1 / r1**2 - 2 * f / r1**3)
    V = -D * (dlap - (1 - nu) * n * n / r1 * (f1 / r1 - f / r1**2))
    assert k == pytest.approx(abs(V) * math.pi * r1, rel=1e-9)


def test_the_shell_estimate_of_the_paper_cup_is_close_to_linear_and_both_rise_toward_the_open_end():
    lin, sh = coning(PAPER, model="linear"), coning(PAPER, model="shell")
    cg = lin.cup
    z = np.linspace(cg.z_rear, cg.z_open, 11)
    # the diaphragm bends easily and the wall is short against the semi-membrane decay length, so
    # the shell estimate stays within 1e-3 of the inextensional mode on the face
    assert np.max(np.abs(sh.at(z) - lin.at(z))) < 1e-3
    assert np.all(np.diff(sh.at(z)) > 0) and sh.at(cg.z_wg) == pytest.approx(1.0, abs=1e-12)
    # a stiffer diaphragm holds the wall's slope at the diaphragm (toward a cantilever): the face
    # cones more than the inextensional mode of the same cup
    cup = {"diaphragm_factor": 6.0}
    stiff, stiff_lin = coning(PAPER, cup, model="shell"), coning(PAPER, cup, model="linear")
    zr, zo = stiff.cup.z_rear, stiff.cup.z_open
    assert stiff.at(zr) < stiff_lin.at(zr) - 1e-3 and stiff.at(zo) > stiff_lin.at(zo) + 1e-3


@pytest.mark.parametrize(
    "cup, needle",
    [({"length_factor": 0.1}, "length"), ({"wall_factor": 1.5}, "wall"), ({"lenth_factor": 1.0}, "lenth_factor"),
     ({"wg_position": 1.5}, "wg_position"), ("length_factor=abc", "length_factor"), ({"boss_factor": 1.2}, "boss")],
)  # fmt: skip
def test_bad_cup_proportions_are_refused(cup, needle):
    with pytest.raises(ParameterError) as e:
        cup_geometry(PAPER, cup)
    assert needle in str(e.value)


def test_too_few_sections_and_bad_keywords_are_refused():
    with pytest.raises(ParameterError, match="n_sections"):
        sections(PAPER, n_sections=1)
    with pytest.raises(ParameterError, match="addendum"):
        compensate(PAPER, n_sections=3, addendum="no")
    with pytest.raises(ParameterError, match="cs"):
        sections(PAPER, n_sections=3, cs="x")
    with pytest.raises(ParameterError, match="bore"):
        cup_geometry(PAPER, bore=100.0)


def test_cup_text_parses_like_the_dict():
    assert parse_cup("length_factor=1.2, wg_position=0.25") == {"length_factor": 1.2, "wg_position": 0.25}


# --- sections ---------------------------------------------------------------------------------------


def test_sections_in_a_forked_child_equal_the_serial_ones():
    a = sections(PAPER, n_sections=4, n_psi=24)
    b = sections(PAPER, n_sections=4, n_psi=24, parallel=True)
    assert np.array_equal(a.J, b.J) and np.array_equal(a.j_min, b.j_min)


def test_a_ring_gives_identical_sections():
    s = sections(PAPER, model="none", n_sections=5, n_psi=36)
    for row in s.J[1:]:
        assert np.array_equal(row, s.J[0])
    assert np.all(s.j_min == s.j_min[0]) and not s.any_interference


def test_the_unmodified_cup_interferes_at_both_ends_and_meshes_at_the_wg_plane():
    s = sections(PAPER, n_sections=5, n_psi=36)
    tol = s.clear_mm
    assert s.j_min[0] < -10e-3 and s.j_min[-1] < -10e-3  # rear and open end, by more than 10 µm
    assert abs(s.j_min[2]) <= tol  # the WG plane is the design's own drive
    # h_e follows the deflection: h_e(z) − h_e(wg) = u(z) − u0
    assert s.effective_height - s.effective_height[2] == pytest.approx((s.factor - 1) * PAPER.u0, abs=1e-12)


@pytest.mark.slow
def test_the_modified_cup_is_clear_and_in_contact_at_every_section_with_the_largest_h_e():
    before = sections(PAPER, n_sections=5, n_psi=36)
    mod = compensate(PAPER, n_sections=5, shape="sections")
    s = sections(PAPER, n_sections=5, modification=mod, n_psi=36)
    assert not s.any_interference and not s.lost_contact.any(), s.j_min
    # the rear's tip is raised back to the design h_e, the open end keeps the deeper mesh it has
    h_design = before.effective_height[2]
    assert s.effective_height[:3] == pytest.approx(np.full(3, h_design), abs=1e-12)
    assert s.effective_height[3:] == pytest.approx(before.effective_height[3:], abs=1e-12)
    assert s.effective_height.min() == pytest.approx(h_design, abs=1e-12)
    # the end relief it asks for thins both ends
    assert mod.d_thickness(-0.5) < 0 and mod.d_thickness(0.5) < 0


@pytest.mark.slow
def test_hold_keeps_h_e_at_its_design_value_on_every_section():
    mod = compensate(PAPER, n_sections=3, shape="sections", addendum="hold")
    s = sections(PAPER, n_sections=3, modification=mod, n_psi=24)
    assert not s.any_interference
    assert s.effective_height == pytest.approx(np.full(3, s.effective_height[1]), abs=1e-12)


@pytest.mark.parametrize("eps_times, interferes", [(2.0, True), (0.5, False)])
def test_the_section_verdict_turns_at_epsilon(eps_times, interferes):
    # a ring (every section alike) with its teeth uniformly thickened until the least clearance is
    # eps_times·ε below zero
    kw = {"model": "none", "n_sections": 3, "n_psi": 1, "refine": False}
    tol = sections(PAPER, **kw).clear_mm
    slope = 0.5 * PAPER.m * math.cos(math.radians(PAPER.tooth.profile_angle_deg))  # −dj/dΔs of a flank offset
    lo, hi = 0.0, 4 * eps_times * tol / slope
    for _ in range(14):  # bisect the thickening that gives j_min = −eps_times·ε
        mid = 0.5 * (lo + hi)
        j = sections(PAPER, modification=Modification((mid,)), **kw).j_min[0]
        lo, hi = (mid, hi) if j > -eps_times * tol else (lo, mid)
    s = sections(PAPER, modification=Modification((0.5 * (lo + hi),)), **kw)
    assert s.j_min[0] == pytest.approx(-eps_times * tol, rel=0.05)
    assert s.any_interference == interferes


@pytest.mark.slow
def test_a_smooth_relief_keeps_every_section_clear():
    mod = compensate(PAPER, n_sections=5, shape="relief")
    assert mod.relief < 0
    s = sections(PAPER, n_sections=9, modification=mod, n_psi=36)
    assert not s.any_interference, s.j_min
    assert s.j_min.max() < 3e-3  # the fit leaves at most a few µm of backlash


def test_section_designs_keep_the_neutral_curve_when_the_addendum_changes():
    con = coning(PAPER)
    d = section_designs(PAPER, con, np.array([con.cup.z_rear]), Modification((), (0.1,)))[0]
    assert d.tooth.addendum == pytest.approx(PAPER.tooth.addendum + 0.1)
    assert d.r_m == pytest.approx(PAPER.r_m, abs=1e-12) and d.h_f == pytest.approx(PAPER.h_f, abs=1e-12)


@pytest.mark.parametrize(
    "kw, needle",
    [({"thickness": "abc"}, "thickness"), ({"relief": float("nan")}, "relief"),
     ({"table": ((0.1, 0.0), (0.0, 0.0))}, "table"), ({"table": 5}, "table"), ({"table": "ab"}, "table"),
     ({"table": ((0.1, 0.0, 1.0),)}, "table"), ({"addendum_relief": "x"}, "addendum_relief")],
)  # fmt: skip
def test_bad_modifications_are_refused(kw, needle):
    with pytest.raises(ParameterError) as e:
        Modification(**kw)
    assert needle in str(e.value)


# --- the 3-D check -----------------------------------------------------------------------------------


def _thickened_open_end(mod: Modification, ds: float) -> Modification:
    rows = list(mod.table)
    rows[-1] = (rows[-1][0], rows[-1][1] + ds)
    return Modification(mod.thickness, mod.addendum, mod.relief, tuple(rows), mod.addendum_relief)


@pytest.mark.slow
def test_the_3d_check_agrees_with_the_sections():
    """The unmodified cup, the modified one, and the modified one made too thick at the open end
    only (a wedge of interference at one end of the face, from ~0.2 to ~4 µm): the 3-D overlap's
    depth is the sections' least clearance within the stated bound, and so is the verdict."""
    from swgcad.check.cup3d import check_cup_3d

    n = 2
    mod = compensate(PAPER, n_sections=11, shape="sections")
    cases = [None, mod] + [_thickened_open_end(mod, ds) for ds in (0.0015, 0.005, 0.03)]
    for case in cases:
        r = check_cup_3d(PAPER, modification=case, n_psi=n, n_mesh=11)
        s = sections(PAPER, n_sections=11, modification=case, n_psi=n, n_grid=721)
        c = s.J.min(axis=0)  # the least clearance over the sections at each WG angle
        bound = r.agreement_bound_mm
        assert np.all(r.interferes[c < -bound]) and not np.any(r.interferes[c > bound]), (c, r.depth)
        deep = c < 0
        assert np.all(np.abs(r.depth[deep] + c[deep]) <= bound), (c, r.depth)
        assert np.all(r.depth[~deep] <= bound)
    assert check_cup_3d(PAPER, modification=cases[3], n_psi=1, n_mesh=11).any_interference


@pytest.mark.slow
def test_the_3d_prefilter_skips_no_tooth_that_touches():
    from swgcad.check.cup3d import check_cup_3d

    mod = _thickened_open_end(compensate(PAPER, n_sections=11, shape="sections"), 0.005)
    a = check_cup_3d(PAPER, modification=mod, n_psi=2, n_mesh=11)
    b = check_cup_3d(PAPER, modification=mod, n_psi=2, n_mesh=11, prefilter=False)
    assert a.teeth == b.teeth and np.array_equal(a.depth, b.depth)
    assert b.settings["teeth_intersected"] >= a.settings["teeth_intersected"]


@pytest.mark.slow
def test_the_3d_check_of_a_ring_is_clear():
    from swgcad.check.cup3d import check_cup_3d

    r = check_cup_3d(PAPER, model="none", n_psi=3, n_mesh=2)
    assert not r.any_interference and r.settings["teeth_intersected"] > 0


def test_tooth_mesh_is_a_closed_manifold_with_the_prism_volume():
    import manifold3d as mf

    from swgcad.check.cup3d import tooth_mesh

    sq = np.array([[0, 0], [2, 0], [2, 1], [0, 1.0]])
    V, T = tooth_mesh(np.stack([sq, sq, sq]), np.array([0.0, 1.0, 3.0]))
    m = mf.Manifold(mf.Mesh(V.astype(np.float32), T.astype(np.uint32)))
    assert m.status() == mf.Error.NoError and m.volume() == pytest.approx(6.0, rel=1e-6)
    # clockwise input is turned round, not turned inside out
    V, T = tooth_mesh(np.stack([sq[::-1], sq[::-1]]), np.array([0.0, 1.0]))
    assert mf.Manifold(mf.Mesh(V.astype(np.float32), T.astype(np.uint32))).volume() == pytest.approx(2.0, rel=1e-6)


# --- the command line --------------------------------------------------------------------------------


@pytest.mark.slow
def test_cup_command_writes_the_report_and_exits_0_when_modified(tmp_path, capsys):
    code = _run(["cup", "--preset", "paper-optimized", "--sections", "5", "--n-psi", "36", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0 and "every section in contact" in out
    data = json.loads((tmp_path / "cup.json").read_text())
    assert data["unmodified"]["verdict"] == "INTERFERENCE" and data["modified"]["verdict"].startswith("clear")
    ref = sections(PAPER, n_sections=5, n_psi=36)
    got = [row["j_min_um"] for row in data["unmodified"]["sections"]]
    assert got == pytest.approx(ref.j_min * 1e3, abs=1e-9)
    for f in ("cup.md", "coning.png", "backlash_sections.png", "modification.png"):
        assert (tmp_path / f).stat().st_size > 0


@pytest.mark.slow
def test_the_3d_check_uses_the_cs_of_the_design_section(tmp_path, capsys):
    code = _run(["cup", "--preset", "paper-optimized", "--sections", "5", "--n-psi", "24", "--design-at", "0.5",
                 "--check-3d", "2", "--out", str(tmp_path)])  # fmt: skip
    assert code == 0, capsys.readouterr().out
    data = json.loads((tmp_path / "cup.json").read_text())
    assert data["check_3d"]["verdict"] == "clear"
    assert "z = 42.773 mm" in (tmp_path / "cup.md").read_text()


def test_cup_command_exits_3_for_the_unmodified_cup(tmp_path, capsys):
    code = _run(["cup", "--preset", "paper-optimized", "--sections", "3", "--n-psi", "12", "--compensate", "none",
                 "--out", str(tmp_path)])  # fmt: skip
    assert code == 3 and "INTERFERENCE" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, needle",
    [(["--cup", "length_factor=0.1"], "length"), (["--cup", "wg_position=2"], "wg_position"),
     (["--cup", "nonsense"], "--cup"), (["--sections", "2"], "--sections"), (["--coning", "cubic"], "--coning"),
     (["--formats", "iges"], "--formats"), (["--design-at", "nan"], "--design-at")],
)  # fmt: skip
def test_bad_cup_input_exits_2_with_one_line(argv, needle, tmp_path, capsys):
    code = _run(["cup", "--preset", "paper-optimized", "--out", str(tmp_path), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and needle in err[0], err


# --- the solid -------------------------------------------------------------------------------------


@pytest.mark.cad
@pytest.mark.slow
def test_the_lofted_solid_is_exact_at_its_sections_and_reads_back(tmp_path):
    import trimesh
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.STEPControl import STEPControl_Reader

    from swgcad.cad.cup3d import write_coned_fs

    con = coning(PAPER)
    mod = compensate(PAPER, model=con, n_sections=5, shape="sections")
    files = write_coned_fs(PAPER, con, mod, tmp_path, ("step", "stl"))
    info = json.loads((tmp_path / "flexspline_coned.json").read_text())
    assert info["deviation"]["at_loft_sections_mm"] < 1e-9
    # lofted at the modification's own rows: within SPEC §9's 0.5 µm between them (measured)
    assert info["deviation"]["between_sections_mm"] < 5e-4 and info["deviation"]["within_limit"]
    assert (tmp_path / "circular_spline.step").stat().st_size > 0
    rd = STEPControl_Reader()
    assert rd.ReadFile(str(tmp_path / "flexspline_coned.step")) == 1 and rd.TransferRoots() >= 1
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(rd.OneShape(), props)
    # the volume: the ring's sections' areas, trapezoid over the face (exact for ruled surfaces to
    # the order of the deviation)
    from swgcad.geometry.outline import fs_ring_segments, outline_area

    z = np.array(info["loft_z_mm"])
    bore = PAPER.r_m - PAPER.gear.rim_mm / 2
    areas = [outline_area(fs_ring_segments(d)) - math.pi * bore**2 for d in section_designs(PAPER, con, z, mod)]
    ref = float(np.trapezoid(areas, z))
    assert props.Mass() == pytest.approx(ref, rel=2e-4)
    mesh = trimesh.load(tmp_path / "flexspline_coned.stl")
    assert mesh.is_watertight and mesh.volume == pytest.approx(props.Mass(), rel=2e-3)
    assert {p.name for p in files} >= {"flexspline_coned.step", "flexspline_coned.stl", "flexspline_coned.json"}
