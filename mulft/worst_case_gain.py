"""Certified worst-case gain of an uncertain state-space model over its parameter box.

The analogue of MATLAB's ``wcgain``: for ``y = Fu(P, Delta) u`` with the real parameters of
``Delta`` in their box (normalised ``|delta_i| <= 1``), bound

    gamma_wc = sup_Delta  sup_w  sigma_max( H_Delta(j w) )

from above with a certificate and from below with a parameter set that reaches it.

**Upper bound (robust performance, skewed mu).** Close the performance channel with a full complex
block ``Delta_p`` (``u = Delta_p y / gamma``): by the main loop theorem, if the centre model is
stable and ``mu(M_gamma(j w)) < 1`` for every ``w`` in ``[0, inf]`` with respect to
``diag(Delta_parameters, Delta_p)`` -- the parameter blocks fixed at the box, the performance block
scaled by ``1/gamma`` -- then every model in the box is stable and has ``||H_Delta||_inf < gamma``.
The ``mu < 1`` statement is certified on whole frequency intervals by constant D-G scalings and the
Hamiltonian test of :mod:`mulft.real.intervals` (no frequency grid is trusted), the intervals covering
``[0, inf]``. If a cover fails at ``gamma`` the level is raised and the cover is tried again.

**Lower bound (verified worst set).** The parameter box is sampled (centre, corners when there are
few parameters, random points), the best sample and the parameter part of a mu lower-bound
perturbation at the peak frequency are polished by a coordinate search, and the winner's gain is
re-computed by a plain numpy frequency response of the closed model: that number is what
``lower`` reports (a gain actually reached at a named parameter set and frequency).

Examples
--------
A lightly damped mode whose damping ratio is uncertain, ``zeta in [0.02, 0.06]``:
the worst gain ``1 / (2 zeta_min sqrt(1 - zeta_min^2))`` = 25.005 at ``zeta = 0.02``.

>>> import numpy as np
>>> from mulft import Parameter, UncertainStateSpace
>>> z = Parameter("zeta", 0.04, 0.02, 0.06)
>>> A = np.array([[0.0, 1.0], [-1.0, 0.0]]) + np.array([[0.0], [-2.0]]) @ z @ np.array([[0.0, 1.0]])
>>> sys = UncertainStateSpace.from_matrices(A, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]))
>>> r = worst_case_gain(sys, rtol=0.01)
>>> r.certified, round(r.lower, 2), r.lower <= r.upper <= 1.01 * r.lower
(True, 25.01, True)
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import minimize_scalar

from mulft.blocks import BlockStructure, ComplexFull
from mulft.plant import close_blocks, default_frequency_grid, plant_freqresp
from mulft.real.intervals import certify_axis
from mulft.mu import mu
from mulft.serialize import json_float

__all__ = ["WorstCaseGain", "worst_case_gain", "channel_plant"]


@dataclass
class WorstCaseGain:
    """Certified bounds on the worst-case (H-infinity) gain over the parameter box.

    Attributes
    ----------
    upper : float
        Certified bound: every model in the box is stable and ``||H||_inf < upper``
        (``inf`` and ``certified=False`` when no cover was found).
    lower : float
        Gain reached at ``worst_values`` and ``worst_omega_rad_s`` (numpy frequency response).
    certified : bool
        The interval cover of ``[0, inf]`` at ``upper`` succeeded (nominal stable).
    worst_delta, worst_values : dict
        Worst parameter set, normalised (``[-1, 1]``) and physical.
    worst_omega_rad_s : float
    nominal_gain : float
        Peak gain at the box centre (grid plus local refinement).
    sampled_gains : ndarray
        Peak gains of the sampled parameter sets (grid plus local refinement).
    axis : dict
        The interval cover (:class:`mulft.real.intervals.AxisCertificate` as a dict) of the final level.
    n_rounds : int
        Cover attempts.
    timings : dict
    method : str
    """

    upper: float
    lower: float
    certified: bool
    worst_delta: dict
    worst_values: dict
    worst_omega_rad_s: float
    nominal_gain: float
    sampled_gains: np.ndarray
    axis: dict = field(default_factory=dict, repr=False)
    n_rounds: int = 0
    timings: dict = field(default_factory=dict)
    method: str = "skewed mu, full complex performance block, Hamiltonian interval cover"
    _curves: dict = field(default_factory=dict, repr=False)

    @property
    def gap(self) -> float:
        """``upper / lower - 1``."""
        return self.upper / self.lower - 1 if self.lower > 0 else np.inf

    def to_dict(self) -> dict:
        return {"upper": json_float(self.upper, inf_as=None), "lower": json_float(self.lower, inf_as=None),
                "gap": json_float(self.gap, inf_as=None),
                "certified": bool(self.certified),
                "worst_delta": {k: float(v) for k, v in self.worst_delta.items()},
                "worst_values": {k: float(v) for k, v in self.worst_values.items()},
                "worst_omega_rad_s": json_float(self.worst_omega_rad_s, inf_as=None),
                "nominal_gain": json_float(self.nominal_gain, inf_as=None),
                "sampled_gains": [float(g) for g in self.sampled_gains],
                "n_rounds": int(self.n_rounds), "timings_s": dict(self.timings),
                "method": self.method, "axis": self.axis}

    def plot(self, ax=None):
        """Gain vs frequency at the centre and at the worst set, with the certified bound."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        for key, lab in (("nominal", "centre of the box"), ("worst", "worst parameter set")):
            if key in self._curves:
                w, g = self._curves[key]
                ax.semilogy(w, g, label=lab)
        if np.isfinite(self.upper):
            ax.axhline(self.upper, ls="--", c="k", lw=0.8,
                       label=f"certified bound {self.upper:.4g}" if self.certified else "bound")
        ax.set_xlabel("omega [rad/s]")
        ax.set_ylabel("gain")
        ax.legend()
        return ax


