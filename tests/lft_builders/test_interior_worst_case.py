"""A robust flutter margin whose worst case is not a corner of the parameter box.

Typical section (Hodges & Pierce's a = -1/5, mu = 20, r2 = 6/25) with the centre of gravity at
mid-chord (x_theta = 0.2) and equal uncoupled frequencies (sigma = 1), b = omega_theta = 1, R.T.
Jones' C(k) (exactly a two-lag Roger form), speed LFT. Two structural parameters:

* ``k_h``: plunge stiffness -20 ... +40 %, i.e. sigma = omega_h / omega_theta from 0.89 to 1.18.
  The flutter speed of the section is lowest where the plunge and pitch frequencies coalesce
  (sigma a little above 1 here; Bisplinghoff, Ashley & Halfman, Aeroelasticity, 1955, Sec. 9-6;
  Hodges & Pierce, Introduction to Structural Dynamics and Aeroelasticity, 2011, Sec. 5.5), so it
  is U-shaped over this range with its minimum inside it;
* ``I_alpha``: pitch inertia -10 ... +10 % (a mass change, entering through the inverse of M).

The lowest flutter speed over the box sits at k_h ~ +12 %, I_alpha = +10 % (inside the k_h range,
on the heavy-inertia face): neither a corner nor the centre. Checked here against an independent
brute force (the p-method on the directly built state space, on a grid of the box):

* the corner-and-centre search misses it (its value is several percent above the grid minimum);
* the pattern search reaches it (value <= grid minimum, verified on the direct model);
* (slow) the certified lower bound (skewed D-G mu) lies below the grid minimum.
"""

import numpy as np
import pytest

from lft_builders.aero.rfa import fit_roger
from lft_builders.robust import lfts
from lft_builders.robust.margin import robust_flutter_margin
from lft_builders.robust.nominal import brute_force_margins, p_method_scan
from lft_builders.robust.parameters import mass_parameter, stiffness_parameter
from lft_builders.structure.typical_section import TypicalSection

START = 1.0  # U / (b omega_theta): every admissible set is stable there (grid minimum ~1.23)


@pytest.fixture(scope="module")
def interior_case():
    ts = TypicalSection.hodges_pierce(sigma=1.0, e=0.0)
    mm = ts.modal_model()
    rfa = fit_roger(ts.gaf_table(np.linspace(0, 2, 41), theodorsen="jones"), betas=[0.0455, 0.3])
    i_alpha = mm.M[1, 1]
    sp = [stiffness_parameter(mm, "k_h", (-20, 40), modes=[0]),
          mass_parameter("I_alpha", np.diag([0.0, i_alpha / 100]), -10, 10, unit="%")]
    flt = lfts.speed_lft(mm, rfa, density_kgm3=ts.rho_kgm3, speed_mps=1.5, speed_range_mps=(START, 3.0),
                         structural=sp)
    # independent brute force: p-method on the direct model, 17 x 17 grid (spacing 1/8 normalised)
    grid = brute_force_margins(flt, points=17, start=START, stop=3.0, n_scan=40)
    return flt, grid


def test_worst_case_is_interior_on_the_grid(interior_case):
    flt, grid = interior_case
    kh, ia = grid.argmin["k_h"], grid.argmin["I_alpha"]
    assert -20 < kh < 40  # inside the k_h range ...
    assert ia == pytest.approx(10.0)  # ... on the heavy-inertia face
    f = grid.flutter.reshape(17, 17)  # rows k_h, columns I_alpha
    corners = [f[0, 0], f[0, -1], f[-1, 0], f[-1, -1]]
    assert min(corners) > 1.05 * grid.lowest
    # U-shaped along k_h on the worst face: higher at both ends than inside
    assert f[0, -1] > 1.05 * grid.lowest and f[-1, -1] > 1.05 * grid.lowest


def test_corner_search_misses_pattern_search_reaches(interior_case):
    flt, grid = interior_case
    corner = robust_flutter_margin(flt, start=START, certify=False, xtol=0.75)  # corners + centre
    assert len(corner.evaluations) == 5
    assert corner.upper_bound > 1.05 * grid.lowest  # misses the interior minimum by > 5 %

    r = robust_flutter_margin(flt, start=START, certify=False)  # corners, then pattern search
    x = r.worst_case_normalised
    assert abs(x["k_h"]) < 1 - 1e-9 and not (x["k_h"] == 0 and x["I_alpha"] == 0)  # not corner/centre
    assert r.point.verified and r.p_method_agrees
    # the reached value is a flutter speed of an admissible set: independently re-found by the
    # p-method there, and at least as low as the whole fine grid (within the bisection tolerance)
    pm = p_method_scan(flt, START, 3.0, structural=r.worst_case, n=200)
    assert pm.value == pytest.approx(r.upper_bound, rel=1e-6)
    assert r.upper_bound <= grid.lowest * (1 + 1e-6)
    assert r.upper_bound > grid.lowest * (1 - 2e-3)  # and the grid is fine enough to see it
    assert r.upper_bound < corner.upper_bound * 0.95
    # a bounded 1-D minimisation of the p-method value along k_h on the worst face (I_alpha = +10 %)
    # finds the same minimum to 1e-5 (true minimum ~1.23063 at k_h ~ +11.8 %)
    from scipy.optimize import minimize_scalar

    def on_face(kh):
        return p_method_scan(flt, START, 3.0, structural={"k_h": kh, "I_alpha": 10.0}, n=60).value

    face = minimize_scalar(on_face, bounds=(-20.0, 40.0), method="bounded", options={"xatol": 1e-3})
    assert -20 < face.x < 40
    assert abs(r.upper_bound / face.fun - 1) < 1e-5


@pytest.mark.slow
def test_certified_bound_and_reached_value_bracket_the_grid_minimum(interior_case):
    """Skewed D-G mu chain from the start (default options): ~30 s CPU."""
    flt, grid = interior_case
    r = robust_flutter_margin(flt, start=START, certify=True)
    assert r.certified, r.message
    assert START < r.lower_bound <= r.upper_bound
    # the true minimum m* obeys lower <= m* <= reached <= grid minimum; the reached value is within
    # the grid's resolution of the grid minimum, so both bounds bracket the brute force
    assert r.lower_bound <= grid.lowest
    assert grid.lowest * (1 - 2e-3) < r.upper_bound <= grid.lowest * (1 + 1e-6)
    corner = robust_flutter_margin(flt, start=START, certify=False, xtol=0.75)
    assert corner.upper_bound > grid.lowest  # the corners alone would have claimed too much
    assert r.gap < 0.1
