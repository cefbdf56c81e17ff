"""Fillet radii sized by the clearance (issue 13 §1): the largest root fillet that keeps the mating
tooth's path clear by a stated margin.

A fillet in a concave corner adds material (the FS root fillet, the CS root-pocket fillet); the
mating part's outline passes that corner once per tooth engagement.  The fillet's clearance is
the least signed distance (:mod:`swgcad.analysis.clearance`, the one definition: positive apart,
negative in the other part's material) from the fillet arc, posed at every tooth position φ1 in
[−π/2, π/2], to the other part.  The rest of the outline is unchanged, and a convex corner of the
other part can enter the fillet's concave material only through its arc, so the arc decides.
The radius is then the largest whose clearance is at least the margin, by bisection.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._dca import DcaGeometry, root_fillet, root_fillet_margin
from ..errors import ParameterError
from ..meshing.cs import CsCurve, cs_curve
from ..meshing.kinematics import kinematics
from ..params import FILLET_MIN, Design, real_number
from ..tolerances import tolerances
from .clearance import parabolic_min
from .outlines import _polyline

__all__ = [
    "FILLET_MARGIN_M",
    "FilletSizing",
    "fs_root_fillet_clearance",
    "largest_fs_root_fillet",
    "largest_cs_root_fillet",
    "auto_fillets",
]

FILLET_MARGIN_M = 0.02
"""Default margin (× module) between a fillet and the mating tooth's path: 7 µm at m = 0.35,
about a fine-pitch gear's profile tolerance (ISO 1328 grade 5–6 at this size)."""
RADIUS_RESOLUTION_M = 1e-4
"""The sized radius is rounded down to this (× module): 0.035 µm at m = 0.35."""
N_COARSE = 721
N_FINE = 41
N_ARC = 48


def _margin(design: Design, margin_mm: float | None) -> float:
    if margin_mm is None:
        return FILLET_MARGIN_M * design.m
    return real_number(margin_mm, "fillet margin_mm", 0.0, 10 * design.m)


def fs_root_fillet_clearance(design: Design, radius_mm: float, *, cs: CsCurve | None = None) -> tuple[float, float]:
    """Least signed clearance (mm) of the FS root fillet of ``radius_mm`` to the CS over every
    tooth position, and the φ1 (rad) where it is least.  The right fillet at φ1 ∈ [−π/2, π/2]
    covers the left one too (the left flank is the mirror of the right at −φ1, SPEC §2)."""
    g = design.geometry()
    fit = root_fillet(g, design.r_m, design.gear.z_flex, radius_mm)
    if isinstance(fit, str):
        raise ParameterError("fillets.fs_root", radius_mm / design.m, fit)
    cs = cs_curve(design) if cs is None else cs
    kin = kinematics(design)
    poly = _polyline(cs, tolerances(design))
    a0 = math.atan2(fit.on_flank[1] - fit.center[1], fit.on_flank[0] - fit.center[0])
    a1 = math.atan2(fit.on_root[1] - fit.center[1], fit.on_root[0] - fit.center[0])
    sweep = (a1 - a0 + math.pi) % (2 * math.pi) - math.pi
    a = a0 + sweep * np.linspace(0.0, 1.0, N_ARC)
    arc = np.asarray(fit.center) + radius_mm * np.stack([np.cos(a), np.sin(a)], axis=1)

    def least(phi1):
        P = kin.transform(np.asarray(phi1, dtype=float)[:, None], arc[None])
        return poly.signed(P).min(axis=1)

    # a coarse scan of every position, then a fine one about its three lowest local minima
    coarse = np.linspace(-math.pi / 2, math.pi / 2, N_COARSE)
    cc = least(coarse)
    pad = np.r_[np.inf, cc, np.inf]
    basins = np.nonzero((cc <= pad[:-2]) & (cc <= pad[2:]))[0]
    basins = basins[np.argsort(cc[basins])[:3]]
    h = coarse[1] - coarse[0]
    phi1 = np.unique(np.concatenate([np.linspace(coarse[b] - h, coarse[b] + h, N_FINE) for b in basins]))
    c = least(phi1)
    k = int(np.clip(np.argmin(c), 1, len(phi1) - 2))
    x, fx = parabolic_min(least, phi1[k - 1 : k], phi1[k : k + 1], phi1[k + 1 : k + 2],
                          c[k - 1 : k], c[k : k + 1], c[k + 1 : k + 2], 8)  # fmt: skip
    return float(min(fx[0], c.min())), float(x[0])


