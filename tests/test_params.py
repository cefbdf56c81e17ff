import json
import math

import pytest

from swgcad import ParameterError
from swgcad.params import (
    AnalysisSettings,
    Design,
    Gear,
    Tooth,
    WaveGenerator,
    design_from_dict,
    load_design,
    preset,
    save_design,
)


@pytest.mark.parametrize(
    ("factory", "field", "value"),
    [
        (Gear, "module_mm", -0.35),
        (Gear, "module_mm", 0.0),
        (Gear, "module_mm", math.nan),
        (Gear, "module_mm", "0.35"),
        (Gear, "z_flex", 160.5),
        (Gear, "z_flex", True),
        (Gear, "face_width_mm", math.inf),
        (Tooth, "addendum", -0.1),
        (Tooth, "profile_angle_deg", 45.0),
        (Tooth, "pitch_thickness", 0.0),
        (Tooth, "line_position", 1.5),
        (WaveGenerator, "deflection_coeff", 0.0),
        (WaveGenerator, "shape", "triangular"),
        (AnalysisSettings, "mapping", "linear"),
        (AnalysisSettings, "cs", "involute"),
        (AnalysisSettings, "n_profile", 3),
    ],
)
def test_bad_field_names_field_value_and_range(factory, field, value):
    with pytest.raises(ParameterError) as err:
        factory(**{field: value})
    msg = str(err.value)
    assert field in msg and repr(value) in msg
    assert err.value.field.endswith(field)
    assert err.value.allowed  # says what is allowed


@pytest.mark.parametrize("z2", [160, 159, 161, 163])
def test_tooth_difference_must_be_even_and_positive(z2):
    with pytest.raises(ParameterError, match="z_circ - z_flex must be even and > 0"):
        Gear(z_flex=160, z_circ=z2)


def test_integral_float_tooth_count_is_accepted_as_int():
    g = Gear(z_flex=160.0, z_circ=162)
    assert g.z_flex == 160 and isinstance(g.z_flex, int)


def test_keyword_only_and_frozen():
    with pytest.raises(TypeError):
        Gear(0.35)  # type: ignore[misc]
    g = Gear()
    with pytest.raises(AttributeError):
        g.module_mm = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"tooth.rho_convex": 0.5}, "tooth.rho_convex"),  # convex arc cannot reach the tip
        ({"tooth.pitch_thickness": 0.3}, "tooth.rho_convex"),  # no top land
        ({"tooth.rho_concave": 0.6}, "tooth.rho_concave"),
        ({"tooth.pitch_thickness": 2.8}, "tooth.rho_concave"),  # root arc crosses the space axis
        ({"tooth.line_height": 1.0, "tooth.line_position": 1.0}, "tooth.addendum"),  # tip below the line
        ({"tooth.line_height": 1.0, "tooth.line_position": 0.0}, "tooth.clearance"),  # root above the line
    ],
)
def test_geometrically_impossible_profile_is_rejected(changes, field):
    with pytest.raises(ParameterError) as err:
        preset("paper-initial").with_(**changes)
    assert err.value.field == field, str(err.value)


def test_presets_are_the_seed_table():
    opt = preset("paper-optimized")
    assert (opt.tooth.addendum, opt.wave_generator.deflection_coeff) == (0.619, 0.9987)
    assert (opt.tooth.rho_convex, opt.tooth.rho_concave, opt.tooth.line_height) == (1.4562, 1.786, 0.1404)
    assert opt.tooth.profile_angle_deg == 10.999
    ini = preset("paper-initial")
    assert ini.gear == Gear(module_mm=0.35, z_flex=160, z_circ=162, face_width_mm=10.0, rim_coeff=2.0)
    with pytest.raises(ParameterError, match="one of"):
        preset("paper")


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_round_trip_is_exact(tmp_path, suffix):
    d = preset("paper-optimized").with_(
        name="rt",
        **{"tooth.pitch_thickness": math.pi / 2 + 1e-13, "analysis.cs": "dca", "analysis.design_mapping": "classical"},
    )
    d = d.with_(analysis=AnalysisSettings(cs="dca", cs_tooth=Tooth(addendum=0.6 + 1e-15), flank_allowance_um=0.3))
    p = save_design(d, tmp_path / f"d{suffix}")
    back = load_design(p)
    assert back == d
    assert back.tooth.pitch_thickness == d.tooth.pitch_thickness  # bitwise


def test_unknown_keys_are_errors(tmp_path):
    data = preset("paper-initial").to_dict()
    data["tooth"]["addendumm"] = 0.6
    with pytest.raises(ParameterError, match="tooth.addendumm"):
        design_from_dict(data)
    data = preset("paper-initial").to_dict()
    data["gearbox"] = {}
    with pytest.raises(ParameterError, match="gearbox"):
        design_from_dict(data)
    p = tmp_path / "x.json"
    p.write_text(json.dumps({"gear": {"module_mm": 0.35, "teeth": 100}}))
    with pytest.raises(ParameterError, match="gear.teeth"):
        load_design(p)


def test_unreadable_or_malformed_files(tmp_path):
    with pytest.raises(ParameterError, match="readable"):
        load_design(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[gear\nmodule_mm = ")
    with pytest.raises(ParameterError, match="valid TOML"):
        load_design(bad)
    with pytest.raises(ParameterError, match=r"\.toml or \.json"):
        load_design(tmp_path / "d.yaml")


def test_derived_radii_paper_case():
    d = preset("paper-initial")
    assert d.gear.r1 == pytest.approx(28.0) and d.gear.r2 == pytest.approx(28.35)
    assert d.y_p == pytest.approx(0.665) and d.r_m == pytest.approx(27.335)


def test_design_name_must_be_a_file_name():
    with pytest.raises(ParameterError, match="name"):
        Design(name="a/b")
