"""Shared fixtures of the lft_builders tests."""

import numpy as np
import pytest

from lft_builders.aero.table import GAFTable
from lft_builders.aero.rfa import fit_roger
from lft_builders.structure.typical_section import TypicalSection


@pytest.fixture(scope="module")
def ts_case():
    """Hodges-Pierce section (omega_theta 100 rad/s, sea level), exact Theodorsen with
    Prandtl-Glauert over Mach 0.3-0.8, and its Roger RFA with two fixed lags."""
    ts = TypicalSection.hodges_pierce(b_m=1.0, omega_theta_rad=100.0, rho_kgm3=1.225)
    mm = ts.modal_model()
    k = np.linspace(0, 1.5, 31)
    machs = np.linspace(0.3, 0.8, 6)
    Q = np.stack([ts.gaf_table(k, theodorsen="exact", mach=m).Q[0] for m in machs])
    rfa = fit_roger(GAFTable(k, Q, ts.b_m, machs), betas=[0.07, 0.32])
    return ts, mm, rfa
