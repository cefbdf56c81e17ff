"""Every tolerance of the verdicts, in one place and in units of the module m (issue 11 §2).

A drive scaled by a factor k (module and every length with it) has every deviation scaled by k,
so a tolerance that decides a verdict must scale with the module too: an absolute 0.02 µm is
solver noise at m = 0.35 and far below the rounding of a module-100 drive.  Each constant below
is a coefficient; :class:`Tolerances` turns it into millimetres for one module.  The values at
the paper's m = 0.35 are given beside each, so they can be read against SPEC.md §9.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = [
    "CLEAR_TOL_M",
    "CONTACT_TOL_M",
    "FS_STEP_M",
    "CS_STEP_M",
    "BOUNDARY_TOL_M",
    "AREA_TOL_M2",
    "REFINE_TOL_M",
    "DEPTH_TOL_M",
    "PAPER_MODULE_MM",
    "REL_ROUNDING",
    "REL_ON_CURVE",
    "Tolerances",
    "tolerances",
]

CLEAR_TOL_M = 6e-5
"""ε/m: a signed clearance below −ε is interference (0.021 µm at m = 0.35).  It bounds the
discretisation of the verdict: the CS polyline between its samples (envelope chord error at
the smallest allowed ``analysis.n_profile``), the FS outline sampling and the root tolerances;
tests/test_verdicts.py measures each against it."""
CONTACT_TOL_M = 3e-4
"""A flank within this of the CS counts as in contact (0.105 µm at m = 0.35)."""
FS_STEP_M = 4e-2
"""Largest step between the FS outline samples of the clearance, before refinement (14 µm).
Every joint (hence every FS corner) is a sample; the lowest minima are refined by parabolic
interpolation and the CS's sharp vertices measured exactly, so the step only has to resolve the
basins of a smooth function (tested against brute force at 0.05 µm steps)."""
CS_STEP_M = 2e-3
"""Largest segment of the CS polyline the clearance measures against (0.7 µm); lands are
densified along their arcs to it, so their chord error is below 1e-9·m."""
BOUNDARY_TOL_M = 3e-6
"""A conjugate point further than this inside the swept region is not on the CS (1.05 nm)."""
AREA_TOL_M2 = 8e-7
"""Boolean overlap of one tooth below this (× m²) is polygon discretisation (0.1 µm² at 0.35)."""
REFINE_TOL_M = 1e-3 * CLEAR_TOL_M
"""The parabolic refinement of a clearance minimum stops once no minimum moves by this: 1e-3·ε
(0.02 nm at m = 0.35), far below ε, so the refined minimum decides the verdict, not the stop."""
DEPTH_TOL_M = CLEAR_TOL_M / 20
"""The boolean overlap depth of the check report bisects to ε/20 (1 nm at m = 0.35)."""

PAPER_MODULE_MM = 0.35
"""The module of the paper's designs: the millimetre constants kept for old callers
(``CLEAR_TOL_MM`` …) are the coefficients above at this module."""

REL_ROUNDING = 1e-12
"""Relative slack of a length that should equal another up to floating-point rounding (a radius
against the end of a table, a height against a corner's): a coefficient of that length."""
REL_ON_CURVE = 1e-9
"""An arc length within this fraction of the whole length of a breakpoint or an end counts as on it
(accepts the rounding of arc lengths computed by callers; 0.004 nm on a 4 mm flank)."""


@dataclass(frozen=True)
class Tolerances:
    """The tolerances of one design in millimetres (module ``module_mm``)."""

    module_mm: float

    @property
    def clear_mm(self) -> float:
        return CLEAR_TOL_M * self.module_mm

    @property
    def contact_mm(self) -> float:
        return CONTACT_TOL_M * self.module_mm

    @property
    def fs_step_mm(self) -> float:
        return FS_STEP_M * self.module_mm

    @property
    def cs_step_mm(self) -> float:
        return CS_STEP_M * self.module_mm

    @property
    def boundary_mm(self) -> float:
        return BOUNDARY_TOL_M * self.module_mm

    @property
    def area_mm2(self) -> float:
        return AREA_TOL_M2 * self.module_mm**2

    @property
    def refine_mm(self) -> float:
        return REFINE_TOL_M * self.module_mm

    @property
    def depth_mm(self) -> float:
        return DEPTH_TOL_M * self.module_mm

    def as_dict(self) -> dict[str, float]:
        """The values in µm (µm² for the area), for the settings of a result."""
        return {
            "clear_tol_um": self.clear_mm * 1e3,
            "contact_tol_um": self.contact_mm * 1e3,
            "fs_step_um": self.fs_step_mm * 1e3,
            "cs_step_um": self.cs_step_mm * 1e3,
            "area_tol_um2": self.area_mm2 * 1e6,
        }


def tolerances(design: Any) -> Tolerances:
    """The tolerances of ``design`` (anything with ``gear.module_mm``)."""
    return Tolerances(float(design.gear.module_mm))
