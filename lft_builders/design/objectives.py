"""Cruise objective of a flying-wing design: added mass, trim drag, induced drag, power.

Each part is a small, replaceable model (after Mardanpour, Richards, Nabipour and Hodges,
"Optimization of HALE vehicle subject to flutter speed constraint"):

* **mass** -- ``m = m0 + 2 dm_wing`` (both wings of the symmetric aircraft), with ``dm_wing`` the
  ply mass of :class:`~lft_builders.design.variables.PlyModel` plus the change of motor mass.
* **cruise speed** at constant lift coefficient, ``V_c = V_c0 (m / m0)^(1/2)``, so
  ``q = q0 m / m0`` and ``C_L = m0 g / (q0 S)`` stays constant.
* **trim** -- the chordwise CG shift ``dx_cg`` (aft positive) adds the pitching moment
  ``C_L dx_cg / c_ref``, cancelled by the elevons: ``delta = delta0 - C_L dx_cg / (c_ref Cm_delta)``.
* **elevon drag** -- a quadratic polar in the deflection, ``C_D,e = c1 delta + c2 delta^2`` (delta in
  degrees, the form of a 2-D panel-code fit of the airfoil with a deflected elevon).
* **drag** -- ``D = q S (C_D0 + C_L^2 / (pi e AR) + C_D,e)`` (profile, induced by the lifting-line
  span-efficiency formula, elevon).
* **power** -- ``P = V_c D``.

Examples
--------
>>> cm = CruiseModel(mass0_kg=70.0, speed0_mps=25.0, rho_kgm3=0.0889, area_m2=32.0, aspect_ratio=32.0)
>>> r = cm.evaluate(0.0, 0.0)
>>> round(r["cl"], 3), r["added_mass_kg"]
(0.772, 0.0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["CruiseModel", "design_mass_moment"]

G0 = 9.80665


@dataclass(frozen=True)
class CruiseModel:
    """Cruise power of the aircraft as a function of its added mass and CG shift.

    Parameters
    ----------
    mass0_kg : float
        Baseline aircraft mass [kg].
    speed0_mps : float
        Baseline cruise speed [m/s].
    rho_kgm3 : float
        Cruise air density [kg/m^3].
    area_m2 : float
        Reference (wing) area of the whole aircraft [m^2].
    aspect_ratio : float
        Wing aspect ratio.
    oswald : float
        Span efficiency e.
    cd0 : float
        Profile drag coefficient (clean, elevons neutral).
    chord_ref_m : float
        Reference chord for the pitching moment [m].
    cm_delta_per_deg : float
        Elevon pitching-moment effectiveness dCm/d delta [1/deg] (negative: trailing edge down
        gives nose down).
    delta0_deg : float
        Baseline trim deflection [deg].
    elevon_c1_per_deg, elevon_c2_per_deg2 : float
        Elevon drag polar ``C_D,e = c1 delta + c2 delta^2``.
    """

    mass0_kg: float
    speed0_mps: float
    rho_kgm3: float
    area_m2: float
    aspect_ratio: float
    oswald: float = 0.9
    cd0: float = 0.012
    chord_ref_m: float = 1.0
    cm_delta_per_deg: float = -0.0087
    delta0_deg: float = 0.0
    elevon_c1_per_deg: float = 0.0
    elevon_c2_per_deg2: float = 2.0e-4

    def __post_init__(self):
        for nm in ("mass0_kg", "speed0_mps", "rho_kgm3", "area_m2", "aspect_ratio", "oswald", "chord_ref_m"):
            v = float(getattr(self, nm))
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"CruiseModel.{nm} must be finite and > 0, got {v!r}")
        if not (np.isfinite(self.cm_delta_per_deg) and self.cm_delta_per_deg != 0):
            raise ValueError("CruiseModel.cm_delta_per_deg must be finite and non-zero")

    @property
    def q0_pa(self) -> float:
        return 0.5 * self.rho_kgm3 * self.speed0_mps**2

    @property
    def cl(self) -> float:
        """Cruise lift coefficient (independent of the mass at constant C_L cruise)."""
        return self.mass0_kg * G0 / (self.q0_pa * self.area_m2)

    def evaluate(self, added_mass_kg, cg_shift_m, *, gradient: bool = False):
        """Cruise quantities for an added mass [kg] and an aft CG shift [m].

        Parameters
        ----------
        added_mass_kg : float
            Mass added to the baseline aircraft [kg].
        cg_shift_m : float
            Shift of the aircraft CG, aft positive [m].
        gradient : bool
            Also return ``d(power, drag)/d(added mass, cg shift)`` under ``"d_power"`` and
            ``"d_drag"`` (2-vectors).

        Returns
        -------
        dict
            ``added_mass_kg``, ``mass_kg``, ``speed_mps``, ``cl``, ``delta_deg``, ``cd_profile``,
            ``cd_induced``, ``cd_elevon``, ``drag_n``, ``power_w``.
        """
        dm, dx = float(added_mass_kg), float(cg_shift_m)
        m = self.mass0_kg + dm
        if m <= 0:
            raise ValueError(f"aircraft mass must stay positive, got {m} kg")
        r = m / self.mass0_kg
        V = self.speed0_mps * np.sqrt(r)
        q = self.q0_pa * r
        cl = self.cl
        ddelta_dx = -cl / (self.chord_ref_m * self.cm_delta_per_deg)
        delta = self.delta0_deg + ddelta_dx * dx
        cd_i = cl**2 / (np.pi * self.oswald * self.aspect_ratio)
        cd_e = self.elevon_c1_per_deg * delta + self.elevon_c2_per_deg2 * delta**2
        cd = self.cd0 + cd_i + cd_e
        D = q * self.area_m2 * cd
        P = V * D
        out = {"added_mass_kg": dm, "mass_kg": m, "speed_mps": float(V), "cl": float(cl),
               "delta_deg": float(delta), "cd_profile": self.cd0, "cd_induced": float(cd_i),
               "cd_elevon": float(cd_e), "drag_n": float(D), "power_w": float(P)}
        if gradient:
            dcd_dx = (self.elevon_c1_per_deg + 2 * self.elevon_c2_per_deg2 * delta) * ddelta_dx
            dD = np.array([self.q0_pa / self.mass0_kg * self.area_m2 * cd, q * self.area_m2 * dcd_dx])
            dV_dm = 0.5 * V / m
            out["d_drag"] = dD
            out["d_power"] = np.array([dV_dm * D + V * dD[0], V * dD[1]])
        return out

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def design_mass_moment(design, x, *, x_cg0_m: float = 0.0, gradient: bool = False):
    """Added mass of one wing and its chordwise first moment relative to a CG station.

    Ply mass sits on the elastic axis (``x_ea`` at each element mid-point), motors at
    ``x_ea(y) + x_offset``; both are measured from the baseline design.

    Parameters
    ----------
    design : BeamDesign
    x : (n,) array
        Design vector.
    x_cg0_m : float
        Baseline aircraft CG station [m] (moments are taken about it).
    gradient : bool
        Also return the gradients (two (n,) arrays).

    Returns
    -------
    dm_kg, dmoment_kgm : float
        Added mass of one wing [kg] and its first moment about ``x_cg0_m`` [kg m], aft positive
        (and, with ``gradient``, their gradients).
    """
    w = design.wing
    y = w.nodes_m
    per = w.n_elements // design.segments
    kappa = design.ply.kg_per_m_per_nm2
    ym = 0.5 * (y[1:] + y[:-1])
    L = np.diff(y)
    ei = w.ei_nm2(ym) if callable(w.ei_nm2) else np.full_like(ym, float(w.ei_nm2))
    arm = w.x_ea_m(ym) - x_cg0_m
    seg_m = np.array([np.sum((kappa * ei * L)[s * per:(s + 1) * per]) for s in range(design.segments)])
    seg_mom = np.array([np.sum((kappa * ei * L * arm)[s * per:(s + 1) * per]) for s in range(design.segments)])

    def parts(xv):
        scales, motors = design.state(xv)
        dm = float(np.sum((scales - 1.0) * seg_m))
        mom = float(np.sum((scales - 1.0) * seg_mom))
        for pm in motors:
            dm += pm.mass_kg
            mom += pm.mass_kg * (float(w.x_ea_m(np.array([pm.y_m]))[0]) + pm.x_offset_m - x_cg0_m)
        return dm, mom

    dm, mom = parts(x)
    dm0, mom0 = parts(design.baseline)
    if not gradient:
        return dm - dm0, mom - mom0
    gm, gmom = np.zeros(design.n), np.zeros(design.n)
    _, motors = design.state(x)
    for i, v in enumerate(design.variables):
        if v.kind == "ei_scale":
            gm[i], gmom[i] = seg_m[v.index], seg_mom[v.index]
        else:
            pm = motors[v.index]
            xa = float(w.x_ea_m(np.array([pm.y_m]))[0]) + pm.x_offset_m - x_cg0_m
            if v.kind == "motor_mass":
                gm[i], gmom[i] = 1.0, xa
            elif v.kind == "motor_x":
                gmom[i] = pm.mass_kg
            else:  # motor_y: the elastic axis may be swept
                h = 1e-6 * w.planform.semi_span_m
                ya, yb = max(pm.y_m - h, 0.0), min(pm.y_m + h, w.planform.semi_span_m)
                gmom[i] = pm.mass_kg * float(np.diff(w.x_ea_m(np.array([ya, yb])))[0]) / (yb - ya)
    return dm - dm0, mom - mom0, gm, gmom
