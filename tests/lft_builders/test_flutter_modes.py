"""Flutter mode shapes: stored eigenvectors, participation, mechanism, MAC tracking, k-range flag."""

import json

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from lft_builders.aero.table import GAFTable
from lft_builders.cases.registry import load_case
from lft_builders.flutter.modes import mechanism, participation, point_shape
from lft_builders.flutter import k_method, p_method, pk_method
from lft_builders.structure.typical_section import TypicalSection


@pytest.fixture(scope="module")
def bah():
    case = load_case("bah")
    res = pk_method(case.modal, case.table, np.linspace(360.0, 420.0, 7), rho_kgm3=1.225, mach=0.2)
    return case, res


def test_flutter_eigenvector_is_the_null_vector_of_the_flutter_matrix(bah):
    """At the crossing (g = 0, p = i omega) NASTRAN's PK matrix is -w^2 M + K - q Q(ik): singular,
    with the flutter eigenvector as its null vector (an SVD independent of the solver's eig)."""
    case, res = bah
    fp = res.flutter
    w = 2 * np.pi * fp.frequency_hz
    F = -w ** 2 * case.modal.M + case.modal.K - fp.q_pa * case.table.interpolate(fp.k)
    _, s, Vh = np.linalg.svd(F)
    assert s[-1] / s[0] < 1e-8 and s[-2] / s[0] > 1e-3  # singular once (5e-12 measured)
    i = int(np.searchsorted(res.sweep, fp.sweep_value)) - 1
    v = point_shape(res, fp.mode, i, (fp.sweep_value - res.sweep[i]) / (res.sweep[i + 1] - res.sweep[i]))
    null = Vh[-1].conj()
    mac = abs(np.vdot(null, v)) ** 2 / (np.vdot(null, null).real * np.vdot(v, v).real)
    assert mac > 0.99
    np.testing.assert_allclose(fp.participation, participation(null, np.eye(10)), atol=0.02)


def test_participation_and_mechanism_of_the_bah_flutter(bah):
    _, res = bah
    fp = res.flutter
    assert res.eigenvector.shape == (10, 7, 10) and np.all(np.isfinite(res.eigenvector[2:9]))
    assert sum(fp.participation) == pytest.approx(1.0)
    m = fp.mechanism
    assert m["branch"] == "mode 4" and m["modes"][0] == "mode 3" and "mode 2" in m["rigid_body"]
    assert "rigid-body mode involved: mode 2" in m["label"]
    assert np.nanmin(res.tracking_mac()[2:]) > 0.9
    d = json.loads(json.dumps(res.to_dict()))
    assert d["eigenvector_shape"] == [10, 7, 10] and d["flutter_points"][0]["mechanism"]["branch"] == "mode 4"
    ax = res.plot_root_locus()
    assert ax.get_xlabel().startswith("Re(p)")


def test_participation_is_basis_independent():
    """The same 2-DOF section in physical (h, alpha) coordinates: fractions in the in-vacuo basis
    match those computed by projecting onto the eigenvectors of K, M by hand."""
    ts = TypicalSection.hodges_pierce()
    mm = ts.modal_model()
    tab = ts.gaf_table(np.linspace(0.0, 2.0, 41), theodorsen="jones")
    res = pk_method(mm, tab, np.linspace(1.5, 3.0, 16), rho_kgm3=ts.rho_kgm3)
    fp = res.flutter
    import scipy.linalg as sla

    _, Phi = sla.eigh(mm.K, mm.M)
    i = int(np.searchsorted(res.sweep, fp.sweep_value)) - 1
    v = res.eigenvector[fp.mode, i]
    c = Phi.T @ mm.M @ v  # M-orthonormal modes: c = Phi^T M v
    np.testing.assert_allclose(participation(v, Phi), np.abs(c) ** 2 / np.sum(np.abs(c) ** 2), atol=1e-12)
    assert len(fp.mechanism["modes"]) == 2 and fp.mechanism["rigid_body"] == []  # bending-torsion coupling


def test_k_outside_table_flagged_and_warned():
    ts = TypicalSection.hodges_pierce()
    mm = ts.modal_model()
    full = ts.gaf_table(np.linspace(0.0, 2.0, 41), theodorsen="jones")
    keep = full.k >= 0.5  # flutter k ~ 0.3 lies below the truncated table
    tab = GAFTable(full.k[keep], full.Q[:, keep], full.b_ref, None if np.all(np.isnan(full.mach)) else full.mach)
    res = pk_method(mm, tab, np.linspace(1.5, 3.0, 16), rho_kgm3=ts.rho_kgm3)
    fp = res.flutter
    assert fp.k < 0.5 and fp.k_outside_table
    assert res.warnings() and "outside the tabulated range [0.5, 2]" in res.warnings()[0]
    ok = pk_method(mm, full, np.linspace(1.5, 3.0, 16), rho_kgm3=ts.rho_kgm3)
    assert not ok.flutter.k_outside_table and ok.warnings() == []


def test_p_and_k_methods_store_eigenvectors_too():
    case = load_case("typical-section")
    tab = case.table.at_mach(0.35)
    pr = p_method(case.modal, case.rfa().at_mach(0.35), np.linspace(80.0, 140.0, 13), rho_kgm3=1.225)
    kr = k_method(case.modal, tab, rho_kgm3=1.225)
    for r in (pr, kr):
        assert r.eigenvector is not None and np.isfinite(r.eigenvector).any()
        assert r.flutter.participation is not None and r.k_table_range is not None


def test_mechanism_threshold_and_no_vector():
    f = np.array([0.6, 0.38, 0.02])
    m = mechanism(f, np.array([10.0, 20.0, 30.0]), ["a", "b", "c"])
    assert m["modes"] == ["a", "b"] and m["label"].endswith("no rigid-body mode")
    assert mechanism(np.full(3, np.nan), np.ones(3), ["a", "b", "c"])["label"] == "no eigenvector"
