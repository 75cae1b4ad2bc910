"""Transonic-dip study of the Eastep & Olsen (1980) rectangular wing: k-method over Mach, four aero models, mu-k.

Aerodynamics: strip theory with Prandtl-Glauert, strip theory with the finite-span (Helmbold) lift
slope, doublet lattice (all over ``[dip] machs``) and the paper's tabulated transonic coefficients
(Mach 0.85, 0.875; k <= 0.2). mu-k (:func:`~lft_builders.transonic.mu_k.mu_k_flutter`) at the
transonic Mach numbers; where an admissible set is already unstable at the table's largest k the
report says that there is no robust flutter speed, and what is certified instead.

Study file (TOML)::

    [study]
    case = "transonic-wing"
    title = "..."
    frequencies = "paper"            # "paper" | "galerkin" | "exact"
    interpretation = "pinned"        # Table 1 reading: "pinned" | "as-printed"
    mass_ratio = 166.28

    [dip]
    machs = [0.3, 0.5, 0.7, 0.8, 0.85, 0.875]   # strip and DLM Mach numbers
    k_max = 0.4                      # linear-theory k range [0, k_max]

    [mu_k]
    machs = [0.85, 0.875]            # transonic Mach numbers (the table's)
    cm_percent = 20                  # +- on C_Mtheta
    disc = 0.2                       # complex disc radius on the increment over DLM
    speed_max_mps = 300
    n_dm = 3
    n_phase = 8
    max_depth = 2                    # k-interval splits where certification fails

Examples
--------
>>> r = kmethod_flutter_point(*_demo_inputs())
>>> r["in_table_range"], round(r["speed_mps"], 1)
(True, 111.7)
"""

from __future__ import annotations

import json
import time
import warnings

import numpy as np

from lft_builders.flutter import k_method
from lft_builders.transonic.mu_k import mu_k_flutter
from lft_builders.cases.transonic_wing import RectangularWing, linear_gaf, table1_gaf
from lft_builders.study.output import staged_report

__all__ = ["kmethod_flutter_point", "flutter_vs_mach", "run_transonic_study", "write_transonic_report",
           "validate_transonic_study"]

_KEYS = {"study": {"case", "title", "frequencies", "interpretation", "mass_ratio"},
         "dip": {"machs", "k_max"},
         "mu_k": {"machs", "cm_percent", "disc", "speed_max_mps", "n_dm", "n_phase", "max_depth"}}


def _demo_inputs():
    w = RectangularWing.eastep_olsen()
    t = table1_gaf(w)
    return w.modal_model(), t, w.rho_kgm3(), 0.85


def kmethod_flutter_point(modal, table, rho_kgm3: float, mach=None, n_k: int = 200) -> dict:
    """k-method flutter point on the table's positive k range, with an honest range flag.

    Parameters
    ----------
    modal : ModalModel
    table : GAFTable
    rho_kgm3 : float
    mach : float, optional
    n_k : int
        Reduced frequencies (log-spaced from k_max/20 to the table's k_max).

    Returns
    -------
    dict
        ``speed_mps``, ``omega_rad_s``, ``k`` (NaN if no crossing in range), ``in_table_range``,
        ``warning`` (text when a branch is already unstable at the table's largest k, i.e. the
        flutter k lies above the table and the speed is not determined; never clipped), ``k_max``.
    """
    kmax = float(table.k[-1])
    r = k_method(modal, table, np.geomspace(kmax / 20, kmax, n_k), rho_kgm3=rho_kgm3, mach=mach)
    out = {"k_max": kmax, "warning": None}
    if r.unstable_at_start:
        m = r.unstable_at_start[0]
        V0 = float(r.speed_mps[m, 0])
        out.update(speed_mps=float("nan"), omega_rad_s=float("nan"), k=float("nan"), in_table_range=False,
                   speed_below_mps=V0,
                   warning=f"Mach {mach}: branch '{r.mode_names[m]}' is unstable already at the table's "
                           f"largest k = {kmax:g} (V = {V0:.1f} m/s): the flutter k lies above the table, "
                           f"the flutter speed is not determined from it (no extrapolation)")
        warnings.warn(out["warning"], stacklevel=2)
        return out
    f = r.flutter
    if f is None:
        out.update(speed_mps=float("nan"), omega_rad_s=float("nan"), k=float("nan"), in_table_range=False,
                   warning=f"Mach {mach}: no flutter crossing for k in [{kmax / 20:g}, {kmax:g}]")
        return out
    out.update(speed_mps=f.speed_mps, omega_rad_s=2 * np.pi * f.frequency_hz, k=f.k, in_table_range=True)
    return out


