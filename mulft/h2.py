"""H2 norm, impulse response, linear simulation and the matched filter of an LTI system.

For a stable, strictly proper channel ``y = h * x`` with ``h(t) = C exp(A t) B``:

* ``||h||_2^2 = int_0^inf h(t)^2 dt = C P C^T`` with the controllability Gramian ``P``
  (``A P + P A^T + B B^T = 0``) ``= (1 / 2 pi) int_-inf^inf |H(j w)|^2 dw``;
* **matched filter** (Papoulis, "Maximum response with input energy constraints and the matched
  filter principle", IEEE Trans. Circuit Theory 17(2), 1970): among all inputs of energy
  ``E = int x^2 dt`` the largest output at a time ``t0`` is ``y(t0) = sqrt(E) ||h||_2``, reached by
  the time-reversed impulse response ``x_M(t) = sqrt(E) h(t0 - t) / ||h||_2`` (Cauchy-Schwarz).
  Used for worst-case gust loads by Pototzky, Zeiler & Perry (NASA TM-101573, 1989) and for a
  launch vehicle by Mastroddi et al. ("Linearized aeroelastic gust response analysis of a launch
  vehicle", J. Spacecraft and Rockets, Eqs. 21-25).

A channel with a direct feedthrough ``D != 0`` has an infinite H2 norm (an input of finite energy
concentrated near ``t0`` makes ``y(t0)`` as large as one likes): :func:`h2_norm` refuses it; pass the
channel through a band-limiting filter first.

Examples
--------
>>> import numpy as np
>>> a, b, c = np.array([[-2.0]]), np.array([[1.0]]), np.array([[3.0]])
>>> round(h2_norm(a, b, c), 6)          # 3 / sqrt(2 * 2)
1.5
>>> mf = matched_filter(a, b, c, energy=4.0, duration_s=10.0, dt_s=1e-3)
>>> round(mf.peak_predicted, 6), abs(mf.peak_simulated / mf.peak_predicted - 1) < 1e-4
(3.0, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = ["controllability_gramian", "h2_norm", "impulse_response", "simulate_lti",
           "MatchedFilter", "matched_filter"]


def _abcd(a, b, c, d=None):
    a = np.atleast_2d(np.asarray(a, dtype=float))
    nx = a.shape[0]
    if a.shape != (nx, nx):
        raise ValueError(f"A must be square, got shape {a.shape}")
    b = np.asarray(b, dtype=float).reshape(nx, -1)
    c = np.asarray(c, dtype=float)
    c = c.reshape(-1, nx) if c.size else np.zeros((0, nx))
    d = np.zeros((c.shape[0], b.shape[1])) if d is None else np.asarray(d, float).reshape(
        c.shape[0], b.shape[1])
    for n, x in (("A", a), ("B", b), ("C", c), ("D", d)):
        if not np.all(np.isfinite(x)):
            raise ValueError(f"{n} contains NaN or inf")
    return a, b, c, d


def _check_stable(a):
    ev = np.linalg.eigvals(a)
    if ev.size and np.max(ev.real) >= 0:
        raise ValueError(f"A is not stable (max Re eigenvalue {np.max(ev.real):.4g} >= 0): "
                         "the H2 norm is infinite")


def controllability_gramian(a, b) -> np.ndarray:
    """Controllability Gramian ``P`` of a stable system: ``A P + P A^T + B B^T = 0``.

    Parameters
    ----------
    a : (nx, nx) array
        State matrix (all eigenvalues in the open left half plane).
    b : (nx, nu) array
        Input matrix.

    Returns
    -------
    (nx, nx) ndarray, symmetric positive semidefinite.

    Raises
    ------
    ValueError
        ``A`` unstable or shapes inconsistent.

    Examples
    --------
    >>> float(controllability_gramian([[-1.0]], [[2.0]])[0, 0])
    2.0
    """
    a, b, _, _ = _abcd(a, b, np.zeros((0, np.shape(np.atleast_2d(a))[0])))
    _check_stable(a)
    p = sla.solve_continuous_lyapunov(a, -b @ b.T)
    return 0.5 * (p + p.T)


def h2_norm(a, b, c, d=None, *, per_output: bool = False):
    """H2 norm ``sqrt(trace(C P C^T))`` of a stable, strictly proper system (Gramian ``P``).

    Parameters
    ----------
    a, b, c : arrays
        State-space matrices (``nx x nx``, ``nx x nu``, ``ny x nx``).
    d : array, optional
        Feedthrough; must be zero (else the norm is infinite).
    per_output : bool
        Return the norm of each output row (``sqrt(diag(C P C^T))``, the energy-to-peak gain of
        each output, Papoulis' matched-filter peak per unit root energy) instead of the total.

    Returns
    -------
    float or (ny,) ndarray

    Raises
    ------
    ValueError
        Unstable ``A`` or non-zero ``D``.

    Examples
    --------
    >>> round(h2_norm([[-1.0]], [[1.0]], [[1.0]]), 6)   # int exp(-2t) dt = 1/2
    0.707107
    """
    a, b, c, d = _abcd(a, b, c, d)
    if np.any(d != 0):
        raise ValueError("D != 0: the channel has a direct feedthrough and an infinite H2 norm "
                         "(band-limit it, e.g. with a low-pass filter, before using the H2 norm)")
    p = controllability_gramian(a, b)
    diag = np.maximum(np.einsum("ij,jk,ik->i", c, p, c), 0.0)
    return np.sqrt(diag) if per_output else float(np.sqrt(diag.sum()))


def impulse_response(a, b, c, t_s) -> np.ndarray:
    """``h(t) = C exp(A t) B`` on a uniform time grid, shape ``(n_t, ny, nu)``.

    Parameters
    ----------
    a, b, c : arrays
        State-space matrices.
    t_s : (n_t,) array
        Uniformly spaced times [s] starting at 0.

    Returns
    -------
    ndarray (n_t, ny, nu)

    Examples
    --------
    >>> np.round(impulse_response([[-1.0]], [[1.0]], [[1.0]], [0.0, 1.0])[:, 0, 0], 6).tolist()
    [1.0, 0.367879]
    """
    a, b, c, _ = _abcd(a, b, c)
    t = np.asarray(t_s, dtype=float).ravel()
    if t.size == 0 or t[0] != 0 or (t.size > 1 and not np.allclose(np.diff(t), t[1] - t[0])):
        raise ValueError("t_s must be a uniform grid starting at 0")
    out = np.empty((t.size, c.shape[0], b.shape[1]))
    phi = sla.expm(a * (t[1] - t[0])) if t.size > 1 else None
    x = b.copy()
    for i in range(t.size):
        out[i] = c @ x
        if phi is not None:
            x = phi @ x
    return out


def simulate_lti(a, b, c, d, t_s, u) -> tuple[np.ndarray, np.ndarray]:
    """Response from rest to an input linear between samples (exact first-order-hold discretisation).

    Parameters
    ----------
    a, b, c, d : arrays
        State-space matrices.
    t_s : (n_t,) array
        Uniform time grid [s].
    u : (n_t,) or (n_t, nu) array
        Input samples.

    Returns
    -------
    y : ndarray (n_t, ny)
    x : ndarray (n_t, nx)

    Examples
    --------
    >>> t = np.linspace(0.0, 5.0, 501)
    >>> y, _ = simulate_lti([[-1.0]], [[1.0]], [[1.0]], [[0.0]], t, np.ones_like(t))
    >>> round(float(y[-1, 0]), 6), round(1 - float(np.exp(-5.0)), 6)
    (0.993262, 0.993262)
    """
    a, b, c, d = _abcd(a, b, c, d)
    t = np.asarray(t_s, dtype=float).ravel()
    u = np.asarray(u, dtype=float).reshape(t.size, -1)
    if u.shape[1] != b.shape[1]:
        raise ValueError(f"u has {u.shape[1]} columns, the system {b.shape[1]} inputs")
    nx, nu = b.shape
    dt = t[1] - t[0]
    if t.size < 2 or dt <= 0 or not np.allclose(np.diff(t), dt, rtol=1e-9, atol=0):
        raise ValueError("t_s must be a uniform, increasing grid")
    # exp([[A, B, 0], [0, 0, I/dt], [0, 0, 0]] dt) gives Phi, Gamma1, Gamma2 of the FOH
    m = np.zeros((nx + 2 * nu, nx + 2 * nu))
    m[:nx, :nx] = a * dt
    m[:nx, nx:nx + nu] = b * dt
    m[nx:nx + nu, nx + nu:] = np.eye(nu)
    e = sla.expm(m)
    phi, g1, g2 = e[:nx, :nx], e[:nx, nx:nx + nu], e[:nx, nx + nu:]
    bu0 = u[:-1] @ (g1 - g2).T + u[1:] @ g2.T
    x = np.zeros((t.size, nx))
    for i in range(t.size - 1):
        x[i + 1] = phi @ x[i] + bu0[i]
    return x @ c.T + u @ d.T, x


@dataclass
class MatchedFilter:
    """Worst input of a given energy for the output at ``t0`` (Papoulis' matched filter).

    Attributes
    ----------
    t_s : ndarray
        Time grid [s], ``0 .. 2 t0``.
    input : ndarray
        Matched input ``x_M(t) = sqrt(E) h(t0 - t) / ||h||_[0,t0]`` (zero after ``t0``).
    response : ndarray
        Simulated output to ``input`` (exact first-order-hold simulation).
    energy : float
        Input energy ``int x^2 dt`` (input unit squared times seconds).
    h2_norm : float
        ``||h||_2`` from the Gramian (infinite horizon).
    h2_window : float
        ``||h||`` over ``[0, t0]`` (sampled, trapezoid); ``<= h2_norm``.
    peak_predicted : float
        ``sqrt(E) ||h||_2``: the largest output any input of energy ``E`` can produce.
    peak_simulated : float
        ``max |response|`` of the simulation.
    t0_s : float
        Matching time (end of the input).
    """

    t_s: np.ndarray
    input: np.ndarray
    response: np.ndarray
    energy: float
    h2_norm: float
    h2_window: float
    peak_predicted: float
    peak_simulated: float
    t0_s: float

    def to_dict(self) -> dict:
        return {"energy": float(self.energy), "h2_norm": float(self.h2_norm),
                "h2_window": float(self.h2_window), "peak_predicted": float(self.peak_predicted),
                "peak_simulated": float(self.peak_simulated), "t0_s": float(self.t0_s),
                "n_samples": int(self.t_s.size)}

    def plot(self, ax=None):
        """Matched input and its response (two axes; ``ax`` may be a pair)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, sharex=True)
        a1, a2 = ax
        a1.plot(self.t_s, self.input)
        a1.set_ylabel("matched input")
        a2.plot(self.t_s, self.response)
        a2.axhline(self.peak_predicted, ls="--", c="k", lw=0.8)
        a2.set_ylabel("response")
        a2.set_xlabel("t [s]")
        return ax


def matched_filter(a, b, c, energy: float, duration_s: float, dt_s: float, *,
                   output: int = 0, input: int = 0) -> MatchedFilter:
    """Matched input of energy ``energy`` for one channel, its simulated response and peak.

    Parameters
    ----------
    a, b, c : arrays
        Stable, strictly proper state-space model.
    energy : float
        Input energy ``int x^2 dt`` (> 0).
    duration_s : float
        Matching time ``t0`` (the window of ``h``): take about five slowest decay times
        (``5 / min |Re lambda|``) so that the truncated tail is negligible.
    dt_s : float
        Time step of the sampled input and simulation.
    output, input : int
        Channel (row of C, column of B).

    Returns
    -------
    MatchedFilter

    Raises
    ------
    ValueError
        Bad energy / window, unstable A, channel index out of range.
    """
    a, b, c, _ = _abcd(a, b, c)
    if not (np.isfinite(energy) and energy > 0):
        raise ValueError(f"energy must be > 0, got {energy!r}")
    if not (np.isfinite(duration_s) and np.isfinite(dt_s) and 0 < dt_s < duration_s):
        raise ValueError(f"need 0 < dt_s < duration_s, got dt_s={dt_s}, duration_s={duration_s}")
    if not (0 <= output < c.shape[0] and 0 <= input < b.shape[1]):
        raise ValueError(f"channel ({output}, {input}) outside {c.shape[0]} outputs x "
                         f"{b.shape[1]} inputs")
    bi, ci = b[:, [input]], c[[output]]
    h2 = h2_norm(a, bi, ci)
    n0 = int(round(duration_s / dt_s))
    t = np.arange(2 * n0 + 1) * dt_s
    h = impulse_response(a, bi, ci, t[:n0 + 1])[:, 0, 0]
    w = np.full(n0 + 1, dt_s)
    w[[0, -1]] *= 0.5
    h2w = float(np.sqrt(np.sum(w * h * h)))
    x = np.zeros(t.size)
    x[:n0 + 1] = np.sqrt(energy) * h[::-1] / h2w
    y, _ = simulate_lti(a, bi, ci, np.zeros((1, 1)), t, x)
    y = y[:, 0]
    return MatchedFilter(t, x, y, float(energy), h2, h2w, float(np.sqrt(energy) * h2),
                         float(np.max(np.abs(y))), float(t[n0]))
