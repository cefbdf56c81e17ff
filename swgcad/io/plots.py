"""Figures (matplotlib, PNG and SVG).  The only module that imports matplotlib.

Every figure carries the settings that produced it in a footer line (SPEC.md §9).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._io import write_atomic
from ..geometry.frames import polar_point, rotate_cw

if TYPE_CHECKING:
    from ..optimize.search import ParetoFront

__all__ = [
    "plot_profile",
    "plot_conjugate_zones",
    "plot_cs_profile",
    "plot_backlash",
    "plot_trajectory",
    "plot_flank_clearance",
    "plot_profiles",
    "save_figure",
]


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _footer(fig, settings: Mapping[str, Any]) -> None:
    text = "  ".join(f"{k}={_short(v)}" for k, v in settings.items())
    fig.text(0.01, 0.005, text, fontsize=6.5, color="0.35", ha="left", va="bottom", wrap=True)


def _short(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_short(x) for x in v) + "]"
    return str(v)


def save_figure(fig, path: str | Path, formats: Iterable[str] = ("png",)) -> list[Path]:
    """Save ``fig`` as ``path`` with each suffix in ``formats`` (atomic); returns the paths."""
    plt = _mpl()
    out = []
    p = Path(path)
    for fmt in formats:
        target = p.with_suffix("." + fmt)

        def write(t: Path, fmt: str = fmt) -> None:
            fig.savefig(t, format=fmt, dpi=150)

        write_atomic(target, write)
        out.append(target)
    plt.close(fig)
    return out


def _draw_cs(ax, cs) -> float:
    """Three pitches of the CS outline around tooth space 0; returns the pitch angle."""
    out = cs.outline()
    pitch = 2 * math.pi / cs.z
    for j in (-1, 0, 1):
        q = rotate_cw(out, j * pitch)
        ax.plot(q[:, 0], q[:, 1], color="k", lw=1.3, label="circular spline" if j == 0 else None)
    return pitch


def _finish_s2(fig, ax, title: str, settings: Mapping[str, Any]):
    """Labels, legend, grid and the settings footer of a figure drawn in the CS frame S2."""
    ax.set_xlabel("$X_2$ (mm)")
    ax.set_ylabel("$Y_2$ (mm)")
    ax.set_title(title)
    ax.legend(fontsize=7, loc="lower right")
    ax.grid(alpha=0.3)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def plot_profile(tooth, design, settings: Mapping[str, Any]):
    """The flexspline DCA tooth in S1: segments coloured, arc centres, pitch line, normals."""
    from ..geometry.profile import SEGMENT_NAMES, sample_segment

    plt = _mpl()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 5.5), gridspec_kw={"width_ratios": [1.3, 1]})
    g = tooth.geometry
    colours = {"convex": "tab:red", "line": "tab:green", "concave": "tab:blue", "tip": "0.3", "root": "0.3"}
    for seg in tooth.outline():
        pts = sample_segment(seg, 200)
        pts = np.vstack([pts, seg.end])
        ax.plot(pts[:, 0], pts[:, 1], color=colours.get(seg.label, "k"), lw=1.6)
    for name, c in zip(SEGMENT_NAMES, ("tab:red", "tab:green", "tab:blue")):
        ax.plot([], [], color=c, label=name)
    ax.axhline(g.y_p, color="0.5", ls="--", lw=0.8, label="pitch line")
    ax.plot(*g.O_a, "x", color="tab:red", label="convex centre $O_a$")
    ax.plot(*g.O_f, "x", color="tab:blue", label="concave centre $O_f$")
    for p, lab in ((g.A, "A"), (g.B, "B"), (g.C, "C"), (g.D, "D")):
        ax.plot(*p, "o", ms=3, color="k")
        ax.annotate(lab, p, textcoords="offset points", xytext=(4, 2), fontsize=8)
    s, xy, n = tooth.sample(13)
    ax.quiver(xy[:, 0], xy[:, 1], n[:, 0], n[:, 1], angles="xy", scale=25, width=0.003, color="0.4")
    ax.set_aspect("equal")
    ax.set_xlabel("$x_1$ (mm)")
    ax.set_ylabel("$y_1$ (mm, from the neutral line)")
    ax.set_title(f"{design.name}: flexspline DCA tooth (S1)")
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(alpha=0.3)
    # right: a few teeth of the undeformed ring around the tooth
    ring = tooth.outline_points(80, 12)
    from ..geometry.profile import place_on_ring

    for j in (-1, 0, 1):
        q = place_on_ring(ring, -2 * math.pi * j / tooth.z, tooth.r_m)
        ax2.plot(q[:, 0], q[:, 1], color="k", lw=1)
    a = np.linspace(-3 * math.pi / tooth.z, 3 * math.pi / tooth.z, 200)
    for r, lab in ((design.gear.r1, "pitch circle r1"), (tooth.r_m, "neutral circle r_m")):
        ax2.plot(*polar_point(r, a).T, "--", lw=0.7, label=lab)
    ax2.set_aspect("equal")
    ax2.set_title("three teeth of the undeformed flexspline")
    ax2.set_xlabel("X (mm)")
    ax2.set_ylabel("Y (mm)")
    ax2.legend(fontsize=7, loc="lower center")
    ax2.grid(alpha=0.3)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def plot_conjugate_zones(results: dict[str, Any], tooth, settings: Mapping[str, Any]):
    """φ1* against s for both branches (seed §3.1), one panel per mapping in ``results``."""
    plt = _mpl()
    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(max(4.2 * n + 1, 8.0), 4.8), squeeze=False, sharey=True)
    g = tooth.geometry
    for ax, (name, cs) in zip(axes[0], results.items()):
        for br, c in ((1, "tab:blue"), (2, "tab:red"), (3, "tab:purple")):
            m = cs.branch == br
            if not m.any():
                continue
            ax.plot(cs.s[m & cs.valid], np.degrees(cs.phi1[m & cs.valid]), ".", ms=2.5, color=c,
                    label=f"branch {'I' * br if br < 3 else br}: on the CS")  # fmt: skip
            ax.plot(cs.s[m & ~cs.valid], np.degrees(cs.phi1[m & ~cs.valid]), ".", ms=1, color=c, alpha=0.25,
                    label=f"branch {'I' * br if br < 3 else br}: not on the CS")  # fmt: skip
        for x, lab in ((g.l1, "B"), (g.l2, "C")):
            ax.axvline(x, color="0.6", lw=0.7, ls=":")
            ax.text(x, 0, f" {lab}", fontsize=7, color="0.4", va="bottom")
        ax.set_title(f"mapping: {name}")
        ax.set_xlabel("s (mm, from the tip A)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("conjugate angle φ1* (deg)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("conjugate zones of the flexspline flank (convex | line | concave)")
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def plot_cs_profile(cs, tooth, kin, settings: Mapping[str, Any], n_poses: int = 41):
    """The CS tooth space with the FS tooth posed through the mesh, the conjugate branches
    coloured: a picture of the swept region and its boundary (seed §3.2)."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(7.5, 6.5))
    outline = tooth.outline_points(60, 8)
    lo, hi = cs.settings.get("pose_window_deg", [-60, 60])
    for p in np.radians(np.linspace(lo, hi, n_poses)):
        q = kin.transform(np.array(p), outline)
        ax.plot(q[:, 0], q[:, 1], color="0.75", lw=0.4)
    one = cs.outline_one(24)
    ax.plot(one[:, 0], one[:, 1], color="k", lw=1.4, label="circular spline")
    for br, c, lab in ((1, "tab:blue", "branch I points"), (2, "tab:red", "branch II points"),
                       (0, "tab:green", "corner-trajectory points")):  # fmt: skip
        m = cs.flank_branch == br
        if m.any():
            ax.plot(cs.flank[m, 0], cs.flank[m, 1], ".", ms=2, color=c, label=lab)
    half = math.pi / cs.z
    a = np.linspace(-half, half, 100)
    for r, lab in ((cs.r_tip, "CS tip $r_{a2}$"), (cs.r_root, "CS root $r_{f2}$")):
        ax.plot(*polar_point(r, a).T, "--", lw=0.6, label=lab)
    ax.set_aspect("equal")
    ax.set_xlim(-1.05 * cs.r_root * math.sin(half), 1.05 * cs.r_root * math.sin(half))
    ax.set_ylim(cs.r_tip - 0.35, cs.r_root + 0.08)
    return _finish_s2(fig, ax, f"{settings.get('design', '')}: CS tooth space and the FS tooth in mesh "
                      f"({cs.settings['mapping']})", settings)  # fmt: skip


