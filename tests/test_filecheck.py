"""The check of exported STL meshes (swgcad.check.files, issue 11 §5): real parts built and
exported once per module; rotated, scaled, swapped and damaged variants made with trimesh."""

import math
import re

import numpy as np
import pytest

from swgcad.check.design import check_design
from swgcad.check.files import CHORD_MAX_MODULES, REGISTRATION_TOL_PITCH, check_files
from swgcad.cli import main
from swgcad.errors import ParameterError
from swgcad.params import preset


@pytest.fixture(scope="module")
def stls(tmp_path_factory):
    from swgcad.cad.export import write_part_stl
    from swgcad.cad.parts import build

    d = preset("paper-optimized")
    p = build(d)
    out = tmp_path_factory.mktemp("stl")
    write_part_stl(p, "flexspline", out / "fs.stl", 1e-3)
    write_part_stl(p, "circular_spline", out / "cs.stl", 1e-3)
    return d, out


def _variant(src, dst, fn):
    """Write ``fn(vertices)`` with the faces of the STL ``src`` to ``dst``; returns ``dst``."""
    import trimesh

    m = trimesh.load(str(src))
    with np.errstate(invalid="ignore"):  # the normals of a triangle with a NaN/inf vertex
        trimesh.Trimesh(fn(np.asarray(m.vertices).copy()), m.faces, process=False).export(str(dst))
    return dst


def _rotated(src, dst, pitches: float, z: int):
    """The mesh turned clockwise (SPEC §2: Θ clockwise from +Y) by ``pitches`` tooth pitches."""
    a = 2 * math.pi * pitches / z
    c, s = math.cos(a), math.sin(a)

    def fn(V):
        x, y = V[:, 0].copy(), V[:, 1].copy()
        V[:, 0], V[:, 1] = x * c + y * s, -x * s + y * c
        return V

    return _variant(src, dst, fn)


def _scaled(src, dst, k: float):
    return _variant(src, dst, lambda V: V * k)


def _main(argv) -> int:
    """``cli.main``, with argparse's exit for a refused flag as a return code."""
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


def _refusal(fs, cs, d, **kw) -> str:
    with pytest.raises(ParameterError) as e:
        check_files(fs, cs, d, n_psi=8, **kw)
    msg = str(e.value)
    assert "\n" not in msg
    return msg


@pytest.mark.slow
@pytest.mark.cad
def test_exported_files_pass_and_an_interfering_pose_is_caught(stls):
    from swgcad.meshing.cs import cs_curve

    d, out = stls
    ok = check_files(out / "fs.stl", out / "cs.stl", d, n_psi=8)
    assert not ok.interferes
    st = ok.settings
    # a clean export is registered to well within the tolerance (measured: 1e-16 pitch, every
    # tooth within 1e-6 pitch) and its slivers are far thinner than its chord (measured 0.09 µm)
    for key in ("fs", "cs"):
        assert abs(st[f"{key}_registration_offset_pitch"]) < 1e-3 * REGISTRATION_TOL_PITCH
        assert st[f"{key}_registration_scatter_pitch"] < 1e-2 * REGISTRATION_TOL_PITCH
    assert st["overlap_thickness_max_mm"] < 0.2e-3
    assert st["fs_tip_radius_mm"] == pytest.approx(28.2173, abs=1e-4)
    assert st["cs_root_radius_mm"] == pytest.approx(28.6537, abs=1e-4)
    # the same meshes under 3 % more deflection than the CS was made for (a coning cup's open end)
    dd = d.with_(**{"wave_generator.deflection_coeff": d.wave_generator.deflection_coeff * 1.03})
    bad = check_files(out / "fs.stl", out / "cs.stl", dd, n_psi=8)
    ref = check_design(dd, n_psi=8, cs=cs_curve(d))
    assert bad.interferes and ref.interferes
    for w in range(8):
        assert set(bad.teeth[w]) <= set(ref.teeth[w])  # the meshes can hide slivers thinner than their chord
        assert len(bad.teeth[w]) >= len(ref.teeth[w]) // 2
    np.testing.assert_allclose(bad.overlap_area_mm2, ref.overlap_area_mm2, rtol=0.05)
    # the largest chord allowed (0.003·m) does not hide it, nor 1 % more deflection (2.6 µm deep, 1.2 µm thick)
    worst = check_files(out / "fs.stl", out / "cs.stl", dd, n_psi=8, chord_mm=CHORD_MAX_MODULES * d.gear.module_mm)
    assert worst.interferes
    for w in range(8):  # only the shallowest overlaps, at the ends of the contact zone, are dropped
        assert set(worst.teeth[w]) <= set(bad.teeth[w]) and len(worst.teeth[w]) >= len(bad.teeth[w]) // 2
    assert worst.overlap_area_mm2.max() >= 0.9 * bad.overlap_area_mm2.max()
    d1 = d.with_(**{"wave_generator.deflection_coeff": d.wave_generator.deflection_coeff * 1.01})
    assert check_files(
        out / "fs.stl", out / "cs.stl", d1, n_psi=8, chord_mm=CHORD_MAX_MODULES * d.gear.module_mm
    ).interferes


