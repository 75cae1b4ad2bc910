"""The D-G LMI of many matrices at once: Dinkelbach iterations run in lockstep.

A frequency sweep solves the same small LMI (same block structure) for hundreds of matrices
``M(j omega_k)``. Solved one by one, each costs the fixed Python cost of its Newton steps; here the
Dinkelbach iteration of :func:`mulft.bounds.lmi_ipm.dinkelbach_ipm` and the barrier path of
:class:`mulft.bounds.lmi_dense.DenseLMI` run for all matrices together: every Newton step is a
handful of stacked numpy calls (stacked Cholesky factors, stacked products, stacked
eigenvalues), with per-matrix barrier weights, stopping rules and step lengths. Each matrix follows
its own path from its own start (nothing is shared between matrices), so the result of one matrix
does not depend on which others are in the batch; the scalings returned are re-certified in float64
by the caller (:func:`mulft.bounds.upper_batch.dg_upper_batch`).
"""

from __future__ import annotations

import numpy as np

from mulft.bounds.lmi_dense import CENTRE_TOL, TAU0_GAP, TAU_FACTOR, DenseLMI
from mulft.bounds.lmi_ipm import GTOL_FACTOR, SLACK0, SLACK0_WARM
from mulft.bounds.scalings import scaling_basis

__all__ = ["dinkelbach_batch", "LOW_RANK_MIN_ROWS"]

#: structures without repeated-scalar D blocks and at least this many rows use the low-rank form
LOW_RANK_MIN_ROWS = 10


def _chol_stack(S):
    """Stacked lower Cholesky factors and a mask of the matrices that have one."""
    try:
        return np.linalg.cholesky(S), np.ones(S.shape[0], bool)
    except np.linalg.LinAlgError:
        L = np.zeros_like(S)
        ok = np.zeros(S.shape[0], bool)
        for i in range(S.shape[0]):
            try:
                L[i] = np.linalg.cholesky(S[i])
                ok[i] = True
            except np.linalg.LinAlgError:
                pass
        return L, ok


def _lambda_max(Ms, basis, X, Y):
    """Stacked :func:`mulft.bounds.lmi_ipm.lambda_max` (inf where D_r is not positive definite)."""
    Dr, Dc = basis.stack_d(X)
    Mh = np.swapaxes(Ms.conj(), 1, 2)
    A = Mh @ Dc @ Ms
    if basis.n_g:
        GM = basis.stack_g(Y) @ Ms
        A = A + 1j * (GM - np.swapaxes(GM.conj(), 1, 2))
    L, ok = _chol_stack(0.5 * (Dr + np.swapaxes(Dr.conj(), 1, 2)))
    L[~ok] = np.eye(L.shape[1])
    Li = np.linalg.inv(L)
    C = Li @ A @ np.swapaxes(Li.conj(), 1, 2)
    lam = np.linalg.eigvalsh(0.5 * (C + np.swapaxes(C.conj(), 1, 2)))[:, -1]
    return np.where(ok, lam, np.inf), Dr, A


