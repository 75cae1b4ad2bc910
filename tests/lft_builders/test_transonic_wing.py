"""Eastep & Olsen rectangular wing: structure, Table 1 data, k-method, mu-k."""

import numpy as np
import pytest

from lft_builders.aero.table import GAFTable
from lft_builders.flutter import k_method
from lft_builders.transonic.brute_force import edge_points, perturbed_table, unstable_speed_at, zero_damping_points
from lft_builders.transonic.mu_k import interval_lft, mu_k_flutter
from lft_builders.transonic.study import kmethod_flutter_point
from lft_builders.cases.transonic_wing import (LIFT_FACTORS, RectangularWing, linear_gaf, mode_integrals, read_table1,
                                         table1_gaf)


def test_wing_properties_and_integrals():
    w = RectangularWing.eastep_olsen()
    assert w.mass_kgpm == pytest.approx(534.7, rel=3e-3)  # paper's SI values (Fig. 2)
    assert w.inertia_kgm == pytest.approx(129.5, rel=2e-3)
    assert w.ei_nm2 == pytest.approx(9.786e6, rel=2e-3)
    assert w.mass_ratio(w.rho_kgm3()) == pytest.approx(166.28)
    y = np.linspace(0, 1, 20001)
    fw, ft = y**2, np.sin(np.pi * y / 2)
    I = mode_integrals()
    for key, f in (("ww", fw * fw), ("tt", ft * ft), ("wt", fw * ft), ("w", fw), ("t", ft)):
        assert np.trapezoid(f, y) == pytest.approx(I[key], abs=1e-7)
    g, e = w.galerkin_frequencies_rad(), w.exact_frequencies_rad()
    assert g[0] == pytest.approx(16.25, abs=0.01) and e[0] == pytest.approx(12.78, abs=0.01)


def test_table1_file_and_interpretation():
    t = read_table1()
    assert t["C_Ltheta"][0, 0] == 19.088 and t["C_MW"][1, 4] == 0.224 + 0.098j
    w = RectangularWing.eastep_olsen()
    p, u, a = table1_gaf(w, "pinned"), table1_gaf(w, "moments-unscaled"), table1_gaf(w, "as-printed")
    assert np.allclose(u.Q[..., 1, :], -a.Q[..., 1, :])  # moment row reversed
    f_t, f_w = LIFT_FACTORS["C_Ltheta"], LIFT_FACTORS["C_LW"]
    assert np.allclose(p.Q[..., 0, 1], f_t * a.Q[..., 0, 1]) and np.allclose(p.Q[..., 1, 1], -f_t * a.Q[..., 1, 1])
    assert np.allclose(p.Q[..., 0, 0], f_w * a.Q[..., 0, 0]) and np.allclose(p.Q[..., 1, 0], -f_w * a.Q[..., 1, 0])
    # aerodynamic centre (k = 0) moves aft 0.35 c -> 0.55 c under the pinned reading
    t = read_table1()
    xac = 1 / 3 + t["C_Mtheta"][:, 0].real / t["C_Ltheta"][:, 0].real
    assert np.allclose(xac, [0.346, 0.546], atol=2e-3)
    with pytest.raises(ValueError, match="interpretation"):
        table1_gaf(w, "guess")


def test_printed_moment_nose_down_im_matches_dlm_at_085():
    """Im C_Mtheta (nose-down reading) = DLM total pitching moment at Mach 0.85, k = 0.05 / 0.10."""
    pytest.importorskip("panelaero")
    from lft_builders.aero.dlm import dlm_gaf_table
    from lft_builders.modal import ModalModel

    w = RectangularWing.eastep_olsen()
    mm = w.modal_model()
    sh = dict(mm.mode_shapes)
    one = np.ones_like(sh["y_m"])
    sh["plunge_m"] = np.vstack([sh["plunge_m"][1], 0 * one])
    sh["twist_rad"] = np.vstack([sh["twist_rad"][1], one])  # torsion mode, unit uniform pitch test function
    t = dlm_gaf_table(ModalModel(np.eye(2), np.eye(2), mode_shapes=sh), [0.05, 0.10], 0.85, n_chord=8,
                      n_span=16, b_ref_m=w.semi_chord_m)
    cm_dlm = t.Q[0, :, 1, 0] / (w.chord_m**2 * w.semi_span_m)
    cm_tab = -read_table1()["C_Mtheta"][0, 1:3]
    assert np.allclose(cm_dlm.imag, cm_tab.imag, rtol=0.06)


def _has_panelaero():
    try:
        import panelaero  # noqa: F401
    except ImportError:
        return False
    return True


def test_goland_same_code_path():
    g = RectangularWing.goland("exact")
    tab = linear_gaf(g, [0.0], np.linspace(0, 1.5, 61), "strip")
    r = kmethod_flutter_point(g.modal_model(), tab, 1.225, 0.0)
    assert r["speed_mps"] == pytest.approx(137.0, rel=0.03) and r["omega_rad_s"] == pytest.approx(70.7, rel=0.03)


