"""Exceptions raised by swgcad.

Every error a user can cause derives from :class:`SwgcadError`, so a caller (the CLI, a
template) can catch one type and print a one-line message.
"""

from __future__ import annotations

__all__ = ["SwgcadError", "ParameterError", "ConvergenceError", "CadBuildError", "short_repr"]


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
        super().__init__(f"{field} = {short_repr(value)} is not allowed: {allowed}")


def short_repr(value: object, limit: int = 80) -> str:
    """``repr(value)`` on one line, at most ``limit`` characters (a 400-digit integer or a
    100 000-deep list must not flood the message, nor fail to print)."""
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # int too long to convert, too deeply nested
        if isinstance(value, int):
            text = f"<an integer of about {int(value.bit_length() * 0.30103) + 1} digits>"
        else:
            text = f"<a {type(value).__name__}>"
    text = text.replace("\n", "\\n").replace("\r", "\\r")
    if len(text) > limit:
        text = text[: limit - 20] + " ... " + text[-15:]
    return text


class ConvergenceError(SwgcadError, RuntimeError):
    """A numerical solve did not reach its tolerance."""


class CadBuildError(SwgcadError, RuntimeError):
    """The CAD kernel failed to build or export a part."""
