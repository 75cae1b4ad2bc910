"""Robust match-point flutter margins over a box of structural parameters.

For a :class:`lft_builders.FlutterLFT` with a flight block (typically Mach at a fixed altitude, so
the result is a match-point flutter Mach) and structural blocks (mass, damping, stiffness), the
*lowest* flutter value over the box is ``min_theta first_crossing(theta)`` and the *highest* is the
``max``. :func:`robust_flutter_margin` returns, for the lowest:

* ``upper_bound``: the exact flutter value at a worst-case parameter set found by a search
  (corners of the box first, then a pattern search), verified on the directly built model and
  confirmed by the p-method (:func:`lft_builders.robust.nominal.p_method_scan`);
* ``lower_bound``: certified by skewed D-G mu (:func:`mulft.real.skewed.certified_skewed_margin`,
  chained by :func:`lft_builders.robust.certificates.certify_stable_from`): the flight block on
  one-sided intervals ``[x_i, x_i + s_i]`` from ``start`` (the LFT re-centred on each), the
  structural blocks over their box, D-G certificates covering ``[0, inf]`` with Hamiltonian
  frequency intervals: no admissible parameter set flutters in ``[start, lower_bound]``. A
  certificate whose frequency cover does not survive a small relative guard band
  (:func:`mulft.real.boxes.guarded_cover`) is not trusted. Only values between
  ``start`` and the search value are examined; nothing outside is reported.

The corners of the box are *screened* first (``screen=True``, default): the p-method count of
unstable eigenvalues of the directly built model on a dense Mach grid, bisected (milliseconds per
corner), ranks the corners; the exact LFT crossing (a Kronecker pencil, about a second each) then
runs only on the corners that can be the extreme (every corner whose screened value lies within
``1e-4`` relative of the best exact value, repeated until none is left). :func:`robust_flutter_range`
returns both ends from one shared set of evaluations.

For the *highest* value the roles swap. ``lower_bound`` is the exact flutter value of the
worst-case set found by the search (a value *reached* by an admissible set, verified on the direct
model). ``upper_bound`` (``certify=True``) is certified by
:func:`lft_builders.robust.certificates.certify_unstable_everywhere` at ``U = value (1 + eps)``:
with the flight block closed at ``U``, D-G mu proves that no admissible set has an eigenvalue on
the imaginary axis, and the centre of the box is unstable; eigenvalues are continuous over the
connected box, so *every* admissible set is unstable at ``U`` and has therefore fluttered (first
onset above ``start``) at or below ``U``. What is not claimed: that flutter persists above the
first onset, or anything outside the LFT's (and the Mach fit's) range. When that proof fails (e.g.
a set that is stable again at ``U`` after a hump mode), ``upper_bound = inf`` and
``certified=False``.

:func:`lft_builders.robust.nominal.brute_force_margins` evaluates the p-method on a grid (or the corners) of the structural
box: the independent cross-check that the robust bound is never optimistic.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from lft_builders.robust.certificates import (
    certify_highest,
    certify_stable_from,
)
from lft_builders.robust.evaluator import FlutterEvaluator, search_extreme
from lft_builders.robust.nominal import MarginPoint, p_method_scan
from mulft.real.boxes import guarded_cover
from mulft.serialize import json_float

logger = logging.getLogger(__name__)  # stage lines (search, p-method, certificate) at INFO

__all__ = ["RobustFlutterMargin", "robust_flutter_margin", "robust_flutter_range"]



@dataclass
class RobustFlutterMargin:
    """Robust flutter margin (lowest or highest flutter value over the structural box).

    Attributes
    ----------
    side : {"lowest", "highest"}
    parameter : str
        Flight-parameter name (``"mach"`` for match-point margins).
    lower_bound, upper_bound : float
        Bounds on the robust flutter value (physical units).
    gap : float
        ``upper_bound / lower_bound - 1``.
    certified : bool
        The bound opposite to the search side is certified (mu engine, frequency intervals):
        ``lower_bound`` for ``side="lowest"``, ``upper_bound`` for ``side="highest"``. The
        other bound is a value reached by an admissible parameter set (verified).
    worst_case : dict
        Physical values of the structural parameters at the worst case.
    worst_case_normalised : dict
    point : MarginPoint
        Exact flutter point at the worst case (LFT crossing, verified on the direct model).
    p_method : MarginPoint or None
        p-method on the direct model at the worst case.
    p_method_agrees : bool
        ``|p_method.value / point.value - 1| <= max(gap, 1e-6)``.
    evaluations : list of (dict, float)
        Every structural parameter set evaluated by the search and its flutter value.
    mu : list of dict
        The skewed-margin computations behind the certified bound (interval, alpha bounds).
    time_s : dict
    message : str
    n_exact, n_screened : int
        Exact LFT crossings and p-method screening scans this call computed (evaluations shared
        through a :class:`FlutterEvaluator` are counted by the call that computed them).
    """

    side: str
    parameter: str
    lower_bound: float
    upper_bound: float
    certified: bool
    worst_case: dict
    worst_case_normalised: dict
    point: MarginPoint | None
    p_method: MarginPoint | None
    p_method_agrees: bool
    evaluations: list = field(default_factory=list)
    mu: list = field(default_factory=list)
    time_s: dict = field(default_factory=dict)
    message: str = ""
    n_exact: int = 0
    n_screened: int = 0

    @property
    def gap(self) -> float:
        if not (self.lower_bound > 0 and np.isfinite(self.upper_bound)):
            return np.inf
        return self.upper_bound / self.lower_bound - 1

    @property
    def certified_bound(self) -> str | None:
        """``"lower"`` or ``"upper"``: which bound the mu certificate proves (None: neither)."""
        if not self.certified:
            return None
        return "lower" if self.side == "lowest" else "upper"

    def to_dict(self) -> dict:
        return {"side": self.side, "parameter": self.parameter, "lower_bound": json_float(self.lower_bound),
                "certified_bound": self.certified_bound,
                "reached_bound": "upper" if self.side == "lowest" else "lower",
                "upper_bound": json_float(self.upper_bound), "gap": json_float(self.gap),
                "certified": self.certified,
                "worst_case": {k: float(v) for k, v in self.worst_case.items()},
                "worst_case_normalised": {k: float(v) for k, v in self.worst_case_normalised.items()},
                "point": None if self.point is None else self.point.to_dict(),
                "p_method": None if self.p_method is None else self.p_method.to_dict(),
                "p_method_agrees": bool(self.p_method_agrees),
                "evaluations": [{"values": {k: float(v) for k, v in d.items()}, "flutter": json_float(f)}
                                for d, f in self.evaluations],
                "mu": self.mu, "time_s": dict(self.time_s), "message": self.message,
                "n_exact": int(self.n_exact), "n_screened": int(self.n_screened)}

    def plot(self, ax=None):
        """Flutter value of every evaluated parameter set, with the bounds."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        vals = [f for _, f in self.evaluations if np.isfinite(f)]
        ax.plot(range(len(vals)), vals, "o", ms=3, label="evaluated parameter sets")
        ax.axhline(self.lower_bound, color="g", ls=":", label="lower bound")
        ax.axhline(self.upper_bound, color="r", ls="-.", label="upper bound")
        ax.set_xlabel("evaluation")
        ax.set_ylabel(f"flutter {self.parameter}")
        ax.legend()
        return ax


