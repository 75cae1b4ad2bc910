"""The mulft command line: every subcommand, --json schemas, bad input -> exit code 2.

Numbers are compared with independent references: the Hodges & Pierce textbook flutter point
(U_f = 2.170 b w_theta, w_f = 0.644 w_theta, R.T. Jones' C(k)) and NASTRAN's BAH F06 (394 m/s).
"""

import json
from pathlib import Path

import pytest

import mulft
from lft_builders.cli import main
from lft_builders.cli_model import parse_uncertain

ROOT = Path(__file__).resolve().parents[2]
TS_TOML = ROOT / "tests" / "data" / "studies" / "typical_section.toml"
VF = 2.170 * 50.0  # m/s
A0 = 340.294  # ISA sea-level speed of sound [m/s]
FLUTTER_POINT_KEYS = {
    "kind": str,
    "mode": int,
    "mode_name": str,
    "speed_mps": float,
    "eas_mps": float,
    "q_pa": float,
    "rho_kgm3": float,
    "frequency_hz": float,
    "k": float,
    "method": str,
}


def run_json(capsys, *argv):
    code = main([*argv, "--json"])
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def run_error(capsys, *argv):
    code = main(list(argv))
    err = capsys.readouterr().err
    assert code == 2
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    return err


def check_types(d, schema):
    for k, t in schema.items():
        assert k in d, k
        assert isinstance(d[k], t) or (t is float and isinstance(d[k], int)), (k, d[k])


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert mulft.__version__ in capsys.readouterr().out


def test_help_without_command(capsys):
    assert main([]) == 2  # a usage error (argparse convention), after printing the help
    cap = capsys.readouterr()
    for cmd in ("cases", "flutter", "margin", "study", "demo", "exit codes"):
        assert cmd in cap.out
    assert "no command" in cap.err


def test_demo_json_matches_textbook(capsys):
    out = run_json(capsys, "demo")
    for name, m in out["methods"].items():
        assert abs(m["speed_ratio"] / 2.170 - 1) < 3e-3, name
        assert abs(m["frequency_ratio"] / 0.644 - 1) < 3e-3, name


def test_unknown_command_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as e:
        main(["nosuchcommand"])
    assert e.value.code == 2


# ------------------------------------------------------------------------------ cases


def test_cases_json_schema(capsys):
    out = run_json(capsys, "cases")
    names = [c["name"] for c in out["cases"]]
    assert names == ["typical-section", "goland", "bah", "heavy-store", "launcher", "flying-wing", "transonic-wing"]
    for c in out["cases"]:
        check_types(c, {"name": str, "description": str, "options": list})
    main(["cases"])
    assert "heavy-store" in capsys.readouterr().out


# ------------------------------------------------------------------------------ flutter


@pytest.mark.parametrize("method", ["p", "pk", "k"])
def test_flutter_typical_section_textbook(capsys, method):
    out = run_json(capsys, "flutter", "typical-section", "--method", method, "--mach", "0.3")
    check_types(
        out,
        {
            "case": str,
            "method": str,
            "sweep": str,
            "flutter_points": list,
            "divergence_points": list,
            "unstable_at_start": list,
            "reference": dict,
        },
    )
    fp = out["flutter_points"][0]
    check_types(fp, FLUTTER_POINT_KEYS)
    assert fp["speed_mps"] == pytest.approx(VF, rel=3e-3)
    assert fp["frequency_hz"] * 2 * 3.141592653589793 == pytest.approx(0.644 * 50, rel=3e-3)


def test_flutter_matched_mach_sweep(capsys):
    out = run_json(capsys, "flutter", "typical-section", "--method", "pk")
    assert "matched" in out["sweep"]
    assert out["flutter_points"][0]["mach"] == pytest.approx(VF / A0, rel=3e-3)
    text_code = main(["flutter", "typical-section", "--method", "p", "--quiet"])
    assert text_code == 0 and "TAS m/s" in capsys.readouterr().out


def test_flutter_bah_matches_nastran(capsys):
    out = run_json(capsys, "flutter", "bah", "--method", "pk")
    fp = out["flutter_points"][0]
    assert fp["speed_mps"] == pytest.approx(394.0, rel=5e-3)  # NASTRAN F06, mode 4
    assert fp["frequency_hz"] == pytest.approx(3.18, rel=5e-3)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["flutter", "nosuch"], "unknown case 'nosuch'"),
        (["flutter", "typical-section", "--mach", "1.5"], "--mach"),
        (["flutter", "typical-section", "--mach", "0.9"], "outside the table's Mach range"),
        (["flutter", "goland", "--fuel", "1000"], "--fuel applies to the heavy-store case only"),
        (["flutter", "heavy-store", "--fuel", "3000"], "fuel_lb_per_tank must be within"),
        (["margin", "nosuch"], "unknown case"),
        (["margin", "typical-section", "--uncertain", "mass=abc"], "bad value for mass"),
        (["margin", "typical-section", "--uncertain", "colour=3"], "unknown parameter 'colour'"),
        (["margin", "typical-section", "--uncertain", "fuel=200"], "heavy-store case only"),
        (["margin", "bah", "--param", "mach"], "no Mach axis"),
        (["study", "/nonexistent/study.toml", "--out", "x"], "study file not found"),
    ],
)
def test_bad_input_exit_code_2(capsys, argv, words):
    err = run_error(capsys, *argv)
    assert words in err


