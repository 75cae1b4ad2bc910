"""Robust flutter studies: Table-3 style robust bounds, flutter Mach vs fuel (Fig. 9), nominal tables.

A study (:class:`lft_builders.study.spec.StudySpec`, usually from a TOML file) runs on one embedded
case (:mod:`lft_builders.cases.registry`) at one altitude:

* :func:`nominal_comparison` -- the heavy-store paper's Tables 1-2: flutter speed (TAS, KEAS) by p-k on the table
  and by the p-method on the RFA at each selected aerodynamic Mach; the flutter dynamic pressure by
  the p-method and by the dynamic-pressure LFT (exact and with the apparent mass frozen, the paper's
  Eq. 30); the match-point flutter Mach by p-k (Mach iterated), by the p-method (Mach sweep) and by
  the exact crossing of the Mach LFT.
* :func:`robust_bounds` -- the heavy-store paper's Table 3: per state (fuel per tank for the heavy store) the
  lowest and the highest match-point flutter Mach over the box of fuel (or generalised mass),
  structural damping and stiffness, with the parameter values that produce them
  (:func:`lft_builders.robust.margin.robust_flutter_margin` on a Mach LFT), each worst case confirmed
  by the p-method at those values, and the check that the range contains the state's nominal
  flutter Mach.
* :func:`fuel_sweep` -- the heavy-store paper's Fig. 9 (heavy store): flutter Mach versus fuel from FFF to EEE by
  the exact crossing of a fuel-mass LFT (one run per drain segment, modal basis fixed at the
  segment's full end, as the paper's three runs) and by the p-method and p-k with each state's own
  modes, side by side.

:func:`run_study` runs all requested parts and returns a :class:`StudyResult` (``to_dict()``,
``summary()``); :mod:`lft_builders.study.report` writes it to disk.
The robust parts (:func:`robust_bounds`, :func:`fuel_sweep` and their results) are implemented in
:mod:`lft_builders.study.parts` and re-exported here.

Examples
--------
>>> from lft_builders.study.spec import parse_study
>>> spec = parse_study({"study": {"case": "typical-section"}, "nominal": {"selected_machs": [0.3]}})
>>> res = run_study(spec, parts=("nominal",))
>>> round(res.nominal.speed_rows[0]["pk_tas_mps"], 1)
108.5
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from lft_builders.atmosphere import KNOT_MPS
from lft_builders.cases.heavy_store.sweep import FuelFlutterSweep
from lft_builders.study.blas import blas_thread_limit
from lft_builders.study.context import StudyContext
from lft_builders.study.parts import fuel_sweep, robust_bounds
from lft_builders.study.spec import StudySpec, load_study
from lft_builders.study.tasks import (
    merge_fuel_sweeps,
    mu_at_critical,
    study_namespace,
    study_tasks,
    worker_context,
)
from mulft.execution import run_tasks
from mulft.serialize import json_float

__all__ = [
    "StudyResult",
    "NominalComparison",
    "run_study",
    "nominal_comparison",
    "StudyTask",
]




def _fp_dict(fp):
    return None if fp is None else fp.to_dict()


# ------------------------------------------------------------------------------ nominal (Tables 1-2)


@dataclass
class NominalComparison:
    """Published Tables 1-2 style comparison at the nominal state.

    ``speed_rows``: per selected aerodynamic Mach, p-k and p-method flutter TAS [m/s] and KEAS [kt].
    ``q_rows``: flutter dynamic pressure [Pa] at ``mach_nominal`` by the p-method and the
    dynamic-pressure LFT (exact / frozen apparent mass). ``mach_rows``: match-point flutter Mach by
    p-k (Mach iterated), the p-method Mach sweep and the Mach LFT crossing.
    """

    state: str
    speed_rows: list
    q_rows: list
    mach_rows: list
    pk_sweep: object = field(default=None, repr=False)
    time_s: float = 0.0
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return {
            "state": self.state,
            "speed_rows": self.speed_rows,
            "q_rows": self.q_rows,
            "mach_rows": self.mach_rows,
            "time_s": self.time_s,
            "warnings": list(self.warnings),
            "vg_sweep": None
            if self.pk_sweep is None
            else {
                "method": self.pk_sweep.method,
                "mach": [json_float(x, inf_as=None) for x in self.pk_sweep.mach],
                "mode_names": list(self.pk_sweep.mode_names),
                "damping_g": [[json_float(x, inf_as=None) for x in r] for r in self.pk_sweep.damping_g],
                "frequency_hz": [[json_float(x, inf_as=None) for x in r] for r in self.pk_sweep.frequency_hz],
            },
        }


def nominal_comparison(ctx: StudyContext, *, altitude_m=None, lft: bool = True) -> NominalComparison:
    """Tables 1-2 style comparison at the nominal state (see :class:`NominalComparison`).

    Parameters
    ----------
    ctx : StudyContext
        The study context.
    altitude_m : float, optional
        Geometric altitude [m] (default: the study's).
    lft : bool
        Also the LFT-based numbers (False: classical solvers only).

    Returns
    -------
    NominalComparison
    """
    from lft_builders.flutter import match_point, p_method, pk_method
    from lft_builders.robust.lfts import dynamic_pressure_lft
    from lft_builders.robust.nominal import nominal_margin

    alt = ctx.altitude(altitude_m)
    cond = ctx.condition(alt)
    rho, a_mps = cond.density_kgm3, cond.speed_of_sound_mps
    t0 = time.perf_counter()
    case = ctx.case(ctx.nominal_fuel())
    rfa = case.rfa()
    sel = ctx.spec.selected_machs or ([ctx.mach_nominal(case)] if case.has_mach else [case.mach])
    speed_rows, p_at, warn = [], {}, []
    for ms in sel:
        tab = case.table.at_mach(ms) if case.table.mach.size > 1 else case.table
        r = rfa.at_mach(ms) if rfa.coefficients.shape[0] > 1 else rfa
        pk = pk_method(case.modal, tab, case.speeds_mps, rho_kgm3=rho, mach=ms)
        pp = p_method(case.modal, r, case.speeds_mps, rho_kgm3=rho, mach=ms)
        p_at[ms] = (pp.flutter, r)
        row = {"selected_mach": json_float(ms, inf_as=None)}
        for nm, res in (("pk", pk), ("p", pp)):
            fp = res.flutter
            row[f"{nm}_tas_mps"] = None if fp is None else fp.speed_mps
            row[f"{nm}_keas"] = None if fp is None else fp.eas_mps / KNOT_MPS
            row[f"{nm}_frequency_hz"] = None if fp is None else fp.frequency_hz
            row[f"{nm}_mode"] = None if fp is None else fp.mode_name
        a, b = row["pk_tas_mps"], row["p_tas_mps"]
        row["difference_percent"] = None if a is None or b is None else 100 * (b / a - 1)
        speed_rows.append(row)
        warn += [f"p-k at Mach {ms:g}: {w}" for w in pk.warnings()]
    q_rows = []
    ms0 = sel[0]
    fp0, r0 = p_at[ms0]
    if fp0 is not None:
        q_rows.append(
            {
                "method": "p-method (RFA)",
                "q_pa": fp0.q_pa,
                "speed_mps": fp0.speed_mps,
                "selected_mach": json_float(ms0, inf_as=None),
                "frequency_hz": fp0.frequency_hz,
            }
        )
        if lft:
            for frozen in (False, True):
                flt = dynamic_pressure_lft(
                    case.modal,
                    r0,
                    speed_mps=fp0.speed_mps,
                    q_pa=0.5 * fp0.q_pa,
                    q_range_pa=(0.05 * fp0.q_pa, 2.0 * fp0.q_pa),
                    mach=ms0,
                    frozen_apparent_mass=frozen,
                )
                m = nominal_margin(flt)
                pt = m.point
                q_rows.append(
                    {
                        "method": "q-LFT, apparent mass frozen (published Eq. 30, dq = 0)"
                        if frozen
                        else "q-LFT, exact (dq in the apparent mass)",
                        "q_pa": None if pt is None else pt.value,
                        "speed_mps": fp0.speed_mps,
                        "selected_mach": json_float(ms0, inf_as=None),
                        "frequency_hz": None if pt is None else pt.frequency_hz,
                        "verified": None if pt is None else pt.verified,
                        "repetition": flt.repetition_after["q"],
                        "time_s": m.time_s,
                    }
                )
    mach_rows, pk_sweep = [], None
    if case.has_mach:
        machs = ctx.machs(case)
        pk_sweep = pk_method(case.modal, case.table, machs=machs, altitude_m=alt)
        mp = match_point(
            case.modal,
            case.table,
            case.speeds_mps,
            altitude_m=alt,
            mach0=ctx.mach_nominal(case),
        )
        pm = p_method(case.modal, rfa, machs=machs, altitude_m=alt)
        for nm, res in (
            ("p-k, Mach iterated (match point)", mp),
            ("p-k, Mach sweep", pk_sweep),
            ("p-method, Mach sweep (RFA interpolated in Mach)", pm),
        ):
            fp = res.flutter
            mach = None if fp is None else (fp.speed_mps / a_mps)
            mach_rows.append(
                {
                    "method": nm,
                    "mach": mach,
                    "keas": None if fp is None else fp.eas_mps / KNOT_MPS,
                    "frequency_hz": None if fp is None else fp.frequency_hz,
                    "mode": None if fp is None else fp.mode_name,
                }
            )
        if lft:
            flt = ctx.mach_lft(case, altitude_m=alt)
            lo = ctx.mach_range(case)[0]
            m = nominal_margin(flt, start=lo)
            pt = m.point
            mach_rows.append(
                {
                    "method": f"Mach LFT, exact crossing (order-{flt.fit.order} Mach fit)",
                    "mach": None if pt is None else pt.value,
                    "keas": None if pt is None else pt.keas,
                    "frequency_hz": None if pt is None else pt.frequency_hz,
                    "mode": None if pt is None else pt.mode,
                    "verified": None if pt is None else pt.verified,
                    "repetition": flt.repetition_after["mach"],
                    "fit_error": flt.fit.fit_error,
                    "time_s": m.time_s,
                }
            )
    state = case.state_label
    if pk_sweep is not None:
        warn += [f"p-k Mach sweep: {w}" for w in pk_sweep.warnings()]
    return NominalComparison(state, speed_rows, q_rows, mach_rows, pk_sweep, time.perf_counter() - t0, warn)


# ------------------------------------------------------------------------------ the whole study


@dataclass
class StudyResult:
    """Everything a study produced (see :func:`run_study`)."""

    spec: StudySpec
    nominal: NominalComparison | None = None
    robust: list | None = None
    fuel_sweep: FuelFlutterSweep | None = None
    mu_at_critical: dict | None = None
    timings_s: dict = field(default_factory=dict)
    user_model: object = None
    notes: list = field(default_factory=list)
    aero: dict | None = None

    @property
    def table3(self) -> list[dict]:
        return [c for r in (self.robust or []) for c in r.table3_columns()]

    @property
    def ok(self) -> bool:
        """Every robust worst case confirmed and every robust range containing its nominal."""
        return all(r.confirmed and r.contains_nominal for r in (self.robust or []))

    def to_dict(self) -> dict:
        import mulft

        return {
            "mulft_version": mulft.__version__,
            "study": self.spec.to_dict(),
            "aero": self.aero,  # the aerodynamic method actually used (the study's "aero" is the request)
            "nominal": None if self.nominal is None else self.nominal.to_dict(),
            "robust": None if self.robust is None else [r.to_dict() for r in self.robust],
            "table3": self.table3,
            "fuel_sweep": None if self.fuel_sweep is None else self.fuel_sweep.to_dict(),
            "mu_at_critical": self.mu_at_critical,
            "user_model": None if self.user_model is None else self.user_model.to_dict(),
            "notes": list(self.notes),
            "checks": self.checks(),
            "timings_s": dict(self.timings_s),
        }

    def to_dataset(self):
        """All numbers as one ``xarray.Dataset`` (dimensions state x side, fuel, frequency, ...; see
        :func:`lft_builders.study.labelled.study_dataset`; needs xarray)."""
        from lft_builders.study.labelled import study_dataset

        return study_dataset(self)

    def to_dataframe(self):
        """Table 3 as a pandas DataFrame indexed by (state, side)."""
        from lft_builders.study.labelled import table3_frame

        return table3_frame(self)

    def checks(self) -> list[dict]:
        out = []
        for r in self.robust or []:
            out.append(
                {
                    "state": r.state,
                    "worst_cases_confirmed_by_p_method": r.confirmed,
                    "range_contains_nominal": r.contains_nominal,
                }
            )
        return out

    def summary(self) -> str:
        from lft_builders.study.report import summary_text

        return summary_text(self)


def run_study(
    spec,
    *,
    parts=("nominal", "robust", "fuel_sweep", "mu"),
    progress=False,
    lft: bool = True,
    blas_threads: int | None = 1,
    executor=None,
    store=None,
) -> StudyResult:
    """Run a study (a :class:`StudySpec` or a path to a TOML study file).

    Parameters
    ----------
    spec : StudySpec or str or Path
    parts : sequence of {"nominal", "robust", "fuel_sweep", "mu"}
        What to compute (parts the study does not request are skipped).
    progress : bool, str or callable
        Progress of the study's tasks (see :class:`mulft.execution.Progress`: a tqdm bar, log
        lines of the ``mulft.execution`` logger, or a callback).
    lft : bool
        Also the LFT-based numbers of the nominal table and the fuel sweep (False: classical only).
    blas_threads : int or None
        Threads of the OpenBLAS libraries while the study runs (restored afterwards; see
        :func:`blas_thread_limit`). The study's matrices are small (tens to a few hundred rows),
        where BLAS threads only add synchronisation: 1 (default) ran the heavy-store study's mu
        sweep 5x faster on a loaded 2-core machine. None: leave the libraries alone. Worker
        processes use the same limit, so their numbers equal the serial run's.
    executor : executor, optional
        Where the study's tasks (nominal comparison, each robust row, each fuel-sweep point, the mu
        picture) run: anything :func:`mulft.execution.run_tasks` accepts (a process pool, a
        ``distributed.Client`` or its ``get_executor()``, see :func:`mulft.execution.executor_from`).
        None: serially in this process. The result is the same either way.
    store : mulft.execution.TaskStore, optional
        Finished tasks are written to it as they complete and taken from it when present
        (resuming an interrupted run; its namespace should be :func:`study_namespace`).

    Returns
    -------
    StudyResult
    """
    if not isinstance(spec, StudySpec):
        spec = load_study(spec)
    bad = sorted(set(parts) - {"nominal", "robust", "fuel_sweep", "mu"})
    if bad:
        raise ValueError(f"unknown study part(s) {bad}")
    if blas_threads is not None and (not isinstance(blas_threads, (int, np.integer)) or blas_threads < 1):
        raise ValueError(f"blas_threads must be None or an integer >= 1, got {blas_threads!r}")
    return _run_study(spec, parts, progress, lft, executor, store, blas_threads)


def _check_against_model(spec, case):
    """The study's Mach numbers against the built model's table (a user model's range is known only
    now) and its ``[robust] modes`` against the model's modes, before any computation."""
    from pathlib import Path

    from lft_builders.study.context import robust_modes
    from lft_builders.study.values import StudyFileError, machs_within

    tm = case.table.mach
    try:
        if case.table.has_mach:
            machs_within(spec.mach_values(), float(tm[0]), float(tm[-1]),
                         f"the {case.name} model's aerodynamic table")
        if spec.robust is not None:
            try:
                robust_modes(case, spec.robust.modes)
            except KeyError as exc:
                raise StudyFileError(exc.args[0]) from None
    except StudyFileError as exc:
        raise StudyFileError(f"{Path(spec.source).name}: {exc}" if spec.source else str(exc)) from None


