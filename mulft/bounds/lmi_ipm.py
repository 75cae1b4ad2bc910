"""Structured barrier (path-following) solver for the Dinkelbach SDPs of the D-G LMI.

:func:`dinkelbach_ipm` solves the same Dinkelbach sequence as :func:`mulft.bounds.lmi.dinkelbach`
(``minimise t s.t. A(x, y) - lambda_k D_r(x) <= t T_k``), but each SDP by a primal log-barrier
method whose Newton systems are assembled from the structure of the LMI basis (see the comment
block below), not by a general conic solver. :func:`lambda_max` is the float64 objective both
iterations use. The Dinkelbach loop stops when an SDP improves ``lambda`` by less than
``stop_rtol`` (relative): by the superlinear convergence of the normalised iteration the remaining
improvement is then much smaller still.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla

from mulft.bounds.lmi_dense import TAU0_GAP, DenseLMI, dense_is_small
from mulft.bounds.lmi_units import lmi_units
from mulft.bounds.scalings import ScalingBasis, scaling_basis

__all__ = ["dinkelbach_ipm", "lambda_max"]

GTOL_FACTOR = 1e-3  # next SDP gap = this x the last relative improvement
SLACK0 = 0.05  # start slack of t above lambda_max(A - lam D_k, D_k), relative to lambda
SLACK0_WARM = 0.05  # the same for a first SDP from a descent warm start


def lambda_max(M, basis: ScalingBasis, x, y) -> float:
    """Largest generalised eigenvalue of ``(M^H D_c M + j(GM - M^H G^H), D_r)``; inf if D_r is not PD.

    Parameters
    ----------
    M : ndarray
        The matrix.
    basis : ScalingBasis
        The D-G scaling basis of the structure.
    x, y : ndarray
        Coordinates of the D and G scalings in ``basis``.
    """
    Dr = basis.D_r(x)
    Dc = basis.D_c(x)
    A = M.conj().T @ Dc @ M
    if basis.n_g:
        GM = basis.G(y) @ M
        A = A + 1j * (GM - GM.conj().T)
    try:
        L = np.linalg.cholesky(0.5 * (Dr + Dr.conj().T))
    except np.linalg.LinAlgError:
        return np.inf
    Li = np.linalg.inv(L)
    C = Li @ A @ Li.conj().T
    return float(np.linalg.eigvalsh(0.5 * (C + C.conj().T))[-1])


def _barrier_sdp(M, structure, lam, z0, *, eps=1e-9, g_max=1e4, gap_tol=1e-10, max_newton=300, Tmat=None):
    """Minimise t s.t. tI - (A(x,y) - lam D_r(x)) > 0, D > eps I, tr D_r = nw, |y| < g_max.

    Primal log-barrier path following with damped Newton steps (equality via KKT).
    Returns (z, n_newton, ok).
    """
    tr = lmi_units(structure)
    basis = scaling_basis(structure)
    nw, nd, ng = basis.nw, basis.n_d, basis.n_g
    m = tr.m
    V = np.concatenate([np.eye(nw), M.conj().T], axis=1)
    f1, f2 = tr.phis(lam)
    Mh = M.conj().T

    # S0(z) = sum_p z_p K_p, K_p = -C_p (x, y) and K_t = I: one real GEMV per evaluation
    CD = Mh[None] @ basis.Ec @ M[None] - lam * basis.Er
    if ng:
        GM = basis.EG @ M[None]
        CD = np.concatenate([CD, 1j * (GM - np.swapaxes(GM.conj(), 1, 2))], axis=0)
    Tmat = np.eye(nw) if Tmat is None else np.asarray(Tmat, complex)
    tu, tv = np.nonzero(np.abs(Tmat) > 0)
    special = tr.special[:-1] + [(m - 1, tu, tv, np.zeros(tu.size, bool), Tmat[tu, tv])]
    K = np.concatenate([-CD, Tmat[None]], axis=0).reshape(m, -1)
    allpsd = list(tr.psd_blocks) + [(sl, E) for sl, E, _ in tr.kron_psd]
    K = 0.5 * (K + K.reshape(m, nw, nw).transpose(0, 2, 1).conj().reshape(m, -1))
    Kre, Kim = K.real.copy(), K.imag.copy()

    def S0_of(z):
        return (z @ Kre + 1j * (z @ Kim)).reshape(nw, nw)

    def barrier(z):
        """Barrier value (inf if infeasible) and factors."""
        val = 0.0
        try:
            L0 = np.linalg.cholesky(S0_of(z))
        except np.linalg.LinAlgError:
            return np.inf, None
        val -= 2 * np.sum(np.log(np.diag(L0).real))
        xp = z[tr.pos_params] - eps
        if np.any(xp <= 0):
            return np.inf, None
        val -= np.sum(np.log(xp))
        Lb = []
        for sl, E in allpsd:
            Db = np.tensordot(z[sl], E, axes=1) - eps * np.eye(E.shape[1])
            try:
                L = np.linalg.cholesky(0.5 * (Db + Db.conj().T))
            except np.linalg.LinAlgError:
                return np.inf, None
            val -= 2 * np.sum(np.log(np.diag(L).real))
            Lb.append(L)
        if ng:
            yv = z[nd : nd + ng]
            if np.any(np.abs(yv) >= g_max):
                return np.inf, None
            val -= np.sum(np.log(g_max - yv) + np.log(g_max + yv))
        return val, (L0, Lb)

    def grad_hess(z, fac):
        L0, Lb = fac
        Li = np.linalg.inv(L0)
        Y = Li.conj().T @ Li
        Z = V.conj().T @ Y @ V
        g = -tr.functional(Z, f1, f2, lam, special)
        psd_inv = []
        for (sl, E, e0), L in zip(tr.kron_psd, Lb[len(tr.psd_blocks):]):
            Lbi = np.linalg.inv(L)
            Yb = Lbi.conj().T @ Lbi
            g[sl] -= np.real(np.einsum("pab,ba->p", E, Yb))
            psd_inv.append((e0, Yb))
        H = tr.hessian(Z, f1, f2, lam, special, psd_inv)
        xp = z[tr.pos_params] - eps
        g[tr.pos_params] -= 1.0 / xp
        H[tr.pos_params, tr.pos_params] += 1.0 / xp**2
        for (sl, E), L in zip(tr.psd_blocks, Lb[: len(tr.psd_blocks)]):
            Lbi = np.linalg.inv(L)
            W = Lbi[None] @ E @ Lbi.conj().T[None]
            Wf = W.reshape(W.shape[0], -1)
            g[sl] -= np.real(np.einsum("pii->p", W))
            H[sl, sl] += np.real(Wf.conj() @ Wf.T)
        if ng:
            yv = z[nd : nd + ng]
            ia = slice(nd, nd + ng)
            g[ia] += 1.0 / (g_max - yv) - 1.0 / (g_max + yv)
            H[ia, ia] += np.diag(1.0 / (g_max - yv) ** 2 + 1.0 / (g_max + yv) ** 2)
        return g, H

    def _exact_step(z, dz, fac, tau):
        """Minimise tau t + barrier along z + s dz exactly (all terms are -sum log(1 + s r))."""
        L0, Lb = fac
        Li = np.linalg.inv(L0)  # numpy: scipy's threaded trsm is ~1000x slower when the cores are busy
        dS = S0_of(dz)
        C0 = Li @ dS @ Li.conj().T
        rs = [np.linalg.eigvalsh(0.5 * (C0 + C0.conj().T))]
        xp = z[tr.pos_params] - eps
        rs.append(dz[tr.pos_params] / xp)
        for (sl, E), L in zip(allpsd, Lb):
            Lbi = np.linalg.inv(L)
            dDb = np.tensordot(dz[sl], E, axes=1)
            Cb = Lbi @ dDb @ Lbi.conj().T
            rs.append(np.linalg.eigvalsh(0.5 * (Cb + Cb.conj().T)))
        if ng:
            yv, dy = z[nd : nd + ng], dz[nd : nd + ng]
            rs.append(-dy / (g_max - yv))
            rs.append(dy / (g_max + yv))
        r = np.concatenate(rs)
        lin = tau * dz[-1]
        neg = r[r < 0]
        s_max = float(np.min(-1.0 / neg)) if neg.size else np.inf

        def dphi(s):
            return lin - np.sum(r / (1.0 + s * r))

        hi = 0.99 * s_max if np.isfinite(s_max) else 1.0
        if not np.isfinite(s_max):
            while dphi(hi) < 0 and hi < 1e8:
                hi *= 2.0
        if dphi(hi) <= 0:
            return hi
        # phi is convex on [0, hi]: safeguarded Newton on phi' = 0 (bisection when it leaves the
        # bracket), a handful of evaluations instead of ~20 bisection steps
        lo, sk = 0.0, 0.0
        for _ in range(40):
            q = 1.0 / (1.0 + sk * r)
            d1 = lin - np.dot(r, q)
            if d1 < 0:
                lo = sk
            else:
                hi = sk if sk > 0 else hi
            d2 = np.dot(r * r, q * q)
            sn = sk - d1 / d2 if d2 > 0 else 0.5 * (lo + hi)
            if not (lo < sn < hi):
                sn = 0.5 * (lo + hi)
            if abs(sn - sk) <= 1e-7 * max(sn, 1e-300) or hi - lo <= 1e-9 * hi:
                return sn
            sk = sn
        return sk

    nu = nw + len(tr.pos_params) + sum(E.shape[1] for _, E in allpsd) + 2 * ng
    z = np.asarray(z0, float).copy()
    a = np.zeros(m)
    a[:nd] = tr.trace_row
    c = np.zeros(m)
    c[-1] = 1.0
    fval, fac = barrier(z)
    if not np.isfinite(fval):
        return z, 0, False
    tau = nu / max(TAU0_GAP * max(abs(lam), 1e-3), 1e-12)
    n_newton = 0
    tau_final = nu / (gap_tol * max(abs(lam), 1e-3))
    while True:
        # centre for this tau
        for _ in range(60):
            g, H = grad_hess(z, fac)
            g = g + tau * c
            try:
                cf = sla.cho_factor(H, lower=True, check_finite=False)
                hg = sla.cho_solve(cf, np.stack([g, a], axis=1), check_finite=False)
                nu_eq = -(a @ hg[:, 0]) / (a @ hg[:, 1])
                dz = -hg[:, 0] - nu_eq * hg[:, 1]
            except (np.linalg.LinAlgError, sla.LinAlgError):
                K = np.zeros((m + 1, m + 1))
                K[:m, :m] = H
                K[:m, m] = a
                K[m, :m] = a
                rhs = np.concatenate([-g, [0.0]])
                try:
                    sol = np.linalg.solve(K, rhs)
                except np.linalg.LinAlgError:
                    return z, n_newton, False
                dz = sol[:m]
            dec = -g @ dz
            n_newton += 1
            if not np.isfinite(dec):
                return z, n_newton, False
            if dec / 2 <= (1e-9 if tau >= tau_final else 1e-3) or (tau >= tau_final and dec < 1e-7):
                break
            step = _exact_step(z, dz, fac, tau)
            while True:
                zn = z + step * dz
                fn, facn = barrier(zn)
                if np.isfinite(fn):
                    break
                step *= 0.5
                if step < 1e-14:
                    return z, n_newton, tau >= tau_final  # stalled at rounding level
            z, fval, fac = zn, fn, facn
            if n_newton >= max_newton:
                return z, n_newton, False
        if tau >= tau_final:
            return z, n_newton, True
        tau = min(tau * 60.0, tau_final)


def dinkelbach_ipm(M, structure, x0, y0, *, max_iter=30, rtol=1e-10, deadline=None, gap_tol0=1e-4,
                   stop_rtol=1e-8):
    """Dinkelbach iteration on the D-G GEVP with the structured barrier solver.

    Same problem and conventions as :func:`mulft.bounds.lmi.dinkelbach`; each SDP
    ``min t s.t. A(x, y) - lambda_k D_r(x) <= t D_k`` is solved by :func:`_barrier_sdp` to a
    relative gap that shrinks with the last improvement (``1e-3 x`` it, within
    ``[1e-10, gap_tol0]``).

    Parameters
    ----------
    M : ndarray (nz, nw)
        Pre-scaled matrix (``sigma_max ~ 1``).
    structure : BlockStructure
    x0, y0 : ndarray
        Start scalings (D positive definite).
    max_iter : int
        Maximum number of SDPs.
    rtol : float
        A step counts as an improvement only when ``lambda`` drops by more than this (relative).
    deadline : float, optional
        ``time.perf_counter()`` value after which no new SDP starts.
    gap_tol0 : float
        Relative gap of the first SDP (1e-4 from a rough start; smaller from a descent start).
    stop_rtol : float
        Stop once an SDP solved to a gap of at most ``max(stop_rtol, 1e-10)`` improves ``lambda`` by
        at most ``stop_rtol`` (relative). ``mu`` passes ``tol`` here for large repeated-block
        problems warm-started by the descent stage: the Dinkelbach iteration converges
        superlinearly, so a step that gains less than ``tol`` leaves less than that to gain.

    Returns
    -------
    dict with ``x``, ``y``, ``lam`` (float64 ``lambda_max`` of the best scalings), ``n_sdp``,
    ``n_newton``, ``status`` (``"ok"``, ``"max_time"``, ``"max_iter"``, ``"solver_failed: ..."``),
    ``stop`` (why it stopped: ``"converged"``, ``"small_gain"``, ``"no_progress"``, ...) and
    ``history`` (``lambda`` after each improving SDP).
    """
    basis = scaling_basis(structure)
    nd, ng = basis.n_d, basis.n_g
    x = np.asarray(x0, float).copy()
    y = np.zeros(ng) if y0 is None else np.asarray(y0, float).copy()
    trv = float(np.einsum("pii->p", basis.Er).real @ x)
    x *= basis.nw / trv
    y *= basis.nw / trv
    lam = lambda_max(M, basis, x, y)
    hist = [lam]
    if not np.isfinite(lam):  # start scalings not positive definite (or non-finite data)
        return {"x": x, "y": y, "lam": lam, "n_sdp": 0, "status": "solver_failed: bad start",
                "history": hist, "n_newton": 0, "stop": "bad_start"}
    status, stop = "max_iter", "max_iter"
    n_sdp = n_newton = 0
    gtol = float(gap_tol0)
    stop_rtol = float(stop_rtol)
    dense = DenseLMI(M, structure) if dense_is_small(structure) else None
    for _ in range(max_iter):
        if deadline is not None and time.perf_counter() > deadline:
            status = stop = "max_time"
            break
        # start point: t a little above lambda_max(A - lam D_k, D_k)
        z0 = np.concatenate([x, y, [0.0]])
        Dr = basis.D_r(x)
        A = M.conj().T @ basis.D_c(x) @ M - lam * Dr
        if ng:
            GM = basis.G(y) @ M
            A = A + 1j * (GM - GM.conj().T)
        # normalisation t * D_k (Crouzeix-Ferland-Schaible): superlinear, unlike t * I
        Tm = 0.5 * (Dr + Dr.conj().T)
        try:
            Lt = np.linalg.cholesky(Tm)
            Lti = np.linalg.inv(Lt)
            C = Lti @ A @ Lti.conj().T
            t0 = float(np.linalg.eigvalsh(0.5 * (C + C.conj().T))[-1])
        except np.linalg.LinAlgError:
            Tm = None
            t0 = np.inf
        try:
            if not np.isfinite(t0):
                Tm = None
                t0 = float(np.linalg.eigvalsh(0.5 * (A + A.conj().T))[-1])
            z0[-1] = max(t0, 0.0) + (SLACK0 if gtol > 1e-5 or n_sdp else SLACK0_WARM) * max(abs(lam), 1e-3)
            if dense is not None:
                z, nn, ok = dense.barrier_sdp(lam, z0, gap_tol=gtol, Tmat=Tm)
            else:
                z, nn, ok = _barrier_sdp(M, structure, lam, z0, gap_tol=gtol, Tmat=Tm)
        except (np.linalg.LinAlgError, ValueError, FloatingPointError) as exc:
            status = stop = f"solver_failed: {type(exc).__name__}"
            break
        n_sdp += 1
        n_newton += nn
        xn, yn = z[:nd], z[nd : nd + ng]
        lam_new = lambda_max(M, basis, xn, yn) if basis.d_min_eig(xn) > 0 else np.inf
        accurate = gtol <= max(stop_rtol, 1e-10) * (1 + 1e-12)
        if lam_new < lam * (1 - rtol) if lam > 0 else lam_new < lam:
            improved = lam - lam_new
            x, y, lam = xn, yn, lam_new
            hist.append(lam)
            rel = improved / max(abs(lam), 1e-300)
            if rel <= stop_rtol and accurate:
                status, stop = "ok", ("converged" if stop_rtol <= 1e-8 else "small_gain")
                break
            gtol = float(np.clip(GTOL_FACTOR * rel, 1e-10, gap_tol0))
        elif not accurate:
            gtol = max(min(stop_rtol, gtol * 1e-2), 1e-10)  # no progress at low accuracy: sharpen
        else:
            status = "ok" if ok else "solver_failed: barrier"
            stop = "no_progress"
            break
    return {"x": x, "y": y, "lam": lam, "n_sdp": n_sdp, "status": status, "history": hist,
            "n_newton": n_newton, "stop": stop}
