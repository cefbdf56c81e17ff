"""The reports: tables assembled from results, the analysis report (``write_analysis_report``:
markdown, JSON and its figures) and the interference-check report (``write_check_report``)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.summary import second_conjugate_gap

__all__ = ["write_check_report", "conjugate_zone_rows"]


def conjugate_zone_rows(results: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per (mapping, branch): s and φ1 ranges of the points on the CS, and g2."""
    rows = []
    for mapping, cs in results.items():
        gap2_mm = second_conjugate_gap(cs)
        for z in cs.zones:
            rows.append({
                "mapping": mapping,
                "branch": z.branch,
                "s_min_mm": z.s_min_mm,
                "s_max_mm": z.s_max_mm,
                "phi1_min_deg": z.phi1_min_deg,
                "phi1_max_deg": z.phi1_max_deg,
                "points_on_cs": z.n_points,
                "points_off_cs": z.n_rejected,
                "g2_um": gap2_mm * 1e3 if z.branch == 2 else math.nan,
            })  # fmt: skip
    return rows


# --------------------------------------------------------------------------- analysis report
_ROWS = [
    ("cs_definition", "circular_spline measured against", "{}"),
    ("j_min_um", "backlash j_min over every WG angle (µm)", "{:.4f}"),
    ("peak_um", "backlash peak (µm)", "{:.4f}"),
    ("j_min_right_um", "j_min right flank (µm)", "{:.4f}"),
    ("j_min_left_um", "j_min left flank (µm)", "{:.4f}"),
    ("flank_clearance_min_um", "min flank clearance along the path (µm)", "{:.4f}"),
    ("g2_um", "second-conjugate gap g2 (µm)", "{:.4f}"),
    ("lost_motion_min_arcsec", "lost motion at the output, min (arcsec)", "{:.3f}"),
    ("lost_motion_max_arcsec", "lost motion at the output, max (arcsec)", "{:.3f}"),
    ("effective_height_mm", "effective meshing height h_e (mm)", "{:.4f}"),
    ("flanks_in_contact_min", "flanks within 3e-4·m of the circular_spline, min", "{}"),
    ("flanks_in_contact_max", "flanks within 3e-4·m of the circular_spline, max", "{}"),
    ("teeth_overlapping_min", "teeth reaching above the circular_spline tip circle, min", "{}"),
    ("teeth_overlapping_max", "teeth reaching above the circular_spline tip circle, max", "{}"),
    ("contact_zone_deg", "contact zone of a right flank, φ1 (deg)", "{}"),
    ("engagement_window_deg", "radial-overlap window, φ1 (deg)", "{}"),
    ("fs_top_land_mm", "flexspline top land (mm)", "{:.4f}"),
    ("cs_top_land_mm", "circular_spline top land (mm)", "{:.4f}"),
    ("cs_thickness_pitch_mm", "circular_spline tooth thickness on r2 (mm)", "{:.4f}"),
    ("radial_clearance_mm", "radial clearance at the circular_spline root (mm)", "{:.4f}"),
    ("trajectory_clear", "trajectory free of intersection", "{}"),
    ("trajectory_max_overlap_um", "trajectory max overlap (µm)", "{:.4f}"),
    ("clear_tol_um", "interference tolerance ε = 6e-5·m (µm)", "{:.4f}"),
    ("worst_clearance", "smallest clearance: where and what decides it", "{}"),
    ("interference", "interference (clearance below −ε)", "{}"),
]


def _fmt(fmt: str, v: Any) -> str:
    if v is None:
        return "none"
    if isinstance(v, list):
        return "[" + ", ".join(f"{x:.3f}" for x in v) + "]"
    if isinstance(v, dict):
        return ", ".join(f"{k}={x:.4g}" if isinstance(x, float) else f"{k}={x}" for k, x in v.items())
    try:
        return fmt.format(v)
    except (ValueError, TypeError):
        return str(v)


