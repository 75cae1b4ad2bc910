"""Exact real-parameter crossings and the free-frequency ray search.

Ground truth is always independent of the Kronecker pencil: closed forms, or a direct sweep of the
closed-loop eigenvalues over the parameter followed by bisection on the spectral abscissa.
"""

import numpy as np
import pytest

from mulft import Parameter, UncertainStateSpace
from mulft.blocks import BlockStructure, RealScalar
from mulft.plant import close_blocks, closed_loop_a
from mulft.real.crossing import parameter_crossings, real_crossings
from mulft.real.ray_search import real_ray_search


def _abscissa(a, b, c, d, delta):
    try:
        return np.max(np.linalg.eigvals(closed_loop_a(a, b, c, d, delta)).real)
    except ValueError:
        return np.inf


def _first_unstable(f, t_max, n=4001):
    """Smallest t in (0, t_max] with f(t) >= 0 by a dense sweep + bisection (independent)."""
    ts = np.linspace(0, t_max, n)[1:]
    vals = np.array([f(t) for t in ts])
    idx = np.flatnonzero(vals >= 0)
    if idx.size == 0:
        return np.inf
    hi = ts[idx[0]]
    lo = ts[idx[0] - 1] if idx[0] > 0 else 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if f(mid) >= 0 else (mid, hi)
    return hi


def test_closed_form_damping_crossing():
    # x'' + (0.2 - 0.5 t) x' + x = 0: zero damping at t = 0.4, omega = 1 (closed form)
    a = np.array([[0.0, 1.0], [-1.0, -0.2]])
    res = real_crossings(a, np.array([[0.0], [1.0]]), np.array([[0.0, 0.5]]), np.zeros((1, 1)))
    assert res.nominally_stable
    assert res.margin == pytest.approx(0.4, rel=1e-12)
    assert res.critical.omega == pytest.approx(1.0, rel=1e-10)
    assert res.critical.kind == "flutter" and res.critical.crosses
    assert res.margin_negative == np.inf


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_plants_with_feedthrough_match_direct_sweep(seed):
    rng = np.random.default_rng(seed)
    nx, k = 6, 2
    a = rng.standard_normal((nx, nx))
    a -= (np.max(np.linalg.eigvals(a).real) + 0.3) * np.eye(nx)
    b, c = rng.standard_normal((nx, k)), rng.standard_normal((k, nx))
    d = 0.3 * rng.standard_normal((k, k))
    res = real_crossings(a, b, c, d)
    for sign, got in ((1, res.margin_positive), (-1, res.margin_negative)):
        ref = _first_unstable(lambda t, s=sign: _abscissa(a, b, c, d, s * t * np.eye(k)), 6.0)
        if np.isinf(ref):
            assert got > 6.0
        else:
            assert got == pytest.approx(ref, rel=1e-7)


def test_uncertain_statespace_with_rational_parameter():
    # 2-DOF flutter-like system M x'' + C x' + (K + q(k) Ka) x = 0 with a circulatory coupling Ka
    # and a rational dependence q(k) = k / (1 + 0.3 k) (so Dzw != 0); k in [0.2, 1.0]
    k = Parameter("k", 0.6, 0.2, 1.0)
    q = k / (1 + 0.3 * k)
    K = np.array([[2.0, -1.0], [-1.0, 2.0]])
    Ka = np.array([[0.0, 1.0], [-0.5, 0.0]])
    z2, i2 = np.zeros((2, 2)), np.eye(2)
    A0 = np.block([[z2, i2], [-K, -0.05 * i2]])
    sel_rows = np.vstack([z2, -i2])          # 4 x 2
    A = UncertainStateSpace.from_matrices(A0 + sel_rows @ (q * Ka) @ np.hstack([i2, z2]))
    assert A.structure.names == ["k"] and A.d_zw.any()
    res = parameter_crossings(A)
    assert res.nominally_stable
    t = res.critical.t

    def absc(s):  # independent: the physical model at k = 0.6 + 0.4 s
        kv = 0.6 + 0.4 * s
        if abs(1 + 0.3 * kv) < 1e-12:
            return np.inf
        a_phys = A0 + sel_rows @ (kv / (1 + 0.3 * kv) * Ka) @ np.hstack([i2, z2])
        return np.max(np.linalg.eigvals(a_phys).real)

    ref_pos = _first_unstable(absc, 20.0)
    ref_neg = _first_unstable(lambda s: absc(-s), 20.0)
    assert abs(t) == pytest.approx(min(ref_pos, ref_neg), rel=1e-7)
    assert res.margin_positive == pytest.approx(ref_pos, rel=1e-7)
    # the eigenvalue at the returned value sits on the axis
    ev = A.poles({"k": t}, allow_outside=True)
    assert np.min(np.abs(ev.real)) < 1e-7


def test_nominally_unstable():
    a = np.array([[0.1, 1.0], [-1.0, 0.1]])
    res = real_crossings(a, np.eye(2), np.eye(2), np.zeros((2, 2)))
    assert not res.nominally_stable and res.margin == 0.0


def test_p11_route_agrees_with_kronecker():
    rng = np.random.default_rng(7)
    nx = 5
    a = rng.standard_normal((nx, nx))
    a -= (np.max(np.linalg.eigvals(a).real) + 0.2) * np.eye(nx)
    b, c = rng.standard_normal((nx, 1)), rng.standard_normal((1, nx))
    r1 = real_crossings(a, b, c, np.zeros((1, 1)), method="kronecker")
    r2 = real_crossings(a, b, c, np.zeros((1, 1)), method="p11")
    assert r2.margin == pytest.approx(r1.margin, rel=1e-6)


