"""Backlash over the drive (SPEC.md §7): flank clearance j(φ1), its distribution J(ψ) over a
wave-generator revolution, lost motion, and the second-conjugate gap.

Every FS tooth follows the same path relative to the CS, so the clearance of a flank is a
function of the tooth's position φ1 only.  It is computed once on a fine φ1 grid over the
engagement window, then every tooth at every WG angle reads it by interpolation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .cs import CsCurve, cs_curve
from .kinematics import Kinematics, kinematics
from .params import Design
from .profile import FlexTooth, flex_tooth

__all__ = ["flank_clearance", "engagement_window", "Backlash", "backlash", "tooth_angles", "clearance_along_flank"]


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


def _clear_at(pose, tooth, cs, s, start=None):
    """d(s, φ1) for flank parameters ``s`` at precomputed poses (β, ox, oy), same shape, mm;
    +inf where the normal meets no CS boundary."""
    beta, ox, oy = pose
    xy, nn = tooth.points(s)
    cb, sb = np.cos(beta), np.sin(beta)
    x, y = xy[..., 0], xy[..., 1]
    P = np.stack([x * cb + y * sb + ox, -x * sb + y * cb + oy], axis=-1)
    N = np.stack([nn[..., 0] * cb + nn[..., 1] * sb, -nn[..., 0] * sb + nn[..., 1] * cb], axis=-1)
    d = cs.clearance(P, N, start=start)
    return np.where(np.isnan(d), np.inf, d)


def flank_clearance(kin: Kinematics, tooth: FlexTooth, cs: CsCurve, phi1: NDArray[np.float64], n_s: int = 150,
                    n_refine: int = 6) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """Right-flank clearance j_R(φ1) = min over s of d(s, φ1) (SPEC.md §7), mm, and the s of it.

    d is estimated (two Newton steps) at ``n_s`` flank points; at the three lowest local minima
    ``n_refine`` rounds then try s ± h and the vertex of the parabola through the three, with h
    halving each round, all evaluated exactly.  The tests hold it to 1e-5 µm of a 20 000-sample scan.
    """
    s, xy, nn = tooth.sample(n_s)
    P, N = kin.transform(phi1[:, None], xy[None], nn[None])
    dd = cs.clearance_estimate(P, N, steps=4)  # (N_φ, N_s): only to locate the basins of the minimum
    # the K lowest local minima of each row: d(s) can have several basins (flank vs CS tip corner)
    pad = np.pad(dd, ((0, 0), (1, 1)), constant_values=np.inf)
    is_min = (dd <= pad[:, :-2]) & (dd <= pad[:, 2:])
    score = np.where(is_min, dd, np.inf)
    K = 3
    cand = np.argsort(score, axis=1)[:, :K]  # (N_φ, K)
    rows = np.repeat(np.arange(len(phi1)), K)
    pose = tuple(v[rows] for v in kin.pose(phi1))
    pose2 = tuple(np.r_[v, v] for v in pose)
    s_best = s[cand.ravel()]
    j = _clear_at(pose, tooth, cs, s_best, start=dd[rows, cand.ravel()])  # exact from here on
    h = np.full(len(s_best), float(np.max(np.diff(s))))
    L = tooth.length
    for _ in range(n_refine):
        sm, sp = np.clip(s_best - h, 0.0, L), np.clip(s_best + h, 0.0, L)
        n = len(s_best)
        both = _clear_at(pose2, tooth, cs, np.r_[sm, sp], start=np.r_[j, j])
        dm, dp = both[:n], both[n:]
        with np.errstate(invalid="ignore", divide="ignore"):
            curv = dm + dp - 2 * j
            sv = s_best + 0.5 * h * (dm - dp) / curv
        sv = np.where(np.isfinite(sv) & (curv > 0), np.clip(sv, sm, sp), s_best)
        dv = _clear_at(pose, tooth, cs, sv, start=j)
        for cand_s, cand_d in ((sm, dm), (sp, dp), (sv, dv)):
            better = cand_d < j
            j = np.where(better, cand_d, j)
            s_best = np.where(better, cand_s, s_best)
        h = h / 2  # a pattern search: also converges where d(s) has a corner (CS tip corner)
    j = j.reshape(-1, K)
    k = np.argmin(j, axis=1)
    r = np.arange(len(phi1))
    j, s_best = j[r, k], s_best.reshape(-1, K)[r, k]
    return j, s_best


@dataclass(frozen=True)
class Backlash:
    """Backlash of a design over a WG revolution (SPEC.md §7); lengths in mm, angles in rad.

    phi1 : (G,) grid over the engagement window; j_right, j_left : (G,) flank clearances there
    psi : (W,) WG angles; J_right, J_left : (W,) min over the engaged teeth; J = min of both
    engaged : (W,) number of teeth whose tip reaches above the CS tip circle at each ψ
    in_contact : (W,) number of flanks within ``contact_tol_mm`` (0.1 µm) of the CS at each ψ
    lost_motion_arcsec : (W,) (J_right + J_left)/r2 at the output: each direction stops at its
        own first contact, so the two minima are taken over the teeth separately
    settings : everything that produced it
    """

    phi1: NDArray[np.float64]
    j_right: NDArray[np.float64]
    j_left: NDArray[np.float64]
    s_right: NDArray[np.float64]
    psi: NDArray[np.float64]
    J_right: NDArray[np.float64]
    J_left: NDArray[np.float64]
    engaged: NDArray[np.int64]
    in_contact: NDArray[np.int64]
    lost_motion_arcsec: NDArray[np.float64]
    window: tuple[float, float]
    settings: dict[str, Any] = field(default_factory=dict)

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
        return float(self.J.min())

    @property
    def peak(self) -> float:
        return float(self.J.max())

    def interference(self, tol_mm: float = 2e-5) -> dict[str, float] | None:
        """Where and how much the flank clearance is below −tol (default 0.02 µm, the solver's
        resolution), or None."""
        k = int(np.argmin(self.j_right))
        if self.j_right[k] >= -tol_mm:
            return None
        neg = self.phi1[self.j_right < -tol_mm]
        return {"min_clearance_um": float(self.j_right[k] * 1e3), "at_phi1_deg": math.degrees(self.phi1[k]),
                "s_mm": float(self.s_right[k]), "phi1_from_deg": math.degrees(neg.min()),
                "phi1_to_deg": math.degrees(neg.max())}  # fmt: skip


def tooth_angles(z1: int, z2: int, psi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Undeformed angle φ of every tooth at every WG angle ψ (CS fixed, SPEC.md §2), folded into
    [−π/2, π/2): (W, z1).  The WG has two lobes, so a tooth at φ and at φ ± π sits alike."""
    k = np.arange(z1)
    phi = 2 * math.pi * k[None, :] / z1 - (z2 / z1) * psi[:, None]
    return phi - math.pi * np.round(phi / math.pi)


