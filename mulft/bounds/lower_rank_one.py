"""Exact mixed mu of a rank-one matrix, with the worst perturbation (a closed-form lower bound).

For ``M = u v^H``, ``det(I - M Delta) = 1 - v^H Delta u = 1 - sum_j v_j^H Delta_j u_j`` (``u_j``,
``v_j`` the slices of block ``j``). A repeated scalar block ``delta_j I`` contributes
``delta_j c_j`` with ``c_j = v_j^H u_j``; a full complex block can reach any
``|v_j^H Delta_j u_j| <= ||v_j|| ||u_j||`` with any phase, i.e. it acts as a complex scalar with
``|c_j| = ||v_j|| ||u_j||``. With ``rho = sum_complex |c_j|`` the structured singular value is
the largest real point of the convex set ``{sum_real p_j c_j : |p_j| <= 1} + disc(rho)``, whose
support function gives (Young, "The rank one mixed mu problem and 'Kharitonov-type' analysis",
Automatica 30 (1994) 1899-1911; Chen, Fan & Nett, "Structured singular values and stability
analysis of uncertain polynomials, part 1: the generalized mu", Systems & Control Letters 23
(1994) 53-65)

    mu(M) = min_x  sum_real |Re c_j + x Im c_j| + sqrt(1 + x^2) rho.

:func:`rank_one_mu` evaluates this convex minimum (breakpoints plus a bounded search) and
builds a perturbation of size ``1 / mu`` that makes ``I - M Delta`` singular: real parts from
a bounded least-squares fit of ``sum p_j c_j`` to the target, the complex blocks filling the
remaining residual. The caller verifies it (``mulft.bounds.certificates.verify_lower``).

Examples
--------
>>> import numpy as np
>>> from mulft.blocks import BlockStructure, ComplexScalar, RealScalar
>>> u = np.array([1.0, 1j, 1.0]); v = np.array([1.0, 1.0, 0.5])
>>> st = BlockStructure([RealScalar("a"), RealScalar("b"), ComplexScalar("c")])
>>> m, delta = rank_one_mu(np.outer(u, v.conj()), st)
>>> bool(abs(np.linalg.det(np.eye(3) - np.outer(u, v.conj()) @ delta)) < 1e-9), round(m, 6)
(True, 1.5)
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import lsq_linear, minimize_scalar

__all__ = ["rank_one_factors", "rank_one_mu"]


def rank_one_factors(M, rtol=1e-13):
    """``(u, v)`` with ``M = u v^H`` when ``sigma_2(M) <= rtol sigma_1(M)``, else None.

    Parameters
    ----------
    M : ndarray
    rtol : float
        Relative size of the second singular value accepted as zero.

    Returns
    -------
    (ndarray, ndarray) or None
    """
    M = np.asarray(M, dtype=complex)
    if min(M.shape) == 0:
        return None
    uu, s, vh = np.linalg.svd(M)
    if s[0] == 0 or (s.size > 1 and s[1] > rtol * s[0]):
        return None
    return uu[:, 0] * s[0], vh[0].conj()


def _coefficients(u, v, structure):
    c, real, full = [], [], []
    for i, b in enumerate(structure.blocks):
        vj, uj = v[structure.row_slice(i)], u[structure.col_slice(i)]
        if b.kind == "full":
            c.append(np.linalg.norm(vj) * np.linalg.norm(uj))
        else:
            c.append(np.vdot(vj, uj))
        real.append(b.kind == "real")
        full.append(b.kind == "full")
    return np.array(c, complex), np.array(real), np.array(full)


def _support(x, cr, rho):
    return float(np.abs(cr.real + x * cr.imag).sum() + np.sqrt(1 + x * x) * rho)


def _exact_value(c, real):
    cr, rho = c[real], float(np.abs(c[~real]).sum())
    if cr.size == 0:
        return rho
    if not np.any(cr.imag):
        return float(np.abs(cr.real).sum() + rho)
    nz = cr.imag != 0
    xs = -cr.real[nz] / cr.imag[nz]
    vals = [_support(x, cr, rho) for x in xs]
    best = float(min(vals))
    if rho > 0:  # smooth pieces between breakpoints: minimise around the best breakpoints
        order = np.sort(np.concatenate([xs, [xs.min() - 1e3 * (1 + abs(xs.min())),
                                             xs.max() + 1e3 * (1 + abs(xs.max()))]]))
        for lo, hi in zip(order[:-1], order[1:]):
            r = minimize_scalar(lambda x: _support(x, cr, rho), bounds=(lo, hi), method="bounded",
                                options={"xatol": 1e-14 * max(1.0, abs(lo), abs(hi))})
            best = min(best, float(r.fun))
    return best


def rank_one_mu(M, structure, *, rtol=1e-13):
    """Exact ``mu`` of a rank-one ``M`` and a perturbation of size ``1/mu`` (or None).

    Parameters
    ----------
    M : ndarray, shape ``structure.shape[::-1]``
    structure : BlockStructure
    rtol : float
        Rank-one test (:func:`rank_one_factors`).

    Returns
    -------
    (float, ndarray) or None
        ``(mu, delta)``; ``delta`` is None when ``mu = 0``. None when ``M`` is not rank one.
    """
    f = rank_one_factors(M, rtol)
    if f is None:
        return None
    u, v = f
    c, real, full = _coefficients(u, v, structure)
    mu = _exact_value(c, real)
    if mu <= 0:
        return 0.0, None
    # perturbation of norm 1/mu_used with sum delta_j c_j = 1 (mu_used a hair below mu: slack)
    mu_used = mu * (1 - 1e-11)
    r_idx = np.flatnonzero(real)
    target = np.array([1.0, 0.0])
    if r_idx.size:
        a = np.vstack([c[r_idx].real, c[r_idx].imag])
        sol = lsq_linear(a, target, bounds=(-1 / mu_used, 1 / mu_used), tol=1e-15, lsmr_tol="auto")
        p = np.clip(sol.x, -1 / mu_used, 1 / mu_used)
        rest = 1.0 - complex(np.dot(p, c[r_idx]))
    else:
        p, rest = np.zeros(0), 1.0 + 0j
    cplx = np.flatnonzero(~real)
    rho = float(np.abs(c[cplx]).sum())
    if rho > 0:
        scale = rest / rho  # each complex block contributes |c_j| * scale; |scale| <= 1/mu
    elif abs(rest) > 1e-9:
        return None
    else:
        scale = 0.0
    vals = []
    pi = iter(p)
    for i, b in enumerate(structure.blocks):
        if real[i]:
            vals.append(next(pi) * np.eye(b.rows))
        elif b.kind == "complex":
            cj = c[i]
            d = scale * np.conj(cj) / abs(cj) if abs(cj) > 0 else 0.0
            vals.append(d * np.eye(b.rows, dtype=complex))
        else:
            vj, uj = v[structure.row_slice(i)], u[structure.col_slice(i)]
            nv, nu = np.linalg.norm(vj), np.linalg.norm(uj)
            if nv * nu > 0:
                vals.append(scale * np.outer(vj / nv, uj.conj() / nu))
            else:
                vals.append(np.zeros((b.rows, b.cols), complex))
    return mu, structure.assemble(vals)
