"""What the cup adds to the flexspline's strength and stiffness (issue 14, with the cup model of
:mod:`swgcad.geometry.cup`).

Torsion.  The output torque runs from the teeth (taken at mid-face) through the toothed rim, the
thin wall and the diaphragm to the boss.  Thin-walled closed forms, in series:
    rim (half the face, thickness t at r_m) and wall (thickness t_w at R_w, from the diaphragm's
    mid-plane to the rim):  θ/T = L / (G·2π·R³·t)          (Bredt, thin tube)
    diaphragm (annulus r_boss … R_w, thickness t_d, shear τ = T/(2π r² t_d)):
                            θ/T = (1/r_boss² − 1/R_w²) / (4π·G·t_d)
G = E / (2(1 + ν)).  The boss and the output flange are taken as rigid.

Coning.  The cup's n = 2 mode u = W(z)·u0·cos 2θ (:func:`swgcad.geometry.cup.coning`) stresses
    the wall axially, by its membrane strain ε_z = −(R/n²)·u0·W''(z)·cos 2θ (semi-membrane theory;
    zero for the inextensional ``linear`` model, whose W is straight), and
    the diaphragm radially, where it is clamped on the boss: the wall's axial end displacement
    a = (R/n²)·u0·W'(0) bends it, M_r = −D·f''(r_boss)·a with f the plate solution for a unit edge
    deflection (:func:`swgcad.geometry.cup.diaphragm_root_curvature`), σ_r = 6·M_r/t_d².
Both turn with the WG: at a material point they are fully reversed, two cycles per revolution
(amplitudes are returned).  The diaphragm's root fillet and the wall's axial bending near the
junction (outside semi-membrane theory) are not in it: the diaphragm stress is that of a sharp
clamped edge without stress concentration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..geometry.cup import N_LOBES, Coning, coning, diaphragm_root_curvature
from ..params import Design
from .materials import Material, material

__all__ = ["CupStrength", "cup_torsion_compliance", "cup_strength", "cup_rated_torque"]


def _mat(mat: Material | str) -> Material:
    return material(mat) if isinstance(mat, str) else mat


def cup_torsion_compliance(design: Design, con: Coning, mat: Material | str) -> dict[str, float]:
    """The cup's torsional compliance, rad/(N·m), by part and in all (module docstring)."""
    m = _mat(mat)
    G = m.E_MPa / (2 * (1 + m.nu))
    cg = con.cup
    R_w = cg.bore + cg.wall / 2
    per_Nmm = {
        "rim": (cg.face_width / 2) / (G * 2 * math.pi * cg.r_m**3 * cg.rim),
        "wall": cg.z_rear / (G * 2 * math.pi * R_w**3 * cg.wall),
        "diaphragm": (1 / cg.boss_radius**2 - 1 / R_w**2) / (4 * math.pi * G * cg.diaphragm),
    }
    out = {k: v * 1e3 for k, v in per_Nmm.items()}
    out["total"] = sum(out.values())
    return out


@dataclass(frozen=True)
class CupStrength:
    """Stress amplitudes (MPa) from the cup's coning and its torsional compliance (rad/(N·m))."""

    wall_axial_MPa: float
    wall_axial_at_z_mm: float
    diaphragm_radial_MPa: float
    torsion: dict[str, float]
    settings: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return {"wall_axial_amplitude_MPa": self.wall_axial_MPa, "wall_axial_at_z_mm": self.wall_axial_at_z_mm,
                "diaphragm_radial_amplitude_MPa": self.diaphragm_radial_MPa,
                "torsion_compliance_rad_per_Nm": dict(self.torsion), "settings": dict(self.settings)}  # fmt: skip


def cup_strength(design: Design, cup: Any = None, *, model: str | Coning = "shell",
                 mat: Material | str = "4340") -> CupStrength:  # fmt: skip
    """The cup's coning stresses and torsional compliance (module docstring); ``model`` as
    :func:`swgcad.geometry.cup.coning` (the shell estimate by default: the linear model's wall
    carries no membrane stress by construction)."""
    m = _mat(mat)
    con = model if isinstance(model, Coning) else coning(design, cup, model=model, nu=m.nu)
    cg = con.cup
    n = N_LOBES
    R_w = cg.bore + cg.wall / 2
    u0 = con.u0
    # W'' on the wall from the sampled slope (element cubics: W' is continuous, W'' piecewise linear)
    z, dW = con.z, con.tilt_per_u0
    wall = z <= cg.z_rear
    d2W = np.gradient(dW, z)
    sig_z = m.E_MPa * (R_w / n**2) * u0 * np.abs(d2W)
    k = int(np.argmax(np.where(wall, sig_z, -1.0)))
    a = (R_w / n**2) * u0 * abs(float(con.tilt_per_u0[0]))
    D = cg.diaphragm**3 / (12 * (1 - m.nu**2))
    M_r = D * abs(diaphragm_root_curvature(cg.boss_radius, R_w, m.nu, n)) * a
    sig_d = m.E_MPa * 6 * M_r / cg.diaphragm**2
    settings = {**con.settings, "material": m.name, "E_MPa": m.E_MPa, "nu": m.nu,
                "diaphragm_edge_displacement_mm": a}  # fmt: skip
    return CupStrength(float(sig_z[k]), float(z[k]), float(sig_d), cup_torsion_compliance(design, con, m), settings)


def cup_rated_torque(cs: CupStrength, mat: Material | str, s_min: float, *, design: Design) -> dict[str, Any]:
    """Rated torque of the diaphragm at the boss: Goodman with the coning's radial bending as the
    alternating stress and the torque's shear τ = T/(2π·r_boss²·t_d) as the steady one (von Mises
    mean √3·τ); the largest T whose factor is at least ``s_min``.  0 where the WG alone leaves no
    margin."""
    from ..params import real_number
    from .fatigue import endurance_limit

    m = _mat(mat)
    s = real_number(s_min, "s_min", 1.0, 1e6, lo_open=True)
    S_e = endurance_limit(m)
    r_b = float(cs.settings["cup_boss_diameter_mm"]) / 2
    t_d = float(cs.settings["cup_diaphragm_mm"])
    room = 1 / s - cs.diaphragm_radial_MPa / S_e
    sigma_m = max(0.0, room) * m.ultimate_MPa
    tau = sigma_m / math.sqrt(3)
    T = tau * 2 * math.pi * r_b**2 * t_d / 1e3
    return {"torque_Nm": T, "endurance_MPa": S_e, "diaphragm_alternating_MPa": cs.diaphragm_radial_MPa,
            "criterion": "Goodman, alternating: the diaphragm's radial bending; mean: sqrt(3)·τ at the boss"}  # fmt: skip
