"""RFA access and the Mach polynomial fit of RFA coefficient matrices (Eq. (20) of the heavy-store paper-23).

Split out of :mod:`lft_builders.robust.lfts` (which re-exports :class:`MachPolynomialFit` and
:func:`fit_mach_polynomials` and uses the RFA access helpers for its builders). An RFA is
duck-typed: a :class:`lft_builders.aero.rfa.RFA` or a tuple ``(coefficients, betas, b_ref[, mach])``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lft_builders.robust import lft_core as core

__all__ = [
    "MachPolynomialFit",
    "fit_mach_polynomials",
    "single_mach_coefficients",
]


# --------------------------------------------------------------------------------------------
# RFA access (duck-typed: lft_builders.aero.rfa.RFA, or a tuple (coefficients, betas, b_ref[, mach]))
# --------------------------------------------------------------------------------------------


def _rfa_parts(rfa):
    """(coefficients (n_mach, 3+N, n, n), betas (N,), b_ref, mach (n_mach,))."""
    if isinstance(rfa, tuple):
        if len(rfa) not in (3, 4):
            raise ValueError("an RFA tuple must be (coefficients, betas, b_ref[, mach])")
        coef, betas, b = rfa[:3]
        mach = rfa[3] if len(rfa) == 4 else None
    else:
        missing = [a for a in ("coefficients", "betas", "b_ref") if not hasattr(rfa, a)]
        if missing:
            raise TypeError(f"expected an RFA (lft_builders.aero.rfa.RFA) or a tuple; "
                            f"{type(rfa).__name__} lacks {missing}")
        coef, betas, b, mach = rfa.coefficients, rfa.betas, rfa.b_ref, getattr(rfa, "mach", None)
    coef = np.asarray(coef, dtype=float)
    if coef.ndim == 3:
        coef = coef[None]
    if coef.ndim != 4 or coef.shape[2] != coef.shape[3]:
        raise ValueError(f"RFA coefficients must have shape (n_mach, 3 + n_lags, n, n), got {coef.shape}")
    betas = np.atleast_1d(np.asarray(betas, dtype=float))
    if coef.shape[1] != 3 + betas.size:
        raise ValueError(f"RFA has {coef.shape[1]} coefficient matrices but {betas.size} lag roots "
                         f"(need 3 + n_lags)")
    if np.any(~np.isfinite(betas)) or np.any(betas <= 0):
        raise ValueError(f"lag roots must be positive, got {betas}")
    if not np.all(np.isfinite(coef)):
        raise ValueError("RFA coefficients contain NaN or inf")
    b = float(b)
    if not np.isfinite(b) or b <= 0:
        raise ValueError(f"b_ref must be a positive length [m], got {b}")
    mach = np.full(coef.shape[0], np.nan) if mach is None else np.atleast_1d(np.asarray(mach, float))
    if mach.size != coef.shape[0]:
        raise ValueError(f"{mach.size} Mach numbers for {coef.shape[0]} coefficient sets")
    return coef, betas, b, mach


def single_mach_coefficients(rfa, mach):
    """Roger coefficients of an RFA at one Mach number (interpolated when the RFA has several).

    Parameters
    ----------
    rfa : RFA or tuple
        The rational approximation (or ``(coefficients, betas, b_ref[, mach])``).
    mach : float or None
        Mach number (None: the RFA must have a single Mach number).

    Returns
    -------
    (coefficients (3+N, n, n), betas (N,), b_ref, mach used)
    """
    coef, betas, b, machs = _rfa_parts(rfa)
    if coef.shape[0] == 1:
        return coef[0], betas, b, (None if np.isnan(machs[0]) else float(machs[0]))
    if mach is None:
        raise ValueError(f"the RFA has Mach numbers {machs.tolist()}: give mach=")
    if hasattr(rfa, "at_mach"):
        return _rfa_parts(rfa.at_mach(float(mach)))[0][0], betas, b, float(mach)
    j = int(np.clip(np.searchsorted(machs, mach) - 1, 0, machs.size - 2))
    t = (mach - machs[j]) / (machs[j + 1] - machs[j])
    return (1 - t) * coef[j] + t * coef[j + 1], betas, b, float(mach)


# --------------------------------------------------------------------------------------------
# Mach polynomial fit of the RFA coefficient matrices
# --------------------------------------------------------------------------------------------


@dataclass
class MachPolynomialFit:
    """Per-element polynomial fit of RFA coefficient matrices in Mach (common lag roots).

    ``A_i(Ma) = sum_p poly[p, i] t^p`` with ``t = (Ma - center) / scale`` (centred and scaled for
    conditioning; ``center, scale`` = middle and half-width of the fitted Mach range).

    Attributes
    ----------
    center : float
        Middle of the fitted Mach range (the ``t = 0`` point).
    scale : float
        Half-width of the fitted Mach range.
    mach : ndarray
        Mach numbers of the fitted RFA sets.
    order : int
        Polynomial order in Mach.
    poly : ndarray (order+1, 3+N, n, n)
    betas : ndarray (N,)
        Common lag roots.
    b_ref : float
        Reference semi-chord [m].
    coefficient_error : ndarray (3+N,)
        ``max |A_i,fit - A_i| / max |A_i|`` over the fitted Mach numbers, per coefficient matrix.
    fit_error : float
        Largest of ``coefficient_error`` (0 for an exact fit, e.g. order >= n_mach - 1).
    rfa_error : float or None
        The RFA's own ``max_error`` (table vs Roger form), when known.
    gaf_error : float or None
        What matters for flutter: ``max |Q_fit(ik, Ma_j) - Q_rfa(ik, Ma_j)| / max |Q_rfa|`` over the
        fitted Mach numbers and the RFA's k (the Roger form with the Mach-polynomial coefficients
        against the RFA itself). ``fit_error`` is much more pessimistic when lag matrices are large
        and partly cancel (a 0.3 coefficient error can be a 0.5 % GAF error); judge a fit by this one
        (and by ``rfa_error``: the total error against the table is at most about their sum).
    """

    mach: np.ndarray
    order: int
    center: float
    scale: float
    poly: np.ndarray
    betas: np.ndarray
    b_ref: float
    coefficient_error: np.ndarray
    fit_error: float
    rfa_error: float | None = None
    gaf_error: float | None = None

    @property
    def mach_range(self) -> tuple[float, float]:
        return float(self.mach[0]), float(self.mach[-1])

    def coefficients_at(self, mach: float) -> np.ndarray:
        """Fitted ``[A0, A1, A2, A3, ...]`` at a Mach number (3+N, n, n); no range check."""
        return core.poly_eval(self.poly, (float(mach) - self.center) / self.scale)

    def coefficients_in_delta(self, c: float, r: float) -> np.ndarray:
        """Coefficients as a polynomial in delta with ``Ma = c + r delta`` (order+1, 3+N, n, n)."""
        return core.poly_compose_affine(self.poly, (c - self.center) / self.scale, r / self.scale)

    def to_dict(self) -> dict:
        return {"mach": self.mach.tolist(), "order": int(self.order), "center": self.center,
                "scale": self.scale, "betas": self.betas.tolist(), "b_ref_m": self.b_ref,
                "coefficient_error": self.coefficient_error.tolist(), "fit_error": self.fit_error,
                "rfa_error": self.rfa_error, "gaf_error": self.gaf_error, "poly": self.poly.tolist()}

    def plot(self, rfa=None, *, term: int = 0, element=(0, 0), ax=None):
        """Fitted coefficient ``A_term[element]`` vs Mach (and the RFA's values when given)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        i, j = element
        mm = np.linspace(*self.mach_range, 101)
        ax.plot(mm, [self.coefficients_at(m)[term, i, j] for m in mm], label=f"order {self.order} fit")
        if rfa is not None:
            coef = _rfa_parts(rfa)[0]
            ax.plot(self.mach, coef[:, term, i, j], "o", label="RFA")
        ax.set_xlabel("Mach")
        ax.set_ylabel(f"A{term}[{i},{j}]")
        ax.legend()
        return ax


def fit_mach_polynomials(rfa, order: int = 2) -> MachPolynomialFit:
    """Fit every element of the RFA coefficient matrices with a polynomial in Mach.

    Parameters
    ----------
    rfa : lft_builders.aero.rfa.RFA or tuple (coefficients, betas, b_ref, mach)
        A multi-Mach Roger fit with common lag roots (``fit_roger`` on a table with a Mach axis).
    order : int
        Polynomial order (default 2, the paper's Eq. 23); at most ``n_mach - 1``. The fit is in the centred,
        scaled variable ``t = (Ma - center) / scale`` in [-1, 1] (well conditioned for any order).
        Over a wide Mach range with compressibility (e.g. 0.4-0.9 by DLM) order 3 is markedly
        better than 2 (heavy-store case: flutter Mach within 0.3-0.9 % of p-k with 3-4 lags,
        against 1-3 % with order 2).

    Returns
    -------
    MachPolynomialFit

    Examples
    --------
    >>> import numpy as np
    >>> mach = np.array([0.3, 0.5, 0.7])
    >>> coef = np.stack([np.full((4, 1, 1), 1.0 + m**2) for m in mach])
    >>> fit = fit_mach_polynomials((coef, [0.2], 1.0, mach), order=2)
    >>> round(float(fit.coefficients_at(0.6)[0, 0, 0]), 12), fit.fit_error < 1e-12
    (1.36, True)
    """
    coef, betas, b, mach = _rfa_parts(rfa)
    if np.any(np.isnan(mach)) or mach.size < 2:
        raise ValueError("a Mach fit needs an RFA with at least two Mach numbers")
    if not isinstance(order, (int, np.integer)) or order < 0:
        raise ValueError(f"order must be a non-negative integer, got {order!r}")
    if order > mach.size - 1:
        raise ValueError(f"order {order} needs at least {order + 1} Mach numbers, the RFA has {mach.size}")
    center = 0.5 * (mach[0] + mach[-1])
    scale = 0.5 * (mach[-1] - mach[0])
    t = (mach - center) / scale
    V = np.vander(t, order + 1, increasing=True)
    flat = coef.reshape(mach.size, -1)
    sol, *_ = np.linalg.lstsq(V, flat, rcond=None)
    poly = sol.reshape((order + 1,) + coef.shape[1:])
    resid = (V @ sol - flat).reshape(coef.shape)
    err = np.array([np.max(np.abs(resid[:, i])) / max(np.max(np.abs(coef[:, i])), 1e-300)
                    for i in range(coef.shape[1])])
    rfa_err = getattr(rfa, "max_error", None)
    gaf_err = None
    k = getattr(rfa, "k", None)
    if k is not None and np.size(k):
        p = 1j * np.asarray(k, dtype=float).ravel()
        T = np.column_stack([np.ones_like(p), p, p**2] + [p / (p + bj) for bj in betas])
        q_rfa = np.einsum("pj,mjab->mpab", T, coef)
        q_fit = np.einsum("pj,mjab->mpab", T, coef + resid)
        gaf_err = float(np.abs(q_fit - q_rfa).max() / max(np.abs(q_rfa).max(), 1e-300))
    return MachPolynomialFit(mach.copy(), int(order), float(center), float(scale), poly, betas.copy(),
                             b, err, float(err.max()), None if rfa_err is None else float(rfa_err),
                             gaf_err)
