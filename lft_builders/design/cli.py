"""``mulft optimise FILE.toml --out DIR``: run an optimisation study and write its report.

Examples
--------
>>> import argparse
>>> callable(run_cli)
True
"""

from __future__ import annotations

__all__ = ["run_cli", "add_optimise_arguments"]


def add_optimise_arguments(parser) -> None:
    """Add ``--force``, ``--workers`` and ``--scheduler`` to the ``optimise`` parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    from lft_builders.study.output import add_force_argument

    add_force_argument(parser)
    g = parser.add_argument_group("execution")
    g.add_argument("--workers", type=int, metavar="N",
                   help="evaluate each genetic-algorithm generation and the certificates on N local "
                   "worker processes (dask LocalCluster, or a process pool); same result as serial")
    g.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run those tasks on a running dask scheduler")


def run_cli(args, emit) -> int:
    """Run the study named by ``args.file`` into ``args.out`` and print the summary.

    Parameters
    ----------
    args : argparse.Namespace
        ``file``, ``out``, ``json``, ``quiet``, ``force``, ``workers``, ``scheduler``.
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
    from mulft.execution import executor_from

    with computing("optimisation"), executor_from(workers=getattr(args, "workers", None),
                                                  scheduler=getattr(args, "scheduler", None)) as ex:
        res = run_optimisation(spec, progress=not getattr(args, "quiet", False) and not args.json, executor=ex)
    payload = {"report": None, "table": res.table, "checks": res.checks, "ok": res.ok,
               "timings_s": res.timings_s}
    emit_then_write(lambda: write_optimisation_report(res, spec, args.out, force=force), payload,
                    res.summary(), emit, args.json)
    return 0 if res.ok else EXIT_CHECKS_FAILED
