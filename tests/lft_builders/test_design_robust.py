"""mu-certified flutter speed of a design: certificate vs the independent p-k at the box corners."""

import numpy as np
import pytest

from lft_builders.design.robust import RobustSpeedSettings, certified_flutter_speed
from lft_builders.design.spec import parse_optimisation
from lft_builders.design.variables import BeamDesign, DesignVariable
from lft_builders.structure.beam import goland_wing

_GOOD = {"wing": {"semi_span_m": 6.0, "root_chord_m": 1.8, "mass_per_length_kgpm": 35.0,
                  "pitch_inertia_kgm": 8.6, "ei_nm2": 9.8e6, "gj_nm2": 9.9e5, "n_elements": 8},
         "design": {"segments": 2, "variable": [{"kind": "ei_scale", "index": 0, "lower": 1, "upper": 2}]},
         "flutter": {"rho_kgm3": 1.225, "speed_required_mps": 120.0, "speed_max_mps": 250.0},
         "cruise": {"mass0_kg": 2000.0, "speed0_mps": 100.0, "rho_kgm3": 1.225, "area_m2": 20.0,
                    "aspect_ratio": 8.0}}


def test_robust_table_parsed_and_checked():
    spec = parse_optimisation({**_GOOD, "robust": {"stiffness_percent": 3.0, "max_designs": 2}}, "f.toml")
    assert spec.robust.stiffness_percent == 3.0 and spec.robust_max_designs == 2
    assert parse_optimisation(_GOOD).robust.enabled  # certified by default
    for bad, match in (({"stiffness_percent": 0.0}, "stiffness_percent"), ({"n_modes": 2.5}, "n_modes"),
                       ({"dg_scalings": "block"}, "dg_scalings"), ({"max_designs": 0}, "max_designs"),
                       ({"stiffnes_percent": 5.0}, r"unknown key.*stiffnes_percent.*\[robust\]")):
        with pytest.raises((KeyError, ValueError), match=match):
            parse_optimisation({**_GOOD, "robust": bad}, "f.toml")
    with pytest.raises(ValueError, match="start_fraction"):
        RobustSpeedSettings(start_fraction=float("nan"))


def test_certified_speed_brackets_the_pk_corners():
    # Goland wing (Goland 1945): 2 modes and 1 lag keep the certificate to seconds
    d = BeamDesign(goland_wing(n_elements=8), [DesignVariable("ei_scale", 0, 1.0, 2.0, 1.0)],
                   segments=1, n_basis=4)
    s = RobustSpeedSettings(stiffness_percent=5.0, n_modes=2, n_lags=1, n_strips=20, start_fraction=0.85,
                            top_fraction=1.2)
    r = certified_flutter_speed(d, d.baseline, rho_kgm3=1.225, speed_max_mps=250.0, settings=s)
    assert r.certified, r.message
    assert r.certified_speed_mps <= r.reached_speed_mps <= r.nominal_pk_mps * 1.01
    assert r.worst_case["stiffness"] == pytest.approx(-5.0)
    speeds = [c["speed_mps"] for c in r.pk_corners]
    # the independent p-k on the tabulated aerodynamics: no corner flutters below the certificate
    assert r.pk_check_ok and min(speeds) >= r.certified_speed_mps * (1 - s.pk_rtol)
    # stiffer flutters later (bending-torsion flutter of the Goland wing), the -5 % corner is the worst
    assert speeds[0] < speeds[1] < speeds[2]
    assert r.gap < 0.01 and r.meets(0.95 * r.certified_speed_mps) and not r.meets(1.01 * r.reached_speed_mps)
    assert np.isfinite(r.to_dict()["certified_speed_mps"])


def test_ga_generations_on_a_process_pool_equal_the_serial_run():
    from concurrent.futures import ProcessPoolExecutor

    from lft_builders.design.optimise import mass_drag_front
    from lft_builders.design.tasks import EvaluateDesign
    from mulft.execution import run_tasks

    raw = {**_GOOD, "design": {"segments": 2, "n_basis": 4, "variable": [
        {"kind": "ei_scale", "index": 0, "lower": 1, "upper": 2}, {"kind": "ei_scale", "index": 1, "lower": 1, "upper": 2}]}}
    spec = parse_optimisation(raw, "ga.toml")
    serial = mass_drag_front(spec.problem, population=6, generations=2, seed=4)
    with ProcessPoolExecutor(2) as ex:
        par = mass_drag_front(spec.problem, population=6, generations=2, seed=4,
                              evaluate_batch=lambda xs: run_tasks(EvaluateDesign(raw, "ga.toml"), xs, executor=ex))
    assert len(par.evaluations) == len(serial.evaluations) == 12
    for a, b in zip(serial.evaluations, par.evaluations):
        assert np.array_equal(a.x, b.x) and a.flutter_speed_mps == b.flutter_speed_mps and a.power_w == b.power_w
    assert np.array_equal(serial.front, par.front)
