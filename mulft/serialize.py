"""JSON-safe conversion of numbers and arrays: the one home for how results serialise.

Every ``to_dict()`` of both packages goes through these helpers, so a result file has one
convention: finite floats as numbers, NaN as ``null``, infinities as the strings ``"inf"`` /
``"-inf"`` (or ``null`` with ``inf_as=None``), complex arrays as ``{"real": ..., "imag": ...}``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["json_float", "json_array", "json_tree"]


def json_float(x, *, inf_as: str | None = "string"):
    """One number as a JSON-safe value.

    Parameters
    ----------
    x : float, int, numpy scalar or None
        The number (None passes through).
    inf_as : {"string", None}
        How an infinity is written: ``"inf"`` / ``"-inf"`` (default) or ``None`` (``null``).

    Returns
    -------
    float, str or None
        ``float(x)``; ``None`` for NaN; infinities as chosen by ``inf_as``.

    Examples
    --------
    >>> json_float(2), json_float(float("nan")), json_float(-np.inf), json_float(np.inf, inf_as=None)
    (2.0, None, '-inf', None)
    """
    if x is None:
        return None
    x = float(x)
    if np.isnan(x):
        return None
    if np.isinf(x):
        if inf_as is None:
            return None
        return "inf" if x > 0 else "-inf"
    return x


def json_array(a, *, inf_as: str | None = None):
    """An array (any shape, real or complex) as nested JSON-safe lists.

    Parameters
    ----------
    a : array_like or None
        The array (None passes through).
    inf_as : {"string", None}
        How infinities are written (default ``None``: ``null``, like NaN).

    Returns
    -------
    list, dict or None
        Nested lists of :func:`json_float` values; a complex array becomes
        ``{"real": [...], "imag": [...]}``.

    Examples
    --------
    >>> json_array([1.0, np.nan]), json_array(np.array([1 + 2j]))
    ([1.0, None], {'real': [1.0], 'imag': [2.0]})
    """
    if a is None:
        return None
    a = np.asarray(a)
    if np.iscomplexobj(a):
        return {"real": json_array(a.real, inf_as=inf_as), "imag": json_array(a.imag, inf_as=inf_as)}
    if a.ndim == 0:
        return json_float(a, inf_as=inf_as) if a.dtype.kind in "fc" else a.item()
    if a.dtype.kind not in "fiu":
        return a.tolist()
    return [json_array(r, inf_as=inf_as) for r in a] if a.ndim > 1 else [
        json_float(x, inf_as=inf_as) if a.dtype.kind == "f" else x for x in a.tolist()]


def json_tree(x):
    """A nested result (dicts, lists, tuples, numpy scalars and arrays) with every non-finite float
    replaced by ``None``, numpy scalars by Python numbers and arrays by lists.

    Parameters
    ----------
    x : object
        The tree; other leaves (str, bool, None, objects) pass through unchanged.

    Returns
    -------
    object
        The same tree, JSON-safe where it held numbers (dictionary keys become strings).

    Examples
    --------
    >>> json_tree({"a": [1.0, float("inf")], 2: np.float64(3.5), "n": np.int64(4)})
    {'a': [1.0, None], '2': 3.5, 'n': 4}
    """
    if isinstance(x, dict):
        return {str(k): json_tree(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [json_tree(v) for v in x]
    if isinstance(x, np.ndarray):
        return json_tree(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (np.floating, float)):
        return float(x) if np.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x
