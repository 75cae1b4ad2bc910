"""Benchmark of the mixed-mu upper bound against SLICOT AB13MD and a naive cvxpy LMI.

Run:  python benchmarks/bench_mu.py [--quick] [--no-naive] [--no-rep-lmi]

Prints, for seeded random complex M with n/2 real + n/2 complex 1x1 blocks (n = 6, 12, 24, 48;
``--quick`` skips 48), the ratio of our certified upper bound to AB13MD's and the time ratio; the
naive cvxpy LMI (complex Hermitian variables, bisection on beta to 1e-6, re-built at each step) at
small n; and the repeated-real case (one 20x repeated real + 5 real + 5 complex scalars, n = 30)
against AB13MD with the repeated block split into 20 independent real scalars (our descent-only
bound, ``lmi=False``, and the full ``mu`` with the LMI polish).
Timings are wall-clock (best of ``--repeat``) on this machine; nothing here is a test. The load
average is printed before and after the run (the machine may be shared). ``--lower-stats`` adds the
lower/upper ratio of the full ``mu`` over 30 seeded random mixed cases (n = 4..16).
"""

from __future__ import annotations

import argparse
import os
import time

# one BLAS thread for both codes: on a shared, loaded 2-core machine OpenBLAS threads oversubscribe
# and small (n <= 60) dense products become 10x slower; set MULFT_BENCH_THREADS to override
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, os.environ.get("MULFT_BENCH_THREADS", "1"))

import numpy as np  # noqa: E402

from mulft import BlockStructure, ComplexScalar, RealScalar, mu  # noqa: E402


