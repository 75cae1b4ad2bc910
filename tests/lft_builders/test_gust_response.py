"""Gust responses: typical section vs an independent Wagner/Kuessner time integration (solve_ivp),
FFT vs state space on the launcher, 1-cos tuning, turbulence, matched filter on the launcher."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from lft_builders.aero.gust import GustColumn, section_gust_forces
from lft_builders.gust.loads import continuous_turbulence, tuned_discrete_gust
from lft_builders.gust.matched import gust_matched_filter
from lft_builders.gust.model import band_limited, fit_gust_rfa, gust_state_space
from lft_builders.gust.response import one_minus_cosine, time_response
from lft_builders.cases.launcher import Launcher
from lft_builders.aero.rfa import fit_roger
from lft_builders.structure.typical_section import TypicalSection

RHO, V = 1.225, 70.0
WAGNER = ((0.165, 0.0455), (0.335, 0.3))  # R.T. Jones
KUESSNER = ((0.5, 0.13), (0.5, 1.0))  # Sears & Sparks


def wagner_kuessner_ode(ts, gust):
    """Classical time-domain typical section (h down, alpha nose up) with Wagner and Kuessner
    indicial lift written as augmented states (Bisplinghoff-Ashley-Halfman form), gust at the LE."""
    b, a = ts.b_m, ts.a
    Ms, Ks = ts.mass_matrix(), ts.stiffness_matrix()
    pr = np.pi * RHO * b * b
    Mnc = pr * np.array([[1.0, -b * a], [-b * a, b * b * (1 / 8 + a * a)]])
    Minv = np.linalg.inv(Ms + Mnc)
    s_rate = V / b

    def rhs(t, x):
        h, al, hd, ad = x[:4]
        z = x[4:6]
        zg = x[6:8]
        wg = gust(t)
        w = hd + V * al + b * (0.5 - a) * ad  # 3/4-chord downwash-type velocity
        lc = 2 * np.pi * RHO * V * b * ((1 - sum(A for A, _ in WAGNER)) * w
                                        + sum(A * B * s_rate * zi for (A, B), zi in zip(WAGNER, z)))
        lg = 2 * np.pi * RHO * V * b * ((1 - sum(A for A, _ in KUESSNER)) * wg
                                        + sum(A * B * s_rate * zi for (A, B), zi in zip(KUESSNER, zg)))
        # non-inertial apparent-mass terms: -L contains -pi rho b^2 V alpha_dot; M the -V b (1/2 - a)
        f = np.array([-pr * V * ad - lc - lg, -pr * V * b * (0.5 - a) * ad + b * (a + 0.5) * (lc + lg)])
        acc = Minv @ (f - Ks @ np.array([h, al]))
        dz = [-B * s_rate * zi + w for (_, B), zi in zip(WAGNER, z)]
        dzg = [-B * s_rate * zi + wg for (_, B), zi in zip(KUESSNER, zg)]
        return np.concatenate([[hd, ad], acc, dz, dzg])

    return rhs


@pytest.fixture(scope="module")
def section():
    ts = TypicalSection.hodges_pierce(b_m=1.0, omega_theta_rad=50.0, rho_kgm3=RHO)
    k = np.concatenate([np.linspace(0, 2, 801), np.linspace(2.01, 30, 1500)])
    table = ts.gaf_table(k, theodorsen="jones")
    gust = GustColumn(k, section_gust_forces(k, ts.a, ts.b_m, method="sears-sparks"), ts.b_m,
                      x_ref_m=-ts.b_m, names=["plunge h", "pitch alpha"])
    outs = [("h [m]", "displacement", [1.0, 0.0]), ("alpha [rad]", "displacement", [0.0, 1.0])]
    rfa = fit_roger(table, betas=[b for _, b in WAGNER], k_max=30)
    gss = gust_state_space(ts.modal_model(), table, gust, rho_kgm3=RHO, speed_mps=V, outputs=outs,
                           rfa=rfa, gust_rfa=fit_gust_rfa(gust, [b for _, b in KUESSNER]))
    return ts, table, gust, gss


def test_typical_section_gust_vs_time_integration(section):
    ts, table, gust, gss = section
    assert gss.is_stable() and gss.meta["gust_rfa_max_error"] < 1e-12
    H_m, U = 15.0, 3.0
    dt, n = 0.002, 4096
    t = np.arange(n) * dt
    w = one_minus_cosine(t, gradient_m=H_m, speed_mps=V, amplitude_mps=U, start_s=0.05)

    def gust_fn(tt):
        return one_minus_cosine(np.array([tt]), gradient_m=H_m, speed_mps=V, amplitude_mps=U,
                                start_s=0.05)[0]

    sol = solve_ivp(wagner_kuessner_ode(ts, gust_fn), (0, t[-1]), np.zeros(8), t_eval=t,
                    rtol=1e-9, atol=1e-12)
    ref = sol.y[:2].T
    tr = time_response(gss, t, w, modal=ts.modal_model(), table=table, gust=gust, pad=4)
    scale = np.abs(ref).max(axis=0)
    assert np.all(np.abs(tr.y_ss - ref).max(axis=0) / scale < 5e-4)   # RFA state space (4e-5 seen)
    assert np.all(np.abs(tr.y_fft - ref).max(axis=0) / scale < 5e-4)  # FFT of the tables (3e-5)


@pytest.fixture(scope="module")
def launcher():
    lv = Launcher()
    return lv, lv.gust_model()


def test_launcher_fft_vs_state_space(launcher):
    lv, gss = launcher
    table, gust = lv.aero_tables(np.linspace(0.0, 12.0, 13))  # k up to the Nyquist frequency
    assert gss.is_stable()
    t = np.arange(8192) * 0.001
    w = one_minus_cosine(t, gradient_m=30.0, speed_mps=gss.speed_mps, amplitude_mps=4.5, start_s=0.1)
    tr = time_response(gss, t, w, modal=lv.modal_model(), table=table, gust=gust, pad=8)
    assert np.all(tr.agreement < 2e-3)  # 7e-4 seen


def test_launcher_matched_filter_and_loads(launcher):
    lv, gss = launcher
    chan = band_limited(gss.select([1]), 50.0)
    t = np.arange(20000) * 0.001
    w = one_minus_cosine(t, gradient_m=60.0, speed_mps=gss.speed_mps, amplitude_mps=4.5, start_s=0.1)
    mf = gust_matched_filter(chan, 0, t, w)
    assert mf.peak_simulated == pytest.approx(mf.peak_predicted, rel=5e-3)
    assert mf.peak_given < mf.peak_predicted
    d = tuned_discrete_gust(gss.select([2]), [20.0, 60.0, 150.0, 400.0], amplitude_mps=4.5,
                            settle_s=4.0)
    assert d.tuned_peak[0] >= d.peaks[:, 0].max()
    c = continuous_turbulence(chan, sigma_mps=1.0)
    assert c.rms[0] > 0 and 1.0 < c.n0_hz[0] < 50.0


def test_launcher_case_and_ratios():
    from lft_builders.cases.registry import load_case

    c = load_case("launcher")
    assert np.allclose(c.model.frequency_ratios(), [1.0, 3.58, 4.93, 5.17], atol=5e-3)
    assert c.rfa().n_lags == 0 and c.mach == 2.15
