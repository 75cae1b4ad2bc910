"""Feasibility back ends, certificate re-use and one-sided chains of the certified skewed margin.

Ground truths: the closed-form mu of one repeated real block with a diagonalisable real-spectrum
matrix (``max |lambda|``), and closed-loop eigenvalue scans of research-digest case C3.
"""

import json

import numpy as np
import pytest

from mulft.blocks import BlockStructure, ComplexScalar, RealScalar
from mulft.plant import closed_loop_a
from mulft.real.dg_feasibility import DGFeasibility
from mulft.real.skewed import certified_skewed_margin, scaled_names


def _real_spectrum(n, rho, seed):
    """``T diag(l) T^-1`` with real ``l``, ``max |l| = rho``: mu for one repeated real block is rho."""
    rng = np.random.default_rng(seed)
    t = rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))
    lam = rng.uniform(-1, 1, n)
    lam *= rho / np.abs(lam).max()
    return t @ np.diag(lam) @ np.linalg.inv(t)


@pytest.mark.parametrize("solver", ["clarabel", "descent"])
def test_feasibility_backends_match_closed_form(solver):
    st = BlockStructure([RealScalar("p", 5)])
    prob = DGFeasibility(st, solver=solver)
    assert prob.solver == solver
    for seed in range(3):
        ok, d, g, lam = prob.solve(_real_spectrum(5, 0.9, seed))
        assert ok and lam < 0
        assert np.allclose(d, d.conj().T) and np.linalg.eigvalsh(d).min() > 0
        # mu = 1.1 > 1: no certificate can exist, whatever the back end or the stored ones
        assert not prob.solve(_real_spectrum(5, 1.1, seed))[0]


def test_auto_backend_switches_on_size():
    assert DGFeasibility(BlockStructure([RealScalar("a", 2), RealScalar("b")])).solver == "clarabel"
    big = DGFeasibility(BlockStructure([RealScalar("m", 13), RealScalar("b", 2)]))
    assert big.n_params == 2 * (169 + 4) and big.solver == "descent"


def test_stored_certificates_are_reused_and_rechecked():
    st = BlockStructure([RealScalar("p", 4)])
    prob = DGFeasibility(st)
    m = _real_spectrum(4, 0.8, 7)
    assert prob.solve(m)[0] and prob.n_solves == 1
    ok, d, g, _ = prob.solve(1.01 * m)  # the first certificate still holds (mu 0.808)
    assert ok and prob.n_reused == 1 and prob.n_solves == 1
    assert prob.check(1.01 * m, d, g)[0]


def test_feasibility_bad_input():
    st = BlockStructure([RealScalar("p", 2)])
    with pytest.raises(ValueError, match="solver"):
        DGFeasibility(st, solver="cvx")
    with pytest.raises(ValueError, match="2 x 2"):
        DGFeasibility(st).solve(np.eye(3))
    with pytest.raises(ValueError, match="finite"):
        DGFeasibility(st).solve(np.array([[np.nan, 0], [0, 0]]))


def _c3():
    a, c = np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([[1.0, 1.0], [0.0, 1.0]])
    st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
    return (a - c, np.eye(2), -c, np.zeros((2, 2)), st)


def _one_sided_reference(anchor):
    """Smallest s >= 0 with d1 = anchor - s, some d2 in [-1, 1], unstable (eigenvalue scan; C3 is
    stable for every d1 > -1.5, so the exact value is anchor + 1.5)."""
    pl = _c3()

    def unstable(d1):
        return any(np.max(np.linalg.eigvals(closed_loop_a(*pl[:4], np.diag([d1, d2]))).real) >= 0
                   for d2 in np.linspace(-1, 1, 161))

    lo, hi = 0.0, 6.0
    assert unstable(anchor - hi) and not unstable(anchor)
    for _ in range(45):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if unstable(anchor - mid) else (mid, hi)
    return hi


