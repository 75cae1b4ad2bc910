"""State-space aeroelastic model: closed forms and the determinant of the frequency-domain equation."""

import numpy as np
import pytest

from lft_builders.aero.table import GAFTable
from lft_builders.flutter.aeroelastic import aeroelastic_state_space, equivalent_viscous_damping
from lft_builders.modal import ModalModel
from lft_builders.aero.rfa import fit_roger
from lft_builders.structure.typical_section import TypicalSection

K = np.linspace(0.0, 2.0, 31)


def test_no_aero_gives_structure_and_lag_poles():
    mm = ModalModel(np.eye(2), np.diag([4.0, 25.0]))
    rfa = fit_roger(GAFTable(K, np.zeros((K.size, 2, 2)), b_ref=2.0), betas=[0.1, 0.5])
    ss = aeroelastic_state_space(mm, rfa, rho_kgm3=1.0, speed_mps=40.0)
    ev = ss.eigenvalues()
    assert ss.n_states == 8
    np.testing.assert_allclose(np.sort(ev.imag[ev.imag > 0]), [2.0, 5.0], atol=1e-12)
    np.testing.assert_allclose(np.sort(ev.real[np.abs(ev.imag) < 1e-12]), [-10, -10, -2, -2], atol=1e-12)
    np.testing.assert_allclose(ss.lag_poles, [-2.0, -10.0])


def test_structural_damping_equivalent():
    mm = ModalModel(np.diag([2.0]), np.diag([2.0 * 9.0]), damping_g=0.04)
    np.testing.assert_allclose(equivalent_viscous_damping(mm), [[0.04 * 3.0 * 2.0]])
    rfa = fit_roger(GAFTable(K, np.zeros((K.size, 1, 1)), b_ref=1.0), betas=[0.2])
    ev = aeroelastic_state_space(mm, rfa, rho_kgm3=1.0, speed_mps=10.0).eigenvalues()
    osc = ev[ev.imag > 0][0]
    assert -osc.real / abs(osc) == pytest.approx(0.02, rel=1e-12)  # zeta = g / 2


def test_eigenvalues_solve_the_frequency_domain_equation():
    ts = TypicalSection.hodges_pierce()
    mm = ts.modal_model()
    rfa = fit_roger(ts.gaf_table(K, theodorsen="exact"), n_lags=3)
    rho, V = 1.0, 1.8
    ss = aeroelastic_state_space(mm, rfa, rho_kgm3=rho, speed_mps=V)
    q, b = 0.5 * rho * V * V, rfa.b_ref
    for s in ss.eigenvalues():
        if abs(s.imag) < 1e-9:
            continue
        D = mm.M * s**2 + mm.C * s + mm.K - q * rfa.evaluate_s(s * b / V)
        assert abs(np.linalg.det(D)) / np.linalg.norm(D) ** 2 < 1e-8
    ss2 = aeroelastic_state_space(mm, rfa, rho_kgm3=rho, speed_mps=V)
    assert ss2.to_dict()["n_states"] == ss.n_states


def test_mach_altitude_variant():
    from lft_builders import atmosphere

    ts = TypicalSection.hodges_pierce()
    rfa = fit_roger(ts.gaf_table(K), n_lags=2)
    ss = aeroelastic_state_space(ts.modal_model(), rfa, mach=0.5, altitude_m=5000.0)
    assert ss.rho_kgm3 == pytest.approx(float(atmosphere.density_kgm3(5000.0)))
    assert ss.speed_mps == pytest.approx(0.5 * float(atmosphere.speed_of_sound_mps(5000.0)))


def test_bad_input():
    ts = TypicalSection.hodges_pierce()
    rfa = fit_roger(ts.gaf_table(K), n_lags=2)
    mm = ts.modal_model()
    with pytest.raises(ValueError, match="density"):
        aeroelastic_state_space(mm, rfa, rho_kgm3=-1.0, speed_mps=1.0)
    with pytest.raises(ValueError, match="speed"):
        aeroelastic_state_space(mm, rfa, rho_kgm3=1.0, speed_mps=0.0)
    with pytest.raises(ValueError, match="modes"):
        aeroelastic_state_space(ModalModel(np.eye(3), np.eye(3)), rfa, rho_kgm3=1.0, speed_mps=1.0)
    with pytest.raises(TypeError, match="RFA"):
        aeroelastic_state_space(mm, "rfa", rho_kgm3=1.0, speed_mps=1.0)
    with pytest.raises(ValueError):
        aeroelastic_state_space(mm, rfa, mach=0.5, altitude_m=1e6)
