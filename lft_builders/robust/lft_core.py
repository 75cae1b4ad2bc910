"""Numerics shared by the flutter LFT builders: the direct state matrix and polynomial helpers.

* :func:`state_matrix`: the aeroelastic state matrix (Eq. 7 of "Flutter Analysis for the F-16A/B
  in Heavy Store Configuration") built directly (no LFT).
* the generalised plant of ``A(delta) = E(delta)^-1 F(delta)`` and its reduction live in
  :mod:`mulft.descriptor` (generic);
* small polynomial helpers (the atmosphere is :mod:`lft_builders.atmosphere`).

State ordering everywhere: ``x = [eta, eta_dot, x_1, ..., x_N]`` with the lag states
``x_j = s / (s + beta_j V / b) eta`` (n each), i.e. ``x_j' = eta' - beta_j (V/b) x_j``.
"""

from __future__ import annotations

from math import comb

import numpy as np

# --------------------------------------------------------------------------------------------
# direct state matrix (F-16A/B heavy-store paper, Eq. 7; our k = omega b / V, so B_j = beta_j V / b)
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
