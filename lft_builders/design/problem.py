"""The design problem: design vector -> mass and drag increments, power, flutter speed (and gradients).

Combines a :class:`~lft_builders.design.variables.BeamDesign` (one wing of a symmetric aircraft),
its :class:`~lft_builders.design.flutter.FlutterConstraint` and a
:class:`~lft_builders.design.objectives.CruiseModel`. The flutter requirement is
``V_f(x) >= speed_required_mps``; the constraint handed to optimisers is the normalised
``V_f / V_required - 1 >= 0``.

Examples
--------
>>> from lft_builders.structure.beam import goland_wing
>>> from lft_builders.design.variables import BeamDesign, DesignVariable
>>> from lft_builders.design.flutter import FlutterConstraint
>>> from lft_builders.design.objectives import CruiseModel
>>> d = BeamDesign(goland_wing(n_elements=8), [DesignVariable("ei_scale", 0, 1.0, 2.0, 1.0)],
...                segments=1, n_basis=4)
>>> prob = DesignProblem(d, FlutterConstraint(d, rho_kgm3=1.225, speed_max_mps=250.0),
...                      CruiseModel(2000.0, 100.0, 1.225, 20.0, 8.0), speed_required_mps=120.0)
>>> ev = prob.evaluate(d.baseline)
>>> ev.feasible, ev.added_mass_kg
(True, 0.0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lft_builders.design.objectives import design_mass_moment

__all__ = ["DesignProblem", "DesignEvaluation"]


@dataclass
class DesignEvaluation:
    """One evaluated design (objectives, flutter speed, feasibility).

    Attributes
    ----------
    x : (n,) ndarray
    added_mass_kg, cg_shift_m, drag_n, drag_increment_n, power_w : float
        Aircraft added mass, CG shift (aft positive), cruise drag and its increment over the
        baseline, cruise power.
    flutter_speed_mps : float
        Lowest flutter speed (``speed_max_mps`` of the constraint when none was found below it).
    flutter_found : bool
    feasible : bool
        ``flutter_speed_mps >= (1 + speed_margin) speed_required_mps`` (to a relative 1e-7, the
        tolerance of a constraint an optimiser has made active).
    """

    x: np.ndarray
    added_mass_kg: float
    cg_shift_m: float
    drag_n: float
    drag_increment_n: float
    power_w: float
    flutter_speed_mps: float
    flutter_found: bool
    feasible: bool

    def to_dict(self) -> dict:
        return {"x": [float(v) for v in self.x], "added_mass_kg": self.added_mass_kg,
                "cg_shift_m": self.cg_shift_m, "drag_n": self.drag_n,
                "drag_increment_n": self.drag_increment_n, "power_w": self.power_w,
                "flutter_speed_mps": float(self.flutter_speed_mps), "flutter_found": bool(self.flutter_found),
                "feasible": bool(self.feasible)}


class DesignProblem:
    """Objectives and flutter constraint of a symmetric aircraft's wing design.

    Parameters
    ----------
    design : BeamDesign
        One wing (the other is its mirror image; masses count twice).
    flutter : FlutterConstraint
    cruise : CruiseModel
    speed_required_mps : float
        Required flutter-free speed [m/s].
    x_cg0_m : float
        Baseline aircraft CG station in the wing's x axis [m].
    speed_margin : float
        Relative margin of the optimisation constraint, ``V_f >= (1 + margin) V_required``: it
        covers the difference between the fixed-basis model the optimisers use and the design's own
        modes of the independent re-check (a few tenths of a percent on the HALE example).
    """

    def __init__(self, design, flutter, cruise, *, speed_required_mps: float, x_cg0_m: float = 0.0,
                 speed_margin: float = 0.0):
        self.design, self.flutter, self.cruise = design, flutter, cruise
        self.v_req = float(speed_required_mps)
        if not (np.isfinite(self.v_req) and 0 < self.v_req < flutter.v_max):
            raise ValueError(f"speed_required_mps must lie in (0, speed_max_mps = {flutter.v_max}), "
                             f"got {speed_required_mps}")
        self.x_cg0 = float(x_cg0_m)
        self.margin = float(speed_margin)
        if not (np.isfinite(self.margin) and 0.0 <= self.margin < 0.5):
            raise ValueError(f"speed_margin must lie in [0, 0.5), got {speed_margin}")
        self.v_target = self.v_req * (1.0 + self.margin)
        self.baseline_cruise = cruise.evaluate(0.0, 0.0)
        self.history: list[DesignEvaluation] = []

    def _mass_cg(self, x, gradient=False):
        out = design_mass_moment(self.design, x, x_cg0_m=self.x_cg0, gradient=gradient)
        dm, mom = 2.0 * out[0], 2.0 * out[1]
        m = self.cruise.mass0_kg + dm
        dx = mom / m
        if not gradient:
            return dm, dx
        gdm, gmom = 2.0 * out[2], 2.0 * out[3]
        gdx = gmom / m - mom / m**2 * gdm
        return dm, dx, gdm, gdx

    def evaluate(self, x, *, keep: bool = True) -> DesignEvaluation:
        """Evaluate design ``x`` (kept in :attr:`history` when ``keep``).

        Parameters
        ----------
        x : (n,) array
        keep : bool

        Returns
        -------
        DesignEvaluation
        """
        x = self.design.check(x)
        dm, dx = self._mass_cg(x)
        c = self.cruise.evaluate(dm, dx)
        fl = self.flutter.solve(x, gradient=False)
        ev = DesignEvaluation(x.copy(), dm, dx, c["drag_n"], c["drag_n"] - self.baseline_cruise["drag_n"],
                              c["power_w"], float(fl.speed_mps), fl.found, bool(fl.speed_mps >= self.v_target * (1.0 - 1e-7)))
        if keep:
            self.history.append(ev)
        return ev

    def power(self, x):
        """(P / P0, gradient) for gradient-based optimisers."""
        x = self.design.check(x)
        dm, dx, gdm, gdx = self._mass_cg(x, gradient=True)
        c = self.cruise.evaluate(dm, dx, gradient=True)
        p0 = self.baseline_cruise["power_w"]
        return c["power_w"] / p0, (c["d_power"][0] * gdm + c["d_power"][1] * gdx) / p0

    def flutter_margin(self, x):
        """(V_f / V_target - 1, gradient): the inequality constraint (>= 0), V_target = (1 + margin) V_req."""
        fl = self.flutter.solve(self.design.check(x))
        return fl.speed_mps / self.v_target - 1.0, fl.gradient / self.v_target
