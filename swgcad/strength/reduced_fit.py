"""Fitting the reduced root-stress model of :mod:`~.reduced` to the FE (issue 14 §7).

The sample: ``n`` seeded uniform designs over :data:`~.reduced.FIT_BOUNDS` about a base design,
each with its automatic FS root fillet (:func:`swgcad.analysis.fillets.largest_fs_root_fillet`) and
two random smaller ones (35–100 % of it); for each, the FE (:func:`~.fe.tooth_fe`) at the pitch
point gives the largest σ_1 on the fillet (with the root land) and on the concave arc, and the load
sharing gives the largest tooth load per N·m (for the proxy).  Each branch's power law is fitted
by least squares in logs to its own segment's stress; the remaining log residual of the full k
becomes the thin-plate-spline table.  A second seeded sample, never seen by the fit, measures the
errors that go into the record.  Minutes: ≈ 6 s of CPU per design.
"""

from __future__ import annotations

import datetime
import math
from typing import Any

import numpy as np

from .._io import write_text_atomic
from ..errors import ParameterError, SwgcadError
from ..params import Design
from .materials import Material, material
from .reduced import (
    BRANCHES,
    FIT_BOUNDS,
    ReducedModel,
    _variables,
    in_fit_domain,
    reduced_root_stress,
    root_features,
    root_sections,
)

__all__ = ["reference_values", "sample_designs", "fit_reduced_model", "validation_errors", "write_model"]

# the residual's inputs scaled to [0, 1]: the FIT_BOUNDS box (profile angle ÷ 10°) and ln of a fillet in [0.05, 1]·m
_SCALE = [10.0 if f == "tooth.profile_angle_deg" else 1.0 for f, _ in FIT_BOUNDS.values()]
_Z_LO = (*(lo / k for (_, (lo, _)), k in zip(FIT_BOUNDS.values(), _SCALE)), math.log(0.05))
_Z_HI = (*(hi / k for (_, (_, hi)), k in zip(FIT_BOUNDS.values(), _SCALE)), math.log(1.00))


def reference_values(design: Design, mat: Material | str = "4340", *, n_psi: int = 12, refine: int = 1,
                     auto_fillet: bool = True, load_sharing: bool = True) -> dict[str, Any]:  # fmt: skip
    """The full-model numbers the reduced model stands for, for one design: its automatic FS root
    fillet (if ``auto_fillet``; else the design's own), the FE root stress per N/mm at the pitch
    point (``refine``) overall and per segment, the largest tooth load per N·m (the load sharing at
    ``n_psi``, the rating's default; skipped without ``load_sharing``) and the features.  Seconds
    per design (the fillet sizing ≈ 3 s, the FE ≈ 1 s, the load sharing ≈ 0.3 s)."""
    from ..analysis.fillets import largest_fs_root_fillet
    from ..meshing.cs import cs_curve
    from .fe import pitch_point_s, tooth_fe
    from .loadshare import load_sharing as _load_sharing

    mt = material(mat)
    if auto_fillet:
        sz = largest_fs_root_fillet(design.with_(**{"fillets.cs_root": 0.0}))
        if not sz.coefficient > 0:
            raise ParameterError("fillets.fs_root", 0.0, "a design with room for a root fillet")
        design = design.with_(**{"fillets.fs_root": sz.coefficient})
    fe = tooth_fe(design, mt.E_MPa, mt.nu, pitch_point_s(design), 1.0, face_width_mm=1.0, refine=refine)
    out = {"fillet_coeff": design.fillets.fs_root, "k_MPa_per_N_per_mm": fe.root_stress_MPa,
           "k_segment": fe.root_stress_segment, "k_by_segment": dict(fe.root_stress_by_segment),
           "features": root_features(design).as_dict(), "design": design}  # fmt: skip
    if load_sharing:
        ls = _load_sharing(design, 1.0, n_psi=n_psi, E_MPa=mt.E_MPa, cs=cs_curve(design), psi_span="pitch")
        out.update(F_max_per_Nm=ls.max_load_N, n_loaded_min=int(ls.n_loaded.min()),
                   n_loaded_max=int(ls.n_loaded.max()))  # fmt: skip
    return out


