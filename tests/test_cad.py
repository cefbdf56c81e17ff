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
    # the end faces may be cut into sectors (swgcad.cad.sectored): the two ends' areas must agree
    bottom = sum(a for z, a in ends if abs(z) < 1e-6)
    top = sum(a for z, a in ends if abs(z - height) < 1e-6)
    assert len(ends) >= 2 and bottom + top == pytest.approx(sum(a for _, a in ends), rel=1e-12)
    assert bottom == pytest.approx(top, rel=1e-9)
    return bottom * height


def test_volumes_are_exact_areas_of_the_outlines_times_the_face_width(parts):
    """Each part is a prism whose end face has an area computed here from the design alone: the FS
    ring as z1 pitches of the §3 tooth (flanks sampled densely, the lands as arcs about the centre)
    less the bore r_m − t/2; the CS as its outer disc less z2 tooth spaces bounded by the conjugate
    points; the WG cam as the neutral curve offset inward by t/2 + bearing (Steiner: A − L·d + πd²)
    less the shaft.  The bounding boxes are the radii: FS tip, CS outer, cam major/minor axes."""
    from scipy.integrate import quad

    from swgcad.geometry.profile import flex_tooth
    from swgcad.meshing.conjugate import solve

    d = parts.design
    g, tt = d.gear, d.tooth
    m, z1, z2, b = g.module_mm, g.z_flex, g.z_circ, g.face_width_mm
    h_a, t = tt.addendum * m, g.rim_coeff * m
    r_m = m * z1 / 2 - (h_a + tt.clearance * m + t / 2)  # SPEC §1
    u0 = d.wave_generator.deflection_coeff * m

    def arc(R, th0, th1):  # ½∮(x dy − y dx) of an arc about the centre, clockwise angles th (SPEC §2)
        return -0.5 * R * R * (th1 - th0)

    def chain(P):  # the same along a polyline
        return 0.5 * float(np.sum(P[:-1, 0] * P[1:, 1] - P[1:, 0] * P[:-1, 1]))

    def theta(p):
        return math.atan2(p[0], p[1])

    # FS: one pitch from the tooth-space axis at +π/z1 round the tooth to −π/z1
    tooth = flex_tooth(d)
    xy, _ = tooth.points(np.linspace(0.0, tooth.length, 40001))  # right flank, tip A → root D, in S1
    right = np.stack([xy[:, 0], r_m + xy[:, 1]], axis=1)[::-1]  # on the undeformed ring, D → A
    left = right[::-1] * [-1, 1]
    r_tip, r_root = math.hypot(*right[-1]), math.hypot(*right[0])
    pitch = (arc(r_root, math.pi / z1, theta(right[0])) + chain(right) + arc(r_tip, theta(right[-1]), theta(left[0]))
             + chain(left) + arc(r_root, theta(left[-1]), -math.pi / z1))  # fmt: skip
    bore = r_m - t / 2
    assert parts.report["fs_bore_diameter_mm"] == pytest.approx(2 * bore, abs=1e-9)
    fs_area = z1 * abs(pitch) - math.pi * bore**2
    assert _prism_volume(parts.fs, b) == pytest.approx(fs_area * b, rel=1e-9)
    assert parts.fs.Volume() == pytest.approx(fs_area * b, rel=1e-9)
    # CS: one tooth space, the conjugate flank (ordered by radius) and its mirror, tip and root lands
    cs = solve(d)
    F = cs.flank[np.argsort(np.hypot(cs.flank[:, 0], cs.flank[:, 1]))]
    F = F * [np.sign(F[:, 0].mean()), 1]  # the flank on the +x side of tooth space 0
    space = (arc(cs.r_tip, math.pi / z2, theta(F[0])) + chain(F) + arc(cs.r_root, theta(F[-1]), -theta(F[-1]))
             + chain((F * [-1, 1])[::-1]) + arc(cs.r_tip, -theta(F[0]), -math.pi / z2))  # fmt: skip
    r_out = 1.1 * m * z2 / 2 + 3 * m  # the default outer diameter 2·(1.1·r2 + 3m)
    assert parts.report["cs_outer_diameter_mm"] == pytest.approx(2 * r_out, abs=1e-9)
    cs_area = math.pi * r_out**2 - z2 * abs(space)
    # the B-spline through the conjugate points adds < 0.5 µm × flank length per flank: 2e-8 measured
    assert _prism_volume(parts.cs, b) == pytest.approx(cs_area * b, rel=1e-6)
    # WG cam (cosine neutral curve r = r_m + u0·cos 2φ: area π r_m² + π u0²/2)
    assert d.wave_generator.shape == "cosine"
    length = quad(lambda f: math.hypot(r_m + u0 * math.cos(2 * f), 2 * u0 * math.sin(2 * f)), 0, 2 * math.pi,
                  limit=200)[0]  # fmt: skip
    off = t / 2 + parts.report["wg_bearing_mm"]
    assert parts.report["wg_bearing_mm"] == pytest.approx(0.08 * r_m, rel=1e-9)
    shaft = parts.report["wg_shaft_diameter_mm"] / 2
    wg_area = math.pi * r_m**2 + math.pi * u0**2 / 2 - length * off + math.pi * off**2 - math.pi * shaft**2
    assert _prism_volume(parts.wg, b) == pytest.approx(wg_area * b, rel=1e-8)
    # bounding boxes: the tip circle through A, the CS outer circle, the cam's axes (major along Y)
    fb, cb, wb = parts.fs.BoundingBox(), parts.cs.BoundingBox(), parts.wg.BoundingBox()
    assert fb.xlen / 2 == pytest.approx(r_tip, abs=1e-6) and fb.ylen / 2 == pytest.approx(r_tip, abs=1e-6)
    assert r_tip == pytest.approx(m * z1 / 2 + h_a, abs=1e-3)  # r1 + h_a, but through A at x_A > 0
    assert cb.xlen / 2 == pytest.approx(r_out, abs=1e-6) and cb.ylen / 2 == pytest.approx(r_out, abs=1e-6)
    assert wb.ylen / 2 == pytest.approx(r_m + u0 - off, abs=1e-6)
    assert wb.xlen / 2 == pytest.approx(r_m - u0 - off, abs=1e-6)
    for bb in (fb, cb, wb):
        assert bb.zmin == pytest.approx(0.0, abs=1e-6) and bb.zmax == pytest.approx(b, abs=1e-6)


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
    splines = [e for e in parts.profiles["circular_spline"][1][0] if e.geomType() == "BSPLINE"]
    assert len(splines) == 2 * d.gear.z_circ


