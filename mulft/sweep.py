"""mu over frequency for an uncertain state-space model.

``mu_sweep`` evaluates certified mu bounds of ``M(j omega) = Dzw + Cz (j omega I - A)^-1 Bw``
(the matrix seen by Delta) on a frequency grid, warm-starting each point from its neighbour,
refines the peak with a bounded Brent search, and can spread contiguous chunks of the grid over any
:class:`concurrent.futures.Executor` (a thread or process pool, or a dask client's
``get_executor()``).

Note that for purely real structures mu is discontinuous in frequency (Packard & Pandey (1993)): a grid
gives point values only. Use :func:`mulft.robust_stability`, which searches frequency together with
the parameters and certifies frequency intervals, for margins.

Examples
--------
>>> import numpy as np
>>> from mulft.blocks import BlockStructure, ComplexFull
>>> st = BlockStructure([ComplexFull("d", 1, 1)])
>>> plant = (np.array([[-1.0]]), np.array([[1.0]]), np.array([[2.0]]), np.zeros((1, 1)), st)
>>> sw = mu_sweep(plant, np.array([0.0, 1.0]), progress=False, refine=False)
>>> np.round(sw.upper, 4).tolist()   # |2 / (j w + 1)|
[2.0, 1.4142]
"""

from __future__ import annotations

import sys as _sys
import time
from dataclasses import dataclass, field

import numpy as np

from mulft.execution import run_tasks
from mulft.mu import mu
from mulft.plant import default_frequency_grid, plant_blocks, plant_freqresp
from mulft.serialize import json_float
from mulft.sweep_batch import solve_points

__all__ = ["MuSweep", "mu_sweep", "mu_solver", "DEFAULT_CHUNKS"]

DEFAULT_CHUNKS = 8
"""Chunks of the frequency grid given to an executor when ``n_chunks`` is not set."""


@dataclass
class _FailedPoint:
    """Stand-in result when the mu solver raised: the always-valid sigma_max bound."""

    upper: float
    lower: float = 0.0
    D: object = None
    G: object = None
    delta: object = None
    status: str = "solver_failed"
    method: str = "sigma_max"
    warm: object = None
    verified_upper: bool = True
    verified_lower: bool = False
    converged: bool = False
    message: str = ""

    def to_dict(self):
        return {"upper": self.upper, "lower": self.lower, "status": self.status,
                "method": self.method, "message": self.message}


def mu_solver(solver=None):
    """The matrix mu solver to use: ``solver`` itself, or :func:`mulft.mu` when it is None.

    Parameters
    ----------
    solver : callable, optional
        ``solver(m, structure, tol=..., warm_start=..., **options)`` returning a result with
        ``upper`` and ``lower``.
    """
    return mu if solver is None else solver


def _one_point(solver, m, structure, tol, warm, opts):
    try:
        return solver(m, structure, tol=tol, warm_start=warm, **opts)
    except Exception as exc:  # noqa: BLE001 - a failed point must not abort a sweep
        r = _FailedPoint(float(np.linalg.norm(m, 2)))
        r.message = f"{type(exc).__name__}: {exc}"
        return r


def _run_chunk(args, bar=None):
    solver, ms, structure, tol, opts = args
    try:
        return solve_points(mu_solver(solver), ms, structure, tol, opts, _one_point,
                            on_done=None if bar is None else bar.update)
    finally:
        if bar is not None:
            bar.close()


