"""Nominal flutter margins in one flight parameter, exact and grid-free, in physical units.

:func:`nominal_margin` takes a :class:`lft_builders.FlutterLFT` (flight block ``q``, ``mach`` or
``speed``), closes the structural blocks at given physical values, and finds every value of the
flight parameter at which an eigenvalue of the state matrix lies on the imaginary axis with
:func:`mulft.real.crossing.real_crossings` (Kronecker pencil: no frequency grid, no parameter grid). The
flutter point is the first crossing from the nominal in the requested direction at which the
model becomes unstable. It is reported in q, Mach, TAS, KEAS, frequency and mode, and verified by
the eigenvalues of the *directly built* state space (Eq. 7 of the F-16A/B heavy-store flutter
paper) just below and above it.

:func:`p_method_scan` is the classical p-method on the same RFA (eigenvalues of the directly
built state space along the flight parameter, a scan plus bisection): the independent check.
:func:`brute_force_margins` runs it on the corners or a grid of the structural box (the
cross-check of the robust margins of :mod:`lft_builders.robust.margin`, which re-exports it).

Examples
--------
>>> import numpy as np
>>> from lft_builders.modal import ModalModel
>>> from lft_builders.robust.lfts import dynamic_pressure_lft
>>> mm = ModalModel(np.eye(2), np.diag([100.0, 400.0]), damping_zeta=0.01)
>>> coef = np.zeros((4, 2, 2)); coef[0] = [[0.0, 2.0], [-1.0, 0.0]]; coef[1] = -0.2 * np.eye(2)
>>> coef[3] = 0.01 * np.eye(2)
>>> flt = dynamic_pressure_lft(mm, (coef, [0.3], 0.5), speed_mps=50.0, q_pa=10.0, q_range_pa=(0.0, 400.0))
>>> m = nominal_margin(flt)
>>> pm = p_method_scan(flt, 10.0, 400.0)
>>> m.point.verified, abs(m.point.value / pm.value - 1) < 1e-6
(True, True)
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from mulft.serialize import json_float

_KRON_AUTO_MAX = 900

__all__ = ["MarginPoint", "NominalMargin", "nominal_margin", "p_method_scan", "flutter_point_at",
           "BruteForceResult", "brute_force_margins", "flight_range_bounds"]


@dataclass
class MarginPoint:
    """One flutter point of a margin computation (LFT crossing or p-method scan), physical units.

    Not to be confused with :class:`lft_builders.flutter.result.FlutterPoint` (a point of a
    classical V-g / V-f sweep, with other fields).

    Attributes
    ----------
    parameter : str
        Flight-parameter name (``"q_pa"``, ``"mach"`` or ``"speed_mps"``).
    value : float
        Flutter value of the flight parameter [Pa, Mach or m/s].
    delta : dict
        Normalised values of the LFT's blocks at the point (flight block and structural blocks).
    eigenvalue : complex
        The eigenvalue on the imaginary axis at the point [rad/s].
    q_pa, mach, tas_mps, keas, density_kgm3 : float
        Flight condition at the point (``mach`` None when unknown).
    omega_rad_s, frequency_hz : float
        Frequency of the eigenvalue on the axis.
    mode, mode_index : str, int
        Structural mode dominating the critical eigenvector (largest ``|eta_j|^2 M_jj``).
    structural : dict
        Physical values of the structural parameters at which the point holds.
    verified : bool
        Direct state space: an eigenvalue on the axis (relative real part < 1e-6) and one more
        unstable eigenvalue just above than just below the point.
    residual : float
        ``|Re lambda| / |lambda|`` of the direct model at the point.
    within_range : bool
        The value lies in the flight parameter's range (and the Mach fit range for Mach LFTs).
    method : str
    """

    parameter: str
    value: float
    delta: float
    q_pa: float
    mach: float | None
    tas_mps: float
    keas: float
    density_kgm3: float
    omega_rad_s: float
    frequency_hz: float
    mode: str
    mode_index: int
    structural: dict
    verified: bool
    residual: float
    within_range: bool
    method: str
    eigenvalue: complex = 0j

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in ("parameter", "mode", "mode_index", "verified", "within_range",
                                          "method")}
        for k in ("value", "delta", "q_pa", "mach", "tas_mps", "keas", "density_kgm3", "omega_rad_s",
                  "frequency_hz", "residual"):
            d[k] = json_float(getattr(self, k))
        d["structural"] = {k: float(v) for k, v in self.structural.items()}
        d["eigenvalue"] = [float(self.eigenvalue.real), float(self.eigenvalue.imag)]
        d["verified"] = bool(self.verified)
        d["within_range"] = bool(self.within_range)
        return d


@dataclass
class NominalMargin:
    """Result of :func:`nominal_margin`.

    Attributes
    ----------
    point : MarginPoint or None
        First flutter point in the requested direction (None: none found).
    nominal : float
        Nominal flight-parameter value.
    margin : float
        ``point.value - nominal`` (physical units; inf when none).
    margin_percent : float
    crossings : list of dict
        Every verified axis crossing (physical value, omega, kind, crosses).
    direction : str
    method : str
    time_s : float
    """

    point: MarginPoint | None
    nominal: float
    margin: float
    margin_percent: float
    crossings: list = field(default_factory=list)
    direction: str = "up"
    method: str = ""
    time_s: float = 0.0
    _flt: object = field(default=None, repr=False)

    @property
    def within_range(self) -> bool:
        """A flutter point was found and it lies in the LFT's range (and its Mach fit range).

        A point outside is an extrapolation of the model (for a Mach LFT: of the Mach polynomials
        beyond the fitted Mach numbers) and must not be read as a flutter point of the aircraft.
        """
        return self.point is not None and bool(self.point.within_range)

    def to_dict(self) -> dict:
        return {"point": None if self.point is None else self.point.to_dict(), "nominal": self.nominal,
                "margin": json_float(self.margin), "margin_percent": json_float(self.margin_percent),
                "within_range": self.within_range, "crossings": self.crossings,
                "direction": self.direction, "method": self.method, "time_s": self.time_s}

    def plot(self, ax=None, *, n: int = 120):
        """Damping (``Re lambda / |lambda|``) of the direct model vs the flight parameter."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        flt = self._flt
        p = flt.parameters[flt.flight]
        hi = max(p.upper, self.point.value * 1.05) if self.point is not None else p.upper
        xs = np.linspace(p.lower if p.lower > 0 else hi * 1e-3, hi, n)
        st = self.point.structural if self.point is not None else {}
        z = np.array([_zetas(flt.direct_state_matrix({flt.flight: x, **st}), flt.n_modes) for x in xs])
        ax.plot(xs, z, lw=1)
        ax.axhline(0, color="k", lw=0.6)
        if self.point is not None:
            ax.axvline(self.point.value, color="r", lw=0.8, label="flutter")
            ax.legend()
        ax.set_xlabel(flt.flight)
        ax.set_ylabel("damping Re(lambda)/|lambda|")
        return ax


