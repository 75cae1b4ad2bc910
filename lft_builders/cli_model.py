"""Command-line inputs for a user's own model (``mulft flutter --op4 ...``, ``mulft margin --op4 ...``).

:func:`add_model_arguments` adds the flags to a subcommand; :func:`model_from_args` builds the
:class:`~lft_builders.cases.registry.CaseModel` through :mod:`lft_builders.cases.user_model` (the
same code as a study file's ``[model]`` table); :func:`user_margin` is the ``margin`` command on it.

Examples
--------
>>> parse_speeds("30:450:4")
[30.0, 170.0, 310.0, 450.0]
>>> parse_speeds("100, 200,300")
[100.0, 200.0, 300.0]
"""

from __future__ import annotations

import os
import re

import numpy as np

__all__ = ["add_model_arguments", "model_from_args", "parse_speeds", "parse_uncertain", "user_margin", "flutter_lines",
           "user_units_points"]


def parse_uncertain(text: str | None) -> dict:
    """``"mass=5,damping=0.03,stiffness=10,fuel=200"`` -> dict of ranges.

    Parameters
    ----------
    text : str, list of str, or None
        Comma-separated ``name=value`` items (None or empty: no uncertainty); a list (the option
        given several times) is read as one string. A parameter named twice is an error.

    Returns
    -------
    dict
        Parameter name -> range.

    ``mass`` [+- %], ``stiffness`` [+- %], ``fuel`` [+- lb, heavy store], ``damping`` = upper g
    (range [0, g]) or ``lo:hi``.

    >>> parse_uncertain("mass=5%,damping=0:0.03,stiffness=10")
    {'mass': 5.0, 'damping': (0.0, 0.03), 'stiffness': 10.0}
    """
    out = {}
    if isinstance(text, (list, tuple)):
        text = ",".join(t for t in text if t)
    if not text:
        return out
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        if "=" not in item:
            raise ValueError(f"--uncertain: expected name=value, got {item!r}")
        name, val = (s.strip() for s in item.split("=", 1))
        if name not in ("mass", "damping", "stiffness", "fuel"):
            raise ValueError(f"--uncertain: unknown parameter {name!r} (mass, damping, stiffness, fuel)")
        if name in out:
            raise ValueError(f"--uncertain: {name} given twice; give each parameter once")
        try:
            if name == "damping":
                parts = [float(v) for v in val.split(":")]
                rng = (0.0, parts[0]) if len(parts) == 1 else tuple(parts)
                if len(rng) != 2 or not rng[0] < rng[1] or not all(np.isfinite(rng)):
                    raise ValueError
                out[name] = (float(rng[0]), float(rng[1]))
            else:
                v = float(val.rstrip("%").removesuffix("lb").strip())
                if not np.isfinite(v) or v <= 0:
                    raise ValueError
                out[name] = v
        except ValueError:
            raise ValueError(f"--uncertain: bad value for {name}: {val!r}") from None
        lo, hi = out[name] if name == "damping" else (0.0, out[name])
        top = {"damping": 0.5, "mass": 50.0, "stiffness": 50.0}.get(name)  # the study file's limits
        if (name == "damping" and lo < -0.1) or (top is not None and hi > top):
            raise ValueError(f"--uncertain: {name}={val} is out of range "
                             + ("[-0.1, 0.5] (structural damping g)" if name == "damping" else f"(0, {top:g}] %"))
    return out


def parse_speeds(text: str) -> list:
    """``"FROM:TO:N"`` (N equally spaced velocities) or a comma-separated list of velocities.

    Parameters
    ----------
    text : str
        The ``--speeds`` value.

    Raises
    ------
    ValueError
        Unreadable text, fewer than two values.
    """
    try:
        if ":" in text:
            a, b, n = text.split(":")
            vals = np.linspace(float(a), float(b), int(n)).tolist()
        else:
            vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"--speeds: cannot read {text!r} (FROM:TO:N or V1,V2,...)") from None
    if len(vals) < 2:
        raise ValueError(f"--speeds: need at least two velocities, got {text!r}")
    return vals


