"""swgcad.geometry.frames against hand values (SPEC.md §2): a sign swap anywhere must fail here."""

import math

import numpy as np
import pytest

from swgcad.geometry import frames

EPS = 1e-15


def test_quarter_turn_clockwise():
    # +Y turned a quarter clockwise is +X; +X goes to −Y
    out = frames.rotate_cw([[0.0, 1.0], [1.0, 0.0], [2.0, 3.0]], math.pi / 2)
    np.testing.assert_allclose(out, [[1.0, 0.0], [0.0, -1.0], [3.0, -2.0]], atol=EPS)


def test_rotation_hand_value_and_broadcast():
    a = np.array([0.3, -1.1])
    p = np.array([0.7, -0.2])
    out = frames.rotate_cw(p[None], a)
    for k, ak in enumerate(a):
        x = p[0] * math.cos(ak) + p[1] * math.sin(ak)
        y = -p[0] * math.sin(ak) + p[1] * math.cos(ak)
        np.testing.assert_allclose(out[k], [x, y], rtol=0, atol=EPS)
    assert frames.rotate_cw(np.zeros((4, 3, 2)), np.zeros((4, 1))).shape == (4, 3, 2)


def test_rotation_composes_and_inverts():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(20, 2))
    a, b = 0.4, -2.3
    np.testing.assert_allclose(frames.rotate_cw(frames.rotate_cw(p, a), b), frames.rotate_cw(p, a + b), atol=1e-14)
    np.testing.assert_allclose(frames.rotate_cw(frames.rotate_cw(p, a), -a), p, atol=1e-15)
    # a rotation keeps lengths and moves the polar angle clockwise by a
    np.testing.assert_allclose(np.hypot(*frames.rotate_cw(p, a).T), np.hypot(*p.T), rtol=1e-15)
    d = frames.polar_angle(frames.rotate_cw(p, a)) - frames.polar_angle(p)
    np.testing.assert_allclose(np.angle(np.exp(1j * (d - a))), 0.0, atol=1e-14)


def test_polar_point_and_angle():
    np.testing.assert_allclose(frames.polar_point(2.0, math.pi / 2), [2.0, 0.0], atol=EPS)
    np.testing.assert_allclose(frames.polar_point(2.0, 0.0), [0.0, 2.0], atol=EPS)
    np.testing.assert_allclose(frames.polar_point([1.0, 3.0], math.pi), [[0.0, -1.0], [0.0, -3.0]], atol=1e-15)
    assert frames.polar_angle([1.0, 0.0]) == pytest.approx(math.pi / 2, abs=EPS)
    assert frames.polar_angle([-1.0, 1.0]) == pytest.approx(-math.pi / 4, abs=EPS)
    # the polar point of Θ is the +Y axis turned clockwise by Θ
    th = np.linspace(-3, 3, 7)
    np.testing.assert_allclose(frames.polar_point(1.5, th), frames.rotate_cw([0.0, 1.5], th), atol=EPS)


def test_pose_forward_and_inverse():
    # S1 turned a quarter clockwise, origin at (1, 2): x1 runs along −Y2, y1 along +X2
    out = frames.apply_pose([[1.0, 0.0], [0.0, 1.0]], math.pi / 2, 1.0, 2.0)
    np.testing.assert_allclose(out, [[1.0, 1.0], [2.0, 2.0]], atol=EPS)
    rng = np.random.default_rng(1)
    p = rng.normal(size=(5, 8, 2))
    beta, ox, oy = rng.normal(size=(3, 5, 1))
    q = frames.apply_pose(p, beta, ox, oy)
    np.testing.assert_allclose(q, frames.rotate_cw(p, beta) + np.stack([ox, oy], -1), atol=EPS)
    np.testing.assert_allclose(frames.invert_pose(q, beta, ox, oy), p, atol=1e-14)
    # the origin of S1 lands on O1
    np.testing.assert_allclose(frames.apply_pose([0.0, 0.0], 0.7, 3.0, -4.0), [3.0, -4.0], atol=0)


