import math

import numpy as np
import pytest

from swgcad import ParameterError
from swgcad.meshing.kinematics import NeutralCurve, kinematics
from swgcad.params import MAPPINGS, preset


def test_elongation_and_seed_l_w():
    k = kinematics(preset("paper-initial"))
    d = preset("paper-initial")
    # SPEC §4: ≈ π·u0²/(2r_m) = 7.04 µm per quarter; l_w = 0.1717 µm
    assert k.elongation_per_quarter * 1e3 == pytest.approx(math.pi * d.u0**2 / (2 * d.r_m) * 1e3, rel=1e-3)
    assert k.elongation_per_quarter * 1e3 == pytest.approx(7.04, abs=0.005)
    assert k.l_w * 1e3 == pytest.approx(0.1717, abs=5e-5)


def test_arc_length_matches_dense_quadrature():
    k = kinematics(preset("paper-initial"))
    x = np.linspace(0, 1.2, 200_001)
    v = k.curve.speed(x)
    trap = np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(x))
    assert float(k.curve.arc_length(np.array(1.2))) == pytest.approx(trap, abs=1e-8)


@pytest.mark.parametrize("mapping", MAPPINGS)
def test_mapping_inverse_and_derivative(mapping):
    k = kinematics(preset("paper-initial"), mapping=mapping)
    phi1 = np.linspace(-1.5, 1.5, 41)
    phi = k.phi(phi1)
    np.testing.assert_allclose(k.phi1_of_phi(phi), phi1, atol=1e-13)
    h = 1e-6
    fd = (k.phi(phi1 + h) - k.phi(phi1 - h)) / (2 * h)
    np.testing.assert_allclose(k.dphi(phi1), fd, rtol=1e-8)
    assert np.all(np.diff(phi) > 0)


def test_distributed_keeps_minor_axis_and_seed_leaves_it_l_w_short():
    d = preset("paper-initial")
    k = kinematics(d, mapping="distributed")
    assert float(k.phi(np.array(math.pi / 2))) == pytest.approx(math.pi / 2, abs=1e-14)
    ks = kinematics(d, mapping="seed")
    # the tooth at φ = π/2 sits before the minor axis, by about l_w of arc
    phi1 = float(ks.phi1_of_phi(np.array(math.pi / 2)))
    assert (math.pi / 2 - phi1) * (d.r_m - d.u0) == pytest.approx(ks.l_w, rel=0.05)


def test_mu_sign_is_the_curve_normal():
    """μ = −atan(r'/r): in the WG frame the tooth axis at polar angle φ1 + μ is the outward
    normal of the deformed neutral curve (SPEC.md §4; the seed's +atan sign is not)."""
    k = kinematics(preset("paper-initial"))
    phi1 = np.linspace(-1.4, 1.4, 29)
    mu = k.angles(phi1).mu
    r, dr = k.curve.r(phi1), k.curve.dr(phi1)
    tangent = np.stack([dr * np.sin(phi1) + r * np.cos(phi1), dr * np.cos(phi1) - r * np.sin(phi1)], axis=1)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    for sign, ok in ((1.0, True), (-1.0, False)):
        ang = phi1 + sign * mu
        axis = np.stack([np.sin(ang), np.cos(ang)], axis=1)
        worst = np.max(np.abs(np.sum(tangent * axis, axis=1)))
        assert (worst < 1e-14) if ok else (worst > 1e-2)
    # and β = γ + μ with γ = φ1 − φ2 is what M21 uses
    beta, _, _ = k.pose(phi1)
    np.testing.assert_allclose(beta, phi1 - k.ratio * k.phi(phi1) + mu, atol=1e-15)


def test_elliptical_neutral_curve_is_offset_of_an_ellipse():
    d = preset("paper-initial")
    k = kinematics(d, shape="elliptical")
    r0, r90 = k.curve.r(np.array([0.0, math.pi / 2]))
    assert r0 == pytest.approx(d.r_m + d.u0, abs=1e-12)
    assert r90 == pytest.approx(d.r_m - d.u0, abs=1e-12)
    # every point of the curve lies at distance t/2 from the ellipse (a, b)
    off = d.gear.rim_mm / 2
    a, b = d.r_m + d.u0 - off, d.r_m - d.u0 - off
    phi1 = np.linspace(0, math.pi / 2, 301)
    r = k.curve.r(phi1)
    P = np.stack([r * np.cos(phi1), r * np.sin(phi1)], axis=1)
    tau = np.linspace(0, math.pi / 2, 200_001)
    E = np.stack([a * np.cos(tau), b * np.sin(tau)], axis=1)
    from scipy.spatial import cKDTree

    dist, _ = cKDTree(E).query(P)
    np.testing.assert_allclose(dist, off, atol=2e-7)  # limited by the ellipse sampling
    # and it differs from the cosine curve by a visible amount in between
    kc = kinematics(d)
    assert np.max(np.abs(k.curve.r(phi1) - kc.curve.r(phi1))) > 1e-4


def test_neutral_curve_derivatives():
    for curve in (NeutralCurve.cosine(27.3, 0.35), NeutralCurve.elliptical(27.3, 0.35, 0.35)):
        x = np.linspace(-1.5, 1.5, 31)
        h = 1e-5
        np.testing.assert_allclose(curve.dr(x), (curve.r(x + h) - curve.r(x - h)) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(curve.d2r(x), (curve.dr(x + h) - curve.dr(x - h)) / (2 * h), atol=1e-7)


def test_bad_mapping_or_shape():
    with pytest.raises(ParameterError, match="mapping"):
        kinematics(preset("paper-initial"), mapping="linear")
    with pytest.raises(ParameterError, match="shape"):
        kinematics(preset("paper-initial"), shape="square")


@pytest.mark.parametrize("bad", ["arc_length", "Distributed", "", 3])
def test_unknown_mapping_is_a_parameter_error_naming_it_and_the_allowed(bad):
    d = preset("paper-initial")
    with pytest.raises(ParameterError) as err:
        kinematics(d, mapping=bad)
    msg = str(err.value)
    assert repr(bad) in msg or str(bad) in msg
    assert all(m in msg for m in MAPPINGS)
    # built directly, a Kinematics with a misspelt mapping is refused too (it once meant arc-length)
    k = kinematics(d)
    with pytest.raises(ParameterError, match="arc-length"):
        type(k)(k.curve, bad, k.r_m, k.u0, k.z1, k.z2)


def test_unknown_wg_shape_and_cs_definition_are_parameter_errors():
    from swgcad.meshing.cs import cs_curve

    d = preset("paper-initial")
    with pytest.raises(ParameterError, match="elliptical"):
        kinematics(d, shape="ellipse")
    with pytest.raises(ParameterError, match="cosine"):
        NeutralCurve((1.0, 0.1), "sine")
    # a design validated on construction cannot carry a bad CS kind; one that slips past is refused
    with pytest.raises(ParameterError, match="envelope"):
        cs_curve(_with_cs(d, "dcA"))


def _with_cs(d, kind):
    """A copy of ``d`` whose analysis.cs_definition is ``kind``, bypassing validation (as an old pickle could)."""
    import copy

    a = copy.copy(d.analysis)
    object.__setattr__(a, "cs_definition", kind)
    out = copy.copy(d)
    object.__setattr__(out, "analysis", a)
    return out


def test_literal_aliases_match_the_tuples():
    from typing import get_args

    from swgcad.params import CS_KINDS, WG_SHAPES, CsKind, MappingName, WgShape

    assert get_args(MappingName) == MAPPINGS
    assert get_args(WgShape) == WG_SHAPES
    assert get_args(CsKind) == CS_KINDS
