"""Meshing of the flexspline with the circular spline: the neutral curve and the φ↔φ1 mappings
(SPEC §4), the meshing equation and its roots (``roots``, SPEC §5), the conjugate branches
(``conjugate``), and the circular-spline
outline as it is measured (``CsCurve``: envelope, DCA-equivalent or an offset).

May import: ``swgcad.geometry`` and the base modules (errors, params, tolerances, _dca); numpy,
scipy.
"""
