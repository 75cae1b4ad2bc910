"""Mixed-mu lower bounds: verified destabilising perturbations.

Any structured ``delta`` with ``det(I - M delta) = 0`` proves ``mu(M) >= 1/||delta||``. Sources:

* closed forms for single blocks (top singular pair, largest / largest real eigenvalue);
* the Young-Doyle mixed power iteration (Young & Doyle, IEEE TAC 42(1), 1997; complex case Packard,
  Fan & Doyle 1988) with restarts and warm starts (:func:`power_iteration`);
* for real blocks, a coordinate search over the real parameters that maximises the real spectral
  radius ``rho_R(M Q)`` on the unit box (:func:`real_coordinate_search`).

Every candidate is turned into ``delta = Q / lambda`` for a (real, when real blocks are present)
eigenvalue ``lambda`` of ``M Q`` and checked by :func:`mulft.bounds.certificates.verify_lower`; only
verified perturbations are returned, with the value ``1/||delta||`` recomputed from ``delta``.
"""

from __future__ import annotations

import numpy as np

from mulft.blocks import BlockStructure
from mulft.bounds.certificates import verify_lower

__all__ = ["power_iteration", "best_from_q", "exact_lower", "real_coordinate_search"]

_TINY = 1e-300


def _blocks(structure):
    return [
        (b.kind, structure.row_slice(i), structure.col_slice(i)) for i, b in enumerate(structure.blocks)
    ]


class _Index:
    """Vectorised per-block reductions of the power iteration (blocks are contiguous segments)."""

    def __init__(self, structure: BlockStructure):
        kinds = [b.kind for b in structure.blocks]
        self.real = np.array([k == "real" for k in kinds])
        self.full = np.array([k == "full" for k in kinds])
        rs = [structure.row_slice(i) for i in range(len(kinds))]
        cs = [structure.col_slice(i) for i in range(len(kinds))]
        self.r_start = np.array([r.start for r in rs])
        self.c_start = np.array([c.start for c in cs])
        self.r_blk = np.concatenate([np.full(r.stop - r.start, i) for i, r in enumerate(rs)])
        self.c_blk = np.concatenate([np.full(c.stop - c.start, i) for i, c in enumerate(cs)])
        # scalar blocks: aligned element pairs (row index, column index) and their block
        sc = [i for i, k in enumerate(kinds) if k != "full"]

        def cat(parts):
            return np.concatenate(parts) if parts else np.zeros(0, int)

        self.s_r = cat([np.arange(rs[i].start, rs[i].stop) for i in sc])
        self.s_c = cat([np.arange(cs[i].start, cs[i].stop) for i in sc])
        self.s_blk = cat([np.full(rs[i].stop - rs[i].start, i) for i in sc])
        self.nb = len(kinds)
        self.nw, self.nz = structure.shape

    def sq_r(self, x):
        return np.bincount(self.r_blk, weights=np.abs(x) ** 2, minlength=self.nb)

    def sq_c(self, x):
        return np.bincount(self.c_blk, weights=np.abs(x) ** 2, minlength=self.nb)

    def inner(self, x, y):
        """``x_i^H y_i`` per scalar block (``x`` in the row space, ``y`` in the column space)."""
        p = np.conj(x[self.s_r]) * y[self.s_c]
        return (np.bincount(self.s_blk, weights=p.real, minlength=self.nb)
                + 1j * np.bincount(self.s_blk, weights=p.imag, minlength=self.nb))

    def scatter_z(self, coef, w, a):
        """Column-space vector: ``coef_i w_i`` on scalar blocks, ``coef_i a_i`` on full blocks."""
        z = coef[self.c_blk] * a
        z[self.s_c] = coef[self.s_blk] * w[self.s_r]
        return z

    def scatter_b(self, coef, a, w):
        """Row-space vector: ``coef_i a_i`` on scalar blocks, ``coef_i w_i`` on full blocks."""
        b = coef[self.r_blk] * w
        b[self.s_r] = coef[self.s_blk] * a[self.s_c]
        return b


def _q_update(q, ratio, step):
    """Young-Doyle real-gain update ``sat(sign(q) ||b_i|| / ||a_i|| + kappa Re(w_i^H a_i))``."""
    sg = np.where(q >= 0, 1.0, -1.0)
    x = sg * ratio + step
    return x / np.maximum(np.abs(x), 1.0)