def test_one_sided_chain_is_contiguous_sound_and_tight():
    anchor = 0.5
    ref = _one_sided_reference(anchor)  # d1 from 0.5 downwards: exact 2.0
    assert abs(ref - 2.0) < 1e-9
    r = certified_skewed_margin(_c3(), ["d1"], mode="one-sided", anchor=anchor, direction=-1,
                                s_max=ref)
    assert r.certified and r.pieces
    assert r.pieces[0][1] == pytest.approx(anchor)
    for p, q in zip(r.pieces, r.pieces[1:]):
        assert q[1] == pytest.approx(p[0])
    assert r.pieces[-1][0] == pytest.approx(anchor - r.lower)
    assert r.interval == pytest.approx((anchor - r.lower, anchor))
    assert (1 - 1e-2) * ref <= r.lower <= ref
    single = certified_skewed_margin(_c3(), ["d1"], mode="one-sided", anchor=anchor, direction=-1,
                                     s_max=ref, max_pieces=1)
    assert single.certified and len(single.pieces) == 1 and single.lower <= r.lower * (1 + 1e-9)
    d = json.loads(json.dumps(r.to_dict()))
    assert len(d["pieces"]) == len(r.pieces) and d["certified"]


def test_one_sided_downward_and_descent_backend():
    ref = _one_sided_reference(0.0)  # d1 in [-s, 0]: exact 1.5
    r = certified_skewed_margin(_c3(), ["d1"], mode="one-sided", anchor=0.0, direction=-1, s_max=ref,
                                solver="descent")
    assert r.certified and (1 - 2e-2) * ref <= r.lower <= ref
    assert r.interval[1] == 0.0 and r.interval[0] == pytest.approx(-r.lower)


def test_target_stops_early():
    ref = _one_sided_reference(0.0)
    r = certified_skewed_margin(_c3(), ["d1"], mode="one-sided", direction=-1, s_max=ref,
                                target=0.5 * ref)
    assert r.certified and 0.5 * ref <= r.lower <= ref and len(r.pieces) == 1


def test_scaled_names_and_margin_arguments():
    st = BlockStructure([RealScalar("a"), ComplexScalar("c")])
    assert scaled_names(st, "a") == ["a"] and scaled_names(st, ("a", "c")) == ["a", "c"]
    with pytest.raises(KeyError, match="unknown block 'x'"):
        scaled_names(st, ["x"])
    with pytest.raises(ValueError, match="at least one"):
        scaled_names(st, [])
    with pytest.raises(ValueError, match="real scalar"):
        scaled_names(st, ["c"], real_scalar=True)
    with pytest.raises(ValueError, match="max_pieces"):
        certified_skewed_margin(_c3(), ["d1"], max_pieces=3)  # symmetric: one piece only
    with pytest.raises(ValueError, match="rtol"):
        certified_skewed_margin(_c3(), ["d1"], rtol=0.7)


def test_time_budget_is_reported():
    r = certified_skewed_margin(_c3(), ["d1"], mode="one-sided", direction=-1, s_max=1.5, max_time=0.0)
    assert not r.certified and r.lower == 0.0 and "max_time" in r.message


def test_piece_growth_caps_each_piece_and_stays_sound():
    """piece_growth: each piece at most twice the one before it; the chain is contiguous and its
    union is inside the exact one-sided margin (eigenvalue scan)."""
    ref = _one_sided_reference(0.5)
    g = certified_skewed_margin(_c3(), ["d1"], mode="one-sided", anchor=0.5, direction=-1, s_max=ref,
                                piece_growth=2.0)
    assert g.certified and g.lower <= ref
    sizes = [p[1] - p[0] for p in g.pieces]
    for a, b in zip(sizes, sizes[1:]):
        assert b <= 2.0 * a * (1 + 1e-9)
    for p, q in zip(g.pieces, g.pieces[1:]):
        assert q[1] == pytest.approx(p[0])
    with pytest.raises(ValueError, match="piece_growth"):
        certified_skewed_margin(_c3(), ["d1"], mode="one-sided", anchor=0.5, direction=-1, s_max=ref,
                                piece_growth=1.0)
