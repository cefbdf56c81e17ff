"""Design parameters: frozen, keyword-only, validated on construction (SPEC.md §1).

A bad value raises :class:`~swgcad.errors.ParameterError` naming the field, the value and the
allowed range.  Designs load from and save to TOML and JSON with an exact round trip.
"""

from __future__ import annotations

import json
import math
import numbers
import os
import re
import sys
import types
import warnings
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, ClassVar, Literal

from ._dca import DcaGeometry, dca_geometry, dca_violations, root_fillet
from .errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "CHORD_MM_RANGE",
    "MAPPINGS",
    "WG_SHAPES",
    "CS_KINDS",
    "Gear",
    "Tooth",
    "WaveGenerator",
    "AnalysisSettings",
    "Fillets",
    "FILLET_MIN",
    "Design",
    "SwgcadDeprecationWarning",
    "PRESETS",
    "preset",
    "load_design",
    "save_design",
    "design_from_dict",
    "NAME_MAX_CHARS",
    "MAX_PHI_X_PROFILE",
    "MAX_RING_SAMPLES",
    "MAX_CHECK_POSES",
    "MAX_FLANK_SAMPLES",
    "MAX_PARAMS_FILE_BYTES",
    "check_pose_budget",
    "check_path",
    "real_number",
    "whole_number",
]

MAPPINGS = ("distributed", "seed", "arc-length", "classical")
WG_SHAPES = ("cosine", "elliptical")
CS_KINDS = ("envelope", "dca")
MappingName = Literal["distributed", "seed", "arc-length", "classical"]
"""A φ↔φ1 mapping name (SPEC.md §4), one of :data:`MAPPINGS`."""
WgShape = Literal["cosine", "elliptical"]
"""A wave-generator shape, one of :data:`WG_SHAPES`."""
CsKind = Literal["envelope", "dca"]
"""A circular-spline definition (SPEC.md §7), one of :data:`CS_KINDS`."""

# --------------------------------------------------------------------------- resource bounds
# Every array whose size is a product of settings is bounded before it is allocated, so a design
# inside the box cannot exhaust memory.  The defaults (z 160/162, n_profile 1200, n_phi 1441) are
# far inside; the bytes quoted are measured peaks.
MAX_PHI_X_PROFILE = 20_000_000
"""n_phi · n_profile: the meshing-equation grid of the conjugate solve (defaults: 1.7e6)."""
N_PROFILE_MIN = 300
"""Fewest flank samples of the conjugate solve.  The envelope CS is the polyline through its
conjugate points, whose chords cut into the swept region by about 0.0076·m/n_profile…: measured
−1.5e-4·m at 50 and −5e-5·m at 100–200 samples, −1.4e-5·m at 300, −2.6e-6·m at 1200 (the
paper designs).  At 300 that is a quarter of the verdict's ε = 6e-5·m (swgcad.tolerances)."""
MAX_RING_SAMPLES = 20_000_000
"""z_circ · n_profile: the CS ring outline, ~46 bytes each measured, ≤ ~1 GiB (defaults: 1.9e5)."""
MAX_CHECK_POSES = 2_000_000
"""WG angles · z_flex: tooth poses of the interference check, ~1 kB each measured, ≤ ~2 GiB, about
20 s (defaults: 360 · 160 = 5.8e4)."""
MAX_FLANK_SAMPLES = 1_000_000
"""Samples along one flank asked of :meth:`FlexTooth.sample` and its outlines."""
MAX_PARAMS_FILE_BYTES = 1_000_000
"""A design file larger than this is refused unread (a design is well under 2 kB)."""
NAME_MAX_CHARS = 100
"""Longest design name; a name is also the default output folder ``out/<name>``."""
_NAME_RE = re.compile(r"[A-Za-z0-9](?:[A-Za-z0-9 _.+-]*[A-Za-z0-9_+-])?")
_NAME_ALLOWED = (
    f"1 to {NAME_MAX_CHARS} characters: letters A-Z a-z, digits, and - _ . + or space inside; "
    "starting with a letter or digit, not ending in a dot or space"
)


