"""A reduced tooth-root strength model fitted to the FE, for the optimization loop (issue 14 §7).

Model.  k (MPa per N/mm), the FE root stress of :func:`~.fe.tooth_fe` at the pitch point per unit
line load.  The FE's peak lies on the fillet (or the root land beside it) for most designs and on
the concave arc above it for a small fillet under a long concave arc, so the model has a branch for
each (:data:`BRANCHES`), each a Lewis/Heywood power law at that segment's Lewis section
(:func:`root_sections`: thickness s, the load line's height h above it, the local radius ρ, the
profile angle δ and the section's height y above the root circle, lengths ÷ m):

    ln(k_b·m) = c0 + c1·ln h + c2·ln s + c3·ln ρ + c4·δ + c5·y,      k = max_b k_b · exp(r(z))

fitted to the FE's largest σ_1 on that segment; r is a thin-plate-spline interpolant of the
remaining log residual over the seven inputs z (the six :data:`FIT_BOUNDS` variables and the
fillet's log), exact on the fit sample.  The fit (:mod:`~.reduced_fit`): a seeded sample over the
optimizer's bounds, each design with its automatic root fillet and two random smaller ones
(35–100 %), fillets ≥ ``rho_min``; rim/m and z are those of the base (paper-optimized: rim 2 m,
z 160) and ν = 0.29.  Its measured errors on fresh samples are in the record of
:data:`REDUCED_MODEL` and in the tests; outside the fit domain (:func:`in_fit_domain`) the model
extrapolates and the rating says so.

Load sharing.  The root's rated torque is the torque at which the load sharing first puts the
largest load the root takes at S_min on a tooth (exact inverse,
:meth:`~.loadshare.LoadSharing.torque_at_max_load`; the loads grow more slowly than the torque as
teeth close).  The largest tooth load has no cheap proxy that holds: the envelope CS's
zero-clearance zone collapses from ~55 teeth to 2–6 across the space, and the log-linear proxy of
F_max per N·m at 1 N·m fitted here errs by ~64 % rms and scales linearly; :class:`ReducedStrength`
uses the load sharing itself by default (``load="exact"``, ~2 ms on the optimizer's clearance
grid).  The rim (Goodman, steady shear) and the root (Goodman and first-cycle yield) ratings are
closed forms of :mod:`~.fatigue` and :mod:`~.rating`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..geometry._frozen import deep_frozen
from ..params import FILLET_MIN, Design, real_number
from .materials import Material, material

__all__ = [
    "FIT_BOUNDS",
    "REDUCED_MODEL",
    "ReducedModel",
    "RootFeatures",
    "ReducedStrength",
    "root_features",
    "reduced_root_stress",
    "reduced_max_load_per_Nm",
    "reduced_rated_torque",
    "reduced_rating",
    "ReducedRating",
    "BRANCHES",
    "K_TERMS",
    "RootSection",
    "root_sections",
    "branch_stresses",
    "residual_inputs",
    "in_fit_domain",
    "MODEL_FILE",
]

# the optimizer's default design space (swgcad.optimize.search.VARIABLES, which strength may not
# import — tests/test_reduced_strength.py checks the two agree): name -> (section.field, bounds)
FIT_BOUNDS: dict[str, tuple[str, tuple[float, float]]] = {
    "addendum": ("tooth.addendum", (0.50, 0.80)),
    "deflection_coeff": ("wave_generator.deflection_coeff", (0.90, 1.10)),
    "rho_convex": ("tooth.rho_convex", (1.00, 2.00)),
    "rho_concave": ("tooth.rho_concave", (1.20, 2.40)),
    "line_height": ("tooth.line_height", (0.00, 0.30)),
    "profile_angle_deg": ("tooth.profile_angle_deg", (6.0, 16.0)),
}
_N_SECTION = 48  # points on the concave arc and on the fillet searched for the Lewis section


# --------------------------------------------------------------------------- features
@dataclass(frozen=True)
class RootFeatures:
    """Non-dimensional geometry of the loaded FS tooth (lengths ÷ m), S1 frame (SPEC §2–3).

    s_F : tooth thickness at the Lewis critical section (the root point, on the concave arc or
        the fillet, maximising (y_w − y)/x², i.e. where the inscribed constant-strength parabola
        touches), ÷ m
    h_F : height of the load line's intersection with the tooth axis (y_w, load at the pitch
        point along −n1) above that section, ÷ m
    rho_F : root fillet radius ÷ m
    rim : rim thickness under the root (``gear.rim_coeff``)
    delta_rad : profile angle δ (the load's inclination to the tooth's tangential direction)
    y_F : height of the section above the root circle, ÷ m
    """

    s_F: float
    h_F: float
    rho_F: float
    rim: float
    delta_rad: float
    y_F: float

    def as_dict(self) -> dict[str, float]:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def _root_candidates(design: Design, fillet_coeff: float | None):
    """(fillet coefficient, δ, y_w, ((x, y, ρ) on the fillet, (x, y, ρ) on the concave arc)): the
    candidate section points (S1, mm) of each root segment and the height y_w at which the load
    line at the pitch point crosses the tooth axis."""
    from .._dca import root_fillet

    g = design.geometry()
    m = design.m
    c = design.fillets.fs_root if fillet_coeff is None else fillet_coeff
    # one check for both load paths (the exact one builds the filleted design, which refuses less)
    if isinstance(c, bool) or not isinstance(c, (int, float)) or not (math.isfinite(c) and c >= FILLET_MIN):
        raise ParameterError("fillets.fs_root", c, f"a root fillet of at least {FILLET_MIN} × m for the tooth-root "
                             "stress (a sharp corner's stress is singular); use --fillets auto")  # fmt: skip
    fit = root_fillet(g, design.r_m, design.gear.z_flex, c * m)
    if isinstance(fit, str):
        raise ParameterError("fillets.fs_root", c, fit)
    d = g.delta
    # the load at the pitch point (y = y_p on the straight line), along −n1 = −(cos δ, sin δ)
    x_L = g.B[0] - (g.B[1] - design.y_p) * math.tan(d)
    y_w = design.y_p - x_L * math.tan(d)
    # the concave arc from C down to the fillet, and the fillet
    th = np.linspace(d, fit.theta, _N_SECTION)
    cx = g.O_f[0] - g.rho_f * np.cos(th)
    cy = g.O_f[1] - g.rho_f * np.sin(th)
    P = np.asarray(fit.center)
    a0 = math.atan2(fit.on_flank[1] - P[1], fit.on_flank[0] - P[0])
    a1 = math.atan2(fit.on_root[1] - P[1], fit.on_root[0] - P[0])
    sweep = (a1 - a0 + math.pi) % (2 * math.pi) - math.pi
    a = a0 + sweep * np.linspace(0.0, 1.0, _N_SECTION)
    fx = P[0] + fit.radius * np.cos(a)
    fy = P[1] + fit.radius * np.sin(a)
    return c, d, y_w, ((fx, fy, fit.radius), (cx, cy, g.rho_f))


def _lewis_point(x: NDArray[np.float64], y: NDArray[np.float64], y_w: float) -> int | None:
    """Index of the Lewis section among the points (x, y) below the load line's height y_w: the
    one maximising (y_w − y)/x² (where the inscribed constant-strength parabola touches); None
    if no point lies below it."""
    ok = (y < y_w) & (x > 0)
    if not ok.any():
        return None
    return int(np.argmax(np.where(ok, (y_w - y) / np.where(ok, x * x, 1.0), -np.inf)))


def root_features(design: Design, fillet_coeff: float | None = None) -> RootFeatures:
    """The :class:`RootFeatures` of ``design``, with its own root fillet (``fillets.fs_root``) or
    ``fillet_coeff`` (× m) instead.  Closed form, a few µs; raises ParameterError for no fillet
    (a sharp root's stress is singular) or one that does not fit the tooth space."""
    c, d, y_w, ((fx, fy, _), (cx, cy, _)) = _root_candidates(design, fillet_coeff)
    m = design.m
    x = np.concatenate([cx, fx])
    y = np.concatenate([cy, fy])
    k = _lewis_point(x, y, y_w)
    if k is None:
        raise ParameterError("design", design.name, "a tooth whose root lies below the load line at the pitch point")
    y_root = design.geometry().D[1]  # the root circle's height on the tooth axis (≈, r_m ≫ m)
    return RootFeatures(2 * x[k] / m, (y_w - y[k]) / m, c, design.gear.rim_coeff, d, (y[k] - y_root) / m)


# --------------------------------------------------------------------------- the fitted model
BRANCHES = ("fillet", "concave")
"""The two places the FE root stress peaks: the fillet (or the root land next to it) and the
concave arc above it (a small fillet under a long concave arc)."""
K_TERMS = ("1", "ln h", "ln s", "ln rho", "delta", "y")
"""The terms of each branch's power law, in the order of its coefficients."""


@dataclass(frozen=True)
class RootSection:
    """The Lewis section of one branch (lengths ÷ m): thickness s, the load line's height h above
    it, the local radius ρ (the fillet's or the concave arc's), the profile angle δ (rad) and the
    section's height y above the root circle."""

    s: float
    h: float
    rho: float
    delta: float
    y: float

    def terms(self) -> list[float]:
        return [1.0, math.log(self.h), math.log(self.s), math.log(self.rho), self.delta, self.y]


def root_sections(design: Design, fillet_coeff: float | None = None) -> dict[str, RootSection | None]:
    """The Lewis section of each :data:`BRANCHES` branch (the point of that segment maximising
    (y_w − y)/x², as :func:`root_features` over both), None where the segment lies wholly above the
    load line.  Closed form; the same refusals as :func:`root_features`."""
    c, d, y_w, pts = _root_candidates(design, fillet_coeff)
    m = design.m
    y_root = design.geometry().D[1]
    out: dict[str, RootSection | None] = {}
    for name, (x, y, rho) in zip(BRANCHES, pts):
        k = _lewis_point(x, y, y_w)
        out[name] = None if k is None else RootSection(2 * x[k] / m, (y_w - y[k]) / m, rho / m, d, (y[k] - y_root) / m)
    return out


@dataclass(frozen=True)
class ReducedModel:
    """Coefficients of the reduced root-stress model and the record of their fit (module docstring).

    branches : per :data:`BRANCHES` branch, the coefficients of :data:`K_TERMS` in
        ln(k_branch·m) = Σ c_i·term_i
    z_lo, z_hi : bounds that scale the residual's seven inputs (the six FIT_BOUNDS variables,
        profile angle ÷ 10°, and ln of the fillet coefficient) to [0, 1]
    centers, residuals : the fit sample's scaled inputs and its log residuals
        ln(k_FE / k_branches), interpolated by a thin-plate spline (degree-1 polynomial, no
        smoothing): the correction is exact on the fit sample and its error is measured on fresh ones
    f_coeffs : (7,) of ln(F_max·r_m/1000) = f0 + Σ f_i·x_i: the load-sharing proxy
    rho_min : the smallest fillet coefficient in the fit sample (below it the model extrapolates)
    record : date, base design, sample size, seed, refine, residuals (per cent)
    """

    branches: Mapping[str, tuple[float, ...]]
    z_lo: tuple[float, ...]
    z_hi: tuple[float, ...]
    centers: tuple[tuple[float, ...], ...]
    residuals: tuple[float, ...]
    f_coeffs: tuple[float, ...]
    rho_min: float
    record: Mapping[str, Any] = field(default_factory=dict)

    @cached_property
    def frozen_record(self) -> Mapping[str, Any]:
        """``record``, deeply read-only, made once: what every rating's settings carry."""
        return deep_frozen(self.record)

    @cached_property
    def fillet_z_max(self) -> float:
        """The largest scaled fillet input of the fit sample (the fit domain's upper fillet)."""
        return max(p[6] for p in self.centers)

    def as_dict(self) -> dict[str, Any]:
        return {"branches": {k: list(v) for k, v in self.branches.items()}, "z_lo": list(self.z_lo),
                "z_hi": list(self.z_hi), "centers": [list(c) for c in self.centers],
                "residuals": list(self.residuals), "f_coeffs": list(self.f_coeffs), "rho_min": self.rho_min,
                "record": dict(self.record)}  # fmt: skip

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ReducedModel:
        return cls({k: tuple(map(float, v)) for k, v in d["branches"].items()}, tuple(map(float, d["z_lo"])),
                   tuple(map(float, d["z_hi"])), tuple(tuple(map(float, c)) for c in d["centers"]),
                   tuple(map(float, d["residuals"])), tuple(map(float, d["f_coeffs"])), float(d["rho_min"]),
                   dict(d["record"]))  # fmt: skip


MODEL_FILE = Path(__file__).with_name("reduced_model.json")


def _load_model() -> ReducedModel:
    return ReducedModel.from_dict(json.loads(MODEL_FILE.read_text(encoding="utf-8")))


REDUCED_MODEL = _load_model()
"""The fitted reduced model (module docstring), read from ``reduced_model.json``; refit with
:func:`swgcad.strength.reduced_fit.fit_reduced_model` (its record says how).  Normal use never
runs the FE."""


def _variables(design: Design) -> list[float]:
    """The six FIT_BOUNDS variables of ``design`` (profile angle ÷ 10°)."""
    t, w = design.tooth, design.wave_generator
    return [t.addendum, w.deflection_coeff, t.rho_convex, t.rho_concave, t.line_height, t.profile_angle_deg / 10]


def residual_inputs(design: Design, fillet_coeff: float, model: ReducedModel) -> NDArray[np.float64]:
    """The residual interpolant's scaled inputs for ``design`` with root fillet ``fillet_coeff``."""
    z = np.array([*_variables(design), math.log(fillet_coeff)])
    return (z - np.asarray(model.z_lo)) / (np.asarray(model.z_hi) - np.asarray(model.z_lo))


_RBF: dict[int, tuple[ReducedModel, Any]] = {}
_RBF_KEEP = 4


def _residual(model: ReducedModel, z: NDArray[np.float64]) -> float:
    """The thin-plate-spline residual at scaled inputs ``z`` (built once per model, ~10 ms)."""
    hit = _RBF.get(id(model))
    if hit is None or hit[0] is not model:
        from scipy.interpolate import RBFInterpolator

        rbf = RBFInterpolator(np.asarray(model.centers), np.asarray(model.residuals),
                              kernel="thin_plate_spline", degree=1)  # fmt: skip
        while len(_RBF) >= _RBF_KEEP:  # a few models at a time (the fitted one and a test's variants)
            del _RBF[next(iter(_RBF))]
        hit = _RBF[id(model)] = (model, rbf)
    return float(hit[1](z[None, :])[0])


def branch_stresses(design: Design, fillet_coeff: float | None = None,
                    model: ReducedModel | None = None) -> dict[str, float]:  # fmt: skip
    """k of each branch alone (MPa per N/mm, before the residual correction; 0 where the branch
    has no section)."""
    model = REDUCED_MODEL if model is None else model
    out = {}
    for name, sec in root_sections(design, fillet_coeff).items():
        out[name] = 0.0 if sec is None else math.exp(float(np.dot(model.branches[name], sec.terms()))) / design.m
    return out


# --------------------------------------------------------------------------- evaluation
def reduced_root_stress(
    design: Design, fillet_coeff: float | None = None, model: ReducedModel = REDUCED_MODEL
) -> float:
    """k, MPa per N/mm: the reduced FE root stress at the pitch point (module docstring), for the
    design's own root fillet or ``fillet_coeff`` (× m): the larger branch, corrected by the
    residual interpolant.  ~0.1 ms; no FE."""
    base = max(branch_stresses(design, fillet_coeff, model).values())
    if not base > 0:
        raise ParameterError("design", design.name, "a tooth whose root lies below the load line at the pitch point")
    c = design.fillets.fs_root if fillet_coeff is None else fillet_coeff
    return base * math.exp(_residual(model, residual_inputs(design, c, model)))


def in_fit_domain(design: Design, fillet_coeff: float | None = None, model: ReducedModel = REDUCED_MODEL) -> bool:
    """Whether ``design`` lies in the reduced model's fit domain: the FIT_BOUNDS box and a root
    fillet between ``model.rho_min`` and the largest of the fit sample (× m); outside it the model
    extrapolates.  Not checked: rim/m, z and ν, which the fit held at the base's (rim 2 m, z 160,
    0.29); measured off them: +2.9 % at rim 1.2 m, +0.2 % at 3.0 m, +0.5 % at z 100."""
    c = design.fillets.fs_root if fillet_coeff is None else real_number(
        fillet_coeff, "fillet_coeff", 0.0, 1e3, lo_open=True)  # fmt: skip
    if not c > 0:
        raise ParameterError("fillets.fs_root", c, "a root fillet > 0 (use --fillets auto)")
    z = residual_inputs(design, c, model)
    return bool(c >= model.rho_min and z[6] <= model.fillet_z_max + 1e-9 and np.all(z[:6] >= -1e-9)
                and np.all(z[:6] <= 1 + 1e-9))  # fmt: skip


def reduced_max_load_per_Nm(design: Design, model: ReducedModel = REDUCED_MODEL) -> float:
    """The load-sharing proxy: the largest tooth load per N·m of output torque, N/(N·m), from a
    log-linear fit in the six design variables.  Its error is large (``model.record``
    ``f_residual_*``): the loaded zone of the envelope CS collapses from ~55 to 2–6 teeth across
    the space; prefer ``load="exact"`` in :class:`ReducedStrength`."""
    f = model.f_coeffs
    return math.exp(f[0] + sum(ci * xi for ci, xi in zip(f[1:], _variables(design)))) * 1000 / design.r_m


def _exact_load_sharing(design: Design, mat: Material, n_psi: int, grid: Any = None) -> Any:
    from ..meshing.cs import cs_curve
    from .loadshare import load_sharing

    cs = cs_curve(design) if grid is None else grid.cs
    return load_sharing(design, 1.0, n_psi=n_psi, E_MPa=mat.E_MPa, cs=cs, psi_span="pitch", grid=grid)


@dataclass(frozen=True)
class ReducedRating:
    """The reduced rating: rated torques of the rim and the tooth root (N·m), the lower one, and
    the numbers behind them.  ``F_max_per_Nm``: the largest tooth load per N·m at the root's rated
    torque (with ``load="exact"`` the secant, below its value at 1 N·m where teeth close under
    load; with the proxy, its linear value)."""

    torque_Nm: float
    rim_Nm: float
    root_Nm: float
    k_MPa_per_N_per_mm: float
    F_max_per_Nm: float
    sigma_b_max_MPa: float
    sigma_b_min_MPa: float
    limited_by: str
    settings: Mapping[str, Any] = field(default_factory=dict)
    load_sharing: Any = field(default=None, repr=False, compare=False)  # load="exact": at 1 N·m, over the phases


def _rim_extremes(design: Design, mat: Material) -> tuple[float, float]:
    """σ_b at the major and the minor axis, MPa: exact curvature, plane-strain modulus, as
    :func:`~.rim.rim_bending` (whose extremes lie on the axes by symmetry)."""
    from ..meshing.kinematics import kinematics
    from .rim import curvature

    dk = curvature(kinematics(design).curve, np.array([0.0, 0.5 * math.pi])) - 1.0 / design.r_m
    c = mat.E_plane_strain_MPa * design.gear.rim_mm / 2
    return float(c * dk[0]), float(c * dk[1])


def reduced_rating(design: Design, mat: Material | str = "4340", s_min: float = 1.5, *,
                   fillet_coeff: float | None = None, load: str = "proxy", n_psi: int = 12,
                   model: ReducedModel = REDUCED_MODEL, grid: Any = None) -> ReducedRating:  # fmt: skip
    """The drive's rated torque, the lower of the rim (:func:`~.fatigue.rated_torque`, Goodman,
    steady shear) and the tooth root (:func:`~.rating.tooth_root_rating`, Goodman and
    first-cycle yield), both in closed form instead of bisection; k from
    :func:`reduced_root_stress`; the root's torque from the largest tooth load it takes, by
    :func:`reduced_max_load_per_Nm` (``load="proxy"``, linear, µs) or by the load sharing itself
    at ``n_psi`` WG angles over one phase period, exactly inverted (``load="exact"``), with the
    root stress of the fillet rated (``fillet_coeff``, else the design's own).

    The load sharing reads the clearance of the tooth as designed — the one the backlash sees:
    the teeth touch on their flanks, and a fillet assumed for the stress (``fillet_coeff``, an
    upper bound where it is the largest that fits the tooth space) does not move those contacts;
    where it would cut into the CS tip's path (3 of 11 random designs), the contact it made was
    not one the drive has.  ``grid``: that clearance, the design's
    :func:`~swgcad.analysis.backlash.flank_grid`, if already computed (the optimizer's objective
    passes the backlash's: the whole rating is then ~2 ms, ~0.2–0.6 s without)."""
    from .fatigue import endurance_limit

    mt = material(mat)
    s = real_number(s_min, "s_min", 1.0, 1e6, lo_open=True)
    if load not in ("proxy", "exact"):
        raise ParameterError("load", load, "proxy or exact")
    A, B = _rim_extremes(design, mt)  # σ_b,max (tension), σ_b,min
    S_e, S_u, S_y = endurance_limit(mt), mt.ultimate_MPa, mt.yield_MPa
    # rim: σ_a = (A − B)/2, σ_m,eq = √(σ_m² + 3τ²), Goodman σ_a/S_e + σ_m,eq/S_u = 1/s
    sa, sm = 0.5 * (A - B), 0.5 * (A + B)
    sm_eq = S_u * (1 / s - sa / S_e)
    t = design.gear.rim_mm
    rim = 0.0 if sm_eq < abs(sm) else math.sqrt((sm_eq * sm_eq - sm * sm) / 3) * 2 * math.pi * design.r_m**2 * t / 1000
    # root: σ_max = A + x, σ_min = B, x = k·F_max(T)/b; Goodman (no credit for σ_m < 0) and Langer
    k = reduced_root_stress(design, fillet_coeff, model)
    x1 = 2 * S_e / s - A + B  # Goodman while σ_m ≤ 0
    if x1 > -A - B:
        x1 = (2 / s - B * (1 / S_u - 1 / S_e)) / (1 / S_e + 1 / S_u) - A
    x_max = min(x1, S_y / s - A) if -B <= S_y / s else 0.0
    F_allow = max(x_max, 0.0) * design.gear.face_width_mm / k  # the largest tooth load at S_min, N
    ls = None
    if load == "proxy":
        F1 = reduced_max_load_per_Nm(design, model)
        root = F_allow / F1
    else:
        # the clearance of the tooth as designed (the backlash's one clearance), see the docstring
        ls = _exact_load_sharing(design, mt, n_psi, grid)
        root = ls.torque_at_max_load(F_allow) if F_allow > 0 else 0.0
        F1 = F_allow / root if root > 0 else ls.max_load_N  # the secant at the rated torque
    settings = {"model": "swgcad.strength.reduced", "load": load, "n_psi": n_psi if load == "exact" else None,
                "psi_span": "pitch" if load == "exact" else None,
                "n_grid": ls.settings["n_grid"] if ls is not None else None,
                "contact_on": "the tooth as designed (its own fillet)" if load == "exact" else None,
                "fillet_coeff": design.fillets.fs_root if fillet_coeff is None else fillet_coeff,
                "in_fit_domain": in_fit_domain(design, fillet_coeff, model), "fit": model.frozen_record}  # fmt: skip
    return ReducedRating(min(rim, root), rim, root, k, F1, A, B, "tooth root" if root < rim else "rim", settings, ls)


def reduced_rated_torque(design: Design, mat: Material | str = "4340", s_min: float = 1.5, **kwargs: Any) -> float:
    """The drive's reduced rated torque, N·m (:func:`reduced_rating`, same keywords)."""
    return reduced_rating(design, mat, s_min, **kwargs).torque_Nm


@dataclass(frozen=True)
class ReducedStrength:
    """The optimizer's strength criterion (``Objective(strength=…)``): a picklable callable
    design -> rated torque, N·m (:func:`reduced_rated_torque`).

    fillet : "design" (its own ``fillets.fs_root``; a sharp root raises ParameterError, which
        the optimizer penalises), "fit" (default: the design's own if > 0, else the largest root
        fillet that fits the tooth space — closed form; an upper bound of the automatic fillet,
        which also keeps a clearance margin to the CS) or a coefficient (× m, clamped to the
        largest that fits)
    load : "exact" (default, the load sharing at ``n_psi`` WG angles over one tooth phase period,
        2π/z2 or π/z2 for an odd z1: ~2 ms on the optimizer's clearance grid, ~0.2–0.6 s with
        the grid computed here) or "proxy" (µs, large error)
    bearing : the WG bearing whose L10 life also rates the drive, as ``swgcad strength`` does
        (:func:`~.bearing.life_rated_torque` on the same load sharing to 1e-6 of the torque,
        the number :func:`~.bearing.wg_bearing_rating` reports, without its record): "auto"
        (default: the largest series-18 bearing in the FS bore), a name of
        :data:`~.bearing.BEARINGS`, or "none" (the flexspline alone); with ``load="exact"`` only
    speed_rpm, bearing_life_h : the bearing's input speed and required L10 (HD's 2000 rpm, 7000 h)
    """

    mat: str = "4340"
    s_min: float = 1.5
    fillet: str | float = "fit"
    load: str = "exact"
    n_psi: int = 12
    bearing: str = "auto"
    speed_rpm: float = 2000.0
    bearing_life_h: float = 7000.0

    def __post_init__(self) -> None:
        from .bearing import BEARINGS

        if self.bearing not in ("auto", "none", *BEARINGS):
            raise ParameterError("bearing", self.bearing, "auto, none or a bearing of swgcad.strength.bearing.BEARINGS")
        if self.bearing != "none" and self.load != "exact":
            raise ParameterError("bearing", self.bearing, "none with load='proxy' (the bearing needs the load sharing)")
        real_number(self.speed_rpm, "speed_rpm", 0.0, 1e6, lo_open=True)
        real_number(self.bearing_life_h, "bearing_life_h", 0.0, 1e9, lo_open=True)

    def fillet_coeff(self, design: Design) -> float | None:
        if self.fillet == "design" or (self.fillet == "fit" and design.fillets.fs_root > 0):
            return None
        from ..analysis.fillets import _largest_fitting

        hi = 0.999 * _largest_fitting(design, rtol=1e-6) / design.m  # 0.999 of it: 1e-6 is ample
        return hi if self.fillet == "fit" else min(float(self.fillet), hi)

    def __call__(self, design: Design, grid: Any = None) -> float:
        """The rated torque of ``design``, N·m; ``grid``: its clearance
        (:func:`~swgcad.analysis.backlash.flank_grid`), if the caller has it (the optimizer's
        objective shares the backlash's), else computed here (~0.2–0.6 s)."""
        coeff = self.fillet_coeff(design)
        r = reduced_rating(design, self.mat, self.s_min, fillet_coeff=coeff, load=self.load, n_psi=self.n_psi,
                           grid=grid)  # fmt: skip
        if self.bearing == "none":
            return r.torque_Nm
        from .bearing import life_rated_torque, wg_bearing

        # the torque the bearing's life rates, as wg_bearing_rating's (tests), without its record
        C = wg_bearing(design, self.bearing).C_N
        life_T = life_rated_torque(design, r.load_sharing, C, self.speed_rpm, self.bearing_life_h, rtol=1e-6)
        return min(r.torque_Nm, life_T)

    def describe(self) -> dict[str, Any]:
        return {"criterion": "swgcad.strength.reduced.ReducedStrength", "material": self.mat, "s_min": self.s_min,
                "fillet": self.fillet, "load": self.load, "n_psi": self.n_psi, "bearing": self.bearing,
                "speed_rpm": self.speed_rpm, "bearing_life_h": self.bearing_life_h,
                "fit": REDUCED_MODEL.frozen_record}  # fmt: skip
