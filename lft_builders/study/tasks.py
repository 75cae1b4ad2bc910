"""A study as independent tasks: what runs where, and the pieces the runner puts back together.

:func:`lft_builders.study.runner.run_study` cuts a study into tasks that do not depend on each
other: the nominal comparison, one task per robust row (fuel state), one per fuel-sweep point, and
afterwards the mu picture at the critical row. They run on any executor through
:func:`mulft.execution.run_tasks`; each worker process builds the study's models once
(:func:`worker_context`) under the same BLAS thread limit as the serial run, so the numbers do not
depend on where a task ran. A task is keyed by its coordinates (``["robust", 2000.0]``) and the
study by :func:`study_namespace`, which is how ``--resume`` finds the finished ones.
"""

from __future__ import annotations

import numpy as np

from lft_builders.cases.heavy_store.sweep import FuelFlutterSweep
from lft_builders.study.context import StudyContext, structural_parameters
from mulft.execution import content_hash
from mulft.serialize import json_float

__all__ = ["study_namespace", "study_tasks", "worker_context", "merge_fuel_sweeps", "mu_at_critical"]

_CONTEXTS: dict = {}  # per process: study namespace -> StudyContext (models built once per worker)


def study_namespace(spec, parts, lft) -> str:
    """What a study's task results depend on: the specification, the parts, ``lft`` and the version.

    Parameters
    ----------
    spec : StudySpec
        The study.
    parts : sequence of str
        The parts run.
    lft : bool
        LFT-based numbers on or off.

    Returns
    -------
    str
        A hex digest (:func:`mulft.execution.content_hash`).
    """
    import mulft

    return content_hash({"study": spec.to_dict(), "parts": sorted(parts), "lft": bool(lft),
                         "mulft": mulft.__version__})


def worker_context(spec, namespace: str) -> StudyContext:
    """This process's :class:`StudyContext` of a study (built on the first task, then reused).

    Parameters
    ----------
    spec : StudySpec
        The study.
    namespace : str
        Its :func:`study_namespace` (the cache key).
    """
    if namespace not in _CONTEXTS:
        _CONTEXTS.clear()  # one study at a time per worker: models of older studies are dropped
        _CONTEXTS[namespace] = StudyContext(spec)
    return _CONTEXTS[namespace]


def study_tasks(ctx: StudyContext, parts) -> list:
    """The first-stage tasks of a study: ``("nominal",)``, ``("robust", fuel)``, ``("fuel_sweep", fuel)``.

    Parameters
    ----------
    ctx : StudyContext
        The study context.
    parts : sequence of str
        The parts to run (see :func:`lft_builders.study.runner.run_study`).

    Returns
    -------
    list of list
        JSON-like task coordinates (also their keys), in report order.
    """
    spec = ctx.spec
    tasks = []
    if "nominal" in parts:
        tasks.append(["nominal"])
    if "robust" in parts and spec.robust is not None and (spec.user_model is None or ctx.case(None).has_mach):
        states = [float(f) for f in spec.robust.fuel_lb] if ctx.entry.has_fuel else [None]
        tasks += [["robust", f] for f in states]
    if "fuel_sweep" in parts and spec.fuel_sweep_lb:
        tasks += [["fuel_sweep", float(f)] for f in spec.fuel_sweep_lb]
    return tasks


def merge_fuel_sweeps(points) -> FuelFlutterSweep:
    """One :class:`FuelFlutterSweep` from one-point sweeps (in the given order).

    Parameters
    ----------
    points : sequence of FuelFlutterSweep
        The points (each from :func:`lft_builders.study.parts.fuel_sweep` on one fuel state).

    Returns
    -------
    FuelFlutterSweep
        Columns concatenated; ``time_s`` is the sum of the points' times.
    """
    if not points:
        raise ValueError("no fuel-sweep points to merge")
    last = points[-1]

    def cat(name):
        cols = [getattr(p, name) for p in points]
        return None if any(c is None for c in cols) else np.concatenate([np.asarray(c, float) for c in cols])

    return FuelFlutterSweep(
        cat("fuel_lb"),
        [lab for p in points for lab in p.labels],
        tuple(last.mach_range),
        last.altitude_m,
        pk_mach=cat("pk_mach"),
        p_method_mach=cat("p_method_mach"),
        lft_mach=cat("lft_mach"),
        basis_lb=cat("basis_lb"),
        time_s=float(sum(p.time_s for p in points)),
        full_fuel_lb=last.full_fuel_lb,
        named_states=dict(last.named_states),
    )


def mu_at_critical(ctx, row) -> dict | None:
    """mu (structural blocks) vs frequency with the Mach block closed at the lowest robust Mach.

    Parameters
    ----------
    ctx : StudyContext
        The study context.
    row : RobustRow
        The critical robust row (lowest robust flutter Mach).

    Returns
    -------
    dict or None
        Frequencies, mu bounds and the flutter frequency (None: the row has no flutter point).
    """
    from mulft.plant import close_blocks
    from mulft.sweep import mu_sweep

    case = ctx.case(row.fuel_lb)
    structural, _ = structural_parameters(ctx.spec.robust, case, row.fuel_lb)
    flt = ctx.mach_lft(case, structural)
    pt = row.lowest.point
    if pt is None:
        return None
    p = flt.parameters[flt.flight]
    # a hair below the critical Mach: the nominal-parameter system is stable, mu peaks near 1
    mach = pt.value
    s = flt.system
    a, b, c, d, st = close_blocks(
        s.a, s.b_w, s.c_z, s.d_zw, s.structure, {flt.flight: (mach - p.center) / p.radius}
    )
    w0 = pt.omega_rad_s
    n = ctx.spec.robust.mu_points
    omega = np.unique(np.concatenate([np.linspace(0.6 * w0, 1.4 * w0, n), [w0]]))
    sw = mu_sweep((a, b, c, d, st), omega, progress=False, refine=False, lmi=False, tol=1e-2)
    return {
        "mach": float(mach),
        "state": row.state,
        "omega_rad_s": sw.omega.tolist(),
        "frequency_hz": (sw.omega / (2 * np.pi)).tolist(),
        "mu_upper": [json_float(x, inf_as=None) for x in sw.upper],
        "mu_lower": [json_float(x, inf_as=None) for x in sw.lower],
        "flutter_omega_rad_s": w0,
    }
