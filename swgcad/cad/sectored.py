"""Prisms of a ring-shaped outline whose two end faces are cut into sectors by straight edges
from the outer loop to the inner one.

Why: OCC's validity check (``BRepCheck_Analyzer``) and its STEP writer take time quadratic in the
edges of one face (each edge is looked up in the face it bounds), and a toothed ring's end face
has thousands of them.  Measured on the paper flexspline's solid (one process, 2026-12-24): the
check took 0.87 / 2.56 / 9.32 s at z1 = 160 / 320 / 640 with one end face each, 0.50 / 1.10 /
2.33 s with end faces cut every few teeth; its STEP 0.57 / 1.69 / 6.0 s against 0.35–0.46 s at
160.  The solid is the same prism (same side faces, same volume): only the end faces are split,
so a CAD tool shows the cuts as lines on them (FreeCAD's "Refine shape" merges them back).

Everything is built with shared vertices and edges, in time linear in the edges.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray
from OCP.BRep import BRep_Builder
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeVertex
from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
from OCP.GC import GC_MakeSegment
from OCP.Geom import Geom_Plane
from OCP.gp import gp_Dir, gp_Pln, gp_Pnt, gp_Vec
from OCP.Precision import Precision
from OCP.TopAbs import TopAbs_FACE
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS, TopoDS_Face, TopoDS_Shell, TopoDS_Solid, TopoDS_Wire

from ..errors import CadBuildError
from . import occ
from .occ import Loop, _wire

__all__ = [
    "ring_prism",
    "curve_loop",
    "sectored_prism",
    "sectored_ring",
    "tooth_vertices",
    "spread_cuts",
    "SECTOR_EDGES",
]

SECTOR_EDGES = 64
"""About how many edges of the toothed loop one end-face sector holds: few enough that the
quadratic part of the check stays small, few cuts for the CAD user to see."""

_TOL = Precision.Confusion_s()


def curve_loop(curve, params: Sequence[float], what: str) -> Loop:
    """A closed periodic Geom curve as a loop of edges between the increasing parameters
    ``params`` (within one period), run in the curve's own direction."""
    n = len(params)
    u = [float(p) for p in params]
    period = curve.LastParameter() - curve.FirstParameter()
    if n < 2 or not all(b > a for a, b in zip(u[:-1], u[1:])) or u[-1] - u[0] >= period:
        raise CadBuildError(f"{what}: the cut parameters must increase within one period")
    pts = np.array([(p.X(), p.Y()) for p in (curve.Value(x) for x in u)])
    verts = [BRepBuilderAPI_MakeVertex(occ.pnt(p)).Vertex() for p in pts]
    edges = []
    for i in range(n):
        u0, u1 = u[i], (u[i + 1] if i + 1 < n else u[0] + period)
        mk = BRepBuilderAPI_MakeEdge(curve, verts[i], verts[(i + 1) % n], u0, u1)
        if not mk.IsDone():
            raise CadBuildError(f"{what}: the kernel could not cut the curve at {u0:.6g}, {u1:.6g}")
        edges.append(mk.Edge())
    return Loop(tuple(edges), tuple(verts), pts)


def _face(bb: BRep_Builder, z: float, wires: Sequence[TopoDS_Wire]):
    """The face on the plane at height z (normal +Z) bounded by ``wires`` (the outer one counter-
    clockwise, the holes clockwise), built directly: the wires are known to be closed and planar."""
    f = TopoDS_Face()
    bb.MakeFace(f, Geom_Plane(gp_Pln(gp_Pnt(0, 0, z), gp_Dir(0, 0, 1))), _TOL)
    for w in wires:
        bb.Add(f, w)
    return f


def _segment(p0, p1, v0, v1):
    mk = BRepBuilderAPI_MakeEdge(GC_MakeSegment(p0, p1).Value(), v0, v1)
    if not mk.IsDone():
        raise CadBuildError("an end-face cut could not be made (its ends coincide)")
    return mk.Edge()


def _pieces(idx: Sequence[int], n: int, step: int) -> list[list[int]]:
    """Edge indices of each sector along a loop of n edges, between consecutive cut indices."""
    out = []
    for k in range(len(idx)):
        a, b = idx[k], idx[(k + 1) % len(idx)]
        out.append([(a + step * j) % n for j in range((step * (b - a)) % n)] if step > 0 else
                   [(b + j) % n for j in range((a - b) % n)])  # fmt: skip
    return out


