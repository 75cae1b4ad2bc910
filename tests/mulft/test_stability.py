"""robust_stability / worst_case_margin against independent ground truth."""

import json
import time

import numpy as np
import pytest

from mulft import Parameter, UncertainStateSpace
from mulft.blocks import BlockStructure, ComplexFull, RealScalar
from mulft.plant import closed_loop_a
from mulft.stability import robust_stability, worst_case_margin


def _c3_plant():
    # research digest C3: P = ss([0 a; -a -1], I, [1 a; 0 1], 0) (I + diag(d1, d2)), K = I, a = 1
    A = np.array([[0, 1.0], [-1.0, -1.0]])
    B, C = np.eye(2), np.array([[1, 1.0], [0, 1.0]])
    st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
    z = np.zeros((2, 0))
    return UncertainStateSpace.from_plant(A - B @ C, B, z, -C, np.zeros((2, 2)), np.zeros((2, 0)),
                                          np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 0)), st)


def _abscissa(a, b, c, d, delta):
    return np.max(np.linalg.eigvals(closed_loop_a(a, b, c, d, delta)).real)


def _c3_reference():
    """Independent exact margin: ray search over the box boundary on closed-loop eigenvalues."""
    sys = _c3_plant()
    plant = (sys.a, sys.b_w, sys.c_z, sys.d_zw)
    best = np.inf
    for th in np.linspace(0, 2 * np.pi, 361)[:-1]:
        v = np.array([np.cos(th), np.sin(th)])
        v /= np.max(np.abs(v))
        lo, hi = 0.0, 3.0
        if _abscissa(*plant, np.diag(hi * v)) < 0:
            continue
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if _abscissa(*plant, np.diag(mid * v)) >= 0 else (mid, hi)
        best = min(best, hi)
    return best


def test_c3_real_margin_sqrt2():
    ref = _c3_reference()
    assert ref == pytest.approx(np.sqrt(2), rel=1e-6)
    t0 = time.perf_counter()
    sm = robust_stability(_c3_plant(), n_grid=15)
    elapsed = time.perf_counter() - t0
    assert sm.nominally_stable and sm.verified and sm.certified
    assert "skewed" in sm.method and "fallback" not in sm.method  # ray search + skewed D-G path
    assert sm.lower <= ref <= sm.upper * (1 + 1e-12)
    assert sm.upper == pytest.approx(ref, rel=1e-6)
    assert sm.lower >= ref * (1 - 1e-2)
    assert elapsed < 10  # was ~15-30 s with the mu sweep; ~0.5 s on the skewed path
    assert max(abs(v) for v in sm.destabilizing.values()) == pytest.approx(sm.upper, rel=1e-9)
    sys = _c3_plant()
    assert _abscissa(sys.a, sys.b_w, sys.c_z, sys.d_zw,
                     sys.structure.delta(sm.destabilizing)) == pytest.approx(0, abs=1e-8)
    json.dumps(sm.to_dict())


def _pid_robstab_plant():
    """MATLAB robstab doc example ("Robust Stability of Uncertain System", Robust Control Toolbox
    reference page for robstab): G = tf(1,[1 .2 1])*(1+0.2*delta), delta = ultidyn 1x1,
    C = pid(1, 2, 0.9, 0.1), S = feedback(1, G*C). Published margin 0.84; ||M||inf = 1.18612
    (RobustAndOptimalControl.jl: 1.1861236982687908)."""
    kp, ki, kd, tf = 1.0, 2.0, 0.9, 0.1
    # states: xg (2, plant), xi (integrator), xf (derivative filter); u = C(s) e
    ag = np.array([[0, 1.0], [-1.0, -0.2]])
    bg = np.array([[0.0], [1.0]])
    cg = np.array([[1.0, 0.0]])
    # e = -(cg xg + 0.2 w); u = kp e + ki xi + (kd/tf)(e - xf); xi' = e; xf' = (e - xf)/tf
    ke = kp + kd / tf
    a = np.zeros((4, 4))
    b_w = np.zeros((4, 1))
    a[:2, :2] = ag - bg @ (ke * cg)
    a[:2, 2:3] = bg * ki
    a[:2, 3:4] = -bg * kd / tf
    b_w[:2] = -bg * ke * 0.2
    a[2, :2] = -cg[0]
    b_w[2] = -0.2
    a[3, :2] = -cg[0] / tf
    a[3, 3] = -1 / tf
    b_w[3] = -0.2 / tf
    c_z = np.hstack([cg, np.zeros((1, 2))])
    st = BlockStructure([ComplexFull("delta", 1, 1)])
    return (a, b_w, c_z, np.zeros((1, 1)), st), (kp, ki, kd, tf)


