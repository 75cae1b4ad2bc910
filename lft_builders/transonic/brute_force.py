"""Brute-force side of mu-k: zero-damping points of concrete coefficient sets, sampled and polished.

For one concrete table ``Q(ik)`` the k-method's zero-damping condition ``det F(V, k) = 0`` with
``F = K - V^2 A(k)``, ``A = (k/b)^2 M + (rho/2) Q(ik)``, holds exactly where an eigenvalue ``mu``
of ``K^-1 A(k)`` is real and positive (then ``V = mu^(-1/2)``): ``g = Im mu / Re mu`` is the
k-method's artificial damping and ``V = (Re mu)^(-1/2)`` its speed. :func:`zero_damping_points`
evaluates all ``mu`` on a k grid at once (batched eigenvalues of ``n x n`` matrices), follows the
branches, and refines every sign change of ``g`` by Brent's method on the followed branch; at
``k = 0`` (if in range) a real positive ``mu`` is a divergence point. These are the same points
as :func:`lft_builders.flutter.k_method`'s, in both directions (onset and recovery), because
mu-k certifies the absence of *every* zero-damping point.

Examples
--------
>>> import numpy as np
>>> from lft_builders.structure.typical_section import TypicalSection
>>> ts = TypicalSection.hodges_pierce()
>>> tab = ts.gaf_table(np.linspace(0.0, 1.0, 11), theodorsen="hp")
>>> pts = zero_damping_points(ts.modal_model(), tab, None, rho_kgm3=ts.rho_kgm3)
>>> round(min(p["speed_mps"] for p in pts), 3)
2.17
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq, minimize

from lft_builders.aero.table import GAFTable
from lft_builders.modal import ModalModel

__all__ = ["perturbed_table", "zero_damping_points", "unstable_speed_at", "edge_points", "brute_force_flutter"]


def perturbed_table(table: GAFTable, mach, *, d_m: float = 0.0, d_c: complex = 0.0, cm_percent: float = 0.0,
                    disc: float = 0.0, reference: GAFTable | None = None) -> GAFTable:
    """Single-Mach table ``Q + p dM E Q_tt + w dc (Q - Q_ref)`` at fixed coefficient values.

    Parameters
    ----------
    table : GAFTable
        The tabulated ``Q(ik)``.
    mach : float or None
        Mach number of the table (single-Mach tables: None).
    d_m : float
        Normalised real coefficient ``dM`` in [-1, 1].
    d_c : complex
        Normalised complex coefficient ``dc`` in the unit disc.
    cm_percent : float
        +- relative uncertainty ``p`` [%] of the torsion-torsion GAF (C_Mtheta).
    disc : float
        Radius ``w`` of the complex disc on the increment ``Q - reference``.
    reference : GAFTable, optional
        Linear-theory table ``Q_ref`` (needed when ``disc > 0``).

    Returns
    -------
    GAFTable
    """
    t = table.at_mach(mach)
    Q = t.Q[0].copy()
    n = t.n_modes
    Q[:, n - 1, n - 1] *= 1.0 + (cm_percent / 100.0) * d_m
    if disc and d_c:
        if reference is None:
            raise ValueError("a disc on the increment needs the reference table")
        Qr = reference.interpolate(t.k, mach)
        Q = Q + disc * d_c * (t.Q[0] - Qr)
    return GAFTable(t.k, Q, t.b_ref, None if mach is None else float(mach), names=t.names,
                    source=t.source + " (perturbed)")


def _mus(Kinv, M, table, mach, h, k):
    """Eigenvalues of ``K^-1 A(k)`` for an array of k: (n_k, n)."""
    b = table.b_ref
    A = (np.asarray(k)[:, None, None] / b) ** 2 * M + h * table.interpolate(k, mach)
    return np.linalg.eigvals(Kinv @ A)


def _follow(mus):
    """Reorder the columns of (n_k, n) eigenvalues so each column is one continuous branch."""
    from scipy.optimize import linear_sum_assignment

    out = mus.copy()
    for i in range(1, out.shape[0]):
        cost = np.abs(out[i - 1][:, None] - out[i][None, :])
        _, col = linear_sum_assignment(cost)
        out[i] = out[i][col]
    return out


def zero_damping_points(modal: ModalModel, table: GAFTable, mach=None, *, rho_kgm3: float, k_range=None,
                        n_k: int = 400) -> list[dict]:
    """Every zero-damping point (``g = 0``, any direction) of the k-method inside ``k_range``.

    Parameters
    ----------
    modal : ModalModel
        ``M``, ``K`` of the structure.
    table : GAFTable
        The (concrete) aerodynamic table.
    mach : float or None
        Mach number of the table.
    rho_kgm3 : float
        Air density [kg/m^3].
    k_range : (float, float), optional
        Default: the table's k range.
    n_k : int
        Grid points (log-spaced from ``1e-3 k_max`` or ``k_min``, whichever is larger).

    Returns
    -------
    list of dict
        ``speed_mps``, ``k``, ``frequency_rad_s``, ``branch`` (column index), ``onset`` (``g``
        rises through 0 as k falls, i.e. as the speed grows: the k-method's flutter onset;
        ``None`` for a divergence point at k = 0).
    """
    lo, hi = (float(table.k[0]), float(table.k[-1])) if k_range is None else map(float, k_range)
    Kinv, M, h, b = np.linalg.inv(modal.K), modal.M, 0.5 * float(rho_kgm3), table.b_ref
    pts = []
    if lo <= 0.0:
        for mu0 in np.linalg.eigvals(Kinv @ (h * table.interpolate(0.0, mach))):
            if mu0.real > 0 and abs(mu0.imag) <= 1e-9 * abs(mu0):
                pts.append({"speed_mps": float(mu0.real ** -0.5), "k": 0.0, "frequency_rad_s": 0.0,
                            "branch": -1, "onset": None})
    ks = np.geomspace(max(lo, 1e-3 * hi), hi, int(n_k))[::-1]  # descending k: increasing speed
    mus = _follow(_mus(Kinv, M, table, mach, h, ks))
    with np.errstate(divide="ignore", invalid="ignore"):
        g = np.where(mus.real > 0, mus.imag / mus.real, np.nan)
    for j in range(mus.shape[1]):
        for i in np.flatnonzero(np.isfinite(g[:-1, j]) & np.isfinite(g[1:, j])
                                & (np.sign(g[:-1, j]) != np.sign(g[1:, j]))):
            ref = mus[i, j]

            def gk(k, ref=ref):
                m = _mus(Kinv, M, table, mach, h, [k])[0]
                m = m[np.argmin(np.abs(m - ref))]
                return m.imag / m.real if m.real > 0 else np.nan

            try:
                kz = brentq(gk, ks[i + 1], ks[i], xtol=1e-13, rtol=1e-12)
            except (ValueError, RuntimeError):
                continue
            m = _mus(Kinv, M, table, mach, h, [kz])[0]
            m = m[np.argmin(np.abs(m - ref))]
            V = float(m.real ** -0.5)
            pts.append({"speed_mps": V, "k": float(kz), "frequency_rad_s": float(kz * V / b), "branch": int(j),
                        "onset": bool(g[i + 1, j] > g[i, j])})
    return pts


def unstable_speed_at(modal: ModalModel, table: GAFTable, mach=None, *, rho_kgm3: float, k: float) -> float:
    """Lowest k-method speed ``V = (Re mu)^(-1/2)`` of a branch with ``g > 0`` at reduced frequency k.

    ``g > 0`` at the table's largest k means that branch is already unstable there: its flutter
    point (if any) lies at a higher k, outside the table, at a speed the table cannot give.

    Parameters
    ----------
    modal : ModalModel
        ``M``, ``K`` of the structure.
    table : GAFTable
        The (concrete) aerodynamic table.
    mach : float or None
        Mach number of the table.
    rho_kgm3 : float
        Air density [kg/m^3].
    k : float
        Reduced frequency (> 0, inside the table).

    Returns
    -------
    float
        That speed [m/s], or inf when every branch has ``g <= 0`` at k.
    """
    m = _mus(np.linalg.inv(modal.K), modal.M, table, mach, 0.5 * float(rho_kgm3), [float(k)])[0]
    m = m[(m.real > 0) & (m.imag > 0)]
    return float(np.min(m.real ** -0.5)) if m.size else np.inf


def _edge_g(modal, table, mach, rho, k):
    """Largest damping ``g`` over the branches at k, and that branch's speed."""
    m = _mus(np.linalg.inv(modal.K), modal.M, table, mach, 0.5 * float(rho), [float(k)])[0]
    m = m[m.real > 0]
    if not m.size:
        return -np.inf, np.nan
    j = int(np.argmax(m.imag / m.real))
    return float(m[j].imag / m[j].real), float(m[j].real ** -0.5)


