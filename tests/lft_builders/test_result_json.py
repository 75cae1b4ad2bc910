"""to_dict() of front-end results through mulft.serialize: the JSON is the one written before the
private helpers were replaced (NaN and infinities -> null, ints and bools kept, complex split)."""

import json

import numpy as np
import pytest

from lft_builders.aero.rfa import fit_roger
from lft_builders.cases.heavy_store.sweep import FuelFlutterSweep
from lft_builders.flutter import p_method
from lft_builders.structure.typical_section import TypicalSection


def _legacy(a):
    """The former convention, written out independently: nested lists, non-finite floats -> None."""
    a = np.asarray(a)
    if np.iscomplexobj(a):
        return {"real": _legacy(a.real), "imag": _legacy(a.imag)}
    if a.ndim > 1:
        return [_legacy(r) for r in a]
    return [None if isinstance(x, float) and not np.isfinite(x) else x for x in a.tolist()]


@pytest.fixture(scope="module")
def p_result():
    ts = TypicalSection.hodges_pierce()
    rfa = fit_roger(ts.gaf_table(np.linspace(0.0, 2.0, 101), theodorsen="hp"), n_lags=2)
    res = p_method(ts.modal_model(), rfa, np.linspace(0.5, 3.0, 11), rho_kgm3=ts.rho_kgm3)
    res.damping_g[0, 0] = np.nan
    res.frequency_hz[1, 0] = np.inf
    res.zeta[1, 1] = -np.inf
    return res


def test_flutter_result_to_dict_matches_former_json(p_result):
    d = p_result.to_dict()
    for key in ("sweep", "speed_mps", "q_pa", "rho_kgm3", "mach", "eigenvalue", "frequency_hz",
                "damping_g", "zeta", "k"):
        assert d[key] == _legacy(getattr(p_result, key)), key
    assert d["damping_g"][0][0] is None and d["frequency_hz"][1][0] is None and d["zeta"][1][1] is None
    assert set(d["eigenvalue"]) == {"real", "imag"}
    json.dumps(d, allow_nan=False)
    fp = p_result.flutter.to_dict()
    ref = {k: (None if isinstance(v, float) and not np.isfinite(v) else v)
           for k, v in p_result.flutter.__dict__.items()}
    assert fp == ref


def test_fuel_sweep_to_dict_study_keys():
    """The study report's Fig.-9 keys, in order; NaN -> null; p-k details only when computed."""
    fs = FuelFlutterSweep(np.array([2600.0, 0.0]), ["FFF", "EEE"], (0.4, 0.9), 0.0,
                          pk_mach=np.array([0.7, np.nan]), p_method_mach=np.array([0.71, np.nan]),
                          lft_mach=np.array([0.69, np.inf]), basis_lb=np.array([2600.0, 650.0]), time_s=1.5)
    d = fs.to_dict()
    assert list(d) == ["fuel_lb_per_tank", "labels", "mass_perturbation_from_fff_lb", "basis_lb_per_tank",
                       "lft_mach", "p_method_mach", "pk_mach", "mach_range", "altitude_m", "time_s"]
    assert d["lft_mach"] == [0.69, None] and d["pk_mach"] == [0.7, None]
    assert d["mass_perturbation_from_fff_lb"] == [0.0, 2600.0]
    pk = FuelFlutterSweep(np.array([1300.0]), ["FEF"], (0.4, 0.9), 0.0, pk_mach=np.array([0.58]),
                          frequency_hz=np.array([5.2]), mode_kind=["wing torsion"],
                          unstable_at_start=np.array([False]), aero_source="dlm").to_dict()
    assert "lft_mach" not in pk and "basis_lb_per_tank" not in pk
    assert pk["mode_kind"] == ["wing torsion"] and pk["unstable_at_start"] == [False] and pk["aero_source"] == "dlm"
    json.dumps(pk, allow_nan=False)
