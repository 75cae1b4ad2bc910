"""Certified skewed (worst-case) margins: one block scaled, the others at unit size.

For a family of intervals of the *scaled* blocks (normalised units)

* symmetric: ``delta in [-s, s]`` (the classical skewed mu), or
* one-sided: ``delta in [a0, a0 + s]`` (``direction=+1``) or ``[a0 - s, a0]`` (``-1``), the natural
  set for a flight parameter that increases from a start value (Lind & Brenner (1999)),

with all other blocks in their unit ball, :func:`certified_skewed_margin` returns the largest
``s`` it can *certify*: the model is stable for every admissible perturbation. The scaled blocks
are re-centred on the interval for each trial ``s`` (``delta = c + r delta'``), which gives the
plant ``(A', Bw', Cz', Dzw')``; stability for all ``||Delta'|| <= 1`` follows from

1. ``A'`` stable (the centre of the set), and
2. a D-G certificate at level 1 on every frequency, ``[0, inf]`` covered by Hamiltonian intervals
   with constant scalings (:mod:`mulft.real.intervals`).

At one frequency the largest certifiable ``s`` is found by bisection on ``s`` with a D-G
feasibility test (:class:`mulft.real.dg_feasibility.DGFeasibility`: full Hermitian ``D`` and ``G`` on
repeated real blocks; Clarabel for small structures, warm-started ``lambda_max`` descent for large
repeated blocks, stored certificates tried first; every certificate re-checked in numpy); the
certified margin is the minimum over frequency, and only the final ``s`` gets the full interval
certification. The frequency is never trusted from a grid: a gap point of the interval cover that
fails lowers ``s`` at that frequency and the cover restarts.

One-sided intervals are certified as a *chain* of pieces ``[a0, a1], [a1, a2], ...`` (each a
complete certificate of its own, so the union is certified): D-G scalings of one long interval of
a large repeated block are conservative, those of a short piece next to the previous one are not.
The chain stops at ``target`` (default: the search value minus ``4 rtol``).

Examples
--------
Research digest case C3 (``d1`` scaled, ``d2`` in ``[-1, 1]``; exact skewed margin 1.5):

>>> import numpy as np
>>> from mulft import BlockStructure, RealScalar
>>> A, C = np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([[1.0, 1.0], [0.0, 1.0]])
>>> st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
>>> r = certified_skewed_margin((A - C, np.eye(2), -C, np.zeros((2, 2)), st), ["d1"], s_max=1.5)
>>> r.certified and 1.4 < r.lower <= 1.5
True
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from mulft.plant import default_frequency_grid, plant_blocks, plant_freqresp
from mulft.real.dg_feasibility import DGFeasibility, structured_balance
from mulft.real.enclosures import balance
from mulft.real.intervals import AxisCertificate, certify_interval, first_gap, gap_probe, guarded_intervals
from mulft.real.recenter import recenter_plant, skewed_interval
from mulft.serialize import json_float

__all__ = ["SkewedCertificate", "certified_skewed_margin", "scaled_names"]


@dataclass
class _Cert:
    """Minimal MuResult stand-in for :func:`mulft.real.intervals.certify_axis`."""

    upper: float
    D: object
    G: object
    D_c: object = None
    lower: float = 0.0


def _cover(pl, st, prob, grid, max_solves, known=None, deadline=None):
    """Cover [0, inf] with Hamiltonian intervals at level 1 for the plant ``pl``.

    Returns ``(AxisCertificate, w_bad)``; ``w_bad`` is the first frequency (rad/s, may be inf)
    where no certificate was found (nan when the budget or the time (``deadline``, a
    ``time.perf_counter()`` value checked before each solve) ran out, or all is covered). Grid points
    inside an interval already found are skipped; ``max_solves`` counts full feasibility solves
    (a stored certificate that holds costs one eigenvalue check), with at most
    ``4 max_solves + len(grid)`` probes in all.
    """
    wn = np.abs(np.linalg.eigvals(pl[0]))
    scale = float(np.median(wn)) if wn.size and np.any(wn > 0) else 1.0
    intervals = []

    known = known or {}

    def at(w, m):
        if float(w) in known:
            d, g = known[float(w)]
        else:
            ok, d, g, lam = prob.solve(m)
            if not ok:
                return None
        # the same certificate in balanced coordinates (a constant diagonal congruence in the
        # commutant, so the interval is the same): D with a wide dynamic range (balancing of
        # nearly decoupled channels) would otherwise make the Hamiltonian ill-conditioned
        sb = structured_balance(m, st)
        plb = (pl[0], pl[1] / sb[None, :], sb[:, None] * pl[2], sb[:, None] * pl[3] / sb[None, :])
        mb = sb[:, None] * m / sb[None, :]
        out = sb[:, None] * sb[None, :]
        db, gb = d / out, g / out
        return certify_interval(plb, mb, w, _Cert(1.0, db, gb, db), 1.0, st, scale)

    n0 = prob.n_solves
    probes = 0

    def spent():  # the budget counts full solves; re-used certificates cost an eigenvalue check
        return prob.n_solves - n0

    def late():
        return deadline is not None and time.perf_counter() > deadline

    grid = np.sort(np.asarray(grid, float))
    ms = plant_freqresp(*pl, grid)
    for w, m in zip(grid, ms):
        if any(iv.contains(float(w)) for iv in intervals) or spent() >= max_solves or late():
            continue  # already covered by an earlier grid point's interval
        iv = at(w, m)
        probes += 1
        if iv is not None:
            intervals.append(iv)
    while True:
        # gaps of the guard-banded intervals: touching ends (equal to round-off) are probed afresh
        gap = first_gap(guarded_intervals(intervals))
        if gap is None:
            return AxisCertificate(1.0, True, intervals, [], spent(), "hamiltonian-skewed"), np.nan
        if spent() >= max_solves or probes >= 4 * max_solves + len(grid) or late():
            return AxisCertificate(1.0, False, intervals, [gap], spent(), "hamiltonian-skewed"), np.nan
        w = gap_probe(gap, intervals, scale)
        try:
            m = plant_freqresp(*pl, np.array([w]))[0]
        except ValueError:
            return AxisCertificate(1.0, False, intervals, [gap], spent(), "hamiltonian-skewed"), w
        probes += 1
        iv = at(w, m)
        if iv is None:
            return AxisCertificate(1.0, False, intervals, [gap], spent(), "hamiltonian-skewed"), w
        intervals.append(iv)


# ----------------------------------------------------------------------------------------------
# the margin
# ----------------------------------------------------------------------------------------------

@dataclass
class SkewedCertificate:
    """Result of :func:`certified_skewed_margin`.

    Attributes
    ----------
    lower : float
        Certified size ``s``: stable for the scaled blocks on ``interval`` and the others in
        their unit ball (0 when nothing could be certified).
    interval : tuple
        Normalised interval of the scaled blocks that is certified.
    certified : bool
    s_max : float
        Upper end of the search (e.g. a verified destabilising size).
    frequencies, s_at : ndarray
        Frequencies (rad/s) where the per-frequency largest ``s`` was computed, and those values.
    axis : AxisCertificate or None
        Interval cover of ``[0, inf]`` at ``lower``.
    n_sdp : int
        Full feasibility solves (Clarabel or descent).
    timings : dict
    message : str
    pieces : list of (float, float)
        Normalised interval of each certified piece (one-sided chains; one entry otherwise).
    n_reused : int
        Matrices the feasibility test certified with a stored certificate (cumulative on a
        shared ``problem``).
    """

    lower: float
    interval: tuple
    certified: bool
    s_max: float
    frequencies: np.ndarray = field(default_factory=lambda: np.zeros(0))
    s_at: np.ndarray = field(default_factory=lambda: np.zeros(0))
    axis: object = None
    n_sdp: int = 0
    timings: dict = field(default_factory=dict)
    message: str = ""
    pieces: list = field(default_factory=list)
    n_reused: int = 0

    def to_dict(self) -> dict:
        return {"lower": json_float(self.lower), "interval": [json_float(x) for x in self.interval],
                "certified": bool(self.certified), "s_max": json_float(self.s_max),
                "frequencies_rad_s": [json_float(w) for w in self.frequencies],
                "s_at": [json_float(x) for x in self.s_at],
                "axis": None if self.axis is None else self.axis.to_dict(),
                "n_sdp": int(self.n_sdp), "timings_s": dict(self.timings), "message": self.message,
                "pieces": [[json_float(x) for x in p] for p in self.pieces],
                "n_reused": int(self.n_reused)}

    def plot(self, ax=None):
        """Per-frequency largest certifiable size and the certified minimum."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        w = np.asarray(self.frequencies, float)
        fin = np.isfinite(w)
        ax.plot(w[fin], np.asarray(self.s_at)[fin], "o", label="largest certified s at w")
        ax.axhline(self.lower, color="g", ls=":", label="certified margin")
        ax.set_xlabel("frequency (rad/s)")
        ax.set_ylabel("s (normalised)")
        ax.legend()
        return ax


