"""Aeroelastic gust models: the frequency-domain response (table) and the state space (RFA).

Equations of motion with the gust column (Mastroddi et al., "Linearized aeroelastic gust response
analysis of a launch vehicle", J. Spacecraft and Rockets, Eq. 19)::

    [-w^2 M + i w C + K - q Q(ik)] eta = q Q_g(ik) w_g / V,        k = w b_ref / V.

:func:`gust_frequency_response` evaluates this directly from the tables. :func:`gust_state_space`
uses the Roger fit of ``Q`` (:func:`lft_builders.aero.rfa.fit_roger`, the state space of
:func:`lft_builders.flutter.aeroelastic.aeroelastic_state_space`) and a rational fit of the gust column
(:func:`fit_gust_rfa`)::

    Q_g(pbar) ~ G0 + sum_l G_l pbar / (pbar + gamma_l),      pbar = s b_ref / V,

with one gust lag state per root, ``y_l' = -(gamma_l V / b) y_l + w_g / b``, so the gust enters as
``q [(G0 + sum G_l) w_g / V - sum_l G_l gamma_l y_l]`` and no gust derivative is needed. Outputs
are rows ``c`` on the modal coordinates: displacement-type ``c eta`` (displacements, or section
loads by the mode-displacement method), velocity ``c eta'`` and acceleration ``c eta''``.

Examples
--------
>>> from lft_builders.cases.launcher import Launcher
>>> lv = Launcher()
>>> k = np.linspace(0.0, 4.0, 9)
>>> table, gust = lv.aero_tables(k)
>>> gss = gust_state_space(lv.modal_model(), table, gust, rho_kgm3=0.284, speed_mps=628.62,
...                        outputs=lv.outputs())
>>> gss.a.shape, gss.output_names[1]
((8, 8), 'payload acceleration [m/s^2]')
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from lft_builders.aero.gust import GustColumn
from lft_builders.aero.table import GAFTable
from lft_builders.flutter.aeroelastic import aeroelastic_state_space, equivalent_viscous_damping

__all__ = ["GustRFA", "fit_gust_rfa", "GustStateSpace", "gust_state_space",
           "gust_frequency_response", "band_limited"]

_KINDS = ("displacement", "velocity", "acceleration")


def _outputs(outputs, n):
    if not outputs:
        raise ValueError("give at least one output (name, kind, row)")
    out = []
    for i, o in enumerate(outputs):
        try:
            name, kind, row = o
        except (TypeError, ValueError):
            raise ValueError(f"output {i} must be (name, kind, row), got {o!r}") from None
        row = np.asarray(row, float).ravel()
        if kind not in _KINDS:
            raise ValueError(f"output {name!r}: kind must be one of {_KINDS}, got {kind!r}")
        if row.size != n:
            raise ValueError(f"output {name!r}: row has {row.size} entries for {n} modes")
        out.append((str(name), kind, row))
    return out


@dataclass
class GustRFA:
    """Rational fit ``Q_g(pbar) ~ G0 + sum_l G_l pbar / (pbar + gamma_l)`` of a gust column.

    Attributes
    ----------
    G0 : (n,) ndarray
    G : (L, n) ndarray
    betas : (L,) ndarray
        Lag roots ``gamma_l`` (in ``pbar``).
    b_ref : float
    max_error : float
        Largest ``|fit - Q_g| / max |Q_g|`` over the fitted k.
    """

    G0: np.ndarray
    G: np.ndarray
    betas: np.ndarray
    b_ref: float
    max_error: float

    def evaluate(self, k) -> np.ndarray:
        """Fitted ``Q_g(ik)``, (n_k, n)."""
        ik = 1j * np.atleast_1d(np.asarray(k, float))
        out = np.broadcast_to(self.G0.astype(complex), (ik.size, self.G0.size)).copy()
        for g, b in zip(self.G, self.betas):
            out += (ik / (ik + b))[:, None] * g[None]
        return out

    def to_dict(self) -> dict:
        return {"G0": self.G0.tolist(), "G": self.G.tolist(), "betas": self.betas.tolist(),
                "b_ref_m": float(self.b_ref), "max_error": float(self.max_error)}


def fit_gust_rfa(gust: GustColumn, betas=(), *, k_max: float | None = None) -> GustRFA:
    """Least-squares fit of a gust column with given lag roots (``G0 = Re Q_g(0)`` exactly).

    Parameters
    ----------
    gust : GustColumn
        Must contain ``k = 0`` (the quasi-steady gust force).
    betas : sequence of float
        Lag roots (> 0, distinct); empty for a quasi-steady column.
    k_max : float, optional
        Fit only the tabulated ``k <= k_max``.

    Returns
    -------
    GustRFA

    Raises
    ------
    ValueError
        No ``k = 0`` in the column, bad lags, too few points.
    """
    if not isinstance(gust, GustColumn):
        raise TypeError(f"gust must be a GustColumn, got {type(gust).__name__}")
    if gust.k[0] != 0:
        raise ValueError("the gust column must include k = 0")
    b = np.atleast_1d(np.asarray(betas, float))
    if b.size and (np.any(b <= 0) or not np.all(np.isfinite(b)) or np.unique(b).size < b.size):
        raise ValueError(f"lag roots must be finite, > 0 and distinct, got {b.tolist()}")
    keep = gust.k <= (np.inf if k_max is None else float(k_max))
    k, Q = gust.k[keep], gust.Qg[keep]
    G0 = Q[0].real
    if b.size:
        if 2 * (k.size - 1) < b.size:
            raise ValueError(f"{k.size} k values are too few for {b.size} lags")
        ik = 1j * k[:, None]
        basis = ik / (ik + b[None])  # (n_k, L)
        A = np.vstack([basis.real, basis.imag])
        rhs = np.vstack([(Q - G0[None]).real, (Q - G0[None]).imag])
        G = np.linalg.lstsq(A, rhs, rcond=None)[0]
    else:
        G = np.zeros((0, G0.size))
    fit = GustRFA(G0, G, b, gust.b_ref, 0.0)
    scale = max(np.abs(Q).max(), 1e-300)
    fit.max_error = float(np.abs(fit.evaluate(k) - Q).max() / scale)
    return fit


@dataclass
class GustStateSpace:
    """State space from the gust velocity ``w_g`` [m/s] to the outputs.

    Attributes
    ----------
    a, b, c, d : ndarray
        ``x' = a x + b w_g``, ``y = c x + d w_g``.
    output_names, output_kinds : list of str
    speed_mps, q_pa, b_ref : float
    n_modes : int
    meta : dict
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    output_names: list
    output_kinds: list
    speed_mps: float
    q_pa: float
    b_ref: float
    n_modes: int
    meta: dict = field(default_factory=dict, repr=False)

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.a)

    def is_stable(self) -> bool:
        return bool(np.max(self.poles().real) < 0)

    def freqresp(self, omega) -> np.ndarray:
        """``H(j w)`` from ``w_g`` to each output, (n_w, n_out)."""
        w = np.atleast_1d(np.asarray(omega, float))
        n = self.a.shape[0]
        lhs = 1j * w[:, None, None] * np.eye(n) - self.a[None]
        x = np.linalg.solve(lhs, np.broadcast_to(self.b.astype(complex), (w.size,) + self.b.shape))
        return (self.c @ x)[:, :, 0] + self.d[:, 0][None]

    def select(self, outputs) -> GustStateSpace:
        """Same model with only the given output indices."""
        idx = [int(i) for i in np.atleast_1d(outputs)]
        return GustStateSpace(self.a, self.b, self.c[idx], self.d[idx],
                              [self.output_names[i] for i in idx],
                              [self.output_kinds[i] for i in idx], self.speed_mps, self.q_pa,
                              self.b_ref, self.n_modes, dict(self.meta))

    def to_dict(self) -> dict:
        return {"n_states": int(self.a.shape[0]), "outputs": list(self.output_names),
                "kinds": list(self.output_kinds), "speed_mps": self.speed_mps, "q_pa": self.q_pa,
                "b_ref_m": self.b_ref, "poles": [[float(p.real), float(p.imag)] for p in self.poles()],
                "meta": {k: v for k, v in self.meta.items() if isinstance(v, (int, float, str))}}


