"""``report.html``: one self-contained page beside ``report.md``, working offline.

It is a view of the JSON files in the output folder, nothing computed twice: ``report.json``
(the analysis: backlash against ψ and along the tooth path, the conjugate zones, the per-tooth
table, every setting) and, when they are there, ``optimize.json`` (the Pareto front),
``strength.json`` and ``tolerance.json``.  Everything is inlined — the data as JSON, the plotting
and table code (small vanilla JavaScript drawing SVG, :file:`report_assets/report.js`), and a 3-D
viewer (WebGL2, :file:`report_assets/viewer.js`) of ``assembly.glb``: the assembly as a glTF
binary written with trimesh, embedded base64.  No CDN, no network.

The assembly meshes are kernel-free: the CS ring from the measured CS curve, the flexspline
deformed at WG angles ψ over a revolution (:func:`~swgcad.meshing.deformed.deformed_fs_outline`,
teeth posed by the kinematics), the cam from the neutral curve.  The flexspline frames share one
triangulation, so the viewer interpolates between them and the flexspline turns with the WG.
The GLB holds the flexspline at ψ = 0 as a mesh (any glTF viewer shows the assembly) and each
frame as a point cloud of the z = 0 end face (outline, then bore), which the viewer lifts to the
face width; the frame angles are in the GLB's ``extras`` and the page's data.
"""

from __future__ import annotations

import base64
import html
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["write_html_report", "assembly_glb", "N_FRAMES", "FS_SAMPLES"]

N_FRAMES = 24
"""Flexspline frames over a WG revolution (15° apart; the viewer interpolates between them)."""
FS_SAMPLES = {"convex": 3, "line": 2, "concave": 3, "fillet": 2, "tip": 3, "root land": 2}
"""Points per segment of a posed flexspline tooth in the viewer's mesh (start included)."""
CS_SAMPLES_PER_PITCH = 24
"""Points per CS pitch in the viewer's mesh (by arc length, the corners kept)."""
COLOURS = {
    "circular_spline": (0.62, 0.64, 0.68, 1.0),
    "flexspline": (0.25, 0.50, 0.85, 1.0),
    "wave_generator": (0.92, 0.58, 0.18, 1.0),
}

_SIZES = ("cs_outer_diameter_mm", "wg_bearing_mm", "wg_shaft_diameter_mm")
_JSON_FILES = {"optimize": "optimize.json", "strength": "strength.json", "tolerance": "tolerance.json"}


# --------------------------------------------------------------------------- meshes
def _ring(outer: NDArray[np.float64], inner: NDArray[np.float64], height: float):
    """A prism between two closed loops of the same length whose points are paired (same polar
    angle): vertices [outer z=0, outer z=h, inner z=0, inner z=h], faces (M, 3)."""
    n = len(outer)
    z0, zh = np.zeros((n, 1)), np.full((n, 1), height)
    V = np.vstack([np.hstack([outer, z0]), np.hstack([outer, zh]), np.hstack([inner, z0]), np.hstack([inner, zh])])
    i = np.arange(n)
    j = (i + 1) % n
    F = []
    for a, b in ((0, 1), (2, 3), (1, 3), (0, 2)):  # outer wall, inner wall, top face, bottom face
        F += [np.stack([a * n + i, a * n + j, b * n + j], 1), np.stack([a * n + i, b * n + j, b * n + i], 1)]
    return V, np.vstack(F)


