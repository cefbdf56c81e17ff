"""The one signed clearance between a posed flexspline tooth and the circular spline
(SPEC.md §7, as decided 2026-12; issue 11 §1).

Definition.  Pose the FS tooth T at φ1 (M21).  Let C be the CS material and ∂T, ∂C the real
outlines: the tooth's root lands, flanks, corners and tip land; the CS root land, flanks,
corners and tip land.  With sd_C(p) the signed Euclidean distance of a point to C (positive
outside, negative inside) and sd_T(q) the same for T,

    c(φ1) = min( min over p ∈ ∂T of sd_C(p),  min over q ∈ ∂C of sd_T(q) ).

When T and C are apart, c is their distance (the backlash: at the nearest pair the segment is
normal to both flanks, so it is the normal clearance of SPEC §7 wherever that exists); when
they overlap, −c is the deeper of the two penetrations: FS points in CS material, or CS points
(a CS tip corner, say) in FS material.  It is finite everywhere: there is no ray to miss.

A flank's clearance is this with ∂T restricted to one half of the tooth (x ≥ 0 in S1 is the
right flank with its root land and half the tip land; a CS point inside T is charged to the
half x ≥ 0 in S1, the right flank's side).  The left flank is the mirror of the right at −φ1 (SPEC §2).

Discretisation, all in units of m (:mod:`swgcad.tolerances`): the FS outline is exact (arcs and
lines), sampled at FS_STEP_M (every joint a sample) and the lowest minima refined by parabolic
interpolation; the CS is
the polyline through its knots with the lands densified along their arcs to CS_STEP_M.  What
remains is the CS knots' own chord error, bounded by the tests against CLEAR_TOL_M.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError, SwgcadError
from ..geometry.frames import apply_pose, invert_pose
from ..geometry.profile import FlexTooth
from ..meshing.cs import CsCurve
from ..meshing.kinematics import Kinematics
from ..tolerances import REL_ON_CURVE, Tolerances
from .outlines import CsPolyline, FsOutline, _polyline

__all__ = ["FsOutline", "CsPolyline", "point_clearance", "flank_clearance", "tooth_clearance", "ClearanceDetail",
           "clearance_detail"]  # fmt: skip


def parabolic_min(f, a, m, b, fa, fm, fb, n_iter: int = 6, ftol: float = 0.0):
    """Vectorised successive parabolic interpolation on brackets a < m < b with f(m) ≤ f(a), f(b).

    The functions minimised here are minima of smooth families (their kinks are local maxima)
    or have their kinks at sample points, so near a minimum they are smooth and the vertex of
    the parabola converges fast; a vertex outside the bracket falls back to its wider half's
    midpoint.  Stops early once an iteration lowers no minimum by more than ``ftol``.
    Returns (x, f(x)) of the best point seen.
    """
    for _ in range(n_iter):
        before = fm
        d1, d2 = m - a, m - b
        num = d1 * d1 * (fm - fb) - d2 * d2 * (fm - fa)
        den = d1 * (fm - fb) - d2 * (fm - fa)
        with np.errstate(divide="ignore", invalid="ignore"):
            v = m - 0.5 * num / den
        wide_left = (m - a) > (b - m)
        fallback = np.where(wide_left, 0.5 * (a + m), 0.5 * (m + b))
        v = np.where(np.isfinite(v) & (v > a) & (v < b) & (np.abs(v - m) > 1e-12 * (b - a)), v, fallback)
        fv = f(v)
        better = fv < fm
        right = v > m
        # new bracket around the best of (v, m)
        a, b, fa, fb = (np.where(better, np.where(right, m, a), np.where(right, a, v)),
                        np.where(better, np.where(right, b, m), np.where(right, v, b)),
                        np.where(better, np.where(right, fm, fa), np.where(right, fa, fv)),
                        np.where(better, np.where(right, fb, fm), np.where(right, fv, fb)))  # fmt: skip
        m, fm = np.where(better, v, m), np.where(better, fv, fm)
        if ftol > 0 and np.all(before - fm <= ftol):
            break
    return m, fm


# --------------------------------------------------------------------------- the FS tooth, exact
def _finite(values: NDArray[np.float64], what: str, phi1: NDArray[np.float64]) -> NDArray[np.float64]:
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.nonzero(bad.ravel())[0][0])
        raise SwgcadError(f"{what}: the clearance at φ1 = {math.degrees(float(np.ravel(phi1)[i % np.size(phi1)])):.6g}° "
                          "could not be computed (not finite); this is a bug, please report the design")  # fmt: skip
    return values


# --------------------------------------------------------------------------- the clearance
def point_clearance(cs: CsCurve, P: NDArray[np.float64], tol: Tolerances) -> NDArray[np.float64]:
    """sd_C of S2 points (..., 2): their signed distance to the CS material, mm (negative
    inside).  Finite for every finite point (a non-finite point is an error naming it)."""
    P = np.asarray(P, dtype=float)
    if not np.all(np.isfinite(P)):
        i = int(np.nonzero(~np.isfinite(P).all(axis=-1).ravel())[0][0])
        raise SwgcadError(f"clearance: point {i} is not finite ({P.reshape(-1, 2)[i].tolist()})")
    return _polyline(cs, tol).signed(P)


def _pose_inverse(pose, Q):
    """S2 points Q (G, M, 2) into S1 of the poses (β, ox, oy) each (G,)."""
    beta, ox, oy = (v[:, None] for v in pose)
    return invert_pose(Q, beta, ox, oy)


def _pose_forward(pose, xy):
    """S1 points xy (G, M, 2) to S2 at poses (β, ox, oy) each (G,)."""
    beta, ox, oy = (v[:, None] for v in pose)
    return apply_pose(xy, beta, ox, oy)


@dataclass(frozen=True)
class _Result:
    c: NDArray[np.float64]  # (G,) signed clearance of the right half, mm
    u: NDArray[np.float64]  # (G,) FS outline arc length of the nearest FS point (direction 1)
    d1: NDArray[np.float64]  # (G,) min over ∂T of sd_C
    d2: NDArray[np.float64]  # (G,) min over the CS vertices near ∂T of sd_T, right half (+inf if none)
    q2: NDArray[np.float64]  # (G, 2) S2 point of that CS vertex (NaN if none)


def _right_half(kin: Kinematics, tooth: FlexTooth, cs: CsCurve, phi1: NDArray[np.float64], tol: Tolerances,
                n_refine: int = 5, n_basins: int = 3, fs: FsOutline | None = None) -> _Result:  # fmt: skip
    phi1 = np.atleast_1d(np.asarray(phi1, dtype=float))
    fs = FsOutline(tooth) if fs is None else fs
    poly = _polyline(cs, tol)
    h = tol.fs_step_mm
    pose = kin.pose(phi1)
    G = len(phi1)
    # direction 1: FS outline points against the CS, sampled (every joint, hence every FS
    # corner, is a sample), then the lowest local minima refined by parabolic interpolation
    uc = fs.samples(h)
    # (the last sample is the tooth axis; points() clips every u into [0, length])
    Pc = _pose_forward(pose, np.broadcast_to(fs.points(uc), (G, len(uc), 2)))
    # CS material lies outside its tip circle, so r_tip − |P| bounds sd_C from below: points
    # under the tip circle are evaluated only where that bound is below the best point above it
    lb = cs.radius.min() - np.hypot(Pc[..., 0], Pc[..., 1])
    Dc = lb.copy()
    above = lb <= 0
    Dc[above] = poly.signed_rough(Pc[above])
    ub = np.where(above, Dc, np.inf).min(axis=1, keepdims=True)
    rest = ~above & (lb < ub + poly.step)
    Dc[rest] = poly.signed_rough(Pc[rest])
    # screened on a rough copy of the CS; exact wherever a sample can be within reach of the
    # pose's minimum (both values are within ROUGH_ERR·step of the truth) or near the CS
    err = poly.ROUGH_ERR * poly.step
    exact = (above | rest) & ((Dc <= Dc.min(axis=1, keepdims=True) + 2 * err) | (Dc < h + err))
    Dc[exact] = poly.signed(Pc[exact])
    pad = np.pad(Dc, ((0, 0), (1, 1)), constant_values=np.inf)
    score = np.where((Dc <= pad[:, :-2]) & (Dc <= pad[:, 2:]), Dc, np.inf)
    K = min(n_basins, len(uc))
    ib = np.argsort(score, axis=1)[:, :K]  # (G, K)
    rows = np.repeat(np.arange(G), K)
    ibf = ib.ravel()
    pose_k = tuple(v[rows] for v in pose)
    last = len(uc) - 1

    def f(uu):
        return poly.signed(_pose_forward(pose_k, fs.points(uu)[:, None, :]))[:, 0]

    # a basin at an end of the outline is bracketed by a point just inside it
    im, ia, ibb = np.clip(ibf, 1, last - 1), np.clip(ibf - 1, 0, last - 2), np.clip(ibf + 1, 2, last)
    ur, fr = parabolic_min(f, uc[ia], uc[im], uc[ibb], Dc[rows, ia], Dc[rows, im], Dc[rows, ibb], n_refine,
                           ftol=tol.refine_mm)  # fmt: skip
    fs0 = Dc[rows, ibf]
    us0 = uc[ibf]
    keep0 = fs0 <= fr
    fr, ur = np.where(keep0, fs0, fr).reshape(G, K), np.where(keep0, us0, ur).reshape(G, K)
    kk = np.argmin(fr, axis=1)
    d1 = fr[np.arange(G), kk]
    u1 = ur[np.arange(G), kk]
    d2 = np.full(G, np.inf)
    q2 = np.full((G, 2), np.nan)
    # direction 2: CS vertices against the exact FS outline.  A vertex q matters only if
    # sd_T(q) < d1.  Its nearest FS outline point is within |sd_T(q)| and that point's nearest
    # sample within h/2, so q lies within R = max(d1, 0) + h/2 + depth of a sample, and that
    # sample within R of the CS: few samples, and few vertices in their balls.  A CS point
    # inside T at depth p has FS points inside C nearby; p is at most a few times their depth
    # (a CS corner is not a needle): depth = 4·max(0, −d1).  Where the FS is clear of the CS
    # only the sharp vertices (CsPolyline.sharp) can beat the FS samples' refined minimum, a
    # V-shaped dip at a corner; where it overlaps by more than ε every vertex is measured.
    V = poly.vertices
    err = poly.ROUGH_ERR * poly.step
    R = np.maximum(d1, 0.0) + 0.5 * h + 4 * np.maximum(0.0, -d1) + err
    sel = Dc <= (R + err)[:, None]
    g_idx, s_idx = np.nonzero(sel)
    hits_g, hits_v = [], []
    if g_idx.size:
        centres = _pose_forward(tuple(v[g_idx] for v in pose), fs.points(uc[s_idx])[:, None, :])[:, 0]
        deep = d1[g_idx] < -tol.clear_mm
        sharp_idx, sharp_tree = poly.sharp
        if (~deep).any():
            balls = sharp_tree.query_ball_point(centres[~deep], R[g_idx[~deep]])
            counts = np.fromiter((len(c_) for c_ in balls), dtype=np.intp, count=len(balls))
            if counts.sum():
                vv = np.concatenate([np.asarray(c_, np.intp) for c_ in balls if c_])
                hits_v.append(sharp_idx[vv])
                hits_g.append(np.repeat(g_idx[~deep], counts))
        if deep.any():
            # one ball per deep pose, about the posed half-tooth's centre: its samples' balls
            # all lie inside it, and however deep the overlap the vertices it holds are at most
            # the polyline's (a ball per sample would repeat them once per sample)
            gd = np.unique(g_idx[deep])
            P_s1 = fs.points(uc)
            c0 = 0.5 * (P_s1.min(axis=0) + P_s1.max(axis=0))
            rad0 = float(np.hypot(*(P_s1 - c0).T).max())
            ctr = _pose_forward(tuple(v[gd] for v in pose), c0[None, None, :])[:, 0]
            balls = poly.tree.query_ball_point(ctr, rad0 + R[gd])
            counts = np.fromiter((len(c_) for c_ in balls), dtype=np.intp, count=len(balls))
            if counts.sum():
                hits_v.append(np.concatenate([np.asarray(c_, np.intp) for c_ in balls if c_]))
                hits_g.append(np.repeat(gd, counts))
    key = np.unique(np.concatenate(hits_g) * len(V) + np.concatenate(hits_v)) if hits_v else np.empty(0, np.intp)
    for lo in range(0, key.size, _PAIRS_PER_CHUNK):  # bounded memory however deep the overlap
        gi, vi = key[lo : lo + _PAIRS_PER_CHUNK] // len(V), key[lo : lo + _PAIRS_PER_CHUNK] % len(V)
        q_s1 = _pose_inverse(tuple(v[gi] for v in pose), V[vi][:, None, :])[:, 0]
        ins = q_s1[:, 0] >= 0  # charged to the right half (nearest to its outline)
        if ins.any():
            dd, _ = fs.distance(q_s1[ins])
            # sd_T: a CS vertex inside the tooth counts negative; outside, its exact distance
            # to the FS outline resolves a CS corner the FS samples pass by (a V-shaped dip)
            val = np.where(fs.inside(q_s1[ins]), -dd, dd)
            gsel = gi[ins]
            np.minimum.at(d2, gsel, val)
            # where of the deepest, for the report
            order = np.lexsort((val, gsel))
            first = np.r_[True, gsel[order][1:] != gsel[order][:-1]]
            gf, vf = gsel[order][first], val[order][first]
            best = vf <= d2[gf]  # the deepest so far (an earlier chunk may hold a deeper one)
            q2[gf[best]] = V[vi[ins][order][first][best]]
    c = np.minimum(d1, d2)
    _finite(c, "flank clearance", phi1)
    return _Result(c, u1, d1, d2, q2)


_PAIRS_PER_CHUNK = 500_000
"""(pose, CS vertex) pairs measured at once in direction 2: a few hundred MB at most."""


def flank_clearance(kin: Kinematics, tooth: FlexTooth, cs: CsCurve, phi1: NDArray[np.float64],
                    tol: Tolerances, *, outline: FsOutline | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """j_R(φ1): the right flank's signed clearance (module docstring), mm, and the arc length
    along :class:`FsOutline` of its nearest FS point; ``outline``: ``tooth``'s, if the caller
    has it (else built here)."""
    if outline is not None and outline.tooth is not tooth:
        raise ParameterError("outline", "another tooth's", "the FsOutline of the tooth given")
    r = _right_half(kin, tooth, cs, phi1, tol, fs=outline)
    return r.c, r.u


def tooth_clearance(kin: Kinematics, tooth: FlexTooth, cs: CsCurve, phi1: NDArray[np.float64],
                    tol: Tolerances) -> NDArray[np.float64]:  # fmt: skip
    """c(φ1) of the whole tooth: min of both flanks (the left one by mirror at −φ1), mm."""
    phi1 = np.atleast_1d(np.asarray(phi1, dtype=float))
    both = _right_half(kin, tooth, cs, np.r_[phi1, -phi1], tol).c
    return np.minimum(both[: len(phi1)], both[len(phi1) :])


@dataclass(frozen=True)
class ClearanceDetail:
    """Where the clearance of one flank at one pose is attained (for reports and figures)."""

    phi1_deg: float
    clearance_um: float
    kind: str  # "FS in CS" / "nearest FS point" (an FS outline point decides), "CS in FS" / "nearest CS
    # point" (a CS outline vertex, e.g. its tip corner, decides)
    fs_feature: str  # root land, concave, line, convex, tip land, or a corner between two
    point_s2: tuple[float, float]

    def as_dict(self) -> dict[str, object]:
        return {"phi1_deg": self.phi1_deg, "clearance_um": self.clearance_um, "kind": self.kind,
                "fs_feature": self.fs_feature, "x_mm": self.point_s2[0], "y_mm": self.point_s2[1]}  # fmt: skip


def clearance_detail(kin: Kinematics, tooth: FlexTooth, cs: CsCurve, phi1: float, tol: Tolerances) -> ClearanceDetail:
    """The right flank's clearance at ``phi1`` (rad) with the feature that decides it."""
    r = _right_half(kin, tooth, cs, np.array([phi1]), tol)
    fs = FsOutline(tooth)
    if r.d2[0] < r.d1[0]:
        q = r.q2[0]
        q1 = _pose_inverse(tuple(v for v in kin.pose(np.array([phi1]))), q[None, None, :])[0]
        _, k = fs.distance(q1)
        kind = "CS in FS" if r.c[0] < 0 else "nearest CS point"
        return ClearanceDetail(math.degrees(phi1), float(r.c[0]) * 1e3, kind, fs.labels[int(k[0])],
                               (float(q[0]), float(q[1])))  # fmt: skip
    u = float(r.u[0])
    seg = int(fs.segment_of(np.array(u)))
    near = np.abs(fs.breaks - u) < REL_ON_CURVE * fs.length
    labels = fs.labels
    if near.any():
        j = int(np.nonzero(near)[0][0])
        feature = f"corner {labels[j - 1]}/{labels[j]}" if 0 < j < len(labels) else labels[min(j, len(labels) - 1)]
    else:
        feature = labels[seg]
    p = _pose_forward(tuple(v for v in kin.pose(np.array([phi1]))), fs.points(np.array([[u]])))[0, 0]
    kind = "FS in CS" if r.c[0] < 0 else "nearest FS point"
    return ClearanceDetail(math.degrees(phi1), float(r.c[0]) * 1e3, kind, feature, (float(p[0]), float(p[1])))
