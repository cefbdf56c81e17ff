"""Backlash over the drive (SPEC.md §7): flank clearance j(φ1), its distribution J(ψ) over a
wave-generator revolution, lost motion, and the second-conjugate gap.

The clearance is the one signed clearance of :mod:`swgcad.clearance` (both directions, every
feature of both outlines); its tolerances scale with the module (:mod:`swgcad.tolerances`).

Every FS tooth follows the same path relative to the CS, so the clearance of a flank is a
function of the tooth's position φ1 only.  It is computed once on a fine φ1 grid over the
engagement window, then every tooth at every WG angle reads it by interpolation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..geometry._frozen import freeze, readonly
from ..geometry.frames import fold_lobes
from ..geometry.profile import FlexTooth, flex_tooth
from ..meshing.cs import CsCurve, cs_curve
from ..meshing.kinematics import Kinematics, kinematics
from ..params import Design
from ..tolerances import Tolerances, tolerances
from .clearance import clearance_detail, flank_clearance, parabolic_min, point_clearance
from .outlines import FsOutline

__all__ = ["flank_clearance", "engagement_window", "Backlash", "backlash", "flank_grid", "FlankGrid", "tooth_angles",
           "clearance_along_flank", "check_count"]  # fmt: skip


def engagement_window(kin: Kinematics, tooth: FlexTooth, r_tip: float, n: int = 4001) -> tuple[float, float]:
    """φ1 range (rad) in which the posed tooth reaches above the CS tip circle r_tip.

    A tooth outside it cannot touch a CS flank: its whole outline is below the CS teeth.
    """
    g = tooth.geometry
    phi = np.linspace(-math.pi / 2, math.pi / 2, n)
    top = np.stack([np.linspace(-g.A[0], g.A[0], 5), np.full(5, g.A[1])], axis=1)
    R = np.hypot(*np.moveaxis(kin.transform(phi[:, None], top[None]), -1, 0)).max(axis=1)
    on = np.nonzero(R > r_tip)[0]
    if on.size == 0:
        return 0.0, 0.0
    step = phi[1] - phi[0]
    return float(phi[on[0]] - step), float(phi[on[-1]] + step)


def check_count(name: str, value: object, lo: int, hi: int) -> int:
    """A whole-number keyword in [lo, hi], or a ParameterError naming it."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not lo <= int(value) <= hi:
        raise ParameterError(name, value, f"a whole number in [{lo}, {hi}]")
    return int(value)


