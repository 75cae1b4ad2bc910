"""The embedded default job (``mulft demo``): the Hodges-Pierce typical section.

A 2-DOF plunge-pitch section (a = -1/5, e = -1/10, mass ratio 20, r^2 = 6/25,
omega_h/omega_theta = 2/5) with semi-chord 1 m, omega_theta = 50 rad/s, at sea level, with R.T.
Jones' approximation of Theodorsen's function. It is solved by the p-k and k methods on the
aerodynamic table and by the p-method on the Roger RFA (Jones' lag roots, exact), and compared with
the textbook flutter point U_f / (b omega_theta) = 2.170, omega_f / omega_theta = 0.644.
"""

from __future__ import annotations

import numpy as np

from lft_builders.flutter import k_method, p_method, pk_method
from lft_builders.aero.rfa import fit_roger
from lft_builders.structure.typical_section import TypicalSection

__all__ = ["run_demo"]

B_M, OMEGA_THETA, RHO = 1.0, 50.0, 1.225
TEXTBOOK = {"speed_ratio": 2.170, "frequency_ratio": 0.644}


def run_demo() -> tuple[dict, str]:
    """Run the demo; return (JSON-safe payload, readable text)."""
    ts = TypicalSection.hodges_pierce(b_m=B_M, omega_theta_rad=OMEGA_THETA, rho_kgm3=RHO)
    modal = ts.modal_model()
    table = ts.gaf_table(np.linspace(0.0, 2.0, 81), theodorsen="jones")
    speeds = np.linspace(40.0, 160.0, 61)
    rfa = fit_roger(table, n_lags=2, betas=[0.0455, 0.3])
    results = {
        "p-k": pk_method(modal, table, speeds, rho_kgm3=RHO),
        "k": k_method(modal, table, rho_kgm3=RHO),
        "p (RFA)": p_method(modal, rfa, speeds, rho_kgm3=RHO),
    }
    rows, payload = [], {"case": "Hodges-Pierce typical section", "textbook": TEXTBOOK, "methods": {}}
    for name, res in results.items():
        fp = res.flutter
        if fp is None:
            raise RuntimeError(f"demo: the {name} method found no flutter point in its sweep")
        u = fp.speed_mps / (B_M * OMEGA_THETA)
        w = 2 * np.pi * fp.frequency_hz / OMEGA_THETA
        payload["methods"][name] = {"flutter": fp.to_dict(), "speed_ratio": u, "frequency_ratio": w}
        rows.append(f"  {name:<8} {fp.speed_mps:9.2f} {fp.frequency_hz:9.3f} {u:9.4f} {w:9.4f}  "
                    f"{fp.mode_name}")
    text = "\n".join([
        "mulft demo: Hodges-Pierce typical section (b = 1 m, omega_theta = 50 rad/s, sea level,",
        "R.T. Jones' C(k)); textbook U_f/(b w_theta) = 2.170, w_f/w_theta = 0.644",
        "",
        f"  {'method':<8} {'V_f m/s':>9} {'f_f Hz':>9} {'U/(b w)':>9} {'w/w_th':>9}  mode",
        *rows,
    ])
    return payload, text
