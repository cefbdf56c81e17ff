"""The conjugate circular-spline profile (SPEC.md §5, §6): the roots of the meshing equation
(:mod:`swgcad.meshing.roots`, re-exported here) mapped to S2, kept where they lie on the boundary
of the region the tooth sweeps, completed by the corner trajectories.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..geometry._frozen import freeze
from ..geometry.frames import invert_pose, polar_point, rotate_cw
from ..geometry.profile import FlexTooth, flex_tooth
from ..params import Design
from ..tolerances import BOUNDARY_TOL_M, PAPER_MODULE_MM
from .kinematics import Kinematics, kinematics
from .roots import ROOT_TOL_RAD, Roots, find_roots, meshing_function

__all__ = ["ROOT_TOL_RAD", "BOUNDARY_TOL_MM", "covering_depth", "max_covering_depth", "Roots", "find_roots", "meshing_function", "CircularSpline",
           "ConjugateZone", "solve", "cs_radii"]  # fmt: skip

BOUNDARY_TOL_MM = BOUNDARY_TOL_M * PAPER_MODULE_MM
"""The module-scaled tolerance :data:`swgcad.tolerances.BOUNDARY_TOL_M`·m that the solve uses, at
the paper's m = 0.35 (1.05 nm; kept for old callers)."""


# --------------------------------------------------------------------------- CS geometry
def cs_radii(design: Design) -> tuple[float, float]:
    """(r_a2, r_f2): CS tip and root radii, h_a2 = h_a, h_f2 = h_a + u0 − m(z2−z1)/2 + c*·m (SPEC §6)."""
    g = design.gear
    h_a = design.h_a
    h_f2 = h_a + (design.u0 - g.module_mm * (g.z_circ - g.z_flex) / 2) + design.tooth.clearance * g.module_mm
    return g.r2 - h_a, g.r2 + h_f2


def covering_depth(kin: Kinematics, tooth: FlexTooth, P: NDArray[np.float64], poses: NDArray[np.float64]):
    """How deep (mm, along x1 in S1) each S2 point lies inside the tooth
    posed at each φ1 of ``poses``: shape (len(P), len(poses)); negative = outside.

    ``poses`` is (K,) for the same poses for every point, or (len(P), K).  Below the root
    corner the flank is extended vertically at x_D (the root land is wider still).
    """
    beta, ox, oy = kin.pose(poses)
    q = invert_pose(P[:, None, :], beta, ox, oy)  # (len(P), K, 2) in S1
    x, y = q[..., 0], q[..., 1]
    g = tooth.geometry
    w = tooth.half_width(np.clip(y, g.D[1], g.A[1]))
    return np.where(y <= g.A[1], w - np.abs(x), -np.inf)  # the tooth is symmetric