def _stable(a):
    ab = balance(a)[0]  # scale-free: the threshold is relative to the balanced realisation
    ev = np.linalg.eigvals(ab)
    return bool(np.all(ev.real < -1e-12 * max(np.linalg.norm(ab, 1), 1e-300)))


def scaled_names(st, scaled, *, real_scalar=False):
    """``scaled`` (one block name or several) as a list of names of ``st``, checked.

    Raises ValueError for an empty list (or, with ``real_scalar=True``, a block that is not a
    real scalar block) and KeyError for an unknown name.

    >>> from mulft import BlockStructure, RealScalar
    >>> scaled_names(BlockStructure([RealScalar("a"), RealScalar("b")]), "b")
    ['b']

    Parameters
    ----------
    st : BlockStructure
        The block structure.
    scaled : str or list of str
        The names.
    real_scalar : bool
        Require real scalar blocks.
    """
    scaled = [scaled] if isinstance(scaled, str) else list(scaled)
    if not scaled:
        raise ValueError("scaled must name at least one block")
    for n in scaled:
        if n not in st.names:
            raise KeyError(f"unknown block {n!r}; blocks: {st.names}")
        if real_scalar and not (st[st.index(n)].is_real and st[st.index(n)].is_scalar):
            raise ValueError(f"scaled block {n!r} must be a real scalar block")
    return scaled