def backlash(design: Design, *, cs: CsCurve | None = None, n_psi: int = 360, n_grid: int = 721,
             n_s: int = 100, contact_tol_mm: float = 1e-4) -> Backlash:  # fmt: skip
    """Backlash distribution of ``design`` against the CS its analysis settings name.

    The FS moves under ``analysis.mapping`` and the design's WG shape; the CS is
    :func:`swgcad.cs.cs_curve` (envelope under ``design_mapping``/``design_shape`` if given,
    with ``flank_allowance_um``; or ``dca``).
    """
    cs = cs_curve(design) if cs is None else cs
    kin = kinematics(design)
    tooth = flex_tooth(design)
    lo, hi = engagement_window(kin, tooth, cs.r_tip)
    hi = max(hi, -lo)  # a symmetric window, so the left flank reads the same grid
    lo = -hi
    # the grid is uniform in φ (where the teeth are), mapped once to φ1
    phi_lo, phi_hi = (float(v) for v in kin.phi(np.array([lo, hi])))
    phi_grid = np.linspace(phi_lo, phi_hi, n_grid)
    phi1 = kin.phi1_of_phi(phi_grid)
    j_r, s_r = flank_clearance(kin, tooth, cs, phi1, n_s)
    j_l = j_r[::-1]  # left flank = mirror of the right at −φ1 (SPEC §2); the grid is symmetric
    psi = np.linspace(0.0, 2 * math.pi, n_psi, endpoint=False)
    pos = tooth_angles(kin.z1, kin.z2, psi)
    inside = (pos >= phi_lo) & (pos <= phi_hi)
    jr_all = np.where(inside, np.interp(pos, phi_grid, j_r), np.inf)
    jl_all = np.where(inside, np.interp(-pos, phi_grid, j_r), np.inf)
    JR, JL = jr_all.min(axis=1), jl_all.min(axis=1)
    contact = (jr_all <= contact_tol_mm).sum(axis=1) + (jl_all <= contact_tol_mm).sum(axis=1)
    r2 = design.gear.r2
    settings = {
        **cs.settings,
        "evaluation_mapping": kin.mapping,
        "evaluation_wg_shape": kin.curve.shape,
        "n_psi": n_psi,
        "n_grid": n_grid,
        "n_s": n_s,
        "contact_tol_um": contact_tol_mm * 1e3,
        "engagement_window_deg": [math.degrees(lo), math.degrees(hi)],
    }
    return Backlash(phi1, j_r, j_l, s_r, psi, JR, JL, inside.sum(axis=1), contact,
                    (JR + JL) / r2 * 180 / math.pi * 3600, (lo, hi), settings)  # fmt: skip


def clearance_along_flank(design: Design, cs: CsCurve, phi1: NDArray[np.float64], n: int = 400):
    """d(s, φ1) of the right flank at each pose in ``phi1``: (s (n,), d (len(phi1), n)), mm."""
    kin, tooth = kinematics(design), flex_tooth(design)
    s = np.linspace(0.0, tooth.length, n)
    xy, nn = tooth.points(s)
    P, N = kin.transform(np.asarray(phi1)[:, None], xy[None], nn[None])
    return s, cs.clearance(P, N)
