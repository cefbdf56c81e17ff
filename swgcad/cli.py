"""Command line: ``swgcad profile | conjugate | analyze | optimize | design | check``.
``main(argv) -> int``.

Exit status (each has one meaning):

====  ==========================================================================================
0     done; for ``check``: no interference
1     an internal error (a bug: the traceback is printed; please report it)
2     bad input: a bad flag, design file, design or mesh; one line ``swgcad: error: …`` on
      stderr naming the flag or field, the value and what is allowed, never a traceback
3     ``check``: interference found
4     ``optimize``: no feasible design found
130   interrupted (SIGINT, Ctrl-C); no partial file is left
143   terminated (SIGTERM); no partial file is left
====  ==========================================================================================

Every numeric flag is checked where it enters (finite, in range).  A flag is spelt like the API
keyword it becomes (``--n-psi`` ↔ ``n_psi``, ``--wg-angle-deg`` ↔ ``wg_angle_deg``, ``--chord-mm`` ↔
``chord_mm``); an old spelling (``--angles``, ``--wg-angle``, ``--chord-um``) still works and
prints one line ``swgcad: note: … is deprecated, use …`` on stderr, as does an old key of a design
file (the library's :class:`~swgcad.params.SwgcadDeprecationWarning`).  Each run records the files it
wrote in ``swgcad-manifest.json`` in its output folder and removes the files an earlier run of the
same command, or of another design, left there (see :class:`swgcad._io.OutputRun`).  Progress
and status lines go to stderr only when it is a terminal.
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, cast

# The commands parallelise with processes (the optimizer's workers, the forked CAD writers); BLAS
# threads on the solver's small arrays only spin and take a core from them.  Set before numpy
# loads (``import swgcad`` does not load it); an explicit setting of the user's wins.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from ._io import OutputRun, current_run
from .errors import ParameterError, SwgcadError, short_repr
from .params import (
    MAPPINGS,
    PRESETS,
    Design,
    SwgcadDeprecationWarning,
    check_path,
    check_pose_budget,
    load_design,
    preset,
    save_design,
)

__all__ = ["main", "EXIT_CODES", "MAX_POINTS"]

EXIT_OK, EXIT_BUG, EXIT_BAD_INPUT, EXIT_INTERFERENCE, EXIT_INFEASIBLE = 0, 1, 2, 3, 4
EXIT_INTERRUPTED, EXIT_TERMINATED = 130, 128 + signal.SIGTERM
EXIT_CODES = {
    EXIT_OK: "done; check: no interference",
    EXIT_BUG: "internal error (a bug; the traceback is printed)",
    EXIT_BAD_INPUT: "bad input (one line on stderr names the flag or field, the value and what is allowed)",
    EXIT_INTERFERENCE: "check: interference found",
    EXIT_INFEASIBLE: "optimize: no feasible design found",
    EXIT_INTERRUPTED: "interrupted (SIGINT); no partial file is left",
    EXIT_TERMINATED: "terminated (SIGTERM); no partial file is left",
}
MAX_POINTS = 100_000
"""Upper bound of ``profile --points`` (one CSV row each)."""
FORMATS = ("step", "stl", "dxf", "svg")


# --------------------------------------------------------------------------- flags
def _show(text: str) -> str:
    return text if text.isprintable() and 0 < len(text) <= 60 else short_repr(text)


def _int_flag(lo: int, hi: int) -> Callable[[str], int]:
    """argparse ``type=``: a whole number in [lo, hi] (argparse names the flag)."""

    def parse(text: str) -> int:
        allowed = f"is not allowed: a whole number in [{lo}, {hi}]"
        try:
            v = int(text.strip())
        except ValueError:
            raise argparse.ArgumentTypeError(f"{_show(text)} {allowed}") from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{_show(text)} {allowed}")
        return v

    return parse


def _float_flag(lo: float, hi: float, *, lo_open: bool = False) -> Callable[[str], float]:
    """argparse ``type=``: a finite number in [lo, hi] (or (lo, hi])."""

    def parse(text: str) -> float:
        allowed = f"is not allowed: a finite number in {'(' if lo_open else '['}{lo:g}, {hi:g}]"
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{_show(text)} {allowed}") from None
        if not (math.isfinite(v) and lo <= v <= hi) or (lo_open and v == lo):
            raise argparse.ArgumentTypeError(f"{_show(text)} {allowed}")
        return v

    return parse


class _Parser(argparse.ArgumentParser):
    """argparse with one error line, ``swgcad: error: …``, and exit status 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        msg = " ".join(message.split()) or "bad arguments"
        if msg.startswith("argument "):
            msg = msg[len("argument ") :]
        sys.stderr.write(f"swgcad: error: {msg} (see {self.prog} --help)\n")
        raise SystemExit(EXIT_BAD_INPUT)


class _Renamed(argparse.Action):
    """Store the value; an old spelling in ``old`` still works, with a note on stderr."""

    def __init__(self, option_strings: list[str], dest: str, *, old: Sequence[str] = (), new: str | None = None,
                 **kwargs) -> None:  # fmt: skip
        self.old, self.new = tuple(old), new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        if option_string in self.old:
            _note(f"{option_string} is deprecated, use {self.new or self.option_strings[0]}")
        setattr(namespace, self.dest, values)


def _note(text: str) -> None:
    """One line ``swgcad: note: …`` on stderr (a deprecated name was used)."""
    _status.done()
    sys.stderr.write("swgcad: note: " + " ".join(str(text).split()) + "\n")


def _chord_mm(args: argparse.Namespace) -> tuple[float, str]:
    """The chord tolerance in mm and the flag it came from (``--chord-um`` is the old spelling, in µm)."""
    if args.chord_um is not None:
        return args.chord_um * 1e-3, "--chord-um"
    return args.chord_mm, "--chord-mm"


def _chord_args(p: argparse.ArgumentParser, help_text: str) -> None:
    grp = p.add_mutually_exclusive_group()
    grp.add_argument("--chord-mm", type=_float_flag(1e-5, 1.0), default=1e-3, metavar="MM",
                     help=help_text + " (--chord-um: the old flag, in µm)")  # fmt: skip
    grp.add_argument("--chord-um", type=_float_flag(0.01, 1000.0), default=None, action=_Renamed,
                     old=("--chord-um",), new="--chord-mm (in mm: --chord-um 1 = --chord-mm 0.001)",
                     help=argparse.SUPPRESS)  # fmt: skip


class _Status:
    """Transient status lines on stderr, only when it is a terminal (the library never prints)."""

    def __init__(self) -> None:
        self.open = False

    @property
    def enabled(self) -> bool:
        try:
            return sys.stderr.isatty()
        except (AttributeError, ValueError):
            return False

    def line(self, text: str) -> None:
        if self.enabled:
            sys.stderr.write("\r\033[K" + text)
            sys.stderr.flush()
            self.open = True

    def done(self, text: str | None = None) -> None:
        if text is not None:
            self.line(text)
        if self.open:
            sys.stderr.write("\n")
            sys.stderr.flush()
            self.open = False


_status = _Status()


def _design_args(p: argparse.ArgumentParser) -> None:
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--preset", choices=sorted(PRESETS), help="a built-in design")
    src.add_argument("--params", metavar="FILE", help="a design file (.toml or .json)")
    p.add_argument("--out", metavar="DIR", default=None, help="output directory (default: out/<design name>)")


def _load_file(path: str, flag: str) -> Design:
    """``load_design``, its file errors naming the flag the path came from."""
    try:
        return load_design(path)
    except ParameterError as err:
        if err.field != "params file":
            raise
        raise ParameterError(f"{flag} file", err.value, err.allowed) from err.__cause__


def _load(args: argparse.Namespace) -> Design:
    design = preset(args.preset) if args.preset else _load_file(args.params, "--params")
    return _with_fillets(args, design)


def _fillet_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fillets", choices=["as-given", "auto", "none"], default="as-given",
                   help="fillet radii: as the design gives them (default; 0 is sharp), auto (the largest FS root "
                        "fillet that keeps the CS path clear by the margin), or none (sharp corners)")  # fmt: skip
    p.add_argument("--fillet-margin-um", type=_float_flag(0.0, 1e4), default=None, metavar="UM",
                   help="clearance kept by --fillets auto, µm (default 0.02·m)")  # fmt: skip


def _process_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--process", choices=["nominal", "wire-edm", "fdm", "sla", "sls"], default="nominal",
                   help="how the parts are made: nominal (the drawn outlines, default), wire-edm (the contours a wire "
                        "leaves, its path and its cuttability report), or printed: fdm, sla, sls (each part shrunk "
                        "by half the clearance, minimum-feature checks, the printed STLs)")  # fmt: skip
    p.add_argument("--clearance-mm", type=_float_flag(0.0, 2.0), default=None, metavar="MM",
                   help="fdm/sla/sls: total clearance between mating flanks, mm (default 0.25 / 0.10 / 0.20)")  # fmt: skip
    p.add_argument("--xy-accuracy-mm", type=_float_flag(0.0, 1.0), default=None, metavar="MM",
                   help="fdm/sla/sls: the printer's XY accuracy, mm (default 0.2 / 0.1 / 0.3)")  # fmt: skip
    p.add_argument("--nozzle-mm", type=_float_flag(0.05, 2.0), default=None, metavar="MM",
                   help="fdm: nozzle diameter, mm (default 0.4)")  # fmt: skip
    p.add_argument("--min-feature-mm", type=_float_flag(0.0, 5.0), default=None, metavar="MM",
                   help="sla/sls: least printable feature, mm (default 0.5 / 0.8)")  # fmt: skip
    p.add_argument("--min-wall-mm", type=_float_flag(0.0, 10.0), default=None, metavar="MM",
                   help="sla/sls: least flexspline rim, mm (default 0.6 / 1.0)")  # fmt: skip
    p.add_argument("--rim-walls", type=_int_flag(1, 20), default=None, metavar="N",
                   help="fdm: nozzle widths the flexspline rim must hold, 1 to 20 (default 3: it flexes)")  # fmt: skip
    p.add_argument("--wire-mm", type=_float_flag(1e-3, 5.0), default=None, metavar="MM",
                   help="wire-edm: wire diameter, mm (default 0.25, brass)")  # fmt: skip
    p.add_argument("--gap-mm", type=_float_flag(0.0, 1.0), default=None, metavar="MM",
                   help="wire-edm: spark gap, mm (default 0.02)")  # fmt: skip
    p.add_argument("--corner-mm", type=_float_flag(0.0, 10.0), default=None, metavar="MM",
                   help="wire-edm: the least radius the cut part's concave corners may have, mm (a machine or "
                        "CAM limit; default none: wire radius + gap)")  # fmt: skip


