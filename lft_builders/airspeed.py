"""Airspeed conversions on the ISA 1976 atmosphere: TAS, EAS, CAS, Mach, knots, dynamic pressure.

EAS (equivalent) ``= TAS sqrt(rho / rho0)``; CAS (calibrated) is the sea-level speed giving the same
pitot impact pressure, compressible and subsonic:
``qc = p [(1 + 0.2 M^2)^3.5 - 1] = p0 [(1 + 0.2 (CAS / a0)^2)^3.5 - 1]`` (supersonic pitot conditions
are rejected). Knots are international knots (:data:`lft_builders.atmosphere.KNOT_MPS`). Altitudes
are geometric unless ``geopotential=True``; all functions broadcast over numpy arrays.

Examples
--------
>>> round(mach_to_tas(0.8, 10000.0), 2)
239.63
>>> round(mps_to_knots(KNOT_MPS), 12)
1.0
"""

from __future__ import annotations

import numpy as np

from lft_builders.atmosphere import A0_MPS, GAMMA, KNOT_MPS, P0_PA, RHO0_KGM3, isa

__all__ = [
    "mps_to_knots",
    "knots_to_mps",
    "dynamic_pressure_pa",
    "dynamic_pressure_from_mach_pa",
    "tas_to_eas",
    "eas_to_tas",
    "tas_to_mach",
    "mach_to_tas",
    "mach_to_eas",
    "eas_to_mach",
    "impact_pressure_pa",
    "mach_to_cas",
    "cas_to_mach",
    "tas_to_cas",
    "cas_to_tas",
    "eas_to_cas",
    "cas_to_eas",
    "keas_to_mach",
    "mach_to_keas",
    "kcas_to_mach",
    "mach_to_kcas",
    "ktas_to_mach",
    "mach_to_ktas",
]


def _arr(name, v, *, nonneg=True):
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number or array, got {v!r}") from None
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} contains NaN or inf")
    if nonneg and np.any(a < 0):
        raise ValueError(f"{name} must be >= 0, got min {a.min()}")
    return a


def _ret(v, *inputs):
    v = np.asarray(v)
    return float(v) if v.ndim == 0 and all(np.ndim(i) == 0 for i in inputs) else v


def mps_to_knots(speed_mps):
    """m/s -> knots. ``mps_to_knots(KNOT_MPS) == 1``.

    Parameters
    ----------
    speed_mps : float or array
        Speed [m/s].
    """
    return _ret(_arr("speed_mps", speed_mps, nonneg=False) / KNOT_MPS, speed_mps)


def knots_to_mps(speed_kt):
    """knots -> m/s (1 kt = 1852/3600 m/s).

    Parameters
    ----------
    speed_kt : float or array
        Speed [knots].
    """
    return _ret(_arr("speed_kt", speed_kt, nonneg=False) * KNOT_MPS, speed_kt)


def dynamic_pressure_pa(density_kgm3, tas_mps):
    """q = rho V^2 / 2 [Pa] from density [kg/m^3] and true airspeed [m/s].

    Parameters
    ----------
    density_kgm3 : float or array
        Air density [kg/m^3], > 0.
    tas_mps : float or array
        True airspeed [m/s].

    Examples
    --------
    >>> round(dynamic_pressure_pa(1.225, 100.0), 9)
    6125.0
    """
    rho = _arr("density_kgm3", density_kgm3)
    if np.any(rho <= 0):
        raise ValueError(f"density must be > 0 kg/m^3, got {density_kgm3!r}")
    v = _arr("tas_mps", tas_mps)
    return _ret(0.5 * rho * v * v, density_kgm3, tas_mps)


def dynamic_pressure_from_mach_pa(mach, altitude_m, *, geopotential: bool = False):
    """q = gamma p M^2 / 2 [Pa] at ISA altitude.

    Parameters
    ----------
    mach : float or array
        Mach number.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    m = _arr("mach", mach)
    p = isa(altitude_m, geopotential=geopotential).pressure_pa
    return _ret(0.5 * GAMMA * p * m * m, mach, altitude_m)


def tas_to_eas(tas_mps, altitude_m, *, geopotential: bool = False):
    """True -> equivalent airspeed [m/s]: EAS = TAS sqrt(rho / rho0).

    Parameters
    ----------
    tas_mps : float or array
        True airspeed [m/s].
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    v = _arr("tas_mps", tas_mps)
    s = isa(altitude_m, geopotential=geopotential)
    return _ret(v * np.sqrt(s.density_kgm3 / RHO0_KGM3), tas_mps, altitude_m)


