"""Interference check of the posed flexspline against the circular spline with manifold3d
booleans at sampled wave-generator angles (issue 7: the 2-D design check).

Every FS tooth follows the same path relative to the CS tooth space it engages (SPEC §2), so
tooth k at WG angle ψ is the tooth posed by M21 at φ1_k(ψ) against the CS around tooth space 0.
Only teeth whose tip reaches above the CS tip circle can touch it (the engagement window of
:func:`swgcad.backlash.engagement_window`); the others are skipped, and a test checks that a
skipped tooth never overlaps.  Overlap volumes are areas × face width (the parts are prisms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .backlash import backlash, engagement_window, tooth_angles
from .cs import CsCurve, cs_curve
from .kinematics import kinematics
from .params import Design
from .profile import flex_tooth, sample_segment

__all__ = ["CheckResult", "check_design", "check_design_3d", "check_coning", "tooth_polygon", "cs_patch", "simplify"]

_SCALE = 1000.0  # µm inside Clipper: its 8 decimals are then 1e-11 mm
AREA_TOL_MM2 = 1e-7
"""Overlap of one tooth below this area is discretisation (0.1 µm deep over 1.5 mm of flank):
the polygons' chord errors are ≤ 0.05 µm and the envelope is exact to ±0.02 µm."""


def tooth_polygon(design: Design, n_flank: int = 200) -> NDArray[np.float64]:
    """One FS tooth as a closed polygon in S1: the outline (flanks sampled with chord error
    below 0.05 µm at the default) closed across the rim at the neutral line, (M, 2) mm."""
    t = flex_tooth(design)
    pts = [sample_segment(s, n_flank if s.label in ("convex", "line", "concave") else 24) for s in t.outline()]
    poly = np.concatenate(pts + [np.asarray([t.outline()[-1].end])])
    return np.vstack([poly, [[poly[-1, 0], 0.0], [poly[0, 0], 0.0]]])


def simplify(poly: NDArray[np.float64], tol: float) -> NDArray[np.float64]:
    """Douglas–Peucker: the fewest vertices of an open polyline within ``tol`` (mm) of it."""
    keep = np.zeros(len(poly), bool)
    keep[[0, -1]] = True
    stack = [(0, len(poly) - 1)]
    while stack:
        a, b = stack.pop()
        if b <= a + 1:
            continue
        seg = poly[b] - poly[a]
        L = np.hypot(*seg)
        rel = poly[a + 1 : b] - poly[a]
        d = np.abs(rel[:, 0] * seg[1] - rel[:, 1] * seg[0]) / L if L > 0 else np.hypot(rel[:, 0], rel[:, 1])
        i = int(np.argmax(d))
        if d[i] > tol:
            m = a + 1 + i
            keep[m] = True
            stack += [(a, m), (m, b)]
    return poly[keep]


def cs_patch(
    cs: CsCurve, pitches: int = 1, r_out: float | None = None, tol: float | None = None
) -> NDArray[np.float64]:
    """CS material around tooth space 0, ``pitches`` pitches either side, as a closed polygon:
    the outline from the left end to the right end, closed outside at ``r_out``, (M, 2) mm."""
    one = cs.outline()[:-1]
    pitch = 2 * math.pi / cs.z
    rings = []
    for j in range(-pitches, pitches + 1):
        c, s = math.cos(j * pitch), math.sin(j * pitch)
        rings.append(np.stack([one[:, 0] * c + one[:, 1] * s, -one[:, 0] * s + one[:, 1] * c], axis=1))
    inner = np.concatenate(rings)
    if tol is not None:
        inner = simplify(inner, tol)
    R = cs.r_root + 0.5 if r_out is None else r_out
    a0 = math.atan2(inner[0, 0], inner[0, 1])
    a1 = math.atan2(inner[-1, 0], inner[-1, 1])
    arc = np.linspace(a1, a0, 64)
    return np.vstack([inner, np.stack([R * np.sin(arc), R * np.cos(arc)], axis=1)])


