"""Flutter values of structural parameter sets, cached, and the search for their extremes over the
structural box (used by :func:`lft_builders.robust.margin.robust_flutter_margin`).
"""

from __future__ import annotations

import itertools
import time

import numpy as np

from lft_builders.robust.nominal import flutter_point_at, nominal_margin, p_method_scan

__all__ = ["FlutterEvaluator", "search_extreme"]

_SCREEN_RTOL = 1e-4  # screened values this close to the best exact value get an exact crossing


def _flutter_value(flt, deltas, start):
    phys = flt.physical(deltas)
    st = {n: v for n, v in phys.items() if n != flt.flight}
    try:
        m = nominal_margin(flt, structural=st, start=start)
    except ValueError:
        return start, None  # unstable at start: flutter at (or below) the start
    return (np.inf, None) if m.point is None else (m.point.value, m.point)


class FlutterEvaluator:
    """Flutter values of structural parameter sets of one LFT, cached and shared between searches.

    Two levels, each cached per normalised parameter set (rounded to 1e-12):

    * :meth:`exact` -- the exact LFT crossing (:func:`lft_builders.robust.nominal.nominal_margin`, a
      Kronecker pencil for small models): ``(value, MarginPoint or None)``; with
      ``exact="p-method"`` instead the screened value (below) bisected to 1e-12 and verified on the
      direct model (:func:`lft_builders.robust.nominal.flutter_point_at`): for LFTs whose exact
      crossing is expensive (a large repeated flight block, where the frequency search costs tens of
      seconds); the value is a flutter onset of the direct model, only the grid-free guarantee of
      the crossing is lost (a stability window narrower than the scan spacing can be missed);
    * :meth:`screen` -- the p-method on the directly built model
      (:func:`lft_builders.robust.nominal.p_method_scan`): the count of unstable eigenvalues on a grid of
      spacing ``(upper - start) / (screen_points - 1)`` from ``start`` to ``screen_stop`` (default
      ``start + 4 (upper - start)``, beyond the range because the exact crossing also reports
      extrapolated values), the first increase bisected. ``inf`` means stable up to
      ``screen_stop``. A ranking device only: every reported value comes from :meth:`exact`.

    Share one evaluator between :func:`robust_flutter_margin` calls on the same LFT and start
    (``evaluator=``) so the lowest and highest searches do not repeat crossings.

    Parameters
    ----------
    flt : FlutterLFT
    start : float, optional
        Flight-parameter value the crossings start from (default: the lower end of its range).
    screen_points : int
        Grid points of the screening scan over ``[start, upper]`` (default 241).
    screen_stop : float, optional
        End of the screening scan (default ``start + 4 (upper - start)``).
    exact : {"crossing", "p-method"}
        What :meth:`exact` computes (see above).

    Examples
    --------
    >>> from lft_builders.cases.registry import load_case
    >>> from lft_builders.robust.lfts import mach_lft
    >>> from lft_builders.robust.parameters import stiffness_parameter
    >>> c = load_case("typical-section")
    >>> flt = mach_lft(c.modal, c.rfa(), mach=0.3, mach_range=(0.1, 0.6), altitude_m=0.0,
    ...                structural=[stiffness_parameter(c.modal, percent=10)])
    >>> ev = FlutterEvaluator(flt, start=0.1)
    >>> v_exact, _ = ev.exact({"stiffness": -1.0})
    >>> abs(ev.screen({"stiffness": -1.0}) / v_exact - 1) < 1e-6
    True
    """

    def __init__(self, flt, *, start: float | None = None, screen_points: int = 241,
                 screen_stop: float | None = None, exact: str = "crossing"):
        if exact not in ("crossing", "p-method"):
            raise ValueError(f"exact must be 'crossing' or 'p-method', got {exact!r}")
        self.exact_method = exact
        self.flt = flt
        self.names = [n for n in flt.parameters if n != flt.flight]
        p = flt.parameters[flt.flight]
        self.start = p.lower if start is None else float(start)
        if not np.isfinite(self.start):
            raise ValueError(f"start must be finite, got {start!r}")
        if int(screen_points) < 2:
            raise ValueError(f"screen_points must be >= 2, got {screen_points!r}")
        self.screen_points = int(screen_points)
        top = max(p.upper, self.start)
        self.upper = top
        self.screen_stop = (self.start + 4.0 * (top - self.start) if screen_stop is None
                            else float(screen_stop))
        self._exact = {}
        self._screen = {}
        self._physical = {}
        self.n_exact = 0
        self.n_screen = 0
        self.time_s = {"exact": 0.0, "screen": 0.0}

    def _x(self, x):
        if isinstance(x, dict):
            unknown = sorted(set(x) - set(self.names))
            if unknown:
                raise KeyError(f"unknown structural parameter(s) {unknown}; known: {self.names}")
            x = [float(x.get(n, 0.0)) for n in self.names]
        x = np.asarray(x, dtype=float).ravel()
        if x.shape != (len(self.names),):
            raise ValueError(f"expected {len(self.names)} normalised values ({self.names}), got {x.shape}")
        return x

    def key(self, x) -> tuple:
        """Cache key of a normalised parameter set (array in ``names`` order or dict)."""
        return tuple(np.round(self._x(x), 12).tolist())

    def physical(self, x) -> dict:
        """Physical values of the structural parameters of a normalised set."""
        k = self.key(x)
        if k not in self._physical:
            ph = self.flt.physical(dict(zip(self.names, k)))
            self._physical[k] = {n: ph[n] for n in self.names}
        return self._physical[k]

    def has_exact(self, x) -> bool:
        return self.key(x) in self._exact

    def exact(self, x):
        """``(value, MarginPoint or None)`` by the exact LFT crossing (``start`` if unstable at
        ``start``, ``inf`` if no crossing)."""
        k = self.key(x)
        if k not in self._exact:
            t0 = time.perf_counter()
            if self.exact_method == "p-method":
                self._exact[k] = self._p_method_value(x)
            else:
                self._exact[k] = _flutter_value(self.flt, dict(zip(self.names, self._x(x))), self.start)
            self.n_exact += 1
            self.time_s["exact"] += time.perf_counter() - t0
        return self._exact[k]

    def _p_method_value(self, x):
        v = self.screen(x)
        if not np.isfinite(v):
            return np.inf, None
        if v <= self.start:
            return self.start, None
        pt = flutter_point_at(self.flt, v, self.physical(x), method="p-method (direct model)")
        return v, pt

    def screen(self, x) -> float:
        """p-method value of the direct model (``inf``: stable up to ``screen_stop``)."""
        k = self.key(x)
        if k not in self._screen:
            t0 = time.perf_counter()
            self._screen[k] = self._scan(self.physical(x))
            self.n_screen += 1
            self.time_s["screen"] += time.perf_counter() - t0
        return self._screen[k]

    def _scan(self, st):
        lo, hi, stop = self.start, self.upper, self.screen_stop
        n = self.screen_points
        try:
            if hi > lo:
                pt = p_method_scan(self.flt, lo, hi, structural=st, n=n)
                if pt is not None:
                    return pt.value
            if stop > hi:
                step = (hi - lo) / (n - 1) if hi > lo else (stop - hi) / (n - 1)
                m = int(np.ceil((stop - hi) / step)) + 1
                pt = p_method_scan(self.flt, hi, stop, structural=st, n=max(m, 2))
                if pt is not None:
                    return pt.value
        except ValueError:  # unstable at the scan start (only possible at ``start``)
            return lo
        return np.inf

    def value(self, x) -> float:
        """Best known value: exact if computed, else screened."""
        k = self.key(x)
        return self._exact[k][0] if k in self._exact else self.screen(x)


