"""lft_builders: the aeroelastic front end of mulft.

The user's path, from aeroelastic data to a robust flutter margin:

* atmosphere and flight conditions: :class:`FlightCondition`, :func:`isa`;
* structure: :class:`ModalModel`, :class:`TypicalSection`, :class:`BeamWing`, :func:`goland_wing`;
* aerodynamics: :class:`GAFTable`, :func:`fit_roger` (Roger 1977 rational approximation);
* classical flutter: :func:`pk_method`, :func:`p_method`, :func:`k_method`, :func:`match_point`;
* flutter LFTs and margins: :func:`mach_lft`, :func:`dynamic_pressure_lft`, :func:`speed_lft`,
  :func:`stiffness_parameter` / :func:`mass_parameter` / :func:`damping_parameter`,
  :func:`nominal_margin`, :func:`robust_flutter_margin`;
* embedded cases: :func:`load_case`.

The robust part (LFTs and margins) is imported on first use.
"""

from lft_builders.aero.rfa import RFA, fit_roger
from lft_builders.aero.table import GAFTable
from lft_builders.atmosphere import FlightCondition, isa
from lft_builders.cases.registry import load_case
from lft_builders.flutter.aeroelastic import aeroelastic_state_space
from lft_builders.flutter.pk import k_method, pk_method
from lft_builders.flutter.result import FlutterPoint, FlutterResult
from lft_builders.flutter.solvers import match_point, p_method
from lft_builders.modal import ModalModel
from lft_builders.structure.beam import BeamWing, goland_wing
from lft_builders.structure.typical_section import TypicalSection

_ROBUST = {
    "mach_lft": "lft_builders.robust.lfts",
    "dynamic_pressure_lft": "lft_builders.robust.lfts",
    "speed_lft": "lft_builders.robust.lfts",
    "stiffness_parameter": "lft_builders.robust.parameters",
    "mass_parameter": "lft_builders.robust.parameters",
    "damping_parameter": "lft_builders.robust.parameters",
    "nominal_margin": "lft_builders.robust.nominal",
    "robust_flutter_margin": "lft_builders.robust.margin",
    "robust_flutter_range": "lft_builders.robust.margin",
}

__all__ = [
    "FlightCondition",
    "isa",
    "ModalModel",
    "TypicalSection",
    "BeamWing",
    "goland_wing",
    "GAFTable",
    "RFA",
    "fit_roger",
    "aeroelastic_state_space",
    "pk_method",
    "p_method",
    "k_method",
    "match_point",
    "FlutterResult",
    "FlutterPoint",
    *_ROBUST,
    "load_case",
]


def __getattr__(name):
    if name in _ROBUST:
        import importlib

        return getattr(importlib.import_module(_ROBUST[name]), name)
    raise AttributeError(f"module 'lft_builders' has no attribute {name!r}")
