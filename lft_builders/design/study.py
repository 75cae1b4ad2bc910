"""Run an optimisation study: baseline, SLSQP optimum, NSGA-II front, independent re-checks, report.

``mulft optimise FILE.toml --out DIR`` writes ``DIR/optimisation.json`` (everything, JSON-safe),
``DIR/designs.csv`` (every design the genetic algorithm evaluated), ``DIR/front.csv``, and the
figures ``designs.png`` (all designs, feasible or not, with the front: the form of Figs. 10 of
Mardanpour et al., "Optimization of HALE vehicle subject to flutter speed constraint") and
``power.png`` (front with power contours, the chosen design and the gradient optimum: their Fig. 11).

Checks (in ``checks``):

* every front design is re-checked by an independent p-k solve -- the design's own
  :class:`~lft_builders.structure.beam.BeamWing` (plies as mass on the elastic axis), its own modes,
  the strip-theory table of :func:`lft_builders.aero.theodorsen.strip_theory_gaf` and
  :func:`lft_builders.flutter.pk.pk_method` -- flutter-free up to the required speed;
* the front is non-dominated;
* the SLSQP optimum lies on or near the front: its power is within 1 % of the front's lowest power
  and no front design dominates it by more than 1 % of the front's objective ranges;
* ``chosen_certified`` (``[robust] enabled``): the chosen design's mu-certified lowest flutter
  speed over the stiffness (and mass) box of :mod:`lft_builders.design.robust` meets the required
  speed, and the p-k method at the box corners agrees with it.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lft_builders.design.optimise import mass_drag_front, minimise_power
from lft_builders.design.robust import certified_flutter_speed
from lft_builders.design.tasks import CertifyDesign, EvaluateDesign
from lft_builders.study.blas import blas_thread_limit
from mulft.execution import run_tasks
from mulft.pareto import non_dominated

__all__ = ["OptimisationResult", "run_optimisation", "independent_flutter_speed", "write_optimisation_report"]


def independent_flutter_speed(design, x, *, rho_kgm3: float, speed_max_mps: float, n_modes: int = 6,
                              n_speeds: int = 25, n_strips: int = 40) -> float:
    """Lowest flutter speed of design ``x`` by p-k on the design's own modes (NaN: none below the max).

    Parameters
    ----------
    design : BeamDesign
    x : (n,) array
    rho_kgm3 : float
    speed_max_mps : float
        Top of the speed sweep [m/s].
    n_modes, n_speeds, n_strips : int
        Modes of the design's own model, sweep points, strips of the aerodynamic table.

    Returns
    -------
    float
    """
    from lft_builders.aero.theodorsen import strip_theory_gaf
    from lft_builders.flutter.pk import pk_method

    wing = design.wing_at(x)
    mm = wing.modal_model(int(n_modes))
    b = wing.planform.mean_semi_chord_m()
    v = np.linspace(0.1 * speed_max_mps, speed_max_mps, int(n_speeds))
    k_max = 1.5 * mm.natural_frequencies_rad()[-1] * b / v[0]
    k = np.concatenate([[0.0], np.geomspace(1e-3, k_max, 60)])
    table = strip_theory_gaf(mm, k, n_strips=int(n_strips))
    res = pk_method(mm, table, v, rho_kgm3=rho_kgm3)
    return float(res.flutter_speed_mps)


@dataclass
class OptimisationResult:
    """Everything a study produced (see the module docstring).

    Attributes
    ----------
    baseline : DesignEvaluation
        The baseline design.
    gradient : GradientResult
        The SLSQP optimum.
    front : FrontResult
        All NSGA-II designs and their front.
    chosen : DesignEvaluation
        The least-power front design whose mu-certified flutter speed meets the requirement (the
        least-power front design when none of those tried does, or certification is off).
    table : list of dict
        Chosen design versus baseline and SLSQP optimum (``quantity``, ``baseline``, ``chosen``,
        ``slsqp``).
    checks : dict
        The checks of the module docstring, each with ``ok``.
    timings_s : dict
        Wall-clock time per stage [s].
    robust : dict
        The certified flutter speeds (:mod:`lft_builders.design.robust`): settings, baseline,
        every front design certified, the choice and why.
    """

    baseline: object
    gradient: object
    front: object
    chosen: object
    table: list
    checks: dict
    timings_s: dict
    robust: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return all(bool(v["ok"]) for v in self.checks.values())

    def to_dict(self) -> dict:
        return {"baseline": self.baseline.to_dict(), "gradient_optimum": self.gradient.to_dict(),
                "front": self.front.to_dict(), "chosen": self.chosen.to_dict(), "table": self.table,
                "checks": self.checks, "timings_s": self.timings_s, "robust": self.robust, "ok": self.ok}

    def summary(self) -> str:
        lines = [f"{'':<22}{'baseline':>15}{'chosen (GA)':>15}{'SLSQP':>15}"]
        for row in self.table:
            lines.append(f"{row['quantity']:<22}" + "".join(
                f"{('-' if row[k] is None else format(row[k], '.4g')) if not isinstance(row[k], str) else row[k]:>{w}}"
                for k, w in (("baseline", 15), ("chosen", 15), ("slsqp", 15))))
        lines.append("checks: " + ", ".join(f"{k} {'ok' if v['ok'] else 'FAILED'}" for k, v in self.checks.items()))
        return "\n".join(lines)


def run_optimisation(spec, *, progress: bool = False, executor=None) -> OptimisationResult:
    """Run the study of an :class:`~lft_builders.design.spec.OptimisationSpec`.

    Parameters
    ----------
    spec : OptimisationSpec
    progress : bool
        Print one line per stage.
    executor : executor, optional
        Anything with ``submit`` (:func:`mulft.execution.executor_from`): each genetic-algorithm
        generation and the certificates of the robust filter run as tasks on it
        (:mod:`lft_builders.design.tasks`); the result is the same as the serial run's (both use
        one BLAS thread: the matrices are small, where threads only add synchronisation).

    Returns
    -------
    OptimisationResult
    """
    with blas_thread_limit(1):
        return _run(spec, progress, executor)


def _run(spec, progress, executor):
    prob, d = spec.problem, spec.design
    t = {}
    t0 = time.perf_counter()
    base = prob.evaluate(d.baseline, keep=False)
    grad = minimise_power(prob, maxiter=spec.optimise["slsqp_maxiter"], n_starts=spec.optimise["slsqp_starts"],
                          seed=spec.optimise["seed"])
    t["slsqp"] = time.perf_counter() - t0
    if progress:
        print(f"SLSQP: power {grad.evaluation.power_w:.4g} W, flutter {grad.evaluation.flutter_speed_mps:.4g} m/s")
    t0 = time.perf_counter()
    batch = certify_batch = None
    if executor is not None:
        def batch(xs):
            return run_tasks(EvaluateDesign(spec.raw, spec.source), xs, executor=executor, desc="designs")

        def certify_batch(xs):
            return run_tasks(CertifyDesign(spec.raw, spec.source), xs, executor=executor, desc="certificates")
    front = mass_drag_front(prob, population=spec.optimise["population"],
                            generations=spec.optimise["generations"], seed=spec.optimise["seed"],
                            evaluate_batch=batch)
    t["nsga2"] = time.perf_counter() - t0
    if progress:
        print(f"NSGA-II: {len(front.evaluations)} designs, {front.front.size} on the front")
    fr = [front.evaluations[i] for i in front.front]
    if not fr:
        raise ValueError(f"{spec.source}: no feasible design found by the genetic algorithm")
    t0 = time.perf_counter()
    rc = spec.recheck
    kw = dict(rho_kgm3=prob.flutter.rho, speed_max_mps=prob.flutter.v_max, n_modes=rc["n_modes"],
              n_speeds=rc["n_speeds"], n_strips=rc["n_strips"])
    indep = [independent_flutter_speed(d, e.x, **kw) for e in fr]
    v_base = independent_flutter_speed(d, base.x, **kw)
    v_grad = independent_flutter_speed(d, grad.x, **kw)
    t["recheck"] = time.perf_counter() - t0
    free = [not (np.isfinite(v) and v < prob.v_req) for v in indep]
    t0 = time.perf_counter()
    ic, robust, cert = _robust_choice(spec, fr, free, progress, certify_batch)
    t["robust"] = time.perf_counter() - t0
    chosen = fr[ic]
    F = np.array([[e.added_mass_kg, e.drag_increment_n] for e in fr])
    checks = {
        "front_recheck_pk": {"ok": bool(all(free)), "n_front": len(fr), "n_flutter_free": int(sum(free)),
                             "independent_speeds_mps": [None if not np.isfinite(v) else v for v in indep],
                             "fixed_basis_speeds_mps": [e.flutter_speed_mps for e in fr]},
        "front_non_dominated": {"ok": bool(np.all(non_dominated(F)))},
        "gradient_on_front": _near_front(grad, fr, F),
    }
    if spec.robust.enabled:
        rc_ch = cert.get("chosen")
        checks["chosen_certified"] = {
            "ok": bool(rc_ch is not None and rc_ch.meets(prob.v_req) and rc_ch.pk_check_ok),
            "certified_speed_mps": None if rc_ch is None else rc_ch.certified_speed_mps,
            "speed_required_mps": prob.v_req,
            "pk_corners_ok": None if rc_ch is None else rc_ch.pk_check_ok}
    rows = []

    def row(q, fn):
        rows.append({"quantity": q, "baseline": fn(base, v_base, "baseline"), "chosen": fn(chosen, indep[ic], "chosen"),
                     "slsqp": fn(grad.evaluation, v_grad, "slsqp")})

    def certified(e, v, who):
        r = cert.get(who)
        if r is None:
            return "not computed"
        return r.certified_speed_mps if r.certified else "not certified"

    row("added mass [kg]", lambda e, v, w: e.added_mass_kg)
    row("drag [N]", lambda e, v, w: e.drag_n)
    row("power [W]", lambda e, v, w: e.power_w)
    row("V_f fixed basis [m/s]", lambda e, v, w: e.flutter_speed_mps if e.flutter_found else None)
    row("V_f p-k check [m/s]", lambda e, v, w: None if not np.isfinite(v) else v)
    row("V_f certified [m/s]", certified)
    row("V_f reached [m/s]", lambda e, v, w: None if w not in cert else cert[w].reached_speed_mps)
    return OptimisationResult(base, grad, front, chosen, rows, checks, t, robust)


def _robust_choice(spec, fr, free, progress, certify_batch=None):
    """The least-power front design whose certified flutter speed meets the requirement.

    Front designs are certified in order of increasing power (at most ``spec.robust_max_designs``,
    each also flutter-free by the independent p-k); the first that meets ``speed_required_mps`` is
    chosen. When none does (or certification is off), the least-power design is chosen and the
    status says so. The baseline is certified too (for the table). ``certify_batch`` (a list of
    design vectors -> their certificates, e.g. on an executor) certifies the baseline and all
    candidates at once; the report keeps the candidates up to the chosen one, as the serial run.
    """
    prob = spec.problem
    order = [int(i) for i in np.argsort([e.power_w for e in fr], kind="stable")]
    if not spec.robust.enabled:
        return order[0], {"enabled": False, "note": "certification switched off ([robust] enabled = false)"}, {}
    cand = [j for j in order if free[j]][: spec.robust_max_designs]
    if certify_batch is None:
        kw = dict(rho_kgm3=prob.flutter.rho, speed_max_mps=prob.flutter.v_max, settings=spec.robust)
        base = certified_flutter_speed(spec.design, spec.design.baseline, **kw)
        results = (certified_flutter_speed(spec.design, fr[i].x, **kw) for i in cand)  # lazy: stops at the pick
    else:
        base, *rest = certify_batch([spec.design.baseline] + [fr[i].x for i in cand])
        results = iter(rest)
    cert = {"baseline": base}
    tried, done, pick = [], {}, None
    for i, r in zip(cand, results):
        done[i] = r
        tried.append({"front_index": i, "power_w": fr[i].power_w, **r.to_dict()})
        if progress:
            print(f"certified flutter speed of front design {i}: "
                  f"{'not certified' if not r.certified else format(r.certified_speed_mps, '.4g') + ' m/s'}")
        if r.meets(prob.v_req) and r.pk_check_ok:
            pick = i
            break
    if pick is None:
        pick = order[0]
    if pick in done:
        cert["chosen"] = done[pick]
    note = (f"front design {pick} is the least-power design whose certified flutter speed meets "
            f"{prob.v_req} m/s" if "chosen" in cert and cert["chosen"].meets(prob.v_req) else
            f"no front design among the {len(tried)} least-power ones has a certified flutter speed of "
            f"{prob.v_req} m/s: the least-power design is shown")
    return pick, {"enabled": True, "settings": spec.robust.to_dict(), "baseline": cert["baseline"].to_dict(),
                  "front_designs_certified": tried, "chosen_front_index": pick, "note": note}, cert


def _near_front(grad, fr, F, rtol: float = 0.01) -> dict:
    """SLSQP optimum vs the GA front: power within ``rtol`` of the front's best, not dominated by
    any front design by more than ``rtol`` of the front's objective ranges."""
    g = grad.evaluation
    p_front = min(e.power_w for e in fr)
    span = np.maximum(F.max(axis=0) - F.min(axis=0), 1e-12 * np.maximum(1.0, np.abs(F).max(axis=0)))
    gp = np.array([g.added_mass_kg, g.drag_increment_n])
    excess = np.min(np.max((F - gp) / span, axis=1))  # < -rtol: some front design dominates clearly
    ok = bool(grad.success and abs(g.power_w - p_front) <= rtol * p_front and excess >= -rtol)
    return {"ok": ok, "slsqp_power_w": g.power_w, "front_min_power_w": p_front,
            "power_difference_percent": 100 * (g.power_w / p_front - 1), "dominance_excess": float(excess)}


