"""Dense log-barrier solver for a D-G feasibility LMI on an explicit (small) scaling basis.

:func:`dg_barrier_feasible` looks for Hermitian ``D = sum x_k E_k`` and ``G = sum y_k F_k`` with

``Phi(x, y) = M^H D M + j (G M - M^H G) - D < 0``,   ``I <= D <= kappa I``

by the barrier method on ``min t`` s.t. ``Phi <= t I`` (Boyd & Vandenberghe, *Convex
Optimization*, 2004, section 11.3), and stops at the first iterate with ``t < 0`` (a feasible
point is all a certificate needs). The Newton systems are dense in the basis, so this is for bases
of tens to a few hundred matrices (restricted scalings of a large repeated block,
:class:`mulft.real.dg_feasibility.DGFeasibility` with ``restrict``): one Newton step costs
``O(m n^3 + m^2 n^2)`` for ``m`` basis matrices of size ``n``. Every iterate is only a candidate:
the caller re-checks the certificate in plain numpy.

Examples
--------
>>> import numpy as np
>>> m = np.array([[0.5, 0.3], [0.0, 0.4]], complex)
>>> e = [np.diag([1.0, 0.0]).astype(complex), np.diag([0.0, 1.0]).astype(complex)]
>>> d, g = dg_barrier_feasible(m, e, e)
>>> bool(np.linalg.eigvalsh(m.conj().T @ d @ m + 1j * (g @ m - m.conj().T @ g) - d).max() < 0)
True
"""

from __future__ import annotations

import numpy as np

__all__ = ["BarrierBasis", "dg_barrier_feasible"]


def _terms(basis, n2):
    """Nonzeros ``(rows, cols, values, owner)`` of a list of sparse ``n2 x n2`` matrices."""
    rows, cols, vals, own = [], [], [], []
    for k, phi in enumerate(basis):
        i, j = np.nonzero(np.abs(phi) > 0)
        rows.append(i)
        cols.append(j)
        vals.append(phi[i, j])
        own.append(np.full(i.size, k))
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals), np.concatenate(own)


class _LogDet:
    """``-log det(sum_k w_k V Phi_k V^H)`` with sparse ``Phi_k``: gradient and Hessian from
    ``Z = V^H Y V`` (``Y`` the inverse), ``tr(Y P_k) = tr(Z Phi_k)`` and
    ``tr(Y P_k Y P_l) = tr(Z Phi_k Z Phi_l)`` -- gathers of ``Z``, no per-parameter products.
    The sparse pattern depends on the basis only; ``v`` is set per matrix."""

    def __init__(self, v, basis):
        import scipy.sparse as sp

        self.v = v
        self.n_par = len(basis)
        self.i, self.j, self.val, self.own = _terms(basis, basis[0].shape[0])
        self.s = sp.csr_matrix((self.val, (self.own, np.arange(self.val.size))),
                               shape=(self.n_par, self.val.size))

    def grad_hess(self, y, v=None):
        v = self.v if v is None else v
        z = v.conj().T @ y @ v
        g = -np.real(self.s @ z[self.j, self.i])
        # H_kl = Re sum_{e in k, f in l} v_e v_f Z[j_e, i_f] Z[j_f, i_e]
        zz = z[np.ix_(self.j, self.i)]
        h = np.real(self.s @ (self.s @ (zz * zz.T).T).T)
        return g, h


class BarrierBasis:
    """The matrix-independent parts of :func:`dg_barrier_feasible` for one scaling basis
    (sparse patterns of the three LMIs and the start point), compiled once and re-used for every
    matrix of the same structure (a frequency cover solves hundreds).

    Parameters
    ----------
    d_basis, g_basis : sequence of (n, n) Hermitian arrays
        Bases of the admissible ``D`` and ``G``.
    """

    def __init__(self, d_basis, g_basis):
        eb = np.asarray(d_basis, complex)
        n = eb.shape[1]
        fb = np.asarray(g_basis, complex).reshape(-1, n, n)
        self.n, self.eb, self.fb = n, eb, fb
        self.nd, self.ng = len(eb), len(fb)
        zero = np.zeros((n, n), complex)
        # F1 = t I - Phi(z) = V (sum_k w_k Phi1_k) V^H with V = [M^H, I], w = (z, t):
        # D part  M^H E M - E  ->  blkdiag(E, -E);  G part j(F M - M^H F)  ->  [[0, -jF], [jF, 0]]
        b1 = [-np.block([[e, zero], [zero, -e]]) for e in eb]
        b1 += [-np.block([[zero, -1j * f], [1j * f, zero]]) for f in fb]
        b1.append(np.block([[zero, zero], [zero, np.eye(n)]]))
        self.f1 = _LogDet(None, b1)
        self.fd = _LogDet(np.eye(n), list(eb))  # F2 = D - I and F3 = kappa I - D
        # D = 2 I in the basis (least squares; exact when I is in the span)
        a = eb.reshape(self.nd, -1).T
        self.x0 = np.linalg.lstsq(np.vstack([a.real, a.imag]),
                                  np.concatenate([2 * np.eye(n).ravel().real, np.zeros(n * n)]),
                                  rcond=None)[0]


