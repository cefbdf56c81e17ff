"""The package as a user gets it: the wheel built from this tree, installed into a fresh venv
outside it, runs ``swgcad design`` and both templates from a directory outside the tree.

The venv has no system site-packages and swgcad only from the wheel; its dependencies are made
visible by one ``.pth`` line naming this environment's site-packages directory (a plain path: the
``.pth`` files there, among them the editable install's finder, are not run), so the test takes
seconds, not a download.  The test checks that ``swgcad`` and every subpackage are imported from
the fresh venv.  Before issue 17 the wheel shipped no ``swgcad/cad/`` and this failed with
``ModuleNotFoundError: swgcad.cad``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

pytestmark = [pytest.mark.slow, pytest.mark.cad]

ROOT = Path(__file__).resolve().parents[1]
SMALL = {"module_mm": 0.5, "z_flex": 60, "z_circ": 62, "face_width_mm": 4.0}


def _run(cmd, cwd, env=None, timeout=600):
    r = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"{cmd}: {r.stdout[-1500:]}\n{r.stderr[-2500:]}"
    return r


def _subpackages(root: Path) -> set[str]:
    return {str(p.parent.relative_to(root)).replace(os.sep, ".") for p in (root / "swgcad").rglob("__init__.py")}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv python, venv bin, a work directory outside the tree) with the wheel installed."""
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"  # a copy: setuptools builds in the source tree (build/, *.egg-info), never in the repo
    skip = shutil.ignore_patterns(".*", "out", "build", "dist", "*.egg-info", "__pycache__", "tests", "docs")
    shutil.copytree(ROOT, src, ignore=skip)
    dist = base / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "--wheel-dir", dist, src], cwd=base,
         timeout=900)  # fmt: skip
    (wheel,) = dist.glob("swgcad-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    in_wheel = {n.rsplit("/", 1)[0].replace("/", ".") for n in names if n.endswith("/__init__.py")}
    assert in_wheel == _subpackages(ROOT), _subpackages(ROOT) ^ in_wheel
    assert "swgcad/py.typed" in names
    venv = base / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", venv], cwd=base)
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", py, "install", "--no-deps", "--quiet", wheel], cwd=base)
    site = Path(_run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], cwd=base).stdout.strip())
    (site / "zz_swgcad_test_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    work = base / "work"
    work.mkdir()
    return py, venv / "bin", work


def test_the_wheel_is_what_runs(installed):
    py, _, work = installed
    code = ("import importlib, pkgutil, swgcad, swgcad.cad, swgcad.io.design_files;"
            "print(swgcad.__file__);"
            "print(*[importlib.import_module(m.name).__file__ for m in pkgutil.walk_packages(swgcad.__path__, 'swgcad.')"
            " if m.ispkg], sep='\\n')")  # fmt: skip
    files = _run([py, "-c", code], cwd=work).stdout.split()
    venv = py.parent.parent
    assert len(files) >= len(_subpackages(ROOT)), files
    outside = [f for f in files if not Path(f).resolve().is_relative_to(venv.resolve())]
    assert not outside, outside


def test_swgcad_design_from_the_wheel(installed):
    _, bin_, work = installed
    out = work / "drive"
    _run([bin_ / "swgcad", "design", "--preset", "paper-initial", "--formats", "step,dxf", "--out", out], cwd=work)
    for f in ("flexspline.step", "circular_spline.step", "wave_generator.step", "assembly.step", "outlines.dxf"):
        assert (out / f).stat().st_size > 1000, f


@pytest.mark.parametrize("template", ["strain_wave_gear_cq.py", "strain_wave_gear_bd.py"])
def test_templates_from_the_wheel(installed, template):
    py, _, work = installed
    text = (ROOT / "templates" / template).read_text()
    for k, v in SMALL.items():  # the parameters are literals at the top
        text = text.replace(f"\n{k} = ", f"\n{k} = {v!r}  # was ", 1)
    script = work / template  # run from outside the tree: only the wheel's swgcad can be imported
    script.write_text(text)
    _run([py, script], cwd=work)
    if template.endswith("_bd.py"):
        assert sorted(p.name for p in (work / "out" / "template-bd").glob("*.step")) == [
            "circular_spline.step", "flexspline.step", "wave_generator.step"]  # fmt: skip
