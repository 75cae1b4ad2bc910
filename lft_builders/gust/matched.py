"""Matched-filter worst gust (Papoulis) for one output, and its worst case over a parameter box.

For a given gust history of energy ``E = int w_g^2 dt`` the matched input
``w_M(t) = sqrt(E) h(t0 - t) / ||h||_2`` (``h`` the impulse response from the gust to the output)
has the same energy and gives the largest possible output ``sqrt(E) ||h||_2`` at ``t0``
(Mastroddi et al., "Linearized aeroelastic gust response analysis of a launch vehicle",
J. Spacecraft and Rockets, Eqs. 21-25 and Fig. 14; Papoulis, IEEE Trans. Circuit Theory 17(2),
1970). The channel must be strictly proper: pass accelerations through
:func:`lft_builders.gust.model.band_limited`.

Over an uncertain parameter box the worst matched peak ``sqrt(E) max_p ||h_p||_2`` is an
H2-type quantity that mu does not bound; :func:`worst_matched_peak` *searches* it (box corners,
the worst-case-gain parameter set, a coordinate search on the H2 norm from the Gramian). The
result is a lower bound reached at a named parameter set, labelled as a search, not a certificate.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from mulft.h2 import h2_norm, matched_filter, simulate_lti

from lft_builders.gust.model import GustStateSpace

__all__ = ["GustMatchedFilter", "gust_matched_filter", "WorstMatchedPeak", "worst_matched_peak"]


@dataclass
class GustMatchedFilter:
    """Given gust, energy-equivalent matched gust, both responses and the predicted peak.

    Attributes
    ----------
    t_s : ndarray (n_t,)
        Uniform time grid [s], from 0.
    given_mps, matched_mps : ndarray (n_t,)
        Given gust history and the matched gust of equal energy (zero after the matching time) [m/s].
    y_given, y_matched : ndarray (n_t,)
        Output response to each (in the output's units).
    energy_m2ps : float
        Gust energy ``E = int w_g^2 dt`` of the given history [m^2/s].
    h2_norm : float
        ``||h||_2`` of the gust-to-output impulse response.
    peak_predicted : float
        Largest output any gust of energy ``E`` can give, ``sqrt(E) ||h||_2``.
    peak_simulated, peak_given : float
        Peak ``|y|`` simulated for the matched and for the given gust.
    output_name : str
        Name of the output analysed.
    """

    t_s: np.ndarray
    given_mps: np.ndarray
    matched_mps: np.ndarray
    y_given: np.ndarray
    y_matched: np.ndarray
    energy_m2ps: float
    h2_norm: float
    peak_predicted: float
    peak_simulated: float
    peak_given: float
    output_name: str

    @property
    def amplification(self) -> float:
        """Worst (matched) peak over the given gust's peak response."""
        return self.peak_predicted / self.peak_given if self.peak_given > 0 else np.inf

    def to_dict(self) -> dict:
        return {"output": self.output_name, "energy_m2_per_s": self.energy_m2ps,
                "h2_norm": self.h2_norm, "peak_predicted": self.peak_predicted,
                "peak_simulated": self.peak_simulated, "peak_given": self.peak_given,
                "amplification": self.amplification,
                "matched_input_energy_m2_per_s": float(np.trapezoid(self.matched_mps**2, self.t_s))}

    def plot(self, ax=None):
        """The launch-vehicle study's Fig. 14: (a) inputs, (b) responses and the estimated peak."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
        a1, a2 = ax
        a1.plot(self.t_s, self.given_mps, label="given gust")
        a1.plot(self.t_s, self.matched_mps, label="energy-equivalent matched gust")
        a1.set_ylabel("gust velocity [m/s]")
        a1.legend(fontsize=7)
        a2.plot(self.t_s, self.y_given, label="response to the given gust")
        a2.plot(self.t_s, self.y_matched, label="response to the matched gust")
        a2.axhline(self.peak_predicted, ls="--", c="k", lw=0.8,
                   label=f"estimated peak sqrt(E)||h||_2 = {self.peak_predicted:.4g}")
        a2.set_xlabel("t [s]")
        a2.set_ylabel(self.output_name)
        a2.legend(fontsize=7)
        return ax


def gust_matched_filter(gss: GustStateSpace, output: int, t_s, gust_mps, *,
                        t0_s: float | None = None) -> GustMatchedFilter:
    """Matched-filter analysis of one output for the energy of a given gust history.

    Parameters
    ----------
    gss : GustStateSpace
        Strictly proper in the chosen output (``d = 0``).
    output : int
        Output index.
    t_s : array
        Uniform time grid of the given gust [s], from 0.
    gust_mps : array
        Given gust history [m/s].
    t0_s : float, optional
        Matching time (end of the matched input), default the end of ``t_s`` less the decay
        window, i.e. ``min(t_end / 2, 5 / slowest decay rate)``.

    Returns
    -------
    GustMatchedFilter
    """
    t = np.asarray(t_s, float)
    w = np.asarray(gust_mps, float)
    if t.shape != w.shape:
        raise ValueError(f"t_s {t.shape} and gust_mps {w.shape} differ")
    dt = t[1] - t[0]
    energy = float(np.trapezoid(w * w, t))
    ev = gss.poles()
    t0 = min(t[-1] / 2, 5.0 / np.min(-ev.real)) if t0_s is None else float(t0_s)
    c = gss.c[[output]]
    mf = matched_filter(gss.a, gss.b, c, energy, t0, dt)
    n = t.size
    xm = np.zeros(n)
    m = min(n, mf.input.size)
    xm[:m] = mf.input[:m]
    y_m, _ = simulate_lti(gss.a, gss.b, c, np.zeros((1, 1)), t, xm)
    y_g, _ = simulate_lti(gss.a, gss.b, c, gss.d[[output]], t, w)
    return GustMatchedFilter(t, w, xm, y_g[:, 0], y_m[:, 0], energy, mf.h2_norm,
                             mf.peak_predicted, float(np.abs(y_m).max()), float(np.abs(y_g).max()),
                             gss.output_names[output])


@dataclass
class WorstMatchedPeak:
    """Largest matched-filter peak found over the parameter box (a search: a lower bound).

    Attributes
    ----------
    peak : float
        Worst peak found, ``sqrt(E) max ||h_p||_2`` (output units).
    h2_norm : float
        The largest ``||h_p||_2`` found.
    nominal_peak : float
        ``sqrt(E) ||h||_2`` at the box centre.
    worst_values : dict
        Physical parameter values ``{name: value}`` where ``peak`` is reached.
    n_evaluations : int
        Number of H2-norm evaluations of the search.
    energy_m2ps : float
        Gust energy ``E`` [m^2/s].
    method : str
        How the value was found (a search, not a certified bound).
    """

    peak: float
    h2_norm: float
    nominal_peak: float
    worst_values: dict
    n_evaluations: int
    energy_m2ps: float
    method: str = "search (corners, worst-gain set, coordinate search); not certified"

    def to_dict(self) -> dict:
        return {"peak": self.peak, "h2_norm": self.h2_norm, "nominal_peak": self.nominal_peak,
                "worst_values": dict(self.worst_values), "n_evaluations": self.n_evaluations,
                "energy_m2_per_s": self.energy_m2ps, "method": self.method}


def worst_matched_peak(build, parameters, output: int, energy_m2ps: float, *, start=None,
                       sweeps: int = 2) -> WorstMatchedPeak:
    """Search the parameter box for the largest ``sqrt(E) ||h||_2`` of one output.

    Parameters
    ----------
    build : callable
        ``build({name: physical value}) -> GustStateSpace`` (strictly proper in ``output``).
    parameters : sequence of Parameter
        Uncertain parameters (``name``, ``center``, ``radius``) spanning the box.
    output : int
        Output index.
    energy_m2ps : float
        Gust energy ``int w_g^2 dt`` [m^2/s].
    start : dict, optional
        A physical parameter set to start from (e.g. the worst-case-gain set).
    sweeps : int
        Coordinate-search sweeps.

    Returns
    -------
    WorstMatchedPeak
    """
    pars = list(parameters)
    n_eval = 0

    def h2(x):
        nonlocal n_eval
        n_eval += 1
        g = build({p.name: p.center + p.radius * xi for p, xi in zip(pars, x)})
        if not g.is_stable():
            return np.inf
        return h2_norm(g.a, g.b, g.c[[output]])

    pts = [np.zeros(len(pars))] + [np.array(c) for c in itertools.product((-1.0, 1.0), repeat=len(pars))]
    if start is not None:
        pts.append(np.array([(start[p.name] - p.center) / p.radius for p in pars]))
    vals = [h2(x) for x in pts]
    nominal = vals[0]
    x = np.array(pts[int(np.argmax(vals))], float)
    best = max(vals)
    for _ in range(sweeps):
        for i in range(x.size):
            def neg(v, i=i):
                y = x.copy()
                y[i] = v
                return -h2(y)

            r = minimize_scalar(neg, bounds=(-1, 1), method="bounded", options={"xatol": 1e-4})
            if -r.fun > best:
                best, x[i] = -r.fun, r.x
    se = np.sqrt(energy_m2ps)
    return WorstMatchedPeak(float(se * best), float(best), float(se * nominal),
                            {p.name: float(p.center + p.radius * xi) for p, xi in zip(pars, x)},
                            n_eval, float(energy_m2ps))