def test_close_blocks_matches_full_closed_loop():
    rng = np.random.default_rng(3)
    st = BlockStructure([RealScalar("p", 2), RealScalar("q", 1)])
    nx = 4
    a = rng.standard_normal((nx, nx)) - 3 * np.eye(nx)
    b, c, d = rng.standard_normal((nx, 3)), rng.standard_normal((3, nx)), 0.2 * rng.standard_normal((3, 3))
    a2, b2, c2, d2, st2 = close_blocks(a, b, c, d, st, {"q": 0.7})
    assert st2.names == ["p"]
    full = closed_loop_a(a, b, c, d, st.delta({"p": -0.4, "q": 0.7}))
    part = closed_loop_a(a2, b2, c2, d2, st2.delta({"p": -0.4}))
    np.testing.assert_allclose(part, full, atol=1e-12)


def _c3_plant(alpha=1.0):
    A = np.array([[0, alpha], [-alpha, -1.0]])
    B, C = np.eye(2), np.array([[1, alpha], [0, 1.0]])
    st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
    return A - B @ C, B, -C, np.zeros((2, 2)), st


def test_ray_search_c3_sqrt2():
    # research digest C3: exact real margin sqrt(2); independent: brute-force ray search over
    # directions on the box boundary with bisection on the closed-loop spectral abscissa
    a, b, c, d, st = _c3_plant()
    best = np.inf
    for th in np.linspace(0, 2 * np.pi, 241)[:-1]:
        v = np.array([np.cos(th), np.sin(th)])
        v /= np.max(np.abs(v))
        r = _first_unstable(lambda t, v=v: _abscissa(a, b, c, d, np.diag(t * v)), 3.0, n=31)
        best = min(best, r)
    assert best == pytest.approx(np.sqrt(2), rel=1e-6)
    res = real_ray_search((a, b, c, d, st))
    assert res.alpha == pytest.approx(np.sqrt(2), rel=1e-9)
    assert max(abs(v) for v in res.values.values()) == pytest.approx(res.alpha, rel=1e-12)
    assert _abscissa(a, b, c, d, st.delta(res.values)) == pytest.approx(0, abs=1e-9)


def test_bad_input():
    with pytest.raises(ValueError, match="square"):
        real_crossings(np.zeros((2, 3)), np.zeros((2, 1)), np.zeros((1, 2)), np.zeros((1, 1)))
    with pytest.raises(ValueError, match="NaN"):
        real_crossings(np.full((1, 1), np.nan), np.ones((1, 1)), np.ones((1, 1)), np.zeros((1, 1)))
    with pytest.raises(ValueError, match="direction"):
        real_crossings(-np.eye(2), np.ones((2, 2)), np.ones((1, 2)), np.zeros((1, 2)))
    with pytest.raises(KeyError):
        close_blocks(*_c3_plant(), {"nope": 1.0})


def _coalescence_plant(zeta):
    # two light modes (10, 10.5 rad/s, damping zeta) with a circulatory coupling t * Kc: a
    # coalescence flutter on each side of t = 0, between the open-loop frequencies
    K = np.diag([100.0, 110.25])
    C = 2 * zeta * np.diag([10.0, 10.5])
    z, i = np.zeros((2, 2)), np.eye(2)
    a = np.block([[z, i], [-K, -C]])
    b = np.vstack([z, -i])
    c = np.hstack([100.0 * np.array([[0.0, 1.0], [-1.0, 0.0]]), z])
    return a, b, c, np.zeros((2, 2))


@pytest.mark.parametrize("zeta", [1e-2, 1e-4])
def test_p11_finds_sharp_crossing_on_both_sides(zeta):
    # Regression: the old p11 search (dips of min |Im lambda| / |lambda| of M(jw) on a 2000-point
    # grid) returned margin_negative = inf here; the crossing branch is narrower than a grid step.
    # Independent references: the Kronecker pencil and a direct sweep of A(t) + bisection.
    a, b, c, d = _coalescence_plant(zeta)
    rk = real_crossings(a, b, c, d, method="kronecker")
    for t_range in ((-2.0, 2.0), (50.0, 60.0)):  # with and without the t-tracking in range
        rp = real_crossings(a, b, c, d, method="p11", t_range=t_range)
        assert rp.margin_positive == pytest.approx(rk.margin_positive, rel=1e-9)
        assert rp.margin_negative == pytest.approx(rk.margin_negative, rel=1e-9)
    for sign, got in ((1, rk.margin_positive), (-1, rk.margin_negative)):
        ref = _first_unstable(lambda t, s=sign: _abscissa(a, b, c, d, s * t * np.eye(2)), 0.2)
        assert got == pytest.approx(ref, rel=1e-7)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_p11_matches_kronecker_with_feedthrough(seed):
    rng = np.random.default_rng(seed)
    nx, k = 6, 2
    a = rng.standard_normal((nx, nx))
    a -= (np.max(np.linalg.eigvals(a).real) + 0.3) * np.eye(nx)
    b, c = rng.standard_normal((nx, k)), rng.standard_normal((k, nx))
    d = 0.3 * rng.standard_normal((k, k))
    rk = real_crossings(a, b, c, d, method="kronecker")
    rp = real_crossings(a, b, c, d, method="p11")
    for x, y in ((rp.margin_positive, rk.margin_positive), (rp.margin_negative, rk.margin_negative)):
        assert (np.isinf(x) and np.isinf(y)) or x == pytest.approx(y, rel=1e-7)
    with pytest.raises(ValueError, match="t_range"):
        real_crossings(a, b, c, d, method="p11", t_range=(1.0, -1.0))
