"""Dense barrier solver for the Dinkelbach SDPs of *small* D-G LMIs (few rows, few scalings).

The structured solver of :mod:`mulft.bounds.lmi_ipm` gathers its Newton systems from the entry
structure of the LMI basis, which pays off when there are many scaling parameters. For a small
problem (``n = 6``, ten parameters) its cost is the fixed Python cost of some forty numpy calls per
Newton step. This module solves the same SDP::

    minimise t  s.t.  t T - (A(x, y) - lambda D_r(x)) > 0,  D blocks > eps I,  |y| < g_max,
                      tr D_r = nw

by the same primal log-barrier path (same barrier, same weights, same exact line search, same
stopping rules), but with every constraint written as one dense Hermitian family
``F(z) = sum_p z_p F_p + F_0`` (the LMI and the positive semidefinite D blocks, block diagonal)
plus a few linear inequalities ``B z + b_0 > 0``. A Newton step is then one Cholesky factor, one
triangular inverse and two stacked products::

    W_p = L^-1 F_p L^-H,    g_p = -tr W_p,    H_pq = tr(W_p W_q) = Re <W_p, W_q>

with LAPACK called directly (the ``numpy.linalg`` wrappers cost tens of microseconds each on a
6 x 6 matrix). The iterates are those of :func:`mulft.bounds.lmi_ipm.dinkelbach_ipm`'s structured
solver up to rounding; the bound is re-certified in float64 by the caller as before.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg.lapack as lapack

from mulft.bounds.lmi_units import lmi_units
from mulft.bounds.scalings import scaling_basis

__all__ = ["DenseLMI", "dense_is_small", "TAU0_GAP", "TAU_FACTOR", "CENTRE_TOL"]

#: the dense solver is used while ``m * N^2`` (parameters x LMI entries) stays below this
DENSE_MAX_WORK = 30000

TAU0_GAP = 0.1  # first barrier weight: duality gap ~ this x lambda (as in lmi_ipm)
TAU_FACTOR = 60.0  # barrier weight increase per centring
CENTRE_TOL = 1e-3  # half the Newton decrement at which an intermediate centring stops


def dense_is_small(structure) -> bool:
    """True when the dense solver of this module is cheaper than the structured one.

    Parameters
    ----------
    structure : BlockStructure
        The block structure.

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, RealScalar, ComplexScalar
    >>> dense_is_small(BlockStructure([RealScalar("a"), ComplexScalar("b")]))
    True
    """
    basis = scaling_basis(structure)
    tr = lmi_units(structure)
    n_psd = sum(E.shape[1] for _, E in tr.psd_blocks) + sum(E.shape[1] for _, E, _ in tr.kron_psd)
    big_n = basis.nw + n_psd
    return tr.m * big_n * big_n <= DENSE_MAX_WORK


LINE_RTOL = 1e-7  # relative accuracy of the exact line search
_PY_LOOP_MAX = 48  # below this many terms the 1-D line search runs on Python floats (cheaper)


def _derivs(r, lin, h):
    """``phi'(h)`` and ``phi''(h)`` of ``phi(h) = lin h - sum log(1 + h r)``."""
    if isinstance(r, list):
        d1, d2 = lin, 0.0
        for x in r:
            t = x / (1.0 + h * x)
            d1 -= t
            d2 += t * t
        return d1, d2
    rq = r / (1.0 + h * r)
    return lin - rq.sum(), float(rq @ rq)


def _line_min(r, lin, hi):
    """Minimiser of the convex ``phi`` on ``(0, hi)`` (``phi'(hi) > 0``), relative accuracy 1e-7."""
    lo = 0.0
    sk = min(1.0, 0.5 * hi)
    for _ in range(40):
        d1, d2 = _derivs(r, lin, sk)
        if d1 < 0:
            lo = sk
        else:
            hi = sk
        sn = sk - d1 / d2 if d2 > 0 else 0.5 * (lo + hi)
        if not (lo < sn < hi):
            sn = 0.5 * (lo + hi)
        if abs(sn - sk) <= LINE_RTOL * max(sn, 1e-300) or hi - lo <= 1e-9 * hi:
            return sn
        sk = sn
    return sk


