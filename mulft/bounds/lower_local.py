"""Local optimisation of a mixed-mu lower bound: a smooth eigenvalue ascent on the perturbation.

A verified perturbation ``delta`` with ``||delta|| = 1/beta`` gives the direction ``Q = beta delta``
(block norms <= 1) and ``M Q`` has the real eigenvalue ``beta``. Every structured direction whose
``M Q`` has a real eigenvalue ``lambda`` proves ``mu(M) >= |lambda| / max_i ||Q_i||``. This module
climbs that value from a start direction:

* variables: the real scalars ``q_i in [-1, 1]`` and the phases ``theta_i`` of the complex scalars
  (``Q_i = exp(j theta_i) I``: a complex scalar of modulus below one is never needed at a local
  maximum with a unit block elsewhere); full blocks are held at their start direction;
* objective ``max Re lambda(z)`` subject to ``Im lambda(z) = 0`` for the eigenvalue tracked from
  the start, with exact first derivatives ``d lambda = u^H M dQ v / (u^H v)`` (left and right
  eigenvectors ``u``, ``v``), solved by SLSQP (sequential quadratic programming);
* a final Newton correction of ``Im lambda = 0`` (minimum-norm step) brings the eigenvalue to the
  real axis at rounding level, and the candidate is accepted only if
  :func:`mulft.bounds.certificates.verify_lower` passes (value recomputed as ``1 / ||delta||``).

This closes the real loop after the power iteration (whose fixed points on mixed structures are
often not local maxima) with the complex phases re-aligned at every step.
"""

from __future__ import annotations

import numpy as np

from mulft.blocks import BlockStructure
from mulft.bounds.lower import best_from_q

__all__ = ["local_lower_polish"]


class _Param:
    """Map between the search variables and a structured direction ``Q``."""

    def __init__(self, structure: BlockStructure, Q0):
        self.structure = structure
        self.Q0 = np.asarray(Q0, complex)
        self.real, self.cplx = [], []
        for i, b in enumerate(structure.blocks):
            rs, cs = structure.row_slice(i), structure.col_slice(i)
            if b.kind == "real":
                self.real.append((rs, cs))
            elif b.kind == "complex":
                self.cplx.append((rs, cs))
        self.nr, self.nc = len(self.real), len(self.cplx)

    def start(self):
        q = [float(np.clip(self.Q0[rs, cs][0, 0].real, -1, 1)) for rs, cs in self.real]
        th = [float(np.angle(self.Q0[rs, cs][0, 0])) if abs(self.Q0[rs, cs][0, 0]) > 0 else 0.0
              for rs, cs in self.cplx]
        return np.array(q + th, float)

    def Q(self, z):
        Q = self.Q0.copy()
        for (rs, cs), qi in zip(self.real, z[: self.nr]):
            Q[rs, cs] = qi * np.eye(rs.stop - rs.start)
        for (rs, cs), ti in zip(self.cplx, z[self.nr :]):
            Q[rs, cs] = np.exp(1j * ti) * np.eye(rs.stop - rs.start)
        return Q


def _tracked_eig(A, target):
    """Eigenvalue of ``A`` nearest ``target`` with its right / left eigenvectors (or None)."""
    # numpy, not scipy.linalg.eig(left=True): scipy's threaded LAPACK stalls on a busy machine
    try:
        w, V = np.linalg.eig(A)
        # nearest the target among the non-negligible eigenvalues (a zero one proves nothing)
        dist = np.abs(w - target)
        dist[np.abs(w) <= 1e-3 * max(np.abs(w).max(), 1e-300)] = np.inf
        k = int(np.argmin(dist))
        e = np.zeros(A.shape[0], complex)
        e[k] = 1.0
        u = np.linalg.solve(V.T, e).conj()  # row k of V^-1: u^H A = lambda u^H, u^H v = 1
    except (np.linalg.LinAlgError, ValueError):
        return None
    v = V[:, k]
    if not np.all(np.isfinite(u)) or np.linalg.norm(u) * np.linalg.norm(v) > 1e12:
        return None  # (nearly) defective eigenvalue: derivative undefined
    return w[k], v, u, 1.0 + 0j


def _lam_and_grad(M, par: _Param, z, target):
    Q = par.Q(z)
    out = _tracked_eig(M @ Q, target)
    if out is None:
        return None
    lam, v, u, den = out
    w = M.conj().T @ u  # u^H M = w^H
    g = np.zeros(z.size, complex)
    for p, (rs, cs) in enumerate(par.real):
        g[p] = np.vdot(w[rs], v[cs]) / den
    for p, (rs, cs) in enumerate(par.cplx):
        g[par.nr + p] = 1j * np.exp(1j * z[par.nr + p]) * np.vdot(w[rs], v[cs]) / den
    return lam, g