def _zetas(A, n):
    ev = np.linalg.eigvals(A)
    ev = ev[ev.imag > 1e-9 * np.abs(ev).max()]
    ev = ev[np.argsort(-np.abs(ev))][: n] if ev.size > n else ev
    return np.sort(ev.real / np.abs(ev))[::-1][:n] if ev.size == n else np.pad(
        np.sort(ev.real / np.abs(ev))[::-1], (0, max(0, n - ev.size)), constant_values=np.nan)[:n]


def _n_unstable(A):
    ev = np.linalg.eigvals(A)
    return int(np.sum(ev.real > 1e-10 * max(np.abs(ev).max(), 1.0)))


def _mode_of(A, lam, flt):
    w, V = np.linalg.eig(A)
    i = int(np.argmin(np.abs(w - lam)))
    v = V[: flt.n_modes, i]
    e = np.abs(v) ** 2 * np.diag(flt.model.M)
    j = int(np.argmax(e))
    return j, flt.model.names[j]


def _near_real(A, lam):
    ev = np.linalg.eigvals(A)
    return float(ev[np.argmin(np.abs(ev - lam))].real)


def flutter_point_at(flt, value: float, structural=None, *, method: str = "direct",
                     direction: str = "up") -> MarginPoint:
    """Describe a flutter point at a flight-parameter value and verify it on the direct model.

    ``verified``: the direct state matrix has an eigenvalue on the axis (relative real part below
    1e-6) whose real part changes sign from negative to positive across the point in the given
    ``direction`` (the onset of flutter or divergence).

    Parameters
    ----------
    flt, value : FlutterLFT, float
        The flutter LFT and the flight-parameter value (its unit: Pa, Mach number or m/s).
    structural : dict, optional
        Physical values of the structural parameters (default: their nominal values).
    method, direction : str
        Label stored in ``MarginPoint.method``; ``"up"`` (default) or ``"down"``, the onset side.
    """
    structural = dict(structural or {})
    vals = {flt.flight: float(value), **structural}
    A = flt.direct_state_matrix(vals)
    ev = np.linalg.eigvals(A)
    scale = max(np.abs(ev).max(), 1.0)
    rel = np.abs(ev.real) / np.maximum(np.abs(ev), 1e-9 * scale)
    cand = np.flatnonzero(ev.imag >= 0)
    i = cand[np.argmin(rel[cand])] if cand.size else int(np.argmin(rel))
    lam = ev[i]
    p = flt.parameters[flt.flight]
    h = 1e-6 * max(p.radius, abs(value))
    re_lo = _near_real(flt.direct_state_matrix({**vals, flt.flight: value - h}), lam)
    re_hi = _near_real(flt.direct_state_matrix({**vals, flt.flight: value + h}), lam)
    onset = (re_hi > 0 > re_lo) if direction == "up" else (re_lo > 0 > re_hi)
    j, name = _mode_of(A, lam, flt)
    fc = flt.flight_condition(value)
    within = p.lower - 1e-12 <= value <= p.upper + 1e-12
    if flt.fit is not None:
        lo, hi = flt.fit.mach_range
        within = within and lo - 1e-12 <= value <= hi + 1e-12
    full = {n: flt._physical(structural)[n] for n in flt.parameters if n != flt.flight}
    return MarginPoint(flt.flight, float(value), float((value - p.center) / p.radius), fc["q_pa"],
                        fc["mach"], fc["tas_mps"], fc["keas"], fc["density_kgm3"], float(abs(lam.imag)),
                        float(abs(lam.imag) / (2 * np.pi)), name, j, full,
                        bool(rel[i] < 1e-6 and onset), float(rel[i]), bool(within), method,
                        complex(lam))


