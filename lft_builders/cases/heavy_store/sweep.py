"""Matched flutter Mach of the heavy-store wing versus pylon-tank fuel (Fig. 9 of "Flutter Analysis
for the F-16A/B in Heavy Store Configuration").

Measured on the default model (DLM 6 x 14 boxes, antisymmetric image, p-k Mach sweep at sea level;
``flutter_mach_vs_fuel``):

=========  =======  ==========================  ===========================
fuel [lb]  state    flutter Mach (mode, Hz)     published F-16 value
=========  =======  ==========================  ===========================
2600       FFF      0.78 (torsion, 4.95)        0.70
2000       FPF      0.69 (torsion, 5.07)        Table 3: 0.60-0.79
1300       FEF      0.58 (torsion, 5.19)        0.58
1000       nominal  0.71 (torsion, 5.20)        0.70 (nominal); Table 3: 0.57-0.85
900        FEP      0.87 (torsion)              --
650        FEE      none below Mach 0.9         "similar to FEF"
0          EEE      none below Mach 0.9         none below 0.9
=========  =======  ==========================  ===========================

With +0.03 structural damping: 0.84 (FFF), 0.77 (2000 lb), 0.72 (FEF); none below Mach 0.9 at
the 1000-lb nominal (shallow crossing there).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lft_builders.cases.heavy_store.aero import heavy_store_gaf
from lft_builders.cases.heavy_store.fuel import FUEL_STATES, FULL_FUEL_LB, fuel_lb
from lft_builders.cases.heavy_store.model import heavy_store_wing
from lft_builders.cases.heavy_store.params import HeavyStoreParameters

__all__ = ["FuelFlutterSweep", "flutter_mach_vs_fuel"]


@dataclass
class FuelFlutterSweep:
    """Matched flutter Mach versus fuel (the heavy-store paper's Fig. 9 style), p-k Mach sweep at one altitude.

    Attributes
    ----------
    fuel_lb : ndarray
        Fuel per tank [lb].
    labels : list of str
        Compartment codes (``FFF``, ``FPF``, ...).
    flutter_mach : ndarray
        Lowest matched flutter Mach in the sweep range (NaN: none up to ``mach_range[1]``;
        ``mach_range[0]`` when already unstable at the lowest Mach, flagged in ``unstable_at_start``).
    frequency_hz : ndarray
        Flutter frequency [Hz] (NaN if none).
    mode_kind : list of str
        Kind of the fluttering mode branch (by strain energy at zero airspeed).
    unstable_at_start : ndarray of bool
    mach_range : tuple
    altitude_m : float
    aero_source : str
    """

    fuel_lb: np.ndarray
    labels: list
    flutter_mach: np.ndarray
    frequency_hz: np.ndarray
    mode_kind: list
    unstable_at_start: np.ndarray
    mach_range: tuple
    altitude_m: float
    aero_source: str
    notes: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        def fl(a):
            return [None if not np.isfinite(x) else float(x) for x in a]

        return {"fuel_lb": fl(self.fuel_lb), "labels": list(self.labels),
                "flutter_mach": fl(self.flutter_mach),
                "frequency_hz": fl(self.frequency_hz), "mode_kind": list(self.mode_kind),
                "unstable_at_start": [bool(x) for x in self.unstable_at_start],
                "mach_range": [float(x) for x in self.mach_range], "altitude_m": float(self.altitude_m),
                "aero_source": self.aero_source, "notes": {k: str(v) for k, v in self.notes.items()}}

    def plot(self, ax=None):
        """Flutter Mach versus fuel drained from FFF (the paper's Fig. 9 axes); returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        drained = FULL_FUEL_LB - self.fuel_lb
        ax.plot(drained, self.flutter_mach, "o-", label=f"p-k ({self.aero_source})")
        for name, lb in FUEL_STATES.items():
            ax.axvline(FULL_FUEL_LB - lb, color="0.8", lw=0.8)
            ax.text(FULL_FUEL_LB - lb, self.mach_range[1], name, ha="center", va="bottom", fontsize="small")
        ax.set_xlabel("fuel drained from FFF [lb per tank]")
        ax.set_ylabel(f"matched flutter Mach (altitude {self.altitude_m:g} m)")
        ax.set_ylim(self.mach_range[0] - 0.05, self.mach_range[1] + 0.05)
        ax.legend()
        return ax


def flutter_mach_vs_fuel(fuel_lb_per_tank=(2600, 2200, 1800, 1500, 1300, 1000, 650, 300, 0), *,
                         altitude_m: float = 0.0, machs=None, aero: str = "auto", n_modes: int = 4,
                         damping_g=0.0, params: HeavyStoreParameters | None = None,
                         **gaf_kw) -> FuelFlutterSweep:
    """Matched (Mach-swept) p-k flutter Mach of the heavy-store wing at each fuel state.

    Each state gets its own modes (``heavy_store_wing``) and its own projection of the one DOF-basis
    GAF table; the p-k runs over a Mach sweep at ``altitude_m`` (ISA), so speed, density and the
    aerodynamic Mach are consistent: the flutter point is a match point.

    Parameters
    ----------
    fuel_lb_per_tank : sequence of float or str
    altitude_m : float
    machs : array, optional
        Mach sweep (default 26 points over the table's Mach range, 0.4-0.9).
    aero : {"dlm", "strip", "auto"}
    n_modes, damping_g, params
        Passed to :func:`heavy_store_wing`.
    **gaf_kw
        Passed to :func:`heavy_store_gaf` (``mach``, ``k``, ``n_chord``, ...).

    Returns
    -------
    FuelFlutterSweep
    """
    from lft_builders.flutter import pk_method

    fuels = [fuel_lb(f) for f in np.atleast_1d(np.asarray(fuel_lb_per_tank, dtype=object))]
    out_m, out_f, kinds, start, labels = [], [], [], [], []
    src = None
    for f in fuels:
        m = heavy_store_wing(f, n_modes=n_modes, damping_g=damping_g, params=params)
        tab = heavy_store_gaf(m, aero=aero, **gaf_kw)
        src = tab.source
        ms = np.linspace(tab.mach[0], tab.mach[-1], 26) if machs is None else np.asarray(machs, dtype=float)
        r = pk_method(m.modal, tab, machs=ms, altitude_m=altitude_m)
        fp = r.flutter
        labels.append(m.fuel.label)
        start.append(bool(r.unstable_at_start))
        if fp is not None:
            out_m.append(fp.mach)
            out_f.append(fp.frequency_hz)
            kinds.append(m.mode_kinds[fp.mode])
        elif r.unstable_at_start:
            out_m.append(float(ms[0]))
            out_f.append(float(r.frequency_hz[r.unstable_at_start[0], 0]))
            kinds.append(m.mode_kinds[r.unstable_at_start[0]])
        else:
            out_m.append(np.nan)
            out_f.append(np.nan)
            kinds.append("none")
    mr = (float(ms[0]), float(ms[-1]))
    return FuelFlutterSweep(np.array(fuels, dtype=float), labels, np.array(out_m), np.array(out_f), kinds,
                            np.array(start), mr, float(altitude_m), str(src))
