"""Two-degree-of-freedom typical section (plunge h, pitch alpha) from its non-dimensional parameters.

Coordinates (textbook convention, Theodorsen / Bisplinghoff / Hodges & Pierce): plunge ``h`` [m]
positive DOWN, pitch ``alpha`` [rad] positive NOSE UP about the elastic axis. Everything is per unit
span. Parameters:

* ``a``: elastic axis, semi-chords aft of mid-chord;
* ``e``: centre of gravity, semi-chords aft of mid-chord (or ``x_theta = e - a`` directly);
* ``mass_ratio`` ``mu = m / (pi rho b^2)``;
* ``r2``: squared radius of gyration about the elastic axis, ``I_alpha = m b^2 r2``;
* ``sigma = omega_h / omega_theta`` (uncoupled plunge / pitch frequencies).

Mass and stiffness per unit span::

    M = [[m, m b x_theta], [m b x_theta, m b^2 r2]],   K = diag(m omega_h^2, m b^2 r2 omega_theta^2)

Examples
--------
>>> ts = TypicalSection.hodges_pierce()
>>> ts.modal_model().M.round(4).tolist()
[[62.8319, 6.2832], [6.2832, 15.0796]]
>>> round(ts.divergence_speed_mps() / (ts.b_m * ts.omega_theta_rad), 6)   # sqrt(mu r2 / (1 + 2a))
2.828427
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lft_builders.modal import ModalModel

__all__ = ["TypicalSection"]


def _pos(name, v):
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number, got {v!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be finite and > 0, got {v!r}")
    return v


@dataclass(kw_only=True)
class TypicalSection:
    """Typical section (2-DOF airfoil on springs), per unit span.

    Parameters
    ----------
    a : float
        Elastic-axis position [semi-chords aft of mid-chord], -1 < a < 1.
    e : float, optional
        Centre-of-gravity position [semi-chords aft of mid-chord]. Give ``e`` or ``x_theta``.
    x_theta : float, optional
        Static unbalance ``x_theta = e - a`` [semi-chords, CG aft of EA positive].
    mass_ratio : float
        ``mu = m / (pi rho b^2)`` [-].
    r2 : float
        Squared radius of gyration about the elastic axis [semi-chords^2]; must exceed ``x_theta^2``.
    sigma : float
        ``omega_h / omega_theta`` [-].
    b_m : float
        Semi-chord [m] (default 1).
    omega_theta_rad : float
        Uncoupled pitch frequency [rad/s] (default 1).
    rho_kgm3 : float
        Air density used to turn the mass ratio into a mass [kg/m^3] (default 1). Flutter solvers
        should use the same density for the result to have the intended mass ratio.
    damping_g : float or (2,) array, optional
        Structural damping g passed to the ModalModel.

    Raises
    ------
    ValueError
        Non-positive mass ratio, r2, sigma, b, omega or rho; |a| >= 1; both or neither of e and
        x_theta; r2 <= x_theta^2 (mass matrix not positive definite).
    """

    a: float
    mass_ratio: float
    r2: float
    sigma: float
    e: float | None = None
    x_theta: float | None = None
    b_m: float = 1.0
    omega_theta_rad: float = 1.0
    rho_kgm3: float = 1.0
    damping_g: float | None = None

    def __post_init__(self):
        self.a = float(self.a)
        if not np.isfinite(self.a) or abs(self.a) >= 1:
            raise ValueError(
                f"a (elastic axis, semi-chords aft of mid-chord) must be in (-1, 1), got {self.a}"
            )
        if (self.e is None) == (self.x_theta is None):
            raise ValueError("give exactly one of e (CG position) and x_theta (= e - a)")
        if self.e is not None:
            self.e = float(self.e)
            self.x_theta = self.e - self.a
        else:
            self.x_theta = float(self.x_theta)
            self.e = self.a + self.x_theta
        if not np.isfinite(self.x_theta):
            raise ValueError("e / x_theta must be finite")
        self.mass_ratio = _pos("mass_ratio", self.mass_ratio)
        self.r2 = _pos("r2", self.r2)
        self.sigma = _pos("sigma", self.sigma)
        self.b_m = _pos("b_m", self.b_m)
        self.omega_theta_rad = _pos("omega_theta_rad", self.omega_theta_rad)
        self.rho_kgm3 = _pos("rho_kgm3", self.rho_kgm3)
        if self.r2 <= self.x_theta**2:
            raise ValueError(
                f"r2 = {self.r2} must exceed x_theta^2 = {self.x_theta**2} (else the mass matrix is "
                "not positive definite: the pitch inertia about the EA is at least m (b x_theta)^2)"
            )

    @classmethod
    def hodges_pierce(cls, **kw) -> TypicalSection:
        """Hodges & Pierce's case (a=-1/5, e=-1/10, mu=20, r2=6/25, sigma=2/5); keywords override."""
        p = dict(a=-0.2, e=-0.1, mass_ratio=20.0, r2=6 / 25, sigma=0.4)
        p.update(kw)
        if "x_theta" in kw:
            p.pop("e")
        return cls(**p)

    # ------------------------------------------------------------------ derived quantities
    @property
    def mass_per_span_kgpm(self) -> float:
        """m = mu pi rho b^2 [kg/m]."""
        return float(self.mass_ratio * np.pi * self.rho_kgm3 * self.b_m**2)

    @property
    def omega_h_rad(self) -> float:
        """Uncoupled plunge frequency sigma * omega_theta [rad/s]."""
        return self.sigma * self.omega_theta_rad

    @property
    def pitch_inertia_kgm(self) -> float:
        """I_alpha = m b^2 r2 about the elastic axis [kg m^2/m]."""
        return self.mass_per_span_kgpm * self.b_m**2 * self.r2

    @property
    def static_unbalance_kg(self) -> float:
        """S_alpha = m b x_theta [kg m/m]."""
        return self.mass_per_span_kgpm * self.b_m * self.x_theta

    def mass_matrix(self) -> np.ndarray:
        m, b = self.mass_per_span_kgpm, self.b_m
        return np.array([[m, m * b * self.x_theta], [m * b * self.x_theta, m * b * b * self.r2]])

    def stiffness_matrix(self) -> np.ndarray:
        return np.diag([self.mass_per_span_kgpm * self.omega_h_rad**2,
                        self.pitch_inertia_kgm * self.omega_theta_rad**2])

    def modal_model(self) -> ModalModel:
        """ModalModel with coordinates ``[h (m, down), alpha (rad, nose up)]``, per unit span.

        Examples
        --------
        >>> mm = TypicalSection.hodges_pierce().modal_model()
        >>> mm.names
        ['plunge h', 'pitch alpha']
        """
        return ModalModel(
            self.mass_matrix(), self.stiffness_matrix(), damping_g=self.damping_g,
            names=["plunge h", "pitch alpha"],
            mode_shapes={"kind": "typical section", "coordinates": ["h_m (down)", "alpha_rad (nose up)"],
                         "a": self.a, "b_m": self.b_m},
        )

    def gaf_table(self, k, *, theodorsen: str = "exact", mach: float | None = None):
        """Theodorsen GAF table for this section (b_ref = b), ``force = q Q(ik) [h, alpha]``.

        Parameters
        ----------
        k : array
            Reduced frequencies ``omega b / V`` (>= 0, strictly increasing).
        theodorsen : {"exact", "jones", "hp"}
            Which Theodorsen function (see :mod:`lft_builders.aero.theodorsen`).
        mach : float, optional
            Prandtl-Glauert correction of the circulatory part.

        Examples
        --------
        >>> t = TypicalSection.hodges_pierce().gaf_table([0.0, 0.5, 1.0], theodorsen="jones")
        >>> t.Q.shape, t.b_ref
        ((1, 3, 2, 2), 1.0)
        """
        from lft_builders.aero.table import GAFTable
        from lft_builders.aero.theodorsen import section_gaf

        kk = np.atleast_1d(np.asarray(k, dtype=float))
        Q = section_gaf(kk, self.a, self.b_m, theodorsen=theodorsen, mach=mach)
        return GAFTable(kk, Q, self.b_m, mach, names=["plunge h", "pitch alpha"],
                        source=f"theodorsen typical section ({theodorsen})",
                        meta={"theodorsen": theodorsen})

    def nondimensional_speed(self, speed_mps):
        """U / (b omega_theta) [-]."""
        return np.asarray(speed_mps, dtype=float) / (self.b_m * self.omega_theta_rad)

    def divergence_speed_mps(self) -> float:
        """Static divergence speed ``b omega_theta sqrt(mu r2 / (1 + 2a))`` [m/s] (inf if a <= -1/2)."""
        if self.a <= -0.5:
            return float("inf")
        return float(self.b_m * self.omega_theta_rad * np.sqrt(self.mass_ratio * self.r2 / (1 + 2 * self.a)))

    def to_dict(self) -> dict:
        return {
            "a": self.a, "e": self.e, "x_theta": self.x_theta, "mass_ratio": self.mass_ratio,
            "r2": self.r2, "sigma": self.sigma, "b_m": self.b_m, "omega_theta_rad": self.omega_theta_rad,
            "rho_kgm3": self.rho_kgm3, "mass_per_span_kgpm": self.mass_per_span_kgpm,
            "divergence_speed_mps": self.divergence_speed_mps(),
        }
