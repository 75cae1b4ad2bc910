"""Timing of the certified skewed margin on the heavy-store robust rows (issue 3 system level, issue 6).

Run::

    python benchmarks/bench_skewed.py --table [--pieces 12] [--before-pieces 3] [--max-time 120]
    python benchmarks/bench_skewed.py [--fuel 2000] [--damping-lower 0.0] [--max-time 120]
                                      [--single] [--profile] [--json]

``--table`` prints, per Table-3 row of ``examples/heavy_store.toml`` (2000 and 1000 lb, lowest and
highest), the certified bound, the reached (verified destabilising) value, their gap, the D-G
feasibility solves and the time (wall and CPU), before (diagonal D-G scalings on the 32x repeated
Mach block, ``--before-pieces`` chained pieces, each bisected down from the whole remaining
interval) and after (the study's setting: ``--pieces`` pieces, each first tried at twice the
length of the one before, compiled barrier basis).

Builds the robust-row LFT of ``examples/heavy_store.toml`` (per-tank fuel 2000 lb, fuel +-200 lb,
structural damping g in [damping-lower, 0.03], stiffness +-10 %, sea level, Mach LFT over
Mach 0.4-0.9: one 32x repeated Mach block plus three 4x repeated structural blocks, 20 states),
runs the worst-case search of :func:`lft_builders.robust.margin.robust_flutter_margin` without
certification, and times :func:`mulft.real.skewed.certified_skewed_margin` one-sided from the start
Mach to the searched value (``--single``: one piece only, the previous behaviour) with BLAS
pinned to one thread. ``--profile`` prints the top of a cProfile of the certificate.

It also prints the physics that decides how hard the certificate is: the least-damped closed-loop
pole over the box corners at the start Mach. Without structural damping in the pylon joints the
surrogate's pylon-tank yaw mode sat at Re ~ -1.8e-4 1/s at the g = 0 corner at every Mach (real
mu 0.99948 over the structural blocks); with the surrogate's pylon-joint damping (g = 0.02) the
least-damped corner pole at Mach 0.4 is about -0.13 1/s. ``--damping-lower 0.005`` shifts the
study's damping range up as before.
"""

from __future__ import annotations

import argparse
import itertools
import json
import time

import numpy as np


def build(fuel_lb: float, damping_lower: float):
    """``(flt, start, search_result)`` of one robust row."""
    from lft_builders.robust.lfts import mach_lft
    from lft_builders.robust.parameters import damping_parameter
    from lft_builders.robust.margin import robust_flutter_margin
    from lft_builders.modal import ModalModel
    from lft_builders.study.context import StudyContext, structural_parameters
    from lft_builders.study.spec import load_study

    spec = load_study("examples/heavy_store.toml")
    ctx = StudyContext(spec)
    case = ctx.case(fuel_lb)
    structural, _ = structural_parameters(ctx.spec.robust, case, fuel_lb)
    if damping_lower != spec.robust.damping[0]:
        # g in [damping_lower, upper]: the model's own g = 0 becomes g = damping_lower (added to C)
        # and the parameter spans the rest, [0, upper - damping_lower] on top of it
        g0 = damping_parameter(case.modal, lower=0.0, upper=1.0)
        mod = case.modal
        modal = ModalModel(mod.M, mod.K, mod.C + damping_lower * g0.dC, names=list(mod.names))
        structural = [damping_parameter(modal, lower=0.0, upper=spec.robust.damping[1] - damping_lower)
                      if sp.name == "damping" else sp for sp in structural]
        flt = mach_lft(modal, case.rfa(), mach=ctx.mach_nominal(case), mach_range=ctx.mach_range(case),
                       altitude_m=spec.altitude_m, order=spec.mach_order, structural=structural)
    else:
        flt = ctx.mach_lft(case, structural)
    start = ctx.mach_range(case)[0]
    t = time.perf_counter()
    low = robust_flutter_margin(flt, side="lowest", start=start, certify=False, xtol=0.75,
                                max_evals=spec.robust.max_evals)
    return flt, start, low, time.perf_counter() - t


