"""Every product in the STEP files has its part's name, read back by OCC's XCAF reader
(STEPCAFControl) and by FreeCAD 0.20's importer (run by the system's Python, when installed)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.cad

SMALL = {"module_mm": 0.5, "z_flex": 60, "z_circ": 62, "face_width_mm": 4.0}
PARTS = ("flexspline", "circular_spline", "wave_generator")
TEMPLATES = Path(__file__).resolve().parents[1] / "templates"
FREECAD_LIBS = ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib", "/usr/local/lib/freecad/lib")
SYSTEM_PYTHON = "/usr/bin/python3"


def _freecad_lib() -> str | None:
    return next((d for d in FREECAD_LIBS if (Path(d) / "FreeCAD.so").exists()), None)


needs_freecad = pytest.mark.skipif(
    _freecad_lib() is None or not Path(SYSTEM_PYTHON).exists(),
    reason="needs FreeCAD (its Python module FreeCAD.so, apt package freecad-python3) and /usr/bin/python3",
)


def step_products(path: str | Path) -> dict[str, list]:
    """The STEP file read into an XCAF document: ``free`` the names of its top-level shapes,
    ``components`` the names of the parts of each assembly (its referred shapes), ``solids`` the
    number of solids under each free shape."""
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDF import TDF_Label, TDF_LabelSequence
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopAbs import TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer
    from OCP.XCAFApp import XCAFApp_Application
    from OCP.XCAFDoc import XCAFDoc_DocumentTool, XCAFDoc_ShapeTool

    app = XCAFApp_Application.GetApplication_s()
    doc = TDocStd_Document(TCollection_ExtendedString("XmlXCAF"))
    app.InitDocument(doc)
    reader = STEPCAFControl_Reader()
    reader.SetNameMode(True)
    assert int(reader.ReadFile(str(path))) == 1  # IFSelect_RetDone
    assert reader.Transfer(doc)
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())

    def name(label) -> str:
        attr = TDataStd_Name()
        return attr.Get().ToExtString() if label.FindAttribute(TDataStd_Name.GetID_s(), attr) else ""

    free = TDF_LabelSequence()
    tool.GetFreeShapes(free)
    out: dict[str, list] = {"free": [], "components": [], "solids": []}
    for i in range(1, free.Length() + 1):
        lab = free.Value(i)
        out["free"].append(name(lab))
        ex = TopExp_Explorer(tool.GetShape_s(lab), TopAbs_SOLID)
        n = 0
        while ex.More():
            n += 1
            ex.Next()
        out["solids"].append(n)
        comps = TDF_LabelSequence()
        XCAFDoc_ShapeTool.GetComponents_s(lab, comps, False)
        for j in range(1, comps.Length() + 1):
            ref = TDF_Label()
            XCAFDoc_ShapeTool.GetReferredShape_s(comps.Value(j), ref)
            out["components"].append(name(ref))
    return out


_FREECAD_SCRIPT = r"""
import json, sys
sys.path.append(sys.argv[1])
import FreeCAD, Import
doc = FreeCAD.newDocument("readback")
Import.insert(sys.argv[2], "readback")
json.dump([o.Label for o in doc.Objects if o.TypeId == "Part::Feature"], open(sys.argv[3], "w"))
"""


def freecad_labels(path: Path, tmp_path: Path) -> list[str]:
    script = tmp_path / "fc_step.py"
    script.write_text(_FREECAD_SCRIPT)
    res = tmp_path / f"{path.stem}_labels.json"
    r = subprocess.run([SYSTEM_PYTHON, str(script), _freecad_lib(), str(path), str(res)], capture_output=True,
                       text=True, timeout=600, cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(res.read_text())


@pytest.fixture(scope="module")
def steps(tmp_path_factory):
    import swgcad
    from swgcad.io.design_files import export_all

    out = tmp_path_factory.mktemp("steps")
    d = swgcad.Design(name="small", gear=swgcad.Gear(**SMALL))
    export_all(swgcad.build(d), out, ("step",))
    return out


def test_every_part_file_names_its_product(steps):
    for part in PARTS:
        back = step_products(steps / f"{part}.step")
        assert back == {"free": [part], "components": [], "solids": [1]}, part


def test_the_assembly_names_itself_and_its_parts(steps):
    back = step_products(steps / "assembly.step")
    assert back["free"] == ["small"] and back["solids"] == [3]
    assert sorted(back["components"]) == sorted(PARTS)


def test_write_step_names_any_shape_and_refuses_a_bad_name(tmp_path):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox

    from swgcad.cad.export import write_step
    from swgcad.errors import ParameterError

    box = BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()
    assert step_products(write_step(box, tmp_path / "box.step"))["free"] == ["box"]
    assert step_products(write_step(box, tmp_path / "b.step", name="bracket"))["free"] == ["bracket"]
    with pytest.raises(ParameterError, match="name"):
        write_step(box, tmp_path / "c.step", name="a\nb")
    assert not (tmp_path / "c.step").exists()


def test_build123d_template_names_its_parts(tmp_path):
    """Run as a plain script (no ocp_vscode here) it writes one STEP per part, each named."""
    import importlib.util

    if importlib.util.find_spec("ocp_vscode") is not None:
        pytest.skip("ocp_vscode is installed: the template shows instead of writing STEP")
    script = tmp_path / "strain_wave_gear_bd.py"
    text = (TEMPLATES / "strain_wave_gear_bd.py").read_text()
    for k, v in SMALL.items():  # the template's parameters are literals at the top
        text = text.replace(f"\n{k} = ", f"\n{k} = {v!r}  # was ", 1)
    script.write_text(text)
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    for part in PARTS:
        back = step_products(tmp_path / "out" / "template-bd" / f"{part}.step")
        assert back["free"] == [part] and back["solids"] == [1], (part, back)


@needs_freecad
@pytest.mark.slow
def test_freecad_shows_the_part_names(steps, tmp_path):
    """The part files.  (FreeCAD 0.20.2 run headless, by Python or by freecadcmd, crashes with a
    segmentation fault in ``Import.insert`` on any STEP assembly, cadquery's own two-box one too,
    so the assembly's names are read by XCAF above only.)"""
    for part in PARTS:
        assert freecad_labels(steps / f"{part}.step", tmp_path) == [part]
