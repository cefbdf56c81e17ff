"""The drive's dimensions and end-face loops without the CAD kernel: the defaults and checks of
the bore, the CS outside diameter, the WG bearing and shaft and the bolt holes
(:func:`drive_dimensions`, which :func:`swgcad.cad.parts.build` uses too), the loops of the three
parts and of the assembly at a WG angle (:class:`DriveLoops`), and :class:`DriveSketch`, the drive
drawn from its exact arcs and lines: the CS flank as the G1 arc spline within 0.01 µm of the
conjugate points (the solid's B-spline is within 0.5 µm of them, 0.05 µm for the paper designs),
the cam as the polyline of its points.  ``swgcad design`` draws its pictures from the sketch in a
child that runs while the kernel loads and the solids are built.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..geometry.cup import CUP_DEFAULTS, parse_cup
from ..geometry.frames import polar_point, rotate_cw
from ..geometry.outline import fs_ring_segments, ring_pattern, sample_loop, simplified
from ..params import Design, real_number
from .deformed import cam_outline_points, deformed_fs_outline

__all__ = ["DriveLoops", "DriveSketch", "drive_dimensions", "drive_sketch"]

_OUTLINE_CACHE = 8
"""Deformed flexspline outlines kept per drive (the latest WG angles)."""


def _circle_points(r: float, chord_mm: float, center=(0.0, 0.0), clockwise: bool = False) -> NDArray[np.float64]:
    n = max(8, math.ceil(math.pi / math.acos(max(-1.0, 1.0 - chord_mm / r)))) if chord_mm < r else 8
    a = 2 * math.pi * np.arange(n) / n
    pts = np.asarray(center) + r * np.stack([np.cos(a), np.sin(a)], axis=1)
    return pts[::-1] if clockwise else pts


class DriveLoops:
    """The sampled end-face loops of a drive (the kernel's ``Parts`` and ``Outlines``, and the
    kernel-free :class:`DriveSketch`): needs ``design``, ``report`` (the dimensions of
    :func:`drive_dimensions`), ``fs_segments``, ``_outlines`` (a dict) and the two samplers
    ``_cs_bore(chord)`` (the toothed bore, clockwise) and ``_cam(chord)`` (the cam, counter-clockwise)."""

    design: Design
    report: dict[str, Any]
    fs_segments: list
    _outlines: dict[float, Any]

    def _cs_bore(self, chord_mm: float) -> NDArray[np.float64]:  # pragma: no cover - every drive has one
        raise NotImplementedError

    def _cam(self, chord_mm: float) -> NDArray[np.float64]:  # pragma: no cover - every drive has one
        raise NotImplementedError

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
        cs_loops = [_circle_points(r["cs_outer_diameter_mm"] / 2, chord_mm), self._cs_bore(chord_mm)]
        if r["cs_bolt_holes"]:
            n_b, d_b, pcd = r["cs_bolt_holes"]
            for i in range(n_b):
                c = polar_point(pcd / 2, 2 * math.pi * (i + 0.5) / n_b)
                cs_loops.append(_circle_points(d_b / 2, chord_mm, tuple(c), clockwise=True))
        cam = self._cam(chord_mm)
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


def drive_dimensions(design: Design, cs_res, *, bore_diameter_mm: float | None = None,
                     outer_diameter_mm: float | None = None, bearing_mm: float | None = None,
                     shaft_diameter_mm: float | None = None,
                     bolt_holes: tuple[int, float, float] | None = None) -> tuple[dict[str, Any], NDArray[np.float64]]:  # fmt: skip
    """The dimensions of the drive's parts (mm; the defaults of :func:`swgcad.cad.parts.build`)
    and the cam's points (N, 2), every one checked against the gear and the conjugate solve
    ``cs_res``; keywords already checked by :func:`_checked_keywords`."""
    g = design.gear
    rim = g.rim_mm
    bore = design.r_m - rim / 2 if bore_diameter_mm is None else bore_diameter_mm / 2
    if not 0 < bore < design.r_m - rim / 2 + 1e-9:
        raise ParameterError("bore_diameter_mm", bore_diameter_mm, f"in (0, {2 * (design.r_m - rim / 2):.4f}] mm")
    od = _cs_defaults(design)["outer_diameter_mm"] if outer_diameter_mm is None else outer_diameter_mm
    if not od / 2 > cs_res.r_root + 0.5 * g.module_mm:
        raise ParameterError(
            "outer_diameter_mm", od, f"more than 2·(r_f2 + 0.5m) = {2 * (cs_res.r_root + 0.5 * g.module_mm):.4f} mm"
        )
    if bolt_holes is not None:
        n_b, d_b, pcd = bolt_holes
        if not (
            pcd / 2 - d_b / 2 > cs_res.r_root + 0.3 * g.module_mm
            and pcd / 2 + d_b / 2 < od / 2 - 0.3 * g.module_mm
            and 2 * math.pi * pcd / 2 / n_b > 1.2 * d_b
        ):
            raise ParameterError("bolt_holes", bolt_holes, "(count >= 1, diameter, pitch-circle diameter) with the holes "
                                 f"between the CS root (r = {cs_res.r_root:.3f}) and the outer diameter ({od:.3f}), not overlapping")  # fmt: skip
    bearing = 0.08 * design.r_m if bearing_mm is None else bearing_mm
    shaft = 0.3 * design.r_m if shaft_diameter_mm is None else shaft_diameter_mm / 2
    pts = cam_outline_points(design, bearing)
    if np.min(np.hypot(pts[:, 0], pts[:, 1])) <= shaft + 0.5:
        raise ParameterError("shaft_diameter_mm", shaft_diameter_mm, "smaller than the cam (leave 0.5 mm of wall)")
    dims = {
        "cs_bolt_holes": list(bolt_holes) if bolt_holes else None,
        "fs_bore_diameter_mm": 2 * bore,
        "cs_outer_diameter_mm": od,
        "wg_bearing_mm": bearing,
        "wg_shaft_diameter_mm": 2 * shaft,
        "face_width_mm": g.face_width_mm,
    }
    return dims, pts


@dataclass(eq=False)
class DriveSketch(DriveLoops):
    """The drive's outlines from exact arcs and lines, no kernel (:func:`drive_sketch`).

    conjugate : the conjugate solve; cs_pitch : one CS pitch (arcs and lines, clockwise from tooth
    axis to tooth axis, the design's fillets in it); cam_points : the cam (N, 2), counter-clockwise
    or as the kernel's cam runs; report : :func:`drive_dimensions`."""

    design: Design
    conjugate: Any
    cs_pitch: list
    cam_points: NDArray[np.float64]
    fs_segments: list
    report: dict[str, Any]
    _outlines: dict[float, Any] = field(default_factory=dict, repr=False)

    def _cs_bore(self, chord_mm: float) -> NDArray[np.float64]:
        pitch = sample_loop(self.cs_pitch, 0.5 * chord_mm)
        return ring_pattern(
            pitch[simplified(np.vstack([pitch, self.cs_pitch[-1].end]), 0.5 * chord_mm)[:-1]], self.conjugate.z
        )

    def _cam(self, chord_mm: float) -> NDArray[np.float64]:
        return self.cam_points[:-1][simplified(self.cam_points, chord_mm)[:-1]]


def drive_sketch(design: Design, *, cs=None, bolt_holes: tuple[int, float, float] | None = None,
                 **dims: float | None) -> DriveSketch:  # fmt: skip
    """The drive of :func:`swgcad.cad.parts.build` (the same keywords for the dimensions, the
    same checks) as exact arcs and lines, without the kernel: for pictures."""
    from .conjugate import solve
    from .cs import cs_pitch_segments, curve_from_solve, filleted

    bolt_holes, _ = _checked_keywords(design, dims.get("bore_diameter_mm"), dims.get("outer_diameter_mm"),
                                      dims.get("bearing_mm"), dims.get("shaft_diameter_mm"), bolt_holes, "ring", None,
                                      None)  # fmt: skip
    cs_res = solve(design) if cs is None else cs
    report, cam = drive_dimensions(design, cs_res, bolt_holes=bolt_holes, **dims)
    curve = curve_from_solve(cs_res)
    fl = design.fillets
    pitch = filleted(curve, design).pitch if (fl.cs_root > 0 or fl.cs_tip > 0) else cs_pitch_segments(curve)[0]
    if pitch is None:  # pragma: no cover - filleted() gives a pitch whenever there are fillets
        raise ParameterError("fillets", fl, "fillets that leave a CS pitch")
    return DriveSketch(design, cs_res, list(pitch), cam, fs_ring_segments(design), report)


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
