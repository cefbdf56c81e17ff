"""Kernel writers of the CAD outputs: STEP per part and the assembly (OCP, no cadquery), binary
STL (manifold3d prisms of the sampled outlines; the kernel's mesher for the cup), and the DXF
outlines for wire-EDM (DCA as true ARC and LINE entities, CS flanks as SPLINE or a fine polyline).

Every file is written to a temporary name and moved into place: complete or absent.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .._io import write_atomic
from ..errors import CadBuildError, ParameterError
from ..geometry.frames import arc_angles, polar_point, rotate_cw
from ..geometry.profile import Arc
from ..params import real_number
from . import occ
from .parts import PART_COLOURS, Parts

__all__ = ["write_step", "write_stl", "write_prism_stl", "write_part_stl", "write_dxf", "write_assembly_step",
           "CHORD_MM_RANGE"]  # fmt: skip

CHORD_MM_RANGE = (1e-5, 1.0)
"""Chord tolerances accepted by the mesh and drawing writers, mm (0.01 µm to 1 mm)."""


def _chord(chord_mm: float, where: str = "chord_mm") -> float:
    return real_number(chord_mm, where, *CHORD_MM_RANGE)


def _shape(shape):
    return getattr(shape, "wrapped", shape)  # a cadquery/build123d object or an OCP shape


def write_step(shape, path: str | Path) -> Path:
    """One part (an OCP shape, or a cadquery/build123d object) to STEP AP214, mm."""
    return write_atomic(path, lambda tmp: occ.write_step_shape(_shape(shape), tmp))


def write_assembly_step(parts: Parts, path: str | Path, psi_deg: float = 0.0) -> Path:
    """The assembly at WG angle ψ (deg) to STEP: the CS and WG shapes of ``parts`` themselves, the
    flexspline deformed at ψ (built once per ψ), named and coloured."""
    if not isinstance(parts, Parts) and hasattr(parts, "export"):  # a cadquery Assembly (the old call)
        assembly = parts
        return write_atomic(path, lambda tmp: assembly.export(str(tmp), exportType="STEP"))
    if not isinstance(parts, Parts):
        raise ParameterError("parts", parts, "the Parts of swgcad.build (or a cadquery Assembly)")
    psi_deg = real_number(psi_deg, "psi_deg", -360.0, 360.0)
    leaves = [("circular_spline", parts.shapes["circular_spline"], PART_COLOURS["circular_spline"]),
              ("flexspline", parts.deformed_shape(psi_deg), PART_COLOURS["flexspline"]),
              ("wave_generator", parts.wg_shape_at(psi_deg), PART_COLOURS["wave_generator"])]  # fmt: skip
    return write_atomic(path, lambda tmp: occ.write_step_assembly(parts.design.name, leaves, tmp))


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
    xs = mf.CrossSection([lp * 1000.0 for lp in loops], mf.FillRule.EvenOdd)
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


def write_dxf(parts: Parts, path: str | Path, cs_as: str = "spline", polyline_tol_mm: float = 1e-4) -> Path:
    """2-D outlines of FS and CS (one closed outline per ring, plus the bores and bolt holes).

    FS: ARC and LINE entities (the DCA is exactly arcs and lines).  CS flanks: SPLINE (the
    fitted B-spline, its poles turned pitch by pitch) or, with ``cs_as="polyline"``, polylines
    with chord error below ``polyline_tol_mm``.
    """
    import ezdxf

    if cs_as not in ("spline", "polyline"):
        raise ParameterError("cs_as", cs_as, "'spline' or 'polyline'")
    polyline_tol_mm = _chord(polyline_tol_mm, "polyline_tol_mm")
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
    if cs_as == "spline":
        degree, knots, poles = parts.cs_ring.flank_bspline()
        flank = poles
    else:
        flank = occ.sample_curve(parts.cs_ring.flank, polyline_tol_mm)
    for kind, item in parts.cs_ring.entities():
        if kind == "arc":
            _dxf_arc(msp, item, "CS")
        elif kind == "line":
            msp.add_line(item.start, item.end, dxfattribs={"layer": "CS"})
        else:
            mirrored, angle = item
            pts = rotate_cw(flank * np.array([-1.0, 1.0]) if mirrored else flank, angle)
            if cs_as == "spline":
                msp.add_open_spline(
                    [(x, y, 0.0) for x, y in pts], degree=degree, knots=knots, dxfattribs={"layer": "CS"}
                )
            else:
                msp.add_lwpolyline([(float(x), float(y)) for x, y in pts], dxfattribs={"layer": "CS"})
    msp.add_circle((0, 0), parts.report["cs_outer_diameter_mm"] / 2, dxfattribs={"layer": "CS"})
    if parts.report.get("cs_bolt_holes"):
        n_b, d_b, pcd = parts.report["cs_bolt_holes"]
        for i in range(n_b):
            c = polar_point(pcd / 2, 2 * math.pi * (i + 0.5) / n_b)
            msp.add_circle((float(c[0]), float(c[1])), d_b / 2, dxfattribs={"layer": "CS"})
    return write_atomic(path, lambda tmp: doc.saveas(str(tmp)))