def _csv(path, evals, names):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names + ["added_mass_kg", "cg_shift_m", "drag_n", "drag_increment_n", "power_w",
                            "flutter_speed_mps", "feasible"])
        for e in evals:
            w.writerow([f"{v:.10g}" for v in e.x] + [f"{e.added_mass_kg:.10g}", f"{e.cg_shift_m:.10g}",
                       f"{e.drag_n:.10g}", f"{e.drag_increment_n:.10g}", f"{e.power_w:.10g}",
                       f"{e.flutter_speed_mps:.10g}", int(e.feasible)])


def write_optimisation_report(res: OptimisationResult, spec, out_dir, *, force: bool = False) -> dict:
    """Write the JSON report, CSV tables and the two figures into ``out_dir``, atomically.

    Parameters
    ----------
    res : OptimisationResult
        The optimisation result.
    spec : OptimisationSpec
        The study it answers.
    out_dir : str or Path
        Output folder, written whole with a manifest (:func:`lft_builders.study.output.staged_report`).
    force : bool
        Replace a non-empty folder that is not a previous mulft report.

    Returns
    -------
    dict
        Paths written (``report``, ``csv``, ``png``).
    """
    from lft_builders.study.output import staged_report

    with staged_report(out_dir, kind="optimisation", force=force) as stage:
        files = stage.final(_write_files(res, spec, stage.dir))
    return files