def gust_state_space(modal, table: GAFTable, gust: GustColumn, *, rho_kgm3: float, speed_mps: float,
                     outputs, mach: float | None = None, rfa=None, gust_rfa: GustRFA | None = None,
                     rfa_options: dict | None = None) -> GustStateSpace:
    """Aeroelastic state space with the gust input (RFA of ``Q`` and of ``Q_g``).

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
        Motion GAFs (``b_ref`` as the gust column's).
    gust : GustColumn
    rho_kgm3, speed_mps : float
        Flight condition.
    outputs : list of (name, kind, row)
        ``kind`` in ``{"displacement", "velocity", "acceleration"}``; ``row`` on the modes.
    mach : float, optional
        Mach number of the table (multi-Mach tables).
    rfa : RFA, optional
        Roger fit of ``table`` (default: :func:`lft_builders.aero.rfa.fit_roger` with
        ``rfa_options``, or no lags and no apparent-mass term for piston-theory tables).
    gust_rfa : GustRFA, optional
        Fit of the gust column (default: the RFA's lag roots).
    rfa_options : dict, optional

    Returns
    -------
    GustStateSpace
    """
    from lft_builders.aero.rfa import fit_roger

    n = modal.n_modes
    outs = _outputs(outputs, n)
    if abs(table.b_ref - gust.b_ref) > 1e-12 * table.b_ref:
        raise ValueError(f"table b_ref {table.b_ref} m differs from the gust column's {gust.b_ref} m")
    if gust.n_modes != n:
        raise ValueError(f"gust column has {gust.n_modes} modes, the modal model {n}")
    if rfa is None:
        opts = dict(rfa_options or {})
        if "A0" in table.meta and "A1" in table.meta and not opts:
            opts = {"betas": [], "drop_a2": True}  # exact for Q = A0 + ik A1
        rfa = fit_roger(table, **opts)
    if gust_rfa is None:
        gust_rfa = fit_gust_rfa(gust, rfa.betas)
    V = float(speed_mps)
    ae = aeroelastic_state_space(modal, rfa, rho_kgm3=rho_kgm3, speed_mps=V, mach=mach)
    q, b = ae.q_pa, ae.b_ref
    N, L = ae.A.shape[0], gust_rfa.betas.size
    minv = np.linalg.inv(ae.M_bar)
    A = np.zeros((N + L, N + L))
    A[:N, :N] = ae.A
    B = np.zeros((N + L, 1))
    B[n:2 * n, 0] = minv @ (q * (gust_rfa.G0 + gust_rfa.G.sum(axis=0)) / V)
    for l, (g, beta) in enumerate(zip(gust_rfa.G, gust_rfa.betas)):
        A[n:2 * n, N + l] = minv @ (-q * g * beta)
        A[N + l, N + l] = -beta * V / b
        B[N + l, 0] = 1.0 / b
    C = np.zeros((len(outs), N + L))
    D = np.zeros((len(outs), 1))
    for i, (_, kind, row) in enumerate(outs):
        if kind == "displacement":
            C[i, :n] = row
        elif kind == "velocity":
            C[i, n:2 * n] = row
        else:
            C[i] = row @ A[n:2 * n]
            D[i] = row @ B[n:2 * n]
    return GustStateSpace(A, B, C, D, [o[0] for o in outs], [o[1] for o in outs], V, q, b, n,
                          {"rfa_max_error": float(getattr(rfa, "max_error", np.nan)),
                           "gust_rfa_max_error": gust_rfa.max_error, "n_lags": int(rfa.n_lags),
                           "n_gust_lags": int(L), "rho_kgm3": float(rho_kgm3), "outputs": outs})


