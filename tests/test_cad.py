"""CAD: solids, exports re-read by real readers (STEP re-import, trimesh, ezdxf)."""

import math

import numpy as np
import pytest

pytestmark = pytest.mark.cad


@pytest.fixture(scope="module")
def parts():
    from swgcad.cad.parts import build
    from swgcad.params import preset

    return build(preset("paper-optimized"))


@pytest.fixture(scope="module")
def exported(parts, tmp_path_factory):
    from swgcad.io.design_files import export_all

    out = tmp_path_factory.mktemp("cad")
    return out, export_all(parts, out, ("step", "stl", "dxf", "svg"))


def _edge_area_term(edge, n: int = 64) -> float:
    """½∫(x dy − y dx) along an edge, in its own parameter direction, by Gauss–Legendre on each
    knot span (exact to rounding for lines, arcs and these B-splines)."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.gp import gp_Pnt, gp_Vec

    ad = BRepAdaptor_Curve(edge.wrapped)
    a, b = ad.FirstParameter(), ad.LastParameter()
    xg, wg = np.polynomial.legendre.leggauss(n)
    cuts = [a, b]
    if edge.geomType() == "BSPLINE":
        bs = ad.BSpline()
        cuts = sorted({a, b, *[bs.Knot(i) for i in range(1, bs.NbKnots() + 1) if a < bs.Knot(i) < b]})
    total = 0.0
    p, v = gp_Pnt(), gp_Vec()
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        for x, w in zip(xg, wg):
            ad.D1(0.5 * (lo + hi) + 0.5 * (hi - lo) * x, p, v)
            total += 0.25 * w * (hi - lo) * (p.X() * v.Y() - p.Y() * v.X())
    return total


def _loop_area(edges) -> float:
    """|Area| enclosed by a closed loop of edges, independent of the kernel's integrators: the
    wire explorer gives the edges in order with their orientation in the loop."""
    import cadquery as cq
    from OCP.BRepTools import BRepTools_WireExplorer
    from OCP.TopAbs import TopAbs_REVERSED

    ex = BRepTools_WireExplorer(cq.Wire.assembleEdges(edges).wrapped)
    total = 0.0
    while ex.More():
        e = ex.Current()
        term = _edge_area_term(cq.Edge(e))
        total += -term if e.Orientation() == TopAbs_REVERSED else term
        ex.Next()
    return abs(total)


def _prism_volume(solid, height: float) -> float:
    """Volume of a right prism from its planar end faces (OCC's default volume integral is off by
    ~4e-4 on the B-spline side faces of the CS; its face-area integral with a tolerance is not):
    checks every other face is vertical, then V = A·h."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    ends = []
    for f in solid.Faces():
        bb = f.BoundingBox()
        if bb.zlen < 1e-3:  # an end face (the box carries ~1e-7 of slack)
            g = GProp_GProps()
            BRepGProp.SurfaceProperties_s(f.wrapped, g, 1e-10, False)
            ends.append((bb.zmin, g.Mass()))
        else:
            assert bb.zlen == pytest.approx(height, abs=1e-6)  # a side face spans the full height (box has 1e-7 slack)
    assert len(ends) == 2 and ends[0][1] == pytest.approx(ends[1][1], rel=1e-9)
    return ends[0][1] * height


def test_solids_are_valid_and_volumes_match_the_2d_outlines(parts):
    from swgcad.cad.parts import fs_outline, outline_area

    d = parts.design
    b = d.gear.face_width_mm
    assert parts.fs.isValid() and parts.cs.isValid() and parts.wg.isValid()
    bore = parts.report["fs_bore_diameter_mm"] / 2
    fs_area = outline_area(fs_outline(d)) - math.pi * bore**2  # exact arcs and lines
    assert parts.fs.Volume() == pytest.approx(fs_area * b, rel=1e-6)
    # CS: the outline is fitted B-splines plus exact arcs and lines; its area by our own
    # quadrature along the edges, against the solid as a prism of its end faces
    outer, holes = parts.profiles["circular spline"]
    cs_area = math.pi * (parts.report["cs_outer_diameter_mm"] / 2) ** 2 - _loop_area(holes[0])
    assert _prism_volume(parts.cs, b) == pytest.approx(cs_area * b, rel=1e-6)
    assert _prism_volume(parts.fs, b) == pytest.approx(fs_area * b, rel=1e-6)


def test_bounding_boxes_and_tooth_counts(parts):
    from swgcad.geometry.profile import flex_tooth

    d = parts.design
    t = flex_tooth(d)
    bb = parts.fs.BoundingBox()
    assert bb.zmin == pytest.approx(0, abs=1e-9) and bb.zmax == pytest.approx(d.gear.face_width_mm, abs=1e-9)
    assert max(bb.xmax, bb.ymax) == pytest.approx(t.tip_radius, abs=2e-3)  # box of a polygon of arcs
    cbb = parts.cs.BoundingBox()
    assert cbb.xmax == pytest.approx(parts.report["cs_outer_diameter_mm"] / 2, abs=1e-6)
    fs_tips = [
        e for e in parts.profiles["flexspline"][0] if e.geomType() == "CIRCLE" and abs(e.radius() - t.tip_radius) < 1e-9
    ]
    assert len(fs_tips) == d.gear.z_flex
    splines = [e for e in parts.profiles["circular spline"][1][0] if e.geomType() == "BSPLINE"]
    assert len(splines) == 2 * d.gear.z_circ


