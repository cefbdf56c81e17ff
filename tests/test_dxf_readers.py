"""outlines.dxf read back by readers other than the one that wrote it.

- ezdxf (the writer's library) for the header, the layers and G1 at every flank joint;
- FreeCAD 0.20's own C++ DXF importer (``Import.readDXF``, run by the system's Python), which
  gives every edge of every layer: the count must be what was written, and the edges sampled
  must lie within the stated tolerance of the design (two-sided, every layer; the conjugate
  points of the CS flanks one-sided);
- LibreCAD 2.2's ``dxf2pdf``: it must draw every entity (one stroked path each in the PDF), the
  check that caught the 324 degree-8 SPLINEs it dropped.

Each outside program is looked for and the test is skipped, naming it, when it is missing
(``.ci/run`` installs them where it may).
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.cad

MODES = ("biarc", "spline", "polyline")
FREECAD_LIBS = ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib", "/usr/local/lib/freecad/lib")
SYSTEM_PYTHON = "/usr/bin/python3"


def _freecad_lib() -> str | None:
    return next((d for d in FREECAD_LIBS if (Path(d) / "FreeCAD.so").exists()), None)


needs_freecad = pytest.mark.skipif(
    _freecad_lib() is None or not Path(SYSTEM_PYTHON).exists(),
    reason="needs FreeCAD (its Python module FreeCAD.so, apt package freecad-python3) and /usr/bin/python3",
)
needs_librecad = pytest.mark.skipif(shutil.which("librecad") is None, reason="needs librecad (apt package librecad)")


@pytest.fixture(scope="module")
def parts():
    from swgcad.cad.parts import build
    from swgcad.params import preset

    return build(preset("paper-optimized"))


@pytest.fixture(scope="module")
def dxfs(parts, tmp_path_factory):
    """The DXF in each mode, with what the writer measured."""
    from swgcad.cad.export import write_dxf

    out = tmp_path_factory.mktemp("dxf")
    files = {}
    for mode in MODES:
        rep: dict = {}
        files[mode] = (write_dxf(parts, out / f"outlines_{mode}.dxf", cs_as=mode, report=rep), rep)
    return files


# ------------------------------------------------------------------ distances, independent of the writer
def _to_polylines(points, runs, queries):
    """Distance of every query point (Q, 2) to a set of polylines (the vertices ``points`` (P, 2),
    ``runs`` the index of the polyline each vertex belongs to): the nearest vertices by a k-d tree,
    then the exact distance to the segments beside them (never across two polylines)."""
    from scipy.spatial import cKDTree

    P = np.asarray(points, float)
    runs = np.asarray(runs)
    _, idx = cKDTree(P).query(queries, k=6)
    best = np.full(len(queries), np.inf)
    for j in range(idx.shape[1]):
        i = idx[:, j]
        for a, b in ((i - 1, i), (i, i + 1)):
            ok = (a >= 0) & (b < len(P))
            a, b = np.clip(a, 0, len(P) - 1), np.clip(b, 0, len(P) - 1)
            ok &= runs[a] == runs[b]
            A, B = P[a], P[b]
            AB = B - A
            L2 = np.maximum(np.einsum("ij,ij->i", AB, AB), 1e-300)
            t = np.clip(np.einsum("ij,ij->i", queries - A, AB) / L2, 0.0, 1.0)
            d = np.hypot(*(A + t[:, None] * AB - queries).T)
            best = np.where(ok, np.minimum(best, d), best)
    return best


def _stack(loops):
    pts = np.concatenate([np.vstack([lp, lp[:1]]) for lp in loops])
    runs = np.concatenate([np.full(len(lp) + 1, k) for k, lp in enumerate(loops)])
    return pts, runs


def _design_layers(parts):
    """Each layer's outlines from the solids' own curves, sampled to a 1e-6 mm chord (closed loops)."""
    from swgcad.cad import occ

    fine = parts.loops(1e-6)
    return {
        "FS": fine["flexspline"],
        "CS": fine["circular_spline"],
        "WG": [occ.sample_curve(parts.cam, 1e-6)[:-1], fine["wave_generator"][1]],
    }


def _check_layers(parts, read_back: dict[str, list[np.ndarray]], tol_mm: float) -> dict[str, float]:
    """Two-sided: every read-back point within ``tol_mm`` of the design's outline of its layer,
    and every design vertex within ``tol_mm`` of the read-back outline.  Returns the worst per
    layer (mm)."""
    worst = {}
    for layer, loops in _design_layers(parts).items():
        runs_back = read_back[layer]
        assert runs_back, f"layer {layer} is empty"
        P, R = _stack(loops)
        Q = np.concatenate(runs_back)
        there = _to_polylines(P, R, Q).max()
        pts = np.concatenate(runs_back)
        rr = np.concatenate([np.full(len(r), k) for k, r in enumerate(runs_back)])
        back = _to_polylines(pts, rr, np.concatenate(loops)).max()
        worst[layer] = max(there, back)
        assert there <= tol_mm, (layer, there)
        assert back <= tol_mm, (layer, back)
    return worst


def _conjugate_points_to(parts, read_back_cs: list[np.ndarray], spaces=(0, 1, 81)) -> float:
    """Largest distance (mm) of the conjugate points (both flanks of the given tooth spaces) to the
    read-back CS outline."""
    from swgcad.geometry.frames import rotate_cw

    z2 = parts.design.gear.z_circ
    right = parts.conjugate.flank * [np.sign(parts.conjugate.flank[:, 0].mean()), 1]
    q = np.concatenate([rotate_cw(f, 2 * math.pi * k / z2) for k in spaces for f in (right, right * [-1, 1])])
    pts = np.concatenate(read_back_cs)
    rr = np.concatenate([np.full(len(r), k) for k, r in enumerate(read_back_cs)])
    return float(_to_polylines(pts, rr, q).max())


# ------------------------------------------------------------------ ezdxf
def _ezdxf_layers(path, chord_mm=2e-5):
    import ezdxf

    doc = ezdxf.readfile(str(path))
    out: dict[str, list] = {}
    for e in doc.modelspace():
        if e.dxftype() == "LINE":
            pts = np.array([(e.dxf.start.x, e.dxf.start.y), (e.dxf.end.x, e.dxf.end.y)])
        elif e.dxftype() == "LWPOLYLINE":
            pts = np.array([(x, y) for x, y in e.vertices()])
        else:
            pts = np.array([(v.x, v.y) for v in e.flattening(chord_mm)])
        if e.dxftype() == "LWPOLYLINE" and e.closed:
            pts = np.vstack([pts, pts[:1]])
        out.setdefault(e.dxf.layer, []).append(pts)
    return doc, out


def test_header_layers_and_entity_types(parts, dxfs):
    """$EXTMIN/$EXTMAX hold every entity; the WG layer has the cam and the shaft bore; in the
    default mode the CS flanks and the cam are ARCs and LINEs only, G1 at every joint."""
    import ezdxf
    from ezdxf import bbox

    path, rep = dxfs["biarc"]
    doc = ezdxf.readfile(str(path))
    msp = doc.modelspace()
    r_out = parts.report["cs_outer_diameter_mm"] / 2
    ext_min, ext_max = doc.header["$EXTMIN"], doc.header["$EXTMAX"]
    assert ext_min[:2] == pytest.approx((-r_out, -r_out)) and ext_max[:2] == pytest.approx((r_out, r_out))
    box = bbox.extents(msp)
    assert box.extmin.x >= ext_min[0] - 1e-9 and box.extmax.y <= ext_max[1] + 1e-9
    assert box.extmin.x == pytest.approx(-r_out, abs=1e-6)
    types = {(e.dxf.layer, e.dxftype()) for e in msp}
    allowed = {(layer, t) for layer in ("FS", "CS", "WG") for t in ("ARC", "LINE", "CIRCLE")}
    assert types <= allowed, types - allowed
    assert {("FS", "ARC"), ("CS", "ARC"), ("WG", "ARC"), ("WG", "CIRCLE")} <= types
    counts = {layer: sum(1 for e in msp if e.dxf.layer == layer) for layer in ("FS", "CS", "WG")}
    assert counts == rep["entities"]
    z2 = parts.design.gear.z_circ
    n_flank = rep["cs_flank_segments"]
    assert counts["CS"] >= 2 * z2 * n_flank
    assert rep["cs_flank_from_conjugate_points_um_max"] <= 0.5
    # G1 at the joints of one flank's arcs, read from the file: tangents of consecutive arcs agree
    arcs = [e for e in msp.query("ARC") if e.dxf.layer == "CS"]
    tang = []
    for e in arcs:
        for ang, end in ((e.dxf.start_angle, e.start_point), (e.dxf.end_angle, e.end_point)):
            a = math.radians(ang)
            tang.append((end.x, end.y, -math.sin(a), math.cos(a)))
    T = np.array(tang)
    from scipy.spatial import cKDTree

    pairs = cKDTree(T[:, :2]).query_pairs(1e-7, output_type="ndarray")
    assert len(pairs) > 2 * z2 * (n_flank - 1)
    cross = np.abs(T[pairs[:, 0], 2] * T[pairs[:, 1], 3] - T[pairs[:, 0], 3] * T[pairs[:, 1], 2])
    flank_joints = cross[cross < 1e-3]  # the lands meet the flanks at corners; the flank's own joints are G1
    assert len(flank_joints) >= 2 * z2 * (n_flank - 1) and flank_joints.max() < 1e-6


@pytest.mark.parametrize("mode", MODES)
def test_ezdxf_read_back_is_the_design_within_the_stated_tolerance(parts, dxfs, mode):
    path, rep = dxfs[mode]
    _, layers = _ezdxf_layers(path)
    # ezdxf's flattening is itself a chord approximation (2e-5 mm)
    tol = (0.5e-3 if mode != "polyline" else 1e-4 + parts.cs_fit_max_dev_mm) + 2e-5
    worst = _check_layers(parts, layers, tol)
    assert _conjugate_points_to(parts, layers["CS"]) <= 0.5e-3 + 2e-5
    assert worst["CS"] <= rep["cs_flank_from_solid_um"] * 1e-3 + 2e-5 + 1e-6


# ------------------------------------------------------------------ FreeCAD
_FREECAD_SCRIPT = r"""
import json, sys
sys.path.append(sys.argv[1])
import FreeCAD, Import
FreeCAD.ParamGet("User parameter:BaseApp/Preferences/Mod/Draft").SetBool("groupLayers", True)
doc = FreeCAD.newDocument("readback")
Import.readDXF(sys.argv[2], "readback")
out = {}
for o in doc.Objects:
    sh = getattr(o, "Shape", None)
    if sh is None or sh.isNull():
        continue
    layer = out.setdefault(o.Label, {"types": {}, "runs": []})
    for e in sh.Edges:
        t = type(e.Curve).__name__
        layer["types"][t] = layer["types"].get(t, 0) + 1
        layer["runs"].append([(v.x, v.y) for v in e.discretize(Deflection=2e-5)])
