"""Bad inputs at the public edge (issue 11 §6–§8): each is a ParameterError naming the field, the
value and what is allowed; never a crash, a hang or a silent acceptance.  Fast: no CAD kernel
except where marked."""

import json
import math
import os
import stat

import pytest

from swgcad import ParameterError, flex_tooth, preset
from swgcad._io import MANIFEST_NAME, OutputRun, write_atomic, write_text_atomic
from swgcad.cad.parts import build
from swgcad.params import (
    MAX_CHECK_POSES,
    MAX_RING_SAMPLES,
    NAME_MAX_CHARS,
    AnalysisSettings,
    Design,
    Gear,
    WaveGenerator,
    check_pose_budget,
    design_from_dict,
    load_design,
    save_design,
)

D = preset("paper-initial")


# --------------------------------------------------------------------------- huge numbers
@pytest.mark.parametrize("value", [10**400, -(10**400), 10**5000], ids=["1e400", "-1e400", "1e5000"])
def test_huge_integer_is_a_parameter_error(value):
    with pytest.raises(ParameterError) as e:
        Gear(module_mm=value)
    assert e.value.field == "gear.module_mm"
    assert len(str(e.value)) < 300  # the value is shortened, not printed in full
    with pytest.raises(ParameterError, match="gear.z_flex"):
        Gear(z_flex=value)


@pytest.mark.parametrize("digits", [400, 5000])
def test_long_integer_literal_in_toml_and_json(tmp_path, digits):
    lit = "1" * digits
    for name, text in (("a.toml", f"[gear]\nmodule_mm = {lit}\n"), ("a.json", f'{{"gear": {{"module_mm": {lit}}}}}')):
        p = tmp_path / name
        p.write_text(text)
        with pytest.raises(ParameterError) as e:
            load_design(p)
        assert e.value.field in ("gear.module_mm", "params file"), e.value.field