def plot_backlash(analyses: dict[str, Any], settings: Mapping[str, Any]):
    """Backlash J(ψ) over a WG revolution for one or more designs (seed §3.3), per flank, and the
    flank clearance j(φ1) along the tooth path that it is built from."""
    plt = _mpl()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(10, 7.5))
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:red")
    for (label, a), c in zip(analyses.items(), colours):
        b = a.backlash
        psi = np.degrees(b.psi)
        ax.plot(psi, b.J_right * 1e3, "-", color=c, lw=1.2, label=f"{label}: right flank")
        ax.plot(psi, b.J_left * 1e3, "--", color=c, lw=1.0, label=f"{label}: left flank")
        ax2.plot(np.degrees(b.phi1), b.j_right * 1e3, "-", color=c, lw=1.2, label=f"{label}: right flank")
        ax2.plot(np.degrees(b.phi1), b.j_left * 1e3, "--", color=c, lw=1.0, label=f"{label}: left flank")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("wave-generator angle ψ (deg)")
    ax.set_ylabel("backlash J(ψ) (µm)")
    ax.set_title("backlash over a WG revolution: min over the engaged teeth")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    ax2.axhline(0, color="k", lw=0.6)
    ax2.set_xlabel("tooth position φ1 (deg from the WG major axis)")
    ax2.set_ylabel("flank clearance j(φ1) (µm)")
    ax2.set_yscale("symlog", linthresh=1.0)
    ax2.set_title("clearance of one tooth along its path (every tooth follows it)")
    ax2.legend(fontsize=7, ncol=2)
    ax2.grid(alpha=0.3)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def plot_trajectory(analysis, settings: Mapping[str, Any], n_poses: int = 31):
    """The FS tooth moving through a CS tooth space over a WG revolution (seed §3.2): the tooth
    outline at poses through the mesh and the closed loops traced by its tip and pitch point."""
    from ..geometry.profile import flex_tooth
    from ..meshing.kinematics import kinematics

    plt = _mpl()
    d = analysis.design
    kin, tooth = kinematics(d), flex_tooth(d)
    cs, tr = analysis.cs, analysis.trajectory
    fig, ax = plt.subplots(figsize=(8, 7))
    pitch = _draw_cs(ax, cs)
    outline = tooth.outline_points(40, 6)
    lo, hi = analysis.backlash.window
    for p in np.linspace(lo, hi, n_poses):
        q = kin.transform(np.array(p), outline)
        ax.plot(q[:, 0], q[:, 1], color="tab:blue", lw=0.35, alpha=0.6)
    ax.plot(tr.tip[:, 0], tr.tip[:, 1], color="tab:red", lw=1.5, label="tooth-tip centre, φ1 ∈ [−90°, 90°]")
    ax.plot(tr.pitch_point[:, 0], tr.pitch_point[:, 1], color="tab:orange", lw=1.2, label="tooth pitch point")
    verdict = "no intersection" if tr.clear else f"INTERSECTS by {tr.max_overlap_mm * 1e3:.3f} µm"
    if not tr.clear:
        ax.plot(*tr.worst_point, "x", color="red", ms=10, mew=2, label="where the clearance is smallest")
    ax.set_aspect("equal")
    w = 1.6 * cs.r_root * math.sin(pitch / 2)
    ax.set_xlim(-w, w)
    ax.set_ylim(cs.r_tip - 0.9, cs.r_root + 0.1)
    return _finish_s2(fig, ax, f"{d.name}: FS tooth trajectory in the CS ({cs.settings.get('cs_definition')}): {verdict}",
                      settings)  # fmt: skip