def least_damped(sys, mach_delta):
    """Largest real part (1/s) and its frequency over the corners of the structural box."""
    from mulft.plant import plant_blocks

    a, b, c, d, st = plant_blocks(sys)
    others = [n for n in st.names if n != "mach"]
    best = (-np.inf, np.nan)
    for corner in itertools.product((-1.0, 1.0), repeat=len(others)):
        vals = dict(zip(others, corner), mach=mach_delta)
        dl = np.asarray(st.delta(vals))
        acl = a + b @ dl @ np.linalg.solve(np.eye(d.shape[0]) - d @ dl, c)
        ev = np.linalg.eigvals(acl)
        i = int(np.argmax(ev.real))
        best = max(best, (float(ev[i].real), float(abs(ev[i].imag))))
    return best


def _solves(res) -> int:
    return int(sum(int(e.get("n_sdp", 0) or 0) + int(e.get("n_solves", 0) or 0) for e in res.mu if isinstance(e, dict)))


def table(max_time: float | None, variants=("before", "after"), max_pieces: int = 12, before_pieces: int = 3):
    """Per Table-3 row: certified bound, reached value, gap, D-G solves, time (both variants).

    ``before``: the previous study setting (diagonal D-G scalings on the Mach block, a chain of
    ``before_pieces`` pieces, each bisected down from the whole remaining interval); ``after``:
    the study's setting now (:func:`lft_builders.study.fuel_pieces.lowest_certificate_options`:
    ``max_pieces`` pieces, each tried at twice the last, compiled barrier basis). The highest end
    does not depend on these options: it is computed once and printed for both.
    """
    from lft_builders.robust.margin import robust_flutter_margin
    from lft_builders.study.context import StudyContext, structural_parameters
    from lft_builders.study.fuel_pieces import lowest_certificate_options
    from lft_builders.study.spec import load_study

    spec = load_study("examples/heavy_store.toml")
    ctx = StudyContext(spec)
    rows = []
    for fuel in spec.robust.fuel_lb:
        case = ctx.case(fuel)
        structural, _ = structural_parameters(ctx.spec.robust, case, fuel)
        flt = ctx.mach_lft(case, structural)
        start = ctx.mach_range(case)[0]
        for side in ("lowest", "highest"):
            for var in variants if side == "lowest" else ("both",):
                if var == "before":
                    opts = lowest_certificate_options(flt, before_pieces)
                    opts.pop("piece_growth", None)
                else:
                    opts = lowest_certificate_options(flt, max_pieces)
                if side == "lowest" and max_time is not None:
                    opts["max_time"] = max_time
                t, c = time.perf_counter(), time.process_time()
                r = robust_flutter_margin(flt, side=side, start=start, certify=True, xtol=0.75,
                                          max_evals=spec.robust.max_evals, mu_options=opts)
                dt, dc = time.perf_counter() - t, time.process_time() - c
                reached = r.point.value if r.point is not None else float("nan")
                bound = r.lower_bound if side == "lowest" else r.upper_bound
                bound = bound if r.certified else float("nan")
                gap = abs(reached / bound - 1) * 100 if r.certified else float("nan")
                rows.append({"fuel_lb": fuel, "side": side, "variant": var, "certified": r.certified,
                             "bound": bound, "reached": reached, "gap_percent": gap,
                             "dg_solves": _solves(r), "time_s": dt, "cpu_s": dc, "message": r.message})
                print(f"{fuel:6.0f} lb {side:8s} {var:6s} certified={str(r.certified):5s} bound {bound:.4f} "
                      f"reached {reached:.4f} gap {gap:6.2f} % D-G solves {_solves(r):4d} "
                      f"time {dt:6.1f} s (CPU {dc:6.1f} s)  {r.message[:80]}", flush=True)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fuel", type=float, default=2000.0, help="fuel per tank (lb)")
    ap.add_argument("--damping-lower", type=float, default=0.0, help="lower end of g (study: 0)")
    ap.add_argument("--max-time", type=float, default=None, help="certificate time budget (s)")
    ap.add_argument("--single", action="store_true", help="one piece (no chain)")
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--table", action="store_true", help="per Table-3 row, before/after")
    ap.add_argument("--pieces", type=int, default=12, help="with --table: Mach pieces per lowest end (after)")
    ap.add_argument("--before-pieces", type=int, default=3, help="with --table: Mach pieces (before)")
    ap.add_argument("--variants", default="before,after", help="with --table: before, after or both")
    args = ap.parse_args(argv)
    if args.table:
        from lft_builders.study.blas import blas_thread_limit

        with blas_thread_limit(1):
            rows = table(args.max_time, tuple(args.variants.split(",")), args.pieces, args.before_pieces)
        if args.json:
            print(json.dumps(rows, indent=1))
        return rows

    from lft_builders.study.blas import blas_thread_limit
    from mulft.real.skewed import certified_skewed_margin

    with blas_thread_limit(1):
        t0 = time.perf_counter()
        flt, start, low, t_search = build(args.fuel, args.damping_lower)
        t_build = time.perf_counter() - t0 - t_search
        p = flt.parameters[flt.flight]
        a0 = (start - p.center) / p.radius
        s_max = (low.upper_bound - start) / p.radius
        st = flt.system.structure
        re, w_re = least_damped(flt.system, a0)
        print(f"LFT: {flt.n_states} states, structure "
              f"{[(b.name, st.row_slice(i).stop - st.row_slice(i).start) for i, b in enumerate(st.blocks)]}")
        print(f"build {t_build:.1f} s, search {t_search:.1f} s: lowest flutter Mach <= "
              f"{low.upper_bound:.5f} at {low.worst_case}, omega {low.point.omega_rad_s:.3f} rad/s")
        print(f"least-damped pole over the box corners at the start Mach: Re {re:.3e} 1/s at "
              f"{w_re:.3f} rad/s")
        opts = {"mode": "one-sided", "anchor": a0, "s_max": s_max,
                "critical_omega": low.point.omega_rad_s, "max_time": args.max_time or 120.0}
        if args.single:
            opts["max_pieces"] = 1
        prof = None
        if args.profile:
            import cProfile

            prof = cProfile.Profile()
            prof.enable()
        t = time.perf_counter()
        res = certified_skewed_margin(flt.system, [flt.flight], **opts)
        t_cert = time.perf_counter() - t
        if prof is not None:
            import pstats

            prof.disable()
            pstats.Stats(prof).sort_stats("cumtime").print_stats(18)
    mach_lo = p.center + p.radius * (a0 + res.lower)
    out = {"fuel_lb": args.fuel, "damping": [args.damping_lower, 0.03], "search_mach": low.upper_bound,
           "certified": res.certified, "certified_mach": mach_lo if res.certified else start,
           "gap": low.upper_bound / mach_lo - 1 if res.certified else None,
           "pieces": len(res.pieces), "n_sdp": res.n_sdp, "n_reused": res.n_reused,
           "certify_s": t_cert, "message": res.message,
           "limiting_frequencies_rad_s": [float(w) for w in res.frequencies[-4:]]}
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        print(f"certificate: {t_cert:.1f} s, certified={res.certified}, Mach [{start:.4f}, "
              f"{out['certified_mach']:.5f}] (search {low.upper_bound:.5f}, gap "
              f"{'-' if out['gap'] is None else format(out['gap'], '.2e')}), pieces {len(res.pieces)}, "
              f"solves {res.n_sdp}, re-used certificates {res.n_reused}; {res.message}")
        print(f"  per-frequency limits: {list(zip(np.round(res.frequencies, 3), np.round(res.s_at, 5)))}")
    return out


if __name__ == "__main__":
    main()