def eas_to_tas(eas_mps, altitude_m, *, geopotential: bool = False):
    """Equivalent -> true airspeed [m/s].

    Parameters
    ----------
    eas_mps : float or array
        Equivalent airspeed [m/s].
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    v = _arr("eas_mps", eas_mps)
    s = isa(altitude_m, geopotential=geopotential)
    return _ret(v * np.sqrt(RHO0_KGM3 / s.density_kgm3), eas_mps, altitude_m)


def tas_to_mach(tas_mps, altitude_m, *, geopotential: bool = False):
    """True airspeed [m/s] -> Mach number.

    Parameters
    ----------
    tas_mps : float or array
        True airspeed [m/s].
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    v = _arr("tas_mps", tas_mps)
    return _ret(v / isa(altitude_m, geopotential=geopotential).speed_of_sound_mps, tas_mps, altitude_m)


def mach_to_tas(mach, altitude_m, *, geopotential: bool = False):
    """Mach number -> true airspeed [m/s].

    Parameters
    ----------
    mach : float or array
        Mach number.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    m = _arr("mach", mach)
    return _ret(m * isa(altitude_m, geopotential=geopotential).speed_of_sound_mps, mach, altitude_m)


def mach_to_eas(mach, altitude_m, *, geopotential: bool = False):
    """Mach -> EAS [m/s]: EAS = a0 M sqrt(p / p0) (since rho a^2 = gamma p).

    Parameters
    ----------
    mach : float or array
        Mach number.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    m = _arr("mach", mach)
    s = isa(altitude_m, geopotential=geopotential)
    return _ret(A0_MPS * m * np.sqrt(s.pressure_pa / P0_PA), mach, altitude_m)


def eas_to_mach(eas_mps, altitude_m, *, geopotential: bool = False):
    """EAS [m/s] -> Mach.

    Parameters
    ----------
    eas_mps : float or array
        Equivalent airspeed [m/s].
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    v = _arr("eas_mps", eas_mps)
    s = isa(altitude_m, geopotential=geopotential)
    return _ret(v / (A0_MPS * np.sqrt(s.pressure_pa / P0_PA)), eas_mps, altitude_m)


def _subsonic(name, m):
    if np.any(m >= 1.0):
        raise ValueError(
            f"{name}: Mach {np.max(m):.4g} >= 1; the compressible CAS relation used here is subsonic only"
        )


def impact_pressure_pa(mach, altitude_m, *, geopotential: bool = False):
    """Pitot impact pressure ``qc = p [(1 + 0.2 M^2)^3.5 - 1]`` [Pa] (subsonic, isentropic).

    Parameters
    ----------
    mach : float or array
        Mach number.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    m = _arr("mach", mach)
    _subsonic("impact_pressure_pa", m)
    p = isa(altitude_m, geopotential=geopotential).pressure_pa
    return _ret(p * ((1 + 0.2 * m * m) ** 3.5 - 1), mach, altitude_m)


def mach_to_cas(mach, altitude_m, *, geopotential: bool = False):
    """Mach -> calibrated airspeed [m/s] (compressible, subsonic).

    Parameters
    ----------
    mach : float or array
        Mach number.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.

    Examples
    --------
    >>> round(mach_to_cas(0.5, 0.0), 6) == round(0.5 * A0_MPS, 6)
    True
    """
    m = _arr("mach", mach)
    qc = np.asarray(impact_pressure_pa(m, altitude_m, geopotential=geopotential))
    cas = A0_MPS * np.sqrt(5.0 * ((qc / P0_PA + 1.0) ** (1 / 3.5) - 1.0))
    if np.any(cas >= A0_MPS):
        raise ValueError("calibrated airspeed reaches sea-level sonic speed: outside the subsonic relation")
    return _ret(cas, mach, altitude_m)


