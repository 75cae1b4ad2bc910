"""Flutter LFT builders: the aeroelastic state space as an LFT in flight and structural parameters.

The aeroelastic model is Eq. (7) of "Flutter Analysis for the F-16A/B in Heavy Store Configuration"
("the paper") with ``k = omega b / V`` (``b`` = the table's ``b_ref``) and the RFA of Roger (1977)
``Q(pbar) = A0 + pbar A1 + pbar^2 A2 + sum_j pbar/(pbar + beta_j) A_(2+j)``, ``pbar = s b / V``::

    Mbar eta'' = -Kbar eta - Cbar eta' + q sum_j A_(2+j) x_j,     x_j' = eta' - beta_j (V/b) x_j
    Mbar = M - q (b/V)^2 A2,   Cbar = C - q (b/V) A1,   Kbar = K - q A0

State ``x = [eta, eta', x_1, ..., x_N]`` (``n (2 + N)`` states), input ``u`` = modal forces,
output ``y = eta``. The builders write ``E(theta) x' = F(theta) x + G u`` with ``E = diag(I, Mbar, I)``
polynomial in each normalised parameter ``delta`` and pull every parameter out into a repeated real
block (``Delta = diag(delta_flight I, delta_1 I, ...)``); the mass matrix enters through the inverse
of ``E`` exactly (no approximation). Each block is then reduced exactly (controllable and observable
part of its realisation in ``1/delta``), and the repetition before and after is reported.

Builders
--------
* :func:`dynamic_pressure_lft`: ``q = q0 + dq`` at a fixed speed and Mach (the paper's Eq. 12-19); the
  exact version has ``dq`` also in the apparent mass ``M - A2 (b/V)^2 q`` (entering by inversion);
  ``frozen_apparent_mass=True`` keeps ``q0`` there (the paper's Eq. 30 with ``dq = 0``).
* :func:`mach_lft`: Mach at a fixed altitude (the paper's Eq. 20-29): ``q = rho a^2 Ma^2 / 2`` and
  ``b/V = b/(a Ma)`` exact, RFA coefficient matrices fitted per element as polynomials in Mach
  (:func:`lft_builders.robust.mach_fit.fit_mach_polynomials`; order
  selectable, fit error reported; common lag roots).
* :func:`speed_lft`: true airspeed at a fixed density (RFA at one Mach).
* Structural parameters (combinable with each of them), from :mod:`lft_builders.robust.parameters`:
  ``mass_parameter``, ``store_mass_parameter`` (mass through the inverse), ``damping_parameter``
  (additive structural damping ``g``), ``stiffness_parameter`` (+- percent on all or chosen modes).

Examples
--------
>>> import numpy as np
>>> from lft_builders.modal import ModalModel
>>> mm = ModalModel(np.eye(2), np.diag([100.0, 400.0]))
>>> coef = np.zeros((4, 2, 2)); coef[0] = [[0.0, 2.0], [0.0, -1.0]]; coef[3] = 0.1 * np.eye(2)
>>> flt = dynamic_pressure_lft(mm, (coef, [0.3], 0.5), speed_mps=50.0, q_pa=20.0, q_range_pa=(0.0, 80.0))
>>> flt.repetition_after
{'q': 2}
>>> bool(np.allclose(flt.state_matrix({"q": 33.0}), flt.direct_state_matrix({"q": 33.0})))
True
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from lft_builders.atmosphere import KNOT_MPS, RHO0_KGM3, isa
from lft_builders.robust import lft_core as core
from mulft.descriptor import descriptor_closed_a, descriptor_plant, reduce_blocks
from lft_builders.robust.mach_fit import MachPolynomialFit, fit_mach_polynomials, single_mach_coefficients
from lft_builders.modal import ModalModel

__all__ = [
    "FlutterLFT",
    "dynamic_pressure_lft",
    "mach_lft",
    "speed_lft",
]


# --- the LFT object -------------------------------------------------------------------------


@dataclass
class FlutterLFT:
    """Aeroelastic state space as an LFT in one flight parameter and structural parameters.

    Attributes
    ----------
    system : mulft.UncertainStateSpace
        ``[[A, B], [C, D]]`` with ``u`` = modal forces, ``y = eta``; blocks in the order
        ``[flight, structural...]``; ``system.parameters`` maps names to :class:`mulft.Parameter`.
    kind : str
        ``"dynamic_pressure"``, ``"dynamic_pressure_frozen"``, ``"mach"`` or ``"speed"``.
    flight : str
        Name of the flight-parameter block (``"q"`` [Pa], ``"mach"`` [-], ``"speed"`` [m/s]).
    parameters : dict
        name -> mulft.Parameter (physical ranges), flight parameter first.
    plant : dict
        Reduced descriptor plant (``"a"``, ``"b_w"``, ``"c_z"``, ``"d_zw"``, ``"names"``, ``"sizes"``, ...).
    structural : list of StructuralParameter
        Structural parameters pulled out after the flight parameter.
    model : ModalModel
        Structural model used (hysteretic g replaced by its viscous equivalent).
    betas, b_ref : ndarray (L,), float
        Roger lag roots (reduced-frequency units) and the reference semichord [m].
    condition : dict
        Fixed flight data of the builder (``speed_mps``, ``density_kgm3``, ``sound_speed_mps``, ``mach``).
    repetition_before, repetition_after : dict
        Block repetitions before and after the exact reduction.
    fit, build_time_s : MachPolynomialFit or None, float
        Mach polynomial fit of :func:`mach_lft` (else None); wall time of the build [s].
    """

    system: object
    plant: dict = field(repr=False)
    kind: str
    flight: str
    parameters: dict
    structural: list
    model: ModalModel = field(repr=False)
    betas: np.ndarray
    b_ref: float
    condition: dict
    repetition_before: dict
    repetition_after: dict
    fit: MachPolynomialFit | None = None
    build_time_s: float = 0.0
    _coeffs: object = field(default=None, repr=False)

    @property
    def n_states(self) -> int:
        return int(self.plant["a"].shape[0])

    @property
    def n_modes(self) -> int:
        return self.model.n_modes

    @property
    def names(self) -> list[str]:
        return list(self.parameters)

    @property
    def structure(self):
        return self.system.structure

    # --- values ----------------------------------------------------------------------------
    def _physical(self, values=None) -> dict:
        values = dict(values or {})
        unknown = sorted(set(values) - set(self.parameters))
        if unknown:
            raise KeyError(f"unknown parameter(s) {unknown}; this LFT has {self.names}")
        out = {}
        for n, p in self.parameters.items():
            v = float(values.get(n, p.nominal))
            if not np.isfinite(v):
                raise ValueError(f"value of {n!r} must be finite, got {values.get(n)!r}")
            out[n] = v
        return out

    def normalised(self, values=None) -> dict:
        """Normalised deltas of physical values (missing names: nominal)."""
        phys = self._physical(values)
        return {n: (phys[n] - p.center) / p.radius for n, p in self.parameters.items()}

    def physical(self, deltas) -> dict:
        """Physical values of normalised deltas (missing names: nominal)."""
        out = {n: p.nominal for n, p in self.parameters.items()}
        for n, d in deltas.items():
            if n not in self.parameters:
                raise KeyError(f"unknown parameter {n!r}; this LFT has {self.names}")
            out[n] = self.parameters[n].center + self.parameters[n].radius * float(d)
        return out

    # --- evaluation ------------------------------------------------------------------------
    def state_matrix(self, values=None) -> np.ndarray:
        """State matrix ``A`` from the LFT at physical values (missing names: nominal).

        Values outside the ranges are allowed (the LFT is a polynomial/rational identity).
        """
        d = self.normalised(values)
        return descriptor_closed_a(self.plant, [d[n] for n in self.plant["names"]])

    def direct_state_matrix(self, values=None) -> np.ndarray:
        """State matrix built directly (the paper's Eq. 7) from the perturbed M, C, K and the
        coefficients at the flight condition, without any LFT machinery."""
        phys = self._physical(values)
        M, C, K = self.model.M, self.model.C, self.model.K
        for sp in self.structural:
            M, C, K = sp.apply(M, C, K, phys[sp.name])
        fc = self.flight_condition(phys[self.flight])
        coeffs = self._coeffs(phys[self.flight])
        frozen = self.kind == "dynamic_pressure_frozen"
        q_mass = self.parameters[self.flight].nominal if frozen else fc["q_pa"]
        coeffs = np.array(coeffs, copy=True)
        if q_mass != fc["q_pa"]:
            coeffs[2] = coeffs[2] * (q_mass / fc["q_pa"]) if fc["q_pa"] != 0 else 0 * coeffs[2]
        return core.state_matrix(M, C, K, coeffs, self.betas, self.b_ref, fc["tas_mps"], fc["q_pa"])

    def flight_condition(self, value: float) -> dict:
        """q [Pa], Mach, TAS [m/s], KEAS [kt], density [kg/m^3] at a flight-parameter value."""
        c = self.condition
        v = float(value)
        if self.kind.startswith("dynamic_pressure"):
            q, V = v, c["speed_mps"]
            rho = 2 * q / V**2
            mach = c.get("mach")
        elif self.kind == "mach":
            rho, a = c["density_kgm3"], c["sound_speed_mps"]
            V, mach = a * v, v
            q = 0.5 * rho * V**2
        else:
            rho, V = c["density_kgm3"], v
            q = 0.5 * rho * V**2
            a = c.get("sound_speed_mps")
            mach = V / a if a else c.get("mach")
        keas = np.sqrt(2 * max(q, 0.0) / RHO0_KGM3) / KNOT_MPS
        return {"q_pa": float(q), "mach": None if mach is None else float(mach), "tas_mps": float(V),
                "keas": float(keas), "density_kgm3": float(rho)}

    def plant_tuple(self, fixed=None):
        """``(A, Bw, Cz, Dzw, structure)`` for :mod:`mulft.real.crossing`, with structural blocks named
        in ``fixed`` (physical values) closed into the plant."""
        from mulft.plant import close_blocks

        s = self.system
        if not fixed:
            return s.a, s.b_w, s.c_z, s.d_zw, s.structure
        nd = {n: (float(v) - self.parameters[n].center) / self.parameters[n].radius
              for n, v in fixed.items()}
        if self.flight in nd:
            raise ValueError("the flight parameter cannot be fixed here")
        return close_blocks(s.a, s.b_w, s.c_z, s.d_zw, s.structure, nd)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "flight": self.flight, "n_states": self.n_states,
                "n_modes": self.n_modes, "n_lags": int(self.betas.size),
                "parameters": {n: p.to_dict() for n, p in self.parameters.items()},
                "structural": [s.to_dict() for s in self.structural],
                "condition": {k: (None if v is None else float(v)) for k, v in self.condition.items()},
                "repetition_before": dict(self.repetition_before),
                "repetition_after": dict(self.repetition_after),
                "fit": None if self.fit is None else {"order": self.fit.order,
                                                      "fit_error": self.fit.fit_error,
                                                      "gaf_error": self.fit.gaf_error},
                "build_time_s": self.build_time_s}


# --- assembly -------------------------------------------------------------------------------


def _check_model(model):
    if not isinstance(model, ModalModel):
        raise TypeError(f"model must be a lft_builders.ModalModel, got {type(model).__name__}")
    if np.any(model.damping_g > 0):
        # hysteretic g is frequency-domain only; take its viscous equivalent at each mode
        d = np.sqrt(np.clip(np.diag(model.K) * np.diag(model.M), 0, None)) * model.damping_g
        model = model.with_changes(C=model.C + np.diag(d), damping_g=np.zeros(model.n_modes))
    return model


def _assemble(kind, flight_param, model, betas, b, coef_poly, q_poly, qbv_poly, qbv2_poly,
              lag_poly, structural, condition, coeffs_fn, fit, tol, t0):
    """E(delta), F(delta) polynomials -> plant -> reduced plant -> FlutterLFT."""
    from mulft import BlockStructure, RealScalar, UncertainStateSpace

    n, nl = model.n_modes, betas.size
    nx = n * (2 + nl)
    sl = [slice(i * n, (i + 1) * n) for i in range(2 + nl)]
    deg = max(len(coef_poly) - 1 + len(q_poly) - 1, len(qbv2_poly) + len(coef_poly) - 2,
              len(qbv_poly) + len(coef_poly) - 2, len(lag_poly[0]) - 1 if nl else 0)
    E = np.zeros((deg + 1, nx, nx))
    F = np.zeros((deg + 1, nx, nx))
    E[0] = np.eye(nx)
    E[0][sl[1], sl[1]] = 0.0
    E[0][sl[1], sl[1]] += model.M
    F[0][sl[0], sl[1]] = np.eye(n)
    F[0][sl[1], sl[0]] = -model.K
    F[0][sl[1], sl[1]] = -model.C
    ma = core.poly_mul(qbv2_poly, coef_poly[:, 2])
    E[: len(ma), sl[1], sl[1]] -= ma
    ka = core.poly_mul(q_poly, coef_poly[:, 0])
    F[: len(ka), sl[1], sl[0]] += ka
    ca = core.poly_mul(qbv_poly, coef_poly[:, 1])
    F[: len(ca), sl[1], sl[1]] += ca
    for j in range(nl):
        la = core.poly_mul(q_poly, coef_poly[:, 3 + j])
        F[: len(la), sl[1], sl[2 + j]] += la
        F[0][sl[2 + j], sl[1]] = np.eye(n)
        for p, cp in enumerate(lag_poly[j]):
            F[p][sl[2 + j], sl[2 + j]] -= cp * np.eye(n)
    # structural parameters: centre offsets into E0/F0, radius into the delta^1 terms
    terms = []
    fname = flight_param.name
    dE_f = E[1:] if np.any(E[1:]) else None
    dF_f = F[1:] if np.any(F[1:]) else None
    E0, F0 = E[0].copy(), F[0].copy()
    for sp in structural:
        sp._check(n)
        e1 = np.zeros((1, nx, nx))
        f1 = np.zeros((1, nx, nx))
        off = sp.center - sp.nominal
        if sp.dM is not None:
            E0[sl[1], sl[1]] += off * sp.dM
            e1[0][sl[1], sl[1]] = sp.radius * sp.dM
        if sp.dK is not None:
            F0[sl[1], sl[0]] -= off * sp.dK
            f1[0][sl[1], sl[0]] = -sp.radius * sp.dK
        if sp.dC is not None:
            F0[sl[1], sl[1]] -= off * sp.dC
            f1[0][sl[1], sl[1]] = -sp.radius * sp.dC
        terms.append((sp.name, e1 if np.any(e1) else None, f1 if np.any(f1) else None))
    if dE_f is None and dF_f is None:
        raise ValueError(f"the flight parameter {fname!r} does not enter the model")
    terms.insert(0, (fname, dE_f, dF_f))
    names = [t[0] for t in terms]
    dup = sorted({x for x in names if names.count(x) > 1})
    if dup:
        raise ValueError(f"duplicate parameter names {dup}")
    if abs(np.linalg.det(E0[sl[1], sl[1]])) == 0 or np.linalg.cond(E0) > 1e14:
        raise ValueError("the mass matrix (with apparent mass) is singular at the range centre")
    Gu = np.zeros((nx, n))
    Gu[sl[1]] = np.eye(n)
    plant = descriptor_plant(E0, F0, Gu, terms)
    before = dict(zip(plant["names"], plant["sizes"]))
    plant = reduce_blocks(plant, tol=tol)
    after = dict(zip(plant["names"], plant["sizes"]))
    structure = BlockStructure([RealScalar(nm, int(sz)) for nm, sz in zip(plant["names"], plant["sizes"])])
    params = {fname: flight_param}
    params.update({sp.name: sp.parameter for sp in structural})
    nw = int(sum(plant["sizes"]))
    c_y = np.zeros((n, nx))
    c_y[:, :n] = np.eye(n)
    sys = UncertainStateSpace.from_plant(plant["a"], plant["b_w"], plant["b_u"], plant["c_z"],
                                         plant["d_zw"], plant["d_zu"], c_y, np.zeros((n, nw)),
                                         np.zeros((n, n)), structure, params)
    return FlutterLFT(sys, plant, kind, fname, params, list(structural), model, betas, b, condition,
                      before, after, fit, time.perf_counter() - t0, coeffs_fn)


def _flight_parameter(name, nominal, rng, what):
    from mulft import Parameter

    if rng is None:
        raise ValueError(f"give the {what} range")
    lo, hi = (float(x) for x in rng)
    return Parameter(name, float(nominal), lo, hi)


def dynamic_pressure_lft(model: ModalModel, rfa, *, speed_mps: float, q_pa: float, q_range_pa,
                         mach: float | None = None, structural=(), frozen_apparent_mass: bool = False,
                         name: str = "q", tol: float = 1e-11) -> FlutterLFT:
    """LFT in the dynamic pressure ``q`` [Pa] at a fixed true airspeed and Mach (the paper's Eq. 12-19).

    Parameters
    ----------
    model : ModalModel
        Structural model (hysteretic ``damping_g`` is taken as its viscous equivalent per mode).
    rfa : lft_builders.aero.rfa.RFA or tuple (coefficients, betas, b_ref)
        Roger fit; for a multi-Mach fit give ``mach``.
    speed_mps : float
        Fixed true airspeed [m/s] (sets ``b/V`` and the lag poles).
    q_pa : float
        Nominal dynamic pressure [Pa].
    q_range_pa : (float, float)
        Range of ``q`` [Pa] (the LFT is centred on it; evaluation outside is still exact).
    mach : float, optional
        Mach number of the RFA to use (reported in flight conditions).
    structural : sequence of StructuralParameter
        Structural parameters pulled out with ``q`` (default none).
    frozen_apparent_mass : bool
        Keep ``q_pa`` (the nominal) in the apparent-mass term ``M - A2 (b/V)^2 q`` (the paper's Eq. 30 with
        ``dq = 0``: affine LFT, as in the paper's numerical LFT). Default: exact (``dq`` enters the
        mass by inversion).
    name : str
        Block name (default ``"q"``).
    tol : float
        Relative rank tolerance of the exact block reduction.

    Returns
    -------
    FlutterLFT
    """
    t0 = time.perf_counter()
    model = _check_model(model)
    coef, betas, b, mach_used = single_mach_coefficients(rfa, mach)
    if coef.shape[-1] != model.n_modes:
        raise ValueError(f"RFA has {coef.shape[-1]} modes, the model {model.n_modes}")
    V = float(speed_mps)
    if not np.isfinite(V) or V <= 0:
        raise ValueError(f"speed_mps must be > 0, got {speed_mps!r}")
    fp = _flight_parameter(name, q_pa, q_range_pa, "dynamic pressure")
    c, r = fp.center, fp.radius
    bv = b / V
    qp = np.array([c, r])
    qbv2 = np.array([float(q_pa) * bv**2]) if frozen_apparent_mass else qp * bv**2
    lag = [np.array([bj / bv]) for bj in betas]
    kind = "dynamic_pressure_frozen" if frozen_apparent_mass else "dynamic_pressure"
    cond = {"speed_mps": V, "mach": mach_used}
    return _assemble(kind, fp, model, betas, b, coef[None], qp, qp * bv, qbv2, lag, structural, cond,
                     lambda v: coef, None, tol, t0)


def speed_lft(model: ModalModel, rfa, *, density_kgm3: float, speed_mps: float, speed_range_mps,
              mach: float | None = None, sound_speed_mps: float | None = None, structural=(),
              name: str = "speed", tol: float = 1e-11) -> FlutterLFT:
    """LFT in the true airspeed ``V`` [m/s] at a fixed density, RFA at one Mach.

    ``q = rho V^2 / 2`` and ``b / V`` exact; the lag poles ``beta_j V / b`` move with ``V``.

    Parameters
    ----------
    model, rfa : ModalModel, RFA or tuple (coefficients, betas, b_ref)
        Structural model and Roger fit, as in :func:`dynamic_pressure_lft`.
    density_kgm3 : float
        Fixed air density [kg/m^3].
    speed_mps, speed_range_mps : float, (float, float)
        Nominal true airspeed [m/s] and its range (> 0; the LFT is centred on the range).
    mach, sound_speed_mps : float, optional
        Mach number of the RFA to use; speed of sound [m/s] (flight conditions report ``V / a``).
    structural : sequence of StructuralParameter
        Structural parameters pulled out with the speed (default none).
    name, tol : str, float
        Block name (default ``"speed"``); relative rank tolerance of the exact block reduction.

    Returns
    -------
    FlutterLFT
    """
    t0 = time.perf_counter()
    model = _check_model(model)
    coef, betas, b, mach_used = single_mach_coefficients(rfa, mach)
    if coef.shape[-1] != model.n_modes:
        raise ValueError(f"RFA has {coef.shape[-1]} modes, the model {model.n_modes}")
    rho = float(density_kgm3)
    if not np.isfinite(rho) or rho <= 0:
        raise ValueError(f"density_kgm3 must be > 0, got {density_kgm3!r}")
    fp = _flight_parameter(name, speed_mps, speed_range_mps, "speed")
    if fp.lower <= 0:
        raise ValueError("the speed range must be > 0 m/s")
    v = np.array([fp.center, fp.radius])
    cond = {"density_kgm3": rho, "sound_speed_mps": sound_speed_mps, "mach": mach_used}
    return _assemble("speed", fp, model, betas, b, coef[None], 0.5 * rho * core.poly_mul(v, v),
                     0.5 * rho * b * v, np.array([0.5 * rho * b * b]), [bj / b * v for bj in betas],
                     structural, cond, lambda _v: coef, None, tol, t0)


def mach_lft(model: ModalModel, rfa, *, mach: float, mach_range, altitude_m: float | None = None,
             density_kgm3: float | None = None, sound_speed_mps: float | None = None, order: int = 2,
             fit: MachPolynomialFit | None = None, structural=(), name: str = "mach",
             tol: float = 1e-11) -> FlutterLFT:
    """LFT in the Mach number at a fixed altitude (the paper's Eq. 20-29): one repeated real Mach block.

    ``V = a Ma``, ``q = rho a^2 Ma^2 / 2`` and ``b / V = b / (a Ma)`` exact; the RFA coefficient
    matrices are polynomials of ``order`` in Mach fitted per element over the RFA's Mach numbers
    (common lag roots). The state matrix is then polynomial in Mach (degree ``order + 2``) except
    for the apparent mass, which enters through the inverse.

    Parameters
    ----------
    model : ModalModel
        Structural model (hysteretic ``damping_g`` is taken as its viscous equivalent per mode).
    rfa : lft_builders.aero.rfa.RFA or tuple (coefficients, betas, b_ref, mach)
        Multi-Mach Roger fit with common lag roots (ignored when ``fit`` is given).
    mach : float
        Nominal Mach number.
    mach_range : (float, float)
        Mach range of the block (the LFT is centred on it), > 0.
    altitude_m : float, optional
        ISA altitude [m] (sets density and speed of sound); or give ``density_kgm3`` and
        ``sound_speed_mps``.
    density_kgm3, sound_speed_mps : float, optional
        Air density [kg/m^3] and speed of sound [m/s] when ``altitude_m`` is not given.
    order : int
        Polynomial order of the Mach fit (default 2).
    fit : MachPolynomialFit, optional
        A precomputed fit (then ``rfa`` and ``order`` are not used).
    structural : sequence of StructuralParameter
        Structural parameters pulled out with the Mach number (default none).
    name, tol : str, float
        Block name (default ``"mach"``); relative rank tolerance of the exact block reduction.

    Returns
    -------
    FlutterLFT
        ``.fit`` holds the Mach fit and its error.
    """
    t0 = time.perf_counter()
    model = _check_model(model)
    if fit is None:
        fit = fit_mach_polynomials(rfa, order)
    if fit.poly.shape[-1] != model.n_modes:
        raise ValueError(f"RFA has {fit.poly.shape[-1]} modes, the model {model.n_modes}")
    if altitude_m is not None:
        if density_kgm3 is not None or sound_speed_mps is not None:
            raise ValueError("give altitude_m or (density_kgm3, sound_speed_mps), not both")
        s = isa(altitude_m)
        rho, a = float(s.density_kgm3), float(s.speed_of_sound_mps)
    else:
        if density_kgm3 is None or sound_speed_mps is None:
            raise ValueError("give altitude_m or both density_kgm3 and sound_speed_mps")
        rho, a = float(density_kgm3), float(sound_speed_mps)
        if not (rho > 0 and a > 0 and np.isfinite(rho) and np.isfinite(a)):
            raise ValueError("density_kgm3 and sound_speed_mps must be > 0")
    fp = _flight_parameter(name, mach, mach_range, "Mach")
    if fp.lower <= 0:
        raise ValueError("the Mach range must be > 0")
    b, betas = fit.b_ref, fit.betas
    v = np.array([fp.center, fp.radius])
    coef_poly = fit.coefficients_in_delta(fp.center, fp.radius)
    cond = {"density_kgm3": rho, "sound_speed_mps": a, "altitude_m": altitude_m,
            "fit_mach_min": fit.mach_range[0], "fit_mach_max": fit.mach_range[1]}
    return _assemble("mach", fp, model, betas, b, coef_poly, 0.5 * rho * a * a * core.poly_mul(v, v),
                     0.5 * rho * a * b * v, np.array([0.5 * rho * b * b]),
                     [bj * a / b * v for bj in betas], structural, cond, fit.coefficients_at, fit, tol, t0)
