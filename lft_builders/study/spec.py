"""Study files (TOML): schema, units and validation, all checked BEFORE any computation.

A study file describes one robust flutter study (:func:`lft_builders.study.runner.run_study`). Every
value may be a plain number in the key's default unit, or a string ``"<number> <unit>"``; keys
whose name ends in a unit (``altitude_m``, ``altitude_ft``) take plain numbers only. Unknown
tables or keys, unknown or wrong-dimension units, wrong types and out-of-range values raise
:class:`StudyFileError` naming the table and key (``[robust] fuel_uncertainty: ...``).

Schema (defaults in brackets)::

    [study]
    title = "..."                  # free text ["mulft study"]
    case = "heavy-store"           # an embedded case (lft_builders.cases.registry) [required]
    altitude = "0 ft"              # length (m, ft, km) [0 m]; or altitude_m / altitude_ft
    aero = "auto"                  # heavy-store only: "auto" | "dlm" | "strip"

    [model]
    n_lags = 2                     # Roger lag terms [case default]
    mach_order = 2                 # polynomial order of the Mach fit [2]
    mach_range = [0.4, 0.9]        # Mach range of the Mach LFT [the case's table range]
    mach_nominal = 0.6             # nominal Mach of the LFT (reported) [mid-range]

    [nominal]                      # Tables 1-2 style comparison
    fuel = "1500 lb"               # heavy-store: fuel per tank (mass: lb, kg) [case nominal]
    selected_machs = [0.6, 0.7, 0.8]   # aerodynamic Mach of the p-k / p speed sweeps [[mach_nominal]]

    [robust]                       # Table 3 style robust bounds
    fuel = ["2000 lb", "1000 lb"]  # heavy-store: one Table-3 column pair per fuel state
    fuel_uncertainty = "200 lb"    # +- fuel mass [0]
    mass = "5 %"                   # other cases: +- generalised mass [0]
    damping = [0.0, 0.03]          # structural damping g range (added) [none]
    stiffness = "10 %"             # +- stiffness on all modes [none]
    certify = true                 # mu-certify both ends (D-G certificates) [true]
    certify_pieces = 12            # chained Mach pieces per lowest-end certificate (budget) [12]
    max_evals = 24                 # exact crossing evaluations per worst-case search [24]
    search = "corners"             # "corners" (box corners + centre) | "pattern" (then refine) ["corners"]
    mu_points = 15                 # frequencies of the mu plot at the critical Mach (0: no plot) [15]

    [fuel_sweep]                   # Fig. 9 (heavy-store only)
    fuel = [2600, 2200, 1800, 1500, 1300, 1000, 650, 300, 0]   # lb per tank

Examples
--------
>>> spec = parse_study({"study": {"case": "typical-section"}, "robust": {"stiffness": "10 %"}})
>>> spec.case, spec.robust.stiffness_percent, spec.altitude_m
('typical-section', 10.0, 0.0)
>>> parse_study({"study": {"case": "goland", "altitude": "3 parsec"}})
Traceback (most recent call last):
...
lft_builders.study.values.StudyFileError: [study] altitude: unknown unit 'parsec' (a length: m, ft, km)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from lft_builders.study.values import (
    StudyFileError,
    check_keys,
    fuel_value,
    machs_within,
    no_fuel,
    number_list,
    plain,
    quantity,
    range_check,
    refuse_non_finite,
)

__all__ = ["StudyFileError", "StudySpec", "RobustSpec", "load_study", "parse_study", "load_toml"]

@dataclass
class RobustSpec:
    """The ``[robust]`` table (Table-3 style rows)."""

    fuel_lb: list = field(default_factory=list)
    fuel_uncertainty_lb: float = 0.0
    mass_percent: float = 0.0
    damping: tuple | None = None
    stiffness_percent: float = 0.0
    certify: bool = True
    certify_pieces: int = 12
    max_evals: int = 24
    search: str = "corners"
    mu_points: int = 15
    modes: list | None = None

    @property
    def has_structural(self) -> bool:
        return bool(self.fuel_uncertainty_lb or self.mass_percent or self.damping or self.stiffness_percent)

    def to_dict(self) -> dict:
        return {
            "fuel_lb_per_tank": list(self.fuel_lb),
            "fuel_uncertainty_lb": self.fuel_uncertainty_lb,
            "mass_percent": self.mass_percent,
            "damping_g": None if self.damping is None else list(self.damping),
            "stiffness_percent": self.stiffness_percent,
            "certify": self.certify,
            "certify_pieces": self.certify_pieces,
            "max_evals": self.max_evals,
            "search": self.search,
            "mu_points": self.mu_points,
            "modes": self.modes,
        }


@dataclass
class StudySpec:
    """A validated study (see the module docstring for the schema); SI except fuel in lb per tank."""

    case: str
    title: str = "mulft study"
    altitude_m: float = 0.0
    aero: str = "auto"
    n_lags: int | None = None
    mach_order: int = 2
    mach_range: tuple | None = None
    mach_nominal: float | None = None
    nominal_fuel_lb: float | None = None
    selected_machs: list | None = None
    robust: RobustSpec | None = None
    fuel_sweep_lb: list | None = None
    source: str = ""
    user_model: object = None

    def mach_values(self) -> list:
        """``(table, key, mach)`` of every Mach number the study asks for (checked against the table)."""
        out = [("model", "mach_range", m) for m in (self.mach_range or ())]
        if self.mach_nominal is not None:
            out.append(("model", "mach_nominal", self.mach_nominal))
        return out + [("nominal", "selected_machs", m) for m in (self.selected_machs or ())]

    def to_dict(self) -> dict:
        return {
            "case": self.case,
            "title": self.title,
            "altitude_m": self.altitude_m,
            "aero": self.aero,
            "n_lags": self.n_lags,
            "mach_order": self.mach_order,
            "mach_range": None if self.mach_range is None else list(self.mach_range),
            "mach_nominal": self.mach_nominal,
            "nominal_fuel_lb_per_tank": self.nominal_fuel_lb,
            "selected_machs": self.selected_machs,
            "robust": None if self.robust is None else self.robust.to_dict(),
            "fuel_sweep_lb_per_tank": self.fuel_sweep_lb,
            "source": self.source,
            "user_model": None if self.user_model is None else self.user_model.to_dict(),
        }


# ------------------------------------------------------------------------------ TOML


def load_toml(path) -> dict:
    """Parse a TOML file with :mod:`tomllib` (Python >= 3.11) or ``tomli`` (3.10).

    Parameters
    ----------
    path : str or path-like
        The TOML file (a missing or invalid file raises :class:`StudyFileError`).
    """
    try:
        import tomllib
    except ModuleNotFoundError:  # pragma: no cover - Python 3.10
        try:
            import tomli as tomllib
        except ModuleNotFoundError:
            raise StudyFileError(
                "reading TOML on Python 3.10 needs the 'tomli' package (pip install tomli)"
            ) from None
    p = Path(path)
    if p.is_dir():
        raise StudyFileError(f"{p}: is a folder, not a study file")
    if not p.is_file():
        raise StudyFileError(f"study file not found: {p}")
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
        refuse_non_finite(data)  # no key takes inf or nan
        return data
    except StudyFileError as exc:
        raise StudyFileError(f"{p.name}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise StudyFileError(f"{p.name}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:  # a binary file, or text not in UTF-8
        raise StudyFileError(f"{p.name}: not a TOML text file (not UTF-8 at byte {exc.start})") from None
    except OSError as exc:  # a folder, no permission, ...
        raise StudyFileError(f"{p}: cannot read the study file ({exc.strerror or exc})") from None


def load_study(path) -> StudySpec:
    """Load and validate a study file; raises :class:`StudyFileError` before any computation.

    Parameters
    ----------
    path : str or path-like
        The study's TOML file (see the module docstring for its tables).
    """
    data = load_toml(path)
    try:
        spec = parse_study(data, base_dir=Path(path).resolve().parent)
    except StudyFileError as exc:
        raise StudyFileError(f"{Path(path).name}: {exc}") from None
    spec.source = str(path)
    return spec


# ------------------------------------------------------------------------------ values


_TABLES = {"study", "model", "nominal", "robust", "fuel_sweep"}


def parse_study(data: dict, base_dir=".") -> StudySpec:
    """Validate a parsed study dictionary (see the module docstring) into a :class:`StudySpec`.

    Parameters
    ----------
    data : dict
        The study's tables, as parsed from TOML (``[study]`` required).
    base_dir : str or Path
        Directory the file names of a user model (``[model] source = ...``) are relative to.

    Returns
    -------
    StudySpec
    """
    from lft_builders.cases.registry import case_entry, case_names
    from lft_builders.cases.user_model import ModelInputError, mode_numbers, split_model_table

    if not isinstance(data, dict):
        raise StudyFileError("a study must be a TOML table")
    unknown = sorted(set(data) - _TABLES)
    if unknown:
        raise StudyFileError(f"unknown table(s) {unknown}; allowed: {sorted(_TABLES)}")
    for t, v in data.items():
        if not isinstance(v, dict):
            raise StudyFileError(f"[{t}] must be a table, got {type(v).__name__}")
    st = data.get("study")
    if st is None:
        raise StudyFileError('missing table [study] (with at least case = "...")')
    check_keys("study", st, {"title", "case", "altitude", "altitude_m", "altitude_ft", "aero"})
    try:  # [model] source = ...: the user's own model (lft_builders.cases.user_model) instead of a case
        user, md = split_model_table(data.get("model", {}), base_dir)
        modes = None if "robust" not in data else mode_numbers("[robust] modes", data["robust"].get("modes"))
    except ModelInputError as exc:
        raise StudyFileError(str(exc)) from None
    if user is not None:
        if "case" in st:
            raise StudyFileError("[study] case: give either case or [model] source, not both")
        st = dict(st, case="user")
    if "case" not in st:
        raise StudyFileError("[study] case: missing (one of " + ", ".join(case_names()) + ")")
    case = st["case"]
    if user is None and (not isinstance(case, str) or case.strip().lower().replace("_", "-") not in case_names()):
        raise StudyFileError(f"[study] case: unknown case {case!r}; embedded cases are {case_names()}")
    case = case.strip().lower().replace("_", "-")
    entry = case_entry(case) if user is None else user.case_entry()
    capacity = entry.fuel_capacity_lb
    spec = StudySpec(case=case, user_model=user)
    if "title" in st:
        if not isinstance(st["title"], str):
            raise StudyFileError("[study] title: expected a string")
        spec.title = st["title"]
    alt_keys = [k for k in ("altitude", "altitude_m", "altitude_ft") if k in st]
    if len(alt_keys) > 1:
        raise StudyFileError(f"[study] {alt_keys[1]}: give only one of {alt_keys}")
    if alt_keys:
        k = alt_keys[0]
        alt = (
            quantity("study", k, st[k], "length")
            if k == "altitude"
            else plain("study", k, st[k]) * (0.3048 if k == "altitude_ft" else 1.0)
        )
        spec.altitude_m = range_check("study", k, alt, -610.0, 20000.0, what=" m")
    if user is not None and user.match_point:  # one altitude for the model and the study
        if alt_keys and user.altitude_m is not None and abs(user.altitude_m - spec.altitude_m) > 1e-9:
            raise StudyFileError("[model] altitude_m: differs from the [study] altitude")
        if user.altitude_m is None:
            user.altitude_m = spec.altitude_m
        spec.altitude_m = user.altitude_m
    if "aero" in st:
        if not entry.aero_choices:
            names = " / ".join(n for n in case_names() if case_entry(n).aero_choices)
            raise StudyFileError(f"[study] aero: only the {names} case has a choice of aerodynamics")
        if st["aero"] not in entry.aero_choices:
            choices = ", ".join(repr(c) for c in entry.aero_choices)
            raise StudyFileError(f"[study] aero: {st['aero']!r} is not one of {choices}")
        spec.aero = st["aero"]

    check_keys("model", md, {"n_lags", "mach_order", "mach_range", "mach_nominal"})
    if "n_lags" in md:
        spec.n_lags = int(range_check("model", "n_lags", plain("model", "n_lags", md["n_lags"], int), 1, 8))
    if "mach_order" in md:
        spec.mach_order = int(
            range_check("model", "mach_order", plain("model", "mach_order", md["mach_order"], int), 1, 5)
        )
    if "mach_range" in md:
        lo, hi = number_list("model", "mach_range", md["mach_range"], "mach", n=2)
        range_check("model", "mach_range", lo, 0.0, 0.99, lo_open=True)
        range_check("model", "mach_range", hi, 0.0, 0.99, lo_open=True)
        if not lo < hi:
            raise StudyFileError(f"[model] mach_range: need low < high, got [{lo:g}, {hi:g}]")
        spec.mach_range = (lo, hi)
    if "mach_nominal" in md:
        mn = quantity("model", "mach_nominal", md["mach_nominal"], "mach")
        spec.mach_nominal = range_check("model", "mach_nominal", mn, 0.0, 0.99, lo_open=True)
    if (
        spec.mach_range
        and spec.mach_nominal is not None
        and not spec.mach_range[0] <= spec.mach_nominal <= spec.mach_range[1]
    ):
        raise StudyFileError(
            f"[model] mach_nominal: {spec.mach_nominal:g} outside mach_range {list(spec.mach_range)}"
        )

    nm = data.get("nominal", {})
    check_keys("nominal", nm, {"fuel", "selected_machs"})
    if "fuel" in nm:
        if not entry.has_fuel:
            raise StudyFileError(no_fuel("[nominal] fuel") + " a fuel state")
        spec.nominal_fuel_lb = fuel_value("nominal", "fuel", nm["fuel"], capacity)
    if "selected_machs" in nm:
        ms = number_list("nominal", "selected_machs", nm["selected_machs"], "mach")
        for m in ms:
            range_check("nominal", "selected_machs", m, 0.0, 0.99, lo_open=True)
        spec.selected_machs = ms

    rb = data.get("robust")
    if rb is not None:
        check_keys(
            "robust",
            rb,
            {
                "fuel",
                "fuel_uncertainty",
                "mass",
                "damping",
                "stiffness",
                "certify",
                "certify_pieces",
                "max_evals",
                "search",
                "mu_points",
                "modes",
            },
        )
        r = RobustSpec()
        if not entry.has_fuel:
            for k in ("fuel", "fuel_uncertainty"):
                if k in rb:
                    raise StudyFileError(no_fuel(f"[robust] {k}") + ' a fuel state (use mass = "<p> %")')
        if "fuel" in rb:
            r.fuel_lb = [
                fuel_value("robust", "fuel", v, capacity)
                for v in (rb["fuel"] if isinstance(rb["fuel"], list) else [rb["fuel"]])
            ]
        if "fuel_uncertainty" in rb:
            r.fuel_uncertainty_lb = range_check(
                "robust",
                "fuel_uncertainty",
                quantity("robust", "fuel_uncertainty", rb["fuel_uncertainty"], "mass"),
                0.0,
                0.5 * capacity,
                what=" lb",
            )
            for f in r.fuel_lb:
                if f - r.fuel_uncertainty_lb < 0 or f + r.fuel_uncertainty_lb > capacity:
                    raise StudyFileError(
                        f"[robust] fuel_uncertainty: {f:g} +- {r.fuel_uncertainty_lb:g} lb "
                        f"leaves [0, {capacity:g}] lb/tank"
                    )
        if "mass" in rb:
            if entry.has_fuel:
                raise StudyFileError(f"[robust] mass: the {case} case takes fuel_uncertainty instead")
            r.mass_percent = range_check(
                "robust", "mass", quantity("robust", "mass", rb["mass"], "percent"), 0.0, 50.0, what=" %"
            )
        if "damping" in rb:
            d = rb["damping"]
            lo, hi = (
                number_list("robust", "damping", d, "damping", n=2)
                if isinstance(d, list)
                else (0.0, quantity("robust", "damping", d, "damping"))
            )
            range_check("robust", "damping", lo, -0.1, 0.5)
            range_check("robust", "damping", hi, -0.1, 0.5)
            if not lo < hi:
                raise StudyFileError(f"[robust] damping: need low < high, got [{lo:g}, {hi:g}]")
            r.damping = (lo, hi)
        if "stiffness" in rb:
            r.stiffness_percent = range_check(
                "robust",
                "stiffness",
                quantity("robust", "stiffness", rb["stiffness"], "percent"),
                0.0,
                50.0,
                what=" %",
            )
        if "certify" in rb:
            if not isinstance(rb["certify"], bool):
                raise StudyFileError("[robust] certify: expected true or false")
            r.certify = rb["certify"]
        if "certify_pieces" in rb:
            r.certify_pieces = int(
                range_check("robust", "certify_pieces",
                             plain("robust", "certify_pieces", rb["certify_pieces"], int), 1, 200)
            )
        if "max_evals" in rb:
            r.max_evals = int(
                range_check(
                    "robust", "max_evals", plain("robust", "max_evals", rb["max_evals"], int), 1, 500
                )
            )
        if "mu_points" in rb:
            r.mu_points = int(
                range_check(
                    "robust", "mu_points", plain("robust", "mu_points", rb["mu_points"], int), 0, 400
                )
            )
        if "search" in rb:
            if rb["search"] not in ("corners", "pattern"):
                raise StudyFileError(f"[robust] search: {rb['search']!r} is not 'corners' or 'pattern'")
            r.search = rb["search"]
        r.modes = modes
        if entry.has_fuel and not r.fuel_lb:
            raise StudyFileError("[robust] fuel: missing (the fuel states of the Table-3 rows)")
        if not r.has_structural:
            raise StudyFileError(
                "[robust]: no uncertainty given (fuel_uncertainty, mass, damping, stiffness)"
            )
        spec.robust = r

    fs = data.get("fuel_sweep")
    if fs is not None:
        check_keys("fuel_sweep", fs, {"fuel"})
        if not entry.has_fuel:
            raise StudyFileError(no_fuel("[fuel_sweep]") + " a fuel state")
        if "fuel" not in fs:
            raise StudyFileError("[fuel_sweep] fuel: missing (list of fuel per tank)")
        vals = fs["fuel"] if isinstance(fs["fuel"], list) else [fs["fuel"]]
        if not vals:
            raise StudyFileError("[fuel_sweep] fuel: empty list")
        spec.fuel_sweep_lb = sorted({fuel_value("fuel_sweep", "fuel", v, capacity) for v in vals}, reverse=True)
    if entry.mach_range is not None:  # user models: checked once built (lft_builders.study.runner)
        machs_within(spec.mach_values(), *entry.mach_range, f"the {case} case's aerodynamic table")
    return spec
