"""The cup flexspline's proportions and its coning: how the wave generator's deflection falls off
along the face toward the diaphragm.

A cup is the toothed rim (face width b, rim t under the root) at the open end of a thin wall of
length L, closed at the other end by a diaphragm with a boss (the solid is :mod:`swgcad.cad.cup`).
The WG bearing imposes the design deflection u0 at one axial plane of the face (``wg_position``:
0 = the open end, 1 = the rear of the face, default 0.5); every other section of the face sees a
different deflection u(z) — the coning.  Axial coordinate z is measured from the diaphragm's
mid-plane toward the open end; the face runs over [L − b, L].

Two models of u(z), both for the n = 2 lobe shape u(z)·cos 2θ:

``linear``  the inextensional (Rayleigh) mode of a cylinder, u = (A + B z) cos 2θ, pinned at the
    diaphragm (its plate is rigid in its own plane, so u(0) = 0) and free to tilt there (its
    out-of-plane bending is taken as free).  u(z) = u0·z/z_wg.  This is the model most papers use.

``shell``   a thin-shell estimate: Vlasov's semi-membrane theory of the wall (circumferential strain
    and shear strain zero; the axial membrane force and the circumferential bending moment kept),
    which for the harmonic u = W(z) cos 2θ makes W a beam on an elastic foundation,

        (E t R²/n⁴)·W'''' + (D (n²−1)²/R⁴)·W = 0,   D = E t³ / (12 (1 − ν²)),

    piecewise over the wall (thickness t_w, radius R_w) and the toothed rim (t, r_m; the teeth are
    left out of its stiffness), with W(0) = 0 at the diaphragm and W(z_wg) = u0 at the bearing.
    The diaphragm resists the wall's axial end displacement a·cos 2θ = −(R/n²)·W'(0)·cos 2θ by its
    out-of-plane bending: an annular Kirchhoff plate clamped on the boss and free to rotate at the
    wall (semi-membrane theory carries no meridional moment), whose edge stiffness is solved in
    closed form (:func:`diaphragm_stiffness`).  E cancels (every stiffness is ∝ E); ν enters.
    The beam is solved with cubic Hermite elements (exact for the polynomial part).

The section rotation (tooth tilt) is dW/dz.  At a section plane z = const the tilted prism of a
tooth cuts a profile stretched radially by 1/cos(tilt) − 1 ≈ tilt²/2 (4.3e-5 for the default cup of
the paper design: 0.02 µm over its tooth height), so each section meshes as a plane drive of
deflection u(z) (:mod:`swgcad.analysis.sections`); the tilt is reported, not meshed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError
from ..params import Design, real_number
from ._frozen import freeze

__all__ = [
    "CUP_DEFAULTS",
    "CONING_MODELS",
    "CupGeometry",
    "Coning",
    "cup_geometry",
    "coning",
    "diaphragm_stiffness",
    "diaphragm_coefficients",
    "diaphragm_root_curvature",
    "parse_cup",
]

CUP_DEFAULTS: dict[str, float] = {"length_factor": 0.8, "wall_factor": 0.8, "diaphragm_factor": 1.5,
                                  "boss_factor": 0.3, "boss_bore_factor": 0.5, "boss_height_factor": 4.0,
                                  "wg_position": 0.5}  # fmt: skip
"""Cup flexspline proportions: length = 0.8·bore diameter; wall = 0.8·t; diaphragm = 1.5·wall;
boss radius = 0.3·bore radius with a bore of half of it and a height of 4 diaphragms; the WG
bearing's plane at ``wg_position`` of the face from the open end (0 = open end, 1 = rear)."""

CONING_MODELS = ("linear", "shell", "none")
N_LOBES = 2


def parse_cup(cup: Any) -> dict[str, float]:
    """``cup`` (None, a dict, or the CLI's ``key=value,...`` text) as a checked dict of
    :data:`CUP_DEFAULTS` keys; a ParameterError names an unknown key or a bad value."""
    if cup is None:
        return {}
    if isinstance(cup, str):
        out: dict[str, Any] = {}
        for item in filter(None, (s.strip() for s in cup.split(","))):
            key, sep, val = item.partition("=")
            if not sep:
                raise ParameterError(
                    "--cup", item, "key=value pairs separated by commas, keys " + ", ".join(CUP_DEFAULTS)
                )
            try:
                out[key.strip()] = float(val)
            except ValueError:
                raise ParameterError(f"--cup {key.strip()}", val, "a finite number") from None
        cup = out
    if not isinstance(cup, dict):
        raise ParameterError("cup", cup, "a dict of " + ", ".join(CUP_DEFAULTS))
    checked: dict[str, float] = {}
    for k, v in cup.items():
        if k not in CUP_DEFAULTS:
            raise ParameterError(f"cup.{k}", v, "one of " + ", ".join(CUP_DEFAULTS))
        if k == "wg_position":
            checked[k] = real_number(v, f"cup.{k}", 0.0, 1.0)
        else:
            checked[k] = real_number(v, f"cup.{k}", 0.0, 100.0, lo_open=True)
    return checked


