"""Issue 12, "work done once": one conjugate solve per command carried through ``Parts``, one
``BRepCheck`` per distinct solid, the deformed flexspline built once per WG angle, the same files
whether the STEP writers fork or not, and a child's failure reported in the parent."""

import json
import math
import multiprocessing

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


def _missing_file():
    open("/nonexistent-swgcad-dir/x.step")


def _writes_then_hangs(target):
    import time
    from pathlib import Path

    Path(target).parent.joinpath(f".{Path(target).name}.abc123.step").write_text("half a file")
    time.sleep(600)


@pytest.mark.parametrize("parallel", [True, False])
def test_forked_returns_the_value_and_reports_failures_alike(parallel):
    """Forked or not, the value and the failures come out of result() the same way."""
    assert Forked(math.hypot, 3.0, 4.0, parallel=parallel).result() == 5.0
    job = Forked(_boom, parallel=parallel)
    assert job.forked == (parallel and can_fork())
    with pytest.raises(CadBuildError, match="ZeroDivisionError: no pitch"):
        job.result()
    with pytest.raises(CadBuildError, match=r"^circular spline: the kernel built an invalid solid; try more points$"):
        Forked(_cad_error, parallel=parallel).result()
    with pytest.raises(FileNotFoundError) as err:
        Forked(_missing_file, parallel=parallel).result()
    assert err.value.filename == "/nonexistent-swgcad-dir/x.step"


@pytest.mark.skipif(not can_fork(), reason="no fork on this platform")
def test_cancel_stops_the_child_at_once_and_removes_its_temporary_files(tmp_path):
    import time

    target = tmp_path / "part.step"
    job = Forked(_writes_then_hangs, str(target), parallel=True, targets=[target])
    assert job.forked
    for _ in range(200):  # wait until the child has left its half-written file
        if list(tmp_path.glob(".part.step.*")):
            break
        time.sleep(0.01)
    assert list(tmp_path.glob(".part.step.*"))
    job.cancel()
    assert not job._proc.is_alive() and job._proc.exitcode == -15  # SIGTERM, not the 2 s kill
    assert list(tmp_path.iterdir()) == []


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
    export_all(parts, tmp_path, ("dxf",), parallel=False, cs_as="spline")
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
    forked = []
    import swgcad.io.design_files as dfm

    class Recording(Forked):  # the real Forked, remembering whether each job really forked
        def __init__(self, *a, **k):
            super().__init__(*a, **k)
            forked.append(self.forked)

    dfm.Forked, real = Recording, dfm.Forked
    try:
        with OutputRun("design", d.name) as run:
            w_par = export_all(parts, tmp_path / "par", ("step", "stl"), parallel=True)
    finally:
        dfm.Forked = real
    assert forked == [True, True]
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


@pytest.mark.cad
@pytest.mark.skipif(not can_fork(), reason="no fork on this platform")
@pytest.mark.slow
def test_a_failure_after_the_step_children_finished_still_records_their_files(tmp_path, monkeypatch):
    """The STEP files a child finished are in the manifest even when the parent then fails, so
    the next run into the folder removes them."""
    import time

    import swgcad.cad.export as cx
    from swgcad._io import OutputRun
    from swgcad.cad.parts import build
    from swgcad.io.design_files import export_all

    d = preset("paper-optimized").with_(**SMALL)
    parts = build(d)

    def dxf_fails(*a, **k):
        time.sleep(8)  # the STEP children are done by now
        raise OSError(28, "No space left on device", str(tmp_path / "outlines.dxf"))

    monkeypatch.setattr(cx, "write_dxf", dxf_fails)
    with pytest.raises(OSError), OutputRun("design", d.name):
        export_all(parts, tmp_path, ("step", "dxf"), parallel=True)
    manifest = json.loads((tmp_path / "swgcad-manifest.json").read_text())
    recorded = set(manifest["runs"]["design"]["files"])
    on_disk = {p.name for p in tmp_path.glob("*.step")}
    assert on_disk == {"flexspline.step", "circular_spline.step", "wave_generator.step", "assembly.step"}
    assert on_disk <= recorded
    assert not list(tmp_path.glob(".*.step*"))


