"""Uncertain real parameters (MATLAB ``ureal``-like) and polynomial LFTs.

A :class:`Parameter` is a real quantity ``p`` known to lie in ``[lower, upper]``. It is normalised
as ``p = c + r*delta`` with ``c = (lower+upper)/2``, ``r = (upper-lower)/2`` and ``|delta| <= 1``
(the normalisation of Zhou, Doyle & Glover (1996), Ch. 10); the nominal value is kept for
reporting and need not be the centre.

Arithmetic on Parameters, numbers, numpy arrays and :class:`mulft.LFT` objects yields LFTs whose
real scalar block is named after the parameter, so ``K0 * (1 + 0.1*ds)``, ``A0 + Ma*A1 + Ma**2*A2``
and ``inv(M0 + dm*M1)`` are all LFTs. They carry the Parameter objects (``lft.parameters``), so
physical values can be used for evaluation (``lft.evaluate_physical``).

Examples
--------
>>> import numpy as np
>>> from mulft import Parameter
>>> ma = Parameter("Ma", 0.8, 0.7, 0.9)
>>> A0, A1, A2 = np.eye(2), np.diag([1.0, 2.0]), np.diag([0.5, 0.0])
>>> A = A0 + ma * A1 + ma**2 * A2
>>> np.allclose(A.evaluate_physical({"Ma": 0.75}), A0 + 0.75 * A1 + 0.75**2 * A2)
True
>>> A.minimal().multiplicities
{'Ma': 3}
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence

import numpy as np

from mulft.blocks import BlockStructure, RealScalar
from mulft.interconnect import inv
from mulft.lft import LFT, as_lft
from mulft.loop import RANGE_TOL

__all__ = ["Parameter", "polynomial_lft"]


def _finite_float(x, what: str) -> float:
    try:
        v = float(x)
    except (TypeError, ValueError):
        raise TypeError(f"{what} must be a real number, got {x!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"{what} must be finite, got {x!r}")
    return v


def _offsets(spec, what: str) -> tuple[float, float]:
    """MATLAB-style ``d`` (symmetric) or ``[-a, b]`` offsets -> (lo_offset <= 0, hi_offset >= 0)."""
    arr = np.atleast_1d(np.asarray(spec, dtype=float))
    if arr.shape == (1,):
        d = _finite_float(arr[0], what)
        if d <= 0:
            raise ValueError(f"{what} must be > 0 (an empty range otherwise), got {d}")
        return -d, d
    if arr.shape != (2,):
        raise ValueError(f"{what} must be a number or a pair [-a, b], got shape {arr.shape}")
    lo, hi = (_finite_float(v, what) for v in arr)
    if lo > 0 or hi < 0 or lo >= hi:
        raise ValueError(f"{what} pair must be [-a, b] with a, b >= 0, not both 0; got {spec!r}")
    return lo, hi


class Parameter:
    """Uncertain real parameter ``p = c + r*delta``, ``|delta| <= 1``.

    Parameters
    ----------
    name : str
        Block name (the Delta block it becomes).
    nominal : float
        Nominal value (reporting; ``.center`` is what the LFT is built about).
    lower, upper : float, optional
        Range ``[lower, upper]`` with ``lower < upper``, containing ``nominal``.
    percent : float or (float, float), optional
        Range as percent of ``|nominal|``: ``10`` -> ``nominal*(1 -+ 0.1)``, ``[-5, 10]``
        -> -5 %/+10 %.
    plusminus : float or (float, float), optional
        Range as absolute offsets: ``0.1`` -> ``nominal -+ 0.1``, ``[-0.1, 0.2]``.

    Exactly one of (lower and upper), percent, plusminus is given.

    Raises
    ------
    ValueError
        Empty range (``lower >= upper``), nominal outside the range, NaN/inf.

    Examples
    --------
    >>> p = Parameter("k", 2.0, percent=10)
    >>> p.range, p.center, round(p.radius, 12)
    ((1.8, 2.2), 2.0, 0.2)
    >>> p.physical(0.5), round(p.normalised(2.1), 12)
    (2.1, 0.5)
    """

    __array_ufunc__ = None
    __slots__ = ("name", "nominal", "lower", "upper")

    def __init__(self, name: str, nominal, lower=None, upper=None, *, percent=None,
                 plusminus=None):
        if not isinstance(name, str) or not name:
            raise ValueError(f"parameter name must be a non-empty string, got {name!r}")
        nominal = _finite_float(nominal, f"parameter {name!r}: nominal")
        given = [lower is not None or upper is not None, percent is not None,
                 plusminus is not None]
        if sum(given) != 1:
            raise ValueError(f"parameter {name!r}: give exactly one of (lower, upper), percent, "
                             "plusminus")
        if given[0]:
            if lower is None or upper is None:
                raise ValueError(f"parameter {name!r}: give both lower and upper")
            lo = _finite_float(lower, f"parameter {name!r}: lower")
            hi = _finite_float(upper, f"parameter {name!r}: upper")
        elif given[1]:
            a, b = _offsets(percent, f"parameter {name!r}: percent")
            if nominal == 0:
                raise ValueError(f"parameter {name!r}: a percent range of a zero nominal is empty")
            lo, hi = nominal + abs(nominal) * a / 100, nominal + abs(nominal) * b / 100
        else:
            a, b = _offsets(plusminus, f"parameter {name!r}: plusminus")
            lo, hi = nominal + a, nominal + b
        if not lo < hi:
            raise ValueError(f"parameter {name!r}: empty range, need lower < upper, got "
                             f"[{lo}, {hi}]")
        tol = 1e-12 * max(abs(lo), abs(hi))
        if not lo - tol <= nominal <= hi + tol:
            raise ValueError(f"parameter {name!r}: nominal {nominal} outside range [{lo}, {hi}]")
        self._set(name, nominal, lo, hi)

    def _set(self, name, nominal, lo, hi):
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "nominal", float(nominal))
        object.__setattr__(self, "lower", float(lo))
        object.__setattr__(self, "upper", float(hi))

    def __setattr__(self, key, value):
        raise AttributeError("Parameter is immutable")

    @classmethod
    def _unchecked(cls, name, nominal, lo, hi) -> Parameter:
        p = object.__new__(cls)
        p._set(name, nominal, lo, hi)
        return p

    def _reparametrised(self, c: float, r: float) -> Parameter:
        """Parameter of ``delta = c + r*delta'`` (the nominal may fall outside the new range)."""
        center = self.center + self.radius * c
        rad = self.radius * r
        return Parameter._unchecked(self.name, self.nominal, center - rad, center + rad)

    # --- value semantics ---------------------------------------------------------------------
    def __eq__(self, other):
        if not isinstance(other, Parameter):
            return NotImplemented
        return (self.name, self.nominal, self.lower, self.upper) == (
            other.name, other.nominal, other.lower, other.upper)

    def __hash__(self):
        return hash((Parameter, self.name, self.nominal, self.lower, self.upper))

    def __repr__(self):
        return (f"Parameter({self.name!r}, nominal={self.nominal:.6g}, "
                f"range=[{self.lower:.6g}, {self.upper:.6g}])")

    def __reduce__(self):
        return (Parameter._unchecked, (self.name, self.nominal, self.lower, self.upper))

    # --- normalisation -------------------------------------------------------------------------
    @property
    def center(self) -> float:
        return 0.5 * (self.lower + self.upper)

    @property
    def radius(self) -> float:
        return 0.5 * (self.upper - self.lower)

    @property
    def range(self) -> tuple[float, float]:
        return (self.lower, self.upper)

    @property
    def nominal_delta(self) -> float:
        """Normalised value of the nominal."""
        return self.normalised(self.nominal)

    def physical(self, delta):
        """Physical value ``c + r*delta`` (scalar or array)."""
        out = self.center + self.radius * np.asarray(delta, dtype=float)
        return float(out) if out.ndim == 0 else out

    def normalised(self, value):
        """Normalised value ``(value - c) / r`` (scalar or array)."""
        out = (np.asarray(value, dtype=float) - self.center) / self.radius
        return float(out) if out.ndim == 0 else out

    def check(self, value, *, allow_outside: bool = False) -> float:
        """Validate a physical value (finite real, inside the range unless allow_outside)."""
        v = _finite_float(value, f"value of parameter {self.name!r}")
        if not allow_outside and abs(self.normalised(v)) > 1 + RANGE_TOL:
            raise ValueError(f"value {v:.6g} of parameter {self.name!r} is outside its range "
                             f"[{self.lower:.6g}, {self.upper:.6g}]; pass allow_outside=True to "
                             "extrapolate")
        return v

    def scaled(self, factor: float) -> Parameter:
        """Same centre, radius times ``factor`` (> 0)."""
        f = _finite_float(factor, "factor")
        if f <= 0:
            raise ValueError(f"factor must be > 0, got {f}")
        return self._reparametrised(0.0, f)

    def to_dict(self) -> dict:
        return {"name": self.name, "nominal": self.nominal, "lower": self.lower,
                "upper": self.upper, "center": self.center, "radius": self.radius}

    # --- LFT ------------------------------------------------------------------------------------
    def to_lft(self) -> LFT:
        """``p = c + r*delta`` as a 1x1 LFT (``M11 = 0``, ``M12 = M21 = sqrt(r)``, ``M22 = c``)."""
        s = np.sqrt(self.radius)
        return LFT([[0.0]], [[s]], [[s]], [[self.center]], BlockStructure([RealScalar(self.name)]),
                   {self.name: self})

    @property
    def shape(self) -> tuple[int, int]:
        return (1, 1)

    def __neg__(self):
        return -self.to_lft()

    def __pos__(self):
        return self.to_lft()

    def __add__(self, o):
        return self.to_lft().__add__(o)

    def __radd__(self, o):
        return self.to_lft().__radd__(o)

    def __sub__(self, o):
        return self.to_lft().__sub__(o)

    def __rsub__(self, o):
        return self.to_lft().__rsub__(o)

    def __mul__(self, o):
        return self.to_lft().__mul__(o)

    def __rmul__(self, o):
        return self.to_lft().__rmul__(o)

    def __matmul__(self, o):
        return self.to_lft().__matmul__(o)

    def __rmatmul__(self, o):
        return self.to_lft().__rmatmul__(o)

    def __truediv__(self, o):
        return self.to_lft().__truediv__(o)

    def __rtruediv__(self, o):
        return self.to_lft().__rtruediv__(o)

    def __pow__(self, n):
        return self.to_lft().__pow__(n)


