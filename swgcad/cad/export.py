"""Kernel writers of the CAD outputs: STEP per part and the assembly (OCP's XCAF writer, no
cadquery; every product named), binary STL (manifold3d prisms of the sampled outlines; the
kernel's mesher for the cup), and the DXF outlines for wire-EDM CAM (the DCA as true ARC and LINE
entities; the CS flanks and the cam as G1 biarcs within :data:`DXF_TOL_MM`, cubic SPLINEs or
polylines).

Every file is written to a temporary name and moved into place: complete or absent.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._io import write_atomic
from .._polygons import cross_section
from ..errors import CadBuildError, ParameterError
from ..geometry.frames import arc_angles, polar_point, rotate_cw
from ..geometry.profile import Arc
from ..params import CHORD_MM_RANGE, real_number
from . import occ
from .parts import PART_COLOURS, Parts

__all__ = ["write_step", "write_stl", "write_prism_stl", "write_part_stl", "write_dxf", "write_assembly_step",
           "CHORD_MM_RANGE", "DXF_CURVES", "DXF_TOL_MM"]  # fmt: skip


def _chord(chord_mm: float, where: str = "chord_mm") -> float:
    return real_number(chord_mm, where, *CHORD_MM_RANGE)


def _shape(shape):
    return getattr(shape, "wrapped", shape)  # a cadquery/build123d object or an OCP shape


def write_step(shape, path: str | Path, name: str | None = None,
               colour: tuple[float, float, float] | None = None) -> Path:  # fmt: skip
    """One part (an OCP shape, or a cadquery/build123d object) to STEP AP214, mm, its product
    named ``name`` (default: the file name without ``.step``; a part of :data:`PART_NAMES` gets
    its colour of :data:`PART_COLOURS` unless ``colour`` is given)."""
    name = Path(path).stem if name is None else name
    if not isinstance(name, str) or not name or len(name) > 200 or any(ord(c) < 32 for c in name):
        raise ParameterError("name", name, "a product name of 1 to 200 printable characters")
    rgb = PART_COLOURS.get(name) if colour is None else colour
    return write_atomic(path, lambda tmp: occ.write_step_shape(_shape(shape), tmp, name, rgb))


def write_assembly_step(parts: Parts, path: str | Path, psi_deg: float = 0.0, clearance_um: float = 0.0, *,
                        check_deformed: bool = True) -> Path:  # fmt: skip
    """The assembly at WG angle ψ (deg) to STEP: the CS and WG shapes of ``parts`` themselves, the
    flexspline deformed at ψ (built once per ψ), named and coloured.  ``clearance_um`` > 0: the
    CS with its tooth space opened by that much (:meth:`Parts.cs_with_clearance`), for CAD
    interference checks that would list the zero-backlash contacts as slivers.  ``check_deformed``
    False writes the deformed flexspline unchecked: for a caller that checks it meanwhile and
    removes the file if it fails (:func:`swgcad.io.design_files.export_all`)."""
    if not isinstance(parts, Parts) and hasattr(parts, "export"):  # a cadquery Assembly (the old call)
        assembly = parts
        return write_atomic(path, lambda tmp: assembly.export(str(tmp), exportType="STEP"))
    if not isinstance(parts, Parts):
        raise ParameterError("parts", parts, "the Parts of swgcad.build (or a cadquery Assembly)")
    psi_deg = real_number(psi_deg, "psi_deg", -360.0, 360.0)
    cs = parts.cs_with_clearance(clearance_um)
    # the deformed flexspline is checked here, once, unless the caller checks it meanwhile
    # (export_all does, beside the child that writes this file, and removes the file if it fails)
    if not isinstance(check_deformed, bool):
        raise ParameterError("check_deformed", check_deformed, "True or False")
    fs = parts.deformed_shape(psi_deg, checked=check_deformed)
    leaves = [("circular_spline", cs, PART_COLOURS["circular_spline"]),
              ("flexspline", fs, PART_COLOURS["flexspline"]),
              ("wave_generator", parts.wg_shape_at(psi_deg), PART_COLOURS["wave_generator"])]  # fmt: skip

    def w(tmp: Path) -> None:
        occ.write_step_assembly(parts.design.name, leaves, tmp)

    return write_atomic(path, w)


def write_stl(shape, path: str | Path, chord_mm: float = 1e-3, angular: float = 0.2) -> Path:
    """Binary STL of any solid by the kernel's mesher, absolute chord tolerance (mm)."""
    from OCP.BRepMesh import BRepMesh_IncrementalMesh
    from OCP.StlAPI import StlAPI_Writer

    chord_mm = _chord(chord_mm)
    angular = real_number(angular, "angular", 1e-4, 1.0)
    s = _shape(shape)

    def w(tmp: Path) -> None:
        BRepMesh_IncrementalMesh(s, chord_mm, False, angular, False)  # no thread pool: the library may fork
        wr = StlAPI_Writer()
        wr.ASCIIMode = False
        if not wr.Write(s, str(tmp)):
            raise CadBuildError(f"STL export of {Path(path).name} failed; try a coarser chord tolerance")

    return write_atomic(path, w)