def _as_made(args: argparse.Namespace, design: Design, out: Path):
    """``--process``: (design as made, CS curve as made or None, report lines).  For wire-edm the
    cuttability report and the wire-path DXFs are written to ``out``."""
    how = getattr(args, "process", "nominal")
    wire_flags = [f for f in ("wire_mm", "gap_mm", "corner_mm") if getattr(args, f, None) is not None]
    print_flags = [f for f in ("clearance_mm", "xy_accuracy_mm", "nozzle_mm", "min_feature_mm", "min_wall_mm",
                               "rim_walls") if getattr(args, f, None) is not None]  # fmt: skip
    for flags, kinds, what in (
        (wire_flags, ("wire-edm",), "wire-edm"),
        (print_flags, ("fdm", "sla", "sls"), "fdm, sla or sls"),
    ):
        if flags and how not in kinds:
            raise ParameterError(
                f"--{flags[0].replace('_', '-')}", getattr(args, flags[0]), f"only with --process {what}"
            )
    if how == "nominal":
        return design, None, [], []
    if how in ("fdm", "sla", "sls"):
        return _printed(args, design, out)
    from .io.wire_files import plot_wire_cut, write_wire_dxf, write_wire_report
    from .manufacture.wire_edm import WireEdm, as_cut_cs_curve, as_cut_design, cs_wire_cut, fs_wire_cut
    from .meshing.cs import cs_curve

    proc = WireEdm(wire_mm=0.25 if args.wire_mm is None else args.wire_mm,
                   gap_mm=0.02 if args.gap_mm is None else args.gap_mm, min_corner_radius_mm=args.corner_mm)  # fmt: skip
    if 2 * proc.offset_mm >= math.pi * design.m:
        flag = "--gap-mm" if args.gap_mm is not None and args.wire_mm is None else "--wire-mm"
        raise ParameterError(flag, proc.gap_mm if flag == "--gap-mm" else proc.wire_mm,
                             f"a cut (wire + 2 gaps = {2 * proc.offset_mm:.4g} mm) narrower than pi*m = "
                             f"{math.pi * design.m:.4g} mm (here it is wider)")  # fmt: skip
    _status.line("wire-EDM: cutting the circular spline and the flexspline …")
    cs = cs_curve(design)
    cuts = [cs_wire_cut(design, proc, cs=cs), fs_wire_cut(design, proc)]
    made = as_cut_design(design, proc)
    cs_made = as_cut_cs_curve(cuts[0], cs)
    write_wire_dxf(cuts[0], out / "wire_path_cs.dxf")
    write_wire_dxf(cuts[1], out / "wire_path_fs.dxf")
    write_wire_report(cuts, out, {"as_made_fs_root_fillet_mm": made.fillets.fs_root * design.m})
    for c, name in zip(cuts, ("cs", "fs")):
        plot_wire_cut(c, out / f"wire_edm_{name}.png", {"design": design.name, "module_mm": design.m})
    _status.done()
    lines = []
    for c in cuts:
        r = c.report()
        lines.append(f"wire-edm {c.part}: {'follows the drawn contour' if c.cuttable else 'leaves material'}; "
                     f"largest {r['max_deviation_um']:.3f} µm; least concave radius {r['min_concave_radius_mm']:.4f} mm "
                     f"vs wire + gap {proc.offset_mm:.4f} mm")  # fmt: skip
    lines.append(f"wire-edm files: {out / 'wire_path_cs.dxf'}, {out / 'wire_path_fs.dxf'}, {out / 'wire_edm.md'}")
    return made, cs_made, lines, cuts


def _printed(args: argparse.Namespace, design: Design, out: Path):
    """``--process fdm|sla|sls``: the printed parts, their checks, STLs, report and picture; the
    analysis and the check measure the printed CS against the nominal FS (the FS's own shrink by
    c/2 adds c/2 to every flank clearance: ``printing.md`` states the drive's backlash with it)."""
    from .io.print_files import plot_printed, write_printed_files
    from .manufacture.additive import Additive, printed_parts
    from .meshing.cs import cs_curve

    kw = {f: getattr(args, f) for f in ("clearance_mm", "xy_accuracy_mm", "nozzle_mm", "min_feature_mm",
                                        "min_wall_mm") if getattr(args, f) is not None}  # fmt: skip
    if args.rim_walls is not None:
        kw["rim_walls"] = args.rim_walls
    proc = Additive(kind=args.process, **kw)
    _status.line(f"{args.process}: the printed parts …")
    printed = printed_parts(design, proc, cs_curve(design))
    files = write_printed_files(printed, design, out)
    plot_printed(printed, design, out / "printing.png")
    _status.done()
    lines = [f"{args.process}: {v}" for v in printed.verdicts()]
    lines.append(f"{args.process}: the analysis and the check below measure the printed CS against the nominal FS; "
                 f"the FS's own shrink adds {0.5 * cast(float, proc.clearance_mm) * 1e3:.1f} µm to every flank clearance "
                 f"(printing.md: the drive's backlash with it)")  # fmt: skip
    lines.append(f"{args.process}: {'printable' if printed.ok else 'NOT PRINTABLE as set'}; files "
                 f"{', '.join(str(f) for f in files)}, {out / 'printing.png'}")  # fmt: skip
    return design, printed.printed_cs, lines, []


def _with_fillets(args: argparse.Namespace, design: Design) -> Design:
    """``--fillets``: the design's own radii, sized ones, or none; the sizing is printed."""
    how = getattr(args, "fillets", "as-given")
    if getattr(args, "fillet_margin_um", None) is not None and how != "auto":
        raise ParameterError("--fillet-margin-um", args.fillet_margin_um, "only with --fillets auto")
    if how == "none":
        return design.with_(**{"fillets.fs_root": 0.0, "fillets.cs_root": 0.0, "fillets.cs_tip": 0.0})
    if how != "auto":
        return design
    from .analysis.fillets import auto_fillets

    if args.fillet_margin_um is not None and args.fillet_margin_um > 1e4 * design.m:
        raise ParameterError("--fillet-margin-um", args.fillet_margin_um,
                             f"a margin in [0, 10·m] = [0, {1e4 * design.m:.4g}] µm for this design")  # fmt: skip
    _status.line("sizing fillets …")
    margin = None if args.fillet_margin_um is None else args.fillet_margin_um * 1e-3
    design, sizing = auto_fillets(design, margin_mm=margin)
    _status.done()
    for f in sizing:
        why = (
            "the tooth space" if f.limit == "space" else f"a clearance of {f.margin_mm * 1e3:.3f} µm to the mating part"
        )
        print(f"fillet: {f.part} r = {f.radius_mm:.4f} mm ({f.coefficient:.4f}·m), limited by {why}; "
              f"least clearance {f.clearance_mm * 1e3:.3f} µm")  # fmt: skip
    return design


def _out_dir(args: argparse.Namespace, design: Design) -> Path:
    """``--out``, or ``out/<design name>``: the name is a validated file name (never ``..``)."""
    run = current_run()
    if run is not None:
        run.design = design.name
    if args.out is not None:
        return check_path(args.out, "--out")
    if design.name in (".", "..") or os.sep in design.name or "/" in design.name:  # refused by Design already
        raise ParameterError("name", design.name, "a name that stays inside out/")
    return Path("out") / design.name


def _table(rows: Sequence[tuple[str, str]], title: str) -> str:
    w = max(len(r[0]) for r in rows)
    lines = [title, "-" * len(title)] + [f"  {k.ljust(w)}  {v}" for k, v in rows]
    return "\n".join(lines)


# --------------------------------------------------------------------------- profile
def cmd_profile(args: argparse.Namespace) -> int:
    from .geometry.profile import SEGMENT_NAMES, flex_tooth
    from .io.plots import plot_profile, save_figure
    from .io.tables import write_csv

    design = _load(args)
    out = _out_dir(args, design)
    tooth = flex_tooth(design)
    geom = tooth.geometry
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
        ("l_a/m, e_a/m", f"{geom.l_a / m:.4f}, {geom.e_a / m:.4f}"),
        ("l_f/m, e_f/m", f"{geom.l_f / m:.4f}, {geom.e_f / m:.4f}"),
        ("theta_A, theta_D", f"{math.degrees(geom.theta_A):.3f} deg, {math.degrees(geom.theta_D):.3f} deg"),
        ("l1, l2, l3", f"{geom.l1:.4f}, {geom.l2:.4f}, {geom.l3:.4f} mm"),
        ("x_A (half top land)", f"{geom.x_A:.4f} mm"),
        ("x_D (root end)", f"{geom.x_D:.4f} mm"),
        ("written to", str(out)),
    ]
    print(_table(rows, f"flexspline tooth: {design.name}"))
    return 0


# --------------------------------------------------------------------------- conjugate
def cmd_conjugate(args: argparse.Namespace) -> int:
    from .geometry.profile import flex_tooth
    from .io.plots import plot_conjugate_zones, plot_cs_profile, save_figure
    from .io.report import conjugate_zone_rows
    from .io.tables import write_cs_flank_csv, write_csv, write_json
    from .meshing.conjugate import solve
    from .meshing.kinematics import kinematics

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
              ["swgcad circular_spline, one pitch in S2 (tooth space on +Y2)", *comments])  # fmt: skip
    write_cs_flank_csv(out / "cs_flank.csv", cs)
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
    print(f"conjugate zones: {design.name} (circular_spline written for mapping '{mapping}' to {out})")
    cols = ["mapping", "branch", "s_min_mm", "s_max_mm", "phi1_min_deg", "phi1_max_deg", "points_on_cs", "g2_um"]
    print("  " + "  ".join(f"{c:>12}" for c in cols))
    for r in rows:
        print("  " + "  ".join(f"{_cell(r[c]):>12}" for c in cols))
    for m, why in failed.items():
        print(f"  {m:>12}  no circular_spline: {why}")
    return 0


def _cell(v) -> str:
    if isinstance(v, float):
        return "-" if math.isnan(v) else f"{v:.4f}"
    return str(v)


