"""Immutable results for the frozen dataclasses of every layer (STYLE.md habit 7): read-only
array views and a read-only ``settings`` mapping."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NoReturn

import numpy as np

__all__ = ["FrozenDict", "readonly", "freeze", "deep_frozen"]


class FrozenDict(dict[str, Any]):
    """A ``dict`` that refuses every change after construction.  It is still a ``dict`` (JSON,
    ``{**d}``, ``dict(d)`` work) and it pickles, so results cross process boundaries."""

    def _refuse(self, *args: Any, **kwargs: Any) -> NoReturn:
        raise TypeError("the settings of a result are read-only; build a new dict ({**settings, ...})")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = __ior__ = _refuse

    def __reduce__(self) -> tuple[Any, ...]:
        return (FrozenDict, (dict(self),))

    def __copy__(self) -> FrozenDict:
        return self

    def __deepcopy__(self, memo: dict[int, Any]) -> FrozenDict:
        return self


def readonly(a: Any) -> Any:
    """``a`` as a read-only ndarray view (the caller's array keeps its own flags); anything that
    is not an ndarray is returned unchanged."""
    if not isinstance(a, np.ndarray):
        return a
    v = a.view()
    v.flags.writeable = False
    return v


def freeze(obj: Any) -> None:
    """Make every ndarray field of the frozen dataclass ``obj`` a read-only view and every mapping
    field a :class:`FrozenDict`, in place (call from ``__post_init__``).  Writing into a result then
    raises ``ValueError`` (arrays) or ``TypeError`` (settings)."""
    for name in getattr(obj, "__dataclass_fields__", {}):
        value = getattr(obj, name)
        if isinstance(value, np.ndarray):
            object.__setattr__(obj, name, readonly(value))
        elif isinstance(value, Mapping) and not isinstance(value, FrozenDict):
            object.__setattr__(obj, name, FrozenDict(value))


def deep_frozen(value: Any) -> Any:
    """A read-only copy of nested JSON-like data: mappings become :class:`FrozenDict`, lists and
    tuples tuples, arrays read-only copies; made once and shared (a fitted model's record)."""
    if isinstance(value, Mapping):
        return FrozenDict({k: deep_frozen(v) for k, v in value.items()})
    if isinstance(value, (list, tuple)):
        return tuple(deep_frozen(v) for v in value)
    if isinstance(value, np.ndarray):
        return readonly(value.copy())
    return value
