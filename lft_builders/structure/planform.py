"""Wing planform (straight-tapered, swept) and point masses attached to a beam wing.

Axes: x positive aft, y spanwise from the root (y = 0) to the tip, z up; sections are streamwise.
The beam that carries them is :class:`lft_builders.structure.beam.BeamWing`.

Examples
--------
>>> pf = WingPlanform(semi_span_m=6.096, root_chord_m=1.8288, tip_chord_m=1.8288)
>>> round(pf.area_m2(), 4)
11.1484
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["WingPlanform", "PointMass"]


def _finite_pos(name, v, allow_zero=False):
    try:
        v = float(v)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a real number, got {v!r}") from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        raise ValueError(f"{name} must be finite and {'>=' if allow_zero else '>'} 0, got {v!r}")
    return v


@dataclass
class WingPlanform:
    """Flat trapezoidal wing planform (one side), x aft, y spanwise from root (0) to tip.

    Parameters
    ----------
    semi_span_m : float
        Root-to-tip span [m].
    root_chord_m : float
        Root chord [m].
    tip_chord_m : float, optional
        Tip chord [m] (default: root chord, rectangular wing); the chord varies linearly.
    sweep_le_deg : float
        Leading-edge sweep [deg] (positive swept back).
    x_le_root_m : float
        Leading-edge x at the root [m].

    Examples
    --------
    >>> p = WingPlanform(6.096, 1.8288)
    >>> float(p.semi_chord(3.0)), float(p.area_m2())
    (0.9144, 11.1483648)
    """

    semi_span_m: float
    root_chord_m: float
    tip_chord_m: float | None = None
    sweep_le_deg: float = 0.0
    x_le_root_m: float = 0.0

    def __post_init__(self):
        self.semi_span_m = _finite_pos("semi_span_m", self.semi_span_m)
        self.root_chord_m = _finite_pos("root_chord_m", self.root_chord_m)
        self.tip_chord_m = self.root_chord_m if self.tip_chord_m is None else _finite_pos(
            "tip_chord_m", self.tip_chord_m)
        self.sweep_le_deg = float(self.sweep_le_deg)
        self.x_le_root_m = float(self.x_le_root_m)
        if not (np.isfinite(self.sweep_le_deg) and abs(self.sweep_le_deg) < 89.0):
            raise ValueError(f"sweep_le_deg must be finite and |sweep| < 89 deg, got {self.sweep_le_deg}")
        if not np.isfinite(self.x_le_root_m):
            raise ValueError("x_le_root_m must be finite")

    def _y(self, y):
        y = np.asarray(y, dtype=float)
        tol = 1e-9 * self.semi_span_m
        if not np.all(np.isfinite(y)) or np.any(y < -tol) or np.any(y > self.semi_span_m + tol):
            raise ValueError(f"spanwise station(s) outside [0, {self.semi_span_m}] m")
        return y

    def chord(self, y):
        """Local chord c(y) [m]."""
        y = self._y(y)
        return self.root_chord_m + (self.tip_chord_m - self.root_chord_m) * y / self.semi_span_m

    def semi_chord(self, y):
        """Local semi-chord b(y) = c(y) / 2 [m]."""
        return 0.5 * self.chord(y)

    def x_le(self, y):
        """Leading-edge x(y) = x_le_root + y tan(sweep_le) [m]."""
        y = self._y(y)
        return self.x_le_root_m + y * np.tan(np.radians(self.sweep_le_deg))

    def area_m2(self) -> float:
        """Planform area of this side [m^2]."""
        return 0.5 * (self.root_chord_m + self.tip_chord_m) * self.semi_span_m

    def mean_semi_chord_m(self) -> float:
        """Area-mean semi-chord S / (2 semi-span) [m]."""
        return self.area_m2() / (2.0 * self.semi_span_m)

    def to_dict(self) -> dict:
        return {"semi_span_m": self.semi_span_m, "root_chord_m": self.root_chord_m,
                "tip_chord_m": self.tip_chord_m, "sweep_le_deg": self.sweep_le_deg,
                "x_le_root_m": self.x_le_root_m}


@dataclass(kw_only=True)
class PointMass:
    """A point mass or store rigidly attached to the beam at span station ``y_m``.

    Parameters
    ----------
    y_m : float
        Attachment station on the elastic axis [m] (0 < y_m <= semi-span).
    mass_kg : float
        Mass [kg].
    x_offset_m : float
        Chordwise offset of the store's CG from the elastic axis [m], aft positive (couples plunge
        and twist).
    y_offset_m : float
        Spanwise offset of the CG from the attachment station [m] (couples plunge and bending slope).
    z_offset_m : float
        Vertical offset of the CG from the elastic axis [m], up positive (adds ``m z^2`` to the
        pitch and roll inertias through fore-aft / spanwise motion).
    inertia_roll_kgm2 : float
        Moment of inertia about the store CG's x axis [kg m^2] (acts on the bending slope).
    inertia_pitch_kgm2 : float
        Moment of inertia about the store CG's y axis [kg m^2] (acts on the twist).
    name : str
    """

    y_m: float
    mass_kg: float
    x_offset_m: float = 0.0
    y_offset_m: float = 0.0
    z_offset_m: float = 0.0
    inertia_roll_kgm2: float = 0.0
    inertia_pitch_kgm2: float = 0.0
    name: str = "store"

    def __post_init__(self):
        self.y_m = _finite_pos("PointMass.y_m", self.y_m, allow_zero=True)
        self.mass_kg = _finite_pos("PointMass.mass_kg", self.mass_kg, allow_zero=True)
        self.inertia_roll_kgm2 = _finite_pos("PointMass.inertia_roll_kgm2", self.inertia_roll_kgm2, True)
        self.inertia_pitch_kgm2 = _finite_pos("PointMass.inertia_pitch_kgm2", self.inertia_pitch_kgm2, True)
        for nm in ("x_offset_m", "y_offset_m", "z_offset_m"):
            v = float(getattr(self, nm))
            if not np.isfinite(v):
                raise ValueError(f"PointMass.{nm} must be finite")
            setattr(self, nm, v)

    def mass_matrix(self) -> np.ndarray:
        """3x3 rigid-body mass matrix on the attachment DOFs ``[w, w', phi]``."""
        x, y, z = self.x_offset_m, self.y_offset_m, self.z_offset_m
        # CG displacement (dx, dy, dz) = T @ [w, roll = w', pitch = phi]
        T = np.array([[0.0, 0.0, z], [0.0, -z, 0.0], [1.0, y, -x]])
        return self.mass_kg * T.T @ T + np.diag([0.0, self.inertia_roll_kgm2, self.inertia_pitch_kgm2])

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("y_m", "mass_kg", "x_offset_m", "y_offset_m", "z_offset_m",
                                               "inertia_roll_kgm2", "inertia_pitch_kgm2", "name")}