# --------------------------------------------------------------------------- analyze
def _load_other(ref: str) -> Design:
    if ref in PRESETS:
        return preset(ref)
    return _load_file(ref, "--compare")


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis.summary import analyze
    from .io.report import summary_rows, write_analysis_report

    design = _load(args)
    designs = [design]
    if args.compare:
        other = _load_other(args.compare)
        if other.name == design.name:
            other = other.with_(name=other.name[:98] + "-2")
        designs.append(other)
    out = _out_dir(args, design)
    if args.compare and args.process != "nominal":
        raise ParameterError("--compare", args.compare, "a comparison of nominal designs (not with --process)")
    made, cs_made, notes, _cuts = _as_made(args, design, out)
    analyses = {}
    for i, d in enumerate(designs, 1):
        _status.line(f"[{i}/{len(designs)}] analysing {d.name} …")
        analyses[d.name] = analyze(made, cs=cs_made) if cs_made is not None else analyze(d)
    _status.done()
    for line in notes:
        print(line)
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
        inter = a.summary()["interference"]
        what = (
            f"{inter['min_clearance_um']:.4f} µm at φ1 = {inter['at_phi1_deg']:.3f}° ({inter['kind']}, flexspline "
            f"{inter['fs_feature']})"
            if inter
            else f"trajectory overlap {a.trajectory.max_overlap_mm * 1e3:.4f} µm"
        )
        print(f"  INTERFERENCE in {a.design.name}: {what}")
    return 0


def _refresh_html(out: Path) -> None:
    """Rewrite report.html in ``out`` (of ``analyze`` or ``design``) so it shows the JSON just written."""
    if (Path(out) / "report.json").is_file() or (Path(out) / "cad_report.json").is_file():
        from .io.html_report import write_html_report

        write_html_report(out)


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
        _status.line(
            f"{self.label} [{'#' * done}{'.' * (width - done)}] {n}/{self.total}{best}  {h['elapsed_s']:.1f} s"
        )
        if n >= self.total:
            _status.done()


def _objectives(text: str) -> tuple[str, ...]:
    names = tuple(t.strip() for t in str(text).split(","))
    allowed = ("backlash", "height", "torque")
    if len(names) not in (2, 3) or len(set(names)) != len(names) or not set(names) <= set(allowed):
        raise ParameterError("--objectives", text, "two or three of backlash, height, torque, comma-separated")
    return names


def _weights(text: str) -> tuple[float, float]:
    try:
        w = tuple(float(v) for v in text.split(","))
    except ValueError:
        w = ()
    if len(w) != 2 or not all(math.isfinite(v) and 0 <= v <= 1e6 for v in w) or not any(w):
        raise argparse.ArgumentTypeError(
            f"{_show(text)} is not allowed: two numbers in [0, 1e6], not both 0, like 0.7,0.3"
        )
    return w


def cmd_optimize(args: argparse.Namespace) -> int:
    import numpy as np

    from .analysis.summary import analyze
    from .io.plots import plot_convergence, plot_pareto, save_figure
    from .io.tables import write_csv, write_json
    from .optimize.search import DesignSpace, Objective, optimize, pareto_front

    base = _load(args)
    out = _out_dir(args, base)
    space = DesignSpace(base)
    robust = None
    if args.robust_grade is not None:
        from .manufacture.montecarlo import RobustBacklash, ToleranceSpec

        spec = ToleranceSpec.from_iso(args.robust_grade, base, extrapolate=True)
        robust = RobustBacklash(spec, n=args.robust_samples, seed=args.seed)
        print(f"robust objective: J = 95 % backlash under {spec.source} ({args.robust_samples} drives, seed "
              f"{args.seed}), subject to P(interference) <= {0.05 if args.p_interference is None else args.p_interference}")  # fmt: skip
    elif args.p_interference is not None or args.robust_samples != 200:
        flag = "--p-interference" if args.p_interference is not None else "--robust-samples"
        raise ParameterError(flag, getattr(args, flag[2:].replace("-", "_")), "only with --robust-grade")
    objectives = _objectives(args.objectives)
    strength = None
    if "torque" in objectives:
        if not args.pareto:
            raise ParameterError("--objectives", args.objectives, "a torque objective with --pareto (a front)")
        from .strength.materials import material
        from .strength.reduced import ReducedStrength

        _check_bearing(base, args.bearing, None)  # the space varies the tooth, not the bore
        strength = ReducedStrength(mat=material(args.material).name, s_min=args.s_min, bearing=args.bearing)
        wg = ("" if args.bearing == "none" else
              f" and the WG bearing's L10 7000 h at 2000 rpm ({'the largest series-18 bearing in the FS bore' if args.bearing == 'auto' else args.bearing})")  # fmt: skip
        print(f"strength objective: the rated torque (rim and tooth root, {args.material}, S_min {args.s_min:g}; "
              f"reduced root-stress model, exact load sharing{wg})")  # fmt: skip
    elif args.material != "4340" or args.s_min != 1.5 or args.bearing != "auto":
        flag, value = next((f, v) for f, v, d in (("--material", args.material, "4340"), ("--s-min", args.s_min, 1.5),
                                                  ("--bearing", args.bearing, "auto")) if v != d)  # fmt: skip
        raise ParameterError(flag, value, "only with a torque objective (--objectives backlash,height,torque)")
    obj = Objective(space, weights=args.weights, robust=robust, strength=strength,
                    p_interference_max=0.05 if args.p_interference is None else args.p_interference)  # fmt: skip
    res = optimize(obj, seed=args.seed, workers=args.workers, maxiter=args.maxiter, popsize=args.popsize,
                   polish=args.polish, progress=_Progress(args.maxiter, "optimize"),
                   name=f"{base.name[:96]}-opt")  # fmt: skip
    _status.done()
    if not res.evaluation.feasible:
        print(f"swgcad: no feasible design found ({res.evaluation.reason}); widen the bounds or relax the constraints",
              file=sys.stderr)  # fmt: skip
        return EXIT_INFEASIBLE
    save_design(res.design, out / f"{res.design.name}.toml")
    write_csv(out / "convergence.csv", ["generation", "best_F", "elapsed_s"],
              [[h["generation"] for h in res.history], [h["best_F"] for h in res.history],
               [h["elapsed_s"] for h in res.history]], [f"{k}={v}" for k, v in res.settings.items()])  # fmt: skip
    save_figure(plot_convergence(res.history, {"seed": args.seed, "workers": args.workers, "weights": list(args.weights)}),
                out / "convergence", ("png", "svg"))  # fmt: skip
    _status.line("analysing the initial and the optimized design at full resolution …")
    analyses = {base.name: analyze(base), res.design.name: analyze(res.design)}
    _status.done()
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
        front = pareto_front(obj, seed=args.seed, progress=_Progress(20, "pareto  "), objectives=objectives,
                             algorithm="nsga3" if len(objectives) == 3 else "nsga2", workers=args.workers)  # fmt: skip
        _status.done()
        if "torque" in objectives:
            from .io.strength_report import plot_front_torque

            save_figure(plot_front_torque(front, {"seed": args.seed, "material": args.material, "s_min": args.s_min}),
                        out / "pareto_torque", ("png",))  # fmt: skip
            md += ["![Pareto front: height and rated torque](pareto_torque.png)", ""]
        pts = {"initial": (max(e0.J_um, 0.0) if e0.feasible else math.nan, s0["effective_height_mm"]),
               "weighted-sum optimum": (max(res.evaluation.J_um, 0), res.evaluation.h_e_mm)}  # fmt: skip
        save_figure(
            plot_pareto(front, pts, {"metric": obj.resolved_metric, "seed": args.seed}), out / "pareto", ("png", "svg")
        )
        if "torque" in objectives:
            write_csv(out / "pareto.csv", ["J_um", "h_e_mm", "rated_torque_Nm", *front.names],
                      [front.J_um, front.h_e_mm, front.torque_Nm, *np.asarray(front.x).T])  # fmt: skip
        else:
            write_csv(out / "pareto.csv", ["J_um", "h_e_mm", *front.names],
                      [front.J_um, front.h_e_mm, *np.asarray(front.x).T])  # fmt: skip
        md += ["![Pareto front](pareto.png)", ""]
        data["pareto"] = front
    write_json(out / "optimize.json", data)
    _refresh_html(out)
    from ._io import write_text_atomic

    write_text_atomic(out / "optimize.md", "\n".join(md) + "\n")
    w = max(len(r[0]) for r in rows)
    print(f"optimization of {base.name} -> {out / (res.design.name + '.toml')}")
    for r in [["quantity", "initial", "optimized", "change"], *rows]:
        print(f"  {r[0].ljust(w)}  {r[1]:>10}  {r[2]:>10}  {r[3]:>9}")
    print(f"  {res.n_evaluations} evaluations in {res.elapsed_s:.1f} s ({res.evaluations_per_s:.0f}/s)")
    return 0


# --------------------------------------------------------------------------- design (CAD)
DESIGN_FORMATS = (*FORMATS, "html")
"""``design --formats``: the part files of :func:`~swgcad.io.design_files.export_all` and ``html``
(report.html with the 3-D view and its assembly.glb, written by the command)."""


def _formats(text: str) -> tuple[str, ...]:
    formats = tuple(dict.fromkeys(f.strip().lower() for f in text.split(",") if f.strip()))
    if not any(f in FORMATS for f in formats) or any(f not in DESIGN_FORMATS for f in formats):
        raise ParameterError("--formats", text, "a comma list of " + ", ".join(DESIGN_FORMATS) + " with at least "
                             "one of " + ", ".join(FORMATS))  # fmt: skip
    return formats


def _bolt_holes(text: str) -> tuple[int, float, float]:
    allowed = "COUNT,DIAMETER,PCD (e.g. 12,2.5,61.5): a count in [1, 1000], diameters in mm, finite and > 0"
    try:
        n, dia, pcd = text.split(",")
        bolts = (int(n), float(dia), float(pcd))
    except ValueError:
        raise ParameterError("--bolt-holes", text, allowed) from None
    if not (1 <= bolts[0] <= 1000 and all(math.isfinite(v) and 0 < v <= 1e5 for v in bolts[1:])):
        raise ParameterError("--bolt-holes", text, allowed)
    return bolts


def _dxf_line(written: dict[str, Any]) -> list[tuple[str, str]]:
    """The summary line of the DXF, if one was written."""
    if "dxf" not in written:
        return []
    d = written["dxf"]
    return [("outlines.dxf", f"CS flanks and cam as {d['curves']}, within "
                             f"{d['cs_flank_from_conjugate_points_um_max']:.3f} µm of the conjugate points")]  # fmt: skip


