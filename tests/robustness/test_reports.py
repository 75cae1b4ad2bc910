"""Report folders: staged and swapped in whole, manifest last, never a mix of two runs.

The interrupted writes are real study reports (typical section) failing half-way: a full disk on the
third CSV and a Ctrl-C inside matplotlib's savefig. The previous report must be byte-for-byte intact,
no staging folder may be left, and the reader must refuse anything without a valid manifest.
"""

import errno
import json
import os
import subprocess
import sys

import matplotlib.figure
import pytest
from study_result import tiny_study_result

import lft_builders.study.report as report_module
from lft_builders.study.output import (
    MANIFEST,
    ReportFolderError,
    check_destination,
    load_report,
    read_manifest,
    staged_report,
)
from lft_builders.study.report import write_report


def snapshot(folder):
    """{relative name: bytes} of every file under ``folder``."""
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def siblings(folder):
    """Everything next to ``folder`` that belongs to it (staging / old copies)."""
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith(folder.name + "."))


@pytest.fixture(autouse=True)
def quick_png(request, monkeypatch):
    """PNG rendering is not under test here (except in the first test): write a stub file instead."""
    if request.node.name != "test_report_has_manifest_of_every_file":
        monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda self, path, **k: open(path, "wb").write(b"png"))


NEEDS_PNG = ("test_report_has_manifest_of_every_file", "test_ctrl_c_in_savefig_keeps_previous")


@pytest.fixture()
def result(request):
    """The study result to write: with the V-g plot where a PNG is under test, else without."""
    return tiny_study_result(request.node.name in NEEDS_PNG)


@pytest.fixture()
def previous(tmp_path, result):
    """A complete previous report in tmp_path/rep, as the folder holds it."""
    out = tmp_path / "rep"
    files = write_report(result, out)
    assert files["report"] == str(out / "report.json") and all(str(out) in p for p in files["csv"] + files["png"])
    return out, snapshot(out)


def test_report_has_manifest_of_every_file(previous):
    out, snap = previous
    man = read_manifest(out)
    assert man["kind"] == "study" and man["format"] == "mulft-report"
    assert {f["name"] for f in man["files"]} == set(snap) - {MANIFEST}
    assert {"report.json", "table1_speeds.csv", "vg_vf.png"} <= set(snap)
    assert load_report(out)["study"]["title"] == "tiny"
    assert siblings(out) == []


def test_disk_full_mid_report_keeps_previous(previous, result, monkeypatch):
    out, snap = previous

    def full_disk(path, *a, **k):
        if str(path).endswith("table2_q.csv"):
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return open(path, *a, **k)

    monkeypatch.setattr(report_module, "open", full_disk, raising=False)
    with pytest.raises(OSError, match="No space left"):
        write_report(result, out)
    assert snapshot(out) == snap  # byte for byte the previous report
    assert siblings(out) == []  # no staging folder, no half report anywhere
    read_manifest(out)


