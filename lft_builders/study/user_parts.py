"""Study part for a user's own model: flutter point, flutter mode, NASTRAN comparison, robust search.

:func:`user_model_part` runs on the model of ``[model] source = ...``
(:mod:`lft_builders.cases.user_model`) and returns a :class:`UserModelReport`:

* the p-k sweep on the user's speeds (NASTRAN's PK formulation), the flutter point with its modal
  participation and mechanism (:mod:`lft_builders.flutter.modes`), the honesty warnings (flutter k
  outside the tabulated range);
* the comparison with NASTRAN's own flutter point (F06 FLUTTER SUMMARY) and modal frequencies;
* with ``[robust]``: the lowest and highest flutter speed found over the box of structural
  parameters (stiffness, damping, mass on the chosen ``modes``) by p-k on the box corners and
  centre (a search, reported as such), and with ``certify = true`` a mu-certified lower bound on
  the flutter speed from the exact dynamic-pressure LFT of the RFA at the worst speed
  (:func:`lft_builders.robust.margin.robust_flutter_margin`), when that margin applies: the model
  must be stable at low dynamic pressure. Otherwise (e.g. a free-free model whose rigid-body root
  is statically unstable at every speed) the result says *not certified*, with the reason.

Results are SI with the user's units alongside (``*_user`` keys).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["UserModelReport", "user_model_part", "robust_speed_search"]


def _f(x):
    return None if x is None or not np.isfinite(float(x)) else float(x)


@dataclass
class UserModelReport:
    """What :func:`user_model_part` found (see the module docstring).

    Attributes
    ----------
    units : str
        The model's unit system.
    pk : FlutterResult
        The p-k sweep.
    comparison : dict
        Comparison with NASTRAN's F06 flutter point and frequencies.
    robust : dict or None
        The robust speed search (:func:`robust_speed_search`), None without ``[robust]``.
    warnings : list of str
        Honesty warnings (flutter k outside the table).
    model : dict
        Summary of the model (options, density, Mach, speeds).
    time_s : float
        Run time [s].
    notes : list of str
        Further remarks (e.g. unstable at the first speed).
    """

    units: str
    pk: object
    comparison: dict
    robust: dict | None
    warnings: list
    model: dict
    time_s: float = 0.0
    notes: list = field(default_factory=list)

    def to_dict(self) -> dict:
        from lft_builders.units import unit_system

        fp = self.pk.flutter
        u = unit_system(self.units)
        user = None if fp is None else {
            "speed": u.from_si("speed", fp.speed_mps), "speed_unit": u.label("speed"),
            "q": u.from_si("pressure", fp.q_pa), "q_unit": u.label("pressure"),
            "density": u.from_si("density", fp.rho_kgm3), "density_unit": u.label("density")}
        return {"units": self.units, "model": self.model, "flutter_point": None if fp is None else fp.to_dict(),
                "flutter_point_in_user_units": user,
                "comparison": self.comparison, "robust": self.robust, "warnings": list(self.warnings),
                "notes": list(self.notes), "tracking_mac_min": [_f(np.nanmin(r)) if np.any(np.isfinite(r))
                                                                else None for r in self.pk.tracking_mac()],
                "pk_sweep": self.pk.to_dict(), "time_s": self.time_s}

    def summary(self) -> str:
        from lft_builders.units import unit_system

        u = unit_system(self.units)
        fp = self.pk.flutter
        out = [f"Your model ({self.model['source']}, units {self.units}): modes {self.model['modes']}"]
        for d in self.model.get("dropped_modes", []):
            out.append(f"  dropped mode {d['mode']}: {d['reason']}")
        if fp is None:
            out.append("  p-k: no flutter point in the speed sweep")
        else:
            out.append(f"  p-k flutter: {fp.speed_mps:.2f} m/s ({u.from_si('speed', fp.speed_mps):.5g} "
                       f"{u.label('speed')}), {fp.frequency_hz:.4f} Hz, k = {fp.k:.4f}, {fp.mode_name}")
            if fp.mechanism:
                out.append(f"  flutter mode: {fp.mechanism['label']}")
        c = self.comparison
        if c.get("nastran_speed_mps") is not None:
            out.append(f"  NASTRAN (F06): {c['nastran_speed_mps']:.2f} m/s, {c['nastran_frequency_hz']:.4f} Hz; "
                       f"difference {_pct(c.get('speed_difference_percent'))} in speed, "
                       f"{_pct(c.get('frequency_difference_percent'))} in frequency")
        r = self.robust
        if r is not None:
            lo, hi = r["lowest"], r["highest"]
            out.append(f"  robust flutter speed over {r['box']}: lowest {_v(lo['speed_mps'])} m/s, "
                       f"highest {_v(hi['speed_mps'])} m/s ({r['method']})")
            out.append(f"    lowest at {lo['worst_case']}; "
                       + ("CERTIFIED: " + lo["certificate"]["statement"] if lo.get("certified")
                          else "not certified: " + r["certification"]))
        for w in self.warnings:
            out.append(f"  WARNING: {w}")
        for n in self.notes:
            out.append(f"  note: {n}")
        return "\n".join(out)

    def write(self, out_dir) -> dict:
        """``flutter_mode.csv``, ``vg_vf_root_locus.png`` and ``flutter_mode.png`` into ``out_dir``."""
        import csv
        from pathlib import Path

        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        out = Path(out_dir)
        csvs, pngs = [], []
        fig = plt.figure(figsize=(12, 7))
        ax_g, ax_r = fig.add_subplot(2, 2, 1), fig.add_subplot(1, 2, 2)
        ax_f = fig.add_subplot(2, 2, 3, sharex=ax_g)
        self.pk.plot((ax_g, ax_f))
        self.pk.plot_root_locus(ax_r)
        fig.tight_layout()
        fig.savefig(out / "vg_vf_root_locus.png", dpi=110)
        plt.close(fig)
        pngs.append(str(out / "vg_vf_root_locus.png"))
        fp = self.pk.flutter
        if fp is not None and fp.participation is not None:
            p = out / "flutter_mode.csv"
            with p.open("w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["mode", "in_vacuo_frequency_hz", "participation"])
                for name, om, x in zip(self.pk.mode_names, self.pk.structure_omega_rad_s, fp.participation):
                    w.writerow([name, om / (2 * np.pi), x])
            csvs.append(str(p))
            fig, ax = plt.subplots(figsize=(7, 3.5))
            ax.bar(self.pk.mode_names, fp.participation)
            ax.set_ylabel("modal fraction of the flutter eigenvector")
            ax.set_title(f"flutter mode at {fp.speed_mps:.1f} m/s, {fp.frequency_hz:.3f} Hz", fontsize="small")
            fig.tight_layout()
            fig.savefig(out / "flutter_mode.png", dpi=110)
            plt.close(fig)
            pngs.append(str(out / "flutter_mode.png"))
        return {"csv": csvs, "png": pngs}


def _pct(x):
    return "-" if x is None else f"{x:+.2f} %"


def _v(x):
    return "-" if x is None else f"{x:.2f}"


def _comparison(case, fp) -> dict:
    ref = case.reference or {}
    out = {"source": ref.get("source")}
    vs, fs = ref.get("flutter_speed_mps"), ref.get("flutter_frequency_hz")
    out.update({"nastran_speed_mps": vs, "nastran_frequency_hz": fs, "nastran_point": ref.get("flutter_point")})
    if fp is not None and vs:
        out["speed_difference_percent"] = 100 * (fp.speed_mps / vs - 1)
        out["frequency_difference_percent"] = 100 * (fp.frequency_hz / fs - 1)
    if "f06_modal_frequencies_hz" in ref:
        kept = case.options.get("modes") or []
        f06 = ref["f06_modal_frequencies_hz"]
        ours = case.modal.natural_frequencies_hz()
        out["modal_frequencies_hz"] = [{"mode": m, "f06": f06[m - 1], "model": float(o)}
                                       for m, o in zip(kept, ours) if m - 1 < len(f06)]
    return out


def _structural_params(ctx, case):
    """The [robust] structural parameters on the chosen modes, and those modes' names (None: all)."""
    from lft_builders.study.context import robust_modes, structural_parameters

    r = ctx.spec.robust
    return structural_parameters(r, case, None)[0], robust_modes(case, r.modes)


