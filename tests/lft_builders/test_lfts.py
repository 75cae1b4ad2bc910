"""Flutter LFT builders vs the directly built state space (seed 000 Eq. 7)."""

import numpy as np
import pytest

from lft_builders.robust import lfts
from lft_builders.robust.mach_fit import fit_mach_polynomials
from lft_builders.robust.parameters import damping_parameter, mass_parameter, stiffness_parameter, store_mass_parameter
from lft_builders.aero.table import GAFTable
from lft_builders.aero.rfa import fit_roger


def _rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.mark.parametrize("frozen", [False, True])
def test_dynamic_pressure_lft_matches_direct(ts_case, frozen):
    ts, mm, rfa = ts_case
    r6 = rfa.at_mach(0.6)
    flt = lfts.dynamic_pressure_lft(mm, r6, speed_mps=204.0, q_pa=2e4, q_range_pa=(0, 6e4),
                                    frozen_apparent_mass=frozen)
    assert flt.repetition_after == {"q": 2}  # n modes, exact and frozen alike
    rng = np.random.default_rng(1)
    for q in rng.uniform(0, 9e4, 5):
        assert _rel(flt.state_matrix({"q": q}), flt.direct_state_matrix({"q": q})) < 1e-9


def test_direct_matches_aeroelastic_module(ts_case):
    from lft_builders.flutter.aeroelastic import aeroelastic_state_space

    ts, mm, rfa = ts_case
    flt = lfts.mach_lft(mm, rfa, mach=0.5, mach_range=(0.3, 0.8), density_kgm3=1.225,
                        sound_speed_mps=340.0, order=5)  # order 5 = exact interpolation of 6 Machs
    for ma in (0.3, 0.5, 0.7):
        ref = aeroelastic_state_space(mm, rfa.at_mach(ma), rho_kgm3=1.225, speed_mps=340.0 * ma).A
        assert _rel(flt.direct_state_matrix({"mach": ma}), ref) < 1e-9
        assert _rel(flt.state_matrix({"mach": ma}), ref) < 1e-8


def test_frozen_differs_from_exact(ts_case):
    ts, mm, rfa = ts_case
    r6 = rfa.at_mach(0.6)
    kw = dict(speed_mps=204.0, q_pa=2e4, q_range_pa=(0, 6e4))
    a = lfts.dynamic_pressure_lft(mm, r6, **kw).state_matrix({"q": 4e4})
    b = lfts.dynamic_pressure_lft(mm, r6, frozen_apparent_mass=True, **kw).state_matrix({"q": 4e4})
    assert _rel(a, b) > 1e-6


def test_mach_lft_with_structural_parameters(ts_case):
    ts, mm, rfa = ts_case
    sp = [stiffness_parameter(mm, "k_h", 10, modes=[0]),
          stiffness_parameter(mm, "k_a", 10, modes=["pitch alpha"]),
          mass_parameter("m", np.diag([1.0, 0.0]), -5, 5),
          store_mass_parameter("store", [1.0, 0.2], 0.0, 3.0, nominal=1.0),
          damping_parameter(mm, "g", 0, 0.03)]
    flt = lfts.mach_lft(mm, rfa, mach=0.6, mach_range=(0.3, 0.8), altitude_m=0.0, structural=sp)
    assert flt.repetition_before["mach"] > flt.repetition_after["mach"]
    assert flt.repetition_after["k_h"] == 1 and flt.repetition_after["g"] == 2
    assert flt.fit.order == 2 and 0 < flt.fit.fit_error < 0.1
    rng = np.random.default_rng(2)
    for _ in range(5):
        vals = {n: rng.uniform(p.lower, p.upper) for n, p in flt.parameters.items()}
        assert _rel(flt.state_matrix(vals), flt.direct_state_matrix(vals)) < 1e-9
    # the mulft system evaluates to the same matrix
    vals = {n: rng.uniform(p.lower, p.upper) for n, p in flt.parameters.items()}
    A = flt.system.evaluate(flt.normalised(vals))[0]
    assert _rel(A, flt.direct_state_matrix(vals)) < 1e-9


def test_speed_lft_matches_direct(ts_case):
    ts, mm, rfa = ts_case
    flt = lfts.speed_lft(mm, rfa.at_mach(0.5), density_kgm3=1.225, speed_mps=150.0,
                         speed_range_mps=(100.0, 250.0), structural=[stiffness_parameter(mm)])
    for v in (90.0, 170.0, 260.0):
        vals = {"speed": v, "stiffness": -7.0}
        assert _rel(flt.state_matrix(vals), flt.direct_state_matrix(vals)) < 1e-9


