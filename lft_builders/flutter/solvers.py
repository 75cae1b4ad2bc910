"""Classical flutter solvers: p-method (RFA state space) and the matched-point p-k (Mach iterated).

* :func:`p_method`: eigenvalues of the state-space model (:mod:`lft_builders.flutter.aeroelastic`) built
  from a Roger RFA, over a speed, dynamic-pressure or Mach sweep (the sweeps of
  :func:`lft_builders.flutter.pk.pk_method`); static divergence from ``K - q A0`` exactly in q.
* :func:`match_point`: p-k at a fixed altitude with the Mach number iterated to match the speed.

Modes are tracked by MAC and eigenvalue proximity; flutter points are the zero crossings of the
damping g, refined by root finding (see :mod:`lft_builders.flutter.pk` for the equation of motion).

Examples
--------
>>> import numpy as np
>>> from lft_builders.structure.typical_section import TypicalSection
>>> from lft_builders.aero.rfa import fit_roger
>>> ts = TypicalSection.hodges_pierce()
>>> table = ts.gaf_table(np.linspace(0.0, 2.0, 201), theodorsen="hp")
>>> rfa = fit_roger(table, n_lags=2)
>>> res = p_method(ts.modal_model(), rfa, np.linspace(0.5, 3.0, 26), rho_kgm3=ts.rho_kgm3)
>>> 2.0 < res.flutter.speed_mps < 2.4
True
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from lft_builders.aero.rfa import RFA
from lft_builders.aero.table import GAFTable
from lft_builders.flutter.aeroelastic import aeroelastic_state_space, equivalent_viscous_damping
from lft_builders.flutter.common import (
    AERO_FREE_TOL,
    aero_force_ratio,
    crossing_refiner,
    drop_neutral_rigid,
    flight_conditions,
    modal_structure,
    new_result,
    store_root,
)
from lft_builders.flutter.pk import pk_method
from lft_builders.flutter.result import FlutterPoint, FlutterResult, find_crossings
from lft_builders.flutter.tracking import match_roots
from lft_builders.modal import ModalModel

__all__ = ["p_method", "match_point"]


# --------------------------------------------------------------------------------------------------
# p-method (state space through the RFA)
# --------------------------------------------------------------------------------------------------

def p_method(modal: ModalModel, rfa: RFA, speeds_mps=None, *, rho_kgm3=None, mach=None, q_pa=None,
             speed_mps=None, machs=None, altitude_m=None, speed_of_sound_mps=None,
             refine: bool = True, path=None) -> FlutterResult:
    """p-method: eigenvalues of the RFA state-space model over a sweep (same sweeps as :func:`pk_method`,
    including a matched ``path``).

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
    om, Phi, names, omega_tol = modal_structure(modal)
    if not isinstance(rfa, RFA):
        raise TypeError(f"rfa must be an RFA, got {type(rfa).__name__}")
    name, s, cond = flight_conditions(speeds_mps, rho_kgm3, q_pa, speed_mps, machs, altitude_m, mach,
                                      speed_of_sound_mps, path)
    n, b = modal.n_modes, rfa.b_ref
    Cg = equivalent_viscous_damping(modal)
    res = new_result("p", name, s, n, names, b)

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
            ratio[m, i] = aero_force_ratio(q, Qv, modal, v, p)
            store_root(res, m, i, p, V, rho, mrep, b, omega_tol, True, v)
    res.aero_free = np.all(ratio < AERO_FREE_TOL, axis=1)
    res.notes.update({"n_lags": rfa.n_lags, "rfa_overall_error": rfa.overall_error})
    res.structure_omega_rad_s, res.structure_shapes = om, Phi
    res.k_table_range = (float(np.min(rfa.k)), float(np.max(rfa.k)))

    def solve(m, i, sv):
        cand, cvec = roots(sv)
        p0, v0 = sols[(m, i)]
        return cand[match_roots([p0], v0[:, None], cand, cvec)[0]]

    find_crossings(res, refine=crossing_refiner(res, solve, cond, b, omega_tol) if refine else None)
    drop_neutral_rigid(res, om <= omega_tol)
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
