"""Tables assembled from results (pure data; the CLI prints and writes them)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .clearance import normal_clearance
from .params import Design

__all__ = ["conjugate_zone_rows", "second_conjugate_gap"]


def second_conjugate_gap(cs, against=None) -> float:
    """g2 (mm, SPEC.md §7): min over branch-II points of the clearance d(s, φ1_II(s)) against
    the right flank of ``against`` (default: ``cs`` itself).  0 means true double contact."""
    ref = cs if against is None else against
    m = cs.branch == 2
    if not m.any():
        return math.nan
    R = np.hypot(cs.points[m, 0], cs.points[m, 1])
    inside = (R >= ref.r_tip) & (R <= ref.r_root)
    if not inside.any():
        return math.nan
    d = normal_clearance(cs.points[m][inside], cs.normals[m][inside], ref.flank)
    d = d[np.isfinite(d)]
    return float(d.min()) if d.size else math.nan


def conjugate_zone_rows(design: Design, results: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per (mapping, branch): s and φ1 ranges of the points on the CS, and g2."""
    rows = []
    for mapping, cs in results.items():
        g2 = second_conjugate_gap(cs)
        for z in cs.zones:
            rows.append({
                "mapping": mapping,
                "branch": z.branch,
                "s_min_mm": z.s_min_mm,
                "s_max_mm": z.s_max_mm,
                "phi1_min_deg": z.phi1_min_deg,
                "phi1_max_deg": z.phi1_max_deg,
                "points_on_cs": z.n_points,
                "points_off_cs": z.n_rejected,
                "g2_um": g2 * 1e3 if z.branch == 2 else math.nan,
            })  # fmt: skip
    return rows
