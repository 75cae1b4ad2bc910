"""First-order piston theory on a slender body of revolution: motion GAFs and the gust column.

Piston theory (M.J. Lighthill, "Oscillating airfoils at high Mach number", J. Aeronaut. Sci.
20(6), 1953; H. Ashley & G. Zartarian, "Piston theory -- a new aerodynamic tool for the
aeroelastician", J. Aeronaut. Sci. 23(12), 1956) takes the local surface pressure as that of a
one-dimensional piston, ``p - p_inf = rho a v_n`` to first order, with the normal velocity of the
surface relative to the air ``v_n``. For a body of revolution of local radius ``R(x)`` whose axis
moves laterally as ``z(x, t)`` through a transverse gust ``w_g``, ``v_n = (dz/dt + U dz/dx - w_g)
cos(theta)``; integrated round the section the lateral force per unit length is

    f(x) = -pi R(x) rho a (dz/dt + U dz/dx - w_g)  =  -(2 q / M) pi R (dz/dt / U + dz/dx - w_g / U)

(``q = rho U^2 / 2``, ``M = U / a``). With ``z = sum_j phi_j(x) eta_j`` and ``k = omega b_ref / U``::

    Q_ij(ik) = -(2 / M) int pi R phi_i (phi_j' + (ik / b_ref) phi_j) dx          (exactly A0 + ik A1)
    Q_g,i(ik) = (2 / M) int pi R phi_i exp(-ik (x - x_ref) / b_ref) dx      (per unit w_g / U)

with the gust penetration lag (``penetration=True``) or the gust uniform over the body
(``penetration=False``, the assumption of Mastroddi et al., "Linearized aeroelastic gust response
analysis of a launch vehicle", J. Spacecraft and Rockets). Valid for ``M^2 >> 1`` or
``(k M)^2 >> 1``; first-order piston theory over-predicts the normal force of a cylindrical body
(slender-body theory gives lift only where the cross-section changes) and has no base or viscous
cross-flow terms: an engineering model for surrogate studies, not a replacement for CFD data.

Examples
--------
>>> x = np.linspace(0.0, 10.0, 201)
>>> phi, dphi = np.ones((1, x.size)), np.zeros((1, x.size))        # rigid plunge
>>> t = piston_body_gaf(x, np.full(x.size, 0.5), phi, dphi, [0.0, 1.0], mach=2.0, b_ref_m=1.0)
>>> np.round(t.Q[0, 1, 0, 0], 4)      # -(2/M) pi R L ik = -15.708 i per unit k
np.complex128(-0-15.708j)
"""

from __future__ import annotations

import numpy as np

from lft_builders.aero.gust import GustColumn
from lft_builders.aero.table import GAFTable

__all__ = ["piston_body_gaf", "piston_body_gust"]


def _check(x_m, radius_m, phi, mach, b_ref_m):
    x = np.asarray(x_m, float).ravel()
    r = np.asarray(radius_m, float).ravel()
    phi = np.atleast_2d(np.asarray(phi, float))
    if x.size < 2 or np.any(np.diff(x) <= 0):
        raise ValueError("x_m must hold >= 2 strictly increasing stations [m]")
    if r.shape != x.shape or np.any(r < 0) or not np.all(np.isfinite(r)):
        raise ValueError(f"radius_m must be {x.size} finite values >= 0 [m]")
    if phi.shape[1] != x.size:
        raise ValueError(f"mode shapes must be (n_modes, {x.size}), got {phi.shape}")
    if not (np.isfinite(mach) and mach > 1):
        raise ValueError(f"piston theory needs a supersonic Mach number, got {mach!r}")
    if not (np.isfinite(b_ref_m) and b_ref_m > 0):
        raise ValueError(f"b_ref_m must be > 0 m, got {b_ref_m!r}")
    return x, r, phi


def piston_body_gaf(x_m, radius_m, phi, dphi, k, *, mach: float, b_ref_m: float,
                    names=None) -> GAFTable:
    """Motion GAF table ``Q(ik) = A0 + ik A1`` of a body of revolution (first-order piston theory).

    Parameters
    ----------
    x_m : (n_x,) array
        Axial stations [m] (x aft, the flow comes from small x).
    radius_m : (n_x,) array
        Local body radius [m].
    phi, dphi : (n_modes, n_x) arrays
        Lateral mode displacement [m per unit modal coordinate] and its slope ``d phi / dx``.
    k : array
        Reduced frequencies ``omega b_ref / U`` (>= 0, increasing).
    mach : float
        Free-stream Mach number (> 1).
    b_ref_m : float
        Reference length of ``k`` [m].
    names : list of str, optional

    Returns
    -------
    GAFTable
        Source ``"piston theory (body)"``; ``meta`` holds ``A0`` and ``A1``.
    """
    x, r, phi = _check(x_m, radius_m, phi, mach, b_ref_m)
    dphi = np.atleast_2d(np.asarray(dphi, float))
    if dphi.shape != phi.shape:
        raise ValueError(f"dphi {dphi.shape} must match phi {phi.shape}")
    kk = np.atleast_1d(np.asarray(k, float))
    w = np.pi * r * (2.0 / mach)
    a0 = -np.trapezoid(w * phi[:, None, :] * dphi[None, :, :], x, axis=2)
    a1 = -np.trapezoid(w * phi[:, None, :] * phi[None, :, :], x, axis=2) / b_ref_m
    Q = a0[None] + 1j * kk[:, None, None] * a1[None]
    return GAFTable(kk, Q, float(b_ref_m), float(mach), names=names, source="piston theory (body)",
                    meta={"A0": a0, "A1": a1})


def piston_body_gust(x_m, radius_m, phi, k, *, mach: float, b_ref_m: float, x_ref_m: float = 0.0,
                     penetration: bool = False, names=None) -> GustColumn:
    """Gust column of a body of revolution (first-order piston theory), per unit ``w_g / U``.

    Parameters
    ----------
    x_m, radius_m, phi : arrays
        As :func:`piston_body_gaf`.
    k : array
        Reduced frequencies ``omega b_ref / U``.
    mach : float
    b_ref_m : float
    x_ref_m : float
        Station where the gust history is given [m] (the nose, say).
    penetration : bool
        Streamwise phase lag ``exp(-ik (x - x_ref)/b_ref)`` along the body (True) or the gust
        uniform over the body (False).
    names : list of str, optional

    Returns
    -------
    GustColumn
    """
    x, r, phi = _check(x_m, radius_m, phi, mach, b_ref_m)
    kk = np.atleast_1d(np.asarray(k, float))
    w = np.pi * r * (2.0 / mach)
    if penetration:
        lag = np.exp(-1j * kk[:, None] * (x[None] - x_ref_m) / b_ref_m)
    else:
        lag = np.ones((kk.size, x.size))
    Qg = np.trapezoid(w[None, None] * phi[None] * lag[:, None, :], x, axis=2)
    src = "piston theory (body, " + ("gust penetration)" if penetration else "uniform gust)")
    return GustColumn(kk, Qg, float(b_ref_m), float(x_ref_m), names, src,
                      {"penetration": bool(penetration)})
