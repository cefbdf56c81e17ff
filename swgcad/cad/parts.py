"""Solids of the drive (issue 6): the flexspline as manufactured (exact DCA arcs and lines), the
circular spline (per-flank B-splines fitted to the conjugate points, deviation measured), the
wave-generator cam, and an assembly with the flexspline deformed at a WG angle.

Kernel code lives here only.  Every solid is checked with ``isValid()``; a kernel failure is a
:class:`~swgcad.errors.CadBuildError` that says what failed and what to try.
"""

from __future__ import annotations

import math
import numbers
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import CadBuildError, ParameterError
from ..geometry.profile import Arc, Line, Segment, flex_tooth, place_on_ring
from ..params import Design, real_number

__all__ = ["Parts", "build", "fs_outline", "outline_area", "CS_FIT_TOL_MM"]

CS_FIT_TOL_MM = 1e-4
"""Tolerance asked of the CS flank B-spline approximation (0.1 µm); the deviation is measured."""


def _cq():
    import cadquery as cq

    return cq


# --------------------------------------------------------------------------- 2-D outlines
def _rot(p, angle: float) -> tuple[float, float]:
    """Rotate a point by ``angle`` clockwise (SPEC §2 convention) about the gear centre."""
    c, s = math.cos(angle), math.sin(angle)
    return (p[0] * c + p[1] * s, -p[0] * s + p[1] * c)


def fs_outline(design: Design) -> list[Segment]:
    """The undeformed flexspline outline: z1 teeth of exact arcs and lines, CCW, in the gear frame."""
    tooth = flex_tooth(design)
    one = tooth.outline()
    out: list[Segment] = []
    for j in range(tooth.z):
        a = -2 * math.pi * j / tooth.z

        def P(p, a=a):
            q = place_on_ring(np.asarray([p]), a, tooth.r_m)[0]
            return (float(q[0]), float(q[1]))

        for seg in one:
            if isinstance(seg, Line):
                out.append(Line(P(seg.start), P(seg.end), seg.label))
            else:
                out.append(Arc(P(seg.center), seg.radius, P(seg.start), P(seg.mid), P(seg.end), seg.label))
    return out


def _arc_term(seg: Arc) -> float:
    """Green's-theorem area term ½∮(x dy − y dx) of an arc: chord term plus circular segment."""
    (x0, y0), (x1, y1) = seg.start, seg.end
    cx, cy = seg.center
    a0 = math.atan2(y0 - cy, x0 - cx)
    am = math.atan2(seg.mid[1] - cy, seg.mid[0] - cx)
    a1 = math.atan2(y1 - cy, x1 - cx)
    d1 = (am - a0) % (2 * math.pi)
    d2 = (a1 - a0) % (2 * math.pi)
    sweep = d2 if d1 <= d2 else d2 - 2 * math.pi  # CCW positive
    return 0.5 * (x0 * y1 - x1 * y0) + 0.5 * seg.radius**2 * (sweep - math.sin(sweep))


def outline_area(segs: list[Segment]) -> float:
    """Exact signed area (mm², CCW positive) enclosed by closed arcs and lines."""
    total = 0.0
    for s in segs:
        if isinstance(s, Line):
            total += 0.5 * (s.start[0] * s.end[1] - s.end[0] * s.start[1])
        else:
            total += _arc_term(s)
    return total


def _edges(segs: list[Segment], z0: float = 0.0):
    cq = _cq()
    V = cq.Vector
    edges = []
    for s in segs:
        if isinstance(s, Line):
            edges.append(cq.Edge.makeLine(V(*s.start, z0), V(*s.end, z0)))
        else:
            edges.append(cq.Edge.makeThreePointArc(V(*s.start, z0), V(*s.mid, z0), V(*s.end, z0)))
    return edges


def _check(solid, what: str):
    if not solid.isValid():
        raise CadBuildError(f"{what}: the kernel built an invalid solid; try a coarser sampling or other dimensions")
    return solid