def channel_plant(sys, outputs=None, inputs=None, gamma: float = 1.0):
    """Plant of ``diag(Delta_parameters, Delta_p)`` for the channel ``inputs -> outputs``.

    Parameters
    ----------
    sys : UncertainStateSpace
    outputs, inputs : sequence of int, optional
        Performance outputs / inputs (default: all).
    gamma : float
        Performance level: the performance outputs are divided by ``gamma``.

    Returns
    -------
    (A, Bw, Cz, Dzw, structure)
        With the parameter blocks first and the block ``ComplexFull("perf", nu, ny)`` last.
    """
    outs = list(range(sys.n_outputs)) if outputs is None else [int(i) for i in outputs]
    ins = list(range(sys.n_inputs)) if inputs is None else [int(i) for i in inputs]
    if not outs or not ins or max(outs) >= sys.n_outputs or max(ins) >= sys.n_inputs or \
            min(outs + ins) < 0:
        raise ValueError(f"channel outputs {outs} / inputs {ins} outside the system's "
                         f"{sys.n_outputs} outputs and {sys.n_inputs} inputs")
    if "perf" in sys.structure.names:
        raise ValueError("the system already has a block named 'perf'")
    g = float(gamma)
    b = np.hstack([sys.b_w, sys.b_u[:, ins]])
    c = np.vstack([sys.c_z, sys.c_y[outs] / g])
    d = np.block([[sys.d_zw, sys.d_zu[:, ins]], [sys.d_yw[outs] / g, sys.d_yu[np.ix_(outs, ins)] / g]])
    st = BlockStructure(list(sys.structure.blocks) + [ComplexFull("perf", len(ins), len(outs))])
    return sys.a, b, c, d, st


@dataclass
class _Scaled:
    """D-scaled sigma_max bound (``G = 0``) in the MuResult form the interval cover reads."""

    upper: float
    D: np.ndarray
    D_c: np.ndarray
    G: np.ndarray
    lower: float = 0.0


def _balanced_bound(m, n_iter=30):
    """Diagonal Osborne balancing ``s`` (one entry per row: admissible for scalar blocks and for a
    1x1 performance block) and ``sigma_max(S M S^-1)``."""
    n = m.shape[0]
    s = np.ones(n)
    a = np.abs(m) ** 2
    np.fill_diagonal(a, 0.0)
    for _ in range(n_iter):
        for i in range(n):
            rs = float(np.sum(s[i] ** 2 * a[i] / s**2))
            cs = float(np.sum(a[:, i] * s**2 / s[i] ** 2))
            if rs > 0 and cs > 0:
                s[i] *= (cs / rs) ** 0.25
        s = np.clip(s / np.exp(np.mean(np.log(s))), 1e-6, 1e6)
    return s, float(np.linalg.norm((s[:, None] * m) / s[None, :], 2))


