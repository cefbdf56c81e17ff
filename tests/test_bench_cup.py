"""Speed targets of the cup issue (run by ``make bench``; not part of ``make test``)."""

import pytest

from swgcad.analysis.sections import compensate, sections
from swgcad.check.cup3d import check_cup_3d
from swgcad.params import preset

pytestmark = pytest.mark.benchmark

PAPER = preset("paper-optimized")


def test_bench_sections_11(benchmark):
    """The cup issue: the analysis of 11 sections (360 WG angles each) ≤ 2 s median, on 2 cores."""
    r = benchmark.pedantic(sections, args=(PAPER,), kwargs={"n_sections": 11, "parallel": True}, rounds=5,
                           warmup_rounds=1)  # fmt: skip
    assert r.any_interference  # the unmodified paper cup
    assert benchmark.stats.stats.median <= 2.0


def test_bench_cup_3d_check_36(benchmark):
    """The cup issue: the 3-D coned check of the modified cup at 36 WG angles ≤ 30 s on 2 cores."""
    mod = compensate(PAPER, n_sections=11, shape="sections")
    r = benchmark.pedantic(check_cup_3d, args=(PAPER,), kwargs={"modification": mod, "n_psi": 36, "parallel": True},
                           rounds=2, warmup_rounds=0)  # fmt: skip
    assert not r.any_interference
    assert benchmark.stats.stats.median <= 30.0
