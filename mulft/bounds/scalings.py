"""Scaling sets of the mixed-mu upper bound: the commutant D and the real-block G.

For a structure with Delta of shape ``(nw, nz)`` the matrix seen by Delta, ``M``, is ``nz x nw``.
The scalings are

* ``D_r`` (``nw x nw``, Delta's row space) and ``D_c`` (``nz x nz``, Delta's column space) with
  ``D_r Delta = Delta D_c`` for every admissible Delta: a full Hermitian positive definite
  ``k x k`` block on every repeated scalar block (real or complex, ``D_r`` and ``D_c`` share it),
  ``d_i I_rows`` / ``d_i I_cols`` on a full block (one positive number on both sides);
* ``G`` (``nw x nz``, Delta's shape): a full Hermitian ``k x k`` block on every repeated *real*
  scalar block, zero elsewhere.

The upper-bound inequality is (Fan, Tits & Doyle (1991); Young, Newlin & Doyle (1995))::

    M^H D_c M + j (G M - M^H G^H) - beta^2 D_r <= 0     =>     mu(M) <= beta.

For square structures ``D_r == D_c`` and ``G`` is square Hermitian, which is the form
``M^H D M + j (G M - M^H G) - beta^2 D <= 0``.

:class:`ScalingBasis` maps a real parameter vector ``x`` (D) and ``y`` (G) to these matrices. The
basis of a Hermitian ``k x k`` block is ``e_i e_i^T`` (k entries), ``e_i e_j^T + e_j e_i^T`` and
``j (e_i e_j^T - e_j e_i^T)`` for ``i < j``: ``k^2`` real numbers per block.

:func:`osborne` is the block Osborne balancing (Frobenius norms of the blocks of M) that gives the
"fast" D of AB13MD and MATLAB ``mussv``.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from mulft.blocks import BlockStructure

__all__ = ["ScalingBasis", "scaling_basis", "osborne", "osborne_stack", "blas_threads"]


_DENSE_MAX = 40000  # basis arrays up to this many entries are also kept dense


def _herm_basis(k: int) -> np.ndarray:
    """Basis of k x k Hermitian matrices, shape (k*k, k, k), orthogonal in the Frobenius product."""
    out = np.zeros((k * k, k, k), dtype=complex)
    p = 0
    for i in range(k):
        out[p, i, i] = 1.0
        p += 1
    for i in range(k):
        for j in range(i + 1, k):
            out[p, i, j] = out[p, j, i] = 1.0
            p += 1
            out[p, i, j] = 1j
            out[p, j, i] = -1j
            p += 1
    return out


class ScalingBasis:
    """Linear parametrisation of the D and G scalings of one block structure.

    Parameters
    ----------
    structure : BlockStructure

    Attributes
    ----------
    n_d, n_g : int
        Number of real parameters of D and of G.
    Er : ndarray, shape (n_d, nw, nw)
        Basis matrices of ``D_r`` (one per D parameter).
    Ec : ndarray, shape (n_d, nz, nz)
        Basis matrices of ``D_c``.
    EG : ndarray, shape (n_g, nw, nz)
        Basis matrices of ``G``.
    d_blocks : list of (block index, parameter slice)
        Which D parameters belong to which block.
    x_identity : ndarray
        Parameters of ``D_r = I, D_c = I``.

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, RealScalar, ComplexFull
    >>> b = ScalingBasis(BlockStructure([RealScalar("a", 2), ComplexFull("f", 1, 2)]))
    >>> b.n_d, b.n_g
    (5, 4)
    """

    def __init__(self, structure: BlockStructure):
        if not isinstance(structure, BlockStructure):
            raise TypeError(f"structure must be a BlockStructure, got {type(structure).__name__}")
        self.structure = structure
        nw, nz = structure.shape
        self.nw, self.nz = nw, nz
        er, ec, eg = [], [], []
        self.d_blocks: list[tuple[int, slice]] = []
        self.g_blocks: list[tuple[int, slice]] = []
        for i, b in enumerate(structure.blocks):
            rs, cs = structure.row_slice(i), structure.col_slice(i)
            start = len(er)
            if b.is_scalar:
                hb = _herm_basis(b.rows)
                for h in hb:
                    r = np.zeros((nw, nw), dtype=complex)
                    c = np.zeros((nz, nz), dtype=complex)
                    r[rs, rs] = h
                    c[cs, cs] = h
                    er.append(r)
                    ec.append(c)
                if b.is_real:
                    gstart = len(eg)
                    for h in hb:
                        g = np.zeros((nw, nz), dtype=complex)
                        g[rs, cs] = h
                        eg.append(g)
                    self.g_blocks.append((i, slice(gstart, len(eg))))
            else:
                r = np.zeros((nw, nw), dtype=complex)
                c = np.zeros((nz, nz), dtype=complex)
                r[rs, rs] = np.eye(b.rows)
                c[cs, cs] = np.eye(b.cols)
                er.append(r)
                ec.append(c)
            self.d_blocks.append((i, slice(start, len(er))))
        self.Er = np.array(er).reshape(-1, nw, nw)
        self.Ec = np.array(ec).reshape(-1, nz, nz)
        self.EG = np.array(eg, dtype=complex).reshape(-1, nw, nz)
        self.n_d = self.Er.shape[0]
        self.n_g = self.EG.shape[0]
        # real/imaginary parts as sparse 2-D arrays (each basis matrix has at most two non-zeros):
        # assembly and the adjoint (gradients) are then sparse products, O(n_params)
        def flat(E):
            import scipy.sparse as sp

            E2 = E.reshape(E.shape[0], E.shape[1] * E.shape[2])
            return sp.csr_matrix(E2.real), sp.csr_matrix(E2.imag)

        self._er2, self._ec2, self._eg2 = flat(self.Er), flat(self.Ec), flat(self.EG)
        self._er2t, self._ec2t, self._eg2t = (
            tuple(a.T.tocsr() for a in e) for e in (self._er2, self._ec2, self._eg2))
        # small bases: dense flattened copies (a dense GEMV costs less than scipy.sparse's call)
        self._dense = {}
        for key, E in (("r", self.Er), ("c", self.Ec), ("g", self.EG)):
            if E.size <= _DENSE_MAX:
                self._dense[key] = np.ascontiguousarray(E.reshape(E.shape[0], E.shape[1] * E.shape[2]))
        self._er_norm2 = np.einsum("pij,pij->p", self.Er.conj(), self.Er).real
        self._ec_norm2 = np.einsum("pij,pij->p", self.Ec.conj(), self.Ec).real
        self._eg_norm2 = np.einsum("pij,pij->p", self.EG.conj(), self.EG).real
        self.x_identity = self.project_d(np.eye(nw), np.eye(nz))
        # d_min_eig: first row of each 1x1 scalar or full block, and the larger scalar blocks
        self._one_by_one = np.array([structure.row_offsets[i] for i, b in enumerate(structure.blocks)
                                     if not (b.is_scalar and b.rows > 1)], int)
        self._multi = [i for i, b in enumerate(structure.blocks) if b.is_scalar and b.rows > 1]
        # diagonal-only parameters (one per scalar-block diagonal entry / full block)
        self.is_diag_param = np.array(
            [abs(self.Er[p].imag).max() == 0 and np.count_nonzero(self.Er[p]) == np.trace(self.Er[p]).real
             for p in range(self.n_d)]
        )

    # --- assembly ----------------------------------------------------------------------
    @staticmethod
    def _comb(v, parts, shape):
        v = np.asarray(v, float)
        re_t, im_t = parts
        return (re_t @ v + 1j * (im_t @ v)).reshape(shape)

    def _assemble(self, key, v, parts, shape):
        E = self._dense.get(key)
        if E is not None:
            return (np.asarray(v, float) @ E).reshape(shape)
        return self._comb(v, parts, shape)

    def D_r(self, x) -> np.ndarray:
        return self._assemble("r", x, self._er2t, (self.nw, self.nw))

    def D_c(self, x) -> np.ndarray:
        return self._assemble("c", x, self._ec2t, (self.nz, self.nz))

    def G(self, y) -> np.ndarray:
        if self.n_g == 0:
            return np.zeros((self.nw, self.nz), dtype=complex)
        return self._assemble("g", y, self._eg2t, (self.nw, self.nz))

    # --- projection onto the structure ----------------------------------------------------
    def project_d(self, D_r, D_c=None) -> np.ndarray:
        """Parameters of the structured (commutant) part of ``D_r`` / ``D_c`` (least squares)."""
        D_r = np.asarray(D_r)
        D_c = D_r if D_c is None else np.asarray(D_c)
        if D_r.shape != (self.nw, self.nw) or D_c.shape != (self.nz, self.nz):
            raise ValueError(
                f"D_r must be {self.nw}x{self.nw} and D_c {self.nz}x{self.nz}, "
                f"got {D_r.shape} and {D_c.shape}"
            )
        num = np.einsum("pij,ij->p", self.Er.conj(), D_r).real + np.einsum(
            "pij,ij->p", self.Ec.conj(), D_c
        ).real
        return num / (self._er_norm2 + self._ec_norm2)

    def project_g(self, G) -> np.ndarray:
        G = np.asarray(G)
        if G.shape != (self.nw, self.nz):
            raise ValueError(f"G must be {self.nw}x{self.nz}, got {G.shape}")
        if self.n_g == 0:
            return np.zeros(0)
        return np.einsum("pij,ij->p", self.EG.conj(), G).real / self._eg_norm2

    def d_min_eig(self, x) -> float:
        """Smallest eigenvalue over the diagonal blocks of D (positive definiteness check)."""
        s = self.structure
        D = self.D_r(x)
        out = np.inf
        if self._one_by_one.size:  # 1x1 and full blocks: the diagonal entry (D_r = d I there)
            out = float(D.real[self._one_by_one, self._one_by_one].min())
        for i in self._multi:
            rs = s.row_slice(i)
            out = min(out, float(np.linalg.eigvalsh(D[rs, rs])[0]))
        return out

    def stack_d(self, X):
        """Stacked ``(D_r, D_c)`` of parameter rows ``X`` (k, n_d)."""
        X = np.asarray(X, float)
        return np.einsum("kp,pij->kij", X, self.Er), np.einsum("kp,pij->kij", X, self.Ec)

    def stack_g(self, Y):
        """Stacked ``G`` of parameter rows ``Y`` (k, n_g)."""
        Y = np.asarray(Y, float)
        if self.n_g == 0:
            return np.zeros((Y.shape[0], self.nw, self.nz), complex)
        return np.einsum("kp,pij->kij", Y, self.EG)

    def d_min_eig_stack(self, X) -> np.ndarray:
        """:meth:`d_min_eig` of each parameter row of ``X`` (k, n_d)."""
        D = self.stack_d(X)[0]
        out = np.full(D.shape[0], np.inf)
        if self._one_by_one.size:
            out = D.real[:, self._one_by_one, self._one_by_one].min(axis=1)
        for i in self._multi:
            rs = self.structure.row_slice(i)
            out = np.minimum(out, np.linalg.eigvalsh(D[:, rs, rs])[:, 0])
        return out

    # --- helpers for congruence by block-diagonal commuting factors ---------------------
    def block_sqrt(self, x, inverse: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """``(S_r, S_c)`` with ``S_r = D_r^{1/2}`` (or ``D_r^{-1/2}``), blockwise."""
        s = self.structure
        Dr, Dc = self.D_r(x), self.D_c(x)
        Sr = np.zeros_like(Dr)
        Sc = np.zeros_like(Dc)
        p = -0.5 if inverse else 0.5
        for i, b in enumerate(s.blocks):
            rs, cs = s.row_slice(i), s.col_slice(i)
            if b.is_scalar:
                w, V = np.linalg.eigh(Dr[rs, rs])
                w = np.maximum(w, 1e-300)
                R = (V * w**p) @ V.conj().T
                Sr[rs, rs] = R
                Sc[cs, cs] = R
            else:
                d = Dr[rs, rs][0, 0].real
                Sr[rs, rs] = np.eye(b.rows) * d**p
                Sc[cs, cs] = np.eye(b.cols) * d**p
        return Sr, Sc


def blas_threads(n: int | None = 1):
    """Context manager limiting BLAS threads to ``n`` while the mu stages run.

    The stages are many small dense factorisations; on a busy multi-core machine multi-threaded
    OpenBLAS makes them several times slower (scipy's L-BFGS-B and triangular solves stall).
    Uses ``threadpoolctl`` when installed (the
    previous limits are restored on exit); a no-op when it is absent or ``n`` is None.

    Parameters
    ----------
    n : int or None
        Number of BLAS threads (None: no limit).

    Examples
    --------
    >>> with blas_threads(1):
    ...     pass
    """
    import contextlib

    if n is None:
        return contextlib.nullcontext()
    global _CONTROLLER
    if _CONTROLLER is None:
        try:
            from threadpoolctl import ThreadpoolController
        except ImportError:
            _CONTROLLER = False
        else:
            # scanning the loaded libraries costs milliseconds: do it once (numpy's and scipy's
            # BLAS are loaded by the time mu runs)
            _CONTROLLER = ThreadpoolController()
    if _CONTROLLER is False:
        return contextlib.nullcontext()
    return _CONTROLLER.limit(limits=int(n), user_api="blas")


_CONTROLLER = None  # threadpoolctl.ThreadpoolController, False when threadpoolctl is absent


def osborne_stack(Ms, structure: BlockStructure, *, maxiter: int = 50, rtol: float = 1e-4) -> np.ndarray:
    """:func:`osborne` for a stack of matrices (k, nz, nw): rows of ``d``, one per matrix.

    The sweeps run for all matrices together; a matrix stops changing once its own sweep changed
    less than ``rtol`` (as in :func:`osborne`), so its ``d`` does not depend on the others.

    Parameters
    ----------
    Ms : ndarray (k, nz, nw)
        The matrices.
    structure : BlockStructure
        The block structure.
    maxiter, rtol
        As in :func:`osborne`.
    """
    s = structure
    nb = len(s)
    P = np.abs(np.asarray(Ms)) ** 2
    B = np.add.reduceat(np.add.reduceat(P, s.col_offsets[:-1], axis=1), s.row_offsets[:-1], axis=2)
    B = B + 1e-12 * np.maximum(B.max(axis=(1, 2)), 1e-300)[:, None, None]
    B[:, np.arange(nb), np.arange(nb)] = 0.0
    k = B.shape[0]
    logd = np.zeros((k, nb))
    live = np.ones(k, bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(maxiter):
            change = np.zeros(k)
            for j in range(nb):
                d = np.exp(logd)
                R = np.einsum("kj,kj->k", B[:, j, :], 1.0 / d)
                C = np.einsum("ki,ki->k", B[:, :, j], d)
                upd = live & (R > 0) & (C > 0)
                new = 0.5 * (np.log(np.where(upd, C, 1.0)) - np.log(np.where(upd, R, 1.0)))
                change = np.where(upd, np.maximum(change, np.abs(new - logd[:, j])), change)
                logd[:, j] = np.where(upd, new, logd[:, j])
            live &= ~(change < rtol)
            if not live.any():
                break
    logd -= logd.mean(axis=1, keepdims=True)
    return np.exp(logd)


@lru_cache(maxsize=64)
def scaling_basis(structure: BlockStructure) -> ScalingBasis:
    """Cached :class:`ScalingBasis` for a structure (structures are hashable)."""
    return ScalingBasis(structure)


def osborne(M, structure: BlockStructure, *, maxiter: int = 50, rtol: float = 1e-4) -> np.ndarray:
    """Block Osborne balancing: positive ``d`` per block minimising ``||D_c^(1/2) M D_r^(-1/2)||_F``.

    Returns one positive number per block (``D = diag(d_i I)``), normalised to geometric mean 1.
    Block norms get a tiny relative floor so the balancing stays bounded for reducible M.

    Parameters
    ----------
    M : ndarray
        The matrix.
    structure : BlockStructure
        The block structure.
    maxiter : int
        Maximum number of sweeps.
    rtol : float
        Relative change at which the sweeps stop.

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, ComplexScalar
    >>> s = BlockStructure([ComplexScalar("a"), ComplexScalar("b")])
    >>> d = osborne(np.array([[1.0, 100.0], [1.0, 1.0]]), s)
    >>> round(float(d[0] / d[1]), 6)   # sqrt(d_a/d_b) * 100 = sqrt(d_b/d_a) * 1
    0.01
    """
    s = structure
    nb = len(s)
    P = np.abs(M) ** 2
    B = np.add.reduceat(np.add.reduceat(P, s.col_offsets[:-1], axis=0), s.row_offsets[:-1], axis=1)
    floor = 1e-12 * max(B.max(), 1e-300)
    B = B + floor
    np.fill_diagonal(B, 0.0)
    BT = np.ascontiguousarray(B.T)
    logd = np.zeros(nb)
    d = np.ones(nb)
    dinv = np.ones(nb)
    # d_i multiplies block row i (z-space) and divides block column i (w-space); sqrt(d) scaling
    for _ in range(maxiter):
        change = 0.0
        for k in range(nb):
            R = float(B[k] @ dinv)  # row k: sum_j B_kj / d_j   (times d_k)
            C = float(BT[k] @ d)  # column k: sum_i d_i B_ik   (divided by d_k)
            if R <= 0 or C <= 0:
                continue
            new = 0.5 * (math.log(C) - math.log(R))
            change = max(change, abs(new - logd[k]))
            logd[k] = new
            d[k] = math.exp(new)
            dinv[k] = 1.0 / d[k]
        if change < rtol:
            break
    logd -= logd.mean()
    return np.exp(logd)