def _fast_mu(structure, fast_level):
    """mu solver for the cover: a balanced sigma_max bound when it is far below 1, else mu()."""
    square = structure.is_square and all(b.is_scalar or (b.rows == 1 and b.cols == 1)
                                         for b in structure.blocks)

    def solve(m, st, tol=1e-3, **opts):
        if square:
            s, ub = _balanced_bound(m)
            if ub < fast_level:
                d = np.diag(s**2).astype(complex)
                return _Scaled(ub, d, d, np.zeros(m.shape[::-1], complex))
        return mu(m, st, tol=tol, lower=False, **opts)

    return solve


def _closed(plant, names, delta):
    a, b, c, d, _ = close_blocks(*plant, {n: float(v) for n, v in zip(names, delta)})
    return a, b, c, d


def _peak(ch, grid):
    """(gain, omega) peak of sigma_max on the grid, refined by a bounded 1-D search."""
    a, b, c, d = ch
    if a.size and np.max(np.linalg.eigvals(a).real) >= 0:
        return np.inf, np.nan
    g = np.linalg.norm(plant_freqresp(a, b, c, d, grid), ord=2, axis=(1, 2))
    i = int(np.argmax(g))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    if hi <= lo:
        return float(g[i]), float(grid[i])

    def neg(w):
        return -np.linalg.norm(plant_freqresp(a, b, c, d, np.array([w]))[0], 2)

    r = minimize_scalar(neg, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10 * hi})
    if -r.fun > g[i]:
        return float(-r.fun), float(r.x)
    return float(g[i]), float(grid[i])


def _samples(n_par, n_samples, rng):
    pts = [np.zeros(n_par)]
    if n_par and 2 ** n_par <= max(n_samples, 1):
        pts += [np.array(c, float) for c in itertools.product((-1.0, 1.0), repeat=n_par)]
    n_rand = max(n_samples - len(pts), 0)
    if n_par and n_rand:
        pts += list(rng.uniform(-1.0, 1.0, (n_rand, n_par)))
    return pts


def _polish(plant, names, delta, grid, sweeps=2):
    """Coordinate search on [-1, 1]^n maximising the peak gain."""
    delta = np.array(delta, float)
    best = _peak(_closed(plant, names, delta), grid)[0]
    for _ in range(sweeps):
        old = best
        for i in range(delta.size):
            def neg(x, i=i):
                t = delta.copy()
                t[i] = x
                g = _peak(_closed(plant, names, t), grid)[0]
                return -g if np.isfinite(g) else -1e300

            r = minimize_scalar(neg, bounds=(-1.0, 1.0), method="bounded", options={"xatol": 1e-4})
            for x in (r.x, -1.0, 1.0):
                v = -neg(x)
                if v > best:
                    best, delta[i] = v, x
        if best <= old * (1 + 1e-9):
            break
    return delta, best


