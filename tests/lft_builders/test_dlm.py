"""Doublet-lattice GAFs (panelaero) against independent references.

References used here (none of them produced by the code under test):
* Theodorsen's 2-D closed form (own implementation below, Hankel functions from scipy);
* Helmbold's lift-curve slope formula and Goethert's compressibility rule;
* exact geometric identities (planform area, mirror image == full-span wing);
* the Goland wing's published strip-theory flutter point (137 m/s, 70.7 rad/s; Goland 1945)
  with an independent k-method written here.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq
from scipy.special import hankel2

pytest.importorskip("panelaero")

from lft_builders.aero.dlm import (  # noqa: E402
    dlm_gaf_table,
    dlm_generalised_forces,
    dlm_pressures,
)
from lft_builders.aero.dlm_grid import beam_mode_fields, wing_aerogrid  # noqa: E402
from lft_builders.modal import ModalModel  # noqa: E402
from lft_builders.structure import WingPlanform  # noqa: E402


# ----------------------------------------------------------------------------- independent refs
def theodorsen_C(k):
    H0, H1 = hankel2(0, k), hankel2(1, k)
    return H1 / (H1 + 1j * H0)


def theodorsen_section(k, a, h_down, alpha):
    """2-D lift (up) / (q b) and moment about the EA (nose up) / (q b^2); h_down in semi-chords."""
    p = 1j * k
    c = theodorsen_C(k)
    circ = h_down * p + alpha + (0.5 - a) * p * alpha
    lift = 2 * np.pi * (h_down * p**2 + p * alpha - a * p**2 * alpha) + 4 * np.pi * c * circ
    mom = (2 * np.pi * (a * h_down * p**2 - (0.5 - a) * p * alpha - (1 / 8 + a * a) * p**2 * alpha)
           + 4 * np.pi * (a + 0.5) * c * circ)
    return lift, mom


def helmbold(aspect_ratio):
    return 2 * np.pi * aspect_ratio / (2 + np.sqrt(aspect_ratio**2 + 4))


def geometric_stations(n, first_fraction):
    """Strip edges 0..1 with widths growing geometrically from `first_fraction` (fine at the root)."""
    r = brentq(lambda r: first_fraction * (r**n - 1) / (r - 1) - 1, 1.000001, 5.0)
    eta = np.concatenate([[0.0], np.cumsum(first_fraction * r ** np.arange(n))])
    eta[-1] = 1.0
    return eta


def rigid_modes(planform, x_ea, n_y=11):
    """Mode 1: plunge 1 m (up); mode 2: pitch 1 rad (nose up) about x_ea."""
    y = np.linspace(0, planform.semi_span_m, n_y)
    return {"y_m": y, "plunge_m": np.vstack([np.ones(n_y), np.zeros(n_y)]),
            "twist_rad": np.vstack([np.zeros(n_y), np.ones(n_y)]), "x_ea_m": np.full(n_y, x_ea),
            "planform": planform}


# ------------------------------------------------------------------------------------- geometry
def test_grid_geometry_swept_tapered():
    pf = WingPlanform(5.0, 2.0, tip_chord_m=1.0, sweep_le_deg=20.0, x_le_root_m=0.3)
    for mirror in (False, True):
        g = wing_aerogrid(pf, 3, 7, mirror=mirror)
        half = ~g["is_image"]
        assert g["n"] == (42 if mirror else 21) and g["n_half"] == 21
        assert np.isclose(g["A"][half].sum(), 0.5 * (2.0 + 1.0) * 5.0)  # trapezoid area
        assert np.all(g["offset_P3"][:, 1] > g["offset_P1"][:, 1])  # left to right
        assert np.all(g["N"][:, 2] == 1.0)
        y = g["offset_j"][:, 1]
        x_le = 0.3 + np.abs(y) * np.tan(np.radians(20.0))
        frac = (g["offset_j"][:, 0] - x_le) / (2.0 - np.abs(y) / 5.0)
        # 3/4 chord of each box at its mid-span: (row + 3/4)/n_chord of the local chord (linear taper)
        assert np.allclose(frac, (g["row"] + 0.75) / 3, atol=1e-12)
        fl = (g["offset_l"][:, 0] - x_le) / (2.0 - np.abs(y) / 5.0)
        assert np.allclose(fl, (g["row"] + 0.25) / 3, atol=1e-12)
    img = g["is_image"]
    assert np.allclose(g["offset_j"][img] * [1, -1, 1], g["offset_j"][~img])


def test_mode_fields_symmetry():
    ms = {"y_m": [0.0, 2.0], "plunge_m": [[0.0, 2.0]], "twist_rad": [[0.0, 0.2]], "x_ea_m": [1.0, 1.0]}
    x, y = np.array([0.0, 0.0, 3.0]), np.array([1.0, -1.0, -2.0])
    z, s = beam_mode_fields(ms, x, y, symmetry="symmetric")
    assert np.allclose(z[0], [1.0 + 0.1, 1.0 + 0.1, 2.0 - 0.4])  # z = h - (x - x_ea) t
    assert np.allclose(s[0], [-0.1, -0.1, -0.2])
    za, sa = beam_mode_fields(ms, x, y, symmetry="antisymmetric")
    assert np.allclose(za[0], [1.1, -1.1, -1.6]) and np.allclose(sa[0], [-0.1, 0.1, 0.2])
    with pytest.raises(ValueError, match="no extrapolation"):
        beam_mode_fields(ms, x, y, symmetry="none")


def test_mirror_equals_full_span_wing():
    """Half wing + symmetric image == a full-span wing (symmetry="none") of twice the span, for
    a uniform (symmetric) and a linear roll-type (antisymmetric) mode; exact identity."""
    c, s, nc, ns = 1.0, 2.0, 2, 4
    half = WingPlanform(s, c)
    full = WingPlanform(2 * s, c)
    yh, yf = np.linspace(0, s, 9), np.linspace(0, 2 * s, 17)
    k = [0.0, 0.4]
    sym = {"y_m": yh, "plunge_m": [np.ones(9)], "twist_rad": [np.full(9, 0.3)], "x_ea_m": np.full(9, 0.4),
           "planform": half}
    sym_f = {"y_m": yf, "plunge_m": [np.ones(17)], "twist_rad": [np.full(17, 0.3)],
             "x_ea_m": np.full(17, 0.4), "planform": full}
    anti = dict(sym, plunge_m=[yh], twist_rad=[np.zeros(9)])
    anti_f = dict(sym_f, plunge_m=[yf - s], twist_rad=[np.zeros(17)])
    for shapes_h, shapes_f, symm in ((sym, sym_f, "symmetric"), (anti, anti_f, "antisymmetric")):
        th = dlm_gaf_table(ModalModel(np.eye(1), np.eye(1), mode_shapes=shapes_h), k, 0.3, n_chord=nc,
                           n_span=ns, symmetry=symm, spacing="uniform")
        tf = dlm_gaf_table(ModalModel(np.eye(1), np.eye(1), mode_shapes=shapes_f), k, 0.3, n_chord=nc,
                           n_span=2 * ns, symmetry="none", spacing="uniform", b_ref_m=th.b_ref)
        assert np.allclose(tf.Q, 2 * th.Q, rtol=1e-9, atol=1e-12), symm


@pytest.mark.parametrize("image", ["symmetric", "antisymmetric"])
def test_image_solve_equals_full_mirrored_solve(image):
    """The half-size image solve equals the full mirrored-grid solve with mirrored normalwash."""
    pf = WingPlanform(3.0, 1.5, tip_chord_m=0.8, sweep_le_deg=25.0)
    g = wing_aerogrid(pf, 3, 6, mirror=True)
    rng = np.random.default_rng(0)
    z, s = rng.standard_normal((18, 2)), rng.standard_normal((18, 2))
    sign = 1.0 if image == "symmetric" else -1.0
    full = dlm_pressures(g, np.vstack([z, sign * z]), np.vstack([s, sign * s]), [0.0, 0.7], [0.0, 0.8],
                         b_ref_m=0.6)
    half = dlm_pressures(g, z, s, [0.0, 0.7], [0.0, 0.8], b_ref_m=0.6, image=image)
    assert np.allclose(half, full[:, :, :18], rtol=1e-9, atol=1e-12)
    assert np.allclose(sign * half, full[:, :, 18:], rtol=1e-9, atol=1e-12)


# ------------------------------------------------------------------------------ vs Theodorsen
def _midspan_section(n_chord, n_span, ks, semi_span_chords=30.0):
    """Lift/(q b) and moment/(q b^2) on the root strip of a mirrored (symmetric) long wing =
    mid-span of a wing of span 2 * semi_span."""
    b = 0.5
    a = -0.2  # EA at 40 % chord
    x_ea = b * (1 + a)
    pf = WingPlanform(semi_span_chords * 2 * b, 2 * b)
    g = wing_aerogrid(pf, n_chord, n_span, mirror=True,
                      spacing=geometric_stations(n_span, 0.25 / semi_span_chords))
    nh = g["n_half"]
    xj, xl, chord = g["offset_j"][:nh, 0], g["offset_l"][:nh, 0], g["l"][:nh]
    z = np.column_stack([np.full(nh, b), -(xj - x_ea)])  # plunge of one semi-chord; unit pitch
    dz = np.column_stack([np.zeros(nh), -np.ones(nh)])
    dcp = dlm_pressures(g, z, dz, ks, 0.0, b_ref_m=b, image="symmetric")[0]
    sel = g["strip"][:nh] == 0
    lift = np.einsum("l,klj->kj", chord[sel], dcp[:, sel]) / b
    mom = np.einsum("l,klj->kj", -(xl[sel] - x_ea) * chord[sel], dcp[:, sel]) / b**2
    return a, lift, mom


def test_midspan_lift_approaches_theodorsen():
    ks = [0.1, 0.5]
    a, lift, mom = _midspan_section(4, 24, ks)  # 192 panels
    for i, k in enumerate(ks):
        Lp, Mp = theodorsen_section(k, a, -1.0, 0.0)  # plunge up by one semi-chord
        La, Ma = theodorsen_section(k, a, 0.0, 1.0)
        assert abs(lift[i, 0] / Lp - 1) < 0.03, (k, lift[i, 0], Lp)
        assert abs(lift[i, 1] / La - 1) < 0.03, (k, lift[i, 1], La)
        # moments converge slowly with chordwise boxes (4 here): sign and magnitude only
        tol = 0.06 if k < 0.2 else 0.15
        assert abs(mom[i, 0] - Mp) < tol * abs(Mp), (k, mom[i, 0], Mp)
        assert abs(mom[i, 1] - Ma) < tol * abs(Ma), (k, mom[i, 1], Ma)
    # the research-digest numbers (plunge, k_b = 0.1): DLM -0.154 - 1.066i vs Theodorsen -0.154 - 1.045i
    assert np.isclose(theodorsen_section(0.1, a, -1.0, 0.0)[0], -0.1537 - 1.0454j, atol=2e-4)


@pytest.mark.slow
def test_midspan_moment_converges_with_chordwise_boxes():
    ks = [0.1, 0.5, 1.0]
    a, lift, mom = _midspan_section(12, 30, ks)
    for i, k in enumerate(ks):
        for j, (h, al) in enumerate(((-1.0, 0.0), (0.0, 1.0))):
            L, M = theodorsen_section(k, a, h, al)
            assert abs(lift[i, j] / L - 1) < 0.03, (k, j, lift[i, j], L)
            # measured (12 x 30): 1.7 % at k = 0.1, 4.4 % at 0.5, 7-8 % at 1.0 (20 boxes: 1.6, 4.1, 7.1 %)
            assert abs(mom[i, j] - M) < (0.05 if k <= 0.5 else 0.10) * abs(M), (k, j, mom[i, j], M)


# ------------------------------------------------------------------------- steady lift slope
@pytest.mark.parametrize("aspect_ratio, n_span", [(2.0, 8), (4.0, 10), (8.0, 14)])
def test_steady_lift_slope_vs_helmbold(aspect_ratio, n_span):
    c = 1.0
    pf = WingPlanform(aspect_ratio * c / 2, c)
    mm = ModalModel(np.eye(2), np.eye(2), mode_shapes=rigid_modes(pf, 0.0))
    t = dlm_gaf_table(mm, [0.0, 1e-3], [0.0, 0.6], n_chord=4, n_span=n_span)
    # Q[pitch-column] plunge-row: generalised force of a unit nose-up pitch on the unit plunge mode
    # = lift / q (half wing); CL_alpha = lift / (q S_half)
    cla = t.Q[:, :, 0, 1].real / pf.area_m2()
    assert abs(cla[0, 0] / helmbold(aspect_ratio) - 1) < 0.07  # Helmbold is itself ~3-6 % high
    # k -> 0 is continuous (the DLM increment vanishes; only O(k) damping terms remain)
    assert np.allclose(t.Q[:, 1].real, t.Q[:, 0].real, rtol=1e-3, atol=1e-3 * np.abs(t.Q).max())
    # quasi-steady plunge damping: a plunge rate hdot acts as an incidence -hdot/V, so for k -> 0
    # Im Q_hh = -(k / b_ref) * Q_h,pitch(k=0)
    assert np.allclose(t.Q[:, 1, 0, 0].imag, -(1e-3 / t.b_ref) * t.Q[:, 0, 0, 1].real, rtol=0.03)
    # Goethert's rule (exact in linear subsonic theory): CL_alpha(M) of the wing = CL_alpha(M = 0)
    # of the affine wing with chords stretched by 1/beta, divided by beta
    beta = np.sqrt(1 - 0.6**2)
    pf_aff = WingPlanform(aspect_ratio * c / 2, c / beta)
    t_aff = dlm_gaf_table(ModalModel(np.eye(2), np.eye(2), mode_shapes=rigid_modes(pf_aff, 0.0)), [0.0], 0.0,
                          n_chord=4, n_span=n_span)
    cla_aff = t_aff.Q[0, 0, 0, 1].real / pf_aff.area_m2()
    assert np.isclose(cla[1, 0], cla_aff / beta, rtol=1e-8)
    # and the Helmbold formula's own Mach trend (Helmbold-Diederich) to a few %
    ratio = cla[1, 0] / cla[0, 0]
    assert abs(ratio / (helmbold(beta * aspect_ratio) / beta / helmbold(aspect_ratio)) - 1) < 0.03
    assert np.allclose(t.Q[:, 0].imag, 0.0)


# ----------------------------------------------------------------------------- Goland flutter
def _k_method_flutter(mm, table, rho=1.225, omega_max=200.0):
    """Own V-g k-method: (1 + i g) K eta = omega^2 [M + rho/2 (b/k)^2 Q(k)] eta.  Lowest speed at
    which g of a mode crosses from < 0 to > 0 with rising speed (falling k)."""
    b = table.b_ref
    rows = []
    for i, k in enumerate(table.k):
        if k <= 0:
            continue
        lam = sla.eigvals(mm.M + 0.5 * rho * (b / k) ** 2 * table.Q[0, i], mm.K)
        lam = np.sort_complex(lam[lam.real > 0])[::-1]  # ascending omega
        om = 1 / np.sqrt(lam.real)
        rows.append((k, om * b / k, om, lam.imag / lam.real))
    best = None
    for (_, V1, w1, g1), (_, V0, w0, g0) in zip(rows[1:], rows[:-1]):  # k1 > k0: V1 < V0
        n = min(len(g1), len(g0))
        for j in range(n):
            if g1[j] <= 0 < g0[j] and w1[j] < omega_max:
                s = g1[j] / (g1[j] - g0[j])
                Vf, wf = V1[j] + s * (V0[j] - V1[j]), w1[j] + s * (w0[j] - w1[j])
                if best is None or Vf < best[0]:
                    best = (Vf, wf)
    return best


def test_goland_dlm_flutters_above_strip_theory():
    from lft_builders.aero.theodorsen import strip_theory_gaf
    from lft_builders.structure import goland_wing

    mm = goland_wing(n_elements=12).modal_model(n_modes=3)
    k = np.concatenate([[0.0], np.linspace(0.25, 0.8, 23)])
    strip = strip_theory_gaf(mm, k, n_strips=40)
    dlm = dlm_gaf_table(mm, k, 0.0, n_chord=4, n_span=12, symmetry="symmetric")  # 96 panels
    assert np.isclose(dlm.b_ref, strip.b_ref)
    Vs, ws = _k_method_flutter(mm, strip)
    assert abs(Vs / 137.0 - 1) < 0.02 and abs(ws / 70.7 - 1) < 0.03, (Vs, ws)  # published strip point
    Vd, wd = _k_method_flutter(mm, dlm)
    assert 1.05 * Vs < Vd < 1.4 * Vs, (Vs, Vd)  # 3-D relief
    assert abs(wd / ws - 1) < 0.1, (ws, wd)


def test_goland_dlm_pk_method_cross_check():
    """The same comparison through the package's p-k solver (NASTRAN PK formulation)."""
    flutter = pytest.importorskip("lft_builders.flutter")
    if not hasattr(flutter, "pk_method"):
        pytest.skip("lft_builders.flutter.pk_method not available")
    from lft_builders.aero.theodorsen import strip_theory_gaf
    from lft_builders.structure import goland_wing

    mm = goland_wing(n_elements=12).modal_model(n_modes=3)
    k = np.concatenate([[0.0], np.linspace(0.2, 0.9, 15)])
    speeds = np.linspace(110.0, 200.0, 31)
    rs = flutter.pk_method(mm, strip_theory_gaf(mm, k, n_strips=40), speeds, rho_kgm3=1.225)
    rd = flutter.pk_method(mm, dlm_gaf_table(mm, k, 0.0, n_chord=4, n_span=12), speeds, rho_kgm3=1.225)
    Vs, Vd = rs.flutter.speed_mps, rd.flutter.speed_mps
    assert abs(Vs / 137.0 - 1) < 0.02 and 1.05 * Vs < Vd < 1.4 * Vs, (Vs, Vd)
    assert abs(rd.flutter.frequency_hz / rs.flutter.frequency_hz - 1) < 0.1