@pytest.mark.cad
@pytest.mark.parametrize("pitches", [0.5, 0.25, 0.1, 0.01, -0.01, -0.25, 0.003])
def test_a_cs_rotated_by_a_fraction_of_a_pitch_is_refused(stls, tmp_path, pitches):
    d, out = stls
    cs = _rotated(out / "cs.stl", tmp_path / "cs.stl", pitches, d.gear.z_circ)
    msg = _refusal(out / "fs.stl", cs, d)
    assert msg.startswith("circular spline STL rotation"), msg
    got = float(re.search(r"= ([+-][0-9.]+) pitch", msg).group(1))
    assert abs(got) == pytest.approx(abs(pitches), abs=1e-4)  # ±0.5 are the same rotation
    if abs(pitches) < 0.5:
        assert got == pytest.approx(pitches, abs=1e-4)


@pytest.mark.cad
@pytest.mark.parametrize("pitches", [0.5, 0.01])
def test_a_rotated_fs_is_refused(stls, tmp_path, pitches):
    d, out = stls
    fs = _rotated(out / "fs.stl", tmp_path / "fs.stl", pitches, d.gear.z_flex)
    msg = _refusal(fs, out / "cs.stl", d)
    assert msg.startswith("flexspline STL rotation") and f"{pitches:+.4f} pitch" in msg.replace("-0.5000", "+0.5000")


@pytest.mark.cad
def test_a_cs_turned_by_whole_pitches_is_the_same_part(stls, tmp_path):
    d, out = stls
    for k in (1, -3):
        cs = _rotated(out / "cs.stl", tmp_path / f"cs{k}.stl", float(k), d.gear.z_circ)
        r = check_files(out / "fs.stl", cs, d, n_psi=8)
        assert not r.interferes
        assert abs(r.settings["cs_registration_offset_pitch"]) < 1e-5
    # below the tolerance it passes, and the offset is reported
    cs = _rotated(out / "cs.stl", tmp_path / "cs_small.stl", 0.5 * REGISTRATION_TOL_PITCH, d.gear.z_circ)
    r = check_files(out / "fs.stl", cs, d, n_psi=8)
    assert r.settings["cs_registration_offset_pitch"] == pytest.approx(0.5 * REGISTRATION_TOL_PITCH, rel=1e-3)
    assert r.settings["cs_registration_offset_deg"] == pytest.approx(0.5e-3 * 360 / 162, rel=1e-3)