def add_model_arguments(p) -> None:
    """Add the user-model flags (``--op4``, ``--bdf``, ``--f06``, ``--units``, ...) to a parser.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The subcommand's parser.
    """
    g = p.add_argument_group("your own model (instead of CASE)")
    g.add_argument("--op4", action="append", help="NASTRAN OUTPUT4 file with QHH/QHHL (and MHH, KHH, BHH); repeatable")
    g.add_argument("--bdf", help="bulk-data deck (MKAERO1/2, AERO, FLUTTER, FLFACT cards)")
    g.add_argument("--f06", help="F06: real eigenvalues (modal mass/stiffness) and NASTRAN's FLUTTER SUMMARY")
    g.add_argument("--modal", help="modal matrices file (.npz/.mat/.h5/.csv; see docs/user_models.md)")
    g.add_argument("--aero", help="aerodynamic table file (.npz/.mat/.h5/.csv)")
    g.add_argument("--units", default="m-N-s", help="unit system of the files and flags: m-N-s, mm-N-s, in-lbf-s, ft-lbf-s")
    g.add_argument("--density", type=float, help="air density [units of --units] (default: the FLUTTER card's)")
    g.add_argument("--speeds", help="velocities FROM:TO:N or V1,V2,... [units of --units] (default: the FLUTTER card's)")
    g.add_argument("--refc", type=float, help="reference chord (default: the AERO card's REFC)")
    g.add_argument("--modes", help="1-based mode numbers to keep, e.g. 1,2,3,4,6")
    g.add_argument("--drop-rigid-body", action="store_true", help="drop modes below 0.01 Hz")
    g.add_argument("--drop-aero-free", action="store_true", help="drop modes without aerodynamic force")
    g.add_argument("--flutter-card", type=int, help="FLUTTER card id of the deck (when it has several)")
    g.add_argument("--rfa-k-max", type=float, help="highest k of the rational fit (p-method, LFTs)")
    g.add_argument("--n-lags", type=int, help="Roger lag terms (default 4)")


def model_from_args(args):
    """CaseModel from the user-model flags (relative paths: the current directory).

    Parameters
    ----------
    args : argparse.Namespace
        Parsed flags of :func:`add_model_arguments` (and ``--mach``).
    """
    from lft_builders.cases.user_model import ModelInputError, build_user_model, parse_model_table

    md = {"source": "nastran" if args.op4 else "matrices", "units": args.units}
    if args.op4:
        md["op4"] = list(args.op4)
    for key in ("bdf", "f06", "modal", "aero", "density", "refc", "flutter_card", "rfa_k_max"):
        v = getattr(args, key, None)
        if v is not None:
            md[key] = v
    if getattr(args, "mach", None) is not None:
        md["mach"] = args.mach
    if args.speeds:
        md["speeds"] = parse_speeds(args.speeds)
    if args.modes:
        try:
            md["modes"] = [int(x) for x in args.modes.split(",") if x.strip()]
        except ValueError:
            raise ValueError(f"--modes: expected comma-separated mode numbers, got {args.modes!r}") from None
    if args.drop_rigid_body:
        md["drop_rigid_body"] = True
    if args.drop_aero_free:
        md["drop_aero_free"] = True
    try:
        return build_user_model(parse_model_table(md, os.getcwd(), n_lags=args.n_lags))
    except ModelInputError as exc:  # name the flag, not the study-file key
        raise ValueError(re.sub(r"\[model\] (\w+)", lambda m: "--" + m.group(1).replace("_", "-"), str(exc))
                         .replace("give refc =", "give --refc")) from None


