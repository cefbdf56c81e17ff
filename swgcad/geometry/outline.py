"""Closed 2-D outlines of exact arcs and lines (kernel-free): the flexspline ring of SPEC §3,
its exact area, and polygons sampled to a chord tolerance for meshes and pictures.

The same segments feed the B-rep (:mod:`swgcad.cad`), the DXF and the STL, so every output of a
part is drawn from one outline.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..params import Design
from .frames import arc_angles, rotate_cw
from .profile import Arc, Line, Segment, flex_tooth, place_on_ring

__all__ = ["fs_ring_segments", "outline_area", "sample_loop", "ring_pattern", "signed_area", "transform_segments"]


def transform_segments(segs: Sequence[Segment], fn) -> list[Segment]:
    """The segments mapped point-wise by a rigid map ``fn((N, 2)) -> (N, 2)`` (arcs stay arcs:
    the centre maps with the points, the radius is kept)."""
    out: list[Segment] = []
    for s in segs:
        if isinstance(s, Line):
            p = fn(np.array([s.start, s.end], dtype=float))
            out.append(Line((float(p[0, 0]), float(p[0, 1])), (float(p[1, 0]), float(p[1, 1])), s.label))
        else:
            p = fn(np.array([s.center, s.start, s.mid, s.end], dtype=float))
            c, a, m, e = (tuple(float(v) for v in row) for row in p)
            out.append(Arc(c, s.radius, a, m, e, s.label))  # type: ignore[arg-type]
    return out


def fs_ring_segments(design: Design) -> list[Segment]:
    """The undeformed flexspline outline: z1 teeth of exact arcs and lines, counter-clockwise,
    in the gear frame (tooth 0 on +Y, tooth j turned 2πj/z1 counter-clockwise)."""
    tooth = flex_tooth(design)
    one = tooth.outline()
    out: list[Segment] = []
    for j in range(tooth.z):
        a = -2 * math.pi * j / tooth.z
        out += transform_segments(one, lambda p, a=a: place_on_ring(p, a, tooth.r_m))
    return out


def _arc_term(seg: Arc) -> float:
    """Green's-theorem area term ½∮(x dy − y dx) of an arc: chord term plus circular segment."""
    (x0, y0), (x1, y1) = seg.start, seg.end
    _, sweep = arc_angles(seg.center, seg.start, seg.mid, seg.end)
    sw = float(sweep)
    return 0.5 * (x0 * y1 - x1 * y0) + 0.5 * seg.radius**2 * (sw - math.sin(sw))


def outline_area(segs: Sequence[Segment]) -> float:
    """Exact signed area (mm², counter-clockwise positive) enclosed by closed arcs and lines."""
    total = 0.0
    for s in segs:
        if isinstance(s, Line):
            total += 0.5 * (s.start[0] * s.end[1] - s.end[0] * s.start[1])
        else:
            total += _arc_term(s)
    return total


def sample_loop(segs: Sequence[Segment], chord_mm: float) -> NDArray[np.float64]:
    """A closed polygon through the segments, (N, 2) mm, no repeated closing point: lines by their
    end points, arcs by the fewest equal steps whose sagitta r(1 − cos(δ/2)) ≤ ``chord_mm``."""
    if not (isinstance(chord_mm, float | int) and math.isfinite(chord_mm) and chord_mm > 0):
        raise ParameterError("chord_mm", chord_mm, "a finite length > 0, mm")
    n_seg = len(segs)
    if n_seg == 0:
        return np.empty((0, 2))
    is_arc = np.array([not isinstance(s, Line) for s in segs])
    start = np.array([s.start for s in segs], dtype=float)
    arcs = [s for s in segs if not isinstance(s, Line)]
    count = np.ones(n_seg, dtype=np.int64)  # points each segment starts: its start, then the arc's steps
    if arcs:
        c = np.array([s.center for s in arcs], dtype=float)
        r = np.array([s.radius for s in arcs], dtype=float)
        a0, sweep = arc_angles(c, start[is_arc], [s.mid for s in arcs], [s.end for s in arcs])
        step = np.where(chord_mm < 2 * r, 2.0 * np.arccos(np.maximum(-1.0, 1.0 - chord_mm / r)), math.pi)
        count[is_arc] = np.maximum(1, np.ceil(np.abs(sweep) / step)).astype(np.int64)
    out = np.repeat(start, count, axis=0)
    if arcs:
        n_arc = count[is_arc]
        first = (np.cumsum(count) - count)[is_arc]  # row of each arc's start
        k = np.arange(int(n_arc.sum())) - np.repeat(np.cumsum(n_arc) - n_arc, n_arc)  # step within its arc
        ang = np.repeat(a0, n_arc) + np.repeat(sweep, n_arc) * k / np.repeat(n_arc, n_arc)  # as a0 + sweep·k/n
        rows = np.repeat(first, n_arc) + k
        out[rows] = np.repeat(c, n_arc, axis=0) + np.repeat(r, n_arc)[:, None] * np.stack([np.cos(ang), np.sin(ang)], 1)
    return out


def ring_pattern(pitch: NDArray[np.float64], z: int) -> NDArray[np.float64]:
    """``z`` copies of one pitch of a loop, copy j turned 2πj/z clockwise (SPEC §2), concatenated:
    (z·N, 2) for a (N, 2) pitch that runs clockwise from one pitch boundary to the next."""
    ang = 2 * math.pi * np.arange(z) / z
    return rotate_cw(pitch[None, :, :], ang[:, None]).reshape(-1, 2)


def signed_area(loop: NDArray[np.float64]) -> float:
    """Shoelace area of a closed polygon (N, 2), counter-clockwise positive."""
    x, y = loop[:, 0], loop[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def simplified(points: NDArray[np.float64], tol: float) -> NDArray[np.bool_]:
    """Douglas–Peucker: which points of an open polyline (N, 2) to keep (both ends kept) so that
    the polyline through them stays within ``tol`` of every point."""
    keep = np.zeros(len(points), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(points) - 1)]
    while stack:
        a, b = stack.pop()
        if b <= a + 1:
            continue
        seg = points[b] - points[a]
        L = float(np.hypot(*seg))
        rel = points[a + 1 : b] - points[a]
        d = np.abs(rel[:, 0] * seg[1] - rel[:, 1] * seg[0]) / L if L > 0 else np.hypot(rel[:, 0], rel[:, 1])
        i = int(np.argmax(d))
        if d[i] > tol:
            m = a + 1 + i
            keep[m] = True
            stack += [(a, m), (m, b)]
    return keep
