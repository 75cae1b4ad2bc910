"""Design optimisation: matrix and flutter-speed sensitivities, objectives, optimisers, study file."""

import numpy as np
import pytest

from lft_builders.aero.table import GAFTable
from lft_builders.design.aero import StripAero, theodorsen_c_derivative
from lft_builders.design.flutter import FlutterConstraint
from lft_builders.design.objectives import CruiseModel, design_mass_moment
from lft_builders.design.optimise import mass_drag_front, minimise_power
from lft_builders.design.problem import DesignProblem
from lft_builders.design.spec import parse_optimisation
from lft_builders.design.variables import BeamDesign, DesignVariable, PlyModel
from lft_builders.flutter.pk import pk_method
from lft_builders.structure.beam import BeamWing, goland_wing
from lft_builders.structure.planform import PointMass, WingPlanform
from mulft.pareto import non_dominated


def _goland_design(n_basis=6):
    wing = goland_wing(n_elements=12)
    motors = [PointMass(y_m=4.0, mass_kg=20.0, x_offset_m=0.2, inertia_pitch_kgm2=0.5)]
    vs = [DesignVariable("ei_scale", 0, 1, 3, 1.0), DesignVariable("ei_scale", 1, 1, 3, 1.0),
          DesignVariable("motor_x", 0, -0.5, 0.5, 0.2), DesignVariable("motor_y", 0, 2.0, 5.5, 4.0),
          DesignVariable("motor_mass", 0, 10.0, 30.0, 20.0)]
    return BeamDesign(wing, vs, segments=3, motors=motors, n_basis=n_basis)


X = np.array([1.5, 1.2, 0.1, 3.7, 22.0])  # motor station inside an element (derivatives one-sided at nodes)


def _hale_wing():
    # Patil, Hodges & Cesnik, J. Aircraft 38(1), 2001: the HALE wing
    return BeamWing(planform=WingPlanform(16.0, 1.0), mass_per_length_kgpm=0.75, pitch_inertia_kgm=0.1,
                    ei_nm2=2e4, gj_nm2=1e4, elastic_axis_chord_fraction=0.5, cg_chord_fraction=0.5,
                    n_elements=16)


def test_fe_derivatives_match_central_differences():
    d = _goland_design()
    D = d.fe_derivatives(X)
    for i in range(d.n):
        h = 1e-6 * max(1.0, abs(X[i]))
        xp, xm = X.copy(), X.copy()
        xp[i] += h
        xm[i] -= h
        (Mp, Kp), (Mm, Km) = d.fe_matrices(xp), d.fe_matrices(xm)
        dM, dK = D[i]
        assert np.abs((Mp - Mm) / (2 * h) - dM).max() <= 1e-6 * max(np.abs(dM).max(), 1e-3)
        assert np.abs((Kp - Km) / (2 * h) - dK).max() <= 1e-6 * max(np.abs(dK).max(), 1.0)


def test_design_wing_is_the_same_structure():
    d = _goland_design()
    M1, K1 = d.fe_matrices(X)
    M2, K2 = d.wing_at(X).fe_matrices()
    assert np.allclose(M1, M2, rtol=0, atol=1e-10 * np.abs(M1).max())
    assert np.allclose(K1, K2, rtol=0, atol=1e-10 * np.abs(K1).max())


def test_ply_mass_closed_form():
    ply = PlyModel(1.3e11, 1600.0, 0.1)
    wing = _hale_wing()
    d = BeamDesign(wing, [DesignVariable("ei_scale", 1, 1, 4, 1.0)], segments=4, ply=ply, n_basis=4)
    dm, _ = design_mass_moment(d, np.array([3.0]))
    # two caps at +-h/2: dEI = 2 E A (h/2)^2 -> A = 2 dEI / (E h^2); mass = rho A * 4 m segment
    assert dm == pytest.approx(1600.0 * 2 * (2.0 * 2e4) / (1.3e11 * 0.01) * 4.0, rel=1e-12)
    M = d.fe_matrices(np.array([3.0]))[0] - d.fe_matrices(np.array([1.0]))[0]
    ones = np.zeros(M.shape[0])
    ones[0::3] = 1.0  # rigid plunge of the free DOFs: the added kinetic mass minus the root half-element
    assert ones @ M @ ones == pytest.approx(dm, rel=1e-12)


