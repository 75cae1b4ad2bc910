"""The launcher gust study through the CLI (slow: about 25 s) and its input validation (fast)."""

import json
from pathlib import Path

import pytest

from lft_builders.cli import main
from lft_builders.gust.study import GustStudyError, parse_gust_study

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "launcher_gust.toml"


def test_parse_errors():
    with pytest.raises(GustStudyError, match="unknown key"):
        parse_gust_study({"study": {"case": "launcher"}, "gust": {"bogus": 1}})
    with pytest.raises(GustStudyError, match="zeta"):
        parse_gust_study({"gust": {"uncertain": {"zeta": [0.02, 0.01]}}})
    with pytest.raises(GustStudyError, match="launcher"):
        parse_gust_study({"study": {"case": "goland"}, "gust": {}})
    o = parse_gust_study({"gust": {}})
    assert o["output"] == 1 and o["band_hz"] == 50.0


@pytest.mark.slow
def test_launcher_gust_study_cli(tmp_path, capsys):
    assert main(["study", str(EXAMPLE), "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    wg = out["worst_case_gain"]
    assert wg["certified"] and wg["lower"] <= wg["upper"] <= 1.01 * wg["lower"]
    assert wg["upper"] >= max(wg["sampled_gains"])
    assert wg["recheck_gain"] == pytest.approx(wg["lower"], rel=1e-6)
    mf = out["matched_filter"]
    assert mf["peak_simulated"] == pytest.approx(mf["peak_predicted"], rel=5e-3)
    assert out["worst_matched_peak"]["peak"] >= mf["peak_predicted"]
    for tr in out["time_responses"].values():
        assert max(tr["fft_vs_state_space"]) < 0.02
    assert (tmp_path / "report.json").is_file()
    assert len(list(tmp_path.glob("*.png"))) == 6
