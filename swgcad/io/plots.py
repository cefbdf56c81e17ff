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


def _legend_outside(ax, **kw):
    """The legend beside the axes, right of the plot area, where it hides no data."""
    return ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)


def _legend_below(fig, ax, ncol: int, y: float = 0.045):
    """One legend for the figure under the plots, above the settings footer."""
    handles, labels = ax.get_legend_handles_labels()
    return fig.legend(handles, labels, fontsize=7, loc="lower center", bbox_to_anchor=(0.5, y), ncol=ncol,
                      frameon=False, markerscale=2.5)  # fmt: skip


def _finish_s2(fig, ax, title: str, settings: Mapping[str, Any]):
    """Labels, legend, grid and the settings footer of a figure drawn in the CS frame S2."""
    ax.set_xlabel("$X_2$ (mm)")
    ax.set_ylabel("$Y_2$ (mm)")
    ax.set_title(title)
    _legend_outside(ax)
    ax.grid(alpha=0.3)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def plot_profile(tooth, design, settings: Mapping[str, Any]):
    """The flexspline DCA tooth in S1: segments coloured, arc centres, pitch line, normals; below
    it three teeth of the undeformed ring.  The panels are sized to their data (equal aspect), the
    legends sit beside the plots, and the point labels inside the tooth, away from the normals."""
    from ..geometry.profile import SEGMENT_NAMES, sample_segment

    plt = _mpl()
    g = tooth.geometry
    colours = {"convex": "tab:red", "line": "tab:green", "concave": "tab:blue", "tip": "0.3", "root": "0.3"}
    segs = [(seg, np.vstack([sample_segment(seg, 200), seg.end])) for seg in tooth.outline()]
    rings = [_fs_pitches(tooth, tooth.r_m, 0.0)]
    a = np.linspace(-3 * math.pi / tooth.z, 3 * math.pi / tooth.z, 200)
    circles = [(polar_point(r, a), lab) for r, lab in ((design.gear.r1, "pitch circle r1"),
                                                        (tooth.r_m, "neutral circle r_m"))]  # fmt: skip
    s, xy, n = tooth.sample(13)
    arrow = 0.15 * design.m  # the normals drawn 0.15·m long, in data units
    pts1 = np.vstack([q for _, q in segs] + [np.array([g.O_a, g.O_f]), xy + arrow * n])
    pts2 = np.vstack(rings + [c for c, _ in circles])

    def span(p, pad):
        lo, hi = p.min(axis=0), p.max(axis=0)
        return lo - pad * (hi - lo), hi + pad * (hi - lo)

    (lo1, hi1), (lo2, hi2) = span(pts1, 0.04), span(pts2, 0.05)
    w_in = 7.0  # plot width, inches; the legends take the rest
    h1 = w_in * (hi1[1] - lo1[1]) / (hi1[0] - lo1[0])
    h2 = w_in * (hi2[1] - lo2[1]) / (hi2[0] - lo2[0])
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(w_in + 3.2, h1 + h2 + 2.0), gridspec_kw={"height_ratios": [h1, h2]})
    for seg, pts in segs:
        ax.plot(pts[:, 0], pts[:, 1], color=colours.get(seg.label, "k"), lw=1.6)
    for name, c in zip(SEGMENT_NAMES, ("tab:red", "tab:green", "tab:blue")):
        ax.plot([], [], color=c, label=name)
    ax.axhline(g.y_p, color="0.5", ls="--", lw=0.8, label="pitch line")
    ax.plot(*g.O_a, "x", color="tab:red", label="convex centre $O_a$")
    ax.plot(*g.O_f, "x", color="tab:blue", label="concave centre $O_f$")
    ax.quiver(xy[:, 0], xy[:, 1], n[:, 0], n[:, 1], angles="xy", scale_units="xy", scale=1.0 / arrow, width=0.003,
              color="0.4", label=f"flank normals ({arrow:.3g} mm)")  # fmt: skip
    for p, lab in ((g.A, "A"), (g.B, "B"), (g.C, "C"), (g.D, "D")):
        ax.plot(*p, "o", ms=3, color="k")
        # inside the tooth (to the left of the right flank): the normals point outward, right
        ax.annotate(lab, p, textcoords="offset points", xytext=(-5, -3 if lab != "A" else -9), fontsize=8,
                    ha="right", va="center", gid=f"label {lab}")  # fmt: skip
    ax.set_xlim(lo1[0], hi1[0])
    ax.set_ylim(lo1[1], hi1[1])
    ax.set_aspect("equal")
    ax.set_xlabel("$x_1$ (mm)")
    ax.set_ylabel("$y_1$ (mm, from the neutral line)")
    ax.set_title(f"{design.name}: flexspline DCA tooth (S1)")
    _legend_outside(ax)
    ax.grid(alpha=0.3)
    for q in rings:
        ax2.plot(q[:, 0], q[:, 1], color="k", lw=1)
    for circle, lab in circles:
        ax2.plot(circle[:, 0], circle[:, 1], "--", lw=0.7, label=lab)
    ax2.set_xlim(lo2[0], hi2[0])
    ax2.set_ylim(lo2[1], hi2[1])
    ax2.set_aspect("equal")
    ax2.set_title("three teeth of the undeformed flexspline")
    ax2.set_xlabel("X (mm)")
    ax2.set_ylabel("Y (mm)")
    _legend_outside(ax2)
    ax2.grid(alpha=0.3)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def _tint(colour, white: float):
    """``colour`` mixed with ``white`` (0…1) parts of white, opaque (an RGB tuple)."""
    from matplotlib.colors import to_rgb

    return tuple(1 - (1 - c) * (1 - white) for c in to_rgb(colour))