def test_dq_dk_analytic_and_fast_sum():
    mm = goland_wing(n_elements=8).modal_model(n_modes=3)
    for th in ("exact", "jones"):
        a = StripAero(mm.mode_shapes, n_strips=12, theodorsen=th, mach=0.3)
        for k in (0.05, 0.4, 1.5):
            assert np.allclose(a.Q(k), a.Q_reference(k), rtol=1e-13, atol=0)
            fd = (a.Q(k + 1e-6) - a.Q(k - 1e-6)) / 2e-6
            assert np.abs(fd - a.dQ_dk(k)).max() <= 1e-7 * np.abs(fd).max()
    with pytest.raises(ValueError, match="k > 0"):
        theodorsen_c_derivative(0.0)


def test_flutter_sensitivities_match_central_differences():
    d = _goland_design()
    fc = FlutterConstraint(d, rho_kgm3=1.225, speed_max_mps=300.0)
    s = fc.solve(X)
    assert s.found
    for i in range(d.n):
        h = 1e-5 * max(1.0, abs(X[i]))
        xp, xm = X.copy(), X.copy()
        xp[i] += h
        xm[i] -= h
        fd = (fc.solve(xp, gradient=False).speed_mps - fc.solve(xm, gradient=False).speed_mps) / (2 * h)
        assert abs(fd - s.gradient[i]) <= 1e-4 * max(abs(fd), 1e-3 * np.abs(s.gradient).max()), (i, fd, s.gradient[i])


def test_flutter_speed_agrees_with_pk_on_the_same_model():
    d = _goland_design()
    fc = FlutterConstraint(d, rho_kgm3=1.225, speed_max_mps=300.0)
    s = fc.solve(X, gradient=False)
    mm = d.modal_model(X)
    k = np.concatenate([[0.0], np.geomspace(1e-3, 3.0, 300)])
    res = pk_method(mm, fc.aero.table(k), np.linspace(60.0, 200.0, 29), rho_kgm3=1.225)
    assert isinstance(fc.aero.table(k), GAFTable)
    assert res.flutter_speed_mps == pytest.approx(s.speed_mps, rel=2e-4)


def test_hale_wing_flutter_speed_against_published_value():
    d = BeamDesign(_hale_wing(), [DesignVariable("ei_scale", 0, 1, 2, 1.0)], segments=4, n_basis=8)
    s = FlutterConstraint(d, rho_kgm3=0.0889, speed_max_mps=60.0).solve(d.baseline, gradient=False)
    # Patil, Hodges & Cesnik 2001 (linear, finite-state aerodynamics): 32.21 m/s, 22.61 rad/s
    assert s.speed_mps == pytest.approx(32.21, rel=0.02)
    assert s.frequency_rad == pytest.approx(22.61, rel=0.03)


def test_cruise_and_mass_gradients():
    cm = CruiseModel(70.0, 25.0, 0.0889, 32.0, 32.0, elevon_c1_per_deg=1e-4)
    r = cm.evaluate(1.0, -0.02, gradient=True)
    for j, (a, b) in enumerate(((1e-5, 0), (0, 1e-7))):
        fd = (cm.evaluate(1 + a, -0.02 + b)["power_w"] - cm.evaluate(1 - a, -0.02 - b)["power_w"]) / (2 * (a + b))
        assert r["d_power"][j] == pytest.approx(fd, rel=1e-6)
    # P = V D with V = V0 (m/m0)^1/2 at constant C_L
    assert cm.evaluate(70.0, 0.0)["power_w"] == pytest.approx(2 ** 1.5 * cm.evaluate(0.0, 0.0)["power_w"])
    d = _goland_design()
    _, _, gm, gmom = design_mass_moment(d, X, x_cg0_m=0.3, gradient=True)
    for i in range(d.n):
        h = 1e-6 * max(1.0, abs(X[i]))
        xp, xm = X.copy(), X.copy()
        xp[i] += h
        xm[i] -= h
        a, b = design_mass_moment(d, xp, x_cg0_m=0.3), design_mass_moment(d, xm, x_cg0_m=0.3)
        assert (a[0] - b[0]) / (2 * h) == pytest.approx(gm[i], abs=1e-6)
        assert (a[1] - b[1]) / (2 * h) == pytest.approx(gmom[i], abs=1e-6)