def test_deeply_nested_json_and_toml(tmp_path):
    p = tmp_path / "deep.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(ParameterError, match="params file"):
        load_design(p)
    p = tmp_path / "deep2.json"
    p.write_text('{"gear": {"module_mm": ' + "[" * 500 + "]" * 500 + "}}")
    with pytest.raises(ParameterError, match="gear.module_mm"):
        load_design(p)
    p = tmp_path / "deep.toml"
    p.write_text("a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(ParameterError, match="params file"):
        load_design(p)


def test_oversized_design_file_is_refused_unread(tmp_path):
    p = tmp_path / "big.toml"
    p.write_text("# " + "x" * 2_000_000 + "\n")
    with pytest.raises(ParameterError, match="at most"):
        load_design(p)


@pytest.mark.parametrize("fn", ["load", "save"])
def test_nul_in_file_name(tmp_path, fn):
    bad = str(tmp_path / "a\0b.toml")
    with pytest.raises(ParameterError, match="NUL"):
        load_design(bad) if fn == "load" else save_design(D, bad)
    with pytest.raises(ParameterError, match="NUL"):
        write_text_atomic(bad, "x")


# --------------------------------------------------------------------------- field paths
def test_cs_tooth_errors_name_the_real_path(tmp_path):
    p = tmp_path / "cs.toml"
    p.write_text("[analysis]\ncs_definition = 'dca'\n[analysis.cs_tooth]\naddendum = -1\n")
    with pytest.raises(ParameterError) as e:
        load_design(p)
    assert e.value.field == "analysis.cs_tooth.addendum"
    with pytest.raises(ParameterError) as e:
        D.with_(**{"analysis.cs_tooth.addendum": 5.0})
    assert e.value.field == "analysis.cs_tooth.addendum"
    d = D.with_(**{"analysis.cs_tooth.addendum": 0.6})
    assert d.analysis.cs_tooth.addendum == 0.6 and d.analysis.cs_tooth.rho_convex == D.tooth.rho_convex


def test_wave_generator_errors_name_the_key_of_the_file():
    with pytest.raises(ParameterError) as e:
        WaveGenerator(shape="triangle")
    assert e.value.field == "wave_generator.shape"
    with pytest.raises(ParameterError) as e:
        design_from_dict({"wave_generator": {"deflection_coeff": math.nan}})
    assert e.value.field == "wave_generator.deflection_coeff"
    with pytest.raises(ParameterError) as e:
        AnalysisSettings(mapping=["distributed"])  # unhashable, not a string
    assert e.value.field == "analysis.mapping"


# --------------------------------------------------------------------------- names (§7)
@pytest.mark.parametrize(
    "name", ["..", ".", "...", "", " ", "a\0b", "a\tb", "a\nb", "a\x1bb", "x" * (NAME_MAX_CHARS + 1), "a/b", ".hidden",
             "trailing.", "trailing ", "a\\b", "é" * 3, 5, None],
)  # fmt: skip
def test_bad_design_names(name):
    with pytest.raises(ParameterError) as e:
        Design(name=name)
    assert e.value.field == "name" and "characters" in e.value.allowed


@pytest.mark.parametrize("name", ["custom", "paper-initial-opt", "my design 2", "v1.2+rc_3", "x" * NAME_MAX_CHARS])
def test_good_design_names(name):
    assert Design(name=name).name == name


# --------------------------------------------------------------------------- resource bounds (§8)
def test_ring_product_is_bounded_before_allocating():
    """z 5000/5002 with n_profile 200 000 is inside every single range but allocated ~24 GiB."""
    with pytest.raises(ParameterError) as e:
        design_from_dict({"gear": {"z_flex": 5000, "z_circ": 5002}, "analysis": {"n_profile": 200_000, "n_phi": 100}})
    msg = str(e.value)
    assert "gear.z_circ" in msg and "analysis.n_profile" in msg
    n = MAX_RING_SAMPLES // 5002
    design_from_dict({"gear": {"z_flex": 5000, "z_circ": 5002}, "analysis": {"n_profile": n, "n_phi": 100}})
    assert D.gear.z_circ * D.analysis.n_profile * 50 < MAX_RING_SAMPLES  # the defaults are far inside


def test_phi_profile_product_names_both_fields():
    with pytest.raises(ParameterError) as e:
        Design(analysis=AnalysisSettings(n_phi=1_000_000, n_profile=1000))
    assert "analysis.n_phi" in str(e.value) and "analysis.n_profile" in str(e.value)


def test_pose_budget():
    check_pose_budget(360, 160)
    with pytest.raises(ParameterError, match="--n-psi .*gear.z_flex"):
        check_pose_budget(MAX_CHECK_POSES // 160 + 1, 160, "--n-psi")


# --------------------------------------------------------------------------- FlexTooth
TOOTH = flex_tooth(D)


@pytest.mark.parametrize("n", [-5, 0, 1, 30_000_000, 2.5, "5", True, math.nan, None])
def test_sample_count_is_checked(n):
    with pytest.raises(ParameterError, match=r"sample\(n\)"):
        TOOTH.sample(n)


def test_sample_good_counts():
    assert len(TOOTH.sample(2)[0]) >= 2 and len(TOOTH.sample(400.0)[0]) >= 400


@pytest.mark.parametrize("s", [[math.nan], [0.1, math.inf], [-0.01], [TOOTH.length * 1.001], "abc", [[0.1, -1.0]]])
def test_points_outside_the_flank_are_refused(s):
    with pytest.raises(ParameterError, match=r"points\(s\)"):
        TOOTH.points(s)


def test_points_on_the_flank_ends_are_accepted():
    xy, n = TOOTH.points([0.0, TOOTH.length])
    assert xy.shape == (2, 2) and n.shape == (2, 2)
    assert TOOTH.points([])[0].shape == (0, 2)


def test_outline_and_ring_counts_are_checked():
    with pytest.raises(ParameterError):
        TOOTH.outline_points(0, 6)
    with pytest.raises(ParameterError, match="ring points"):
        TOOTH.ring_points(1_000_000, 6)


# --------------------------------------------------------------------------- build keywords
@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"shaft_diameter_mm": -5}, "shaft_diameter_mm"),
        ({"shaft_diameter_mm": math.nan}, "shaft_diameter_mm"),
        ({"bearing_mm": -1}, "bearing_mm"),
        ({"bearing_mm": 1e6}, "bearing_mm"),
        ({"bearing_mm": "1"}, "bearing_mm"),
        ({"bore_diameter_mm": math.inf}, "bore_diameter_mm"),
        ({"outer_diameter_mm": 10**400}, "outer_diameter_mm"),  # (400 digits: pytest can name it)
        ({"bolt_holes": "12,2.5,61.5"}, "bolt_holes"),
        ({"bolt_holes": (True, 2.5, 61.5)}, "bolt_holes"),
        ({"bolt_holes": (12, True, 61.5)}, "bolt_holes[1]"),
        ({"bolt_holes": (12, "2.5", 61.5)}, "bolt_holes[1]"),
        ({"bolt_holes": (12, 2.5, math.nan)}, "bolt_holes[2]"),
        ({"bolt_holes": (12.0, 2.5, 61.5)}, "bolt_holes"),
        ({"bolt_holes": (12, 2.5)}, "bolt_holes"),
        ({"variant": "cup", "cup": {"wall_factor": "0.8"}}, "cup.wall_factor"),
        ({"variant": "cup", "cup": {"length_factor": math.inf}}, "cup.length_factor"),
        ({"variant": "cup", "cup": {"colour": 1.0}}, "cup.colour"),
        ({"variant": "cup", "cup": "thin"}, "cup"),
        ({"variant": 3}, "variant"),
        ({"progress": "yes"}, "progress"),
    ],
)
def test_build_keywords_are_checked_before_the_kernel(kw, field):
    with pytest.raises(ParameterError) as e:
        build(D, **kw)
    assert e.value.field.split(" ")[0] == field


