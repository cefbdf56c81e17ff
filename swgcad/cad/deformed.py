"""The solid of the flexspline as it runs, from the kernel-free posed outline of
:func:`swgcad.meshing.deformed.deformed_fs_outline` (teeth posed rigidly, the bore a periodic
spline through the neutral-curve offset)."""

from __future__ import annotations

from ..geometry.outline import signed_area
from ..meshing.deformed import DeformedFs
from ..params import Design
from . import occ

__all__ = ["deformed_solid"]


def deformed_solid(design: Design, dfs: DeformedFs):
    """The prism of the deformed flexspline outline, checked once (an OCP shape)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeWire

    from .parts import _segments_wire, _solid

    outer = _segments_wire(list(dfs.outer), "deformed flexspline")
    pts = dfs.bore[:-1]
    bore = BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(occ.periodic_spline(pts)).Edge()).Wire()
    if signed_area(pts) > 0:  # a hole runs clockwise
        bore = occ.reversed_wire(bore)
    solid = _solid(outer, [bore], design.gear.face_width_mm, f"deformed flexspline at ψ = {dfs.psi:.6g} rad")
    return solid