def _small_problem():
    wing = _hale_wing()
    motors = [PointMass(y_m=14.0, mass_kg=2.0, x_offset_m=0.25, inertia_pitch_kgm2=0.05)]
    vs = [DesignVariable("ei_scale", 2, 1, 4, 1.0), DesignVariable("ei_scale", 3, 1, 4, 1.0),
          DesignVariable("motor_x", 0, -0.4, 0.3, 0.25)]
    d = BeamDesign(wing, vs, segments=4, motors=motors, n_basis=6)
    fc = FlutterConstraint(d, rho_kgm3=0.0889, speed_max_mps=60.0, n_k=40, n_strips=20)
    return DesignProblem(d, fc, CruiseModel(70.0, 25.0, 0.0889, 32.0, 32.0), speed_required_mps=34.0,
                         x_cg0_m=0.5)


def test_slsqp_and_ga_front():
    prob = _small_problem()
    grad = minimise_power(prob, n_starts=2)
    assert grad.success and grad.evaluation.flutter_speed_mps >= 34.0 * (1 - 1e-6)
    base = prob.evaluate(prob.design.baseline, keep=False)
    assert not base.feasible and grad.evaluation.power_w > base.power_w
    fr = mass_drag_front(prob, population=12, generations=4, seed=3)
    F = fr.objectives()
    assert len(fr.evaluations) == 48 and fr.front.size >= 1
    front = F[fr.front]
    # brute-force non-dominance among all feasible designs
    ok = fr.feasible()
    for p in front:
        assert not np.any(np.all(F[ok] <= p, axis=1) & np.any(F[ok] < p, axis=1))
    assert np.all(non_dominated(front))
    # the gradient optimum is not beaten in power by any feasible GA design by more than 0.5 %
    assert grad.evaluation.power_w <= 1.005 * min(e.power_w for e in fr.evaluations if e.feasible)


def test_spec_errors_name_the_key():
    good = {"wing": {"semi_span_m": 6.0, "root_chord_m": 1.8, "mass_per_length_kgpm": 35.0,
                     "pitch_inertia_kgm": 8.6, "ei_nm2": 9.8e6, "gj_nm2": 9.9e5, "n_elements": 8},
            "design": {"segments": 2, "variable": [{"kind": "ei_scale", "index": 0, "lower": 1, "upper": 2}]},
            "flutter": {"rho_kgm3": 1.225, "speed_required_mps": 120.0, "speed_max_mps": 250.0},
            "cruise": {"mass0_kg": 2000.0, "speed0_mps": 100.0, "rho_kgm3": 1.225, "area_m2": 20.0,
                       "aspect_ratio": 8.0}}
    assert parse_optimisation(good, "f.toml").design.n == 1
    bad = {**good, "flutter": {**good["flutter"], "speed_rqd": 1.0}}
    with pytest.raises(KeyError, match=r"f.toml.*speed_rqd.*\[flutter\]"):
        parse_optimisation(bad, "f.toml")
    bad = {**good, "design": {"segments": 3, "variable": good["design"]["variable"]}}
    with pytest.raises(ValueError, match=r"f.toml: \[design\].*segments"):
        parse_optimisation(bad, "f.toml")
    bad = {**good, "design": {"segments": 2, "variable": [{"kind": "ei_scale", "index": 0, "lower": 0.5,
                                                            "upper": 2}]}}
    with pytest.raises(ValueError, match="lower bound must be >= 1"):
        parse_optimisation(bad, "f.toml")
    with pytest.raises(ValueError, match="outside the bounds"):
        parse_optimisation(good).design.check([3.0])


@pytest.mark.slow
def test_cli_optimise_example(tmp_path):
    import json
    from pathlib import Path

    from lft_builders.cli import main

    ex = Path(__file__).resolve().parents[2] / "examples" / "hale_flutter.toml"
    rc = main(["optimise", str(ex), "--out", str(tmp_path), "--json", "--quiet"])
    rep = json.loads((tmp_path / "optimisation.json").read_text())
    assert rc == 0 and rep["ok"]
    assert (tmp_path / "power.png").exists() and (tmp_path / "designs.png").exists()
