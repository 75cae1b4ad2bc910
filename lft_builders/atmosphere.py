"""International Standard Atmosphere (U.S. Standard Atmosphere 1976), unit constants, flight conditions.

The model covers geometric altitudes from -5 km to 86 km (geopotential -5 km to 84.852 km: the
seven 1976 layers with their lapse rates). Altitudes are GEOMETRIC by default; pass
``geopotential=True`` to give geopotential altitude ``H = r0 z / (r0 + z)``, ``r0 = 6356.766 km``.

Speeds: TAS (true), EAS (equivalent, ``EAS = TAS sqrt(rho / rho0)``), CAS (calibrated: the
sea-level speed giving the same pitot impact pressure, compressible and subsonic:
``qc = p [(1 + 0.2 M^2)^3.5 - 1] = p0 [(1 + 0.2 (CAS / a0)^2)^3.5 - 1]``; supersonic pitot
(Rayleigh) conditions are rejected; the conversions are in :mod:`lft_builders.airspeed`). Knots are
international knots, 1 kt = 1852/3600 m/s. :func:`isa` broadcasts over numpy arrays;
:class:`FlightCondition` is one altitude and airspeed.

Examples
--------
>>> s = isa(11000.0)
>>> round(s.temperature_k, 2), round(s.pressure_pa, 0), round(s.density_kgm3, 5)
(216.77, 22700.0, 0.3648)
>>> round(FlightCondition.from_mach(10000.0, 0.8).speed_mps, 2)
239.63
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "AtmosphereState",
    "FlightCondition",
    "isa",
    "density_kgm3",
    "speed_of_sound_mps",
    "KNOT_MPS",
    "FOOT_M",
    "RHO0_KGM3",
    "P0_PA",
    "T0_K",
    "A0_MPS",
    "geopotential_altitude_m",
    "pressure_altitude_m",
]

# 1976 constants
G0 = 9.80665  # m/s^2
R_AIR = 287.05287  # J/(kg K)  (R* / M0 = 8.31432 / 0.0289644)
GAMMA = 1.4
R0_EARTH_M = 6356766.0
T0_K = 288.15
P0_PA = 101325.0
RHO0_KGM3 = P0_PA / (R_AIR * T0_K)  # 1.225 kg/m^3
A0_MPS = float(np.sqrt(GAMMA * R_AIR * T0_K))  # 340.294 m/s
KNOT_MPS = 1852.0 / 3600.0
FOOT_M = 0.3048

# layer bases (geopotential m) and lapse rates (K/m)
_H_BASE = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0])
_LAPSE = np.array([-0.0065, 0.0, 0.001, 0.0028, 0.0, -0.0028, -0.002])
_H_MIN = -5000.0


def _layer_bases():
    T = [T0_K]
    P = [P0_PA]
    for i in range(len(_LAPSE)):
        dh = _H_BASE[i + 1] - _H_BASE[i]
        Ti, Pi, L = T[-1], P[-1], _LAPSE[i]
        if L == 0.0:
            P.append(Pi * np.exp(-G0 * dh / (R_AIR * Ti)))
        else:
            P.append(Pi * (1 + L * dh / Ti) ** (-G0 / (R_AIR * L)))
        T.append(Ti + L * dh)
    return np.array(T), np.array(P)


_T_BASE, _P_BASE = _layer_bases()


def geopotential_altitude_m(altitude_m):
    """Geopotential altitude ``H = r0 z / (r0 + z)`` [m] of a geometric altitude z [m].

    Parameters
    ----------
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    """
    z = np.asarray(altitude_m, dtype=float)
    return R0_EARTH_M * z / (R0_EARTH_M + z)


def _check_altitude(altitude_m, geopotential):
    try:
        z = np.asarray(altitude_m, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"altitude_m must be a real number or array, got {altitude_m!r}") from None
    if not np.all(np.isfinite(z)):
        raise ValueError("altitude_m contains NaN or inf")
    H = z if geopotential else geopotential_altitude_m(z)
    if np.any(H < _H_MIN - 1e-6) or np.any(H > _H_BASE[-1] + 0.1):
        kind = "geopotential" if geopotential else "geometric"
        lim = (_H_MIN, _H_BASE[-1]) if geopotential else (-5004.0, 86000.0)
        raise ValueError(
            f"{kind} altitude {np.min(z) if np.any(H < _H_MIN) else np.max(z):.1f} m is outside the "
            f"ISA 1976 model range [{lim[0]:.0f}, {lim[1]:.0f}] m"
        )
    return H


@dataclass
class AtmosphereState:
    """ISA state at one altitude (or arrays of them). All fields SI.

    Parameters
    ----------
    altitude_m : float or ndarray
        Geometric altitude [m].
    geopotential_altitude_m : float or ndarray
        Geopotential altitude [m].
    temperature_k : float or ndarray
        Temperature [K].
    pressure_pa : float or ndarray
        Static pressure [Pa].
    density_kgm3 : float or ndarray
        Density [kg/m^3].
    speed_of_sound_mps : float or ndarray
        Speed of sound [m/s].
    """

    altitude_m: float | np.ndarray
    geopotential_altitude_m: float | np.ndarray
    temperature_k: float | np.ndarray
    pressure_pa: float | np.ndarray
    density_kgm3: float | np.ndarray
    speed_of_sound_mps: float | np.ndarray

    @property
    def density_ratio(self):
        """sigma = rho / rho0."""
        return self.density_kgm3 / RHO0_KGM3

    @property
    def pressure_ratio(self):
        """delta = p / p0."""
        return self.pressure_pa / P0_PA

    def to_dict(self) -> dict:
        def f(v):
            v = np.asarray(v)
            return float(v) if v.ndim == 0 else v.tolist()

        return {k: f(getattr(self, k)) for k in ("altitude_m", "geopotential_altitude_m", "temperature_k",
                                                  "pressure_pa", "density_kgm3", "speed_of_sound_mps")}


def isa(altitude_m, *, geopotential: bool = False) -> AtmosphereState:
    """ISA 1976 temperature, pressure, density and speed of sound.

    Parameters
    ----------
    altitude_m : float or array
        Geometric altitude [m] (or geopotential with ``geopotential=True``), -5 km ... 86 km.
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.

    Returns
    -------
    AtmosphereState

    Raises
    ------
    ValueError
        Altitude outside the model, NaN.

    Examples
    --------
    >>> s = isa(0.0)
    >>> s.temperature_k, s.pressure_pa, round(s.density_kgm3, 4), round(s.speed_of_sound_mps, 3)
    (288.15, 101325.0, 1.225, 340.294)
    """
    H = _check_altitude(altitude_m, geopotential)
    scalar = H.ndim == 0
    H1 = np.atleast_1d(H)
    i = np.clip(np.searchsorted(_H_BASE, H1, side="right") - 1, 0, len(_LAPSE) - 1)
    L = _LAPSE[i]
    Tb, Pb, dh = _T_BASE[i], _P_BASE[i], H1 - _H_BASE[i]
    T = Tb + L * dh
    with np.errstate(divide="ignore", invalid="ignore"):
        p_grad = Pb * (T / Tb) ** (-G0 / (R_AIR * np.where(L == 0, 1.0, L)))
    p_iso = Pb * np.exp(-G0 * dh / (R_AIR * Tb))
    P = np.where(L == 0, p_iso, p_grad)
    rho = P / (R_AIR * T)
    a = np.sqrt(GAMMA * R_AIR * T)
    z = np.asarray(altitude_m, dtype=float)
    if scalar:
        return AtmosphereState(float(z), float(H1[0]), float(T[0]), float(P[0]), float(rho[0]), float(a[0]))
    return AtmosphereState(z, H1, T, P, rho, a)


@dataclass(frozen=True)
class FlightCondition:
    """One flight condition: ISA altitude, airspeed and the quantities derived from them (SI).

    Build it with :meth:`from_mach`, :meth:`from_speed` (true airspeed) or :meth:`from_eas`; the
    density and speed of sound are the ISA 1976 values (:func:`isa`) unless given directly to
    :meth:`from_density`.

    Parameters
    ----------
    altitude_m : float or None
        Geometric altitude [m] (None when the density was given directly).
    density_kgm3 : float
        Air density [kg/m^3].
    speed_of_sound_mps : float or None
        Speed of sound [m/s] (None when unknown).
    speed_mps : float
        True airspeed [m/s].

    Examples
    --------
    >>> fc = FlightCondition.from_mach(0.0, 0.5)
    >>> round(fc.speed_mps, 3), round(fc.q_pa, 1)
    (170.147, 17731.9)
    >>> FlightCondition.from_eas(0.0, 100.0).speed_mps == 100.0
    True
    """

    altitude_m: float | None
    density_kgm3: float
    speed_of_sound_mps: float | None
    speed_mps: float

    @classmethod
    def from_speed(cls, altitude_m, speed_mps):
        """Condition at ISA altitude ``altitude_m`` [m] and true airspeed ``speed_mps`` [m/s].

        Parameters
        ----------
        altitude_m : float
            Geometric altitude [m].
        speed_mps : float
            True airspeed [m/s], >= 0.
        """
        s = isa(float(altitude_m))
        return cls(float(altitude_m), s.density_kgm3, s.speed_of_sound_mps, _scalar("speed_mps", speed_mps))

    @classmethod
    def from_mach(cls, altitude_m, mach):
        """Condition at ISA altitude ``altitude_m`` [m] and Mach number ``mach``.

        Parameters
        ----------
        altitude_m : float
            Geometric altitude [m].
        mach : float
            Mach number, >= 0.
        """
        s = isa(float(altitude_m))
        return cls(float(altitude_m), s.density_kgm3, s.speed_of_sound_mps,
                   _scalar("mach", mach) * s.speed_of_sound_mps)

    @classmethod
    def from_eas(cls, altitude_m, eas_mps):
        """Condition at ISA altitude ``altitude_m`` [m] and equivalent airspeed ``eas_mps`` [m/s].

        Parameters
        ----------
        altitude_m : float
            Geometric altitude [m].
        eas_mps : float
            Equivalent airspeed [m/s], >= 0.
        """
        s = isa(float(altitude_m))
        v = _scalar("eas_mps", eas_mps) * float(np.sqrt(RHO0_KGM3 / s.density_kgm3))
        return cls(float(altitude_m), s.density_kgm3, s.speed_of_sound_mps, v)

    @classmethod
    def from_density(cls, density_kgm3, speed_mps, speed_of_sound_mps=None):
        """Condition from a density [kg/m^3] and true airspeed [m/s] directly (no altitude).

        Parameters
        ----------
        density_kgm3 : float
            Air density [kg/m^3], > 0.
        speed_mps : float
            True airspeed [m/s], >= 0.
        speed_of_sound_mps : float, optional
            Speed of sound [m/s]; gives :attr:`mach` when set.
        """
        rho = _scalar("density_kgm3", density_kgm3)
        if rho <= 0:
            raise ValueError(f"density_kgm3 must be > 0, got {density_kgm3!r}")
        a = None if speed_of_sound_mps is None else float(speed_of_sound_mps)
        return cls(None, rho, a, _scalar("speed_mps", speed_mps))

    @property
    def rho_kgm3(self) -> float:
        """Air density [kg/m^3] (alias of :attr:`density_kgm3`)."""
        return self.density_kgm3

    @property
    def mach(self) -> float | None:
        """Mach number (None without a speed of sound)."""
        return None if not self.speed_of_sound_mps else self.speed_mps / self.speed_of_sound_mps

    @property
    def q_pa(self) -> float:
        """Dynamic pressure ``rho V^2 / 2`` [Pa]."""
        return 0.5 * self.density_kgm3 * self.speed_mps**2

    @property
    def eas_mps(self) -> float:
        """Equivalent airspeed ``V sqrt(rho / rho0)`` [m/s]."""
        return self.speed_mps * float(np.sqrt(self.density_kgm3 / RHO0_KGM3))

    @property
    def keas(self) -> float:
        """Equivalent airspeed [knots]."""
        return self.eas_mps / KNOT_MPS

    def to_dict(self) -> dict:
        """JSON-safe dict of the condition and its derived quantities."""
        return {"altitude_m": self.altitude_m, "density_kgm3": self.density_kgm3,
                "speed_of_sound_mps": self.speed_of_sound_mps, "speed_mps": self.speed_mps,
                "mach": self.mach, "q_pa": self.q_pa, "eas_mps": self.eas_mps, "keas": self.keas}


def _scalar(name, v):
    """A finite real number >= 0 (errors name the argument)."""
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number, got {v!r}") from None
    if not np.isfinite(x) or x < 0:
        raise ValueError(f"{name} must be finite and >= 0, got {v!r}")
    return x


def density_kgm3(altitude_m, *, geopotential: bool = False):
    """ISA density [kg/m^3].

    Parameters
    ----------
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return isa(altitude_m, geopotential=geopotential).density_kgm3


