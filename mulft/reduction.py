"""LFT order reduction: structured (n-D) Kalman reduction of the Delta loops.

For ``Delta = diag(delta_1 I_{n_1}, ..., delta_N I_{n_N})`` (plus full blocks, which are kept
whole), a change of coordinates ``T = diag(T_1, ..., T_N)`` commutes with Delta and leaves
``Fu(M, Delta)`` unchanged. The *structured controllable subspace* is the smallest
``V = V_1 + ... + V_N`` (``V_i`` in block ``i``'s channel space) with ``range(M12_i) in V_i`` and
``M11[i, j] V_j in V_i`` for all ``i, j``; every signal of the loop lives in V for every Delta, so
the LFT restricted to V is exact. The dual (observable) subspace is built from ``M21``. The
reduction alternates both projections until no block shrinks.

* With one block this is the classical (1-D) Kalman minimal realisation: for
  ``A(p) = sum_k p^k C_k`` the repetition reaches the rank of the block-Hankel matrix of
  ``C_1..C_P`` (a Moebius change ``p = c + r*delta`` does not change that rank).
* ``method="1d"`` reduces each block separately with the other blocks' channels treated as
  external inputs/outputs (the classical per-parameter reduction, weaker); ``"nd"`` (default) uses
  the joint structured subspaces, which is at least as small. For several commuting parameters a
  Kalman-reduced LFT is minimal in the non-commutative sense; a smaller commutative realisation
  can exist in rare cases.

Examples
--------
>>> import numpy as np
>>> from mulft import Parameter, reduce
>>> p = Parameter("p", 0.0, -1.0, 1.0)
>>> C1 = np.outer([1.0, 2.0], [1.0, 0.0])                # rank 1
>>> f = np.eye(2) + p * C1 + p**2 * C1                    # Hankel rank of (C1, C1) is 2
>>> f.multiplicities, reduce(f).multiplicities
({'p': 3}, {'p': 2})
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mulft.blocks import BlockStructure

__all__ = ["reduce", "reduction_report", "ReductionReport"]

DEFAULT_TOL = 1e-10


def _orth(a: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of range(a), dropping singular values <= tol."""
    if a.shape[1] == 0 or a.shape[0] == 0:
        return np.zeros((a.shape[0], 0), dtype=a.dtype)
    u, s, _ = np.linalg.svd(a, full_matrices=False)
    return u[:, : int(np.sum(s > tol))]


def _extend(Q: np.ndarray, X: np.ndarray, tol: float) -> np.ndarray:
    """Orthonormal basis of span(Q) + range(X): the part of X outside span(Q), twice
    re-orthogonalised, is added when its singular values exceed tol."""
    if X.shape[1] == 0:
        return Q
    R = X - Q @ (Q.conj().T @ X)
    R = R - Q @ (Q.conj().T @ R)
    new = _orth(R, tol)
    if new.shape[1] == 0:
        return Q
    new = new - Q @ (Q.conj().T @ new)
    new, _ = np.linalg.qr(new)
    return np.hstack([Q, new])


def _block_slices(s: BlockStructure):
    """Per block: (w slice, z slice, reducible)."""
    return [(s.row_slice(i), s.col_slice(i), b.is_scalar) for i, b in enumerate(s.blocks)]


def _balance(lft, sweeps: int = 20):
    """Diagonal similarity on the scalar-block channels (Osborne, powers of 2, exact) so that
    every loop coordinate has comparable row norm of [M11, M12] and column norm of [M11; M21]."""
    s = lft.structure
    pairs = []
    for i, b in enumerate(s.blocks):
        if b.is_scalar:
            ws, zs = s.row_slice(i), s.col_slice(i)
            pairs.extend(zip(range(zs.start, zs.stop), range(ws.start, ws.stop)))
    if not pairs:
        return lft
    M11, M12, M21 = lft.M11.copy(), lft.M12.copy(), lft.M21.copy()
    for _ in range(sweeps):
        changed = False
        for zi, wi in pairs:
            d_ii = abs(M11[zi, wi])
            row = np.sqrt(max(np.sum(np.abs(M11[zi]) ** 2) - d_ii**2, 0.0)
                          + np.sum(np.abs(M12[zi]) ** 2))
            col = np.sqrt(max(np.sum(np.abs(M11[:, wi]) ** 2) - d_ii**2, 0.0)
                          + np.sum(np.abs(M21[:, wi]) ** 2))
            if row == 0 or col == 0:
                continue
            e = int(np.round(0.5 * np.log2(row / col)))
            if e == 0:
                continue
            d = 2.0**e
            M11[zi] /= d
            M12[zi] /= d
            M11[:, wi] *= d
            M21[:, wi] *= d
            changed = True
        if not changed:
            break
    return type(lft)(M11, M12, M21, lft.M22, s, lft.parameters)


