"""Tabulated generalised aerodynamic forces Q(ik, Mach).

Convention: reduced frequency ``k = omega * b_ref / V`` with ``b_ref`` [m]
stored on the table (NASTRAN: ``b_ref = REFC / 2``); the generalised aerodynamic force on the modal
coordinates is ``q * Q(ik) * eta`` with ``q = rho V^2 / 2`` [Pa].

Examples
--------
>>> import numpy as np
>>> k = np.array([0.0, 0.5, 1.0])
>>> Q = np.stack([np.eye(2) * (1 + 1j * kk) for kk in k])
>>> t = GAFTable(k, Q, b_ref=1.0)
>>> complex(t.interpolate(0.25)[0, 0])
(1+0.25j)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["GAFTable"]


@dataclass
class GAFTable:
    """Generalised aerodynamic force table.

    Parameters
    ----------
    k : (n_k,) array
        Reduced frequencies ``omega b_ref / V``, strictly increasing, >= 0.
    Q : array, (n_mach, n_k, n, n) or (n_k, n, n)
        Complex generalised aerodynamic coefficients (force per unit dynamic pressure [m^2-type
        units consistent with the modal model]).
    b_ref : float
        Reference semi-chord [m].
    mach : float or (n_mach,) array, optional
        Mach numbers (strictly increasing). ``None`` for a table without a Mach axis
        (then ``Q`` may be 3-D and ``mach`` is stored as ``[nan]``).
    names : list of str, optional
        Mode names.
    source : str
        Where the table came from (e.g. ``"theodorsen strip"``, ``"panelaero DLM"``, ``"NASTRAN OP4"``).
    meta : dict
        Free-form provenance (e.g. ``time_total_s``, or steady ``A0``/``A1`` matrices that the gust
        model reuses); copied with the table, not checked.

    Raises
    ------
    ValueError
        Unsorted or negative k, shape mismatch, non-finite values, b_ref <= 0, empty table.
    """

    k: np.ndarray
    Q: np.ndarray
    b_ref: float
    mach: np.ndarray | float | None = None
    names: list[str] | None = None
    source: str = ""
    meta: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        k = np.asarray(self.k, dtype=float).ravel()
        if k.size == 0:
            raise ValueError("GAF table is empty: no reduced frequencies given")
        if not np.all(np.isfinite(k)):
            raise ValueError("reduced frequencies k contain NaN or inf")
        if np.any(k < 0):
            raise ValueError(f"reduced frequencies must be >= 0, got min {k.min()}")
        if k.size > 1 and np.any(np.diff(k) <= 0):
            raise ValueError("reduced frequencies k must be strictly increasing (sort the table)")
        Q = np.asarray(self.Q, dtype=complex)
        if self.mach is None:
            if Q.ndim == 3:
                Q = Q[None]
            mach = np.array([np.nan])
        else:
            mach = np.atleast_1d(np.asarray(self.mach, dtype=float))
            if Q.ndim == 3 and mach.size == 1:
                Q = Q[None]
            if not np.all(np.isfinite(mach)) or np.any(mach < 0):
                raise ValueError(f"Mach numbers must be finite and >= 0, got {mach}")
            if mach.size > 1 and np.any(np.diff(mach) <= 0):
                raise ValueError("Mach numbers must be strictly increasing")
        if Q.ndim != 4 or Q.shape[2] != Q.shape[3]:
            raise ValueError(
                f"Q must have shape (n_mach, n_k, n, n) or (n_k, n, n), got {np.shape(self.Q)}"
            )
        if Q.shape[0] != mach.size or Q.shape[1] != k.size:
            raise ValueError(
                f"Q shape {Q.shape} does not match {mach.size} Mach numbers and {k.size} k values"
            )
        if Q.shape[2] == 0:
            raise ValueError("GAF table has no modes")
        if not np.all(np.isfinite(Q)):
            bad = np.argwhere(~np.isfinite(Q))[0]
            raise ValueError(f"Q contains NaN or inf (first at index {tuple(int(i) for i in bad)})")
        b = float(self.b_ref)
        if not np.isfinite(b) or b <= 0:
            raise ValueError(f"b_ref must be a positive length in metres, got {self.b_ref!r}")
        if self.names is not None:
            self.names = [str(s) for s in self.names]
            if len(self.names) != Q.shape[2]:
                raise ValueError(f"{len(self.names)} mode names for {Q.shape[2]} modes")
        self.k, self.Q, self.mach, self.b_ref = k, Q, mach, b

    @property
    def n_modes(self) -> int:
        return self.Q.shape[2]

    @property
    def has_mach(self) -> bool:
        return not np.isnan(self.mach[0])

    def _mach_index_weights(self, mach):
        if not self.has_mach or self.mach.size == 1:
            if mach is not None and self.has_mach and not np.isclose(mach, self.mach[0]):
                raise ValueError(f"table has only Mach {self.mach[0]}, asked for Mach {mach}")
            return [(0, 1.0)]
        if mach is None:
            raise ValueError(f"table has Mach numbers {self.mach.tolist()}: give mach=")
        mach = float(mach)
        lo, hi = self.mach[0], self.mach[-1]
        if not lo - 1e-12 <= mach <= hi + 1e-12:
            raise ValueError(f"Mach {mach} is outside the table's range [{lo}, {hi}]")
        j = int(np.clip(np.searchsorted(self.mach, mach) - 1, 0, self.mach.size - 2))
        t = (mach - self.mach[j]) / (self.mach[j + 1] - self.mach[j])
        return [(j, 1.0 - t), (j + 1, t)]

    def at_mach(self, mach: float | None = None) -> GAFTable:
        """Single-Mach table, linearly interpolated between tabulated Mach numbers."""
        Q = sum(w * self.Q[j] for j, w in self._mach_index_weights(mach))
        return GAFTable(
            self.k.copy(), Q, self.b_ref, None if mach is None else float(mach),
            names=self.names, source=self.source, meta=dict(self.meta),
        )

    def interpolate(self, k, mach: float | None = None, *, extrapolate: bool = False) -> np.ndarray:
        """Q at reduced frequency k (scalar -> (n, n); array -> (len(k), n, n)).

        Cubic-free, shape-preserving: piecewise linear in k (as NASTRAN's linear option) on each of
        the real and imaginary parts, linear in Mach. Outside the k range raises unless
        ``extrapolate=True`` (then the end segments are extended linearly).
        """
        kk = np.asarray(k, dtype=float)
        scalar = kk.ndim == 0
        kk = np.atleast_1d(kk)
        if not np.all(np.isfinite(kk)):
            raise ValueError("k must be finite")
        kmin, kmax = self.k[0], self.k[-1]
        if not extrapolate and (np.any(kk < kmin - 1e-12) or np.any(kk > kmax * (1 + 1e-12))):
            raise ValueError(
                f"k outside the table range [{kmin}, {kmax}] (pass extrapolate=True to extend)"
            )
        Qm = sum(w * self.Q[j] for j, w in self._mach_index_weights(mach))
        n = self.n_modes
        if self.k.size == 1:
            out = np.broadcast_to(Qm[0], (kk.size, n, n)).copy()
        else:
            i = np.clip(np.searchsorted(self.k, kk) - 1, 0, self.k.size - 2)
            t = (kk - self.k[i]) / (self.k[i + 1] - self.k[i])
            out = Qm[i] * (1 - t)[:, None, None] + Qm[i + 1] * t[:, None, None]
        return out[0] if scalar else out

    def to_dict(self) -> dict:
        return {
            "k": self.k.tolist(),
            "mach": [None if np.isnan(m) else float(m) for m in self.mach],
            "b_ref_m": self.b_ref,
            "n_modes": self.n_modes,
            "names": self.names,
            "source": self.source,
            "Q_real": self.Q.real.tolist(),
            "Q_imag": self.Q.imag.tolist(),
        }
