"""The design's file set: STEP/STL/DXF through :mod:`swgcad.cad`, the drawing, the assembly
picture and the render from the parts' 2-D outlines (matplotlib, no hidden-line removal), the
design and the flank tables.

Work is done once: the conjugate solve carried by ``Parts`` feeds the DXF, the CSV and the STEP;
the deformed flexspline is built once, for the assembly STEP, and drawn from its 2-D outline.
With ``parallel=True`` (the command line's choice) and where a fork is safe, the STEP files are
written by two children (the part files; the assembly with the deformed flexspline) and the DXF by
a third (its biarc fit loads scipy, which nothing else here needs) while this process meshes,
draws and writes the tables, so both cores stay busy.  The deformed flexspline's one check runs in
a child of its own beside the assembly's (unless this process draws the pictures: then the
assembly child checks it first); a failed check leaves no assembly file.  The pictures can also be
drawn by a child started before the solids are built (:func:`start_pictures`, from the drive's
arcs and lines without the kernel), as ``swgcad design`` does.  By default everything runs here,
in order.

Every file is written to a temporary name and moved into place: complete or absent.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .._fork import Forked
from .._io import current_run
from .._polygons import cross_section
from ..errors import ParameterError
from ..params import CHORD_MM_RANGE, real_number

__all__ = [
    "export_all",
    "start_pictures",
    "PicturesJob",
    "PICTURE_FILES",
    "write_svg",
    "write_assembly_picture",
    "write_render",
    "FORMATS",
    "PICTURE_CHORD_MODULES",
    "RENDER_CHORD_MODULES",
]

FORMATS = ("step", "stl", "dxf", "svg")
PICTURE_CHORD_MODULES = 5e-3
"""Chord of the outlines in the detail views of the drawings, × m (1.75 µm at m = 0.35): below a
pixel (6.9 m over about 900 pixels at 150 dpi)."""
OVERVIEW_CHORD_MODULES = 2e-2
"""Chord of the outlines in the whole-drive views, × m (7 µm at m = 0.35; a pixel is 70 µm)."""
DETAIL_HALF_MODULES = 3.43
"""Half width of the detail views, × m (1.2 mm at m = 0.35)."""
RENDER_CHORD_MODULES = 1.5e-2
"""Chord of the outlines extruded for the shaded render, × m (5.25 µm at m = 0.35)."""

_LABEL = {"flexspline": "flexspline", "circular_spline": "circular spline", "wave_generator": "wave generator"}


def _labelled(loops: dict[str, list]) -> dict[str, list]:
    return {_LABEL[k]: v for k, v in loops.items()}


def _clipped(loops: dict[str, list], center, half: float) -> dict[str, list]:
    """The parts of closed loops inside the square ``center`` ± 1.5·``half``, as open polylines."""
    out: dict[str, list] = {}
    for name, ls in loops.items():
        runs = []
        for lp in ls:
            closed = np.vstack([lp, lp[:1]])
            inside = np.all(np.abs(closed - np.asarray(center)) < 1.5 * half, axis=1)
            if not inside.any():
                continue
            # runs of consecutive inside points, each widened by one point so no segment is lost
            idx = np.flatnonzero(np.diff(np.concatenate([[0], inside.astype(np.int8), [0]])))
            for a, b in zip(idx[::2], idx[1::2]):
                runs.append(closed[max(a - 1, 0) : min(b + 1, len(closed))])
        out[_LABEL[name]] = runs
    return out


def _drawing_loops(parts, psi_deg: float | None, chord_mm: float | None):
    """(overview loops, detail runs, detail centre) of the undeformed parts (``psi_deg`` None) or
    of the assembly at ψ."""
    d = parts.design
    fine = _picture_chord(parts, chord_mm)
    coarse = max(fine, OVERVIEW_CHORD_MODULES * d.m)
    rot = 0.0 if psi_deg is None else math.radians(psi_deg)
    center = (d.gear.r2 * math.sin(rot), d.gear.r2 * math.cos(rot))
    half = DETAIL_HALF_MODULES * d.m

    def loops(c):
        return parts.loops(c) if psi_deg is None else parts.assembly_loops(psi_deg, c)

    return _labelled(loops(coarse)), _clipped(loops(fine), center, half), center, half


def _picture_chord(parts, chord_mm: float | None, coeff: float = PICTURE_CHORD_MODULES) -> float:
    c = coeff * parts.design.m if chord_mm is None else chord_mm
    return real_number(c, "chord_mm", *CHORD_MM_RANGE)


def write_svg(parts, path: str | Path, chord_mm: float | None = None) -> list[Path]:
    """A drawing of the part outlines (SVG, and PNG beside it), the outlines sampled to
    ``chord_mm`` (default :data:`PICTURE_CHORD_MODULES` × m): what a wire-EDM drawing shows."""
    from .plots import plot_drawing, save_figure

    d = parts.design
    overview, detail, center, half = _drawing_loops(parts, None, chord_mm)
    fig = plot_drawing(overview, {"design": d.name, "z1": d.gear.z_flex, "z2": d.gear.z_circ, "module_mm": d.m,
                                  "face_width_mm": d.gear.face_width_mm},
                       detail_center=center, detail_half=half, detail_runs=detail)  # fmt: skip
    return save_figure(fig, Path(path).with_suffix(""), ("svg", "png"))


def write_assembly_picture(parts, path: str | Path, psi_deg: float = 0.0, chord_mm: float | None = None) -> list[Path]:
    """PNG/SVG picture of the assembly at WG angle ψ: CS, the deformed flexspline, the cam."""
    from .plots import plot_drawing, save_figure

    d = parts.design
    overview, detail, center, half = _drawing_loops(parts, psi_deg, chord_mm)
    fig = plot_drawing(overview, {"design": d.name, "wg_angle_deg": psi_deg, "z1": d.gear.z_flex, "z2": d.gear.z_circ,
                                  "deflection_mm": d.u0},
                       detail_center=center, detail_half=half, detail_runs=detail)  # fmt: skip
    fig.axes[0].set_title(f"{d.name}: assembly at WG angle {psi_deg:g}° (flexspline deformed)")
    fig.axes[1].set_title("detail at the WG major axis")
    return save_figure(fig, Path(path).with_suffix(""), ("png", "svg"))


def write_render(parts, path: str | Path, psi_deg: float = 0.0, chord_mm: float | None = None) -> list[Path]:
    """A shaded 3-D rendering (PNG) of the assembly at WG angle ψ and of the meshing zone, from
    the outlines sampled to ``chord_mm`` (default :data:`RENDER_CHORD_MODULES` × m) and extruded by
    manifold3d."""

    from .plots import plot_render, save_figure

    d = parts.design
    b = d.gear.face_width_mm
    rot = math.radians(psi_deg)
    colours = {
        "circular spline": (0.62, 0.64, 0.68),
        "flexspline": (0.25, 0.50, 0.85),
        "wave generator": (0.92, 0.58, 0.18),
    }
    c = _picture_chord(parts, chord_mm, RENDER_CHORD_MODULES)
    meshes = {}
    for name, ls in _labelled(parts.assembly_loops(psi_deg, c)).items():
        m = cross_section([lp * 1000.0 for lp in ls]).extrude(b * 1000.0).to_mesh()
        meshes[name] = (np.asarray(m.vert_properties)[:, :3] / 1000.0, np.asarray(m.tri_verts), colours[name])
    zx, zy = d.gear.r2 * math.sin(rot), d.gear.r2 * math.cos(rot)
    fig = plot_render(meshes, {"design": d.name, "wg_angle_deg": psi_deg, "chord_um": c * 1e3},
                      zoom=(zx, zy, 1.2), title=f"{d.name} at WG angle {psi_deg:g}°")  # fmt: skip
    return save_figure(fig, Path(path).with_suffix(""), ("png",))


PICTURE_FILES = ("drawing.svg", "drawing.png", "assembly.png", "assembly.svg", "render.png")
"""The files of the ``svg`` format: the drawing, the assembly picture and the render."""


def _write_pictures(source, out: Path, psi_deg: float) -> dict[str, Any]:
    """The three pictures of ``source``: Parts, or the sketch of :func:`~swgcad.meshing.drive.drive_sketch`."""
    t0 = time.perf_counter()
    files = [str(p) for p in write_svg(source, out / "drawing.svg")]
    files += [str(p) for p in write_assembly_picture(source, out / "assembly.png", psi_deg)]
    files += [str(p) for p in write_render(source, out / "render.png", psi_deg)]
    return {"files": files, "timings_s": {"svg": time.perf_counter() - t0}}


def _pictures_of(design, out: Path, psi_deg: float, cs, dims: dict[str, Any]) -> dict[str, Any]:
    from ..meshing.drive import drive_sketch

    return _write_pictures(drive_sketch(design, cs=cs, **dims), out, psi_deg)


_DIM_KEYS = {"bore_diameter_mm": "fs_bore_diameter_mm", "outer_diameter_mm": "cs_outer_diameter_mm",
             "bearing_mm": "wg_bearing_mm", "shaft_diameter_mm": "wg_shaft_diameter_mm",
             "bolt_holes": "cs_bolt_holes"}  # fmt: skip
"""The keywords of :func:`start_pictures` (those of :func:`swgcad.cad.parts.build`) → the report keys."""


@dataclass(eq=False)
class PicturesJob:
    """The drawing job of :func:`start_pictures`: the job itself and the drive it draws."""

    job: Forked
    design: Any
    psi_deg: float
    out: Path
    cs: Any
    report: dict[str, Any]  # the dimensions it draws (swgcad.meshing.drive.drive_dimensions)
    started: float  # time.time() when it started

    def matches(self, parts, out: Path, psi_deg: float) -> bool:
        """Whether it draws ``parts`` (same design, conjugate, dimensions) at ψ into ``out``."""
        return (self.design == parts.design and self.cs is parts.conjugate and self.psi_deg == psi_deg
                and self.out.resolve() == Path(out).resolve()
                and all(self.report[k] == parts.report[k] for k in _DIM_KEYS.values()))  # fmt: skip

    def drop(self) -> None:
        """Stop it and remove the files it wrote (not an earlier run's: only files newer than its start)."""
        self.job.cancel()
        if not self.job.forked:  # run here on demand: it has not run
            return
        for t in self.job.targets:
            try:
                if t.stat().st_mtime >= self.started:
                    t.unlink()
            except FileNotFoundError:
                pass


def start_pictures(design, out: str | Path, psi_deg: float = 0.0, *, cs=None, parallel: bool = False,
                   **dims: Any) -> PicturesJob:  # fmt: skip
    """The pictures of the ``svg`` format (:data:`PICTURE_FILES`) of the drive that
    :func:`swgcad.cad.parts.build` makes of ``design`` with the conjugate solve ``cs`` (solved here
    if None) and the dimension keywords ``dims`` of ``build`` (``bolt_holes``, ``bore_diameter_mm``,
    …), drawn from its exact arcs and lines without the kernel
    (:func:`~swgcad.meshing.drive.drive_sketch`: the CS flank within 0.01 µm of the conjugate
    points, the solid's within 0.5 µm), in a forked child with ``parallel``.  For a caller that
    builds the solids meanwhile, with the same ``cs`` and ``dims``, and then passes the job to
    :func:`export_all` (``pictures=``), as ``swgcad design`` does: forked before the kernel is
    loaded, the child draws on the second core while this process loads it and builds.  The
    dimensions are checked here, as ``build`` checks them."""
    from ..meshing.conjugate import solve
    from ..meshing.drive import _checked_keywords, drive_dimensions

    if not isinstance(parallel, bool):
        raise ParameterError("parallel", parallel, "True or False")
    unknown = set(dims) - set(_DIM_KEYS)
    if unknown:
        raise ParameterError("start_pictures", sorted(unknown)[0], "a keyword of " + ", ".join(_DIM_KEYS))
    psi_deg = real_number(psi_deg, "psi_deg", -360.0, 360.0)
    bolts, _ = _checked_keywords(design, dims.get("bore_diameter_mm"), dims.get("outer_diameter_mm"),
                                 dims.get("bearing_mm"), dims.get("shaft_diameter_mm"), dims.get("bolt_holes"),
                                 "ring", None, None)  # fmt: skip
    cs_res = solve(design) if cs is None else cs
    kw = {**dims, "bolt_holes": bolts}
    report, _ = drive_dimensions(design, cs_res, **kw)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.time()
    job = Forked(_pictures_of, design, out, psi_deg, cs_res, kw, parallel=parallel,
                 targets=[out / n for n in PICTURE_FILES])  # fmt: skip
    return PicturesJob(job, design, psi_deg, out, cs if cs is not None else cs_res, report, started)


def _write_part_steps(parts, out: Path) -> dict[str, Any]:
    from ..cad.export import write_step
    from ..cad.parts import PART_NAMES

    t0 = time.perf_counter()
    files = [str(write_step(parts.shapes[n], out / f"{n}.step")) for n in PART_NAMES]
    return {"files": files, "timings_s": {"step_parts": time.perf_counter() - t0}}


def _write_assembly_step(parts, out: Path, psi_deg: float, clearance_um: float = 0.0,
                         check_deformed: bool = True) -> dict[str, Any]:  # fmt: skip
    from ..cad.export import write_assembly_step

    t0 = time.perf_counter()
    # without check_deformed, export_all checks the deformed flexspline meanwhile (and removes
    # these files if it fails)
    files = [str(write_assembly_step(parts, out / "assembly.step", psi_deg, check_deformed=check_deformed))]
    if clearance_um > 0:
        files.append(str(write_assembly_step(parts, out / "assembly_clearance.step", psi_deg, clearance_um,
                                             check_deformed=check_deformed)))  # fmt: skip
    return {"files": files, "timings_s": {"step_assembly": time.perf_counter() - t0}}


def _write_dxf_file(parts, out: Path, cs_as: str) -> dict[str, Any]:
    from ..cad.export import write_dxf

    t0 = time.perf_counter()
    report: dict[str, Any] = {}
    files = [str(write_dxf(parts, out / "outlines.dxf", cs_as=cs_as, report=report))]
    return {"files": files, "timings_s": {"dxf": time.perf_counter() - t0}, "dxf": report}


def _drop(job: Forked) -> None:
    """Stop ``job`` and remove its target files (finished or not)."""
    job.cancel()
    for t in job.targets:
        t.unlink(missing_ok=True)


def export_all(parts, out: str | Path, formats: tuple[str, ...] = ("step", "stl", "dxf"), chord_mm: float = 1e-3,
               psi_deg: float = 0.0, cs_as: str = "biarc", parallel: bool = False,
               assembly_clearance_um: float = 0.0, pictures: PicturesJob | None = None) -> dict[str, Any]:  # fmt: skip
    """Everything into ``out``: per part STEP/STL, the assembly STEP, DXF, SVG, design, CSV.

    ``formats`` ⊆ :data:`FORMATS`, not empty; ``chord_mm`` (the STL chord) in
    :data:`~swgcad.params.CHORD_MM_RANGE`; ``psi_deg`` (the WG angle of the assembly) in
    [−360, 360]; ``cs_as`` how the DXF draws the CS flanks and the cam, one of
    :data:`~swgcad.cad.export.DXF_CURVES` (``biarc`` by default).  All are checked before anything
    is written.  With ``parallel`` the children of the module docstring write the STEP and DXF files.
    ``assembly_clearance_um`` > 0 (µm, up to 1000) also writes ``assembly_clearance.step``: the
    assembly with the CS opened by that much, for CAD interference checks.
    ``pictures``: the job of :func:`start_pictures` for these parts (same design, conjugate solve,
    dimensions, ψ and folder: checked), which then draws the ``svg`` format instead of this
    process; it is waited for here.  If anything fails before it has finished, it is stopped and
    its files removed; once finished, its files are recorded as the STEP children's are.
    """
    try:
        return _export_all(parts, out, formats, chord_mm, psi_deg, cs_as, parallel, assembly_clearance_um, pictures)
    except BaseException:
        if isinstance(pictures, PicturesJob) and pictures.job.finished_result() is None:
            pictures.drop()
        raise


def _export_all(parts, out, formats, chord_mm, psi_deg, cs_as, parallel, assembly_clearance_um,
                pictures) -> dict[str, Any]:  # fmt: skip
    from ..cad.export import DXF_CURVES, write_part_stl
    from ..cad.parts import PART_NAMES, Parts
    from ..params import save_design
    from .tables import write_cs_flank_csv, write_csv

    if isinstance(formats, str) or not formats or any(f not in FORMATS for f in formats):
        raise ParameterError("formats", formats, "a non-empty tuple of " + ", ".join(FORMATS))
    chord_mm = real_number(chord_mm, "chord_mm", *CHORD_MM_RANGE)
    psi_deg = real_number(psi_deg, "psi_deg", -360.0, 360.0)
    assembly_clearance_um = real_number(assembly_clearance_um, "assembly_clearance_um", 0.0, 1000.0)
    if assembly_clearance_um > 0 and "step" not in formats:
        raise ParameterError("assembly_clearance_um", assembly_clearance_um, "0 unless the formats include step")
    if cs_as not in DXF_CURVES:
        raise ParameterError("cs_as", cs_as, "one of " + ", ".join(DXF_CURVES))
    if not isinstance(parts, Parts):
        raise ParameterError("parts", parts, "the Parts of swgcad.build")
    if not isinstance(parallel, bool):
        raise ParameterError("parallel", parallel, "True or False")
    if pictures is not None and not (isinstance(pictures, PicturesJob) and "svg" in formats
                                     and pictures.matches(parts, Path(out), psi_deg)):  # fmt: skip
        raise ParameterError("pictures", pictures, "None, or the job of start_pictures for these parts, psi_deg and "
                             "folder, with 'svg' in the formats")  # fmt: skip
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Any] = {"files": [], "timings_s": {}}
    steps: list[Forked] = [] if pictures is None else [pictures.job]
    fs_check: Forked | None = None
    assembly: Forked | None = None
    try:
        if "step" in formats:  # children: the part files, the assembly (and the deformed flexspline's check)
            if not parts.deformed_is_checked(psi_deg) and ("svg" not in formats or pictures is not None):
                # built here, before the forks: one child checks it while another writes the assembly.
                # When this process draws the pictures it is busy, and the assembly child checks it
                # itself (measured on 2 cores: 0.5 s faster each way)
                parts.deformed_shape(psi_deg, checked=False)
                fs_check = parts._deformed_check(psi_deg, parallel=parallel)
            steps.append(Forked(_write_part_steps, parts, out, parallel=parallel,
                                targets=[out / f"{n}.step" for n in PART_NAMES]))  # fmt: skip
            assembly = Forked(_write_assembly_step, parts, out, psi_deg, assembly_clearance_um, fs_check is None,
                              parallel=parallel,
                              targets=[out / "assembly.step", out / "assembly_clearance.step"])  # fmt: skip
            steps.append(assembly)
        if "dxf" in formats:
            steps.append(Forked(_write_dxf_file, parts, out, cs_as, parallel=parallel,
                                targets=[out / "outlines.dxf"]))  # fmt: skip
        if "stl" in formats:
            t0 = time.perf_counter()
            written["stl"] = {}
            loops = parts.loops(chord_mm / 4)  # sampled once for the three parts (the cup is meshed by the kernel)
            for n in PART_NAMES:
                path = out / f"{n}.stl"
                written["stl"][n] = write_part_stl(parts, n, path, chord_mm, loops)
                written["files"].append(str(path))
            written["timings_s"]["stl"] = time.perf_counter() - t0
        if "svg" in formats and pictures is None:
            pics = _write_pictures(parts, out, psi_deg)
            written["files"] += pics["files"]
            written["timings_s"].update(pics["timings_s"])
        save_design(parts.design, out / "design.toml")
        save_design(parts.design, out / "design.json")
        from ..geometry.profile import flex_tooth

        s, xy, _ = flex_tooth(parts.design).sample(400)
        write_csv(out / "fs_flank.csv", ["s_mm", "x_mm", "y_mm"], [s, xy[:, 0], xy[:, 1]], ["S1 frame"])
        write_cs_flank_csv(out / "cs_flank.csv", parts.conjugate,
                           [f"B-spline fit max deviation {parts.cs_fit_max_dev_mm * 1e3:.4f} um"])  # fmt: skip
        written["files"] += [str(out / n) for n in ("design.toml", "design.json", "fs_flank.csv", "cs_flank.csv")]
        if fs_check is not None and assembly is not None:
            try:
                fs_check.result()
            except BaseException:
                fs_check.cancel()
                _drop(assembly)  # an assembly of an invalid solid is not left behind
                raise
            parts._mark_deformed_checked(psi_deg)
        t0 = time.perf_counter()
        step_files = []
        for job in steps:
            try:
                res = job.result()
            except BaseException:
                if job is assembly:  # a failed assembly write (or its check) leaves no assembly, not even an old one
                    _drop(assembly)
                raise
            run = current_run()
            if job.forked and run is not None:  # written by a child: record them here
                for f in res["files"]:
                    run.add(Path(f))
            step_files += res["files"]
            written["timings_s"].update(res["timings_s"])
            written.update({k: v for k, v in res.items() if k not in ("files", "timings_s")})
        written["files"] = step_files + written["files"]
        if steps:
            written["timings_s"]["step_wait"] = time.perf_counter() - t0
    except BaseException:
        run = current_run()
        if fs_check is not None:
            fs_check.cancel()
        for job in steps:
            done = job.finished_result()  # a child that finished: its files are on disk, record them
            job.cancel()
            if run is not None:
                for f in (done or {}).get("files", []) if job.forked else []:
                    run.add(Path(f))
        raise
    return written