def flight_range_bounds(flt):
    """(lower, upper) of the flight parameter where the LFT is valid (block range and Mach fit range).

    Parameters
    ----------
    flt : FlutterLFT
        The flutter LFT (its flight Parameter and, when present, its Mach fit).
    """
    p = flt.parameters[flt.flight]
    lo, hi = p.lower, p.upper
    if getattr(flt, "fit", None) is not None:
        flo, fhi = flt.fit.mach_range
        lo, hi = max(lo, flo), min(hi, fhi)
    return lo, hi


def _scan_onset(flt, vals, x0, x_end, n):
    """First onset of instability of the direct model on ``(x0, x_end]`` (scan + bisection) or None.

    The count of unstable eigenvalues of the directly built state matrix is evaluated on ``n``
    points; its first increase is bisected to ~1e-13 (relative).
    """
    if n < 2 or x_end == x0:
        return None

    def nu(x):
        return _n_unstable(flt.direct_state_matrix({**vals, flt.flight: x}))

    xs = np.linspace(x0, x_end, int(n))
    for x1, x2 in zip(xs[:-1], xs[1:]):
        if nu(x2) > 0:
            lo, hi = x1, x2  # nu(lo) == 0 < nu(hi)
            while abs(hi - lo) > 1e-13 * max(abs(hi), abs(lo), 1e-300):
                mid = 0.5 * (lo + hi)
                if nu(mid) > 0:
                    hi = mid
                else:
                    lo = mid
            return 0.5 * (lo + hi)
    return None


