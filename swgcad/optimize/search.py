"""Optimization of the tooth parameters (SPEC.md §8; seed §2): the seed's weighted sum with a
seeded, parallel differential evolution, and the Pareto front of (J, h_e) with NSGA-II.

The six variables of the seed (h_a*, w*, ρ_a*, ρ_f*, h_t*, δ) map to the design dataclasses;
any subset can be frozen.  An invalid candidate (a profile §3 forbids, a tooth that does not
mesh, a violated constraint) is a penalised point: never an exception, never a NaN.
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ..errors import ParameterError, SwgcadError
from ..geometry._frozen import freeze
from ..params import Design

if TYPE_CHECKING:
    from ..analysis.backlash import FlankGrid

__all__ = ["VARIABLES", "DesignSpace", "Objective", "Evaluation", "OptimizationResult", "optimize", "pareto_front",
           "ParetoFront", "random_search", "RandomSearchResult", "RobustCriterion", "OBJECTIVES"]  # fmt: skip

# name -> (section, field, default bounds around the paper case)
VARIABLES: dict[str, tuple[str, str, tuple[float, float]]] = {
    "addendum": ("tooth", "addendum", (0.50, 0.80)),
    "deflection_coeff": ("wave_generator", "deflection_coeff", (0.90, 1.10)),
    "rho_convex": ("tooth", "rho_convex", (1.00, 2.00)),
    "rho_concave": ("tooth", "rho_concave", (1.20, 2.40)),
    "line_height": ("tooth", "line_height", (0.00, 0.30)),
    "profile_angle_deg": ("tooth", "profile_angle_deg", (6.0, 16.0)),
}
PENALTY = 100.0
"""Objective value of an invalid candidate (a feasible F is O(1)); infeasible ones add their violation."""


@dataclass(frozen=True)
class DesignSpace:
    """The free variables and their bounds; everything else comes from ``base``."""

    base: Design
    bounds: dict[str, tuple[float, float]] = field(default_factory=lambda: {k: v[2] for k, v in VARIABLES.items()})

    def __post_init__(self) -> None:
        for k, (lo, hi) in self.bounds.items():
            if k not in VARIABLES:
                raise ParameterError("optimize variable", k, "one of " + ", ".join(VARIABLES))
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ParameterError(f"bounds of {k}", (lo, hi), "finite lo < hi")

    @property
    def names(self) -> list[str]:
        return list(self.bounds)

    def x0(self) -> NDArray[np.float64]:
        """The base design as a vector (clipped into the bounds)."""
        return np.array([min(max(self.value(self.base, k), lo), hi) for k, (lo, hi) in self.bounds.items()])

    @staticmethod
    def value(design: Design, name: str) -> float:
        sec, f, _ = VARIABLES[name]
        return float(getattr(getattr(design, sec), f))

    def design(self, x: NDArray[np.float64], name: str | None = None) -> Design:
        """The design at ``x`` (raises ParameterError if the profile is impossible)."""
        changes: dict[str, Any] = {f"{VARIABLES[k][0]}.{VARIABLES[k][1]}": float(v) for k, v in zip(self.names, x)}
        if name:
            changes["name"] = name
        return self.base.with_(**changes)


class RobustCriterion(Protocol):
    """What :class:`Objective` asks of its ``robust`` option: the figures of a design under
    tolerances, ``j_quantile_mm`` (the backlash quantile, mm) and ``p_interference`` (0 … 1)."""

    def __call__(self, design: Design) -> Mapping[str, float]: ...


def _takes_grid(criterion: Any) -> bool:
    """Whether ``criterion`` is callable as criterion(design, grid=…)."""
    if not callable(criterion):
        return False
    try:
        params = inspect.signature(criterion).parameters.values()
    except (TypeError, ValueError):  # pragma: no cover - a builtin without a signature
        return False
    return any(p.name == "grid" or p.kind is inspect.Parameter.VAR_KEYWORD for p in params)


@dataclass(frozen=True)
class Evaluation:
    F: float
    J_um: float
    h_e_mm: float
    feasible: bool
    reason: str = ""
    torque_Nm: float = math.nan  # the strength criterion's rated torque (NaN without one)


@dataclass(frozen=True)
class Objective:
    """F = w1·J/j_ref + w2·(1 − h_e/h_ref) (seed §2.1), with the constraints of SPEC §8.

    metric : ``g2`` (envelope CS), ``j_min`` or ``peak`` (any other CS), ``auto`` = g2 for the
        envelope without allowance, else j_min
    robust : None (default: the nominal metric above), or a robust criterion, a picklable
        callable design -> {"j_quantile_mm": …, "p_interference": …} such as
        :class:`swgcad.manufacture.montecarlo.RobustBacklash` (a seeded tolerance Monte Carlo with
        common random numbers, so the objective is reproducible): then J is that backlash quantile
        under the tolerances and P(interference) ≤ ``p_interference_max`` is a constraint.  With
        ``weights=(0, 1)`` this is "h_e subject to P(interference) ≤ p".  (optimize does not import
        manufacture: the criterion is passed in, tests/test_layering.py)
    min_top_land : minimum FS top land and CS tip thickness, × m
    fast : solver sampling used inside the loop (n_profile, n_phi); the result is re-analysed
        at full resolution afterwards
    strength : None, or a strength criterion design -> rated torque, N·m, such as
        :class:`swgcad.strength.reduced.ReducedStrength`.  One that takes ``grid=`` is handed
        the design's clearance (:func:`swgcad.analysis.backlash.flank_grid`) against the
        design's own CS on ``strength_grid`` tooth positions, computed once per evaluation and
        shared with the backlash (which keeps 121 positions otherwise).  721 by default, the load sharing's own: on 16
        random designs the criterion there is within 2.6 % of 5761 positions (median 0.1 %), on
        241 within 4.3 % (median 0.9 %) at 0.07 s a grid instead of 0.17 s; the front's best
        torques, chosen by the loop, stood 2.5 % above their rating on 2881 with 721 and 7.5 %
        with 241 (measured 2026-12-23, README; six of the designs are checked in
        tests/test_optimize_strength.py)
    """

    space: DesignSpace
    weights: tuple[float, float] = (0.7, 0.3)
    j_ref_um: float = 1.0
    h_ref_mm: float | None = None
    metric: str = "auto"
    min_top_land: float = 0.1
    fast: tuple[int, int] = (300, 541)
    robust: RobustCriterion | None = None
    p_interference_max: float = 0.05
    strength: Callable[..., float] | None = None
    weight_torque: float = 0.0
    torque_ref_Nm: float = 100.0
    strength_grid: int = 721

    def __post_init__(self) -> None:
        if self.strength is not None and not callable(self.strength):
            raise ParameterError("strength", self.strength, "None or a strength criterion design -> rated "
                                 "torque, N·m, e.g. swgcad.strength.reduced.ReducedStrength")  # fmt: skip
        from ..analysis.backlash import check_count

        check_count("strength_grid", self.strength_grid, 21, 100_001)
        if not (self.weight_torque >= 0 and math.isfinite(self.weight_torque)):
            raise ParameterError("weight_torque", self.weight_torque, "a non-negative number")
        if not self.torque_ref_Nm > 0:
            raise ParameterError("torque_ref_Nm", self.torque_ref_Nm, "a positive torque, N·m")
        if self.robust is not None and not callable(self.robust):
            raise ParameterError("robust", self.robust, "None or a robust criterion (design -> figures), e.g. "
                                 "swgcad.manufacture.montecarlo.RobustBacklash")  # fmt: skip
        p = self.p_interference_max
        if isinstance(p, bool) or not isinstance(p, (int, float)) or not 0.0 < float(p) < 1.0:
            raise ParameterError("p_interference_max", p, "a probability in (0, 1)")
        w1, w2 = self.weights
        if not (w1 >= 0 and w2 >= 0 and w1 + w2 > 0 and math.isfinite(w1 + w2)):
            raise ParameterError("weights", self.weights, "two non-negative numbers, not both 0")
        if self.metric not in ("auto", "g2", "j_min", "peak"):
            raise ParameterError("metric", self.metric, "one of auto, g2, j_min, peak")
        if not self.j_ref_um > 0:
            raise ParameterError("j_ref_um", self.j_ref_um, "a positive number of µm")

    @property
    def resolved_metric(self) -> str:
        if self.metric != "auto":
            return self.metric
        a = self.space.base.analysis
        return "g2" if a.cs_definition == "envelope" and a.flank_allowance_um == 0 else "j_min"

    @property
    def h_ref(self) -> float:
        from ..analysis.summary import effective_height

        return self.h_ref_mm if self.h_ref_mm is not None else effective_height(self.space.base)

    def evaluate(self, x: NDArray[np.float64]) -> Evaluation:
        from ..analysis.summary import effective_height

        try:
            d = self.space.design(x)
            d = d.with_(**{"analysis.n_profile": self.fast[0], "analysis.n_phi": self.fast[1]})
            J_mm, j_min, tol_mm, cs_top, grid = self._metric(d)
        except SwgcadError as err:
            return Evaluation(PENALTY, math.nan, math.nan, False, str(err))
        h_e = effective_height(d)
        viol = 0.0
        why = []
        m = d.m
        if 2 * d.geometry().x_A < self.min_top_land * m:
            viol += (self.min_top_land * m - 2 * d.geometry().x_A) / m
            why.append("FS top land")
        if not cs_top >= self.min_top_land * m:
            viol += (self.min_top_land * m - (cs_top if math.isfinite(cs_top) else 0.0)) / m
            why.append("CS top land")
        # no interference, for every metric: the one signed clearance (swgcad.clearance) against ε
        if j_min < -tol_mm:
            viol += -j_min * 1e3 / self.j_ref_um
            why.append("interference")
        if self.robust is not None:
            # the robust objective: J is the criterion's backlash quantile under the tolerances,
            # and the drives made to them must interfere with probability at most p_interference_max
            try:
                fig = self.robust(d)
            except SwgcadError as err:
                return Evaluation(PENALTY, math.nan, h_e, False, f"robust criterion: {err}")
            J_mm = float(fig["j_quantile_mm"])
            p_int = float(fig["p_interference"])
            if p_int > self.p_interference_max:
                viol += 10.0 * (p_int - self.p_interference_max)
                why.append(f"P(interference) {p_int:.3g} > {self.p_interference_max:g}")
        if not math.isfinite(J_mm):
            return Evaluation(PENALTY, math.nan, h_e, False, "no clearance found")
        T = math.nan
        if self.strength is not None and viol == 0:
            # the strength criterion (passed in: optimize does not import strength), e.g. the
            # reduced rated torque; a design it cannot rate is a penalised point
            try:
                T = float(self.strength(d, grid=grid) if grid is not None else self.strength(d))
            except SwgcadError as err:
                return Evaluation(PENALTY, J_mm * 1e3, h_e, False, f"strength criterion: {err}")
            if not math.isfinite(T):
                return Evaluation(PENALTY, J_mm * 1e3, h_e, False, "strength criterion: no rated torque")
        w1, w2 = self.weights
        F = w1 * max(J_mm, 0.0) * 1e3 / self.j_ref_um + w2 * (1 - h_e / self.h_ref)
        if self.strength is not None and self.weight_torque > 0 and math.isfinite(T):
            F += self.weight_torque * (1 - T / self.torque_ref_Nm)  # the weighted sum, kept as an option
        if viol > 0:
            return Evaluation(10.0 + viol, J_mm * 1e3, h_e, False, ", ".join(why))
        return Evaluation(float(F), J_mm * 1e3, h_e, True, "", T)

    @property
    def _takes_grid(self) -> bool:
        return self.strength is not None and _takes_grid(self.strength)

    def _metric(self, d: Design) -> tuple[float, float, float, float, FlankGrid | None]:
        """(J, j_min, ε, CS top land) in mm: the objective's metric, the constraint's clearance;
        and the clearance grid they read (for the strength criterion's load sharing)."""
        from ..analysis.backlash import backlash, flank_grid
        from ..analysis.summary import second_conjugate_gap, tooth_figures
        from ..meshing.conjugate import solve
        from ..meshing.cs import cs_curve, curve_from_solve

        if self.resolved_metric == "g2":
            cs = solve(d)
            g2 = second_conjugate_gap(cs, against=curve_from_solve(cs))
            J = g2 if math.isfinite(g2) else 1e-3 * self.j_ref_um * 10
            # g2 is the bare envelope's; the clearance, its interference constraint and the
            # strength criterion read the CS the design has (its fillets), as the analysis does
            curve = cs_curve(d, solved=cs)
        else:
            curve = cs_curve(d)
        fine = self._takes_grid
        n_grid = self.strength_grid if fine else 121
        grid = flank_grid(d, curve, n_grid)
        b = backlash(d, cs=curve, n_psi=90, n_grid=n_grid, detail=False, grid=grid)
        if self.resolved_metric != "g2":
            J = b.j_min if self.resolved_metric == "j_min" else b.peak
        return J, b.j_min, b.tol.clear_mm, tooth_figures(d, curve).cs_top_land_mm, grid if fine else None

    def __call__(self, x: NDArray[np.float64]) -> float:
        return self.evaluate(np.asarray(x, dtype=float)).F


@dataclass(frozen=True)
class OptimizationResult:
    x: NDArray[np.float64]
    design: Design
    evaluation: Evaluation
    history: list[dict[str, float]]
    n_evaluations: int
    elapsed_s: float
    settings: Mapping[str, Any]

    def __post_init__(self) -> None:
        freeze(self)  # read-only arrays and settings: a result is a value

    @property
    def evaluations_per_s(self) -> float:
        return self.n_evaluations / self.elapsed_s if self.elapsed_s > 0 else math.nan


class _Minimised:
    """A plain picklable callable for the worker processes of differential evolution."""

    def __init__(self, objective: Objective) -> None:
        self.objective = objective

    def __call__(self, x):
        return self.objective(x)


def optimize(objective: Objective, *, seed: int = 0, workers: int = 1, maxiter: int = 25, popsize: int = 8,
             polish: bool = False, progress: Callable[[dict[str, float]], None] | None = None,
             name: str | None = None) -> OptimizationResult:  # fmt: skip
    """Minimise the weighted sum with scipy's differential evolution (seeded; ``workers`` > 1
    evaluates a generation in parallel, deferred updating so the result does not depend on the
    worker count).  ``polish`` adds a bounded L-BFGS-B step from the best point."""
    from scipy.optimize import differential_evolution

    space = objective.space
    bounds = [space.bounds[k] for k in space.names]
    history: list[dict[str, float]] = []
    t0 = time.perf_counter()

    def cb(intermediate_result):
        h = {"generation": len(history) + 1, "best_F": float(intermediate_result.fun),
             "elapsed_s": time.perf_counter() - t0}  # fmt: skip
        history.append(h)
        if progress:
            progress(h)

    res = differential_evolution(
        _Minimised(objective), bounds, seed=seed, workers=workers, maxiter=maxiter, popsize=popsize,
        polish=polish, updating="deferred", callback=cb, x0=space.x0(), tol=0, atol=0,
    )  # fmt: skip
    elapsed = time.perf_counter() - t0
    ev = objective.evaluate(res.x)
    design = space.design(res.x, name=name or f"{space.base.name}-opt")
    settings = {"optimizer": "scipy.differential_evolution", "seed": seed, "workers": workers, "maxiter": maxiter,
                "popsize": popsize, "polish": polish, "weights": list(objective.weights),
                "j_ref_um": objective.j_ref_um, "h_ref_mm": objective.h_ref, "metric": objective.resolved_metric,
                "min_top_land_m": objective.min_top_land, "bounds": {k: list(v) for k, v in space.bounds.items()},
                "fast_sampling": list(objective.fast)}  # fmt: skip
    if objective.robust is not None:
        describe = getattr(objective.robust, "describe", None)
        settings["robust"] = describe() if callable(describe) else repr(objective.robust)
        settings["p_interference_max"] = objective.p_interference_max
    return OptimizationResult(np.asarray(res.x), design, ev, history, int(res.nfev), elapsed, settings)


@dataclass(frozen=True)
class RandomSearchResult:
    """The best feasible candidate of :func:`random_search` (``x`` and ``evaluation`` None if no
    candidate was feasible) and how many of the ``n`` were feasible."""

    x: NDArray[np.float64] | None
    evaluation: Evaluation | None
    n_feasible: int
    n: int

    def __post_init__(self) -> None:
        freeze(self)


def random_search(objective: Objective, n: int, seed: int = 0) -> RandomSearchResult:
    """Best of ``n`` uniform random candidates (a baseline for the tests)."""
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] for b in objective.space.bounds.values()])
    hi = np.array([b[1] for b in objective.space.bounds.values()])
    best_x: NDArray[np.float64] | None = None
    best: Evaluation | None = None
    nfeas = 0
    for _ in range(n):
        x = lo + (hi - lo) * rng.random(len(lo))
        e = objective.evaluate(x)
        nfeas += e.feasible
        if e.feasible and (best is None or e.F < best.F):
            best_x, best = x, e
    return RandomSearchResult(best_x, best, nfeas, n)


