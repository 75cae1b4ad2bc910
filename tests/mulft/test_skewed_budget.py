"""The time budget of the skewed certificate: out of time -> not certified, with the reason."""

import numpy as np

from mulft import BlockStructure, RealScalar
from mulft.real.skewed import certified_skewed_margin


def _c3():
    # research digest case C3: d1 scaled, d2 in [-1, 1]; exact skewed margin 1.5
    a, c = np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([[1.0, 1.0], [0.0, 1.0]])
    st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
    return (a - c, np.eye(2), -c, np.zeros((2, 2)), st)


def test_no_time_no_certificate():
    r = certified_skewed_margin(_c3(), ["d1"], s_max=1.5, max_time=0.0)
    assert not r.certified and r.lower == 0.0
    assert "time budget" in r.message


def test_one_sided_chain_out_of_time_names_the_budget():
    r = certified_skewed_margin(_c3(), ["d1"], mode="one-sided", anchor=0.0, s_max=1.5, max_time=0.0)
    assert not r.certified and "time budget" in r.message
    full = certified_skewed_margin(_c3(), ["d1"], mode="one-sided", anchor=0.0, s_max=1.5)
    assert full.certified and 0 < full.lower <= 1.5
