"""The three wrong answers of issue "no false certificates", each checked against the direct model."""

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.signal as sig

import mulft
from mulft.plant import plant_blocks
from mulft.real.crossing import real_crossings
from mulft.real.enclosures import stability_verdict
from mulft.stability import robust_stability


def _n_rhp(a):
    return int(np.sum(np.linalg.eigvals(a).real > 0))


def _two_mass_lead():
    """Two masses, one spring k = 1 + 0.25 t, m1 = m2 = 1 - 0.15 t, third-order lead controller
    (poles at -800, zeros at -2); states balanced (a diagonal similarity spanning ~1e13)."""
    t = mulft.Parameter("t", 0.0, -1.0, 1.0)
    one = np.eye(1)
    k = (1 + 0.25 * t) * one
    im = mulft.inv((1 - 0.15 * t) * one)
    ac, bc, cc, dc = sig.tf2ss(80 * np.poly([-2] * 3), np.poly([-800] * 3) * 1e-9)
    e = np.eye(7)
    col = lambda i: e[:, [i]]  # noqa: E731
    row = lambda i: e[[i], :]  # noqa: E731
    a = col(0) @ row(1) + col(2) @ row(3) + e[:, 4:7] @ (ac @ e[4:7, :] - bc @ row(2))
    a = a + col(1) @ (im @ (-(k @ (row(0) - row(2))) + one @ (cc @ e[4:7, :] - dc[0, 0] * row(2))))
    a = a + col(3) @ (im @ (k @ (row(0) - row(2))))
    _, (s, _) = sla.matrix_balance(a.nominal, permute=False, separate=True)
    a = np.diag(1 / s) @ a @ np.diag(s)
    sys_ = mulft.UncertainStateSpace.from_matrices(a, np.zeros((7, 1)), e[[2], :], np.zeros((1, 1)))
    return sys_


def _direct(pb, t):
    a, b, c, d = pb[:4]
    return a + t * b @ np.linalg.solve(np.eye(d.shape[0]) - t * d, c)


def test_two_mass_lead_kronecker_finds_the_real_crossing():
    pb = tuple(plant_blocks(_two_mass_lead()))
    res = real_crossings(*pb[:4], method="kronecker")
    ref = real_crossings(*pb[:4], method="p11").margin_positive  # independent search
    assert res.margin_positive == pytest.approx(2.6128631308, rel=1e-8)
    assert ref == pytest.approx(res.margin_positive, rel=1e-8)
    t1 = res.margin_positive
    assert _n_rhp(_direct(pb, t1 * (1 + 1e-6))) > 0 and _n_rhp(_direct(pb, t1 * (1 - 1e-6))) == 0
    assert res.critical.omega == pytest.approx(457.226, rel=1e-5)
    # the certified stable range is a proven lower bound, never above the crossing
    assert 0 < res.certified_positive <= t1


def test_two_mass_lead_robust_stability_never_above_the_instability():
    sm = robust_stability(_two_mass_lead())
    pb = tuple(plant_blocks(_two_mass_lead()))
    assert sm.upper == pytest.approx(2.6128631308, rel=1e-8) and sm.verified
    assert sm.lower <= sm.upper
    for t in np.linspace(-sm.lower, sm.lower, 201):  # stable on the whole certified range
        assert _n_rhp(_direct(pb, t)) == 0
    assert sm.certified == (sm.lower >= sm.upper * (1 - 1e-6))


def test_pole_pair_through_the_origin():
    c = mulft.Parameter("c", 1.0, 0.5, 1.5)  # A = c [[0, 1], [-1, -1]], unstable for delta < -2
    sys_ = mulft.UncertainStateSpace.from_matrices(c * np.array([[0.0, 1.0], [-1.0, -1.0]]))
    sm = robust_stability(sys_)
    assert sm.upper == pytest.approx(2.0, rel=1e-9) and sm.verified
    assert sm.critical_frequency == 0.0
    assert sm.certified and sm.lower == pytest.approx(2.0, rel=1e-6) and sm.lower <= sm.upper
    res = real_crossings(*tuple(plant_blocks(sys_))[:4])
    assert res.margin_negative == pytest.approx(2.0, rel=1e-9) and res.critical.kind == "divergence"


@pytest.mark.parametrize("scale", [1.0, 1e13, 1e-13])
def test_nominal_stability_is_scale_free(scale):
    c = mulft.Parameter("c", 1.0, 0.5, 1.5)  # damped oscillator, damping c: margin 2 at 1 rad/s
    s, si = np.diag([1.0, scale]), np.diag([1.0, 1.0 / scale])
    a = si @ (np.array([[0.0, 1.0], [-1.0, 0.0]]) + np.array([[0.0, 0.0], [0.0, -1.0]]) * c) @ s
    sm = robust_stability(mulft.UncertainStateSpace.from_matrices(a))
    assert sm.nominally_stable
    assert sm.upper == pytest.approx(2.0, rel=1e-9) and sm.critical_frequency == pytest.approx(1.0)
    assert sm.certified and sm.lower == pytest.approx(2.0, rel=1e-6)


def test_stability_verdict_examples():
    assert stability_verdict(np.array([[0.0, 1e13], [-1e-13, -1.0]]))[0] is True
    assert stability_verdict(np.array([[-1.0, 1.0, 0], [0, -1.0, 1.0], [0, 0, -1.0]]))[0] is True
    assert stability_verdict(np.array([[0.0, 1.0], [-1.0, 0.0]]))[0] is None  # on the axis
    assert stability_verdict(np.array([[1e-3, 1.0], [-1.0, 1e-3]]))[0] is False
