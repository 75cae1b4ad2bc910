"""Interconnection algebra of upper LFTs: stacking, products, inverse, feedback, star product.

Every operation here builds a new :class:`mulft.LFT` in the JOINT Delta of its operands. Blocks with
the same name are the same uncertainty: they merge into one repeated block (kinds must agree; full
complex blocks cannot be repeated). The LFT operators ``+ - @ * / **`` (see :class:`mulft.LFT`)
delegate to the kernels of :mod:`mulft.lft_algebra`; the public functions here are
:func:`hstack`, :func:`vstack`, :func:`block_diag`, :func:`inv`, :func:`feedback` and the
Redheffer :func:`star` product.

All of them take anything :func:`mulft.as_lft` accepts (numbers, 2-D arrays, Parameters, LFTs) and
are exported at the package top level.

Examples
--------
>>> import numpy as np
>>> from mulft import Parameter, hstack, inv
>>> a = Parameter("a", 2.0, 1.0, 3.0)
>>> g = hstack([a, inv(a)])                   # [a, 1/a]: "a" appears twice, one repeated block
>>> g.shape, g.multiplicities
((1, 2), {'a': 2})
>>> [round(float(v), 12) for v in g.evaluate_physical({"a": 2.5})[0]]
[2.5, 0.4]
"""

from __future__ import annotations

import numbers

import numpy as np

from mulft.lft import LFT, as_lft
from mulft.lft_algebra import block_diagonal, interconnect_parts, inverse

__all__ = [
    "star",
    "hstack",
    "vstack",
    "block_diag",
    "inv",
    "feedback",
]


def inv(a) -> LFT:
    """Inverse ``Fu(M, Delta)^-1`` as an LFT in the same Delta (needs an invertible nominal M22).

    Parameters
    ----------
    a : LFT, Parameter, number or 2-D array
        A square operand (anything :func:`mulft.as_lft` accepts).

    Returns
    -------
    LFT

    Examples
    --------
    >>> from mulft import Parameter
    >>> m = Parameter("m", 2.0, 1.0, 3.0)
    >>> round(float(inv(m).evaluate_physical({"m": 1.25})[0, 0]), 12)
    0.8
    """
    return inverse(as_lft(a))


def hstack(items) -> LFT:
    """``[A, B, ...]`` side by side (equal row counts).

    >>> hstack([np.eye(2), np.zeros((2, 1))]).shape
    (2, 3)

    Parameters
    ----------
    items : sequence
        LFTs, Parameters, numbers or 2-D arrays with equal row counts.
    """
    parts = [as_lft(x) for x in items]
    if not parts:
        raise ValueError("hstack needs at least one item")
    n = parts[0].shape[0]
    bad = [p.shape for p in parts if p.shape[0] != n]
    if bad:
        raise ValueError(f"hstack needs equal row counts; shapes {[p.shape for p in parts]}")
    E = np.eye(sum(p.shape[1] for p in parts))
    H = np.hstack([np.eye(n)] * len(parts))
    return interconnect_parts(parts, E, None, H)


def vstack(items) -> LFT:
    """``[A; B; ...]`` on top of each other (equal column counts).

    >>> vstack([np.eye(2), np.ones((1, 2))]).shape
    (3, 2)

    Parameters
    ----------
    items : sequence
        LFTs, Parameters, numbers or 2-D arrays with equal column counts.
    """
    parts = [as_lft(x) for x in items]
    if not parts:
        raise ValueError("vstack needs at least one item")
    m = parts[0].shape[1]
    if any(p.shape[1] != m for p in parts):
        raise ValueError(f"vstack needs equal column counts; shapes {[p.shape for p in parts]}")
    E = np.vstack([np.eye(m)] * len(parts))
    H = np.eye(sum(p.shape[0] for p in parts))
    return interconnect_parts(parts, E, None, H)


def block_diag(*items) -> LFT:
    """Block-diagonal ``diag(A, B, ...)``.

    >>> block_diag(np.eye(2), 3.0).shape
    (3, 3)

    Parameters
    ----------
    *items
        LFTs, Parameters, numbers or 2-D arrays.
    """
    parts = [as_lft(x) for x in items]
    if not parts:
        raise ValueError("block_diag needs at least one item")
    return block_diagonal(parts)