def plot_flank_clearance(s, d, phi1, settings: Mapping[str, Any], title: str):
    """Clearance d(s) along the right flank at a few tooth positions φ1."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(8, 4.8))
    for row, p in zip(d, phi1):
        ax.plot(s, row * 1e3, lw=1.1, label=f"φ1 = {math.degrees(p):.2f}°")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_yscale("symlog", linthresh=1.0)
    lo = min(-2.0, float(np.nanmin(d)) * 1e3 * 1.5)
    ax.set_ylim(lo, 100.0)  # far from contact the normal may meet a distant part of the CS
    ax.set_xlabel("s (mm, from the tip A)")
    ax.set_ylabel("normal clearance d(s) (µm)")
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def plot_profiles(analysis, settings: Mapping[str, Any]):
    """FS and CS tooth profiles together: the FS tooth undeformed at the major axis position
    r_m + u0 inside the CS tooth space, and the CS outline of three pitches."""
    from ..geometry.profile import flex_tooth, place_on_ring

    plt = _mpl()
    d, cs = analysis.design, analysis.cs
    tooth = flex_tooth(d)
    fig, ax = plt.subplots(figsize=(10, 3.8))
    _draw_cs(ax, cs)
    fs = np.vstack([tooth.outline_points(80, 12), tooth.outline()[-1].end])
    for j in (-1, 0, 1):
        q = place_on_ring(fs, -2 * math.pi * j / tooth.z, d.r_m + d.u0)
        ax.plot(
            q[:, 0], q[:, 1], color="tab:blue", lw=1.1, label="flexspline (undeformed, at r_m + u0)" if j == 0 else None
        )
    ax.set_aspect("equal")
    return _finish_s2(fig, ax, f"{d.name}: tooth profiles ({cs.settings.get('cs_definition')} CS)", settings)


def plot_convergence(history: list[dict[str, float]], settings: Mapping[str, Any]):
    """Best objective value per generation."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(7, 4))
    g = [h["generation"] for h in history]
    ax.plot(g, [h["best_F"] for h in history], "o-", ms=3)
    ax.set_xlabel("generation")
    ax.set_ylabel("best F = w1·J/j_ref + w2·(1 − h_e/h_ref)")
    ax.set_title("differential evolution: convergence")
    ax.grid(alpha=0.3)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig


