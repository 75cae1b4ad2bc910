"""A case registry entry: how to build an embedded case and what it offers, without building it."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["CaseEntry"]


@dataclass(frozen=True)
class CaseEntry:
    """One registry entry: how to build a case and what it offers, without building it.

    Parameters
    ----------
    name : str
        Canonical name (``load_case(name)``).
    build : callable
        ``build(**options) -> CaseModel``.
    description : str
        One-line description.
    options : tuple of str
        Build options the case accepts.
    aliases : tuple of str
        Other accepted spellings of the name.
    fuel : object, optional
        The case's fuel model (module or object with ``FULL_FUEL_LB``, ``NOMINAL_FUEL_LB``,
        ``segment_bounds(segment)``, ``segment_basis(fuel_lb)``) when the case has stores with tanks.
    aero_choices : tuple of str
        Values of the ``aero`` build option (empty: no choice).
    fixed_density : bool
        The case fixes its own flight condition (a user model): studies use it unless asked otherwise.
    mach_range : tuple of float, optional
        ``(lowest, highest)`` Mach number of the case's aerodynamic table, known without building it
        (a study file's Mach keys are checked against it before any computation); None: unknown
        until the model is built.
    """

    name: str
    build: object
    description: str
    options: tuple = ()
    aliases: tuple = ()
    fuel: object = None
    aero_choices: tuple = ()
    fixed_density: bool = False
    mach_range: tuple | None = None

    @property
    def has_fuel(self) -> bool:
        """Whether the case has a fuel state."""
        return self.fuel is not None

    @property
    def fuel_capacity_lb(self) -> float | None:
        """Fuel in one full tank [lb] (None: no fuel state)."""
        return None if self.fuel is None else float(self.fuel.FULL_FUEL_LB)

    @property
    def nominal_fuel_lb(self) -> float | None:
        """The case's nominal fuel per tank [lb] (None: no fuel state)."""
        return None if self.fuel is None else float(self.fuel.NOMINAL_FUEL_LB)
