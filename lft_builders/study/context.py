"""Per-study model cache and the structural parameters of a study's robust rows.

:class:`StudyContext` builds each case state (fuel per tank, or the case's only state) once and
hands out the Mach LFTs, Mach ranges and sweeps the study parts need; the flight condition (the
altitude) is given per call, so one context serves an envelope of altitudes. Case knowledge (which
cases have fuel, their nominal fuel, the drain segments) comes from the case object
(:class:`lft_builders.cases.registry.CaseModel`), never from the case's name.
"""

from __future__ import annotations

import numpy as np

from lft_builders.atmosphere import FlightCondition

__all__ = ["StudyContext", "structural_parameters", "perturbed_modal", "progress_iter", "robust_modes"]


def progress_iter(it, total, desc, enabled):
    """``it`` wrapped in a tqdm progress bar when ``enabled`` and tqdm is installed.

    Parameters
    ----------
    it : iterable
        The items.
    total : int
        Number of items (for the bar).
    desc : str
        Bar label.
    enabled : bool
        False: return ``it`` unchanged.
    """
    if not enabled:
        return it
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is optional
        return it
    return tqdm(it, total=total, desc=desc, leave=False)


class StudyContext:
    """Models, tables and RFAs of a study, built once per state (fuel per tank or ``None``).

    Parameters
    ----------
    spec : StudySpec
        The validated study (case, model options, robust and sweep settings).
    """

    def __init__(self, spec):
        from lft_builders.cases.registry import case_entry

        self.spec = spec
        user = getattr(spec, "user_model", None)  # a user model ([model] source = ...) is its own entry
        self.entry = case_entry(spec.case) if user is None else user.case_entry()
        self._cases = {}
        self.aero = None  # {"requested", "used", "source", "fallback"} once a case with an aero choice is built
        self._memo = {}

    def memo(self, key, build):
        """``build()`` once per ``key``: derived models that are pure functions of the key and the spec.

        Parameters
        ----------
        key : hashable
            What the model depends on besides the study (e.g. a segment and an altitude).
        build : callable
            ``build() -> object``, called on the first request only.
        """
        if key not in self._memo:
            self._memo[key] = build()
        return self._memo[key]

    def condition(self, altitude_m=None) -> FlightCondition:
        """Condition (zero airspeed) at ``altitude_m`` [m] (default: the study's altitude).

        ISA at the altitude; when no altitude is asked, a case whose entry fixes its own condition
        (a user model, :attr:`CaseEntry.fixed_density`) gives its own: its density, or ISA at its altitude.

        Parameters
        ----------
        altitude_m : float, optional
            Geometric altitude [m].
        """
        if altitude_m is None and self.entry.fixed_density:
            case = self.case(self.nominal_fuel())
            if case.altitude_m is None:
                return FlightCondition.from_density(case.rho_kgm3, 0.0)
            return FlightCondition.from_speed(case.altitude_m, 0.0)
        return FlightCondition.from_speed(self.altitude(altitude_m), 0.0)

    def altitude(self, altitude_m=None) -> float:
        """``altitude_m``, or the study's altitude when None.

        Parameters
        ----------
        altitude_m : float, optional
            Geometric altitude [m].
        """
        return self.spec.altitude_m if altitude_m is None else float(altitude_m)

    def add_case(self, case) -> None:
        """Use an already built case state (keyed by its fuel per tank) instead of building it.

        Parameters
        ----------
        case : CaseModel
            A state of the study's case.
        """
        self._cases[case.fuel_lb] = case

    def case(self, fuel_lb=None):
        """The case state with ``fuel_lb`` per tank (None: the case's only or nominal state).

        Parameters
        ----------
        fuel_lb : float, optional
            Fuel per tank [lb] (cases with a fuel state only).
        """
        key = None if fuel_lb is None else float(fuel_lb)
        if key not in self._cases:
            aero = self.aero["used"] if self.aero else self.spec.aero  # resolved (and warned about) once
            opts = {"fuel_lb_per_tank": key, "aero": aero} if self.entry.has_fuel else {}
            c = self.entry.build(**opts)
            if self.aero is None and "aero" in c.options:
                self.aero = {"requested": c.options.get("aero_requested", c.options["aero"]),
                             "used": c.options["aero"], "source": c.table.source,
                             "fallback": c.options.get("aero_fallback")}
            if self.spec.n_lags is not None:
                c.rfa_options = {k: v for k, v in c.rfa_options.items() if k != "betas"}
                c.rfa_options["n_lags"] = self.spec.n_lags
            self._cases[key] = c
        return self._cases[key]

    def nominal_fuel(self):
        """Fuel per tank of the nominal state [lb] (None: the case has no fuel state)."""
        if not self.entry.has_fuel:
            return None
        if self.spec.nominal_fuel_lb is not None:
            return self.spec.nominal_fuel_lb
        return self.entry.nominal_fuel_lb

    def mach_range(self, case):
        """Mach range of the study (default: the case table's).

        Parameters
        ----------
        case : CaseModel
            The case state.
        """
        if self.spec.mach_range is not None:
            return self.spec.mach_range
        m = case.table.mach
        return float(m[0]), float(m[-1])

    def mach_nominal(self, case):
        """Nominal Mach of the Mach LFT (default: the middle of :meth:`mach_range`).

        Parameters
        ----------
        case : CaseModel
            The case state.
        """
        if self.spec.mach_nominal is not None:
            return self.spec.mach_nominal
        lo, hi = self.mach_range(case)
        return 0.5 * (lo + hi)

    def mach_lft(self, case, structural=(), *, altitude_m=None):
        """Mach (match-point) flutter LFT of a case state at one altitude.

        Parameters
        ----------
        case : CaseModel
            The case state (its table needs a Mach axis).
        structural : sequence of StructuralParameter
            Structural parameters closed into the LFT.
        altitude_m : float, optional
            Geometric altitude [m] (default: the study's).
        """
        from lft_builders.robust.lfts import mach_lft

        if not case.has_mach:
            raise ValueError(f"case {case.name!r} has no Mach axis: a match-point (Mach) study needs one")
        return mach_lft(
            case.modal,
            case.rfa(),
            mach=self.mach_nominal(case),
            mach_range=self.mach_range(case),
            altitude_m=self.altitude(altitude_m),
            order=self.spec.mach_order,
            structural=structural,
        )

    def machs(self, case, n=41):
        """``n`` Mach numbers evenly over :meth:`mach_range`.

        Parameters
        ----------
        case : CaseModel
            The case state.
        n : int
            Number of Mach numbers.
        """
        lo, hi = self.mach_range(case)
        return np.linspace(lo, hi, n)


