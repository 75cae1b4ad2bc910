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
        0 when every check passed, 1 otherwise (:mod:`lft_builders.cli_errors`).
    """
    from lft_builders.cli_errors import EXIT_CHECKS_FAILED, computing, emit_then_write
    from lft_builders.design.spec import load_optimisation
    from lft_builders.design.study import run_optimisation, write_optimisation_report
    from lft_builders.study.output import check_destination

    spec = load_optimisation(args.file)
    force = getattr(args, "force", False)
    check_destination(args.out, force=force, keep=[args.file])  # before computing
    with computing("optimisation"):
        res = run_optimisation(spec, progress=not getattr(args, "quiet", False) and not args.json)
    payload = {"report": None, "table": res.table, "checks": res.checks, "ok": res.ok,
               "timings_s": res.timings_s}
    emit_then_write(lambda: write_optimisation_report(res, spec, args.out, force=force), payload,
                    res.summary(), emit, args.json)
    return 0 if res.ok else EXIT_CHECKS_FAILED
