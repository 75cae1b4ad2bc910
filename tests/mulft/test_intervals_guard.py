"""Guard band of the frequency-interval cover (:func:`mulft.real.intervals.guarded_intervals`).

Two certified intervals whose ends touch to round-off leave a frequency that no certificate
covers strictly; the cover must see a gap there (and probe it) rather than call the axis covered.
"""

import numpy as np

from mulft.real.intervals import CertifiedInterval, first_gap, guarded_intervals


def _iv(lo, hi, w0):
    return CertifiedInterval(lo, hi, 1.0, w0)


def test_touching_intervals_leave_a_guarded_gap():
    w = 68.96889413
    ivs = [_iv(0.0, 50.0, 10.0), _iv(40.0, w, 60.0), _iv(w * (1 - 1e-15), np.inf, 100.0)]
    assert first_gap(ivs) is None  # the raw cover closes by round-off only
    gap = first_gap(guarded_intervals(ivs))
    assert gap is not None
    assert gap[0] < w < gap[1] and gap[1] - gap[0] < 1e-6 * w  # the gap is the touching point


def test_overlapping_intervals_stay_covered():
    ivs = [_iv(0.0, 50.0, 10.0), _iv(40.0, 80.0, 60.0), _iv(79.0, np.inf, 100.0)]
    assert first_gap(guarded_intervals(ivs)) is None


def test_interval_whose_centre_leaves_the_band_is_dropped():
    # a degenerate interval (its centre frequency at its own end) certifies nothing after the guard
    ivs = [_iv(0.0, 50.0, 10.0), _iv(50.0 * (1 - 1e-9), 60.0, 50.0 * (1 - 1e-9))]
    g = guarded_intervals(ivs)
    assert len(g) == 1 and g[0].hi == 50.0 * (1 - 1e-7)
    # w = 0 intervals stay closed at 0
    assert guarded_intervals([_iv(0.0, 1e-15, 0.0)])[0].lo == 0.0