def _short_count(n: float) -> str:
    """A count in short form: 2e7, 1.73e6."""
    return f"{n:.3g}".replace("e+0", "e").replace("e+", "e")


def check_pose_budget(n_psi: int, z_flex: int, field: str = "n_psi") -> None:
    """Refuse ``n_psi`` WG angles × ``z_flex`` teeth above :data:`MAX_CHECK_POSES`."""
    if n_psi * z_flex > MAX_CHECK_POSES:
        raise ParameterError(
            field, n_psi,
            f"{field} * gear.z_flex <= {_short_count(MAX_CHECK_POSES)} tooth poses (here {n_psi} * {z_flex} = "
            f"{_short_count(n_psi * z_flex)}); use at most {MAX_CHECK_POSES // z_flex} angles for this design",
        )  # fmt: skip


def check_path(path: Any, what: str) -> Path:
    """A file-system path as a :class:`Path`; a NUL or an empty name is a ParameterError."""
    if isinstance(path, bytes):
        path = os.fsdecode(path)
    if not isinstance(path, (str, os.PathLike)):
        raise ParameterError(what, path, "a file path (str or Path)")
    text = os.fspath(path)
    if not isinstance(text, str) or not text or "\0" in text:
        raise ParameterError(what, text, "a non-empty path without NUL characters")
    return Path(text)


# --------------------------------------------------------------------------- validation helpers
def _where(obj: Any, name: str) -> str:
    """The dotted key of a field as the file spells it (``wave_generator.shape``); a section
    nested elsewhere (``analysis.cs_tooth``) is renamed by :func:`_renamed`."""
    return f"{getattr(type(obj), '_section', type(obj).__name__.lower())}.{name}"


CHORD_MM_RANGE = (1e-5, 1.0)
"""Chord tolerances accepted by the mesh and drawing writers, mm (0.01 µm to 1 mm)."""


def real_number(value: Any, where: str, lo: float, hi: float, *, lo_open: bool = False,
                hi_open: bool = False) -> float:  # fmt: skip
    """``value`` as a float in [lo, hi] (open ends where asked), else a ParameterError naming
    ``where``.  Bools, strings, NaN, infinities and integers too large for a float are refused."""
    lb = "(" if lo_open else "["
    rb = ")" if hi_open else "]"
    allowed = f"a finite number in {lb}{lo:g}, {hi:g}{rb}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(where, value, allowed)
    try:
        v = float(value)
    except (OverflowError, ValueError, TypeError):  # 10**400
        raise ParameterError(where, value, allowed) from None
    if not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi):
        raise ParameterError(where, value, allowed)
    return v


def whole_number(value: Any, where: str, lo: int, hi: int) -> int:
    """``value`` as an int in [lo, hi] (an integral float is accepted), else a ParameterError."""
    allowed = f"a whole number in [{lo}, {hi}]"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(where, value, allowed)
    if not isinstance(value, numbers.Integral):
        try:
            f = float(value)
        except (OverflowError, ValueError, TypeError):
            raise ParameterError(where, value, allowed) from None
        if not (math.isfinite(f) and f.is_integer()):
            raise ParameterError(where, value, allowed)
        value = f
    v = int(value)
    if v < lo or v > hi:
        raise ParameterError(where, value, allowed)
    return v


def _real(obj: Any, name: str, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False) -> float:
    """Validate and coerce a real number in [lo, hi] (open ends where asked)."""
    v = real_number(getattr(obj, name), _where(obj, name), lo, hi, lo_open=lo_open, hi_open=hi_open)
    object.__setattr__(obj, name, v)
    return v


def _int(obj: Any, name: str, lo: int, hi: int) -> int:
    v = whole_number(getattr(obj, name), _where(obj, name), lo, hi)
    object.__setattr__(obj, name, v)
    return v


