"""Timings: p-k on the BAH wing over 100 speeds; p-method on a 10-mode model.

Run: python benchmarks/bench_flutter.py
"""

import time
from pathlib import Path

import numpy as np

from lft_builders.aero.nastran import read_nastran_gaf
from lft_builders.flutter import p_method, pk_method
from lft_builders.modal import ModalModel
from lft_builders.aero.rfa import fit_roger

DATA = Path(__file__).resolve().parents[1] / "tests" / "data" / "bah_plane"
OMEGA = [0.0, 0.0, 15.419, 23.587, 54.680, 56.562, 91.148, 139.23, 259.05, 355.36]


def timed(label, f, repeat=3):
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    print(f"{label:58s} {best * 1e3:9.1f} ms")
    return out


def main():
    table = timed("read BAH OP4 + deck (30 QHH 10x10)",
                  lambda: read_nastran_gaf(DATA / "bah_plane_qhh.op4", bdf_path=DATA / "bah_plane_qhh.bdf"))
    modal = ModalModel(np.eye(10), np.diag(np.square(OMEGA)))
    V = np.linspace(30.0, 450.0, 100)
    for form in ("nastran", "complex"):
        r = timed(f"p-k ({form}) BAH, 10 modes x 100 speeds", lambda form=form: pk_method(
            modal, table, V, rho_kgm3=1.225, mach=0.2, formulation=form), repeat=1)
        print(f"    flutter {r.flutter.speed_mps:.2f} m/s, {r.flutter.frequency_hz:.4f} Hz")
    rfa = timed("Roger fit, 4 lags optimised, BAH Mach 0.2 (k <= 1)",
                lambda: fit_roger(table, n_lags=4, mach=0.2, k_max=1.0), repeat=1)
    r = timed("p-method BAH (10 modes, 60 states) x 100 speeds",
              lambda: p_method(modal, rfa, V, rho_kgm3=1.225), repeat=1)
    print(f"    flutter {r.flutter.speed_mps:.2f} m/s, {r.flutter.frequency_hz:.4f} Hz")
    timed("p-method BAH x 100 speeds, no refinement",
          lambda: p_method(modal, rfa, V, rho_kgm3=1.225, refine=False))


if __name__ == "__main__":
    main()