def _could_beat(s, b, sign, stop, rtol=_SCREEN_RTOL):
    """Can a point with screened value ``s`` have an exact value at least as extreme as ``b``?"""
    if not np.isfinite(s):  # stable up to the scan end: exact value unknown, beyond ``stop``
        return sign < 0 or not (b < stop)
    if not np.isfinite(b):
        return sign > 0  # lowest: anything finite beats inf; highest: nothing finite beats inf
    return sign * s <= sign * b + rtol * abs(b)


def _select_screened(ev, pts, sign):
    """Best of ``pts`` by exact value, exact crossings only where the screen says they can matter."""
    s = [ev.screen(x) for x in pts]
    finite = [v for v in s if np.isfinite(v)]
    b = (min if sign > 0 else max)(finite) if finite else np.inf
    while True:
        todo = [i for i, x in enumerate(pts)
                if not ev.has_exact(x) and _could_beat(s[i], b, sign, ev.screen_stop)]
        if not todo:
            break
        for i in todo:
            ev.exact(pts[i])
        done = [ev.exact(x)[0] for x in pts if ev.has_exact(x)]
        b = min(done) if sign > 0 else max(done)
    exact = [x for x in pts if ev.has_exact(x)]
    return sorted(exact, key=lambda x: sign * ev.exact(x)[0])[0]


def search_extreme(ev, start, sign, max_evals, xtol, screen=True):
    """Extreme flutter value over the structural box: corners and centre first (screened), then a
    coordinate pattern search with halving steps from the best of them.

    Parameters
    ----------
    ev : FlutterEvaluator
        The evaluator (its caches are shared).
    start : float
        Flight-parameter value the crossings start from.
    sign : {1, -1}
        ``1`` for the lowest value, ``-1`` for the highest.
    max_evals : int
        Budget of pattern-search points.
    xtol : float
        Smallest step (normalised).
    screen : bool
        Rank the corners by the p-method screen before computing exact crossings.

    Returns
    -------
    (ndarray, (float, MarginPoint or None), list)
        The best normalised set, its exact value and point, and ``(physical set, value)`` of every
        point touched.
    """
    names = ev.names
    touched = []

    def touch(x):
        k = ev.key(x)
        if k not in touched:
            touched.append(k)

    def f(x):
        touch(x)
        return ev.exact(x)

    m = len(names)
    corners = [np.array(c, float) for c in itertools.product([-1.0, 1.0], repeat=m)] if m <= 10 else []
    pts = corners + [np.zeros(m)]
    for x in pts:
        touch(x)
    if screen:
        best = _select_screened(ev, pts, sign).copy()
    else:
        best = sorted(pts, key=lambda x: sign * f(x)[0])[0].copy()
    fb = f(best)[0]
    h = 0.5
    n_local = len(pts)
    while h >= xtol and n_local < max_evals:
        improved = False
        for i in range(m):
            for s in (1.0, -1.0):
                y = best.copy()
                y[i] = np.clip(y[i] + s * h, -1, 1)
                if ev.key(y) not in touched:
                    n_local += 1
                fy = f(y)[0]
                if sign * fy < sign * fb - 1e-12 * abs(fb) - 1e-15:
                    best, fb, improved = y, fy, True
        if not improved:
            h /= 2
    evals = [(ev.physical(k), ev.value(k)) for k in touched]
    return best, f(best), evals