def _polar(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """Clockwise angle from +Y (the S2 convention), unwrapped along the loop."""
    return np.unwrap(np.arctan2(p[:, 0], p[:, 1]))


def _paired(loop: NDArray[np.float64], curve: NDArray[np.float64]) -> NDArray[np.float64]:
    """Points of the closed ``curve`` (about the centre, one point per polar angle) at the polar
    angles of ``loop``'s points."""
    ta, r = np.mod(np.arctan2(curve[:, 0], curve[:, 1]), 2 * math.pi), np.hypot(curve[:, 0], curve[:, 1])
    k = np.argsort(ta)
    ta, r = ta[k], r[k]
    ta, r = np.r_[ta[-1] - 2 * math.pi, ta, ta[0] + 2 * math.pi], np.r_[r[-1], r, r[0]]
    t = np.mod(np.arctan2(loop[:, 0], loop[:, 1]), 2 * math.pi)
    rr = np.interp(t, ta, r)
    return np.stack([rr * np.sin(t), rr * np.cos(t)], axis=1)


def _circle_at(loop: NDArray[np.float64], radius: float) -> NDArray[np.float64]:
    t = np.arctan2(loop[:, 0], loop[:, 1])
    return np.stack([radius * np.sin(t), radius * np.cos(t)], axis=1)


def _resample(pts: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """``n`` points along an open polyline, equally spaced by arc length, ends included."""
    s = np.r_[0.0, np.cumsum(np.hypot(*np.diff(pts, axis=0).T))]
    t = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(t, s, pts[:, 0]), np.interp(t, s, pts[:, 1])], axis=1)


def _cs_ring(cs) -> NDArray[np.float64]:
    """The CS tooth outline for all z2 pitches, CCW, ``CS_SAMPLES_PER_PITCH`` points a pitch."""
    from ..geometry.frames import rotate_cw

    one = np.asarray(cs.outline(), dtype=float)
    if _polar(one)[-1] < _polar(one)[0]:  # the pitch runs counter-clockwise (decreasing clockwise angle)
        one = one[::-1]
    one = _resample(one, CS_SAMPLES_PER_PITCH + 1)[:-1]  # one pitch, its end the next one's start
    pitch = 2 * math.pi / cs.z
    return np.vstack([rotate_cw(one, j * pitch) for j in range(cs.z)])[::-1]