def _pk_speed(case, structural, values, rho):
    from lft_builders.flutter.pk import pk_method
    from lft_builders.modal import ModalModel

    M, C, K = case.modal.M, case.modal.C, case.modal.K
    for sp in structural:
        M, C, K = sp.apply(M, C, K, values.get(sp.name, sp.nominal))
    mm = ModalModel(0.5 * (M + M.T), 0.5 * (K + K.T), 0.5 * (C + C.T), damping_g=case.modal.damping_g,
                    names=list(case.modal.names))
    res = pk_method(mm, case.table, case.speeds_mps, rho_kgm3=rho, mach=case.mach)
    return res.flutter


def robust_speed_search(ctx, case, rho) -> dict:
    """Lowest / highest flutter speed over the structural box (see the module docstring).

    Parameters
    ----------
    ctx : StudyContext
        The study context (its ``spec.robust`` box and ``modes``).
    case : CaseModel
        The user model.
    rho : float
        Air density of the sweeps [kg/m^3].
    """
    import itertools

    structural, names = _structural_params(ctx, case)
    box = ", ".join(f"{sp.name} [{sp.lower:g}, {sp.upper:g}]{' ' + sp.unit if sp.unit else ''}"
                    for sp in structural) + (f" on {names}" if names else " on all modes")
    corners = [dict(zip([sp.name for sp in structural], c))
               for c in itertools.product(*[(sp.lower, sp.upper) for sp in structural])]
    corners.append({sp.name: 0.5 * (sp.lower + sp.upper) for sp in structural})
    evals = []
    for vals in corners:
        fp = _pk_speed(case, structural, vals, rho)
        evals.append((vals, None if fp is None else fp.speed_mps, None if fp is None else fp.frequency_hz))
    found = [e for e in evals if e[1] is not None]
    if not found:
        return {"box": box, "method": "p-k on the box corners and centre", "evaluations": len(evals),
                "lowest": {"speed_mps": None, "worst_case": {}}, "highest": {"speed_mps": None, "worst_case": {}},
                "certification": "no flutter in the sweep at any evaluated parameter set"}
    lo, hi = min(found, key=lambda e: e[1]), max(found, key=lambda e: e[1])
    cert, why = None, ""
    if ctx.spec.robust.certify:
        cert, why = _certify_q(case, structural, rho, lo[1])
    else:
        why = "certify = false in [robust]"
    out_lo = {"speed_mps": lo[1], "frequency_hz": lo[2], "worst_case": lo[0], "certified": cert is not None,
              "certificate": cert}
    return {"box": box, "method": "p-k on the box corners and centre (a search: the lowest value found, "
                                  "not a bound)", "evaluations": [
        {"values": v, "speed_mps": s, "frequency_hz": f} for v, s, f in evals],
        "lowest": out_lo, "highest": {"speed_mps": hi[1], "frequency_hz": hi[2], "worst_case": hi[0]},
        "certification": why or "certified"}