# -------------------------------------------------------------------------------- table, input
def test_table_layout_and_mach_trend():
    pf = WingPlanform(3.0, 1.0)
    mm = ModalModel(np.eye(2), np.eye(2), names=["plunge", "pitch"], mode_shapes=rigid_modes(pf, 0.25))
    t = dlm_gaf_table(mm, [0.0, 0.3], [0.0, 0.5], n_chord=2, n_span=5)
    assert t.Q.shape == (2, 2, 2, 2) and t.names == ["plunge", "pitch"]
    assert t.source == "panelaero DLM" and np.isclose(t.b_ref, 0.5)
    assert t.meta["n_panels"] == 20 and t.meta["panelaero_k_per_m"] == [0.0, 0.6]
    assert abs(t.Q[1, 0, 0, 1]) > abs(t.Q[0, 0, 0, 1])  # compressibility raises the lift slope
    # plunge damping: an upward plunge velocity gives a downward lift (Im Q_hh < 0 for k > 0)
    assert t.Q[0, 1, 0, 0].imag < 0


def test_numpy_error_state_untouched():
    before = np.geterr()
    pf = WingPlanform(2.0, 1.0)
    g = wing_aerogrid(pf, 1, 2)
    dcp = dlm_pressures(g, np.ones(g["n"]), np.zeros(g["n"]), 0.2, 0.0, b_ref_m=0.5)
    assert np.geterr() == before
    Q = dlm_generalised_forces(g, np.ones((1, g["n"])), dcp)
    assert Q.shape == (1, 1, 1, 1)


