"""Loop-solving primitives shared by the LFT algebra: input checking, the balanced solve of
``(I - M11 Delta) X = R`` and the ill-posedness test.

An LFT ``Fu(M, Delta)`` is well posed when ``I - M11 Delta`` is invertible (Zhou, Doyle & Glover,
*Robust and Optimal Control*, 1996, Sec. 10.2). The tests here judge singularity after a diagonal
balancing of the loop matrix (a similarity, so it changes neither singularity nor the solution),
which makes the verdict independent of the scaling of the loop channels.

Examples
--------
>>> import numpy as np
>>> from mulft.loop import solve_loop
>>> (x,) = solve_loop(np.array([[2.0]]), [np.array([[1.0]])], "loop")
>>> float(x[0, 0])
0.5
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

__all__ = ["IllPosedLFTError", "ILL_POSED_RCOND", "RANGE_TOL", "as_matrix", "solve_loop",
           "check_invertible"]

#: relative singular-value threshold below which ``I - M11 Delta`` counts as singular
ILL_POSED_RCOND = 1e-13
#: tolerance on normalised values (|delta| <= 1 + this) before a value counts as outside
RANGE_TOL = 1e-12


class IllPosedLFTError(ValueError):
    """``I - M11 Delta`` (or an interconnection loop ``I - F M22``) is singular."""


def as_matrix(x, what: str, shape: tuple[int, int] | None = None) -> np.ndarray:
    """A finite 2-D float/complex array; scalars become 1x1; empty input takes ``shape``.

    Parameters
    ----------
    x : array_like or None
        The data; None (or an empty array when ``shape`` is given) means zeros of ``shape``.
    what : str
        Name of the argument, used in error messages.
    shape : (int, int), optional
        Required shape.

    Returns
    -------
    ndarray
        A copy, at least float.

    Examples
    --------
    >>> as_matrix(2, "x").shape
    (1, 1)
    """
    if x is None:
        if shape is None:
            raise ValueError(f"{what} is required")
        return np.zeros(shape)
    a = np.asarray(x)
    if a.dtype == object or not (np.issubdtype(a.dtype, np.number) or a.dtype == bool):
        raise TypeError(f"{what} must be numeric, got dtype {a.dtype}")
    a = a.astype(np.result_type(a.dtype, float), copy=True)
    if a.size == 0 and shape is not None:
        return np.zeros(shape, dtype=a.dtype)
    if a.ndim == 0:
        a = a.reshape(1, 1)
    elif a.ndim != 2:
        raise ValueError(
            f"{what} must be a 2-D array (got shape {a.shape}); reshape 1-D data to (n, 1) or (1, n)"
        )
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{what} contains NaN or inf")
    if shape is not None and a.shape != tuple(shape):
        raise ValueError(f"{what} must have shape {tuple(shape)}, got {a.shape}")
    return a


def solve_loop(loop: np.ndarray, rhs: list, what: str) -> list:
    """``loop^-1 @ r`` for each ``r`` in ``rhs``, after a diagonal balancing of ``loop``.

    Parameters
    ----------
    loop : ndarray, shape (n, n)
        The loop matrix, e.g. ``I - M11 Delta``.
    rhs : list of ndarray
        Right-hand sides with ``n`` rows.
    what : str
        Description of the loop for the :class:`IllPosedLFTError` message.

    Returns
    -------
    list of ndarray
        The solutions, in the order of ``rhs``.

    Raises
    ------
    IllPosedLFTError
        When the balanced loop matrix is numerically singular.
    """
    if loop.size == 0:
        return [np.asarray(r) for r in rhs]
    _, (scale, _) = scipy.linalg.matrix_balance(loop, permute=False, separate=True)
    lb = loop / scale[:, None] * scale[None, :]
    check_invertible(lb, what)
    lu = scipy.linalg.lu_factor(lb, check_finite=False)
    return [scale[:, None] * scipy.linalg.lu_solve(lu, np.asarray(r) / scale[:, None],
                                                    check_finite=False) for r in rhs]


def check_invertible(a: np.ndarray, what: str) -> None:
    """Raise :class:`IllPosedLFTError` unless ``a`` is numerically invertible.

    Parameters
    ----------
    a : ndarray, shape (n, n)
        The matrix (empty passes).
    what : str
        Description for the error message.

    Raises
    ------
    IllPosedLFTError
        When the smallest singular value is below ``ILL_POSED_RCOND`` times ``max(sigma_max, 1)``
        (or any singular value is not finite).
    """
    if a.size == 0:
        return
    sv = np.linalg.svd(a, compute_uv=False)
    if not np.all(np.isfinite(sv)) or sv[-1] <= ILL_POSED_RCOND * max(sv[0], 1.0):
        rc = sv[-1] / sv[0] if sv[0] > 0 else 0.0
        raise IllPosedLFTError(f"{what} is singular (reciprocal condition {rc:.1e})")
