"""Certified continuation in one real loop parameter: proof that no pole reaches the axis.

For the scalar loop ``A(t) = A + t B (I - t D)^-1 C`` (one repeated real parameter, or a ray
``Delta = t D0``) recentred at ``t_c``, the further perturbation ``delta = t - t_c`` closes the
LFT ``M_c(s) = D_c + C_c (s I - A_c)^-1 B_c`` with

    A_c = A + t_c B L C,  B_c = B L,  C_c = L C,  D_c = L D,  L = (I - t_c D)^-1.

If ``A_c`` is stable and ``||S^-1 M_c S||_inf < 1 / r`` for a diagonal ``S`` (which commutes with
the repeated scalar), the small-gain theorem says that no *complex* ``|delta| <= r`` puts a pole
on the imaginary axis (``omega = inf`` included, i.e. the loop stays well posed), so ``A(t)`` is
stable on ``[t_c - r, t_c + r]``. The bound is checked with the Hamiltonian test (Boyd,
Balakrishnan & Kabamba, "A bisection method for computing the H-infinity norm of a transfer
matrix and related problems", Math. Control Signals Systems 2 (1989) 207-219) whose eigenvalues
are enclosed by :func:`mulft.real.enclosures.eig_enclosure` (no disc may meet the axis). Stepping
``t_c`` to the end of each certified disc covers a whole segment; the steps shrink geometrically
as a crossing is approached, so the covered segment ends within a relative ``rel_gap`` of the first
crossing. A segment that cannot be covered is *not* certified (a missed crossing shows up here).
This is the "certified continuation" of the exact-crossing literature (e.g. the step
``1 / ||M_k||_inf`` bound for the complex stability radius, Hinrichsen & Pritchard, "Stability
radii of linear systems", Systems & Control Letters 7 (1986) 1-10).

Examples
--------
>>> import numpy as np
>>> a = np.array([[0.0, 1.0], [-1.0, -0.2]]); b = np.array([[0.0], [1.0]])
>>> c = np.array([[0.0, 0.5]]); d = np.zeros((1, 1))          # damping 0.2 - 0.5 t
>>> cov = certify_segment(a, b, c, d, 0.0, 0.4)
>>> cov.reached_end, abs(cov.covered - 0.4) < 1e-5
(True, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from mulft.real.enclosures import eig_enclosure

__all__ = ["SegmentCover", "certify_segment", "balance_loop", "hinf_below"]

_U = np.finfo(float).eps / 2


@dataclass
class SegmentCover:
    """Result of :func:`certify_segment`.

    Attributes
    ----------
    t0, t1 : float
        Requested segment (from ``t0``, where ``A(t0)`` is stable, towards ``t1``).
    covered : float
        ``A(t)`` is proven stable for every ``t`` between ``t0`` and ``covered`` (inclusive).
    reached_end : bool
        ``covered`` is within the relative gap of ``t1`` (or equals it).
    n_steps : int
        Hamiltonian tests made.
    """

    t0: float
    t1: float
    covered: float
    reached_end: bool
    n_steps: int

    def to_dict(self) -> dict:
        from mulft.serialize import json_float

        return {"t0": json_float(self.t0), "t1": json_float(self.t1),
                "covered": json_float(self.covered), "reached_end": bool(self.reached_end),
                "n_steps": int(self.n_steps)}


def balance_loop(a, b, c, d):
    """Exact diagonal similarity of the loop ``[[A, B], [C, D]]`` (powers of two) that balances it.

    States and loop channels are scaled by one balancing of the augmented matrix; the loop
    ``w = t z`` (repeated scalar) and all crossings are unchanged.

    Parameters
    ----------
    a, b, c, d : ndarray
        ``(nx, nx), (nx, k), (k, nx), (k, k)``.

    Returns
    -------
    a, b, c, d : ndarray
        The balanced blocks.
    """
    nx, k = a.shape[0], d.shape[0]
    if nx + k == 0:
        return a, b, c, d
    big = np.block([[a, b], [c, d]])
    if not np.any(big):
        return a, b, c, d
    _, (s, _) = sla.matrix_balance(big, permute=False, separate=True)
    sx, sw = s[:nx], s[nx:]
    return (a * sx[None, :] / sx[:, None], b * sw[None, :] / sx[:, None],
            c * sx[None, :] / sw[:, None], d * sw[None, :] / sw[:, None])


def _recentre(a, b, c, d, tc):
    k = d.shape[0]
    lhs = np.eye(k) - tc * d
    lmat = np.linalg.inv(lhs)
    return a + tc * (b @ lmat @ c), b @ lmat, lmat @ c, lmat @ d


def _peak_estimate(a, b, c, d):
    """Rough ``max sigma(M(j w))`` over the pole frequencies and 0, with the frequency of the max."""
    ev = np.linalg.eigvals(a)
    ws = np.unique(np.concatenate([[0.0], np.abs(ev.imag), np.abs(ev)]))
    best, wbest = float(np.linalg.norm(d, 2)) if d.size else 0.0, np.inf
    eye = np.eye(a.shape[0])
    for w in ws:
        try:
            m = d + c @ np.linalg.solve(1j * w * eye - a, b)
        except np.linalg.LinAlgError:
            return np.inf, w
        s = float(np.linalg.norm(m, 2))
        if s > best:
            best, wbest = s, w
    return best, wbest


def hinf_below(a, b, c, d, gamma) -> bool:
    """Verified ``||D + C (sI - A)^-1 B||_inf < gamma`` for a stable ``A`` (Hamiltonian test).

    Parameters
    ----------
    a, b, c, d : ndarray
        Real or complex state-space data; ``A`` must be stable (not checked here).
    gamma : float
        Level.

    Returns
    -------
    bool
        True when ``sigma_max(D) < gamma`` (Cholesky of ``gamma^2 I - D^H D`` with margin) and
        every enclosure disc of the Hamiltonian eigenvalues stays off the imaginary axis.
        False means "not proven" (the norm may still be below ``gamma``).
    """
    nx, k = a.shape[0], d.shape[1]
    r = gamma**2 * np.eye(k) - d.conj().T @ d
    try:
        lr = np.linalg.cholesky((r + r.conj().T) / 2)
    except np.linalg.LinAlgError:
        return False
    if np.min(np.abs(np.diag(lr))) ** 2 < 1e-10 * gamma**2:
        return False
    ri = np.linalg.inv(r)
    a1 = a + b @ ri @ d.conj().T @ c
    h = np.block([[a1, b @ ri @ b.conj().T],
                  [-c.conj().T @ (np.eye(d.shape[0]) + d @ ri @ d.conj().T) @ c, -a1.conj().T]])
    # elementwise error of forming H (inverse of R to first order: n u cond(R) |R^-1|)
    condr = float(np.linalg.cond(r))
    eps_data = 8 * (nx + k + 2) * _U * max(condr, 1.0)
    err = eps_data * np.block([
        [np.abs(a) + np.abs(b) @ np.abs(ri) @ np.abs(d.conj().T) @ np.abs(c),
         np.abs(b) @ np.abs(ri) @ np.abs(b.conj().T)],
        [np.abs(c.conj().T) @ (1 + np.abs(d) @ np.abs(ri) @ np.abs(d.conj().T)) @ np.abs(c),
         np.abs(a) + np.abs(b) @ np.abs(ri) @ np.abs(d.conj().T) @ np.abs(c)]])
    cen, rad = eig_enclosure(h, data_err=err)
    return bool(np.all(np.isfinite(rad)) and np.all(np.abs(cen.real) > rad))


def _disc_ok(a, b, c, d, tc, r):
    k = d.shape[0]
    try:
        ac, bc, cc, dc = _recentre(a, b, c, d, tc)
    except np.linalg.LinAlgError:
        return False
    if not (np.all(np.isfinite(ac)) and np.all(np.isfinite(bc))):
        return False
    if k:
        _, wpk = _peak_estimate(ac, bc, cc, dc)
        if np.isfinite(wpk):
            try:
                mpk = dc + cc @ np.linalg.solve(1j * wpk * np.eye(ac.shape[0]) - ac, bc)
                _, (sc, _) = sla.matrix_balance(np.abs(mpk) + 1e-300, permute=False, separate=True)
                bc, cc, dc = bc * sc[None, :], cc / sc[:, None], dc * sc[None, :] / sc[:, None]
            except (np.linalg.LinAlgError, ValueError):
                pass
    return hinf_below(ac, bc, cc, dc, 1.0 / r)


def certify_segment(a, b, c, d, t0, t1, *, rel_gap=1e-7, max_steps=400) -> SegmentCover:
    """Prove that ``A(t)`` stays stable from ``t0`` towards ``t1`` (``A(t0)`` must be stable).

    Parameters
    ----------
    a, b, c, d : ndarray
        Scalar loop ``A(t) = A + t B (I - t D)^-1 C``; ``A(t0)`` must be proven stable by the
        caller (e.g. :func:`mulft.real.enclosures.stability_verdict`).
    t0, t1 : float
        Start and target of the segment (``t1`` may be below ``t0``; finite).
    rel_gap : float
        Stop once ``|t1 - covered| <= rel_gap * max(|t1|, |t1 - t0|)`` (a crossing at ``t1`` is
        approached geometrically, never reached).
    max_steps : int
        Budget of Hamiltonian tests.

    Returns
    -------
    SegmentCover
        ``covered`` is the proven end (``t0`` when nothing could be proven).
    """
    t0, t1 = float(t0), float(t1)
    sgn = 1.0 if t1 >= t0 else -1.0
    span = abs(t1 - t0)
    stop = rel_gap * max(abs(t1), span, 1e-300)
    if span <= stop:
        return SegmentCover(t0, t1, t1, True, 0)
    tc, steps, r = t0, 0, None
    while steps < max_steps:
        left = abs(t1 - tc)
        if left <= stop:
            return SegmentCover(t0, t1, tc, True, steps)
        try:
            ac, bc, cc, dc = _recentre(a, b, c, d, tc)
            pk, _ = _peak_estimate(ac, bc, cc, dc)
        except np.linalg.LinAlgError:
            break
        guess = 0.5 / pk if pk > 0 else left
        if r is not None:
            guess = min(guess, 4 * r)
        r = min(guess, left)
        ok = False
        for _ in range(6):
            steps += 1
            if _disc_ok(a, b, c, d, tc, r):
                ok = True
                break
            r *= 0.25
            if r <= 0.25 * stop:
                break
        if not ok:
            break
        tc = tc + sgn * r if r < left else t1
        if tc == t1:
            return SegmentCover(t0, t1, t1, True, steps)
    return SegmentCover(t0, t1, tc, abs(t1 - tc) <= stop, steps)