def test_bad_input():
    pf = WingPlanform(3.0, 1.0)
    mm = ModalModel(np.eye(2), np.eye(2), mode_shapes=rigid_modes(pf, 0.25))
    with pytest.raises(ValueError, match="n_chord"):
        dlm_gaf_table(mm, [0.1], 0.0, n_chord=0)
    with pytest.raises(TypeError, match="n_span"):
        dlm_gaf_table(mm, [0.1], 0.0, n_span=2.5)
    with pytest.raises(ValueError, match=">= 0"):
        dlm_gaf_table(mm, [-0.1, 0.2], 0.0)
    with pytest.raises(ValueError, match="strictly increasing"):
        dlm_gaf_table(mm, [0.2, 0.1], 0.0)
    with pytest.raises(ValueError, match="subsonic"):
        dlm_gaf_table(mm, [0.1], 1.0)
    with pytest.raises(ValueError, match="finite"):
        dlm_gaf_table(mm, [np.nan], 0.5)
    with pytest.raises(ValueError, match="symmetry"):
        dlm_gaf_table(mm, [0.1], 0.5, symmetry="mirror")
    with pytest.raises(ValueError, match="spacing"):
        dlm_gaf_table(mm, [0.1], 0.5, n_span=3, spacing=[0.0, 0.5, 1.0])
    with pytest.raises(ValueError, match="mode shapes"):
        dlm_gaf_table(ModalModel(np.eye(1), np.eye(1)), [0.1], 0.5)
    short = dict(rigid_modes(pf, 0.25), y_m=np.linspace(0, 2.0, 11))  # does not reach the tip
    with pytest.raises(ValueError, match="no extrapolation"):
        dlm_gaf_table(ModalModel(np.eye(2), np.eye(2), mode_shapes=short), [0.1], 0.5)
    with pytest.raises(KeyError, match="twist_rad"):
        shapes = rigid_modes(pf, 0.25)
        del shapes["twist_rad"]
        dlm_gaf_table(ModalModel(np.eye(2), np.eye(2), mode_shapes=shapes), [0.1], 0.5)
    with pytest.raises(TypeError, match="planform"):
        wing_aerogrid(object(), 2, 2)
    with pytest.raises(ValueError, match="b_ref_m"):
        dlm_pressures(wing_aerogrid(pf, 1, 1), [1.0], [0.0], 0.1, 0.0, b_ref_m=-1.0)