@dataclass(frozen=True)
class CheckResult:
    """Per WG angle: overlap area (mm²) and volume (mm³), teeth involved, min clearance (mm)."""

    psi: NDArray[np.float64]
    overlap_area_mm2: NDArray[np.float64]
    overlap_volume_mm3: NDArray[np.float64]
    teeth: list[list[int]]
    min_clearance_mm: NDArray[np.float64]
    n_checked: int
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def interferes(self) -> bool:
        return any(self.teeth)

    def worst(self) -> dict[str, Any]:
        i = int(np.argmax(self.overlap_area_mm2))
        return {"psi_deg": math.degrees(self.psi[i]), "overlap_area_mm2": float(self.overlap_area_mm2[i]),
                "overlap_volume_mm3": float(self.overlap_volume_mm3[i]), "teeth": self.teeth[i],
                "min_clearance_um": float(self.min_clearance_mm[i] * 1e3)}  # fmt: skip


def check_design(design: Design, *, n_psi: int = 360, cs: CsCurve | None = None, n_flank: int = 200,
                 window_only: bool = True) -> CheckResult:  # fmt: skip
    """2-D booleans of every engaged tooth against the CS at ``n_psi`` WG angles over a revolution."""
    import manifold3d as mf

    cs = cs_curve(design) if cs is None else cs
    kin, tooth = kinematics(design), flex_tooth(design)
    lo, hi = engagement_window(kin, tooth, cs.r_tip)
    patch = mf.CrossSection([cs_patch(cs) * _SCALE], mf.FillRule.Positive)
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
        area[i] = (mf.CrossSection([q * _SCALE], mf.FillRule.Positive) ^ patch).area() / _SCALE**2
    per = np.zeros(phi.shape)
    per[inside] = area[inv]
    b = design.gear.face_width_mm
    teeth = [list(map(int, np.nonzero(per[w] > AREA_TOL_MM2)[0])) for w in range(n_psi)]
    bl = backlash(design, cs=cs, n_psi=n_psi)
    settings = {**cs.settings, "n_psi": n_psi, "n_flank": n_flank, "area_tol_mm2": AREA_TOL_MM2,
                "engagement_window_deg": [math.degrees(lo), math.degrees(hi)], "method": "manifold3d CrossSection"}  # fmt: skip
    tot = np.where(per > AREA_TOL_MM2, per, 0.0).sum(axis=1)
    return CheckResult(psi, tot, tot * b, teeth, bl.J, int(len(uniq)), settings)


def overlap_depth(tooth_poly: NDArray[np.float64], patch: NDArray[np.float64], tol_mm: float = 2e-6) -> float:
    """How deep (mm) the tooth reaches into the CS, from booleans alone: the largest δ for which
    the tooth still meets the CS shrunk by δ (Clipper offset), by bisection to ``tol_mm``.
    0 if they do not overlap."""
    import manifold3d as mf

    t = mf.CrossSection([tooth_poly * _SCALE], mf.FillRule.Positive)
    c = mf.CrossSection([patch * _SCALE], mf.FillRule.Positive)
    if (t ^ c).area() <= 0:
        return 0.0
    lo, hi = 0.0, 0.05
    while (t ^ c.offset(-hi * _SCALE, mf.JoinType.Round)).area() > 0:
        hi *= 2
        if hi > 5:
            return hi
    while hi - lo > tol_mm:
        mid = 0.5 * (lo + hi)
        if (t ^ c.offset(-mid * _SCALE, mf.JoinType.Round)).area() > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def worst_tooth_pose(design: Design, result: CheckResult, cs: CsCurve | None = None):
    """(tooth polygon posed at the worst angle and tooth, the local CS patch) for a picture."""
    cs = cs_curve(design) if cs is None else cs
    kin = kinematics(design)
    w = result.worst()
    i = int(np.argmax(result.overlap_area_mm2))
    phi = tooth_angles(kin.z1, kin.z2, result.psi[i : i + 1])[0]
    k = w["teeth"][0] if w["teeth"] else int(np.argmin(np.abs(phi)))
    q = kin.transform(kin.phi1_of_phi(np.array(phi[k])), tooth_polygon(design))
    import manifold3d as mf

    patch = cs_patch(cs)
    inter = mf.CrossSection([q * _SCALE], mf.FillRule.Positive) ^ mf.CrossSection(
        [patch * _SCALE], mf.FillRule.Positive
    )
    overlap = [np.asarray(p) / _SCALE for p in inter.to_polygons()]
    return q, patch, k, math.degrees(result.psi[i]), overlap