@pytest.mark.cad
@pytest.mark.parametrize(
    ("part", "k", "field"),
    [
        ("cs", 0.001, "circular spline STL tip radius"),  # in metres
        ("cs", 1000.0, "circular spline STL tip radius"),  # in µm
        ("cs", 1.01, "circular spline STL tip radius"),  # another part
        ("fs", 0.001, "flexspline STL tip radius"),
        ("fs", 1000.0, "flexspline STL tip radius"),
    ],
)
def test_both_meshes_radii_are_checked(stls, tmp_path, part, k, field):
    d, out = stls
    p = _scaled(out / f"{part}.stl", tmp_path / f"{part}.stl", k)
    fs, cs = (p, out / "cs.stl") if part == "fs" else (out / "fs.stl", p)
    msg = _refusal(fs, cs, d)
    assert msg.startswith(field), msg
    assert ("wrong units" in msg) is (k != 1.01)


@pytest.mark.cad
def test_the_fs_bore_and_root_are_checked(stls, tmp_path):
    d, out = stls
    r_bore = d.r_m - d.gear.rim_mm / 2

    def grow(limit, k):
        def fn(V):
            R = np.hypot(V[:, 0], V[:, 1])
            V[R < limit, :2] *= k
            return V

        return fn

    fs = _variant(out / "fs.stl", tmp_path / "bore.stl", grow(r_bore + 0.1, 1.01))  # a thinner rim
    assert _refusal(fs, out / "cs.stl", d).startswith("flexspline STL bore radius")
    # the root lowered by 0.2 mm (0.57·m): the teeth are deeper than the design's
    r_root = 27.6989

    def deepen(V):
        R = np.hypot(V[:, 0], V[:, 1])
        sel = R < r_root + 1e-4
        sel &= R > r_bore + 0.1
        V[sel, :2] *= ((R[sel] - 0.2) / R[sel])[:, None]
        return V

    fs = _variant(out / "fs.stl", tmp_path / "root.stl", deepen)
    assert _refusal(fs, out / "cs.stl", d).startswith("flexspline STL root radius")


@pytest.mark.cad
def test_swapped_meshes_are_named_as_such(stls):
    d, out = stls
    msg = _refusal(out / "cs.stl", out / "fs.stl", d)
    assert "the meshes look swapped" in msg and "units" not in msg
    assert "external teeth" in _refusal(out / "cs.stl", out / "cs.stl", d)
    assert "internal teeth" in _refusal(out / "fs.stl", out / "fs.stl", d)


@pytest.mark.cad
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_vertices_are_named_not_holes(stls, tmp_path, bad):
    d, out = stls

    def fn(V):
        V[[5, 100]] = bad
        return V

    msg = _refusal(_variant(out / "cs.stl", tmp_path / "nan.stl", fn), out / "cs.stl", d)
    msg2 = _refusal(out / "fs.stl", _variant(out / "cs.stl", tmp_path / "nan2.stl", fn), d)
    for m in (msg, msg2):
        assert "NaN or infinite vertices" in m and "holes" not in m, m
    assert msg.startswith("flexspline STL") and msg2.startswith("circular spline STL")


@pytest.mark.parametrize(
    ("name", "value"),
    [
        ("chord_mm", math.nan),
        ("chord_mm", math.inf),
        ("chord_mm", 0.0),
        ("chord_mm", -1e-3),
        ("chord_mm", 1e3),  # 1e6 µm
        ("chord_mm", 1.01 * CHORD_MAX_MODULES * 0.35),  # just above 0.003·m
        ("chord_mm", "1e-3"),
        ("chord_mm", True),
        ("n_psi", 0),
        ("n_psi", -3),
        ("n_psi", 7),
        ("n_psi", 8.5),
        ("n_psi", 36.0),
        ("n_psi", 100_001),
        ("n_psi", True),
    ],
    ids=lambda v: repr(v) if not isinstance(v, str) or v in ("1e-3",) else v,
)
def test_every_numeric_keyword_is_validated(tmp_path, name, value):
    """Before any mesh is read: the keyword, its value and the allowed range in one line."""
    args = {"n_psi": 8, "chord_mm": 1e-3} | {name: value}
    with pytest.raises(ParameterError) as e:
        check_files(tmp_path / "none.stl", tmp_path / "none.stl", preset("paper-optimized"), **args)
    msg = str(e.value)
    assert e.value.field == name and msg.startswith(f"{name} = {value!r} is not allowed"), msg
    assert "[" in msg and "]" in msg and "\n" not in msg
    if name == "chord_mm":
        assert "0.00105] mm" in msg and "hide interference" in msg


