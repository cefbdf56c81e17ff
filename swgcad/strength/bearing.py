"""The wave generator's bearing: its load from the tooth loads, its L10 life and the torque that
life rates (issue 14 §5 and §6).

Load.  The circular spline pushes each loaded FS tooth along its contact normal −n_k with the load
F_k of the load sharing (:mod:`swgcad.strength.loadshare`).  The part of it along the tooth's axis
ŷ1 — the normal of the deformed neutral curve, on which the tooth stands (SPEC.md §4) — presses the
thin rim onto the WG bearing under the tooth; the part along the curve goes round the rim as the
shear that carries the torque to the output.  So each lobe's teeth load the bearing with

    R_lobe(ψ) = | Σ_{k on the lobe} F_k·(n_k·ŷ1,k)·(−ŷ1,k) |        (N, the vector sum in S2)

The rim's own spring-back onto the cam is added along the major axis, estimated by the thin ring
under two opposite point loads, 2·w0·E·I/((π/4 − 2/π)·r_m³), I = b·t³/12 (Roark): 3.9 N for the
size-20 class design, against 235 N from the teeth at its 40 N·m.  Left out, stated: friction,
the balls' centrifugal load, the bearing's clearance, its race's bending into the WG's shape and
a rotation factor for the load turning with the inner ring (README).

Life.  ISO 281's basic rating life L10 = (C/P)³·10⁶ revolutions holds for a radial load P and one
load zone.  Each lobe is taken to load the bearing as a radial load R_lobe loads a standard one;
the two lobes make two load zones, so every raceway point and every ball is loaded twice per
revolution of the rings relative to the load, and the life is half: L10 = (C/P)³·10⁶/2 relative
revolutions, with P the cube mean of R_lobe over the WG angles and both lobes (ISO 281's mean load
of a varying load).  The load turns with the cam, the inner ring; the outer ring goes with the FS,
which turns back at n/i with the CS fixed: the rings turn relative to each other at n·z2/z1.
Hours = revolutions/(60·n·z2/z1).

Rated torque.  The largest T whose L10 is at least the required life at the input speed n, by
false position (Illinois) on T from the secant through no torque and the load sharing's own
torque (R grows with T about in proportion: every tooth load grows with the wind-up, and teeth
that close take their share, measured slightly faster than proportional for the size-20 class);
5–7 evaluations of R(T) to 1e-9, each a capped load-sharing solve.  Harmonic
Drive sets its catalogue rated torque this way, at the rated speed and a WG bearing life of L10 =
7 000 h (CSF) or 10 000 h (CSG) (README, ``CATALOGUE_CSF_20_100``).

Load rating.  C from the bearing's catalogue: the caller's, or a thin-section deep-groove bearing
of ISO dimension series 18 from :data:`BEARINGS` (URB's catalogue figures), by default the largest
that fits the FS bore (:func:`wg_bearing`).  A flexible WG bearing is of that section; its ring is
bent into the WG's shape, which its catalogue C does not see (left out, stated).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..geometry._frozen import freeze
from ..params import Design, real_number
from .loadshare import E_STEEL_MPA, CappedLoads, LoadSharing

__all__ = ["BearingLife", "Bearing", "BEARINGS", "lobe_loads", "relative_speed_rpm", "rim_spring_back_N",
           "bearing_life", "bearing_rated_torque", "life_rated_torque", "life_curve", "fs_bore_mm", "wg_bearing", "wg_bearing_rating",
           "wg_bearing_lines", "RATED_SPEED_RPM", "RATED_LIFE_H"]  # fmt: skip

LIFE_EXPONENT = 3.0  # ball bearings (ISO 281)
ZONES_PER_REVOLUTION = 2  # the WG's two lobes


def _checked(ls: LoadSharing) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    if not isinstance(ls, LoadSharing):
        raise ParameterError(
            "load_sharing", type(ls).__name__, "a LoadSharing (swgcad.strength.loadshare.load_sharing)"
        )
    if ls.wg_push is None or ls.lobe is None:
        raise ParameterError("load_sharing", "without contact directions",
                             "a LoadSharing from load_sharing(), which records wg_push and lobe")  # fmt: skip
    return ls.wg_push, ls.lobe


def lobe_loads(design: Design, ls: LoadSharing, torque_Nm: float | None = None) -> NDArray[np.float64]:
    """R_lobe (W, 2), N: each WG lobe's load on the bearing at every WG angle of the load sharing
    ``ls`` of ``design`` (module docstring), the rim's spring-back included, at ``torque_Nm``
    (default: the load sharing's own torque; same flanks)."""
    push, lobe = _checked(ls)
    F = ls.load_N if torque_Nm is None else ls.loads_at(torque_Nm)
    back = np.array([0.0, -rim_spring_back_N(design, ls.settings.get("E_MPa", E_STEEL_MPA))])
    on0 = lobe == 0
    return np.stack([np.linalg.norm(np.einsum("wk,wkc->wc", np.where(on, F, 0.0), push) + back, axis=-1)
                     for on in (on0, ~on0)], axis=1)  # fmt: skip


class _EquivalentLoad:
    """P(T) = the cube mean of :func:`lobe_loads` at T ≥ 0 on the load sharing's flanks, for the
    rating's root finding: only the teeth that can carry load up to a cap
    (:meth:`~.loadshare.LoadSharing.capped`; a torque above it raises the cap), each lobe's
    vector sum a bincount (the same numbers as ``_equivalent(lobe_loads(…))``, tests/test_bearing.py)."""

    def __init__(self, design: Design, ls: LoadSharing) -> None:
        self.push, self.lobe = _checked(ls)
        self.ls = ls
        self.n = 2 * ls.gap_mm.shape[0]
        self.back = rim_spring_back_N(design, ls.settings.get("E_MPa", E_STEEL_MPA))
        self.sign = 1.0 if ls.torque_Nm >= 0 else -1.0
        self.capped: CappedLoads | None = None

    def _sum(self, F: NDArray[np.float64], bins: NDArray[np.intp], px: NDArray[np.float64],
             py: NDArray[np.float64]) -> float:  # fmt: skip
        Rx = np.bincount(bins, F * px, minlength=self.n)
        Ry = np.bincount(bins, F * py, minlength=self.n) - self.back
        return float(np.mean(np.hypot(Rx, Ry) ** LIFE_EXPONENT) ** (1 / LIFE_EXPONENT))

    def of_own_loads(self) -> float:
        """P at the load sharing's own torque, from its loads."""
        F = self.ls.load_N
        rows, cols = np.nonzero(F > 0)
        return self._sum(F[rows, cols], 2 * rows + self.lobe[rows, cols], self.push[rows, cols, 0],
                         self.push[rows, cols, 1])  # fmt: skip

    def raise_cap(self, cap_Nm: float) -> None:
        """Keep the teeth that can carry load up to ``cap_Nm`` (if above the cap held)."""
        if self.capped is None or cap_Nm > self.capped.cap_Nm:
            self.capped = cl = self.ls.capped(self.sign * cap_Nm)
            self.bins = 2 * cl.rows + self.lobe[cl.rows, cl.cols]
            self.px, self.py = self.push[cl.rows, cl.cols, 0], self.push[cl.rows, cl.cols, 1]

    def __call__(self, T: float) -> float:
        if self.capped is None or T > self.capped.cap_Nm:
            self.raise_cap(2.0 * T)
        assert self.capped is not None  # raise_cap set it
        return self._sum(self.capped.loads(T), self.bins, self.px, self.py)


def relative_speed_rpm(design: Design, n_rpm: float) -> float:
    """The speed of the bearing's rings relative to each other, n·z2/z1 (CS fixed, rpm)."""
    n = real_number(n_rpm, "n_rpm", 0.0, 1e6, lo_open=True)
    return n * design.gear.z_circ / design.gear.z_flex


def rim_spring_back_N(design: Design, E_MPa: float) -> float:
    """The force that holds the undeformed rim on the cam, for two point loads on a thin ring:
    2·w0·E·I/(0.1488·r_m³), I = b·t³/12 (Roark, ring under two opposite loads), N."""
    g = design.gear
    E = real_number(E_MPa, "E_MPa", 0.0, 1e7, lo_open=True)
    inertia = g.face_width_mm * g.rim_mm**3 / 12
    return 2 * design.u0 * E * inertia / ((math.pi / 4 - 2 / math.pi) * design.r_m**3)


@dataclass(frozen=True)
class BearingLife:
    """The WG bearing's load and life at one output torque and input speed.

    torque_Nm, n_rpm : the operating point (input speed, rpm)
    C_N : the basic dynamic load rating used
    lobe_loads_N : (W, 2) R_lobe at each WG angle and lobe
    P_N : the equivalent load, the cube mean of R_lobe
    max_lobe_load_N : the largest R_lobe
    l10_revolutions : relative revolutions, (C/P)³·10⁶/2
    l10_hours : at n·z2/z1 (inf at zero load)
    settings : everything that produced it
    """

    torque_Nm: float
    n_rpm: float
    C_N: float
    lobe_loads_N: NDArray[np.float64]
    P_N: float
    max_lobe_load_N: float
    l10_revolutions: float
    l10_hours: float
    settings: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        freeze(self)

    def as_dict(self) -> dict[str, Any]:
        return {"torque_Nm": self.torque_Nm, "n_rpm": self.n_rpm, "C_N": self.C_N, "P_N": self.P_N,
                "max_lobe_load_N": self.max_lobe_load_N, "l10_revolutions": self.l10_revolutions,
                "l10_hours": self.l10_hours, **self.settings}  # fmt: skip


def _rating(C_N: float) -> float:
    return real_number(C_N, "C_N", 0.0, 1e9, lo_open=True)


def _equivalent(R: NDArray[np.float64]) -> float:
    return float(np.mean(R**LIFE_EXPONENT) ** (1 / LIFE_EXPONENT))


def _revolutions(C: float, P: float) -> float:
    return math.inf if P == 0 else (C / P) ** LIFE_EXPONENT * 1e6 / ZONES_PER_REVOLUTION


def bearing_life(
    design: Design, ls: LoadSharing, C_N: float, n_rpm: float, torque_Nm: float | None = None
) -> BearingLife:
    """The WG bearing's L10 life (module docstring) at ``torque_Nm`` (default: the load sharing's)
    and the input speed ``n_rpm``, for a bearing of dynamic load rating ``C_N``.  ``ls`` is the
    load sharing of ``design`` — over one tooth phase period (``psi_span="pitch"``) its WG angles
    are every phase the teeth pass through, so the cube mean is the revolution's."""
    C = _rating(C_N)
    n_rel = relative_speed_rpm(design, n_rpm)
    T = abs(ls.torque_Nm) if torque_Nm is None else real_number(torque_Nm, "torque_Nm", -1e9, 1e9)
    R = lobe_loads(design, ls, None if torque_Nm is None else abs(T) * (1 if ls.torque_Nm >= 0 else -1))
    P = _equivalent(R)
    revs = _revolutions(C, P)
    hours = revs / (60 * n_rel)
    settings = _settings(design, ls, C, n_rpm, n_rel)
    return BearingLife(abs(T), float(n_rpm), C, R, P, float(R.max()), revs, hours, settings)


def _settings(design: Design, ls: LoadSharing, C: float, n_rpm: float, n_rel: float) -> dict[str, Any]:
    return {
        "bearing_model": "each lobe a radial load of the tooth loads' curve-normal parts; two load zones per "
        "relative revolution, L10 = (C/P)^3 10^6 / 2 (swgcad.strength.bearing)",
        "bearing_C_N": C,
        "bearing_P": "cube mean over the WG angles and both lobes",
        "bearing_relative_speed_rpm": n_rel,
        "bearing_input_speed_rpm": float(n_rpm),
        "bearing_psi_span": ls.settings.get("psi_span"),
        "bearing_n_psi": len(ls.psi),
        "rim_spring_back_N": rim_spring_back_N(design, ls.settings.get("E_MPa", E_STEEL_MPA)),
    }


def life_curve(design: Design, ls: LoadSharing, C_N: float, n_rpm: float, torques_Nm: Any) -> NDArray[np.float64]:
    """L10 hours of the WG bearing at each output torque in ``torques_Nm`` (≥ 0, the load
    sharing's flanks), at ``n_rpm``: the points of the life curve (the report's figure)."""
    C = _rating(C_N)
    n_rel = relative_speed_rpm(design, n_rpm)
    sign = 1.0 if ls.torque_Nm >= 0 else -1.0
    T = np.asarray(torques_Nm, dtype=float)
    if T.ndim != 1 or not np.all(np.isfinite(T)) or np.any(T < 0):
        raise ParameterError("torques_Nm", torques_Nm, "a 1-D array of finite torques >= 0 N·m")
    P = [_equivalent(lobe_loads(design, ls, sign * t)) for t in T]
    return np.array([_revolutions(C, p) / (60 * n_rel) for p in P])


def life_rated_torque(design: Design, ls: LoadSharing, C_N: float, n_rpm: float, life_hours: float,
                      *, rtol: float = 1e-9) -> float:  # fmt: skip
    """The largest output torque (N·m) whose WG bearing L10 is at least ``life_hours`` at
    ``n_rpm``: false position on T to ``rtol``, the end below the root returned, so its life is ≥ the
    requirement; 0 where the rim's spring-back alone leaves a shorter life.  The number alone,
    for the optimizer's criterion; :func:`bearing_rated_torque` adds the life there."""
    C = _rating(C_N)
    L = real_number(life_hours, "life_hours", 0.0, 1e9, lo_open=True)
    n_rel = relative_speed_rpm(design, n_rpm)
    tol = real_number(rtol, "rtol", 1e-15, 0.1)
    # the equivalent load the life allows: (C/P)³·10⁶/2 = L·60·n_rel
    # (less 1e-12 of it, so that the life at the torque returned, summed in another order by
    # bearing_life, is still ≥ the requirement)
    P_allowed = C * (1e6 / (ZONES_PER_REVOLUTION * L * 60 * n_rel)) ** (1 / LIFE_EXPONENT) * (1 - 1e-12)

    # R = |spring-back| for every lobe at no torque; at the load sharing's own torque, its loads
    P0 = _equivalent(np.full(2, rim_spring_back_N(design, ls.settings.get("E_MPa", E_STEEL_MPA))))
    if P0 > P_allowed:
        return 0.0
    P = _EquivalentLoad(design, ls)
    T_b = abs(ls.torque_Nm)
    P_b = P.of_own_loads() if T_b > 0 else P0
    if not P_b > P0:
        T_b = 1.0
        P_b = P(T_b)
    # false position (Illinois) on f(T) = P(T) − P_allowed, f(0) < 0: R is nearly linear in T, so
    # the secant through (0, P0) and (T_b, P_b) lands within a few per cent; the bracket is
    # widened from there until it holds, and its end with f ≤ 0 returned (life ≥ the requirement)
    guess = (P_allowed - P0) / (P_b - P0) * T_b if P_b > P0 else T_b
    guess = max(guess, 1e-9 * max(T_b, 1.0))  # > 0: P0 = P_allowed exactly would leave the widening at 0
    P.raise_cap(1.25 * guess)
    lo, f_lo = 0.0, P0 - P_allowed
    hi, f_hi = guess, P(guess) - P_allowed
    while f_hi <= 0:  # widen by the secant (at least by a tenth) until the root is bracketed
        step = (hi - lo) * -f_hi / (f_hi - f_lo) if f_hi > f_lo else hi
        lo, f_lo = hi, f_hi
        hi = hi + max(step * 1.05, 0.1 * hi)
        if hi > 1e12:  # pragma: no cover - R grows with T once a tooth is loaded
            raise ParameterError("design", "no bearing load", "a design whose teeth load the WG")
        f_hi = P(hi) - P_allowed
    side = 0
    while hi - lo > tol * hi:
        t = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        if not lo < t < hi:
            t = 0.5 * (lo + hi)
        f_t = P(t) - P_allowed
        if f_t <= 0:
            lo, f_lo = t, f_t
            if side == -1:
                f_hi *= 0.5  # Illinois: halve the stale end's value
            side = -1
        else:
            hi, f_hi = t, f_t
            if side == 1:
                f_lo *= 0.5
            side = 1
        if f_t == 0:
            break
    return lo


def bearing_rated_torque(design: Design, ls: LoadSharing, C_N: float, n_rpm: float, life_hours: float,
                         *, rtol: float = 1e-9) -> tuple[float, BearingLife]:  # fmt: skip
    """The largest output torque whose WG bearing L10 is at least ``life_hours`` at ``n_rpm``
    (:func:`life_rated_torque`), and the life there.  HD's catalogue basis is L10 = 7 000 h at
    2 000 rpm for the CSF series.  Where the rim's spring-back alone leaves a shorter life, no
    torque meets it: 0 is returned with the life at no torque (below the requirement;
    :func:`wg_bearing_rating` says so)."""
    T = life_rated_torque(design, ls, C_N, n_rpm, life_hours, rtol=rtol)
    sign = 1.0 if ls.torque_Nm >= 0 else -1.0
    return T, bearing_life(design, ls, C_N, n_rpm, sign * T)


# --------------------------------------------------------------------------- catalogue bearings
@dataclass(frozen=True)
class Bearing:
    """A catalogue ball bearing: bore d, outer diameter D, width B (mm), basic dynamic and static
    radial load ratings C and C0 (N), and where the figures come from."""

    name: str
    d_mm: float
    D_mm: float
    B_mm: float
    C_N: float
    C0_N: float
    source: str

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "d_mm": self.d_mm, "D_mm": self.D_mm, "B_mm": self.B_mm, "C_N": self.C_N,
                "C0_N": self.C0_N, "source": self.source}  # fmt: skip


