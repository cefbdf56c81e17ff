"""The drive's end-face outlines, before any solid: the flexspline's exact arcs and lines, the
circular spline's pitch with its flank B-spline fitted to the conjugate points (deviation
measured), the wave-generator cam's periodic spline and every dimension, each validated; and
their loops sampled to a chord, for meshes and pictures.

:func:`swgcad.cad.parts.build` makes the solids from these same outlines.  ``swgcad design``
draws its pictures from them in a child that runs while this process builds the solids (the
pictures need no solid), so the two cores share the work from the start.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import CadBuildError, ParameterError
from ..geometry.cup import parse_cup
from ..geometry.frames import polar_point, rotate_cw
from ..geometry.outline import fs_ring_segments, outline_area, sample_loop
from ..meshing.deformed import cam_outline_points, deformed_fs_outline
from ..params import Design, real_number
from . import occ
from .csring import CS_FIT_TOL_MM, CsPitch, cs_pitch, filleted_pitch, flank_deviation
from .cup import CUP_DEFAULTS

__all__ = ["Outlines", "drive_outlines"]

_OUTLINE_CACHE = 8
"""Deformed flexspline outlines kept per drive (the latest WG angles)."""


def _circle_points(r: float, chord_mm: float, center=(0.0, 0.0), clockwise: bool = False) -> NDArray[np.float64]:
    n = max(8, math.ceil(math.pi / math.acos(max(-1.0, 1.0 - chord_mm / r)))) if chord_mm < r else 8
    a = 2 * math.pi * np.arange(n) / n
    pts = np.asarray(center) + r * np.stack([np.cos(a), np.sin(a)], axis=1)
    return pts[::-1] if clockwise else pts


class _Loops:
    """The sampled loops of a drive's outlines (shared by :class:`Outlines` and ``Parts``):
    needs ``design``, ``report``, ``cs_ring``, ``cam``, ``fs_segments`` and ``_outlines``."""

    design: Design
    report: dict[str, Any]
    cs_ring: CsPitch
    cam: Any
    fs_segments: list
    _outlines: dict[float, Any]

    def _deformed_outline(self, psi_deg: float):
        """The kernel-free outline of the flexspline deformed at ψ (deg), computed once per ψ."""
        if psi_deg not in self._outlines:
            while len(self._outlines) >= _OUTLINE_CACHE:
                self._outlines.pop(next(iter(self._outlines)))
            self._outlines[psi_deg] = deformed_fs_outline(self.design, math.radians(psi_deg))
        return self._outlines[psi_deg]

    # ---- 2-D outlines for meshes and pictures (mm loops; outer first, then holes)
    def loops(self, chord_mm: float) -> dict[str, list[NDArray[np.float64]]]:
        """Every part's end-face outline sampled to ``chord_mm`` (outer loop first, then holes)."""
        r = self.report
        cs_loops = [_circle_points(r["cs_outer_diameter_mm"] / 2, chord_mm), self.cs_ring.polygon(chord_mm)]
        if r["cs_bolt_holes"]:
            n_b, d_b, pcd = r["cs_bolt_holes"]
            for i in range(n_b):
                c = polar_point(pcd / 2, 2 * math.pi * (i + 0.5) / n_b)
                cs_loops.append(_circle_points(d_b / 2, chord_mm, tuple(c), clockwise=True))
        cam = occ.sample_curve(self.cam, chord_mm)[:-1]
        return {
            "flexspline": [sample_loop(self.fs_segments, chord_mm),
                           _circle_points(r["fs_bore_diameter_mm"] / 2, chord_mm, clockwise=True)],
            "circular_spline": cs_loops,
            "wave_generator": [cam, _circle_points(r["wg_shaft_diameter_mm"] / 2, chord_mm, clockwise=True)],
        }  # fmt: skip

    def assembly_loops(self, psi_deg: float, chord_mm: float) -> dict[str, list[NDArray[np.float64]]]:
        """Outline loops of the CS, the flexspline deformed at ψ (kernel-free, the geometry of
        :meth:`deformed_shape`) and the cam turned to ψ."""
        und = self.loops(chord_mm)
        dfs = self._deformed_outline(psi_deg)
        rot = math.radians(psi_deg)
        return {
            "circular_spline": und["circular_spline"],
            "flexspline": [sample_loop(dfs.outer, chord_mm), dfs.bore[:-1]],
            "wave_generator": [rotate_cw(lp, rot) for lp in und["wave_generator"]],
        }


