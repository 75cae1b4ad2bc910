"""Certified skewed margins (mulft.real.skewed) against independent ground truth."""

import json

import numpy as np
import pytest

from mulft.blocks import BlockStructure, RealScalar
from mulft.plant import closed_loop_a
from mulft.real.crossing import real_crossings
from mulft.real.dg_feasibility import DGFeasibility
from mulft.real.recenter import recenter_plant
from mulft.real.skewed import certified_skewed_margin


def _c3():
    # research digest C3: P = ss([0 1; -1 -1], I, [1 1; 0 1], 0)(I + diag(d1, d2)), K = I
    A, C = np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([[1.0, 1.0], [0.0, 1.0]])
    st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
    return (A - C, np.eye(2), -C, np.zeros((2, 2)), st)


def _abscissa(pl, d1, d2):
    return np.max(np.linalg.eigvals(closed_loop_a(*pl[:4], np.diag([d1, d2]))).real)


def _c3_skewed_reference(sign=None):
    """min |d1| (d1 of the given sign, or either) destabilising over d2 in [-1, 1]: grid + bisection
    on closed-loop eigenvalues (independent of any mu code)."""
    pl = _c3()
    best = np.inf
    for d2 in np.linspace(-1, 1, 81):
        for sgn in ((1, -1) if sign is None else (sign,)):
            lo, hi = 0.0, 4.0
            if _abscissa(pl, sgn * hi, d2) < 0:
                continue
            for _ in range(50):
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if _abscissa(pl, sgn * mid, d2) >= 0 else (mid, hi)
            best = min(best, hi)
    return best


def test_recenter_plant_matches_closed_loop():
    rng = np.random.default_rng(3)
    st = BlockStructure([RealScalar("f", 3), RealScalar("s")])
    a = rng.standard_normal((5, 5)) - 4 * np.eye(5)
    b, c, d = rng.standard_normal((5, 4)), rng.standard_normal((4, 5)), 0.2 * rng.standard_normal((4, 4))
    a2, b2, c2, d2 = recenter_plant(a, b, c, d, st, ["f"], 0.1, 0.5)
    for dp, ds in [(-1.0, 0.3), (0.4, -0.7), (1.0, 1.0)]:
        ref = closed_loop_a(a, b, c, d, st.delta({"f": 0.3 + 0.2 * dp, "s": ds}))
        new = closed_loop_a(a2, b2, c2, d2, st.delta({"f": dp, "s": ds}))
        assert np.allclose(ref, new, atol=1e-10)


def test_dg_feasibility_single_real_exact():
    # one repeated real scalar: mu = max |real eigenvalue| (closed form); feasible iff < 1
    st = BlockStructure([RealScalar("p", 2)])
    m = np.array([[0.0, 1.0], [0.64, 0.0]])  # eigenvalues +-0.8
    prob = DGFeasibility(st)
    assert prob.solve(m)[0]
    assert not prob.solve(1.3 * m)[0]  # eigenvalues +-1.04


def test_c3_skewed_symmetric_and_one_sided():
    ref = _c3_skewed_reference()
    assert ref == pytest.approx(1.5, rel=1e-6)  # digest C3 skewed case: exact 1.5
    r = certified_skewed_margin(_c3(), ["d1"], s_max=2.0)
    assert r.certified and r.lower <= ref
    assert r.lower >= ref * (1 - 1e-2)
    json.dumps(r.to_dict())
    # one-sided, d1 increasing from 0: the positive-side reference
    assert not np.isfinite(_c3_skewed_reference(sign=1))  # no crossing for d1 > 0 (up to 4)
    ref_neg = _c3_skewed_reference(sign=-1)
    r1 = certified_skewed_margin(_c3(), ["d1"], mode="one-sided", anchor=0.0, direction=-1,
                                 s_max=2.0)
    assert r1.certified and r1.lower <= ref_neg and r1.lower >= ref_neg * (1 - 1e-2)
    assert r1.interval == pytest.approx((-r1.lower, 0.0))


def test_skewed_never_above_exact_single_parameter():
    # one real parameter: the exact crossing is the truth (Kronecker pencil, no mu)
    st = BlockStructure([RealScalar("k")])
    a = np.array([[0.0, 1.0], [-1.0, -0.2]])
    b, c = np.array([[0.0], [1.0]]), np.array([[0.0, 0.5]])
    exact = real_crossings(a, b, c, np.zeros((1, 1))).margin_positive  # 0.4
    # s_max from a verified destabilising point (as robust_flutter_margin does); a cover that
    # stalls at the isolated critical frequency steps s down, never up
    r = certified_skewed_margin((a, b, c, np.zeros((1, 1)), st), ["k"], mode="one-sided",
                                s_max=exact)
    assert r.certified and exact * (1 - 1e-2) <= r.lower <= exact


def test_bad_input():
    with pytest.raises(KeyError):
        certified_skewed_margin(_c3(), ["nope"])
    with pytest.raises(ValueError, match="mode"):
        certified_skewed_margin(_c3(), ["d1"], mode="sideways")
