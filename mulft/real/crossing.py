"""Exact, grid-free imaginary-axis crossings for one repeated real parameter.

For the uncertain state-space plant (see :class:`mulft.UncertainStateSpace`)

    xdot = A x + Bw w,   z = Cz x + Dzw w,   w = Delta z,

the closed-loop matrix is ``A(Delta) = A + Bw Delta (I - Dzw Delta)^-1 Cz``. Along a fixed real
direction ``Delta = t * D0`` (one repeated real parameter is the case ``D0 = I``; a ray in the
space of several real parameters is the general case) the loop is an LFT in the single real
scalar ``t``. This module finds *every* real ``t`` at which an eigenvalue of ``A(t D0)`` lies on
the imaginary axis, without any frequency grid:

* ``kronecker`` (default for small models): with the descriptor form
  ``E xi' = (F0 + t F1) xi``, ``xi = [x; w]``, ``E = diag(I, 0)``, two eigenvalues with
  ``lambda_i + lambda_j = 0`` (a pair ``+-j omega``, or ``lambda = 0``) exist exactly when the
  Kronecker sum ``F(t) (x) E + E (x) F(t)`` is singular. After deleting the rows and columns
  that vanish identically (the ``w (x) w`` index pairs, which span the common kernel
  ``ker E (x) ker E``) this is a *linear* generalised eigenvalue problem in ``t`` of size
  ``nx^2 + 2 nx nw`` (``nx^2`` when ``Dzw D0 = 0``). Its real eigenvalues are the candidates.
* ``p11`` (for large models): real eigenvalues of ``D0 M(j omega)`` are located by minimising
  ``|Im lambda_i(omega)|`` from a dense frequency grid with Brent refinement (``t = 1/lambda``),
  plus ``omega = 0``, and by a sign change of ``Im lambda_i`` along branches tracked between grid
  points (catches branches sharper than the grid). In ``t_range`` the eigenvalues of ``A(t D0)``
  are also tracked along ``t`` (sign change of each branch's real part, bisection): grid-free in
  frequency, it misses only a stability window narrower than the ``t`` sampling. Outside
  ``t_range`` this is a search, not a proof; the result says which method ran.

Every candidate is *verified* by one eigenvalue solve of ``A(t D0)`` (an eigenvalue on the axis
to a relative tolerance) after a few Newton steps on ``Re lambda(t)``; spurious roots (real pairs
``lambda, -lambda``, ill-posed points) are removed. Ill-posedness ``det(I - t Dzw D0) = 0`` (a
crossing "at infinite frequency") is reported as its own kind.

Examples
--------
>>> import numpy as np
>>> a = np.array([[0.0, 1.0], [-1.0, -0.2]])           # x'' + 0.2 x' + (1 + t) x = 0 ... with
>>> b = np.array([[0.0], [1.0]]); c = np.array([[0.0, 0.5]])   # damping 0.2 - 0.5 t
>>> res = real_crossings(a, b, c, np.zeros((1, 1)))
>>> round(res.margin, 6), round(res.critical.omega, 6)
(0.4, 1.0)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mulft.plant import Plant, as_2d, check_plant, close_blocks, plant_blocks
from mulft.real.continuation import balance_loop
from mulft.real.crossing_search import (
    axis_eigenvalue,
    is_transversal,
    p11_candidates,
    refine_crossing,
    scalar_closed_loop,
    t_sweep_candidates,
)
from mulft.real.enclosures import stability_verdict
from mulft.real.kron_enclosure import kron_lowrank_crossings, modal_loop, zero_crossings
from mulft.serialize import json_float

__all__ = [
    "Crossing",
    "CrossingResult",
    "real_crossings",
    "parameter_crossings",
]

_KRON_MAX = 2500  # largest Kronecker pencil solved densely by default
_T_MAX = 1e10  # candidates beyond are rounding artefacts (A(t) is dominated by t B C)
_T_CAP = 1e4  # with no crossing on a side the stable range is certified up to |t| = _T_CAP


@dataclass
class Crossing:
    """One imaginary-axis crossing along ``Delta = t * D0``.

    Attributes
    ----------
    t : float
        Signed scale of the direction (normalised units).
    omega : float
        Frequency (rad/s) of the eigenvalue on the axis (``0`` divergence, ``inf`` ill-posed).
    eigenvalue : complex
        The verified eigenvalue of ``A(t D0)`` closest to the axis (nan for ill-posed points).
    residual : float
        ``|Re lambda| / max(|lambda|, scale)``, relative distance to the axis.
    kind : str
        ``"flutter"`` (omega > 0), ``"divergence"`` (omega = 0) or ``"illposed"``.
    crosses : bool or None
        True when the number of right-half-plane eigenvalues differs on the two sides of ``t``
        (a transversal crossing), False for a touch, None when not checked.
    """

    t: float
    omega: float
    eigenvalue: complex
    residual: float
    kind: str
    crosses: bool | None = None

    def to_dict(self) -> dict:
        return {
            "t": float(self.t),
            "omega_rad_s": json_float(self.omega),
            "eigenvalue": [json_float(np.real(self.eigenvalue)), json_float(np.imag(self.eigenvalue))],
            "residual": json_float(self.residual),
            "kind": self.kind,
            "crosses": self.crosses,
        }


@dataclass
class CrossingResult:
    """All verified crossings along a direction and the resulting margins.

    Attributes
    ----------
    crossings : list of Crossing
        Sorted by ``|t|``.
    margin : float
        Smallest ``|t|`` over all crossings (``inf`` when none); 0 if nominally unstable.
    margin_positive, margin_negative : float
        Smallest crossing with ``t > 0`` / ``|t|`` with ``t < 0`` (one-sided margins).
    nominally_stable : bool
    method : str
        ``"kronecker"`` (exact up to eigen-solver accuracy) or ``"p11"`` (grid + Brent search).
    n_candidates : int
        Real candidate roots before verification.
    certified : bool
        Nominal stability is proven and, on each side, the stable range is proven (low-rank
        Kronecker determinant with a verified cover, :mod:`mulft.real.kron_enclosure`) up to the
        first crossing (or to ``|t| = 1e4`` when there is none), and a direct-eigenvalue scan of
        that range found no earlier instability. False for the ``p11`` search (not a proof).
    certified_positive, certified_negative : float
        Proven stable for ``-certified_negative <= t <= certified_positive``: certified lower
        bounds on ``margin_positive`` / ``margin_negative`` (equal to them up to ``1e-6``
        relative when ``certified``).
    notes : list of str
        Why a result is not certified, crossings added by the direct cross-check.
    """

    crossings: list = field(default_factory=list)
    margin: float = np.inf
    margin_positive: float = np.inf
    margin_negative: float = np.inf
    nominally_stable: bool = True
    method: str = "kronecker"
    n_candidates: int = 0
    certified: bool = False
    certified_positive: float = 0.0
    certified_negative: float = 0.0
    notes: list = field(default_factory=list)

    @property
    def critical(self) -> Crossing | None:
        """The crossing with the smallest ``|t|`` (None when there is none)."""
        return self.crossings[0] if self.crossings else None

    def first(self, side: str = "both") -> Crossing | None:
        """Smallest crossing on one side: ``"both"``, ``"positive"`` or ``"negative"``."""
        if side not in ("both", "positive", "negative"):
            raise ValueError(f"side must be 'both', 'positive' or 'negative', got {side!r}")
        for c in self.crossings:
            if side == "both" or (side == "positive") == (c.t > 0):
                return c
        return None

    def to_dict(self) -> dict:
        return {
            "crossings": [c.to_dict() for c in self.crossings],
            "margin": json_float(self.margin),
            "margin_positive": json_float(self.margin_positive),
            "margin_negative": json_float(self.margin_negative),
            "nominally_stable": bool(self.nominally_stable),
            "method": self.method,
            "n_candidates": int(self.n_candidates),
            "certified": bool(self.certified),
            "certified_positive": json_float(self.certified_positive),
            "certified_negative": json_float(self.certified_negative),
            "notes": list(self.notes),
        }


def real_crossings(a, b_w=None, c_z=None, d_zw=None, direction=None, *, method="auto", vtol=1e-6,
                   check_crossing=True, t_range=(-2.0, 2.0), verify=True) -> CrossingResult:
    """All real ``t`` for which ``A(t D0)`` has an eigenvalue on the imaginary axis.

    Parameters
    ----------
    a : array_like or Plant
        ``A`` (nx, nx), or a :class:`mulft.Plant` (then ``b_w, c_z, d_zw`` are taken from it and
        must not be given; pass ``direction`` by keyword).
    b_w, c_z, d_zw : array_like
        Plant blocks: ``Bw`` (nx, nw), ``Cz`` (nz, nx), ``Dzw`` (nz, nw).
    direction : array_like, optional
        Real perturbation direction ``D0`` of shape ``(nw, nz)``; default identity (one repeated
        real scalar ``w = t z``, needs ``nw == nz``).
    method : {"auto", "kronecker", "p11"}
        ``auto`` uses the Kronecker pencil when its size is at most 2500, else ``p11``.
    vtol : float
        Relative distance to the axis (``|Re lambda| / |lambda|``) accepted in verification.
    check_crossing : bool
        Also count right-half-plane eigenvalues on both sides of each root (``Crossing.crosses``).
    t_range : (float, float)
        ``p11`` only: interval of ``t`` in which the eigenvalues of ``A(t D0)`` are also tracked
        along ``t`` (adaptive sampling, sign change of each branch's real part, bisection). There
        a crossing is missed only if a branch crosses the axis twice between two final samples
        (a stability window narrower than the ``t`` spacing, about ``(t_hi - t_lo) / 200`` before
        refinement); outside it the result rests on the frequency search alone.
    verify : bool
        Certify the stable range on both sides and cross-check it with direct eigenvalue solves
        (``CrossingResult.certified``, ``certified_positive/negative``); a crossing missed by the
        search but found by the scan is added. ``False`` skips this (searches that only need
        verified destabilising points, e.g. the ray search).

    Returns
    -------
    CrossingResult
        Verified crossings sorted by ``|t|`` and the margins (normalised units). A nominally
        unstable ``A`` gives ``margin = 0`` and ``nominally_stable = False``.
    """
    if isinstance(a, Plant):
        if not (b_w is None and c_z is None and d_zw is None):
            raise TypeError("real_crossings(plant, ...) takes the plant blocks from the Plant; "
                            "pass direction by keyword")
        a, b_w, c_z, d_zw = a.a, a.b_w, a.c_z, a.d_zw
    a, b_w, c_z, d_zw = check_plant(a, b_w, c_z, d_zw)
    if np.iscomplexobj(a) or np.iscomplexobj(b_w) or np.iscomplexobj(c_z) or np.iscomplexobj(d_zw):
        raise TypeError("real_crossings needs a real plant (A, Bw, Cz, Dzw)")
    nw, nz = b_w.shape[1], c_z.shape[0]
    if direction is None:
        if nw != nz:
            raise ValueError(f"a direction is needed when nw ({nw}) != nz ({nz})")
        d0 = np.eye(nw)
    else:
        d0 = as_2d("direction", direction, rows=nw, cols=nz)
        if np.iscomplexobj(d0):
            raise TypeError("direction must be real")
    rows = np.flatnonzero(np.any(d0 != 0, axis=1))
    b = b_w[:, rows]
    c = d0[rows] @ c_z
    d = d0[rows] @ d_zw[:, rows]
    t_range = tuple(float(x) for x in np.ravel(t_range))
    if len(t_range) != 2 or not all(np.isfinite(t_range)) or t_range[0] >= t_range[1]:
        raise ValueError(f"t_range must be two finite floats (lo < hi), got {t_range}")
    return _crossings_scalar(a, b, c, d, method=method, vtol=vtol, check_crossing=check_crossing,
                             t_range=t_range, verify=verify)


def _crossings_scalar(a, b, c, d, *, method="auto", vtol=1e-6, check_crossing=True,
                      t_range=(-2.0, 2.0), verify=True):
    nx, k = a.shape[0], d.shape[0]
    res = CrossingResult()
    verdict = (stability_verdict(a)[0] if verify else not np.any(np.linalg.eigvals(a).real >= 0)) \
        if nx else True
    if verdict is False:
        res.nominally_stable = False
        res.margin = res.margin_positive = res.margin_negative = 0.0
        res.certified, res.certified_positive, res.certified_negative = True, 0.0, 0.0
    if verdict is None:
        res.notes.append("nominal stability not proven (an eigenvalue enclosure meets the axis)")
    kron_size = nx * nx + (2 * nx * k if np.any(d) else 0)
    if method == "auto":
        method = "kronecker" if kron_size <= _KRON_MAX else "p11"
    if method not in ("kronecker", "p11"):
        raise ValueError(f"method must be 'auto', 'kronecker' or 'p11', got {method!r}")
    res.method = method
    ab, bb, cb, db = balance_loop(a, b, c, d)
    certify = None
    if k == 0 or nx == 0:
        cands, ncand = np.zeros(0), 0
    elif method == "kronecker":
        am, bm, cm, dm = balance_loop(*modal_loop(ab, bb, cb, db)[:4])
        cands, certify = kron_lowrank_crossings(am, bm, cm, dm)
        ncand = cands.size
    else:
        cands, ncand = p11_candidates(a, b, c, d)
        c2, n2 = t_sweep_candidates(a, b, c, d, *t_range)
        cands, ncand = np.concatenate([cands, c2]), ncand + n2
    if k and nx:
        z = zero_crossings(ab, bb, cb, db)
        cands, ncand = np.concatenate([cands, z]), ncand + z.size
    res.n_candidates = ncand
    found = [cr for t in cands if (cr := _verified_crossing(a, b, c, d, t, vtol)) is not None]
    # ill-posedness: det(I - t d) = 0 at t = 1/real eigenvalue of d
    if k and np.any(d):
        for mu_ in np.linalg.eigvals(d):
            if abs(mu_.imag) <= 1e-9 * abs(mu_) and abs(mu_) > 1e-12 * max(np.abs(d).max(), 1e-300):
                found.append(Crossing(float(1 / mu_.real), np.inf, complex(np.nan, np.nan), 0.0, "illposed"))
    uniq = _unique_sorted(found)
    if check_crossing:
        for cr in uniq:
            if cr.kind == "illposed":
                continue
            cr.crosses = is_transversal(a, b, c, d, cr.t, cr.eigenvalue)
    res.crossings = uniq
    if verify and res.nominally_stable and nx and k:
        _cross_check(a, b, c, d, res, certify, proven_stable=verdict is True, vtol=vtol)
    if res.nominally_stable:
        pos = [cr.t for cr in res.crossings if cr.t > 0]
        neg = [-cr.t for cr in res.crossings if cr.t < 0]
        res.margin_positive = min(pos) if pos else np.inf
        res.margin_negative = min(neg) if neg else np.inf
        res.margin = min(res.margin_positive, res.margin_negative)
    return res


def _verified_crossing(a, b, c, d, t, vtol):
    """A Crossing at candidate ``t`` after Newton refinement, or None when not verified."""
    k = d.shape[0]
    if t == 0 or not np.isfinite(t) or abs(t) > _T_MAX:
        return None
    t, _ = refine_crossing(a, b, c, d, float(t))
    try:
        acl, _ = scalar_closed_loop(a, b, c, d, t)
    except np.linalg.LinAlgError:
        return None
    if not np.all(np.isfinite(acl)):
        return None
    if k and np.linalg.cond(np.eye(k) - t * d) > 1e10:
        return None  # next to an ill-posed point (reported separately)
    # scale of the problem at t: an eigenvalue that is tiny against it sits at the origin
    scale = np.linalg.norm(a, 1) + np.linalg.norm(acl - a, 1)
    _, lam, r = axis_eigenvalue(acl, scale)
    if r > vtol:
        return None
    om = abs(lam.imag)
    big = max(np.abs(np.linalg.eigvals(acl)).max(), 1e-6 * scale, 1e-300)
    kind = "divergence" if om <= 1e-9 * big else "flutter"
    return Crossing(float(t), 0.0 if kind == "divergence" else float(om), complex(lam), float(r), kind)


def _unique_sorted(found):
    found = sorted(found, key=lambda cr: abs(cr.t))
    uniq = []
    for cr in found:
        if any(abs(cr.t - u.t) <= 1e-9 * abs(cr.t) and cr.kind == u.kind for u in uniq):
            continue
        uniq.append(cr)
    return uniq


def _cross_check(a, b, c, d, res, certify, *, proven_stable, vtol, cap=_T_CAP, n_scan=40):
    """Certify the stable range on both sides and cross-check it with the direct model.

    ``certify`` (Kronecker route) proves ``det K(t) != 0`` from 0 to just before the first
    crossing on each side (or to ``cap``); the direct eigenvalues are also scanned on that
    range. A scan point found unstable means a missed crossing: its onset is bisected and added
    (verified), and the side is not certified.
    """
    ok_all = proven_stable
    ends, covers = {}, {}
    for sgn in (1.0, -1.0):
        first = [cr.t for cr in res.crossings if sgn * cr.t > 0]
        end = min(first, key=abs) if first else sgn * cap
        end = sgn * min(abs(end), cap)  # beyond |t| = cap nothing is claimed
        onset = _scan_unstable(a, b, c, d, end, n_scan)
        if onset is not None:
            cr = _bisect_onset(a, b, c, d, onset, vtol)
            if cr is not None and abs(cr.t) < abs(end) * (1 - 1e-6):
                res.crossings = _unique_sorted(res.crossings + [cr])
                res.notes.append(f"the direct scan found a crossing at t = {cr.t:.9g} that the "
                                 f"{res.method} search had missed")
                end = cr.t
                ok_all = False
        ends[sgn] = end
    # the symmetric margin needs each side only up to the smaller first crossing
    need = min(abs(ends[1.0]), abs(ends[-1.0]))
    for sgn in (1.0, -1.0):
        covers[sgn] = (certify(sgn * min(abs(ends[sgn]), need)) if certify is not None
                       and proven_stable else 0.0)
    res.certified_positive, res.certified_negative = abs(covers[1.0]), abs(covers[-1.0])
    for sgn in (1.0, -1.0):
        if abs(covers[sgn]) < need * (1 - 1e-6):
            ok_all = False
            if certify is not None:
                res.notes.append(f"stable range certified only up to t = {covers[sgn]:.9g} "
                                 f"(first crossing at {ends[sgn]:.9g})")
    res.certified = bool(ok_all and certify is not None)
    if certify is None:
        res.notes.append(f"the {res.method} search is not a proof: margin not certified")


def _n_rhp(acl):
    ev = np.linalg.eigvals(acl)
    return int(np.sum(ev.real > 0)), ev


def _scan_unstable(a, b, c, d, end, n):
    """First sample ``t`` between 0 and ``end`` (excluded) where ``A(t)`` is unstable, else None."""
    ts = end * np.unique(np.concatenate([np.linspace(0, 1, n + 1)[1:-1],
                                         np.geomspace(1e-4, 1, n // 2)[:-1], [1 - 1e-5]]))
    for t in ts:
        try:
            acl, _ = scalar_closed_loop(a, b, c, d, t)
        except np.linalg.LinAlgError:
            continue
        if np.all(np.isfinite(acl)) and _n_rhp(acl)[0] > 0:
            return t
    return None


def _bisect_onset(a, b, c, d, t_bad, vtol):
    lo, hi = 0.0, float(t_bad)
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        try:
            n_mid = _n_rhp(scalar_closed_loop(a, b, c, d, mid)[0])[0]
        except np.linalg.LinAlgError:
            break
        lo, hi = (lo, mid) if n_mid > 0 else (mid, hi)
        if abs(hi - lo) <= 1e-13 * abs(hi):
            break
    cr = _verified_crossing(a, b, c, d, hi, max(vtol, 1e-4))
    if cr is None:
        acl = scalar_closed_loop(a, b, c, d, hi)[0]
        ev = np.linalg.eigvals(acl)
        lam = ev[int(np.argmax(ev.real))]
        cr = Crossing(float(hi), float(abs(lam.imag)), complex(lam), float(abs(lam.real) / max(abs(lam), 1e-300)),
                      "flutter" if abs(lam.imag) > 1e-9 * max(abs(lam), 1e-300) else "divergence")
    cr.crosses = True
    return cr


def parameter_crossings(sys, block: str | None = None, *, fixed=None, method="auto",
                        vtol=1e-6) -> CrossingResult:
    """Exact crossings in one real block of an uncertain state-space model.

    Parameters
    ----------
    sys : UncertainStateSpace
        Any object with ``.structure`` and plant blocks ``.a, .b_w, .c_z, .d_zw``.
    block : str, optional
        Name of the real scalar block to vary (default: the only block).
    fixed : dict, optional
        Normalised values for the *other* blocks (default 0, i.e. nominal); they are closed into
        the plant first.
    method : {'auto', 'kronecker', 'p11'}
        See :func:`real_crossings`.
    vtol : float
        See :func:`real_crossings`.

    Returns
    -------
    CrossingResult
        ``t`` is the normalised value of ``block``.
    """
    a, b_w, c_z, d_zw, st = plant_blocks(sys)
    if block is None:
        if len(st) != 1:
            raise ValueError(f"name the block to vary; structure has {st.names}")
        block = st.names[0]
    i = st.index(block)
    if not st[i].is_real:
        raise ValueError(f"block {block!r} is not a real scalar block")
    others = {n: (fixed or {}).get(n, 0.0) for n in st.names if n != block}
    unknown = sorted(set(fixed or {}) - set(st.names))
    if unknown:
        raise KeyError(f"unknown block name(s) {unknown}; structure has {st.names}")
    return real_crossings(close_blocks(a, b_w, c_z, d_zw, st, others), method=method, vtol=vtol)