def dg_barrier_feasible(m, d_basis=None, g_basis=None, *, kappa=1e6, max_newton=30, x0=None, y0=None,
                        basis=None):
    """A feasible ``(D, G)`` of the D-G LMI at level 1, or None.

    Parameters
    ----------
    m : (n, n) complex array
        The matrix seen by the perturbation (already balanced, ideally).
    d_basis, g_basis : sequence of (n, n) Hermitian arrays
        Bases of the admissible ``D`` and ``G`` (e.g. per-block identities or diagonals); not
        needed when ``basis`` is given.
    kappa : float
        Upper bound ``D <= kappa I`` (with ``D >= I``: keeps the problem bounded).
    max_newton : int
        Newton steps in all.
    x0, y0 : array, optional
        Start coefficients (``D`` must satisfy ``I < D < kappa I``); default ``D = 2 I``, ``G = 0``.
    basis : BarrierBasis, optional
        The compiled basis (re-used across matrices); built from ``d_basis, g_basis`` if None.

    Returns
    -------
    (D, G) or None
        ``D, G`` with ``lambda_max(Phi) < 0`` in floating point, None when the method proved
        ``min t > 0`` (infeasible within the bound), stalled or ran out of steps.
    """
    if basis is None:
        basis = BarrierBasis(d_basis, g_basis)
    m = np.asarray(m, complex)
    n = m.shape[0]
    if n != basis.n:
        raise ValueError(f"m is {m.shape}, the basis is for {basis.n} x {basis.n} matrices")
    fb, nd, ng = basis.fb, basis.nd, basis.ng
    nz = nd + ng
    v1 = np.hstack([m.conj().T, np.eye(n)])
    f1, fd = basis.f1, basis.fd
    if x0 is None:
        x0 = basis.x0
    z = np.concatenate([np.asarray(x0, float), np.zeros(ng) if y0 is None else np.asarray(y0, float)])
    eye = np.eye(n)
    n2 = 2 * n
    sel = f1.own < nz
    i_sel, j_sel, val_sel, own_sel = f1.i[sel], f1.j[sel], f1.val[sel], f1.own[sel]

    def parts(z):
        # Phi(z) = -V (sum_k z_k Phi1_k) V^H; D(z) = sum_k z_k E_k (scatter-adds of the nonzeros)
        big = np.zeros((n2, n2), complex)
        np.add.at(big, (i_sel, j_sel), -z[own_sel] * val_sel)
        phi = v1 @ big @ v1.conj().T
        d = np.zeros((n, n), complex)
        np.add.at(d, (fd.i, fd.j), z[fd.own] * fd.val)
        return 0.5 * (phi + phi.conj().T), 0.5 * (d + d.conj().T)

    def done(z, d):
        return d, np.tensordot(z[nd:], fb, axes=1) if ng else np.zeros((n, n), complex)

    phi, d = parts(z)
    t = float(np.linalg.eigvalsh(phi)[-1])
    if t < 0:
        return done(z, d)
    t += 0.1 * max(abs(t), 1e-3) + 1e-3
    theta = 3 * n  # barrier parameter (three n x n LMIs)
    tau = theta / max(abs(t), 1e-3)

    def value(z, t):
        phi, d = parts(z)
        out = tau * t
        for f in (t * eye - phi, d - eye, kappa * eye - d):
            try:
                lo = np.linalg.cholesky(f)
            except np.linalg.LinAlgError:
                return np.inf
            out -= 2 * np.sum(np.log(np.abs(np.diag(lo))))
        return out

    f_now = value(z, t)
    if not np.isfinite(f_now):
        return None
    for _ in range(int(max_newton)):
        phi, d = parts(z)
        try:
            g1, h1 = f1.grad_hess(np.linalg.inv(t * eye - phi), v1)
            g2, h2 = fd.grad_hess(np.linalg.inv(d - eye))
            g3, h3 = fd.grad_hess(np.linalg.inv(kappa * eye - d))
        except np.linalg.LinAlgError:
            return None
        grads = g1.copy()
        grads[-1] += tau
        grads[:nd] += g2 - g3
        hess = h1.copy()
        hess[:nd, :nd] += h2 + h3
        try:
            step = -np.linalg.solve(hess + 1e-14 * np.trace(hess) / (nz + 1) * np.eye(nz + 1), grads)
        except np.linalg.LinAlgError:
            return None
        dec = float(-grads @ step)
        h = 1.0
        while h > 1e-10:
            zn, tn = z + h * step[:-1], t + h * step[-1]
            fn = value(zn, tn)
            if fn <= f_now - 0.25 * h * dec:
                break
            h *= 0.5
        else:
            return None
        z, t, f_now = zn, tn, fn
        phi, d = parts(z)
        lam = float(np.linalg.eigvalsh(phi)[-1])
        if lam < 0:
            return done(z, d)
        if dec < 0.05:  # roughly centred: the optimum of min t lies within theta / tau of t
            if t - theta / tau > 0:
                return None  # proven infeasible (with D in [I, kappa I])
            tau *= 8.0
            f_now = value(z, t)
    return None