def _chol(S):
    """Lower Cholesky factor of a Hermitian matrix (lower triangle read) or None."""
    L, info = lapack.zpotrf(S, lower=1, clean=1)
    return L if info == 0 else None


class DenseLMI:
    """The barrier problem of the Dinkelbach SDPs for one pre-scaled matrix, in dense form.

    Parameters
    ----------
    M : ndarray (nz, nw)
        The pre-scaled matrix of the D-G LMI.
    structure : BlockStructure
        The block structure.
    eps : float
        Lower bound on the D blocks.
    g_max : float
        Bound on the G parameters.
    """

    def __init__(self, M, structure, *, eps=1e-9, g_max=1e4):
        basis = scaling_basis(structure)
        tr = lmi_units(structure)
        nw, nd, ng = basis.nw, basis.n_d, basis.n_g
        self.m = m = nd + ng + 1
        self.nw, self.nd, self.ng = nw, nd, ng
        Mh = M.conj().T
        self._AD = Mh[None] @ basis.Ec @ M[None]  # D parameters: M^H Ec_p M
        self._Er = basis.Er
        if ng:
            GM = basis.EG @ M[None]
            self._AG = 1j * (GM - np.swapaxes(GM.conj(), 1, 2))
        psd = list(tr.psd_blocks) + [(sl, E) for sl, E, _ in tr.kron_psd]
        n_psd = sum(E.shape[1] for _, E in psd)
        self.N = N = nw + n_psd
        self._F = np.zeros((m, N, N), complex)
        self.F0 = np.zeros((N, N), complex)
        off = nw
        for sl, E in psd:
            k = E.shape[1]
            self._F[sl, off : off + k, off : off + k] = E
            self.F0[off : off + k, off : off + k] = -eps * np.eye(k)
            off += k
        # linear inequalities B z + b0 > 0: scalar D parameters > eps, |y| < g_max
        pos = np.asarray(tr.pos_params, int)
        nl = pos.size + 2 * ng
        B = np.zeros((nl, m))
        b0 = np.zeros(nl)
        B[np.arange(pos.size), pos] = 1.0
        b0[: pos.size] = -eps
        j = np.arange(ng)
        B[pos.size + j, nd + j] = -1.0
        B[pos.size + ng + j, nd + j] = 1.0
        b0[pos.size :] = g_max
        self.B, self.BT, self.b0 = B, np.ascontiguousarray(B.T), b0
        self.nu = N + nl
        self.a = np.zeros(m)
        self.a[:nd] = tr.trace_row

    def family(self, lam, Tmat):
        """``F_p`` for this ``lambda`` and normalisation ``T`` (flattened, ``(m, N * N)``)."""
        nw, nd, ng = self.nw, self.nd, self.ng
        F = self._F
        F[:nd, :nw, :nw] = lam * self._Er - self._AD
        if ng:
            F[nd : nd + ng, :nw, :nw] = -self._AG
        F[-1, :nw, :nw] = np.eye(nw) if Tmat is None else Tmat
        F = 0.5 * (F + np.swapaxes(F.conj(), 1, 2))
        return F, F.reshape(self.m, -1)

    def barrier_sdp(self, lam, z0, *, gap_tol=1e-10, max_newton=300, Tmat=None):
        """Minimise ``t`` for this ``lambda`` from the strictly feasible ``z0 = (x, y, t)``.

        Parameters
        ----------
        lam : float
            The Dinkelbach ``lambda_k``.
        z0 : ndarray (m,)
            Strictly feasible start.
        gap_tol : float
            Relative duality gap at which the path stops (times ``max(|lambda|, 1e-3)``).
        max_newton : int
            Newton step budget.
        Tmat : ndarray (nw, nw), optional
            The normalisation of ``t`` (default the identity).

        Returns
        -------
        (z, n_newton, ok)
        """
        N, m = self.N, self.m
        F, Ff = self.family(lam, Tmat)
        F0 = self.F0
        B, BT, b0, a = self.B, self.BT, self.b0, self.a
        nu = self.nu

        def factor(z):
            L = _chol((z @ Ff).reshape(N, N) + F0)
            if L is None:
                return None
            s = B @ z + b0
            if s.size and s.min() <= 0:
                return None
            return L, s

        def newton_system(fac, tau):
            L, s = fac
            Li, _ = lapack.ztrtri(L, lower=1)
            W = (Li @ F) @ Li.conj().T
            Wf = W.reshape(m, N * N)
            g = -Wf[:, :: N + 1].real.sum(axis=1)
            Wr = np.concatenate([Wf.real, Wf.imag], axis=1)
            H = Wr @ Wr.T
            if s.size:
                q = 1.0 / s
                g -= BT @ q
                H += (BT * (q * q)) @ B
            g[-1] += tau
            return g, H, Li

        def solve(g, H):
            c, info = lapack.dpotrf(H, lower=1)
            if info == 0:
                hg, info = lapack.dpotrs(c, np.stack([g, a], axis=1), lower=1)
            if info == 0:
                nu_eq = -(a @ hg[:, 0]) / (a @ hg[:, 1])
                return -hg[:, 0] - nu_eq * hg[:, 1]
            K = np.zeros((m + 1, m + 1))
            K[:m, :m] = H
            K[:m, m] = a
            K[m, :m] = a
            try:
                return np.linalg.solve(K, np.concatenate([-g, [0.0]]))[:m]
            except np.linalg.LinAlgError:
                return None

        def exact_step(dz, Li, s, tau):
            """Minimise ``tau t + barrier`` along ``z + h dz`` (all terms ``-sum log(1 + h r)``)."""
            C = Li @ (dz @ Ff).reshape(N, N) @ Li.conj().T
            w, _, info = lapack.zheevd(C, compute_v=0, lower=1)
            if info != 0:
                w = np.linalg.eigvalsh(0.5 * (C + C.conj().T))
            r = np.concatenate([w, (B @ dz) / s]) if s.size else w
            lin = tau * dz[-1]
            neg = r[r < 0]
            s_max = float(np.min(-1.0 / neg)) if neg.size else np.inf
            hi = 0.99 * s_max if np.isfinite(s_max) else 1.0
            if not np.isfinite(s_max):
                while lin - np.sum(r / (1.0 + hi * r)) < 0 and hi < 1e8:
                    hi *= 2.0
            if lin - np.sum(r / (1.0 + hi * r)) <= 0:
                return hi
            # phi is convex on [0, hi]: safeguarded Newton on phi' = 0 from the Newton step
            # (h = 1, the minimiser near the central path), bisection when it leaves the bracket
            return _line_min(r.tolist() if r.size <= _PY_LOOP_MAX else r, lin, hi)

        z = np.asarray(z0, float).copy()
        fac = factor(z)
        if fac is None:
            return z, 0, False
        scale = max(abs(lam), 1e-3)
        tau = nu / max(TAU0_GAP * scale, 1e-12)
        tau_final = nu / (gap_tol * scale)
        n_newton = 0
        while True:
            final = tau >= tau_final
            for _ in range(60):
                g, H, Li = newton_system(fac, tau)
                dz = solve(g, H)
                n_newton += 1
                if dz is None:
                    return z, n_newton, False
                dec = -g @ dz
                if not np.isfinite(dec):
                    return z, n_newton, False
                if dec / 2 <= (1e-9 if final else CENTRE_TOL) or (final and dec < 1e-7):
                    break
                step = exact_step(dz, Li, fac[1], tau)
                while True:
                    zn = z + step * dz
                    facn = factor(zn)
                    if facn is not None:
                        break
                    step *= 0.5
                    if step < 1e-14:
                        return z, n_newton, final  # stalled at rounding level
                z, fac = zn, facn
                if n_newton >= max_newton:
                    return z, n_newton, False
            if final:
                return z, n_newton, True
            tau = min(tau * TAU_FACTOR, tau_final)
