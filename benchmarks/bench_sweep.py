"""Benchmark: a 200-point mu sweep (batched D-G LMIs) against 200 SLICOT AB13MD calls.

Run:  python benchmarks/bench_sweep.py [--points 200] [--sizes 6 24] [--repeat 3] [--full]

For a seeded random stable plant (20 states) with n/2 real + n/2 complex 1x1 blocks, the
frequency responses ``M(j w)`` on a log grid are handed to AB13MD one by one and to
``mu_sweep(..., lower=False, refine=False)``, which solves the D-G LMIs of all points together.
Both run interleaved in this process; the script prints median CPU and wall times over
``--repeat`` runs, their ratio, the machine load, and the bound check per point
(``ours / AB13MD - 1``: the D-G bound of both codes; ours carries the 1e-9 certification
inflation) and the agreement with one-at-a-time ``mu`` calls. ``--full`` also times the sweep with
lower bounds (the default ``mu_sweep``; AB13MD computes no lower bound).
"""

from __future__ import annotations

import argparse
import os
import time

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

from mulft import BlockStructure, ComplexScalar, RealScalar, mu  # noqa: E402
from mulft.sweep import mu_sweep  # noqa: E402


def plant(n, nx=20, seed=3):
    """Random stable plant: A with eigenvalues -0.05..-0.5 +- j(0.5..10), Bw nx x n, Cz n x nx."""
    rng = np.random.default_rng(seed)
    blocks = []
    for _ in range(nx // 2):
        w, z = rng.uniform(0.5, 10.0), rng.uniform(0.01, 0.1)
        blocks.append(np.array([[-z * w, w], [-w, -z * w]]))
    A = np.zeros((nx, nx))
    for i, b in enumerate(blocks):
        A[2 * i : 2 * i + 2, 2 * i : 2 * i + 2] = b
    T = rng.standard_normal((nx, nx))
    A = T @ A @ np.linalg.inv(T)
    Bw = rng.standard_normal((nx, n))
    Cz = rng.standard_normal((n, nx)) / np.sqrt(nx)
    Dzw = 0.1 * rng.standard_normal((n, n))
    st = BlockStructure([RealScalar(f"r{i}") for i in range(n // 2)]
                        + [ComplexScalar(f"c{i}") for i in range(n - n // 2)])
    return (A, Bw, Cz, Dzw, st)


def _timed(fn):
    c, w = time.process_time(), time.perf_counter()
    out = fn()
    return time.process_time() - c, time.perf_counter() - w, out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--sizes", type=int, nargs="+", default=[6, 24])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--full", action="store_true", help="also the sweep with lower bounds")
    args = ap.parse_args(argv)
    from slycot import ab13md

    from mulft.plant import plant_freqresp

    print("load average at start: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
    for n in args.sizes:
        sys_ = plant(n)
        A, Bw, Cz, Dzw, st = sys_
        omega = np.logspace(-1, 1.3, args.points)
        ms = plant_freqresp(A, Bw, Cz, Dzw, omega)
        itype = np.array([1] * (n // 2) + [2] * (n - n // 2))
        mu_sweep(sys_, omega[:4], lower=False, refine=False, progress=False)  # imports, caches
        t_ab, t_us, t_full = [], [], []
        for _ in range(args.repeat):
            c, w, ab = _timed(lambda: [ab13md(m, np.ones(n, dtype=int), itype)[0] for m in ms])
            t_ab.append((c, w))
            c, w, sw = _timed(lambda: mu_sweep(sys_, omega, lower=False, refine=False, progress=False))
            t_us.append((c, w))
            if args.full:
                c, w, swf = _timed(lambda: mu_sweep(sys_, omega, refine=False, progress=False))
                t_full.append((c, w))
        ab = np.array(ab)
        ca, wa = np.median(t_ab, axis=0)
        cu, wu = np.median(t_us, axis=0)
        dev = sw.upper / ab - 1
        print(f"\nn = {n}: {args.points}-point sweep, {n // 2} real + {n - n // 2} complex scalars")
        print(f"  AB13MD x {args.points}: cpu {ca:.3f} s  wall {wa:.3f} s")
        print(f"  mu_sweep(lower=False) : cpu {cu:.3f} s  wall {wu:.3f} s   "
              f"ratio cpu {cu / ca:.2f}  wall {wu / wa:.2f}")
        print(f"  ours/AB13MD - 1 : median {np.median(dev):+.1e}  min {dev.min():+.1e}  "
              f"max {dev.max():+.1e}; verified {sum(r.verified_upper for r in sw.results)}/{ms.shape[0]}")
        pick = np.linspace(0, ms.shape[0] - 1, 10).astype(int)
        single = np.array([mu(ms[i], st, lower=False).upper for i in pick])
        print(f"  batched / one-at-a-time mu - 1 (10 points): max |.| "
              f"{np.max(np.abs(sw.upper[pick] / single - 1)):.1e}")
        if args.full:
            cf, wf = np.median(t_full, axis=0)
            print(f"  mu_sweep (with lower bounds): cpu {cf:.3f} s  wall {wf:.3f} s  "
                  f"(median lb/ub {np.median(swf.lower / swf.upper):.3f})")
    print("\nload average at end: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))


if __name__ == "__main__":
    main()