@dataclass(frozen=True)
class CupGeometry:
    """A cup flexspline's dimensions, mm.  z from the diaphragm's mid-plane to the open end."""

    bore: float  # FS bore radius
    wall: float  # wall thickness
    length: float  # L: from the diaphragm's outside face to the open end
    diaphragm: float  # diaphragm thickness
    boss_radius: float
    boss_bore_radius: float
    boss_height: float
    face_width: float
    rim: float  # t, under the tooth root
    r_m: float  # the rim's neutral radius
    wg_position: float
    factors: dict[str, float] = field(default_factory=dict)

    @property
    def z_open(self) -> float:
        """The open end, from the diaphragm's mid-plane."""
        return self.length - self.diaphragm / 2

    @property
    def z_rear(self) -> float:
        """The rear of the face (where the toothed rim meets the wall)."""
        return self.z_open - self.face_width

    @property
    def z_wg(self) -> float:
        """The WG bearing's plane."""
        return self.z_open - self.wg_position * self.face_width

    def as_dict(self) -> dict[str, float]:
        return {"cup_length_mm": self.length, "cup_wall_mm": self.wall, "cup_diaphragm_mm": self.diaphragm,
                "cup_boss_diameter_mm": 2 * self.boss_radius, "cup_boss_bore_mm": 2 * self.boss_bore_radius,
                "cup_boss_height_mm": self.boss_height, "cup_wg_position": self.wg_position,
                "cup_wg_plane_from_open_end_mm": self.z_open - self.z_wg}  # fmt: skip


def cup_geometry(design: Design, cup: Any = None, bore: float | None = None) -> CupGeometry:
    """The cup of ``design`` with the proportions ``cup`` (any of :data:`CUP_DEFAULTS`' keys) and
    the FS bore radius ``bore`` (default the rim's inside, r_m − t/2).  Proportions that make no
    cup are a ParameterError naming them."""
    c = {**CUP_DEFAULTS, **parse_cup(cup)}
    t = design.gear.rim_mm
    b = design.gear.face_width_mm
    rim_in = design.r_m - t / 2
    bore = rim_in if bore is None else real_number(bore, "bore (FS bore radius, mm)", 0.0, rim_in + 1e-9, lo_open=True)
    L = c["length_factor"] * 2 * bore
    wall = c["wall_factor"] * t
    td = c["diaphragm_factor"] * wall
    r_boss = c["boss_factor"] * bore
    r_bb = c["boss_bore_factor"] * r_boss
    h_boss = c["boss_height_factor"] * td
    problems = []
    if not 0 < wall <= t:
        problems.append(f"wall {wall:.4g} mm must be in (0, rim t = {t:.4g} mm]: wall_factor in (0, 1]")
    if not L > b + td:
        problems.append(f"length {L:.4g} mm must exceed face width + diaphragm = {b + td:.4g} mm: raise length_factor")
    if not 0 < r_bb < r_boss < bore:
        problems.append("boss bore < boss < FS bore: boss_factor < 1 and boss_bore_factor < 1")
    if not h_boss < L - b:
        problems.append(f"boss height {h_boss:.4g} mm must stay below length − face width = {L - b:.4g} mm")
    if problems:
        raise ParameterError("cup", {k: v for k, v in c.items()}, "; ".join(problems))
    return CupGeometry(bore, wall, L, td, r_boss, r_bb, h_boss, b, t, design.r_m, c["wg_position"], c)


