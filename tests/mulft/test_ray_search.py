"""Free-frequency ray search (mulft.real.ray_search) against closed-loop eigenvalue scans."""

import numpy as np
import pytest

from mulft.blocks import BlockStructure, RealScalar
from mulft.plant import closed_loop_a
from mulft.real.ray_search import real_ray_search


def _plant(seed, nx=8, reps=(2, 1, 1)):
    rng = np.random.default_rng(seed)
    st = BlockStructure([RealScalar(f"p{i}", r) for i, r in enumerate(reps)])
    nw = sum(reps)
    a = rng.standard_normal((nx, nx))
    a -= (np.max(np.linalg.eigvals(a).real) + 0.5) * np.eye(nx)
    b, c = rng.standard_normal((nx, nw)), rng.standard_normal((nw, nx))
    return a, b, c, 0.1 * rng.standard_normal((nw, nw)), st


def _abscissa(pl, vals):
    return np.max(np.linalg.eigvals(closed_loop_a(*pl[:4], pl[4].delta(vals))).real)


def _brute_force(pl, n=5):
    """Smallest max-norm destabilising size over a grid of rays on the cube surface (bisection on
    closed-loop eigenvalues; an upper bound on the margin, independent of the crossing code)."""
    names = pl[4].names
    g = np.linspace(-1, 1, n)
    best = np.inf
    for face in range(len(names)):
        for rest in np.array(np.meshgrid(*[g] * (len(names) - 1))).reshape(len(names) - 1, -1).T:
            u = np.insert(rest, face, 1.0)
            for sg in (1.0, -1.0):
                def unstable(t, u=u, sg=sg):
                    try:
                        return _abscissa(pl, dict(zip(names, sg * t * u))) >= 0
                    except ValueError:
                        return True
                hi = min(best, 4.0)
                if not unstable(hi):
                    continue
                lo = 0.0
                for _ in range(40):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
                best = min(best, hi)
    return best


@pytest.mark.parametrize("seed", [0, 2])
def test_three_blocks_verified_and_no_worse_than_a_ray_grid(seed):
    pl = _plant(seed)
    r = real_ray_search(pl)
    assert np.isfinite(r.alpha)
    # verified: the returned point has a pole on the imaginary axis
    assert abs(_abscissa(pl, r.values)) < 1e-8
    assert max(abs(v) for v in r.values.values()) == pytest.approx(r.alpha)
    assert r.alpha <= _brute_force(pl) * (1 + 1e-6)
    # cost: one solve serves both signs of a ray, cached points, eigenvalue screen (was 465-487
    # exact solves on these plants before those changes)
    assert r.n_evals <= 80


def test_screen_off_same_answer_on_c3():
    a, c = np.array([[0.0, 1.0], [-1.0, -1.0]]), np.array([[1.0, 1.0], [0.0, 1.0]])
    st = BlockStructure([RealScalar("d1"), RealScalar("d2")])
    pl = (a - c, np.eye(2), -c, np.zeros((2, 2)), st)
    for screen in (True, False):
        r = real_ray_search(pl, screen=screen)
        assert abs(r.alpha - np.sqrt(2)) < 1e-9