def _extrude(outer_edges, inner_edges_list, height: float, what: str, keep: dict | None = None):
    if keep is not None:
        keep[what] = (outer_edges, inner_edges_list)
    cq = _cq()
    try:
        outer = cq.Wire.assembleEdges(outer_edges)
        inner = [cq.Wire.assembleEdges(e) for e in inner_edges_list]
        solid = cq.Solid.extrudeLinear(outer, inner, cq.Vector(0, 0, height))
    except Exception as err:  # OCC raises a variety of Standard_Failure subclasses
        raise CadBuildError(
            f"{what}: the kernel failed ({type(err).__name__}: {err}); check the outline for gaps"
        ) from err
    return _check(solid, what)


CUP_DEFAULTS = {"length_factor": 0.8, "wall_factor": 0.8, "diaphragm_factor": 1.5, "boss_factor": 0.3,
                "boss_bore_factor": 0.5, "boss_height_factor": 4.0}  # fmt: skip
"""Cup flexspline proportions: length = 0.8·bore diameter; wall = 0.8·t; diaphragm = 1.5·wall;
boss radius = 0.3·bore radius with a bore of half of it and a height of 4 diaphragms."""


def _cup(design: Design, ring, bore: float, cup: dict[str, float]):
    """Toothed ring on the open end of a thin wall, closed by a diaphragm with a boss."""
    cq = _cq()
    c = {**CUP_DEFAULTS, **cup}
    t = design.gear.rim_mm
    b = design.gear.face_width_mm
    L = c["length_factor"] * 2 * bore
    wall = c["wall_factor"] * t
    td = c["diaphragm_factor"] * wall
    r_boss = c["boss_factor"] * bore
    r_bb = c["boss_bore_factor"] * r_boss
    h_boss = c["boss_height_factor"] * td
    if not (0 < wall <= t and L > b + td and 0 < r_bb < r_boss < bore and h_boss < L - b):
        raise ParameterError("cup", c, "a wall no thicker than the rim, a length above face width + diaphragm, "
                             "and 0 < boss bore < boss < FS bore")  # fmt: skip
    # (r, z) profile of wall + diaphragm + boss, the open end at z = L, revolved about Z
    pts = [(r_bb, 0.0), (bore + wall, 0.0), (bore + wall, L - b + 0.5 * b), (bore, L - b + 0.5 * b), (bore, td),
           (r_boss, td), (r_boss, h_boss), (r_bb, h_boss)]  # fmt: skip
    try:
        body = cq.Workplane("XZ").polyline(pts).close().revolve(360, (0, 0, 0), (0, 1, 0)).val()
        rim = ring.translate(cq.Vector(0, 0, L - b))
        solid = rim.fuse(body).clean()
    except Exception as err:
        raise CadBuildError(
            f"cup flexspline: the kernel failed ({type(err).__name__}); try other cup proportions"
        ) from err
    if len(solid.Solids()) != 1:
        raise CadBuildError("cup flexspline: rim and body did not fuse into one solid; try a thicker wall")
    solid = solid.Solids()[0]
    _check(solid, "cup flexspline")
    return solid, {"cup_length_mm": L, "cup_wall_mm": wall, "cup_diaphragm_mm": td, "cup_boss_diameter_mm": 2 * r_boss,
                   "cup_boss_bore_mm": 2 * r_bb, "cup_boss_height_mm": h_boss}  # fmt: skip


def prism_volume(solid, height: float) -> float:
    """Volume (mm³) of an extruded part: end-face area × height, the area integrated to 1e-10.

    cadquery's ``Volume()`` uses OCC's default integration, which is off by ~4e-4 on the CS
    (B-spline side faces); the planar end faces integrate exactly.
    """
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    for f in solid.Faces():
        if f.BoundingBox().zlen < 1e-3:
            g = GProp_GProps()
            BRepGProp.SurfaceProperties_s(f.wrapped, g, 1e-10, False)
            return g.Mass() * height
    raise CadBuildError("volume: the part has no planar end face; it is not an extrusion")


