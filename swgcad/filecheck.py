"""Interference check of exported meshes (STL): the FS mesh deformed vertex by vertex with the
kinematics, both meshes sectioned at mid face width and intersected with manifold3d."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .check import _SCALE, CheckResult
from .kinematics import kinematics
from .params import Design
from .profile import flex_tooth

__all__ = ["check_files"]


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
