"""Gust-response study of the launcher surrogate from a TOML study file (``[gust]`` table).

Runs, for the open launcher surrogate (:mod:`lft_builders.cases.launcher`): the gust frequency response
of every output, the time responses to the given gust profiles by FFT (tables) and by state-space
simulation, tuned 1-cos gusts, continuous turbulence, the matched-filter worst gust of one output
(the launch-vehicle study's Fig. 14) and the certified worst-case gain over the damping and
dynamic-pressure box with the searched worst matched peak. Writes ``report.json`` and PNG plots.

The study file::

    [study]
    title = "..."
    case = "launcher"

    [gust]
    output = 1                 # index into the launcher outputs (nose acc., payload acc., moment)
    band_hz = 50.0             # analysis band of the matched filter / worst-case gain channel
    dt_s = 0.0048
    n_samples = 4096

    [gust.profiles.long]       # trapezoids: peak_mps, rise_s, hold_s, start_s
    ...
    [gust.discrete]            # gradients_m, amplitude_mps
    [gust.turbulence]          # sigma_mps, scale_m, kind
    [gust.uncertain]           # zeta = [lo, hi], q_percent, rtol
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from mulft.serialize import json_tree

__all__ = ["GustStudyResult", "run_gust_study", "parse_gust_study"]

_GUST_KEYS = {"output", "band_hz", "dt_s", "n_samples", "profiles", "discrete", "turbulence",
              "uncertain", "penetration"}


class GustStudyError(ValueError):
    """Invalid gust study file."""


def _num(table, key, v, lo=None, hi=None, kind=float):
    if isinstance(v, bool):
        raise GustStudyError(f"[{table}] {key}: expected a number, got {v!r}")
    try:
        x = kind(v)
    except (TypeError, ValueError, OverflowError):  # OverflowError: int(inf)
        raise GustStudyError(f"[{table}] {key}: expected a finite number, got {v!r}") from None
    if kind is int and x != v:
        raise GustStudyError(f"[{table}] {key}: expected an integer, got {v!r}")
    if (lo is not None and x <= lo) or (hi is not None and x > hi) or not np.isfinite(x):
        raise GustStudyError(f"[{table}] {key}: {x} outside ({lo}, {hi}]")
    return x


def parse_gust_study(data: dict) -> dict:
    """Validate a parsed study dict; returns the options with defaults filled in.

    Parameters
    ----------
    data : dict
        Parsed TOML study file: ``[study]`` (``case`` must be ``"launcher"``) and ``[gust]`` with
        the keys shown in the module docstring.

    Returns
    -------
    dict
        Options: ``title``, ``output``, ``band_hz``, ``dt_s``, ``n_samples``, ``profiles``,
        ``gradients_m``, ``discrete_amplitude_mps``, ``turbulence``, ``uncertain``.

    Raises
    ------
    GustStudyError
        Missing ``[gust]``, unknown key, or a value out of range (named in the message).
    """
    st = data.get("study", {})
    if st.get("case", "launcher") != "launcher":
        raise GustStudyError(f"[study] case: gust studies run on the 'launcher' case, got {st['case']!r}")
    g = data.get("gust")
    if not isinstance(g, dict):
        raise GustStudyError("missing table [gust]")
    bad = sorted(set(g) - _GUST_KEYS)
    if bad:
        raise GustStudyError(f"[gust] unknown key(s) {bad}; allowed: {sorted(_GUST_KEYS)}")
    o = {"title": st.get("title", "launcher gust study"),
         "output": int(_num("gust", "output", g.get("output", 1), -1, 2, int)),
         "band_hz": _num("gust", "band_hz", g.get("band_hz", 50.0), 0),
         "dt_s": _num("gust", "dt_s", g.get("dt_s", 0.0048), 0, 0.1),
         "n_samples": int(_num("gust", "n_samples", g.get("n_samples", 4096), 15, 2**20, int)),
         "profiles": {}}
    for name, p in (g.get("profiles") or {"long": {}}).items():
        if not isinstance(p, dict):
            raise GustStudyError(f"[gust.profiles.{name}] must be a table")
        tb = f"gust.profiles.{name}"
        o["profiles"][name] = {"peak_mps": _num(tb, "peak_mps", p.get("peak_mps", 4.5), 0),
                               "rise_s": _num(tb, "rise_s", p.get("rise_s", 0.5), 0),
                               "hold_s": _num(tb, "hold_s", p.get("hold_s", 1.0), -1e-300),
                               "start_s": _num(tb, "start_s", p.get("start_s", 0.2), -1e-300)}
    d = g.get("discrete", {})
    o["gradients_m"] = [float(x) for x in d.get("gradients_m", np.geomspace(9.0, 400.0, 10))]
    o["discrete_amplitude_mps"] = _num("gust.discrete", "amplitude_mps", d.get("amplitude_mps", 4.5), 0)
    t = g.get("turbulence", {})
    o["turbulence"] = {"sigma_mps": _num("gust.turbulence", "sigma_mps", t.get("sigma_mps", 1.0), 0),
                       "scale_m": _num("gust.turbulence", "scale_m", t.get("scale_m", 762.0), 0),
                       "kind": str(t.get("kind", "von_karman"))}
    if o["turbulence"]["kind"] not in ("von_karman", "dryden"):
        raise GustStudyError("[gust.turbulence] kind: 'von_karman' or 'dryden'")
    u = g.get("uncertain", {})
    z = u.get("zeta", [0.005, 0.015])
    if not (isinstance(z, list) and len(z) == 2 and 0 < z[0] < z[1] < 1):
        raise GustStudyError(f"[gust.uncertain] zeta: expected [lo, hi] with 0 < lo < hi < 1, got {z!r}")
    o["uncertain"] = {"zeta": [float(z[0]), float(z[1])],
                      "q_percent": _num("gust.uncertain", "q_percent", u.get("q_percent", 10.0), 0, 50),
                      "rtol": _num("gust.uncertain", "rtol", u.get("rtol", 0.01), 0, 0.5)}
    return o


@dataclass
class GustStudyResult:
    """Everything the gust study computed (each part has its own ``to_dict``).

    Attributes
    ----------
    title : str
        Study title (``[study] title``).
    launcher : Launcher
        The launcher surrogate analysed (:mod:`lft_builders.cases.launcher`).
    frequency : FrequencyResponse
        Gust frequency response of every output, from the tables.
    time : dict of str to TimeResponse
        Response to each ``[gust.profiles]`` profile, by profile name.
    discrete : DiscreteGustTuning
        Tuned 1-cos gusts over ``gradients_m``.
    turbulence : ContinuousTurbulence
        rms and ``N0`` of the band-limited outputs in continuous turbulence.
    matched : GustMatchedFilter
        Matched-filter worst gust of the chosen output for the first profile's energy.
    worst_gain : WorstCaseGain
        Certified worst-case gain of that channel over the damping and dynamic-pressure box.
    worst_matched : WorstMatchedPeak
        Searched worst matched peak over the same box (a lower bound).
    worst_gain_recheck : float
        ``|H|`` of the physical launcher model rebuilt at the worst parameter set and frequency
        (independent of the LFT; NaN when not computed).
    timings_s : dict
        Wall-clock time of each stage [s], by stage name.
    files : dict
        What :meth:`write` wrote: ``report`` (path of report.json) and ``png`` (list of paths).
    """

    title: str
    launcher: object
    frequency: object
    time: dict
    discrete: object
    turbulence: object
    matched: object
    worst_gain: object
    worst_matched: object
    worst_gain_recheck: float = float("nan")
    timings_s: dict = field(default_factory=dict)
    files: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"title": self.title, "launcher": self.launcher.to_dict(),
                "frequency_response_peaks": self.frequency.to_dict()["peaks"],
                "time_responses": {k: v.to_dict() for k, v in self.time.items()},
                "discrete_gusts": self.discrete.to_dict(), "turbulence": self.turbulence.to_dict(),
                "matched_filter": self.matched.to_dict(),
                "worst_case_gain": {**self.worst_gain.to_dict(),
                                    "recheck_gain": self.worst_gain_recheck},
                "worst_matched_peak": self.worst_matched.to_dict(), "timings_s": self.timings_s}

    def summary(self) -> str:
        lv, m, w, wm = self.launcher, self.matched, self.worst_gain, self.worst_matched
        lines = [self.title, "=" * len(self.title),
                 "open launcher surrogate (NOT the published vehicle); frequency ratios "
                 + ", ".join(f"{r:.2f}" for r in lv.frequency_ratios())
                 + f"; f1 = {lv.natural_frequencies_hz()[0]:.2f} Hz",
                 "gust frequency response peaks (per m/s of gust):"]
        lines += [f"  {nm}: |H| = {h:.4g} at {f:.2f} Hz" for nm, h, f in self.frequency.peaks()]
        for name, tr in self.time.items():
            lines.append(f"profile '{name}': peaks " + ", ".join(f"{p:.4g}" for p in tr.peak)
                         + "; FFT vs state space max diff " + ", ".join(f"{a:.2%}" for a in tr.agreement))
        d = self.discrete
        lines.append("tuned 1-cos gusts: " + ", ".join(
            f"{nm.split(' [')[0]} {p:.4g} at H = {h:.1f} m" for nm, p, h in
            zip(d.output_names, d.tuned_peak, d.tuned_gradient_m)))
        t = self.turbulence
        lines.append(f"{t.kind} turbulence (sigma {t.sigma_mps} m/s, L {t.scale_m} m): rms "
                     + ", ".join(f"{r:.4g}" for r in t.rms) + "; N0 "
                     + ", ".join(f"{n:.2f} Hz" for n in t.n0_hz))
        lines += [f"matched filter ({m.output_name}): E = {m.energy_m2ps:.4g} m^2/s, ||h||_2 = "
                  f"{m.h2_norm:.4g}, predicted peak {m.peak_predicted:.4g}, simulated "
                  f"{m.peak_simulated:.4g}, given gust peak {m.peak_given:.4g} "
                  f"(x{m.amplification:.2f})",
                  f"worst-case gain over the box: {'certified' if w.certified else 'NOT certified'} "
                  f"upper {w.upper:.5g}, verified lower {w.lower:.5g} (gap {w.gap:.2%}) at "
                  + ", ".join(f"{k} = {v:.5g}" for k, v in w.worst_values.items())
                  + f", {w.worst_omega_rad_s / (2 * np.pi):.3f} Hz (physical model there: "
                  f"{self.worst_gain_recheck:.5g}); nominal {w.nominal_gain:.5g}",
                  f"worst matched peak over the box (search, not certified): {wm.peak:.4g} "
                  f"(nominal {wm.nominal_peak:.4g}) at "
                  + ", ".join(f"{k} = {v:.5g}" for k, v in wm.worst_values.items())]
        return "\n".join(lines)

    def write(self, out_dir, *, force: bool = False) -> dict:
        """report.json and PNG plots in ``out_dir``, written whole with a manifest.

        Parameters
        ----------
        out_dir : str or Path
            Output folder (:func:`lft_builders.study.output.staged_report`).
        force : bool
            Replace a non-empty folder that is not a previous mulft report.

        Returns
        -------
        dict
            ``report`` (path of report.json) and ``png`` (list of paths), as after the swap.
        """
        from lft_builders.study.output import staged_report

        with staged_report(out_dir, kind="gust", force=force) as stage:
            files = stage.final(self._write_files(stage.dir))
        return files

    def _write_files(self, out: Path) -> dict:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        files = {"report": str(out / "report.json"), "png": []}
        with open(files["report"], "w") as fh:
            json.dump(json_tree(self.to_dict()), fh, indent=1)
        plots = [("frequency_response.png", lambda ax: self.frequency.plot(ax)),
                 ("discrete_gusts.png", lambda ax: self.discrete.plot(ax)),
                 ("worst_case_gain.png", lambda ax: self.worst_gain.plot(ax))]
        for name, tr in self.time.items():
            plots.append((f"time_{name}.png", lambda ax, tr=tr: tr.plot(ax, output=1)))
        for fname, fn in plots:
            fig, ax = plt.subplots(figsize=(7, 4))
            fn(ax)
            fig.tight_layout()
            fig.savefig(out / fname, dpi=110)
            plt.close(fig)
            files["png"].append(str(out / fname))
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
        self.matched.plot(ax)
        fig.tight_layout()
        fig.savefig(out / "matched_filter_fig14.png", dpi=110)
        plt.close(fig)
        files["png"].append(str(out / "matched_filter_fig14.png"))
        return files



def run_gust_study(data: dict, out_dir=None) -> GustStudyResult:
    """Run the gust study of a parsed TOML dict (see the module docstring); write it if ``out_dir``.

    Parameters
    ----------
    data : dict
        Parsed study file with ``[study]`` and ``[gust]``.
    out_dir : path, optional
        Where to write ``report.json`` and the PNGs.

    Returns
    -------
    GustStudyResult
    """
    from mulft import Parameter
    from mulft.affine import affine_state_space
    from mulft.worst_case_gain import worst_case_gain

    from lft_builders.cases.launcher import REFERENCE_CONDITION, Launcher
    from lft_builders.gust.loads import continuous_turbulence, tuned_discrete_gust
    from lft_builders.gust.matched import gust_matched_filter, worst_matched_peak
    from lft_builders.gust.response import frequency_response, time_response, trapezoid_profile

    o = parse_gust_study(data)
    tm = {}
    t0 = time.perf_counter()
    lv = Launcher()
    gss = lv.gust_model()
    table, gust = lv.aero_tables(np.linspace(0.0, 4.0, 9))
    mm = lv.modal_model()
    w = np.linspace(0.0, 2 * np.pi * 25.0, 2001)
    fr = frequency_response(gss, w, modal=mm, table=table, gust=gust)
    t = np.arange(o["n_samples"]) * o["dt_s"]
    profiles = {n: trapezoid_profile(t, **p) for n, p in o["profiles"].items()}
    tr = {n: time_response(gss, t, u, modal=mm, table=table, gust=gust) for n, u in profiles.items()}
    tm["responses"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    disc = tuned_discrete_gust(gss, o["gradients_m"], amplitude_mps=o["discrete_amplitude_mps"])
    tm["discrete"] = time.perf_counter() - t1
    out, band = o["output"], o["band_hz"]
    chan = lv.gust_model(band_hz=band, outputs=[out])
    tb = continuous_turbulence(lv.gust_model(band_hz=band), **o["turbulence"])
    # the matched filter on a 4x finer grid: the band filter's poles need the resolution
    tf = np.arange(4 * o["n_samples"]) * (o["dt_s"] / 4)
    first = trapezoid_profile(tf, **next(iter(o["profiles"].values())))
    mf = gust_matched_filter(chan, 0, tf, first)
    t2 = time.perf_counter()
    q0 = 0.5 * REFERENCE_CONDITION["rho_kgm3"] * REFERENCE_CONDITION["speed_mps"] ** 2
    u = o["uncertain"]
    zl, zh = u["zeta"]
    f = u["q_percent"] / 100
    pars = [Parameter("zeta", 0.5 * (zl + zh), zl, zh), Parameter("q_pa", q0, (1 - f) * q0, (1 + f) * q0)]

    def build(v):
        return lv.gust_model(damping_zeta=v["zeta"], q_pa=v["q_pa"], band_hz=band, outputs=[out])

    def matrices(v):
        g = build(v)
        return np.block([[g.a, g.b], [g.c, g.d]])

    usys = affine_state_space(matrices, pars, n_states=chan.a.shape[0])
    wg = worst_case_gain(usys, rtol=u["rtol"])
    # the worst set re-checked on the physical model (rebuilt from the launcher, not the LFT)
    recheck = float(np.abs(build(wg.worst_values).freqresp([wg.worst_omega_rad_s])[0, 0]))
    tm["worst_case_gain"] = time.perf_counter() - t2
    wm = worst_matched_peak(build, pars, 0, mf.energy_m2ps, start=wg.worst_values)
    tm["total"] = time.perf_counter() - t0
    res = GustStudyResult(o["title"], lv, fr, tr, disc, tb, mf, wg, wm, recheck, tm)
    if out_dir is not None:
        res.files = res.write(out_dir)
    return res


def run_gust_study_cli(data: dict, args) -> int:
    """``mulft study`` entry for files with a ``[gust]`` table.

    The report goes to ``--out`` or to ``<file stem>_report`` in the working directory.
    """
    from lft_builders.cli_errors import computing, emit_then_write
    from lft_builders.study.output import check_destination

    out = args.out or Path(args.file).stem + "_report"  # in the working directory
    force = getattr(args, "force", False)
    try:  # bad input: exit 2 before the folder check and the computation
        parse_gust_study(data)
    except GustStudyError as exc:
        raise GustStudyError(f"{Path(args.file).name}: {exc}") from None
    check_destination(out, force=force, keep=[args.file])
    with computing("gust study"):
        res = run_gust_study(data)

    def emit(payload, text, as_json):
        print(json.dumps(json_tree(payload), indent=1) if as_json else text)

    def write():
        res.files = res.write(out, force=force)
        return res.files

    emit_then_write(write, {"report": None, **res.to_dict()}, res.summary(), emit, getattr(args, "json", False))
    return 0