def cmd_design(args: argparse.Namespace) -> int:
    import gc

    # the kernel's import and the solids make millions of small objects and few cycles: Python's
    # collector, run every 700 allocations by default, took ~0.4 s of the command (measured)
    threshold = gc.get_threshold()
    gc.set_threshold(100_000, 20, 20)
    try:
        return _design(args)
    finally:
        gc.set_threshold(*threshold)


def _design(args: argparse.Namespace) -> int:
    import time

    formats = _formats(args.formats)
    bolts = _bolt_holes(args.bolt_holes) if args.bolt_holes is not None else None
    dxf_curves = args.dxf_curves or "biarc"
    if args.assembly_clearance_um > 0 and "step" not in formats:
        raise ParameterError("--assembly-clearance-um", args.assembly_clearance_um, "0 unless --formats has step")
    if args.dxf_polyline:
        if args.dxf_curves not in (None, "polyline"):
            raise ParameterError("--dxf-polyline", f"with --dxf-curves {args.dxf_curves}", "one of the two")
        _note("--dxf-polyline is deprecated, use --dxf-curves polyline")
        dxf_curves = "polyline"
    design = _load(args)
    out = _out_dir(args, design)
    t0 = time.perf_counter()
    _status.line("building solids (loading the CAD kernel) …")
    from .io.design_files import export_all, start_pictures
    from .io.tables import write_json

    def progress(stage: str, fraction: float) -> None:
        _status.line(f"building solids: {stage} [{'#' * int(20 * fraction):.<20}] {100 * fraction:3.0f} %  "
                     f"{time.perf_counter() - t0:.1f} s")  # fmt: skip

    if args.process != "nominal" and args.variant != "ring":
        raise ParameterError("--variant", args.variant, f"ring with --process {args.process} (the parts as made "
                             "are rings)")  # fmt: skip
    made, _cs_made, notes, cuts = _as_made(args, design, out)
    for line in notes:
        print(line)
    cup = None
    if args.cup is not None:
        from .geometry.cup import cup_geometry, parse_cup

        if args.variant != "cup":
            raise ParameterError("--cup", args.cup, "cup proportions with --variant cup")
        cup = parse_cup(args.cup)
        cup_geometry(design, cup)  # proportions that make no cup: one line before the kernel starts
    chord_mm, _ = _chord_mm(args)
    cs_solved, pictures = None, None
    if "svg" in formats:  # drawn by a child from the outlines while this process loads the kernel and builds
        from .meshing.conjugate import solve

        cs_solved = solve(design)
        pictures = start_pictures(design, out, args.wg_angle_deg, cs=cs_solved, parallel=True, bolt_holes=bolts)
    try:
        from .cad.parts import build as build_parts

        parts = build_parts(design, cs=cs_solved, variant=args.variant, bolt_holes=bolts, cup=cup, progress=progress,
                            parallel=True)  # fmt: skip
    except BaseException:
        if pictures is not None:
            pictures.drop()
        raise
    _status.line(f"exporting {', '.join(formats)} …  {time.perf_counter() - t0:.1f} s")
    written = export_all(parts, out, tuple(f for f in formats if f in FORMATS), chord_mm=chord_mm,
                         psi_deg=args.wg_angle_deg, parallel=True, cs_as=dxf_curves,
                         assembly_clearance_um=args.assembly_clearance_um, pictures=pictures)  # fmt: skip
    as_made: dict[str, object] = {}
    if cuts:  # the parts as cut by wire, beside the nominal ones
        from .cad.export import write_part_stl, write_step

        _status.line(f"building the parts as cut by wire …  {time.perf_counter() - t0:.1f} s")
        made_parts = build_parts(made, cs=parts.conjugate, cs_exact=list(cuts[0].as_cut), bolt_holes=bolts,
                                 parallel=True)  # fmt: skip
        loops = made_parts.loops(chord_mm / 4)
        for name in ("flexspline", "circular_spline"):
            if "step" in formats:
                write_step(made_parts.shapes[name], out / f"{name}_as_made.step")
            if "stl" in formats:
                write_part_stl(made_parts, name, out / f"{name}_as_made.stl", chord_mm, loops=loops)
        as_made = {"process": cuts[0].process.as_dict(), "report": made_parts.report}
        print(f"as made: flexspline {made_parts.report['fs_volume_mm3']:.3f} mm3, circular_spline "
              f"{made_parts.report['cs_volume_mm3']:.3f} mm3 -> {out}/*_as_made.*")  # fmt: skip
    _status.done()
    write_json(out / "cad_report.json", {"design": design.to_dict(), "parts": parts.report, "exports": written,
                                          "chord_mm": chord_mm, "wg_angle_deg": args.wg_angle_deg,
                                          "as_made": as_made})  # fmt: skip
    if "html" in formats or (out / "report.html").exists():  # an old page never shows stale results
        _refresh_html(out)
    r = parts.report
    rows = [
        ("flexspline", f"volume {r['fs_volume_mm3']:.3f} mm3, bore {r['fs_bore_diameter_mm']:.4f} mm"),
        ("circular_spline", f"volume {r['cs_volume_mm3']:.3f} mm3, OD {r['cs_outer_diameter_mm']:.3f} mm"),
        ("circular_spline flank", f"B-spline, max deviation {r['cs_fit_max_dev_um']:.4f} µm from the conjugate points"),
        ("wave_generator", f"volume {r['wg_volume_mm3']:.3f} mm3, bearing {r['wg_bearing_mm']:.3f} mm"),
        *_dxf_line(written),
        ("files", f"{len(written['files'])} in {out}"),
        ("time", f"{time.perf_counter() - t0:.1f} s"),
    ]
    print(_table(rows, f"CAD: {design.name}"))
    return 0


# --------------------------------------------------------------------------- check
def cmd_check(args: argparse.Namespace) -> int:
    """Exit 0: no interference; 3: interference found; 2: bad input."""

    from .check.design import check_design, worst_tooth_pose
    from .io.plots import plot_check, plot_worst, save_figure
    from .io.report import write_check_report
    from .meshing.cs import cs_curve

    if not 8 <= args.n_psi <= 100_000:
        raise ParameterError("--n-psi", args.n_psi, "a whole number in [8, 100000]")
    if args.meshes and len(args.meshes) != 2:
        raise ParameterError("meshes", args.meshes, "two meshes, FS.stl CS.stl (or none to check the design itself)")
    for m in args.meshes:
        check_path(m, "mesh file")
    design = _load(args)
    check_pose_budget(args.n_psi, design.gear.z_flex, "--n-psi")
    out = _out_dir(args, design)
    if args.process != "nominal" and args.meshes:
        raise ParameterError("--process", args.process, "nominal when checking meshes (they are as made already)")
    made, cs_made, notes, _cuts = _as_made(args, design, out)
    for line in notes:
        print(line)
    design = made
    cs = cs_curve(design) if cs_made is None else cs_made
    if args.meshes:
        from .check.files import check_files, chord_bounds_mm

        lo, hi = chord_bounds_mm(design)
        chord_mm, flag = _chord_mm(args)
        if not lo <= chord_mm <= hi:
            unit = 1e3 if flag == "--chord-um" else 1.0
            raise ParameterError(flag, chord_mm * unit,
                                 f"in [{lo * unit:.4g}, {hi * unit:.4g}] {'µm' if unit != 1 else 'mm'} for this design "
                                 "(at most 0.003·m: a coarser mesh tolerance would hide real interference); export "
                                 "and check with a finer chord")  # fmt: skip
        res = check_files(args.meshes[0], args.meshes[1], design, n_psi=args.n_psi, chord_mm=chord_mm)
        st = {"design": design.name, "fs_stl": args.meshes[0], "cs_stl": args.meshes[1], "n_psi": args.n_psi}
        save_figure(plot_check(res, st), out / "check", ("png", "svg"))
    else:
        res = check_design(design, n_psi=args.n_psi, cs=cs)
        st = {"design": design.name, "cs_definition": cs.settings.get("cs_definition"), "n_psi": args.n_psi}
        save_figure(plot_check(res, st), out / "check", ("png", "svg"))
        wp = worst_tooth_pose(design, res, cs)
        save_figure(plot_worst(wp.tooth_polygon, wp.patch, wp.tooth, wp.psi_deg, st, wp.overlap), out / "check_worst",
                    ("png", "svg"))  # fmt: skip
        from dataclasses import replace

        from .check.design import overlap_depth
        from .tolerances import tolerances

        depth_um = overlap_depth(wp.tooth_polygon, wp.patch, tol_mm=tolerances(design).depth_mm) * 1e3
        res = replace(res, settings={**res.settings, "worst_tooth_boolean_depth_um": depth_um})
    verdict = write_check_report(out, design.name, res, from_meshes=bool(args.meshes))
    w = res.worst()
    print(f"interference check of {design.name}: {verdict} -> {out / 'check_report.md'}")
    print(f"  worst: psi {w.psi_deg:.3f} deg, overlap {w.overlap_area_mm2 * 1e6:.3f} um2, teeth {list(w.teeth[:12])}"
          f"{' ...' if len(w.teeth) > 12 else ''}; min clearance {float(res.min_clearance_mm.min()) * 1e3:.4f} um")  # fmt: skip
    return EXIT_INTERFERENCE if res.interferes else EXIT_OK


