"""Branch and bound on the structural box for the certified lowest flutter value
(:func:`lft_builders.robust.certificates.certify_stable_box`).

Typical section, +-10 % on each of two stiffnesses (plunge, pitch), Mach LFT at sea level. The
claim "no admissible set flutters for Mach in [start, bound]" is checked against independent
routes: the brute-force p-method grid of the box (its lowest flutter Mach is above the bound)
and eigenvalues of the directly built state space on a grid of the box and of the Mach interval.
"""

import itertools
import json

import numpy as np
import pytest

from lft_builders.robust import lfts
from lft_builders.robust.parameters import stiffness_parameter
from lft_builders.robust.margin import robust_flutter_margin
from lft_builders.robust.nominal import brute_force_margins
from lft_builders.robust.certificates import certify_stable_box, certify_stable_from


@pytest.fixture(scope="module")
def ts2(ts_case):
    _, mm, rfa = ts_case
    sp = [stiffness_parameter(mm, "k_h", 10, modes=[0]),
          stiffness_parameter(mm, "k_a", 10, modes=[1])]
    flt = lfts.mach_lft(mm, rfa, mach=0.4, mach_range=(0.3, 0.8), altitude_m=0.0, structural=sp)
    low = robust_flutter_margin(flt, start=0.3, certify=False, max_evals=5)
    return flt, low


@pytest.fixture(scope="module")
def boxes(ts2):
    flt, low = ts2
    return certify_stable_box(flt, 0.3, low.upper_bound * (1 - 0.005), max_boxes=6, max_solves=100,
                              critical_omega=low.point.omega_rad_s)


def test_box_certificate_tiles_the_box(boxes):
    c = boxes
    assert c.certified, c.message
    # Where the whole box fails (D-G conservative over both stiffnesses at once) it is split and the
    # leaves certify; with the current D-G back end the whole box may also certify at once.
    if c.failed:
        assert c.failed[0]["box"] == [[-1.0, 1.0], [-1.0, 1.0]]
        assert len(c.leaves) >= 2
    else:
        assert [row["box"] for row in c.leaves] == [[[-1.0, 1.0], [-1.0, 1.0]]]
    # the leaves tile the box: total area 4, each inside it
    area = sum(np.prod([hi - lo for lo, hi in row["box"]]) for row in c.leaves)
    assert area == pytest.approx(4.0, rel=1e-12)
    assert c.bound == pytest.approx(c.target, rel=1e-5) and c.bound <= c.target
    d = c.to_dict()
    json.dumps(d)
    assert d["certified"] and d["n_boxes"] == len(c.leaves) + len(c.failed)


def test_box_certificate_against_p_method_and_direct_eigenvalues(ts2, boxes):
    flt, low = ts2
    c = boxes
    bf = brute_force_margins(flt, points=3, start=0.3, stop=0.9)
    assert c.bound <= bf.lowest  # never optimistic
    assert bf.lowest / c.bound - 1 < 0.01  # gap < 1 % (measured 0.5 %)
    for m, kh, ka in itertools.product(np.linspace(0.3, c.bound, 6), np.linspace(-10, 10, 5),
                                       np.linspace(-10, 10, 5)):
        ev = np.linalg.eigvals(flt.direct_state_matrix({"mach": m, "k_h": kh, "k_a": ka}))
        assert np.all(ev.real < 0)


def test_box_plot(boxes):
    import matplotlib

    matplotlib.use("Agg")
    ax = boxes.plot(names=["k_h", "k_a"])
    assert len(ax.patches) == len(boxes.leaves) + len(boxes.failed)


def test_box_input_errors(ts2):
    flt, _ = ts2
    with pytest.raises(ValueError, match="start < target"):
        certify_stable_box(flt, 0.5, 0.4)
    with pytest.raises(ValueError, match="range"):
        certify_stable_box(flt, 0.3, 0.95)
    with pytest.raises(ValueError, match="unknown options"):
        certify_stable_from(flt, 0.3, 0.5, {"method": "boxes", "segments": 2})
    with pytest.raises(ValueError, match="target_gaps"):
        certify_stable_from(flt, 0.3, 0.5, {"method": "boxes", "target_gaps": (2.0,)})
