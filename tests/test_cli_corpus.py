"""A corpus of damaged design files and bad flags for every command (issue 11 §6–§7): each must
exit with status 2 and print exactly one line ``swgcad: error: …`` on stderr, never a traceback.
In-process through ``swgcad.cli.main`` (fast); signals through a real subprocess."""

import json
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from swgcad._io import MANIFEST_NAME
from swgcad.cli import main

ROOT = Path(__file__).resolve().parents[1]


def run(argv):
    """Exit status of ``swgcad argv`` in-process (argparse errors raise SystemExit)."""
    try:
        return main([str(a) for a in argv])
    except SystemExit as e:
        return e.code


def assert_one_line_error(capsys, code, *words):
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("swgcad: error: "), err
    assert "Traceback" not in err
    for w in words:
        assert w in err, (w, err)
    return err


# --------------------------------------------------------------------------- damaged files
TOML = {
    "truncated_table": ("[gear\nmodule_mm = 0.3", "valid TOML"),
    "truncated_value": ("[gear]\nmodule_mm = ", "valid TOML"),
    "literal_400_digits": ("[gear]\nmodule_mm = " + "9" * 400 + "\n", "gear.module_mm"),
    "literal_5000_digits": ("[gear]\nz_flex = " + "9" * 5000 + "\n", "--params file"),
    "nested_100000": ("a = " + "[" * 100_000 + "]" * 100_000 + "\n", "--params file"),
    "string_for_number": ('[gear]\nmodule_mm = "0.35"\n', "gear.module_mm"),
    "bool_for_count": ("[gear]\nz_flex = true\n", "gear.z_flex"),
    "fraction_for_count": ("[gear]\nz_flex = 160.5\n", "gear.z_flex"),
    "inf": ("[gear]\nface_width_mm = inf\n", "gear.face_width_mm"),
    "nan": ("[tooth]\naddendum = nan\n", "tooth.addendum"),
    "section_not_table": ("gear = 5\n", "gear"),
    "unknown_key": ("[gear]\nmodul_mm = 0.3\n", "gear.modul_mm"),
    "unknown_section": ("[gears]\nmodule_mm = 0.3\n", "gears"),
    "wg_shape": ('[wave_generator]\nshape = "square"\n', "wave_generator.shape"),
    "cs_tooth_field": (
        "[analysis]\ncs_definition = 'dca'\n[analysis.cs_tooth]\naddendum = -1\n",
        "analysis.cs_tooth.addendum",
    ),
    "cs_tooth_not_table": ("[analysis]\ncs_tooth = 3\n", "analysis.cs_tooth"),
    "name_dotdot": ('name = ".."\n', "name"),
    "name_newline": ('name = "a\\nb"\n', "name"),
    "name_tab": ('name = "a\\tb"\n', "name"),
    "name_nul": ('name = "a\\u0000b"\n', "name"),
    "name_long": ('name = "' + "x" * 300 + '"\n', "name"),
    "name_number": ("name = 5\n", "name"),
    "ring_too_big": (
        "[gear]\nz_flex = 5000\nz_circ = 5002\n[analysis]\nn_profile = 200000\nn_phi = 100\n",
        "n_profile",
    ),
    "nul_byte": ("[gear]\nmodule_mm = 0.3\0\n", "valid TOML"),
    "control_char": ("[gear]\x01\n", "valid TOML"),
}
JSON = {
    "truncated": ('{"gear": {"module_mm": 0.3', "valid JSON"),
    "nested_100000": ("[" * 100_000 + "]" * 100_000, "--params file"),
    "nested_object_100000": ('{"a":' * 100_000 + "1" + "}" * 100_000, "--params file"),
    "literal_400_digits": ('{"gear": {"module_mm": ' + "1" * 400 + "}}", "gear.module_mm"),
    "literal_5000_digits": ('{"gear": {"module_mm": ' + "1" * 5000 + "}}", "--params file"),
    "float_overflow": ('{"gear": {"module_mm": 1e400}}', "gear.module_mm"),
    "nan_literal": ('{"gear": {"module_mm": NaN}}', "gear.module_mm"),
    "top_level_list": ("[1, 2]", "design"),
    "top_level_null": ("null", "design"),
    "string_for_number": ('{"gear": {"z_flex": "160"}}', "gear.z_flex"),
    "list_for_number": ('{"tooth": {"addendum": [0.6]}}', "tooth.addendum"),
    "nested_value": ('{"tooth": {"addendum": ' + "[" * 500 + "]" * 500 + "}}", "tooth.addendum"),
    "wrong_section_type": ('{"analysis": "dca"}', "analysis"),
    "wg_deflection": ('{"wave_generator": {"deflection_coeff": -1}}', "wave_generator.deflection_coeff"),
    "name_nul": ('{"name": "a\\u0000b"}', "name"),
    "name_dot": ('{"name": "."}', "name"),
    "nul_byte": ('{"gear": {}}\0', "valid JSON"),
    "empty": ("", "valid JSON"),
}


