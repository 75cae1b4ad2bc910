"""Uncertain state-space models: ``[[A, B], [C, D]]`` as an LFT in Delta.

An :class:`UncertainStateSpace` holds an :class:`mulft.LFT` whose value is the
``(nx+ny) x (nx+nu)`` matrix ``[[A, B], [C, D]]`` and the number of states ``nx``. Pulling Delta
out gives the constant generalised plant ``P``::

    [xdot]   [A   Bw  Bu ] [x]
    [ z  ] = [Cz  Dzw Dzu] [w],     w = Delta z
    [ y  ]   [Cy  Dyw Dyu] [u]

with ``A = M22[:nx, :nx]``, ``Bw = M21[:nx]``, ``Cz = M12[:, :nx]``, ``Dzw = M11`` etc. The matrix
seen by Delta at frequency ``omega`` (rad/s) is ``M(jw) = Dzw + Cz (jw I - A)^-1 Bw``; closing
``w = Delta z`` gives ``A(Delta) = A + Bw Delta (I - Dzw Delta)^-1 Cz``.

Examples
--------
>>> import numpy as np
>>> from mulft import Parameter, UncertainStateSpace
>>> k = Parameter("k", 4.0, 3.0, 5.0)                        # stiffness, N/m
>>> A = np.array([[0.0, 1.0], [0.0, -0.2]]) + np.array([[0.0], [-1.0]]) @ k @ np.array([[1.0, 0.0]])
>>> sys = UncertainStateSpace.from_matrices(A, np.array([[0.0], [1.0]]), np.eye(2))
>>> sys.n_states, sys.n_inputs, sys.n_outputs, sys.structure.shape
(2, 1, 2, (1, 1))
>>> np.round(sorted(sys.poles({"k": 1.0}).imag), 4)       # k = 5: omega ~ sqrt(5)
array([-2.2338,  2.2338])
>>> sys.freqresp([0.5, 1.0, 2.0]).shape
(3, 1, 1)
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from mulft.blocks import BlockStructure
from mulft.interconnect import hstack, vstack
from mulft.lft import LFT, as_lft

__all__ = ["UncertainStateSpace"]

#: eigenvector condition number above which freqresp falls back to batched solves
EIG_COND_LIMIT = 1e8
#: frequencies per batched solve (memory ~ chunk * nx^2 * 16 bytes)
SOLVE_CHUNK = 256


class UncertainStateSpace:
    """State-space system whose matrices depend on Delta through an LFT.

    Parameters
    ----------
    lft : LFT
        Value ``[[A, B], [C, D]]`` of shape ``(nx+ny, nx+nu)``.
    n_states : int
        ``nx``.

    Attributes
    ----------
    lft, structure, n_states, n_inputs, n_outputs, parameters
    a, b_w, b_u, c_z, d_zw, d_zu, c_y, d_yw, d_yu : ndarray
        Blocks of the generalised plant P (see module docstring).
    """

    def __init__(self, lft: LFT, n_states: int):
        lft = as_lft(lft)
        if not isinstance(n_states, (int, np.integer)) or n_states < 0:
            raise ValueError(f"n_states must be a non-negative integer, got {n_states!r}")
        n_states = int(n_states)
        rows, cols = lft.shape
        if n_states > min(rows, cols):
            raise ValueError(f"n_states={n_states} too large for an LFT of shape {lft.shape} "
                             "(the value must be [[A, B], [C, D]])")
        self.lft = lft
        self.n_states = n_states
        nx = n_states
        self.a = lft.M22[:nx, :nx]
        self.b_u = lft.M22[:nx, nx:]
        self.c_y = lft.M22[nx:, :nx]
        self.d_yu = lft.M22[nx:, nx:]
        self.b_w = lft.M21[:nx]
        self.d_yw = lft.M21[nx:]
        self.c_z = lft.M12[:, :nx]
        self.d_zu = lft.M12[:, nx:]
        self.d_zw = lft.M11

    # --- constructors --------------------------------------------------------------------
    @classmethod
    def from_matrices(cls, A, B=None, C=None, D=None) -> UncertainStateSpace:
        """From ``A, B, C, D``, each an ndarray, a number, a Parameter or an LFT.

        Missing ``B``/``C`` mean no inputs/outputs; missing ``D`` is zero. Blocks with the same
        name in different matrices are the same uncertainty (merged).
        """
        A = as_lft(A)
        nx = A.shape[0]
        if A.shape != (nx, nx):
            raise ValueError(f"A must be square, got shape {A.shape}")
        B = as_lft(np.zeros((nx, 0)) if B is None else B)
        C = as_lft(np.zeros((0, nx)) if C is None else C)
        nu, ny = B.shape[1], C.shape[0]
        D = as_lft(np.zeros((ny, nu)) if D is None else D)
        if B.shape[0] != nx:
            raise ValueError(f"B must have {nx} rows (A is {nx}x{nx}), got shape {B.shape}")
        if C.shape[1] != nx:
            raise ValueError(f"C must have {nx} columns (A is {nx}x{nx}), got shape {C.shape}")
        if D.shape != (ny, nu):
            raise ValueError(f"D must have shape {(ny, nu)}, got {D.shape}")
        return cls(vstack([hstack([A, B]), hstack([C, D])]), nx)

    @classmethod
    def from_plant(cls, a, b_w, b_u, c_z, d_zw, d_zu, c_y, d_yw, d_yu,
                   structure: BlockStructure, parameters: Mapping | None = None
                   ) -> UncertainStateSpace:
        """From the blocks of the generalised plant P and the structure of Delta."""
        a = np.asarray(a)
        nx = a.shape[0] if a.ndim == 2 else 0
        M11 = d_zw
        M12 = np.hstack([np.atleast_2d(c_z), np.atleast_2d(d_zu)]) if nx else d_zu
        M21 = np.vstack([np.atleast_2d(b_w), np.atleast_2d(d_yw)])
        M22 = np.block([[a, b_u], [c_y, d_yu]])
        return cls(LFT(M11, M12, M21, M22, structure, parameters), nx)

    @classmethod
    def from_control(cls, sys, structure: BlockStructure | None = None,
                     parameters: Mapping | None = None) -> UncertainStateSpace:
        """From a ``control.StateSpace``.

        Without ``structure`` the system is certain. With a structure of Delta shape
        ``(nw, nz)`` the first ``nw`` inputs and ``nz`` outputs of ``sys`` are the Delta channels
        (sys is the generalised plant P).
        """
        A, B, C, D = (np.asarray(getattr(sys, n), dtype=float) for n in ("A", "B", "C", "D"))
        if structure is None:
            return cls.from_matrices(A, B, C, D)
        nw, nz = structure.shape
        if B.shape[1] < nw or C.shape[0] < nz:
            raise ValueError(f"system with {B.shape[1]} inputs / {C.shape[0]} outputs has no room "
                             f"for Delta channels of shape {(nw, nz)}")
        return cls.from_plant(A, B[:, :nw], B[:, nw:], C[:nz], D[:nz, :nw], D[:nz, nw:], C[nz:],
                              D[nz:, :nw], D[nz:, nw:], structure, parameters)

    # --- properties -------------------------------------------------------------------------
    @property
    def structure(self) -> BlockStructure:
        return self.lft.structure

    @property
    def parameters(self) -> dict:
        return self.lft.parameters

    @property
    def n_inputs(self) -> int:
        return self.lft.shape[1] - self.n_states

    @property
    def n_outputs(self) -> int:
        return self.lft.shape[0] - self.n_states

    @property
    def delta_size(self) -> int:
        return self.lft.delta_size

    def __repr__(self):
        return (f"UncertainStateSpace(n_states={self.n_states}, n_inputs={self.n_inputs}, "
                f"n_outputs={self.n_outputs}, structure={self.structure})")

    def _split(self, m: np.ndarray):
        nx = self.n_states
        return m[:nx, :nx], m[:nx, nx:], m[nx:, :nx], m[nx:, nx:]

    @property
    def nominal(self):
        """``(A, B, C, D)`` at Delta = 0."""
        return self._split(self.lft.nominal)

    def evaluate(self, values: Mapping, **kwargs):
        """``(A, B, C, D)`` at normalised values (see :meth:`mulft.LFT.evaluate` for options).

        >>> from mulft import Parameter
        >>> k = Parameter("k", 1.0, 0.0, 2.0)
        >>> sys = UncertainStateSpace.from_matrices(-k)
        >>> float(sys.evaluate({"k": 1.0})[0][0, 0])
        -2.0
        """
        return self._split(self.lft.evaluate(values, **kwargs))

    def evaluate_physical(self, values: Mapping, **kwargs):
        """``(A, B, C, D)`` at physical parameter values."""
        return self._split(self.lft.evaluate_physical(values, **kwargs))

    def poles(self, values: Mapping | None = None, **kwargs) -> np.ndarray:
        """Eigenvalues of ``A(Delta)`` (nominal when ``values`` is None), rad/s."""
        A = self.nominal[0] if values is None else self.evaluate(values, **kwargs)[0]
        return np.linalg.eigvals(A)

    def scaled(self, factors: Mapping[str, float]) -> UncertainStateSpace:
        """Same system with ``Delta_i -> factor * Delta_i`` for the named blocks."""
        return UncertainStateSpace(self.lft.scaled(factors), self.n_states)

    def substitute(self, values: Mapping, **kwargs) -> UncertainStateSpace:
        """Fix some blocks (normalised values); the rest stay uncertain."""
        return UncertainStateSpace(self.lft.substitute(values, **kwargs), self.n_states)

    def recentered(self, intervals: Mapping) -> UncertainStateSpace:
        """Restrict real blocks to normalised sub-intervals (see :meth:`mulft.LFT.recentered`)."""
        return UncertainStateSpace(self.lft.recentered(intervals), self.n_states)

    def minimal(self, tol: float | None = None, **kwargs) -> UncertainStateSpace:
        """Reduce the Delta loops (states untouched)."""
        return UncertainStateSpace(self.lft.minimal(tol, **kwargs), self.n_states)

    # --- frequency response ---------------------------------------------------------------
    def _resolvent_apply(self, omega: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                         method: str) -> np.ndarray:
        """``D + C (jw I - A)^-1 B`` for all w; shape (n_omega, C rows, B cols)."""
        A = self.a
        nx = A.shape[0]
        s = 1j * omega
        out = np.empty((omega.size, D.shape[0], D.shape[1]), dtype=complex)
        out[:] = D
        if nx == 0 or B.shape[1] == 0 or C.shape[0] == 0:
            return out
        if method in ("auto", "eig"):
            lam, V = np.linalg.eig(A)
            cond = np.linalg.cond(V)
            if method == "eig" or cond < EIG_COND_LIMIT:
                CV = C @ V
                VB = np.linalg.solve(V, B)
                den = s[:, None] - lam[None, :]
                if np.any(np.abs(den) <= 1e-14 * max(1.0, np.max(np.abs(lam)))):
                    i = int(np.argmin(np.min(np.abs(den), axis=1)))
                    raise ValueError(f"omega = {omega[i]:.6g} rad/s is a pole of the system "
                                     "(jw I - A singular)")
                inv_den = 1.0 / den
                for start in range(0, omega.size, SOLVE_CHUNK):
                    sl = slice(start, start + SOLVE_CHUNK)
                    out[sl] += (CV[None, :, :] * inv_den[sl, None, :]) @ VB
                return out
        elif method != "solve":
            raise ValueError(f"method must be 'auto', 'eig' or 'solve', got {method!r}")
        # Hessenberg form once, then batched solves on stacked (chunk, nx, nx) arrays
        import scipy.linalg

        Hh, Q = scipy.linalg.hessenberg(A, calc_q=True)
        QB = Q.conj().T @ B
        CQ = C @ Q
        eye = np.eye(nx)
        for start in range(0, omega.size, SOLVE_CHUNK):
            ss = s[start : start + SOLVE_CHUNK]
            mats = ss[:, None, None] * eye[None] - Hh[None]
            try:
                X = np.linalg.solve(mats, np.broadcast_to(QB, (ss.size,) + QB.shape))
            except np.linalg.LinAlgError:
                raise ValueError("a frequency in omega is a pole of the system (jw I - A "
                                 "singular)") from None
            out[start : start + ss.size] += CQ @ X
        return out

    @staticmethod
    def _omega(omega) -> np.ndarray:
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        if w.ndim != 1:
            raise ValueError(f"omega must be a 1-D array of frequencies (rad/s), got shape {w.shape}")
        if not np.all(np.isfinite(w)):
            raise ValueError("omega contains NaN or inf")
        return w

    def freqresp(self, omega, *, method: str = "auto") -> np.ndarray:
        """``M(jw) = Dzw + Cz (jw I - A)^-1 Bw`` seen by Delta, for all frequencies at once.

        Parameters
        ----------
        omega : array_like
            Frequencies, rad/s.
        method : {"auto", "eig", "solve"}
            Eigendecomposition of A (once) unless its eigenvectors are ill-conditioned
            (cond > 1e8), then a Hessenberg reduction and batched solves.

        Returns
        -------
        ndarray, shape ``(n_omega, nz, nw)``, complex
        """
        w = self._omega(omega)
        return self._resolvent_apply(w, self.b_w, self.c_z, self.d_zw, method)

    def freqresp_full(self, omega, *, method: str = "auto") -> np.ndarray:
        """Whole ``P(jw)``: shape ``(n_omega, nz+ny, nw+nu)`` with inputs ``[w; u]`` and
        outputs ``[z; y]``."""
        w = self._omega(omega)
        B = np.hstack([self.b_w, self.b_u])
        C = np.vstack([self.c_z, self.c_y])
        D = np.block([[self.d_zw, self.d_zu], [self.d_yw, self.d_yu]])
        return self._resolvent_apply(w, B, C, D, method)

    # --- python-control ------------------------------------------------------------------------
    def to_control(self, values: Mapping | None = None, *, plant: bool = False, **kwargs):
        """``control.StateSpace``: the nominal (or at ``values``), or with ``plant=True`` the
        generalised plant P with inputs ``[w; u]`` and outputs ``[z; y]``."""
        import control

        if plant:
            B = np.hstack([self.b_w, self.b_u])
            C = np.vstack([self.c_z, self.c_y])
            D = np.block([[self.d_zw, self.d_zu], [self.d_yw, self.d_yu]])
            return control.ss(self.a, B, C, D)
        A, B, C, D = self.nominal if values is None else self.evaluate(values, **kwargs)
        return control.ss(A, B, C, D)
