"""Private numerics shared by the flutter LFT builders (not public API).

* :func:`state_matrix`: the aeroelastic state matrix of seed 000 Eq. (7) built directly (no LFT).
* :func:`build_plant`: the generalised plant of ``A(delta) = E(delta)^-1 F(delta)`` when ``E`` and
  ``F`` are polynomial in one real scalar per named parameter (sums, no cross products).
* :func:`reduce_blocks`: exact one-parameter reduction (Kalman: controllable and observable part of
  the realisation in ``1/delta_i``) of every block, the others kept as inputs/outputs.
* small polynomial helpers and an ISA troposphere (fallback when ``lft_builders.atmosphere`` has no
  ``isa``).

State ordering everywhere: ``x = [eta, eta_dot, x_1, ..., x_N]`` with the lag states
``x_j = s / (s + beta_j V / b) eta`` (n each), i.e. ``x_j' = eta' - beta_j (V/b) x_j``.
"""

from __future__ import annotations

from math import comb

import numpy as np

# --------------------------------------------------------------------------------------------
# direct state matrix (seed 000 Eq. 7; our k = omega b / V, so B_j = beta_j V / b)
# --------------------------------------------------------------------------------------------


def state_matrix(M, C, K, coeffs, betas, b_m, speed_mps, q_pa):
    """Aeroelastic state matrix ``A`` (nx x nx), nx = n (2 + N), built directly.

    ``M eta'' + C eta' + K eta = q [A0 eta + (b/V) A1 eta' + (b/V)^2 A2 eta'' + sum A_(2+j) x_j]``.
    """
    coeffs = np.asarray(coeffs, dtype=float)
    n = M.shape[0]
    nl = len(betas)
    bv = b_m / speed_mps
    mbar = M - q_pa * bv**2 * coeffs[2]
    cbar = C - q_pa * bv * coeffs[1]
    kbar = K - q_pa * coeffs[0]
    nx = n * (2 + nl)
    A = np.zeros((nx, nx))
    A[:n, n:2 * n] = np.eye(n)
    row = np.hstack([-kbar, -cbar] + [q_pa * coeffs[3 + j] for j in range(nl)])
    A[n:2 * n] = np.linalg.solve(mbar, row)
    for j in range(nl):
        s = slice((2 + j) * n, (3 + j) * n)
        A[s, n:2 * n] = np.eye(n)
        A[s, s] = -betas[j] / bv * np.eye(n)
    return A


# --------------------------------------------------------------------------------------------
# polynomials: arrays of coefficients, axis 0 = power of delta (0, 1, 2, ...)
# --------------------------------------------------------------------------------------------


def poly_mul(a, b):
    """Product of a scalar polynomial ``a`` (1-D) and a (matrix) polynomial ``b`` (axis 0)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    out = np.zeros((a.size + b.shape[0] - 1,) + b.shape[1:])
    for i, ai in enumerate(a):
        if ai != 0:
            out[i:i + b.shape[0]] += ai * b
    return out


def poly_compose_affine(coefs, alpha, beta):
    """``sum_p C_p (alpha + beta delta)^p`` as coefficients in delta."""
    coefs = np.asarray(coefs, dtype=float)
    P = coefs.shape[0] - 1
    out = np.zeros_like(coefs)
    for p in range(P + 1):
        for k in range(p + 1):
            out[k] += comb(p, k) * alpha ** (p - k) * beta**k * coefs[p]
    return out


def poly_eval(coefs, x):
    out = np.zeros(np.asarray(coefs).shape[1:])
    for c in coefs[::-1]:
        out = out * x + c
    return out


# --------------------------------------------------------------------------------------------
# generalised plant of E(theta)^-1 F(theta)
# --------------------------------------------------------------------------------------------


def build_plant(E0, F0, Gu, terms):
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
    dict with a, b_w, b_u, c_z, d_zw, d_zu, sizes (list), names (list)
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


def _orth_krylov(A, B, tol):
    """Orthonormal basis of span[B, AB, A^2 B, ...] (rank decisions relative to the data)."""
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
    """Exact per-block reduction of the plant (in place on a copy). Returns the new plant."""
    p = {k: (v.copy() if isinstance(v, np.ndarray) else list(v)) for k, v in plant.items()}
    for i in range(len(p["sizes"])):
        off = np.concatenate([[0], np.cumsum(p["sizes"])]).astype(int)
        s = np.arange(off[i], off[i + 1])
        o = np.setdiff1d(np.arange(off[-1]), s)
        Ar = p["d_zw"][np.ix_(s, s)]
        Br = np.hstack([p["c_z"][s], p["d_zw"][np.ix_(s, o)], p["d_zu"][s]])
        Cr = np.vstack([p["b_w"][:, s], p["d_zw"][np.ix_(o, s)]])
        V = _orth_krylov(Ar, Br, tol)
        Ar1, Cr1 = V.T @ Ar @ V, Cr @ V
        W = _orth_krylov(Ar1.T, Cr1.T, tol)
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


def closed_a(plant, deltas):
    """``A + Bw D (I - Dzw D)^-1 Cz`` with D = diag(delta_i I) (list of floats in block order)."""
    d = np.concatenate([np.full(s, v, dtype=float) for s, v in zip(plant["sizes"], deltas)])
    if d.size == 0:
        return plant["a"].copy()
    D = np.diag(d)
    return plant["a"] + plant["b_w"] @ D @ np.linalg.solve(np.eye(d.size) - plant["d_zw"] @ D,
                                                           plant["c_z"])


# --------------------------------------------------------------------------------------------
# atmosphere (fallback)
# --------------------------------------------------------------------------------------------

RHO0 = 1.225
KNOT = 0.514444


def isa(altitude_m):
    """(density kg/m^3, speed of sound m/s) of the ISA troposphere (h <= 11 km)."""
    try:
        from lft_builders import atmosphere as _atm

        f = getattr(_atm, "isa", None)
        if f is not None:
            r = f(altitude_m)
            rho = getattr(r, "density_kgm3", None) or getattr(r, "rho_kgm3", None)
            a = getattr(r, "speed_of_sound_mps", None) or getattr(r, "sound_speed_mps", None)
            if rho is not None and a is not None:
                return float(rho), float(a)
    except Exception:  # pragma: no cover - fall back to the formula below
        pass
    h = float(altitude_m)
    if not np.isfinite(h) or h < -1000 or h > 11000:
        raise ValueError(f"altitude_m must be in the ISA troposphere [-1000, 11000] m, got {altitude_m!r}")
    T = 288.15 - 0.0065 * h
    p = 101325.0 * (T / 288.15) ** 5.255877
    rho = p / (287.05287 * T)
    return float(rho), float(np.sqrt(1.4 * 287.05287 * T))
