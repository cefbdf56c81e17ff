"""CadQuery ↔ build123d: both wrap the same OCP ``TopoDS_Shape`` (one OCP install, pinned
together in pyproject), so a view in the other library is a re-wrap, not a conversion."""

from __future__ import annotations

from typing import Any

__all__ = ["to_build123d", "to_cadquery"]


def _topods(shape: Any):
    from OCP.TopoDS import TopoDS_Shape

    if isinstance(shape, TopoDS_Shape):
        return shape
    if hasattr(shape, "val") and callable(shape.val):  # cq.Workplane
        shape = shape.val()
    wrapped = getattr(shape, "wrapped", None)
    if wrapped is None:
        raise TypeError(f"not a CAD shape: {type(shape).__name__}")
    return wrapped


def to_build123d(shape: Any):
    """A build123d ``Shape`` of the same topology (cadquery Shape/Workplane or TopoDS_Shape)."""
    import build123d as bd

    return bd.Shape.cast(_topods(shape))


def to_cadquery(shape: Any):
    """A cadquery ``Shape`` of the same topology (build123d Shape or TopoDS_Shape)."""
    import cadquery as cq

    return cq.Shape.cast(_topods(shape))
