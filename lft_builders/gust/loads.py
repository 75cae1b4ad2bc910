"""Design gust loads: tuned discrete 1-cos gusts and continuous turbulence (von Karman, Dryden).

* **Discrete gusts** (EASA CS-25.341(a)): ``1 - cos`` profiles over a range of gradient lengths
  ``H`` (9-107 m for transport aircraft), ``U_ds = U_ref F_g (H / 107 m)^(1/6)`` or a fixed
  amplitude; the peak of each output is tracked over ``H`` and the worst (tuned) gradient refined
  by a bounded 1-D search.
* **Continuous turbulence** (CS-25.341(b)): one-sided spectra of the vertical gust velocity in the
  spatial frequency ``Omega = omega / V`` [rad/m],

      von Karman:  Phi(Omega) = sigma^2 (L/pi) [1 + (8/3)(1.339 L Omega)^2] / [1 + (1.339 L Omega)^2]^(11/6)
      Dryden:      Phi(Omega) = sigma^2 (L/pi) [1 + 3 (L Omega)^2] / [1 + (L Omega)^2]^2

  (``int_0^inf Phi dOmega = sigma^2``); the output rms ``sigma_y = sigma A_bar`` with
  ``A_bar^2 = int |H|^2 Phi / sigma^2`` and the characteristic frequency (Rice's zero-crossing
  rate) ``N0 = (1/2 pi) sqrt(int w^2 |H|^2 Phi dw / int |H|^2 Phi dw)`` [Hz].

Examples
--------
>>> Om = np.geomspace(1e-6, 1e3, 20001)
>>> round(float(np.trapezoid(turbulence_psd(Om, sigma_mps=1.0, scale_m=762.0), Om)), 3)
1.0
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from mulft.h2 import simulate_lti

from lft_builders.gust.model import GustStateSpace
from lft_builders.gust.response import one_minus_cosine

__all__ = ["turbulence_psd", "DiscreteGustTuning", "tuned_discrete_gust", "ContinuousTurbulence",
           "continuous_turbulence"]


def turbulence_psd(omega_per_m, *, sigma_mps: float, scale_m: float = 762.0,
                   kind: str = "von_karman") -> np.ndarray:
    """One-sided vertical-gust spectrum in spatial frequency [(m/s)^2 per rad/m].

    Parameters
    ----------
    omega_per_m : array
        ``Omega = omega / V`` [rad/m] (>= 0).
    sigma_mps : float
        Gust rms [m/s].
    scale_m : float
        Turbulence scale ``L`` [m] (762 m = 2500 ft in CS-25).
    kind : {"von_karman", "dryden"}
        Spectrum form (see the module docstring).

    Returns
    -------
    ndarray
        ``Phi(Omega)``, the shape of ``omega_per_m``.
    """
    Om = np.asarray(omega_per_m, float)
    L = float(scale_m)
    if kind == "von_karman":
        x = (1.339 * L * Om) ** 2
        return sigma_mps**2 * (L / np.pi) * (1 + 8 / 3 * x) / (1 + x) ** (11 / 6)
    if kind == "dryden":
        x = (L * Om) ** 2
        return sigma_mps**2 * (L / np.pi) * (1 + 3 * x) / (1 + x) ** 2
    raise ValueError(f"kind must be 'von_karman' or 'dryden', got {kind!r}")


@dataclass
class DiscreteGustTuning:
    """Peaks of each output over 1-cos gradient lengths, with the tuned (worst) gradient.

    Attributes
    ----------
    gradients_m : ndarray (n_H,)
        Swept gradient lengths ``H`` [m].
    peaks : ndarray (n_H, n_out)
        Peak ``|y|`` of each output per gradient (in the output's units).
    tuned_gradient_m, tuned_peak : ndarray (n_out,)
        Per output, the worst gradient [m] (refined between the neighbours of the worst swept one)
        and its peak.
    output_names : list of str
        Output names, one per column of ``peaks``.
    amplitude_rule : str
        ``"fixed amplitude"`` or ``"U (H/H_ref)^(1/6)"`` (CS-25.341(a) scaling).
    """

    gradients_m: np.ndarray
    peaks: np.ndarray
    tuned_gradient_m: np.ndarray
    tuned_peak: np.ndarray
    output_names: list
    amplitude_rule: str

    def to_dict(self) -> dict:
        return {"gradients_m": self.gradients_m.tolist(), "peaks": self.peaks.T.tolist(),
                "tuned_gradient_m": self.tuned_gradient_m.tolist(),
                "tuned_peak": self.tuned_peak.tolist(), "output_names": list(self.output_names),
                "amplitude_rule": self.amplitude_rule}

    def plot(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        for j, nm in enumerate(self.output_names):
            p = self.peaks[:, j] / self.tuned_peak[j]
            ax.plot(self.gradients_m, p, label=nm)
            ax.plot([self.tuned_gradient_m[j]], [1.0], "o", c=ax.lines[-1].get_color())
        ax.set_xlabel("gust gradient H [m]")
        ax.set_ylabel("peak / tuned peak")
        ax.legend(fontsize=7)
        return ax


def _peaks(gss, H, V, amp, dt, t_end):
    t = np.arange(int(np.ceil(t_end / dt)) + 1) * dt
    u = one_minus_cosine(t, gradient_m=H, speed_mps=V, amplitude_mps=amp)
    y, _ = simulate_lti(gss.a, gss.b, gss.c, gss.d, t, u)
    return np.abs(y).max(axis=0)


def tuned_discrete_gust(gss: GustStateSpace, gradients_m, *, amplitude_mps: float,
                        reference_gradient_m: float | None = None, dt_s: float | None = None,
                        settle_s: float | None = None) -> DiscreteGustTuning:
    """Sweep 1-cos gusts over gradient lengths; tune the worst gradient per output.

    Parameters
    ----------
    gss : GustStateSpace
        Stable gust state-space model (its airspeed sets the gust's travel time).
    gradients_m : array
        Gradient lengths ``H`` [m] (> 0).
    amplitude_mps : float
        Gust amplitude [m/s]; with ``reference_gradient_m`` it is ``U_ref F_g`` and the amplitude
        is scaled by ``(H / reference_gradient_m)^(1/6)`` (CS-25.341(a) with 107 m).
    reference_gradient_m : float, optional
        ``H_ref`` of the amplitude scaling (107 m in CS-25); ``None``: fixed amplitude.
    dt_s : float, optional
        Time step (default a twentieth of the fastest mode's period).
    settle_s : float, optional
        Time simulated after the gust (default 5 slowest decay times, at most 30 s).

    Returns
    -------
    DiscreteGustTuning
    """
    H = np.atleast_1d(np.asarray(gradients_m, float))
    if H.size < 2 or np.any(H <= 0):
        raise ValueError("gradients_m must hold >= 2 lengths > 0 m")
    ev = gss.poles()
    if np.max(ev.real) >= 0:
        raise ValueError("the gust model is unstable")
    dt = 2 * np.pi / np.abs(ev).max() / 20 if dt_s is None else float(dt_s)
    settle = min(5.0 / np.min(-ev.real), 30.0) if settle_s is None else float(settle_s)
    V = gss.speed_mps

    def amp(h):
        return amplitude_mps * ((h / reference_gradient_m) ** (1 / 6) if reference_gradient_m else 1)

    P = np.array([_peaks(gss, h, V, amp(h), dt, 2 * h / V + settle) for h in H])
    tuned_h, tuned_p = np.empty(P.shape[1]), np.empty(P.shape[1])
    for j in range(P.shape[1]):
        i = int(np.argmax(P[:, j]))
        lo, hi = H[max(i - 1, 0)], H[min(i + 1, H.size - 1)]
        r = minimize_scalar(lambda h: -_peaks(gss, h, V, amp(h), dt, 2 * h / V + settle)[j],
                            bounds=(lo, hi), method="bounded", options={"xatol": 1e-3 * hi})
        if -r.fun > P[i, j]:
            tuned_h[j], tuned_p[j] = r.x, -r.fun
        else:
            tuned_h[j], tuned_p[j] = H[i], P[i, j]
    rule = "U (H/H_ref)^(1/6)" if reference_gradient_m else "fixed amplitude"
    return DiscreteGustTuning(H, P, tuned_h, tuned_p, list(gss.output_names), rule)


@dataclass
class ContinuousTurbulence:
    """Output rms and characteristic frequency in continuous turbulence.

    The power-spectral method of F. M. Hoblit, *Gust Loads on Aircraft: Concepts and Applications*
    (AIAA, 1988), with Rice's zero-crossing rate for ``N0``.

    Attributes
    ----------
    sigma_mps, scale_m : float
        Gust rms [m/s] and turbulence scale ``L`` [m] used.
    kind : str
        ``"von_karman"`` or ``"dryden"``.
    a_bar : ndarray (n_out,)
        ``A_bar = sigma_y / sigma`` per output (output units per m/s).
    rms : ndarray (n_out,)
        Output rms ``sigma_y`` (output units).
    n0_hz : ndarray (n_out,)
        Characteristic frequency ``N0`` [Hz] per output.
    omega_max_rad_s : float
        Upper limit of the frequency integrals [rad/s].
    output_names : list of str
        Output names.
    """

    sigma_mps: float
    scale_m: float
    kind: str
    a_bar: np.ndarray
    rms: np.ndarray
    n0_hz: np.ndarray
    omega_max_rad_s: float
    output_names: list

    def to_dict(self) -> dict:
        return {"sigma_mps": self.sigma_mps, "scale_m": self.scale_m, "kind": self.kind,
                "a_bar": self.a_bar.tolist(), "rms": self.rms.tolist(), "n0_hz": self.n0_hz.tolist(),
                "omega_max_rad_s": self.omega_max_rad_s, "output_names": list(self.output_names)}


def continuous_turbulence(gss: GustStateSpace, *, sigma_mps: float, scale_m: float = 762.0,
                          kind: str = "von_karman", omega_max_rad_s: float | None = None,
                          n: int = 20000) -> ContinuousTurbulence:
    """rms ``sigma_y`` and ``N0`` of each output in von Karman / Dryden turbulence.

    The integrals run over ``[0, omega_max]`` (default 20 times the fastest pole) on a grid
    clustered at the poles; an output with a direct feedthrough (an unfiltered acceleration) has
    an ``N0`` that grows with ``omega_max`` (the ``w^2 |H|^2 Phi`` tail is not integrable): band-limit
    it first (:func:`lft_builders.gust.model.band_limited`).

    Parameters
    ----------
    gss : GustStateSpace
        Gust state-space model (its airspeed converts ``Omega`` to ``omega``).
    sigma_mps : float
        Gust rms [m/s].
    scale_m : float
        Turbulence scale ``L`` [m] (762 m = 2500 ft in CS-25).
    kind : {"von_karman", "dryden"}
        Spectrum form.
    omega_max_rad_s : float, optional
        Upper integration limit [rad/s] (default 20 times the fastest pole's modulus).
    n : int
        Integration points.

    Returns
    -------
    ContinuousTurbulence
    """
    from mulft.plant import default_frequency_grid

    ev = gss.poles()
    wmax = 20 * np.abs(ev).max() if omega_max_rad_s is None else float(omega_max_rad_s)
    w = np.unique(np.concatenate([np.linspace(0, wmax, n), default_frequency_grid(gss.a, 400, per_mode=200)]))
    w = w[w <= wmax]
    V = gss.speed_mps
    phi = turbulence_psd(w / V, sigma_mps=sigma_mps, scale_m=scale_m, kind=kind) / V  # per rad/s
    H2 = np.abs(gss.freqresp(w)) ** 2
    m0 = np.trapezoid(H2 * phi[:, None], w, axis=0)
    m2 = np.trapezoid(H2 * (w**2 * phi)[:, None], w, axis=0)
    rms = np.sqrt(m0)
    return ContinuousTurbulence(float(sigma_mps), float(scale_m), kind, rms / sigma_mps, rms,
                                np.sqrt(m2 / np.maximum(m0, 1e-300)) / (2 * np.pi), wmax,
                                list(gss.output_names))
