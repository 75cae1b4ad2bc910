"""Branch and bound over a box of real parameters: stability or instability proven on every
sub-box, the box split where a proof fails.

On a sub-box ``B`` of normalised real blocks (each re-normalised on its side of ``B``,
:func:`mulft.real.recenter.recenter_plant`) two proofs are available:

* :func:`certify_skewed_boxes` -- a one-sided skewed D-G certificate in one scaled block
  (:func:`mulft.real.skewed.certified_skewed_margin`): the whole box is stable on an interval of
  the scaled block;
* :func:`certify_unstable_box` -- an unstable box centre plus D-G scalings that certify
  ``mu(M(jw)) <= level < 1`` on Hamiltonian intervals covering ``[0, inf]``
  (:func:`no_axis_crossing`): no parameter set of the box has a pole on the imaginary axis, so
  the number of unstable poles is the same on all of it (Fan, Tits & Doyle (1991) D-G scalings;
  the interval test of Sideris & Sanchez Pena (1989)).

Nothing is claimed unless every leaf box is certified; the union of the leaves is the box.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from mulft.plant import Plant, plant_blocks, plant_freqresp
from mulft.real.dg_feasibility import DGFeasibility
from mulft.real.intervals import certify_interval, first_gap, guarded_intervals
from mulft.real.recenter import recenter_plant
from mulft.real.skewed import certified_skewed_margin

__all__ = ["GUARD", "guarded_cover", "box_plant", "split_box", "no_axis_crossing",
           "certify_unstable_box", "certify_skewed_boxes"]

GUARD = 1e-7  # relative guard band on every certified frequency interval (heuristic, see guarded_cover)


def guarded_cover(intervals, guard: float = GUARD) -> bool:
    """Do the certified frequency intervals still cover ``[0, inf]`` when each is shrunk by a
    relative guard band (``lo (1 + guard)``, ``hi (1 - guard)``, dropped unless its centre
    frequency stays inside)?

    The Hamiltonian interval test (:mod:`mulft.real.intervals`) locates the ends of an interval from
    imaginary-axis eigenvalues found with a relative tolerance. Next to a true crossing frequency
    ``w*`` real mu is discontinuous and the D-G bound (exact for a real scalar) is below 1 at every
    ``w != w*``: a cover then closes in on ``w*`` with intervals whose ends lie within round-off
    of their own centre, and one of them can step over ``w*``. No interval that needs such
    precision is trusted here, so a cover of that kind fails. This is a guard against round-off,
    not a proof of the interval ends (that would need verified Hamiltonian eigenvalue enclosures).

    Parameters
    ----------
    intervals : list of CertifiedInterval
        The certified frequency intervals.
    guard : float
        Relative guard band.
    """
    return first_gap(guarded_intervals(intervals, guard)) is None


@dataclass
class _DGResult:
    """MuResult stand-in for :func:`mulft.real.intervals.certify_interval` (a D-G certificate)."""

    upper: float
    D: object
    G: object
    D_c: object = None


def box_plant(base, names, box) -> Plant:
    """Plant with every named block re-normalised on its sub-interval ``box[i]``.

    Parameters
    ----------
    base : Plant or (A, Bw, Cz, Dzw, structure)
        The plant on the whole box.
    names : list of str
        Real scalar blocks, in the order of ``box``.
    box : sequence of (float, float)
        Normalised sub-interval of each named block.
    """
    a, b_w, c_z, d_zw, st = base
    for n, (lo, hi) in zip(names, box):
        if (lo, hi) != (-1.0, 1.0):
            a, b_w, c_z, d_zw = recenter_plant(a, b_w, c_z, d_zw, st, [n], lo, hi)
    return Plant(a, b_w, c_z, d_zw, st)


def split_box(plant, st, order, box):
    """Split ``box`` in two along the side with the largest ``width x influence`` (influence of a
    block: ``||Bw[:, blk]|| ||Cz[blk, :]||`` of the box's re-centred plant).

    Parameters
    ----------
    plant : Plant or tuple
        The re-centred plant of the box.
    st : BlockStructure
        Its structure.
    order : list of str
        Block names in the order of ``box``.
    box : tuple of (float, float)
        The box.
    """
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


def no_axis_crossing(plant, st, prob, max_solves, level):
    """Cover ``[0, inf]`` with Hamiltonian intervals on which D-G scalings certify
    ``mu <= level < 1``. Returns ``(covered, n_solves)``.

    The level is kept a little below 1 on purpose. Real mu is discontinuous in frequency: next to
    a true crossing frequency ``w*`` the D-G bound can be below 1 at every ``w != w*``, so a cover
    at level exactly 1 closes in on ``w*`` with ever shorter intervals until round-off in the
    Hamiltonian eigenvalues lets one of them step over ``w*``. The D-G bound is continuous in
    ``w``, so at a level ``< 1`` it stays above the level on a whole neighbourhood of ``w*`` and
    the cover fails cleanly there.

    Parameters
    ----------
    plant : Plant or tuple
        The plant (all its blocks real scalars).
    st : BlockStructure
        Its structure.
    prob : DGFeasibility
        The D-G feasibility problem of ``st`` (counts the solves).
    max_solves : int
        Budget of D-G solves.
    level : float
        Certified mu level, in (0, 1).
    """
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


def certify_unstable_box(sys, *, max_boxes: int = 16, max_solves: int = 60,
                         level: float = 0.999) -> dict:
    """Certify that the model is unstable for EVERY value of its real blocks in the unit box.

    On a (sub-)box ``B``: the centre has an eigenvalue with positive real part and none on the
    axis, and :func:`no_axis_crossing` certifies that no set of ``B`` has a pole on the axis.
    Eigenvalues move continuously over the connected box, so every set of ``B`` is unstable.
    When the cover fails the box is split in two along its widest side.

    Parameters
    ----------
    sys : UncertainStateSpace, Plant or 5-tuple
        The model; every block is a real scalar ranging over ``[-1, 1]``.
    max_boxes : int
        Budget of (sub-)boxes.
    max_solves : int
        Budget of D-G solves of each axis cover.
    level : float
        Certified mu level, in (0, 1).

    Returns
    -------
    dict
        ``certified``, ``boxes`` (certified sub-boxes), ``n_boxes``, ``n_sdp``, ``message`` and,
        when a box centre is stable, ``stable_point`` (normalised values of all blocks).
    """
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), got {level!r}")
    base = plant_blocks(sys)
    st = base.structure
    order = [b.name for b in st.blocks]
    prob = DGFeasibility(st)
    todo = [tuple((-1.0, 1.0) for _ in order)]
    done, n_boxes, msg = [], 0, ""
    out = {"certified": False, "boxes": done}
    while todo:
        if n_boxes >= max_boxes:
            msg = f"branch and bound stopped after {max_boxes} boxes ({len(todo)} left)"
            break
        box = todo.pop(0)
        n_boxes += 1
        try:
            plant = box_plant(base, order, box)
        except ValueError:
            msg = "ill-posed loop at a box centre"
            break
        ev = np.linalg.eigvals(plant[0])
        rel = np.abs(ev.real) / np.maximum(np.abs(ev), 1e-300)
        if np.any(rel < 1e-9):
            msg = "an eigenvalue on the imaginary axis at a box centre"
            break
        if not np.any(ev.real > 0):
            out["stable_point"] = {n: 0.5 * (lo + hi) for n, (lo, hi) in zip(order, box)}
            msg = "stable at a box centre"
            break
        ok, _ = no_axis_crossing(plant, st, prob, max_solves, level)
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
    out.update(n_boxes=n_boxes, n_sdp=int(prob.n_solves), message=msg)
    return out


def certify_skewed_boxes(sys, scaled: str, anchor: float, size: float, *, names=None,
                         max_boxes: int = 8,
                         max_solves: int = 400, max_time: float | None = None, n_grid: int = 16,
                         max_pieces: int = 12, max_rounds: int = 3,
                         critical_omega: float | None = None) -> dict:
    """Certify stability with block ``scaled`` on ``[anchor, anchor + size]`` (normalised) for
    every value of the other (real scalar) blocks in the unit box, by branch and bound.

    On each (sub-)box of the other blocks a chain of one-sided skewed D-G certificates
    (:func:`mulft.real.skewed.certified_skewed_margin`, ``mode="one-sided"``) must reach
    ``size (1 - 1e-5)`` with a cover that passes :func:`guarded_cover`; otherwise the box is split
    (:func:`split_box`, depth first).

    Parameters
    ----------
    sys : UncertainStateSpace, Plant or 5-tuple
        The model.
    scaled : str
        The block whose interval is certified.
    anchor, size : float
        Normalised start and length of that interval.
    names : list of str, optional
        The other blocks, in the order of the box sides (default: structure order).
    max_boxes : int
        Budget of boxes examined.
    max_solves : int
        D-G solve budget of each frequency cover.
    max_time : float, optional
        Seconds for the whole branch and bound.
    n_grid : int
        Seed frequency grid of each cover.
    max_pieces, max_rounds : int
        Chain pieces per box and covers tried per piece.
    critical_omega : float, optional
        Critical frequency (rad/s), examined first.

    Returns
    -------
    dict
        ``certified``, ``lower`` (smallest certified normalised length over the leaves, None
        unless certified), ``leaves`` / ``failed`` (rows with ``box``, ``n_sdp``, ``time_s``,
        ``n_intervals`` or ``message``), ``certificates`` (one per leaf), ``n_boxes``, ``n_sdp``,
        ``message`` (empty when the loop ran to the end).
    """
    t0 = time.perf_counter()
    base = plant_blocks(sys)
    st = base.structure
    names = [n for n in st.names if n != scaled] if names is None else list(names)
    prob = DGFeasibility(st)
    todo = [tuple((-1.0, 1.0) for _ in names)]
    leaves, failed, certs, n_boxes, msg, lower = [], [], [], 0, "", None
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
            plant = box_plant(base, names, box)
        except ValueError:
            msg = "ill-posed loop at a box centre"
            break
        left = None if deadline is None else max(deadline - time.perf_counter(), 1.0)
        res = certified_skewed_margin(plant, [scaled], mode="one-sided", anchor=anchor, s_max=size,
                                      max_pieces=max_pieces, max_rounds=max_rounds,
                                      max_solves=max_solves, problem=prob,
                                      n_grid=n_grid, critical_omega=critical_omega,
                                      target=size * (1 - 1e-5), max_time=left)
        row.update(n_sdp=int(prob.n_solves - n1), time_s=time.perf_counter() - t1)
        ok = res.certified and res.lower >= size * (1 - 1e-5) and res.axis is not None
        if ok and not guarded_cover(res.axis.intervals):
            ok, res.message = False, "cover fails the guard band"
        if ok:
            row["n_intervals"] = len(res.axis.intervals)
            leaves.append(row)
            certs.append(res)
            lower = res.lower if lower is None else min(lower, res.lower)
            continue
        row["message"] = res.message or "not certified up to the target"
        failed.append(row)
        todo = split_box(plant, st, names, box) + todo  # depth first: finish one region at a time
    certified = not todo and not msg
    return {"certified": bool(certified), "lower": lower if certified else None, "leaves": leaves,
            "failed": failed, "certificates": certs, "n_boxes": n_boxes,
            "n_sdp": int(prob.n_solves), "message": msg}
