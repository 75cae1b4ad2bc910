"""p-k, k and p methods on the Hodges & Pierce typical section (closed-form / textbook references)."""

import json

import matplotlib
import numpy as np
import pytest

from lft_builders.aero.table import GAFTable
from lft_builders.flutter import k_method, mac, match_point, match_roots, p_method, pk_method
from lft_builders.aero.rfa import fit_roger
from lft_builders.structure.typical_section import TypicalSection

matplotlib.use("Agg")
UF, WF = 2.170, 0.644  # Hodges & Pierce: U_f / (b w_theta), w_f / w_theta
TS = TypicalSection.hodges_pierce()
MM = TS.modal_model()
KGRID = np.linspace(0.0, 2.0, 401)
V = np.linspace(0.5, 3.0, 26)


def _uw(fp):
    return fp.speed_mps / (TS.b_m * TS.omega_theta_rad), 2 * np.pi * fp.frequency_hz / TS.omega_theta_rad


@pytest.mark.parametrize("theodorsen", ["jones", "hp"])
@pytest.mark.parametrize("solver", ["pk-nastran", "pk-complex", "k"])
def test_hodges_pierce_flutter(theodorsen, solver):
    table = TS.gaf_table(KGRID, theodorsen=theodorsen)
    if solver == "k":
        res = k_method(MM, table, rho_kgm3=TS.rho_kgm3)
    else:
        res = pk_method(MM, table, V, rho_kgm3=TS.rho_kgm3, formulation=solver.split("-")[1])
    u, w = _uw(res.flutter)
    assert u == pytest.approx(UF, rel=3e-3) and w == pytest.approx(WF, rel=3e-3)
    assert res.flutter.kind == "flutter" and res.flutter.refined


def test_exact_theodorsen_flutters_slightly_higher():
    r_j = pk_method(MM, TS.gaf_table(KGRID, theodorsen="jones"), V, rho_kgm3=TS.rho_kgm3)
    r_e = pk_method(MM, TS.gaf_table(KGRID, theodorsen="exact"), V, rho_kgm3=TS.rho_kgm3)
    k_e = k_method(MM, TS.gaf_table(KGRID, theodorsen="exact"), rho_kgm3=TS.rho_kgm3)
    assert r_j.flutter_speed_mps < r_e.flutter_speed_mps < 1.02 * r_j.flutter_speed_mps
    assert k_e.flutter_speed_mps == pytest.approx(r_e.flutter_speed_mps, rel=1e-5)


def test_divergence_closed_form():
    vd = TS.b_m * TS.omega_theta_rad * np.sqrt(TS.mass_ratio * TS.r2 / (1 + 2 * TS.a))  # 2 sqrt(2)
    res = pk_method(MM, TS.gaf_table(KGRID, theodorsen="exact"), np.linspace(0.5, 3.5, 31), rho_kgm3=1.0)
    assert res.divergence.speed_mps == pytest.approx(vd, rel=1e-4)
    assert res.divergence.frequency_hz == 0.0


@pytest.mark.parametrize("theodorsen,betas", [("jones", [0.0455, 0.3]), ("exact", None)])
def test_p_method_through_rfa_agrees_with_pk(theodorsen, betas):
    table = TS.gaf_table(np.linspace(0.0, 2.0, 41), theodorsen=theodorsen)
    rfa = fit_roger(table, n_lags=4, betas=betas)
    res = p_method(MM, rfa, V, rho_kgm3=TS.rho_kgm3)
    ref = pk_method(MM, TS.gaf_table(KGRID, theodorsen=theodorsen), V, rho_kgm3=TS.rho_kgm3)
    assert res.flutter_speed_mps == pytest.approx(ref.flutter_speed_mps, rel=5e-3)
    assert res.flutter.frequency_hz == pytest.approx(ref.flutter.frequency_hz, rel=5e-3)
    assert res.divergence.speed_mps == pytest.approx(2 * np.sqrt(2), rel=2e-3)


