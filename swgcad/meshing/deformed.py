"""The flexspline as it runs, as 2-D geometry (kernel-free): every tooth posed by the kinematics at
a WG angle ψ, the bore following the neutral curve; and the wave-generator cam rim.

One description serves the solid (:mod:`swgcad.cad.deformed`), the assembly pictures and the
render, so the picture shows exactly the solid that goes into the assembly STEP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..geometry.frames import apply_pose, fold_lobes, rotate_cw
from ..geometry.outline import transform_segments
from ..geometry.profile import Line, Segment, flex_tooth
from ..params import Design
from .kinematics import kinematics

__all__ = ["DeformedFs", "deformed_fs_outline", "neutral_offset", "cam_outline_points", "N_CURVE"]

N_CURVE = 1440
"""Points of the neutral-curve offsets (bore, cam) over a revolution."""


def neutral_offset(design: Design, offset: float, n: int = N_CURVE) -> NDArray[np.float64]:
    """Points of the neutral curve offset by ``offset`` (mm, + outward) along its normal, in the
    WG frame (major axis on +Y), closed (last = first), (n + 1, 2)."""
    kin = kinematics(design)
    phi1 = np.linspace(0, 2 * math.pi, n + 1)
    r, dr = kin.curve.r(phi1), kin.curve.dr(phi1)
    ang = phi1 + np.arctan2(-dr, r)  # the normal direction (SPEC §4: φ1 + μ)
    x = r * np.sin(phi1) + offset * np.sin(ang)
    y = r * np.cos(phi1) + offset * np.cos(ang)
    return np.stack([x, y], axis=1)


def cam_outline_points(design: Design, bearing_mm: float) -> NDArray[np.float64]:
    """The cam rim: the deformed FS bore (neutral curve − t/2) less a bearing section, mm."""
    return neutral_offset(design, -design.gear.rim_mm / 2 - bearing_mm)


@dataclass(frozen=True)
class DeformedFs:
    """The flexspline deformed at WG angle ``psi`` (rad), in the CS frame.

    outer : the closed outline, counter-clockwise: each tooth's arcs and lines posed rigidly by
        M21, neighbouring teeth joined root corner to root corner by a straight land
    bore : (N + 1, 2) mm, the bore (neutral curve − t/2) turned to ψ, closed (last = first)
    """

    psi: float
    outer: tuple[Segment, ...]
    bore: NDArray[np.float64]


def deformed_fs_outline(design: Design, psi: float) -> DeformedFs:
    """Pose every flexspline tooth at WG angle ψ (rad) — SPEC §2/§4, the teeth rigid, the rim
    following the neutral curve.  For pictures, the assembly and checks; not for manufacture."""
    kin, tooth = kinematics(design), flex_tooth(design)
    z1, z2 = kin.z1, kin.z2
    raw = 2 * math.pi * np.arange(z1) / z1 - (z2 / z1) * psi  # undeformed angle from the WG major axis
    phi_f, lobe = fold_lobes(raw)  # the other lobe sees the same WG
    phi1 = kin.phi1_of_phi(phi_f)
    beta, ox, oy = kin.pose(phi1)
    # M21 places a tooth relative to the CS tooth space it engages; that space sits at
    # A = ψ + lobe·π + (z1/z2)·φ (= 2πk/z2 up to whole CS pitches): rotate there (clockwise)
    A = psi + lobe * math.pi + (z1 / z2) * phi_f
    gamma = phi1 - (z1 / z2) * phi_f
    order = np.argsort(-np.mod(A + gamma, 2 * math.pi))  # counter-clockwise around the ring
    # each tooth without its two root half-arcs: neighbouring teeth are joined root corner to
    # root corner by a straight root land (near the minor axis the posed root arcs would overlap)
    segs = tooth.outline()[1:-1]
    outer: list[Segment] = []
    for i in order:

        def place(p, i=i):
            return rotate_cw(apply_pose(p, beta[i], ox[i], oy[i]), A[i])

        posed = transform_segments(segs, place)
        if outer:
            outer.append(Line(outer[-1].end, posed[0].start, "root land"))
        outer += posed
    if math.dist(outer[-1].end, outer[0].start) > 1e-9 * design.m:
        outer.append(Line(outer[-1].end, outer[0].start, "root land"))
    bore = rotate_cw(neutral_offset(design, -design.gear.rim_mm / 2), psi)  # the WG frame turned by ψ
    return DeformedFs(float(psi), tuple(outer), bore)
