"""Plane frames shared by every layer (SPEC.md §2): clockwise rotation about the gear centre, the
rigid pose of the tooth frame S1 in S2 (seed M21), polar placement, tooth-angle folding by the two
wave-generator lobes and the sweep of a three-point arc.

SPEC.md §2 measures angles clockwise from +Y2, so a point at polar (R, Θ) is (R·sinΘ, R·cosΘ) and
turning it by a further ``a`` clockwise is

    x' =  x·cos a + y·sin a
    y' = −x·sin a + y·cos a

Every function is vectorised: points are ``(..., 2)`` arrays whose last axis is (x, y) and angles
broadcast against their leading axes.  Lengths are in whatever unit the points carry (mm in
swgcad), angles in radians.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "rotate_cw",
    "apply_pose",
    "invert_pose",
    "polar_point",
    "polar_angle",
    "fold_lobes",
    "arc_angles",
    "arc_sweep",
    "arc_is_ccw",
]

_TWO_PI = 2 * math.pi


def rotate_cw(xy: ArrayLike, angle: ArrayLike) -> NDArray[np.float64]:
    """Rotate points clockwise by ``angle`` about the origin (SPEC.md §2).

    Parameters
    ----------
    xy : (..., 2) array_like
        Points (x, y), any length unit.
    angle : scalar or array_like, rad
        Clockwise angle; broadcasts against ``xy[..., 0]``.

    Returns
    -------
    (..., 2) ndarray
        ``(x cos a + y sin a, −x sin a + y cos a)``.  ``rotate_cw(rotate_cw(p, a), -a)`` is ``p``.
    """
    xy = np.asarray(xy, dtype=float)
    angle = np.asarray(angle, dtype=float)
    c, s = np.cos(angle), np.sin(angle)
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([x * c + y * s, -x * s + y * c], axis=-1)


def apply_pose(xy: ArrayLike, beta: ArrayLike, origin_x: ArrayLike, origin_y: ArrayLike) -> NDArray[np.float64]:
    """Map S1 points to S2: rotate clockwise by β, then translate to the S1 origin (seed M21,
    SPEC.md §2 and §4; the pose is :meth:`swgcad.meshing.kinematics.Kinematics.pose`).

    Parameters
    ----------
    xy : (..., 2) array_like
        Points in S1.
    beta : scalar or array_like, rad
        Clockwise turn of S1 relative to S2; broadcasts against ``xy[..., 0]``.
    origin_x, origin_y : scalar or array_like
        The S1 origin O1 in S2, same unit as ``xy``; broadcast like ``beta``.

    Returns
    -------
    (..., 2) ndarray
        The points in S2.  A direction (a normal) maps with ``rotate_cw(n, beta)`` alone.
    """
    out = rotate_cw(xy, beta)
    ox, oy = np.asarray(origin_x, dtype=float), np.asarray(origin_y, dtype=float)
    return np.stack([out[..., 0] + ox, out[..., 1] + oy], axis=-1)


def invert_pose(xy: ArrayLike, beta: ArrayLike, origin_x: ArrayLike, origin_y: ArrayLike) -> NDArray[np.float64]:
    """Map S2 points into S1, the inverse of :func:`apply_pose`: translate by −O1, then rotate
    counter-clockwise by β.  Shapes and units as for :func:`apply_pose`."""
    xy = np.asarray(xy, dtype=float)
    ox, oy = np.asarray(origin_x, dtype=float), np.asarray(origin_y, dtype=float)
    d = np.stack([xy[..., 0] - ox, xy[..., 1] - oy], axis=-1)
    return rotate_cw(d, -np.asarray(beta, dtype=float))


def polar_point(radius: ArrayLike, theta: ArrayLike) -> NDArray[np.float64]:
    """The point at polar (R, Θ), Θ clockwise from +Y (SPEC.md §2): ``(R sinΘ, R cosΘ)``.

    Parameters
    ----------
    radius : scalar or array_like
        R, any length unit.
    theta : scalar or array_like, rad
        Θ; broadcasts against ``radius``.

    Returns
    -------
    (..., 2) ndarray
    """
    radius, theta = np.asarray(radius, dtype=float), np.asarray(theta, dtype=float)
    return np.stack(np.broadcast_arrays(radius * np.sin(theta), radius * np.cos(theta)), axis=-1)


def polar_angle(xy: ArrayLike) -> NDArray[np.float64]:
    """Θ of points ``(..., 2)``, clockwise from +Y in (−π, π] (SPEC.md §2): ``atan2(x, y)``, rad."""
    xy = np.asarray(xy, dtype=float)
    return np.arctan2(xy[..., 0], xy[..., 1])


def fold_lobes(phi: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Fold undeformed tooth angles φ into [−π/2, π/2] by the two WG lobes (SPEC.md §2).

    The WG is symmetric under a half turn, so a tooth at φ sits as one at φ − k·π.

    Parameters
    ----------
    phi : array_like, rad
        Undeformed angles from the WG major axis, any shape.

    Returns
    -------
    folded : ndarray, rad
        ``φ − π·k``, in [−π/2, π/2]; same shape as ``phi``.  On a boundary (φ = ±π/2 + 2jπ
        exactly) the half-way rounding of :func:`numpy.round` (to even ``k``) decides the side.
    lobe : ndarray of int
        ``k = round(φ/π)``: the number of half turns folded away (its parity names the lobe).
    """
    phi = np.asarray(phi, dtype=float)
    k = np.round(phi / math.pi)
    return phi - math.pi * k, k.astype(np.int64)


def arc_angles(
    center: ArrayLike, start: ArrayLike, mid: ArrayLike, end: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Start angle and signed sweep of the arc about ``center`` from ``start`` through ``mid`` to
    ``end``, angles counter-clockwise from +x (the usual mathematical sense, as CAD and DXF use).

    Parameters
    ----------
    center, start, mid, end : (..., 2) array_like
        The centre and three points of the arc (broadcast together).

    Returns
    -------
    a0 : ndarray, rad
        Angle of ``start`` about ``center``, in (−π, π].
    sweep : ndarray, rad
        Signed sweep in (−2π, 2π): positive when the arc runs counter-clockwise, i.e. when ``mid``
        lies between ``start`` and ``end`` going counter-clockwise.
    """
    c = np.asarray(center, dtype=float)
    p0, pm, p1 = (np.asarray(p, dtype=float) - c for p in (start, mid, end))
    a0 = np.arctan2(p0[..., 1], p0[..., 0])
    am = np.arctan2(pm[..., 1], pm[..., 0])
    a1 = np.arctan2(p1[..., 1], p1[..., 0])
    d1 = np.mod(am - a0, _TWO_PI)
    d2 = np.mod(a1 - a0, _TWO_PI)
    return a0, np.where(d1 <= d2, d2, d2 - _TWO_PI)


def arc_sweep(center: ArrayLike, start: ArrayLike, mid: ArrayLike, end: ArrayLike) -> NDArray[np.float64]:
    """Signed sweep of a three-point arc, rad (counter-clockwise positive); see :func:`arc_angles`."""
    return arc_angles(center, start, mid, end)[1]


def arc_is_ccw(center: ArrayLike, start: ArrayLike, mid: ArrayLike, end: ArrayLike) -> NDArray[np.bool_]:
    """Whether the arc from ``start`` through ``mid`` to ``end`` runs counter-clockwise."""
    return arc_sweep(center, start, mid, end) > 0
