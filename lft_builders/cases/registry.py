"""The embedded example cases behind ``mulft cases`` / ``mulft flutter`` / ``mulft margin``.

Each case is a structural model, an unsteady aerodynamic table and a reference flight condition,
with the published or independent reference numbers it is checked against:

=================  ==========================================================================
``typical-section``  Hodges & Pierce 2-DOF section (b = 1 m, omega_theta = 50 rad/s, sea level,
                   R.T. Jones' C(k)); textbook U_f = 2.170 b omega_theta = 108.5 m/s,
                   omega_f = 0.644 omega_theta. Incompressible: the table is repeated at Mach
                   0.1-0.6 so that Mach (match-point) LFTs can be built on it.
``goland``         Goland wing, 4 modes, Theodorsen strip theory (exact
                   C(k)), sea level; reference flutter 137 m/s at 70.7 rad/s. Incompressible
                   table repeated at Mach 0.2-0.7 like the typical section.
``bah``            NASTRAN BAH wing (SOL 145 PK, Mach 0.2, rho = 1.225 kg/m^3) from the OP4 in
                   ``tests/data/bah_plane``; NASTRAN: mode 4 flutters near 394 m/s, 3.18 Hz.
``heavy-store``    Open surrogate of the F-16 heavy-store wing of "Flutter Analysis for the F-16A/B in Heavy Store Configuration"
                   (:mod:`lft_builders.cases.heavy_store.model`): 4 modes, DLM (panelaero) or strip theory
                   over Mach 0.4-0.9, sea level. Option ``fuel_lb_per_tank``.
``launcher``       Open launch-vehicle surrogate (:mod:`lft_builders.cases.launcher`, not a published
                   vehicle): 4 free-free elastic modes with frequency ratios 1, 3.58, 4.93, 5.17,
                   first-order piston theory at Mach 2.15, rho = 0.284 kg/m^3; for gust studies.
``flying-wing``    Open free-free flying-wing surrogate (:mod:`lft_builders.cases.flying_wing`, not
                   the DLR-F19): rigid heave and pitch plus elastic modes, body-freedom flutter;
                   mass cases M1-M5. Options ``mass_case``, ``boundary``, ``aero``, ``n_elastic``.
``transonic-wing`` Eastep & Olsen (1980) rectangular wing (:mod:`lft_builders.cases.transonic_wing`):
                   2 assumed modes, Table 1 transonic coefficients at Mach 0.85 / 0.875.
=================  ==========================================================================

Examples
--------
>>> [c["name"] for c in embedded_cases()]
['typical-section', 'goland', 'bah', 'heavy-store', 'launcher', 'flying-wing', 'transonic-wing']
>>> case = load_case("typical-section")
>>> case.modal.n_modes, case.table.mach.tolist()
(2, [0.1, 0.35, 0.6])
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lft_builders.cases.entry import CaseEntry

__all__ = ["CaseModel", "CaseEntry", "case_entry", "embedded_cases", "load_case", "case_names", "fuel_case_names", "bah_data_dir"]


@dataclass
class CaseModel:
    """One embedded case, ready for the flutter solvers and the LFT builders.

    Attributes
    ----------
    name, title : str
    modal : ModalModel
        Structural model in modal (or physical, for the typical section) coordinates.
    table : GAFTable
        Generalised aerodynamic forces ``Q(ik[, Mach])`` (``b_ref`` on the table).
    altitude_m : float or None
        ISA altitude of the reference condition (None: density given directly).
    rho_kgm3 : float
        Air density of the reference condition [kg/m^3].
    speeds_mps : ndarray
        Default true-airspeed sweep of the flutter solvers [m/s].
    machs : ndarray or None
        Default Mach sweep for match-point (Mach) analyses (None: the case has none).
    mach : float or None
        Reference Mach number of single-Mach analyses (aerodynamic Mach of the p-k / p sweeps).
    reference : dict
        Independent reference numbers (source, flutter speed, frequency, ...).
    rfa_options : dict
        Keyword arguments of :func:`lft_builders.aero.rfa.fit_roger` for this case.
    options : dict
        The options the case was built with (e.g. ``fuel_lb_per_tank``).
    model : object
        The underlying builder object (TypicalSection, BeamWing, HeavyStoreWing, ...).
    """

    name: str
    title: str
    modal: object
    table: object
    altitude_m: float | None
    rho_kgm3: float
    speeds_mps: np.ndarray
    machs: np.ndarray | None
    mach: float | None
    reference: dict
    rfa_options: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)
    model: object = field(default=None, repr=False)
    _rfa: object = field(default=None, repr=False)

    def rfa(self):
        """Roger fit of the whole table (all Mach numbers, common lag roots), computed once."""
        if self._rfa is None:
            from lft_builders.aero.rfa import fit_roger

            self._rfa = fit_roger(self.table, **self.rfa_options)
        return self._rfa

    @property
    def has_mach(self) -> bool:
        """Whether the table has a Mach axis (two or more Mach numbers) for Mach LFTs."""
        return self.machs is not None and self.table.mach.size >= 2

    @property
    def entry(self) -> "CaseEntry":
        """The registry entry of this case (its options and fuel capacity)."""
        return case_entry(self.name)

    @property
    def has_fuel(self) -> bool:
        """Whether the case has a fuel state (stores with tanks)."""
        return self.entry.has_fuel

    @property
    def fuel_lb(self) -> float | None:
        """Fuel per tank of this state [lb] (None: the case has no fuel state)."""
        return self.options.get("fuel_lb_per_tank") if self.has_fuel else None

    @property
    def state_label(self) -> str:
        """``"nominal"`` or ``"<fuel> lb/tank"``: the state's name in study tables."""
        return "nominal" if self.fuel_lb is None else f"{self.fuel_lb:g} lb/tank"

    def with_fuel(self, fuel_lb_per_tank, **options) -> "CaseModel":
        """The same case at another fuel state (a new model; the other build options kept).

        Parameters
        ----------
        fuel_lb_per_tank : float or None
            Fuel per tank [lb]; None gives the case's nominal state.
        **options
            Build options overriding this case's (e.g. ``aero``).

        Raises
        ------
        ValueError
            The case has no fuel state.
        """
        if not self.has_fuel:
            raise ValueError(f"case {self.name!r} has no fuel state")
        kept = {k: v for k, v in self.options.items() if k not in ("aero_requested", "aero_fallback")}  # records
        opts = {**kept, **options, "fuel_lb_per_tank": fuel_lb_per_tank}
        return load_case(self.name, **opts)

    def fuel_mass_sensitivity(self, segment: str | None = None) -> np.ndarray:
        """Modal mass change per lb of fuel per tank on a drain segment (this state's by default).

        Parameters
        ----------
        segment : str, optional
            Drain segment name (the model's fuel segments); default the current one.
        """
        if not self.has_fuel:
            raise ValueError(f"case {self.name!r} has no fuel state")
        return self.model.fuel_mass_sensitivity(segment)

    @property
    def fuel_segment(self) -> str | None:
        """Drain segment the current fuel state lies on (None: no fuel state)."""
        return self.model.fuel.segment if self.has_fuel else None

    def to_dict(self) -> dict:
        """JSON-safe summary of the case (no matrices)."""
        return {
            "name": self.name,
            "title": self.title,
            "n_modes": int(self.modal.n_modes),
            "modes": list(self.modal.names),
            "frequencies_hz": [float(f) for f in self.modal.natural_frequencies_hz()],
            "altitude_m": self.altitude_m,
            "rho_kgm3": float(self.rho_kgm3),
            "table_mach": [float(m) for m in np.atleast_1d(self.table.mach)],
            "table_k": [float(k) for k in self.table.k],
            "b_ref_m": float(self.table.b_ref),
            "aero_source": self.table.source,
            "reference": dict(self.reference),
            "options": dict(self.options),
        }