@pytest.mark.cad
def test_build_reports_progress():
    calls = []
    build(D, progress=lambda stage, f: calls.append((stage, f)))
    fr = [f for _, f in calls]
    assert calls[0] == ("circular spline: conjugate solve", 0.0) and calls[-1] == ("done", 1.0)
    assert "flexspline" in [c for c, _ in calls]
    assert fr == sorted(fr) and len(calls) >= 5


# --------------------------------------------------------------------------- atomic files (§7)
@pytest.mark.parametrize("mask", [0o022, 0o077, 0o002])
def test_files_honour_the_umask(tmp_path, mask):
    old = os.umask(mask)
    try:
        p = write_text_atomic(tmp_path / "a.txt", "x")
        q = write_atomic(tmp_path / "b.bin", lambda t: t.write_bytes(b"1"))
    finally:
        os.umask(old)
    for f in (p, q):
        assert stat.S_IMODE(f.stat().st_mode) == 0o666 & ~mask


@pytest.mark.parametrize("exc", [RuntimeError, KeyboardInterrupt, SystemExit])
def test_a_failed_write_leaves_nothing(tmp_path, exc):
    def writer(t):
        t.write_text("half")
        raise exc()

    with pytest.raises(exc):
        write_atomic(tmp_path / "a.step", writer)
    assert list(tmp_path.iterdir()) == []


def _names(folder):
    return sorted(p.name for p in folder.iterdir() if p.name != MANIFEST_NAME)


def _run(folder, command, design, names, fail=False):
    try:
        with OutputRun(command, design):
            for n in names:
                write_text_atomic(folder / n, f"{design} {n}")
            if fail:
                raise RuntimeError("boom")
    except RuntimeError:
        pass


def test_a_rerun_removes_its_stale_files_and_nothing_else(tmp_path):
    (tmp_path / "mine.txt").write_text("not swgcad's")
    _run(tmp_path, "design", "A", ["a.step", "b.stl", "cad_report.json"])
    assert _names(tmp_path) == ["a.step", "b.stl", "cad_report.json", "mine.txt"]
    _run(tmp_path, "design", "B", ["a.step", "cad_report.json"])
    assert _names(tmp_path) == ["a.step", "cad_report.json", "mine.txt"]
    assert (tmp_path / "cad_report.json").read_text() == "B cad_report.json"
    data = json.loads((tmp_path / MANIFEST_NAME).read_text())
    assert data["runs"] == {"design": {"design": "B", "files": ["a.step", "cad_report.json"]}}


def test_other_commands_of_the_same_design_are_kept(tmp_path):
    _run(tmp_path, "profile", "A", ["fs_tooth.png", "design.toml"])
    _run(tmp_path, "conjugate", "A", ["cs_profile.csv"])
    _run(tmp_path, "profile", "A", ["fs_tooth.png"])  # a rerun drops only its own old file
    assert _names(tmp_path) == ["cs_profile.csv", "fs_tooth.png"]
    _run(tmp_path, "profile", "B", ["fs_tooth.png"])  # another design: the folder is B's now
    assert _names(tmp_path) == ["fs_tooth.png"]


def test_a_failed_run_removes_nothing_but_is_recorded(tmp_path):
    _run(tmp_path, "design", "A", ["a.step", "b.stl"])
    _run(tmp_path, "design", "B", ["c.step"], fail=True)
    assert _names(tmp_path) == ["a.step", "b.stl", "c.step"]
    _run(tmp_path, "design", "B", ["a.step"])
    assert _names(tmp_path) == ["a.step"]


def test_a_forged_manifest_cannot_remove_anything_outside(tmp_path):
    outside = tmp_path / "keep.txt"
    outside.write_text("x")
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / "sub").mkdir()
    (folder / ".hidden").write_text("x")
    (folder / "link").symlink_to(outside)
    forged = {"swgcad_manifest": 1, "runs": {"design": {"design": "A", "files": [
        "../keep.txt", str(outside), "sub", ".hidden", "link", "", None, 5, MANIFEST_NAME]}}}  # fmt: skip
    (folder / MANIFEST_NAME).write_text(json.dumps(forged))
    _run(folder, "design", "A", ["a.step"])
    assert outside.exists() and (folder / "sub").is_dir() and (folder / ".hidden").exists()
    assert (folder / "link").is_symlink()
    (folder / MANIFEST_NAME).write_text("{not json")
    _run(folder, "design", "A", ["a.step"])  # a damaged manifest counts as none
    assert json.loads((folder / MANIFEST_NAME).read_text())["runs"]["design"]["files"] == ["a.step"]
