"""Re-normalising real blocks on a sub-interval: the plant of a skewed or branch-and-bound step.

A real block ``delta`` in ``[lo, hi]`` is written ``delta = c + r delta'`` with ``delta'`` in
``[-1, 1]``; closing the centre ``c`` into the plant and scaling by ``r`` gives the plant of the
sub-interval (an affine change of the Delta coordinates, Zhou, Doyle & Glover (1996), Sec. 10.2).
"""

from __future__ import annotations

import numpy as np

__all__ = ["skewed_interval", "recenter_plant"]


def skewed_interval(s, mode="symmetric", anchor=0.0, direction=1):
    """Normalised interval ``(lo, hi)`` of the scaled blocks for size ``s``.

    Parameters
    ----------
    s : float
        The size.
    mode : {'symmetric', 'one-sided'}
        ``[-s, s]`` or one-sided from ``anchor``.
    anchor : float
        Start of a one-sided interval.
    direction : {1, -1}
        Side of a one-sided interval.
    """
    if mode == "symmetric":
        return -s, s
    if direction > 0:
        return anchor, anchor + s
    return anchor - s, anchor


def _center_radius(st, scaled, lo, hi):
    nw, nz = st.shape
    c = np.zeros(nw)
    r = np.ones(nw)
    for n in scaled:
        sl = st.row_slice(st.index(n))
        c[sl] = 0.5 * (lo + hi)
        r[sl] = 0.5 * (hi - lo)
    return c, r


def recenter_plant(a, b_w, c_z, d_zw, st, scaled, lo, hi):
    """Plant with the scaled blocks re-normalised on ``[lo, hi]`` (``delta = c + r delta'``).

    ``E = (I - Dzw C)^-1``; ``A' = A + Bw C E Cz``, ``Bw' = Bw (I + C E Dzw) R``, ``Cz' = E Cz``,
    ``Dzw' = E Dzw R`` with ``C = diag(c)``, ``R = diag(r)`` on the scaled rows. Only real scalar
    blocks can be scaled. Raises ValueError when the loop is ill-posed at the centre.

    Parameters
    ----------
    a, b_w, c_z, d_zw : ndarray
        Plant blocks.
    st : BlockStructure
        The block structure.
    scaled : list of str
        Blocks to re-normalise.
    lo, hi : float
        The normalised sub-interval.
    """
    c, r = _center_radius(st, scaled, lo, hi)
    nz = c_z.shape[0]
    cm = np.diag(c)
    lhs = np.eye(nz) - d_zw @ cm
    if np.linalg.cond(lhs) > 1e12:
        raise ValueError("ill-posed loop at the centre of the interval")
    e = np.linalg.inv(lhs)
    a2 = a + b_w @ cm @ e @ c_z
    b2 = (b_w @ (np.eye(b_w.shape[1]) + cm @ e @ d_zw)) * r[None, :]
    c2 = e @ c_z
    d2 = (e @ d_zw) * r[None, :]
    return a2, b2, c2, d2


