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

import time
from dataclasses import dataclass, field

import numpy as np

from lft_builders.cases.heavy_store.aero import heavy_store_gaf
from lft_builders.cases.heavy_store.fuel import FUEL_STATES, FULL_FUEL_LB, fuel_lb
from lft_builders.cases.heavy_store.model import heavy_store_wing
from lft_builders.cases.heavy_store.params import HeavyStoreParameters
from mulft.serialize import json_float

__all__ = ["FuelFlutterSweep", "flutter_mach_vs_fuel"]


@dataclass
class FuelFlutterSweep:
    """Flutter Mach versus fuel per tank (Fig. 9 of "Flutter Analysis for the F-16A/B in Heavy Store
    Configuration"): one column per method a run computed.

    :func:`flutter_mach_vs_fuel` fills the p-k column with its details (``frequency_hz``,
    ``mode_kind``, ``unstable_at_start``, ``aero_source``); the study's fuel sweep
    (:func:`lft_builders.study.parts.fuel_sweep`) fills the fuel-mass LFT, p-method and p-k columns.
    A column a run did not compute is ``None`` (and absent from :meth:`to_dict`). In a column, NaN
    (``null`` in JSON) means stable up to ``mach_range[1]``; ``mach_range[0]`` means already unstable
    at the lowest Mach.

    Attributes
    ----------
    fuel_lb : ndarray
        Fuel per tank [lb].
    labels : list of str
        Compartment codes (``FFF``, ``FPF``, ...).
    mach_range : tuple of float
        Lowest and highest Mach of the sweep.
    altitude_m : float
        Geometric altitude of the Mach sweep (ISA) [m].
    pk_mach : ndarray, optional
        Matched flutter Mach by p-k, each state with its own modes.
    p_method_mach : ndarray, optional
        Matched flutter Mach by the p-method (RFA), each state with its own modes.
    lft_mach : ndarray, optional
        Exact crossing of the fuel-mass Mach LFT of the point's drain segment.
    basis_lb : ndarray, optional
        Fuel per tank [lb] of the modal basis of each point's LFT (the segment's full end).
    frequency_hz : ndarray, optional
        p-k flutter frequency [Hz] (NaN if none).
    mode_kind : list of str, optional
        Kind of the fluttering p-k mode branch (by strain energy at zero airspeed).
    unstable_at_start : ndarray of bool, optional
        p-k already unstable at ``mach_range[0]``.
    aero_source : str, optional
        Source of the aerodynamic table (``"dlm"``, ``"strip"``).
    time_s : float
        Wall time of the sweep [s].
    full_fuel_lb : float
        Full tank [lb per tank] (the origin of the "drained from FFF" axis).
    named_states : dict
        Compartment code -> fuel per tank [lb], marked on the plot.
    notes : dict
        Free-form remarks (strings in JSON).
    """

    fuel_lb: np.ndarray
    labels: list
    mach_range: tuple
    altitude_m: float
    pk_mach: np.ndarray | None = None
    p_method_mach: np.ndarray | None = None
    lft_mach: np.ndarray | None = None
    basis_lb: np.ndarray | None = None
    frequency_hz: np.ndarray | None = None
    mode_kind: list | None = None
    unstable_at_start: np.ndarray | None = None
    aero_source: str | None = None
    time_s: float = 0.0
    full_fuel_lb: float = FULL_FUEL_LB
    named_states: dict = field(default_factory=lambda: dict(FUEL_STATES))
    notes: dict = field(default_factory=dict)

    @property
    def mass_perturbation_from_fff_lb(self) -> np.ndarray:
        """Fuel drained from the full tank [lb per tank]."""
        return self.full_fuel_lb - self.fuel_lb

    def to_dict(self) -> dict:
        """JSON-safe dict: the computed columns (NaN -> ``null``) and the sweep's settings."""
        d = {"fuel_lb_per_tank": self.fuel_lb.tolist(), "labels": list(self.labels),
             "mass_perturbation_from_fff_lb": self.mass_perturbation_from_fff_lb.tolist()}
        if self.basis_lb is not None:
            d["basis_lb_per_tank"] = self.basis_lb.tolist()
        for key in ("lft_mach", "p_method_mach", "pk_mach"):
            if getattr(self, key) is not None:
                d[key] = [json_float(x, inf_as=None) for x in getattr(self, key)]
        d.update({"mach_range": list(self.mach_range), "altitude_m": self.altitude_m, "time_s": self.time_s})
        if self.frequency_hz is not None:
            d["frequency_hz"] = [json_float(x, inf_as=None) for x in self.frequency_hz]
        if self.mode_kind is not None:
            d["mode_kind"] = list(self.mode_kind)
        if self.unstable_at_start is not None:
            d["unstable_at_start"] = [bool(x) for x in self.unstable_at_start]
        if self.aero_source is not None:
            d["aero_source"] = self.aero_source
        if self.notes:
            d["notes"] = {k: str(v) for k, v in self.notes.items()}
        return d

    def to_dataset(self):
        """The sweep as an ``xarray.Dataset`` on the ``fuel`` dimension [lb per tank] (needs xarray).

        Variables: the computed flutter-Mach columns (NaN: stable up to ``mach_range[1]``), the
        compartment ``label``, ``basis_lb`` and the p-k details when present.
        """
        from mulft.labelled import dataset_from_columns

        cols = {"label": (("fuel",), list(self.labels))}
        for key in ("lft_mach", "p_method_mach", "pk_mach", "basis_lb", "frequency_hz", "unstable_at_start"):
            if getattr(self, key) is not None:
                cols[key] = (("fuel",), np.asarray(getattr(self, key)))
        if self.mode_kind is not None:
            cols["mode_kind"] = (("fuel",), list(self.mode_kind))
        attrs = {"mach_range": list(self.mach_range), "altitude_m": float(self.altitude_m),
                 "full_fuel_lb": float(self.full_fuel_lb)}
        if self.aero_source is not None:
            attrs["aero_source"] = self.aero_source
        return dataset_from_columns({"fuel": np.asarray(self.fuel_lb, float)}, cols, attrs=attrs,
                                    units={"fuel": "lb", "basis_lb": "lb", "frequency_hz": "Hz"})

    def plot(self, ax=None):
        """Flutter Mach vs fuel drained from FFF (the paper's Fig. 9 axes), one line per computed column.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Axes to draw on (default: a new figure).

        Returns
        -------
        matplotlib Axes
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4.5))
        x = self.mass_perturbation_from_fff_lb
        pk_label = "p-k (own modes)" if self.aero_source is None else f"p-k ({self.aero_source})"
        for col, style, label in (
            (self.lft_mach, "o-", "Mach LFT (exact crossing, fuel block per segment)"),
            (self.p_method_mach, "s--", "p-method (own modes)"),
            (self.pk_mach, "^:", pk_label),
        ):
            if col is not None:
                ax.plot(x, col, style, label=label)
        for name, lb in self.named_states.items():
            ax.axvline(self.full_fuel_lb - lb, color="0.85", lw=0.8)
            ax.text(self.full_fuel_lb - lb, self.mach_range[1] + 0.01, name, ha="center", fontsize="small")
        ax.set_ylim(self.mach_range[0] - 0.02, self.mach_range[1] + 0.05)
        ax.set_xlabel("mass perturbation from FFF [lb per tank]")
        ax.set_ylabel(f"flutter Mach (altitude {self.altitude_m:g} m)")
        ax.legend(fontsize="small", loc="lower right")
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

    t0 = time.perf_counter()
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
    return FuelFlutterSweep(np.array(fuels, dtype=float), labels, mr, float(altitude_m), pk_mach=np.array(out_m),
                            frequency_hz=np.array(out_f), mode_kind=kinds, unstable_at_start=np.array(start),
                            aero_source=str(src), time_s=time.perf_counter() - t0)
