"""Robust parts of a study: Table-3 robust bounds and the flutter Mach vs fuel sweep (Fig. 9).

Run from :func:`lft_builders.study.runner.run_study`, after "Flutter Analysis for the F-16A/B in
Heavy Store Configuration" (Table 3 and Fig. 9):

* :func:`robust_bounds` -- Table 3: per state the lowest and highest match-point flutter
  Mach over the box of fuel (or generalised mass), structural damping and stiffness
  (:class:`RobustRow`), each worst case confirmed by the p-method.
* :func:`fuel_sweep` -- Fig. 9: flutter Mach versus fuel by the exact crossing of a
  fuel-mass LFT per drain segment, the p-method and p-k (:class:`lft_builders.cases.heavy_store.sweep.FuelFlutterSweep`).

Both take a :class:`lft_builders.study.context.StudyContext` and an optional altitude.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
import numpy as np

from lft_builders.study.context import StudyContext, perturbed_modal, progress_iter, structural_parameters
from lft_builders.cases.heavy_store.sweep import FuelFlutterSweep
from mulft.serialize import json_float


__all__ = [
    "RobustRow",
    "certified_cells",
    "robust_bounds",
    "fuel_sweep",
]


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
    notes : list of str
        Remarks of the run (certification, screening).
    time_s : float
        Wall time of the state's two extremes [s].
    mach_range : tuple of float, optional
        Mach range of the state's Mach LFT.
    fuel_capacity_lb : float, optional
        Full tank of the case [lb per tank] (for the "from FFF" axis).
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
    fuel_capacity_lb: float | None = None

    def table3_columns(self) -> list[dict]:
        """The two Table-3 columns (lowest, highest) of this state."""
        cols = []
        for side, r in (("lowest", self.lowest), ("highest", self.highest)):
            wc = r.worst_case
            col = {
                "state": self.state,
                "side": side,
                "fuel_lb_per_tank": self.fuel_lb,
                "mach_flutter": json_float(r.point.value, inf_as=None) if r.point is not None else None,
                "mach_lower_bound": json_float(r.lower_bound, inf_as=None),
                "mach_upper_bound": json_float(r.upper_bound, inf_as=None),
                "certified": bool(r.certified),
                **certified_cells(r),
                "p_method_scan_mach": None if r.p_method is None else json_float(r.p_method.value, inf_as=None),
                "p_method_agrees": bool(r.p_method_agrees),
                "p_method_mach": self.p_method.get(side, {}).get("mach"),
                "nominal_mach": json_float(self.nominal_mach, inf_as=None),
                "contains_nominal": self.contains_nominal,
                "within_mach_range": bool(r.point is not None and r.point.within_range),
                "mach_range_upper": None if self.mach_range is None else json_float(self.mach_range[1], inf_as=None),
            }
            if "fuel" in wc:
                col["worst_fuel_lb_per_tank"] = float(wc["fuel"])
                col["mass_perturbation_from_fff_lb"] = float(self.fuel_capacity_lb - wc["fuel"])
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
            "nominal_mach": json_float(self.nominal_mach, inf_as=None),
            "lowest": self.lowest.to_dict(),
            "highest": self.highest.to_dict(),
            "p_method": self.p_method,
            "confirmed": self.confirmed,
            "contains_nominal": self.contains_nominal,
            "notes": list(self.notes),
            "table3": self.table3_columns(),
            "time_s": self.time_s,
        }


def certified_cells(r) -> dict:
    """Certified bound, reached (verified destabilising) value and their gap in % of one end.

    Parameters
    ----------
    r : RobustFlutterMargin
        One end of a robust row.

    Returns
    -------
    dict
        ``mach_certified_bound`` (None when not certified), ``mach_reached``,
        ``certified_gap_percent``.
    """
    reached = r.point.value if r.point is not None else None
    bound = None
    if r.certified:
        bound = r.lower_bound if r.side == "lowest" else r.upper_bound
    gap = None if bound is None or not reached else 100 * abs(reached / bound - 1)
    return {"mach_certified_bound": json_float(bound, inf_as=None), "mach_reached": json_float(reached, inf_as=None),
            "certified_gap_percent": json_float(gap, inf_as=None)}


def p_method_mach(ctx, case, structural, values, altitude_m=None, base=None):
    """Match-point flutter Mach by the p-method (Mach sweep) with perturbed structural values.

    Parameters
    ----------
    ctx : StudyContext
        The study context (Mach range and sweep).
    case : CaseModel
        The case state.
    structural : sequence of StructuralParameter
        The structural parameters.
    values : dict
        Name -> physical value of the parameters (others nominal).
    altitude_m : float, optional
        Geometric altitude [m] (default: the study's).
    base : ModalModel, optional
        The modal model the parameters perturb (default ``case.modal``; a fuel piece's base).

    Returns
    -------
    float or None
        Flutter Mach (the bottom of the range if unstable there; None: stable over the range).
    """
    from types import SimpleNamespace

    from lft_builders.flutter import p_method

    alt = ctx.altitude(altitude_m)
    mm = perturbed_modal(case if base is None else SimpleNamespace(modal=base), structural, values)
    res = p_method(mm, case.rfa(), machs=ctx.machs(case), altitude_m=alt)
    fp = res.flutter
    if fp is None and res.unstable_at_start:
        return float(ctx.mach_range(case)[0])
    return None if fp is None else fp.speed_mps / ctx.condition(alt).speed_of_sound_mps


def robust_bounds(ctx: StudyContext, *, altitude_m=None, progress: bool = False, states=None) -> list[RobustRow]:
    """Table-3 rows: per state, lowest and highest robust match-point flutter Mach.

    Parameters
    ----------
    ctx : StudyContext
        The study context (case states, robust settings).
    altitude_m : float, optional
        Geometric altitude [m] (default: the study's).
    progress : bool
        tqdm progress bar over the rows.
    states : sequence of float, optional
        Only the rows of these fuel states [lb per tank] (default: the study's; one row at a time is
        how :func:`lft_builders.study.runner.run_study` spreads the rows over an executor).

    Returns
    -------
    list of RobustRow
    """
    from lft_builders.robust.nominal import nominal_margin
    from lft_builders.robust.margin import robust_flutter_range
    from lft_builders.study.fuel_pieces import (contains_fuel, end_text, lowest_certificate_options,
                                                piece_lft, row_pieces, worst_over_pieces)

    alt = ctx.altitude(altitude_m)
    r = ctx.spec.robust
    if states is None:
        states = list(r.fuel_lb) if ctx.entry.has_fuel else [None]
    rows = []
    for fuel in progress_iter(states, len(states), "robust rows", progress):
        t0 = time.perf_counter()
        case = ctx.case(fuel)
        lo = ctx.mach_range(case)[0]
        pieces, notes = row_pieces(ctx, case, fuel, alt)
        ends, nominal_mach, piece_log = [], None, []
        for base, structural, label in pieces:
            flt = piece_lft(ctx, case, base, structural, alt)
            if nominal_mach is None and contains_fuel(structural, fuel):
                nom = nominal_margin(flt, start=lo)
                nominal_mach = None if nom.point is None else nom.point.value
            # search="corners": xtol > 0.5 stops the pattern search after the box corners and the
            # centre (the heavy-store paper's Table 3 found its extremes on the corners);
            # "pattern" refines the best corner. Both ends share one evaluator: the corners are
            # screened by the p-method once and the exact crossing runs only where it decides an
            # extreme (lft_builders.robust.evaluator.FlutterEvaluator).
            lowest, highest = robust_flutter_range(
                flt,
                start=lo,
                certify=r.certify,
                max_evals=r.max_evals,
                xtol=0.75 if r.search == "corners" else 1.0 / 64,
                xtol_highest=0.75,
                mu_options=lowest_certificate_options(flt, r.certify_pieces),
                certify_highest=r.certify,
            )
            ends.append((lowest, highest, base, structural))
            piece_log.append(f"{label}: lowest {end_text(lowest)}, highest {end_text(highest)}")
        lowest, highest, (base_lo, struct_lo), (base_hi, struct_hi) = worst_over_pieces(ends)
        if len(pieces) > 1:
            notes += [f"fuel piece {x}" for x in piece_log]
        structural = struct_lo
        pm = {}
        for side, res, bm, sts in (("lowest", lowest, base_lo, struct_lo),
                                   ("highest", highest, base_hi, struct_hi)):
            m = p_method_mach(ctx, case, sts, res.worst_case, alt, base=None if bm is case.modal else bm)
            ref = res.point.value if res.point is not None else None
            pm[side] = {
                "mach": json_float(m, inf_as=None),
                "lft_mach": json_float(ref, inf_as=None),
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
        state = case.state_label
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
                ctx.entry.fuel_capacity_lb,
            )
        )
    return rows


# ------------------------------------------------------------------------------ fuel sweep (Fig. 9)


def fuel_sweep(ctx: StudyContext, *, altitude_m=None, lft: bool = True, progress: bool = False,
               fuels=None) -> FuelFlutterSweep:
    """Fig. 9: flutter Mach vs fuel per tank by the fuel-mass LFT, the p-method and p-k.

    Parameters
    ----------
    ctx : StudyContext
        The study context (its case must have a fuel state).
    altitude_m : float, optional
        Geometric altitude [m] (default: the study's).
    lft : bool
        Also the exact crossing of the fuel-mass Mach LFT (False: classical methods only).
    progress : bool
        tqdm progress bar over the fuel states.
    fuels : sequence of float, optional
        Only these fuel states [lb per tank] (default: the study's sweep; one point at a time is
        how :func:`lft_builders.study.runner.run_study` spreads the sweep over an executor).

    Returns
    -------
    FuelFlutterSweep
        With the ``lft_mach``, ``p_method_mach``, ``pk_mach`` and ``basis_lb`` columns.
    """
    from lft_builders.flutter import p_method, pk_method
    from lft_builders.robust.parameters import mass_parameter
    from lft_builders.robust.nominal import nominal_margin

    alt = ctx.altitude(altitude_m)
    a_mps = ctx.condition(alt).speed_of_sound_mps
    fuel_model = ctx.entry.fuel
    t0 = time.perf_counter()
    fuels = ctx.spec.fuel_sweep_lb if fuels is None else list(fuels)
    lm, pm, pkm, basis, labels = [], [], [], [], []
    top = None
    for f in progress_iter(fuels, len(fuels), "fuel sweep", progress):
        case = ctx.case(f)
        machs = ctx.machs(case)
        top = ctx.mach_range(case)
        labels.append(case.model.fuel.label)
        vals = []
        for res in (
            p_method(case.modal, case.rfa(), machs=machs, altitude_m=alt),
            pk_method(case.modal, case.table, machs=machs, altitude_m=alt),
        ):
            fp = res.flutter
            vals.append(
                top[0]
                if (fp is None and res.unstable_at_start)
                else (np.nan if fp is None else fp.speed_mps / a_mps)
            )
        pm.append(vals[0])
        pkm.append(vals[1])
        b, (s_lo, s_hi) = fuel_model.segment_basis(f)
        basis.append(b)
        if not lft:
            lm.append(np.nan)
            continue
        def segment_lft(b=b, s_lo=s_lo, s_hi=s_hi):
            bc = ctx.case(b)
            fp_ = mass_parameter("fuel", bc.fuel_mass_sensitivity(), s_lo, s_hi, b, unit="lb")
            return ctx.mach_lft(bc, [fp_], altitude_m=alt)

        flt = ctx.memo(("fuel-segment Mach LFT", b, s_lo, s_hi, alt), segment_lft)
        try:
            m = nominal_margin(flt, structural={"fuel": f}, start=top[0])
            v = np.nan if m.point is None else m.point.value
        except ValueError:
            v = top[0]  # unstable at the bottom of the range
        lm.append(v if (np.isnan(v) or v <= top[1] + 1e-9) else np.nan)
    return FuelFlutterSweep(
        np.array(fuels, float),
        labels,
        tuple(top),
        alt,
        pk_mach=np.array(pkm, float),
        p_method_mach=np.array(pm, float),
        lft_mach=np.array(lm, float),
        basis_lb=np.array(basis, float),
        time_s=time.perf_counter() - t0,
        full_fuel_lb=fuel_model.FULL_FUEL_LB,
        named_states=dict(fuel_model.FUEL_STATES),
    )
