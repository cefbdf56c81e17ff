"""Scalar figures a designer reads off a design and its circular spline (SPEC.md §6).

The backlash distribution over the drive (SPEC.md §7) builds on these (issue 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .conjugate import CircularSpline, cs_radii
from .params import Design

__all__ = ["effective_height", "ToothFigures", "tooth_figures"]


def effective_height(design: Design) -> float:
    """h_e = (r_m + u0 + y_p + h_a) − r_a2 = h_a + h_a2 + u0 − m(z2 − z1)/2, mm (SPEC.md §6).

    The radial overlap of the FS tip circle at the major axis and the CS tip circle.
    """
    r_tip2, _ = cs_radii(design)
    return design.r_m + design.u0 + design.y_p + design.h_a - r_tip2


@dataclass(frozen=True)
class ToothFigures:
    """Tooth figures, mm.

    effective_height_mm : h_e (SPEC.md §6)
    fs_top_land_mm : width of the FS top land, 2·x_A (undeformed, chord in S1)
    cs_top_land_mm : arc width of the CS tooth on its tip circle r_a2 (its thinnest section)
    cs_thickness_pitch_mm : arc thickness of the CS tooth on its pitch circle r2
    radial_clearance_mm : CS root radius minus the FS tip radius at the major axis
    """

    effective_height_mm: float
    fs_top_land_mm: float
    cs_top_land_mm: float
    cs_thickness_pitch_mm: float
    radial_clearance_mm: float


def tooth_figures(design: Design, cs: CircularSpline) -> ToothFigures:
    """Figures of ``design`` with its circular spline ``cs``."""
    R = np.hypot(cs.flank[:, 0], cs.flank[:, 1])
    T = np.arctan2(cs.flank[:, 0], cs.flank[:, 1])  # half-angle of the tooth space at R
    pitch = 2 * math.pi / cs.z

    def thickness(r: float) -> float:
        return r * (pitch - 2 * float(np.interp(r, R, T)))

    r2 = design.gear.r2
    fs_tip_major = design.r_m + design.u0 + design.y_p + design.h_a
    return ToothFigures(
        effective_height_mm=effective_height(design),
        fs_top_land_mm=2 * design.geometry().x_A,
        cs_top_land_mm=thickness(cs.r_tip),
        cs_thickness_pitch_mm=thickness(r2) if R[0] <= r2 <= R[-1] else math.nan,
        radial_clearance_mm=cs.r_root - fs_tip_major,
    )
