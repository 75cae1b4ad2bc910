"""Pareto dominance for multi-objective minimisation: non-dominated filter and sorting.

Point ``a`` dominates ``b`` when ``a <= b`` in every objective and ``a < b`` in at least one
(Deb, Pratap, Agarwal and Meyarivan, "A fast and elitist multiobjective genetic algorithm:
NSGA-II", IEEE Trans. Evol. Comput. 6(2), 2002).

Examples
--------
>>> import numpy as np
>>> F = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0], [3.0, 3.0]])
>>> non_dominated(F).tolist()
[True, True, True, False]
>>> non_dominated_sort(F).tolist()
[0, 0, 0, 1]
"""

from __future__ import annotations

import numpy as np

__all__ = ["dominates", "non_dominated", "non_dominated_sort"]


def _objectives(F) -> np.ndarray:
    F = np.asarray(F, dtype=float)
    if F.ndim != 2:
        raise ValueError(f"objectives must be a (n_points, n_objectives) array, got shape {F.shape}")
    if np.any(np.isnan(F)):
        raise ValueError("objectives contain NaN")
    return F


def dominates(a, b) -> bool:
    """True when objective vector ``a`` Pareto-dominates ``b`` (minimisation).

    Parameters
    ----------
    a, b : (m,) arrays

    Returns
    -------
    bool
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    return bool(np.all(a <= b) and np.any(a < b))


def non_dominated(F) -> np.ndarray:
    """Mask of the points not dominated by any other point (the first front).

    Parameters
    ----------
    F : (n, m) array
        Objective values (minimised).

    Returns
    -------
    (n,) bool ndarray
    """
    F = _objectives(F)
    le = np.all(F[:, None, :] <= F[None, :, :], axis=2)
    lt = np.any(F[:, None, :] < F[None, :, :], axis=2)
    dom = le & lt  # dom[i, j]: i dominates j
    return ~np.any(dom, axis=0)


def non_dominated_sort(F) -> np.ndarray:
    """Front rank of every point (0 = non-dominated, 1 = non-dominated once front 0 is removed, ...).

    Parameters
    ----------
    F : (n, m) array
        Objective values (minimised).

    Returns
    -------
    (n,) int ndarray
    """
    F = _objectives(F)
    rank = np.full(F.shape[0], -1, dtype=int)
    left = np.arange(F.shape[0])
    r = 0
    while left.size:
        nd = non_dominated(F[left])
        rank[left[nd]] = r
        left = left[~nd]
        r += 1
    return rank