def _circle_edges(r: float):
    cq = _cq()
    return [cq.Edge.makeCircle(r, cq.Vector(0, 0, 0), cq.Vector(0, 0, 1))]


# --------------------------------------------------------------------------- the parts
@dataclass
class Parts:
    """The solids of one design (cadquery ``Solid`` objects) and what was measured building them.

    fs, cs, wg : flexspline (undeformed), circular spline, wave-generator cam
    cs_fit_max_dev_mm : largest distance of a computed conjugate point from the CS B-spline
    report : dimensions, areas, volumes, timings
    """

    design: Design
    fs: Any
    cs: Any
    wg: Any
    cs_flank_edge: Any
    cs_fit_max_dev_mm: float
    report: dict[str, Any] = field(default_factory=dict)
    profiles: dict[str, tuple[list, list[list]]] = field(default_factory=dict)  # part -> (outer edges, holes)

    def to_build123d(self) -> dict[str, Any]:
        """The same solids as build123d shapes (one OCP under both)."""
        from .interop import to_build123d

        return {"fs": to_build123d(self.fs), "cs": to_build123d(self.cs), "wg": to_build123d(self.wg)}

    def deformed_fs(self, psi_deg: float = 0.0):
        """The flexspline deformed at WG angle ψ (deg): teeth posed by the kinematics, the bore
        following the neutral curve (a cadquery Solid, for pictures and checks)."""
        from .deformed import deformed_fs

        return deformed_fs(self.design, math.radians(psi_deg))

    def wg_at(self, psi_deg: float = 0.0):
        """The wave-generator cam turned to WG angle ψ (deg)."""
        cq = _cq()
        return self.wg.rotate(cq.Vector(0, 0, 0), cq.Vector(0, 0, 1), -psi_deg)

    def assembly(self, psi_deg: float = 0.0):
        """CS, the flexspline deformed at WG angle ψ, and the WG turned to ψ, named and coloured."""
        cq = _cq()
        fsd = self.deformed_fs(psi_deg)
        wg = self.wg_at(psi_deg)
        a = cq.Assembly(name=f"{self.design.name}")
        a.add(self.cs, name="circular_spline", color=cq.Color(0.55, 0.57, 0.60))
        a.add(fsd, name="flexspline", color=cq.Color(0.20, 0.45, 0.80))
        a.add(wg, name="wave_generator", color=cq.Color(0.90, 0.55, 0.15))
        return a


def _cs_defaults(design: Design) -> dict[str, float]:
    g = design.gear
    return {"outer_diameter_mm": 2 * (g.r2 + 0.1 * g.r2 + 3 * g.module_mm)}


def cs_pitch_edges(design: Design, cs, tol: float = CS_FIT_TOL_MM):
    """Edges of one CS pitch (tooth space 0), tooth axis to tooth axis, and the fitted right flank."""
    cq = _cq()
    V = cq.Vector
    half = math.pi / cs.z
    fl = cs.flank
    R = np.hypot(fl[:, 0], fl[:, 1])
    th_tip = float(np.arctan2(fl[0, 0], fl[0, 1]))
    th_top = float(np.arctan2(fl[-1, 0], fl[-1, 1]))
    right = cq.Edge.makeSplineApprox([V(x, y, 0) for x, y in fl], tol=tol, minDeg=3, maxDeg=8)
    left = right.mirror("YZ")
    r_root = max(cs.r_root, float(R[-1]))

    def arc(r, a0, a1):
        am = 0.5 * (a0 + a1)
        return cq.Edge.makeThreePointArc(V(r * math.sin(a0), r * math.cos(a0), 0), V(r * math.sin(am), r * math.cos(am), 0),
                                         V(r * math.sin(a1), r * math.cos(a1), 0))  # fmt: skip

    top_r = V(r_root * math.sin(th_top), r_root * math.cos(th_top), 0)
    top_l = V(-r_root * math.sin(th_top), r_root * math.cos(th_top), 0)
    edges = [arc(float(R[0]), -half, -th_tip), left]
    if r_root - R[-1] > 1e-9:
        edges.append(cq.Edge.makeLine(V(-fl[-1, 0], fl[-1, 1], 0), top_l))
    edges.append(arc(r_root, -th_top, th_top))
    if r_root - R[-1] > 1e-9:
        edges.append(cq.Edge.makeLine(top_r, V(fl[-1, 0], fl[-1, 1], 0)))
    edges += [right, arc(float(R[0]), th_tip, half)]
    return edges, right


