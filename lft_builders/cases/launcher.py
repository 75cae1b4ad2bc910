"""Open launch-vehicle surrogate: a free-free stick model with a spring-mounted payload.

This is **not** the vehicle of Mastroddi et al., "Linearized aeroelastic gust response analysis of
a launch vehicle" (J. Spacecraft and Rockets), whose structural and CFD data are not public. It is an
open stand-in with the features that study needs: a slender free-free beam (Euler-Bernoulli
Hermite elements, x from the nose aft) with a soft interstage in the middle third and a payload and an
upper-stage mass on lateral springs near the nose, tuned so that the first four elastic modes have frequency ratios close to the
published ones (1.00, 3.58, 4.93, 5.17: two bending modes, a bending-payload and a payload mode),
flying at the published condition (Mach 2.15, U = 628.62 m/s, rho = 0.284 kg/m^3) with first-order
piston-theory aerodynamics (:mod:`lft_builders.aero.piston`) and a transverse gust. The rigid
modes are left out (attitude held by the control system, as in that study); only one lateral plane
is modelled (the orthogonal bending pairs of an axisymmetric body are decoupled).

Examples
--------
>>> lv = Launcher()
>>> np.round(lv.frequency_ratios(), 2).tolist()
[1.0, 3.58, 4.93, 5.17]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

__all__ = ["Launcher", "REFERENCE_CONDITION", "PUBLISHED_RATIOS"]

#: flight condition of the published study
REFERENCE_CONDITION = {"mach": 2.15, "speed_mps": 628.62, "rho_kgm3": 0.284, "gust_peak_mps": 4.5,
                       "damping_zeta": 0.01}
#: published dimensionless natural frequencies (Table 1 of the study)
PUBLISHED_RATIOS = (1.00, 3.58, 4.93, 5.17)


def _beam_matrices(x, ei, m):
    """Consistent Hermite beam matrices, DOFs (w, theta) per node, free-free."""
    n = x.size
    K = np.zeros((2 * n, 2 * n))
    M = np.zeros((2 * n, 2 * n))
    for e in range(n - 1):
        h = x[e + 1] - x[e]
        ke = ei[e] / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                                       [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
        me = m[e] * h / 420 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                        [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
        s = slice(2 * e, 2 * e + 4)
        K[s, s] += ke
        M[s, s] += me
    return K, M


@dataclass
class Launcher:
    """Free-free launcher stick model (one lateral plane) with a spring-mounted payload.

    Parameters
    ----------
    length_m : float
        Body length [m].
    diameter_m : float
        Body diameter [m] (also the reference length of ``k = omega D / U``).
    nose_length_m : float
        Conical nose length [m] (radius grows linearly from 0).
    mass_kg : float
        Structural mass of the body (without payload) [kg].
    middle_mass_fraction : float
        Share of the body mass in the middle third (the rest is spread evenly over the ends).
    middle_stiffness_factor : float
        Bending stiffness of the middle third relative to the ends (interstage flexibility).
    payload_mass_kg : float
        Payload mass [kg], on a lateral spring at ``payload_station_m``.
    payload_frequency_ratio : float
        Uncoupled payload frequency / first free-free bending frequency.
    payload_station_m : float
        Attachment station [m from the nose].
    upper_mass_kg, upper_frequency_ratio, upper_station_m : float
        A second sprung mass (upper-stage engine and equipment on their lateral mounts), same
        meaning as the payload's.
    first_bending_hz : float
        First elastic frequency [Hz] (the bending stiffness EI is scaled to it).
    n_elements : int
        Beam elements.
    damping_zeta : float
        Modal viscous damping ratio of every elastic mode.
    n_modes : int
        Elastic modes kept.
    """

    length_m: float = 30.0
    diameter_m: float = 2.0
    nose_length_m: float = 4.0
    mass_kg: float = 40000.0
    middle_mass_fraction: float = 0.33
    middle_stiffness_factor: float = 0.14698982
    payload_mass_kg: float = 800.0
    payload_frequency_ratio: float = 4.67987418
    payload_station_m: float = 3.0
    upper_mass_kg: float = 1200.0
    upper_frequency_ratio: float = 4.89822622
    upper_station_m: float = 7.5
    first_bending_hz: float = 3.0
    n_elements: int = 40
    damping_zeta: float = 0.01
    n_modes: int = 4
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        for n in ("length_m", "diameter_m", "mass_kg", "payload_mass_kg", "payload_frequency_ratio",
                  "upper_mass_kg", "upper_frequency_ratio", "first_bending_hz",
                  "middle_stiffness_factor"):
            v = float(getattr(self, n))
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"Launcher.{n} must be > 0, got {getattr(self, n)!r}")
        if not 0 < self.middle_mass_fraction < 1:
            raise ValueError(f"middle_mass_fraction must be in (0, 1), got {self.middle_mass_fraction}")
        if not 0 <= self.payload_station_m <= self.length_m:
            raise ValueError(f"payload_station_m must lie on the body [0, {self.length_m}] m")
        if int(self.n_elements) < 8 or not 1 <= int(self.n_modes) <= 8:
            raise ValueError("need n_elements >= 8 and 1 <= n_modes <= 8")

    # ------------------------------------------------------------------ structure
    @property
    def nodes_m(self) -> np.ndarray:
        return np.linspace(0.0, self.length_m, int(self.n_elements) + 1)

    def radius_m(self, x):
        """Body radius [m] at stations x (conical nose, then cylinder)."""
        x = np.asarray(x, float)
        r = 0.5 * self.diameter_m
        return np.where(x < self.nose_length_m, r * x / self.nose_length_m, r)

    def _modes(self):
        if "modes" in self._cache:
            return self._cache["modes"]
        x = self.nodes_m
        ne = x.size - 1
        xm = 0.5 * (x[1:] + x[:-1])
        third = self.length_m / 3
        m_mid = self.mass_kg * self.middle_mass_fraction / third
        m_end = self.mass_kg * (1 - self.middle_mass_fraction) / (2 * third)
        m = np.where(np.abs(xm - 1.5 * third) < 0.5 * third, m_mid, m_end)
        mid = np.abs(xm - 1.5 * third) < 0.5 * third
        K, M = _beam_matrices(x, np.where(mid, self.middle_stiffness_factor, 1.0), m)
        nd = 2 * x.size
        sprung = [(self.payload_mass_kg, self.payload_frequency_ratio, self.payload_station_m),
                  (self.upper_mass_kg, self.upper_frequency_ratio, self.upper_station_m)]
        ns = len(sprung)
        Kf, Mf = np.zeros((nd + ns, nd + ns)), np.zeros((nd + ns, nd + ns))
        Kf[:nd, :nd], Mf[:nd, :nd] = K, M
        # bare-beam first frequency for EI = 1 sets the spring stiffnesses; EI is scaled afterwards
        w0 = sla.eigh(K, M, eigvals_only=True)
        w1 = np.sqrt(np.sort(w0)[2])
        for j, (mass, ratio, station) in enumerate(sprung):
            ip = int(np.argmin(np.abs(x - station)))
            Mf[nd + j, nd + j] = mass
            idx = [2 * ip, nd + j]
            Kf[np.ix_(idx, idx)] += mass * (ratio * w1) ** 2 * np.array([[1.0, -1.0], [-1.0, 1.0]])
        lam, vec = sla.eigh(Kf, Mf)
        order = np.argsort(lam)[2:2 + int(self.n_modes)]  # drop the two rigid modes
        lam, vec = lam[order], vec[:, order]
        scale = (2 * np.pi * self.first_bending_hz) ** 2 / lam[0]  # EI scale
        vec = vec / np.sqrt(np.einsum("ij,ik,kj->j", vec, Mf, vec))
        sgn = np.sign(vec[0])  # nose displacement positive
        vec = vec * np.where(sgn == 0, 1.0, sgn)
        self._cache["modes"] = (lam * scale, vec, scale, nd, m)
        return self._cache["modes"]

    def frequency_ratios(self) -> np.ndarray:
        """Elastic natural frequencies divided by the first one."""
        lam = self._modes()[0]
        return np.sqrt(lam / lam[0])

    def natural_frequencies_hz(self) -> np.ndarray:
        return np.sqrt(self._modes()[0]) / (2 * np.pi)

    @property
    def bending_stiffness_nm2(self) -> float:
        """EI of the end thirds [N m^2] (the middle third has ``middle_stiffness_factor`` times it)."""
        return float(self._modes()[2])

    def modal_model(self):
        """ModalModel of the elastic modes (mass-normalised, viscous ``damping_zeta``)."""
        from lft_builders.modal import ModalModel

        lam = self._modes()[0]
        n = lam.size
        return ModalModel(np.eye(n), np.diag(lam), damping_zeta=self.damping_zeta,
                          names=[f"elastic {i + 1}" for i in range(n)],
                          mode_shapes={"kind": "launcher stick", "x_m": self.nodes_m.tolist()})

    def mode_shapes(self, x):
        """Lateral displacement and slope of the elastic modes at stations x (cubic Hermite).

        Returns
        -------
        phi, dphi : (n_modes, n_x) arrays [m and rad per unit modal coordinate]
        """
        from scipy.interpolate import CubicHermiteSpline

        vec = self._modes()[1]
        xs = self.nodes_m
        x = np.asarray(x, float)
        phi, dphi = [], []
        for v in vec.T:
            sp = CubicHermiteSpline(xs, v[0:2 * xs.size:2], v[1:2 * xs.size:2])
            phi.append(sp(x))
            dphi.append(sp(x, 1))
        return np.array(phi), np.array(dphi)

    def payload_shape(self) -> np.ndarray:
        """Payload lateral displacement per unit modal coordinate, (n_modes,)."""
        lam, vec, _, nd, _ = self._modes()
        return vec[nd].copy()

    def bending_moment_shape(self, x_m: float) -> np.ndarray:
        """Bending moment ``EI phi''`` at station ``x_m`` per unit modal coordinate [N m]."""
        from scipy.interpolate import CubicHermiteSpline

        vec = self._modes()[1]
        xs = self.nodes_m
        out = []
        for v in vec.T:
            sp = CubicHermiteSpline(xs, v[0:2 * xs.size:2], v[1:2 * xs.size:2])
            ei = self.bending_stiffness_nm2 * (self.middle_stiffness_factor if
                                               abs(x_m - self.length_m / 2) < self.length_m / 6 else 1.0)
            out.append(float(sp(x_m, 2)) * ei)
        return np.array(out)

    # ------------------------------------------------------------------ aerodynamics
    def aero_tables(self, k, *, mach: float = REFERENCE_CONDITION["mach"],
                    penetration: bool = False, n_x: int = 601):
        """Piston-theory motion table and gust column (``b_ref`` = diameter, gust given at the nose).

        Returns
        -------
        (GAFTable, GustColumn)
        """
        from lft_builders.aero.piston import piston_body_gaf, piston_body_gust

        x = np.linspace(0.0, self.length_m, int(n_x))
        phi, dphi = self.mode_shapes(x)
        r = self.radius_m(x)
        names = self.modal_model().names
        t = piston_body_gaf(x, r, phi, dphi, k, mach=mach, b_ref_m=self.diameter_m, names=names)
        g = piston_body_gust(x, r, phi, k, mach=mach, b_ref_m=self.diameter_m, x_ref_m=0.0,
                             penetration=penetration, names=names)
        return t, g

    def outputs(self, bending_station_m: float | None = None):
        """Output rows: nose and payload lateral acceleration, mid-body bending moment.

        Returns
        -------
        list of (name, kind, row)
            ``kind`` is ``"acceleration"`` [m/s^2] or ``"displacement"`` (row gives the load [N m]).
        """
        xb = 0.5 * self.length_m if bending_station_m is None else float(bending_station_m)
        nose = self.mode_shapes([0.0])[0][:, 0]
        return [("nose acceleration [m/s^2]", "acceleration", nose),
                ("payload acceleration [m/s^2]", "acceleration", self.payload_shape()),
                (f"bending moment at x = {xb:g} m [N m]", "displacement", self.bending_moment_shape(xb))]

    def gust_model(self, *, damping_zeta: float | None = None, q_pa: float | None = None,
                   speed_mps: float = REFERENCE_CONDITION["speed_mps"],
                   rho_kgm3: float = REFERENCE_CONDITION["rho_kgm3"],
                   mach: float = REFERENCE_CONDITION["mach"], penetration: bool = False,
                   band_hz: float | None = None, k_max: float = 4.0, outputs=None):
        """Gust state space (gust velocity [m/s] -> :meth:`outputs`) at a flight condition.

        Parameters
        ----------
        damping_zeta : float, optional
            Modal damping ratio (default ``self.damping_zeta``).
        q_pa : float, optional
            Dynamic pressure [Pa]; overrides ``rho_kgm3`` (``rho = 2 q / V^2``) at the same speed.
        speed_mps, rho_kgm3, mach : float
            Flight condition (default the published one).
        penetration : bool
            Gust penetration lag along the body (default: uniform gust, as the published study).
        band_hz : float, optional
            Low-pass every output at this frequency (:func:`lft_builders.gust.model.band_limited`).
        k_max : float
            Largest tabulated ``k = omega D / U``.
        outputs : sequence of int, optional
            Keep only these outputs of :meth:`outputs` (before band-limiting).

        Returns
        -------
        GustStateSpace
        """
        from lft_builders.gust.model import band_limited, gust_state_space
        from lft_builders.modal import ModalModel

        if penetration:
            raise ValueError("penetration=True needs a gust RFA with lags; use the tables "
                             "(lft_builders.gust.model.gust_frequency_response) for that case")
        rho = rho_kgm3 if q_pa is None else 2.0 * float(q_pa) / speed_mps**2
        key = ("tables", float(mach), bool(penetration), float(k_max))
        if key not in self._cache:
            self._cache[key] = self.aero_tables(np.linspace(0.0, k_max, 9), mach=mach,
                                                penetration=penetration)
        table, gust = self._cache[key]
        mm = self.modal_model()
        if damping_zeta is not None:
            mm = ModalModel(mm.M, mm.K, damping_zeta=float(damping_zeta), names=mm.names,
                            mode_shapes=mm.mode_shapes)
        gss = gust_state_space(mm, table, gust, rho_kgm3=rho, speed_mps=speed_mps,
                               outputs=self.outputs())
        if outputs is not None:
            gss = gss.select(outputs)
        return gss if band_hz is None else band_limited(gss, band_hz)

    def to_dict(self) -> dict:
        return {"length_m": self.length_m, "diameter_m": self.diameter_m,
                "mass_kg": self.mass_kg, "payload_mass_kg": self.payload_mass_kg,
                "frequencies_hz": self.natural_frequencies_hz().tolist(),
                "frequency_ratios": self.frequency_ratios().tolist(),
                "published_ratios": list(PUBLISHED_RATIOS),
                "bending_stiffness_nm2": self.bending_stiffness_nm2,
                "note": "open surrogate, not the published vehicle"}
