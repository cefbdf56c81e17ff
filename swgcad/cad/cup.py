"""The cup flexspline (the only part cadquery builds: a revolve and a fuse): the toothed ring at
the open end of a thin cylindrical wall, closed by a diaphragm with a boss."""

from __future__ import annotations

from ..errors import CadBuildError, ParameterError
from ..params import Design
from .occ import check_valid

__all__ = ["CUP_DEFAULTS", "cup_flexspline"]

CUP_DEFAULTS = {"length_factor": 0.8, "wall_factor": 0.8, "diaphragm_factor": 1.5, "boss_factor": 0.3,
                "boss_bore_factor": 0.5, "boss_height_factor": 4.0}  # fmt: skip
"""Cup flexspline proportions: length = 0.8·bore diameter; wall = 0.8·t; diaphragm = 1.5·wall;
boss radius = 0.3·bore radius with a bore of half of it and a height of 4 diaphragms."""


def cup_flexspline(design: Design, ring_shape, bore: float, cup: dict[str, float]):
    """Toothed ring on the open end of a thin wall, closed by a diaphragm with a boss."""
    import cadquery as cq

    ring = cq.Solid(ring_shape)
    c = {**CUP_DEFAULTS, **cup}
    t = design.gear.rim_mm
    b = design.gear.face_width_mm
    L = c["length_factor"] * 2 * bore
    wall = c["wall_factor"] * t
    td = c["diaphragm_factor"] * wall
    r_boss = c["boss_factor"] * bore
    r_bb = c["boss_bore_factor"] * r_boss
    h_boss = c["boss_height_factor"] * td
    if not (0 < wall <= t and L > b + td and 0 < r_bb < r_boss < bore and h_boss < L - b):
        raise ParameterError("cup", c, "a wall no thicker than the rim, a length above face width + diaphragm, "
                             "and 0 < boss bore < boss < FS bore")  # fmt: skip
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
    return solid.wrapped, {"cup_length_mm": L, "cup_wall_mm": wall, "cup_diaphragm_mm": td, "cup_boss_diameter_mm": 2 * r_boss,
                   "cup_boss_bore_mm": 2 * r_bb, "cup_boss_height_mm": h_boss}  # fmt: skip