def _closed_2_manifold(tris: NDArray[np.int64]) -> bool:
    """Whether every edge of the triangles is shared by exactly two of them, once each way round."""
    e = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    fwd = e[:, 0].astype(np.int64) * (int(e.max()) + 1) + e[:, 1]
    rev = e[:, 1].astype(np.int64) * (int(e.max()) + 1) + e[:, 0]
    return len(np.unique(fwd)) == len(fwd) and np.array_equal(np.sort(fwd), np.sort(rev))


def _binary_stl(verts: NDArray[np.float64], tris: NDArray[np.int64]) -> bytes:
    """A binary STL: 80-byte header, triangle count, then normal, three vertices, attribute."""
    v = verts[tris]  # (T, 3, 3)
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    rec = np.zeros(len(tris), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["n"], rec["v"] = n, v
    header = b"swgcad binary STL, mm".ljust(80, b" ")
    return header + np.array(len(tris), dtype="<u4").tobytes() + rec.tobytes()


def write_prism_stl(loops: list[NDArray[np.float64]], height: float, path: str | Path) -> dict:
    """Binary STL of an extruded part from its sampled end-face loops (mm; outer first, then the
    holes), triangulated and extruded by manifold3d: watertight by construction (and checked:
    every edge shared by two triangles, once each way round), and seconds faster than meshing
    B-spline faces.  Returns the mesh figures."""
    import manifold3d as mf

    height = real_number(height, "height", 0.0, 1e6, lo_open=True)
    # work in µm so Clipper's 8 decimals are far below the chord tolerance
    xs = cross_section([lp * 1000.0 for lp in loops])
    m = xs.extrude(height * 1000.0)
    if m.status() != mf.Error.NoError:
        raise CadBuildError(f"STL of {Path(path).name}: manifold3d reports {m.status()}")
    mesh = m.to_mesh()
    verts = np.asarray(mesh.vert_properties, dtype=float)[:, :3] / 1000.0
    tris = np.asarray(mesh.tri_verts, dtype=np.int64)
    if not _closed_2_manifold(tris):
        raise CadBuildError(f"STL of {Path(path).name}: the mesh is not watertight")
    data = _binary_stl(verts, tris)
    write_atomic(path, lambda tmp: tmp.write_bytes(data))
    v = verts[tris]
    volume = float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)
    return {"triangles": int(len(tris)), "volume_mm3": volume, "watertight": True}