def _choice(obj: Any, name: str, choices: tuple[str, ...], *, optional: bool = False) -> None:
    value = getattr(obj, name)
    if optional and value is None:
        return
    if not isinstance(value, str) or value not in choices:
        raise ParameterError(_where(obj, name), value, "one of " + ", ".join(repr(c) for c in choices))


def _renamed(err: ParameterError, default: str, where: str) -> ParameterError:
    """``err`` with its field's section ``default`` replaced by the real dotted path ``where``."""
    if where == default or not (err.field == default or err.field.startswith(default + ".")):
        return err
    new = ParameterError(where + err.field[len(default) :], err.value, err.allowed)
    new.__cause__ = err.__cause__
    return new


# --------------------------------------------------------------------------- renamed names
class SwgcadDeprecationWarning(DeprecationWarning):
    """An old name of swgcad's (a design key, a keyword, a class) was used; the message names the
    new one.  The CLI shows each as one line ``swgcad: note: …`` on stderr."""


_PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))


def _deprecated(message: str) -> None:
    """Warn about an old name, attributed to the first caller outside swgcad."""
    frame: types.FrameType | None = sys._getframe(1)
    level = 2
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(_PACKAGE_DIR + os.sep):
        frame, level = frame.f_back, level + 1
    warnings.warn(message, SwgcadDeprecationWarning, stacklevel=level)


def _new_keys(cls: type, data: dict[str, Any], where: str, what: str = "key") -> dict[str, Any]:
    """``data`` with the old key names of ``cls`` (``_old_names``) renamed, each with a notice;
    an old and a new name of one field together are a ParameterError."""
    old_names: dict[str, str] = getattr(cls, "_old_names", {})
    if not any(k in old_names for k in data):
        return data
    out = dict(data)
    for old, new in old_names.items():
        if old in out:
            if new in out:
                raise ParameterError(
                    f"{where}.{old}", out[old], f"only one of {where}.{old} (deprecated) and {where}.{new}"
                )
            _deprecated(f"{what} {where}.{old} is deprecated, use {where}.{new}")
            out[new] = out.pop(old)
    return out


def _accepts_old_keywords(cls: type) -> type:
    """Let ``cls(old=…)`` construct as ``cls(new=…)`` with a notice, for the names in ``_old_names``."""
    init = cls.__dict__["__init__"]

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        init(self, *args, **_new_keys(cls, kwargs, cls.__name__, "keyword"))

    __init__.__doc__, __init__.__wrapped__ = init.__doc__, init  # type: ignore[attr-defined]
    setattr(cls, "__init__", __init__)  # noqa: B010 - mypy refuses a method assignment
    return cls


# --------------------------------------------------------------------------- the dataclasses
@_accepts_old_keywords
@dataclass(frozen=True, kw_only=True)
class Gear:
    """Gear pair: module, tooth counts, face width and flexspline rim (SPEC.md §1).

    Attributes
    ----------
    module_mm : module m, mm
    z_flex, z_circ : flexspline / circular spline tooth counts; z_circ − z_flex even and > 0
    face_width_mm : tooth face width b, mm
    rim_coeff : flexspline rim thickness coefficient t* (t = t*·m under the tooth root; the
        length is :attr:`rim_mm`).  The old name ``rim`` still loads, with a notice.
    """

    _section: ClassVar[str] = "gear"
    _old_names: ClassVar[dict[str, str]] = {"rim": "rim_coeff"}
    module_mm: float = 0.35
    z_flex: int = 160
    z_circ: int = 162
    face_width_mm: float = 10.0
    rim_coeff: float = 2.0

    def __post_init__(self) -> None:
        _real(self, "module_mm", 0.0, 100.0, lo_open=True)
        _int(self, "z_flex", 20, 5000)
        _int(self, "z_circ", 22, 5002)
        diff = self.z_circ - self.z_flex
        if diff <= 0 or diff % 2:
            raise ParameterError(
                "gear.z_circ", self.z_circ,
                f"z_circ - z_flex must be even and > 0 (z_flex = {self.z_flex}, difference {diff})",
            )  # fmt: skip
        _real(self, "face_width_mm", 0.0, 10000.0, lo_open=True)
        _real(self, "rim_coeff", 0.0, 50.0, lo_open=True)

    @property
    def r1(self) -> float:
        """Flexspline pitch radius m·z1/2, mm."""
        return self.module_mm * self.z_flex / 2

    @property
    def r2(self) -> float:
        """Circular spline pitch radius m·z2/2, mm."""
        return self.module_mm * self.z_circ / 2

    @property
    def rim_mm(self) -> float:
        """Rim thickness t = t*·m under the tooth root, mm."""
        return self.rim_coeff * self.module_mm

    @property
    def rim(self) -> float:
        """Deprecated: :attr:`rim_coeff`."""
        _deprecated("Gear.rim is deprecated, use Gear.rim_coeff")
        return self.rim_coeff