def flutter_vs_mach(wing: RectangularWing, machs, aero: str, *, rho_kgm3: float, k_max: float = 0.4,
                    n_k_table: int = 21) -> list[dict]:
    """k-method flutter point per Mach with strip theory (+ Prandtl-Glauert) or DLM aerodynamics.

    Parameters
    ----------
    wing : RectangularWing
        The Eastep & Olsen (1980) wing.
    machs : sequence of float
        Mach numbers.
    aero : {"strip", "strip-ar", "dlm"}
        Linear aerodynamic theory (:func:`~lft_builders.cases.transonic_wing.linear_gaf`).
    rho_kgm3 : float
        Air density [kg/m^3].
    k_max : float
        Upper end of the tabulated reduced frequencies ``[0, k_max]``.
    n_k_table : int
        Number of tabulated reduced frequencies.

    Returns
    -------
    list of dict
        One flutter point per Mach (:func:`kmethod_flutter_point` plus ``mach``).
    """
    tab = linear_gaf(wing, machs, np.linspace(0.0, k_max, n_k_table), aero)
    mm = wing.modal_model()
    return [dict(mach=float(m), **kmethod_flutter_point(mm, tab, rho_kgm3, float(m))) for m in tab.mach]


def _check_keys(cfg):
    for table, keys in cfg.items():
        if table not in _KEYS:
            raise KeyError(f"transonic study: unknown table [{table}] (known: {sorted(_KEYS)})")
        bad = set(keys) - _KEYS[table]
        if bad:
            raise KeyError(f"transonic study: [{table}] unknown key(s) {sorted(bad)} (known: {sorted(_KEYS[table])})")


def validate_transonic_study(cfg: dict, source: str | None = None) -> None:
    """Check a parsed transonic study file before any computation.

    Parameters
    ----------
    cfg : dict
        Parsed study file (module docstring).
    source : str, optional
        The file's name: messages start with it (and every error is then a StudyFileError).

    Raises
    ------
    KeyError
        An unknown table or key (without ``source``).
    StudyFileError
        A value that is not a finite number of the right kind, or out of range (names table and key).
    """
    if source is None:
        _check_keys(cfg)
        _check_values(cfg)
        return
    from lft_builders.study.values import StudyFileError

    try:
        validate_transonic_study(cfg)
    except (StudyFileError, KeyError) as exc:
        raise StudyFileError(f"{source}: {exc.args[0] if exc.args else exc}") from None


def _check_values(cfg):
    """Every number of the file finite, of the right kind and in range (before computing)."""
    from lft_builders.study.values import StudyFileError, plain, range_check

    def num(table, key, lo, hi, kind=float, lo_open=True):
        if key in cfg.get(table, {}):
            range_check(table, key, plain(table, key, cfg[table][key], kind), lo, hi, lo_open=lo_open)

    num("study", "mass_ratio", 0.0, None)
    num("dip", "k_max", 0.0, 10.0)
    for key, lo, hi in (("cm_percent", 0.0, 100.0), ("disc", 0.0, 10.0)):
        num("mu_k", key, lo, hi, lo_open=False)
    num("mu_k", "speed_max_mps", 0.0, None)
    for key, lo, hi in (("n_dm", 1, 50), ("n_phase", 1, 360), ("max_depth", 0, 10)):
        num("mu_k", key, lo, hi, int, lo_open=False)
    for table, lo, hi in (("dip", 0.0, 0.99), ("mu_k", 0.85, 0.875)):  # mu-k: the transonic table's Machs
        if "machs" not in cfg.get(table, {}):
            continue
        ms = cfg[table]["machs"]
        if not isinstance(ms, list) or not ms:
            raise StudyFileError(f"[{table}] machs: expected a non-empty list of Mach numbers, got {ms!r}")
        for m in ms:
            range_check(table, "machs", plain(table, "machs", m), lo, hi, lo_open=table == "dip")


