"""Dense and batched D-G LMI paths: same bounds as the structured one-at-a-time path, certified."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import mulft.bounds.lmi_ipm as lmi_ipm
from mulft import BlockStructure, ComplexFull, ComplexScalar, RealScalar, mu
from mulft.bounds.certificates import (certified_upper, certified_upper_stack, verify_upper,
                                       verify_upper_stack)
from mulft.bounds.scalings import osborne, osborne_stack
from mulft.bounds.upper import dg_upper_batch, upper_bound_stages
from mulft.sweep import mu_sweep


def _structures():
    return [
        BlockStructure([RealScalar("a"), RealScalar("b"), ComplexScalar("c"), ComplexScalar("d")]),
        BlockStructure([RealScalar("q", 2), ComplexScalar("c"), ComplexFull("f", 1, 2)]),
    ]


def _ms(st, k, seed):
    rng = np.random.default_rng(seed)
    nw, nz = st.shape
    return rng.standard_normal((k, nz, nw)) + 1j * rng.standard_normal((k, nz, nw))


@pytest.mark.parametrize("which", [0, 1])
def test_dense_solver_matches_structured(which, monkeypatch):
    st = _structures()[which]
    for M in _ms(st, 1, 1 + which):
        dense = upper_bound_stages(M, st)
        monkeypatch.setattr(lmi_ipm, "dense_is_small", lambda s: False)
        structured = upper_bound_stages(M, st)
        monkeypatch.undo()
        assert dense["method"] == structured["method"]
        assert abs(dense["beta"] / structured["beta"] - 1) < 1e-10


@pytest.mark.parametrize("which", [0, 1])
def test_batch_matches_single_and_ignores_the_batch(which):
    st = _structures()[which]
    Ms = _ms(st, 2, 10 + which)
    rb = dg_upper_batch(Ms, st)
    alone = dg_upper_batch(Ms[1:2], st)[0]
    assert alone["beta"] == pytest.approx(rb[1]["beta"], rel=1e-13)
    for M, r in zip(Ms, rb):
        one = upper_bound_stages(M, st)
        assert abs(r["beta"] / one["beta"] - 1) < 1e-10
        D = (r["D_r"], r["D_c"]) if st.shape[0] != st.shape[1] else r["D_r"]
        assert verify_upper(M, st, D, r["G"], r["beta"])


def test_stacked_certificates_match_one_by_one():
    st = _structures()[1]
    Ms = _ms(st, 4, 7)
    nw, nz = st.shape
    rng = np.random.default_rng(3)
    d = np.exp(rng.standard_normal((4, len(st))))
    Dr = np.stack([np.diag(np.repeat(x, np.diff(st.row_offsets))) for x in d]).astype(complex)
    Dc = np.stack([np.diag(np.repeat(x, np.diff(st.col_offsets))) for x in d]).astype(complex)
    beta, (Drp, Dcp, Gp) = certified_upper_stack(Ms, st, Dr, Dc)
    for i in range(4):
        b1 = certified_upper(Ms[i], st, Dr[i], Dc[i])[0]
        assert beta[i] == pytest.approx(b1, rel=1e-12)
    ok = verify_upper_stack(Ms, st, Drp, Dcp, Gp, beta)
    assert ok.all()
    assert not verify_upper_stack(Ms, st, Drp, Dcp, Gp, 0.999 * beta).any()
    assert np.allclose(osborne_stack(Ms, st), np.stack([osborne(M, st) for M in Ms]), rtol=1e-12)


def _plant(n=4, nx=6, seed=0):
    rng = np.random.default_rng(seed)
    A = -np.eye(nx) + 0.5 * rng.standard_normal((nx, nx)) - 1.5 * np.eye(nx)
    st = BlockStructure([RealScalar("a"), RealScalar("b"), ComplexScalar("c"), ComplexScalar("d")])
    return (A, rng.standard_normal((nx, n)), rng.standard_normal((n, nx)), np.zeros((n, n)), st)


def test_sweep_upper_batched_equals_pointwise_and_chunking():
    sys_ = _plant()
    omega = np.linspace(0.1, 3.0, 5)
    sw = mu_sweep(sys_, omega, lower=False, refine=False, progress=False)
    assert all(r.verified_upper for r in sw.results)
    assert all(r.info["lmi_stop"] == "batched" for r in sw.results)
    from mulft.plant import plant_freqresp

    ms = plant_freqresp(*sys_[:4], omega)
    single = np.array([mu(m, sys_[4], lower=False).upper for m in ms[::2]])
    np.testing.assert_allclose(sw.upper[::2], single, rtol=1e-10)
    with ThreadPoolExecutor(2) as ex:
        sw2 = mu_sweep(sys_, omega, lower=False, refine=False, progress=False, executor=ex,
                       n_chunks=3)
    np.testing.assert_allclose(sw.upper, sw2.upper, rtol=1e-13)  # to rounding


def test_mu_reuses_a_batched_certificate():
    st = _structures()[0]
    M = _ms(st, 1, 5)[0]
    h = dg_upper_batch(M[None], st)[0]
    r = mu(M, st, lower=False, warm_start=dict(D_r=h["D_r"], D_c=h["D_c"], G=h["G"], lmi_done=True))
    assert r.verified_upper and r.info["lmi_stop"] == "batched"
    assert r.upper == pytest.approx(h["beta"], rel=1e-12)


@pytest.mark.slow
def test_sweep_with_lower_bounds_reuses_the_batched_certificate():
    sys_ = _plant(seed=1)
    omega = np.linspace(0.2, 2.0, 2)
    sw = mu_sweep(sys_, omega, refine=False, progress=False, restarts=1)
    assert np.all(sw.lower <= sw.upper)
    assert all(r.verified_upper for r in sw.results)
    from mulft.plant import plant_freqresp

    ms = plant_freqresp(*sys_[:4], omega)
    single = np.array([mu(m, sys_[4], lower=False).upper for m in ms])
    assert np.all(sw.upper <= single * (1 + 1e-10))


def test_low_rank_batch_form_matches_single():
    # 10 rows and no repeated-scalar D block: the batch uses the V Phi V^H (low-rank) form
    st = BlockStructure([RealScalar(f"r{i}") for i in range(4)] + [ComplexScalar(f"c{i}") for i in range(4)]
                        + [ComplexFull("f", 2, 1)])
    Ms = _ms(st, 2, 21)
    for M, r in zip(Ms, dg_upper_batch(Ms, st)):
        assert abs(r["beta"] / upper_bound_stages(M, st)["beta"] - 1) < 1e-10
        assert verify_upper(M, st, (r["D_r"], r["D_c"]), r["G"], r["beta"])
