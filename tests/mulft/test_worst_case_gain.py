"""Certified worst-case gain: bound >= sampled gains, within 1 % of the verified worst set."""

import numpy as np
import pytest

from mulft import Parameter, UncertainStateSpace
from mulft.affine import affine_state_space
from mulft.worst_case_gain import worst_case_gain


def two_mode(values):
    """Two coupled modes, stiffness k of mode 2 and a damping ratio z uncertain (physical values)."""
    k, z = values["k"], values["z"]
    K = np.array([[1.0, 0.2], [0.2, k]])
    w = np.sqrt(np.array([1.0, 4.0]))
    C = np.diag(2 * z * w)
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-K, -C]])
    b = np.array([[0.0], [0.0], [1.0], [0.5]])
    c = np.array([[1.0, 1.0, 0.0, 0.0]])
    return np.block([[a, b], [c, np.zeros((1, 1))]])


PARS = [Parameter("k", 4.0, 3.6, 4.4), Parameter("z", 0.04, 0.02, 0.06)]


def hinf_dense(S, nx=4):
    """Peak gain on a dense grid plus golden refinement (independent of the tool)."""
    a, b, c, d = S[:nx, :nx], S[:nx, nx:], S[nx:, :nx], S[nx:, nx:]
    w = np.linspace(0.0, 4.0, 4001)
    H = np.abs(c @ np.linalg.solve(1j * w[:, None, None] * np.eye(nx) - a, b)[..., 0].T + d[0, 0])
    i = int(np.argmax(H[0]))
    lo, hi = w[max(i - 1, 0)], w[min(i + 1, w.size - 1)]
    for _ in range(60):
        m1, m2 = lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo)
        g1, g2 = (abs((c @ np.linalg.solve(1j * x * np.eye(nx) - a, b))[0, 0]) for x in (m1, m2))
        lo, hi = (m1, hi) if g2 > g1 else (lo, m2)
    return max(H[0].max(), abs((c @ np.linalg.solve(1j * lo * np.eye(nx) - a, b))[0, 0]))


@pytest.fixture(scope="module")
def result():
    sys = affine_state_space(two_mode, PARS, n_states=4)
    return sys, worst_case_gain(sys, rtol=0.01)


def test_bound_holds_and_is_tight(result):
    sys, r = result
    assert r.certified
    assert r.lower <= r.upper <= 1.01 * r.lower
    rng = np.random.default_rng(7)
    samples = [{"k": kk, "z": zz} for kk in (3.6, 4.4) for zz in (0.02, 0.06)]
    samples += [{"k": rng.uniform(3.6, 4.4), "z": rng.uniform(0.02, 0.06)} for _ in range(30)]
    gains = [hinf_dense(two_mode(v)) for v in samples]
    assert max(gains) <= r.upper
    # the verified worst set, re-checked by a plain frequency response of the physical model
    g_worst = hinf_dense(two_mode(r.worst_values))
    assert g_worst == pytest.approx(r.lower, rel=1e-6)
    assert max(gains) <= g_worst * (1 + 1e-6)


def test_affine_lft_reproduces_model(result):
    sys, _ = result
    assert sys.structure.names == ["k", "z"]
    v = {"k": 4.3, "z": 0.025}
    assert np.allclose(sys.lft.evaluate_physical(v), two_mode(v))


def test_result_dict_and_errors(result):
    _, r = result
    d = r.to_dict()
    assert d["certified"] and d["upper"] >= d["lower"]
    unstable = UncertainStateSpace.from_matrices(np.array([[1.0]]), np.array([[1.0]]),
                                                 np.array([[1.0]]))
    with pytest.raises(ValueError, match="unstable"):
        worst_case_gain(unstable)
    with pytest.raises(ValueError, match="not affine"):
        affine_state_space(lambda v: np.array([[-v["k"] ** 2]]), [Parameter("k", 1.0, 0.5, 1.5)],
                           n_states=1)


def test_plot(result):
    import matplotlib

    matplotlib.use("Agg")
    _, r = result
    ax = r.plot()
    assert len(ax.lines) == 3