def sample_designs(base: Design, n: int, seed: int) -> list[Design]:
    """``n`` uniform random designs over :data:`FIT_BOUNDS` about ``base`` (seeded, NumPy's
    default generator); candidates whose profile is impossible are skipped and redrawn."""
    rng = np.random.default_rng(seed)
    out: list[Design] = []
    tries = 0
    while len(out) < n:
        tries += 1
        if tries > 100 * n:  # pragma: no cover - the bounds hold mostly valid profiles
            raise ParameterError("sample_designs", n, "bounds with valid profiles")
        changes = {f: float(lo + (hi - lo) * rng.random()) for f, (lo, hi) in FIT_BOUNDS.values()}
        try:
            d = base.with_(**changes, name=f"{base.name}-s{seed}-{len(out)}")
        except SwgcadError:
            continue
        out.append(d)
    return out


def _one_reference(args: tuple[int, Design, int, str, int, bool]) -> dict[str, Any] | None:
    """One sample design: the FE at its automatic fillet and at two random smaller ones (and the
    load sharing at the automatic one, if asked); None if it has no room for a fillet."""
    from .fe import pitch_point_s, tooth_fe

    i, d, seed, mat, refine, with_load = args
    try:
        r = reference_values(d, mat, refine=refine, load_sharing=with_load)
    except SwgcadError:
        return None
    dd, mt = r["design"], material(mat)
    rng = np.random.default_rng([seed, i])
    points = [(r["fillet_coeff"], r["k_MPa_per_N_per_mm"], r["k_by_segment"])]
    for _ in range(2):
        c = float(r["fillet_coeff"] * (0.35 + 0.65 * rng.random()))
        d2 = dd.with_(**{"fillets.fs_root": c})
        try:
            fe = tooth_fe(d2, mt.E_MPa, mt.nu, pitch_point_s(d2), 1.0, face_width_mm=1.0, refine=refine)
        except SwgcadError:
            continue
        points.append((c, fe.root_stress_MPa, dict(fe.root_stress_by_segment)))
    return {"design": dd, "r_m": dd.r_m, "F_max_per_Nm": r.get("F_max_per_Nm"), "points": points}


def _references(base: Design, n: int, seed: int, mat: str, refine: int, workers: int, with_load: bool):
    jobs = [(i, d, seed, mat, refine, with_load) for i, d in enumerate(sample_designs(base, n, seed))]
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers) as ex:
            refs = list(ex.map(_one_reference, jobs))
    else:
        refs = [_one_reference(j) for j in jobs]
    return [r for r in refs if r is not None], len(refs)


def _segment_target(by_segment: dict[str, float], branch: str) -> float:
    if branch == "fillet":
        return max(by_segment.get("fillet", 0.0), by_segment.get("root", 0.0))
    return by_segment.get("concave", 0.0)


def _fit(refs: list[dict[str, Any]], rho_min: float, record: dict[str, Any]) -> ReducedModel:
    pts = [(r["design"], c, k, by) for r in refs for c, k, by in r["points"] if c >= rho_min]
    secs = [root_sections(d, c) for d, c, _, _ in pts]  # once per point, for the branches and the residual
    branches: dict[str, tuple[float, ...]] = {}
    for b in BRANCHES:
        rows = []
        for (d, _, _, by), sec in zip(pts, secs):
            sb = sec[b]
            if sb is not None and _segment_target(by, b) > 0:
                rows.append((sb.terms(), math.log(_segment_target(by, b) * d.m)))
        coef, *_ = np.linalg.lstsq(np.array([t for t, _ in rows]), np.array([y for _, y in rows]), rcond=None)
        branches[b] = tuple(map(float, coef))
    lo, hi = np.array(_Z_LO), np.array(_Z_HI)
    centers, residuals = [], []
    for (d, c, k, _), sec in zip(pts, secs):
        base = max(
            math.exp(float(np.dot(branches[b], sb.terms()))) / d.m for b in BRANCHES if (sb := sec[b]) is not None
        )
        centers.append(tuple(map(float, (np.array([*_variables(d), math.log(c)]) - lo) / (hi - lo))))
        residuals.append(math.log(k / base))
    with_f = [r for r in refs if r["F_max_per_Nm"] is not None]
    if not with_f:
        raise ParameterError("fit sample", len(refs), "designs with their load sharing (the proxy's fit)")
    V = np.array([[1.0, *_variables(r["design"])] for r in with_f])
    yf = np.log([r["F_max_per_Nm"] * r["r_m"] / 1000 for r in with_f])
    cf, *_ = np.linalg.lstsq(V, yf, rcond=None)
    rf = np.expm1(V @ cf - yf)
    r0 = np.expm1(np.array(residuals))
    record = {**record, "f_residual_max_pct": float(100 * np.max(np.abs(rf))),
              "f_residual_rms_pct": float(100 * np.sqrt(np.mean(rf**2))), "n_designs": len(refs),
              "n_k_points": len(pts), "branch_residual_max_pct": float(100 * np.max(np.abs(r0))),
              "branch_residual_rms_pct": float(100 * np.sqrt(np.mean(r0**2)))}  # fmt: skip
    return ReducedModel(branches, _Z_LO, _Z_HI, tuple(centers), tuple(residuals), tuple(map(float, cf)), rho_min,
                        record)  # fmt: skip


