"""Upper linear fractional transformations (LFTs) and their algebra.

An :class:`LFT` represents the matrix-valued function of the block-diagonal perturbation Delta

    ``Fu(M, Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12``

with ``w = Delta z``, ``z = M11 w + M12 u``, ``y = M21 w + M22 u``. Delta has shape
``structure.shape = (nw, nz)``; ``M11`` is ``(nz, nw)``, ``M12`` ``(nz, n_in)``, ``M21`` ``(n_out, nw)``
and ``M22`` ``(n_out, n_in)``. Inside Delta, block ``i`` takes the rows ``structure.row_slice(i)``
(the ``w`` channels) and the columns ``structure.col_slice(i)`` (the ``z`` channels).

Values and the physical/normalised question
-------------------------------------------
Every block value is NORMALISED: a real parameter ``p = c + r*delta`` enters as ``delta`` in
[-1, 1]. :meth:`LFT.evaluate` takes normalised values under string keys; LFTs built from
:class:`mulft.Parameter` objects remember them (``lft.parameters``), so physical values can be given
with :meth:`LFT.evaluate_physical` (string keys) or with the Parameter object itself as the key in
:meth:`LFT.evaluate`. Values outside the admissible range raise unless ``allow_outside=True``.

Algebra
-------
``+ - @`` with LFTs, numbers and 2-D arrays (numpy arrays defer to LFTs), ``*`` and ``/`` by scalars
or 1x1 LFTs, integer powers ``**`` (negative ones through :func:`inv`), :func:`hstack`,
:func:`vstack`, :func:`block_diag`, :func:`inv`, :func:`feedback` and the Redheffer :func:`star`
product. Blocks with the same name are the same uncertainty: they merge into one repeated block
(kinds must agree; full complex blocks cannot be repeated). The kernels live in
:mod:`mulft.lft_algebra`, the public functions in :mod:`mulft.interconnect`.

Examples
--------
>>> import numpy as np
>>> from mulft import LFT, BlockStructure, RealScalar
>>> s = BlockStructure([RealScalar("d")])
>>> f = LFT([[0.5]], [[1.0]], [[1.0]], [[2.0]], s)      # 2 + d / (1 - 0.5 d)
>>> float(f.evaluate({"d": 0.4})[0, 0])
2.5
>>> g = f @ f + np.eye(1)
>>> g.multiplicities
{'d': 2}
>>> round(float(g.evaluate({"d": 0.4})[0, 0]), 12)
7.25
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping

import numpy as np

from mulft import lft_algebra
from mulft.blocks import BlockStructure
from mulft.lft_values import normalised_values
from mulft.loop import IllPosedLFTError, as_matrix, solve_loop
from mulft.reduction import reduce

__all__ = ["LFT", "as_lft"]

def as_lft(x) -> LFT:
    """Convert a number, 2-D array, :class:`mulft.Parameter` or LFT to an :class:`LFT`.

    >>> as_lft(3.0).shape
    (1, 1)

    Parameters
    ----------
    x : LFT, Parameter, number or array_like
        The value to convert.
    """
    if isinstance(x, LFT):
        return x
    if hasattr(x, "to_lft"):
        return x.to_lft()
    return LFT.constant(x)


def _coerce(x):
    """LFT for an operand, or None when the type is not supported (operator returns NotImplemented)."""
    if isinstance(x, LFT):
        return x
    if hasattr(x, "to_lft"):
        return x.to_lft()
    if isinstance(x, (numbers.Number, np.ndarray, np.generic, list, tuple)):
        return LFT.constant(x)
    return None



# --------------------------------------------------------------------------------------------
# the LFT class
# --------------------------------------------------------------------------------------------
class LFT:
    """Upper LFT ``Fu(M, Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12``.

    Parameters
    ----------
    M11, M12, M21, M22 : array_like
        Partition of M: ``M11`` (nz, nw), ``M12`` (nz, n_in), ``M21`` (n_out, nw), ``M22``
        (n_out, n_in), where ``(nw, nz) = structure.shape``. ``None`` or empty arrays stand for
        zero-size blocks.
    structure : BlockStructure, optional
        Structure of Delta (default: empty, a constant matrix).
    parameters : dict of str -> Parameter, optional
        Physical meaning of real scalar blocks (filled automatically by Parameter arithmetic).

    Attributes
    ----------
    M11, M12, M21, M22 : ndarray
    structure : BlockStructure
    shape : (int, int)
        Shape of the value ``(n_out, n_in)``.
    delta_size : int
        Total Delta rows (``structure.shape[0]``).
    multiplicities : dict
        ``{block name: rows}`` (the repetition of scalar blocks).
    parameters : dict
        ``{name: Parameter}`` for blocks built from parameters.

    Examples
    --------
    >>> from mulft import Parameter
    >>> k = Parameter("k", 2.0, 1.0, 3.0)            # k = 2 + 1*delta
    >>> f = 1 / k
    >>> round(float(f.evaluate({"k": 0.5})[0, 0]), 12)   # normalised delta = 0.5 -> k = 2.5
    0.4
    >>> round(float(f.evaluate_physical({"k": 2.5})[0, 0]), 12)
    0.4
    """

    __array_ufunc__ = None  # numpy operators defer to ours (A @ lft -> lft.__rmatmul__(A))

    def __init__(self, M11, M12, M21, M22, structure: BlockStructure | None = None,
                 parameters: Mapping | None = None):
        if structure is None:
            structure = BlockStructure()
        if not isinstance(structure, BlockStructure):
            raise TypeError(f"structure must be a BlockStructure, got {type(structure).__name__}")
        nw, nz = structure.shape
        M22 = as_matrix(M22, "M22")
        n_out, n_in = M22.shape
        self.M11 = as_matrix(M11, f"M11 (nz x nw for structure {structure})", (nz, nw))
        self.M12 = as_matrix(M12, "M12 (nz x n_in)", (nz, n_in))
        self.M21 = as_matrix(M21, "M21 (n_out x nw)", (n_out, nw))
        self.M22 = M22
        self.structure = structure
        params = dict(parameters or {})
        for name, p in params.items():
            if name not in structure:
                raise ValueError(f"parameter {name!r} has no block in the structure {structure}")
            if not structure[name].is_real:
                raise ValueError(f"parameter {name!r} must belong to a real scalar block")
            if getattr(p, "name", name) != name:
                raise ValueError(f"parameters[{name!r}] is named {p.name!r}")
        self._parameters = params

    # --- constructors ---------------------------------------------------------------------
    @classmethod
    def constant(cls, A) -> LFT:
        """A constant matrix as an LFT with empty structure.

        >>> LFT.constant([[1.0, 2.0]]).shape
        (1, 2)
        """
        A = as_matrix(A, "constant matrix")
        return cls(None, None, None, A, BlockStructure())

    @classmethod
    def from_matrix(cls, M, structure: BlockStructure, parameters=None) -> LFT:
        """Build from the whole matrix ``M = [[M11, M12], [M21, M22]]``.

        The partition follows ``structure``: ``M11`` is ``structure.shape[::-1]``.

        >>> from mulft import BlockStructure, RealScalar
        >>> f = LFT.from_matrix([[0.0, 1.0], [1.0, 0.0]], BlockStructure([RealScalar("a")]))
        >>> float(f.evaluate({"a": 0.3})[0, 0])
        0.3
        """
        M = as_matrix(M, "M")
        nw, nz = structure.shape
        if M.shape[0] < nz or M.shape[1] < nw:
            raise ValueError(f"M of shape {M.shape} is too small for Delta of shape {(nw, nz)}")
        return cls(M[:nz, :nw], M[:nz, nw:], M[nz:, :nw], M[nz:, nw:], structure, parameters)

    # --- properties -----------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return self.M22.shape

    @property
    def delta_size(self) -> int:
        return self.structure.shape[0]

    @property
    def multiplicities(self) -> dict[str, int]:
        return {b.name: int(b.rows) for b in self.structure.blocks}

    @property
    def names(self) -> list[str]:
        return self.structure.names

    @property
    def parameters(self) -> dict:
        return dict(self._parameters)

    @property
    def nominal(self) -> np.ndarray:
        """Value at Delta = 0 (every Parameter at its range CENTRE, not its nominal)."""
        return self.M22.copy()

    @property
    def is_constant(self) -> bool:
        return len(self.structure) == 0

    @property
    def matrix(self) -> np.ndarray:
        """The whole ``M = [[M11, M12], [M21, M22]]``."""
        return np.block([[self.M11, self.M12], [self.M21, self.M22]])

    def __repr__(self):
        blocks = ", ".join(f"{b.name}:{b.kind}x{b.rows}" if b.is_scalar
                           else f"{b.name}:full{b.rows}x{b.cols}" for b in self.structure)
        return f"LFT(shape={self.shape}, delta_size={self.delta_size}, blocks=[{blocks}])"

    # --- evaluation -----------------------------------------------------------------------
    def evaluate(self, values: Mapping, *, allow_outside: bool = False, default=None) -> np.ndarray:
        """Numeric value at NORMALISED block values.

        Parameters
        ----------
        values : dict
            ``{block name: normalised value}`` (a scalar for scalar blocks, a ``rows x cols``
            matrix for full blocks). A :class:`mulft.Parameter` as key takes its PHYSICAL value.
        allow_outside : bool
            Allow values outside the unit ball / the parameter range (extrapolation).
        default : None, number or 'nominal'
            Value of blocks not named in ``values``; None (default) makes a missing block an error;
            'nominal' puts Parameter blocks at their nominal and other blocks at 0.

        Returns
        -------
        ndarray, shape ``self.shape``

        Raises
        ------
        KeyError
            Unknown or missing block names.
        ValueError
            Values outside the range, NaN/inf, wrong shapes; :class:`IllPosedLFTError` when
            ``I - M11 Delta`` is singular.

        Examples
        --------
        >>> from mulft import Parameter
        >>> m = Parameter("m", 2.0, 1.0, 3.0)
        >>> f = m * m
        >>> float(f.evaluate({"m": -1.0})[0, 0])
        1.0
        >>> float(f.evaluate({m: 3.0})[0, 0])
        9.0
        """
        vals = normalised_values(self, values, allow_outside, default)
        try:
            return self._substitute(vals).M22
        except IllPosedLFTError as e:
            raise IllPosedLFTError(f"{e} at normalised values {vals}") from None

    def evaluate_physical(self, values: Mapping, *, allow_outside: bool = False,
                          default=None) -> np.ndarray:
        """Numeric value at PHYSICAL parameter values ``{parameter name: value}``.

        Only blocks built from :class:`mulft.Parameter` can be named here; use :meth:`evaluate`
        (normalised values, or Parameter keys) when other blocks are present.

        >>> from mulft import Parameter
        >>> q = Parameter("q", 10.0, 5.0, 15.0)
        >>> float((2 * q).evaluate_physical({"q": 12.0})[0, 0])
        24.0
        """
        vals = {}
        for name, v in values.items():
            if name not in self._parameters:
                if name in self.structure:
                    raise KeyError(f"block {name!r} has no physical Parameter; pass its normalised "
                                   "value to evaluate()")
                raise KeyError(f"unknown parameter {name!r}; this LFT has {sorted(self._parameters)}")
            vals[self._parameters[name]] = v
        return self.evaluate(vals, allow_outside=allow_outside, default=default)

    def evaluate_delta(self, delta) -> np.ndarray:
        """Value at a full Delta matrix (shape ``structure.shape``, structure not enforced).

        >>> from mulft import BlockStructure, RealScalar
        >>> f = LFT([[0.0]], [[1.0]], [[1.0]], [[1.0]], BlockStructure([RealScalar("a")]))
        >>> float(f.evaluate_delta([[0.5]])[0, 0])
        1.5
        """
        d = np.asarray(delta)
        if d.shape != self.structure.shape:
            raise ValueError(f"Delta must have shape {self.structure.shape}, got {d.shape}")
        if not np.all(np.isfinite(d)):
            raise ValueError("Delta contains NaN or inf")
        if d.size == 0:
            return self.M22.copy()
        loop = np.eye(self.M11.shape[0]) - self.M11 @ d
        (X,) = solve_loop(loop, [self.M12], "I - M11*Delta (ill-posed LFT)")
        return self.M22 + self.M21 @ (d @ X)

    def substitute(self, values: Mapping, *, allow_outside: bool = False) -> LFT:
        """Fix some blocks at normalised values (Parameter keys: physical); an LFT in the rest.

        >>> from mulft import Parameter
        >>> a, b = Parameter("a", 0, -1, 1), Parameter("b", 0, -1, 1)
        >>> g = (a * b).substitute({"a": 0.5})
        >>> g.names, float(g.evaluate({"b": 1.0})[0, 0])
        (['b'], 0.5)
        """
        vals = normalised_values(self, values, allow_outside, None, partial=True)
        return self._substitute(vals)

    def _substitute(self, vals: dict) -> LFT:
        spec = {n: (v, 0.0) for n, v in vals.items()}
        return lft_algebra.affine(self, spec)

    def scaled(self, factors: Mapping[str, float]) -> LFT:
        """Same function with ``Delta_i -> factor_i * Delta_i`` (``factor > 0``).

        A Parameter's range scales with its block (its centre stays), so physical values stay
        meaningful: with factor 2 the unit ball covers twice the range.

        >>> from mulft import Parameter
        >>> p = Parameter("p", 0.0, -1.0, 1.0)
        >>> float(p.to_lft().scaled({"p": 2.0}).evaluate({"p": 1.0})[0, 0])
        2.0
        """
        spec = {}
        for n, f in factors.items():
            if n not in self.structure:
                raise KeyError(f"unknown block {n!r}; this LFT has {self.names}")
            f = float(f)
            if not np.isfinite(f) or f <= 0:
                raise ValueError(f"scale factor for block {n!r} must be finite and > 0, got {f}")
            b = self.structure[n]
            spec[n] = (0.0 if b.is_scalar else np.zeros((b.rows, b.cols)), f)
        return lft_algebra.affine(self, spec)

    def recentered(self, intervals: Mapping[str, tuple[float, float]]) -> LFT:
        """Restrict real blocks to normalised sub-intervals ``[lo, hi]`` of [-1, 1].

        ``delta = (lo+hi)/2 + (hi-lo)/2 * delta'``; the new block is normalised on the sub-box
        (branch and bound). Parameters follow (their physical range shrinks).

        >>> from mulft import Parameter
        >>> p = Parameter("p", 0.0, -1.0, 1.0)
        >>> g = p.to_lft().recentered({"p": (0.0, 1.0)})
        >>> round(float(g.evaluate({"p": -1.0})[0, 0]), 12), g.parameters["p"].range
        (0.0, (0.0, 1.0))
        """
        spec = {}
        for n, iv in intervals.items():
            b = self.structure[n] if n in self.structure else None
            if b is None:
                raise KeyError(f"unknown block {n!r}; this LFT has {self.names}")
            if not b.is_real:
                raise ValueError(f"recentered applies to real scalar blocks; {n!r} is {b.kind}")
            lo, hi = (float(x) for x in iv)
            if not (np.isfinite(lo) and np.isfinite(hi)) or not lo < hi:
                raise ValueError(f"interval for {n!r} must satisfy lo < hi (finite), got {iv}")
            spec[n] = ((lo + hi) / 2, (hi - lo) / 2)
        return lft_algebra.affine(self, spec)

    # --- structure operations ---------------------------------------------------------------
    def minimal(self, tol: float | None = None, **kwargs) -> LFT:
        """Reduced LFT with the same function (see :func:`mulft.reduce`)."""
        return reduce(self, tol=tol, **kwargs)

    def __getitem__(self, key) -> LFT:
        if not isinstance(key, tuple):
            key = (key, slice(None))
        if len(key) != 2:
            raise IndexError("LFT indexing takes [rows, cols]")
        ri = np.atleast_1d(np.arange(self.shape[0])[key[0]])
        ci = np.atleast_1d(np.arange(self.shape[1])[key[1]])
        return LFT(self.M11, self.M12[:, ci], self.M21[ri], self.M22[np.ix_(ri, ci)],
                   self.structure, self._parameters)

    @property
    def T(self) -> LFT:
        """Transpose (scalar blocks only: Delta^T = Delta)."""
        if not all(b.is_scalar for b in self.structure):
            raise ValueError("transpose of an LFT with full blocks changes Delta; not supported")
        return LFT(self.M11.T, self.M21.T, self.M12.T, self.M22.T, self.structure, self._parameters)

    # --- arithmetic (the kernels live in mulft.lft_algebra) ---------------------------------
    def __pos__(self):
        return self

    def __neg__(self):
        return LFT(self.M11, self.M12, -self.M21, -self.M22, self.structure, self._parameters)

    def __add__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return lft_algebra.add(self, o)

    def __radd__(self, other):
        o = _coerce(other)
        return NotImplemented if o is None else o.__add__(self)

    def __sub__(self, other):
        o = _coerce(other)
        return NotImplemented if o is None else self.__add__(-o)

    def __rsub__(self, other):
        o = _coerce(other)
        return NotImplemented if o is None else o.__add__(-self)

    def __matmul__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return lft_algebra.matmul(self, o)

    def __rmatmul__(self, other):
        o = _coerce(other)
        return NotImplemented if o is None else o.__matmul__(self)

    def __mul__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        return lft_algebra.mul(self, o)

    def __rmul__(self, other):
        o = _coerce(other)
        return NotImplemented if o is None else o.__mul__(self)

    def __truediv__(self, other):
        o = _coerce(other)
        if o is None:
            return NotImplemented
        if o.shape != (1, 1):
            raise TypeError(f"division by a non-scalar of shape {o.shape}; use inv() and '@'")
        return self * lft_algebra.inverse(o)

    def __rtruediv__(self, other):
        o = _coerce(other)
        return NotImplemented if o is None else o.__truediv__(self)

    def __pow__(self, n):
        return lft_algebra.power(self, n)

    def inv(self) -> LFT:
        """Inverse function (see :func:`mulft.inv`)."""
        return lft_algebra.inverse(self)

