"""Kernels of the LFT algebra: joint structures, the general interconnection, sums, products,
powers, the inverse and the affine change of the Delta coordinates.

These functions take :class:`mulft.LFT` objects (the operators and the public functions in
:mod:`mulft.interconnect` coerce their operands first) and build every result with the operands'
own class, so this module sits below :mod:`mulft.lft` in the import order. Blocks with the same name
are the same uncertainty: they merge into one repeated block (kinds must agree; full complex blocks
cannot be repeated). The constructions are the standard ones of Zhou, Doyle & Glover, *Robust and
Optimal Control* (1996), Sec. 10.2-10.4.

Examples
--------
>>> from mulft import Parameter
>>> from mulft.lft_algebra import add
>>> a = Parameter("a", 2.0, 1.0, 3.0).to_lft()
>>> add(a, a).multiplicities
{'a': 2}
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence

import numpy as np

from mulft.blocks import BlockStructure
from mulft.loop import IllPosedLFTError, check_invertible, solve_loop

__all__ = ["merge_structures", "interconnect_parts", "block_diagonal", "add", "matmul", "mul",
           "power", "inverse", "affine"]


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


def merge_structures(parts):
    """Joint structure of the stacked parts' Deltas: same-named blocks merged (repeated).

    Parameters
    ----------
    parts : sequence of LFT
        The operands, in stacking order.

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
    params = _merge_parameters(lf.parameters for lf in parts)
    return BlockStructure(blocks), params, pw, pz


def _stack(parts):
    """Block-diagonal stack of LFTs with same-named blocks merged into repeated blocks.

    Returns (M11, M12, M21, M22, structure, parameters) where the outer channels are the
    concatenation of the parts' channels.
    """
    s, params, pw, pz = merge_structures(parts)
    M11 = _blkdiag([lf.M11 for lf in parts])
    M12 = _blkdiag([lf.M12 for lf in parts])
    M21 = _blkdiag([lf.M21 for lf in parts])
    M22 = _blkdiag([lf.M22 for lf in parts])
    return M11[np.ix_(pz, pw)], M12[pz], M21[:, pw], M22, s, params


def _series(a, b):
    """``a @ b`` (value a(Delta) b(Delta)) without any loop solve."""
    s, params, pw, pz = merge_structures([a, b])
    M11 = np.block([[a.M11, a.M12 @ b.M21], [np.zeros((b.M11.shape[0], a.M11.shape[1])), b.M11]])
    M12 = np.vstack([a.M12 @ b.M22, b.M12])
    M21 = np.hstack([a.M21, a.M22 @ b.M21])
    return type(a)(M11[np.ix_(pz, pw)], M12[pz], M21[:, pw], a.M22 @ b.M22, s, params)


def interconnect_parts(parts, E, F, H, J=None):
    """Interconnect the stacked parts G: ``u_G = E u + F y_G``, ``y = H y_G + J u``.

    Parameters
    ----------
    parts : sequence of LFT
        The subsystems; G is their block-diagonal stack (same-named blocks merged).
    E : array_like
        Map of the external inputs ``u`` to the inputs of G.
    F : array_like or None
        Feedback of G's outputs to G's inputs (None: no loop to solve).
    H : array_like
        Map of G's outputs to the external outputs ``y``.
    J : array_like, optional
        Direct feedthrough from ``u`` to ``y``.

    Returns
    -------
    LFT
        The interconnection in the joint Delta of the parts.
    """
    M11, M12, M21, M22, s, params = _stack(parts)
    E = np.asarray(E, dtype=float)
    H = np.asarray(H, dtype=float)
    if F is None:
        XE = E
        XFM21 = np.zeros((M22.shape[1], M21.shape[1]))
    else:
        F = np.asarray(F, dtype=float)
        loop = np.eye(M22.shape[1]) - F @ M22
        XE, XFM21 = solve_loop(loop, [E, F @ M21],
                                "interconnection loop I - F*M22 (nominal loop ill-posed)")
    n11 = M11 + M12 @ XFM21
    n12 = M12 @ XE
    n21 = H @ (M21 + M22 @ XFM21)
    n22 = H @ M22 @ XE
    if J is not None:
        n22 = n22 + J
    return type(parts[0])(n11, n12, n21, n22, s, params)


