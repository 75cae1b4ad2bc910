"""Results of the prescaled mu problem mapped back to the caller's matrix, and warm-start checks.

:func:`mulft.mu` runs its bound stages on ``M_b = 2^e T_c M T_r^-1``
(:mod:`mulft.bounds.prescale`). :func:`rescaled` maps bounds, scalings, perturbation and warm state
back exactly (powers of two), re-verifies both certificates on the original ``M`` in float64
(:func:`mulft.bounds.certificates.verify_upper` / :func:`~mulft.bounds.certificates.verify_lower`)
and sets ``status = "not converged"`` when the gap target was not met and no other status applies.
:func:`check_warm` validates a ``warm_start`` before anything is computed.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping

import numpy as np

from mulft.blocks import BlockStructure
from mulft.bounds.certificates import verify_lower, verify_upper
from mulft.bounds.prescale import Prescaling

__all__ = ["check_warm", "warm_in", "rescaled", "WARM_KEYS"]

#: keys of ``MuResult.warm`` (all optional)
WARM_KEYS = ("D_r", "D_c", "G", "b", "w", "lmi_done")


def check_warm(warm, structure: BlockStructure):
    """Validate a ``warm_start`` (``MuResult.warm`` of an earlier call); return a clean copy.

    Parameters
    ----------
    warm : dict or None
        Keys among :data:`WARM_KEYS`, each None or a finite array: ``D_r`` ``nw x nw``, ``D_c``
        ``nz x nz`` (defaults to ``D_r`` for square structures), ``G`` ``nw x nz``, ``b`` and
        ``w`` of length ``nw`` (``w`` defaults to ``b``), with ``(nw, nz) = structure.shape``;
        ``lmi_done`` (bool): ``D_r, D_c, G`` are this matrix's own D-G LMI scalings.
    structure : BlockStructure
        The structure of the call.

    Returns
    -------
    dict or None
        None when nothing usable is given (``None``, ``{}``, all entries None).

    Raises
    ------
    TypeError
        ``warm`` is not a mapping.
    ValueError
        Unknown key, wrong shape or non-finite entries (the message names the key).

    Examples
    --------
    >>> from mulft.blocks import BlockStructure, ComplexScalar
    >>> s = BlockStructure([ComplexScalar("a"), ComplexScalar("b")])
    >>> check_warm({"D_r": [[1, 0], [0, 2]]}, s)["D_c"].shape
    (2, 2)
    """
    if warm is None:
        return None
    if not isinstance(warm, Mapping):
        raise TypeError(f"warm_start must be a dict (MuResult.warm of an earlier call) or None, "
                        f"got {type(warm).__name__}")
    unknown = sorted(str(k) for k in warm if k not in WARM_KEYS)
    if unknown:
        raise ValueError(f"warm_start has unknown key(s) {unknown}; allowed: {list(WARM_KEYS)}")
    nw, nz = structure.shape
    shapes = {"D_r": (nw, nw), "D_c": (nz, nz), "G": (nw, nz), "b": (nw,), "w": (nw,)}
    out = {}
    lmi_done = warm.get("lmi_done", False)
    if not isinstance(lmi_done, (bool, np.bool_)):
        raise ValueError(f"warm_start['lmi_done'] must be True or False, got {lmi_done!r}")
    for key, shape in shapes.items():
        v = warm.get(key)
        if v is None:
            out[key] = None
            continue
        try:
            a = np.asarray(v, dtype=complex)
        except (TypeError, ValueError):
            raise ValueError(f"warm_start[{key!r}] must be a numeric array of shape {shape}, "
                             f"got {type(v).__name__}") from None
        if a.shape != shape:
            raise ValueError(f"warm_start[{key!r}] must have shape {shape} for a structure with "
                             f"Delta {structure.shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"warm_start[{key!r}] contains NaN or inf")
        out[key] = a
    if out["D_r"] is not None and out["D_c"] is None:
        if nw != nz:
            raise ValueError("warm_start gives 'D_r' without 'D_c' for a non-square structure")
        out["D_c"] = out["D_r"]
    if out["D_r"] is None and out["D_c"] is not None:
        raise ValueError("warm_start gives 'D_c' without 'D_r'")
    if out["b"] is None and out["w"] is not None:
        raise ValueError("warm_start gives 'w' without 'b'")
    if out["b"] is not None and out["w"] is None:
        out["w"] = out["b"]
    if not any(v is not None for v in out.values()):
        return None
    out["lmi_done"] = bool(lmi_done) and out["D_r"] is not None
    return out


def warm_in(warm, pre: Prescaling):
    """A checked warm start for ``M`` as the warm start for the prescaled ``M_b``.

    Parameters
    ----------
    warm : dict or None
        Output of :func:`check_warm`.
    pre : Prescaling
        The prescaling of the call.
    """
    if not warm:
        return warm
    D_r, D_c, G = pre.scalings_in(warm["D_r"], warm["D_c"], warm["G"])
    b, w = pre.vectors_in(warm["b"], warm["w"])
    return {"D_r": D_r, "D_c": D_c, "G": G, "b": b, "w": w, "lmi_done": warm.get("lmi_done", False)}


def rescaled(res, pre: Prescaling, M, structure: BlockStructure):
    """``res`` (a :class:`mulft.MuResult` for ``pre.matrix(M)``) as the result for ``M``.

    Bounds, scalings ``D_r, D_c, G``, ``delta``, the stage history and the warm state are mapped
    back exactly; ``verified_upper`` / ``verified_lower`` are the independent re-checks on ``M``.

    Parameters
    ----------
    res : MuResult
        The result for the prescaled matrix.
    pre : Prescaling
        The prescaling used.
    M : ndarray
        The caller's (validated) matrix.
    structure : BlockStructure
        The block structure.
    """
    t0 = time.perf_counter()
    up, lo = pre.bound_back(res.upper), pre.bound_back(res.lower)
    D_r, D_c, G = pre.scalings_back(res.D, res.D_c, res.G)
    delta = pre.delta_back(res.delta)
    info = dict(res.info)
    if delta is not None and not np.all(np.isfinite(delta)):  # 1/lower beyond float64: no certificate
        delta, lo, info["lower_unrepresentable"] = None, 0.0, True
    if D_r is not None:
        v_up = verify_upper(M, structure, (D_r, D_c), G, up)
    else:  # closed forms without finite scalings (one repeated real / complex scalar)
        v_up = res.method.startswith("exact")
    v_lo = verify_lower(M, structure, delta) if delta is not None else False
    warm = dict(res.warm)
    if warm:
        warm["D_r"], warm["D_c"], warm["G"] = pre.scalings_back(warm.get("D_r"), warm.get("D_c"),
                                                                warm.get("G"))
        warm["b"], warm["w"] = pre.vectors_back(warm.get("b"), warm.get("w"))
    converged = bool(res.converged and (lo > 0 or res.upper == 0))
    status = res.status
    if not converged and status == "ok":
        status = "not converged"
    timings = dict(res.timings)
    timings["verify"] = time.perf_counter() - t0
    timings["total"] = timings.get("total", 0.0) + timings["verify"]
    info["prescale_log2"] = int(pre.e)
    info["balanced"] = bool(pre.balanced)
    return dataclasses.replace(
        res, upper=up, lower=lo, D=D_r, D_c=D_c, G=G, delta=delta,
        gap=(up / lo - 1 if lo > 0 else np.inf), verified_upper=bool(v_up), verified_lower=bool(v_lo),
        converged=converged, status=status, warm=warm, timings=timings,
        stages=[(s, pre.bound_back(v)) for s, v in res.stages], info=info,
    )
