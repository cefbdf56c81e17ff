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
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ..errors import SwgcadError
from ..geometry.profile import FlexTooth, Line, _ring_arc
from ..meshing.cs import CsCurve
from ..meshing.kinematics import Kinematics
from ..tolerances import Tolerances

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
@dataclass(frozen=True, eq=False)
class FsOutline:
    """The real outline of the right half of an FS tooth in S1, as exact arcs and lines,
    parameterised by arc length u from the tooth-space axis (root land) to the tooth axis (tip).

    Segments: root land (tooth-space axis → D), concave arc D→C, line C→B, convex arc B→A, tip
    land A → tooth axis.
    """

    tooth: FlexTooth

    @cached_property
    def _segs(self):
        t, g = self.tooth, self.tooth.geometry
        half = math.pi / t.z
        aA = math.atan2(g.A[0], t.r_m + g.A[1])
        aD = math.atan2(g.D[0], t.r_m + g.D[1])
        conc, line, conv = (s for s in t.right_flank()[::-1])  # tip→root order reversed: concave first
        segs = [_ring_arc(t.root_radius, t.r_m, half, aD, "root land"), conc, line, conv,
                _ring_arc(t.tip_radius, t.r_m, aA, 0.0, "tip land")]  # fmt: skip
        rows = []
        for s in segs:
            if isinstance(s, Line):
                p0, p1 = np.asarray(s.start), np.asarray(s.end)
                if s is line:  # stored tip→root; walk it root→tip
                    p0, p1 = p1, p0
                rows.append((1, 0.0, 0.0, 0.0, 0.0, 0.0, *p0, *p1, float(np.hypot(*(p1 - p0))), s.label))
                continue
            c = np.asarray(s.center)
            a0 = math.atan2(s.start[1] - c[1], s.start[0] - c[0])
            am = math.atan2(s.mid[1] - c[1], s.mid[0] - c[0])
            a1 = math.atan2(s.end[1] - c[1], s.end[0] - c[0])
            d1, d2 = (am - a0) % (2 * math.pi), (a1 - a0) % (2 * math.pi)
            sweep = d2 if d1 <= d2 else d2 - 2 * math.pi
            if s is conc or s is conv:  # flank arcs are stored tip→root: walk them root→tip
                a0, sweep = a0 + sweep, -sweep
            p0 = c + s.radius * np.array([math.cos(a0), math.sin(a0)])
            p1 = c + s.radius * np.array([math.cos(a0 + sweep), math.sin(a0 + sweep)])
            rows.append((0, *c, s.radius, a0, sweep, *p0, *p1, s.radius * abs(sweep), s.label))
        return rows

    @cached_property
    def _arr(self) -> dict[str, NDArray]:
        cols = list(zip(*[r[:-1] for r in self._segs]))
        names = ["kind", "cx", "cy", "rho", "a0", "sweep", "p0x", "p0y", "p1x", "p1y", "length"]
        return {n: np.asarray(v, dtype=float) for n, v in zip(names, cols)}

    @property
    def labels(self) -> list[str]:
        return [r[-1] for r in self._segs]

    @cached_property
    def breaks(self) -> NDArray[np.float64]:
        """Arc length at the start of each segment and the total, (6,) mm."""
        return np.r_[0.0, np.cumsum(self._arr["length"])]

    @property
    def length(self) -> float:
        return float(self.breaks[-1])

    def segment_of(self, u: NDArray[np.float64]) -> NDArray[np.intp]:
        return np.clip(np.searchsorted(self.breaks, u, side="right") - 1, 0, len(self._segs) - 1)

    def points(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Exact outline points at arc lengths ``u`` (any shape), (..., 2) mm in S1."""
        a = self._arr
        u = np.asarray(u, dtype=float)
        k = self.segment_of(u)
        t = np.clip((u - self.breaks[k]) / np.maximum(a["length"][k], 1e-300), 0.0, 1.0)
        ang = a["a0"][k] + t * a["sweep"][k]
        arc = np.stack([a["cx"][k] + a["rho"][k] * np.cos(ang), a["cy"][k] + a["rho"][k] * np.sin(ang)], axis=-1)
        lin = np.stack([a["p0x"][k] + t * (a["p1x"][k] - a["p0x"][k]), a["p0y"][k] + t * (a["p1y"][k] - a["p0y"][k])],
                       axis=-1)  # fmt: skip
        return np.where((a["kind"][k] == 0)[..., None], arc, lin)

    def samples(self, step: float) -> NDArray[np.float64]:
        """Arc lengths with every segment end included and no step above ``step``, mm."""
        out = []
        for u0, u1 in zip(self.breaks[:-1], self.breaks[1:]):
            n = max(1, math.ceil((u1 - u0) / step))
            out.append(np.linspace(u0, u1, n + 1)[:-1])
        return np.concatenate(out + [self.breaks[-1:]])

    def distance(self, q: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Unsigned distance of S1 points ``q`` (..., 2) to the real outline of the whole tooth
        (by symmetry: of (|x|, y) to the right half) and the nearest segment."""
        a = self._arr
        x, y = np.abs(q[..., 0])[..., None], q[..., 1][..., None]
        # arcs: radial distance where the polar angle about the centre lies in the sweep
        dx, dy = x - a["cx"], y - a["cy"]
        rr = np.hypot(dx, dy)
        ang = np.arctan2(dy, dx)
        rel = np.where(a["sweep"] >= 0, (ang - a["a0"]) % (2 * math.pi), (a["a0"] - ang) % (2 * math.pi))
        in_span = rel <= np.abs(a["sweep"])
        ends = np.minimum(np.hypot(x - a["p0x"], y - a["p0y"]), np.hypot(x - a["p1x"], y - a["p1y"]))
        d_arc = np.where(in_span, np.abs(rr - a["rho"]), ends)
        # lines: the clamped projection
        vx, vy = a["p1x"] - a["p0x"], a["p1y"] - a["p0y"]
        L2 = np.maximum(vx * vx + vy * vy, 1e-300)
        tt = np.clip(((x - a["p0x"]) * vx + (y - a["p0y"]) * vy) / L2, 0.0, 1.0)
        d_lin = np.hypot(x - a["p0x"] - tt * vx, y - a["p0y"] - tt * vy)
        d = np.where(a["kind"] == 0, d_arc, d_lin)
        k = np.argmin(d, axis=-1)
        return np.take_along_axis(d, k[..., None], axis=-1)[..., 0], k

    def inside(self, q: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Whether S1 points lie inside the tooth: between the tooth-space axes (radial lines
        through the gear centre), above the neutral line, and under the root circle or under
        the flank and the tip circle."""
        t, g = self.tooth, self.tooth.geometry
        x, y = np.abs(q[..., 0]), q[..., 1]
        Y = y + t.r_m
        rho = np.hypot(x, Y)
        sector = (y >= 0) & (x <= Y * math.tan(math.pi / t.z))
        hw = t.half_width(np.clip(y, g.D[1], g.A[1]))
        return sector & ((rho <= t.root_radius) | ((rho <= t.tip_radius) & (x <= hw)))


# --------------------------------------------------------------------------- the CS, a polyline
@dataclass(frozen=True, eq=False)
class CsPolyline:
    """The CS outline around tooth space 0 (``pitches`` pitches either side) as a polyline
    through the knots of R_cs(Θ), lands densified along their arcs, with a k-d tree."""

    cs: CsCurve
    step: float
    pitches: int = 1

    @cached_property
    def vertices(self) -> NDArray[np.float64]:
        c = self.cs
        t = np.concatenate([-c.theta[::-1], c.theta[1:]])
        r = np.concatenate([c.radius[::-1], c.radius[1:]])
        # densify each knot interval linearly in (Θ, R), i.e. along the graph itself
        seg = np.maximum(np.abs(np.diff(t)) * np.maximum(r[:-1], r[1:]), np.abs(np.diff(r)))
        n = np.maximum(1, np.ceil(seg / self.step)).astype(int)
        idx = np.repeat(np.arange(len(n)), n)
        frac = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
        td = np.r_[t[idx] + frac * np.diff(t)[idx], t[-1]]
        rd = np.r_[r[idx] + frac * np.diff(r)[idx], r[-1]]
        p = 2 * math.pi / c.z
        T = np.concatenate(
            [td[(1 if j > -self.pitches else 0) :] + j * p for j in range(-self.pitches, self.pitches + 1)]
        )
        R = np.concatenate([rd[(1 if j > -self.pitches else 0) :] for j in range(-self.pitches, self.pitches + 1)])
        return np.stack([R * np.sin(T), R * np.cos(T)], axis=-1)

    @cached_property
    def tree(self):
        from scipy.spatial import cKDTree

        return cKDTree(self.vertices)

    @cached_property
    def _fine(self):
        return self.vertices, self.tree, float(np.hypot(*np.diff(self.vertices, axis=0).T).max())

    @cached_property
    def _coarse(self):
        """The polyline simplified to 4e-4·step, no segment longer than 5·step, and its tree:
        far from the CS a k-d query of the full polyline visits most of it, this one answers
        alike (within 1e-3·step)."""
        return self._simplified(4e-4 * self.step)

    @cached_property
    def _rough(self):
        """A much simpler copy (to 0.05·step, segments ≤ 5·step) for screening only: which FS
        points need the exact distance.  Its distances are within ROUGH_ERR·step of the exact
        ones (measured 2.4x the simplification tolerance; ROUGH_ERR leaves a margin)."""
        return self._simplified(0.05 * self.step)

    ROUGH_ERR = 0.25

    def _simplified(self, tol: float):
        from scipy.spatial import cKDTree

        V = _simplify(self.vertices, tol, 5 * self.step)
        return V, cKDTree(V), float(np.hypot(*np.diff(V, axis=0).T).max())

    @staticmethod
    def _segments(V, Q, idx):
        n = len(V)
        a = np.concatenate([np.clip(idx - 1, 0, n - 2), np.clip(idx, 0, n - 2)], axis=1)  # (N, 2k)
        p0 = V[a]
        v = V[a + 1] - p0
        L2 = np.maximum(np.sum(v * v, axis=-1), 1e-300)
        w = Q[:, None] - p0
        t = np.clip(np.sum(w * v, axis=-1) / L2, 0.0, 1.0)
        e = w - t[..., None] * v
        return np.sqrt(np.min(np.sum(e * e, axis=-1), axis=1))

    @staticmethod
    def _nearest(poly, Q: NDArray[np.float64], k: int = 6) -> NDArray[np.float64]:
        """Distance of points Q (N, 2) to the polyline ``poly`` = (V, tree, longest segment L).

        The segments at the k nearest vertices are measured, giving d.  A segment not measured
        has both endpoints at least as far as the k-th vertex (distance d_k), so it is at least
        d_k − L/2 away: the error is at most d + L/2 − d_k.  Where the k vertices are not one
        run of the outline (a corner, or two pieces of it near the point), or the point is within
        2L of it, and that bound exceeds 1e-3·L + 2e-3·d, every vertex within d + L/2 is
        measured: near the outline the distance is exact to its segments."""
        V, tree, L = poly
        if len(Q) == 0:
            return np.empty(0)
        k = min(k, len(V))
        dv, idx = tree.query(Q, k=k)
        d = CsPolyline._segments(V, Q, idx)
        # k nearest vertices in one run of the outline: one smooth stretch holds the nearest
        # segment (the point is far closer to it than its radius of curvature); two runs mean
        # two pieces of the outline near the point, a corner: then the ball is searched
        split = (idx.max(axis=1) - idx.min(axis=1)) != k - 1
        more = np.nonzero((split | (d < 2 * L)) & (d + 0.5 * L - dv[:, -1] > 1e-3 * L + 2e-3 * d))[0]
        if more.size:
            balls = tree.query_ball_point(Q[more], d[more] + 0.5 * L)
            counts = np.fromiter((len(b_) for b_ in balls), dtype=np.intp, count=len(balls))
            vi = np.concatenate([np.asarray(b_, np.intp) for b_ in balls])
            qi = np.repeat(np.arange(more.size), counts)
            dd = CsPolyline._segments(V, Q[more][qi], vi[:, None])
            best = np.full(more.size, np.inf)
            np.minimum.at(best, qi, dd)
            d[more] = np.minimum(d[more], best)
        return d

    def distance(self, P: NDArray[np.float64]) -> NDArray[np.float64]:
        """Unsigned distance of S2 points (..., 2) to the polyline, mm, exact to its segments
        (:meth:`_nearest`).  Points further than 25 steps are measured on the simplified
        polyline (error ≤ 1e-3·step)."""
        shape = P.shape[:-1]
        Q = P.reshape(-1, 2)
        dv, _ = self.tree.query(Q, k=1, distance_upper_bound=25 * self.step)
        out = np.empty(len(Q))
        hit = np.isfinite(dv)
        out[hit] = self._nearest(self._fine, Q[hit])
        out[~hit] = self._nearest(self._coarse, Q[~hit])
        return out.reshape(shape)

    @cached_property
    def sharp(self):
        """Vertices where the CS outline turns sharply (curvature above 1/(25·step) = 20/m, or a
        corner) and their tree: the only CS points direction 2 must measure.  Along a smooth
        piece of ∂C near ∂T both directions give the same depth to first order, and the FS
        samples' refinement finds it; at a corner the FS samples can pass a V-shaped dip by."""
        from scipy.spatial import cKDTree

        V = self.vertices
        seg = np.diff(V, axis=0)
        ell = np.hypot(seg[:, 0], seg[:, 1])
        turn = np.abs(np.angle(np.exp(1j * np.diff(np.arctan2(seg[:, 1], seg[:, 0])))))
        kappa = turn / np.maximum(0.5 * (ell[:-1] + ell[1:]), 1e-300)
        idx = np.nonzero(np.r_[True, kappa > 1.0 / (25 * self.step), True])[0]
        return idx, cKDTree(V[idx])

    def signed_rough(self, P: NDArray[np.float64]) -> NDArray[np.float64]:
        """sd_C within ROUGH_ERR·step: for screening only."""
        d = self._nearest(self._rough, P.reshape(-1, 2)).reshape(P.shape[:-1])
        return np.where(self.cs.signed_gap(P) > 0, -d, d)

    def signed(self, P: NDArray[np.float64]) -> NDArray[np.float64]:
        """sd_C: signed distance of S2 points to the CS material, mm (negative inside)."""
        d = self.distance(P)
        return np.where(self.cs.signed_gap(P) > 0, -d, d)


def _simplify(poly: NDArray[np.float64], tol: float, max_len: float = math.inf) -> NDArray[np.float64]:
    """Fewer vertices of an open polyline, within about ``tol`` of it: a stretch of length L
    and curvature κ has sagitta κL²/8, so vertices are kept wherever the running sum of
    ℓ·√κ crosses a multiple of √(8·tol); a corner (large turn) always starts a new stretch, and
    no stretch is longer than ``max_len``."""
    seg = np.diff(poly, axis=0)
    ell = np.hypot(seg[:, 0], seg[:, 1])
    ang = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.abs(np.angle(np.exp(1j * np.diff(ang))))  # at the inner vertices
    kv = np.r_[0.0, turn / np.maximum(0.5 * (ell[:-1] + ell[1:]), 1e-300), 0.0]  # curvature at each vertex
    ks = np.maximum(kv[:-1], kv[1:])  # ... and on each segment
    bucket = np.floor(np.r_[0.0, np.cumsum(ell * np.sqrt(ks))] / math.sqrt(8 * tol))
    arc = np.r_[0.0, np.cumsum(ell)]
    along = np.floor(arc / max_len) if math.isfinite(max_len) else np.zeros_like(arc)
    keep = np.r_[True, (bucket[1:] != bucket[:-1]) | (along[1:] != along[:-1])]
    keep[-1] = True
    keep[1:-1] |= turn > 0.05
    return poly[keep]


def _polyline(cs: CsCurve, tol: Tolerances) -> CsPolyline:
    cache = cs.__dict__.setdefault("_polyline_cache", {})
    key = round(tol.cs_step_mm, 15)
    if key not in cache:
        cache[key] = CsPolyline(cs, tol.cs_step_mm)
    return cache[key]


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
    cb, sb = np.cos(beta), np.sin(beta)
    dx, dy = Q[..., 0] - ox, Q[..., 1] - oy
    return np.stack([dx * cb - dy * sb, dx * sb + dy * cb], axis=-1)


def _pose_forward(pose, xy):
    """S1 points xy (G, M, 2) to S2 at poses (β, ox, oy) each (G,)."""
    beta, ox, oy = (v[:, None] for v in pose)
    cb, sb = np.cos(beta), np.sin(beta)
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([x * cb + y * sb + ox, -x * sb + y * cb + oy], axis=-1)


@dataclass(frozen=True)
class _Result:
    c: NDArray[np.float64]  # (G,) signed clearance of the right half, mm
    u: NDArray[np.float64]  # (G,) FS outline arc length of the nearest FS point (direction 1)
    d1: NDArray[np.float64]  # (G,) min over ∂T of sd_C
    d2: NDArray[np.float64]  # (G,) min over the CS vertices near ∂T of sd_T, right half (+inf if none)
    q2: NDArray[np.float64]  # (G, 2) S2 point of that CS vertex (NaN if none)


def _right_half(kin: Kinematics, tooth: FlexTooth, cs: CsCurve, phi1: NDArray[np.float64], tol: Tolerances,
                n_refine: int = 5, n_basins: int = 3) -> _Result:  # fmt: skip
    phi1 = np.atleast_1d(np.asarray(phi1, dtype=float))
    fs = FsOutline(tooth)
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
                           ftol=1e-3 * tol.clear_mm)  # fmt: skip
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
        for mask, tree, index in ((~deep, sharp_tree, sharp_idx), (deep, poly.tree, None)):
            if not mask.any():
                continue
            balls = tree.query_ball_point(centres[mask], R[g_idx[mask]])
            counts = np.fromiter((len(c_) for c_ in balls), dtype=np.intp, count=len(balls))
            if counts.sum():
                vv = np.concatenate([np.asarray(c_, np.intp) for c_ in balls if c_])
                hits_v.append(vv if index is None else index[vv])
                hits_g.append(np.repeat(g_idx[mask], counts))
    if hits_v:
        key = np.unique(np.concatenate(hits_g) * len(V) + np.concatenate(hits_v))
        gi, vi = key // len(V), key % len(V)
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
            q2[gsel[order][first]] = V[vi[ins][order][first]]
    c = np.minimum(d1, d2)
    _finite(c, "flank clearance", phi1)
    return _Result(c, u1, d1, d2, q2)


def flank_clearance(kin: Kinematics, tooth: FlexTooth, cs: CsCurve, phi1: NDArray[np.float64],
                    tol: Tolerances) -> tuple[NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """j_R(φ1): the right flank's signed clearance (module docstring), mm, and the arc length
    along :class:`FsOutline` of its nearest FS point."""
    r = _right_half(kin, tooth, cs, phi1, tol)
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
    k = int(fs.segment_of(np.array(u)))
    near = np.abs(fs.breaks - u) < 1e-9 * fs.length
    labels = fs.labels
    if near.any():
        j = int(np.nonzero(near)[0][0])
        feature = f"corner {labels[j - 1]}/{labels[j]}" if 0 < j < len(labels) else labels[min(j, len(labels) - 1)]
    else:
        feature = labels[k]
    p = _pose_forward(tuple(v for v in kin.pose(np.array([phi1]))), fs.points(np.array([[u]])))[0, 0]
    kind = "FS in CS" if r.c[0] < 0 else "nearest FS point"
    return ClearanceDetail(math.degrees(phi1), float(r.c[0]) * 1e3, kind, feature, (float(p[0]), float(p[1])))