def plot_conjugate_zones(results: dict[str, Any], tooth, settings: Mapping[str, Any]):
    """φ1* against s for both branches (seed §3.1), one panel per mapping in ``results``.

    Points on the CS are drawn full colour, points not on the CS (inside the swept region) as
    open rings in a lighter, opaque tint of the branch colour, so both stay readable; one legend
    below the panels."""
    plt = _mpl()
    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(max(4.2 * n + 1, 8.0), 5.4), squeeze=False, sharey=True)
    g = tooth.geometry
    for ax, (name, cs) in zip(axes[0], results.items()):
        for br, c in ((1, "tab:blue"), (2, "tab:red"), (3, "tab:purple")):
            m = cs.branch == br
            if not m.any():
                continue
            roman = "I" * br if br < 3 else str(br)
            off = m & ~cs.valid
            ax.plot(cs.s[off], np.degrees(cs.phi1[off]), "o", ms=2.6, mew=0.6, mfc="none", mec=_tint(c, 0.45),
                    label=f"branch {roman}: not on the CS", gid=f"branch {roman} off")  # fmt: skip
            on = m & cs.valid
            ax.plot(cs.s[on], np.degrees(cs.phi1[on]), ".", ms=3.5, color=c, label=f"branch {roman}: on the CS",
                    gid=f"branch {roman} on")  # fmt: skip
        for x, lab in ((g.l1, "B"), (g.l2, "C")):
            ax.axvline(x, color="0.6", lw=0.7, ls=":")
            ax.text(x, 1.0, f" {lab}", fontsize=7, color="0.4", va="top", transform=ax.get_xaxis_transform())
        ax.set_title(f"mapping: {name}")
        ax.set_xlabel("s (mm, from the tip A)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("conjugate angle φ1* (deg)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: labels[i])
    fig.legend([handles[i] for i in order], [labels[i] for i in order], fontsize=7.5, loc="lower center",
               bbox_to_anchor=(0.5, 0.04), ncol=4, frameon=False, markerscale=2.0)  # fmt: skip
    fig.suptitle("conjugate zones of the flexspline flank (convex | line | concave)")
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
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
    flank clearance j(φ1) along the tooth path that it is built from.

    The grey band is the solver's resolution, the interference tolerance ±ε (``clear_tol_um`` of
    the analysis settings, :data:`~swgcad.tolerances.CLEAR_TOL_M`·m): a clearance inside it is
    contact, only one below −ε is interference.  The legend sits beside the plots."""
    plt = _mpl()
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(11, 7.5))
    colours = ("tab:blue", "tab:orange", "tab:green", "tab:red")
    eps = max(float(a.settings.get("clear_tol_um", 0.0)) for a in analyses.values())
    lo_j, hi_j = np.inf, -np.inf
    for (label, a), c in zip(analyses.items(), colours):
        b = a.backlash
        psi = np.degrees(b.psi)
        ax.plot(psi, b.J_right * 1e3, "-", color=c, lw=1.2, label=f"{label}: right flank")
        ax.plot(psi, b.J_left * 1e3, "--", color=c, lw=1.0, label=f"{label}: left flank")
        ax2.plot(np.degrees(b.phi1), b.j_right * 1e3, "-", color=c, lw=1.2, label=f"{label}: right flank")
        ax2.plot(np.degrees(b.phi1), b.j_left * 1e3, "--", color=c, lw=1.0, label=f"{label}: left flank")
        both = np.r_[b.J_right, b.J_left] * 1e3
        lo_j, hi_j = min(lo_j, float(np.nanmin(both))), max(hi_j, float(np.nanmax(both)))
    if eps > 0:
        band = f"solver resolution ±ε = ±{eps:.3g} µm:\ninside it is contact,\nbelow −ε interference"
        for a_ in (ax, ax2):
            a_.axhspan(-eps, eps, color="0.55", alpha=0.25, lw=0, zorder=0, label=band if a_ is ax else None)
        # the band always shows: noise of a few nm inside it must not read as interference
        lo, hi = min(lo_j, -eps), max(hi_j, eps)
        pad = 0.12 * (hi - lo)
        ax.set_ylim(lo - pad, hi + pad)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("wave-generator angle ψ (deg)")
    ax.set_ylabel("backlash J(ψ) (µm)")
    ax.set_title("backlash over a WG revolution: min over the engaged teeth")
    _legend_outside(ax)
    ax.grid(alpha=0.3)
    ax2.axhline(0, color="k", lw=0.6)
    ax2.set_xlabel("tooth position φ1 (deg from the WG major axis)")
    ax2.set_ylabel("flank clearance j(φ1) (µm)")
    ax2.set_yscale("symlog", linthresh=1.0)
    ax2.set_title("clearance of one tooth along its path (every tooth follows it; lines as above)")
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


def _fs_pitches(tooth, r: float, shift: float, pitches=(-1, 0, 1)):
    """Consecutive pitches of the undeformed flexspline ring (neutral radius ``r``) as one polyline,
    shifted by ``shift`` mm along +Y, (M, 2) mm.

    :meth:`FlexTooth.outline_points` leaves out the end of a pitch (it is the start of the next,
    so the pitches chain into a ring); plotting each pitch alone left a gap of one root sample
    between teeth.  The root arcs are circles about the gear centre (0, −r) of S1, so the ring is
    placed at radius ``r`` and moved as a whole — placing each pitch at a larger radius would
    tear the root circle apart between the pitches."""
    from ..geometry.profile import place_on_ring

    one = tooth.outline_points(80, 12)
    parts = [place_on_ring(one, -2 * math.pi * j / tooth.z, r) for j in pitches]
    end = place_on_ring(np.array([tooth.outline()[-1].end]), -2 * math.pi * pitches[-1] / tooth.z, r)
    return np.vstack(parts + [end]) + np.array([0.0, shift])


def plot_profiles(analysis, settings: Mapping[str, Any]):
    """FS and CS tooth profiles together: the FS tooth undeformed, its ring moved by u0 along the
    major axis (so the tooth there sits at r_m + u0) inside the CS tooth space, and the CS outline
    of three pitches."""
    from ..geometry.profile import flex_tooth

    plt = _mpl()
    d, cs = analysis.design, analysis.cs
    tooth = flex_tooth(d)
    q = _fs_pitches(tooth, d.r_m, d.u0)
    cs_pts = np.vstack([rotate_cw(cs.outline(), j * 2 * math.pi / cs.z) for j in (-1, 0, 1)])
    both = np.vstack([q, cs_pts])
    aspect = np.ptp(both[:, 1]) / np.ptp(both[:, 0])
    fig, ax = plt.subplots(figsize=(12, 1.5 + 8.6 * aspect))  # the plot about 8.5 in wide, no empty band
    _draw_cs(ax, cs)
    ax.plot(
        q[:, 0], q[:, 1], color="tab:blue", lw=1.1, label="flexspline (undeformed ring moved by u0)", gid="flexspline"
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
    """The (J, h_e) Pareto front with labelled designs (initial, weighted-sum optimum).

    The front is drawn over the labelled designs (open markers), so a front point at the same
    place stays in sight; a front of one point is said so, in the legend and on the plot."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(8.5, 5))
    n = len(front.J_um)
    for (label, (J, h)), m, c in zip(points.items(), "s*D^", ("tab:green", "tab:orange", "tab:purple", "tab:brown")):
        ax.plot([J], [h], m, ms=13, mfc="none", mec=c, mew=1.6, label=label, zorder=2)
    if n:
        what = f"NSGA-II front ({n} non-dominated point{'s' if n != 1 else ''})"
        ax.plot(front.J_um, front.h_e_mm, "o-", ms=5, color="tab:blue", label=what, zorder=3, gid="front")
    if n == 1:
        ax.annotate("the front has a single point: no other design in the run trades\n"
                    "backlash against height (a larger --popsize or budget may find more)",
                    (front.J_um[0], front.h_e_mm[0]), textcoords="offset points", xytext=(12, -28), fontsize=7.5,
                    arrowprops={"arrowstyle": "->", "color": "0.4"}, color="0.25", gid="single point")  # fmt: skip
    xs = np.r_[front.J_um, [p[0] for p in points.values()]]
    xs = xs[np.isfinite(xs)]
    if len(xs) and np.ptp(xs) < 1e-3:  # every J equal (often all 0): a readable, non-degenerate axis
        ax.set_xlim(xs.min() - 0.05, xs.min() + 0.25)
    ax.set_xlabel(f"backlash metric J = {settings.get('metric', '')} (µm)")
    ax.set_ylabel("effective meshing height h_e (mm)")
    ax.set_title("trade-off of backlash and meshing height")
    _legend_outside(ax)
    ax.grid(alpha=0.3)
    _footer(fig, {"front_points": n, **settings})
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return fig


