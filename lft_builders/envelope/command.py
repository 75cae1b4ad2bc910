"""``mulft envelope FILE.toml --out DIR``: flutter clearance of a flight envelope.

The file (TOML) holds::

    [case]          name = "flying-wing" (an embedded case), options (aero, n_elastic, ...)
    [envelope]      vd_eas_mps (or vd_keas), md_mach, altitude_min_m, altitude_max_m
                    (or polygon = [[x, h], ...] with polygon_x = "eas_mps" | "mach"), factor
    [solution]      method = "pk" | "p", altitudes_m (default: enlarged band in n_altitudes steps),
                    machs, eas_min_mps, eas_max_mps, eas_step_mps, rigid_share
    [mass_cases]    cases = ["M1", ...]   (case option mass_case; omit for a single case)
    [robust]        enabled, altitudes_m (default: the altitude lines), stiffness_percent, damping_g = [lo, hi],
                    mach_range = [lo, hi], certify, cases, max_time_s (time budget per line: search and mu certificate)

Writes ``report.json``, ``margins.csv`` (one row per line and mass case), ``table.csv`` (one row per
mass case), ``clearance.png`` (the boundary over the enlarged envelope with the robust band) into
``--out``; ``--json`` prints the report. Every error names the file and key.
"""

from __future__ import annotations

import csv
import json
import time
import tomllib
from pathlib import Path

import numpy as np

__all__ = ["add_parser", "run", "load_envelope_study", "run_envelope_study"]

_TOP = {"title", "case", "envelope", "solution", "mass_cases", "robust"}
_SOLUTION = {"method", "altitudes_m", "n_altitudes", "machs", "eas_min_mps", "eas_max_mps", "eas_step_mps",
             "rigid_share"}
_ROBUST = {"enabled", "altitudes_m", "stiffness_percent", "damping_g", "mach_range", "certify", "cases",
           "n_lags", "max_time_s"}


def add_parser(subparsers):
    """Register ``envelope`` on an argparse subparsers object.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        The ``add_subparsers()`` object of the ``mulft`` parser.
    """
    import argparse

    e = subparsers.add_parser("envelope", help="flight-envelope flutter clearance (BFF-aware), per mass case")
    e.add_argument("file", help="envelope file (TOML), e.g. examples/flying_wing_envelope.toml")
    from lft_builders.cli_errors import EXIT_CODES_HELP
    from lft_builders.study.output import add_force_argument

    e.epilog, e.formatter_class = EXIT_CODES_HELP, argparse.RawDescriptionHelpFormatter
    e.add_argument("--out", help="output directory (report.json, margins.csv, table.csv, clearance.png)")
    add_force_argument(e)
    e.add_argument("--json", action="store_true", help="machine-readable output")
    e.add_argument("--quiet", action="store_true", help="no progress output")
    e.add_argument("--traceback", action="store_true", help=argparse.SUPPRESS)
    e.set_defaults(func=run)
    return e


def _check_keys(d, allowed, where):
    if not isinstance(d, dict):
        raise ValueError(f"{where} must be a table")
    bad = sorted(set(d) - allowed)
    if bad:
        raise KeyError(f"{where}: unknown key(s) {bad}; allowed {sorted(allowed)}")