_URB = ("URB Group, Rolling Bearings General Catalogue v.14_2017, deep groove ball bearings, series 618 "
        "(as extracted in the public repository ArtemFilin1990/Mar, www.anadolurulman.com.tr.md); 61808 and 61815 from "
        "their P5 rows, 61820, 61821, 61826 and 61828 from their MAP5 rows (the same boundary dimensions)")  # fmt: skip
# d, D, B mm; C, C0 kN — ISO dimension series 18, the thin section a flexible WG bearing is built on
_SERIES_18 = {
    "61800": (10, 19, 5, 1.7, 0.83), "61801": (12, 21, 5, 1.8, 0.95), "61802": (15, 24, 5, 2.0, 1.25),
    "61803": (17, 26, 5, 2.2, 1.4), "61805": (25, 37, 7, 4.35, 2.6), "61806": (30, 42, 7, 4.4, 2.9),
    "61807": (35, 47, 7, 4.0, 3.25), "61808": (40, 52, 7, 4.5, 4.05), "61809": (45, 58, 7, 6.4, 5.6), "61810": (50, 65, 7, 6.8, 6.3),
    "61811": (55, 72, 9, 9.0, 8.5), "61812": (60, 78, 10, 8.7, 6.7), "61813": (65, 85, 10, 12.2, 12.0),
    "61814": (70, 90, 10, 12.5, 10.0), "61815": (75, 95, 10, 12.8, 12.1), "61816": (80, 100, 10, 12.9, 13.7), "61817": (85, 110, 13, 19.3, 20.0),
    "61818": (90, 115, 13, 19.6, 20.4), "61820": (100, 125, 13, 19.6, 21.2), "61821": (105, 130, 13, 20.8, 19.0),
    "61822": (110, 140, 16, 28.1, 29.0), "61824": (120, 150, 16, 29.1, 32.5), "61826": (130, 165, 18, 38.0, 43.0),
    "61828": (140, 175, 18, 39.0, 46.0),
    "61830": (150, 190, 20, 48.8, 61.0), "61832": (160, 200, 20, 52.0, 62.0), "61838": (190, 240, 24, 74.1, 92.0),
}  # fmt: skip
BEARINGS: dict[str, Bearing] = {
    k: Bearing(k, float(d), float(D), float(B), 1e3 * C, 1e3 * C0, _URB) for k, (d, D, B, C, C0) in _SERIES_18.items()
}
"""Thin-section deep-groove ball bearings of ISO dimension series 18 (61800 … 61838), URB's figures."""


