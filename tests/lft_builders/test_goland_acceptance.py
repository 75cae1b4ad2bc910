"""Issue 5 acceptance on the Goland wing: LFT margins against independent p-method routes.

Both sides of every comparison use the same RFA; the reference side never touches the LFT:

* dynamic-pressure LFT (exact crossing, :func:`lft_builders.robust.nominal.nominal_margin`) against
  :func:`lft_builders.flutter.solvers.p_method` (eigenvalues of :func:`lft_builders.flutter.aeroelastic.
  aeroelastic_state_space`, root tracking, crossing refinement) on a q sweep at fixed speed;
* Mach LFT (polynomial-in-Mach RFA coefficients, one repeated real Mach block) against the same
  p-method fed with the *same* polynomial coefficients (an RFA whose ``at_mach`` evaluates the
  fitted polynomials) on a Mach sweep at sea level;
* robust match-point margins with a tip store mass and +-10 % stiffness: search value against the
  p-method at the worst case and against a brute-force p-method grid of the box; the certified
  bounds (lowest: skewed D-G mu; highest: "every set unstable" D-G certificate) checked against
  the grid and against direct eigenvalues at the certified value.

The robust tests use a reduced Goland model (2 modes, 1 lag: the bending-torsion flutter) so that
the default run stays fast; the full 4-mode / 4-lag certification is ``slow``.
"""

import itertools

import numpy as np
import pytest

from lft_builders.robust import lfts
from lft_builders.robust.parameters import stiffness_parameter, store_mass_parameter
from lft_builders.aero.table import GAFTable
from lft_builders.aero.theodorsen import strip_theory_gaf
from lft_builders.robust.nominal import nominal_margin, p_method_scan
from lft_builders.robust.margin import robust_flutter_margin
from lft_builders.robust.nominal import brute_force_margins
from lft_builders.aero.rfa import RFA, fit_roger
from lft_builders.structure import goland_wing


def _goland(n_modes, betas, machs):
    """Goland wing (12 beam elements), strip theory with Prandtl-Glauert, Roger RFA."""
    mm = goland_wing(n_elements=12).modal_model(n_modes=n_modes)
    k = np.linspace(0.0, 1.5, 31)
    Q = np.stack([strip_theory_gaf(mm, k, mach=m, n_strips=30).Q[0] for m in machs])
    b = strip_theory_gaf(mm, k[:2], n_strips=30).b_ref
    return mm, fit_roger(GAFTable(k, Q, b, np.asarray(machs, float)), betas=betas)


@pytest.fixture(scope="module")
def goland4():
    """4 modes, 3 lags, Mach 0.3-0.8."""
    return _goland(4, [0.05, 0.3, 1.0], np.linspace(0.3, 0.8, 6))


@pytest.fixture(scope="module")
def goland2():
    """Reduced model for the robust tests: 2 modes (bending, torsion), 1 lag, Mach 0.3-0.6."""
    return _goland(2, [0.2], np.linspace(0.3, 0.6, 6))


class _PolynomialRFA(RFA):
    """RFA whose coefficients at a Mach number are the Mach-polynomial fit (no interpolation)."""

    fit = None

    def at_mach(self, mach):
        c = self.fit.coefficients_at(float(mach))[None]
        return RFA(c, self.betas, self.b_ref, np.array([float(mach)]), self.k,
                   np.zeros((1,) + c.shape[2:]), 0.0, 0.0)


def _polynomial_rfa(rfa, fit):
    out = _PolynomialRFA(rfa.coefficients, rfa.betas, rfa.b_ref, rfa.mach, rfa.k,
                         rfa.element_error, rfa.overall_error, rfa.max_error)
    out.fit = fit
    return out


# ------------------------------------------------------------------------------------------------
# a. dynamic-pressure LFT == p-method (0.1 %)
# ------------------------------------------------------------------------------------------------


def test_goland_dq_margin_equals_p_method(goland4):
    from lft_builders.flutter import p_method

    mm, rfa = goland4
    r5 = rfa.at_mach(0.5)
    V = 170.0  # m/s, Mach 0.5 at sea level
    flt = lfts.dynamic_pressure_lft(mm, r5, speed_mps=V, q_pa=5e3, q_range_pa=(0.0, 4e4), mach=0.5)
    m = nominal_margin(flt)
    assert m.point is not None and m.point.verified and m.point.within_range
    res = p_method(mm, r5, q_pa=np.linspace(5e3, 4e4, 36), speed_mps=V)
    assert abs(m.point.value / res.flutter.q_pa - 1) < 1e-3  # measured 2e-11
    assert abs(m.point.frequency_hz / res.flutter.frequency_hz - 1) < 1e-3
    assert abs(m.point.value / p_method_scan(flt, 5e3, 4e4).value - 1) < 1e-6
    # physical units: q = rho V^2 / 2 at the fixed speed, KEAS from q
    assert m.point.density_kgm3 == pytest.approx(2 * m.point.value / V**2, rel=1e-12)
    assert m.point.keas == pytest.approx(np.sqrt(2 * m.point.value / 1.225) / 0.514444, rel=1e-4)


