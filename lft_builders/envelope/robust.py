"""Robust clearance band: mu-certified lowest match-point flutter EAS per altitude line.

For each altitude line the flutter LFT in Mach (:func:`lft_builders.robust.lfts.mach_lft`: density and
speed of sound fixed by the altitude, the Roger RFA coefficients polynomial in Mach) carries the
uncertain structural parameters (stiffness in percent on the elastic modes, structural damping,
a fuel-mass range), and :func:`lft_builders.robust.margin.robust_flutter_margin` returns the
lowest flutter Mach over the parameter box: a worst case found by search (an upper bound, reached
by an admissible set) and, where skewed D-G mu succeeds, a certified lower bound. Both are
converted to EAS at the line's altitude. A line whose certificate fails or runs out of its time
budget is reported "not certified" (no number for the certified bound).

Cost. The Mach LFT of a free-free model with a Roger fit has a large repeated Mach block (37
copies for six modes, two lags and a quadratic Mach fit), so its exact crossing is replaced by
the p-method on the direct model for the worst-case search, and the certificate is the expensive
part: restricted (diagonal) D-G scalings of the Mach block fail at low frequency, where a slow
real root gives ``M(0)`` a large, nearly rank-one gain, and full scalings cost seconds per solve.
The time budget bounds it; a certificate that cannot complete in it is not reported.

Free-free models. The heave displacement of a free aircraft is a neutral state: no stiffness and
no aerodynamic force act on it (the heave columns of ``K`` and of the RFA's ``A0`` are exactly
zero), so the state matrix has an exact eigenvalue at 0, which the mu test would see on the
imaginary axis for every parameter set. :func:`deflate_neutral_states` removes such states (zero
columns of the plant's ``A`` and ``C_z``) exactly: the remaining eigenvalues are unchanged.

Examples
--------
>>> from lft_builders.cases.flying_wing import FlyingWing, flying_wing_gaf
>>> from lft_builders.aero.rfa import fit_roger
>>> from lft_builders.robust.lfts import mach_lft
>>> from lft_builders.robust.parameters import stiffness_parameter
>>> mm = FlyingWing("M1").modal_model(3)
>>> rfa = fit_roger(flying_wing_gaf(mm, machs=[0.3, 0.6, 0.9]), n_lags=2)
>>> flt = mach_lft(mm, rfa, mach=0.6, mach_range=(0.3, 0.9), altitude_m=6000.0,
...                structural=[stiffness_parameter(mm, percent=5, modes=[2, 3, 4])])
>>> red = deflate_neutral_states(flt)
>>> flt.n_states - red.n_states
1
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from lft_builders import airspeed
from lft_builders.robust.lfts import FlutterLFT, mach_lft
from lft_builders.robust.parameters import damping_parameter, mass_parameter, stiffness_parameter
from lft_builders.robust.margin import robust_flutter_margin

__all__ = ["DeflatedFlutterLFT", "deflate_neutral_states", "RobustLine", "RobustBand", "robust_line", "robust_band",
           "structural_parameters"]


@dataclass
class DeflatedFlutterLFT(FlutterLFT):
    """A :class:`FlutterLFT` with neutral states removed (``keep``: retained state indices).

    Attributes
    ----------
    system, plant, kind, flight, parameters, structural, model, betas, b_ref, condition : object
        As on :class:`lft_builders.robust.lfts.FlutterLFT` (the LFT before deflation).
    repetition_before, repetition_after, fit, build_time_s : object
        As on :class:`lft_builders.robust.lfts.FlutterLFT`.
    keep : ndarray of int
        Indices of the retained states.
    """

    keep: np.ndarray = None

    def direct_state_matrix(self, values=None) -> np.ndarray:
        A = super().direct_state_matrix(values)
        return A[np.ix_(self.keep, self.keep)]


def deflate_neutral_states(flt: FlutterLFT, tol: float = 0.0) -> FlutterLFT:
    """Remove states that nothing depends on (zero columns of ``A`` and ``C_z``).

    Parameters
    ----------
    flt : FlutterLFT
    tol : float
        Column norm at or below which a state counts as neutral (default exactly zero).

    Returns
    -------
    FlutterLFT
        ``flt`` itself when no state is neutral, else a :class:`DeflatedFlutterLFT` whose state
        matrices (LFT and direct) are the original ones without those rows and columns.
    """
    from mulft import UncertainStateSpace

    p = flt.plant
    a, cz = p["a"], p["c_z"]
    dead = (np.linalg.norm(a, axis=0) <= tol) & (np.linalg.norm(cz, axis=0) <= tol)
    if not np.any(dead):
        return flt
    keep = np.flatnonzero(~dead)
    plant = dict(p)
    plant["a"], plant["b_w"], plant["b_u"] = a[np.ix_(keep, keep)], p["b_w"][keep], p["b_u"][keep]
    plant["c_z"] = cz[:, keep]
    n = flt.n_modes
    c_y = np.zeros((n, a.shape[0]))
    c_y[:, :n] = np.eye(n)
    nw = plant["b_w"].shape[1]
    sys = UncertainStateSpace.from_plant(plant["a"], plant["b_w"], plant["b_u"], plant["c_z"], plant["d_zw"],
                                         plant["d_zu"], c_y[:, keep], np.zeros((n, nw)), np.zeros((n, n)),
                                         flt.system.structure, flt.parameters)
    fields = {f: getattr(flt, f) for f in flt.__dataclass_fields__ if f not in ("keep",)}
    fields.update(system=sys, plant=plant)
    return DeflatedFlutterLFT(**fields, keep=keep)


def structural_parameters(modal, *, stiffness_percent=None, damping_g=None, fuel=None) -> list:
    """Uncertain structural parameters on the elastic modes.

    Parameters
    ----------
    modal : ModalModel
        Rigid modes (zero stiffness) are left out of stiffness and damping changes.
    stiffness_percent : float or (lo, hi), optional
        Stiffness change in percent.
    damping_g : (lo, hi), optional
        Added structural damping g.
    fuel : (delta_mass_matrix, lo_kg, hi_kg), optional
        Generalised mass per kg of fuel and the fuel range about the nominal mass case [kg].

    Returns
    -------
    list of StructuralParameter
    """
    el = [int(j) for j in np.flatnonzero(np.diag(modal.K) > 1e-9 * np.max(np.diag(modal.K)))]
    out = []
    if stiffness_percent is not None:
        out.append(stiffness_parameter(modal, percent=stiffness_percent, modes=el))
    if damping_g is not None:
        lo, hi = damping_g
        out.append(damping_parameter(modal, lower=lo, upper=hi, modes=el))
    if fuel is not None:
        dM, lo, hi = fuel
        out.append(mass_parameter("fuel", dM, lo, hi))
    return out


@dataclass
class RobustLine:
    """Robust result on one altitude line (EAS [m/s] at that altitude; None where not available).

    Attributes
    ----------
    altitude_m : float
        ISA altitude of the line [m].
    worst_case_eas_mps : float or None
        EAS of the worst-case flutter Mach found (the margin's upper bound) [m/s].
    certified_eas_mps : float or None
        EAS of the mu-certified lower bound [m/s] (None: not certified).
    certified : bool
        Whether the lower bound is certified.
    worst_case : dict
        Worst-case structural parameter values (name -> value).
    mach_lower, mach_upper : float or None
        Certified lower and found upper bound of the flutter Mach.
    message : str
        Solver message ("certified", "not certified", failure).
    time_s : float
        Wall time of the line [s].
    """

    altitude_m: float
    worst_case_eas_mps: float | None
    certified_eas_mps: float | None
    certified: bool
    worst_case: dict
    mach_lower: float | None
    mach_upper: float | None
    message: str
    time_s: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class RobustBand:
    """Robust clearance band: one :class:`RobustLine` per altitude.

    Attributes
    ----------
    lines : list of RobustLine
        One entry per altitude.
    parameters : dict
        The structural uncertainty and settings of the band.
    """

    lines: list = field(default_factory=list)
    parameters: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"parameters": self.parameters, "lines": [ln.to_dict() for ln in self.lines]}

    def plot(self, ax=None, color="C3", label="robust band"):
        """Worst-case (search) to certified EAS band against altitude; returns ax.

        Parameters
        ----------
        ax : matplotlib Axes, optional
            Axes to draw on (default: a new figure).
        color, label : str
            Colour and legend prefix of the band.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        h = np.array([ln.altitude_m for ln in self.lines]) / 1e3
        up = np.array([np.nan if ln.worst_case_eas_mps is None else ln.worst_case_eas_mps for ln in self.lines])
        lo = np.array([np.nan if ln.certified_eas_mps is None else ln.certified_eas_mps for ln in self.lines])
        ok = np.isfinite(lo)
        cert = f"mu-certified on {int(ok.sum())} of {len(ok)} lines"
        ax.plot(up, h, "x-", color=color, lw=1, ms=7, label=f"{label}: worst case found (search); {cert}")
        if np.any(ok):
            ax.fill_betweenx(h[ok], lo[ok], up[ok], color=color, alpha=0.3, label=f"{label}: mu-certified lowest")
            ax.plot(lo[ok], h[ok], "v", color=color, ms=4)
        return ax


def _budget_hit(r, elapsed_s, max_time_s) -> bool:
    """Did the certificate of ``r`` stop because its time budget ran out?"""
    msgs = [r.message] + [str(m.get("message", "")) for m in r.mu]
    if any("time budget" in m for m in msgs):
        return True
    if max_time_s is None or elapsed_s < max_time_s:
        return False
    # out of time between pieces: the chain stopped short of the worst case found
    return not (r.certified and r.lower_bound >= r.upper_bound * (1 - 0.01))


def robust_line(modal, rfa, altitude_m, *, mach_range=(0.2, 0.9), structural=(), certify: bool = True,
                xtol: float = 0.75, mu_options: dict | None = None, order: int = 2,
                max_time_s: float | None = None) -> RobustLine:
    """Robust lowest match-point flutter EAS on one altitude line (see the module docstring).

    The worst case is searched on the corners and the centre of the structural box by the
    p-method on the directly built model (``FlutterEvaluator(exact="p-method")``: the LFT's exact
    crossing costs tens of seconds for a large repeated Mach block), then the lower bound is
    certified by a chain of one-sided skewed D-G certificates from ``mach_range[0]``. The time
    budget ``max_time_s`` covers the whole line and is checked between D-G solves: a certificate
    that runs out of it is reported "not certified" with the reason (the Mach it had reached
    is named in the message only), never as a bound.

    Parameters
    ----------
    modal : ModalModel
        The (free-free) modal model of the mass case.
    rfa : RFA
        Multi-Mach Roger fit (common lag roots) covering ``mach_range``.
    altitude_m : float
        ISA altitude of the line [m].
    mach_range : (float, float)
        Mach range of the line's LFT; the search starts at its lower end (the model must be
        stable there for every admissible set).
    structural : sequence of StructuralParameter
        At least one (see :func:`structural_parameters`).
    certify : bool
        Try the mu certificate of the lower bound.
    xtol : float
        Pattern-search step of :func:`lft_builders.robust.margin.robust_flutter_margin`
        (``> 0.5``: corners and centre only).
    mu_options : dict, optional
        Certificate options (:func:`lft_builders.robust.certificates.certify_stable_from`);
        default one chain (``segments=1``).
    order : int
        Polynomial order of the Mach fit of the LFT (:func:`lft_builders.robust.lfts.mach_lft`).
    max_time_s : float, optional
        Wall-time budget of the line [s] (search and certificate).

    Returns
    -------
    RobustLine
    """
    from lft_builders.robust.evaluator import FlutterEvaluator

    t0 = time.perf_counter()
    h = float(altitude_m)
    lo, hi = float(mach_range[0]), float(mach_range[1])
    try:
        flt = deflate_neutral_states(mach_lft(modal, rfa, mach=0.5 * (lo + hi), mach_range=(lo, hi),
                                              altitude_m=h, structural=list(structural), order=order))
        opts = {"segments": 1, **(mu_options or {})}
        ev = FlutterEvaluator(flt, start=lo, exact="p-method")
        r = robust_flutter_margin(flt, side="lowest", start=lo, certify=False, xtol=xtol, evaluator=ev)
        if certify:  # the same search again (cached in ev), then the certificate in what is left
            if max_time_s is not None:
                opts["max_time"] = max(float(max_time_s) - (time.perf_counter() - t0), 0.0)
            r = robust_flutter_margin(flt, side="lowest", start=lo, certify=True, xtol=xtol,
                                      mu_options=opts, evaluator=ev)
    except (ValueError, np.linalg.LinAlgError, RuntimeError) as exc:
        return RobustLine(h, None, None, False, {}, None, None, f"failed: {exc}", time.perf_counter() - t0)
    elapsed = time.perf_counter() - t0
    found = r.upper_bound if np.isfinite(r.upper_bound) and r.upper_bound < hi else None
    cert = r.lower_bound if (r.certified and np.isfinite(r.lower_bound) and r.lower_bound > lo) else None
    msg = r.message or ("certified" if cert is not None else "not certified")
    if certify and _budget_hit(r, elapsed, max_time_s):
        msg = f"not certified: the time budget of {max_time_s:g} s ran out before the certificate was complete"
        if cert is not None:
            msg += f" (no flutter proven for Mach {lo:g} to {cert:.4g} only)"
        cert = None
    if found is None:
        msg = f"no flutter below Mach {hi:g} for the worst case found; " + msg
    return RobustLine(
        h, None if found is None else float(airspeed.mach_to_eas(found, h)),
        None if cert is None else float(airspeed.mach_to_eas(cert, h)), cert is not None,
        dict(r.worst_case), None if cert is None else float(cert), None if found is None else float(found),
        msg, time.perf_counter() - t0)


def robust_band(modal, rfa, altitudes_m, *, mach_range=(0.2, 0.9), structural=(), certify: bool = True,
                xtol: float = 0.75, mu_options: dict | None = None, order: int = 2,
                max_time_s: float | None = None) -> RobustBand:
    """Robust lowest match-point flutter EAS per altitude: one :func:`robust_line` per altitude.

    The lines are independent tasks (a list comprehension over the altitudes).

    Parameters
    ----------
    modal : ModalModel
    rfa : RFA
        Multi-Mach Roger fit (common lag roots) covering ``mach_range``.
    altitudes_m : sequence of float
    mach_range, structural, certify, xtol, mu_options, order, max_time_s :
        As for :func:`robust_line` (``max_time_s`` per line).

    Returns
    -------
    RobustBand
    """
    if not structural:
        raise ValueError("robust_band needs at least one structural parameter")
    band = RobustBand(parameters={sp.name: sp.to_dict() for sp in structural})
    kw = dict(mach_range=mach_range, structural=structural, certify=certify, xtol=xtol, mu_options=mu_options,
              order=order, max_time_s=max_time_s)
    band.lines = [robust_line(modal, rfa, h, **kw) for h in altitudes_m]
    return band
