"""Fast D-G upper bound: smooth descent on the largest generalised eigenvalue of the mu pencil.

For scalings ``D`` (commutant of the structure) and ``G`` (real blocks) the mixed-mu bound is
``beta^2 = lambda_max(A(D, G), D_r)`` with ``A = M^H D_c M + j (G M - M^H G^H)`` (see
:mod:`mulft.bounds.scalings`). This module minimises it without an SDP solver, as a fast stage before the
LMI (and as the bound used when ``lmi=False``):

* ``D`` is parametrised as ``D = C^2`` with ``C`` in the commutant (block Hermitian), so ``D``
  stays positive semi-definite with no constraint;
* the non-smooth ``lambda_max`` is replaced by the log-sum-exp surrogate
  ``f_rho = (1/rho) log sum_i exp(rho lambda_i)`` (``lambda_max <= f_rho <= lambda_max +
  log(n)/rho``) with exact gradients from the generalised eigenvectors
  (``d lambda_i = v_i^H (dA - lambda_i dD_r) v_i``), minimised by L-BFGS with continuation on
  ``rho`` (MATLAB's ``mudescentub`` uses a non-smooth bundle step on the same objective);
* the best *true* ``lambda_max`` seen is kept; the caller re-certifies it
  (:func:`mulft.bounds.certificates.certified_upper`) like any other stage.
"""

from __future__ import annotations

import time

import numpy as np

from mulft.blocks import BlockStructure
from mulft.bounds.scalings import blas_threads, scaling_basis

__all__ = ["dg_descent"]

_COND_MAX = 1e6  # largest accepted ||C|| ||C^-1|| (max-norm estimate); cond(D) ~ its square


def _sqrt_params(basis, x):
    """Parameters ``c`` with ``C^2 = D(x)`` blockwise (``C = D^(1/2)``)."""
    Sr, Sc = basis.block_sqrt(x)
    return basis.project_d(Sr, Sc)


