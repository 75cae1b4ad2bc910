"""Coherent unit systems of user models (NASTRAN decks, modal matrices): SI inside, user units out.

A NASTRAN deck carries no units: the analyst keeps them coherent (force = mass x length / time^2).
The user names the system once, ``"<length>-<force>-<time>"``, and :class:`UnitSystem` converts
every input to SI and every result back:

=============  ===========  ========  =============================================
name           length       force     mass unit (coherent)
=============  ===========  ========  =============================================
``m-N-s``      m            N         kg
``mm-N-s``     mm           N         tonne (1000 kg)
``in-lbf-s``   in           lbf       slinch (lbf s^2 / in = 175.127 kg)
``ft-lbf-s``   ft           lbf       slug (lbf s^2 / ft = 14.594 kg)
=============  ===========  ========  =============================================

Generalised matrices (``MHH``, ``BHH``, ``KHH``, ``QHH`` per unit dynamic pressure) are scaled as
if the modal coordinate were dimensionless and the mode shapes carried the deck's length unit
(``M`` by mass, ``B`` by mass/time, ``K`` by force/length, ``Q`` by length). The common factor of
the mode-shape unit cancels in every flutter result (``M^-1 K`` and ``M^-1 q Q`` are in 1/s^2
whatever it is), so speeds, frequencies and dampings come out right for any normalisation.

Examples
--------
>>> u = unit_system("in-lbf-s")
>>> round(u.to_si("speed", 100.0), 3), round(u.to_si("density", 1.1468e-7), 4)
(2.54, 1.2256)
>>> round(u.from_si("speed", 394.0), 1), u.label("speed")
(15511.8, 'in/s')
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["UnitSystem", "unit_system", "UNIT_SYSTEMS"]

_LBF_N = 4.4482216152605
_LENGTHS = {"m": 1.0, "mm": 1e-3, "in": 0.0254, "ft": 0.3048}
_FORCES = {"N": 1.0, "lbf": _LBF_N}
_MASS_NAMES = {"m-N-s": "kg", "mm-N-s": "t", "in-lbf-s": "slinch", "ft-lbf-s": "slug"}
UNIT_SYSTEMS = tuple(_MASS_NAMES)

# quantity -> exponents of (length, force, time)
_DIMS = {
    "length": (1, 0, 0),
    "speed": (1, 0, -1),
    "density": (-4, 1, 2),
    "pressure": (-2, 1, 0),
    "mass": (-1, 1, 2),
    "force": (0, 1, 0),
    "time": (0, 0, 1),
    "frequency": (0, 0, -1),
    "generalized_mass": (-1, 1, 2),
    "generalized_damping": (-1, 1, 1),
    "generalized_stiffness": (-1, 1, 0),
    "gaf": (1, 0, 0),
}


@dataclass(frozen=True)
class UnitSystem:
    """A coherent length-force-time unit system (see the module docstring).

    Attributes
    ----------
    name : str
        E.g. ``"in-lbf-s"``.
    length_m, force_n, time_s : float
        Size of the system's length, force and time units in SI.
    """

    name: str
    length_m: float
    force_n: float
    time_s: float = 1.0

    @property
    def mass_kg(self) -> float:
        """The coherent mass unit in kg (force time^2 / length)."""
        return self.force_n * self.time_s ** 2 / self.length_m

    def factor(self, quantity: str) -> float:
        """SI value of one user unit of ``quantity`` (one of :data:`_DIMS`' keys)."""
        if quantity not in _DIMS:
            raise KeyError(f"unknown quantity {quantity!r}; known: {sorted(_DIMS)}")
        a, b, c = _DIMS[quantity]
        return self.length_m ** a * self.force_n ** b * self.time_s ** c

    def to_si(self, quantity: str, value):
        """``value`` in this system -> SI (scalars or numpy arrays)."""
        return value * self.factor(quantity)

    def from_si(self, quantity: str, value):
        """SI ``value`` -> this system."""
        return value / self.factor(quantity)

    def label(self, quantity: str) -> str:
        """Unit label of ``quantity`` in this system (e.g. ``"in/s"``)."""
        ln = self.name.split("-")[0]
        fn = self.name.split("-")[1]
        mass = _MASS_NAMES.get(self.name, f"{fn} s^2/{ln}")
        return {"length": ln, "speed": f"{ln}/s", "density": f"{mass}/{ln}^3", "pressure": f"{fn}/{ln}^2",
                "mass": mass, "force": fn, "time": "s", "frequency": "Hz"}.get(quantity, quantity)

    def to_dict(self) -> dict:
        return {"name": self.name, "length_m": self.length_m, "force_n": self.force_n,
                "time_s": self.time_s, "mass_kg": self.mass_kg}


def unit_system(name) -> UnitSystem:
    """The :class:`UnitSystem` called ``name`` (``"m-N-s"``, ``"mm-N-s"``, ``"in-lbf-s"``, ``"ft-lbf-s"``;
    ``"SI"`` is ``"m-N-s"``); a :class:`UnitSystem` is returned unchanged.

    Parameters
    ----------
    name : str or UnitSystem
        The system's name.

    Raises
    ------
    ValueError
        Unknown name (the message lists the known ones).
    """
    if isinstance(name, UnitSystem):
        return name
    if not isinstance(name, str):
        raise ValueError(f"units must be a string such as 'in-lbf-s', got {name!r}")
    key = name.strip()
    if key.upper() == "SI":
        key = "m-N-s"
    if key not in _MASS_NAMES:
        raise ValueError(f"unknown unit system {name!r}; known: {', '.join(UNIT_SYSTEMS)} (length-force-time)")
    ln, fn, _ = key.split("-")
    return UnitSystem(key, _LENGTHS[ln], _FORCES[fn], 1.0)