# --------------------------------------------------------------------------- hob
def cmd_cup(args: argparse.Namespace) -> int:
    """The cup flexspline in 3-D: coning, meshing per section, longitudinal modification, 3-D check."""
    import json

    import numpy as np

    from .analysis.sections import compensate, cs_at, section_designs, sections
    from .geometry.cup import coning, cup_geometry
    from .io.cup_report import save_cup_figures, write_cup_report

    design = _load(args)
    out = _out_dir(args, design)
    cg = cup_geometry(design, args.cup)  # bad proportions: one line, exit 2
    con = coning(design, cg, model=args.coning)
    cs, z_cs = cs_at(design, con, args.design_at)  # the one CS: the sections, the 3-D check and its file
    kw = {"n_sections": args.sections, "cs": cs}
    _status.line(f"cup: {args.sections} sections, {args.coning} coning …")
    before = sections(design, model=con, n_psi=args.n_psi, parallel=True, **kw)
    after = None
    if args.compensate != "none":
        _status.line(f"cup: sizing the longitudinal modification ({args.compensate}) …")
        mod = compensate(design, model=con, shape=args.compensate, addendum=args.addendum, **kw)
        after = sections(design, model=con, modification=mod, n_psi=args.n_psi, parallel=True, **kw)
    modification = after.modification if after else None
    check3d = None
    if args.check_3d:
        from .check.cup3d import check_cup_3d

        _status.line(f"cup: 3-D check at {args.check_3d} WG angles …")
        check3d = check_cup_3d(design, model=con, modification=modification, cs=cs, n_psi=args.check_3d,
                               n_mesh=args.sections, parallel=True)  # fmt: skip
    files = []
    if args.formats:
        from .cad.cup3d import write_coned_fs

        n_loft = args.loft_sections
        _status.line("cup: the modified flexspline solid (lofted) and the CS …")
        cs_design = section_designs(design, con, np.array([z_cs]))[0]
        files += write_coned_fs(design, con, modification, out, args.formats, n_loft=n_loft,
                                cs_design=cs_design)  # fmt: skip
        dev = json.loads((out / "flexspline_coned.json").read_text())["deviation"]
        if not dev["within_limit"]:
            _status.done()
            print(f"note: the lofted flexspline departs {dev['between_sections_mm'] * 1e3:.3f} µm from the exact "
                  f"profile between its sections, more than {dev['limit_mm'] * 1e3:g} µm: give more --sections or "
                  "--loft-sections")  # fmt: skip
    _status.done()
    settings = {**con.settings, "design": design.name, "n_sections": args.sections, "n_psi": args.n_psi,
                "compensate": args.compensate, "addendum": args.addendum, "design_at_zeta": args.design_at,
                "cs_design_section_z_mm": z_cs, "check_3d_angles": args.check_3d}  # fmt: skip
    write_cup_report(out, design.name, before, after, check3d, settings)
    others = {k: coning(design, cg, model=k) for k in ("linear", "shell") if k != args.coning}
    save_cup_figures(out, {args.coning: con, **others}, before, after, design.m, settings)
    final = after if after is not None else before
    bad = final.any_interference or (check3d is not None and check3d.any_interference)
    j, zw = final.worst
    print(f"cup of {design.name}: {'unmodified' if after is None else 'modified'} {final.verdict()}, least clearance "
          f"{j * 1e3:+.3f} µm at z = {zw:.2f} mm"
          + (f"; 3-D check {'INTERFERENCE' if check3d.any_interference else 'clear'}" if check3d else "")
          + f" -> {out / 'cup.md'}")  # fmt: skip
    return 3 if bad else 0


def _cup_formats(text: str) -> tuple[str, ...]:
    fmts = tuple(dict.fromkeys(f.strip().lower() for f in text.split(",") if f.strip()))
    if any(f not in ("step", "stl") for f in fmts):
        raise argparse.ArgumentTypeError(f"{text!r}: a comma list of step, stl")
    return fmts


def cmd_hob(args: argparse.Namespace) -> int:
    """The generating rack of the FS teeth and whether it can cut them; exit 3 if not."""
    from .io.hob_files import plot_rack, write_rack_files
    from .io.tables import write_json
    from .manufacture.hobbing import generating_rack, generation_check

    design = _load(args)
    out = _out_dir(args, design)
    _status.line("hob: the generating rack and the generation check …")
    rack = generating_rack(design, args.points)
    chk = generation_check(design, rack=rack, n=args.points)
    files = write_rack_files(design, out, rack=rack, n=args.points)
    files.append(plot_rack(design, out / "hob_rack.png", rack=rack, check=chk))
    verdicts = chk.verdicts()
    files.append(write_json(out / "hob.json", {"design": design.to_dict(), "rack": rack.as_dict(),
                                               "check": chk.as_dict()}))  # fmt: skip
    lines = [f"# Hob rack of {design.name}", "",
             f"- pitch {rack.pitch_mm:.5f} mm (π·m), addendum {rack.addendum_mm:.5f} mm, dedendum {rack.dedendum_mm:.5f} mm, "
             f"tip land {rack.tip_land_mm:.4f} mm; rolls on r1 = {rack.r1_mm:.4f} mm",
             f"- biarc fit: {rack.fit_deviation_um:.4f} µm from the exact rack ({len(rack.segments)} segments)",
             f"- FS root fillet: {rack.settings['root_fillet_mm']:.4f} mm", ""]  # fmt: skip

    def word(name: str, ok: bool) -> str:  # below the active flank, an ungenerated form point is a note
        return "ok" if ok else ("note" if name == "form point" and chk.ok else "FAILS")

    lines += [f"- {name}: {word(name, ok)} — {why}" for name, ok, why in verdicts]
    text = "\n".join(lines) + "\n"
    from ._io import write_atomic

    files.append(write_atomic(out / "hob.md", lambda tmp: tmp.write_text(text, encoding="utf-8")))
    _status.done()
    print(f"hob rack of {design.name} -> {out / 'hob.md'}")
    for name, ok, why in verdicts:
        print(f"  {name}: {word(name, ok)}: {why}")
    return EXIT_OK if chk.ok else EXIT_INTERFERENCE


# --------------------------------------------------------------------------- tolerance
def cmd_tolerance(args: argparse.Namespace) -> int:
    """Seeded Monte Carlo of the as-made drive under ISO 1328-1 tolerances (or given bands)."""
    from .io.montecarlo_report import write_tolerance_report
    from .manufacture.montecarlo import ToleranceSpec, interference_curve, monte_carlo, tolerance_model, widest_scale

    design = _load(args)
    if args.allowance_um is not None:
        design = design.with_(**{"analysis.flank_allowance_um": args.allowance_um})
    out = _out_dir(args, design)
    bands = [f for f in ("profile_um", "pitch_um", "ecc_um") if getattr(args, f)]
    if args.grade is not None and bands:
        raise ParameterError(f"--{bands[0].replace('_', '-')}", getattr(args, bands[0]),
                             "0 with --grade (the class gives the bands; give one or the other)")  # fmt: skip
    if args.cs_grade is not None and args.grade is None:
        raise ParameterError("--cs-grade", args.cs_grade, "only with --grade")
    if args.grade is None and not (bands or args.wg_ecc_um or args.deflection_um):
        raise ParameterError("--grade", None, "a class 1 to 11, or at least one band (--profile-um, --pitch-um, "
                             "--ecc-um, --wg-ecc-um, --deflection-um) above 0")  # fmt: skip
    if args.grade is not None:
        spec = ToleranceSpec.from_iso(args.grade, design, cs_grade=args.cs_grade, wg_eccentricity_um=args.wg_ecc_um,
                                      deflection_um=args.deflection_um, extrapolate=True)  # fmt: skip
    else:
        spec = ToleranceSpec(fs_profile_um=args.profile_um, cs_profile_um=args.profile_um, fs_pitch_um=args.pitch_um,
                             cs_pitch_um=args.pitch_um, fs_eccentricity_um=args.ecc_um, cs_eccentricity_um=args.ecc_um,
                             wg_eccentricity_um=args.wg_ecc_um, deflection_um=args.deflection_um)  # fmt: skip
    _status.line("tolerances: the reduced model (clearance solves) …")
    model = tolerance_model(design, deflection_max_um=spec.deflection_um * 1.5)

    def progress(i: int, n: int) -> None:
        _status.line(f"tolerances: Monte Carlo [{'#' * int(20 * i / max(n, 1)):.<20}] {i}/{n}")

    res = monte_carlo(design, spec, n=args.samples, seed=args.seed, model=model, progress=progress)
    _status.line("tolerances: the widest tolerances for the interference level …")
    n_scan = max(50, min(400, args.samples))  # the scans use as many drives, 50 to 400
    widest = widest_scale(design, spec, args.p_max, n=n_scan, seed=args.seed, model=model)
    curve = interference_curve(design, spec, [0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0], n=n_scan, seed=args.seed,
                               model=model)  # fmt: skip
    paths = write_tolerance_report(res, out, curve=curve, widest=widest)
    _refresh_html(out)
    _status.done()
    sm = res.summary()
    b = sm["backlash_um"]
    lo, hi = sm["p_interference_ci95"]
    print(
        f"tolerance Monte Carlo of {design.name} ({spec.source}, {res.n} drives, seed {args.seed}) -> {out / 'tolerance.md'}"
    )
    print(f"  backlash j_min (µm): min {b['min']:.3f}, 5 % {b['p5']:.3f}, 50 % {b['p50']:.3f}, 95 % {b['p95']:.3f}")
    print(f"  P(interference) = {sm['p_interference']:.4f} (95 % interval {lo:.4f} .. {hi:.4f})")
    print(f"  widest tolerances for P <= {args.p_max}: {widest.k:.3f} x the bands given")
    print(f"  files: {len(paths)} in {out}")
    return EXIT_OK