def test_pid_ultidyn_robstab_example():
    plant, (kp, ki, kd, tf) = _pid_robstab_plant()
    # independent: ||0.2 T||inf from polynomials, T = L / (1 + L), L = G0 C
    w = np.linspace(0, 20, 400001)
    s = 1j * w
    g0 = 1 / (s**2 + 0.2 * s + 1)
    c = kp + ki / np.where(s == 0, 1e-300, s) + kd * s / (tf * s + 1)
    t = g0 * c / (1 + g0 * c)
    hinf = np.max(np.abs(0.2 * t[1:]))
    assert hinf == pytest.approx(1.18612, abs=2e-5)
    sm = robust_stability(plant)
    assert sm.upper == pytest.approx(1 / hinf, rel=1e-4)
    assert sm.lower == pytest.approx(1 / hinf, rel=3e-3)
    assert round(sm.upper, 2) == 0.84 and sm.certified and sm.verified
    # the destabilising complex gain puts a pole at j * critical_frequency
    d = sm.destabilizing["delta"]
    acl = closed_loop_a(*plant[:4], np.atleast_2d(d))
    ev = np.linalg.eigvals(acl)
    assert np.min(np.abs(ev - 1j * sm.critical_frequency)) < 1e-5 * (1 + sm.critical_frequency)


def test_single_real_parameter_exact_with_physical_values():
    # mass-spring-damper with a follower-force-like coupling: damping c = 0.4 - 0.3 k_c;
    # x'' + c x' + x = 0 is marginal at c = 0 -> k_c = 4/3 (closed form); k_c in [0, 2]
    kc = Parameter("kc", 1.0, 0.0, 2.0)
    A = np.array([[0.0, 1.0], [-1.0, -0.4]]) + np.array([[0.0], [0.3]]) @ kc @ np.array([[0.0, 1.0]])
    sys = UncertainStateSpace.from_matrices(A)
    sm = robust_stability(sys)
    # normalised: kc = 1 + delta -> delta = 1/3
    assert sm.lower == sm.upper == pytest.approx(1 / 3, rel=1e-10)
    assert sm.critical_frequency == pytest.approx(1.0, rel=1e-9)
    assert sm.destabilizing_physical["kc"] == pytest.approx(4 / 3, rel=1e-10)
    assert sm.verified and sm.certified


def test_nominally_unstable_gives_zero_margin():
    st = BlockStructure([RealScalar("p"), ComplexFull("f", 1, 1)])
    a = np.array([[0.05, 1.0], [-1.0, 0.05]])
    plant = (a, np.ones((2, 2)), np.ones((2, 2)), np.zeros((2, 2)), st)
    sm = robust_stability(plant)
    assert sm.lower == sm.upper == 0.0 and not sm.nominally_stable
    assert "unstable" in sm.message
    wc = worst_case_margin(plant, ["p"])
    assert wc.upper == 0.0 and not wc.nominally_stable


def _skewed_reference():
    """Independent: min |d1| destabilising over d2 in [-1, 1] by grid + bisection."""
    sys = _c3_plant()
    plant = (sys.a, sys.b_w, sys.c_z, sys.d_zw)
    best = np.inf
    for d2 in np.linspace(-1, 1, 41):
        for sgn in (1, -1):
            lo, hi = 0.0, 4.0
            if _abscissa(*plant, np.diag([sgn * hi, d2])) < 0:
                continue
            for _ in range(50):
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if _abscissa(*plant, np.diag([sgn * mid, d2])) >= 0 else (mid, hi)
            best = min(best, hi)
    return best