def edge_points(modal, table, mach, *, rho_kgm3, k, sets, opts):
    """Zero-damping points exactly at ``k`` on the segments between sets stable and unstable there.

    The admissible set is convex, so the segment between two sets is admissible; where the largest
    branch damping ``g`` at ``k`` is positive for one end and negative for the other, Brent's method
    finds the set on the segment with ``g = 0`` there: ``det F = 0`` at ``k`` (the end of the range
    when the table's branch is already unstable there, which the sign changes in k never see).

    Parameters
    ----------
    modal, table, mach, rho_kgm3 : as in :func:`zero_damping_points`
    k : float
        The reduced frequency (the upper end of the range).
    sets : list of (float, complex)
        Sampled ``(dM, dc)``.
    opts : dict
        ``cm_percent``, ``disc``, ``reference`` of :func:`perturbed_table`.

    Returns
    -------
    list of dict
        As :func:`zero_damping_points` (``onset`` None), plus ``dM`` and ``dc``.
    """
    def g_of(dm, dc):
        return _edge_g(modal, perturbed_table(table, mach, d_m=dm, d_c=dc, **opts), mach, rho_kgm3, k)

    gs = [g_of(*x)[0] for x in sets]
    up = [x for x, g in zip(sets, gs) if g > 0]
    down = [x for x, g in zip(sets, gs) if np.isfinite(g) and g < 0]
    out = []
    for u in up:
        for d in down:
            def at(t, u=u, d=d):
                return u[0] + t * (d[0] - u[0]), u[1] + t * (d[1] - u[1])

            try:
                t = brentq(lambda t: g_of(*at(t))[0], 0.0, 1.0, xtol=1e-12)
            except (ValueError, RuntimeError):
                continue
            dm, dc = at(t)
            V = g_of(dm, dc)[1]
            out.append({"speed_mps": V, "k": float(k), "frequency_rad_s": float(k * V / table.b_ref),
                        "branch": -1, "onset": None, "dM": float(dm), "dc": complex(dc)})
    return out