class _Batch:
    """Stacked dense barrier data (the :class:`DenseLMI` of every matrix, one structure)."""

    def __init__(self, Ms, structure):
        basis = scaling_basis(structure)
        p0 = DenseLMI(Ms[0], structure)
        self.m, self.N, self.nu, self.a = p0.m, p0.N, p0.nu, p0.a
        self.B, self.BT, self.b0, self.F0 = p0.B, p0.BT, p0.b0, p0.F0
        self.nw, self.nd, self.ng = basis.nw, basis.n_d, basis.n_g
        self.template = p0.family(0.0, None)[0]  # PSD-block parts of F_p (the rest is overwritten)
        Mh = np.swapaxes(Ms.conj(), 1, 2)
        self.Er = basis.Er
        self.nz = basis.nz
        low_rank = p0.N == basis.nw and basis.nw >= LOW_RANK_MIN_ROWS
        self.entries = self._entries(basis) if low_rank else None
        if self.entries is not None:
            k = Ms.shape[0]
            self.V = np.concatenate([np.broadcast_to(np.eye(basis.nw), (k, basis.nw, basis.nw)), Mh], axis=2)
            e_p, e_a, e_b = self.entries[:3]
            P = basis.nw + basis.nz
            self.incidence = np.zeros((self.m, e_p.size))
            self.incidence[e_p, np.arange(e_p.size)] = 1.0
            pos, inv = np.unique(e_a * P + e_b, return_inverse=True)
            to_pos = np.zeros((e_p.size, pos.size), complex)
            to_pos[np.arange(e_p.size), inv] = 1.0
            self.positions = (pos, to_pos)
        self.AD = Mh[:, None] @ basis.Ec[None] @ Ms[:, None]  # (k, nd, nw, nw)
        if self.ng:
            GM = basis.EG[None] @ Ms[:, None]
            self.AG = 1j * (GM - np.swapaxes(GM.conj(), 2, 3))

    def _entries(self, basis):
        """Non-zeros of ``Phi_p`` (``F_p = V Phi_p V^H``): parameter, row, column, constant value,
        weight of lambda, and whether the value is an entry of ``T`` (the ``t`` parameter)."""
        nw, nd, ng = basis.nw, basis.n_d, basis.n_g
        rows = []
        for p in range(nd):
            for a, b in zip(*np.nonzero(basis.Er[p])):
                rows.append((p, a, b, 0.0, basis.Er[p][a, b], False))
            for a, b in zip(*np.nonzero(basis.Ec[p])):
                rows.append((p, nw + a, nw + b, -basis.Ec[p][a, b], 0.0, False))
        for q in range(ng):
            for a, b in zip(*np.nonzero(basis.EG[q])):
                rows.append((nd + q, a, nw + b, -1j * basis.EG[q][a, b], 0.0, False))
                rows.append((nd + q, nw + b, a, 1j * np.conj(basis.EG[q][a, b]), 0.0, False))
        pattern = np.any(basis.Er != 0, axis=0) | np.eye(nw, dtype=bool)
        for a, b in zip(*np.nonzero(pattern)):
            rows.append((nd + ng, a, b, 0.0, 0.0, True))
        cols = list(zip(*rows))
        return (np.array(cols[0], int), np.array(cols[1], int), np.array(cols[2], int),
                np.array(cols[3], complex), np.array(cols[4], complex), np.array(cols[5], bool))

    def family(self, idx, lams, Tms):
        """Hermitian ``F_p`` of the matrices ``idx`` for their ``lambda`` and ``T``: (k, m, N, N)."""
        nw, nd, ng = self.nw, self.nd, self.ng
        F = np.repeat(self.template[None], idx.size, axis=0)
        F[:, :nd, :nw, :nw] = lams[:, None, None, None] * self.Er[None] - self.AD[idx]
        if ng:
            F[:, nd : nd + ng, :nw, :nw] = -self.AG[idx]
        F[:, -1, :nw, :nw] = Tms
        return 0.5 * (F + np.swapaxes(F.conj(), 2, 3))


def _line_min_stack(r, lin, hi):
    """Row-wise minimiser of ``lin h - sum log(1 + h r)`` on ``(0, hi)`` (safeguarded Newton)."""
    k = r.shape[0]
    lo = np.zeros(k)
    sk = np.minimum(1.0, 0.5 * hi)
    out = sk.copy()
    live = np.ones(k, bool)
    for _ in range(40):
        rq = r / (1.0 + sk[:, None] * r)
        d1 = lin - rq.sum(axis=1)
        d2 = np.einsum("ij,ij->i", rq, rq)
        neg = d1 < 0
        lo = np.where(neg, sk, lo)
        hi = np.where(neg, hi, sk)
        with np.errstate(divide="ignore", invalid="ignore"):
            sn = np.where(d2 > 0, sk - d1 / d2, 0.5 * (lo + hi))
        bad = ~((lo < sn) & (sn < hi))
        sn = np.where(bad, 0.5 * (lo + hi), sn)
        done = (np.abs(sn - sk) <= 1e-7 * np.maximum(sn, 1e-300)) | (hi - lo <= 1e-9 * hi)
        newly = live & done
        out[newly] = sn[newly]
        live &= ~done
        sk = np.where(live, sn, sk)
        if not live.any():
            return out
    out[live] = sk[live]
    return out


