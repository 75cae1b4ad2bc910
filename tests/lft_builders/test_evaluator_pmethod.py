"""FlutterEvaluator(exact="p-method") against the exact LFT crossing (an independent route)."""

import pytest

from lft_builders.cases.registry import load_case
from lft_builders.robust.evaluator import FlutterEvaluator
from lft_builders.robust.lfts import mach_lft
from lft_builders.robust.parameters import stiffness_parameter


def test_p_method_exact_equals_crossing():
    c = load_case("typical-section")
    flt = mach_lft(c.modal, c.rfa(), mach=0.3, mach_range=(0.1, 0.6), altitude_m=0.0,
                   structural=[stiffness_parameter(c.modal, percent=10)])
    cross = FlutterEvaluator(flt, start=0.1)
    pm = FlutterEvaluator(flt, start=0.1, exact="p-method")
    for x in ({"stiffness": -1.0}, {"stiffness": 1.0}):
        v_c, _ = cross.exact(x)
        v_p, pt = pm.exact(x)
        assert v_p == pytest.approx(v_c, rel=1e-8)
        assert pt.verified and pt.method == "p-method (direct model)"


def test_unknown_exact_method():
    c = load_case("typical-section")
    flt = mach_lft(c.modal, c.rfa(), mach=0.3, mach_range=(0.1, 0.6), altitude_m=0.0,
                   structural=[stiffness_parameter(c.modal, percent=10)])
    with pytest.raises(ValueError, match="exact must be"):
        FlutterEvaluator(flt, exact="grid")
