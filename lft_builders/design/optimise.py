"""Optimisers on a :class:`~lft_builders.design.problem.DesignProblem`.

* :func:`minimise_power` -- scipy SLSQP on the cruise power with the flutter constraint
  ``V_f / V_required - 1 >= 0``; objective and constraint gradients are analytic (see
  :mod:`lft_builders.design.flutter`). Variables are scaled to [0, 1].
* :func:`mass_drag_front` -- pymoo NSGA-II (Deb et al. 2002) on (added mass, drag increment) with the
  flutter constraint; every evaluated design is kept and the front is the non-dominated feasible set
  of all of them (:func:`mulft.pareto.non_dominated`). pymoo is the optional extra ``optimise``,
  imported only here.

Examples
--------
>>> from lft_builders.structure.beam import goland_wing
>>> from lft_builders.design.variables import BeamDesign, DesignVariable
>>> from lft_builders.design.flutter import FlutterConstraint
>>> from lft_builders.design.objectives import CruiseModel
>>> from lft_builders.design.problem import DesignProblem
>>> d = BeamDesign(goland_wing(n_elements=8), [DesignVariable("ei_scale", 0, 1.0, 2.0, 1.0)],
...                segments=1, n_basis=4)
>>> prob = DesignProblem(d, FlutterConstraint(d, rho_kgm3=1.225, speed_max_mps=250.0),
...                      CruiseModel(2000.0, 100.0, 1.225, 20.0, 8.0), speed_required_mps=120.0)
>>> res = minimise_power(prob)
>>> res.success, round(float(res.x[0]), 6)
(True, 1.0)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize

from mulft.pareto import non_dominated

__all__ = ["GradientResult", "FrontResult", "minimise_power", "mass_drag_front"]


@dataclass
class GradientResult:
    """SLSQP result.

    Attributes
    ----------
    x : (n,) ndarray
        Optimum design.
    evaluation : DesignEvaluation
        Its objectives and flutter speed.
    success : bool
        The optimiser converged AND the design is feasible.
    message : str
    n_iterations, n_flutter_solves : int
    """

    x: np.ndarray
    evaluation: object
    success: bool
    message: str
    n_iterations: int
    n_flutter_solves: int

    def to_dict(self) -> dict:
        return {"x": [float(v) for v in self.x], "evaluation": self.evaluation.to_dict(),
                "success": bool(self.success), "message": self.message,
                "n_iterations": int(self.n_iterations), "n_flutter_solves": int(self.n_flutter_solves)}


def minimise_power(problem, x0=None, *, maxiter: int = 60, ftol: float = 1e-9, n_starts: int = 1,
                   seed: int = 0) -> GradientResult:
    """Minimise the cruise power subject to the flutter constraint (SLSQP, analytic gradients).

    The feasible set is not convex (the critical flutter mode changes across the design space), so
    several starts may be asked for: the first is ``x0``, the others uniform random in the bounds;
    the best feasible converged result is returned.

    Parameters
    ----------
    problem : DesignProblem
    x0 : (n,) array, optional
        First start (default the baseline design).
    maxiter : int
        SLSQP iteration cap.
    ftol : float
        SLSQP tolerance on the normalised power.
    n_starts : int
        Number of starts.
    seed : int
        Seed of the random starts.

    Returns
    -------
    GradientResult
        ``n_flutter_solves`` counts all starts; ``message`` is that of the returned start.
    """
    d = problem.design
    lo, up = d.bounds
    rng = np.random.default_rng(seed)
    starts = [d.baseline if x0 is None else d.check(x0)]
    starts += [lo + (up - lo) * rng.random(d.n) for _ in range(int(n_starts) - 1)]
    best, total = None, 0
    for xs in starts:
        r = _slsqp(problem, xs, maxiter, ftol)
        total += r.n_flutter_solves
        if best is None or (r.success, -r.evaluation.power_w) > (best.success, -best.evaluation.power_w):
            best = r
    best.n_flutter_solves = total
    return best


def _slsqp(problem, x0, maxiter, ftol):
    d = problem.design
    lo, up = d.bounds
    span = up - lo
    z0 = (x0 - lo) / span
    count = [0]

    def to_x(z):
        return lo + span * np.clip(z, 0.0, 1.0)

    def f(z):
        v, g = problem.power(to_x(z))
        return v, g * span

    def c(z):
        count[0] += 1
        return problem.flutter_margin(to_x(z))

    cache = {}

    def cval(z):
        key = tuple(np.round(z, 15))
        if key not in cache:
            cache[key] = c(z)
        return cache[key]

    res = minimize(f, z0, jac=True, method="SLSQP", bounds=[(0.0, 1.0)] * d.n,
                   constraints=[{"type": "ineq", "fun": lambda z: cval(z)[0],
                                 "jac": lambda z: cval(z)[1] * span}],
                   options={"maxiter": int(maxiter), "ftol": float(ftol)})
    x = to_x(res.x)
    ev = problem.evaluate(x, keep=False)
    return GradientResult(x, ev, bool(res.success and ev.feasible), str(res.message), int(res.nit), count[0])


@dataclass
class FrontResult:
    """All designs evaluated by the genetic algorithm and their Pareto front.

    Attributes
    ----------
    evaluations : list of DesignEvaluation
        Every design evaluated, in order.
    front : (n_front,) int ndarray
        Indices (into ``evaluations``) of the non-dominated feasible designs, sorted by added mass.
    n_generations, population : int
    meta : dict
        Extra information stored with the result.
    """

    evaluations: list
    front: np.ndarray
    n_generations: int
    population: int
    meta: dict = field(default_factory=dict)

    def objectives(self) -> np.ndarray:
        """(n, 2) array of (added mass [kg], drag increment [N])."""
        return np.array([[e.added_mass_kg, e.drag_increment_n] for e in self.evaluations])

    def feasible(self) -> np.ndarray:
        return np.array([e.feasible for e in self.evaluations], dtype=bool)

    def to_dict(self) -> dict:
        return {"n_evaluations": len(self.evaluations), "n_feasible": int(self.feasible().sum()),
                "front": [self.evaluations[i].to_dict() for i in self.front],
                "n_generations": self.n_generations, "population": self.population, **self.meta}

    def plot(self, ax=None, *, power_contours=None, chosen=None, gradient_optimum=None):
        """Designs in the (added mass, drag increment) plane, the front, optional power contours.

        Parameters
        ----------
        ax : matplotlib Axes, optional
        power_contours : callable(dm_kg, dd_n) -> power [W], optional
            Draws iso-power lines over the plot.
        chosen, gradient_optimum : DesignEvaluation, optional
            Marked designs.

        Returns
        -------
        Axes
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(6.4, 4.8))
        F, ok = self.objectives(), self.feasible()
        ax.plot(F[~ok, 0], F[~ok, 1], "x", color="0.6", ms=3, label="infeasible (flutter)")
        ax.plot(F[ok, 0], F[ok, 1], ".", color="tab:blue", ms=3, label="feasible")
        fr = F[self.front]
        ax.plot(fr[:, 0], fr[:, 1], "o-", color="tab:red", ms=4, label="Pareto front")
        if power_contours is not None:
            xs = np.linspace(min(F[:, 0].min(), 0), F[:, 0].max(), 60)
            ys = np.linspace(min(F[:, 1].min(), 0), F[:, 1].max(), 60)
            X, Y = np.meshgrid(xs, ys)
            P = np.vectorize(power_contours)(X, Y)
            cs = ax.contour(X, Y, P, levels=12, colors="0.3", linewidths=0.6)
            ax.clabel(cs, fmt="%.0f W", fontsize=7)
        if chosen is not None:
            ax.plot(chosen.added_mass_kg, chosen.drag_increment_n, "*", ms=14, color="gold", mec="k",
                    label="chosen (min power on front)")
        if gradient_optimum is not None:
            ax.plot(gradient_optimum.added_mass_kg, gradient_optimum.drag_increment_n, "D", ms=7,
                    mfc="none", mec="tab:green", mew=2, label="SLSQP optimum")
        ax.set_xlabel("added mass [kg]")
        ax.set_ylabel("drag increment [N]")
        ax.legend(fontsize=8)
        return ax