OBJECTIVES = ("backlash", "height", "torque")
"""What :func:`pareto_front` can trade: J (minimised), h_e and the rated torque (maximised)."""


@dataclass(frozen=True)
class ParetoFront:
    """The non-dominated feasible points of :func:`pareto_front`, ordered by J.

    x : (P, V) design variables (columns in ``names``); J_um : (P,) backlash metric, µm;
    h_e_mm : (P,) effective meshing height, mm; elapsed_s : wall time; settings : of the run;
    torque_Nm : (P,) the strength criterion's rated torque, N·m (NaN where it was not asked)
    """

    x: NDArray[np.float64]
    J_um: NDArray[np.float64]
    h_e_mm: NDArray[np.float64]
    names: tuple[str, ...]
    elapsed_s: float
    settings: Mapping[str, Any] = field(default_factory=dict)
    torque_Nm: NDArray[np.float64] = field(default_factory=lambda: np.empty(0))

    def __post_init__(self) -> None:
        freeze(self)


class _Row:
    """A picklable row evaluation for the worker processes of :func:`pareto_front`:
    x -> (F, G) with F = [J µm, −h_e mm, (−T N·m)] and the constraint violation G."""

    def __init__(self, objective: Objective, objectives: tuple[str, ...]) -> None:
        self.objective, self.objectives = objective, objectives

    def __call__(self, x):
        e = self.objective.evaluate(np.asarray(x, dtype=float))
        vals = {"backlash": max(e.J_um, 0.0) if math.isfinite(e.J_um) else 1e3,
                "height": -(e.h_e_mm if math.isfinite(e.h_e_mm) else 0.0),
                "torque": -(e.torque_Nm if math.isfinite(e.torque_Nm) else 0.0)}  # fmt: skip
        g = 0.0 if e.feasible else 1.0 + (e.F - 10.0 if e.F < PENALTY else PENALTY)
        return [vals[k] for k in self.objectives], g