# ------------------------------------------------------------------------------------------------
# b. Mach LFT match point == Mach-fitted p-method (0.2 %)
# ------------------------------------------------------------------------------------------------


def test_goland_mach_match_point_equals_mach_fitted_p_method(goland4):
    from lft_builders.flutter import p_method

    mm, rfa = goland4
    flt = lfts.mach_lft(mm, rfa, mach=0.3, mach_range=(0.3, 0.8), altitude_m=0.0, order=2)
    assert flt.repetition_after["mach"] < flt.repetition_before["mach"]
    m = nominal_margin(flt)
    assert m.point.verified and m.point.within_range
    ref = p_method(mm, _polynomial_rfa(rfa, flt.fit), machs=np.linspace(0.3, 0.8, 26), altitude_m=0.0)
    assert abs(m.point.mach / ref.flutter.mach - 1) < 2e-3  # measured 1e-13
    assert abs(m.point.frequency_hz / ref.flutter.frequency_hz - 1) < 2e-3
    # the fitted model is close to the per-Mach RFA (interpolated): same flutter within 1 %
    ref_rfa = p_method(mm, rfa, machs=np.linspace(0.3, 0.8, 26), altitude_m=0.0)
    assert abs(m.point.mach / ref_rfa.flutter.mach - 1) < 1e-2


# ------------------------------------------------------------------------------------------------
# c. robust margins with a tip store mass and +-10 % stiffness
# ------------------------------------------------------------------------------------------------


def _robust_lft(mm, rfa, mach_range=(0.3, 0.6)):
    tip = mm.mode_shapes["plunge_m"][:, -1]  # modal displacement at the tip
    sp = [stiffness_parameter(mm, "stiffness", 10),
          store_mass_parameter("store", tip, 0.0, 20.0, nominal=10.0)]
    return lfts.mach_lft(mm, rfa, mach=mach_range[0], mach_range=mach_range, altitude_m=0.0, structural=sp)


def _n_unstable_direct(flt, values):
    ev = np.linalg.eigvals(flt.direct_state_matrix(values))
    return int(np.sum(ev.real > 1e-10 * np.abs(ev).max()))


@pytest.fixture(scope="module")
def robust2(goland2):
    mm, rfa = goland2
    flt = _robust_lft(mm, rfa)
    bf = brute_force_margins(flt, points=3, start=0.3, stop=0.9)
    return flt, bf


def test_goland_robust_lowest_search_corner_and_grid(robust2):
    flt, bf = robust2
    r = robust_flutter_margin(flt, start=0.3, certify=False, max_evals=5)
    # expected corner: softest structure and no store (a tip mass at the elastic axis lowers the
    # bending frequency, away from torsion: it raises the flutter speed)
    assert r.worst_case == {"stiffness": -10.0, "store": 0.0}
    assert r.point.verified and r.p_method_agrees
    assert abs(r.p_method.value / r.upper_bound - 1) < 1e-6
    # never optimistic: no grid point flutters below the robust value; the grid minimum is it
    assert np.all(bf.flutter >= r.upper_bound * (1 - 1e-6))
    assert bf.lowest == pytest.approx(r.upper_bound, rel=1e-6)
    assert bf.argmin == r.worst_case


def test_goland_robust_highest_certified_from_above(robust2):
    """Highest flutter Mach: reached value (lower) and certified upper bound, gap < 1 %."""
    flt, bf = robust2
    hi = robust_flutter_margin(flt, side="highest", start=0.3, max_evals=5)
    assert hi.worst_case == {"stiffness": 10.0, "store": 20.0}  # stiffest, heaviest tip
    assert hi.certified, hi.message
    assert hi.gap < 0.01
    assert hi.lower_bound == pytest.approx(bf.highest, rel=1e-6)
    assert np.all(bf.flutter <= hi.upper_bound)
    assert hi.p_method_agrees
    # what the certificate claims: every admissible set is unstable at the upper bound
    # (checked by eigenvalues of the directly built model on a 5 x 5 grid of the box)
    for s, m in itertools.product(np.linspace(-10, 10, 5), np.linspace(0, 20, 5)):
        assert _n_unstable_direct(flt, {"mach": hi.upper_bound, "stiffness": s, "store": m}) >= 1
    d = hi.to_dict()
    assert d["certified"] and d["certified_bound"] == "upper" and d["reached_bound"] == "lower"
    assert d["upper_bound"] == pytest.approx(hi.upper_bound)