class _DenseModel:
    """LMI terms from the dense family ``F_p`` (any structure)."""

    def __init__(self, bt, idx, lams, Tms):
        m, N = bt.m, bt.N
        F = bt.family(idx, lams, Tms)  # (k, m, N, N)
        k = F.shape[0]
        self.m, self.N, self.F0 = m, N, bt.F0
        self.Ff = F.reshape(k, m, N * N)
        self.Fcat = np.ascontiguousarray(F.transpose(0, 2, 1, 3)).reshape(k, N, m * N)  # [F_1|..|F_m]

    def compact(self, keep):
        self.Ff, self.Fcat = self.Ff[keep], self.Fcat[keep]

    def S(self, Z, sel=None):
        Ff = self.Ff if sel is None else self.Ff[sel]
        return (Z[:, None, :] @ Ff)[:, 0].reshape(-1, self.N, self.N) + self.F0

    def newton(self, Li, LiH):
        n, m, N = Li.shape[0], self.m, self.N
        # W_p = Li F_p Li^H for all p: two stacked products of N x (m N) blocks, not m small ones
        X = (Li @ self.Fcat).reshape(n, N, m, N).transpose(0, 2, 1, 3).reshape(n, m * N, N)
        Wf = (X @ LiH).reshape(n, m, N * N)
        g = -Wf[:, :, :: N + 1].real.sum(axis=2)
        Wr = np.concatenate([Wf.real, Wf.imag], axis=2)
        return g, Wr @ np.swapaxes(Wr, 1, 2), None

    def C(self, dz, Li, LiH, aux, sel):
        Ff = self.Ff if sel is None else self.Ff[sel]
        return Li @ (dz[:, None, :] @ Ff)[:, 0].reshape(-1, self.N, self.N) @ LiH


class _LowRankModel:
    """LMI terms through ``F_p = V Phi_p V^H``, ``V = [I, M^H]``, sparse ``Phi_p`` (no PSD blocks).

    The gradient and Hessian of ``-log det S`` are gathered from ``Z = V^H S^-1 V``:
    ``tr(S^-1 F_p) = sum Phi_p[a, b] Z[b, a]`` and
    ``tr(S^-1 F_p S^-1 F_q) = sum Phi_p[a, b] Phi_q[c, d] Z[b, c] Z[d, a]`` over the few non-zeros
    of ``Phi_p`` and ``Phi_q`` (O(N^3 + E^2) per step for E non-zeros, not O(m N^3)).
    """

    def __init__(self, bt, idx, lams, Tms):
        self.m, self.N = bt.m, bt.N
        P = bt.nw + bt.nz
        self.P = P
        e_p, e_a, e_b, base, lamw, tw = bt.entries
        k = idx.size
        vals = np.repeat(base[None], k, axis=0) + lams[:, None] * lamw[None]
        t_rows = np.nonzero(tw)[0]
        vals[:, t_rows] = Tms[:, e_a[t_rows], e_b[t_rows]]
        self.vals = vals
        self.V = bt.V[idx]
        self.e_p, self.e_a, self.e_b = e_p, e_a, e_b
        self.inc = bt.incidence  # (m, E)
        self.pos, self.to_pos = bt.positions  # distinct (row, col) of the entries, (E, U) map
        self.g1 = np.ravel(e_b[:, None] * P + e_a[None, :])  # Z[b_e, a_f]
        self.g2 = np.ravel(e_b[None, :] * P + e_a[:, None])  # Z[b_f, a_e]
        self.g0 = e_b * P + e_a  # Z[b_e, a_e]

    def compact(self, keep):
        self.vals, self.V = self.vals[keep], self.V[keep]

    def _phi(self, Z, vals):
        out = np.zeros((Z.shape[0], self.P * self.P), complex)
        out[:, self.pos] = (Z[:, self.e_p] * vals) @ self.to_pos
        return out.reshape(-1, self.P, self.P)

    def S(self, Z, sel=None):
        V, vals = (self.V, self.vals) if sel is None else (self.V[sel], self.vals[sel])
        return V @ self._phi(Z, vals) @ np.swapaxes(V.conj(), 1, 2)

    def newton(self, Li, LiH):
        U = Li @ self.V
        Zm = np.swapaxes(U.conj(), 1, 2) @ U  # V^H S^-1 V
        v = self.vals
        n, E = v.shape
        Zf = Zm.reshape(n, -1)
        # the incidence map is real: take real parts first (real GEMMs; a real x complex matmul
        # leaves BLAS)
        g = -((v * np.take(Zf, self.g0, axis=1)).real @ self.inc.T)
        He = ((v[:, :, None] * v[:, None, :]) * (np.take(Zf, self.g1, axis=1)
                                                 * np.take(Zf, self.g2, axis=1)).reshape(n, E, E)).real
        H = self.inc @ He @ self.inc.T
        return g, 0.5 * (H + np.swapaxes(H, 1, 2)), U

    def C(self, dz, Li, LiH, U, sel):
        Us = U if sel is None else U[sel]
        vals = self.vals if sel is None else self.vals[sel]
        return Us @ self._phi(dz, vals) @ np.swapaxes(Us.conj(), 1, 2)


