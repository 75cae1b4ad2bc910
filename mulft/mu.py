"""Structured singular value mu of a constant matrix: certified upper and lower bounds.

``mu(M) = 1 / min{ ||Delta|| : Delta in the structure, det(I - M Delta) = 0 }`` (0 if no such
Delta). :func:`mu` returns a :class:`MuResult` with

* ``upper``: certified by scalings ``D`` (``D_r``, ``D_c``) and ``G``: the inequality
  ``M^H D_c M + j (G M - M^H G^H) - upper^2 D_r <= 0`` is re-checked in float64 (Cholesky) after
  a relative inflation of ``upper^2`` by 1e-9 (see :mod:`mulft.bounds.certificates`); the solver's own
  number is never reported;
* ``lower``: certified by a structured ``delta`` with ``||delta|| = 1/lower`` and
  ``I - M delta`` singular to rounding.

Upper-bound stages (:mod:`mulft.bounds.upper`): closed forms, Osborne balancing, the D-G descent
(only where the LMI is large or skipped), the D-G LMI as a generalised eigenvalue problem solved
by Dinkelbach iteration (:mod:`mulft.bounds.lmi_ipm`, Clarabel fallback in :mod:`mulft.bounds.lmi`); on large
LMIs the iteration stops once a step gains less than ``tol``. Lower-bound stages: closed forms,
mixed power iteration with warm starts, restarts and a start from the upper bound's worst
direction (:mod:`mulft.bounds.lower`), gain-based search over the scalar blocks
(:mod:`mulft.bounds.lower_gain`), then a local eigenvalue ascent over the real parameters and the
complex phases from the best candidates and random directions (:mod:`mulft.bounds.lower_local`);
coordinate search as a fallback. Refinement stops when ``upper <= (1 + tol) lower``
(``converged=True``) or when no stage improves / time runs out (``converged=False``);
``MuResult.info`` names the stages that produced each bound.

Performance note: the stages are dominated by many small dense factorisations. On a busy
multi-core machine a multi-threaded BLAS makes them several times slower (timings in the
project's ``docs/mu_benchmark.md``); run with ``OPENBLAS_NUM_THREADS=1`` (or threadpoolctl) there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from mulft.blocks import BlockStructure
from mulft.bounds.certificates import check_matrix, verify_lower, verify_upper
from mulft.bounds.lower_gain import gain_lower_bound
from mulft.bounds.lower import exact_lower, power_iteration, real_coordinate_search
from mulft.bounds.lower_local import local_lower_polish
from mulft.bounds.lower_rank_one import rank_one_mu
from mulft.bounds.prescale import prescale
from mulft.bounds.unscale import check_warm, rescaled, warm_in
from mulft.bounds.scalings import blas_threads as _blas_threads
from mulft.bounds.upper import upper_bound_stages
from mulft.serialize import json_array

__all__ = ["mu", "MuResult", "mu_upper_bound", "mu_lower_bound", "verify_upper", "verify_lower"]

_POLISH_STARTS = 3  # best distinct verified candidates given to the local ascent
_POLISH_RANDOM = 2  # random structured start directions after those
_GAIN_FIRST = True  # gain-based search before the local ascent (its results are polished)


@dataclass
class MuResult:
    """Bounds on mu(M) with their certificates.

    Attributes
    ----------
    upper, lower : float
        ``lower <= mu(M) <= upper``.
    D : ndarray or None
        Row scaling ``D_r`` (``nw x nw``; equals ``D_c`` for square structures). ``None`` when the
        upper bound is a closed form without finite scalings (one repeated real scalar).
    D_c : ndarray or None
        Column scaling (``nz x nz``).
    G : ndarray or None
        ``nw x nz``, non-zero on repeated real blocks only.
    delta : ndarray or None
        Block-diagonal perturbation, ``det(I - M delta) ~ 0``, ``||delta|| = 1/lower``; ``None``
        when ``lower == 0``.
    gap : float
        ``upper / lower - 1`` (``inf`` when ``lower == 0``).
    method : str
        ``"<upper stage>/<lower stage>"``.
    timings : dict
        Seconds per stage.
    verified_upper, verified_lower : bool
        Independent re-checks (:func:`verify_upper`, :func:`verify_lower`) passed.
    converged : bool
        ``upper <= (1 + tol) * lower``.
    status : str
        ``"ok"`` (converged), ``"not converged"`` (gap target not met), ``"max_time"``, or
        ``"solver_failed: <exception>: <message>"`` (the bounds are still certified;
        ``info["lmi_failure"]`` records a barrier-solver failure that Clarabel recovered from).
    warm : dict
        Opaque warm-start state (scalings, power-iteration vectors) for the next call.
    stages : list
        ``(stage, value)`` history.
    info : dict
        ``upper_stage`` / ``lower_stage`` (the stages that produced the bounds), ``lmi_stop``
        (why the LMI stopped: ``"converged"``, ``"small_gain"`` -- one Dinkelbach step gained less
        than ``tol``, ``"skipped"`` -- the bounds had met or no LMI was asked for, ...),
        ``n_sdp``, ``n_newton``, ``n_eval_descent``, ``prescale_log2`` and ``balanced`` (the exact
        power-of-two normalisation and balancing applied before the stages,
        :mod:`mulft.bounds.prescale`).
    tol : float
        The relative gap target the bounds were computed for.
    """

    upper: float
    lower: float
    D: np.ndarray | None = None
    D_c: np.ndarray | None = None
    G: np.ndarray | None = None
    delta: np.ndarray | None = None
    gap: float = np.inf
    method: str = ""
    timings: dict = field(default_factory=dict)
    verified_upper: bool = False
    verified_lower: bool = False
    converged: bool = False
    status: str = "ok"
    warm: dict = field(default_factory=dict, repr=False)
    stages: list = field(default_factory=list, repr=False)
    tol: float = 1e-4
    info: dict = field(default_factory=dict, repr=False)

    @property
    def D_r(self):
        return self.D

    @property
    def bounds(self) -> tuple[float, float]:
        """``(upper, lower)`` as in MATLAB's ``mussv``."""
        return self.upper, self.lower

    def to_dict(self) -> dict:
        """JSON-safe dictionary (complex matrices as ``{"real": ..., "imag": ...}``)."""

        def f(v):
            return None if v is None else (float(v) if np.isfinite(v) else str(v))

        return {
            "upper": f(self.upper),
            "lower": f(self.lower),
            "gap": f(self.gap),
            "method": self.method,
            "status": self.status,
            "converged": bool(self.converged),
            "verified_upper": bool(self.verified_upper),
            "verified_lower": bool(self.verified_lower),
            "tol": float(self.tol),
            "timings": {k: float(v) for k, v in self.timings.items()},
            "stages": [[s, f(v)] for s, v in self.stages],
            "D": json_array(self.D),
            "D_c": json_array(self.D_c),
            "G": json_array(self.G),
            "delta": json_array(self.delta),
            "info": {k: (v if isinstance(v, (str, bool)) else int(v) if isinstance(v, (int, np.integer))
                         else float(v)) for k, v in self.info.items()},
        }