# --------------------------------------------------------------------------- strength
def cmd_strength(args: argparse.Namespace) -> int:
    """Rim bending, fatigue and rated torque of the rim, load sharing and torsional stiffness."""
    import numpy as np

    from .geometry.outline import fs_ring_segments, outline_area
    from .io.strength_report import (
        plot_goodman,
        plot_rim_bending,
        plot_stiffness,
        plot_tooth_loads,
        plot_wg_bearing,
        write_strength_report,
    )
    from .meshing.cs import cs_curve, cs_pitch_segments
    from .strength.bearing import wg_bearing_lines, wg_bearing_rating
    from .strength.fatigue import rated_torque, rim_fatigue
    from .strength.loadshare import load_sharing, stiffness_curve
    from .strength.materials import load_materials, material

    design = _load(args)
    out = _out_dir(args, design)
    user = load_materials(check_path(args.materials, "--materials")) if args.materials else None
    mat = material(args.material, user)
    _check_bearing(design, args.bearing, args.bearing_c_n)  # before any work
    if args.torque < 0:
        raise ParameterError(
            "--torque", args.torque, "a torque >= 0 N·m (the right flanks carry it; the drive is symmetric)"
        )
    _status.line("strength: rim bending and fatigue …")
    fat = rim_fatigue(design, mat, args.torque, n_rpm=args.speed_rpm)
    # the volumes of the flexspline ring and the circular spline (exact outlines), for the density
    g = design.gear
    b = g.face_width_mm
    fs_area = outline_area(fs_ring_segments(design)) - math.pi * (design.r_m - g.rim_mm / 2) ** 2
    cs = cs_curve(design)
    pitch, _ = cs_pitch_segments(cs)
    r_od = 1.1 * g.r2 + 3 * g.module_mm
    cs_area = math.pi * r_od**2 + g.z_circ * outline_area(pitch)  # the bore runs clockwise
    volumes = {"flexspline": fs_area * b, "circular_spline": cs_area * b}
    rated = rated_torque(design, mat, args.s_min, volume_mm3=volumes)
    cupst = cup_rating = None
    series = 0.0
    if args.cup is not None:
        from .strength.cup import cup_rated_torque, cup_strength

        cupst = cup_strength(design, args.cup, model=args.coning, mat=mat)
        cup_rating = cup_rated_torque(cupst, mat, args.s_min, design=design)
        series = cupst.torsion["total"]
    root = None
    if design.fillets.fs_root > 0:
        from .strength.rating import tooth_root_rating

        _status.line("strength: FE of the tooth root …")
        root = tooth_root_rating(design, mat, args.torque, s_min=args.s_min)
    _status.line("strength: load sharing, WG bearing and stiffness …")
    # the ratings' sampling: every tooth phase (a revolution's WG angles may see only a few); the
    # root rating's own load sharing where there is one
    phases = (
        root.load_sharing
        if root is not None
        else load_sharing(design, args.torque, n_psi=12, E_MPa=mat.E_MPa, cs=cs, psi_span="pitch")
    )
    wg = None
    if args.bearing != "none":
        wg = wg_bearing_rating(design, phases, bearing=args.bearing, C_N=args.bearing_c_n, n_rpm=args.speed_rpm,
                               life_hours=args.bearing_life_h)  # fmt: skip
    ls = load_sharing(design, args.torque if args.torque > 0 else 1e-9, n_psi=args.n_psi, E_MPa=mat.E_MPa, cs=cs)
    rating = rated.torque_Nm if cup_rating is None else min(rated.torque_Nm, cup_rating["torque_Nm"])
    fs_rating = rating if root is None else min(root.rated_torque_Nm, rating)
    drive = fs_rating if wg is None else min(fs_rating, wg["rated_torque_Nm"])
    t_top = max(args.torque, 0.05 * drive, 1.0)
    torques = np.concatenate([-np.linspace(t_top, 0, 21)[:-1], np.linspace(0, t_top, 21)[1:]])
    curve = stiffness_curve(design, torques, n_psi=args.n_psi, E_MPa=mat.E_MPa, cs=cs, series_compliance_rad_per_Nm=series,
                            rated_torque_Nm=drive if drive > 0 else None)  # fmt: skip
    _status.done()
    st = {"design": design.name, "material": mat.name, "torque_Nm": args.torque, "speed_rpm": args.speed_rpm,
          "s_min": args.s_min, "n_psi": args.n_psi, "fs_root_fillet_mm": design.fillets.fs_root * design.m}  # fmt: skip
    life = fat.life
    hours = "infinite" if life.infinite else (f"{life.hours:.4g} h" if life.hours is not None else "—")
    lines = [
        f"material {mat.name}: E {mat.E_MPa:.0f} MPa, S_u {mat.ultimate_MPa:.0f}, S_y {mat.yield_MPa:.0f}, "
        f"S_e' {fat.endurance_limit_MPa:.0f} MPa",
        f"rim bending (WG): max {fat.stress.bending.sigma_max_MPa:.2f}, min {fat.stress.bending.sigma_min_MPa:.2f}, "
        f"amplitude {fat.stress.bending.amplitude_MPa:.2f} MPa (thin ring {fat.stress.bending.closed_form_MPa:.2f})",
        f"torsional shear at {args.torque:g} N·m: {fat.stress.tau_MPa:.2f} MPa",
        f"rim safety factors: Goodman {fat.goodman:.3f}, Soderberg {fat.soderberg:.3f}, first-cycle yield {fat.langer:.3f}; "
        f"life {hours}" + (f" at {args.speed_rpm:g} rpm" if args.speed_rpm else ""),
        f"rated torque of the rim (S_min {args.s_min:g}): {rated.torque_Nm:.4g} N·m — {rated.limited_by}",
        f"mass of FS + CS: {rated.mass_kg:.4g} kg" if rated.mass_kg else "mass: —",
        f"load sharing at {args.torque:g} N·m ({args.n_psi} WG angles over a revolution): "
        f"{int(ls.n_loaded.min())}–{int(ls.n_loaded.max())} teeth loaded, max tooth load {ls.max_load_N:.3f} N "
        f"({phases.max_load_N:.3f} N over the tooth phases, 12 WG angles over one phase period, as the "
        f"tooth-root rating samples it), "
        f"wind-up {float(np.mean(ls.theta_rad)) * ARCSEC_PER_RAD:.3f} arcsec",
        f"lost motion at ±{curve.lost_motion_torque_Nm:.3g} N·m: {curve.lost_motion_arcsec:.3f} arcsec "
        f"(max over ψ {curve.lost_motion_max_arcsec:.3f})",
    ]  # fmt: skip
    if root is not None:
        lines += [
            f"tooth root (FE, plane stress, {root.k_MPa_per_N_per_mm:.3f} MPa per N/mm at the pitch point): "
            f"{root.sigma_min_MPa:.1f} .. {root.sigma_max_MPa:.1f} MPa at {args.torque:g} N·m, Goodman {root.goodman:.3f}, "
            f"first-cycle yield {root.langer:.3f}",
            f"rated torque of the tooth root (S_min {args.s_min:g}): {root.rated_torque_Nm:.4g} N·m",
        ]  # fmt: skip
    else:
        lines.append("tooth root: not rated — it needs a root fillet (fillets.fs_root > 0, or --fillets auto); a sharp "
                     "corner's FE stress is singular")  # fmt: skip
    if cupst is not None and cup_rating is not None:
        t = cupst.torsion
        lines += [
            f"cup ({args.coning} coning): diaphragm radial bending at the boss ±{cupst.diaphragm_radial_MPa:.2f} MPa, "
            f"wall axial membrane ±{cupst.wall_axial_MPa:.3g} MPa (2 cycles per WG revolution)",
            f"cup torsion in series with the teeth: {1 / t['total']:.4g} N·m/rad (diaphragm {1 / t['diaphragm']:.4g}, "
            f"wall {1 / t['wall']:.4g}, rim {1 / t['rim']:.4g})",
            f"rated torque of the diaphragm (S_min {args.s_min:g}): {cup_rating['torque_Nm']:.4g} N·m",
        ]  # fmt: skip
    if wg is not None:
        lines += wg_bearing_lines(wg)
    parts = "rim" + (", tooth root" if root is not None else "") + (", diaphragm" if cup_rating is not None else "")
    lines.append(f"rated torque of the flexspline ({parts}; S_min {args.s_min:g}, infinite life): {fs_rating:.4g} N·m"
                 + ("" if wg is None else f"; of the drive, with the WG bearing's life: {drive:.4g} N·m"))  # fmt: skip
    if rated.mass_kg:
        lines.append(f"torque density (that rating / FS + CS mass): {drive / rated.mass_kg:.4g} N·m/kg")
    missing = ["ratcheting"] + ([] if cupst is not None else ["the cup (give --cup for its coning stresses and "
                                "torsion)"]) + ([] if wg is not None else ["the WG bearing (--bearing)"])  # fmt: skip
    lines.append(f"not yet included: {', '.join(missing)}, the WG plug"
                 + ("" if cupst is None else ", the diaphragm's root fillet")
                 + ("" if cupst is not None else "; the stiffness omits the cup's torsion and the WG") + " (see the README)")  # fmt: skip
    figs = {"rim_bending": plot_rim_bending(fat.stress.bending, st), "tooth_loads": plot_tooth_loads(ls, st),
            "stiffness": plot_stiffness(curve, st), "goodman": plot_goodman(fat, mat, st)}  # fmt: skip
    if wg is not None:
        fig_st = {k: v for k, v in st.items() if k != "speed_rpm"}  # the bearing's own speed is below
        figs["wg_bearing"] = plot_wg_bearing(wg, {**fig_st, "bearing": wg["bearing"]["name"], "C_N": wg["bearing"]["C_N"],
                                                  "bearing_speed_rpm": wg["n_rpm"], "life_required_h": wg["life_required_h"],
                                                  "bearing_model": wg["life"]["bearing_model"]})  # fmt: skip
    data = {"design": design.to_dict(), "settings": st, "lines": lines, "rim": dict(fat.settings),
            "goodman": fat.goodman, "soderberg": fat.soderberg, "langer": fat.langer,
            "rated_torque_Nm": rated.torque_Nm, "rated": dict(rated.settings), "volumes_mm3": volumes,
            "flexspline_rated_torque_Nm": fs_rating, "drive_rated_torque_Nm": drive, "wg_bearing": wg,
            "load_sharing": ls.as_dict(), "load_sharing_over_the_tooth_phases": phases.as_dict(),
            "lost_motion_arcsec": curve.lost_motion_arcsec,
            "stiffness": {"torques_Nm": curve.torques_Nm, "theta_mean_rad": curve.theta_mean_rad},
            "tooth_root": None if root is None else root.as_dict(),
            "cup": None if cupst is None else {**cupst.as_dict(), "rating": cup_rating}}  # fmt: skip
    paths = write_strength_report(out, data, figs)
    _refresh_html(out)
    if root is not None:
        from .io.strength_plots import plot_tooth_stress

        paths.append(plot_tooth_stress(root.fe, out / "tooth_stress.png"))
    print(f"strength of {design.name} -> {out / 'strength.md'}")
    for line in lines:
        print(f"  {line}")
    print(f"  files: {len(paths)} in {out}")
    return EXIT_OK


ARCSEC_PER_RAD = 180 / math.pi * 3600


def _check_bearing(design, name: str, C_N: float | None) -> None:
    """--bearing and --bearing-c-n where they enter: a known bearing that fits the FS bore, or
    auto with a C of your own, or none without one."""
    from .strength.bearing import wg_bearing

    if C_N is not None:
        if name != "auto":
            raise ParameterError("--bearing", name, "auto (or left out) with --bearing-c-n, whose C is your bearing's")
        return
    if name == "none":
        return
    try:
        wg_bearing(design, name)
    except ParameterError as err:
        raise ParameterError("--bearing", name, err.allowed) from None