def write_part_stl(parts: Parts, name: str, path: str | Path, chord_mm: float = 1e-3,
                   loops: dict[str, list[NDArray[np.float64]]] | None = None) -> dict:  # fmt: skip
    """The STL of part ``name`` of ``parts`` with chord error ≤ ``chord_mm``.

    A chord polygon is inscribed: it loses ~(2/3)·chord·perimeter of area, 0.2 % on the thin CS
    ring at 1 µm.  The outline is sampled at a quarter of the tolerance (pass ``loops`` =
    ``parts.loops(chord_mm / 4)`` to share the sampling between parts), which keeps the volume
    within 0.05 %.
    """
    chord_mm = _chord(chord_mm)
    if name not in parts.shapes:
        raise ParameterError("name", name, "one of " + ", ".join(parts.shapes))
    if name == "flexspline" and parts.report.get("fs_variant") == "cup":  # not a prism: the kernel meshes it
        return _kernel_stl(parts.shapes[name], Path(path), chord_mm)
    lp = (parts.loops(chord_mm / 4) if loops is None else loops)[name]
    return write_prism_stl(lp, parts.design.gear.face_width_mm, path)


def _kernel_stl(shape, path: Path, chord_mm: float) -> dict:
    """The kernel's STL of a solid that is not a prism, re-read and checked watertight."""
    write_stl(shape, path, chord_mm)
    tris, verts = _read_binary_stl(path)
    if not _closed_2_manifold(tris):
        path.unlink()
        raise CadBuildError(f"STL of {path.name} is not watertight; try a coarser chord tolerance")
    v = verts[tris]
    volume = float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)
    return {"triangles": int(len(tris)), "volume_mm3": volume, "watertight": True}


def _read_binary_stl(path: Path) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Triangles (T, 3) over merged vertices (V, 3) of a binary STL (vertices merged exactly)."""
    data = path.read_bytes()
    n = int(np.frombuffer(data, "<u4", 1, 80)[0])
    rec = np.frombuffer(data, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")], count=n, offset=84)
    verts, inv = np.unique(rec["v"].reshape(-1, 3).astype(float), axis=0, return_inverse=True)
    return inv.reshape(-1, 3).astype(np.int64), verts


def _dxf_arc(msp, seg: Arc, layer: str) -> None:
    t0, sweep = arc_angles(seg.center, seg.start, seg.mid, seg.end)
    a0, a1 = math.degrees(float(t0)), math.degrees(float(t0 + sweep))
    start, end = (a0, a1) if sweep > 0 else (a1, a0)  # DXF arcs run counter-clockwise
    msp.add_arc(seg.center, seg.radius, start, end, dxfattribs={"layer": layer})


DXF_CURVES = ("biarc", "spline", "polyline")
"""How the DXF draws the CS flanks and the cam: G1 arcs and lines (default, what wire-EDM CAM
reads), cubic B-splines, or polylines."""
DXF_TOL_MM = 5e-4
"""The DXF's stated tolerance (0.5 µm): the CS flanks' arcs or cubic splines lie within it of the
conjugate points (the fit to the solid's flank B-spline gets what the B-spline's own deviation
leaves), the cam's within it of the solid's cam.  Measured and reported by :func:`write_dxf`."""
_DXF_SAMPLES_PER_SPAN = 4
"""Points per knot span of a B-spline handed to the biarc fit (at least 200 per curve)."""
_DXF_MAX_SAMPLES = 1500
"""At most this many (the cam's 1441 spans: one point a span, 0.1 mm apart; the fit checks four
interpolant points between neighbours, and its arcs are then measured against the curve itself)."""


def _curve_samples(curve, closed: bool, least: int = 200) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Points and tangents (N, 2) of a Geom B-spline, uniform in parameter, ``_DXF_SAMPLES_PER_SPAN``
    per knot span up to ``_DXF_MAX_SAMPLES``, and at least ``least`` (the last point repeats the
    first when ``closed``)."""
    from OCP.gp import gp_Pnt, gp_Vec

    u0, u1 = curve.FirstParameter(), curve.LastParameter()
    n = max(least, min(_DXF_SAMPLES_PER_SPAN * (curve.NbKnots() - 1), _DXF_MAX_SAMPLES)) + 1
    us = np.linspace(u0, u1, n)
    P, T = np.empty((n, 2)), np.empty((n, 2))
    p, v = gp_Pnt(), gp_Vec()
    for i, u in enumerate(us):
        curve.D1(float(u), p, v)
        P[i] = p.X(), p.Y()
        T[i] = v.X(), v.Y()
    if closed:
        P[-1], T[-1] = P[0], T[0]
    return P, T