@pytest.mark.parametrize("case", sorted(TOML))
def test_damaged_toml(tmp_path, capsys, case):
    text, word = TOML[case]
    p = tmp_path / "d.toml"
    p.write_text(text, encoding="utf-8")
    assert_one_line_error(capsys, run(["profile", "--params", p, "--out", tmp_path / "o"]), word)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("case", sorted(JSON))
def test_damaged_json(tmp_path, capsys, case):
    text, word = JSON[case]
    p = tmp_path / "d.json"
    p.write_text(text, encoding="utf-8")
    assert_one_line_error(capsys, run(["conjugate", "--params", p, "--out", tmp_path / "o"]), word)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "raw", [b"\xff\xfe[gear]\n", b"\x89PNG\r\n\x1a\n\0\0\0", b"\xef\xbb\xbf[gear]\nmodule_mm = 0.3\n"], ids=str
)
def test_binary_and_bom_files(tmp_path, capsys, raw):
    p = tmp_path / "d.toml"
    p.write_bytes(raw)
    assert_one_line_error(capsys, run(["profile", "--params", p, "--out", tmp_path / "o"]), "--params")


def test_file_name_problems(tmp_path, capsys):
    (tmp_path / "dir.toml").mkdir()
    for params in (tmp_path / "dir.toml", tmp_path / "missing.toml", tmp_path / "a.yaml", f"{tmp_path}/a\0b.toml"):
        assert_one_line_error(capsys, run(["profile", "--params", params]), "--params")
    assert_one_line_error(capsys, run(["profile", "--preset", "paper-initial", "--out", f"{tmp_path}/o\0ut"]), "--out")
    assert_one_line_error(capsys, run(["analyze", "--preset", "paper-initial", "--compare", "x\0.toml"]), "--compare")
    big = tmp_path / "big.json"
    big.write_text(" " * 2_000_000 + "{}")
    assert_one_line_error(capsys, run(["profile", "--params", big]), "at most")