AREA_TOL_3D_MM2 = 3e-5
"""Per-tooth overlap (area equivalent) below this is the 3-D check's discretisation: the CS patch
simplified to 0.02 µm, i.e. 0.02 µm deep over 1.5 mm of flank."""


def check_design_3d(design: Design, *, n_psi: int = 36, cs: CsCurve | None = None, n_flank: int = 60) -> CheckResult:
    """3-D booleans (manifold3d ``Manifold``) of every engaged tooth, extruded over the face
    width, against the extruded CS: overlap volume per WG angle.  The parts are prisms, so this
    must agree with the 2-D check × face width; it is the check that carries over to non-prismatic
    parts."""
    import manifold3d as mf

    cs = cs_curve(design) if cs is None else cs
    kin, tooth = kinematics(design), flex_tooth(design)
    lo, hi = engagement_window(kin, tooth, cs.r_tip)
    b = design.gear.face_width_mm * _SCALE
    # 3-D booleans cost with the vertex count: the CS patch is simplified to 0.02 µm and the
    # tooth sampled more coarsely (60 per flank segment, chord error below 0.5 µm)
    patch = mf.CrossSection([cs_patch(cs, tol=2e-5) * _SCALE], mf.FillRule.Positive).extrude(b)
    poly = tooth_polygon(design, n_flank)
    psi = np.linspace(0.0, 2 * math.pi, n_psi, endpoint=False)
    phi = tooth_angles(kin.z1, kin.z2, psi)
    phi_lo, phi_hi = (float(v) for v in kin.phi(np.array([lo, hi])))
    vol = np.zeros(phi.shape)
    teeth = []
    for w in range(n_psi):
        ks = np.nonzero((phi[w] >= phi_lo) & (phi[w] <= phi_hi))[0]
        P = kin.transform(kin.phi1_of_phi(phi[w, ks])[:, None], poly[None])
        for k, q in zip(ks, P):
            m = mf.CrossSection([q * _SCALE], mf.FillRule.Positive).extrude(b) ^ patch
            vol[w, k] = m.volume() / _SCALE**3
        teeth.append(list(map(int, np.nonzero(vol[w] > AREA_TOL_3D_MM2 * design.gear.face_width_mm)[0])))
    tot = np.where(vol > AREA_TOL_3D_MM2 * design.gear.face_width_mm, vol, 0.0).sum(axis=1)
    bl = backlash(design, cs=cs, n_psi=n_psi)
    settings = {**cs.settings, "n_psi": n_psi, "n_flank": n_flank, "method": "manifold3d Manifold (3-D)",
                "area_tol_mm2": AREA_TOL_3D_MM2}  # fmt: skip
    return CheckResult(
        psi, tot / design.gear.face_width_mm, tot, teeth, bl.J, int(sum(len(t) for t in teeth)), settings
    )


def check_coning(design: Design, *, slices: tuple[float, ...], n_psi: int = 360) -> dict[float, CheckResult]:
    """Axial slices of a cup flexspline: the deflection at a slice is the design deflection times
    its factor (a cup cones: the deflection grows linearly towards the open end), each checked in
    2-D against the one circular spline designed for the nominal deflection."""
    cs = cs_curve(design)
    out = {}
    for f in slices:
        d = design.with_(**{"wave_generator.deflection": design.wave_generator.deflection * f})
        out[f] = check_design(d, n_psi=n_psi, cs=cs)
    return out


# --------------------------------------------------------------------------- exported files
def _load_mesh(path, what: str):
    """Read an STL with trimesh; a missing, empty, truncated or open mesh is a ParameterError."""
    from pathlib import Path

    import trimesh

    from .errors import ParameterError

    p = Path(path)
    if not p.is_file():
        raise ParameterError(what, str(p), "an existing STL file")
    if p.stat().st_size < 84:
        raise ParameterError(what, str(p), "a non-empty STL file (this one is empty or truncated)")
    if p.read_bytes()[:5] != b"solid":  # binary: the header states the triangle count
        n = int.from_bytes(p.read_bytes()[80:84], "little")
        if p.stat().st_size < 84 + 50 * n:
            raise ParameterError(what, str(p), f"a complete binary STL (header says {n} triangles, file is truncated)")
    try:
        m = trimesh.load(str(p), file_type="stl", force="mesh")
    except Exception as err:  # trimesh raises many types on malformed files
        raise ParameterError(what, str(p), f"a readable STL ({type(err).__name__}: {err})") from err
    if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0:
        raise ParameterError(what, str(p), "an STL with triangles")
    if not m.is_watertight:
        raise ParameterError(what, str(p), "a closed (watertight) mesh: this one has holes")
    return m


