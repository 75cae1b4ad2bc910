"""Random-plant campaign: a certified margin is never above the first instability of the direct model.

Plants (see ``plants.py``): 2-11 states (plant + random controller in the loop), eigenvalues
spread over 1e-3 .. 1e4 rad/s, a random diagonal similarity up to 1e12, one repeated real
parameter (rank 1-2, sometimes with a feed-through). For several real parameters the robust
margin is checked along random rays and at the box corners. The reference is a dense scan of
plain eigenvalues of the directly closed loop, independent of the crossing code.
"""

import numpy as np
import pytest

from mulft.blocks import BlockStructure, RealScalar
from mulft.real.crossing import real_crossings
from mulft.stability import robust_stability

from plants import closed, first_instability, random_loop, random_modal  # noqa: I001


def _campaign(seed, n_cases, n_scan):
    rng = np.random.default_rng(seed)
    out = {"cases": 0, "certified": 0, "not_certified": [], "false": []}
    for i in range(n_cases):
        a, b, c, d = random_loop(rng)
        res = real_crossings(a, b, c, d)
        lower = min(res.certified_positive, res.certified_negative)
        t_max = min(max(res.margin * 1.05, 1e-6), 1e4) if np.isfinite(res.margin) else 1e4
        first = first_instability(a, b, c, d, t_max, n=n_scan)
        out["cases"] += 1
        if res.certified:
            out["certified"] += 1
        else:
            out["not_certified"].append((seed, i, lower, res.margin, res.notes[:1]))
        # a proven lower bound is never above the first instability; a reported crossing is
        # never above it either (a missed crossing would show up here)
        if lower > first * (1 + 1e-6) or res.margin > first * (1 + 1e-6):
            out["false"].append((seed, i, lower, res.margin, first))
    return out


def test_campaign_single_parameter_default():
    out = _campaign(seed=11, n_cases=60, n_scan=80)
    assert out["false"] == []
    assert out["certified"] >= 0.9 * out["cases"], out["not_certified"]


@pytest.mark.slow
def test_campaign_single_parameter_slow():
    totals = {"cases": 0, "certified": 0, "not_certified": [], "false": []}
    for seed in range(20):
        out = _campaign(seed=1000 + seed, n_cases=100, n_scan=300)
        for k in totals:
            totals[k] += out[k]
    print(f"\ncampaign: {totals['cases']} cases, {totals['certified']} certified, "
          f"{len(totals['not_certified'])} not certified: {totals['not_certified']}")
    assert totals["false"] == []


def _random_multi(rng, n_par):
    """Plant with ``n_par`` real scalar parameters entering rank-one channels."""
    n = int(rng.integers(2, 7))
    a = random_modal(rng, n)
    s = 10 ** rng.uniform(0, 12, n)
    sc = np.linalg.norm(a, 2)
    b = rng.standard_normal((n, n_par)) * np.sqrt(sc)
    c = rng.standard_normal((n_par, n)) * np.sqrt(sc) * 0.3
    a = a * s[None, :] / s[:, None]
    return a, b / s[:, None], c * s[None, :], np.zeros((n_par, n_par))


def _first_unstable_on_rays(a, b, c, d, rng, t_max, n_rays=12, n=150):
    k = d.shape[0]
    dirs = [rng.uniform(-1, 1, k) for _ in range(n_rays)]
    dirs += [np.array(v) for v in np.array(np.meshgrid(*[[-1, 1]] * k)).reshape(k, -1).T]
    best = np.inf
    for u in dirs:
        u = u / np.abs(u).max()
        for t in np.linspace(0, t_max, n)[1:]:
            if t >= best:
                break
            ev = np.linalg.eigvals(closed(a, b @ np.diag(u), c, d, t))
            if np.any(ev.real > 1e-10 * np.abs(ev).max()):
                best = t
                break
    return best


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12))
def test_campaign_several_parameters_slow(seed):
    rng = np.random.default_rng(100 + seed)
    n_par = 2 + seed % 3
    a, b, c, d = _random_multi(rng, n_par)
    st = BlockStructure([RealScalar(f"p{i}") for i in range(n_par)])
    sm = robust_stability((a, b, c, d, st), tol=2e-3)
    assert sm.lower <= sm.upper
    t_max = min(sm.upper * 1.05, 50.0) if np.isfinite(sm.upper) else 50.0
    first = _first_unstable_on_rays(a, b, c, d, rng, t_max)
    assert sm.lower <= first * (1 + 1e-6)