def load_envelope_study(path) -> dict:
    """Read and check an envelope file; returns its tables (raises naming file and key).

    Parameters
    ----------
    path : str or Path
        The envelope file (TOML), e.g. ``examples/flying_wing_envelope.toml``.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"envelope file {path} not found")
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:  # a binary file, or text not in UTF-8
        raise ValueError(f"{path}: not a TOML text file (not UTF-8 at byte {exc.start})") from None
    from lft_builders.study.values import StudyFileError, refuse_non_finite

    try:
        refuse_non_finite(data)
    except StudyFileError as exc:
        raise StudyFileError(f"{path}: {exc}") from None
    _check_keys(data, _TOP, str(path))
    for key in ("case", "envelope"):
        if key not in data:
            raise KeyError(f"{path}: missing [{key}] table")
    if "name" not in data["case"]:
        raise KeyError(f"{path} [case]: missing key 'name'")
    _check_keys(data.get("solution", {}), _SOLUTION, f"{path} [solution]")
    _check_keys(data.get("robust", {}), _ROBUST, f"{path} [robust]")
    _check_keys(data.get("mass_cases", {}), {"cases"}, f"{path} [mass_cases]")
    data["_path"] = str(path)
    return data


def _lines(sol, env, where):
    if "altitudes_m" in sol:
        alts = [float(h) for h in sol["altitudes_m"]]
    else:
        n = int(sol.get("n_altitudes", 7))
        if n < 2:
            raise ValueError(f"{where} [solution] n_altitudes must be >= 2, got {n}")
        alts = list(np.linspace(env.enlarged_altitude_min_m(), env.altitude_max_m, n))
    machs = [float(m) for m in sol.get("machs", [])]
    lo, hi, st = (float(sol.get(k, d)) for k, d in (("eas_min_mps", 40.0), ("eas_max_mps", 320.0),
                                                     ("eas_step_mps", 5.0)))
    if not 0 < lo < hi or st <= 0:
        raise ValueError(f"{where} [solution]: need 0 < eas_min_mps < eas_max_mps and eas_step_mps > 0")
    return alts, machs, np.arange(lo, hi + 0.5 * st, st)


def run_envelope_study(data: dict, progress=None):
    """Run a loaded envelope file; returns ``(ClearanceReport, timings)``.

    Parameters
    ----------
    data : dict
        The tables of :func:`load_envelope_study`.
    progress : callable, optional
        ``progress(message)`` after each mass case.
    """
    from lft_builders.cases.registry import load_case
    from lft_builders.aero.rfa import fit_roger
    from lft_builders.envelope.clearance import ClearanceReport, clear_mass_case
    from lft_builders.envelope.envelope import FlightEnvelope
    from lft_builders.envelope.robust import robust_band, structural_parameters

    where = data.get("_path", "envelope file")
    env = FlightEnvelope.from_dict(data["envelope"], where=f"{where} [envelope]")
    sol = data.get("solution", {})
    rob = data.get("robust", {})
    alts, machs, eas = _lines(sol, env, where)
    method = sol.get("method", "pk")
    if method not in ("pk", "p"):
        raise ValueError(f"{where} [solution] method must be 'pk' or 'p', got {method!r}")
    opts = {k: v for k, v in data["case"].items() if k != "name"}
    names = data.get("mass_cases", {}).get("cases", [None])
    cases, timing = [], {}
    for mc in names:
        t0 = time.perf_counter()
        kw = dict(opts) if mc is None else {**opts, "mass_case": mc}
        case = load_case(data["case"]["name"], **kw)
        need_rfa = method == "p" or (rob.get("enabled", False) and (mc in rob.get("cases", names)))
        rfa = fit_roger(case.table, n_lags=int(rob.get("n_lags", 2))) if need_rfa else None
        band = None
        if rob.get("enabled", False) and mc in rob.get("cases", names):
            sp = structural_parameters(case.modal, stiffness_percent=rob.get("stiffness_percent", 5.0),
                                       damping_g=rob.get("damping_g"))
            band = robust_band(case.modal, rfa, [float(h) for h in rob.get("altitudes_m", alts)],
                               mach_range=tuple(rob.get("mach_range", (0.25, 0.9))), structural=sp,
                               certify=bool(rob.get("certify", True)),
                               max_time_s=float(rob.get("max_time_s", 60.0)))
        label = case.options.get("label", "") if isinstance(case.options, dict) else ""
        cases.append(clear_mass_case(mc or case.name, case.modal, case.table, env, altitudes_m=alts,
                                     machs=machs, eas_mps=eas, label=label or case.title, method=method,
                                     rfa=rfa, rigid_share=float(sol.get("rigid_share", 0.2)), robust=band))
        timing[mc or case.name] = time.perf_counter() - t0
        if progress:
            progress(f"{mc or case.name}: {timing[mc or case.name]:.1f} s")
    return ClearanceReport(env, cases), timing


def _write(report, timing, out_dir, title: str, force: bool = False):
    from lft_builders.study.output import staged_report

    with staged_report(out_dir, kind="envelope", force=force) as stage:
        _write_files(report, timing, stage.dir, title)


def _write_files(report, timing, out: Path, title: str):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    payload = {"title": title, **report.to_dict(), "time_s": timing}
    (out / "report.json").write_text(json.dumps(_clean(payload), indent=1, default=_default))
    report.write_csv(out / "margins.csv")
    rows = report.table()
    with open(out / "table.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    fig, ax = plt.subplots(figsize=(9, 6.5))
    report.plot(ax)
    fig.tight_layout()
    fig.savefig(out / "clearance.png", dpi=130)
    plt.close(fig)


def _default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if hasattr(o, "to_dict"):
        return o.to_dict()
    return str(o)


def _clean(x):
    if isinstance(x, float) and not np.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


def run(args) -> int:
    """Run ``mulft envelope`` from parsed arguments; returns the exit code (0 pass or fail).

    Parameters
    ----------
    args : argparse.Namespace
        ``file``, ``out``, ``json``, ``quiet`` of the ``envelope`` subcommand.
    """
    import sys

    from lft_builders.study.output import check_destination

    data = load_envelope_study(args.file)
    force = getattr(args, "force", False)
    if args.out:
        check_destination(args.out, force=force, keep=[args.file])  # before computing
    say = None if (args.quiet or args.json) else (lambda s: print(s, file=sys.stderr))
    report, timing = run_envelope_study(data, progress=say)  # validates the tables as it goes: bad input -> 2
    title = data.get("title", Path(args.file).stem)
    if args.json:
        print(json.dumps(_clean({"title": title, **report.to_dict(), "time_s": timing}), indent=1,
                         default=_default))
    else:
        print(title)
        print(report.text())
    if args.out:
        from lft_builders.cli_errors import ComputationError

        try:
            _write(report, timing, args.out, title, force)
        except Exception as exc:  # the summary is already printed
            raise ComputationError(f"writing the report failed: {type(exc).__name__}: {exc}") from exc
        if not args.json:
            print(f"report written to {args.out} (report.json, margins.csv, table.csv, clearance.png, "
                  "manifest.json)")
    return 0