def best_from_q(M, structure: BlockStructure, Q, all_complex=None):
    """Best verified ``(lower, delta)`` from a structured direction ``Q`` (or ``(0, None)``).

    Parameters
    ----------
    M : ndarray
        The matrix.
    structure : BlockStructure
        The block structure.
    Q : ndarray
        A structured direction.
    all_complex : bool, optional
        Whether every block is complex (computed when None).
    """
    if all_complex is None:
        all_complex = not any(b.is_real for b in structure.blocks)
    qn = float(np.max(structure.block_norms(Q)))
    if not np.isfinite(qn) or qn == 0:
        return 0.0, None
    lam = np.linalg.eigvals(M @ Q)
    order = np.argsort(-np.abs(lam))
    for k in order:
        lk = lam[k]
        if abs(lk) <= 100 * np.finfo(float).eps * max(np.abs(lam).max(), _TINY) or abs(lk) == 0:
            break
        if not all_complex:
            if abs(lk.imag) > 1e-8 * abs(lk):
                continue
            lk = lk.real
        delta = Q / lk
        if verify_lower(M, structure, delta):
            return 1.0 / float(np.max(structure.block_norms(delta))), delta
    return 0.0, None


def exact_lower(M, structure: BlockStructure):
    """Verified worst perturbation for single-block structures (or None).

    Parameters
    ----------
    M : ndarray
        The matrix.
    structure : BlockStructure
        A structure with one block.
    """
    if len(structure) != 1:
        return None
    b = structure.blocks[0]
    if b.kind == "full":
        U, S, Vh = np.linalg.svd(M)
        if S[0] == 0:
            return 0.0, None
        delta = np.outer(Vh[0].conj(), U[:, 0].conj()) / S[0]
        return (1.0 / np.linalg.norm(delta, 2), delta) if verify_lower(M, structure, delta) else (0.0, None)
    return best_from_q(M, structure, np.eye(b.rows, dtype=complex), all_complex=b.kind == "complex")


def _sat(x):
    return x / max(abs(x), 1.0)


def power_iteration(
    M,
    structure: BlockStructure,
    *,
    b0=None,
    w0=None,
    maxiter: int = 200,
    tol: float = 1e-10,
    rng=None,
):
    """Young-Doyle mixed power iteration.

    Parameters
    ----------
    M : ndarray
        The matrix.
    structure : BlockStructure
        The block structure.
    b0, w0 : ndarray, optional
        Start vectors (warm start).
    maxiter : int
        Maximum number of iterations.
    tol : float
        Relative convergence tolerance.
    rng : numpy.random.Generator or int, optional
        Random start vectors.

    Returns
    -------
    lower : float, delta : ndarray or None, state : dict
        ``state`` has the final vectors ``b``, ``w`` (warm start for the next call).
    """
    rng = np.random.default_rng(rng)
    nz, nw = M.shape
    blocks = _blocks(structure)
    all_complex = not any(k == "real" for k, _, _ in blocks)
    Mh = M.conj().T
    if b0 is None or w0 is None or np.shape(b0) != (nw,) or np.shape(w0) != (nw,):
        _, _, Vh = np.linalg.svd(M)
        v = Vh[0].conj()
        b = v + 0.01 * (rng.standard_normal(nw) + 1j * rng.standard_normal(nw))
        w = v + 0.01 * (rng.standard_normal(nw) + 1j * rng.standard_normal(nw))
    else:
        b = np.asarray(b0, complex).copy()
        w = np.asarray(w0, complex).copy()
    b /= max(np.linalg.norm(b), _TINY)
    w /= max(np.linalg.norm(w), _TINY)
    kappa = max(nw, 1) / 4.0
    ix = _Index(structure)
    a = M @ b
    a /= max(np.linalg.norm(a), _TINY)
    # real-block gains q (one per block; unused entries for complex / full blocks)
    num = np.real(ix.inner(b, a))  # Re(a_i^H b_i)
    q = np.clip(num / np.maximum(ix.sq_c(a), _TINY), -1, 1)
    beta_old = 0.0
    for _ in range(maxiter):
        a = M @ b
        beta_a = np.linalg.norm(a)
        if beta_a == 0:
            break
        a /= beta_a
        na = np.maximum(np.sqrt(ix.sq_c(a)), _TINY)
        c = ix.inner(w, a)  # w_i^H a_i on scalar blocks
        q = _q_update(q, np.sqrt(ix.sq_r(b)) / na, kappa * np.real(c))
        coef = np.where(ix.real, q, c / np.maximum(np.abs(c), _TINY))
        coef = np.where(ix.full, np.sqrt(ix.sq_r(w)) / na, coef)
        z = ix.scatter_z(coef, w, a)
        w = Mh @ z
        beta_w = np.linalg.norm(w)
        if beta_w == 0:
            break
        w /= beta_w
        c = ix.inner(w, a)
        q = _q_update(q, np.sqrt(ix.sq_r(b)) / na, kappa * np.real(c))
        c2 = np.conj(c)  # a_i^H w_i
        coef = np.where(ix.real, q, c2 / np.maximum(np.abs(c2), _TINY))
        coef = np.where(ix.full, na / np.maximum(np.sqrt(ix.sq_r(w)), _TINY), coef)
        b = ix.scatter_b(coef, a, w)
        nb = np.linalg.norm(b)
        if nb == 0:
            break
        b /= nb
        beta = max(beta_a, beta_w)
        if abs(beta - beta_old) <= tol * beta:
            break
        beta_old = beta
    q = {i: float(q[i]) for i, (kind, _, _) in enumerate(blocks) if kind == "real"}
    # extract Q
    Q = np.zeros((nw, nz), complex)
    for i, (kind, rs, cs) in enumerate(blocks):
        ai, bi = a[cs], b[rs]
        if kind == "real":
            Q[rs, cs] = q[i] * np.eye(rs.stop - rs.start)
        elif kind == "complex":
            c = np.vdot(ai, bi)
            Q[rs, cs] = (c / abs(c) if abs(c) > 0 else 1.0) * np.eye(rs.stop - rs.start)
        else:
            na, nb_ = np.linalg.norm(ai), np.linalg.norm(bi)
            if na > 0 and nb_ > 0:
                Q[rs, cs] = np.outer(bi, ai.conj()) / (na * nb_)
    lower, delta = best_from_q(M, structure, Q, all_complex)
    return lower, delta, {"b": b, "w": w}


