"""Kernel writers of the CAD outputs: STEP per part and the assembly, binary STL, DXF outlines for
wire-EDM (DCA as true ARC and LINE entities, CS flanks as SPLINE or a fine polyline), and the
part outlines as 2-D loops for the pictures drawn by :mod:`swgcad.io.design_files`.

Every file is written to a temporary name and moved into place: complete or absent.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .._io import write_atomic
from ..errors import CadBuildError, ParameterError
from ..geometry.profile import Arc
from ..params import real_number
from .parts import Parts, fs_outline

__all__ = ["write_step", "write_stl", "write_prism_stl", "write_dxf", "write_assembly_step", "profile_loops", "assembly_loops",
           "FORMATS", "CHORD_MM_RANGE"]

FORMATS = ("step", "stl", "dxf", "svg")
CHORD_MM_RANGE = (1e-5, 1.0)
"""Chord tolerances accepted by the mesh and drawing writers, mm (0.01 µm to 1 mm)."""


def _chord(chord_mm: float, where: str = "chord_mm") -> float:
    return real_number(chord_mm, where, *CHORD_MM_RANGE)


def write_step(shape, path: str | Path) -> Path:
    import cadquery as cq

    def w(tmp: Path) -> None:
        status = cq.exporters.export(shape, str(tmp), exportType="STEP")
        if tmp.stat().st_size == 0:
            raise CadBuildError(f"STEP export of {Path(path).name} wrote nothing ({status})")

    return write_atomic(path, w)


def write_assembly_step(assembly, path: str | Path) -> Path:
    return write_atomic(path, lambda tmp: assembly.export(str(tmp), exportType="STEP"))


def write_stl(shape, path: str | Path, chord_mm: float = 1e-3, angular: float = 0.2) -> Path:
    """Binary STL of any solid by the kernel's mesher, absolute chord tolerance (mm)."""
    chord_mm = _chord(chord_mm)
    angular = real_number(angular, "angular", 1e-4, 1.0)

    def w(tmp: Path) -> None:
        if not shape.exportStl(str(tmp), tolerance=chord_mm, angularTolerance=angular, ascii=False, relative=False):
            raise CadBuildError(f"STL export of {Path(path).name} failed; try a coarser chord tolerance")

    return write_atomic(path, w)


