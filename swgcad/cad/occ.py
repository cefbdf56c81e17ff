"""The OCC kernel, used directly through OCP (no cadquery on the command path): curves, wires with
shared vertices (built in linear time), planar faces, prisms, the validity check, and the STEP
writers (one part; a named, coloured assembly).

Every kernel failure is translated into a :class:`~swgcad.errors.CadBuildError` naming what failed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from OCP.BRep import BRep_Builder
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeVertex
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
from OCP.GC import GC_MakeArcOfCircle, GC_MakeSegment
from OCP.Geom import Geom_BSplineCurve, Geom_Circle
from OCP.GeomAbs import GeomAbs_C2
from OCP.GeomAPI import GeomAPI_Interpolate, GeomAPI_PointsToBSpline
from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pln, gp_Pnt, gp_Trsf, gp_Vec
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_HArray1OfPnt
from OCP.TopoDS import TopoDS, TopoDS_Wire

from ..errors import CadBuildError
from ..geometry.profile import Line, Segment

__all__ = ["pnt", "segment_curve", "circle_curve", "approx_bspline", "periodic_spline", "rotated", "mirrored_x",
           "Loop", "loop", "closed_wire", "reversed_wire", "planar_face", "prism", "check_valid", "write_step_shape", "write_step_assembly",
           "sample_curve", "face_area", "green_term"]  # fmt: skip


class _StepSession:
    """Around one STEP write: OCC's messenger prints only failures (the writer talks on stdout)
    and the writer's statics are ours; both are put back afterwards, so an application that
    embeds swgcad keeps its own OCC settings."""

    _STATICS = (("write.step.unit", "MM"), ("write.step.schema", "AP214IS"), ("write.surfacecurve.mode", 0))

    def __enter__(self):
        from OCP.Interface import Interface_Static
        from OCP.Message import Message, Message_Gravity

        self._printers = [(pr, pr.GetTraceLevel()) for pr in Message.DefaultMessenger_s().Printers()]
        for pr, _ in self._printers:
            pr.SetTraceLevel(Message_Gravity.Message_Fail)
        self._old = []
        for key, val in self._STATICS:
            if isinstance(val, int):
                self._old.append((key, Interface_Static.IVal_s(key)))
                ok = Interface_Static.SetIVal_s(key, val)
            else:
                self._old.append((key, Interface_Static.CVal_s(key)))
                ok = Interface_Static.SetCVal_s(key, val)
            if not ok:
                self.__exit__(None, None, None)
                raise CadBuildError(f"STEP writer: the kernel refused the setting {key} = {val}")
        return self

    def __exit__(self, *exc) -> None:
        from OCP.Interface import Interface_Static

        for key, val in getattr(self, "_old", []):
            if isinstance(val, int):
                Interface_Static.SetIVal_s(key, val)
            elif val:
                Interface_Static.SetCVal_s(key, val)
        for pr, level in self._printers:
            pr.SetTraceLevel(level)


_Z = gp_Dir(0, 0, 1)
_O = gp_Pnt(0, 0, 0)


def pnt(p) -> gp_Pnt:
    return gp_Pnt(float(p[0]), float(p[1]), 0.0)


def segment_curve(seg: Segment):
    """The Geom curve of a line or a three-point arc (exact)."""
    mk = (GC_MakeSegment(pnt(seg.start), pnt(seg.end)) if isinstance(seg, Line)
          else GC_MakeArcOfCircle(pnt(seg.start), pnt(seg.mid), pnt(seg.end)))  # fmt: skip
    if not mk.IsDone():
        raise CadBuildError(f"{seg.label or 'outline'}: the kernel could not make a {type(seg).__name__.lower()} "
                            f"from {seg.start} to {seg.end} (degenerate); check the tooth dimensions")  # fmt: skip
    return mk.Value()


def circle_curve(r: float, center=(0.0, 0.0)):
    return Geom_Circle(gp_Ax2(pnt(center), _Z), float(r))


def _array(points: NDArray[np.float64], h: bool = False):
    arr = (TColgp_HArray1OfPnt if h else TColgp_Array1OfPnt)(1, len(points))
    for i, (x, y) in enumerate(points, start=1):
        arr.SetValue(i, gp_Pnt(float(x), float(y), 0.0))
    return arr


def approx_bspline(points: NDArray[np.float64], tol: float, min_deg: int = 3, max_deg: int = 8) -> Geom_BSplineCurve:
    """A C2 B-spline within ``tol`` (mm) of ``points`` (N, 2), through the first and last point."""
    try:
        return GeomAPI_PointsToBSpline(_array(points), min_deg, max_deg, GeomAbs_C2, tol).Curve()
    except Exception as err:  # OCC raises Standard_Failure subclasses
        raise CadBuildError(f"B-spline fit of {len(points)} points failed ({err}); try more profile points") from err


def interpolate_bspline(points: NDArray[np.float64], t_start, t_end) -> Geom_BSplineCurve:
    """The cubic B-spline through ``points`` (N, 2) with the unit tangents ``t_start`` and
    ``t_end`` at its ends (exact G1 to the neighbours those tangents come from)."""
    try:
        it = GeomAPI_Interpolate(_array(points, h=True), False, 1e-9)
        it.Load(gp_Vec(float(t_start[0]), float(t_start[1]), 0.0), gp_Vec(float(t_end[0]), float(t_end[1]), 0.0), True)
        it.Perform()
        return it.Curve()
    except Exception as err:
        raise CadBuildError(f"interpolating spline through {len(points)} points failed ({err})") from err


def periodic_spline(points: NDArray[np.float64]) -> Geom_BSplineCurve:
    """A periodic interpolating B-spline through ``points`` (N, 2), not repeating the first."""
    try:
        it = GeomAPI_Interpolate(_array(points, h=True), True, 1e-6)
        it.Perform()
        return it.Curve()
    except Exception as err:
        raise CadBuildError(f"periodic spline through {len(points)} points failed ({err})") from err


def rotated(curve, angle_cw: float):
    """A copy of a Geom curve turned ``angle_cw`` (rad) clockwise about the gear axis (SPEC §2)."""
    t = gp_Trsf()
    t.SetRotation(gp_Ax1(_O, _Z), -angle_cw)
    return curve.Transformed(t)


def mirrored_x(curve):
    """A copy of a Geom curve mirrored in the YZ plane (x → −x)."""
    t = gp_Trsf()
    t.SetMirror(gp_Ax2(_O, gp_Dir(1, 0, 0)))
    return curve.Transformed(t)


@dataclass(frozen=True)
class Loop:
    """A closed loop of edges: ``edges[i]`` (oriented as used) runs from ``verts[i]`` to
    ``verts[i + 1]`` (the last back to ``verts[0]``); ``points`` (N, 2) are the vertices' x, y."""

    edges: tuple[Any, ...]
    verts: tuple[Any, ...]
    points: NDArray[np.float64]

    def wire(self) -> TopoDS_Wire:
        return _wire(self.edges)

    def reversed(self) -> Loop:
        """The loop run the other way round (same edges, reversed)."""
        n = len(self.edges)
        edges = tuple(TopoDS.Edge_s(e.Reversed()) for e in self.edges[::-1])
        order = [(n - j) % n for j in range(n)]  # reversed edge j starts where edge n-1-j ended
        return Loop(edges, tuple(self.verts[i] for i in order), self.points[order])


