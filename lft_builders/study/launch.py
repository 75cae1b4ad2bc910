"""Where a study runs from the command line: workers, a dask scheduler, resume, progress.

``mulft study FILE --out DIR`` takes these options (:func:`add_execution_arguments`):

* ``--workers N``: N local worker processes (a ``dask.distributed`` LocalCluster when dask is
  installed, else a process pool), started and closed by the command;
* ``--scheduler tcp://HOST:PORT``: the tasks go to a running dask scheduler and its workers;
* ``--resume``: every run writes its finished tasks to ``DIR.tasks/`` next to the output folder
  as they complete (keyed by the study and the task); ``--resume`` takes them from there instead
  of computing them again (without it, a new run starts from an empty folder). The folder is
  removed once the report has been written;
* ``--verbose``: log lines (Python :mod:`logging`, stderr) for every stage; ``--quiet``: nothing.
  Otherwise a progress bar shows when stderr is a terminal.

The report is the same whichever backend ran the tasks (see
:func:`lft_builders.study.runner.run_study`).
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

__all__ = ["add_execution_arguments", "progress_mode", "task_folder", "run_from_args"]


def add_execution_arguments(parser) -> None:
    """Add ``--workers``, ``--scheduler``, ``--resume`` and ``--verbose`` to a subcommand parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser (``--quiet`` is one of the common options).
    """
    g = parser.add_argument_group("execution")
    g.add_argument("--workers", type=int, metavar="N",
                   help="run the study's tasks on N local worker processes (dask LocalCluster, "
                   "or a process pool)")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                   help="run the tasks on a running dask scheduler")
    g.add_argument("--resume", action="store_true",
                   help="take the tasks an interrupted run finished from DIR.tasks/ instead of "
                   "computing them again")
    g.add_argument("--verbose", action="store_true", help="log lines for every stage (stderr)")


def progress_mode(args):
    """The :class:`mulft.execution.Progress` mode of a command: None, ``"log"`` or ``"auto"``.

    Parameters
    ----------
    args : argparse.Namespace
        With ``quiet`` and ``verbose``.
    """
    if getattr(args, "quiet", False):
        return None
    if getattr(args, "verbose", False):
        return "log" if not sys.stderr.isatty() else "auto"
    return "auto" if sys.stderr.isatty() else None


def _configure_logging(args) -> None:
    level = logging.WARNING
    if getattr(args, "verbose", False) and not getattr(args, "quiet", False):
        level = logging.INFO
    for name in ("mulft", "lft_builders"):
        lg = logging.getLogger(name)
        lg.setLevel(level)
        if level <= logging.INFO and not lg.handlers:
            h = logging.StreamHandler(sys.stderr)
            h.setFormatter(logging.Formatter("%(asctime)s %(name)s: %(message)s", "%H:%M:%S"))
            lg.addHandler(h)
            lg.propagate = False  # one line per message, whatever the root logger does


def task_folder(out) -> Path:
    """The checkpoint folder of an output folder: ``<DIR>.tasks`` next to it.

    Parameters
    ----------
    out : str or Path
        The report's output folder.
    """
    p = Path(out).resolve()
    return p.with_name(p.name + ".tasks")


def run_from_args(spec, args):
    """Run a study with the command's execution options; the report is written by the caller.

    Parameters
    ----------
    spec : StudySpec
        The validated study.
    args : argparse.Namespace
        ``out``, ``workers``, ``scheduler``, ``resume``, ``quiet``, ``verbose``.

    Returns
    -------
    (StudyResult, callable)
        The result, and ``landed(files)`` to call once the report is written: it removes the
        checkpoint folder and returns ``files``.
    """
    from lft_builders.study.runner import run_study
    from lft_builders.study.tasks import study_namespace
    from mulft.execution import TaskStore, executor_from

    _configure_logging(args)
    log = logging.getLogger("lft_builders.study")
    parts = ("nominal", "robust", "fuel_sweep", "mu")
    store = TaskStore(task_folder(args.out), study_namespace(spec, parts, True))
    if not getattr(args, "resume", False):
        store.clear()  # a fresh run never mixes in results of an earlier one
    elif len(store):
        log.info("resuming: %d finished task file(s) in %s", len(store), store.folder)
    workers, scheduler = getattr(args, "workers", None), getattr(args, "scheduler", None)
    with executor_from(workers=workers, scheduler=scheduler) as ex:
        where = scheduler or (f"{workers} local workers" if ex is not None else "serial")
        log.info("study %r: running on %s", spec.title or spec.case, where)
        res = run_study(spec, parts=parts, progress=progress_mode(args), executor=ex, store=store)

    def landed(files):
        store.clear()  # the report has landed: the checkpoints are no longer needed
        log.info("report written to %s", files["report"] if isinstance(files, dict) else files)
        return files

    return res, landed