def structural_parameters(robust, case, fuel_lb):
    """Structural parameters of one robust row (fuel/mass, damping, stiffness) and notes.

    Parameters
    ----------
    robust : RobustSpec
        The study's uncertainty description.
    case : CaseModel
        The case state of the row.
    fuel_lb : float or None
        The row's fuel per tank [lb] (None: no fuel state).

    Returns
    -------
    (list of StructuralParameter, list of str)
    """
    from lft_builders.robust.parameters import damping_parameter, mass_parameter, stiffness_parameter

    r = robust
    modes = robust_modes(case, getattr(r, "modes", None))  # names of the [robust] modes (None: all)
    out, notes = [], []
    if fuel_lb is not None and r.fuel_uncertainty_lb > 0:
        lo, hi = fuel_lb - r.fuel_uncertainty_lb, fuel_lb + r.fuel_uncertainty_lb
        seg = case.fuel_segment
        s_lo, s_hi = case.entry.fuel.segment_bounds(seg)
        if lo < s_lo - 1e-9 or hi > s_hi + 1e-9:
            notes.append(
                f"fuel range [{lo:g}, {hi:g}] lb crosses a drain-segment boundary of the "
                f"{seg} segment [{s_lo:g}, {s_hi:g}]: the LFT uses that segment's slope"
            )
        out.append(mass_parameter("fuel", case.fuel_mass_sensitivity(), lo, hi, fuel_lb, unit="lb"))
    if r.mass_percent > 0:
        S = np.diag([1.0 if modes is None or nm in modes else 0.0 for nm in case.modal.names])
        out.append(
            mass_parameter("mass", S @ case.modal.M @ S / 100.0, -r.mass_percent, r.mass_percent, 0.0, unit="%")
        )
    if r.damping is not None:
        out.append(
            damping_parameter(
                case.modal,
                lower=r.damping[0],
                upper=r.damping[1],
                nominal=max(r.damping[0], min(0.0, r.damping[1])),
                modes=modes,
            )
        )
    if r.stiffness_percent > 0:
        out.append(stiffness_parameter(case.modal, percent=r.stiffness_percent, modes=modes))
    return out, notes


def robust_modes(case, numbers):
    """Names of the model modes with the 1-based numbers ``numbers`` (the user's numbering).

    A user model that kept only some modes (``case.options["modes"]``) is numbered as in its files.

    Parameters
    ----------
    case : CaseModel
        The case state.
    numbers : list of int or None
        1-based mode numbers (None: all modes, returned as None).

    Raises
    ------
    KeyError
        A number that is not a mode of the model (dropped or absent).
    """
    if numbers is None:
        return None
    kept = case.options.get("modes") or list(range(1, case.modal.n_modes + 1))
    out = []
    for n in numbers:
        if n not in kept:
            raise KeyError(f"[robust] modes: mode {n} is not in the model (modes kept: {kept})")
        out.append(case.modal.names[kept.index(n)])
    return out


def perturbed_modal(case, structural, values):
    """The case's modal model with structural parameters set to ``values`` (others nominal).

    Parameters
    ----------
    case : CaseModel
        The case state.
    structural : sequence of StructuralParameter
        The parameters.
    values : dict
        Name -> physical value.
    """
    from lft_builders.modal import ModalModel

    M, C, K = case.modal.M, case.modal.C, case.modal.K
    for sp in structural:
        M, C, K = sp.apply(M, C, K, values.get(sp.name, sp.nominal))
    return ModalModel(0.5 * (M + M.T), 0.5 * (K + K.T), 0.5 * (C + C.T), names=list(case.modal.names))