def test_bad_method_is_usage_error(capsys):
    with pytest.raises(SystemExit) as e:
        main(["flutter", "typical-section", "--method", "x"])
    assert e.value.code == 2


# ------------------------------------------------------------------------------ margin


def test_parse_uncertain():
    assert parse_uncertain("mass=5,damping=0.03,stiffness=10%") == {
        "mass": 5.0,
        "damping": (0.0, 0.03),
        "stiffness": 10.0,
    }
    assert parse_uncertain(None) == {}
    with pytest.raises(ValueError, match="damping"):
        parse_uncertain("damping=0.03:0.01")


def test_margin_mach_nominal_and_robust(capsys):
    out = run_json(
        capsys,
        "margin",
        "typical-section",
        "--param",
        "mach",
        "--uncertain",
        "mass=5,damping=0.03,stiffness=10",
    )
    check_types(out, {"case": str, "param": str, "lft": dict, "nominal": dict, "robust": dict, "notes": list})
    pt = out["nominal"]["point"]
    check_types(
        pt,
        {
            "value": float,
            "mach": float,
            "tas_mps": float,
            "keas": float,
            "q_pa": float,
            "frequency_hz": float,
            "verified": bool,
            "mode": str,
        },
    )
    assert pt["value"] == pytest.approx(VF / A0, rel=3e-3) and pt["verified"]
    lo, hi = out["robust"]["lowest"], out["robust"]["highest"]
    for r in (lo, hi):
        check_types(
            r,
            {
                "side": str,
                "worst_case": dict,
                "point": dict,
                "p_method": dict,
                "p_method_agrees": bool,
                "certified": bool,
            },
        )
        assert r["p_method_agrees"]
    assert lo["point"]["value"] < pt["value"] < hi["point"]["value"]
    assert lo["worst_case"] == {"mass": 5.0, "damping": 0.0, "stiffness": -10.0}


def test_margin_q_matches_textbook(capsys):
    out = run_json(capsys, "margin", "typical-section", "--param", "q", "--mach", "0.3")
    assert out["robust"] is None
    assert out["nominal"]["point"]["value"] == pytest.approx(0.5 * 1.225 * VF**2, rel=6e-3)
    assert main(["margin", "typical-section", "--param", "q", "--mach", "0.3"]) == 0
    assert "nominal flutter: q" in capsys.readouterr().out


# ------------------------------------------------------------------------------ study


def test_study_writes_report(capsys, tmp_path):
    out = run_json(capsys, "study", str(TS_TOML), "--out", str(tmp_path / "rep"))
    check_types(out, {"report": dict, "table3": list, "checks": list, "ok": bool, "timings_s": dict})
    assert out["ok"] is True
    assert Path(out["report"]["report"]).is_file()
    names = {Path(p).name for p in out["report"]["csv"] + out["report"]["png"]}
    assert {
        "table3.csv",
        "table1_speeds.csv",
        "table2_q.csv",
        "table2_mach.csv",
        "vg_vf.png",
        "table3.png",
    } <= names
    rep = json.loads((tmp_path / "rep" / "report.json").read_text())
    for k in ("study", "nominal", "robust", "table3", "checks", "timings_s", "mulft_version"):
        assert k in rep
    for c in out["table3"]:
        check_types(
            c,
            {
                "state": str,
                "side": str,
                "mach_flutter": float,
                "p_method_agrees": bool,
                "contains_nominal": bool,
                "damping_perturbation_g": float,
                "stiffness_perturbation_percent": float,
            },
        )


def test_study_text_summary(capsys, tmp_path):
    assert main(["study", str(TS_TOML), "--out", str(tmp_path), "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "Table 3" in text and "confirmed" in text and "report written" in text


@pytest.mark.parametrize(
    "body, words",
    [
        ('[study]\ncase = "typical-section"\ncolour = 3\n', "[study]: unknown key(s) ['colour']"),
        ('[study]\ncase = "typical-section"\naltitude = "10 furlong"\n', "unknown unit 'furlong'"),
        ('[study]\ncase = "typical-section"\n[robust]\nstiffness = "90 %"\n', "[robust] stiffness: 90 %"),
        ('[study]\ncase = "heavy-store"\n[robust]\nfuel = "9000 lb"\n', "[robust] fuel"),
        ("[study\n", "not valid TOML"),
    ],
)
def test_study_bad_toml(capsys, tmp_path, body, words):
    f = tmp_path / "bad.toml"
    f.write_text(body)
    err = run_error(capsys, "study", str(f), "--out", str(tmp_path / "out"))
    assert words in err and "bad.toml" in err
    assert not (tmp_path / "out").exists()  # nothing computed, nothing written
