"""Constant-matrix skewed margin: closed forms and lower <= exact <= upper."""

import numpy as np
import pytest

from mulft.blocks import BlockStructure, ComplexScalar, RealScalar
from mulft.real.matrix_margin import (certified_matrix_margin, certify_matrix_interval, first_singular_value,
                                 recenter_matrix)


def test_recenter_determinant_identity():
    rng = np.random.default_rng(1)
    st = BlockStructure([RealScalar("s", 2), ComplexScalar("c")])
    M = rng.standard_normal((3, 3)) * 0.3
    Mp = recenter_matrix(M, st, "s", 0.5, 2.0)
    dp = np.diag([0.3, 0.3, 0.4 - 0.2j])
    d = dp.copy()
    d[0, 0] = d[1, 1] = 1.25 + 0.75 * 0.3
    C = np.diag([1.25, 1.25, 0.0])
    lhs = np.linalg.det(np.eye(3) - M @ d)
    rhs = np.linalg.det(np.eye(3) - M @ C) * np.linalg.det(np.eye(3) - Mp @ dp)
    assert abs(lhs - rhs) < 1e-12


def test_closed_form_margin_and_interval():
    st = BlockStructure([RealScalar("s"), RealScalar("d")])
    M = np.array([[0.5, 1.0], [0.2, 0.0]])  # det = 1 - 0.5 s - 0.2 s d: first zero s = 1/0.7
    r = certified_matrix_margin(M, st, "s", t_max=5.0, rtol=1e-4)
    assert r.certified and r.lower <= 1 / 0.7 <= r.upper <= (1 + 1e-3) * r.lower
    assert abs(r.values["d"].real) <= 1 + 1e-9
    assert abs(first_singular_value(M, st, "s", np.diag([0.0, 1.0]))) == pytest.approx(1 / 0.7)
    assert certify_matrix_interval(M, st, "s", 0.0, 1.4) and not certify_matrix_interval(M, st, "s", 0.0, 1.5)
    assert r.to_dict()["certified"] is True
