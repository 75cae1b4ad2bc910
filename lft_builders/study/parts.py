"""Robust parts of a study: Table-3 robust bounds and the flutter Mach vs fuel sweep (Fig. 9).

Split out of :mod:`lft_builders.study.runner` (which re-exports every public name here and runs them
from :func:`lft_builders.study.runner.run_study`):

* :func:`robust_bounds` -- seed 000 Table 3: per state the lowest and highest match-point flutter
  Mach over the box of fuel (or generalised mass), structural damping and stiffness
  (:class:`RobustRow`), each worst case confirmed by the p-method.
* :func:`fuel_sweep` -- seed 000 Fig. 9: flutter Mach versus fuel by the exact crossing of a
  fuel-mass LFT per drain segment, the p-method and p-k (:class:`FuelSweepResult`).

Both take a :class:`lft_builders.study.runner.StudyContext`. This module never imports
:mod:`lft_builders.study.runner` at run time (no import cycle); the small JSON/progress helpers shared by
both modules live here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from lft_builders.study.spec import FULL_FUEL_LB

if TYPE_CHECKING:  # annotations only
    from lft_builders.study.runner import StudyContext

__all__ = [
    "RobustRow",
    "FuelSweepResult",
    "robust_bounds",
    "fuel_sweep",
]


def _f(x):
    """JSON-safe float (None for NaN/inf)."""
    if x is None:
        return None
    x = float(x)
    return x if np.isfinite(x) else None


def _progress(it, total, desc, enabled):
    if not enabled:
        return it
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is optional
        return it
    return tqdm(it, total=total, desc=desc, leave=False)


# ------------------------------------------------------------------------------ robust (Table 3)


def _structural(ctx, case, fuel_lb):
    """Structural parameters of one robust row (fuel/mass, damping, stiffness)."""
    from lft_builders.robust.lfts import damping_parameter, mass_parameter, stiffness_parameter

    r = ctx.spec.robust
    out, notes = [], []
    if fuel_lb is not None and r.fuel_uncertainty_lb > 0:
        lo, hi = fuel_lb - r.fuel_uncertainty_lb, fuel_lb + r.fuel_uncertainty_lb
        seg = case.model.fuel.segment
        bounds = {"middle": (1300.0, FULL_FUEL_LB), "aft": (650.0, 1300.0), "forward": (0.0, 650.0)}
        s_lo, s_hi = bounds.get(seg, (0.0, 650.0))
        if lo < s_lo - 1e-9 or hi > s_hi + 1e-9:
            notes.append(
                f"fuel range [{lo:g}, {hi:g}] lb crosses a drain-segment boundary of the "
                f"{seg} segment [{s_lo:g}, {s_hi:g}]: the LFT uses that segment's slope"
            )
        out.append(mass_parameter("fuel", case.model.fuel_mass_sensitivity(), lo, hi, fuel_lb, unit="lb"))
    if r.mass_percent > 0:
        out.append(
            mass_parameter("mass", case.modal.M / 100.0, -r.mass_percent, r.mass_percent, 0.0, unit="%")
        )
    if r.damping is not None:
        out.append(
            damping_parameter(
                case.modal,
                lower=r.damping[0],
                upper=r.damping[1],
                nominal=max(r.damping[0], min(0.0, r.damping[1])),
            )
        )
    if r.stiffness_percent > 0:
        out.append(stiffness_parameter(case.modal, percent=r.stiffness_percent))
    return out, notes


def _perturbed_modal(case, structural, values):
    from lft_builders.modal import ModalModel

    M, C, K = case.modal.M, case.modal.C, case.modal.K
    for sp in structural:
        M, C, K = sp.apply(M, C, K, values.get(sp.name, sp.nominal))
    return ModalModel(0.5 * (M + M.T), 0.5 * (K + K.T), 0.5 * (C + C.T), names=list(case.modal.names))


@dataclass
class RobustRow:
    """Lowest and highest robust match-point flutter Mach of one state (two Table-3 columns).

    Attributes
    ----------
    state : str
    fuel_lb : float or None
    parameters : dict
        Name -> {lower, upper, nominal, unit} of the structural parameters.
    nominal_mach : float or None
        Exact flutter Mach of the state at nominal parameter values (Mach LFT crossing).
    lowest, highest : RobustFlutterMargin
    p_method : dict
        ``lowest`` / ``highest``: flutter Mach of the classical p-method (Mach sweep, RFA
        interpolated in Mach, perturbed M, C, K) at each worst case, and the relative difference.
    confirmed : bool
        Both worst cases confirmed by the p-method on the same model (``p_method_agrees``).
    contains_nominal : bool
        ``lowest <= nominal_mach <= highest``.
    """

    state: str
    fuel_lb: float | None
    parameters: dict
    nominal_mach: float | None
    lowest: object
    highest: object
    p_method: dict
    confirmed: bool
    contains_nominal: bool
    notes: list = field(default_factory=list)
    time_s: float = 0.0
    mach_range: tuple | None = None

    def table3_columns(self) -> list[dict]:
        """The two Table-3 columns (lowest, highest) of this state."""
        cols = []
        for side, r in (("lowest", self.lowest), ("highest", self.highest)):
            wc = r.worst_case
            col = {
                "state": self.state,
                "side": side,
                "fuel_lb_per_tank": self.fuel_lb,
                "mach_flutter": _f(r.point.value) if r.point is not None else None,
                "mach_lower_bound": _f(r.lower_bound),
                "mach_upper_bound": _f(r.upper_bound),
                "certified": bool(r.certified),
                "p_method_scan_mach": None if r.p_method is None else _f(r.p_method.value),
                "p_method_agrees": bool(r.p_method_agrees),
                "p_method_mach": self.p_method.get(side, {}).get("mach"),
                "nominal_mach": _f(self.nominal_mach),
                "contains_nominal": self.contains_nominal,
                "within_mach_range": bool(r.point is not None and r.point.within_range),
                "mach_range_upper": None if self.mach_range is None else _f(self.mach_range[1]),
            }
            if "fuel" in wc:
                col["worst_fuel_lb_per_tank"] = float(wc["fuel"])
                col["mass_perturbation_from_fff_lb"] = float(FULL_FUEL_LB - wc["fuel"])
            if "mass" in wc:
                col["mass_perturbation_percent"] = float(wc["mass"])
            if "damping" in wc:
                col["damping_perturbation_g"] = float(wc["damping"])
            if "stiffness" in wc:
                col["stiffness_perturbation_percent"] = float(wc["stiffness"])
            cols.append(col)
        return cols

    def to_dict(self) -> dict:
        return {
            "state": self.state,
            "fuel_lb_per_tank": self.fuel_lb,
            "parameters": self.parameters,
            "nominal_mach": _f(self.nominal_mach),
            "lowest": self.lowest.to_dict(),
            "highest": self.highest.to_dict(),
            "p_method": self.p_method,
            "confirmed": self.confirmed,
            "contains_nominal": self.contains_nominal,
            "notes": list(self.notes),
            "table3": self.table3_columns(),
            "time_s": self.time_s,
        }


def _p_method_mach(ctx, case, structural, values):
    from lft_builders.flutter.solvers import p_method

    mm = _perturbed_modal(case, structural, values)
    res = p_method(mm, case.rfa(), machs=ctx.machs(case), altitude_m=ctx.spec.altitude_m)
    fp = res.flutter
    if fp is None and res.unstable_at_start:
        return float(ctx.mach_range(case)[0])
    return None if fp is None else fp.speed_mps / ctx.a


def robust_bounds(ctx: StudyContext, *, progress: bool = False) -> list[RobustRow]:
    """Table-3 rows: per state, lowest and highest robust match-point flutter Mach."""
    from lft_builders.robust.nominal import nominal_margin
    from lft_builders.robust.margin import robust_flutter_range

    r = ctx.spec.robust
    states = list(r.fuel_lb) if ctx.heavy else [None]
    rows = []
    for fuel in _progress(states, len(states), "robust rows", progress):
        t0 = time.perf_counter()
        case = ctx.case(fuel)
        structural, notes = _structural(ctx, case, fuel)
        flt = ctx.mach_lft(case, structural)
        lo = ctx.mach_range(case)[0]
        nom = nominal_margin(flt, start=lo)
        nominal_mach = None if nom.point is None else nom.point.value
        # search="corners": xtol > 0.5 stops the pattern search after the box corners and the centre
        # (seed 000 Table 3 found its extremes on the corners); "pattern" refines the best corner.
        # Both ends share one evaluator: the corners are screened by the p-method once and the exact
        # crossing runs only where it decides an extreme (lft_builders.robust.margin.FlutterEvaluator).
        lowest, highest = robust_flutter_range(
            flt,
            start=lo,
            certify=r.certify,
            max_evals=r.max_evals,
            xtol=0.75 if r.search == "corners" else 1.0 / 64,
            xtol_highest=0.75,
        )
        pm = {}
        for side, res in (("lowest", lowest), ("highest", highest)):
            m = _p_method_mach(ctx, case, structural, res.worst_case)
            ref = res.point.value if res.point is not None else None
            pm[side] = {
                "mach": _f(m),
                "lft_mach": _f(ref),
                "difference_percent": None if m is None or ref is None else 100 * (m / ref - 1),
            }
        lo_v = lowest.point.value if lowest.point is not None else np.inf
        hi_v = highest.point.value if highest.point is not None else np.inf
        contains = nominal_mach is not None and lo_v - 1e-9 <= nominal_mach <= hi_v + 1e-9
        if nominal_mach is None:
            notes.append("no nominal flutter in the Mach range")
        confirmed = bool(lowest.p_method_agrees and highest.p_method_agrees)
        params = {
            sp.name: {"lower": sp.lower, "upper": sp.upper, "nominal": sp.nominal, "unit": sp.unit}
            for sp in structural
        }
        state = "nominal" if fuel is None else f"{fuel:g} lb/tank"
        rows.append(
            RobustRow(
                state,
                fuel,
                params,
                nominal_mach,
                lowest,
                highest,
                pm,
                confirmed,
                bool(contains),
                notes,
                time.perf_counter() - t0,
                ctx.mach_range(case),
            )
        )
    return rows


# ------------------------------------------------------------------------------ fuel sweep (Fig. 9)


@dataclass
class FuelSweepResult:
    """Flutter Mach versus fuel per tank (seed 000 Fig. 9), three methods side by side.

    ``lft_mach``: exact crossing of the fuel-mass Mach LFT of the point's drain segment (modal basis
    fixed at the segment's full end, ``basis_lb``); ``p_method_mach`` and ``pk_mach``: Mach sweeps with
    the state's own modes. NaN (None in JSON): stable up to the top of the Mach range.
    """

    fuel_lb: np.ndarray
    labels: list
    basis_lb: np.ndarray
    lft_mach: np.ndarray
    p_method_mach: np.ndarray
    pk_mach: np.ndarray
    mach_range: tuple
    altitude_m: float
    time_s: float = 0.0

    @property
    def mass_perturbation_from_fff_lb(self) -> np.ndarray:
        return FULL_FUEL_LB - self.fuel_lb

    def to_dict(self) -> dict:
        return {
            "fuel_lb_per_tank": self.fuel_lb.tolist(),
            "labels": list(self.labels),
            "mass_perturbation_from_fff_lb": self.mass_perturbation_from_fff_lb.tolist(),
            "basis_lb_per_tank": self.basis_lb.tolist(),
            "lft_mach": [_f(x) for x in self.lft_mach],
            "p_method_mach": [_f(x) for x in self.p_method_mach],
            "pk_mach": [_f(x) for x in self.pk_mach],
            "mach_range": list(self.mach_range),
            "altitude_m": self.altitude_m,
            "time_s": self.time_s,
        }

    def plot(self, ax=None):
        """Flutter Mach vs fuel drained from FFF (seed Fig. 9 axes); returns the Axes."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4.5))
        x = self.mass_perturbation_from_fff_lb
        ax.plot(x, self.lft_mach, "o-", label="Mach LFT (exact crossing, fuel block per segment)")
        ax.plot(x, self.p_method_mach, "s--", label="p-method (own modes)")
        ax.plot(x, self.pk_mach, "^:", label="p-k (own modes)")
        for name, lb in (("FFF", 2600.0), ("FEF", 1300.0), ("FEE", 650.0), ("EEE", 0.0)):
            ax.axvline(FULL_FUEL_LB - lb, color="0.85", lw=0.8)
            ax.text(FULL_FUEL_LB - lb, self.mach_range[1] + 0.01, name, ha="center", fontsize="small")
        ax.set_ylim(self.mach_range[0] - 0.02, self.mach_range[1] + 0.05)
        ax.set_xlabel("mass perturbation from FFF [lb per tank]")
        ax.set_ylabel(f"flutter Mach (altitude {self.altitude_m:g} m)")
        ax.legend(fontsize="small", loc="lower right")
        return ax


