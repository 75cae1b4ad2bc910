"""Robust band on the flying wing: time budget, worst case against p-k, robust verdict."""

from lft_builders.aero.rfa import fit_roger
from lft_builders.cases.flying_wing import FlyingWing, flying_wing_gaf
from lft_builders.envelope.clearance import robust_verdict
from lft_builders.envelope.envelope import FlightEnvelope
from lft_builders.envelope.robust import RobustBand, RobustLine, robust_line, structural_parameters


def test_out_of_budget_is_not_certified():
    mm = FlyingWing("M4").modal_model(3)
    tab = flying_wing_gaf(mm)
    rfa = fit_roger(tab, n_lags=2)
    line = robust_line(mm, rfa, 6000.0, mach_range=(0.25, 0.9), certify=True, max_time_s=0.0,
                       structural=structural_parameters(mm, stiffness_percent=5))
    assert not line.certified and line.certified_eas_mps is None and line.mach_lower is None
    assert "time budget" in line.message
    assert line.worst_case == {"stiffness": -5.0}
    # the worst case found against p-k on the GAF table: test_robust_slow.py


def _line(h, worst, cert):
    return RobustLine(h, worst, cert, cert is not None, {}, None, None, "", 0.0)


def test_robust_verdict_pass_fail_not_certified():
    env = FlightEnvelope(vd_eas_mps=127.0, md_mach=0.64, altitude_min_m=0.0, altitude_max_m=12000.0)
    req = env.required_eas_mps(6000.0)
    assert robust_verdict(RobustBand([_line(6000.0, req * 0.98, None)]), env) is False
    assert robust_verdict(RobustBand([_line(6000.0, req * 1.2, req * 1.1)]), env) is True
    assert robust_verdict(RobustBand([_line(6000.0, req * 1.2, req * 0.9)]), env) is None
    assert robust_verdict(RobustBand([_line(6000.0, req * 1.2, None)]), env) is None
