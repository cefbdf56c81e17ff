"""The drive's end-face outlines, before any solid: the flexspline's exact arcs and lines, the
circular spline's pitch with its flank B-spline fitted to the conjugate points (deviation
measured), the wave-generator cam's periodic spline and every dimension, each validated; and
their loops sampled to a chord (:class:`~swgcad.meshing.drive.DriveLoops`), for meshes and pictures.

:func:`swgcad.cad.parts.build` makes the solids from these same outlines.  The dimensions and
their checks are the kernel-free :func:`swgcad.meshing.drive.drive_dimensions`, which the pictures
``swgcad design`` draws in a child without the kernel (``drive_sketch``) share.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import CadBuildError, ParameterError
from ..geometry.outline import fs_ring_segments, outline_area
from ..meshing.drive import DriveLoops, _checked_keywords, drive_dimensions
from ..params import Design
from . import occ
from .csring import CS_FIT_TOL_MM, CsPitch, cs_pitch, filleted_pitch, flank_deviation

__all__ = ["Outlines", "drive_outlines"]


class _KernelLoops(DriveLoops):
    """The loops of a drive whose CS pitch and cam are the kernel's curves (``cs_ring``, ``cam``)."""

    cs_ring: CsPitch
    cam: Any

    def _cs_bore(self, chord_mm: float) -> NDArray[np.float64]:
        return self.cs_ring.polygon(chord_mm)

    def _cam(self, chord_mm: float) -> NDArray[np.float64]:
        return occ.sample_curve(self.cam, chord_mm)[:-1]


@dataclass(eq=False)
class Outlines(_KernelLoops):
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

    report_progress("circular spline: conjugate solve", 0.0)
    cs_res = solve(design) if cs is None else cs
    dims, pts = drive_dimensions(design, cs_res, bore_diameter_mm=bore_diameter_mm, outer_diameter_mm=outer_diameter_mm,
                                 bearing_mm=bearing_mm, shaft_diameter_mm=shaft_diameter_mm, bolt_holes=bolt_holes)  # fmt: skip
    fs_segs = fs_ring_segments(design)
    report_progress("circular spline: flank B-spline", 0.1)
    fl = design.fillets
    if cs_exact is not None or fl.cs_root > 0 or fl.cs_tip > 0:
        from ..meshing.cs import curve_from_solve, filleted

        exact = filleted(curve_from_solve(cs_res), design).pitch if cs_exact is None else cs_exact
        if exact is None:  # pragma: no cover - filleted() gives a pitch whenever there are fillets
            raise CadBuildError("circular spline: the fillets left no pitch")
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
    od, bore, shaft = dims["cs_outer_diameter_mm"], dims["fs_bore_diameter_mm"] / 2, dims["wg_shaft_diameter_mm"] / 2
    cs_area = math.pi * (od / 2) ** 2 + ring.z * ring.area_term()  # the toothed bore runs clockwise
    if bolt_holes is not None:
        cs_area -= bolt_holes[0] * math.pi * (bolt_holes[1] / 2) ** 2
    report_progress("wave generator: cam", 0.15)
    cam = occ.periodic_spline(pts[:-1])
    report = {
        **dims,
        "fs_outline_area_mm2": outline_area(fs_segs) - math.pi * bore**2,
        "cs_fit_tolerance_mm": CS_FIT_TOL_MM,
        "cs_fit_max_dev_um": dev * 1e3,
        "cs_outline_area_mm2": cs_area,
        "wg_outline_area_mm2": abs(occ.green_term(cam)) - math.pi * shaft**2,
    }
    return Outlines(design, cs_res, ring, cam, fs_segs, dev, report)