def _piece(plant, st, scaled, prob, grid, *, mode, anchor, direction, s_max, rtol, critical_omega,
           max_solves, max_rounds, deadline=None):
    """One certificate ``[anchor, anchor +- s]`` (or ``[-s, s]``): ``(s, certified, ws, sv, axis,
    msg)`` -- phase 1 (largest ``s`` per frequency) and phase 2 (interval cover)."""
    a, b_w, c_z, d_zw = plant

    def plant_at(s):
        lo, hi = skewed_interval(s, mode, anchor, direction)
        return recenter_plant(a, b_w, c_z, d_zw, st, scaled, lo, hi)

    cache = {}

    def ok_at(s, w):
        key = (float(s), float(w))
        if key not in cache:
            cache[key] = _ok_at(s, w)
        return cache[key][0]

    def _ok_at(s, w):
        try:
            pl = plant_at(s)
        except ValueError:
            return False, None
        if not _stable(pl[0]):
            return False, None
        try:
            m = pl[3] if np.isinf(w) else plant_freqresp(*pl, np.array([w]))[0]
        except ValueError:
            return False, None
        ok, d, g, _ = prob.solve(m)
        return ok, (d, g)

    def largest(w, s_hi):
        """Largest s in (0, s_hi] certified at w (bisection; 0 if none)."""
        if ok_at(s_hi, w):
            return s_hi
        hi, trial = s_hi, s_hi * 0.5
        while trial > s_hi * 1e-6 and not ok_at(trial, w):
            if late():  # nothing certified at w yet
                return 0.0
            hi, trial = trial, trial * 0.25
        if trial <= s_hi * 1e-6:
            return 0.0
        lo = trial
        while hi - lo > rtol * hi and not late():  # out of time: lo is certified at w, keep it
            mid = np.sqrt(lo * hi)
            if ok_at(mid, w):
                lo = mid
            else:
                hi = mid
        return lo

    # ---- phase 1: per-frequency largest s (only where the current s fails) ----------------
    order = list(grid)
    if critical_omega is not None and np.isfinite(critical_omega):
        order = [float(critical_omega)] + order
    order.append(np.inf)
    s = s_max * (1 - 1e-6)
    ws, sv = [], []
    def late():
        return deadline is not None and time.perf_counter() > deadline

    for w in order:
        if late():
            return 0.0, False, ws, sv, None, "time budget (max_time) exhausted"
        if not ok_at(s, w):
            s = largest(w, s)
            ws.append(w)
            sv.append(s)
            if s == 0.0:
                break
    if ws:  # s sits on the edge of feasibility at a frequency: back off so intervals have room
        s *= 1 - 2 * rtol
    # ---- phase 2: interval cover at the final s; a failing gap point lowers s ------------
    axis, msg, stalls = None, "", 0
    for _ in range(max_rounds):
        if late():
            return 0.0, False, ws, sv, axis, "time budget (max_time) exhausted"
        if s <= 0:
            return 0.0, False, ws, sv, axis, "no positive size could be certified"
        pl = plant_at(s)
        if not _stable(pl[0]):
            s = s * 0.5
            continue
        known = {w: v[1] for (s_, w), v in cache.items() if s_ == float(s) and v[0]}
        axis, w_bad = _cover(pl, st, prob, grid, max_solves, known, deadline)
        if axis.certified:
            return float(s), True, ws, sv, axis, msg
        if late():
            return 0.0, False, ws, sv, axis, "time budget (max_time) exhausted"
        if np.isfinite(w_bad) or np.isinf(w_bad):
            s_new = largest(float(w_bad), s)
            ws.append(float(w_bad))
            sv.append(s_new)
            if np.isfinite(w_bad):
                grid = np.unique(np.concatenate([grid, [w_bad]]))
        else:
            s_new = s
        # no progress (a real-mu discontinuity, or tiny intervals next to a tight frequency
        # exhausting the budget): step down by 4 rtol, 16 rtol, ... at most 10 % (the result
        # stays certified, only less tight)
        if s_new < s * (1 - 2 * rtol):
            s = s_new
        else:
            s *= 1 - min(0.1, 4 * rtol * 4.0**stalls)
            stalls += 1
    return 0.0, False, ws, sv, axis, "the frequency axis could not be covered within the budget"