def test_ctrl_c_in_savefig_keeps_previous(previous, result, monkeypatch):
    out, snap = previous

    def interrupted(self, *a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_report(result, out)
    assert snapshot(out) == snap
    assert siblings(out) == []


def test_first_report_interrupted_leaves_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", lambda self, *a, **k: (_ for _ in ()).throw(KeyboardInterrupt))
    with pytest.raises(KeyboardInterrupt):
        write_report(tiny_study_result(), tmp_path / "rep")
    assert list(tmp_path.iterdir()) == []


def test_files_of_an_earlier_study_do_not_survive(tmp_path, result):
    out = tmp_path / "rep"
    with staged_report(out, kind="study") as stage:  # an earlier, bigger study
        for name in ("report.json", "fig9_fuel_sweep.csv", "mu_critical.png"):
            (stage.dir / name).write_text("{}")
    write_report(result, out)
    names = set(snapshot(out))
    assert "fig9_fuel_sweep.csv" not in names and "mu_critical.png" not in names
    read_manifest(out)


def test_non_report_folder_refused_unless_force(tmp_path, result):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    with pytest.raises(ReportFolderError, match=r"not empty and holds no mulft report.*--force"):
        write_report(result, out)
    assert (out / "notes.txt").read_text() == "my notes"
    write_report(result, out, force=True)
    assert not (out / "notes.txt").exists()
    read_manifest(out)


def test_own_files_added_to_a_previous_report_are_not_deleted(previous, result):
    out, _ = previous
    (out / "my_notes.txt").write_text("keep me")
    with pytest.raises(ReportFolderError, match=r"also holds \['my_notes.txt'\].*--force"):
        write_report(result, out)
    assert (out / "my_notes.txt").read_text() == "keep me"


def test_report_of_an_older_version_needs_force(tmp_path, result):
    out = tmp_path / "rep"
    out.mkdir()
    (out / "report.json").write_text("{}")
    (out / "fig9_fuel_sweep.csv").write_text("old")
    with pytest.raises(ReportFolderError, match="older mulft has no manifest.*--force"):
        write_report(result, out)
    write_report(result, out, force=True)
    assert "fig9_fuel_sweep.csv" not in snapshot(out)


def test_empty_folder_is_accepted(tmp_path):
    (tmp_path / "rep").mkdir()
    with staged_report(tmp_path / "rep", kind="test") as stage:
        (stage.dir / "a.txt").write_text("a")
    assert sorted(snapshot(tmp_path / "rep")) == ["a.txt", MANIFEST]


@pytest.mark.parametrize("tamper, words", [
    (lambda d: (d / MANIFEST).unlink(), "no manifest.json"),
    (lambda d: (d / "extra.png").write_text("x"), "extra.png"),
    (lambda d: (d / "a.txt").write_text("changed"), "SHA-256 differs"),
    (lambda d: (d / "a.txt").unlink(), "missing"),
    (lambda d: (d / MANIFEST).write_text("{not json"), "not a valid mulft manifest"),
])
def test_reader_refuses_incomplete_or_mixed(tmp_path, tamper, words):
    out = tmp_path / "rep"
    with staged_report(out, kind="test") as stage:
        (stage.dir / "a.txt").write_text("a")
        (stage.dir / "report.json").write_text("{}")
    tamper(out)
    with pytest.raises(ReportFolderError, match=words):
        load_report(out)


def test_destination_checked(tmp_path, monkeypatch):
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(ReportFolderError, match="afile: is a file"):
        check_destination(f)
    with pytest.raises(ReportFolderError, match="afile is a file, not a folder"):
        check_destination(f / "sub")
    with pytest.raises(ReportFolderError, match="give an output folder"):
        check_destination("")
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ReportFolderError, match="refusing to replace"):
        check_destination(".", force=True)
    monkeypatch.setattr(os, "access", lambda *a, **k: False)
    with pytest.raises(ReportFolderError, match="is not writable"):
        check_destination(tmp_path / "new")


def test_stale_staging_of_a_killed_run_is_removed(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f"rep.staging-{int(dead.stdout)}"
    stale.mkdir()
    (stale / "report.json").write_text("{}")
    with staged_report(tmp_path / "rep", kind="test") as stage:
        (stage.dir / "a.txt").write_text("a")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


def test_report_set_aside_by_a_killed_swap_is_restored(previous):
    out, snap = previous
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    os.rename(out, out.parent / f"rep.old-{int(dead.stdout)}")  # killed between the two renames
    with pytest.raises(ReportFolderError, match="no such folder"):
        read_manifest(out)
    check_destination(out)
    with pytest.raises(KeyboardInterrupt):  # the next run, interrupted too, still gets it back
        with staged_report(out, kind="study"):
            raise KeyboardInterrupt
    assert snapshot(out) == snap and siblings(out) == []


def test_final_paths_and_manifest_content(tmp_path):
    with staged_report(tmp_path / "rep", kind="test") as stage:
        p = stage.dir / "sub" / "b.json"
        p.parent.mkdir()
        p.write_text(json.dumps([1]))
        files = stage.final({"report": str(p), "png": [str(p)], "n": 3})
    assert files == {"report": str(tmp_path / "rep" / "sub" / "b.json"), "png": [str(tmp_path / "rep" / "sub" / "b.json")],
                     "n": 3}
    assert load_report(tmp_path / "rep", "sub/b.json") == [1]
    with pytest.raises(ReportFolderError, match="has no report.json"):
        load_report(tmp_path / "rep")


def test_symlinked_out_keeps_the_link(tmp_path):
    real = tmp_path / "real"
    with staged_report(real, kind="test") as stage:
        (stage.dir / "a.txt").write_text("1")
    (tmp_path / "link").symlink_to(real)
    with staged_report(tmp_path / "link", kind="test") as stage:
        (stage.dir / "a.txt").write_text("2")
    assert (tmp_path / "link").is_symlink() and (real / "a.txt").read_text() == "2"
    read_manifest(tmp_path / "link")