# ------------------------------------------------------------------------------ builders


def _repeat_mach(table, machs, note):
    """Repeat a Mach-independent table at several Mach numbers (for Mach LFTs on it)."""
    from lft_builders.aero.table import GAFTable

    Q = np.repeat(table.Q[:1], len(machs), axis=0)
    return GAFTable(
        table.k.copy(),
        Q,
        table.b_ref,
        np.asarray(machs, float),
        names=list(table.names),
        source=f"{table.source} ({note})",
    )


def _typical_section(**opts) -> CaseModel:
    from lft_builders.structure.typical_section import TypicalSection

    _no_options("typical-section", opts)
    ts = TypicalSection.hodges_pierce(b_m=1.0, omega_theta_rad=50.0, rho_kgm3=1.225)
    tab = ts.gaf_table(np.linspace(0.0, 2.0, 41), theodorsen="jones")
    tab = _repeat_mach(tab, [0.1, 0.35, 0.6], "incompressible, repeated over Mach")
    ref = {
        "source": "Hodges & Pierce, Introduction to Structural Dynamics and Aeroelasticity, "
        "Fig. 5.6 (R.T. Jones' C(k))",
        "flutter_speed_mps": 2.170 * 50.0,
        "flutter_omega_rad_s": 0.644 * 50.0,
        "flutter_frequency_hz": 0.644 * 50.0 / (2 * np.pi),
    }
    return CaseModel(
        "typical-section",
        "Hodges-Pierce typical section (b = 1 m, w_theta = 50 rad/s)",
        ts.modal_model(),
        tab,
        0.0,
        1.225,
        np.linspace(40.0, 160.0, 61),
        np.linspace(0.12, 0.55, 44),
        None,
        ref,
        {"n_lags": 2, "betas": [0.0455, 0.3]},
        {},
        ts,
    )