def _section(mesh, z: float) -> list[NDArray[np.float64]]:
    """Closed loops where the plane Z = z cuts a closed triangle mesh, (N, 2) each."""
    V = np.asarray(mesh.vertices)
    F = np.asarray(mesh.faces)
    d = V[F, 2] - z  # (T, 3)
    d = np.where(np.abs(d) < 1e-12, 1e-12, d)  # no vertex exactly on the plane
    s = np.sign(d)
    cut = ~((s[:, 0] == s[:, 1]) & (s[:, 1] == s[:, 2]))
    segs = []
    for tri, dd in zip(F[cut], d[cut]):
        pts = []
        for a, b in ((0, 1), (1, 2), (2, 0)):
            if dd[a] * dd[b] < 0:
                t = dd[a] / (dd[a] - dd[b])
                pts.append(V[tri[a], :2] + t * (V[tri[b], :2] - V[tri[a], :2]))
        if len(pts) == 2:
            segs.append(pts)
    if not segs:
        return []
    S = np.asarray(segs)  # (K, 2, 2)
    key = lambda p: (round(p[0] * 1e9), round(p[1] * 1e9))  # noqa: E731 - shared mesh edges give equal points
    nxt: dict = {}
    for i, (p0, p1) in enumerate(S):
        nxt.setdefault(key(p0), []).append((i, 1))
        nxt.setdefault(key(p1), []).append((i, 0))
    used = np.zeros(len(S), bool)
    loops = []
    for i0 in range(len(S)):
        if used[i0]:
            continue
        used[i0] = True
        loop = [S[i0, 0], S[i0, 1]]
        cur = key(S[i0, 1])
        while True:
            cand = [(i, e) for i, e in nxt.get(cur, []) if not used[i]]
            if not cand:
                break
            i, e = cand[0]
            used[i] = True
            p = S[i, e]
            loop.append(p)
            cur = key(p)
        loops.append(np.asarray(loop[:-1]))
    return [lp for lp in loops if len(lp) >= 3]


def _count_teeth(loops: list[NDArray[np.float64]]) -> int:
    """Teeth on the toothed loop (the one with the most radial swing): runs above its mid radius."""
    best = max(loops, key=lambda lp: np.ptp(np.hypot(lp[:, 0], lp[:, 1])))
    R = np.hypot(best[:, 0], best[:, 1])
    th = np.arctan2(best[:, 0], best[:, 1])
    order = np.argsort(th)
    high = R[order] > 0.5 * (R.min() + R.max())
    return int(np.count_nonzero(high & ~np.roll(high, 1)))


