"""The cup flexspline (the only part cadquery builds: a revolve and a fuse): the toothed ring at
the open end of a thin cylindrical wall, closed by a diaphragm with a boss."""

from __future__ import annotations

from ..errors import CadBuildError
from ..geometry.cup import CUP_DEFAULTS, cup_geometry
from ..params import Design
from .occ import check_valid

__all__ = ["CUP_DEFAULTS", "cup_flexspline"]


def cup_flexspline(design: Design, ring_shape, bore: float, cup: dict[str, float]):
    """Toothed ring on the open end of a thin wall, closed by a diaphragm with a boss."""
    import cadquery as cq

    ring = cq.Solid(ring_shape)
    cg = cup_geometry(design, cup, bore)  # one set of proportions for the solid and the coning
    b = cg.face_width
    L, wall, td = cg.length, cg.wall, cg.diaphragm
    r_boss, r_bb, h_boss = cg.boss_radius, cg.boss_bore_radius, cg.boss_height
    # (r, z) profile of wall + diaphragm + boss, the open end at z = L, revolved about Z
    pts = [(r_bb, 0.0), (bore + wall, 0.0), (bore + wall, L - b + 0.5 * b), (bore, L - b + 0.5 * b), (bore, td),
           (r_boss, td), (r_boss, h_boss), (r_bb, h_boss)]  # fmt: skip
    try:
        body = cq.Workplane("XZ").polyline(pts).close().revolve(360, (0, 0, 0), (0, 1, 0)).findSolid()
        rim = ring.translate(cq.Vector(0, 0, L - b))
        solid = rim.fuse(body).clean()
    except Exception as err:
        raise CadBuildError(
            f"cup flexspline: the kernel failed ({type(err).__name__}); try other cup proportions"
        ) from err
    if len(solid.Solids()) != 1:
        raise CadBuildError("cup flexspline: rim and body did not fuse into one solid; try a thicker wall")
    solid = solid.Solids()[0]
    check_valid(solid.wrapped, "cup flexspline")
    return solid.wrapped, cg.as_dict()