def test_q_sweep_crosses_at_the_speed_sweep_point():
    table = TS.gaf_table(KGRID, theodorsen="jones")
    ref = pk_method(MM, table, V, rho_kgm3=TS.rho_kgm3).flutter
    res = pk_method(MM, table, q_pa=np.linspace(0.5, 4.0, 15), speed_mps=ref.speed_mps)
    assert res.flutter.q_pa == pytest.approx(ref.q_pa, rel=1e-5)
    assert res.flutter.rho_kgm3 == pytest.approx(TS.rho_kgm3, rel=1e-5)


def test_structural_damping_raises_flutter_speed():
    table = TS.gaf_table(KGRID, theodorsen="jones")
    r0 = pk_method(MM, table, V, rho_kgm3=TS.rho_kgm3)
    r1 = pk_method(TypicalSection.hodges_pierce(damping_g=0.03).modal_model(), table, V, rho_kgm3=TS.rho_kgm3)
    assert r1.flutter_speed_mps > r0.flutter_speed_mps


def test_match_point_consistency():
    ts = TypicalSection.hodges_pierce(b_m=1.0, omega_theta_rad=100.0, rho_kgm3=0.5)
    k = np.linspace(0.0, 2.0, 201)
    machs = [0.0, 0.4, 0.8]
    Q = np.stack([ts.gaf_table(k, mach=m if m > 0 else None).Q[0] for m in machs])
    table = GAFTable(k, Q, ts.b_m, machs)
    res = match_point(ts.modal_model(), table, np.linspace(100, 300, 21), altitude_m=6000.0)
    from lft_builders import atmosphere

    a = float(atmosphere.speed_of_sound_mps(6000.0))
    assert res.notes["matched"]
    fp = res.flutter
    assert fp.mach == pytest.approx(fp.speed_mps / a, rel=1e-6)
    again = pk_method(ts.modal_model(), table, np.linspace(100, 300, 21), altitude_m=6000.0, mach=fp.mach)
    assert again.flutter_speed_mps == pytest.approx(fp.speed_mps, rel=1e-3)


def test_result_serialises_and_plots():
    res = pk_method(MM, TS.gaf_table(KGRID, theodorsen="jones"), V, rho_kgm3=TS.rho_kgm3)
    d = json.loads(json.dumps(res.to_dict()))
    assert d["flutter_points"][0]["kind"] == "flutter"
    ax = res.plot()
    assert len(ax) == 2
    k_method(MM, TS.gaf_table(KGRID), rho_kgm3=1.0).plot(x="eas")


def test_tracking_helpers():
    m = mac(np.eye(3), np.array([[1.0], [1.0], [0.0]]))
    np.testing.assert_allclose(m.ravel(), [0.5, 0.5, 0.0])
    assert match_roots([1j, 1j], np.eye(2), [1j, 1j], np.eye(2)[:, ::-1]).tolist() == [1, 0]


def test_bad_input():
    table = TS.gaf_table(KGRID)
    with pytest.raises(ValueError, match="strictly increasing"):
        pk_method(MM, table, [2.0, 1.0], rho_kgm3=1.0)
    with pytest.raises(ValueError, match="density"):
        pk_method(MM, table, V, rho_kgm3=-1.0)
    with pytest.raises(ValueError, match="exactly one sweep"):
        pk_method(MM, table, V, rho_kgm3=1.0, q_pa=[1.0, 2.0])
    with pytest.raises(ValueError, match="formulation"):
        pk_method(MM, table, V, rho_kgm3=1.0, formulation="x")
    with pytest.raises(ValueError, match="modes"):
        pk_method(MM, GAFTable(KGRID, np.ones((KGRID.size, 3, 3)), 1.0), V, rho_kgm3=1.0)
    with pytest.raises(TypeError, match="GAFTable"):
        pk_method(MM, "table", V, rho_kgm3=1.0)
    with pytest.raises(ValueError, match="NaN"):
        GAFTable(KGRID, np.full((KGRID.size, 2, 2), np.nan), 1.0)
    with pytest.raises(ValueError, match="strictly increasing"):
        GAFTable(KGRID[::-1], np.ones((KGRID.size, 2, 2)), 1.0)