def robust_flutter_margin(flt, *, side: str = "lowest", start: float | None = None,
                          certify: bool = True, max_evals: int = 40, xtol: float = 1.0 / 64,
                          mu_options: dict | None = None, screen: bool = True,
                          evaluator: FlutterEvaluator | None = None) -> RobustFlutterMargin:
    """Robust match-point flutter margin over the box of the structural parameters.

    Parameters
    ----------
    flt : FlutterLFT
        Flight block (e.g. Mach at a fixed altitude) plus at least one structural block.
    side : {"lowest", "highest"}
        Lowest flutter value over the box (the robust margin) or highest (other end of the range).
    start : float, optional
        Flight-parameter value the search starts from (default: the lower end of its range); the
        model must be stable there for every admissible parameter set.
    certify : bool
        ``side="lowest"``: certify the lower bound (skewed D-G mu on one-sided flight intervals
        from ``start`` towards the search value, :func:`mulft.real.skewed.certified_skewed_margin`).
        ``side="highest"``: certify the upper bound (:func:`certify_unstable_everywhere` at
        ``value (1 + eps)``, ``eps`` = 0.2 %, 0.5 %, 1 %, 2 %, 5 % until one succeeds, then two
        bisection steps towards the last failure).
    max_evals : int
        Budget of parameter sets (corners, centre and pattern steps) in the worst-case search.
    xtol : float
        Final step (normalised units) of the pattern search (``> 0.5``: corners and centre only).
    mu_options : dict, optional
        Lowest side: passed to :func:`mulft.real.skewed.certified_skewed_margin` (``rtol``, ``n_grid``,
        ``max_solves``, ...) except ``segments``, ``reach``, ``gap`` (chained segments, see
        :func:`certify_stable_from`: e.g. ``segments=3, reach=0.95`` when one certificate up to the
        search value stalls); ``method="boxes"`` certifies a fixed target ``value (1 - g)``
        (``target_gaps``, default 0.2 %, 0.5 %, 0.8 %) with branch and bound on the structural box
        (:func:`lft_builders.robust.certificates.certify_stable_box`; ``max_boxes``, ``max_solves``
        (default 400), ``max_time``), the route for several real structural blocks (Goland wing,
        store mass and stiffness). Highest side: ``max_boxes``, ``max_solves`` of
        :func:`certify_unstable_everywhere`.
    screen : bool
        Rank the corners by the p-method on the direct model first and run the exact crossing
        only where it can decide the extreme (see :class:`FlutterEvaluator`); ``False``: the exact
        crossing on every corner. The pattern-search steps always use exact crossings.
    evaluator : FlutterEvaluator, optional
        Shared cache of evaluations (same ``flt`` and ``start``); see :func:`robust_flutter_range`.

    Returns
    -------
    RobustFlutterMargin
        ``evaluations`` lists every parameter set examined with its exact value, or its screened
        (p-method) value where no exact crossing was needed.

    Examples
    --------
    >>> from lft_builders.cases.registry import load_case
    >>> from lft_builders.robust.lfts import mach_lft
    >>> from lft_builders.robust.parameters import stiffness_parameter
    >>> c = load_case("typical-section")
    >>> flt = mach_lft(c.modal, c.rfa(), mach=0.3, mach_range=(0.1, 0.6), altitude_m=0.0,
    ...                structural=[stiffness_parameter(c.modal, percent=10)])
    >>> r = robust_flutter_margin(flt, start=0.1, certify=False, xtol=0.75)
    >>> r.worst_case, r.p_method_agrees
    ({'stiffness': -10.0}, True)
    """
    t0 = time.perf_counter()
    if side not in ("lowest", "highest"):
        raise ValueError(f"side must be 'lowest' or 'highest', got {side!r}")
    names = [n for n in flt.parameters if n != flt.flight]
    if not names:
        raise ValueError("the LFT has no structural parameters (use nominal_margin)")
    p = flt.parameters[flt.flight]
    start = p.lower if start is None else float(start)
    if evaluator is None:
        evaluator = FlutterEvaluator(flt, start=start)
    elif evaluator.flt is not flt or evaluator.start != start:
        raise ValueError("evaluator was built for another LFT or start value")
    n0, s0 = evaluator.n_exact, evaluator.n_screen
    sign = 1.0 if side == "lowest" else -1.0
    x, (value, point), evals = search_extreme(evaluator, start, sign, max_evals, xtol, screen=screen)
    times = {"search": time.perf_counter() - t0}
    logger.info("%s robust %s: worst-case search done, %s = %.6g (%d evaluations, %.1f s)", side, flt.flight,
             flt.flight, value, len(evals), times["search"])
    wc_norm = dict(zip(names, x.tolist()))
    wc = {n: flt.physical({n: xi})[n] for n, xi in wc_norm.items()}
    pm = None
    agrees = False
    if point is not None:
        hi = max(p.upper, point.value * 1.02)
        pm = p_method_scan(flt, start, hi, structural=wc, n=120)
    times["p_method"] = time.perf_counter() - t0 - times["search"]
    lower, upper, certified, mu_log, msg = value, value, False, [], ""
    if side == "lowest":
        lower = start
        if certify and np.isfinite(value) and value > start:
            t1 = time.perf_counter()
            logger.info("lowest robust %s: certifying the lower bound (skewed D-G mu) from %.6g to %.6g",
                     flt.flight, start, value)
            try:
                opts = {k: v for k, v in (mu_options or {}).items()
                        if k != "max_boxes" or (mu_options or {}).get("method") == "boxes"}
                if point is not None:
                    opts.setdefault("critical_omega", point.omega_rad_s)
                log, _ = certify_stable_from(flt, start, value, opts)
                bound = None
                for iv, res in log:
                    end = p.center + p.radius * ((iv[0] - p.center) / p.radius + res.lower)
                    mu_log.append({**res.to_dict(), "segment": iv, "certified_to": json_float(end)})
                    if not (res.certified and res.lower > 0):
                        msg = f"segment {iv} not certified ({res.message})"
                        break
                    # a frequency cover that needs round-off precision is not trusted
                    if res.axis is None or not guarded_cover(res.axis.intervals):
                        mu_log[-1]["guarded"] = False
                        msg = f"certificate of segment {iv} rejected: its cover fails the guard band"
                        break
                    bound = end
                if bound is not None:
                    lower, certified = min(bound, value), True
                    if msg:
                        msg = f"certified up to {bound:.8g}; then {msg}"
                else:
                    msg = f"mu certification incomplete: {msg}; lower bound = start"
            except Exception as exc:  # pragma: no cover - engine failure is reported, not hidden
                msg = f"mu certification failed: {type(exc).__name__}: {exc}"
            times["certify"] = time.perf_counter() - t1
            logger.info("lowest robust %s: %s (%.1f s)", flt.flight,
                     f"certified >= {lower:.6g}" if certified else f"not certified: {msg}", times["certify"])
    else:
        lower, upper = value, np.inf
        msg = ("highest flutter value: lower bound reached by an admissible set (verified), "
               "upper bound not certified")
        if certify and point is not None and np.isfinite(value):
            t1 = time.perf_counter()
            logger.info("highest robust %s: certifying the upper bound at %.6g", flt.flight, value)
            try:
                kw = {k: v for k, v in (mu_options or {}).items() if k in ("max_boxes", "max_solves")}
                cert, log = certify_highest(flt, value, **kw)
                mu_log += [{k: (json_float(v) if isinstance(v, float) else v) for k, v in r_.items()}
                           for r_ in log]
                if cert is not None:
                    upper, certified = cert["value"], True
                    msg = (f"upper bound certified: every admissible set is unstable at "
                           f"{flt.flight} = {upper:.8g} (D-G mu, no imaginary-axis eigenvalue over the "
                           f"box, unstable centre), so each flutters at or below it")
                else:
                    msg += f" ({log[-1]['message'] if log else 'outside the LFT range'})"
            except Exception as exc:  # pragma: no cover - engine failure is reported, not hidden
                msg += f"; certification failed: {type(exc).__name__}: {exc}"
            times["certify"] = time.perf_counter() - t1
    if pm is not None and point is not None:
        tol = max(upper / lower - 1 if side == "lowest" and lower > 0 else 0.0, 1e-6)
        agrees = abs(pm.value / point.value - 1) <= tol
    times["total"] = time.perf_counter() - t0
    return RobustFlutterMargin(side, flt.flight, float(lower), float(upper), certified, wc, wc_norm,
                               point, pm, bool(agrees), evals, mu_log, times, msg,
                               evaluator.n_exact - n0, evaluator.n_screen - s0)


