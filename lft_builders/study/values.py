"""Validation of study-file values: quantities with units, plain numbers, lists, ranges, table keys.

Every check raises :class:`StudyFileError` naming the table and key, before any computation.
"""

from __future__ import annotations

import math
import re

__all__ = ["StudyFileError", "LB_PER_KG", "UNITS", "where", "quantity", "plain", "number_list", "range_check",
           "check_keys", "fuel_value", "no_fuel", "machs_within", "refuse_non_finite"]

LB_PER_KG = 1 / 0.45359237

UNITS = {
    "length": ({"m": 1.0, "ft": 0.3048, "km": 1000.0}, "m"),
    "mass": ({"lb": 1.0, "lbs": 1.0, "kg": LB_PER_KG}, "lb"),
    "percent": ({"%": 1.0, "percent": 1.0}, "%"),
    "damping": ({"g": 1.0, "": 1.0}, "g"),
    "mach": ({"": 1.0}, ""),
}
NUMBER_RE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(\S*)\s*$")


class StudyFileError(ValueError):
    """A study file is missing, not TOML, or has a bad table, key, unit or value."""


def where(table, key):
    """``"[table] key"``: how every message names the culprit.

    Parameters
    ----------
    table : str
        Name of the study-file table (``"study"``, ``"robust"``, ...), for the message.
    key : str
        Key inside the table, for the message.
    """
    return f"[{table}] {key}"


def quantity(table, key, v, dim):
    """A number with an optional unit (``3000``, ``"10 kft"`` is refused, ``"3 km"``) in the base unit.

    Parameters
    ----------
    table : str
        Name of the study-file table (``"study"``, ``"robust"``, ...), for the message.
    key : str
        Key inside the table, for the message.
    v : int, float or str
        The value as written: a plain number (already in the base unit) or ``"<number> <unit>"``.
    dim : {"length", "mass", "percent", "damping", "mach"}
        Its dimension (base units m, lb, %, g, none; see ``UNITS``).

    Returns
    -------
    float
        The value in the base unit (finite).
    """
    units, default = UNITS[dim]
    if isinstance(v, bool):
        raise StudyFileError(f"{where(table, key)}: expected a number, got a boolean")
    if isinstance(v, (int, float)):
        x = float(v)
    elif isinstance(v, str):
        m = NUMBER_RE.match(v)
        if not m:
            raise StudyFileError(f"{where(table, key)}: cannot read {v!r} as '<number> <unit>'")
        unit = m.group(2).strip()
        if unit not in units:
            names = ", ".join(u for u in units if u) or "none (dimensionless)"
            raise StudyFileError(f"{where(table, key)}: unknown unit {unit!r} (a {dim}: {names})")
        x = float(m.group(1)) * units[unit]
    else:
        raise StudyFileError(
            f"{where(table, key)}: expected a number or a '<number> <unit>' string, got {type(v).__name__}"
        )
    if not math.isfinite(x):
        raise StudyFileError(f"{where(table, key)}: must be finite, got {v!r}")
    return x


def plain(table, key, v, kind=float):
    """A plain number (the unit is in the key's name), finite; an integer when ``kind`` is int.

    Parameters
    ----------
    table : str
        Name of the study-file table (``"study"``, ``"robust"``, ...), for the message.
    key : str
        Key inside the table, for the message.
    v : int or float
        The value as written (booleans and strings are refused).
    kind : type
        ``float`` (default) or ``int`` (then ``v`` must be integral).

    Returns
    -------
    float or int
    """
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise StudyFileError(
            f"{where(table, key)}: expected a plain number (the unit is in the key name), got {v!r}"
        )
    if not math.isfinite(float(v)):
        raise StudyFileError(f"{where(table, key)}: must be finite, got {v!r}")
    if kind is int:
        if float(v) != int(v):
            raise StudyFileError(f"{where(table, key)}: expected an integer, got {v!r}")
        return int(v)
    return float(v)


def number_list(table, key, v, dim, n=None):
    """A list of quantities (a single value is a list of one), each read by :func:`quantity`.

    Parameters
    ----------
    table : str
        Name of the study-file table (``"study"``, ``"robust"``, ...), for the message.
    key : str
        Key inside the table, for the message.
    v : list or scalar
        The values as written.
    dim : str
        Their dimension (see :func:`quantity`).
    n : int, optional
        Required length.

    Returns
    -------
    list of float
    """
    if not isinstance(v, list):
        v = [v]
    if n is not None and len(v) != n:
        raise StudyFileError(f"{where(table, key)}: expected {n} values, got {len(v)}")
    if not v:
        raise StudyFileError(f"{where(table, key)}: empty list")
    return [quantity(table, key, x, dim) for x in v]


