"""``mulft optimise FILE.toml --out DIR``: run an optimisation study and write its report.

Examples
--------
>>> import argparse
>>> callable(run_cli)
True
"""

from __future__ import annotations

__all__ = ["run_cli"]


def run_cli(args, emit) -> int:
    """Run the study named by ``args.file`` into ``args.out`` and print the summary.

    Parameters
    ----------
    args : argparse.Namespace
        ``file``, ``out``, ``json``, ``quiet``.
    emit : callable(payload, text, as_json)
        The command line's printer.

    Returns
    -------
    int
        0 when every check passed, 1 otherwise.
    """
    from lft_builders.design.spec import load_optimisation
    from lft_builders.design.study import run_optimisation, write_optimisation_report

    spec = load_optimisation(args.file)
    res = run_optimisation(spec, progress=not getattr(args, "quiet", False) and not args.json)
    files = write_optimisation_report(res, spec, args.out)
    payload = {"report": files, "table": res.table, "checks": res.checks, "ok": res.ok,
               "timings_s": res.timings_s}
    text = res.summary() + f"\n\nreport written to {files['report']} ({len(files['png'])} PNG)"
    emit(payload, text, args.json)
    return 0 if res.ok else 1
