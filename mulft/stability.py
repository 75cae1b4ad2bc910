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
from dataclasses import dataclass, field

import numpy as np

from mulft.real.crossing import (
    _json_float,
    closed_loop_a,
    plant_blocks,
    real_crossings,
    real_ray_search,
    scale_blocks,
)
from mulft.real.intervals import certify_axis
from mulft.real.bisection import bisection_lower
from mulft.real.skewed import certified_skewed_margin, scaled_names
from mulft.sweep import _mu_func, default_frequency_grid, mu_sweep, plant_freqresp

__all__ = ["StabilityMargin", "robust_stability", "worst_case_margin", "verify_destabilizing"]


@dataclass
class StabilityMargin:
    """Bounds on a (possibly skewed) robust stability margin, normalised units.

    Attributes
    ----------
    lower, upper : float
        ``lower <= margin <= upper``. For :func:`worst_case_margin` the margin is the scale of
        the ``scaled`` blocks.
    critical_frequency : float
        rad/s of the destabilising pole (``0`` divergence, ``inf`` ill-posed at infinite
        frequency, ``nan`` when none was found).
    destabilizing : dict
        Normalised value per block (float for real blocks, complex / matrix otherwise) of the
        perturbation behind ``upper``; empty when none was found.
    destabilizing_physical : dict
        The same for blocks that are :class:`mulft.Parameter` s of the model, in physical units.
    verified : bool
        The model evaluated at ``destabilizing`` has a pole on (or across) the imaginary axis.
    certified : bool
        ``lower`` holds on the whole frequency axis (intervals covered, or exact crossing).
    nominally_stable : bool
    method : str
    poles : ndarray
        Closed-loop poles at ``destabilizing``.
    sweep : MuSweep or None
    certificate : AxisCertificate, SkewedCertificate or None
        Interval cover of the mu sweep, or the skewed D-G certificate (real structures).
    search : CrossingResult / RaySearchResult or None
    scaled : list of str or None
        Scaled blocks (skewed margin).
    message : str
    timings : dict
    """

    lower: float
    upper: float
    critical_frequency: float = np.nan
    destabilizing: dict = field(default_factory=dict)
    destabilizing_physical: dict = field(default_factory=dict)
    verified: bool = False
    certified: bool = False
    nominally_stable: bool = True
    method: str = ""
    poles: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    sweep: object = None
    certificate: object = None
    search: object = None
    scaled: list | None = None
    message: str = ""
    timings: dict = field(default_factory=dict)

    @property
    def gap(self) -> float:
        """``upper / lower - 1`` (inf when lower is 0)."""
        return self.upper / self.lower - 1 if self.lower > 0 else np.inf

    @property
    def peak_mu(self) -> tuple[float, float]:
        """``(upper, lower)`` bounds on ``sup_w mu`` (= ``1/lower, 1/upper``)."""
        inv = lambda x: 1 / x if x > 0 else np.inf  # noqa: E731
        return inv(self.lower), inv(self.upper)

    def to_dict(self) -> dict:
        def val(v):
            v = np.asarray(v)
            if v.ndim == 0:
                return float(v.real) if not np.iscomplexobj(v) or v.imag == 0 else \
                    {"real": float(v.real), "imag": float(v.imag)}
            return {"real": v.real.tolist(), "imag": v.imag.tolist()}

        return {
            "lower": _json_float(self.lower),
            "upper": _json_float(self.upper),
            "gap": _json_float(self.gap),
            "critical_frequency_rad_s": _json_float(self.critical_frequency),
            "destabilizing": {k: val(v) for k, v in self.destabilizing.items()},
            "destabilizing_physical": {k: float(v) for k, v in self.destabilizing_physical.items()},
            "verified": bool(self.verified),
            "certified": bool(self.certified),
            "nominally_stable": bool(self.nominally_stable),
            "method": self.method,
            "poles": [[float(p.real), float(p.imag)] for p in np.asarray(self.poles)],
            "scaled": self.scaled,
            "message": self.message,
            "timings_s": {k: float(v) for k, v in self.timings.items()},
            "sweep": None if self.sweep is None else self.sweep.to_dict(),
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "search": None if self.search is None else self.search.to_dict(),
        }

    def plot(self, ax=None):
        """mu bounds vs frequency with the margin levels ``1/lower`` and ``1/upper``."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        if self.sweep is not None:
            self.sweep.plot(ax=ax)
        for v, ls, lab in ((self.lower, ":", "1 / margin lower bound"),
                           (self.upper, "-.", "1 / margin upper bound")):
            if 0 < v < np.inf:
                ax.axhline(1 / v, ls=ls, color="k", lw=0.8, label=lab)
        if np.isfinite(self.critical_frequency) and self.critical_frequency > 0:
            ax.axvline(self.critical_frequency, color="r", lw=0.8, label="critical frequency")
        ax.set_xlabel("frequency (rad/s)")
        ax.set_ylabel("mu")
        ax.set_title(f"margin in [{self.lower:.4g}, {self.upper:.4g}]")
        ax.legend()
        return ax


def _stable(ev, a):
    return bool(np.all(ev.real < -1e-12 * max(np.linalg.norm(a, 1), 1.0)))


def verify_destabilizing(sys, values, *, rtol=1e-6):
    """Check that the model at normalised ``values`` has a pole on or across the imaginary axis.

    Returns ``(verified, poles)``. ``values`` maps block names to normalised values (scalars for
    scalar blocks, matrices for full blocks); missing blocks are 0.
    """
    a, b_w, c_z, d_zw, st = plant_blocks(sys)
    try:
        acl = closed_loop_a(a, b_w, c_z, d_zw, st.delta(values, default=0))
    except ValueError:
        return True, np.full(a.shape[0], np.inf + 0j)  # ill-posed: poles through infinity
    ev = np.linalg.eigvals(acl)
    scale = max(np.linalg.norm(acl, 1), 1e-300)
    rel = np.abs(ev.real) / np.maximum(np.abs(ev), 1e-6 * scale)
    ok = bool(np.min(rel) <= rtol or np.any(ev.real > 0)) if ev.size else False
    return ok, ev


def _physical(sys, values):
    params = getattr(sys, "parameters", None)
    out = {}
    if not params:
        return out
    for name, v in values.items():
        p = params.get(name) if hasattr(params, "get") else None
        if p is not None and np.ndim(v) == 0 and np.isreal(v):
            try:
                out[name] = float(p.physical(float(np.real(v))))
            except Exception:  # noqa: BLE001 - physical values are a convenience
                pass
    return out


def _delta_values(st, delta, scale=1.0):
    out = {}
    for b, blk in zip(st.blocks, st.split(delta)):
        v = blk[0, 0] if b.is_scalar else blk
        if b.is_real:
            v = float(np.real(v))
        out[b.name] = v * scale
    return out


def _unstable_margin(a, st, t0):
    ev = np.linalg.eigvals(a)
    i = int(np.argmax(ev.real))
    return StabilityMargin(
        0.0, 0.0, float(abs(ev[i].imag)), {b.name: 0.0 for b in st.blocks}, {}, True, True, False,
        "nominal", ev, message="nominally unstable: margin 0 (nominal pole "
        f"{ev[i]:.6g} in the closed right half plane)", timings={"total": time.perf_counter() - t0})


def _skewed_lower(plant, scaled, s_max, crit, *, omega, rtol, max_solves):
    """Certified skewed lower bound (:func:`mulft.real.skewed.certified_skewed_margin`) or ``None``
    when the structure does not allow it (non-square, scaled block not a real scalar)."""
    st = plant[4]
    if not st.is_square or np.iscomplexobj(plant[0]):
        return None
    try:
        scaled_names(st, scaled, real_scalar=True)
    except ValueError:
        return None
    try:
        return certified_skewed_margin(
            plant, scaled, mode="symmetric", s_max=s_max, rtol=rtol, omega=omega,
            critical_omega=crit if np.isfinite(crit) else None, max_solves=max_solves)
    except ValueError:
        return None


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

    Returns
    -------
    StabilityMargin
    """
    if scaled is not None:
        return worst_case_margin(sys, scaled, omega=omega, tol=tol, solver=solver, rng=rng,
                                 **mu_options)
    t0 = time.perf_counter()
    a, b_w, c_z, d_zw, st = plant_blocks(sys)
    if len(st) == 0:
        raise ValueError("the model has no uncertain blocks")
    ev0 = np.linalg.eigvals(a)
    if not _stable(ev0, a):
        return _unstable_margin(a, st, t0)
    timings = {}
    plant = (a, b_w, c_z, d_zw, st)
    real = st.is_real and not np.iscomplexobj(a)
    # --- one repeated real block: exact, no frequency grid -------------------------------
    if len(st) == 1 and real:
        res = real_crossings(a, b_w, c_z, d_zw)
        timings["crossing"] = time.perf_counter() - t0
        cr = res.critical
        name = st.names[0]
        if cr is None:
            return StabilityMargin(np.inf, np.inf, np.nan, {}, {}, False, True, True, res.method,
                                   search=res, message="no crossing for any real value",
                                   timings=timings)
        vals = {name: float(cr.t)}
        ok, poles = verify_destabilizing(plant, vals)
        timings["total"] = time.perf_counter() - t0
        return StabilityMargin(abs(cr.t), abs(cr.t), float(cr.omega), vals, _physical(sys, vals),
                               ok, res.method == "kronecker", True, f"crossing:{res.method}",
                               poles, search=res, timings=timings,
                               message=f"exact {cr.kind} crossing")
    # --- several real blocks: ray search (upper) + certified skewed margin (lower) --------
    search, fallback_msg = None, ""
    if real:
        search = real_ray_search(plant, rng=rng, **(ray_options or {}))
        timings["ray_search"] = time.perf_counter() - t0
        ok, poles = (verify_destabilizing(plant, search.values) if np.isfinite(search.alpha)
                     else (False, None))
        if ok and search.alpha > 0:
            t1 = time.perf_counter()
            skew = _skewed_lower(plant, st.names, search.alpha, search.omega, omega=omega,
                                 rtol=float(np.clip(tol, 1e-4, 2e-3)),
                                 max_solves=max(max_solves, 60))
            timings["skewed"] = time.perf_counter() - t1
            if skew is not None and skew.certified and skew.lower > 0:
                timings["total"] = time.perf_counter() - t0
                vals = search.values
                return StabilityMargin(
                    float(skew.lower), float(search.alpha), float(search.omega), vals,
                    _physical(sys, vals), True, True, True, "ray-search+skewed-dg-intervals",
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
    f = _mu_func(solver)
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
            sw.omega, plant_freqresp(a, b_w, c_z, d_zw, sw.omega), sw.results)]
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
        cand.append((1 / sw.lower[il], float(sw.omega[il]), _delta_values(st, r_lo.delta)))
    if sw.at_infinity is not None and sw.at_infinity.lower > 0 and sw.at_infinity.delta is not None:
        cand.append((1 / sw.at_infinity.lower, np.inf, _delta_values(st, sw.at_infinity.delta)))
    if real:
        t1 = time.perf_counter()
        starts = [v for _, _, v in cand]
        for r in sw.results:
            if getattr(r, "delta", None) is not None and r.lower > 0:
                starts.append(_delta_values(st, r.delta))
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
    return StabilityMargin(float(lower), float(upper), crit, vals, _physical(sys, vals), verified,
                           certified, True, method, poles, sw, cert, search, None, msg, timings)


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
    a, b_w, c_z, d_zw, st = plant_blocks(sys)
    scaled = scaled_names(st, scaled)
    timings = {}
    ev0 = np.linalg.eigvals(a)
    if not _stable(ev0, a):
        out = _unstable_margin(a, st, t0)
        out.scaled = scaled
        return out
    f = _mu_func(solver)
    plant = (a, b_w, c_z, d_zw, st)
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
            b2, d2 = scale_blocks(b_w, d_zw, st, {n: alpha for n in scaled})
            sw = mu_sweep((a, b2, c_z, d2, st), grid, tol=tol, progress=False, solver=f, rng=rng,
                          **mu_options)
            if sw.peak_lower >= 1:
                il = int(np.argmax(sw.lower))
                r = sw.results[il]
                lo_v = sw.peak_lower
                if r.delta is not None:
                    v = _delta_values(st, r.delta)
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
        skew = _skewed_lower(plant, scaled, upper if np.isfinite(upper) else 1e3, crit,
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
    return StabilityMargin(float(lo), float(upper), crit, vals, _physical(sys, vals), verified,
                           certified, True, method, poles, None, skew, search, scaled,
                           msg, timings)
