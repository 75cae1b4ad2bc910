"""Report writing: report.json, CSV tables, PNG plots (Agg), summary text.

The numbers written are checked against the textbook typical-section flutter Mach
(U_f = 2.170 b w_theta at sea level, a = 340.294 m/s), not against values the code printed.
"""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from lft_builders.study.report import table3_text, write_report
from lft_builders.cases.heavy_store.sweep import FuelFlutterSweep
from lft_builders.study.runner import StudyResult, run_study
from lft_builders.study.spec import parse_study

ROOT = Path(__file__).resolve().parents[2]
MACH_TEXTBOOK = 2.170 * 50.0 / 340.294


@pytest.fixture(scope="module")
def result():
    spec = parse_study(
        {
            "study": {"case": "typical-section", "title": "report test"},
            "model": {"mach_range": [0.12, 0.55], "mach_nominal": 0.3},
            "nominal": {"selected_machs": [0.3]},
            "robust": {"stiffness": "10 %", "damping": [0.0, 0.03], "max_evals": 10, "mu_points": 5},
        }
    )
    return run_study(spec)


def test_write_report_files(result, tmp_path):
    files = write_report(result, tmp_path / "out")
    names = {Path(p).name for p in files["csv"] + files["png"]}
    assert {"table3.csv", "table1_speeds.csv", "table2_q.csv", "table2_mach.csv", "mu_critical.csv"} <= names
    assert {"vg_vf.png", "table3.png", "mu_critical.png"} <= names
    for p in files["png"]:
        assert Path(p).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rep = json.loads(Path(files["report"]).read_text())
    assert rep["study"]["title"] == "report test"
    assert rep["fuel_sweep"] is None and "fig9_fuel_sweep.csv" not in names  # not requested: no file


def test_csv_contents(result, tmp_path):
    write_report(result, tmp_path)
    with open(tmp_path / "table2_mach.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4
    for r in rows:
        assert float(r["mach"]) == pytest.approx(MACH_TEXTBOOK, rel=3e-3)
    with open(tmp_path / "table3.csv") as fh:
        t3 = list(csv.DictReader(fh))
    assert [r["side"] for r in t3] == ["lowest", "highest"]
    assert float(t3[0]["stiffness_perturbation_percent"]) == -10.0
    assert float(t3[1]["stiffness_perturbation_percent"]) == 10.0
    assert float(t3[0]["mach_flutter"]) < MACH_TEXTBOOK < float(t3[1]["mach_flutter"])


def test_mu_at_critical_mach_peaks_near_one(result):
    """At the lowest robust Mach the worst case sits on the unit box: mu (lower bound) reaches ~1."""
    mu = result.mu_at_critical
    assert "mu_upper" in mu, mu
    lower = np.array([np.nan if x is None else x for x in mu["mu_lower"]])
    upper = np.array([np.nan if x is None else x for x in mu["mu_upper"]])
    assert np.nanmax(lower) == pytest.approx(1.0, abs=2e-2)
    assert np.all(upper[np.isfinite(upper)] >= lower[np.isfinite(upper)] - 1e-9)


def test_summary_and_table3_text(result):
    txt = result.summary()
    assert "published Table 1 style" in txt and "Table 3" in txt and "timings" in txt
    t3 = table3_text(result.table3)
    assert "stiffness perturbation, %" in t3 and "-10" in t3 and "+10" in t3
    assert table3_text([]) == ""


def test_fuel_sweep_plot_and_csv(tmp_path):
    """A synthetic Fig.-9 result (no model) goes to CSV and PNG; NaN -> empty cell / null."""
    spec = parse_study({"study": {"case": "heavy-store"}})
    fs = FuelFlutterSweep(
        np.array([2600.0, 1300.0, 0.0]),
        ["FFF", "FEF", "EEE"],
        (0.4, 0.9),
        0.0,
        basis_lb=np.array([2600.0, 1300.0, 650.0]),
        lft_mach=np.array([0.7, 0.58, np.nan]),
        p_method_mach=np.array([0.71, 0.59, np.nan]),
        pk_mach=np.array([0.7, 0.57, np.nan]),
    )
    res = StudyResult(spec, fuel_sweep=fs)
    files = write_report(res, tmp_path)
    assert any(p.endswith("fig9_flutter_mach_vs_fuel.png") for p in files["png"])
    with open(tmp_path / "fig9_fuel_sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert rows[0]["mass_perturbation_from_fff_lb"] == "0.0" and rows[2]["lft_mach"] == ""
    assert json.loads((tmp_path / "report.json").read_text())["fuel_sweep"]["lft_mach"][2] is None
