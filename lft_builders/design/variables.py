"""Design variables on a cantilever beam wing and the map design vector -> structural model.

Two kinds of design variable, after Mardanpour, Richards, Nabipour and Hodges, "Optimization of HALE
vehicle subject to flutter speed constraint" (the flatwise bending stiffness raised by added carbon
plies, and the chordwise positions of the motors):

* ``ei_scale`` -- the bending stiffness EI of one span segment multiplied by ``s >= 1``. The added
  stiffness comes from 0-degree plies on the two spar caps (:class:`PlyModel`), whose mass is added
  on the elastic axis: ``dm/dy = (s - 1) EI0(y) * 2 rho_ply / (E_ply h^2)``.
* ``motor_x`` (chordwise offset of a motor's CG from the elastic axis, aft positive [m]),
  ``motor_y`` (span station [m]) and ``motor_mass`` [kg] of point masses added to the wing.

The structural model is a Ritz projection on a FIXED basis: the first ``n_basis`` mass-normalised
modes ``Phi0`` of the baseline wing (motors included). ``M(x) = Phi0^T M_fe(x) Phi0`` and
``K(x) = Phi0^T K_fe(x) Phi0`` are full symmetric matrices; the aerodynamics in that basis do not
depend on the design (the planform is fixed), so one aerodynamic model serves every design. The FE
matrices are affine in the stiffness scales and the motor masses, so their derivatives are exact;
the motor-position derivatives are the analytic derivatives of the rigid-body point-mass matrix and
of the Hermite interpolation (one-sided at the element nodes).

Examples
--------
>>> from lft_builders.structure.beam import goland_wing
>>> d = BeamDesign(goland_wing(n_elements=8), [DesignVariable("ei_scale", 0, 1.0, 2.0, 1.0)],
...                segments=2, n_basis=4)
>>> mm = d.modal_model(d.baseline)
>>> bool(np.allclose(mm.M, np.eye(4)))
True
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from lft_builders.modal import ModalModel
from lft_builders.structure.beam import BeamWing
from lft_builders.structure.planform import PointMass

__all__ = ["PlyModel", "DesignVariable", "BeamDesign", "VARIABLE_KINDS"]

VARIABLE_KINDS = ("ei_scale", "motor_x", "motor_y", "motor_mass")


@dataclass(frozen=True)
class PlyModel:
    """Mass of the added flatwise bending stiffness: unidirectional plies on two spar caps.

    Two caps of area ``A`` at ``+-h/2`` from the neutral axis give ``EI = 2 E A (h/2)^2``, so an
    increment ``dEI`` costs ``dm/dy = rho dEI * 2 / (E h^2)`` per unit span.

    Parameters
    ----------
    modulus_pa : float
        Ply modulus along the fibres [Pa] (carbon/epoxy ~ 1.3e11).
    density_kgm3 : float
        Ply density [kg/m^3] (~ 1600).
    spar_depth_m : float
        Distance between the two caps [m].

    Examples
    --------
    >>> round(PlyModel(1.3e11, 1600.0, 0.1).kg_per_m_per_nm2 * 1e6, 4)
    2.4615
    """

    modulus_pa: float = 1.3e11
    density_kgm3: float = 1600.0
    spar_depth_m: float = 0.1

    def __post_init__(self):
        for nm in ("modulus_pa", "density_kgm3", "spar_depth_m"):
            v = float(getattr(self, nm))
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"PlyModel.{nm} must be finite and > 0, got {v!r}")

    @property
    def kg_per_m_per_nm2(self) -> float:
        """Added mass per unit span per unit added EI [kg/m per N m^2]."""
        return 2.0 * self.density_kgm3 / (self.modulus_pa * self.spar_depth_m**2)

    def to_dict(self) -> dict:
        return {"modulus_pa": self.modulus_pa, "density_kgm3": self.density_kgm3,
                "spar_depth_m": self.spar_depth_m}


@dataclass(frozen=True)
class DesignVariable:
    """One design variable.

    Parameters
    ----------
    kind : {"ei_scale", "motor_x", "motor_y", "motor_mass"}
        See the module docstring.
    index : int
        Segment index (``ei_scale``) or motor index (the others).
    lower, upper : float
        Bounds (``lower < upper``).
    baseline : float
        Baseline value (inside the bounds).
    """

    kind: str
    index: int
    lower: float
    upper: float
    baseline: float

    def __post_init__(self):
        if self.kind not in VARIABLE_KINDS:
            raise ValueError(f"design variable kind must be one of {VARIABLE_KINDS}, got {self.kind!r}")
        lo, up, b = float(self.lower), float(self.upper), float(self.baseline)
        if not (np.isfinite(lo) and np.isfinite(up) and lo < up):
            raise ValueError(f"{self.name}: bounds must be finite with lower < upper, got {lo}, {up}")
        if not lo <= b <= up:
            raise ValueError(f"{self.name}: baseline {b} outside the bounds [{lo}, {up}]")
        if self.kind == "ei_scale" and lo < 1.0:
            raise ValueError(f"{self.name}: plies can only add stiffness, lower bound must be >= 1")

    @property
    def name(self) -> str:
        return f"{self.kind}[{self.index}]"

    def to_dict(self) -> dict:
        return {"kind": self.kind, "index": int(self.index), "lower": float(self.lower),
                "upper": float(self.upper), "baseline": float(self.baseline)}


def _hermite_derivs(xi, L):
    """Hermite cubic first, second and third y-derivatives at xi in [0, 1] (element length L)."""
    dN = np.array([(-6 * xi + 6 * xi**2) / L, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / L,
                   -2 * xi + 3 * xi**2])
    d2N = np.array([(-6 + 12 * xi) / L**2, (-4 + 6 * xi) / L, (6 - 12 * xi) / L**2, (-2 + 6 * xi) / L])
    return dN, d2N


def _beam_mass(L):
    """Consistent Hermite mass matrix of a unit mass per length, element length L."""
    return L / 420.0 * np.array([[156, 22 * L, 54, -13 * L], [22 * L, 4 * L * L, 13 * L, -3 * L * L],
                                 [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L * L, -22 * L, 4 * L * L]])


@dataclass
class BeamDesign:
    """A design space on a :class:`~lft_builders.structure.beam.BeamWing`.

    Parameters
    ----------
    wing : BeamWing
        Baseline wing WITHOUT the motors (they are given separately).
    variables : sequence of DesignVariable
        The design vector, in order.
    segments : int
        Number of equal span segments for ``ei_scale`` (each holds ``n_elements / segments``
        elements; must divide ``wing.n_elements``).
    motors : sequence of PointMass
        Baseline motors; ``motor_*`` variables refer to them by index.
    ply : PlyModel
        Mass of the added stiffness.
    n_basis : int
        Number of baseline modes in the fixed Ritz basis.
    """

    wing: BeamWing
    variables: list
    segments: int = 4
    motors: tuple = ()
    ply: PlyModel = field(default_factory=PlyModel)
    n_basis: int = 8

    def __post_init__(self):
        if not isinstance(self.wing, BeamWing):
            raise TypeError(f"wing must be a BeamWing, got {type(self.wing).__name__}")
        self.variables = list(self.variables)
        self.motors = tuple(self.motors)
        ne = self.wing.n_elements
        if int(self.segments) < 1 or ne % int(self.segments):
            raise ValueError(f"segments ({self.segments}) must divide n_elements ({ne})")
        self.segments = int(self.segments)
        for v in self.variables:
            if not isinstance(v, DesignVariable):
                raise TypeError(f"variables must be DesignVariable objects, got {type(v).__name__}")
            top = self.segments if v.kind == "ei_scale" else len(self.motors)
            if not 0 <= int(v.index) < top:
                raise ValueError(f"{v.name}: index out of range (0..{top - 1})")
            if v.kind == "motor_y" and (v.lower < 0 or v.upper > self.wing.planform.semi_span_m):
                raise ValueError(f"{v.name}: bounds must lie on the span [0, {self.wing.planform.semi_span_m}]")
        names = [v.name for v in self.variables]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate design variables: {names}")
        self._setup()

    # ------------------------------------------------------------------ set-up
    def _setup(self):
        w = self.wing
        self._M0, self._K0 = w.fe_matrices()  # no motors, no plies
        y = w.nodes_m
        per = w.n_elements // self.segments
        ei0 = w.ei_nm2
        self._Kseg, self._Mseg = [], []
        kappa = self.ply.kg_per_m_per_nm2
        for s in range(self.segments):
            lo, hi = y[s * per], y[(s + 1) * per]

            def ei_two(yy, lo=lo, hi=hi):
                base = ei0(yy) if callable(ei0) else np.full_like(yy, float(ei0))
                return base * (1.0 + ((yy >= lo) & (yy < hi)))

            self._Kseg.append(replace(w, ei_nm2=ei_two, point_masses=()).fe_matrices()[1] - self._K0)
            Mp = np.zeros((3 * (w.n_elements + 1),) * 2)
            for e in range(s * per, (s + 1) * per):
                L = y[e + 1] - y[e]
                ym = 0.5 * (y[e] + y[e + 1])
                ei_mid = float(ei0(np.array([ym]))[0]) if callable(ei0) else float(ei0)
                idx = np.array([0, 1, 3, 4]) + 3 * e
                Mp[np.ix_(idx, idx)] += kappa * ei_mid * _beam_mass(L)
            self._Mseg.append(Mp[3:, 3:])
        x0 = self.baseline
        M, K = self.fe_matrices(x0)
        import scipy.linalg as sla

        lam, V = sla.eigh(K, M)
        if self.n_basis > lam.size:
            raise ValueError(f"n_basis ({self.n_basis}) exceeds the FE size {lam.size}")
        self.basis = V[:, : self.n_basis]
        self.basis_frequencies_rad = np.sqrt(np.clip(lam[: self.n_basis], 0, None))

    # ------------------------------------------------------------------ vector handling
    @property
    def n(self) -> int:
        return len(self.variables)

    @property
    def baseline(self) -> np.ndarray:
        return np.array([v.baseline for v in self.variables], dtype=float)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) arrays."""
        return (np.array([v.lower for v in self.variables]), np.array([v.upper for v in self.variables]))

    @property
    def names(self) -> list[str]:
        return [v.name for v in self.variables]

    def check(self, x) -> np.ndarray:
        """Validate a design vector (shape, finite, within the bounds up to 1e-9)."""
        x = np.asarray(x, dtype=float).ravel()
        if x.shape != (self.n,):
            raise ValueError(f"design vector must have {self.n} entries {self.names}, got shape {x.shape}")
        lo, up = self.bounds
        tol = 1e-9 * np.maximum(1.0, np.abs(up - lo))
        if not np.all(np.isfinite(x)) or np.any(x < lo - tol) or np.any(x > up + tol):
            raise ValueError(f"design vector {x.tolist()} outside the bounds {lo.tolist()} .. {up.tolist()}")
        return x

    def state(self, x):
        """Stiffness scales per segment and the motors of design ``x``."""
        x = self.check(x)
        scales = np.ones(self.segments)
        mot = [dict(y=m.y_m, x=m.x_offset_m, mass=m.mass_kg) for m in self.motors]
        key = {"motor_x": "x", "motor_y": "y", "motor_mass": "mass"}
        for v, val in zip(self.variables, x):
            if v.kind == "ei_scale":
                scales[v.index] = val
            else:
                mot[v.index][key[v.kind]] = val
        motors = [replace(m, y_m=d["y"], x_offset_m=d["x"], mass_kg=d["mass"]) for m, d in zip(self.motors, mot)]
        return scales, motors

    # ------------------------------------------------------------------ FE and modal matrices
    def _motor_blocks(self, pm: PointMass, deriv: str | None = None):
        """Free-DOF contribution of one motor (or its derivative w.r.t. x, y or mass)."""
        G, idx = self.wing.point_operator(pm.y_m)
        Mp = pm.mass_matrix()
        if deriv == "mass":
            Mp = Mp - np.diag([0.0, pm.inertia_roll_kgm2, pm.inertia_pitch_kgm2])
            B = G.T @ (Mp / pm.mass_kg if pm.mass_kg > 0 else replace(pm, mass_kg=1.0).mass_matrix()
                       - np.diag([0.0, pm.inertia_roll_kgm2, pm.inertia_pitch_kgm2])) @ G
        elif deriv == "x":
            T = np.array([[0.0, 0.0, pm.z_offset_m], [0.0, -pm.z_offset_m, 0.0], [1.0, pm.y_offset_m, -pm.x_offset_m]])
            dT = np.zeros((3, 3))
            dT[2, 2] = -1.0
            B = G.T @ (pm.mass_kg * (dT.T @ T + T.T @ dT)) @ G
        elif deriv == "y":
            ne = self.wing.n_elements
            L = self.wing.planform.semi_span_m / ne
            e = int(idx[0] // 3)
            xi = pm.y_m / L - e
            dN, d2N = _hermite_derivs(xi, L)
            dG = np.zeros((3, 6))
            dG[0, [0, 1, 3, 4]] = dN
            dG[1, [0, 1, 3, 4]] = d2N
            dG[2, [2, 5]] = [-1.0 / L, 1.0 / L]
            B = dG.T @ Mp @ G + G.T @ Mp @ dG
        else:
            B = G.T @ Mp @ G
        out = np.zeros((3 * (self.wing.n_elements + 1),) * 2)
        out[np.ix_(idx, idx)] = B
        return out[3:, 3:]

    def fe_matrices(self, x):
        """FE mass and stiffness (free DOFs) of design ``x``."""
        scales, motors = self.state(x)
        K = self._K0 + sum((s - 1.0) * Ks for s, Ks in zip(scales, self._Kseg))
        M = self._M0 + sum((s - 1.0) * Ms for s, Ms in zip(scales, self._Mseg))
        for pm in motors:
            M = M + self._motor_blocks(pm)
        return M, K

    def fe_derivatives(self, x):
        """List of ``(dM/dx_i, dK/dx_i)`` FE matrices, one per design variable."""
        _, motors = self.state(x)
        zero = np.zeros_like(self._K0)
        out = []
        for v in self.variables:
            if v.kind == "ei_scale":
                out.append((self._Mseg[v.index], self._Kseg[v.index]))
            else:
                out.append((self._motor_blocks(motors[v.index], v.kind.split("_")[1]), zero))
        return out

    def modal_model(self, x) -> ModalModel:
        """Ritz model of design ``x`` on the fixed baseline basis (``mode_shapes`` for strip theory)."""
        M, K = self.fe_matrices(x)
        P = self.basis
        return ModalModel(P.T @ M @ P, P.T @ K @ P, damping_g=self.wing.damping_g,
                          names=[f"basis {i + 1}" for i in range(self.n_basis)], mode_shapes=self.basis_shapes())

    def modal_derivatives(self, x):
        """List of ``(dM, dK)`` in the fixed basis, one per design variable."""
        P = self.basis
        return [(P.T @ dM @ P, P.T @ dK @ P) for dM, dK in self.fe_derivatives(x)]

    def basis_shapes(self, n_per_element: int = 8) -> dict:
        """Beam-wing mode-shape dictionary of the fixed basis (the strip-theory contract)."""
        w = self.wing
        y = np.linspace(0.0, w.planform.semi_span_m, w.n_elements * n_per_element + 1)
        pl, sl, tw = w.sample(self.basis, y)
        return {"y_m": y, "plunge_m": pl, "twist_rad": tw, "slope_rad": sl, "x_ea_m": w.x_ea_m(y),
                "planform": w.planform}

    # ------------------------------------------------------------------ independent model
    def wing_at(self, x) -> BeamWing:
        """The design as a stand-alone :class:`BeamWing` (plies as extra mass on the elastic axis).

        Used for the independent re-check: its own modes, its own strip-theory table, p-k.
        """
        scales, motors = self.state(x)
        w = self.wing
        y = w.nodes_m
        per = w.n_elements // self.segments
        edges = y[::per]
        kappa = self.ply.kg_per_m_per_nm2

        def seg_scale(yy):
            i = np.clip(np.searchsorted(edges, yy, side="right") - 1, 0, self.segments - 1)
            return scales[i]

        def val(p, yy):
            return p(yy) if callable(p) else np.full_like(np.asarray(yy, float), float(p))

        ei = lambda yy: val(w.ei_nm2, yy) * seg_scale(yy)  # noqa: E731
        dm = lambda yy: (seg_scale(yy) - 1.0) * kappa * val(w.ei_nm2, yy)  # noqa: E731
        m = lambda yy: val(w.mass_per_length_kgpm, yy) + dm(yy)  # noqa: E731
        fea = lambda yy: val(w.elastic_axis_chord_fraction, yy)  # noqa: E731
        fcg0 = w.elastic_axis_chord_fraction if w.cg_chord_fraction is None else w.cg_chord_fraction
        # the section static moment S = m0 (fcg0 - fea) c is unchanged by mass on the EA
        fcg = lambda yy: fea(yy) + (val(fcg0, yy) - fea(yy)) * val(w.mass_per_length_kgpm, yy) / m(yy)  # noqa: E731
        return replace(w, ei_nm2=ei, mass_per_length_kgpm=m, cg_chord_fraction=fcg,
                       point_masses=tuple(w.point_masses) + tuple(motors))

    def to_dict(self) -> dict:
        return {"variables": [v.to_dict() for v in self.variables], "segments": self.segments,
                "motors": [m.to_dict() for m in self.motors], "ply": self.ply.to_dict(),
                "n_basis": self.n_basis}