def _plot(rows, out_png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for name, mk in (("strip", "o-"), ("strip-ar", "o--"), ("dlm", "s-"), ("table1", "D")):
        pts = [r for r in rows.get(name, []) if np.isfinite(r["speed_mps"])]
        lab = {"strip": "strip theory + Prandtl-Glauert", "strip-ar": "strip theory, finite-span lift slope",
               "dlm": "doublet lattice", "table1": "transonic table (Eastep & Olsen)"}[name]
        col = {"strip": "C0", "strip-ar": "C1", "dlm": "C2", "table1": "C4"}[name]
        a1.plot([p["mach"] for p in pts], [p["speed_mps"] for p in pts], mk, color=col, label=lab)
        a2.plot([p["mach"] for p in pts], [p["omega_rad_s"] for p in pts], mk, color=col, label=lab)
        for r in rows.get(name, []):
            if not np.isfinite(r["speed_mps"]) and "speed_below_mps" in r:
                a1.plot([r["mach"]], [r["speed_below_mps"]], "x", color="C4", ms=8)
                a1.annotate(f"table: a branch is unstable at k = {r['k_max']:g}\n(V = {r['speed_below_mps']:.0f} m/s); "
                            "flutter k above the table", xy=(r["mach"], r["speed_below_mps"]),
                            xytext=(r["mach"] - 0.3, r["speed_below_mps"] + 12), fontsize=7, color="C4",
                            arrowprops={"arrowstyle": "->", "color": "C4"})
    for mk in rows.get("mu_k", []):
        if mk["certified"]:
            robust = mk["flutter_speed_mps"] is not None
            a1.plot([mk["mach"]], [mk["speed_mps"]], "v", color="C3", ms=9, mfc="C3" if robust else "none",
                    label="mu-k robust flutter speed" if robust else "mu-k: no flutter with k <= 0.2 below "
                                                                      "(not a flutter speed)")
    a1.set_xlabel("Mach")
    a1.set_ylabel("flutter speed [m/s]")
    a2.set_xlabel("Mach")
    a2.set_ylabel("flutter frequency [rad/s]")
    a1.legend(fontsize=7)
    a1.grid(True)
    a2.grid(True)
    fig.tight_layout()
    fig.savefig(out_png, dpi=120)
    plt.close(fig)


def run_transonic_study(cfg: dict, out_dir, *, force: bool = False) -> dict:
    """Run the study described by the parsed TOML ``cfg``; write report.json and transonic_dip.png.

    Parameters
    ----------
    cfg : dict
        Parsed study file (module docstring).
    out_dir : str or Path or None
        Output folder, written whole with a manifest (:func:`lft_builders.study.output.staged_report`);
        None: nothing written.
    force : bool
        Replace a non-empty folder that is not a previous mulft report.

    Returns
    -------
    dict
        The report (also in ``out_dir/report.json``) and ``files``.
    """
    validate_transonic_study(cfg)
    st, dip, muk = cfg.get("study", {}), cfg.get("dip", {}), cfg.get("mu_k", {})
    t0 = time.perf_counter()
    wing = RectangularWing.eastep_olsen(st.get("frequencies", "paper"))
    rho = wing.rho_kgm3(float(st.get("mass_ratio", 166.28)))
    mm = wing.modal_model()
    machs = [float(m) for m in dip.get("machs", [0.3, 0.5, 0.7, 0.8, 0.85, 0.875])]
    kmax = float(dip.get("k_max", 0.4))
    rows = {name: flutter_vs_mach(wing, machs, name, rho_kgm3=rho, k_max=kmax) for name in ("strip", "strip-ar", "dlm")}
    tab = table1_gaf(wing, st.get("interpretation", "pinned"))
    rows["table1"] = [dict(mach=float(m), **kmethod_flutter_point(mm, tab, rho, float(m))) for m in tab.mach]
    t1 = time.perf_counter()
    ref = linear_gaf(wing, tab.mach, tab.k, "dlm")
    rows["mu_k"] = []
    for m in muk.get("machs", [0.85, 0.875]):
        r = mu_k_flutter(mm, tab, float(m), rho_kgm3=rho, speed_max_mps=float(muk.get("speed_max_mps", 300.0)),
                         cm_percent=float(muk.get("cm_percent", 20.0)), disc=float(muk.get("disc", 0.2)),
                         reference=ref, n_dm=int(muk.get("n_dm", 3)), n_phase=int(muk.get("n_phase", 8)),
                         max_depth=int(muk.get("max_depth", 2)))
        d = r.to_dict()
        if d["flutter_speed_mps"] is None and d["edge_unstable_mps"] is not None:
            d["caveat"] = (f"no robust flutter speed at Mach {m:g} from this table: an admissible coefficient set "
                           f"is already unstable (g > 0) at the table's largest k = {r.k_range[1]:g} at "
                           f"{d['edge_unstable_mps']:.1f} m/s, so its flutter point lies at k above the table; "
                           f"certified only: no zero-damping point with k in [{r.k_range[0]:g}, {r.k_range[1]:g}] "
                           f"below {d['speed_mps']:.1f} m/s")
        rows["mu_k"].append(d)
    t2 = time.perf_counter()
    rep = {"title": st.get("title", "transonic dip"), "wing": wing.to_dict(), "rho_kgm3": rho,
           "mass_ratio": wing.mass_ratio(rho), "table_interpretation": tab.meta["interpretation"],
           "flutter": rows, "timings_s": {"k_method": t1 - t0, "mu_k": t2 - t1}}
    if out_dir is not None:
        write_transonic_report(rep, out_dir, force=force)
    return rep


def write_transonic_report(rep: dict, out_dir, *, force: bool = False) -> dict:
    """Write a transonic study's ``report.json`` and ``transonic_dip.png`` into ``out_dir``, atomically.

    Parameters
    ----------
    rep : dict
        The report of :func:`run_transonic_study` (its ``files`` entry is set).
    out_dir : str or Path
        Output folder, written whole with a manifest (:func:`lft_builders.study.output.staged_report`).
    force : bool
        Replace a non-empty folder that is not a previous mulft report.

    Returns
    -------
    dict
        ``report`` (path) and ``png`` (list of paths), as after the swap.
    """
    with staged_report(out_dir, kind="transonic", force=force) as stage:
        out = stage.dir
        _plot(rep["flutter"], out / "transonic_dip.png")
        rep["files"] = stage.final({"report": str(out / "report.json"), "png": [str(out / "transonic_dip.png")]})
        (out / "report.json").write_text(json.dumps(rep, indent=1, default=str))
    return rep["files"]


def summary(rep: dict) -> str:
    """Plain-text summary of :func:`run_transonic_study`'s report."""
    lines = [rep["title"], f"rho = {rep['rho_kgm3']:.4f} kg/m^3 (mass ratio {rep['mass_ratio']:.2f})"]
    for name in ("strip", "strip-ar", "dlm", "table1"):
        for r in rep["flutter"].get(name, []):
            v = r["speed_mps"]
            txt = (f"{v:7.1f} m/s  {r['omega_rad_s']:6.2f} rad/s  k {r['k']:.3f}" if np.isfinite(v)
                   else f"not determined: {r['warning']}")
            lines.append(f"  {name:8s} Mach {r['mach']:.3f}: {txt}")
    for r in rep["flutter"]["mu_k"]:
        what = ("robust flutter speed" if r["flutter_speed_mps"] is not None
                else f"NO robust flutter speed; k <= {r['k_range'][1]:g} only")
        fv = (lambda x, scale=1.0: "n/a" if x is None else f"{scale * x:.2f}")
        lines.append(f"  mu-k   Mach {r['mach']}: {what}: certified {fv(r['speed_mps'])} m/s, reached "
                     f"{fv(r['reached_speed_mps'])} m/s (gap {fv(r['gap'], 100)} %), worst {r['worst']}, "
                     f"brute-force min {r['samples_min_mps']} m/s ({r['n_samples']} samples, {r['n_mu']} mu calls)"
                     + (f"\n    caveat: {r['caveat']}" if r.get("caveat") else ""))
    return "\n".join(lines)