class StudyTask:
    """One task of a study (a picklable callable for :func:`mulft.execution.run_tasks`).

    In this process it uses the runner's :class:`StudyContext` (its models are shared with the
    other parts); in a worker process it builds its own once (:func:`worker_context`). Every task runs
    under the same BLAS thread limit, so its numbers do not depend on where it ran.

    Parameters
    ----------
    ctx : StudyContext
        The study context of the calling process (not sent to workers).
    namespace : str
        :func:`study_namespace` of the run.
    lft : bool
        LFT-based numbers on or off.
    blas_threads : int or None
        See :func:`run_study`.
    """

    def __init__(self, ctx, namespace, lft, blas_threads):
        self.ctx, self.spec, self.namespace = ctx, ctx.spec, namespace
        self.lft, self.blas_threads = lft, blas_threads

    def __getstate__(self):
        state = dict(self.__dict__)
        state["ctx"] = None
        return state

    def __call__(self, task):
        """``(result, notes, seconds)`` of one task (coordinates from :func:`study_tasks`)."""
        ctx = self.ctx if self.ctx is not None else worker_context(self.spec, self.namespace)
        t0 = time.perf_counter()
        notes = []
        with blas_thread_limit(self.blas_threads):
            part = task[0]
            if part == "nominal":
                try:
                    res = nominal_comparison(ctx, lft=self.lft)
                except ValueError as exc:  # a user model unstable at low q: the q-LFT rows cannot start
                    if self.spec.user_model is None or not self.lft:
                        raise
                    notes.append(f"nominal q-LFT rows skipped: {exc}")
                    res = nominal_comparison(ctx, lft=False)
            elif part == "robust":
                res = robust_bounds(ctx, states=[task[1]])[0]
            elif part == "fuel_sweep":
                res = fuel_sweep(ctx, lft=self.lft, fuels=[task[1]])
            elif part == "mu":
                try:
                    res = mu_at_critical(ctx, task[1])
                except Exception as exc:  # the picture is optional; say why it is missing
                    res = {"error": f"{type(exc).__name__}: {exc}"}
            else:
                raise ValueError(f"unknown study task {task!r}")
        return res, notes, time.perf_counter() - t0


