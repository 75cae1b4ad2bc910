"""Flutter results: V-g-f data per mode, flutter and divergence points (see :mod:`lft_builders.flutter.solvers`).

Damping conventions: ``g = 2 Re(p) / Im(p)`` (NASTRAN's DAMPING; ``g ~ -2 zeta``
near the axis, positive means unstable) and ``zeta = -Re(p) / |p|`` for an
oscillatory root ``p`` [rad/s]; for a real root (frequency 0) ``g = Re(p) REFC / (V ln 2)`` as in
NASTRAN's PK output (``REFC = 2 b_ref``), so that divergence shows as a sign change of g too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lft_builders.atmosphere import RHO0_KGM3
from mulft.serialize import json_array, json_float

__all__ = ["FlutterPoint", "FlutterResult", "damping_from_root"]



def damping_from_root(p, speed_mps, b_ref, omega_tol):
    """(g, zeta) of roots p [rad/s] (arrays broadcast); see the module docstring."""
    p = np.asarray(p, dtype=complex)
    V = np.asarray(speed_mps, dtype=float)
    w = np.abs(p.imag)
    osc = w > omega_tol
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(osc, 2 * p.real / np.where(osc, w, 1.0), p.real * 2 * b_ref / (V * math.log(2.0)))
        zeta = np.where(np.abs(p) > 0, -p.real / np.abs(p), 0.0)
    return g, zeta


@dataclass
class FlutterPoint:
    """A flutter (oscillatory root through zero damping) or divergence (real root through 0) point.

    All SI: ``speed_mps`` true airspeed, ``eas_mps`` equivalent airspeed (sea-level 1.225 kg/m^3),
    ``q_pa`` dynamic pressure, ``frequency_hz``, ``k = omega b_ref / V``. ``mach`` is the Mach
    number of the condition (NaN when unknown). ``refined`` tells whether the crossing was refined
    by root finding (else it is the linear interpolation of the damping between sweep points).
    ``k_outside_table``: the flutter reduced frequency lies outside the tabulated k range of the
    aerodynamics (p-k / k: the table's end values were held, so the point is an extrapolation).
    ``participation``: modal fractions of the flutter eigenvector in the structural-mode basis
    (:func:`lft_builders.flutter.modes.participation`), ``mechanism``: the coupling modes, the
    rigid-body modes among them and a one-line label (:func:`lft_builders.flutter.modes.mechanism`).
    """

    kind: str
    mode: int
    mode_name: str
    speed_mps: float
    eas_mps: float
    mach: float
    q_pa: float
    rho_kgm3: float
    frequency_hz: float
    k: float
    sweep_value: float
    refined: bool
    method: str
    k_outside_table: bool = False
    participation: list | None = None
    mechanism: dict | None = None

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        return {k: (json_float(v, inf_as=None) if isinstance(v, float) else v) for k, v in d.items()}


@dataclass
class FlutterResult:
    """V-g-f data of a flutter sweep.

    Attributes
    ----------
    method : str
        ``"p"``, ``"pk-nastran"``, ``"pk-complex"`` or ``"k"``.
    sweep_name : str
        ``"speed_mps"``, ``"q_pa"``, ``"mach"`` or ``"k"``; ``sweep`` holds its values (n_pts,).
    speed_mps, q_pa : ndarray (n_modes, n_pts)
        True airspeed and dynamic pressure per mode and point (they differ per mode only for the
        k-method).
    rho_kgm3, mach : ndarray (n_pts,)
        Density and Mach number per point (Mach NaN when unknown).
    eigenvalue : complex ndarray (n_modes, n_pts)
        Root ``p`` [rad/s] of each tracked mode (k-method: ``i omega``).
    frequency_hz, damping_g, zeta, k : ndarray (n_modes, n_pts)
    converged : bool ndarray (n_modes, n_pts)
    mode_names : list of str
    aero_free : bool ndarray (n_modes,)
        Branches carrying no aerodynamic force (never reported as flutter).
    flutter_points, divergence_points : list of FlutterPoint
        Sorted by speed.
    unstable_at_start : list of int
        Modes already unstable at the first sweep point (no crossing inside the sweep).
    b_ref : float
    notes : dict
    eigenvector : complex ndarray (n_modes, n_pts, n) or None
        Eigenvector of each tracked root at each point, in the model's coordinates.
    structure_omega_rad_s, structure_shapes : ndarray or None
        In-vacuo frequencies and mode shapes (columns) of the structure, the basis of the modal
        participation (:mod:`lft_builders.flutter.modes`).
    k_table_range : tuple or None
        (k_min, k_max) of the aerodynamic table (p-k, k) or of the RFA fit (p).
    """

    method: str
    sweep_name: str
    sweep: np.ndarray
    speed_mps: np.ndarray
    q_pa: np.ndarray
    rho_kgm3: np.ndarray
    mach: np.ndarray
    eigenvalue: np.ndarray
    frequency_hz: np.ndarray
    damping_g: np.ndarray
    zeta: np.ndarray
    k: np.ndarray
    converged: np.ndarray
    mode_names: list
    aero_free: np.ndarray
    b_ref: float
    flutter_points: list = field(default_factory=list)
    divergence_points: list = field(default_factory=list)
    unstable_at_start: list = field(default_factory=list)
    notes: dict = field(default_factory=dict)
    eigenvector: np.ndarray | None = field(default=None, repr=False)
    structure_omega_rad_s: np.ndarray | None = field(default=None, repr=False)
    structure_shapes: np.ndarray | None = field(default=None, repr=False)
    k_table_range: tuple | None = None

    @property
    def n_modes(self) -> int:
        return self.damping_g.shape[0]

    @property
    def flutter(self) -> FlutterPoint | None:
        """The lowest-speed flutter point (None if none in the sweep)."""
        return self.flutter_points[0] if self.flutter_points else None

    @property
    def divergence(self) -> FlutterPoint | None:
        return self.divergence_points[0] if self.divergence_points else None

    @property
    def flutter_speed_mps(self) -> float:
        return self.flutter.speed_mps if self.flutter else float("nan")

    def to_dict(self) -> dict:
        return {
            "method": self.method, "sweep_name": self.sweep_name, "sweep": json_array(self.sweep),
            "speed_mps": json_array(self.speed_mps), "q_pa": json_array(self.q_pa), "rho_kgm3": json_array(self.rho_kgm3),
            "mach": json_array(self.mach), "eigenvalue": json_array(self.eigenvalue),
            "frequency_hz": json_array(self.frequency_hz), "damping_g": json_array(self.damping_g),
            "zeta": json_array(self.zeta), "k": json_array(self.k), "converged": self.converged.tolist(),
            "mode_names": list(self.mode_names), "aero_free": self.aero_free.tolist(), "b_ref_m": self.b_ref,
            "flutter_points": [p.to_dict() for p in self.flutter_points],
            "divergence_points": [p.to_dict() for p in self.divergence_points],
            "unstable_at_start": list(self.unstable_at_start),
            "notes": {k: (v if isinstance(v, (str, int, float, bool, type(None))) else str(v))
                      for k, v in self.notes.items()},
            "eigenvector": None if self.eigenvector is None else json_array(
                self.eigenvector.reshape(self.eigenvector.shape[0], -1)),
            "eigenvector_shape": None if self.eigenvector is None else list(self.eigenvector.shape),
            "k_table_range": None if self.k_table_range is None else [float(x) for x in self.k_table_range],
            "warnings": self.warnings(),
        }

    def warnings(self) -> list[str]:
        """Honesty notes on the flutter points (reduced frequency outside the aerodynamic data)."""
        out = []
        for p in self.flutter_points + self.divergence_points:
            if p.k_outside_table and self.k_table_range is not None:
                lo, hi = self.k_table_range
                out.append(f"{p.kind} of {p.mode_name} at {p.speed_mps:.4g} m/s: reduced frequency "
                           f"k = {p.k:.4g} lies outside the tabulated range [{lo:.4g}, {hi:.4g}] "
                           "(aerodynamics extrapolated: end values held)")
        return out

    def tracking_mac(self) -> np.ndarray:
        """MAC of consecutive eigenvectors per branch (see :func:`lft_builders.flutter.modes.tracking_mac`)."""
        from lft_builders.flutter.modes import tracking_mac

        return tracking_mac(self)

    def plot_root_locus(self, ax=None, *, modes=None):
        """Root locus Re(p) vs Im(p)/2pi (see :func:`lft_builders.flutter.modes.plot_root_locus`)."""
        from lft_builders.flutter.modes import plot_root_locus

        return plot_root_locus(self, ax, modes=modes)

    def plot(self, ax=None, *, modes=None, x: str = "speed"):
        """V-g and V-f diagrams (the heavy-store paper's Fig. 6-7 style). ``ax``: a pair of axes, or None.

        ``x`` is ``"speed"`` (true airspeed, m/s), ``"eas"`` or ``"sweep"`` (the sweep variable).
        Returns the pair of axes.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 7))
        ax_g, ax_f = ax
        modes = range(self.n_modes) if modes is None else modes
        for m in modes:
            if x == "sweep":
                xv = np.broadcast_to(self.sweep, self.speed_mps.shape[1:])
            elif x == "eas":
                xv = self.speed_mps[m] * np.sqrt(self.rho_kgm3 / RHO0_KGM3)
            else:
                xv = self.speed_mps[m]
            style = ":" if self.aero_free[m] else "-"
            ax_g.plot(xv, self.damping_g[m], style, label=self.mode_names[m])
            ax_f.plot(xv, self.frequency_hz[m], style)
        for p in self.flutter_points + self.divergence_points:
            xv = {"sweep": p.sweep_value, "eas": p.eas_mps}.get(x, p.speed_mps)
            ax_g.plot([xv], [0.0], "kx" if p.kind == "flutter" else "k^")
            ax_f.plot([xv], [p.frequency_hz], "kx" if p.kind == "flutter" else "k^")
        ax_g.axhline(0.0, color="k", lw=0.5)
        ax_g.set_ylabel("damping g")
        ax_f.set_ylabel("frequency [Hz]")
        ax_f.set_xlabel({"sweep": self.sweep_name, "eas": "EAS [m/s]"}.get(x, "TAS [m/s]"))
        ax_g.legend(fontsize="small", ncol=2)
        ax_g.set_title(f"{self.method} method")
        return ax_g, ax_f