def test_a_name_never_leaves_out(tmp_path, capsys, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    for name in ("..", ".", "../x", "a/b"):
        p = tmp_path / "n.toml"
        p.write_text(f"name = {json.dumps(name)}\n")
        assert_one_line_error(capsys, run(["profile", "--params", p]), "name")
    assert sorted(os.listdir(tmp_path)) == ["n.toml", "work"] and os.listdir(work) == []


# --------------------------------------------------------------------------- bad flags
P = ["--preset", "paper-initial"]
FLAGS = {
    "profile": [["--points", "0"], ["--points", "-5"], ["--points", "30000000"], ["--points", "abc"],
                ["--points", "1e3"], ["--points", ""], ["--points", "9" * 5000], ["--nope", "1"]],
    "conjugate": [["--mapping", "linear"], ["--mapping"]],
    "analyze": [["--compare"], ["--compare", "nope.toml"]],
    "optimize": [["--workers", "0"], ["--workers", "-5"], ["--seed", "-1"], ["--seed", str(2**40)],
                 ["--maxiter", "-3"], ["--maxiter", "0"], ["--popsize", "0"], ["--weights", "nan,0.3"],
                 ["--weights", "0,0"], ["--weights", "-1,2"], ["--weights", "inf,1"], ["--weights", "0.7"]],
    "design": [["--chord-mm", "inf"], ["--chord-mm", "nan"], ["--chord-mm", "0"], ["--chord-mm", "-1"],
               ["--chord-mm", "1e6"], ["--chord-mm", "2"], ["--chord-um", "inf"], ["--chord-um", "0"],
               ["--chord-mm", "0.001", "--chord-um", "1"], ["--wg-angle-deg", "nan"], ["--wg-angle-deg", "inf"],
               ["--wg-angle-deg", "1e9"], ["--wg-angle", "nan"],
               ["--formats", ""], ["--formats", ","], ["--formats", "iges"], ["--formats", "step,iges"],
               ["--bolt-holes", "a,b,c"], ["--bolt-holes", "12,2.5"], ["--bolt-holes", "0,2.5,61.5"],
               ["--bolt-holes", "12,nan,61.5"], ["--bolt-holes", "12,-1,61.5"], ["--bolt-holes", "12,2.5,inf"],
               ["--bolt-holes", "1e400,1,1"], ["--variant", "tube"]],
    "check": [["--n-psi", "2"], ["--n-psi", "1000000"], ["--n-psi", "abc"], ["--n-psi", "100000"], ["--angles", "abc"],
              ["--chord-mm", "nan"], ["--chord-mm", "0"], ["--chord-mm", "-1"], ["--chord-mm", "1e6"],
              ["--chord-um", "nan"], ["--chord-um", "1e6"],
              ["a.stl", "b.stl", "c.stl"], ["fs.stl"]],
}  # fmt: skip
CASES = [(cmd, f) for cmd, fl in FLAGS.items() for f in fl]


@pytest.mark.parametrize(("cmd", "flags"), CASES, ids=[f"{c}:{' '.join(f) or 'empty'}"[:60] for c, f in CASES])
def test_bad_flag(tmp_path, capsys, cmd, flags):
    out = tmp_path / "o"
    code = run([cmd, *P, *flags, "--out", out])
    err = assert_one_line_error(capsys, code)
    name = next((f for f in flags if f.startswith("--")), None)
    if name is not None and name != "--nope":
        assert name in err, err  # the flag is named
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("argv", [[], ["nope"], ["profile"], ["profile", "--preset", "paper-initial", "--params", "x"]])
def test_bad_command_lines(capsys, argv):
    assert_one_line_error(capsys, run(argv))


def test_wg_angle_nan_names_the_flag_not_newton(capsys):
    err = assert_one_line_error(capsys, run(["design", *P, "--wg-angle-deg", "nan"]), "--wg-angle-deg")
    assert "Newton" not in err


# --------------------------------------------------------------------------- exit codes
def test_help_lists_the_exit_codes(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for code in ("0", "2", "3", "4", "130", "143"):
        assert f"  {code}  " in out
    assert "no feasible design" in out and "interference" in out


def test_no_feasible_design_is_exit_4(tmp_path, capsys, monkeypatch):
    import swgcad.optimize.search as opt

    fake = SimpleNamespace(evaluation=SimpleNamespace(feasible=False, reason="every candidate interferes"))
    monkeypatch.setattr(opt, "optimize", lambda *a, **k: fake)
    assert main(["optimize", *P, "--maxiter", "1", "--out", str(tmp_path)]) == 4
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no feasible design" in err


# --------------------------------------------------------------------------- files written
def test_output_files_honour_the_umask(tmp_path, capsys):
    old = os.umask(0o027)
    try:
        assert main(["profile", *P, "--points", "20", "--out", str(tmp_path)]) == 0
    finally:
        os.umask(old)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in tmp_path.iterdir()}
    assert modes and set(modes.values()) == {0o640}, modes


def test_a_run_into_a_used_folder_leaves_no_stale_files(tmp_path, capsys):
    """profile of design A, then profile and conjugate of design B into the same folder."""
    assert main(["conjugate", "--preset", "paper-initial", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "cs_profile.csv").exists()
    p = tmp_path.parent / f"{tmp_path.name}-b.toml"
    p.write_text('name = "other"\n')
    (tmp_path / "notes.txt").write_text("mine")  # never swgcad's: kept
    assert main(["profile", "--params", str(p), "--points", "20", "--out", str(tmp_path)]) == 0
    names = sorted(f.name for f in tmp_path.iterdir())
    assert "cs_profile.csv" not in names and "conjugate_zones.json" not in names  # design A's, removed
    assert "notes.txt" in names and "fs_tooth_flank.csv" in names
    manifest = json.loads((tmp_path / MANIFEST_NAME).read_text())
    assert set(manifest["runs"]) == {"profile"} and manifest["runs"]["profile"]["design"] == "other"
    listed = set(manifest["runs"]["profile"]["files"])
    assert listed == set(names) - {"notes.txt", MANIFEST_NAME}


# --------------------------------------------------------------------------- signals
def _start(args, cwd):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen([sys.executable, "-m", "swgcad", *args], cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip


def _wait_for(pred, proc, timeout):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if pred() or proc.poll() is not None:
            return
        time.sleep(0.005)


@pytest.mark.slow
def test_sigint_prints_one_line_and_exits_130(tmp_path):
    out = tmp_path / "o"
    proc = _start(["analyze", *P, "--compare", "paper-optimized", "--out", str(out)], tmp_path)
    time.sleep(2.0)  # importing and analysing: a few seconds
    assert proc.poll() is None, proc.communicate()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "swgcad: interrupted" and "Traceback" not in err
    assert not out.exists() or not [p for p in out.iterdir() if p.name.startswith(".")]


@pytest.mark.cad
@pytest.mark.slow
@pytest.mark.parametrize(
    ("sig", "code", "word"), [(signal.SIGTERM, 143, "terminated"), (signal.SIGINT, 130, "interrupted")]
)
def test_a_signal_while_writing_step_leaves_no_temp_file(tmp_path, sig, code, word):
    out = tmp_path / "o"
    proc = _start(["design", *P, "--formats", "step", "--out", str(out)], tmp_path)

    def writing():
        return out.exists() and any(p.name.startswith(".") for p in out.iterdir())

    _wait_for(writing, proc, 60)
    assert proc.poll() is None and writing(), "the run ended before it wrote a STEP file"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == code, err
    assert err.strip().splitlines()[-1] == f"swgcad: {word}" and "Traceback" not in err
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == []
