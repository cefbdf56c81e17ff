import numpy as np
import pytest

from swgcad.analysis.backlash import backlash
from swgcad.check.design import AREA_TOL_MM2, check_design
from swgcad.cli import main
from swgcad.meshing.kinematics import kinematics
from swgcad.params import preset


def _dca(name="paper-initial"):
    d = preset(name)
    return d.with_(**{"analysis.cs_definition": "dca", "analysis.cs_tooth": d.tooth})


@pytest.mark.parametrize("name", ["paper-initial", "paper-optimized"])
def test_paper_presets_do_not_interfere(name):
    r = check_design(preset(name), n_psi=90)
    assert not r.interferes
    assert r.overlap_area_mm2.max() <= AREA_TOL_MM2


def test_interfering_design_is_caught_at_the_teeth_the_analysis_names():
    d = _dca()
    r = check_design(d, n_psi=36)
    assert r.interferes and r.overlap_volume_mm3.max() > 0.01
    b = backlash(d, n_psi=36)
    kin = kinematics(d)
    for w in (0, 7, 20):
        rows = b.per_tooth(kin, float(r.psi[w]))
        worst = {row["tooth"]: min(row["j_right_um"], row["j_left_um"]) for row in rows}
        flagged = set(r.teeth[w])
        deep = {k for k, j in worst.items() if j < -0.5}  # analysis: more than 0.5 µm into the CS
        clear = {k for k, j in worst.items() if j > 0.1}
        assert deep <= flagged, deep - flagged
        assert not (clear & flagged), clear & flagged
        assert r.min_clearance_mm[w] * 1e3 == pytest.approx(min(worst.values()), abs=0.02)


def test_skipping_teeth_outside_the_engagement_window_loses_nothing():
    """The bound: a tooth whose tip stays below the CS tip circle never overlaps the CS."""
    for d in (_dca(), preset("paper-initial").with_(**{"wave_generator.deflection_coeff": 1.2})):
        full = check_design(d, n_psi=12, window_only=False)
        fast = check_design(d, n_psi=12)
        assert fast.teeth == full.teeth
        np.testing.assert_allclose(fast.overlap_area_mm2, full.overlap_area_mm2, atol=1e-15)
        assert full.n_checked > fast.n_checked


def test_cli_check_exit_codes(tmp_path, capsys):
    assert main(["check", "--preset", "paper-initial", "--n-psi", "36", "--out", str(tmp_path / "a")]) == 0
    assert "no interference" in capsys.readouterr().out
    p = tmp_path / "dca.toml"
    p.write_text('name = "dca"\n[analysis]\ncs_definition = "dca"\n')
    assert main(["check", "--params", str(p), "--n-psi", "36", "--out", str(tmp_path / "b")]) == 3
    assert "INTERFERENCE" in capsys.readouterr().out
    for f in ("check_report.md", "check_report.json", "check.png", "check_worst.png"):
        assert (tmp_path / "b" / f).stat().st_size > 300
    assert main(["check", "--preset", "paper-initial", "--n-psi", "2", "--out", str(tmp_path / "c")]) == 2
    assert main(["check", "--params", str(tmp_path / "missing.toml")]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "readable" in err


@pytest.mark.slow
def test_3d_booleans_agree_with_the_2d_check():
    from swgcad.check.design import check_design_3d

    for d, interferes in ((preset("paper-initial"), False), (_dca(), True)):
        r3 = check_design_3d(d, n_psi=4)
        r2 = check_design(d, n_psi=4)
        assert r3.interferes is interferes and r2.interferes is interferes
        if interferes:
            # every tooth the 3-D check flags is flagged in 2-D (whose tolerance is finer)

            for w in range(4):
                assert set(r3.teeth[w]) <= set(r2.teeth[w])
            # 1.4 % apart here: the 3-D tooth is sampled at 60 points per flank segment, the 2-D at 200
            np.testing.assert_allclose(r3.overlap_volume_mm3, r2.overlap_volume_mm3, rtol=0.03)


def test_coning_slices_of_a_cup():
    """A cup's deflection changes along the face width; the envelope CS is exact only at the
    deflection it was made for, so slices 3 % either side of it run into it (measured), the
    nominal slice is clear."""
    from swgcad.check.design import check_coning

    res = check_coning(preset("paper-initial"), slices=(0.97, 1.0, 1.03), n_psi=36)
    assert not res[1.0].interferes
    assert res[1.03].interferes and res[0.97].interferes
    assert res[1.03].min_clearance_mm.min() < -1e-4 and res[0.97].min_clearance_mm.min() < -1e-4


def test_boolean_depth_agrees_with_the_analysis_clearance():
    """Where the analysis says the clearance is c < 0, the booleans alone (Clipper offsets of the
    CS until the tooth no longer meets it) find a depth −c, within the 0.1 µm bound."""
    from swgcad.check.design import cs_patch, overlap_depth, tooth_polygon
    from swgcad.meshing.cs import cs_curve

    d = _dca()
    cs = cs_curve(d)
    k = kinematics(d)
    b = backlash(d, cs=cs)
    poly, patch = tooth_polygon(d), cs_patch(cs)
    for i in (int(np.argmin(b.j_right)), 150, 250, 400, 600):
        c = min(b.j_right[i], b.j_left[i])
        depth = overlap_depth(k.transform(np.array(b.phi1[i]), poly), patch)
        assert depth == pytest.approx(max(-c, 0.0), abs=1e-4), (i, c, depth)
