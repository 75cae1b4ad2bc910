"""Modal structural models: generalised mass, damping and stiffness.

Equation of motion in modal coordinates eta (SI units):

    M eta'' + C eta' + K eta = f

with optional structural (hysteretic) damping ``g`` per mode, entering as ``i g K`` in the frequency
domain (NASTRAN convention, g = 2 zeta near the axis).

Examples
--------
>>> import numpy as np
>>> m = ModalModel(np.eye(2), np.diag([4.0, 9.0]) * (2 * np.pi) ** 2)
>>> m.natural_frequencies_hz().round(6).tolist()
[2.0, 3.0]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

__all__ = ["ModalModel"]


def _square_matrix(name: str, A, n: int | None = None) -> np.ndarray:
    try:
        A = np.array(A)
        if np.iscomplexobj(A):
            imag = float(np.max(np.abs(A.imag))) if A.size else 0.0
            if imag > 0:
                raise TypeError(f"{name} must be real, got complex entries (max |imag| = {imag:.3g}); "
                                "hysteretic damping goes into damping_g")
            A = A.real
        A = np.array(A, dtype=float)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, TypeError) and str(exc).startswith(name):
            raise
        raise TypeError(f"{name} must be a real numeric matrix: {exc}") from None
    if A.ndim == 0:
        A = A.reshape(1, 1)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"{name} must be a square matrix, got shape {A.shape}")
    if A.shape[0] == 0:
        raise ValueError(f"{name} must have at least one mode, got shape {A.shape}")
    if n is not None and A.shape[0] != n:
        raise ValueError(f"{name} must be {n}x{n} to match the mass matrix, got {A.shape}")
    if not np.all(np.isfinite(A)):
        raise ValueError(f"{name} contains NaN or inf")
    scale = max(np.max(np.abs(A)), 1e-300)
    if np.max(np.abs(A - A.T)) > 1e-8 * scale:
        raise ValueError(f"{name} must be symmetric (max |A - A^T| = {np.max(np.abs(A - A.T)):.3g})")
    return 0.5 * (A + A.T)


def _per_mode(name: str, v, n: int) -> np.ndarray:
    v = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy()
    if not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ValueError(f"{name} must be finite and >= 0 per mode, got {v}")
    return v


@dataclass
class ModalModel:
    """Generalised (modal) structural model.

    Parameters
    ----------
    M : (n, n) array
        Generalised mass [kg or kg m^2 per unit modal coordinate]; symmetric positive definite.
    K : (n, n) array
        Generalised stiffness [N/m per unit modal coordinate]; symmetric positive semi-definite
        (rigid-body modes at 0 Hz are allowed).
    C : (n, n) array, optional
        Viscous generalised damping; symmetric. Default zero.
    damping_g : float or (n,) array, optional
        Structural damping g per mode (adds ``i g_j K_jj``-type hysteretic damping in the frequency
        domain, and its viscous equivalent ``g K / omega`` in time-domain models).
    damping_zeta : float or (n,) array, optional
        Modal viscous damping ratio per mode, converted to ``C += 2 zeta_j omega_j M_jj`` on the
        diagonal (modal basis assumed). Not combinable with an explicit off-diagonal ``C``-free model
        conversion for rigid modes (omega_j = 0 gives no damping).
    names : list of str, optional
        Mode names (default ``mode 1``, ``mode 2``, ...).
    mode_shapes : dict, optional
        Physical mode shapes for plotting and load recovery, kept as given (e.g. a beam wing's
        ``y_m``, ``plunge_m``, ``twist_rad``, ``slope_rad`` arrays of shape ``(n_stations, n)``,
        plus a ``kind`` string); not used by the flutter solution.

    Raises
    ------
    TypeError
        A non-numeric or complex matrix (the message names it).
    ValueError
        Empty (0 x 0), non-square, non-symmetric, NaN/inf, M not positive definite, K or C not
        positive semi-definite, negative damping_g / damping_zeta, wrong number of names.
    """

    M: np.ndarray
    K: np.ndarray
    C: np.ndarray | None = None
    damping_g: np.ndarray | float | None = None
    damping_zeta: np.ndarray | float | None = None
    names: list[str] | None = None
    mode_shapes: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        self.M = _square_matrix("mass matrix M", self.M)
        n = self.M.shape[0]
        self.K = _square_matrix("stiffness matrix K", self.K, n)
        self.C = np.zeros((n, n)) if self.C is None else _square_matrix("damping matrix C", self.C, n)
        if np.any(self.C):
            ev_c = np.linalg.eigvalsh(self.C)
            if ev_c[0] < -1e-9 * max(abs(ev_c[-1]), abs(ev_c[0])):
                raise ValueError(f"damping matrix C must be positive semi-definite (no negative damping), "
                                 f"smallest eigenvalue {ev_c[0]:.3g}")
        ev_m = np.linalg.eigvalsh(self.M)
        if ev_m[0] <= 1e-12 * max(ev_m[-1], 1e-300):
            raise ValueError(f"mass matrix M must be positive definite (smallest eigenvalue {ev_m[0]:.3g})")
        ev_k = sla.eigh(self.K, self.M, eigvals_only=True)
        kscale = max(abs(ev_k[-1]), 1.0)
        if ev_k[0] < -1e-9 * kscale:
            raise ValueError(
                f"stiffness matrix K must be positive semi-definite (eigenvalue {ev_k[0]:.3g})"
            )
        self.damping_g = _per_mode("damping_g", 0.0 if self.damping_g is None else self.damping_g, n)
        zeta = _per_mode("damping_zeta", 0.0 if self.damping_zeta is None else self.damping_zeta, n)
        if np.any(zeta > 0):
            om = np.sqrt(np.clip(np.diag(self.K) / np.diag(self.M), 0, None))
            self.C = self.C + np.diag(2 * zeta * om * np.diag(self.M))
        self.damping_zeta = zeta
        if self.names is None:
            self.names = [f"mode {i + 1}" for i in range(n)]
        self.names = [str(s) for s in self.names]
        if len(self.names) != n:
            raise ValueError(f"{len(self.names)} mode names given for {n} modes")

    @property
    def n_modes(self) -> int:
        return self.M.shape[0]

    def natural_frequencies_rad(self) -> np.ndarray:
        """Undamped natural frequencies [rad/s], ascending (rigid modes give 0)."""
        ev = sla.eigh(self.K, self.M, eigvals_only=True)
        return np.sqrt(np.clip(ev, 0.0, None))

    def natural_frequencies_hz(self) -> np.ndarray:
        """Undamped natural frequencies [Hz], ascending."""
        return self.natural_frequencies_rad() / (2 * np.pi)

    def structural_damping_matrix(self) -> np.ndarray:
        """Hysteretic damping matrix ``G_s`` with force ``i G_s eta``: diag-scaled ``g_j`` on K.

        For a diagonal (modal) K this is ``diag(g_j K_jj)``; in general ``S K S`` with ``S =
        diag(sqrt(g))`` (symmetric, reduces to g K for a uniform g).
        """
        s = np.sqrt(self.damping_g)
        return (s[:, None] * self.K) * s[None, :]

    def with_changes(self, *, M=None, K=None, C=None, damping_g=None) -> ModalModel:
        """A copy with some matrices replaced (validation applies again)."""
        return ModalModel(
            self.M if M is None else M,
            self.K if K is None else K,
            self.C if C is None else C,
            damping_g=self.damping_g if damping_g is None else damping_g,
            names=list(self.names),
            mode_shapes=dict(self.mode_shapes),
        )

    def to_dict(self) -> dict:
        return {
            "n_modes": self.n_modes,
            "names": list(self.names),
            "M": self.M.tolist(),
            "K": self.K.tolist(),
            "C": self.C.tolist(),
            "damping_g": self.damping_g.tolist(),
            "natural_frequencies_hz": self.natural_frequencies_hz().tolist(),
            "mode_shapes": {key: _jsonable(v) for key, v in self.mode_shapes.items()},
        }


def _jsonable(v):
    """Mode-shape entries as JSON-safe values (arrays to lists, objects through their to_dict)."""
    if hasattr(v, "to_dict"):
        return v.to_dict()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v
