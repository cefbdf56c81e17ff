"""The CAD layer: the only package of swgcad that imports cadquery, build123d or OCP.

Import it explicitly (``import swgcad.cad``); ``import swgcad`` never loads a kernel.
"""

from .interop import to_build123d, to_cadquery
from .parts import Parts, build

__all__ = ["to_build123d", "to_cadquery", "Parts", "build"]