def gust_frequency_response(modal, table: GAFTable, gust: GustColumn, omega, *, rho_kgm3: float,
                            speed_mps: float, outputs, mach: float | None = None) -> np.ndarray:
    """Gust frequency response straight from the tables (no RFA), (n_w, n_out), per m/s of gust.

    ``H_eta = [-w^2 M + i w (C + C_g) + K - q Q(ik)]^-1 q Q_g(ik) / V`` (``C_g``: the viscous
    equivalent of the structural damping, as in the state space), then ``c H_eta``,
    ``i w c H_eta`` or ``-w^2 c H_eta`` by output kind.

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
    gust : GustColumn
    omega : array
        Frequencies [rad/s] with ``omega b_ref / V`` inside both tables.
    rho_kgm3, speed_mps : float
    outputs : list of (name, kind, row)
    mach : float, optional

    Returns
    -------
    complex ndarray (n_w, n_out)
    """
    n = modal.n_modes
    outs = _outputs(outputs, n)
    w = np.atleast_1d(np.asarray(omega, float))
    V = float(speed_mps)
    q = 0.5 * float(rho_kgm3) * V * V
    k = w * table.b_ref / V
    Q = table.interpolate(k, mach)
    Qg = gust.interpolate(w * gust.b_ref / V)
    C = modal.C + equivalent_viscous_damping(modal)
    lhs = (-w[:, None, None] ** 2 * modal.M[None] + 1j * w[:, None, None] * C[None] + modal.K[None]
           - q * Q)
    eta = np.linalg.solve(lhs, (q / V) * Qg[:, :, None])[:, :, 0]
    rows = np.array([o[2] for o in outs])
    fac = {"displacement": 1.0, "velocity": 1j, "acceleration": -1.0}
    pw = {"displacement": 0, "velocity": 1, "acceleration": 2}
    return np.stack([fac[kd] * w ** pw[kd] * (eta @ r) for _, kd, r in outs], axis=1) if rows.size \
        else np.zeros((w.size, 0))