_EPS4 = 4 * float(np.finfo(float).eps)  # brentq's least relative tolerance


def _largest_fitting(design: Design, rtol: float = 1e-12) -> float:
    """The largest root fillet radius (mm) that fits the tooth space, to ``rtol`` of ρ_f (the
    radius resolution it is rounded down to is 1e-4·m): Brent's method on the fit's margin
    (:func:`~swgcad._dca.root_fillet_margin`, continuous), stepped back to the side that fits;
    a bisection on :func:`~swgcad._dca.root_fillet` itself if that does not fit."""
    from scipy.optimize import brentq

    g = design.geometry()
    r_m, z = design.r_m, design.gear.z_flex
    tol = rtol * g.rho_f

    def margin(r: float) -> float:
        return root_fillet_margin(g, r_m, z, r)

    if not margin(0.0) >= 0:  # pragma: no cover - a zero radius always fits a valid DCA tooth
        return _bisected(g, r_m, z, 0.0, g.rho_f, rtol)
    r = brentq(margin, 0.0, g.rho_f, xtol=0.5 * tol, rtol=_EPS4)
    for lo in (r, r - 0.5 * tol, r - tol):  # the root is within xtol of r
        if lo >= 0 and not isinstance(root_fillet(g, r_m, z, lo, why=False), str):
            return max(lo, 0.0)
    return _bisected(g, r_m, z, 0.0, g.rho_f, rtol)  # pragma: no cover - the margin is root_fillet's


def _bisected(g: DcaGeometry, r_m: float, z: int, lo: float, hi: float, rtol: float) -> float:
    """The largest radius in [lo, hi] that fits, by bisection on :func:`~swgcad._dca.root_fillet`."""
    while hi - lo > rtol * g.rho_f:
        mid = 0.5 * (lo + hi)
        if isinstance(root_fillet(g, r_m, z, mid, why=False), str):
            hi = mid
        else:
            lo = mid
    return lo


@dataclass(frozen=True)
class FilletSizing:
    """A sized fillet: its radius (mm and × m), the clearance it leaves (mm) and where, the
    margin asked, and what limited it (``"margin"``: the mating tooth; ``"space"``: the largest
    that fits the tooth space)."""

    part: str
    radius_mm: float
    coefficient: float
    clearance_mm: float
    phi1_deg: float
    margin_mm: float
    limit: str

    def as_dict(self) -> dict[str, Any]:
        return {"part": self.part, "radius_mm": self.radius_mm, "coefficient": self.coefficient,
                "clearance_um": self.clearance_mm * 1e3, "at_phi1_deg": self.phi1_deg,
                "margin_um": self.margin_mm * 1e3, "limited_by": self.limit}  # fmt: skip


