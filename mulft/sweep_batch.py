"""Solve the matrices of a frequency sweep: batched D-G upper bounds, then per-point lower bounds.

:func:`solve_points` is the inner loop of :func:`mulft.sweep.mu_sweep` (serial, or one executor
chunk). With the default solver and a small LMI (:func:`mulft.bounds.lmi_dense.dense_is_small`)
the D-G LMIs of all points are solved together (:func:`mulft.bounds.upper.dg_upper_batch`, each
point from its own Osborne start, so a point's upper bound does not depend on the chunking of the
grid); the lower-bound stages then run point by point with the neighbour's power-iteration vectors
as before, and :func:`mulft.mu` re-certifies the batched scalings instead of solving the LMI again.
With ``lower=False`` the results are built directly, the certificates re-checked in float64
(:func:`mulft.bounds.certificates.verify_upper_stack`). Otherwise each point is solved by the
solver with the previous point's warm start.
"""

from __future__ import annotations

import time

import numpy as np

from mulft.bounds.certificates import verify_upper_stack
from mulft.bounds.lmi_dense import dense_is_small
from mulft.bounds.lmi_units import lmi_units
from mulft.bounds.scalings import blas_threads
from mulft.bounds.upper import dg_upper_batch
from mulft.mu import MuResult, mu

__all__ = ["solve_points", "batchable"]

_BATCH_ENTRIES = 2_000_000  # complex entries of the stacked LMI data per batch (memory bound)
_MU_OPTS = {"lower", "rng", "restarts", "threads", "lmi", "upper", "solver"}


def batchable(solver, structure, opts) -> bool:
    """True when the points can take the batched D-G upper bound.

    Parameters
    ----------
    solver : callable or None
        The sweep's solver (None: :func:`mulft.mu`).
    structure : BlockStructure
        The block structure.
    opts : dict
        The sweep's options for the solver.
    """
    if solver is not None and solver is not mu:
        return False
    if set(opts) - _MU_OPTS or not opts.get("lmi", True) or not opts.get("upper", True):
        return False
    if opts.get("solver", "ipm") != "ipm" or len(structure) < 2:
        return False
    return dense_is_small(structure)


def solve_points(solver, ms, structure, tol, opts, one_point, on_done=None):
    """Bounds of every matrix of ``ms`` (one result per matrix, in order).

    Parameters
    ----------
    solver : callable
        The matrix solver (:func:`mulft.mu` or a user's).
    ms : ndarray (k, nz, nw)
        The matrices, in grid order.
    structure : BlockStructure
        Their block structure.
    tol : float
        Relative gap target.
    opts : dict
        Options passed to the solver.
    one_point : callable
        ``one_point(solver, m, structure, tol, warm, opts)``: one guarded solver call.
    on_done : callable, optional
        Called with the number of points finished (progress bars).
    """
    out = []
    if not batchable(solver, structure, opts) or len(ms) == 0:
        warm = None
        for m in ms:
            r = one_point(solver, m, structure, tol, warm, opts)
            warm = getattr(r, "warm", None)
            out.append(r)
            if on_done is not None:
                on_done(1)
        return out
    tr = lmi_units(structure)
    per = tr.m * (structure.shape[0] + 4) ** 2
    size = max(1, int(_BATCH_ENTRIES // max(per, 1)))
    warm = None
    for c0 in range(0, len(ms), size):
        chunk = np.asarray(ms[c0 : c0 + size], complex)
        t0 = time.perf_counter()
        with blas_threads(opts.get("threads", 1)):
            hints = dg_upper_batch(chunk, structure, tol=tol)
        t_batch = (time.perf_counter() - t0) / len(chunk)
        if opts.get("lower", True) is False:
            out.extend(_upper_only(chunk, structure, hints, tol, t_batch))
            if on_done is not None:
                on_done(len(chunk))
            continue
        for m, h in zip(chunk, hints):
            w = {"b": None, "w": None} if warm is None else {"b": warm.get("b"), "w": warm.get("w")}
            w.update(D_r=h["D_r"], D_c=h["D_c"], G=h["G"], lmi_done=True)
            r = one_point(solver, m, structure, tol, w, opts)
            if isinstance(r, MuResult):
                r.timings["upper_lmi_batch"] = t_batch
                r.info.update(n_sdp=h["n_sdp"], n_newton=h["n_newton"])
            warm = getattr(r, "warm", None)
            out.append(r)
            if on_done is not None:
                on_done(1)
    return out


def _upper_only(ms, structure, hints, tol, t_each):
    beta = np.array([h["beta"] for h in hints])
    D_r = np.stack([h["D_r"] for h in hints])
    D_c = np.stack([h["D_c"] for h in hints])
    G = np.stack([h["G"] for h in hints])
    ok = verify_upper_stack(ms, structure, D_r, D_c, G, beta)
    res = []
    for i, h in enumerate(hints):
        meth = h["method"]
        res.append(MuResult(
            upper=float(beta[i]), lower=0.0, D=D_r[i], D_c=D_c[i], G=G[i], delta=None, gap=np.inf,
            method=f"{meth}/none", timings={"upper_lmi_batch": t_each, "total": t_each},
            verified_upper=bool(ok[i]), verified_lower=False, converged=False, status="ok",
            warm={"D_r": D_r[i], "D_c": D_c[i], "G": G[i], "b": None, "w": None},
            stages=[(meth, float(beta[i])), ("lower:none", 0.0)], tol=tol,
            info={"upper_stage": meth, "lower_stage": "none", "lmi_stop": "batched",
                  "n_sdp": h["n_sdp"], "n_newton": h["n_newton"], "n_eval_descent": 0}))
    return res
