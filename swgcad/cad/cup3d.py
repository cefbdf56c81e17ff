"""The longitudinally modified flexspline ring as a 3-D solid: the exact section outlines (arcs and
lines of each section's modified tooth) at ``n_loft`` planes over the face, joined by ruled
surfaces (OCC ``BRepOffsetAPI_ThruSections``), less the bore.  The solid is exact at the loft
sections; between them the ruled surface departs from the exact profile of that plane, and
:func:`loft_deviation` measures by how much (a plane section of the solid against the exact
outline there)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.outlines import FsOutline
from ..analysis.sections import Modification, section_designs
from ..errors import CadBuildError, ParameterError
from ..geometry.cup import Coning
from ..geometry.outline import fs_ring_segments
from ..geometry.profile import flex_tooth
from ..params import Design
from . import occ

__all__ = ["coned_fs_solid", "loft_deviation", "loft_positions", "write_coned_fs"]


def _wire_at(design: Design, z: float):
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Trsf, gp_Vec
    from OCP.TopoDS import TopoDS

    from .parts import _segments_wire

    w = _segments_wire(fs_ring_segments(design), "coned flexspline section")
    tr = gp_Trsf()
    tr.SetTranslation(gp_Vec(0.0, 0.0, float(z)))
    return TopoDS.Wire_s(BRepBuilderAPI_Transform(w, tr, True).Shape())


def loft_positions(con: Coning, modification: Modification | None, n_loft: int | None) -> np.ndarray:
    """The loft planes, z mm: ``n_loft`` evenly over the face, or (None) the rows of a tabulated
    modification, where the modification is exact, else 5."""
    cg = con.cup
    if n_loft is None:
        if modification is not None and modification.table:
            return np.array([cg.z_wg + ze * cg.face_width for ze, _ in modification.table])
        n_loft = 5
    if isinstance(n_loft, bool) or not isinstance(n_loft, int) or not 2 <= n_loft <= 41:
        raise ParameterError("n_loft", n_loft, "a whole number of loft sections in [2, 41], or None")
    return np.linspace(cg.z_rear, cg.z_open, n_loft)


def coned_fs_solid(design: Design, con: Coning, modification: Modification | None, n_loft: int | None = None):
    """The modified FS ring (z from 0 at the rear of the face to b at the open end) lofted at
    :func:`loft_positions`: returns (shape, the loft sections' z in the cup's frame)."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepOffsetAPI import BRepOffsetAPI_ThruSections
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    cg = con.cup
    z = loft_positions(con, modification, n_loft)
    if z[0] > cg.z_rear + 1e-9 or z[-1] < cg.z_open - 1e-9:
        raise ParameterError("modification.table", "rows inside the face", "rows from the rear to the open end")
    designs = section_designs(design, con, z, modification)
    counts = {len(fs_ring_segments(d)) for d in designs}
    if len(counts) != 1:
        raise CadBuildError("coned flexspline: the sections' outlines differ in topology; use fewer loft sections")
    loft = BRepOffsetAPI_ThruSections(True, True, 1e-6)
    for d, zk in zip(designs, z):
        loft.AddWire(_wire_at(d, zk - cg.z_rear))
    loft.CheckCompatibility(False)
    try:
        loft.Build()
        body = loft.Shape()
        bore = design.r_m - design.gear.rim_mm / 2
        cyl = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, -1.0), gp_Dir(0, 0, 1)), bore, cg.face_width + 2.0).Shape()
        cut = BRepAlgoAPI_Cut(body, cyl)
        cut.Build()
        shape = cut.Shape()
    except Exception as err:  # OCC's Standard_Failure subclasses
        raise CadBuildError(
            f"coned flexspline: the kernel failed ({type(err).__name__}); try fewer loft sections"
        ) from err
    occ.check_valid(shape, "coned flexspline")
    return shape, z


