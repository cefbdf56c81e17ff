"""The figures read as they should (issue 17 item 5): measured on the drawn figure, in display
coordinates or in rendered pixels, never by reading the plotting code's parameters back.

- no legend sits on a data line (the lines' points, densified, against the legend's box);
- the backlash figure shows the solver's resolution band ±ε of the analysis settings;
- the flexspline root line has no gap between pitches (profiles and the ring of fs_tooth);
- the fs_tooth panels fill the figure, and the point labels B, C do not touch the normals;
- the conjugate zones' "not on the CS" points stand out from white;
- a one-point Pareto front stays visible over the labelled designs and says it has one point;
- the drawing's title is clear of the top edge and the detail panel is filled by the teeth;
- the render's model fills its panel, the close-up stays inside its box and has a scale bar.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import swgcad
from swgcad.analysis.summary import analyze
from swgcad.geometry.frames import rotate_cw
from swgcad.geometry.profile import flex_tooth
from swgcad.io import plots
from swgcad.meshing.conjugate import solve
from swgcad.meshing.kinematics import MAPPINGS


@pytest.fixture(scope="module")
def analysis():
    return analyze(swgcad.preset("paper-optimized"))


def _draw(fig):
    fig.canvas.draw()
    return fig.canvas.get_renderer()


def _legends(fig):
    out = list(fig.legends)
    for ax in fig.axes:
        if ax.get_legend() is not None:
            out.append(ax.get_legend())
    return out


def _line_points_px(ax, step_px: float = 2.0):
    """Every visible data line of ``ax`` densified to ``step_px``, in display pixels, clipped to
    the axes box: what the eye sees of the data."""
    box = ax.get_window_extent()
    pts = []
    for line in ax.get_lines():
        xy = np.asarray(line.get_xydata(), dtype=float)
        if not line.get_visible() or len(xy) == 0:
            continue
        d = line.get_transform().transform(xy)
        d = d[np.all(np.isfinite(d), axis=1)]
        if len(d) > 1:
            seg = np.diff(d, axis=0)
            n = np.maximum(1, np.ceil(np.hypot(*seg.T) / step_px)).astype(int)
            d = np.vstack([d[i] + np.linspace(0, 1, k, endpoint=False)[:, None] * seg[i] for i, k in enumerate(n)]
                          + [d[-1:]])  # fmt: skip
        inside = (d[:, 0] >= box.x0) & (d[:, 0] <= box.x1) & (d[:, 1] >= box.y0) & (d[:, 1] <= box.y1)
        pts.append(d[inside])
    return np.vstack(pts) if pts else np.empty((0, 2))


def _legend_hits(fig) -> list[tuple[str, int]]:
    """(legend, number of data-line points under it) for each legend that covers data."""
    _draw(fig)
    hits = []
    for leg in _legends(fig):
        b = leg.get_window_extent()
        for ax in fig.axes:
            p = _line_points_px(ax)
            n = int(np.sum((p[:, 0] > b.x0 + 1) & (p[:, 0] < b.x1 - 1) & (p[:, 1] > b.y0 + 1) & (p[:, 1] < b.y1 - 1)))
            if n:
                hits.append((leg.get_texts()[0].get_text(), n))
    return hits


def _pixels(fig) -> np.ndarray:
    _draw(fig)
    return np.asarray(fig.canvas.buffer_rgba())[:, :, :3].astype(float) / 255.0


def _chain_gaps(lines) -> tuple[float, float]:
    """(the largest gap between the end of one polyline and the start of the next, in X order;
    the largest step inside a polyline, which a bridged gap would show as)."""
    runs = sorted((np.asarray(ln.get_xydata(), float) for ln in lines), key=lambda r: r[0, 0], reverse=True)
    gaps = [float(np.hypot(*(b[0] - a[-1]))) for a, b in zip(runs, runs[1:])]
    inner = max(float(np.hypot(*np.diff(r, axis=0).T).max()) for r in runs)
    return max(gaps, default=0.0), inner


# --------------------------------------------------------------------------- legends
def test_no_legend_covers_a_data_line(analysis):
    tooth = flex_tooth(analysis.design)
    st = {"design": analysis.design.name}
    figs = {
        "backlash": plots.plot_backlash({"a": analysis}, st),
        "profiles": plots.plot_profiles(analysis, st),
        "trajectory": plots.plot_trajectory(analysis, st),
        "fs_tooth": plots.plot_profile(tooth, analysis.design, st),
        "conjugate_zones": plots.plot_conjugate_zones({"distributed": analysis.conjugate}, tooth, st),
        "conjugate_zones, four mappings": plots.plot_conjugate_zones(
            {m: solve(analysis.design, mapping=m) for m in MAPPINGS}, tooth, st
        ),
    }
    bad = {name: h for name, fig in figs.items() if (h := _legend_hits(fig))}
    assert not bad, f"legends on the data (legend, points under it): {bad}"


# --------------------------------------------------------------------------- backlash
def test_backlash_shows_the_solver_resolution_band(analysis):
    eps = analysis.settings["clear_tol_um"]
    assert eps == pytest.approx(swgcad.tolerances.CLEAR_TOL_M * analysis.design.m * 1e3)
    fig = plots.plot_backlash({"a": analysis}, {})
    ax = fig.axes[0]
    _draw(fig)
    bands = []
    for p in ax.patches:
        y = p.get_path().transformed(p.get_patch_transform() + p.get_data_transform() - ax.transData).vertices[:, 1] \
            if hasattr(p, "get_patch_transform") else p.get_xy()[:, 1]  # fmt: skip
        bands.append((float(np.min(y)), float(np.max(y))))
    assert any(lo == pytest.approx(-eps) and hi == pytest.approx(eps) for lo, hi in bands), bands
    lo, hi = ax.get_ylim()
    assert lo < -eps and hi > eps  # the band is in view, so nm noise reads against it
    J = np.r_[analysis.backlash.J_right, analysis.backlash.J_left] * 1e3
    assert np.all(np.abs(J) < eps)  # this design's noise: inside the band (not interference)
    labels = [t.get_text() for leg in _legends(fig) for t in leg.get_texts()]
    assert any("resolution" in t and f"{eps:.3g}" in t for t in labels), labels


# --------------------------------------------------------------------------- FS root line
def test_profiles_flexspline_root_line_has_no_gap(analysis):
    fig = plots.plot_profiles(analysis, {})
    ax = fig.axes[0]
    leg = {t.get_text(): h for t, h in zip(ax.get_legend().get_texts(), ax.get_legend().legend_handles)}
    colour = next(h.get_color() for t, h in leg.items() if t.startswith("flexspline"))
    fs = [ln for ln in ax.get_lines() if ln.get_color() == colour and len(ln.get_xydata()) > 2]
    assert fs
    # pitches drawn one by one at r_m + u0 left 14 µm between them (and one missing root sample each)
    gap, step = _chain_gaps(fs)
    assert gap < 1e-9 and step < 0.1 * analysis.design.m, (gap, step)
    ys = np.vstack([ln.get_xydata() for ln in fs])
    # the tooth on the major axis sits at r_m + u0: its top land at r_m + u0 + the tip height
    top = flex_tooth(analysis.design).tip_radius + analysis.design.u0
    assert ys[:, 1].max() == pytest.approx(top, abs=1e-6)


def test_fs_tooth_ring_has_no_gap_and_the_panels_fill_the_figure():
    d = swgcad.preset("paper-optimized")
    fig = plots.plot_profile(flex_tooth(d), d, {"design": d.name})
    _draw(fig)
    ring_ax = fig.axes[1]
    rings = [ln for ln in ring_ax.get_lines() if ln.get_color() == "k" and len(ln.get_xydata()) > 2]
    gap, step = _chain_gaps(rings)
    assert gap < 1e-9 and step < 0.1 * d.m, (gap, step)
    w, h = fig.get_size_inches() * fig.dpi
    used = sum(ax.get_window_extent().width * ax.get_window_extent().height for ax in fig.axes) / (w * h)
    assert used > 0.4, f"the plots fill {used:.0%} of the figure"


def test_fs_tooth_point_labels_do_not_touch_the_normals():
    d = swgcad.preset("paper-optimized")
    fig = plots.plot_profile(flex_tooth(d), d, {"design": d.name})
    ax = fig.axes[0]
    labels = {t.get_text(): t for t in ax.texts if t.get_text() in ("A", "B", "C", "D")}
    assert set(labels) == {"A", "B", "C", "D"}
    # the labels' boxes as drawn; then the normals rendered alone: the boxes must hold none of their pixels
    _draw(fig)
    boxes = {k: t.get_window_extent() for k, t in labels.items()}
    keep = set(ax.collections)  # the quiver
    hidden = [a for a in ax.get_children() if a not in keep and a.get_visible()]
    for a in hidden:
        a.set_visible(False)
    for other in fig.axes[1:]:
        other.set_visible(False)
    px = _pixels(fig)
    H = px.shape[0]
    ink = np.any(px < 0.9, axis=2)
    for k in ("B", "C"):
        b = boxes[k]
        sub = ink[int(H - b.y1) : int(H - b.y0) + 1, int(b.x0) : int(b.x1) + 1]
        assert not sub.any(), f"label {k} sits on a normal arrow ({int(sub.sum())} pixels)"
    for a in hidden:
        a.set_visible(True)


# --------------------------------------------------------------------------- conjugate zones
def _luminance(rgb) -> float:
    lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgb]
    return 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]


def test_conjugate_points_off_the_cs_stand_out_from_white(analysis):
    from matplotlib.colors import to_rgb

    fig = plots.plot_conjugate_zones({"distributed": analysis.conjugate}, flex_tooth(analysis.design), {})
    off = [ln for ln in fig.axes[0].get_lines() if "not on the CS" in ln.get_label()]
    assert off
    for ln in off:
        c = ln.get_markeredgecolor() if ln.get_markerfacecolor() in ("none", (0, 0, 0, 0)) else ln.get_color()
        a = 1.0 if ln.get_alpha() is None else ln.get_alpha()
        seen = [a * x + (1 - a) for x in to_rgb(c)]  # over white
        contrast = 1.05 / (_luminance(seen) + 0.05)
        assert contrast > 1.8 and ln.get_markersize() >= 2, (ln.get_label(), contrast, ln.get_markersize())


# --------------------------------------------------------------------------- Pareto front
def _front(J, h):
    from swgcad.optimize.search import ParetoFront

    return ParetoFront(x=np.zeros((len(J), 2)), J_um=np.asarray(J, float), h_e_mm=np.asarray(h, float),
                       names=("a", "b"), elapsed_s=1.0)  # fmt: skip


def test_a_one_point_pareto_front_stays_visible_and_says_so():
    from matplotlib.colors import to_rgb

    fig = plots.plot_pareto(_front([0.0], [0.561]), {"initial": (0.0, 0.433), "weighted-sum optimum": (0.0, 0.561)},
                            {"metric": "g2"})  # fmt: skip
    ax = fig.axes[0]
    front = next(ln for ln in ax.get_lines() if ln.get_label().startswith("NSGA-II front"))
    px = _pixels(fig)
    x, y = ax.transData.transform((0.0, 0.561))
    H = px.shape[0]
    centre = px[int(round(H - y)) - 1 : int(round(H - y)) + 2, int(round(x)) - 1 : int(round(x)) + 2].reshape(-1, 3)
    want = np.array(to_rgb(front.get_color()))
    assert np.min(np.abs(centre - want).sum(axis=1)) < 0.1, "the front point is hidden under a labelled marker"
    texts = [t.get_text() for t in ax.texts] + [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("1 non-dominated point" in t for t in texts) and any("single point" in t for t in texts), texts


def test_a_pareto_front_draws_every_point():
    fig = plots.plot_pareto(_front([0.0, 0.5, 1.2], [0.5, 0.55, 0.58]), {"initial": (0.0, 0.43)}, {})
    front = next(ln for ln in fig.axes[0].get_lines() if ln.get_label().startswith("NSGA-II front"))
    assert len(front.get_xydata()) == 3 and "3 non-dominated points" in front.get_label()


# --------------------------------------------------------------------------- drawing / assembly
def _drive_loops(analysis):
    d, cs = analysis.design, analysis.cs
    fs = flex_tooth(d).ring_points(40, 4)
    one = cs.outline()
    cs_ring = np.vstack([rotate_cw(one, 2 * math.pi * j / cs.z) for j in range(cs.z)])
    t = np.linspace(0, 2 * math.pi, 400, endpoint=False)

    def circle(r):
        return np.stack([r * np.sin(t), r * np.cos(t)], axis=1)

    return {"flexspline": [fs, circle(d.r_m - d.gear.rim_mm / 2)],
            "circular spline": [circle(1.15 * d.gear.r2), cs_ring],
            "wave generator": [circle(0.9 * d.r_m), circle(0.3 * d.r_m)]}  # fmt: skip


def test_drawing_title_clear_of_the_edge_and_the_detail_filled(analysis):
    d = analysis.design
    fig = plots.plot_drawing(_drive_loops(analysis), {"design": d.name}, detail_center=(0.0, d.gear.r2),
                             detail_half=3.43 * d.m)  # fmt: skip
    _draw(fig)
    H = fig.get_size_inches()[1] * fig.dpi
    for ax in fig.axes:
        assert ax.title.get_window_extent().y1 < H - 4, "the title touches the top edge"
    detail = fig.axes[1]
    box = detail.get_window_extent()
    p = _line_points_px(detail)
    filled = (p[:, 1].max() - p[:, 1].min()) / box.height
    assert filled > 0.8, f"the teeth fill {filled:.0%} of the detail's height"
    assert not _legend_hits(fig)


# --------------------------------------------------------------------------- render
def _ring_mesh(r0, r1, z1, n=96):
    t = np.linspace(0, 2 * math.pi, n, endpoint=False)
    V = []
    for r in (r0, r1):
        for z in (0.0, z1):
            V.append(np.stack([r * np.cos(t), r * np.sin(t), np.full(n, z)], axis=1))
    V = np.vstack(V)  # blocks: inner-bottom, inner-top, outer-bottom, outer-top
    i = np.arange(n)
    j = (i + 1) % n
    F = []
    for a, b in ((0, 1), (2, 3), (1, 3), (0, 2)):  # inner wall, outer wall, top, bottom
        F += [np.stack([a * n + i, a * n + j, b * n + j], 1), np.stack([a * n + i, b * n + j, b * n + i], 1)]
    return V, np.vstack(F)


def test_render_fills_the_panel_clips_the_close_up_and_has_a_scale_bar():
    meshes = {"circular spline": (*_ring_mesh(28.0, 32.0, 10.0), (0.6, 0.6, 0.65)),
              "flexspline": (*_ring_mesh(27.0, 28.0, 10.0), (0.25, 0.5, 0.85))}  # fmt: skip
    fig = plots.plot_render(meshes, {"design": "rings"}, zoom=(0.0, 28.0, 1.2), title="rings")
    px = _pixels(fig)
    ax0, ax1 = fig.axes
    b = ax0.get_window_extent()
    H = px.shape[0]
    panel = px[int(H - b.y1) : int(H - b.y0), int(b.x0) : int(b.x1)]
    cols = np.flatnonzero(np.any(np.all(panel < 0.9, axis=2), axis=0))
    assert (cols.max() - cols.min()) / b.width > 0.6, "the model is small in its panel"
    assert (cols.min() > 0) and (cols.max() < panel.shape[1] - 1), "the model runs off its panel"
    lo, hi = np.array([-1.2, 26.8, 8.8]), np.array([1.2, 29.2, 10.0])
    # the 3-D faces as matplotlib keeps them (Poly3DCollection._faces, padded where ragged)
    faces = [(c._faces, np.broadcast_to(c._invalid_vertices, c._faces.shape[:2])) for c in ax1.collections]
    allv = np.vstack([f[~bad] for f, bad in faces])
    assert len(allv), "no faces in the close-up"
    assert np.all(allv >= lo - 1e-9) and np.all(allv <= hi + 1e-9), "the close-up runs out of its box"
    assert any(ln.get_gid() == "scale bar" for ln in ax1.get_lines())
    assert any(t.get_text().strip().endswith("mm") for t in ax1.texts)