def test_goland_unstable_everywhere_refuses_a_false_claim(robust2):
    """Just below the reached highest value the worst-case set is still stable (direct model):
    the certificate must not claim that every set is unstable there (it did before the guard band
    on the frequency intervals, on the typical section)."""
    from lft_builders.robust.certificates import certify_unstable_everywhere

    flt, bf = robust2
    wc = bf.argmax
    for f in (0.999, 0.9999):
        v = bf.highest * f
        assert _n_unstable_direct(flt, {"mach": v, **wc}) == 0  # the claim is false
        r = certify_unstable_everywhere(flt, v)
        assert not r["certified"], r


@pytest.mark.slow
def test_goland_robust_lowest_certified(robust2):
    """Certified lower bound <= every grid value <= search upper bound, gap < 1 %.

    Fixed target 0.2 % below the searched value, branch and bound on the structural box
    (``method="boxes"``, :func:`lft_builders.robust.certificates.certify_stable_box`). Measured:
    one box, 119 D-G solves, 124 frequency intervals, ~45-60 s; bound 0.332823 vs 0.333490
    (gap 0.2 %). Before: a 60-solve cover budget and touching interval ends rejected by the guard
    band made the certificate fail (362 solves, 220-340 s)."""
    flt, bf = robust2
    r = robust_flutter_margin(flt, start=0.3, max_evals=5, mu_options={"method": "boxes"})
    assert r.certified, r.message
    assert r.worst_case == {"stiffness": -10.0, "store": 0.0}
    assert r.lower_bound <= bf.lowest * (1 + 1e-9)
    assert bf.lowest <= r.upper_bound * (1 + 1e-6)
    assert r.gap < 0.01
    assert r.lower_bound > 0.3  # more than the start value
    # independent check of the certified claim: the direct model is stable on a grid of the box
    # at the certified Mach
    for s, m in itertools.product(np.linspace(-10, 10, 5), np.linspace(0, 20, 5)):
        assert _n_unstable_direct(flt, {"mach": r.lower_bound, "stiffness": s, "store": m}) == 0


@pytest.fixture(scope="module")
def robust4():
    """Full model of the issue (4 modes, 4 lags, Mach 0.3-0.8) with the same two parameters."""
    mm, rfa = _goland(4, [0.05, 0.2, 0.5, 1.0], np.linspace(0.3, 0.8, 6))
    flt = _robust_lft(mm, rfa, (0.3, 0.8))
    return flt, brute_force_margins(flt, points=3, start=0.3, stop=0.9)


@pytest.mark.slow
def test_goland_full_model_highest_certified(robust4):
    """Measured: [0.43478, 0.43499] (gap 5e-4), certificate ~3 s."""
    flt, bf = robust4
    hi = robust_flutter_margin(flt, side="highest", start=0.3, max_evals=5)
    assert hi.certified and hi.gap < 0.01, hi.message
    assert hi.worst_case == {"stiffness": 10.0, "store": 20.0}
    assert hi.lower_bound == pytest.approx(bf.highest, rel=1e-6)
    assert np.all(bf.flutter <= hi.upper_bound)
    for s, m in itertools.product(np.linspace(-10, 10, 3), np.linspace(0, 20, 3)):
        assert _n_unstable_direct(flt, {"mach": hi.upper_bound, "stiffness": s, "store": m}) >= 1


@pytest.mark.slow
def test_goland_full_model_lowest_search(robust4):
    flt, bf = robust4
    lo = robust_flutter_margin(flt, start=0.3, certify=False, max_evals=5)
    assert lo.worst_case == {"stiffness": -10.0, "store": 0.0} == bf.argmin
    assert lo.p_method_agrees and np.all(bf.flutter >= lo.upper_bound * (1 - 1e-6))


@pytest.mark.slow
def test_goland_full_model_lowest_certified(robust4):
    """Measured: targets 0.2 % and 0.5 % below the flutter Mach fail (8 boxes each), 0.8 % certifies
    on the whole box (220 D-G solves, 239 intervals, 50-80 s; test ~190 s): [0.32756, 0.33020]."""
    flt, bf = robust4
    lo = robust_flutter_margin(flt, start=0.3, max_evals=5, mu_options={"method": "boxes"})
    assert lo.certified and lo.gap < 0.01, lo.message
    assert lo.lower_bound <= bf.lowest <= lo.upper_bound * (1 + 1e-6)