def loft_deviation(design: Design, con: Coning, modification: Modification | None, shape, z_loft, n_each: int = 12):
    """Largest distance (mm) between the solid's plane section and the exact modified outline
    there, on tooth 0, at each plane midway between loft sections and at the loft sections."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Section
    from OCP.BRepBndLib import BRepBndLib
    from OCP.gp import gp_Dir, gp_Pln, gp_Pnt
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopoDS import TopoDS, TopoDS_Compound

    cg = con.cup
    mids = 0.5 * (z_loft[1:] + z_loft[:-1])
    planes = np.r_[z_loft, mids]
    # the faces of tooth 0 (on +Y) only: sectioning the whole ring is needlessly slow
    w = 2 * math.pi * design.r_m / design.gear.z_flex
    y_lo = design.r_m - design.gear.rim_mm / 2 + 1e-3
    comp = TopoDS_Compound()
    bb = BRep_Builder()
    bb.MakeCompound(comp)
    fx = TopExp_Explorer(shape, TopAbs_FACE)
    while fx.More():
        f = fx.Current()
        fx.Next()
        box = Bnd_Box()
        BRepBndLib.Add_s(f, box)
        x0, y0, _, x1, y1, _ = box.Get()
        if x1 > -w and x0 < w and y0 > y_lo and y1 > 0:
            bb.Add(comp, f)
    out = []
    for zc, d in zip(planes, section_designs(design, con, planes, modification)):
        sec = BRepAlgoAPI_Section(comp, gp_Pln(gp_Pnt(0, 0, float(zc - cg.z_rear)), gp_Dir(0, 0, 1)))
        sec.Build()
        tooth = flex_tooth(d)
        outline = FsOutline(tooth)
        pts = []
        ex = TopExp_Explorer(sec.Shape(), TopAbs_EDGE)
        half = math.pi / tooth.z
        while ex.More():
            e = TopoDS.Edge_s(ex.Current())
            ex.Next()
            c = BRepAdaptor_Curve(e)
            u = np.linspace(c.FirstParameter(), c.LastParameter(), n_each)
            p0 = c.Value(float(u[0]))
            if abs(math.atan2(p0.X(), p0.Y())) > 1.5 * half or BRep_Tool.Degenerated_s(e):
                continue
            for uk in u:
                p = c.Value(float(uk))
                pts.append((p.X(), p.Y()))
        if not pts:
            raise CadBuildError(f"coned flexspline: no section edges at z = {zc:.3f} mm")
        P = np.array(pts)
        r = np.hypot(P[:, 0], P[:, 1])
        P = P[r > tooth.r_m - design.gear.rim_mm / 2 + 1e-6]  # the outline, not the bore
        q = np.column_stack([np.abs(P[:, 0]), P[:, 1] - tooth.r_m])  # S1 of tooth 0 (on +Y), mirrored right
        keep = np.abs(np.arctan2(P[:, 0], P[:, 1])) <= half
        dist, _ = outline.distance(q[keep])
        out.append(float(np.max(dist)))
    n = len(z_loft)
    return {"at_loft_sections_mm": max(out[:n]), "between_sections_mm": max(out[n:]) if out[n:] else 0.0,
            "planes_mm": [float(v) for v in planes]}  # fmt: skip


DEVIATION_LIMIT_MM = 5e-4
"""SPEC.md §9's accuracy of a part's surface: a loft that departs further between its sections is
reported as short of it (``within_limit`` false) and the command line says so."""


def write_coned_fs(design: Design, con: Coning, modification: Modification | None, out: Path,
                   formats: tuple[str, ...], n_loft: int | None = None, cs_design: Design | None = None) -> list[Path]:  # fmt: skip
    """``flexspline_coned.step`` / ``.stl`` of the modified FS ring, ``flexspline_coned.json`` with
    the loft's measured deviation, and the CS prism (``circular_spline.step`` / ``.stl``) of
    ``cs_design`` (the design at the CS's design section; default ``design``)."""
    import json

    from .._io import write_atomic, write_text_atomic
    from .export import write_part_stl, write_stl
    from .parts import build

    shape, z = coned_fs_solid(design, con, modification, n_loft)
    dev = loft_deviation(design, con, modification, shape, z)
    dev["limit_mm"] = DEVIATION_LIMIT_MM
    dev["within_limit"] = bool(dev["between_sections_mm"] <= DEVIATION_LIMIT_MM)
    out = Path(out)
    files = []
    if "step" in formats:
        files.append(write_atomic(out / "flexspline_coned.step",
                                  lambda t: occ.write_step_shape(shape, t, name="flexspline_coned")))  # fmt: skip
    if "stl" in formats:
        files.append(write_stl(shape, out / "flexspline_coned.stl", chord_mm=1e-3))
    parts = build(cs_design or design)
    cs_shape = parts.shapes["circular_spline"]
    if "step" in formats:
        files.append(write_atomic(out / "circular_spline.step",
                                  lambda t: occ.write_step_shape(cs_shape, t, name="circular_spline")))  # fmt: skip
    if "stl" in formats:
        write_part_stl(parts, "circular_spline", out / "circular_spline.stl")
        files.append(out / "circular_spline.stl")
    info: dict[str, Any] = {"n_loft": len(z), "loft_z_mm": [float(v) for v in z], "deviation": dev,
                            "modification": (modification or Modification()).as_dict(),
                            "circular_spline": "a prism, designed at the CS design section", **con.settings}  # fmt: skip
    files.append(write_text_atomic(out / "flexspline_coned.json", json.dumps(info, indent=2) + "\n"))
    return files
