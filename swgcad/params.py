"""Design parameters: frozen, keyword-only, validated on construction (SPEC.md §1).

A bad value raises :class:`~swgcad.errors.ParameterError` naming the field, the value and the
allowed range.  Designs load from and save to TOML and JSON with an exact round trip.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from ._dca import DcaGeometry, dca_geometry, dca_violations
from .errors import ParameterError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "MAPPINGS",
    "WG_SHAPES",
    "CS_KINDS",
    "Gear",
    "Tooth",
    "WaveGenerator",
    "Analysis",
    "Design",
    "PRESETS",
    "preset",
    "load_design",
    "save_design",
    "design_from_dict",
]

MAPPINGS = ("distributed", "seed", "arc-length", "classical")
WG_SHAPES = ("cosine", "elliptical")
CS_KINDS = ("envelope", "dca")


# --------------------------------------------------------------------------- validation helpers
def _real(obj: Any, name: str, lo: float, hi: float, *, lo_open: bool = False, hi_open: bool = False) -> float:
    """Validate and coerce a real number in [lo, hi] (open ends where asked)."""
    value = getattr(obj, name)
    where = f"{type(obj).__name__.lower()}.{name}"
    lb = "(" if lo_open else "["
    rb = ")" if hi_open else "]"
    allowed = f"a finite number in {lb}{lo:g}, {hi:g}{rb}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(where, value, allowed)
    v = float(value)
    if not math.isfinite(v) or v < lo or v > hi or (lo_open and v == lo) or (hi_open and v == hi):
        raise ParameterError(where, value, allowed)
    object.__setattr__(obj, name, v)
    return v


def _int(obj: Any, name: str, lo: int, hi: int) -> int:
    value = getattr(obj, name)
    where = f"{type(obj).__name__.lower()}.{name}"
    allowed = f"a whole number in [{lo}, {hi}]"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(where, value, allowed)
    if isinstance(value, float) and not (math.isfinite(value) and value.is_integer()):
        raise ParameterError(where, value, allowed)
    v = int(value)
    if v < lo or v > hi:
        raise ParameterError(where, value, allowed)
    object.__setattr__(obj, name, v)
    return v


def _choice(obj: Any, name: str, choices: tuple[str, ...], *, optional: bool = False) -> None:
    value = getattr(obj, name)
    if optional and value is None:
        return
    if value not in choices:
        where = f"{type(obj).__name__.lower()}.{name}"
        raise ParameterError(where, value, "one of " + ", ".join(repr(c) for c in choices))


# --------------------------------------------------------------------------- the dataclasses
@dataclass(frozen=True, kw_only=True)
class Gear:
    """Gear pair: module, tooth counts, face width and flexspline rim (SPEC.md §1).

    Attributes
    ----------
    module_mm : module m, mm
    z_flex, z_circ : flexspline / circular spline tooth counts; z_circ − z_flex even and > 0
    face_width_mm : tooth face width b, mm
    rim : flexspline rim thickness coefficient t* (t = t*·m under the tooth root)
    """

    module_mm: float = 0.35
    z_flex: int = 160
    z_circ: int = 162
    face_width_mm: float = 10.0
    rim: float = 2.0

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
        _real(self, "rim", 0.0, 50.0, lo_open=True)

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
        return self.rim * self.module_mm


@dataclass(frozen=True, kw_only=True)
class Tooth:
    """Double-circular-arc tooth coefficients, all relative to the module (SPEC.md §1).

    ``pitch_thickness`` (s_p*) and ``line_position`` (k) are the two inputs the seed leaves
    out; the arc-centre offsets l_a, e_a, l_f, e_f follow from them (SPEC.md §3).
    """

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


@dataclass(frozen=True, kw_only=True)
class WaveGenerator:
    """Wave generator: radial deflection u0 = w*·m at the major axis and the cam shape.

    ``cosine`` is the seed's neutral curve r = r_m + u0·cos2φ1; ``elliptical`` a neutral curve
    offset from a true elliptical cam with the same major- and minor-axis deflection (SPEC.md §4).
    """

    deflection: float = 1.0
    shape: str = "cosine"

    def __post_init__(self) -> None:
        _real(self, "deflection", 0.0, 5.0, lo_open=True)
        _choice(self, "shape", WG_SHAPES)


@dataclass(frozen=True, kw_only=True)
class Analysis:
    """Settings of the solver and of the backlash definition (SPEC.md §4, §5, §7).

    Attributes
    ----------
    mapping : φ↔φ1 rule the flexspline moves under (SPEC.md §4)
    cs : circular spline the clearance is measured against: ``envelope`` or ``dca`` (SPEC.md §7)
    flank_allowance_um : normal offset of each CS flank, µm; positive = more clearance
    design_mapping, design_shape : mapping / WG shape the envelope CS is generated under
        (the design/evaluation split of SPEC.md §7); ``None`` = the same as the evaluation
    cs_tooth : coefficients of the ``dca`` CS tooth; ``None`` = the flexspline's
    n_profile : samples along the flank s ∈ [0, l3] for the conjugate solve
    n_phi : grid points over φ1 ∈ [−π/2, π/2] used to bracket the meshing-equation roots
    """

    mapping: str = "distributed"
    cs: str = "envelope"
    flank_allowance_um: float = 0.0
    design_mapping: str | None = None
    design_shape: str | None = None
    cs_tooth: Tooth | None = None
    n_profile: int = 1200
    n_phi: int = 1441

    def __post_init__(self) -> None:
        _choice(self, "mapping", MAPPINGS)
        _choice(self, "cs", CS_KINDS)
        _real(self, "flank_allowance_um", -1000.0, 1000.0)
        _choice(self, "design_mapping", MAPPINGS, optional=True)
        _choice(self, "design_shape", WG_SHAPES, optional=True)
        if self.cs_tooth is not None and not isinstance(self.cs_tooth, Tooth):
            raise ParameterError("analysis.cs_tooth", self.cs_tooth, "a Tooth or None")
        _int(self, "n_profile", 50, 200_000)
        _int(self, "n_phi", 100, 1_000_000)


@dataclass(frozen=True, kw_only=True)
class Design:
    """A complete strain wave gear design; validated as a whole (SPEC.md §3 validity)."""

    name: str = "custom"
    gear: Gear = field(default_factory=Gear)
    tooth: Tooth = field(default_factory=Tooth)
    wave_generator: WaveGenerator = field(default_factory=WaveGenerator)
    analysis: Analysis = field(default_factory=Analysis)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip() or any(c in self.name for c in '/\\:*?"<>|'):
            raise ParameterError("name", self.name, "a non-empty string usable as a file name")
        for fname, typ in (("gear", Gear), ("tooth", Tooth), ("wave_generator", WaveGenerator), ("analysis", Analysis)):
            if not isinstance(getattr(self, fname), typ):
                raise ParameterError(fname, getattr(self, fname), f"a {typ.__name__}")
        bore_min = self.r_m - self.u0 - self.gear.rim_mm / 2
        if not bore_min > 0:
            raise ParameterError(
                "wave_generator.deflection", self.wave_generator.deflection,
                f"a deflection that leaves a bore: r_m - u0 - t/2 = {bore_min:.6g} mm must be > 0 "
                f"(r_m = {self.r_m:.6g} mm); reduce deflection or rim, or add teeth",
            )  # fmt: skip
        a = self.analysis
        if a.n_phi * a.n_profile > 20_000_000:
            raise ParameterError(
                "analysis.n_phi", a.n_phi,
                f"n_phi * n_profile <= 2e7 (here {a.n_phi * a.n_profile:.3g}); the defaults are 1441 and 1200",
            )  # fmt: skip
        for label, tooth in (("tooth", self.tooth), ("analysis.cs_tooth", self.analysis.cs_tooth)):
            if tooth is None:
                continue
            bad = dca_violations(self.geometry(tooth), r_m=self.r_m, z=self.gear.z_flex)
            if bad:
                fname, why = bad[0]
                raise ParameterError(f"{label}.{fname}", getattr(tooth, fname), why)

    # Derived quantities every later stage uses (SPEC.md §1, §3).
    @property
    def m(self) -> float:
        return self.gear.module_mm

    @property
    def u0(self) -> float:
        """Radial deflection at the major axis, mm."""
        return self.wave_generator.deflection * self.gear.module_mm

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
        for key, value in changes.items():
            head, _, rest = key.partition(".")
            if rest:
                parts.setdefault(head, {})[rest] = value
            else:
                top[key] = value
        for head, sub in parts.items():
            if head not in ("gear", "tooth", "wave_generator", "analysis"):
                raise ParameterError(head, sub, "one of gear, tooth, wave_generator, analysis")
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
    return replace(obj, **changes)


def _drop_none(d: dict[str, Any]) -> dict[str, Any]:
    return {k: (_drop_none(v) if isinstance(v, dict) else v) for k, v in d.items() if v is not None}


# --------------------------------------------------------------------------- (de)serialisation
_SECTIONS: dict[str, type] = {"gear": Gear, "tooth": Tooth, "wave_generator": WaveGenerator, "analysis": Analysis}


def _build(cls: type, data: Any, where: str) -> Any:
    if not isinstance(data, dict):
        raise ParameterError(where, data, "a table of keys")
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(data) - names)
    if unknown:
        raise ParameterError(f"{where}.{unknown[0]}", data[unknown[0]], "a known key: " + ", ".join(sorted(names)))
    kwargs = dict(data)
    if cls is Analysis and "cs_tooth" in kwargs:
        kwargs["cs_tooth"] = _build(Tooth, kwargs["cs_tooth"], "analysis.cs_tooth")
    return cls(**kwargs)


def design_from_dict(data: dict[str, Any]) -> Design:
    """Build a :class:`Design` from a nested dict; unknown keys raise ParameterError."""
    if not isinstance(data, dict):
        raise ParameterError("design", data, "a table with gear, tooth, wave_generator, analysis")
    allowed = {"name", *_SECTIONS}
    unknown = sorted(set(data) - allowed)
    if unknown:
        raise ParameterError(unknown[0], data[unknown[0]], "a known key: " + ", ".join(sorted(allowed)))
    kwargs: dict[str, Any] = {k: _build(cls, data[k], k) for k, cls in _SECTIONS.items() if k in data}
    if "name" in data:
        kwargs["name"] = data["name"]
    return Design(**kwargs)


def load_design(path: str | Path) -> Design:
    """Read a design from a ``.toml`` or ``.json`` file."""
    p = Path(path)
    if p.suffix.lower() not in (".toml", ".json"):
        raise ParameterError("params file", str(p), "a .toml or .json file")
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as err:
        raise ParameterError("params file", str(p), f"a readable file ({err.strerror})") from err
    except UnicodeDecodeError as err:
        raise ParameterError("params file", str(p), f"a UTF-8 text file ({err.reason} at byte {err.start})") from err
    try:
        data = tomllib.loads(text) if p.suffix.lower() == ".toml" else json.loads(text)
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as err:
        raise ParameterError("params file", str(p), f"valid {p.suffix[1:].upper()} ({err})") from err
    return design_from_dict(data)


def dumps_toml(design: Design) -> str:
    import tomli_w

    return tomli_w.dumps(design.to_dict())


def dumps_json(design: Design) -> str:
    return json.dumps(design.to_dict(), indent=2) + "\n"


def save_design(design: Design, path: str | Path) -> Path:
    """Write ``design`` as TOML or JSON (by suffix), atomically."""
    from ._io import write_text_atomic

    p = Path(path)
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
    wg = {"deflection": tooth_and_wg.pop("deflection")}
    return Design(name=name, tooth=Tooth(**tooth_and_wg), wave_generator=WaveGenerator(**wg))


PRESETS: dict[str, Design] = {
    # The seed's table (§2.2); SPEC.md §1 defaults for everything the seed does not give.
    "paper-initial": _paper(
        "paper-initial", addendum=0.65, deflection=1.0, rho_convex=1.4, rho_concave=1.8,
        line_height=0.14, profile_angle_deg=11.0,
    ),
    "paper-optimized": _paper(
        "paper-optimized", addendum=0.619, deflection=0.9987, rho_convex=1.4562,
        rho_concave=1.786, line_height=0.1404, profile_angle_deg=10.999,
    ),
}  # fmt: skip


def preset(name: str) -> Design:
    """A built-in design by name (``paper-initial``, ``paper-optimized``)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ParameterError("preset", name, "one of " + ", ".join(PRESETS)) from None
