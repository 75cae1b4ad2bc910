"""Certificates behind the robust match-point bounds (used by :mod:`lft_builders.robust.margin`).

* Lowest flutter value, **lower bound**: :func:`certify_stable_from` -- skewed D-G mu
  (:func:`mulft.real.skewed.certified_skewed_margin`) on one-sided flight intervals from the start
  value, chained in segments: no admissible structural set flutters on the certified interval.
* Highest flutter value, **upper bound**: :func:`certify_unstable_everywhere` -- at one flight
  value every admissible set is unstable (D-G mu with the flight block closed, no eigenvalue on
  the imaginary axis over the box, an unstable centre; branch and bound on the box), so every set
  has fluttered at or below that value.

Both are proofs about the LFT, which equals the directly built state space identically (a rational
identity in the parameters); nothing outside the LFT's range is certified.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from lft_builders.robust.nominal import flight_range_bounds
from mulft.plant import close_blocks
from mulft.real.boxes import certify_skewed_boxes, certify_unstable_box

__all__ = ["StableBoxCertificate", "certify_stable_box", "certify_stable_from", "certify_unstable_everywhere",
           "certify_highest"]

def certify_stable_from(flt, start: float, value: float, mu_options: dict | None = None):
    """Certify that no admissible structural set flutters between ``start`` and a bound.

    Skewed D-G mu (:func:`mulft.real.skewed.certified_skewed_margin`, ``mode="one-sided"``): the flight
    block on ``[x_i, x_i + s_i]`` (re-centred there), the structural blocks over their whole box,
    D-G certificates on Hamiltonian frequency intervals covering ``[0, inf]``, the centre stable.
    Segments are chained: segment ``i`` starts at the certified end ``x_i`` of the previous one
    (``x_0 = start``) and aims at ``x_i + reach (value - x_i)``. Each certificate covers its own
    segment completely, so the union ``[start, x_n]`` is certified. A short segment near the
    flutter value loses little: the same relative loss in ``s`` costs less in the flight
    parameter, and the re-centred flight block is small there.

    Parameters
    ----------
    flt : FlutterLFT
    start : float
        Flight-parameter value the certificate starts from (physical units).
    value : float
        Target (e.g. the search's worst-case flutter value); nothing beyond it is examined.
    mu_options : dict, optional
        ``segments`` (default 2), ``reach`` (default 0.999: each segment aims 0.1 % of the remaining
        distance short of ``value``, so no certificate has to reach up to the crossing itself),
        ``gap`` (stop when ``value / x - 1 <= gap``, default 1e-4); the rest goes to
        :func:`mulft.real.skewed.certified_skewed_margin` (``rtol``, ``max_solves``, ``critical_omega``...).
        ``method="boxes"`` instead certifies fixed targets ``value (1 - g)`` for ``g`` in
        ``target_gaps`` (default ``(0.002, 0.005, 0.008)``, first success wins) by
        :func:`certify_stable_box` (branch and bound on the structural box; its keywords
        ``max_boxes``, ``max_solves``, ``max_time``, ``n_grid`` are passed on): the route for
        several real structural blocks, where one chain needs a long frequency cover.

    Returns
    -------
    (list, float or None)
        ``[(segment [x_i, target_i], SkewedCertificate), ...]`` and the certified bound ``x_n``
        (None when not even the first segment was certified).
    """
    from mulft.real.skewed import certified_skewed_margin

    p = flt.parameters[flt.flight]
    opts = dict(mu_options or {})
    if opts.pop("method", "chain") == "boxes":
        return _stable_from_boxes(flt, start, value, opts)
    segments = int(opts.pop("segments", 2))
    reach = float(opts.pop("reach", 0.999))
    gap = float(opts.pop("gap", 1e-4))
    if segments < 1 or not 0 < reach <= 1:
        raise ValueError(f"need segments >= 1 and 0 < reach <= 1, got {segments}, {reach}")
    x, bound, log = float(start), None, []
    for _ in range(segments):
        target = x + reach * (value - x)
        a0 = (x - p.center) / p.radius
        res = certified_skewed_margin(flt.system, [flt.flight], mode="one-sided", anchor=a0,
                                      s_max=(target - x) / p.radius, **opts)
        log.append(([x, target], res))
        if not (res.certified and res.lower > 0):
            break
        x = p.center + p.radius * (a0 + res.lower)
        bound = x
        if value / x - 1 <= gap:
            break
    return log, bound


# ----------------------------------------------------------------------------------------------
# lowest flutter value, fixed target: branch and bound on the structural box
# ----------------------------------------------------------------------------------------------

@dataclass
class StableBoxCertificate:
    """Result of :func:`certify_stable_box`.

    Attributes
    ----------
    certified : bool
        True when every leaf box is certified: no admissible structural set flutters with the
        flight parameter in ``[start, bound]``.
    start, target, bound : float
        Flight-parameter values (physical units); ``bound`` is the certified end (``start + r s``
        with the certified normalised size ``s``, a hair below ``target``), None if not certified.
    leaves : list of dict
        Certified sub-boxes: ``box`` (normalised ``[lo, hi]`` per structural block), ``n_sdp``,
        ``n_intervals`` (Hamiltonian frequency intervals of its cover), ``time_s``.
    failed : list of dict
        Boxes that were split (or left over), with the message of their attempt.
    n_boxes, n_sdp : int
        Boxes examined and full D-G solves in all.
    time_s : float
    message : str
    certificates : list
        :class:`mulft.real.skewed.SkewedCertificate` of each leaf (not in ``to_dict``).
    """

    certified: bool
    start: float
    target: float
    bound: float | None
    leaves: list
    failed: list
    n_boxes: int
    n_sdp: int
    time_s: float
    message: str
    certificates: list

    def to_dict(self) -> dict:
        return {"certified": bool(self.certified), "start": float(self.start), "target": float(self.target),
                "bound": None if self.bound is None else float(self.bound), "leaves": self.leaves,
                "failed": self.failed, "n_boxes": int(self.n_boxes), "n_sdp": int(self.n_sdp),
                "time_s": float(self.time_s), "message": self.message}

    def plot(self, ax=None, names=None):
        """Leaf boxes of the first two structural blocks (green: certified, red: split)."""
        import matplotlib.pyplot as plt
        from matplotlib.patches import Rectangle

        if ax is None:
            _, ax = plt.subplots()
        for rows, colour in ((self.failed, "r"), (self.leaves, "g")):
            for row in rows:
                b = row["box"]
                (x0, x1), (y0, y1) = b[0], b[1] if len(b) > 1 else (-1.0, 1.0)
                ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ec=colour))
        ax.set_xlim(-1.05, 1.05)
        ax.set_ylim(-1.05, 1.05)
        if names:
            ax.set_xlabel(f"{names[0]} (normalised)")
            if len(names) > 1:
                ax.set_ylabel(f"{names[1]} (normalised)")
        return ax


def certify_stable_box(flt, start: float, target: float, *, max_boxes: int = 8, max_solves: int = 400,
                       max_time: float | None = None, n_grid: int = 16, max_pieces: int = 12,
                       max_rounds: int = 3, critical_omega: float | None = None) -> StableBoxCertificate:
    """Certify that no admissible structural set flutters with the flight parameter in
    ``[start, target]``, by branch and bound on the structural box.

    On a (sub-)box ``B`` of the structural blocks (each re-normalised on its side of ``B``,
    :func:`mulft.real.recenter.recenter_plant`) the flight block on ``[start, target]`` is certified by
    a chain of one-sided skewed D-G certificates (:func:`mulft.real.skewed.certified_skewed_margin`,
    ``s_max`` = the whole interval, one piece when it certifies at once): the centre of each
    piece ``B x [x_i, x_i+1]`` is stable and D-G scalings certify ``mu <= 1`` on Hamiltonian
    frequency intervals covering ``[0, inf]`` (the last piece's cover passes
    :func:`mulft.real.boxes.guarded_cover`; every cover is built on guard-banded intervals,
    :func:`mulft.real.intervals.guarded_intervals`). The branch and bound itself is
    :func:`mulft.real.boxes.certify_skewed_boxes`. When that fails, ``B`` is split in two along
    the side with the largest width times influence and both halves are examined; the union of the certified leaves is the whole box, so the claim holds
    on all of it. Nothing is claimed unless every leaf is certified.

    Why a fixed target and a large cover budget: near the lowest flutter value the flutter mode
    is lightly damped on part of the box and D-G scalings are constant on each frequency
    interval, so the cover needs many short intervals (on the order of a hundred solves for a
    target 0.2 % below the flutter value; see ``docs/mu_benchmark.md``): a budget of 60 solves
    per cover fails however the box is split. Splitting pays where the D-G bound over the whole
    box is conservative (then the two halves along the most influential side certify).

    Parameters
    ----------
    flt : FlutterLFT
        Flight block plus at least one structural block.
    start, target : float
        Flight-parameter values (physical units), ``start < target`` inside the LFT's range; the
        model must be stable at ``start`` for every admissible set.
    max_boxes : int
        Budget of boxes examined.
    max_solves : int
        D-G solve budget of each frequency cover.
    max_pieces, max_rounds : int
        Chain pieces per box and covers tried per piece (:func:`mulft.real.skewed.certified_skewed_margin`).
    max_time : float, optional
        Seconds for the whole branch and bound (checked between boxes and inside each certificate).
    n_grid : int
        Seed frequency grid of each cover (:func:`mulft.sweep.default_frequency_grid`).
    critical_omega : float, optional
        Flutter frequency (rad/s) of the worst case, examined first.

    Returns
    -------
    StableBoxCertificate
    """
    t0 = time.perf_counter()
    if flt.flight is None or flt.flight not in flt.parameters:
        raise ValueError("the LFT has no flight parameter")
    names = [n for n in flt.parameters if n != flt.flight]
    if not names:
        raise ValueError("the LFT has no structural parameters")
    p = flt.parameters[flt.flight]
    start, target = float(start), float(target)
    if not (np.isfinite(start) and np.isfinite(target) and start < target):
        raise ValueError(f"need finite start < target, got {start!r}, {target!r}")
    a0 = (start - p.center) / p.radius
    s_t = (target - start) / p.radius
    if a0 < -1 - 1e-9 or a0 + s_t > 1 + 1e-9:
        raise ValueError(f"[{start}, {target}] leaves the LFT's {flt.flight} range [{p.lower}, {p.upper}]")
    s = flt.system
    res = certify_skewed_boxes((s.a, s.b_w, s.c_z, s.d_zw, s.structure), flt.flight, a0, s_t,
                               names=names, max_boxes=max_boxes, max_solves=max_solves,
                               max_time=max_time, n_grid=n_grid, max_pieces=max_pieces,
                               max_rounds=max_rounds, critical_omega=critical_omega)
    certified, msg, bound = res["certified"], res["message"], None
    if not certified:
        msg = msg or "not certified"
    else:
        bound = p.center + p.radius * (a0 + res["lower"])
        msg = (f"no admissible set flutters for {flt.flight} in [{start:.8g}, {bound:.8g}] "
               f"({len(res['leaves'])} box(es))")
    return StableBoxCertificate(bool(certified), start, target, bound, res["leaves"], res["failed"],
                                res["n_boxes"], res["n_sdp"], time.perf_counter() - t0, msg,
                                res["certificates"])


def _stable_from_boxes(flt, start, value, opts):
    """``certify_stable_from`` with ``method="boxes"``: targets ``value (1 - g)``, first success."""
    gaps = tuple(float(g) for g in opts.pop("target_gaps", (0.002, 0.005, 0.008)))
    kw = {k: opts.pop(k) for k in ("max_boxes", "max_solves", "max_time", "n_grid", "critical_omega",
                                   "max_pieces", "max_rounds") if k in opts}
    if opts:
        raise ValueError(f"unknown options for method='boxes': {sorted(opts)}")
    if not gaps or not all(0 < g < 1 for g in gaps):
        raise ValueError(f"target_gaps must be values in (0, 1), got {gaps}")
    log, bound = [], None
    for g in gaps:
        target = value * (1 - g) if value > 0 else value - g * abs(value)
        if target <= start:
            continue
        box = certify_stable_box(flt, start, target, **kw)
        if box.certified:  # the certified leaves only (each a complete certificate)
            leaves = []
            for row, res in zip(box.leaves, box.certificates):
                res.message = f"box {row['box']}: {res.message}".rstrip(": ")
                leaves.append(([start, target], res))
            return leaves, box.bound
        log.append(([start, target], _failed_certificate(box)))
    return log[-1:], bound


def _failed_certificate(box):
    from mulft.real.skewed import SkewedCertificate

    return SkewedCertificate(0.0, (0.0, 0.0), False, 0.0, n_sdp=box.n_sdp,
                             timings={"total": box.time_s}, message=f"branch and bound: {box.message}")


def certify_unstable_everywhere(flt, value: float, *, max_boxes: int = 16, max_solves: int = 60,
                                level: float = 0.999) -> dict:
    """Certify that *every* admissible structural parameter set is unstable at a flight value.

    At the flight-parameter value ``value`` (flight block closed) the structural blocks range
    over their box. On a (sub-)box ``B`` the proof is:

    1. the state matrix at the centre of ``B`` has at least one eigenvalue with positive real
       part and none on the imaginary axis (eigenvalues of the re-centred plant);
    2. D-G scalings certify ``mu(M(jw)) <= level`` (``level`` < 1, default 0.999, see below)
       for the structural blocks of ``B`` on Hamiltonian intervals covering all of ``[0, inf]``
       (:func:`mulft.real.intervals.certify_interval`, :class:`mulft.real.skewed.DGFeasibility`): no
       parameter set in ``B`` (not even in ``B`` enlarged by ``1 / level``) has an eigenvalue on
       the imaginary axis, nor an ill-posed loop (``w = inf``).

    Eigenvalues move continuously over the connected box ``B``, so the number of unstable
    eigenvalues is the same everywhere in ``B`` (at least one): every set in ``B`` is unstable.
    When 2. fails the box is split in two along its widest side (branch and bound, at most
    ``max_boxes`` boxes examined). Nominal stability is *not* required: the Hamiltonian test
    needs only a plant without imaginary-axis poles. Why ``level < 1``: at level exactly 1 the
    interval cover can close in on a true crossing frequency from both sides until round-off lets
    an interval step over it (a false certificate was observed on the typical section); at a
    level below 1 the D-G bound exceeds the level on a whole neighbourhood of such a frequency.

    Parameters
    ----------
    flt : FlutterLFT
        With a flight block and at least one structural block.
    value : float
        Flight-parameter value (physical units) at which instability is to be proven.
    max_boxes : int
        Budget of (sub-)boxes of the branch and bound.
    max_solves : int
        Budget of D-G solves of each axis cover.
    level : float
        Certified mu level, in (0, 1).

    Returns
    -------
    dict
        ``certified`` (bool), ``value``, ``boxes`` (certified sub-boxes, normalised), ``n_boxes``,
        ``n_sdp``, ``time_s``, ``message`` (and ``stable_point``: normalised values of a box centre
        found stable at ``value``, where this proof cannot succeed).
    """
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    t0 = time.perf_counter()
    names = [n for n in flt.parameters if n != flt.flight]
    p = flt.parameters[flt.flight]
    s = flt.system
    base = close_blocks(s.a, s.b_w, s.c_z, s.d_zw, s.structure,
                        {flt.flight: (float(value) - p.center) / p.radius})
    res = certify_unstable_box(base, max_boxes=max_boxes, max_solves=max_solves, level=level)
    out = {"certified": res["certified"], "value": float(value), "boxes": res["boxes"]}
    msg = res["message"]
    if "stable_point" in res:
        out["stable_point"] = {n: res["stable_point"][n] for n in names}
        msg = (f"stable at the box centre {out['stable_point']} (normalised): not provable at this "
               f"value (a set may also flutter below it and re-stabilise)")
    out.update(n_boxes=res["n_boxes"], n_sdp=res["n_sdp"], time_s=time.perf_counter() - t0,
               message=msg if not out["certified"] else
               f"every admissible set unstable at {flt.flight} = {value:.8g} ({len(res['boxes'])} box(es))")
    return out


_HIGHEST_STEPS = (2e-3, 5e-3, 1e-2, 2e-2, 5e-2)


def certify_highest(flt, reached, steps=_HIGHEST_STEPS, refine: int = 2, **kw):
    """Smallest ``reached (1 + eps)`` (eps from ``steps``, within the LFT's range) at which every
    admissible set is certified unstable: a certified upper bound on the highest flutter value.
    After the first success, ``refine`` bisection steps between it and the last failure.

    Parameters
    ----------
    flt : FlutterLFT
        The flutter LFT.
    reached : float
        Highest flutter value reached by the search (the bound is above it).
    steps : sequence of float
        Relative steps ``eps`` tried in order.
    refine : int
        Bisection steps after the first success.
    **kw
        Passed to :func:`certify_unstable_everywhere`.

    Returns
    -------
    (dict or None, list)
        The successful record of :func:`certify_unstable_everywhere` (its ``"value"`` is the
        certified bound; None when no step succeeds) and the log of all attempts.
    """
    _, hi = flight_range_bounds(flt)
    log = []
    tried = set()
    last_fail = reached
    for eps in steps:
        u = min(reached * (1 + eps), hi)
        if u <= reached or u in tried:
            continue
        tried.add(u)
        r = certify_unstable_everywhere(flt, u, **kw)
        log.append(r)
        if r["certified"]:
            best = r
            for _ in range(int(refine)):
                mid = 0.5 * (last_fail + best["value"])
                r = certify_unstable_everywhere(flt, mid, **kw)
                log.append(r)
                if r["certified"]:
                    best = r
                else:
                    last_fail = mid
            return best, log
        last_fail = u
    return None, log
