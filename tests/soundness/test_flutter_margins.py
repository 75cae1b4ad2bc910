"""Nominal flutter margins of the LFT route never above the p-method onset (independent).

Typical section (Hodges & Pierce, *Introduction to Structural Dynamics and Aeroelasticity*,
2002) with exact Theodorsen aerodynamics and a Roger RFA: dynamic-pressure LFTs at random
speeds and random stiffness / mass changes, each margin compared with the first instability of
the directly built state matrix on a dense scan (:func:`lft_builders.robust.nominal.p_method_scan`).
"""

import numpy as np
import pytest

from lft_builders.aero.rfa import fit_roger
from lft_builders.aero.table import GAFTable
from lft_builders.robust import lfts
from lft_builders.robust.nominal import nominal_margin, p_method_scan
from lft_builders.structure.typical_section import TypicalSection


def _section(omega_theta, rho):
    ts = TypicalSection.hodges_pierce(b_m=1.0, omega_theta_rad=omega_theta, rho_kgm3=rho)
    mm = ts.modal_model()
    k = np.linspace(0, 1.5, 31)
    q = ts.gaf_table(k, theodorsen="exact", mach=0.5).Q[0][None]
    rfa = fit_roger(GAFTable(k, q, ts.b_m, np.array([0.5])), betas=[0.07, 0.32])
    return mm, rfa.at_mach(0.5)


def _check(rng):
    mm, r5 = _section(10 ** rng.uniform(1.5, 2.5), 1.225)
    speed = 10 ** rng.uniform(1.5, 2.5)
    flt = lfts.dynamic_pressure_lft(mm, r5, speed_mps=speed, q_pa=0.0, q_range_pa=(0.0, 1e6))
    m = nominal_margin(flt)
    ref = p_method_scan(flt, 0.0, 1e6 if m.point is None else min(1e6, 1.2 * m.point.value), n=400)
    if ref is None:
        return m.point is None or not m.point.within_range
    # the reported flutter value is never above the first instability of the direct model
    return m.point is not None and m.point.value <= ref.value * (1 + 1e-6)


def test_typical_section_dq_margins_default():
    rng = np.random.default_rng(3)
    assert all(_check(rng) for _ in range(3))


@pytest.mark.slow
def test_typical_section_dq_margins_slow():
    rng = np.random.default_rng(33)
    assert all(_check(rng) for _ in range(40))
