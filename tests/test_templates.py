"""The templates run through real clients: cadquery's cqgi (as CQ-editor does) and cq-cli."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.cad

TEMPLATES = Path(__file__).resolve().parents[1] / "templates"
SMALL = {"module_mm": 0.5, "z_flex": 60, "z_circ": 62, "face_width_mm": 4.0}


def _run(name, params):
    import cadquery.cqgi as cqgi

    model = cqgi.parse((TEMPLATES / name).read_text())
    declared = set(model.metadata.parameters)
    assert set(params) <= declared, set(params) - declared
    res = model.build(build_parameters=params)
    assert res.success, res.exception
    return res.results


def _valid(shape) -> bool:
    from OCP.BRepCheck import BRepCheck_Analyzer

    return BRepCheck_Analyzer(shape.wrapped).IsValid()


def test_cq_template_through_cqgi_with_overridden_parameters():
    out = _run("strain_wave_gear_cq.py", {**SMALL, "deflection_coeff": 1.0, "wg_angle_deg": "15", "as_assembly": 0})
    names = [r.options.get("name") for r in out]
    assert names == ["circular_spline", "flexspline", "wave_generator"]
    assert all(_valid(r.shape) for r in out)
    assert all("color" in r.options for r in out)
    # the overridden tooth count is what was built: the FS outer radius matches m·z/2 + h_a
    bb = out[1].shape.BoundingBox()
    assert 14.5 < bb.xmax < 16.5


def test_cq_template_cup_variant_through_cqgi():
    out = _run("strain_wave_gear_cq.py", {**SMALL, "variant": "cup", "as_assembly": 0})
    assert _valid(out[1].shape) and out[1].shape.BoundingBox().zlen > SMALL["face_width_mm"]


def test_cq_template_as_assembly_both_ways_through_cqgi():
    """The switch is a 0/1 number: cqgi sets a boolean from any non-empty text to True, so a
    boolean parameter could never be switched off from cq-cli."""
    import cadquery as cq

    one = _run("strain_wave_gear_cq.py", {**SMALL, "as_assembly": 1})
    assert len(one) == 1 and isinstance(one[0].shape, cq.Assembly)
    assert {c.name for c in one[0].shape.children} == {"circular_spline", "flexspline", "wave_generator"}
    three = _run("strain_wave_gear_cq.py", {**SMALL, "as_assembly": "0"})  # as cq-cli passes it: text
    assert [r.options["name"] for r in three] == ["circular_spline", "flexspline", "wave_generator"]
    undeformed = _run("strain_wave_gear_cq.py", {**SMALL, "as_assembly": 0, "deformed": "0"})
    assert undeformed[1].shape.Volume() == pytest.approx(three[1].shape.Volume(), rel=1e-3)
    assert undeformed[1].shape.BoundingBox().xlen != pytest.approx(three[1].shape.BoundingBox().xlen, rel=1e-6)


def test_cq_template_refuses_a_switch_that_is_not_0_or_1():
    import cadquery.cqgi as cqgi

    model = cqgi.parse((TEMPLATES / "strain_wave_gear_cq.py").read_text())
    res = model.build(build_parameters={**SMALL, "as_assembly": 2})
    assert not res.success and "as_assembly = 2" in str(res.exception)


def test_bd_template_through_cqgi_shows_cadquery_objects():
    """CQ-editor and cq-cli take cadquery objects: the build123d template hands them the same
    solids as cadquery shapes (the assembly by default), never a build123d Solid."""
    import cadquery as cq

    (assy,) = _run("strain_wave_gear_bd.py", SMALL)
    assert isinstance(assy.shape, cq.Assembly)
    assert {c.name for c in assy.shape.children} == {"circular_spline", "flexspline", "wave_generator"}
    out = _run("strain_wave_gear_bd.py", {**SMALL, "as_assembly": 0})
    assert [r.options["name"] for r in out] == ["flexspline", "circular_spline", "wave_generator"]
    assert all(isinstance(r.shape, cq.Shape) and _valid(r.shape) for r in out)


def test_interference_study_through_cqgi():
    out = _run("interference_study.py", {"sweep_from": 1.0, "sweep_to": 1.04, "steps": 3, "angles": 12})
    assert len(out) == 2 and all(_valid(r.shape) for r in out)
    assert out[1].options["name"] == "flexspline_x1.020"  # first interfering deflection factor


def _cq_cli(*args):
    cli = Path(sys.executable).with_name("cq-cli")
    return subprocess.run([str(cli), *args], capture_output=True, text=True, timeout=600)


def _expected_volume():
    import swgcad

    d = swgcad.Design(name="x", gear=swgcad.Gear(module_mm=0.5, z_flex=60, z_circ=62, face_width_mm=4.0))
    p = swgcad.build(d)
    return p.deformed_fs(0.0).Volume() + p.cs.Volume() + p.wg.Volume(), p.fs.Volume() + p.cs.Volume() + p.wg.Volume()


@pytest.mark.parametrize("template", ["strain_wave_gear_cq.py", "strain_wave_gear_bd.py"])
def test_templates_through_cq_cli_export_all_three_parts_by_default(tmp_path, template):
    """cq-cli's STEP codec exports only the first object shown: both templates show the assembly
    first by default, so the file holds all three solids, named."""
    import cadquery as cq
    from test_step_names import step_products

    step = tmp_path / "gear.step"
    params = ";".join(f"{k}:{v}" for k, v in SMALL.items())  # as_assembly left at its default
    r = _cq_cli("--codec", "step", "--infile", str(TEMPLATES / template), "--outfile", str(step), "--params", params)
    assert r.returncode == 0 and step.exists(), r.stderr[-2000:]
    solids = cq.importers.importStep(str(step)).solids().vals()
    assert len(solids) == 3 and all(s.isValid() for s in solids)
    deformed, _ = _expected_volume()
    assert sum(s.Volume() for s in solids) == pytest.approx(deformed, rel=1e-6)  # the drive, the FS deformed
    back = step_products(step)
    assert sorted(back["components"]) == ["circular_spline", "flexspline", "wave_generator"], back


def test_cq_template_through_cq_cli_as_assembly_0_exports_the_first_part(tmp_path):
    import cadquery as cq

    step = tmp_path / "cs.step"
    params = ";".join(f"{k}:{v}" for k, v in {**SMALL, "as_assembly": 0}.items())
    r = _cq_cli("--codec", "step", "--infile", str(TEMPLATES / "strain_wave_gear_cq.py"), "--outfile", str(step),
                "--params", params)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert len(cq.importers.importStep(str(step)).solids().vals()) == 1  # cq-cli's codec: the first object only


def test_cq_cli_getparams_shows_every_initial_value():
    import ast
    import json

    r = _cq_cli("--getparams", "true", "--infile", str(TEMPLATES / "strain_wave_gear_cq.py"))
    assert r.returncode == 0, r.stderr[-2000:]
    params = {p["name"]: p for p in json.loads(r.stdout.strip().splitlines()[-1]) if not p["name"].startswith("__")}
    tree = ast.parse((TEMPLATES / "strain_wave_gear_cq.py").read_text())
    literals = {n.targets[0].id: n.value.value for n in tree.body
                if isinstance(n, ast.Assign) and isinstance(n.value, ast.Constant)}  # fmt: skip
    assert set(params) == set(literals)
    missing = [k for k, p in params.items() if "initial" not in p]
    assert not missing, missing
    assert all(params[k]["initial"] == v for k, v in literals.items())


_CQ_EDITOR_DRIVER = r"""
import json, os, sys, time, traceback
from PyQt5.QtWidgets import QApplication
app = QApplication(sys.argv[:1])
from cq_editor.main_window import MainWindow
out = {"tree": [], "error": None}

