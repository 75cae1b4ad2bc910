"""Robust band on the flying wing (slow): the worst case found is the p-k flutter point of that
parameter set on the table (an independent route), and a certified bound never exceeds it."""

import numpy as np
import pytest

from lft_builders.envelope.robust import robust_band, structural_parameters
from lft_builders.envelope.solution import altitude_line
from lft_builders.cases.flying_wing import FlyingWing, flying_wing_gaf
from lft_builders.aero.rfa import fit_roger


@pytest.mark.slow
def test_robust_band_worst_case_matches_pk():
    mm = FlyingWing("M4").modal_model(4)
    tab = flying_wing_gaf(mm)
    rfa = fit_roger(tab, n_lags=2)
    band = robust_band(mm, rfa, [6000.0], mach_range=(0.25, 0.9),
                       structural=structural_parameters(mm, stiffness_percent=5), certify=True,
                       max_time_s=120.0)
    line = band.lines[0]
    assert line.worst_case == {"stiffness": -5.0}
    K = mm.K.copy()
    K[2:, 2:] *= 0.95
    soft = mm.with_changes(K=K)
    pk = altitude_line(soft, tab, 6000.0, np.linspace(100.0, 200.0, 41)).first
    nominal = altitude_line(mm, tab, 6000.0, np.linspace(100.0, 200.0, 41)).first
    assert pk.is_bff
    # the LFT carries a Roger fit with coefficients quadratic in Mach (8 % coefficient-fit error over
    # Mach 0 to 0.9): measured 147.04 against 149.17 m/s by p-k on the table (1.4 %)
    assert line.worst_case_eas_mps == pytest.approx(pk.eas_mps, rel=0.02)
    assert line.worst_case_eas_mps <= nominal.eas_mps * 1.001
    if line.certified:
        assert line.certified_eas_mps <= line.worst_case_eas_mps
    else:
        assert line.certified_eas_mps is None
