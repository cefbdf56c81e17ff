"""Speed targets (run by ``make bench``; not part of ``make test``)."""

import math

import pytest

from swgcad.meshing.conjugate import solve
from swgcad.params import preset

pytestmark = pytest.mark.benchmark


@pytest.mark.parametrize("name", ["paper-initial", "paper-optimized"])
def test_bench_conjugate_solve(benchmark, name):
    """Issue 3: full conjugate solve, ≥ 1000 profile points, ≤ 20 ms median on one core."""
    d = preset(name)
    cs = benchmark(solve, d)
    assert cs.settings["n_profile"] >= 1000
    assert benchmark.stats.stats.median <= 0.020


def test_bench_conjugate_solve_elliptical(benchmark):
    d = preset("paper-initial").with_(**{"wave_generator.shape": "elliptical"})
    benchmark(solve, d)


@pytest.mark.parametrize("name", ["paper-initial", "paper-optimized"])
def test_bench_backlash_360(benchmark, name):
    """Issue 4: backlash distribution over 360 WG angles for one design ≤ 100 ms (CS given)."""
    from swgcad.analysis.backlash import backlash
    from swgcad.meshing.cs import cs_curve

    d = preset(name)
    cs = cs_curve(d)
    b = benchmark(backlash, d, cs=cs, n_psi=360)
    assert len(b.psi) == 360
    assert benchmark.stats.stats.median <= 0.100


def test_bench_backlash_360_with_cs(benchmark):
    """The same including the conjugate solve of the CS it is measured against."""
    from swgcad.analysis.backlash import backlash

    benchmark(backlash, preset("paper-initial"), n_psi=360)


def test_bench_objective_evaluation(benchmark):
    """Issue 5: one objective evaluation well under 20 ms (paper case, envelope / g2)."""
    from swgcad.optimize.search import DesignSpace, Objective

    sp = DesignSpace(preset("paper-initial"))
    ob = Objective(sp)
    x = sp.x0()
    e = benchmark(ob.evaluate, x)
    assert e.feasible
    assert benchmark.stats.stats.median <= 0.015


def test_bench_paper_optimization_two_workers(benchmark):
    """Issue 5: the paper-case optimization, default budget, two workers, ≤ 60 s wall."""
    from swgcad.optimize.search import DesignSpace, Objective, optimize

    ob = Objective(DesignSpace(preset("paper-initial")))
    res = benchmark.pedantic(optimize, args=(ob,), kwargs={"seed": 0, "workers": 2}, rounds=1, iterations=1)
    benchmark.extra_info["evaluations"] = res.n_evaluations
    benchmark.extra_info["evaluations_per_s"] = res.evaluations_per_s
    assert res.elapsed_s <= 60


@pytest.fixture(scope="module")
def _kernel_loaded():
    import cadquery  # noqa: F401  - importing the kernel is not part of building

    return True