def max_covering_depth(kin: Kinematics, tooth: FlexTooth, P: NDArray[np.float64], lo: float, hi: float,
                       n_grid: int = 2000, n_refine: int = 4) -> NDArray[np.float64]:  # fmt: skip
    """Maximum over φ1 ∈ [lo, hi] of :func:`covering_depth` for each point: a dense pose grid,
    then a local zoom around the best pose.  Independent of the meshing equation: used to
    check it (SPEC.md §5).  (len(P),) mm."""
    grid = np.linspace(lo, hi, n_grid)
    dmax = np.full(len(P), -np.inf)
    center = np.zeros(len(P))
    for chunk in np.array_split(np.arange(len(P)), max(1, len(P) * n_grid // 2_000_000)):
        D = covering_depth(kin, tooth, P[chunk], grid)
        best = np.argmax(D, axis=1)
        dmax[chunk] = D[np.arange(chunk.size), best]
        center[chunk] = grid[best]
    step = (hi - lo) / (n_grid - 1)
    for _ in range(n_refine):
        loc = center[:, None] + step * np.linspace(-1, 1, 9)
        D2 = covering_depth(kin, tooth, P, loc)  # each point at its own 9 poses
        k = np.argmax(D2, axis=1)
        dmax = np.maximum(dmax, D2[np.arange(len(P)), k])
        center = loc[np.arange(len(P)), k]
        step /= 4
    return dmax


def _monotone_pieces(R: NDArray[np.float64], gap: NDArray[np.bool_]) -> list[slice]:
    """Split a sampled curve into runs with monotone R, also breaking where ``gap`` (len-1) is set."""
    d = np.sign(np.diff(R))
    turn = np.nonzero(np.r_[False, d[1:] * d[:-1] < 0] & ~gap)[0]  # sample turn+1 is an extremum
    hole = np.nonzero(gap)[0]
    pieces, start = [], 0
    for k, kind in sorted([(int(t) + 1, "turn") for t in turn] + [(int(h) + 1, "gap") for h in hole]):
        pieces.append(slice(start, k + 1 if kind == "turn" else k))  # a turning sample ends one piece
        start = k  # ... and starts the next, so the segment across the turn is kept
    pieces.append(slice(start, len(R)))
    return [p for p in pieces if p.stop - p.start >= 1]


def _outermost(R: NDArray[np.float64], curves: list[tuple[NDArray[np.float64], NDArray[np.float64]]]):
    """Θ_right(R): the largest polar angle any of the ``curves`` (R, Θ arrays, each monotone in
    R) reaches at each radius in ``R``; −inf where none covers that radius."""
    out = np.full(R.shape, -np.inf)
    for Rc, Tc in curves:
        if Rc.size == 1:
            continue
        order = np.argsort(Rc)
        Rs, Ts = Rc[order], Tc[order]
        inside = (R >= Rs[0]) & (R <= Rs[-1])
        if inside.any():
            out[inside] = np.maximum(out[inside], np.interp(R[inside], Rs, Ts))
    return out


def _pose_window(kin: Kinematics, tooth: FlexTooth, r_tip: float) -> tuple[float, float]:
    """φ1 range outside which no point of the posed tooth can reach the CS tip circle.

    |M21·p| ≤ r(φ1) + |p| for every tooth point p, so poses with r(φ1) + max|p| < r_tip are out.
    """
    g = tooth.geometry
    reach = max(math.hypot(*g.A), math.hypot(*g.D), math.hypot(*g.B), math.hypot(*g.C))
    phi = np.linspace(0.0, math.pi / 2, 2049)
    ok = kin.curve.r(phi) + reach >= r_tip
    if not ok.any():
        return 0.0, 0.0
    last = int(np.nonzero(ok)[0].max())
    hi = float(phi[min(last + 1, len(phi) - 1)])
    return -hi, hi


def _corner_trajectories(kin: Kinematics, tooth: FlexTooth, lo: float, hi: float, n: int = 4001):
    """Trajectories in S2 of A, D (where the flank ends) and B, C (where its curvature jumps, so
    the roots jump too): (4·n, 2) points and their runs monotone in R as (R, Θ) curves."""
    g = tooth.geometry
    poses = np.linspace(lo, hi, n)
    Q = kin.transform(poses[None, :], np.asarray([g.A, g.B, g.C, g.D])[:, None, :])  # (4, n, 2)
    curves = []
    for q in Q:
        Rq, Tq = np.hypot(q[:, 0], q[:, 1]), np.arctan2(q[:, 0], q[:, 1])
        curves += [(Rq[sl], Tq[sl]) for sl in _monotone_pieces(Rq, np.zeros(len(Rq) - 1, bool))]
    return Q.reshape(-1, 2), curves


def _on_boundary(roots: Roots, P, in_window, corner_curves: list, btol: float):
    """Which in-window conjugate points lie on the boundary of the swept region (SPEC.md §5).

    At each radius R the right CS flank is the largest polar angle Θ the right FS flank reaches
    over all poses.  That maximum is attained at an envelope point (a root of the meshing
    equation, any branch) or on the trajectory of A, B, C or D.  So the boundary is the
    outermost of every branch curve (split into runs monotone in R) and those trajectories.
    A point is on it if within ``btol`` (BOUNDARY_TOL_M·m).

    Returns (valid mask over the in-window points, all curves used).
    """
    R = np.hypot(P[:, 0], P[:, 1])
    T = np.arctan2(P[:, 0], P[:, 1])
    curves = list(corner_curves)
    for br in np.unique(roots.branch):
        idx = np.nonzero(roots.branch == br)[0]  # ordered by s
        gap = np.diff(roots.index[idx]) > 1
        for sl in _monotone_pieces(R[idx], gap):
            curves.append((R[idx][sl], T[idx][sl]))
    Rw, Tw = R[in_window], T[in_window]
    valid = Rw * (_outermost(Rw, curves) - Tw) <= btol
    return valid, curves


def _corner_fill(Q, curves: list, flank: NDArray[np.float64], r_tip: float, r_root: float,
                 btol: float) -> NDArray[np.float64]:  # fmt: skip
    """Points of the A/B/C/D trajectories ``Q`` that complete the swept boundary.

    Between two branches (at a fold) or below the last conjugate point the boundary is such a
    trajectory.  A trajectory point is kept if it lies outside the polyline through the valid
    conjugate points ``flank`` (or beyond its radial range) and is the outermost of all
    ``curves`` at its radius.  Returns (K, 2) points, mm.
    """
    Rq, Tq = np.hypot(Q[:, 0], Q[:, 1]), np.arctan2(Q[:, 0], Q[:, 1])
    Rf, Tf = np.hypot(flank[:, 0], flank[:, 1]), np.arctan2(flank[:, 0], flank[:, 1])
    inw = (Rq >= r_tip) & (Rq <= r_root)
    in_range = (Rq >= Rf[0]) & (Rq <= Rf[-1])
    beyond = Rq * (Tq - np.interp(Rq, Rf, Tf)) > btol
    outer = Rq * (_outermost(Rq, curves) - Tq) <= btol
    return Q[inw & outer & np.where(in_range, beyond, True)]


def _close_to_tip(curves, flank, normals, flank_branch, r_tip: float):
    """Start the flank exactly on the tip circle, at the outermost angle any boundary curve
    (branch or A/B/C/D trajectory) reaches at r_a2: the sampled flank would otherwise start up to
    a sample spacing above it and leave the CS tip corner inside the swept region."""
    T_tip = float(_outermost(np.array([r_tip]), curves)[0])
    if not np.isfinite(T_tip):
        return flank, normals, flank_branch
    R = np.hypot(flank[:, 0], flank[:, 1])
    T = np.arctan2(flank[:, 0], flank[:, 1])
    keep = (R > r_tip * (1 + 1e-13)) & (T < T_tip)  # the new first point replaces anything at or below it
    p = polar_point(r_tip, T_tip)[None]
    n0 = normals[keep][:1] if keep.any() else normals[:1]
    b0 = flank_branch[keep][:1] if keep.any() else flank_branch[:1]
    return np.vstack([p, flank[keep]]), np.vstack([n0, normals[keep]]), np.r_[b0, flank_branch[keep]]


def _strictly_receding(flank: NDArray[np.float64], branch: NDArray[np.int8]) -> NDArray[np.bool_]:
    """Mask that drops trajectory points (branch 0) which would make Θ non-decreasing along the
    radius-ordered flank.  This happens only where the tip-corner trajectory turns in R (at the
    apex), by ≤ 0.02 µm; the flank must stay a graph Θ(R) for the outline and the CAD."""
    keep = np.ones(len(flank), bool)
    T = np.arctan2(flank[:, 0], flank[:, 1])
    while True:
        idx = np.nonzero(keep)[0]
        bad = idx[1:][(np.diff(T[idx]) >= 0) & (branch[idx[1:]] == 0)]
        bad_prev = idx[:-1][(np.diff(T[idx]) >= 0) & (branch[idx[1:]] != 0) & (branch[idx[:-1]] == 0)]
        if bad.size == 0 and bad_prev.size == 0:
            return keep
        keep[bad] = False
        keep[bad_prev] = False


def _polyline_normals(pts: NDArray[np.float64], flank: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit normals at ``pts`` (points of the radius-ordered polyline ``flank``), from its
    neighbours, pointing to increasing Θ (into the CS tooth)."""
    if len(pts) == 0:
        return np.empty((0, 2))
    t = np.gradient(flank, axis=0)
    R = np.hypot(flank[:, 0], flank[:, 1])
    idx = np.clip(np.searchsorted(R, np.hypot(pts[:, 0], pts[:, 1])), 0, len(flank) - 1)
    n = np.stack([t[idx, 1], -t[idx, 0]], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    th = np.arctan2(pts[:, 0], pts[:, 1])
    e = np.stack([np.cos(th), -np.sin(th)], axis=1)  # direction of increasing Θ
    return np.where(np.sum(n * e, axis=1, keepdims=True) < 0, -n, n)


@dataclass(frozen=True)
class ConjugateZone:
    """Extent of one conjugate branch: s range (mm) and φ1 range (deg) of its valid points."""

    branch: int
    s_min_mm: float
    s_max_mm: float
    phi1_min_deg: float
    phi1_max_deg: float
    n_points: int
    n_rejected: int


@dataclass(frozen=True)
class CircularSpline:
    """The conjugate circular spline of a design (SPEC.md §6), in S2.

    Attributes
    ----------
    s, phi1, branch : (M,) flank parameter (mm), conjugate angle φ1* (rad) and branch of every
        root found (valid or not)
    points, normals : (M, 2) the conjugate points r2 = M21(φ1*)·r1(s) and normals n2, mm
    valid : (M,) bool, True where the point is a real CS point (SPEC.md §5 validity rule)
    flank : (K, 2) the right CS flank ordered by radius, mm: the valid conjugate points, plus
        points of the A/B/C/D trajectories where those form the swept boundary (between
        branches, or below the last conjugate point)
    flank_normals : (K, 2) their normals (pointing from FS material into the CS)
    flank_branch : (K,) branch of each flank point; 0 for a trajectory point
    r_tip, r_root : CS tip and root radii r_a2, r_f2, mm
    settings : every setting that produced this result (SPEC.md §9)
    """

    s: NDArray[np.float64]
    phi1: NDArray[np.float64]
    branch: NDArray[np.int8]
    points: NDArray[np.float64]
    normals: NDArray[np.float64]
    valid: NDArray[np.bool_]
    flank: NDArray[np.float64]
    flank_normals: NDArray[np.float64]
    flank_branch: NDArray[np.int8]
    r_tip: float
    r_root: float
    z: int
    zones: tuple[ConjugateZone, ...]
    settings: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        freeze(self)  # read-only arrays and settings: a result is a value

    def branch_mask(self, branch: int) -> NDArray[np.bool_]:
        return self.branch == branch

    def outline_one(self, n_arc: int = 12) -> NDArray[np.float64]:
        """One CS pitch, tooth space centred on +Y, as an open polyline from the left tooth
        axis to the right tooth axis (on the tip circle), (M, 2) mm.

        Tip half-arc → left flank (mirror of the right) → radial step up to the root circle if
        the flank ends below it (the swept region never reaches there) → root arc → right
        flank → tip half-arc.
        """
        half = math.pi / self.z
        R = np.hypot(self.flank[:, 0], self.flank[:, 1])
        th = np.arctan2(self.flank[:, 0], self.flank[:, 1])
        th_tip, th_root = float(th[0]), float(th[-1])

        def arc(r: float, a0: float, a1: float, n: int) -> NDArray[np.float64]:
            a = np.linspace(a0, a1, n + 1)
            return polar_point(r, a)

        right = self.flank
        if R[-1] < self.r_root * (1 - 1e-13):
            top = polar_point(self.r_root, th_root)[None]
            right = np.concatenate([right, top])
        left = right * np.array([-1.0, 1.0])  # tip → root
        root = arc(self.r_root, -th_root, th_root, 2 * n_arc)[1:-1]
        parts = [
            arc(self.r_tip, -half, -th_tip, n_arc)[:-1],
            left,
            root,
            right[::-1],
            arc(self.r_tip, th_tip, half, n_arc)[1:],
        ]
        return np.concatenate(parts)

    def ring_points(self, n_arc: int = 4) -> NDArray[np.float64]:
        """The closed CS outline for all z teeth (no repeated point), (M, 2) mm, S2."""
        one = self.outline_one(n_arc)[:-1]
        a = 2 * math.pi * np.arange(self.z) / self.z  # each pitch runs clockwise, so do the copies
        return rotate_cw(one[None], a[:, None]).reshape(-1, 2)


def solve(design: Design, *, mapping: str | None = None, shape: str | None = None) -> CircularSpline:
    """Conjugate circular spline of ``design`` under ``mapping`` and WG ``shape``.

    Roots of the meshing equation for ``analysis.n_profile`` flank samples, CS points by M21,
    validity by the swept-region test (SPEC.md §5) and the radial window [r_a2, r_f2] (§6).
    """
    a = design.analysis
    if mapping is None:
        mapping = a.design_mapping or a.mapping
    if shape is None:
        shape = a.design_shape or design.wave_generator.shape
    kin = kinematics(design, mapping=mapping, shape=shape)
    tooth = flex_tooth(design)
    s, xy, nn = tooth.sample(a.n_profile)
    r_tip, r_root = cs_radii(design)
    g = tooth.geometry
    r_major = float(kin.curve.r(np.array(0.0)))
    if r_major + g.D[1] >= r_tip:
        raise ParameterError(
            "wave_generator.deflection_coeff", design.wave_generator.deflection_coeff,
            f"a tooth that meshes without root interference: at the major axis the FS root land "
            f"(r = {r_major + g.D[1]:.6g} mm) reaches the CS tip circle r_a2 = {r_tip:.6g} mm; "
            "reduce deflection or addendum",
        )  # fmt: skip
    if r_major + g.A[1] >= r_root:
        raise ParameterError(
            "wave_generator.deflection_coeff", design.wave_generator.deflection_coeff,
            f"a tooth that meshes with tip clearance: at the major axis the FS tip (r = {r_major + g.A[1]:.6g} mm) "
            f"reaches the CS root circle r_f2 = {r_root:.6g} mm; reduce deflection or increase clearance",
        )  # fmt: skip
    grid_lo, grid_hi = _pose_window(kin, tooth, r_tip)
    roots = find_roots(kin, xy, nn, a.n_phi, grid_lo, grid_hi)
    if roots.phi1.size == 0:
        raise ParameterError(
            "design", design.name,
            "a tooth that meshes: the meshing equation has no root; check deflection and addendum",
        )  # fmt: skip
    P, N = kin.transform(roots.phi1, xy[roots.index], nn[roots.index])
    R = np.hypot(P[:, 0], P[:, 1])
    btol = BOUNDARY_TOL_M * design.m
    eps_r = 1e-13 * r_root  # rounding of a radius, relative to it
    in_window = (R >= r_tip - eps_r) & (R <= r_root + eps_r)
    valid = in_window.copy()
    n_corner = 4001 if a.n_profile >= 1000 else 1001  # fewer in the optimizer's fast sampling
    corner_q, corner_curves = _corner_trajectories(kin, tooth, grid_lo, grid_hi, n_corner)
    valid[in_window], curves = _on_boundary(roots, P, in_window, corner_curves, btol)
    if not valid.any():
        raise ParameterError(
            "design", design.name, "a tooth that meshes: no conjugate point lies between the CS tip and root circles"
        )
    order = np.argsort(np.hypot(P[valid, 0], P[valid, 1]))
    conj = P[valid][order]
    corner_pts = _corner_fill(corner_q, curves, conj, r_tip, r_root, btol)
    pts = np.concatenate([conj, corner_pts])
    order2 = np.argsort(np.hypot(pts[:, 0], pts[:, 1]), kind="stable")
    flank = pts[order2]
    flank_branch = np.concatenate([roots.branch[valid][order], np.zeros(len(corner_pts), np.int8)])[order2]
    keep = _strictly_receding(flank, flank_branch)
    flank, flank_branch = flank[keep], flank_branch[keep]
    is_traj = np.concatenate([np.zeros(len(conj), bool), np.ones(len(corner_pts), bool)])[order2][keep]
    nrm = np.concatenate([N[valid][order], np.zeros((len(corner_pts), 2))])[order2][keep]
    nrm[is_traj] = _polyline_normals(flank[is_traj], flank)
    flank, flank_normals, flank_branch = _close_to_tip(curves, flank, nrm, flank_branch, r_tip)
    zones = []
    for br in np.unique(roots.branch):
        m = roots.branch == br
        mv = m & valid
        if not mv.any():
            zones.append(ConjugateZone(int(br), math.nan, math.nan, math.nan, math.nan, 0, int(m.sum())))
            continue
        zones.append(ConjugateZone(
            int(br), float(s[roots.index[mv]].min()), float(s[roots.index[mv]].max()),
            math.degrees(float(roots.phi1[mv].min())), math.degrees(float(roots.phi1[mv].max())),
            int(mv.sum()), int((m & ~valid).sum()),
        ))  # fmt: skip
    settings = {
        "design": design.name,
        "mapping": kin.mapping,
        "wg_shape": kin.curve.shape,
        "n_profile": int(len(s)),
        "n_phi": a.n_phi,
        "root_tol_rad": ROOT_TOL_RAD,
        "module_mm": design.m,
        "boundary_tol_mm": btol,
        "pose_window_deg": [math.degrees(grid_lo), math.degrees(grid_hi)],
        "r_m_mm": kin.r_m,
        "u0_mm": kin.u0,
        "l_w_um": kin.l_w * 1e3,
        "corner_points_in_flank": int(len(corner_pts)),
        # stored with the design for the backlash analysis (SPEC §7); the envelope solve ignores them
        "analysis_cs": a.cs_definition,
        "analysis_flank_allowance_um": a.flank_allowance_um,
        "elongation_per_quarter_um": kin.elongation_per_quarter * 1e3,
    }
    return CircularSpline(
        s=s[roots.index], phi1=roots.phi1, branch=roots.branch, points=P, normals=N, valid=valid,
        flank=flank, flank_normals=flank_normals, flank_branch=flank_branch,
        r_tip=r_tip, r_root=r_root, z=design.gear.z_circ, zones=tuple(zones), settings=settings,
    )  # fmt: skip