def _curve_gap(segs, curve) -> float:
    """Largest distance (mm) from points of the arcs and lines (ends and quarter points) to a Geom
    curve, by the kernel's projection: the other direction of the biarc fit's own check."""
    from ..geometry.outline import sample_loop
    from .csring import flank_deviation

    pts = [np.asarray(s.start, dtype=float) for s in segs] + [np.asarray(segs[-1].end, dtype=float)]
    for s in segs:
        a, b = np.asarray(s.start, dtype=float), np.asarray(s.end, dtype=float)
        if isinstance(s, Arc):
            q = sample_loop([s], 1e-3 * s.radius)  # a few points along the arc
            pts.extend(q[1:])
        else:
            pts.extend([a + f * (b - a) for f in (0.25, 0.5, 0.75)])
    return flank_deviation(curve, np.asarray(pts))


def _biarcs(curve, tol: float, closed: bool = False) -> tuple[list, float]:
    """A G1 arc spline within ``tol`` of a Geom B-spline (both directions measured): segments, mm."""
    from ..geometry.arcspline import biarc_fit

    P, T = _curve_samples(curve, closed)
    fit = biarc_fit(P, T, tol, label="dxf")
    segs = list(fit.segments)
    return segs, max(fit.deviation_mm, _curve_gap(segs, curve))


def _cubic(curve, tol: float):
    """A cubic (C2) B-spline within ``tol`` of a Geom B-spline: (curve, measured deviation mm).
    Fitted by the kernel to points of the curve, then measured both ways by projection."""
    from .csring import flank_deviation

    if curve.Degree() == 3 and not curve.IsPeriodic():
        return curve, 0.0
    if curve.Degree() == 3:  # the periodic cam: the same curve, its knots unwrapped
        c = curve.Copy()
        c.SetNotPeriodic()
        return c, 0.0
    P, _ = _curve_samples(curve, False)
    c = occ.approx_bspline(P, 0.5 * tol, 3, 3)
    if c.Degree() != 3:
        raise CadBuildError(f"DXF: no cubic spline within {tol * 1e3:.3g} µm of the CS flank; try --dxf-curves biarc")
    Q, _ = _curve_samples(c, False, 1000)  # measured between the fitted points too
    return c, max(flank_deviation(c, P), flank_deviation(curve, Q))


def _spline_data(curve) -> tuple[int, list[float], NDArray[np.float64]]:
    poles = np.array([(curve.Pole(i).X(), curve.Pole(i).Y()) for i in range(1, curve.NbPoles() + 1)])
    knots: list[float] = []
    for i in range(1, curve.NbKnots() + 1):
        knots += [curve.Knot(i)] * curve.Multiplicity(i)
    return curve.Degree(), knots, poles