def test_bench_cad_build_fs_cs(benchmark, _kernel_loaded):
    """Issue 6: FS + CS solids of the paper case (160/162 teeth) ≤ 5 s (kernel already loaded)."""
    import resource

    from swgcad.cad.parts import build

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    parts = benchmark.pedantic(build, args=(preset("paper-optimized"),), rounds=2, iterations=1)
    benchmark.extra_info["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    benchmark.extra_info["rss_growth_mb"] = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert parts.report["build_fs_s"] + parts.report["build_cs_s"] <= 5.0


@pytest.fixture(scope="module")
def _parts(_kernel_loaded):
    from swgcad.cad.parts import build

    return build(preset("paper-optimized"))


def test_bench_step_fs_cs(benchmark, _parts, tmp_path):
    """Issue 6: STEP of FS and CS ≤ 3 s."""
    from swgcad.cad.export import write_step

    def run():
        write_step(_parts.fs, tmp_path / "fs.step")
        write_step(_parts.cs, tmp_path / "cs.step")

    benchmark.pedantic(run, rounds=2, iterations=1)
    assert benchmark.stats.stats.median <= 3.0


def test_bench_stl_fs_cs_1um(benchmark, _parts, tmp_path):
    """Issue 6: STL of FS and CS at a 1 µm chord tolerance ≤ 5 s."""
    from swgcad.cad.export import write_part_stl

    def run():
        write_part_stl(_parts, "flexspline", tmp_path / "fs.stl", 1e-3)
        write_part_stl(_parts, "circular_spline", tmp_path / "cs.stl", 1e-3)

    benchmark.pedantic(run, rounds=3, iterations=1)
    assert benchmark.stats.stats.median <= 5.0


def test_bench_check_360_2d(benchmark):
    """Issue 7: 360 WG angles of 2-D boolean checks for the paper case ≤ 3 s."""
    from swgcad.check.design import check_design
    from swgcad.meshing.cs import cs_curve

    d = preset("paper-initial")
    cs = cs_curve(d)
    r = benchmark.pedantic(check_design, args=(d,), kwargs={"n_psi": 360, "cs": cs}, rounds=3, iterations=1)
    assert not r.interferes
    assert benchmark.stats.stats.median <= 3.0


def test_bench_check_36_3d(benchmark):
    """Issue 7: 36 WG angles of 3-D boolean checks for the paper case ≤ 30 s."""
    from swgcad.check.design import check_design_3d
    from swgcad.meshing.cs import cs_curve

    d = preset("paper-initial")
    cs = cs_curve(d)
    r = benchmark.pedantic(check_design_3d, args=(d,), kwargs={"n_psi": 36, "cs": cs}, rounds=1, iterations=1)
    assert not r.interferes
    assert benchmark.stats.stats.median <= 30.0


# --------------------------------------------------------------------------- issue 12: the whole command
def _design_process(out, formats):
    """One whole ``swgcad design`` process (interpreter start and imports included); returns its
    peak RSS in MiB (ru_maxrss of the children, Linux kB)."""
    import resource
    import shutil
    import subprocess
    import sys

    shutil.rmtree(out, ignore_errors=True)
    cmd = [
        sys.executable,
        "-m",
        "swgcad",
        "design",
        "--preset",
        "paper-optimized",
        "--formats",
        formats,
        "--out",
        str(out),
    ]
    subprocess.run(cmd, check=True, capture_output=True)
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024


@pytest.mark.parametrize(("formats", "target_s"), [("step,stl,dxf,svg", 6.0), ("step,stl", 4.0)])
def test_bench_design_command(benchmark, tmp_path, formats, target_s):
    """Issue 12: ``swgcad design --preset paper-optimized --formats …``, the whole process, at most
    what py_gearworks takes for one ring (all formats ≤ 6 s, step,stl ≤ 4 s on the 2-core machine)."""
    rss = benchmark.pedantic(_design_process, args=(tmp_path / "out", formats), rounds=3, iterations=1)
    benchmark.extra_info["peak_rss_mib"] = round(rss, 1)
    assert benchmark.stats.stats.median <= target_s


def _at_size(z1: int):
    """The paper-optimized drive scaled to z1 teeth at the same pitch diameter (m·z1 constant)."""
    d = preset("paper-optimized")
    return d.with_(**{"gear.z_flex": z1, "gear.z_circ": z1 + 2, "gear.module_mm": d.m * d.gear.z_flex / z1})


_GROWTH: dict[int, float] = {}


@pytest.mark.parametrize("z1", [160, 640])
def test_bench_build_growth(benchmark, _kernel_loaded, z1):
    """Issue 12: ``build`` at constant pitch diameter grows no faster than z^1.2 from z = 160 to
    640: the 640 median may be at most 4^1.2 = 5.28 × the 160 median (run in this order)."""
    from swgcad.cad.parts import build

    d = _at_size(z1)
    parts = benchmark.pedantic(build, args=(d,), rounds=2 if z1 > 200 else 3, iterations=1)
    assert parts.design.gear.z_flex == z1
    _GROWTH[z1] = benchmark.stats.stats.median
    if z1 == 640 and 160 in _GROWTH:
        ratio = _GROWTH[640] / _GROWTH[160]
        benchmark.extra_info["growth_exponent"] = round(math.log(ratio) / math.log(4.0), 3)
        assert ratio <= 4.0**1.2
