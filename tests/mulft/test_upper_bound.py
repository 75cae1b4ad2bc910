"""Tests of the staged upper bound: stage selection, the LMI stop rule, robustness of the descent."""

import numpy as np
import pytest

from mulft import BlockStructure, ComplexScalar, RealScalar
from mulft.bounds.certificates import verify_upper
from mulft.mu import mu
from mulft.bounds.upper import lmi_is_large, upper_bound_stages


def _cplx(rng, *shape):
    return rng.standard_normal(shape) + 1j * rng.standard_normal(shape)


def test_small_lmi_skips_descent_and_matches_clarabel():
    # 1x1 blocks: straight to the barrier Dinkelbach iteration; the optimum agrees with the
    # Dinkelbach iteration solved by Clarabel (an independent conic solver) to 1e-7
    rng = np.random.default_rng(4)
    s = BlockStructure([RealScalar(f"r{i}") for i in range(3)] + [ComplexScalar(f"c{i}") for i in range(3)])
    M = _cplx(rng, 6, 6)
    r = mu(M, s, lower=False)
    assert "upper_descent" not in r.timings and r.info["upper_stage"] == "lmi"
    ref = mu(M, s, lower=False, solver="clarabel")
    assert r.upper <= ref.upper * (1 + 1e-7) and r.upper >= ref.upper * (1 - 1e-7)
    assert verify_upper(M, s, r.D, r.G, r.upper)


def test_large_repeated_block_lmi_stops_on_small_gain_within_tol():
    # one 6x repeated real block: large LMI (75 parameters for 8 rows), descent warm start, the
    # Dinkelbach iteration stops once a step gains < tol; the bound stays within tol of the
    # optimum computed by Clarabel
    rng = np.random.default_rng(12)
    s = BlockStructure([RealScalar("q", 6), RealScalar("r"), ComplexScalar("c")])
    assert lmi_is_large(s)
    M = _cplx(rng, 8, 8)
    tol = 1e-4
    r = mu(M, s, lower=False, tol=tol)
    assert r.info["upper_stage"] in ("lmi", "descent") and "upper_descent" in r.timings
    assert r.info["lmi_stop"] in ("small_gain", "converged", "no_progress")
    ref = mu(M, s, lower=False, solver="clarabel")
    assert ref.upper * (1 - 1e-7) <= r.upper <= ref.upper * (1 + tol)
    assert verify_upper(M, s, r.D, r.G, r.upper)


def test_descent_never_hands_a_singular_start_to_the_lmi():
    # regression: here the descent drives a 1x1 D to zero (a degenerate, uncertified point);
    # the LMI used to start from it and raise LinAlgError out of mu
    M = np.array([[0.28759221, -0.87727413, -1.25339153, -0.31171564],
                  [1.61787922, -0.97282597, -0.50402738, -0.30583478],
                  [-0.87704933, -0.41530464, 0.70874727, 1.25995048],
                  [-0.07269395, -1.38986557, -0.57481635, -1.08363784]])
    s = BlockStructure([RealScalar("q", 2), RealScalar("r0"), RealScalar("r1")])
    ref = mu(M, s, lower=False, solver="clarabel").upper
    for descent in (True, False):
        out = upper_bound_stages(M.astype(complex), s, descent=descent)
        assert out["status"] == "ok" and out["beta"] == pytest.approx(ref, rel=1e-6)
    fast = upper_bound_stages(M.astype(complex), s, lmi=False)
    assert fast["method"] == "descent" and fast["beta"] <= ref * (1 + 1e-5)
    r = mu(M, s)
    assert r.verified_upper and r.lower <= r.upper


def test_cheap_upper_is_osborne_without_descent():
    rng = np.random.default_rng(5)
    s = BlockStructure([RealScalar("q", 5), ComplexScalar("c")])
    r = mu(_cplx(rng, 6, 6), s, upper=False)
    assert "upper_descent" not in r.timings and "upper_lmi" not in r.timings
    assert r.info["lmi_stop"] == "skipped" and r.lower <= r.upper
