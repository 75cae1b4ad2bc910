"""Flutter clearance of a design envelope, per mass case: boundary, margins, verdict, table.

For each mass case the matched flutter solution (:mod:`lft_builders.envelope.solution`) is run
on altitude lines and Mach lines; the lowest flutter EAS of each line is compared with the EAS
the structure must be flutter-free up to (:meth:`FlightEnvelope.required_eas_mps`: the envelope
enlarged by 15 % in EAS, the larger of the constant-altitude and constant-Mach readings), taken at
the crossing's altitude on altitude lines and, on Mach lines, as the EAS where the line leaves
the enlarged envelope (:func:`mach_line_exit_eas_mps`). The margin of a line is
``flutter EAS / required EAS - 1``; the case passes when every line's margin
is positive (no crossing inside the enlarged envelope; lines without flutter in their sweep pass).
Hump modes count where they go unstable (a crossing inside the enlarged envelope fails even if
the branch restabilises).

Examples
--------
>>> from lft_builders.envelope.envelope import FlightEnvelope
>>> from lft_builders.cases.registry import load_case
>>> c = load_case("goland")
>>> env = FlightEnvelope(vd_eas_mps=110.0, md_mach=0.6, altitude_min_m=0.0, altitude_max_m=3000.0)
>>> r = clear_mass_case("goland", c.modal, c.table, env, altitudes_m=[0.0], machs=[],
...                     eas_mps=np.linspace(90.0, 180.0, 31))
>>> r.passed, round(r.min_margin["margin_pct"], 1)
(True, 8.4)
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field

import numpy as np

from lft_builders import airspeed
from lft_builders import atmosphere as atm
from lft_builders.envelope.solution import RIGID_SHARE, altitude_line, mach_line

__all__ = ["MassCaseClearance", "ClearanceReport", "clear_mass_case", "margins_table", "mach_line_exit_eas_mps",
           "robust_verdict"]


@dataclass
class MassCaseClearance:
    """Clearance of one mass case.

    Attributes
    ----------
    name, label : str
    altitude_lines, mach_lines : list of EnvelopeLine
    margins : list of dict
        Per line: ``line``, ``value``, ``flutter_eas_mps`` (None: no flutter in the sweep),
        ``altitude_m``, ``mach``, ``frequency_hz``, ``mechanism``, ``required_eas_mps``,
        ``margin_mps``, ``margin_pct``, ``hump``.
    min_margin : dict
        The line with the smallest margin (an entry of ``margins``).
    passed : bool
    robust : RobustBand or None
    robust_passed : bool or None
        Robust verdict (:func:`robust_verdict`): pass on the certified bounds, fail on a worst
        case found inside the enlarged envelope, None when neither is established.
    info : dict
        Further facts of the run (JSON-safe).
    """

    name: str
    label: str
    altitude_lines: list
    mach_lines: list
    margins: list
    min_margin: dict
    passed: bool
    robust: object = None
    robust_passed: bool | None = None
    info: dict = field(default_factory=dict)

    @property
    def bff(self) -> bool:
        """Whether any line's lowest crossing is body-freedom flutter."""
        return any(m["mechanism"] and m["mechanism"].startswith("BFF") for m in self.margins)

    def to_dict(self) -> dict:
        return {"name": self.name, "label": self.label, "passed": self.passed, "bff": self.bff,
                "min_margin": self.min_margin, "margins": self.margins,
                "altitude_lines": [ln.to_dict() for ln in self.altitude_lines],
                "mach_lines": [ln.to_dict() for ln in self.mach_lines],
                "robust": None if self.robust is None else self.robust.to_dict(),
                "robust_passed": self.robust_passed, "info": self.info}

    def plot(self, ax=None, color="C0"):
        """Lowest flutter EAS per altitude line and the Mach lines' crossings over (EAS, altitude)."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        alt = [m for m in self.margins if m["line"] == "altitude"]
        e = np.array([np.nan if m["flutter_eas_mps"] is None else m["flutter_eas_mps"] for m in alt])
        h = np.array([m["value"] for m in alt]) / 1e3
        tag = "BFF" if self.bff else "flutter"
        ax.plot(e, h, "o-", color=color, ms=3, label=f"{self.name} {self.label}: {tag} boundary")
        for ln in self.mach_lines:
            for c in ln.crossings:
                ax.plot(c.eas_mps, c.altitude_m / 1e3, "s", mfc="none", color=color, ms=4)
        if self.robust is not None:
            self.robust.plot(ax, color=color, label=f"{self.name} robust")
        return ax


def mach_line_exit_eas_mps(envelope, mach: float) -> float | None:
    """Largest EAS [m/s] of the constant-Mach line inside the enlarged envelope (None: never inside).

    Along the line the altitude falls as EAS rises (``p = p0 (EAS / (a0 M))^2``); a point is inside
    when its EAS does not exceed :meth:`FlightEnvelope.required_eas_mps` at its altitude.

    Parameters
    ----------
    envelope : FlightEnvelope
        The design envelope (its enlarged boundary is used).
    mach : float
        Mach number of the line.
    """
    lo = float(airspeed.mach_to_eas(mach, min(envelope.altitude_max_m, 80000.0)))
    hi = float(airspeed.mach_to_eas(mach, -4990.0))
    e = np.linspace(lo, hi, 4001)
    h = atm.pressure_altitude_m(atm.P0_PA * (e / (atm.A0_MPS * mach)) ** 2)
    req = envelope.required_eas_mps(h)
    inside = np.isfinite(req) & (e <= req * (1 + 1e-9))
    return float(e[inside].max()) if np.any(inside) else None


def _entry(kind, value, line, envelope):
    c = line.first
    if c is None:
        return {"line": kind, "value": value, "flutter_eas_mps": None, "altitude_m": None, "mach": None,
                "frequency_hz": None, "mechanism": None, "rigid_share": None, "required_eas_mps": None,
                "margin_mps": None, "margin_pct": None, "hump": None, "n_crossings": 0}
    if kind == "mach":  # along the line: where it leaves the enlarged envelope
        req = mach_line_exit_eas_mps(envelope, value)
        req = np.nan if req is None else req
    else:
        req = envelope.required_eas_mps(c.altitude_m)
    ok = np.isfinite(req)
    return {"line": kind, "value": value, "flutter_eas_mps": c.eas_mps, "altitude_m": c.altitude_m,
            "mach": c.mach, "frequency_hz": c.frequency_hz, "mechanism": c.mechanism,
            "rigid_share": c.rigid_share, "required_eas_mps": float(req) if ok else None,
            "margin_mps": float(c.eas_mps - req) if ok else None,
            "margin_pct": float(100 * (c.eas_mps / req - 1)) if ok else None,
            "hump": c.restabilises_eas_mps, "n_crossings": len(line.crossings)}


def _line(kind, value, eas, modal, table, opts):
    """One altitude or Mach line (a task of :func:`clear_mass_case`)."""
    f = altitude_line if kind == "altitude" else mach_line
    return f(modal, table, value, eas, **opts)


def clear_mass_case(name, modal, table, envelope, *, altitudes_m, machs, eas_mps, label: str = "",
                    method: str = "pk", rfa=None, rigid_share: float = RIGID_SHARE, robust=None,
                    executor=None, progress=None, **kw) -> MassCaseClearance:
    """Clear one mass case over the enlarged envelope.

    Parameters
    ----------
    name, label : str
        Mass-case identifier and description.
    modal : ModalModel
    table : GAFTable
    envelope : FlightEnvelope
    altitudes_m : sequence of float
        Altitude lines (typically covering the enlarged band, from
        :meth:`FlightEnvelope.enlarged_altitude_min_m` to the ceiling).
    machs : sequence of float
        Mach lines.
    eas_mps : array
        EAS sweep of every line (Mach lines: clipped to the ISA range of that Mach).
    method : {"pk", "p"}
    rfa : RFA, optional
        For ``method="p"``.
    rigid_share : float
        BFF threshold.
    robust : RobustBand, optional
        Robust band of this mass case (pass/fail on its certified bounds).
    executor : executor, optional
        Where the lines run (one task per altitude or Mach line, see
        :func:`mulft.execution.run_tasks`; None: serially). The result does not depend on it.
    progress : bool, str or callable, optional
        Progress of the lines (:class:`mulft.execution.Progress`).
    **kw
        Passed to the solver.

    Returns
    -------
    MassCaseClearance
    """
    from mulft.execution import run_tasks

    eas = np.asarray(eas_mps, dtype=float)
    opts = dict(method=method, rfa=rfa, rigid_share=rigid_share, **kw)
    tasks = [("altitude", h, eas, modal, table, opts) for h in altitudes_m]
    for m in machs:
        lo = float(airspeed.mach_to_eas(m, 80000.0))
        hi = float(airspeed.mach_to_eas(m, -4990.0))
        e = eas[(eas > lo) & (eas < hi)]
        if e.size >= 3:
            tasks.append(("mach", m, e, modal, table, opts))
    lines = run_tasks(_line, tasks, executor=executor, progress=progress, desc=f"envelope lines {name}",
                      star=True)
    alines, mlines = lines[:len(altitudes_m)], lines[len(altitudes_m):]
    margins = [_entry("altitude", float(h), ln, envelope) for h, ln in zip(altitudes_m, alines)]
    margins += [_entry("mach", float(ln.value), ln, envelope) for ln in mlines]
    rated = [m for m in margins if m["margin_pct"] is not None]
    worst = min(rated, key=lambda m: m["margin_pct"]) if rated else (margins[0] if margins else {})
    passed = all(m["margin_pct"] > 0 for m in rated)
    robust_passed = None if robust is None else robust_verdict(robust, envelope)
    return MassCaseClearance(name, label, alines, mlines, margins, worst, passed, robust, robust_passed)


def robust_verdict(band, envelope) -> bool | None:
    """Pass/fail of a robust band against the enlarged envelope.

    ``False`` when the worst case found on some line (a flutter point reached by an admissible
    parameter set, verified on the direct model) lies inside the enlarged envelope: failing needs
    no certificate. ``True`` only when every line is mu-certified above the required EAS at its
    altitude. ``None`` otherwise ("not certified").

    Parameters
    ----------
    band : RobustBand
        The band (one line per altitude).
    envelope : FlightEnvelope
        The design envelope (its enlarged boundary is used).
    """
    req = [envelope.required_eas_mps(ln.altitude_m) for ln in band.lines]
    if any(ln.worst_case_eas_mps is not None and np.isfinite(r) and ln.worst_case_eas_mps <= r
           for ln, r in zip(band.lines, req)):
        return False
    if band.lines and all(ln.certified_eas_mps is not None and (not np.isfinite(r) or ln.certified_eas_mps > r)
                          for ln, r in zip(band.lines, req)):
        return True
    return None


def margins_table(cases) -> list[dict]:
    """One row per mass case: verdict, minimum margin and where it occurs.

    Parameters
    ----------
    cases : list of MassCaseClearance
        The cleared mass cases.

    Returns
    -------
    list of dict
    """
    rows = []
    for c in cases:
        m = c.min_margin or {}
        rows.append({"case": c.name, "label": c.label, "verdict": "PASS" if c.passed else "FAIL",
                     "min_margin_pct": m.get("margin_pct"), "min_margin_mps": m.get("margin_mps"),
                     "flutter_eas_mps": m.get("flutter_eas_mps"), "required_eas_mps": m.get("required_eas_mps"),
                     "line": f"{m.get('line')} {m.get('value')}", "altitude_m": m.get("altitude_m"),
                     "mach": m.get("mach"), "frequency_hz": m.get("frequency_hz"),
                     "mechanism": m.get("mechanism"),
                     "robust": (None if c.robust is None else
                                ("not certified" if c.robust_passed is None else
                                 ("PASS (certified)" if c.robust_passed else "FAIL (worst case found)")))})
    return rows


@dataclass
class ClearanceReport:
    """Clearance of all mass cases over one envelope.

    Attributes
    ----------
    envelope : FlightEnvelope
        The design envelope and its enlargement.
    cases : list of MassCaseClearance
        One clearance per mass case.
    """

    envelope: object
    cases: list

    def table(self) -> list[dict]:
        return margins_table(self.cases)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.cases)

    def to_dict(self) -> dict:
        return {"envelope": self.envelope.to_dict(), "passed": self.passed, "table": self.table(),
                "cases": [c.to_dict() for c in self.cases]}

    def write_csv(self, path) -> None:
        """The margins table (one row per mass case) and every line's margin, as CSV."""
        rows = []
        for c in self.cases:
            for m in c.margins:
                rows.append({"case": c.name, "label": c.label, **{k: v for k, v in m.items()}})
        with open(path, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]) if rows else ["case"])
            w.writeheader()
            w.writerows(rows)

    def text(self) -> str:
        """Fixed-width margins table."""
        head = f"{'case':4} {'label':22} {'verdict':7} {'min margin':>10} {'flutter EAS':>11} " \
               f"{'req. EAS':>8} {'alt [m]':>8} {'Mach':>5} {'f [Hz]':>6}  mechanism / robust"
        lines = [head, "-" * len(head)]

        def f(v, fmt):
            return "-" if v is None else fmt.format(v)

        for r in self.table():
            lines.append(f"{r['case']:4} {r['label'][:22]:22} {r['verdict']:7} {f(r['min_margin_pct'], '{:+.1f} %'):>10} "
                         f"{f(r['flutter_eas_mps'], '{:.1f}'):>11} {f(r['required_eas_mps'], '{:.1f}'):>8} "
                         f"{f(r['altitude_m'], '{:.0f}'):>8} {f(r['mach'], '{:.3f}'):>5} "
                         f"{f(r['frequency_hz'], '{:.2f}'):>6}  {r['mechanism']} / robust: {r['robust'] or '-'}")
        return "\n".join(lines)

    def plot(self, ax=None):
        """The clearance picture: envelope, both enlargements and every mass case's boundary."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(8, 6))
        self.envelope.plot(ax)
        for i, c in enumerate(self.cases):
            c.plot(ax, color=f"C{i}")
        ax.legend(fontsize=6, loc="lower left")
        ax.set_title("flutter clearance: boundary over the envelope enlarged by "
                     f"{100 * (self.envelope.factor - 1):.0f} % EAS")
        return ax
