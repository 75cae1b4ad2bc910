"""Exit codes (0 ok, 1 checks failed, 2 bad input, 3 computation failed, 130 interrupted), the --out
folder checked before computing, and the summary printed even when the report cannot be written.

The study computation is replaced by a small real result (typical section) so that every case runs
in milliseconds; a replaced computation that must not run fails the test when called.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from study_result import tiny_study_result

import lft_builders.study.report as report_module
import lft_builders.study.runner as runner
from lft_builders.cli import main
from lft_builders.study.output import read_manifest
from lft_builders.study.values import StudyFileError

ROOT = Path(__file__).resolve().parents[2]
TS_TOML = str(ROOT / "tests" / "data" / "studies" / "typical_section.toml")


def one_line_error(capsys, code, argv):
    assert main(argv) == code
    cap = capsys.readouterr()
    assert "Traceback" not in cap.err and len(cap.err.strip().splitlines()) == 1, cap.err
    return cap


@pytest.fixture()
def study(monkeypatch):
    """Replace the computation; ``calls`` counts it, ``result`` / ``error`` decide what it does."""
    state = {"calls": 0, "result": tiny_study_result(plot=False), "error": None}

    def fake_run_study(spec, **kw):
        state["calls"] += 1
        if state["error"] is not None:
            raise state["error"]
        return state["result"]

    monkeypatch.setattr(runner, "run_study", fake_run_study)
    monkeypatch.setattr(report_module, "_table3_png", lambda *a: None)
    import matplotlib.figure

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda self, path, **k: open(path, "wb").write(b"png"))
    return state


def test_bare_mulft_is_a_usage_error(capsys):
    assert main([]) == 2
    cap = capsys.readouterr()
    assert "usage: mulft" in cap.out and "exit codes:" in cap.out and "no command given" in cap.err


def test_exit_codes_documented_in_help(capsys):
    for argv in (["--help"], ["study", "--help"], ["optimise", "--help"], ["envelope", "--help"]):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 0
        out = capsys.readouterr().out
        for line in ("0    success", "1    finished", "2    bad input", "3    the computation failed", "130  interrupted"):
            assert line in out, (argv, line)


def test_ok_study_exits_0_with_manifest(study, capsys, tmp_path):
    assert main(["study", TS_TOML, "--out", str(tmp_path / "rep")]) == 0
    assert "report written to" in capsys.readouterr().out
    read_manifest(tmp_path / "rep")


def test_failed_checks_exit_1_report_written(study, capsys, tmp_path, monkeypatch):
    monkeypatch.setattr(runner.StudyResult, "ok", property(lambda self: False))
    assert main(["study", TS_TOML, "--out", str(tmp_path / "rep"), "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["ok"] is False and out["report"]["report"] == str(tmp_path / "rep" / "report.json")
    read_manifest(tmp_path / "rep")


@pytest.mark.parametrize("error, code, words", [
    (np.linalg.LinAlgError("Singular matrix"), 3, "computation failed: study failed: LinAlgError: Singular matrix"),
    (RuntimeError("IPM stalled"), 3, "computation failed: study failed: RuntimeError: IPM stalled"),
    (ValueError("no crossing in range"), 3, "computation failed: study failed: ValueError: no crossing"),
    (StudyFileError("x.toml: [model] mach_range: Mach 0.95 is outside"), 2, "error: x.toml: [model] mach_range"),
    (ImportError("the doublet-lattice GAF source needs the optional package 'panelaero'"), 2, "error: the doublet"),
])
def test_failed_computation_exit_codes(study, capsys, tmp_path, error, code, words):
    study["error"] = error
    cap = one_line_error(capsys, code, ["study", TS_TOML, "--out", str(tmp_path / "rep")])
    assert words in cap.err
    assert not (tmp_path / "rep").exists()


def test_ctrl_c_exits_130(study, capsys, tmp_path):
    study["error"] = KeyboardInterrupt()
    cap = one_line_error(capsys, 130, ["study", TS_TOML, "--out", str(tmp_path / "rep")])
    assert "interrupted" in cap.err


@pytest.mark.parametrize("make, words", [
    (lambda p: p.write_text("x") and p, "is a file, not a folder"),
    (lambda p: p.write_text("x") and p / "sub", "is a file, not a folder"),
    (lambda p: (p.mkdir(), (p / "thesis.tex").write_text("x")) and p, "holds no mulft report"),
])
def test_bad_out_refused_before_computing(study, capsys, tmp_path, make, words):
    out = make(tmp_path / "dest")
    cap = one_line_error(capsys, 2, ["study", TS_TOML, "--out", str(out)])
    assert words in cap.err and study["calls"] == 0


def test_force_never_deletes_the_study_file(study, capsys, tmp_path):
    f = tmp_path / "work" / "study.toml"
    f.parent.mkdir()
    f.write_text(Path(TS_TOML).read_text())
    cap = one_line_error(capsys, 2, ["study", str(f), "--out", str(f.parent), "--force"])
    assert "holds the input file" in cap.err and f.is_file() and study["calls"] == 0


def test_force_replaces_a_non_report_folder(study, capsys, tmp_path):
    out = tmp_path / "dest"
    out.mkdir()
    (out / "old.txt").write_text("x")
    assert main(["study", TS_TOML, "--out", str(out), "--force", "--quiet"]) == 0
    assert not (out / "old.txt").exists() and read_manifest(out)


def test_summary_printed_when_the_report_cannot_be_written(study, capsys, tmp_path, monkeypatch):
    def disk_full(*a, **k):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(report_module, "write_report", disk_full)
    cap = one_line_error(capsys, 3, ["study", TS_TOML, "--out", str(tmp_path / "rep")])
    assert "Nominal comparison" in cap.out and "report NOT written" in cap.out  # the numbers are not lost
    assert "writing the report failed" in cap.err and "No space left" in cap.err
    assert main(["study", TS_TOML, "--out", str(tmp_path / "rep"), "--json"]) == 3
    payload = json.loads(capsys.readouterr().out)
    assert payload["report"] is None and payload["ok"] is True


@pytest.mark.parametrize("argv", [
    ["optimise", str(ROOT / "examples" / "hale_flutter.toml")],
    ["envelope", str(ROOT / "examples" / "flying_wing_envelope.toml")],
    ["study", str(ROOT / "examples" / "launcher_gust.toml")],
    ["study", str(ROOT / "examples" / "transonic_wing.toml")],
])
def test_every_report_command_checks_out_first(capsys, tmp_path, argv):
    f = tmp_path / "afile"
    f.write_text("x")
    cap = one_line_error(capsys, 2, [*argv, "--out", str(f)])
    assert "is a file, not a folder" in cap.err


@pytest.mark.parametrize("argv, words", [
    (["--uncertain", "mass=5", "--uncertain", "mass=10"], "--uncertain: mass given twice"),
    (["--uncertain", "mass=5,mass=10"], "--uncertain: mass given twice"),
    (["--uncertain", "stiffness=99"], "--uncertain: stiffness=99 is out of range (0, 50] %"),
    (["--uncertain", "damping=-1:0"], "--uncertain: damping=-1:0 is out of range [-0.1, 0.5]"),
    (["--uncertain", "mass=inf"], "--uncertain: bad value for mass"),
])
def test_margin_uncertain_refused(capsys, argv, words):
    cap = one_line_error(capsys, 2, ["margin", "typical-section", *argv])
    assert words in cap.err


def test_margin_uncertain_repeated_options_combine():
    from lft_builders.cli_model import parse_uncertain

    assert parse_uncertain(["mass=5", "damping=0:0.02"]) == {"mass": 5.0, "damping": (0.0, 0.02)}


def test_ctrl_c_while_writing_prints_summary_and_exits_130(study, capsys, tmp_path, monkeypatch):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(report_module, "write_report", interrupted)
    assert main(["study", TS_TOML, "--out", str(tmp_path / "rep")]) == 130
    cap = capsys.readouterr()
    assert "Nominal comparison" in cap.out and "report NOT written: KeyboardInterrupt" in cap.out
    assert "interrupted" in cap.err and not (tmp_path / "rep").exists()