def check_files(fs_stl, cs_stl, design: Design, *, n_psi: int = 36, chord_mm: float = 1e-3) -> CheckResult:
    """Check exported meshes: every vertex of the undeformed FS mesh is moved with the
    kinematics (each by the pose of the tooth it belongs to, the rim with it), the deformed mesh
    and the CS mesh are sectioned at mid face width, and the sections intersected (manifold3d).

    A mesh is only as exact as its chord tolerance, so an overlap counts as interference when
    it is thicker than ``chord_mm`` (the STL tolerance; thickness of a sliver = 2·area/perimeter).
    """
    import manifold3d as mf

    from .errors import ParameterError

    fs = _load_mesh(fs_stl, "flexspline STL")
    cs_m = _load_mesh(cs_stl, "circular spline STL")
    tooth = flex_tooth(design)
    kin = kinematics(design)
    z_mid = 0.5 * (fs.bounds[0, 2] + fs.bounds[1, 2])
    fs_loops, cs_loops = _section(fs, z_mid), _section(cs_m, 0.5 * (cs_m.bounds[0, 2] + cs_m.bounds[1, 2]))
    if not fs_loops or not cs_loops:
        raise ParameterError("STL", "section", "meshes that span the face width around z = b/2")
    r_fs = max(float(np.hypot(lp[:, 0], lp[:, 1]).max()) for lp in fs_loops)
    for got, want, what in ((r_fs, tooth.tip_radius, "flexspline STL"),):
        if not 0.97 < got / want < 1.03:
            raise ParameterError(
                what,
                f"outer radius {got:.6g}",
                f"about {want:.4f} mm as the design says (units wrong by {got / want:.4g}x?)",
            )
    z_fs, z_cs = _count_teeth(fs_loops), _count_teeth(cs_loops)
    if z_fs != design.gear.z_flex or z_cs != design.gear.z_circ:
        raise ParameterError(
            "tooth counts",
            f"{z_fs}/{z_cs} in the meshes",
            f"{design.gear.z_flex}/{design.gear.z_circ} as the design says",
        )
    cs_sec = mf.CrossSection([lp * _SCALE for lp in cs_loops], mf.FillRule.EvenOdd)
    V = np.asarray(fs.vertices)
    th = np.arctan2(V[:, 0], V[:, 1])
    z1, z2 = kin.z1, kin.z2
    j = np.mod(np.round(-th * z1 / (2 * math.pi)).astype(int), z1)  # tooth j sits at −2πj/z1
    a = -2 * math.pi * j / z1
    ca, sa = np.cos(a), np.sin(a)
    x_loc = V[:, 0] * ca - V[:, 1] * sa  # undo place_on_ring
    y_loc = V[:, 0] * sa + V[:, 1] * ca - tooth.r_m
    psi = np.linspace(0.0, 2 * math.pi, n_psi, endpoint=False)
    area = np.zeros(n_psi)
    teeth: list[list[int]] = []
    for w, p in enumerate(psi):
        raw = 2 * math.pi * np.arange(z1) / z1 - (z2 / z1) * p
        lobe = np.round(raw / math.pi)
        phi_f = raw - math.pi * lobe
        phi1 = kin.phi1_of_phi(phi_f)
        beta, ox, oy = kin.pose(phi1)
        A = p + lobe * math.pi + (z1 / z2) * phi_f
        b_, o_x, o_y, A_ = beta[j], ox[j], oy[j], A[j]
        x = x_loc * np.cos(b_) + y_loc * np.sin(b_) + o_x
        y = -x_loc * np.sin(b_) + y_loc * np.cos(b_) + o_y
        Xd = np.stack([x * np.cos(A_) + y * np.sin(A_), -x * np.sin(A_) + y * np.cos(A_), V[:, 2]], axis=1)
        import trimesh

        deformed = trimesh.Trimesh(Xd, fs.faces, process=False)
        loops = _section(deformed, z_mid)
        fs_sec = mf.CrossSection([lp * _SCALE for lp in loops], mf.FillRule.EvenOdd)
        inter = fs_sec ^ cs_sec
        area[w] = inter.area() / _SCALE**2
        hit = []
        kept = 0.0
        for piece in inter.decompose():
            pa = piece.area() / _SCALE**2
            perim = (
                sum(float(np.sum(np.hypot(*np.diff(np.vstack([q, q[:1]]), axis=0).T))) for q in piece.to_polygons())
                / _SCALE
            )
            if pa > 1e-12 and 2 * pa / max(perim, 1e-12) > chord_mm:
                kept += pa
                (x0, y0), (x1, y1) = np.asarray(piece.bounds()).reshape(2, 2) / _SCALE
                ang = math.atan2(0.5 * (x0 + x1), 0.5 * (y0 + y1))
                pos = np.mod(A + phi1 - (z1 / z2) * phi_f, 2 * math.pi)  # tooth angles in the CS frame
                hit.append(int(np.argmin(np.abs(np.angle(np.exp(1j * (pos - ang)))))))
        teeth.append(sorted(set(hit)))
        area[w] = kept
    b = design.gear.face_width_mm
    tot = area
    settings = {"method": "STL meshes deformed vertex by vertex, sectioned at mid face width, manifold3d",
                "n_psi": n_psi, "fs_stl": str(fs_stl), "cs_stl": str(cs_stl), "design": design.name,
                "overlap_thickness_tol_mm": chord_mm}  # fmt: skip
    return CheckResult(psi, tot, tot * b, teeth, np.full(n_psi, np.nan), n_psi, settings)
