"""Free-frequency search for the smallest destabilising perturbation of several real parameters.

For a purely real structure the frequency is never gridded: along each ray ``Delta = t * D(u)``
in the space of the (scaled) blocks the exact imaginary-axis crossings are found by
:func:`mulft.real.crossing.real_crossings`, and a pattern search over the ray directions (and the
values of the blocks held inside their unit interval, for a skewed margin) minimises the size of
the crossing. Every returned point is verified by an eigenvalue solve, so the result is an
UPPER bound on the (skewed) real stability margin, found without any frequency grid.

:func:`real_ray_search` and :class:`RaySearchResult` are re-exported by :mod:`mulft.real.crossing`.

Examples
--------
The two-parameter plant of the research digest (case C3) has the exact real margin ``sqrt(2)``:

>>> import numpy as np
>>> from mulft import BlockStructure, RealScalar
>>> A, C = np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([[1.0, 1.0], [0.0, 1.0]])
>>> st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
>>> res = real_ray_search((A - C, np.eye(2), -C, np.zeros((2, 2)), st))
>>> bool(abs(res.alpha - np.sqrt(2)) < 1e-9)
True
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mulft.plant import close_blocks, closed_loop_a, plant_blocks
from mulft.real.crossing import Crossing, real_crossings
from mulft.serialize import json_float

__all__ = ["RaySearchResult", "real_ray_search"]


@dataclass
class RaySearchResult:
    """Smallest destabilising real perturbation found by a ray search.

    Attributes
    ----------
    alpha : float
        Size of the destabilising perturbation in the scaled blocks (``inf`` if none found): for
        the ordinary margin ``max |delta_i|``; for a skewed search the common scale of the scaled
        blocks with the fixed blocks inside their unit interval.
    values : dict
        Normalised values of every block at the destabilising point.
    omega : float
        Frequency of the eigenvalue on the axis (rad/s; ``inf`` for an ill-posed point).
    crossing : Crossing or None
    n_evals : int
        Number of exact crossing solves.
    """

    alpha: float
    values: dict
    omega: float
    crossing: Crossing | None
    n_evals: int

    def to_dict(self) -> dict:
        return {
            "alpha": json_float(self.alpha),
            "values": {k: float(v) for k, v in self.values.items()},
            "omega_rad_s": json_float(self.omega),
            "crossing": None if self.crossing is None else self.crossing.to_dict(),
            "n_evals": int(self.n_evals),
        }


def _corners(m, cap, rng):
    if m == 0:
        return np.zeros((1, 0))
    if 2**m <= cap:
        idx = np.arange(2**m)[:, None]
        return 1.0 - 2.0 * ((idx >> np.arange(m)) & 1)
    return rng.choice([-1.0, 1.0], size=(cap, m))


def real_ray_search(sys, *, scaled=None, starts=None, n_random=8, max_corners=64, rng=0,
                    xtol=1e-5, max_evals=2000, method="auto", n_starts=4,
                    screen=True) -> RaySearchResult:
    """Smallest destabilising perturbation of a purely real structure (free frequency).

    The frequency is never gridded: for a direction ``u`` of the scaled blocks (and values
    ``theta`` of the fixed blocks, closed into the plant) the exact crossing along the ray
    ``t * u`` is found by :func:`real_crossings`; a pattern search over ``(theta, u)`` started
    from the corners of the box (the usual worst cases) and random points minimises the size.
    Every returned point is verified by an eigenvalue solve (a pole on the axis), so
    ``alpha`` is an upper bound on the (skewed) stability margin.

    Parameters
    ----------
    sys : UncertainStateSpace or (A, Bw, Cz, Dzw, structure)
    scaled : list of str, optional
        Blocks whose size is sought (default all). The others range over ``[-1, 1]``.
    starts : list of dict, optional
        Extra starting points (normalised values per block), e.g. from mu lower bounds.
    n_random : int
        Random starting points besides the corners.
    max_corners : int
        Corners of the box tried (all of them when ``2**n <= max_corners``).
    xtol : float
        Final step of the pattern search (normalised units).
    max_evals : int
        Budget of exact crossing solves.
    method : str
        Passed to :func:`real_crossings`.
    n_starts : int
        Best starting points refined by the pattern search (duplicates skipped).
    screen : bool
        Pattern-search trial points are first checked by one eigenvalue solve of the model at
        the current best size (both signs); only those unstable there get an exact crossing.
    rng : int or numpy.random.Generator
        Seed of the random starts.

    Notes
    -----
    Cost control (the exact crossings dominate): one solve gives the crossings of both signs of
    ``t``, so ``u`` and ``-u`` share it; evaluations are cached per point (pattern steps revisit
    points, and steps clipped at the box edge repeat them); the screen above rejects most
    non-improving trial points with an eigenvalue solve; a successful move is repeated first
    with a doubled step.

    Returns
    -------
    RaySearchResult
    """
    a, b_w, c_z, d_zw, st = plant_blocks(sys)
    if not st.is_real:
        raise ValueError("real_ray_search needs a purely real structure")
    names = st.names
    scaled = list(names if scaled is None else scaled)
    for n in scaled:
        st.index(n)
    if not scaled:
        raise ValueError("at least one block must be scaled")
    fixed = [n for n in names if n not in scaled]
    nf, ns = len(fixed), len(scaled)
    gen = np.random.default_rng(rng)
    n_evals = 0
    best = [np.inf, None, None]  # alpha, x, crossing

    cache = {}

    def canonical(x):
        """``(theta, u)`` with ``u`` signed so its first non-negligible entry is positive: ``u`` and
        ``-u`` span the same ray, and one exact solve returns the crossings of both signs."""
        x = x.copy()
        if ns:
            nz = np.flatnonzero(np.abs(x[nf:]) > 1e-12)
            if nz.size and x[nf + nz[0]] < 0:
                x[nf:] = -x[nf:]
        return x

    def evaluate(x):
        nonlocal n_evals
        theta, u = x[:nf], x[nf:]
        un = np.max(np.abs(u)) if ns else 0.0
        if un < 1e-12:
            return np.inf, None
        try:
            a2, b2, c2, d2, st2 = close_blocks(a, b_w, c_z, d_zw, st, dict(zip(fixed, theta)))
        except ValueError:
            return 0.0, None
        ev = np.linalg.eigvals(a2)
        if np.any(ev.real >= 0):  # scale-free sign test (no absolute threshold)
            return 0.0, Crossing(0.0, float(np.abs(ev[np.argmax(ev.real)].imag)),
                                 complex(ev[np.argmax(ev.real)]), 0.0, "fixed_unstable")
        d0 = st2.delta(dict(zip(scaled, u / un)))
        n_evals += 1
        res = real_crossings(a2, b2, c2, d2, d0, method=method, check_crossing=False, verify=False)
        cr = res.first("both")  # t of either sign: the rays +u and -u in one solve
        if cr is None:
            return np.inf, None
        return abs(cr.t), cr

    def unstable_before(x, level):
        """Cheap screen: is the model unstable at ``+-level u`` (so the crossing is below it)?"""
        for sg in (1.0, -1.0):
            vals = dict(zip(fixed, x[:nf]))
            vals.update(zip(scaled, sg * level * x[nf:]))
            try:
                acl = closed_loop_a(a, b_w, c_z, d_zw, st.delta(vals))
            except ValueError:
                return True
            if np.max(np.linalg.eigvals(acl).real) >= 0:
                return True
        return False

    def consider(x, screen=None):
        """Crossing size at ``x`` (projected on the box, ``u`` normalised), cached. With
        ``screen``: skip the exact solve (return inf) when the model is stable at ``+-screen u``
        -- the crossing can then only lie below ``screen`` if the eigenvalue re-crosses, which a
        pattern-search step may miss (the result stays a verified upper bound)."""
        x = np.clip(np.asarray(x, float), -1, 1)
        if ns:
            un = np.max(np.abs(x[nf:]))
            if un > 0:
                x[nf:] /= un
        x = canonical(x)
        key = tuple(np.round(x, 12).tolist())
        if key in cache:
            return cache[key][0], x
        if screen is not None and np.isfinite(screen) and not unstable_before(x, screen):
            return np.inf, x
        val, cr = evaluate(x)
        cache[key] = (val, cr)
        if cr is not None and cr.t < 0:  # store the ray with the positive crossing
            x = x.copy()
            x[nf:] = -x[nf:]
        if val < best[0]:
            best[0], best[1], best[2] = val, x.copy(), cr
        return val, x

    pts = []
    fc = _corners(nf, max(1, int(np.sqrt(max_corners))) if nf and ns else max_corners, gen)
    uc = _corners(ns, max(1, max_corners // max(len(fc), 1)), gen)
    uc = uc[uc[:, 0] > 0] if ns else uc  # t of either sign is found, so +-u are the same ray
    for th in fc:
        for u in uc:
            pts.append(np.concatenate([th, u]))
    for _ in range(n_random):
        th = gen.uniform(-1, 1, nf)
        u = gen.uniform(-1, 1, ns)
        u[gen.integers(ns)] = gen.choice([-1.0, 1.0])
        pts.append(np.concatenate([th, u]))
    for sp in starts or []:
        unknown = sorted(set(sp) - set(names))
        if unknown:
            raise KeyError(f"unknown block name(s) {unknown} in starts; structure has {names}")
        pts.append(np.array([float(np.real(sp.get(n, 0.0))) for n in fixed + scaled]))
    vals = [consider(x) for x in pts]
    vals.sort(key=lambda p: p[0])
    done = []
    for v0, x0 in vals[: min(n_starts, len(vals))]:
        if not np.isfinite(v0) or v0 == 0.0:
            continue
        if any(np.max(np.abs(canonical(x0) - canonical(d))) < 1e-9 for d in done):
            continue
        done.append(x0)
        x, fx, h = x0.copy(), v0, 0.25
        last = None  # the successful move is tried first again, with a doubled step
        while h >= xtol and n_evals < max_evals:
            improved = False
            moves = [(i, sgn) for i in range(nf + ns) for sgn in (1.0, -1.0)]
            if last is not None:
                moves.remove(last)
                moves.insert(0, last)
            for i, sgn in moves:
                y = x.copy()
                y[i] = np.clip(y[i] + sgn * h, -1, 1)
                fy, y = consider(y, screen=fx * (1 - 1e-9) if screen else None)
                if fy < fx * (1 - 1e-12):
                    x, fx, improved = y, fy, True
                    last = (i, sgn)
                    break
            if improved:
                h = min(2 * h, 0.5) if last is not None and moves[0] == last else h
            else:
                last = None
                h /= 2
    alpha, x, cr = best
    if x is None:
        return RaySearchResult(np.inf, {}, np.nan, None, n_evals)
    values = dict(zip(fixed, x[:nf].tolist()))
    if alpha == 0.0:
        values.update({n: 0.0 for n in scaled})
    else:
        values.update(dict(zip(scaled, (alpha * x[nf:]).tolist())))
    return RaySearchResult(float(alpha), {n: values[n] for n in names},
                           float(cr.omega) if cr is not None else np.nan, cr, n_evals)
