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


def test_the_commands_load_cadquery_only_where_a_script_view_needs_it(tmp_path):
    """Issue 12: ``swgcad design`` drives OCP directly and never loads cadquery (its vtk import alone
    is a second); the analysis commands load no kernel at all.  The library stays silent: the
    STEP writer's console chatter is switched off."""
    code = (
        "import sys, runpy\n"
        "sys.argv = ['swgcad'] + sys.argv[1:]\n"
        "try:\n    runpy.run_module('swgcad', run_name='__main__')\n"
        "except SystemExit as e:\n    code = e.code\n"
        "print('MODULES', sorted({m.split('.')[0] for m in sys.modules} & {'cadquery', 'build123d', 'OCP', 'vtk', 'vtkmodules'}))\n"
    )
    small = ["--preset", "paper-optimized"]
    out = subprocess.run([sys.executable, "-c", code, "design", *small, "--formats", "step,stl", "--out", str(tmp_path / "d")],
                         capture_output=True, text=True, check=True)  # fmt: skip
    assert out.stdout.strip().splitlines()[-1] == "MODULES ['OCP']", out.stdout[-500:]
    assert "Step File Name" not in out.stdout and "WorkSession" not in out.stdout  # OCC kept quiet
    out = subprocess.run([sys.executable, "-c", code, "profile", *small, "--out", str(tmp_path / "p")],
                         capture_output=True, text=True, check=True)  # fmt: skip
    assert out.stdout.strip().splitlines()[-1] == "MODULES []", out.stdout[-500:]