def _wire(edges: Sequence[Any]) -> TopoDS_Wire:
    bb = BRep_Builder()
    w = TopoDS_Wire()
    bb.MakeWire(w)
    for e in edges:
        bb.Add(w, e)
    w.Closed(True)
    return w


def loop(curves: Sequence[Any], points: NDArray[np.float64], reversed_: Sequence[bool] | None = None,
         what: str = "outline") -> Loop:  # fmt: skip
    """The closed loop of ``curves`` joined at shared vertices: curve i runs from ``points[i]`` to
    ``points[i + 1]`` (the last back to ``points[0]``), or the other way round where
    ``reversed_[i]``.  Linear in the number of edges (no vertex search, unlike MakeWire)."""
    n = len(curves)
    pts = np.asarray(points, dtype=float)
    if n == 0 or len(pts) != n:
        raise CadBuildError(f"{what}: {n} curves need {n} junction points, got {len(pts)}")
    verts = [BRepBuilderAPI_MakeVertex(pnt(p)).Vertex() for p in pts]
    edges = []
    for i, c in enumerate(curves):
        v0, v1 = verts[i], verts[(i + 1) % n]
        rev = bool(reversed_[i]) if reversed_ is not None else False
        mk = BRepBuilderAPI_MakeEdge(c, v1, v0) if rev else BRepBuilderAPI_MakeEdge(c, v0, v1)
        if not mk.IsDone():
            gap = float(np.hypot(*(pts[(i + 1) % n] - pts[i])))
            raise CadBuildError(f"{what}: edge {i} does not meet its end points (error {int(mk.Error())}, "
                                f"chord {gap:.3g} mm); check the outline for gaps")  # fmt: skip
        e = mk.Edge()
        edges.append(TopoDS.Edge_s(e.Reversed()) if rev else e)
    return Loop(tuple(edges), tuple(verts), pts)


