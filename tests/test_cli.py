import csv

import pytest

from swgcad.cli import main


def _rows(path):
    with open(path) as f:
        return list(csv.reader(line for line in f if not line.startswith("#")))


def test_profile_writes_csv_png_and_prints_summary(tmp_path, capsys):
    assert main(["profile", "--preset", "paper-initial", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "27.3350" in out and "37.236" in out
    rows = _rows(tmp_path / "fs_tooth_flank.csv")
    assert rows[0] == ["s_mm", "x_mm", "y_mm", "nx", "ny", "segment"]
    assert len(rows) > 400
    assert (tmp_path / "fs_tooth.png").stat().st_size > 10_000
    assert (tmp_path / "design.toml").exists()


def test_bad_params_file_exit_2_one_line(tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text("[gear]\nmodule_mm = -1\n")
    assert main(["profile", "--params", str(p), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "gear.module_mm" in err and "Traceback" not in err
    assert not any(tmp_path.glob("*.csv"))


def test_missing_file_exit_2(tmp_path, capsys):
    assert main(["conjugate", "--params", str(tmp_path / "nope.toml")]) == 2
    assert "readable" in capsys.readouterr().err


@pytest.mark.parametrize("cmd", [["--help"], ["profile", "--help"], ["conjugate", "--help"]])
def test_help(cmd, capsys):
    with pytest.raises(SystemExit) as e:
        main(cmd)
    assert e.value.code == 0
    assert "usage" in capsys.readouterr().out


def test_conjugate_command(tmp_path, capsys):
    assert main(["conjugate", "--preset", "paper-optimized", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "distributed" in out and "classical" in out
    rows = _rows(tmp_path / "cs_profile.csv")
    assert rows[0] == ["x_mm", "y_mm"] and len(rows) > 500
    for f in ("conjugate_zones.json", "conjugate_zones.csv", "conjugate_zones.png", "cs_flank.csv", "cs_profile.png"):
        assert (tmp_path / f).stat().st_size > 100, f


@pytest.mark.slow
def test_analyze_with_compare(tmp_path, capsys):
    assert main(["analyze", "--preset", "paper-initial", "--compare", "paper-optimized", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "0.4550" in out and "0.4328" in out  # h_e of both designs, side by side
    import json

    data = json.loads((tmp_path / "report.json").read_text())
    assert set(data) == {"paper-initial", "paper-optimized"}
    s = data["paper-initial"]["summary"]
    assert s["cs_definition"] == "envelope" and abs(s["j_min_um"]) < 0.02
    assert len(data["paper-initial"]["backlash"]["psi_deg"]) == 360
    md = (tmp_path / "report.md").read_text()
    assert "backlash.png" in md and "| effective meshing height h_e (mm) | 0.4550 | 0.4328 |" in md
    for f in ("backlash.png", "backlash.svg", "trajectory_paper-initial.png", "profiles_paper-optimized.png",
              "flank_clearance_paper-initial.png", "conjugate_zones_paper-optimized.png"):  # fmt: skip
        assert (tmp_path / f).stat().st_size > 5_000, f


def test_analyze_bad_compare_exit_2(tmp_path, capsys):
    assert (
        main(["analyze", "--preset", "paper-initial", "--compare", str(tmp_path / "nope.toml"), "--out", str(tmp_path)])
        == 2
    )
    assert "readable" in capsys.readouterr().err
