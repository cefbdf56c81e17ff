"""The flexspline as it runs: every tooth posed by the kinematics at a WG angle, the rim and bore
following the neutral curve; and the wave-generator cam outline."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..geometry.profile import flex_tooth
from ..meshing.kinematics import kinematics
from ..params import Design


def _curve_offset(design: Design, offset: float, n: int = 1440) -> NDArray[np.float64]:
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
    return _curve_offset(design, -design.gear.rim_mm / 2 - bearing_mm)


def deformed_fs(design: Design, psi: float):
    """The flexspline deformed at WG angle ψ (rad), in the CS frame: teeth posed rigidly by M21,
    joined by short lines where the stretched root lands meet, the bore following the neutral
    curve (a periodic spline).  For pictures and interference checks, not for manufacture."""
    import cadquery as cq

    kin, tooth = kinematics(design), flex_tooth(design)
    V = cq.Vector
    z1, z2 = kin.z1, kin.z2
    k = np.arange(z1)
    raw = 2 * math.pi * k / z1 - (z2 / z1) * psi  # undeformed angle from the WG major axis (SPEC §2)
    lobe = np.round(raw / math.pi)
    phi_f = raw - math.pi * lobe  # folded into [−π/2, π/2]: the other lobe sees the same WG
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
    edges = []
    prev_end = first_start = None
    for i in order:
        cb, sb = math.cos(beta[i]), math.sin(beta[i])
        cr, sr = math.cos(A[i]), math.sin(A[i])

        def P(p, cb=cb, sb=sb, ox=float(ox[i]), oy=float(oy[i]), cr=cr, sr=sr):
            x, y = p[0] * cb + p[1] * sb + ox, -p[0] * sb + p[1] * cb + oy
            return V(x * cr + y * sr, -x * sr + y * cr, 0)

        start = P(segs[0].start)
        if prev_end is not None:
            edges.append(cq.Edge.makeLine(prev_end, start))
        if first_start is None:
            first_start = start
        for s in segs:
            if hasattr(s, "mid"):
                edges.append(cq.Edge.makeThreePointArc(P(s.start), P(s.mid), P(s.end)))
            else:
                edges.append(cq.Edge.makeLine(P(s.start), P(s.end)))
        prev_end = P(segs[-1].end)
    if (first_start - prev_end).Length > 1e-9:
        edges.append(cq.Edge.makeLine(prev_end, first_start))
    bore = _curve_offset(design, -design.gear.rim_mm / 2)
    ca, sa = math.cos(psi), math.sin(psi)  # the WG frame turned by ψ in the CS frame
    bore = np.stack([bore[:, 0] * ca + bore[:, 1] * sa, -bore[:, 0] * sa + bore[:, 1] * ca], axis=1)
    inner = cq.Edge.makeSpline([V(x, y, 0) for x, y in bore[:-1]], periodic=True)
    outer = cq.Wire.assembleEdges(edges)
    solid = cq.Solid.extrudeLinear(outer, [cq.Wire.assembleEdges([inner])], V(0, 0, design.gear.face_width_mm))
    if not solid.isValid():
        from ..errors import CadBuildError

        raise CadBuildError("deformed flexspline: the kernel built an invalid solid; try another WG angle")
    return solid
