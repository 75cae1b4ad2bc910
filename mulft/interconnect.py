"""Interconnection algebra of upper LFTs: stacking, products, inverse, feedback, star product.

Every operation here builds a new :class:`mulft.LFT` in the JOINT Delta of its operands. Blocks with
the same name are the same uncertainty: they merge into one repeated block (kinds must agree; full
complex blocks cannot be repeated). The LFT operators ``+ - @ * / **`` (see :class:`mulft.LFT`)
delegate to the private kernels below; the public functions are :func:`hstack`, :func:`vstack`,
:func:`block_diag`, :func:`inv`, :func:`feedback` and the Redheffer :func:`star` product.

All of them take anything :func:`mulft.as_lft` accepts (numbers, 2-D arrays, Parameters, LFTs) and
are re-exported by :mod:`mulft.lft` and the package top level.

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
from collections.abc import Sequence

import numpy as np

from mulft.blocks import BlockStructure
from mulft.lft import LFT, IllPosedLFTError, _check_invertible, _solve_loop, as_lft

__all__ = [
    "star",
    "hstack",
    "vstack",
    "block_diag",
    "inv",
    "feedback",
]


# --------------------------------------------------------------------------------------------
# merging of structures and the general interconnection
# --------------------------------------------------------------------------------------------
def _blkdiag(mats: Sequence[np.ndarray]) -> np.ndarray:
    rows = sum(m.shape[0] for m in mats)
    cols = sum(m.shape[1] for m in mats)
    dtype = np.result_type(float, *[m.dtype for m in mats]) if mats else float
    out = np.zeros((rows, cols), dtype=dtype)
    r = c = 0
    for m in mats:
        out[r : r + m.shape[0], c : c + m.shape[1]] = m
        r += m.shape[0]
        c += m.shape[1]
    return out


def _merge_parameters(dicts) -> dict:
    out: dict = {}
    for d in dicts:
        for name, p in d.items():
            if name in out and out[name] != p:
                raise ValueError(
                    f"two different Parameters are both named {name!r}: {out[name]!r} and {p!r}"
                )
            out[name] = p
    return out


def _merge(parts: Sequence[LFT]):
    """Joint structure of the stacked parts' Deltas: same-named blocks merged (repeated).

    Returns (structure, parameters, pw, pz): the merged structure's w (z) channel k is channel
    ``pw[k]`` (``pz[k]``) of the concatenated channels of the parts.
    """
    groups: dict[str, list] = {}
    w0 = z0 = 0
    for lf in parts:
        s = lf.structure
        for i, b in enumerate(s.blocks):
            ws = s.row_slice(i)
            zs = s.col_slice(i)
            groups.setdefault(b.name, []).append(
                (b, range(w0 + ws.start, w0 + ws.stop), range(z0 + zs.start, z0 + zs.stop))
            )
        w0 += s.shape[0]
        z0 += s.shape[1]
    blocks, pw, pz = [], [], []
    for name, entries in groups.items():
        kinds = {e[0].kind for e in entries}
        if len(kinds) > 1:
            raise ValueError(
                f"block {name!r} appears with different kinds {sorted(kinds)}; same-named blocks "
                "must be the same kind of uncertainty"
            )
        b0 = entries[0][0]
        if not b0.is_scalar and len(entries) > 1:
            raise ValueError(
                f"full complex block {name!r} appears in more than one operand; a full block "
                "cannot be repeated (give the copies different names)"
            )
        blocks.append(b0.with_size(sum(e[0].rows for e in entries)) if b0.is_scalar else b0)
        for _, wr, zr in entries:
            pw.extend(wr)
            pz.extend(zr)
    pw = np.asarray(pw, dtype=int)
    pz = np.asarray(pz, dtype=int)
    params = _merge_parameters(lf._parameters for lf in parts)
    return BlockStructure(blocks), params, pw, pz


def _stack(parts: Sequence[LFT]):
    """Block-diagonal stack of LFTs with same-named blocks merged into repeated blocks.

    Returns (M11, M12, M21, M22, structure, parameters) where the outer channels are the
    concatenation of the parts' channels.
    """
    s, params, pw, pz = _merge(parts)
    M11 = _blkdiag([lf.M11 for lf in parts])
    M12 = _blkdiag([lf.M12 for lf in parts])
    M21 = _blkdiag([lf.M21 for lf in parts])
    M22 = _blkdiag([lf.M22 for lf in parts])
    return M11[np.ix_(pz, pw)], M12[pz], M21[:, pw], M22, s, params


def _series(a: LFT, b: LFT) -> LFT:
    """``a @ b`` (value a(Delta) b(Delta)) without any loop solve."""
    s, params, pw, pz = _merge([a, b])
    M11 = np.block([[a.M11, a.M12 @ b.M21], [np.zeros((b.M11.shape[0], a.M11.shape[1])), b.M11]])
    M12 = np.vstack([a.M12 @ b.M22, b.M12])
    M21 = np.hstack([a.M21, a.M22 @ b.M21])
    return LFT(M11[np.ix_(pz, pw)], M12[pz], M21[:, pw], a.M22 @ b.M22, s, params)


def _interconnect(parts, E, F, H, J=None) -> LFT:
    """Interconnect the stacked parts G: ``u_G = E u + F y_G``, ``y = H y_G + J u``."""
    M11, M12, M21, M22, s, params = _stack(parts)
    E = np.asarray(E, dtype=float)
    H = np.asarray(H, dtype=float)
    if F is None:
        XE = E
        XFM21 = np.zeros((M22.shape[1], M21.shape[1]))
    else:
        F = np.asarray(F, dtype=float)
        loop = np.eye(M22.shape[1]) - F @ M22
        XE, XFM21 = _solve_loop(loop, [E, F @ M21],
                                "interconnection loop I - F*M22 (nominal loop ill-posed)")
    n11 = M11 + M12 @ XFM21
    n12 = M12 @ XE
    n21 = H @ (M21 + M22 @ XFM21)
    n22 = H @ M22 @ XE
    if J is not None:
        n22 = n22 + J
    return LFT(n11, n12, n21, n22, s, params)


# --------------------------------------------------------------------------------------------
# kernels of the LFT operators (the methods of LFT coerce the operands, then call these)
# --------------------------------------------------------------------------------------------
def _broadcast(a: LFT, b: LFT) -> tuple[LFT, LFT]:
    if a.shape == b.shape:
        return a, b
    if a.shape == (1, 1):
        return _ones_outer(a, b.shape), b
    if b.shape == (1, 1):
        return a, _ones_outer(b, a.shape)
    raise ValueError(f"LFT shapes {a.shape} and {b.shape} cannot be added (nor broadcast)")


def _ones_outer(s: LFT, shape) -> LFT:
    """``s * ones(shape)`` for a 1x1 LFT ``s`` (no extra repetition)."""
    n, m = shape
    return LFT(
        s.M11, s.M12 @ np.ones((1, m)), np.ones((n, 1)) @ s.M21, s.M22 * np.ones((n, m)),
        s.structure, s._parameters,
    )


def _scalar_times(s: LFT, x: LFT) -> LFT:
    """Product of the 1x1 LFT ``s`` with the LFT ``x`` (any shape)."""
    n, m = x.shape
    if (n, m) == (1, 1):
        return s @ x
    if x.is_constant:
        # rank factorisation x = L R: s*x = L (s I_r) R, repetition = rank(x)
        u, sv, vh = np.linalg.svd(x.M22, full_matrices=False)
        r = int(np.sum(sv > max(n, m) * np.finfo(float).eps * (sv[0] if sv.size else 0.0)))
        if r == 0:
            return LFT.constant(np.zeros((n, m), dtype=x.M22.dtype))
        L = u[:, :r] * np.sqrt(sv[:r])
        R = np.sqrt(sv[:r])[:, None] * vh[:r]
        return LFT.constant(L) @ block_diag(*([s] * r)) @ LFT.constant(R)
    if n <= m:
        return block_diag(*([s] * n)) @ x
    return x @ block_diag(*([s] * m))


def _add(a: LFT, b: LFT) -> LFT:
    """``a + b`` (1x1 operands broadcast)."""
    a, b = _broadcast(a, b)
    n, m = a.shape
    I_m, I_n = np.eye(m), np.eye(n)
    return _interconnect([a, b], np.vstack([I_m, I_m]), None, np.hstack([I_n, I_n]))


def _matmul(a: LFT, o: LFT) -> LFT:
    """``a @ o``."""
    k, k2 = a.shape[1], o.shape[0]
    if k != k2:
        raise ValueError(f"shapes {a.shape} and {o.shape} not aligned for @")
    if o.is_constant:
        return LFT(a.M11, a.M12 @ o.M22, a.M21, a.M22 @ o.M22, a.structure, a._parameters)
    if a.is_constant:
        return LFT(o.M11, o.M12, a.M22 @ o.M21, a.M22 @ o.M22, o.structure, o._parameters)
    return _series(a, o)


def _mul(a: LFT, o: LFT) -> LFT:
    """``a * o`` where one operand is a scalar (a number or a 1x1 LFT)."""
    if o.is_constant and o.shape == (1, 1):
        c = o.M22[0, 0]
        return LFT(a.M11, a.M12, c * a.M21, c * a.M22, a.structure, a._parameters)
    if o.shape == (1, 1):
        return _scalar_times(o, a)
    if a.shape == (1, 1):
        return _scalar_times(a, o)
    raise TypeError(
        f"'*' multiplies by scalars (numbers or 1x1 LFTs); shapes {a.shape} and {o.shape}: "
        "use '@' for matrix products"
    )


def _power(a: LFT, n) -> LFT:
    """``a ** n`` for an integer ``n`` (negative powers through :func:`inv`)."""
    if not isinstance(n, (numbers.Integral, np.integer)):
        raise TypeError(f"LFT powers must be integers, got {n!r}")
    n = int(n)
    if a.shape[0] != a.shape[1]:
        raise ValueError(f"power of a non-square LFT of shape {a.shape}")
    if n < 0:
        return inv(a) ** (-n)
    if n == 0:
        return LFT.constant(np.eye(a.shape[0]))
    out = a
    for _ in range(n - 1):
        out = out @ a
    return out


# --------------------------------------------------------------------------------------------
# public functions
# --------------------------------------------------------------------------------------------
def inv(a) -> LFT:
    """Inverse ``Fu(M, Delta)^-1`` as an LFT in the same Delta (needs an invertible nominal M22).

    >>> from mulft import Parameter
    >>> m = Parameter("m", 2.0, 1.0, 3.0)
    >>> round(float(inv(m).evaluate_physical({"m": 1.25})[0, 0]), 12)
    0.8
    """
    a = as_lft(a)
    if a.shape[0] != a.shape[1]:
        raise ValueError(f"inv needs a square LFT, got shape {a.shape}")
    try:
        _check_invertible(a.M22, "nominal value M22")
    except IllPosedLFTError as e:
        raise ValueError(f"inv needs an invertible nominal (Delta = 0) value: {e}") from None
    Di = np.linalg.inv(a.M22)
    return LFT(a.M11 - a.M12 @ Di @ a.M21, a.M12 @ Di, -Di @ a.M21, Di, a.structure,
               a._parameters)


def hstack(items) -> LFT:
    """``[A, B, ...]`` side by side (equal row counts).

    >>> hstack([np.eye(2), np.zeros((2, 1))]).shape
    (2, 3)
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
    return _interconnect(parts, E, None, H)


