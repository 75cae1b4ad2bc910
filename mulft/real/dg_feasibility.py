"""D-G feasibility test ``mu(M) < 1`` at one frequency, with a numpy-checked certificate.

:class:`DGFeasibility` is the per-frequency engine of :mod:`mulft.real.skewed` (split out of it): the
level-1 D-G inequality ``M^H D M + j (G M - M^H G) - D < 0`` with full Hermitian ``D`` and ``G``
on repeated real blocks, solved by Clarabel (small problems) or by warm-started smoothed
``lambda_max`` descent (large repeated blocks), after trying the certificates already found.

Examples
--------
>>> import numpy as np
>>> from mulft import BlockStructure, RealScalar
>>> st = BlockStructure([RealScalar("a"), RealScalar("b")])
>>> ok, D, G, lam = DGFeasibility(st).solve(np.array([[0.5, 0.3], [0.0, 0.4]]))
>>> ok, lam < 0
(True, True)
"""

from __future__ import annotations

import numpy as np

from mulft.real.intervals import dg_phi, negative_definite_pencil

__all__ = ["DGFeasibility", "structured_balance"]


def structured_balance(m, st, n_iter=20, bound=1e4):
    """Positive diagonal ``s`` (free inside scalar blocks, one value per full block) with
    ``diag(s) M diag(s)^-1`` balanced (Osborne); mu and the D-G bound are invariant.

    Parameters
    ----------
    m : ndarray
        The square matrix ``M``.
    st : BlockStructure
        Its block structure.
    n_iter : int
        Osborne sweeps.
    bound : float
        ``s`` is clipped to ``[1/bound, bound]``.
    """
    n = m.shape[0]
    gid = np.zeros(n, int)  # group of each index: one per scalar-block index, one per full block
    k = 0
    for i, b in enumerate(st.blocks):
        idx = np.arange(n)[st.row_slice(i)]
        if b.is_scalar:
            gid[idx] = k + np.arange(idx.size)
            k += idx.size
        else:
            gid[idx] = k
            k += 1
    s = np.ones(n)
    a = np.abs(m) ** 2
    np.fill_diagonal(a, 0.0)
    for _ in range(n_iter):
        # all groups at once (Jacobi form of Osborne's iteration, damped by the fourth root)
        s2 = s**2
        rs = np.bincount(gid, s2 * (a @ (1.0 / s2)), minlength=k)
        cs = np.bincount(gid, (s2 @ a) / s2, minlength=k)
        ok = (rs > 0) & (cs > 0)
        f = np.ones(k)
        f[ok] = (cs[ok] / rs[ok]) ** 0.25
        s = s * f[gid]
        s /= np.exp(np.mean(np.log(s)))
        s = np.clip(s, 1.0 / bound, bound)  # zero rows/columns would drive s to 0 or inf
    return s


def _svec(x):
    """Upper triangle, column-major, off-diagonals times sqrt(2) (Clarabel's PSD triangle)."""
    iu = np.triu_indices(x.shape[0])
    order = np.lexsort((iu[0], iu[1]))
    i, j = iu[0][order], iu[1][order]
    return x[i, j] * np.where(i == j, 1.0, np.sqrt(2.0))


def _embed(h):
    """Real symmetric embedding ``[[X, -Y], [Y, X]]`` of a Hermitian ``h = X + jY``."""
    return np.block([[h.real, -h.imag], [h.imag, h.real]])


def _herm_basis(k):
    """Real basis of k x k Hermitian matrices."""
    out = []
    for i in range(k):
        e = np.zeros((k, k), complex)
        e[i, i] = 1
        out.append(e)
    for i in range(k):
        for j in range(i + 1, k):
            e = np.zeros((k, k), complex)
            e[i, j] = e[j, i] = 1 / np.sqrt(2)
            out.append(e)
            e = np.zeros((k, k), complex)
            e[i, j], e[j, i] = 1j / np.sqrt(2), -1j / np.sqrt(2)
            out.append(e)
    return out


