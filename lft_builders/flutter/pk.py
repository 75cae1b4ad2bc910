"""Flutter solvers on the GAF table (no RFA): p-k and the k-method (V-g).

:func:`p_method` and :func:`match_point` are in :mod:`lft_builders.flutter.solvers`.

Equation of motion in modal coordinates::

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

Rigid-body modes (free aircraft, 0 Hz) are tracked with an eigenvalue scale of half the lowest
elastic frequency (so that, e.g., pitch follows the short-period root), the neutral roots at p = 0
(heave displacement, flight-path angle) count as one subspace when roots are claimed, and a rigid
branch's crossings near p = 0 (``|p| b / V < 1e-2``) are dropped as round-off, not divergence.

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
from lft_builders.flutter.aeroelastic import equivalent_viscous_damping
from lft_builders.flutter.common import (
    AERO_FREE_TOL,
    NEUTRAL_TOL,
    TableAtMach,
    aero_force_ratio,
    check_sweep,
    crossing_refiner,
    drop_neutral_rigid,
    flight_conditions,
    modal_structure,
    new_result,
    rigid_match_scale,
    store_root,
)
from lft_builders.flutter.result import FlutterResult, find_crossings
from lft_builders.flutter.tracking import mac, match_roots
from lft_builders.modal import ModalModel

__all__ = ["pk_method", "k_method"]


# --------------------------------------------------------------------------------------------------
# p-k
# --------------------------------------------------------------------------------------------------

def _pk_root(modal, Minv, Gs, Cg, tab, rho, V, mach, b, p0, v0, formulation, tol, max_iter, omega_tol,
             claimed=(), match_floor=0.0):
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
                tol_near = 1e-3 * max(abs(pc), w_floor)
                if match_floor > 0 and abs(pc) * b / V < NEUTRAL_TOL:  # rigid: one neutral subspace
                    tol_near = max(tol_near, NEUTRAL_TOL * V / b)
                near = np.abs(cand - pc) <= tol_near
                keep &= ~(near & (mac(vc, cvec)[0] > 0.95))
            if np.any(keep):
                cand, cvec = cand[keep], cvec[:, keep]
        j = match_roots([p_ref], v_ref[:, None], cand, cvec, scale=max(abs(p_ref), w_floor, match_floor))[0]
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
              refine: bool = True, path=None) -> FlutterResult:
    """p-k flutter solution directly on a GAF table (no RFA).

    Parameters
    ----------
    modal : ModalModel
        The structural model (modal mass, damping and stiffness matrices).
    table : GAFTable
        Q(ik) per unit dynamic pressure; linear interpolation in k (end values held outside the
        tabulated range, counted in ``notes['k_clipped']``; a flutter point whose k lies outside
        is flagged ``k_outside_table`` and listed in :meth:`FlutterResult.warnings`).
    speeds_mps : array, optional
        True airspeeds [m/s] (strictly increasing) at density ``rho_kgm3`` (or ISA at ``altitude_m``).
    rho_kgm3 : float, optional
        Air density [kg/m^3] of a speed sweep.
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
    tol : float
        Relative convergence tolerance of the frequency iteration (finite, ``>= 0``).
    max_iter : int
        Cap on the frequency iterations per root (``>= 1``); a root that has not converged is
        kept with ``converged = False``.
    refine : bool
        Refine flutter/divergence crossings by Brent root finding on the sweep variable.
    path : callable, optional
        Matched flight path: ``path(s) -> (rho_kgm3, speed_mps, mach)`` for each sweep value
        ``s`` in ``speeds_mps`` (e.g. equivalent airspeed along a constant-Mach or
        constant-altitude line); the sweep is then named ``"path"``.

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
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating)) \
            or not np.isfinite(tol) or tol < 0:
        raise ValueError(f"pk_method: tol must be a finite number >= 0, got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)) or max_iter < 1:
        raise ValueError(f"pk_method: max_iter must be an integer >= 1, got {max_iter!r}")
    om, Phi, names, omega_tol = modal_structure(modal)
    tab = TableAtMach(table)
    if table.n_modes != modal.n_modes:
        raise ValueError(f"table has {table.n_modes} modes, the modal model {modal.n_modes}")
    name, s, cond = flight_conditions(speeds_mps, rho_kgm3, q_pa, speed_mps, machs, altitude_m, mach,
                                      speed_of_sound_mps, path)
    n, b = modal.n_modes, table.b_ref
    Minv = np.linalg.inv(modal.M)
    Gs = modal.structural_damping_matrix()
    Cg = equivalent_viscous_damping(modal)
    res = new_result(f"pk-{formulation}", name, s, n, names, b)
    rigid = om <= omega_tol
    floor = np.where(rigid, rigid_match_scale(om, rigid), 0.0)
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
                                    max_iter, omega_tol, claimed, floor[m])
            vecs[m] = v
            sols[(m, i)] = (p, v)
            ratio[m, i] = aero_force_ratio(1.0, Qv, modal, v, p)
            store_root(res, m, i, p, V, rho, mrep, b, omega_tol, ok, v)
        hist_p.append([res.eigenvalue[m, i] for m in range(n)])
    res.aero_free = np.all(ratio < AERO_FREE_TOL, axis=1)
    res.notes.update({"formulation": formulation, "k_clipped": tab.clipped,
                      "not_converged": int(np.sum(~res.converged))})
    res.structure_omega_rad_s, res.structure_shapes = om, Phi
    res.k_table_range = (float(table.k[0]), float(table.k[-1]))

    def solve(m, i, sv):
        rho, V, ma, _ = cond(sv)
        p0, v0 = sols[(m, i)]
        claimed = [sols[(j, i)] for j in range(m)] if cond(sv)[1] == cond(res.sweep[i])[1] else ()
        return _pk_root(modal, Minv, Gs, Cg, tab, rho, V, ma, b, p0, v0, formulation, tol, max_iter,
                        omega_tol, claimed, floor[m])[0]

    find_crossings(res, refine=crossing_refiner(res, solve, cond, b, omega_tol) if refine else None)
    drop_neutral_rigid(res, rigid)
    return res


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
    modal : ModalModel
        The structural model (modal mass, damping and stiffness matrices).
    table : GAFTable
        Q(ik) per unit dynamic pressure (end values held outside the tabulated k range).
    k_values : array, optional
        Reduced frequencies (> 0). Default: 300 log-spaced values over the table's positive k range.
    rho_kgm3 : float
        Air density [kg/m^3].
    mach : float, optional
        Mach number of the aerodynamics.
    speed_of_sound_mps : float, optional
        Speed of sound [m/s]: the Mach number reported at the refined flutter points is
        ``V / speed_of_sound_mps`` (otherwise ``mach``).
    refine : bool
        Refine the g = 0 crossings by root finding in k.

    Returns
    -------
    FlutterResult (``sweep_name = "k"``; speeds differ per mode)
    """
    om, Phi, names, omega_tol = modal_structure(modal)
    tab = TableAtMach(table)
    rho = float(rho_kgm3)
    if not np.isfinite(rho) or rho <= 0:
        raise ValueError(f"air density must be > 0 kg/m^3, got {rho_kgm3!r}")
    n, b = modal.n_modes, table.b_ref
    if k_values is None:
        pos = table.k[table.k > 0]
        if pos.size < 2:
            raise ValueError("the table needs at least two positive k values for the k-method")
        k_values = np.geomspace(pos[0], pos[-1], 300)
    kv = np.sort(check_sweep("k_values", k_values))[::-1]
    G = modal.structural_damping_matrix()
    if np.any(modal.C):
        MP = modal.M @ Phi
        G = G + (MP * (om * np.einsum("ij,ik,kj->j", Phi, modal.C, Phi))) @ MP.T
    Kc = modal.K + 1j * G
    el = np.flatnonzero(om > omega_tol)
    res = new_result("k", "k", kv, n, names, b)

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
            res.eigenvector[m, i] = v
            Qv = tab(k, mach) @ v
            ratio[m, i] = (0.5 * rho * (b / k) ** 2 * np.linalg.norm(Qv)
                           / max(np.linalg.norm(modal.M @ v), 1e-300))
    res.rho_kgm3[:] = rho
    res.mach[:] = np.nan if mach is None else float(mach)
    res.aero_free = np.all(ratio < AERO_FREE_TOL, axis=1)
    res.aero_free[np.setdiff1d(np.arange(n), el)] = False
    res.notes.update({"rigid_modes_skipped": [int(j) for j in np.setdiff1d(np.arange(n), el)],
                      "k_clipped": tab.clipped})
    res.structure_omega_rad_s, res.structure_shapes = om, Phi
    res.k_table_range = (float(table.k[0]), float(table.k[-1]))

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
