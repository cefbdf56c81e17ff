import subprocess
import sys


def test_import_is_light():
    code = (
        "import sys, swgcad; heavy = [m for m in sys.modules if m.split('.')[0] in "
        "('cadquery', 'build123d', 'OCP', 'matplotlib', 'trimesh', 'manifold3d', 'vtk')]; print(heavy)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_library_is_silent():
    code = "import swgcad; d = swgcad.preset('paper-initial'); cs = swgcad.circular_spline(d)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout == "" and out.stderr == ""


def test_kernel_only_in_cad_package():
    """Imports go one way: no module outside swgcad/cad imports a CAD kernel."""
    import pathlib
    import re

    root = pathlib.Path(__file__).resolve().parents[1] / "swgcad"
    pat = re.compile(r"^\s*(from|import)\s+(cadquery|build123d|OCP)\b", re.M)
    offenders = [
        str(p) for p in root.rglob("*.py") if "cad" not in p.relative_to(root).parts[:1] and pat.search(p.read_text())
    ]
    assert offenders == []