def _write_files(res, spec, out: Path) -> dict:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = spec.design.names
    payload = {"source": spec.source, "design": spec.design.to_dict(), "variables": names,
               "speed_required_mps": spec.problem.v_req, **res.to_dict()}
    from mulft.serialize import json_tree

    (out / "optimisation.json").write_text(json.dumps(json_tree(payload), indent=2))
    _csv(out / "designs.csv", res.front.evaluations, names)
    _csv(out / "front.csv", [res.front.evaluations[i] for i in res.front.front], names)
    cr, p0 = spec.problem.cruise, spec.problem.baseline_cruise

    def power_of(dm, dd):  # P = V_c0 (m/m0)^1/2 (D0 + dD), exact for this cruise model
        return cr.speed0_mps * np.sqrt((cr.mass0_kg + dm) / cr.mass0_kg) * (p0["drag_n"] + dd)

    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    res.front.plot(ax)
    ax.set_title("all designs evaluated by NSGA-II")
    fig.savefig(out / "designs.png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    res.front.plot(ax, power_contours=power_of, chosen=res.chosen, gradient_optimum=res.gradient.evaluation)
    ax.set_title("Pareto front, cruise power contours")
    fig.savefig(out / "power.png", dpi=120, bbox_inches="tight")
    plt.close(fig)
    return {"report": str(out / "optimisation.json"), "csv": [str(out / "designs.csv"), str(out / "front.csv")],
            "png": [str(out / "designs.png"), str(out / "power.png")]}
