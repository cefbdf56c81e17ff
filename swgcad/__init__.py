"""swgcad — strain wave gear (harmonic drive) design with double-circular-arc teeth.

The public facade.  Importing it loads numpy and the parameter layer only: no CAD kernel, no
matplotlib (CQ-editor reloads scripts on every render).  Heavier stages import lazily.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .errors import CadBuildError, ConvergenceError, ParameterError, SwgcadError
from .params import (
    PRESETS,
    AnalysisSettings,
    Design,
    Gear,
    Tooth,
    WaveGenerator,
    design_from_dict,
    load_design,
    preset,
    save_design,
)

if TYPE_CHECKING:  # pragma: no cover
    from .geometry.profile import FlexTooth
    from .meshing.conjugate import CircularSpline

__version__ = "0.1.0"

__all__ = [
    "__version__",
    "SwgcadError",
    "ParameterError",
    "ConvergenceError",
    "CadBuildError",
    "Gear",
    "Tooth",
    "WaveGenerator",
    "AnalysisSettings",
    "Design",
    "PRESETS",
    "preset",
    "load_design",
    "save_design",
    "design_from_dict",
    "flex_tooth",
    "wave_kinematics",
    "circular_spline",
    "build",
]


def flex_tooth(design: Design) -> FlexTooth:
    """The flexspline DCA tooth of ``design`` (SPEC.md §3)."""
    from .geometry.profile import flex_tooth as _ft

    return _ft(design)


# The facade functions are named unlike the submodules: importing ``swgcad.conjugate`` binds the
# module as an attribute of the package and would shadow a function of the same name.
def wave_kinematics(design: Design, **kw: Any):
    """Wave-generator kinematics of ``design`` (SPEC.md §4); see :func:`swgcad.meshing.kinematics.kinematics`."""
    from .meshing.kinematics import kinematics as _k

    return _k(design, **kw)


def circular_spline(design: Design, *, mapping: str | None = None, shape: str | None = None) -> CircularSpline:
    """The conjugate circular spline of ``design`` (SPEC.md §5, §6)."""
    from .meshing.conjugate import solve

    return solve(design, mapping=mapping, shape=shape)


def __getattr__(name: str) -> Any:
    if name == "Analysis":  # deprecated old name of AnalysisSettings (swgcad.params warns)
        from . import params

        return params.Analysis
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def build(design: Design, **kw: Any):
    """Solids of ``design`` (flexspline, circular spline, wave generator) as a
    :class:`swgcad.cad.parts.Parts`; loads the CAD kernel on first use."""
    from .cad.parts import build as _build

    return _build(design, **kw)