def flank_deviation(edge, points: NDArray[np.float64]) -> float:
    """Largest distance (mm) of ``points`` from ``edge`` (exact projection onto the curve)."""
    from OCP.BRep import BRep_Tool
    from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
    from OCP.gp import gp_Pnt

    curve = BRep_Tool.Curve_s(edge.wrapped, 0.0, 1.0)
    worst = 0.0
    for x, y in points:
        proj = GeomAPI_ProjectPointOnCurve(gp_Pnt(float(x), float(y), 0.0), curve)
        if proj.NbPoints() == 0:
            raise CadBuildError("CS flank B-spline: a point does not project onto the fitted curve")
        worst = max(worst, proj.LowerDistance())
    return worst


def _ring_copies(edges, z: int):
    cq = _cq()
    out = []
    for j in range(z):
        # a pitch runs clockwise (Θ from −π/z to π/z); the next one in the loop is a pitch further
        # clockwise: cadquery's rotation is counter-clockwise, hence the minus sign
        ang = -360.0 * j / z
        out += [e.rotate(cq.Vector(0, 0, 0), cq.Vector(0, 0, 1), ang) if j else e for e in edges]
    return out


def _checked_keywords(design: Design, bore_diameter_mm, outer_diameter_mm, bearing_mm, shaft_diameter_mm, bolt_holes,
                      variant, cup, progress) -> tuple[Any, dict[str, float]]:  # fmt: skip
    """Every keyword of :func:`build` checked before the kernel is touched: finite, in range,
    of the right type; a ParameterError names the keyword, the value and what is allowed."""
    if not isinstance(design, Design):
        raise ParameterError("design", design, "a swgcad Design")
    if not isinstance(variant, str) or variant not in ("ring", "cup"):
        raise ParameterError("variant", variant, "'ring' or 'cup'")
    if progress is not None and not callable(progress):
        raise ParameterError("progress", progress, "None or a callable progress(stage: str, fraction: float)")
    r_bore = design.r_m - design.gear.rim_mm / 2  # the rim's inside: every diameter is bounded by the gear
    top = 100.0 * design.gear.r2  # a generous ceiling for the outer diameter
    if bore_diameter_mm is not None:
        real_number(bore_diameter_mm, "bore_diameter_mm", 0.0, 2 * r_bore + 2e-9, lo_open=True)
    if outer_diameter_mm is not None:
        real_number(outer_diameter_mm, "outer_diameter_mm", 0.0, 2 * top, lo_open=True)
    if bearing_mm is not None:
        real_number(bearing_mm, "bearing_mm", 0.0, 0.5 * r_bore, lo_open=True)
    if shaft_diameter_mm is not None:
        real_number(shaft_diameter_mm, "shaft_diameter_mm", 0.0, 2 * r_bore, lo_open=True)
    bolts = None
    if bolt_holes is not None:
        allowed = "(count, diameter mm, pitch-circle diameter mm): a whole count >= 1 and two finite numbers > 0"
        if isinstance(bolt_holes, (str, bytes)) or not isinstance(bolt_holes, (tuple, list)) or len(bolt_holes) != 3:
            raise ParameterError("bolt_holes", bolt_holes, allowed)
        n_b, d_b, pcd = bolt_holes
        if isinstance(n_b, bool) or not isinstance(n_b, numbers.Integral) or not 1 <= n_b <= 1000:
            raise ParameterError("bolt_holes", bolt_holes, allowed + "; the count in [1, 1000]")
        d_b = real_number(d_b, "bolt_holes[1] (diameter_mm)", 0.0, 2 * top, lo_open=True)
        pcd = real_number(pcd, "bolt_holes[2] (pitch-circle diameter_mm)", 0.0, 2 * top, lo_open=True)
        bolts = (int(n_b), d_b, pcd)
    cup_checked: dict[str, float] = {}
    if cup is not None:
        if not isinstance(cup, dict):
            raise ParameterError("cup", cup, "a dict of " + ", ".join(CUP_DEFAULTS))
        for k, v in cup.items():
            if k not in CUP_DEFAULTS:
                raise ParameterError(f"cup.{k}", v, "one of " + ", ".join(CUP_DEFAULTS))
            cup_checked[k] = real_number(v, f"cup.{k}", 0.0, 100.0, lo_open=True)
    return bolts, cup_checked


