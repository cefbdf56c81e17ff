"""Wave-generator kinematics of the flexspline tooth (SPEC.md §2, §4).

The wave generator is held fixed (inversion).  A tooth with undeformed angle φ from the WG
major axis sits at polar angle φ1 on the deformed neutral curve r(φ1); the circular spline has
turned by φ2 = (z1/z2)·φ.  Everything is vectorised over arrays of φ1 (rad).

The neutral curve is stored as an even cosine series r(φ1) = Σ c_k·cos(2kφ1): the seed's cosine
wave generator is the two-term series (r_m, u0); the elliptical cam is the offset of a true
ellipse, expanded to machine precision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ConvergenceError, ParameterError
from ..geometry._frozen import freeze
from ..geometry.frames import apply_pose, rotate_cw
from ..params import MAPPINGS, WG_SHAPES, Design, MappingName, WgShape

__all__ = ["NeutralCurve", "Kinematics", "Angles", "kinematics", "check_choice", "as_mapping", "as_wg_shape"]


def check_choice(field: str, value: object, allowed: tuple[str, ...]) -> str:
    """``value`` if it is one of ``allowed``, else a :class:`ParameterError` naming ``field``, the
    value and the allowed names (a misspelt option is never reinterpreted, STYLE.md habit 3)."""
    if not isinstance(value, str) or value not in allowed:
        raise ParameterError(field, value, "one of " + ", ".join(repr(c) for c in allowed))
    return value


def as_mapping(value: object, field: str = "mapping") -> MappingName:
    """``value`` as a :data:`~swgcad.params.MappingName`, else a :class:`ParameterError`."""
    return cast(MappingName, check_choice(field, value, MAPPINGS))


def as_wg_shape(value: object, field: str = "wave_generator.shape") -> WgShape:
    """``value`` as a :data:`~swgcad.params.WgShape`, else a :class:`ParameterError`."""
    return cast(WgShape, check_choice(field, value, WG_SHAPES))


_GL_X, _GL_W = np.polynomial.legendre.leggauss(32)
_GL8_X, _GL8_W = np.polynomial.legendre.leggauss(8)


@dataclass(frozen=True)
class NeutralCurve:
    """Deformed neutral curve r(φ1) = Σ_k coeffs[k]·cos(2kφ1), mm."""

    coeffs: tuple[float, ...]
    shape: WgShape

    def __post_init__(self) -> None:
        check_choice("NeutralCurve.shape", self.shape, WG_SHAPES)

    @classmethod
    def cosine(cls, r_m: float, u0: float) -> NeutralCurve:
        """The seed's r = r_m + u0·cos2φ1 (SPEC.md §4)."""
        return cls((r_m, u0), "cosine")

    @classmethod
    def elliptical(cls, r_m: float, u0: float, offset: float, n: int = 256) -> NeutralCurve:
        """Offset, by ``offset`` (mm), of a true elliptical cam whose offset passes through
        r_m + u0 on the major axis and r_m − u0 on the minor axis.

        ``offset`` is the distance from the cam (bore) to the neutral line, t/2.
        """
        a = r_m + u0 - offset
        b = r_m - u0 - offset
        if b <= 0:
            raise ParameterError("wave_generator.deflection_coeff", u0, "u0 smaller than the bore radius")
        phi1 = np.pi * np.arange(n) / n  # one period of r (period π)
        tau = np.arctan2(a * np.sin(phi1), b * np.cos(phi1))

        def polar(t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
            ct, st = np.cos(t), np.sin(t)
            q = np.hypot(b * ct, a * st)
            x = a * ct + offset * b * ct / q
            y = b * st + offset * a * st / q
            return np.arctan2(y, x), np.hypot(x, y)

        for _ in range(60):
            ang, _r = polar(tau)
            err = np.angle(np.exp(1j * (ang - phi1)))
            h = 1e-7
            dang = (polar(tau + h)[0] - polar(tau - h)[0]) / (2 * h)
            tau = tau - err / dang
            if np.max(np.abs(err)) < 1e-15:
                break
        else:  # pragma: no cover - the map is monotone and smooth; Newton converges in a few steps
            raise ConvergenceError("elliptical neutral curve: polar inversion did not converge")
        r = polar(tau)[1]
        spec = np.fft.rfft(r) / n
        c = 2.0 * spec.real[: n // 2]
        c[0] /= 2.0
        keep = np.nonzero(np.abs(c) > 1e-14 * r_m)[0]  # the rest is FFT rounding noise
        c = c[: keep[-1] + 1]
        return cls(tuple(float(v) for v in c), "elliptical")

    def _k(self) -> NDArray[np.float64]:
        return 2.0 * np.arange(len(self.coeffs), dtype=float)

    def r(self, phi1: ArrayLike) -> NDArray[np.float64]:
        phi1 = np.asarray(phi1, dtype=float)
        if len(self.coeffs) == 2:
            return self.coeffs[0] + self.coeffs[1] * np.cos(2 * phi1)
        return np.cos(np.multiply.outer(phi1, self._k())) @ np.asarray(self.coeffs)

    def dr(self, phi1: ArrayLike) -> NDArray[np.float64]:
        phi1 = np.asarray(phi1, dtype=float)
        if len(self.coeffs) == 2:
            return -2 * self.coeffs[1] * np.sin(2 * phi1)
        k = self._k()
        return -np.sin(np.multiply.outer(phi1, k)) @ (k * np.asarray(self.coeffs))

    def d2r(self, phi1: ArrayLike) -> NDArray[np.float64]:
        phi1 = np.asarray(phi1, dtype=float)
        if len(self.coeffs) == 2:
            return -4 * self.coeffs[1] * np.cos(2 * phi1)
        k = self._k()
        return -np.cos(np.multiply.outer(phi1, k)) @ (k * k * np.asarray(self.coeffs))

    def jet(self, phi1: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(r, r', r'') at φ1 together, the cosines and sines taken once (as :meth:`r`,
        :meth:`dr`, :meth:`d2r`)."""
        phi1 = np.asarray(phi1, dtype=float)
        if len(self.coeffs) == 2:
            c, s = np.cos(2 * phi1), np.sin(2 * phi1)
            a1 = self.coeffs[1]
            return self.coeffs[0] + a1 * c, -2 * a1 * s, -4 * a1 * c
        k = self._k()
        arg = np.multiply.outer(phi1, k)
        C, S = np.cos(arg), np.sin(arg)
        a = np.asarray(self.coeffs)
        return C @ a, -S @ (k * a), -C @ (k * k * a)

    def speed(self, phi1: ArrayLike) -> NDArray[np.float64]:
        """dS/dφ1 = √(r² + r'²), mm/rad."""
        return np.hypot(self.r(phi1), self.dr(phi1))

    def arc_length(self, phi1: ArrayLike) -> NDArray[np.float64]:
        """S(φ1) = ∫₀^φ1 √(r² + r'²) dφ1 (mm), 32-point Gauss–Legendre (exact to rounding
        for these analytic curves)."""
        phi1 = np.asarray(phi1, dtype=float)
        if phi1.ndim == 1 and phi1.size > 256 and np.all(np.diff(phi1) > 0):
            # a sorted grid: integrate interval by interval (8 nodes each) and accumulate
            edges = np.concatenate([[min(0.0, phi1[0])], phi1]) if phi1[0] > 0 else phi1
            a, b = edges[:-1], edges[1:]
            mid, half = 0.5 * (a + b), 0.5 * (b - a)
            part = (self.speed(mid[:, None] + half[:, None] * _GL8_X) @ _GL8_W) * half
            S = np.concatenate([[0.0], np.cumsum(part)])
            # S is now relative to edges[0]; shift so that S(0) = 0
            S0 = float(self.arc_length(np.array(edges[0])))
            S = S + S0
            return S[1:] if phi1[0] > 0 else S
        half = 0.5 * phi1[..., None]
        nodes = half * (_GL_X + 1.0)
        return (self.speed(nodes) @ _GL_W) * half[..., 0]


@dataclass(frozen=True)
class Angles:
    """Kinematic angles at an array of φ1 (SPEC.md §4, §5); all (N,) ndarrays.

    r, dr, d2r : neutral radius and its derivatives, mm
    phi, phi2 : undeformed tooth angle φ and CS rotation φ2 = (z1/z2)·φ, rad
    gamma, mu, beta : γ = φ1 − φ2, μ = atan(−r'/r), β = γ + μ, rad
    dgamma, dmu, dbeta : derivatives with respect to φ1
    a, b : the meshing-equation coefficients of SPEC.md §5, mm
    """

    phi1: NDArray[np.float64]
    r: NDArray[np.float64]
    dr: NDArray[np.float64]
    phi: NDArray[np.float64]
    phi2: NDArray[np.float64]
    gamma: NDArray[np.float64]
    mu: NDArray[np.float64]
    beta: NDArray[np.float64]
    dgamma: NDArray[np.float64]
    dmu: NDArray[np.float64]
    dbeta: NDArray[np.float64]
    a: NDArray[np.float64]
    b: NDArray[np.float64]

    def __post_init__(self) -> None:
        freeze(self)  # read-only arrays and settings: a result is a value


@dataclass(frozen=True)
class Kinematics:
    """Flexspline tooth kinematics for one design, mapping and WG shape (SPEC.md §4).

    Build with :func:`kinematics`.
    """

    curve: NeutralCurve
    mapping: MappingName
    r_m: float
    u0: float
    z1: int
    z2: int

    def __post_init__(self) -> None:
        check_choice("Kinematics.mapping", self.mapping, MAPPINGS)

    @property
    def ratio(self) -> float:
        return self.z1 / self.z2

    @cached_property
    def quarter_length(self) -> float:
        """S(π/2), the neutral-curve length of one quadrant, mm."""
        return float(self.curve.arc_length(np.array(math.pi / 2)))

    @property
    def elongation_per_quarter(self) -> float:
        """S(π/2) − r_m·π/2: the neutral-curve elongation over a quadrant, mm."""
        return self.quarter_length - self.r_m * math.pi / 2

    @property
    def l_w(self) -> float:
        """The seed's per-tooth elongation l_w = (S(π/2) − r_m·π/2)/(z1/4 + 1), mm."""
        return self.elongation_per_quarter / (self.z1 / 4 + 1)

    # ---------------------------------------------------------------- φ ↔ φ1
    def _classical_phi(self, phi1: NDArray[np.float64]) -> NDArray[np.float64]:
        e = self.u0 / (2 * self.r_m)
        phi = phi1.copy()
        for _ in range(50):
            step = (phi - e * np.sin(2 * phi) - phi1) / (1 - 2 * e * np.cos(2 * phi))
            phi -= step
            if np.max(np.abs(step), initial=0.0) < 1e-15:
                break
        return phi

    def phi(self, phi1: ArrayLike) -> NDArray[np.float64]:
        """Undeformed tooth angle φ(φ1), rad."""
        phi1 = np.asarray(phi1, dtype=float)
        m = self.mapping
        if m == "classical":
            return self._classical_phi(phi1)
        S = self.curve.arc_length(phi1)
        if m == "distributed":
            return (math.pi / 2) * S / self.quarter_length
        if m == "seed":
            return S / (self.r_m + self.z1 * self.l_w / (2 * math.pi))
        if m == "arc-length":
            return S / self.r_m
        raise ParameterError("Kinematics.mapping", m, "one of " + ", ".join(map(repr, MAPPINGS)))  # pragma: no cover

    def dphi(self, phi1: ArrayLike) -> NDArray[np.float64]:
        """dφ/dφ1 (no arc-length integral needed: the meshing equation only uses this)."""
        phi1 = np.asarray(phi1, dtype=float)
        m = self.mapping
        if m == "classical":
            phi = self._classical_phi(phi1)
            return 1.0 / (1.0 - (self.u0 / self.r_m) * np.cos(2 * phi))
        return self.dphi_of_speed(phi1, self.curve.speed(phi1))

    def dphi_of_speed(self, phi1: ArrayLike, speed: NDArray[np.float64]) -> NDArray[np.float64]:
        """dφ/dφ1 from the neutral curve's speed √(r² + r'²) at φ1, when the caller has it (the
        arc-length mappings are the speed over a constant; the classical one needs φ1 only)."""
        m = self.mapping
        if m == "classical":
            return self.dphi(phi1)
        if m == "distributed":
            return (math.pi / 2) * speed / self.quarter_length
        if m == "seed":
            return speed / (self.r_m + self.z1 * self.l_w / (2 * math.pi))
        if m == "arc-length":
            return speed / self.r_m
        raise ParameterError("Kinematics.mapping", m, "one of " + ", ".join(map(repr, MAPPINGS)))  # pragma: no cover

    def phi1_of_phi(self, phi: ArrayLike) -> NDArray[np.float64]:
        """Inverse of :meth:`phi`, by Newton (φ(φ1) is strictly increasing), rad."""
        phi = np.asarray(phi, dtype=float)
        if self.mapping == "classical":
            return phi - (self.u0 / (2 * self.r_m)) * np.sin(2 * phi)
        if not np.all(np.isfinite(phi)):
            raise ParameterError("phi", "a non-finite angle", "finite tooth angles (rad)")
        x = phi.copy()
        # Stop on a step at rounding level, relative to the angle (a z1 = 320 gear stalled at
        # 1.3e-14 rad against an absolute 1e-14), or when the step no longer shrinks: Newton
        # has then reached the rounding floor of φ(φ1).
        floor = 4 * np.finfo(float).eps * np.maximum(1.0, np.abs(phi))
        prev = np.inf
        for _ in range(60):
            step = (self.phi(x) - phi) / self.dphi(x)
            x = x - step
            big = float(np.max(np.abs(step) - floor, initial=0.0))
            size = float(np.max(np.abs(step), initial=0.0))
            if big <= 0 or (size <= 1e-12 and size >= 0.5 * prev):
                return x
            prev = size
        raise ConvergenceError(f"phi1_of_phi: Newton did not converge (last step {size:.3g} rad)")  # pragma: no cover

    # ---------------------------------------------------------------- angles and poses
    def rates(self, phi1: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(β', a, b) at φ1: the three coefficients of the separable meshing function."""
        phi1 = np.asarray(phi1, dtype=float)
        r, r1, r2 = self.curve.r(phi1), self.curve.dr(phi1), self.curve.d2r(phi1)
        q = r * r + r1 * r1
        dmu = (r1 * r1 - r * r2) / q
        dgamma = 1.0 - self.ratio * self.dphi(phi1)
        qs = np.sqrt(q)
        cmu, smu = r / qs, -r1 / qs  # μ = atan(−r'/r)
        a = r * dgamma * cmu - r1 * smu
        b = r1 * cmu + r * dgamma * smu
        return dgamma + dmu, a, b

    def angles(self, phi1: ArrayLike) -> Angles:
        """All angles and rates of SPEC.md §4 at φ1."""
        phi1 = np.asarray(phi1, dtype=float)
        r, r1, r2 = self.curve.r(phi1), self.curve.dr(phi1), self.curve.d2r(phi1)
        phi = self.phi(phi1)
        phi2 = self.ratio * phi
        gamma = phi1 - phi2
        mu = np.arctan2(-r1, r)
        dbeta, a, b = self.rates(phi1)
        dmu = (r1 * r1 - r * r2) / (r * r + r1 * r1)
        return Angles(phi1, r, r1, phi, phi2, gamma, mu, gamma + mu, dbeta - dmu, dmu, dbeta, a, b)

    def pose(self, phi1: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """(β, origin_x, origin_y) of the tooth frame S1 in S2 at φ1 (seed M21)."""
        phi1 = np.asarray(phi1, dtype=float)
        r = self.curve.r(phi1)
        gamma = phi1 - self.ratio * self.phi(phi1)
        beta = gamma + np.arctan2(-self.curve.dr(phi1), r)
        return beta, r * np.sin(gamma), r * np.cos(gamma)

    def transform(self, phi1: ArrayLike, xy: NDArray[np.float64], normals: NDArray[np.float64] | None = None):
        """Map S1 points (and normals) to S2 with M21(φ1); broadcasts φ1 against the points.

        ``phi1`` of shape (P,) and ``xy`` of shape (N, 2) give (P, N, 2) when P > 1 is wanted:
        pass ``phi1[:, None]``.  Returns xy2 (and n2 if normals are given).
        """
        beta, ox, oy = self.pose(phi1)
        out = apply_pose(xy, beta, ox, oy)
        if normals is None:
            return out
        return out, rotate_cw(normals, beta)


def kinematics(design: Design, *, mapping: str | None = None, shape: str | None = None) -> Kinematics:
    """Kinematics of ``design``; ``mapping`` / ``shape`` override the design's settings.

    ``mapping`` is a :data:`~swgcad.params.MappingName` and ``shape`` a :data:`~swgcad.params.WgShape`;
    they arrive as strings from files and flags, so an unknown one is a :class:`ParameterError`
    naming it and the allowed ones (it is never read as another).
    """
    m = as_mapping(design.analysis.mapping if mapping is None else mapping)
    sh = as_wg_shape(design.wave_generator.shape if shape is None else shape)
    r_m, u0 = design.r_m, design.u0
    if sh == "cosine":
        curve = NeutralCurve.cosine(r_m, u0)
    elif sh == "elliptical":
        curve = _elliptical_cached(r_m, u0, design.gear.rim_mm / 2)
    else:  # pragma: no cover - check_choice admits only WG_SHAPES
        raise ParameterError("wave_generator.shape", sh, "one of " + ", ".join(map(repr, WG_SHAPES)))
    return Kinematics(curve, m, r_m, u0, design.gear.z_flex, design.gear.z_circ)


_ELL_CACHE: dict[tuple[float, float, float], NeutralCurve] = {}


def _elliptical_cached(r_m: float, u0: float, offset: float) -> NeutralCurve:
    key = (r_m, u0, offset)
    if key not in _ELL_CACHE:
        if len(_ELL_CACHE) > 256:
            _ELL_CACHE.clear()
        _ELL_CACHE[key] = NeutralCurve.elliptical(r_m, u0, offset)
    return _ELL_CACHE[key]