def _broadcast(a, b):
    if a.shape == b.shape:
        return a, b
    if a.shape == (1, 1):
        return _ones_outer(a, b.shape), b
    if b.shape == (1, 1):
        return a, _ones_outer(b, a.shape)
    raise ValueError(f"LFT shapes {a.shape} and {b.shape} cannot be added (nor broadcast)")


def _ones_outer(s, shape):
    """``s * ones(shape)`` for a 1x1 LFT ``s`` (no extra repetition)."""
    n, m = shape
    return type(s)(
        s.M11, s.M12 @ np.ones((1, m)), np.ones((n, 1)) @ s.M21, s.M22 * np.ones((n, m)),
        s.structure, s.parameters,
    )


def _scalar_times(s, x):
    """Product of the 1x1 LFT ``s`` with the LFT ``x`` (any shape)."""
    n, m = x.shape
    if (n, m) == (1, 1):
        return s @ x
    if x.is_constant:
        # rank factorisation x = L R: s*x = L (s I_r) R, repetition = rank(x)
        u, sv, vh = np.linalg.svd(x.M22, full_matrices=False)
        r = int(np.sum(sv > max(n, m) * np.finfo(float).eps * (sv[0] if sv.size else 0.0)))
        if r == 0:
            return type(x).constant(np.zeros((n, m), dtype=x.M22.dtype))
        L = u[:, :r] * np.sqrt(sv[:r])
        R = np.sqrt(sv[:r])[:, None] * vh[:r]
        return type(x).constant(L) @ block_diagonal([s] * r) @ type(x).constant(R)
    if n <= m:
        return block_diagonal([s] * n) @ x
    return x @ block_diagonal([s] * m)


def add(a, b):
    """``a + b`` (1x1 operands broadcast).

    Parameters
    ----------
    a, b : LFT
        The operands.
    """
    a, b = _broadcast(a, b)
    n, m = a.shape
    I_m, I_n = np.eye(m), np.eye(n)
    return interconnect_parts([a, b], np.vstack([I_m, I_m]), None, np.hstack([I_n, I_n]))


def matmul(a, o):
    """``a @ o`` (constant factors are absorbed without a new loop).

    Parameters
    ----------
    a, o : LFT
        The left and right factor.
    """
    k, k2 = a.shape[1], o.shape[0]
    if k != k2:
        raise ValueError(f"shapes {a.shape} and {o.shape} not aligned for @")
    if o.is_constant:
        return type(a)(a.M11, a.M12 @ o.M22, a.M21, a.M22 @ o.M22, a.structure, a.parameters)
    if a.is_constant:
        return type(o)(o.M11, o.M12, a.M22 @ o.M21, a.M22 @ o.M22, o.structure, o.parameters)
    return _series(a, o)


def mul(a, o):
    """``a * o`` where one operand is a scalar (a number or a 1x1 LFT).

    Parameters
    ----------
    a, o : LFT
        The operands; at least one of them is 1x1.
    """
    if o.is_constant and o.shape == (1, 1):
        c = o.M22[0, 0]
        return type(a)(a.M11, a.M12, c * a.M21, c * a.M22, a.structure, a.parameters)
    if o.shape == (1, 1):
        return _scalar_times(o, a)
    if a.shape == (1, 1):
        return _scalar_times(a, o)
    raise TypeError(
        f"'*' multiplies by scalars (numbers or 1x1 LFTs); shapes {a.shape} and {o.shape}: "
        "use '@' for matrix products"
    )


def power(a, n):
    """``a ** n`` for an integer ``n`` (negative powers through :func:`inverse`).

    Parameters
    ----------
    a : LFT
        A square LFT.
    n : int
        The exponent.
    """
    if not isinstance(n, (numbers.Integral, np.integer)):
        raise TypeError(f"LFT powers must be integers, got {n!r}")
    n = int(n)
    if a.shape[0] != a.shape[1]:
        raise ValueError(f"power of a non-square LFT of shape {a.shape}")
    if n < 0:
        return inverse(a) ** (-n)
    if n == 0:
        return type(a).constant(np.eye(a.shape[0]))
    out = a
    for _ in range(n - 1):
        out = out @ a
    return out


