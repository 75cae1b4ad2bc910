"""mu_sweep: closed forms for single full blocks, executor equivalence, grid, refinement."""

import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from mulft import UncertainStateSpace
from mulft.blocks import BlockStructure, ComplexFull
from mulft.plant import default_frequency_grid, plant_freqresp
from mulft.sweep import mu_sweep


def _resonance(zeta=0.05):
    # M(s) = 1 / (s^2 + 2 zeta s + 1) seen by one 1x1 full complex block
    a = np.array([[0.0, 1.0], [-1.0, -2 * zeta]])
    st = BlockStructure([ComplexFull("d", 1, 1)])
    return (a, np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 1)), st)


def test_single_full_block_equals_gain_and_peak_refined():
    zeta = 0.05
    plant = _resonance(zeta)
    w = np.linspace(0, 3, 31)
    sw = mu_sweep(plant, w, progress=False)
    # closed form: mu of a 1x1 full block is |M(jw)|
    ref = 1 / np.abs(-sw.omega**2 + 2j * zeta * sw.omega + 1)
    np.testing.assert_allclose(sw.upper, ref, rtol=1e-6)
    np.testing.assert_allclose(sw.lower, ref, rtol=1e-6)
    # refined peak: closed form 1 / (2 zeta sqrt(1 - zeta^2)) at sqrt(1 - 2 zeta^2)
    assert sw.peak_upper == pytest.approx(1 / (2 * zeta * np.sqrt(1 - zeta**2)), rel=1e-5)
    assert sw.peak_omega == pytest.approx(np.sqrt(1 - 2 * zeta**2), rel=1e-3)
    assert 0.0 in sw.omega
    json.dumps(sw.to_dict())


def test_executor_matches_serial():
    plant = _resonance(0.1)
    w = np.linspace(0, 2, 17)
    s1 = mu_sweep(plant, w, progress=False, refine=False)
    with ThreadPoolExecutor(2) as ex:
        s2 = mu_sweep(plant, w, progress=False, refine=False, executor=ex)
    np.testing.assert_allclose(s2.upper, s1.upper, rtol=1e-9)
    np.testing.assert_array_equal(s2.omega, s1.omega)


def test_freqresp_matches_direct_and_uncertain_statespace():
    rng = np.random.default_rng(0)
    nx, n = 5, 3
    a = rng.standard_normal((nx, nx)) - 3 * np.eye(nx)
    b, c, d = rng.standard_normal((nx, n)), rng.standard_normal((n, nx)), rng.standard_normal((n, n))
    w = np.array([0.0, 0.3, 2.0, 10.0])
    got = plant_freqresp(a, b, c, d, w)
    for k, wk in enumerate(w):
        ref = d + c @ np.linalg.inv(1j * wk * np.eye(nx) - a) @ b
        np.testing.assert_allclose(got[k], ref, rtol=1e-12, atol=1e-12)
    st = BlockStructure([ComplexFull("f", n, n)])
    sys = UncertainStateSpace.from_plant(a, b, np.zeros((nx, 0)), c, d, np.zeros((n, 0)),
                                         np.zeros((0, nx)), np.zeros((0, n)), np.zeros((0, 0)), st)
    np.testing.assert_allclose(sys.freqresp(w), got, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(plant_freqresp(a, b, c, d, [np.inf])[0], d)


def test_default_grid_has_dc_and_clusters_at_light_poles():
    a = np.array([[0.0, 1.0], [-100.0, -0.02]])  # wn = 10, zeta = 1e-3
    g = default_frequency_grid(a)
    assert g[0] == 0.0
    assert np.sum(np.abs(g - 10) < 0.05) >= 10
    assert g.max() >= 100 and g[1] <= 1.0


def test_plot_and_bad_input():
    import matplotlib

    matplotlib.use("Agg")
    sw = mu_sweep(_resonance(), np.linspace(0, 2, 5), progress=False, refine=False)
    assert sw.plot() is not None
    with pytest.raises(ValueError, match="omega"):
        mu_sweep(_resonance(), [-1.0, 1.0], progress=False)
    with pytest.raises(TypeError):
        mu_sweep(np.eye(2), progress=False)