def diaphragm_coefficients(r_in: float, r_out: float, nu: float, n: int = N_LOBES) -> NDArray[np.float64]:
    """(A, B, C, D) of the annular plate's deflection f = A r^n + B r^(n+2) + C r^−n + D r^(2−n)
    (∇⁴w = 0, w = f(r) cos nθ; n ≥ 2) for a unit edge deflection: clamped at ``r_in`` (f = f' = 0),
    f = 1 and M_r = 0 at ``r_out``."""
    pw = np.array([n, n + 2, -n, 2 - n], dtype=float)
    fa, fa1 = r_in**pw, pw * r_in ** (pw - 1)
    fb, fb1, fb2 = r_out**pw, pw * r_out ** (pw - 1), pw * (pw - 1) * r_out ** (pw - 2)
    mr = fb2 + nu * (fb1 / r_out - n * n * fb / r_out**2)
    return np.linalg.solve(np.array([fa, fa1, fb, mr]), np.array([0.0, 0.0, 1.0, 0.0]))


def diaphragm_root_curvature(r_in: float, r_out: float, nu: float, n: int = N_LOBES) -> float:
    """f''(r_in) per unit edge deflection: at the clamped boss M_r = −D·f''·a (f = f' = 0 there)."""
    pw = np.array([n, n + 2, -n, 2 - n], dtype=float)
    c = diaphragm_coefficients(r_in, r_out, nu, n)
    return float((pw * (pw - 1) * r_in ** (pw - 2)) @ c)


def diaphragm_stiffness(r_in: float, r_out: float, thickness: float, nu: float, n: int = N_LOBES) -> float:
    """Edge stiffness k of an annular Kirchhoff plate (E = 1) clamped at ``r_in`` and free to
    rotate (M_r = 0) at ``r_out``, under an edge deflection a·cos nθ: its bending energy is
    ½·k·a², k per unit amplitude² (θ integrated).  w = f(r) cos nθ with
    f = A r^n + B r^(n+2) + C r^−n + D r^(2−n) (∇⁴w = 0; n ≥ 2)."""
    D = thickness**3 / (12 * (1 - nu * nu))
    pw = np.array([n, n + 2, -n, 2 - n], dtype=float)
    coef = diaphragm_coefficients(r_in, r_out, nu, n)
    # energy by Gauss-Legendre over r (θ integrated: cos² and sin² give π)
    x, w = np.polynomial.legendre.leggauss(64)
    r = 0.5 * (r_out - r_in) * x + 0.5 * (r_out + r_in)
    wr = 0.5 * (r_out - r_in) * w
    R = r[:, None]
    f = (R**pw) @ coef
    f1 = (pw * R ** (pw - 1)) @ coef
    f2 = (pw * (pw - 1) * R ** (pw - 2)) @ coef
    lap = f2 + f1 / r - n * n * f / r**2
    twist = f1 / r - f / r**2
    dens = lap**2 - 2 * (1 - nu) * (f2 * (f1 / r - n * n * f / r**2) - n * n * twist**2)
    U = 0.5 * D * math.pi * float(np.sum(dens * r * wr))
    return 2 * U


@dataclass(frozen=True)
class Coning:
    """u(z)/u0 along a cup: ``z`` (mm from the diaphragm's mid-plane), ``factor`` = u(z)/u0 and
    ``tilt`` = du/dz (rad) sampled over the whole wall and rim; :meth:`at` reads any z."""

    model: str
    z: NDArray[np.float64]
    factor: NDArray[np.float64]
    tilt_per_u0: NDArray[np.float64]  # d(u/u0)/dz, 1/mm
    cup: CupGeometry
    u0: float
    settings: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        freeze(self)

    def at(self, z: Any) -> NDArray[np.float64]:
        """u(z)/u0 at the axial positions ``z`` (mm), linear between the samples (8 per element)."""
        return np.interp(np.asarray(z, dtype=float), self.z, self.factor)

    def tilt(self, z: Any) -> NDArray[np.float64]:
        """The section rotation du/dz at ``z``, rad."""
        return self.u0 * np.interp(np.asarray(z, dtype=float), self.z, self.tilt_per_u0)


