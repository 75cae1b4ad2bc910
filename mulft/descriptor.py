"""Descriptor models with polynomial parameter dependence as uncertain plants.

For ``E(theta) x' = F(theta) x + Gu u`` with ``E`` and ``F`` polynomial in one real scalar per
named parameter (sums of powers, no cross products), :func:`descriptor_plant` builds the loop form
``x' = A x + Bw w + Bu u``, ``z = Cz x + Dzw w + Dzu u``, ``w = Delta z`` exactly: each power of
``delta_i`` is one more copy of the block, and the ``E(theta)^-1`` is absorbed into the loop through
the ``x'`` feedthrough (Lind & Brenner, *Robust Aeroservoelastic Stability Analysis*, 1999,
Ch. 6; Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, Sec. 10.2).
:func:`reduce_blocks` then removes the uncontrollable / unobservable copies of every block.

The per-block reduction is the classical one-parameter Kalman reduction with the other blocks'
channels as external inputs and outputs; :func:`mulft.reduce` does the joint (n-D) reduction of an
:class:`mulft.LFT` with a balancing step, which can give different (equally exact) coordinates.

Examples
--------
>>> import numpy as np
>>> E0, F0, Gu = np.eye(1), -np.eye(1), np.zeros((1, 0))
>>> p = descriptor_plant(E0, F0, Gu, [("k", None, np.array([[[0.5]]]))])   # x' = (-1 + 0.5 k) x
>>> p["sizes"], float(descriptor_closed_a(p, [1.0])[0, 0])
([1], -0.5)
"""

from __future__ import annotations

import numpy as np

__all__ = ["descriptor_plant", "reduce_blocks", "descriptor_closed_a", "krylov_basis"]


def descriptor_plant(E0, F0, Gu, terms):
    """Plant blocks for ``x' = E(theta)^-1 (F(theta) x + Gu u)``.

    Parameters
    ----------
    E0, F0 : (nx, nx) arrays
        Values at theta = 0 (all normalised parameters at their range centres); E0 invertible.
    Gu : (nx, nu)
    terms : list of (name, dE, dF)
        ``dE``, ``dF``: arrays (P, nx, nx) with the coefficients of delta^1 .. delta^P (either may
        be ``None``). One entry per named parameter (each a repeated real scalar).

    Returns
    -------
    dict
        ``a, b_w, b_u, c_z, d_zw, d_zu`` (arrays), ``sizes`` and ``names`` (lists, one entry per
        block).
    """
    nx = E0.shape[0]
    nu = Gu.shape[1]
    einv = np.linalg.inv(E0)
    a = einv @ F0
    bu = einv @ Gu
    H11s, H12s, H21s, names = [], [], [], []
    for name, dE, dF in terms:
        P = max(0 if dE is None else len(dE), 0 if dF is None else len(dF))
        G = np.zeros((P, nx, 2 * nx))
        if dF is not None:
            G[: len(dF), :, :nx] = dF
        if dE is not None:
            G[: len(dE), :, nx:] = -np.asarray(dE)
        rows = np.flatnonzero(np.any(G != 0, axis=(0, 2)))
        m = rows.size
        if m == 0 or P == 0:
            raise ValueError(f"parameter {name!r} has no effect on the model (all its terms are zero)")
        r = P * m
        H11 = np.zeros((r, r))
        for p in range(P - 1):
            H11[p * m:(p + 1) * m, (p + 1) * m:(p + 2) * m] = np.eye(m)
        H12 = np.concatenate([G[p][rows] for p in range(P)], axis=0)
        H21 = np.zeros((nx, r))
        H21[rows, np.arange(m)] = 1.0
        H11s.append(H11)
        H12s.append(H12)
        H21s.append(H21)
        names.append(name)
    sizes = [h.shape[0] for h in H11s]
    nw = int(sum(sizes))
    b_w = einv @ np.hstack(H21s) if nw else np.zeros((nx, 0))
    c_z = np.zeros((nw, nx))
    d_zw = np.zeros((nw, nw))
    d_zu = np.zeros((nw, nu))
    off = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    for i, (H11, H12) in enumerate(zip(H11s, H12s)):
        s = slice(off[i], off[i + 1])
        hx, hd = H12[:, :nx], H12[:, nx:]
        c_z[s] = hx + hd @ a
        d_zw[s] = hd @ b_w
        d_zw[s, s] += H11
        d_zu[s] = hd @ bu
    return {"a": a, "b_w": b_w, "b_u": bu, "c_z": c_z, "d_zw": d_zw, "d_zu": d_zu,
            "sizes": sizes, "names": names}