@dataclass(frozen=True)
class Backlash:
    """Backlash of a design over a WG revolution (SPEC.md §7); lengths in mm, angles in rad.

    phi1 : (G,) grid over the engagement window; j_right, j_left : (G,) flank clearances there
        (the one signed clearance of :mod:`swgcad.clearance`)
    u_right : (G,) where along the FS half outline (:class:`~swgcad.clearance.FsOutline`, arc
        length from the tooth-space axis) the right flank's clearance is attained, mm
    psi : (W,) WG angles; J_right, J_left : (W,) min over the engaged teeth; J = min of both
    engaged : (W,) number of teeth whose tip reaches above the CS tip circle at each ψ
    in_contact : (W,) number of flanks within the contact tolerance (3e-4·m) of the CS at each ψ
    lost_motion_arcsec : (W,) (J_right + J_left)/r2 at the output: each direction stops at its
        own first contact, so the two minima are taken over the teeth separately
    j_min_exact, phi1_min : the minimum of j over the continuous window (every WG angle, not
        only the sampled ones): the grid minimum refined by parabolic interpolation, and where
    tol : the tolerances used (module-scaled)
    settings : everything that produced it
    """

    phi1: NDArray[np.float64]
    j_right: NDArray[np.float64]
    j_left: NDArray[np.float64]
    u_right: NDArray[np.float64]
    psi: NDArray[np.float64]
    J_right: NDArray[np.float64]
    J_left: NDArray[np.float64]
    engaged: NDArray[np.int64]
    in_contact: NDArray[np.int64]
    lost_motion_arcsec: NDArray[np.float64]
    window: tuple[float, float]
    j_min_exact: float
    phi1_min: float
    tol: Tolerances
    worst: Mapping[str, Any] = field(default_factory=dict)
    settings: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        freeze(self)  # read-only arrays and settings: a result is a value

    def per_tooth(self, kin: Kinematics, psi: float = 0.0) -> list[dict[str, float]]:
        """Per-tooth table at WG angle ψ (rad): every tooth whose tip reaches above the CS tip
        circle, with its φ, φ1 and both flank clearances (µm)."""
        phi = tooth_angles(kin.z1, kin.z2, np.array([psi]))[0]
        grid = kin.phi(self.phi1)
        rows = []
        for k in np.argsort(phi):
            p = phi[k]
            if not grid[0] <= p <= grid[-1]:
                continue
            rows.append({"tooth": int(k), "phi_deg": math.degrees(p), "phi1_deg": math.degrees(float(kin.phi1_of_phi(np.array(p)))),
                         "j_right_um": float(np.interp(p, grid, self.j_right)) * 1e3,
                         "j_left_um": float(np.interp(-p, grid, self.j_right)) * 1e3})  # fmt: skip
        return rows

    @property
    def J(self) -> NDArray[np.float64]:
        return np.minimum(self.J_right, self.J_left)

    @property
    def j_min(self) -> float:
        """The drive's smallest clearance over every WG angle (the verdict reads it), mm."""
        return float(min(self.j_min_exact, self.J.min()))

    @property
    def peak(self) -> float:
        return float(self.J.max())

    @property
    def interferes(self) -> bool:
        return self.j_min < -self.tol.clear_mm

    def interference(self) -> dict[str, Any] | None:
        """Where and how much the clearance is below −ε (ε = 6e-5·m), or None."""
        if not self.interferes:
            return None
        neg = self.phi1[self.j_right < -self.tol.clear_mm]
        out = {"min_clearance_um": self.j_min * 1e3, "at_phi1_deg": math.degrees(self.phi1_min),
               "tolerance_um": self.tol.clear_mm * 1e3,
               **{k: v for k, v in self.worst.items() if k not in ("phi1_deg", "clearance_um")}}  # fmt: skip
        if neg.size:
            out.update(phi1_from_deg=math.degrees(neg.min()), phi1_to_deg=math.degrees(neg.max()))
        return out


