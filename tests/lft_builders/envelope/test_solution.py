"""Matched-line flutter solution, clearance verdict and robust-band plumbing."""

import numpy as np
import pytest

from lft_builders import airspeed
from lft_builders import atmosphere as atm
from lft_builders.envelope.clearance import clear_mass_case
from lft_builders.envelope.envelope import FlightEnvelope
from lft_builders.envelope.robust import deflate_neutral_states
from lft_builders.envelope.solution import altitude_line, mach_line, path_line, triplet_path
from lft_builders.flutter.pk import pk_method
from lft_builders.cases.flying_wing import FlyingWing, flying_wing_gaf
from lft_builders.robust.lfts import mach_lft
from lft_builders.robust.parameters import stiffness_parameter
from lft_builders.cases.registry import load_case
from lft_builders.aero.rfa import fit_roger


@pytest.fixture(scope="module")
def goland():
    return load_case("goland")


def test_clamped_goland_through_envelope_path_equals_cantilever_path(goland):
    """The free-free code path (rigid-mode handling, matched EAS path) on a clamped wing gives the
    cantilever p-k flutter point."""
    c = goland
    ref = pk_method(c.modal, c.table, np.linspace(90.0, 180.0, 31), rho_kgm3=1.225, mach=0.2)
    line = altitude_line(c.modal, c.table, 0.0, np.linspace(90.0, 180.0, 31))
    assert line.first.eas_mps == pytest.approx(ref.flutter.speed_mps, rel=1e-6)
    assert line.first.frequency_hz == pytest.approx(ref.flutter.frequency_hz, rel=1e-6)
    assert line.first.mechanism.startswith("classical") and line.first.rigid_share == 0.0
    assert ref.flutter.speed_mps == pytest.approx(137.0, rel=0.01)  # Goland (1945)


def test_triplets_and_lines_consistent(goland):
    c = goland
    h = 3000.0
    eas = np.linspace(90.0, 180.0, 31)
    a = altitude_line(c.modal, c.table, h, eas)
    tas = airspeed.eas_to_tas(eas, h)
    p = path_line(c.modal, c.table, np.full(eas.size, atm.density_kgm3(h)), tas / atm.speed_of_sound_mps(h), tas)
    assert p.first.eas_mps == pytest.approx(a.first.eas_mps, rel=1e-4)
    assert p.first.altitude_m == pytest.approx(h, abs=1.0)
    m = mach_line(c.modal, c.table, 0.4, np.linspace(90.0, 180.0, 31))
    x = m.first
    assert airspeed.mach_to_eas(0.4, x.altitude_m) == pytest.approx(x.eas_mps, rel=1e-9)  # matched point
    assert x.mach == pytest.approx(0.4, rel=1e-9)
    with pytest.raises(ValueError, match="increase"):
        triplet_path([1.2, 1.0], [0.3, 0.3], [100.0, 100.0])


def test_clearance_verdict_and_hump_reporting():
    fw = FlyingWing("M4")
    mm = fw.modal_model(3)
    tab = flying_wing_gaf(mm, machs=[0.0, 0.4, 0.6, 0.8])
    eas = np.linspace(80.0, 260.0, 37)
    low = FlightEnvelope(vd_eas_mps=120.0, md_mach=0.6, altitude_max_m=6000.0)
    high = FlightEnvelope(vd_eas_mps=170.0, md_mach=0.6, altitude_max_m=6000.0)
    r_ok = clear_mass_case("M4", mm, tab, low, altitudes_m=[0.0, 6000.0], machs=[0.5], eas_mps=eas)
    r_bad = clear_mass_case("M4", mm, tab, high, altitudes_m=[0.0, 6000.0], machs=[0.5], eas_mps=eas)
    assert r_ok.passed and not r_bad.passed and r_bad.bff
    m = r_bad.min_margin
    assert m["margin_mps"] == pytest.approx(m["flutter_eas_mps"] - m["required_eas_mps"])
    assert m["margin_pct"] < 0 < r_ok.min_margin["margin_pct"]
    d = r_bad.to_dict()
    assert d["margins"][0]["n_crossings"] >= 1 and "hump" in d["margins"][0]


def test_deflation_removes_only_the_neutral_heave_state():
    mm = FlyingWing("M1").modal_model(3)
    rfa = fit_roger(flying_wing_gaf(mm, machs=[0.3, 0.6, 0.9]), n_lags=2)
    flt = mach_lft(mm, rfa, mach=0.6, mach_range=(0.3, 0.9), altitude_m=6000.0,
                   structural=[stiffness_parameter(mm, percent=5, modes=[2, 3, 4])])
    red = deflate_neutral_states(flt)
    assert flt.n_states - red.n_states == 1 and 0 not in red.keep
    for vals in ({"mach": 0.4}, {"mach": 0.8, "stiffness": -5.0}):
        full = np.sort_complex(np.linalg.eigvals(flt.state_matrix(vals)))
        ev = np.linalg.eigvals(red.state_matrix(vals))
        # the full spectrum is the reduced one plus the exact zero of the heave displacement
        assert np.min(np.abs(full)) == 0.0
        assert np.allclose(np.sort_complex(np.append(ev, 0.0)), full, atol=1e-8 * np.max(np.abs(full)))
        assert np.allclose(red.direct_state_matrix(vals), red.state_matrix(vals), atol=1e-7)
    # after deflation the model is stable at the start of the line (the flight-path root is damped)
    assert np.max(np.linalg.eigvals(red.state_matrix({"mach": 0.3})).real) < 0