# --------------------------------------------------------------------------- study
def _int_list(flag: str, lo: int, hi: int) -> Callable[[str], list[int]]:
    def parse(text: str) -> list[int]:
        allowed = f"is not allowed: a comma list of whole numbers in [{lo}, {hi}], like 14,17,20"
        try:
            vals = [int(t) for t in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(f"{_show(text)} {allowed}") from None
        if not vals or any(not lo <= v <= hi for v in vals) or len(set(vals)) != len(vals):
            raise argparse.ArgumentTypeError(f"{_show(text)} {allowed}")
        return vals

    return parse


def cmd_study(args: argparse.Namespace) -> int:
    """A design study on Dask (swgcad.study): the Parquet table, and for the catalogue one TOML
    per cell and the heat maps."""
    from .study import catalogue_study, load_study, run_study

    if args.study == "catalogue":
        kw = {k: getattr(args, k) for k in ("sizes", "ratios") if getattr(args, k) is not None}
        study = catalogue_study(**kw)
    else:
        if args.sizes is not None or args.ratios is not None:
            raise ParameterError("--sizes" if args.sizes is not None else "--ratios", args.sizes or args.ratios,
                                 "only with the catalogue preset (swgcad study catalogue)")  # fmt: skip
        study = load_study(check_path(args.study, "study file"))
    run = current_run()
    if run is not None:
        run.design = study.name
    out = check_path(args.out, "--out") if args.out is not None else Path("out") / study.name
    bar = None
    if _status.enabled:
        from tqdm import tqdm

        bar = tqdm(total=study.n, file=sys.stderr, unit="design", desc=study.name[:30], dynamic_ncols=True)

    def progress(done: int, total: int) -> None:
        if bar is not None:
            bar.n = done
            bar.refresh()

    try:
        res = run_study(study, out, scheduler=args.scheduler, workers=args.workers, timeout_s=args.timeout_s,
                        serial=args.serial, retry_failed=args.retry_failed, progress=progress)  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    files = list(res.files)
    if study.method == "catalogue":
        from .io.study_files import write_heatmaps
        from .study import CATALOGUE_METRICS, catalogue_grids, read_rows, write_cells

        rows = list(read_rows(out).values())
        files += write_cells(rows, out / "cells")
        sizes, ratios, grids = catalogue_grids(rows)
        st = {"study": study.name, "base": study.base.name, "cells": f"{len(sizes)}x{len(ratios)}",
              **{f"{t}.{k}": v for t, kv in study.tasks.items() for k, v in kv.items()}}  # fmt: skip
        files += write_heatmaps(grids, sizes, ratios, CATALOGUE_METRICS, out, st)
    print(f"study {study.name}: {res.n} designs ({study.method}; {', '.join(study.compute)}) -> {res.path}")
    print(f"  {res.skipped} already in the table, {res.ran} computed on {res.scheduler}"
          f"{f' ({res.workers} workers)' if res.workers else ''} in {res.elapsed_s:.1f} s; "
          f"{res.failed} failed (see the error column)")  # fmt: skip
    print(f"  files: {len(files)} in {out}")
    return EXIT_OK


# --------------------------------------------------------------------------- main
def _epilog() -> str:
    return "exit status:\n" + "\n".join(f"  {code:>3}  {what}" for code, what in EXIT_CODES.items())


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="swgcad", description="Strain wave gear design with double-circular-arc teeth.",
                epilog=_epilog(), formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sp = sub.add_parser("profile", help="the flexspline DCA tooth: CSV, PNG/SVG plot, summary")
    _design_args(sp)
    sp.add_argument("--points", type=_int_flag(10, MAX_POINTS), default=400,
                    help=f"samples along the flank, 10 to {MAX_POINTS} (default 400)")  # fmt: skip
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
    _fillet_args(sa)
    _process_args(sa)
    sa.set_defaults(func=cmd_analyze)
    so = sub.add_parser("optimize", help="optimize the tooth parameters: weighted sum (and --pareto front)")
    _design_args(so)
    so.add_argument("--weights", type=_weights, default=(0.7, 0.3), help="w1,w2 of F = w1*J/j_ref + w2*(1 - h_e/h_ref)")
    so.add_argument("--seed", type=_int_flag(0, 2**32 - 1), default=0,
                    help="random seed, 0 to 2**32-1 (same seed, same result)")  # fmt: skip
    so.add_argument("--workers", type=_int_flag(1, 256), default=1, help="parallel evaluations (processes), 1 to 256")
    so.add_argument("--maxiter", type=_int_flag(1, 100_000), default=25,
                    help="generations of differential evolution, 1 to 100000 (default 25)")  # fmt: skip
    so.add_argument("--popsize", type=_int_flag(1, 1000), default=8,
                    help="population per variable, 1 to 1000 (default 8)")  # fmt: skip
    so.add_argument("--polish", action="store_true", help="finish with a bounded local L-BFGS-B step")
    so.add_argument("--pareto", action="store_true", help="also the (J, h_e) Pareto front with NSGA-II")
    so.add_argument("--objectives", default="backlash,height", metavar="LIST",
                    help="the front's objectives with --pareto: backlash,height (default) or backlash,height,torque "
                         "(NSGA-III; the rated torque of rim and tooth root)")  # fmt: skip
    so.add_argument("--material", default="4340", metavar="NAME", help="with a torque objective: the material")
    so.add_argument("--bearing", default="auto", metavar="NAME",
                    help="with a torque objective: the WG bearing whose L10 life (7000 h at 2000 rpm) also rates the "
                         "drive: auto (default), a series-18 bearing by name (61800 to 61838), or none")  # fmt: skip
    so.add_argument("--s-min", type=_float_flag(1.000001, 100.0), default=1.5, metavar="S",
                    help="with a torque objective: the least safety factor (default 1.5)")  # fmt: skip
    so.add_argument("--robust-grade", type=_int_flag(1, 11), default=None, metavar="G",
                    help="robust objective: J is the 95 %% backlash of a seeded tolerance Monte Carlo under ISO 1328-1 "
                         "class G (both gears), subject to P(interference) <= --p-interference")  # fmt: skip
    so.add_argument("--p-interference", type=_float_flag(1e-6, 0.999999), default=None, metavar="P",
                    help="with --robust-grade: the largest P(interference) allowed (default 0.05)")  # fmt: skip
    so.add_argument("--robust-samples", type=_int_flag(10, 100_000), default=200, metavar="N",
                    help="with --robust-grade: drives per candidate, common random numbers (default 200)")  # fmt: skip
    so.set_defaults(func=cmd_optimize)
    sd = sub.add_parser("design", help="solids of FS, CS, WG and the assembly: STEP, STL, DXF, SVG")
    _design_args(sd)
    sd.add_argument("--variant", choices=["ring", "cup"], default="ring", help="flexspline: ring (default) or cup")
    sd.add_argument("--cup", default=None, metavar="K=V,...",
                    help="cup proportions with --variant cup (see swgcad cup --help), e.g. length_factor=1.0")  # fmt: skip
    sd.add_argument(
        "--bolt-holes",
        default=None,
        metavar="N,D,PCD",
        help="bolt holes through the CS: count, diameter, pitch circle (mm)",
    )
    sd.add_argument(
        "--formats",
        default="step,stl,dxf,html",
        help="comma list of step, stl, dxf, svg, html (report.html with a 3-D view; a report.html already in --out is "
        "rewritten either way; default step,stl,dxf,html)",
    )
    _chord_args(sd, "STL chord tolerance in mm, 1e-5 to 1 (default 0.001)")
    sd.add_argument("--wg-angle-deg", "--wg-angle", type=_float_flag(-360.0, 360.0), default=0.0, action=_Renamed,
                    old=("--wg-angle",), metavar="DEG",
                    help="WG angle of the assembly, deg, -360 to 360 (default 0; --wg-angle: the old flag)")  # fmt: skip
    sd.add_argument("--dxf-curves", choices=["biarc", "spline", "polyline"], default=None,
                    help="how outlines.dxf draws the CS flanks and the cam: biarc (default: G1 arcs and lines within "
                         "0.5 µm, what wire-EDM CAM reads), spline (cubic SPLINE within 0.5 µm) or polyline")  # fmt: skip
    sd.add_argument("--dxf-polyline", action="store_true", help="the old spelling of --dxf-curves polyline")
    sd.add_argument("--assembly-clearance-um", type=_float_flag(0.0, 1000.0), default=0.0, metavar="UM",
                    help="also write assembly_clearance.step, the CS opened by UM µm (the flank allowance as an exact "
                         "offset) so that CAD interference checks list no zero-backlash slivers; 0 to 1000 (default "
                         "0: not written)")  # fmt: skip
    _fillet_args(sd)
    _process_args(sd)
    sd.set_defaults(func=cmd_design)
    sk = sub.add_parser(
        "check", help="interference check with manifold3d booleans over a WG revolution (exit 3 if found)"
    )
    sk.add_argument(
        "meshes", nargs="*", metavar="MESH", help="FS.stl CS.stl: check exported meshes instead of the design"
    )
    _design_args(sk)
    sk.add_argument("--n-psi", "--angles", type=int, default=360, action=_Renamed, old=("--angles",), metavar="N",
                    help="WG angles over a revolution, 8 to 100000, at most 2e6 / z_flex (default 360; "
                         "--angles: the old flag)")  # fmt: skip
    _chord_args(sk, "chord tolerance of the meshes, mm (default 0.001); at most 0.003·m, so a module below "
                    "0.334 mm needs a finer export and --chord-mm")  # fmt: skip
    _fillet_args(sk)
    _process_args(sk)
    sk.set_defaults(func=cmd_check)
    sh = sub.add_parser(
        "hob", help="the generating rack of the flexspline teeth (DXF, CSV, PNG) and whether it cuts them"
    )
    _design_args(sh)
    sh.add_argument("--points", type=_int_flag(20, 5000), default=400, metavar="N",
                    help="flank samples of the rack, 20 to 5000 (default 400)")  # fmt: skip
    _fillet_args(sh)
    sh.set_defaults(func=cmd_hob)
    sc3 = sub.add_parser(
        "cup", help="cup flexspline: coning, backlash per section, longitudinal modification, 3-D check (exit 3)"
    )
    _design_args(sc3)
    sc3.add_argument("--cup", default=None, metavar="K=V,...",
                     help="cup proportions: length_factor, wall_factor, diaphragm_factor, boss_factor, "
                          "boss_bore_factor, boss_height_factor, wg_position (0 open end .. 1 rear; default 0.5)")  # fmt: skip
    sc3.add_argument("--coning", choices=["linear", "shell", "none"], default="linear",
                     help="coning model: linear (inextensional, default), shell (semi-membrane wall with the "
                          "diaphragm's bending), none (a ring: every section alike)")  # fmt: skip
    sc3.add_argument("--sections", type=_int_flag(3, 201), default=11, metavar="N",
                     help="sections over the face, rear to open end, 3 to 201 (default 11)")  # fmt: skip
    sc3.add_argument("--design-at", type=_float_flag(-1.0, 1.0), default=None, metavar="ZETA",
                     help="the section the CS is designed at, ζ = (z − z_wg)/b (default the WG plane)")  # fmt: skip
    sc3.add_argument("--compensate", choices=["sections", "relief", "crowning", "taper", "none"], default="sections",
                     help="longitudinal modification of the FS tooth thickness: per section (default, exact at "
                          "every section), relief (a+bζ+c|ζ|), crowning (a+bζ+cζ²), taper (a+bζ) or none")  # fmt: skip
    sc3.add_argument("--addendum", choices=["rear", "hold", "none"], default="rear",
                     help="addendum taper: rear (default: the tip raised where the coning lowers it, so h_e is "
                          "nowhere below its design value), hold (h_e the design value on every section), none")  # fmt: skip
    sc3.add_argument("--n-psi", type=_int_flag(8, 3600), default=360, metavar="N",
                     help="WG angles of the section analysis, 8 to 3600 (default 360)")  # fmt: skip
    sc3.add_argument("--check-3d", type=_int_flag(0, 3600), default=0, metavar="N",
                     help="also intersect the coned 3-D teeth with the CS in manifold3d at N WG angles (0: off)")  # fmt: skip
    sc3.add_argument("--formats", type=_cup_formats, default=(), metavar="LIST",
                     help="write the modified flexspline ring as a lofted solid: step,stl")  # fmt: skip
    sc3.add_argument("--loft-sections", type=_int_flag(2, 41), default=None, metavar="N",
                     help="sections of the lofted solid, 2 to 41 (default: the rows of the per-section "
                          "modification, where it is exact; else 5)")  # fmt: skip
    sc3.set_defaults(func=cmd_cup)
    st = sub.add_parser("tolerance", help="Monte Carlo of the as-made drive under ISO 1328-1 tolerances")
    _design_args(st)
    st.add_argument("--grade", type=_int_flag(1, 11), default=None, metavar="G",
                    help="ISO 1328-1:2013 flank tolerance class of both gears, 1 to 11 (else give the bands)")  # fmt: skip
    st.add_argument("--cs-grade", type=_int_flag(1, 11), default=None, metavar="G", help="class of the CS, if other")
    st.add_argument("--profile-um", type=_float_flag(0.0, 1000.0), default=0.0, metavar="UM", help="profile band, µm")
    st.add_argument(
        "--pitch-um", type=_float_flag(0.0, 1000.0), default=0.0, metavar="UM", help="single pitch tolerance, µm"
    )
    st.add_argument("--ecc-um", type=_float_flag(0.0, 1000.0), default=0.0, metavar="UM",
                    help="eccentricity of each gear's teeth, µm")  # fmt: skip
    st.add_argument("--wg-ecc-um", type=_float_flag(0.0, 1000.0), default=0.0, metavar="UM", help="WG eccentricity, µm")
    st.add_argument("--deflection-um", type=_float_flag(0.0, 1000.0), default=0.0, metavar="UM",
                    help="WG deflection tolerance ±, µm")  # fmt: skip
    st.add_argument("--allowance-um", type=_float_flag(0.0, 1000.0), default=None, metavar="UM",
                    help="CS flank allowance (wider tooth space), µm; without one the exact envelope leaves no room")  # fmt: skip
    st.add_argument("--samples", type=_int_flag(1, 100_000), default=1000, metavar="N", help="drives, 1 to 100000")
    st.add_argument("--seed", type=_int_flag(0, 2**32 - 1), default=0, help="random seed (same seed, same numbers)")
    st.add_argument("--p-max", type=_float_flag(1e-6, 0.999999), default=0.05, metavar="P",
                    help="interference level for the widest tolerances (default 0.05)")  # fmt: skip
    _fillet_args(st)
    st.set_defaults(func=cmd_tolerance)
    sg = sub.add_parser(
        "strength", help="rim bending, fatigue, rated torque, load sharing and stiffness (figures, report)"
    )
    _design_args(sg)
    sg.add_argument(
        "--torque", type=_float_flag(0.0, 1e6), default=10.0, metavar="NM", help="output torque, N·m (default 10)"
    )
    sg.add_argument("--material", default="4340", metavar="NAME",
                    help="a built-in material (4340, 42CrMo4, 17-4PH, PETG, PA12) or one of --materials")  # fmt: skip
    sg.add_argument("--materials", default=None, metavar="FILE", help="a TOML file of your own materials")
    sg.add_argument("--speed-rpm", type=_float_flag(1e-3, 1e6), default=None, metavar="RPM",
                    help="input (WG) speed for the life in hours, rpm (the WG bearing's: 2000 if not given)")  # fmt: skip
    sg.add_argument("--bearing", default="auto", metavar="NAME",
                    help="the WG bearing: auto (default: the largest ISO series-18 bearing, 61800 to 61838, that fits "
                         "the FS bore), one of them by name, or none")  # fmt: skip
    sg.add_argument("--bearing-c-n", type=_float_flag(1e-3, 1e9), default=None, metavar="N",
                    help="your WG bearing's basic dynamic load rating C, N (its catalogue's; overrides --bearing)")  # fmt: skip
    sg.add_argument("--bearing-life-h", type=_float_flag(1e-3, 1e9), default=7000.0, metavar="H",
                    help="the L10 life the WG bearing's rating is for, hours (default 7000: HD's CSF series)")  # fmt: skip
    sg.add_argument("--cup", default=None, metavar="K=V,...",
                    help="a cup flexspline of these proportions (see swgcad cup --help; '' for the defaults): its "
                         "coning stresses, diaphragm rating and torsion in the stiffness")  # fmt: skip
    sg.add_argument("--coning", choices=["linear", "shell"], default="shell",
                    help="coning model for --cup (default shell: the linear model has no wall membrane stress)")  # fmt: skip
    sg.add_argument("--s-min", type=_float_flag(1.000001, 100.0), default=1.5, metavar="S",
                    help="least safety factor for the rated torque, > 1 (default 1.5)")  # fmt: skip
    sg.add_argument(
        "--n-psi", type=_int_flag(1, 3600), default=36, metavar="N", help="WG angles, 1 to 3600 (default 36)"
    )
    _fillet_args(sg)
    sg.set_defaults(func=cmd_strength)
    sy = sub.add_parser("study", help="a design study on Dask: a sweep, a Latin hypercube, a list or the catalogue "
                        "(Parquet table; a rerun resumes)")  # fmt: skip
    sy.add_argument("study", metavar="STUDY", help="a study file (.toml; see studies/), or catalogue (the preset)")
    sy.add_argument("--out", metavar="DIR", default=None, help="output directory (default: out/<study name>)")
    sy.add_argument("--scheduler", metavar="ADDR", default=None,
                    help="a running Dask scheduler, tcp://host:8786 (default: an embedded LocalCluster)")  # fmt: skip
    sy.add_argument("--timeout-s", type=_float_flag(0.1, 3600.0), default=10.0, metavar="S",
                    help="how long to wait for --scheduler to answer, s (default 10)")  # fmt: skip
    sy.add_argument("--workers", type=_int_flag(1, 1024), default=None, metavar="N",
                    help="LocalCluster worker processes, 1 to 1024 (default: the study's, else one per core)")  # fmt: skip
    sy.add_argument("--serial", action="store_true", help="compute in this process, without Dask")
    sy.add_argument("--retry-failed", action="store_true", help="compute the designs whose rows failed again")
    sy.add_argument("--sizes", type=_int_list("--sizes", 5, 500), default=None, metavar="LIST",
                    help="catalogue: size classes (default 14,17,20,25,32,40,50)")  # fmt: skip
    sy.add_argument("--ratios", type=_int_list("--ratios", 10, 2500), default=None, metavar="LIST",
                    help="catalogue: ratios (default 50,80,100,120,160)")  # fmt: skip
    sy.set_defaults(func=cmd_study)
    return p


class _Terminated(BaseException):
    """Raised by the SIGTERM handler: unwinds like Ctrl-C, so every temporary file is removed."""


def _on_sigterm(signum, frame) -> None:
    signal.signal(signal.SIGTERM, signal.SIG_IGN)  # one unwinding is enough
    raise _Terminated()


def _error(text: str) -> None:
    _status.done()
    sys.stderr.write("swgcad: error: " + " ".join(str(text).split()) + "\n")


def _show_deprecation(show):
    """``warnings.showwarning`` that prints each of swgcad's deprecation notices once as one line
    ``swgcad: note: …`` on stderr and leaves every other warning to ``show``."""
    seen: set[str] = set()

    def showwarning(message, category, filename, lineno, file=None, line=None) -> None:
        if not issubclass(category, SwgcadDeprecationWarning):
            return show(message, category, filename, lineno, file, line)
        if str(message) not in seen:
            seen.add(str(message))
            _note(str(message))

    return showwarning


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns the exit status (argparse errors and ``--help`` raise SystemExit)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        previous = signal.signal(signal.SIGTERM, _on_sigterm)
    except ValueError:  # not the main thread: leave the handler alone
        previous = None
    try:
        with warnings.catch_warnings(), OutputRun(args.command):
            warnings.simplefilter("always", SwgcadDeprecationWarning)
            warnings.showwarning = _show_deprecation(warnings.showwarning)
            return int(args.func(args))
    except SwgcadError as err:
        _error(str(err))
        return EXIT_BAD_INPUT
    except OSError as err:
        where = f": {err.filename}" if err.filename else ""
        _error(f"{err.strerror or err}{where}")
        return EXIT_BAD_INPUT
    except MemoryError:
        _error("out of memory; use a coarser design (analysis.n_profile, analysis.n_phi) or a smaller --n-psi")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        _status.done()
        sys.stderr.write("swgcad: interrupted\n")
        return EXIT_INTERRUPTED
    except _Terminated:
        _status.done()
        sys.stderr.write("swgcad: terminated\n")
        return EXIT_TERMINATED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
