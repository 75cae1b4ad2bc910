"""Gust columns: Sears function vs its closed form and tabulated values, strip theory, DLM gust."""

import numpy as np
import pytest

from lft_builders.aero.gust import (GustColumn, dlm_gust_column, section_gust_forces, sears_closed_form,
                                    sears_function, strip_gust_column)
from lft_builders.aero.piston import piston_body_gaf, piston_body_gust
from lft_builders.structure.planform import WingPlanform
from lft_builders.modal import ModalModel


def test_sears_product_form_equals_closed_form():
    k = np.concatenate([[0.0], np.geomspace(1e-3, 50.0, 200)])
    assert np.allclose(sears_function(k), sears_closed_form(k), rtol=0, atol=1e-12)


def test_sears_reference_values_and_limits():
    # leading-edge referenced S_LE = S exp(-ik) (recomputed reference values)
    k = np.array([0.1, 0.5, 1.0])
    ref = np.array([0.801 - 0.245j, 0.439 - 0.290j, 0.305 - 0.242j])
    assert np.allclose(sears_function(k, reference="leading_edge"), ref, atol=1.5e-3)
    # high-frequency asymptote |S| ~ 1 / sqrt(2 pi k)
    kk = np.array([50.0, 200.0])
    assert np.allclose(np.abs(sears_function(kk)), 1 / np.sqrt(2 * np.pi * kk), rtol=1e-2)
    # Kuessner approximations: exact at k = 0; tabulated values (recomputed by hand)
    tab = {"jones": [0.787 - 0.241j, 0.425 - 0.305j, 0.287 - 0.239j],
           "sears-sparks": [0.809 - 0.291j, 0.432 - 0.322j, 0.258 - 0.314j]}
    for m, vals in tab.items():
        s = sears_function(np.array([0.0, 0.1, 0.5, 1.0]), method=m, reference="leading_edge")
        assert s[0] == 1.0
        assert np.allclose(s[1:], vals, atol=1.5e-3)
        assert np.abs(s[1:] - ref).max() < (0.03 if m == "jones" else 0.09)
    with pytest.raises(ValueError):
        sears_function(0.1, method="nope")


def rigid_plunge_wing(semi_span_m, chord_m=2.0):
    pf = WingPlanform(semi_span_m, chord_m)
    ys = np.linspace(0, semi_span_m, 5)
    shapes = {"y_m": ys, "plunge_m": np.ones((1, 5)), "twist_rad": np.zeros((1, 5)),
              "x_ea_m": np.full(5, 0.4 * chord_m), "planform": pf}
    return ModalModel(np.eye(1), np.eye(1), mode_shapes=shapes)


def test_strip_gust_column_is_2d_sears_for_rigid_plunge():
    s, b = 8.0, 1.0
    mm = rigid_plunge_wing(s, 2 * b)
    k = np.array([0.0, 0.2, 1.0])
    col = strip_gust_column(mm, k, x_ref_m=b, n_strips=10)  # gust given at mid-chord
    # plunge up: the generalised force is the lift 4 pi b s S(k) per unit gust angle
    assert np.allclose(col.Qg[:, 0], 4 * np.pi * b * s * sears_function(k), rtol=1e-12)
    # the typical-section column: [-L, M_ea] with the lift at the quarter chord
    f = section_gust_forces(k, a=-0.2, b_m=b, x_ref_m=0.0)
    assert np.allclose(f[:, 1] / f[:, 0], -b * (0.5 - 0.2))


@pytest.mark.parametrize("semi_span, tol", [(10.0, 0.14), (40.0, 0.075)])
def test_dlm_gust_column_tends_to_sears(semi_span, tol):
    """High-aspect-ratio wing (semi-span / chord 5 and 20, wall-mounted): the normalised DLM gust
    lift Q_g(k)/Q_g(0) approaches Sears' 2-D function, closer at the higher aspect ratio; the
    steady value approaches the 2-D 4 pi b s."""
    mm = rigid_plunge_wing(semi_span)
    k = np.array([0.0, 0.1, 0.4, 1.0])
    col = dlm_gust_column(mm, k, 0.0, n_chord=4, n_span=int(semi_span), x_ref_m=1.0)
    r = col.Qg[:, 0] / col.Qg[0, 0]
    err = np.abs(r - sears_function(k))
    assert err.max() < tol
    assert np.sign(r[1:].imag).tolist() == np.sign(sears_function(k[1:]).imag).tolist()
    steady = col.Qg[0, 0].real / (4 * np.pi * 1.0 * semi_span)
    assert 0.75 < steady < 1.0


def test_piston_theory_rigid_modes():
    """Uniform cylinder: plunge gives only damping -(2/M) pi R L ik / b, pitch about the nose a
    stiffness (2/M) pi R L^2 / 2 ... checked against the closed-form integrals."""
    L, R, M, b = 10.0, 0.5, 2.5, 1.0
    x = np.linspace(0, L, 2001)
    phi = np.vstack([np.ones_like(x), x])
    dphi = np.vstack([np.zeros_like(x), np.ones_like(x)])
    t = piston_body_gaf(x, np.full(x.size, R), phi, dphi, [0.0, 1.0], mach=M, b_ref_m=b)
    f = 2 * np.pi * R / M
    A0 = -f * np.array([[0.0, L], [0.0, L**2 / 2]])
    A1 = -f / b * np.array([[L, L**2 / 2], [L**2 / 2, L**3 / 3]])
    assert np.allclose(t.meta["A0"], A0, rtol=1e-5)
    assert np.allclose(t.meta["A1"], A1, rtol=1e-5)
    g = piston_body_gust(x, np.full(x.size, R), phi, [0.0, 2.0], mach=M, b_ref_m=b, penetration=True)
    assert np.allclose(g.Qg[0], f * np.array([L, L**2 / 2]), rtol=1e-5)
    kk = 2.0
    exact = f * (1 - np.exp(-1j * kk * L)) / (1j * kk)
    assert g.Qg[1, 0] == pytest.approx(exact, rel=1e-4)
    with pytest.raises(ValueError, match="supersonic"):
        piston_body_gaf(x, np.full(x.size, R), phi, dphi, [0.0], mach=0.8, b_ref_m=b)


def test_gust_column_validation():
    with pytest.raises(ValueError, match="n_k"):
        GustColumn([0.0, 1.0], np.zeros((3, 2)), 1.0)
    c = GustColumn([0.0, 1.0], [[1.0], [0.0]], 1.0)
    assert c.interpolate(0.25)[0, 0] == pytest.approx(0.75)
    with pytest.raises(ValueError, match="outside"):
        c.interpolate(2.0)