def _non_dominated(F: NDArray[np.float64]) -> NDArray[np.bool_]:
    """(N,) True where no other row is at least as good in every column and better in one."""
    le = (F[:, None, :] <= F[None, :, :]).all(axis=2)
    lt = (F[:, None, :] < F[None, :, :]).any(axis=2)
    return np.asarray(~(le & lt).any(axis=0), dtype=bool)


def pareto_front(objective: Objective, *, seed: int = 0, pop_size: int = 32, n_gen: int = 20,
                 progress: Callable[[dict[str, float]], None] | None = None,
                 objectives: tuple[str, ...] = ("backlash", "height"), algorithm: str = "nsga2",
                 workers: int = 1) -> ParetoFront:  # fmt: skip
    """The trade-off of ``objectives`` (two or three of :data:`OBJECTIVES`: minimise J, maximise
    h_e, maximise the rated torque of ``objective.strength``) with pymoo's NSGA-II (``algorithm=
    "nsga2"``) or NSGA-III (``"nsga3"``, Das–Dennis reference directions), constraints as in the
    weighted sum.  Seeded; ``workers`` > 1 evaluates each generation in a process pool (the rows
    are independent and the objective is picklable, so the front does not depend on it).
    Returns the non-dominated feasible points."""
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem as PymooProblem
    from pymoo.optimize import minimize

    objectives = tuple(objectives)
    if len(objectives) < 2 or len(set(objectives)) != len(objectives) or not set(objectives) <= set(OBJECTIVES):
        raise ParameterError("objectives", ",".join(objectives), "two or three distinct of " + ", ".join(OBJECTIVES))
    if "torque" in objectives and objective.strength is None:
        raise ParameterError("objectives", "torque", "an Objective with a strength criterion (Objective(strength=…))")
    if algorithm not in ("nsga2", "nsga3"):
        raise ParameterError("algorithm", algorithm, "nsga2 or nsga3")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError("workers", workers, "a whole number >= 1")
    space = objective.space
    lo = np.array([b[0] for b in space.bounds.values()])
    hi = np.array([b[1] for b in space.bounds.values()])
    row = _Row(objective, objectives)
    pool = None
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(workers)
    n_obj = len(objectives)

    class Problem(PymooProblem):
        def __init__(self):
            super().__init__(n_var=len(lo), n_obj=n_obj, n_ieq_constr=1, xl=lo, xu=hi)

        def _evaluate(self, X, out, *args, **kwargs):
            rows = list(pool.map(row, list(X))) if pool is not None else [row(x) for x in X]
            out["F"] = np.array([r[0] for r in rows], dtype=float)
            out["G"] = np.array([[r[1]] for r in rows], dtype=float)

    t0 = time.perf_counter()

    class CB(Callback):
        def notify(self, algorithm):
            if progress:
                progress({"generation": algorithm.n_gen, "elapsed_s": time.perf_counter() - t0})

    if algorithm == "nsga2":
        from pymoo.algorithms.moo.nsga2 import NSGA2

        alg = NSGA2(pop_size=pop_size)
    else:
        from pymoo.algorithms.moo.nsga3 import NSGA3
        from pymoo.util.ref_dirs import get_reference_directions

        alg = NSGA3(
            pop_size=pop_size,
            ref_dirs=get_reference_directions("das-dennis", n_obj, n_partitions=6 if n_obj == 3 else 12),
        )
    try:
        res = minimize(Problem(), alg, ("n_gen", n_gen), seed=seed, callback=CB(), verbose=False)
    finally:
        if pool is not None:
            pool.shutdown()
    X = np.atleast_2d(res.X) if res.X is not None else np.empty((0, len(lo)))
    F = np.atleast_2d(res.F) if res.F is not None else np.empty((0, n_obj))
    if len(F):
        keep = _non_dominated(F)
        X, F = X[keep], F[keep]
    order = np.argsort(F[:, 0], kind="stable") if len(F) else np.array([], int)
    X, F = X[order], F[order]
    col = {k: F[:, i] for i, k in enumerate(objectives)}
    nan = np.full(len(F), np.nan)
    ev: list[Evaluation] = []  # empty (falsy) unless computed below
    if "backlash" not in col or "height" not in col or ("torque" not in col and objective.strength is not None):
        ev = [objective.evaluate(x) for x in X]  # the figures not in the objectives, for the report
    J = col["backlash"] if "backlash" in col else np.array([e.J_um for e in ev])
    h = -col["height"] if "height" in col else np.array([e.h_e_mm for e in ev])
    T = -col["torque"] if "torque" in col else (np.array([e.torque_Nm for e in ev]) if ev else nan)
    settings = {"optimizer": f"pymoo {algorithm.upper()}", "seed": seed, "pop_size": pop_size, "n_gen": n_gen,
                "objectives": list(objectives), "workers": workers}  # fmt: skip
    if objective.strength is not None:
        describe = getattr(objective.strength, "describe", None)
        settings["strength"] = describe() if callable(describe) else repr(objective.strength)
    return ParetoFront(X, J, h, tuple(space.names), time.perf_counter() - t0, settings, T)