def test_mach_fit_exact_and_errors():
    mach = np.array([0.3, 0.45, 0.6, 0.75])
    coef = np.stack([np.full((4, 2, 2), 1.0 + 2 * m - m**2) for m in mach])
    fit = fit_mach_polynomials((coef, [0.2], 1.0, mach), order=2)
    assert fit.fit_error < 1e-12
    assert abs(fit.coefficients_at(0.5)[0, 0, 0] - (1 + 1 - 0.25)) < 1e-12
    assert fit_mach_polynomials((coef, [0.2], 1.0, mach), order=1).fit_error > 1e-3
    with pytest.raises(ValueError, match="order 4"):
        fit_mach_polynomials((coef, [0.2], 1.0, mach), order=4)


def test_bad_inputs(ts_case):
    ts, mm, rfa = ts_case
    with pytest.raises(TypeError, match="RFA"):
        lfts.dynamic_pressure_lft(mm, object(), speed_mps=1.0, q_pa=1.0, q_range_pa=(0, 2))
    with pytest.raises(ValueError, match="Mach"):
        lfts.dynamic_pressure_lft(mm, rfa, speed_mps=1.0, q_pa=1.0, q_range_pa=(0, 2))
    flt = lfts.dynamic_pressure_lft(mm, rfa.at_mach(0.5), speed_mps=100.0, q_pa=1.0, q_range_pa=(0, 2))
    with pytest.raises(KeyError, match="unknown"):
        flt.state_matrix({"mach": 0.3})
    with pytest.raises(KeyError):
        stiffness_parameter(mm, modes=["nope"])
    with pytest.raises(ValueError, match="symmetric"):
        mass_parameter("m", [[0, 1.0], [0, 0]], 0, 1)


@pytest.mark.slow
def test_goland_mach_lft_4_modes_4_lags():
    from lft_builders.aero.theodorsen import strip_theory_gaf
    from lft_builders.structure import goland_wing

    mm = goland_wing().modal_model(n_modes=4)
    k = np.linspace(0, 1.5, 31)
    machs = np.linspace(0.3, 0.8, 6)
    Q = np.stack([strip_theory_gaf(mm, k, mach=m, n_strips=30).Q[0] for m in machs])
    tab = GAFTable(k, Q, strip_theory_gaf(mm, k[:2], n_strips=30).b_ref, machs)
    rfa = fit_roger(tab, betas=[0.05, 0.2, 0.5, 1.0])
    flt = lfts.mach_lft(mm, rfa, mach=0.4, mach_range=(0.3, 0.8), altitude_m=0.0,
                        structural=[stiffness_parameter(mm), mass_parameter(
                            "m", np.eye(4) * 0.01, -1.0, 1.0)])
    rng = np.random.default_rng(3)
    for _ in range(3):
        vals = {n: rng.uniform(p.lower, p.upper) for n, p in flt.parameters.items()}
        assert _rel(flt.state_matrix(vals), flt.direct_state_matrix(vals)) < 1e-9


@pytest.fixture(scope="module")
def heavy_store_dlm():
    pytest.importorskip("panelaero")
    from lft_builders.cases.heavy_store.model import heavy_store_wing
    from lft_builders.cases.heavy_store.aero import heavy_store_gaf

    out = {}
    for fuel in (2600.0, 1500.0):
        m = heavy_store_wing(fuel)
        out[fuel] = (m, heavy_store_gaf(m, aero="dlm"))
    return out


@pytest.mark.parametrize("fuel", [2600.0, 1500.0])
def test_heavy_store_mach_lft_flutter_equals_pk(heavy_store_dlm, fuel):
    """Mach LFT (3 lags, cubic Mach fit) on the DLM table vs p-k on the same table, sea level.

    Regression: bunched automatic lags + a p11 crossing search that missed the in-range crossing
    gave flutter Mach 1.5-3.3 (outside the fit range) for 1500-2000 lb; p-k gives 0.575 at 1500 lb.
    """
    from lft_builders.flutter import pk_method
    from lft_builders.robust.nominal import nominal_margin

    m, tab = heavy_store_dlm[fuel]
    pk = pk_method(m.modal, tab, machs=np.linspace(0.4, 0.9, 26), altitude_m=0.0).flutter
    rfa = fit_roger(tab, n_lags=3)
    assert np.all(np.diff(rfa.betas) > 0.4 * rfa.betas[:-1])  # ordered, not bunched
    flt = lfts.mach_lft(m.modal, rfa, mach=0.65, mach_range=(0.4, 0.9), altitude_m=0.0, order=3)
    assert flt.fit.gaf_error < 0.03
    nm = nominal_margin(flt, start=0.4)
    assert nm.point is not None and nm.point.verified and nm.within_range
    assert abs(nm.point.value / pk.mach - 1) < 0.01
    assert abs(nm.point.frequency_hz / pk.frequency_hz - 1) < 0.02