def block_diagonal(parts):
    """Block-diagonal ``diag(parts)`` of LFTs (same-named blocks merged).

    Parameters
    ----------
    parts : sequence of LFT
        The diagonal blocks (at least one).
    """
    E = np.eye(sum(p.shape[1] for p in parts))
    H = np.eye(sum(p.shape[0] for p in parts))
    return interconnect_parts(parts, E, None, H)


def inverse(a):
    """Inverse ``Fu(M, Delta)^-1`` as an LFT in the same Delta (needs an invertible nominal M22).

    Parameters
    ----------
    a : LFT
        A square LFT.

    >>> from mulft import Parameter
    >>> m = Parameter("m", 2.0, 1.0, 3.0).to_lft()
    >>> round(float(inverse(m).evaluate_physical({"m": 1.25})[0, 0]), 12)
    0.8
    """
    if a.shape[0] != a.shape[1]:
        raise ValueError(f"inv needs a square LFT, got shape {a.shape}")
    try:
        check_invertible(a.M22, "nominal value M22")
    except IllPosedLFTError as e:
        raise ValueError(f"inv needs an invertible nominal (Delta = 0) value: {e}") from None
    Di = np.linalg.inv(a.M22)
    return type(a)(a.M11 - a.M12 @ Di @ a.M21, a.M12 @ Di, -Di @ a.M21, Di, a.structure,
                   a.parameters)


def affine(lft, spec: dict):
    """Replace Delta_i -> C_i + r_i Delta_i' (r_i >= 0); r_i == 0 removes block i.

    Parameters
    ----------
    lft : LFT
        The LFT to transform.
    spec : dict
        ``{block name: (C_i, r_i)}`` with ``C_i`` the block's centre value (a scalar or a
        ``rows x cols`` matrix) and ``r_i >= 0`` its radius; unnamed blocks are unchanged.

    With ``w = C z + R_w w'``, ``z' = R_z z``:
    M11' = R_z Y M11 R_w, M12' = R_z Y M12, M21' = M21 (I + C Y M11) R_w,
    M22' = M22 + M21 C Y M12, Y = (I - M11 C)^-1.
    """
    s = lft.structure
    nw, nz = s.shape
    dtype = np.result_type(lft.M11.dtype, lft.M12.dtype, lft.M21.dtype, lft.M22.dtype,
                           *[np.asarray(c).dtype for c, _ in spec.values()])
    C = np.zeros((nw, nz), dtype=dtype)
    rw = np.ones(nw)
    rz = np.ones(nz)
    keep_w = np.ones(nw, dtype=bool)
    keep_z = np.ones(nz, dtype=bool)
    new_blocks = []
    for i, b in enumerate(s.blocks):
        if b.name not in spec:
            new_blocks.append(b)
            continue
        c, r = spec[b.name]
        C[s.row_slice(i), s.col_slice(i)] = b.matrix(c)
        if r == 0:
            keep_w[s.row_slice(i)] = False
            keep_z[s.col_slice(i)] = False
        else:
            rw[s.row_slice(i)] = r
            new_blocks.append(b)
    if np.any(C):
        loop = np.eye(nz) - lft.M11 @ C
        YM11, YM12 = solve_loop(loop, [lft.M11, lft.M12], "I - M11*Delta (ill-posed LFT)")
    else:
        YM11, YM12 = lft.M11, lft.M12
    n11 = (rz[:, None] * YM11 * rw[None, :])[np.ix_(keep_z, keep_w)]
    n12 = (rz[:, None] * YM12)[keep_z]
    n21 = ((lft.M21 + lft.M21 @ C @ YM11) * rw[None, :])[:, keep_w]
    n22 = lft.M22 + lft.M21 @ (C @ YM12)
    params = {}
    for n, p in lft.parameters.items():
        if n not in spec:
            params[n] = p
        elif spec[n][1] != 0:
            c, r = spec[n]
            params[n] = p._reparametrised(float(np.real(c)), r)
    return type(lft)(n11, n12, n21, n22, BlockStructure(new_blocks), params)