class DGFeasibility:
    """D-G feasibility test ``mu(M) < 1`` at one frequency, with a numpy-checked certificate.

    Finds full Hermitian ``D > 0`` (and ``G`` on real blocks) on repeated scalar blocks, scalar
    ``D`` on full blocks (square structures only), with
    ``Phi = M^H D M + j (G M - M^H G) - D < 0``. Two back ends:

    * ``"clarabel"``: the SDP ``min t`` s.t. ``Phi <= t I``, ``D >= eps I``, ``trace D = n``,
      ``t >= -1`` in Clarabel's conic form (exact optimum; its dense KKT system grows with the
      square of the number of scaling parameters, so it is slow for large repeated blocks);
    * ``"barrier"``: a dense log-barrier method on the explicit basis with early exit at the first
      feasible point (:func:`mulft.real.dg_barrier.dg_barrier_feasible`; the default with
      ``restrict``, where the basis is small);
    * ``"descent"``: smoothed ``lambda_max`` descent over the same scalings
      (:func:`mulft.bounds.descent.dg_descent`), warm-started from the last certificate found (the
      previous bisection step or the neighbouring frequency), much cheaper at those sizes.

    ``"auto"`` (default) takes Clarabel below ``max_clarabel`` scaling parameters and descent
    above. Before either, the certificates found so far (at most ``n_reuse``, newest first) are
    tried on the new matrix: a neighbouring frequency or a slightly changed interval often
    certifies as it is, at the cost of one Cholesky and one eigenvalue decomposition. Whatever
    produced it, a certificate counts only when the numpy check
    ``lambda_max(Phi, D) < -margin`` (default 1e-6) passes on the unbalanced matrix.

    Parameters
    ----------
    structure : BlockStructure
        The block structure.
    eps : float
        Lower bound ``D >= eps I`` of the SDP.
    solver : {'auto', 'clarabel', 'descent', 'barrier'}
        Back end (``auto``: descent first, Clarabel while the structure is small, the barrier
        with ``restrict``).
    max_clarabel : int
        Largest number of scaling parameters given to Clarabel.
    n_reuse : int
        Recent certificates tried before a new solve.
    margin : float
        A certificate is accepted only with ``lambda_max(Phi) < -margin``.
    restrict : dict, optional
        ``{block name: "scalar" | "diagonal"}`` confines ``D`` and ``G`` of chosen repeated real
        blocks to multiples of the identity or to diagonal matrices: still commuting with the
        block, so still a valid (more conservative) bound, with far fewer parameters (a 32x
        repeated block has 2048 full-scaling parameters, 64 diagonal ones).
    """

    def __init__(self, structure, *, eps=1e-5, solver="auto", max_clarabel=300, n_reuse=6, margin=1e-6,
                 restrict=None):
        restrict = dict(restrict or {})
        for name, kind in restrict.items():
            if name not in structure.names:
                raise KeyError(f"restrict: unknown block {name!r}; blocks: {structure.names}")
            if kind not in ("scalar", "diagonal"):
                raise ValueError(f"restrict[{name!r}] must be 'scalar' or 'diagonal', got {kind!r}")
            if not structure[structure.index(name)].is_scalar:
                raise ValueError(f"restrict: block {name!r} is a full block (its D is already scalar)")
        if restrict and solver == "descent":
            raise ValueError("restricted scalings need the 'barrier' or 'clarabel' back end")
        if not structure.is_square:
            raise ValueError("DGFeasibility needs a square structure (nw == nz)")
        if solver not in ("auto", "clarabel", "descent", "barrier"):
            raise ValueError(f"solver must be 'auto', 'clarabel', 'descent' or 'barrier', got {solver!r}")
        self.structure = st = structure
        n = self.n = st.shape[0]
        dbas, gbas = [], []
        for i, b in enumerate(st.blocks):
            sl = st.row_slice(i)
            k = sl.stop - sl.start
            kind = restrict.get(b.name)
            if kind == "scalar" or not b.is_scalar:
                loc = [np.eye(k, dtype=complex)]
            elif kind == "diagonal":
                loc = [np.diag(np.eye(k)[j]).astype(complex) for j in range(k)]
            else:
                loc = _herm_basis(k)
            for e in loc:
                full = np.zeros((n, n), complex)
                full[sl, sl] = e
                dbas.append(full)
                if b.is_real:
                    gbas.append(full)
        self.n_params = len(dbas) + len(gbas)
        self.restrict = restrict
        if solver == "auto":
            solver = "barrier" if restrict else "clarabel" if self.n_params <= max_clarabel else "descent"
        self.solver = solver
        self.eps = eps
        self.n_reuse = int(n_reuse)
        self.margin = float(margin)
        self._recent = []  # unbalanced (D, G) certificates found, newest last
        self._barrier = None  # compiled barrier basis (built on first use)
        self._warm = None  # descent parameters (balanced coordinates) of the last solve
        self.n_solves = 0  # full solves (Clarabel or descent)
        self.n_reused = 0  # matrices certified by a stored certificate
        if solver in ("clarabel", "barrier"):
            self.dbas = np.array(dbas)
            self.gbas = np.array(gbas) if gbas else np.zeros((0, n, n))
            # constant parts of the cone data (D >= eps I, trace, t >= -1)
            self._d_rows = np.array([-_svec(_embed(e)) for e in dbas]).T  # (len svec 2n, nd)
            self._b_d = -eps * _svec(np.eye(2 * n))
            self._tr = np.array([np.trace(e).real for e in dbas])

    def check(self, m, d, g):
        """``(ok, lam)``: numpy check of a certificate ``(D, G)`` on ``m`` at level 1, strict by
        ``margin``: a certificate that is negative only at round-off level (e.g. a stored one at
        its own Hamiltonian interval end) would let an interval cover step over a crossing."""
        ok, lam = negative_definite_pencil(dg_phi(m, (d, d), g, 1.0), d)
        return bool(ok and lam < -self.margin), lam

    def solve(self, m):
        """``(ok, D, G, lam)`` for the matrix ``m`` (unbalanced): ``ok`` when the numpy check
        gives ``lam = lambda_max(Phi, D) < 0``, i.e. ``mu(m) < 1`` certified by ``(D, G)``."""
        m = np.asarray(m, complex)
        if m.shape != (self.n, self.n) or not np.all(np.isfinite(m)):
            raise ValueError(f"m must be a finite {self.n} x {self.n} matrix, got shape {m.shape}")
        for k in range(len(self._recent) - 1, -1, -1):
            d, g = self._recent[k]
            ok, lam = self.check(m, d, g)
            if ok:
                self.n_reused += 1
                return True, d, g, lam
        self.n_solves += 1
        s = structured_balance(m, self.structure)
        mb = (s[:, None] * m) / s[None, :]
        try:
            solve = {"clarabel": self._solve_clarabel, "barrier": self._solve_barrier,
                     "descent": self._solve_descent}[self.solver]
            got = solve(mb)
        except Exception:  # noqa: BLE001 - a failed solve is "not certified", never an error
            got = None
        if got is None:
            return False, None, None, np.inf
        db, gb = got
        d = s[:, None] * db * s[None, :]
        g = s[:, None] * gb * s[None, :]
        ok, lam = self.check(m, d, g)
        if ok:
            self._recent = (self._recent + [(d, g)])[-self.n_reuse:] if self.n_reuse > 0 else []
        return ok, d, g, lam

    def _solve_barrier(self, mb):
        from mulft.real.dg_barrier import BarrierBasis, dg_barrier_feasible

        if self._barrier is None:
            self._barrier = BarrierBasis(self.dbas, self.gbas)
        return dg_barrier_feasible(mb, basis=self._barrier)

    def _solve_descent(self, mb):
        from mulft.bounds.descent import dg_descent
        from mulft.bounds.scalings import scaling_basis

        basis = scaling_basis(self.structure)
        sig = float(np.linalg.norm(mb, 2))
        if not sig > 0:
            return np.eye(self.n, dtype=complex), np.zeros((self.n, self.n), complex)
        x0, y0 = self._warm if self._warm is not None else (None, None)
        out = dg_descent(mb / sig, self.structure, x0, y0)
        if not np.isfinite(out["lam"]):
            return None
        self._warm = (out["x"], out["y"])
        # lambda(M) = sig^2 lambda(M / sig) with G = sig G'
        return basis.D_r(out["x"]), sig * basis.G(out["y"])

    def _solve_clarabel(self, mb):
        import clarabel
        import scipy.sparse as sp

        n = self.n
        nd, ng = len(self.dbas), len(self.gbas)
        mh = mb.conj().T
        # Phi(basis) for D: M^H E M - E; for G: j (E M - M^H E)
        phd = mh[None] @ self.dbas @ mb[None] - self.dbas
        eg = self.gbas @ mb[None] if ng else np.zeros((0, n, n))
        phg = 1j * (eg - np.conj(np.transpose(eg, (0, 2, 1)))) if ng else eg
        cols = [_svec(_embed(x)) for x in phd] + [_svec(_embed(x)) for x in phg]
        cols.append(-_svec(np.eye(2 * n)))
        a1 = np.array(cols).T  # s1 = -A1 x = svec(t I - Phi)
        nv = nd + ng + 1
        a2 = np.hstack([self._d_rows, np.zeros((self._d_rows.shape[0], ng + 1))])
        a3 = np.concatenate([self._tr, np.zeros(ng + 1)])[None]
        a4 = np.zeros((1, nv))
        a4[0, -1] = -1.0
        A = sp.csc_matrix(np.vstack([a3, a4, a1, a2]))
        b = np.concatenate([[float(n)], [1.0], np.zeros(a1.shape[0]), self._b_d])
        q = np.zeros(nv)
        q[-1] = 1.0
        cones = [clarabel.ZeroConeT(1), clarabel.NonnegativeConeT(1),
                 clarabel.PSDTriangleConeT(2 * n), clarabel.PSDTriangleConeT(2 * n)]
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.tol_gap_abs = settings.tol_gap_rel = 1e-6
        settings.tol_feas = 1e-7
        settings.max_iter = 60
        sol = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), q, A, b, cones, settings).solve()
        x = np.asarray(sol.x)
        if x.size != nv or not np.all(np.isfinite(x)):
            return None
        db = np.tensordot(x[:nd], self.dbas, axes=1)
        gb = np.tensordot(x[nd:nd + ng], self.gbas, axes=1) if ng else np.zeros((n, n), complex)
        return db, gb
