"""State-space aeroelastic model (Eq. (7) of "Flutter Analysis for the F-16A/B in
Heavy Store Configuration") from a modal model and a Roger RFA.

Modal equations with the aerodynamic force ``q Q(pbar) eta``, ``pbar = s b / V`` and Roger's
``Q(pbar) = A0 + pbar A1 + pbar^2 A2 + sum_i pbar/(pbar + beta_i) A_(2+i)``::

    (M - q (b/V)^2 A2) eta'' + (C + C_g - q (b/V) A1) eta' + (K - q A0) eta - q sum_i A_(2+i) x_i = 0
    x_i' = eta' - (V/b) beta_i x_i                                   (lag states, n per lag root)

States ``[eta, eta', x_1, ..., x_L]`` (size ``n (2 + L)``); ``x' = A x``. The three aerodynamic
terms are the apparent mass ``(rho b^2/2) A2``, the aerodynamic damping ``(rho V b/2) A1`` and the
aerodynamic stiffness ``q A0``.

Structural damping g (hysteretic, force ``i g K eta`` in the frequency domain) has no exact
time-domain form; here it enters as the equivalent viscous damping at each natural frequency::

    C_g = M Phi diag(phi_j^T G_s phi_j / omega_j) Phi^T M     (mass-normalised modes Phi)

i.e. ``C_g,jj = g_j K_jj / omega_j = g_j omega_j M_jj`` for a diagonal modal model (zeta = g/2);
rigid modes (omega = 0) get none. This matches the hysteretic damping exactly at the natural
frequencies and is the usual time-domain choice.

Examples
--------
>>> import numpy as np
>>> from lft_builders.modal import ModalModel
>>> from lft_builders.aero.table import GAFTable
>>> from lft_builders.aero.rfa import fit_roger
>>> k = np.linspace(0, 1, 11)
>>> rfa = fit_roger(GAFTable(k, np.zeros((11, 1, 1)), b_ref=1.0), betas=[0.2])
>>> ss = aeroelastic_state_space(ModalModel([[1.0]], [[4.0]]), rfa, rho_kgm3=1.2, speed_mps=50.0)
>>> sorted(np.round(ss.eigenvalues().imag, 6).tolist())   # the structure alone (+-2j) and a lag root
[-2.0, 0.0, 2.0]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from lft_builders.modal import ModalModel
from lft_builders.aero.rfa import RFA

__all__ = ["AeroelasticStateSpace", "aeroelastic_state_space", "equivalent_viscous_damping",
           "flight_condition"]


def equivalent_viscous_damping(modal: ModalModel) -> np.ndarray:
    """Viscous equivalent of the structural damping g at the natural frequencies (see module doc).

    Parameters
    ----------
    modal : ModalModel
        Modal model with mass ``M``, stiffness ``K`` and structural damping g per mode.

    Returns
    -------
    ndarray (n_modes, n_modes)
        ``C_g``, in the units of ``modal.C``; zeros when the model has no structural damping.
    """
    Gs = modal.structural_damping_matrix()
    n = modal.n_modes
    if not np.any(Gs):
        return np.zeros((n, n))
    w2, Phi = sla.eigh(modal.K, modal.M)
    om = np.sqrt(np.clip(w2, 0.0, None))
    gjj = np.einsum("ij,ik,kj->j", Phi, Gs, Phi)
    c = np.where(om > 1e-9 * max(om.max(), 1.0), gjj / np.where(om > 0, om, 1.0), 0.0)
    MP = modal.M @ Phi
    return (MP * c) @ MP.T


def flight_condition(*, rho_kgm3=None, speed_mps=None, mach=None, altitude_m=None,
                     speed_of_sound_mps=None):
    """Resolve ``(rho [kg/m^3], V [m/s], mach or None)`` from density + speed or Mach + altitude.

    Mach and altitude use :mod:`lft_builders.atmosphere` (ISA). A Mach number given with a density
    and speed is only passed on (for Mach-dependent aerodynamics).

    Parameters
    ----------
    rho_kgm3 : float, optional
        Air density [kg/m^3]; default: ISA density at ``altitude_m``.
    speed_mps : float, optional
        True airspeed [m/s]; default: ``mach`` times the speed of sound at ``altitude_m``.
    mach : float, optional
        Mach number; computed from ``speed_mps`` when only an altitude is given.
    altitude_m : float, optional
        Geometric altitude [m] for the ISA density and speed of sound.
    speed_of_sound_mps : float, optional
        Speed of sound [m/s] overriding the ISA value at ``altitude_m``.

    Returns
    -------
    tuple (float, float, float or None)
        ``(rho_kgm3, speed_mps, mach)``.

    Raises
    ------
    ValueError
        Too few inputs, or a non-positive density or speed.
    """
    if altitude_m is not None:
        from lft_builders import atmosphere

        if rho_kgm3 is None:
            rho_kgm3 = float(atmosphere.density_kgm3(altitude_m))
        a = float(atmosphere.speed_of_sound_mps(altitude_m)) if speed_of_sound_mps is None else \
            float(speed_of_sound_mps)
        if speed_mps is None:
            if mach is None:
                raise ValueError("with altitude_m give mach= or speed_mps=")
            speed_mps = float(mach) * a
        elif mach is None:
            mach = float(speed_mps) / a
    if rho_kgm3 is None or speed_mps is None:
        raise ValueError("give rho_kgm3 and speed_mps, or mach and altitude_m")
    rho, V = float(rho_kgm3), float(speed_mps)
    if not np.isfinite(rho) or rho <= 0:
        raise ValueError(f"air density must be > 0 kg/m^3, got {rho_kgm3!r}")
    if not np.isfinite(V) or V <= 0:
        raise ValueError(f"speed must be > 0 m/s, got {speed_mps!r}")
    return rho, V, (None if mach is None else float(mach))


@dataclass
class AeroelasticStateSpace:
    """Aeroelastic state matrix and its pieces at one flight condition.

    Attributes
    ----------
    A : ndarray (n (2 + L), n (2 + L))
        State matrix, states ``[eta, eta', lag states per root]``.
    M_bar, C_bar, K_bar : ndarray (n, n)
        ``M - (rho b^2/2) A2``, ``C + C_g - (rho V b/2) A1``, ``K - q A0``.
    lag_force : list of ndarray (n, n)
        ``q A_(2+i)`` (force per lag state vector).
    lag_poles : ndarray (L,)
        Lag-state poles ``-(V/b) beta_i`` [1/s].
    q_pa, rho_kgm3, speed_mps, mach, b_ref : float
        Dynamic pressure [Pa], air density [kg/m^3], true airspeed [m/s], Mach number (None when
        not given) and the RFA reference semichord [m].
    state_names : list of str
        Label of each state: ``eta[j]``, ``eta_dot[j]``, ``lag<i>[j]``.
    """

    A: np.ndarray
    M_bar: np.ndarray
    C_bar: np.ndarray
    K_bar: np.ndarray
    lag_force: list
    lag_poles: np.ndarray
    q_pa: float
    rho_kgm3: float
    speed_mps: float
    mach: float | None
    b_ref: float
    state_names: list[str] = field(default_factory=list)

    @property
    def n_modes(self) -> int:
        return self.M_bar.shape[0]

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A`` [1/s]."""
        return np.linalg.eigvals(self.A)

    def to_dict(self) -> dict:
        return {"n_modes": self.n_modes, "n_states": self.n_states, "q_pa": self.q_pa,
                "rho_kgm3": self.rho_kgm3, "speed_mps": self.speed_mps, "mach": self.mach,
                "b_ref_m": self.b_ref, "lag_poles": self.lag_poles.tolist(),
                "state_names": list(self.state_names), "A": self.A.tolist()}


def _check_pair(modal, rfa):
    if not isinstance(modal, ModalModel):
        raise TypeError(f"modal must be a ModalModel, got {type(modal).__name__}")
    if not isinstance(rfa, RFA):
        raise TypeError(f"rfa must be an RFA (lft_builders.aero.rfa.fit_roger), got {type(rfa).__name__}")
    if rfa.n_modes != modal.n_modes:
        raise ValueError(f"RFA has {rfa.n_modes} modes, the modal model {modal.n_modes}")


def aeroelastic_state_space(modal: ModalModel, rfa: RFA, *, rho_kgm3=None, speed_mps=None, mach=None,
                            altitude_m=None, C_g=None) -> AeroelasticStateSpace:
    """State-space aeroelastic model at one flight condition (Eq. (7) of the F-16A/B heavy-store paper).

    Parameters
    ----------
    modal : ModalModel
        Structural modal model (mass, damping, stiffness; structural damping g).
    rfa : RFA
        Roger (1977) rational-function fit of the generalised aerodynamic forces (a multi-Mach fit
        is interpolated at ``mach``).
    rho_kgm3, speed_mps : float
        Air density [kg/m^3] and true airspeed [m/s]; or give ``mach`` and ``altitude_m`` (ISA).
    mach : float, optional
        Mach number (selects the RFA coefficients; with ``altitude_m`` also sets the speed).
    altitude_m : float, optional
        Altitude [m] for the ISA density and speed of sound (with ``mach``).
    C_g : ndarray, optional
        Precomputed :func:`equivalent_viscous_damping` (for sweeps).

    Returns
    -------
    AeroelasticStateSpace

    Raises
    ------
    TypeError, ValueError
        Wrong object types, mode-count mismatch, non-positive density or speed, Mach outside
        the RFA range, singular aeroelastic mass matrix.
    """
    _check_pair(modal, rfa)
    rho, V, mach = flight_condition(rho_kgm3=rho_kgm3, speed_mps=speed_mps, mach=mach, altitude_m=altitude_m)
    r = rfa.at_mach(mach) if rfa.coefficients.shape[0] > 1 else rfa
    c = r.coefficients[0]
    n, L, b = modal.n_modes, r.n_lags, r.b_ref
    q = 0.5 * rho * V * V
    if C_g is None:
        C_g = equivalent_viscous_damping(modal)
    Mb = modal.M - 0.5 * rho * b * b * c[2]
    Cb = modal.C + C_g - 0.5 * rho * V * b * c[1]
    Kb = modal.K - q * c[0]
    try:
        lu = sla.lu_factor(Mb, check_finite=False)
        if np.min(np.abs(np.diag(lu[0]))) <= 1e-13 * np.abs(Mb).max():
            raise np.linalg.LinAlgError
    except (np.linalg.LinAlgError, ValueError):
        raise ValueError(f"aeroelastic mass matrix M - (rho b^2/2) A2 is singular at rho = {rho} kg/m^3") \
            from None
    N = n * (2 + L)
    A = np.zeros((N, N))
    A[:n, n:2 * n] = np.eye(n)
    rhs = np.hstack([-Kb, -Cb] + [q * c[3 + i] for i in range(L)])
    A[n:2 * n] = sla.lu_solve(lu, rhs, check_finite=False)
    poles = -(V / b) * r.betas
    for i in range(L):
        s = slice((2 + i) * n, (3 + i) * n)
        A[s, n:2 * n] = np.eye(n)
        A[s, s] = poles[i] * np.eye(n)
    names = [f"eta[{j}]" for j in range(n)] + [f"eta_dot[{j}]" for j in range(n)] + \
        [f"lag{i + 1}[{j}]" for i in range(L) for j in range(n)]
    return AeroelasticStateSpace(A, Mb, Cb, Kb, [q * c[3 + i] for i in range(L)], poles, q, rho, V, mach, b,
                                 names)