def worst_case_gain(sys, *, outputs=None, inputs=None, rtol: float = 0.01, n_samples: int = 32,
                    omega=None, rng=0, max_rounds: int = 8, max_solves: int = 120,
                    mu_tol: float = 1e-3) -> WorstCaseGain:
    """Certified worst-case gain of ``inputs -> outputs`` over the real-parameter box.

    Parameters
    ----------
    sys : UncertainStateSpace
        Model whose Delta holds real parameter blocks (normalised to ``[-1, 1]``); its centre
        (``Delta = 0``) must be stable.
    outputs, inputs : sequence of int, optional
        The channel (default all outputs and inputs; the gain is ``sigma_max``).
    rtol : float
        Target gap: the first level tried is ``(1 + rtol/2)`` times the verified lower bound.
    n_samples : int
        Parameter sets sampled for the lower bound (centre, corners when ``2^n <= n_samples``,
        random points).
    omega : array, optional
        Frequency grid [rad/s] used by the *lower* bound search only (default from the poles).
        The upper bound never relies on it.
    rng : int or Generator
    max_rounds : int
        Cover attempts with raised levels before giving up (then ``certified=False``).
    max_solves : int
        mu evaluations per cover attempt.
    mu_tol : float
        Gap target of each mu evaluation.

    Returns
    -------
    WorstCaseGain

    Raises
    ------
    ValueError
        The centre model is unstable, bad channel, or a non-real parameter block.
    """
    t0 = time.perf_counter()
    rng = np.random.default_rng(rng)
    if not sys.structure.is_real:
        raise ValueError("worst_case_gain expects real parameter blocks only")
    if sys.a.size and np.max(np.linalg.eigvals(sys.a).real) >= 0:
        raise ValueError("the centre model (Delta = 0) is unstable: no finite worst-case gain")
    if not (0 < rtol < 1):
        raise ValueError(f"rtol must be in (0, 1), got {rtol}")
    plant = channel_plant(sys, outputs, inputs)
    names = [b.name for b in sys.structure.blocks]
    grid = default_frequency_grid(sys.a, 300) if omega is None else np.asarray(omega, float)
    # --- lower bound: samples, mu lower-bound candidate, polish ---------------------------------
    pts = _samples(len(names), n_samples, rng)
    gains = np.array([_peak(_closed(plant, names, p), grid)[0] for p in pts])
    nominal = float(gains[0])
    if not np.all(np.isfinite(gains)):
        bad = pts[int(np.argmax(~np.isfinite(gains)))]
        raise ValueError(f"a model in the box is unstable (normalised parameters {bad.tolist()}): "
                         "the worst-case gain is infinite")
    cands = [pts[int(np.argmax(gains))]]
    g0, w0 = _peak(_closed(plant, names, cands[0]), grid)
    a_g, b_g, c_g, d_g, st_g = channel_plant(sys, outputs, inputs, g0)
    m0 = plant_freqresp(a_g, b_g, c_g, d_g, np.array([w0]))[0]
    lb = mu(m0, st_g, tol=mu_tol)
    if lb.delta is not None and lb.lower > 0:
        parts = st_g.split(np.asarray(lb.delta))
        cands.append(np.clip([float(np.real(p[0, 0])) for p in parts[:-1]], -1.0, 1.0))
    best = max((_polish(plant, names, c, grid) for c in cands), key=lambda r: r[1])
    worst = best[0]
    ch = _closed(plant, names, worst)
    lower, w_worst = _peak(ch, grid)
    t1 = time.perf_counter()
    # --- upper bound: interval cover at level 1 of the gamma-scaled plant -----------------------
    gamma = lower * (1 + 0.5 * rtol)
    ok, rounds, ax = False, 0, {}
    scale = float(np.median(np.abs(np.linalg.eigvals(sys.a)))) if sys.a.size else 1.0
    while rounds < max_rounds:
        rounds += 1
        a_g, b_g, c_g, d_g, st_g = channel_plant(sys, outputs, inputs, gamma)
        cert = certify_axis((a_g, b_g, c_g, d_g), st_g, _fast_mu(st_g, 0.7), 1.0, tol=mu_tol, etol=2e-3,
                            max_solves=max_solves, omega_scale=max(scale, 1e-6))
        ax = cert.to_dict()
        if cert.certified and cert.level <= 1.0:
            ok = True
            break
        step = cert.level if np.isfinite(cert.level) and cert.level > 1 else 1 + rtol
        gamma *= max(step * (1 + 1e-3), 1 + 0.5 * rtol)
    upper = float(gamma) if ok else np.inf
    vals = {n: float(sys.parameters[n].physical(d)) if n in sys.parameters else float(d)
            for n, d in zip(names, worst)}
    wgrid = np.unique(np.concatenate([grid, [w_worst]]))
    curves = {"worst": (wgrid, np.linalg.norm(plant_freqresp(*ch, wgrid), ord=2, axis=(1, 2))),
              "nominal": (wgrid, np.linalg.norm(plant_freqresp(*_closed(
                  plant, names, np.zeros(len(names))), wgrid), ord=2, axis=(1, 2)))}
    return WorstCaseGain(upper, float(lower), ok, dict(zip(names, map(float, worst))), vals,
                         float(w_worst), nominal, gains, ax, rounds,
                         {"lower_s": t1 - t0, "upper_s": time.perf_counter() - t1}, _curves=curves)