def nominal_margin(flt, *, direction: str = "up", structural=None, start: float | None = None,
                   method: str = "auto", scan_points: int | None = None) -> NominalMargin:
    """Exact, grid-free flutter margin in the flight parameter of a :class:`FlutterLFT`.

    Parameters
    ----------
    flt : FlutterLFT
    direction : {"up", "down"}
        Search for increasing (default) or decreasing flight-parameter values from ``start``.
    structural : dict, optional
        Physical values of the structural parameters (default: their nominal values).
    start : float, optional
        Starting flight-parameter value (default the nominal); must be stable.
    method : {"auto", "kronecker", "p11"}
        Passed to :func:`mulft.real.crossing.real_crossings` (``kronecker`` is exact, a dense pencil of
        size ``nx^2 + 2 nx r``; ``p11`` searches real eigenvalues of the loop along frequency).
        ``auto``: Kronecker up to size 900, else p11.
    scan_points : int, optional
        Safety net for the ``p11`` search (a frequency-grid search that can miss a crossing whose
        eigenvalue branch is sharper than its grid): the directly built state matrix is also
        scanned on this many points from ``start`` to the end of the LFT's range (or to the
        crossing found, if nearer), and an earlier onset is bisected and reported instead
        (``method`` then ends in ``+scan``). Default 241 for ``p11``, 0 for ``kronecker``.

    Returns
    -------
    NominalMargin
        ``point`` is None when no flutter exists in that direction (then ``margin = inf``).
        ``point.within_range`` (and ``NominalMargin.within_range``) is False for a point outside
        the LFT's range or, for a Mach LFT, outside the fitted Mach numbers: such a point is an
        extrapolation and is not a flutter point of the model's validity domain.

    Raises
    ------
    ValueError
        Bad direction, or the model is unstable at ``start``.
    """
    from mulft.real.crossing import real_crossings

    t0 = time.perf_counter()
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    structural = dict(structural or {})
    if flt.flight in structural:
        raise ValueError(f"{flt.flight!r} is the flight parameter; give it as start=")
    p = flt.parameters[flt.flight]
    x0 = p.nominal if start is None else float(start)
    phys = flt._physical({**structural, flt.flight: x0})
    if _n_unstable(flt.direct_state_matrix(phys)) > 0:
        raise ValueError(f"the model is unstable at {flt.flight} = {x0} (start from a stable point)")
    fixed = {n: v for n, v in phys.items() if n != flt.flight}
    a, b, c, d, st = flt.plant_tuple(fixed)
    if method == "auto":  # the dense Kronecker pencil costs O(size^3): keep it for small models
        size = a.shape[0] ** 2 + (2 * a.shape[0] * d.shape[0] if np.any(d) else 0)
        method = "kronecker" if size <= _KRON_AUTO_MAX else "p11"
    res = real_crossings(a, b, c, d, method=method)
    t_start = (x0 - p.center) / p.radius
    sgn = 1.0 if direction == "up" else -1.0
    crossings = []
    chosen, point = None, None
    for cr in sorted(res.crossings, key=lambda c_: sgn * c_.t):
        val = p.center + p.radius * cr.t
        crossings.append({"value": float(val), "t": float(cr.t), "omega_rad_s": json_float(cr.omega),
                          "kind": cr.kind, "crosses": cr.crosses})
        if chosen is None and sgn * (cr.t - t_start) > 1e-12 and cr.kind != "illposed":
            fp = flutter_point_at(flt, val, fixed, method=f"lft-crossing ({res.method})",
                                  direction=direction)
            crossings[-1]["onset"] = bool(fp.verified)
            if fp.verified:
                chosen, point = val, fp
    used = res.method
    n_scan = (241 if res.method == "p11" else 0) if scan_points is None else int(scan_points)
    if n_scan > 0:
        lo, hi = flight_range_bounds(flt)
        end = hi if direction == "up" else lo
        if point is not None and sgn * (point.value - end) < 0:
            end = point.value
        if sgn * (end - x0) > 0:
            xs = _scan_onset(flt, fixed, x0, end, n_scan)
            if xs is not None and (point is None or sgn * (point.value - xs) > 1e-9 * max(abs(xs), 1.0)):
                point = flutter_point_at(flt, xs, fixed, method=f"direct scan ({res.method} missed it)",
                                         direction=direction)
                crossings.append({"value": float(xs), "t": float((xs - p.center) / p.radius),
                                  "omega_rad_s": point.omega_rad_s, "kind": "flutter (scan)",
                                  "crosses": True, "onset": bool(point.verified)})
        used = f"{res.method}+scan"
    margin = np.inf if point is None else point.value - x0
    pct = margin / abs(x0) * 100 if x0 != 0 else np.inf
    return NominalMargin(point, float(x0), float(margin), float(pct), crossings, direction, used,
                         time.perf_counter() - t0, flt)


