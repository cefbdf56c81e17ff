"""Meshing per section of a cup flexspline, and the longitudinal tooth modification that keeps every
section clear.

The coning (:mod:`swgcad.geometry.cup`) gives each section z of the face its deflection
u(z) = f(z)·u0.  The circular spline is one prism, designed at one section (``design_at``, default
the WG bearing's plane, f = 1: the design's own CS).  Each section is then a plane drive: the FS
tooth of that section moved by the kinematics of deflection u(z) against that one CS, measured by
the one signed clearance (:func:`swgcad.analysis.backlash.backlash`).  A ring flexspline (coning
``none``) gives identical sections.

A longitudinal modification (:class:`Modification`) changes the FS tooth along the face as
polynomials in ζ = (z − z_wg)/b (ζ > 0 toward the open end), in units of m:
``thickness`` — the pitch tooth thickness (a taper c1·ζ, crowning c2·ζ²), and ``addendum``.
:func:`compensate` sizes one: an addendum taper that holds the tip's depth at the major axis — so
h_e — at its design value on every section (exact for linear coning), and a thickness crowning
fitted below the thickness that brings each section's smallest clearance to zero, so that every
section is clear and the one where the fit is tightest is in contact.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._fork import Forked
from ..errors import ParameterError
from ..geometry._frozen import freeze
from ..geometry.cup import Coning, coning
from ..meshing.cs import CsCurve, cs_curve
from ..params import Design, real_number
from ..tolerances import tolerances
from .backlash import backlash, check_count

THICKNESS_SHAPES = ("relief", "crowning", "taper", "sections")
ADDENDUM_MODES = ("rear", "hold", "none")

__all__ = [
    "THICKNESS_SHAPES",
    "Modification",
    "SectionAnalysis",
    "section_designs",
    "sections",
    "compensate",
    "section_positions",
]


@dataclass(frozen=True)
class Modification:
    """Longitudinal FS tooth modification: Δ(pitch thickness) and Δ(addendum), both in units of m,
    as polynomial coefficients in ζ = (z − z_wg)/b, lowest power first."""

    thickness: tuple[float, ...] = ()
    addendum: tuple[float, ...] = ()
    relief: float = 0.0  # Δ(pitch thickness) += relief·|ζ|: end relief at both ends (negative thins)
    table: tuple[tuple[float, float], ...] = ()  # (ζ, Δ thickness) per section, linear between
    addendum_relief: float = 0.0  # Δ(addendum) += addendum_relief·|ζ|

    def __post_init__(self) -> None:
        object.__setattr__(self, "relief", real_number(self.relief, "modification.relief", -1.0, 1.0))
        object.__setattr__(
            self, "addendum_relief", real_number(self.addendum_relief, "modification.addendum_relief", -1.0, 1.0)
        )
        tab = self.table
        if (
            isinstance(tab, (str, bytes))
            or not isinstance(tab, Sequence)
            or any(isinstance(r, (str, bytes)) or not isinstance(r, Sequence) or len(r) != 2 for r in tab)
        ):
            raise ParameterError("modification.table", tab, "a sequence of (ζ, Δ thickness) pairs")
        rows = tuple((real_number(a, "modification.table ζ", -1.0, 1.0), real_number(b, "modification.table Δs", -1.0, 1.0))
                     for a, b in tab)  # fmt: skip
        if any(b[0] <= a[0] for a, b in zip(rows, rows[1:])):
            raise ParameterError("modification.table", self.table, "(ζ, Δs) rows with ζ increasing")
        object.__setattr__(self, "table", rows)
        for name in ("thickness", "addendum"):
            val = getattr(self, name)
            if isinstance(val, (str, bytes)) or not isinstance(val, Sequence) or len(val) > 4:
                raise ParameterError(f"modification.{name}", val, "up to 4 polynomial coefficients in ζ, units of m")
            object.__setattr__(self, name, tuple(real_number(v, f"modification.{name}", -1.0, 1.0) for v in val))

    @staticmethod
    def _poly(c: tuple[float, ...], zeta: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(np.polynomial.polynomial.polyval(zeta, c) if c else np.zeros_like(zeta), dtype=np.float64)

    def d_thickness(self, zeta: Any) -> NDArray[np.float64]:
        zeta = np.asarray(zeta, dtype=float)
        out = self._poly(self.thickness, zeta) + self.relief * np.abs(zeta)
        if self.table:
            t = np.array(self.table)
            out = out + np.interp(zeta, t[:, 0], t[:, 1])
        return out

    def d_addendum(self, zeta: Any) -> NDArray[np.float64]:
        zeta = np.asarray(zeta, dtype=float)
        return self._poly(self.addendum, zeta) + self.addendum_relief * np.abs(zeta)

    @property
    def is_zero(self) -> bool:
        return (not any(self.thickness) and not any(self.addendum) and not self.relief and not self.table
                and not self.addendum_relief)  # fmt: skip

    def as_dict(self) -> dict[str, Any]:
        return {"thickness_coeffs_m": list(self.thickness), "end_relief_m": self.relief,
                "addendum_coeffs_m": list(self.addendum), "addendum_relief_m": self.addendum_relief,
                "table_zeta_dthickness_m": [list(r) for r in self.table],
                "form": "d_thickness = poly(thickness, zeta) + end_relief*|zeta| + table(zeta); "
                        "d_addendum = poly(addendum, zeta) + addendum_relief*|zeta|",
                "variable": "zeta = (z - z_wg)/b, toward the open end"}  # fmt: skip


def section_positions(con: Coning, n_sections: int) -> NDArray[np.float64]:
    """``n_sections`` axial positions from the rear of the face to the open end, mm."""
    n = check_count("n_sections", n_sections, 3, 201)  # the rear, the open end and between
    cg = con.cup
    return np.linspace(cg.z_rear, cg.z_open, n)


def section_designs(design: Design, con: Coning, z: NDArray[np.float64],
                    modification: Modification | None = None) -> list[Design]:  # fmt: skip
    """The plane drive of each section z: deflection u(z) and the modified FS tooth."""
    mod = modification or Modification()
    f = con.at(z)
    zeta = (np.asarray(z) - con.cup.z_wg) / con.cup.face_width
    dc = design.wave_generator.deflection_coeff
    out = []
    for fk, ds, da in zip(f, mod.d_thickness(zeta), mod.d_addendum(zeta)):
        ch: dict[str, Any] = {"wave_generator.deflection_coeff": dc * float(fk)}
        if ds:
            ch["tooth.pitch_thickness"] = design.tooth.pitch_thickness + float(ds)
        if da:  # the tip moves, the root stays: h_f = (h_a* + c*)·m, so y_p and r_m, are kept
            ch["tooth.addendum"] = design.tooth.addendum + float(da)
            ch["tooth.clearance"] = design.tooth.clearance - float(da)
        out.append(design.with_(**ch))
    return out


@dataclass(frozen=True)
class SectionAnalysis:
    """Backlash of every section of the face against one CS.

    z : (N,) section positions, mm from the diaphragm's mid-plane; zeta = (z − z_wg)/b
    factor : (N,) u(z)/u0; tilt_rad : (N,) du/dz
    psi : (W,) WG angles; J : (N, W) the smallest clearance over the engaged teeth, both flanks, mm
    j_min : (N,) the section's smallest clearance over every WG angle (refined), mm
    effective_height : (N,) h_e of each section, mm
    interferes : (N,) j_min < −ε;  lost_contact : (N,) no flank within the contact tolerance at any ψ
    """

    z: NDArray[np.float64]
    zeta: NDArray[np.float64]
    factor: NDArray[np.float64]
    tilt_rad: NDArray[np.float64]
    psi: NDArray[np.float64]
    J: NDArray[np.float64]
    j_min: NDArray[np.float64]
    effective_height: NDArray[np.float64]
    interferes: NDArray[np.bool_]
    lost_contact: NDArray[np.bool_]
    modification: Modification
    clear_mm: float
    contact_mm: float
    settings: dict[str, Any] = field(default_factory=dict)
    between: tuple[float, float] = (math.inf, math.nan)  # refined minimum between sections (j, z), mm

    def __post_init__(self) -> None:
        freeze(self)

    @property
    def any_interference(self) -> bool:
        return bool(self.interferes.any()) or self.between[0] < -self.clear_mm

    @property
    def worst(self) -> tuple[float, float]:
        """(smallest clearance over the face, mm; where, z mm): the sections', or the refined
        minimum between them where it is lower."""
        k = int(np.argmin(self.j_min))
        if self.between[0] < self.j_min[k]:
            return float(self.between[0]), float(self.between[1])
        return float(self.j_min[k]), float(self.z[k])

    def verdict(self) -> str:
        if self.any_interference:
            return "INTERFERENCE"
        if self.lost_contact.any():
            return "clear, contact lost at some sections"
        return "clear, every section in contact"

    def as_dict(self) -> dict[str, Any]:
        return {
            "verdict": self.verdict(),
            "sections": [
                {
                    "z_mm": float(z),
                    "zeta": float(ze),
                    "deflection_factor": float(f),
                    "tilt_mrad": float(t) * 1e3,
                    "j_min_um": float(j) * 1e3,
                    "effective_height_mm": float(h),
                    "interferes": bool(i),
                    "lost_contact": bool(lc),
                }
                for z, ze, f, t, j, h, i, lc in zip(
                    self.z,
                    self.zeta,
                    self.factor,
                    self.tilt_rad,
                    self.j_min,
                    self.effective_height,
                    self.interferes,
                    self.lost_contact,
                )
            ],  # fmt: skip
            "min_effective_height_mm": float(self.effective_height.min()),
            "modification": self.modification.as_dict(),
            "settings": dict(self.settings),
        }


def _coning_of(design: Design, cup: Any, model: str | Coning) -> Coning:
    if isinstance(model, Coning):
        if cup is not None:
            raise ParameterError("cup", cup, "None when model is a Coning (it carries its cup)")
        return model
    return coning(design, cup, model=model)


def cs_at(design: Design, con: Coning, design_at: float | None) -> tuple[CsCurve, float]:
    """The one CS: designed at ζ = ``design_at`` (None: the WG plane, the design's own CS)."""
    if design_at is None:
        return cs_curve(design), con.cup.z_wg
    zeta = real_number(design_at, "design_at (ζ of the CS design section)", -1.0, 1.0)
    z = con.cup.z_wg + zeta * con.cup.face_width
    if not con.cup.z_rear - 1e-9 <= z <= con.cup.z_open + 1e-9:
        raise ParameterError("design_at", design_at, "a section on the face: ζ between the rear and the open end")
    return cs_curve(section_designs(design, con, np.array([z]))[0]), z


def _rows(designs: list[Design], cs: CsCurve, n_psi: int, n_grid: int) -> list[tuple[Any, float, float]]:
    """(J(ψ), j_min, h_e) of each section's plane drive against the one CS."""
    out = []
    for d in designs:
        b = backlash(d, cs=cs, n_psi=n_psi, n_grid=n_grid, detail=False)
        out.append((b.J, b.j_min, d.r_m + d.u0 + d.y_p + d.h_a - cs.r_tip))  # h_e against the one CS (SPEC.md §6)
    return out


def sections(design: Design, cup: Any = None, *, model: str | Coning = "linear", n_sections: int = 11,
             modification: Modification | None = None, cs: CsCurve | None = None, design_at: float | None = None,
             n_psi: int = 360, n_grid: int = 181, parallel: bool = False, refine: bool = True) -> SectionAnalysis:  # fmt: skip
    """Backlash at ``n_sections`` sections of the cup's face (module docstring).  ``cup``: the
    proportions (:data:`swgcad.geometry.cup.CUP_DEFAULTS`); ``model``: the coning model or a
    :class:`Coning`; ``cs``: the one CS (default designed at ``design_at``); ``parallel``: half of
    the sections in a forked child (see :func:`swgcad._fork.can_fork`).  ``refine``: where every
    section is clear, search between the sections beside the lowest ones for a lower minimum
    (a drive clear at its sections may still touch between them); its result is ``between``."""
    con = _coning_of(design, cup, model)
    mod = modification or Modification()
    if not isinstance(mod, Modification):
        raise ParameterError("modification", mod, "a swgcad Modification")
    if cs is not None and not isinstance(cs, CsCurve):
        raise ParameterError("cs", cs, "a swgcad CsCurve (swgcad.meshing.cs.cs_curve) or None")
    z_cs = None
    if cs is None:
        cs, z_cs = cs_at(design, con, design_at)
    z = section_positions(con, n_sections)
    designs = section_designs(design, con, z, mod)
    tol = tolerances(design)
    n_psi = check_count("n_psi", n_psi, 1, 100_000)
    n_grid = check_count("n_grid", n_grid, 21, 100_001)
    for name, flag in (("parallel", parallel), ("refine", refine)):
        if not isinstance(flag, bool):
            raise ParameterError(name, flag, "True or False")
    half = len(designs) // 2 if parallel and len(designs) > 1 else 0
    child = Forked(_rows, designs[:half], cs, n_psi, n_grid, parallel=True) if half else None
    mine = _rows(designs[half:], cs, n_psi, n_grid)
    rows = (child.result() if child else []) + mine
    psi = np.linspace(0.0, 2 * math.pi, n_psi, endpoint=False)
    J = [r[0] for r in rows]
    jmin = [r[1] for r in rows]
    he = [r[2] for r in rows]
    Ja = np.array(J)
    jm = np.array(jmin)
    zeta = (z - con.cup.z_wg) / con.cup.face_width
    settings = {**con.settings, **cs.settings, "n_sections": int(len(z)), "n_psi": n_psi, "n_grid": n_grid,
                "cs_design_section_z_mm": z_cs, "modification": mod.as_dict(),
                "section_model": "each section a plane drive of deflection u(z) against the one CS prism"}  # fmt: skip
    between = (math.inf, math.nan)
    if refine and not (jm < -tol.clear_mm).any():
        between = _refine_between(design, con, mod, cs, z, jm, n_grid)
        settings["refined_between_sections"] = {"j_min_um": between[0] * 1e3, "z_mm": between[1]}
    return SectionAnalysis(z, zeta, con.at(z), con.tilt(z), psi, Ja, jm, np.array(he), jm < -tol.clear_mm,
                           Ja.min(axis=1) > tol.contact_mm, mod, tol.clear_mm, tol.contact_mm, settings,
                           between)  # fmt: skip


def _refine_between(design: Design, con: Coning, mod: Modification, cs: CsCurve, z: NDArray[np.float64],
                    jm: NDArray[np.float64], n_grid: int, n_sub: int = 4, n_basins: int = 2,
                    n_iter: int = 6) -> tuple[float, float]:  # fmt: skip
    """The least clearance between the sections: j_min(z) at ``n_sub`` − 1 planes inside every
    interval, then a golden-section search about the lowest ``n_basins`` of all the planes (the
    analogue, along the face, of the refinement over φ1)."""

    def j_at(zz: float) -> float:
        d = section_designs(design, con, np.array([zz]), mod)[0]
        return backlash(d, cs=cs, n_psi=1, n_grid=n_grid, detail=False).j_min  # refined over φ1

    fine = np.concatenate([np.linspace(z[i], z[i + 1], n_sub + 1)[:-1] for i in range(len(z) - 1)] + [z[-1:]])
    vals = np.array([jm[i // n_sub] if i % n_sub == 0 else j_at(float(zz)) for i, zz in enumerate(fine)])
    best = (float(np.min(vals)), float(fine[int(np.argmin(vals))]))
    pad = np.pad(vals, 1, constant_values=np.inf)
    score = np.where((vals <= pad[:-2]) & (vals <= pad[2:]), vals, np.inf)
    g = (math.sqrt(5) - 1) / 2
    for k in np.argsort(score)[:n_basins]:
        if not np.isfinite(score[k]):
            continue
        a, b = float(fine[max(k - 1, 0)]), float(fine[min(k + 1, len(fine) - 1)])
        c, d = b - g * (b - a), a + g * (b - a)
        fc, fd = j_at(c), j_at(d)
        for _ in range(n_iter):
            if fc < fd:
                b, d, fd = d, c, fc
                c = b - g * (b - a)
                fc = j_at(c)
            else:
                a, c, fc = c, d, fd
                d = a + g * (b - a)
                fd = j_at(d)
        for zz, ff in ((c, fc), (d, fd)):
            if ff < best[0]:
                best = (ff, zz)
    return best


def _thickness_for_zero(design: Design, cs: CsCurve, target: float, n_grid: int, tol_mm: float) -> float:
    """Δ(pitch thickness), units of m, that brings the section's smallest clearance to ``target``:
    j_min(Δs) falls as the tooth thickens, with kinks where the contact moves between the tooth's
    features, so the root is bracketed and found by Brent's method."""
    from scipy.optimize import brentq

    m = design.gear.module_mm
    base = design.tooth.pitch_thickness

    def g(ds: float) -> float:
        if not 0.0 < base + ds < math.pi:
            raise ParameterError("compensate", f"a pitch thickness of {base + ds:.4g}·m",
                                 "a thickness change that keeps the tooth between 0 and π·m: the coning is too "
                                 "large for this tooth")  # fmt: skip
        d = design if ds == 0 else design.with_(**{"tooth.pitch_thickness": base + ds})
        return backlash(d, cs=cs, n_psi=36, n_grid=n_grid, detail=False).j_min - target

    slope = -0.5 * m * math.cos(math.radians(design.tooth.profile_angle_deg))  # dj/dΔs of a flank offset
    g0 = g(0.0)
    if abs(g0) <= tol_mm:
        return 0.0
    step = -g0 / slope
    a = 0.0
    for _ in range(12):
        b_ = a + step
        gb = g(b_)
        if gb * g0 <= 0:
            lo, hi = sorted((a, b_))
            return float(brentq(g, lo, hi, xtol=tol_mm / abs(slope), rtol=1e-12))
        a, step = b_, 2 * step
    raise ParameterError("compensate", f"section j_min {g0 * 1e3 + target * 1e3:.3f} µm",
                         "a thickness change that brings it to zero")  # fmt: skip


def compensate(design: Design, cup: Any = None, *, model: str | Coning = "linear", n_sections: int = 11,
               shape: str = "relief", addendum: str = "rear", cs: CsCurve | None = None,
               design_at: float | None = None, n_grid: int = 181) -> Modification:  # fmt: skip
    """A longitudinal modification that keeps every section of the face clear with the largest
    h_e over the face (module docstring).  ``shape`` of the thickness change over ζ: ``sections``
    (the thickness each section needs, linear between the sections: exact at every section),
    ``relief`` (a + b·ζ + c·|ζ|: end relief, the shape the coning asks for when the CS is designed
    inside the face), ``crowning`` (a + b·ζ + c·ζ²) or ``taper`` (a + b·ζ).  ``addendum``: ``rear``
    (raise the tip where the coning lowers it, so h_e is nowhere below its design value and is
    kept where the coning raises it: the largest h_e over the face), ``hold`` (h_e at its design
    value on every section, the tip lowered where the coning raises it) or ``none``."""
    if not isinstance(shape, str) or shape not in THICKNESS_SHAPES:
        raise ParameterError("shape", shape, "one of " + ", ".join(THICKNESS_SHAPES))
    if not isinstance(addendum, str) or addendum not in ADDENDUM_MODES:
        raise ParameterError("addendum", addendum, "one of " + ", ".join(ADDENDUM_MODES))
    con = _coning_of(design, cup, model)
    if cs is None:
        cs, _ = cs_at(design, con, design_at)
    z = section_positions(con, n_sections)
    zeta = (z - con.cup.z_wg) / con.cup.face_width
    f = con.at(z)
    m = design.gear.module_mm
    u0 = design.wave_generator.deflection_coeff * m
    add: tuple[float, ...] = ()
    add_abs = 0.0
    if addendum != "none":  # Δh_a(ζ) = −(u(ζ) − u0)/m where it is to be held, fitted on 1, ζ, |ζ|
        lift = -(f - 1) * u0 / m
        if addendum == "rear":
            lift = np.maximum(lift, 0.0)
        A = np.stack([np.ones_like(zeta), zeta, np.abs(zeta)], axis=1)
        c = np.linalg.lstsq(A, lift, rcond=None)[0]
        c[0] -= max(0.0, float(np.max(A @ c - lift)))  # never taller than the coning asks
        c[np.abs(c) < 1e-12] = 0.0
        add, add_abs = (float(c[0]), float(c[1])), float(c[2])
        if not any(add):
            add = ()
    tol = tolerances(design)
    # each plane is sized to a clearance of ε/2, not 0, so that what the interpolation between
    # planes leaves (checked below) stays inside ε; ε/2 is well inside the contact tolerance
    # (3e-4·m), so the sections stay in contact
    target = 0.5 * tol.clear_mm
    base_mod = Modification((), add, addendum_relief=add_abs)
    if shape != "sections":  # a smooth shape is sized on the sections and the planes midway between
        z = section_positions(con, 2 * len(z) - 1)
        zeta = (z - con.cup.z_wg) / con.cup.face_width
    designs = section_designs(design, con, z, base_mod)
    need = np.array([_thickness_for_zero(d, cs, target, n_grid, 0.1 * tol.clear_mm) for d in designs])
    if shape == "sections":
        # the need is linear between the rows only roughly (it has a cusp at the CS's design
        # section): every interval is checked at 3 inner planes, and where one interferes
        # (j_min < −ε/2) a row is added at the worst of them; the two new intervals are checked in
        # turn, down to intervals of 1e-3·b (at most 40 rows added)
        rows = dict(zip((float(v) for v in zeta), (float(v) for v in need)))

        def j_at(ze: float) -> float:
            mod = Modification((), add, 0.0, tuple(sorted(rows.items())), add_abs)
            d = section_designs(design, con, np.array([con.cup.z_wg + ze * con.cup.face_width]), mod)[0]
            return backlash(d, cs=cs, n_psi=1, n_grid=n_grid, detail=False).j_min

        keys = sorted(rows)
        todo = list(zip(keys[:-1], keys[1:]))
        added = 0
        while todo and added < 40:
            a, b = todo.pop()
            if b - a < 1e-3:
                continue
            inner = [a + f * (b - a) for f in (0.25, 0.5, 0.75)]
            vals = [j_at(ze) for ze in inner]
            k = int(np.argmin(vals))
            if vals[k] >= -0.5 * tol.clear_mm:
                continue
            ze = inner[k]
            d_w = section_designs(design, con, np.array([con.cup.z_wg + ze * con.cup.face_width]), base_mod)[0]
            rows[ze] = _thickness_for_zero(d_w, cs, target, n_grid, 0.1 * tol.clear_mm)
            added += 1
            todo += [(a, ze), (ze, b)]
        return Modification((), add, 0.0, tuple(sorted(rows.items())), add_abs)
    cols = [np.ones_like(zeta), zeta] + {"relief": [np.abs(zeta)], "crowning": [zeta**2], "taper": []}[shape]
    A = np.stack(cols[: max(1, min(len(cols), len(z)))], axis=1)
    c = np.linalg.lstsq(A, need, rcond=None)[0]
    c[0] -= max(0.0, float(np.max(A @ c - need)))  # never thicker than a section allows

    def made(c) -> Modification:
        if shape == "relief" and len(c) == 3:
            return Modification((float(c[0]), float(c[1])), add, float(c[2]), addendum_relief=add_abs)
        return Modification(tuple(float(v) for v in c), add, addendum_relief=add_abs)

    # the shape is smooth and the need is not: check it with the refined section analysis and thin
    # it uniformly until nothing on the face interferes (j_min ≥ −ε/2)
    slope = 0.5 * m * math.cos(math.radians(design.tooth.profile_angle_deg))
    for _ in range(6):
        worst = sections(design, model=con, modification=made(c), cs=cs, n_sections=len(z), n_psi=1,
                         n_grid=n_grid).worst[0]  # fmt: skip
        if worst >= -0.5 * tol.clear_mm:
            break
        c[0] -= (0.5 * tol.clear_mm - worst) / slope
    return made(c)