def robust_flutter_range(flt, *, start: float | None = None, certify: bool = True, max_evals: int = 40,
                         xtol: float = 1.0 / 64, xtol_highest: float | None = None,
                         mu_options: dict | None = None, screen: bool = True,
                         evaluator: FlutterEvaluator | None = None, certify_highest: bool = False):
    """Lowest and highest robust flutter values over the structural box, sharing evaluations.

    Equivalent to :func:`robust_flutter_margin` with ``side="lowest"`` and ``side="highest"``
    (same arguments; ``xtol_highest`` defaults to ``xtol``; the highest side's upper bound is
    certified only with ``certify_highest=True``), but the corner evaluations (screened and
    exact) are computed once for both.

    Parameters
    ----------
    flt : FlutterLFT
        Flight block (e.g. Mach at a fixed altitude) plus at least one structural block.
    start : float, optional
        Flight-parameter value the search starts from (default: the lower end of its range); the
        model must be stable there for every admissible parameter set.
    certify : bool
        Certify the lowest side's lower bound (skewed mu, Lind & Brenner (1999)); default True.
    max_evals : int
        Budget of parameter sets per side in the worst-case pattern search (default 40).
    xtol, xtol_highest : float
        Final pattern-search step (normalised units) for the lowest and the highest side
        (``xtol_highest`` defaults to ``xtol``; ``> 0.5``: corners and centre only).
    mu_options : dict, optional
        Certificate options for both sides, as in :func:`robust_flutter_margin`.
    screen : bool
        Rank the corners by the p-method first and run exact crossings only where they can decide
        the extreme (default True).
    evaluator : FlutterEvaluator, optional
        Cache of evaluations to reuse (same ``flt`` and ``start``); default: a new one.
    certify_highest : bool
        Also certify the highest side's upper bound (default False).

    Returns
    -------
    (RobustFlutterMargin, RobustFlutterMargin)
        ``(lowest, highest)``.

    Examples
    --------
    >>> from lft_builders.cases.registry import load_case
    >>> from lft_builders.robust.lfts import mach_lft
    >>> from lft_builders.robust.parameters import stiffness_parameter
    >>> c = load_case("typical-section")
    >>> flt = mach_lft(c.modal, c.rfa(), mach=0.3, mach_range=(0.1, 0.6), altitude_m=0.0,
    ...                structural=[stiffness_parameter(c.modal, percent=10)])
    >>> lo, hi = robust_flutter_range(flt, start=0.1, certify=False, xtol=0.75)
    >>> lo.worst_case, hi.worst_case, lo.point.value < hi.point.value
    ({'stiffness': -10.0}, {'stiffness': 10.0}, True)
    """
    p = flt.parameters[flt.flight]
    start = p.lower if start is None else float(start)
    ev = FlutterEvaluator(flt, start=start) if evaluator is None else evaluator
    common = {"start": start, "max_evals": max_evals, "screen": screen, "evaluator": ev}
    lowest = robust_flutter_margin(flt, side="lowest", certify=certify, xtol=xtol, mu_options=mu_options,
                                   **common)
    highest = robust_flutter_margin(flt, side="highest", certify=certify_highest, mu_options=mu_options,
                                    xtol=xtol if xtol_highest is None else xtol_highest, **common)
    return lowest, highest