@dataclass(frozen=True, kw_only=True)
class Tooth:
    """Double-circular-arc tooth coefficients, all relative to the module (SPEC.md §1).

    ``pitch_thickness`` (s_p*) and ``line_position`` (k) are the two inputs the seed leaves
    out; the arc-centre offsets l_a, e_a, l_f, e_f follow from them (SPEC.md §3).
    """

    _section: ClassVar[str] = "tooth"
    addendum: float = 0.65
    clearance: float = 0.25
    rho_convex: float = 1.4
    rho_concave: float = 1.8
    line_height: float = 0.14
    profile_angle_deg: float = 11.0
    pitch_thickness: float = math.pi / 2
    line_position: float = 0.5

    def __post_init__(self) -> None:
        _real(self, "addendum", 0.0, 2.0, lo_open=True)
        _real(self, "clearance", 0.0, 1.0)
        _real(self, "rho_convex", 0.0, 20.0, lo_open=True)
        _real(self, "rho_concave", 0.0, 20.0, lo_open=True)
        _real(self, "line_height", 0.0, 2.0)
        _real(self, "profile_angle_deg", 0.0, 45.0, hi_open=True)
        _real(self, "pitch_thickness", 0.0, math.pi, lo_open=True, hi_open=True)
        _real(self, "line_position", 0.0, 1.0)


FILLET_MIN = 1e-3
"""The least nonzero fillet coefficient (0.35 µm at m = 0.35): a smaller arc degenerates."""


@dataclass(frozen=True, kw_only=True)
class Fillets:
    """Fillet radii as coefficients of the module (issue 13 §1); 0 is a sharp corner.

    ``fs_root``: the flexspline root fillet, tangent to the concave arc and the root circle
    (r = fs_root·m).  ``cs_root``: the circular spline's root-pocket corners (where the root land
    meets the radial step or the flank).  ``cs_tip``: the circular spline's tip corners (where
    the tip land meets the flank).  The commands can size ``fs_root`` and ``cs_root`` themselves
    (``--fillets auto``: the largest radius that keeps the mating tooth's path clear by a margin,
    :mod:`swgcad.analysis.fillets`).
    """

    _section: ClassVar[str] = "fillets"
    fs_root: float = 0.0
    cs_root: float = 0.0
    cs_tip: float = 0.0

    def __post_init__(self) -> None:
        for name in ("fs_root", "cs_root", "cs_tip"):
            _real(self, name, 0.0, 2.0)
            v = getattr(self, name)
            if 0.0 < v < FILLET_MIN:
                raise ParameterError(f"fillets.{name}", v, f"0 (a sharp corner) or a radius of at least {FILLET_MIN} × m "
                                     "(a smaller arc is shorter than the kernel's tolerance)")  # fmt: skip


