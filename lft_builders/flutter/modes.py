"""Flutter mode shapes: modal participation, mechanism labels, MAC tracking and root loci.

The flutter solvers (:mod:`lft_builders.flutter.solvers`) store the eigenvector of every tracked
root at every sweep point (``FlutterResult.eigenvector``, in the coordinates of the
:class:`~lft_builders.modal.ModalModel`). This module reads them:

* :func:`participation`: modal fractions ``|c_j|^2 / sum |c|^2`` of a flutter eigenvector in the
  basis of the *structural* (in-vacuo) modes, ``v = Phi c`` with ``K Phi = M Phi Omega^2``, so the
  fractions do not depend on the model's coordinates or on the eigenvector's scaling or phase.
* :func:`mechanism`: which structural modes couple in a flutter point (fractions >= ``threshold``)
  and whether a rigid-body mode (in-vacuo frequency below ``rigid_hz``) takes part.
* :func:`tracking_mac`: MAC of consecutive eigenvectors of each tracked branch (1: same shape; a
  drop below about 0.8 marks a place where tracking may have jumped between branches).
* :func:`plot_root_locus`: Re(p) against Im(p)/2pi of every branch along the sweep.

Examples
--------
>>> import numpy as np
>>> frac = participation(np.array([1.0, 1.0j]), np.eye(2))
>>> frac.round(3).tolist()
[0.5, 0.5]
>>> mechanism(frac, np.array([0.0, 20.0]), ["plunge", "pitch"])["label"]
'plunge (50 %) + pitch (50 %); rigid-body mode involved: plunge'
"""

from __future__ import annotations

import numpy as np

from lft_builders.flutter.tracking import mac

__all__ = ["participation", "mechanism", "tracking_mac", "point_shape", "plot_root_locus",
           "RIGID_HZ", "COUPLING_THRESHOLD"]

RIGID_HZ = 0.01
"""In-vacuo frequency [Hz] below which a structural mode counts as a rigid-body mode."""

COUPLING_THRESHOLD = 0.05
"""Modal fraction from which a structural mode counts as taking part in a flutter mechanism."""


def participation(v, shapes) -> np.ndarray:
    """Modal fractions of an eigenvector in the structural-mode basis (they sum to 1).

    Parameters
    ----------
    v : (n,) complex array
        Eigenvector in the model's coordinates.
    shapes : (n, n) array
        Structural mode shapes ``Phi`` (columns) in the same coordinates.

    Returns
    -------
    (n,) ndarray
        ``|c_j|^2 / sum |c|^2`` with ``v = Phi c`` (NaN when ``v`` is zero or not finite).
    """
    v = np.asarray(v, dtype=complex).ravel()
    if not np.all(np.isfinite(v)) or not np.any(v):
        return np.full(v.size, np.nan)
    c = np.linalg.solve(np.asarray(shapes, dtype=float), v)
    a = np.abs(c) ** 2
    return a / a.sum()


def mechanism(fractions, omega_rad_s, names, *, threshold: float = COUPLING_THRESHOLD,
              rigid_hz: float = RIGID_HZ) -> dict:
    """Mechanism of a flutter point from its modal fractions.

    Parameters
    ----------
    fractions : (n,) array
        :func:`participation` of the flutter eigenvector.
    omega_rad_s : (n,) array
        In-vacuo frequencies of the structural modes [rad/s].
    names : list of str
        Names of the structural modes.
    threshold : float
        Fraction from which a mode counts as coupling.
    rigid_hz : float
        Frequency [Hz] below which a mode is a rigid-body mode.

    Returns
    -------
    dict
        ``modes`` (names, largest fraction first), ``fractions`` (theirs), ``rigid_body`` (names of
        the rigid-body modes among them), ``label`` (one line of text).
    """
    f = np.asarray(fractions, dtype=float)
    if not np.all(np.isfinite(f)):
        return {"modes": [], "fractions": [], "rigid_body": [], "label": "no eigenvector"}
    order = [int(j) for j in np.argsort(-f) if f[j] >= threshold]
    if not order:
        order = [int(np.argmax(f))]
    rigid = [names[j] for j in order if omega_rad_s[j] / (2 * np.pi) < rigid_hz]
    parts = " + ".join(f"{names[j]} ({100 * f[j]:.0f} %)" for j in order)
    kind = "single-mode" if len(order) == 1 else ""
    label = (f"{kind} {parts}".strip() + ("; rigid-body mode involved: " + ", ".join(rigid) if rigid
                                          else "; no rigid-body mode"))
    return {"modes": [names[j] for j in order], "fractions": [float(f[j]) for j in order],
            "rigid_body": rigid, "label": label}