def plot_drawing(loops: dict[str, list], settings: Mapping[str, Any], detail_center=(0.0, 28.3), detail_half=1.2,
                 detail_runs: dict[str, list] | None = None, title: str | None = None,
                 detail_title: str = "detail at the major axis"):  # fmt: skip
    """A 2-D drawing of the part outlines (top view) with a detail of the mesh at the major axis.

    ``loops`` : {part: closed loops (N, 2) mm} for the overview (and the detail, unless
    ``detail_runs`` = {part: open polylines} gives finer ones clipped to the detail window).
    The overview is square; the detail, under it, is ``detail_center`` ± ``detail_half`` wide and
    as tall as the outlines inside that width reach, so it has no empty band; the figure is
    sized to both, with the title clear of the top edge."""
    plt = _mpl()
    colours = {"flexspline": "tab:blue", "circular spline": "k", "wave generator": "tab:orange"}
    cx, cy = detail_center
    runs = (
        detail_runs if detail_runs is not None else {k: [np.vstack([lp, lp[:1]]) for lp in v] for k, v in loops.items()}
    )
    # the teeth: within 0.6·half (2 m at the default half width of 3.43 m) of the centre radially,
    # so the bore far below does not stretch the panel into an empty band
    near = [r[(np.abs(r[:, 0] - cx) <= detail_half) & (np.abs(r[:, 1] - cy) <= 0.6 * detail_half)]
            for rs in runs.values() for r in rs]  # fmt: skip
    near_pts = np.vstack([p for p in near if len(p)] or [np.array([[cx, cy]])])
    y0, y1 = float(near_pts[:, 1].min()), float(near_pts[:, 1].max())
    pad = 0.08 * max(y1 - y0, 0.1 * detail_half)
    y0, y1 = y0 - pad, y1 + pad
    w_in = 7.0
    h2 = w_in * (y1 - y0) / (2 * detail_half)
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(w_in + 2.6, w_in + h2 + 2.4),
                                  gridspec_kw={"height_ratios": [w_in, h2]})  # fmt: skip
    ax.set_anchor("W")  # the square overview at the left, its legend beside it
    ax2.set_anchor("W")
    for name, ls in loops.items():
        for i, lp in enumerate(ls):
            closed = np.vstack([lp, lp[:1]])
            ax.plot(closed[:, 0], closed[:, 1], color=colours.get(name, "k"), lw=0.5, label=name if i == 0 else None)
    for name, rs in runs.items():
        for run in rs:
            ax2.plot(run[:, 0], run[:, 1], color=colours.get(name, "k"), lw=1.0)
    ax.add_patch(plt.Rectangle((cx - detail_half, y0), 2 * detail_half, y1 - y0, fill=False, color="tab:red", lw=0.8,
                               label="detail below"))  # fmt: skip
    for a in (ax, ax2):
        a.set_aspect("equal")
        a.grid(alpha=0.3)
        a.set_xlabel("X (mm)")
        a.set_ylabel("Y (mm)")
    ax2.set_xlim(cx - detail_half, cx + detail_half)
    ax2.set_ylim(y0, y1)
    ax.set_title(title or f"{settings.get('design', '')}: outlines (undeformed FS, CS, WG cam)", pad=10)
    ax2.set_title(detail_title)
    _legend_outside(ax)
    _footer(fig, settings)
    fig.tight_layout(rect=(0, 0.03, 1, 0.985))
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