def _newton_real_axis(M, par, z, lam, iters=8):
    """Minimum-norm Newton steps on ``Im lambda(z) = 0`` (real ``q`` clipped to the box)."""
    for _ in range(iters):
        r = _lam_and_grad(M, par, z, lam)
        if r is None:
            return z, lam
        lam, g = r
        if abs(lam.imag) <= 1e-15 * max(abs(lam), 1e-300):
            return z, lam
        gi = g.imag.copy()
        free = np.ones(z.size, bool)
        free[: par.nr] = np.abs(z[: par.nr]) < 1 - 1e-12
        gi[~free] = 0.0
        nn = gi @ gi
        if nn == 0:
            return z, lam
        z = z - (lam.imag / nn) * gi
        z[: par.nr] = np.clip(z[: par.nr], -1, 1)
    r = _lam_and_grad(M, par, z, lam)
    return z, (lam if r is None else r[0])


def local_lower_polish(M, structure: BlockStructure, delta=None, *, Q=None, maxiter: int = 100):
    """Locally maximise the lower bound certified by a perturbation ``delta``.

    Parameters
    ----------
    M : ndarray (nz, nw)
    structure : BlockStructure
    delta : ndarray (nw, nz), optional
        A verified perturbation (``det(I - M delta) ~ 0``); its blocks give the start direction.
    Q : ndarray (nw, nz), optional
        Instead of ``delta``: any structured start direction (block norms <= 1, e.g. random);
        the eigenvalue of ``M Q`` with the largest ``|Re lambda|`` is tracked.
    maxiter : int
        SLSQP iterations.

    Returns
    -------
    (lower, delta) : a verified pair at least as good as the start, or ``(0.0, None)`` when the
    start is not usable (no scalar blocks, zero delta).

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, RealScalar, ComplexScalar
    >>> M = np.array([[2.0, 2.0], [-1.0, -1.0]])       # Skogestad-Postlethwaite 8.5: mu = 3
    >>> s = BlockStructure([RealScalar("a"), ComplexScalar("b")])
    >>> lb, d = local_lower_polish(M, s, np.diag([0.5, -0.25]).astype(complex))
    >>> round(lb, 8)
    3.0
    """
    from scipy.optimize import minimize

    from mulft.bounds.certificates import verify_lower

    M = np.asarray(M, complex)
    if (delta is None) == (Q is None):
        raise ValueError("pass exactly one of delta (verified perturbation) and Q (start direction)")
    start = np.asarray(delta if Q is None else Q, complex)
    if start.shape != structure.shape:
        raise ValueError(f"delta / Q must have Delta's shape {structure.shape}, got {start.shape}")
    nrm = float(np.max(structure.block_norms(start)))
    if nrm == 0 or not np.isfinite(nrm):
        return 0.0, None
    par = _Param(structure, start / nrm)
    if par.nr + par.nc == 0:
        return 0.0, None
    z0 = par.start()
    lam0 = np.linalg.eigvals(M @ par.Q(z0))
    if Q is None:
        k = int(np.argmin(np.abs(lam0 - 1.0 / nrm)))
        best = (1.0 / nrm, start) if verify_lower(M, structure, start) else (0.0, None)
    else:
        k = int(np.argmax(np.abs(lam0.real)))
        best = (0.0, None)
    start_val = lam0[k]
    sign = 1.0 if start_val.real >= 0 else -1.0
    track = [start_val]

    cache = {}

    def ev(z):
        key = z.tobytes()
        if key not in cache:
            r = _lam_and_grad(M, par, z, track[0])
            if r is not None and abs(r[0] - track[0]) <= 0.5 * abs(track[0]) + 1e-12:
                track[0] = r[0]
            cache.clear()
            cache[key] = r
        return cache[key]

    def f(z):
        r = ev(z)
        return 0.0 if r is None else -sign * r[0].real

    def fg(z):
        r = ev(z)
        return np.zeros(z.size) if r is None else -sign * r[1].real

    def c(z):
        r = ev(z)
        return np.array([0.0 if r is None else r[0].imag])

    def cg(z):
        r = ev(z)
        return (np.zeros(z.size) if r is None else r[1].imag)[None, :]

    scale = max(abs(start_val), 1e-300)
    bounds = [(-1.0, 1.0)] * par.nr + [(None, None)] * par.nc
    try:
        res = minimize(lambda z: f(z) / scale, z0, jac=lambda z: fg(z) / scale, method="SLSQP",
                       bounds=bounds,
                       constraints=[{"type": "eq", "fun": lambda z: c(z) / scale,
                                     "jac": lambda z: cg(z) / scale}],
                       options={"maxiter": maxiter, "ftol": 1e-12})
        z = np.asarray(res.x, float)
    except (ValueError, np.linalg.LinAlgError, FloatingPointError):
        return best
    if not np.all(np.isfinite(z)):
        return best
    z, lam = _newton_real_axis(M, par, z, track[0])
    lb, dl = best_from_q(M, structure, par.Q(z), all_complex=False)
    if lb > best[0] and dl is not None:
        return lb, dl
    return best
