"""Robust stability margins (MATLAB ``robstab`` style) and skewed worst-case margins.

The stability margin of an uncertain state-space model is the size of the smallest structured
perturbation (normalised units, ``||Delta_i|| <= margin`` for every block) that puts a closed-loop
pole on the imaginary axis; it equals ``1 / sup_w mu(M(j w))``. :func:`robust_stability` returns
certified bounds ``lower <= margin <= upper``:

* ``upper`` comes from an explicit destabilising perturbation (returned, named, and *verified* by
  an eigenvalue solve of the closed loop: a pole on or across the imaginary axis);
* ``lower`` comes from scalings that certify whole frequency intervals covering ``[0, inf]``
  (:mod:`mulft.real.intervals`, Hamiltonian test), not grid points only.

Purely real structures (flutter) never rely on a frequency grid: one repeated real block is
solved exactly (:func:`mulft.real.crossing.real_crossings`, Kronecker pencil, ``lower == upper``);
several real blocks use the free-frequency ray search with exact crossings along each ray
(:func:`mulft.real.crossing.real_ray_search`, ``upper``) and the certified skewed margin with every
block scaled, searched just below the ray-search size (:func:`mulft.real.skewed.certified_skewed_margin`,
D-G scalings, ``lower``). Complex and mixed structures (and the real case when the skewed
certificate fails, flagged ``+fallback``) use a mu-sweep with interval certification. A
nominally unstable model gets margin 0 with ``nominally_stable=False``.

:func:`worst_case_margin` is the skewed margin: only the named blocks are scaled, the others range
over their unit interval / ball.

Examples
--------
>>> import numpy as np
>>> from mulft.blocks import BlockStructure, RealScalar
>>> st = BlockStructure([RealScalar("k")])
>>> a = np.array([[0.0, 1.0], [-1.0, -0.2]]); b = np.array([[0.0], [1.0]])
>>> plant = (a, b, np.array([[0.0, 0.5]]), np.zeros((1, 1)), st)  # damping 0.2 - 0.5 k
>>> sm = robust_stability(plant)
>>> round(sm.lower, 6), round(sm.upper, 6), round(sm.critical_frequency, 6), sm.verified
(0.4, 0.4, 1.0, True)
"""

from __future__ import annotations

import time

import numpy as np

from mulft.plant import default_frequency_grid, plant_blocks
from mulft.real.crossing import real_crossings
from mulft.real.intervals import certify_axis
from mulft.real.ray_search import real_ray_search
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
from mulft.worst_case import worst_case_margin

__all__ = ["StabilityMargin", "robust_stability", "worst_case_margin", "verify_destabilizing"]


def _check_grid(omega):
    """``None`` (the default grid) or a non-empty 1-D array of finite frequencies >= 0 rad/s."""
    if omega is None:
        return None
    try:
        w = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"robust_stability: omega must be an array of frequencies (rad/s), "
                        f"got {type(omega).__name__}") from None
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"robust_stability: omega must be None (default grid) or a non-empty 1-D array "
                         f"of frequencies (rad/s), got shape {w.shape}")
    bad = w[~(np.isfinite(w) & (w >= 0))]
    if bad.size:
        raise ValueError(f"robust_stability: omega must hold finite frequencies >= 0 (rad/s), got {float(bad[0])}")
    return w


