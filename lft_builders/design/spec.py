"""Optimisation study files (TOML): wing, motors, design variables, flutter, cruise, optimisers.

Layout (see ``examples/hale_flutter.toml``)::

    [wing]          BeamWing on a rectangular / trapezoidal planform: semi_span_m, root_chord_m,
                    tip_chord_m, sweep_le_deg, mass_per_length_kgpm, pitch_inertia_kgm, ei_nm2,
                    gj_nm2, elastic_axis_chord_fraction, cg_chord_fraction, n_elements
    [[motor]]       y_m, mass_kg, x_offset_m, y_offset_m, z_offset_m, inertia_roll_kgm2,
                    inertia_pitch_kgm2, name
    [ply]           modulus_pa, density_kgm3, spar_depth_m
    [design]        segments, n_basis, and [[design.variable]] tables: kind, index, lower, upper,
                    baseline (default: 1 for ei_scale, the motor's value otherwise)
    [flutter]       rho_kgm3, speed_required_mps, speed_margin, speed_max_mps, n_k, n_strips, theodorsen, damping_g
    [cruise]        the CruiseModel fields, and x_cg0_m
    [optimise]      population, generations, seed, slsqp_maxiter, slsqp_starts
    [recheck]       n_modes, n_speeds, n_strips (the independent p-k re-check)
    [robust]        enabled, stiffness_percent, mass_percent, n_modes, n_lags, start_fraction,
                    top_fraction, max_pieces, dg_scalings, pk_rtol, n_strips, max_designs (the mu-certified
                    flutter speed of :mod:`lft_builders.design.robust`; default on, +-5 % stiffness)

Examples
--------
>>> spec = parse_optimisation({"wing": {"semi_span_m": 6.0, "root_chord_m": 1.8, "mass_per_length_kgpm": 35.0,
...     "pitch_inertia_kgm": 8.6, "ei_nm2": 9.8e6, "gj_nm2": 9.9e5, "n_elements": 8},
...     "design": {"segments": 2, "variable": [{"kind": "ei_scale", "index": 0, "lower": 1, "upper": 2}]},
...     "flutter": {"rho_kgm3": 1.225, "speed_required_mps": 120.0, "speed_max_mps": 250.0},
...     "cruise": {"mass0_kg": 2000.0, "speed0_mps": 100.0, "rho_kgm3": 1.225, "area_m2": 20.0,
...                "aspect_ratio": 8.0}})
>>> spec.design.n, spec.problem.v_req
(1, 120.0)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from lft_builders.design.flutter import FlutterConstraint
from lft_builders.design.objectives import CruiseModel
from lft_builders.design.problem import DesignProblem
from lft_builders.design.robust import RobustSpeedSettings
from lft_builders.design.variables import BeamDesign, DesignVariable, PlyModel
from lft_builders.structure.beam import BeamWing
from lft_builders.structure.planform import PointMass, WingPlanform

__all__ = ["OptimisationSpec", "parse_optimisation", "load_optimisation"]

_PLANFORM = ("semi_span_m", "root_chord_m", "tip_chord_m", "sweep_le_deg", "x_le_root_m")
_WING = ("mass_per_length_kgpm", "pitch_inertia_kgm", "ei_nm2", "gj_nm2", "elastic_axis_chord_fraction",
         "cg_chord_fraction", "n_elements", "damping_g")
_FLUTTER = ("rho_kgm3", "speed_required_mps", "speed_margin", "speed_max_mps", "speed_min_mps", "n_k", "n_strips",
            "theodorsen", "damping_g")
_OPT = {"population": 40, "generations": 25, "seed": 1, "slsqp_maxiter": 60, "slsqp_starts": 6}
_RECHECK = {"n_modes": 6, "n_speeds": 25, "n_strips": 40}


@dataclass
class OptimisationSpec:
    """A parsed optimisation study.

    Attributes
    ----------
    design : BeamDesign
    problem : DesignProblem
    optimise, recheck : dict
        Settings (defaults filled in).
    robust : RobustSpeedSettings
        The certified flutter speed's box and settings.
    robust_max_designs : int
        Front designs (in order of increasing power) certified until one meets the requirement.
    source : str
        File name (or ``"<dict>"``).
    raw : dict
    """

    design: BeamDesign
    problem: DesignProblem
    optimise: dict
    recheck: dict
    robust: RobustSpeedSettings = field(default_factory=RobustSpeedSettings)
    robust_max_designs: int = 3
    source: str = "<dict>"
    raw: dict = field(default_factory=dict, repr=False)


def _table(data, key, src, required=True):
    t = data.get(key)
    if t is None:
        if required:
            raise KeyError(f"{src}: missing table [{key}]")
        return {}
    if not isinstance(t, dict):
        raise TypeError(f"{src}: [{key}] must be a table")
    return t


def _known(t, allowed, where, src):
    bad = sorted(set(t) - set(allowed))
    if bad:
        raise KeyError(f"{src}: unknown key(s) {bad} in [{where}]; allowed: {sorted(allowed)}")


def _settings(t, defaults, where, src):
    _known(t, defaults, where, src)
    out = dict(defaults)
    out.update(t)
    return out


def parse_optimisation(data: dict, source: str = "<dict>") -> OptimisationSpec:
    """Build an :class:`OptimisationSpec` from a parsed TOML dictionary.

    Parameters
    ----------
    data : dict
        The file's content.
    source : str
        Name used in error messages.

    Returns
    -------
    OptimisationSpec

    Raises
    ------
    KeyError, TypeError, ValueError
        Missing or unknown keys, wrong types or values (the message names the file and the key).
    """
    src = source
    _known(data, ("wing", "motor", "ply", "design", "flutter", "cruise", "optimise", "recheck", "robust", "title"), "top level", src)
    w = _table(data, "wing", src)
    _known(w, _PLANFORM + _WING, "wing", src)
    try:
        pf = WingPlanform(**{k: w[k] for k in _PLANFORM if k in w})
        wing = BeamWing(planform=pf, **{k: w[k] for k in _WING if k in w})
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{src}: [wing]: {exc}") from None
    motors = []
    for i, m in enumerate(data.get("motor", [])):
        try:
            motors.append(PointMass(**{"name": f"motor {i}", **m}))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{src}: [[motor]] #{i}: {exc}") from None
    ply_t = _table(data, "ply", src, required=False)
    try:
        ply = PlyModel(**ply_t)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{src}: [ply]: {exc}") from None
    dt = _table(data, "design", src)
    _known(dt, ("segments", "n_basis", "variable"), "design", src)
    variables = []
    for i, v in enumerate(dt.get("variable", [])):
        _known(v, ("kind", "index", "lower", "upper", "baseline"), f"design.variable #{i}", src)
        try:
            kind, idx = v["kind"], int(v.get("index", 0))
            if "baseline" in v:
                base = v["baseline"]
            elif kind == "ei_scale":
                base = 1.0
            else:
                attr = {"motor_x": "x_offset_m", "motor_y": "y_m", "motor_mass": "mass_kg"}[kind]
                base = getattr(motors[idx], attr)
            variables.append(DesignVariable(kind, idx, v["lower"], v["upper"], base))
        except (KeyError, IndexError, TypeError, ValueError) as exc:
            raise ValueError(f"{src}: [[design.variable]] #{i}: {exc!r}") from None
    if not variables:
        raise ValueError(f"{src}: [design] needs at least one [[design.variable]]")
    for key in ("segments", "n_basis"):
        if key in dt and (isinstance(dt[key], bool) or not isinstance(dt[key], int)):
            raise ValueError(f"{src}: [design] {key}: expected an integer, got {dt[key]!r}")
    try:
        design = BeamDesign(wing, variables, segments=dt.get("segments", 4), motors=motors, ply=ply,
                            n_basis=dt.get("n_basis", 8))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{src}: [design]: {exc}") from None
    ft = _table(data, "flutter", src)
    _known(ft, _FLUTTER, "flutter", src)
    for key in ("rho_kgm3", "speed_required_mps", "speed_max_mps"):
        if key not in ft:
            raise KeyError(f"{src}: [flutter] needs {key}")
    ct = dict(_table(data, "cruise", src))
    x_cg0 = ct.pop("x_cg0_m", 0.0)
    try:
        flutter = FlutterConstraint(design, **{k: ft[k] for k in _FLUTTER if k in ft and k not in ("speed_required_mps", "speed_margin")})
        cruise = CruiseModel(**ct)
        problem = DesignProblem(design, flutter, cruise, speed_required_mps=ft["speed_required_mps"],
                                x_cg0_m=x_cg0, speed_margin=ft.get("speed_margin", 0.0))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{src}: [flutter]/[cruise]: {exc}") from None
    rt = dict(_table(data, "robust", src, required=False))
    _known(rt, tuple(RobustSpeedSettings().to_dict()) + ("max_designs",), "robust", src)
    max_designs = rt.pop("max_designs", 3)
    if isinstance(max_designs, bool) or not isinstance(max_designs, int) or not 1 <= max_designs <= 50:
        raise ValueError(f"{src}: [robust] max_designs must be an integer in [1, 50], got {max_designs!r}")
    try:
        robust = RobustSpeedSettings(**rt)
    except ValueError as exc:
        raise ValueError(f"{src}: {exc}") from None
    return OptimisationSpec(design, problem, _settings(_table(data, "optimise", src, False), _OPT, "optimise", src),
                            _settings(_table(data, "recheck", src, False), _RECHECK, "recheck", src), robust,
                            max_designs, src, data)


def load_optimisation(path) -> OptimisationSpec:
    """Read and parse an optimisation study file (TOML).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    OptimisationSpec
    """
    from lft_builders.study.spec import load_toml

    p = Path(path)
    return parse_optimisation(load_toml(p), source=p.name)
