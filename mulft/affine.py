"""Uncertain state space from a model that is affine in its parameters (minimal repetitions).

Given a function returning ``S(p) = [[A, B], [C, D]]`` that is affine in each real parameter, the
model is ``S(p) = S(c) + sum_i (p_i - c_i) dS_i`` (``c`` the centre of the box). Each ``dS_i`` is
factored by an SVD, ``dS_i = U_i W_i`` with the numerical rank ``r_i``, so parameter ``i`` enters
Delta as a real scalar repeated ``r_i`` times: the smallest LFT of an affine model. Affinity is
checked at a random point of the box (the relative residual is stored, and a model that is not
affine within ``atol`` is refused).

Examples
--------
>>> import numpy as np
>>> from mulft import Parameter
>>> k = Parameter("k", 4.0, 3.0, 5.0)
>>> def S(v):
...     return np.array([[0.0, 1.0, 0.0], [-v["k"], -0.2, 1.0], [1.0, 0.0, 0.0]])
>>> sys = affine_state_space(S, [k], n_states=2)
>>> sys.structure
BlockStructure([RealScalar('k', 1)])
>>> np.allclose(sys.lft.evaluate({"k": 1.0}), S({"k": 5.0}))
True
"""

from __future__ import annotations

import numpy as np

from mulft.lft import LFT
from mulft.statespace import UncertainStateSpace

__all__ = ["affine_state_space"]


def affine_state_space(matrices_at, parameters, *, n_states: int, rtol: float = 1e-10,
                       atol: float = 1e-7, rng=0) -> UncertainStateSpace:
    """:class:`UncertainStateSpace` of a model affine in its parameters.

    Parameters
    ----------
    matrices_at : callable
        ``matrices_at({name: physical value}) -> (nx+ny, nx+nu) array`` ``[[A, B], [C, D]]``.
    parameters : sequence of Parameter
        The uncertain parameters (ranges in physical units).
    n_states : int
        ``nx``.
    rtol : float
        Singular values below ``rtol * s_max`` of ``dS_i`` are dropped (the rank).
    atol : float
        Largest relative affinity residual accepted at a random point of the box.
    rng : int or Generator

    Returns
    -------
    UncertainStateSpace
        With ``lft.parameters`` the given parameters; ``meta`` of the residual is on the object as
        ``affine_residual``.

    Raises
    ------
    ValueError
        The model is not affine within ``atol``, or matrices of inconsistent shape.
    """
    pars = list(parameters)
    centre = {p.name: p.center for p in pars}
    S0 = np.asarray(matrices_at(centre), float)
    blocks, parts = [], []
    dS = []
    for p in pars:
        hi = dict(centre)
        hi[p.name] = p.center + p.radius
        d = (np.asarray(matrices_at(hi), float) - S0) / 1.0  # per unit normalised delta
        if d.shape != S0.shape:
            raise ValueError(f"matrices_at returned shape {d.shape} at {p.name}'s bound, "
                             f"{S0.shape} at the centre")
        dS.append(d)
    rng = np.random.default_rng(rng)
    x = rng.uniform(-1, 1, len(pars))
    trial = {p.name: p.center + p.radius * xi for p, xi in zip(pars, x)}
    pred = S0 + sum(xi * d for xi, d in zip(x, dS))
    res = float(np.abs(np.asarray(matrices_at(trial), float) - pred).max() /
                max(np.abs(S0).max(), 1e-300))
    if res > atol:
        raise ValueError(f"the model is not affine in {[p.name for p in pars]} "
                         f"(relative residual {res:.3g} > {atol:g})")
    from mulft.blocks import BlockStructure, RealScalar

    us, ws = [], []
    for p, d in zip(pars, dS):
        u, s, vt = np.linalg.svd(d)
        r = int(np.sum(s > rtol * max(s[0], 1e-300))) if s.size else 0
        r = max(r, 1)
        us.append(u[:, :r] * s[:r])
        ws.append(vt[:r])
        blocks.append(RealScalar(p.name, r))
    U, W = np.hstack(us), np.vstack(ws)
    st = BlockStructure(blocks)
    nz = W.shape[0]
    lft = LFT(np.zeros((nz, nz)), W, U, S0, st, {p.name: p for p in pars})
    sys = UncertainStateSpace(lft, n_states)
    sys.affine_residual = res
    return sys
