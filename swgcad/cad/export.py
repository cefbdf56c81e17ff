"""Writers of the CAD outputs: STEP per part and the assembly, binary STL, DXF outlines for
wire-EDM (DCA as true ARC and LINE entities, CS flanks as SPLINE or a fine polyline), SVG.

Every file is written to a temporary name and moved into place: complete or absent.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_atomic
from ..errors import CadBuildError, ParameterError
from ..geometry.profile import Arc
from ..params import real_number
from .parts import Parts, fs_outline

__all__ = ["write_step", "write_stl", "write_dxf", "write_svg", "write_assembly_step", "export_all", "FORMATS"]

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


def write_svg(parts: Parts, path: str | Path, chord_mm: float = 2e-3) -> list[Path]:
    """A drawing of the part outlines (SVG, and PNG beside it), from the B-rep edges sampled to
    ``chord_mm``: much faster than hidden-line removal of the 3-D solids, and what a wire-EDM
    drawing shows anyway."""
    from ..io.plots import plot_drawing, save_figure

    chord_mm = _chord(chord_mm)
    loops = {name: [_discretise(parts.profiles[name][0], chord_mm)] + [_discretise(h, chord_mm) for h in parts.profiles[name][1]]
             for name in ("flexspline", "circular spline", "wave generator")}  # fmt: skip
    d = parts.design
    fig = plot_drawing(loops, {"design": d.name, "z1": d.gear.z_flex, "z2": d.gear.z_circ, "module_mm": d.m,
                               "face_width_mm": d.gear.face_width_mm}, detail_center=(0.0, d.gear.r2))  # fmt: skip
    return save_figure(fig, Path(path).with_suffix(""), ("svg", "png"))


def _assembly_loops(parts: Parts, psi_deg: float, chord_mm: float) -> dict[str, list[np.ndarray]]:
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


def write_assembly_picture(parts: Parts, path: str | Path, psi_deg: float = 0.0, chord_mm: float = 2e-3) -> list[Path]:
    """PNG/SVG picture of the assembly at WG angle ψ: CS, the deformed flexspline, the cam."""
    from ..io.plots import plot_drawing, save_figure

    d = parts.design
    rot = math.radians(psi_deg)
    fig = plot_drawing(_assembly_loops(parts, psi_deg, chord_mm),
                       {"design": d.name, "wg_angle_deg": psi_deg, "z1": d.gear.z_flex, "z2": d.gear.z_circ,
                        "deflection_mm": d.u0}, detail_center=(d.gear.r2 * math.sin(rot), d.gear.r2 * math.cos(rot)))  # fmt: skip
    fig.axes[0].set_title(f"{d.name}: assembly at WG angle {psi_deg:g}° (flexspline deformed)")
    fig.axes[1].set_title("detail at the WG major axis")
    return save_figure(fig, Path(path).with_suffix(""), ("png", "svg"))


def write_render(parts: Parts, path: str | Path, psi_deg: float = 0.0, chord_mm: float = 5e-3) -> list[Path]:
    """A shaded 3-D rendering (PNG) of the assembly at WG angle ψ and of the meshing zone, from
    the solids' outlines sampled to ``chord_mm`` and extruded by manifold3d."""
    import manifold3d as mf

    from ..io.plots import plot_render, save_figure

    d = parts.design
    b = d.gear.face_width_mm
    rot = math.radians(psi_deg)
    colours = {
        "circular spline": (0.62, 0.64, 0.68),
        "flexspline": (0.25, 0.50, 0.85),
        "wave generator": (0.92, 0.58, 0.18),
    }
    meshes = {}
    for name, ls in _assembly_loops(parts, psi_deg, chord_mm).items():
        m = mf.CrossSection([lp * 1000.0 for lp in ls], mf.FillRule.EvenOdd).extrude(b * 1000.0).to_mesh()
        meshes[name] = (np.asarray(m.vert_properties)[:, :3] / 1000.0, np.asarray(m.tri_verts), colours[name])
    zx, zy = d.gear.r2 * math.sin(rot), d.gear.r2 * math.cos(rot)
    fig = plot_render(meshes, {"design": d.name, "wg_angle_deg": psi_deg, "chord_um": chord_mm * 1e3},
                      zoom=(zx, zy, 1.2), title=f"{d.name} at WG angle {psi_deg:g}°")  # fmt: skip
    return save_figure(fig, Path(path).with_suffix(""), ("png",))