def test_skewed_margin_c3():
    ref = _skewed_reference()
    assert ref == pytest.approx(1.5, rel=1e-6)  # digest C3 skewed case
    t0 = time.perf_counter()
    wc = worst_case_margin(_c3_plant(), ["d1"])
    elapsed = time.perf_counter() - t0
    assert wc.upper == pytest.approx(ref, rel=1e-6)
    assert wc.lower <= ref <= wc.upper * (1 + 1e-12)
    assert wc.lower >= ref * (1 - 1e-2)
    assert wc.certified and "skewed" in wc.method and "fallback" not in wc.method
    assert wc.verified and abs(wc.destabilizing["d2"]) <= 1 + 1e-12
    assert elapsed < 10  # was ~30 s with the certified bisection
    assert wc.certificate.interval == pytest.approx((-wc.lower, wc.lower))
    json.dumps(wc.to_dict())
    # robust_stability(scaled=...) is the same skewed margin
    assert robust_stability(_c3_plant(), scaled=["d1"]).lower == pytest.approx(wc.lower, rel=1e-12)


def test_skewed_margin_c3_upper_fast():
    ref = _skewed_reference()
    wc = worst_case_margin(_c3_plant(), ["d1"], certify=False, rtol=0.5, n_grid=6, max_bisect=1)
    assert wc.upper == pytest.approx(ref, rel=1e-6)
    assert wc.lower <= ref
    assert wc.verified


# ---- 2-DOF mass-spring-damper with a follower (circulatory) force --------------------------------
# x'' + C x' + K x = 0, M = I, K = [[2, p - 1], [-1, 1]], C = diag(c1, 0.1); uncertain follower
# coupling p in [-0.2, 0.8] and damper c1 in [0.05, 0.15]. Flutter when p grows / c1 drops.

def _msd_plant():
    p = Parameter("p", 0.3, -0.2, 0.8)
    c1 = Parameter("c1", 0.1, 0.05, 0.15)
    a = np.array([[0, 0, 1.0, 0], [0, 0, 0, 1.0], [-2.0, 1.0, 0, 0], [1.0, -1.0, 0, -0.1]])
    e3 = np.array([[0.0], [0.0], [1.0], [0.0]])
    a = a - e3 @ p @ np.array([[0.0, 1.0, 0.0, 0.0]]) - e3 @ c1 @ np.array([[0.0, 0.0, 1.0, 0.0]])
    return UncertainStateSpace.from_matrices(a)


def _msd_abscissa(p, c1):
    """Spectral abscissa of the physical model (batched over arrays p, c1), numpy only."""
    p, c1 = np.broadcast_arrays(np.asarray(p, float), np.asarray(c1, float))
    a = np.zeros(p.shape + (4, 4))
    a[..., 0, 2] = a[..., 1, 3] = 1.0
    a[..., 2, 0], a[..., 2, 1], a[..., 2, 2] = -2.0, 1.0 - p, -c1
    a[..., 3, 0], a[..., 3, 1], a[..., 3, 3] = 1.0, -1.0, -0.1
    return np.max(np.linalg.eigvals(a).real, axis=-1)


def _msd_reference(skewed=False):
    """Brute-force margin: along rays of the normalised box (or, skewed, for c1 on a grid of its
    range and p scaled), the first sign change of the abscissa on a fine t grid, then bisection."""
    t = np.linspace(0, 4, 801)
    if skewed:
        rays = [(s, d) for d in np.linspace(-1, 1, 41) for s in (1.0, -1.0)]
        point = lambda tt, ray: (0.3 + 0.5 * ray[0] * tt, 0.1 + 0.05 * ray[1] + 0 * tt)  # noqa: E731
    else:
        th = np.linspace(0, 2 * np.pi, 720, endpoint=False)
        v = np.stack([np.cos(th), np.sin(th)], 1)
        rays = v / np.max(np.abs(v), axis=1, keepdims=True)
        point = lambda tt, ray: (0.3 + 0.5 * ray[0] * tt, 0.1 + 0.05 * ray[1] * tt)  # noqa: E731
    best = np.inf
    for ray in rays:
        x = _msd_abscissa(*point(t, ray))
        if x[0] >= 0:
            return 0.0
        i = int(np.argmax(x >= 0))
        if x[i] < 0 or t[i] >= best:
            continue
        lo, hi = t[i - 1], t[i]
        for _ in range(45):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if _msd_abscissa(*point(np.array([mid]), ray))[0] >= 0 else (mid, hi)
        best = min(best, hi)
    return best