def _clip_polygons(tri, lo, hi) -> list:
    """Polygons (3-D) clipped to the box ``lo`` ≤ p ≤ ``hi`` (Sutherland–Hodgman, one plane
    at a time): a face that runs out of the detail is cut at its edge, not drawn past it."""
    out = []
    for poly in tri:
        pts = list(poly)
        for axis in range(3):
            for bound, sign in ((lo[axis], 1.0), (hi[axis], -1.0)):
                if not pts:
                    break
                res = []
                for i, p in enumerate(pts):
                    q = pts[i - 1]
                    dp, dq = sign * (p[axis] - bound), sign * (q[axis] - bound)
                    if dp >= 0:
                        if dq < 0:
                            res.append(q + (p - q) * (dq / (dq - dp)))
                        res.append(p)
                    elif dq >= 0:
                        res.append(q + (p - q) * (dq / (dq - dp)))
                pts = res
        if len(pts) >= 3:
            out.append(np.array(pts))
    return out


def _nice_length(x: float) -> float:
    """The largest of 1, 2, 5 × 10^k not above ``x``."""
    k = math.floor(math.log10(x))
    return max(m * 10.0**k for m in (1, 2, 5) if m * 10.0**k <= x)


def plot_render(meshes: dict[str, tuple[Any, Any, tuple[float, float, float]]], settings: Mapping[str, Any],
                zoom: tuple[float, float, float] | None = None, title: str = ""):  # fmt: skip
    """A shaded 3-D rendering of triangle meshes {name: (vertices (N, 3), faces (M, 3), rgb)}:
    the whole assembly and, with ``zoom`` = (x, y, half-width), a close-up of the mesh there.

    Each view's box has the proportions of what it shows, so the model fills the panel; the
    close-up is clipped to its box (depth ``half-width`` below the top face) and carries a scale
    bar."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    plt = _mpl()
    n = 2 if zoom else 1
    fig = plt.figure(figsize=(7.5 * n, 6.5))
    light = np.array([0.3, -0.5, 0.8])
    light /= np.linalg.norm(light)
    for k in range(n):
        # the close-up draws in order (its parts sit side by side there), so the scale bar stays on top
        ax = fig.add_subplot(1, n, k + 1, projection="3d", computed_zorder=k == 0)
        lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
        box = None
        if k == 1 and zoom is not None:
            x0, y0, h = zoom
            top = max(float(np.asarray(V)[:, 2].max()) for V, _, _ in meshes.values())
            box = (np.array([x0 - h, y0 - h, top - h]), np.array([x0 + h, y0 + h, top]))
        for V, F, rgb in meshes.values():
            V, F = np.asarray(V), np.asarray(F)
            tri = V[F]
            if box is not None:  # the faces that reach into the box, cut at its walls
                inside = np.all((tri.max(axis=1) >= box[0]) & (tri.min(axis=1) <= box[1]), axis=1)
                polys = _clip_polygons(tri[inside], *box)
            else:
                polys = list(tri)
            if not polys:
                continue
            first3 = tri if box is None else np.array([p[:3] for p in polys])  # the plane of each polygon
            nrm = np.cross(first3[:, 1] - first3[:, 0], first3[:, 2] - first3[:, 0])
            nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-300)
            shade = 0.35 + 0.65 * np.abs(nrm @ light)
            cols = np.clip(np.asarray(rgb)[None, :] * shade[:, None], 0, 1)
            ax.add_collection3d(Poly3DCollection(polys, facecolors=cols, edgecolors="none", linewidths=0))
            allp = tri.reshape(-1, 3) if box is None else np.vstack(polys)
            lo, hi = np.minimum(lo, allp.min(0)), np.maximum(hi, allp.max(0))
        if box is not None:
            lo, hi = box
        ext = np.maximum(hi - lo, 1e-9)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(ext), zoom=1.12 if k == 0 else 1.0)  # true proportions, filling the panel
        if box is not None:  # a scale bar along X on the top face, at the front edge of the box
            L = _nice_length(0.4 * ext[0])
            xb, yb, zb = lo[0] + 0.08 * ext[0], lo[1] + 0.04 * ext[1], hi[2]
            ax.plot(
                [xb, xb + L], [yb, yb], [zb, zb], color="k", lw=3, solid_capstyle="butt", gid="scale bar", zorder=10
            )
            ax.text(xb + L / 2, yb, zb, f"{L:g} mm\n", color="k", fontsize=9, ha="center", va="bottom", zorder=11,
                    bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})  # fmt: skip
        ax.view_init(elev=35 if k == 0 else 62, azim=-60 if k == 0 else -95)
        ax.set_axis_off()
        ax.set_title(title if k == 0 else "the meshing zone at the WG major axis")
    _footer(fig, {**settings, **({"detail_half_width_mm": zoom[2]} if zoom else {})})
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.04, top=0.95, wspace=0.0)
    return fig
