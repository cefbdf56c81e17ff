"""Closed-form geometry of a double-circular-arc tooth (SPEC.md §3), from plain numbers.

This is the lowest layer: it imports nothing from swgcad, so both the parameter validation
(:mod:`swgcad.params`) and the profile (:mod:`swgcad.geometry.profile`) build on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["DcaGeometry", "RootFillet", "dca_geometry", "dca_violations", "root_fillet"]


@dataclass(frozen=True, kw_only=True)
class DcaGeometry:
    """Derived lengths (mm) and angles (rad) of one DCA flank in its tooth frame.

    The frame has its origin on the neutral line, y outward along the tooth axis; the
    pitch line is at ``y = y_p``.  Names follow SPEC.md §3.
    """

    m: float
    h_a: float
    h_f: float
    h_t: float
    rho_a: float
    rho_f: float
    delta: float
    s_p: float
    k: float
    y_p: float
    half_pitch: float  # π·m/2: distance from the tooth axis to the tooth-space axis on the pitch line
    B: tuple[float, float]
    C: tuple[float, float]
    O_a: tuple[float, float]
    O_f: tuple[float, float]
    l_a: float
    e_a: float
    l_f: float
    e_f: float
    sin_theta_A: float
    sin_theta_D: float
    theta_A: float
    theta_D: float
    l1: float
    l2: float
    l3: float
    A: tuple[float, float]
    D: tuple[float, float]

    @property
    def x_A(self) -> float:
        return self.A[0]

    @property
    def x_D(self) -> float:
        return self.D[0]


def dca_geometry(
    *,
    m: float,
    h_a: float,
    h_f: float,
    h_t: float,
    rho_a: float,
    rho_f: float,
    delta: float,
    s_p: float,
    k: float,
    y_p: float,
) -> DcaGeometry:
    """Arc centres, offsets, end angles and breakpoints of the DCA flank (SPEC.md §3).

    Never raises: angles of an impossible profile come out NaN; :func:`dca_violations`
    says which bound is broken.  All lengths in mm, ``delta`` in rad.
    """
    cd, sd, td = math.cos(delta), math.sin(delta), math.tan(delta)
    B = (s_p / 2 - k * h_t * td, y_p + k * h_t)
    C = (s_p / 2 + (1 - k) * h_t * td, y_p - (1 - k) * h_t)
    O_a = (B[0] - rho_a * cd, B[1] - rho_a * sd)
    O_f = (C[0] + rho_f * cd, C[1] + rho_f * sd)
    half_pitch = math.pi * m / 2
    l_a = -O_a[0]
    e_a = y_p - O_a[1]
    l_f = O_f[0] - half_pitch
    e_f = O_f[1] - y_p
    sA = (h_a + e_a) / rho_a
    sD = (h_f + e_f) / rho_f
    theta_A = math.asin(sA) if -1.0 <= sA <= 1.0 else math.nan
    theta_D = math.asin(sD) if -1.0 <= sD <= 1.0 else math.nan
    l1 = rho_a * (theta_A - delta)
    l2 = l1 + h_t / cd
    l3 = l2 + rho_f * (theta_D - delta)
    A = (O_a[0] + rho_a * math.cos(theta_A), y_p + h_a)
    D = (O_f[0] - rho_f * math.cos(theta_D), y_p - h_f)
    return DcaGeometry(
        m=m, h_a=h_a, h_f=h_f, h_t=h_t, rho_a=rho_a, rho_f=rho_f, delta=delta, s_p=s_p, k=k,
        y_p=y_p, half_pitch=half_pitch, B=B, C=C, O_a=O_a, O_f=O_f, l_a=l_a, e_a=e_a,
        l_f=l_f, e_f=e_f, sin_theta_A=sA, sin_theta_D=sD, theta_A=theta_A, theta_D=theta_D,
        l1=l1, l2=l2, l3=l3, A=A, D=D,
    )  # fmt: skip


def dca_violations(g: DcaGeometry, r_m: float | None = None, z: int | None = None) -> list[tuple[str, str]]:
    """The SPEC.md §3 validity bounds this geometry breaks, as (field, explanation) pairs.

    ``field`` is the tooth coefficient a designer would change first.  Given the neutral radius
    ``r_m`` and tooth count ``z``, also the ring bound that SPEC's x_D ≤ πm/2 approximates: on
    the ring the root corner D must lie before the tooth-space axis, atan2(x_D, r_m + y_D) ≤ π/z
    (x_D ≤ πm/2 alone lets the root arcs of neighbouring teeth overlap on small rings).
    """
    out: list[tuple[str, str]] = []
    mm = "{:.6g} mm".format
    if not g.h_a + g.e_a <= g.rho_a:
        out.append(
            (
                "rho_convex",
                f"the convex arc cannot reach the tip: need h_a + e_a <= rho_a, "
                f"here {mm(g.h_a + g.e_a)} > {mm(g.rho_a)}; increase rho_convex or reduce addendum",
            )
        )
    if not g.h_f + g.e_f <= g.rho_f:
        out.append(
            (
                "rho_concave",
                f"the concave arc cannot reach the root: need h_f + e_f <= rho_f, "
                f"here {mm(g.h_f + g.e_f)} > {mm(g.rho_f)}; increase rho_concave",
            )
        )
    if not g.theta_A >= g.delta:
        out.append(
            (
                "addendum",
                "the tip lies below the straight segment (theta_A < delta); "
                "increase addendum or reduce line_height / line_position",
            )
        )
    if not g.theta_D >= g.delta:
        out.append(
            (
                "clearance",
                "the root lies above the straight segment (theta_D < delta); increase clearance or reduce line_height",
            )
        )
    if not g.A[0] >= 0.01 * g.m:  # SPEC says x_A > 0; a knife-edge tip of 1e-16 mm is no tooth either
        out.append(
            (
                "rho_convex",
                f"no top land: half top land x_A = {mm(g.A[0])} < 0.01*m = {mm(0.01 * g.m)}; "
                "increase pitch_thickness or rho_convex, or reduce addendum",
            )
        )
    if not g.D[0] <= g.half_pitch:
        out.append(
            (
                "rho_concave",
                f"the root arc crosses the tooth-space axis (x_D = {mm(g.D[0])} > pi*m/2 = "
                f"{mm(g.half_pitch)}); reduce pitch_thickness or rho_concave",
            )
        )
    if r_m is not None and z is not None and not math.atan2(g.D[0], r_m + g.D[1]) <= math.pi / z:
        out.append(
            (
                "pitch_thickness",
                f"the root corner passes the tooth-space axis on the ring (angle "
                f"{math.degrees(math.atan2(g.D[0], r_m + g.D[1])):.4g} deg > 180/z = {180 / z:.4g} deg); "
                "reduce pitch_thickness or rho_concave",
            )
        )
    return out


@dataclass(frozen=True, kw_only=True)
class RootFillet:
    """The flexspline root fillet (issue 13 §1): the arc of radius ``radius`` tangent to the
    concave arc and to the root circle, in the tooth frame S1 (right flank; the left is its
    mirror).  The gear centre is at (0, −r_m) and the root circle has radius ``root_radius``.

    center : the fillet centre, in the tooth space
    on_root : tangent point on the root circle (the root land now ends here)
    on_flank : tangent point on the concave arc (the concave arc now ends here)
    theta : normal angle θ of the concave arc at ``on_flank`` (δ ≤ θ ≤ θ_D)
    s : flank arc length of ``on_flank`` (l2 ≤ s ≤ l3)
    root_angle : angle of ``on_root`` about the gear centre, clockwise from the tooth axis
    """

    radius: float
    center: tuple[float, float]
    on_root: tuple[float, float]
    on_flank: tuple[float, float]
    theta: float
    s: float
    root_angle: float
    root_radius: float


def _fillet_centre(g: DcaGeometry, r_m: float, radius: float) -> tuple[float, float, tuple[float, ...] | None]:
    """(b, h², centre) of a root fillet of ``radius`` (see :func:`root_fillet`): b = ρ_f − r, h²
    the squared half-chord of the two circles its centre lies on, and (Px, Py, R_root,
    root_angle, cos θ, sin θ), or None where the centre does not exist (b ≤ 0 or h² < 0)."""
    G = (0.0, -r_m)
    R_root = math.hypot(g.D[0], r_m + g.D[1])
    a, b = R_root + radius, g.rho_f - radius
    if not b > 0:
        return b, -math.inf, None
    dx, dy = g.O_f[0] - G[0], g.O_f[1] - G[1]
    dist = math.hypot(dx, dy)
    # intersection of circle(G, a) and circle(O_f, b)
    along = (a * a - b * b + dist * dist) / (2 * dist)
    h2 = a * a - along * along
    if h2 < 0:
        return b, h2, None
    h = math.sqrt(h2)
    ux, uy = dx / dist, dy / dist
    cands = [(G[0] + along * ux + sgn * h * -uy, G[1] + along * uy + sgn * h * ux) for sgn in (1.0, -1.0)]
    P = min(cands, key=lambda p: math.atan2(p[0] - G[0], p[1] - G[1]))
    root_angle = math.atan2(P[0] - G[0], P[1] - G[1])
    return b, h2, (P[0], P[1], R_root, root_angle, (g.O_f[0] - P[0]) / b, (g.O_f[1] - P[1]) / b)


def root_fillet_margin(g: DcaGeometry, r_m: float, z: int, radius: float) -> float:
    """How far a root fillet of ``radius`` mm is from its largest: ≥ 0 exactly where
    :func:`root_fillet`'s limits that fall as the radius grows hold — the least of θ − δ, π/z −
    the root-land angle (rad, with root_fillet's 1e-12 allowance), h²/ρ_f² and (ρ_f − r)/ρ_f,
    each continuous where it is defined, the last two also where the others are not; < 0 at
    r ≥ ρ_f.  Its other limit, θ ≤ θ_D, bounds the radius from below (θ falls from θ_D as r
    grows from 0) and is not in it.  For a root finder on the largest fillet that fits."""
    b, h2, c = _fillet_centre(g, r_m, radius)
    if not b > 0:
        return b / g.rho_f - 1e-16
    if c is None:
        return h2 / g.rho_f**2
    theta = math.atan2(c[5], c[4])
    return min(theta - g.delta, math.pi / z * (1 + 1e-12) - c[3], h2 / g.rho_f**2, b / g.rho_f)


def root_fillet(g: DcaGeometry, r_m: float, z: int, radius: float, *, why: bool = True) -> RootFillet | str:
    """The root fillet of ``radius`` mm on this tooth, or why it does not fit (a sentence).

    Its centre P is at distance ρ_f − r from the concave arc's centre O_f (inside that circle:
    the tooth space side) and R_root + r from the gear centre G (outside the root circle); of the
    two such points the one nearer the tooth (smaller angle about G).  It fits when it touches
    the concave arc between C and D (δ ≤ θ ≤ θ_D) and the root circle before the tooth-space
    axis (angle ≤ π/z; equal is a full-round root).  ``why=False`` returns "" in place of the
    sentence (a search on the radius asks only whether it fits).
    """
    b, _, c = _fillet_centre(g, r_m, radius)
    if not b > 0:
        return "" if not why else f"a root fillet radius below the concave arc radius rho_f = {g.rho_f:.6g} mm"
    if c is None:
        return (
            ""
            if not why
            else "a root fillet that touches both the concave arc and the root circle (the circles do not meet)"
        )
    Px, Py, R_root, root_angle, nx, ny = c
    on_root = (R_root * math.sin(root_angle), -r_m + R_root * math.cos(root_angle))
    theta = math.atan2(ny, nx)  # (cos θ, sin θ) = (nx, ny): the concave arc's direction there
    on_flank = (g.O_f[0] - g.rho_f * nx, g.O_f[1] - g.rho_f * ny)
    if theta < g.delta:
        return "" if not why else (f"a root fillet that ends on the concave arc (theta >= delta); a radius of {radius:.6g} mm climbs "
                f"past the straight segment")  # fmt: skip
    if theta > g.theta_D + 1e-12:
        return "" if not why else "a root fillet on the concave side of the root corner D"
    if root_angle > math.pi / z * (1 + 1e-12):
        return "" if not why else (f"a root fillet that fits the tooth space: a radius of {radius:.6g} mm crosses the tooth-space axis "
                f"(root land angle {math.degrees(root_angle):.4g} deg > pi/z = {math.degrees(math.pi / z):.4g} deg)")  # fmt: skip
    s = g.l2 + g.rho_f * (theta - g.delta)
    return RootFillet(radius=radius, center=(Px, Py), on_root=on_root, on_flank=on_flank, theta=theta, s=s,
                      root_angle=root_angle, root_radius=R_root)  # fmt: skip
