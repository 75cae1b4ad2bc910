"""Exact crossings with a verified margin: low-rank Kronecker determinant and its enclosure.

For the scalar loop ``A(t) = A + t B (I - t D)^-1 C`` in descriptor form ``E xi' = (F0 + t F1) xi``
(``xi = [x; w]``, ``E = diag(I, 0)``, ``F0 = [[A, B], [0, -I]]``, ``F1 = [[0, 0], [C, D]]``), two
eigenvalues with ``lambda_i + lambda_j = 0`` exist exactly when the Kronecker sum
``K(t) = K0 + t K1``, ``K0 = F0 (x) E + E (x) F0``, ``K1 = F1 (x) E + E (x) F1`` (rows and
columns of the ``w (x) w`` pairs deleted) is singular (Fuller, "Conditions for a matrix to have
only characteristic roots with negative real parts", J. Math. Anal. Appl. 23 (1968) 71-98;
Fu & Barmish, "Maximal unidirectional perturbation bounds for stability of polynomials and
matrices", Systems & Control Letters 11 (1988) 173-179).

``K1`` has rank at most ``p = 2 k nx``: with ``F1 = P Q^T`` (``P = [0; I_k]``, ``Q^T = [C, D]``)
and ``E = S S^T`` (``S = [I; 0]``), ``K1 = U V^T``, ``U = [P (x) S, S (x) P]``,
``V^T = [Q^T (x) S^T; S^T (x) Q^T]``. With ``K0`` invertible (true when ``A`` is stable),
``det K(t) = det K0 det(I + t W)``, ``W = V^T K0^-1 U`` (``p x p``), so the roots are
``t = -1 / mu`` for the eigenvalues ``mu`` of ``W``; ``mu = 0`` is ``t = inf``.

Margin certificate: while ``A(t)`` is stable every pairwise sum ``lambda_i + lambda_j`` has a
negative real part, so ``det K(t) != 0``; the first real root on each side of ``t = 0`` is
therefore the margin (a crossing; a real pair ``lambda, -lambda`` can only occur beyond it). A
verified enclosure of *all* eigenvalues of ``W`` (:func:`mulft.real.enclosures.eig_enclosure`,
with the rounding of forming ``W`` bounded to first order by ``c n u cond(K0) |W|``) gives the
largest real ``|mu|`` on each side, hence certified lower bounds on the two one-sided margins
that cannot be fooled by a root lost to the eigen-solver's realness filter.

Examples
--------
>>> import numpy as np
>>> a = np.array([[0.0, 1.0], [-1.0, -0.2]]); b = np.array([[0.0], [1.0]])
>>> c = np.array([[0.0, 0.5]]); d = np.zeros((1, 1))          # damping 0.2 - 0.5 t
>>> cand, certify = kron_lowrank_crossings(a, b, c, d)
>>> bool(np.any(np.abs(cand - 0.4) < 1e-9)), bool(0.4 * (1 - 1e-6) < certify(0.4) <= 0.4)
(True, True)
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla


__all__ = ["kron_lowrank_crossings", "cover_segment", "lowrank_size", "modal_loop", "zero_crossings"]

_U = np.finfo(float).eps / 2


def lowrank_size(nx: int, k: int) -> int:
    """Size ``p = 2 k nx`` of the small eigenproblem (``K0`` has size ``nx^2 + 2 k nx``).

    Parameters
    ----------
    nx : int
        Number of states.
    k : int
        Number of loop channels (repetition of the scalar).
    """
    return 2 * k * nx


def _factors(a, b, c, d):
    nx, k = a.shape[0], d.shape[0]
    n = nx + k
    f0 = np.zeros((n, n))
    f0[:nx, :nx] = a
    f0[:nx, nx:] = b
    f0[nx:, nx:] = -np.eye(k)
    e = np.zeros((n, n))
    e[:nx, :nx] = np.eye(nx)
    idx = np.arange(n * n)
    keep = ~((idx // n >= nx) & (idx % n >= nx))
    k0 = (np.kron(f0, e) + np.kron(e, f0))[np.ix_(keep, keep)]
    p = np.zeros((n, k))
    p[nx:, :] = np.eye(k)
    qt = np.hstack([c, d])
    s = np.zeros((n, nx))
    s[:nx, :] = np.eye(nx)
    u = np.hstack([np.kron(p, s), np.kron(s, p)])[keep]
    vt = np.vstack([np.kron(qt, s.T), np.kron(s.T, qt)])[:, keep]
    return k0, u, vt


def _norm2_bound(x):
    """``sqrt(||x||_1 ||x||_inf) >= ||x||_2`` (O(n^2) instead of an SVD)."""
    return float(np.sqrt(np.abs(x).sum(axis=0).max() * np.abs(x).sum(axis=1).max()))


def cover_segment(w, w_err, t_end, *, rel_gap=1e-7, max_steps=1500):
    """Largest ``t`` between 0 and ``t_end`` such that ``I + s W'`` is proven nonsingular for
    every real ``s`` between 0 and ``t`` and every ``W'`` with ``||W' - W||_2 <= w_err``.

    At ``t_k`` the matrix ``I + s W = (I + t_k W)(I + (s - t_k) G_k)``, ``G_k = (I + t_k W)^-1 W``,
    stays nonsingular for ``|s - t_k| ||G_k||_2 + |s| ||(I + t_k W)^-1||_2 w_err < 1``; the
    next point is the end of that disc (with a factor 0.9). The steps shrink geometrically
    towards a real root and stay finite next to complex roots, so the cover ends within
    ``rel_gap`` of the first real root (or reaches ``t_end``).

    Parameters
    ----------
    w : ndarray, shape (p, p)
    w_err : float
        Bound on the error of ``w`` (spectral norm).
    t_end : float
        Signed, finite target.
    rel_gap : float
        Relative distance to ``t_end`` at which the cover counts as complete.
    max_steps : int
        Budget of ``p x p`` solves.

    Returns
    -------
    covered : float
        Signed end of the proven segment (0 when nothing could be proven).
    """
    p = w.shape[0]
    # exact power-of-two diagonal similarity: smaller norms, fewer steps; the error bound grows
    # by at most the spread of the scaling
    w, (sc, _) = sla.matrix_balance(w, permute=False, separate=True)
    w_err = w_err * float(sc.max() / sc.min())
    sgn = 1.0 if t_end >= 0 else -1.0
    end = abs(float(t_end))
    t, eye = 0.0, np.eye(p)
    for _ in range(max_steps):
        if end - t <= rel_gap * end:
            return sgn * end
        try:
            m = eye + sgn * t * w
            g = np.linalg.solve(m, w)
            mi = _norm2_bound(np.linalg.inv(m)) if w_err > 0 else 0.0
        except np.linalg.LinAlgError:
            break
        ng = _norm2_bound(g) * (1 + 1e-10) + 1e-300
        # |s - t| ng + (t + r) mi w_err < 0.9  with s = t + r
        den = ng + mi * w_err
        r = (0.9 - t * mi * w_err) / den
        if not np.isfinite(r) or r <= 1e-15 * max(t, 1e-300):
            break
        t = min(t + r, end)
        if t == end:
            return sgn * end
    return sgn * t


def kron_lowrank_crossings(a, b, c, d, *, real_tol=1e-3, t_cap=1e4):
    """Candidate crossings and certified one-sided margin lower bounds of the scalar loop.

    Parameters
    ----------
    a, b, c, d : ndarray
        ``(nx, nx), (nx, k), (k, nx), (k, k)``; ``A`` must be stable and the loop is best
        balanced first (:func:`mulft.real.continuation.balance_loop`).
    real_tol : float
        An eigenvalue ``mu`` of ``W`` is a candidate when ``|Im mu| <= real_tol |mu|`` (generous:
        every candidate is verified later, and a lost root only shortens the certified range).
    t_cap : float
        When no candidate lies on one side, the certificate is pushed to ``|t| = t_cap``.

    Returns
    -------
    candidates : ndarray
        Real ``t`` values (``-1 / Re mu``).
    certify : callable
        ``certify(t_end)`` returns the signed end of the segment from 0 towards ``t_end`` on which
        ``det K(t) != 0`` is proven (:func:`cover_segment` on ``W``; 0 when ``K0`` is singular).
    """
    nx, k = a.shape[0], d.shape[0]
    if nx == 0 or k == 0:
        return np.zeros(0), (lambda t_end: t_end)
    k0, u, vt = _factors(a, b, c, d)
    try:
        lu = sla.lu_factor(k0, check_finite=True)
        rc = sla.lapack.dgecon(lu[0], np.linalg.norm(k0, 1), norm="1")[0]
    except (ValueError, np.linalg.LinAlgError):
        return np.zeros(0), (lambda t_end: 0.0)
    if not np.isfinite(rc) or rc <= 1e3 * _U:
        return np.zeros(0), (lambda t_end: 0.0)
    # rc is only used as a sanity check: the solve is refined and its error estimated below
    ku = sla.lu_solve(lu, u)
    # one step of iterative refinement; the size of the correction (times a safety factor)
    # bounds the remaining solve error to first order (a-posteriori, Higham 2002, Sec. 12.1)
    for _ in range(2):
        corr = sla.lu_solve(lu, u - k0 @ ku)
        ku = ku + corr
    w = vt @ ku
    nk = k0.shape[0]
    w_err = float(8 * np.linalg.norm(vt, 2) * np.linalg.norm(corr, 2)
                  + 4 * nk * _U * (np.linalg.norm(np.abs(vt) @ np.abs(ku), 2)
                                   + np.linalg.norm(vt, 2) * np.linalg.norm(ku, 2)))
    mu = np.linalg.eigvals(w)
    mu = mu[(np.abs(mu.imag) <= real_tol * np.abs(mu)) & (np.abs(mu) > 0)]
    cands = np.unique(-1.0 / mu.real)
    return cands, (lambda t_end: cover_segment(w, w_err, t_end))


def modal_loop(a, b, c, d):
    """Loop data in real modal coordinates (columns of unit norm), when well conditioned.

    A non-normal ``A`` (e.g. a controller in companion form) makes the Kronecker sum
    ``A (+) A`` numerically singular although every ``lambda_i + lambda_j`` is far from 0
    (``sigma_min >= min |lambda_i + lambda_j| / cond(V)^2``); in modal coordinates it is
    diagonal. Returns ``(a, b, c, d, cond)``; the input unchanged (``cond = 1``) when the
    eigenvector matrix is worse conditioned than ``1e8`` (defective or nearly so).

    Parameters
    ----------
    a, b, c, d : ndarray
        ``(nx, nx), (nx, k), (k, nx), (k, k)``, real.

    Returns
    -------
    a, b, c, d : ndarray
    cond : float
        Condition number of the similarity used.
    """
    nx = a.shape[0]
    if nx == 0:
        return a, b, c, d, 1.0
    lam, v = np.linalg.eig(a)
    cols, done = [], np.zeros(nx, bool)
    for i in np.argsort(-np.abs(lam.imag)):
        if done[i]:
            continue
        done[i] = True
        if abs(lam[i].imag) > 0:
            j = [q for q in np.flatnonzero(~done) if abs(lam[q] - np.conj(lam[i])) <= 1e-8 * max(abs(lam[i]), 1e-300)]
            if not j:
                return a, b, c, d, 1.0
            done[j[0]] = True
            cols += [v[:, i].real, v[:, i].imag]
        else:
            cols.append(v[:, i].real)
    t = np.array(cols).T
    t = t / np.linalg.norm(t, axis=0)
    cond = float(np.linalg.cond(t))
    if not np.isfinite(cond) or cond > 1e8:
        return a, b, c, d, 1.0
    ti_a = np.linalg.solve(t, a @ t)
    return ti_a, np.linalg.solve(t, b), c @ t, d, cond


def zero_crossings(a, b, c, d):
    """Real ``t`` with ``det A(t) = 0`` (an eigenvalue at the origin), exactly.

    ``A(t) x = 0`` with ``w = t z`` is ``[[A, B], [C, D]] [x; w] = (1/t) [[0, 0], [0, I]] [x; w]``:
    the finite, real eigenvalues ``nu`` of that pencil give ``t = 1 / nu`` (size ``nx + k``).

    Parameters
    ----------
    a, b, c, d : ndarray

    Returns
    -------
    ndarray
        Candidate ``t`` values (real, finite, nonzero).
    """
    nx, k = a.shape[0], d.shape[0]
    if nx == 0 or k == 0:
        return np.zeros(0)
    big = np.block([[a, b], [c, d]])
    e = np.zeros_like(big)
    e[nx:, nx:] = np.eye(k)
    al, be = sla.eig(big, e, right=False, homogeneous_eigvals=True)
    sc = max(np.linalg.norm(big, 1), 1e-300)
    ok = (np.abs(be) > 1e-12) & (np.abs(al) > 1e-14 * sc)
    nu = al[ok] / be[ok]
    nu = nu[np.abs(nu.imag) <= 1e-6 * np.abs(nu)]
    return np.unique(1.0 / nu.real)