def _barrier_batch(bt, idx, lams, Z0, gtols, Tms, max_newton=300):
    """Lockstep :meth:`DenseLMI.barrier_sdp` for the matrices ``idx``; returns (Z, n_newton, ok).

    The state is kept for the matrices still on their path only (compacted when some finish), so a
    Newton step costs stacked products over the live matrices, without index copies.
    """
    model = (_LowRankModel if bt.entries is not None else _DenseModel)(bt, idx, lams, Tms)
    k = idx.size
    B, BT, b0, a = bt.B, bt.BT, bt.b0, bt.a
    nl = b0.size

    def factor(Z, sel=None):
        L, ok = _chol_stack(model.S(Z, sel))
        s = Z @ BT + b0
        if nl:
            ok &= s.min(axis=1) > 0
        return L, s, ok

    Z = np.array(Z0, float)
    L, s, ok0 = factor(Z)
    scale = np.maximum(np.abs(lams), 1e-3)
    tau = bt.nu / np.maximum(TAU0_GAP * scale, 1e-12)
    tau_f = bt.nu / (gtols * scale)
    Z_out, nn_out, ok_out = Z.copy(), np.zeros(k, int), np.zeros(k, bool)
    ids = np.arange(k)
    nn = np.zeros(k, int)
    inner = np.zeros(k, int)

    def keep_only(keep):
        nonlocal ids, Z, L, s, tau, tau_f, nn, inner
        ids, Z, L, s, tau, tau_f = ids[keep], Z[keep], L[keep], s[keep], tau[keep], tau_f[keep]
        nn, inner = nn[keep], inner[keep]
        model.compact(keep)

    if not ok0.all():
        keep_only(ok0)
    while ids.size:
        n = ids.size
        final = tau >= tau_f
        Li = np.linalg.inv(L)
        LiH = np.swapaxes(Li.conj(), 1, 2)
        g, H, aux = model.newton(Li, LiH)
        if nl:
            q = 1.0 / s
            g -= q @ B
            H += (BT[None] * (q * q)[:, None, :]) @ B
        g[:, -1] += tau
        rhs = np.stack([g, np.broadcast_to(a, g.shape)], axis=2)
        try:
            hg = np.linalg.solve(H, rhs)
        except np.linalg.LinAlgError:
            hg = np.stack([np.linalg.lstsq(Hi, ri, rcond=None)[0] for Hi, ri in zip(H, rhs)])
        nu_eq = -(hg[:, :, 0] @ a) / (hg[:, :, 1] @ a)
        dz = -hg[:, :, 0] - nu_eq[:, None] * hg[:, :, 1]
        nn += 1
        inner += 1
        dec = -np.einsum("ij,ij->i", g, dz)
        bad = ~np.isfinite(dec)
        centred = ~bad & ((dec / 2 <= np.where(final, 1e-9, CENTRE_TOL)) | (final & (dec < 1e-7)))
        finish = bad | (centred & final)
        ok_now = centred & final
        more = centred & ~final  # centred: raise the weight
        tau[more] = np.minimum(tau[more] * TAU_FACTOR, tau_f[more])
        inner[more] = 0
        stepping = ~finish & ~centred
        if stepping.any():
            full = bool(stepping.all())
            sj = np.nonzero(stepping)[0]
            dzs = dz if full else dz[sj]
            Lis, LiHs, ss = (Li, LiH, s) if full else (Li[sj], LiH[sj], s[sj])
            C = model.C(dzs, Lis, LiHs, aux, None if full else sj)
            w = np.linalg.eigvalsh(0.5 * (C + np.swapaxes(C.conj(), 1, 2)))
            r = np.concatenate([w, (dzs @ BT) / ss], axis=1) if nl else w
            lin = tau[sj] * dzs[:, -1]
            with np.errstate(divide="ignore"):
                smax = np.where(r < 0, -1.0 / np.where(r < 0, r, -1.0), np.inf).min(axis=1)
            hi = np.where(np.isfinite(smax), 0.99 * smax, 1.0)
            unb = ~np.isfinite(smax)
            for _ in range(60):
                grow = unb & (lin - (r / (1.0 + hi[:, None] * r)).sum(axis=1) < 0) & (hi < 1e8)
                if not grow.any():
                    break
                hi = np.where(grow, 2.0 * hi, hi)
            inside = lin - (r / (1.0 + hi[:, None] * r)).sum(axis=1) > 0
            step = hi.copy()
            if inside.any():
                step[inside] = _line_min_stack(r[inside], lin[inside], hi[inside])
            todo = np.arange(sj.size)
            while todo.size:
                zt = Z[sj[todo]] + step[todo, None] * dzs[todo]
                Lt, st, okt = factor(zt, sj[todo])
                good = sj[todo[okt]]
                Z[good], L[good], s[good] = zt[okt], Lt[okt], st[okt]
                fail = todo[~okt]
                step[fail] *= 0.5
                stall = fail[step[fail] < 1e-14]  # stalled at rounding level
                ok_now[sj[stall]] = final[sj[stall]]
                finish[sj[stall]] = True
                todo = fail[step[fail] >= 1e-14]
            over = stepping & ~finish & (nn >= max_newton)
            finish |= over
            spent = stepping & ~finish & (inner >= 60)  # centring budget spent: next weight
            ok_now |= spent & final
            finish |= spent & final
            nxt = spent & ~final
            tau[nxt] = np.minimum(tau[nxt] * TAU_FACTOR, tau_f[nxt])
            inner[nxt] = 0
        if finish.any():
            fi = ids[finish]
            Z_out[fi], nn_out[fi], ok_out[fi] = Z[finish], nn[finish], ok_now[finish]
            keep_only(~finish)
    return Z_out, nn_out, ok_out


