"""How the flutter front end scales with the number of modes (issue 14, "Scale").

Run: ``python benchmarks/bench_scale_modes.py [--modes 4 10 20 50] [--budget-s 120]``.

Model: the Goland wing (Goland, "The Flutter of a Uniform Cantilever Wing", J. Appl. Mech. 12,
1945) as a 24-element beam (72 degrees of freedom), its first ``n`` coupled modes, Theodorsen strip
theory (60 strips) with Prandtl-Glauert over Mach 0.3-0.8, a Roger fit with 4 common lag roots:
``2 n + 4 n`` states (300 at 50 modes). Stages, each with the state count of the model:

* ``gaf+rfa``: strip-theory GAF tables on 6 Mach numbers and the Roger fit (fixed lag roots);
* ``pk``: :func:`lft_builders.flutter.pk.pk_method` on a 26-point Mach sweep at sea level (GAF table);
* ``p-method``: :func:`lft_builders.flutter.solvers.p_method`, same sweep (RFA state space);
* ``mach-lft``: :func:`lft_builders.robust.lfts.mach_lft`, build and exact minimisation;
* ``nominal``: :func:`lft_builders.robust.nominal.nominal_margin` (``method="auto"``);
* ``rob-search``: the Mach LFT with 3 structural parameters (stiffness +-10 %, a 0-20 kg tip store,
  structural damping g 0-0.03) and the worst-case search of the lowest flutter Mach
  (:func:`lft_builders.robust.margin.robust_flutter_margin`, ``certify=False``, 5 parameter sets);
* ``rob-cert``: the same margin certified (branch and bound on the structural box,
  ``mu_options={"method": "boxes"}``, the route for several real structural blocks).

Each stage runs in a forked child process and is killed at ``--budget-s`` of wall time
("skipped: over budget"); a stage over budget is skipped for the larger models. Printed per stage:
CPU time of the child (``time.process_time``), wall time and peak resident memory above the
child's start (``ru_maxrss`` delta), then the least-squares growth exponent of CPU time in the
state count; a stage whose exponent exceeds 3 is flagged.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import os
import resource
import time

import numpy as np

from lft_builders.aero.rfa import fit_roger
from lft_builders.aero.table import GAFTable
from lft_builders.aero.theodorsen import strip_theory_gaf
from lft_builders.flutter.pk import pk_method
from lft_builders.flutter.solvers import p_method
from lft_builders.robust import lfts
from lft_builders.robust.margin import robust_flutter_margin
from lft_builders.robust.nominal import nominal_margin
from lft_builders.robust.parameters import damping_parameter, stiffness_parameter, store_mass_parameter
from lft_builders.structure import goland_wing

N_ELEMENTS, N_STRIPS = 24, 60
BETAS = [0.05, 0.2, 0.5, 1.0]
MACHS = np.linspace(0.3, 0.8, 6)
SWEEP = np.linspace(0.3, 0.8, 26)
STAGES = ["gaf+rfa", "pk", "p-method", "mach-lft", "nominal", "rob-search", "rob-cert"]


def gaf_rfa(mm):
    """GAF tables on MACHS (k up to 1.5 x the highest mode's k at Mach 0.3) and the Roger fit."""
    b = strip_theory_gaf(mm, [0.0, 0.1], n_strips=N_STRIPS).b_ref
    k_max = max(1.5, 1.5 * mm.natural_frequencies_rad()[-1] * b / (0.3 * 340.3))
    k = np.concatenate([[0.0], np.geomspace(1e-3, k_max, 40)])
    Q = np.stack([strip_theory_gaf(mm, k, mach=m, n_strips=N_STRIPS).Q[0] for m in MACHS])
    table = GAFTable(k, Q, b, MACHS)
    return table, fit_roger(table, betas=BETAS)


def structural(mm):
    return [stiffness_parameter(mm, "stiffness", 10),
            store_mass_parameter("store", mm.mode_shapes["plunge_m"][:, -1], 0.0, 20.0, nominal=10.0),
            damping_parameter(mm, "damping", 0.0, 0.03)]


def run_stage(stage, ctx):
    mm = ctx["mm"]
    if stage == "gaf+rfa":
        table, rfa = gaf_rfa(mm)
        return {"table": table, "rfa": rfa}, f"RFA max error {rfa.max_error:.2e}"
    if stage == "pk":
        r = pk_method(mm, ctx["table"], machs=SWEEP, altitude_m=0.0)
        return {}, f"flutter Mach {r.flutter.mach:.4f}" if r.flutter is not None else "no flutter"
    if stage == "p-method":
        r = p_method(mm, ctx["rfa"], machs=SWEEP, altitude_m=0.0)
        return {}, f"flutter Mach {r.flutter.mach:.4f}" if r.flutter is not None else "no flutter"
    if stage == "mach-lft":
        flt = lfts.mach_lft(mm, ctx["rfa"], mach=0.3, mach_range=(0.3, 0.8), altitude_m=0.0)
        return {"flt": flt}, (f"{flt.n_states} states, Mach block {flt.repetition_before['mach']} -> "
                              f"{flt.repetition_after['mach']}")
    if stage == "nominal":
        m = nominal_margin(ctx["flt"])
        pt = m.point
        return {"start": 0.3}, (f"{m.method}: Mach {pt.mach:.5f}, {pt.frequency_hz:.2f} Hz"
                                if pt is not None else f"{m.method}: no flutter")
    if stage in ("rob-search", "rob-cert"):
        flt3 = lfts.mach_lft(mm, ctx["rfa"], mach=0.3, mach_range=(0.3, 0.8), altitude_m=0.0,
                             structural=structural(mm))
        cert = stage == "rob-cert"
        r = robust_flutter_margin(flt3, start=0.3, certify=cert, max_evals=5, xtol=0.75,
                                  mu_options={"method": "boxes"} if cert else None)
        return {}, (f"[{r.lower_bound:.4f}, {r.upper_bound:.4f}] certified={r.certified} "
                    f"blocks {flt3.repetition_after}")
    raise ValueError(stage)


def child(stage, ctx, conn):
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    c0, w0 = time.process_time(), time.perf_counter()
    try:
        out, note = run_stage(stage, ctx)
        err = None
    except Exception as exc:  # reported, never hidden
        out, note, err = {}, "", f"{type(exc).__name__}: {exc}"
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    mem = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) / 1024.0
    try:
        conn.send((out, note, err, cpu, wall, mem))
    except Exception as exc:  # an unpicklable result: keep the timings
        conn.send(({}, note, f"result not returned ({exc})", cpu, wall, mem))
    conn.close()


