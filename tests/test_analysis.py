import math

import pytest

from swgcad.analysis.summary import effective_height, tooth_figures
from swgcad.meshing.conjugate import solve
from swgcad.params import preset


@pytest.mark.parametrize(("name", "h_e"), [("paper-initial", 0.455), ("paper-optimized", 0.433)])
def test_effective_height_matches_the_seed(name, h_e):
    d = preset(name)
    assert round(effective_height(d), 3) == h_e
    # closed form of SPEC §6
    g = d.gear
    assert effective_height(d) == pytest.approx(
        d.h_a + d.h_a + d.u0 - g.module_mm * (g.z_circ - g.z_flex) / 2, abs=1e-12
    )


def test_tooth_figures_paper_initial():
    d = preset("paper-initial")
    cs = solve(d)
    f = tooth_figures(d, cs)
    assert f.fs_top_land_mm == pytest.approx(2 * 0.17924, abs=1e-5)
    assert f.radial_clearance_mm == pytest.approx(d.tooth.clearance * d.m, abs=1e-12)  # c*·m when u0 = m(z2−z1)/2
    # the CS tooth is thinnest at its tip and thicker at the pitch circle; all less than a pitch
    pitch_arc = 2 * math.pi * d.gear.r2 / d.gear.z_circ
    assert 0 < f.cs_top_land_mm < f.cs_thickness_pitch_mm < pitch_arc