def fs_bore_mm(design: Design) -> float:
    """The undeformed FS bore diameter, 2·(r_m − t/2), mm: where the WG bearing's outer ring sits."""
    return 2 * design.r_m - design.gear.rim_mm


def wg_bearing(design: Design, name: str = "auto") -> Bearing:
    """The WG bearing: ``name`` from :data:`BEARINGS`, or ``"auto"``: the series-18 bearing of the
    largest outer diameter that fits the FS bore (D ≤ 2·(r_m − t/2)).  A real WG bearing fills the
    bore; a catalogue drive's own bearing is made for it and rates differently (pass its C)."""
    bore = fs_bore_mm(design)
    if name == "auto":
        fits = [b for b in BEARINGS.values() if b.D_mm <= bore]
        if not fits:
            raise ParameterError("bearing", name, f"a bearing for an FS bore of {bore:.4g} mm: the smallest in the "
                                 f"table has D = {min(b.D_mm for b in BEARINGS.values()):g} mm; give its C")  # fmt: skip
        return max(fits, key=lambda b: b.D_mm)
    if not isinstance(name, str) or name not in BEARINGS:
        raise ParameterError("bearing", name, f"auto or one of {', '.join(BEARINGS)}")
    b = BEARINGS[name]
    if b.D_mm > bore:
        raise ParameterError("bearing", name, f"a bearing that fits the FS bore of {bore:.4g} mm ({name} has "
                             f"D = {b.D_mm:g} mm)")  # fmt: skip
    return b