def _goland(**opts) -> CaseModel:
    from lft_builders.aero.theodorsen import strip_theory_gaf
    from lft_builders.structure import goland_wing

    _no_options("goland", opts)
    wing = goland_wing(n_elements=12)
    mm = wing.modal_model(n_modes=4)
    k = np.concatenate([np.linspace(0.0, 1.0, 26), [1.25, 1.5, 2.0, 3.0]])
    tab = strip_theory_gaf(mm, k, theodorsen="exact", n_strips=30)
    tab = _repeat_mach(tab, [0.2, 0.45, 0.7], "incompressible, repeated over Mach")
    ref = {
        "source": "Goland, \"The Flutter of a Uniform Cantilever Wing\" (1945), strip theory, sea level",
        "flutter_speed_mps": 137.0,
        "flutter_omega_rad_s": 70.7,
        "flutter_frequency_hz": 70.7 / (2 * np.pi),
    }
    return CaseModel(
        "goland",
        "Goland wing (4 modes, Theodorsen strip theory)",
        mm,
        tab,
        0.0,
        1.225,
        np.linspace(80.0, 200.0, 61),
        np.linspace(0.25, 0.65, 41),
        None,
        ref,
        {"n_lags": 4, "k_max": 1.5},
        {},
        wing,
    )


def bah_data_dir() -> Path:
    """Directory of the BAH wing NASTRAN files (``MULFT_BAH_DATA`` overrides)."""
    env = os.environ.get("MULFT_BAH_DATA")
    cands = [Path(env)] if env else []
    here = Path(__file__).resolve().parent
    cands += [here / "data" / "bah_plane", here.parent / "tests" / "data" / "bah_plane"]
    for c in cands:
        if (c / "bah_plane_qhh.op4").is_file():
            return c
    raise FileNotFoundError(
        "BAH wing data (bah_plane_qhh.op4) not found; set MULFT_BAH_DATA to its "
        "directory (it ships in tests/data/bah_plane of the source tree)"
    )


BAH_OMEGA_RAD = (0.0, 0.0, 15.419, 23.587, 54.680, 56.562, 91.148, 139.23, 259.05, 355.36)
"""BAH wing modal frequencies [rad/s] (F06 real eigenvalues; generalised mass = I)."""


def _bah(**opts) -> CaseModel:
    from lft_builders.aero.nastran import read_nastran_gaf
    from lft_builders.modal import ModalModel

    _no_options("bah", opts)
    d = bah_data_dir()
    tab = read_nastran_gaf(d / "bah_plane_qhh.op4", bdf_path=d / "bah_plane_qhh.bdf")
    mm = ModalModel(np.eye(10), np.diag(np.square(BAH_OMEGA_RAD)), names=[f"mode {i + 1}" for i in range(10)])
    ref = {
        "source": "NASTRAN SOL 145 PK (bah_plane_qhh.f06): mode 4",
        "flutter_speed_mps": 394.0,
        "flutter_frequency_hz": 3.18,
    }
    if tab.mach.size > 1:
        tab = tab.at_mach(0.2)
    return CaseModel(
        "bah",
        "BAH wing (NASTRAN OP4, Mach 0.2, rho 1.225)",
        mm,
        tab,
        None,
        1.225,
        np.linspace(300.0, 500.0, 41),
        None,
        0.2,
        ref,
        {"n_lags": 4},
        {},
        None,
    )


