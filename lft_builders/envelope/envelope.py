"""Design flight envelope and its flutter-clearance enlargement (15 % in equivalent airspeed).

The design envelope is bounded by the design dive speed ``V_D`` (equivalent airspeed, EAS) and
the design dive Mach number ``M_D`` between a lowest and a highest altitude, or given as a polygon
in (Mach, altitude) or (EAS, altitude). Flutter clearance (MIL-A-8870C; CS/FAR 25.629 in the same
spirit) asks for freedom from flutter inside the envelope enlarged by 15 % in EAS, read both

* at **constant altitude**: every point moves to ``1.15 EAS`` (and so ``1.15 Mach``) at its altitude;
* at **constant Mach**: every point moves to ``1.15 EAS`` at its Mach number, i.e. to the altitude
  where the static pressure is ``1.15^2 = 1.3225`` times higher (``EAS = a0 M sqrt(p / p0)``): the
  sea-level corner goes to about -2420 m, as in the DLR-F19/SACCON clearance study
  ("Investigation on flutter stability of the DLR-F19/SACCON configuration", Fig. 6: -2419 m and
  Mach 1.115 = 1.15 x 0.97).

All conversions use :mod:`lft_builders.atmosphere` (ISA 1976).

Examples
--------
>>> env = FlightEnvelope(vd_eas_mps=160.0, md_mach=0.8, altitude_max_m=12000.0)
>>> round(env.required_eas_mps(0.0), 1)   # 1.15 V_D at sea level
184.0
>>> round(env.enlarged_altitude_min_m(), 0)
-2421.0
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lft_builders import airspeed
from lft_builders import atmosphere as atm

__all__ = ["FlightEnvelope", "ENLARGEMENT"]

ENLARGEMENT = 1.15
"""EAS factor of the flutter-clearance envelope (MIL-A-8870C)."""


@dataclass
class FlightEnvelope:
    """Design envelope: ``V_D`` (EAS) and ``M_D`` lines between two altitudes, or a polygon.

    Parameters
    ----------
    vd_eas_mps : float, optional
        Design dive speed, equivalent airspeed [m/s].
    md_mach : float, optional
        Design dive Mach number.
    altitude_min_m, altitude_max_m : float
        Altitude band of the design envelope [m] (geometric ISA altitude).
    polygon : (n, 2) array, optional
        Instead of ``V_D`` / ``M_D``: the outer boundary as (x, altitude_m) points from the lowest
        to the highest altitude, x being EAS [m/s] (``polygon_x="eas_mps"``) or Mach
        (``polygon_x="mach"``); the envelope is everything at lower speed at each altitude.
    polygon_x : {"eas_mps", "mach"}
    factor : float
        EAS enlargement (default 1.15).
    name : str

    Raises
    ------
    ValueError
        Neither (``vd_eas_mps``, ``md_mach``) nor a polygon, non-positive values, altitudes out of
        the ISA range or unordered.
    """

    vd_eas_mps: float | None = None
    md_mach: float | None = None
    altitude_min_m: float = 0.0
    altitude_max_m: float = 12000.0
    polygon: np.ndarray | None = None
    polygon_x: str = "eas_mps"
    factor: float = ENLARGEMENT
    name: str = "design envelope"
    _grid: np.ndarray = field(default=None, repr=False)

    def __post_init__(self):
        if not self.altitude_max_m > self.altitude_min_m:
            raise ValueError(f"altitude_max_m ({self.altitude_max_m}) must exceed altitude_min_m "
                             f"({self.altitude_min_m})")
        atm.isa([self.altitude_min_m, self.altitude_max_m])  # range check
        if not (np.isfinite(self.factor) and self.factor >= 1.0):
            raise ValueError(f"factor must be >= 1, got {self.factor}")
        if self.polygon is not None:
            P = np.asarray(self.polygon, dtype=float)
            if P.ndim != 2 or P.shape[1] != 2 or P.shape[0] < 2:
                raise ValueError(f"polygon must be (n >= 2, 2) points (x, altitude_m), got shape {P.shape}")
            if np.any(np.diff(P[:, 1]) <= 0):
                raise ValueError("polygon altitudes must increase strictly (lowest to highest)")
            if np.any(P[:, 0] <= 0):
                raise ValueError("polygon speeds must be > 0")
            if self.polygon_x not in ("eas_mps", "mach"):
                raise ValueError(f"polygon_x must be 'eas_mps' or 'mach', got {self.polygon_x!r}")
            self.polygon = P
            self.altitude_min_m, self.altitude_max_m = float(P[0, 1]), float(P[-1, 1])
        else:
            for nm in ("vd_eas_mps", "md_mach"):
                v = getattr(self, nm)
                if v is None or not (np.isfinite(v) and v > 0):
                    raise ValueError(f"{nm} must be a positive number (or give a polygon), got {v!r}")
        self._grid = np.linspace(self.altitude_min_m, self.altitude_max_m, 241)

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_dict(cls, d: dict, *, where: str = "[envelope]") -> FlightEnvelope:
        """From a TOML-style table (keys as the constructor's; ``polygon`` a list of pairs)."""
        allowed = {"vd_eas_mps", "md_mach", "altitude_min_m", "altitude_max_m", "polygon", "polygon_x",
                   "factor", "name", "vd_keas"}
        bad = sorted(set(d) - allowed)
        if bad:
            raise KeyError(f"{where}: unknown key(s) {bad}; allowed {sorted(allowed)}")
        d = dict(d)
        if "vd_keas" in d:
            d["vd_eas_mps"] = airspeed.knots_to_mps(d.pop("vd_keas"))
        try:
            return cls(**d)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{where}: {exc}") from None

    @classmethod
    def from_toml(cls, path) -> FlightEnvelope:
        """From the ``[envelope]`` table of a TOML file."""
        path = Path(path)
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
        if "envelope" not in data:
            raise KeyError(f"{path}: no [envelope] table")
        return cls.from_dict(data["envelope"], where=f"{path} [envelope]")

    # ---------------------------------------------------------------- boundary
    def eas_limit_mps(self, altitude_m):
        """Design-envelope EAS limit [m/s] at altitude(s) inside the altitude band."""
        h = np.asarray(altitude_m, dtype=float)
        if self.polygon is None:
            return np.minimum(self.vd_eas_mps, airspeed.mach_to_eas(self.md_mach, h))
        P = self.polygon
        x = P[:, 0] if self.polygon_x == "eas_mps" else airspeed.mach_to_eas(P[:, 0], P[:, 1])
        return np.interp(h, P[:, 1], x)

    def boundary(self, n: int = 121) -> dict:
        """Design boundary as arrays ``eas_mps``, ``mach``, ``altitude_m`` (lowest to highest)."""
        h = np.linspace(self.altitude_min_m, self.altitude_max_m, n)
        e = self.eas_limit_mps(h)
        return {"eas_mps": e, "mach": airspeed.eas_to_mach(e, h), "altitude_m": h}

    def enlarged_constant_altitude(self, n: int = 121) -> dict:
        """The boundary enlarged by ``factor`` in EAS at constant altitude."""
        b = self.boundary(n)
        e = self.factor * b["eas_mps"]
        return {"eas_mps": e, "mach": airspeed.eas_to_mach(e, b["altitude_m"]), "altitude_m": b["altitude_m"]}

    def enlarged_constant_mach(self, n: int = 121) -> dict:
        """The boundary enlarged by ``factor`` in EAS at constant Mach (pressure x factor^2)."""
        b = self.boundary(n)
        p = atm.isa(b["altitude_m"]).pressure_pa * self.factor**2
        h = atm.pressure_altitude_m(p)
        return {"eas_mps": self.factor * b["eas_mps"], "mach": b["mach"], "altitude_m": h}

    def enlarged_altitude_min_m(self) -> float:
        """Lowest altitude of the constant-Mach enlargement [m]."""
        p = atm.isa(self.altitude_min_m).pressure_pa * self.factor**2
        return float(atm.pressure_altitude_m(p))

    def required_eas_mps(self, altitude_m):
        """EAS the structure must be flutter-free up to at an altitude: the larger of the two
        readings of the enlargement (constant altitude, constant Mach). NaN outside both."""
        h = np.atleast_1d(np.asarray(altitude_m, dtype=float))
        ca = self.enlarged_constant_altitude(481)
        cm = self.enlarged_constant_mach(481)
        r = np.full(h.shape, np.nan)
        for c in (ca, cm):
            inside = (h >= c["altitude_m"][0] - 1e-9) & (h <= c["altitude_m"][-1] + 1e-9)
            v = np.interp(h, c["altitude_m"], c["eas_mps"])
            r = np.where(inside, np.fmax(r, v), r)
        return float(r[0]) if np.ndim(altitude_m) == 0 else r

    def to_dict(self) -> dict:
        b = self.boundary(25)
        return {"name": self.name, "vd_eas_mps": self.vd_eas_mps, "md_mach": self.md_mach,
                "altitude_min_m": self.altitude_min_m, "altitude_max_m": self.altitude_max_m,
                "factor": self.factor, "enlarged_altitude_min_m": self.enlarged_altitude_min_m(),
                "polygon": None if self.polygon is None else self.polygon.tolist(),
                "polygon_x": self.polygon_x,
                "boundary": {k: v.tolist() for k, v in b.items()}}

    def plot(self, ax=None):
        """Design envelope and both readings of the enlargement in (EAS, altitude). Returns ax."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 5))
        b, ca, cm = self.boundary(), self.enlarged_constant_altitude(), self.enlarged_constant_mach()
        ax.plot(b["eas_mps"], b["altitude_m"] / 1e3, "k-", lw=2, label="design envelope (V_D / M_D)")
        ax.plot(ca["eas_mps"], ca["altitude_m"] / 1e3, "k--", label=f"x{self.factor:g} EAS, constant altitude")
        ax.plot(cm["eas_mps"], cm["altitude_m"] / 1e3, "k:", label=f"x{self.factor:g} EAS, constant Mach")
        ax.set_xlabel("equivalent airspeed EAS [m/s]")
        ax.set_ylabel("altitude [km]")
        ax.grid(True, alpha=0.3)
        return ax
