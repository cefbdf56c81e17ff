"""The OCC kernel, used directly through OCP (no cadquery on the command path): curves, wires with
shared vertices (built in linear time), planar faces, prisms, the validity check, and the STEP
writers (one part; a named, coloured assembly).

Every kernel failure is translated into a :class:`~swgcad.errors.CadBuildError` naming what failed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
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
           "closed_wire", "reversed_wire", "planar_face", "prism", "check_valid", "write_step_shape", "write_step_assembly",
           "polar_arc_points", "sample_curve", "face_area"]  # fmt: skip


def _quiet() -> None:
    """The library is silent: OCC's messenger prints only failures (the STEP writer talks)."""
    from OCP.Message import Message, Message_Gravity

    for printer in Message.DefaultMessenger_s().Printers():
        printer.SetTraceLevel(Message_Gravity.Message_Fail)


_quiet()
_Z = gp_Dir(0, 0, 1)
_O = gp_Pnt(0, 0, 0)


def pnt(p) -> gp_Pnt:
    return gp_Pnt(float(p[0]), float(p[1]), 0.0)


def segment_curve(seg: Segment):
    """The Geom curve of a line or a three-point arc (exact)."""
    if isinstance(seg, Line):
        return GC_MakeSegment(pnt(seg.start), pnt(seg.end)).Value()
    return GC_MakeArcOfCircle(pnt(seg.start), pnt(seg.mid), pnt(seg.end)).Value()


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


def closed_wire(curves: Sequence[Any], points: NDArray[np.float64], reversed_: Sequence[bool] | None = None,
                what: str = "outline") -> TopoDS_Wire:  # fmt: skip
    """A closed wire of ``curves`` joined at shared vertices: curve i runs from ``points[i]`` to
    ``points[i + 1]`` (the last back to ``points[0]``), or the other way round where
    ``reversed_[i]``.  Linear in the number of edges (no vertex search, unlike MakeWire)."""
    n = len(curves)
    if n == 0 or len(points) != n:
        raise CadBuildError(f"{what}: {n} curves need {n} junction points, got {len(points)}")
    verts = [BRepBuilderAPI_MakeVertex(pnt(p)).Vertex() for p in points]
    bb = BRep_Builder()
    wire = TopoDS_Wire()
    bb.MakeWire(wire)
    for i, c in enumerate(curves):
        v0, v1 = verts[i], verts[(i + 1) % n]
        rev = bool(reversed_[i]) if reversed_ is not None else False
        mk = BRepBuilderAPI_MakeEdge(c, v1, v0) if rev else BRepBuilderAPI_MakeEdge(c, v0, v1)
        if not mk.IsDone():
            gap = float(np.hypot(*(np.asarray(points[(i + 1) % n]) - np.asarray(points[i]))))
            raise CadBuildError(f"{what}: edge {i} does not meet its end points (error {int(mk.Error())}, "
                                f"chord {gap:.3g} mm); check the outline for gaps")  # fmt: skip
        e = mk.Edge()
        bb.Add(wire, TopoDS.Edge_s(e.Reversed()) if rev else e)
    wire.Closed(True)
    return wire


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


def _step_settings() -> None:
    """STEP AP214 in mm, without the optional 2-D parameter curves of the faces' edges (readers
    compute them; the files are 2.7 × smaller and 20 % faster to write)."""
    from OCP.Interface import Interface_Static

    ok = (Interface_Static.SetCVal_s("write.step.unit", "MM") and Interface_Static.SetCVal_s("write.step.schema", "AP214IS")
          and Interface_Static.SetIVal_s("write.surfacecurve.mode", 0))  # fmt: skip
    if not ok:
        raise CadBuildError("STEP writer: the kernel refused the unit/schema settings")


