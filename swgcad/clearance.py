"""Signed normal clearance of posed flexspline points against a circular-spline flank (SPEC.md §7).

From each FS point along its outward normal to the CS flank curve: positive = clearance,
negative = the point lies inside CS material.  The CS flank is a dense polyline (chord error
below 1e-7 mm at the solver's sampling), intersected exactly.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["normal_clearance"]


def normal_clearance(P: NDArray[np.float64], n: NDArray[np.float64], flank: NDArray[np.float64],
                     chunk: int = 2_000_000) -> NDArray[np.float64]:  # fmt: skip
    """Signed distance t with P + t·n on the polyline ``flank``; the hit of smallest |t|.

    Parameters
    ----------
    P, n : (N, 2) points (mm) and unit normals
    flank : (K, 2) polyline (mm)

    Returns
    -------
    (N,) ndarray, mm; NaN where the normal line misses the flank altogether.
    """
    Q0, Q1 = flank[:-1], flank[1:]
    e = Q1 - Q0
    out = np.full(len(P), np.nan)
    step = max(1, chunk // max(1, len(e)))
    for a in range(0, len(P), step):
        p, d = P[a : a + step, None, :], n[a : a + step, None, :]
        w = Q0[None] - p  # (n, K, 2)
        den = d[..., 0] * e[None, :, 1] - d[..., 1] * e[None, :, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]) / den
            u = (w[..., 0] * d[..., 1] - w[..., 1] * d[..., 0]) / den
        hit = (u >= -1e-12) & (u <= 1 + 1e-12) & np.isfinite(t)
        ta = np.where(hit, np.abs(t), np.inf)
        k = np.argmin(ta, axis=1)
        rows = np.arange(len(k))
        best = t[rows, k]
        out[a : a + step] = np.where(np.isfinite(ta[rows, k]), best, np.nan)
    return out
