"""The templates run through real clients: cadquery's cqgi (as CQ-editor does) and cq-cli."""

import subprocess
import sys
from pathlib import Path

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
    out = _run("strain_wave_gear_cq.py", {**SMALL, "deflection_coeff": 1.0, "wg_angle_deg": 15.0})
    names = [r.options.get("name") for r in out]
    assert names == ["circular_spline", "flexspline", "wave_generator"]
    assert all(_valid(r.shape) for r in out)
    assert all("color" in r.options for r in out)
    # the overridden tooth count is what was built: the FS outer radius matches m·z/2 + h_a
    bb = out[1].shape.BoundingBox()
    assert 14.5 < bb.xmax < 16.5


def test_cq_template_cup_variant_through_cqgi():
    out = _run("strain_wave_gear_cq.py", {**SMALL, "variant": "cup"})
    assert _valid(out[1].shape) and out[1].shape.BoundingBox().zlen > SMALL["face_width_mm"]


def test_bd_template_through_cqgi():
    import build123d as bd

    out = _run("strain_wave_gear_bd.py", SMALL)
    assert len(out) == 3 and all(isinstance(r.shape, bd.Shape) and _valid(r.shape) for r in out)


def test_interference_study_through_cqgi():
    out = _run("interference_study.py", {"sweep_from": 1.0, "sweep_to": 1.04, "steps": 3, "angles": 12})
    assert len(out) == 2 and all(_valid(r.shape) for r in out)
    assert out[1].options["name"] == "flexspline_x1.020"  # first interfering deflection factor


def test_cq_template_through_cq_cli(tmp_path):
    import cadquery as cq

    import swgcad

    step = tmp_path / "gear.step"
    cli = Path(sys.executable).with_name("cq-cli")
    params = ";".join(f"{k}:{v}" for k, v in {**SMALL, "as_assembly": True}.items())
    r = subprocess.run([str(cli), "--codec", "step", "--infile", str(TEMPLATES / "strain_wave_gear_cq.py"),
                        "--outfile", str(step), "--params", params], capture_output=True, text=True, timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    back = cq.importers.importStep(str(step))
    solids = back.solids().vals()
    assert len(solids) == 3 and all(s.isValid() for s in solids)
    d = swgcad.Design(name="x", gear=swgcad.Gear(module_mm=0.5, z_flex=60, z_circ=62, face_width_mm=4.0))
    p = swgcad.build(d)
    expected = p.deformed_fs(0.0).Volume() + p.cs.Volume() + p.wg.Volume()
    assert sum(s.Volume() for s in solids) == pytest.approx(expected, rel=1e-6)
    text = step.read_text(errors="ignore")
    assert "circular_spline" in text and "flexspline" in text and "wave_generator" in text
