"""Tests of the descent stage, the structured barrier Hessian and the gain-based lower bound."""

import numpy as np
import pytest

from mulft import BlockStructure, ComplexFull, ComplexScalar, RealScalar
from mulft.bounds.certificates import certified_upper, verify_lower
from mulft.bounds.descent import dg_descent
from mulft.bounds.lower_gain import gain_lower_bound
from mulft.bounds.lmi_units import lmi_units
from mulft.mu import mu
from mulft.bounds.scalings import scaling_basis


def _cplx(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def test_structured_hessian_matches_brute_force_traces():
    # independent: tr(Y K_p Y K_q) and -d/dz log det S by finite differences, from dense K_p
    rng = np.random.default_rng(0)
    s = BlockStructure([RealScalar("q", 5), RealScalar("p", 4), RealScalar("r"), ComplexScalar("c", 2),
                        ComplexFull("f", 2, 1), ComplexScalar("d")])
    basis = scaling_basis(s)
    nw, nz = s.shape
    M = 0.3 * _cplx(rng, nz, nw)
    lam = 0.7
    tr = lmi_units(s)
    CD = M.conj().T[None] @ basis.Ec @ M[None] - lam * basis.Er
    GM = basis.EG @ M[None]
    CD = np.concatenate([CD, 1j * (GM - np.swapaxes(GM.conj(), 1, 2))], axis=0)
    K = np.concatenate([-CD, np.eye(nw)[None]], axis=0)
    z = np.concatenate([basis.x_identity, 0.01 * rng.standard_normal(basis.n_g), [5.0]])
    Y = np.linalg.inv(np.tensordot(z, K, 1))
    V = np.concatenate([np.eye(nw), M.conj().T], 1)
    Z = V.conj().T @ Y @ V
    f1, f2 = tr.phis(lam)
    H = tr.hessian(Z, f1, f2, lam)
    Hn = np.array([[np.real(np.trace(Y @ K[p] @ Y @ K[q])) for q in range(tr.m)] for p in range(tr.m)])
    assert np.abs(H - Hn).max() <= 1e-12 * np.abs(Hn).max()
    g = -tr.functional(Z, f1, f2, lam)
    assert np.allclose(g, [-np.real(np.trace(Y @ K[p])) for p in range(tr.m)], atol=1e-12)


@pytest.mark.parametrize("seed", [0])
def test_descent_bound_is_certified_and_close_to_lmi(seed):
    rng = np.random.default_rng(seed)
    s = BlockStructure([RealScalar("q", 3), RealScalar("r"), ComplexScalar("c", 2), ComplexFull("f", 2, 1)])
    M = _cplx(rng, *s.shape[::-1])
    basis = scaling_basis(s)
    out = dg_descent(M, s)
    beta, _ = certified_upper(M, s, basis.D_r(out["x"]), basis.D_c(out["x"]), basis.G(out["y"]))
    assert beta <= np.sqrt(out["lam"]) * (1 + 1e-8) + 1e-12
    r = mu(M, s, lower=False)  # LMI optimum (Dinkelbach + barrier)
    assert r.upper <= beta * (1 + 1e-9)
    assert beta <= r.upper * (1 + 1e-3)
    fast = mu(M, s, lower=False, lmi=False)
    assert fast.verified_upper and fast.upper <= np.linalg.norm(M, 2)


def test_repeated_real_kept_whole_beats_split_ab13md():
    slycot = pytest.importorskip("slycot")
    rng = np.random.default_rng(3)
    n = 10
    M = _cplx(rng, n, n)
    s = BlockStructure([RealScalar("q", 6), RealScalar("a"), RealScalar("b"), ComplexScalar("c"),
                        ComplexScalar("d")])
    ref = slycot.ab13md(M, np.ones(n, dtype=int), np.array([1] * 8 + [2] * 2))[0]
    r = mu(M, s, lower=False)
    assert r.verified_upper and r.upper <= ref * (1 + 1e-6)
    assert r.upper < ref * 0.999  # the repeated structure is strictly smaller here


def test_gain_lower_bound_reaches_stop_level_and_is_verified():
    # Skogestad & Postlethwaite Ex. 8.5 with two real scalars: mu = 3 (closed form); the search
    # stops once lb >= 0.97 ub, as MATLAB muwcglb
    M = np.array([[2.0, 2.0], [-1.0, -1.0]])
    s = BlockStructure([RealScalar("a"), RealScalar("b")])
    lb, d = gain_lower_bound(M, s, 0.0, 3.0)
    assert 0.97 * 3.0 <= lb <= 3.0 * (1 + 1e-12) and verify_lower(M, s, d, lb)


def test_gain_finds_mixed_lower_bound_where_power_iteration_failed():
    rng = np.random.default_rng(2024)
    _ = rng.standard_normal((6, 6)), rng.standard_normal((6, 6))
    M = rng.standard_normal((12, 12)) + 1j * rng.standard_normal((12, 12))
    s = BlockStructure([RealScalar(f"r{i}") for i in range(6)] + [ComplexScalar(f"c{i}") for i in range(6)])
    r = mu(M, s)
    assert r.lower > 0.8 * r.upper and r.verified_lower
    assert verify_lower(M, s, r.delta, r.lower)
