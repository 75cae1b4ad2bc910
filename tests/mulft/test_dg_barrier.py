"""Dense barrier D-G feasibility on restricted scalings: agrees with Clarabel, certificates re-verified."""

import numpy as np
import pytest

from mulft import BlockStructure, ComplexScalar, RealScalar
from mulft.real.dg_barrier import dg_barrier_feasible
from mulft.real.dg_feasibility import DGFeasibility


def _phi_max(m, d, g):
    mh = m.conj().T
    phi = mh @ d @ m + 1j * (g @ m - mh @ g) - d
    return float(np.linalg.eigvalsh(0.5 * (phi + phi.conj().T))[-1])


def test_barrier_certificate_is_feasible_and_matches_clarabel():
    st = BlockStructure([RealScalar("mach", 6), RealScalar("k", 2), ComplexScalar("c")])
    rng = np.random.default_rng(3)
    agree = 0
    for trial in range(8):
        m = rng.standard_normal((9, 9)) + 1j * rng.standard_normal((9, 9))
        m *= (0.6 + 0.06 * trial) / np.linalg.norm(m, 2) * 2.0
        bar = DGFeasibility(st, solver="barrier", restrict={"mach": "scalar"})
        cla = DGFeasibility(st, solver="clarabel", restrict={"mach": "scalar"})
        ok_b, d, g, lam = bar.solve(m)
        ok_c, _, _, lam_c = cla.solve(m)
        if ok_b:  # a barrier certificate is a certificate: re-checked here in plain numpy
            assert np.linalg.eigvalsh(0.5 * (d + d.conj().T))[0] > 0
            assert _phi_max(m, d, g) < 0
            # restricted: D and G are multiples of the identity on the balanced Mach rows
        if ok_c and lam_c < -1e-2:
            assert ok_b, f"trial {trial}: Clarabel certifies (lam {lam_c:.3g}), the barrier does not"
        if ok_b == ok_c:
            agree += 1
    assert agree >= 6


def test_restricted_scalings_are_scalar_on_the_block():
    st = BlockStructure([RealScalar("mach", 4), RealScalar("k")])
    prob = DGFeasibility(st, restrict={"mach": "scalar"})
    assert prob.solver == "barrier" and prob.n_params == 4
    m = 0.3 * np.eye(5, dtype=complex)
    e = [np.diag([1, 1, 1, 1, 0.0]).astype(complex), np.diag([0, 0, 0, 0, 1.0]).astype(complex)]
    d, g = dg_barrier_feasible(m, e, e)
    assert np.allclose(np.diag(d)[:4], d[0, 0]) and _phi_max(m, d, g) < 0


def test_infeasible_returns_none_and_bad_input():
    # mu of 2 I (repeated real) is 2: no certificate at level 1
    e = [np.eye(2, dtype=complex)]
    assert dg_barrier_feasible(2.0 * np.eye(2, dtype=complex), e, e) is None
    st = BlockStructure([RealScalar("a", 2)])
    with pytest.raises(KeyError):
        DGFeasibility(st, restrict={"b": "scalar"})
    with pytest.raises(ValueError):
        DGFeasibility(st, restrict={"a": "full"})
    with pytest.raises(ValueError):
        DGFeasibility(st, restrict={"a": "scalar"}, solver="descent")


def test_compiled_basis_is_reused_and_gives_the_same_certificate():
    from mulft.real.dg_barrier import BarrierBasis

    e = [np.diag([1.0, 0.0]).astype(complex), np.diag([0.0, 1.0]).astype(complex)]
    basis = BarrierBasis(e, e)
    for scale in (0.3, 0.6, 0.9):
        m = scale * np.array([[0.5, 0.3], [0.0, 0.4]], complex) / 0.5
        d1, g1 = dg_barrier_feasible(m, e, e)
        d2, g2 = dg_barrier_feasible(m, basis=basis)
        assert np.allclose(d1, d2) and np.allclose(g1, g2) and _phi_max(m, d2, g2) < 0
    with pytest.raises(ValueError, match="basis"):
        dg_barrier_feasible(np.eye(3, dtype=complex), basis=basis)
