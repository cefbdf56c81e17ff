"""The two outlines the clearance measures (SPEC.md §7, :mod:`swgcad.analysis.clearance`): the
real FS tooth half-outline as exact arcs and lines in S1 (:class:`FsOutline`), and the CS outline
as a densified polyline in S2 with a k-d tree (:class:`CsPolyline`).  Steps and tolerances are
the module-scaled ones of :mod:`swgcad.tolerances`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from ..geometry.frames import arc_angles, polar_point
from ..geometry.profile import FlexTooth, Line, _ring_arc
from ..meshing.cs import CsCurve
from ..tolerances import Tolerances

__all__ = ["FsOutline", "CsPolyline"]


@dataclass(frozen=True, eq=False)
class FsOutline:
    """The real outline of the right half of an FS tooth in S1, as exact arcs and lines,
    parameterised by arc length u from the tooth-space axis (root land) to the tooth axis (tip).

    Segments: root land (tooth-space axis → D), the root fillet if there is one, concave arc
    D→C, line C→B, convex arc B→A, tip land A → tooth axis.
    """

    tooth: FlexTooth

    @cached_property
    def _segs(self):
        t, g = self.tooth, self.tooth.geometry
        half = math.pi / t.z
        aA = math.atan2(g.A[0], t.r_m + g.A[1])
        Dr = t.root_corner
        aD = math.atan2(Dr[0], t.r_m + Dr[1])
        flank = t.right_flank()[::-1]  # tip→root order reversed: the fillet (if any), the concave arc first
        line = flank[-2]
        segs = [_ring_arc(t.root_radius, t.r_m, half, aD, "root land"), *flank,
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
            a0, sweep = (float(v) for v in arc_angles(c, s.start, s.mid, s.end))
            if any(s is f for f in flank):  # flank arcs are stored tip→root: walk them root→tip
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
        """Arc length at the start of each segment and the total, (6,) mm (7 with a fillet)."""
        return np.r_[0.0, np.cumsum(self._arr["length"])]

    @property
    def length(self) -> float:
        return float(self.breaks[-1])

    def segment_of(self, u: NDArray[np.float64]) -> NDArray[np.intp]:
        return np.clip(np.searchsorted(self.breaks, u, side="right") - 1, 0, len(self._segs) - 1)

    def points(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Exact outline points at arc lengths ``u`` (any shape), (..., 2) mm in S1."""
        return self._evaluate(u, False)[0]

    def normals(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Outward unit normals (..., 2) in S1 at arc lengths ``u`` (:meth:`points_normals`)."""
        return self.points_normals(u)[1]

    def points_normals(self, u: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Points and outward unit normals (..., 2) in S1 at arc lengths ``u`` (the outline runs
        from the tooth-space axis to the tooth axis with the material on its left): the exact
        tangent turned clockwise by 90°; within 1e-7 of the length of a segment joint, the
        chord across it (the bisector at a corner such as the tip corner A; the flank's own
        joints are tangent)."""
        u = np.asarray(u, dtype=float)
        h = 1e-7 * self.length
        joint = np.abs(u[..., None] - self.breaks[1:-1]).min(axis=-1, initial=np.inf) < h
        uj = u[joint]
        n = u.size
        # one evaluation: the points, and the chord's ends across the joints
        p, t = self._evaluate(np.concatenate([u.ravel(), np.clip(uj + h, 0.0, self.length),
                                              np.clip(uj - h, 0.0, self.length)]), True)  # fmt: skip
        pj = p[n:]
        p, t = p[:n].reshape(*u.shape, 2), t[:n].reshape(*u.shape, 2)
        t[joint] = pj[: len(uj)] - pj[len(uj) :]
        t /= np.linalg.norm(t, axis=-1, keepdims=True)
        return p, np.stack([t[..., 1], -t[..., 0]], axis=-1)

    def _evaluate(self, u: NDArray[np.float64], tangents: bool) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Points at arc lengths ``u`` and (``tangents``) the unnormalised tangent along the
        outline's direction, else an empty array."""
        a = self._arr
        u = np.asarray(u, dtype=float)
        k = self.segment_of(u)
        t = np.clip((u - self.breaks[k]) / np.maximum(a["length"][k], 1e-300), 0.0, 1.0)
        ang = a["a0"][k] + t * a["sweep"][k]
        c, s = np.cos(ang), np.sin(ang)
        rho, is_arc = a["rho"][k], (a["kind"][k] == 0)
        dx, dy = a["p1x"][k] - a["p0x"][k], a["p1y"][k] - a["p0y"][k]
        px = np.where(is_arc, a["cx"][k] + rho * c, a["p0x"][k] + t * dx)
        py = np.where(is_arc, a["cy"][k] + rho * s, a["p0y"][k] + t * dy)
        if not tangents:
            return np.stack([px, py], axis=-1), np.empty(0)
        sw = np.sign(a["sweep"][k])
        tx = np.where(is_arc, -sw * s, dx)
        ty = np.where(is_arc, sw * c, dy)
        return np.stack([px, py], axis=-1), np.stack([tx, ty], axis=-1)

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
        inside = sector & ((rho <= t.root_radius) | ((rho <= t.tip_radius) & (x <= hw)))
        f = t.fillet
        if f is None:
            return inside
        # the fillet's material: the corner between the root circle and the concave arc (outside the
        # one, inside the other), outside the fillet circle, on the corner's side of its chord
        (ax, ay), (bx, by) = f.on_root, f.on_flank
        side = (bx - ax) * (y - ay) - (by - ay) * (x - ax)
        ref = (bx - ax) * (g.D[1] - ay) - (by - ay) * (g.D[0] - ax)
        corner = ((rho >= t.root_radius) & (np.hypot(x - g.O_f[0], y - g.O_f[1]) <= g.rho_f)
                  & (np.hypot(x - f.center[0], y - f.center[1]) >= f.radius) & (side * ref > 0))  # fmt: skip
        return inside | (sector & corner)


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
        return polar_point(R, T)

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
