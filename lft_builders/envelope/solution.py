"""Matched-point flutter solution over a flight envelope: lines of constant altitude or Mach.

Each line is a matched flight path parametrised by equivalent airspeed (EAS): at constant
altitude ``h`` the density is fixed and ``Mach = EAS / (a0 sqrt(p(h) / p0))``; at constant Mach
``M`` the altitude follows from the static pressure ``p = p0 (EAS / (a0 M))^2``. Density, Mach and
speed are thus consistent at every point (a match point), and the aerodynamics are taken at the
point's Mach number. A PKNL-style list of (density, Mach, speed) triplets is accepted too
(:func:`triplet_path`, NASTRAN's PKNL pairs the lists one to one).

Every flutter crossing on a line is reported (not only the first), with its EAS, TAS, Mach,
altitude, frequency and a mechanism label from the flutter eigenvector's modal participation
(:func:`mechanism`): a crossing whose eigenvector has more than ``rigid_share`` (default 20 %)
of its modal energy in rigid-body modes is body-freedom flutter (BFF). A branch that becomes
stable again further along the line is a *hump* mode; its restabilisation EAS is given.

Examples
--------
>>> from lft_builders.cases.registry import load_case
>>> c = load_case("goland")
>>> line = altitude_line(c.modal, c.table, 0.0, np.linspace(90.0, 180.0, 31))
>>> round(line.first.eas_mps, 0)
137.0
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lft_builders import airspeed
from lft_builders import atmosphere as atm
from lft_builders.flutter import p_method, pk_method

__all__ = ["FlutterCrossing", "EnvelopeLine", "altitude_line", "mach_line", "path_line", "triplet_path", "mechanism",
           "RIGID_SHARE"]

RIGID_SHARE = 0.2
"""Share of the flutter eigenvector's modal energy in rigid modes above which a crossing is BFF."""


@dataclass
class FlutterCrossing:
    """One flutter crossing on a line (SI; ``eas_mps`` at sea-level density 1.225 kg/m^3).

    Attributes
    ----------
    eas_mps, tas_mps : float
        Equivalent and true airspeed of the crossing [m/s].
    mach : float
        Mach number.
    altitude_m : float
        ISA altitude [m].
    frequency_hz : float
        Flutter frequency [Hz].
    mode : str
        Name of the branch that goes unstable.
    mechanism : str
        ``"BFF (...)"`` or ``"classical (...)"`` (see :func:`mechanism`).
    rigid_share : float
        Rigid-body share of the eigenvector's modal energy.
    participation : dict
        Mode names -> shares of the eigenvector's modal energy (sum 1).
    restabilises_eas_mps : float or None
        EAS where the branch is stable again (hump mode) or None.
    """

    eas_mps: float
    tas_mps: float
    mach: float
    altitude_m: float
    frequency_hz: float
    mode: str
    mechanism: str
    rigid_share: float
    participation: dict
    restabilises_eas_mps: float | None = None

    @property
    def is_bff(self) -> bool:
        return self.mechanism.startswith("BFF")

    @property
    def hump(self) -> bool:
        return self.restabilises_eas_mps is not None

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["is_bff"], d["hump"] = self.is_bff, self.hump
        return d


@dataclass
class EnvelopeLine:
    """Flutter solution along one line (constant altitude, constant Mach or a triplet path).

    Attributes
    ----------
    kind : {"altitude", "mach", "path"}
    value : float
        The constant altitude [m] or Mach number (NaN for a path).
    crossings : list of FlutterCrossing
        Sorted by EAS.
    method : str
    result : FlutterResult
        The underlying sweep (V-g-f data).
    """

    kind: str
    value: float
    crossings: list
    method: str
    result: object = field(repr=False)

    @property
    def first(self) -> FlutterCrossing | None:
        return self.crossings[0] if self.crossings else None

    def to_dict(self) -> dict:
        return {"kind": self.kind, "value": self.value, "method": self.method,
                "crossings": [c.to_dict() for c in self.crossings]}


def _altitude_path(h):
    s = atm.isa(h)
    factor = atm.A0_MPS * np.sqrt(s.pressure_pa / atm.P0_PA)

    def path(eas):
        m = eas / factor
        return s.density_kgm3, m * s.speed_of_sound_mps, m

    return path, (lambda eas: float(h))