def _segment_basis(fuel):
    """Full end of the drain segment a fuel mass belongs to (FFF, FEF, FEE)."""
    if fuel > 1300.0:
        return FULL_FUEL_LB, (1300.0, FULL_FUEL_LB)
    if fuel > 650.0:
        return 1300.0, (650.0, 1300.0)
    return 650.0, (0.0, 650.0)


def fuel_sweep(ctx: StudyContext, *, lft: bool = True, progress: bool = False) -> FuelSweepResult:
    """Fig. 9: flutter Mach vs fuel per tank by the fuel-mass LFT, the p-method and p-k."""
    from lft_builders.flutter.solvers import p_method, pk_method
    from lft_builders.cases.heavy_store.fuel import fuel_state
    from lft_builders.robust.lfts import mass_parameter
    from lft_builders.robust.nominal import nominal_margin

    t0 = time.perf_counter()
    fuels = ctx.spec.fuel_sweep_lb
    lfts = {}
    lm, pm, pkm, basis, labels = [], [], [], [], []
    top = None
    for f in _progress(fuels, len(fuels), "fuel sweep", progress):
        case = ctx.case(f)
        machs = ctx.machs(case)
        top = ctx.mach_range(case)
        labels.append(fuel_state(f).label)
        vals = []
        for res in (
            p_method(case.modal, case.rfa(), machs=machs, altitude_m=ctx.spec.altitude_m),
            pk_method(case.modal, case.table, machs=machs, altitude_m=ctx.spec.altitude_m),
        ):
            fp = res.flutter
            vals.append(
                top[0]
                if (fp is None and res.unstable_at_start)
                else (np.nan if fp is None else fp.speed_mps / ctx.a)
            )
        pm.append(vals[0])
        pkm.append(vals[1])
        b, (s_lo, s_hi) = _segment_basis(f)
        basis.append(b)
        if not lft:
            lm.append(np.nan)
            continue
        if b not in lfts:
            bc = ctx.case(b)
            seg_nom = b
            fp_ = mass_parameter(
                "fuel",
                bc.model.fuel_mass_sensitivity(bc.model.fuel.segment if b < FULL_FUEL_LB else "middle"),
                s_lo,
                s_hi,
                seg_nom,
                unit="lb",
            )
            lfts[b] = ctx.mach_lft(bc, [fp_])
        flt = lfts[b]
        try:
            m = nominal_margin(flt, structural={"fuel": f}, start=top[0])
            v = np.nan if m.point is None else m.point.value
        except ValueError:
            v = top[0]  # unstable at the bottom of the range
        lm.append(v if (np.isnan(v) or v <= top[1] + 1e-9) else np.nan)
    return FuelSweepResult(
        np.array(fuels, float),
        labels,
        np.array(basis, float),
        np.array(lm, float),
        np.array(pm, float),
        np.array(pkm, float),
        tuple(top),
        ctx.spec.altitude_m,
        time.perf_counter() - t0,
    )