def robust_stability(sys, *, omega=None, tol=1e-3, scaled=None, certify=True, executor=None,
                     progress=False, max_solves=60, etol=2e-3, solver=None, rng=0,
                     ray_options=None, n_grid=40, **mu_options) -> StabilityMargin:
    """Robust stability margin of an uncertain state-space model (like MATLAB ``robstab``).

    Purely real structures with several blocks use the free-frequency ray search
    (:func:`mulft.real.crossing.real_ray_search`, verified upper bound) and the certified skewed
    margin with every block scaled (:func:`mulft.real.skewed.certified_skewed_margin`, D-G scalings
    on Hamiltonian intervals covering ``[0, inf]``, searched below the ray-search size); the mu
    sweep is only a fallback when that certificate fails (flagged in ``method`` and
    ``message``). Complex and mixed structures use the mu sweep with interval certification.

    Parameters
    ----------
    sys : UncertainStateSpace or (A, Bw, Cz, Dzw, structure)
        Continuous-time model; ``Delta`` in the upper loop, normalised blocks.
    omega : array_like, optional
        Frequency grid (rad/s) for the mu sweep (or the first frequencies of the skewed
        certificate); default from the poles (includes 0, ``n_grid`` log-spaced points plus
        points clustered at lightly damped poles). The certification adds points wherever the
        intervals leave gaps, so the grid can be coarse.
    tol : float
        Relative gap target of the matrix mu solver (and of the skewed size search, clipped to
        ``[1e-4, 2e-3]``).
    scaled : list of str, optional
        Skewed margin: only these blocks are scaled (see :func:`worst_case_margin`).
    certify : bool
        Certify the lower bound on whole frequency intervals (Hamiltonian test) covering
        ``[0, inf]``; otherwise the lower bound of the mu sweep rests on the grid
        (``certified=False``). The skewed certificate of real structures always covers the axis.
    executor, progress
        Passed to :func:`mu_sweep`.
    max_solves : int
        Budget of extra mu evaluations (SDPs) for the interval certification.
    etol : float
        Relative slack of the certified level over the sweep's peak.
    solver : callable, optional
        Matrix mu solver (default :func:`mulft.mu`).
    rng : int
        Seed for the randomised parts (deterministic results).
    ray_options : dict, optional
        Passed to :func:`mulft.real.crossing.real_ray_search` (purely real structures).
    **mu_options
        Passed to the matrix solver.
    n_grid : int
        Base points of the default frequency grid.

    Returns
    -------
    StabilityMargin
    """
    omega = _check_grid(omega)
    if scaled is not None:
        return worst_case_margin(sys, scaled, omega=omega, tol=tol, solver=solver, rng=rng,
                                 **mu_options)
    t0 = time.perf_counter()
    plant = plant_blocks(sys)
    if len(plant.structure) == 0:
        raise ValueError("the model has no uncertain blocks")
    plant = balanced_states(plant)  # scale-free eigenvalues and frequency responses
    a, st = plant.a, plant.structure
    ev0 = np.linalg.eigvals(a)
    if not is_stable(ev0, a):
        return unstable_margin(a, st, t0)
    timings = {}
    real = st.is_real and not np.iscomplexobj(a)
    # --- one repeated real block: exact, no frequency grid -------------------------------
    if len(st) == 1 and real:
        res = real_crossings(plant)
        timings["crossing"] = time.perf_counter() - t0
        cr = res.critical
        name = st.names[0]
        lower = min(res.certified_positive, res.certified_negative)
        note = "; ".join(res.notes)
        if cr is None:
            msg = ("no crossing" + (f" for |t| <= {lower:.6g} (certified)" if res.certified
                                    else f" found; not certified ({note})"))
            return StabilityMargin(lower, np.inf, np.nan, {}, {}, False, res.certified, True,
                                   f"crossing:{res.method}", search=res, message=msg,
                                   timings=timings)
        vals = {name: float(cr.t)}
        ok, poles = verify_destabilizing(plant, vals)
        timings["total"] = time.perf_counter() - t0
        certified = bool(res.certified and ok)
        msg = f"exact {cr.kind} crossing" + ("" if certified else f"; not certified ({note})")
        return StabilityMargin(min(lower, abs(cr.t)), abs(cr.t), float(cr.omega), vals,
                               physical_values(sys, vals), ok, certified, True,
                               f"crossing:{res.method}", poles, search=res, timings=timings,
                               message=msg)
    # --- several real blocks: ray search (upper) + certified skewed margin (lower) --------
    search, fallback_msg = None, ""
    if real:
        search = real_ray_search(plant, rng=rng, **(ray_options or {}))
        timings["ray_search"] = time.perf_counter() - t0
        ok, poles = (verify_destabilizing(plant, search.values) if np.isfinite(search.alpha)
                     else (False, None))
        if ok and search.alpha > 0:
            t1 = time.perf_counter()
            skew = skewed_lower(plant, st.names, search.alpha, search.omega, omega=omega,
                                 rtol=float(np.clip(tol, 1e-4, 2e-3)),
                                 max_solves=max(max_solves, 60))
            timings["skewed"] = time.perf_counter() - t1
            if skew is not None and skew.certified and skew.lower > 0:
                timings["total"] = time.perf_counter() - t0
                vals = search.values
                return StabilityMargin(
                    float(skew.lower), float(search.alpha), float(search.omega), vals,
                    physical_values(sys, vals), True, True, True, "ray-search+skewed-dg-intervals",
                    poles, None, skew, search, None, "", timings)
            fallback_msg = ("the skewed D-G certificate failed"
                            + (f" ({skew.message})" if skew is not None else "")
                            + "; fell back to the mu sweep")
        else:
            fallback_msg = "the ray search found no verified destabilising point; used the mu sweep"
    out = _sweep_margin(plant, sys, t0, timings, omega=omega, tol=tol, certify=certify,
                        executor=executor, progress=progress, max_solves=max_solves, etol=etol,
                        solver=solver, rng=rng, ray_options=ray_options, n_grid=n_grid,
                        prior_search=search, **mu_options)
    if fallback_msg:
        out.method += "+fallback"
        out.message = "; ".join(m for m in (fallback_msg, out.message) if m)
    return out