def _heavy_store(fuel_lb_per_tank=None, aero: str = "auto", **opts) -> CaseModel:
    from lft_builders.cases.heavy_store.fuel import NOMINAL_FUEL_LB
    from lft_builders.cases.heavy_store.model import heavy_store_wing
    from lft_builders.cases.heavy_store.aero import heavy_store_gaf, resolve_aero_source

    _no_options("heavy-store", opts)
    fuel = NOMINAL_FUEL_LB if fuel_lb_per_tank is None else fuel_lb_per_tank
    used, fallback = resolve_aero_source(aero)  # warns when "auto" falls back to strip theory
    m = heavy_store_wing(fuel)
    tab = heavy_store_gaf(m, aero=used)
    ref = {
        "source": "\"Flutter Analysis for the F-16A/B in Heavy Store Configuration\" (the surrogate is tuned "
                  "to its published numbers; it is not the F-16)",
        "frequencies_hz": [4.93, 5.35, 7.22, 7.52],
        "nominal_flutter_mach_published": 0.70,
        "fff_flutter_mach_published": 0.70,
        "fef_flutter_mach_published": 0.58,
    }
    return CaseModel(
        "heavy-store",
        f"heavy-store wing surrogate, {m.fuel.fuel_lb:g} lb/tank ({m.fuel.label})",
        m.modal,
        tab,
        0.0,
        1.225,
        np.linspace(120.0, 320.0, 51),
        np.linspace(0.4, 0.9, 51),
        None,
        ref,
        {"n_lags": 2},
        {"fuel_lb_per_tank": float(m.fuel.fuel_lb), "aero": used, "aero_requested": aero, "aero_fallback": fallback},
        m,
    )


def _launcher(**opts) -> CaseModel:
    from lft_builders.cases.launcher import PUBLISHED_RATIOS, REFERENCE_CONDITION, Launcher

    _no_options("launcher", opts)
    lv = Launcher()
    table, _ = lv.aero_tables(np.linspace(0.0, 4.0, 9))
    return CaseModel("launcher", "open launcher surrogate (not the published vehicle), piston theory",
                     lv.modal_model(), table, None, REFERENCE_CONDITION["rho_kgm3"],
                     np.linspace(300.0, 1500.0, 25), None, REFERENCE_CONDITION["mach"],
                     {"source": "frequency ratios of Mastroddi et al. (launch-vehicle gust study)",
                      "frequency_ratios": list(PUBLISHED_RATIOS), **REFERENCE_CONDITION},
                     {"betas": [], "drop_a2": True}, {}, lv)


def _flying_wing(mass_case: str = "M1", boundary: str = "free", aero: str = "strip", n_elastic: int = 4,
                 **opts) -> CaseModel:
    from lft_builders.cases.flying_wing import FlyingWing, flying_wing_gaf

    _no_options("flying-wing", opts)
    fw = FlyingWing(mass_case, boundary=boundary)
    mm = fw.modal_model(int(n_elastic))
    tab = flying_wing_gaf(mm, aero=aero)
    ref = {"source": "open flying-wing surrogate (not the DLR-F19): BFF of the short period with "
                     "bending 1 below the clamped wing's classical flutter"}
    return CaseModel("flying-wing", f"flying-wing surrogate {fw.mass_case} ({fw.label}), {boundary}",
                     mm, tab, 0.0, 1.225, np.linspace(40.0, 320.0, 57), np.linspace(0.2, 0.9, 36), None, ref,
                     {"n_lags": 2}, {"mass_case": mass_case, "boundary": boundary, "aero": aero,
                                     "n_elastic": int(n_elastic), "label": fw.label}, fw)


def _transonic_wing(frequencies: str = "paper", interpretation: str = "pinned", **opts) -> CaseModel:
    from lft_builders.cases.transonic_wing import RectangularWing, table1_gaf

    _no_options("transonic-wing", opts)
    w = RectangularWing.eastep_olsen(frequencies)
    ref = {"source": "Eastep & Olsen, AIAA J. 18(10), 1980 (Table 1, k-method); Fig. 9 values not in the text",
           "mass_ratio": 166.28}
    return CaseModel("transonic-wing", "Eastep-Olsen rectangular wing, tabulated transonic coefficients",
                     w.modal_model(), table1_gaf(w, interpretation), None, w.rho_kgm3(),
                     np.linspace(40.0, 200.0, 41), None, 0.85, ref, {"n_lags": 2},
                     {"frequencies": frequencies, "interpretation": interpretation}, w)


