"""A user's own model as a :class:`~lft_builders.cases.registry.CaseModel`: NASTRAN or modal files.

:func:`parse_model_table` validates the ``[model]`` table of a study file (or the equivalent CLI
flags) into a :class:`UserModelSpec`; :func:`build_user_model` reads the files and returns a
``CaseModel`` that every study part and CLI command accepts. Everything is converted to SI inside
(:mod:`lft_builders.units`). The file layouts are documented in ``docs/user_models.md``.

``source = "nastran"``: OUTPUT4 files (``op4``) with ``QHH`` (one n x n matrix per (Mach, k) pair)
or ``QHHL`` (one n x (n n_pairs) matrix) and, when present, ``MHH`` / ``KHH`` / ``BHH``; the bulk
data deck (``bdf``) for the MKAERO1/MKAERO2 list, ``AERO`` REFC / RHOREF and the ``FLUTTER`` card's
density ratio, Mach number and velocities; the F06 (``f06``) for the real eigenvalue table (the
modal mass and stiffness when the OP4 has no ``KHH``) and the FLUTTER SUMMARY (NASTRAN's own flutter
crossing, the reference every result is compared with).

``source = "matrices"``: ``modal`` (.npz / .mat / .h5 with ``M``, ``K`` [, ``C``], or a .csv of
modal frequencies) and ``aero`` (.npz / .mat / .h5 with ``k``, ``Q`` [, ``mach``], ``b_ref`` or
``refc``, or a long-format .csv), including the files :func:`lft_builders.io.save` writes.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lft_builders.cases.entry import CaseEntry
from lft_builders.cases.registry import CaseModel
from lft_builders.cases.user_sources import ModelInputError, load_matrices_source, load_nastran_source
from lft_builders.units import unit_system

__all__ = ["ModelInputError", "UserModelSpec", "UserCaseModel", "parse_model_table", "split_model_table",
           "mode_numbers", "build_user_model", "MODEL_KEYS"]

MODEL_KEYS = {"source", "op4", "bdf", "f06", "units", "modes", "drop_rigid_body", "drop_aero_free",
              "refc", "density", "density_ratio", "altitude_m", "mach", "speeds", "flutter_card",
              "modal", "aero", "rfa_k_max", "damping_g", "rigid_hz", "title", "match_point"}
"""Keys of the ``[model]`` table that describe a user model (the others tune the LFT)."""


@dataclass
class UserModelSpec:
    """A user model description (see :func:`parse_model_table` for the keys); paths absolute.

    Attributes
    ----------
    source : str
        ``"nastran"`` (OP4 + deck + F06) or ``"matrices"`` (modal and aerodynamic files).
    units : str
        Unit system of the files and values (:func:`lft_builders.units.unit_system`).
    op4 : list of str
        OUTPUT4 files (nastran).
    bdf, f06 : str or None
        Bulk-data deck and F06 (nastran, optional).
    modal, aero : str or None
        Modal-matrix and aerodynamic-table files (matrices).
    modes : list of int or None
        1-based mode numbers to keep (None: all).
    drop_rigid_body, drop_aero_free : bool
        Drop modes below ``rigid_hz`` / modes without aerodynamic force.
    refc : float or None
        Reference chord (the deck's REFC when None).
    density, density_ratio, altitude_m : float or None
        Air density, ratio to the deck's RHOREF, or ISA altitude [m] (at most one).
    mach : float or None
        Aerodynamic Mach of the speed sweeps.
    speeds : list of float or None
        Velocities of the sweep (the FLUTTER card's when None).
    flutter_card : int or None
        FLUTTER card id of the deck.
    rfa_k_max : float or None
        Highest reduced frequency of the rational fit.
    n_lags : int or None
        Roger lag terms (4 when None).
    damping_g : float or None
        Structural damping g on all modes.
    rigid_hz : float
        Rigid-body frequency threshold [Hz].
    title : str or None
        Title of the case.
    match_point : bool
        Keep the table's Mach axis (Mach sweeps at ISA ``altitude_m``).
    """

    source: str
    units: str = "m-N-s"
    op4: list = field(default_factory=list)
    bdf: str | None = None
    f06: str | None = None
    modal: str | None = None
    aero: str | None = None
    modes: list | None = None
    drop_rigid_body: bool = False
    drop_aero_free: bool = False
    refc: float | None = None
    density: float | None = None
    density_ratio: float | None = None
    altitude_m: float | None = None
    mach: float | None = None
    speeds: list | None = None
    flutter_card: int | None = None
    rfa_k_max: float | None = None
    n_lags: int | None = None
    damping_g: float | None = None
    rigid_hz: float = 0.01
    title: str | None = None
    match_point: bool = False

    def to_dict(self) -> dict:
        """JSON-safe copy of the description (file names, units, selections)."""
        return dict(self.__dict__)

    def case_entry(self):
        """A :class:`~lft_builders.cases.entry.CaseEntry` building this model (no fuel state,
        the model's own flight condition): what a study holds in place of a registry entry."""
        from functools import partial

        return CaseEntry("user", partial(build_user_model, self), self.title or f"user model ({self.source})",
                         fixed_density=True)


@dataclass
class UserCaseModel(CaseModel):
    """A user model as a case: a :class:`~lft_builders.cases.registry.CaseModel` whose registry
    entry is its own description (no fuel state, its own flight condition).

    Attributes
    ----------
    name, title, modal, table, altitude_m, rho_kgm3, speeds_mps, machs, mach, reference, rfa_options, options, model :
        As in :class:`~lft_builders.cases.registry.CaseModel`.
    spec : UserModelSpec
        The description the model was built from.
    """

    spec: object = field(default=None, repr=False)

    @property
    def entry(self):
        """The model's own entry (:meth:`UserModelSpec.case_entry`)."""
        return self.spec.case_entry()


def _err(key, msg):
    return ModelInputError(f"[model] {key}: {msg}")


def _num(md, key, lo=None, positive=False):
    v = md[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
        raise _err(key, f"expected a finite number, got {v!r}")
    if positive and not v > 0:
        raise _err(key, f"must be positive, got {v!r}")
    if lo is not None and v < lo:
        raise _err(key, f"must be >= {lo}, got {v!r}")
    return float(v)


def _path(md, key, base):
    v = md[key]
    if not isinstance(v, str) or not v.strip():
        raise _err(key, f"expected a file name, got {v!r}")
    p = Path(v).expanduser()
    p = p if p.is_absolute() else Path(base) / p
    if not p.is_file():
        raise _err(key, f"file not found: {p}")
    return str(p)


def parse_model_table(md: dict, base_dir=".", *, n_lags=None) -> UserModelSpec:
    """Validate a ``[model]`` table describing a user model.

    Parameters
    ----------
    md : dict
        Keys (units: the deck's, ``units``): ``source`` ("nastran" | "matrices"), ``op4`` (file or
        list), ``bdf``, ``f06``, ``modal``, ``aero``, ``units`` ("m-N-s", "mm-N-s", "in-lbf-s",
        "ft-lbf-s"), ``modes`` (1-based mode numbers to keep), ``drop_rigid_body``,
        ``drop_aero_free`` (booleans), ``rigid_hz`` (rigid-body threshold [Hz], 0.01), ``refc``
        (reference chord; NASTRAN ``k = omega REFC / (2V)``), ``density`` (or ``density_ratio`` to
        the deck's RHOREF, or ``altitude_m`` for ISA), ``mach`` (aerodynamic Mach of the speed
        sweeps), ``speeds`` (list of velocities, or ``[first, last, count]`` when given as a
        three-item list of the form ``{"from", "to", "n"}``), ``flutter_card`` (FLUTTER id of the
        deck), ``rfa_k_max`` (highest k of the rational fit), ``damping_g`` (structural damping g on
        all modes), ``title``, ``match_point`` (keep the table's Mach axis for match-point
        analyses at ISA ``altitude_m``: Mach sweeps, Mach LFTs; needs two Mach numbers or more).
    base_dir : str or Path
        Directory relative file names are resolved against (the study file's).
    n_lags : int, optional
        Roger lag terms of the RFA (the study's ``[model] n_lags``).

    Returns
    -------
    UserModelSpec

    Raises
    ------
    ModelInputError
        Unknown key, missing file, bad value (the message names the key).
    """
    unknown = sorted(set(md) - MODEL_KEYS)
    if unknown:
        raise ModelInputError(f"[model]: unknown key(s) {unknown} for a user model; allowed: {sorted(MODEL_KEYS)}")
    src = md.get("source")
    if src not in ("nastran", "matrices"):
        raise _err("source", f"{src!r} is not 'nastran' or 'matrices'")
    spec = UserModelSpec(src, n_lags=n_lags)
    if "units" in md:
        try:
            spec.units = unit_system(md["units"]).name
        except ValueError as exc:
            raise _err("units", str(exc)) from None
    if src == "nastran":
        if "op4" not in md:
            raise _err("op4", "missing (the OUTPUT4 file(s) with QHH / QHHL and optionally MHH, KHH, BHH)")
        files = md["op4"] if isinstance(md["op4"], list) else [md["op4"]]
        spec.op4 = [_path({"op4": f}, "op4", base_dir) for f in files]
        for key in ("bdf", "f06"):
            if key in md:
                setattr(spec, key, _path(md, key, base_dir))
    else:
        for key in ("modal", "aero"):
            if key not in md:
                raise _err(key, "missing (source = 'matrices' needs modal = ... and aero = ...)")
            setattr(spec, key, _path(md, key, base_dir))
    if "modes" in md:
        spec.modes = mode_numbers("[model] modes", md["modes"])
        if len(set(spec.modes)) != len(spec.modes):
            raise _err("modes", f"repeated mode numbers in {spec.modes}")
    for key in ("drop_rigid_body", "drop_aero_free", "match_point"):
        if key in md:
            if not isinstance(md[key], bool):
                raise _err(key, "expected true or false")
            setattr(spec, key, md[key])
    for key in ("refc", "density", "density_ratio", "rfa_k_max"):
        if key in md:
            setattr(spec, key, _num(md, key, positive=True))
    for key, lo in (("altitude_m", -610.0), ("damping_g", 0.0), ("rigid_hz", 0.0)):
        if key in md:
            setattr(spec, key, _num(md, key, lo=lo))
    if sum(k in md for k in ("density", "density_ratio", "altitude_m")) > 1:
        raise _err("density", "give only one of density, density_ratio, altitude_m")
    if "mach" in md:
        spec.mach = _num(md, "mach", lo=0.0)
        if spec.mach >= 1:
            raise _err("mach", f"must be subsonic (< 1), got {spec.mach}")
    if "speeds" in md:
        v = md["speeds"]
        if isinstance(v, dict):
            if set(v) != {"from", "to", "n"}:
                raise _err("speeds", "a table needs exactly from, to, n")
            v = np.linspace(float(v["from"]), float(v["to"]), int(v["n"])).tolist()
        if not isinstance(v, list) or len(v) < 2:
            raise _err("speeds", f"expected a list of at least 2 velocities, got {v!r}")
        arr = np.asarray(v, float)
        if not np.all(np.isfinite(arr)) or np.any(arr <= 0) or np.any(np.diff(arr) <= 0):
            raise _err("speeds", "velocities must be positive and strictly increasing")
        spec.speeds = arr.tolist()
    if "flutter_card" in md:
        if not isinstance(md["flutter_card"], int) or isinstance(md["flutter_card"], bool):
            raise _err("flutter_card", f"expected an integer FLUTTER id, got {md['flutter_card']!r}")
        spec.flutter_card = md["flutter_card"]
    if "title" in md:
        spec.title = str(md["title"])
    return spec


def split_model_table(md: dict, base_dir="."):
    """Split a study's ``[model]`` table into the user model it describes and the LFT options.

    Parameters
    ----------
    md : dict
        The ``[model]`` table of a study file.
    base_dir : str or Path
        Directory relative file names are resolved against (the study file's).

    Returns
    -------
    (UserModelSpec or None, dict)
        The user model (None: no ``source`` key, an embedded case) and the remaining keys
        (``n_lags``, ``mach_order``, ...).

    Raises
    ------
    ModelInputError
        A bad user-model key or value (the message names the key).
    """
    if "source" not in md:
        return None, md
    n_lags = md.get("n_lags")
    user = parse_model_table({k: v for k, v in md.items() if k in MODEL_KEYS}, base_dir,
                             n_lags=n_lags if isinstance(n_lags, int) and not isinstance(n_lags, bool) else None)
    return user, {k: v for k, v in md.items() if k not in MODEL_KEYS}


def mode_numbers(where: str, value):
    """A validated list of 1-based mode numbers (None stays None).

    Parameters
    ----------
    where : str
        Table and key for the message, e.g. ``"[robust] modes"``.
    value : list of int or None
        The value read.

    Raises
    ------
    ModelInputError
        Not a non-empty list of positive integers.
    """
    if value is None:
        return None
    if not isinstance(value, list) or not value or not all(
            isinstance(x, int) and not isinstance(x, bool) and x >= 1 for x in value):
        raise ModelInputError(f"{where}: expected a list of 1-based mode numbers, got {value!r}")
    return list(value)


# ------------------------------------------------------------------------------ building


def build_user_model(spec: UserModelSpec, *, name: str = "user"):
    """Read the files of ``spec`` and return a :class:`~lft_builders.cases.registry.CaseModel`.

    Parameters
    ----------
    spec : UserModelSpec
        The validated description (:func:`parse_model_table`).
    name : str
        Name of the case (``"user"``).

    Returns
    -------
    CaseModel
        SI throughout; ``options`` holds ``units``, the kept ``modes`` (1-based), the dropped ones
        and why, and ``deck`` (a summary of the cards read); ``reference`` holds NASTRAN's own
        flutter crossing (from the F06) when an F06 is given.

    Raises
    ------
    ModelInputError, OP4Error, DeckError, FileNotFoundError
        Inconsistent or unreadable inputs (file and item named).
    """
    from lft_builders.aero.bulk_data import DeckError

    u = unit_system(spec.units)
    if spec.bdf:
        from lft_builders.aero.bulk_data import read_deck

        try:
            read_deck(spec.bdf).flutter_card(spec.flutter_card)
        except DeckError as exc:
            if "FLUTTER card" not in str(exc):
                raise
            raise _err("flutter_card", str(exc)) from None
    raw = load_nastran_source(spec, u) if spec.source == "nastran" else load_matrices_source(spec, u)
    modal, table, deck, ref = raw["modal"], raw["table"], raw.get("deck"), raw.get("reference", {})
    keep, dropped = _select_modes(spec, modal, table)
    if len(keep) < modal.n_modes:
        modal, table = _restrict(modal, keep), _restrict_table(table, keep)
    fc = deck.flutter_card(spec.flutter_card) if deck is not None else None
    if spec.match_point:
        return _match_point_case(spec, modal, table, keep, dropped, ref, u, name, deck, fc)
    mach = spec.mach
    if mach is None and fc is not None:
        mach = float(fc.machs[0])
    if table.mach.size > 1:
        if mach is None:
            raise _err("mach", f"the table has Mach numbers {table.mach.tolist()}: choose one (mach = ...)")
        table = table.at_mach(mach)
    elif mach is None:
        mach = float(table.mach[0]) if np.all(np.isfinite(table.mach)) else None
    rho, alt = _density(spec, deck, fc, u)
    if spec.speeds is not None:
        speeds = u.to_si("speed", np.asarray(spec.speeds, float))
    elif fc is not None:
        speeds = np.unique(np.abs(u.to_si("speed", np.asarray(fc.velocities, float))))
    else:
        raise _err("speeds", "missing (no FLUTTER card in a deck to take the velocities from)")
    if speeds.size < 2:
        raise _err("speeds", "need at least two velocities")
    rfa = {"n_lags": spec.n_lags or 4}
    if spec.rfa_k_max is not None:
        rfa["k_max"] = spec.rfa_k_max
    names = list(modal.names)
    options = {"units": u.name, "modes": [int(j) + 1 for j in keep], "dropped_modes": dropped,
               "deck": None if deck is None else _deck_summary(deck, fc), "source": spec.source,
               "files": [f for f in (spec.op4 + [spec.bdf, spec.f06, spec.modal, spec.aero]) if f]}
    title = spec.title or f"user model ({spec.source}: {os.path.basename((spec.op4 or [spec.aero])[0])})"
    return UserCaseModel(name, title, modal, table, alt, rho, speeds, None, mach, ref, rfa, options, None,
                         spec=spec)


def _match_point_case(spec, modal, table, keep, dropped, ref, u, name, deck, fc):
    """CaseModel keeping the Mach axis: Mach sweeps at ISA ``altitude_m``."""
    from lft_builders import atmosphere

    if table.mach.size < 2:
        raise _err("match_point", f"needs a table with two Mach numbers or more, got {table.mach.tolist()}")
    if spec.altitude_m is None:
        raise _err("match_point", "needs altitude_m (the ISA altitude of the Mach sweep)")
    alt = spec.altitude_m
    lo, hi = float(table.mach[0]), float(table.mach[-1])
    if lo <= 0:
        lo = float(table.mach[1]) if table.mach.size > 2 else 0.5 * hi
    a = float(atmosphere.speed_of_sound_mps(alt))
    speeds = u.to_si("speed", np.asarray(spec.speeds, float)) if spec.speeds else np.linspace(lo, hi, 41) * a
    rfa = {"n_lags": spec.n_lags or 4}
    if spec.rfa_k_max is not None:
        rfa["k_max"] = spec.rfa_k_max
    options = {"units": u.name, "modes": [int(j) + 1 for j in keep], "dropped_modes": dropped,
               "deck": None if deck is None else _deck_summary(deck, fc), "source": spec.source,
               "match_point": True, "files": [f for f in (spec.op4 + [spec.bdf, spec.f06, spec.modal, spec.aero]) if f]}
    title = spec.title or f"user model ({spec.source}, match point at {alt:g} m)"
    return UserCaseModel(name, title, modal, table, alt, float(atmosphere.density_kgm3(alt)), speeds,
                         np.linspace(lo, hi, 41), None, ref, rfa, options, None, spec=spec)


def _select_modes(spec, modal, table):
    n = modal.n_modes
    keep = list(range(n)) if spec.modes is None else [m - 1 for m in spec.modes]
    bad = [m + 1 for m in keep if m >= n]
    if bad:
        raise _err("modes", f"mode(s) {bad} do not exist (the model has {n} modes)")
    dropped = []
    if spec.drop_rigid_body:
        f = modal.natural_frequencies_hz()
        rb = [j for j in keep if f[j] < spec.rigid_hz]
        dropped += [{"mode": j + 1, "reason": f"rigid body ({f[j]:.3g} Hz < {spec.rigid_hz:g} Hz)"} for j in rb]
        keep = [j for j in keep if j not in rb]
    if spec.drop_aero_free:
        Q = np.abs(table.Q)
        scale = Q.max() if Q.size else 0.0
        free = [j for j in keep if max(Q[..., j, :].max(), Q[..., :, j].max()) <= 1e-9 * scale]
        dropped += [{"mode": j + 1, "reason": "aero-free (its row and column of Q vanish)"} for j in free]
        keep = [j for j in keep if j not in free]
    if not keep:
        raise _err("modes", "no mode left after the selection")
    return keep, dropped


def _restrict(modal, keep):
    from lft_builders.modal import ModalModel

    ix = np.ix_(keep, keep)
    g = np.asarray(modal.damping_g, float)
    return ModalModel(modal.M[ix], modal.K[ix], modal.C[ix], damping_g=g[keep] if g.ndim else g,
                      names=[modal.names[j] for j in keep])


def _restrict_table(table, keep):
    from lft_builders.aero.table import GAFTable

    Q = table.Q[..., keep, :][..., keep]
    names = [table.names[j] for j in keep] if table.names else None
    mach = None if np.all(np.isnan(table.mach)) else table.mach
    return GAFTable(table.k, Q, table.b_ref, mach, names=names, source=table.source, meta=table.meta)


def _density(spec, deck, fc, u):
    from lft_builders import atmosphere

    if spec.altitude_m is not None:
        return float(atmosphere.density_kgm3(spec.altitude_m)), spec.altitude_m
    if spec.density is not None:
        return float(u.to_si("density", spec.density)), None
    rhoref = None if deck is None or deck.rhoref is None else float(u.to_si("density", deck.rhoref))
    ratio = spec.density_ratio if spec.density_ratio is not None else (
        float(fc.density_ratios[0]) if fc is not None else None)
    if rhoref is None or ratio is None:
        raise _err("density", "missing (give density, density_ratio with an AERO card, or altitude_m)")
    return rhoref * ratio, None


def _deck_summary(deck, fc):
    return {"path": deck.path, "files": len(deck.files), "pairs": len(deck.pairs()), "refc": deck.refc,
            "rhoref": deck.rhoref, "flutter_card": None if fc is None else fc.to_dict(),
            "cards_skipped": dict(deck.skipped)}