@dataclass(eq=False)
class Outlines(_Loops):
    """The drive's outlines and dimensions, no solids (:func:`drive_outlines`).

    conjugate : the conjugate solve (:class:`~swgcad.meshing.conjugate.CircularSpline`)
    cs_ring : the CS pitch, its flank a B-spline within ``cs_fit_max_dev_mm`` of the conjugate points
    cam : the cam's periodic B-spline (Geom)
    fs_segments : the flexspline ring's exact arcs and lines
    report : the dimensions (mm) and the end-face areas (mm²) of the three parts
    """

    design: Design
    conjugate: Any
    cs_ring: CsPitch
    cam: Any
    fs_segments: list
    cs_fit_max_dev_mm: float
    report: dict[str, Any]
    _outlines: dict[float, Any] = field(default_factory=dict, repr=False)


def drive_outlines(design: Design, *, cs=None, bore_diameter_mm: float | None = None,
                   outer_diameter_mm: float | None = None, bearing_mm: float | None = None,
                   shaft_diameter_mm: float | None = None, bolt_holes: tuple[int, float, float] | None = None,
                   cs_exact: Sequence[Any] | None = None,
                   progress: Callable[[str, float], None] | None = None) -> Outlines:  # fmt: skip
    """The outlines of :func:`swgcad.cad.parts.build` (the same keywords, the same checks and
    defaults), without the solids: fast (the conjugate solve, one B-spline fit, one periodic
    spline), for pictures and for ``build`` itself."""
    bolt_holes, _ = _checked_keywords(design, bore_diameter_mm, outer_diameter_mm, bearing_mm, shaft_diameter_mm,
                                      bolt_holes, "ring", None, progress)  # fmt: skip
    from ..meshing.conjugate import CircularSpline, solve

    if cs is not None and not (isinstance(cs, CircularSpline) and cs.z == design.gear.z_circ
                               and math.isclose(cs.settings.get("module_mm", design.m), design.m)):  # fmt: skip
        raise ParameterError("cs", cs, "None or the conjugate solve of this design (swgcad.meshing.conjugate.solve)")

    def report_progress(stage: str, fraction: float) -> None:
        if progress is not None:
            progress(stage, fraction)

    g = design.gear
    rim = g.rim_mm
    bore = design.r_m - rim / 2 if bore_diameter_mm is None else bore_diameter_mm / 2
    if not 0 < bore < design.r_m - rim / 2 + 1e-9:
        raise ParameterError("bore_diameter_mm", bore_diameter_mm, f"in (0, {2 * (design.r_m - rim / 2):.4f}] mm")
    fs_segs = fs_ring_segments(design)
    report_progress("circular spline: conjugate solve", 0.05)
    cs_res = solve(design) if cs is None else cs
    od = _cs_defaults(design)["outer_diameter_mm"] if outer_diameter_mm is None else outer_diameter_mm
    if not od / 2 > cs_res.r_root + 0.5 * g.module_mm:
        raise ParameterError(
            "outer_diameter_mm", od, f"more than 2·(r_f2 + 0.5m) = {2 * (cs_res.r_root + 0.5 * g.module_mm):.4f} mm"
        )
    report_progress("circular spline: flank B-spline", 0.1)
    fl = design.fillets
    if cs_exact is not None or fl.cs_root > 0 or fl.cs_tip > 0:
        from ..meshing.cs import curve_from_solve, filleted

        exact = filleted(curve_from_solve(cs_res), design).pitch if cs_exact is None else cs_exact
        ring, r_a, r_b = filleted_pitch(cs_res, list(exact))
        R = np.hypot(cs_res.flank[:, 0], cs_res.flank[:, 1])
        kept = cs_res.flank[(R >= min(r_a, r_b)) & (R <= max(r_a, r_b))]
        dev = flank_deviation(ring.flank, kept)
    else:
        ring = cs_pitch(cs_res)
        dev = flank_deviation(ring.flank, cs_res.flank)
    if dev > 5e-4:
        raise CadBuildError(f"circular spline: the flank B-spline deviates {dev * 1e3:.3f} µm (> 0.5 µm) from the "
                            "conjugate points; try more profile points (analysis.n_profile)")  # fmt: skip
    if bolt_holes is not None:
        n_b, d_b, pcd = bolt_holes
        if not (
            pcd / 2 - d_b / 2 > cs_res.r_root + 0.3 * g.module_mm
            and pcd / 2 + d_b / 2 < od / 2 - 0.3 * g.module_mm
            and 2 * math.pi * pcd / 2 / n_b > 1.2 * d_b
        ):
            raise ParameterError("bolt_holes", bolt_holes, "(count >= 1, diameter, pitch-circle diameter) with the holes "
                                 f"between the CS root (r = {cs_res.r_root:.3f}) and the outer diameter ({od:.3f}), not overlapping")  # fmt: skip
    cs_area = math.pi * (od / 2) ** 2 + ring.z * ring.area_term()  # the toothed bore runs clockwise
    if bolt_holes is not None:
        cs_area -= bolt_holes[0] * math.pi * (bolt_holes[1] / 2) ** 2
    bearing = 0.08 * design.r_m if bearing_mm is None else bearing_mm
    shaft = 0.3 * design.r_m if shaft_diameter_mm is None else shaft_diameter_mm / 2
    report_progress("wave generator: cam", 0.15)
    pts = cam_outline_points(design, bearing)
    if np.min(np.hypot(pts[:, 0], pts[:, 1])) <= shaft + 0.5:
        raise ParameterError("shaft_diameter_mm", shaft_diameter_mm, "smaller than the cam (leave 0.5 mm of wall)")
    cam = occ.periodic_spline(pts[:-1])
    report = {
        "fs_outline_area_mm2": outline_area(fs_segs) - math.pi * bore**2,
        "cs_bolt_holes": list(bolt_holes) if bolt_holes else None,
        "fs_bore_diameter_mm": 2 * bore,
        "cs_outer_diameter_mm": od,
        "cs_fit_tolerance_mm": CS_FIT_TOL_MM,
        "cs_fit_max_dev_um": dev * 1e3,
        "cs_outline_area_mm2": cs_area,
        "wg_bearing_mm": bearing,
        "wg_shaft_diameter_mm": 2 * shaft,
        "wg_outline_area_mm2": abs(occ.green_term(cam)) - math.pi * shaft**2,
        "face_width_mm": g.face_width_mm,
    }
    return Outlines(design, cs_res, ring, cam, fs_segs, dev, report)


def _cs_defaults(design: Design) -> dict[str, float]:
    g = design.gear
    return {"outer_diameter_mm": 2 * (g.r2 + 0.1 * g.r2 + 3 * g.module_mm)}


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
        if isinstance(n_b, bool) or not isinstance(n_b, numbers.Integral) or not 1 <= int(n_b) <= 1000:
            raise ParameterError("bolt_holes", bolt_holes, allowed + "; the count in [1, 1000]")
        d_b = real_number(d_b, "bolt_holes[1] (diameter_mm)", 0.0, 2 * top, lo_open=True)
        pcd = real_number(pcd, "bolt_holes[2] (pitch-circle diameter_mm)", 0.0, 2 * top, lo_open=True)
        bolts = (int(n_b), d_b, pcd)
    cup_checked: dict[str, float] = {}
    if cup is not None:
        if not isinstance(cup, dict):
            raise ParameterError("cup", cup, "a dict of " + ", ".join(CUP_DEFAULTS))
        cup_checked = parse_cup(cup)  # the one check of the proportions (the coning reads them too)
    return bolts, cup_checked
