"""Tests of the matrix-level mu engine against independent ground truth."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mulft import BlockStructure, ComplexFull, ComplexScalar, RealScalar
from mulft.mu import MuResult, mu, mu_lower_bound, mu_upper_bound, verify_lower, verify_upper


def _cplx(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def _mixed(n, n_real):
    return BlockStructure(
        [RealScalar(f"r{i}") for i in range(n_real)] + [ComplexScalar(f"c{i}") for i in range(n - n_real)]
    )


def _check(r: MuResult, M, s):
    assert r.lower <= r.upper
    assert r.verified_upper
    if r.D is not None:
        assert verify_upper(M, s, (r.D, r.D_c), r.G, r.upper)
    if r.lower > 0:
        assert r.verified_lower and verify_lower(M, s, r.delta, r.lower)


# --- closed forms -------------------------------------------------------------------------
def test_one_full_block_is_sigma_max():
    rng = np.random.default_rng(1)
    M = _cplx(rng, 3, 4)  # Delta is 4 x 3 (non-square)
    s = BlockStructure([ComplexFull("F", 4, 3)])
    r = mu(M, s)
    smax = np.linalg.svd(M, compute_uv=False)[0]
    assert r.upper == pytest.approx(smax, rel=1e-8) and r.lower == pytest.approx(smax, rel=1e-12)
    _check(r, M, s)


def test_one_repeated_complex_scalar_is_spectral_radius():
    rng = np.random.default_rng(2)
    M = _cplx(rng, 5, 5)
    s = BlockStructure([ComplexScalar("c", 5)])
    r = mu(M, s)
    rho = np.abs(np.linalg.eigvals(M)).max()
    assert r.upper == pytest.approx(rho, rel=1e-8) and r.lower == pytest.approx(rho, rel=1e-12)
    _check(r, M, s)


def test_one_repeated_real_scalar_is_largest_real_eigenvalue():
    rng = np.random.default_rng(3)
    V = _cplx(rng, 4, 4)
    lam = np.array([0.7, -1.3, 2.0 + 1.0j, 2.0 - 1.0j])  # largest |lambda| is complex: ignored
    M = V @ np.diag(lam) @ np.linalg.inv(V)
    s = BlockStructure([RealScalar("q", 4)])
    r = mu(M, s)
    assert r.upper == pytest.approx(1.3, rel=1e-9) and r.lower == pytest.approx(1.3, rel=1e-9)
    assert r.delta[0, 0] == pytest.approx(-1 / 1.3)


# --- Skogestad & Postlethwaite Example 8.5 --------------------------------------------------
@pytest.mark.parametrize(
    "blocks, value",
    [
        ([ComplexFull("F", 2, 2)], np.sqrt(10.0)),
        ([ComplexScalar("a"), ComplexScalar("b")], 3.0),
        ([RealScalar("a"), RealScalar("b")], 3.0),
    ],
)
def test_skogestad_postlethwaite_example_8_5(blocks, value):
    M = np.array([[2.0, 2.0], [-1.0, -1.0]])
    s = BlockStructure(blocks)
    r = mu(M, s)
    assert r.upper == pytest.approx(value, rel=1e-8)
    assert r.lower == pytest.approx(value, rel=1e-8)
    assert r.converged
    _check(r, M, s)


# --- exactness for complex structures with 2S + F <= 3 --------------------------------------
@pytest.mark.parametrize(
    "blocks",
    [
        [ComplexFull("a", 2, 2), ComplexFull("b", 1, 1), ComplexFull("c", 2, 1)],  # F = 3
        [ComplexScalar("s", 2), ComplexFull("f", 2, 2)],  # S = 1, F = 1
        [ComplexScalar("a"), ComplexFull("f", 3, 2)],
    ],
)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_upper_bound_exact_when_2s_plus_f_le_3(blocks, seed):
    s = BlockStructure(blocks)
    rng = np.random.default_rng(seed)
    M = _cplx(rng, *s.shape[::-1])
    r = mu(M, s, tol=1e-7)
    _check(r, M, s)
    assert r.upper <= r.lower * (1 + 1e-6), (r.upper, r.lower, r.method)


# --- agreement with SLICOT AB13MD ---------------------------------------------------------
@pytest.mark.parametrize("n, seed", [(4, 0), (6, 1), (8, 2)])
def test_agrees_with_slycot_ab13md(n, seed):
    slycot = pytest.importorskip("slycot")
    rng = np.random.default_rng(seed)
    M = _cplx(rng, n, n)
    nr = n // 2
    s = _mixed(n, nr)
    ref = slycot.ab13md(M, np.ones(n, dtype=int), np.array([1] * nr + [2] * (n - nr)))[0]
    r = mu(M, s)
    _check(r, M, s)
    assert r.upper <= ref * (1 + 1e-6)
    assert r.upper >= ref * (1 - 1e-5)  # both are the optimal D-G bound


# --- invariances ----------------------------------------------------------------------------
def test_invariant_under_commuting_scaling_and_block_permutation():
    rng = np.random.default_rng(7)
    s = BlockStructure([RealScalar("r", 2), ComplexScalar("c"), ComplexFull("f", 1, 2)])
    M = _cplx(rng, *s.shape[::-1])  # 5 x 4
    r0 = mu(M, s)
    # D-scaling: D_c M D_r^-1 with D commuting with Delta (any invertible 2x2 on the repeated real)
    T = _cplx(rng, 2, 2) + 2 * np.eye(2)
    Dr = np.zeros((4, 4), complex)
    Dc = np.zeros((5, 5), complex)
    Dr[:2, :2] = Dc[:2, :2] = T
    Dr[2, 2] = Dc[2, 2] = 3.0
    Dr[3, 3] = 0.5
    Dc[3:, 3:] = 0.5 * np.eye(2)
    r1 = mu(Dc @ M @ np.linalg.inv(Dr), s)
    assert r1.upper == pytest.approx(r0.upper, rel=1e-6)
    # permutation of blocks: Delta' = [f, c, r]
    sp_ = BlockStructure([ComplexFull("f", 1, 2), ComplexScalar("c"), RealScalar("r", 2)])
    prow = [3, 2, 0, 1]  # Delta' rows from Delta rows
    pcol = [3, 4, 2, 0, 1]
    Mp = M[np.ix_(pcol, prow)]
    r2 = mu(Mp, sp_)
    assert r2.upper == pytest.approx(r0.upper, rel=1e-6)
    for r, MM, ss in ((r1, Dc @ M @ np.linalg.inv(Dr), s), (r2, Mp, sp_)):
        _check(r, MM, ss)


# --- random lower <= upper ----------------------------------------------------------------
_kinds = st.sampled_from(["r", "c", "f"])


@settings(max_examples=25, deadline=None)
@given(
    kinds=st.lists(_kinds, min_size=1, max_size=4),
    sizes=st.lists(st.integers(1, 2), min_size=4, max_size=4),
    seed=st.integers(0, 10_000),
    real_m=st.booleans(),
)
def test_lower_le_upper_random(kinds, sizes, seed, real_m):
    blocks = []
    for i, (k, n) in enumerate(zip(kinds, sizes)):
        blocks.append(
            RealScalar(f"b{i}", n) if k == "r" else ComplexScalar(f"b{i}", n) if k == "c"
            else ComplexFull(f"b{i}", n, 1 + (i % 2))
        )
    s = BlockStructure(blocks)
    rng = np.random.default_rng(seed)
    M = rng.standard_normal(s.shape[::-1]) if real_m else _cplx(rng, *s.shape[::-1])
    r = mu(M, s, restarts=1)
    assert 0 <= r.lower <= r.upper <= np.linalg.norm(M, 2) * (1 + 1e-8)
    _check(r, M, s)


# --- real-mu discontinuity ----------------------------------------------------------------
@pytest.mark.parametrize("eps", [0.0, 1e-6, 1e-3, 0.1, 1.0])
def test_real_mu_discontinuity(eps):
    M = np.array([[0, 1], [1 + 1j * eps, 0]])
    s = BlockStructure([RealScalar("a"), RealScalar("b")])
    r = mu(M, s)
    # true real mu: 1 at eps = 0, 0 otherwise. No wrong "unstable": lower must be 0 for eps != 0;
    # no wrong "stable": upper >= the true value.
    if eps == 0:
        assert r.lower == pytest.approx(1.0, rel=1e-9) and r.upper >= 1.0
    else:
        assert r.lower == 0.0 and r.delta is None and not r.converged
    assert r.upper >= 1.0 - 1e-12
    assert r.verified_upper


# --- solver failure path and badly scaled data --------------------------------------------
def test_clarabel_failure_is_flagged_not_raised(monkeypatch):
    import clarabel

    class Boom:
        def __init__(self, *a, **k):
            raise RuntimeError("simulated clarabel failure")

    monkeypatch.setattr(clarabel, "DefaultSolver", Boom)
    rng = np.random.default_rng(5)
    M = _cplx(rng, 4, 4)
    s = _mixed(4, 2)
    r = mu(M, s, solver="clarabel")
    assert r.status.startswith("solver_failed")
    assert r.verified_upper and r.lower <= r.upper < np.inf


@pytest.mark.parametrize("scale", [1e-9, 1e9])
def test_badly_scaled_data(scale):
    rng = np.random.default_rng(6)
    M = _cplx(rng, 4, 4)
    s = _mixed(4, 2)
    r1 = mu(M, s)
    r2 = mu(scale * M, s)
    assert r2.upper == pytest.approx(scale * r1.upper, rel=1e-6)
    assert r2.lower <= r2.upper


# --- API ------------------------------------------------------------------------------------
def test_api_and_errors():
    M = np.array([[2.0, 2.0], [-1.0, -1.0]])
    s = BlockStructure([ComplexScalar("a"), ComplexScalar("b")])
    d = mu(M, s).to_dict()
    import json

    json.dumps(d)
    assert mu_upper_bound(M, s).lower == 0.0
    assert mu_lower_bound(M, s).lower == pytest.approx(3.0)
    with pytest.raises(ValueError, match="shape"):
        mu(np.ones((3, 3)), s)
    with pytest.raises(ValueError, match="NaN"):
        mu(np.array([[np.nan, 0], [0, 0]]), s)
    with pytest.raises(TypeError, match="BlockStructure"):
        mu(M, [1, 2])
    with pytest.raises(ValueError, match="tol"):
        mu(M, s, tol=-1)
    assert not verify_upper(M, s, np.eye(2), None, 2.9)
    assert not verify_lower(M, s, np.diag([0.1, 0.1]))
    z = mu(np.zeros((2, 2)), s)
    assert z.upper == 0 and z.lower == 0


def test_warm_start_reuses_scalings():
    rng = np.random.default_rng(8)
    M = _cplx(rng, 6, 6)
    s = _mixed(6, 3)
    r0 = mu(M, s)
    r1 = mu(M + 1e-4 * _cplx(rng, 6, 6), s, warm_start=r0.warm)
    assert r1.lower <= r1.upper and r1.verified_upper
    assert r1.upper == pytest.approx(r0.upper, rel=1e-3)


# --- rank-one M: closed-form mixed mu (both bounds exact) ----------------------------------
@pytest.mark.parametrize("seed, n, n_real", [(0, 5, 3), (3, 6, 2)])
def test_rank_one_mixed_mu_closed_form(seed, n, n_real):
    from test_lower_bound import _rank_one

    M, s, ref = _rank_one(seed, n, n_real)
    r = mu(M, s, tol=1e-7)
    _check(r, M, s)
    assert r.upper == pytest.approx(ref, rel=1e-7) and r.lower == pytest.approx(ref, rel=1e-7)
