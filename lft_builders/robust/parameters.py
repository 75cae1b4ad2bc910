"""Structural parameters of the flutter LFTs: named real parameters affine in M, C, K.

Used by the LFT builders of :mod:`lft_builders.robust.lfts`. Each parameter is a
:class:`StructuralParameter` with a physical range; the LFT builders pull it out into a repeated
real block (the mass matrix through the inverse, exactly):

* :func:`mass_parameter`: generalised-mass change ``M0 + (p - nominal) dM``;
* :func:`store_mass_parameter`: point (store / fuel) mass with its modal effect recomputed;
* :func:`damping_parameter`: additive structural damping ``g`` on all or chosen modes;
* :func:`stiffness_parameter`: +- percent stiffness on all or chosen modes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lft_builders.modal import ModalModel
from mulft.parameters import Parameter

__all__ = [
    "StructuralParameter",
    "mass_parameter",
    "store_mass_parameter",
    "damping_parameter",
    "stiffness_parameter",
]

# --------------------------------------------------------------------------------------------
# structural parameters
# --------------------------------------------------------------------------------------------


@dataclass
class StructuralParameter:
    """A named real structural parameter, affine in its physical value ``p``::

        M(p) = M0 + (p - nominal) dM,   C(p) = C0 + (p - nominal) dC,   K(p) = K0 + (p - nominal) dK

    (``M`` enters the state matrix through its inverse). Build with :func:`mass_parameter`,
    :func:`store_mass_parameter`, :func:`damping_parameter`, :func:`stiffness_parameter`.

    Attributes
    ----------
    parameter : mulft.Parameter
        The real parameter (name, nominal, range) that becomes the repeated real block; ``name``,
        ``nominal``, ``lower``, ``upper``, ``center`` and ``radius`` read from it.
    unit : str
        Unit of the physical value (``"kg"``, ``"lb"``, ``"g"``, ``"%"``).
    dM, dC, dK : ndarray or None
        Change of the modal mass, damping and stiffness matrices per unit of ``p`` (n x n);
        at least one is given.
    description : str
        One line saying what the parameter changes.
    """

    parameter: Parameter
    unit: str
    dM: np.ndarray | None = None
    dC: np.ndarray | None = None
    dK: np.ndarray | None = None
    description: str = ""

    def __post_init__(self):
        if not isinstance(self.parameter, Parameter):
            raise TypeError(f"parameter must be a mulft.Parameter, got {type(self.parameter).__name__}")
        if all(m is None for m in (self.dM, self.dC, self.dK)):
            raise ValueError(f"parameter {self.name!r} changes none of M, C, K")

    @property
    def name(self) -> str:
        """Block name."""
        return self.parameter.name

    @property
    def nominal(self) -> float:
        """Nominal physical value."""
        return self.parameter.nominal

    @property
    def lower(self) -> float:
        """Lowest physical value."""
        return self.parameter.lower

    @property
    def upper(self) -> float:
        """Highest physical value."""
        return self.parameter.upper

    @property
    def center(self) -> float:
        """Centre of the range (the LFT is built about it)."""
        return self.parameter.center

    @property
    def radius(self) -> float:
        """Half-width of the range."""
        return self.parameter.radius

    def _check(self, n):
        for nm in ("dM", "dC", "dK"):
            m = getattr(self, nm)
            if m is not None and np.shape(m) != (n, n):
                raise ValueError(f"parameter {self.name!r}: {nm} must be {n}x{n}, got {np.shape(m)}")

    def apply(self, M, C, K, value):
        """(M, C, K) at physical value ``value`` (no range check)."""
        d = float(value) - self.nominal
        M = M if self.dM is None else M + d * self.dM
        C = C if self.dC is None else C + d * self.dC
        K = K if self.dK is None else K + d * self.dK
        return M, C, K

    def to_dict(self) -> dict:
        return {"name": self.name, "nominal": self.nominal, "lower": self.lower, "upper": self.upper,
                "unit": self.unit, "description": self.description,
                "changes": [nm[1] for nm in ("dM", "dC", "dK") if getattr(self, nm) is not None]}


def _modes_mask(model: ModalModel, modes):
    n = model.n_modes
    if modes is None:
        return np.ones(n, bool)
    mask = np.zeros(n, bool)
    for m in np.atleast_1d(modes):
        if isinstance(m, str):
            if m not in model.names:
                raise KeyError(f"unknown mode {m!r}; modes are {model.names}")
            mask[model.names.index(m)] = True
        else:
            if not 0 <= int(m) < n:
                raise ValueError(f"mode index {m} out of range 0..{n - 1}")
            mask[int(m)] = True
    return mask


def mass_parameter(name: str, delta_matrix, lower: float, upper: float, nominal: float = 0.0, *,
                   unit: str = "kg") -> StructuralParameter:
    """Generalised-mass change ``M(p) = M0 + (p - nominal) * delta_matrix`` (through the inverse).

    ``delta_matrix`` is the generalised mass per unit of ``p`` (symmetric n x n), e.g. per kg of fuel.

    Parameters
    ----------
    name : str
        Block name.
    delta_matrix : (n, n) array_like
        Generalised mass per unit of ``p`` [kg per unit, in modal coordinates], symmetric.
    lower, upper : float
        Range of the physical value ``p`` [``unit``].
    nominal : float
        Value of ``p`` at which the model's own M holds [``unit``].
    unit : str
        Unit of ``p`` (``"kg"``, ``"lb"``, ...).

    Returns
    -------
    StructuralParameter

    >>> p = mass_parameter("fuel", [[1.0, 0.0], [0.0, 0.0]], -2.0, 2.0)
    >>> p.center, p.radius
    (0.0, 2.0)
    """
    dm = np.asarray(delta_matrix, dtype=float)
    if dm.ndim != 2 or dm.shape[0] != dm.shape[1] or not np.all(np.isfinite(dm)):
        raise ValueError(f"delta_matrix must be a finite square matrix, got shape {dm.shape}")
    if np.max(np.abs(dm - dm.T)) > 1e-10 * max(np.max(np.abs(dm)), 1e-300):
        raise ValueError("delta_matrix must be symmetric")
    return StructuralParameter(Parameter(name, nominal, lower, upper), unit, dM=dm,
                               description="generalised mass change (through the inverse)")


def store_mass_parameter(name: str, modal_displacement, lower: float, upper: float,
                         nominal: float = 0.0, *, modal_rotation=None,
                         radius_of_gyration_m: float = 0.0) -> StructuralParameter:
    """Point (store / fuel) mass whose modal effect is recomputed from the mode shapes.

    A mass ``m`` [kg] at a point with modal displacements ``phi`` (m per unit modal coordinate) and
    modal rotations ``theta`` (rad per unit) adds ``m (phi phi^T + rho_g^2 theta theta^T)``.

    Parameters
    ----------
    name : str
        Block name.
    modal_displacement : (n,) array_like
        Displacement of the mass point per unit modal coordinate [m], one per mode.
    lower, upper : float
        Range of the point mass [kg].
    nominal : float
        Point mass already in the model's M [kg].
    modal_rotation : (n,) array_like, optional
        Rotation of the mass point per unit modal coordinate [rad].
    radius_of_gyration_m : float
        Radius of gyration of the mass about the point [m] (with ``modal_rotation``).

    Returns
    -------
    StructuralParameter

    >>> p = store_mass_parameter("store", [0.5, -0.2], 0.0, 100.0, nominal=50.0)
    >>> np.round(p.dM, 3).tolist()
    [[0.25, -0.1], [-0.1, 0.04]]
    """
    phi = np.asarray(modal_displacement, dtype=float).ravel()
    dm = np.outer(phi, phi)
    if modal_rotation is not None:
        th = np.asarray(modal_rotation, dtype=float).ravel()
        if th.shape != phi.shape:
            raise ValueError("modal_rotation must have one entry per mode, like modal_displacement")
        dm = dm + float(radius_of_gyration_m) ** 2 * np.outer(th, th)
    return StructuralParameter(Parameter(name, nominal, lower, upper), "kg", dM=dm,
                               description="point mass, modal effect m (phi phi^T + rg^2 theta theta^T)")


def damping_parameter(model: ModalModel, name: str = "damping", lower: float = 0.0,
                      upper: float = 0.03, nominal: float | None = None, *,
                      modes=None) -> StructuralParameter:
    """Additive structural damping ``g`` on all or chosen modes (viscous equivalent at each mode).

    ``C(g) = C0 + g * diag(sqrt(K_jj M_jj))`` on the chosen modes, i.e. a modal damping ratio
    ``zeta = g / 2`` (``g = 0.03`` as in the heavy-store paper's Table 3). Default nominal: ``lower``.

    Parameters
    ----------
    model : ModalModel
        The structure (its M and K give the viscous equivalent).
    name : str
        Block name.
    lower, upper : float
        Range of the added structural damping ``g`` [-].
    nominal : float, optional
        Nominal ``g`` (default ``lower``).
    modes : sequence of int or str, optional
        Modes (indices or names) that get the damping (default: all).

    Returns
    -------
    StructuralParameter
    """
    mask = _modes_mask(model, modes)
    d = np.sqrt(np.clip(np.diag(model.K) * np.diag(model.M), 0, None)) * mask
    if not np.any(d > 0):
        raise ValueError("damping_parameter: the chosen modes have zero stiffness (rigid modes)")
    return StructuralParameter(Parameter(name, lower if nominal is None else nominal, lower, upper), "g",
                               dC=np.diag(d), description=f"structural damping g on modes "
                               f"{[model.names[i] for i in np.flatnonzero(mask)]}")


def stiffness_parameter(model: ModalModel, name: str = "stiffness", percent=10.0, *, modes=None,
                        nominal: float = 0.0) -> StructuralParameter:
    """Stiffness change in percent, ``K(p) = K0 + p/100 * S K0 S`` (S selects the chosen modes).

    ``percent``: ``10`` -> [-10, 10] %, or ``(lo, hi)`` in percent. For a diagonal (modal) K this
    scales the chosen modal stiffnesses; for a coupled K the chosen rows/columns block.

    Parameters
    ----------
    model : ModalModel
        The structure (its K is scaled).
    name : str
        Block name.
    percent : float or (float, float)
        Range of the stiffness change [%]: ``10`` -> [-10, 10], or ``(lo, hi)``.
    modes : sequence of int or str, optional
        Modes (indices or names) whose stiffness changes (default: all).
    nominal : float
        Nominal change [%].

    Returns
    -------
    StructuralParameter
    """
    mask = _modes_mask(model, modes).astype(float)
    pr = np.atleast_1d(np.asarray(percent, dtype=float))
    lo, hi = (-abs(pr[0]), abs(pr[0])) if pr.size == 1 else (float(pr[0]), float(pr[1]))
    dk = (mask[:, None] * model.K * mask[None, :]) / 100.0
    return StructuralParameter(Parameter(name, nominal, lo, hi), "%", dK=dk,
                               description=f"stiffness change on modes "
                               f"{[model.names[i] for i in np.flatnonzero(mask)]}")
