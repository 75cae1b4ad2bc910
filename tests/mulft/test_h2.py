"""H2 norm and matched filter: Gramian vs FFT of h, Papoulis' peak vs simulation and random inputs."""

import numpy as np
import pytest
from scipy import signal

from mulft.h2 import controllability_gramian, h2_norm, impulse_response, matched_filter, simulate_lti


def two_mode_system():
    """Two lightly damped modes (1.0 and 3.2 rad/s), force input, displacement + velocity output."""
    w, z = np.array([1.0, 3.2]), np.array([0.05, 0.03])
    a = np.zeros((4, 4))
    a[:2, 2:] = np.eye(2)
    a[2:, :2] = -np.diag(w**2)
    a[2:, 2:] = -np.diag(2 * z * w)
    b = np.array([[0.0], [0.0], [1.0], [0.7]])
    c = np.array([[1.0, -0.5, 0.2, 0.0]])
    return a, b, c


def test_gramian_solves_lyapunov():
    a, b, _ = two_mode_system()
    p = controllability_gramian(a, b)
    assert np.allclose(a @ p + p @ a.T + b @ b.T, 0, atol=1e-10)
    assert np.all(np.linalg.eigvalsh(p) > -1e-12)


def test_h2_gramian_vs_fft_of_impulse_response():
    a, b, c = two_mode_system()
    h2 = h2_norm(a, b, c)
    # independent: impulse response from scipy.signal, its FFT, Parseval (1/2pi) int |H|^2 dw
    dt, n = 0.02, 2**15
    t = np.arange(n) * dt
    _, h = signal.impulse((a, b, c, np.zeros((1, 1))), T=t)
    H = np.fft.rfft(h) * dt
    w = 2 * np.pi * np.fft.rfftfreq(n, dt)
    h2_fft = np.sqrt(np.trapezoid(np.abs(H) ** 2, w) / np.pi)
    assert h2_fft == pytest.approx(h2, rel=2e-3)
    # and the time-domain energy of our own impulse response
    hh = impulse_response(a, b, c, t)[:, 0, 0]
    assert np.allclose(hh, h, atol=1e-9 * np.abs(h).max())


def test_matched_filter_peak_and_random_inputs():
    a, b, c = two_mode_system()
    E, t0, dt = 2.5, 150.0, 0.02
    mf = matched_filter(a, b, c, E, t0, dt)
    assert mf.peak_predicted == pytest.approx(np.sqrt(E) * h2_norm(a, b, c))
    assert mf.peak_simulated == pytest.approx(mf.peak_predicted, rel=5e-3)
    assert np.trapezoid(mf.input**2, mf.t_s) == pytest.approx(E, rel=1e-3)
    # independent responses (FFT convolution with scipy's impulse response) of random inputs
    # scaled to the same energy
    rng = np.random.default_rng(3)
    t = mf.t_s[: int(t0 / dt) + 1]
    _, h = signal.impulse((a, b, c, np.zeros((1, 1))), T=t)
    peaks = []
    for i in range(100):
        x = rng.standard_normal(t.size)
        if i % 2:  # smoother, band-limited random inputs near the modes
            x = np.convolve(x, np.hanning(200), mode="same")
        x *= np.sqrt(E / np.trapezoid(x * x, t))
        y = signal.fftconvolve(x, h)[: t.size] * dt
        peaks.append(np.abs(y).max())
    assert max(peaks) < mf.peak_predicted
    # a sinusoid at the first resonance of the same energy also stays below
    x = np.sin(1.0 * t)
    x *= np.sqrt(E / np.trapezoid(x * x, t))
    y, _ = simulate_lti(a, b, c, np.zeros((1, 1)), t, x)
    assert np.abs(y).max() < mf.peak_predicted


def test_simulate_matches_lsim():
    a, b, c = two_mode_system()
    t = np.linspace(0, 20, 2001)
    u = np.sin(0.7 * t) + (t > 3)
    y, _ = simulate_lti(a, b, c, np.zeros((1, 1)), t, u)
    _, y2, _ = signal.lsim((a, b, c, np.zeros((1, 1))), u, t)
    assert np.allclose(y[:, 0], y2, atol=1e-6 * np.abs(y2).max())


def test_bad_inputs():
    a, b, c = two_mode_system()
    with pytest.raises(ValueError, match="feedthrough"):
        h2_norm(a, b, c, [[1.0]])
    with pytest.raises(ValueError, match="not stable"):
        h2_norm(-a, b, c)
    with pytest.raises(ValueError, match="energy"):
        matched_filter(a, b, c, -1.0, 10.0, 0.1)


def test_matched_filter_dict_and_plot():
    import matplotlib

    matplotlib.use("Agg")
    a, b, c = two_mode_system()
    mf = matched_filter(a, b, c, 1.0, 60.0, 0.05)
    d = mf.to_dict()
    assert d["peak_predicted"] >= d["peak_simulated"] * (1 - 5e-3)
    assert len(mf.plot()) == 2
