"""Fuel ranges across drain-segment boundaries: one fuel-mass LFT per segment piece.

Within one drain segment of the pylon tank (``middle``: 2600-1300 lb, ``aft``: 1300-650 lb,
``forward``: 650-0 lb) the generalised mass is exactly affine in the fuel mass
(:meth:`lft_builders.cases.heavy_store.HeavyStoreWing.fuel_mass_sensitivity`); at a boundary the
slope changes (another compartment starts to drain, the tank centre of gravity moves the other
way). A fuel range that crosses a boundary is therefore covered by pieces, each with the physical
slope of its own segment, all in the modal basis of the row's fuel state (so every piece is the
same structural model). Each piece gets its own LFT and its own robust bounds; the row reports
the worst over the pieces with its physical parameter set
(:func:`lft_builders.study.parts.robust_bounds`).

Examples
--------
>>> drain_pieces(1100.0, 1500.0)
[(1100.0, 1300.0, 'aft'), (1300.0, 1500.0, 'middle')]
>>> drain_pieces(1800.0, 2200.0)
[(1800.0, 2200.0, 'middle')]
"""

from __future__ import annotations

import numpy as np

from lft_builders.cases.heavy_store.fuel import COMPARTMENTS, DRAIN_ORDER, FULL_FUEL_LB

__all__ = ["drain_pieces", "segment_bounds", "fuel_piece_models", "row_pieces", "piece_lft", "contains_fuel",
           "lowest_certificate_options", "end_text", "worst_over_pieces"]


def segment_bounds() -> dict:
    """``{segment: (low_lb, high_lb)}`` of the drain segments (fuel per tank).

    Returns
    -------
    dict
        The segment a compartment drains, with the total fuel range over which it drains.
    """
    cap = {c.name: c.capacity_lb for c in COMPARTMENTS}
    out, hi = {}, FULL_FUEL_LB
    for name in DRAIN_ORDER:
        out[name] = (hi - cap[name], hi)
        hi -= cap[name]
    return out


def drain_pieces(lo_lb: float, hi_lb: float) -> list:
    """Split ``[lo_lb, hi_lb]`` at the drain-segment boundaries.

    Parameters
    ----------
    lo_lb, hi_lb : float
        Fuel range per tank [lb], ``0 <= lo_lb <= hi_lb <= 2600``.

    Returns
    -------
    list of (float, float, str)
        ``(low, high, segment)`` per piece, ascending.

    Raises
    ------
    ValueError
        An empty or reversed range, or one outside [0, 2600] lb.
    """
    lo, hi = float(lo_lb), float(hi_lb)
    if not (0.0 <= lo < hi <= FULL_FUEL_LB):
        raise ValueError(f"fuel range must satisfy 0 <= low < high <= {FULL_FUEL_LB:g} lb, "
                         f"got [{lo:g}, {hi:g}]")
    out = []
    for seg, (s_lo, s_hi) in sorted(segment_bounds().items(), key=lambda kv: kv[1][0]):
        a, b = max(lo, s_lo), min(hi, s_hi)
        if b - a > 1e-9:
            out.append((a, b, seg))
    return out


def fuel_piece_models(model, lo_lb: float, hi_lb: float, nominal_lb: float) -> list:
    """Base modal model and fuel parameter of each piece of ``[lo_lb, hi_lb]``.

    Parameters
    ----------
    model : HeavyStoreWing
        The row's structural model (its modes are the basis of every piece).
    lo_lb, hi_lb : float
        Fuel range per tank [lb].
    nominal_lb : float
        The row's fuel state: the nominal of the piece that contains it; the other pieces are
        based at their end nearest to it.

    Returns
    -------
    list of (ModalModel, StructuralParameter, str)
        Per piece: the generalised model at its base fuel (exact FE mass projected on the row's
        modes, same stiffness and pylon damping), the fuel parameter with that segment's slope,
        and the segment name.
    """
    from lft_builders.robust.parameters import mass_parameter

    out = []
    for a, b, seg in drain_pieces(lo_lb, hi_lb):
        base = min(max(float(nominal_lb), a), b)
        modal = model.modal if abs(base - model.fuel.fuel_lb) < 1e-9 else model.modal_in_basis(base)
        par = mass_parameter("fuel", model.fuel_mass_sensitivity(seg), a, b, base, unit="lb")
        out.append((modal, par, seg))
    return out


