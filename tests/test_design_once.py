"""Issue 12, "work done once": one conjugate solve per command carried through ``Parts``, one
``BRepCheck`` per distinct solid, the deformed flexspline built once per WG angle, the same files
whether the STEP writers fork or not, and a child's failure reported in the parent."""

import json
import math

import numpy as np
import pytest

from swgcad._fork import Forked, can_fork
from swgcad.errors import CadBuildError
from swgcad.params import preset

SMALL = {"gear.module_mm": 0.5, "gear.z_flex": 60, "gear.z_circ": 62, "gear.face_width_mm": 4.0}


def _boom():
    raise ZeroDivisionError("no pitch")


def _cad_error():
    raise CadBuildError("circular spline: the kernel built an invalid solid; try more points")


def test_forked_returns_the_value_and_names_a_child_failure():
    assert Forked(math.hypot, 3.0, 4.0, parallel=True).result() == 5.0
    assert Forked(math.hypot, 3.0, 4.0).result() == 5.0
    job = Forked(_boom, parallel=True)
    assert job.forked == can_fork()
    with pytest.raises(CadBuildError, match="ZeroDivisionError: no pitch"):
        job.result()
    with pytest.raises(CadBuildError, match=r"^circular spline: the kernel built an invalid solid; try more points$"):
        Forked(_cad_error, parallel=True).result()


@pytest.mark.cad
def test_one_solve_one_check_per_solid_one_deformed_build(tmp_path, monkeypatch):
    """Serial run (parallel=False) so that every call happens in this process and is counted."""
    import swgcad.cad.deformed as cad_deformed
    import swgcad.cad.occ as occ
    import swgcad.meshing.conjugate as conj
    from swgcad.cad.parts import build
    from swgcad.io.design_files import export_all

    calls = {"solve": 0, "check": [], "deformed": 0}
    real_solve, real_check, real_deformed = conj.solve, occ.check_valid, cad_deformed.deformed_solid

    def solve(*a, **k):
        calls["solve"] += 1
        return real_solve(*a, **k)

    def check(shape, what):
        calls["check"].append(what)
        return real_check(shape, what)

    def deformed(*a, **k):
        calls["deformed"] += 1
        return real_deformed(*a, **k)

    monkeypatch.setattr(conj, "solve", solve)
    monkeypatch.setattr(occ, "check_valid", check)
    monkeypatch.setattr(cad_deformed, "deformed_solid", deformed)
    d = preset("paper-optimized").with_(**SMALL)
    parts = build(d, parallel=False)
    assert calls["solve"] == 1 and sorted(calls["check"]) == ["circular spline", "flexspline", "wave generator"]
    export_all(parts, tmp_path, ("step", "stl", "dxf", "svg"), parallel=False)
    assert calls["solve"] == 1, "an export solved the conjugate again"
    assert calls["deformed"] == 1, "the deformed flexspline was built more than once for one WG angle"
    assert len(calls["check"]) == 4 and calls["check"][-1].startswith("deformed flexspline")
    assert parts.deformed_shape(0.0) is parts.deformed_shape(0.0)
    assert calls["deformed"] == 1


@pytest.mark.cad
def test_a_solve_passed_to_build_is_what_the_csv_and_the_dxf_use(tmp_path):
    import ezdxf

    from swgcad.cad.parts import build
    from swgcad.io.design_files import export_all
    from swgcad.meshing.conjugate import solve

    d = preset("paper-optimized").with_(**SMALL)
    own = solve(d.with_(**{"analysis.n_profile": 600}))
    default = solve(d)
    assert len(own.flank) != len(default.flank)
    parts = build(d, cs=own, parallel=False)
    assert parts.conjugate is own
    export_all(parts, tmp_path, ("dxf",), parallel=False)
    rows = [r for r in (tmp_path / "cs_flank.csv").read_text().splitlines() if r and not r.startswith("#")]
    assert len(rows) - 1 == len(own.flank)  # header + one row per flank point of the solve given
    xy = np.array([[float(v) for v in r.split(",")[:2]] for r in rows[1:]])
    assert np.abs(xy - own.flank).max() < 1e-9  # the CSV keeps 12 significant digits
    # the DXF's CS splines are the fit to that solve: every flank point of it within 0.5 µm of a spline
    doc = ezdxf.readfile(tmp_path / "outlines.dxf")
    splines = [e for e in doc.modelspace() if e.dxftype() == "SPLINE" and e.dxf.layer == "CS"]
    assert len(splines) == 2 * d.gear.z_circ
    right0 = splines[1]  # copy 0: tip land, left flank, (step), root land, (step), right flank, tip land
    pts = np.array([(v.x, v.y) for v in right0.construction_tool().approximate(4000)])
    gap = np.min(np.linalg.norm(own.flank[:, None, :] - pts[None, :, :], axis=2), axis=1)
    assert gap.max() < 5e-4


def _content(path):
    if path.suffix == ".step":
        # the header carries a time stamp and the file name, and OCC numbers the entities in an
        # order that depends on memory addresses: compare the entities with their numbers removed
        import re

        lines = [ln for ln in path.read_text().splitlines() if not ln.startswith(("FILE_NAME", "/* "))]
        return sorted(re.sub(r"#\d+", "#", ln) for ln in lines)
    return path.read_bytes()


@pytest.mark.cad
@pytest.mark.skipif(not can_fork(), reason="no fork on this platform")
def test_forked_and_serial_exports_write_the_same_files(tmp_path):
    from swgcad._io import OutputRun
    from swgcad.cad.parts import build
    from swgcad.io.design_files import export_all

    d = preset("paper-optimized").with_(**SMALL)
    parts = build(d, parallel=True)
    with OutputRun("design", d.name) as run:
        w_par = export_all(parts, tmp_path / "par", ("step", "stl"), parallel=True)
    export_all(parts, tmp_path / "ser", ("step", "stl"), parallel=False)
    names = sorted(p.name for p in (tmp_path / "ser").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "par").iterdir() if p.name != "swgcad-manifest.json")
    for n in names:
        assert _content(tmp_path / "par" / n) == _content(tmp_path / "ser" / n), n
    assert run is not None
    manifest = json.loads((tmp_path / "par" / "swgcad-manifest.json").read_text())
    recorded = set(manifest["runs"]["design"]["files"])
    assert {"flexspline.step", "circular_spline.step", "wave_generator.step", "assembly.step"} <= recorded
    assert all(str(tmp_path / "par" / f) in w_par["files"] for f in ("assembly.step", "flexspline.stl"))
