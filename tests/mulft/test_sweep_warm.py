"""mu_sweep warm starts may only tighten: bounds do not depend on how the grid is chunked."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np

from mulft import BlockStructure, ComplexFull, ComplexScalar, RealScalar
from mulft.mu import mu
from mulft.sweep import mu_sweep

ST = BlockStructure([RealScalar("r1"), RealScalar("r2"), ComplexScalar("c"), ComplexFull("f", 2, 2)])


def _plant(seed):
    rng = np.random.default_rng(seed)
    n = 6
    a = rng.standard_normal((n, n))
    a -= (np.max(np.linalg.eigvals(a).real) + 0.3) * np.eye(n)
    b, c = rng.standard_normal((n, 5)), rng.standard_normal((5, n))
    return (a, b, c, 0.3 * rng.standard_normal((5, 5)), ST)


def test_warm_start_from_elsewhere_never_loosens_the_bound():
    """Warm scalings from another matrix (far-away frequency, other plant) are only a candidate."""
    tol = 1e-3
    rng = np.random.default_rng(7)
    for _ in range(2):
        m = rng.standard_normal((5, 5)) + 1j * rng.standard_normal((5, 5))
        other = rng.standard_normal((5, 5)) + 1j * rng.standard_normal((5, 5))
        bad = mu(10.0 * other, ST, tol=tol).warm
        # poison the scalings further: a wide dynamic range the LMI must climb out of
        bad = dict(bad, D_r=bad["D_r"] @ np.diag([1e3, 1e-3, 1.0, 1.0, 1.0]) @ bad["D_r"].conj().T)
        bad["D_c"] = bad["D_r"]
        fresh = mu(m, ST, tol=tol)
        warm = mu(m, ST, tol=tol, warm_start=bad)
        assert warm.upper <= fresh.upper * (1 + tol) + 1e-12
        assert warm.lower <= warm.upper


def test_sweep_bounds_do_not_depend_on_chunking():
    tol = 1e-3
    plant = _plant(0)
    w = np.linspace(0.0, 2.0, 5)
    serial = mu_sweep(plant, w, tol=tol, progress=False, refine=False)
    with ThreadPoolExecutor(2) as ex:  # one point per chunk: every point starts fresh
        chunked = mu_sweep(plant, w, tol=tol, progress=False, refine=False, executor=ex, n_chunks=len(w))
    np.testing.assert_allclose(serial.upper, chunked.upper, rtol=2 * tol)
    assert np.all(serial.lower <= serial.upper) and np.all(chunked.lower <= chunked.upper)