def dinkelbach_batch(Ms, structure, X0, Y0, *, max_iter=30, rtol=1e-10, gap_tol0=1e-4, stop_rtol=1e-8):
    """:func:`mulft.bounds.lmi_ipm.dinkelbach_ipm` for a stack of pre-scaled matrices.

    Parameters
    ----------
    Ms : ndarray (k, nz, nw)
        Pre-scaled matrices (``sigma_max ~ 1``), all with ``structure``.
    structure : BlockStructure
        The block structure (small enough for :func:`mulft.bounds.lmi_dense.dense_is_small`).
    X0, Y0 : ndarray (k, n_d), (k, n_g)
        Start scalings (D positive definite).
    max_iter, rtol, gap_tol0, stop_rtol
        As in :func:`mulft.bounds.lmi_ipm.dinkelbach_ipm`.

    Returns
    -------
    list of dict
        One per matrix, with the keys of :func:`mulft.bounds.lmi_ipm.dinkelbach_ipm`'s result.
    """
    basis = scaling_basis(structure)
    nd, ng, nw = basis.n_d, basis.n_g, basis.nw
    Ms = np.asarray(Ms, complex)
    k = Ms.shape[0]
    X = np.array(X0, float).reshape(k, nd)
    Y = np.array(Y0, float).reshape(k, ng)
    trv = X @ np.einsum("pii->p", basis.Er).real
    X *= (nw / trv)[:, None]
    Y *= (nw / trv)[:, None]
    lam, _, _ = _lambda_max(Ms, basis, X, Y)
    out = [{"n_sdp": 0, "n_newton": 0, "status": "max_iter", "stop": "max_iter", "history": [lam[i]]}
           for i in range(k)]
    active = np.isfinite(lam)
    for i in np.nonzero(~active)[0]:
        out[i].update(status="solver_failed: bad start", stop="bad_start")
    gtol = np.full(k, float(gap_tol0))
    bt = _Batch(Ms, structure)
    n_sdp = np.zeros(k, int)
    for _ in range(max_iter):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        _, Dr, A = _lambda_max(Ms[idx], basis, X[idx], Y[idx])
        A = A - lam[idx, None, None] * Dr
        Tm = 0.5 * (Dr + np.swapaxes(Dr.conj(), 1, 2))
        Lt, okt = _chol_stack(Tm)
        Lt[~okt] = np.eye(nw)
        Lti = np.linalg.inv(Lt)
        C = Lti @ A @ np.swapaxes(Lti.conj(), 1, 2)
        t0 = np.linalg.eigvalsh(0.5 * (C + np.swapaxes(C.conj(), 1, 2)))[:, -1]
        t_plain = np.linalg.eigvalsh(0.5 * (A + np.swapaxes(A.conj(), 1, 2)))[:, -1]
        t0 = np.where(okt & np.isfinite(t0), t0, t_plain)
        Tms = np.where(okt[:, None, None], Tm, np.eye(nw))
        slack = np.where((gtol[idx] > 1e-5) | (n_sdp[idx] > 0), SLACK0, SLACK0_WARM)
        Z0 = np.concatenate([X[idx], Y[idx], (np.maximum(t0, 0.0) + slack * np.maximum(
            np.abs(lam[idx]), 1e-3))[:, None]], axis=1)
        Z, nn, okz = _barrier_batch(bt, idx, lam[idx], Z0, gtol[idx], Tms)
        n_sdp[idx] += 1
        Xn, Yn = Z[:, :nd], Z[:, nd : nd + ng]
        lam_new, _, _ = _lambda_max(Ms[idx], basis, Xn, Yn)
        lam_new[~(basis.d_min_eig_stack(Xn) > 0)] = np.inf
        for j, i in enumerate(idx):
            o = out[i]
            o["n_newton"] += int(nn[j])
            accurate = gtol[i] <= max(stop_rtol, 1e-10) * (1 + 1e-12)
            if lam_new[j] < lam[i] * (1 - rtol) if lam[i] > 0 else lam_new[j] < lam[i]:
                improved = lam[i] - lam_new[j]
                X[i], Y[i], lam[i] = Xn[j], Yn[j], lam_new[j]
                o["history"].append(lam[i])
                rel = improved / max(abs(lam[i]), 1e-300)
                if rel <= stop_rtol and accurate:
                    o["status"], o["stop"] = "ok", ("converged" if stop_rtol <= 1e-8 else "small_gain")
                    active[i] = False
                    continue
                gtol[i] = float(np.clip(GTOL_FACTOR * rel, 1e-10, gap_tol0))
            elif not accurate:
                gtol[i] = max(min(stop_rtol, gtol[i] * 1e-2), 1e-10)
            else:
                o["status"] = "ok" if okz[j] else "solver_failed: barrier"
                o["stop"] = "no_progress"
                active[i] = False
    for i in range(k):
        out[i].update(x=X[i], y=Y[i], lam=float(lam[i]), n_sdp=int(n_sdp[i]))
    return out