def settle(n):
    for _ in range(n):
        app.processEvents()
        time.sleep(0.05)

try:
    win = MainWindow(filename=sys.argv[1])
    win.resize(1400, 900)
    win.show()
    settle(20)
    win.components["debugger"].render()  # what the Render button (F5) does
    settle(40)
    root = win.components["object_tree"].CQ
    out["tree"] = [root.child(i).text(0) for i in range(root.childCount())]
    out["exception"] = win.components["traceback_viewer"].current_exception.text()
    viewer = win.components["viewer"]
    viewer.fit()
    settle(40)
    app.primaryScreen().grabWindow(win.winId()).save(sys.argv[2])  # the whole window, as a user sees it
except Exception:
    out["error"] = traceback.format_exc()
json.dump(out, open(sys.argv[3], "w"))
os._exit(0)  # skip Qt's teardown
"""


def _has_cq_editor() -> bool:
    import importlib.util
    import shutil

    return importlib.util.find_spec("cq_editor") is not None and shutil.which("xvfb-run") is not None


@pytest.mark.slow
@pytest.mark.skipif(not _has_cq_editor(), reason="needs CQ-editor (pip cq-editor==0.7.0) and xvfb-run (apt xvfb)")
@pytest.mark.parametrize(
    ("template", "as_assembly", "tree"),
    [("strain_wave_gear_cq.py", 1, ["template"]),
     ("strain_wave_gear_cq.py", 0, ["circular_spline", "flexspline", "wave_generator"]),
     ("strain_wave_gear_bd.py", 1, ["template-bd"])],
)  # fmt: skip
def test_templates_in_cq_editor_under_xvfb(tmp_path, template, as_assembly, tree):
    """CQ-editor 0.7.0 itself, headless under Xvfb: it opens the template, renders it, lists the
    objects in its object tree with their names, and its 3-D view shows the parts' colours (the
    build123d template too: it hands CQ-editor cadquery objects)."""
    import json

    from PIL import Image

    text = (TEMPLATES / template).read_text()
    for k, v in {**SMALL, "as_assembly": as_assembly}.items():  # the parameters are the literals
        text = text.replace(f"\n{k} = ", f"\n{k} = {v!r}  # was ", 1)
    script = tmp_path / "gear.py"
    script.write_text(text)
    driver = tmp_path / "driver.py"
    driver.write_text(_CQ_EDITOR_DRIVER)
    shot, res = tmp_path / "cq_editor.png", tmp_path / "cq_editor.json"
    env = {k: v for k, v in __import__("os").environ.items() if k != "DISPLAY"}
    env.update(QT_QPA_PLATFORM="xcb", XDG_RUNTIME_DIR=str(tmp_path), PYDEVD_DISABLE_FILE_VALIDATION="1")
    r = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1600x1000x24", sys.executable, str(driver), str(script),
                        str(shot), str(res)], capture_output=True, text=True, timeout=600, env=env, cwd=tmp_path)  # fmt: skip
    assert res.exists(), r.stdout[-2000:] + r.stderr[-2000:]
    out = json.loads(res.read_text())
    assert out["error"] is None and not out["exception"], out
    assert out["tree"] == tree
    from matplotlib.colors import rgb_to_hsv

    hsv = rgb_to_hsv(np.asarray(Image.open(shot).convert("RGB")) / 255.0)
    hue, sat = hsv[..., 0] * 360.0, hsv[..., 1]
    orange = (hue > 20) & (hue < 45) & (sat > 0.3)  # the cam, shaded
    blue = (hue > 195) & (hue < 230) & (sat > 0.25)  # the flexspline, shaded
    assert orange.mean() > 0.01 and blue.mean() > 0.003, (orange.mean(), blue.mean())  # of the whole window
