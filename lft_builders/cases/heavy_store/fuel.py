"""Pylon fuel tank of the heavy-store wing surrogate: compartments, drain sequence, rigid-body data.

The tank of "Flutter Analysis for the F-16A/B in Heavy Store Configuration" (F-16A/B pylon tank, 2600 lb of fuel when full) has three compartments,
forward, middle and aft, drained in the sequence

    FFF (2600 lb) -> FEF (1300 lb, middle drained first) -> FEE (650 lb, then aft) -> EEE (0, forward)

so the tank's mass, centre of gravity and inertia move irregularly (piecewise linearly in the fuel
mass, with a different slope on each of the three drain segments). The capacities follow the paper's
naming of the intermediate states: FEF is "half full" (middle = 1300 lb) and FEE "quarter full"
(aft = forward = 650 lb).

Tank axes: x along the tank axis, aft positive, from the tank's geometric centre; the tank hangs
below the wing (see :mod:`lft_builders.cases.heavy_store.model`). Fuel is treated as frozen (rigid) and each
compartment's fuel as a uniform solid cylinder over the compartment length whose mass falls with
the level while its centroid stays at the compartment centre (free-surface and sloshing effects
ignored, as in the usual NASTRAN lumped-mass fuel models).

Examples
--------
>>> s = fuel_state("FEF")
>>> s.fuel_lb, s.compartments_lb
(1300.0, {'forward': 650.0, 'middle': 0.0, 'aft': 650.0})
>>> round(fuel_state(650.0).cg_x_m - fuel_state(0.0).cg_x_m, 3)  # FEE: CG forward of the dry CG
-0.882
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "LB_TO_KG",
    "FULL_FUEL_LB",
    "NOMINAL_FUEL_LB",
    "solid_cylinder",
    "segment_bounds",
    "segment_basis",
    "COMPARTMENTS",
    "DRAIN_ORDER",
    "FUEL_STATES",
    "TankCompartment",
    "RigidPart",
    "FuelState",
    "fuel_state",
    "fuel_lb",
]

LB_TO_KG = 0.45359237
"""Pound (mass) to kilogram (exact)."""

FULL_FUEL_LB = 2600.0
"""Fuel in one full pylon tank [lb] (the heavy-store paper's F-16A/B pylon tank), 1179.3 kg."""

NOMINAL_FUEL_LB = 1000.0
"""Nominal, partially filled fuel state [lb per tank] (the paper: "partially filled wing pylon tanks",
amount not given; 1000 lb is also the second Table-3 state): forward compartment full (650 lb),
middle empty, aft 350 of its 650 lb (``FEP``)."""


@dataclass(frozen=True)
class TankCompartment:
    """One fuel compartment of the external tank.

    Attributes
    ----------
    name : str
        Compartment name (``"forward"``, ``"middle"``, ``"aft"``).
    capacity_lb : float
        Fuel it holds when full [lb].
    centre_x_m : float
        Centre along the tank axis from the tank centre [m, aft positive].
    length_m : float
        Axial length [m]; its fuel, full or partial, is modelled as a uniform solid cylinder of this
        length and the tank radius, centred at ``centre_x_m``.
    """

    name: str
    capacity_lb: float
    centre_x_m: float
    length_m: float


TANK_RADIUS_M = 0.34
"""Tank radius [m] (a 370-US-gal class tank, about 0.68 m in diameter)."""

COMPARTMENTS = (
    TankCompartment("forward", 650.0, -1.45, 1.3),
    TankCompartment("middle", 1300.0, -0.05, 1.5),
    TankCompartment("aft", 650.0, 1.35, 1.3),
)
"""The three compartments (forward to aft); capacities sum to :data:`FULL_FUEL_LB`."""

DRAIN_ORDER = ("middle", "aft", "forward")
"""The resequenced drain order of the published F-16A/B study: middle first, then aft, then forward."""

FUEL_STATES = {"FFF": 2600.0, "FEF": 1300.0, "FEE": 650.0, "EEE": 0.0}
"""The paper's named fuel states [lb per tank]: F = full, E = empty (forward, middle, aft)."""

TANK_DRY_MASS_KG = 190.0
"""Empty tank + pylon + fittings [kg]; CG at the tank centre."""

TANK_LENGTH_M = 4.6
"""Tank length [m] (the dry structure is a thin shell of this length)."""


@dataclass(frozen=True)
class RigidPart:
    """A rigid mass element of the store (tank shell, fuel slug, pylon hardware).

    Attributes
    ----------
    name : str
        Part name.
    mass_kg : float
        Mass [kg].
    x_m : float
        CG along the tank axis from the tank centre [m, aft positive].
    inertia_kgm2 : tuple of 3 float
        Principal inertias (I_xx roll, I_yy pitch, I_zz yaw) [kg m^2] about the part's own CG, in
        tank axes.
    """

    name: str
    mass_kg: float
    x_m: float
    inertia_kgm2: tuple[float, float, float]


def solid_cylinder(name, m, x, length, radius):
    """Solid uniform cylinder along x as a :class:`RigidPart`.

    Parameters
    ----------
    name : str
        Part name.
    m : float
        Mass [kg].
    x : float
        CG along the tank axis [m].
    length : float
        Cylinder length [m].
    radius : float
        Cylinder radius [m].
    """
    ixx = 0.5 * m * radius**2
    iyy = m * (length**2 / 12.0 + radius**2 / 4.0)
    return RigidPart(name, m, x, (ixx, iyy, iyy))


def _shell(name, m, x, length, radius):
    """Thin cylindrical shell along x (no end caps)."""
    ixx = m * radius**2
    iyy = m * (length**2 / 12.0 + radius**2 / 2.0)
    return RigidPart(name, m, x, (ixx, iyy, iyy))


def fuel_lb(fuel) -> float:
    """Fuel per tank [lb] from a number or a state name (``"FFF"``, ``"FEF"``, ``"FEE"``, ``"EEE"``).

    Parameters
    ----------
    fuel : float or str
        Fuel per tank [lb], within 0 (empty) to 2600 (full); or a state name of
        :data:`FUEL_STATES` (case-insensitive), compartments forward/middle/aft full (F) or empty (E).

    Returns
    -------
    float
        Fuel per tank [lb].

    Raises
    ------
    KeyError
        Unknown state name.
    TypeError, ValueError
        Not a number, NaN, or outside [0, 2600] lb.

    Examples
    --------
    >>> fuel_lb("FEE"), fuel_lb(2000)
    (650.0, 2000.0)
    """
    if isinstance(fuel, str):
        key = fuel.strip().upper()
        if key not in FUEL_STATES:
            raise KeyError(f"unknown fuel state {fuel!r}; named states are {sorted(FUEL_STATES)} "
                           "(or give the fuel per tank in lb)")
        return FUEL_STATES[key]
    if isinstance(fuel, bool):
        raise TypeError("fuel_lb_per_tank must be a number of pounds or a state name, got a bool")
    try:
        v = float(fuel)
    except (TypeError, ValueError):
        raise TypeError(f"fuel_lb_per_tank must be a number of pounds or a state name, "
                        f"got {fuel!r}") from None
    if not np.isfinite(v):
        raise ValueError(f"fuel_lb_per_tank must be finite, got {fuel!r}")
    if v < -1e-9 or v > FULL_FUEL_LB + 1e-9:
        raise ValueError(f"fuel_lb_per_tank must be within [0, {FULL_FUEL_LB:g}] lb (empty to full), "
                         f"got {v:g}")
    return float(min(max(v, 0.0), FULL_FUEL_LB))


@dataclass(frozen=True)
class FuelState:
    """Contents and rigid-body data of one pylon tank at a fuel mass.

    Attributes
    ----------
    fuel_lb, fuel_kg : float
        Fuel in the tank.
    compartments_lb : dict
        Fuel per compartment [lb], ``forward``/``middle``/``aft``.
    label : str
        ``FFF``-style code (F full, E empty, P partly filled) per compartment, forward to aft.
    segment : str
        Drain segment: ``"middle"`` (2600 > fuel > 1300 lb), ``"aft"`` (1300 > fuel > 650),
        ``"forward"`` (650 > fuel > 0); at a named state the segment that drains next
        (``"none"`` when empty).
    mass_kg : float
        Tank total (dry + fuel) [kg].
    cg_x_m : float
        CG along the tank axis [m] from the tank centre, aft positive.
    inertia_cg_kgm2 : (3,) tuple
        (roll, pitch, yaw) moments of inertia about the tank CG [kg m^2].
    parts : tuple of RigidPart
        Dry structure and the three fuel bodies (mass may be 0), the exact decomposition the
        structural model uses (the wing mass matrix is affine in each part's mass).
    """

    fuel_lb: float
    fuel_kg: float
    compartments_lb: dict
    label: str
    segment: str
    mass_kg: float
    cg_x_m: float
    inertia_cg_kgm2: tuple
    parts: tuple

    def to_dict(self) -> dict:
        return {
            "fuel_lb": self.fuel_lb, "fuel_kg": self.fuel_kg, "compartments_lb": dict(self.compartments_lb),
            "label": self.label, "segment": self.segment, "mass_kg": self.mass_kg, "cg_x_m": self.cg_x_m,
            "inertia_cg_kgm2": list(self.inertia_cg_kgm2),
            "parts": [{"name": p.name, "mass_kg": p.mass_kg, "x_m": p.x_m,
                       "inertia_kgm2": list(p.inertia_kgm2)} for p in self.parts],
        }


def _contents(total_lb: float) -> dict:
    """Compartment contents [lb] after draining ``FULL - total`` in :data:`DRAIN_ORDER`."""
    cap = {c.name: c.capacity_lb for c in COMPARTMENTS}
    out = dict(cap)
    used = FULL_FUEL_LB - total_lb
    for name in DRAIN_ORDER:
        take = min(used, cap[name])
        out[name] = cap[name] - take
        used -= take
    return {c.name: float(max(out[c.name], 0.0)) for c in COMPARTMENTS}


def _segment(total_lb: float, contents: dict) -> str:
    for name in DRAIN_ORDER:
        if contents[name] > 1e-9:
            return name
    return "none"


def fuel_state(fuel_lb_per_tank=FULL_FUEL_LB) -> FuelState:
    """Compartment contents, mass, CG and inertia of one pylon tank.

    Parameters
    ----------
    fuel_lb_per_tank : float or str
        Fuel in the tank [lb], 0 (empty) to 2600 (full), or a state name from :data:`FUEL_STATES`.

    Returns
    -------
    FuelState

    Raises
    ------
    ValueError, TypeError, KeyError
        See :func:`fuel_lb`.

    Examples
    --------
    >>> s = fuel_state("FFF")
    >>> round(s.mass_kg, 1), s.label
    (1369.3, 'FFF')
    >>> fuel_state(1000).label, fuel_state(1000).segment
    ('FEP', 'aft')
    """
    total = fuel_lb(fuel_lb_per_tank)
    contents = _contents(total)
    parts = [_shell("dry tank and pylon", TANK_DRY_MASS_KG, 0.0, TANK_LENGTH_M, TANK_RADIUS_M)]
    code = ""
    for c in COMPARTMENTS:
        lb = contents[c.name]
        parts.append(solid_cylinder(f"fuel {c.name}", lb * LB_TO_KG, c.centre_x_m, c.length_m, TANK_RADIUS_M))
        code += "F" if lb >= c.capacity_lb - 1e-9 else ("E" if lb <= 1e-9 else "P")
    m = sum(p.mass_kg for p in parts)
    xc = sum(p.mass_kg * p.x_m for p in parts) / m
    ixx = sum(p.inertia_kgm2[0] for p in parts)
    iyy = sum(p.inertia_kgm2[1] + p.mass_kg * (p.x_m - xc) ** 2 for p in parts)
    izz = sum(p.inertia_kgm2[2] + p.mass_kg * (p.x_m - xc) ** 2 for p in parts)
    return FuelState(total, total * LB_TO_KG, contents, code, _segment(total, contents), float(m), float(xc),
                     (float(ixx), float(iyy), float(izz)), tuple(parts))


_SEGMENTS = {"middle": (1300.0, FULL_FUEL_LB), "aft": (650.0, 1300.0), "forward": (0.0, 650.0)}


def segment_bounds(segment: str) -> tuple[float, float]:
    """Fuel range [lb per tank] of a drain segment (``"middle"``, ``"aft"``, ``"forward"``).

    Parameters
    ----------
    segment : str
        Drain segment name; any other name gives the last (forward) segment.

    Examples
    --------
    >>> segment_bounds("aft")
    (650.0, 1300.0)
    """
    return _SEGMENTS.get(segment, (0.0, 650.0))


def segment_basis(fuel_lb_per_tank: float) -> tuple[float, tuple[float, float]]:
    """Full end [lb] of the drain segment a fuel mass belongs to (FFF, FEF, FEE) and its range.

    Parameters
    ----------
    fuel_lb_per_tank : float
        Fuel per tank [lb].

    Examples
    --------
    >>> segment_basis(1000.0)
    (1300.0, (650.0, 1300.0))
    """
    if fuel_lb_per_tank > 1300.0:
        return FULL_FUEL_LB, (1300.0, FULL_FUEL_LB)
    if fuel_lb_per_tank > 650.0:
        return 1300.0, (650.0, 1300.0)
    return 650.0, (0.0, 650.0)