def point_shape(res, mode: int, i: int, t: float) -> np.ndarray | None:
    """Eigenvector of branch ``mode`` at fraction ``t`` between sweep points ``i`` and ``i + 1``.

    The two stored vectors are phase-aligned (the second rotated onto the first) and interpolated
    linearly; None when the result holds no eigenvectors.

    Parameters
    ----------
    res : FlutterResult
        A result with eigenvectors.
    mode : int
        Branch index.
    i : int
        Sweep index of the first point.
    t : float
        Fraction in [0, 1] between points ``i`` and ``i + 1``.
    """
    E = getattr(res, "eigenvector", None)
    if E is None:
        return None
    v0, v1 = E[mode, i], E[mode, min(i + 1, E.shape[1] - 1)]
    if not (np.all(np.isfinite(v0)) and np.all(np.isfinite(v1))):
        return v0 if np.all(np.isfinite(v0)) else None
    ph = np.vdot(v1, v0)
    v1 = v1 * (ph / abs(ph) if abs(ph) > 0 else 1.0)
    n0, n1 = np.linalg.norm(v0), np.linalg.norm(v1)
    return (1 - t) * v0 / max(n0, 1e-300) + t * v1 / max(n1, 1e-300)


def tracking_mac(res) -> np.ndarray:
    """MAC between consecutive eigenvectors of every branch, shape (n_modes, n_pts - 1).

    NaN where an eigenvector is missing. Values near 1 mean a smooth track; a value below about
    0.8 flags a point where the tracking may have switched branches.

    Parameters
    ----------
    res : FlutterResult
        A result with eigenvectors.
    """
    E = getattr(res, "eigenvector", None)
    if E is None:
        raise ValueError("this FlutterResult holds no eigenvectors")
    n, npts = E.shape[0], E.shape[1]
    out = np.full((n, max(npts - 1, 0)), np.nan)
    for m in range(n):
        for i in range(npts - 1):
            a, b = E[m, i], E[m, i + 1]
            if np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.any(a) and np.any(b):
                out[m, i] = float(mac(a, b)[0, 0])
    return out


def plot_root_locus(res, ax=None, *, modes=None):
    """Root locus of a flutter sweep: Re(p) [1/s] against frequency Im(p)/2pi [Hz] per branch.

    Parameters
    ----------
    res : FlutterResult
    ax : matplotlib Axes, optional
    modes : list of int, optional
        Branches to draw (default all; aero-free branches dotted).

    Returns
    -------
    matplotlib Axes
    """
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6, 5))
    modes = range(res.n_modes) if modes is None else modes
    for m in modes:
        p = res.eigenvalue[m]
        ok = np.isfinite(p)
        line, = ax.plot(p.real[ok], p.imag[ok] / (2 * np.pi), ":" if res.aero_free[m] else "-",
                        label=res.mode_names[m])
        if np.any(ok):
            j = np.flatnonzero(ok)
            ax.plot(p.real[j[0]], p.imag[j[0]] / (2 * np.pi), "o", color=line.get_color(), ms=3)
    for fp in res.flutter_points:
        ax.plot([0.0], [fp.frequency_hz], "kx")
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlabel("Re(p) [1/s]  (> 0: unstable)")
    ax.set_ylabel("frequency Im(p)/2pi [Hz]")
    ax.set_title(f"root locus ({res.method}); o: first sweep point, x: flutter")
    ax.legend(fontsize="small", ncol=2)
    return ax