@pytest.mark.cad
def test_reported_volumes_are_the_kernels_end_face_areas_and_the_cup_stl_is_the_cup(tmp_path):
    from swgcad.cad import occ
    from swgcad.cad.export import write_part_stl
    from swgcad.cad.parts import build

    d = preset("paper-optimized").with_(**SMALL)
    parts = build(d)
    b = d.gear.face_width_mm
    for name, key in (("flexspline", "fs"), ("circular_spline", "cs"), ("wave_generator", "wg")):
        bottom = [f for f in getattr(parts, name).Faces() if f.geomType() == "PLANE" and abs(f.Center().z) < 1e-9]
        assert len(bottom) >= 1, name  # the rings' end faces are cut into sectors
        area = sum(occ.face_area(f.wrapped) for f in bottom)
        assert parts.report[f"{key}_volume_mm3"] == pytest.approx(area * b, rel=1e-9), name
    cup = build(d, variant="cup")
    st = write_part_stl(cup, "flexspline", tmp_path / "cup.stl", 2e-3)
    assert st["watertight"] and st["volume_mm3"] == pytest.approx(cup.report["fs_volume_mm3"], rel=2e-3)
    assert st["volume_mm3"] > 2 * parts.report["fs_volume_mm3"]  # the whole cup, not its toothed ring


@pytest.mark.cad
def test_dxf_arcs_run_the_short_way_round(tmp_path):
    """Every FS and CS arc of the DXF sweeps less than a half turn counter-clockwise: a swapped
    start and end would draw the complement (the chained end points alone cannot tell)."""
    import ezdxf

    from swgcad.cad.export import write_dxf
    from swgcad.cad.parts import build

    parts = build(preset("paper-optimized").with_(**SMALL))
    write_dxf(parts, tmp_path / "o.dxf")
    arcs = [e for e in ezdxf.readfile(tmp_path / "o.dxf").modelspace() if e.dxftype() == "ARC"]
    assert len(arcs) > 2 * parts.design.gear.z_flex
    sweeps = np.array([(e.dxf.end_angle - e.dxf.start_angle) % 360.0 for e in arcs])
    assert sweeps.max() < 180.0 and sweeps.min() > 0.0


@pytest.mark.cad
@pytest.mark.parametrize(
    ("formats", "parallel", "when"),
    [
        (("step",), False, "early"),
        (("step",), True, "late"),
        (("step",), True, "early"),
        (("step", "svg"), True, "early"),
    ],
)
def test_an_invalid_deformed_flexspline_leaves_no_assembly(tmp_path, monkeypatch, formats, parallel, when):
    """Without svg, export_all checks the deformed flexspline in a child of its own while another
    writes the assembly with it; with svg the assembly child checks it before writing.  A failed
    check leaves no assembly, not even an old one in the folder, and no child running; the error
    says why.  ``late``: the check fails after the assembly is on disk; ``early``: at once, while a
    slowed assembly writer is still at work."""
    import time

    import swgcad.cad.occ as occ
    from swgcad.cad.parts import build
    from swgcad.errors import CadBuildError
    from swgcad.io.design_files import export_all

    parts = build(preset("paper-optimized").with_(**SMALL), parallel=False)
    (tmp_path / "assembly.step").write_text("old")
    real_check, real_write = occ.check_valid, occ.write_step_assembly
    forks = parallel and can_fork()

    def check(shape, what):
        if what.startswith("deformed flexspline"):
            if when == "late" and forks:
                deadline = time.monotonic() + 20
                while (tmp_path / "assembly.step").read_text(errors="replace") == "old" and time.monotonic() < deadline:
                    time.sleep(0.05)
                assert (tmp_path / "assembly.step").read_text(errors="replace") != "old"  # the new one is on disk
            raise CadBuildError(f"{what}: the kernel built an invalid solid (test)")
        return real_check(shape, what)

    def slow_write(*a, **k):
        if when == "early":
            time.sleep(1.5)
        return real_write(*a, **k)

    monkeypatch.setattr(occ, "check_valid", check)
    monkeypatch.setattr(occ, "write_step_assembly", slow_write)
    with pytest.raises(CadBuildError, match="deformed flexspline"):
        export_all(parts, tmp_path, formats, parallel=parallel)
    time.sleep(2.0 if forks else 0.0)  # a child left running would write the assembly by now
    assert not (tmp_path / "assembly.step").exists()
    assert not list(tmp_path.glob(".assembly*"))
    assert not parts.deformed_is_checked(0.0)
    assert multiprocessing.active_children() == []


