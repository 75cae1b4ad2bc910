"""Tests of the lower-bound stages against closed forms (rank-one M, single blocks)."""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from mulft import BlockStructure, ComplexScalar, RealScalar
from mulft.bounds.certificates import verify_lower
from mulft.bounds.lower import power_iteration
from mulft.bounds.lower_local import local_lower_polish


def rank_one_mu(z, n_real):
    """Closed-form mixed mu of a rank-one M = a b^H with 1x1 blocks (real ones first).

    Chen, Fan & Nett (IEEE TAC 39(5), 1994) / Young (1993): with ``z_i = a_i conj(b_i) = M_ii``,
    ``mu = inf_x sum_real |Re z_i + x Im z_i| + sqrt(1 + x^2) sum_complex |z_i|`` (convex in x).
    """
    zr, zc = z[:n_real], z[n_real:]

    def f(x):
        x = np.asarray(x, float)[..., None]
        return (np.sum(np.abs(zr.real + x * zr.imag), axis=-1)
                + np.sqrt(1 + x[..., 0] ** 2) * np.sum(np.abs(zc)))

    xs = np.linspace(-100, 100, 40001)
    x0 = xs[np.argmin(f(xs))]
    res = minimize_scalar(lambda x: float(f(x)), bounds=(x0 - 0.01, x0 + 0.01), method="bounded",
                          options={"xatol": 1e-12})
    return min(float(res.fun), float(f(x0)))


def _rank_one(seed, n, n_real):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    b = rng.standard_normal(n) + 1j * rng.standard_normal(n)
    M = np.outer(a, b.conj())
    s = BlockStructure([RealScalar(f"r{i}") for i in range(n_real)]
                       + [ComplexScalar(f"c{i}") for i in range(n - n_real)])
    return M, s, rank_one_mu(np.diag(M), n_real)


def test_closed_form_checker_on_skogestad_postlethwaite_8_5():
    # M = [[2, 2], [-1, -1]] = a b^H, z = (2, -1): mu = 3 for two real or two complex scalars
    assert rank_one_mu(np.array([2.0, -1.0], complex), 2) == pytest.approx(3.0, rel=1e-10)
    assert rank_one_mu(np.array([2.0, -1.0], complex), 0) == pytest.approx(3.0, rel=1e-10)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_local_ascent_reaches_rank_one_closed_form_from_random_starts(seed):
    M, s, ref = _rank_one(seed, 5, 3)
    gen = np.random.default_rng(100 + seed)
    best = 0.0
    for _ in range(3):
        lb, d = local_lower_polish(M, s, Q=s.sample(gen))
        if d is not None:
            assert verify_lower(M, s, d, lb) and lb <= ref * (1 + 1e-9)
            best = max(best, lb)
    assert best == pytest.approx(ref, rel=1e-7)


def test_local_ascent_never_lowers_a_verified_start():
    M, s, ref = _rank_one(7, 6, 3)
    lb0, d0, _ = power_iteration(M, s, rng=0)
    if d0 is None:  # use any verified point: the closed-form one is not needed here
        pytest.skip("power iteration found no start")
    lb, d = local_lower_polish(M, s, d0)
    assert lb >= lb0 and verify_lower(M, s, d, lb) and lb <= ref * (1 + 1e-9)


def test_local_ascent_input_errors():
    s = BlockStructure([RealScalar("a"), ComplexScalar("b")])
    M = np.eye(2)
    with pytest.raises(ValueError, match="exactly one"):
        local_lower_polish(M, s)
    with pytest.raises(ValueError, match="shape"):
        local_lower_polish(M, s, np.eye(3))
    assert local_lower_polish(M, s, np.zeros((2, 2))) == (0.0, None)