BORE_FILL_WARN = 0.9
"""Below this outer diameter / FS bore the report says the table's bearing is smaller than the bore
allows (a WG bearing fills the bore)."""
RATED_SPEED_RPM = 2000.0
"""HD's rated input speed, at which its catalogue rates the WG bearing's life (the default speed)."""
RATED_LIFE_H = 7000.0
"""HD's CSF-series WG bearing life at the rated torque and speed, L10 hours (L50 35 000 h)."""


def wg_bearing_rating(design: Design, ls: LoadSharing, *, bearing: str = "auto", C_N: float | None = None,
                      n_rpm: float | None = None, life_hours: float = RATED_LIFE_H,
                      curve: bool = True) -> dict[str, Any]:  # fmt: skip
    """The WG bearing at the load sharing's torque and the torque its life rates, as one record:
    the bearing (``bearing`` from :func:`wg_bearing`, or a catalogue rating ``C_N`` of your own,
    which wins), its life at ``ls``'s torque and speed ``n_rpm`` (default :data:`RATED_SPEED_RPM`),
    and the largest torque whose L10 is ``life_hours`` (default :data:`RATED_LIFE_H`); with
    ``curve`` the life at 41 torques up to twice that (the report's figure), else None."""
    if C_N is None:
        b = wg_bearing(design, bearing)
        C, about = b.C_N, {**b.as_dict(), "chosen": bearing}
    else:
        if bearing not in ("auto", "given"):
            raise ParameterError("bearing", bearing, "auto (or left out) with a load rating C_N of your own")
        C = _rating(C_N)
        about = {"name": "given", "C_N": C, "source": "the caller's catalogue rating", "chosen": "given"}
    n = RATED_SPEED_RPM if n_rpm is None else real_number(n_rpm, "n_rpm", 0.0, 1e6, lo_open=True)
    L = real_number(life_hours, "life_hours", 0.0, 1e9, lo_open=True)
    life = bearing_life(design, ls, C, n)
    T, at_rated = bearing_rated_torque(design, ls, C, n, L)
    # ISO 76's static factor C0/P0 with P0 = the largest lobe load (a radial load): where a catalogue C0 is known
    s0 = about["C0_N"] / at_rated.max_lobe_load_N if "C0_N" in about else None
    top = max(2.0 * T, 1.5 * abs(ls.torque_Nm), 1.0)
    curve_T = np.geomspace(top / 100, top, 41)
    points = {"torques_Nm": curve_T, "l10_hours": life_curve(design, ls, C, n, curve_T)} if curve else None
    return {"bearing": about, "fs_bore_mm": fs_bore_mm(design), "n_rpm": n, "speed_given": n_rpm is not None,
            "life_required_h": L, "life": life.as_dict(), "rated_torque_Nm": T, "P_at_rated_N": at_rated.P_N,
            "life_at_rated_h": at_rated.l10_hours, "meets_life": bool(at_rated.l10_hours >= L),
            "static_factor_at_rated": s0, "life_curve": points}  # fmt: skip