def summary_rows(analyses: dict[str, Any]) -> list[list[str]]:
    """[label, value per design…] rows of the summary table."""
    sums = {k: a.summary() for k, a in analyses.items()}

    def where(v):
        return (
            f"{v.get('min_clearance_um', v.get('clearance_um')):.4f} µm at φ1 = {v.get('at_phi1_deg', v.get('phi1_deg')):.3f}°, "
            f"{v['kind']}, flexspline {v['fs_feature']}"
        )

    def cell(key, fmt, s):
        v = s[key]
        if key == "g2_um" and v is None:
            return "not defined (no branch II in the window)"
        if key in ("worst_clearance", "interference") and isinstance(v, dict):
            return where(v)
        return _fmt(fmt, v)

    return [[label] + [cell(key, fmt, s) for s in sums.values()] for key, label, fmt in _ROWS]


def write_analysis_report(analyses: dict[str, Any], out, *, html: bool = True) -> dict[str, Any]:
    """``report.md``, ``report.json``, the figures (PNG + SVG) and, with ``html``, ``report.html``
    (with ``assembly.glb``, :mod:`swgcad.io.html_report`) for one or more analyses."""
    from pathlib import Path

    from .._io import write_text_atomic
    from ..analysis.backlash import clearance_along_flank
    from ..geometry.profile import flex_tooth
    from ..meshing.kinematics import kinematics
    from .plots import (
        plot_backlash,
        plot_conjugate_zones,
        plot_flank_clearance,
        plot_profiles,
        plot_trajectory,
        save_figure,
    )
    from .tables import to_jsonable, write_json

    out = Path(out)
    names = list(analyses)
    figs: dict[str, list[str]] = {}
    common = {"designs": ",".join(names)}
    save_figure(
        plot_backlash(analyses, {**common, **_brief(next(iter(analyses.values())))}), out / "backlash", ("png", "svg")
    )
    figs["backlash"] = ["backlash.png"]
    for name, a in analyses.items():
        st = _brief(a)
        save_figure(plot_trajectory(a, st), out / f"trajectory_{name}", ("png", "svg"))
        save_figure(plot_profiles(a, st), out / f"profiles_{name}", ("png", "svg"))
        save_figure(plot_conjugate_zones({a.conjugate.settings["mapping"]: a.conjugate}, flex_tooth(a.design), st),
                    out / f"conjugate_zones_{name}", ("png", "svg"))  # fmt: skip
        b = a.backlash
        k = int(np.argmin(b.j_right))
        lo, hi = b.window
        picks = np.unique(np.r_[b.phi1[k], np.linspace(lo * 0.5, hi * 0.8, 4)])
        s, d = clearance_along_flank(a.design, a.cs, picks)
        save_figure(plot_flank_clearance(s, d, picks, st, f"{name}: clearance along the right flank"),
                    out / f"flank_clearance_{name}", ("png", "svg"))  # fmt: skip
        figs[name] = [f"profiles_{name}.png", f"trajectory_{name}.png", f"conjugate_zones_{name}.png",
                      f"flank_clearance_{name}.png"]  # fmt: skip
    rows = summary_rows(analyses)
    md = ["# swgcad meshing analysis: " + " vs ".join(names), ""]
    md += ["| quantity | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    md += ["| " + " | ".join(r) + " |" for r in rows]
    md += ["", "![backlash over a WG revolution](backlash.png)", ""]
    for name in names:
        md += [f"## {name}", ""]
        md += [f"![{f}]({f})" for f in figs[name]]
        kin = kinematics(analyses[name].design)
        pt = analyses[name].backlash.per_tooth(kin, 0.0)
        md += [
            "",
            "Per-tooth clearance at ψ = 0 (teeth reaching above the circular_spline tip circle; tooth 0 on the major axis):",
            "",
        ]
        md += ["| tooth | φ (deg) | φ1 (deg) | j right (µm) | j left (µm) |", "|---|---|---|---|---|"]
        md += [
            f"| {r['tooth']} | {r['phi_deg']:.3f} | {r['phi1_deg']:.3f} | {r['j_right_um']:.4f} | {r['j_left_um']:.4f} |"
            for r in pt
        ]
        md += ["", "Settings:", "", "```"]
        md += [f"{k} = {v}" for k, v in analyses[name].settings.items()]
        md += ["```", ""]
    write_text_atomic(out / "report.md", "\n".join(md) + "\n")
    data = {
        name: {
            "design": a.design.to_dict(),
            "summary": a.summary(),
            "summary_rows": [[r[0], r[1 + i]] for r in rows],
            "settings": a.settings,
            "backlash": {
                "psi_deg": np.degrees(a.backlash.psi),
                "J_right_um": a.backlash.J_right * 1e3,
                "J_left_um": a.backlash.J_left * 1e3,
                "phi1_deg": np.degrees(a.backlash.phi1),
                "j_right_um": a.backlash.j_right * 1e3,
                "j_left_um": a.backlash.j_left * 1e3,
                "engaged": a.backlash.engaged,
                "in_contact": a.backlash.in_contact,
            },  # fmt: skip
            "per_tooth": a.backlash.per_tooth(kinematics(a.design), 0.0),
            "conjugate": {
                "mapping": a.conjugate.settings["mapping"],
                "s_mm": a.conjugate.s,
                "phi1_deg": np.degrees(a.conjugate.phi1),
                "branch": a.conjugate.branch,
                "on_cs": a.conjugate.valid,
            },  # fmt: skip
        }
        for i, (name, a) in enumerate(analyses.items())
    }
    write_json(out / "report.json", data)
    if html:
        from .html_report import write_html_report

        write_html_report(out, analyses)
    return to_jsonable({n: a.summary() for n, a in analyses.items()})


def _brief(a) -> dict[str, Any]:
    s = a.settings
    keys = ("design", "cs_definition", "mapping", "wg_shape", "evaluation_mapping", "evaluation_wg_shape",
            "flank_allowance_um", "n_psi", "n_grid", "n_s", "clear_tol_um")  # fmt: skip
    return {k: s[k] for k in keys if k in s}


def write_check_report(out: Path, design_name: str, res, *, from_meshes: bool) -> str:
    """``check_report.md`` and ``check_report.json`` of an interference check ``res`` (a
    :class:`~swgcad.check.design.CheckResult`) into ``out``; returns the verdict text.  The figures
    ``check.png`` (and ``check_worst.png`` for a design check) are linked, written by the caller."""
    from .._io import write_text_atomic
    from .tables import write_json

    w = res.worst()
    verdict = "INTERFERENCE" if res.interferes else "no interference"
    bad_angles = [float(np.degrees(p)) for p, t in zip(res.psi, res.teeth) if t] if res.interferes else []
    md = [f"# swgcad interference check: {design_name}", "", f"**Verdict: {verdict}**", "",
          f"- WG angles checked (n_psi): {len(res.psi)} over a revolution; tooth positions intersected: {res.n_checked}",
          f"- worst angle: ψ = {w.psi_deg:.3f}°, overlap {w.overlap_area_mm2 * 1e6:.3f} µm² "
          f"({w.overlap_volume_mm3:.3e} mm³), teeth {list(w.teeth)}",
          f"- minimum clearance over the revolution: {float(res.min_clearance_mm.min()) * 1e3:.4f} µm"
          + ("" if from_meshes else f" (signed clearance of swgcad.clearance; interference below "
                                     f"−{res.settings['clear_tol_mm'] * 1e3:.4g} µm = −6e-5·m)"),
          *([f"- registration of the meshes: flexspline {res.settings.get('fs_registration_offset_deg', float('nan')):.3g}°, "
             f"circular_spline {res.settings.get('cs_registration_offset_deg', float('nan')):.3g}° off the design"]
            if from_meshes else []),
          f"- angles with interference: {len(bad_angles)}", "",
          "![overlap and clearance](check.png)", "", "" if from_meshes else "![worst tooth](check_worst.png)", "",
          "Settings:", "", "```"]  # fmt: skip
    md += [f"{k_} = {v}" for k_, v in res.settings.items()] + ["```", ""]
    write_text_atomic(Path(out) / "check_report.md", "\n".join(md))
    write_json(Path(out) / "check_report.json", {"verdict": verdict, "worst": w, "settings": res.settings,
                                           "psi_deg": np.degrees(res.psi), "overlap_area_mm2": res.overlap_area_mm2,
                                           "min_clearance_um": res.min_clearance_mm * 1e3, "teeth": res.teeth})  # fmt: skip
    return verdict