@pytest.mark.parametrize(
    ("phi", "folded", "lobe"),
    [
        (0.0, 0.0, 0),
        (math.pi, 0.0, 1),
        (-math.pi, 0.0, -1),
        (0.25, 0.25, 0),
        (math.pi + 0.25, 0.25, 1),
        (2 * math.pi - 0.25, -0.25, 2),
        (-math.pi - 0.25, -0.25, -1),
        (math.pi / 2 - 1e-9, math.pi / 2 - 1e-9, 0),
        (math.pi / 2 + 1e-9, -math.pi / 2 + 1e-9, 1),
        (-math.pi / 2 + 1e-9, -math.pi / 2 + 1e-9, 0),
        (-math.pi / 2 - 1e-9, math.pi / 2 - 1e-9, -1),
    ],
)
def test_fold_lobes_hand_values(phi, folded, lobe):
    f, k = frames.fold_lobes(np.array([phi]))
    assert f[0] == pytest.approx(folded, abs=1e-12)
    assert int(k[0]) == lobe
    assert f[0] + math.pi * k[0] == pytest.approx(phi, abs=1e-15)


def test_fold_lobes_exact_boundaries_stay_in_range():
    f, k = frames.fold_lobes(np.array([math.pi / 2, -math.pi / 2, 3 * math.pi / 2]))
    assert np.all(np.abs(f) <= math.pi / 2)
    np.testing.assert_allclose(np.abs(f), math.pi / 2, rtol=1e-15)
    assert k.dtype.kind == "i"
    phi = np.linspace(-20, 20, 4001)
    f, k = frames.fold_lobes(phi)
    assert np.all(np.abs(f) <= math.pi / 2)
    np.testing.assert_allclose(f + math.pi * k, phi, atol=1e-14)


def test_arc_sweep_ccw_and_cw():
    c = (1.0, 1.0)
    # from +x through +y to −x about c: a half turn counter-clockwise
    a0, sw = frames.arc_angles(c, (2.0, 1.0), (1.0, 2.0), (0.0, 1.0))
    assert float(a0) == pytest.approx(0.0, abs=EPS)
    assert float(sw) == pytest.approx(math.pi, abs=1e-15)
    assert bool(frames.arc_is_ccw(c, (2.0, 1.0), (1.0, 2.0), (0.0, 1.0)))
    # the same ends through −y: clockwise
    assert float(frames.arc_sweep(c, (2.0, 1.0), (1.0, 0.0), (0.0, 1.0))) == pytest.approx(-math.pi, abs=1e-15)
    assert not bool(frames.arc_is_ccw(c, (2.0, 1.0), (1.0, 0.0), (0.0, 1.0)))
    # a quarter arc each way, and a three-quarter one
    assert float(frames.arc_sweep((0, 0), (1, 0), (1, 1), (0, 1))) == pytest.approx(math.pi / 2, abs=1e-15)
    assert float(frames.arc_sweep((0, 0), (0, 1), (1, 1), (1, 0))) == pytest.approx(-math.pi / 2, abs=1e-15)
    assert float(frames.arc_sweep((0, 0), (1, 0), (-1, 0), (0, -1))) == pytest.approx(1.5 * math.pi, abs=1e-15)
    # vectorised over arcs
    s = frames.arc_sweep(np.zeros((2, 2)), [[1, 0], [0, 1]], [[1, 1], [1, 1]], [[0, 1], [1, 0]])
    np.testing.assert_allclose(s, [math.pi / 2, -math.pi / 2], atol=1e-15)


def test_place_on_ring_hand_values_and_ring_order():
    from swgcad.geometry.profile import flex_tooth, place_on_ring
    from swgcad.params import preset

    # the tooth-frame origin goes to radius r at angle a clockwise from +Y; its +x1 (the tangent)
    # turns with it: at a quarter turn +x1 points along −Y
    out = place_on_ring(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]), math.pi / 2, 10.0)
    np.testing.assert_allclose(out, [[10.0, 0.0], [10.0, -1.0], [11.0, 0.0]], atol=1e-14)
    # tooth j of the ring sits at −2πj/z (SPEC §2: counter-clockwise in the clockwise measure)
    t = flex_tooth(preset("paper-initial"))
    one = t.outline_points(20, 4)
    ring = t.ring_points(20, 4).reshape(t.z, len(one), 2)
    centre = frames.polar_angle(ring.mean(axis=1))
    turn = centre - centre[0] + 2 * math.pi * np.arange(t.z) / t.z
    np.testing.assert_allclose(np.angle(np.exp(1j * turn)), 0.0, atol=1e-12)