def _mach_path(mach):
    def alt(eas):
        p = atm.P0_PA * (eas / (atm.A0_MPS * mach)) ** 2
        return float(atm.pressure_altitude_m(p))

    def path(eas):
        s = atm.isa(alt(eas))
        return s.density_kgm3, mach * s.speed_of_sound_mps, mach

    return path, alt


def triplet_path(rho_kgm3, mach, speed_mps):
    """A matched path through PKNL-style (density, Mach, speed) triplets.

    Parameters
    ----------
    rho_kgm3, mach, speed_mps : (n,) arrays
        Paired one to one (as NASTRAN's PKNL FLFACT lists); EAS must increase along the list.

    Returns
    -------
    eas_mps : (n,) ndarray
        The sweep values (EAS of each triplet) to pass as ``eas_mps``.
    path : callable
        ``EAS -> (rho, V, Mach)``, linear in EAS between triplets.
    altitude : callable
        ``EAS -> ISA density altitude [m]`` (for reporting).
    """
    r, m, v = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (rho_kgm3, mach, speed_mps))
    if not r.shape == m.shape == v.shape or r.size < 2:
        raise ValueError(f"triplets need equal lengths >= 2, got {r.size}, {m.size}, {v.size}")
    if np.any(r <= 0) or np.any(v <= 0) or np.any(m < 0):
        raise ValueError("triplets need rho > 0, V > 0 and Mach >= 0")
    eas = v * np.sqrt(r / atm.RHO0_KGM3)
    if np.any(np.diff(eas) <= 0):
        raise ValueError("the triplets' EAS (V sqrt(rho / 1.225)) must increase strictly")
    hz = np.linspace(-4990.0, 80000.0, 3400)
    rho_grid = atm.density_kgm3(hz)

    def path(e):
        return (float(np.interp(e, eas, r)), float(np.interp(e, eas, v)), float(np.interp(e, eas, m)))

    def alt(e):
        return float(np.interp(-path(e)[0], -rho_grid, hz))

    return eas, path, alt


def mechanism(modal, table, point, rigid_share: float = RIGID_SHARE):
    """Mechanism label and modal participation of a flutter point's eigenvector.

    The flutter equation at the point, ``[M p^2 + C p + K (1 + i g) - q Q(ik, Mach)] u = 0`` with
    ``p = i omega``, is singular; ``u`` is its smallest right singular vector. Participation of
    mode j: ``|u_j|^2 M_jj`` normalised (modal kinetic energy).

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
    point : FlutterPoint
    rigid_share : float
        BFF threshold on the rigid-body share.

    Returns
    -------
    label : str
        ``"BFF (...)"`` or ``"classical (...)"`` naming the two largest participations.
    share : float
        Rigid-body share.
    participation : dict
    """
    om = modal.natural_frequencies_rad()
    w = 2 * np.pi * point.frequency_hz
    p = 1j * w
    q = point.q_pa
    mach = None if not np.isfinite(point.mach) else float(point.mach)
    k = float(np.clip(point.k, table.k[0], table.k[-1]))
    Q = table.interpolate(k, mach if table.has_mach else None)
    D = modal.M * p * p + modal.C * p + modal.K + 1j * modal.structural_damping_matrix() - q * Q
    u = np.linalg.svd(D)[2].conj()[-1]
    e = np.abs(u) ** 2 * np.diag(modal.M)
    e = e / e.sum()
    rigid = np.diag(modal.K) <= 1e-9 * max(np.max(np.diag(modal.K)), 1.0)
    rigid &= om[np.argsort(np.argsort(np.diag(modal.K)))] >= 0  # diagonal modal models
    share = float(e[rigid].sum())
    part = {modal.names[j]: float(e[j]) for j in range(modal.n_modes)}
    top = [modal.names[j] for j in np.argsort(-e)[:2]]
    kind = "BFF" if share > rigid_share else "classical"
    return f"{kind} ({' + '.join(top)})", share, part


def _crossings(res, modal, table, alt_of, rigid_share):
    out = []
    g = res.damping_g
    for pt in res.flutter_points:
        lab, share, part = mechanism(modal, table, pt, rigid_share)
        gm = g[pt.mode]
        i = int(np.searchsorted(res.sweep, pt.sweep_value))
        back = None
        for j in range(max(i, 0), gm.size - 1):
            if np.isfinite(gm[j]) and np.isfinite(gm[j + 1]) and gm[j] > 0 >= gm[j + 1]:
                t = gm[j] / (gm[j] - gm[j + 1])
                back = float(res.sweep[j] + t * (res.sweep[j + 1] - res.sweep[j]))
                break
        eas = float(pt.sweep_value)
        h = alt_of(eas)
        out.append(FlutterCrossing(eas, float(pt.speed_mps), float(airspeed.tas_to_mach(pt.speed_mps, h)), h,
                                   float(pt.frequency_hz), pt.mode_name, lab, share, part, back))
    return sorted(out, key=lambda c: c.eas_mps)