def _no_options(name, opts):
    if opts:
        raise KeyError(f"case {name!r} takes no option(s) {sorted(opts)}")


def _heavy_store_fuel():
    from lft_builders.cases.heavy_store import fuel

    return fuel


class _LazyFuel:
    """Loads a case's fuel module on first use (the registry builds no model at import)."""

    def __init__(self, loader):
        self._loader = loader

    def __getattr__(self, name):
        return getattr(self._loader(), name)


_ENTRIES = (
    CaseEntry("typical-section", _typical_section,
              "Hodges-Pierce typical section, Jones C(k), sea level (textbook U_f = 108.5 m/s)",
              aliases=("typical_section", "ts"), mach_range=(0.1, 0.6)),
    CaseEntry("goland", _goland, "Goland wing, 4 modes, strip theory, sea level (137 m/s, 70.7 rad/s)",
              aliases=("goland_wing",), mach_range=(0.2, 0.7)),
    CaseEntry("bah", _bah, "BAH wing, NASTRAN OP4 at Mach 0.2 (NASTRAN PK: 394 m/s, 3.18 Hz)", mach_range=(0.2, 0.2)),
    CaseEntry("heavy-store", _heavy_store,
              "open surrogate of the F-16A/B heavy-store wing (published Fig. 9, Table 3), DLM Mach 0.4-0.9",
              ("fuel_lb_per_tank", "aero"), ("heavy_store",), _LazyFuel(_heavy_store_fuel),
              ("auto", "dlm", "strip"), mach_range=(0.4, 0.9)),
    CaseEntry("launcher", _launcher, "open launcher surrogate, piston theory, Mach 2.15 (gust studies)",
              mach_range=(2.15, 2.15)),
    CaseEntry("flying-wing", _flying_wing,
              "open free-free flying-wing surrogate (not the DLR-F19) with body-freedom flutter, mass cases M1-M5",
              ("mass_case", "boundary", "aero", "n_elastic"), ("flying_wing",), aero_choices=("strip", "dlm"),
              mach_range=(0.0, 0.9)),
    CaseEntry("transonic-wing", _transonic_wing,
              "Eastep-Olsen heavy rectangular wing, Table 1 transonic coefficients at Mach 0.85/0.875 (k <= 0.2)",
              ("frequencies", "interpretation"), mach_range=(0.85, 0.875)),
)
_CASES = {e.name: e for e in _ENTRIES}
_ALIASES = {a: e.name for e in _ENTRIES for a in e.aliases}


def case_entry(name: str) -> CaseEntry:
    """The registry entry of a case by name or alias (no model is built).

    Parameters
    ----------
    name : str
        Case name or alias (case-insensitive).

    Raises
    ------
    KeyError
        Unknown case.
    """
    if not isinstance(name, str):
        raise TypeError(f"case name must be a string, got {type(name).__name__}")
    key = _ALIASES.get(name.strip().lower(), name.strip().lower())
    if key not in _CASES:
        raise KeyError(f"unknown case {name!r}; embedded cases are {case_names()}")
    return _CASES[key]


def case_names() -> list[str]:
    """Names of the embedded cases."""
    return list(_CASES)


def fuel_case_names() -> list[str]:
    """Names of the embedded cases that have a fuel state (stores with tanks)."""
    return [e.name for e in _ENTRIES if e.has_fuel]


def embedded_cases() -> list[dict]:
    """The embedded cases: name, one-line description and options (no model is built)."""
    return [{"name": e.name, "description": e.description, "options": list(e.options)} for e in _ENTRIES]


def load_case(name: str, **options) -> CaseModel:
    """Build an embedded case by name (see the module docstring).

    Parameters
    ----------
    name : str
        Case name or alias (case-insensitive), e.g. ``"heavy-store"``.
    **options
        Build options of the case (:attr:`CaseEntry.options`), e.g. ``fuel_lb_per_tank``.

    Raises
    ------
    KeyError
        Unknown case or option.
    FileNotFoundError
        The BAH data files are missing.
    """
    return case_entry(name).build(**options)