def certified_skewed_margin(sys, scaled, *, mode="symmetric", anchor=0.0, direction=1,
                            s_max=None, rtol=2e-3, omega=None, critical_omega=None, n_grid=16,
                            max_solves=60, max_rounds=6, problem=None, max_pieces=None,
                            piece_rtol=0.05, target=None, solver="auto",
                            max_time=None, restrict=None, piece_growth=None) -> SkewedCertificate:
    """Largest certified size ``s`` of the scaled blocks (others in their unit ball).

    Parameters
    ----------
    sys : UncertainStateSpace or (A, Bw, Cz, Dzw, structure)
        Square structure; the scaled blocks are real scalar blocks.
    scaled : str or list of str
    mode : {"symmetric", "one-sided"}
        ``[-s, s]`` or, from ``anchor`` in ``direction``, ``[anchor, anchor + s]``.
    s_max : float, optional
        Upper end of the search (default 10, or a verified destabilising size).
    rtol : float
        Relative tolerance on ``s`` (bisection at each frequency of a single certificate, and the
        default target ``s_max (1 - 4 rtol)`` of a piecewise one).
    omega : array_like, optional
        Frequencies (rad/s) where ``s(w)`` is computed first (default: 0, the poles).
    critical_omega : float, optional
        Frequency of a known destabilising point (evaluated first).
    max_solves : int
        SDP budget of each interval cover.
    max_rounds : int
        Covers attempted per certificate (a failing gap point lowers ``s`` and restarts it).
    problem : DGFeasibility, optional
        A compiled feasibility test for this structure (re-used across calls, e.g. by branch and
        bound; it keeps its recent certificates for re-use).
    max_pieces : int, optional
        One-sided mode: the interval is certified as a chain of pieces
        ``[anchor, a1], [a1, a2], ...``, each a complete certificate of its own (re-centred plant,
        stable centre, interval cover of the axis), so their union is certified. D-G scalings of a
        long interval of a large repeated block are conservative; a shorter piece next to the
        last one is not. Default 12 one-sided, 1 symmetric (pieces need one-sided mode).
    piece_rtol : float
        Bisection tolerance of each piece but the last (the next piece continues where it ends,
        so a coarse tolerance costs no tightness).
    target : float, optional
        Stop once the certified size reaches it (default ``s_max (1 - 4 rtol)``).
    solver : {"auto", "clarabel", "descent"}
        Back end of the feasibility test when ``problem`` is not given (:class:`DGFeasibility`).
    max_time : float, optional
        Seconds after which no new piece starts and a piece under way gives up between its
        frequency steps (the chain certified so far is returned).
    anchor : float
        Start of a one-sided interval (normalised).
    direction : {1, -1}
        Side of a one-sided interval.
    n_grid : int
        Points of the initial frequency grid (when ``omega`` is None).
    restrict : dict, optional
        ``{block name: "scalar" | "diagonal"}``: restricted D-G scalings of those repeated real
        blocks when ``problem`` is not given (:class:`DGFeasibility`); e.g. a large repeated
        flight block on short one-sided pieces.
    piece_growth : float, optional
        One-sided chains: each piece after the first is tried at most ``piece_growth`` times the
        size of the piece before it (doubling on success with 2; a piece that fails there is
        bisected down as usual). The bisection then starts next to the answer instead of at the
        whole remaining interval, which saves the failing solves of long trial pieces; the
        certificate is the same kind (each piece complete). Default: no cap.

    Returns
    -------
    SkewedCertificate
        ``lower`` is the certified size (the chain of pieces in one-sided mode);
        ``pieces`` lists the normalised interval of each piece.
    """
    t0 = time.perf_counter()
    a, b_w, c_z, d_zw, st = plant_blocks(sys)
    scaled = scaled_names(st, scaled, real_scalar=True)
    if mode not in ("symmetric", "one-sided"):
        raise ValueError(f"mode must be 'symmetric' or 'one-sided', got {mode!r}")
    if direction not in (1, -1):
        raise ValueError(f"direction must be +1 or -1, got {direction!r}")
    s_max = 10.0 if s_max is None else float(s_max)
    if not (s_max > 0 and np.isfinite(s_max)):
        raise ValueError(f"s_max must be positive and finite, got {s_max!r}")
    if not (0 < rtol < 0.5 and 0 < piece_rtol < 0.5):
        raise ValueError(f"rtol and piece_rtol must lie in (0, 0.5), got {rtol!r}, {piece_rtol!r}")
    if max_pieces is None:
        max_pieces = 12 if mode == "one-sided" else 1
    if int(max_pieces) < 1 or (mode == "symmetric" and int(max_pieces) != 1):
        raise ValueError(f"max_pieces must be >= 1 (and 1 in symmetric mode), got {max_pieces!r}")
    target = s_max * (1 - 4 * rtol) if target is None else min(float(target), s_max)
    prob = problem if problem is not None else DGFeasibility(st, solver=solver, restrict=restrict)
    n0 = prob.n_solves
    timings = {"compile": time.perf_counter() - t0}
    deadline = None if max_time is None else t0 + float(max_time)
    try:
        a_hi = recenter_plant(a, b_w, c_z, d_zw, st, scaled,
                              *skewed_interval(s_max, mode, anchor, direction))[0]
    except ValueError:
        a_hi = a
    grid = default_frequency_grid(a_hi, n_grid, per_mode=3) if omega is None else \
        np.unique(np.asarray(omega, float))
    total, pieces, ws_all, sv_all, axis, msg = 0.0, [], [], [], None, ""
    if piece_growth is not None and not float(piece_growth) > 1:
        raise ValueError(f"piece_growth must be > 1, got {piece_growth!r}")
    for k in range(int(max_pieces)):
        left = s_max - total
        last = k == int(max_pieces) - 1 or left <= 1.5 * (s_max - target) or left < 0.05 * s_max
        trial = left
        if piece_growth is not None and pieces:
            prev = abs(pieces[-1][1] - pieces[-1][0])
            if float(piece_growth) * prev < left:
                trial, last = float(piece_growth) * prev, False
        anc = anchor + direction * total
        s, ok, ws, sv, ax, m = _piece((a, b_w, c_z, d_zw), st, scaled, prob, grid, mode=mode,
                                      anchor=anc, direction=direction, s_max=trial,
                                      rtol=rtol if last else max(rtol, piece_rtol),
                                      critical_omega=critical_omega, max_solves=max_solves,
                                      max_rounds=max_rounds, deadline=deadline)
        ws_all += list(ws)
        sv_all += [total + x for x in sv]
        if not ok or s <= 0:
            msg = m if not pieces else f"piece {k + 1} not certified ({m}); the chain before it is"
            break
        axis = ax
        pieces.append(tuple(float(x) for x in skewed_interval(s, mode, anc, direction)))
        total += s
        if total >= target or (deadline is not None and time.perf_counter() > deadline):
            break
    certified = bool(pieces)
    timings["total"] = time.perf_counter() - t0
    lo_hi = skewed_interval(total if certified else 0.0, mode, anchor, direction)
    if not certified and not msg:
        msg = "no positive size could be certified"
    return SkewedCertificate(float(total) if certified else 0.0, tuple(float(x) for x in lo_hi),
                             certified, s_max, np.array(ws_all, float), np.array(sv_all, float), axis,
                             prob.n_solves - n0, timings, msg, pieces, getattr(prob, "n_reused", 0))