@_accepts_old_keywords
@dataclass(frozen=True, kw_only=True)
class WaveGenerator:
    """Wave generator: the radial deflection coefficient w* (``deflection_coeff``; the deflection
    at the major axis is u0 = w*·m, :attr:`Design.u0`) and the cam shape.  The old name
    ``deflection`` still loads, with a notice.

    ``cosine`` is the seed's neutral curve r = r_m + u0·cos2φ1; ``elliptical`` a neutral curve
    offset from a true elliptical cam with the same major- and minor-axis deflection (SPEC.md §4).
    """

    _section: ClassVar[str] = "wave_generator"
    _old_names: ClassVar[dict[str, str]] = {"deflection": "deflection_coeff"}
    deflection_coeff: float = 1.0
    shape: str = "cosine"

    def __post_init__(self) -> None:
        _real(self, "deflection_coeff", 0.0, 5.0, lo_open=True)
        _choice(self, "shape", WG_SHAPES)

    @property
    def deflection(self) -> float:
        """Deprecated: :attr:`deflection_coeff`."""
        _deprecated("WaveGenerator.deflection is deprecated, use WaveGenerator.deflection_coeff")
        return self.deflection_coeff


@_accepts_old_keywords
@dataclass(frozen=True, kw_only=True)
class AnalysisSettings:
    """Settings of the solver and of the backlash definition (SPEC.md §4, §5, §7): the
    ``[analysis]`` section of a design (the results are :class:`swgcad.analysis.MeshAnalysis`).
    ``Analysis`` is its deprecated old name.

    Attributes
    ----------
    mapping : φ↔φ1 rule the flexspline moves under (SPEC.md §4)
    cs_definition : circular spline the clearance is measured against: ``envelope`` or ``dca``
        (SPEC.md §7).  The old name ``cs`` still loads, with a notice.
    flank_allowance_um : normal offset of each CS flank, µm; positive = more clearance
    design_mapping, design_shape : mapping / WG shape the envelope CS is generated under
        (the design/evaluation split of SPEC.md §7); ``None`` = the same as the evaluation
    cs_tooth : coefficients of the ``dca`` CS tooth; ``None`` = the flexspline's
    n_profile : samples along the flank s ∈ [0, l3] for the conjugate solve
    n_phi : grid points over φ1 ∈ [−π/2, π/2] used to bracket the meshing-equation roots
    """

    _section: ClassVar[str] = "analysis"
    _old_names: ClassVar[dict[str, str]] = {"cs": "cs_definition"}
    mapping: str = "distributed"
    cs_definition: str = "envelope"
    flank_allowance_um: float = 0.0
    design_mapping: str | None = None
    design_shape: str | None = None
    cs_tooth: Tooth | None = None
    n_profile: int = 1200
    n_phi: int = 1441

    def __post_init__(self) -> None:
        _choice(self, "mapping", MAPPINGS)
        _choice(self, "cs_definition", CS_KINDS)
        _real(self, "flank_allowance_um", -1000.0, 1000.0)
        _choice(self, "design_mapping", MAPPINGS, optional=True)
        _choice(self, "design_shape", WG_SHAPES, optional=True)
        if self.cs_tooth is not None and not isinstance(self.cs_tooth, Tooth):
            raise ParameterError("analysis.cs_tooth", self.cs_tooth, "a Tooth or None")
        _int(self, "n_profile", N_PROFILE_MIN, 200_000)
        _int(self, "n_phi", 100, 1_000_000)

    @property
    def cs(self) -> str:
        """Deprecated: :attr:`cs_definition`."""
        _deprecated("AnalysisSettings.cs is deprecated, use AnalysisSettings.cs_definition")
        return self.cs_definition


