"""Typical section and beam-wing builders against closed forms and published numbers."""

import numpy as np
import pytest
from scipy.optimize import brentq

from lft_builders.structure import BeamWing, PointMass, TypicalSection, WingPlanform, goland_wing


def _k_method_flutter(M, K, table, rho, k_grid):
    """Small independent V-g (k) method: K (1 + ig) x = omega^2 [M + rho b^2/(2k^2) Q(ik)] x.

    Returns the lowest-speed crossing of g from negative to positive as speed increases:
    (speed_mps, omega_rad), linearly interpolated between grid points; branches sorted by frequency.
    """
    b = table.b_ref
    k_desc = np.sort(k_grid)[::-1]  # speed increases as k decreases
    rows = []
    for k in k_desc:
        A = M + rho * b**2 / (2 * k**2) * table.interpolate(k)
        lam = np.linalg.eigvals(np.linalg.solve(K, A))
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


# ----------------------------------------------------------------------------- typical section
def test_typical_section_matrices():
    ts = TypicalSection(a=-0.2, e=-0.1, mass_ratio=20, r2=6 / 25, sigma=0.4, b_m=2.0,
                        omega_theta_rad=10.0, rho_kgm3=1.225)
    m = 20 * np.pi * 1.225 * 4.0
    assert ts.mass_per_span_kgpm == pytest.approx(m)
    mm = ts.modal_model()
    np.testing.assert_allclose(mm.M, [[m, m * 2 * 0.1], [m * 2 * 0.1, m * 4 * 0.24]])
    # uncoupled frequencies are omega_h and omega_theta
    assert np.sqrt(mm.K[0, 0] / mm.M[0, 0]) == pytest.approx(4.0)
    assert np.sqrt(mm.K[1, 1] / mm.M[1, 1]) == pytest.approx(10.0)
    assert ts.x_theta == pytest.approx(0.1)
    ts2 = TypicalSection(a=-0.2, x_theta=0.1, mass_ratio=20, r2=0.24, sigma=0.4)
    assert ts2.e == pytest.approx(-0.1)
    d = ts.to_dict()
    assert d["mass_ratio"] == 20.0


def test_typical_section_bad_input():
    base = dict(a=-0.2, mass_ratio=20, r2=0.24, sigma=0.4)
    with pytest.raises(ValueError, match="exactly one"):
        TypicalSection(**base)
    with pytest.raises(ValueError, match="exactly one"):
        TypicalSection(**base, e=0.0, x_theta=0.2)
    with pytest.raises(ValueError, match="mass_ratio"):
        TypicalSection(**{**base, "mass_ratio": -1}, e=0.0)
    with pytest.raises(ValueError, match="x_theta"):
        TypicalSection(**{**base, "r2": 0.01}, e=0.0)
    with pytest.raises(ValueError, match=r"\(-1, 1\)"):
        TypicalSection(**{**base, "a": 1.5}, e=0.0)
    with pytest.raises(ValueError, match="rho_kgm3"):
        TypicalSection(**base, e=0.0, rho_kgm3=0.0)


def test_typical_section_divergence_closed_form():
    # det(K - q Q(0)) = 0 at U_D = b w_theta sqrt(mu r2 / (1 + 2a)) (Hodges & Pierce: 2 sqrt 2)
    ts = TypicalSection.hodges_pierce()
    Q0 = ts.gaf_table([0.0]).Q[0, 0]
    K = ts.stiffness_matrix()
    qd = K[1, 1] / Q0[1, 1].real
    ud = np.sqrt(2 * qd / ts.rho_kgm3)
    assert ud == pytest.approx(2 * np.sqrt(2), rel=1e-12)
    assert ts.divergence_speed_mps() == pytest.approx(2 * np.sqrt(2))


@pytest.mark.parametrize("method", ["hp", "jones"])
def test_typical_section_flutter_hodges_pierce(method):
    # Hodges & Pierce's answer: U_F / (b w_theta) = 2.170, w_F / w_theta = 0.644
    ts = TypicalSection.hodges_pierce(b_m=1.5, omega_theta_rad=20.0, rho_kgm3=1.225)
    k = np.linspace(0.2, 1.2, 1001)
    tab = ts.gaf_table(k, theodorsen=method)
    mm = ts.modal_model()
    V, w = _k_method_flutter(mm.M, mm.K, tab, ts.rho_kgm3, k)
    assert ts.nondimensional_speed(V) == pytest.approx(2.170, rel=3e-3)
    assert w / ts.omega_theta_rad == pytest.approx(0.644, rel=3e-3)


def test_typical_section_exact_theodorsen_slightly_higher():
    ts = TypicalSection.hodges_pierce()
    k = np.linspace(0.2, 1.2, 1001)
    mm = ts.modal_model()
    Vj, _ = _k_method_flutter(mm.M, mm.K, ts.gaf_table(k, theodorsen="jones"), 1.0, k)
    Ve, _ = _k_method_flutter(mm.M, mm.K, ts.gaf_table(k, theodorsen="exact"), 1.0, k)
    assert Vj < Ve < 1.02 * Vj