def test_cs_bspline_within_half_a_micron_of_the_conjugate_points(parts):
    from swgcad.meshing.conjugate import solve

    cs = solve(parts.design)
    assert parts.cs_fit_max_dev_mm <= 5e-4
    # independently of OCC's projection: distance from each point to a dense sampling of the edge
    e = parts.cs_flank_edge
    ts = np.linspace(0, 1, 40001)
    pts = np.array([(p.x, p.y) for p in e.positions(ts.tolist())])
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(pts).query(cs.flank)
    spacing = np.max(np.linalg.norm(np.diff(pts, axis=0), axis=1))
    assert dist.max() <= 5e-4 + spacing / 2
    assert parts.report["cs_fit_max_dev_um"] == pytest.approx(parts.cs_fit_max_dev_mm * 1e3)


def test_step_reimports_with_the_same_volume(parts, exported):
    import cadquery as cq

    out, _ = exported
    for name, solid in (("flexspline", parts.fs), ("circular_spline", parts.cs), ("wave_generator", parts.wg)):
        back = cq.importers.importStep(str(out / f"{name}.step")).val()
        assert back.isValid()
        assert back.Volume() == pytest.approx(solid.Volume(), rel=1e-6), name
    assy = cq.importers.importStep(str(out / "assembly.step"))
    assert len(assy.solids().vals()) == 3
    text = (out / "assembly.step").read_text(errors="ignore")
    for name in ("circular_spline", "flexspline", "wave_generator"):
        assert name in text  # part names travel with the assembly
    assert "COLOUR_RGB" in text


def test_stl_is_watertight_with_the_volume_within_a_tenth_of_a_percent(parts, exported):
    import trimesh

    out, w = exported
    for name, solid in (("flexspline", parts.fs), ("circular_spline", parts.cs), ("wave_generator", parts.wg)):
        m = trimesh.load(str(out / f"{name}.stl"))
        assert m.is_watertight, name
        assert m.volume == pytest.approx(_prism_volume(solid, parts.design.gear.face_width_mm), rel=1e-3), name
        with open(out / f"{name}.stl", "rb") as f:
            assert not f.read(5).startswith(b"solid")  # binary


def _loops(entities, tol=1e-6):
    """Chain DXF entities end to end; returns the list of closed loops (lists of entities)."""
    ends = []
    for e in entities:
        if e.dxftype() == "LINE":
            a, b = e.dxf.start, e.dxf.end
        elif e.dxftype() == "ARC":
            a, b = e.start_point, e.end_point
        else:
            cp = e.control_points
            a, b = cp[0], cp[-1]
        ends.append(((round(a[0] / tol), round(a[1] / tol)), (round(b[0] / tol), round(b[1] / tol))))
    from collections import defaultdict

    at = defaultdict(list)
    for i, (a, b) in enumerate(ends):
        at[a].append(i)
        at[b].append(i)
    seen, loops = set(), []
    for i in range(len(ends)):
        if i in seen:
            continue
        stack, comp = [i], []
        while stack:
            j = stack.pop()
            if j in seen:
                continue
            seen.add(j)
            comp.append(j)
            for p in ends[j]:
                stack += at[p]
        degrees_ok = all(len(at[p]) == 2 for j in comp for p in ends[j])
        loops.append((comp, degrees_ok))
    return loops


def test_dxf_rereads_as_one_closed_outline_per_ring(parts, exported):
    import ezdxf

    from swgcad.geometry.profile import flex_tooth

    out, _ = exported
    doc = ezdxf.readfile(str(out / "outlines.dxf"))
    msp = doc.modelspace()
    d = parts.design
    fs = [e for e in msp.query("LINE ARC") if e.dxf.layer == "FS"]
    loops = _loops(fs)
    assert len(loops) == 1 and loops[0][1]  # one closed chain, every joint shared by two entities
    tip_r = flex_tooth(d).tip_radius
    assert sum(1 for e in fs if e.dxftype() == "ARC" and abs(e.dxf.radius - tip_r) < 1e-6) == d.gear.z_flex
    cs = [e for e in msp.query("LINE ARC SPLINE") if e.dxf.layer == "CS"]
    loops = _loops(cs)
    assert len(loops) == 1 and loops[0][1]
    assert sum(1 for e in cs if e.dxftype() == "SPLINE") == 2 * d.gear.z_circ
    assert len(msp.query("CIRCLE")) == 2  # FS bore, CS outer diameter


def test_to_build123d_view(parts):
    v = parts.to_build123d()
    assert v["fs"].volume == pytest.approx(parts.fs.Volume(), rel=1e-12)
    assert v["cs"].is_valid