def _sweep_margin(plant, sys, t0, timings, *, omega, tol, certify, executor, progress,
                  max_solves, etol, solver, rng, ray_options, n_grid, prior_search=None,
                  **mu_options):
    """mu sweep + interval certification (complex / mixed structures, fallback for real)."""
    a, b_w, c_z, d_zw, st = plant
    ev0 = np.linalg.eigvals(a)
    f = mu_solver(solver)
    real = st.is_real and not np.iscomplexobj(a)
    sweep_opts = dict(mu_options)
    if real:
        # the destabilising perturbation comes from the ray search: upper bounds only
        sweep_opts.setdefault("lower", False)
    if omega is None:
        omega = default_frequency_grid(a, n_grid, per_mode=max(3, n_grid // 5))
    t_sw = time.perf_counter()
    sw = mu_sweep(plant, omega, tol=tol, executor=executor, progress=progress,
                  solver=f, rng=rng, **sweep_opts)
    timings["sweep"] = time.perf_counter() - t_sw
    peak = max(sw.peak_upper, 1e-300)
    cert = None
    if certify:
        t1 = time.perf_counter()
        seeds = [(w, m, r) for w, m, r in zip(
            sw.omega, plant.freqresp(sw.omega), sw.results)]
        wn = np.abs(ev0)
        cert = certify_axis((a, b_w, c_z, d_zw), st, f, (1 + etol) * peak, seeds, tol=tol,
                            etol=etol, max_solves=max_solves,
                            omega_scale=float(np.median(wn)) if wn.size and np.any(wn > 0) else 1.0,
                            mu_options={"rng": rng, **sweep_opts})
        timings["certify"] = time.perf_counter() - t1
        level = cert.level
    else:
        level = peak
    lower = 1 / level if level > 0 else np.inf
    certified = bool(cert is not None and cert.certified)
    # destabilising perturbation
    upper, crit, vals, search, method = np.inf, np.nan, {}, None, "mu-sweep"
    il = int(np.argmax(sw.lower)) if sw.lower.size else 0
    r_lo = sw.results[il] if sw.results else None
    cand = []  # (size, omega, values)
    if r_lo is not None and sw.lower[il] > 0 and getattr(r_lo, "delta", None) is not None:
        cand.append((1 / sw.lower[il], float(sw.omega[il]), delta_values(st, r_lo.delta)))
    if sw.at_infinity is not None and sw.at_infinity.lower > 0 and sw.at_infinity.delta is not None:
        cand.append((1 / sw.at_infinity.lower, np.inf, delta_values(st, sw.at_infinity.delta)))
    if real:
        t1 = time.perf_counter()
        starts = [v for _, _, v in cand]
        for r in sw.results:
            if getattr(r, "delta", None) is not None and r.lower > 0:
                starts.append(delta_values(st, r.delta))
        search = real_ray_search(plant, starts=starts[:8], rng=rng, **(ray_options or {}))
        timings["ray_search_sweep"] = time.perf_counter() - t1
        for s_ in (search, prior_search):
            if s_ is not None and np.isfinite(s_.alpha):
                cand.append((s_.alpha, s_.omega, s_.values))
        if prior_search is not None and prior_search.alpha < search.alpha:
            search = prior_search
        method = "ray-search+mu-sweep"
    verified, poles = False, np.zeros(0, complex)
    for size, w, v in sorted(cand, key=lambda c: c[0]):
        ok, p = verify_destabilizing(plant, v)
        if ok:
            upper, crit, vals, verified, poles = size, w, v, True, p
            break
    if certify and not certified:
        method += "+partial-certificate"
    elif certify:
        method += "+hamiltonian-intervals"
    msg = ""
    if lower > upper * (1 + 1e-6):
        msg = (f"inconsistent bounds (lower {lower:.6g} > upper {upper:.6g}); the lower bound is "
               "reduced to the verified upper bound")
        lower, certified = upper, False
    timings["total"] = time.perf_counter() - t0
    return StabilityMargin(float(lower), float(upper), crit, vals, physical_values(sys, vals), verified,
                           certified, True, method, poles, sw, cert, search, None, msg, timings)
