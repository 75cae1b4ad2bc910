"""Mode tracking for flutter sweeps: modal assurance criterion (MAC) and one-to-one root matching.

Examples
--------
>>> import numpy as np
>>> mac(np.eye(2), np.array([[0.0, 1.0], [1.0, 0.0]])).tolist()
[[0.0, 1.0], [1.0, 0.0]]
>>> match_roots(np.array([1j, 2j]), np.eye(2), np.array([2.1j, 0.9j]), np.eye(2)[:, ::-1]).tolist()
[1, 0]
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

__all__ = ["mac", "match_roots"]


def mac(A, B) -> np.ndarray:
    """Modal assurance criterion ``|a^H b|^2 / (|a|^2 |b|^2)`` between the columns of A and B.

    Parameters
    ----------
    A : (n, p) array
        First set of vectors as columns (complex allowed; a 1-D input is a single vector).
    B : (n, r) array
        Second set of vectors, same row count as ``A``.

    Returns
    -------
    (p, r) ndarray with values in [0, 1].
    """
    A = np.asarray(A)
    B = np.asarray(B)
    A = A[:, None] if A.ndim == 1 else A
    B = B[:, None] if B.ndim == 1 else B
    if A.shape[0] != B.shape[0]:
        raise ValueError(f"MAC needs vectors of the same length, got {A.shape[0]} and {B.shape[0]}")
    num = np.abs(A.conj().T @ B) ** 2
    den = np.outer(np.sum(np.abs(A) ** 2, axis=0), np.sum(np.abs(B) ** 2, axis=0))
    return num / np.where(den > 0, den, 1.0)


def match_roots(prev_vals, prev_vecs, vals, vecs, *, weight: float = 1.0, scale=None) -> np.ndarray:
    """One-to-one match of tracked roots to new candidate roots.

    Cost of pairing tracked root i with candidate j: ``(1 - MAC(v_i, w_j)) + weight |p_i - c_j| /
    scale_i`` with ``scale_i = max(|p_i|, scale)``; the assignment minimises the total cost
    (Hungarian algorithm), so two tracked modes never take the same root.

    Parameters
    ----------
    prev_vals : (m,) complex
        Tracked roots (or predictions of them) [rad/s].
    prev_vecs : (n, m) complex
        Their mode-shape vectors (columns).
    vals : (r,) complex
        Candidate roots (r >= m) [rad/s].
    vecs : (n, r) complex
        Their mode-shape vectors (columns).
    weight : float
        Weight of the eigenvalue distance against the MAC term.
    scale : float, optional
        Floor of the eigenvalue scale (default: mean |prev_vals| or 1).

    Returns
    -------
    (m,) int array: index into the candidates for each tracked root.
    """
    prev_vals = np.atleast_1d(np.asarray(prev_vals, dtype=complex))
    vals = np.atleast_1d(np.asarray(vals, dtype=complex))
    if vals.size < prev_vals.size:
        raise ValueError(f"{vals.size} candidate roots for {prev_vals.size} tracked modes")
    if scale is None:
        scale = float(np.mean(np.abs(prev_vals))) or 1.0
    s = np.maximum(np.abs(prev_vals), scale)[:, None]
    cost = (1.0 - mac(prev_vecs, vecs)) + weight * np.abs(prev_vals[:, None] - vals[None, :]) / s
    rows, cols = linear_sum_assignment(cost)
    out = np.empty(prev_vals.size, dtype=int)
    out[rows] = cols
    return out
