"""Candidate searches behind :func:`mulft.real.crossing.real_crossings`.

Each finder returns candidate parameter values ``t`` at which an eigenvalue of the closed loop
``A(t) = A + t B (I - t D)^-1 C`` may lie on the imaginary axis: the Kronecker-sum pencil (exact),
real eigenvalues of ``M(j omega)`` along a frequency grid with branch pairing, and eigenvalue
branches of ``A(t)`` tracked along ``t``. :mod:`mulft.real.crossing` refines and verifies them.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

__all__ = ["scalar_closed_loop", "axis_eigenvalue", "is_transversal", "refine_crossing",
           "kronecker_candidates", "p11_candidates", "t_sweep_candidates"]

# Every function below takes the scalar loop (a, b, c, d) of ``A(t) = A + t B (I - t D)^-1 C``:
# ``a`` (nx, nx), ``b`` (nx, k), ``c`` (k, nx), ``d`` (k, k).


def scalar_closed_loop(a, b, c, d, t):
    """``(A(t), I - t D)`` of the scalar loop.

    Parameters
    ----------
    a, b, c, d : ndarray
        The scalar loop (see the module notes).
    t : float
        The loop parameter.
    """
    k = d.shape[0]
    lhs = np.eye(k) - t * d
    return a + t * (b @ np.linalg.solve(lhs, c)), lhs


def axis_eigenvalue(acl, scale=None):
    """Eigenvalues of ``acl``, the one nearest the imaginary axis and its relative distance.

    Parameters
    ----------
    acl : ndarray
        A closed-loop state matrix.
    scale : float, optional
        Size of the problem for the relative distance ``|Re| / max(|lambda|, 1e-6 scale)``
        (default ``||acl||_1``; pass the size of the data when ``acl`` itself nearly vanishes,
        e.g. a pole pair through the origin).
    """
    ev = np.linalg.eigvals(acl)
    scale = max(np.linalg.norm(acl, 1) if scale is None else scale, 1e-300)
    rel = np.abs(ev.real) / np.maximum(np.abs(ev), 1e-6 * scale)
    i = int(np.argmin(rel))
    return ev, ev[i], float(rel[i])


def _n_unstable(acl, tol=1e-9):
    ev = np.linalg.eigvals(acl)
    scale = max(np.linalg.norm(acl, 1), 1.0)
    return int(np.sum(ev.real > tol * scale))


def is_transversal(a, b, c, d, t, lam):
    """Parameters ``a, b, c, d`` (the scalar loop), ``t`` (the crossing) and ``lam`` (the axis
    eigenvalue there). True when the eigenvalue ``lam`` (on the axis at ``t``) moves across the axis at ``t``.

    Scale-aware: the real part of the eigenvalue tracked from ``lam`` is compared on both sides
    of ``t`` with steps ``h = rel * |t|`` (``rel`` = 1e-6 ... 1e-3, the first step whose change is
    resolved relative to ``|lam|`` wins). A fixed absolute threshold (the old test) wrongly gave
    ``False`` for small ``|t|`` or large ``||A||``. Returns None when it cannot be decided.

    Parameters
    ----------
    a, b, c, d : ndarray
        The scalar loop.
    t : float
        The crossing.
    lam : complex
        The axis eigenvalue at ``t``.
    """
    lam = complex(lam)
    if not np.isfinite(lam):
        return None
    size = max(abs(lam), 1e-12 * max(np.linalg.norm(a, 1), 1.0))
    for rel in (1e-6, 1e-5, 1e-4, 1e-3):
        h = rel * max(abs(t), 1e-12)
        try:
            ev1 = np.linalg.eigvals(scalar_closed_loop(a, b, c, d, t - h)[0])
            ev2 = np.linalg.eigvals(scalar_closed_loop(a, b, c, d, t + h)[0])
        except np.linalg.LinAlgError:
            return None
        r1 = ev1[int(np.argmin(np.abs(ev1 - lam)))].real
        r2 = ev2[int(np.argmin(np.abs(ev2 - lam)))].real
        if min(abs(r1), abs(r2)) > 1e-11 * size:
            if (r1 > 0) != (r2 > 0):
                return True
            # same side: a touch, unless the count of unstable eigenvalues changes elsewhere
            n1 = int(np.sum(ev1.real > 1e-11 * np.maximum(np.abs(ev1), 1e-300)))
            n2 = int(np.sum(ev2.real > 1e-11 * np.maximum(np.abs(ev2), 1e-300)))
            return n1 != n2
    return None


def refine_crossing(a, b, c, d, t, n_iter=4):
    """Newton steps on Re lambda(t) for the eigenvalue nearest the axis; keep the best t.

    Parameters
    ----------
    a, b, c, d : ndarray
        The scalar loop.
    t : float
        Starting value.
    n_iter : int
        Maximum number of Newton steps.
    """
    try:
        acl, lhs = scalar_closed_loop(a, b, c, d, t)
    except np.linalg.LinAlgError:
        return t, None
    best_t = t
    _, lam, best_r = axis_eigenvalue(acl)
    for _ in range(n_iter):
        if best_r < 1e-13:
            break
        w, vl, vr = sla.eig(acl, left=True, right=True)
        i = int(np.argmin(np.abs(w - lam)))
        x, y = vr[:, i], vl[:, i]
        inv = np.linalg.inv(lhs)
        da = b @ inv @ inv @ c
        den = np.vdot(y, x)
        if abs(den) < 1e-14:
            break
        dl = np.vdot(y, da @ x) / den
        if abs(dl.real) < 1e-300:
            break
        t_new = t - w[i].real / dl.real
        if not np.isfinite(t_new) or abs(t_new - t) > 1e-3 * max(abs(t), 1e-12):
            break
        t = t_new
        try:
            acl, lhs = scalar_closed_loop(a, b, c, d, t)
        except np.linalg.LinAlgError:
            break
        _, lam_new, r = axis_eigenvalue(acl)
        if r < best_r:
            best_r, best_t, lam = r, t, lam_new
        else:
            break
    return best_t, best_r


def kronecker_candidates(a, b, c, d):
    """Real ``t`` where the Kronecker sum ``F(t) (x) E + E (x) F(t)`` is singular, and their count.

    Parameters
    ----------
    a, b, c, d : ndarray
        The scalar loop.
    """
    nx, k = a.shape[0], d.shape[0]
    if k == 0:
        return np.zeros(0), 0
    eye = np.eye(nx)
    if not np.any(d):
        bc = b @ c
        k0 = np.kron(a, eye) + np.kron(eye, a)
        k1 = np.kron(bc, eye) + np.kron(eye, bc)
    else:
        n = nx + k
        f0 = np.zeros((n, n))
        f0[:nx, :nx] = a
        f0[:nx, nx:] = b
        f0[nx:, nx:] = -np.eye(k)
        f1 = np.zeros((n, n))
        f1[nx:, :nx] = c
        f1[nx:, nx:] = d
        e = np.zeros((n, n))
        e[:nx, :nx] = eye
        idx = np.arange(n * n)
        keep = ~((idx // n >= nx) & (idx % n >= nx))
        k0 = (np.kron(f0, e) + np.kron(e, f0))[np.ix_(keep, keep)]
        k1 = (np.kron(f1, e) + np.kron(e, f1))[np.ix_(keep, keep)]
    # det(k0 + t k1) = 0  <=>  k0 v = t (-k1) v
    alpha, beta = sla.eig(k0, -k1, right=False, homogeneous_eigvals=True)
    sc0 = max(np.linalg.norm(k0, 1), 1e-300)
    sc1 = max(np.linalg.norm(k1, 1), 1e-300)
    an, bn = np.abs(alpha) / sc0, np.abs(beta) / sc1
    ok = (bn > 1e-13) & ~((an < 1e-10) & (bn < 1e-10))
    tt = alpha[ok] / beta[ok]
    real = np.abs(tt.imag) <= 1e-6 * np.abs(tt) + 1e-14
    return np.unique(np.round(tt[real].real, 14)), int(real.sum())


def p11_candidates(a, b, c, d, omega_grid=None):
    """Real eigenvalues of M(j w) = d + c (j w I - a)^-1 b by grid + Brent, plus w = 0.

    Parameters
    ----------
    a, b, c, d : ndarray
        The scalar loop.
    omega_grid : ndarray, optional
        Frequency grid in rad/s (default: built from the poles of ``a``).
    """
    from scipy.optimize import linear_sum_assignment, minimize_scalar

    nx = a.shape[0]
    ev_a = np.linalg.eigvals(a)
    if omega_grid is None:
        wn = np.abs(ev_a)
        wn = wn[wn > 0]
        lo = (wn.min() if wn.size else 1.0) / 100
        hi = (wn.max() if wn.size else 1.0) * 100
        omega_grid = np.unique(np.concatenate([np.geomspace(lo, hi, 2000), np.abs(ev_a.imag)]))
    eye = np.eye(nx)

    def eigs(w):
        return np.linalg.eigvals(d + c @ np.linalg.solve(1j * w * eye - a, b))

    def h(w):
        lam = eigs(w)
        return np.min(np.abs(lam.imag) / np.maximum(np.abs(lam), 1e-300))

    cands = []
    lam0 = eigs(0.0) if np.all(np.abs(ev_a) > 1e-12) else np.zeros(0)
    cands += [1 / lam.real for lam in lam0 if abs(lam.imag) <= 1e-9 * abs(lam) and lam != 0]
    lams = [eigs(w) for w in omega_grid]
    hv = np.array([np.min(np.abs(lam.imag) / np.maximum(np.abs(lam), 1e-300)) for lam in lams])
    # sign changes of Im along tracked branches: a branch that passes the real axis between two
    # grid points is caught even when its dip in |Im| / |lambda| is narrower than the grid step
    big = max(max(np.abs(lam).max() for lam in lams), 1e-300)
    for w1, w2, l1, l2 in zip(omega_grid[:-1], omega_grid[1:], lams[:-1], lams[1:]):
        _, perm = linear_sum_assignment(np.abs(l1[:, None] - l2[None, :]))
        l2p = l2[perm]
        for i in np.flatnonzero((np.sign(l1.imag) * np.sign(l2p.imag) < 0)
                                & (np.minimum(np.abs(l1), np.abs(l2p)) > 1e-10 * big)):
            lo, hi, la, lb = w1, w2, l1[i], l2p[i]
            for _ in range(60):
                if hi - lo <= 1e-14 * hi:
                    break
                wm = 0.5 * (lo + hi)
                ev = eigs(wm)
                lm = ev[int(np.argmin(np.abs(ev - 0.5 * (la + lb))))]
                if (lm.imag > 0) == (la.imag > 0):
                    lo, la = wm, lm
                else:
                    hi, lb = wm, lm
            lam = la if abs(la.imag) < abs(lb.imag) else lb
            if abs(lam.imag) <= 1e-5 * abs(lam):
                cands.append(1 / lam.real)
    for i in range(1, len(omega_grid) - 1):
        if hv[i] <= hv[i - 1] and hv[i] <= hv[i + 1]:
            r = minimize_scalar(h, bracket=None, bounds=(omega_grid[i - 1], omega_grid[i + 1]),
                                method="bounded", options={"xatol": 1e-13 * omega_grid[i]})
            if r.fun < 1e-5:
                lam = eigs(r.x)
                j = int(np.argmin(np.abs(lam.imag) / np.maximum(np.abs(lam), 1e-300)))
                if lam[j] != 0:
                    cands.append(1 / lam[j].real)
    return np.unique(np.round(np.array(cands, dtype=float), 14)), len(cands)


def _branch_bisect(a, b, c, d, t1, t2, l1, l2, n_iter=60):
    """Bisection on ``Re`` of the eigenvalue branch of ``A(t)`` that goes from ``l1`` (at ``t1``)
    to ``l2`` (at ``t2``) with ``Re l1``, ``Re l2`` of opposite signs; the branch is followed by
    taking, at each midpoint, the eigenvalue nearest the linear prediction."""
    for _ in range(n_iter):
        if abs(t2 - t1) <= 1e-14 * max(abs(t1), abs(t2), 1e-300):
            break
        tm = 0.5 * (t1 + t2)
        try:
            ev = np.linalg.eigvals(scalar_closed_loop(a, b, c, d, tm)[0])
        except np.linalg.LinAlgError:
            return None
        lm = ev[int(np.argmin(np.abs(ev - 0.5 * (l1 + l2))))]
        if (lm.real > 0) == (l1.real > 0):
            t1, l1 = tm, lm
        else:
            t2, l2 = tm, lm
    return 0.5 * (t1 + t2)


def t_sweep_candidates(a, b, c, d, t_lo, t_hi, n0=201, max_depth=6, max_evals=20000):
    """Crossings in ``[t_lo, t_hi]`` by tracking the eigenvalues of ``A(t)`` along ``t``.

    ``A(t)`` is sampled on ``n0`` points; eigenvalues of neighbouring samples are paired by a
    minimum-distance assignment and an interval is split (up to ``max_depth`` times, 4 parts each)
    while the pairing of a branch near the axis is ambiguous (its motion exceeds a third of its
    distance to the other eigenvalues). Every branch whose real part changes sign between two
    samples (and every change of the number of right-half-plane eigenvalues) gives a bracket that
    is bisected. Grid-free in frequency; it can only miss a branch that crosses the axis twice
    between two samples (a stability window narrower than the final ``t`` spacing).

    Parameters
    ----------
    a, b, c, d : ndarray
        The scalar loop.
    t_lo, t_hi : float
        The interval of ``t``.
    n0 : int
        Initial number of samples.
    max_depth : int
        Maximum number of refinements of an interval.
    max_evals : int
        Budget of eigenvalue solves.
    """
    from scipy.optimize import linear_sum_assignment

    k = d.shape[0]
    mus = np.linalg.eigvals(d) if np.any(d) else np.zeros(0)
    bad = [1 / m.real for m in mus if abs(m.imag) <= 1e-9 * abs(m) and abs(m) > 1e-12]
    n_ev = [0]

    def eig(t):
        if k and np.linalg.cond(np.eye(k) - t * d) > 1e12:
            return None
        n_ev[0] += 1
        try:
            ev = np.linalg.eigvals(scalar_closed_loop(a, b, c, d, t)[0])
        except np.linalg.LinAlgError:
            return None
        return ev if np.all(np.isfinite(ev)) else None

    def n_rhp(ev):
        return int(np.sum(ev.real > 0))

    brackets = []

    def interval(t1, e1, t2, e2, depth):
        cost = np.abs(e1[:, None] - e2[None, :])
        _, perm = linear_sum_assignment(cost)
        e2p = e2[perm]
        move = np.abs(e2p - e1)
        gap = np.abs(e1[:, None] - e1[None, :]) + np.diag(np.full(e1.size, np.inf))
        gap = gap.min(axis=1) if e1.size > 1 else np.full(1, np.inf)
        near = np.minimum(np.abs(e1.real), np.abs(e2p.real)) <= 2 * move
        ambiguous = np.any(near & (move > gap / 3))
        if ambiguous and depth < max_depth and n_ev[0] < max_evals:
            ts = np.linspace(t1, t2, 5)
            evs = [e1] + [eig(t) for t in ts[1:-1]] + [e2]
            if all(e is not None for e in evs):
                for i in range(4):
                    interval(ts[i], evs[i], ts[i + 1], evs[i + 1], depth + 1)
                return
        flips = np.flatnonzero(((e1.real > 0) != (e2p.real > 0)) & (e1.imag >= -1e-12 * np.abs(e1)))
        for i in flips:
            brackets.append((t1, t2, e1[i], e2p[i]))
        if flips.size == 0 and n_rhp(e1) != n_rhp(e2):  # tracking failed: bracket the count change
            i = int(np.argmin(np.abs(e1.real) / np.maximum(np.abs(e1), 1e-300)))
            brackets.append((t1, t2, e1[i], e2[int(np.argmin(np.abs(e2 - e1[i])))]))

    ts = np.linspace(t_lo, t_hi, int(n0))
    for tb in bad:  # keep the samples off ill-posed points
        j = int(np.argmin(np.abs(ts - tb)))
        if abs(ts[j] - tb) < 1e-6 * max(abs(tb), 1.0):
            ts[j] += 1e-3 * (ts[1] - ts[0])
    samples = [(t, eig(t)) for t in ts]
    for (t1, e1), (t2, e2) in zip(samples[:-1], samples[1:]):
        if e1 is not None and e2 is not None and e1.size == e2.size:
            interval(t1, e1, t2, e2, 0)
    cands = []
    for t1, t2, l1, l2 in brackets:
        if (l1.real > 0) == (l2.real > 0):
            # count-change bracket without a tracked flip: bisect on the count
            n1 = n_rhp(eig(t1))
            for _ in range(60):
                tm = 0.5 * (t1 + t2)
                em = eig(tm)
                if em is None:
                    break
                t1, t2 = (tm, t2) if n_rhp(em) == n1 else (t1, tm)
            cands.append(0.5 * (t1 + t2))
            continue
        tc = _branch_bisect(a, b, c, d, t1, t2, l1, l2)
        if tc is not None:
            cands.append(tc)
    return np.array(cands, dtype=float), len(brackets)
