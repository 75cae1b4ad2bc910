"""Exact nominal margins and robust match-point margins vs the p-method (independent)."""

import numpy as np
import pytest

from lft_builders.robust import lfts
from lft_builders.robust.parameters import damping_parameter, stiffness_parameter
from lft_builders.robust.nominal import nominal_margin, p_method_scan
from lft_builders.robust.margin import robust_flutter_margin
from lft_builders.robust.nominal import brute_force_margins
from lft_builders.aero.rfa import RFA, fit_roger
from lft_builders.structure.typical_section import TypicalSection


def test_hodges_pierce_speed_margin_jones():
    """Published: U_f = 2.170 b omega_theta with R.T. Jones' C(k) (exactly a 2-lag Roger form)."""
    ts = TypicalSection.hodges_pierce()
    rfa = fit_roger(ts.gaf_table(np.linspace(0, 2, 41), theodorsen="jones"), betas=[0.0455, 0.3])
    flt = lfts.speed_lft(ts.modal_model(), rfa, density_kgm3=ts.rho_kgm3, speed_mps=1.0,
                         speed_range_mps=(0.5, 3.0))
    m = nominal_margin(flt)
    assert m.point.verified
    assert abs(m.point.value - 2.170) < 2e-3
    assert abs(m.point.omega_rad_s - 0.6443) < 2e-3


@pytest.mark.parametrize("frozen", [False, True])
def test_dq_margin_equals_p_method(ts_case, frozen):
    from lft_builders.flutter import p_method

    ts, mm, rfa = ts_case
    r6 = rfa.at_mach(0.6)
    V = 204.0
    flt = lfts.dynamic_pressure_lft(mm, r6, speed_mps=V, q_pa=1e4, q_range_pa=(0, 6e4),
                                    frozen_apparent_mass=frozen)
    m = nominal_margin(flt)
    assert m.point is not None and m.point.verified
    scan = p_method_scan(flt, 1e4, 6e4)
    assert abs(m.point.value / scan.value - 1) < 1e-6
    if not frozen:  # flutter.p_method has the exact apparent mass
        res = p_method(mm, r6, q_pa=np.linspace(1e4, 6e4, 51), speed_mps=V)
        assert abs(m.point.value / res.flutter.q_pa - 1) < 1e-3
    d = m.to_dict()
    assert d["point"]["keas"] > 0 and d["point"]["frequency_hz"] > 0


def _dense_rfa(fit, n=201):
    mach = np.linspace(*fit.mach_range, n)
    coef = np.stack([fit.coefficients_at(m) for m in mach])
    z = np.zeros((n,) + coef.shape[2:])
    return RFA(coef, fit.betas, fit.b_ref, mach, np.zeros(1), z, 0.0, 0.0)


def test_mach_match_point_equals_mach_fitted_p_method(ts_case):
    from lft_builders.flutter import p_method

    ts, mm, rfa = ts_case
    flt = lfts.mach_lft(mm, rfa, mach=0.4, mach_range=(0.3, 0.8), density_kgm3=1.225,
                        sound_speed_mps=340.294)
    m = nominal_margin(flt)
    assert m.point.verified and m.point.within_range
    res = p_method(mm, _dense_rfa(flt.fit), machs=np.linspace(0.4, 0.8, 41), rho_kgm3=1.225,
                   speed_of_sound_mps=340.294)
    assert abs(m.point.mach / res.flutter.mach - 1) < 2e-3
    assert abs(m.point.value / p_method_scan(flt, 0.4, 0.8).value - 1) < 1e-6


def test_robust_match_point_stiffness_corner(ts_case):
    ts, mm, rfa = ts_case
    sp = [stiffness_parameter(mm, "k_h", 10, modes=[0]),
          stiffness_parameter(mm, "k_a", 10, modes=[1])]
    flt = lfts.mach_lft(mm, rfa, mach=0.4, mach_range=(0.3, 0.8), altitude_m=0.0, structural=sp)
    r = robust_flutter_margin(flt, start=0.3, max_evals=5)  # corners + centre
    # expected corner: plunge stiffer, pitch softer (frequencies closer together)
    assert r.worst_case == {"k_h": 10.0, "k_a": -10.0}
    assert r.point.verified and r.p_method_agrees
    bf = brute_force_margins(flt, points=3, start=0.3, stop=0.9)
    assert bf.lowest >= r.upper_bound * (1 - 1e-6)  # the search is never beaten by the grid
    assert abs(bf.lowest / r.upper_bound - 1) < 1e-6


@pytest.mark.slow
def test_robust_highest_flutter_mach(ts_case):
    ts, mm, rfa = ts_case
    sp = [stiffness_parameter(mm, "k_h", 10, modes=[0]),
          stiffness_parameter(mm, "k_a", 10, modes=[1])]
    flt = lfts.mach_lft(mm, rfa, mach=0.4, mach_range=(0.3, 0.8), altitude_m=0.0, structural=sp)
    hi = robust_flutter_margin(flt, side="highest", start=0.3, max_evals=5)
    bf = brute_force_margins(flt, points="corners", start=0.3, stop=0.9)
    assert hi.worst_case == {"k_h": -10.0, "k_a": 10.0}
    assert abs(hi.lower_bound / bf.highest - 1) < 1e-6


