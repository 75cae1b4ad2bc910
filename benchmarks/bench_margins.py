"""Timings of the flutter LFT builders and margins (issue 5), with the p-method as the yardstick.

Run: ``python benchmarks/bench_margins.py [--certify-lowest]``. Goland wing (12 beam elements),
strip theory with Prandtl-Glauert over Mach 0.3-0.8, Roger RFA with 4 common lag roots, sea level.
One run prints, each with the p-method on the *same* model in the same run:

1. build + exact reduction of the Mach LFT of the 4-mode, 4-lag model (24 states, one repeated
   real Mach block) -- against one p-method eigenvalue solve per Mach (51 Mach numbers);
2. the exact, grid-free nominal match-point margin -- against the p-method
   (:func:`lft_builders.flutter.solvers.p_method` on 51 Mach numbers with refinement, and
   :func:`lft_builders.robust.nominal.p_method_scan`);
3. one certified robust match-point margin with a tip store mass (0-20 kg) and +-10 % stiffness
   on the full model: worst-case search of the lowest flutter Mach (verified, p-method confirmed),
   the highest flutter Mach with its certified upper bound (D-G "every set unstable" certificate),
   against the brute-force p-method on the corners of the box. ``--certify-lowest`` adds the
   skewed-mu lower bound of the lowest flutter Mach on the full and on a reduced model (2 modes,
   1 lag); with the present mu engine it does not complete on the Goland box (minutes).
"""

from __future__ import annotations

import sys
import time

import numpy as np

from lft_builders.robust import lfts
from lft_builders.robust.parameters import stiffness_parameter, store_mass_parameter
from lft_builders.aero.table import GAFTable
from lft_builders.aero.theodorsen import strip_theory_gaf
from lft_builders.flutter import p_method
from lft_builders.robust.nominal import nominal_margin, p_method_scan
from lft_builders.robust.margin import robust_flutter_margin
from lft_builders.robust.nominal import brute_force_margins
from lft_builders.aero.rfa import RFA, fit_roger
from lft_builders.structure import goland_wing

MU_OPTIONS = {"segments": 3, "reach": 0.95}  # chained lower-bound certificate (lowest side)


def goland(n_modes, betas, machs):
    mm = goland_wing(n_elements=12).modal_model(n_modes=n_modes)
    k = np.linspace(0, 1.5, 31)
    Q = np.stack([strip_theory_gaf(mm, k, mach=m, n_strips=30).Q[0] for m in machs])
    b = strip_theory_gaf(mm, k[:2], n_strips=30).b_ref
    return mm, fit_roger(GAFTable(k, Q, b, np.asarray(machs, float)), betas=betas)


def structural(mm):
    return [stiffness_parameter(mm, "stiffness", 10),
            store_mass_parameter("store", mm.mode_shapes["plunge_m"][:, -1], 0.0, 20.0, nominal=10.0)]


class PolynomialRFA(RFA):
    """Per-Mach coefficients = the LFT's Mach polynomials (the p-method on the same model)."""

    fit = None

    def at_mach(self, mach):
        c = self.fit.coefficients_at(float(mach))[None]
        return RFA(c, self.betas, self.b_ref, np.array([float(mach)]), self.k,
                   np.zeros((1,) + c.shape[2:]), 0.0, 0.0)


def timed(f, *a, **kw):
    t = time.perf_counter()
    out = f(*a, **kw)
    return out, time.perf_counter() - t


def robust(flt, start, certify_lowest):
    (lo, t_lo) = timed(robust_flutter_margin, flt, start=start, certify=certify_lowest, max_evals=5,
                       mu_options=MU_OPTIONS)
    (hi, t_hi) = timed(robust_flutter_margin, flt, side="highest", start=start, max_evals=5)
    (bf, t_bf) = timed(brute_force_margins, flt, points="corners", start=start, stop=0.9)
    return lo, t_lo, hi, t_hi, bf, t_bf