@dataclass
class MuSweep:
    """mu bounds over frequency.

    Attributes
    ----------
    omega : ndarray
        Frequencies (rad/s), sorted, including the refined peak points.
    upper, lower : ndarray
        mu upper and lower bounds at each frequency (dimensionless).
    results : list
        The per-frequency :class:`mulft.MuResult` objects (certificates ``D, G`` and ``delta``).
    peak_upper, peak_lower : float
        Largest upper / lower bound over the grid (and ``omega = inf`` when ``Dzw != 0``).
    peak_omega : float
        Frequency (rad/s) of ``peak_upper``; ``peak_lower_omega`` that of ``peak_lower``.
    at_infinity : MuResult or None
        Bounds of ``M(j inf) = Dzw`` when ``Dzw`` is not zero.
    structure : BlockStructure
    timings : dict
        Seconds spent in the grid and in the refinement.
    n_failed : int
        Frequencies whose solver failed (their bounds are the trivial ones).
    """

    omega: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    results: list
    structure: object = None
    at_infinity: object = None
    timings: dict = field(default_factory=dict)
    n_failed: int = 0

    @property
    def peak_index(self) -> int:
        return int(np.argmax(self.upper))

    @property
    def peak_upper(self) -> float:
        p = float(np.max(self.upper)) if self.upper.size else 0.0
        return max(p, float(self.at_infinity.upper)) if self.at_infinity is not None else p

    @property
    def peak_lower(self) -> float:
        p = float(np.max(self.lower)) if self.lower.size else 0.0
        return max(p, float(self.at_infinity.lower)) if self.at_infinity is not None else p

    @property
    def peak_omega(self) -> float:
        if self.at_infinity is not None and self.at_infinity.upper >= np.max(self.upper):
            return np.inf
        return float(self.omega[self.peak_index])

    @property
    def peak_lower_omega(self) -> float:
        if self.at_infinity is not None and self.at_infinity.lower >= np.max(self.lower):
            return np.inf
        return float(self.omega[int(np.argmax(self.lower))])

    def to_dict(self) -> dict:
        return {
            "omega_rad_s": self.omega.tolist(),
            "upper": self.upper.tolist(),
            "lower": self.lower.tolist(),
            "peak_upper": self.peak_upper,
            "peak_lower": self.peak_lower,
            "peak_omega_rad_s": json_float(self.peak_omega),
            "peak_lower_omega_rad_s": json_float(self.peak_lower_omega),
            "at_infinity": None if self.at_infinity is None else
            {"upper": float(self.at_infinity.upper), "lower": float(self.at_infinity.lower)},
            "status": [str(getattr(r, "status", "ok")) for r in self.results],
            "n_failed": int(self.n_failed),
            "timings_s": dict(self.timings),
            "structure": None if self.structure is None else self.structure.to_dict(),
        }

    def to_dataset(self):
        """The sweep as an ``xarray.Dataset`` on the ``frequency`` dimension (see
        :func:`mulft.labelled.mu_sweep_dataset`; needs xarray)."""
        from mulft.labelled import mu_sweep_dataset

        return mu_sweep_dataset(self)

    def to_dataframe(self):
        """The sweep as a pandas DataFrame indexed by frequency [rad/s] (needs xarray)."""
        return self.to_dataset().to_dataframe()

    def plot(self, ax=None, *, log=True):
        """Upper and lower bounds vs frequency (rad/s). Returns the axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        w = self.omega
        pos = w > 0
        plot = ax.semilogx if log and np.any(pos) else ax.plot
        sel = pos if log and np.any(pos) else slice(None)
        plot(w[sel], self.upper[sel], "-", label="mu upper bound")
        plot(w[sel], self.lower[sel], "--", label="mu lower bound")
        ax.plot([self.peak_omega] if np.isfinite(self.peak_omega) else [], [self.peak_upper] if
                np.isfinite(self.peak_omega) else [], "o", label="peak")
        ax.set_xlabel("frequency (rad/s)")
        ax.set_ylabel("mu")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        return ax


def _progress(total, enabled):
    if not enabled or not getattr(_sys.stderr, "isatty", lambda: False)():
        return None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc="mu sweep", unit="freq", leave=False)


def mu_sweep(sys, omega=None, *, tol=1e-3, executor=None, progress=True, refine=True,
             n_chunks=None, solver=None, refine_evals=16, **mu_options) -> MuSweep:
    """mu bounds of an uncertain state-space model over frequency.

    Parameters
    ----------
    sys : UncertainStateSpace or (A, Bw, Cz, Dzw, structure)
    omega : array_like, optional
        Frequencies in rad/s (``>= 0``). Default: :func:`default_frequency_grid` (includes 0,
        dense near lightly damped poles).
    tol : float
        Relative gap target passed to the matrix solver.
    executor : executor, optional
        Contiguous chunks of the grid are submitted to it (each chunk warm-starts internally) through
        :func:`mulft.execution.run_tasks`: any object with ``submit`` (process pools,
        ``distributed.Client.get_executor()``, MPI pools). Process pools need a picklable
        ``solver``. Default: serial, one warm-started chain.
    progress : bool, str or callable
        tqdm progress bar (only when stderr is a terminal and tqdm is installed); with chunks,
        any mode of :class:`mulft.execution.Progress`.
    refine : bool
        Bounded Brent search for the peak of the upper bound between the neighbouring grid points
        (and of the lower bound when its peak lies elsewhere); the points are added to the sweep.
    n_chunks : int, optional
        Number of contiguous chunks of the grid (default: 1 without an executor, else
        :data:`DEFAULT_CHUNKS`). The result depends on the chunks, not on the executor: a serial
        run with the same ``n_chunks`` gives the same bounds bit for bit.
    solver : callable, optional
        ``solver(M, structure, tol=, warm_start=, **mu_options) -> MuResult``; default
        :func:`mulft.mu`.
    refine_evals : int
        Maximum solver calls per refined peak.
    **mu_options
        Passed to the solver (e.g. ``lmi=False``, ``max_time=``).

    Returns
    -------
    MuSweep
    """
    a, b_w, c_z, d_zw, st = plant_blocks(sys)
    if omega is None:
        omega = default_frequency_grid(a)
    omega = np.unique(np.asarray(omega, dtype=float).ravel())
    if omega.size == 0 or np.any(~np.isfinite(omega)) or np.any(omega < 0):
        raise ValueError("omega must be a non-empty array of finite frequencies >= 0 (rad/s)")
    if not (tol > 0):
        raise ValueError(f"tol must be positive, got {tol!r}")
    ms = plant_freqresp(a, b_w, c_z, d_zw, omega)
    t0 = time.perf_counter()
    if executor is None and n_chunks is None:
        chunks = [ms]  # one warm-started chain over the whole grid
    else:
        # the chunking depends on n_chunks only (never on the executor or its worker count), so a
        # run on any backend equals the serial run with the same n_chunks, bit for bit
        k = int(n_chunks or DEFAULT_CHUNKS)
        if k < 1:
            raise ValueError(f"n_chunks must be >= 1, got {n_chunks!r}")
        chunks = [c for c in np.array_split(ms, min(k, len(ms))) if len(c)]
    jobs = [(solver, c, st, tol, mu_options) for c in chunks]
    bar = progress if callable(progress) or progress in ("log", "bar") else (
        "auto" if progress and len(chunks) > 1 else None)
    results = []
    if len(chunks) == 1 and executor is None:
        results = _run_chunk(jobs[0], _progress(len(omega), progress))
    else:
        for out in run_tasks(_run_chunk, jobs, executor=executor, progress=bar, desc="mu sweep chunks"):
            results.extend(out)
    t_grid = time.perf_counter() - t0
    sw = MuSweep(omega, np.array([float(r.upper) for r in results]),
                 np.array([float(r.lower) for r in results]), results, st)
    sw.timings["grid"] = t_grid
    f = mu_solver(solver)
    if np.any(d_zw):
        sw.at_infinity = _one_point(f, d_zw.astype(complex), st, tol, None, mu_options)
    if refine and omega.size >= 2:
        t1 = time.perf_counter()
        _refine_peaks(sw, f, (a, b_w, c_z, d_zw), tol, refine_evals, mu_options)
        sw.timings["refine"] = time.perf_counter() - t1
    sw.n_failed = sum(getattr(r, "status", "ok") == "solver_failed" for r in sw.results)
    return sw


def _refine_peaks(sw, f, plant, tol, max_evals, opts):
    from scipy.optimize import minimize_scalar

    targets = {int(np.argmax(sw.upper)): "upper"}
    il = int(np.argmax(sw.lower))
    if sw.lower[il] > 0 and il not in targets:
        targets[il] = "lower"
    new = []
    for i, which in targets.items():
        lo = sw.omega[max(i - 1, 0)]
        hi = sw.omega[min(i + 1, sw.omega.size - 1)]
        if hi <= lo:
            continue
        warm = getattr(sw.results[i], "warm", None)
        cache = {}

        def neg(w, warm=warm, which=which, cache=cache):
            m = plant_freqresp(*plant, np.array([w]))[0]
            r = _one_point(f, m, sw.structure, tol, warm, opts)
            cache[w] = r
            return -float(getattr(r, which))

        try:
            minimize_scalar(neg, bounds=(lo, hi), method="bounded",
                            options={"maxiter": max_evals, "xatol": 1e-6 * max(hi, 1e-12)})
        except ValueError:
            continue  # a pole on the axis inside the bracket: keep the grid value
        new.extend(cache.items())
    if not new:
        return
    w_all = np.concatenate([sw.omega, [w for w, _ in new]])
    r_all = list(sw.results) + [r for _, r in new]
    order = np.argsort(w_all, kind="stable")
    w_sorted = w_all[order]
    keep = np.concatenate([[True], np.diff(w_sorted) > 0])
    order = order[keep]
    sw.omega = w_all[order]
    sw.results = [r_all[j] for j in order]
    sw.upper = np.array([float(r.upper) for r in sw.results])
    sw.lower = np.array([float(r.lower) for r in sw.results])
