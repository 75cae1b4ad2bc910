"""The D-G LMI upper bound as a generalised eigenvalue problem, solved by Dinkelbach iteration.

Problem (the D-G LMI of Fan, Tits & Doyle (1991)), on a pre-scaled matrix ``M`` (``nz x nw``)::

    minimise  lambda_max( M^H D_c M + j (G M - M^H G^H),  D_r )   over D in the commutant, G.

This is quasiconvex, not an SDP. Dinkelbach's fixed point solves a sequence of SDPs::

    lambda_0 = lambda_max at the start scalings
    repeat:  minimise t  s.t.  M^H D_c M + j(G M - M^H G^H) - lambda_k D_r <= t I,
                               D blocks >= eps I,  tr D_r = nw,  |G| <= g_max
             lambda_{k+1} = lambda_max(A(D, G), D_r)      (float64, scipy/numpy)
    until lambda stops decreasing (relative 1e-10) or t >= 0.

The iteration is monotone: the previous scalings are feasible with ``t <= 0``. Each SDP is built
directly in Clarabel's conic form (real lifting ``X -> [[Re X, -Im X], [Im X, Re X]]`` of the
Hermitian LMI, upper-triangle column-major ``svec`` with sqrt(2) off-diagonals); the index
patterns are compiled once per structure (:func:`_pattern`, cached by structure) and only the
numeric columns are rebuilt for each ``lambda_k``. Solver failures are caught and reported in the
returned ``status``; the best scalings found so far are always returned.

The default solver of :func:`mulft.mu` is the structured barrier method of :mod:`mulft.bounds.lmi_ipm`
(:func:`dinkelbach_ipm`, re-exported here with :func:`lambda_max`); this module's Clarabel
iteration is its fallback and the ``solver="clarabel"`` path.
"""

from __future__ import annotations

import time
from functools import lru_cache

import numpy as np
import scipy.sparse as sp

from mulft.blocks import BlockStructure
from mulft.bounds.lmi_ipm import dinkelbach_ipm, lambda_max
from mulft.bounds.scalings import scaling_basis

__all__ = ["dinkelbach", "dinkelbach_ipm", "lambda_max"]

_SQRT2 = np.sqrt(2.0)


def _svec_index(n: int):
    r, c = np.tril_indices(n)
    i, j = c, r  # upper triangle, column-major
    w = np.where(i == j, 1.0, _SQRT2)
    return i, j, w


def _lift(X):
    """Real lifting of a stack of Hermitian matrices (..., n, n) -> (..., 2n, 2n)."""
    re, im = X.real, X.imag
    top = np.concatenate([re, -im], axis=-1)
    bot = np.concatenate([im, re], axis=-1)
    return np.concatenate([top, bot], axis=-2)


class _Pattern:
    """Per-structure constant parts of the Dinkelbach SDP (compiled once)."""

    def __init__(self, structure: BlockStructure, eps: float, g_max: float):
        basis = scaling_basis(structure)
        self.basis = basis
        nd, ng, nw = basis.n_d, basis.n_g, basis.nw
        self.m = nd + ng + 1  # variables: x, y, t
        self.main_idx = _svec_index(2 * nw)
        rows_b = []
        blocks_a = []
        cones = []
        import clarabel

        # zero cone: tr D_r = nw
        tr = np.einsum("pii->p", basis.Er).real
        a0 = np.zeros((1, self.m))
        a0[0, :nd] = tr
        blocks_a.append(a0)
        rows_b.append(np.array([float(nw)]))
        cones.append(clarabel.ZeroConeT(1))
        # nonneg: 1x1 scalar blocks and full blocks d >= eps ; G box
        nn_rows = []
        nn_b = []
        psd = []
        for i, sl in basis.d_blocks:
            b = structure.blocks[i]
            if (not b.is_scalar) or b.rows == 1:
                r = np.zeros(self.m)
                r[sl.start] = -1.0
                nn_rows.append(r)
                nn_b.append(-eps)
            else:
                psd.append((i, sl))
        for q in range(ng):
            for sgn in (1.0, -1.0):
                r = np.zeros(self.m)
                r[nd + q] = sgn
                nn_rows.append(r)
                nn_b.append(g_max)
        if nn_rows:
            blocks_a.append(np.array(nn_rows))
            rows_b.append(np.array(nn_b))
            cones.append(clarabel.NonnegativeConeT(len(nn_rows)))
        # PSD: repeated scalar blocks, lifted
        for i, sl in psd:
            rs = structure.row_slice(i)
            k = rs.stop - rs.start
            E = basis.Er[sl][:, rs, rs]  # (k*k, k, k)
            ii, jj, ww = _svec_index(2 * k)
            cols = _lift(E)[:, ii, jj] * ww  # (k*k, T)
            a = np.zeros((len(ii), self.m))
            a[:, sl] = -cols.T
            blocks_a.append(a)
            rows_b.append(-eps * (_lift(np.eye(k)[None])[0][ii, jj] * ww))
            cones.append(clarabel.PSDTriangleConeT(2 * k))
        self.const_a = sp.csc_matrix(np.vstack(blocks_a))
        self.const_b = np.concatenate(rows_b)
        ii, jj, ww = self.main_idx
        self.main_b = np.zeros(len(ii))
        self.t_col = -(_lift(np.eye(nw)[None])[0][ii, jj] * ww)
        cones.append(clarabel.PSDTriangleConeT(2 * nw))
        self.cones = cones
        q = np.zeros(self.m)
        q[-1] = 1.0
        self.q = q
        self.P = sp.csc_matrix((self.m, self.m))

    def main_columns(self, M, lam):
        """svec of the lifted LMI basis: tI - sum z_p C_p >= 0  ->  A columns = svec(C_p)."""
        b = self.basis
        Mh = M.conj().T
        CD = Mh[None] @ b.Ec @ M[None] - lam * b.Er  # (nd, nw, nw)
        if b.n_g:
            GM = b.EG @ M[None]
            CG = 1j * (GM - np.swapaxes(GM.conj(), 1, 2))
            C = np.concatenate([CD, CG], axis=0)
        else:
            C = CD
        ii, jj, ww = self.main_idx
        cols = _lift(C)[:, ii, jj] * ww  # (nd+ng, T)
        return np.concatenate([cols.T, self.t_col[:, None]], axis=1)


