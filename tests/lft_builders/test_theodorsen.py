"""Theodorsen's function, 2-D section forces and strip theory, against independent references."""

import numpy as np
import pytest
from scipy.special import kv

from lft_builders.aero.theodorsen import (
    THEODORSEN_METHODS,
    prandtl_glauert_factor,
    section_gaf,
    strip_theory_gaf,
    theodorsen_c,
    theodorsen_function,
    theodorsen_hodges_pierce,
    theodorsen_jones,
)
from lft_builders.modal import ModalModel
from lft_builders.structure import TypicalSection, WingPlanform, goland_wing

# Theodorsen's F(k), G(k) as tabulated in Bisplinghoff, Ashley & Halfman / Fung (4 decimals).
TABLE = {
    0.1: (0.8319, -0.1723),
    0.2: (0.7276, -0.1886),
    0.3: (0.6650, -0.1793),
    0.5: (0.5979, -0.1507),
    1.0: (0.5394, -0.1003),
    2.0: (0.5130, -0.0577),
}


def test_exact_against_textbook_table():
    k = np.array(sorted(TABLE))
    c = theodorsen_function(k)
    ref = np.array([complex(*TABLE[kk]) for kk in k])
    assert np.max(np.abs(c.real - ref.real)) < 6e-5
    assert np.max(np.abs(c.imag - ref.imag)) < 6e-5


def test_exact_against_modified_bessel_form():
    # independent representation: C(k) = K1(ik) / (K0(ik) + K1(ik))
    k = np.geomspace(1e-4, 50, 60)
    z = 1j * k
    ref = kv(1, z) / (kv(0, z) + kv(1, z))
    np.testing.assert_allclose(theodorsen_function(k), ref, rtol=1e-10, atol=1e-12)


def test_limits():
    assert theodorsen_function(0.0) == 1.0
    assert abs(theodorsen_function(1e-9) - 1) < 1e-7  # continuous at k = 0
    assert abs(theodorsen_function(1e4) - 0.5) < 1e-4
    for f in (theodorsen_jones, theodorsen_hodges_pierce):
        assert f(0.0) == 1.0
        assert abs(f(1e6) - 0.5) < 1e-5
    assert isinstance(theodorsen_function(0.3), complex)
    assert theodorsen_function([0.0, 0.3]).shape == (2,)


def test_approximations_close_to_exact():
    k = np.linspace(0, 3, 301)
    ce = theodorsen_function(k)
    for m in ("jones", "hp"):
        assert np.max(np.abs(theodorsen_c(k, m) - ce)) < 0.02
    # Jones' formula written out independently
    s = 1j * 0.4
    assert theodorsen_c(0.4, "jones") == pytest.approx(1 - 0.165 * s / (s + 0.0455) - 0.335 * s / (s + 0.3))
    assert set(THEODORSEN_METHODS) == {"exact", "jones", "hp"}


def test_bad_input():
    with pytest.raises(KeyError, match="unknown Theodorsen"):
        theodorsen_c(0.1, "bessel")
    with pytest.raises(ValueError, match=">= 0"):
        theodorsen_function(-0.1)
    with pytest.raises(ValueError, match="NaN"):
        theodorsen_function([0.1, np.nan])
    with pytest.raises(ValueError, match="subsonic"):
        prandtl_glauert_factor(1.2)
    with pytest.raises(ValueError, match="semi-chord"):
        section_gaf(0.1, a=0.0, b_m=0.0)


def test_section_quasi_steady_and_apparent_mass():
    b = 0.7
    a = -0.3
    Q0 = section_gaf(0.0, a, b)
    # steady lift q * 2b * 2 pi * alpha, acting at the quarter chord: moment arm (a + 1/2) b
    assert Q0[0, 1] == pytest.approx(-4 * np.pi * b)
    assert Q0[1, 1] == pytest.approx(4 * np.pi * b * (a + 0.5) * b)
    assert Q0[0, 0] == 0 and Q0[1, 0] == 0
    # quarter-chord EA: the circulatory moment vanishes
    Qc = section_gaf([0.2, 1.0], -0.5, b, parts="circulatory")
    assert np.allclose(Qc[:, 1, :], 0)
    # apparent mass in pure plunge: force -L = pi rho b^2 omega^2 h, i.e. q Q_hh = pi rho b^2 omega^2
    k = 0.8
    Qn = section_gaf(k, a, b, parts="noncirculatory")
    rho, V = 1.1, 50.0
    omega = k * V / b
    assert 0.5 * rho * V**2 * Qn[0, 0] == pytest.approx(np.pi * rho * b**2 * omega**2)
    # pitch apparent inertia: pi rho b^4 (1/8 + a^2) omega^2
    ref = np.pi * rho * b**4 * (1 / 8 + a * a) * omega**2
    assert (0.5 * rho * V**2 * Qn[1, 1]).real == pytest.approx(ref)
    # total = circulatory + non-circulatory
    np.testing.assert_allclose(section_gaf(k, a, b), section_gaf(k, a, b, parts="circulatory") + Qn)


def test_prandtl_glauert_scales_circulatory_only():
    k, a, b = 0.3, -0.2, 1.0
    f = 1 / np.sqrt(1 - 0.5**2)
    assert prandtl_glauert_factor(0.5) == pytest.approx(f)
    Qm = section_gaf(k, a, b, mach=0.5)
    Qc = section_gaf(k, a, b, parts="circulatory")
    Qn = section_gaf(k, a, b, parts="noncirculatory")
    np.testing.assert_allclose(Qm, f * Qc + Qn)


