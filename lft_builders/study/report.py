"""Study reports: ``report.json``, CSV tables, PNG plots and a readable summary.

:func:`write_report` puts into a directory:

* ``report.json`` -- :meth:`lft_builders.study.runner.StudyResult.to_dict` (JSON-safe);
* ``table3.csv`` (the heavy-store paper's Table 3 layout, one column per state and side, plus the p-method
  confirmation and the nominal check), ``table1_speeds.csv``, ``table2_q.csv``,
  ``table2_mach.csv`` (the paper's Tables 1-2 style), ``fig9_fuel_sweep.csv``, ``mu_critical.csv``;
* ``vg_vf.png`` (p-k Mach sweep at the nominal state), ``mu_critical.png`` (mu vs frequency at the
  critical Mach), ``fig9_flutter_mach_vs_fuel.png``, ``table3.png``.

and ``manifest.json`` (every file's SHA-256), written last; the folder is staged beside ``out_dir`` and
swapped in whole (:mod:`lft_builders.study.output`). Plots use matplotlib's Agg back end (no
display needed). A part the study did not compute is skipped (no empty files).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

__all__ = ["write_report", "summary_text", "table3_text", "certificate_line", "TABLE3_ROWS"]

TABLE3_ROWS = (
    ("fuel state, lb/tank", "fuel_lb_per_tank", "{:g}"),
    ("mass perturbation from FFF, lb", "mass_perturbation_from_fff_lb", "{:.0f}"),
    ("mass perturbation, %", "mass_perturbation_percent", "{:+.1f}"),
    ("damping perturbation, g", "damping_perturbation_g", "{:.3f}"),
    ("stiffness perturbation, %", "stiffness_perturbation_percent", "{:+.0f}"),
    ("Ma_flutter (robust, LFT)", "mach_flutter", "{:.3f}"),
    ("Ma certified bound (mu)", "mach_certified_bound", "{:.4f}"),
    ("Ma reached (verified set)", "mach_reached", "{:.4f}"),
    ("certified gap, % of Ma", "certified_gap_percent", "{:.2f}"),
    ("Ma_flutter p-method (same model)", "p_method_scan_mach", "{:.3f}"),
    ("Ma_flutter p-method (RFA in Mach)", "p_method_mach", "{:.3f}"),
    ("confirmed by p-method", "p_method_agrees", "{}"),
    ("nominal Ma_flutter of the state", "nominal_mach", "{:.3f}"),
    ("range contains nominal", "contains_nominal", "{}"),
    ("inside the Mach fit range", "within_mach_range", "{}"),
)


def certificate_line(res, top=None) -> str:
    """One line on the mu certificate of a robust end: bound, reached value, gap, or why not.

    Parameters
    ----------
    res : RobustFlutterMargin
        One side of a robust row.
    top : float, optional
        Upper end of the model's validity (the Mach fit range): nothing above it is a bound.

    Returns
    -------
    str
    """
    reached = res.point.value if res.point is not None else None
    if reached is not None and top is not None and reached > top + 1e-9:
        return f"no flutter up to the top of the Mach fit range ({top:.2f}); no bound beyond it"
    if not res.certified:
        why = res.message or "no certificate"
        return f"NOT certified ({why}); reached {_fmt(reached, '{:.4f}')} by a verified set"
    bound = res.lower_bound if res.side == "lowest" else res.upper_bound
    gap = abs(reached / bound - 1) * 100 if reached and bound else None
    rel = ">=" if res.side == "lowest" else "<="
    return (f"certified {rel} {bound:.4f} (mu), reached {reached:.4f} (verified destabilising set), "
            f"gap {_fmt(gap, '{:.2f}')} %")


def _fmt(v, f):
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "NO"
    try:
        return f.format(v)
    except (ValueError, TypeError):
        return str(v)


def _cell(c, key, f):
    """A Table-3 cell; a flutter Mach beyond the Mach fit range shows as '> top' (stable there)."""
    v = c.get(key)
    top = c.get("mach_range_upper")
    if (
        key in ("mach_flutter", "p_method_scan_mach", "p_method_mach", "mach_reached")
        and v is not None
        and top is not None
        and v > top + 1e-9
    ):
        return f"> {top:.2f}"
    return _fmt(v, f)


def _present(cols, key):
    return any(c.get(key) is not None for c in cols)


def table3_text(table3: list[dict]) -> str:
    """The published Table 3 layout as text (parameters down, one column per state and side).

    Parameters
    ----------
    table3 : list of dict
        Table-3 columns, as ``StudyResult.to_dict()["table3"]`` (empty: empty string).

    Returns
    -------
    str
    """
    if not table3:
        return ""
    rows = [(lab, key, f) for lab, key, f in TABLE3_ROWS if _present(table3, key)]
    head = ["parameter"] + [f"{c['side']}" for c in table3]
    body = [[lab] + [_cell(c, key, f) for c in table3] for lab, key, f in rows]
    w0 = max(len(r[0]) for r in body + [head])
    w = max(max(len(x) for r in body + [head] for x in r[1:]), 8)
    lines = [f"{head[0]:<{w0}}  " + "  ".join(f"{x:>{w}}" for x in head[1:])]
    lines.append("-" * len(lines[0]))
    lines += [f"{r[0]:<{w0}}  " + "  ".join(f"{x:>{w}}" for x in r[1:]) for r in body]
    return "\n".join(lines)


def summary_text(result) -> str:
    """Readable summary of a :class:`lft_builders.study.runner.StudyResult`.

    Parameters
    ----------
    result : StudyResult
        The study result (its parts that ran are summarised; the others are left out).

    Returns
    -------
    str
    """
    s = result.spec
    aero = getattr(result, "aero", None)
    used = "" if not aero else f", aerodynamics {aero['used']} ({aero['source']})" + (
        f" -- NOT the requested {aero['requested']!r}: see the note below" if aero["fallback"] else "")
    out = [f"mulft study: {s.title}", f"case {s.case}, altitude {s.altitude_m:g} m{used}", ""]
    nm = result.nominal
    if nm is not None:
        out.append(f"Nominal comparison ({nm.state}) -- published Table 1 style")
        out.append(
            f"  {'sel. Mach':>9} {'p-k KEAS':>9} {'p KEAS':>9} {'p-k TAS':>9} {'p TAS':>9} {'diff %':>7}"
        )
        for r in nm.speed_rows:
            out.append(
                f"  {_fmt(r['selected_mach'], '{:.3f}'):>9} {_fmt(r['pk_keas'], '{:.1f}'):>9} "
                f"{_fmt(r['p_keas'], '{:.1f}'):>9} {_fmt(r['pk_tas_mps'], '{:.1f}'):>9} "
                f"{_fmt(r['p_tas_mps'], '{:.1f}'):>9} {_fmt(r['difference_percent'], '{:+.2f}'):>7}"
            )
        if nm.q_rows or nm.mach_rows:
            out.append("Published Table 2 style")
        for r in nm.q_rows:
            out.append(f"  q_flutter {_fmt(r['q_pa'], '{:10.1f}')} Pa  {r['method']}")
        for r in nm.mach_rows:
            out.append(f"  Ma_flutter {_fmt(r['mach'], '{:.4f}')}  {r['method']}")
        ref = [r["mach"] for r in nm.mach_rows if r["method"].startswith("p-method") and r["mach"]]
        lft = [r["mach"] for r in nm.mach_rows if r["method"].startswith("Mach LFT") and r["mach"]]
        if ref and lft and abs(lft[0] / ref[0] - 1) > 0.05:
            out.append(
                f"  WARNING: the Mach-LFT crossing differs from the p-method by "
                f"{100 * (lft[0] / ref[0] - 1):+.1f} %"
            )
        for w in getattr(nm, "warnings", []):
            out.append(f"  WARNING: {w}")
        out.append("")
    if result.robust:
        out.append("Robust match-point flutter Mach -- published Table 3 layout")
        out.append(table3_text(result.table3))
        for r in result.robust:
            for n in r.notes:
                out.append(f"  note ({r.state}): {n}")
            lo, hi = r.lowest, r.highest
            top = None if r.mach_range is None else r.mach_range[1]
            ends = [_cell({"mach_flutter": x.point and x.point.value, "mach_range_upper": top},
                          "mach_flutter", "{:.3f}") for x in (lo, hi)]
            out.append(
                f"  {r.state}: robust range [{ends[0]}, {ends[1]}], nominal "
                f"{_fmt(r.nominal_mach, '{:.3f}')}: "
                f"{'contains nominal' if r.contains_nominal else 'DOES NOT CONTAIN NOMINAL'}; "
                f"worst cases {'confirmed' if r.confirmed else 'NOT CONFIRMED'} by the p-method"
                + ("" if lo.certified else " (lower bound not mu-certified)")
            )
            for x in (lo, hi):
                out.append(f"    {x.side}: {certificate_line(x, top)}")
        out.append("")
    fs = result.fuel_sweep
    if fs is not None:
        out.append("Flutter Mach vs fuel -- published Fig. 9 data (None: stable to the top of the Mach range)")
        out.append(f"  {'fuel lb':>8} {'from FFF':>8} {'state':>5} {'LFT':>7} {'p':>7} {'p-k':>7}")
        for i in range(fs.fuel_lb.size):
            out.append(
                f"  {fs.fuel_lb[i]:8.0f} {fs.mass_perturbation_from_fff_lb[i]:8.0f} {fs.labels[i]:>5} "
                + " ".join(
                    f"{_fmt(None if not np.isfinite(v) else v, '{:.3f}'):>7}"
                    for v in (fs.lft_mach[i], fs.p_method_mach[i], fs.pk_mach[i])
                )
            )
        out.append(
            "  LFT column: one fuel-mass LFT per drain segment in the modes of the segment's full end "
            "(FFF, FEF, FEE); the Table 2-3 Mach LFTs use each state's own modes"
        )
        rows_nom = nm.mach_rows if nm is not None else []
        lft_nom = [r["mach"] for r in rows_nom if r["method"].startswith("Mach LFT")]
        nom_fuel = getattr(s, "nominal_fuel_lb", None)
        if lft_nom and lft_nom[0] and nom_fuel is not None and nom_fuel in list(fs.fuel_lb):
            i = list(fs.fuel_lb).index(nom_fuel)
            if np.isfinite(fs.lft_mach[i]):
                out.append(
                    f"  at the nominal {nom_fuel:g} lb: {fs.lft_mach[i]:.4f} here (4 modes of the "
                    f"{fs.basis_lb[i]:g}-lb state) vs {lft_nom[0]:.4f} in Table 2 (its own 4 modes): "
                    "the difference is the modal truncation of the fixed basis, not the LFT"
                )
        out.append("")
    if getattr(result, "user_model", None) is not None:
        out.append(result.user_model.summary())
        out.append("")
    for n in getattr(result, "notes", []):
        out.append(f"note: {n}")
    if result.timings_s:
        out.append("timings [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in result.timings_s.items()))
    return "\n".join(out)


def _write_csv(path, rows, keys=None):
    if not rows:
        return None
    keys = keys or list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in keys})
    return path


def _table3_png(path, table3):
    import matplotlib.pyplot as plt

    rows = [(lab, key, f) for lab, key, f in TABLE3_ROWS if _present(table3, key)]
    cell = [[_cell(c, key, f) for c in table3] for _, key, f in rows]
    fig, ax = plt.subplots(figsize=(2.2 + 1.3 * len(table3), 0.42 * (len(rows) + 2)))
    ax.axis("off")
    tb = ax.table(
        cellText=cell,
        rowLabels=[r[0] for r in rows],
        colLabels=[f"{c['state']}\n{c['side']}" for c in table3],
        loc="center",
        cellLoc="center",
    )
    tb.auto_set_font_size(False)
    tb.set_fontsize(8)
    tb.scale(1.0, 1.3)
    ax.set_title("Robust match-point flutter Mach (published Table 3 layout)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def write_report(result, out_dir, *, force: bool = False) -> dict:
    """Write ``report.json``, CSV tables and PNG plots of a study into ``out_dir``, atomically.

    The folder is written whole through :func:`lft_builders.study.output.staged_report` (staged
    beside it, ``manifest.json`` last, then swapped in): an error or interrupt leaves a previous
    report untouched, and files of an earlier run never survive next to the new ones.

    Parameters
    ----------
    result : StudyResult
        The study result to write.
    out_dir : str or path-like
        Output folder (created with its parents if missing; a previous mulft report in it is
        replaced whole).
    force : bool
        Also replace a non-empty folder that is not a previous mulft report.

    Returns
    -------
    dict
        ``{"report": path, "csv": [...], "png": [...], "netcdf": path or None}`` of the files
        written (final paths; ``study.nc`` when xarray is installed).
    """
    from lft_builders.study.output import staged_report

    data = result.to_dict()  # before touching the disk: a serialisation error writes nothing
    with staged_report(out_dir, kind="study", force=force) as stage:
        files = stage.final(_write_files(result, data, stage.dir))
    return files


def _write_files(result, data, out: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    rp = out / "report.json"
    rp.write_text(json.dumps(data, indent=2))
    csvs, pngs = [], []

    def add(p):
        if p is not None:
            csvs.append(str(p))

    add(_write_csv(out / "table3.csv", data["table3"]))
    nm = result.nominal
    if nm is not None:
        add(_write_csv(out / "table1_speeds.csv", nm.speed_rows))
        add(_write_csv(out / "table2_q.csv", nm.q_rows))
        add(_write_csv(out / "table2_mach.csv", nm.mach_rows))
        if nm.pk_sweep is not None:
            fig, axes = plt.subplots(2, 1, sharex=True, figsize=(7, 7))
            nm.pk_sweep.plot(axes, x="sweep")
            axes[1].set_xlabel(f"Mach (matched, altitude {result.spec.altitude_m:g} m)")
            fig.suptitle(f"V-g / V-f, p-k Mach sweep, {nm.state}")
            fig.tight_layout()
            fig.savefig(out / "vg_vf.png", dpi=120)
            plt.close(fig)
            pngs.append(str(out / "vg_vf.png"))
    fs = result.fuel_sweep
    if fs is not None:
        d = fs.to_dict()
        rows = [
            {
                k: d[k][i]
                for k in (
                    "fuel_lb_per_tank",
                    "labels",
                    "mass_perturbation_from_fff_lb",
                    "basis_lb_per_tank",
                    "lft_mach",
                    "p_method_mach",
                    "pk_mach",
                )
            }
            for i in range(len(d["labels"]))
        ]
        add(_write_csv(out / "fig9_fuel_sweep.csv", rows))
        fig, ax = plt.subplots(figsize=(7, 4.5))
        fs.plot(ax)
        for c in data["table3"]:
            if c.get("mass_perturbation_from_fff_lb") is not None and c.get("mach_flutter") is not None:
                ax.plot([c["mass_perturbation_from_fff_lb"]], [c["mach_flutter"]], "k*", ms=9)
        ax.set_title("Flutter Mach vs fuel (published Fig. 9); stars: Table-3 robust extremes")
        fig.tight_layout()
        fig.savefig(out / "fig9_flutter_mach_vs_fuel.png", dpi=120)
        plt.close(fig)
        pngs.append(str(out / "fig9_flutter_mach_vs_fuel.png"))
    mu = result.mu_at_critical
    if mu and "mu_upper" in mu:
        rows = [
            {"frequency_hz": f, "omega_rad_s": w, "mu_upper": u, "mu_lower": lo}
            for f, w, u, lo in zip(mu["frequency_hz"], mu["omega_rad_s"], mu["mu_upper"], mu["mu_lower"])
        ]
        add(_write_csv(out / "mu_critical.csv", rows))
        fig, ax = plt.subplots(figsize=(7, 4))
        ax.plot(mu["frequency_hz"], [np.nan if x is None else x for x in mu["mu_upper"]], "-", label="upper")
        ax.plot(mu["frequency_hz"], [np.nan if x is None else x for x in mu["mu_lower"]], "--", label="lower")
        ax.axhline(1.0, color="k", lw=0.6)
        ax.axvline(mu["flutter_omega_rad_s"] / (2 * np.pi), color="r", lw=0.6, label="flutter frequency")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("mu (structural blocks)")
        ax.set_title(f"mu at the critical Mach {mu['mach']:.3f} ({mu['state']})")
        ax.legend(fontsize="small")
        fig.tight_layout()
        fig.savefig(out / "mu_critical.png", dpi=120)
        plt.close(fig)
        pngs.append(str(out / "mu_critical.png"))
    if data["table3"]:
        _table3_png(out / "table3.png", data["table3"])
        pngs.append(str(out / "table3.png"))
    if getattr(result, "user_model", None) is not None:
        f = result.user_model.write(out)
        csvs += f["csv"]
        pngs += f["png"]
    from lft_builders.study.labelled import write_study_netcdf

    netcdf = write_study_netcdf(result, out)  # study.nc, the labelled Dataset (None without xarray)
    return {"report": str(rp), "csv": csvs, "png": pngs, "netcdf": netcdf}