# ----------------------------------------------------------------------------- planform
def test_planform():
    p = WingPlanform(10.0, 3.0, 1.0, sweep_le_deg=30.0, x_le_root_m=1.0)
    assert p.chord(5.0) == pytest.approx(2.0)
    assert p.semi_chord(10.0) == pytest.approx(0.5)
    assert p.x_le(10.0) == pytest.approx(1.0 + 10 * np.tan(np.radians(30)))
    assert p.area_m2() == pytest.approx(20.0)
    with pytest.raises(ValueError, match="outside"):
        p.chord(11.0)
    with pytest.raises(ValueError, match="semi_span_m"):
        WingPlanform(-1.0, 1.0)


# ----------------------------------------------------------------------------- beam wing
L, C = 6.096, 1.8288
M_L, I_EA, EI, GJ = 35.71, 8.64, 9.77e6, 0.987581e6
BETA_L = [1.8751040687, 4.6940911330]  # cantilever bending roots of 1 + cos cosh = 0


def _uniform(**kw):
    p = dict(planform=WingPlanform(L, C), mass_per_length_kgpm=M_L, pitch_inertia_kgm=I_EA, ei_nm2=EI,
             gj_nm2=GJ, elastic_axis_chord_fraction=0.33)
    p.update(kw)
    return BeamWing(**p)


def test_uncoupled_closed_forms():
    w = _uniform(n_elements=30).frequencies_rad(4)
    bend = [bl**2 * np.sqrt(EI / (M_L * L**4)) for bl in BETA_L]
    tors = [(2 * n - 1) * np.pi / 2 * np.sqrt(GJ / (I_EA * L**2)) for n in (1, 2)]
    ref = np.sort(bend + tors)
    np.testing.assert_allclose(w, ref, rtol=2e-3)
    assert bend[0] == pytest.approx(49.5, abs=0.05) and tors[0] == pytest.approx(87.1, abs=0.05)


def test_goland_coupled_frequencies_and_convergence():
    ref = np.array([48.2, 95.7, 243.8, 347.6])  # digest, rad/s
    f = {ne: goland_wing(n_elements=ne).frequencies_rad(4) for ne in (5, 10, 20, 40)}
    np.testing.assert_allclose(f[40], ref, rtol=1.5e-3)
    np.testing.assert_allclose(f[20], ref, rtol=3e-3)
    # consistent FE: monotone convergence from above, errors shrinking at least 3x per halving
    e = [np.abs(f[ne] - f[40]) for ne in (5, 10, 20)]
    assert np.all(f[5] >= f[10] - 1e-9) and np.all(f[10] >= f[20] - 1e-9) and np.all(f[20] >= f[40] - 1e-9)
    assert np.all(e[1][2:] < e[0][2:] / 3) and np.all(e[2][2:] < e[1][2:] / 3)


def test_tip_mass_bending_closed_form():
    # cantilever with tip mass Mt: 1 + cos(bL) cosh(bL) + r bL (cos(bL) sinh(bL) - sin(bL) cosh(bL)) = 0,
    # r = Mt / (m L)
    Mt = 0.5 * M_L * L
    r = Mt / (M_L * L)

    def f(x):
        return 1 + np.cos(x) * np.cosh(x) + r * x * (np.cos(x) * np.sinh(x) - np.sin(x) * np.cosh(x))

    x1 = brentq(f, 0.5, 2.0)
    ref = x1**2 * np.sqrt(EI / (M_L * L**4))
    w = _uniform(n_elements=20, point_masses=[PointMass(y_m=L, mass_kg=Mt)]).frequencies_rad(1)
    assert w[0] == pytest.approx(ref, rel=1e-4)


def test_tip_inertia_torsion_closed_form():
    # shaft with tip pitch inertia Jt: lam tan(lam) = I L / Jt, lam = omega L sqrt(I / GJ)
    Jt = 0.3 * I_EA * L
    lam = brentq(lambda x: x * np.tan(x) - I_EA * L / Jt, 0.1, np.pi / 2 - 1e-9)
    ref = lam / L * np.sqrt(GJ / I_EA)
    wing = _uniform(n_elements=30, point_masses=[PointMass(y_m=L, mass_kg=0.0, inertia_pitch_kgm2=Jt)])
    w = wing.frequencies_rad(3)
    assert np.min(np.abs(w - ref)) / ref < 1e-3


