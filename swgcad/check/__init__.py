"""Interference checks with manifold3d booleans: on a design (``design``: the posed FS against the
CS at sampled WG angles, with the clearance of ``swgcad.analysis``) and on exported STL files
(``files``: registration, radii, chord bounds).  No CAD kernel.

May import: ``swgcad.analysis``, ``swgcad.meshing``, ``swgcad.geometry`` and the base modules;
manifold3d and trimesh (lazily).
"""

from .design import CheckResult, check_design
from .files import check_files

__all__ = ["CheckResult", "check_design", "check_files"]