def _subspaces(M11, Min, slices, tol, dual: bool, one_d: bool):
    """Orthonormal bases Q_i of the structured controllable (dual: observable) subspace.

    Controllable: Q_i spans range(Min[z_i]) + sum_j M11[z_i, w_j] Q_j (Min = M12).
    Observable (dual): same with M11^H and Min = M21^H.
    """
    A = M11.conj().T if dual else M11
    # in the dual, rows of A are w-indices and columns z-indices
    rows_of = [(ws if dual else zs) for ws, zs, _ in slices]
    cols_of = [(zs if dual else ws) for ws, zs, _ in slices]
    bases = []
    for i, (_, _, red) in enumerate(slices):
        if not red:  # full block: kept whole (identity on its own channel space)
            bases.append(np.eye(cols_of[i].stop - cols_of[i].start, dtype=A.dtype))
        else:
            n = rows_of[i].stop - rows_of[i].start
            bases.append(_extend(np.zeros((n, 0), dtype=A.dtype), Min[rows_of[i]], tol))
    if one_d:
        # each block alone, the others' channels counted as external inputs
        for i, (_, _, red) in enumerate(slices):
            if not red:
                continue
            ri, ci = rows_of[i], cols_of[i]
            others = [A[ri, cols_of[j]] for j in range(len(slices)) if j != i]
            Q = _extend(bases[i], np.hstack(others), tol) if others else bases[i]
            Aii = A[ri, ci]
            while True:
                Qn = _extend(Q, Aii @ Q, tol)
                if Qn.shape[1] == Q.shape[1]:
                    break
                Q = Qn
            bases[i] = Q
        return bases
    while True:
        grown = False
        new = []
        for i, (_, _, red) in enumerate(slices):
            if not red:
                new.append(bases[i])
                continue
            ri = rows_of[i]
            X = np.hstack([A[ri, cols_of[j]] @ bases[j] for j in range(len(slices))])
            Q = _extend(bases[i], X, tol)
            grown |= Q.shape[1] > bases[i].shape[1]
            new.append(Q)
        bases = new
        if not grown:
            return bases


def _realify(out, ref):
    """Drop round-off imaginary parts when the original was real."""
    if not any(np.iscomplexobj(m) for m in (ref.M11, ref.M12, ref.M21)):
        return type(out)(out.M11.real, out.M12.real, out.M21.real, out.M22, out.structure,
                   out.parameters)
    return out


def _scale(lft) -> float:
    """2-norm of the loop part ``[[M11, M12], [M21, 0]]`` (M22 plays no role in the loops)."""
    m = np.block([[lft.M11, lft.M12], [lft.M21, np.zeros(lft.shape)]])
    return max(float(np.linalg.norm(m, 2)) if m.size else 0.0, 1e-300)


def reduce(lft, tol: float | None = None, *, method: str = "nd", max_iter: int = 50):
    """Remove uncontrollable/unobservable parts of the Delta loops (function unchanged).

    Parameters
    ----------
    lft : LFT
    tol : float, optional
        Relative rank tolerance: after a diagonal balancing of the loop coordinates, new
        directions with singular values below ``tol * ||[[M11, M12], [M21, 0]]||`` are dropped;
        default 1e-10.
    method : {"nd", "1d"}
        Joint structured (n-D) subspaces (default), or per-block 1-D reduction.
    max_iter : int
        Maximum number of controllability/observability sweeps.

    Returns
    -------
    LFT
        Same function, ``delta_size`` no larger; blocks whose repetition drops to zero vanish.
        Full complex blocks are never reduced.

    Examples
    --------
    >>> from mulft import Parameter
    >>> a = Parameter("a", 1.0, 0.5, 1.5)
    >>> f = a * a - a * a + a                     # 5 copies of 'a' before reduction
    >>> f.multiplicities, reduce(f).multiplicities
    ({'a': 5}, {'a': 1})
    """
    if not (hasattr(lft, "M11") and hasattr(lft, "structure")):
        raise TypeError(f"reduce takes an LFT, got {type(lft).__name__}")
    if method not in ("nd", "1d"):
        raise ValueError(f"method must be 'nd' or '1d', got {method!r}")
    tol = DEFAULT_TOL if tol is None else float(tol)
    if not np.isfinite(tol) or tol <= 0:
        raise ValueError(f"tol must be a positive number, got {tol}")
    cur = _balance(lft)
    abs_tol = tol * _scale(cur)
    for _ in range(max_iter):
        size0 = cur.delta_size
        for dual in (False, True):
            if cur.delta_size == 0:
                break
            slices = _block_slices(cur.structure)
            Min = cur.M21.conj().T if dual else cur.M12
            bases = _subspaces(cur.M11, Min, slices, abs_tol, dual, method == "1d")
            cur = _project(cur, bases, slices)
        if cur.delta_size == size0:
            break
    return cur