def report_robust(label, lo, t_lo, hi, t_hi, bf, t_bf):
    print(f"  {label}")
    print(f"    lowest : [{lo.lower_bound:.5f}, {lo.upper_bound:.5f}] gap {lo.gap:.2e} "
          f"certified={lo.certified} at {lo.worst_case}; {t_lo:.2f} s "
          f"(search {lo.time_s['search']:.2f} s, certificate {lo.time_s.get('certify', 0.0):.2f} s) "
          f"= {t_lo / t_bf:.0f} x brute-force corners")
    print(f"    highest: [{hi.lower_bound:.5f}, {hi.upper_bound:.5f}] gap {hi.gap:.2e} "
          f"certified={hi.certified} at {hi.worst_case}; {t_hi:.2f} s "
          f"(certificate {hi.time_s.get('certify', 0.0):.2f} s) = {t_hi / t_bf:.1f} x brute-force corners")
    print(f"    brute-force p-method on the {len(bf.values)} corners: lowest {bf.lowest:.5f}, highest "
          f"{bf.highest:.5f}, {t_bf:.2f} s")


def main(certify_lowest: bool = False):
    machs = np.linspace(0.3, 0.8, 6)
    mm, rfa = goland(4, [0.05, 0.2, 0.5, 1.0], machs)
    sweep = np.linspace(0.3, 0.8, 51)

    # 1. build + minimise the Mach LFT
    flt, t_build = timed(lfts.mach_lft, mm, rfa, mach=0.3, mach_range=(0.3, 0.8), altitude_m=0.0)
    prfa = PolynomialRFA(rfa.coefficients, rfa.betas, rfa.b_ref, rfa.mach, rfa.k, rfa.element_error,
                         rfa.overall_error, rfa.max_error)
    prfa.fit = flt.fit
    _, t_eig = timed(lambda: [np.linalg.eigvals(flt.direct_state_matrix({"mach": m})) for m in sweep])
    print(f"1. Mach LFT build + minimise (4 modes, 4 lags, {flt.n_states} states): {t_build * 1e3:.0f} ms, "
          f"Mach block {flt.repetition_before['mach']} -> {flt.repetition_after['mach']}, "
          f"GAF fit error {flt.fit.gaf_error:.2e}; p-method eigenvalues at 51 Mach numbers "
          f"{t_eig * 1e3:.0f} ms (ratio {t_build / t_eig:.1f})")

    # 2. exact nominal margin
    m, t_nom = timed(nominal_margin, flt)
    pm, t_pm = timed(p_method, mm, prfa, machs=sweep, altitude_m=0.0)
    sc, t_sc = timed(p_method_scan, flt, 0.3, 0.8)
    pt = m.point
    print(f"2. exact nominal margin ({m.method}): {t_nom:.2f} s; Mach {pt.mach:.5f}, "
          f"TAS {pt.tas_mps:.2f} m/s, KEAS {pt.keas:.1f}, {pt.frequency_hz:.3f} Hz, {pt.mode}")
    print(f"   p-method (flutter.p_method, 51 Mach + refinement): Mach {pm.flutter.mach:.5f} "
          f"(rel {pt.mach / pm.flutter.mach - 1:.1e}), {t_pm:.2f} s (ratio {t_nom / t_pm:.1f}); "
          f"p_method_scan {sc.value:.5f}, {t_sc:.2f} s (ratio {t_nom / t_sc:.1f})")

    # 3. robust margin, store mass + stiffness
    print("3. robust match-point margin, tip store 0-20 kg and stiffness +-10 %:")
    flt4 = lfts.mach_lft(mm, rfa, mach=0.3, mach_range=(0.3, 0.8), altitude_m=0.0, structural=structural(mm))
    report_robust(f"full model (4 modes, 4 lags, {flt4.n_states} states, blocks {flt4.repetition_after})"
                  + ("" if certify_lowest else "; lowest-side certificate skipped (--certify-lowest)"),
                  *robust(flt4, 0.3, certify_lowest))
    if certify_lowest:
        mm2, rfa2 = goland(2, [0.2], np.linspace(0.3, 0.6, 6))
        flt2 = lfts.mach_lft(mm2, rfa2, mach=0.3, mach_range=(0.3, 0.6), altitude_m=0.0,
                             structural=structural(mm2))
        label = f"reduced model (2 modes, 1 lag, {flt2.n_states} states, blocks {flt2.repetition_after})"
        report_robust(label, *robust(flt2, 0.3, True))
    return {"build_s": t_build, "nominal_s": t_nom, "p_method_s": t_pm}


if __name__ == "__main__":
    main(certify_lowest="--certify-lowest" in sys.argv)
