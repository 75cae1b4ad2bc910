"""BAH wing (NASTRAN SOL 145 PK, Mach 0.2, rho 1.225): our p-k on the OP4 against NASTRAN's F06."""

import json
from pathlib import Path

import numpy as np
import pytest

from lft_builders.aero.nastran import read_f06_eigenvalues, read_f06_flutter_summary, read_nastran_gaf
from lft_builders.flutter import p_method, pk_method
from lft_builders.modal import ModalModel
from lft_builders.aero.rfa import fit_roger

DATA = Path(__file__).resolve().parents[1] / "data" / "bah_plane"
# robust_flutter.md section 11.3 / the data README: modal frequencies [rad/s], M_hh = I
OMEGA = [0.0, 0.0, 15.419, 23.587, 54.680, 56.562, 91.148, 139.23, 259.05, 355.36]


@pytest.fixture(scope="module")
def bah():
    table = read_nastran_gaf(DATA / "bah_plane_qhh.op4", bdf_path=DATA / "bah_plane_qhh.bdf")
    modal = ModalModel(np.eye(10), np.diag(np.square(OMEGA)))
    f06 = [f for f in read_f06_flutter_summary(DATA / "bah_plane_qhh.f06") if f["mach"] == 0.2]
    return table, modal, f06


@pytest.fixture(scope="module")
def pk_nastran(bah):
    table, modal, f06 = bah
    return pk_method(modal, table, f06[0]["velocity"], rho_kgm3=1.225, mach=0.2)


def _nastran_crossing(f06):
    f = f06[3]  # point 4 (mode 4)
    g, V, fr = f["damping"], f["velocity"], f["frequency"]
    i = int(np.flatnonzero((g[:-1] <= 0) & (g[1:] > 0))[0])
    t = g[i] / (g[i] - g[i + 1])
    return V[i] + t * (V[i + 1] - V[i]), fr[i] + t * (fr[i + 1] - fr[i])


def test_f06_modal_data_agrees_with_readme():
    e = read_f06_eigenvalues(DATA / "bah_plane_qhh.f06")
    np.testing.assert_allclose(e["radians"], OMEGA, atol=2e-3)


def test_pk_flutter_point_matches_nastran(bah, pk_nastran):
    _, _, f06 = bah
    vf, ff = _nastran_crossing(f06)
    assert vf == pytest.approx(394.0, abs=0.1) and ff == pytest.approx(3.178, abs=1e-3)
    fp = pk_nastran.flutter
    assert fp.mode == 3 and fp.kind == "flutter" and fp.refined
    assert fp.speed_mps == pytest.approx(394.0, rel=5e-3)
    assert fp.frequency_hz == pytest.approx(3.178, rel=5e-3)
    assert fp.k == pytest.approx(0.101, rel=2e-2)
    assert fp.mach == pytest.approx(0.2)
    # only mode 4 flutters in the range; the aero-free modes 5 and 10 are recognised and not reported
    assert [p.mode for p in pk_nastran.flutter_points] == [3]
    assert pk_nastran.aero_free.tolist() == [i in (4, 9) for i in range(10)]
    json.dumps(pk_nastran.to_dict())


def test_pk_damping_curves_match_f06(bah, pk_nastran):
    """Elastic modes: NASTRAN's printed damping and frequency at every speed."""
    _, _, f06 = bah
    for m in range(2, 10):
        np.testing.assert_allclose(pk_nastran.damping_g[m], f06[m]["damping"], atol=6e-3,
                                   err_msg=f"mode {m + 1}")
        np.testing.assert_allclose(pk_nastran.frequency_hz[m], f06[m]["frequency"], rtol=1.5e-2, atol=1e-3)
    # mode 4 near the crossing, tighter
    # (our linear-in-k interpolation crosses at 393.25 m/s, NASTRAN's printed points at ~394.0)
    np.testing.assert_allclose(pk_nastran.damping_g[3, 20:28], f06[3]["damping"][20:28], atol=3.5e-3)
    # NASTRAN: point 1 is a real root unstable from the start (damping > 0), not a crossing
    assert 0 in pk_nastran.unstable_at_start and not pk_nastran.divergence_points


def test_complex_pk_same_flutter_point(bah, pk_nastran):
    table, modal, f06 = bah
    V = np.linspace(350.0, 420.0, 8)
    res = pk_method(modal, table, V, rho_kgm3=1.225, mach=0.2, formulation="complex")
    fl = [p for p in res.flutter_points if p.mode == 3]
    assert fl and fl[0].speed_mps == pytest.approx(pk_nastran.flutter.speed_mps, rel=1e-4)
    assert fl[0].frequency_hz == pytest.approx(pk_nastran.flutter.frequency_hz, rel=1e-4)


def test_p_method_through_rfa_close_to_pk(bah, pk_nastran):
    table, modal, _ = bah
    rfa = fit_roger(table, n_lags=4, mach=0.2, k_max=1.0)  # flutter k ~ 0.1
    assert rfa.overall_error < 5e-3
    res = p_method(modal, rfa, np.linspace(300.0, 450.0, 16), rho_kgm3=1.225)
    fl = [p for p in res.flutter_points if p.mode == 3]
    assert fl and fl[0].speed_mps == pytest.approx(pk_nastran.flutter.speed_mps, rel=1e-2)
    assert fl[0].frequency_hz == pytest.approx(pk_nastran.flutter.frequency_hz, rel=1e-2)
