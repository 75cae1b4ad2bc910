"""The uncertain plant in the loop form used by the analyses: a :class:`Plant` dataclass and the
operations on it (closing and scaling blocks, the closed-loop matrix, the frequency response).

An uncertain state-space model (see :class:`mulft.UncertainStateSpace`) seen from its Delta
channels is

    xdot = A x + Bw w,   z = Cz x + Dzw w,   w = Delta z,

with the closed-loop matrix ``A(Delta) = A + Bw Delta (I - Dzw Delta)^-1 Cz`` and the frequency
response ``M(j w) = Dzw + Cz (j w I - A)^-1 Bw`` seen by Delta (Zhou, Doyle & Glover, *Robust and
Optimal Control*, 1996, Ch. 10-11). A :class:`Plant` holds ``(A, Bw, Cz, Dzw, structure)``; it also
unpacks like the 5-tuple ``a, b_w, c_z, d_zw, structure = plant``.

Examples
--------
>>> import numpy as np
>>> from mulft import BlockStructure, RealScalar
>>> p = Plant(np.array([[-1.0]]), np.array([[1.0]]), np.array([[1.0]]), np.zeros((1, 1)),
...           BlockStructure([RealScalar("k")]))
>>> float(p.closed_loop_a({"k": 0.5})[0, 0])
-0.5
>>> complex(p.freqresp([0.0])[0, 0, 0])
(1+0j)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from mulft.blocks import BlockStructure
from mulft.serialize import json_array

__all__ = ["Plant", "plant_blocks", "closed_loop_a", "close_blocks", "scale_blocks",
           "plant_freqresp", "default_frequency_grid", "as_2d", "check_plant"]


@dataclass(eq=False)
class Plant:
    """The loop form ``(A, Bw, Cz, Dzw, structure)`` of an uncertain state-space model.

    Parameters
    ----------
    a : ndarray, shape (nx, nx)
        State matrix ``A``.
    b_w : ndarray, shape (nx, nw)
        Input matrix of the Delta outputs ``w``.
    c_z : ndarray, shape (nz, nx)
        Output matrix of the Delta inputs ``z``.
    d_zw : ndarray, shape (nz, nw)
        Feedthrough from ``w`` to ``z``.
    structure : BlockStructure
        Structure of Delta, of shape ``(nw, nz)``.

    Notes
    -----
    The fields are checked (finite, 2-D, consistent shapes) on construction. A Plant unpacks and
    indexes like the tuple ``(a, b_w, c_z, d_zw, structure)``.
    """

    a: np.ndarray
    b_w: np.ndarray
    c_z: np.ndarray
    d_zw: np.ndarray
    structure: BlockStructure

    def __post_init__(self):
        self.a, self.b_w, self.c_z, self.d_zw = check_plant(self.a, self.b_w, self.c_z, self.d_zw)
        if tuple(self.structure.shape) != (self.b_w.shape[1], self.c_z.shape[0]):
            raise ValueError(
                f"structure shape {self.structure.shape} does not match (nw, nz) = "
                f"{(self.b_w.shape[1], self.c_z.shape[0])}"
            )

    # --- tuple behaviour ------------------------------------------------------------------
    def _fields(self) -> tuple:
        return (self.a, self.b_w, self.c_z, self.d_zw, self.structure)

    def __iter__(self):
        return iter(self._fields())

    def __len__(self) -> int:
        return 5

    def __getitem__(self, i):
        return self._fields()[i]

    # --- constructors ---------------------------------------------------------------------
    @classmethod
    def from_system(cls, sys) -> Plant:
        """The plant of an :class:`mulft.UncertainStateSpace` (see :func:`plant_blocks`).

        Parameters
        ----------
        sys : UncertainStateSpace, Plant or 5-tuple
            Any object with ``.a, .b_w, .c_z, .d_zw, .structure``, or such a tuple.
        """
        return plant_blocks(sys)

    # --- operations -----------------------------------------------------------------------
    def closed_loop_a(self, delta) -> np.ndarray:
        """``A + Bw Delta (I - Dzw Delta)^-1 Cz``.

        Parameters
        ----------
        delta : ndarray or dict
            A numeric Delta of shape ``(nw, nz)``, or normalised block values
            ``{name: value}`` (blocks not named are held at 0).
        """
        if isinstance(delta, Mapping):
            delta = self.structure.delta(delta, default=0)
        return closed_loop_a(self.a, self.b_w, self.c_z, self.d_zw, delta)

    def close(self, values: Mapping) -> Plant:
        """Close the named blocks at normalised values (see :func:`close_blocks`).

        Parameters
        ----------
        values : dict
            ``{block name: normalised value}``; the other blocks stay open.
        """
        return close_blocks(self.a, self.b_w, self.c_z, self.d_zw, self.structure, values)

    def scale(self, names, alpha: float) -> Plant:
        """The plant with the Delta of each named block scaled by ``alpha``.

        Parameters
        ----------
        names : iterable of str
            Blocks to scale.
        alpha : float
            The common factor.
        """
        b_w, d_zw = scale_blocks(self.b_w, self.d_zw, self.structure, {n: alpha for n in names})
        return Plant(self.a, b_w, self.c_z, d_zw, self.structure)

    def freqresp(self, omega) -> np.ndarray:
        """``M(j w)`` on the grid ``omega`` (rad/s), shape ``(n_w, nz, nw)``.

        Parameters
        ----------
        omega : array_like
            Frequencies in rad/s (``inf`` allowed).
        """
        return plant_freqresp(self.a, self.b_w, self.c_z, self.d_zw, omega)

    def to_dict(self) -> dict:
        """JSON-safe matrices and the block names and sizes."""
        return {"a": json_array(self.a), "b_w": json_array(self.b_w), "c_z": json_array(self.c_z),
                "d_zw": json_array(self.d_zw),
                "blocks": [{"name": b.name, "kind": b.kind, "rows": int(b.rows), "cols": int(b.cols)}
                           for b in self.structure.blocks]}


def as_2d(name, x, rows=None, cols=None):
    """A finite 2-D array with the given row / column counts, or a ValueError naming ``name``.

    Parameters
    ----------
    name : str
        Name of the argument in error messages.
    x : array_like
        The data.
    rows, cols : int, optional
        Required number of rows / columns.
    """
    x = np.asarray(x)
    if x.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array, got shape {x.shape}")
    if rows is not None and x.shape[0] != rows:
        raise ValueError(f"{name} must have {rows} rows, got shape {x.shape}")
    if cols is not None and x.shape[1] != cols:
        raise ValueError(f"{name} must have {cols} columns, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} contains NaN or inf")
    return x


def check_plant(a, b_w, c_z, d_zw):
    """Checked plant matrices ``(A, Bw, Cz, Dzw)`` (finite, 2-D, consistent shapes).

    Parameters
    ----------
    a, b_w, c_z, d_zw : array_like
        ``A`` (nx, nx), ``Bw`` (nx, nw), ``Cz`` (nz, nx), ``Dzw`` (nz, nw).
    """
    a = as_2d("A", a)
    if a.shape[0] != a.shape[1]:
        raise ValueError(f"A must be square, got shape {a.shape}")
    nx = a.shape[0]
    b_w = as_2d("Bw", b_w, rows=nx)
    c_z = as_2d("Cz", c_z, cols=nx)
    d_zw = as_2d("Dzw", d_zw, rows=c_z.shape[0], cols=b_w.shape[1])
    return a, b_w, c_z, d_zw


def closed_loop_a(a, b_w, c_z, d_zw, delta) -> np.ndarray:
    """``A + Bw Delta (I - Dzw Delta)^-1 Cz`` for a numeric Delta (shape ``(nw, nz)``).

    Parameters
    ----------
    a, b_w, c_z, d_zw : array_like
        Plant blocks ``A``, ``Bw``, ``Cz``, ``Dzw``.
    delta : ndarray, shape (nw, nz)
        The numeric Delta.

    Raises ValueError when ``I - Dzw Delta`` is singular (ill-posed loop).
    """
    a, b_w, c_z, d_zw = check_plant(a, b_w, c_z, d_zw)
    delta = np.asarray(delta)
    if delta.shape != (b_w.shape[1], c_z.shape[0]):
        raise ValueError(f"Delta must have shape {(b_w.shape[1], c_z.shape[0])}, got {delta.shape}")
    nz = c_z.shape[0]
    if nz == 0:
        return a.astype(complex if np.iscomplexobj(delta) else float)
    lhs = np.eye(nz) - d_zw @ delta
    if np.linalg.cond(lhs) > 1e14:
        raise ValueError("ill-posed loop: I - Dzw Delta is singular at this Delta")
    return a + b_w @ delta @ np.linalg.solve(lhs, c_z)


def plant_blocks(sys) -> Plant:
    """The :class:`Plant` ``(A, Bw, Cz, Dzw, structure)`` of an uncertain state-space model.

    Parameters
    ----------
    sys : UncertainStateSpace, Plant or 5-tuple
        An :class:`mulft.UncertainStateSpace` (or any object with ``.a, .b_w, .c_z, .d_zw,
        .structure``) or such a 5-tuple.
    """
    if isinstance(sys, tuple):
        if len(sys) != 5:
            raise ValueError("a plant tuple must be (A, Bw, Cz, Dzw, structure)")
        a, b_w, c_z, d_zw, st = sys
    else:
        missing = [n for n in ("a", "b_w", "c_z", "d_zw", "structure") if not hasattr(sys, n)]
        if missing:
            raise TypeError(
                f"expected an UncertainStateSpace-like object; {type(sys).__name__} lacks {missing}"
            )
        a, b_w, c_z, d_zw, st = sys.a, sys.b_w, sys.c_z, sys.d_zw, sys.structure
    return Plant(a, b_w, c_z, d_zw, st)


def close_blocks(a, b_w, c_z, d_zw, structure, values) -> Plant:
    """Close the named blocks at numeric (normalised) values; the others stay open.

    Parameters
    ----------
    a, b_w, c_z, d_zw : ndarray
        Plant blocks ``A``, ``Bw``, ``Cz``, ``Dzw``.
    structure : BlockStructure
        Structure of Delta.
    values : dict
        ``{block name: normalised value}`` of the blocks to close.

    Returns the :class:`Plant` ``(A', Bw', Cz', Dzw', structure')`` of the remaining blocks.
    Raises ValueError when the partial loop is ill-posed.
    """
    st = structure
    names = list(values)
    if not names:
        return Plant(a, b_w, c_z, d_zw, st)
    for n in names:
        st.index(n)  # KeyError on unknown names
    keep = [i for i, b in enumerate(st.blocks) if b.name not in values]
    shut = [i for i, b in enumerate(st.blocks) if b.name in values]
    w1 = np.concatenate([np.arange(st.row_offsets[i], st.row_offsets[i + 1]) for i in keep] or
                        [np.zeros(0, int)]).astype(int)
    z1 = np.concatenate([np.arange(st.col_offsets[i], st.col_offsets[i + 1]) for i in keep] or
                        [np.zeros(0, int)]).astype(int)
    w2 = np.concatenate([np.arange(st.row_offsets[i], st.row_offsets[i + 1]) for i in shut])
    z2 = np.concatenate([np.arange(st.col_offsets[i], st.col_offsets[i + 1]) for i in shut])
    sub = BlockStructure([st.blocks[i] for i in shut])
    d2 = sub.delta({st.blocks[i].name: values[st.blocks[i].name] for i in shut})
    lhs = np.eye(len(z2)) - d_zw[np.ix_(z2, w2)] @ d2
    if np.linalg.cond(lhs) > 1e14:
        raise ValueError(f"ill-posed loop when closing blocks {names} at the given values")
    gain = d2 @ np.linalg.inv(lhs)
    a2 = a + b_w[:, w2] @ gain @ c_z[z2]
    b2 = b_w[:, w1] + b_w[:, w2] @ gain @ d_zw[np.ix_(z2, w1)]
    c2 = c_z[z1] + d_zw[np.ix_(z1, w2)] @ gain @ c_z[z2]
    dd = d_zw[np.ix_(z1, w1)] + d_zw[np.ix_(z1, w2)] @ gain @ d_zw[np.ix_(z2, w1)]
    return Plant(a2, b2, c2, dd, BlockStructure([st.blocks[i] for i in keep]))


def scale_blocks(b_w, d_zw, structure, factors):
    """Plant with block ``name``'s Delta scaled by ``factors[name]`` (columns of Bw, Dzw).

    Parameters
    ----------
    b_w, d_zw : ndarray
        The plant blocks ``Bw`` and ``Dzw`` (their ``w`` columns are scaled).
    structure : BlockStructure
        Structure of Delta.
    factors : dict
        ``{block name: factor}``.

    Returns
    -------
    (ndarray, ndarray)
        Scaled copies of ``Bw`` and ``Dzw``.
    """
    b_w = np.array(b_w, dtype=np.result_type(b_w, float), copy=True)
    d_zw = np.array(d_zw, dtype=np.result_type(d_zw, float), copy=True)
    for name, f in factors.items():
        i = structure.index(name)
        sl = structure.row_slice(i)
        b_w[:, sl] *= f
        d_zw[:, sl] *= f
    return b_w, d_zw


def plant_freqresp(a, b_w, c_z, d_zw, omega) -> np.ndarray:
    """``M(j w) = Dzw + Cz (j w I - A)^-1 Bw`` for all ``w`` at once, shape ``(n_w, nz, nw)``.

    Parameters
    ----------
    a, b_w, c_z, d_zw : ndarray
        Plant blocks ``A``, ``Bw``, ``Cz``, ``Dzw``.
    omega : array_like
        Frequencies in rad/s.

    One batched LAPACK solve over the whole grid (no Python loop). ``w`` may contain ``inf``
    (then ``M = Dzw``). Raises ValueError when ``j w`` is an eigenvalue of ``A``.
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    if omega.ndim != 1 or np.any(np.isnan(omega)):
        raise ValueError("omega must be a 1-D array of frequencies in rad/s without NaN")
    nx = a.shape[0]
    out = np.empty((omega.size, c_z.shape[0], b_w.shape[1]), dtype=complex)
    out[:] = d_zw
    fin = np.isfinite(omega)
    if nx and np.any(fin):
        w = omega[fin]
        lhs = 1j * w[:, None, None] * np.eye(nx) - a[None]
        cond = np.linalg.cond(lhs)
        if np.any(cond > 1e15):
            bad = w[cond > 1e15]
            raise ValueError(f"j*omega is (numerically) a pole of the plant at omega = {bad[:3]}")
        sol = np.linalg.solve(lhs, np.broadcast_to(b_w.astype(complex), (w.size,) + b_w.shape))
        out[fin] += c_z @ sol
    return out


def default_frequency_grid(a, n: int = 200, *, per_mode: int = 25) -> np.ndarray:
    """Frequency grid (rad/s) built from the poles of ``A``.

    Parameters
    ----------
    a : array_like
        The state matrix.
    n : int
        Number of log-spaced base points.
    per_mode : int
        Points clustered around each lightly damped pole.

    ``omega = 0``, a log-spaced base from a decade below the slowest to a decade above the
    fastest mode, and ``per_mode`` points clustered within a few half-power bandwidths of each
    lightly damped pole (``omega_d (1 + k zeta)``, ``|k| <= 6``).
    """
    a = np.asarray(a)
    ev = np.linalg.eigvals(a) if a.size else np.zeros(0)
    wn = np.abs(ev)
    wn = wn[wn > 1e-12]
    lo, hi = (wn.min() / 10, wn.max() * 10) if wn.size else (1e-2, 1e2)
    if hi <= lo:
        hi = lo * 10
    pts = [np.zeros(1), np.geomspace(lo, hi, n)]
    for p in ev:
        wd = abs(p.imag)
        if wd <= 1e-12:
            continue
        zeta = max(-p.real / abs(p), 1e-5)
        if zeta < 0.3:
            k = np.sinh(np.linspace(-2.5, 2.5, per_mode)) / np.sinh(2.5) * 6
            pts.append(wd * (1 + k * zeta))
    grid = np.unique(np.concatenate(pts))
    return grid[grid >= 0]
