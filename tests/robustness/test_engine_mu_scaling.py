"""mu on badly scaled matrices: exact values, homogeneity, certificates checked on the caller's M.

Reference: for two complex scalar blocks the D-scaled upper bound is exact (Packard & Doyle, "The
complex structured singular value", Automatica 29(1), 1993, section 9.2 -- D scaling is exact for
up to three complex blocks). ``M = [[1, 1e8], [1e-8, 1]]`` scaled by ``D = diag(1e-8, 1)`` is
``[[1, 1], [1, 1]]`` with ``sigma_max = 2``, and ``delta = diag(1/2, 1/2)`` makes
``det(I - M delta) = 1 - 1/2 - 1/2 + (1 - 1) / 4 = 0``: mu(M) = 2 exactly.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as hs

from mulft.blocks import BlockStructure, ComplexScalar, RealScalar
from mulft.mu import mu

S2 = BlockStructure([ComplexScalar("a"), ComplexScalar("b")])
M2 = np.array([[1.0, 1e8], [1e-8, 1.0]])
MU_EXACT = 2.0


def _exact_mu_two_complex(M):
    """Independent value for two complex scalars: min over d of sigma_max(diag(d,1) M diag(1/d,1))."""
    # |m12| d-scaling: sigma_max of [[m11, m12/t], [m21 t, m22]] is minimised at t = sqrt(|m12/m21|)
    t = np.sqrt(abs(M[0, 1] / M[1, 0]))
    return float(np.linalg.svd(np.array([[M[0, 0], M[0, 1] / t], [M[1, 0] * t, M[1, 1]]]),
                               compute_uv=False)[0])


def _check_upper_plain(M, D_r, D_c, G, beta):
    """Plain-numpy upper certificate: the inequality times 2^(-2e-f) (exact powers of two)."""
    e = np.frexp(np.abs(M).max())[1]
    f = np.frexp(max(np.abs(D_r).max(), np.abs(D_c).max()))[1]
    Mn = np.ldexp(M.real, -e) + 1j * np.ldexp(M.imag, -e)
    bn = np.ldexp(beta, -e)
    Dr, Dc = D_r / 2.0**f, D_c / 2.0**f
    A = Mn.conj().T @ Dc @ Mn
    if G is not None:
        Gn = (np.ldexp(G.real, -e - f) + 1j * np.ldexp(G.imag, -e - f))
        A = A + 1j * (Gn @ Mn - Mn.conj().T @ Gn.conj().T)
    X = bn**2 * Dr - A
    np.linalg.cholesky(0.5 * (X + X.conj().T))  # raises when not positive definite
    assert np.allclose(D_r, np.diag(np.diag(D_r))) and np.all(np.diag(D_r).real > 0)


def _check_lower_plain(M, delta, lower):
    d = np.diag(delta)
    assert np.allclose(delta, np.diag(d))
    assert np.allclose(np.abs(d), 1 / lower, rtol=1e-9)
    s = np.linalg.svd(np.eye(2) - M @ delta, compute_uv=False)
    assert s[-1] <= 1e-9 * s[0]


def test_independent_reference_value():
    assert _exact_mu_two_complex(M2) == pytest.approx(MU_EXACT, rel=1e-15)
    assert abs(np.linalg.det(np.eye(2) - M2 @ np.diag([0.5, 0.5]))) < 1e-15


@pytest.mark.parametrize("c", [1.0, 1e154, 1e-200, 1e150, 1e-150, -3e100])
def test_badly_scaled_matrix(c):
    M = M2 * c
    r = mu(M, S2)
    ref = MU_EXACT * abs(c)
    assert r.lower <= r.upper
    assert r.converged and r.status == "ok"
    assert r.upper == pytest.approx(ref, rel=1e-6) and r.lower == pytest.approx(ref, rel=1e-9)
    assert r.lower <= ref * (1 + 1e-12) and r.upper >= ref * (1 - 1e-12)
    assert r.verified_upper and r.verified_lower
    _check_upper_plain(M, r.D, r.D_c, r.G, r.upper)
    _check_lower_plain(M, r.delta, r.lower)


def test_power_of_two_scaling_is_bit_exact():
    rng = np.random.default_rng(3)
    st = BlockStructure([ComplexScalar("p"), ComplexScalar("q"), ComplexScalar("r")])
    M = rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3))
    r0 = mu(M, st)
    for k in (-480, -7, 301):
        r = mu(np.ldexp(M.real, k) + 1j * np.ldexp(M.imag, k), st)
        assert r.upper == np.ldexp(r0.upper, k) and r.lower == np.ldexp(r0.lower, k)
        assert r.verified_upper == r0.verified_upper and r.status == r0.status


@pytest.mark.parametrize("k", [1000, -1000])
def test_extreme_scale_with_a_real_block_keeps_d_and_g_in_range(k):
    """Near the ends of the float64 range the (D, G) pair is rescaled together: still verified."""
    rng = np.random.default_rng(3)
    st = BlockStructure([RealScalar("a"), ComplexScalar("b")])
    M = rng.standard_normal((2, 2)) + 1j * rng.standard_normal((2, 2))
    r0 = mu(M, st)
    r = mu(np.ldexp(M.real, k) + 1j * np.ldexp(M.imag, k), st)
    assert np.any(r0.G != 0) and np.all(np.isfinite(r.G)) and np.all(np.isfinite(r.D))
    assert r.upper == np.ldexp(r0.upper, k) and r.lower == np.ldexp(r0.lower, k)
    assert r.verified_upper and r.verified_lower and r.status == "ok"


def test_perturbation_beyond_float64_is_not_a_certificate():
    """mu(M) ~ 2e-310: delta = 1/mu overflows, so no lower bound is claimed (0, flagged)."""
    r = mu(M2 * 1e-310, S2)
    assert r.lower == 0.0 and r.delta is None and not r.verified_lower
    assert r.info["lower_unrepresentable"] and r.status == "not converged" and r.verified_upper


@settings(max_examples=10, deadline=None, derandomize=True)
@given(hs.floats(min_value=-150.0, max_value=150.0), hs.sampled_from([1.0, -1.0, 1j]))
def test_bounds_scale_with_the_matrix(log10_scale, phase):
    """mu(cM) = |c| mu(M): both converged results lie in [mu, (1 + tol) mu], so they agree to tol."""
    c = phase * 10.0**log10_scale
    r = mu(M2 * c, S2, tol=1e-4)
    assert r.lower <= r.upper
    scale = abs(c)
    assert r.converged and r.verified_upper and r.verified_lower
    assert r.upper / scale == pytest.approx(MU_EXACT, rel=1e-4 + 1e-12)
    assert r.lower / scale == pytest.approx(MU_EXACT, rel=1e-4 + 1e-12)
    assert r.lower / scale <= MU_EXACT * (1 + 1e-12) <= r.upper / scale * (1 + 2e-12)


S3 = BlockStructure([ComplexScalar("p"), ComplexScalar("q", 2)])


@settings(max_examples=3, deadline=None, derandomize=True)
@given(hs.integers(0, 2**16), hs.floats(min_value=-150.0, max_value=150.0))
def test_random_matrix_bounds_scale(seed, log10_scale):
    """Random M (entries spread over 1e-6..1e6) and its scaling cM: the certified intervals overlap
    and, when both converged, agree to tol."""
    rng = np.random.default_rng(seed)
    M = (rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3))) * 10.0 ** rng.uniform(-6, 6, (3, 3))
    c = 10.0**log10_scale
    r0, r = mu(M, S3), mu(M * c, S3)
    assert r.lower <= r.upper and r0.lower <= r0.upper
    assert r.verified_upper
    up, lo = r.upper / c, r.lower / c
    assert lo <= r0.upper * (1 + 1e-12) and r0.lower <= up * (1 + 1e-12)
    if r.converged and r0.converged:
        assert up == pytest.approx(r0.upper, rel=2e-4)


def test_warm_start_round_trip_on_a_scaled_matrix():
    M = M2 * 1e154
    r = mu(M, S2)
    r2 = mu(M * (1 + 1e-3), S2, warm_start=r.warm)
    assert r2.converged and r2.upper == pytest.approx(MU_EXACT * 1e154 * (1 + 1e-3), rel=1e-6)
    assert r.info["balanced"] and isinstance(r.info["prescale_log2"], int)


def _gap_case():
    """A mixed real/complex case whose bounds do not meet at tol = 1e-4 (restarts=0: cheap)."""
    rng = np.random.default_rng(1)
    st = BlockStructure([RealScalar("a"), ComplexScalar("b"), RealScalar("c")])
    return rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3)), st


def _mu_gap(M, st, **kw):
    return mu(M, st, restarts=0, **kw)


def _lmi_case():
    """Three complex scalars: the Osborne bound is not tight, the D-G LMI / descent stage runs."""
    rng = np.random.default_rng(3)
    st = BlockStructure([ComplexScalar("p"), ComplexScalar("q"), ComplexScalar("r")])
    return rng.standard_normal((3, 3)) + 1j * rng.standard_normal((3, 3)), st


def test_status_says_not_converged():
    M, st = _gap_case()
    r = _mu_gap(M, st)
    assert not r.converged and r.status == "not converged"
    assert r.to_dict()["status"] == "not converged"
    ok = mu(M2, S2)
    assert ok.converged and ok.status == "ok"


def test_ipm_runtime_error_becomes_a_flagged_result(monkeypatch):
    import mulft.bounds.upper as upper

    def boom(*args, **kwargs):
        raise RuntimeError("simulated barrier failure")

    M, st = _lmi_case()
    monkeypatch.setattr(upper, "dinkelbach_ipm", boom)
    r = mu(M, st)  # Clarabel recovers: the failure is recorded, the bounds certified
    assert "RuntimeError: simulated barrier failure" in r.info["lmi_failure"]
    assert r.verified_upper and r.lower <= r.upper < np.inf
    monkeypatch.setattr(upper, "dinkelbach", boom)
    r = mu(M, st)  # both solvers fail: flagged status, the Osborne bound still certified
    assert r.status.startswith("solver_failed: RuntimeError: simulated barrier failure")
    assert r.verified_upper and r.lower <= r.upper < np.inf


def test_programming_error_in_a_solver_is_flagged_and_warned(monkeypatch):
    import mulft.bounds.upper as upper

    def bug(*args, **kwargs):
        raise TypeError("unexpected keyword")

    M, st = _lmi_case()
    monkeypatch.setattr(upper, "dinkelbach_ipm", bug)
    monkeypatch.setattr(upper, "dinkelbach", bug)
    with pytest.warns(RuntimeWarning, match="TypeError: unexpected keyword"):
        r = mu(M, st)
    assert "TypeError: unexpected keyword" in r.status and r.verified_upper


def test_descent_failure_is_flagged(monkeypatch):
    import mulft.bounds.upper as upper

    def boom(*args, **kwargs):
        raise RuntimeError("simulated descent failure")

    M, st = _lmi_case()
    monkeypatch.setattr(upper, "dg_descent", boom)
    r = mu(M, st, lmi=False)
    assert r.status == "descent_failed: RuntimeError: simulated descent failure"
    assert r.verified_upper and r.lower <= r.upper