def _arc_table(segs) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Arcs (K, 5): centre x, y, radius, start and end angle (deg, counter-clockwise, as DXF has
    them) and lines (L, 4) of a segment list."""
    arcs, lines = [], []
    for seg in segs:
        if isinstance(seg, Arc):
            t0, sweep = arc_angles(seg.center, seg.start, seg.mid, seg.end)
            a0, a1 = math.degrees(float(t0)), math.degrees(float(t0 + sweep))
            lo, hi = (a0, a1) if sweep > 0 else (a1, a0)
            arcs.append((seg.center[0], seg.center[1], seg.radius, lo, hi))
        else:
            lines.append((*seg.start, *seg.end))
    return np.asarray(arcs, dtype=float).reshape(-1, 5), np.asarray(lines, dtype=float).reshape(-1, 4)


def _placed_arcs(arcs, lines, mirrored: bool, angle: float):
    """The arc and line tables mirrored in x (if asked), then turned ``angle`` rad clockwise."""
    a, ln = arcs.copy(), lines.copy()
    if mirrored:
        a[:, 0] = -a[:, 0]
        a[:, 3], a[:, 4] = 180.0 - arcs[:, 4], 180.0 - arcs[:, 3]
        ln[:, [0, 2]] = -ln[:, [0, 2]]
    a[:, :2] = rotate_cw(a[:, :2], angle)
    a[:, 3:] -= math.degrees(angle)  # a clockwise turn lowers counter-clockwise angles
    ln[:, :2], ln[:, 2:] = rotate_cw(ln[:, :2], angle), rotate_cw(ln[:, 2:], angle)
    return a, ln


def write_dxf(parts: Parts, path: str | Path, cs_as: str = "biarc", polyline_tol_mm: float = 1e-4,
              tol_mm: float = DXF_TOL_MM, report: dict[str, Any] | None = None) -> Path:  # fmt: skip
    """2-D outlines for wire-EDM CAM: layer FS (the flexspline ring and bore), CS (the toothed bore,
    outer circle, bolt holes), WG (the cam and the shaft bore); header ``$EXTMIN``/``$EXTMAX``.

    FS: ARC and LINE entities (the DCA is exactly arcs and lines).  CS flanks and the cam, by
    ``cs_as`` (one of :data:`DXF_CURVES`): ``"biarc"`` (default) a G1 arc spline (ARC, and LINE
    where an arc is flat) within ``tol_mm`` (:data:`DXF_TOL_MM`, 0.5 µm) of the conjugate points
    (the cam: of the solid's cam); ``"spline"`` cubic SPLINE entities within the same tolerance;
    ``"polyline"`` LWPOLYLINEs with chord error below ``polyline_tol_mm`` from the solid's curves.
    ``report``, if given, is filled with what was measured: the curves, the tolerance, the
    deviations (µm) and the entities per layer.
    """
    import ezdxf

    cs_as = _dxf_curves(cs_as)
    polyline_tol_mm = _chord(polyline_tol_mm, "polyline_tol_mm")
    tol_mm = real_number(tol_mm, "tol_mm", 1e-6, 0.1)
    report = {} if report is None else report
    report.update({"curves": cs_as, "tol_um": tol_mm * 1e3})
    doc = ezdxf.new("R2010", setup=True)
    doc.units = ezdxf.units.MM
    msp = doc.modelspace()
    for name, colour in (("FS", 5), ("CS", 7), ("WG", 30)):
        doc.layers.add(name, color=colour)
    for seg in parts.fs_segments:
        if isinstance(seg, Arc):
            _dxf_arc(msp, seg, "FS")
        else:
            msp.add_line(seg.start, seg.end, dxfattribs={"layer": "FS"})
    msp.add_circle((0, 0), parts.report["fs_bore_diameter_mm"] / 2, dxfattribs={"layer": "FS"})
    flank = parts.cs_ring.flank
    cs_dev = float(parts.cs_fit_max_dev_mm)  # the solid's flank from the conjugate points
    fit_tol = max(tol_mm - cs_dev, 0.25 * tol_mm)
    if cs_as == "biarc":
        segs, dev = _biarcs(flank, fit_tol)
        arcs, lines = _arc_table(segs)
        report["cs_flank_segments"] = len(segs)
    elif cs_as == "spline":
        cubic, dev = _cubic(flank, fit_tol)
        degree, knots, poles = _spline_data(cubic)
        report["cs_flank_poles"] = len(poles)
    else:
        pts = occ.sample_curve(flank, polyline_tol_mm)
        dev = polyline_tol_mm
    report["cs_flank_from_solid_um"] = dev * 1e3
    report["cs_flank_from_conjugate_points_um_max"] = (dev + cs_dev) * 1e3
    for kind, item in parts.cs_ring.entities():
        if kind == "arc":
            _dxf_arc(msp, item, "CS")
        elif kind == "line":
            msp.add_line(item.start, item.end, dxfattribs={"layer": "CS"})
        else:
            mirrored, angle = item
            if cs_as == "biarc":
                a, ln = _placed_arcs(arcs, lines, mirrored, angle)
                for cx, cy, r, a0, a1 in a:
                    msp.add_arc((cx, cy), r, a0, a1, dxfattribs={"layer": "CS"})
                for x0, y0, x1, y1 in ln:
                    msp.add_line((x0, y0), (x1, y1), dxfattribs={"layer": "CS"})
                continue
            src = poles if cs_as == "spline" else pts
            xy = rotate_cw(src * np.array([-1.0, 1.0]) if mirrored else src, angle)
            if cs_as == "spline":
                msp.add_open_spline([(x, y, 0.0) for x, y in xy], degree=degree, knots=knots,
                                    dxfattribs={"layer": "CS"})  # fmt: skip
            else:
                msp.add_lwpolyline([(float(x), float(y)) for x, y in xy], dxfattribs={"layer": "CS"})
    r_out = parts.report["cs_outer_diameter_mm"] / 2
    msp.add_circle((0, 0), r_out, dxfattribs={"layer": "CS"})
    if parts.report.get("cs_bolt_holes"):
        n_b, d_b, pcd = parts.report["cs_bolt_holes"]
        for i in range(n_b):
            c = polar_point(pcd / 2, 2 * math.pi * (i + 0.5) / n_b)
            msp.add_circle((float(c[0]), float(c[1])), d_b / 2, dxfattribs={"layer": "CS"})
    # the cam, as the CS flanks are drawn; its solid is a periodic cubic B-spline
    if cs_as == "biarc":
        segs, dev = _biarcs(parts.cam, tol_mm, closed=True)
        for seg in segs:
            if isinstance(seg, Arc):
                _dxf_arc(msp, seg, "WG")
            else:
                msp.add_line(seg.start, seg.end, dxfattribs={"layer": "WG"})
        report["wg_cam_segments"] = len(segs)
    elif cs_as == "spline":
        cubic, dev = _cubic(parts.cam, tol_mm)
        degree, knots, poles = _spline_data(cubic)
        msp.add_open_spline([(x, y, 0.0) for x, y in poles], degree=degree, knots=knots, dxfattribs={"layer": "WG"})
    else:
        pts = occ.sample_curve(parts.cam, polyline_tol_mm)
        msp.add_lwpolyline([(float(x), float(y)) for x, y in pts[:-1]], close=True, dxfattribs={"layer": "WG"})
        dev = polyline_tol_mm
    report["wg_cam_from_solid_um"] = dev * 1e3
    msp.add_circle((0, 0), parts.report["wg_shaft_diameter_mm"] / 2, dxfattribs={"layer": "WG"})
    # the drawing's extents: the CS outer circle holds everything
    # (ezdxf copies the model space's extents into $EXTMIN/$EXTMAX as it saves)
    msp.dxf.extmin, msp.dxf.extmax = (-r_out, -r_out, 0.0), (r_out, r_out, 0.0)
    doc.header["$EXTMIN"], doc.header["$EXTMAX"] = (-r_out, -r_out, 0.0), (r_out, r_out, 0.0)
    doc.set_modelspace_vport(height=2.2 * r_out, center=(0.0, 0.0))
    counts: dict[str, int] = {}
    for e in msp:
        counts[e.dxf.layer] = counts.get(e.dxf.layer, 0) + 1
    report["entities"] = counts
    return write_atomic(path, lambda tmp: doc.saveas(str(tmp)))


def _dxf_curves(value) -> str:
    if value == "polyline" or value == "spline" or value == "biarc":
        return str(value)
    raise ParameterError("dxf_curves", value, "one of " + ", ".join(DXF_CURVES))