def _annotate(res, pt, m, i, t):
    """k-range flag, modal participation and mechanism of one crossing."""
    from lft_builders.flutter.modes import mechanism, participation, point_shape

    if res.k_table_range is not None and np.isfinite(pt.k):
        lo, hi = res.k_table_range
        tol = 1e-9 * max(abs(hi), 1.0)
        pt.k_outside_table = bool(pt.k < lo - tol or pt.k > hi + tol)
    v = point_shape(res, m, i, t)
    if v is None or res.structure_shapes is None:
        return
    frac = participation(v, res.structure_shapes)
    pt.participation = [None if not np.isfinite(x) else float(x) for x in frac]
    mech = mechanism(frac, res.structure_omega_rad_s, res.mode_names)
    mech["branch"] = res.mode_names[m]
    mech["label"] = f"branch {res.mode_names[m]}: {mech['label']}"
    pt.mechanism = mech


def find_crossings(res: FlutterResult, *, g_noise: float = 1e-9, freq_tol_hz: float = 1e-6,
                   refine=None) -> None:
    """Fill ``res.flutter_points`` / ``divergence_points`` / ``unstable_at_start`` from the sweep.

    ``refine(mode, i, t)`` (optional) returns a dict with refined ``sweep``, ``speed_mps``,
    ``rho_kgm3``, ``mach``, ``frequency_hz``, ``k`` for the crossing between points i and i+1
    (linear estimate at fraction t), or None to keep the interpolation.
    """
    fl, dv, start = [], [], []
    g = res.damping_g
    for m in range(res.n_modes):
        if res.aero_free[m]:
            continue
        gm = g[m]
        if np.isfinite(gm[0]) and gm[0] > g_noise:
            start.append(m)
        for i in range(gm.size - 1):
            g0, g1 = gm[i], gm[i + 1]
            if not (np.isfinite(g0) and np.isfinite(g1)) or not (g0 <= 0.0 < g1):
                continue
            if max(abs(g0), abs(g1)) < g_noise:
                continue
            t = g0 / (g0 - g1)

            def lin(a, i=i, t=t):
                return float(a[i] + t * (a[i + 1] - a[i]))

            d = {"sweep": lin(res.sweep), "speed_mps": lin(res.speed_mps[m]), "rho_kgm3": lin(res.rho_kgm3),
                 "mach": lin(res.mach), "frequency_hz": lin(res.frequency_hz[m]), "k": lin(res.k[m])}
            refined = False
            if refine is not None:
                r = refine(m, i, t)
                if r is not None:
                    d.update(r)
                    refined = True
            d = {key: float(val) for key, val in d.items()}
            kind = "divergence" if d["frequency_hz"] <= freq_tol_hz else "flutter"
            V, rho = d["speed_mps"], d["rho_kgm3"]
            pt = FlutterPoint(kind, m, res.mode_names[m], V, V * math.sqrt(rho / RHO0_KGM3), d["mach"],
                              0.5 * rho * V * V, rho, d["frequency_hz"], d["k"], d["sweep"], refined,
                              res.method)
            _annotate(res, pt, m, i, t)
            (fl if kind == "flutter" else dv).append(pt)
    res.flutter_points = sorted(fl, key=lambda p: p.speed_mps)
    res.divergence_points = sorted(dv, key=lambda p: p.speed_mps)
    res.unstable_at_start = start
