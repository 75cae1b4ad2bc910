"""Exit codes of the ``mulft`` command line and the errors behind them.

=====  =====================================================================================
code   meaning
=====  =====================================================================================
0      success (and every check of the run passed)
1      the run finished and its report was written, but its own checks failed
       (``mulft study``: a robust worst case not confirmed by the p-method or a robust range
       not containing its nominal, ``"ok": false``; ``mulft optimise``: its checks)
2      bad input or usage: unknown command or option, no command, bad study file, key or value,
       missing file, unusable ``--out`` folder (nothing is computed), a missing optional package
3      the computation failed, or the report could not be written after computing (the summary
       is still printed)
130    interrupted (Ctrl-C); a previous report in ``--out`` is left intact
=====  =====================================================================================

Commands wrap their computation in :func:`computing`: any error there that is not an input error
becomes a :class:`ComputationError` (exit code 3), so a ``ValueError`` deep in a solver is not
reported as bad input.

Examples
--------
>>> exit_code(ValueError("bad key"))
2
>>> exit_code(ComputationError("solver failed"))
3
>>> import numpy as np
>>> exit_code(np.linalg.LinAlgError("Singular matrix"))
3
"""

from __future__ import annotations

import sys
from contextlib import contextmanager

__all__ = ["EXIT_OK", "EXIT_CHECKS_FAILED", "EXIT_BAD_INPUT", "EXIT_COMPUTATION_FAILED", "EXIT_INTERRUPTED",
           "EXIT_CODES_HELP", "ComputationError", "computing", "exit_code", "emit_then_write", "run_command"]

EXIT_OK = 0
EXIT_CHECKS_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_COMPUTATION_FAILED = 3
EXIT_INTERRUPTED = 130

EXIT_CODES_HELP = """exit codes:
  0    success, every check of the run passed
  1    finished and report written, but the run's own checks failed ("ok": false)
  2    bad input or usage (no command, bad option, study file, value or --out folder); nothing computed
  3    the computation failed, or the report could not be written (the summary is still printed)
  130  interrupted (Ctrl-C); a previous report in --out is left intact"""

_INPUT_ERRORS = (ValueError, KeyError, TypeError, FileNotFoundError, ImportError, OSError)


class ComputationError(RuntimeError):
    """The analysis failed after its input had been accepted (exit code 3)."""


def _input_error_classes():
    from lft_builders.cases.user_sources import ModelInputError
    from lft_builders.study.output import ReportFolderError
    from lft_builders.study.values import StudyFileError

    # ImportError: an optional package missing or broken (aero = "dlm" without panelaero): a setup problem
    return (StudyFileError, ModelInputError, ReportFolderError, FileNotFoundError, ImportError)


@contextmanager
def computing(what: str):
    """Mark the computing phase of a command: a failure here is exit code 3, not bad input.

    Study-file, model-input and output-folder errors raised inside (late validation) and a missing
    optional package (ImportError) stay input errors; ``KeyboardInterrupt`` passes through.

    Parameters
    ----------
    what : str
        What is being computed, for the message (``"study"``, ``"optimisation"``).

    Raises
    ------
    ComputationError
        Any other exception of the block, chained (``__cause__``) and named in the message.
    """
    try:
        yield
    except _input_error_classes():
        raise
    except Exception as exc:
        raise ComputationError(f"{what} failed: {type(exc).__name__}: {exc}") from exc


def exit_code(exc: BaseException) -> int:
    """The exit code of an exception that ended a command (see the module table).

    Parameters
    ----------
    exc : BaseException
        The exception.

    Returns
    -------
    int
    """
    if isinstance(exc, KeyboardInterrupt):
        return EXIT_INTERRUPTED
    if isinstance(exc, ComputationError):
        return EXIT_COMPUTATION_FAILED
    import numpy as np

    if isinstance(exc, np.linalg.LinAlgError):  # a ValueError subclass, but never bad input
        return EXIT_COMPUTATION_FAILED
    if isinstance(exc, _INPUT_ERRORS):
        return EXIT_BAD_INPUT
    return EXIT_COMPUTATION_FAILED


def emit_then_write(write, payload: dict, text: str, emit, as_json: bool):
    """Write a report, then print the summary; when writing fails, print the summary anyway.

    Parameters
    ----------
    write : callable
        ``write() -> dict`` of the files written (e.g. ``lambda: write_report(res, out)``).
    payload : dict
        The ``--json`` output; its ``"report"`` key receives the files (None when not written).
    text : str
        The text summary; the report's location (or that it was not written) is appended.
    emit : callable
        ``emit(payload, text, as_json)``, the command line's printer.
    as_json : bool
        ``--json`` given.

    Returns
    -------
    dict
        The files written.

    Raises
    ------
    ComputationError
        Writing failed (chained to the cause); ``KeyboardInterrupt`` is re-raised as is.
    """
    try:
        files = write()
    except BaseException as exc:
        payload["report"] = None
        emit(payload, text + f"\n\nreport NOT written: {type(exc).__name__}: {exc}", as_json)
        if isinstance(exc, (KeyboardInterrupt, ComputationError)) or not isinstance(exc, Exception):
            raise
        raise ComputationError(f"writing the report failed: {type(exc).__name__}: {exc}") from exc
    payload["report"] = files
    where = files.get("report") if isinstance(files, dict) else files
    n_csv, n_png = (len(files.get(k, [])) if isinstance(files, dict) else 0 for k in ("csv", "png"))
    emit(payload, text + f"\n\nreport written to {where} ({n_csv} CSV, {n_png} PNG)", as_json)
    return files


def run_command(args) -> int:
    """Run a parsed subcommand (``args.func(args)``); an error becomes one stderr line and its code.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed arguments with ``func`` and ``command`` (``--traceback``: re-raise instead).

    Returns
    -------
    int
        The command's own code, or :func:`exit_code` of the exception that ended it.
    """
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt as exc:
        print(f"mulft {args.command}: interrupted", file=sys.stderr)
        return exit_code(exc)
    except Exception as exc:
        if getattr(args, "traceback", False):
            raise
        code = exit_code(exc)
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
        kind = "error" if code == EXIT_BAD_INPUT else "computation failed"
        hint = "" if code == EXIT_BAD_INPUT else " (rerun with --traceback for the details)"
        print(f"mulft {args.command}: {kind}: {msg}{hint}", file=sys.stderr)
        return code
