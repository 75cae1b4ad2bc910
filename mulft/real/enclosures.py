"""Verified eigenvalue enclosures and a scale-free stability test.

:func:`eig_enclosure` returns discs whose union contains every eigenvalue of a square matrix
``M`` (a-posteriori Bauer-Fike / Gershgorin bound): with computed eigenpairs ``M X ~ X Lambda``
and ``Y ~ X^-1``, ``spec M = spec(Lambda + X^-1 R)``, ``R = M X - X Lambda``, and
``X^-1 = (Y X)^-1 Y``; when ``rho = ||I - Y X||_inf < 1`` the Gershgorin discs of
``Lambda + X^-1 R`` are centred at ``lambda_i`` with radii bounded by ``r + |E| (I - |E|)^-1 r``,
``r`` the row sums of ``|Y| |R|``, ``E = I - Y X`` (Neumann series, row by row). Rounding in forming ``R`` and
``I - Y X`` is covered by the a-priori bounds ``|fl(AB) - AB| <= gamma_n |A| |B|``,
``gamma_n = n u / (1 - n u)`` (Higham, *Accuracy and Stability of Numerical Algorithms*, 2002,
Sec. 3.5), inflated for complex arithmetic; see Rump, "Verification methods: rigorous results
using floating-point arithmetic", Acta Numerica 19 (2010) 287-449, for the method family. A
union of ``k`` discs disjoint from the others holds exactly ``k`` eigenvalues.

:func:`stability_verdict` applies it to a *balanced* copy of ``A`` (an exact power-of-two
diagonal similarity), so the test does not depend on the state coordinates: an absolute
threshold such as ``Re lambda < -1e-12 ||A||`` calls a damped oscillator unstable once its
states are scaled by ``1e13``; the enclosure does not.

Examples
--------
>>> import numpy as np
>>> a = np.array([[0.0, 1e13], [-1e-13, -1.0]])   # [[0, 1], [-1, -1]] after diag(1, 1e13)
>>> stability_verdict(a)[0]
True
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["eig_enclosure", "stability_verdict", "lyapunov_stable", "balance"]

_U = np.finfo(float).eps / 2


def _gamma(n: int) -> float:
    return 4.0 * n * _U / (1.0 - n * _U)  # factor 4: complex products and sums


def eig_enclosure(m, data_err=None):
    """Discs ``|z - centre_i| <= radius_i`` whose union contains every eigenvalue of ``m``.

    Parameters
    ----------
    m : array_like, shape (n, n)
        Real or complex matrix.
    data_err : array_like, shape (n, n), optional
        Elementwise bound on the difference between ``m`` and the exact matrix of interest
        (for a matrix formed in floating point); it is added to the residual.

    Returns
    -------
    centres : ndarray of complex, shape (n,)
    radii : ndarray of float, shape (n,)
        ``inf`` when the eigenvector matrix is numerically singular (defective or clustered
        eigenvalues): no enclosure, the caller must treat the result as unknown.

    Examples
    --------
    >>> c, r = eig_enclosure(np.diag([1.0, 2.0]))
    >>> bool(np.all(r < 1e-14))
    True
    """
    m = np.asarray(m)
    n = m.shape[0]
    if n == 0:
        return np.zeros(0, complex), np.zeros(0)
    if not np.all(np.isfinite(m)):
        return np.full(n, np.nan + 0j), np.full(n, np.inf)
    lam, x = np.linalg.eig(m)
    inf = np.full(n, np.inf)
    if not (np.all(np.isfinite(lam)) and np.all(np.isfinite(x))):
        return lam, inf
    try:
        y = np.linalg.inv(x)
    except np.linalg.LinAlgError:
        return lam, inf
    g = _gamma(n + 2)
    ax, ay, al = np.abs(x), np.abs(y), np.abs(lam)
    r = m @ x - x * lam
    rb = np.abs(r) + g * (np.abs(m) @ ax + ax * al)
    if data_err is not None:
        rb = rb + np.asarray(data_err, float) @ ax
    rows = (ay @ rb).sum(axis=1) * (1 + g) ** 2
    e = np.abs(np.eye(n) - y @ x) + g * (ay @ ax + np.eye(n))
    rho = float(e.sum(axis=1).max() * (1 + g))
    if not np.isfinite(rho) or rho >= 0.5:
        return lam, inf
    # |X^-1 R| <= (I + |F|) |Y R| with |F| <= |E| (I - |E|)^-1 (Neumann series, row-local: an
    # ill-conditioned eigenvector only widens the discs it is coupled to through E = I - Y X)
    # z* = (I - |E|)^-1 rows by the monotone iteration z_{j+1} = rows + e z_j (z_j <= z*), plus
    # the remainder ||z* - z_j||_inf <= rho^(j+1) ||rows||_inf / (1 - rho)
    z, j = rows.copy(), 0
    while j < 80:
        j += 1
        z_new = rows + e @ z
        done = np.all(z_new <= z * (1 + 1e-14))
        z = z_new
        if done:
            break
    z = z * (1 + 4 * g) + rho ** (j + 1) / (1 - rho) * rows.max()
    rad = rows + e @ z
    return lam, rad * (1 + 4 * g)


def _components(c, r):
    """Connected components (lists of indices) of the union of discs (c_i, r_i)."""
    n = c.size
    parent = list(range(n))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    d = np.abs(c[:, None] - c[None, :]) <= r[:, None] + r[None, :]
    for i, j in zip(*np.nonzero(np.triu(d, 1))):
        parent[find(i)] = find(j)
    comp = {}
    for i in range(n):
        comp.setdefault(find(i), []).append(i)
    return list(comp.values())


def balance(a):
    """``(A_bal, s)``: ``A_bal = diag(s)^-1 A diag(s)`` (powers of two, so exact; no permutation).

    Parameters
    ----------
    a : array_like, shape (n, n)

    Returns
    -------
    a_bal : ndarray
    s : ndarray, shape (n,)
    """
    a = np.asarray(a)
    if a.shape[0] == 0:
        return a, np.ones(0)
    ab, (s, _) = sla.matrix_balance(a, permute=False, separate=True)
    return ab, s


def lyapunov_stable(a) -> bool:
    """Lyapunov proof of stability (also for defective eigenvalues): ``P = P^T > 0`` with
    ``A^T P + P A < 0``, both checked with margins that cover the rounding of the residual.

    Parameters
    ----------
    a : array_like, shape (n, n)
        Real state matrix (preferably balanced).

    Returns
    -------
    bool
        True when the Lyapunov inequality is verified (then ``A`` is Hurwitz).
    """
    a = np.asarray(a, float)
    n = a.shape[0]
    nrm = max(np.linalg.norm(a, 1), 1e-300)
    an = a / nrm  # exact up to rounding covered below; scaling does not change stability
    try:
        p = sla.solve_continuous_lyapunov(an.T, -np.eye(n))
    except (np.linalg.LinAlgError, ValueError):
        return False
    p = (p + p.T) / 2
    if not np.all(np.isfinite(p)):
        return False
    q = -(an.T @ p + p @ an)
    g = _gamma(n + 2)
    err = g * (np.abs(an.T) @ np.abs(p) + np.abs(p) @ np.abs(an)) + g * np.abs(q)
    # the rounding of an = a / nrm changes A by at most u |A|: absorbed into err below
    err = err + 2 * _U * (np.abs(an.T) @ np.abs(p) + np.abs(p) @ np.abs(an))
    e_q = float(np.linalg.eigvalsh((q + q.T) / 2).min())
    e_p = float(np.linalg.eigvalsh(p).min())
    bound = float(np.abs(err).sum(axis=1).max())
    return bool(e_p > g * np.abs(p).sum(axis=1).max() and e_q > bound * (1 + 1e-6) + g * abs(e_q))


def stability_verdict(a):
    """Proven Hurwitz stability of ``A``: ``(verdict, eigenvalues, radii)``.

    Parameters
    ----------
    a : array_like, shape (n, n)
        State matrix (any diagonal state scaling; it is balanced first).

    Returns
    -------
    verdict : bool or None
        True: every enclosure disc lies in the open left half plane (proven stable). False: a
        connected group of discs lies in the closed right half plane (proven unstable) or a
        computed eigenvalue has ``Re >= 0`` while no enclosure is available. None: undecided
        (an enclosure meets the imaginary axis, or a defective eigenvalue has no enclosure
        while all computed eigenvalues are in the left half plane).
    eigenvalues : ndarray
    radii : ndarray
    """
    a = np.asarray(a)
    if a.shape[0] == 0:
        return True, np.zeros(0, complex), np.zeros(0)
    ab, _ = balance(a)
    c, r = eig_enclosure(ab)
    if np.all(c.real + r < 0):
        return True, c, r
    if np.all(c.real < 0) and lyapunov_stable(ab):
        return True, c, r
    if not np.all(np.isfinite(r)):
        return (False if np.any(c.real >= 0) else None), c, r
    for comp in _components(c, r):
        if np.all(c[comp].real - r[comp] >= 0):
            return False, c, r
    return None, c, r
