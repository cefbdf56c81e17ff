"""Exceptions raised by swgcad.

Every error a user can cause derives from :class:`SwgcadError`, so a caller (the CLI, a
template) can catch one type and print a one-line message.
"""

from __future__ import annotations

__all__ = ["SwgcadError", "ParameterError", "ConvergenceError", "CadBuildError"]


class SwgcadError(Exception):
    """Base class of every error swgcad raises on purpose."""


class ParameterError(SwgcadError, ValueError):
    """A design parameter is missing, malformed or outside its allowed range.

    The message names the field, the value given and what is allowed.
    """

    def __init__(self, field: str, value: object, allowed: str) -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is not allowed: {allowed}")


class ConvergenceError(SwgcadError, RuntimeError):
    """A numerical solve did not reach its tolerance."""


class CadBuildError(SwgcadError, RuntimeError):
    """The CAD kernel failed to build or export a part."""