def test_kmethod_table_and_range_flag():
    w = RectangularWing.eastep_olsen()
    tab, rho = table1_gaf(w), w.rho_kgm3()
    r85 = kmethod_flutter_point(w.modal_model(), tab, rho, 0.85)
    assert r85["in_table_range"] and 0.05 < r85["k"] < 0.2
    dlm = linear_gaf(w, [0.85], np.linspace(0, 0.4, 21), "dlm") if _has_panelaero() else None
    if dlm is not None:  # the tabulated route flutters below the linear theory at Mach 0.85
        assert r85["speed_mps"] < kmethod_flutter_point(w.modal_model(), dlm, rho, 0.85)["speed_mps"]
    with pytest.warns(UserWarning, match="above the table"):
        r875 = kmethod_flutter_point(w.modal_model(), tab, rho, 0.875)
    assert not r875["in_table_range"] and np.isnan(r875["speed_mps"])


def test_interval_lft_reproduces_determinant():
    w = RectangularWing.eastep_olsen()
    mm, tab, rho = w.modal_model(), table1_gaf(w), w.rho_kgm3()
    ref = GAFTable(tab.k, 0.7 * tab.Q[::-1], tab.b_ref, tab.mach)  # any reference on the same grid
    N, st = interval_lft(mm, tab, 0.85, 0.05, 0.1, rho_kgm3=rho, speed_max_mps=200.0, cm_percent=20, disc=0.2,
                         reference=ref)
    kap, dm, dc, V = 0.3, -0.6, 0.5 - 0.4j, 150.0
    vals = {"kappa": kap, "dM": dm, "dc": dc, "v": (V / 200.0) ** 2}
    D = st.delta(vals)
    k = 0.075 + 0.025 * kap
    Q = perturbed_table(tab, 0.85, d_m=dm, d_c=dc, cm_percent=20, disc=0.2, reference=ref).interpolate(k)
    F = mm.K - V**2 * ((k / tab.b_ref) ** 2 * mm.M + 0.5 * rho * Q)
    lhs = np.linalg.det(np.eye(N.shape[0]) - N @ D)
    rhs = np.linalg.det(np.linalg.inv(mm.K) @ F)
    assert abs(lhs - rhs) < 1e-9 * max(1, abs(rhs))


def test_zero_damping_points_match_k_method():
    """The batched zero-damping points are the k-method's crossings (onset ones), to 1e-6."""
    w = RectangularWing.eastep_olsen()
    mm, tab, rho = w.modal_model(), table1_gaf(w), w.rho_kgm3()
    ref = GAFTable(tab.k, 0.7 * tab.Q, tab.b_ref, tab.mach)
    for dm, dc in ((0.0, 0.0), (1.0, 0.4 - 0.9j)):
        t = perturbed_table(tab, 0.85, d_m=dm, d_c=dc, cm_percent=20, disc=0.2, reference=ref)
        ours = sorted(p["speed_mps"] for p in zero_damping_points(mm, t, 0.85, rho_kgm3=rho) if p["onset"])
        kr = k_method(mm, t, np.geomspace(2e-3, 0.2, 150), rho_kgm3=rho, mach=0.85)
        theirs = sorted(p.speed_mps for p in kr.flutter_points)
        assert len(ours) == len(theirs) >= 1 and np.allclose(ours, theirs, rtol=1e-6)
    # Mach 0.875: the torsion branch is unstable at the table's last k (no crossing inside)
    t = tab.at_mach(0.875)
    kr = k_method(mm, t, np.geomspace(2e-3, 0.2, 50), rho_kgm3=rho, mach=0.875)
    assert kr.unstable_at_start and unstable_speed_at(mm, t, 0.875, rho_kgm3=rho, k=0.2) == pytest.approx(
        kr.speed_mps[kr.unstable_at_start[0], 0], rel=1e-9)


def test_edge_points_are_singular_and_admissible():
    """Edge points at Mach 0.875: det F(V, k = 0.2) = 0 in plain numpy for an admissible set."""
    w = RectangularWing.eastep_olsen()
    mm, tab, rho = w.modal_model(), table1_gaf(w), w.rho_kgm3()
    ref = GAFTable(tab.k, tab.Q[[0, 0]], tab.b_ref, tab.mach)  # dc = -1 gives the Mach 0.85 table
    opts = dict(cm_percent=20, disc=1.0, reference=ref)
    sets = [(0.0, 0.0), (1.0, 0.0), (0.0, -1.0), (-1.0, -0.6 + 0.8j)]
    pts = edge_points(mm, tab, 0.875, rho_kgm3=rho, k=0.2, sets=sets, opts=opts)
    assert pts
    for p in pts:
        assert abs(p["dM"]) <= 1 and abs(p["dc"]) <= 1 + 1e-12
        Q = perturbed_table(tab, 0.875, d_m=p["dM"], d_c=p["dc"], **opts).interpolate(0.2)
        F = mm.K - p["speed_mps"] ** 2 * ((0.2 / tab.b_ref) ** 2 * mm.M + 0.5 * rho * Q)
        sv = np.linalg.svd(F, compute_uv=False)
        assert sv[-1] <= 1e-9 * sv[0]