def band_limited(gss: GustStateSpace, cutoff_hz: float) -> GustStateSpace:
    """Outputs passed through a 2nd-order Butterworth low-pass (makes every channel strictly proper).

    An acceleration output has a direct feedthrough from the gust and hence an infinite H2 norm;
    the filter (an accelerometer / analysis band) bounds it. Each output gets its own filter.

    Parameters
    ----------
    gss : GustStateSpace
    cutoff_hz : float
        Cut-off frequency [Hz].

    Returns
    -------
    GustStateSpace
    """
    if not (np.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise ValueError(f"cutoff_hz must be > 0, got {cutoff_hz!r}")
    wc = 2 * np.pi * float(cutoff_hz)
    af = np.array([[0.0, 1.0], [-wc * wc, -np.sqrt(2) * wc]])
    bf = np.array([[0.0], [wc * wc]])
    cf = np.array([[1.0, 0.0]])
    no, nx = gss.c.shape
    A = sla.block_diag(gss.a, *([af] * no))
    B = np.vstack([gss.b] + [bf * gss.d[i, 0] for i in range(no)])
    C = np.zeros((no, A.shape[0]))
    for i in range(no):
        s = nx + 2 * i
        A[s:s + 2, :nx] = bf @ gss.c[[i]]
        C[i, s:s + 2] = cf
    meta = {k: v for k, v in gss.meta.items() if k != "outputs"}  # rows no longer describe y
    meta["cutoff_hz"] = float(cutoff_hz)
    return GustStateSpace(A, B, C, np.zeros((no, 1)), [f"{nm} ({cutoff_hz:g} Hz band)" for nm in
                                                       gss.output_names], list(gss.output_kinds),
                          gss.speed_mps, gss.q_pa, gss.b_ref, gss.n_modes, meta)
