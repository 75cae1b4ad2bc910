"""Block values of an LFT: physical -> normalised conversion, defaults and range checks.

Every block value is NORMALISED: a real parameter ``p = c + r*delta`` enters as ``delta`` in
[-1, 1]; a :class:`mulft.Parameter` used as a key gives its physical value instead.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from mulft.loop import RANGE_TOL

__all__ = ["normalised_values"]


def _is_parameter(key) -> bool:
    """A :class:`mulft.Parameter`-like key (a named range with ``normalised`` and ``check``)."""
    return not isinstance(key, str) and hasattr(key, "normalised") and hasattr(key, "check")


def normalised_values(lft, values: Mapping, allow_outside: bool, default,
                      partial: bool = False) -> dict:
    """Validated NORMALISED block values of ``lft`` from user values.

    Parameters
    ----------
    lft : LFT
        The LFT whose blocks are named.
    values : dict
        ``{block name: normalised value}``; a :class:`mulft.Parameter` key takes its PHYSICAL
        value.
    allow_outside : bool
        Accept values outside the unit ball / the parameter range.
    default : None, number or 'nominal'
        Value of blocks missing from ``values`` (None: a missing block is an error).
    partial : bool
        Accept missing blocks (left out of the result).

    Returns
    -------
    dict
        ``{block name: normalised value}``.
    """
    if not isinstance(values, Mapping):
        raise TypeError(f"values must be a dict name -> value, got {type(values).__name__}")
    out: dict = {}
    unknown = []
    for key, v in values.items():
        if _is_parameter(key):
            name = key.name
            if name not in lft.structure:
                unknown.append(name)
                continue
            known = lft.parameters.get(name)
            if known is not None and known != key:
                raise ValueError(f"Parameter {key!r} differs from this LFT's {known!r}")
            key.check(v, allow_outside=allow_outside)
            v = key.normalised(float(v))
        elif isinstance(key, str):
            name = key
            if name not in lft.structure:
                unknown.append(name)
                continue
        else:
            raise TypeError(f"value keys must be block names or Parameters, got {key!r}")
        if name in out:
            raise ValueError(f"block {name!r} is given twice")
        out[name] = v
    if unknown:
        raise KeyError(f"unknown block name(s) {sorted(unknown)}; this LFT has {lft.names}")
    missing = [] if partial else [n for n in lft.names if n not in out]
    if missing:
        if default is None:
            raise KeyError(
                f"no value given for block(s) {missing}; pass default=0 to hold them at "
                "Delta = 0 (range centre) or default='nominal'"
            )
        for n in missing:
            b = lft.structure[n]
            if isinstance(default, str):
                if default != "nominal":
                    raise ValueError(f"default must be a number or 'nominal', got {default!r}")
                p = lft.parameters.get(n)
                out[n] = p.normalised(p.nominal) if p is not None else 0.0
            else:
                out[n] = default if b.is_scalar else np.full((b.rows, b.cols), default)
    for n, v in out.items():
        b = lft.structure[n]
        m = b.matrix(v)  # validates shape, realness, finiteness
        size = abs(complex(np.asarray(v).reshape(-1)[0])) if b.is_scalar else np.linalg.norm(m, 2)
        if size > 1 + RANGE_TOL and not allow_outside:
            p = lft.parameters.get(n)
            extra = ""
            if p is not None:
                extra = f" (physical {p.physical(float(np.real(v))):.6g}, range {p.range})"
            raise ValueError(
                f"value {v!r} for block {n!r} is outside the normalised unit ball{extra}; "
                "pass allow_outside=True to extrapolate"
            )
    return out

