"""Fallback lower bound of a skewed margin: bisection on the scale, one mu sweep per step.

Used by :func:`mulft.worst_case_margin` when the certified skewed D-G margin
(:func:`mulft.real.skewed.certified_skewed_margin`) does not apply (non-square structure, a scaled
block that is not a real scalar) or fails: each bisection step scales the named blocks by
``alpha`` (:func:`mulft.real.crossing.scale_blocks`), sweeps mu upper bounds over a frequency grid and,
with ``certify=True``, covers ``[0, inf]`` with Hamiltonian intervals
(:func:`mulft.real.intervals.certify_axis`).
"""

from __future__ import annotations

import numpy as np

from mulft.real.crossing import scale_blocks
from mulft.real.intervals import certify_axis
from mulft.sweep import mu_sweep, plant_freqresp

__all__: list = []


def bisection_lower(plant, scaled, upper, grid, f, *, tol, rtol, max_bisect, certify, rng,
                     max_solves, **mu_options):
    """Fallback lower bound: bisection on ``alpha``, each step a mu sweep (+ interval cover)
    of the model with the scaled blocks times ``alpha``. Returns ``(lower, message)``."""
    a, b_w, c_z, d_zw, st = plant
    fixed = [n for n in st.names if n not in scaled]
    up_opts = dict(mu_options)
    up_opts.setdefault("lower", False)

    def stable_at(alpha):
        b2, d2 = scale_blocks(b_w, d_zw, st, {n: alpha for n in scaled})
        pl = (a, b2, c_z, d2, st)
        sw = mu_sweep(pl, grid, tol=tol, progress=False, solver=f, rng=rng, refine_evals=6,
                      **up_opts)
        if sw.peak_upper >= 1:
            return False
        if not certify:
            return True
        seeds = list(zip(sw.omega, plant_freqresp(*pl[:4], sw.omega), sw.results))
        lev = min(max(sw.peak_upper * 1.002, sw.peak_upper + 1e-9), 1 - 1e-9)
        cert = certify_axis(pl[:4], st, f, lev, seeds, tol=tol, max_solves=max_solves,
                            mu_options={"rng": rng, **up_opts})
        return bool(cert.certified and cert.level < 1)

    if fixed and not stable_at(0.0):
        return 0.0, "the fixed blocks alone are not certified stable at unit size"
    lo = 0.0
    hi = upper if np.isfinite(upper) else 1e3
    trial = hi / (1 + rtol)
    if stable_at(trial):
        return trial, ""
    for _ in range(max_bisect):
        if hi - lo <= rtol * hi:
            break
        mid = 0.5 * (lo + hi) if lo > 0 else hi / 2
        if stable_at(mid):
            lo = mid
        else:
            hi = mid
    return lo, ""
