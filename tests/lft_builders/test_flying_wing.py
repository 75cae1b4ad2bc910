"""Free-free flying-wing surrogate: rigid modes, rigid-body aerodynamics, BFF by two routes."""

import numpy as np
import pytest

from lft_builders.envelope.solution import altitude_line
from lft_builders.flutter import p_method, pk_method
from lft_builders.cases.flying_wing import MASS_CASES, FlyingWing, flying_wing_gaf
from lft_builders.aero.rfa import fit_roger


@pytest.fixture(scope="module")
def m1():
    fw = FlyingWing("M1")
    mm = fw.modal_model(4)
    return fw, mm, flying_wing_gaf(mm, machs=[0.0, 0.4, 0.6])


def test_rigid_modes_exact(m1):
    fw, mm, _ = m1
    assert mm.names[:3] == ["heave", "pitch", "bending 1"]
    assert np.all(mm.natural_frequencies_rad()[:2] == 0.0)
    M, K = fw.beam.fe_matrices(clamped=False)
    R = fw.rigid_vectors()
    assert np.allclose(R.T @ M @ R, np.eye(2))
    assert np.max(np.abs(K @ R)) < 1e-6 * np.max(np.abs(K))  # no spring on the rigid modes
    V = mm.mode_shapes["fe_vectors"]
    assert np.allclose(V.T @ M @ V, np.eye(mm.n_modes), atol=1e-9)  # mean axes
    # pitch about the CG: mass-orthogonal to heave means h' M theta = 0
    assert abs(R[:, 0] @ M @ R[:, 1]) < 1e-12


def test_mass_cases():
    assert list(MASS_CASES) == ["M1", "M2", "M3", "M4", "M5"]
    m = {c: FlyingWing(c).total_mass_kg() for c in MASS_CASES}
    assert m["M1"] < m["M4"] < m["M5"] < m["M3"] and m["M2"] < m["M3"]
    assert m["M3"] - m["M2"] == pytest.approx(m["M4"] - m["M1"])  # the payload
    with pytest.raises(KeyError, match="M9"):
        FlyingWing("M9")


@pytest.mark.parametrize("aero", ["strip", "dlm"])
def test_rigid_body_aerodynamics_k0(aero):
    mm = FlyingWing("M1").modal_model(2)
    t = flying_wing_gaf(mm, machs=[0.3], k=[0.0, 0.001, 0.01], aero=aero, n_chord=4, n_span=8)
    Q0 = t.Q[0, 0]
    assert np.all(Q0[:, 0] == 0.0)  # a heave displacement carries no force at k = 0: no spring
    # pitch up gives lift up: the heave generalised force (up displacement) of the pitch column > 0
    assert Q0[0, 1].real > 0
    # statically stable: nose-down moment for nose-up pitch about the CG
    assert Q0[1, 1].real < 0
    # heave velocity: damping (force opposing motion) ~ Im Q_hh / k < 0 as k -> 0
    assert t.Q[0, 1][0, 0].imag < 0


def test_bff_pk_p_and_clamped(m1):
    fw, mm, tab = m1
    eas = np.linspace(60.0, 300.0, 49)
    pk = altitude_line(mm, tab, 0.0, eas)
    c = pk.first
    assert c.is_bff and c.rigid_share > 0.2 and "bending 1" in c.mechanism
    f = mm.natural_frequencies_hz()
    assert 0.3 * f[2] < c.frequency_hz < f[2]  # the short period coalesced with bending 1
    rfa = fit_roger(tab, n_lags=2)
    p = altitude_line(mm, tab, 0.0, eas, method="p", rfa=rfa)
    assert p.first.is_bff
    assert p.first.eas_mps == pytest.approx(c.eas_mps, rel=0.01)
    assert p.first.frequency_hz == pytest.approx(c.frequency_hz, rel=0.03)
    # no spurious flutter from the neutral rigid-body roots
    assert all(x.mode != "heave" for x in pk.crossings)
    # clamped at the centreline: no rigid modes, no BFF; classical flutter at a higher speed
    cl = FlyingWing("M1", boundary="clamped").modal_model(4)
    tc = flying_wing_gaf(cl, machs=[0.0, 0.4, 0.6])
    r = pk_method(cl, tc, np.linspace(100.0, 900.0, 81), rho_kgm3=1.225, mach=0.6)
    assert r.flutter is not None and r.flutter.speed_mps > 2.5 * c.tas_mps


def test_neutral_roots_are_not_flutter(m1):
    _, mm, tab = m1
    r = pk_method(mm, tab, np.linspace(40.0, 150.0, 23), rho_kgm3=1.225, mach=0.4)
    assert r.notes["neutral_rigid_modes"] == [0]
    assert not r.flutter_points and not r.divergence_points
    # the pitch mode tracks the short period (oscillatory, well damped) once it is oscillatory
    sp = r.eigenvalue[1, -1]
    assert sp.imag > 1.0 and sp.real < 0
    rfa = fit_roger(tab, n_lags=2)
    rp = p_method(mm, rfa, np.linspace(40.0, 150.0, 23), rho_kgm3=1.225, mach=0.4)
    assert not rp.flutter_points and not rp.divergence_points