def feedback(P, K=None, sign: int = -1) -> LFT:
    """Closed loop ``y = P e``, ``e = r + sign*K y``: ``(I - sign P K)^-1 P`` from r to y.

    ``K`` defaults to the identity (unity feedback); a number means ``K * I``.

    >>> from mulft import Parameter
    >>> g = Parameter("g", 2.0, 1.0, 3.0)
    >>> round(float(feedback(g, 1.0).evaluate_physical({"g": 3.0})[0, 0]), 12)   # 3 / (1 + 3)
    0.75

    Parameters
    ----------
    P : LFT, Parameter, number or 2-D array
        The forward path.
    K : LFT, number or 2-D array, optional
        The feedback path (default identity).
    sign : {-1, 1}
        Negative (default) or positive feedback.
    """
    P = as_lft(P)
    n, m = P.shape
    if K is None:
        K = np.eye(m, n) if n == m else None
        if K is None:
            raise ValueError(f"unity feedback needs a square P, got shape {P.shape}")
    if isinstance(K, numbers.Number) and n == m:
        K = K * np.eye(n)
    K = as_lft(K)
    if K.shape != (m, n):
        raise ValueError(f"feedback: K must have shape {(m, n)} for P of shape {P.shape}, got "
                         f"{K.shape}")
    if sign not in (1, -1):
        raise ValueError(f"sign must be +1 or -1, got {sign!r}")
    # u_G = [e_P (m); e_K (n)], y_G = [y_P (n); y_K (m)]
    E = np.vstack([np.eye(m), np.zeros((n, m))])
    F = np.zeros((m + n, n + m))
    F[:m, n:] = sign * np.eye(m)
    F[m:, :n] = np.eye(n)
    H = np.hstack([np.eye(n), np.zeros((n, m))])
    return interconnect_parts([P, K], E, F, H)


def star(upper, lower, n_y: int | None = None, n_u: int | None = None) -> LFT:
    """Redheffer star product: the last ``n_y`` outputs / ``n_u`` inputs of ``upper`` are
    connected to the first ``n_y`` inputs / ``n_u`` outputs of ``lower``.

    Result inputs ``[u1; u3]``, outputs ``[y1; y3]`` where ``u1, y1`` are upper's free channels
    and ``u3, y3`` lower's. Defaults (``n_y = lower.shape[1]``, ``n_u = lower.shape[0]``) absorb
    lower completely: the lower LFT ``Fl(upper, lower) = P11 + P12 K (I - P22 K)^-1 P21``.

    >>> P = np.array([[1.0, 1.0], [1.0, 0.5]])
    >>> float(star(P, 1.0).M22[0, 0])      # 1 + 1*1*(1 - 0.5)^-1*1
    3.0

    Parameters
    ----------
    upper, lower : LFT, Parameter, number or 2-D array
        The two systems.
    n_y : int, optional
        Number of connected outputs of ``upper`` (inputs of ``lower``).
    n_u : int, optional
        Number of connected inputs of ``upper`` (outputs of ``lower``).
    """
    U, L = as_lft(upper), as_lft(lower)
    p, q = U.shape
    p2, q2 = L.shape
    n_y = q2 if n_y is None else int(n_y)
    n_u = p2 if n_u is None else int(n_u)
    if not (0 <= n_y <= min(p, q2) and 0 <= n_u <= min(q, p2)):
        raise ValueError(f"star: cannot connect n_y={n_y}, n_u={n_u} between shapes {U.shape} and "
                         f"{L.shape}")
    u1, y1 = q - n_u, p - n_y
    u3, y3 = q2 - n_y, p2 - n_u
    nuG, nyG = q + q2, p + p2
    # u_G = [u1, u2 (n_u) | v2 (n_y), u3]; y_G = [y1, y2 (n_y) | o2 (n_u), y3]
    E = np.zeros((nuG, u1 + u3))
    E[:u1, :u1] = np.eye(u1)
    E[q + n_y :, u1:] = np.eye(u3)
    F = np.zeros((nuG, nyG))
    F[u1:q, p : p + n_u] = np.eye(n_u)  # u2 <- o2
    F[q : q + n_y, y1:p] = np.eye(n_y)  # v2 <- y2
    H = np.zeros((y1 + y3, nyG))
    H[:y1, :y1] = np.eye(y1)
    H[y1:, p + n_u :] = np.eye(y3)
    return interconnect_parts([U, L], E, F, H)
