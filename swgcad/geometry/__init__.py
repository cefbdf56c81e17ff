"""Geometry of the flexspline tooth: the double-circular-arc profile of SPEC §3 (segments, sampling,
placement on the ring) and the plane frames every layer shares (clockwise rotation, tooth-angle
folding, arc sweep).

May import: ``swgcad.errors``, ``swgcad.params``, ``swgcad.tolerances``, ``swgcad._dca`` and numpy.
"""
