"""Pareto dominance helpers against a brute-force definition."""

import numpy as np
import pytest

from mulft.pareto import dominates, non_dominated, non_dominated_sort


def test_against_brute_force():
    rng = np.random.default_rng(0)
    F = np.round(rng.random((60, 3)), 1)  # ties included
    nd = non_dominated(F)
    for i in range(len(F)):
        dominated = any(dominates(F[j], F[i]) for j in range(len(F)) if j != i)
        assert nd[i] == (not dominated)
    r = non_dominated_sort(F)
    for i in range(len(F)):
        for j in range(len(F)):
            if dominates(F[i], F[j]):
                assert r[i] < r[j]
    with pytest.raises(ValueError, match="n_points"):
        non_dominated([1.0, 2.0])