def closed_wire(curves: Sequence[Any], points: NDArray[np.float64], reversed_: Sequence[bool] | None = None,
                what: str = "outline") -> TopoDS_Wire:  # fmt: skip
    """A closed wire of ``curves`` joined at shared vertices: curve i runs from ``points[i]`` to
    ``points[i + 1]`` (the last back to ``points[0]``), or the other way round where
    ``reversed_[i]``.  Linear in the number of edges (no vertex search, unlike MakeWire)."""
    return loop(curves, points, reversed_, what).wire()


def reversed_wire(wire: TopoDS_Wire) -> TopoDS_Wire:
    """The wire run the other way round (a TopoDS_Wire, not a bare shape)."""
    return TopoDS.Wire_s(wire.Reversed())


def planar_face(outer: TopoDS_Wire, holes: Sequence[TopoDS_Wire], what: str):
    """The face z = 0 bounded by ``outer`` (counter-clockwise seen from +Z) with ``holes``
    (clockwise): the caller orients the loops, the face normal is +Z."""
    mk = BRepBuilderAPI_MakeFace(gp_Pln(_O, _Z), outer, True)
    if not mk.IsDone():
        raise CadBuildError(f"{what}: the kernel could not make a face of the outline (error {int(mk.Error())})")
    for h in holes:
        mk.Add(h)
    return mk.Face()


def prism(face, height: float):
    return BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, float(height))).Shape()


def check_valid(shape, what: str) -> None:
    """OCC's full BRepCheck of ``shape`` (topology and geometry); a failure names the part."""
    if not BRepCheck_Analyzer(shape, True, False).IsValid():  # no thread pool: the STEP writer may fork
        raise CadBuildError(f"{what}: the kernel built an invalid solid; try a coarser sampling or other dimensions")


def write_step_shape(shape, path: Path, name: str | None = None, rgb: tuple[float, float, float] | None = None) -> None:
    """One shape to a STEP AP214 file (mm) whose one product is called ``name`` (default: the
    file's stem), coloured ``rgb`` if given.  Written through XCAF, as the assembly is: the plain
    STEP writer names every product "Open CASCADE STEP translator 7.9 1"."""
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name

    doc, tool, ctool = _xcaf_document()
    lab = tool.AddShape(shape, False)
    TDataStd_Name.Set_s(lab, TCollection_ExtendedString(path.stem if name is None else name))
    if rgb is not None:
        _set_colour(ctool, lab, rgb)
    _write_xcaf(doc, path, path.name)


def _xcaf_document():
    """A fresh XCAF document and its shape and colour tools (no automatic names)."""
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDocStd import TDocStd_Document
    from OCP.XCAFApp import XCAFApp_Application
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    app = XCAFApp_Application.GetApplication_s()
    doc = TDocStd_Document(TCollection_ExtendedString("XmlXCAF"))
    app.InitDocument(doc)
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    tool.SetAutoNaming_s(False)
    return doc, tool, XCAFDoc_DocumentTool.ColorTool_s(doc.Main())


def _set_colour(ctool, lab, rgb) -> None:
    from OCP.Quantity import Quantity_Color, Quantity_TypeOfColor
    from OCP.XCAFDoc import XCAFDoc_ColorType

    ctool.SetColor(
        lab, Quantity_Color(*rgb, Quantity_TypeOfColor.Quantity_TOC_RGB), XCAFDoc_ColorType.XCAFDoc_ColorSurf
    )


def _write_xcaf(doc, path: Path, what: str) -> None:
    """An XCAF document to STEP AP214 (mm) with its names and colours."""
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_StepModelType

    w = STEPCAFControl_Writer()
    w.SetColorMode(True)
    w.SetNameMode(True)
    with _StepSession():
        try:
            ok = w.Transfer(doc, STEPControl_StepModelType.STEPControl_AsIs)
        except Exception as err:  # OCC's Standard_Failure
            raise CadBuildError(f"STEP transfer of {what} failed ({err})") from err
        if not ok:
            raise CadBuildError(f"STEP transfer of {what} failed")
        if w.Write(str(path)) != IFSelect_ReturnStatus.IFSelect_RetDone or path.stat().st_size == 0:
            raise CadBuildError(f"STEP write of {what} failed")