def sectored_prism(outer: Loop, inner: Loop, cuts: Sequence[tuple[int, int]], height: float, what: str,
                   holes: Sequence[tuple[int, TopoDS_Wire]] = ()):  # fmt: skip
    """The prism (height along +Z) of the ring between ``outer`` (counter-clockwise seen from
    +Z) and ``inner`` (clockwise), its two end faces cut into ``len(cuts)`` ≥ 2 sectors.

    ``cuts[k]`` = (i, j): a straight cut from outer vertex i to inner vertex j; the outer
    indices increase along the outer loop and the inner ones decrease along the inner loop (both
    go round once), and each cut must lie inside the ring (the caller picks them so; the
    validity check of the solid would fail otherwise).  Sector k lies between cuts k and k + 1.
    ``holes`` = (sector k, a clockwise wire inside sector k): holes through the prism.
    Returns the solid (OCP, unchecked: the caller runs its one check).
    """
    K = len(cuts)
    no, ni = len(outer.edges), len(inner.edges)
    io = [int(c[0]) for c in cuts]
    ii = [int(c[1]) for c in cuts]
    go, gi = _pieces(io, no, 1), _pieces(ii, ni, -1)
    if K < 2 or sum(map(len, go)) != no or sum(map(len, gi)) != ni or min(map(len, go)) == 0 or min(map(len, gi)) == 0:
        raise CadBuildError(f"{what}: {K} end-face cuts must be at least 2 and go round both loops once, in order")
    try:
        bb = BRep_Builder()
        face = _face(bb, 0.0, [outer.wire(), inner.wire(), *(w for _, w in holes)])
        mk = BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, float(height)))
        prism = mk.Shape()
        bottom, top = mk.FirstShape(), mk.LastShape()
        sides = []
        ex = TopExp_Explorer(prism, TopAbs_FACE)
        while ex.More():
            f = ex.Current()
            if not (f.IsSame(bottom) or f.IsSame(top)):
                sides.append(f)
            ex.Next()

        def up(s):  # the top copy of an edge or wire, oriented as s
            return mk.LastShape(s).Oriented(s.Orientation())

        h = float(height)
        cut_b, cut_t = [], []
        for i, j in cuts:
            po, pi = outer.points[i], inner.points[j]
            cut_b.append(_segment(occ.pnt(po), occ.pnt(pi), outer.verts[i], inner.verts[j]))
            cut_t.append(_segment(gp_Pnt(po[0], po[1], h), gp_Pnt(pi[0], pi[1], h),
                                  TopoDS.Vertex_s(mk.LastShape(outer.verts[i])),
                                  TopoDS.Vertex_s(mk.LastShape(inner.verts[j]))))  # fmt: skip
        hole_of: dict[int, list] = {}
        for k, w in holes:
            if not 0 <= int(k) < K:
                raise CadBuildError(f"{what}: a hole is given to sector {k} of {K}")
            hole_of.setdefault(int(k), []).append(w)
        shell = TopoDS_Shell()
        bb.MakeShell(shell)
        for f in sides:
            bb.Add(shell, f)
        for at_top in (False, True):
            lift = up if at_top else (lambda s: s)
            cut = cut_t if at_top else cut_b
            for k in range(K):
                edges = [lift(outer.edges[i]) for i in go[k]]
                edges.append(cut[(k + 1) % K])
                edges += [lift(inner.edges[i]) for i in gi[k]]
                edges.append(TopoDS.Edge_s(cut[k].Reversed()))
                f = _face(
                    bb, h if at_top else 0.0, [_wire(edges), *(TopoDS.Wire_s(lift(w)) for w in hole_of.get(k, ()))]
                )
                bb.Add(shell, f if at_top else f.Reversed())  # outward: +Z on top, -Z below
        shell.Closed(True)
        solid = TopoDS_Solid()
        bb.MakeSolid(solid)
        bb.Add(solid, shell)
    except CadBuildError:
        raise
    except Exception as err:  # OCC's Standard_Failure subclasses
        raise CadBuildError(
            f"{what}: the kernel failed ({type(err).__name__}: {err}); check the outline for gaps"
        ) from err
    return solid


def tooth_vertices(points: NDArray[np.float64], z: int, toward_axis: bool) -> list[int] | None:
    """Per tooth, the index of the loop vertex to cut from: the loop ``points`` (N, 2) repeats one
    pattern per tooth (N divisible by ``z``, else None), and in each tooth's group of vertices
    this is the one nearest the axis (``toward_axis``: a toothed outside, cut inwards from its
    root) or furthest from it (a toothed bore, cut outwards from its root)."""
    if z < 2 or len(points) % z:
        return None
    per = len(points) // z
    r = np.hypot(points[:, 0], points[:, 1]).reshape(z, per)
    at = np.argmin(r, axis=1) if toward_axis else np.argmax(r, axis=1)
    return [int(t * per + at[t]) for t in range(z)]


