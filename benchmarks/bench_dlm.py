"""Timing and convergence of the panelaero doublet-lattice GAF source.

Run:  python benchmarks/bench_dlm.py [--quick]

1. Time per (Mach, k) of :func:`lft_builders.aero.dlm_pressures` for grids of 80, 160, 320 and
   (without ``--quick``) 640 panels (total panels incl. the mirror image), best of 3, k > 0 (a k = 0
   point skips the DLM kernel and costs only the VLM part, computed once per Mach): the full
   mirrored solve and the half-size image solve that ``dlm_gaf_table`` uses.
2. Goland wing (3 modes, sea level): flutter speed and frequency from an own k-method on the
   strip-theory table and on DLM tables of growing size (3-D relief and its grid convergence).
Timings are wall-clock on this machine; nothing here is a test.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import scipy.linalg as sla

from lft_builders.aero.dlm import dlm_gaf_table, dlm_pressures
from lft_builders.aero.dlm_grid import wing_aerogrid
from lft_builders.aero.theodorsen import strip_theory_gaf
from lft_builders.structure import WingPlanform, goland_wing


def time_per_k(n_chord, n_span, image=None, repeat=3):
    pf = WingPlanform(6.096, 1.8288)
    g = wing_aerogrid(pf, n_chord, n_span, mirror=True)
    z = np.ones((g["n"] if image is None else g["n_half"], 3))
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        dlm_pressures(g, z, 0 * z, [0.2, 0.5], 0.5, b_ref_m=0.9144, image=image)
        best = min(best, (time.perf_counter() - t) / 2)
    return g["n"], best


def k_method(mm, table, rho=1.225, omega_max=200.0):
    b, rows, best = table.b_ref, [], None
    for i, k in enumerate(table.k):
        if k <= 0:
            continue
        lam = sla.eigvals(mm.M + 0.5 * rho * (b / k) ** 2 * table.Q[0, i], mm.K)
        lam = np.sort_complex(lam[lam.real > 0])[::-1]
        om = 1 / np.sqrt(lam.real)
        rows.append((om * b / k, om, lam.imag / lam.real))
    for (V1, w1, g1), (V0, w0, g0) in zip(rows[1:], rows[:-1]):
        for j in range(min(len(g1), len(g0))):
            if g1[j] <= 0 < g0[j] and w1[j] < omega_max:
                s = g1[j] / (g1[j] - g0[j])
                cand = (V1[j] + s * (V0[j] - V1[j]), w1[j] + s * (w0[j] - w1[j]))
                best = cand if best is None or cand[0] < best[0] else best
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    print("time per (Mach, k), mirrored rectangular wing, 3 right-hand sides")
    sizes = [(4, 10), (4, 20), (8, 20)] + ([] if args.quick else [(8, 40)])
    for nc, ns in sizes:
        n, t = time_per_k(nc, ns)
        _, ti = time_per_k(nc, ns, image="symmetric")
        print(f"  {n:5d} panels ({nc} x {ns} x 2): full mirrored solve {1e3 * t:8.1f} ms, "
              f"image solve {1e3 * ti:8.1f} ms")
    mm = goland_wing(n_elements=12).modal_model(n_modes=3)
    k = np.concatenate([[0.0], np.linspace(0.25, 0.8, 23)])
    Vs, ws = k_method(mm, strip_theory_gaf(mm, k, n_strips=40))
    print(f"Goland, strip theory (exact C(k)): V_f = {Vs:.1f} m/s, omega_f = {ws:.1f} rad/s")
    grids = [(4, 12), (6, 16), (8, 24)] + ([] if args.quick else [(10, 32)])
    for nc, ns in grids:
        t = time.perf_counter()
        tab = dlm_gaf_table(mm, k, 0.0, n_chord=nc, n_span=ns)
        dt = time.perf_counter() - t
        Vd, wd = k_method(mm, tab)
        print(f"Goland, DLM {tab.meta['n_panels']:4d} panels: V_f = {Vd:.1f} m/s ({Vd / Vs:.3f} x strip), "
              f"omega_f = {wd:.1f} rad/s, table {dt:.1f} s ({len(k)} k)")


if __name__ == "__main__":
    main()