def write_step_assembly(name: str, parts: Sequence[tuple[str, Any, tuple[float, float, float]]], path: Path) -> None:
    """A STEP assembly ``name`` of (part name, shape, RGB colour) leaves, names and colours kept."""
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TopLoc import TopLoc_Location

    doc, tool, ctool = _xcaf_document()
    top = tool.NewShape()
    TDataStd_Name.Set_s(top, TCollection_ExtendedString(name))
    for part, shape, rgb in parts:
        lab = tool.NewShape()
        tool.SetShape(lab, shape)
        TDataStd_Name.Set_s(lab, TCollection_ExtendedString(part))
        _set_colour(ctool, lab, rgb)
        comp = tool.AddComponent(top, lab, TopLoc_Location())
        TDataStd_Name.Set_s(comp, TCollection_ExtendedString(part))
    tool.UpdateAssemblies()
    _write_xcaf(doc, path, f"the assembly {path.name}")


def sample_curve(curve, chord_mm: float) -> NDArray[np.float64]:
    """Points (N, 2) along a Geom curve from its first to its last parameter, both ends included,
    each chord within ``chord_mm`` of the curve: OCC's quasi-uniform deflection sampler, then every
    chord whose mid-parameter point lies further than ``chord_mm`` from it is halved (the sampler
    alone can leave a chord off by more where the curvature changes fast)."""
    from OCP.GCPnts import GCPnts_QuasiUniformDeflection
    from OCP.GeomAdaptor import GeomAdaptor_Curve

    s = GCPnts_QuasiUniformDeflection(GeomAdaptor_Curve(curve), float(chord_mm))
    if not s.IsDone():
        raise CadBuildError("a curve could not be sampled; try a coarser chord tolerance")
    us = [s.Parameter(i) for i in range(1, s.NbPoints() + 1)]

    def xy(u: float) -> tuple[float, float]:
        p = curve.Value(u)
        return p.X(), p.Y()

    pts = [xy(u) for u in us]
    out_u, out_p = [us[0]], [pts[0]]
    stack = list(zip(us[1:], pts[1:]))[::-1]
    while stack:
        u1, p1 = stack[-1]
        u0, p0 = out_u[-1], out_p[-1]
        um = 0.5 * (u0 + u1)
        pm = xy(um)
        dx, dy = p1[0] - p0[0], p1[1] - p0[1]
        n = math.hypot(dx, dy)
        dev = abs(dx * (pm[1] - p0[1]) - dy * (pm[0] - p0[0])) / n if n > 0 else math.dist(pm, p0)
        if dev > chord_mm and u1 - u0 > 1e-12 * max(1.0, abs(u1)):
            stack.append((um, pm))  # halve this chord, then look at both halves
        else:
            out_u.append(u1)
            out_p.append(p1)
            stack.pop()
    return np.asarray(out_p, dtype=float)


def face_area(face) -> float:
    """Area (mm²) of a planar face, integrated to 1e-10 (exact for arcs, lines and B-splines)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    g = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, g, 1e-10, False)
    return float(g.Mass())


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(8)


def green_term(curve, reverse: bool = False) -> float:
    """½∫(x dy − y dx) along a Geom curve over its parameter range (the signed-area term of
    Green's theorem), by 8-point Gauss–Legendre per knot span of a B-spline (exact for a
    non-rational spline of degree ≤ 8) or per eighth of the range of any other curve."""
    from OCP.gp import gp_Pnt, gp_Vec

    u0, u1 = curve.FirstParameter(), curve.LastParameter()
    if isinstance(curve, Geom_BSplineCurve):
        knots = [curve.Knot(i) for i in range(1, curve.NbKnots() + 1)]
        brk = [u0] + [k for k in knots if u0 < k < u1] + [u1]
    else:
        brk = list(np.linspace(u0, u1, 9))
    p, v = gp_Pnt(), gp_Vec()
    total = 0.0
    for a, b in zip(brk[:-1], brk[1:]):
        h = 0.5 * (b - a)
        for x, w in zip(_GAUSS_X, _GAUSS_W):
            curve.D1(a + h * (x + 1.0), p, v)
            total += w * h * (p.X() * v.Y() - p.Y() * v.X())
    return -0.5 * total if reverse else 0.5 * total