def range_check(table, key, x, lo=None, hi=None, lo_open=False, what=""):
    """``x`` unchanged if ``lo <= x <= hi`` (``lo < x`` with ``lo_open``), else a StudyFileError.

    Parameters
    ----------
    table : str
        Name of the study-file table (``"study"``, ``"robust"``, ...), for the message.
    key : str
        Key inside the table, for the message.
    x : float
        The value (base unit).
    lo, hi : float, optional
        Bounds (None: unbounded on that side).
    lo_open : bool
        Exclude ``lo`` itself.
    what : str
        Unit text appended to the value in the message (e.g. ``" lb/tank"``).

    Returns
    -------
    float
    """
    bad = (lo is not None and (x <= lo if lo_open else x < lo)) or (hi is not None and x > hi)
    if bad:
        rng = (
            f"{'(' if lo_open else '['}{'-inf' if lo is None else f'{lo:g}'}, "
            f"{'inf' if hi is None else f'{hi:g}'}]"
        )
        raise StudyFileError(f"{where(table, key)}: {x:g}{what} is out of range {rng}")
    return x


def check_keys(table, got, allowed):
    """Refuse keys of a table that the study file format does not know.

    Parameters
    ----------
    table : str
        Name of the table, for the message.
    got : iterable of str
        The keys present.
    allowed : iterable of str
        The keys the table accepts.
    """
    unknown = sorted(set(got) - set(allowed))
    if unknown:
        raise StudyFileError(f"[{table}]: unknown key(s) {unknown}; allowed: {sorted(allowed)}")


def fuel_value(table, key, v, capacity_lb):
    """A fuel mass per tank (lb, or ``"<number> kg"``) inside ``[0, capacity_lb]``.

    Parameters
    ----------
    table : str
        Name of the study-file table (``"study"``, ``"robust"``, ...), for the message.
    key : str
        Key inside the table, for the message.
    v : int, float or str
        The value as written.
    capacity_lb : float
        Fuel in one full tank [lb].

    Returns
    -------
    float
        Fuel per tank [lb].
    """
    x = quantity(table, key, v, "mass")
    return range_check(table, key, x, 0.0, capacity_lb, what=" lb/tank")


def no_fuel(what):
    """Error text: which cases have a fuel state (from the registry).

    Parameters
    ----------
    what : str
        The key or table that needs a fuel state, as the message starts.

    Returns
    -------
    str
    """
    from lft_builders.cases.registry import fuel_case_names

    names = " / ".join(fuel_case_names())
    return f"{what}: only the {names} case has"



def machs_within(values, lo, hi, what):
    """Refuse Mach numbers outside an aerodynamic table's Mach range ``[lo, hi]``.

    Parameters
    ----------
    values : iterable of (str, str, float)
        ``(table, key, mach)`` of every Mach number the study asks for.
    lo, hi : float
        The table's lowest and highest Mach number.
    what : str
        Whose table it is, for the message (``"the goland case's aerodynamic table"``).

    Examples
    --------
    >>> machs_within([("model", "mach_range", 0.98)], 0.1, 0.6, "the table")
    Traceback (most recent call last):
    ...
    lft_builders.study.values.StudyFileError: [model] mach_range: Mach 0.98 is outside the Mach range [0.1, 0.6] of the table
    """
    for table, key, m in values:
        if not lo - 1e-9 <= m <= hi + 1e-9:
            raise StudyFileError(f"{where(table, key)}: Mach {m:g} is outside the Mach range "
                                 f"[{lo:g}, {hi:g}] of {what}")


def refuse_non_finite(data, path=()):
    """Refuse ``inf`` / ``nan`` anywhere in a parsed TOML file (no key of ours takes one).

    Parameters
    ----------
    data : dict, list or scalar
        The parsed file (or a part of it).
    path : tuple
        Keys and list indices leading to ``data`` (for the message).

    Raises
    ------
    StudyFileError
        Naming the table and key, e.g. ``[wing] n_elements: must be finite, got inf``.

    Examples
    --------
    >>> refuse_non_finite({"design": {"variable": [{"upper": float("nan")}]}})
    Traceback (most recent call last):
    ...
    lft_builders.study.values.StudyFileError: [design] variable[0].upper: must be finite, got nan
    """
    if isinstance(data, dict):
        for k, v in data.items():
            refuse_non_finite(v, path + (str(k),))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            refuse_non_finite(v, path + (i,))
    elif isinstance(data, float) and not math.isfinite(data):
        names = [p for p in path if isinstance(p, str)]
        table = names[0] if len(path) > 1 else "top level"
        key = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in path[1 if len(path) > 1 else 0:]).lstrip(".")
        raise StudyFileError(f"{where(table, key) if table != 'top level' else 'top level ' + key}: "
                             f"must be finite, got {data!r}")