def _discretise(edges, chord_mm: float) -> np.ndarray:
    """A closed polygon through the edges (in order) with chord deflection ≤ chord_mm (OCC's
    quasi-uniform deflection sampler), (N, 2) mm, no repeated closing point."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GCPnts import GCPnts_QuasiUniformDeflection

    runs = []
    for e in edges:
        ad = BRepAdaptor_Curve(e.wrapped)
        sampler = GCPnts_QuasiUniformDeflection(ad, chord_mm)
        if not sampler.IsDone():
            raise CadBuildError("STL: an edge could not be discretised; try a coarser chord tolerance")
        ps = [sampler.Value(i) for i in range(1, sampler.NbPoints() + 1)]
        runs.append(np.array([(p.X(), p.Y()) for p in ps]))
    if len(runs) == 1:
        return runs[0][:-1]
    # chain the runs head to tail: orient the first by the second, then each by its predecessor
    nxt = runs[1]
    d_end = min(np.linalg.norm(runs[0][-1] - nxt[0]), np.linalg.norm(runs[0][-1] - nxt[-1]))
    d_start = min(np.linalg.norm(runs[0][0] - nxt[0]), np.linalg.norm(runs[0][0] - nxt[-1]))
    if d_start < d_end:
        runs[0] = runs[0][::-1]
    pts = [runs[0]]
    for xy in runs[1:]:
        if np.linalg.norm(xy[-1] - pts[-1][-1]) < np.linalg.norm(xy[0] - pts[-1][-1]):
            xy = xy[::-1]
        gap = np.linalg.norm(xy[0] - pts[-1][-1])
        if gap > 1e-6:
            raise CadBuildError(f"STL: the outline has a gap of {gap:.3g} mm between edges")
        pts.append(xy)
    pts = [p[:-1] for p in pts]
    poly = np.concatenate(pts)
    return poly


def write_prism_stl(profile: tuple[list, list[list]], height: float, path: str | Path, chord_mm: float = 1e-3) -> dict:
    """Binary STL of an extruded part from its 2-D profile: the edges sampled to the chord
    tolerance, triangulated and extruded by manifold3d (watertight by construction, and
    seconds faster than meshing B-spline faces).  Returns the mesh figures."""
    import manifold3d as mf
    import trimesh

    chord_mm = _chord(chord_mm)
    height = real_number(height, "height", 0.0, 1e6, lo_open=True)
    outer, holes = profile
    # A chord polygon is inscribed: it loses ~(2/3)·chord·perimeter of area, 0.2 % on the thin
    # CS ring at 1 µm.  Sampling at a quarter of the tolerance keeps the chord error within it
    # and the volume within 0.05 %.
    c = chord_mm / 4
    loops = [_discretise(outer, c)] + [_discretise(h, c) for h in holes]
    # work in µm so Clipper's 8 decimals are far below the chord tolerance
    xs = mf.CrossSection([lp * 1000.0 for lp in loops], mf.FillRule.EvenOdd)
    m = xs.extrude(height * 1000.0)
    if m.status() != mf.Error.NoError:
        raise CadBuildError(f"STL of {Path(path).name}: manifold3d reports {m.status()}")
    mesh = m.to_mesh()
    tm = trimesh.Trimesh(np.asarray(mesh.vert_properties)[:, :3] / 1000.0, np.asarray(mesh.tri_verts), process=False)
    if not tm.is_watertight:
        raise CadBuildError(f"STL of {Path(path).name}: the mesh is not watertight")
    write_atomic(path, lambda tmp: tm.export(str(tmp), file_type="stl"))
    return {"triangles": int(len(tm.faces)), "volume_mm3": float(tm.volume), "watertight": True}


def _spline_entity(msp, edge, layer: str) -> None:
    """A DXF SPLINE from an OCC B-spline edge (degree, knots, control points, weights)."""
    from OCP.BRep import BRep_Tool
    from OCP.GeomAdaptor import GeomAdaptor_Curve

    curve = BRep_Tool.Curve_s(edge.wrapped, 0.0, 1.0)
    bs = GeomAdaptor_Curve(curve).BSpline()
    poles = [(bs.Pole(i).X(), bs.Pole(i).Y(), 0.0) for i in range(1, bs.NbPoles() + 1)]
    knots = []
    for i in range(1, bs.NbKnots() + 1):
        knots += [bs.Knot(i)] * bs.Multiplicity(i)
    sp = msp.add_open_spline(poles, degree=bs.Degree(), knots=knots, dxfattribs={"layer": layer})
    if bs.IsRational():
        sp.dxf.flags |= 4
        sp.weights = [bs.Weight(i) for i in range(1, bs.NbPoles() + 1)]


def write_dxf(parts: Parts, path: str | Path, cs_as: str = "spline", polyline_tol_mm: float = 1e-4) -> Path:
    """2-D outlines of FS and CS (one closed outline per ring, plus the bores).

    FS: ARC and LINE entities (the DCA is exactly arcs and lines).  CS flanks: SPLINE (the
    fitted B-spline) or, with ``cs_as="polyline"``, a polyline with chord error below
    ``polyline_tol_mm``.
    """
    import ezdxf

    if cs_as not in ("spline", "polyline"):
        raise ParameterError("cs_as", cs_as, "'spline' or 'polyline'")
    polyline_tol_mm = _chord(polyline_tol_mm, "polyline_tol_mm")
    d = parts.design
    doc = ezdxf.new("R2010", setup=True)
    doc.units = ezdxf.units.MM
    msp = doc.modelspace()
    for name, colour in (("FS", 5), ("CS", 7), ("WG", 30)):
        doc.layers.add(name, color=colour)
    for seg in fs_outline(d):
        if isinstance(seg, Arc):
            c = seg.center
            a0 = math.degrees(math.atan2(seg.start[1] - c[1], seg.start[0] - c[0]))
            a1 = math.degrees(math.atan2(seg.end[1] - c[1], seg.end[0] - c[0]))
            am = math.degrees(math.atan2(seg.mid[1] - c[1], seg.mid[0] - c[0]))
            ccw = ((am - a0) % 360) <= ((a1 - a0) % 360)
            start, end = (a0, a1) if ccw else (a1, a0)  # DXF arcs run counter-clockwise
            msp.add_arc(c, seg.radius, start, end, dxfattribs={"layer": "FS"})
        else:
            msp.add_line(seg.start, seg.end, dxfattribs={"layer": "FS"})
    msp.add_circle((0, 0), parts.report["fs_bore_diameter_mm"] / 2, dxfattribs={"layer": "FS"})
    # CS: one pitch of edges, rotated z2 times
    from ..meshing.conjugate import solve
    from .parts import cs_pitch_edges

    cs = solve(d)
    edges, _ = cs_pitch_edges(d, cs)
    for j in range(cs.z):
        ang = 2 * math.pi * j / cs.z
        for e in edges:
            ej = e.rotate((0, 0, 0), (0, 0, 1), math.degrees(ang)) if j else e
            gt = ej.geomType()
            if gt == "LINE":
                p0, p1 = ej.startPoint(), ej.endPoint()
                msp.add_line((p0.x, p0.y), (p1.x, p1.y), dxfattribs={"layer": "CS"})
            elif gt == "CIRCLE":
                c = ej.arcCenter()
                r = ej.radius()
                p0, pm, p1 = ej.startPoint(), ej.positionAt(0.5), ej.endPoint()
                a0 = math.degrees(math.atan2(p0.y - c.y, p0.x - c.x))
                a1 = math.degrees(math.atan2(p1.y - c.y, p1.x - c.x))
                am = math.degrees(math.atan2(pm.y - c.y, pm.x - c.x))
                ccw = ((am - a0) % 360) <= ((a1 - a0) % 360)
                msp.add_arc((c.x, c.y), r, *((a0, a1) if ccw else (a1, a0)), dxfattribs={"layer": "CS"})
            elif cs_as == "spline":
                _spline_entity(msp, ej, "CS")
            else:
                n = max(16, int(math.ceil(ej.Length() / math.sqrt(8 * polyline_tol_mm * 0.2))))
                pts = [(p.x, p.y) for p in (ej.positionAt(t) for t in np.linspace(0, 1, n + 1))]
                msp.add_lwpolyline(pts, dxfattribs={"layer": "CS"})
    msp.add_circle((0, 0), parts.report["cs_outer_diameter_mm"] / 2, dxfattribs={"layer": "CS"})
    return write_atomic(path, lambda tmp: doc.saveas(str(tmp)))


def assembly_loops(parts: Parts, psi_deg: float, chord_mm: float) -> dict[str, list[np.ndarray]]:
    """Outline loops (mm) of the CS, the flexspline deformed at ψ and the cam turned to ψ."""
    from .deformed import deformed_fs

    fsd = deformed_fs(parts.design, math.radians(psi_deg))
    bottom = [f for f in fsd.Faces() if f.BoundingBox().zmax < 1e-3][0]
    rot = math.radians(psi_deg)

    def turn(p):
        c, s_ = math.cos(rot), math.sin(rot)
        return np.stack([p[:, 0] * c + p[:, 1] * s_, -p[:, 0] * s_ + p[:, 1] * c], axis=1)

    cs_out, cs_holes = parts.profiles["circular spline"]
    wg_out, wg_holes = parts.profiles["wave generator"]
    return {
        "circular spline": [_discretise(cs_out, chord_mm)] + [_discretise(h, chord_mm) for h in cs_holes],
        "flexspline": [_discretise(w.Edges(), chord_mm) for w in [bottom.outerWire(), *bottom.innerWires()]],
        "wave generator": [turn(_discretise(wg_out, chord_mm))] + [turn(_discretise(h, chord_mm)) for h in wg_holes],
    }


def profile_loops(parts: Parts, chord_mm: float) -> dict[str, list[np.ndarray]]:
    """Outline loops (mm) of the three undeformed parts, sampled to ``chord_mm``."""
    chord_mm = _chord(chord_mm)
    return {name: [_discretise(parts.profiles[name][0], chord_mm)] + [_discretise(h, chord_mm) for h in parts.profiles[name][1]]
            for name in ("flexspline", "circular spline", "wave generator")}  # fmt: skip
