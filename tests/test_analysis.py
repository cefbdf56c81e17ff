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


def test_results_are_read_only():
    """Arrays and settings of every result are frozen: writing raises (issue 12 item 3)."""
    import numpy as np

    from swgcad.analysis.backlash import backlash
    from swgcad.analysis.summary import trajectory
    from swgcad.check.design import check_design
    from swgcad.meshing.cs import cs_curve
    from swgcad.meshing.kinematics import kinematics

    d = preset("paper-initial")
    cs = solve(d)
    curve = cs_curve(d)
    b = backlash(d, cs=curve, n_psi=8, n_grid=41)
    tr = trajectory(d, curve, n=41)
    chk = check_design(d, n_psi=2, cs=curve)
    ang = kinematics(d).angles(np.linspace(-1, 1, 5))
    arrays = [
        cs.points,
        cs.flank,
        cs.valid,
        curve.theta,
        curve.radius,
        curve.flank,
        b.phi1,
        b.j_right,
        b.psi,
        b.J_right,
        tr.phi1,
        tr.tip,
        tr.clearance,
        chk.psi,
        chk.overlap_area_mm2,
        chk.min_clearance_mm,
        ang.beta,
    ]
    for a in arrays:
        assert not a.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            a[..., 0] = 0.0
    for s in (cs.settings, curve.settings, b.settings, chk.settings):
        with pytest.raises(TypeError, match="read-only"):
            s["x"] = 1
        with pytest.raises(TypeError, match="read-only"):
            s.update(x=1)
    # a read-only view: the caller's own array stays writable
    phi1 = np.linspace(-1, 1, 5)
    kinematics(d).angles(phi1)
    phi1[0] = 0.0
    assert isinstance(chk.teeth, tuple) and all(isinstance(t, tuple) for t in chk.teeth)
    # settings stay a dict for JSON and for building a new one
    assert {**b.settings, "x": 1}["x"] == 1 and isinstance(b.settings, dict)


def test_worst_angle_is_a_dataclass():
    from swgcad.check.design import WorstAngle, check_design

    r = check_design(preset("paper-initial"), n_psi=4)
    w = r.worst()
    assert isinstance(w, WorstAngle)
    assert set(w.as_dict()) == {"psi_deg", "overlap_area_mm2", "overlap_volume_mm3", "teeth", "min_clearance_um",
                                "depth_um"}  # fmt: skip
    assert w.depth_um == max(0.0, -w.min_clearance_um)
