"""Gain-based lower bound over the real blocks (after MATLAB ``muwcglb``; own formulation).

For a target level ``beta`` (between the best lower and the upper bound) put ``R = 1/beta`` and
search the unit box ``|q_i| <= 1`` of the real and complex scalar blocks (full blocks held at
zero, which is admissible) for a singular ``F(q) = det(I - R M Delta_r(q))``:

1. coordinate-wise *exact* minimisation of ``|F|`` over each ``q_i in [-1, 1]`` with the others
   fixed: ``F`` is a polynomial in ``q_i`` whose roots are ``1 / mu_j`` with ``mu_j`` the
   eigenvalues of the ``k_i x k_i`` block ``(X^-1 R M)[cols_i, rows_i]`` (``X = I - R M Delta``
   without block ``i``), so ``|F(q_i)| ~ prod_j |1 - q_i mu_j|`` is minimised in closed form for
   ``k_i = 1`` and over a few candidates otherwise; random sweep orders;
2. a scale-free Newton polish of ``F = 0`` (two real equations ``sum_i g_i dq_i = -1`` with
   ``g_i = d log F / d q_i = -tr(X^-1 R M E_i)``, minimum-norm step over the unsaturated
   coordinates), because a complex ``det`` vanishes on a set of co-dimension two;
3. every candidate ``delta = R Delta_r(q)`` is verified (:func:`mulft.bounds.certificates.verify_lower`)
   and the bound recomputed as ``1 / ||delta||``.

The target moves up after a success and back towards the lower bound after a failure (fraction
3/4, then 1/2, halving down to 1/64), as in MATLAB.
"""

from __future__ import annotations

import time

import numpy as np

from mulft.blocks import BlockStructure
from mulft.bounds.certificates import verify_lower

__all__ = ["gain_lower_bound"]


def _scalar_blocks(structure):
    return [(structure.row_slice(i), structure.col_slice(i), b.is_real)
            for i, b in enumerate(structure.blocks) if b.is_scalar]


def _diag_index(blocks):
    """Row / column indices of the diagonal entries of the scalar blocks and their block number."""
    ri = np.concatenate([np.arange(rs.start, rs.stop) for rs, _, _ in blocks]) if blocks else np.zeros(0, int)
    ci = np.concatenate([np.arange(cs.start, cs.stop) for _, cs, _ in blocks]) if blocks else np.zeros(0, int)
    bi = np.concatenate([np.full(rs.stop - rs.start, k) for k, (rs, _, _) in enumerate(blocks)]) \
        if blocks else np.zeros(0, int)
    return ri, ci, bi


def _delta(structure, blocks, q, R, index=None):
    nw, nz = structure.shape
    ri, ci, bi = _diag_index(blocks) if index is None else index
    D = np.zeros((nw, nz), complex)
    D[ri, ci] = R * np.asarray(q, complex)[bi]
    return D


def _coordinate(M, structure, blocks, q, R, rng, sweeps):
    n = M.shape[0]
    index = _diag_index(blocks)
    for _ in range(sweeps):
        old = q.copy()
        for i in rng.permutation(len(blocks)):
            rs, cs, real = blocks[i]
            q[i] = 0.0
            X = np.eye(n) - M @ _delta(structure, blocks, q, R, index)
            try:
                B = np.linalg.solve(X, R * M[:, rs])[cs, :]
            except np.linalg.LinAlgError:
                return q, True
            mu = np.linalg.eigvals(B)
            mu = mu[np.abs(mu) > 1e-14 * max(np.abs(mu).max(), 1e-300)]
            if mu.size == 0:
                continue
            if real:
                cand = [-1.0, 1.0] + [float(np.clip(np.real(1 / m_), -1, 1)) for m_ in mu]
            else:  # complex scalar: |1 - d mu| is minimised over |d| <= 1 by 1/mu or its phase
                cand = [1 / m_ if abs(m_) >= 1 else np.conj(m_) / abs(m_) for m_ in mu]
            vals = [np.sum(np.log(np.abs(1 - c * mu) + 1e-300)) for c in cand]
            q[i] = cand[int(np.argmin(vals))]
        if np.max(np.abs(q - old)) < 1e-12:
            break
    return q, False


