"""The design's file set: STEP/STL/DXF through :mod:`swgcad.cad`, the drawings and the render
from the parts' 2-D outlines (matplotlib), the design and the flank tables.

Every file is written to a temporary name and moved into place: complete or absent.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import CadBuildError, ParameterError
from ..params import real_number

__all__ = ["export_all", "write_svg", "write_assembly_picture", "write_render", "FORMATS"]

FORMATS = ("step", "stl", "dxf", "svg")


def write_svg(parts, path: str | Path, chord_mm: float = 2e-3) -> list[Path]:
    """A drawing of the part outlines (SVG, and PNG beside it), from the B-rep edges sampled to
    ``chord_mm``: much faster than hidden-line removal of the 3-D solids, and what a wire-EDM
    drawing shows anyway."""
    from ..cad.export import profile_loops
    from .plots import plot_drawing, save_figure

    loops = profile_loops(parts, chord_mm)
    d = parts.design
    fig = plot_drawing(loops, {"design": d.name, "z1": d.gear.z_flex, "z2": d.gear.z_circ, "module_mm": d.m,
                               "face_width_mm": d.gear.face_width_mm}, detail_center=(0.0, d.gear.r2))  # fmt: skip
    return save_figure(fig, Path(path).with_suffix(""), ("svg", "png"))


def write_assembly_picture(parts, path: str | Path, psi_deg: float = 0.0, chord_mm: float = 2e-3) -> list[Path]:
    """PNG/SVG picture of the assembly at WG angle ψ: CS, the deformed flexspline, the cam."""
    from ..cad.export import assembly_loops
    from .plots import plot_drawing, save_figure

    d = parts.design
    rot = math.radians(psi_deg)
    fig = plot_drawing(assembly_loops(parts, psi_deg, chord_mm),
                       {"design": d.name, "wg_angle_deg": psi_deg, "z1": d.gear.z_flex, "z2": d.gear.z_circ,
                        "deflection_mm": d.u0}, detail_center=(d.gear.r2 * math.sin(rot), d.gear.r2 * math.cos(rot)))  # fmt: skip
    fig.axes[0].set_title(f"{d.name}: assembly at WG angle {psi_deg:g}° (flexspline deformed)")
    fig.axes[1].set_title("detail at the WG major axis")
    return save_figure(fig, Path(path).with_suffix(""), ("png", "svg"))


def write_render(parts, path: str | Path, psi_deg: float = 0.0, chord_mm: float = 5e-3) -> list[Path]:
    """A shaded 3-D rendering (PNG) of the assembly at WG angle ψ and of the meshing zone, from
    the solids' outlines sampled to ``chord_mm`` and extruded by manifold3d."""
    import manifold3d as mf

    from ..cad.export import assembly_loops
    from .plots import plot_render, save_figure

    d = parts.design
    b = d.gear.face_width_mm
    rot = math.radians(psi_deg)
    colours = {
        "circular spline": (0.62, 0.64, 0.68),
        "flexspline": (0.25, 0.50, 0.85),
        "wave generator": (0.92, 0.58, 0.18),
    }
    meshes = {}
    for name, ls in assembly_loops(parts, psi_deg, chord_mm).items():
        m = mf.CrossSection([lp * 1000.0 for lp in ls], mf.FillRule.EvenOdd).extrude(b * 1000.0).to_mesh()
        meshes[name] = (np.asarray(m.vert_properties)[:, :3] / 1000.0, np.asarray(m.tri_verts), colours[name])
    zx, zy = d.gear.r2 * math.sin(rot), d.gear.r2 * math.cos(rot)
    fig = plot_render(meshes, {"design": d.name, "wg_angle_deg": psi_deg, "chord_um": chord_mm * 1e3},
                      zoom=(zx, zy, 1.2), title=f"{d.name} at WG angle {psi_deg:g}°")  # fmt: skip
    return save_figure(fig, Path(path).with_suffix(""), ("png",))


