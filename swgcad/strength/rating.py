"""The tooth-root rating (issue 14 §4–6): the FE root stress per unit line load, scaled by the
largest tooth load of the load sharing, on top of the rim's bending at the root.

The tooth root is on the rim's outer fibre, so its stress cycle per engagement (two per WG
revolution) runs from the rim bending alone where the tooth is out of mesh (σ_b at the minor
axis, compressive) to the rim bending where it carries load plus the tooth's own root stress:

    σ_max = σ_b,max + k·F_max/b,     σ_min = σ_b,min

with k the FE root stress (largest principal stress on the root fillet) per N/mm of line load at
the pitch point, F_max the largest normal tooth load over the tooth phases of a revolution
(the WG angles of one phase period, :func:`~.loadshare.phase_period`), b the face width.
Taking σ_b,max (the major axis) for the loaded tooth is conservative: the loaded teeth sit in
the first-conjugate zone, φ ≈ 0–45° from the major axis, where σ_b is at most that.  Goodman
and first-cycle yield with the material's fatigue limit give the largest tooth load the root
takes at S_min (bisection on F_max); the rated torque is the torque at which the load sharing
first puts that load on a tooth (:meth:`~.loadshare.LoadSharing.torque_at_max_load`, exact).

F_max is not linear in T: teeth with a small clearance close as the torque grows and take their
share.  Where the zero-clearance zone is a few teeth wide (much of the optimizer's space), F_max
per N·m at the rated torque is several times its value at 1 N·m; scaling the 1 N·m loads (as
this module did before) under-rated such designs up to ~5× (tests/test_rating.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..errors import ParameterError
from ..params import Design, real_number
from .fatigue import endurance_limit, goodman_factor, langer_factor, stress_cycle
from .materials import Material
from .rim import rim_bending

__all__ = ["ToothRootRating", "tooth_root_rating"]


@dataclass(frozen=True)
class ToothRootRating:
    """The tooth root at one torque and the torque it is rated for.

    k_MPa_per_N_per_mm : FE root stress per N/mm of line load at the pitch point
    F_max_N : largest normal tooth load at ``torque_Nm`` over the tooth phases of a revolution
    sigma_max_MPa, sigma_min_MPa : the root's stress cycle
    goodman, langer : safety factors at ``torque_Nm``
    rated_torque_Nm : the largest T whose Goodman (and first-cycle yield) factor ≥ ``s_min``
    """

    torque_Nm: float
    k_MPa_per_N_per_mm: float
    F_max_N: float
    sigma_max_MPa: float
    sigma_min_MPa: float
    goodman: float
    langer: float
    s_min: float
    rated_torque_Nm: float
    settings: dict[str, Any] = field(default_factory=dict)
    fe: Any = field(default=None, repr=False, compare=False)  # the ToothFE at 1 N/mm (for its picture)
    load_sharing: Any = field(default=None, repr=False, compare=False)  # at torque_Nm, over the tooth phases

    def as_dict(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in ("torque_Nm", "k_MPa_per_N_per_mm", "F_max_N", "sigma_max_MPa",
                                               "sigma_min_MPa", "goodman", "langer", "s_min", "rated_torque_Nm")} | {
            "settings": dict(self.settings)}  # fmt: skip


def tooth_root_rating(design: Design, mat: Material, torque_Nm: float, *, s_min: float = 1.5, n_psi: int = 12,
                      refine: int = 1, t_max_Nm: float = 1e5) -> ToothRootRating:  # fmt: skip
    """The tooth root's stress cycle at ``torque_Nm`` and its rated torque (module docstring).
    Needs a root fillet (``fillets.fs_root`` > 0): a sharp root corner's FE stress is singular."""
    from .fe import pitch_point_s, tooth_fe
    from .loadshare import load_sharing

    if design.fillets.fs_root <= 0:
        raise ParameterError("fillets.fs_root", design.fillets.fs_root,
                             "a root fillet > 0 for the tooth-root stress (a sharp corner's stress is singular); "
                             "use --fillets auto")  # fmt: skip
    T = real_number(torque_Nm, "--torque", 0.0, t_max_Nm)
    s_min = real_number(s_min, "--s-min", 1.0, 100.0, lo_open=True)
    fe = tooth_fe(design, mat.E_MPa, mat.nu, pitch_point_s(design), 1.0, face_width_mm=1.0, refine=refine)
    k = fe.root_stress_MPa  # MPa per N/mm (linear)
    b = design.gear.face_width_mm
    bend = rim_bending(design, mat)
    S_e = endurance_limit(mat)
    from ..meshing.cs import cs_curve

    # one load sharing: its gaps give the largest tooth load at any torque exactly, and back
    ls = load_sharing(design, T, n_psi=n_psi, E_MPa=mat.E_MPa, cs=cs_curve(design), psi_span="pitch")

    def factors(F: float) -> tuple[float, float, float]:
        smax = bend.sigma_max_MPa + k * F / b
        cyc = stress_cycle(smax, bend.sigma_min_MPa)
        return goodman_factor(cyc.amplitude_MPa, cyc.mean_MPa, S_e, mat.ultimate_MPa), \
            langer_factor(cyc.amplitude_MPa, cyc.mean_MPa, mat.yield_MPa), smax  # fmt: skip

    F = ls.max_load_N
    g, lg, smax = factors(F)
    # the largest tooth load the root takes at S_min (the factors fall as F grows), then the
    # torque that first puts it on a tooth
    lo, hi = 0.0, ls.max_load_at(t_max_Nm)
    if min(factors(0.0)[:2]) < s_min:
        hi = 0.0
    elif min(factors(hi)[:2]) >= s_min:
        lo = hi
    else:
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            if min(factors(mid)[:2]) >= s_min:
                lo = mid
            else:
                hi = mid
            if hi - lo <= 1e-12 * max(hi, 1.0):
                break
    rated = min(ls.torque_at_max_load(lo), t_max_Nm) if lo > 0 else 0.0
    settings = {"rule": "sigma_max = sigma_b,max + k*F_max/b, sigma_min = sigma_b,min; Goodman and first-cycle yield",
                "fe": fe.summary()["settings"], "fe_refine": refine, "load_at": "pitch point",
                "n_psi": n_psi, "psi_span": "pitch", "endurance_limit_MPa": S_e, "face_width_mm": b,
                "load": "the load sharing at each torque (teeth close as it grows), inverted exactly",
                "F_max_at_rated_N": lo, "F_max_per_Nm": lo / rated if rated > 0 else ls.max_load_at(1.0),
                "rim_bending_settings": dict(bend.settings)}  # fmt: skip
    return ToothRootRating(T, k, F, smax, bend.sigma_min_MPa, g, lg, s_min, rated, settings, fe, ls)
