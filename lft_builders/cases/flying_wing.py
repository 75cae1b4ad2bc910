"""Open free-free flying-wing surrogate with body-freedom flutter (BFF).

This is an *open surrogate* in the spirit of the clearance study of a tailless flying wing in
"Investigation on flutter stability of the DLR-F19/SACCON configuration" (Table 1 mass cases,
rigid-body modes in the model). It is **not** the DLR-F19: that model's structure is not public.
The numbers below are chosen so that the classical mechanisms appear in the usual order: the
short-period root (rigid heave and pitch) rises in frequency with dynamic pressure, meets the
first symmetric wing bending and couples with it (body-freedom flutter) well below the speed of the
classical bending-torsion flutter of the same wing clamped at the centreline.

Model (half aircraft, symmetric motion, x aft, y spanwise from the centreline, z up):

* a :class:`lft_builders.structure.beam.BeamWing` bending-torsion beam on a straight elastic axis at
  ``x_ea_m`` (tapered planform whose leading edge is swept so that the elastic axis stays
  straight); the centre body, the payload bay and the fuel are mass on the beam;
* symmetry at the centreline: the root bending slope is zero, root plunge and twist are free, so
  the null space of the stiffness is exactly rigid heave (``w = 1``) and rigid pitch (``phi = 1``);
  both are built analytically, made mass-orthonormal (pitch about the centre of gravity) and the
  elastic modes are solved in their mass-orthogonal complement (mean axes), so that the rigid
  frequencies are exactly zero and no spring acts on them;
* ``boundary="clamped"``: the root plunge, slope and twist are clamped (the cantilever wing, no
  rigid modes): only classical flutter is left;
* aerodynamics (:func:`flying_wing_gaf`): Theodorsen strip theory (Prandtl-Glauert corrected) or
  the doublet lattice (panelaero, symmetric image); the streamwise incidence of each strip is the
  twist minus ``washout_tan`` times the bending slope, the bending washout of the swept wing the
  straight beam stands for (as in :mod:`lft_builders.cases.heavy_store.aero`). The rigid modes' table
  columns have the right ``k -> 0`` limits: heave gives no force at ``k = 0`` (no aerodynamic
  spring on a displacement), pitch gives the steady lift and pitching moment.

Mass cases (``MASS_CASES``, in the spirit of Table 1 of the study above): ``M1`` no fuel,
``M2`` max fuel, ``M3`` max fuel + payload, ``M4`` payload only, ``M5`` half fuel + payload.

Examples
--------
>>> fw = FlyingWing(mass_case="M1")
>>> mm = fw.modal_model(n_elastic=3)
>>> mm.names[:3], [round(float(f), 2) for f in mm.natural_frequencies_hz()[:2]]
(['heave', 'pitch', 'bending 1'], [0.0, 0.0])
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.linalg as sla

from lft_builders.structure.beam import BeamWing
from lft_builders.structure.planform import PointMass, WingPlanform
from lft_builders.modal import ModalModel

__all__ = ["FlyingWingParameters", "FlyingWing", "MASS_CASES", "RIGID_MODES", "flying_wing_gaf",
           "DEFAULT_K", "DEFAULT_MACHS"]

MASS_CASES = {
    "M1": ("no fuel", 0.0, 0.0),
    "M2": ("max fuel", 1.0, 0.0),
    "M3": ("max fuel + payload", 1.0, 1.0),
    "M4": ("payload only", 0.0, 1.0),
    "M5": ("half fuel + payload", 0.5, 1.0),
}
"""Mass case -> (label, fuel fraction of capacity, payload fraction)."""

RIGID_MODES = ("heave", "pitch")
DEFAULT_K = (0.0, 0.001, 0.005, 0.01, 0.02, 0.035, 0.05, 0.075, 0.1, 0.13, 0.16, 0.2, 0.25, 0.3, 0.4,
             0.5, 0.7, 1.0)
DEFAULT_MACHS = (0.0, 0.2, 0.4, 0.55, 0.7, 0.8, 0.85, 0.9)


@dataclass
class FlyingWingParameters:
    """Geometry, stiffness and masses of the half aircraft (SI).

    Parameters
    ----------
    semi_span_m, root_chord_m, tip_chord_m : float
        Planform (linear taper); the leading edge is swept so that the elastic axis is straight.
    x_ea_m : float
        Elastic axis x (constant along the span) [m].
    mass_root_kgpm, mass_tip_kgpm : float
        Structural mass per span, linear root -> tip [kg/m].
    cg_fraction : float
        Section centre of gravity, fraction of the local chord from the leading edge.
    gyration_fraction : float
        Section radius of gyration about its own CG, fraction of the local chord.
    ei_root_nm2, ei_tip_nm2, gj_root_nm2, gj_tip_nm2 : float
        Bending and torsional stiffness, linear root -> tip [N m^2].
    body_mass_kg, body_x_m, body_pitch_inertia_kgm2 : float
        Centre body (systems, engine) on the half aircraft: mass, CG x, pitch inertia about its CG.
    fuel_capacity_kg, fuel_span_fraction, fuel_chord_fraction : float
        Wing fuel of the half aircraft at full tanks, spread evenly over ``y / s`` in
        ``fuel_span_fraction = (start, end)``, CG at this chord fraction.
    payload_kg, payload_x_m : float
        Payload (weapon bay) of the half aircraft at the centreline and its CG x.
    washout_tan : float
        Streamwise washout per unit bending slope (``tan`` of the equivalent sweep).
    damping_g : float
        Structural damping g of the elastic modes (rigid modes: 0).
    n_elements : int
        Beam elements.
    """

    semi_span_m: float = 7.5
    root_chord_m: float = 7.0
    tip_chord_m: float = 1.6
    x_ea_m: float = 2.4
    mass_root_kgpm: float = 900.0
    mass_tip_kgpm: float = 80.0
    cg_fraction: float = 0.36
    gyration_fraction: float = 0.22
    ei_root_nm2: float = 2.0e7
    ei_tip_nm2: float = 6.0e5
    gj_root_nm2: float = 6.0e7
    gj_tip_nm2: float = 1.2e6
    body_mass_kg: float = 8000.0
    body_x_m: float = 0.6
    body_pitch_inertia_kgm2: float = 2000.0
    fuel_capacity_kg: float = 4000.0
    fuel_span_fraction: tuple = (0.1, 0.6)
    fuel_chord_fraction: float = 0.20
    payload_kg: float = 1500.0
    payload_x_m: float = 1.5
    washout_tan: float = 0.0
    damping_g: float = 0.02
    n_elements: int = 16

    def to_dict(self) -> dict:
        d = asdict(self)
        d["fuel_span_fraction"] = list(self.fuel_span_fraction)
        return d


def _lin(a, b, s):
    return lambda y: a + (b - a) * np.asarray(y, dtype=float) / s


class FlyingWing:
    """Half flying wing (symmetric motion), free-free or clamped at the centreline.

    Parameters
    ----------
    mass_case : str, optional
        One of ``MASS_CASES`` (default ``"M1"``); overridden by ``fuel_fraction`` / ``payload_fraction``.
    fuel_fraction, payload_fraction : float, optional
        Fraction of the fuel capacity and of the payload carried (0..1).
    boundary : {"free", "clamped"}
        Free-free aircraft (rigid heave and pitch) or the wing clamped at the centreline.
    params : FlyingWingParameters, optional

    Raises
    ------
    KeyError, ValueError
        Unknown mass case or boundary, fractions outside [0, 1].
    """

    def __init__(self, mass_case: str | None = "M1", *, fuel_fraction: float | None = None,
                 payload_fraction: float | None = None, boundary: str = "free",
                 params: FlyingWingParameters | None = None):
        if mass_case is not None and mass_case not in MASS_CASES:
            raise KeyError(f"unknown mass case {mass_case!r}; choose one of {sorted(MASS_CASES)}")
        if boundary not in ("free", "clamped"):
            raise ValueError(f"boundary must be 'free' or 'clamped', got {boundary!r}")
        label, f0, p0 = MASS_CASES[mass_case] if mass_case is not None else ("custom", 0.0, 0.0)
        self.fuel_fraction = float(f0 if fuel_fraction is None else fuel_fraction)
        self.payload_fraction = float(p0 if payload_fraction is None else payload_fraction)
        for nm, v in (("fuel_fraction", self.fuel_fraction), ("payload_fraction", self.payload_fraction)):
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{nm} must lie in [0, 1], got {v}")
        custom = fuel_fraction is not None or payload_fraction is not None
        self.mass_case = "custom" if custom or mass_case is None else mass_case
        self.label = "custom" if custom else label
        self.boundary = boundary
        self.params = FlyingWingParameters() if params is None else params
        self.beam = self._beam()

    # ------------------------------------------------------------------ structure
    def _beam(self) -> BeamWing:
        p = self.params
        s, cr, ct = p.semi_span_m, p.root_chord_m, p.tip_chord_m
        f_ea_root, f_ea_tip = p.x_ea_m / cr, None
        x_le_tip = p.x_ea_m - f_ea_root * ct  # straight elastic axis at constant fraction
        sweep = float(np.degrees(np.arctan2(x_le_tip, s)))
        f_ea_tip = f_ea_root
        pf = WingPlanform(s, cr, ct, sweep_le_deg=sweep)
        chord = _lin(cr, ct, s)
        m_s = _lin(p.mass_root_kgpm, p.mass_tip_kgpm, s)
        y0, y1 = (p.fuel_span_fraction[0] * s, p.fuel_span_fraction[1] * s)
        if not 0.0 <= y0 < y1 <= s:
            raise ValueError(f"fuel_span_fraction must satisfy 0 <= start < end <= 1, got {p.fuel_span_fraction}")
        fuel_density = 0.5 * self.fuel_fraction * p.fuel_capacity_kg  # per unit of the chord-weighted span
        w_int = np.trapezoid(chord(np.linspace(y0, y1, 201)), np.linspace(y0, y1, 201))

        def m_fuel(y):
            y = np.asarray(y, dtype=float)
            return np.where((y >= y0) & (y <= y1), 2 * fuel_density * chord(y) / w_int, 0.0)

        def mass(y):
            return m_s(y) + m_fuel(y)

        def cg(y):
            ms, mf = m_s(y), m_fuel(y)
            return (ms * p.cg_fraction + mf * p.fuel_chord_fraction) / (ms + mf)

        def inertia(y):
            c = chord(y)
            ms, mf = m_s(y), m_fuel(y)
            fc = cg(y)
            own = ms * ((p.gyration_fraction * c) ** 2 + ((p.cg_fraction - fc) * c) ** 2) \
                + mf * ((0.15 * c) ** 2 + ((p.fuel_chord_fraction - fc) * c) ** 2)
            return own + (ms + mf) * ((fc - f_ea_root) * c) ** 2

        pms = [PointMass(y_m=0.0, mass_kg=0.5 * p.body_mass_kg, x_offset_m=p.body_x_m - p.x_ea_m,
                         inertia_pitch_kgm2=0.5 * p.body_pitch_inertia_kgm2, name="centre body")]
        if self.payload_fraction > 0:
            pms.append(PointMass(y_m=0.0, mass_kg=0.5 * self.payload_fraction * p.payload_kg,
                                 x_offset_m=p.payload_x_m - p.x_ea_m, name="payload"))
        return BeamWing(planform=pf, mass_per_length_kgpm=mass, pitch_inertia_kgm=inertia,
                        ei_nm2=_lin(p.ei_root_nm2, p.ei_tip_nm2, s),
                        gj_nm2=_lin(p.gj_root_nm2, p.gj_tip_nm2, s), elastic_axis_chord_fraction=f_ea_tip,
                        cg_chord_fraction=cg, point_masses=pms, n_elements=p.n_elements)

    def _reduced(self):
        M, K = self.beam.fe_matrices(clamped=False)
        drop = [1] if self.boundary == "free" else [0, 1, 2]
        keep = np.setdiff1d(np.arange(M.shape[0]), drop)
        return M, K, keep

    def rigid_vectors(self) -> np.ndarray:
        """Mass-orthonormal rigid heave and pitch (about the CG) on the full DOFs, (3 (n+1), 2)."""
        if self.boundary != "free":
            return np.zeros((3 * (self.beam.n_elements + 1), 0))
        M, _, _ = self._reduced()
        nd = M.shape[0]
        h = np.zeros(nd)
        h[0::3] = 1.0
        th = np.zeros(nd)
        th[2::3] = 1.0
        h /= np.sqrt(h @ M @ h)
        th = th - (h @ M @ th) * h
        th /= np.sqrt(th @ M @ th)
        return np.stack([h, th], axis=1)

    def total_mass_kg(self) -> float:
        """Mass of the whole aircraft (both halves) [kg]."""
        M, _, _ = self._reduced()
        h = np.zeros(M.shape[0])
        h[0::3] = 1.0
        return float(2 * h @ M @ h)

    def cg_x_m(self) -> float:
        """Centre-of-gravity x of the aircraft [m] (pitch about it is mass-orthogonal to heave)."""
        M, _, _ = self._reduced()
        h = np.zeros(M.shape[0])
        h[0::3] = 1.0
        th = np.zeros(M.shape[0])
        th[2::3] = 1.0
        # z = w - (x - x_ea) phi: the heave-pitch coupling h M th = -m (x_cg - x_ea)
        return float(self.params.x_ea_m - (h @ M @ th) / (h @ M @ h))

    def modal_model(self, n_elastic: int = 4, *, n_sample_per_element: int = 6) -> ModalModel:
        """Modal model: rigid heave and pitch (free boundary) then ``n_elastic`` elastic modes.

        Parameters
        ----------
        n_elastic : int
            Elastic modes kept (ascending frequency).
        n_sample_per_element : int
            Mode-shape sampling density along the span.

        Returns
        -------
        ModalModel
            Mass-normalised (``M = I``), ``K = diag(0, 0, omega^2 ...)``, mode names ``heave``,
            ``pitch``, ``bending j`` / ``torsion j`` (by the larger of the bending and torsion
            strain energies); ``mode_shapes`` per the beam-wing contract with the washed-out
            streamwise ``twist_rad``, plus ``rigid`` (indices of the rigid modes).
        """
        M, K, keep = self._reduced()
        R = self.rigid_vectors()
        Mr, Kr = M[np.ix_(keep, keep)], K[np.ix_(keep, keep)]
        Z = sla.null_space(R[keep].T @ Mr) if R.shape[1] else np.eye(keep.size)
        lam, W = sla.eigh(Z.T @ Kr @ Z, Z.T @ Mr @ Z)
        n = int(n_elastic)
        if not 1 <= n <= lam.size:
            raise ValueError(f"n_elastic must be between 1 and {lam.size}, got {n_elastic!r}")
        E = np.zeros((M.shape[0], n))
        E[keep] = Z @ W[:, :n]
        E /= np.sqrt(np.einsum("ij,ik,kj->j", E, M, E))
        V = np.hstack([R, E])
        ns = int(n_sample_per_element)
        y = np.linspace(0.0, self.params.semi_span_m, self.beam.n_elements * ns + 1)
        w, dw, ph = self.beam.sample(V, y, clamped=False)
        b = self.beam.planform.semi_chord(y)
        tip = np.where(np.abs(w[:, -1]) >= np.abs(ph[:, -1] * b[-1]), w[:, -1], ph[:, -1] * b[-1])
        sgn = np.where(tip < 0, -1.0, 1.0)
        sgn[: R.shape[1]] = 1.0
        V, w, dw, ph = V * sgn, w * sgn[:, None], dw * sgn[:, None], ph * sgn[:, None]
        names = list(RIGID_MODES[: R.shape[1]])
        counts = {"bending": 0, "torsion": 0}
        for j in range(R.shape[1], V.shape[1]):
            kind = self._kind(V[:, j], K)
            counts[kind] += 1
            names.append(f"{kind} {counts[kind]}")
        om2 = np.concatenate([np.zeros(R.shape[1]), lam[:n]])
        g = np.concatenate([np.zeros(R.shape[1]), np.full(n, self.params.damping_g)])
        shapes = {"y_m": y, "plunge_m": w, "twist_rad": ph - self.params.washout_tan * dw,
                  "structural_twist_rad": ph, "slope_rad": dw, "x_ea_m": self.beam.x_ea_m(y),
                  "planform": self.beam.planform, "rigid": list(range(R.shape[1])),
                  "frequencies_rad": np.sqrt(om2), "fe_vectors": V}
        return ModalModel(np.eye(V.shape[1]), np.diag(om2), damping_g=g, names=names, mode_shapes=shapes)

    @staticmethod
    def _kind(v, K):
        ib = np.zeros(v.size, dtype=bool)
        ib[0::3] = ib[1::3] = True
        eb = v[ib] @ K[np.ix_(ib, ib)] @ v[ib]
        et = v[~ib] @ K[np.ix_(~ib, ~ib)] @ v[~ib]
        return "bending" if eb >= et else "torsion"

    def to_dict(self) -> dict:
        return {"mass_case": self.mass_case, "label": self.label, "fuel_fraction": self.fuel_fraction,
                "payload_fraction": self.payload_fraction, "boundary": self.boundary,
                "total_mass_kg": self.total_mass_kg(), "cg_x_m": self.cg_x_m(),
                "params": self.params.to_dict()}


def flying_wing_gaf(modal: ModalModel, *, machs=DEFAULT_MACHS, k=DEFAULT_K, aero: str = "strip",
                    n_strips: int = 40, n_chord: int = 6, n_span: int = 12):
    """Generalised aerodynamic forces of the flying wing's modes over Mach and k.

    Parameters
    ----------
    modal : ModalModel
        From :meth:`FlyingWing.modal_model`.
    machs : sequence of float
        Mach numbers (strictly increasing, < 1).
    k : sequence of float
        Reduced frequencies ``omega b_ref / V`` (include 0 and small values: the rigid modes'
        stability derivatives are the ``k -> 0`` limit).
    aero : {"strip", "dlm"}
        Theodorsen strip theory with Prandtl-Glauert (fast) or the doublet lattice (panelaero,
        symmetric image at the centreline).
    n_strips, n_chord, n_span : int
        Strip count / DLM boxes.

    Returns
    -------
    GAFTable
        ``b_ref`` = mean semi-chord of the planform.
    """
    from lft_builders.aero.table import GAFTable

    machs = np.atleast_1d(np.asarray(machs, dtype=float))
    pf = modal.mode_shapes["planform"]
    b_ref = pf.area_m2() / (2.0 * pf.semi_span_m)
    if aero == "strip":
        from lft_builders.aero.theodorsen import strip_theory_gaf

        Q = np.stack([strip_theory_gaf(modal, k, mach=float(m), n_strips=n_strips, b_ref_m=b_ref).Q[0]
                      for m in machs])
        src = f"theodorsen strip + Prandtl-Glauert ({n_strips} strips)"
    elif aero == "dlm":
        from lft_builders.aero.dlm import dlm_gaf_table

        Q = dlm_gaf_table(modal, k, machs, n_chord=n_chord, n_span=n_span, b_ref_m=b_ref,
                          symmetry="symmetric").Q
        src = f"panelaero DLM ({n_chord} x {n_span}, symmetric image)"
    else:
        raise ValueError(f"aero must be 'strip' or 'dlm', got {aero!r}")
    return GAFTable(np.asarray(k, float), Q, b_ref, machs, names=list(modal.names), source=src)