def _horner(coeffs: Sequence[LFT], x: LFT) -> LFT:
    """``sum_k x^k coeffs[k]`` (scalar x) by Horner's rule."""
    acc = coeffs[-1]
    for c in reversed(coeffs[:-1]):
        acc = c + x * acc
    return acc


def polynomial_lft(coeffs, param, negative=None, *, minimal: bool = True,
                   tol: float | None = None) -> LFT:
    """Matrix polynomial ``sum_k p^k C_k`` (plus ``sum_j p^-j D_j``) as a (minimal) LFT.

    Parameters
    ----------
    coeffs : sequence or dict
        ``[C_0, C_1, ..., C_P]`` (numbers, arrays of one shape, or LFTs in other parameters), or a
        dict ``{power: C}`` where powers may be negative integers.
    param : Parameter or 1x1 LFT
        The variable ``p``.
    negative : sequence, optional
        ``[D_1, ..., D_Q]``: coefficients of ``p^-1, ..., p^-Q`` (needs ``p`` bounded away from 0:
        the range centre must be non-zero).
    minimal : bool
        Reduce the result (:func:`mulft.reduce`); for one parameter the repetition is then the
        block-Hankel rank of ``C_1..C_P`` plus that of ``D_1..D_Q``.
    tol : float, optional
        Reduction tolerance.

    Examples
    --------
    >>> import numpy as np
    >>> ma = Parameter("Ma", 0.8, 0.6, 1.0)
    >>> f = polynomial_lft([1.0, 2.0, 3.0], ma, negative=[0.5])
    >>> x = 0.9
    >>> round(float(f.evaluate_physical({"Ma": x})[0, 0]), 10) == round(1 + 2*x + 3*x**2 + 0.5/x, 10)
    True
    >>> f.multiplicities
    {'Ma': 3}
    """
    x = as_lft(param)
    if x.shape != (1, 1):
        raise ValueError(f"the polynomial variable must be a scalar, got shape {x.shape}")
    if isinstance(coeffs, Mapping):
        pos_d, neg_d = {}, {}
        for k, c in coeffs.items():
            if not isinstance(k, (numbers.Integral, np.integer)):
                raise TypeError(f"polynomial powers must be integers, got {k!r}")
            (pos_d if k >= 0 else neg_d)[int(abs(k))] = c
        if negative is not None:
            raise ValueError("give negative powers either in the dict or in negative=, not both")
        pos = [pos_d.get(k, 0.0) for k in range(max(pos_d) + 1)] if pos_d else []
        neg = [neg_d.get(k, 0.0) for k in range(1, max(neg_d) + 1)] if neg_d else []
    else:
        pos = list(coeffs)
        neg = [] if negative is None else list(negative)
    if not pos and not neg:
        raise ValueError("polynomial_lft needs at least one coefficient")
    terms = [as_lft(c) for c in pos + neg]
    shapes = {t.shape for t in terms} - {(1, 1)}
    if len(shapes) > 1:
        raise ValueError(f"coefficients have different shapes {sorted(shapes)}")
    shape = shapes.pop() if shapes else (1, 1)
    zero = LFT.constant(np.zeros(shape))

    def full(t):
        return t if t.shape == shape else t * np.ones(shape)

    pos_l = [full(t) for t in terms[: len(pos)]]
    neg_l = [full(t) for t in terms[len(pos) :]]
    out = _horner(pos_l, x) if pos_l else zero
    if neg_l:
        xi = inv(x)
        out = out + xi * _horner(neg_l, xi)
    return out.minimal(tol=tol) if minimal else out
