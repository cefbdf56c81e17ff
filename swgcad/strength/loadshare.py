"""Load sharing among the engaged teeth, torsional wind-up and stiffness (issue 14 §3).

Model.  At a WG angle ψ (WG fixed, CS fixed, SPEC.md §2) every tooth k in the engagement window
has an unloaded signed clearance g_k of the flank that the torque loads (SPEC.md §7, the one
clearance of :mod:`swgcad.analysis.clearance`), attained at an FS outline point r_k with outward
normal n_k.  An output wind-up θ (rad) of the flexspline relative to the circular spline, with
the WG held, moves every tooth along the deformed neutral curve by dφ = θ, so the tooth's pose
changes by ∂M21/∂φ1 at fixed φ2 times dφ1/dφ.  To first order in θ this closes gap k by a_k·θ,

    a_k = n_k · (∂r_k/∂φ1)|φ2 / (dφ/dφ1)        (mm/rad, the lever arm of tooth k)

— for a rigid rotation about the gear centre it is |r_k × n_k|; the neutral curve adds its
slope r' and the tooth's tilt μ' (a few per cent away from the major axis).  The tooth load is

    F_k = max(0, a_k·θ − g_k) / c_k              (N; c_k the tooth-pair normal compliance, mm/N)

and θ solves Σ F_k·a_k = T (virtual work).  Σ F_k a_k is piecewise linear and increasing in θ
with breakpoints θ_k = g_k/a_k, so θ is found exactly by sorting the breakpoints: no iteration,
no tolerance.  T > 0 loads the right flanks (θ > 0, clockwise in S2); T < 0 the left flanks, by
the mirror symmetry of SPEC §2 (the left flank at φ1 is the right flank at −φ1, θ < 0).

Stated approximations.
- First order in θ: the contact point and normal do not move under load (θ is < 1e-3 rad).
- The nearest pair of each tooth is taken from the unloaded clearance (its FS point, on the grid
  of tooth positions nearest to the tooth); a load spreading over a zone of a flank, or moving to
  another point under load, is not followed.  Teeth are independent springs (no coupling through
  the rim, the WG or neighbouring teeth); friction is ignored.
- A clearance below zero (interference of a non-envelope CS) is taken as zero: the model does not
  carry the assembly preload; ``settings['min_gap_um']`` records it.
- Against the exact envelope CS the clearance is zero across the first-conjugate zone, so many
  teeth carry load from the first newton: that is the ideal drive's real answer.

Default compliance (``compliance=None``): the ISO 6336-1 single stiffness of a tooth pair,
c'_th = 1/q', q' = 0.04723 + 0.15551/z1 mm·µm/N (unshifted, internal gear with z_n2 → ∞), times
C_M = 0.8, scaled by E/206 000 MPa: c = 1/(c'·b) per pair.  It is the involute spur-gear value
for a solid body; the DCA tooth's own shape and the thin FS rim are not in it (the FE of
:mod:`swgcad.strength.fe` gives them: pass its curve as ``compliance``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..analysis.backlash import FlankGrid, check_count, flank_grid
from ..errors import ParameterError
from ..geometry._frozen import freeze, readonly
from ..geometry.frames import fold_lobes
from ..meshing.cs import CsCurve, cs_curve
from ..meshing.kinematics import Kinematics, kinematics
from ..params import Design, real_number

__all__ = ["E_STEEL_MPA", "ISO_E_REF_MPA", "CATALOGUE_CSF_20_100", "default_compliance", "LoadSharing", "CappedLoads",
           "load_sharing", "wg_angles", "phase_period", "PSI_SPANS", "StiffnessCurve", "stiffness_curve", "CatalogueStiffness", "catalogue_stiffness"]  # fmt: skip

E_STEEL_MPA = 205_000.0
"""Young's modulus of a quenched and tempered steel, MPa (the default ``E_MPa``)."""
ISO_E_REF_MPA = 206_000.0
"""Steel modulus the ISO 6336-1 stiffness constants refer to, MPa."""
_ISO_C1, _ISO_C2 = 0.04723, 0.15551  # mm·µm/N, ISO 6336-1 q' (x = 0, z_n2 → ∞)
_ISO_CM = 0.8  # ISO 6336-1 correction of the theoretical single stiffness

CATALOGUE_CSF_20_100: Mapping[str, Any] = {
    "unit": "Harmonic Drive CSF-20-100 (cup type component set)",
    "source": "Harmonic Drive CSF/CSG catalogue, torsional stiffness table, size 20, ratio 80 and above: "
    "K1 printed as 0.47 kgf·m/arcmin (4.6 N·m/arcmin); T1 = 7 N·m, T2 = 25 N·m; rated torque 40 N·m at 2000 rpm",
    "rated_torque_Nm": 40.0,
    "repeated_peak_torque_Nm": 82.0,
    "momentary_torque_Nm": 147.0,
    "torque_source": "HD CSG/CSF gear-units catalogue rating table (p. 9), as extracted in the public parts library "
    "eddiezgq/freecad-ai-parts (reducer.harmonic-drive-llc.csf-20-100-2uh.json): rated 40 N·m at 2000 rpm, "
    "repeated peak 82 N·m, momentary 147 N·m",
    "torque_basis": "HD CSF/CSG catalogue, technical terms: 'The values given for Rated Torque at Rated Speed and "
    "for the allowable Repeated Peak Torque are based on an infinite fatigue life for the Flexspline'; HD manuals "
    "(4.1.2): 'The rated torque at the rated speed given in the rating table is based on the mean L50 bearing life' "
    "of the wave generator (CSF: L50 35 000 h, L10 7 000 h)",
    "T1_Nm": 7.0,
    "T2_Nm": 25.0,
    "K1_Nm_per_rad": 0.47 * 9.80665 * 60 * 180 / math.pi,  # 1.58e4 N·m/rad
}
"""The published size-20 ratio-100 unit the stiffness is checked against (README cites it)."""


