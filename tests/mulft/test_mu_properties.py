"""Property tests: lower <= upper on many random cases, both certificates re-checked in plain numpy.

The checks here do not call the package's verifiers: the D-G inequality, the commutant structure
of the scalings, ``det(I - M delta) = 0`` and the block structure / norms of ``delta`` are
recomputed from the raw matrices with numpy alone.

* default run: 200 random structures (1-4 blocks of all kinds, 1-2 rows each, real or
  complex M) with fast settings (``tol=10``: every stage stops as soon as the bounds are within a
  factor 11, which leaves the power-iteration lower bound and the Osborne / D-G upper bound);
* ``slow``: two thousand cases at the default settings (full LMI and lower-bound refinement).
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mulft import BlockStructure, ComplexFull, ComplexScalar, RealScalar
from mulft.mu import mu


def _structure(kinds, sizes):
    blocks = []
    for i, (k, n) in enumerate(zip(kinds, sizes)):
        if k == "r":
            blocks.append(RealScalar(f"b{i}", n))
        elif k == "c":
            blocks.append(ComplexScalar(f"b{i}", n))
        else:
            blocks.append(ComplexFull(f"b{i}", n, 1 + (i % 2)))
    return BlockStructure(blocks)


def _block_slices(s):
    return [(b, s.row_slice(i), s.col_slice(i)) for i, b in enumerate(s.blocks)]


def check_upper_certificate(M, s, D_r, D_c, G, beta):
    """Plain-numpy check of ``beta^2 D_r - M^H D_c M - j(G M - M^H G^H) >= 0`` with structured D, G."""
    nw, nz = s.shape
    assert D_r.shape == (nw, nw) and D_c.shape == (nz, nz) and G.shape == (nw, nz)
    scale = max(np.abs(D_r).max(), 1e-300)
    # D_r positive definite and Hermitian, D_c Hermitian
    assert np.abs(D_r - D_r.conj().T).max() <= 1e-12 * scale
    assert np.abs(D_c - D_c.conj().T).max() <= 1e-12 * scale
    assert np.linalg.eigvalsh(0.5 * (D_r + D_r.conj().T))[0] > 0
    # commutant: zero off the diagonal blocks; equal blocks on scalars; d*I on full blocks
    mask_r = np.zeros((nw, nw), bool)
    mask_c = np.zeros((nz, nz), bool)
    mask_g = np.zeros((nw, nz), bool)
    for b, rs, cs in _block_slices(s):
        mask_r[rs, rs] = True
        mask_c[cs, cs] = True
        if b.kind == "full":
            d = D_r[rs, rs][0, 0]
            assert np.abs(D_r[rs, rs] - d * np.eye(b.rows)).max() <= 1e-12 * scale
            assert np.abs(D_c[cs, cs] - d * np.eye(b.cols)).max() <= 1e-12 * scale
        else:
            assert np.abs(D_r[rs, rs] - D_c[cs, cs]).max() <= 1e-12 * scale
        if b.kind == "real":
            mask_g[rs, cs] = True
            gb = G[rs, cs]
            assert np.abs(gb - gb.conj().T).max() <= 1e-12 * max(np.abs(G).max(), scale)
    assert not np.any(D_r[~mask_r]) and not np.any(D_c[~mask_c]) and not np.any(G[~mask_g])
    # the inequality, by a Cholesky factorisation
    GM = G @ M
    X = beta**2 * D_r - M.conj().T @ D_c @ M - 1j * (GM - GM.conj().T)
    np.linalg.cholesky(0.5 * (X + X.conj().T))  # raises LinAlgError when not positive definite


def check_lower_certificate(M, s, delta, lower):
    """Plain-numpy check: delta structured, max block norm = 1/lower, I - M delta singular."""
    nw, nz = s.shape
    assert delta.shape == (nw, nz)
    mask = np.zeros((nw, nz), bool)
    norms = []
    for b, rs, cs in _block_slices(s):
        mask[rs, cs] = True
        blk = delta[rs, cs]
        if b.kind == "full":
            norms.append(np.linalg.norm(blk, 2))
            continue
        d = blk[0, 0]
        assert np.abs(blk - d * np.eye(b.rows)).max() <= 1e-14 * max(abs(d), 1e-300)
        if b.kind == "real":
            assert abs(d.imag) <= 1e-14 * max(abs(d), 1e-300)
        norms.append(abs(d))
    assert not np.any(delta[~mask])
    assert max(norms) == pytest.approx(1.0 / lower, rel=1e-9)
    smin = np.linalg.svd(np.eye(nz) - M @ delta, compute_uv=False)[-1]
    assert smin <= 1e-9 * (1 + np.linalg.norm(M, 2) * max(norms))


def _check_case(kinds, sizes, seed, real_m, **kw):
    s = _structure(kinds, sizes)
    rng = np.random.default_rng(seed)
    shape = s.shape[::-1]
    M = rng.standard_normal(shape) if real_m else rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
    r = mu(M, s, **kw)
    M = np.asarray(M, complex)
    assert 0.0 <= r.lower <= r.upper <= np.linalg.norm(M, 2) * (1 + 1e-8)
    if r.D is not None:
        check_upper_certificate(M, s, r.D, r.D_c, r.G, r.upper)
    else:  # closed form without scalings: one repeated real scalar, max |real eigenvalue|
        assert len(s) == 1 and s.blocks[0].kind == "real"
        lam = np.linalg.eigvals(M)
        real = lam[np.abs(lam.imag) <= 1e-7 * max(np.abs(lam).max(), 1e-300)]
        assert r.upper >= (np.abs(real).max() if real.size else 0.0)
    if r.lower > 0:
        check_lower_certificate(M, s, r.delta, r.lower)
    return r


_cases = dict(
    kinds=st.lists(st.sampled_from(["r", "c", "f"]), min_size=1, max_size=4),
    sizes=st.lists(st.integers(1, 2), min_size=4, max_size=4),
    seed=st.integers(0, 2**31 - 1),
    real_m=st.booleans(),
)


@settings(max_examples=200, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(**_cases)
def test_lower_le_upper_many_random_cases_fast_settings(kinds, sizes, seed, real_m):
    _check_case(kinds, sizes, seed, real_m, tol=10.0, restarts=0)


@pytest.mark.slow
@settings(max_examples=2000, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(**_cases)
def test_lower_le_upper_thousands_of_cases_full_settings(kinds, sizes, seed, real_m):
    _check_case(kinds, sizes, seed, real_m)


def test_plain_numpy_checkers_reject_bad_certificates():
    # the checkers above are themselves tested: a bound below mu and a non-singular delta fail
    M = np.array([[2.0, 2.0], [-1.0, -1.0]], complex)  # S&P Example 8.5, mu = 3 for two scalars
    s = BlockStructure([ComplexScalar("a"), ComplexScalar("b")])
    D = np.diag([1.0, 2.0]).astype(complex)  # the optimal scaling of this rank-one M
    check_upper_certificate(M, s, D, D, np.zeros((2, 2)), 3.0 * (1 + 1e-9))
    with pytest.raises(np.linalg.LinAlgError):
        check_upper_certificate(M, s, D, D, np.zeros((2, 2)), 2.99)
    delta = np.diag([1 / 3, -1 / 3]).astype(complex)  # det(I - M delta) = 1 + d2 - 2 d1 = 0
    check_lower_certificate(M, s, delta, 3.0)
    with pytest.raises(AssertionError):
        check_lower_certificate(M, s, 0.9 * delta, 3.0 / 0.9)