def speed_of_sound_mps(altitude_m, *, geopotential: bool = False):
    """ISA speed of sound [m/s].

    Parameters
    ----------
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return isa(altitude_m, geopotential=geopotential).speed_of_sound_mps


def pressure_altitude_m(pressure_pa, *, geopotential: bool = False):
    """ISA altitude [m] at which the static pressure is ``pressure_pa`` (inverse of :func:`isa`).

    Geometric altitude by default (``geopotential=True``: geopotential). Below sea level the
    troposphere law is continued down to -5 km geopotential, as in :func:`isa`.

    Parameters
    ----------
    pressure_pa : float or array
        Static pressure [Pa], within the model's range (about 0.37 Pa to 177.7 kPa).
    geopotential : bool
        Return geopotential instead of geometric altitude.

    Returns
    -------
    float or ndarray

    Examples
    --------
    >>> round(float(pressure_altitude_m(22632.06, geopotential=True)), 1)
    11000.0
    >>> round(float(pressure_altitude_m(1.3225 * P0_PA)), 0)  # 15 % EAS at constant Mach from sea level
    -2421.0
    """
    try:
        p = np.asarray(pressure_pa, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"pressure_pa must be a real number or array, got {pressure_pa!r}") from None
    if not np.all(np.isfinite(p)):
        raise ValueError("pressure_pa contains NaN or inf")
    if np.any(p <= 0):
        raise ValueError("pressure_pa must be > 0")
    p_top = _P_BASE[-1]
    L0 = _LAPSE[0]
    p_min_alt = P0_PA * (1 + L0 * _H_MIN / T0_K) ** (-G0 / (R_AIR * L0))
    if np.any(p > p_min_alt * (1 + 1e-12)) or np.any(p < p_top * (1 - 1e-12)):
        raise ValueError(f"pressure {np.max(p) if np.any(p > p_min_alt) else np.min(p):.6g} Pa is outside "
                         f"the ISA 1976 model range [{p_top:.4g}, {p_min_alt:.6g}] Pa")
    # layer index: the last base pressure >= p (bases decrease with altitude); below sea level: layer 0
    i = np.clip(np.searchsorted(-_P_BASE, -p, side="right") - 1, 0, _LAPSE.size - 1)
    Tb, Pb, L, Hb = _T_BASE[i], _P_BASE[i], _LAPSE[i], _H_BASE[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        H = np.where(L == 0.0, Hb - R_AIR * Tb / G0 * np.log(p / Pb),
                     Hb + Tb / np.where(L == 0.0, 1.0, L) * ((p / Pb) ** (-R_AIR * L / G0) - 1.0))
    z = H if geopotential else R0_EARTH_M * H / (R0_EARTH_M - H)
    return float(z) if np.ndim(z) == 0 and np.ndim(pressure_pa) == 0 else np.asarray(z)
