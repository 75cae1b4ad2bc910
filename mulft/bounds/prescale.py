"""Exact power-of-two prescaling of M before the mu bound stages: normalisation and balancing.

mu is homogeneous, ``mu(c M) = |c| mu(M)``, and invariant under scalings that commute with every
admissible Delta: ``mu(T_c M T_r^-1) = mu(M)`` for ``T_r = diag(t_i I)`` (Delta's rows) and
``T_c = diag(t_i I)`` (Delta's columns), one positive ``t_i`` per block. :func:`prescale` picks

* ``t_i = 2^k_i`` from a block Osborne balancing in the log domain (only when the entries of M
  span more than ``2^20`` in magnitude), so that ``[[1, 1e8], [1e-8, 1]]`` reaches the stages as
  ``[[1, ~1], [~1, 1]]``;
* ``c = 2^e`` with the largest entry of ``M_b = c T_c M T_r^-1`` in ``[0.5, 1)`` (normalisation:
  squares of the entries stay in the float64 range, ``1e-150 M`` and ``1e150 M`` behave like ``M``).

Powers of two make every map exact in floating point (barring underflow to subnormals): with
``M_b = c T_c M T_r^-1`` a certificate for ``M_b`` maps back to ``M`` as::

    upper = upper_b / c,   lower = lower_b / c,   delta = c delta_b,
    D_r = T_r D_rb T_r,    D_c = T_c D_cb T_c,     G = T_r G_b T_c / c,

which satisfy the upper-bound inequality of :mod:`mulft.bounds.certificates` on ``M`` exactly
when ``(D_rb, D_cb, G_b)`` satisfy it on ``M_b``. The certificates are re-verified on ``M`` all the
same. Balancing: Osborne, "On pre-conditioning of matrices", J. ACM 7(4), 1960; its block form for
mu is the "fast" D of Packard & Doyle, "The complex structured singular value", Automatica 29(1),
1993, section 9.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mulft.blocks import BlockStructure

__all__ = ["Prescaling", "prescale", "exact_scale", "max_exponent"]

#: entries of M spanning less than this factor (log2) are left unbalanced
_BALANCE_TRIGGER_LOG2 = 20.0
#: balancing exponents are clipped to +-this (log2) around their mean: D = T^2 stays in range
_T_CLIP_LOG2 = 64
#: floor (log2, relative to the largest) on the squared block norms: keeps reducible M bounded
_B_FLOOR_LOG2 = 400.0


def exact_scale(X, e):
    """``X * 2^e`` computed exactly (``np.ldexp`` on real and imaginary parts).

    Parameters
    ----------
    X : ndarray or float or None
        Real or complex data (None passes through).
    e : int or ndarray of int
        Exponent(s), broadcast against ``X``.

    Examples
    --------
    >>> float(exact_scale(3.0, -2))
    0.75
    """
    if X is None:
        return None
    X = np.asarray(X)
    with np.errstate(over="ignore", under="ignore"):  # out of range -> inf / 0, checked by callers
        if np.iscomplexobj(X):
            return np.ldexp(X.real, e) + 1j * np.ldexp(X.imag, e)
        return np.ldexp(X, e)


def max_exponent(X) -> int:
    """``e`` with ``max |X_ij| = f 2^e``, ``f`` in ``[0.5, 1)`` (0 for an all-zero ``X``).

    Parameters
    ----------
    X : ndarray
        Real or complex data.
    """
    m = float(np.max(np.abs(X))) if np.size(X) else 0.0
    if m == 0 or not np.isfinite(m):
        return 0
    return int(np.frexp(m)[1])


@dataclass(frozen=True)
class Prescaling:
    """``M_b = 2^e T_c M T_r^-1`` with ``T = diag(2^k)``; maps results between ``M`` and ``M_b``.

    Attributes
    ----------
    e : int
        Normalisation exponent (``c = 2^e``, largest entry of ``M_b`` in ``[0.5, 1)``).
    k_r : ndarray of int, shape (nw,)
        Exponents of ``T_r`` (per row of Delta).
    k_c : ndarray of int, shape (nz,)
        Exponents of ``T_c`` (per column of Delta).
    balanced : bool
        Whether a balancing ``T != I`` was applied.
    """

    e: int
    k_r: np.ndarray
    k_c: np.ndarray
    balanced: bool

    def to_dict(self) -> dict:
        """JSON-safe summary (``normalisation_log2``, ``balance_log2`` per row of Delta)."""
        return {"normalisation_log2": int(self.e), "balance_log2": [int(k) for k in self.k_r]}

    def matrix(self, M):
        """The prescaled ``M_b`` of ``M`` (``nz x nw``)."""
        if not self.balanced:
            if self.e == 0:
                return M
            if abs(self.e) < 1000:  # 2^e is a normal number: the product is exact and cheap
                return M * np.ldexp(1.0, self.e)
            return exact_scale(M, self.e)
        return exact_scale(M, self.e + self.k_c[:, None] - self.k_r[None, :])

    def bound_back(self, value: float) -> float:
        """A bound on ``mu(M_b)`` as a bound on ``mu(M)``."""
        return float(np.ldexp(value, -self.e))

    def delta_back(self, delta):
        """A perturbation for ``M_b`` as the perturbation for ``M`` (``c delta_b``)."""
        return exact_scale(delta, self.e)

    @property
    def d_shift(self) -> int:
        """Common exponent of ``(D, G)`` on the way back (0 unless ``|e| > 500``).

        ``(D, G)`` certify together up to a common positive factor; for extreme ``e`` the factor
        ``2^(e // 2)`` keeps both ``D`` and ``G = T G_b T / c`` inside the float64 range.
        """
        return self.e // 2 if abs(self.e) > 500 else 0

    def scalings_back(self, D_r, D_c, G):
        """``(D_rb, D_cb, G_b)`` for ``M_b`` as ``(D_r, D_c, G)`` for ``M`` (None passes)."""
        kr, kc, sh = self.k_r, self.k_c, self.d_shift
        er = kr[:, None] + kr[None, :] if self.balanced else 0
        ec = kc[:, None] + kc[None, :] if self.balanced else 0
        D_r = exact_scale(D_r, er + sh) if (self.balanced or sh) else D_r
        D_c = exact_scale(D_c, ec + sh) if (self.balanced or sh) else D_c
        if G is not None:
            G = exact_scale(G, (kr[:, None] + kc[None, :] if self.balanced else 0) - self.e + sh)
        return D_r, D_c, G

    def scalings_in(self, D_r, D_c, G):
        """Scalings for ``M`` (e.g. a warm start) as scalings for ``M_b``."""
        kr, kc, sh = self.k_r, self.k_c, self.d_shift
        er = kr[:, None] + kr[None, :] if self.balanced else 0
        ec = kc[:, None] + kc[None, :] if self.balanced else 0
        D_r = exact_scale(D_r, -er - sh) if (self.balanced or sh) else D_r
        D_c = exact_scale(D_c, -ec - sh) if (self.balanced or sh) else D_c
        if G is not None:
            G = exact_scale(G, self.e - sh - (kr[:, None] + kc[None, :] if self.balanced else 0))
        return D_r, D_c, G

    def vectors_back(self, b, w):
        """Power-iteration vectors (input ``b``, dual ``w``, Delta's row space) back to ``M``."""
        if not self.balanced:
            return b, w
        return exact_scale(b, -self.k_r), exact_scale(w, self.k_r)

    def vectors_in(self, b, w):
        """Power-iteration vectors of ``M`` for ``M_b`` (inverse of :meth:`vectors_back`)."""
        if not self.balanced:
            return b, w
        return exact_scale(b, self.k_r), exact_scale(w, -self.k_r)


def _logsumexp2(v):
    m = np.max(v)
    return m + np.log2(np.sum(np.exp2(v - m))) if np.isfinite(m) else m


def _balance_exponents(A, structure: BlockStructure, maxiter: int = 60) -> np.ndarray:
    """Integer log2 block scalings of the block Osborne balancing of ``|M_b|`` (in the log domain)."""
    nb = len(structure)
    co, ro = structure.col_offsets, structure.row_offsets
    A2 = np.ldexp(A, 500) ** 2  # max entry 2^1000: sums stay finite, relevant entries do not underflow
    B = np.add.reduceat(np.add.reduceat(A2, co[:-1], axis=0), ro[:-1], axis=1)
    with np.errstate(divide="ignore"):
        L = np.log2(B)
    L = np.maximum(L, np.max(L) - _B_FLOOR_LOG2)
    np.fill_diagonal(L, -np.inf)
    logd = np.zeros(nb)  # log2 of d_i = t_i^2
    for _ in range(maxiter):
        change = 0.0
        for k in range(nb):
            R = _logsumexp2(L[k, :] - logd)
            C = _logsumexp2(L[:, k] + logd)
            new = 0.5 * (C - R)
            change = max(change, abs(new - logd[k]))
            logd[k] = new
        if change < 0.05:
            break
    logt = 0.5 * (logd - logd.mean())
    return np.clip(np.round(logt), -_T_CLIP_LOG2, _T_CLIP_LOG2).astype(int)


def prescale(M, structure: BlockStructure) -> Prescaling:
    """The exact power-of-two normalisation and balancing of ``M`` (see the module docstring).

    Parameters
    ----------
    M : ndarray, shape ``structure.shape[::-1]``
        The (finite) matrix.
    structure : BlockStructure
        Its block structure.

    Returns
    -------
    Prescaling

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, ComplexScalar
    >>> s = BlockStructure([ComplexScalar("a"), ComplexScalar("b")])
    >>> M = np.array([[1.0, 1e8], [1e-8, 1.0]])
    >>> p = prescale(M, s)
    >>> p.balanced, p.to_dict()
    (True, {'normalisation_log2': -1, 'balance_log2': [-13, 13]})
    >>> p.matrix(M).round(3).tolist()    # exactly 2^-1 T_c M T_r^-1, T = diag(2^-13, 2^13)
    [[0.5, 0.745], [0.336, 0.5]]
    """
    nw, nz = structure.shape
    A = np.abs(M)
    amax = float(A.max()) if A.size else 0.0
    zeros_r, zeros_c = np.zeros(nw, int), np.zeros(nz, int)
    if amax == 0:
        return Prescaling(0, zeros_r, zeros_c, False)
    e = -int(np.frexp(amax)[1])
    if len(structure) < 2 or np.log2(amax) - np.log2(A[A > 0].min()) <= _BALANCE_TRIGGER_LOG2:
        return Prescaling(e, zeros_r, zeros_c, False)
    k = _balance_exponents(np.ldexp(A, e), structure)
    if not np.any(k):
        return Prescaling(e, zeros_r, zeros_c, False)
    k_r = np.repeat(k, np.diff(structure.row_offsets))
    k_c = np.repeat(k, np.diff(structure.col_offsets))
    e -= int(np.frexp(np.max(np.ldexp(A, e + k_c[:, None] - k_r[None, :])))[1])  # renormalise
    return Prescaling(e, k_r, k_c, True)
