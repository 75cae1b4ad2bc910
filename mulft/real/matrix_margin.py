"""Skewed margin of a constant matrix: how far one real block can grow before ``I - M Delta`` is singular.

For a constant ``M`` (no frequency: e.g. the flutter determinant at one reduced frequency, or on a
reduced-frequency interval carried as a real parameter) and a structure in which one repeated real
scalar block ``s`` (the *scaled* block, e.g. a flight parameter) takes values in the one-sided
interval ``[anchor, anchor + t]`` while every other block lies in its unit ball,
:func:`certified_matrix_margin` returns

* ``lower``: the largest ``t`` it has *certified*: ``det(I - M Delta) != 0`` for every admissible
  ``Delta``. The proof: with the scaled block re-centred on the interval,
  ``delta_s = c + r delta'`` (``c = anchor + t/2``, ``r = t/2``), ``det(I - M Delta) =
  det(I - M C) det(I - M' Delta')`` with ``M' = R (I - M C)^-1 M``, and a certified mu upper
  bound ``mu(M') < 1`` (D-G scalings re-checked in numpy by :func:`mulft.mu`) excludes every
  singular point; ``I - M C`` is checked to be invertible.
* ``upper``: the smallest ``t`` at which a *verified* singular perturbation was found (a mu lower
  bound >= 1 at the trial interval, then the exact first singular value of the scaled block with
  the other blocks held at that perturbation, :func:`first_singular_value`).

``lower <= true margin <= upper``; ``gap = upper / lower - 1``. Inconclusive trials (upper bound
>= 1 > lower bound) are never counted as certified.

Examples
--------
``M = [[0.5, 1], [0.2, 0]]`` with ``s`` on row 1 and a real ``d`` in [-1, 1] on row 2:
``det(I - M diag(s, d)) = 1 - 0.5 s - 0.2 s d``, first zero at ``s = 1/0.7``.

>>> import numpy as np
>>> from mulft.blocks import BlockStructure, RealScalar
>>> st = BlockStructure([RealScalar("s"), RealScalar("d")])
>>> r = certified_matrix_margin(np.array([[0.5, 1.0], [0.2, 0.0]]), st, "s", t_max=5.0, rtol=1e-4)
>>> r.certified, abs(r.upper - 1 / 0.7) < 1e-3, r.lower <= 1 / 0.7 <= r.upper <= 1.0001 * r.lower
(True, True, True)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mulft.blocks import BlockStructure
from mulft.mu import mu

__all__ = ["MatrixMarginResult", "recenter_matrix", "first_singular_value", "certify_matrix_interval",
           "certified_matrix_margin"]


def _jf(x):
    return float(x) if np.isfinite(x) else None


@dataclass
class MatrixMarginResult:
    """Certified skewed margin of a constant matrix (see the module docstring).

    Attributes
    ----------
    lower : float
        Certified: no singular ``Delta`` with the scaled block in ``[anchor, anchor + lower]``.
    upper : float
        A verified singular ``Delta`` has its scaled block at ``anchor + upper`` (inf: none found
        up to ``t_max``).
    delta : ndarray or None
        That singular perturbation (block diagonal, normalised units).
    values : dict
        Its block values by name (the scaled block as its value, others normalised).
    certified : bool
        ``lower > 0`` was proven.
    t_max : float
        Search limit.
    n_mu : int
        mu evaluations used.
    history : list
        ``(t, mu upper, mu lower)`` per trial.
    """

    lower: float
    upper: float
    delta: np.ndarray | None
    values: dict
    certified: bool
    t_max: float
    n_mu: int
    history: list = field(default_factory=list, repr=False)

    @property
    def gap(self) -> float:
        return self.upper / self.lower - 1 if self.lower > 0 else np.inf

    def to_dict(self) -> dict:
        vals = {}
        for k, v in self.values.items():
            v = complex(v)
            vals[k] = v.real if v.imag == 0 else {"real": v.real, "imag": v.imag}
        return {"lower": _jf(self.lower), "upper": _jf(self.upper), "gap": _jf(self.gap),
                "certified": bool(self.certified), "t_max": float(self.t_max), "n_mu": int(self.n_mu),
                "values": vals, "history": [[_jf(a) for a in h] for h in self.history]}


def _scaled_rows(structure: BlockStructure, scaled: str):
    i = structure.index(scaled)
    if not structure[i].is_real or not structure[i].is_scalar:
        raise ValueError(f"the scaled block {scaled!r} must be a repeated real scalar")
    return i, structure.row_slice(i)


def recenter_matrix(M, structure: BlockStructure, scaled: str, lo: float, hi: float) -> np.ndarray:
    """``M'`` with the scaled block re-normalised on ``[lo, hi]`` (``delta_s = c + r delta'``).

    ``det(I - M Delta) = det(I - M C) det(I - M' Delta')``, ``M' = R (I - M C)^-1 M``.

    Parameters
    ----------
    M : (n, n) array
        The constant matrix.
    structure : BlockStructure
        Block structure of ``Delta``.
    scaled : str
        Name of the scaled real block.
    lo, hi : float
        Interval of the scaled block (``c = (lo + hi) / 2``, ``r = (hi - lo) / 2``).

    Raises
    ------
    ValueError
        ``I - M C`` singular (the centre of the interval is itself a singular point).
    """
    nw, nz = structure.shape
    _, rows = _scaled_rows(structure, scaled)
    C = np.zeros((nw, nz))
    r = np.ones(nz)
    idx = np.arange(nw)[rows]
    C[idx, idx] = 0.5 * (lo + hi)
    r[idx] = 0.5 * (hi - lo)
    lhs = np.eye(nz) - M @ C
    if np.linalg.cond(lhs) > 1e12:
        raise ValueError(f"I - M C is singular at the centre {0.5 * (lo + hi)} of the scaled block")
    return r[:, None] * np.linalg.solve(lhs, M)


def first_singular_value(M, structure: BlockStructure, scaled: str, delta, anchor: float = 0.0) -> float:
    """Smallest ``t >= anchor`` with ``I - M Delta`` singular, the other blocks fixed at ``delta``.

    The other blocks are closed into ``M_ss' = M_ss + M_sr D_r (I - M_rr D_r)^-1 M_rs``; singular
    points are ``t = 1/lambda`` for the real eigenvalues ``lambda`` of ``M_ss'``. Returns inf if
    there is none.

    Parameters
    ----------
    M : (n, n) array
        The constant matrix.
    structure : BlockStructure
        Block structure of ``Delta``.
    scaled : str
        Name of the scaled (growing) real block.
    delta : (n_w, n_z) array
        A full perturbation ``Delta`` (block diagonal); only the other blocks' entries are used.
    anchor : float
        Lower end of the scaled block's interval.
    """
    i, rows = _scaled_rows(structure, scaled)
    cols = structure.col_slice(i)
    nw, nz = structure.shape
    rest_w = np.setdiff1d(np.arange(nw), np.arange(nw)[rows])
    rest_z = np.setdiff1d(np.arange(nz), np.arange(nz)[cols])
    sz, sw = np.arange(nz)[cols], np.arange(nw)[rows]
    Dr = np.asarray(delta)[np.ix_(rest_w, rest_z)]
    Mss, Msr = M[np.ix_(sz, sw)], M[np.ix_(sz, rest_w)]
    Mrs, Mrr = M[np.ix_(rest_z, sw)], M[np.ix_(rest_z, rest_w)]
    if Dr.size:
        Mcl = Mss + Msr @ Dr @ np.linalg.solve(np.eye(rest_z.size) - Mrr @ Dr, Mrs)
    else:
        Mcl = Mss
    lam = np.linalg.eigvals(Mcl)
    scale = max(np.abs(lam).max(initial=0.0), 1e-300)
    lam = lam[np.abs(lam.imag) <= 1e-9 * scale].real
    lam = lam[np.abs(lam) > 1e-14 * scale]
    t = 1.0 / lam
    t = t[t >= anchor - 1e-12 * max(1.0, abs(anchor))]
    return float(t.min()) if t.size else np.inf


def certify_matrix_interval(M, structure: BlockStructure, scaled: str, lo: float, hi: float, *,
                            mu_tol: float = 1e-2, mu_options: dict | None = None) -> bool:
    """True if ``det(I - M Delta) != 0`` is proven for the scaled block in ``[lo, hi]``, others in their unit balls.

    One certified mu upper bound (D-G scalings re-checked in numpy) below 1 on the re-centred
    matrix; ``False`` means "not certified" (the bound is inconclusive or a singular point exists).

    Parameters
    ----------
    M, structure, scaled : as in :func:`certified_matrix_margin`
    lo, hi : float
        Interval of the scaled block (``lo < hi``).
    mu_tol : float
        Relative tolerance of the mu upper bound.
    mu_options : dict, optional
        Extra keyword arguments of :func:`mulft.mu`.

    Examples
    --------
    >>> import numpy as np
    >>> from mulft.blocks import BlockStructure, RealScalar
    >>> st = BlockStructure([RealScalar("s"), RealScalar("d")])
    >>> M = np.array([[0.5, 1.0], [0.2, 0.0]])
    >>> certify_matrix_interval(M, st, "s", 0.0, 1.40), certify_matrix_interval(M, st, "s", 0.0, 1.45)
    (True, False)
    """
    try:
        Mp = recenter_matrix(np.asarray(M, dtype=complex), structure, scaled, lo, hi)
    except ValueError:
        return False
    r = mu(Mp, structure, tol=mu_tol, lower=False, **dict(mu_options or {}))
    return bool(r.verified_upper and r.upper < 1.0)


def certified_matrix_margin(M, structure: BlockStructure, scaled: str, *, t_max: float,
                            anchor: float = 0.0, rtol: float = 1e-3, mu_tol: float = 1e-3,
                            max_trials: int = 40, mu_options: dict | None = None) -> MatrixMarginResult:
    """Certified one-sided skewed margin of a constant matrix (module docstring).

    Parameters
    ----------
    M : (nz, nw) array
        The matrix seen by Delta (``structure.shape == (nw, nz)``).
    structure : BlockStructure
    scaled : str
        Name of the repeated real scalar block whose interval ``[anchor, anchor + t]`` grows.
    t_max : float
        Largest ``t`` searched (the margin is reported as ``>= t_max`` if all of it certifies).
    anchor : float
        Start of the interval (its value must make ``I - M Delta`` regular for all other blocks).
    rtol : float
        Stop when ``upper <= (1 + rtol) lower``.
    mu_tol : float
        Relative gap target of each mu call.
    max_trials : int
        Cap on mu evaluations.
    mu_options : dict, optional
        Extra keyword arguments for :func:`mulft.mu`.

    Returns
    -------
    MatrixMarginResult
    """
    M = np.asarray(M, dtype=complex)
    if not (np.isfinite(t_max) and t_max > 0):
        raise ValueError(f"t_max must be a positive finite number, got {t_max!r}")
    opts = dict(mu_options or {})
    i, rows = _scaled_rows(structure, scaled)
    idx = np.arange(structure.shape[0])[rows]
    lo, hi, fail = 0.0, np.inf, np.inf
    best_delta, hist, n = None, [], 0
    t = float(t_max)
    while n < max_trials:
        n += 1
        try:
            Mp = recenter_matrix(M, structure, scaled, anchor, anchor + t)
            r = mu(Mp, structure, tol=mu_tol, **opts)
            ok = bool(r.verified_upper and r.upper < 1.0)
            hist.append((t, r.upper, r.lower))
        except ValueError:  # the centre itself is singular: not certified, nothing reached
            r, ok = None, False
            hist.append((t, np.inf, np.nan))
        if ok:
            lo = max(lo, t)
        else:
            fail = min(fail, t)
            if r is not None and r.lower >= 1.0 and r.delta is not None and r.verified_lower:
                d = np.array(r.delta, dtype=complex)
                d[idx, idx] = anchor + 0.5 * t * (1.0 + d[idx, idx].real)
                ts = first_singular_value(M, structure, scaled, d, anchor)
                if np.isfinite(ts) and ts - anchor < hi:
                    hi = ts - anchor
                    d[idx, idx] = ts
                    best_delta = d
        top = min(fail, hi)
        if lo >= t_max or top <= (1 + rtol) * lo:
            break
        t = 0.5 * (lo + top)
    values = {}
    if best_delta is not None:
        for blk, part in zip(structure, structure.split(best_delta)):
            values[blk.name] = complex(part.flat[0])
    return MatrixMarginResult(lo, hi, best_delta, values, lo > 0, float(t_max), n, hist)