def test_kernel_failure_is_a_cad_build_error():
    import cadquery as cq

    from swgcad.cad.parts import _extrude
    from swgcad.errors import CadBuildError

    open_edges = [
        cq.Edge.makeLine(cq.Vector(0, 0, 0), cq.Vector(1, 0, 0)),
        cq.Edge.makeLine(cq.Vector(1, 0, 0), cq.Vector(1, 1, 0)),
    ]
    with pytest.raises(CadBuildError, match="try"):
        _extrude(open_edges, [], 1.0, "test part")


def test_bad_dimensions_are_parameter_errors():
    from swgcad.cad.parts import build
    from swgcad.params import ParameterError, preset

    with pytest.raises(ParameterError, match="outer_diameter_mm"):
        build(preset("paper-initial"), outer_diameter_mm=50.0)
    with pytest.raises(ParameterError, match="bore_diameter_mm"):
        build(preset("paper-initial"), bore_diameter_mm=60.0)


def test_cli_design_writes_the_drive(tmp_path, capsys):
    from swgcad.cli import main

    assert main(["design", "--preset", "paper-initial", "--formats", "step,stl,dxf,svg", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "max deviation" in out
    for f in ("flexspline.step", "circular_spline.step", "wave_generator.step", "assembly.step", "flexspline.stl",
              "circular_spline.stl", "outlines.dxf", "drawing.svg", "assembly.png", "render.png", "design.toml",
              "cad_report.json"):  # fmt: skip
        assert (tmp_path / f).stat().st_size > 300, f
    assert not list(tmp_path.glob(".*"))  # no half-written temporary files left


def test_cli_design_bad_formats_and_variant(tmp_path, capsys):
    from swgcad.cli import main

    assert main(["design", "--preset", "paper-initial", "--formats", "iges", "--out", str(tmp_path)]) == 2
    assert "iges" in capsys.readouterr().err
    assert main(["design", "--preset", "paper-initial", "--bolt-holes", "12,2.5", "--out", str(tmp_path)]) == 2
    assert "COUNT,DIAMETER,PCD" in capsys.readouterr().err


def test_cup_variant_and_bolt_holes():
    from swgcad.cad.parts import CUP_DEFAULTS, build, fs_outline, outline_area
    from swgcad.params import ParameterError, preset

    d = preset("paper-optimized")
    p = build(d, variant="cup", bolt_holes=(12, 2.5, 61.5))
    assert p.fs.isValid() and p.cs.isValid() and len(p.fs.Solids()) == 1
    r = p.report
    b, t = d.gear.face_width_mm, d.gear.rim_mm
    bore = r["fs_bore_diameter_mm"] / 2
    L, w, td = r["cup_length_mm"], r["cup_wall_mm"], r["cup_diaphragm_mm"]
    rb, rbb, hb = r["cup_boss_diameter_mm"] / 2, r["cup_boss_bore_mm"] / 2, r["cup_boss_height_mm"]
    assert L == pytest.approx(CUP_DEFAULTS["length_factor"] * 2 * bore) and w == pytest.approx(0.8 * t)
    # volume: toothed rim (exact arcs) + revolved body (Pappus) − their overlap inside the rim
    ring = (outline_area(fs_outline(d)) - math.pi * bore**2) * b
    prof = [
        (rbb, 0.0),
        (bore + w, 0.0),
        (bore + w, L - 0.5 * b),
        (bore, L - 0.5 * b),
        (bore, td),
        (rb, td),
        (rb, hb),
        (rbb, hb),
    ]
    s = sum((r0 * z1 - r1 * z0) * (r0 + r1) for (r0, z0), (r1, z1) in zip(prof, prof[1:] + prof[:1])) / 6
    body = 2 * math.pi * abs(s)
    overlap = math.pi * ((bore + w) ** 2 - bore**2) * 0.5 * b
    assert p.fs.Volume() == pytest.approx(ring + body - overlap, rel=1e-6)
    bb = p.fs.BoundingBox()
    assert bb.zlen == pytest.approx(L, abs=1e-6)
    # twelve bolt holes through the CS: its volume drops by 12 cylinders
    plain = build(d)
    from swgcad.cad.parts import prism_volume

    drop = prism_volume(plain.cs, b) - prism_volume(p.cs, b)
    assert drop == pytest.approx(12 * math.pi * 1.25**2 * b, rel=1e-6)
    with pytest.raises(ParameterError, match="bolt_holes"):
        build(d, bolt_holes=(12, 2.5, 58.0))  # would cut the teeth
    with pytest.raises(ParameterError, match="cup"):
        build(d, variant="cup", cup={"wall_factor": 2.0})


def test_dxf_polyline_option(parts, tmp_path):
    import ezdxf

    from swgcad.cad.export import write_dxf

    write_dxf(parts, tmp_path / "p.dxf", cs_as="polyline")
    msp = ezdxf.readfile(str(tmp_path / "p.dxf")).modelspace()
    cs = [e for e in msp if e.dxf.layer == "CS"]
    assert not any(e.dxftype() == "SPLINE" for e in cs)
    assert sum(1 for e in cs if e.dxftype() == "LWPOLYLINE") == 2 * parts.design.gear.z_circ
