"""Rational function approximation (Roger) of tabulated generalised aerodynamic forces.

In the Laplace variable ``pbar = s b_ref / V`` (so ``pbar = ik`` on the imaginary axis)::

    Q(pbar) ~ A0 + pbar A1 + pbar^2 A2 + sum_i pbar / (pbar + beta_i) A_(2+i)

with real matrices ``A_j`` and positive lag roots ``beta_i``, fitted by linear least squares on the
real and imaginary parts of the table (one shared basis, ``n^2`` right-hand sides). At ``pbar = ik``
the basis columns are (real rows) ``[1, 0, -k^2, k^2/(k^2+beta^2)]`` and (imaginary rows)
``[0, k, 0, k beta/(k^2+beta^2)]``.

Options: lag roots given, or chosen automatically (Karpel's spacing ``1.7 k_max (i/(L+1))^2`` as a
start, then optimised on a per-element normalised error with the lags kept ordered and at least
1.5x apart: unconstrained optimisation bunches them into near-double poles whose large, cancelling
coefficient matrices vary erratically with Mach and spoil a Mach-polynomial LFT; give ``betas`` for
closer lags). Fit over a k range matched to the problem (``k_max`` about 2-5x the flutter k: with
the BAH table up to k = 10 four lags only fit the flutter region with ``k_max`` ~ 1); exact match
at ``k = 0`` (``A0 = Re Q(0)``); dropping the apparent-mass term ``A2``; weights per k. Tables with
several Mach numbers are fitted with common lag roots (one coefficient set per Mach), which is what
a Mach-parameterised LFT needs.

Examples
--------
>>> import numpy as np
>>> from lft_builders.aero.table import GAFTable
>>> k = np.linspace(0.0, 2.0, 21)
>>> Q = (1.0 + 0.5j * k - 0.2 * k**2 + 2.0 * (1j * k) / (1j * k + 0.3))[:, None, None]
>>> r = fit_roger(GAFTable(k, Q, b_ref=1.0), betas=[0.3])
>>> round(r.overall_error, 10), np.round(r.lag_matrices[0], 6).tolist()
(0.0, [[2.0]])
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lft_builders.aero.table import GAFTable

__all__ = ["RFA", "fit_roger", "karpel_lags"]


def karpel_lags(n_lags: int, k_max: float) -> np.ndarray:
    """Lag roots ``1.7 k_max (i / (n_lags + 1))^2``, i = 1..n_lags (Karpel / ZAERO spacing).

    Parameters
    ----------
    n_lags : int
        Number of lag roots (>= 0; 0 gives an empty array).
    k_max : float
        Largest reduced frequency of the fitted range (non-dimensional, ``omega b_ref / V``).

    Returns
    -------
    ndarray (n_lags,)
        Increasing positive lag roots, in the units of ``k``.

    Examples
    --------
    >>> karpel_lags(1, 2.0)
    array([0.85])
    """
    if int(n_lags) < 0:
        raise ValueError(f"n_lags must be >= 0, got {n_lags}")
    i = np.arange(1, int(n_lags) + 1)
    return 1.7 * float(k_max) * (i / (int(n_lags) + 1)) ** 2


def _basis(k: np.ndarray, betas: np.ndarray, use_a0: bool, use_a2: bool) -> np.ndarray:
    """Real LS basis, rows [Re at all k; Im at all k], columns [A0?, A1, A2?, lags...]."""
    m = k.size
    cols_re, cols_im = [], []
    if use_a0:
        cols_re.append(np.ones(m))
        cols_im.append(np.zeros(m))
    cols_re.append(np.zeros(m))
    cols_im.append(k)
    if use_a2:
        cols_re.append(-(k**2))
        cols_im.append(np.zeros(m))
    for b in betas:
        d = k**2 + b**2
        cols_re.append(k**2 / d)
        cols_im.append(k * b / d)
    return np.vstack([np.column_stack(cols_re), np.column_stack(cols_im)])


def _eval_terms(pbar: np.ndarray, betas: np.ndarray) -> np.ndarray:
    """Complex basis [1, p, p^2, p/(p+beta_i)] at pbar, shape (len(pbar), 3 + L)."""
    p = np.asarray(pbar, dtype=complex).ravel()
    cols = [np.ones_like(p), p, p**2] + [p / (p + b) for b in betas]
    return np.column_stack(cols)


@dataclass
class RFA:
    """Result of a Roger fit: ``Q(pbar) ~ A0 + pbar A1 + pbar^2 A2 + sum pbar/(pbar+beta_i) A_(2+i)``.

    Attributes
    ----------
    coefficients : ndarray (n_mach, 3 + n_lags, n, n)
        Real ``[A0, A1, A2, A3, ...]`` per Mach number (``A2 = 0`` when the fit dropped it).
    betas : ndarray (n_lags,)
        Lag roots (non-dimensional, in the same reduced-frequency units as the table's k).
    b_ref : float
        Reference semi-chord [m] (``pbar = s b_ref / V``).
    mach : ndarray (n_mach,)
        Mach numbers (``[nan]`` for a table without a Mach axis).
    k : ndarray
        Reduced frequencies of the fitted table.
    element_error : ndarray (n_mach, n, n)
        Per element ``||Q_fit - Q||_2 / ||Q||_2`` over k (0 where the element is negligible).
    overall_error : float
        ``||Q_fit - Q||_F / ||Q||_F`` over the whole table.
    max_error : float
        ``max |Q_fit - Q| / max |Q|`` over the table.
    names : list of str or None
        Mode names of the fitted table (``None``: unnamed).
    options : dict
        ``match_k0``, ``drop_a2``, ``optimized`` (lag roots optimised), ``k0_note``.
    """

    coefficients: np.ndarray
    betas: np.ndarray
    b_ref: float
    mach: np.ndarray
    k: np.ndarray
    element_error: np.ndarray
    overall_error: float
    max_error: float
    names: list[str] | None = None
    options: dict = field(default_factory=dict)

    @property
    def n_lags(self) -> int:
        return int(self.betas.size)

    @property
    def n_modes(self) -> int:
        return int(self.coefficients.shape[-1])

    @property
    def has_mach(self) -> bool:
        return not np.isnan(self.mach[0])

    def _single(self, j):
        c = self.coefficients
        return c[0, j] if c.shape[0] == 1 else c[:, j]

    @property
    def A0(self) -> np.ndarray:
        """Stiffness-like term (n, n), or (n_mach, n, n) for a multi-Mach fit."""
        return self._single(0)

    @property
    def A1(self) -> np.ndarray:
        """Damping-like term (multiplies ``pbar``)."""
        return self._single(1)

    @property
    def A2(self) -> np.ndarray:
        """Apparent-mass term (multiplies ``pbar^2``)."""
        return self._single(2)

    @property
    def lag_matrices(self) -> list[np.ndarray]:
        """``[A3, A4, ...]``, one per lag root."""
        return [self._single(3 + i) for i in range(self.n_lags)]

    def at_mach(self, mach: float | None) -> RFA:
        """Single-Mach RFA (coefficients linearly interpolated in Mach; lag roots are common)."""
        c = self.coefficients
        if c.shape[0] == 1:
            if mach is not None and self.has_mach and not np.isclose(mach, self.mach[0]):
                raise ValueError(f"RFA was fitted at Mach {self.mach[0]} only, asked for Mach {mach}")
            return self
        if mach is None:
            raise ValueError(f"RFA has Mach numbers {self.mach.tolist()}: give mach=")
        mach = float(mach)
        if not self.mach[0] - 1e-12 <= mach <= self.mach[-1] + 1e-12:
            raise ValueError(f"Mach {mach} is outside the fitted range [{self.mach[0]}, {self.mach[-1]}]")
        j = int(np.clip(np.searchsorted(self.mach, mach) - 1, 0, self.mach.size - 2))
        t = (mach - self.mach[j]) / (self.mach[j + 1] - self.mach[j])
        cm = (1 - t) * c[j] + t * c[j + 1]
        return RFA(cm[None], self.betas.copy(), self.b_ref, np.array([mach]), self.k,
                   ((1 - t) * self.element_error[j] + t * self.element_error[j + 1])[None],
                   self.overall_error, self.max_error, self.names, dict(self.options))

    def evaluate_s(self, pbar, mach: float | None = None) -> np.ndarray:
        """Q at complex non-dimensional Laplace values ``pbar = s b_ref / V`` (scalar -> (n, n))."""
        pb = np.asarray(pbar, dtype=complex)
        c = self.at_mach(mach).coefficients[0]
        T = _eval_terms(pb, self.betas)
        out = np.einsum("pj,jab->pab", T, c)
        return out[0] if pb.ndim == 0 else out.reshape(pb.shape + out.shape[1:])

    def evaluate(self, k, mach: float | None = None) -> np.ndarray:
        """Q at ``pbar = ik`` (scalar k -> (n, n); array -> (len(k), n, n))."""
        kk = np.asarray(k, dtype=float)
        return self.evaluate_s(1j * kk, mach)

    def to_dict(self) -> dict:
        return {
            "kind": "roger_rfa",
            "betas": self.betas.tolist(),
            "b_ref_m": self.b_ref,
            "mach": [None if np.isnan(m) else float(m) for m in self.mach],
            "k": self.k.tolist(),
            "coefficients": self.coefficients.tolist(),
            "element_error": self.element_error.tolist(),
            "overall_error": float(self.overall_error),
            "max_error": float(self.max_error),
            "names": self.names,
            "options": {k: (v if isinstance(v, (bool, str, int, float, type(None))) else str(v))
                        for k, v in self.options.items()},
        }

    def plot(self, table: GAFTable | None = None, *, element=(0, 0), mach_index: int = 0, ax=None):
        """Real vs imaginary part of one element: the fit (line, fine k) and the table (markers)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        i, j = element
        m = None if not self.has_mach else float(self.mach[mach_index])
        kf = np.linspace(self.k[0], self.k[-1], 400)
        Qf = self.evaluate(kf, m)[:, i, j]
        ax.plot(Qf.real, Qf.imag, "-", label=f"Roger fit ({self.n_lags} lags)")
        if table is not None:
            Qt = table.Q[mach_index, :, i, j]
            ax.plot(Qt.real, Qt.imag, "o", label="table")
        ax.set_xlabel(f"Re Q[{i},{j}]")
        ax.set_ylabel(f"Im Q[{i},{j}]")
        ax.set_title(f"element error {self.element_error[mach_index, i, j]:.2%}")
        ax.legend()
        return ax


def _solve(table: GAFTable, betas, match_k0, drop_a2, w):
    k = table.k
    n_mach, n_k, n, _ = table.Q.shape
    use_a0 = not match_k0
    B = _basis(k, betas, use_a0, not drop_a2)
    ww = np.r_[w, w][:, None]
    coeffs = np.zeros((n_mach, 3 + betas.size, n, n))
    fit = np.zeros_like(table.Q)
    note = ""
    for im in range(n_mach):
        Q = table.Q[im].reshape(n_k, n * n)
        Y = np.vstack([Q.real, Q.imag])
        if match_k0:
            if k[0] == 0.0:
                A0 = Q[0].real
            else:  # linear extrapolation of Re Q to k = 0 from the first two points
                A0 = Q[0].real - k[0] * (Q[1].real - Q[0].real) / (k[1] - k[0])
                note = f"Re Q(0) extrapolated linearly from k = {k[0]:g}, {k[1]:g}"
            Y = Y - np.vstack([np.broadcast_to(A0, (n_k, n * n)), np.zeros((n_k, n * n))])
        X, *_ = np.linalg.lstsq(B * ww, Y * ww, rcond=None)
        c = np.zeros((3 + betas.size, n * n))
        rows = ([0] if use_a0 else []) + [1] + ([] if drop_a2 else [2]) + list(range(3, 3 + betas.size))
        c[rows] = X
        if match_k0:
            c[0] = A0
        coeffs[im] = c.reshape(-1, n, n)
        T = _eval_terms(1j * k, betas)
        fit[im] = np.einsum("pj,jab->pab", T, coeffs[im])
    return coeffs, fit, note


def _errors(table: GAFTable, fit):
    Q = table.Q
    num = np.sqrt(np.sum(np.abs(fit - Q) ** 2, axis=1))
    den = np.sqrt(np.sum(np.abs(Q) ** 2, axis=1))
    qmax = np.abs(Q).max()
    negligible = den <= 1e-10 * max(qmax, 1e-300) * np.sqrt(Q.shape[1])
    elem = np.where(negligible, 0.0, num / np.where(negligible, 1.0, den))
    overall = float(np.linalg.norm(fit - Q) / max(np.linalg.norm(Q), 1e-300))
    mx = float(np.abs(fit - Q).max() / max(qmax, 1e-300))
    return elem, overall, mx, negligible


# lag optimisation: ordered, distinct lags (each at least _LAG_RATIO times the previous one) inside
# [_LAG_LO, _LAG_HI] x k_ref, on a cost that normalises every element (so neither the large diagonal
# terms nor the tiny cross terms alone decide where the lags go)
_LAG_RATIO = 1.5
_LAG_LO, _LAG_HI = 1e-3, 3.0
_ELEMENT_FLOOR = 1e-2


def _lag_cost(table, betas, match_k0, drop_a2, w):
    """Mean over Mach numbers and elements of ``||fit - Q||^2 / (||Q||^2 + floor^2)`` (per element)."""
    _, fit, _ = _solve(table, betas, match_k0, drop_a2, w)
    Q = table.Q
    num = np.sum(np.abs(fit - Q) ** 2, axis=1)
    den = np.sum(np.abs(Q) ** 2, axis=1)
    floor = (_ELEMENT_FLOOR ** 2) * den.max(axis=(1, 2), keepdims=True)
    return float(np.mean(num / np.maximum(den + floor, 1e-300)))


def _lags_from_x(x, lo, hi):
    """Ordered lags from unconstrained x: log b_1 = lo + (hi - lo) sigmoid(x_0), then
    log b_(i+1) = log b_i + log(ratio) + softplus(x_i). Lags above ``hi`` are penalised by the caller."""
    lb = np.empty(x.size)
    lb[0] = lo + (hi - lo) / (1.0 + np.exp(-x[0]))
    for i in range(1, x.size):
        lb[i] = lb[i - 1] + np.log(_LAG_RATIO) + np.logaddexp(0.0, x[i])
    return lb


def _x_from_lags(betas, lo, hi):
    lb = np.log(np.sort(betas))
    x = np.empty(lb.size)
    f = np.clip((lb[0] - lo) / (hi - lo), 1e-6, 1 - 1e-6)
    x[0] = np.log(f / (1 - f))
    for i in range(1, lb.size):
        g = max(lb[i] - lb[i - 1] - np.log(_LAG_RATIO), 1e-6)
        x[i] = np.log(np.expm1(g)) if g < 30 else g  # softplus^-1
    return x


def _optimise_lags(table, betas0, match_k0, drop_a2, w):
    """Nelder-Mead on ordered, ratio-separated lags; returns the best of the start and the optimum."""
    from scipy.optimize import minimize

    k = table.k
    kref = k[-1] if k[-1] > 0 else 1.0
    lo, hi = np.log(_LAG_LO * kref), np.log(_LAG_HI * kref)
    b0 = np.sort(np.clip(betas0, np.exp(lo) * 1.0001, np.exp(hi)))
    # make the start admissible (ratio-separated), keeping its lowest lag
    for i in range(1, b0.size):
        b0[i] = max(b0[i], b0[i - 1] * _LAG_RATIO * 1.0001)

    def cost(x):
        lb = _lags_from_x(x, lo, hi)
        over = max(lb[-1] - hi, 0.0)
        return _lag_cost(table, np.exp(lb), match_k0, drop_a2, w) * (1.0 + 10.0 * over**2)

    x0 = _x_from_lags(b0, lo, hi)
    best_x, best_f = x0, cost(x0)
    res = minimize(cost, x0, method="Nelder-Mead",
                   options={"maxiter": 200 * b0.size, "xatol": 1e-4, "fatol": 1e-10 * max(best_f, 1e-300)})
    if res.fun < best_f:
        best_x, best_f = res.x, res.fun
    b = np.exp(_lags_from_x(best_x, lo, hi))
    b_start = np.sort(np.asarray(betas0, dtype=float))
    if _lag_cost(table, b_start, match_k0, drop_a2, w) <= best_f:
        return b_start
    return b


def fit_roger(table: GAFTable, n_lags: int = 4, betas=None, *, mach=None, match_k0: bool = True,
              drop_a2: bool = False, weights=None, optimize: bool | None = None, k_max=None) -> RFA:
    """Roger rational function approximation of a GAF table.

    Parameters
    ----------
    table : GAFTable
        The table (all its Mach numbers are fitted with common lag roots unless ``mach`` is given).
    n_lags : int
        Number of lag roots when ``betas`` is not given.
    betas : sequence of float, optional
        Lag roots (positive, distinct). Default: Karpel's spacing ``1.7 k_max (i/(L+1))^2`` on the
        fitted k range, then optimised (Nelder-Mead) to minimise the mean per-element normalised
        error ``||fit - Q||^2 / (||Q||^2 + (0.01 max ||Q||)^2)``, with the lags kept ordered, each at
        least 1.5 times the previous one (no bunching into near-double poles, whose large
        cancelling coefficients vary erratically with Mach) and inside ``[1e-3, 3] k_max``.
    mach : float or sequence of float, optional
        Fit only these Mach numbers (interpolated from the table) with common lag roots.
    match_k0 : bool
        Exact match at k = 0: ``A0 = Re Q(0)`` (linearly extrapolated to 0 if the table starts
        above 0; noted in ``options['k0_note']``).
    drop_a2 : bool
        Fit without the apparent-mass term (``A2 = 0``).
    weights : (n_k,) array, optional
        Least-squares weights per tabulated k (e.g. larger near the flutter k).
    optimize : bool, optional
        Optimise the lag roots (default: True when ``betas`` is None, False otherwise).
    k_max : float, optional
        Fit only the tabulated k <= k_max (use about 2-5 times the flutter k; high-k points
        otherwise dominate the fit).

    Returns
    -------
    RFA

    Raises
    ------
    TypeError
        ``table`` is not a GAFTable.
    ValueError
        Too few k values for the number of unknowns, non-positive or repeated lag roots, bad weights.
    """
    if not isinstance(table, GAFTable):
        raise TypeError(f"table must be a GAFTable, got {type(table).__name__}")
    if mach is not None:
        ms = np.atleast_1d(np.asarray(mach, dtype=float))
        Q = np.stack([table.at_mach(float(m)).Q[0] for m in ms])
        table = GAFTable(table.k, Q, table.b_ref, ms, names=table.names, source=table.source)
    if k_max is not None:
        keep = table.k <= float(k_max)
        if keep.sum() < 2:
            raise ValueError(f"k_max = {k_max} leaves fewer than two tabulated k values")
        if weights is not None:
            weights = np.asarray(weights, dtype=float).ravel()[keep]
        table = GAFTable(table.k[keep], table.Q[:, keep], table.b_ref,
                         table.mach if table.has_mach else None, names=table.names, source=table.source)
    k = table.k
    if betas is None:
        betas0 = karpel_lags(n_lags, k[-1] if k[-1] > 0 else 1.0)
        optimize = True if optimize is None else optimize
    else:
        betas0 = np.atleast_1d(np.asarray(betas, dtype=float))
        optimize = False if optimize is None else optimize
    if betas0.size and (not np.all(np.isfinite(betas0)) or np.any(betas0 <= 0)):
        raise ValueError(f"lag roots must be finite and > 0, got {betas0.tolist()}")
    if betas0.size > 1 and np.min(np.diff(np.sort(betas0))) <= 1e-9 * betas0.max():
        raise ValueError(f"lag roots must be distinct, got {betas0.tolist()}")
    n_unknown = (0 if match_k0 else 1) + 1 + (0 if drop_a2 else 1) + betas0.size
    if 2 * k.size < n_unknown:
        raise ValueError(f"{k.size} reduced frequencies give {2 * k.size} equations for {n_unknown} "
                         "unknowns per element: use fewer lags or a finer table")
    if match_k0 and k[0] > 0 and k.size < 2:
        raise ValueError("match_k0 needs k = 0 in the table or at least two k values to extrapolate")
    w = np.ones(k.size) if weights is None else np.asarray(weights, dtype=float).ravel()
    if w.shape != k.shape or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise ValueError(f"weights must be {k.size} finite values >= 0")
    betas_opt = np.sort(betas0)
    if optimize and betas0.size:
        betas_opt = _optimise_lags(table, betas_opt, match_k0, drop_a2, w)
    coeffs, fit, note = _solve(table, betas_opt, match_k0, drop_a2, w)
    elem, overall, mx, _ = _errors(table, fit)
    return RFA(coeffs, betas_opt, table.b_ref, table.mach.copy(), k.copy(), elem, overall, mx,
               table.names, {"match_k0": match_k0, "drop_a2": drop_a2, "optimized": bool(optimize),
                             "k0_note": note})
