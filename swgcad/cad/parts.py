"""Solids of the drive (issue 6, rebuilt on OCP in issue 12): the flexspline as manufactured
(exact DCA arcs and lines), the circular spline (per-flank B-splines fitted to the conjugate
points, deviation measured), the wave-generator cam, and the flexspline deformed at a WG angle.

The kernel is driven through OCP directly, so the command line never loads cadquery; the
cadquery and build123d views of the same shapes are there for scripts (``Parts.flexspline``,
``Parts.to_build123d``).  Every distinct solid is checked once with OCC's full ``BRepCheck``; a
kernel failure is a :class:`~swgcad.errors.CadBuildError` that says what failed and what to try.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._fork import Forked
from ..errors import CadBuildError, ParameterError
from ..geometry.frames import polar_point
from ..geometry.outline import fs_ring_segments, outline_area
from ..meshing.drive import _checked_keywords
from ..params import Design, real_number
from . import occ
from .csring import CS_FIT_TOL_MM, CsPitch, filleted_pitch
from .cup import CUP_DEFAULTS, cup_flexspline
from .outlines import _KernelLoops, drive_outlines
from .sectored import ring_prism

__all__ = [
    "Parts",
    "build",
    "fs_outline",
    "outline_area",
    "CS_FIT_TOL_MM",
    "CUP_DEFAULTS",
    "PART_NAMES",
    "PART_COLOURS",
]

PART_NAMES = ("flexspline", "circular_spline", "wave_generator")
"""The one spelling of the three parts in files, assembly names and dict keys (pictures label
them in words: "circular spline")."""
_OLD_KEYS = {"fs": "flexspline", "cs": "circular_spline", "wg": "wave_generator",
             "circular spline": "circular_spline", "wave generator": "wave_generator"}  # fmt: skip
_DEFORMED_CACHE = 8
"""Deformed flexspline solids kept per Parts (the latest WG angles)."""


class PartDict(dict):
    """A dict keyed by :data:`PART_NAMES` that still answers the old keys (``fs``, ``cs``, ``wg``,
    ``"circular spline"``) with a deprecation notice."""

    def __missing__(self, key):
        new = _OLD_KEYS.get(key)
        if new is None or new not in self:
            raise KeyError(key)
        from ..params import _deprecated

        _deprecated(f"part key {key!r} is deprecated, use {new!r}")
        return self[new]


PART_COLOURS = {"circular_spline": (0.55, 0.57, 0.60), "flexspline": (0.20, 0.45, 0.80),
                "wave_generator": (0.90, 0.55, 0.15)}  # fmt: skip

fs_outline = fs_ring_segments  # the undeformed flexspline outline (kept under its old name)


def _circle_wire(r: float, center=(0.0, 0.0), clockwise: bool = True):
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeWire

    mk = BRepBuilderAPI_MakeEdge(occ.circle_curve(r, center))
    if not mk.IsDone():
        raise CadBuildError(f"a circle of radius {r:.6g} mm could not be made; check the diameters")
    w = BRepBuilderAPI_MakeWire(mk.Edge()).Wire()
    return occ.reversed_wire(w) if clockwise else w


def _curve_wire(curve, clockwise_now: bool, want_clockwise: bool):
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeWire

    mk = BRepBuilderAPI_MakeEdge(curve)
    if not mk.IsDone():
        raise CadBuildError("wave generator: the cam edge could not be made; try another bearing allowance")
    w = BRepBuilderAPI_MakeWire(mk.Edge()).Wire()
    return occ.reversed_wire(w) if clockwise_now != want_clockwise else w


def _segments_wire(segs, what: str):
    """A counter-clockwise wire of exact arcs and lines (reversed if the outline runs clockwise)."""
    w = occ.closed_wire([occ.segment_curve(s) for s in segs], np.array([s.start for s in segs]), what=what)
    return w if outline_area(segs) > 0 else occ.reversed_wire(w)


def _toothed_solid(segs, z: int, bore_curve, height: float, what: str):
    """The prism of a toothed outline of exact arcs and lines around ``bore_curve`` (a closed
    Geom curve), its end faces cut into sectors (:mod:`swgcad.cad.sectored`): (solid unchecked,
    (outer wire, [bore wire]))."""
    lp = occ.loop([occ.segment_curve(s) for s in segs], np.array([s.start for s in segs]), what=what)
    return ring_prism(lp if outline_area(segs) > 0 else lp.reversed(), True, z, bore_curve, height, what)


def _cs_solid(ring: CsPitch, od: float, bolt_holes, design: Design, what: str):
    """The circular spline's prism: outside diameter ``od``, the toothed bore of ``ring``, the
    bolt holes (count, diameter, pitch-circle diameter) or None; end faces in sectors, every cut
    0.25·m clear of the holes.  Checked: (solid, (outer wire, [bore wire, hole wires]))."""
    holes = []
    if bolt_holes:
        n_b, d_b, pcd = bolt_holes
        for i in range(n_b):
            c = tuple(polar_point(pcd / 2, 2 * math.pi * (i + 0.5) / n_b))
            holes.append((c, d_b / 2, _circle_wire(d_b / 2, c)))
    solid, profile = ring_prism(ring.loop(), False, ring.z, occ.circle_curve(od / 2), design.gear.face_width_mm, what,
                                holes, 0.25 * design.m)  # fmt: skip
    occ.check_valid(solid, what)
    return solid, profile


def _solid(outer, holes, height: float, what: str, check: bool = True):
    """Face, prism and (unless the caller does it) the one validity check of a part."""
    try:
        face = occ.planar_face(outer, holes, what)
        solid = occ.prism(face, height)
    except CadBuildError:
        raise
    except Exception as err:  # OCC raises a variety of Standard_Failure subclasses
        raise CadBuildError(
            f"{what}: the kernel failed ({type(err).__name__}: {err}); check the outline for gaps"
        ) from err
    if check:
        occ.check_valid(solid, what)
    return solid


@dataclass(eq=False)
class Parts(_KernelLoops):
    """The solids of one design and what was measured building them.

    shapes : ``PART_NAMES`` → OCP ``TopoDS_Shape`` (the flexspline undeformed)
    conjugate : the one conjugate solve (:class:`~swgcad.meshing.conjugate.CircularSpline`) every
        export of this design uses
    cs_fit_max_dev_mm : largest distance of a computed conjugate point from the CS B-spline
    report : dimensions, areas, volumes, timings

    ``flexspline``, ``circular_spline`` and ``wave_generator`` (``fs``, ``cs``, ``wg`` for short)
    are the cadquery views of the shapes, for scripts; the command line never asks for them.
    """

    design: Design
    conjugate: Any
    shapes: dict[str, Any]
    cs_ring: CsPitch
    cam: Any
    fs_segments: list
    cs_fit_max_dev_mm: float
    report: dict[str, Any] = field(default_factory=dict)
    _deformed: dict[float, list[Any]] = field(default_factory=dict, repr=False)  # ψ → [shape, checked]
    _opened: dict[float, Any] = field(default_factory=dict, repr=False)
    _outlines: dict[float, Any] = field(default_factory=dict, repr=False)  # ψ → deformed FS outline
    _profiles: dict[str, tuple[Any, list[Any]]] = field(default_factory=dict, repr=False)  # part → its outline wires

    # ---- cadquery / build123d views (scripts, CQ-editor)
    def _cq(self, name: str):
        import cadquery as cq

        return cq.Solid(self.shapes[name])

    @property
    def flexspline(self):
        return self._cq("flexspline")

    @property
    def circular_spline(self):
        return self._cq("circular_spline")

    @property
    def wave_generator(self):
        return self._cq("wave_generator")

    fs = flexspline
    cs = circular_spline
    wg = wave_generator

    @property
    def cs_flank_edge(self):
        """The fitted right CS flank as a cadquery Edge."""
        import cadquery as cq
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge

        return cq.Edge(BRepBuilderAPI_MakeEdge(self.cs_ring.flank).Edge())

    @property
    def profiles(self) -> dict[str, tuple[list, list[list]]]:
        """Per part (outer edges, [hole edges]) as cadquery Edges, from the bottom face of the solid."""
        import cadquery as cq

        out = PartDict()
        for name in PART_NAMES:
            if self.report.get("fs_variant") == "cup" and name == "flexspline":
                continue
            if name in self._profiles:  # the end faces are cut into sectors: the outline's own wires
                outer, holes = self._profiles[name]
                out[name] = (cq.Wire(outer).Edges(), [cq.Wire(w).Edges() for w in holes])
                continue
            bottom = [
                f for f in cq.Solid(self.shapes[name]).Faces() if f.geomType() == "PLANE" and abs(f.Center().z) < 1e-9
            ][0]
            out[name] = (bottom.outerWire().Edges(), [w.Edges() for w in bottom.innerWires()])
        return out

    def to_build123d(self) -> dict[str, Any]:
        """The same solids as build123d shapes (one OCP under both), keyed by ``PART_NAMES``."""
        from .interop import to_build123d

        return PartDict({name: to_build123d(self._cq(name)) for name in PART_NAMES})

    # ---- the drive at a WG angle
    def deformed_shape(self, psi_deg: float = 0.0, *, checked: bool = True):
        """The flexspline deformed at WG angle ψ (deg), an OCP shape built (and checked) once per ψ.
        ``checked=False`` hands out the shape before its check, for :func:`swgcad.io.design_files.export_all`,
        which checks it meanwhile (``_deformed_check``) and records the pass."""
        psi_deg = real_number(psi_deg, "psi_deg", -360.0, 360.0)
        if not isinstance(checked, bool):
            raise ParameterError("checked", checked, "True or False")
        if psi_deg not in self._deformed:
            from .deformed import deformed_solid

            while len(self._deformed) >= _DEFORMED_CACHE:
                self._deformed.pop(next(iter(self._deformed)))
            shape = deformed_solid(self.design, self._deformed_outline(psi_deg), check=False)
            self._deformed[psi_deg] = [shape, False]
        entry = self._deformed[psi_deg]
        if checked and not entry[1]:
            self._deformed_check(psi_deg).result()
            entry[1] = True
        return entry[0]

    def _deformed_check(self, psi_deg: float, *, parallel: bool = False) -> Forked:
        """The one validity check of the deformed flexspline at ψ (built first), in a forked child
        with ``parallel`` (its :meth:`~swgcad._fork.Forked.result` raises CadBuildError if invalid)."""
        shape = self.deformed_shape(psi_deg, checked=False)
        return Forked(occ.check_valid, shape, f"deformed flexspline at ψ = {math.radians(psi_deg):.6g} rad",
                      parallel=parallel)  # fmt: skip

    def _mark_deformed_checked(self, psi_deg: float) -> None:
        """Record that the deformed flexspline at ψ passed its check (:meth:`_deformed_check`)."""
        self._deformed[psi_deg][1] = True

    def deformed_is_checked(self, psi_deg: float) -> bool:
        """Whether the deformed flexspline at ψ is built and has passed its check."""
        return bool(self._deformed.get(psi_deg, [None, False])[1])

    def deformed_fs(self, psi_deg: float = 0.0):
        """The flexspline deformed at WG angle ψ (deg) as a cadquery Solid: teeth posed by the
        kinematics, the bore following the neutral curve (for pictures and checks)."""
        import cadquery as cq

        return cq.Solid(self.deformed_shape(psi_deg))

    def cs_with_clearance(self, clearance_um: float):
        """The circular spline with its tooth space opened by ``clearance_um`` (µm, in [0, 1000]):
        every CS boundary moved that far into the material, the flank allowance of the analysis
        (``analysis.flank_allowance_um``) as an exact offset of the CS arc spline, then the
        design's fillets.  An OCP shape, built and checked once per value; 0 is the CS itself.

        For CAD use: with the exact conjugate CS the assembled teeth touch (zero backlash), so a
        CAD interference check lists slivers; a clearance of a micron or two leaves none.  The
        CS to make is still ``shapes["circular_spline"]`` unless you mean to cut the allowance.
        """
        a = real_number(clearance_um, "clearance_um", 0.0, 1000.0)
        if a == 0.0:
            return self.shapes["circular_spline"]
        if a not in self._opened:
            from ..meshing.cs import curve_from_solve, filleted

            exact = filleted(curve_from_solve(self.conjugate), self.design, a * 1e-3).pitch
            ring, _, _ = filleted_pitch(self.conjugate, list(exact or ()))
            what = f"circular spline with a {a:g} µm clearance"
            solid, _ = _cs_solid(ring, self.report["cs_outer_diameter_mm"], self.report.get("cs_bolt_holes"),
                                 self.design, what)  # fmt: skip
            self._opened[a] = solid  # checked by _cs_solid, once
        return self._opened[a]

    def wg_shape_at(self, psi_deg: float = 0.0):
        """The wave-generator cam turned to WG angle ψ (deg), an OCP shape (shares the geometry)."""
        from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf
        from OCP.TopLoc import TopLoc_Location

        psi_deg = real_number(psi_deg, "psi_deg", -360.0, 360.0)
        t = gp_Trsf()
        t.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), -math.radians(psi_deg))
        return self.shapes["wave_generator"].Moved(TopLoc_Location(t))

    def wg_at(self, psi_deg: float = 0.0):
        """The wave-generator cam turned to WG angle ψ (deg), a cadquery Solid."""
        import cadquery as cq

        return cq.Solid(self.wg_shape_at(psi_deg))

    def assembly(self, psi_deg: float = 0.0):
        """CS, the flexspline deformed at WG angle ψ, and the WG turned to ψ, named and coloured
        (a cadquery Assembly, for scripts; the STEP writer uses the shapes directly)."""
        import cadquery as cq

        a = cq.Assembly(name=f"{self.design.name}")
        shapes = {"circular_spline": self.shapes["circular_spline"], "flexspline": self.deformed_shape(psi_deg),
                  "wave_generator": self.wg_shape_at(psi_deg)}  # fmt: skip
        for name, shape in shapes.items():
            a.add(cq.Solid(shape), name=name, color=cq.Color(*PART_COLOURS[name]))
        return a


def build(design: Design, *, cs=None, bore_diameter_mm: float | None = None, outer_diameter_mm: float | None = None,
          bearing_mm: float | None = None, shaft_diameter_mm: float | None = None,
          bolt_holes: tuple[int, float, float] | None = None, variant: str = "ring",
          cup: dict[str, float] | None = None, progress: Callable[[str, float], None] | None = None,
          parallel: bool = False, cs_exact: Sequence[Any] | None = None) -> Parts:  # fmt: skip
    """Build the flexspline, the circular spline and the wave-generator cam of ``design``.

    ``cs`` : a conjugate solve of ``design`` (:func:`swgcad.meshing.conjugate.solve`) to build the
    CS from; by default it is solved here.  Either way it is kept as ``Parts.conjugate`` and every
    export of these parts uses it.
    Defaults: FS bore = the rim's inside (r_m − t/2); CS outer diameter = 2·(1.1·r2 + 3m);
    WG cam = the FS bore less a bearing section of 0.08·r_m (``bearing_mm`` in (0, r_bore/2]),
    with a shaft bore of 0.3·r_m.
    ``bolt_holes`` = (count, diameter mm, pitch-circle diameter mm) through the CS.
    ``cs_exact``: an exact CS pitch (arcs and lines, material on the left, its flank segments
    labelled "CS right flank…") to build the CS from instead of the design's fillets: the CS as
    made (:mod:`swgcad.manufacture`); the flank becomes one B-spline through it (``filleted_pitch``).
    ``variant`` = ``ring`` or ``cup`` (toothed rim at the open end of a thin cylindrical wall,
    diaphragm and boss; ``cup`` overrides any of :data:`CUP_DEFAULTS`' keys).
    ``progress(stage, fraction)``, if given, is called as each stage starts (fraction of the
    build in [0, 1]), ending with ``("done", 1.0)``.
    ``parallel``: check the flexspline in a forked child while the others are built (Linux, a
    process without other threads; see :func:`swgcad._fork.can_fork`; the command line asks for it).
    Every keyword is checked first: a bad one is a ParameterError naming it.
    """
    if not isinstance(parallel, bool):
        raise ParameterError("parallel", parallel, "True or False")
    bolt_holes, cup = _checked_keywords(design, bore_diameter_mm, outer_diameter_mm, bearing_mm, shaft_diameter_mm,
                                        bolt_holes, variant, cup, progress)  # fmt: skip

    def report_progress(stage: str, fraction: float) -> None:
        if progress is not None:
            progress(stage, fraction)

    t0 = time.perf_counter()
    ol = drive_outlines(design, cs=cs, bore_diameter_mm=bore_diameter_mm, outer_diameter_mm=outer_diameter_mm,
                        bearing_mm=bearing_mm, shaft_diameter_mm=shaft_diameter_mm, bolt_holes=bolt_holes,
                        cs_exact=cs_exact, progress=progress)  # fmt: skip
    t_ol = time.perf_counter() - t0
    r = ol.report
    b = design.gear.face_width_mm
    bore = r["fs_bore_diameter_mm"] / 2
    report_progress("flexspline", 0.2)
    fs, fs_profile = _toothed_solid(ol.fs_segments, design.gear.z_flex, occ.circle_curve(bore), b, "flexspline")
    # the flexspline is checked in a forked child while this process builds and checks the others
    fs_check = Forked(occ.check_valid, fs, "flexspline", parallel=parallel)
    t_fs = time.perf_counter() - t0 - t_ol
    try:
        report_progress("circular spline: solid", 0.3)
        cs_solid, cs_profile = _cs_solid(ol.cs_ring, r["cs_outer_diameter_mm"], bolt_holes, design, "circular spline")
        t_cs = time.perf_counter() - t0 - t_ol - t_fs
        report_progress("wave generator", 0.85)
        ccw = occ.green_term(ol.cam) > 0
        wg = _solid(_curve_wire(ol.cam, not ccw, False), [_circle_wire(r["wg_shaft_diameter_mm"] / 2)], b,
                    "wave generator")  # fmt: skip
        fs_check.result()
    except BaseException:
        fs_check.cancel()
        raise
    report_cup: dict[str, float] = {}
    fs_volume = r["fs_outline_area_mm2"] * b
    if variant == "cup":
        report_progress("cup flexspline", 0.9)
        fs, report_cup = cup_flexspline(design, fs, bore, cup or {})
        from OCP.BRepGProp import BRepGProp
        from OCP.GProp import GProp_GProps

        gp = GProp_GProps()
        BRepGProp.VolumeProperties_s(fs, gp)
        fs_volume = float(gp.Mass())
    report = {
        "fs_outline_area_mm2": r["fs_outline_area_mm2"],
        "fs_variant": variant,
        "fs_volume_mm3": fs_volume,
        **report_cup,
        "cs_bolt_holes": r["cs_bolt_holes"],
        "fs_bore_diameter_mm": r["fs_bore_diameter_mm"],
        "cs_outer_diameter_mm": r["cs_outer_diameter_mm"],
        "cs_fit_tolerance_mm": r["cs_fit_tolerance_mm"],
        "cs_fit_max_dev_um": r["cs_fit_max_dev_um"],
        "cs_volume_mm3": r["cs_outline_area_mm2"] * b,
        "wg_bearing_mm": r["wg_bearing_mm"],
        "wg_shaft_diameter_mm": r["wg_shaft_diameter_mm"],
        "wg_volume_mm3": r["wg_outline_area_mm2"] * b,
        "face_width_mm": b,
        "build_outlines_s": t_ol,
        "build_fs_s": t_fs,
        "build_cs_s": t_cs,
        "build_s": time.perf_counter() - t0,
        "valid": True,
    }
    report_progress("done", 1.0)
    shapes = {"flexspline": fs, "circular_spline": cs_solid, "wave_generator": wg}
    parts = Parts(design, ol.conjugate, shapes, ol.cs_ring, ol.cam, ol.fs_segments, ol.cs_fit_max_dev_mm, report)
    parts._profiles.update(circular_spline=cs_profile, **({"flexspline": fs_profile} if variant == "ring" else {}))
    return parts