json.dump(out, open(sys.argv[3], "w"))
"""


def _freecad_read(path: Path, tmp_path: Path) -> dict:
    script = tmp_path / "fc_read.py"
    script.write_text(_FREECAD_SCRIPT)
    res = tmp_path / f"{path.stem}_freecad.json"
    r = subprocess.run([SYSTEM_PYTHON, str(script), _freecad_lib(), str(path), str(res)], capture_output=True,
                       text=True, timeout=600, cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(res.read_text())


@needs_freecad
@pytest.mark.slow
@pytest.mark.parametrize("mode", MODES)
def test_freecad_reads_every_entity_and_the_outline_matches(parts, dxfs, mode, tmp_path):
    path, rep = dxfs[mode]
    fc = _freecad_read(Path(path), tmp_path)
    assert set(fc) == {"FS", "CS", "WG"}, set(fc)
    if mode != "polyline":  # one edge per entity (a polyline is an edge per vertex pair)
        assert {k: sum(v["types"].values()) for k, v in fc.items()} == rep["entities"]
    if mode == "biarc":
        assert set(fc["CS"]["types"]) <= {"Circle", "Line", "LineSegment"}, fc["CS"]["types"]
    layers = {k: [np.asarray(r, float) for r in v["runs"]] for k, v in fc.items()}
    tol = (0.5e-3 if mode != "polyline" else 1e-4 + parts.cs_fit_max_dev_mm) + 2e-5
    _check_layers(parts, layers, tol)
    assert _conjugate_points_to(parts, layers["CS"]) <= 0.5e-3 + 2e-5


# ------------------------------------------------------------------ LibreCAD
def _pdf_strokes(pdf: Path) -> list[np.ndarray]:
    """The stroked paths of a PDF's content streams as polylines in its drawing units (``m``/``l``
    points, and each Bézier ``c`` sampled 32 times); a path that is not stroked (a clip) is left
    out."""
    paths: list[np.ndarray] = []
    for raw in re.findall(rb"stream\r?\n(.*?)\r?\nendstream", pdf.read_bytes(), re.S):
        try:
            text = zlib.decompress(raw).decode("latin1")
        except zlib.error:
            continue
        cur: list[tuple[float, float]] = []
        for line in text.splitlines():
            tok = line.split()
            if not tok:
                continue
            op = tok[-1]
            if op == "m" and len(tok) == 3:
                cur = [(float(tok[0]), float(tok[1]))]
            elif op == "l" and len(tok) == 3:
                cur.append((float(tok[0]), float(tok[1])))
            elif op == "c" and len(tok) == 7 and cur:
                p0 = np.array(cur[-1])
                p1, p2, p3 = (np.array([float(tok[i]), float(tok[i + 1])]) for i in (0, 2, 4))
                for t in np.arange(1, 33) / 32.0:
                    q = (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t * t * p2 + t**3 * p3
                    cur.append((float(q[0]), float(q[1])))
            elif op in ("S", "s") and len(cur) > 1:
                paths.append(np.array(cur))
                cur = []
            elif op in ("n", "f", "f*", "B", "b"):
                cur = []
    return paths


def librecad_pdf(dxf: Path, tmp_path: Path) -> list[np.ndarray]:
    """LibreCAD's dxf2pdf of a copy of ``dxf`` in ``tmp_path`` (it writes beside its input),
    headless; the stroked paths of the PDF."""
    src = tmp_path / dxf.name
    shutil.copyfile(dxf, src)
    pdf = src.with_suffix(".pdf")
    runtime = tmp_path / "xdg"
    runtime.mkdir(mode=0o700, exist_ok=True)
    env = {**os.environ, "QT_QPA_PLATFORM": "offscreen", "XDG_RUNTIME_DIR": str(runtime)}
    r = subprocess.run(["librecad", "dxf2pdf", "-a", "-o", pdf.name, src.name], capture_output=True, text=True,
                       timeout=600, env=env, cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0 and pdf.exists(), r.stdout[-1000:] + r.stderr[-1000:]
    return _pdf_strokes(pdf)


def _entity_midpoints(path: Path) -> tuple[list[tuple[str, str]], np.ndarray]:
    """(layer, type) and a point half-way along every ARC, LINE, SPLINE and LWPOLYLINE in the file
    (read with ezdxf: what was written), mm."""
    import ezdxf

    names, pts = [], []
    for e in ezdxf.readfile(str(path)).modelspace():
        t = e.dxftype()
        if t == "LINE":
            q = 0.5 * (e.dxf.start + e.dxf.end)
        elif t == "ARC":
            a = math.radians(e.dxf.start_angle + 0.5 * ((e.dxf.end_angle - e.dxf.start_angle) % 360.0))
            q = e.dxf.center + ezdxf.math.Vec3(math.cos(a), math.sin(a)) * e.dxf.radius
        elif t == "SPLINE":
            q = e.construction_tool().point(0.5 * e.construction_tool().max_t)
        elif t == "LWPOLYLINE":
            v = np.array([(x, y) for x, y in e.vertices()])
            q = ezdxf.math.Vec3(*(0.5 * (v[len(v) // 2 - 1] + v[len(v) // 2])))
        else:  # a CIRCLE: its point at 0°
            q = e.dxf.center + ezdxf.math.Vec3(e.dxf.radius, 0.0)
        names.append((e.dxf.layer, t))
        pts.append((q.x, q.y))
    return names, np.asarray(pts)


@needs_librecad
@pytest.mark.slow
@pytest.mark.parametrize("mode", MODES)
def test_librecad_draws_every_entity(parts, dxfs, mode, tmp_path):
    """Every entity's middle lies on a line LibreCAD drew (within two of its PDF units, ~10 µm):
    an entity it drops leaves its middle bare (its neighbours end at its ends, not its middle)."""
    path, _ = dxfs[mode]
    strokes = librecad_pdf(Path(path), tmp_path)
    # the page maps the drawing by x' = c_x + k·x, y' = c_y − k·y: read c and k off the CS outer circle
    ext = [np.ptp(s, axis=0).max() for s in strokes]
    big = strokes[int(np.argmax(ext))]
    lo, hi = big.min(axis=0), big.max(axis=0)
    k = float((hi - lo).mean()) / parts.report["cs_outer_diameter_mm"]
    c = 0.5 * (lo + hi)
    names, mids = _entity_midpoints(Path(path))
    dev = np.stack([c[0] + k * mids[:, 0], c[1] - k * mids[:, 1]], axis=1)
    pts = np.concatenate(strokes)
    runs = np.concatenate([np.full(len(s), i) for i, s in enumerate(strokes)])
    d = _to_polylines(pts, runs, dev)
    missing = sorted({names[i] for i in np.flatnonzero(d > 2.0)})
    assert not missing, (int((d > 2.0).sum()), missing, f"{k:.1f} PDF units per mm", float(d.max() / k))
