"""A small real study result (typical section, nominal part) shared by the robustness tests."""

import dataclasses
import functools

import numpy as np

from lft_builders.atmosphere import KNOT_MPS
from lft_builders.cases.registry import load_case
from lft_builders.flutter import pk_method
from lft_builders.study.runner import NominalComparison, StudyResult
from lft_builders.study.spec import parse_study


@functools.lru_cache(maxsize=2)
def tiny_study_result(plot: bool = True):
    """Hodges-Pierce typical section at sea level: the p-k flutter point at Mach 0.3 and a 6-Mach
    p-k sweep (the V-g plot): what ``run_study`` gives for the nominal part, on a coarser grid.
    ``plot=False``: the same without the sweep (a report without PNG, quicker to write)."""
    if not plot:
        full = tiny_study_result(True)
        return dataclasses.replace(full, nominal=dataclasses.replace(full.nominal, pk_sweep=None))
    spec = parse_study({"study": {"case": "typical-section", "title": "tiny"},
                        "nominal": {"selected_machs": [0.3]}})
    case = load_case("typical-section")
    fp = pk_method(case.modal, case.table.at_mach(0.3), case.speeds_mps, rho_kgm3=1.225, mach=0.3).flutter
    sweep = pk_method(case.modal, case.table, machs=np.linspace(0.12, 0.55, 6), altitude_m=0.0)
    row = {"selected_mach": 0.3, "pk_tas_mps": fp.speed_mps, "pk_keas": fp.eas_mps / KNOT_MPS,
           "pk_frequency_hz": fp.frequency_hz, "pk_mode": fp.mode_name, "p_tas_mps": None, "p_keas": None,
           "difference_percent": None}
    nominal = NominalComparison("nominal", [row], [{"method": "p-k", "q_pa": fp.q_pa}], [], sweep)
    return StudyResult(spec, nominal=nominal, timings_s={"nominal": 0.0})