def test_store_offsets_add_rigid_body_kinetic_energy():
    # store at a node: its generalised mass contribution must equal the rigid-body kinetic energy of
    # the store computed directly from the sampled mode shapes at the station
    st = PointMass(y_m=L / 2, mass_kg=50.0, x_offset_m=-0.4, y_offset_m=0.2, z_offset_m=-0.3,
                   inertia_roll_kgm2=2.0, inertia_pitch_kgm2=5.0)
    clean = _uniform(n_elements=10, cg_chord_fraction=0.43)
    wing = _uniform(n_elements=10, cg_chord_fraction=0.43, point_masses=[st])
    mm = clean.modal_model(n_modes=4)
    V = mm.mode_shapes["fe_vectors"]
    dM = V.T @ (wing.fe_matrices()[0] - clean.fe_matrices()[0]) @ V
    ys = mm.mode_shapes["y_m"]
    i = int(np.argmin(np.abs(ys - L / 2)))
    w, s, ph = (mm.mode_shapes[k][:, i] for k in ("plunge_m", "slope_rad", "twist_rad"))
    dz = w + 0.2 * s - (-0.4) * ph  # z = w + y_off * roll - x_off * pitch
    dx = -0.3 * ph  # fore-aft motion from pitch with a vertical offset
    dy = 0.3 * s  # spanwise motion from roll with a vertical offset
    ref = 50.0 * (np.outer(dz, dz) + np.outer(dx, dx) + np.outer(dy, dy)) + 2.0 * np.outer(s, s) \
        + 5.0 * np.outer(ph, ph)
    np.testing.assert_allclose(dM, ref, rtol=1e-10, atol=1e-12)
    # a store forward of the EA on the clean wing lowers the torsion frequency
    assert wing.frequencies_rad(2)[1] < clean.frequencies_rad(2)[1]


def test_mode_shapes_contract_and_mass_normalisation():
    wing = goland_wing(n_elements=20)
    mm = wing.modal_model(n_modes=5)
    sh = mm.mode_shapes
    assert np.allclose(mm.M, np.eye(5))
    np.testing.assert_allclose(np.sqrt(np.diag(mm.K)), wing.frequencies_rad(5))
    y = sh["y_m"]
    assert y[0] == 0 and y[-1] == pytest.approx(L) and np.all(np.diff(y) > 0)
    assert sh["plunge_m"].shape == (5, y.size) == sh["twist_rad"].shape
    np.testing.assert_allclose(sh["x_ea_m"], 0.33 * C)
    assert sh["planform"] is wing.planform
    # root clamped
    assert np.allclose(sh["plunge_m"][:, 0], 0) and np.allclose(sh["twist_rad"][:, 0], 0)
    # independent check of the normalisation: integrate the kinetic-energy density on the samples
    S = M_L * 0.1 * C
    P, T = sh["plunge_m"], sh["twist_rad"]
    Mg = np.trapezoid(M_L * P[:, None] * P[None] - S * (P[:, None] * T[None] + T[:, None] * P[None])
                      + I_EA * T[:, None] * T[None], y, axis=-1)
    np.testing.assert_allclose(Mg, np.eye(5), atol=2e-3)
    # slope is the derivative of the plunge
    dPdy = np.gradient(P[0], y)[1:-1]
    np.testing.assert_allclose(dPdy, sh["slope_rad"][0, 1:-1], atol=2e-3 * np.abs(dPdy).max())
    # "unit" normalisation: same frequencies, max displacement 1 m
    mu = wing.modal_model(n_modes=3, normalisation="unit")
    np.testing.assert_allclose(mu.natural_frequencies_rad(), wing.frequencies_rad(3), rtol=1e-8)
    b = wing.planform.semi_chord(mu.mode_shapes["y_m"])
    disp = np.abs(mu.mode_shapes["plunge_m"]) + b * np.abs(mu.mode_shapes["twist_rad"])
    np.testing.assert_allclose(disp.max(axis=1), 1.0)


def test_plot_modes():
    import matplotlib

    matplotlib.use("Agg")
    ax = goland_wing(n_elements=6).plot_modes(3)
    assert len(ax.lines) == 6


def test_varying_properties():
    # callables that are constant reproduce the float case
    a = _uniform(n_elements=8).frequencies_rad(4)
    b = _uniform(n_elements=8, ei_nm2=lambda y: np.full_like(y, EI),
                 gj_nm2=lambda y: GJ + 0 * y).frequencies_rad(4)
    np.testing.assert_allclose(a, b, rtol=1e-12)
    # stiffer root (linearly tapered EI from 2 EI to EI) raises the bending frequency
    c = _uniform(n_elements=8, ei_nm2=lambda y: EI * (2 - y / L)).frequencies_rad(1)
    assert c[0] > a[0]


def test_beam_bad_input():
    with pytest.raises(ValueError, match="ei_nm2"):
        _uniform(ei_nm2=-1.0)
    with pytest.raises(ValueError, match="NaN"):
        _uniform(gj_nm2=lambda y: np.nan * y)
    with pytest.raises(ValueError, match="beyond the tip"):
        _uniform(point_masses=[PointMass(y_m=2 * L, mass_kg=1.0)])
    with pytest.raises(ValueError, match="mass_kg"):
        PointMass(y_m=1.0, mass_kg=-1.0)
    with pytest.raises(TypeError, match="WingPlanform"):
        _uniform(planform=(6.0, 1.0))
    with pytest.raises(ValueError, match="n_modes"):
        _uniform(n_elements=2).modal_model(n_modes=10)
    with pytest.raises(ValueError, match="S\\^2/m"):
        _uniform(pitch_inertia_kgm=0.1, cg_chord_fraction=0.6)
    with pytest.raises(ValueError, match="normalisation"):
        _uniform(n_elements=2).modal_model(2, normalisation="tip")
    d = goland_wing().to_dict()
    assert d["n_elements"] == 20 and d["planform"]["semi_span_m"] == 6.096