def dg_descent(
    M,
    structure: BlockStructure,
    x0=None,
    y0=None,
    *,
    rhos=(30.0, 300.0, 3e3, 3e4, 3e5),
    max_iter: int = 150,
    deadline: float | None = None,
):
    """Minimise ``lambda_max(A(D, G), D_r)`` over the scalings by smoothed L-BFGS descent.

    Parameters
    ----------
    M : ndarray (nz, nw)
        Preferably pre-scaled (``sigma_max(M) ~ 1``, balanced).
    structure : BlockStructure
    x0, y0 : ndarray, optional
        Start scalings (parameters of :class:`mulft.bounds.scalings.ScalingBasis`); default ``D = I``,
        ``G = 0``.
    rhos : sequence of float
        Smoothing levels, relative to the current ``lambda_max`` (``rho * lambda``).
    max_iter : int
        L-BFGS iterations per smoothing level.
    deadline : float, optional
        ``time.perf_counter()`` value after which the descent stops.

    Returns
    -------
    dict with ``x``, ``y`` (best scalings found), ``lam`` (their float64 ``lambda_max``, i.e. the
    squared bound on the given ``M``), ``n_eval``.

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, RealScalar, ComplexScalar
    >>> rng = np.random.default_rng(0)
    >>> M = rng.standard_normal((4, 4)) + 1j * rng.standard_normal((4, 4))
    >>> s = BlockStructure([RealScalar("a"), RealScalar("b"), ComplexScalar("c", 2)])
    >>> out = dg_descent(M, s)
    >>> bool(np.sqrt(out["lam"]) < np.linalg.norm(M, 2))
    True
    """
    from scipy.optimize import minimize

    basis = scaling_basis(structure)
    nd, ng = basis.n_d, basis.n_g
    M = np.asarray(M, complex)
    Mh = M.conj().T
    er_re, er_im = basis._er2
    ec_re, ec_im = basis._ec2
    eg_re, eg_im = basis._eg2
    x0 = basis.x_identity if x0 is None else np.asarray(x0, float)
    y0 = np.zeros(ng) if y0 is None else np.asarray(y0, float)
    c0 = _sqrt_params(basis, x0)
    best = {"lam": np.inf, "c": c0.copy(), "y": y0.copy()}
    n_eval = [0]

    def evaluate(v, rho):
        n_eval[0] += 1
        c, y = v[:nd], v[nd:]
        Cr, Cc = basis.D_r(c), basis.D_c(c)
        try:
            Ci = np.linalg.inv(Cr)
        except np.linalg.LinAlgError:
            return np.inf, None
        # near-singular C: lambda is rounding noise there (and D would not certify): reject
        if not np.isfinite(Ci).all() or np.abs(Ci).max() * np.abs(Cr).max() > _COND_MAX:
            return np.inf, None
        Dc = Cc @ Cc
        A = Mh @ Dc @ M
        if ng:
            GM = basis.G(y) @ M
            A = A + 1j * (GM - GM.conj().T)
        H = Ci @ A @ Ci.conj().T
        lam, U = np.linalg.eigh(0.5 * (H + H.conj().T))
        if not np.all(np.isfinite(lam)):
            return np.inf, None
        lmax = lam[-1]
        if lmax < best["lam"]:
            best["lam"], best["c"], best["y"] = float(lmax), c.copy(), y.copy()
        e = np.exp(rho * (lam - lmax))
        se = e.sum()
        f = lmax + np.log(se) / rho
        w = e / se
        V = Ci.conj().T @ U
        Wm = (V * w) @ V.conj().T
        Wl = (V * (w * lam)) @ V.conj().T
        Hr = -Wl.T
        MW = M @ Wm
        Hc = (MW @ Mh).T
        HCr = Hr @ Cr.T + Cr.T @ Hr
        HCc = Hc @ Cc.T + Cc.T @ Hc
        gc = (er_re @ HCr.real.ravel() - er_im @ HCr.imag.ravel()
              + ec_re @ HCc.real.ravel() - ec_im @ HCc.imag.ravel())
        if ng:
            Hg = 2j * MW.T
            gy = eg_re @ Hg.real.ravel() - eg_im @ Hg.imag.ravel()
            g = np.concatenate([gc, gy])
        else:
            g = gc
        return f, g

    v = np.concatenate([c0, y0])
    f0, _ = evaluate(v, 1.0)
    if not np.isfinite(f0):
        return {"x": x0, "y": y0, "lam": np.inf, "n_eval": n_eval[0]}
    with blas_threads(1):  # L-BFGS-B's tiny BLAS calls stall with threads on a busy machine
        _levels(rhos, best, deadline, evaluate, minimize, max_iter)
    c, y = best["c"], best["y"]
    Cr, Cc = basis.D_r(c), basis.D_c(c)
    x = basis.project_d(Cr @ Cr, Cc @ Cc)
    return {"x": x, "y": y, "lam": best["lam"], "n_eval": n_eval[0]}


def _levels(rhos, best, deadline, evaluate, minimize, max_iter):
    """L-BFGS on the log-sum-exp surrogate, one run per smoothing level (continuation)."""
    for rel in rhos:
        if deadline is not None and time.perf_counter() > deadline:
            break
        lam_ref = max(abs(best["lam"]), 1e-300)
        rho = rel / lam_ref
        scale = [1.0]

        def fun(vv, rho=rho, scale=scale):
            f, g = evaluate(vv, rho)
            if g is None:
                return 1e300, np.zeros_like(vv)
            return f / scale[0], g / scale[0]

        scale[0] = lam_ref
        start = np.concatenate([best["c"], best["y"]])
        res = minimize(fun, start, jac=True, method="L-BFGS-B",
                       options={"maxiter": max_iter, "gtol": 1e-12, "ftol": 1e-14, "maxcor": 20})
        if not np.isfinite(res.fun):
            break