def export_all(parts, out: str | Path, formats: tuple[str, ...] = ("step", "stl", "dxf"), chord_mm: float = 1e-3,
               psi_deg: float = 0.0, cs_as: str = "spline") -> dict[str, Any]:  # fmt: skip
    """Everything into ``out``: per part STEP/STL, the assembly STEP, DXF, SVG, design, CSV.

    ``formats`` ⊆ :data:`FORMATS`, not empty; ``chord_mm`` in :data:`CHORD_MM_RANGE`; ``psi_deg``
    in [−360, 360].  All are checked before anything is written.
    """
    import time

    from ..cad.export import CHORD_MM_RANGE, write_assembly_step, write_dxf, write_prism_stl, write_step, write_stl
    from ..cad.parts import Parts
    from ..params import save_design
    from .tables import write_csv

    if isinstance(formats, str) or not formats or any(f not in FORMATS for f in formats):
        raise ParameterError("formats", formats, "a non-empty tuple of " + ", ".join(FORMATS))
    chord_mm = real_number(chord_mm, "chord_mm", *CHORD_MM_RANGE)
    psi_deg = real_number(psi_deg, "psi_deg", -360.0, 360.0)
    if cs_as not in ("spline", "polyline"):
        raise ParameterError("cs_as", cs_as, "'spline' or 'polyline'")
    if not isinstance(parts, Parts):
        raise ParameterError("parts", parts, "the Parts of swgcad.build")
    out = Path(out)
    written: dict[str, Any] = {"files": [], "timings_s": {}}
    named = {"flexspline": parts.fs, "circular_spline": parts.cs, "wave_generator": parts.wg}
    if "step" in formats:
        t0 = time.perf_counter()
        for n, s in named.items():
            written["files"].append(str(write_step(s, out / f"{n}.step")))
        written["timings_s"]["step_parts"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        written["files"].append(str(write_assembly_step(parts.assembly(psi_deg), out / "assembly.step")))
        written["timings_s"]["step_assembly"] = time.perf_counter() - t0
    if "stl" in formats:
        t0 = time.perf_counter()
        keys = {"flexspline": "flexspline", "circular_spline": "circular spline", "wave_generator": "wave generator"}
        written["stl"] = {}
        for n in named:
            if n == "flexspline" and parts.report.get("fs_variant") == "cup":  # not a prism: the kernel meshes it
                write_stl(parts.fs, out / f"{n}.stl", chord_mm)
                import trimesh

                m = trimesh.load(str(out / f"{n}.stl"))
                written["stl"][n] = {"triangles": int(len(m.faces)), "volume_mm3": float(m.volume),
                                     "watertight": bool(m.is_watertight)}  # fmt: skip
                if not m.is_watertight:
                    (out / f"{n}.stl").unlink()
                    raise CadBuildError("STL of the cup flexspline is not watertight; try a coarser chord tolerance")
            else:
                written["stl"][n] = write_prism_stl(parts.profiles[keys[n]], parts.design.gear.face_width_mm,
                                                    out / f"{n}.stl", chord_mm)  # fmt: skip
            written["files"].append(str(out / f"{n}.stl"))
        written["timings_s"]["stl"] = time.perf_counter() - t0
    if "dxf" in formats:
        t0 = time.perf_counter()
        written["files"].append(str(write_dxf(parts, out / "outlines.dxf", cs_as=cs_as)))
        written["timings_s"]["dxf"] = time.perf_counter() - t0
    if "svg" in formats:
        t0 = time.perf_counter()
        written["files"] += [str(p) for p in write_svg(parts, out / "drawing.svg")]
        written["files"] += [str(p) for p in write_assembly_picture(parts, out / "assembly.png", psi_deg)]
        written["files"] += [str(p) for p in write_render(parts, out / "render.png", psi_deg)]
        written["timings_s"]["svg"] = time.perf_counter() - t0
    save_design(parts.design, out / "design.toml")
    save_design(parts.design, out / "design.json")
    from ..geometry.profile import flex_tooth

    s, xy, _ = flex_tooth(parts.design).sample(400)
    write_csv(out / "fs_flank.csv", ["s_mm", "x_mm", "y_mm"], [s, xy[:, 0], xy[:, 1]], ["S1 frame"])
    from ..meshing.conjugate import solve

    cs = solve(parts.design)
    write_csv(out / "cs_flank.csv", ["x_mm", "y_mm", "branch"], [cs.flank[:, 0], cs.flank[:, 1], cs.flank_branch],
              ["S2 frame, right flank of tooth space 0 ordered by radius; branch 0 = corner trajectory",
               f"B-spline fit max deviation {parts.cs_fit_max_dev_mm * 1e3:.4f} um"])  # fmt: skip
    written["files"] += [str(out / "design.toml"), str(out / "design.json"), str(out / "fs_flank.csv"),
                         str(out / "cs_flank.csv")]  # fmt: skip
    return written
