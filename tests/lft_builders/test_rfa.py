"""Roger RFA: exact recovery of rational data, Jones' C(k) (exactly rational), errors, bad input."""

import json

import matplotlib
import numpy as np
import pytest

from lft_builders.aero.table import GAFTable
from lft_builders.aero.rfa import fit_roger, karpel_lags
from lft_builders.structure.typical_section import TypicalSection

matplotlib.use("Agg")
K = np.linspace(0.0, 2.0, 31)


def _rational(k, A, betas):
    p = 1j * k[:, None, None]
    out = A[0] + p * A[1] + p**2 * A[2]
    for i, b in enumerate(betas):
        out = out + p / (p + b) * A[3 + i]
    return out


def test_recovers_known_coefficients():
    rng = np.random.default_rng(0)
    betas = [0.1, 0.6]
    A = rng.standard_normal((5, 3, 3))
    t = GAFTable(K, _rational(K, A, betas), b_ref=1.5)
    r = fit_roger(t, betas=betas)
    np.testing.assert_allclose(r.coefficients[0], A, atol=1e-9)
    assert r.overall_error < 1e-12 and r.b_ref == 1.5
    np.testing.assert_allclose(r.evaluate(0.37), _rational(np.array([0.37]), A, betas)[0], atol=1e-9)
    r2 = fit_roger(t, betas=betas, match_k0=False)
    np.testing.assert_allclose(r2.A0, A[0], atol=1e-9)


def test_jones_section_is_exactly_rational():
    t = TypicalSection.hodges_pierce().gaf_table(K, theodorsen="jones")
    r = fit_roger(t, betas=[0.0455, 0.3])
    assert r.overall_error < 1e-12 and np.all(r.element_error < 1e-10)


def test_automatic_lags_on_exact_theodorsen():
    t = TypicalSection.hodges_pierce().gaf_table(K, theodorsen="exact")
    auto = fit_roger(t, n_lags=4)
    fixed = fit_roger(t, betas=karpel_lags(4, K[-1]))
    assert auto.options["optimized"] and auto.overall_error < 1e-3
    assert auto.overall_error <= fixed.overall_error
    np.testing.assert_allclose(auto.A0, t.Q[0, 0].real, atol=1e-14)  # exact match at k = 0
    d = json.loads(json.dumps(auto.to_dict()))
    assert d["kind"] == "roger_rfa" and len(d["betas"]) == 4
    auto.plot(t, element=(1, 1))


def test_drop_a2_and_extrapolated_k0():
    t = TypicalSection.hodges_pierce().gaf_table(K[1:], theodorsen="jones")
    r = fit_roger(t, betas=[0.0455, 0.3], drop_a2=True)
    assert np.all(r.A2 == 0) and "extrapolated" in r.options["k0_note"]


def test_multi_mach_common_lags():
    ts = TypicalSection.hodges_pierce()
    machs = [0.0, 0.5]
    Q = np.stack([ts.gaf_table(K, mach=m or None).Q[0] for m in machs])
    t = GAFTable(K, Q, 1.0, machs)
    r = fit_roger(t, n_lags=3)
    assert r.coefficients.shape == (2, 6, 2, 2) and r.A0.shape == (2, 2, 2)
    mid = r.at_mach(0.25)
    np.testing.assert_allclose(mid.coefficients[0], 0.5 * (r.coefficients[0] + r.coefficients[1]))
    np.testing.assert_allclose(r.evaluate(0.3, mach=0.5), r.at_mach(0.5).evaluate(0.3))
    with pytest.raises(ValueError, match="outside"):
        r.at_mach(0.9)
    with pytest.raises(ValueError, match="give mach"):
        r.evaluate(0.3)
    r1 = fit_roger(t, n_lags=3, mach=[0.2])
    assert r1.mach.tolist() == [0.2]


def test_bad_input():
    t = TypicalSection.hodges_pierce().gaf_table(K)
    with pytest.raises(ValueError, match="> 0"):
        fit_roger(t, betas=[-0.1, 0.2])
    with pytest.raises(ValueError, match="distinct"):
        fit_roger(t, betas=[0.2, 0.2])
    with pytest.raises(ValueError, match="unknowns"):
        fit_roger(GAFTable(K[:3], t.Q[:, :3], 1.0), betas=[0.1, 0.2, 0.3, 0.4, 0.5])
    with pytest.raises(TypeError, match="GAFTable"):
        fit_roger(np.ones((3, 2, 2)))
    with pytest.raises(ValueError, match="weights"):
        fit_roger(t, betas=[0.1], weights=np.ones(3))


def test_automatic_lags_are_ordered_and_spread():
    """Optimised lags stay ordered, >= 1.5x apart and inside [1e-3, 3] k_max; fit no worse than Karpel's."""
    ts = TypicalSection.hodges_pierce()
    machs = [0.0, 0.5]
    Q = np.stack([ts.gaf_table(K, theodorsen="exact", mach=m or None).Q[0] for m in machs])
    t = GAFTable(K, Q, 1.0, machs)
    for n in (2, 3, 4):
        r = fit_roger(t, n_lags=n)
        b = r.betas
        assert np.all(b[1:] >= 1.5 * b[:-1] * (1 - 1e-9))
        assert b[0] >= 1e-3 * K[-1] and b[-1] <= 3.0 * K[-1] * (1 + 1e-9)
        karpel = fit_roger(t, betas=karpel_lags(n, K[-1]))
        assert r.overall_error <= karpel.overall_error * 1.05