def mass_drag_front(problem, *, population: int = 40, generations: int = 25, seed: int = 1,
                    include_baseline: bool = True, evaluate_batch=None) -> FrontResult:
    """NSGA-II on (added mass, drag increment) with the flutter constraint; every design kept.

    Parameters
    ----------
    problem : DesignProblem
    population : int
        Population size.
    generations : int
        Number of generations.
    seed : int
        Random seed (runs are reproducible).
    include_baseline : bool
        Put the baseline design in the initial population.
    evaluate_batch : callable(list of (n,) arrays) -> list of DesignEvaluation, optional
        Evaluates one generation at once, e.g. on the workers of an executor (see
        :mod:`lft_builders.design.tasks`); default: ``problem.evaluate`` in turn. Either way the
        designs are evaluated in the order pymoo proposes them, so the run is the same.

    Notes
    -----
    The initial population is uniform random in the bounds, but each coordinate is set to one of
    its bounds with probability 1/4 (either bound equally): optima of flutter-constrained sizing
    often sit on bounds (no plies in a segment), which a purely interior sample reaches slowly.

    Returns
    -------
    FrontResult
    """
    try:
        from pymoo.algorithms.moo.nsga2 import NSGA2
        from pymoo.core.problem import Problem
        from pymoo.optimize import minimize as pymoo_minimize
    except ImportError as exc:  # pragma: no cover - optional extra
        raise ImportError(f"the genetic algorithm needs pymoo (pip install 'mulft[optimise]'): {exc}") from exc

    d = problem.design
    lo, up = d.bounds
    evals = []
    if evaluate_batch is None:
        def evaluate_batch(xs):
            return [problem.evaluate(x, keep=False) for x in xs]

    class _Wrapped(Problem):
        def __init__(self):
            super().__init__(n_var=d.n, n_obj=2, n_ieq_constr=1, xl=lo, xu=up)

        def _evaluate(self, X, out, *args, **kwargs):
            evs = list(evaluate_batch([np.clip(x, lo, up) for x in np.atleast_2d(X)]))
            evals.extend(evs)
            out["F"] = np.array([[ev.added_mass_kg, ev.drag_increment_n] for ev in evs])
            out["G"] = np.array([[1.0 - ev.flutter_speed_mps / problem.v_target] for ev in evs])

    rng = np.random.default_rng(seed)
    X0 = lo + (up - lo) * rng.random((int(population), d.n))
    snap = rng.random(X0.shape)
    X0 = np.where(snap < 0.125, lo, np.where(snap < 0.25, up, X0))
    if include_baseline:
        X0[0] = d.baseline
    algo = NSGA2(pop_size=int(population), sampling=X0, eliminate_duplicates=True)
    pymoo_minimize(_Wrapped(), algo, ("n_gen", int(generations)), seed=int(seed), verbose=False)
    problem.history.extend(evals)
    F = np.array([[e.added_mass_kg, e.drag_increment_n] for e in evals])
    ok = np.array([e.feasible for e in evals], dtype=bool)
    idx = np.flatnonzero(ok)
    front = idx[non_dominated(F[idx])] if idx.size else idx
    # identical objective vectors (re-evaluated designs): keep one
    _, first = np.unique(np.round(F[front], 12), axis=0, return_index=True)
    front = front[np.sort(first)]
    front = front[np.argsort(F[front, 0])]
    return FrontResult(evals, front, int(generations), int(population))
