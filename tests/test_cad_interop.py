"""cadquery and build123d share one OCP: a solid made in one is usable in the other."""

import pytest

pytestmark = pytest.mark.cad


def test_one_ocp_under_both():
    import build123d as bd
    import cadquery as cq
    from OCP.TopoDS import TopoDS_Shape

    a = cq.Workplane().box(1, 1, 1).val().wrapped
    b = bd.Box(1, 1, 1).wrapped
    assert isinstance(a, TopoDS_Shape) and isinstance(b, TopoDS_Shape)
    assert type(a).__module__ == type(b).__module__


def test_cadquery_solid_in_build123d_and_back():
    import build123d as bd
    import cadquery as cq

    from swgcad.cad import to_build123d, to_cadquery

    ring = cq.Workplane("XY").circle(10).circle(8).extrude(5)  # cadquery solid
    s = to_build123d(ring)
    assert isinstance(s, bd.Solid) and s.is_valid
    cut = s - bd.Box(30, 30, 5)  # a build123d boolean on the cadquery solid: removes z < 2.5
    assert cut.volume == pytest.approx(ring.val().Volume() / 2, rel=1e-9)
    assert cut.volume == pytest.approx(3.141592653589793 * (10**2 - 8**2) * 2.5, rel=1e-9)
    back = to_cadquery(cut)
    assert isinstance(back, cq.Shape) and back.isValid()
    assert back.Volume() == pytest.approx(cut.volume, rel=1e-12)
    # and cadquery can keep working on it: remove z in [4, 5]
    again = cq.Workplane().add(back).cut(cq.Workplane().box(30, 30, 1).translate((0, 0, 4.5))).val()
    assert again.isValid()
    assert again.Volume() == pytest.approx(3.141592653589793 * 36 * 1.5, rel=1e-9)


def test_not_a_shape_is_a_type_error():
    from swgcad.cad import to_build123d

    with pytest.raises(TypeError, match="not a CAD shape"):
        to_build123d(42)