# --------------------------------------------------------------------------- compliance
def default_compliance(design: Design, E_MPa: float = E_STEEL_MPA) -> float:
    """Tooth-pair normal compliance c = 1/(c'·b), mm/N: the ISO 6336-1 single stiffness of a
    tooth pair per face width, c' = C_M/q' · E/E_ref (N/(mm·µm)), q' = 0.04723 + 0.15551/z1
    (module docstring), over the face width b."""
    E = real_number(E_MPa, "E_MPa", 0.0, 1e7, lo_open=True)
    q = _ISO_C1 + _ISO_C2 / design.gear.z_flex
    c_prime = _ISO_CM / q * E / ISO_E_REF_MPA  # N/(mm·µm)
    return 1e-3 / (c_prime * design.gear.face_width_mm)  # µm/N → mm/N


def _checked_compliance(values: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    try:
        c = np.broadcast_to(np.asarray(values, dtype=float), shape)
    except (TypeError, ValueError) as err:
        raise ParameterError("compliance", values, f"mm/N values broadcastable to {shape} ({err})") from None
    bad = ~np.isfinite(c) | (c <= 0)
    if bad.any():
        raise ParameterError("compliance", float(c[bad].flat[0]), "finite positive compliances, mm/N")
    return c


# --------------------------------------------------------------------------- per-tooth geometry
@dataclass(frozen=True)
class _Mesh:
    """Gaps, arms and where of the loaded flank at every tooth and WG angle (one direction)."""

    phi: NDArray[np.float64]  # (W, z1) tooth angle φ, rad (folded into [−π/2, π/2))
    phi1: NDArray[np.float64]  # (W, z1) its φ1 (of the mirrored tooth for the left flank)
    gap: NDArray[np.float64]  # (W, z1) mm, +inf outside the engagement window
    arm: NDArray[np.float64]  # (W, z1) mm/rad, 0 outside
    s: NDArray[np.float64]  # (W, z1) flank arc length from the tip of the contact point, mm
    raw_min_gap: float  # mm, before clipping at 0
    push: NDArray[np.float64]  # (W, z1, 2) force on the WG per newton of tooth load (S2, mirrored for the left flank)
    lobe: NDArray[np.int8]  # (W, z1) the WG lobe the tooth sits on (0 or 1)
    paired: bool = False  # an even ring: tooth k + z1/2 sits as tooth k (columns z1/2… copy the first half)


def _arm(kin: Kinematics, phi1: NDArray[np.float64], xy: NDArray[np.float64], n1: NDArray[np.float64]):
    """Closing rate per output radian, n2·(∂r2/∂φ1)|φ2 / (dφ/dφ1), of S1 points xy with normals n1
    on teeth at φ1 (all (…) arrays broadcast together), mm/rad — from the pose itself (its arc
    length: the load sharing's fast path :func:`_arm_of` is checked against it)."""
    beta, _, _ = kin.pose(phi1)
    gamma = phi1 - kin.ratio * kin.phi(phi1)
    return _arm_of(kin, phi1, kin.curve.jet(phi1), xy, n1, (np.cos(gamma), np.sin(gamma)), (np.cos(beta), np.sin(beta)))


def _arm_of(kin: Kinematics, phi1, jet, xy, n1, cs_gamma, cs_beta):
    """:func:`_arm` from the curve's (r, r', r'') and the cosines and sines of γ and β."""
    r, r1, r2 = jet
    cg, sg = cs_gamma
    cb, sb = cs_beta
    q = r * r + r1 * r1
    dmu = (r1 * r1 - r * r2) / q
    x, y = xy[..., 0], xy[..., 1]
    # M21 (SPEC §4) differentiated in φ1 with the CS held: dγ = 1, dβ = 1 + μ'
    dX = (-x * sb + y * cb) * (1 + dmu) + r1 * sg + r * cg
    dY = (-x * cb - y * sb) * (1 + dmu) + r1 * cg - r * sg
    nx, ny = n1[..., 0], n1[..., 1]
    n2x, n2y = nx * cb + ny * sb, -nx * sb + ny * cb  # n1 turned clockwise by β (frames.rotate_cw)
    return (n2x * dX + n2y * dY) / kin.dphi_of_speed(phi1, np.sqrt(q))


def _phi1_at(kin: Kinematics, grid: FlankGrid, p: NDArray[np.float64]) -> NDArray[np.float64]:
    """φ1 of tooth angles p inside the grid: the cubic Hermite interpolant of the grid's exact
    (φ, φ1) pairs with the exact slopes dφ1/dφ there (:attr:`FlankGrid.phi1_cubic`) — within
    ~1e-11 rad of :meth:`~swgcad.meshing.kinematics.Kinematics.phi1_of_phi`
    (tests/test_loadshare.py) at no arc-length integral (the Newton inverse costs ms here)."""
    x = grid.phi
    h = x[1] - x[0]  # uniform in φ
    i = np.clip(((p - x[0]) / h).astype(np.intp), 0, len(x) - 2)
    t = (p - x[i]) / h
    c0, c1, c2, c3 = grid.phi1_cubic
    return ((c3[i] * t + c2[i]) * t + c1[i]) * t + c0[i]


def _positions(z1: int, z2: int, psi: tuple[float, ...]) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """Tooth angles φ folded onto the lobes and the lobe of each tooth, (W, z1) each, read-only
    (SPEC §2): the same for every design of a gear (the optimizer's), so kept for small sets
    (at most 16 of at most 2¹⁶ teeth × angles: 9 bytes each, under 10 MB in all)."""
    if len(psi) * z1 <= 1 << 16:
        return _kept_positions(z1, z2, psi)
    return _fold_positions(z1, z2, psi)


def _fold_positions(z1: int, z2: int, psi: tuple[float, ...]) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    phi, lobe = fold_lobes(2 * math.pi * np.arange(z1)[None, :] / z1 - (z2 / z1) * np.asarray(psi)[:, None])
    return readonly(phi), readonly((lobe % 2).astype(np.int8))


_kept_positions = functools.lru_cache(maxsize=16)(_fold_positions)


def _mesh(design: Design, psi: NDArray[np.float64], sign: int, n_grid: int, cs: CsCurve | None,
          grid: FlankGrid | None = None) -> _Mesh:  # fmt: skip
    # the backlash's own grid of the one clearance (without its refined minimum, unused here)
    if grid is None:
        grid = flank_grid(design, cs_curve(design) if cs is None else cs, n_grid)
    else:
        grid = grid.checked(design, cs, n_grid)
    grid_phi, j_right, u_right = grid.phi, grid.j_mm, grid.u_mm
    kin = kinematics(design)
    fs = grid.outline
    xy_nodes, n_nodes = grid.nodes
    z1 = kin.z1
    phi, lobe = _positions(z1, kin.z2, tuple(float(v) for v in psi))
    # the left flank of a tooth at φ is the right flank of the mirrored tooth at −φ (SPEC §2)
    p = phi if sign > 0 else -phi
    # the two lobes' teeth of an even ring sit alike (tooth k + z1/2 at φ_k + π): one lobe's
    # teeth are computed and copied to the other; only the teeth in the window
    n_c = z1 // 2 if z1 % 2 == 0 else z1
    pc = p[:, :n_c]
    inside_c = (pc >= grid_phi[0]) & (pc <= grid_phi[-1])
    q = pc[inside_c]
    g_q = np.interp(q, grid_phi, j_right)
    # the nearest FS point of the grid position nearest to each tooth, posed at the tooth's own
    # φ1 (its φ is q: the pose needs no arc length; μ = atan(−r'/r) by its cosine and sine)
    k = np.clip(np.searchsorted(grid_phi, q), 1, len(grid_phi) - 1)
    k = np.where(np.abs(grid_phi[k - 1] - q) < np.abs(grid_phi[k] - q), k - 1, k)
    u = u_right[k]
    phi1_q = _phi1_at(kin, grid, q)
    jet = kin.curve.jet(phi1_q)
    r, r1 = jet[0], jet[1]
    rho = np.hypot(r, r1)
    cmu, smu = r / rho, -r1 / rho
    gamma = phi1_q - kin.ratio * q
    cg, sg = np.cos(gamma), np.sin(gamma)
    cb, sb = cg * cmu - sg * smu, sg * cmu + cg * smu  # β = γ + μ
    n1 = n_nodes[k]
    arm_q = _arm_of(kin, phi1_q, jet, xy_nodes[k], n1, (cg, sg), (cb, sb))
    tip = fs.breaks[-2]  # start of the tip land = the tip corner A, s = 0 (SPEC §3)
    # the CS pushes the tooth along −n; the part along the tooth's axis ŷ1 = (sin β, cos β) in S2
    # (the deformed neutral curve's normal, SPEC §4) presses the rim onto the WG (.bearing)
    push_q = -n1[:, 1:2] * np.stack([sb, cb], axis=-1)

    def spread(values: NDArray[np.float64], fill: float) -> NDArray[np.float64]:
        out = np.full((*pc.shape, *values.shape[1:]), fill)
        out[inside_c] = values
        return out if n_c == z1 else np.concatenate([out, out], axis=1)

    raw = float(g_q.min()) if q.size else math.inf
    gap = spread(np.maximum(g_q, 0.0), np.inf)
    phi1, arm, push = spread(phi1_q, 0.0), spread(arm_q, 0.0), spread(push_q, 0.0)
    s = spread(np.clip(tip - u, 0.0, fs.tooth.length), 0.0)
    return _Mesh(phi, phi1, gap, arm, s, raw, push, lobe, n_c < z1)


# --------------------------------------------------------------------------- the contact solve
@dataclass(frozen=True)
class _Breakpoints:
    """The contact solve's rows sorted once: breakpoints θ_j = g/a ascending, the cumulative slope
    K and intercept B after each, and the torque M_j at each (teeth before it loaded), (W, Z)."""

    K: NDArray[np.float64]
    B: NDArray[np.float64]
    M: NDArray[np.float64]


def _breakpoints(gap: NDArray[np.float64], arm: NDArray[np.float64], comp: NDArray[np.float64]) -> _Breakpoints:
    ok = (arm > 0) & np.isfinite(gap)
    W, Z = gap.shape
    brk = np.full(gap.shape, np.inf)
    brk[ok] = gap[ok] / arm[ok]
    # each row's teeth in the order they close; their slopes a²/c and intercepts g·a/c summed
    flat = (np.argsort(brk, axis=1) + Z * np.arange(W)[:, None]).ravel()
    brk = brk.ravel()[flat].reshape(W, Z)
    on = np.isfinite(brk)
    a = np.where(on, arm.ravel()[flat].reshape(W, Z), 0.0)
    ac = a / comp.ravel()[flat].reshape(W, Z)
    K = np.cumsum(a * ac, axis=1)  # slope added at the breakpoint, N·mm/rad
    B = np.cumsum(np.where(on, gap.ravel()[flat].reshape(W, Z), 0.0) * ac, axis=1)  # intercept, N·mm
    if not np.all(K[:, -1] > 0):
        raise ParameterError("design", "no tooth can carry load", "a design whose loaded flanks close under torque")
    # torque at each breakpoint with the teeth before it loaded: M_j = K_{j−1}·θ_j − B_{j−1}
    M = np.full(gap.shape, np.inf)
    M[:, 1:] = np.where(on[:, 1:], K[:, :-1] * np.where(on[:, 1:], brk[:, 1:], 0.0) - B[:, :-1], np.inf)
    M[:, 0] = np.where(on[:, 0], 0.0, np.inf)
    return _Breakpoints(K, B, M)


def _theta_of(bp: _Breakpoints, torque_Nmm: NDArray[np.float64]) -> NDArray[np.float64]:
    """θ (W, N) at torques (N,) ≥ 0 from the sorted rows: the last breakpoint at or below T."""
    W, Z = bp.K.shape
    if W * Z * torque_Nmm.size <= 1 << 20:  # all rows at once
        j = np.maximum((bp.M[:, :, None] <= torque_Nmm[None, None, :]).sum(axis=1) - 1, 0)  # (W, N)
        rows = np.arange(W)[:, None]
        theta = (torque_Nmm[None, :] + bp.B[rows, j]) / bp.K[rows, j]
    else:
        theta = np.empty((W, torque_Nmm.size))
        for w in range(W):  # one searchsorted per WG angle
            jw = np.maximum(np.searchsorted(bp.M[w], torque_Nmm, side="right") - 1, 0)
            theta[w] = (torque_Nmm + bp.B[w, jw]) / bp.K[w, jw]
    theta[:, torque_Nmm == 0] = 0.0  # no torque, no wind-up (inside any backlash)
    return theta


def _solve(gap: NDArray[np.float64], arm: NDArray[np.float64], comp: NDArray[np.float64],
           torque_Nmm: NDArray[np.float64]) -> NDArray[np.float64]:  # fmt: skip
    """θ ≥ 0 (rad) with Σ max(0, a θ − g)·a/c = T for each row (W, Z) and each torque (N,) ≥ 0:
    (W, N).  Exact: Σ is linear between the sorted breakpoints g/a."""
    return _theta_of(_breakpoints(gap, arm, comp), torque_Nmm)


def _loads(gap, arm, comp, theta):
    """F_k = max(0, a_k θ − g_k)/c_k (N), (W, Z) for θ (W,)."""
    # outside the window gap = +inf and arm = 0: a·θ − g = −inf, no load (no inf − inf: θ is finite)
    return np.where(arm > 0, np.maximum(0.0, arm * theta[:, None] - gap) / comp, 0.0)


@dataclass(frozen=True)
class CappedLoads:
    """:meth:`LoadSharing.capped`: the teeth (rows, cols) that can carry load up to ``cap_Nm``,
    their arms, gaps and compliances, and the first columns of the solve's sorted rows that
    torques up to the cap reach.  :meth:`loads` equals ``loads_at(T)[rows, cols]`` for T ≤ cap,
    and every other tooth carries nothing there."""

    cap_Nm: float
    rows: NDArray[np.intp]
    cols: NDArray[np.intp]
    a: NDArray[np.float64]
    g: NDArray[np.float64]
    c: NDArray[np.float64]
    K: NDArray[np.float64]
    B: NDArray[np.float64]
    M: NDArray[np.float64]

    def loads(self, torque_Nm: float) -> NDArray[np.float64]:
        """F (N) of the kept teeth at |T| ≤ the cap (N·m, a plain float: no validation)."""
        T = abs(torque_Nm) * 1e3
        if T > self.cap_Nm * 1e3 * (1 + 1e-12):
            raise ParameterError("torque_Nm", torque_Nm, f"a torque up to the cap, {self.cap_Nm:g} N·m")
        if T == 0:
            return np.zeros(self.a.shape)
        j = np.maximum((self.M <= T).sum(axis=1) - 1, 0)
        w = np.arange(self.K.shape[0])
        theta = (T + self.B[w, j]) / self.K[w, j]
        return np.maximum(0.0, self.a * theta[self.rows] - self.g) / self.c


# --------------------------------------------------------------------------- validation
def _torque(value: Any, name: str = "torque_Nm") -> float:
    return real_number(value, name, -1e9, 1e9)


def _compliance(compliance, comp_of: str, design: Design, E_MPa: float, mesh: _Mesh) -> tuple[NDArray[np.float64], str]:
    if compliance is None:
        return _checked_compliance(default_compliance(design, E_MPa), mesh.gap.shape), "ISO 6336-1 c' (default)"
    if callable(compliance):
        if comp_of not in ("phi1", "s"):
            raise ParameterError(
                "compliance_of", comp_of, "'phi1' (rad, the tooth's position) or 's' (mm, along the flank)"
            )
        arg = mesh.phi1 if comp_of == "phi1" else mesh.s
        inside = np.isfinite(mesh.gap)
        out = np.ones_like(mesh.gap)
        if inside.any():
            out[inside] = _checked_compliance(compliance(arg[inside]), (int(inside.sum()),))
        return out, f"callable of {comp_of}"
    if isinstance(compliance, bool):
        raise ParameterError("compliance", compliance, "None, a positive number (mm/N) or a callable")
    try:
        value = float(compliance)
    except (TypeError, ValueError):
        raise ParameterError("compliance", compliance, "None, a positive number (mm/N) or a callable") from None
    return _checked_compliance(value, mesh.gap.shape), f"constant {value:.6g} mm/N"


# --------------------------------------------------------------------------- results
@dataclass(frozen=True)
class LoadSharing:
    """Load sharing at one output torque at W WG angles (module docstring).

    torque_Nm : the output torque (sign: T > 0 loads the right flanks)
    psi : (W,) WG angles, rad (over a revolution, or over one tooth phase period: ``settings["psi_span"]``)
    phi : (W, z1) tooth angles φ_k(ψ), rad (SPEC §2, folded into one lobe)
    gap_mm : (W, z1) unloaded clearance of the loaded flank (0 where the CS interferes; +inf
        outside the engagement window)
    arm_mm : (W, z1) closing rate per radian of wind-up (the lever arm), mm/rad
    compliance_mm_per_N : (W, z1) tooth-pair normal compliance
    load_N : (W, z1) normal tooth load F_k ≥ 0
    theta_rad : (W,) output wind-up θ(T) (sign of T)
    n_loaded : (W,) teeth carrying load
    settings : everything that produced it
    wg_push : (W, z1, 2) the force a unit tooth load puts on the WG, (n·ŷ1)·(−ŷ1) in S2 (the
        mirror image for T < 0); None where not known (:mod:`swgcad.strength.bearing`)
    lobe : (W, z1) the WG lobe (0, 1) each tooth sits on; None where not known
    """

    torque_Nm: float
    psi: NDArray[np.float64]
    phi: NDArray[np.float64]
    gap_mm: NDArray[np.float64]
    arm_mm: NDArray[np.float64]
    compliance_mm_per_N: NDArray[np.float64]
    load_N: NDArray[np.float64]
    theta_rad: NDArray[np.float64]
    n_loaded: NDArray[np.int64]
    settings: Mapping[str, Any] = field(default_factory=dict)
    wg_push: NDArray[np.float64] | None = None
    lobe: NDArray[np.int8] | None = None

    def __post_init__(self) -> None:
        freeze(self)

    @property
    def max_load_N(self) -> float:
        return float(self.load_N.max())

    def loads_at(self, torque_Nm: float) -> NDArray[np.float64]:
        """The tooth loads (W, z1), N, at another output torque on the same flanks: these gaps,
        arms and compliances solved again (exact, as :meth:`max_load_at`)."""
        return _loads(self.gap_mm, self.arm_mm, self.compliance_mm_per_N, self.tooth_wind_up(torque_Nm))

    def tooth_wind_up(self, torque_Nm: float) -> NDArray[np.float64]:
        """|θ| (W,), rad, of the teeth alone (no series compliance) at another output torque on
        the same flanks: the solve's sorted breakpoints read at that torque (exact, µs)."""
        T = self._same_flanks(torque_Nm)
        return _theta_of(self._breakpoints, np.array([T * 1e3]))[:, 0]

    def capped(self, cap_Nm: float) -> CappedLoads:
        """The teeth that can carry load at torques up to ``cap_Nm`` on these flanks, as flat
        arrays, for the loads at many torques ≤ the cap at µs each (the bearing's rating)."""
        cap = self._same_flanks(cap_Nm)
        bp = self._breakpoints
        theta = _theta_of(bp, np.array([cap * 1e3]))[:, 0]
        ok = (self.arm_mm > 0) & np.isfinite(self.gap_mm)
        keep = ok & (self.gap_mm <= self.arm_mm * theta[:, None])
        rows, cols = np.nonzero(keep)
        n = max(1, int((bp.M <= cap * 1e3).sum(axis=1).max()))
        return CappedLoads(cap, rows, cols, self.arm_mm[keep], self.gap_mm[keep], self.compliance_mm_per_N[keep],
                           bp.K[:, :n], bp.B[:, :n], bp.M[:, :n])  # fmt: skip

    @cached_property
    def _breakpoints(self) -> _Breakpoints:
        """The solve's sorted rows, once per load sharing (:meth:`loads_at` is then µs)."""
        return _breakpoints(self.gap_mm, self.arm_mm, self.compliance_mm_per_N)

    def _same_flanks(self, torque_Nm: Any) -> float:
        T = _torque(torque_Nm)
        if T != 0 and (T > 0) != (self.torque_Nm >= 0):
            raise ParameterError("torque_Nm", torque_Nm, f"a torque of the sign of this load sharing's "
                                 f"({self.torque_Nm:g} N·m): the other sign loads the other flanks")  # fmt: skip
        return abs(T)

    def max_load_at(self, torque_Nm: float) -> float:
        """The largest tooth load over these WG angles at another output torque on the same
        flanks, N: these gaps, arms and compliances solved again (exact).  It grows more slowly
        than the torque wherever teeth with a small clearance close as the torque grows."""
        return float(self.loads_at(torque_Nm).max())

    def torque_at_max_load(self, load_N: float) -> float:
        """The smallest output torque |T| (N·m) at which the largest tooth load over these WG
        angles reaches ``load_N``: the exact inverse of :meth:`max_load_at`.  At each WG
        angle the tooth that reaches the load first sets the wind-up, θ_w = min_k (g_k + c_k·F)/a_k,
        and T_w = Σ_k max(0, a_k·θ_w − g_k)·a_k/c_k; the drive's is the smallest over ψ."""
        F = real_number(load_N, "load_N", 0.0, 1e12)
        ok = (self.arm_mm > 0) & np.isfinite(self.gap_mm)
        a = np.where(ok, self.arm_mm, 1.0)
        g = np.where(ok, self.gap_mm, 0.0)
        c = self.compliance_mm_per_N
        theta = np.where(ok, (g + c * F) / a, np.inf).min(axis=1)  # (W,)
        if not np.all(np.isfinite(theta)):  # as the solve: every WG angle needs a tooth that can
            raise ParameterError("design", "no tooth can carry load", "a design whose loaded flanks close under torque")
        T_w = np.where(ok, np.maximum(0.0, a * theta[:, None] - g) * a / c, 0.0).sum(axis=1)
        return float(T_w.min()) * 1e-3

    @property
    def torque_check_Nm(self) -> NDArray[np.float64]:
        """Σ F_k·a_k per WG angle, N·m (equals T)."""
        return np.sign(self.torque_Nm) * (self.load_N * self.arm_mm).sum(axis=1) * 1e-3

    def as_dict(self) -> dict[str, Any]:
        return {"torque_Nm": self.torque_Nm, "max_load_N": self.max_load_N,
                "n_loaded_min": int(self.n_loaded.min()), "n_loaded_max": int(self.n_loaded.max()),
                "theta_mean_arcsec": float(np.mean(self.theta_rad)) * 180 / math.pi * 3600, **self.settings}  # fmt: skip


PSI_SPANS = ("revolution", "pitch")


def phase_period(design: Design) -> float:
    """The WG angle (rad) after which the teeth, folded onto the two lobes, sit as before: ψ + 2π/z2
    moves every tooth one FS pitch on (SPEC §2); with an odd z1 the two lobes' teeth interleave, so
    ψ + π/z2 already does."""
    g = design.gear
    return (2 * math.pi if g.z_flex % 2 == 0 else math.pi) / g.z_circ


def wg_angles(design: Design, n_psi: int, span: str = "revolution") -> NDArray[np.float64]:
    """``n_psi`` WG angles (rad) evenly over a revolution or over one tooth phase period
    (:func:`phase_period`, ``span="pitch"``; :data:`PSI_SPANS`)."""
    if span not in PSI_SPANS:
        raise ParameterError("psi_span", span, "revolution or pitch")
    n = check_count("n_psi", n_psi, 1, 100_000)
    period = 2 * math.pi if span == "revolution" else phase_period(design)
    return np.linspace(0.0, period, n, endpoint=False)


def load_sharing(design: Design, torque_Nm: float, compliance: float | Callable[[NDArray[np.float64]], ArrayLike] | None = None,
                 *, compliance_of: str = "phi1", n_psi: int = 36, E_MPa: float = E_STEEL_MPA, n_grid: int | None = None,
                 series_compliance_rad_per_Nm: float = 0.0, cs: CsCurve | None = None,
                 psi_span: str = "revolution", grid: FlankGrid | None = None) -> LoadSharing:  # fmt: skip
    """Tooth loads, loaded teeth and wind-up of ``design`` at the output torque ``torque_Nm``.

    Parameters
    ----------
    design : the drive (its analysis settings name the CS and the mappings, as for the backlash)
    torque_Nm : output torque, N·m; its sign picks the loaded flank set (right for T > 0)
    compliance : tooth-pair normal compliance (FS tooth + CS tooth + rim), mm/N: None for the
        ISO 6336-1 estimate (:func:`default_compliance`), a positive number, or a callable of the
        teeth's positions (``compliance_of="phi1"``: φ1, rad, (N,)) or of the contact point's
        flank arc length from the tip (``"s"``: mm, (N,)) returning (N,) mm/N; for T < 0 the
        left flanks are read as the mirrored right flanks, so φ1 is the mirror tooth's (−φ1).
        A per-width FE curve c(s) (:func:`swgcad.strength.fe.compliance_curve`, FS and CS) enters
        as ``lambda s: (c_fs(s) + c_cs(s)) / face_width_mm`` with ``compliance_of="s"``
    n_psi : WG angles (≥ 1), evenly spread over ``psi_span``
    E_MPa : Young's modulus for the default compliance
    n_grid : tooth positions over the engagement window the clearance is computed on (default
        721, or the size of ``grid``)
    series_compliance_rad_per_Nm : a torsional compliance in series with the teeth (the FS cup's
        torsion, the output flange, …), added to θ as T·c; 0 by default (teeth only)
    cs : the circular spline (default: the one the design's analysis settings name)
    psi_span : "revolution" (default: ψ over 2π, for the loads against ψ) or "pitch" (ψ over one
        CS pitch 2π/z2, π/z2 for an odd z1 (:func:`phase_period`), after which the ring's teeth
        sit as before: every WG angle is a distinct tooth phase, which is what the largest tooth
        load needs — over a revolution, 12 or 36 angles of a z2 = 162 drive see only two phases
        and the largest load came out up to 4 % low)
    grid : the :func:`~swgcad.analysis.backlash.flank_grid` of this design (against ``cs``, if
        given) on ``n_grid`` positions, if already computed — the backlash's own (the
        optimizer's objective computes one for both); a grid of another design, CS or size is
        refused
    """
    T = _torque(torque_Nm)
    c_series = real_number(series_compliance_rad_per_Nm, "series_compliance_rad_per_Nm", 0.0, 1.0)
    n_psi = check_count("n_psi", n_psi, 1, 100_000)
    if n_grid is None:
        n_grid = 721 if grid is None else grid.n_grid
    n_grid = check_count("n_grid", n_grid, 21, 100_001)
    sign = 1 if T >= 0 else -1
    psi = wg_angles(design, n_psi, psi_span)
    mesh = _mesh(design, psi, sign, n_grid, cs, grid)
    comp, comp_label = _compliance(compliance, compliance_of, design, E_MPa, mesh)
    if mesh.paired and np.array_equal(comp[:, : comp.shape[1] // 2], comp[:, comp.shape[1] // 2 :]):
        # the two lobes' teeth alike: each carries half the torque, θ(T) = θ_half(T/2) exactly
        h = comp.shape[1] // 2
        half = _breakpoints(mesh.gap[:, :h], mesh.arm[:, :h], comp[:, :h])
        bp = _Breakpoints(2 * half.K, 2 * half.B, 2 * half.M)
    else:
        bp = _breakpoints(mesh.gap, mesh.arm, comp)
    theta = _theta_of(bp, np.array([abs(T) * 1e3]))[:, 0]
    F = _loads(mesh.gap, mesh.arm, comp, theta)
    settings = {**_settings(design, mesh, comp_label, E_MPa, n_psi, n_grid, sign),
                "series_compliance_rad_per_Nm": c_series, "psi_span": psi_span}  # fmt: skip
    out = LoadSharing(T, psi, mesh.phi, mesh.gap, mesh.arm, comp, F, sign * theta + T * c_series, (F > 0).sum(axis=1),
                      settings, mesh.push, mesh.lobe)  # fmt: skip
    out.__dict__["_breakpoints"] = bp  # the solve's sorted rows, kept for loads_at (cached_property's slot)
    return out


def _settings(design, mesh, comp_label, E_MPa, n_psi, n_grid, sign) -> dict[str, Any]:
    kin = kinematics(design)
    return {
        "model": "independent tooth springs on the unloaded clearance, first order in the wind-up (swgcad.strength.loadshare)",
        "loaded_flank": "right" if sign > 0 else "left",
        "wind_up": "teeth moved along the WG-fixed neutral curve, CS held",
        "compliance": comp_label,
        "E_MPa": float(E_MPa),
        "cs_definition": design.analysis.cs_definition,
        "flank_allowance_um": design.analysis.flank_allowance_um,
        "evaluation_mapping": kin.mapping,
        "evaluation_wg_shape": kin.curve.shape,
        "n_psi": n_psi,
        "n_grid": n_grid,
        "min_gap_um": mesh.raw_min_gap * 1e3,
        "gaps_below_zero": "taken as zero (no preload)",
    }


@dataclass(frozen=True)
class StiffnessCurve:
    """Wind-up θ(T) over a range of output torques, per WG angle.

    torques_Nm : (N,) the torques (any signs)
    psi : (W,) WG angles, rad
    theta_rad : (W, N) wind-up at each WG angle and torque (sign of T; includes the backlash
        the loaded flanks close first)
    backlash_rad : (2,) the free angle each way before the first contact, right / left,
        averaged over ψ (θ at T → 0±)
    n_loaded : (W, N) teeth carrying load
    lost_motion_arcsec : θ(+t) − θ(−t) at t = ``lost_motion_torque_Nm`` (4 % of rated), mean
        over ψ and max
    """

    torques_Nm: NDArray[np.float64]
    psi: NDArray[np.float64]
    theta_rad: NDArray[np.float64]
    backlash_rad: NDArray[np.float64]
    n_loaded: NDArray[np.int64]
    lost_motion_torque_Nm: float
    lost_motion_arcsec: float
    lost_motion_max_arcsec: float
    settings: Mapping[str, Any] = field(default_factory=dict)
    _rows: tuple[Any, ...] = field(default=(), repr=False, compare=False)

    def __post_init__(self) -> None:
        freeze(self)

    @property
    def theta_mean_rad(self) -> NDArray[np.float64]:
        """(N,) θ(T) averaged over the WG angles."""
        return self.theta_rad.mean(axis=0)

    def theta_at(self, torque_Nm: ArrayLike) -> NDArray[np.float64]:
        """Exact θ (rad), averaged over ψ, at any torques (N·m) — not an interpolation."""
        T = np.atleast_1d(np.asarray(torque_Nm, dtype=float))
        if not np.all(np.isfinite(T)):
            raise ParameterError("torque_Nm", torque_Nm, "finite torques, N·m")
        return _theta(self._rows, T).mean(axis=0)


def _theta(rows, T: NDArray[np.float64]) -> NDArray[np.float64]:
    """θ (W, N) at torques T (N,) from the (gap, arm, compliance) of each direction and the
    series compliance (rows = (right, left, c_series))."""
    out = np.zeros((rows[0][0].shape[0], T.size))
    for sign, (gap, arm, comp) in zip((1, -1), rows[:2]):
        sel = (T > 0) if sign > 0 else (T < 0)
        if sel.any():
            out[:, sel] = sign * _solve(gap, arm, comp, np.abs(T[sel]) * 1e3)
    return out + rows[2] * T[None, :]


def stiffness_curve(design: Design, torques_Nm: ArrayLike, compliance=None, *, compliance_of: str = "phi1",
                    rated_torque_Nm: float | None = None, n_psi: int = 36, E_MPa: float = E_STEEL_MPA,
                    n_grid: int = 721, series_compliance_rad_per_Nm: float = 0.0,
                    cs: CsCurve | None = None) -> StiffnessCurve:  # fmt: skip
    """θ(T) of ``design`` at the output torques ``torques_Nm`` (N·m, (N,), either sign), and the
    lost motion at ±4 % of ``rated_torque_Nm`` (default: 4 % of the largest |T| asked).

    The same contact model as :func:`load_sharing` (and its keywords), both flank sets solved
    once each.
    """
    try:
        T = np.atleast_1d(np.asarray(torques_Nm, dtype=float))
    except (TypeError, ValueError):
        raise ParameterError("torques_Nm", torques_Nm, "finite torques, N·m") from None
    if T.ndim != 1 or T.size == 0 or not np.all(np.isfinite(T)) or np.any(np.abs(T) > 1e9):
        raise ParameterError("torques_Nm", torques_Nm, "a non-empty 1-D array of finite torques, N·m")
    t_rated = (
        float(np.max(np.abs(T)))
        if rated_torque_Nm is None
        else real_number(rated_torque_Nm, "rated_torque_Nm", 0.0, 1e9, lo_open=True)
    )
    if t_rated <= 0:
        raise ParameterError("torques_Nm", torques_Nm, "at least one non-zero torque (or give rated_torque_Nm)")
    n_psi = check_count("n_psi", n_psi, 1, 100_000)
    n_grid = check_count("n_grid", n_grid, 21, 100_001)
    c_series = real_number(series_compliance_rad_per_Nm, "series_compliance_rad_per_Nm", 0.0, 1.0)
    psi = np.linspace(0.0, 2 * math.pi, n_psi, endpoint=False)
    rows, labels, meshes = [], [], []
    grid = flank_grid(design, cs_curve(design) if cs is None else cs, n_grid)  # one clearance for both flank sets
    for sign in (1, -1):
        mesh = _mesh(design, psi, sign, n_grid, cs, grid)
        comp, label = _compliance(compliance, compliance_of, design, E_MPa, mesh)
        rows.append((mesh.gap, mesh.arm, comp))
        labels.append(label)
        meshes.append(mesh)
    rows_t: tuple[Any, ...] = (*rows, c_series)
    theta = _theta(rows_t, T)
    n_loaded = np.zeros(theta.shape, dtype=np.int64)
    for i, t in enumerate(T):
        if t != 0:
            gap, arm, comp = rows_t[0 if t > 0 else 1]
            teeth_only = np.abs(theta[:, i]) - abs(t) * c_series
            n_loaded[:, i] = (_loads(gap, arm, comp, teeth_only) > 0).sum(axis=1)
    tiny = 1e-9 * t_rated
    free = _theta(rows_t, np.array([tiny, -tiny]))  # the backlash each way (θ at T → 0±)
    t_lm = 0.04 * t_rated
    lm = _theta(rows_t, np.array([t_lm, -t_lm]))
    span = (lm[:, 0] - lm[:, 1]) * 180 / math.pi * 3600
    settings = {**_settings(design, meshes[0], labels[0], E_MPa, n_psi, n_grid, 1), "loaded_flank": "both (sign of T)",
                "rated_torque_Nm": t_rated, "lost_motion": "θ(+0.04·T_rated) − θ(−0.04·T_rated), backlash included",
                "min_gap_left_um": meshes[1].raw_min_gap * 1e3, "series_compliance_rad_per_Nm": c_series}  # fmt: skip
    return StiffnessCurve(T, psi, theta, np.abs(free).mean(axis=0), n_loaded, t_lm, float(span.mean()),
                          float(span.max()), settings, rows_t)  # fmt: skip


@dataclass(frozen=True)
class CatalogueStiffness:
    """The catalogue's three-slope fit of θ(T) (Harmonic Drive convention): K1 over 0..T1, K2
    over T1..T2, K3 above T2 (to T3, the largest positive torque of the curve); N·m/rad.  θ is
    counted from the first contact (the backlash is the lost motion's business, not K's)."""

    T1_Nm: float
    T2_Nm: float
    T3_Nm: float
    K1_Nm_per_rad: float
    K2_Nm_per_rad: float
    K3_Nm_per_rad: float
    theta1_rad: float
    theta2_rad: float

    def as_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def catalogue_stiffness(
    curve: StiffnessCurve, T1_Nm: float, T2_Nm: float, T3_Nm: float | None = None
) -> CatalogueStiffness:
    """K1, K2, K3 of ``curve`` for the catalogue's limit torques T1 < T2 (< T3, default the
    curve's largest torque), N·m, positive (right flanks).  Harmonic Drive's catalogues give
    T1, T2 per size (size 20: 7 and 25 N·m, :data:`CATALOGUE_CSF_20_100`)."""
    T1 = real_number(T1_Nm, "T1_Nm", 0.0, 1e9, lo_open=True)
    T2 = real_number(T2_Nm, "T2_Nm", T1, 1e9, lo_open=True)
    t_max = float(np.max(curve.torques_Nm))
    T3 = t_max if T3_Nm is None else real_number(T3_Nm, "T3_Nm", T2, 1e9, lo_open=True)
    if not T3 > T2:
        raise ParameterError("T3_Nm", T3, f"a torque above T2 = {T2:g} N·m (the curve reaches {t_max:g} N·m)")
    th0 = float(curve.backlash_rad[0])
    th1, th2, th3 = (float(v) - th0 for v in curve.theta_at([T1, T2, T3]))
    return CatalogueStiffness(T1, T2, T3, T1 / th1, (T2 - T1) / (th2 - th1), (T3 - T2) / (th3 - th2), th1, th2)