def test_margin_bad_inputs(ts_case):
    ts, mm, rfa = ts_case
    flt = lfts.dynamic_pressure_lft(mm, rfa.at_mach(0.6), speed_mps=204.0, q_pa=1e4, q_range_pa=(0, 6e4))
    with pytest.raises(ValueError, match="direction"):
        nominal_margin(flt, direction="sideways")
    with pytest.raises(ValueError, match="unstable"):
        nominal_margin(flt, start=5e4)
    with pytest.raises(ValueError, match="structural"):
        robust_flutter_margin(flt)


@pytest.mark.slow
def test_robust_margin_certified_by_mu(ts_case):
    """Certified lower bound <= brute-force p-method worst case <= search upper bound, gap < 1 %."""
    ts, mm, rfa = ts_case
    sp = [stiffness_parameter(mm, "k_h", 10, modes=[0]),
          stiffness_parameter(mm, "k_a", 10, modes=[1])]
    flt = lfts.mach_lft(mm, rfa, mach=0.4, mach_range=(0.3, 0.8), altitude_m=0.0, structural=sp)
    r = robust_flutter_margin(flt, start=0.3, max_evals=5)  # certify=True is the default
    bf = brute_force_margins(flt, points=3, start=0.3, stop=0.9)
    assert r.certified, r.message
    assert r.lower_bound <= bf.lowest * (1 + 1e-9)
    assert bf.lowest <= r.upper_bound * (1 + 1e-6)
    assert r.gap < 0.01


# ------------------------------------------------------------------------------ screened, shared search


def _ts_three_params(ts_case):
    _, mm, rfa = ts_case
    sp = [stiffness_parameter(mm, "k_h", 10, modes=[0]),
          stiffness_parameter(mm, "k_a", 10, modes=[1]),
          damping_parameter(mm, lower=0.0, upper=0.03, nominal=0.0)]
    return lfts.mach_lft(mm, rfa, mach=0.4, mach_range=(0.3, 0.8), altitude_m=0.0, structural=sp)


def test_screened_range_equals_all_exact_search_and_brute_force(ts_case):
    """robust_flutter_range (p-method screen, shared cache) picks the same corners and values as
    the all-exact search, with fewer crossings; brute-force p-method on the corners agrees."""
    from lft_builders.robust.evaluator import FlutterEvaluator
    from lft_builders.robust.margin import robust_flutter_range

    flt = _ts_three_params(ts_case)
    ev = FlutterEvaluator(flt, start=0.3)
    lo, hi = robust_flutter_range(flt, start=0.3, certify=False, xtol=0.75, evaluator=ev)
    ref_lo = robust_flutter_margin(flt, side="lowest", start=0.3, certify=False, xtol=0.75, screen=False)
    ref_hi = robust_flutter_margin(flt, side="highest", start=0.3, certify=False, xtol=0.75, screen=False)
    assert lo.worst_case == ref_lo.worst_case and hi.worst_case == ref_hi.worst_case
    assert lo.point.value == pytest.approx(ref_lo.point.value, rel=1e-12)
    assert hi.point.value == pytest.approx(ref_hi.point.value, rel=1e-12)
    assert ref_lo.n_exact == 9 and ref_hi.n_exact == 9  # 8 corners + centre, each side
    assert ev.n_exact < 9 and lo.n_screened == 9 and hi.n_screened == 0  # shared screen
    assert lo.p_method_agrees and hi.p_method_agrees
    # every evaluation (screened or exact) matches the exact crossing of that parameter set
    ref = dict((tuple(sorted(d.items())), f) for d, f in ref_lo.evaluations)
    for d, f in lo.evaluations:
        assert f == pytest.approx(ref[tuple(sorted(d.items()))], rel=1e-6)
    bf = brute_force_margins(flt, points="corners", start=0.3, stop=0.9)
    assert lo.point.value == pytest.approx(bf.lowest, rel=1e-6)
    assert hi.point.value == pytest.approx(bf.highest, rel=1e-6)


def test_evaluator_screen_matches_exact_and_reports_unstable_start(ts_case):
    from lft_builders.robust.evaluator import FlutterEvaluator

    flt = _ts_three_params(ts_case)
    ev = FlutterEvaluator(flt, start=0.3)
    for x in ({"k_a": -1.0}, {"k_h": 1.0, "damping": 1.0}, {}):
        v, pt = ev.exact(x)
        assert ev.screen(x) == pytest.approx(v, rel=1e-6) and pt.verified
    assert ev.n_exact == 3 and ev.exact({"k_a": -1.0})[0] == ev.value({"k_a": -1.0}) and ev.n_exact == 3
    top = ev.exact({})[0]
    ev_hot = FlutterEvaluator(flt, start=top * 1.05)  # already fluttering at the start
    assert ev_hot.screen({}) == ev_hot.start and ev_hot.exact({}) == (ev_hot.start, None)
    with pytest.raises(KeyError, match="unknown structural"):
        ev.screen({"nope": 0.0})
    with pytest.raises(ValueError, match="expected 3"):
        ev.screen([0.0])
    with pytest.raises(ValueError, match="another LFT"):
        robust_flutter_margin(flt, start=0.35, evaluator=ev)