def write_step_shape(shape, path: Path) -> None:
    """One shape to a STEP AP214 file (mm)."""
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_StepModelType, STEPControl_Writer

    w = STEPControl_Writer()  # (loads the STEP controller the settings belong to)
    _step_settings()
    if w.Transfer(shape, STEPControl_StepModelType.STEPControl_AsIs) != IFSelect_ReturnStatus.IFSelect_RetDone:
        raise CadBuildError(f"STEP transfer of {path.name} failed")
    if w.Write(str(path)) != IFSelect_ReturnStatus.IFSelect_RetDone or path.stat().st_size == 0:
        raise CadBuildError(f"STEP write of {path.name} failed")


def write_step_assembly(name: str, parts: Sequence[tuple[str, Any, tuple[float, float, float]]], path: Path) -> None:
    """A STEP assembly ``name`` of (part name, shape, RGB colour) leaves, names and colours kept."""
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.Quantity import Quantity_Color, Quantity_TypeOfColor
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_StepModelType
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopLoc import TopLoc_Location
    from OCP.XCAFApp import XCAFApp_Application
    from OCP.XCAFDoc import XCAFDoc_ColorType, XCAFDoc_DocumentTool

    app = XCAFApp_Application.GetApplication_s()
    doc = TDocStd_Document(TCollection_ExtendedString("XmlXCAF"))
    app.InitDocument(doc)
    tool = XCAFDoc_DocumentTool.ShapeTool_s(doc.Main())
    tool.SetAutoNaming_s(False)
    ctool = XCAFDoc_DocumentTool.ColorTool_s(doc.Main())
    top = tool.NewShape()
    TDataStd_Name.Set_s(top, TCollection_ExtendedString(name))
    for part, shape, rgb in parts:
        lab = tool.NewShape()
        tool.SetShape(lab, shape)
        TDataStd_Name.Set_s(lab, TCollection_ExtendedString(part))
        ctool.SetColor(
            lab, Quantity_Color(*rgb, Quantity_TypeOfColor.Quantity_TOC_RGB), XCAFDoc_ColorType.XCAFDoc_ColorSurf
        )
        comp = tool.AddComponent(top, lab, TopLoc_Location())
        TDataStd_Name.Set_s(comp, TCollection_ExtendedString(part))
    tool.UpdateAssemblies()
    w = STEPCAFControl_Writer()
    _step_settings()
    w.SetColorMode(True)
    w.SetNameMode(True)
    if not w.Transfer(doc, STEPControl_StepModelType.STEPControl_AsIs):
        raise CadBuildError(f"STEP transfer of the assembly {path.name} failed")
    if w.Write(str(path)) != IFSelect_ReturnStatus.IFSelect_RetDone or path.stat().st_size == 0:
        raise CadBuildError(f"STEP write of the assembly {path.name} failed")


def polar_arc_points(r: float, a0: float, a1: float) -> tuple[tuple[float, float], ...]:
    """Start, mid and end of the arc of radius r about the origin between polar angles Θ0, Θ1
    (clockwise from +Y, SPEC §2)."""
    am = 0.5 * (a0 + a1)
    p0, pm, p1 = ((r * math.sin(a), r * math.cos(a)) for a in (a0, am, a1))
    return p0, pm, p1


def sample_curve(curve, chord_mm: float) -> NDArray[np.float64]:
    """Points (N, 2) along a Geom curve from its first to its last parameter, chord deflection
    ≤ ``chord_mm`` (OCC's quasi-uniform deflection sampler), both ends included."""
    from OCP.GCPnts import GCPnts_QuasiUniformDeflection
    from OCP.GeomAdaptor import GeomAdaptor_Curve

    s = GCPnts_QuasiUniformDeflection(GeomAdaptor_Curve(curve), float(chord_mm))
    if not s.IsDone():
        raise CadBuildError("a curve could not be sampled; try a coarser chord tolerance")
    return np.array([(s.Value(i).X(), s.Value(i).Y()) for i in range(1, s.NbPoints() + 1)])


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