@pytest.mark.cad
def test_the_chord_bounds_scale_with_the_module(stls):
    d, out = stls
    m = d.gear.module_mm
    r = check_files(out / "fs.stl", out / "cs.stl", d, n_psi=8, chord_mm=CHORD_MAX_MODULES * m)
    assert not r.interferes and r.settings["overlap_thickness_tol_mm"] == CHORD_MAX_MODULES * m
    d2 = d.with_(**{"gear.module_mm": 0.05})
    with pytest.raises(ParameterError, match=r"chord_mm = 0.001 is not allowed: .*0.00015\] mm"):
        check_files(out / "fs.stl", out / "cs.stl", d2, n_psi=8)


@pytest.mark.cad
def test_garbage_meshes_exit_2_never_a_false_all_clear(stls, tmp_path, capsys):
    import trimesh

    d, out = stls
    fs, cs = out / "fs.stl", out / "cs.stl"
    data = fs.read_bytes()
    cases = {}
    (tmp_path / "empty.stl").write_bytes(b"")
    cases["empty.stl"] = "empty"
    (tmp_path / "trunc.stl").write_bytes(data[: len(data) // 2])
    cases["trunc.stl"] = "truncated"
    m = trimesh.load(str(fs))
    holes = trimesh.Trimesh(m.vertices, m.faces[10:], process=False)
    holes.export(str(tmp_path / "holes.stl"))
    cases["holes.stl"] = "holes"
    _scaled(fs, tmp_path / "um.stl", 1000.0)
    cases["um.stl"] = "units"
    _variant(fs, tmp_path / "nan.stl", lambda V: np.where(np.arange(len(V))[:, None] == 3, np.nan, V))
    cases["nan.stl"] = "NaN"
    for name, word in cases.items():
        rc = main(["check", str(tmp_path / name), str(cs), "--preset", "paper-optimized", "--n-psi", "8",
                   "--out", str(tmp_path / "o")])  # fmt: skip
        err = capsys.readouterr().err
        assert rc == 2, name
        assert word in err and "Traceback" not in err and err.count("\n") == 1, (name, err)
    # the CS side: rotated by half a pitch, in metres, swapped with the FS
    cs_cases = {
        "half-pitch": (fs, _rotated(cs, tmp_path / "cs_half.stl", 0.5, d.gear.z_circ), "rotation"),
        "metres": (fs, _scaled(cs, tmp_path / "cs_m.stl", 0.001), "units"),
        "swapped": (cs, fs, "swapped"),
    }
    for name, (a, b, word) in cs_cases.items():
        for chord in ("0.001", "nan", "1e6", "0", "-1"):
            rc = _main(["check", str(a), str(b), "--preset", "paper-optimized", "--n-psi", "8", "--chord-mm", chord,
                        "--out", str(tmp_path / "o")])  # fmt: skip
            err = capsys.readouterr().err
            assert rc == 2, (name, chord)
            assert "Traceback" not in err and (word if chord == "0.001" else "chord") in err, (name, chord, err)
            if chord == "0.001":  # the flag itself may be refused by argparse (usage line + error)
                assert err.count("\n") == 1, (name, err)
    # a design with other tooth counts than the meshes
    p = tmp_path / "z.toml"
    p.write_text('name = "z"\n[gear]\nz_flex = 158\nz_circ = 160\n')
    assert main(["check", str(fs), str(cs), "--params", str(p), "--n-psi", "8", "--out", str(tmp_path / "o")]) == 2
    assert "tooth counts" in capsys.readouterr().err
    assert main(["check", str(fs), "--preset", "paper-optimized"]) == 2
