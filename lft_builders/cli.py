"""The ``mulft`` command line.

Subcommands (every one takes ``--json`` for machine-readable output)::

    mulft cases                                   # the embedded cases
    mulft flutter CASE --method p|pk|k [--mach M] [--altitude H] [--fuel LB]
    mulft flutter --op4 FILE [--bdf FILE] [--f06 FILE] --method pk [--density RHO] [--speeds A:B:N]
                  [--units in-lbf-s] [--modes 1,2,3]          # your own model (lft_builders.cli_model)
    mulft margin CASE --param q|mach [--uncertain mass=5,damping=0.03,stiffness=10] [--fuel LB]
    mulft margin --op4 FILE --bdf FILE --uncertain stiffness=5,damping=0:0.02 [--robust-modes 3,4]
    mulft study FILE.toml --out DIR               # report.json, CSV tables, PNG plots in DIR
    mulft optimise FILE.toml --out DIR            # flutter-constrained design, Pareto front
    mulft envelope FILE.toml --out DIR            # flight-envelope flutter clearance per mass case
    mulft demo                                    # the typical-section demo

Errors (unknown case, bad study file, missing file, bad values, unusable ``--out``) print one line
naming the problem on stderr and exit with code 2 before anything is computed; a failed
computation exits with 3, a study whose own checks fail with 1, Ctrl-C with 130
(:mod:`lft_builders.cli_errors`). Report folders are written whole, with a checksummed
``manifest.json`` (:mod:`lft_builders.study.output`). Progress bars (tqdm, optional) show on long
loops unless ``--quiet`` is given or stdout is not a terminal.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import mulft
from lft_builders.cli_errors import EXIT_BAD_INPUT, EXIT_CODES_HELP, computing, emit_then_write, run_command
from lft_builders.cli_model import parse_uncertain
from mulft.serialize import json_tree

__all__ = ["main", "build_parser"]


def _json_default(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if hasattr(obj, "to_dict"):
        return obj.to_dict()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _emit(payload: dict, text: str, as_json: bool) -> None:
    if as_json:
        print(json.dumps(json_tree(payload), indent=2, default=_json_default))
    else:
        print(text)


def _progress_enabled(args) -> bool:
    return not getattr(args, "quiet", False) and sys.stdout.isatty()


def _fmt(v, f="{:.4g}"):
    return "-" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f.format(v)


# ------------------------------------------------------------------------------ cases


def _cmd_cases(args) -> int:
    from lft_builders.cases.registry import embedded_cases

    cases = embedded_cases()
    lines = ["embedded cases:"] + [
        f"  {c['name']:<16} {c['description']}"
        + (f"  [options: {', '.join(c['options'])}]" if c["options"] else "")
        for c in cases
    ]
    _emit({"cases": cases}, "\n".join(lines), args.json)
    return 0


def _fuel_cases() -> str:
    from lft_builders.cases.registry import fuel_case_names

    return " / ".join(fuel_case_names())


def _load(args):
    from lft_builders.cases.registry import case_entry, load_case

    if getattr(args, "op4", None) or getattr(args, "modal", None):
        from lft_builders.cli_model import model_from_args

        if args.case:
            raise ValueError(f"give either a case ({args.case!r}) or --op4/--modal, not both")
        return model_from_args(args)
    if not args.case:
        raise ValueError("give an embedded case (see 'mulft cases') or your own model with --op4 / --modal")

    opts = {}
    if getattr(args, "fuel", None) is not None:
        if not case_entry(args.case).has_fuel:
            raise ValueError(f"--fuel applies to the {_fuel_cases()} case only, not {args.case!r}")
        opts["fuel_lb_per_tank"] = args.fuel
    return load_case(args.case, **opts)


def _condition(args, case):
    """(rho, altitude or None) of a command."""
    from lft_builders import atmosphere

    if args.altitude is not None:
        return float(atmosphere.density_kgm3(args.altitude)), float(args.altitude)
    return case.rho_kgm3, case.altitude_m


def _check_mach(case, mach):
    if mach is None:
        return None
    m = float(mach)
    if not np.isfinite(m) or m <= 0 or m >= 1:
        raise ValueError(f"--mach must be in (0, 1), got {mach}")
    tm = case.table.mach
    if tm.size > 1 and not tm[0] - 1e-9 <= m <= tm[-1] + 1e-9:
        raise ValueError(
            f"--mach {m:g} is outside the table's Mach range [{tm[0]:g}, {tm[-1]:g}] of case {case.name!r}"
        )
    return m


# ------------------------------------------------------------------------------ flutter


def _cmd_flutter(args) -> int:
    from lft_builders.flutter import k_method, p_method, pk_method

    case = _load(args)
    rho, alt = _condition(args, case)
    mach = _check_mach(case, args.mach)
    matched = mach is None and case.has_mach and args.method != "k"
    if args.method == "k":
        ma = mach if mach is not None else (case.mach if case.mach is not None else float(case.table.mach[0]))
        tab = case.table.at_mach(ma) if case.table.mach.size > 1 else case.table
        res = k_method(case.modal, tab, rho_kgm3=rho, mach=ma)
        sweep = f"k-method at Mach {_fmt(ma)} (aero), rho {rho:.4g} kg/m^3"
    elif matched:
        altitude = 0.0 if alt is None else alt
        machs = case.machs
        if args.method == "pk":
            res = pk_method(case.modal, case.table, machs=machs, altitude_m=altitude)
        else:
            res = p_method(case.modal, case.rfa(), machs=machs, altitude_m=altitude)
        sweep = f"matched Mach sweep {machs[0]:.3g}-{machs[-1]:.3g} at altitude {altitude:g} m"
    else:
        ma = mach if mach is not None else case.mach
        if case.table.mach.size > 1:
            ma = float(case.table.mach[0]) if ma is None else ma
            tab, rfa = case.table.at_mach(ma), case.rfa().at_mach(ma)
        else:
            tab, rfa = case.table, case.rfa()
        if args.method == "pk":
            res = pk_method(case.modal, tab, case.speeds_mps, rho_kgm3=rho, mach=ma)
        else:
            res = p_method(case.modal, rfa, case.speeds_mps, rho_kgm3=rho, mach=ma)
        sweep = (
            f"speed sweep {case.speeds_mps[0]:g}-{case.speeds_mps[-1]:g} m/s at rho {rho:.4g} kg/m^3, "
            f"aero Mach {_fmt(ma)}"
        )
    pts = [p.to_dict() for p in res.flutter_points]
    dv = [p.to_dict() for p in res.divergence_points]
    payload = {
        "case": case.name,
        "method": args.method,
        "sweep": sweep,
        "flutter_points": pts,
        "divergence_points": dv,
        "unstable_at_start": [res.mode_names[i] for i in res.unstable_at_start],
        "reference": case.reference,
    }
    payload["aero_source"] = case.table.source  # the aerodynamics actually used
    lines = [f"mulft flutter: {case.title}", f"  {args.method} method, {sweep}",
             f"  aerodynamics: {case.table.source}"]
    if not pts and not dv:
        lines.append("  no flutter or divergence point in the sweep")
    if pts or dv:
        lines.append(
            f"  {'kind':<10} {'mode':<16} {'TAS m/s':>9} {'KEAS kt':>9} {'Mach':>7} {'q Pa':>10} "
            f"{'f Hz':>8} {'k':>7}"
        )
    for p in pts + dv:
        lines.append(
            f"  {p['kind']:<10} {p['mode_name']:<16} {_fmt(p['speed_mps'], '{:9.2f}')} "
            f"{_fmt(p['eas_mps'] and p['eas_mps'] / 0.514444, '{:9.1f}')} {_fmt(p['mach'], '{:7.4f}')} "
            f"{_fmt(p['q_pa'], '{:10.1f}')} {_fmt(p['frequency_hz'], '{:8.4f}')} {_fmt(p['k'], '{:7.4f}')}"
        )
    if res.unstable_at_start:
        lines.append(f"  unstable at the first sweep point: {payload['unstable_at_start']}")
    ref = case.reference
    payload["warnings"] = res.warnings()
    if case.name == "user":
        from lft_builders.cli_model import flutter_lines, user_units_points

        lines += flutter_lines(res, case)
        payload["model"] = case.to_dict()
        payload["flutter_points_in_user_units"] = user_units_points(res, case)
    else:
        lines += [f"  WARNING: {w}" for w in res.warnings()]
    if case.name != "user" and "flutter_speed_mps" in ref:
        lines.append(
            f"  reference: {ref['flutter_speed_mps']:.1f} m/s, {ref.get('flutter_frequency_hz', 0):.3f} Hz"
            f" ({ref['source']})"
        )
    _emit(payload, "\n".join(lines), args.json)
    return 0


# ------------------------------------------------------------------------------ margin


def _cmd_margin(args) -> int:
    from lft_builders.robust.lfts import dynamic_pressure_lft
    from lft_builders.robust.nominal import nominal_margin
    from lft_builders.robust.margin import robust_flutter_margin
    from lft_builders.study.context import StudyContext, structural_parameters
    from lft_builders.study.spec import RobustSpec, StudySpec

    case = _load(args)
    unc = parse_uncertain(args.uncertain)
    if case.name == "user":
        from lft_builders.cli_model import user_margin

        modes = [int(x) for x in args.robust_modes.split(",")] if args.robust_modes else None
        payload, lines = user_margin(case, unc, certify=args.certify, modes=modes)
        _emit(payload, "\n".join(lines), args.json)
        return 0
    if "fuel" in unc and not case.has_fuel:
        raise ValueError(f"--uncertain fuel=... applies to the {_fuel_cases()} case only (use mass=<percent>)")
    if "mass" in unc and case.has_fuel:
        raise ValueError(f"--uncertain mass=... : the {case.name} case takes fuel=<lb> instead")
    rho, alt = _condition(args, case)
    spec = StudySpec(case=case.name, altitude_m=0.0 if alt is None else alt)
    spec.robust = RobustSpec(
        fuel_lb=[case.fuel_lb] if case.has_fuel else [],
        fuel_uncertainty_lb=unc.get("fuel", 0.0),
        mass_percent=unc.get("mass", 0.0),
        damping=unc.get("damping"),
        stiffness_percent=unc.get("stiffness", 0.0),
    )
    ctx = StudyContext(spec)
    ctx.add_case(case)
    structural, notes = structural_parameters(spec.robust, case, case.fuel_lb) if unc else ([], [])
    mach = _check_mach(case, args.mach)
    if args.param == "mach":
        if not case.has_mach:
            raise ValueError(f"case {case.name!r} has no Mach axis; use --param q")
        if alt is None:
            raise ValueError(f"case {case.name!r} has no altitude; give --altitude for a Mach margin")
        flt = ctx.mach_lft(case, structural)
        start = ctx.mach_range(case)[0]
        unit = ""
    else:
        from lft_builders.flutter import p_method

        ma = mach if mach is not None else (case.mach if case.mach is not None else float(case.table.mach[0]))
        rfa = case.rfa().at_mach(ma) if case.rfa().coefficients.shape[0] > 1 else case.rfa()
        pp = p_method(case.modal, rfa, case.speeds_mps, rho_kgm3=rho, mach=ma)
        if pp.flutter is None:
            raise ValueError(
                f"case {case.name!r}: no p-method flutter point in "
                f"{case.speeds_mps[0]:g}-{case.speeds_mps[-1]:g} m/s to fix the speed of the q-LFT"
            )
        V, qf = pp.flutter.speed_mps, pp.flutter.q_pa
        flt = dynamic_pressure_lft(
            case.modal,
            rfa,
            speed_mps=V,
            q_pa=0.5 * qf,
            q_range_pa=(0.05 * qf, 2 * qf),
            mach=ma,
            structural=structural,
        )
        start = 0.05 * qf
        unit = " Pa"
    nom = nominal_margin(flt, start=start)
    payload = {
        "case": case.name,
        "param": args.param,
        "lft": flt.to_dict(),
        "nominal": nom.to_dict(),
        "robust": None,
        "notes": notes,
        "aero_source": case.table.source,  # the aerodynamics actually used
    }
    lines = [
        f"mulft margin: {case.title}",
        f"  flight parameter {args.param}, LFT blocks "
        f"{flt.repetition_after} (exact crossings, no frequency grid)",
    ]
    pt = nom.point
    lines.append(
        f"  nominal flutter: {args.param} = {_fmt(pt and pt.value, '{:.6g}')}{unit}"
        + (
            ""
            if pt is None
            else f"  (TAS {pt.tas_mps:.2f} m/s, KEAS {pt.keas:.1f}, "
            f"q {pt.q_pa:.1f} Pa, {pt.frequency_hz:.3f} Hz, {pt.mode}, "
            f"verified {pt.verified})"
        )
    )
    if structural:
        lowest = robust_flutter_margin(flt, side="lowest", start=start, certify=args.certify, xtol=0.75)
        highest = robust_flutter_margin(flt, side="highest", start=start, certify=False, xtol=0.75)
        payload["robust"] = {"lowest": lowest.to_dict(), "highest": highest.to_dict()}
        for side, r in (("lowest", lowest), ("highest", highest)):
            v = r.point.value if r.point is not None else None
            lines.append(
                f"  robust {side:<7}: {args.param} = {_fmt(v, '{:.6g}')}{unit} at "
                + ", ".join(f"{k} = {val:g}" for k, val in r.worst_case.items())
                + f"; p-method {_fmt(r.p_method and r.p_method.value, '{:.6g}')} "
                f"({'confirmed' if r.p_method_agrees else 'NOT confirmed'})"
                + (f", certified lower bound {r.lower_bound:.6g}" if r.certified else "")
            )
    for n in notes:
        lines.append(f"  note: {n}")
    _emit(payload, "\n".join(lines), args.json)
    return 0


# ------------------------------------------------------------------------------ study / demo


def _cmd_study(args) -> int:
    from lft_builders.cli_errors import EXIT_CHECKS_FAILED
    from lft_builders.study.launch import run_from_args
    from lft_builders.study.output import check_destination
    from lft_builders.study.report import write_report
    from lft_builders.study.spec import load_study, load_toml

    data = load_toml(args.file)
    if "gust" in data:  # gust-response studies have their own runner
        from lft_builders.gust.study import run_gust_study_cli

        return run_gust_study_cli(data, args)
    if args.out is None:
        raise ValueError("--out DIR is required for this study")
    check_destination(args.out, force=args.force, keep=[args.file])  # before computing
    if isinstance(data.get("study"), dict) and data["study"].get("case") == "transonic-wing":  # k-method / mu-k study on tabulated aero
        from lft_builders.transonic.study import (run_transonic_study, summary, validate_transonic_study,
                                                  write_transonic_report)

        validate_transonic_study(data, source=Path(args.file).name)  # before computing
        with computing("transonic study"):
            rep = run_transonic_study(data, None)
        emit_then_write(lambda: write_transonic_report(rep, args.out, force=args.force), rep, summary(rep),
                        _emit, args.json)
        return 0
    spec = load_study(args.file)  # validated before any computation
    with computing("study"):
        res, landed = run_from_args(spec, args)  # --workers / --scheduler / --resume / --verbose
    payload = {
        "report": None,
        "table3": res.table3,
        "checks": res.checks(),
        "ok": res.ok,
        "timings_s": res.timings_s,
        "fuel_sweep": None if res.fuel_sweep is None else res.fuel_sweep.to_dict(),
        "aero": res.aero,  # the aerodynamic method actually used
        "notes": list(res.notes),
    }
    emit_then_write(lambda: landed(write_report(res, args.out, force=args.force)), payload, res.summary(),
                    _emit, args.json)
    return 0 if res.ok else EXIT_CHECKS_FAILED


def _cmd_optimise(args) -> int:
    from lft_builders.design.cli import run_cli

    return run_cli(args, _emit)


def _cmd_demo(args) -> int:
    from lft_builders.study.demo import run_demo

    payload, text = run_demo()
    _emit(payload, text, args.json)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The ``mulft`` argument parser with its subcommands (cases, flutter, margin, study, ...).

    Returns
    -------
    argparse.ArgumentParser
    """
    p = argparse.ArgumentParser(
        prog="mulft",
        description="Robust flutter analysis: mu on LFT models, aeroelastic LFT builders.",
        epilog=EXIT_CODES_HELP,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"mulft {mulft.__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    def common(sp):
        sp.add_argument("--json", action="store_true", help="machine-readable output")
        sp.add_argument("--quiet", action="store_true", help="no progress bars")
        sp.add_argument("--traceback", action="store_true", help=argparse.SUPPRESS)

    c = sub.add_parser("cases", help="list the embedded cases")
    common(c)
    c.set_defaults(func=_cmd_cases)

    from lft_builders.cli_model import add_model_arguments
    from lft_builders.design.cli import add_optimise_arguments
    from lft_builders.study.output import add_force_argument

    f = sub.add_parser("flutter", help="classical flutter points (p, p-k or k method) of a case")
    f.add_argument("case", nargs="?", help="embedded case (see 'mulft cases'), or your model's --op4 ...")
    f.add_argument("--method", choices=("p", "pk", "k"), default="pk")
    f.add_argument(
        "--mach",
        type=float,
        help="aerodynamic Mach (speed sweep at fixed Mach); default: "
        "matched Mach sweep when the case has a Mach axis",
    )
    f.add_argument("--altitude", type=float, help="ISA altitude [m] (default: the case's condition)")
    f.add_argument("--fuel", type=float, help="heavy-store: fuel per tank [lb]")
    add_model_arguments(f)
    common(f)
    f.set_defaults(func=_cmd_flutter)

    m = sub.add_parser("margin", help="exact nominal and robust flutter margins from an LFT")
    m.add_argument("case", nargs="?", help="embedded case, or your model's --op4 ...")
    m.add_argument("--param", choices=("q", "mach"), default="mach", help="flight parameter of the LFT")
    m.add_argument("--uncertain", action="append",
                   help="e.g. mass=5,damping=0.03,stiffness=10 (heavy-store: fuel=200); may be repeated")
    m.add_argument("--mach", type=float, help="aerodynamic Mach of a q margin")
    m.add_argument("--altitude", type=float, help="ISA altitude [m]")
    m.add_argument("--fuel", type=float, help="heavy-store: fuel per tank [lb]")
    m.add_argument("--certify", action="store_true", help="mu-certify the robust lower bound (slow)")
    m.add_argument("--robust-modes", help="your model: 1-based modes the uncertain parameters act on, e.g. 3,4")
    add_model_arguments(m)
    common(m)
    m.set_defaults(func=_cmd_margin)

    s = sub.add_parser("study", help="run a study file: report.json, CSV tables, PNG plots",
                       epilog=EXIT_CODES_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    s.add_argument("file", help="study file (TOML), e.g. examples/heavy_store.toml")
    s.add_argument("--out", help="output directory (gust studies: default <file>_report)")
    add_force_argument(s)
    from lft_builders.study.launch import add_execution_arguments

    add_execution_arguments(s)
    common(s)
    s.set_defaults(func=_cmd_study)

    o = sub.add_parser("optimise", help="flutter-constrained design optimisation: front, chosen design",
                       epilog=EXIT_CODES_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    o.add_argument("file", help="optimisation file (TOML), e.g. examples/hale_flutter.toml")
    o.add_argument("--out", required=True, help="output directory")
    add_optimise_arguments(o)  # --force, --workers, --scheduler
    common(o)
    o.set_defaults(func=_cmd_optimise)

    d = sub.add_parser("demo", help="run the embedded default job (typical-section robust flutter)")
    common(d)
    d.set_defaults(func=_cmd_demo)

    from lft_builders.envelope.command import add_parser as add_envelope_parser
    add_envelope_parser(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the ``mulft`` command line.

    Parameters
    ----------
    argv : list of str, optional
        Arguments without the program name (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status (:mod:`lft_builders.cli_errors`): 0 success, 1 the run's own checks failed,
        2 bad input or usage (also: no command), 3 the computation failed, 130 interrupted; the
        error is printed to stderr in one line.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        print("mulft: error: no command given", file=sys.stderr)
        return EXIT_BAD_INPUT
    return run_command(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