def _fs_frames(design, psis: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """The deformed flexspline's outline at each WG angle ψ (rad), counter-clockwise from tooth 0,
    (N, 2) mm: every tooth posed as :func:`~swgcad.meshing.deformed.deformed_fs_outline` poses
    it (M21 at its φ1, turned to the CS tooth space it engages), sampled with a fixed count per
    segment (:data:`FS_SAMPLES`), neighbouring teeth joined by a straight root land.  Tooth by
    tooth and point by point, the frames pair (tests/test_html_report.py holds them against
    deformed_fs_outline)."""
    from ..geometry.frames import apply_pose, fold_lobes, rotate_cw
    from ..geometry.profile import flex_tooth, sample_segment
    from ..meshing.kinematics import kinematics

    kin, tooth = kinematics(design), flex_tooth(design)
    z1, z2 = kin.z1, kin.z2
    segs = tooth.outline()[1:-1]  # root corner to root corner: the root half-arcs become lands
    one = np.vstack([sample_segment(sg, FS_SAMPLES.get(sg.label, 3)) for sg in segs] + [np.array([segs[-1].end])])
    seq = np.r_[0, np.arange(z1 - 1, 0, -1)]  # tooth 0, then counter-clockwise (decreasing angle)
    out = []
    for psi in psis:
        raw = 2 * math.pi * seq / z1 - (z2 / z1) * psi  # undeformed angle from the WG major axis
        phi_f, lobe = fold_lobes(raw)
        beta, ox, oy = kin.pose(kin.phi1_of_phi(phi_f))
        A = psi + lobe * math.pi + (z1 / z2) * phi_f  # the CS tooth space it engages
        posed = rotate_cw(apply_pose(one[None], beta[:, None], ox[:, None], oy[:, None]), A[:, None])
        land = 0.5 * (posed[:, -1] + np.roll(posed[:, 0], -1, axis=0))  # the root land's midpoint
        out.append(np.concatenate([posed, land[:, None]], axis=1).reshape(-1, 2))
    return out


def assembly_glb(
    design, cs, n_frames: int = N_FRAMES, parts: dict[str, Any] | None = None
) -> tuple[bytes, dict[str, Any]]:
    """The assembly as a GLB (trimesh) and its description for the viewer.

    ``cs`` : the measured CS curve (``analysis.cs``); ``parts`` : the report of
    :func:`swgcad.build` (outer diameter, bearing, shaft), else its defaults.  Returns (GLB bytes, meta) with meta =
    {frames_psi_deg, face_width_mm, n_outline, parts}.  The flexspline frame k (ψ = 360·k/n
    degrees, k = 0…n, the last one the first again, its teeth moved on by z2 − z1) is the
    point cloud ``flexspline_frame_kk``: the outline then the bore at z = 0.
    """
    import trimesh

    from ..geometry.frames import rotate_cw
    from ..meshing.deformed import cam_outline_points, neutral_offset

    g = design.gear
    b = g.face_width_mm
    z1, z2 = g.z_flex, g.z_circ
    # CS: the toothed loop inside, the rim outside (the default outer diameter of swgcad.build)
    cs_in = _cs_ring(cs)
    p = parts or {}  # the sizes of swgcad.build's report (cad_report.json "parts"), else its defaults
    cs_out = _circle_at(cs_in, p.get("cs_outer_diameter_mm", 2 * (g.r2 + 0.1 * g.r2 + 3 * g.module_mm)) / 2)
    # WG: the cam (the FS bore less a bearing section, 0.08·r_m by default) and the shaft bore, at ψ = 0
    cam = cam_outline_points(design, p.get("wg_bearing_mm", 0.08 * design.r_m))[:-1][::2]
    wg_in = _circle_at(cam, p.get("wg_shaft_diameter_mm", 0.6 * design.r_m) / 2)
    psis = np.linspace(0.0, 2 * math.pi, n_frames + 1)
    bore = neutral_offset(design, -g.rim_mm / 2)[:-1]  # the neutral curve − t/2, WG frame
    # each frame's bore: turned to ψ, at the polar angles of the outline's points
    frames = [(o, _paired(o, rotate_cw(bore, psi))) for o, psi in zip(_fs_frames(design, psis), psis)]
    scene = trimesh.Scene()

    def mesh(name, V, F):
        m = trimesh.Trimesh(V, F, process=False)
        m.visual = trimesh.visual.TextureVisuals(
            material=trimesh.visual.material.PBRMaterial(name=name, baseColorFactor=COLOURS[name],
                                                         metallicFactor=0.1, roughnessFactor=0.6))  # fmt: skip
        scene.add_geometry(m, geom_name=name, node_name=name)

    mesh("circular_spline", *_ring(cs_out, cs_in, b))
    mesh("wave_generator", *_ring(cam, wg_in, b))
    mesh("flexspline", *_ring(*frames[0], b))
    for k, (outline, bore) in enumerate(frames):
        pc = trimesh.PointCloud(np.hstack([np.vstack([outline, bore]), np.zeros((2 * len(outline), 1))]))
        scene.add_geometry(pc, geom_name=f"flexspline_frame_{k:02d}", node_name=f"flexspline_frame_{k:02d}")
    meta = {"design": design.to_dict(), "sizes": {k: p.get(k) for k in _SIZES}, "frames_psi_deg": [float(x) for x in np.degrees(psis)], "face_width_mm": b, "n_outline": len(frames[0][0]),
            "parts": list(COLOURS), "z_flex": z1, "z_circ": z2, "r2_mm": g.r2,
            "outer_radius_mm": float(np.hypot(*cs_out[0])),
            "samples": {"fs_per_segment": FS_SAMPLES, "cs_per_pitch": CS_SAMPLES_PER_PITCH, "n_frames": n_frames}}  # fmt: skip
    scene.metadata["swgcad_viewer"] = meta  # trimesh writes the scene metadata as the glTF scene's extras
    return scene.export(file_type="glb", include_normals=False), meta


# --------------------------------------------------------------------------- page
def _asset(name: str) -> str:
    return (resources.files("swgcad.io") / "report_assets" / name).read_text(encoding="utf-8")


def _flat(d: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """Nested settings as (dotted key, value) rows."""
    if isinstance(d, dict):
        rows: list[tuple[str, Any]] = []
        for k, v in d.items():
            rows += _flat(v, f"{prefix}{k}.")
        return rows
    return [(prefix[:-1], d)]


def _settings_table(title: str, d: dict[str, Any], key: str) -> str:
    rows = "".join(
        f"<tr><td>{html.escape(k)}</td><td>{html.escape(json.dumps(v, ensure_ascii=False) if not isinstance(v, str) else v)}</td></tr>"
        for k, v in _flat(d)
    )
    return (f'<details open class="settings" data-settings="{html.escape(key)}"><summary>{html.escape(title)}</summary>'
            f'<table class="kv"><tbody>{rows}</tbody></table></details>')  # fmt: skip


def _json_script(obj: Any) -> str:
    # safe inside <script>: no "</" sequence can close the element
    return json.dumps(obj, ensure_ascii=False, allow_nan=False).replace("</", "<\\/")


def write_html_report(out: str | Path, analyses: dict[str, Any] | None = None, *, with_3d: bool = True) -> Path:
    """``report.html`` in ``out`` from the JSON files there: ``report.json`` (``swgcad analyze``)
    and/or ``cad_report.json`` (``swgcad design``), and ``optimize.json``, ``strength.json``,
    ``tolerance.json`` when present and about the same design.

    With ``analyses`` (the MeshAnalysis objects report.json was written from) the assembly meshes
    are built from the first one's CS; without, an ``assembly.glb`` in ``out`` made for the same
    design is reused, else the CS is measured again from the design in the JSON.  The GLB is
    written beside the page.  Returns the path of the page."""
    from .._io import write_atomic, write_text_atomic
    from ..errors import ParameterError
    from .tables import to_jsonable

    out = Path(out)

    def load(name: str) -> Any:
        p = out / name
        if not p.is_file():
            return None
        try:
            return json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None  # a damaged side file does not stop the report; its section is left out

    report = load("report.json") or {}
    cad = load("cad_report.json")
    if not report and not cad:
        raise ParameterError("out", str(out), "a folder with the report.json of swgcad analyze or the "
                             "cad_report.json of swgcad design")  # fmt: skip
    designs = {r.get("design", {}).get("name") for r in report.values()} if report else set()
    if cad is not None and report and (cad.get("design") or {}).get("name") not in designs:
        cad = None  # the CAD files of another design
    if cad is not None and not report:
        designs = {(cad.get("design") or {}).get("name")}
    extra: dict[str, Any] = {"cad": cad} if cad is not None else {}
    for key, name in _JSON_FILES.items():
        side = load(name)
        if side is not None and _design_of(key, side) in designs:  # only results of this report's design
            extra[key] = side
    design_dict = next(iter(report.values()))["design"] if report else cad["design"]
    glb_b64, meta = None, None
    if with_3d:
        glb_path = out / "assembly.glb"
        old = glb_path.read_bytes() if glb_path.is_file() and not analyses else None
        old_meta = _glb_meta(old) if old else None
        sizes = {k: (cad or {}).get("parts", {}).get(k) for k in _SIZES}
        if old is not None and old_meta and old_meta.get("design") == design_dict and old_meta.get("sizes") == sizes:
            glb, meta = old, old_meta
        else:
            if analyses:
                a = next(iter(analyses.values()))
                design, cs = a.design, a.cs
            else:
                from ..meshing.cs import cs_curve
                from ..params import design_from_dict

                design = design_from_dict(design_dict)
                cs = cs_curve(design)
            glb, meta = assembly_glb(design, cs, parts=(cad or {}).get("parts"))

            def _write(tmp: Path, data: bytes = glb) -> None:
                tmp.write_bytes(data)

            write_atomic(glb_path, _write)
        glb_b64 = base64.b64encode(glb).decode("ascii")
    data = to_jsonable({"report": report, **extra, "viewer": meta})
    names = list(report) or sorted(n for n in designs if n)
    settings_html = []
    for name, r in report.items():
        settings_html.append(_settings_table(f"{name}: analysis settings", r.get("settings", {}), f"{name}.settings"))
        settings_html.append(_settings_table(f"{name}: design", r.get("design", {}), f"{name}.design"))
    if cad is not None:
        if not report:
            settings_html.append(_settings_table(f"{names[0]}: design", cad.get("design", {}), f"{names[0]}.design"))
        cad_settings = {k: v for k, v in cad.items() if k not in ("design", "parts", "exports")}
        settings_html.append(_settings_table("CAD export settings", cad_settings, "cad.settings"))
    for key in ("optimize", "strength", "tolerance"):
        if key in extra and isinstance(extra[key].get("settings"), dict):
            settings_html.append(_settings_table(f"{key} settings", extra[key]["settings"], f"{key}.settings"))
    if meta:
        shown = {k: v for k, v in meta.items() if k != "design"}  # the design is shown above
        settings_html.append(_settings_table("3-D viewer meshes", shown, "viewer"))
    page = _PAGE.format(
        title=html.escape(("swgcad report: " if report else "swgcad design: ") + " vs ".join(names)),
        css=_asset("report.css"),
        data=_json_script(data),
        glb=glb_b64 or "",
        js=_asset("report.js"),
        viewer_js=_asset("viewer.js"),
        settings="\n".join(settings_html),
        viewer_display="" if glb_b64 else "hidden",
    )
    return write_text_atomic(out / "report.html", page)


def _design_of(key: str, side: dict[str, Any]) -> str | None:
    """The design name a side file (optimize/strength/tolerance JSON) is about."""
    if key == "optimize":
        return (side.get("initial") or {}).get("name")
    if key == "strength":
        return (side.get("design") or {}).get("name")
    return (side.get("settings") or {}).get("design")


def _glb_meta(glb: bytes) -> dict[str, Any] | None:
    """The viewer description kept in a GLB's scene ``extras``."""
    import struct

    n = struct.unpack_from("<I", glb, 12)[0]
    doc = json.loads(glb[20 : 20 + n])
    scenes = doc.get("scenes") or [{}]
    return (scenes[doc.get("scene", 0)].get("extras") or {}).get("swgcad_viewer")


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="swgcad">
<title>{title}</title>
<style>{css}</style>
</head><body>
<header><h1>{title}</h1><p class="note">Self-contained: the data, the plots and the 3-D viewer are all in this file.
Hover a plot for values, drag to zoom, double-click to reset, click a legend entry to hide it.
Click a table header to sort.</p></header>
<nav id="toc"></nav>
<main id="main">
<section id="summary" class="hidden"><h2>Summary</h2><div id="summary-table"></div></section>
<section id="assembly" class="{viewer_display}"><h2>Assembly (3-D)</h2>
<div class="viewer-box"><canvas id="viewer" width="960" height="560"></canvas>
<div class="viewer-ui"><button id="play" type="button">pause</button>
<label>WG angle ψ <input id="psi" type="range" min="0" max="360" step="0.5" value="0"></label>
<output id="psi-out">0°</output>
<button id="view-zone" type="button">mesh zone</button><button id="view-all" type="button">whole drive</button>
<span class="note">drag: turn, wheel: zoom</span></div></div></section>
<section id="backlash" class="hidden"><h2>Backlash</h2><div class="chart" id="chart-backlash"></div>
<div class="chart" id="chart-clearance"></div></section>
<section id="conjugate" class="hidden"><h2>Conjugate zones</h2><div id="charts-conjugate"></div></section>
<section id="teeth" class="hidden"><h2>Per-tooth clearance at ψ = 0</h2><div id="tables-teeth"></div></section>
<section id="cad" class="hidden"><h2>CAD parts</h2><div id="cad-table"></div><div id="cad-files"></div></section>
<section id="pareto" class="hidden"><h2>Pareto front</h2><div class="chart" id="chart-pareto"></div></section>
<section id="strength" class="hidden"><h2>Strength</h2><ul id="strength-lines"></ul>
<div class="chart" id="chart-stiffness"></div></section>
<section id="tolerance" class="hidden"><h2>Tolerances (Monte Carlo)</h2><div id="tolerance-summary"></div>
<div class="chart" id="chart-tolerance-hist"></div><div class="chart" id="chart-tolerance-curve"></div></section>
<section id="settings"><h2>Every setting</h2>{settings}</section>
</main>
<script id="swgcad-data" type="application/json">{data}</script>
<script id="swgcad-glb" type="application/octet-stream">{glb}</script>
<script>{js}</script>
<script>{viewer_js}</script>
</body></html>
"""