def brute_force_flutter(modal, table, mach, *, rho_kgm3, cm_percent=20.0, disc=0.2, reference=None,
                        k_range=None, n_dm=5, n_phase=12, polish=True, n_k=400):
    """Lowest zero-damping speed over a grid of coefficient sets (dM, dc), then a local polish.

    Parameters
    ----------
    modal : ModalModel
        ``M``, ``K`` of the structure.
    table : GAFTable
        The nominal table.
    mach : float or None
        Mach number of the table.
    rho_kgm3 : float
        Air density [kg/m^3].
    cm_percent : float
        +- relative uncertainty [%] of the torsion-torsion GAF (C_Mtheta).
    disc : float
        Radius of the complex disc on the increment ``Q - reference``.
    reference : GAFTable, optional
        Linear-theory table (needed when ``disc > 0``).
    k_range : (float, float), optional
        Reduced-frequency range of the points counted (default: the table's).
    n_dm, n_phase : int
        Grid: dM values and disc phases (on |dc| = 1, plus dc = 0).
    polish : bool
        Refine the lowest sample by Nelder-Mead on (dM, |dc|, arg dc) inside the admissible set.
    n_k : int
        k grid of :func:`zero_damping_points`.

    Returns
    -------
    (samples, best, edge) : list of float, dict, float
        Every sample's lowest zero-damping speed [m/s] (inf: none in range); the lowest set
        (``speed_mps``, ``dM``, ``dc``, ``k``, ``frequency_rad_s``, ``onset``); the lowest
        :func:`unstable_speed_at` the upper end of ``k_range`` over the samples (inf: none).
    """
    k_range = (table.k[0], table.k[-1]) if k_range is None else k_range
    opts = dict(cm_percent=cm_percent, disc=disc, reference=reference)

    edge = [np.inf]

    def lowest(dm, dc):
        t = perturbed_table(table, mach, d_m=dm, d_c=dc, **opts)
        edge[0] = min(edge[0], unstable_speed_at(modal, t, mach, rho_kgm3=rho_kgm3, k=k_range[1]))
        pts = zero_damping_points(modal, t, mach, rho_kgm3=rho_kgm3, k_range=k_range, n_k=n_k)
        p = min(pts, key=lambda q: q["speed_mps"], default=None)
        if p is None:
            return {"speed_mps": np.inf}
        return {"speed_mps": p["speed_mps"], "dM": float(dm), "dc": complex(dc), "k": p["k"],
                "frequency_rad_s": p["frequency_rad_s"], "onset": p["onset"]}

    dms = np.linspace(-1, 1, n_dm) if cm_percent else [0.0]
    dcs = [0.0] + ([np.exp(2j * np.pi * j / n_phase) for j in range(n_phase)] if disc else [])
    samples, best = [], {"speed_mps": np.inf}
    for dm in dms:
        for dc in dcs:
            r = lowest(dm, dc)
            samples.append(float(r["speed_mps"]))
            if r["speed_mps"] < best["speed_mps"]:
                best = r
    if np.isfinite(edge[0]):  # a branch unstable at the range's end: its g = 0 sets at that end
        for p in edge_points(modal, table, mach, rho_kgm3=rho_kgm3, k=k_range[1],
                             sets=[(dm, dc) for dm in dms for dc in dcs], opts=opts):
            if p["speed_mps"] < best["speed_mps"]:
                best = {key: p[key] for key in ("speed_mps", "dM", "dc", "k", "frequency_rad_s", "onset")}
    if polish and np.isfinite(best["speed_mps"]) and (cm_percent or disc):
        def point(x):
            dm = float(np.clip(x[0], -1, 1)) if cm_percent else 0.0
            dc = float(np.clip(x[1], 0, 1)) * np.exp(1j * x[2]) if disc else 0.0
            return dm, dc

        x0 = [best["dM"], abs(best["dc"]), float(np.angle(best["dc"]))]
        res = minimize(lambda x: lowest(*point(x))["speed_mps"], x0, method="Nelder-Mead",
                       options={"maxfev": 80, "xatol": 1e-4, "fatol": 1e-4})
        r = lowest(*point(res.x))
        if r["speed_mps"] < best["speed_mps"]:
            best = r
    return samples, best, edge[0]
