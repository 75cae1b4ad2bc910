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

from lft_builders.robust.nominal import _range_bounds

__all__ = ["StableBoxCertificate", "certify_stable_box", "certify_stable_from", "certify_unstable_everywhere",
           "guarded_cover"]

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


def _split_box(plant, st, order, box):
    """Split ``box`` in two along the side with the largest ``width x influence`` (influence of a
    block: ``||Bw[:, blk]|| ||Cz[blk, :]||`` of the box's re-centred plant)."""
    _, b_w, c_z, _ = plant[:4]
    score = []
    for n, (lo, hi) in zip(order, box):
        i = st.index(n)
        infl = np.linalg.norm(b_w[:, st.row_slice(i)], 2) * np.linalg.norm(c_z[st.col_slice(i), :], 2)
        score.append((hi - lo) * max(infl, 1e-300) if hi > lo else -1.0)
    i = int(np.argmax(score))
    lo, hi = box[i]
    mid = 0.5 * (lo + hi)
    return [box[:i] + ((lo, mid),) + box[i + 1:], box[:i] + ((mid, hi),) + box[i + 1:]]


def certify_stable_box(flt, start: float, target: float, *, max_boxes: int = 8, max_solves: int = 400,
                       max_time: float | None = None, n_grid: int = 16, max_pieces: int = 12,
                       max_rounds: int = 3, critical_omega: float | None = None) -> StableBoxCertificate:
    """Certify that no admissible structural set flutters with the flight parameter in
    ``[start, target]``, by branch and bound on the structural box.

    On a (sub-)box ``B`` of the structural blocks (each re-normalised on its side of ``B``,
    :func:`mulft.real.skewed.recenter_plant`) the flight block on ``[start, target]`` is certified by
    a chain of one-sided skewed D-G certificates (:func:`mulft.real.skewed.certified_skewed_margin`,
    ``s_max`` = the whole interval, one piece when it certifies at once): the centre of each
    piece ``B x [x_i, x_i+1]`` is stable and D-G scalings certify ``mu <= 1`` on Hamiltonian
    frequency intervals covering ``[0, inf]`` (the last piece's cover passes :func:`guarded_cover`;
    every cover is built on guard-banded intervals, :func:`mulft.real.intervals._guarded`). When that
    fails, ``B`` is split in two along the side with the largest width times influence and both
    halves are examined; the union of the certified leaves is the whole box, so the claim holds
    on all of it. Nothing is claimed unless every leaf is certified.

    Why a fixed target and a large cover budget: near the lowest flutter value the flutter mode
    is lightly damped on part of the box and D-G scalings are constant on each frequency
    interval, so the cover needs many short intervals (measured, Goland reduced model, tip store
    0-20 kg and +-10 % stiffness, target 0.2 % below the flutter Mach: 119 solves, 124 intervals,
    one box; a quarter box at the critical corner needs 80-90 at 90 %): a budget of 60 solves per
    cover fails however the box is split. The D-G bound itself is tight there (at the flutter
    frequency the largest certified flight interval is 0.9995 of the true one on the whole box).
    Splitting pays where the D-G bound over the whole box is conservative (typical section,
    +-10 % on each of two stiffnesses, 0.5 % below flutter: the whole box fails, its two halves
    along the torsion stiffness certify).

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
    from mulft.real.skewed import DGFeasibility, certified_skewed_margin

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
    st = s.structure
    base = (s.a, s.b_w, s.c_z, s.d_zw, st)
    prob = DGFeasibility(st)
    todo = [tuple((-1.0, 1.0) for _ in names)]
    leaves, failed, certs, n_boxes, msg, bound = [], [], [], 0, "", None
    deadline = None if max_time is None else t0 + float(max_time)
    while todo:
        if n_boxes >= max_boxes:
            msg = f"branch and bound stopped after {max_boxes} boxes ({len(todo)} left)"
            break
        if deadline is not None and time.perf_counter() > deadline:
            msg = f"time budget exhausted after {n_boxes} boxes ({len(todo)} left)"
            break
        box = todo.pop(0)
        n_boxes += 1
        t1 = time.perf_counter()
        n1 = prob.n_solves
        row = {"box": [list(b) for b in box]}
        try:
            plant = _box_plant(base, names, box)
        except ValueError:
            msg = "ill-posed loop at a box centre"
            break
        left = None if deadline is None else max(deadline - time.perf_counter(), 1.0)
        res = certified_skewed_margin(plant, [flt.flight], mode="one-sided", anchor=a0, s_max=s_t,
                                      max_pieces=max_pieces, max_rounds=max_rounds,
                                      max_solves=max_solves, problem=prob,
                                      n_grid=n_grid, critical_omega=critical_omega, target=s_t * (1 - 1e-5),
                                      max_time=left)
        row.update(n_sdp=int(prob.n_solves - n1), time_s=time.perf_counter() - t1)
        ok = res.certified and res.lower >= s_t * (1 - 1e-5) and res.axis is not None
        if ok and not guarded_cover(res.axis.intervals):
            ok, res.message = False, "cover fails the guard band"
        if ok:
            row["n_intervals"] = len(res.axis.intervals)
            leaves.append(row)
            certs.append(res)
            end = p.center + p.radius * (a0 + res.lower)
            bound = end if bound is None else min(bound, end)
            continue
        row["message"] = res.message or "not certified up to the target"
        failed.append(row)
        todo = _split_box(plant, st, names, box) + todo  # depth first: finish one region at a time
    certified = not todo and not msg
    if not certified:
        bound = None
        msg = msg or "not certified"
    else:
        msg = (f"no admissible set flutters for {flt.flight} in [{start:.8g}, {bound:.8g}] "
               f"({len(leaves)} box(es))")
    return StableBoxCertificate(bool(certified), start, target, bound, leaves, failed, n_boxes,
                                int(prob.n_solves), time.perf_counter() - t0, msg, certs)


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


_GUARD = 1e-7  # relative guard band on every certified frequency interval (heuristic, see guarded_cover)


def guarded_cover(intervals, guard: float = _GUARD) -> bool:
    """Do the certified frequency intervals still cover ``[0, inf]`` when each is shrunk by a
    relative guard band (``lo (1 + guard)``, ``hi (1 - guard)``, dropped unless its centre
    frequency stays inside)?

    The Hamiltonian interval test (:mod:`mulft.real.intervals`) locates the ends of an interval from
    imaginary-axis eigenvalues found with a relative tolerance. Next to a true crossing frequency
    ``w*`` real mu is discontinuous and the D-G bound (exact for a real scalar) is below 1 at every
    ``w != w*``: a cover then closes in on ``w*`` with intervals whose ends lie within round-off
    of their own centre, and one of them can step over ``w*`` (observed: a typical-section box
    with a crossing at 33.7553497 rad/s "covered" by an interval whose end lies 1.8e-9 relative
    from its centre). No interval that needs such precision is trusted here, so a cover of that
    kind fails. This is a guard against round-off, not a proof of the interval ends: the default
    ``1e-7`` sits between that false interval and the tightest interval of a genuine tight
    certificate seen (3.6e-6, typical-section robust margin with gap 4e-7). A rigorous fix
    belongs in :mod:`mulft.real.intervals` (verified Hamiltonian eigenvalue enclosures).
    """
    from mulft.real.intervals import _first_gap, _guarded

    return _first_gap(_guarded(intervals, guard)) is None


@dataclass
class _DGResult:
    """MuResult stand-in for :func:`mulft.real.intervals.certify_interval` (a D-G certificate)."""

    upper: float
    D: object
    G: object
    D_c: object = None


def _box_plant(base, names, box):
    """Plant with every structural block re-normalised on its sub-interval ``box[i]``."""
    from mulft.real.skewed import recenter_plant

    a, b_w, c_z, d_zw, st = base
    for n, (lo, hi) in zip(names, box):
        if (lo, hi) != (-1.0, 1.0):
            a, b_w, c_z, d_zw = recenter_plant(a, b_w, c_z, d_zw, st, [n], lo, hi)
    return a, b_w, c_z, d_zw, st


def _no_axis_crossing(plant, st, prob, max_solves, level):
    """Cover ``[0, inf]`` with Hamiltonian intervals on which D-G scalings certify
    ``mu <= level < 1``. True when covered.

    The level is kept a little below 1 on purpose. Real mu is discontinuous in frequency: next to
    a true crossing frequency ``w*`` the D-G bound can be below 1 at every ``w != w*``, so a cover
    at level exactly 1 closes in on ``w*`` with ever shorter intervals until round-off in the
    Hamiltonian eigenvalues lets one of them step over ``w*`` (seen on the typical section: a
    box with a real crossing "certified"). The D-G bound is continuous in ``w``, so at a level
    ``< 1`` it stays above the level on a whole neighbourhood of ``w*`` and the cover fails
    cleanly there.
    """
    from mulft.real.intervals import certify_interval
    from mulft.sweep import plant_freqresp

    wn = np.abs(np.linalg.eigvals(plant[0]))
    scale = float(np.median(wn)) if wn.size and np.any(wn > 0) else 1.0
    # march along the axis: certify at the first uncovered frequency itself (0, then the end of
    # the last interval), so every step covers that point strictly and moves on to the next
    # Hamiltonian crossing; a frequency where no certificate exists ends the cover (not certified)
    cur, intervals = 0.0, []
    for _ in range(int(max_solves)):
        try:
            m = plant_freqresp(*plant[:4], np.array([cur]))[0]
        except ValueError:
            return False, prob.n_solves
        # mu(m / level) < 1; DGFeasibility accepts only lambda_max < -margin (1e-6), also for
        # re-used certificates: one only round-off negative at `cur` (e.g. the previous
        # interval's own Hamiltonian crossing) would let certify_interval step over a crossing
        ok, d, g, _ = prob.solve(m / level)
        if not ok:
            return False, prob.n_solves
        # m^H D m + j (level G m - m^H level G) - level^2 D < 0: a certificate at `level`
        iv = certify_interval(plant[:4], m, cur, _DGResult(0.0, d, level * g, d), level, st, scale)
        if iv is None or not (iv.lo < cur < iv.hi or (cur == 0.0 and iv.lo == 0.0 < iv.hi)):
            return False, prob.n_solves
        intervals.append(iv)
        if np.isinf(iv.hi):
            return guarded_cover(intervals), prob.n_solves
        cur = iv.hi
    return False, prob.n_solves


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
    from mulft.real.crossing import close_blocks
    from mulft.real.skewed import DGFeasibility

    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    t0 = time.perf_counter()
    names = [n for n in flt.parameters if n != flt.flight]
    p = flt.parameters[flt.flight]
    s = flt.system
    base = close_blocks(s.a, s.b_w, s.c_z, s.d_zw, s.structure,
                        {flt.flight: (float(value) - p.center) / p.radius})
    order = [b.name for b in base[4].blocks]
    prob = DGFeasibility(base[4])
    todo = [tuple((-1.0, 1.0) for _ in order)]
    done, n_boxes, msg = [], 0, ""
    out = {"certified": False, "value": float(value), "boxes": done, "n_boxes": 0, "n_sdp": 0}
    while todo:
        if n_boxes >= max_boxes:
            msg = f"branch and bound stopped after {max_boxes} boxes ({len(todo)} left)"
            break
        box = todo.pop(0)
        n_boxes += 1
        try:
            plant = _box_plant(base, order, box)
        except ValueError:
            msg = "ill-posed loop at a box centre"
            break
        ev = np.linalg.eigvals(plant[0])
        rel = np.abs(ev.real) / np.maximum(np.abs(ev), 1e-300)
        if np.any(rel < 1e-9):
            msg = "an eigenvalue on the imaginary axis at a box centre"
            break
        if not np.any(ev.real > 0):
            centre = {n: 0.5 * (lo + hi) for n, (lo, hi) in zip(order, box)}
            out["stable_point"] = {n: centre[n] for n in names}
            msg = (f"stable at the box centre {out['stable_point']} (normalised): not provable at this "
                   f"value (a set may also flutter below it and re-stabilise)")
            break
        ok, _ = _no_axis_crossing(plant, base[4], prob, max_solves, level)
        if ok:
            done.append([list(b) for b in box])
            continue
        w = [hi - lo for lo, hi in box]
        i = int(np.argmax(w))
        lo, hi = box[i]
        mid = 0.5 * (lo + hi)
        todo += [box[:i] + ((lo, mid),) + box[i + 1:], box[:i] + ((mid, hi),) + box[i + 1:]]
    else:
        out["certified"] = True
    out.update(n_boxes=n_boxes, n_sdp=int(prob.n_solves), time_s=time.perf_counter() - t0,
               message=msg if not out["certified"] else
               f"every admissible set unstable at {flt.flight} = {value:.8g} ({len(done)} box(es))")
    return out


_HIGHEST_STEPS = (2e-3, 5e-3, 1e-2, 2e-2, 5e-2)


def _certify_highest(flt, reached, steps=_HIGHEST_STEPS, refine: int = 2, **kw):
    """Smallest ``reached (1 + eps)`` (eps from ``steps``, within the LFT's range) at which every
    admissible set is certified unstable: a certified upper bound on the highest flutter value.
    After the first success, ``refine`` bisection steps between it and the last failure."""
    _, hi = _range_bounds(flt)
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
