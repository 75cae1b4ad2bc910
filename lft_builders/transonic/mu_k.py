"""mu-k: certified robust flutter speed on tabulated Q(ik), without a rational approximation.

At reduced frequency ``k`` (``= omega b / V``) and fixed density the k-method's flutter condition
(zero artificial damping) is ``det F = 0`` with::

    F(V, k, delta) = K - V^2 A(k, delta),    A = (k/b)^2 M + (rho/2) Q(ik, delta)

Between two tabulated reduced frequencies the table is interpolated linearly (the interpolation
model of :meth:`GAFTable.interpolate`), so on a k-interval ``A`` is a polynomial of degree 2 in
``k``; with the aerodynamic uncertainty of Lind & Brenner (Robust Aeroservoelastic Stability
Analysis, Springer 1999: additive and multiplicative operators on the generalised aerodynamic
forces) it is affine in the uncertain coefficients::

    Q(ik, delta) = Q(ik) + p dM E_tt Q_tt(ik) + w dc [Q(ik) - Q_ref(ik)]

``dM`` real in [-1, 1] (``p`` = relative uncertainty of the torsion-torsion term, i.e. of
``C_Mtheta``), ``dc`` a complex scalar in the unit disc (``w`` = radius relative to the increment
of the table over a reference linear theory ``Q_ref``). Writing ``k = k_c + k_r kappa``
(``kappa`` in [-1, 1]) and ``v = V^2 / V_max^2`` in ``[0, t]``, ``det F = 0`` iff
``det(I - N diag(Delta_X, v I)) = 0`` where ``N`` is the realisation of ``V_max^2 K^-1 A`` as an
LFT in ``Delta_X = diag(kappa I, dM, dc I)`` (exact products, no reduction).
:func:`mulft.real.matrix_margin.certified_matrix_margin` then proves ``det F != 0`` for all
``V <= V_max sqrt(t)``, all k in the interval and all admissible coefficients (the set contains
``v = 0``, so the certificate also proves the realisation well posed).

What is certified: no flutter (no real root of ``det F`` at zero damping) below the reported
speed, for every k in ``[k_min, k_max]`` of the table and every coefficient set of the model,
**for the piecewise-linear interpolant of the table**. Flutter with k outside the table and the
error of the interpolant itself are not covered (the disc ``w`` may be sized to cover the latter).

Examples
--------
>>> import numpy as np
>>> from lft_builders.structure.typical_section import TypicalSection
>>> ts = TypicalSection.hodges_pierce()
>>> tab = ts.gaf_table(np.linspace(0.0, 1.0, 11), theodorsen="hp")
>>> r = mu_k_flutter(ts.modal_model(), tab, rho_kgm3=ts.rho_kgm3, speed_max_mps=4.0, cm_percent=0, disc=0)
>>> r.certified, round(r.reached_speed_mps, 3), r.speed_mps <= r.reached_speed_mps <= 1.0101 * r.speed_mps
(True, 2.17, True)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mulft.blocks import BlockStructure, ComplexScalar, RealScalar
from mulft.lft import LFT
from mulft.real.matrix_margin import certified_matrix_margin, certify_matrix_interval

from lft_builders.aero.table import GAFTable
from lft_builders.modal import ModalModel

__all__ = ["MuKResult", "interval_lft", "mu_k_flutter", "perturbed_table", "brute_force_flutter"]


def _unit(name, kind="real"):
    blk = RealScalar(name) if kind == "real" else ComplexScalar(name)
    return LFT([[0.0]], [[1.0]], [[1.0]], [[0.0]], BlockStructure([blk]))


def _tt(n):
    E = np.zeros((n, n))
    E[-1, -1] = 1.0
    return E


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
    Q = Q + (cm_percent / 100.0) * d_m * Q * _tt(n)[None]
    if disc and d_c:
        if reference is None:
            raise ValueError("a disc on the increment needs the reference table")
        Qr = reference.interpolate(t.k, mach)
        Q = Q + disc * d_c * (t.Q[0] - Qr)
    return GAFTable(t.k, Q, t.b_ref, None if mach is None else float(mach), names=t.names,
                    source=t.source + " (perturbed)")


def interval_lft(modal: ModalModel, table: GAFTable, mach, k_a: float, k_b: float, *, rho_kgm3: float,
                 speed_max_mps: float, cm_percent: float = 20.0, disc: float = 0.2,
                 reference: GAFTable | None = None):
    """``(N, structure)`` of the module docstring on ``[k_a, k_b]`` (inside one table segment).

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
    mach : float or None
    k_a, k_b : float
        Reduced-frequency interval, ``k_a < k_b``, not straddling a tabulated k.
    rho_kgm3, speed_max_mps : float
        Density and the speed scale ``V_max`` (``v = V^2 / V_max^2``).
    cm_percent, disc : float
        Uncertainty sizes (0 leaves the block out).
    reference : GAFTable, optional
        Linear-theory table for the increment disc.

    Returns
    -------
    N : ndarray, structure : BlockStructure
    """
    n, b = modal.n_modes, table.b_ref
    Qa, Qb = table.interpolate(k_a, mach), table.interpolate(k_b, mach)
    kc, kr = 0.5 * (k_a + k_b), 0.5 * (k_b - k_a)
    Qc, Sr = 0.5 * (Qa + Qb), 0.5 * (Qb - Qa)  # Q(k) = Qc + kappa Sr
    h = 0.5 * rho_kgm3
    Kinv = np.linalg.inv(modal.K) * speed_max_mps**2
    M = modal.M / b**2
    kap = _unit("kappa")
    A = (kc**2 * M + h * Qc) + kap * ((2 * kc * kr * M + h * Sr) + kap * (kr**2 * M))
    if cm_percent:
        E, p = _tt(n), cm_percent / 100.0
        A = A + _unit("dM") * (h * p * (E * Qc) + kap * (h * p * (E * Sr)))
    if disc:
        if reference is None:
            raise ValueError("a disc on the increment needs the reference table")
        Ra, Rb = reference.interpolate(k_a, mach), reference.interpolate(k_b, mach)
        Dc, Ds = Qc - 0.5 * (Ra + Rb), Sr - 0.5 * (Rb - Ra)
        A = A + _unit("dc", "complex") * (h * disc * Dc + kap * (h * disc * Ds))
    X = Kinv @ A
    st = BlockStructure(list(X.structure) + [RealScalar("v", n)])
    N = np.block([[X.M11, X.M12], [X.M21, X.M22]])
    return N, st


@dataclass
class MuKResult:
    """mu-k robust flutter speed (module docstring for what is certified).

    Attributes
    ----------
    speed_mps : float
        Certified: no flutter below it for k in ``k_range`` and every admissible coefficient set
        (0 when nothing could be certified; ``speed_max_mps`` when all of it was).
    reached_speed_mps : float
        Lowest k-method flutter speed over the sampled and polished coefficient sets (each one a
        k-method solution of a concrete table: verified); inf when none flutters in the k range.
    worst : dict
        That set: ``dM``, ``dc`` (normalised), flutter ``k`` and ``frequency_rad_s``.
    certified : bool
    samples_mps : list
        k-method flutter speed of every brute-force sample (inf: none in range).
    k_range : (float, float)
    speed_max_mps : float
        Search limit [m/s].
    mach : float or None
        Mach number of the table.
    uncertainty : dict
        The coefficient uncertainty (``cm_percent``, ``disc``).
    intervals : list of dict
        ``k_a``, ``k_b``, ``certified_speed_mps`` per k-interval.
    n_mu : int
        Number of mu computations spent.
    """

    speed_mps: float
    reached_speed_mps: float
    worst: dict
    certified: bool
    k_range: tuple
    speed_max_mps: float
    mach: float | None
    uncertainty: dict
    samples_mps: list = field(default_factory=list, repr=False)
    intervals: list = field(default_factory=list, repr=False)
    n_mu: int = 0

    @property
    def gap(self) -> float:
        return self.reached_speed_mps / self.speed_mps - 1 if self.speed_mps > 0 else np.inf

    def to_dict(self) -> dict:
        f = (lambda x: float(x) if np.isfinite(x) else None)
        return {"speed_mps": f(self.speed_mps), "reached_speed_mps": f(self.reached_speed_mps),
                "gap": f(self.gap), "certified": bool(self.certified), "worst": self.worst,
                "k_range": list(self.k_range), "speed_max_mps": self.speed_max_mps, "mach": self.mach,
                "uncertainty": self.uncertainty, "n_mu": self.n_mu,
                "samples_min_mps": f(min(self.samples_mps, default=np.inf)),
                "n_samples": len(self.samples_mps), "intervals": self.intervals}


def _kmethod_speed(modal, table, mach, rho, k_lo, k_hi, **pert):
    """Lowest g = 0 crossing (k-method) of the perturbed table inside [k_lo, k_hi]: (V, k, omega)."""
    from lft_builders.flutter import k_method

    t = perturbed_table(table, mach, **pert)
    r = k_method(modal, t, np.geomspace(max(k_lo, 1e-3 * k_hi), k_hi, 160), rho_kgm3=rho, mach=mach)
    pts = [p for p in r.flutter_points if k_lo <= p.k <= k_hi]
    if not pts:
        return np.inf, np.nan, np.nan
    p = min(pts, key=lambda q: q.speed_mps)
    return p.speed_mps, p.k, 2 * np.pi * p.frequency_hz


def brute_force_flutter(modal, table, mach, *, rho_kgm3, cm_percent=20.0, disc=0.2, reference=None,
                        k_range=None, n_dm=5, n_phase=12, polish=True):
    """k-method flutter speed over a grid of coefficient sets (dM, dc), then a local polish.

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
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
        Reduced-frequency range of the flutter points counted (default: the table's).
    n_dm, n_phase : int
        Grid: dM values and disc phases (on |dc| = 1, plus dc = 0).
    polish : bool
        Refine the lowest sample by Nelder-Mead.

    Returns
    -------
    (samples, best) : list of float, dict
        Every sample's flutter speed [m/s] (inf: none in range) and the lowest set
        (``speed_mps``, ``dM``, ``dc``, ``k``, ``frequency_rad_s``), polished by Nelder-Mead
        on (dM, |dc|, arg dc) inside the admissible set.
    """
    k_lo, k_hi = (table.k[0], table.k[-1]) if k_range is None else k_range
    dms = np.linspace(-1, 1, n_dm) if cm_percent else [0.0]
    dcs = [0.0] + ([np.exp(2j * np.pi * j / n_phase) for j in range(n_phase)] if disc else [])
    opts = dict(cm_percent=cm_percent, disc=disc, reference=reference)
    samples, best = [], {"speed_mps": np.inf}
    for dm in dms:
        for dc in dcs:
            V, k, w = _kmethod_speed(modal, table, mach, rho_kgm3, k_lo, k_hi, d_m=dm, d_c=dc, **opts)
            samples.append(float(V))
            if V < best["speed_mps"]:
                best = {"speed_mps": float(V), "dM": float(dm), "dc": complex(dc), "k": float(k),
                        "frequency_rad_s": float(w)}
    if polish and np.isfinite(best["speed_mps"]) and (cm_percent or disc):
        from scipy.optimize import minimize

        def point(x):
            dm = float(np.clip(x[0], -1, 1)) if cm_percent else 0.0
            dc = float(np.clip(x[1], 0, 1)) * np.exp(1j * x[2]) if disc else 0.0
            return dm, dc

        def f(x):
            dm, dc = point(x)
            return _kmethod_speed(modal, table, mach, rho_kgm3, k_lo, k_hi, d_m=dm, d_c=dc, **opts)[0]

        x0 = [best["dM"], abs(best["dc"]), float(np.angle(best["dc"]))]
        res = minimize(f, x0, method="Nelder-Mead", options={"maxfev": 60, "xatol": 1e-3, "fatol": 1e-3})
        dm, dc = point(res.x)
        V, k, w = _kmethod_speed(modal, table, mach, rho_kgm3, k_lo, k_hi, d_m=dm, d_c=dc, **opts)
        if V < best["speed_mps"]:
            best = {"speed_mps": float(V), "dM": dm, "dc": complex(dc), "k": float(k), "frequency_rad_s": float(w)}
    return samples, best


def mu_k_flutter(modal: ModalModel, table: GAFTable, mach=None, *, rho_kgm3: float, speed_max_mps: float,
                 cm_percent: float = 20.0, disc: float = 0.2, reference: GAFTable | None = None,
                 k_range=None, target_gap: float = 0.005, max_depth: int = 3, max_bisect: int = 4,
                 n_dm: int = 5, n_phase: int = 12) -> MuKResult:
    """Certified robust flutter speed over the table's k range (mu on k-intervals) with its reached set.

    The reached (upper) side comes first, from :func:`brute_force_flutter`; then every k-interval
    (the table's segments, split up to ``max_depth`` times where needed) is certified flutter-free
    up to ``V_reach / (1 + target_gap)`` by one mu upper bound (bisection on the interval's speed,
    ``max_bisect`` steps, where that fails).

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
    mach : float, optional
        Mach number of the table (single-Mach tables: None).
    rho_kgm3 : float
    speed_max_mps : float
        Search limit [m/s] (the certified speed is capped there).
    cm_percent : float
        +- relative uncertainty [%] of the torsion-torsion GAF (C_Mtheta).
    disc : float
        Radius of the complex disc on the increment ``Q - reference`` (0: none).
    reference : GAFTable, optional
        Linear-theory table (needed when ``disc > 0``).
    k_range : (float, float), optional
        Default: the whole table ``[k_0, k_last]``.
    target_gap : float
        Certification level ``V_reach / (1 + target_gap)``.
    max_depth, max_bisect : int
        Interval splitting and per-interval bisection budgets.
    n_dm, n_phase : int
        Brute-force grid: dM values and disc phases (on |dc| = 1, plus dc = 0).

    Returns
    -------
    MuKResult
    """
    kt = table.k
    lo, hi = (float(kt[0]), float(kt[-1])) if k_range is None else (float(k_range[0]), float(k_range[1]))
    if not (kt[0] - 1e-12 <= lo < hi <= kt[-1] + 1e-12):
        raise ValueError(f"k_range [{lo}, {hi}] must lie inside the table's [{kt[0]}, {kt[-1]}]")
    samples, best = brute_force_flutter(modal, table, mach, rho_kgm3=rho_kgm3, cm_percent=cm_percent, disc=disc,
                                        reference=reference, k_range=(lo, hi), n_dm=n_dm, n_phase=n_phase)
    V_reach = best["speed_mps"]
    V_goal = min(speed_max_mps, V_reach / (1 + target_gap))
    opts = dict(rho_kgm3=rho_kgm3, speed_max_mps=speed_max_mps, cm_percent=cm_percent, disc=disc,
                reference=reference)
    edges = np.unique(np.concatenate([[lo, hi], kt[(kt > lo) & (kt < hi)]]))
    todo = [(a, b, 0) for a, b in zip(edges[:-1], edges[1:])]
    done, n_mu = [], 0
    while todo:
        a, b, depth = todo.pop(0)
        N, st = interval_lft(modal, table, mach, a, b, **opts)
        n_mu += 1
        if certify_matrix_interval(N, st, "v", 0.0, (V_goal / speed_max_mps) ** 2):
            done.append({"k_a": float(a), "k_b": float(b), "certified_speed_mps": float(V_goal)})
            continue
        if depth < max_depth:
            m = 0.5 * (a + b)
            todo[:0] = [(a, m, depth + 1), (m, b, depth + 1)]
            continue
        v_lo, v_hi = 0.0, V_goal
        for _ in range(max_bisect):
            v = 0.5 * (v_lo + v_hi)
            n_mu += 1
            if certify_matrix_interval(N, st, "v", 0.0, (v / speed_max_mps) ** 2):
                v_lo = v
            else:
                v_hi = v
        done.append({"k_a": float(a), "k_b": float(b), "certified_speed_mps": float(v_lo)})
    cert = min(d["certified_speed_mps"] for d in done)
    if cert < V_goal * (1 - 1e-9):  # reached side from mu lower bounds on the critical interval
        crit = min(done, key=lambda d: d["certified_speed_mps"])
        N, st = interval_lft(modal, table, mach, crit["k_a"], crit["k_b"], **opts)
        mm = certified_matrix_margin(N, st, "v", t_max=(V_goal / speed_max_mps) ** 2, rtol=2 * target_gap,
                                     max_trials=4, mu_options={"max_time": 10.0})
        n_mu += mm.n_mu
        if mm.certified:
            cert = min(cert, max(cert, speed_max_mps * np.sqrt(mm.lower)))
            crit["certified_speed_mps"] = max(crit["certified_speed_mps"], speed_max_mps * np.sqrt(mm.lower))
            cert = min(d["certified_speed_mps"] for d in done)
        if np.isfinite(mm.upper):
            kc, kr = 0.5 * (crit["k_a"] + crit["k_b"]), 0.5 * (crit["k_b"] - crit["k_a"])
            vals = {key: complex(v) for key, v in mm.values.items()}
            V = speed_max_mps * np.sqrt(mm.upper)
            k = kc + kr * vals.get("kappa", 0).real
            dm, dc = vals.get("dM", 0).real, vals.get("dc", 0)
            Q = perturbed_table(table, mach, d_m=dm, d_c=dc, cm_percent=cm_percent, disc=disc,
                                reference=reference).interpolate(k)
            F = modal.K - V**2 * ((k / table.b_ref) ** 2 * modal.M + 0.5 * rho_kgm3 * Q)
            sv = np.linalg.svd(F, compute_uv=False)
            if V < V_reach and sv[-1] <= 1e-8 * sv[0]:  # verified: a zero-damping point of that set
                V_reach, V_goal = float(V), float(V)
                best = {"speed_mps": V_reach, "dM": float(dm), "dc": complex(dc), "k": float(k),
                        "frequency_rad_s": float(k * V / table.b_ref), "source": "mu lower bound (det F = 0)"}
    worst = {k: v for k, v in best.items() if k != "speed_mps"}
    if "dc" in worst:
        worst["dc"] = {"real": float(np.real(worst["dc"])), "imag": float(np.imag(worst["dc"]))}
    return MuKResult(float(cert), float(V_reach), worst, bool(cert > 0), (lo, hi), float(speed_max_mps),
                     None if mach is None else float(mach),
                     {"cm_percent": cm_percent, "disc": disc,
                      "reference": None if reference is None else reference.source},
                     samples, done, n_mu)