def real_coordinate_search(
    M, structure: BlockStructure, *, q0=None, sweeps: int = 30, grid: int = 9, rng=None
):
    """Coordinate search over real blocks maximising ``|lambda|/||Q||`` over real eigenvalues.

    Complex and full blocks are held at a start direction (from ``q0`` when given, else identity
    phases); each real ``q_i`` is scanned on a grid of ``[-1, 1]`` and refined by golden section.
    Returns ``(lower, delta)`` (verified) — a heuristic that helps mostly-real structures where the
    power iteration stalls.

    Parameters
    ----------
    M : ndarray
        The matrix.
    structure : BlockStructure
        The block structure.
    q0 : ndarray, optional
        Start direction.
    sweeps : int
        Coordinate sweeps.
    grid : int
        Grid points of each scan of ``[-1, 1]``.
    rng : numpy.random.Generator or int, optional
        Random phases of the start.
    """
    rng = np.random.default_rng(rng)
    nw, nz = structure.shape
    blocks = _blocks(structure)
    real_idx = [i for i, (k, _, _) in enumerate(blocks) if k == "real"]
    if not real_idx:
        return 0.0, None
    Q = np.zeros((nw, nz), complex) if q0 is None else np.array(q0, complex)
    if q0 is None:
        for kind, rs, cs in blocks:
            if kind != "full":
                Q[rs, cs] = np.eye(rs.stop - rs.start)
            else:
                Q[rs, cs] = np.ones((rs.stop - rs.start, cs.stop - cs.start)) / np.sqrt(
                    (rs.stop - rs.start) * (cs.stop - cs.start)
                )
        for i in real_idx:
            _, rs, cs = blocks[i]
            Q[rs, cs] = rng.uniform(-1, 1) * np.eye(rs.stop - rs.start)

    def score(Qc):
        lam = np.linalg.eigvals(M @ Qc)
        sc = max(np.abs(lam).max(), _TINY)
        # real eigenvalues count fully; nearly real ones are penalised (drives towards real)
        pen = np.abs(lam) - 10 * np.abs(lam.imag)
        return float(pen.max()) / sc * sc

    best = score(Q)
    cand = np.linspace(-1, 1, grid)
    for _ in range(sweeps):
        improved = False
        for i in rng.permutation(real_idx):
            _, rs, cs = blocks[i]
            eye = np.eye(rs.stop - rs.start)
            cur = Q[rs, cs][0, 0].real
            vals = []
            for c in cand:
                Q[rs, cs] = c * eye
                vals.append(score(Q))
            k = int(np.argmax(vals))
            if vals[k] > best * (1 + 1e-12):
                best = vals[k]
                cur = cand[k]
                improved = True
            Q[rs, cs] = cur * eye
        if not improved:
            break
    return best_from_q(M, structure, Q, all_complex=False)
