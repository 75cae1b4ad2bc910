"""Heavy-store wing: an OPEN SURROGATE of the F-16A/B wing of "Flutter Analysis for the F-16A/B in Heavy Store Configuration" with a pylon fuel tank.

The F-16 NASTRAN model of "Flutter Analysis for the F-16A/B in Heavy Store Configuration" is not public. This module builds an open model of the same
physics, tuned openly to the paper's published numbers; it is *not* the F-16 and its flutter numbers
are not F-16 numbers.

Model
-----
* A cantilever fighter-class wing (:class:`~lft_builders.structure.BeamWing`, SI): semi-span
  4.5 m, root chord 3.4 m, tip chord 1.1 m, leading-edge sweep 35 deg, elastic axis at 38.5 %
  chord, section CG at 39 %, 22 kg/m^2 of planform (about 220 kg), bending and torsion stiffness
  tapering as chord^3, torsion stiffness 30 times higher between the root and the pylon (the pylon
  bay). The beam runs along y with streamwise sections; the sweep enters the aerodynamics twice:
  the doublet lattice sees the swept planform, and the streamwise incidence of each section is the
  twist MINUS the bending washout of a swept beam, ``alpha = phi - washout_factor tan(L_ea) w'``
  (``tan L_ea`` = 0.50, :func:`elastic_axis_sweep_tan`; an upward-bending swept-back wing loses
  incidence). ``mode_shapes["twist_rad"]`` holds that aerodynamic incidence (what the lattice and
  strip theory use), ``mode_shapes["structural_twist_rad"]`` the beam's own twist.
* A wing-tip launcher + missile (rigid :class:`~lft_builders.structure.PointMass`): 145 kg, pitch
  inertia 80 kg m^2, CG 1.5 cm ahead of the tip elastic axis.
* A pylon fuel tank (:mod:`lft_builders.cases.heavy_store.fuel`: three compartments, 2600 lb full, drained
  middle -> aft -> forward) hung below the wing at ``pylon_y_m`` = 2.625 m through a pylon that is
  flexible in pitch and yaw: the tank is a rigid body with two extra degrees of freedom, its pitch
  ``theta`` and yaw ``psi`` relative to the wing section at the pylon, restrained by the pylon
  springs ``PYLON_PITCH_STIFFNESS_NMPRAD`` and ``PYLON_YAW_STIFFNESS_NMPRAD``. The tank's kinetic
  energy is written exactly for small motions (translation of every part's CG from the wing's
  plunge, roll = bending slope and pitch = twist at the pylon plus the pylon rotations about the
  pivot, and each part's rotational inertia), so the wing mass matrix is affine in each
  compartment's fuel.

The beam has no lateral or yaw freedom, so the *tank-yaw* mode couples to the wing only through the
lateral motion of the tank's CG, which lies below the wing (wing roll) and ahead of the pivot (tank
yaw): it carries a little wing bending and hence a little aerodynamic force, but the tank's own
side force is not modelled (no tank panels), nor the missile's. The physics that matters for the
flutter of the heavy-store paper, wing bending - wing torsion coupling modulated by the tank's mass and centre
of gravity, is fully in the planar model.

Tuning (open)
-------------
Targets, from Fig. 4 of the paper and the text, at the partially filled nominal state
``NOMINAL_FUEL_LB`` = 1000 lb/tank (forward compartment full, middle empty, aft 350 of 650 lb;
the paper does not give its nominal fuel, and 1000 lb is its second Table-3 state):

==========================  ===========  ====================================
mode                        paper [Hz]    tuned by
==========================  ===========  ====================================
1 wing bending              4.93         ``EI_ROOT_NM2``
2 wing torsion              5.35         ``GJ_ROOT_NM2``
3 tank yaw                  7.22         ``PYLON_YAW_STIFFNESS_NMPRAD``
4 tank pitch                7.52         ``PYLON_PITCH_STIFFNESS_NMPRAD``
==========================  ===========  ====================================

The four stiffnesses are the solution of the four frequency equations at the nominal state by
:func:`tune_stiffnesses` (Newton on the log of the stiffnesses, all other constants fixed; rerun it
after changing any constant), rounded to 4 significant digits (every frequency within 0.1 % of its
target, tested within 1 %). The other constants were chosen by hand and by a Nelder-Mead search
over tip-store inertia, mass and CG offset, section CG, elastic axis, pylon station, tank position
and nominal fuel (objective: the paper's flutter numbers below; DLM p-k Mach sweeps at sea level),
then rounded:

* ``washout_factor = 1`` (the swept beam's kinematic washout): without it the wing's torsional
  divergence tendency makes the lower branch dive and the flutter is a hump mode whose peak
  negative damping is below 0.03, so the paper's +0.03 damping corner removes it. With it the
  bending frequency rises with airspeed and the torsion frequency falls toward it: classical
  bending-torsion flutter of the torsion branch, steep at the full-tank end (dg/dMach about 0.4 at
  2000 lb: +0.03 damping delays flutter by about 0.08 Mach instead of removing it).
* The tip missile 1.5 cm ahead of the elastic axis and the section CG 0.5 % chord behind it set
  the flutter level (the flutter Mach is sensitive to both offsets; the tip store's pitch inertia
  sets how fast the torsion frequency falls with dynamic pressure).
* The pylon at 58 % semi-span makes the bending frequency move with the fuel (4.1 Hz full, 5.7 Hz
  empty): draining the middle compartment (FFF -> FEF) brings bending toward torsion and lowers the
  flutter Mach; draining the aft one moves the tank CG forward (mass balance), and the flutter Mach
  rises again.

Achieved (:func:`lft_builders.cases.heavy_store.flutter_mach_vs_fuel`, DLM, p-k, sea level; the paper's in brackets):
flutter Mach 0.78 at FFF [0.70], 0.69 at 2000 lb, 0.58 at FEF [0.58], 0.71 at the 1000-lb nominal
[0.70 nominal, 0.696 p-k], 0.87 at 900 lb, stable to Mach 0.9 from about 850 lb down to EEE (FEE
and EEE) [paper: FEE similar to FEF, EEE stable to 0.9]; torsion mode at 4.9-5.2 Hz throughout.
Still different from the paper: FEE does not flutter below Mach 0.9 here (the rise after FEF is
steeper than the F-16's), and at the nominal state itself the crossing is shallow (the paper says
the same of FEF): +0.03 damping removes flutter there below Mach 0.9.

Examples
--------
>>> m = heavy_store_wing()
>>> np.round(m.frequencies_hz(), 2).tolist()
[4.93, 5.35, 7.22, 7.52]
>>> m.mode_kinds
['wing bending', 'wing torsion', 'tank yaw', 'tank pitch']
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg as sla

from lft_builders.structure.beam import BeamWing
from lft_builders.cases.heavy_store.fuel import NOMINAL_FUEL_LB, FuelState, fuel_state
from lft_builders.cases.heavy_store.params import (
    MODE_KINDS,
    TARGET_FREQUENCIES_HZ,
    HeavyStoreParameters,
    build_wing,
    check_params,
    elastic_axis_sweep_tan,
    pylon_damping,
    store_mass_matrix,
)
from lft_builders.modal import ModalModel

__all__ = [
    "HeavyStoreWing",
    "heavy_store_wing",
    "tune_stiffnesses",
]

def _pylon_operator(wing: BeamWing, y_m: float) -> np.ndarray:
    """(3, n_free) map from the beam's free DOFs to ``[w, w', phi]`` at station y."""
    G, idx = wing.point_operator(y_m)
    n_free = 3 * wing.n_elements
    P = np.zeros((3, n_free))
    for col, gi in enumerate(idx):
        if gi >= 3:  # node 0 is clamped
            P[:, gi - 3] += G[:, col]
    return P


def _strain_energy_split(V, K, n_beam):
    """(n_modes, 4) strain-energy fractions: beam bending, beam torsion, pylon pitch, pylon yaw.

    The beam stiffness has no bending-torsion coupling and the pylon springs act on their own DOFs,
    so the split is exact and every share is >= 0.
    """
    out = np.zeros((V.shape[1], 4))
    for j in range(V.shape[1]):
        v = V[:, j]
        e = v * (K @ v)
        out[j] = [e[:n_beam].reshape(-1, 3)[:, :2].sum(), e[:n_beam].reshape(-1, 3)[:, 2].sum(),
                  e[n_beam], e[n_beam + 1]]
        out[j] /= max(out[j].sum(), 1e-300)
    return out


def _classify(V, K, n_beam):
    """Mode kinds by the largest strain-energy share (EI, GJ, pylon pitch spring, pylon yaw spring)."""
    labels = ("wing bending", "wing torsion", "tank pitch", "tank yaw")
    return [labels[int(np.argmax(r))] for r in _strain_energy_split(V, K, n_beam)]


@dataclass
class HeavyStoreWing:
    """The heavy-store wing at one fuel state (built by :func:`heavy_store_wing`).

    Attributes
    ----------
    fuel : FuelState
        Tank contents and rigid-body data.
    params : HeavyStoreParameters
    wing : BeamWing
        The wing beam with the tip launcher/missile (the tank is added on top of it here).
    M_fe, K_fe : ndarray
        Finite-element mass and stiffness on ``[beam free DOFs (3 per node), theta, psi]``.
    modal : ModalModel
        Mass-normalised modes (``n_modes`` lowest); ``mode_shapes`` follow the beam-wing contract
        (``y_m``, ``plunge_m``, ``twist_rad``, ``slope_rad``, ``x_ea_m``, ``planform``) plus
        ``fe_vectors`` (full FE eigenvectors, incl. tank DOFs), ``tank_pitch_rad``, ``tank_yaw_rad``
        and ``mode_kinds``.
    mode_kinds : list of str
        Classification of each mode by its largest kinetic-energy share.
    """

    fuel: FuelState
    params: HeavyStoreParameters
    wing: BeamWing
    M_fe: np.ndarray = field(repr=False)
    K_fe: np.ndarray = field(repr=False)
    modal: ModalModel = field(repr=False)
    mode_kinds: list = field(default_factory=list)

    @property
    def n_modes(self) -> int:
        return self.modal.n_modes

    @property
    def n_beam_dofs(self) -> int:
        return 3 * self.wing.n_elements

    @property
    def mode_vectors(self) -> np.ndarray:
        """FE eigenvectors of the kept modes (columns), mass-normalised."""
        return self.modal.mode_shapes["fe_vectors"]

    def frequencies_hz(self) -> np.ndarray:
        """Natural frequencies of the kept modes [Hz]."""
        return self.modal.natural_frequencies_hz()

    def fe_mass_matrix(self, fuel_lb_per_tank=None) -> np.ndarray:
        """FE mass matrix at another fuel state (same wing, same DOFs)."""
        if fuel_lb_per_tank is None:
            return self.M_fe.copy()
        st = fuel_state(fuel_lb_per_tank)
        return self._mass(st)

    def _mass(self, st: FuelState) -> np.ndarray:
        Mb, _ = self.wing.fe_matrices()
        return _assemble_mass(Mb, self.params, self.wing, st)

    def modal_in_basis(self, fuel_lb_per_tank, *, stiffness_scale: float = 1.0) -> ModalModel:
        """ModalModel of another fuel state projected on THIS model's modes (fixed basis).

        Generalised mass ``Phi^T M_fe(fuel) Phi`` (full, not diagonal) and stiffness ``Phi^T K Phi``
        (times ``stiffness_scale``), same mode shapes, so the same GAF table applies. Within one drain
        segment the generalised mass is exactly affine in the fuel mass (see
        :meth:`fuel_mass_sensitivity`): this is the fuel-mass parameterisation for LFT models.
        """
        V = self.mode_vectors
        M = V.T @ self.fe_mass_matrix(fuel_lb_per_tank) @ V
        K = stiffness_scale * (V.T @ self.K_fe @ V)
        return ModalModel(0.5 * (M + M.T), 0.5 * (K + K.T), self.modal.C, damping_g=self.modal.damping_g,
                          names=list(self.modal.names), mode_shapes=dict(self.modal.mode_shapes))

    def fuel_mass_sensitivity(self, segment: str | None = None) -> np.ndarray:
        """Generalised mass per lb of fuel, ``dM/d(fuel_lb)`` [per lb], in this model's modal basis.

        Constant within a drain segment (``"middle"``: 2600-1300 lb, ``"aft"``: 1300-650,
        ``"forward"``: 650-0); default the segment this fuel state drains next. Across segment
        boundaries the slope changes (the heavy-store paper ran its mass-perturbed LFT in three separate runs for
        the same reason).

        Examples
        --------
        >>> m = heavy_store_wing(fuel_lb_per_tank=2000, n_modes=2)
        >>> dM = m.fuel_mass_sensitivity()
        >>> bool(np.allclose(m.modal_in_basis(1900).M, m.modal.M - 100 * dM))
        True
        """
        from lft_builders.cases.heavy_store.fuel import COMPARTMENTS, LB_TO_KG, RigidPart

        seg = self.fuel.segment if segment is None else segment
        comp = {c.name: c for c in COMPARTMENTS}
        if seg not in comp:
            if seg == "none":
                seg = "forward"  # empty tank: the forward compartment fills first
            else:
                raise KeyError(f"unknown drain segment {segment!r}; choose from {sorted(comp)}")
        c = comp[seg]
        from lft_builders.cases.heavy_store.fuel import TANK_RADIUS_M, solid_cylinder

        part = solid_cylinder(c.name, LB_TO_KG, c.centre_x_m, c.length_m, TANK_RADIUS_M)
        unit = FuelState(1.0, LB_TO_KG, {}, "", seg, LB_TO_KG, c.centre_x_m, part.inertia_kgm2,
                         (RigidPart(part.name, part.mass_kg, part.x_m, part.inertia_kgm2),))
        S = _store_expansion(self.params, self.wing)
        dM = S.T @ store_mass_matrix(self.params, unit) @ S
        V = self.mode_vectors
        return V.T @ dM @ V

    def to_dict(self) -> dict:
        return {
            "case": "heavy_store_wing (open surrogate of the F-16A/B heavy-store wing of 'Flutter Analysis "
                    "for the F-16A/B in Heavy Store Configuration')",
            "fuel": self.fuel.to_dict(), "params": self.params.to_dict(),
            "n_modes": self.n_modes, "n_elements": self.wing.n_elements,
            "frequencies_hz": self.frequencies_hz().tolist(), "mode_kinds": list(self.mode_kinds),
            "target_frequencies_hz": list(TARGET_FREQUENCIES_HZ),
        }

    def plot_modes(self, ax=None):
        """Plunge (solid) and semi-chord x twist (dashed) of the kept modes vs span; returns the Axes."""
        import matplotlib.pyplot as plt

        sh = self.modal.mode_shapes
        if ax is None:
            _, ax = plt.subplots()
        b = self.params.planform().semi_chord(sh["y_m"])
        for i, f in enumerate(self.frequencies_hz()):
            (ln,) = ax.plot(sh["y_m"], sh["plunge_m"][i], label=f"{i + 1}: {self.mode_kinds[i]} {f:.2f} Hz")
            ax.plot(sh["y_m"], b * sh["structural_twist_rad"][i], "--", color=ln.get_color())
        ax.axvline(self.params.pylon_y_m, color="k", lw=0.5)
        ax.set_xlabel("span y [m]")
        ax.set_ylabel("plunge (solid), b x twist (dashed) [m per unit modal coordinate]")
        ax.set_title(f"heavy-store wing, {self.fuel.fuel_lb:g} lb/tank ({self.fuel.label})")
        ax.legend(fontsize="small")
        return ax


def _store_expansion(params, wing) -> np.ndarray:
    """(5, n_beam + 2) map from all FE DOFs to the tank's ``[w, w', phi, theta, psi]``."""
    nb = 3 * wing.n_elements
    S = np.zeros((5, nb + 2))
    S[:3, :nb] = _pylon_operator(wing, params.pylon_y_m)
    S[3, nb] = 1.0
    S[4, nb + 1] = 1.0
    return S


def _assemble_mass(Mb, params, wing, st):
    nb = Mb.shape[0]
    M = np.zeros((nb + 2, nb + 2))
    M[:nb, :nb] = Mb
    S = _store_expansion(params, wing)
    M += S.T @ store_mass_matrix(params, st) @ S
    return 0.5 * (M + M.T)


def heavy_store_wing(fuel_lb_per_tank=NOMINAL_FUEL_LB, *, n_modes: int = 4, n_elements: int = 12,
                     damping_g=0.0, params: HeavyStoreParameters | None = None,
                     n_sample_per_element: int = 8) -> HeavyStoreWing:
    """The heavy-store wing surrogate at a fuel mass (full 2600 lb to empty 0 lb per tank).

    Parameters
    ----------
    fuel_lb_per_tank : float or str
        Fuel in the pylon tank [lb] in [0, 2600], or ``"FFF"``, ``"FEF"``, ``"FEE"``, ``"EEE"``.
        Default :data:`NOMINAL_FUEL_LB` (the tuned, partially filled nominal state).
    n_modes : int
        Number of modes kept (lowest first; the first four are bending, torsion, tank yaw, tank pitch
        at the nominal state; their order may change with fuel, see ``mode_kinds``).
    n_elements : int
        Beam elements (default 12: within 0.5 % of the 24-element frequencies).
    damping_g : float or array
        Structural damping g of the modes (default 0, as the paper's nominal analysis).
    params : HeavyStoreParameters, optional
        Model constants (default: the tuned surrogate).
    n_sample_per_element : int
        Mode-shape sampling density for the aerodynamics.

    Returns
    -------
    HeavyStoreWing

    Raises
    ------
    ValueError, TypeError, KeyError
        Fuel outside [0, 2600] lb or an unknown state name, bad ``n_modes``/``params``.

    Examples
    --------
    >>> m = heavy_store_wing("EEE")
    >>> m.fuel.label, round(m.fuel.mass_kg, 1)
    ('EEE', 190.0)
    """
    params = check_params(params)
    st = fuel_state(fuel_lb_per_tank)
    wing = build_wing(params, n_elements, damping_g)
    Mb, Kb = wing.fe_matrices()
    nb = Mb.shape[0]
    M = _assemble_mass(Mb, params, wing, st)
    K = np.zeros_like(M)
    K[:nb, :nb] = Kb
    K[nb, nb] = params.pylon_pitch_stiffness_nmprad
    K[nb + 1, nb + 1] = params.pylon_yaw_stiffness_nmprad
    n = int(n_modes) if not isinstance(n_modes, bool) and float(n_modes) == int(n_modes) else -1
    if not 1 <= n <= nb + 2:
        raise ValueError(f"n_modes must be an integer between 1 and {nb + 2}, got {n_modes!r}")
    lam, V = sla.eigh(K, M, subset_by_index=[0, n - 1])
    lam = np.clip(lam, 0.0, None)
    ns = int(n_sample_per_element)
    y = np.linspace(0.0, params.semi_span_m, n_elements * ns + 1)
    w, dw, ph = wing.sample(V[:nb], y)
    b = params.planform().semi_chord(y)
    tip = np.where(np.abs(w[:, -1]) >= np.abs(ph[:, -1] * b[-1]), w[:, -1], ph[:, -1] * b[-1])
    big = np.abs(V[nb:]).max(axis=0) > np.abs(np.concatenate([w, ph * b], axis=1)).max(axis=1)
    ref = np.where(big, V[nb + np.argmax(np.abs(V[nb:]), axis=0), np.arange(n)], tip)
    sgn = np.where(ref < 0, -1.0, 1.0)
    V, w, dw, ph = V * sgn, w * sgn[:, None], dw * sgn[:, None], ph * sgn[:, None]
    kinds = _classify(V, K, nb)
    names = [f"{i + 1} {k}" for i, k in enumerate(kinds)]
    # the aerodynamic (streamwise) incidence includes the swept beam's bending washout
    ph_aero = ph - params.washout_factor * elastic_axis_sweep_tan(params) * dw
    shapes = {"y_m": y, "plunge_m": w, "twist_rad": ph_aero, "structural_twist_rad": ph, "slope_rad": dw,
              "x_ea_m": wing.x_ea_m(y),
              "planform": params.planform(), "frequencies_rad": np.sqrt(lam), "normalisation": "mass",
              "fe_vectors": V, "tank_pitch_rad": V[nb], "tank_yaw_rad": V[nb + 1], "mode_kinds": kinds}
    modal = ModalModel(np.eye(n), np.diag(lam), pylon_damping(params, V, lam, nb), damping_g=damping_g,
                       names=names, mode_shapes=shapes)
    return HeavyStoreWing(st, params, wing, M, K, modal, kinds)


def tune_stiffnesses(params: HeavyStoreParameters | None = None, *, fuel_lb_per_tank=NOMINAL_FUEL_LB,
                     targets_hz=TARGET_FREQUENCIES_HZ, n_elements: int = 12, max_iter: int = 60,
                     tol: float = 1e-6):
    """Solve for (EI_root, GJ_root, pylon yaw, pylon pitch stiffness) giving the target frequencies.

    Newton iteration on ``ln s`` (the log stiffness scales) with the exact Rayleigh-quotient Jacobian
    ``d ln omega_i^2 / d ln s_k = share_ik``, the strain-energy share of stiffness k (EI, GJ, pylon
    yaw spring, pylon pitch spring) in mode i (steps limited to a factor e^0.5), until
    ``max |ln(f / f_target)| < tol``. First each target is matched to the mode (of the six lowest)
    with the largest share of its stiffness, one-to-one (so bending stays bending when a start
    point has the modes in another order); if that does not end with the four targets as the four
    lowest modes in order, the four lowest frequencies are matched to the ascending targets. Check
    the resulting ``mode_kinds``: the targets are meant as bending, torsion, tank yaw, tank pitch.

    Parameters
    ----------
    params : HeavyStoreParameters, optional
        Starting point (its four stiffnesses) and all other constants.
    fuel_lb_per_tank : float or str
        Fuel state at which the targets apply (default the nominal state).
    targets_hz : 4 floats
        Bending, torsion, tank yaw, tank pitch [Hz].
    n_elements : int
        Beam elements root to tip (the pylon station must be a node).
    max_iter : int
        Most Newton steps before giving up.
    tol : float
        Convergence limit on ``max |ln(f / f_target)|`` (a relative frequency error).

    Returns
    -------
    (HeavyStoreParameters, ndarray)
        Parameters with the tuned stiffnesses and the achieved four lowest frequencies [Hz].

    Raises
    ------
    RuntimeError
        No convergence (the target ordering is not reachable with the other constants).
    """
    p = check_params(params)
    tgt = np.asarray(targets_hz, dtype=float)
    if tgt.shape != (4,) or not np.all(np.isfinite(tgt)) or np.any(tgt <= 0):
        raise ValueError(f"targets_hz must be 4 positive frequencies, got {targets_hz!r}")
    cols = [0, 1, 3, 2]  # strain-energy columns of bending, torsion, tank yaw, tank pitch
    names = ("ei_root_nm2", "gj_root_nm2", "pylon_yaw_stiffness_nmprad", "pylon_pitch_stiffness_nmprad")

    def assigned(par, by_kind):
        m = heavy_store_wing(fuel_lb_per_tank, n_modes=6, n_elements=n_elements, params=par)
        share = _strain_energy_split(m.mode_vectors, m.K_fe, m.n_beam_dofs)[:, cols]  # (6, 4)
        f = m.frequencies_hz()
        if by_kind:  # target k <-> the mode with the largest share of stiffness k (one-to-one)
            from scipy.optimize import linear_sum_assignment

            rows, kinds = linear_sum_assignment(-share)
            sel = np.empty(4, dtype=int)
            sel[kinds] = rows
        else:
            sel = np.arange(4)
        return f[sel], share[sel], f[:4], sel

    for by_kind in (True, False):
        q = p
        for _ in range(max_iter):
            f, J, f4, sel = assigned(q, by_kind)
            r = np.log((tgt / f) ** 2)
            if np.max(np.abs(r)) < 2 * tol:
                m = heavy_store_wing(fuel_lb_per_tank, n_modes=4, n_elements=n_elements, params=q)
                if not by_kind or (np.array_equal(sel, np.arange(4)) and m.mode_kinds == list(MODE_KINDS)):
                    return q, f4
                break  # matched by kind, but not as the four lowest modes in order: try ascending
            step = np.linalg.lstsq(J, r, rcond=None)[0]
            step *= min(1.0, 0.5 / max(np.max(np.abs(step)), 1e-300))
            q = replace(q, **{nm: getattr(q, nm) * float(np.exp(st)) for nm, st in zip(names, step)})
    raise RuntimeError(f"tune_stiffnesses did not converge: frequencies {np.round(f, 4).tolist()} Hz "
                       f"vs targets {tgt.tolist()}")
