"""Shared set-up of the classical flutter solvers: structure, sweeps, flight conditions, result filling.

Used by :mod:`lft_builders.flutter.pk` (p-k, k) and :mod:`lft_builders.flutter.solvers` (p, matched
p-k). A branch that carries no aerodynamic force (``q |Q v| < AERO_FREE_TOL |K v|``) is never
reported as flutter.

Rigid-body modes (free aircraft, 0 Hz) are tracked with an eigenvalue scale of half the lowest
elastic frequency (:func:`rigid_match_scale`); their crossings through the neutral roots at p = 0
are dropped by :func:`drop_neutral_rigid`.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

from lft_builders.aero.table import GAFTable
from lft_builders.flutter.result import FlutterResult, damping_from_root
from lft_builders.modal import ModalModel

__all__ = ["AERO_FREE_TOL", "NEUTRAL_TOL", "modal_structure", "check_sweep", "flight_conditions",
           "TableAtMach", "aero_force_ratio", "new_result", "store_root", "crossing_refiner",
           "rigid_match_scale", "drop_neutral_rigid"]

AERO_FREE_TOL = 1e-8
NEUTRAL_TOL = 1e-2  # reduced root |p| b / V below which a rigid-body real root counts as neutral


# --------------------------------------------------------------------------------------------------
# shared set-up
# --------------------------------------------------------------------------------------------------

def modal_structure(modal: ModalModel):
    """Natural frequencies, mode shapes, mode names and the frequency tolerance of a modal model.

    Parameters
    ----------
    modal : ModalModel
        Structural model.

    Returns
    -------
    (omega, Phi, names, omega_tol)
    """
    if not isinstance(modal, ModalModel):
        raise TypeError(f"modal must be a ModalModel, got {type(modal).__name__}")
    w2, Phi = sla.eigh(modal.K, modal.M)
    om = np.sqrt(np.clip(w2, 0.0, None))
    diag = np.allclose(modal.M, np.diag(np.diag(modal.M))) and np.allclose(modal.K, np.diag(np.diag(modal.K)))
    if diag:
        names = [modal.names[int(np.argmax(np.abs(Phi[:, j])))] for j in range(modal.n_modes)]
    else:
        names = [f"mode {j + 1}" for j in range(modal.n_modes)]
    omega_tol = 1e-6 * max(om.max(), 1e-3)
    return om, Phi, names, omega_tol


def check_sweep(name, values):
    """The sweep values as a strictly increasing positive 1-D array (errors name the argument).

    Parameters
    ----------
    name : str
        Argument name for the error message.
    values : float or array_like
        Sweep values.
    """
    s = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    if s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(f"{name} must be finite positive values, got {values!r}")
    if s.size > 1 and np.any(np.diff(s) <= 0):
        raise ValueError(f"{name} must be strictly increasing")
    return s


def flight_conditions(speeds_mps, rho_kgm3, q_pa, speed_mps, machs, altitude_m, mach, speed_of_sound_mps,
                      path=None):
    """-> (sweep_name, sweep values, cond(s) -> (rho, V, aero Mach or None, reported Mach)).

    Parameters
    ----------
    speeds_mps : array_like or None
        True-airspeed sweep [m/s].
    rho_kgm3 : float or None
        Air density [kg/m^3].
    q_pa : array_like or None
        Dynamic-pressure sweep [Pa].
    speed_mps : float or None
        Fixed true airspeed of a dynamic-pressure sweep [m/s].
    machs : array_like or None
        Mach sweep (matched: speed = Mach x speed of sound).
    altitude_m : float or None
        ISA altitude [m] (density and speed of sound).
    mach : float or None
        Aerodynamic Mach of speed / dynamic-pressure sweeps.
    speed_of_sound_mps : float or None
        Speed of sound [m/s] (overrides the altitude's).
    path : callable or None
        Matched flight path ``path(s) -> (rho_kgm3, speed_mps, mach)`` over the sweep values
        ``speeds_mps`` (e.g. PKNL-style (rho, Mach, V) triplets); the sweep is then named ``"path"``.
    """
    if path is not None:
        if not callable(path):
            raise TypeError("path must be callable: sweep value -> (rho_kgm3, speed_mps, mach)")
        s = check_sweep("path sweep values (speeds_mps)", speeds_mps)

        def cond_path(x):
            rho, V, ma = (float(v) for v in path(x))
            return rho, V, ma, ma

        return "path", s, cond_path
    a = None if speed_of_sound_mps is None else float(speed_of_sound_mps)
    rho_alt = None
    if altitude_m is not None:
        from lft_builders import atmosphere

        rho_alt = float(atmosphere.density_kgm3(altitude_m))
        a = float(atmosphere.speed_of_sound_mps(altitude_m)) if a is None else a
    rho = rho_alt if rho_kgm3 is None else float(rho_kgm3)
    if rho is not None and (not np.isfinite(rho) or rho <= 0):
        raise ValueError(f"air density must be > 0 kg/m^3, got {rho_kgm3!r}")
    if a is not None and (not np.isfinite(a) or a <= 0):
        raise ValueError(f"speed of sound must be > 0 m/s, got {a!r}")
    given = [x is not None for x in (speeds_mps, q_pa, machs)]
    if sum(given) != 1:
        raise ValueError("give exactly one sweep: speeds_mps (with rho_kgm3 or altitude_m), q_pa (with "
                         "speed_mps) or machs (with altitude_m, or rho_kgm3 and speed_of_sound_mps)")
    rep = (lambda V: V / a) if a is not None else (lambda V: np.nan if mach is None else float(mach))
    if machs is not None:
        s = check_sweep("machs", machs)
        if rho is None or a is None:
            raise ValueError("a Mach sweep needs altitude_m (or rho_kgm3 and speed_of_sound_mps)")
        return "mach", s, lambda m: (rho, m * a, m, m)
    if q_pa is not None:
        s = check_sweep("q_pa", q_pa)
        if speed_mps is None or not float(speed_mps) > 0:
            raise ValueError("a dynamic-pressure sweep needs a positive speed_mps")
        V = float(speed_mps)
        return "q_pa", s, lambda q: (2 * q / V**2, V, mach, rep(V))
    s = check_sweep("speeds_mps", speeds_mps)
    if rho is None:
        raise ValueError("a speed sweep needs rho_kgm3 or altitude_m")
    return "speed_mps", s, lambda V: (rho, V, mach, rep(V))


class TableAtMach:
    """Single-Mach table cache with k clipped to the tabulated range (end values held).

    Parameters
    ----------
    table : GAFTable
        The table (one or several Mach numbers).
    """

    def __init__(self, table):
        if not isinstance(table, GAFTable):
            raise TypeError(f"table must be a GAFTable, got {type(table).__name__}")
        self.table = table
        self.cache = {}
        self.clipped = 0
        self.k = table.k
        pos = table.k[table.k > 0]
        self.k_floor = float(pos[0]) if pos.size else 1e-6

    def __call__(self, k, mach):
        key = None if mach is None else round(float(mach), 12)
        if key not in self.cache:
            self.cache[key] = self.table.at_mach(mach) if (self.table.mach.size > 1 or mach is not None
                                                           and self.table.has_mach) else self.table
        t = self.cache[key]
        if k < self.k[0] or k > self.k[-1]:
            self.clipped += 1
        return t.interpolate(float(np.clip(k, self.k[0], self.k[-1])))


def aero_force_ratio(q, Qv, modal, v, p):
    """``q |Q v|`` relative to the structural force of a root (aero-free branches have ~0).

    Parameters
    ----------
    q : float
        Dynamic pressure factor.
    Qv : ndarray
        Aerodynamic force of the mode shape.
    modal : ModalModel
        Structural model.
    v : ndarray
        Mode shape.
    p : complex
        Root.
    """
    den = max(np.linalg.norm(modal.K @ v), abs(p) ** 2 * np.linalg.norm(modal.M @ v),
              1e-12 * np.linalg.norm(modal.K) * np.linalg.norm(v), 1e-300)
    return q * np.linalg.norm(Qv) / den


def new_result(method, name, s, n, names, b):
    """An empty (NaN) :class:`FlutterResult` for ``n`` modes over the sweep ``s``.

    Parameters
    ----------
    method : str
        Method name.
    name : str
        Sweep variable name.
    s : ndarray
        Sweep values.
    n : int
        Number of modes.
    names : list of str
        Mode names.
    b : float
        Reference semi-chord [m].
    """
    z = np.full((n, s.size), np.nan)
    nan = np.full(s.size, np.nan)
    res = FlutterResult(method, name, s, z.copy(), z.copy(), nan.copy(), nan.copy(),
                        np.full((n, s.size), np.nan + 0j), z.copy(), z.copy(), z.copy(), z.copy(),
                        np.zeros((n, s.size), dtype=bool), list(names), np.zeros(n, dtype=bool), b)
    res.eigenvector = np.full((n, s.size, n), np.nan + 0j)
    return res


def store_root(res, m, i, p, V, rho, mach_rep, b, omega_tol, ok, v=None):
    """Write root ``p`` of mode ``m`` at sweep point ``i`` into ``res`` (damping, frequency, k, q).

    Parameters
    ----------
    res : FlutterResult
        Result being filled.
    m, i : int
        Mode and sweep index.
    p : complex
        Root [1/s].
    V : float
        True airspeed [m/s].
    rho : float
        Air density [kg/m^3].
    mach_rep : float
        Reported Mach number.
    b : float
        Reference semi-chord [m].
    omega_tol : float
        Frequency below which a root counts as real [rad/s].
    ok : bool
        Whether the root converged.
    v : complex ndarray, optional
        Eigenvector of the root (model coordinates), stored in ``res.eigenvector[m, i]``.
    """
    g, z = damping_from_root(p, V, b, omega_tol)
    res.eigenvalue[m, i] = p
    if v is not None:
        res.eigenvector[m, i] = v
    res.damping_g[m, i], res.zeta[m, i] = g, z
    res.frequency_hz[m, i] = max(p.imag, 0.0) / (2 * np.pi)
    res.k[m, i] = max(p.imag, 0.0) * b / V
    res.speed_mps[m, i], res.q_pa[m, i] = V, 0.5 * rho * V * V
    res.rho_kgm3[i], res.mach[i] = rho, mach_rep
    res.converged[m, i] = ok


def crossing_refiner(res, solve, cond, b, omega_tol):
    """Brent refinement of a crossing on the sweep variable; solve(m, i, s) -> root p.

    Parameters
    ----------
    res : FlutterResult
        The swept result.
    solve : callable
        ``solve(m, i, s)`` -> root of mode m near sweep point i at sweep value s.
    cond : callable
        Sweep value -> (rho, V, aero Mach, reported Mach).
    b : float
        Reference semi-chord [m].
    omega_tol : float
        Frequency tolerance [rad/s].
    """

    def refine(m, i, t):
        s0, s1 = res.sweep[i], res.sweep[i + 1]

        def g_of(s):
            rho, V, _, _ = cond(s)
            return float(damping_from_root(solve(m, i, s), V, b, omega_tol)[0])

        try:
            g0, g1 = g_of(s0), g_of(s1)
            if not g0 <= 0.0 < g1:
                return None
            s = brentq(g_of, s0, s1, xtol=1e-10 * abs(s1), rtol=1e-12, maxiter=100)
        except (ValueError, RuntimeError, np.linalg.LinAlgError):
            return None
        rho, V, _, mrep = cond(s)
        p = solve(m, i, s)
        w = max(p.imag, 0.0)
        return {"sweep": float(s), "speed_mps": float(V), "rho_kgm3": float(rho), "mach": float(mrep),
                "frequency_hz": w / (2 * np.pi), "k": w * b / V}

    return refine


# --------------------------------------------------------------------------------------------------
# rigid-body modes
# --------------------------------------------------------------------------------------------------

def rigid_match_scale(om, rigid):
    """Eigenvalue scale of the root matching for rigid-body modes (0 Hz).

    Half the lowest elastic frequency, so that a rigid mode follows its mode shape (e.g. pitch ->
    the short-period root) rather than the nearest of the neutral roots at p = 0.

    Parameters
    ----------
    om : ndarray
        Natural frequencies [rad/s].
    rigid : ndarray of bool
        Which modes are rigid-body modes.

    Returns
    -------
    float
        The scale [rad/s] (1.0 when every mode is rigid).

    Examples
    --------
    >>> import numpy as np
    >>> rigid_match_scale(np.array([0.0, 0.0, 10.0, 30.0]), np.array([True, True, False, False]))
    5.0
    """
    el = np.asarray(om)[~np.asarray(rigid, dtype=bool)]
    return 0.5 * float(el.min()) if el.size else 1.0


def drop_neutral_rigid(res, rigid, tol=NEUTRAL_TOL):
    """Drop the 'crossings' of rigid-body modes through their neutral roots (in place).

    A free aircraft has neutral roots at p = 0 (heave displacement; flight-path angle without
    gravity): their damping is round-off (|g| ~ 1e-8 .. 1e-5, random sign), not divergence, and a
    rigid branch passing from a real to a complex root near p = 0 is no flutter. A rigid mode's
    crossing is kept only where its reduced root ``|p| b / V`` exceeds ``tol`` on both sides of the
    crossing (``unstable_at_start`` is left unchanged). Adds the notes ``rigid_modes`` and
    ``neutral_rigid_modes`` (rigid branches that stay real and neutral over the whole sweep).

    Parameters
    ----------
    res : FlutterResult
        The swept result with its crossings found.
    rigid : array_like of bool
        Which modes are rigid-body modes.
    tol : float
        Reduced-root threshold ``|p| b / V`` of a neutral root.
    """
    rigid = np.asarray(rigid, dtype=bool)
    if not np.any(rigid):
        return
    pr = np.abs(res.eigenvalue) * res.b_ref / np.where(res.speed_mps > 0, res.speed_mps, np.inf)
    neutral = [int(m) for m in np.flatnonzero(rigid) if np.nanmax(np.where(
        np.abs(res.frequency_hz[m]) > 0, np.inf, pr[m])) < tol]

    def keep(pt):
        if not rigid[pt.mode]:
            return True
        i = int(np.clip(np.searchsorted(res.sweep, pt.sweep_value) - 1, 0, res.sweep.size - 2))
        return bool(min(pr[pt.mode, i], pr[pt.mode, i + 1]) >= tol)

    res.divergence_points = [p for p in res.divergence_points if keep(p)]
    res.flutter_points = [p for p in res.flutter_points if keep(p)]
    res.notes["rigid_modes"] = [int(m) for m in np.flatnonzero(rigid)]
    res.notes["neutral_rigid_modes"] = neutral
