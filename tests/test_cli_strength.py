"""swgcad strength (issue 14 §8): the report, its figures, and its refusals."""

from __future__ import annotations

import json

import pytest

from swgcad.cli import main


def _run(argv):
    try:
        return main(argv)
    except SystemExit as e:
        return e.code


def test_strength_writes_the_report_and_its_figures(tmp_path, capsys):
    code = _run(["strength", "--preset", "paper-optimized", "--torque", "30", "--material", "4340", "--speed-rpm",
                 "2000", "--n-psi", "6", "--out", str(tmp_path)])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0 and "rated torque of the rim" in out
    data = json.loads((tmp_path / "strength.json").read_text())
    # the loads carry the torque exactly, and the rim's amplitude is the thin-ring value to order u0/r_m
    assert data["load_sharing"]["torque_Nm"] == 30
    assert data["goodman"] > 1 and data["rated_torque_Nm"] > 30
    for f in ("rim_bending.png", "tooth_loads.png", "stiffness.png", "goodman.png", "strength.md"):
        assert (tmp_path / f).stat().st_size > 0


@pytest.mark.parametrize(
    "argv, needle",
    [(["--material", "unobtainium"], "unobtainium"), (["--torque", "-3"], "--torque"), (["--s-min", "1"], "--s-min"),
     (["--speed-rpm", "0"], "--speed-rpm"), (["--torque", "nan"], "--torque")],
)  # fmt: skip
def test_bad_strength_input_exits_2_with_one_line(argv, needle, tmp_path, capsys):
    code = _run(["strength", "--preset", "paper-optimized", "--out", str(tmp_path), *argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and needle in err[0], err


def test_with_a_root_fillet_the_tooth_root_is_rated_by_fe(tmp_path, capsys):
    code = _run(["strength", "--preset", "paper-optimized", "--fillets", "auto", "--torque", "30", "--n-psi", "6",
                 "--out", str(tmp_path)])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0 and "tooth root (FE" in out and "the drive's rating is the lower" in out
    data = json.loads((tmp_path / "strength.json").read_text())
    root = data["tooth_root"]
    # the cycle: from the rim's bending at the minor axis (compressive) up past its tension
    # at the major axis by the tooth's own root stress k·F_max/b
    assert root["k_MPa_per_N_per_mm"] * root["F_max_N"] / 10.0 > 1.0
    assert root["sigma_min_MPa"] < 0 < root["sigma_max_MPa"]
    assert 30 < root["rated_torque_Nm"] < data["rated_torque_Nm"]  # the root rates below the rim here
    assert (tmp_path / "tooth_stress.png").stat().st_size > 0
    # the largest load printed "over the tooth phases" is the one the root is rated with
    phases = data["load_sharing_over_the_tooth_phases"]
    assert phases["psi_span"] == "pitch" and phases["max_load_N"] == pytest.approx(root["F_max_N"], rel=1e-12)
    # its angles hold the revolution's tooth phases (here phase 0 only) and more between them
    assert phases["max_load_N"] >= data["load_sharing"]["max_load_N"]
    assert f"{phases['max_load_N']:.3f} N over the tooth phases" in out
