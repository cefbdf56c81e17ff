"""Interference check of the posed flexspline against the circular spline with manifold3d
booleans at sampled wave-generator angles (issue 7: the 2-D design check).

Every FS tooth follows the same path relative to the CS tooth space it engages (SPEC §2), so
tooth k at WG angle ψ is the tooth posed by M21 at φ1_k(ψ) against the CS around tooth space 0.
Only teeth whose tip reaches above the CS tip circle can touch it (the engagement window of
:func:`swgcad.analysis.backlash.engagement_window`); the others are skipped, and a test checks that a
skipped tooth never overlaps.  Overlap volumes are areas × face width (the parts are prisms).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._polygons import cross_section
from ..analysis.backlash import check_count, engagement_window, tooth_angles
from ..analysis.clearance import tooth_clearance
from ..geometry._frozen import freeze, readonly
from ..geometry.frames import polar_point, rotate_cw
from ..geometry.outline import simplified
from ..geometry.profile import flex_tooth, sample_segment
from ..meshing.cs import CsCurve, cs_curve
from ..meshing.kinematics import kinematics
from ..params import Design
from ..tolerances import AREA_TOL_M2, CLEAR_TOL_M, PAPER_MODULE_MM, tolerances

__all__ = [
    "CheckResult",
    "WorstAngle",
    "WorstPose",
    "check_design",
    "check_design_3d",
    "check_coning",
    "tooth_polygon",
    "cs_patch",
    "simplify",
]

_SCALE = 1000.0  # µm inside Clipper: its 8 decimals are then 1e-11 mm
AREA_TOL_MM2 = AREA_TOL_M2 * PAPER_MODULE_MM**2
"""The area tolerance at the paper's m = 0.35 (0.1 µm²), kept for old callers; the check uses
AREA_TOL_M2·m² of the design (:mod:`swgcad.tolerances`)."""


def tooth_polygon(design: Design, n_flank: int = 200) -> NDArray[np.float64]:
    """One FS tooth as a closed polygon in S1: the outline (flanks sampled with chord error
    below 0.05 µm at the default) closed across the rim at the neutral line, (M, 2) mm."""
    t = flex_tooth(design)
    pts = [sample_segment(s, n_flank if s.label in ("convex", "line", "concave") else 24) for s in t.outline()]
    poly = np.concatenate(pts + [np.asarray([t.outline()[-1].end])])
    return np.vstack([poly, [[poly[-1, 0], 0.0], [poly[0, 0], 0.0]]])


def simplify(poly: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Douglas–Peucker: the fewest vertices of an open polyline within ``tol`` (mm) of it."""
    return poly[simplified(poly, tol)]


def cs_patch(
    cs: CsCurve, pitches: int = 1, r_out: float | None = None, tol: float | None = None
) -> NDArray[np.float64]:
    """CS material around tooth space 0, ``pitches`` pitches either side, as a closed polygon:
    the outline from the left end to the right end, closed outside at ``r_out``, (M, 2) mm."""
    one = cs.outline()[:-1]
    pitch = 2 * math.pi / cs.z
    inner = np.concatenate([rotate_cw(one, j * pitch) for j in range(-pitches, pitches + 1)])
    if tol is not None:
        inner = simplify(inner, tol)
    R = cs.r_root + 1.5 * (cs.r_root - cs.r_tip) if r_out is None else r_out
    a0 = math.atan2(inner[0, 0], inner[0, 1])
    a1 = math.atan2(inner[-1, 0], inner[-1, 1])
    arc = np.linspace(a1, a0, 64)
    return np.vstack([inner, polar_point(R, arc)])