def test_cs_flanks_of_the_solid_pass_within_half_a_micron_of_the_conjugate_points(parts):
    """Read back from the solid itself: the B-spline edges of its end face at z = 0 that bound
    tooth space 0, sampled densely, against the conjugate points (right flank) and their mirror
    (left flank), and the same space one pitch on and half a turn on (the pattern repeats); the
    reported fit deviation is what this measures."""
    from scipy.spatial import cKDTree

    from swgcad.geometry.frames import rotate_cw
    from swgcad.meshing.conjugate import solve

    d = parts.design
    z2 = d.gear.z_circ
    cs = solve(d)
    right = cs.flank * [np.sign(cs.flank[:, 0].mean()), 1]
    left = right * [-1, 1]
    bottom = [f for f in parts.cs.Faces() if f.BoundingBox().zmax < 1e-6]  # the end face, cut in sectors
    assert len(bottom) >= 1
    splines = [e for f in bottom for e in f.Edges() if e.geomType() == "BSPLINE"]
    assert len(splines) == 2 * z2

    def space_of(e):  # the tooth space an edge bounds: its midpoint's angle in pitches, rounded
        mid = e.positionAt(0.5)
        k = round(math.atan2(mid.x, mid.y) * z2 / (2 * math.pi))
        return k % z2

    ts = np.linspace(0, 1, 10001).tolist()
    worst = []
    for k in (0, 1, z2 // 2):
        edges = [e for e in splines if space_of(e) == k]
        assert len(edges) == 2, k  # two flanks per tooth space
        sampled = [np.array([(p.x, p.y) for p in e.positions(ts)]) for e in edges]
        spacing = max(np.max(np.linalg.norm(np.diff(p, axis=0), axis=1)) for p in sampled)
        tree = cKDTree(np.concatenate(sampled))
        dist_r = tree.query(rotate_cw(right, 2 * math.pi * k / z2))[0]
        dist_l = tree.query(rotate_cw(left, 2 * math.pi * k / z2))[0]
        assert max(dist_r.max(), dist_l.max()) <= 5e-4 + spacing / 2, k
        worst.append((dist_r.max(), spacing))
    # the report's deviation (kernel projection) is what the dense sampling finds, to its spacing
    dev = parts.report["cs_fit_max_dev_um"] * 1e-3
    (found, spacing), *_ = worst
    assert dev - 1e-7 <= found <= dev + spacing / 2 + 1e-7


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
    assert not any(e.dxftype() == "SPLINE" for e in cs)  # the flanks are biarcs by default
    assert sum(1 for e in cs if e.dxftype() == "ARC") >= 2 * d.gear.z_circ * 8
    wg = [e for e in msp.query("LINE ARC") if e.dxf.layer == "WG"]
    loops = _loops(wg)
    assert len(loops) == 1 and loops[0][1]  # the cam: one closed G1 chain
    assert len(msp.query("CIRCLE")) == 3  # FS bore, CS outer diameter, WG shaft bore


def test_to_build123d_view(parts):
    v = parts.to_build123d()
    assert set(v) == {"flexspline", "circular_spline", "wave_generator"}
    assert v["flexspline"].volume == pytest.approx(parts.fs.Volume(), rel=1e-12)
    assert v["circular_spline"].is_valid


def test_kernel_failure_is_a_cad_build_error():
    from swgcad.cad import occ
    from swgcad.errors import CadBuildError
    from swgcad.geometry.profile import Line

    segs = [Line((0.0, 0.0), (1.0, 0.0)), Line((1.0, 0.0), (1.0, 1.0))]  # open: it never returns to (0, 0)
    with pytest.raises(CadBuildError, match="test part: edge 1 .*check the outline for gaps"):
        occ.closed_wire([occ.segment_curve(s) for s in segs], np.array([s.start for s in segs]), what="test part")


def test_bad_dimensions_are_parameter_errors():
    from swgcad.cad.parts import build
    from swgcad.params import ParameterError, preset

    with pytest.raises(ParameterError, match="outer_diameter_mm"):
        build(preset("paper-initial"), outer_diameter_mm=50.0)
    with pytest.raises(ParameterError, match="bore_diameter_mm"):
        build(preset("paper-initial"), bore_diameter_mm=60.0)


def test_cli_design_writes_the_drive(tmp_path, capsys):
    import gc

    from swgcad.cli import main

    before = gc.get_threshold()
    assert main(["design", "--preset", "paper-initial", "--formats", "step,stl,dxf,svg", "--out", str(tmp_path)]) == 0
    assert gc.get_threshold() == before  # the command's own collector setting is put back
    out = capsys.readouterr().out
    assert "max deviation" in out
    for f in ("flexspline.step", "circular_spline.step", "wave_generator.step", "assembly.step", "flexspline.stl",
              "circular_spline.stl", "outlines.dxf", "drawing.svg", "assembly.png", "render.png", "design.toml",
              "cad_report.json"):  # fmt: skip
        assert (tmp_path / f).stat().st_size > 300, f
    assert not list(tmp_path.glob(".*"))  # no half-written temporary files left
    # the formats asked for, and no more: the HTML page and its GLB only with html (the default has it)
    assert not (tmp_path / "report.html").exists() and not (tmp_path / "assembly.glb").exists()


def test_cli_design_a_failed_build_leaves_no_pictures(tmp_path, capsys, monkeypatch):
    """The pictures' child starts before the solids are built: if the build fails, it is stopped
    and its files (finished or not) are removed; the command reports the failure in one line."""
    import time

    import swgcad.cad.parts as cad_parts
    from swgcad.cli import main
    from swgcad.errors import CadBuildError

    def failing_build(*a, **k):
        t0 = time.perf_counter()  # wait until the child has written some of its files
        while not (tmp_path / "drawing.svg").exists() and time.perf_counter() - t0 < 60:
            time.sleep(0.05)
        assert (tmp_path / "drawing.svg").exists()
        raise CadBuildError("circular spline: the kernel built an invalid solid; try more points")

    (tmp_path / "render.png").write_bytes(b"an earlier run's render")  # not this run's: kept

    monkeypatch.setattr(cad_parts, "build", failing_build)
    assert main(["design", "--preset", "paper-initial", "--formats", "stl,svg", "--out", str(tmp_path)]) == 2
    assert "invalid solid" in capsys.readouterr().err
    for _ in range(2):  # now, and a second later: the child is gone and writes nothing more
        left = sorted(p.name for p in tmp_path.iterdir())
        assert [n for n in left if n.endswith((".png", ".svg")) or n.startswith(".")] == ["render.png"], left
        time.sleep(1.0)
    assert (tmp_path / "render.png").read_bytes() == b"an earlier run's render"


def test_cli_design_bad_formats_and_variant(tmp_path, capsys):
    from swgcad.cli import main

    assert main(["design", "--preset", "paper-initial", "--formats", "iges", "--out", str(tmp_path)]) == 2
    assert "iges" in capsys.readouterr().err
    assert main(["design", "--preset", "paper-initial", "--formats", "html", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "at least one of step, stl, dxf, svg" in err and len(err.strip().splitlines()) == 1
    assert main(["design", "--preset", "paper-initial", "--bolt-holes", "12,2.5", "--out", str(tmp_path)]) == 2
    assert "COUNT,DIAMETER,PCD" in capsys.readouterr().err


def test_cli_design_refreshes_an_old_report_page(tmp_path):
    """Without html in --formats, a report.html already in the directory is rewritten, never left stale."""
    from swgcad.cli import main

    (tmp_path / "report.html").write_text("old page")
    assert main(["design", "--preset", "paper-initial", "--formats", "stl", "--out", str(tmp_path)]) == 0
    page = (tmp_path / "report.html").read_text()
    assert page != "old page" and "cad_report" in page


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

    def end_face_area(solid):  # the bottom faces (sectors) integrated by the kernel, independent of the report
        from OCP.BRepGProp import BRepGProp
        from OCP.GProp import GProp_GProps

        total = 0.0
        for f in [f for f in solid.Faces() if f.geomType() == "PLANE" and abs(f.Center().z) < 1e-9]:
            g = GProp_GProps()
            BRepGProp.SurfaceProperties_s(f.wrapped, g, 1e-10, False)
            total += g.Mass()
        return total

    drop = (end_face_area(plain.cs) - end_face_area(p.cs)) * b
    assert p.report["cs_volume_mm3"] == pytest.approx(end_face_area(p.cs) * b, rel=1e-9)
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
    write_dxf(parts, tmp_path / "s.dxf", cs_as="spline")
    msp = ezdxf.readfile(str(tmp_path / "s.dxf")).modelspace()
    splines = [e for e in msp if e.dxftype() == "SPLINE"]
    assert len(splines) == 2 * parts.design.gear.z_circ + 1  # the flanks and the cam
    assert {e.dxf.degree for e in splines} == {3}  # cubic: what CAM systems read
    from swgcad.errors import ParameterError

    with pytest.raises(ParameterError, match="dxf_curves"):
        write_dxf(parts, tmp_path / "x.dxf", cs_as="nurbs")
    assert not (tmp_path / "x.dxf").exists()


def test_cli_dxf_curves_flag(tmp_path, capsys):
    from swgcad.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(
            ["design", "--preset", "paper-initial", "--formats", "dxf", "--dxf-curves", "arcs", "--out", str(tmp_path)]
        )
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--dxf-curves" in err and "biarc" in err
    assert main(["design", "--preset", "paper-initial", "--formats", "dxf", "--dxf-polyline", "--dxf-curves",
                 "spline", "--out", str(tmp_path)]) == 2  # fmt: skip
    assert capsys.readouterr().err.count("\n") == 1
    assert main(["design", "--preset", "paper-initial", "--formats", "dxf", "--assembly-clearance-um", "1",
                 "--out", str(tmp_path)]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--assembly-clearance-um" in err
    assert not list(tmp_path.iterdir())


def _end_face(shape):
    """The planar end face of a prism at z = 0 (an OCP face; a compound of them where the end
    face is cut into sectors)."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRep import BRep_Builder
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.BRepBndLib import BRepBndLib
    from OCP.GeomAbs import GeomAbs_Plane
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS, TopoDS_Compound

    found = []
    ex = TopExp_Explorer(shape, TopAbs_FACE)
    while ex.More():
        f = TopoDS.Face_s(ex.Current())
        box = Bnd_Box()
        BRepBndLib.Add_s(f, box)
        if BRepAdaptor_Surface(f).GetType() == GeomAbs_Plane and box.CornerMax().Z() < 1e-6:
            found.append(f)
        ex.Next()
    if not found:
        raise AssertionError("no end face at z = 0")
    if len(found) == 1:
        return found[0]
    bb, comp = BRep_Builder(), TopoDS_Compound()
    bb.MakeCompound(comp)
    for f in found:
        bb.Add(comp, f)
    return comp


def _kernel_overlap(a, b) -> tuple[float, int]:
    """Area (mm²) and number of faces of the kernel's boolean common of two planar faces: what a
    CAD interference check reports, per slice."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Common
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    op = BRepAlgoAPI_Common(a, b)
    op.Build()
    assert op.IsDone()
    g = GProp_GProps()
    BRepGProp.SurfaceProperties_s(op.Shape(), g)
    ex, n = TopExp_Explorer(op.Shape(), TopAbs_FACE), 0
    while ex.More():
        n += 1
        ex.Next()
    return g.Mass(), n


def _bopcheck_faulty(a, b) -> bool:
    """OCC's BOPCheck (``BOPAlgo_ArgumentAnalyzer`` in self-interference mode) of the compound of
    two shapes: True when it finds them intersecting, as CAD tools' checks of an assembly do."""
    from OCP.BOPAlgo import BOPAlgo_ArgumentAnalyzer
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    comp, bb = TopoDS_Compound(), BRep_Builder()
    bb.MakeCompound(comp)
    bb.Add(comp, a)
    bb.Add(comp, b)
    an = BOPAlgo_ArgumentAnalyzer()
    an.SetShape1(comp)
    an.SelfInterMode = True
    an.Perform()
    return bool(an.HasFaulty())


@pytest.mark.slow
def test_assembly_clearance_leaves_no_slivers(tmp_path):
    """The zero-backlash assembly's CS and deformed FS overlap in slivers by the kernel's own
    boolean (what CAD interference tools list) and BOPCheck calls them self-intersecting; the
    assembly with a 1 µm clearance has neither, its
    STEP re-reads with the opened CS, and the opened CS's end face is the nominal one less the
    flank band (area change ≈ clearance × the tooth-space outline length)."""
    import cadquery as cq

    import swgcad
    from swgcad.errors import ParameterError
    from swgcad.io.design_files import export_all

    d = swgcad.Design(name="small", gear=swgcad.Gear(module_mm=0.5, z_flex=60, z_circ=62, face_width_mm=4.0))
    p = swgcad.build(d)
    fs = _end_face(p.deformed_shape(0.0))
    area, pieces = _kernel_overlap(_end_face(p.shapes["circular_spline"]), fs)
    assert pieces > 0 and area > 0  # the slivers of the exact conjugate
    opened = p.cs_with_clearance(1.0)
    assert p.cs_with_clearance(1.0) is opened and p.cs_with_clearance(0.0) is p.shapes["circular_spline"]
    assert _kernel_overlap(_end_face(opened), fs) == (0.0, 0)
    assert _bopcheck_faulty(_end_face(p.shapes["circular_spline"]), fs)  # what BOPCheck said of assembly.step
    assert not _bopcheck_faulty(_end_face(opened), fs)
    export_all(p, tmp_path, ("step",), assembly_clearance_um=1.0)
    back = cq.importers.importStep(str(tmp_path / "assembly_clearance.step")).solids().vals()
    assert len(back) == 3 and all(s.isValid() for s in back)
    from swgcad.cad.occ import face_area

    loss = face_area(_end_face(p.shapes["circular_spline"])) - face_area(_end_face(opened))
    ring = p.cs_ring.polygon(1e-4)
    perimeter = float(np.hypot(*np.diff(np.vstack([ring, ring[:1]]), axis=0).T).sum())
    assert loss == pytest.approx(perimeter * 1e-3, rel=0.01)  # the toothed bore offset by 1 µm
    with pytest.raises(ParameterError, match="assembly_clearance_um"):
        export_all(p, tmp_path, ("stl",), assembly_clearance_um=1.0)
    with pytest.raises(ParameterError, match="clearance_um"):
        p.cs_with_clearance(-1.0)


def test_the_deformed_bore_spline_follows_the_neutral_curve():
    """The deformed FS's bore interpolates a quarter of the outline's points (the check runs 0.44 s
    faster); it stays within 1 nm of the exact neutral-curve offset − t/2, for both WG shapes."""
    from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
    from OCP.gp import gp_Pnt

    from swgcad.cad.deformed import BORE_SPLINE_POINTS, bore_curve
    from swgcad.meshing.deformed import deformed_fs_outline, neutral_offset
    from swgcad.params import preset

    for shape in ("cosine", "elliptical"):
        d = preset("paper-optimized").with_(**{"wave_generator.shape": shape})
        curve, pts = bore_curve(deformed_fs_outline(d, 0.0))
        assert BORE_SPLINE_POINTS <= len(pts) < 2 * BORE_SPLINE_POINTS
        exact = neutral_offset(d, -d.gear.rim_mm / 2, n=4001)[:-1:3]  # between the interpolated points too
        dev = max(GeomAPI_ProjectPointOnCurve(gp_Pnt(float(x), float(y), 0.0), curve).LowerDistance() for x, y in exact)
        assert dev < 1e-6, (shape, dev)