def _rigid_wing_model(planform, x_ea_frac=0.4):
    """Two rigid modes (unit upward plunge, unit nose-up twist) with contract mode shapes."""
    y = np.linspace(0, planform.semi_span_m, 201)
    shapes = {
        "y_m": y,
        "plunge_m": np.vstack([np.ones_like(y), np.zeros_like(y)]),
        "twist_rad": np.vstack([np.zeros_like(y), np.ones_like(y)]),
        "x_ea_m": planform.x_le(y) + x_ea_frac * planform.chord(y),
        "planform": planform,
    }
    return ModalModel(np.eye(2), np.eye(2), mode_shapes=shapes)


def test_strip_theory_rectangular_equals_span_times_section():
    pf = WingPlanform(5.0, 2.0)
    mm = _rigid_wing_model(pf, 0.4)
    k = np.array([0.0, 0.1, 0.5, 1.2])
    t = strip_theory_gaf(mm, k, theodorsen="exact", n_strips=7)
    assert t.b_ref == pytest.approx(1.0)
    a = (0.4 * 2.0 - 1.0) / 1.0
    Qs = section_gaf(k, a, 1.0)
    T = np.diag([-1.0, 1.0])  # upward plunge = -h
    np.testing.assert_allclose(t.Q[0], 5.0 * T @ Qs @ T, rtol=1e-12, atol=1e-12)


def test_strip_theory_tapered_local_reduced_frequency():
    # tapered wing: compare with a fine independent quadrature of the section forces
    pf = WingPlanform(4.0, 2.0, 1.0, sweep_le_deg=10.0)
    mm = _rigid_wing_model(pf, 0.35)
    k = np.array([0.2, 0.6])
    t = strip_theory_gaf(mm, k, theodorsen="jones", n_strips=400)
    b_ref = pf.area_m2() / 8.0
    assert t.b_ref == pytest.approx(b_ref)
    yg, wg = np.polynomial.legendre.leggauss(40)
    yg = 2.0 * (yg + 1)
    wg = 2.0 * wg
    ref = np.zeros((2, 2), dtype=complex)
    kk = 0.6
    for yy, ww in zip(yg, wg):
        c = 2.0 - 0.25 * yy
        b = c / 2
        a = (0.35 * c - c / 2) / b
        Q = section_gaf(kk * b / b_ref, a, b, theodorsen="jones")
        T = np.diag([-1.0, 1.0])
        ref += ww * T @ Q @ T
    np.testing.assert_allclose(t.Q[0, 1], ref, rtol=2e-5)


def test_strip_theory_typical_section_consistency():
    # a uniform rectangular wing in rigid modes is the typical section times the span
    ts = TypicalSection.hodges_pierce(b_m=0.5)
    pf = WingPlanform(3.0, 1.0)
    mm = _rigid_wing_model(pf, (ts.a + 1) / 2)
    k = [0.0, 0.3, 0.9]
    Qw = strip_theory_gaf(mm, k, n_strips=3).Q[0]
    Qt = ts.gaf_table(k).Q[0]
    T = np.diag([-1.0, 1.0])
    np.testing.assert_allclose(Qw, 3.0 * T @ Qt @ T, rtol=1e-12, atol=1e-12)


def test_strip_theory_goland_converges_and_errors():
    mm = goland_wing(n_elements=10).modal_model(n_modes=3)
    k = [0.0, 0.5]
    q1 = strip_theory_gaf(mm, k, n_strips=40).Q
    q2 = strip_theory_gaf(mm, k, n_strips=160).Q
    assert np.max(np.abs(q1 - q2)) < 2e-3 * np.max(np.abs(q2))
    with pytest.raises(KeyError, match="mode shapes"):
        strip_theory_gaf(ModalModel(np.eye(2), np.eye(2)), k)
    with pytest.raises(ValueError, match="n_strips"):
        strip_theory_gaf(mm, k, n_strips=0)
    with pytest.raises(ValueError, match="b_ref"):
        strip_theory_gaf(mm, k, b_ref_m=-1.0)
    t = strip_theory_gaf(mm, k, mach=0.3, b_ref_m=0.5)
    assert t.b_ref == 0.5 and t.mach[0] == 0.3


def test_strip_theory_goland_divergence_closed_form():
    # uniform cantilever, strip theory: torsional divergence at q_D = pi^2 GJ / (4 L^2 e c a0),
    # a0 = 2 pi, e = (x_ea - x_ac) = (0.33 - 0.25) c; checks the signs of the twist / lift coupling
    import scipy.linalg as sla

    mm = goland_wing(n_elements=20).modal_model(n_modes=8)
    Q0 = strip_theory_gaf(mm, [0.0], n_strips=100).Q[0, 0].real
    ev = sla.eigvals(mm.K, Q0)
    ev = ev[np.isfinite(ev)]
    q = ev.real[(np.abs(ev.imag) < 1e-8 * np.abs(ev)) & (ev.real > 0)].min()
    L, c, GJ = 6.096, 1.8288, 0.987581e6
    qd = np.pi**2 * GJ / (4 * L**2 * 0.08 * c * c * 2 * np.pi)
    assert q == pytest.approx(qd, rel=2e-3)