def vstack(items) -> LFT:
    """``[A; B; ...]`` on top of each other (equal column counts).

    >>> vstack([np.eye(2), np.ones((1, 2))]).shape
    (3, 2)
    """
    parts = [as_lft(x) for x in items]
    if not parts:
        raise ValueError("vstack needs at least one item")
    m = parts[0].shape[1]
    if any(p.shape[1] != m for p in parts):
        raise ValueError(f"vstack needs equal column counts; shapes {[p.shape for p in parts]}")
    E = np.vstack([np.eye(m)] * len(parts))
    H = np.eye(sum(p.shape[0] for p in parts))
    return _interconnect(parts, E, None, H)


def block_diag(*items) -> LFT:
    """Block-diagonal ``diag(A, B, ...)``.

    >>> block_diag(np.eye(2), 3.0).shape
    (3, 3)
    """
    parts = [as_lft(x) for x in items]
    if not parts:
        raise ValueError("block_diag needs at least one item")
    E = np.eye(sum(p.shape[1] for p in parts))
    H = np.eye(sum(p.shape[0] for p in parts))
    return _interconnect(parts, E, None, H)


def feedback(P, K=None, sign: int = -1) -> LFT:
    """Closed loop ``y = P e``, ``e = r + sign*K y``: ``(I - sign P K)^-1 P`` from r to y.

    ``K`` defaults to the identity (unity feedback); a number means ``K * I``.

    >>> from mulft import Parameter
    >>> g = Parameter("g", 2.0, 1.0, 3.0)
    >>> round(float(feedback(g, 1.0).evaluate_physical({"g": 3.0})[0, 0]), 12)   # 3 / (1 + 3)
    0.75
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
    return _interconnect([P, K], E, F, H)


def star(upper, lower, n_y: int | None = None, n_u: int | None = None) -> LFT:
    """Redheffer star product: the last ``n_y`` outputs / ``n_u`` inputs of ``upper`` are
    connected to the first ``n_y`` inputs / ``n_u`` outputs of ``lower``.

    Result inputs ``[u1; u3]``, outputs ``[y1; y3]`` where ``u1, y1`` are upper's free channels
    and ``u3, y3`` lower's. Defaults (``n_y = lower.shape[1]``, ``n_u = lower.shape[0]``) absorb
    lower completely: the lower LFT ``Fl(upper, lower) = P11 + P12 K (I - P22 K)^-1 P21``.

    >>> P = np.array([[1.0, 1.0], [1.0, 0.5]])
    >>> float(star(P, 1.0).M22[0, 0])      # 1 + 1*1*(1 - 0.5)^-1*1
    3.0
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
    return _interconnect([U, L], E, F, H)