def _polish(M, structure, blocks, q, R, iters=30):
    n = M.shape[0]
    index = _diag_index(blocks)
    for _ in range(iters):
        X = np.eye(n) - M @ _delta(structure, blocks, q, R, index)
        try:
            Xi = np.linalg.inv(X)
        except np.linalg.LinAlgError:
            return q
        smin = np.linalg.svd(X, compute_uv=False)[-1]
        if smin < 1e-13:
            return q
        XiM = Xi @ M
        g = np.array([-R * np.trace(XiM[cs, rs]) for rs, cs, _ in blocks])
        real = np.array([b[2] for b in blocks])
        free = np.abs(q) < 1 - 1e-12
        if free.sum() + np.sum(free & ~real) < 2:
            free = np.ones(len(q), bool)
        cols, where = [], []
        for i in np.nonzero(free)[0]:
            cols.append([g[i].real, g[i].imag])
            where.append((i, 1.0))
            if not real[i]:
                cols.append([-g[i].imag, g[i].real])
                where.append((i, 1j))
        J = np.array(cols).T
        try:
            step = np.linalg.lstsq(J, np.array([-1.0, 0.0]), rcond=None)[0]
        except np.linalg.LinAlgError:
            return q
        dq = np.zeros(len(q), complex)
        for (i, u), st in zip(where, step):
            dq[i] += u * st
        m = np.max(np.abs(dq))
        q = q + (0.5 / m if m > 0.5 else 1.0) * dq
        q = np.where(real, np.clip(q.real, -1, 1), q / np.maximum(np.abs(q), 1.0))
    return q


def _verified(M, structure, blocks, q, R):
    """Verified (lower, delta) from a near-singular point, or (0, None)."""
    from mulft.bounds.lower import best_from_q

    Q = _delta(structure, blocks, q, 1.0)
    if not np.any(Q):
        return 0.0, None
    return best_from_q(M, structure, Q, all_complex=False)


def gain_lower_bound(M, structure: BlockStructure, lower: float, upper: float, *, tries=None,
                     rng=0, sweeps: int = 8, deadline: float | None = None):
    """Improve a real-block lower bound by targeted coordinate search + Newton polish.

    Parameters
    ----------
    M : ndarray (nz, nw)
    structure : BlockStructure
        Must contain real blocks (complex scalars are searched too, full blocks held at zero).
    lower, upper : float
        Current verified lower bound (may be 0) and certified upper bound.
    tries : int, optional
        Number of target levels tried (default ``6 + 2 g`` with ``g = min(max(1, nb/4), 5)``).
    rng : int or Generator
    sweeps : int
        Maximum coordinate sweeps per try.
    deadline : float, optional
        ``time.perf_counter()`` value after which no new try starts.

    Returns
    -------
    (lower, delta) : the best verified pair found (``delta`` None when nothing beat ``lower``).

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, RealScalar
    >>> M = np.array([[2.0, 2.0], [-1.0, -1.0]])          # Skogestad-Postlethwaite 8.5: mu = 3
    >>> lb, d = gain_lower_bound(M, BlockStructure([RealScalar("a"), RealScalar("b")]), 0.0, 3.0)
    >>> bool(0.97 * 3 <= lb <= 3)    # stops at 0.97 x upper, as MATLAB
    True
    """
    rng = np.random.default_rng(rng)
    blocks = _scalar_blocks(structure)
    if not any(b[2] for b in blocks) or not np.isfinite(upper) or upper <= 0:
        return lower, None
    nb = len(structure)
    if tries is None:
        tries = 6 + 2 * int(min(max(1, int(np.ceil(nb / 4))), 5))
    best, bdelta = float(lower), None
    frac = 0.75
    for k in range(tries):
        if best >= 0.97 * upper or (deadline is not None and time.perf_counter() > deadline and k):
            break
        target = best + frac * (upper - best) if best > 0 else upper * (1 - frac / 2)
        R = 1.0 / target
        real = np.array([b[2] for b in blocks])
        q = rng.uniform(-1, 1, len(blocks)) if k else np.ones(len(blocks))
        q = np.where(real, q, np.exp(2j * np.pi * rng.uniform(size=len(blocks)))).astype(complex)
        q, _ = _coordinate(M, structure, blocks, q, R, rng, sweeps)
        q = _polish(M, structure, blocks, q, R)
        lb, dl = _verified(M, structure, blocks, q, R)
        if lb > best * (1 + 1e-12):
            best, bdelta = lb, dl
            frac = 0.5
        else:
            frac = max(frac / 2, 1 / 64)
    if bdelta is not None and not verify_lower(M, structure, bdelta):
        return float(lower), None
    return best, bdelta
