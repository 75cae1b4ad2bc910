"""Mixed-mu bounds on rank-one matrices against the closed form (Young 1994; Chen, Fan & Nett 1994).

The reference ``mu = min_x sum_real |Re c_j + x Im c_j| + sqrt(1 + x^2) sum_complex |c_j|`` is
computed here independently (dense evaluation at the breakpoints and on a fine grid), not with
:mod:`mulft.bounds.lower_rank_one`.
"""

import numpy as np
import pytest

from mulft import mu
from mulft.blocks import BlockStructure, ComplexFull, ComplexScalar, RealScalar


def _reference(u, v, st):
    c, real = [], []
    for i, b in enumerate(st.blocks):
        vj, uj = v[st.row_slice(i)], u[st.col_slice(i)]
        c.append(np.linalg.norm(vj) * np.linalg.norm(uj) if b.kind == "full" else np.vdot(vj, uj))
        real.append(b.kind == "real")
    c, real = np.array(c), np.array(real)
    cr, rho = c[real], np.abs(c[~real]).sum()
    nz = cr.imag != 0
    xs = np.concatenate([-cr.real[nz] / cr.imag[nz], [0.0]])
    lo, hi = xs.min() - 10, xs.max() + 10
    grid = np.concatenate([xs, np.linspace(lo, hi, 20001)])
    f = np.abs(cr.real[None, :] + grid[:, None] * cr.imag[None, :]).sum(axis=1) + np.sqrt(1 + grid**2) * rho
    i = int(np.argmin(f))
    # refine the grid minimum by golden section on the convex function
    a, b = grid[i] - (hi - lo) / 1e4, grid[i] + (hi - lo) / 1e4
    fun = lambda x: np.abs(cr.real + x * cr.imag).sum() + np.sqrt(1 + x * x) * rho  # noqa: E731
    for _ in range(200):
        m1, m2 = a + (b - a) * 0.382, a + (b - a) * 0.618
        a, b = (a, m2) if fun(m1) < fun(m2) else (m1, b)
    return min(float(f.min()), fun(0.5 * (a + b)))


def _random_case(rng, mixed="3r3c"):
    if mixed == "3r3c":
        blocks = [RealScalar(f"r{j}") for j in range(3)] + [ComplexScalar(f"c{j}") for j in range(3)]
    else:
        blocks = [RealScalar(f"r{j}", int(rng.integers(1, 3))) for j in range(int(rng.integers(1, 6)))]
        blocks += [ComplexScalar(f"c{j}", int(rng.integers(1, 3))) for j in range(int(rng.integers(1, 4)))]
        blocks += [ComplexFull(f"f{j}", int(rng.integers(1, 3)), int(rng.integers(1, 3)))
                   for j in range(int(rng.integers(0, 2)))]
    st = BlockStructure(blocks)
    rows, cols = st.shape
    u = (rng.standard_normal(cols) + 1j * rng.standard_normal(cols)) * 10 ** rng.uniform(-2, 2, cols)
    v = (rng.standard_normal(rows) + 1j * rng.standard_normal(rows)) * 10 ** rng.uniform(-2, 2, rows)
    return np.outer(u, v.conj()), st, u, v


def _ratios(seed, n, mixed):
    rng = np.random.default_rng(seed)
    lo, up = [], []
    for _ in range(n):
        m, st, u, v = _random_case(rng, mixed)
        ref = _reference(u, v, st)
        r = mu(m, st, tol=1e-6)
        assert r.lower <= r.upper
        assert r.lower <= ref * (1 + 1e-9)  # a lower bound is never above the exact value
        assert r.upper >= ref * (1 - 1e-7)  # an upper bound is never below it
        if ref > 0:
            lo.append(r.lower / ref)
            up.append(r.upper / ref)
    return np.array(lo), np.array(up)


@pytest.mark.parametrize("mixed", ["3r3c", "varied"])
def test_rank_one_lower_reaches_closed_form(mixed):
    lo, _ = _ratios(5, 4, mixed)
    assert np.all(lo >= 1 - 1e-5)


@pytest.mark.slow
def test_rank_one_campaign_distribution():
    out = {}
    for mixed in ("3r3c", "varied"):
        lo, up = _ratios(123, 1000, mixed)
        out[mixed] = (lo.size, float(np.mean(lo >= 1 - 1e-5)), float(lo.min()), float(up.max()))
    print("\nrank-one campaign (n, share lower >= exact (1 - 1e-5), min lower/exact, max upper/exact):",
          out)
    assert all(v[1] >= 0.99 for v in out.values())