def _certify_q(case, structural, rho, v_low):
    """mu certificate on the exact dynamic-pressure LFT at the speed ``v_low``: (dict or None, reason).

    The LFT holds the speed fixed at ``v_low`` and varies the dynamic pressure (the density) over
    ``[0.05, 2] q(v_low)``, with the RFA in place of the table. Its certified statement is: at that
    speed no admissible parameter set flutters below ``q_lower_bound_pa``; the reached value
    ``q_upper_bound_pa`` is the LFT's own worst case (so ``lower <= upper``). It is a statement on
    the rational-fit model at that speed, not a bound on the p-k flutter speed at ``rho``.
    """
    from lft_builders.robust.lfts import dynamic_pressure_lft
    from lft_builders.robust.margin import robust_flutter_margin
    from lft_builders.robust.nominal import nominal_margin

    q = 0.5 * rho * v_low ** 2
    rfa = case.rfa()
    flt = dynamic_pressure_lft(case.modal, rfa, speed_mps=v_low, q_pa=0.5 * q, q_range_pa=(0.05 * q, 2 * q),
                               mach=case.mach, structural=structural)
    try:
        nominal_margin(flt, start=0.05 * q)  # raises when the model is unstable at the start
        r = robust_flutter_margin(flt, side="lowest", start=0.05 * q, certify=True, xtol=0.75)
    except ValueError as exc:
        return None, f"the exact dynamic-pressure LFT margin has no stable start: {exc}"
    if not r.certified:
        return None, f"mu certificate inconclusive{' (' + r.message + ')' if r.message else ''}"
    return {"speed_mps": float(v_low), "q_lower_bound_pa": float(r.lower_bound),
            "q_upper_bound_pa": float(r.upper_bound), "q_at_rho_pa": float(q),
            "density_lower_bound_kgm3": float(2 * r.lower_bound / v_low ** 2),
            "worst_case": {k: float(v) for k, v in r.worst_case.items()},
            "model": f"rational fit ({rfa.n_lags} lags) state space, dynamic-pressure LFT at fixed speed",
            "statement": (f"at {v_low:.4g} m/s no admissible parameter set flutters below q = "
                          f"{r.lower_bound:.6g} Pa (density {2 * r.lower_bound / v_low ** 2:.5g} kg/m^3); "
                          f"reached {r.upper_bound:.6g} Pa")}, "certified"


def user_model_part(ctx) -> UserModelReport:
    """Flutter point, flutter mode, NASTRAN comparison and robust search on the user's model.

    Parameters
    ----------
    ctx : StudyContext
        The study context of a user model.
    """
    from lft_builders.flutter.pk import pk_method

    t0 = time.perf_counter()
    case = ctx.case(None)
    rho = case.rho_kgm3
    if case.has_mach:  # match point: the Mach sweep at the altitude; robust rows by the Mach LFT
        pk = pk_method(case.modal, case.table, machs=case.machs, altitude_m=case.altitude_m)
        robust = None
    else:
        pk = pk_method(case.modal, case.table, case.speeds_mps, rho_kgm3=rho, mach=case.mach)
        robust = robust_speed_search(ctx, case, rho) if ctx.spec.robust is not None else None
    fp = pk.flutter
    model = dict(case.options, n_modes=case.modal.n_modes, rho_kgm3=rho, mach=case.mach,
                 speeds_mps=[float(case.speeds_mps[0]), float(case.speeds_mps[-1]), int(case.speeds_mps.size)])
    notes = []
    if pk.unstable_at_start:
        notes.append("unstable at the first speed (no crossing, e.g. a statically unstable rigid-body root): "
                     + ", ".join(pk.mode_names[i] for i in pk.unstable_at_start))
    return UserModelReport(case.options.get("units", "m-N-s"), pk, _comparison(case, fp), robust, pk.warnings(),
                           model, time.perf_counter() - t0, notes)