def largest_fs_root_fillet(
    design: Design, *, cs: CsCurve | None = None, margin_mm: float | None = None
) -> FilletSizing:
    """The largest FS root fillet whose clearance to the CS is at least the margin (default
    :data:`FILLET_MARGIN_M`·m), rounded down to :data:`RADIUS_RESOLUTION_M`·m."""
    margin = _margin(design, margin_mm)
    cs = cs_curve(design) if cs is None else cs
    m = design.m
    res = RADIUS_RESOLUTION_M * m
    hi = _largest_fitting(design)
    c_hi, at_hi = fs_root_fillet_clearance(design, hi, cs=cs)
    if c_hi >= margin:
        r = math.floor(hi / res) * res
        c, at = fs_root_fillet_clearance(design, r, cs=cs) if r > 0 else (c_hi, at_hi)
        return FilletSizing("flexspline root", r, r / m, c, math.degrees(at), margin, "space")
    lo = 0.0
    c0, _ = fs_root_fillet_clearance(design, res, cs=cs)
    if c0 < margin:
        return FilletSizing("flexspline root", 0.0, 0.0, c0, float("nan"), margin, "margin")
    while hi - lo > 0.5 * res:
        mid = 0.5 * (lo + hi)
        if fs_root_fillet_clearance(design, mid, cs=cs)[0] >= margin:
            lo = mid
        else:
            hi = mid
    r = max(res, math.floor(lo / res) * res)
    if r < FILLET_MIN * m:  # below the least fillet a design takes: a sharp corner
        return FilletSizing("flexspline root", 0.0, 0.0, c0, float("nan"), margin, "margin")
    c, at = fs_root_fillet_clearance(design, r, cs=cs)
    return FilletSizing("flexspline root", r, r / m, c, math.degrees(at), margin, "margin")


def largest_cs_root_fillet(design: Design, *, margin_mm: float | None = None, r_max_m: float = 1.0) -> FilletSizing:
    """The largest CS root fillet (``fillets.cs_root``: the closing of the CS material, which
    rounds the pocket corners and the flank-top corner) that keeps the drive's least clearance at
    least min(margin, the least clearance without it) − ε, by the one clearance over every tooth
    position (:func:`swgcad.analysis.backlash.backlash`), bisected to RADIUS_RESOLUTION_M·m.

    For the exact envelope the flank-top corner is where the FS tip corner ends its contact, so
    every radius costs clearance there and the answer is 0 (``limit = "margin"``); a CS with a
    flank allowance has room."""
    from ..tolerances import tolerances as _tol
    from .backlash import backlash

    margin = _margin(design, margin_mm)
    m = design.m
    res = RADIUS_RESOLUTION_M * m
    eps = _tol(design).clear_mm
    base = design.with_(**{"fillets.cs_root": 0.0})

    def least(r: float) -> tuple[float, float]:
        d = base.with_(**{"fillets.cs_root": r / m})
        b = backlash(d, cs=cs_curve(d), n_psi=8, detail=False)
        return float(b.j_min_exact), float(b.phi1_min)

    c0, _ = least(0.0)
    need = min(margin, c0) - eps
    lo, hi = 0.0, r_max_m * m
    try:
        c_hi, at_hi = least(hi)
    except ParameterError:
        c_hi, at_hi = -math.inf, float("nan")
    if c_hi >= need:
        return FilletSizing("circular spline root", hi, hi / m, c_hi, math.degrees(at_hi), margin, "space")
    while hi - lo > 0.5 * res:
        mid = 0.5 * (lo + hi)
        try:
            ok = least(mid)[0] >= need
        except ParameterError:
            ok = False
        lo, hi = (mid, hi) if ok else (lo, mid)
    r = math.floor(lo / res) * res
    if r < FILLET_MIN * m:  # below the least fillet a design takes: a sharp corner
        r = 0.0
    c, at = least(r) if r > 0 else (c0, float("nan"))
    return FilletSizing("circular spline root", r, r / m, c, math.degrees(at), margin, "margin")


def auto_fillets(
    design: Design, *, cs: CsCurve | None = None, margin_mm: float | None = None
) -> tuple[Design, list[FilletSizing]]:
    """``design`` with its FS root fillet (:func:`largest_fs_root_fillet`) and its CS root fillet
    (:func:`largest_cs_root_fillet`) sized, and the sizings; the tip fillets stay as given."""
    fs = largest_fs_root_fillet(design.with_(**{"fillets.cs_root": 0.0}), cs=cs, margin_mm=margin_mm)
    sized = design.with_(**{"fillets.fs_root": fs.coefficient})
    csz = largest_cs_root_fillet(sized, margin_mm=margin_mm)
    return sized.with_(**{"fillets.cs_root": csz.coefficient}), [fs, csz]