@dataclass(frozen=True)
class CheckResult:
    """Per WG angle: overlap area (mm²) and volume (mm³) of the booleans, teeth involved, and
    the smallest signed clearance (mm, :mod:`swgcad.clearance`) of the engaged teeth.

    The verdict is interference when either the booleans overlap by more than the area
    tolerance (AREA_TOL_M2·m² per tooth) or the clearance is below −ε (CLEAR_TOL_M·m); the
    tests hold the two to agree, so either alone would give the same verdict.
    """

    psi: NDArray[np.float64]
    overlap_area_mm2: NDArray[np.float64]
    overlap_volume_mm3: NDArray[np.float64]
    teeth: Sequence[Sequence[int]]
    min_clearance_mm: NDArray[np.float64]
    n_checked: int
    settings: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        freeze(self)  # read-only arrays and settings: a result is a value
        object.__setattr__(self, "teeth", tuple(tuple(int(k) for k in t) for t in self.teeth))

    @property
    def interferes(self) -> bool:
        tol = self.settings.get("clear_tol_mm")
        deep = tol is not None and bool(np.any(self.min_clearance_mm < -tol))
        return any(self.teeth) or deep

    def worst_index(self) -> int:
        """Index into ``psi`` of the largest overlap (or, with none, of the smallest clearance)."""
        i = int(np.argmax(self.overlap_area_mm2))
        if not self.overlap_area_mm2[i] > 0 and np.all(np.isfinite(self.min_clearance_mm)):
            i = int(np.argmin(self.min_clearance_mm))
        return i

    def worst(self) -> WorstAngle:
        """The WG angle of the largest overlap (or, with none, of the smallest clearance)."""
        i = self.worst_index()
        return WorstAngle(math.degrees(self.psi[i]), float(self.overlap_area_mm2[i]),
                          float(self.overlap_volume_mm3[i]), tuple(self.teeth[i]),
                          float(self.min_clearance_mm[i] * 1e3), float(max(0.0, -self.min_clearance_mm[i]) * 1e3))  # fmt: skip


@dataclass(frozen=True)
class WorstAngle:
    """The worst WG angle of a :class:`CheckResult`: its angle (deg), overlap area (mm²) and
    volume (mm³), the teeth involved, the smallest clearance there (µm) and the depth −c (µm, ≥ 0)."""

    psi_deg: float
    overlap_area_mm2: float
    overlap_volume_mm3: float
    teeth: tuple[int, ...]
    min_clearance_um: float
    depth_um: float

    def as_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def check_design(design: Design, *, n_psi: int = 360, cs: CsCurve | None = None, n_flank: int = 200,
                 window_only: bool = True) -> CheckResult:  # fmt: skip
    """2-D booleans of every engaged tooth against the CS at ``n_psi`` WG angles over a
    revolution; the depth of each is the one signed clearance at the same pose."""

    from ..params import check_pose_budget

    n_psi = check_count("n_psi", n_psi, 1, 100_000)
    n_flank = check_count("n_flank", n_flank, 10, 10_000)
    check_pose_budget(n_psi, design.gear.z_flex)
    cs = cs_curve(design) if cs is None else cs
    kin, tooth = kinematics(design), flex_tooth(design)
    tol = tolerances(design)
    lo, hi = engagement_window(kin, tooth, cs.r_tip)
    patch = cross_section([cs_patch(cs) * _SCALE], "positive")
    poly = tooth_polygon(design, n_flank)
    psi = np.linspace(0.0, 2 * math.pi, n_psi, endpoint=False)
    phi = tooth_angles(kin.z1, kin.z2, psi)
    phi_lo, phi_hi = (float(v) for v in kin.phi(np.array([lo, hi])))
    inside = (phi >= phi_lo) & (phi <= phi_hi) if window_only else np.ones_like(phi, bool)
    # every distinct tooth position is posed and intersected once, then read per angle
    uniq, inv = np.unique(np.round(phi[inside], 12), return_inverse=True)
    phi1 = kin.phi1_of_phi(uniq)
    P = kin.transform(phi1[:, None], poly[None])  # (U, M, 2)
    area = np.empty(len(uniq))
    for i, q in enumerate(P):
        area[i] = (cross_section([q * _SCALE], "positive") ^ patch).area() / _SCALE**2
    clear = tooth_clearance(kin, tooth, cs, phi1, tol) if len(uniq) else np.empty(0)
    per = np.zeros(phi.shape)
    per[inside] = area[inv]
    cl = np.full(phi.shape, np.inf)
    cl[inside] = clear[inv]
    b = design.gear.face_width_mm
    teeth = [list(map(int, np.nonzero((per[w] > tol.area_mm2) | (cl[w] < -tol.clear_mm))[0])) for w in range(n_psi)]
    settings = {**cs.settings, "n_psi": n_psi, "n_flank": n_flank, "area_tol_mm2": tol.area_mm2,
                "clear_tol_mm": tol.clear_mm, "clear_tol_m": CLEAR_TOL_M,
                "engagement_window_deg": [math.degrees(lo), math.degrees(hi)], "method": "manifold3d CrossSection",
                "depth": "the signed clearance of swgcad.clearance at each tooth position"}  # fmt: skip
    tot = np.where(per > tol.area_mm2, per, 0.0).sum(axis=1)
    return CheckResult(psi, tot, tot * b, teeth, cl.min(axis=1), int(len(uniq)), settings)