def p_method_scan(flt, lower: float, upper: float, *, structural=None, n: int = 200,
                  xtol: float = 1e-12) -> MarginPoint | None:
    """p-method on the directly built state space: first instability in ``[lower, upper]``.

    The flight parameter is scanned on ``n`` points (the count of unstable eigenvalues of the
    direct model, Eq. 7 of the F-16A/B heavy-store paper, with the same RFA), the first change is
    bisected to ``xtol`` (relative). Independent of the LFT machinery. Returns None when stable on
    the whole interval.

    Parameters
    ----------
    flt, lower, upper : FlutterLFT, float, float
        Flutter LFT (its direct model is scanned); scan interval of the flight parameter, stable at ``lower``.
    structural : dict, optional
        Physical values of the structural parameters (default: their nominal values).
    n, xtol : int, float
        Number of scan points (default 200); relative bisection tolerance (default 1e-12).
    """
    structural = dict(structural or {})
    xs = np.linspace(float(lower), float(upper), int(n))

    def nu(x):
        return _n_unstable(flt.direct_state_matrix({flt.flight: x, **structural}))

    prev = nu(xs[0])
    if prev > 0:
        raise ValueError(f"the model is unstable at the scan start {flt.flight} = {lower}")
    for x1, x2 in zip(xs[:-1], xs[1:]):
        if nu(x2) > 0:
            lo, hi = x1, x2
            while hi - lo > xtol * max(abs(hi), 1e-300):
                mid = 0.5 * (lo + hi)
                if nu(mid) > 0:
                    hi = mid
                else:
                    lo = mid
            return flutter_point_at(flt, 0.5 * (lo + hi), structural, method="p-method scan")
    return None


@dataclass
class BruteForceResult:
    """p-method flutter values on a grid of the structural box.

    Attributes
    ----------
    values : list of dict
        Physical structural values of each grid point.
    flutter : ndarray
        Flutter value (flight parameter) per point (inf: none found in the scanned range).
    lowest, highest : float
    argmin, argmax : dict
        Grid points of the extremes.
    time_s : float
        Wall time of the scan [s].
    """

    values: list
    flutter: np.ndarray
    lowest: float
    highest: float
    argmin: dict
    argmax: dict
    time_s: float = 0.0

    def to_dict(self) -> dict:
        return {"values": [{k: float(v) for k, v in d.items()} for d in self.values],
                "flutter": [json_float(f) for f in self.flutter], "lowest": json_float(self.lowest),
                "highest": json_float(self.highest), "argmin": self.argmin, "argmax": self.argmax,
                "time_s": self.time_s}


def brute_force_margins(flt, *, points: int | str = "corners", start: float | None = None,
                        stop: float | None = None, n_scan: int = 120) -> BruteForceResult:
    """p-method (:func:`p_method_scan`) on the corners or a grid of the m-dimensional structural box.

    Parameters
    ----------
    flt, points : FlutterLFT, "corners" or int
        Flutter LFT with structural blocks; its box's ``2^m`` corners (default) or ``points^m`` grid.
    start, stop : float, optional
        Scan interval of the flight parameter (default: range low end, 1.5 x range high end); a
        grid point already unstable at ``start`` gets the flutter value ``start``.
    n_scan : int
        Scan points per grid point (default 120).
    """
    t0 = time.perf_counter()
    names = [n for n in flt.parameters if n != flt.flight]
    p = flt.parameters[flt.flight]
    start = p.lower if start is None else float(start)
    stop = 1.5 * p.upper if stop is None else float(stop)
    if points == "corners":
        axes = [[-1.0, 1.0]] * len(names)
    else:
        if not isinstance(points, (int, np.integer)) or points < 2:
            raise ValueError(f"points must be 'corners' or an integer >= 2, got {points!r}")
        axes = [np.linspace(-1, 1, int(points)).tolist()] * len(names)
    vals, fl = [], []
    for combo in itertools.product(*axes):
        phys = flt.physical(dict(zip(names, combo)))
        st = {n: phys[n] for n in names}
        try:
            pt = p_method_scan(flt, start, stop, structural=st, n=n_scan)
            f = np.inf if pt is None else pt.value
        except ValueError:
            f = start
        vals.append(st)
        fl.append(f)
    fl = np.array(fl)
    i, j = int(np.argmin(fl)), int(np.argmax(fl))
    return BruteForceResult(vals, fl, float(fl[i]), float(fl[j]), vals[i], vals[j], time.perf_counter() - t0)
