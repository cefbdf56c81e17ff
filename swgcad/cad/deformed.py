"""The solid of the flexspline as it runs, from the kernel-free posed outline of
:func:`swgcad.meshing.deformed.deformed_fs_outline` (teeth posed rigidly, the bore a periodic
spline through the neutral-curve offset)."""

from __future__ import annotations

from ..meshing.deformed import DeformedFs
from ..params import Design
from . import occ

__all__ = ["deformed_solid", "bore_curve", "BORE_SPLINE_POINTS"]

BORE_SPLINE_POINTS = 360
"""Points the bore's periodic spline interpolates (every k-th of the outline's): 0.15 nm from the
exact neutral-curve offset for the paper design (1440 points: 0.06 nm), and the solid's check
0.44 s faster (1.14 s against 1.58 s)."""


def bore_curve(dfs: DeformedFs):
    """The bore of the deformed flexspline as a periodic interpolating B-spline (Geom) through
    about :data:`BORE_SPLINE_POINTS` of the outline's bore points, and the points used."""
    pts = dfs.bore[:-1]
    pts = pts[:: max(1, len(pts) // BORE_SPLINE_POINTS)]
    return occ.periodic_spline(pts), pts


def deformed_solid(design: Design, dfs: DeformedFs, *, check: bool = True):
    """The prism of the deformed flexspline outline (an OCP shape), checked unless ``check`` is
    False (the caller checks it: ``Parts._deformed_check``)."""
    from .parts import _toothed_solid

    what = f"deformed flexspline at ψ = {dfs.psi:.6g} rad"
    curve, _ = bore_curve(dfs)
    solid, _ = _toothed_solid(list(dfs.outer), design.gear.z_flex, curve, design.gear.face_width_mm, what)
    if check:
        occ.check_valid(solid, what)
    return solid
