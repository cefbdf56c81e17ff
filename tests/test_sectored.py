"""Issue 12: the rings' end faces cut into sectors (``swgcad.cad.sectored``), and the drive drawn
without the kernel (``swgcad.meshing.drive``) for the pictures ``swgcad design`` draws while the
solids are built."""

import math

import numpy as np
import pytest

from swgcad.params import preset

SMALL = {"gear.module_mm": 0.5, "gear.z_flex": 60, "gear.z_circ": 62, "gear.face_width_mm": 4.0}


def test_spread_cuts_spreads_evenly_and_avoids_what_is_blocked():
    from swgcad.cad.sectored import SECTOR_EDGES, spread_cuts

    cands = list(range(0, 1440, 9))  # one root vertex per tooth of a 160-tooth, 9-edge-per-tooth loop
    cuts = spread_cuts(cands, 1440)
    assert cuts == sorted(set(cuts)) and len(cuts) == math.ceil(1440 / SECTOR_EDGES)
    gaps = np.diff(cuts + [cuts[0] + 1440])
    assert gaps.max() - gaps.min() <= 9  # even to a tooth
    assert spread_cuts(cands, SECTOR_EDGES) is None  # short enough for one face
    assert spread_cuts([0, 9], 200) == [0, 9]  # at least two cuts, at most one a tooth
    blocked = set(cuts[::2])
    moved = spread_cuts(cands, 1440, lambda i: i in blocked)
    assert not blocked & set(moved) and len(moved) == len(cuts)
    assert max(min(abs(m - c) for m in moved) for c in cuts) <= 9 * (160 // (2 * len(cuts)))
    assert spread_cuts(cands, 1440, lambda i: True) is None  # nothing free: no cuts


@pytest.mark.cad
def test_a_sectored_ring_is_the_plain_prism_cut_on_its_end_faces():
    """Same volume as the one-face prism to 1e-12, valid, K sectors on each end face, each of them
    bounded by exactly two cuts; every cut edge shared by two sectors."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp, TopExp_Explorer
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape

    from swgcad.cad import occ
    from swgcad.cad.parts import _circle_wire, _segments_wire, _toothed_solid
    from swgcad.geometry.outline import fs_ring_segments

    d = preset("paper-optimized").with_(**SMALL)
    segs = fs_ring_segments(d)
    bore = d.r_m - d.gear.rim_mm / 2
    b = d.gear.face_width_mm
    plain = occ.prism(occ.planar_face(_segments_wire(segs, "fs"), [_circle_wire(bore)], "fs"), b)
    cut, (outer, holes) = _toothed_solid(segs, d.gear.z_flex, occ.circle_curve(bore), b, "fs")
    assert BRepCheck_Analyzer(cut, True, False).IsValid()

    def volume(s):
        g = GProp_GProps()
        BRepGProp.VolumeProperties_s(s, g)
        return g.Mass()

    assert volume(cut) == pytest.approx(volume(plain), rel=1e-12)
    ends, ex = [], TopExp_Explorer(cut, TopAbs_FACE)
    while ex.More():
        f = ex.Current()
        box = occ.face_area(f)
        from OCP.Bnd import Bnd_Box
        from OCP.BRepBndLib import BRepBndLib

        bx = Bnd_Box()
        BRepBndLib.Add_s(f, bx)
        if bx.CornerMax().Z() - bx.CornerMin().Z() < 1e-3:
            ends.append((round(bx.CornerMin().Z(), 6), box))
        ex.Next()
    K = math.ceil(len(segs) / 64)
    assert sorted({z for z, _ in ends}) == [0.0, b] and len(ends) == 2 * K
    m = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(cut, TopAbs_EDGE, TopAbs_FACE, m)
    assert all(m.FindFromIndex(i).Size() == 2 for i in range(1, m.Extent() + 1))  # closed, every edge twice
    assert m.Extent() == 3 * len(segs) + 3 * K + 2 * K  # sides, their top and bottom edges; the cuts at both ends
    # the outline handed back is the loop of the solid's own edges
    from OCP.BRepTools import BRepTools_WireExplorer

    n, wx = 0, BRepTools_WireExplorer(outer)
    while wx.More():
        assert m.Contains(wx.Current())
        n += 1
        wx.Next()
    assert n == len(segs) and len(holes) == 1


@pytest.mark.cad
def test_cuts_out_of_order_are_refused():
    from swgcad.cad import occ
    from swgcad.cad.sectored import sectored_prism
    from swgcad.errors import CadBuildError
    from swgcad.geometry.outline import fs_ring_segments

    d = preset("paper-optimized").with_(**SMALL)
    segs = fs_ring_segments(d)
    lp = occ.loop([occ.segment_curve(s) for s in segs], np.array([s.start for s in segs]))
    inner = occ.loop([occ.circle_curve(5.0)] * 2, np.array([[5.0, 0.0], [-5.0, 0.0]]))
    with pytest.raises(CadBuildError, match="go round both loops once, in order"):
        sectored_prism(lp, inner.reversed(), [(0, 0), (9, 1), (4, 0)], 4.0, "fs")
    with pytest.raises(CadBuildError, match="at least 2"):
        sectored_prism(lp, inner.reversed(), [(0, 0)], 4.0, "fs")


@pytest.mark.cad
def test_the_cs_cuts_keep_clear_of_the_bolt_holes():
    """With forty bolt holes, some of the evenly spread cuts would cross a hole: every cut of the
    solid keeps 0.25 m clear of every hole, and the solid is valid with the holes in it."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp, TopExp_Explorer
    from OCP.TopoDS import TopoDS
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape

    from swgcad.cad.parts import build
    from swgcad.cad.sectored import spread_cuts, tooth_vertices
    from swgcad.geometry.frames import polar_point

    d = preset("paper-optimized")
    n_b, d_b, pcd = 40, 2.0, 61.0
    p = build(d, bolt_holes=(n_b, d_b, pcd))
    holes = np.array([polar_point(pcd / 2, 2 * math.pi * (i + 0.5) / n_b) for i in range(n_b)])
    r_out = p.report["cs_outer_diameter_mm"] / 2

    def hits(a, b):  # the segment a-b passes nearer than 0.25 m to a hole's edge
        ab = b - a
        t = np.clip(((holes - a) @ ab) / (ab @ ab), 0.0, 1.0)
        return np.min(np.hypot(*(holes - (a + t[:, None] * ab)).T)) < d_b / 2 + 0.25 * d.m

    lp = p.cs_ring.loop()
    free = spread_cuts(tooth_vertices(lp.points, d.gear.z_circ, False), len(lp.edges))
    radial = [(lp.points[i], lp.points[i] / np.hypot(*lp.points[i]) * r_out) for i in free]
    assert any(hits(a, b) for a, b in radial)  # without the holes' check, a cut would cross one
    # the cuts of the solid: the edges two end faces share
    m = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(p.shapes["circular_spline"], TopAbs_EDGE, TopAbs_FACE, m)
    cuts = []
    for i in range(1, m.Extent() + 1):
        e = TopoDS.Edge_s(m.FindKey(i))
        v0, v1 = (BRep_Tool.Pnt_s(TopExp.FirstVertex_s(e)), BRep_Tool.Pnt_s(TopExp.LastVertex_s(e)))
        if abs(v0.Z()) < 1e-9 and abs(v1.Z()) < 1e-9:
            faces = m.FindFromIndex(i)
            planar = sum(1 for f in faces if _z_extent(f) < 1e-3)  # the box has ~1e-7 of slack
            if planar == 2:
                cuts.append((np.array([v0.X(), v0.Y()]), np.array([v1.X(), v1.Y()])))
    assert len(cuts) >= 2
    assert not any(hits(a, b) for a, b in cuts)
    ex, n = TopExp_Explorer(p.shapes["circular_spline"], TopAbs_FACE), 0
    while ex.More():
        n += 1
        ex.Next()
    assert n > 2 * len(cuts)


def _z_extent(f) -> float:
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    bx = Bnd_Box()
    BRepBndLib.Add_s(f, bx)
    return bx.CornerMax().Z() - bx.CornerMin().Z()


def _densified(loop: np.ndarray, step: float) -> np.ndarray:
    closed = np.vstack([loop, loop[:1]])
    out = [loop]
    for a, b in zip(closed[:-1], closed[1:]):
        n = int(np.hypot(*(b - a)) / step)
        if n > 0:
            f = np.arange(1, n + 1)[:, None] / (n + 1)
            out.append(a + f * (b - a))
    return np.vstack(out)


@pytest.mark.cad
@pytest.mark.parametrize("filleted", [False, True])
def test_the_sketch_draws_the_solids_outlines(filleted):
    """The kernel-free drive (drive_sketch) and the solids' outlines (Parts) agree: the same
    dimensions, and every loop within 0.5 µm + the chord of the other (the flank: the arc spline
    within 0.01 µm and the B-spline within 0.5 µm of the conjugate points), both ways, undeformed
    and at a WG angle; with fillets and bolt holes too."""
    from scipy.spatial import cKDTree

    from swgcad.cad.parts import build
    from swgcad.meshing.drive import drive_sketch

    d = preset("paper-initial")
    bolts = None
    if filleted:
        d = d.with_(**{"fillets.cs_root": 0.1, "fillets.cs_tip": 0.05, "fillets.fs_root": 0.1})
        bolts = (12, 2.5, 61.0)
    p = build(d, bolt_holes=bolts)
    s = drive_sketch(d, cs=p.conjugate, bolt_holes=bolts)
    for k in ("fs_bore_diameter_mm", "cs_outer_diameter_mm", "wg_bearing_mm", "wg_shaft_diameter_mm", "cs_bolt_holes"):
        assert s.report[k] == p.report[k], k
    chord = 2e-3
    for a, b in ((p.loops(chord), s.loops(chord)), (p.assembly_loops(17.0, chord), s.assembly_loops(17.0, chord))):
        assert list(a) == list(b)
        for name in a:
            assert len(a[name]) == len(b[name]), name
            for la, lb in zip(a[name], b[name]):
                da = cKDTree(_densified(lb, 1e-4)).query(la)[0].max()
                db = cKDTree(_densified(la, 1e-4)).query(lb)[0].max()
                assert max(da, db) <= chord + 5e-4 + 1e-4, (name, da, db)
                assert np.sign(_area(la)) == np.sign(_area(lb))


def _area(lp):
    x, y = lp[:, 0], lp[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_the_sketch_needs_no_kernel():
    """drive_sketch runs in a process that never loads OCP (it is what the pictures' child draws)."""
    import subprocess
    import sys

    code = (
        "import sys, tempfile\n"
        "from swgcad.params import preset\n"
        "from swgcad.meshing.drive import drive_sketch\n"
        "from swgcad.io.design_files import start_pictures\n"
        "s = drive_sketch(preset('paper-optimized').with_(**{'gear.module_mm': 0.5, 'gear.z_flex': 60,"
        " 'gear.z_circ': 62}))\n"
        "L = s.assembly_loops(0.0, 5e-3)\n"
        "assert len(L['circular_spline'][1]) > 62 * 5\n"
        "print('OCP' in ' '.join(sys.modules))\n"
        "job = start_pictures(s.design, tempfile.mkdtemp(), 5.0, cs=s.conjugate, parallel=False)\n"
        "print(len(job.job.result()['files']), 'OCP' in ' '.join(sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "5", "False"]  # the sketch and the whole pictures' job: no kernel


@pytest.mark.cad
@pytest.mark.parametrize("parallel", [True, False])
def test_pictures_drawn_beside_the_build_are_recorded_and_refused_without_svg(tmp_path, parallel):
    """start_pictures (forked before the solids, as swgcad design does) + export_all(pictures=…):
    the five picture files, whole PNGs and SVGs, in the returned list and in the run's manifest;
    pictures without svg in the formats are refused before anything is written."""
    import json

    from PIL import Image

    from swgcad._io import OutputRun
    from swgcad.cad.parts import build
    from swgcad.errors import ParameterError
    from swgcad.io.design_files import PICTURE_FILES, export_all, start_pictures
    from swgcad.meshing.conjugate import solve

    d = preset("paper-optimized").with_(**SMALL)
    cs = solve(d)
    bolts = (8, 1.0, 34.5)
    with OutputRun("design", d.name) as _run:
        job = start_pictures(d, tmp_path, 10.0, cs=cs, parallel=parallel, bolt_holes=bolts)
        parts = build(d, cs=cs, bolt_holes=bolts)
        w = export_all(parts, tmp_path, ("stl", "svg"), psi_deg=10.0, parallel=parallel, pictures=job)
    for n in PICTURE_FILES:
        assert str(tmp_path / n) in w["files"], n
        if n.endswith(".png"):
            with Image.open(tmp_path / n) as im:
                im.load()
                assert im.size[0] > 500
        else:
            assert (tmp_path / n).read_text().rstrip().endswith("</svg>")
    recorded = set(json.loads((tmp_path / "swgcad-manifest.json").read_text())["runs"]["design"]["files"])
    assert set(PICTURE_FILES) <= recorded
    assert "svg" in w["timings_s"]
    # a job for other parts, another angle or folder, or without svg: refused, nothing written
    for kw, where, formats in (({"bolt_holes": bolts}, "y", ("stl",)), ({}, "y", ("stl", "svg")),
                               ({"bolt_holes": bolts, "psi": 5.0}, "y", ("stl", "svg")),
                               ({"bolt_holes": bolts}, "other", ("stl", "svg"))):  # fmt: skip
        psi = kw.pop("psi", 10.0)
        job2 = start_pictures(d, tmp_path / "y", psi, cs=cs, parallel=False, **kw)
        with pytest.raises(ParameterError, match="pictures"):
            export_all(parts, tmp_path / where, formats, psi_deg=10.0, pictures=job2)
        assert not list((tmp_path / "y").iterdir()) and not (tmp_path / "other").exists()
    with pytest.raises(ParameterError, match="parallel"):
        start_pictures(d, tmp_path / "z", parallel=1)
    with pytest.raises(ParameterError, match="bore_mm"):
        start_pictures(d, tmp_path / "z", bore_mm=20.0)
    with pytest.raises(ParameterError, match="bolt_holes"):
        start_pictures(d, tmp_path / "z", bolt_holes=(8, 2.0, 80.0))  # outside the CS


def test_sample_loop_is_the_scalar_loop_to_the_bit():
    """The vectorised chord sampling gives exactly the points of a plain per-segment loop (the
    reference, written out here): arcs of the FS with and without fillets, the deformed FS, the
    CS pitch, lines only, at chords from 0.01 µm to 1 mm."""
    from swgcad.geometry.frames import arc_angles
    from swgcad.geometry.outline import fs_ring_segments, sample_loop
    from swgcad.geometry.profile import Line
    from swgcad.meshing.conjugate import solve
    from swgcad.meshing.cs import cs_pitch_segments, curve_from_solve
    from swgcad.meshing.deformed import deformed_fs_outline

    def reference(segs, chord):
        runs = []
        for s in segs:
            if isinstance(s, Line):
                runs.append(np.asarray([s.start], dtype=float))
                continue
            a0, sweep = arc_angles(s.center, s.start, s.mid, s.end)
            step = 2.0 * math.acos(max(-1.0, 1.0 - chord / s.radius)) if chord < 2 * s.radius else math.pi
            n = max(1, math.ceil(abs(float(sweep)) / step))
            a = float(a0) + float(sweep) * np.arange(n) / n
            runs.append(np.asarray(s.center) + s.radius * np.stack([np.cos(a), np.sin(a)], axis=1))
        return np.concatenate(runs)

    d = preset("paper-optimized").with_(**SMALL)
    loops = [fs_ring_segments(d), fs_ring_segments(d.with_(**{"fillets.fs_root": 0.15})),
             list(deformed_fs_outline(d, 0.3).outer), cs_pitch_segments(curve_from_solve(solve(d)))[0],
             [Line((0.0, 0.0), (1.0, 0.0)), Line((1.0, 0.0), (0.0, 1.0)), Line((0.0, 1.0), (0.0, 0.0))]]  # fmt: skip
    for segs in loops:
        for chord in (1e-5, 1e-4, 1e-3, 2e-2, 1.0):
            got, want = sample_loop(segs, chord), reference(segs, chord)
            assert got.shape == want.shape and np.array_equal(got, want), chord


@pytest.mark.cad
def test_a_loop_without_a_tooth_pattern_gets_one_end_face_each_side():
    """A loop whose vertex count is no multiple of the tooth count cannot be cut by teeth: the
    plain prism (one face each end), valid, of the ring's area times the height."""
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    from swgcad.cad import occ
    from swgcad.cad.sectored import ring_prism
    from swgcad.geometry.outline import fs_ring_segments, outline_area

    d = preset("paper-optimized").with_(**SMALL)
    segs = fs_ring_segments(d)
    lp = occ.loop([occ.segment_curve(s) for s in segs], np.array([s.start for s in segs]))
    for bore_reversed in (False, True):
        bore = occ.circle_curve(10.0)
        if bore_reversed:
            bore = bore.Reversed()
        solid, (outer, holes) = ring_prism(lp, True, d.gear.z_flex + 1, bore, 4.0, "fs")
        assert BRepCheck_Analyzer(solid, True, False).IsValid()
        g = GProp_GProps()
        BRepGProp.VolumeProperties_s(solid, g)
        assert g.Mass() == pytest.approx((outline_area(segs) - math.pi * 100.0) * 4.0, rel=1e-9)
        ex, n = TopExp_Explorer(solid, TopAbs_FACE), 0
        while ex.More():
            n += 1
            ex.Next()
        assert n == len(segs) + 2 + 2  # the sides, the bore's two halves, one face each end
