"""Command line: ``swgcad profile | conjugate …``.  ``main(argv) -> int``.

Exit status: 0 success, 2 bad input (one clear line on stderr, never a traceback).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path

from .errors import SwgcadError
from .params import MAPPINGS, PRESETS, Design, load_design, preset, save_design

__all__ = ["main"]


def _design_args(p: argparse.ArgumentParser) -> None:
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--preset", choices=sorted(PRESETS), help="a built-in design")
    src.add_argument("--params", metavar="FILE", help="a design file (.toml or .json)")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default: out/<design name>)")


def _load(args: argparse.Namespace) -> Design:
    return preset(args.preset) if args.preset else load_design(args.params)


def _out_dir(args: argparse.Namespace, design: Design) -> Path:
    return Path(args.out) if args.out else Path("out") / design.name


def _table(rows: Sequence[tuple[str, str]], title: str) -> str:
    w = max(len(r[0]) for r in rows)
    lines = [title, "-" * len(title)] + [f"  {k.ljust(w)}  {v}" for k, v in rows]
    return "\n".join(lines)


# --------------------------------------------------------------------------- profile
def cmd_profile(args: argparse.Namespace) -> int:
    from .export import write_csv
    from .plots import plot_profile, save_figure
    from .profile import SEGMENT_NAMES, flex_tooth

    design = _load(args)
    out = _out_dir(args, design)
    tooth = flex_tooth(design)
    g = tooth.geometry
    s, xy, n = tooth.sample(args.points)
    seg = tooth.segment(s)
    settings = {"design": design.name, "points": int(len(s)), "frame": "S1 (mm, origin on the neutral line)"}
    write_csv(out / "fs_tooth_flank.csv", ["s_mm", "x_mm", "y_mm", "nx", "ny", "segment"],
              [s, xy[:, 0], xy[:, 1], n[:, 0], n[:, 1], [SEGMENT_NAMES[i] for i in seg]],
              [f"swgcad flexspline right flank, {k}={v}" for k, v in settings.items()])  # fmt: skip
    outline = tooth.outline_points(args.points, 24)
    write_csv(out / "fs_tooth_outline.csv", ["x_mm", "y_mm"], [outline[:, 0], outline[:, 1]],
              [f"swgcad flexspline one-pitch outline in S1, design={design.name}"])  # fmt: skip
    save_design(design, out / "design.toml")
    save_figure(plot_profile(tooth, design, settings), out / "fs_tooth", ("png", "svg"))
    m = design.m
    rows = [
        ("r_m (neutral radius)", f"{design.r_m:.4f} mm"),
        ("y_p (neutral to pitch)", f"{design.y_p:.4f} mm"),
        ("l_a/m, e_a/m", f"{g.l_a / m:.4f}, {g.e_a / m:.4f}"),
        ("l_f/m, e_f/m", f"{g.l_f / m:.4f}, {g.e_f / m:.4f}"),
        ("theta_A, theta_D", f"{math.degrees(g.theta_A):.3f} deg, {math.degrees(g.theta_D):.3f} deg"),
        ("l1, l2, l3", f"{g.l1:.4f}, {g.l2:.4f}, {g.l3:.4f} mm"),
        ("x_A (half top land)", f"{g.x_A:.4f} mm"),
        ("x_D (root end)", f"{g.x_D:.4f} mm"),
        ("written to", str(out)),
    ]
    print(_table(rows, f"flexspline tooth: {design.name}"))
    return 0


# --------------------------------------------------------------------------- conjugate
def cmd_conjugate(args: argparse.Namespace) -> int:
    import numpy as np

    from .conjugate import solve
    from .export import write_csv, write_json
    from .kinematics import kinematics
    from .plots import plot_conjugate_zones, plot_cs_profile, save_figure
    from .profile import flex_tooth
    from .report import conjugate_zone_rows

    design = _load(args)
    out = _out_dir(args, design)
    mapping = args.mapping or design.analysis.mapping
    cs = solve(design, mapping=mapping)  # the one written: its failure is the command's failure
    results = {mapping: cs}
    failed: dict[str, str] = {}
    for m in MAPPINGS:  # the others only fill the comparison table
        if m != mapping:
            try:
                results[m] = solve(design, mapping=m)
            except SwgcadError as err:
                failed[m] = str(err)
    results = {m: results[m] for m in MAPPINGS if m in results}
    settings = dict(cs.settings)
    comments = [f"{k}={v}" for k, v in settings.items()]
    one = cs.outline_one(24)
    write_csv(out / "cs_profile.csv", ["x_mm", "y_mm"], [one[:, 0], one[:, 1]],
              ["swgcad circular spline, one pitch in S2 (tooth space on +Y2)", *comments])  # fmt: skip
    v = cs.valid
    order = np.argsort(np.hypot(cs.points[v, 0], cs.points[v, 1]))
    write_csv(out / "cs_flank.csv", ["x_mm", "y_mm", "nx", "ny", "s_mm", "phi1_deg", "branch"],
              [cs.points[v][order, 0], cs.points[v][order, 1], cs.normals[v][order, 0], cs.normals[v][order, 1],
               cs.s[v][order], np.degrees(cs.phi1[v][order]), cs.branch[v][order]],
              ["swgcad right CS flank: conjugate points on the CS, ordered by radius", *comments])  # fmt: skip
    rows = conjugate_zone_rows(results)
    header = list(rows[0].keys())
    write_csv(out / "conjugate_zones.csv", header, [[r[h] for r in rows] for h in header],
              [f"swgcad conjugate zones, design={design.name}"])  # fmt: skip
    write_json(out / "conjugate_zones.json", {"design": design.to_dict(), "zones": rows,
                                              "settings": {m: r.settings for m, r in results.items()}})  # fmt: skip
    tooth = flex_tooth(design)
    save_figure(plot_conjugate_zones(results, tooth, {"design": design.name, "n_profile": settings["n_profile"],
                                                      "n_phi": settings["n_phi"]}),
                out / "conjugate_zones", ("png", "svg"))  # fmt: skip
    save_figure(
        plot_cs_profile(cs, tooth, kinematics(design, mapping=mapping), settings), out / "cs_profile", ("png", "svg")
    )
    print(f"conjugate zones: {design.name} (CS written for mapping '{mapping}' to {out})")
    cols = ["mapping", "branch", "s_min_mm", "s_max_mm", "phi1_min_deg", "phi1_max_deg", "points_on_cs", "g2_um"]
    print("  " + "  ".join(f"{c:>12}" for c in cols))
    for r in rows:
        print("  " + "  ".join(f"{_cell(r[c]):>12}" for c in cols))
    for m, why in failed.items():
        print(f"  {m:>12}  no CS: {why}")
    return 0


def _cell(v) -> str:
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:.4f}"
    return str(v)


# --------------------------------------------------------------------------- analyze
def _load_other(ref: str) -> Design:
    if ref in PRESETS:
        return preset(ref)
    return load_design(ref)


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis import analyze
    from .report import summary_rows, write_analysis_report

    design = _load(args)
    designs = [design]
    if args.compare:
        other = _load_other(args.compare)
        if other.name == design.name:
            other = other.with_(name=other.name + "-2")
        designs.append(other)
    out = _out_dir(args, design)
    analyses = {}
    for i, d in enumerate(designs, 1):
        print(f"[{i}/{len(designs)}] analysing {d.name} …", file=sys.stderr, flush=True)
        analyses[d.name] = analyze(d)
    write_analysis_report(analyses, out)
    rows = summary_rows(analyses)
    w = max(len(r[0]) for r in rows)
    cols = [max(len(n), *(len(r[i + 1]) for r in rows)) for i, n in enumerate(analyses)]
    print(f"meshing analysis -> {out / 'report.md'}")
    print("  " + " " * w + "  " + "  ".join(n.rjust(c) for n, c in zip(analyses, cols)))
    for r in rows:
        print("  " + r[0].ljust(w) + "  " + "  ".join(v.rjust(c) for v, c in zip(r[1:], cols)))
    worst = [a for a in analyses.values() if a.summary()["interference"] or not a.trajectory.clear]
    for a in worst:
        print(f"  INTERFERENCE in {a.design.name}: {a.summary()['interference']}")
    return 0


# --------------------------------------------------------------------------- optimize
class _Progress:
    """One status line on stderr: generation, best F, elapsed (the library only calls back)."""

    def __init__(self, total: int, label: str) -> None:
        self.total, self.label = total, label

    def __call__(self, h: dict) -> None:
        n = int(h["generation"])
        width = 30
        done = int(width * min(n, self.total) / max(self.total, 1))
        best = f"  best F {h['best_F']:.5f}" if "best_F" in h else ""
        sys.stderr.write(
            f"\r{self.label} [{'#' * done}{'.' * (width - done)}] {n}/{self.total}{best}  {h['elapsed_s']:.1f} s"
        )
        sys.stderr.flush()
        if n >= self.total:
            sys.stderr.write("\n")


def _weights(text: str) -> tuple[float, float]:
    try:
        w = tuple(float(v) for v in text.split(","))
    except ValueError:
        w = ()
    if len(w) != 2:
        raise argparse.ArgumentTypeError(f"--weights must be two numbers like 0.7,0.3, not {text!r}")
    return w  # type: ignore[return-value]


def cmd_optimize(args: argparse.Namespace) -> int:
    import numpy as np

    from .analysis import analyze
    from .export import write_csv, write_json
    from .optimize import DesignSpace, Objective, optimize, pareto_front
    from .plots import plot_convergence, plot_pareto, save_figure

    base = _load(args)
    out = _out_dir(args, base)
    space = DesignSpace(base)
    obj = Objective(space, weights=args.weights)
    res = optimize(obj, seed=args.seed, workers=args.workers, maxiter=args.maxiter, popsize=args.popsize,
                   polish=args.polish, progress=_Progress(args.maxiter, "optimize"), name=f"{base.name}-opt")  # fmt: skip
    if not res.evaluation.feasible:
        print(f"swgcad: no feasible design found ({res.evaluation.reason}); widen the bounds or relax the constraints",
              file=sys.stderr)  # fmt: skip
        return 3
    save_design(res.design, out / f"{res.design.name}.toml")
    write_csv(out / "convergence.csv", ["generation", "best_F", "elapsed_s"],
              [[h["generation"] for h in res.history], [h["best_F"] for h in res.history],
               [h["elapsed_s"] for h in res.history]], [f"{k}={v}" for k, v in res.settings.items()])  # fmt: skip
    save_figure(plot_convergence(res.history, {"seed": args.seed, "workers": args.workers, "weights": list(args.weights)}),
                out / "convergence", ("png", "svg"))  # fmt: skip
    print("analysing the initial and the optimized design at full resolution …", file=sys.stderr)
    analyses = {base.name: analyze(base), res.design.name: analyze(res.design)}
    e0 = obj.evaluate(space.x0())
    rows = []
    for k in space.names:
        a, b = space.value(base, k), space.value(res.design, k)
        rows.append([k, f"{a:.4f}", f"{b:.4f}", f"{(b - a) / a * 100:+.1f} %" if a else "-"])
    s0, s1 = (a.summary() for a in analyses.values())
    for key, label in (("j_min_um", "j_min (µm)"), ("peak_um", "peak (µm)"), ("g2_um", "g2 (µm)"),
                       ("effective_height_mm", "h_e (mm)")):  # fmt: skip
        a, b = s0[key], s1[key]
        rows.append([label, f"{a:.4f}", f"{b:.4f}", f"{(b - a) / abs(a) * 100:+.1f} %" if abs(a) >= 0.01 else "-"])
    rows.append(["objective F", f"{e0.F:.5f}", f"{res.evaluation.F:.5f}", ""])
    md = [
        f"# swgcad optimization of {base.name}",
        "",
        "| quantity | initial | optimized | change |",
        "|---|---|---|---|",
    ]
    md += ["| " + " | ".join(r) + " |" for r in rows]
    md += ["", f"{res.n_evaluations} evaluations in {res.elapsed_s:.1f} s ({res.evaluations_per_s:.0f}/s).", "",
           "![convergence](convergence.png)", ""]  # fmt: skip
    data = {"initial": base.to_dict(), "optimized": res.design.to_dict(), "rows": rows, "settings": res.settings,
            "n_evaluations": res.n_evaluations, "elapsed_s": res.elapsed_s, "history": res.history,
            "summary": {n: a.summary() for n, a in analyses.items()}}  # fmt: skip
    if args.pareto:
        front = pareto_front(obj, seed=args.seed, progress=_Progress(20, "pareto  "))
        pts = {"initial": (max(e0.J_um, 0.0) if e0.feasible else math.nan, s0["effective_height_mm"]),
               "weighted-sum optimum": (max(res.evaluation.J_um, 0), res.evaluation.h_e_mm)}  # fmt: skip
        save_figure(
            plot_pareto(front, pts, {"metric": obj.resolved_metric, "seed": args.seed}), out / "pareto", ("png", "svg")
        )
        write_csv(out / "pareto.csv", ["J_um", "h_e_mm", *front["names"]],
                  [front["J_um"], front["h_e_mm"], *np.asarray(front["x"]).T])  # fmt: skip
        md += ["![Pareto front](pareto.png)", ""]
        data["pareto"] = front
    write_json(out / "optimize.json", data)
    from ._io import write_text_atomic

    write_text_atomic(out / "optimize.md", "\n".join(md) + "\n")
    w = max(len(r[0]) for r in rows)
    print(f"optimization of {base.name} -> {out / (res.design.name + '.toml')}")
    for r in [["quantity", "initial", "optimized", "change"], *rows]:
        print(f"  {r[0].ljust(w)}  {r[1]:>10}  {r[2]:>10}  {r[3]:>9}")
    print(f"  {res.n_evaluations} evaluations in {res.elapsed_s:.1f} s ({res.evaluations_per_s:.0f}/s)")
    return 0


# --------------------------------------------------------------------------- design (CAD)
def cmd_design(args: argparse.Namespace) -> int:
    import time

    design = _load(args)
    out = _out_dir(args, design)
    formats = tuple(f.strip().lower() for f in args.formats.split(",") if f.strip())
    bad = [f for f in formats if f not in ("step", "stl", "dxf", "svg")]
    if bad:
        print(f"swgcad: error: --formats {','.join(bad)} unknown; allowed: step, stl, dxf, svg", file=sys.stderr)
        return 2
    bolts = None
    if args.bolt_holes:
        try:
            n, dia, pcd = args.bolt_holes.split(",")
            bolts = (int(n), float(dia), float(pcd))
        except ValueError:
            print(f"swgcad: error: --bolt-holes must be COUNT,DIAMETER,PCD (e.g. 12,2.5,61.5), not {args.bolt_holes!r}",
                  file=sys.stderr)  # fmt: skip
            return 2
    if not args.chord_um > 0:
        print("swgcad: error: --chord-um must be > 0", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    print("building solids (loading the CAD kernel) …", file=sys.stderr, flush=True)
    from .cad.export import export_all
    from .cad.parts import build as build_parts
    from .export import write_json

    parts = build_parts(design, variant=args.variant, bolt_holes=bolts)
    print("exporting …", file=sys.stderr, flush=True)
    written = export_all(parts, out, formats, chord_mm=args.chord_um * 1e-3, psi_deg=args.wg_angle,
                         cs_as="polyline" if args.dxf_polyline else "spline")  # fmt: skip
    write_json(out / "cad_report.json", {"design": design.to_dict(), "parts": parts.report, "exports": written,
                                          "chord_um": args.chord_um, "wg_angle_deg": args.wg_angle})  # fmt: skip
    r = parts.report
    rows = [
        ("flexspline", f"volume {r['fs_volume_mm3']:.3f} mm3, bore {r['fs_bore_diameter_mm']:.4f} mm"),
        ("circular spline", f"volume {r['cs_volume_mm3']:.3f} mm3, OD {r['cs_outer_diameter_mm']:.3f} mm"),
        ("CS flank B-spline", f"max deviation {r['cs_fit_max_dev_um']:.4f} µm from the conjugate points"),
        ("wave generator", f"volume {r['wg_volume_mm3']:.3f} mm3, bearing {r['wg_bearing_mm']:.3f} mm"),
        ("files", f"{len(written['files'])} in {out}"),
        ("time", f"{time.perf_counter() - t0:.1f} s"),
    ]
    print(_table(rows, f"CAD: {design.name}"))
    return 0


# --------------------------------------------------------------------------- check
def cmd_check(args: argparse.Namespace) -> int:
    """Exit 0: no interference; 3: interference found; 2: bad input."""
    import numpy as np

    from ._io import write_text_atomic
    from .check import check_design, worst_tooth_pose
    from .cs import cs_curve
    from .export import write_json
    from .plots import plot_check, plot_worst, save_figure

    design = _load(args)
    out = _out_dir(args, design)
    if not 8 <= args.angles <= 100_000:
        print("swgcad: error: --angles must be in [8, 100000]", file=sys.stderr)
        return 2
    if args.meshes and len(args.meshes) != 2:
        print("swgcad: error: give two meshes, FS.stl CS.stl (or none to check the design itself)", file=sys.stderr)
        return 2
    cs = cs_curve(design)
    if args.meshes:
        from .filecheck import check_files

        res = check_files(args.meshes[0], args.meshes[1], design, n_psi=args.angles, chord_mm=args.chord_um * 1e-3)
        st = {"design": design.name, "fs_stl": args.meshes[0], "cs_stl": args.meshes[1], "n_psi": args.angles}
        save_figure(plot_check(res, st), out / "check", ("png", "svg"))
    else:
        res = check_design(design, n_psi=args.angles, cs=cs)
        st = {"design": design.name, "cs_definition": cs.settings.get("cs_definition"), "n_psi": args.angles}
        save_figure(plot_check(res, st), out / "check", ("png", "svg"))
        q, patch, k, psi_deg, overlap = worst_tooth_pose(design, res, cs)
        save_figure(plot_worst(q, patch, k, psi_deg, st, overlap), out / "check_worst", ("png", "svg"))
        from .check import overlap_depth

        res.settings["worst_tooth_boolean_depth_um"] = overlap_depth(q, patch) * 1e3
    w = res.worst()
    verdict = "INTERFERENCE" if res.interferes else "no interference"
    bad_angles = [float(np.degrees(p)) for p, t in zip(res.psi, res.teeth) if t] if res.interferes else []
    md = [f"# swgcad interference check: {design.name}", "", f"**Verdict: {verdict}**", "",
          f"- WG angles checked: {args.angles} over a revolution; tooth positions intersected: {res.n_checked}",
          f"- worst angle: ψ = {w['psi_deg']:.3f}°, overlap {w['overlap_area_mm2'] * 1e6:.3f} µm² "
          f"({w['overlap_volume_mm3']:.3e} mm³), teeth {w['teeth']}",
          f"- minimum clearance over the revolution: {float(res.min_clearance_mm.min()) * 1e3:.4f} µm",
          f"- angles with interference: {len(bad_angles)}", "",
          "![overlap and clearance](check.png)", "", "" if args.meshes else "![worst tooth](check_worst.png)", "",
          "Settings:", "", "```"]  # fmt: skip
    md += [f"{k_} = {v}" for k_, v in res.settings.items()] + ["```", ""]
    write_text_atomic(out / "check_report.md", "\n".join(md))
    write_json(out / "check_report.json", {"verdict": verdict, "worst": w, "settings": res.settings,
                                           "psi_deg": np.degrees(res.psi), "overlap_area_mm2": res.overlap_area_mm2,
                                           "min_clearance_um": res.min_clearance_mm * 1e3, "teeth": res.teeth})  # fmt: skip
    print(f"interference check of {design.name}: {verdict} -> {out / 'check_report.md'}")
    print(f"  worst: psi {w['psi_deg']:.3f} deg, overlap {w['overlap_area_mm2'] * 1e6:.3f} um2, teeth {w['teeth'][:12]}"
          f"{' ...' if len(w['teeth']) > 12 else ''}; min clearance {float(res.min_clearance_mm.min()) * 1e3:.4f} um")  # fmt: skip
    return 3 if res.interferes else 0


# --------------------------------------------------------------------------- main
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="swgcad", description="Strain wave gear design with double-circular-arc teeth.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sp = sub.add_parser("profile", help="the flexspline DCA tooth: CSV, PNG/SVG plot, summary")
    _design_args(sp)
    sp.add_argument("--points", type=int, default=400, help="samples along the flank (default 400)")
    sp.set_defaults(func=cmd_profile)
    sc = sub.add_parser("conjugate", help="the conjugate circular spline, conjugate zones and their plot")
    _design_args(sc)
    sc.add_argument(
        "--mapping", choices=MAPPINGS, default=None, help="phi<->phi1 rule for the CS written (default: the design's)"
    )
    sc.set_defaults(func=cmd_conjugate)
    sa = sub.add_parser("analyze", help="backlash, effective height, trajectory: report.md, report.json, figures")
    _design_args(sa)
    sa.add_argument(
        "--compare", metavar="OTHER", default=None, help="a second design (preset name or file) side by side"
    )
    sa.set_defaults(func=cmd_analyze)
    so = sub.add_parser("optimize", help="optimize the tooth parameters: weighted sum (and --pareto front)")
    _design_args(so)
    so.add_argument("--weights", type=_weights, default=(0.7, 0.3), help="w1,w2 of F = w1*J/j_ref + w2*(1 - h_e/h_ref)")
    so.add_argument("--seed", type=int, default=0, help="random seed (same seed, same result)")
    so.add_argument("--workers", type=int, default=1, help="parallel evaluations (processes)")
    so.add_argument("--maxiter", type=int, default=25, help="generations of differential evolution (default 25)")
    so.add_argument("--popsize", type=int, default=8, help="population per variable (default 8)")
    so.add_argument("--polish", action="store_true", help="finish with a bounded local L-BFGS-B step")
    so.add_argument("--pareto", action="store_true", help="also the (J, h_e) Pareto front with NSGA-II")
    so.set_defaults(func=cmd_optimize)
    sd = sub.add_parser("design", help="solids of FS, CS, WG and the assembly: STEP, STL, DXF, SVG")
    _design_args(sd)
    sd.add_argument("--variant", choices=["ring", "cup"], default="ring", help="flexspline: ring (default) or cup")
    sd.add_argument(
        "--bolt-holes",
        default=None,
        metavar="N,D,PCD",
        help="bolt holes through the CS: count, diameter, pitch circle (mm)",
    )
    sd.add_argument(
        "--formats", default="step,stl,dxf", help="comma list of step, stl, dxf, svg (default step,stl,dxf)"
    )
    sd.add_argument("--chord-um", type=float, default=1.0, help="STL chord tolerance in µm (default 1)")
    sd.add_argument("--wg-angle", type=float, default=0.0, help="WG angle of the assembly, deg (default 0)")
    sd.add_argument("--dxf-polyline", action="store_true", help="CS flanks in the DXF as fine polylines, not SPLINE")
    sd.set_defaults(func=cmd_design)
    sk = sub.add_parser(
        "check", help="interference check with manifold3d booleans over a WG revolution (exit 3 if found)"
    )
    sk.add_argument(
        "meshes", nargs="*", metavar="MESH", help="FS.stl CS.stl: check exported meshes instead of the design"
    )
    _design_args(sk)
    sk.add_argument("--angles", type=int, default=360, help="WG angles over a revolution (default 360)")
    sk.add_argument("--chord-um", type=float, default=1.0, help="chord tolerance of the meshes, µm (default 1)")
    sk.set_defaults(func=cmd_check)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "points", 400) < 10:
        print("swgcad: error: --points must be at least 10", file=sys.stderr)
        return 2
    try:
        return int(args.func(args))
    except SwgcadError as err:
        print(f"swgcad: error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"swgcad: error: {err.strerror or err}: {err.filename or ''}".rstrip(": "), file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
