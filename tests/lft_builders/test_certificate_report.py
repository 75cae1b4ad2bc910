"""Report lines of the Table-3 certificates: bound, reached value, gap; nothing above the fit range."""

from types import SimpleNamespace

from lft_builders.study.parts import certified_cells
from lft_builders.study.report import certificate_line


def _end(side, value, certified, lower, upper, msg=""):
    return SimpleNamespace(side=side, point=SimpleNamespace(value=value), certified=certified,
                           lower_bound=lower, upper_bound=upper, message=msg)


def test_certificate_lines_and_cells():
    lo = _end("lowest", 0.6238, True, 0.6220, 0.6238)
    line = certificate_line(lo, 0.9)
    assert "certified >= 0.6220" in line and "reached 0.6238" in line and "gap 0.29 %" in line
    cells = certified_cells(lo)
    assert cells["mach_certified_bound"] == 0.6220 and abs(cells["certified_gap_percent"] - 0.2894) < 1e-3
    hi = _end("highest", 0.8230, True, 0.8230, 0.8250)
    assert "certified <= 0.8250" in certificate_line(hi, 0.9)
    # an end beyond the Mach fit range is never printed as a bound
    above = _end("highest", 1.155, False, 1.155, float("inf"))
    line = certificate_line(above, 0.9)
    assert "1.155" not in line and "0.90" in line
    no = _end("lowest", 0.57, False, 0.4, 0.57, "time budget")
    assert certificate_line(no, 0.9).startswith("NOT certified (time budget)")
    assert certified_cells(no)["mach_certified_bound"] is None


def test_summary_range_line_shows_no_value_above_the_fit_range():
    from lft_builders.study.report import _cell

    assert _cell({"mach_flutter": 1.155, "mach_range_upper": 0.9}, "mach_flutter", "{:.3f}") == "> 0.90"
    assert _cell({"mach_flutter": 0.568, "mach_range_upper": 0.9}, "mach_flutter", "{:.3f}") == "0.568"
