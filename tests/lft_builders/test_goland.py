"""Goland wing flutter with Theodorsen strip theory, sea level: 137 m/s at 70.7 rad/s (Goland 1945).

Two small flutter solvers are written here, independently of lft_builders.flutter.solvers: a V-g (k) method
and a NASTRAN-style p-k iteration. When lft_builders.flutter provides pk_method / k_method, they are
compared too.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from lft_builders.aero.theodorsen import strip_theory_gaf
from lft_builders.structure import goland_wing

RHO = 1.225
V_REF, W_REF = 137.0, 70.7  # m/s, rad/s


@pytest.fixture(scope="module")
def goland():
    mm = goland_wing(n_elements=20).modal_model(n_modes=6)
    k = np.concatenate([np.linspace(0.0, 2.0, 401), np.linspace(2.1, 10.0, 80)])
    tab = strip_theory_gaf(mm, k, theodorsen="exact", n_strips=40)
    return mm, tab


def k_method(M, K, table, rho, k_grid):
    """V-g method: K (1 + i g) x = omega^2 [M + rho b^2 / (2 k^2) Q(ik)] x; lowest g: - -> + crossing."""
    b = table.b_ref
    rows = []
    for k in np.sort(k_grid)[::-1]:  # speed increases as k decreases
        A = M + rho * b**2 / (2 * k**2) * table.interpolate(k)
        lam = np.linalg.eigvals(np.linalg.solve(K, A))
        with np.errstate(invalid="ignore", divide="ignore"):  # Re lam <= 0: no oscillatory solution
            om = 1 / np.sqrt(lam.real)
        g = lam.imag / lam.real
        o = np.argsort(om)
        rows.append(np.c_[om[o] * b / k, om[o], g[o]])
    r = np.array(rows)
    best = None
    for j in range(r.shape[1]):
        g = r[:, j, 2]
        for i in np.where((g[:-1] < 0) & (g[1:] >= 0))[0]:
            t = -g[i] / (g[i + 1] - g[i])
            V = r[i, j, 0] + t * (r[i + 1, j, 0] - r[i, j, 0])
            w = r[i, j, 1] + t * (r[i + 1, j, 1] - r[i, j, 1])
            if best is None or V < best[0]:
                best = (V, w)
    return best


def pk_root(M, K, table, rho, V, omega_guess, iters=60):
    """p-k iteration (NASTRAN PK form) for the root nearest omega_guess: returns complex p [rad/s]."""
    b = table.b_ref
    n = M.shape[0]
    q = 0.5 * rho * V**2
    w = omega_guess
    Minv = np.linalg.inv(M)
    for _ in range(iters):
        k = max(w * b / V, 1e-4)
        Q = table.interpolate(k)
        Keff = K - q * Q.real
        Beff = -rho * b * V * Q.imag / (2 * k)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Keff, -Minv @ Beff]])
        ev = np.linalg.eigvals(A)
        ev = ev[ev.imag > 0]
        p = ev[np.argmin(np.abs(ev.imag - w))]
        if abs(p.imag - w) < 1e-10 * max(w, 1.0):
            break
        w = p.imag
    return p


def pk_flutter(M, K, table, rho, speeds):
    """Track every mode along the speed list by frequency continuity; first Re p crossing, refined."""
    w0 = np.sqrt(np.diag(K) / np.diag(M))
    best = None
    for w_start in w0:
        w, prev = w_start, None
        for V in speeds:
            p = pk_root(M, K, table, rho, V, w)
            if prev is not None and prev[1].real < 0 <= p.real:
                wl = prev[1].imag

                def f(v, wl=wl):
                    return pk_root(M, K, table, rho, v, wl).real

                Vf = brentq(f, prev[0], V, xtol=1e-6)
                pf = pk_root(M, K, table, rho, Vf, wl)
                if best is None or Vf < best[0]:
                    best = (Vf, pf.imag)
                break
            prev, w = (V, p), p.imag
    return best


def test_goland_strip_theory_k_method(goland):
    mm, tab = goland
    V, w = k_method(mm.M, mm.K, tab, RHO, tab.k[(tab.k >= 0.02) & (tab.k <= 2.0)])
    assert V == pytest.approx(V_REF, rel=0.02)
    assert w == pytest.approx(W_REF, rel=0.03)
    # at rho = 1.02 (the density the 3-D studies use): 146.8 m/s, 69.7 rad/s (digest section 11.2)
    V2, w2 = k_method(mm.M, mm.K, tab, 1.02, tab.k[(tab.k >= 0.02) & (tab.k <= 2.0)])
    assert V2 == pytest.approx(146.8, rel=0.01)
    assert w2 == pytest.approx(69.7, rel=0.01)


def test_goland_strip_theory_pk_method_agrees(goland):
    mm, tab = goland
    Vk, wk = k_method(mm.M, mm.K, tab, RHO, tab.k[(tab.k >= 0.02) & (tab.k <= 2.0)])
    Vp, wp = pk_flutter(mm.M, mm.K, tab, RHO, np.arange(60.0, 200.0, 10.0))
    assert Vp == pytest.approx(V_REF, rel=0.02)
    assert wp == pytest.approx(W_REF, rel=0.03)
    # at g = 0 the k and p-k methods solve the same equation: they agree closely
    assert Vp == pytest.approx(Vk, rel=2e-3)
    assert wp == pytest.approx(wk, rel=2e-3)


def test_goland_mode_and_c_k_sensitivity():
    # four modes already carry the flutter mechanism (first bending + first torsion), and
    # Jones' C(k) moves the answer by well under 2 %
    k = np.linspace(0.02, 2.0, 300)
    mm4 = goland_wing(n_elements=12).modal_model(n_modes=4)
    V4, _ = k_method(mm4.M, mm4.K, strip_theory_gaf(mm4, k, n_strips=30), RHO, k)
    Vj, _ = k_method(mm4.M, mm4.K, strip_theory_gaf(mm4, k, theodorsen="jones", n_strips=30), RHO, k)
    assert V4 == pytest.approx(V_REF, rel=0.02)
    assert Vj == pytest.approx(V4, rel=0.02)


def test_goland_against_lft_builders_flutter(goland):
    """Cross-check of lft_builders.flutter (p-k and k) against the independent solvers above."""
    flutter = pytest.importorskip("lft_builders.flutter")
    if not (hasattr(flutter, "pk_method") and hasattr(flutter, "k_method")):
        pytest.skip("lft_builders.flutter.pk_method / k_method not available")
    mm, tab = goland
    Vp, wp = pk_flutter(mm.M, mm.K, tab, RHO, np.arange(60.0, 200.0, 10.0))
    res = flutter.pk_method(mm, tab, np.linspace(60.0, 200.0, 29), rho_kgm3=RHO)
    fp = res.flutter
    assert fp is not None
    assert fp.speed_mps == pytest.approx(Vp, rel=2e-3)
    assert 2 * np.pi * fp.frequency_hz == pytest.approx(wp, rel=2e-3)
    rk = flutter.k_method(mm, tab, np.linspace(0.02, 2.0, 400), rho_kgm3=RHO)
    assert rk.flutter is not None
    assert rk.flutter.speed_mps == pytest.approx(Vp, rel=3e-3)
