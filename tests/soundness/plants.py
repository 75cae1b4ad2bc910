"""Random test plants for the soundness campaign (no mulft internals: an independent generator).

A plant is a stable mass-spring-damper-like or random modal system with eigenvalues spread over
``1e-3 .. 1e4`` rad/s, a random stable controller closed around it, one real parameter
entering a random rank-``r`` channel (repeated scalar), and a random diagonal state similarity
with entries up to ``1e12``.
"""

from __future__ import annotations

import numpy as np


def random_modal(rng, n):
    """Real stable matrix with eigenvalues of magnitude 1e-3 .. 1e4 rad/s and damping 0.01 .. 1."""
    blocks = []
    while sum(b.shape[0] for b in blocks) < n:
        wn = 10 ** rng.uniform(-3, 4)
        if n - sum(b.shape[0] for b in blocks) >= 2 and rng.random() < 0.7:
            z = 10 ** rng.uniform(-2, 0)
            blocks.append(np.array([[0.0, 1.0], [-wn**2, -2 * z * wn]]))
        else:
            blocks.append(np.array([[-wn]]))
    a = np.zeros((n, n))
    i = 0
    for b in blocks:
        m = b.shape[0]
        a[i:i + m, i:i + m] = b
        i += m
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return q @ a @ q.T


def random_loop(rng, nx_plant=None, nx_ctrl=None, rank=None, scale_exp=12):
    """``(A, B, C, D)`` of the scalar loop ``A(t) = A + t B (I - t D)^-1 C`` with ``A`` stable."""
    nxp = int(rng.integers(2, 9)) if nx_plant is None else nx_plant
    nxc = int(rng.integers(0, 4)) if nx_ctrl is None else nx_ctrl
    ap = random_modal(rng, nxp)
    bp = rng.standard_normal((nxp, 1))
    cp = rng.standard_normal((1, nxp))
    for _ in range(20):
        if nxc:
            ac = random_modal(rng, nxc)
            bc = rng.standard_normal((nxc, 1))
            cc = rng.standard_normal((1, nxc)) * 0.3
            a = np.block([[ap, bp @ cc], [-bc @ cp, ac]])
        else:
            a = ap - 0.3 * bp @ cp
        if np.all(np.linalg.eigvals(a).real < 0):
            break
        nxc = 0
    n = a.shape[0]
    r = int(rng.integers(1, 3)) if rank is None else rank
    sc = np.linalg.norm(a, 2)
    b = rng.standard_normal((n, r)) * np.sqrt(sc)
    c = rng.standard_normal((r, n)) * np.sqrt(sc) * 10 ** rng.uniform(-1.5, 0.5)
    d = rng.standard_normal((r, r)) * 0.2 if rng.random() < 0.3 else np.zeros((r, r))
    s = 10 ** rng.uniform(0, scale_exp, n)
    a = a * s[None, :] / s[:, None]
    b = b / s[:, None]
    c = c * s[None, :]
    return a, b, c, d


def closed(a, b, c, d, t):
    k = d.shape[0]
    return a + t * b @ np.linalg.solve(np.eye(k) - t * d, c)


def first_instability(a, b, c, d, t_max, n=400):
    """Smallest ``|t| <= t_max`` on a dense two-sided scan where the direct model is unstable
    (``inf`` when none): plain eigenvalues of ``A(t)``, independent of the crossing code."""
    best = np.inf
    for sgn in (1.0, -1.0):
        for t in sgn * t_max * np.concatenate([np.geomspace(1e-4, 1, n // 2), np.linspace(0, 1, n)[1:]]):
            if abs(t) >= best:
                continue
            try:
                acl = closed(a, b, c, d, t)
            except np.linalg.LinAlgError:
                best = min(best, abs(t))
                continue
            if not np.all(np.isfinite(acl)):
                best = min(best, abs(t))
                continue
            ev = np.linalg.eigvals(acl)
            if np.any(ev.real > 1e-10 * np.abs(ev).max()):
                best = min(best, abs(t))
    return best