@pytest.mark.slow
def test_mu_k_bound_below_brute_force_at_085():
    w = RectangularWing.eastep_olsen()
    mm, tab, rho = w.modal_model(), table1_gaf(w), w.rho_kgm3()
    ref = linear_gaf(w, tab.mach, tab.k, "dlm")
    r = mu_k_flutter(mm, tab, 0.85, rho_kgm3=rho, speed_max_mps=300, reference=ref, n_dm=3, n_phase=8)
    assert r.certified and r.speed_mps <= min(r.samples_mps) and r.gap <= 0.0101
    kr = k_method(mm, perturbed_table(tab, 0.85, d_m=r.worst["dM"], d_c=complex(r.worst["dc"]["real"],
                  r.worst["dc"]["imag"]), cm_percent=20, disc=0.2, reference=ref),
                  np.geomspace(0.01, 0.2, 200), rho_kgm3=rho, mach=0.85)
    assert kr.flutter.speed_mps == pytest.approx(r.reached_speed_mps, rel=1e-6)
    assert r.flutter_speed_mps == r.speed_mps and r.n_mu <= 12


@pytest.mark.slow
def test_mu_k_at_0875_is_k_limited():
    """Mach 0.875: a branch unstable at k = 0.2 -> no robust flutter speed, only the k <= 0.2 statement."""
    w = RectangularWing.eastep_olsen()
    mm, tab, rho = w.modal_model(), table1_gaf(w), w.rho_kgm3()
    ref = linear_gaf(w, tab.mach, tab.k, "dlm")
    r = mu_k_flutter(mm, tab, 0.875, rho_kgm3=rho, speed_max_mps=300, reference=ref, n_dm=3, n_phase=8)
    assert r.flutter_speed_mps is None and r.to_dict()["flutter_speed_mps"] is None
    assert np.isfinite(r.edge_unstable_mps) and r.certified
    assert r.speed_mps <= r.reached_speed_mps <= 1.101 * r.speed_mps and r.speed_mps <= min(r.samples_mps)
    assert r.worst["k"] <= 0.2 and r.n_mu <= 8


@pytest.mark.slow
def test_mu_k_against_mu_p_on_goland_mach_05():
    """Tabulated route (mu-k on the strip table) vs the RFA route (exact crossing on the speed LFT)."""
    from lft_builders.robust.lfts import speed_lft
    from lft_builders.robust.nominal import nominal_margin
    from lft_builders.cases.registry import load_case

    c = load_case("goland")
    flt = speed_lft(c.modal, c.rfa(), density_kgm3=1.225, speed_mps=100.0, speed_range_mps=(60.0, 200.0), mach=0.5)
    vp = nominal_margin(flt, start=60.0).point.value
    r = mu_k_flutter(c.modal, c.table, 0.5, rho_kgm3=1.225, speed_max_mps=200.0, cm_percent=0, disc=0,
                     k_range=(0.32, 0.6))
    assert r.certified and r.speed_mps <= r.reached_speed_mps <= 1.0051 * r.speed_mps
    assert r.reached_speed_mps == pytest.approx(vp, rel=2e-3) and r.reached_speed_mps == pytest.approx(137.0, rel=0.01)


def test_strip_finite_span_lift_slope():
    """Helmbold's ratio tends to Prandtl-Glauert's 1/beta for a long wing; strip-ar then equals strip."""
    from lft_builders.cases.transonic_wing import lift_slope_ratio

    w = RectangularWing.eastep_olsen()
    assert lift_slope_ratio(w, 0.0) == pytest.approx(6.6667 / (2 + np.sqrt(6.6667**2 + 4)), rel=1e-4)
    long = RectangularWing(2000.0, w.chord_m, w.x_ea_m, w.mass_kgpm, w.inertia_kgm, w.static_moment_kg,
                           w.ei_nm2, w.gj_nm2)
    assert lift_slope_ratio(long, 0.6) == pytest.approx(1 / 0.8, rel=2e-3)
    k = np.linspace(0, 0.4, 5)
    a, s = linear_gaf(long, [0.6], k, "strip-ar", n_strips=8), linear_gaf(long, [0.6], k, "strip", n_strips=8)
    assert np.allclose(a.Q, s.Q, rtol=3e-3, atol=1e-9 * np.abs(s.Q).max())
    with pytest.raises(ValueError, match="Mach"):
        lift_slope_ratio(w, 1.0)