def _erosion_depth(a, b, tol_mm: float) -> float:
    """Largest δ for which ``a`` still meets ``b`` eroded by δ (Clipper offsets), mm."""
    import manifold3d as mf

    lo, hi = 0.0, 0.05
    while (a ^ b.offset(-hi * _SCALE, mf.JoinType.Round)).area() > 0:
        hi *= 2
        if hi > 5:
            return hi
    while hi - lo > tol_mm:
        mid = 0.5 * (lo + hi)
        if (a ^ b.offset(-mid * _SCALE, mf.JoinType.Round)).area() > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def overlap_depth(tooth_poly: NDArray[np.float64], patch: NDArray[np.float64], tol_mm: float = 2e-6) -> float:
    """How deep (mm) tooth and CS overlap, from booleans alone: the larger of the deepest tooth
    point in the CS (the CS eroded until the tooth no longer meets it) and the deepest CS point
    in the tooth (the tooth eroded), each by bisection to ``tol_mm``; 0 if they do not overlap.
    The booleans' counterpart of −c of :mod:`swgcad.clearance`."""

    t = cross_section([tooth_poly * _SCALE], "positive")
    c = cross_section([patch * _SCALE], "positive")
    if (t ^ c).area() <= 0:
        return 0.0
    return max(_erosion_depth(t, c, tol_mm), _erosion_depth(c, t, tol_mm))


@dataclass(frozen=True)
class WorstPose:
    """The worst tooth posed at the worst WG angle of a :class:`CheckResult`, for a picture and the
    boolean depth: ``tooth_polygon`` (M, 2) and the local CS ``patch`` (K, 2) in S2, mm; the tooth
    index, the WG angle (deg) and the polygons (each (P, 2), mm) of their overlap."""

    tooth_polygon: NDArray[np.float64]
    patch: NDArray[np.float64]
    tooth: int
    psi_deg: float
    overlap: tuple[NDArray[np.float64], ...]

    def __post_init__(self) -> None:
        freeze(self)
        object.__setattr__(self, "overlap", tuple(readonly(p) for p in self.overlap))


def worst_tooth_pose(design: Design, result: CheckResult, cs: CsCurve | None = None) -> WorstPose:
    """The tooth at the worst angle of ``result`` (the first tooth involved there, else the one
    nearest the WG major axis), posed, with the local CS patch."""
    cs = cs_curve(design) if cs is None else cs
    kin = kinematics(design)
    w = result.worst()
    i = result.worst_index()  # the angle worst() reports, so its teeth are the ones posed here
    phi = tooth_angles(kin.z1, kin.z2, result.psi[i : i + 1])[0]
    k = w.teeth[0] if w.teeth else int(np.argmin(np.abs(phi)))
    q = kin.transform(kin.phi1_of_phi(np.array(phi[k])), tooth_polygon(design))

    patch = cs_patch(cs)
    inter = cross_section([q * _SCALE], "positive") ^ cross_section([patch * _SCALE], "positive")
    overlap = tuple(np.asarray(p) / _SCALE for p in inter.to_polygons())
    return WorstPose(q, patch, int(k), math.degrees(result.psi[i]), overlap)


