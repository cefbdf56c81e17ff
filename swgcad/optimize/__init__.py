"""Optimization of the profile parameters: the design space, the objectives (backlash vs
effective meshing height) and seeded differential-evolution / Pareto runs (SPEC §8).

May import: ``swgcad.analysis``, ``swgcad.meshing``, ``swgcad.geometry`` and the base modules.
"""

from .search import DesignSpace, Objective, OptimizationResult, optimize, pareto_front

__all__ = ["DesignSpace", "Objective", "OptimizationResult", "optimize", "pareto_front"]
