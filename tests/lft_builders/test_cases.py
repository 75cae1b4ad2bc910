"""The heavy-store wing case (open surrogate of seed 000's F-16A/B heavy-store wing).

Independent references: exact fuel bookkeeping (capacities, drain order, parallel-axis theorem done
here by hand), rigid-body kinetic energy of the tank, the seed's published mode frequencies and
Fig. 9 trend, the k-method against the p-k method, and a direct DLM run on the modes against the
projection of the DOF-basis table.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from lft_builders.cases import heavy_store as hs
from lft_builders.flutter import k_method, pk_method
from lft_builders.cases.heavy_store.fuel import TANK_DRY_MASS_KG


# ------------------------------------------------------------------------------------ fuel state
def test_fuel_mass_conservation_and_drain_order():
    for lb in np.linspace(0.0, 2600.0, 27):
        s = hs.fuel_state(lb)
        assert sum(s.compartments_lb.values()) == pytest.approx(lb, abs=1e-9)
        assert s.mass_kg == pytest.approx(TANK_DRY_MASS_KG + lb * 0.45359237, rel=1e-12)
        assert sum(p.mass_kg for p in s.parts) == pytest.approx(s.mass_kg, rel=1e-12)
    # middle first, then aft, then forward (seed 000)
    assert hs.fuel_state(2000).compartments_lb == {"forward": 650.0, "middle": 700.0, "aft": 650.0}
    assert hs.fuel_state(1000).compartments_lb == {"forward": 650.0, "middle": 0.0, "aft": 350.0}
    assert hs.fuel_state(300).compartments_lb == {"forward": 300.0, "middle": 0.0, "aft": 0.0}
    assert [hs.fuel_state(n).label for n in ("FFF", "FEF", "FEE", "EEE")] == ["FFF", "FEF", "FEE", "EEE"]


def test_cg_sequence_follows_drain_order():
    cg = {lb: hs.fuel_state(lb).cg_x_m for lb in np.linspace(0, 2600, 53)}
    # middle drain: the middle compartment is almost centred, the CG barely moves
    assert abs(cg[2600.0] - cg[1300.0]) < 0.01
    # aft drain: the CG moves forward monotonically
    aft = [cg[lb] for lb in sorted(cg, reverse=True) if 650 <= lb <= 1300]
    assert np.all(np.diff(aft) < 0) and aft[-1] < -0.8
    # forward drain: back aft to the dry CG (tank centre)
    fwd = [cg[lb] for lb in sorted(cg, reverse=True) if lb <= 650]
    assert np.all(np.diff(fwd) > 0) and fwd[-1] == pytest.approx(0.0, abs=1e-12)


def test_inertia_by_parallel_axis():
    s = hs.fuel_state(1000)
    # own sum: each compartment is a solid cylinder of radius r over its length
    r = 0.34
    iyy = TANK_DRY_MASS_KG * (4.6**2 / 12 + r**2 / 2) + TANK_DRY_MASS_KG * s.cg_x_m**2
    for c in hs.COMPARTMENTS:
        m = s.compartments_lb[c.name] * 0.45359237
        iyy += m * (c.length_m**2 / 12 + r**2 / 4) + m * (c.centre_x_m - s.cg_x_m) ** 2
    assert s.inertia_cg_kgm2[1] == pytest.approx(iyy, rel=1e-12)


@pytest.mark.parametrize("bad", [-1.0, 2600.5, float("nan"), float("inf")])
def test_fuel_out_of_range(bad):
    with pytest.raises(ValueError, match="fuel_lb_per_tank"):
        hs.fuel_state(bad)
    with pytest.raises(ValueError, match="fuel_lb_per_tank"):
        hs.heavy_store_wing(bad)


def test_fuel_bad_names_and_types():
    with pytest.raises(KeyError, match="FFF"):
        hs.fuel_state("FFE")
    with pytest.raises(TypeError):
        hs.fuel_state([1000])
    with pytest.raises(TypeError):
        hs.fuel_state(True)


# ------------------------------------------------------------------------------------ structure
def test_store_rigid_body_kinetic_energy():
    p = hs.HeavyStoreParameters()
    s = hs.fuel_state(1000)
    Ms = hs.store_mass_matrix(p, s)  # on [w, w', phi, theta, psi]
    zc = p.tank_axis_z_m
    xc = p.tank_centre_x_m + s.cg_x_m  # CG from the EA
    # unit plunge: 2T = total mass
    assert Ms[0, 0] == pytest.approx(s.mass_kg, rel=1e-12)
    # unit pitch about the elastic axis: I_cg + m (x^2 + z^2)
    assert Ms[2, 2] == pytest.approx(s.inertia_cg_kgm2[1] + s.mass_kg * (xc**2 + zc**2), rel=1e-12)
    # unit yaw about the pivot: I_zz + m dx^2
    assert Ms[4, 4] == pytest.approx(s.inertia_cg_kgm2[2] + s.mass_kg * (xc - p.pivot_x_m) ** 2, rel=1e-12)
    # roll (bending slope) about the EA: I_xx + m z^2
    assert Ms[1, 1] == pytest.approx(s.inertia_cg_kgm2[0] + s.mass_kg * zc**2, rel=1e-12)
    # the FE model carries exactly this store: M_fe(fuel) - M_fe(empty) = fuel part only
    m1, m0 = hs.heavy_store_wing(1000), hs.heavy_store_wing("EEE")
    n = m1.n_beam_dofs
    dM = m1.M_fe - m0.M_fe
    e = np.zeros(n + 2)
    e[n] = 1.0  # relative tank pitch
    empty = hs.store_mass_matrix(p, hs.fuel_state(0))
    assert e @ dM @ e == pytest.approx(Ms[3, 3] - empty[3, 3], rel=1e-10)


def test_nominal_frequencies_and_kinds():
    m = hs.heavy_store_wing()
    assert m.fuel.fuel_lb == hs.NOMINAL_FUEL_LB
    np.testing.assert_allclose(m.frequencies_hz(), [4.93, 5.35, 7.22, 7.52], rtol=0.01)
    assert m.mode_kinds == list(hs.MODE_KINDS)
    # converged in the number of elements
    np.testing.assert_allclose(hs.heavy_store_wing(n_elements=24).frequencies_hz(), m.frequencies_hz(),
                               rtol=1e-2)  # linear torsion elements: 0.5 % at 12 elements


def test_tuner_recovers_constants():
    from dataclasses import replace

    p0 = replace(hs.HeavyStoreParameters(), ei_root_nm2=1.2e7, gj_root_nm2=2.2e6)
    p, f = hs.tune_stiffnesses(p0)
    np.testing.assert_allclose(f, hs.TARGET_FREQUENCIES_HZ, rtol=1e-5)
    assert p.ei_root_nm2 == pytest.approx(hs.EI_ROOT_NM2, rel=2e-3)
    assert p.gj_root_nm2 == pytest.approx(hs.GJ_ROOT_NM2, rel=2e-3)


def test_fixed_basis_mass_is_affine_in_fuel_within_segment():
    m = hs.heavy_store_wing(1000, n_modes=4)
    np.testing.assert_allclose(m.modal_in_basis(1000).M, np.eye(4), atol=1e-10)
    dM = m.fuel_mass_sensitivity()
    for lb in (700.0, 1250.0):  # same (aft) segment
        np.testing.assert_allclose(m.modal_in_basis(lb).M, np.eye(4) + (lb - 1000) * dM, atol=1e-10)
    with pytest.raises(KeyError):
        m.fuel_mass_sensitivity("sideways")


# ------------------------------------------------------------------------------------ aero + flutter
def test_unknown_aero_source():
    with pytest.raises(ValueError, match="aero source"):
        hs.heavy_store_gaf(aero="cfd")
    with pytest.raises(TypeError):
        hs.heavy_store_gaf(model="nominal")


def test_strip_fallback_table():
    t = hs.heavy_store_gaf(aero="strip")
    assert t.Q.shape == (6, len(hs.DEFAULT_K), 4, 4)
    assert t.source.startswith("theodorsen strip")
    np.testing.assert_allclose(t.mach, hs.DEFAULT_MACHS)
    # the tank modes carry (almost) no aerodynamic force compared with the wing modes
    assert np.abs(t.Q[2, 5, 2, 2]) < 0.05 * np.abs(t.Q[2, 5, 1, 1])


@pytest.fixture(scope="module")
def dlm_available():
    pytest.importorskip("panelaero")


def test_dlm_projection_equals_direct_dlm(dlm_available):
    from lft_builders.aero.dlm import dlm_gaf_table

    m = hs.heavy_store_wing(n_modes=4)
    kw = dict(n_chord=3, n_span=6, symmetry="antisymmetric")
    k, mach = [0.0, 0.2], [0.6]
    proj = hs.heavy_store_gaf(m, aero="dlm", k=k, mach=mach, **kw)
    direct = dlm_gaf_table(m.modal, k, mach, b_ref_m=proj.b_ref, **kw)
    np.testing.assert_allclose(proj.Q, direct.Q, rtol=1e-9, atol=1e-9 * np.abs(direct.Q).max())


def test_pk_and_k_method_agree_at_nominal(dlm_available):
    m = hs.heavy_store_wing()
    tab = hs.heavy_store_gaf(m, aero="dlm").at_mach(0.6)
    rho = 1.225
    pk = pk_method(m.modal, tab, np.linspace(100.0, 350.0, 26), rho_kgm3=rho, mach=0.6)
    km = k_method(m.modal, tab, np.linspace(0.08, 0.3, 89), rho_kgm3=rho, mach=0.6)
    assert pk.flutter is not None and km.flutter is not None
    assert m.mode_kinds[pk.flutter.mode] == "wing torsion"
    assert km.flutter.speed_mps == pytest.approx(pk.flutter.speed_mps, rel=0.01)
    assert km.flutter.frequency_hz == pytest.approx(pk.flutter.frequency_hz, rel=0.01)


def test_fig9_trend_dip_then_rise(dlm_available):
    """Seed 000 Fig. 9 and text: FFF 0.70 -> FEF 0.58 (dip), rise again after FEF, nominal ~0.70,
    torsion-mode flutter; EEE stable to Mach 0.9. (FEE: stable here, 'similar to FEF' in the seed.)"""
    r = hs.flutter_mach_vs_fuel(["FFF", 2000, "FEF", hs.NOMINAL_FUEL_LB, "FEE", "EEE"], aero="dlm")
    m_fff, m_2000, m_fef, m_nom, m_fee, m_eee = r.pk_mach
    assert not r.unstable_at_start.any()
    assert m_fff > m_2000 > m_fef  # dip from FFF to FEF
    assert m_fef == pytest.approx(0.58, abs=0.02)  # seed FEF
    assert m_nom > m_fef + 0.05  # rise again after FEF (aft compartment drained: tank CG forward)
    assert m_nom == pytest.approx(0.70, abs=0.03)  # seed nominal (p-k 0.696, Fig. 8 0.70)
    assert all(k == "wing torsion" for k in r.mode_kind[:4])
    assert all(4.8 < f < 5.35 for f in r.frequency_hz[:4])  # near the 5.35 Hz torsion mode (seed LCO)
    assert np.isnan(m_eee) and np.isnan(m_fee)  # documented: stable to Mach 0.9
    d = r.to_dict()
    assert d["labels"] == ["FFF", "FPF", "FEF", "FEP", "FEE", "EEE"] and d["pk_mach"][-1] is None


def test_added_damping_delays_classical_flutter(dlm_available):
    """Seed Table 3: +0.03 structural damping raises the flutter Mach (the 'highest' corner) but the
    wing still flutters below Mach 0.9 at 2000 lb/tank; a steeper rise at FFF than at FEF."""
    g0 = hs.flutter_mach_vs_fuel(["FFF", 2000, "FEF"], aero="dlm").pk_mach
    g3 = hs.flutter_mach_vs_fuel(["FFF", 2000, "FEF"], aero="dlm", damping_g=0.03).pk_mach
    assert np.all(np.isfinite(g3)) and np.all(g3 < 0.9)
    assert np.all(g3 - g0 > 0.04) and np.all(g3 - g0 < 0.2)


def test_washout_kinematics():
    """Aerodynamic incidence = structural twist - tan(L_ea) x bending slope (swept-beam washout)."""
    p = hs.HeavyStoreParameters()
    pf = p.planform()
    x_ea = lambda y: pf.x_le(y) + p.elastic_axis_fraction * pf.chord(y)  # noqa: E731
    assert hs.elastic_axis_sweep_tan(p) == pytest.approx((x_ea(4.0) - x_ea(1.0)) / 3.0, rel=1e-12)
    m = hs.heavy_store_wing(n_modes=2)
    sh = m.modal.mode_shapes
    np.testing.assert_allclose(sh["twist_rad"],
                               sh["structural_twist_rad"] - hs.elastic_axis_sweep_tan(p) * sh["slope_rad"],
                               rtol=1e-12, atol=1e-15)
    m0 = hs.heavy_store_wing(n_modes=2, params=replace(p, washout_factor=0.0))
    sh0 = m0.modal.mode_shapes
    np.testing.assert_allclose(sh0["twist_rad"], sh0["structural_twist_rad"])
    with pytest.raises(ValueError, match="washout_factor"):
        hs.heavy_store_wing(params=replace(p, washout_factor=-1.0))


def test_case_registry():
    from lft_builders.cases.registry import embedded_cases, load_case

    assert "heavy-store" in [c["name"] for c in embedded_cases()]
    assert load_case("heavy-store", aero="strip").options["fuel_lb_per_tank"] == hs.NOMINAL_FUEL_LB
    with pytest.raises(KeyError, match="heavy-store"):
        load_case("f16")