def test_mass_spring_damper_two_real_parameters():
    sys = _msd_plant()
    ref = _msd_reference()
    assert 1.0 < ref < 3.0
    t0 = time.perf_counter()
    sm = robust_stability(sys)
    elapsed = time.perf_counter() - t0
    assert sm.verified and sm.certified and "fallback" not in sm.method
    assert sm.upper == pytest.approx(ref, rel=1e-6)
    assert ref * (1 - 1e-2) <= sm.lower <= ref * (1 + 1e-9)
    assert elapsed < 10  # was 14 s with lower 0.27 vs upper 1.66 (gap 500 %)
    # the destabilising physical values give a flutter pole at the critical frequency
    phys = sm.destabilizing_physical
    assert _msd_abscissa(phys["p"], phys["c1"]) == pytest.approx(0, abs=1e-7)
    # skewed: p scaled, c1 over its whole range
    ref_s = _msd_reference(skewed=True)
    wc = worst_case_margin(sys, ["p"])
    assert wc.upper == pytest.approx(ref_s, rel=1e-6)
    assert ref_s * (1 - 1e-2) <= wc.lower <= ref_s * (1 + 1e-9)
    assert wc.certified and "fallback" not in wc.method


def _tiny_plant():
    # x' = (-1 + 0.5 d1 + 0.5 d2) x: margin 1 (d1 = d2 = 1); skewed d1 with d2 in [-1, 1]: 1
    st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
    return (np.array([[-1.0]]), np.array([[0.5, 0.5]]), np.ones((2, 1)), np.zeros((2, 2)), st)


def test_fallback_flagged_when_skewed_certificate_fails(monkeypatch):
    # wiring only (fast): a failing skewed certificate routes to the bisection, flagged
    import mulft.worst_case as wcm
    from mulft.real.skewed import SkewedCertificate

    failed = SkewedCertificate(0.0, (0.0, 0.0), False, 1.0, message="budget exhausted")
    monkeypatch.setattr(wcm, "skewed_lower", lambda *a, **k: failed)
    monkeypatch.setattr(wcm, "bisection_lower", lambda *a, **k: (0.5, ""))
    wc = worst_case_margin(_tiny_plant(), ["d1"])
    assert "fallback-bisection" in wc.method and "budget exhausted" in wc.message
    assert wc.lower == 0.5 and wc.upper == pytest.approx(1.0, rel=1e-9) and wc.verified


@pytest.mark.slow
def test_fallback_when_skewed_certificate_fails(monkeypatch):
    # the old mu-sweep paths still give valid bounds (slow: mu sweeps, ~10-30 s)
    import mulft.stability as stab
    import mulft.worst_case as wcm

    monkeypatch.setattr(stab, "skewed_lower", lambda *a, **k: None)
    monkeypatch.setattr(wcm, "skewed_lower", lambda *a, **k: None)
    w = np.array([0.0, 1.0])
    sm = robust_stability(_tiny_plant(), omega=w)
    assert "fallback" in sm.method and "mu sweep" in sm.message
    assert sm.upper == pytest.approx(1.0, rel=1e-9) and 0.99 <= sm.lower <= 1.0 + 1e-9
    wc = worst_case_margin(_tiny_plant(), ["d1"], omega=w, max_bisect=8)
    assert "fallback-bisection" in wc.method and "not applicable" in wc.message
    assert wc.upper == pytest.approx(1.0, rel=1e-9) and 0.9 <= wc.lower <= 1.0 + 1e-9


def test_bad_input():
    with pytest.raises(KeyError):
        worst_case_margin(_c3_plant(), ["nope"])
    with pytest.raises(TypeError):
        robust_stability(object())
