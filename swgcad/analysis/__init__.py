"""Analysis of a meshing drive: the one signed clearance (``clearance``, measured between the two
outlines of ``outlines``), backlash over every
tooth and WG angle (``backlash``), and the design summary (h_e, conjugate zones, trajectories,
the second-conjugate gap; ``summary``).  Returns frozen results; writes nothing.

May import: ``swgcad.meshing``, ``swgcad.geometry`` and the base modules; numpy, scipy.
"""

from .backlash import Backlash, backlash
from .summary import MeshAnalysis, analyze

__all__ = ["Backlash", "MeshAnalysis", "analyze", "backlash"]