def _project(lft, bases, slices):
    nw, nz = lft.structure.shape
    dt = np.result_type(lft.M11.dtype, *[q.dtype for q in bases])
    blocks, Tw_cols, Tz_cols = [], [], []
    for b, q, (ws, zs, red) in zip(lft.structure.blocks, bases, slices):
        if red:
            if q.shape[1] == 0:
                continue
            tw = np.zeros((nw, q.shape[1]), dtype=dt)
            tz = np.zeros((nz, q.shape[1]), dtype=dt)
            tw[ws] = q
            tz[zs] = q
            blocks.append(b.with_size(q.shape[1]))
        else:
            tw = np.zeros((nw, b.rows), dtype=dt)
            tz = np.zeros((nz, b.cols), dtype=dt)
            tw[ws] = np.eye(b.rows)
            tz[zs] = np.eye(b.cols)
            blocks.append(b)
        Tw_cols.append(tw)
        Tz_cols.append(tz)
    Tw = np.hstack(Tw_cols) if Tw_cols else np.zeros((nw, 0))
    Tz = np.hstack(Tz_cols) if Tz_cols else np.zeros((nz, 0))
    names = {b.name for b in blocks}
    params = {n: p for n, p in lft.parameters.items() if n in names}
    out = type(lft)(Tz.conj().T @ lft.M11 @ Tw, Tz.conj().T @ lft.M12, lft.M21 @ Tw, lft.M22,
              BlockStructure(blocks), params)
    return _realify(out, lft)


@dataclass
class ReductionReport:
    """Outcome of :func:`reduction_report`.

    Attributes
    ----------
    lft : LFT
        The reduced LFT.
    delta_size_before, delta_size_after : int
    multiplicities_before, multiplicities_after : dict
    max_rel_error : float
        Largest relative difference of the values at ``n_check`` random admissible points.
    """

    lft: object  # the reduced mulft.LFT
    delta_size_before: int
    delta_size_after: int
    multiplicities_before: dict = field(default_factory=dict)
    multiplicities_after: dict = field(default_factory=dict)
    max_rel_error: float = 0.0

    def to_dict(self) -> dict:
        return {
            "delta_size_before": int(self.delta_size_before),
            "delta_size_after": int(self.delta_size_after),
            "multiplicities_before": {k: int(v) for k, v in self.multiplicities_before.items()},
            "multiplicities_after": {k: int(v) for k, v in self.multiplicities_after.items()},
            "max_rel_error": float(self.max_rel_error),
        }


def reduction_report(lft, tol: float | None = None, *, method: str = "nd",
                     n_check: int = 5, rng=0) -> ReductionReport:
    """Reduce and check: sizes before/after and the worst relative value change.

    >>> from mulft import Parameter
    >>> a = Parameter("a", 1.0, 0.5, 1.5)
    >>> rep = reduction_report(a * a - a * a + a)
    >>> rep.delta_size_before, rep.delta_size_after, rep.max_rel_error < 1e-12
    (5, 1, True)

    Parameters
    ----------
    lft : LFT
        The LFT.
    tol : float, optional
        See :func:`reduce`.
    method : {'nd', '1d'}
        See :func:`reduce`.
    n_check : int
        Random admissible points of the value check.
    rng : int or numpy.random.Generator
        Seed of those points.
    """
    red = reduce(lft, tol, method=method)
    rng = np.random.default_rng(rng)
    err = 0.0
    for _ in range(n_check):
        vals = lft.structure.sample_values(rng, radius=0.9)
        try:
            a = lft.evaluate(vals)
        except ValueError:
            continue
        b = red.evaluate({k: v for k, v in vals.items() if k in red.structure}, default=0.0)
        err = max(err, float(np.linalg.norm(a - b) / max(np.linalg.norm(a), 1e-300)))
    return ReductionReport(red, lft.delta_size, red.delta_size, lft.multiplicities,
                           red.multiplicities, err)