def plot_pareto(front: ParetoFront, points: dict[str, tuple[float, float]], settings: Mapping[str, Any]):
    """The (J, h_e) Pareto front with labelled designs (initial, weighted-sum optimum)."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(7, 5))
    if len(front.J_um):
        ax.plot(front.J_um, front.h_e_mm, "o-", ms=4, color="tab:blue", label="NSGA-II front")
    for (label, (J, h)), m in zip(points.items(), ("s", "*", "D", "^")):
        ax.plot([J], [h], m, ms=10, label=label)
    ax.set_xlabel(f"backlash metric J = {settings.get('metric', '')} (µm)")
    ax.set_ylabel("effective meshing height h_e (mm)")
    ax.set_title("trade-off of backlash and meshing height")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig


def plot_drawing(loops: dict[str, list], settings: Mapping[str, Any], detail_center=(0.0, 28.3), detail_half=1.2,
                 detail_runs: dict[str, list] | None = None):  # fmt: skip
    """A 2-D drawing of the part outlines (top view) with a detail of the mesh at the major axis.

    ``loops`` : {part: closed loops (N, 2) mm} for the overview (and the detail, unless
    ``detail_runs`` = {part: open polylines} gives finer ones clipped to the detail window)."""
    plt = _mpl()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 6.5))
    colours = {"flexspline": "tab:blue", "circular spline": "k", "wave generator": "tab:orange"}
    for name, ls in loops.items():
        for i, lp in enumerate(ls):
            closed = np.vstack([lp, lp[:1]])
            for a in (ax, ax2) if detail_runs is None else (ax,):
                a.plot(closed[:, 0], closed[:, 1], color=colours.get(name, "k"), lw=0.5 if a is ax else 1.0,
                       label=name if (i == 0 and a is ax) else None)  # fmt: skip
    for name, runs in (detail_runs or {}).items():
        for run in runs:
            ax2.plot(run[:, 0], run[:, 1], color=colours.get(name, "k"), lw=1.0)
    for a in (ax, ax2):
        a.set_aspect("equal")
        a.grid(alpha=0.3)
        a.set_xlabel("X (mm)")
        a.set_ylabel("Y (mm)")
    cx, cy = detail_center
    ax2.set_xlim(cx - detail_half, cx + detail_half)
    ax2.set_ylim(cy - 0.8 * detail_half, cy + 0.8 * detail_half)
    ax.set_title(f"{settings.get('design', '')}: outlines (undeformed FS, CS, WG cam)")
    ax2.set_title("detail at the major axis")
    ax.legend(fontsize=8, loc="upper right")
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def plot_check(result, settings: Mapping[str, Any]):
    """Overlap area and minimum clearance against the WG angle."""
    plt = _mpl()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    psi = np.degrees(result.psi)
    ax.plot(psi, result.overlap_area_mm2 * 1e6, "-", color="tab:red")
    ax.set_ylabel("overlap area (µm²)")
    ax.set_title("interference check: FS teeth ∩ CS (manifold3d booleans)")
    ax.grid(alpha=0.3)
    ax2.plot(psi, result.min_clearance_mm * 1e3, "-", color="tab:blue")
    ax2.axhline(0, color="k", lw=0.6)
    ax2.set_ylabel("minimum clearance (µm)")
    ax2.set_xlabel("wave-generator angle ψ (deg)")
    ax2.grid(alpha=0.3)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def plot_worst(tooth_poly, patch, tooth: int, psi_deg: float, settings: Mapping[str, Any], overlap=()):
    """The worst angle, zoomed on the worst tooth: the posed FS tooth over the CS patch."""
    plt = _mpl()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5.5))
    for a in (ax, ax2):
        a.fill(patch[:, 0], patch[:, 1], color="0.8", label="circular spline")
        a.fill(tooth_poly[:, 0], tooth_poly[:, 1], color="tab:blue", alpha=0.45, label=f"FS tooth {tooth}")
        a.plot(tooth_poly[:, 0], tooth_poly[:, 1], color="tab:blue", lw=0.8)
        a.set_aspect("equal")
        a.grid(alpha=0.3)
    for k, ov in enumerate(overlap):
        for a in (ax, ax2):
            a.fill(ov[:, 0], ov[:, 1], color="red", label="overlap" if (k == 0 and a is ax) else None)
    c = tooth_poly.mean(axis=0)
    ax.set_xlim(c[0] - 1.0, c[0] + 1.0)
    ax.set_ylim(c[1] - 0.6, c[1] + 0.9)
    if len(overlap):
        # zoom on the deepest overlap piece (the largest), with a few µm around it
        big = max(overlap, key=lambda p: np.ptp(p[:, 0]) * np.ptp(p[:, 1]))
        lo, hi = big.min(axis=0), big.max(axis=0)
        mid, half = 0.5 * (lo + hi), 0.6 * np.max(hi - lo) + 2e-3
        ax2.set_xlim(mid[0] - half, mid[0] + half)
        ax2.set_ylim(mid[1] - half, mid[1] + half)
        ax2.set_title("zoom on the overlap")
    else:
        top = tooth_poly[np.argmax(tooth_poly[:, 1])]
        ax2.set_xlim(top[0] - 0.25, top[0] + 0.35)
        ax2.set_ylim(top[1] - 0.45, top[1] + 0.1)
        ax2.set_title("zoom: no overlap")
    ax.set_title(f"worst WG angle ψ = {psi_deg:.2f}°, tooth {tooth}")
    ax.legend(fontsize=8, loc="lower right")
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def plot_render(meshes: dict[str, tuple[Any, Any, tuple[float, float, float]]], settings: Mapping[str, Any],
                zoom: tuple[float, float, float] | None = None, title: str = ""):  # fmt: skip
    """A shaded 3-D rendering of triangle meshes {name: (vertices (N, 3), faces (M, 3), rgb)}:
    the whole assembly and, with ``zoom`` = (x, y, half-width), a close-up of the mesh there."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = _mpl()
    n = 2 if zoom else 1
    fig = plt.figure(figsize=(7 * n, 6.5))
    light = np.array([0.3, -0.5, 0.8])
    light /= np.linalg.norm(light)
    for k in range(n):
        ax = fig.add_subplot(1, n, k + 1, projection="3d")
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        for V, F, rgb in meshes.values():
            V, F = np.asarray(V), np.asarray(F)
            if k == 1 and zoom is not None:  # the top of the face width around the zoom point: end faces, flanks
                x0, y0, h = zoom
                tri_all = V[F]
                inside = np.all((np.abs(tri_all[:, :, 0] - x0) < h) & (np.abs(tri_all[:, :, 1] - y0) < h), axis=1)
                F = F[inside & (tri_all[:, :, 2].max(axis=1) > V[:, 2].max() - 0.3 * h)]
            if len(F) == 0:
                continue
            tri = V[F]
            nrm = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
            nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
            shade = 0.35 + 0.65 * np.abs(nrm @ light)
            cols = np.clip(np.asarray(rgb)[None, :] * shade[:, None], 0, 1)
            ax.add_collection3d(Poly3DCollection(tri, facecolors=cols, edgecolors="none", linewidths=0))
            lo, hi = np.minimum(lo, tri.reshape(-1, 3).min(0)), np.maximum(hi, tri.reshape(-1, 3).max(0))
        mid, span = 0.5 * (lo + hi), 0.5 * np.max(hi - lo)
        if k == 1 and zoom is not None:
            mid[:2], span = zoom[:2], zoom[2]
            mid[2] = hi[2] - span
        ax.set_xlim(mid[0] - span, mid[0] + span)
        ax.set_ylim(mid[1] - span, mid[1] + span)
        ax.set_zlim(mid[2] - span, mid[2] + span)
        ax.view_init(elev=35 if k == 0 else 62, azim=-60 if k == 0 else -95)
        ax.set_axis_off()
        ax.set_title(title if k == 0 else "the meshing zone at the WG major axis")
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig
