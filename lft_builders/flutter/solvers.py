"""Classical flutter solvers: p-method (RFA state space), p-k (on the table, no RFA), k-method (V-g).

Equation of motion in modal coordinates (DESIGN.md section 4)::

    M eta'' + C eta' + K (1 + i g) eta = q Q(ik) eta,    k = omega b_ref / V,  q = rho V^2 / 2

* :func:`pk_method` iterates on k for every mode and flight condition until ``k = Im(p) b / V``:

  - ``formulation="nastran"`` (default): NASTRAN's PK equation (Rodden & Johnson eq. 2-131), real
    matrices: ``[M p^2 + (C - q b Q^I/(V k)) p + (K - q Q^R)] u = 0``; structural damping enters as
    ``G_s / omega``; ``Q^I / k`` at ``k -> 0`` uses the first positive tabulated k.
  - ``formulation="complex"``: the standard complex-p p-k, ``[M p^2 + C p + K + i G_s - q Q(ik)] u = 0``.

  Both agree exactly where the damping is zero (the flutter point).
* :func:`p_method`: eigenvalues of the state-space model (:mod:`lft_builders.flutter.aeroelastic`) built
  from a Roger RFA, over a speed, dynamic-pressure or Mach sweep.
* :func:`k_method`: ``K (1 + i g) u = omega^2 [M + (rho/2)(b/k)^2 Q(ik)] u`` at each k; the required
  damping g against V = omega b / k (V-g). Rigid-body modes (omega = 0) are not represented.
* :func:`match_point`: p-k at a fixed altitude with the Mach number iterated to match the speed.

Mode tracking uses the MAC of the mode shapes plus eigenvalue proximity (one-to-one). Flutter
points are the zero crossings of g (negative to positive), interpolated between sweep points and
refined by root finding; a branch that carries no aerodynamic force (``q |Q v| < 1e-8 |K v|``) is
never reported as flutter. Divergence is a real root crossing zero.

Examples
--------
>>> import numpy as np
>>> from lft_builders.structure.typical_section import TypicalSection
>>> ts = TypicalSection.hodges_pierce()
>>> table = ts.gaf_table(np.linspace(0.0, 2.0, 201), theodorsen="hp")
>>> res = pk_method(ts.modal_model(), table, np.linspace(0.5, 3.0, 26), rho_kgm3=ts.rho_kgm3)
>>> round(res.flutter.speed_mps, 2), round(float(2 * np.pi * res.flutter.frequency_hz), 3)
(2.17, 0.644)
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

from lft_builders.aero.table import GAFTable
from lft_builders.flutter.aeroelastic import aeroelastic_state_space, equivalent_viscous_damping
from lft_builders.flutter.result import FlutterPoint, FlutterResult, damping_from_root, find_crossings
from lft_builders.modal import ModalModel
from lft_builders.aero.rfa import RFA
from lft_builders.flutter.tracking import mac, match_roots

__all__ = ["pk_method", "p_method", "k_method", "match_point", "FlutterResult", "FlutterPoint",
           "damping_from_root", "mac", "match_roots"]

_AERO_FREE_TOL = 1e-8


# --------------------------------------------------------------------------------------------------
# shared set-up
# --------------------------------------------------------------------------------------------------

def _structure(modal: ModalModel):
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


def _sweep(name, values):
    s = np.atleast_1d(np.asarray(values, dtype=float)).ravel()
    if s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(f"{name} must be finite positive values, got {values!r}")
    if s.size > 1 and np.any(np.diff(s) <= 0):
        raise ValueError(f"{name} must be strictly increasing")
    return s


def _conditions(speeds_mps, rho_kgm3, q_pa, speed_mps, machs, altitude_m, mach, speed_of_sound_mps):
    """-> (sweep_name, sweep values, cond(s) -> (rho, V, aero Mach or None, reported Mach))."""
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
        s = _sweep("machs", machs)
        if rho is None or a is None:
            raise ValueError("a Mach sweep needs altitude_m (or rho_kgm3 and speed_of_sound_mps)")
        return "mach", s, lambda m: (rho, m * a, m, m)
    if q_pa is not None:
        s = _sweep("q_pa", q_pa)
        if speed_mps is None or not float(speed_mps) > 0:
            raise ValueError("a dynamic-pressure sweep needs a positive speed_mps")
        V = float(speed_mps)
        return "q_pa", s, lambda q: (2 * q / V**2, V, mach, rep(V))
    s = _sweep("speeds_mps", speeds_mps)
    if rho is None:
        raise ValueError("a speed sweep needs rho_kgm3 or altitude_m")
    return "speed_mps", s, lambda V: (rho, V, mach, rep(V))


class _TableAt:
    """Single-Mach table cache with k clipped to the tabulated range (end values held)."""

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


def _aero_ratio(q, Qv, modal, v, p):
    den = max(np.linalg.norm(modal.K @ v), abs(p) ** 2 * np.linalg.norm(modal.M @ v),
              1e-12 * np.linalg.norm(modal.K) * np.linalg.norm(v), 1e-300)
    return q * np.linalg.norm(Qv) / den


def _new_result(method, name, s, n, names, b):
    z = np.full((n, s.size), np.nan)
    nan = np.full(s.size, np.nan)
    return FlutterResult(method, name, s, z.copy(), z.copy(), nan.copy(), nan.copy(),
                         np.full((n, s.size), np.nan + 0j), z.copy(), z.copy(), z.copy(), z.copy(),
                         np.zeros((n, s.size), dtype=bool), list(names), np.zeros(n, dtype=bool), b)


def _store(res, m, i, p, V, rho, mach_rep, b, omega_tol, ok):
    g, z = damping_from_root(p, V, b, omega_tol)
    res.eigenvalue[m, i] = p
    res.damping_g[m, i], res.zeta[m, i] = g, z
    res.frequency_hz[m, i] = max(p.imag, 0.0) / (2 * np.pi)
    res.k[m, i] = max(p.imag, 0.0) * b / V
    res.speed_mps[m, i], res.q_pa[m, i] = V, 0.5 * rho * V * V
    res.rho_kgm3[i], res.mach[i] = rho, mach_rep
    res.converged[m, i] = ok


def _refiner(res, solve, cond, b, omega_tol):
    """Brent refinement of a crossing on the sweep variable; solve(m, i, s) -> root p."""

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
# p-k
# --------------------------------------------------------------------------------------------------

def _pk_root(modal, Minv, Gs, Cg, tab, rho, V, mach, b, p0, v0, formulation, tol, max_iter, omega_tol,
             claimed=()):
    n = modal.n_modes
    q = 0.5 * rho * V * V
    w = max(p0.imag, 0.0)
    p_ref, v_ref = p0, v0
    w_floor = max(1e-3 * abs(p0), omega_tol)
    Z, eye = np.zeros((n, n)), np.eye(n)
    ok = False
    for _ in range(max_iter):
        k = w * b / V
        if formulation == "nastran":
            ke = max(k, tab.k_floor)
            Q = tab(k, mach)
            QI_k = Q.imag / k if k >= tab.k_floor else tab(ke, mach).imag / ke
            damp = modal.C + (Gs / w if w > omega_tol else Cg) - (q * b / V) * QI_k
            A = np.block([[Z, eye], [-Minv @ (modal.K - q * Q.real), -Minv @ damp]])
        else:
            Q = tab(k, mach)
            A = np.block([[Z, eye], [-Minv @ (modal.K + 1j * Gs - q * Q), -Minv @ modal.C]])
        vals, vecs = np.linalg.eig(A)
        sel = vals.imag > -omega_tol
        cand, cvec = vals[sel], vecs[:n, sel]
        if claimed:  # roots already taken by other modes at this flight condition (one-to-one)
            keep = np.ones(cand.size, dtype=bool)
            for pc, vc in claimed:
                near = np.abs(cand - pc) <= 1e-3 * max(abs(pc), w_floor)
                keep &= ~(near & (mac(vc, cvec)[0] > 0.95))
            if np.any(keep):
                cand, cvec = cand[keep], cvec[:, keep]
        j = match_roots([p_ref], v_ref[:, None], cand, cvec, scale=max(abs(p_ref), w_floor))[0]
        p, v = cand[j], cvec[:, j]
        w_new = max(p.imag, 0.0)
        p_ref, v_ref = p, v
        if abs(w_new - w) <= tol * max(w, w_floor):
            ok = True
            w = w_new
            break
        w = w_new
    return p, v, ok, q * Q @ v


def pk_method(modal: ModalModel, table: GAFTable, speeds_mps=None, *, rho_kgm3=None, mach=None,
              q_pa=None, speed_mps=None, machs=None, altitude_m=None, speed_of_sound_mps=None,
              formulation: str = "nastran", tol: float = 1e-7, max_iter: int = 60,
              refine: bool = True) -> FlutterResult:
    """p-k flutter solution directly on a GAF table (no RFA).

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
        Q(ik) per unit dynamic pressure; linear interpolation in k (end values held outside the
        tabulated range, counted in ``notes['k_clipped']``).
    speeds_mps : array, optional
        True airspeeds [m/s] (strictly increasing) at density ``rho_kgm3`` (or ISA at ``altitude_m``).
    rho_kgm3 : float, optional
    mach : float, optional
        Mach number of the aerodynamics (selects/interpolates the table's Mach axis).
    q_pa, speed_mps : optional
        Dynamic-pressure sweep [Pa] at fixed speed (density varies).
    machs : array, optional
        Mach sweep at ``altitude_m`` (speed and aerodynamics follow the Mach number).
    altitude_m, speed_of_sound_mps : float, optional
        For ISA density / Mach reporting.
    formulation : {"nastran", "complex"}
        See the module docstring.
    tol, max_iter : convergence of the frequency iteration (relative) and its cap.
    refine : bool
        Refine flutter/divergence crossings by Brent root finding on the sweep variable.

    Returns
    -------
    FlutterResult

    Raises
    ------
    TypeError, ValueError
        Wrong types, mode-count mismatch, bad sweep or density, unknown formulation.
    """
    if formulation not in ("nastran", "complex"):
        raise ValueError(f"formulation must be 'nastran' or 'complex', got {formulation!r}")
    om, Phi, names, omega_tol = _structure(modal)
    tab = _TableAt(table)
    if table.n_modes != modal.n_modes:
        raise ValueError(f"table has {table.n_modes} modes, the modal model {modal.n_modes}")
    name, s, cond = _conditions(speeds_mps, rho_kgm3, q_pa, speed_mps, machs, altitude_m, mach,
                                speed_of_sound_mps)
    n, b = modal.n_modes, table.b_ref
    Minv = np.linalg.inv(modal.M)
    Gs = modal.structural_damping_matrix()
    Cg = equivalent_viscous_damping(modal)
    res = _new_result(f"pk-{formulation}", name, s, n, names, b)
    hist_p = [list(1j * om)]
    vecs = [Phi[:, j].astype(complex) for j in range(n)]
    sols = {}
    ratio = np.zeros((n, s.size))
    for i, si in enumerate(s):
        rho, V, ma, mrep = cond(si)
        for m in range(n):
            p0 = hist_p[-1][m]
            if len(hist_p) >= 3:  # linear extrapolation along the sweep
                p0 = 2 * hist_p[-1][m] - hist_p[-2][m]
                p0 = complex(p0.real, max(p0.imag, 0.0))
            claimed = [sols[(j, i)] for j in range(m)]
            p, v, ok, Qv = _pk_root(modal, Minv, Gs, Cg, tab, rho, V, ma, b, p0, vecs[m], formulation, tol,
                                    max_iter, omega_tol, claimed)
            vecs[m] = v
            sols[(m, i)] = (p, v)
            ratio[m, i] = _aero_ratio(1.0, Qv, modal, v, p)
            _store(res, m, i, p, V, rho, mrep, b, omega_tol, ok)
        hist_p.append([res.eigenvalue[m, i] for m in range(n)])
    res.aero_free = np.all(ratio < _AERO_FREE_TOL, axis=1)
    res.notes.update({"formulation": formulation, "k_clipped": tab.clipped,
                      "not_converged": int(np.sum(~res.converged))})

    def solve(m, i, sv):
        rho, V, ma, _ = cond(sv)
        p0, v0 = sols[(m, i)]
        claimed = [sols[(j, i)] for j in range(m)] if cond(sv)[1] == cond(res.sweep[i])[1] else ()
        return _pk_root(modal, Minv, Gs, Cg, tab, rho, V, ma, b, p0, v0, formulation, tol, max_iter,
                        omega_tol, claimed)[0]

    find_crossings(res, refine=_refiner(res, solve, cond, b, omega_tol) if refine else None)
    return res


# --------------------------------------------------------------------------------------------------
# p-method (state space through the RFA)
# --------------------------------------------------------------------------------------------------

def p_method(modal: ModalModel, rfa: RFA, speeds_mps=None, *, rho_kgm3=None, mach=None, q_pa=None,
             speed_mps=None, machs=None, altitude_m=None, speed_of_sound_mps=None,
             refine: bool = True) -> FlutterResult:
    """p-method: eigenvalues of the RFA state-space model over a sweep (same sweeps as :func:`pk_method`).

    The tracked roots are the ``n`` aeroelastic modes (lag roots are left out by the tracking);
    structural damping g enters as its viscous equivalent (:mod:`lft_builders.flutter.aeroelastic`).

    Examples
    --------
    >>> import numpy as np
    >>> from lft_builders.structure.typical_section import TypicalSection
    >>> from lft_builders.aero.rfa import fit_roger
    >>> ts = TypicalSection.hodges_pierce()
    >>> rfa = fit_roger(ts.gaf_table(np.linspace(0, 2, 41), theodorsen="jones"), betas=[0.0455, 0.3])
    >>> res = p_method(ts.modal_model(), rfa, np.linspace(0.5, 3.0, 26), rho_kgm3=ts.rho_kgm3)
    >>> round(res.flutter.speed_mps, 2)
    2.17
    """
    om, Phi, names, omega_tol = _structure(modal)
    if not isinstance(rfa, RFA):
        raise TypeError(f"rfa must be an RFA, got {type(rfa).__name__}")
    name, s, cond = _conditions(speeds_mps, rho_kgm3, q_pa, speed_mps, machs, altitude_m, mach,
                                speed_of_sound_mps)
    n, b = modal.n_modes, rfa.b_ref
    Cg = equivalent_viscous_damping(modal)
    res = _new_result("p", name, s, n, names, b)

    def roots(sv):
        rho, V, ma, _ = cond(sv)
        ss = aeroelastic_state_space(modal, rfa, rho_kgm3=rho, speed_mps=V, mach=ma, C_g=Cg)
        vals, vecs = np.linalg.eig(ss.A)
        sel = vals.imag > -omega_tol
        return vals[sel], vecs[:n, sel]

    prev_p, prev_v = 1j * om, Phi.astype(complex)
    hist = []
    sols = {}
    ratio = np.zeros((n, s.size))
    for i, si in enumerate(s):
        rho, V, ma, mrep = cond(si)
        cand, cvec = roots(si)
        pred = prev_p if len(hist) < 2 else 2 * hist[-1] - hist[-2]
        idx = match_roots(pred, prev_v, cand, cvec)
        prev_p, prev_v = cand[idx], cvec[:, idx]
        hist.append(prev_p.copy())
        r = rfa.at_mach(ma) if rfa.coefficients.shape[0] > 1 else rfa
        q = 0.5 * rho * V * V
        for m in range(n):
            p, v = prev_p[m], prev_v[:, m]
            sols[(m, i)] = (p, v)
            Qv = r.evaluate(max(p.imag, 0.0) * b / V) @ v
            ratio[m, i] = _aero_ratio(q, Qv, modal, v, p)
            _store(res, m, i, p, V, rho, mrep, b, omega_tol, True)
    res.aero_free = np.all(ratio < _AERO_FREE_TOL, axis=1)
    res.notes.update({"n_lags": rfa.n_lags, "rfa_overall_error": rfa.overall_error})

    def solve(m, i, sv):
        cand, cvec = roots(sv)
        p0, v0 = sols[(m, i)]
        return cand[match_roots([p0], v0[:, None], cand, cvec)[0]]

    find_crossings(res, refine=_refiner(res, solve, cond, b, omega_tol) if refine else None)
    if name in ("speed_mps", "q_pa") and not res.divergence_points:
        _static_divergence(res, modal, rfa, cond, name)
    return res


def _static_divergence(res, modal, rfa, cond, name):
    """Divergence of the RFA model: K - q A0 singular (a real root through 0), exact in q."""
    rho0, V0, ma, _ = cond(res.sweep[0])
    r = rfa.at_mach(ma) if rfa.coefficients.shape[0] > 1 else rfa
    lam, vec = sla.eig(modal.K, r.coefficients[0, 0])
    qs = 0.5 * res.rho_kgm3 * res.speed_mps[0] ** 2
    ok = np.isfinite(lam) & (np.abs(lam.imag) <= 1e-9 * np.abs(lam)) & (lam.real > 1e-9 * max(qs[-1], 1.0))
    for qd, v in sorted(zip(lam[ok].real, vec[:, ok].T), key=lambda t: t[0]):
        if not qs[0] <= qd <= qs[-1]:
            continue
        sv = qd if name == "q_pa" else float(np.sqrt(2 * qd / rho0))
        rho, V, _, mrep = cond(sv)
        m = int(np.argmax(np.abs(v)))
        res.divergence_points.append(FlutterPoint("divergence", m, res.mode_names[m], float(V),
                                                  float(V * np.sqrt(rho / 1.225)), float(mrep), float(qd),
                                                  float(rho), 0.0, 0.0, float(sv), True, res.method))
        break


# --------------------------------------------------------------------------------------------------
# k-method (V-g)
# --------------------------------------------------------------------------------------------------

def k_method(modal: ModalModel, table: GAFTable, k_values=None, *, rho_kgm3: float, mach=None,
             speed_of_sound_mps=None, refine: bool = True) -> FlutterResult:
    """k-method (V-g): artificial structural damping g needed for harmonic motion at each k.

    Solves ``(K + i G) u = omega^2/(1 + i g) [M + (rho/2)(b/k)^2 Q(ik)] u`` for each k (descending,
    i.e. increasing speed); ``V = omega b / k``. ``G`` is the structural damping matrix plus the
    hysteretic equivalent of any viscous C at the natural frequencies. Rigid modes are left NaN.

    Parameters
    ----------
    k_values : array, optional
        Reduced frequencies (> 0). Default: 300 log-spaced values over the table's positive k range.
    rho_kgm3 : float
    mach : float, optional
        Mach number of the aerodynamics.

    Returns
    -------
    FlutterResult (``sweep_name = "k"``; speeds differ per mode)
    """
    om, Phi, names, omega_tol = _structure(modal)
    tab = _TableAt(table)
    rho = float(rho_kgm3)
    if not np.isfinite(rho) or rho <= 0:
        raise ValueError(f"air density must be > 0 kg/m^3, got {rho_kgm3!r}")
    n, b = modal.n_modes, table.b_ref
    if k_values is None:
        pos = table.k[table.k > 0]
        if pos.size < 2:
            raise ValueError("the table needs at least two positive k values for the k-method")
        k_values = np.geomspace(pos[0], pos[-1], 300)
    kv = np.sort(_sweep("k_values", k_values))[::-1]
    G = modal.structural_damping_matrix()
    if np.any(modal.C):
        MP = modal.M @ Phi
        G = G + (MP * (om * np.einsum("ij,ik,kj->j", Phi, modal.C, Phi))) @ MP.T
    Kc = modal.K + 1j * G
    el = np.flatnonzero(om > omega_tol)
    res = _new_result("k", "k", kv, n, names, b)

    def nus(k):
        Bk = modal.M + 0.5 * rho * (b / k) ** 2 * tab(k, mach)
        vals, vecs = sla.eig(Kc, Bk)
        ok = np.isfinite(vals)
        return vals[ok], vecs[:, ok]

    prev_nu, prev_v = om[el] ** 2 + 0j, Phi[:, el].astype(complex)
    sols = {}
    ratio = np.zeros((n, kv.size))
    for i, k in enumerate(kv):
        vals, vecs = nus(k)
        idx = match_roots(prev_nu, prev_v, vals, vecs)
        prev_nu, prev_v = vals[idx], vecs[:, idx]
        for jj, m in enumerate(el):
            nu, v = prev_nu[jj], prev_v[:, jj]
            sols[(m, i)] = (nu, v)
            inv = 1.0 / nu
            w = 1.0 / np.sqrt(inv.real) if inv.real > 0 else np.nan
            g = inv.imag / inv.real if inv.real > 0 else np.nan
            V = w * b / k
            res.eigenvalue[m, i] = 1j * w
            res.damping_g[m, i], res.zeta[m, i] = g, -g / 2
            res.frequency_hz[m, i], res.k[m, i] = w / (2 * np.pi), k
            res.speed_mps[m, i], res.q_pa[m, i] = V, 0.5 * rho * V * V
            res.converged[m, i] = np.isfinite(w)
            Qv = tab(k, mach) @ v
            ratio[m, i] = (0.5 * rho * (b / k) ** 2 * np.linalg.norm(Qv)
                           / max(np.linalg.norm(modal.M @ v), 1e-300))
    res.rho_kgm3[:] = rho
    res.mach[:] = np.nan if mach is None else float(mach)
    res.aero_free = np.all(ratio < _AERO_FREE_TOL, axis=1)
    res.aero_free[np.setdiff1d(np.arange(n), el)] = False
    res.notes.update({"rigid_modes_skipped": [int(j) for j in np.setdiff1d(np.arange(n), el)],
                      "k_clipped": tab.clipped})

    def refine_fn(m, i, t):
        def g_of(k):
            vals, vecs = nus(k)
            nu0, v0 = sols[(m, i)]
            j = match_roots([nu0], v0[:, None], vals, vecs)[0]
            inv = 1.0 / vals[j]
            return inv.imag / inv.real, 1.0 / np.sqrt(inv.real)

        try:
            kk = brentq(lambda x: g_of(x)[0], kv[i + 1], kv[i], xtol=1e-12, maxiter=100)
        except (ValueError, RuntimeError):
            return None
        w = g_of(kk)[1]
        V = w * b / kk
        return {"sweep": float(kk), "speed_mps": float(V), "rho_kgm3": rho, "frequency_hz": w / (2 * np.pi),
                "k": float(kk), "mach": res.mach[0] if speed_of_sound_mps is None else V / speed_of_sound_mps}

    find_crossings(res, refine=refine_fn if refine else None)
    return res


# --------------------------------------------------------------------------------------------------
# match point
# --------------------------------------------------------------------------------------------------

def match_point(modal: ModalModel, table: GAFTable, speeds_mps, *, altitude_m: float, mach0=None,
                tol: float = 1e-4, max_iter: int = 20, **kw) -> FlutterResult:
    """Matched flutter point at a fixed altitude: p-k with the aerodynamic Mach iterated to V_f / a.

    Each iteration runs :func:`pk_method` over ``speeds_mps`` at ISA density with the table at the
    current Mach, then sets Mach = V_f / a(altitude). Mach numbers outside the table are clipped
    (noted). The returned result is the last iteration; ``notes['match_iterations']`` lists the
    (Mach, V_f) history and ``notes['matched']`` whether |dMach| < tol was reached.
    """
    from lft_builders import atmosphere

    a = float(atmosphere.speed_of_sound_mps(altitude_m))
    lo, hi = (float(table.mach[0]), float(table.mach[-1])) if table.has_mach else (np.nan, np.nan)
    ma = mach0 if mach0 is not None else (lo if table.has_mach else None)
    hist, res, matched = [], None, False
    for _ in range(max_iter):
        res = pk_method(modal, table, speeds_mps, altitude_m=altitude_m, mach=ma, **kw)
        if res.flutter is None:
            break
        vf = res.flutter.speed_mps
        hist.append((None if ma is None else float(ma), float(vf)))
        if not table.has_mach or table.mach.size == 1:
            matched = True
            break
        new = float(np.clip(vf / a, lo, hi))
        if abs(new - ma) < tol:
            matched = True
            break
        ma = new
    res.notes.update({"match_iterations": str(hist), "matched": matched, "altitude_m": float(altitude_m),
                      "clipped_to_table": bool(table.has_mach and hist and
                                               not lo <= hist[-1][1] / a <= hi)})
    return res
