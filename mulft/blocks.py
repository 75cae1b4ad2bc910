"""Delta block structures: repeated real scalars, repeated complex scalars, full complex blocks.

Conventions (as in Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, Ch. 11):

* A structure holds blocks ``Delta_i`` of size ``rows_i x cols_i``; the full perturbation is
  ``Delta = diag(Delta_1, ..., Delta_N)`` of size ``(sum rows) x (sum cols)``.
* The matrix seen by Delta, ``M``, is ``(sum cols) x (sum rows)`` so that ``I - M Delta`` is square
  (MATLAB ``mussv`` convention).
* MATLAB ``blk`` rows: ``[-r, 0]`` repeated real scalar (r x r), ``[r, 0]`` repeated complex scalar,
  ``[r, c]`` full complex block (r x c). ``[1, 0]`` means the same as ``[1, 1]`` for a 1 x 1 complex
  block; ``[-1, +-1]`` is read as ``[-1, 0]``.

Examples
--------
>>> s = BlockStructure([RealScalar("q", 3), ComplexFull("w", 1, 2)])
>>> s.shape
(4, 5)
>>> s.to_blk().tolist()
[[-3, 0], [1, 2]]
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

__all__ = ["Block", "RealScalar", "ComplexScalar", "ComplexFull", "BlockStructure"]


@dataclass(frozen=True)
class Block:
    """One block of a Delta structure. Use the subclasses.

    Parameters
    ----------
    name : str
        Block name (blocks of the same name are the same uncertainty).
    rows, cols : int
        Size of the block (``w`` rows, ``z`` columns).
    """

    name: str
    rows: int
    cols: int
    kind = "abstract"

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"block name must be a non-empty string, got {self.name!r}")
        for attr in ("rows", "cols"):
            v = getattr(self, attr)
            if not isinstance(v, (int, np.integer)) or v < 1:
                raise ValueError(f"block {self.name!r}: {attr} must be a positive integer, got {v!r}")

    @property
    def is_real(self) -> bool:
        return self.kind == "real"

    @property
    def is_scalar(self) -> bool:
        """True for repeated scalar blocks (real or complex): Delta_i = delta * I."""
        return self.kind in ("real", "complex")

    @property
    def size(self) -> int:
        """Repetition of a scalar block (rows of a full block)."""
        return self.rows

    def with_size(self, size: int) -> Block:
        """Same kind and name, new repetition (scalar blocks only)."""
        if not self.is_scalar:
            raise ValueError(f"block {self.name!r} is a full block; it has no repetition")
        return type(self)(self.name, size)

    def matrix(self, value) -> np.ndarray:
        """The block matrix Delta_i for a value (a scalar for scalar blocks, a matrix for full)."""
        raise NotImplementedError

    def sample(self, rng: np.random.Generator, radius: float = 1.0) -> np.ndarray:
        """A random admissible value with norm <= radius (uniform in the real interval,
        on/in the disc for complex scalars, a random matrix of norm radius for full blocks)."""
        raise NotImplementedError

    def to_blk(self) -> list[int]:
        raise NotImplementedError


@dataclass(frozen=True, init=False)
class RealScalar(Block):
    """Repeated real scalar ``delta * I_size`` with ``delta`` in [-1, 1] (normalised).

    Parameters
    ----------
    name : str
        Block name.
    size : int
        Repetition (``delta * I_size``).
    """

    kind = "real"

    def __init__(self, name: str, size: int = 1):
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "rows", size)
        object.__setattr__(self, "cols", size)
        self.__post_init__()

    def matrix(self, value) -> np.ndarray:
        v = np.asarray(value)
        if v.ndim != 0:
            raise ValueError(f"real scalar block {self.name!r} takes a scalar value, got shape {v.shape}")
        if np.iscomplexobj(v) and v.imag != 0:
            raise ValueError(f"real scalar block {self.name!r} got a complex value {value!r}")
        v = float(np.real(v))
        if not np.isfinite(v):
            raise ValueError(f"block {self.name!r}: value must be finite, got {value!r}")
        return v * np.eye(self.rows)

    def sample(self, rng, radius=1.0):
        return self.matrix(rng.uniform(-radius, radius))

    def to_blk(self):
        return [-self.rows, 0]

    def __repr__(self):
        return f"RealScalar({self.name!r}, {self.rows})"


@dataclass(frozen=True, init=False)
class ComplexScalar(Block):
    """Repeated complex scalar ``delta * I_size`` with ``|delta| <= 1``.

    Parameters
    ----------
    name : str
        Block name.
    size : int
        Repetition (``delta * I_size``).
    """

    kind = "complex"

    def __init__(self, name: str, size: int = 1):
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "rows", size)
        object.__setattr__(self, "cols", size)
        self.__post_init__()

    def matrix(self, value) -> np.ndarray:
        v = np.asarray(value)
        if v.ndim != 0:
            raise ValueError(
                f"complex scalar block {self.name!r} takes a scalar value, got shape {v.shape}"
            )
        v = complex(v)
        if not np.isfinite(v):
            raise ValueError(f"block {self.name!r}: value must be finite, got {value!r}")
        return v * np.eye(self.rows, dtype=complex)

    def sample(self, rng, radius=1.0):
        r = radius * np.sqrt(rng.uniform())
        return self.matrix(r * np.exp(2j * np.pi * rng.uniform()))

    def to_blk(self):
        return [self.rows, 0]

    def __repr__(self):
        return f"ComplexScalar({self.name!r}, {self.rows})"


@dataclass(frozen=True, init=False)
class ComplexFull(Block):
    """Full complex block ``rows x cols`` with ``sigma_max <= 1``.

    Parameters
    ----------
    name : str
        Block name.
    rows : int
        Rows (``w`` channels).
    cols : int, optional
        Columns (``z`` channels; default ``rows``).
    """

    kind = "full"

    def __init__(self, name: str, rows: int = 1, cols: int | None = None):
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "rows", rows)
        object.__setattr__(self, "cols", rows if cols is None else cols)
        self.__post_init__()

    def matrix(self, value) -> np.ndarray:
        v = np.asarray(value, dtype=complex)
        if v.ndim == 0 and self.rows == self.cols == 1:
            v = v.reshape(1, 1)
        if v.shape != (self.rows, self.cols):
            raise ValueError(
                f"full block {self.name!r} needs a {self.rows}x{self.cols} value, got shape {v.shape}"
            )
        if not np.all(np.isfinite(v)):
            raise ValueError(f"block {self.name!r}: value must be finite")
        return v

    def sample(self, rng, radius=1.0):
        x = rng.standard_normal((self.rows, self.cols)) + 1j * rng.standard_normal(
            (self.rows, self.cols)
        )
        return radius * x / np.linalg.norm(x, 2)

    def to_blk(self):
        return [self.rows, self.cols]

    def __repr__(self):
        return f"ComplexFull({self.name!r}, {self.rows}, {self.cols})"


class BlockStructure:
    """An ordered list of uniquely named blocks.

    Parameters
    ----------
    blocks : iterable of Block

    Attributes
    ----------
    blocks : tuple of Block
    shape : (int, int)
        Shape of Delta, ``(sum rows, sum cols)``. The matrix M is ``shape[::-1]``.
    row_offsets, col_offsets : ndarray of int
        Start of each block in Delta's rows / columns (length ``len(blocks) + 1``).
    """

    def __init__(self, blocks: Iterable[Block] = ()):
        blocks = tuple(blocks)
        for b in blocks:
            if not isinstance(b, Block):
                raise TypeError(f"BlockStructure takes Block objects, got {type(b).__name__}")
        names = [b.name for b in blocks]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"duplicate block names in structure: {dup}")
        self.blocks = blocks
        self.row_offsets = np.concatenate([[0], np.cumsum([b.rows for b in blocks])]).astype(int)
        self.col_offsets = np.concatenate([[0], np.cumsum([b.cols for b in blocks])]).astype(int)

    # --- basic properties -------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        return int(self.row_offsets[-1]), int(self.col_offsets[-1])

    @property
    def names(self) -> list[str]:
        return [b.name for b in self.blocks]

    @property
    def is_real(self) -> bool:
        """True when every block is a real scalar."""
        return all(b.is_real for b in self.blocks)

    @property
    def is_square(self) -> bool:
        return all(b.rows == b.cols for b in self.blocks)

    def __len__(self):
        return len(self.blocks)

    def __iter__(self):
        return iter(self.blocks)

    def __getitem__(self, key) -> Block:
        if isinstance(key, str):
            return self.blocks[self.index(key)]
        return self.blocks[key]

    def __contains__(self, name) -> bool:
        return name in self.names

    def __eq__(self, other):
        return isinstance(other, BlockStructure) and self.blocks == other.blocks

    def __hash__(self):
        return hash(self.blocks)

    def __repr__(self):
        return f"BlockStructure([{', '.join(repr(b) for b in self.blocks)}])"

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"unknown block {name!r}; structure has {self.names}") from None

    def row_slice(self, i: int) -> slice:
        return slice(int(self.row_offsets[i]), int(self.row_offsets[i + 1]))

    def col_slice(self, i: int) -> slice:
        return slice(int(self.col_offsets[i]), int(self.col_offsets[i + 1]))

    # --- MATLAB blk ---------------------------------------------------------------------
    @classmethod
    def from_blk(cls, blk, names: Iterable[str] | None = None) -> BlockStructure:
        """Build from a MATLAB ``blk`` array (N x 2). Names default to ``d1, d2, ...``."""
        try:
            blk = np.asarray(blk, dtype=float)
        except (TypeError, ValueError):
            raise TypeError(f"blk must be an N x 2 array of integers, got {blk!r}") from None
        if blk.ndim != 2 or blk.shape[1] != 2 or blk.shape[0] == 0:
            raise ValueError(f"blk must be an N x 2 integer array with N >= 1, got shape {blk.shape}")
        if not np.all(np.isfinite(blk)) or not np.all(blk == np.round(blk)):
            raise ValueError(f"blk entries must be integers, got {blk.tolist()}")
        blk = blk.astype(int)
        names = [f"d{i + 1}" for i in range(len(blk))] if names is None else list(names)
        if len(names) != len(blk):
            raise ValueError(f"{len(names)} names given for {len(blk)} blk rows")
        blocks = []
        for (r, c), name in zip(blk, names):
            if r < 0:
                if abs(c) > 1 or (c != 0 and r != -1):
                    raise ValueError(f"blk row [{r}, {c}]: real blocks must be [-r, 0]")
                blocks.append(RealScalar(name, -r))
            elif r == 0:
                raise ValueError(f"blk row [{r}, {c}]: zero-size block")
            elif c == 0:
                blocks.append(ComplexScalar(name, r))
            elif c < 0:
                raise ValueError(f"blk row [{r}, {c}]: negative column count")
            else:
                blocks.append(ComplexFull(name, r, c))
        return cls(blocks)

    def to_blk(self) -> np.ndarray:
        """MATLAB ``blk`` array (N x 2, int)."""
        return np.array([b.to_blk() for b in self.blocks], dtype=int).reshape(-1, 2)

    # --- building Delta -----------------------------------------------------------------
    def assemble(self, block_values: Iterable[np.ndarray]) -> np.ndarray:
        """Block-diagonal Delta from one matrix per block (in order)."""
        vals = list(block_values)
        if len(vals) != len(self.blocks):
            raise ValueError(f"need {len(self.blocks)} block values, got {len(vals)}")
        complex_ = any(np.iscomplexobj(v) for v in vals)
        out = np.zeros(self.shape, dtype=complex if complex_ else float)
        for i, (b, v) in enumerate(zip(self.blocks, vals)):
            v = np.asarray(v)
            if v.shape != (b.rows, b.cols):
                raise ValueError(f"block {b.name!r} needs shape {(b.rows, b.cols)}, got {v.shape}")
            out[self.row_slice(i), self.col_slice(i)] = v
        return out

    def delta(self, values: Mapping[str, object], *, default=None) -> np.ndarray:
        """Delta from named values: ``{"q": 0.3, "w": [[0.1j, 0.2]]}``.

        Every block must be named unless ``default`` (e.g. 0) is given; unknown names raise.
        """
        unknown = sorted(set(values) - set(self.names))
        if unknown:
            raise KeyError(f"unknown block name(s) {unknown}; structure has {self.names}")
        mats = []
        for b in self.blocks:
            if b.name in values:
                mats.append(b.matrix(values[b.name]))
            elif default is not None:
                mats.append(b.matrix(default if b.is_scalar else np.full((b.rows, b.cols), default)))
            else:
                raise KeyError(f"no value given for block {b.name!r}")
        return self.assemble(mats)

    def split(self, delta: np.ndarray) -> list[np.ndarray]:
        """The diagonal blocks of a full Delta matrix."""
        delta = np.asarray(delta)
        if delta.shape != self.shape:
            raise ValueError(f"Delta must have shape {self.shape}, got {delta.shape}")
        return [delta[self.row_slice(i), self.col_slice(i)] for i in range(len(self.blocks))]

    def block_norms(self, delta: np.ndarray) -> np.ndarray:
        """Spectral norm of each diagonal block."""
        return np.array([np.linalg.norm(d, 2) if d.size else 0.0 for d in self.split(delta)])

    def is_admissible(self, delta: np.ndarray, *, radius: float = 1.0, rtol: float = 1e-9) -> bool:
        """True when delta has this structure (zero off the blocks, scalar blocks = delta*I, real
        blocks real) and every block norm is <= radius (1 + rtol)."""
        delta = np.asarray(delta)
        if delta.shape != self.shape:
            return False
        scale = max(np.max(np.abs(delta)) if delta.size else 0.0, 1e-300)
        tol = 1e-12 * scale
        mask = np.zeros(self.shape, dtype=bool)
        for i, b in enumerate(self.blocks):
            mask[self.row_slice(i), self.col_slice(i)] = True
            d = delta[self.row_slice(i), self.col_slice(i)]
            if b.is_scalar:
                s = d[0, 0]
                if np.max(np.abs(d - s * np.eye(b.rows))) > tol:
                    return False
                if b.is_real and abs(np.imag(s)) > tol:
                    return False
        if np.any(np.abs(delta[~mask]) > tol):
            return False
        return bool(np.all(self.block_norms(delta) <= radius * (1 + rtol)))

    def sample(self, rng: np.random.Generator | int | None = None, radius: float = 1.0) -> np.ndarray:
        """A random admissible Delta with every block norm <= radius."""
        rng = np.random.default_rng(rng)
        return self.assemble([b.sample(rng, radius) for b in self.blocks])

    def sample_values(self, rng=None, radius: float = 1.0) -> dict[str, object]:
        """Random named values (scalars for scalar blocks, matrices for full blocks)."""
        rng = np.random.default_rng(rng)
        out = {}
        for b in self.blocks:
            m = b.sample(rng, radius)
            out[b.name] = m[0, 0] if b.is_scalar else m
        return out

    def to_dict(self) -> dict:
        return {
            "blocks": [
                {"name": b.name, "kind": b.kind, "rows": int(b.rows), "cols": int(b.cols)}
                for b in self.blocks
            ]
        }