@lru_cache(maxsize=32)
def _pattern(structure: BlockStructure, eps: float, g_max: float) -> _Pattern:
    return _Pattern(structure, eps, g_max)


def _solve_sdp(pat: _Pattern, M, lam, settings):
    import clarabel

    main = sp.csc_matrix(pat.main_columns(M, lam))
    A = sp.vstack([pat.const_a, main], format="csc")
    bvec = np.concatenate([pat.const_b, pat.main_b])
    solver = clarabel.DefaultSolver(pat.P, pat.q, A, bvec, pat.cones, settings)
    sol = solver.solve()
    return sol


def dinkelbach(
    M,
    structure: BlockStructure,
    x0,
    y0,
    *,
    max_iter: int = 20,
    rtol: float = 1e-10,
    eps: float = 1e-7,
    g_max: float = 1e4,
    deadline: float | None = None,
):
    """Dinkelbach iteration on the D-G GEVP for a (pre-scaled, ``sigma_max ~ 1``) matrix ``M``.

    Parameters
    ----------
    M : ndarray (nz, nw)
    structure : BlockStructure
    x0, y0 : ndarray
        Start scalings (parameters of :class:`mulft.bounds.scalings.ScalingBasis`); D must be PD.
    max_iter : int
        Maximum number of SDPs.
    rtol : float
        Stop when lambda decreases by less than this (relative).
    eps, g_max : float
        ``D >= eps I`` (after ``tr D_r = nw``) and ``|G_ij| <= g_max`` inside the SDP.
    deadline : float or None
        ``time.perf_counter()`` value after which no new SDP is started.

    Returns
    -------
    dict with ``x``, ``y`` (best scalings), ``lam`` (their float64 lambda_max, not the solver's),
    ``n_sdp``, ``status`` ("ok", "solver_failed: <reason>", "max_time", "max_iter"), ``history``.
    """
    import clarabel

    basis = scaling_basis(structure)
    pat = _pattern(structure, float(eps), float(g_max))
    x = np.asarray(x0, float).copy()
    y = np.zeros(basis.n_g) if y0 is None else np.asarray(y0, float).copy()
    # normalise tr D_r = nw
    tr = float(np.einsum("pii->p", basis.Er).real @ x)
    x *= basis.nw / tr
    y *= basis.nw / tr
    lam = lambda_max(M, basis, x, y)
    hist = [lam]
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = 1e-10
    settings.tol_gap_rel = 1e-10
    settings.tol_feas = 1e-10
    settings.max_iter = 100
    status = "max_iter"
    n_sdp = 0
    for _ in range(max_iter):
        if deadline is not None and time.perf_counter() > deadline:
            status = "max_time"
            break
        try:
            sol = _solve_sdp(pat, M, lam, settings)
        except Exception as exc:  # clarabel raises on bad data; never surface it
            status = f"solver_failed: {type(exc).__name__}: {exc}"
            break
        n_sdp += 1
        st = str(sol.status)
        z = np.asarray(sol.x, float)
        if z.size != pat.m or not np.all(np.isfinite(z)):
            status = f"solver_failed: {st}"
            break
        xn, yn = z[: basis.n_d], z[basis.n_d : basis.n_d + basis.n_g]
        lam_new = lambda_max(M, basis, xn, yn) if basis.d_min_eig(xn) > 0 else np.inf
        if lam_new < lam * (1 - rtol):
            improved = lam - lam_new
            x, y, lam = xn, yn, lam_new
            hist.append(lam)
            if "Solved" not in st:
                status = f"solver_failed: {st}"
                break
            if improved <= 1e-9 * max(abs(lam), 1e-300) or z[-1] >= -1e-12:
                status = "ok"
                break
        else:
            status = "ok" if ("Solved" in st) else f"solver_failed: {st}"
            break
    return {"x": x, "y": y, "lam": lam, "n_sdp": n_sdp, "status": status, "history": hist}