def validation_errors(model: ReducedModel, refs: list[dict[str, Any]]) -> dict[str, Any]:
    """The relative errors of :func:`~.reduced.reduced_root_stress` against the FE on ``refs``
    (the output of the sampling above), in the fit domain and out of it."""
    inside: list[float] = []
    outside: list[float] = []
    auto: list[float] = []
    for r in refs:
        for j, (c, k, _) in enumerate(r["points"]):
            e = reduced_root_stress(r["design"], c, model) / k - 1
            (inside if in_fit_domain(r["design"], c, model) else outside).append(e)
            if j == 0 and in_fit_domain(r["design"], c, model):
                auto.append(e)

    def stats(v: list[float]) -> dict[str, float | int]:
        a = np.abs(np.array(v)) if v else np.zeros(0)
        return {"n": len(v), "max_pct": float(100 * a.max()) if v else 0.0,
                "rms_pct": float(100 * np.sqrt(np.mean(a**2))) if v else 0.0}  # fmt: skip

    return {"in_domain": stats(inside), "auto_fillets": stats(auto), "out_of_domain": stats(outside)}


def fit_reduced_model(n: int = 128, seed: int = 14, *, base: Design | None = None, mat: Material | str = "4340",
                      refine: int = 1, rho_min: float = 0.15, workers: int = 1, n_validate: int = 32,
                      validate_seed: int = 2828, progress: Any = None) -> ReducedModel:  # fmt: skip
    """Refit the reduced model (module docstring): ``n`` designs of seed ``seed`` about ``base``
    (default paper-optimized) for the fit, ``n_validate`` of ``validate_seed`` to measure it (their
    errors go into the record).  ``progress(stage)`` is called before each sample if given."""
    from ..params import preset

    base = preset("paper-optimized") if base is None else base
    name = mat if isinstance(mat, str) else mat.name
    if progress:
        progress("fit sample")
    refs, n_tried = _references(base, n, seed, name, refine, workers, True)
    record: dict[str, Any] = {"date": datetime.date.today().isoformat(), "base": base.name, "n": n, "seed": seed,
                              "material": name, "fe_refine": refine, "n_failed": n_tried - len(refs),
                              "fillet": "auto (largest_fs_root_fillet) and two random 35-100 % of it",
                              "interpolant": "thin-plate spline of the log residual, degree 1, no smoothing"}  # fmt: skip
    model = _fit(refs, rho_min, record)
    if n_validate > 0:
        if progress:
            progress("validation sample")
        vrefs, _ = _references(base, n_validate, validate_seed, name, refine, workers, False)
        rec = {**model.record, "validation": {"seed": validate_seed, "n": n_validate,
                                              **validation_errors(model, vrefs)}}  # fmt: skip
        model = ReducedModel(model.branches, model.z_lo, model.z_hi, model.centers, model.residuals,
                             model.f_coeffs, model.rho_min, rec)  # fmt: skip
    return model


def write_model(model: ReducedModel, path: Any) -> None:
    """Write ``model`` as JSON, atomically (the format :data:`~.reduced.MODEL_FILE` is read in)."""
    import json

    write_text_atomic(path, json.dumps(model.as_dict(), indent=1, sort_keys=True) + "\n")