def timed_stage(stage, ctx, budget_s):
    """Run one stage in a forked child; kill it at ``budget_s`` wall seconds."""
    fork = mp.get_context("fork")
    recv, send = fork.Pipe(duplex=False)
    p = fork.Process(target=child, args=(stage, ctx, send))
    p.start()
    send.close()
    got = recv.poll(budget_s)
    res = recv.recv() if got else None
    if not got:
        p.terminate()
    p.join()
    return res


def fit_exponent(ns, ts):
    """Least-squares slope of log t against log n."""
    if len(ns) < 2:
        return float("nan")
    return float(np.polyfit(np.log(ns), np.log(ts), 1)[0])


def main(modes, budget_s):
    print(f"load average {os.getloadavg()}; budget {budget_s:.0f} s per stage; "
          f"Goland beam {N_ELEMENTS} elements, {N_STRIPS} strips, {len(BETAS)} lags")
    print(f"{'modes':>5} {'states':>6} {'stage':<10} {'CPU s':>8} {'wall s':>8} {'peak MB':>8}  note")
    over = set()
    rows = {s: [] for s in STAGES}
    for n in modes:
        ctx = {"mm": goland_wing(n_elements=N_ELEMENTS).modal_model(n_modes=n)}
        nx = 2 * n + len(BETAS) * n
        for stage in STAGES:
            if stage in over or (stage in ("pk", "p-method", "mach-lft") and "rfa" not in ctx) \
                    or (stage == "nominal" and "flt" not in ctx) or (stage.startswith("rob") and "rfa" not in ctx):
                print(f"{n:5d} {nx:6d} {stage:<10} skipped: over budget" if stage in over
                      else f"{n:5d} {nx:6d} {stage:<10} skipped: an earlier stage failed")
                continue
            res = timed_stage(stage, ctx, budget_s)
            if res is None:
                over.add(stage)
                print(f"{n:5d} {nx:6d} {stage:<10} skipped: over budget (killed at {budget_s:.0f} s wall)")
                continue
            out, note, err, cpu, wall, mem = res
            ctx.update(out)
            rows[stage].append((nx, cpu, wall, mem))
            print(f"{n:5d} {nx:6d} {stage:<10} {cpu:8.2f} {wall:8.2f} {mem:8.1f}  {err or note}", flush=True)
    print("growth exponent of CPU time in the state count (least squares over all sizes; last pair):")
    for stage in STAGES:
        r = rows[stage]
        if len(r) < 2:
            print(f"  {stage:<10} fewer than 2 sizes")
            continue
        ns, ts = [x[0] for x in r], [max(x[1], 1e-4) for x in r]
        e_all, e_last = fit_exponent(ns, ts), fit_exponent(ns[-2:], ts[-2:])
        flag = "  WORSE THAN CUBIC" if max(e_all, e_last) > 3.0 else ""
        print(f"  {stage:<10} {e_all:5.2f}   last pair {e_last:5.2f}{flag}")
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--modes", type=int, nargs="+", default=[4, 10, 20, 50])
    ap.add_argument("--budget-s", type=float, default=120.0, help="wall-time cap per stage [s]")
    a = ap.parse_args()
    main(a.modes, a.budget_s)