def flutter_lines(res, case) -> list:
    """Extra output lines of ``mulft flutter`` on a user model: flutter mode, NASTRAN, warnings.

    Parameters
    ----------
    res : FlutterResult
        The flutter solution.
    case : CaseModel
        The user model (units, reference, dropped modes in its ``options`` / ``reference``).
    """
    from lft_builders.units import unit_system

    u = unit_system(case.options.get("units", "m-N-s"))
    out = []
    fp = res.flutter
    if fp is not None:
        if u.name != "m-N-s":
            out.append(f"  flutter speed {u.from_si('speed', fp.speed_mps):.6g} {u.label('speed')} ({u.name})")
        if fp.mechanism:
            out.append(f"  flutter mode: {fp.mechanism['label']}")
        ref = case.reference or {}
        if ref.get("flutter_speed_mps"):
            out.append(f"  NASTRAN F06: {ref['flutter_speed_mps']:.2f} m/s, {ref['flutter_frequency_hz']:.4f} Hz "
                       f"(ours {100 * (fp.speed_mps / ref['flutter_speed_mps'] - 1):+.2f} % in speed, "
                       f"{100 * (fp.frequency_hz / ref['flutter_frequency_hz'] - 1):+.2f} % in frequency)")
    for d in case.options.get("dropped_modes", []):
        out.append(f"  dropped mode {d['mode']}: {d['reason']}")
    for w in res.warnings():
        out.append(f"  WARNING: {w}")
    return out


def user_units_points(res, case) -> list:
    """The flutter points' speed, dynamic pressure and density in the model's unit system.

    Parameters
    ----------
    res : FlutterResult
        The flutter solution.
    case : CaseModel
        The user model (its ``options["units"]``).
    """
    from lft_builders.units import unit_system

    u = unit_system(case.options.get("units", "m-N-s"))
    return [{"mode_name": p.mode_name, "units": u.name, "speed": u.from_si("speed", p.speed_mps),
             "speed_unit": u.label("speed"), "q": u.from_si("pressure", p.q_pa), "q_unit": u.label("pressure"),
             "density": u.from_si("density", p.rho_kgm3), "density_unit": u.label("density")}
            for p in res.flutter_points]


def user_margin(case, unc: dict, *, certify: bool, modes=None) -> tuple:
    """``mulft margin`` on a user model: (payload, text lines).

    The robust flutter speed over the structural box of ``unc`` (``mass`` / ``stiffness`` +-
    percent, ``damping`` (lo, hi)) on ``modes`` (1-based), as the study part
    :func:`lft_builders.study.user_parts.user_model_part` computes it (exact LFT certificate when
    the model has a stable start, else a p-k search reported as not certified).

    Parameters
    ----------
    case : CaseModel
        The user model.
    unc : dict
        Parsed ``--uncertain`` values (``mass``, ``stiffness`` [%], ``damping`` (lo, hi)).
    certify : bool
        Try the mu certificate.
    modes : list of int, optional
        1-based modes the parameters act on (None: all).
    """
    from types import SimpleNamespace

    from lft_builders.study.spec import RobustSpec, StudySpec
    from lft_builders.study.user_parts import robust_speed_search

    if not unc:
        raise ValueError("--uncertain: give the structural parameters, e.g. stiffness=5,damping=0:0.02")
    spec = StudySpec(case=case.name)
    spec.robust = RobustSpec(mass_percent=unc.get("mass", 0.0), damping=unc.get("damping"),
                             stiffness_percent=unc.get("stiffness", 0.0), certify=certify, modes=modes)
    from lft_builders.flutter.pk import pk_method

    ctx = SimpleNamespace(spec=spec)
    nom = pk_method(case.modal, case.table, case.speeds_mps, rho_kgm3=case.rho_kgm3, mach=case.mach).flutter
    r = robust_speed_search(ctx, case, case.rho_kgm3)
    r["nominal_speed_mps"] = None if nom is None else nom.speed_mps
    lo, hi = r["lowest"], r["highest"]
    lines = [f"mulft margin: {case.title}",
             f"  nominal p-k flutter {_v(r['nominal_speed_mps'])} m/s"
             + ("" if nom is None else f", {nom.frequency_hz:.4f} Hz"),
             f"  robust flutter speed over {r['box']} ({r['method']})",
             f"  lowest  {_v(lo['speed_mps'])} m/s at {lo['worst_case']}",
             f"  highest {_v(hi['speed_mps'])} m/s at {hi['worst_case']}",
             ("  CERTIFIED: " + lo["certificate"]["statement"] if lo.get("certified")
              else "  not certified: " + r["certification"])]
    return {"case": case.name, "robust": r, "reference": case.reference}, lines


def _v(x):
    return "-" if x is None else f"{x:.2f}"