@dataclass(frozen=True, kw_only=True)
class Design:
    """A complete strain wave gear design; validated as a whole (SPEC.md §3 validity)."""

    name: str = "custom"
    gear: Gear = field(default_factory=Gear)
    tooth: Tooth = field(default_factory=Tooth)
    wave_generator: WaveGenerator = field(default_factory=WaveGenerator)
    analysis: AnalysisSettings = field(default_factory=AnalysisSettings)
    fillets: Fillets = field(default_factory=Fillets)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or len(self.name) > NAME_MAX_CHARS or not _NAME_RE.fullmatch(self.name):
            raise ParameterError("name", self.name, _NAME_ALLOWED)
        for fname, typ in (
            ("gear", Gear),
            ("tooth", Tooth),
            ("wave_generator", WaveGenerator),
            ("analysis", AnalysisSettings),
            ("fillets", Fillets),
        ):
            if not isinstance(getattr(self, fname), typ):
                raise ParameterError(fname, getattr(self, fname), f"a {typ.__name__}")
        bore_min = self.r_m - self.u0 - self.gear.rim_mm / 2
        if not bore_min > 0:
            raise ParameterError(
                "wave_generator.deflection_coeff", self.wave_generator.deflection_coeff,
                f"a deflection that leaves a bore: r_m - u0 - t/2 = {bore_min:.6g} mm must be > 0 "
                f"(r_m = {self.r_m:.6g} mm); reduce deflection_coeff or gear.rim_coeff, or add teeth",
            )  # fmt: skip
        a = self.analysis
        if a.n_phi * a.n_profile > MAX_PHI_X_PROFILE:
            raise ParameterError(
                "analysis.n_phi", a.n_phi,
                f"analysis.n_phi * analysis.n_profile <= {_short_count(MAX_PHI_X_PROFILE)} (here {a.n_phi} * {a.n_profile} = "
                f"{_short_count(a.n_phi * a.n_profile)}); the defaults are 1441 and 1200",
            )  # fmt: skip
        if self.gear.z_circ * a.n_profile > MAX_RING_SAMPLES:
            raise ParameterError(
                "analysis.n_profile", a.n_profile,
                f"gear.z_circ * analysis.n_profile <= {_short_count(MAX_RING_SAMPLES)} (here {self.gear.z_circ} * {a.n_profile} "
                f"= {_short_count(self.gear.z_circ * a.n_profile)}); use n_profile <= {MAX_RING_SAMPLES // self.gear.z_circ}",
            )  # fmt: skip
        for label, tooth in (("tooth", self.tooth), ("analysis.cs_tooth", self.analysis.cs_tooth)):
            if tooth is None:
                continue
            bad = dca_violations(self.geometry(tooth), r_m=self.r_m, z=self.gear.z_flex)
            if bad:
                fname, why = bad[0]
                raise ParameterError(f"{label}.{fname}", getattr(tooth, fname), why)
        if self.fillets.fs_root > 0:
            fit = root_fillet(self.geometry(), self.r_m, self.gear.z_flex, self.fillets.fs_root * self.m)
            if isinstance(fit, str):
                raise ParameterError("fillets.fs_root", self.fillets.fs_root, fit)

    # Derived quantities every later stage uses (SPEC.md §1, §3).
    @property
    def m(self) -> float:
        return self.gear.module_mm

    @property
    def u0(self) -> float:
        """Radial deflection at the major axis, mm."""
        return self.wave_generator.deflection_coeff * self.gear.module_mm

    @property
    def h_a(self) -> float:
        return self.tooth.addendum * self.m

    @property
    def h_f(self) -> float:
        return (self.tooth.addendum + self.tooth.clearance) * self.m

    @property
    def y_p(self) -> float:
        """Neutral line to pitch line, h_f + t/2, mm."""
        return self.h_f + self.gear.rim_mm / 2

    @property
    def r_m(self) -> float:
        """Radius of the undeformed neutral circle, r1 − y_p, mm."""
        return self.gear.r1 - self.y_p

    def geometry(self, tooth: Tooth | None = None) -> DcaGeometry:
        """Closed-form DCA geometry of ``tooth`` (default: the flexspline tooth) on this gear."""
        t = self.tooth if tooth is None else tooth
        m = self.m
        h_a = t.addendum * m
        h_f = (t.addendum + t.clearance) * m
        return dca_geometry(
            m=m, h_a=h_a, h_f=h_f, h_t=t.line_height * m, rho_a=t.rho_convex * m,
            rho_f=t.rho_concave * m, delta=math.radians(t.profile_angle_deg),
            s_p=t.pitch_thickness * m, k=t.line_position, y_p=h_f + self.gear.rim_mm / 2,
        )  # fmt: skip

    def with_(self, **changes: Any) -> Design:
        """A copy with dotted-path changes, e.g. ``with_(**{"tooth.addendum": 0.6})``."""
        parts: dict[str, dict[str, Any]] = {}
        top: dict[str, Any] = {}
        cs_tooth: dict[str, Any] = {}
        for key, value in changes.items():
            head, _, rest = key.partition(".")
            if head == "analysis" and rest.startswith("cs_tooth."):
                cs_tooth[rest.partition(".")[2]] = value
            elif rest:
                parts.setdefault(head, {})[rest] = value
            else:
                top[key] = value
        if cs_tooth:  # starts from the CS tooth, or from the FS tooth where the CS has none of its own
            sub = parts.setdefault("analysis", {})
            base = sub.get("cs_tooth", self.analysis.cs_tooth)
            base = self.tooth if base is None else base
            if not isinstance(base, Tooth):
                raise ParameterError("analysis.cs_tooth", base, "a Tooth or None")
            sub["cs_tooth"] = _replace_checked(base, cs_tooth, "analysis.cs_tooth")
        for head, sub in parts.items():
            if head not in _SECTIONS:
                raise ParameterError(head, sub, "one of " + ", ".join(_SECTIONS))
            sub = _new_keys(type(getattr(self, head)), sub, head)
            top[head] = _replace_checked(getattr(self, head), sub, head)
        return _replace_checked(self, top, "design")

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (None entries dropped, so it is also valid TOML)."""
        return _drop_none(asdict(self))


def _replace_checked(obj: Any, changes: dict[str, Any], where: str) -> Any:
    names = {f.name for f in fields(obj)}
    for key in changes:
        if key not in names:
            raise ParameterError(f"{where}.{key}", changes[key], "a known key: " + ", ".join(sorted(names)))
    try:
        return replace(obj, **changes)
    except ParameterError as err:
        raise _renamed(err, getattr(type(obj), "_section", where), where) from err.__cause__


def _drop_none(d: dict[str, Any]) -> dict[str, Any]:
    return {k: (_drop_none(v) if isinstance(v, dict) else v) for k, v in d.items() if v is not None}


# --------------------------------------------------------------------------- (de)serialisation
_SECTIONS: dict[str, type] = {
    "gear": Gear,
    "tooth": Tooth,
    "wave_generator": WaveGenerator,
    "analysis": AnalysisSettings,
    "fillets": Fillets,
}


def _build(cls: type, data: Any, where: str, what: str = "key") -> Any:
    if not isinstance(data, dict):
        raise ParameterError(where, data, "a table of keys")
    data = _new_keys(cls, data, where, what)
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ParameterError(f"{where}.{unknown[0]}", data[unknown[0]], "a known key: " + ", ".join(sorted(names)))
    kwargs = dict(data)
    if cls is AnalysisSettings and "cs_tooth" in kwargs:
        kwargs["cs_tooth"] = _build(Tooth, kwargs["cs_tooth"], "analysis.cs_tooth", what)
    try:
        return cls(**kwargs)
    except ParameterError as err:
        raise _renamed(err, getattr(cls, "_section"), where) from err.__cause__  # noqa: B009


def design_from_dict(data: dict[str, Any]) -> Design:
    """Build a :class:`Design` from a nested dict; unknown keys raise ParameterError.  An old key
    name (``gear.rim``, ``wave_generator.deflection``) loads with a :class:`SwgcadDeprecationWarning`."""
    return _design_from_dict(data, "key")


def _design_from_dict(data: dict[str, Any], what: str) -> Design:
    if not isinstance(data, dict):
        raise ParameterError("design", data, "a table with gear, tooth, wave_generator, analysis")
    allowed = {"name", *_SECTIONS}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ParameterError(unknown[0], data[unknown[0]], "a known key: " + ", ".join(sorted(allowed)))
    kwargs: dict[str, Any] = {k: _build(cls, data[k], k, what) for k, cls in _SECTIONS.items() if k in data}
    if "name" in data:
        kwargs["name"] = data["name"]
    return Design(**kwargs)


def load_design(path: str | Path) -> Design:
    """Read a design from a ``.toml`` or ``.json`` file (at most :data:`MAX_PARAMS_FILE_BYTES`)."""
    p = check_path(path, "params file")
    if p.suffix.lower() not in (".toml", ".json"):
        raise ParameterError("params file", str(p), "a .toml or .json file")
    try:
        with open(p, "rb") as f:  # bounded read: a symlink to /dev/zero must not hang
            raw = f.read(MAX_PARAMS_FILE_BYTES + 1)
    except OSError as err:
        raise ParameterError("params file", str(p), f"a readable file ({err.strerror or err})") from err
    if len(raw) > MAX_PARAMS_FILE_BYTES:
        raise ParameterError("params file", str(p), f"a design file of at most {MAX_PARAMS_FILE_BYTES} bytes")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ParameterError("params file", str(p), f"a UTF-8 text file ({err.reason} at byte {err.start})") from err
    kind = p.suffix[1:].upper()
    try:
        data = tomllib.loads(text) if kind == "TOML" else json.loads(text)
    except RecursionError as err:
        raise ParameterError("params file", str(p), f"valid {kind} nested at most a few levels deep") from err
    except ValueError as err:  # TOMLDecodeError, JSONDecodeError, an integer literal beyond 4300 digits
        why = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ParameterError("params file", str(p), f"valid {kind} ({why})") from err
    try:
        return _design_from_dict(data, f"{kind} key")
    except RecursionError as err:  # pragma: no cover - the parsers refuse deeper nesting first
        raise ParameterError("params file", str(p), f"valid {kind} nested at most a few levels deep") from err


def dumps_toml(design: Design) -> str:
    import tomli_w

    return tomli_w.dumps(design.to_dict())


def dumps_json(design: Design) -> str:
    return json.dumps(design.to_dict(), indent=2) + "\n"


def save_design(design: Design, path: str | Path) -> Path:
    """Write ``design`` as TOML or JSON (by suffix), atomically."""
    from ._io import write_text_atomic

    if not isinstance(design, Design):
        raise ParameterError("design", design, "a Design")
    p = check_path(path, "params file")
    if p.suffix.lower() == ".toml":
        text = dumps_toml(design)
    elif p.suffix.lower() == ".json":
        text = dumps_json(design)
    else:
        raise ParameterError("params file", str(p), "a .toml or .json file")
    write_text_atomic(p, text)
    return p


# --------------------------------------------------------------------------- presets
def _paper(name: str, **tooth_and_wg: float) -> Design:
    wg: dict[str, Any] = {"deflection_coeff": tooth_and_wg.pop("deflection_coeff")}
    return Design(name=name, tooth=Tooth(**tooth_and_wg), wave_generator=WaveGenerator(**wg))


PRESETS: dict[str, Design] = {
    # The seed's table (§2.2); SPEC.md §1 defaults for everything the seed does not give.
    "paper-initial": _paper(
        "paper-initial", addendum=0.65, deflection_coeff=1.0, rho_convex=1.4, rho_concave=1.8,
        line_height=0.14, profile_angle_deg=11.0,
    ),
    "paper-optimized": _paper(
        "paper-optimized", addendum=0.619, deflection_coeff=0.9987, rho_convex=1.4562,
        rho_concave=1.786, line_height=0.1404, profile_angle_deg=10.999,
    ),
}  # fmt: skip


def __getattr__(name: str) -> Any:
    if name == "Analysis":  # the old name of AnalysisSettings
        _deprecated("swgcad.params.Analysis is deprecated, use AnalysisSettings")
        return AnalysisSettings
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def preset(name: str) -> Design:
    """A built-in design by name (``paper-initial``, ``paper-optimized``)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ParameterError("preset", name, "one of " + ", ".join(PRESETS)) from None
