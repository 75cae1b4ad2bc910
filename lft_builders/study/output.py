"""Report folders: staged, checksummed and swapped in whole, never a mix of two runs.

Every command that writes a report folder (``mulft study``, ``optimise``, ``envelope``, the gust and
transonic studies) writes it through :func:`staged_report`:

1. :func:`check_destination` refuses, before anything is computed, an ``--out`` that is a file,
   lies under a file, is not writable, or is a non-empty folder that is not a previous mulft report
   (unless ``force``);
2. the files are written into a sibling staging folder ``<DIR>.staging-<pid>`` (same file system,
   so the final rename is cheap and cannot half-copy);
3. ``manifest.json`` (every file's name, size and SHA-256) is written last;
4. the staging folder is renamed to ``DIR``; a previous report is first renamed aside to
   ``<DIR>.old-<pid>`` and deleted once the new one is in place.

An error or ``KeyboardInterrupt`` while writing deletes the staging folder and leaves ``DIR`` as
it was. At every moment ``DIR`` is the complete old report, the complete new one, or (for the
instant between the two renames) absent with the old report beside it; the next write to ``DIR``
puts such a set-aside report back and deletes staging folders left by killed runs.
:func:`read_manifest` and :func:`load_report` refuse a folder without a valid manifest, with a file
missing, changed or not listed.

Examples
--------
>>> import json, tempfile
>>> from pathlib import Path
>>> base = Path(tempfile.mkdtemp())
>>> with staged_report(base / "rep", kind="example") as stage:
...     _ = (stage.dir / "report.json").write_text(json.dumps({"ok": True}))
>>> load_report(base / "rep")
{'ok': True}
>>> sorted(f["name"] for f in read_manifest(base / "rep")["files"])
['report.json']
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

__all__ = ["MANIFEST", "ReportFolderError", "ReportStage", "check_destination", "staged_report",
           "read_manifest", "load_report", "is_report_folder", "add_force_argument"]

MANIFEST = "manifest.json"
"""File name of the manifest, written last into every report folder."""

_FORMAT = "mulft-report"


class ReportFolderError(ValueError):
    """An output folder that cannot be written, or a report folder that is incomplete or mixed."""


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _files(folder: Path) -> list[str]:
    """Relative POSIX names of the regular files under ``folder`` (sorted)."""
    return sorted(p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file())


def read_manifest(folder) -> dict:
    """The manifest of a report folder, after checking every file against it.

    Parameters
    ----------
    folder : str or path-like
        A report folder written by :func:`staged_report`.

    Returns
    -------
    dict
        ``{"format", "kind", "mulft_version", "created_utc", "files": [{"name", "bytes", "sha256"}]}``.

    Raises
    ------
    ReportFolderError
        No folder, no or unreadable manifest, or a file missing, changed or not listed (a mixed
        or incomplete folder).
    """
    folder = Path(folder)
    mp = folder / MANIFEST
    if not folder.is_dir():
        raise ReportFolderError(f"{folder}: not a report folder (no such folder)")
    if not mp.is_file():
        raise ReportFolderError(f"{folder}: no {MANIFEST}: not a complete mulft report (or an old one)")
    try:
        man = json.loads(mp.read_text(encoding="utf-8"))
        listed = {f["name"]: f for f in man["files"]}
        if man.get("format") != _FORMAT:
            raise KeyError("format")
    except (ValueError, KeyError, TypeError) as exc:
        raise ReportFolderError(f"{mp}: not a valid mulft manifest ({type(exc).__name__}: {exc})") from None
    present = set(_files(folder)) - {MANIFEST}
    extra, missing = sorted(present - set(listed)), sorted(set(listed) - present)
    if missing:
        raise ReportFolderError(f"{folder}: file(s) {missing} listed in {MANIFEST} are missing")
    if extra:
        raise ReportFolderError(f"{folder}: file(s) {extra} are not part of the report in {MANIFEST} "
                                "(mixed with another run?)")
    for name, f in listed.items():
        if _sha256(folder / name) != f.get("sha256"):
            raise ReportFolderError(f"{folder / name}: changed since the report was written (SHA-256 differs)")
    return man


def is_report_folder(folder) -> bool:
    """Whether ``folder`` holds a mulft report with a manifest (of any content check).

    Parameters
    ----------
    folder : str or path-like
        The folder to look at.

    Returns
    -------
    bool
        True when ``folder/manifest.json`` is a mulft manifest (the files are not re-hashed).
    """
    mp = Path(folder) / MANIFEST
    try:
        return json.loads(mp.read_text(encoding="utf-8")).get("format") == _FORMAT
    except (OSError, ValueError, AttributeError):
        return False


def load_report(folder, name: str = "report.json"):
    """A JSON file of a verified report folder (:func:`read_manifest` first).

    Parameters
    ----------
    folder : str or path-like
        The report folder.
    name : str
        The JSON file inside it (``report.json``; the optimisation report: ``optimisation.json``).

    Returns
    -------
    object
        The parsed JSON.

    Raises
    ------
    ReportFolderError
        An invalid folder (see :func:`read_manifest`) or ``name`` not in it.
    """
    man = read_manifest(folder)
    if name not in {f["name"] for f in man["files"]}:
        raise ReportFolderError(f"{folder}: the report has no {name}")
    return json.loads((Path(folder) / name).read_text(encoding="utf-8"))


def _guard(out: Path) -> None:
    """Folders never replaced, even with force: the root, the home folder, the working folder
    and its ancestors."""
    r = out.resolve()
    cwd = Path.cwd().resolve()
    try:
        home = Path.home().resolve()
    except (RuntimeError, KeyError):  # no home folder known
        home = None
    if r == Path(r.anchor) or r == home or r == cwd or r in cwd.parents:
        raise ReportFolderError(f"--out {out}: refusing to replace {r} (the root, home or working folder)")


def check_destination(out_dir, *, force: bool = False, keep=()) -> Path:
    """Check that a report can be written to ``out_dir`` (before any computation).

    Parameters
    ----------
    out_dir : str or path-like
        The output folder (it need not exist; missing parents are created when writing).
    force : bool
        Accept a non-empty folder that is not a previous mulft report (its content is replaced).
    keep : sequence of path-like
        Files that must survive (the study's input files): refused, even with ``force``, when they
        lie inside ``out_dir``.

    Returns
    -------
    Path
        ``out_dir`` as a path (a symbolic link: the folder it points to).

    Raises
    ------
    ReportFolderError
        ``out_dir`` (or a parent) is a file, the nearest existing parent is not writable, or
        (unless ``force``) ``out_dir`` is a non-empty folder without a mulft manifest, or a previous
        report holding files its manifest does not list (they would be deleted).
    """
    if out_dir is None or str(out_dir).strip() == "":
        raise ReportFolderError("--out: give an output folder")
    out = Path(out_dir)
    if out.is_symlink():  # replace the folder it points to, keep the link
        out = out.resolve()
    if out.exists() and not out.is_dir():
        raise ReportFolderError(f"--out {out}: is a file, not a folder")
    if out.is_dir():
        _guard(out)
        r = out.resolve()
        for k in keep:
            if r in Path(k).resolve().parents:
                raise ReportFolderError(f"--out {out}: holds the input file {k}; write the report elsewhere")
    parent = out.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ReportFolderError(f"--out {out}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ReportFolderError(f"--out {out}: folder {parent} is not writable")
    try:  # the real test: can a sibling (the staging folder) be created?
        probe = parent / f".mulft-probe-{os.getpid()}"
        probe.mkdir()
        probe.rmdir()
    except OSError as exc:
        raise ReportFolderError(f"--out {out}: cannot write in {parent} ({exc.strerror or exc})") from None
    if out.is_dir() and any(out.iterdir()) and not force:
        if not is_report_folder(out):
            old = " (a report of an older mulft has no manifest)" if (out / "report.json").is_file() else ""
            raise ReportFolderError(f"--out {out}: folder is not empty and holds no mulft report "
                                    f"({MANIFEST}){old}; choose another folder or pass --force to replace "
                                    "its content")
        try:
            listed = {f["name"] for f in json.loads((out / MANIFEST).read_text(encoding="utf-8"))["files"]}
        except (ValueError, KeyError, TypeError):
            raise ReportFolderError(f"--out {out}: {MANIFEST} is damaged; pass --force to replace the folder") from None
        foreign = sorted(set(_files(out)) - listed - {MANIFEST})
        if foreign:
            raise ReportFolderError(f"--out {out}: the previous report folder also holds {foreign[:5]}, which "
                                    "are not part of it; move them or pass --force to replace the folder")
    return out


@dataclass
class ReportStage:
    """The staging folder of a report being written (see :func:`staged_report`).

    Attributes
    ----------
    dir : Path
        Where to write the files now (``<out>.staging-<pid>``).
    out : Path
        Where the report lands when the ``with`` block ends without an error.
    """

    dir: Path
    out: Path

    def final(self, obj):
        """``obj`` with every path string under :attr:`dir` re-pointed at :attr:`out`.

        Parameters
        ----------
        obj : str, Path, list, tuple or dict
            Paths (nested in lists and dicts) as written into the staging folder.

        Returns
        -------
        object
            The same structure, paths as they are after the swap (strings).
        """
        if isinstance(obj, dict):
            return {k: self.final(v) for k, v in obj.items()}
        if isinstance(obj, (list, tuple)):
            return [self.final(v) for v in obj]
        if isinstance(obj, (str, Path)):
            s, d = str(obj), str(self.dir)
            if s == d or s.startswith(d + os.sep):
                return str(self.out) + s[len(d):]
        return obj


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError):
        return True
    return True


def _remove_stale(out: Path) -> None:
    """Clean up after a process killed while writing ``out`` (its pid no longer running): delete
    its staging folder; put its set-aside previous report back when ``out`` is missing."""
    for p in sorted(out.parent.glob(f"{out.name}.*-*")):
        head, _, pid = p.name.rpartition("-")
        if head in (f"{out.name}.staging", f"{out.name}.old") and pid.isdigit() and p.is_dir():
            if int(pid) != os.getpid() and not _alive(int(pid)):
                if head.endswith(".old") and not out.exists():
                    os.rename(p, out)  # killed between the two renames of the swap
                else:
                    shutil.rmtree(p, ignore_errors=True)


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _write_manifest(stage: Path, kind: str) -> None:
    import mulft

    names = [n for n in _files(stage) if n != MANIFEST]
    for n in names:  # on disk before the manifest vouches for them
        _fsync(stage / n)
    files = [{"name": n, "bytes": (stage / n).stat().st_size, "sha256": _sha256(stage / n)} for n in names]
    man = {"format": _FORMAT, "kind": kind, "mulft_version": mulft.__version__,
           "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "files": files}
    tmp = stage / (MANIFEST + ".part")
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(man, fh, indent=1)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, stage / MANIFEST)


def _swap(stage: Path, out: Path) -> None:
    old = out.parent / f"{out.name}.old-{os.getpid()}"
    if out.exists():
        os.rename(out, old)
        try:
            os.rename(stage, out)
        except BaseException:
            os.rename(old, out)  # put the previous report back
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(stage, out)


@contextmanager
def staged_report(out_dir, *, kind: str, force: bool = False):
    """Write a report folder atomically: stage, write the manifest last, swap in whole.

    Parameters
    ----------
    out_dir : str or path-like
        The report folder (checked with :func:`check_destination`).
    kind : str
        What wrote it (``"study"``, ``"optimisation"``, ``"envelope"``, ``"gust"``, ``"transonic"``),
        recorded in the manifest.
    force : bool
        Replace a non-empty folder that is not a previous mulft report.

    Yields
    ------
    ReportStage
        Write the files into ``stage.dir``; ``stage.final(paths)`` gives their final names.

    Raises
    ------
    ReportFolderError
        A bad destination (before the block runs).
    """
    out = check_destination(out_dir, force=force)
    out.absolute().parent.mkdir(parents=True, exist_ok=True)
    _remove_stale(out)
    stage_dir = out.parent / f"{out.name}.staging-{os.getpid()}"
    if stage_dir.exists():
        shutil.rmtree(stage_dir)
    stage_dir.mkdir()
    try:
        yield ReportStage(stage_dir, out)
        _write_manifest(stage_dir, kind)
        _swap(stage_dir, out)
    except BaseException:
        shutil.rmtree(stage_dir, ignore_errors=True)
        raise


def add_force_argument(parser) -> None:
    """Add ``--force`` (replace a non-empty ``--out`` that is not a mulft report) to a subcommand.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("--force", action="store_true",
                        help="write into a non-empty --out folder that is not a previous mulft report "
                             "(its content is replaced)")