@pytest.mark.cad
def test_a_passed_check_is_recorded_once(tmp_path):
    from swgcad.cad.parts import build
    from swgcad.io.design_files import export_all

    parts = build(preset("paper-optimized").with_(**SMALL), parallel=False)
    assert not parts.deformed_is_checked(0.0)
    export_all(parts, tmp_path, ("step",), parallel=True)
    assert parts.deformed_is_checked(0.0) and (tmp_path / "assembly.step").stat().st_size > 1000


@pytest.mark.cad
def test_a_failure_elsewhere_stops_the_check_child(tmp_path, monkeypatch):
    """An STL write that fails while the deformed flexspline is still being checked in its child:
    export_all raises the STL's error and leaves no child running."""
    import time

    import swgcad.cad.export as cad_export
    import swgcad.cad.occ as occ
    from swgcad.cad.parts import build
    from swgcad.io.design_files import export_all

    if not can_fork():
        pytest.skip("no fork here")
    parts = build(preset("paper-optimized").with_(**SMALL), parallel=False)
    real_check = occ.check_valid

    def slow_check(shape, what):
        if what.startswith("deformed flexspline"):
            time.sleep(30)
        return real_check(shape, what)

    def failing_stl(*a, **k):
        raise OSError(28, "No space left on device (test)", str(tmp_path / "flexspline.stl"))

    monkeypatch.setattr(occ, "check_valid", slow_check)
    monkeypatch.setattr(cad_export, "write_part_stl", failing_stl)
    t0 = time.monotonic()
    with pytest.raises(OSError, match="No space left"):
        export_all(parts, tmp_path, ("step", "stl"), parallel=True)
    assert time.monotonic() - t0 < 20
    assert multiprocessing.active_children() == []


@pytest.mark.skipif(not can_fork(), reason="no fork on this platform")
def test_a_signal_handled_as_the_child_starts_stops_the_child(tmp_path, monkeypatch):
    """A SIGTERM or Ctrl-C that waited while the child was forked is handled when the signal mask
    is put back, inside Forked(): the caller never gets the job, so Forked stops the child itself
    and removes its temporary files (it was left writing and killed at exit beside one)."""
    import signal
    import time

    target = tmp_path / "part.step"
    real = signal.pthread_sigmask
    children = []

    def mask(how, sigs):
        if how == signal.SIG_SETMASK:  # the restore: the waiting signal's handler raises here
            time.sleep(0.5)  # the child has written its temporary file by now
            children.extend(multiprocessing.active_children())
            real(how, sigs)
            raise KeyboardInterrupt
        return real(how, sigs)

    monkeypatch.setattr(signal, "pthread_sigmask", mask)
    with pytest.raises(KeyboardInterrupt):
        Forked(_writes_then_hangs, str(target), parallel=True, targets=[target])
    monkeypatch.undo()
    assert children and not any(c.is_alive() for c in children)
    assert list(tmp_path.iterdir()) == []
