"""`mulft envelope FILE.toml --out DIR`: outputs, JSON, errors naming file and key."""

import json

import pytest

from lft_builders.cli import main

SMALL = """
title = "small"
[case]
name = "flying-wing"
n_elastic = 3
[envelope]
vd_eas_mps = 150.0
md_mach = 0.6
altitude_min_m = 0.0
altitude_max_m = 6000.0
[solution]
altitudes_m = [0.0, 6000.0]
machs = [0.5]
eas_min_mps = 80.0
eas_max_mps = 240.0
eas_step_mps = 10.0
[mass_cases]
cases = ["M4"]
"""


def test_envelope_command_writes_report(tmp_path, capsys):
    f = tmp_path / "env.toml"
    f.write_text(SMALL)
    out = tmp_path / "out"
    assert main(["envelope", str(f), "--out", str(out), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert [r["case"] for r in d["table"]] == ["M4"]
    assert all(r["verdict"] in ("PASS", "FAIL") for r in d["table"])
    assert any(c["bff"] for c in d["cases"])
    for name in ("report.json", "margins.csv", "table.csv", "clearance.png"):
        assert (out / name).stat().st_size > 0
    assert main(["envelope", str(f)]) == 0
    assert "min margin" in capsys.readouterr().out


@pytest.mark.parametrize("text, msg", [
    (SMALL.replace("[solution]", "[solution]\nbogus = 1"), "bogus"),
    (SMALL.replace('name = "flying-wing"', 'name = "nope"'), "nope"),
    (SMALL.replace("md_mach = 0.6", "md_mach = -1.0"), "md_mach"),
    ("[case]\nname = 'goland'\n", "envelope"),
])
def test_envelope_command_errors(tmp_path, capsys, text, msg):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    assert main(["envelope", str(f)]) == 2
    err = capsys.readouterr().err
    assert msg in err and "mulft envelope: error" in err