def _hermite_beam(z_nodes, EI, k_found, k_rot0, z_fix, n_out=8):
    """Minimise ½∫EI W''² + ½∫k W² + ½ k_rot0 W'(0)² with W(0) = 0 and W(z_fix) = 1 over cubic
    Hermite elements on ``z_nodes`` (``z_fix`` must be a node).  Returns (z, W, W') sampled."""
    n = len(z_nodes)
    ndof = 2 * n
    K = np.zeros((ndof, ndof))
    for e in range(n - 1):
        h = z_nodes[e + 1] - z_nodes[e]
        ei, kf = EI[e], k_found[e]
        kb = ei / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                                   [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])  # fmt: skip
        km = kf * h / 420 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                      [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])  # fmt: skip
        idx = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3]
        K[np.ix_(idx, idx)] += kb + km
    K[1, 1] += k_rot0
    i_fix = int(np.argmin(np.abs(z_nodes - z_fix)))
    fixed = {0: 0.0, 2 * i_fix: 1.0}
    free = np.array([i for i in range(ndof) if i not in fixed])
    fd = np.array(list(fixed))
    fv = np.array([fixed[i] for i in fd])
    x = np.zeros(ndof)
    x[fd] = fv
    x[free] = np.linalg.solve(K[np.ix_(free, free)], -K[np.ix_(free, fd)] @ fv)
    zs, Ws, dWs = [], [], []
    for e in range(n - 1):
        h = z_nodes[e + 1] - z_nodes[e]
        s = np.linspace(0, 1, n_out, endpoint=e == n - 2)
        w0, t0, w1, t1 = x[2 * e], x[2 * e + 1], x[2 * e + 2], x[2 * e + 3]
        H = np.array([2 * s**3 - 3 * s**2 + 1, (s**3 - 2 * s**2 + s) * h, -2 * s**3 + 3 * s**2, (s**3 - s**2) * h])
        dH = (
            np.array([6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s])
            * np.array([1 / h, 1, 1 / h, 1])[:, None]
        )
        zs.append(z_nodes[e] + s * h)
        Ws.append(np.array([w0, t0, w1, t1]) @ H)
        dWs.append(np.array([w0, t0, w1, t1]) @ dH)
    return np.concatenate(zs), np.concatenate(Ws), np.concatenate(dWs)


def coning(design: Design, cup: Any = None, *, model: str = "linear", nu: float = 0.3,
           bore: float | None = None) -> Coning:  # fmt: skip
    """The coning of the cup of ``design``: u(z)/u0 over the wall and the face (module docstring).
    ``model`` = ``linear`` (inextensional, pinned at the diaphragm), ``shell`` (semi-membrane
    wall and rim with the diaphragm's bending), or ``none`` (a ring flexspline: u = u0 everywhere).
    ``nu`` is Poisson's ratio (the shell model only; E cancels)."""
    if not isinstance(model, str) or model not in CONING_MODELS:
        raise ParameterError("coning model", model, "one of " + ", ".join(CONING_MODELS))
    nu = real_number(nu, "nu (Poisson's ratio)", 0.0, 0.5, hi_open=True)
    cg = cup if isinstance(cup, CupGeometry) else cup_geometry(design, cup, bore)
    u0 = design.wave_generator.deflection_coeff * design.gear.module_mm
    z_end = cg.z_open
    settings: dict[str, Any] = {"coning_model": model, **cg.as_dict()}
    if model == "none":
        z = np.array([0.0, z_end])
        return Coning(model, z, np.ones(2), np.zeros(2), cg, u0, settings)
    if model == "linear":
        z = np.linspace(0.0, z_end, 201)
        return Coning(model, z, z / cg.z_wg, np.full(z.shape, 1 / cg.z_wg), cg, u0, settings)
    n = N_LOBES
    R_w = cg.bore + cg.wall / 2
    nodes = np.unique(np.r_[np.linspace(0.0, cg.z_rear, 41), np.linspace(cg.z_rear, z_end, 21), cg.z_wg])
    mid = 0.5 * (nodes[1:] + nodes[:-1])
    in_rim = mid > cg.z_rear
    t = np.where(in_rim, cg.rim, cg.wall)
    R = np.where(in_rim, cg.r_m, R_w)
    D = t**3 / (12 * (1 - nu * nu))
    EI = math.pi * R * t * R**2 / n**4  # E = 1: axial membrane, per unit W''²
    kf = math.pi * R * D * (n * n - 1) ** 2 / R**4  # circumferential bending, per unit W²
    k_plate = diaphragm_stiffness(cg.boss_radius, R_w, cg.diaphragm, nu, n)
    k_rot = k_plate * (R_w / n**2) ** 2  # a = (R/n²)·W'(0)
    z, W, dW = _hermite_beam(nodes, EI, kf, k_rot, cg.z_wg)
    settings.update({"poisson": nu, "shell_theory": "semi-membrane (Vlasov), n = 2, diaphragm as an annular plate"})
    return Coning(model, z, W, dW, cg, u0, settings)
