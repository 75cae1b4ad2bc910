"""Scaling of a grid of match-point flutter margins: serial vs a process pool vs a dask LocalCluster.

Run: ``python benchmarks/bench_scale.py [--case heavy-store|typical-section] [--tasks 200]
[--workers 2]``. Each task is one exact match-point flutter Mach (the Mach-LFT crossing,
:func:`lft_builders.robust.nominal.nominal_margin`) at one grid point:

* ``heavy-store``: fuel per tank x altitude, the fuel closed into the fuel-segment Mach LFT of the
  point's drain segment (as the Fig. 9 sweep of "Flutter Analysis for the F-16A/B in Heavy Store
  Configuration"); the case state and its LFTs are built once per worker process;
* ``typical-section``: stiffness change x altitude on the typical section's Mach LFT (cheap tasks:
  the run measures the per-task overhead of each backend).

The grid goes through :func:`mulft.execution.run_tasks` three times: serially, on a
:class:`concurrent.futures.ProcessPoolExecutor` and on a ``distributed.LocalCluster`` (one thread
per worker process). It prints the wall and CPU time of each, the speed-up over serial, the
overhead per task (``(workers * wall - serial) / tasks``), whether every margin equals the serial
one bit for bit, the machine load, and the projected wall time of a 1000-solve envelope
clearance on N workers from the measured per-task cost.

Measured on a shared 2-core machine at load average 14-16 (wall times there are 7-16x the CPU
times, so compare CPU): ``--case typical-section --tasks 200 --workers 2``: serial 51.0 s CPU
(255 ms per task), process pool 50.1 s CPU (no measurable overhead per task), wall speed-up 2.1x;
LocalCluster 133 s CPU (dask's scheduler, nannies and workers spend ~0.13 core each in the
background while the run lasts, 645 s here: ~0.4 s per task at that load), start 21.5 s, wall
speed-up 1.3x; every margin bit-identical to serial on both backends. One heavy-store
match-point margin costs ~3.6 s CPU, so the 1000-solve envelope clearance is ~60 CPU-minutes:
~30 min on 2 free cores, ~2 min on 32 workers plus the cluster start.
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np

from lft_builders.study.blas import blas_thread_limit
from mulft.execution import run_tasks

_STATE: dict = {}  # per worker process: case -> (context, lft builder)


def _heavy_store_setup():
    from lft_builders.robust.parameters import mass_parameter
    from lft_builders.study.context import StudyContext
    from lft_builders.study.spec import load_study

    here = os.path.dirname(os.path.abspath(__file__))
    ctx = StudyContext(load_study(os.path.join(here, "..", "examples", "heavy_store.toml")))

    def lft(fuel, alt):
        b, (lo, hi) = ctx.entry.fuel.segment_basis(fuel)

        def build():
            bc = ctx.case(b)
            p = mass_parameter("fuel", bc.fuel_mass_sensitivity(), lo, hi, b, unit="lb")
            return ctx.mach_lft(bc, [p], altitude_m=alt)

        return ctx.memo(("bench", b, lo, hi, alt), build), {"fuel": fuel}, ctx.mach_range(ctx.case(b))[0]

    return lft


def _typical_section_setup():
    from lft_builders.robust.parameters import stiffness_parameter
    from lft_builders.study.context import StudyContext
    from lft_builders.study.spec import parse_study

    ctx = StudyContext(parse_study({"study": {"case": "typical-section"},
                                    "model": {"mach_range": [0.12, 0.55], "mach_nominal": 0.3}}))
    case = ctx.case(None)
    sp = stiffness_parameter(case.modal, percent=10.0)

    def lft(stiff, alt):
        flt = ctx.memo(("bench", alt), lambda: ctx.mach_lft(case, [sp], altitude_m=alt))
        return flt, {"stiffness": stiff}, ctx.mach_range(case)[0]

    return lft


def margin_task(case, x, alt):
    """Match-point flutter Mach at one grid point (NaN: none in the range)."""
    from lft_builders.robust.nominal import nominal_margin

    with blas_thread_limit(1):
        if case not in _STATE:
            _STATE[case] = _heavy_store_setup() if case == "heavy-store" else _typical_section_setup()
        flt, structural, start = _STATE[case](x, alt)
        try:
            m = nominal_margin(flt, structural=structural, start=start)
        except ValueError:  # unstable at the bottom of the range
            return float(start)
        return np.nan if m.point is None else float(m.point.value)


def grid(case, n):
    """``n`` (x, altitude) points: x = fuel [lb] or stiffness [%], altitude 0-3000 m."""
    n_alt = 10 if n >= 20 else max(1, n // 2)
    n_x = int(np.ceil(n / n_alt))
    xs = np.linspace(2600.0, 1400.0, n_x) if case == "heavy-store" else np.linspace(-10.0, 10.0, n_x)
    alts = np.linspace(0.0, 3000.0, n_alt)
    return [(case, float(x), float(a)) for x in xs for a in alts][:n]


def cpu_s():
    """CPU seconds (user + sys) of this process and of its finished child processes (workers)."""
    me, ch = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def timed(fn):
    """``(fn(), wall s, CPU s)``; the CPU includes workers that exit inside ``fn``."""
    w0, c0 = time.perf_counter(), cpu_s()
    out = fn()
    return out, time.perf_counter() - w0, cpu_s() - c0


def _pool(tasks, nw):
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(nw) as ex:
        return run_tasks(margin_task, tasks, executor=ex, star=True)


def _dask(tasks, nw, out):
    import distributed

    t0 = time.perf_counter()
    with distributed.LocalCluster(n_workers=nw, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as lc, distributed.Client(lc) as client:
        out["start_s"] = time.perf_counter() - t0
        t1 = time.perf_counter()
        res = run_tasks(margin_task, tasks, executor=client, star=True)
        out["run_s"] = time.perf_counter() - t1
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", choices=("heavy-store", "typical-section"), default="heavy-store")
    ap.add_argument("--tasks", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    tasks = grid(args.case, args.tasks)
    nw = args.workers
    print(f"{len(tasks)} match-point margins, case {args.case}, {nw} workers; load {os.getloadavg()}")

    ref, w_s, c_s = timed(lambda: run_tasks(margin_task, tasks, star=True))
    print(f"serial        : wall {w_s:8.2f} s, CPU {c_s:8.2f} s, {c_s / len(tasks) * 1e3:.1f} ms CPU/task "
          "(includes building the models once)")
    rows = []
    pool, w_p, c_p = timed(lambda: _pool(tasks, nw))
    rows.append(("process pool", pool, w_p, c_p))
    try:
        import distributed  # noqa: F401
    except ImportError:
        print("dask.distributed not installed: LocalCluster skipped")
    else:
        info = {}
        dres, w_d, c_d = timed(lambda: _dask(tasks, nw, info))
        label = f"LocalCluster (start {info['start_s']:.1f} s, run {info['run_s']:.1f} s)"
        rows.append((label, dres, w_d, c_d))
    for label, res, w, c in rows:
        same = np.array_equal(np.array(res), np.array(ref), equal_nan=True)
        print(f"{label:<44}: wall {w:8.2f} s (speed-up {w_s / w:5.2f}x), CPU {c:8.2f} s, "
              f"CPU overhead {(c - c_s) / len(tasks) * 1e3:7.1f} ms/task, bit-identical: {same}")
    per = c_s / len(tasks)
    over = max(0.0, (rows[-1][3] - c_s) / len(tasks))
    print(f"load after: {os.getloadavg()}")
    print("projected 1000-solve envelope clearance (7 Mach x 15 altitudes x 5 masses x 2 sides) from "
          f"the CPU cost, {per:.3f} s per solve + {over * 1e3:.0f} ms overhead per task, on free cores:")
    for n in (1, 2, 8, 32, 128):
        print(f"  {n:4d} workers: {1000 * (per + over) / n / 60:8.2f} min (+ cluster start-up)")


if __name__ == "__main__":
    main()