def tooth_angles(z1: int, z2: int, psi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Undeformed angle φ of every tooth at every WG angle ψ (CS fixed, SPEC.md §2), folded into
    [−π/2, π/2): (W, z1).  The WG has two lobes, so a tooth at φ and at φ ± π sits alike."""
    k = np.arange(z1)
    return fold_lobes(2 * math.pi * k[None, :] / z1 - (z2 / z1) * psi[:, None])[0]


def _refine_min(kin, tooth, cs, tol, phi1, j, n_iter: int = 6) -> tuple[float, float]:
    """min over φ1 of j_R: parabolic refinement around the three lowest grid minima (j is a
    minimum over a smooth family, so its kinks are maxima and its minima are smooth)."""
    pad = np.pad(j, 1, constant_values=np.inf)
    score = np.where((j <= pad[:-2]) & (j <= pad[2:]), j, np.inf)
    idx = np.argsort(score)[:3]
    idx = idx[np.isfinite(score[idx])]
    last = len(phi1) - 1
    im = np.clip(idx, 1, last - 1)
    ia, ib = im - 1, im + 1
    x, fx = parabolic_min(lambda v: flank_clearance(kin, tooth, cs, v, tol)[0],
                          phi1[ia], phi1[im], phi1[ib], j[ia], j[im], j[ib], n_iter, ftol=tol.refine_mm)  # fmt: skip
    cand = np.r_[j[idx], fx]
    where = np.r_[phi1[idx], x]
    k = int(np.argmin(cand))
    return float(cand[k]), float(where[k])


@dataclass(frozen=True)
class FlankGrid:
    """The right flank's clearance on the grid the backlash and the load sharing read, for one
    design against one CS (:func:`flank_grid`): computed once, read by both (the optimizer's
    objective passes one to each).

    window : (lo, hi) the symmetric engagement window in φ1, rad
    phi : (n_grid,) tooth angles φ, uniform over it (where the teeth are), rad
    phi1 : (n_grid,) φ1 there, rad
    j_mm : (n_grid,) the one signed clearance of the right flank, mm
    u_mm : (n_grid,) FS outline arc length of its nearest point, mm
    design, cs : what it was computed for (the readers check them)
    """

    window: tuple[float, float]
    phi: NDArray[np.float64]
    phi1: NDArray[np.float64]
    j_mm: NDArray[np.float64]
    u_mm: NDArray[np.float64]
    design: Design = field(repr=False)
    cs: CsCurve = field(repr=False)

    def __post_init__(self) -> None:
        freeze(self)

    @property
    def n_grid(self) -> int:
        return len(self.phi)

    @cached_property
    def outline(self) -> FsOutline:
        """The FS tooth's real outline the clearance was measured on."""
        return FsOutline(flex_tooth(self.design))

    @cached_property
    def phi1_cubic(self) -> tuple[NDArray[np.float64], ...]:
        """(c0, c1, c2, c3) per grid interval: φ1 = c0 + c1·t + c2·t² + c3·t³ at φ = φ_i + t·h,
        the cubic Hermite interpolant of the exact φ1 and dφ1/dφ at both ends (h the spacing)."""
        y = self.phi1
        m = (self.phi[1] - self.phi[0]) / kinematics(self.design).dphi(y)  # h·dφ1/dφ at the nodes
        y0, y1, m0, m1 = y[:-1], y[1:], m[:-1], m[1:]
        return tuple(readonly(c) for c in (y0, m0, 3 * (y1 - y0) - 2 * m0 - m1, 2 * (y0 - y1) + m0 + m1))

    @cached_property
    def nodes(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The nearest FS point of each grid position and its outward normal, (n_grid, 2) each, S1."""
        xy, n = self.outline.points_normals(self.u_mm)
        return readonly(xy), readonly(n)

    def checked(self, design: Design, cs: CsCurve | None, n_grid: int | None = None) -> FlankGrid:
        """This grid, if it was computed for ``design`` against ``cs`` (None: whichever CS the
        grid was computed against, not checked — the caller vouches that it is the one meant)
        on ``n_grid`` positions (None: any); else a ParameterError saying which."""
        if self.design != design:
            raise ParameterError("grid", "of another design", f"a FlankGrid of this design ({design.name})")
        if cs is not None and cs is not self.cs:
            raise ParameterError("grid", "against another CS", "a FlankGrid computed against the cs passed")
        if n_grid is not None and n_grid != self.n_grid:
            raise ParameterError("grid", f"{self.n_grid} positions", f"a FlankGrid of n_grid = {n_grid}")
        return self


def flank_grid(design: Design, cs: CsCurve, n_grid: int = 721) -> FlankGrid:
    """The right flank's clearance on ``n_grid`` tooth positions uniform in φ over the symmetric
    engagement window (:class:`FlankGrid`) — for the backlash and the load sharing."""
    n_grid = check_count("n_grid", n_grid, 21, 100_001)
    kin = kinematics(design)
    tooth = flex_tooth(design)
    lo, hi = engagement_window(kin, tooth, cs.r_tip)
    hi = max(hi, -lo)  # a symmetric window, so the left flank reads the same grid
    lo = -hi
    # the grid is uniform in φ (where the teeth are), mapped once to φ1
    phi_lo, phi_hi = (float(v) for v in kin.phi(np.array([lo, hi])))
    phi_grid = np.linspace(phi_lo, phi_hi, n_grid)
    phi1 = kin.phi1_of_phi(phi_grid)
    outline = FsOutline(tooth)
    j_r, u_r = flank_clearance(kin, tooth, cs, phi1, tolerances(design), outline=outline)
    grid = FlankGrid((lo, hi), phi_grid, phi1, j_r, u_r, design, cs)
    grid.__dict__["outline"] = outline  # the outline the clearance was measured on (cached_property's slot)
    return grid


def backlash(design: Design, *, cs: CsCurve | None = None, n_psi: int = 360, n_grid: int = 721,
             detail: bool = True, grid: FlankGrid | None = None) -> Backlash:  # fmt: skip
    """Backlash distribution of ``design`` against the CS its analysis settings name.

    The FS moves under ``analysis.mapping`` and the design's WG shape; the CS is
    :func:`swgcad.meshing.cs.cs_curve` (envelope under ``design_mapping``/``design_shape`` if given,
    with ``flank_allowance_um``; or ``dca``).  ``n_psi`` WG angles over a revolution read the
    clearance j(φ1), computed on ``n_grid`` tooth positions over the engagement window.
    ``detail`` adds where the smallest clearance is attained (``worst``; the optimizer skips it).
    ``grid``: the :func:`flank_grid` of this design against ``cs`` on ``n_grid`` positions, if
    already computed (the optimizer's objective shares one with the load sharing).
    """
    n_psi = check_count("n_psi", n_psi, 1, 100_000)
    n_grid = check_count("n_grid", n_grid, 21, 100_001)
    if cs is None:
        cs = cs_curve(design) if grid is None else grid.cs
    kin = kinematics(design)
    tooth = flex_tooth(design)
    tol = tolerances(design)
    fg = flank_grid(design, cs, n_grid) if grid is None else grid.checked(design, cs, n_grid)
    (lo, hi), phi_grid, phi1, j_r, u_r = fg.window, fg.phi, fg.phi1, fg.j_mm, fg.u_mm
    phi_lo, phi_hi = float(phi_grid[0]), float(phi_grid[-1])
    j_l = j_r[::-1]  # left flank = mirror of the right at −φ1 (SPEC §2); the grid is symmetric
    j_exact, phi1_min = _refine_min(kin, tooth, cs, tol, phi1, j_r)
    worst = clearance_detail(kin, tooth, cs, phi1_min, tol).as_dict() if detail else {}
    psi = np.linspace(0.0, 2 * math.pi, n_psi, endpoint=False)
    pos = tooth_angles(kin.z1, kin.z2, psi)
    inside = (pos >= phi_lo) & (pos <= phi_hi)
    jr_all = np.where(inside, np.interp(pos, phi_grid, j_r), np.inf)
    jl_all = np.where(inside, np.interp(-pos, phi_grid, j_r), np.inf)
    JR, JL = jr_all.min(axis=1), jl_all.min(axis=1)
    contact = (jr_all <= tol.contact_mm).sum(axis=1) + (jl_all <= tol.contact_mm).sum(axis=1)
    r2 = design.gear.r2
    settings = {
        **cs.settings,
        "evaluation_mapping": kin.mapping,
        "evaluation_wg_shape": kin.curve.shape,
        "clearance": "signed Euclidean, FS outline vs CS outline, both directions (swgcad.clearance)",
        "n_psi": n_psi,
        "n_grid": n_grid,
        **tol.as_dict(),
        "engagement_window_deg": [math.degrees(lo), math.degrees(hi)],
    }
    return Backlash(phi1, j_r, j_l, u_r, psi, JR, JL, inside.sum(axis=1), contact,
                    (JR + JL) / r2 * 180 / math.pi * 3600, (lo, hi), j_exact, phi1_min, tol, worst,
                    settings)  # fmt: skip


def clearance_along_flank(design: Design, cs: CsCurve, phi1: NDArray[np.float64], n: int = 400):
    """sd_C(s, φ1) of the right flank's points at each pose in ``phi1``: (s (n,), d (len(phi1), n)),
    mm, the point-wise signed distance of :mod:`swgcad.clearance`."""
    kin, tooth = kinematics(design), flex_tooth(design)
    s = np.linspace(0.0, tooth.length, n)
    xy, _ = tooth.points(s)
    P = kin.transform(np.asarray(phi1)[:, None], xy[None])
    return s, point_clearance(cs, P, tolerances(design))