def build(design: Design, *, cs=None, bore_diameter_mm: float | None = None, outer_diameter_mm: float | None = None,
          bearing_mm: float | None = None, shaft_diameter_mm: float | None = None,
          bolt_holes: tuple[int, float, float] | None = None, variant: str = "ring",
          cup: dict[str, float] | None = None,
          progress: Callable[[str, float], None] | None = None) -> Parts:  # fmt: skip
    """Build the flexspline, the circular spline and the wave-generator cam of ``design``.

    Defaults: FS bore = the rim's inside (r_m − t/2); CS outer diameter = 2·(1.1·r2 + 3m);
    WG cam = the FS bore less a bearing section of 0.08·r_m (``bearing_mm`` in (0, r_bore/2]),
    with a shaft bore of 0.3·r_m.
    ``bolt_holes`` = (count, diameter mm, pitch-circle diameter mm) through the CS.
    ``variant`` = ``ring`` or ``cup`` (toothed rim at the open end of a thin cylindrical wall,
    diaphragm and boss; ``cup`` overrides any of :data:`CUP_DEFAULTS`' keys).
    ``progress(stage, fraction)``, if given, is called as each stage starts (fraction of the
    build in [0, 1], from the time each stage took at z1 = 400, ending with ``("done", 1.0)``):
    a large gear takes minutes (85 s at z1 = 889).
    Every keyword is checked first: a bad one is a ParameterError naming it.
    """
    bolt_holes, cup = _checked_keywords(design, bore_diameter_mm, outer_diameter_mm, bearing_mm, shaft_diameter_mm,
                                        bolt_holes, variant, cup, progress)  # fmt: skip

    def report_progress(stage: str, fraction: float) -> None:
        if progress is not None:
            progress(stage, fraction)

    from ..meshing.conjugate import solve

    t0 = time.perf_counter()
    g = design.gear
    b = g.face_width_mm
    rim = g.rim_mm
    bore = design.r_m - rim / 2 if bore_diameter_mm is None else bore_diameter_mm / 2
    if not 0 < bore < design.r_m - rim / 2 + 1e-9:
        raise ParameterError("bore_diameter_mm", bore_diameter_mm, f"in (0, {2 * (design.r_m - rim / 2):.4f}] mm")
    report_progress("flexspline", 0.0)
    fs_segs = fs_outline(design)
    profiles: dict[str, Any] = {}
    fs = _extrude(_edges(fs_segs), [_circle_edges(bore)], b, "flexspline", profiles)
    t_fs = time.perf_counter() - t0

    report_progress("circular spline: conjugate solve", 0.65)
    cs_res = solve(design) if cs is None else cs
    od = _cs_defaults(design)["outer_diameter_mm"] if outer_diameter_mm is None else outer_diameter_mm
    if not od / 2 > cs_res.r_root + 0.5 * g.module_mm:
        raise ParameterError(
            "outer_diameter_mm", od, f"more than 2·(r_f2 + 0.5m) = {2 * (cs_res.r_root + 0.5 * g.module_mm):.4f} mm"
        )
    report_progress("circular spline: flank B-spline", 0.66)
    pitch_edges, flank_edge = cs_pitch_edges(design, cs_res)
    dev = flank_deviation(flank_edge, cs_res.flank)
    if dev > 5e-4:
        raise CadBuildError(f"circular spline: the flank B-spline deviates {dev * 1e3:.3f} µm (> 0.5 µm) from the "
                            "conjugate points; try more profile points (analysis.n_profile)")  # fmt: skip
    cs_edges = _ring_copies(pitch_edges, cs_res.z)
    holes = [cs_edges]
    if bolt_holes is not None:
        n_b, d_b, pcd = bolt_holes
        if not (
            isinstance(n_b, int)
            and n_b >= 1
            and d_b > 0
            and pcd / 2 - d_b / 2 > cs_res.r_root + 0.3 * g.module_mm
            and pcd / 2 + d_b / 2 < od / 2 - 0.3 * g.module_mm
            and 2 * math.pi * pcd / 2 / n_b > 1.2 * d_b
        ):
            raise ParameterError("bolt_holes", bolt_holes, "(count >= 1, diameter, pitch-circle diameter) with the holes "
                                 f"between the CS root (r = {cs_res.r_root:.3f}) and the outer diameter ({od:.3f}), not overlapping")  # fmt: skip
        cq = _cq()
        for i in range(n_b):
            a = 2 * math.pi * (i + 0.5) / n_b
            holes.append(
                [
                    cq.Edge.makeCircle(
                        d_b / 2, cq.Vector(pcd / 2 * math.sin(a), pcd / 2 * math.cos(a), 0), cq.Vector(0, 0, 1)
                    )
                ]
            )
    report_progress("circular spline: solid", 0.67)
    cs_solid = _extrude(_circle_edges(od / 2), holes, b, "circular spline", profiles)
    t_cs = time.perf_counter() - t0 - t_fs

    from .deformed import cam_outline_points

    bearing = 0.08 * design.r_m if bearing_mm is None else bearing_mm
    shaft = 0.3 * design.r_m if shaft_diameter_mm is None else shaft_diameter_mm / 2
    cq = _cq()
    report_progress("wave generator", 0.91)
    pts = cam_outline_points(design, bearing)
    if np.min(np.hypot(pts[:, 0], pts[:, 1])) <= shaft + 0.5:
        raise ParameterError("shaft_diameter_mm", shaft_diameter_mm, "smaller than the cam (leave 0.5 mm of wall)")
    try:
        cam = cq.Edge.makeSpline([cq.Vector(x, y, 0) for x, y in pts[:-1]], periodic=True)
    except Exception as err:
        raise CadBuildError(f"wave generator: the cam spline failed ({err}); try another bearing allowance") from err
    wg = _extrude([cam], [_circle_edges(shaft)], b, "wave generator", profiles)

    report_cup = {}
    if variant == "cup":
        report_progress("cup flexspline", 0.93)
        fs, report_cup = _cup(design, fs, bore, cup or {})
    report_progress("volumes", 0.95)
    fs_area = outline_area(fs_segs) - math.pi * bore**2
    report = {
        "fs_outline_area_mm2": fs_area,
        "fs_variant": variant,
        "fs_volume_mm3": prism_volume(fs, b) if variant == "ring" else fs.Volume(),
        **report_cup,
        "cs_bolt_holes": list(bolt_holes) if bolt_holes else None,
        "fs_bore_diameter_mm": 2 * bore,
        "cs_outer_diameter_mm": od,
        "cs_fit_tolerance_mm": CS_FIT_TOL_MM,
        "cs_fit_max_dev_um": dev * 1e3,
        "cs_volume_mm3": prism_volume(cs_solid, b),
        "wg_bearing_mm": bearing,
        "wg_shaft_diameter_mm": 2 * shaft,
        "wg_volume_mm3": prism_volume(wg, b),
        "face_width_mm": b,
        "build_fs_s": t_fs,
        "build_cs_s": t_cs,
        "valid": True,
    }
    report_progress("done", 1.0)
    return Parts(design, fs, cs_solid, wg, flank_edge, dev, report, profiles)
