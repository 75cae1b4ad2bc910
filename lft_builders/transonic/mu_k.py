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
``det(I - N diag(Delta_X, v I)) = 0`` where ``N`` is a realisation of ``V_max^2 K^-1 A`` as an
LFT in ``Delta_X = diag(kappa I_2n, dM, dc I_n)`` (:func:`interval_lft`: minimal, written out
channel by channel; ``n`` modes).
:func:`mulft.real.matrix_margin.certify_matrix_interval` then proves ``det F != 0`` for all
``V <= V_max sqrt(t)``, all k in the interval and all admissible coefficients (the set contains
``v = 0``, so the certificate also proves the realisation well posed);
:func:`mulft.real.matrix_margin.certified_matrix_margin` adds the mu lower bound's verified
singular points.

What is certified: no zero-damping point (no real root of ``det F``, flutter onset or recovery
alike) below the reported speed, for every k in the k range (default: the table's) and every
coefficient set of the model, **for the piecewise-linear interpolant of the table**. Flutter with
k outside the range and the error of the interpolant itself are not covered (the disc ``w`` may
be sized to cover the latter). When an admissible set is already unstable at the upper end of the
range (:attr:`MuKResult.edge_unstable_mps`), its flutter point lies above the range and the
certified number is *not* a robust flutter speed: :attr:`MuKResult.flutter_speed_mps` is then None.

Examples
--------
>>> import numpy as np
>>> from lft_builders.structure.typical_section import TypicalSection
>>> ts = TypicalSection.hodges_pierce()
>>> tab = ts.gaf_table(np.linspace(0.0, 1.0, 6), theodorsen="hp")
>>> r = mu_k_flutter(ts.modal_model(), tab, rho_kgm3=ts.rho_kgm3, speed_max_mps=4.0, cm_percent=0, disc=0,
...                  k_range=(0.28, 0.32))
>>> r.certified, round(r.reached_speed_mps, 3), r.speed_mps <= r.reached_speed_mps <= 1.0051 * r.speed_mps
(True, 2.156, True)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mulft.blocks import BlockStructure, ComplexScalar, RealScalar
from mulft.real.matrix_margin import certified_matrix_margin, certify_matrix_interval

from lft_builders.aero.table import GAFTable
from lft_builders.transonic.brute_force import brute_force_flutter, perturbed_table
from lft_builders.modal import ModalModel

__all__ = ["MuKResult", "interval_lft", "mu_k_flutter", "perturbed_table", "brute_force_flutter"]


def _tt(n):
    E = np.zeros((n, n))
    E[-1, -1] = 1.0
    return E


def interval_lft(modal: ModalModel, table: GAFTable, mach, k_a: float, k_b: float, *, rho_kgm3: float,
                 speed_max_mps: float, cm_percent: float = 20.0, disc: float = 0.2,
                 reference: GAFTable | None = None):
    """``(N, structure)`` of the module docstring on ``[k_a, k_b]`` (inside one table segment).

    A minimal realisation, written out channel by channel (``n`` modes; ``x`` the loop signal of
    the speed block, ``W = V_max^2 K^-1``)::

        w1 = kappa x                       (kappa, n)
        w2 = kappa w1 = kappa^2 x          (kappa, n)
        w3 = dM (r0 x + r1 w1)             (dM, 1: the C_Mtheta term Q_tt has rank one)
        w4 = dc (D0 x + D1 w1)             (dc, n)
        W (A0 x + A1 w1 + A2 w2 + e w3 + w4) = V_max^2 K^-1 A(k, dM, dc) x

    so the structure is ``diag(kappa I_2n, dM, dc I_n, v I_n)`` (``dM``, ``dc`` left out when their
    size is 0); the inner loop is strictly lower triangular (always well posed).

    Parameters
    ----------
    modal : ModalModel
        Structural model (``M``, ``K``).
    table : GAFTable
        The tabulated ``Q(ik)``.
    mach : float or None
        Mach number of the table.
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
    W = np.linalg.inv(modal.K) * speed_max_mps**2
    M = modal.M / b**2
    A0, A1, A2 = kc**2 * M + h * Qc, 2 * kc * kr * M + h * Sr, kr**2 * M
    # channels (one entry per block): (block, z-row on w1, z-row on x, its column into the v row)
    chans = []
    if cm_percent:
        p = cm_percent / 100.0
        E = _tt(n)[-1:]  # the torsion-torsion entry only: dM Q_tt e_t e_t^T
        chans.append((RealScalar("dM"), h * p * Sr[-1, -1] * E, h * p * Qc[-1, -1] * E, W[:, -1:]))
    if disc:
        if reference is None:
            raise ValueError("a disc on the increment needs the reference table")
        Ra, Rb = reference.interpolate(k_a, mach), reference.interpolate(k_b, mach)
        Dc, Ds = Qc - 0.5 * (Ra + Rb), Sr - 0.5 * (Rb - Ra)
        chans.append((ComplexScalar("dc", n), h * disc * Ds, h * disc * Dc, W))
    m = sum(blk.rows for blk, *_ in chans)
    nt = 2 * n + m + n  # w1, w2, channels, x
    N = np.zeros((nt, nt), dtype=complex)
    ix = slice(2 * n + m, nt)
    N[0:n, ix] = np.eye(n)  # z1 = x
    N[n:2 * n, 0:n] = np.eye(n)  # z2 = w1
    N[ix, 0:n], N[ix, n:2 * n], N[ix, ix] = W @ A1, W @ A2, W @ A0
    r = 2 * n
    for blk, zw1, zx, col in chans:
        rs = slice(r, r + blk.rows)
        N[rs, 0:n], N[rs, ix], N[ix, rs] = zw1, zx, col
        r += blk.rows
    st = BlockStructure([RealScalar("kappa", 2 * n)] + [blk for blk, *_ in chans] + [RealScalar("v", n)])
    return N, st


@dataclass
class MuKResult:
    """mu-k robust flutter speed (module docstring for what is certified).

    Attributes
    ----------
    speed_mps : float
        Certified: no zero-damping point below it for k in ``k_range`` and every admissible
        coefficient set (0 when nothing could be certified; ``speed_max_mps`` when all of it was).
    reached_speed_mps : float
        Lowest zero-damping speed found (brute-force samples, their polish and the verified mu
        lower bounds; each one a root of ``det F`` of a concrete coefficient set); inf if none.
    worst : dict
        That set: ``dM``, ``dc`` (normalised), ``k``, ``frequency_rad_s`` and ``source``.
    certified : bool
        ``speed_mps > 0`` was proven.
    k_range : (float, float)
        The reduced frequencies covered.
    speed_max_mps : float
        Search limit [m/s].
    mach : float or None
        Mach number of the table.
    uncertainty : dict
        The coefficient uncertainty (``cm_percent``, ``disc``, ``reference``).
    edge_unstable_mps : float
        Lowest speed at which a branch of a sampled coefficient set (the nominal one included)
        is already unstable (``g > 0``) at the upper end of ``k_range``; inf if none. Finite
        means flutter with k above the range, at a speed the table cannot give, is not
        excluded: ``speed_mps`` is then *not* a robust flutter speed (``flutter_speed_mps``
        is None), only the statement "no zero-damping point with k in ``k_range`` below it".
    samples_mps : list
        Lowest zero-damping speed of every brute-force sample (inf: none in range).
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
    edge_unstable_mps: float = np.inf
    samples_mps: list = field(default_factory=list, repr=False)
    intervals: list = field(default_factory=list, repr=False)
    n_mu: int = 0

    @property
    def gap(self) -> float:
        """``reached / certified - 1`` (inf when nothing was certified)."""
        return self.reached_speed_mps / self.speed_mps - 1 if self.speed_mps > 0 else np.inf

    @property
    def flutter_speed_mps(self) -> float | None:
        """The certified robust flutter speed, or None when the k range cannot support one."""
        return float(self.speed_mps) if self.certified and not np.isfinite(self.edge_unstable_mps) else None

    def to_dict(self) -> dict:
        f = (lambda x: float(x) if x is not None and np.isfinite(x) else None)
        return {"flutter_speed_mps": self.flutter_speed_mps, "speed_mps": f(self.speed_mps),
                "reached_speed_mps": f(self.reached_speed_mps), "gap": f(self.gap),
                "certified": bool(self.certified), "edge_unstable_mps": f(self.edge_unstable_mps),
                "worst": self.worst, "k_range": list(self.k_range), "speed_max_mps": self.speed_max_mps,
                "mach": self.mach, "uncertainty": self.uncertainty, "n_mu": self.n_mu,
                "samples_min_mps": f(min(self.samples_mps, default=np.inf)),
                "n_samples": len(self.samples_mps), "intervals": self.intervals}


def _verified_point(modal, table, mach, mm, k_a, k_b, V_max, rho, opts):
    """The mu lower bound's singular perturbation as a coefficient set, if ``det F`` vanishes there."""
    vals = {key: complex(v) for key, v in mm.values.items()}
    V = V_max * np.sqrt(mm.upper)
    k = 0.5 * (k_a + k_b) + 0.5 * (k_b - k_a) * vals.get("kappa", 0).real
    dm, dc = vals.get("dM", 0).real, vals.get("dc", 0)
    Q = perturbed_table(table, mach, d_m=dm, d_c=dc, **opts).interpolate(k)
    F = modal.K - V**2 * ((k / table.b_ref) ** 2 * modal.M + 0.5 * rho * Q)
    sv = np.linalg.svd(F, compute_uv=False)
    if not sv[-1] <= 1e-8 * sv[0]:
        return None
    return {"speed_mps": float(V), "dM": float(dm), "dc": complex(dc), "k": float(k),
            "frequency_rad_s": float(k * V / table.b_ref), "source": "mu lower bound (det F = 0)"}


def mu_k_flutter(modal: ModalModel, table: GAFTable, mach=None, *, rho_kgm3: float, speed_max_mps: float,
                 cm_percent: float = 20.0, disc: float = 0.2, reference: GAFTable | None = None,
                 k_range=None, target_gap: float = 0.005, max_depth: int = 2, max_trials: int = 8,
                 probe_trials: int = 3, edge_gap: float = 0.1, n_dm: int = 5, n_phase: int = 12,
                 mu_tol: float = 1e-2) -> MuKResult:
    """Certified robust flutter speed over a k range (mu on k-intervals) with its reached set.

    1. Reached side: :func:`~lft_builders.transonic.brute_force.brute_force_flutter` (exact
       zero-damping points of sampled and polished coefficient sets), giving ``V_reach``.
    2. Every table segment in ``k_range`` is certified flutter-free up to
       ``V_goal = V_reach / (1 + target_gap)`` by one mu upper bound; a segment that fails is
       probed for a lower reached point if the reached set's k lies outside it (skewed margin
       with mu lower bounds, ``probe_trials`` mu calls), then halved (``max_depth`` times). Speeds certified on an
       interval are kept as they are (each is a proof on its own).
    3. On a leaf that still fails, the skewed margin
       (:func:`~mulft.real.matrix_margin.certified_matrix_margin`, ``max_trials`` mu calls) gives
       its certified speed and, from the mu lower bound, a verified singular coefficient set;
       when that one flutters below ``V_reach`` (re-checked: ``det F = 0`` in plain numpy) it
       becomes the reached set and ``V_goal`` drops with it for the remaining intervals.

    Parameters
    ----------
    modal : ModalModel
        ``M``, ``K`` of the structure.
    table : GAFTable
        The tabulated ``Q(ik)``.
    mach : float, optional
        Mach number of the table (single-Mach tables: None).
    rho_kgm3 : float
        Air density [kg/m^3].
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
    max_depth : int
        Interval halvings where certification at ``V_goal`` fails.
    max_trials : int
        mu calls of the skewed margin on a leaf that still fails.
    probe_trials : int
        mu calls of the probe on a failing table segment.
    edge_gap : float
        When a sampled set is already unstable at the upper end of ``k_range`` (no robust
        flutter speed from this table, see :attr:`MuKResult.edge_unstable_mps`), the k-limited
        certificate is computed only to this gap, one halving and 4 margin trials (it stays a
        proof, only a looser one).
    n_dm, n_phase : int
        Brute-force grid: dM values and disc phases (on |dc| = 1, plus dc = 0).
    mu_tol : float
        Relative tolerance of the certifying mu upper bounds.

    Returns
    -------
    MuKResult
    """
    kt = table.k
    lo, hi = (float(kt[0]), float(kt[-1])) if k_range is None else (float(k_range[0]), float(k_range[1]))
    if not (kt[0] - 1e-12 <= lo < hi <= kt[-1] + 1e-12):
        raise ValueError(f"k_range [{lo}, {hi}] must lie inside the table's [{kt[0]}, {kt[-1]}]")
    if not (np.isfinite(speed_max_mps) and speed_max_mps > 0):
        raise ValueError(f"speed_max_mps must be a positive finite speed, got {speed_max_mps!r}")
    pert = dict(cm_percent=cm_percent, disc=disc, reference=reference)
    samples, best, edge = brute_force_flutter(modal, table, mach, rho_kgm3=rho_kgm3, k_range=(lo, hi),
                                              n_dm=n_dm, n_phase=n_phase, **pert)
    best = dict(best, source="brute force (k-method zero-damping point)") if np.isfinite(best["speed_mps"]) else best
    V_reach = best["speed_mps"]
    if np.isfinite(edge):  # no robust flutter speed from this table: the k-limited statement only
        target_gap, max_depth, max_trials = max(target_gap, edge_gap), min(max_depth, 1), min(max_trials, 4)
    V_goal = min(speed_max_mps, V_reach / (1 + target_gap))
    opts = dict(rho_kgm3=rho_kgm3, speed_max_mps=speed_max_mps, **pert)
    edges = np.unique(np.concatenate([[lo, hi], kt[(kt > lo) & (kt < hi)]]))
    todo = [(a, b, 0) for a, b in zip(edges[:-1], edges[1:])]
    done, n_mu = [], 0

    def margin(N, st, a, b, trials):
        nonlocal best, V_reach, V_goal, n_mu
        mm = certified_matrix_margin(N, st, "v", t_max=(V_goal / speed_max_mps) ** 2, rtol=2 * target_gap,
                                     mu_tol=mu_tol, max_trials=trials)
        n_mu += mm.n_mu
        if np.isfinite(mm.upper):
            p = _verified_point(modal, table, mach, mm, a, b, speed_max_mps, rho_kgm3, pert)
            if p is not None and p["speed_mps"] < V_reach:
                best, V_reach = p, p["speed_mps"]
                V_goal = min(V_goal, V_reach / (1 + target_gap))
        return float(speed_max_mps * np.sqrt(mm.lower)) if mm.certified else 0.0

    while todo:  # breadth first: probes on the table segments lower V_goal before any halving
        a, b, depth = todo.pop(0)
        N, st = interval_lft(modal, table, mach, a, b, **opts)
        n_mu += 1
        v_try = V_goal
        if certify_matrix_interval(N, st, "v", 0.0, (v_try / speed_max_mps) ** 2, mu_tol=mu_tol):
            done.append({"k_a": float(a), "k_b": float(b), "certified_speed_mps": float(v_try)})
            continue
        if depth == 0 and not a <= best.get("k", -1.0) <= b:
            # fails with no sampled zero-damping point inside: look for one (mu lower bound)
            v_cert = margin(N, st, a, b, probe_trials)
            if v_cert >= V_goal:  # the probe's own certificate now suffices
                done.append({"k_a": float(a), "k_b": float(b), "certified_speed_mps": v_cert})
                continue
        if V_goal < v_try * (1 - 1e-9) and depth == 0:
            todo.append((a, b, depth + 0.5))  # V_goal dropped since: try the whole segment again
        elif depth < max_depth:
            m = 0.5 * (a + b)
            todo += [(a, m, int(depth) + 1), (m, b, int(depth) + 1)]
        else:
            done.append({"k_a": float(a), "k_b": float(b), "certified_speed_mps": margin(N, st, a, b, max_trials)})
    done.sort(key=lambda d: d["k_a"])
    cert = min(d["certified_speed_mps"] for d in done)
    worst = {k: v for k, v in best.items() if k != "speed_mps"}
    if "dc" in worst:
        worst["dc"] = {"real": float(np.real(worst["dc"])), "imag": float(np.imag(worst["dc"]))}
    return MuKResult(float(cert), float(V_reach), worst, bool(cert > 0), (lo, hi), float(speed_max_mps),
                     None if mach is None else float(mach),
                     {"cm_percent": cm_percent, "disc": disc,
                      "reference": None if reference is None else reference.source},
                     edge_unstable_mps=float(edge), samples_mps=samples, intervals=done, n_mu=n_mu)