def wg_bearing_lines(rec: dict[str, Any]) -> list[str]:
    """The report's lines for a :func:`wg_bearing_rating` record."""
    b, life = rec["bearing"], rec["life"]
    if b["name"] == "given":
        what = f"C {b['C_N'] / 1e3:.4g} kN (given)"
    else:
        how = (f"the largest series-18 bearing in the {rec['fs_bore_mm']:.4g} mm FS bore" if b.get("chosen") == "auto"
               else f"as asked, in the {rec['fs_bore_mm']:.4g} mm FS bore")  # fmt: skip
        fill = b["D_mm"] / rec["fs_bore_mm"]
        if fill < BORE_FILL_WARN:  # a real WG bearing fills the bore: this one rates the drive low
            how += f"; it fills only {fill:.0%} of the bore: give your bearing's C (--bearing-c-n)"
        what = f"{b['name']} ({b['d_mm']:g}×{b['D_mm']:g}×{b['B_mm']:g} mm, C {b['C_N'] / 1e3:.3g} kN; {how})"
    speed = f"{rec['n_rpm']:g} rpm" + ("" if rec["speed_given"] else " (the catalogue's rated speed)")
    hours = "infinite" if math.isinf(life["l10_hours"]) else f"{life['l10_hours']:.4g} h"
    out = [
        f"WG bearing {what}: at {life['torque_Nm']:g} N·m each lobe loads it with {life['P_N']:.4g} N (cube mean, "
        f"max {life['max_lobe_load_N']:.4g} N), L10 {hours} at {speed}",
    ]
    if rec["meets_life"]:
        s0 = rec["static_factor_at_rated"]
        out.append(f"rated torque of the WG bearing (L10 {rec['life_required_h']:g} h at {rec['n_rpm']:g} rpm): "
                   f"{rec['rated_torque_Nm']:.4g} N·m" + ("" if s0 is None else f", static factor C0/P0 {s0:.3g} there"))  # fmt: skip
    else:
        out.append(f"rated torque of the WG bearing: 0 N·m — the rim's spring-back alone leaves L10 "
                   f"{rec['life_at_rated_h']:.4g} h, below the {rec['life_required_h']:g} h asked")  # fmt: skip
    return out
