"""Certification of mu upper bounds on whole frequency intervals (no gridding gaps).

A constant pair of scalings ``(D, G)`` certifies ``mu(M(j w)) <= beta`` at every frequency where

    Phi(w) = [M(jw); I]^H Pi [M(jw); I] < 0,     Pi = [[D, -jG], [jG, -beta^2 D]],

i.e. ``M^H D M + j (G M - M^H G) - beta^2 D < 0`` (Fan, Tits & Doyle (1991)). With the state-space
data of ``M`` (``A, Bw, Cz, Dzw``) the frequencies where ``det Phi(w) = 0`` are exactly the
imaginary-axis eigenvalues of the Hamiltonian matrix (KYP)

    H = [[A, 0], [-Q, -A^H]] - [[B], [-S]] R^-1 [S^H, B^H],
    Q = Cz^H D Cz,  S = Cz^H (D Dzw - jG),  R = Phi(inf),

so between two consecutive such frequencies the sign of ``Phi`` cannot change: if ``Phi(w0) < 0``
the whole interval around ``w0`` is certified (**Hamiltonian test**; no Lipschitz constant).
The eigenvalues of H are enclosed in verified discs (:mod:`mulft.real.enclosures`); an interval
ends at the edge of the nearest disc that meets the axis (a loose relative tolerance is the
fallback when no enclosure exists), and every interval is also checked at a few sample
frequencies.

:func:`certify_axis` covers ``[0, inf]`` with such intervals, re-using the certificates of a sweep
and evaluating mu in the remaining gaps; it returns the certified level ``beta`` (a certified
lower bound ``1/beta`` on the stability margin) or the uncovered gaps when it runs out of budget.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mulft.plant import plant_freqresp
from mulft.real.enclosures import eig_enclosure
from mulft.serialize import json_float

__all__ = ["CertifiedInterval", "AxisCertificate", "hamiltonian_crossings", "certify_interval",
           "certify_axis", "dg_phi", "negative_definite_pencil", "gap_probe", "guarded_intervals",
           "first_gap"]


@dataclass
class CertifiedInterval:
    """``mu(M(jw)) <= level`` for all ``w`` in ``(lo, hi)`` (closed at 0 and at inf).

    Parameters
    ----------
    lo, hi : float
        Ends of the interval (rad/s).
    level : float
        The certified level.
    omega0 : float
        Frequency (rad/s) of the certificate.
    """

    lo: float
    hi: float
    level: float
    omega0: float

    def contains(self, w: float) -> bool:
        return (self.lo < w < self.hi) or (w == 0 and self.lo == 0) or (
            np.isinf(w) and np.isinf(self.hi))

    def to_dict(self):
        return {"lo_rad_s": json_float(self.lo), "hi_rad_s": json_float(self.hi),
                "level": float(self.level), "omega0_rad_s": float(self.omega0)}


@dataclass
class AxisCertificate:
    """Result of :func:`certify_axis`.

    Attributes
    ----------
    level : float
        ``mu <= level`` on every certified interval.
    certified : bool
        True when the intervals cover all of ``[0, inf]``.
    intervals : list of CertifiedInterval
    gaps : list of (float, float)
        Uncovered frequency ranges (rad/s) when ``certified`` is False.
    n_solves : int
        mu evaluations made in the gaps.
    method : str
    worst_omega : float
        Frequency (rad/s) of the highest certified level, NaN when unknown.
    """

    level: float
    certified: bool
    intervals: list = field(default_factory=list)
    gaps: list = field(default_factory=list)
    n_solves: int = 0
    method: str = "hamiltonian"
    worst_omega: float = np.nan

    def to_dict(self):
        return {"level": json_float(self.level), "certified": bool(self.certified),
                "intervals": [iv.to_dict() for iv in self.intervals],
                "gaps": [[json_float(a), json_float(b)] for a, b in self.gaps],
                "n_solves": int(self.n_solves), "method": self.method,
                "worst_omega_rad_s": json_float(self.worst_omega)}


def dg_phi(m, dd, g, beta):
    """``M^H D_c M + j (G M - M^H G^H) - beta^2 D_r`` with ``dd = (D_r, D_c)``: the D-G matrix of
    Fan, Tits & Doyle (1991) whose negative definiteness certifies ``mu(M) < beta``.

    Parameters
    ----------
    m : ndarray
        The matrix ``M``.
    dd : (ndarray, ndarray)
        The scalings ``(D_r, D_c)``.
    g : ndarray
        The scaling ``G``.
    beta : float
        The level.
    """
    d_r, d_c = dd
    gm = g @ m
    return m.conj().T @ d_c @ m + 1j * (gm - gm.conj().T) - beta**2 * d_r


def negative_definite_pencil(x, d):
    """Largest eigenvalue of the Hermitian pencil (x, d) < 0 (d > 0): ``(verdict, lambda_max)``.

    Parameters
    ----------
    x : ndarray
        Hermitian matrix (symmetrised here).
    d : ndarray
        Positive definite matrix (a failed Cholesky gives ``(False, inf)``).
    """
    x = (x + x.conj().T) / 2
    try:
        lc = np.linalg.cholesky((d + d.conj().T) / 2)
    except np.linalg.LinAlgError:
        return False, np.inf
    li = np.linalg.inv(lc)
    lam = np.linalg.eigvalsh(li @ x @ li.conj().T).max()
    return bool(lam < 0), float(lam)


def hamiltonian_crossings(a, b_w, c_z, d_zw, dd, g, beta, *, rtol=1e-6, floor=1e-3,
                          return_discs=False) -> np.ndarray:
    """Frequencies ``w >= 0`` (rad/s) where ``det Phi(w) = 0`` for fixed ``(D_r, D_c), G, beta``.

    ``dd`` is ``(D_r, D_c)`` (``D_r`` is ``nw x nw``, ``D_c`` is ``nz x nz``; both the same ``D``
    for square structures) and ``G`` is ``nw x nz``, as in :class:`mulft.MuResult`.
    The eigenvalues of H are enclosed in verified discs (:func:`mulft.real.enclosures.eig_enclosure`);
    a disc that meets the imaginary axis (or whose centre satisfies
    ``|Re ev| <= rtol max(|ev|, floor ||H||_1)``) contributes both ends ``Im c -+ r`` of its
    height, so an interval ending there stops at the enclosure's edge. When no enclosure is
    available (defective eigenvalues) only the relative tolerance is used. Extra frequencies only
    shorten intervals (safe). Raises ValueError when ``R = Phi(inf)`` is singular (then perturb
    ``beta``).

    Parameters
    ----------
    a, b_w, c_z, d_zw : ndarray
        Plant blocks.
    dd : (ndarray, ndarray)
        The scalings ``(D_r, D_c)``.
    g : ndarray
        The scaling ``G``.
    beta : float
        The level.
    rtol : float
        Relative tolerance of the imaginary-axis test.
    return_discs : bool
        Return an array of shape ``(m, 2)`` instead: the frequency range ``[lo, hi]`` (rad/s,
        clipped at 0) covered by each enclosure that meets the axis (``lo == hi`` for points
        found by the tolerance only).
    floor : float
        Floor of the scale of that test, relative to ``||H||_1``.
    """
    nx = a.shape[0]
    if nx == 0:
        return np.zeros(0)
    d_r, d_c = (np.asarray(x, complex) for x in dd)
    g = np.asarray(g, complex)
    lc = None
    if d_r.shape == d_c.shape and np.allclose(d_r, d_c, rtol=0, atol=0):
        # congruence with D = L L^H (exact): D -> I, G -> L^-1 G L^-H, Bw -> Bw L^-H,
        # Cz -> L^H Cz, Dzw -> L^H Dzw L^-H; the crossings are unchanged, the conditioning is not
        try:
            lc = np.linalg.cholesky((d_r + d_r.conj().T) / 2)
        except np.linalg.LinAlgError:
            lc = None
        if lc is not None:
            li = np.linalg.inv(lc)
            b_w = b_w @ li.conj().T
            c_z = lc.conj().T @ c_z
            d_zw = lc.conj().T @ d_zw @ li.conj().T
            g = li @ g @ li.conj().T
            d_r = d_c = np.eye(d_r.shape[0], dtype=complex)
    r = dg_phi(d_zw.astype(complex), (d_r, d_c), g, beta)
    r = (r + r.conj().T) / 2
    if lc is not None:
        # D = I after the congruence: R is singular when an eigenvalue is tiny against that
        # unit scale (a large G may give huge eigenvalues, which R^-1 handles fine; inaccurate
        # eigenvalues of H only add crossing candidates, i.e. shorter intervals)
        if np.abs(np.linalg.eigvalsh(r)).min() < 1e-9 * beta**2:
            raise ValueError("Phi(inf) is singular at this level")
    elif np.linalg.cond(r) > 1e12:
        raise ValueError("Phi(inf) is singular at this level")
    q = c_z.conj().T @ d_c @ c_z
    s = c_z.conj().T @ (d_c @ d_zw - 1j * g.conj().T)
    ri = np.linalg.inv(r)
    bb = b_w.astype(complex)
    h = np.block([
        [a - bb @ ri @ s.conj().T, -bb @ ri @ bb.conj().T],
        [-q + s @ ri @ s.conj().T, -a.conj().T + s @ ri @ bb.conj().T],
    ])
    scale = max(np.linalg.norm(h, 1), 1e-300)
    cen, rad = eig_enclosure(h)
    if np.all(np.isfinite(rad)):
        # verified: every eigenvalue lies in a disc (cen, rad); a disc that meets the axis is a
        # possible crossing over its whole height, so both of its ends are returned (the
        # interval around a sample point then stops at the disc's edge, not at its centre)
        hit = np.abs(cen.real) <= np.maximum(rad, rtol * np.maximum(np.abs(cen), floor * scale))
        lo, hi = cen[hit].imag - rad[hit], cen[hit].imag + rad[hit]
        keep = hi >= 0  # s = j w; negative w belong to Phi(-w), a different problem
        discs = np.column_stack([np.maximum(lo[keep], 0.0), hi[keep]])
        if return_discs:
            return discs
        return np.unique(discs.ravel())
    ev = cen  # no enclosure (defective / clustered eigenvalues): relative tolerance only
    on_axis = np.abs(ev.real) <= rtol * np.maximum(np.abs(ev), floor * scale)
    w = ev[on_axis].imag  # s = j w; negative w belong to Phi(-w), a different problem
    w = np.unique(np.abs(w[w > -rtol * scale]))
    return np.column_stack([w, w]) if return_discs else w


def _interval_at(plant, m0, w0, d, g, level, omega_scale):
    """Certified interval around w0 at `level` from (D, G), or None."""
    a, b_w, c_z, d_zw = plant
    ok, _ = negative_definite_pencil(dg_phi(m0, d, g, level), d[0])
    if not ok:
        return None
    try:
        discs = hamiltonian_crossings(a, b_w, c_z, d_zw, d, g, level, return_discs=True)
    except ValueError:
        return None
    if np.any((discs[:, 0] < w0 * (1 + 1e-12)) & (discs[:, 1] > w0 * (1 - 1e-12))):
        return None  # an enclosure covers w0 itself: a crossing may sit arbitrarily close
    below = discs[:, 1][discs[:, 1] < w0 * (1 - 1e-12)]
    above = discs[:, 0][discs[:, 0] > w0 * (1 + 1e-12) + 1e-300]
    lo = float(below.max()) if below.size else 0.0
    hi = float(above.min()) if above.size else np.inf
    if not np.isfinite(hi):
        rinf = dg_phi(d_zw.astype(complex), d, g, level)
        if not negative_definite_pencil(rinf, d[0])[0]:
            hi = max(w0, omega_scale) * 1e3
    # sampled sanity check inside the interval (guards against a missed imaginary eigenvalue)
    top = hi if np.isfinite(hi) else max(w0, omega_scale) * 1e4
    samples = np.unique(np.concatenate([np.linspace(lo, top, 7)[1:-1],
                                        np.geomspace(max(lo, 1e-6 * omega_scale), top, 7)[1:-1]]))
    samples = samples[(samples > lo) & (samples < top)]
    if samples.size:
        try:
            ms = plant_freqresp(a, b_w, c_z, d_zw, samples)
        except ValueError:
            return None
        for m in ms:
            if not negative_definite_pencil(dg_phi(m, d, g, level), d[0])[0]:
                return None
    return CertifiedInterval(lo, hi, float(level), float(w0))


def _identity_certificate(m):
    nz, nw = m.shape
    return (np.eye(nw, dtype=complex), np.eye(nz, dtype=complex)), np.zeros((nw, nz), complex)


def _certificate(res, m, structure):
    """((D_r, D_c), G) from a MuResult, falling back to (I, I), 0 (the sigma_max bound)."""
    nz, nw = m.shape
    d_r = getattr(res, "D", None)
    d_c = getattr(res, "D_c", None)
    if d_c is None and isinstance(d_r, np.ndarray) and nz == nw:
        d_c = d_r
    g = getattr(res, "G", None)
    if (isinstance(d_r, np.ndarray) and d_r.shape == (nw, nw) and isinstance(d_c, np.ndarray)
            and d_c.shape == (nz, nz)):
        g = g if isinstance(g, np.ndarray) and g.shape == (nw, nz) else np.zeros((nw, nz))
        return (d_r.astype(complex), d_c.astype(complex)), g.astype(complex)
    return _identity_certificate(m)


def certify_interval(plant, m0, w0, res, level, structure, omega_scale=1.0):
    """Interval around ``w0`` certified at ``level`` by the certificate of ``res`` (a MuResult);
    falls back to ``D = I, G = 0``. Returns a :class:`CertifiedInterval` or None.

    Parameters
    ----------
    plant : (A, Bw, Cz, Dzw)
        Plant blocks.
    m0 : ndarray
        ``M(j w0)``.
    w0 : float
        Frequency (rad/s) of the certificate.
    res : MuResult
        A result with the scalings ``D``, ``G`` (``D_c``) at ``w0``.
    level : float
        The level to certify.
    structure : BlockStructure
        The block structure.
    omega_scale : float
        Typical frequency (rad/s) for relative tolerances.
    """
    d, g = _certificate(res, m0, structure)
    iv = _interval_at(plant, m0, w0, d, g, level, omega_scale)
    if iv is None:
        d1, g1 = _identity_certificate(m0)
        if not (np.allclose(d[0], d1[0]) and np.allclose(g, g1)):
            iv = _interval_at(plant, m0, w0, d1, g1, level, omega_scale)
    return iv


def gap_probe(gap, intervals, omega_scale):
    """Frequency [rad/s] at which to probe an uncovered gap (lo, hi) of the axis next.

    Parameters
    ----------
    gap : (float, float)
        The gap (from :func:`first_gap`).
    intervals : list of CertifiedInterval
        The intervals certified so far.
    omega_scale : float
        Typical frequency (rad/s) used to step into an unbounded gap.
    """
    g0, g1 = gap
    if g0 == 0 and not any(iv.contains(0.0) for iv in intervals):
        return 0.0
    if np.isinf(g1):
        return max(2 * g0, g0 + omega_scale)
    if g1 - g0 <= 1e-9 * max(g1, 1e-300):
        return g0
    if g0 > 0 and g1 > 10 * g0:
        return float(np.sqrt(g0 * g1))
    return 0.5 * (g0 + g1)


def guarded_intervals(intervals, guard=1e-7):
    """The intervals shrunk by a relative guard band (``lo (1 + guard)``, ``hi (1 - guard)``; an
    interval whose centre frequency falls outside is dropped; ``lo = 0`` stays closed). A cover
    is only accepted when these still cover the axis: two intervals that merely touch (ends equal
    to round-off, e.g. a certificate whose ``lambda_max(Phi)`` touches 0 at one frequency) leave
    a point that no certificate covers strictly, and the cover goes on to probe it.

    Parameters
    ----------
    intervals : list of CertifiedInterval
        The certified intervals.
    guard : float
        Relative guard band.
    """
    out = []
    for iv in intervals:
        lo = iv.lo * (1 + guard) if iv.lo > 0 else 0.0
        hi = iv.hi * (1 - guard) if np.isfinite(iv.hi) else np.inf
        if (lo < iv.omega0 or lo == 0.0) and iv.omega0 < hi:
            out.append(CertifiedInterval(lo, hi, iv.level, iv.omega0))
    return out


def first_gap(intervals):
    """First uncovered point/range of [0, inf]: (g0, g1) or None when covered.

    Parameters
    ----------
    intervals : list of CertifiedInterval
        The certified intervals.
    """
    cur, cur_closed = 0.0, True  # need to cover `cur` itself when cur_closed
    ivs = sorted(intervals, key=lambda iv: iv.lo)
    while True:
        best = None
        for iv in ivs:
            inside = iv.contains(cur) if cur_closed else (iv.lo <= cur < iv.hi)
            if inside and (best is None or iv.hi > best.hi):
                best = iv
        if best is None:
            nxt = [iv.lo for iv in ivs if iv.lo > cur]
            return (cur, min(nxt) if nxt else np.inf)
        if np.isinf(best.hi):
            return None
        cur, cur_closed = best.hi, True


def certify_axis(plant, structure, solver, level, seeds=(), *, tol=1e-3, etol=2e-3,
                 max_solves=60, omega_scale=1.0, mu_options=None) -> AxisCertificate:
    """Cover ``[0, inf]`` with intervals on which ``mu <= level`` (raising ``level`` if needed).

    Parameters
    ----------
    plant : (A, Bw, Cz, Dzw)
    structure : BlockStructure
    solver : callable
        ``solver(M, structure, tol=..., **mu_options) -> MuResult`` (with ``D``, ``G``).
    level : float
        Target level (e.g. ``(1 + etol) * peak upper bound`` of a sweep).
    seeds : iterable of (omega, M, MuResult)
        Points with certificates already computed (a sweep).
    etol : float
        When a gap point has ``upper >= level`` the level is raised to ``(1 + etol) * upper``.
    max_solves : int
        Budget of new mu evaluations.
    tol : float
        Relative gap target of the solver.
    omega_scale : float
        Typical frequency (rad/s) used to step into unbounded gaps.
    mu_options : dict, optional
        Passed to the solver.

    Returns
    -------
    AxisCertificate
    """
    a, b_w, c_z, d_zw = plant
    opts = dict(mu_options or {})
    intervals, n_solves, worst = [], 0, np.nan
    level = float(level)
    for w0, m0, res in seeds:
        if np.isfinite(w0) and float(res.upper) < level:
            iv = certify_interval(plant, m0, w0, res, level, structure, omega_scale)
            if iv is not None:
                intervals.append(iv)
    while True:
        gap = first_gap(intervals)
        if gap is None:
            return AxisCertificate(level, True, intervals, [], n_solves, worst_omega=worst)
        if n_solves >= max_solves:
            gaps, cover = [], list(intervals)
            while gap is not None and len(gaps) < 50:
                gaps.append(gap)
                hi = gap[1] if gap[1] > gap[0] else gap[0] * (1 + 1e-9) + 1e-12
                cover.append(CertifiedInterval(gap[0], hi, np.inf, gap[0]))
                cover.append(CertifiedInterval(max(gap[0] - 1e-12, 0), hi, np.inf, gap[0]))
                gap = first_gap(cover)
            return AxisCertificate(level, False, intervals, gaps, n_solves, worst_omega=worst)
        w = gap_probe(gap, intervals, omega_scale)
        try:
            m = plant_freqresp(a, b_w, c_z, d_zw, np.array([w]))[0]
        except ValueError:
            return AxisCertificate(np.inf, False, intervals, [gap], n_solves, worst_omega=w)
        res = solver(m, structure, tol=tol, **opts)
        n_solves += 1
        if float(res.upper) >= level:
            level = (1 + etol) * float(res.upper)
            worst = w
        iv = certify_interval(plant, m, w, res, level, structure, omega_scale)
        if iv is None:
            # the certificate does not hold strictly at this level: raise it slightly
            level *= 1 + etol
            iv = certify_interval(plant, m, w, res, level, structure, omega_scale)
        if iv is not None:
            intervals.append(iv)