def _run_study(spec, parts, progress, lft, executor, store, blas_threads):
    ctx = StudyContext(spec)
    out = StudyResult(spec)
    t = {}
    t0 = time.perf_counter()
    with blas_thread_limit(blas_threads):
        _check_against_model(spec, ctx.case(ctx.nominal_fuel()))
    out.aero = ctx.aero
    if ctx.aero and ctx.aero["fallback"]:
        out.notes.append(ctx.aero["fallback"])
    t["models"] = time.perf_counter() - t0
    ns = study_namespace(spec, parts, lft)
    run = StudyTask(ctx, ns, lft, blas_threads)
    tasks = study_tasks(ctx, parts)
    done = run_tasks(run, tasks, executor=executor, keys=tasks, store=store, progress=progress,
                     desc="study tasks")
    by_part = {}
    for task, (res, notes, dt) in zip(tasks, done):
        by_part.setdefault(task[0], []).append(res)
        out.notes += notes
        t[task[0]] = t.get(task[0], 0.0) + dt
    if "nominal" in by_part:
        out.nominal = by_part["nominal"][0]
    if spec.user_model is not None:
        from lft_builders.study.user_parts import user_model_part

        t1 = time.perf_counter()
        with blas_thread_limit(blas_threads):
            out.user_model = user_model_part(ctx) if "robust" in parts or "nominal" in parts else None
        t["user_model"] = time.perf_counter() - t1
    if "robust" in by_part:
        out.robust = by_part["robust"]
        if "mu" in parts and out.robust and spec.robust.mu_points > 0:
            row = min(out.robust, key=lambda r: r.lowest.point.value if r.lowest.point else np.inf)
            (res, _, dt), = run_tasks(run, [["mu", row]], executor=executor, keys=[["mu", row.state]],
                                      store=store, desc="mu at the critical Mach")
            out.mu_at_critical = res
            t["mu"] = dt
    if "fuel_sweep" in by_part:
        out.fuel_sweep = merge_fuel_sweeps(by_part["fuel_sweep"])
    t["total"] = time.perf_counter() - t0
    out.timings_s = t
    return out
