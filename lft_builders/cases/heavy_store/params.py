"""Constants of the heavy-store wing surrogate: tuned stiffnesses, geometry, the tank body, the beam.

The wing, the pylon and the tank of "Flutter Analysis for the F-16A/B in Heavy Store Configuration"
(open surrogate: tuned to the paper's frequencies, not the aircraft's data); the model built from
these constants is :func:`lft_builders.cases.heavy_store.model.heavy_store_wing`.

Examples
--------
>>> p = check_params(None)
>>> p.pylon_y_m < p.semi_span_m
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lft_builders.cases.heavy_store.fuel import FuelState
from lft_builders.structure.beam import BeamWing
from lft_builders.structure.planform import PointMass, WingPlanform

__all__ = [
    "HeavyStoreParameters",
    "check_params",
    "build_wing",
    "elastic_axis_sweep_tan",
    "store_mass_matrix",
    "TARGET_FREQUENCIES_HZ",
    "MODE_KINDS",
    "EI_ROOT_NM2",
    "GJ_ROOT_NM2",
    "PYLON_PITCH_STIFFNESS_NMPRAD",
    "PYLON_YAW_STIFFNESS_NMPRAD",
    "PYLON_DAMPING_G",
    "pylon_damping",
]

# ------------------------------------------------------------------------------ tuned constants
TARGET_FREQUENCIES_HZ = (4.93, 5.35, 7.22, 7.52)
"""Fig. 4 of the heavy-store paper: wing bending, wing torsion, tank (PT) yaw, tank pitch [Hz]."""

MODE_KINDS = ("wing bending", "wing torsion", "tank yaw", "tank pitch")

EI_ROOT_NM2 = 1.706e7
"""Root bending stiffness [N m^2] (tuned: mode 1 = 4.93 Hz at the nominal state)."""
GJ_ROOT_NM2 = 2.071e6
"""Root torsional stiffness [N m^2] (tuned: mode 2 = 5.35 Hz)."""
PYLON_PITCH_STIFFNESS_NMPRAD = 4.660e6
"""Pylon pitch spring [N m / rad] (tuned: tank pitch mode = 7.52 Hz)."""
PYLON_YAW_STIFFNESS_NMPRAD = 2.692e6
"""Pylon yaw spring [N m / rad] (tuned: tank yaw mode = 7.22 Hz)."""
PYLON_DAMPING_G = 0.02
"""Structural damping g of the pylon pitch and yaw joints (hysteretic, on the joint springs only).
A bolted pylon joint with sway braces dissipates energy; 0.02 is the structural damping commonly
assumed for built-up structure in flutter analysis. Without it the tank-yaw mode, which the
planar aerodynamics hardly damp (no tank panels), is neutrally stable at zero added damping
(Re ~ -2e-4 1/s). Enters the modal model as the viscous equivalent
``C = W^-1/2 (g Phi^T K_pylon Phi) W^-1/2`` (``W = diag(omega_j)``), i.e. ``g K_pylon,jj / omega_j``
on the diagonal (:func:`pylon_damping`)."""


@dataclass(frozen=True)
class HeavyStoreParameters:
    """All constants of the heavy-store wing surrogate (SI). Defaults are the tuned model.

    Geometry: x aft, y spanwise from the clamped root, z up; store offsets are from the wing's elastic
    axis at the pylon station. Change any field with ``dataclasses.replace`` (then retune with
    :func:`tune_stiffnesses` if the frequencies should stay on target).

    Attributes
    ----------
    semi_span_m, root_chord_m, tip_chord_m : float
        Straight-tapered planform: semi-span and root and tip chords [m].
    sweep_le_deg : float
        Leading-edge sweep [deg].
    elastic_axis_fraction, section_cg_fraction : float
        Chordwise positions of the elastic axis and of the section CG, as fractions of the local
        chord from the leading edge.
    mass_per_area_kgpm2 : float
        Wing structural mass per planform area [kg/m^2] (mass per length = this times the chord).
    pitch_gyration_fraction : float
        Section pitch radius of gyration about the elastic axis, as a fraction of the chord.
    bending_taper_exponent, torsion_taper_exponent : float
        ``n`` in ``EI, GJ ~ (c / c_root)^n`` along the span.
    inboard_torsion_factor : float
        Multiplier of GJ from the root to the pylon station (stiff pylon bay and wing box).
    ei_root_nm2, gj_root_nm2 : float
        Root bending and torsional stiffness [N m^2] (tuned to the first two target frequencies).
    pylon_y_m : float
        Spanwise pylon station [m] (inside the span; a beam node for 12 or 24 elements).
    pivot_x_m, pivot_z_m : float
        Pylon pivot from the elastic axis at the pylon station [m] (x aft, z up).
    tank_centre_x_m, tank_axis_z_m : float
        Tank geometric centre (x) and tank axis (z) from the elastic axis [m].
    pylon_pitch_stiffness_nmprad, pylon_yaw_stiffness_nmprad : float
        Pylon joint springs [N m/rad] (tuned to the tank pitch and yaw frequencies).
    pylon_damping_g : float
        Structural damping g of the two pylon joints, within [0, 0.2] (see :data:`PYLON_DAMPING_G`).
    tip_mass_kg : float
        Wing-tip launcher and missile mass [kg].
    tip_x_offset_m : float
        Its CG from the tip elastic axis [m, aft positive].
    tip_pitch_inertia_kgm2, tip_roll_inertia_kgm2 : float
        Its pitch and roll inertias about its CG [kg m^2].
    washout_factor : float
        Fraction, within [0, 1.5], of the swept beam's kinematic washout ``tan(L_ea) w'`` taken off
        the twist seen by the aerodynamics (1 full, 0 none).
    """

    semi_span_m: float = 4.5
    root_chord_m: float = 3.4
    tip_chord_m: float = 1.1
    sweep_le_deg: float = 35.0
    elastic_axis_fraction: float = 0.385
    section_cg_fraction: float = 0.39  # section CG 0.5 % chord aft of the EA
    mass_per_area_kgpm2: float = 22.0
    pitch_gyration_fraction: float = 0.25  # radius of gyration about the EA / chord
    bending_taper_exponent: float = 3.0  # EI ~ (c / c_root)^n
    torsion_taper_exponent: float = 3.0  # GJ ~ (c / c_root)^n outboard of the pylon
    inboard_torsion_factor: float = 30.0  # GJ multiplier root..pylon (stiff pylon bay / wing box)
    ei_root_nm2: float = EI_ROOT_NM2
    gj_root_nm2: float = GJ_ROOT_NM2
    # pylon and tank
    pylon_y_m: float = 2.625  # 58 % semi-span, a node for n_elements = 12 or 24
    pivot_x_m: float = -0.10  # pylon pivot, from the EA (aft +), above the tank centre
    pivot_z_m: float = -0.35  # below the EA
    tank_centre_x_m: float = -0.05  # tank geometric centre from the EA (forward -)
    tank_axis_z_m: float = -0.75
    pylon_pitch_stiffness_nmprad: float = PYLON_PITCH_STIFFNESS_NMPRAD
    pylon_yaw_stiffness_nmprad: float = PYLON_YAW_STIFFNESS_NMPRAD
    pylon_damping_g: float = PYLON_DAMPING_G  # structural damping of the two pylon joints
    # wing-tip launcher + missile
    tip_mass_kg: float = 145.0
    tip_x_offset_m: float = -0.015  # missile CG 1.5 cm ahead of the tip EA
    tip_pitch_inertia_kgm2: float = 80.0
    tip_roll_inertia_kgm2: float = 2.0
    # aerodynamics: bending-slope washout of the swept beam seen by the lattice (1 full, 0 none)
    washout_factor: float = 1.0

    def planform(self) -> WingPlanform:
        """The straight-tapered planform of the wing."""
        return WingPlanform(self.semi_span_m, self.root_chord_m, self.tip_chord_m, self.sweep_le_deg)

    def to_dict(self) -> dict:
        """All fields as a dict."""
        return dict(self.__dict__)


# ------------------------------------------------------------------------------ the store body
def _part_mass_matrix(mass, inertia, r):
    """5x5 mass matrix of a rigid part on ``[w, w', phi, theta, psi]``.

    ``r = (x, y, z)``: part CG relative to the EA at the pylon station; the pylon pivot is handled
    by the caller through ``d = r - r_pivot``. CG displacement::

        u = (0, 0, w) + (w', phi, 0) x r + (0, theta, psi) x d
    """
    x, y, z, dx, dy, dz = r
    T = np.array([[0.0, 0.0, z, dz, -dy],
                  [0.0, -z, 0.0, 0.0, dx],
                  [1.0, y, -x, -dx, 0.0]])
    R = np.array([[0.0, 1.0, 0.0, 0.0, 0.0],
                  [0.0, 0.0, 1.0, 1.0, 0.0],
                  [0.0, 0.0, 0.0, 0.0, 1.0]])
    return mass * T.T @ T + R.T @ np.diag(inertia) @ R


def store_mass_matrix(params: HeavyStoreParameters, state: FuelState) -> np.ndarray:
    """5x5 mass matrix of the tank (dry + fuel) on ``[w, w', phi, theta, psi]`` at the pylon.

    Parameters
    ----------
    params : HeavyStoreParameters
        Model constants (tank and pylon position).
    state : FuelState
        Tank contents (its rigid parts).
    """
    Ms = np.zeros((5, 5))
    for p in state.parts:
        if p.mass_kg <= 0:
            continue
        x = params.tank_centre_x_m + p.x_m
        z = params.tank_axis_z_m
        r = (x, 0.0, z, x - params.pivot_x_m, 0.0, z - params.pivot_z_m)
        Ms += _part_mass_matrix(p.mass_kg, p.inertia_kgm2, r)
    return Ms


def elastic_axis_sweep_tan(params: HeavyStoreParameters) -> float:
    """``tan`` of the elastic-axis sweep, ``d x_ea / dy`` (constant on the straight-tapered planform).

    Parameters
    ----------
    params : HeavyStoreParameters
        Model constants (planform, elastic-axis chord fraction).

    Examples
    --------
    >>> round(elastic_axis_sweep_tan(HeavyStoreParameters(elastic_axis_fraction=0.4)), 4)
    0.4958
    """
    pf = params.planform()
    return float(np.tan(np.radians(pf.sweep_le_deg))
                 + params.elastic_axis_fraction * (pf.tip_chord_m - pf.root_chord_m) / pf.semi_span_m)


def build_wing(params: HeavyStoreParameters, n_elements: int, damping_g) -> BeamWing:
    """The wing beam (with the tip launcher and missile, without the tank) of the surrogate.

    Parameters
    ----------
    params : HeavyStoreParameters
        Model constants.
    n_elements : int
        Beam elements root to tip.
    damping_g : float or sequence
        Structural damping passed to :class:`~lft_builders.structure.beam.BeamWing`.
    """
    pf = params.planform()
    cr = params.root_chord_m

    def ratio(y):
        return pf.chord(y) / cr

    mpa, rg = params.mass_per_area_kgpm2, params.pitch_gyration_fraction
    ne, nt = params.bending_taper_exponent, params.torsion_taper_exponent
    tip = PointMass(y_m=params.semi_span_m, mass_kg=params.tip_mass_kg, x_offset_m=params.tip_x_offset_m,
                    inertia_pitch_kgm2=params.tip_pitch_inertia_kgm2,
                    inertia_roll_kgm2=params.tip_roll_inertia_kgm2, name="tip launcher + missile")
    return BeamWing(
        planform=pf,
        mass_per_length_kgpm=lambda y: mpa * pf.chord(y),
        pitch_inertia_kgm=lambda y: mpa * pf.chord(y) * (rg * pf.chord(y)) ** 2,
        ei_nm2=lambda y: params.ei_root_nm2 * ratio(y) ** ne,
        gj_nm2=lambda y: params.gj_root_nm2 * ratio(y) ** nt
        * np.where(y <= params.pylon_y_m, params.inboard_torsion_factor, 1.0),
        elastic_axis_chord_fraction=params.elastic_axis_fraction,
        cg_chord_fraction=params.section_cg_fraction,
        point_masses=[tip], n_elements=n_elements, damping_g=damping_g,
    )


def pylon_damping(params: HeavyStoreParameters, V: np.ndarray, lam: np.ndarray, n_beam: int) -> np.ndarray:
    """Viscous modal damping of the pylon joints, ``W^-1/2 (g Phi^T K_pylon Phi) W^-1/2``.

    Parameters
    ----------
    params : HeavyStoreParameters
        Joint stiffnesses and their structural damping ``pylon_damping_g``.
    V : (n_beam + 2, n) array
        Mass-normalised FE mode vectors (the last two DOFs are the pylon pitch and yaw).
    lam : (n,) array
        Their eigenvalues ``omega_j^2`` [rad^2/s^2].
    n_beam : int
        Number of beam DOFs.

    Returns
    -------
    (n, n) array
        Symmetric positive semi-definite damping matrix [N s per unit modal coordinate].
    """
    kp = np.zeros((n_beam + 2, n_beam + 2))
    kp[n_beam, n_beam] = params.pylon_pitch_stiffness_nmprad
    kp[n_beam + 1, n_beam + 1] = params.pylon_yaw_stiffness_nmprad
    hyst = params.pylon_damping_g * (V.T @ kp @ V)
    w = 1.0 / np.sqrt(np.sqrt(np.clip(lam, 1e-12, None)))
    c = w[:, None] * hyst * w[None, :]
    return 0.5 * (c + c.T)


def check_params(params):
    """Validated model constants (default :class:`HeavyStoreParameters` for None).

    Parameters
    ----------
    params : HeavyStoreParameters or None
        Constants to check.

    Raises
    ------
    TypeError, ValueError
        Not a HeavyStoreParameters, non-finite or out-of-range field (named in the message).
    """
    if params is None:
        return HeavyStoreParameters()
    if not isinstance(params, HeavyStoreParameters):
        raise TypeError(f"params must be a HeavyStoreParameters, got {type(params).__name__}")
    for k, v in params.to_dict().items():
        if not np.isfinite(v):
            raise ValueError(f"HeavyStoreParameters.{k} must be finite, got {v}")
    for k in ("ei_root_nm2", "gj_root_nm2", "pylon_pitch_stiffness_nmprad", "pylon_yaw_stiffness_nmprad",
              "mass_per_area_kgpm2"):
        if getattr(params, k) <= 0:
            raise ValueError(f"HeavyStoreParameters.{k} must be > 0, got {getattr(params, k)}")
    if not 0.0 <= params.pylon_damping_g <= 0.2:
        raise ValueError(f"HeavyStoreParameters.pylon_damping_g must be within [0, 0.2], "
                         f"got {params.pylon_damping_g}")
    if not 0.0 <= params.washout_factor <= 1.5:
        raise ValueError(f"HeavyStoreParameters.washout_factor must be within [0, 1.5] (1 = the swept beam's "
                         f"kinematic washout), got {params.washout_factor}")
    if not 0 < params.pylon_y_m < params.semi_span_m:
        raise ValueError(f"pylon_y_m must lie inside the span (0, {params.semi_span_m}) m, "
                         f"got {params.pylon_y_m}")
    return params
