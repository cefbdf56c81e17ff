"""One concept, one name (issue 12 item 5): an old name still works, with a one-line notice, and
gives the same result as the new one; what swgcad writes uses the new names only."""

from __future__ import annotations

import json
import sys
import warnings
from dataclasses import fields

import pytest

import swgcad
from swgcad.cli import _chord_mm, build_parser, main
from swgcad.errors import ParameterError
from swgcad.io.tables import CS_FLANK_COLUMNS, write_cs_flank_csv
from swgcad.params import (
    AnalysisSettings,
    Gear,
    SwgcadDeprecationWarning,
    WaveGenerator,
    design_from_dict,
    load_design,
    preset,
    save_design,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

OLD = {"name": "v", "gear": {"rim": 2.5}, "wave_generator": {"deflection": 0.95}}
NEW = {"name": "v", "gear": {"rim_coeff": 2.5}, "wave_generator": {"deflection_coeff": 0.95}}


def _toml(data: dict) -> str:
    return "".join(f'name = "{data["name"]}"\n' if k == "name" else f"[{k}]\n" + "".join(
        f"{kk} = {vv}\n" for kk, vv in v.items()) for k, v in data.items())  # fmt: skip


def _write(path, data):
    path.write_text(_toml(data) if path.suffix == ".toml" else json.dumps(data))
    return path


def _header(path) -> list[str]:
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    return lines[0].split(",")


# --------------------------------------------------------------------------- design keys
@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_old_file_keys_load_with_a_notice_and_give_the_same_design(tmp_path, suffix):
    old, new = _write(tmp_path / f"old{suffix}", OLD), _write(tmp_path / f"new{suffix}", NEW)
    with pytest.warns(DeprecationWarning) as rec:
        d_old = load_design(old)
    kind = suffix[1:].upper()
    assert sorted(str(w.message) for w in rec) == [
        f"{kind} key gear.rim is deprecated, use gear.rim_coeff",
        f"{kind} key wave_generator.deflection is deprecated, use wave_generator.deflection_coeff",
    ]
    assert all(issubclass(w.category, SwgcadDeprecationWarning) for w in rec)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the new names: no notice
        d_new = load_design(new)
    assert d_old == d_new
    assert (d_new.gear.rim_coeff, d_new.wave_generator.deflection_coeff) == (2.5, 0.95)
    assert d_new.gear.rim_mm == pytest.approx(2.5 * 0.35) and d_new.u0 == pytest.approx(0.95 * 0.35)


def test_old_keywords_dotted_overrides_and_attributes_still_work():
    with pytest.warns(DeprecationWarning, match=r"Gear\.rim is deprecated, use Gear\.rim_coeff") as rec:
        g = Gear(rim=2.5)
    assert rec[0].filename == __file__  # the notice points at the caller, not into swgcad
    assert g == Gear(rim_coeff=2.5)
    with pytest.warns(DeprecationWarning, match="use WaveGenerator.deflection_coeff"):
        assert WaveGenerator(deflection=0.95) == WaveGenerator(deflection_coeff=0.95)
    base = preset("paper-initial")
    with pytest.warns(DeprecationWarning) as rec:
        d_old = base.with_(**{"gear.rim": 2.5, "wave_generator.deflection": 0.95})
    assert sorted(str(w.message) for w in rec) == [
        "key gear.rim is deprecated, use gear.rim_coeff",
        "key wave_generator.deflection is deprecated, use wave_generator.deflection_coeff",
    ]
    assert d_old == base.with_(**{"gear.rim_coeff": 2.5, "wave_generator.deflection_coeff": 0.95})
    with pytest.warns(DeprecationWarning, match="rim_coeff"):
        assert d_old.gear.rim == 2.5
    with pytest.warns(DeprecationWarning, match="deflection_coeff"):
        assert d_old.wave_generator.deflection == 0.95
    with pytest.warns(DeprecationWarning, match="use AnalysisSettings"):
        from swgcad.params import Analysis
    assert Analysis is AnalysisSettings
    with pytest.warns(DeprecationWarning, match="use AnalysisSettings"):
        assert swgcad.Analysis is AnalysisSettings


def test_an_old_and_a_new_name_together_are_refused():
    with pytest.raises(ParameterError, match=r"gear\.rim .*gear\.rim_coeff"):
        design_from_dict({"gear": {"rim": 2.0, "rim_coeff": 2.5}})
    with pytest.raises(ParameterError, match="deflection_coeff"):
        WaveGenerator(deflection=1.0, deflection_coeff=1.0)
    with pytest.raises(ParameterError) as e:
        design_from_dict({"wave_generator": {"deflection_coeff": -1}})
    assert e.value.field == "wave_generator.deflection_coeff"  # errors name the new key


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_a_saved_design_uses_only_the_new_names(tmp_path, suffix):
    with pytest.warns(DeprecationWarning):
        d = design_from_dict(OLD)
    text = save_design(d, tmp_path / f"d{suffix}").read_text()
    data = tomllib.loads(text) if suffix == ".toml" else json.loads(text)
    assert set(data["gear"]) == {f.name for f in fields(Gear)}
    assert set(data["wave_generator"]) == {f.name for f in fields(WaveGenerator)}
    assert "rim" not in data["gear"] and "deflection" not in data["wave_generator"]
    assert (data["gear"]["rim_coeff"], data["wave_generator"]["deflection_coeff"]) == (2.5, 0.95)
    for name, p in swgcad.PRESETS.items():  # the presets are spelt the new way too
        assert "rim_coeff" in p.to_dict()["gear"] and "deflection_coeff" in p.to_dict()["wave_generator"], name


def test_old_design_keys_through_the_cli_give_the_same_files_and_a_note(tmp_path, capsys):
    old, new = _write(tmp_path / "old.toml", OLD), _write(tmp_path / "new.toml", NEW)
    assert main(["profile", "--params", str(new), "--points", "50", "--out", str(tmp_path / "n")]) == 0
    assert capsys.readouterr().err == ""
    assert main(["profile", "--params", str(old), "--points", "50", "--out", str(tmp_path / "o")]) == 0
    assert capsys.readouterr().err.splitlines() == [
        "swgcad: note: TOML key gear.rim is deprecated, use gear.rim_coeff",
        "swgcad: note: TOML key wave_generator.deflection is deprecated, use wave_generator.deflection_coeff",
    ]
    for f in ("design.toml", "fs_tooth_flank.csv", "fs_tooth_outline.csv"):
        assert (tmp_path / "o" / f).read_bytes() == (tmp_path / "n" / f).read_bytes(), f
    saved = tomllib.loads((tmp_path / "o" / "design.toml").read_text())
    assert "rim_coeff" in saved["gear"] and "rim" not in saved["gear"]


# --------------------------------------------------------------------------- flags
P = ["--preset", "paper-initial"]


@pytest.mark.parametrize(
    ("old", "new"),
    [
        (["check", *P, "--angles", "36"], ["check", *P, "--n-psi", "36"]),
        (["design", *P, "--wg-angle", "15"], ["design", *P, "--wg-angle-deg", "15"]),
    ],
    ids=["--angles", "--wg-angle"],
)
def test_an_old_flag_parses_like_the_new_one_with_a_note(capsys, old, new):
    parser = build_parser()
    a_new = vars(parser.parse_args(new))
    assert capsys.readouterr().err == ""
    a_old = vars(parser.parse_args(old))
    assert capsys.readouterr().err == f"swgcad: note: {old[-2]} is deprecated, use {new[-2]}\n"
    assert a_old == a_new


@pytest.mark.parametrize("command", ["design", "check"])
def test_chord_um_is_the_old_spelling_of_chord_mm(capsys, command):
    parser = build_parser()
    a_new = parser.parse_args([command, *P, "--chord-mm", "0.002"])
    assert capsys.readouterr().err == ""
    a_old = parser.parse_args([command, *P, "--chord-um", "2"])
    err = capsys.readouterr().err
    assert err.startswith("swgcad: note: --chord-um is deprecated, use --chord-mm") and err.count("\n") == 1
    assert _chord_mm(a_old)[0] == pytest.approx(_chord_mm(a_new)[0]) == pytest.approx(0.002)
    assert _chord_mm(parser.parse_args([command, *P]))[0] == pytest.approx(0.001)  # the default: 1 µm, as before


def test_an_old_flag_gives_the_same_error_as_the_new_one(tmp_path, capsys):
    assert main(["check", *P, "--n-psi", "2", "--out", str(tmp_path / "n")]) == 2
    err_new = capsys.readouterr().err.splitlines()
    assert main(["check", *P, "--angles", "2", "--out", str(tmp_path / "o")]) == 2
    err_old = capsys.readouterr().err.splitlines()
    assert err_old == ["swgcad: note: --angles is deprecated, use --n-psi", *err_new]
    assert len(err_new) == 1 and err_new[0].startswith("swgcad: error: --n-psi")


# --------------------------------------------------------------------------- cs_flank.csv
def test_cs_flank_csv_of_the_conjugate_command_has_the_one_column_set(tmp_path, capsys):
    from swgcad.meshing.conjugate import solve

    d = preset("paper-initial")
    cs = solve(d)
    p = write_cs_flank_csv(tmp_path / "lib" / "cs_flank.csv", cs, ["extra comment"])
    assert _header(p) == list(CS_FLANK_COLUMNS) == ["x_mm", "y_mm", "nx", "ny", "branch", "s_mm", "phi1_deg"]
    assert "# extra comment" in p.read_text()
    rows = [ln.split(",") for ln in p.read_text().splitlines() if not ln.startswith("#")][1:]
    assert len(rows) == len(cs.flank)
    conj = [r for r in rows if r[5] != "nan"]  # conjugate points carry s and φ1*, trajectory points do not
    assert conj and all(r[4] != "0" for r in conj) and all(r[6] == "nan" for r in rows if r[5] == "nan")
    assert main(["conjugate", *P, "--out", str(tmp_path / "cli")]) == 0
    capsys.readouterr()
    assert _header(tmp_path / "cli" / "cs_flank.csv") == list(CS_FLANK_COLUMNS)


@pytest.mark.cad
@pytest.mark.slow
def test_cs_flank_csv_of_the_design_export_has_the_same_columns(tmp_path, capsys):
    pytest.importorskip("cadquery")
    from swgcad.cad.parts import build
    from swgcad.io.design_files import export_all

    d = preset("paper-initial")
    export_all(build(d), tmp_path / "cad", ("dxf",))
    assert main(["conjugate", *P, "--out", str(tmp_path / "cli")]) == 0
    capsys.readouterr()
    assert _header(tmp_path / "cad" / "cs_flank.csv") == _header(tmp_path / "cli" / "cs_flank.csv")


def test_the_cs_definition_key_has_one_name_and_the_old_one_still_loads(tmp_path):
    """Issue 12 item 5: ``analysis.cs`` was a sixth meaning of "cs"; it is ``analysis.cs_definition``,
    the name the results already carried in their settings."""
    import warnings

    from swgcad.params import AnalysisSettings, load_design, save_design

    new = preset("paper-initial").with_(**{"analysis.cs_definition": "dca"})
    with pytest.warns(DeprecationWarning, match=r"analysis\.cs is deprecated, use analysis\.cs_definition"):
        old = preset("paper-initial").with_(**{"analysis.cs": "dca"})
    assert old == new
    with pytest.warns(DeprecationWarning, match="cs_definition"):
        assert AnalysisSettings(cs="dca") == AnalysisSettings(cs_definition="dca")
    save_design(new, tmp_path / "d.toml")
    text = (tmp_path / "d.toml").read_text()
    assert 'cs_definition = "dca"' in text and "\ncs = " not in text
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert load_design(tmp_path / "d.toml") == new