def spread_cuts(candidates: Sequence[int], n_edges: int, blocked=None) -> list[int] | None:
    """K ≈ ``n_edges`` / :data:`SECTOR_EDGES` of the per-tooth ``candidates``, evenly spread (K ≥
    2; None if the loop is too short to cut); a candidate for which ``blocked(i)`` is true is
    replaced by the nearest free one within half a sector, or dropped."""
    z = len(candidates)
    if z < 2 or n_edges <= SECTOR_EDGES:
        return None
    K = min(z, max(2, -(-n_edges // SECTOR_EDGES)))
    out = []
    for k in range(K):
        t0 = (k * z) // K
        for d in range(0, max(1, z // (2 * K)) + 1):
            t = next((t for t in ((t0 + d) % z, (t0 - d) % z) if blocked is None or not blocked(candidates[t])), None)
            if t is not None:
                out.append(candidates[t])
                break
    out = sorted(set(out))
    return out if len(out) >= 2 else None


def _plain(toothed: Loop, toothed_outer: bool, other, height: float, what: str, holes: Sequence[TopoDS_Wire]):
    """The same ring with one end face each side (no cuts)."""
    u0, u1 = other.FirstParameter(), other.LastParameter()
    ring = curve_loop(other, [u0, 0.5 * (u0 + u1)], what)
    if (occ.green_term(other) > 0) != (not toothed_outer):
        ring = ring.reversed()
    outer, inner = (toothed, ring) if toothed_outer else (ring, toothed)
    solid = occ.prism(_face(BRep_Builder(), 0.0, [outer.wire(), inner.wire(), *holes]), height)
    return solid, (outer.wire(), [inner.wire(), *holes])


def sectored_ring(toothed: Loop, toothed_outer: bool, cut_idx: Sequence[int] | None, other, height: float, what: str,
                  holes: Sequence[tuple[tuple[float, float], TopoDS_Wire]] = ()):  # fmt: skip
    """The prism of a ring bounded by the toothed loop and a closed periodic Geom curve
    (``other``: the bore of a flexspline, the outside of a circular spline), both end faces cut
    from the toothed loop's vertices ``cut_idx`` straight to the nearest point of ``other``
    (None: no cuts, one end face each side).  ``toothed`` runs counter-clockwise if ``toothed_outer``, clockwise if not; the
    direction ``other`` runs in is found here.  ``holes`` = (a point inside the hole, its
    clockwise wire).  The caller picks cuts that lie inside the ring and miss the holes.
    Returns the solid (unchecked) and its outline as (outer wire, [inner wire, hole wires]),
    edges shared with the solid."""
    from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve

    if cut_idx is None:  # one face each end
        return _plain(toothed, toothed_outer, other, height, what, [w for _, w in holes])
    idx = sorted(set(int(i) for i in cut_idx))
    us = []
    for i in idx:
        pr = GeomAPI_ProjectPointOnCurve(occ.pnt(toothed.points[i]), other)
        if pr.NbPoints() == 0:
            raise CadBuildError(f"{what}: an end-face cut found no point on the other loop")
        us.append(pr.LowerDistanceParameter())
    order = np.argsort(us)
    other_loop = curve_loop(other, [us[k] for k in order], what)
    rank = np.empty(len(idx), dtype=int)
    rank[order] = np.arange(len(idx))  # vertex of other_loop each cut ends at
    n = len(idx)
    ccw = occ.green_term(other) > 0
    if ccw != (not toothed_outer):  # the other loop must run counter-clockwise as the outside
        other_loop = other_loop.reversed()
        rank = (n - rank) % n
    if toothed_outer:  # cuts in counter-clockwise order: the toothed loop's own
        outer, inner, cuts = toothed, other_loop, [(i, int(m)) for i, m in zip(idx, rank)]
    else:  # a clockwise toothed bore: its loop order reversed
        outer, inner, cuts = other_loop, toothed, [(int(m), i) for i, m in zip(idx[::-1], rank[::-1])]
    K = len(cuts)
    alpha = np.array([np.arctan2(outer.points[i][1], outer.points[i][0]) for i, _ in cuts])
    span = np.mod(alpha - alpha[0], 2 * np.pi)  # increasing from 0
    placed = []
    for p, w in holes:
        a = np.mod(np.arctan2(p[1], p[0]) - alpha[0], 2 * np.pi)
        placed.append((int(np.searchsorted(span, a, side="right") - 1) % K, w))
    solid = sectored_prism(outer, inner, cuts, height, what, placed)
    return solid, (outer.wire(), [inner.wire(), *(w for _, w in holes)])


def ring_prism(toothed: Loop, toothed_outer: bool, z: int, other, height: float, what: str,
               holes: Sequence[tuple[tuple[float, float], float, TopoDS_Wire]] = (), margin: float = 0.0):  # fmt: skip
    """A toothed ring's prism with sectored end faces (:func:`sectored_ring`), cut from the root
    of every few teeth (:func:`tooth_vertices`, :func:`spread_cuts`) straight to ``other``;
    ``holes`` = (centre, radius, clockwise wire) through the ring, which no cut comes nearer than
    ``margin`` (mm).  A loop without a per-tooth pattern, or too short to need it, gets one end
    face each side.  Returns the solid (unchecked) and its outline as :func:`sectored_ring` does."""
    cand = tooth_vertices(toothed.points, z, toward_axis=toothed_outer)

    def blocked(i: int) -> bool:  # the cut from vertex i, radially to the other curve, passes a hole
        p = toothed.points[i]
        r = float(np.hypot(*p))
        u = p / r
        for c, rad, _ in holes:
            t = float(np.dot(c, u))
            lo, hi = (0.0, r) if toothed_outer else (r, np.inf)
            d = float(np.hypot(*(np.asarray(c) - np.clip(t, lo, hi) * u)))
            if d < rad + margin:
                return True
        return False

    cuts = None if cand is None else spread_cuts(cand, len(toothed.edges), blocked if holes else None)
    return sectored_ring(toothed, toothed_outer, cuts, other, height, what, [(c, w) for c, _, w in holes])