def krylov_basis(A, B, tol):
    """Orthonormal basis of span[B, AB, A^2 B, ...] (rank decisions relative to the data).

    Parameters
    ----------
    A : ndarray, shape (r, r)
        The matrix.
    B : ndarray, shape (r, k)
        Starting block (columns normalised first).
    tol : float
        Relative rank tolerance.
    """
    r = A.shape[0]
    if B.size == 0 or r == 0:
        return np.zeros((r, 0))
    bn = np.linalg.norm(B, axis=0)
    B = B[:, bn > 0] / bn[bn > 0]
    if B.shape[1] == 0:
        return np.zeros((r, 0))
    U, s, _ = np.linalg.svd(B, full_matrices=False)
    V = U[:, s > tol * s[0]]
    new = V
    anorm = max(np.linalg.norm(A, 2), 1e-300)
    while new.shape[1] and V.shape[1] < r:
        W = A @ new / anorm
        for _ in range(2):
            W = W - V @ (V.T @ W)
        U, s, _ = np.linalg.svd(W, full_matrices=False)
        keep = s > tol
        if not np.any(keep):
            break
        new = U[:, keep]
        new = new - V @ (V.T @ new)
        new, _ = np.linalg.qr(new)
        V = np.hstack([V, new])
    return V


def reduce_blocks(plant, tol=1e-11):
    """Exact per-block reduction of the plant (on a copy). Returns the new plant.

    Each block is reduced separately (Kalman: the controllable, then observable part of its
    realisation in ``1/delta_i``), the other blocks and the control inputs kept as external
    channels: the classical one-parameter minimal realisation (Kalman, Ho & Narendra (1963)).

    Parameters
    ----------
    plant : dict
        A plant of :func:`descriptor_plant`.
    tol : float
        Relative rank tolerance of the Krylov bases.
    """
    p = {k: (v.copy() if isinstance(v, np.ndarray) else list(v)) for k, v in plant.items()}
    for i in range(len(p["sizes"])):
        off = np.concatenate([[0], np.cumsum(p["sizes"])]).astype(int)
        s = np.arange(off[i], off[i + 1])
        o = np.setdiff1d(np.arange(off[-1]), s)
        Ar = p["d_zw"][np.ix_(s, s)]
        Br = np.hstack([p["c_z"][s], p["d_zw"][np.ix_(s, o)], p["d_zu"][s]])
        Cr = np.vstack([p["b_w"][:, s], p["d_zw"][np.ix_(o, s)]])
        V = krylov_basis(Ar, Br, tol)
        Ar1, Cr1 = V.T @ Ar @ V, Cr @ V
        W = krylov_basis(Ar1.T, Cr1.T, tol)
        R = V @ W
        if R.shape[1] == s.size:
            continue
        new_s = R.shape[1]
        nw = off[-1]
        T = np.zeros((nw, nw - s.size + new_s))
        T[: off[i], : off[i]] = np.eye(off[i])
        T[np.ix_(s, np.arange(off[i], off[i] + new_s))] = R
        rest = np.arange(off[i + 1], nw)
        T[rest, off[i] + new_s + np.arange(rest.size)] = 1.0
        p["d_zw"] = T.T @ p["d_zw"] @ T
        p["c_z"] = T.T @ p["c_z"]
        p["d_zu"] = T.T @ p["d_zu"]
        p["b_w"] = p["b_w"] @ T
        p["sizes"][i] = new_s
    return p


def descriptor_closed_a(plant, deltas):
    """``A + Bw D (I - Dzw D)^-1 Cz`` with D = diag(delta_i I) (list of floats in block order).

    Parameters
    ----------
    plant : dict
        A plant of :func:`descriptor_plant` (or :func:`reduce_blocks`).
    deltas : sequence of float
        Normalised value of each block, in the order of ``plant["names"]``.
    """
    d = np.concatenate([np.full(s, v, dtype=float) for s, v in zip(plant["sizes"], deltas)])
    if d.size == 0:
        return plant["a"].copy()
    D = np.diag(d)
    return plant["a"] + plant["b_w"] @ D @ np.linalg.solve(np.eye(d.size) - plant["d_zw"] @ D,
                                                           plant["c_z"])
