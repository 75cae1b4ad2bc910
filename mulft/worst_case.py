"""Skewed worst-case stability margins: only the named blocks are scaled, the others range over
their unit interval / ball (the skewed mu of Fan & Tits (1992); the flutter use of Lind & Brenner,
*Robust Aeroservoelastic Stability Analysis*, 1999).

The lower bound is the certified skewed D-G margin (:func:`mulft.real.skewed.certified_skewed_margin`);
when it does not apply, :func:`bisection_lower` bisects on the scale with one mu sweep (and, with
``certify=True``, a Hamiltonian interval cover, :func:`mulft.real.intervals.certify_axis`) per step.
"""

from __future__ import annotations

import time

import numpy as np

from mulft.plant import default_frequency_grid, plant_blocks
from mulft.real.intervals import certify_axis
from mulft.real.ray_search import real_ray_search
from mulft.real.skewed import scaled_names
from mulft.stability_margin import (
    StabilityMargin,
    balanced_states,
    delta_values,
    is_stable,
    physical_values,
    skewed_lower,
    unstable_margin,
    verify_destabilizing,
)
from mulft.sweep import mu_solver, mu_sweep

__all__ = ["worst_case_margin", "bisection_lower"]


def worst_case_margin(sys, scaled, *, omega=None, tol=1e-3, rtol=1e-2, max_bisect=12,
                      certify=True, solver=None, rng=0, max_solves=40, ray_options=None,
                      n_grid=30, **mu_options) -> StabilityMargin:
    """Skewed margin: largest scale ``alpha`` of the ``scaled`` blocks for which the model is
    stable for all admissible values, the other blocks staying in their unit ball.

    Bounds ``lower <= alpha* <= upper``:

    * ``upper``: a verified destabilising perturbation (fixed blocks inside ``[-1, 1]``, scaled
      blocks of size ``upper``): for purely real structures from the free-frequency ray search
      with exact crossings (the fixed blocks are searched over their box, corners first);
      otherwise from mu lower bounds of the scaled model.
    * ``lower``: the certified skewed margin (:func:`mulft.real.skewed.certified_skewed_margin`,
      symmetric interval ``[-s, s]`` of the scaled blocks, searched below ``upper`` starting at
      the critical frequency; D-G scalings on Hamiltonian intervals covering ``[0, inf]``). When
      that is not applicable (non-square structure, a scaled block that is not a real scalar)
      or fails, the older bisection on ``alpha`` (one mu sweep + interval certification per
      step) is the fallback, flagged by ``"fallback-bisection"`` in ``method``.

    Parameters
    ----------
    sys : UncertainStateSpace or (A, Bw, Cz, Dzw, structure)
    scaled : list of str
        Names of the blocks to scale (e.g. the flight parameter).
    omega : array_like, optional
        First frequencies (rad/s) of the skewed certificate / grid of the bisection sweeps.
    tol : float
        Relative gap target of the matrix mu solver (bisection fallback).
    rtol : float
        Relative tolerance on ``alpha`` (the skewed size search uses ``min(rtol, 2e-3)``).
    max_bisect : int
        Maximum bisection steps of the fallback (each is one sweep + certification).
    certify : bool
        Fallback only: certify each bisection step on frequency intervals (else on the grid).
        The skewed certificate always covers the whole axis.
    max_solves : int
        SDP budget of each interval cover (at least 60 for the skewed certificate).
    solver : callable, optional
        Matrix mu solver (default :func:`mulft.mu`).
    rng : int
        Seed of the randomised parts.
    ray_options : dict, optional
        Passed to :func:`mulft.real.ray_search.real_ray_search`.
    n_grid : int
        Base points of the default frequency grid.
    **mu_options
        Passed to the matrix solver.

    Returns
    -------
    StabilityMargin
        ``lower``/``upper`` are bounds on ``alpha``; ``scaled`` names the scaled blocks;
        ``certificate`` is the :class:`mulft.real.skewed.SkewedCertificate` (skewed path).

    Examples
    --------
    Research digest case C3 (``d1`` scaled, ``d2`` in ``[-1, 1]``; exact value 1.5):

    >>> import numpy as np
    >>> from mulft.blocks import BlockStructure, RealScalar
    >>> A, C = np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([[1.0, 1.0], [0.0, 1.0]])
    >>> st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
    >>> wc = worst_case_margin((A - C, np.eye(2), -C, np.zeros((2, 2)), st), ["d1"])
    >>> bool(abs(wc.upper - 1.5) < 1e-6 and 1.5 * 0.99 <= wc.lower <= 1.5 and wc.certified)
    True
    """
    t0 = time.perf_counter()
    plant = balanced_states(plant_blocks(sys))  # scale-free eigenvalues and frequency responses
    a, st = plant.a, plant.structure
    scaled = scaled_names(st, scaled)
    timings = {}
    ev0 = np.linalg.eigvals(a)
    if not is_stable(ev0, a):
        out = unstable_margin(a, st, t0)
        out.scaled = scaled
        return out
    f = mu_solver(solver)
    # ---- upper bound: destabilising perturbation ----------------------------------------
    upper, vals, crit, search = np.inf, {}, np.nan, None
    if st.is_real and not np.iscomplexobj(a):
        search = real_ray_search(plant, scaled=scaled, rng=rng, **(ray_options or {}))
        timings["ray_search"] = time.perf_counter() - t0
        upper, vals, crit = search.alpha, search.values, search.omega
    grid = default_frequency_grid(a, n_grid, per_mode=max(3, n_grid // 5)) if omega is None \
        else omega
    if not np.isfinite(upper):
        # mixed/complex: walk alpha up until a mu lower bound destabilises
        alpha = 1.0
        for _ in range(8):
            sw = mu_sweep(plant.scale(scaled, alpha), grid, tol=tol, progress=False, solver=f,
                          rng=rng, **mu_options)
            if sw.peak_lower >= 1:
                il = int(np.argmax(sw.lower))
                r = sw.results[il]
                lo_v = sw.peak_lower
                if r.delta is not None:
                    v = delta_values(st, r.delta)
                    v = {n: (x * alpha if n in scaled else x) for n, x in v.items()}
                    upper, vals, crit = alpha / lo_v, v, float(sw.omega[il])
                break
            alpha *= 2
        timings["mu_lower"] = time.perf_counter() - t0
    verified, poles = False, np.zeros(0, complex)
    if vals:
        verified, poles = verify_destabilizing(plant, vals)
    up_name = "ray-search" if search is not None else "mu-lower"
    # ---- lower bound ---------------------------------------------------------------------
    t1 = time.perf_counter()
    lo, certified, msg, skew = 0.0, False, "", None
    if upper == 0.0:
        # the fixed blocks alone destabilise inside their box (verified point): margin 0
        certified, method = True, up_name
        msg = "the fixed blocks destabilise the model inside their unit box: margin 0"
    else:
        skew = skewed_lower(plant, scaled, upper if np.isfinite(upper) else 1e3, crit,
                             omega=omega, rtol=min(rtol, 2e-3), max_solves=max(max_solves, 60))
        timings["skewed"] = time.perf_counter() - t1
        if skew is not None and skew.certified and skew.lower > 0:
            lo, certified = skew.lower, True
            method = up_name + "+skewed-dg-intervals"
        else:
            why = ("the skewed D-G certificate is not applicable to this structure" if skew is None
                   else f"the skewed D-G certificate failed ({skew.message})")
            t2 = time.perf_counter()
            lo, lo_msg = bisection_lower(plant, scaled, upper, grid, f, tol=tol, rtol=rtol,
                                          max_bisect=max_bisect, certify=certify, rng=rng,
                                          max_solves=max_solves, **mu_options)
            timings["bisection"] = time.perf_counter() - t2
            certified = bool(certify)
            method = up_name + "+fallback-bisection" + (
                "+hamiltonian-intervals" if certify else "+grid")
            msg = "; ".join(m for m in (why + "; fell back to bisection", lo_msg) if m)
    if lo > upper * (1 + 1e-6):
        msg = "; ".join(m for m in (msg, f"inconsistent bounds (lower {lo:.6g} > upper "
                                    f"{upper:.6g}); lower reduced to upper") if m)
        lo, certified = upper, False
    timings["total"] = time.perf_counter() - t0
    return StabilityMargin(float(lo), float(upper), crit, vals, physical_values(sys, vals), verified,
                           certified, True, method, poles, None, skew, search, scaled,
                           msg, timings)


def bisection_lower(plant, scaled, upper, grid, f, *, tol, rtol, max_bisect, certify, rng,
                     max_solves, **mu_options):
    """Fallback lower bound: bisection on ``alpha``, each step a mu sweep (+ interval cover)
    of the model with the scaled blocks times ``alpha``. Returns ``(lower, message)``.

    Parameters
    ----------
    plant : Plant or (A, Bw, Cz, Dzw, structure)
        The model.
    scaled : list of str
        Scaled blocks.
    upper : float
        Verified upper bound of ``alpha`` (``inf`` when none).
    grid : ndarray
        Frequency grid (rad/s) of the sweeps.
    f : callable
        Matrix mu solver.
    tol : float
        Relative gap target of the solver.
    rtol : float
        Relative tolerance on ``alpha``.
    max_bisect : int
        Maximum number of bisection steps.
    certify : bool
        Certify each step on frequency intervals (else on the grid).
    rng : int
        Seed of the randomised parts.
    max_solves : int
        Budget of each interval cover.
    **mu_options
        Passed to the matrix solver.
    """
    plant = plant_blocks(plant)
    st = plant.structure
    fixed = [n for n in st.names if n not in scaled]
    up_opts = dict(mu_options)
    up_opts.setdefault("lower", False)

    def stable_at(alpha):
        pl = plant.scale(scaled, alpha)
        sw = mu_sweep(pl, grid, tol=tol, progress=False, solver=f, rng=rng, refine_evals=6,
                      **up_opts)
        if sw.peak_upper >= 1:
            return False
        if not certify:
            return True
        seeds = list(zip(sw.omega, pl.freqresp(sw.omega), sw.results))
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