def _check_opts(tol, max_time):
    if not (isinstance(tol, (int, float)) and np.isfinite(tol) and tol >= 0):
        raise ValueError(f"tol must be a non-negative number, got {tol!r}")
    if max_time is not None and not (np.isfinite(max_time) and max_time > 0):
        raise ValueError(f"max_time must be a positive number of seconds, got {max_time!r}")


def _ub_direction(M, D_r, D_c, G):
    """Top generalised eigenvector of the upper-bound pencil ``(A, D_r)``: the worst direction."""
    try:
        A = M.conj().T @ D_c @ M
        if G is not None:
            GM = G @ M
            A = A + 1j * (GM - GM.conj().T)
        Li = np.linalg.inv(np.linalg.cholesky(0.5 * (D_r + D_r.conj().T)))
        C = Li @ A @ Li.conj().T
        _, V = np.linalg.eigh(0.5 * (C + C.conj().T))
        x = Li.conj().T @ V[:, -1]
        return x / max(np.linalg.norm(x), 1e-300)
    except (np.linalg.LinAlgError, ValueError):
        return None


def _lower_stages(M, structure, warm, rng, restarts, deadline, target, upper=None, ub_dir=None,
                  polish=False):
    """Run lower-bound stages; return (lower, delta, method, state)."""
    best, bdelta, meth = 0.0, None, "none"
    state = {}
    ex = exact_lower(M, structure)
    if ex is not None:
        return ex[0], ex[1], "exact", state
    ro = rank_one_mu(M, structure)  # closed form for rank-one M (any mixed structure)
    if ro is not None and ro[1] is not None and verify_lower(M, structure, ro[1]):
        return 1.0 / float(np.max(structure.block_norms(ro[1]))), ro[1], "rank-one", state
    cands = []
    starts = []
    if warm and warm.get("b") is not None:
        starts.append((warm["b"], warm["w"]))
    if ub_dir is not None:
        starts.append((ub_dir, ub_dir))
    starts.append((None, None))
    for _ in range(restarts):
        starts.append("random")
    gen = np.random.default_rng(rng)
    nw = structure.shape[0]

    def late():
        return deadline is not None and time.perf_counter() > deadline

    for k, st in enumerate(starts):
        if late() and k > 0:
            break
        if st == "random":
            v = gen.standard_normal(nw) + 1j * gen.standard_normal(nw)
            b0 = w0 = v
        else:
            b0, w0 = st
        lb, dl, s = power_iteration(M, structure, b0=b0, w0=w0, rng=gen)
        if k == 0 or lb > best:
            state = s
        if dl is not None:
            cands.append((lb, dl))
        if lb > best:
            best, bdelta, meth = lb, dl, "power"
        if best >= target:
            break
    n_real = sum(b.is_real for b in structure.blocks)

    def polish_from(cands, n_random):
        nonlocal best, bdelta, meth
        # close the real loop: local ascent from the best distinct candidates, then random starts
        cands = sorted(cands, key=lambda c: -c[0])
        seen, todo = [], []
        for lb, dl in cands:
            if all(abs(lb - v) > 1e-9 * max(lb, 1e-300) for v in seen):
                seen.append(lb)
                todo.append(("delta", dl))
            if len(todo) >= _POLISH_STARTS:
                break
        todo += [("Q", structure.sample(gen, radius=1.0)) for _ in range(n_random)]
        for kind, arr in todo:
            if late() or best >= target:
                break
            lb, dl = (local_lower_polish(M, structure, arr) if kind == "delta"
                      else local_lower_polish(M, structure, Q=arr))
            if lb > best and dl is not None:
                best, bdelta, meth = lb, dl, "local"

    if n_real and best < target and upper is not None and not late() and _GAIN_FIRST:
        lb, dl = gain_lower_bound(M, structure, best, upper, rng=gen, deadline=deadline)
        if dl is not None:
            cands.append((lb, dl))
            if lb > best:
                best, bdelta, meth = lb, dl, "gain"
    if polish and n_real and best < target:
        polish_from(cands, _POLISH_RANDOM)
    # fallbacks when nothing was found: gain-based search, coordinate search (their results are
    # polished too)
    if n_real and best == 0 and upper is not None and not late():
        extra = []
        if not _GAIN_FIRST:
            lb, dl = gain_lower_bound(M, structure, best, upper, rng=gen, deadline=deadline)
            if dl is not None:
                extra.append((lb, dl))
                if lb > best:
                    best, bdelta, meth = lb, dl, "gain"
        if best < target and n_real <= 8:
            for _ in range(2 if n_real < len(structure) else 4):
                if late():
                    break
                sweeps = int(max(2, min(30, 120 // max(n_real, 1))))
                lb, dl = real_coordinate_search(M, structure, rng=gen, sweeps=sweeps)
                if dl is not None:
                    extra.append((lb, dl))
                    if lb > best:
                        best, bdelta, meth = lb, dl, "coordinate"
                if best >= target:
                    break
        if polish and extra and best < target:
            polish_from(extra, 0)
    return best, bdelta, meth, state


def mu(
    M,
    structure: BlockStructure,
    *,
    tol: float = 1e-4,
    warm_start: dict | None = None,
    upper: bool = True,
    lower: bool = True,
    lmi: bool = True,
    max_time: float | None = None,
    rng=0,
    restarts: int = 4,
    solver: str = "ipm",
    threads: int | None = 1,
) -> MuResult:
    """Certified bounds on the structured singular value of a matrix.

    Parameters
    ----------
    M : array_like, shape ``structure.shape[::-1]``
        The matrix seen by Delta (``I - M Delta`` must be singular for mu).
    structure : BlockStructure
        Repeated real, repeated complex and full (possibly non-square) complex blocks.
    tol : float
        Relative gap target: stop refining when ``upper <= (1 + tol) * lower``.
    warm_start : dict, optional
        ``MuResult.warm`` of a previous call (e.g. the previous frequency); checked first (a
        ``TypeError`` / ``ValueError`` names a wrong key, shape or value). With
        ``lmi_done=True`` its ``D_r, D_c, G`` are this matrix's own D-G LMI scalings
        (:func:`mulft.bounds.upper.dg_upper_batch`): they are re-certified and the LMI is not run
        again.
    upper, lower : bool
        Compute the bound (``upper=False`` gives the cheap Osborne bound, ``lower=False`` 0).
    lmi : bool
        Use the D-G LMI stage (otherwise stop at the Osborne bound).
    max_time : float, optional
        Soft time budget in seconds; on expiry the best certified bounds are returned with
        ``status="max_time"``.
    rng : int or Generator
        Seed for the randomised restarts (results are deterministic for a fixed seed).
    restarts : int
        Random restarts (``>= 0``) of the power iteration when the gap is open.
    solver : {"ipm", "clarabel"}
        SDP solver inside the Dinkelbach iteration: the structured barrier method of
        :mod:`mulft.bounds.lmi_ipm` (default, falls back to Clarabel on failure) or Clarabel.
    threads : int or None
        BLAS threads while ``mu`` runs (through ``threadpoolctl`` when it is installed; restored
        afterwards). Default 1: the stages are many small factorisations, which multi-threaded
        OpenBLAS slows down on a busy machine. ``None`` leaves BLAS alone.

    Returns
    -------
    MuResult

    Examples
    --------
    Skogestad & Postlethwaite, Example 8.5 (rank-one M):

    >>> import numpy as np
    >>> from mulft.blocks import BlockStructure, ComplexScalar, ComplexFull
    >>> M = np.array([[2.0, 2.0], [-1.0, -1.0]])
    >>> r = mu(M, BlockStructure([ComplexFull("F", 2, 2)]))
    >>> round(r.upper, 4), round(r.lower, 4)
    (3.1623, 3.1623)
    >>> r = mu(M, BlockStructure([ComplexScalar("a"), ComplexScalar("b")]))
    >>> round(r.upper, 4), round(r.lower, 4), r.converged
    (3.0, 3.0, True)
    """
    _check_opts(tol, max_time)
    if solver not in ("ipm", "clarabel"):
        raise ValueError(f"solver must be 'ipm' or 'clarabel', got {solver!r}")
    if threads is not None and not (isinstance(threads, (int, np.integer)) and threads >= 1):
        raise ValueError(f"threads must be a positive integer or None, got {threads!r}")
    M = check_matrix(M, structure)
    warm_start = check_warm(warm_start, structure)
    if not (isinstance(restarts, (int, np.integer)) and not isinstance(restarts, bool) and restarts >= 0):
        raise ValueError(f"restarts must be a non-negative integer, got {restarts!r}")
    # exact power-of-two normalisation and balancing (mulft.bounds.prescale); results mapped back
    pre = prescale(M, structure)
    with _blas_threads(threads):
        res = _mu(pre.matrix(M), structure, tol, warm_in(warm_start, pre), upper, lower, lmi,
                  max_time, rng, int(restarts), solver)
    return rescaled(res, pre, M, structure)


def _mu(M, structure, tol, warm_start, upper, lower, lmi, max_time, rng, restarts, solver):
    t_start = time.perf_counter()
    deadline = None if max_time is None else t_start + max_time
    timings = {}
    warm = warm_start or {}
    nw, nz = structure.shape
    status = "ok"
    if not np.any(M):
        return MuResult(0.0, 0.0, np.eye(nw), np.eye(nz), np.zeros((nw, nz)), None, np.inf,
                        "exact:zero", {"total": time.perf_counter() - t_start}, True, False,
                        True, "ok", {}, [], tol)
    # lower bound (cheap first pass)
    lo, delta, lmeth, state = 0.0, None, "none", {}
    if lower:
        t0 = time.perf_counter()
        lo, delta, lmeth, state = _lower_stages(M, structure, warm, rng, 0, deadline, np.inf)
        timings["lower"] = time.perf_counter() - t0
    # upper bound
    ub = upper_bound_stages(
        M, structure, lmi=(lmi and upper), warm=warm, deadline=deadline, lower=lo, tol=tol,
        solver=solver, descent=None if upper else False,
    )
    if warm and not warm.get("lmi_done") and ub["beta"] > (1 + tol) * lo:
        # a warm start may only tighten: when it did not converge, the fresh start runs too and
        # the better bound is kept (so a sweep's bounds do not depend on how its grid is chunked)
        fresh = upper_bound_stages(M, structure, lmi=(lmi and upper), warm=None, deadline=deadline,
                                   lower=lo, tol=tol, solver=solver, descent=None if upper else False)
        if fresh["beta"] < ub["beta"]:
            fresh["timings"] = {k: v + ub["timings"].get(k, 0.0) for k, v in fresh["timings"].items()}
            ub = fresh
    timings.update(ub["timings"])
    if ub["status"] != "ok":
        status = ub["status"]
    up = ub["beta"]
    # refine the lower bound while the gap is open
    if lower and up > (1 + tol) * lo and lmeth != "exact":
        t0 = time.perf_counter()
        w2 = dict(warm)
        w2.update(state)
        ub_dir = _ub_direction(M, ub["D_r"], ub["D_c"], ub["G"]) if ub["D_r"] is not None else None
        lo2, d2, m2, s2 = _lower_stages(M, structure, w2, rng, restarts, deadline, up / (1 + tol), up,
                                        ub_dir=ub_dir, polish=True)
        if lo2 > lo:
            lo, delta, lmeth = lo2, d2, m2
            state = s2
        timings["lower_refine"] = time.perf_counter() - t0
    if deadline is not None and time.perf_counter() > deadline and up > (1 + tol) * lo:
        status = "max_time" if status == "ok" else status
    if lo > up:  # both certified: only rounding can cause this; keep the safe side
        up = lo
    gap = up / lo - 1 if lo > 0 else np.inf
    D_r, D_c, G = ub["D_r"], ub["D_c"], ub["G"]
    v_up = v_lo = False  # verified on the caller's matrix by mulft.bounds.unscale.rescaled
    timings["total"] = time.perf_counter() - t_start
    warm_out = {"D_r": D_r, "D_c": D_c, "G": G, "b": state.get("b"), "w": state.get("w")}
    return MuResult(
        upper=float(up),
        lower=float(lo),
        D=D_r,
        D_c=D_c,
        G=G,
        delta=delta,
        gap=float(gap),
        method=f"{ub['method']}/{lmeth}",
        timings=timings,
        verified_upper=bool(v_up),
        verified_lower=bool(v_lo),
        converged=bool(up <= (1 + tol) * lo),
        status=status,
        warm=warm_out,
        stages=list(ub["log"]) + [("lower:" + lmeth, float(lo))],
        tol=tol,
        info={"upper_stage": ub["method"], "lower_stage": lmeth,
              "lmi_stop": ub.get("lmi_stop", "skipped"), "n_sdp": int(ub.get("n_sdp", 0)),
              "n_newton": int(ub.get("n_newton", 0)), "n_eval_descent": int(ub.get("n_eval_descent", 0)),
              **({"lmi_failure": ub["lmi_failure"]} if "lmi_failure" in ub else {})},
    )


def mu_upper_bound(M, structure: BlockStructure, **kwargs) -> MuResult:
    """Upper bound only (``mu(..., lower=False)``); see :func:`mu`.

    Parameters
    ----------
    M : array_like
        The matrix.
    structure : BlockStructure
        The block structure.
    **kwargs
        Passed to :func:`mu`.
    """
    kwargs["lower"] = False
    return mu(M, structure, **kwargs)


def mu_lower_bound(M, structure: BlockStructure, **kwargs) -> MuResult:
    """Lower bound only: power iteration / coordinate search, upper = cheap Osborne bound.

    Parameters
    ----------
    M : array_like
        The matrix.
    structure : BlockStructure
        The block structure.
    **kwargs
        Passed to :func:`mu`.
    """
    kwargs["upper"] = False
    return mu(M, structure, **kwargs)