def _solve(modal, table, eas, path, method, rfa, **kw):
    eas = np.asarray(eas, dtype=float)
    if table.has_mach:  # aerodynamics at the nearest tabulated Mach outside the table (end values held)
        lo, hi = float(table.mach[0]), float(table.mach[-1])
        raw = path

        def path(e):
            rho, V, m = raw(e)
            return rho, V, min(max(m, lo), hi)
    if method == "pk":
        return pk_method(modal, table, eas, path=path, **kw)
    if method == "p":
        if rfa is None:
            raise ValueError("method='p' needs an rfa (lft_builders.aero.rfa.fit_roger of the table)")
        return p_method(modal, rfa, eas, path=path, **kw)
    raise ValueError(f"method must be 'pk' or 'p', got {method!r}")


def altitude_line(modal, table, altitude_m: float, eas_mps, *, method: str = "pk", rfa=None,
                  rigid_share: float = RIGID_SHARE, **kw) -> EnvelopeLine:
    """Matched flutter solution at constant altitude over an EAS sweep.

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
        With a Mach axis (the point's Mach is interpolated; end values held outside).
    altitude_m : float
        ISA altitude [m] (may be below sea level, down to -5 km).
    eas_mps : array
        Strictly increasing equivalent airspeeds [m/s].
    method : {"pk", "p"}
        p-k on the table or p-method on ``rfa``.
    rfa : RFA, optional
    rigid_share : float
        BFF threshold (see :func:`mechanism`).
    **kw
        Passed to the solver (e.g. ``formulation``).

    Returns
    -------
    EnvelopeLine
    """
    path, alt = _altitude_path(float(altitude_m))
    res = _solve(modal, table, eas_mps, path, method, rfa, **kw)
    return EnvelopeLine("altitude", float(altitude_m), _crossings(res, modal, table, alt, rigid_share),
                        res.method, res)


def mach_line(modal, table, mach: float, eas_mps, *, method: str = "pk", rfa=None,
              rigid_share: float = RIGID_SHARE, **kw) -> EnvelopeLine:
    """Matched flutter solution at constant Mach over an EAS sweep (altitude from pressure).

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
        With a Mach axis.
    mach : float
        Mach number of the line (> 0).
    eas_mps : array
        Strictly increasing equivalent airspeeds [m/s]; they must map into the ISA range
        (-5 km to 86 km).
    method : {"pk", "p"}
        p-k on the table or p-method on ``rfa``.
    rfa : RFA, optional
    rigid_share : float
        BFF threshold (see :func:`mechanism`).
    **kw
        Passed to the solver.

    Returns
    -------
    EnvelopeLine
    """
    if not (np.isfinite(mach) and mach > 0):
        raise ValueError(f"mach must be > 0, got {mach!r}")
    path, alt = _mach_path(float(mach))
    res = _solve(modal, table, eas_mps, path, method, rfa, **kw)
    return EnvelopeLine("mach", float(mach), _crossings(res, modal, table, alt, rigid_share), res.method, res)


def path_line(modal, table, rho_kgm3, mach, speed_mps, *, method: str = "pk", rfa=None,
              rigid_share: float = RIGID_SHARE, **kw) -> EnvelopeLine:
    """Flutter solution through PKNL-style (density, Mach, speed) triplets (see :func:`triplet_path`).

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
    rho_kgm3, mach, speed_mps : (n,) arrays
        The triplets, paired one to one; EAS must increase along the list.
    method : {"pk", "p"}
        p-k on the table or p-method on ``rfa``.
    rfa : RFA, optional
    rigid_share : float
        BFF threshold (see :func:`mechanism`).
    **kw
        Passed to the solver.

    Returns
    -------
    EnvelopeLine
    """
    eas, path, alt = triplet_path(rho_kgm3, mach, speed_mps)
    res = _solve(modal, table, eas, path, method, rfa, **kw)
    return EnvelopeLine("path", float("nan"), _crossings(res, modal, table, alt, rigid_share), res.method, res)
