"""Gust time histories and responses: frequency response, FFT and state-space time responses.

The time response to a frozen-gust profile ``w_g(t)`` is computed two independent ways:

* **FFT** (as Mastroddi et al., "Linearized aeroelastic gust response analysis of a launch
  vehicle", J. Spacecraft and Rockets, Eq. 20): the zero-padded profile is transformed, multiplied
  by ``H(j w)`` evaluated from the aerodynamic tables (no rational fit) and transformed back;
* **state-space simulation** of the RFA model (exact first-order-hold discretisation).

They agree when the RFA reproduces the tables and the profile is resolved by the time step.

Examples
--------
>>> t = np.linspace(0.0, 1.0, 101)
>>> w = one_minus_cosine(t, gradient_m=30.0, speed_mps=100.0, amplitude_mps=4.0)
>>> round(float(w.max()), 6), round(float(w[-1]), 6)
(4.0, 0.0)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mulft.h2 import simulate_lti

from lft_builders.gust.model import GustStateSpace, gust_frequency_response

__all__ = ["one_minus_cosine", "trapezoid_profile", "FrequencyResponse", "TimeResponse",
           "frequency_response", "time_response"]


def one_minus_cosine(t_s, *, gradient_m: float, speed_mps: float, amplitude_mps: float,
                     start_s: float = 0.0) -> np.ndarray:
    """Discrete ``1 - cos`` gust ``(U/2)(1 - cos(pi s / H))`` for ``0 <= s = V (t - t0) <= 2H``.

    Parameters
    ----------
    t_s : array
        Times [s].
    gradient_m : float
        Gust gradient ``H`` [m] (half the gust length).
    speed_mps : float
        Flight speed ``V`` [m/s].
    amplitude_mps : float
        Peak gust velocity ``U`` [m/s].
    start_s : float
        Time the gust front reaches the reference station [s].

    Returns
    -------
    ndarray
    """
    if not (gradient_m > 0 and speed_mps > 0):
        raise ValueError(f"gradient_m and speed_mps must be > 0, got {gradient_m}, {speed_mps}")
    s = speed_mps * (np.asarray(t_s, float) - start_s)
    inside = (s >= 0) & (s <= 2 * gradient_m)
    return np.where(inside, 0.5 * amplitude_mps * (1 - np.cos(np.pi * s / gradient_m)), 0.0)


def trapezoid_profile(t_s, *, peak_mps: float, rise_s: float, hold_s: float,
                      start_s: float = 0.0, smooth: bool = True) -> np.ndarray:
    """Trapezoidal gust (ramp up, hold, ramp down), the shape of the launch-vehicle study's profiles.

    Parameters
    ----------
    t_s : array
        Times [s].
    peak_mps : float
        Plateau value [m/s].
    rise_s, hold_s : float
        Ramp and plateau durations [s] (> 0, >= 0).
    start_s : float
        Start of the ramp [s].
    smooth : bool
        Half-cosine ramps (continuous slope) instead of straight ones.

    Returns
    -------
    ndarray
    """
    if not (rise_s > 0 and hold_s >= 0):
        raise ValueError(f"need rise_s > 0 and hold_s >= 0, got {rise_s}, {hold_s}")
    t = np.asarray(t_s, float) - start_s
    up = np.clip(t / rise_s, 0, 1)
    down = np.clip((t - rise_s - hold_s) / rise_s, 0, 1)
    if smooth:
        up, down = 0.5 * (1 - np.cos(np.pi * up)), 0.5 * (1 - np.cos(np.pi * down))
    return peak_mps * (up - down)


@dataclass
class FrequencyResponse:
    """``|H(w)|`` from the gust velocity to each output (per m/s of gust).

    Attributes
    ----------
    omega_rad_s : ndarray (n_w,)
        Circular frequencies [rad/s].
    H : ndarray (n_w, n_out), complex
        Frequency response, output units per m/s of gust velocity at the reference station.
    output_names : list of str
        Output names, one per column of ``H``.
    source : str
        ``"state space"`` (the rational approximation) or ``"tables"`` (the GAF tables).
    """

    omega_rad_s: np.ndarray
    H: np.ndarray
    output_names: list
    source: str = ""

    def peaks(self) -> list:
        """(output, peak |H|, frequency [Hz]) per output."""
        out = []
        for j, nm in enumerate(self.output_names):
            i = int(np.argmax(np.abs(self.H[:, j])))
            out.append((nm, float(np.abs(self.H[i, j])), float(self.omega_rad_s[i] / (2 * np.pi))))
        return out

    def to_dict(self) -> dict:
        return {"omega_rad_s": self.omega_rad_s.tolist(), "abs_H": np.abs(self.H).T.tolist(),
                "output_names": list(self.output_names), "source": self.source,
                "peaks": [{"output": a, "abs_H": b, "frequency_hz": c} for a, b, c in self.peaks()]}

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        for j, nm in enumerate(self.output_names):
            ax.semilogy(self.omega_rad_s / (2 * np.pi), np.abs(self.H[:, j]), label=nm)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("|H| per m/s of gust")
        ax.legend(fontsize=7)
        return ax


@dataclass
class TimeResponse:
    """Response to a gust profile by FFT (tables) and by state-space simulation (RFA).

    Attributes
    ----------
    t_s : ndarray (n_t,)
        Uniform time grid [s], from 0.
    gust_mps : ndarray (n_t,)
        Gust velocity at the reference station [m/s].
    y_fft, y_ss : ndarray (n_t, n_out)
        Output histories by FFT and by state-space simulation (in the outputs' units).
    output_names : list of str
        Output names, one per column.
    """

    t_s: np.ndarray
    gust_mps: np.ndarray
    y_fft: np.ndarray
    y_ss: np.ndarray
    output_names: list

    @property
    def peak(self) -> np.ndarray:
        """``max |y|`` per output (state-space simulation)."""
        return np.abs(self.y_ss).max(axis=0)

    @property
    def agreement(self) -> np.ndarray:
        """``max |y_fft - y_ss| / max |y_ss|`` per output."""
        return np.abs(self.y_fft - self.y_ss).max(axis=0) / np.maximum(self.peak, 1e-300)

    def to_dict(self) -> dict:
        return {"n_samples": int(self.t_s.size), "dt_s": float(self.t_s[1] - self.t_s[0]),
                "output_names": list(self.output_names), "peak": self.peak.tolist(),
                "fft_vs_state_space": self.agreement.tolist(),
                "gust_peak_mps": float(np.abs(self.gust_mps).max())}

    def plot(self, ax=None, output: int = 0):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        ax.plot(self.t_s, self.y_ss[:, output], label="state space")
        ax.plot(self.t_s, self.y_fft[:, output], "--", label="FFT")
        ax.set_xlabel("t [s]")
        ax.set_ylabel(self.output_names[output])
        ax.legend(fontsize=7)
        return ax


def frequency_response(gss: GustStateSpace, omega, *, modal=None, table=None, gust=None,
                       mach=None) -> FrequencyResponse:
    """Frequency response of a gust model (from the tables when they are given, else the RFA).

    Parameters
    ----------
    gss : GustStateSpace
        The model (its ``meta['outputs']`` rows and density are used with tables).
    omega : array
        Circular frequencies [rad/s].
    modal, table, gust : optional
        ModalModel, GAFTable and GustColumn for the table-based response.
    mach : float, optional
        Mach number at which a table with a Mach axis is interpolated.

    Returns
    -------
    FrequencyResponse
    """
    w = np.atleast_1d(np.asarray(omega, float))
    if table is None:
        return FrequencyResponse(w, gss.freqresp(w), list(gss.output_names), "state space")
    outs = gss.meta.get("outputs")
    if outs is None:
        raise ValueError("the GustStateSpace does not carry its output rows (meta['outputs'])")
    H = gust_frequency_response(modal, table, gust, w, rho_kgm3=gss.meta["rho_kgm3"],
                                speed_mps=gss.speed_mps, outputs=outs, mach=mach)
    return FrequencyResponse(w, H, list(gss.output_names), "tables")


def time_response(gss: GustStateSpace, t_s, gust_mps, *, modal=None, table=None, gust=None,
                  mach=None, pad: int = 2) -> TimeResponse:
    """Response to a gust history by FFT and by state-space simulation.

    Parameters
    ----------
    gss : GustStateSpace
        The model (its ``meta['outputs']`` rows are used by the FFT with tables).
    t_s : array
        Uniform time grid [s] from 0.
    gust_mps : array
        Gust velocity at the reference station [m/s] (should have decayed to 0 at the end).
    modal, table, gust : optional
        For the FFT from the tables (default: the FFT uses the state space's ``H``).
    mach : float, optional
        Mach number at which a table with a Mach axis is interpolated.
    pad : int
        Zero-padding factor of the FFT (the response must decay within the padded window).

    Returns
    -------
    TimeResponse
    """
    t = np.asarray(t_s, float)
    u = np.asarray(gust_mps, float)
    if t.shape != u.shape or t.size < 4:
        raise ValueError(f"t_s {t.shape} and gust_mps {u.shape} must be equal 1-D arrays (>= 4)")
    dt = t[1] - t[0]
    nfft = int(2 ** np.ceil(np.log2(pad * t.size)))
    W = np.fft.rfft(u, nfft)
    w = 2 * np.pi * np.fft.rfftfreq(nfft, dt)
    if table is None:
        H = gss.freqresp(w)
    else:
        H = frequency_response(gss, w, modal=modal, table=table, gust=gust, mach=mach).H
    y_fft = np.fft.irfft(H * W[:, None], nfft, axis=0)[: t.size]
    y_ss, _ = simulate_lti(gss.a, gss.b, gss.c, gss.d, t, u)
    return TimeResponse(t, u, y_fft, y_ss, list(gss.output_names))