AREA_TOL_3D_M2 = 2.45e-4
"""Per-tooth overlap (area equivalent, × m²) below this is the 3-D check's discretisation: the CS
patch simplified to SIMPLIFY_3D_M·m, i.e. that deep over 4·m of flank (3e-5 mm² at m = 0.35)."""
SIMPLIFY_3D_M = 5.7e-5
"""Douglas–Peucker tolerance of the 3-D check's CS patch, × m (0.02 µm at m = 0.35)."""
AREA_TOL_3D_MM2 = AREA_TOL_3D_M2 * PAPER_MODULE_MM**2  # at the paper's module, for old callers


def check_design_3d(design: Design, *, n_psi: int = 36, cs: CsCurve | None = None, n_flank: int = 60) -> CheckResult:
    """3-D booleans (manifold3d ``Manifold``) of every engaged tooth, extruded over the face
    width, against the extruded CS: overlap volume per WG angle.  The parts are prisms, so this
    must agree with the 2-D check × face width; it is the check that carries over to non-prismatic
    parts."""

    n_psi = check_count("n_psi", n_psi, 1, 10_000)
    n_flank = check_count("n_flank", n_flank, 10, 10_000)
    cs = cs_curve(design) if cs is None else cs
    kin, tooth = kinematics(design), flex_tooth(design)
    tol = tolerances(design)
    m = design.m
    area_tol = AREA_TOL_3D_M2 * m * m
    lo, hi = engagement_window(kin, tooth, cs.r_tip)
    b = design.gear.face_width_mm * _SCALE
    # 3-D booleans cost with the vertex count: the CS patch is simplified to 5.7e-5·m and the
    # tooth sampled more coarsely (60 per flank segment, chord error below 1.5e-3·m)
    patch = cross_section([cs_patch(cs, tol=SIMPLIFY_3D_M * m) * _SCALE], "positive").extrude(b)
    poly = tooth_polygon(design, n_flank)
    psi = np.linspace(0.0, 2 * math.pi, n_psi, endpoint=False)
    phi = tooth_angles(kin.z1, kin.z2, psi)
    phi_lo, phi_hi = (float(v) for v in kin.phi(np.array([lo, hi])))
    vol = np.zeros(phi.shape)
    cl = np.full(phi.shape, np.inf)
    teeth = []
    fw = design.gear.face_width_mm
    for w in range(n_psi):
        ks = np.nonzero((phi[w] >= phi_lo) & (phi[w] <= phi_hi))[0]
        phi1 = kin.phi1_of_phi(phi[w, ks])
        P = kin.transform(phi1[:, None], poly[None])
        for k, q in zip(ks, P):
            body = cross_section([q * _SCALE], "positive").extrude(b) ^ patch
            vol[w, k] = body.volume() / _SCALE**3
        if ks.size:
            cl[w, ks] = tooth_clearance(kin, tooth, cs, phi1, tol)
        teeth.append(list(map(int, np.nonzero(vol[w] > area_tol * fw)[0])))
    tot = np.where(vol > area_tol * fw, vol, 0.0).sum(axis=1)
    settings = {**cs.settings, "n_psi": n_psi, "n_flank": n_flank, "method": "manifold3d Manifold (3-D)",
                "area_tol_mm2": area_tol}  # fmt: skip
    return CheckResult(psi, tot / fw, tot, teeth, cl.min(axis=1), int(sum(len(t) for t in teeth)), settings)


def check_coning(design: Design, *, slices: tuple[float, ...], n_psi: int = 360) -> dict[float, CheckResult]:
    """Axial slices of a cup flexspline: the deflection at a slice is the design deflection times
    its factor (a cup cones: the deflection grows linearly towards the open end), each checked in
    2-D against the one circular spline designed for the nominal deflection."""
    cs = cs_curve(design)
    out = {}
    for f in slices:
        d = design.with_(**{"wave_generator.deflection_coeff": design.wave_generator.deflection_coeff * f})
        out[f] = check_design(d, n_psi=n_psi, cs=cs)
    return out