def row_pieces(ctx, case, fuel_lb, altitude_m=None):
    """``([(base ModalModel, structural parameters, label), ...], notes)`` of one robust row.

    A fuel range inside one drain segment is one piece (the row's own model); one that crosses a
    segment boundary gets one piece per segment, each with its own physical slope.

    Parameters
    ----------
    ctx : StudyContext
        The study context (its ``[robust]`` settings).
    case : CaseModel
        The row's case state.
    fuel_lb : float or None
        The row's fuel per tank [lb].
    altitude_m : float, optional
        Unused here (the pieces do not depend on it); kept for a uniform call.

    Returns
    -------
    (list, list of str)
    """
    from lft_builders.study.context import structural_parameters

    structural, notes = structural_parameters(ctx.spec.robust, case, fuel_lb)
    fuel = [sp for sp in structural if sp.name == "fuel"]
    if not fuel or not notes:
        return [(case.modal, structural, "")], []
    others = [sp for sp in structural if sp.name != "fuel"]
    f = fuel[0]
    pieces = [(base, [par] + others, f"{par.lower:g}-{par.upper:g} lb ({seg} segment)")
              for base, par, seg in fuel_piece_models(case.model, f.lower, f.upper, fuel_lb)]
    return pieces, [f"fuel range [{f.lower:g}, {f.upper:g}] lb crosses a drain-segment boundary: "
                    f"{len(pieces)} pieces, one fuel-mass LFT per segment with its own slope"]


def piece_lft(ctx, case, base, structural, altitude_m=None):
    """Mach LFT of one piece: the row's own (``base is case.modal``) or on the piece's base model.

    Parameters
    ----------
    ctx : StudyContext
    case : CaseModel
    base : ModalModel
        The piece's base modal model (same modes as ``case``).
    structural : list of StructuralParameter
    altitude_m : float, optional
        Geometric altitude [m] (default: the study's).

    Returns
    -------
    FlutterLFT
    """
    from lft_builders.robust.lfts import mach_lft

    if base is case.modal:
        return ctx.mach_lft(case, structural, altitude_m=altitude_m)
    return mach_lft(base, case.rfa(), mach=ctx.mach_nominal(case), mach_range=ctx.mach_range(case),
                    altitude_m=ctx.altitude(altitude_m), order=ctx.spec.mach_order, structural=structural)


def contains_fuel(structural, fuel_lb) -> bool:
    """The piece's fuel range contains the row's fuel state (or the row has no fuel parameter).

    Parameters
    ----------
    structural : list of StructuralParameter
        The piece's parameters.
    fuel_lb : float or None
        The row's fuel per tank [lb].

    Returns
    -------
    bool
    """
    fuel = [sp for sp in structural if sp.name == "fuel"]
    return not fuel or fuel_lb is None or fuel[0].lower - 1e-9 <= fuel_lb <= fuel[0].upper + 1e-9


def lowest_certificate_options(flt, max_pieces: int = 12) -> dict:
    """Certificate options of the lowest end: restricted (diagonal) D-G scalings on a large repeated
    flight block (valid, conservative on long pieces; 64 instead of 2048 parameters for a 32x
    repeated Mach block; measured on the heavy-store 2000-lb row: a first piece twice as long as
    with scalar scalings in half the time), one chain of at most ``max_pieces`` pieces (a
    deterministic budget: the bound certified so far is kept when it runs out), each piece tried
    at twice the length of the one before it first (``piece_growth``).

    Parameters
    ----------
    flt : FlutterLFT
        The row's (or piece's) Mach LFT.
    max_pieces : int
        Chained Mach pieces of the lowest-end certificate.

    Returns
    -------
    dict
        ``mu_options`` of :func:`lft_builders.robust.margin.robust_flutter_margin`.
    """
    st = flt.system.structure
    k = st[st.index(flt.flight)]
    opts = {"segments": 1, "max_pieces": int(max_pieces), "piece_growth": 2.0}
    if getattr(k, "size", 1) > 8:
        opts["restrict"] = {flt.flight: "diagonal"}
    return opts


def end_text(res) -> str:
    """The reached flutter value of one end as text.

    Parameters
    ----------
    res : RobustFlutterMargin
        One end of a robust row.

    Returns
    -------
    str
    """
    v = None if res.point is None else res.point.value
    return "-" if v is None else f"{v:.4f}"


def worst_over_pieces(ends):
    """Lowest and highest ends over the pieces of a row (certified bounds: the worst piece's
    bound is replaced by the minimum / maximum over all pieces, certified only if all are).

    Parameters
    ----------
    ends : list of (RobustFlutterMargin, RobustFlutterMargin, ModalModel, list)
        Per piece: lowest end, highest end, base model, structural parameters.

    Returns
    -------
    (RobustFlutterMargin, RobustFlutterMargin, tuple, tuple)
        Lowest and highest ends over the row, and ``(base, structural)`` of their pieces.
    """
    from dataclasses import replace

    def val(res, inf):
        return res.point.value if res.point is not None else inf

    i_lo = min(range(len(ends)), key=lambda i: val(ends[i][0], np.inf))
    i_hi = max(range(len(ends)), key=lambda i: val(ends[i][1], np.inf))
    lowest, highest = ends[i_lo][0], ends[i_hi][1]
    if len(ends) > 1:
        cert_lo = all(e[0].certified for e in ends)
        cert_hi = all(e[1].certified for e in ends)
        lowest = replace(lowest, certified=cert_lo,
                         lower_bound=min(e[0].lower_bound for e in ends) if cert_lo else lowest.lower_bound)
        highest = replace(highest, certified=cert_hi,
                          upper_bound=max(e[1].upper_bound for e in ends) if cert_hi else highest.upper_bound)
    return lowest, highest, ends[i_lo][2:], ends[i_hi][2:]