def _best_time(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def naive_cvxpy(M, n_real, rtol=1e-6):
    """Bisection on beta with a cvxpy problem re-built per step (what a first attempt does)."""
    import cvxpy as cp

    n = M.shape[0]
    lo, hi = 0.0, float(np.linalg.norm(M, 2))
    n_solve = 0
    while hi - lo > rtol * hi:
        beta = 0.5 * (lo + hi)
        d = cp.Variable(n)
        g = cp.Variable(n_real)
        D = cp.diag(d)
        G = cp.diag(cp.hstack([g, np.zeros(n - n_real)])) if n_real else 0
        lhs = M.conj().T @ D @ M + 1j * (G @ M - M.conj().T @ G) - beta**2 * D
        lhs = 0.5 * (lhs + lhs.H)
        cons = [lhs << -1e-9 * np.eye(n), d >= 1e-6, cp.sum(d) == n]
        prob = cp.Problem(cp.Minimize(0), cons)
        try:
            prob.solve(solver=cp.CLARABEL)
            ok = prob.status == "optimal"
        except cp.SolverError:
            ok = False
        n_solve += 1
        if ok:
            hi = beta
        else:
            lo = beta
    return hi, n_solve


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="skip n = 48")
    ap.add_argument("--no-naive", action="store_true", help="skip the naive cvxpy LMI")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-rep-lmi", action="store_true",
                    help="repeated-real case: descent bound only (skip the ~30-60 s LMI polish)")
    ap.add_argument("--lower-stats", action="store_true",
                    help="lower/upper statistics of the full mu on 30 random mixed cases")
    ap.add_argument("--small", action="store_true",
                    help="only the small-problem table: 5 seeded n = 6 cases, CPU time, interleaved")
    args = ap.parse_args(argv)
    if args.small:
        from slycot import ab13md

        print("load average at start: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
        small_cases(ab13md, max(args.repeat, 5))
        print("load average at end: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))
        return
    from slycot import ab13md

    print("load average at start: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))

    rng = np.random.default_rng(2024)
    sizes = [6, 12, 24] if args.quick else [6, 12, 24, 48]
    print("Mixed structures: n/2 real + n/2 complex 1x1 blocks, random complex M (seed 2024)")
    print(f"{'n':>4} {'AB13MD ub':>12} {'ours ub':>12} {'ub ratio-1':>11} {'AB13MD s':>9} "
          f"{'ours s':>9} {'t ratio':>8} {'full mu s':>9} {'lb/ub':>8}")
    rows = []
    for n in sizes:
        M = rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))
        nr = n // 2
        s = BlockStructure([RealScalar(f"r{i}") for i in range(nr)]
                           + [ComplexScalar(f"c{i}") for i in range(n - nr)])
        rep = args.repeat if n < 48 else 1
        itype = np.array([1] * nr + [2] * (n - nr))
        t_ab, ab = _best_time(lambda M=M, n=n, it=itype: ab13md(M, np.ones(n, dtype=int), it), rep)
        t_us, r = _best_time(lambda M=M, s=s: mu(M, s, lower=False), rep)
        t_full, rf = _best_time(lambda M=M, s=s: mu(M, s), 1)
        rows.append((n, ab[0], r.upper, t_ab, t_us))
        print(f"{n:>4} {ab[0]:>12.8f} {r.upper:>12.8f} {r.upper / ab[0] - 1:>11.2e} {t_ab:>9.4f} "
              f"{t_us:>9.4f} {t_us / t_ab:>8.2f} {t_full:>9.4f} {rf.lower / rf.upper:>8.4f}")
    if not args.no_naive:
        print("\nNaive cvxpy LMI (bisection to 1e-6, problem rebuilt per step, Clarabel)")
        print(f"{'n':>4} {'naive ub':>12} {'ours ub':>12} {'#SDP':>5} {'naive s':>9} {'ours s':>9}")
        rng2 = np.random.default_rng(7)
        for n in [6, 12]:
            M = rng2.standard_normal((n, n)) + 1j * rng2.standard_normal((n, n))
            nr = n // 2
            s = BlockStructure([RealScalar(f"r{i}") for i in range(nr)]
                               + [ComplexScalar(f"c{i}") for i in range(n - nr)])
            t_nv, (ub_nv, ns) = _best_time(lambda M=M, nr=nr: naive_cvxpy(M, nr), 1)
            t_us, r = _best_time(lambda M=M, s=s: mu(M, s, lower=False), 1)
            print(f"{n:>4} {ub_nv:>12.8f} {r.upper:>12.8f} {ns:>5} {t_nv:>9.3f} {t_us:>9.3f}")
    print("\nRepeated real: one 20x repeated real + 5 real + 5 complex scalars (n = 30)")
    rng3 = np.random.default_rng(30)
    M = rng3.standard_normal((30, 30)) + 1j * rng3.standard_normal((30, 30))
    s_rep = BlockStructure([RealScalar("q", 20)] + [RealScalar(f"r{i}") for i in range(5)]
                           + [ComplexScalar(f"c{i}") for i in range(5)])
    t_ab, ab = _best_time(
        lambda: ab13md(M, np.ones(30, dtype=int), np.array([1] * 25 + [2] * 5)), 1
    )
    t_fast, rf = _best_time(lambda: mu(M, s_rep, lower=False, lmi=False), 1)
    print(f"  AB13MD (block split into 20 scalars): ub = {ab[0]:.6f}  in {t_ab:.3f} s")
    print(f"  ours, descent only (lmi=False):      ub = {rf.upper:.6f}  in {t_fast:.3f} s  "
          f"(verified {rf.verified_upper}, ratio {rf.upper / ab[0]:.6f})")
    if not args.no_rep_lmi:
        t_us, r = _best_time(lambda: mu(M, s_rep), 1)
        print(f"  ours, full mu (descent + LMI):       ub = {r.upper:.6f}  lb = {r.lower:.6f}  "
              f"in {t_us:.3f} s  ({r.method}, status {r.status}, ratio {r.upper / ab[0]:.6f})")
        print("  stage times: " + ", ".join(f"{k} {v:.2f}" for k, v in r.timings.items()))
        inf = r.info
        print(f"  upper bound from stage {inf['upper_stage']!r}, LMI stop {inf['lmi_stop']!r}, "
              f"{inf['n_sdp']} SDP / {inf['n_newton']} Newton steps, lower from {inf['lower_stage']!r}")
    if args.lower_stats:
        lower_stats()
    if args.small:
        small_cases(ab13md, args.repeat)
    print("load average at end: {:.2f} {:.2f} {:.2f}".format(*os.getloadavg()))


def small_cases(ab13md, repeat):
    """One small ``mu`` upper bound (n = 6) against AB13MD: CPU times interleaved, medians."""
    print("\nSmall problems: n = 6, 3 real + 3 complex scalars, 5 seeded random complex M, upper "
          f"bound only; median CPU ms over {repeat} interleaved runs")
    print(f"{'case':>4} {'AB13MD ub':>12} {'ours ub':>12} {'ours/AB-1':>10} {'AB ms':>7} {'ours ms':>8} "
          f"{'ratio':>6} {'#Newton':>7}")
    rng = np.random.default_rng(2024)
    s = BlockStructure([RealScalar(f"r{i}") for i in range(3)] + [ComplexScalar(f"c{i}") for i in range(3)])
    itype = np.array([1, 1, 1, 2, 2, 2])
    ratios = []
    for k in range(5):
        M = rng.standard_normal((6, 6)) + 1j * rng.standard_normal((6, 6))
        mu(M, s, lower=False)
        ta, tu = [], []
        for _ in range(repeat):
            t = time.process_time()
            ab = ab13md(M, np.ones(6, dtype=int), itype)
            ta.append(time.process_time() - t)
            t = time.process_time()
            r = mu(M, s, lower=False)
            tu.append(time.process_time() - t)
        ratios.append(np.median(tu) / np.median(ta))
        print(f"{k:>4} {ab[0]:>12.8f} {r.upper:>12.8f} {r.upper / ab[0] - 1:>10.1e} "
              f"{1e3 * np.median(ta):>7.2f} {1e3 * np.median(tu):>8.2f} {ratios[-1]:>6.2f} "
              f"{r.info['n_newton']:>7}")
    print(f"median time ratio {np.median(ratios):.2f}")


def lower_stats():
    """lower/upper of the full mu on seeded random mixed cases (n/2 real + n/2 complex)."""
    print("\nLower/upper of the full mu, 6 seeds each, random complex M, n/2 real + n/2 complex")
    print(f"{'n':>4} {'mean':>7} {'min':>7} {'mean s':>7}")
    allr = []
    for n in [4, 6, 8, 12, 16]:
        rs, ts = [], []
        for seed in range(6):
            rng = np.random.default_rng(1000 * n + seed)
            M = rng.standard_normal((n, n)) + 1j * rng.standard_normal((n, n))
            s = BlockStructure([RealScalar(f"r{i}") for i in range(n // 2)]
                               + [ComplexScalar(f"c{i}") for i in range(n - n // 2)])
            t = time.perf_counter()
            r = mu(M, s)
            ts.append(time.perf_counter() - t)
            rs.append(r.lower / r.upper)
        allr += rs
        print(f"{n:>4} {np.mean(rs):>7.4f} {np.min(rs):>7.4f} {np.mean(ts):>7.3f}")
    print(f"all: mean {np.mean(allr):.4f}, median {np.median(allr):.4f}, min {np.min(allr):.4f}")


if __name__ == "__main__":
    main()
