"""Wire-EDM (issue 13 §2 and its verification list): a vanishing wire returns the nominal
contour; a real wire changes it only at the concave corners; the path DXF, re-read with ezdxf,
lies at wire radius + gap from the as-cut contour; the FS as cut is the root fillet of that
radius; bad process inputs exit 2 with one line."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swgcad import preset
from swgcad.errors import ParameterError
from swgcad.geometry.offset import loop_distance, pattern_ring
from swgcad.geometry.outline import sample_loop
from swgcad.manufacture.wire_edm import (
    WireEdm,
    as_cut_cs_curve,
    as_cut_design,
    cs_pitch_segments,
    cs_wire_cut,
    fs_pitch_segments,
    fs_wire_cut,
)
from swgcad.meshing.cs import cs_curve

PAPER = preset("paper-optimized")


@pytest.fixture(scope="module")
def cs():
    return cs_curve(PAPER)


def test_the_arc_spline_pitch_is_closed_g1_on_the_flank_and_near_the_conjugate_points(cs):
    pitch, dev = cs_pitch_segments(cs)
    assert dev < 1e-4
    for a, b in zip(pitch, pitch[1:]):
        assert math.dist(a.end, b.start) < 1e-12
    # the flank points lie on the pitch within the stated deviation
    d = loop_distance(pitch, np.asarray(cs.flank))
    assert d.max() <= dev + 1e-9


def test_a_vanishing_wire_cuts_the_drawn_contour(cs):
    c = cs_wire_cut(PAPER, WireEdm(wire_mm=1e-6, gap_mm=0.0), cs=cs)
    P = sample_loop(list(c.as_cut), 1e-4)
    assert loop_distance(list(c.nominal), P).max() < 1e-6
    assert c.max_deviation_mm < 1e-6


def test_a_real_wire_changes_only_the_concave_corners(cs):
    c = cs_wire_cut(PAPER, WireEdm(), cs=cs)
    assert not c.cuttable and c.min_concave_radius_mm == 0.0
    # every change is at the root pocket: radius within one pocket-corner radius of the root circle
    for ch in c.changes:
        assert ch["radius_mm"] > cs.r_root - 2 * c.process.corner_mm, ch
        assert ch["feature"] in ("CS root land", "CS root step", "CS left flank", "CS right flank")
    # far from the pocket (the tip lands and the flank below the pocket corner) nothing changes
    P = sample_loop(list(c.as_cut), 1e-4)
    R = np.hypot(P[:, 0], P[:, 1])
    low = R < cs.r_root - 2 * c.process.corner_mm
    assert loop_distance(list(c.nominal), P[low]).max() < 1e-7
    # the material left in the pocket corner is that of a corner arc of radius d: for a corner of
    # angle α the arc stands d·(1/sin(α/2) − 1) off it; measured against the exact corner here
    worst = max(ch["max_um"] for ch in c.changes)
    assert 10 < worst < 1e3 * c.process.corner_mm


def test_the_path_dxf_lies_at_wire_radius_plus_gap_from_the_as_cut_contour(cs, tmp_path):
    import ezdxf

    from swgcad.io.wire_files import write_wire_dxf

    c = cs_wire_cut(PAPER, WireEdm(wire_mm=0.2, gap_mm=0.03), cs=cs)
    path = write_wire_dxf(c, tmp_path / "wire.dxf")
    doc = ezdxf.readfile(path)
    msp = doc.modelspace()
    ents = msp.query('*[layer=="WIRE_PATH"]')
    pts = []
    for e in ents:
        if e.dxftype() == "ARC":
            a0, a1 = math.radians(e.dxf.start_angle), math.radians(e.dxf.end_angle)
            if a1 < a0:
                a1 += 2 * math.pi
            a = np.linspace(a0, a1, 9)
            pts.append(
                np.stack([e.dxf.center.x + e.dxf.radius * np.cos(a), e.dxf.center.y + e.dxf.radius * np.sin(a)], 1)
            )
        else:
            t = np.linspace(0, 1, 5)[:, None]
            p0, p1 = np.array(e.dxf.start)[:2], np.array(e.dxf.end)[:2]
            pts.append(p0 + t * (p1 - p0))
    P = np.concatenate(pts)
    assert len(ents) == len(c.ring("path"))
    # only the pitch around tooth space 0 is measured (the distance is local); exact to 0.1 µm
    near = np.abs(np.arctan2(P[:, 0], P[:, 1])) < 2 * math.pi / cs.z
    d = loop_distance(pattern_ring(list(c.as_cut), cs.z), P[near])
    assert np.abs(d - 0.13).max() < 1e-4
    # the lead-in and the start hole for the internal contour
    assert len(msp.query('LINE[layer=="LEAD_IN"]')) == 1
    assert len(msp.query('CIRCLE[layer=="START_HOLE"]')) == 1


def test_the_flexspline_as_cut_is_the_root_fillet_of_the_wire():
    proc = WireEdm()
    cut = fs_wire_cut(PAPER, proc)
    made = as_cut_design(PAPER, proc)
    assert made.fillets.fs_root * PAPER.m == pytest.approx(proc.corner_mm)
    fillet_pitch = fs_pitch_segments(made)
    P = sample_loop(list(cut.as_cut), 1e-4)
    assert loop_distance(fillet_pitch, P).max() < 1e-7
    Q = sample_loop(fillet_pitch, 1e-4)
    assert loop_distance(list(cut.as_cut), Q).max() < 1e-7


def test_the_as_cut_cs_is_measured_by_the_one_clearance(cs):
    from swgcad.analysis.backlash import backlash

    c = cs_wire_cut(PAPER, WireEdm(), cs=cs)
    curve = as_cut_cs_curve(c, cs)
    assert np.all(np.diff(curve.theta) > 0)
    # its tooth space is the as-cut contour: heights agree with the contour along Θ
    P = sample_loop(list(c.as_cut), 1e-5)
    th = np.arctan2(P[:, 0], P[:, 1])
    sel = (th > 1e-4) & (th < math.pi / cs.z - 1e-4)
    R_curve, _ = curve.height(th[sel])
    assert np.abs(R_curve - np.hypot(P[sel, 0], P[sel, 1])).max() < 5e-4  # steep flank: graph interpolation
    b = backlash(PAPER, cs=curve, n_psi=36)
    b0 = backlash(PAPER, cs=cs, n_psi=36)
    # the wire's corner arcs add CS material at the flank top: the as-cut drive is tighter
    assert b.j_min < b0.j_min


@pytest.mark.parametrize(
    "kwargs, field",
    [({"wire_mm": -0.1}, "wire"), ({"wire_mm": float("nan")}, "wire"), ({"gap_mm": -0.01}, "gap"),
     ({"min_corner_radius_mm": float("inf")}, "corner")],
)  # fmt: skip
def test_bad_process_inputs_are_refused(kwargs, field):
    with pytest.raises(ParameterError, match=field):
        WireEdm(**kwargs)


@pytest.mark.parametrize(
    "argv, needle",
    [(["--process", "wire-edm", "--wire-mm", "-0.2"], "--wire-mm"),
     (["--process", "wire-edm", "--wire-mm", "1.2"], "narrower"),
     (["--process", "wire-edm", "--gap-mm", "nan"], "--gap-mm"),
     (["--process", "laser"], "--process"),
     (["--wire-mm", "0.2"], "only with --process wire-edm")],
)  # fmt: skip
def test_bad_process_flags_exit_2_with_one_line(argv, needle, tmp_path, capsys):
    from swgcad.cli import main

    try:
        code = main(["check", "--preset", "paper-optimized", "--out", str(tmp_path), *argv])
    except SystemExit as e:  # argparse refuses a flag's value by exiting
        code = e.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and needle in err[0], err


@pytest.mark.cad
@pytest.mark.slow
def test_design_writes_the_parts_as_cut_and_real_readers_read_them(tmp_path):
    """``swgcad design --process wire-edm``: the as-made STEP re-imports with the reported volume,
    the as-made STL is watertight with the same volume, and the as-made CS holds the material the
    wire leaves in its pocket corners (more than the nominal CS)."""
    import json

    import trimesh
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepGProp import BRepGProp
    from OCP.GeomAbs import GeomAbs_Plane
    from OCP.GProp import GProp_GProps
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS

    from swgcad.cli import main

    code = main(["design", "--preset", "paper-optimized", "--process", "wire-edm", "--formats", "step,stl",
                 "--out", str(tmp_path)])  # fmt: skip
    assert code == 0
    rep = json.loads((tmp_path / "cad_report.json").read_text())
    made = rep["as_made"]["report"]
    assert rep["as_made"]["process"]["offset_mm"] == pytest.approx(0.145)
    assert made["cs_volume_mm3"] > rep["parts"]["cs_volume_mm3"] + 1.0  # the pocket corners' material
    for name, key in (("circular_spline", "cs_volume_mm3"), ("flexspline", "fs_volume_mm3")):
        r = STEPControl_Reader()
        assert r.ReadFile(str(tmp_path / f"{name}_as_made.step")) == IFSelect_RetDone
        r.TransferRoots()
        # the end face's area (adaptive to 1e-10) times the face width: OCC's default fixed-order
        # integrals are off by 0.05–0.3 % on the interpolated many-span flank B-splines (measured)
        # the end face is cut into sectors (swgcad.cad.sectored): the bottom ones, z = 0, summed
        ex, best = TopExp_Explorer(r.OneShape(), TopAbs_FACE), 0.0
        while ex.More():
            f = TopoDS.Face_s(ex.Current())
            if BRepAdaptor_Surface(f).GetType() == GeomAbs_Plane:
                props = GProp_GProps()
                BRepGProp.SurfaceProperties_s(f, props, 1e-10, False)  # adaptive, to 1e-10
                if abs(props.CentreOfMass().Z()) < 1e-6:
                    best += props.Mass()
            ex.Next()
        assert best * PAPER.gear.face_width_mm == pytest.approx(made[key], rel=1e-6)
        mesh = trimesh.load(tmp_path / f"{name}_as_made.stl")
        assert mesh.is_watertight
        assert mesh.volume == pytest.approx(made[key], rel=2e-3)
    for f in ("wire_path_cs.dxf", "wire_path_fs.dxf", "wire_edm.md", "wire_edm.json", "wire_edm_cs.png"):
        assert (tmp_path / f).stat().st_size > 0