def cas_to_mach(cas_mps, altitude_m, *, geopotential: bool = False):
    """Calibrated airspeed [m/s] -> Mach (compressible, subsonic).

    Parameters
    ----------
    cas_mps : float or array
        Calibrated airspeed [m/s], below the sea-level speed of sound.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    v = _arr("cas_mps", cas_mps)
    if np.any(v >= A0_MPS):
        raise ValueError(f"CAS {np.max(v):.4g} m/s >= sea-level speed of sound: subsonic relation only")
    qc = P0_PA * ((1 + 0.2 * (v / A0_MPS) ** 2) ** 3.5 - 1)
    p = isa(altitude_m, geopotential=geopotential).pressure_pa
    m = np.sqrt(5.0 * ((qc / p + 1.0) ** (1 / 3.5) - 1.0))
    _subsonic("cas_to_mach", m)
    return _ret(m, cas_mps, altitude_m)


def tas_to_cas(tas_mps, altitude_m, *, geopotential: bool = False):
    """TAS [m/s] -> CAS [m/s].

    Parameters
    ----------
    tas_mps : float or array
        True airspeed [m/s].
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return mach_to_cas(tas_to_mach(tas_mps, altitude_m, geopotential=geopotential), altitude_m,
                       geopotential=geopotential)


def cas_to_tas(cas_mps, altitude_m, *, geopotential: bool = False):
    """CAS [m/s] -> TAS [m/s].

    Parameters
    ----------
    cas_mps : float or array
        Calibrated airspeed [m/s], below the sea-level speed of sound.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return mach_to_tas(cas_to_mach(cas_mps, altitude_m, geopotential=geopotential), altitude_m,
                       geopotential=geopotential)


def eas_to_cas(eas_mps, altitude_m, *, geopotential: bool = False):
    """EAS [m/s] -> CAS [m/s].

    Parameters
    ----------
    eas_mps : float or array
        Equivalent airspeed [m/s].
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return mach_to_cas(eas_to_mach(eas_mps, altitude_m, geopotential=geopotential), altitude_m,
                       geopotential=geopotential)


def cas_to_eas(cas_mps, altitude_m, *, geopotential: bool = False):
    """CAS [m/s] -> EAS [m/s].

    Parameters
    ----------
    cas_mps : float or array
        Calibrated airspeed [m/s], below the sea-level speed of sound.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return mach_to_eas(cas_to_mach(cas_mps, altitude_m, geopotential=geopotential), altitude_m,
                       geopotential=geopotential)


def keas_to_mach(keas, altitude_m, *, geopotential: bool = False):
    """Equivalent airspeed [knots] -> Mach.

    Parameters
    ----------
    keas : float or array
        Equivalent airspeed [knots].
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.

    Examples
    --------
    >>> round(keas_to_mach(mps_to_knots(A0_MPS) * 0.5, 0.0), 6)
    0.5
    """
    return eas_to_mach(knots_to_mps(keas), altitude_m, geopotential=geopotential)


def mach_to_keas(mach, altitude_m, *, geopotential: bool = False):
    """Mach -> equivalent airspeed [knots].

    Parameters
    ----------
    mach : float or array
        Mach number.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return mps_to_knots(mach_to_eas(mach, altitude_m, geopotential=geopotential))


def kcas_to_mach(kcas, altitude_m, *, geopotential: bool = False):
    """Calibrated airspeed [knots] -> Mach.

    Parameters
    ----------
    kcas : float or array
        Calibrated airspeed [knots].
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return cas_to_mach(knots_to_mps(kcas), altitude_m, geopotential=geopotential)


def mach_to_kcas(mach, altitude_m, *, geopotential: bool = False):
    """Mach -> calibrated airspeed [knots].

    Parameters
    ----------
    mach : float or array
        Mach number.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return mps_to_knots(mach_to_cas(mach, altitude_m, geopotential=geopotential))


def ktas_to_mach(ktas, altitude_m, *, geopotential: bool = False):
    """True airspeed [knots] -> Mach.

    Parameters
    ----------
    ktas : float or array
        True airspeed [knots].
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return tas_to_mach(knots_to_mps(ktas), altitude_m, geopotential=geopotential)


def mach_to_ktas(mach, altitude_m, *, geopotential: bool = False):
    """Mach -> true airspeed [knots].

    Parameters
    ----------
    mach : float or array
        Mach number.
    altitude_m : float or array
        Geometric altitude [m] (geopotential with ``geopotential=True``).
    geopotential : bool
        Whether ``altitude_m`` is geopotential rather than geometric.
    """
    return mps_to_knots(mach_to_tas(mach, altitude_m, geopotential=geopotential))
