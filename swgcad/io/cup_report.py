"""The cup report (the cup issue): the coning along the cup, backlash against (section, ψ) before and
after the longitudinal modification, the modification itself, and ``cup.md`` / ``cup.json`` with
every setting."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .._io import write_text_atomic
from .plots import _footer, _mpl, save_figure
from .tables import write_json

__all__ = ["plot_coning", "plot_section_backlash", "plot_modification", "write_cup_report", "save_cup_figures"]


def _settings_line(settings: dict[str, Any]) -> dict[str, Any]:
    keys = ("coning_model", "cup_length_mm", "cup_wall_mm", "cup_diaphragm_mm", "cup_wg_position", "n_sections",
            "n_psi", "n_grid", "cs_definition", "evaluation_mapping")  # fmt: skip
    return {k: settings[k] for k in keys if k in settings}


def plot_coning(conings: dict[str, Any], z_sections: np.ndarray, settings: dict[str, Any]):
    """u(z)/u0 along the wall and the face for each model, the face and the sections marked."""
    plt = _mpl()
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    cg = next(iter(conings.values())).cup
    ax.axvspan(cg.z_rear, cg.z_open, color="C2", alpha=0.12, label="toothed face")
    for i, (name, c) in enumerate(conings.items()):
        ax.plot(c.z, c.factor, color=f"C{i}", lw=1.5, ls="-" if i == 0 else "--", label=f"{name} coning")
    ax.plot(z_sections, next(iter(conings.values())).at(z_sections), "o", color="k", ms=3.5, label="sections")
    ax.axvline(cg.z_wg, color="0.4", lw=0.8, ls=":")
    ax.text(cg.z_wg, 0.04, " WG plane", fontsize=8, color="0.3")
    ax.set_xlabel("z from the diaphragm's mid-plane (mm)")
    ax.set_ylabel("u(z) / u0")
    ax.set_xlim(0, cg.z_open * 1.02)
    ax.set_ylim(0, None)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title("Coning of the cup flexspline: radial deflection along the axis")
    _footer(fig, _settings_line(settings))
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig


def plot_section_backlash(results: dict[str, Any], settings: dict[str, Any]):
    """Backlash against (section, ψ): one panel per result (unmodified, modified), µm, with the
    interfering cells hatched by a contour at −ε."""
    plt = _mpl()
    from matplotlib.colors import TwoSlopeNorm

    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(6.0 * n, 4.6), squeeze=False)
    vals = np.concatenate([r.J.ravel() for r in results.values()]) * 1e3
    lo = min(float(vals.min()), -1.0)
    hi = max(float(vals.max()), 1.0)
    norm = TwoSlopeNorm(vcenter=0.0, vmin=lo, vmax=hi)
    im = None
    for ax, (name, r) in zip(axes[0], results.items()):
        psi = np.degrees(r.psi)
        im = ax.pcolormesh(psi, r.z, r.J * 1e3, cmap="RdBu", norm=norm, shading="nearest")
        if (r.J < -r.clear_mm).any():
            ax.contour(psi, r.z, r.J, levels=[-r.clear_mm], colors="k", linewidths=0.8)
        ax.set_xlabel("WG angle ψ (deg)")
        ax.set_ylabel("section z (mm from the diaphragm)")
        j, zw = r.worst
        ax.set_title(f"{name}: {r.verdict()}\nleast clearance {j * 1e3:+.3f} µm at z = {zw:.2f} mm", fontsize=9)
        ax.set_yticks(r.z[:: max(1, len(r.z) // 6)])
    fig.subplots_adjust(left=0.07, right=0.86, bottom=0.17, top=0.84, wspace=0.28)
    cax = fig.add_axes((0.885, 0.17, 0.015, 0.67))
    cb = fig.colorbar(im, cax=cax)
    cb.set_ticks(np.unique(np.r_[np.linspace(lo, 0, 5), np.linspace(0, hi, 3)]))
    cb.ax.tick_params(labelsize=7)
    cb.set_label("least backlash over the engaged teeth (µm); < 0 interferes", fontsize=8)
    fig.suptitle("Backlash of every section of the cup's face", fontsize=11)
    _footer(fig, _settings_line(settings))
    return fig


def plot_modification(before, after, m: float, settings: dict[str, Any]):
    """The modification (Δ thickness and Δ addendum per section, µm) and each section's least
    clearance before and after."""
    plt = _mpl()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10.5, 4.2))
    mod = after.modification
    zz = np.linspace(after.zeta.min(), after.zeta.max(), 201)
    a1.plot(zz, mod.d_thickness(zz) * m * 1e3, color="C0", lw=1.5, label="Δ tooth thickness at the pitch line")
    a1.plot(zz, mod.d_addendum(zz) * m * 1e3, color="C1", lw=1.5, label="Δ addendum (the tip; the root is kept)")
    rows = np.array([r[0] for r in mod.table]) if mod.table else after.zeta
    a1.plot(rows, mod.d_thickness(rows) * m * 1e3, "o", color="C0", ms=3, label="sizing planes")
    a1.set_xlabel("ζ = (z − z_wg)/b   (rear < 0 < open end)")
    a1.set_ylabel("µm")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8, loc="upper right")
    a1.set_title("Longitudinal modification of the FS tooth", fontsize=10)
    a2.plot(before.zeta, before.j_min * 1e3, "o-", color="C3", ms=3.5, label="unmodified")
    a2.plot(after.zeta, after.j_min * 1e3, "s-", color="C2", ms=3.5, label="modified")
    a2.axhline(0, color="0.3", lw=0.8)
    a2.axhspan(-after.clear_mm * 1e3, after.clear_mm * 1e3, color="0.6", alpha=0.3, label="solver resolution ±ε")
    a2.set_xlabel("ζ")
    a2.set_ylabel("least clearance of the section (µm)")
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8, loc="lower center")
    a2.set_title("Each section's least clearance over the revolution", fontsize=10)
    _footer(fig, _settings_line(after.settings))
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def write_cup_report(out: Path, design_name: str, before, after, check3d, settings: dict[str, Any]) -> list[Path]:
    """``cup.md`` and ``cup.json``: the sections before and after, the modification, the 3-D check."""
    out = Path(out)
    doc: dict[str, Any] = {"design": design_name, "settings": settings, "unmodified": before.as_dict()}
    if after is not None:
        doc["modified"] = after.as_dict()
    if check3d is not None:
        doc["check_3d"] = check3d.as_dict()
    md = [f"# Cup flexspline of {design_name}: meshing per section", ""]
    z_cs = settings.get("cs_design_section_z_mm", before.settings.get("cs_design_section_z_mm"))
    where = "the WG plane" if z_cs is None else f"z = {z_cs:.3f} mm"
    md.append(f"Coning model: **{settings.get('coning_model')}**; the CS designed at {where}; "
              f"{before.settings['n_sections']} sections.")  # fmt: skip
    md += ["", "| z (mm) | ζ | u/u0 | tilt (mrad) | j_min unmodified (µm) | j_min modified (µm) | h_e modified (mm) |",
           "|---|---|---|---|---|---|---|"]  # fmt: skip
    for i in range(len(before.z)):
        jm = f"{after.j_min[i] * 1e3:+.3f}" if after is not None else "—"
        he = f"{after.effective_height[i]:.4f}" if after is not None else f"{before.effective_height[i]:.4f}"
        md.append(f"| {before.z[i]:.3f} | {before.zeta[i]:+.2f} | {before.factor[i]:.4f} | {before.tilt_rad[i] * 1e3:.3f} "
                  f"| {before.j_min[i] * 1e3:+.3f} | {jm} | {he} |")  # fmt: skip
    md += ["", f"- unmodified: **{before.verdict()}**; least clearance {before.worst[0] * 1e3:+.3f} µm at z = "
               f"{before.worst[1]:.3f} mm; h_e from {before.effective_height.min():.4f} to {before.effective_height.max():.4f} mm"]  # fmt: skip
    if after is not None:
        md.append(f"- modified: **{after.verdict()}**; least clearance {after.worst[0] * 1e3:+.3f} µm; largest section "
                  f"backlash {after.j_min.max() * 1e3:.3f} µm; h_e over the face ≥ {after.effective_height.min():.4f} mm")  # fmt: skip
        md.append(f"- modification: {after.modification.as_dict()}")
    if check3d is not None:
        md.append(f"- 3-D check (manifold3d, {len(check3d.psi)} WG angles, {check3d.settings['n_mesh']} mesh sections): "
                  f"**{'INTERFERENCE' if check3d.any_interference else 'clear'}**, deepest overlap "
                  f"{check3d.depth.max() * 1e3:.4f} µm (a tooth interferes deeper than the agreement bound, "
                  f"{check3d.agreement_bound_mm * 1e3:.3f} µm), largest overlap volume {check3d.volume.max():.3g} mm³")  # fmt: skip
    md += ["", "## Settings", "", "```", *(f"{k} = {v}" for k, v in settings.items()), "```", ""]
    paths = [write_text_atomic(out / "cup.md", "\n".join(md)), out / "cup.json"]
    write_json(out / "cup.json", doc)
    return paths


def save_cup_figures(out: Path, conings, before, after, m: float, settings: dict[str, Any]) -> list[Path]:
    out = Path(out)
    files = save_figure(plot_coning(conings, before.z, before.settings), out / "coning")
    res = {"unmodified": before} if after is None else {"unmodified": before, "modified": after}
    files += save_figure(plot_section_backlash(res, before.settings), out / "backlash_sections")
    if after is not None:
        files += save_figure(plot_modification(before, after, m, settings), out / "modification")
    return files
