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
        (AnalysisSettings, "cs_definition", "involute"),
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


# The seed's §2.2 table as printed (symbol, initial, optimized) and what each symbol is in a Design.
SEED_TABLE = """
h_a* 0.6500 0.6190
w* 1.0000 0.9987
rho_a* 1.4000 1.4562
rho_f* 1.8000 1.7860
h_t* 0.1400 0.1404
delta 11.000 10.999
"""
SEED_SYMBOLS = {"h_a*": "tooth.addendum", "w*": "wave_generator.deflection_coeff", "rho_a*": "tooth.rho_convex",
                "rho_f*": "tooth.rho_concave", "h_t*": "tooth.line_height", "delta": "tooth.profile_angle_deg"}  # fmt: skip


def _get(design, dotted):
    sec, name = dotted.split(".")
    return getattr(getattr(design, sec), name)


def _fields(design):
    """Every input of a design as {"section.field": value} (the name aside)."""
    return {f"{sec}.{k}": v for sec in ("gear", "tooth", "wave_generator", "analysis")
            for k, v in vars(getattr(design, sec)).items()}  # fmt: skip


def test_presets_carry_the_seed_table_to_its_printed_digits():
    for line in SEED_TABLE.strip().splitlines():
        sym, *cols = line.split()
        for name, text in zip(("paper-initial", "paper-optimized"), cols):
            half_digit = 0.5 * 10.0 ** -len(text.split(".")[1])
            assert abs(_get(preset(name), SEED_SYMBOLS[sym]) - float(text)) <= half_digit, (name, sym)
    with pytest.raises(ParameterError, match="one of"):
        preset("paper")


def test_optimization_changed_only_the_seed_design_variables():
    """The optimized design is the initial one with the six §2.1 variables moved (all six moved);
    gear, WG shape, analysis settings and the other tooth inputs are the same (seed §2.2: one gear,
    m = 0.35 mm, z1 160, z2 162)."""
    ini, opt = _fields(preset("paper-initial")), _fields(preset("paper-optimized"))
    changed = {k for k in ini if ini[k] != opt[k]}
    assert changed == set(SEED_SYMBOLS.values())
    assert (ini["gear.module_mm"], ini["gear.z_flex"], ini["gear.z_circ"]) == (0.35, 160, 162)


def test_the_initial_design_is_the_spec_default():
    """SPEC §1: the defaults are the paper case, whose initial design is the seed's."""
    assert _fields(preset("paper-initial")) == _fields(Design(name="defaults"))


def test_presets_reproduce_the_seeds_effective_height_and_spec_radii():
    """Closed forms from the presets' inputs alone: h_e = 2·h_a*·m + w*·m − m(z2 − z1)/2 (SPEC §6,
    h_a2 = h_a) is the seed's 0.455 / 0.433 mm, its ~5 % decrease; y_p = (h_a* + c*)·m + t*·m/2 and
    r_m = m·z1/2 − y_p are SPEC §3's 0.6650 / 0.6542 and 27.3350 / 27.3458 mm."""
    h_e, want = {}, {"paper-initial": (0.455, 0.6650, 27.3350), "paper-optimized": (0.433, 0.6542, 27.3458)}
    for name, (he_seed, yp_spec, rm_spec) in want.items():
        d = preset(name)
        m, t, g = d.gear.module_mm, d.tooth, d.gear
        h_e[name] = 2 * t.addendum * m + d.wave_generator.deflection_coeff * m - m * (g.z_circ - g.z_flex) / 2
        y_p = (t.addendum + t.clearance) * m + g.rim_coeff * m / 2
        assert round(h_e[name], 3) == he_seed, name
        assert abs(y_p - yp_spec) <= 5e-5 and abs(m * g.z_flex / 2 - y_p - rm_spec) <= 5e-5, name
    assert 0.04 < 1 - h_e["paper-optimized"] / h_e["paper-initial"] < 0.06  # "minor decrease (~5%)"


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_round_trip_is_exact(tmp_path, suffix):
    d = preset("paper-optimized").with_(
        name="rt",
        **{
            "tooth.pitch_thickness": math.pi / 2 + 1e-13,
            "analysis.cs_definition": "dca",
            "analysis.design_mapping": "classical",
        },
    )
    d = d.with_(
        analysis=AnalysisSettings(cs_definition="dca", cs_tooth=Tooth(addendum=0.6 + 1e-15), flank_allowance_um=0.3)
    )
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
