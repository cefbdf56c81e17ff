"""Geometry of the flexspline tooth: the double-circular-arc profile of SPEC §3 (segments, sampling,
placement on the ring), the plane frames every layer shares (``frames``: clockwise rotation, pose,
polar placement, tooth-angle folding, arc sweep) and what makes every layer's results immutable
(``_frozen``: read-only arrays, read-only settings).

May import: ``swgcad.errors``, ``swgcad.params``, ``swgcad.tolerances``, ``swgcad._dca`` and numpy.
"""