def export_all(parts: Parts, out: str | Path, formats: tuple[str, ...] = ("step", "stl", "dxf"), chord_mm: float = 1e-3,
               psi_deg: float = 0.0, cs_as: str = "spline") -> dict[str, Any]:  # fmt: skip
    """Everything into ``out``: per part STEP/STL, the assembly STEP, DXF, SVG, design, CSV.

    ``formats`` ⊆ :data:`FORMATS`, not empty; ``chord_mm`` in :data:`CHORD_MM_RANGE`; ``psi_deg``
    in [−360, 360].  All are checked before anything is written.
    """
    import time

    from ..io.tables import write_csv
    from ..params import save_design

    if isinstance(formats, str) or not formats or any(f not in FORMATS for f in formats):
        raise ParameterError("formats", formats, "a non-empty tuple of " + ", ".join(FORMATS))
    chord_mm = _chord(chord_mm)
    psi_deg = real_number(psi_deg, "psi_deg", -360.0, 360.0)
    if cs_as not in ("spline", "polyline"):
        raise ParameterError("cs_as", cs_as, "'spline' or 'polyline'")
    if not isinstance(parts, Parts):
        raise ParameterError("parts", parts, "the Parts of swgcad.build")
    out = Path(out)
    written: dict[str, Any] = {"files": [], "timings_s": {}}
    named = {"flexspline": parts.fs, "circular_spline": parts.cs, "wave_generator": parts.wg}
    if "step" in formats:
        t0 = time.perf_counter()
        for n, s in named.items():
            written["files"].append(str(write_step(s, out / f"{n}.step")))
        written["timings_s"]["step_parts"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        written["files"].append(str(write_assembly_step(parts.assembly(psi_deg), out / "assembly.step")))
        written["timings_s"]["step_assembly"] = time.perf_counter() - t0
    if "stl" in formats:
        t0 = time.perf_counter()
        keys = {"flexspline": "flexspline", "circular_spline": "circular spline", "wave_generator": "wave generator"}
        written["stl"] = {}
        for n in named:
            if n == "flexspline" and parts.report.get("fs_variant") == "cup":  # not a prism: the kernel meshes it
                write_stl(parts.fs, out / f"{n}.stl", chord_mm)
                import trimesh

                m = trimesh.load(str(out / f"{n}.stl"))
                written["stl"][n] = {"triangles": int(len(m.faces)), "volume_mm3": float(m.volume),
                                     "watertight": bool(m.is_watertight)}  # fmt: skip
                if not m.is_watertight:
                    (out / f"{n}.stl").unlink()
                    raise CadBuildError("STL of the cup flexspline is not watertight; try a coarser chord tolerance")
            else:
                written["stl"][n] = write_prism_stl(parts.profiles[keys[n]], parts.design.gear.face_width_mm,
                                                    out / f"{n}.stl", chord_mm)  # fmt: skip
            written["files"].append(str(out / f"{n}.stl"))
        written["timings_s"]["stl"] = time.perf_counter() - t0
    if "dxf" in formats:
        t0 = time.perf_counter()
        written["files"].append(str(write_dxf(parts, out / "outlines.dxf", cs_as=cs_as)))
        written["timings_s"]["dxf"] = time.perf_counter() - t0
    if "svg" in formats:
        t0 = time.perf_counter()
        written["files"] += [str(p) for p in write_svg(parts, out / "drawing.svg")]
        written["files"] += [str(p) for p in write_assembly_picture(parts, out / "assembly.png", psi_deg)]
        written["files"] += [str(p) for p in write_render(parts, out / "render.png", psi_deg)]
        written["timings_s"]["svg"] = time.perf_counter() - t0
    save_design(parts.design, out / "design.toml")
    save_design(parts.design, out / "design.json")
    from ..geometry.profile import flex_tooth

    s, xy, _ = flex_tooth(parts.design).sample(400)
    write_csv(out / "fs_flank.csv", ["s_mm", "x_mm", "y_mm"], [s, xy[:, 0], xy[:, 1]], ["S1 frame"])
    from ..meshing.conjugate import solve

    cs = solve(parts.design)
    write_csv(out / "cs_flank.csv", ["x_mm", "y_mm", "branch"], [cs.flank[:, 0], cs.flank[:, 1], cs.flank_branch],
              ["S2 frame, right flank of tooth space 0 ordered by radius; branch 0 = corner trajectory",
               f"B-spline fit max deviation {parts.cs_fit_max_dev_mm * 1e3:.4f} um"])  # fmt: skip
    written["files"] += [str(out / "design.toml"), str(out / "design.json"), str(out / "fs_flank.csv"),
                         str(out / "cs_flank.csv")]  # fmt: skip
    return written
