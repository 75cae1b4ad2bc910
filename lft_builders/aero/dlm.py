"""Doublet-lattice (DLM) generalised aerodynamic forces through DLR's ``panelaero``.

``panelaero`` (the ``mulft[dlm]`` extra, BSD-3) supplies the aerodynamic influence matrices; this
module supplies the rest: a flat panel grid for a :class:`~lft_builders.structure.WingPlanform`
and the beam mode shapes on it (:mod:`lft_builders.aero.dlm_grid`), the normalwash at the control
points, the half-span symmetry, and the integration of the pressures to generalised forces.

Conventions
-----------
Axes (the WingPlanform contract): x positive aft, y spanwise from the root (y = 0) to the tip, z up.
A mode's displacement field is ``z(x, y) = plunge(y) - (x - x_ea(y)) * twist(y)`` (plunge up,
twist nose up), so ``dz/dx = -twist``.

Reduced frequency. Our tables use ``k = omega * b_ref / V`` (NASTRAN's
``k = omega * REFC / (2 V)`` with ``b_ref = REFC / 2``). panelaero's ``k`` is ``omega / U``, a
*dimensional* wavenumber in 1/m (its lengths are the grid's, metres here). The mapping is

    k_panelaero = k / b_ref_m.

Normalwash and pressure. panelaero's ``Delta_cp = Q_jj w_j`` takes ``w_j`` as the flow incidence
(angle of attack) at the 3/4-chord control point j and gives the pressure jump along the panel
normal (+z, i.e. positive ``Delta_cp`` is lift up). For a surface moving as ``z(x, y) e^{i omega t}``
the incidence is

    w_j = -(dz/dx + i * (k / b_ref) * z)     (at the control point),

so a nose-up twist gives ``w = +twist`` (lift up) and an upward plunge velocity gives a downward
lift. The brief/literature form ``w_j = dz/dx + i k z`` is the same with the opposite sign of w
(or of z); the sign used here is the one checked against Theodorsen's closed form in the tests.

Generalised forces. The panel load ``q * A_l * Delta_cp_l`` acts at the 1/4-chord load point
``l``; the generalised force on mode i is ``sum_l z_i(x_l, y_l) * q * A_l * Delta_cp_l``, so

    Q_ij = sum_l z_i(l) A_l Delta_cp_l(mode j)        [force / q per unit modal coordinate],

and the generalised aerodynamic force is ``q * Q(ik) * eta`` as on every :class:`GAFTable`.

Symmetry. panelaero's DLM has no symmetry option, so the half wing is mirrored to y < 0 and the
mode shapes extended symmetrically (``z(x, -y) = z(x, y)``) or antisymmetrically
(``z(x, -y) = -z(x, y)``); the generalised forces are integrated over the real (y >= 0) half only,
i.e. they belong to the half-wing structural model. A cantilever wing mounted on a wind-tunnel wall
(or the Goland wing "on a wall") is the **symmetric** case: the wall is a reflection plane, the
image wing moves symmetrically. ``symmetry="antisymmetric"`` is the anti-symmetric half of a
free-flying aircraft; ``"none"`` is an isolated wing with a free root edge. With an image only the
real half is solved: ``(A_RR +- A_RI) Delta_cp_R = -w_R`` (real-on-real and image-on-real blocks of
panelaero's ``A_jj``, planar grids), half the kernel work of the full mirrored grid; the tests
check it against the full mirrored solve and against a full-span wing.

panelaero calls ``np.seterr(all='ignore')`` when imported; this module restores the caller's numpy
error state after the lazy import and silences panelaero's intentional divisions by zero only
inside its own calls.

Examples
--------
>>> from types import SimpleNamespace
>>> from lft_builders.aero.dlm_grid import wing_aerogrid
>>> pf = SimpleNamespace(semi_span_m=3.0, chord=lambda y: 1.0 + 0 * y, x_le=lambda y: 0 * y)
>>> g = wing_aerogrid(pf, 2, 3, mirror=True)
>>> g["n"], g["n_half"]
(12, 6)
"""

from __future__ import annotations

import time

import numpy as np

from lft_builders.aero.dlm_grid import SYMMETRIES, beam_mode_fields, check_mode_shapes, wing_aerogrid
from lft_builders.aero.table import GAFTable

__all__ = [
    "dlm_pressures",
    "dlm_generalised_forces",
    "dlm_gaf_table",
    "dlm_unavailable",
    "AeroFallbackWarning",
]


class AeroFallbackWarning(UserWarning):
    """Another aerodynamic method than the one asked for is used (e.g. strip theory for
    ``aero = "auto"`` when the doublet lattice cannot run); the results differ."""


def _import_panelaero():
    """Import panelaero's VLM and DLM lazily, without keeping its global ``np.seterr`` change.

    Not installed: an ImportError saying how to install it; installed but broken (a missing
    dependency, an incompatible numpy, ...): an ImportError carrying the real error.
    """
    old = np.geterr()
    try:
        from panelaero import DLM, VLM
    except ModuleNotFoundError as exc:
        if exc.name == "panelaero":
            raise ImportError(
                "the doublet-lattice GAF source needs the optional package 'panelaero' "
                "(install it with: pip install 'mulft[dlm]')"
            ) from exc
        raise ImportError(f"panelaero is installed but does not import: {type(exc).__name__}: {exc}") from exc
    except Exception as exc:  # ImportError of a broken install, or any error raised at its import
        raise ImportError(f"panelaero is installed but does not import: {type(exc).__name__}: {exc}") from exc
    finally:
        np.seterr(**old)  # panelaero.DLM calls np.seterr(all='ignore') at import
    return VLM, DLM


def dlm_unavailable() -> str | None:
    """Why the doublet lattice cannot run here, or None when it can (panelaero imports).

    Returns
    -------
    str or None
        None, or the reason: panelaero not installed (with the install command) or the real error
        of a broken install.

    Examples
    --------
    >>> dlm_unavailable() is None or "panelaero" in dlm_unavailable()
    True
    """
    try:
        _import_panelaero()
    except ImportError as exc:
        return str(exc)
    return None


# --------------------------------------------------------------------------------------- solving
def _check_k_mach(k, mach):
    k = np.atleast_1d(np.asarray(k, dtype=float)).ravel()
    if k.size == 0 or not np.all(np.isfinite(k)):
        raise ValueError("reduced frequencies k must be a non-empty list of finite numbers")
    if np.any(k < 0):
        raise ValueError(f"reduced frequencies k must be >= 0, got min {k.min()}")
    mach = np.atleast_1d(np.asarray(mach, dtype=float)).ravel()
    if mach.size == 0 or not np.all(np.isfinite(mach)):
        raise ValueError("Mach numbers must be a non-empty list of finite numbers")
    if np.any(mach < 0) or np.any(mach >= 1):
        raise ValueError(f"the doublet-lattice method is subsonic: need 0 <= Mach < 1, got {mach.tolist()}")
    return k, mach


def _check_grid(aerogrid):
    keys = ("n", "l", "A", "N", "offset_l", "offset_j", "offset_P1", "offset_P3")
    if not isinstance(aerogrid, dict) or any(key not in aerogrid for key in keys):
        raise KeyError(f"aerogrid must be a dict with keys {keys} (see wing_aerogrid)")
    return int(aerogrid["n"])


_GEO_KEYS = ("l", "A", "N", "offset_l", "offset_j", "offset_P1", "offset_P3")


def _sub_grid(geo: dict, receiving, sending) -> dict:
    """Square grid whose control points are ``receiving`` panels' and whose vortices/doublets are the
    ``sending`` panels' (same count). panelaero's kernels read the receiving point from 'offset_j'
    (and the receiving normal from 'N'), everything else from the sending panel; valid for planar
    grids (all normals +z, no relative dihedral), which is what :func:`wing_aerogrid` builds."""
    sub = {key: geo[key][sending].copy() for key in _GEO_KEYS}
    sub["offset_j"] = geo["offset_j"][receiving].copy()
    sub["N"] = geo["N"][receiving].copy()
    sub["n"] = int(np.size(sending))
    return sub


def _ajj(VLM, DLM, grid: dict, mach: float, kd: float | None, method: str):
    """Steady VLM part (kd None) or oscillatory DLM increment of A_jj for one square grid."""
    if kd is None:
        # VLM.calc_Ajj scales x by 1/beta in place: give it copies
        return VLM.calc_Ajj({**grid, **{key: grid[key].copy() for key in
                                        ("offset_j", "offset_P1", "offset_P3")}}, mach)[0]
    return DLM.calc_Ajj(grid, mach, kd, method=method)


def dlm_pressures(aerogrid: dict, z_j, dzdx_j, k, mach, *, b_ref_m: float, method: str = "parabolic",
                  image: str | None = None):
    """Pressure jumps ``Delta_cp`` on the panels for given displacements and slopes at the control points.

    Parameters
    ----------
    aerogrid : dict
        panelaero grid (e.g. :func:`wing_aerogrid`), n panels.
    z_j, dzdx_j : (n, n_cols) arrays
        Displacement [m] and chordwise slope [rad] at the 3/4-chord control points, one column per
        motion (mode). The normalwash is ``w_j = -(dzdx_j + i (k / b_ref_m) z_j)``.
        With ``image`` given: (n_half, n_cols), on the real (y >= 0) half only.
    k : float or (n_k,) array
        Reduced frequencies ``omega b_ref / V`` (>= 0).
    mach : float or (n_mach,) array
        Mach numbers, 0 <= Mach < 1.
    b_ref_m : float
        Reference length of ``k`` [m]; panelaero is called with ``k / b_ref_m`` (= omega / V, 1/m).
    method : {"parabolic", "quartic"}
        panelaero's spanwise kernel approximation.
    image : {None, "symmetric", "antisymmetric"}
        For a mirrored planar grid from ``wing_aerogrid(..., mirror=True)``: solve only for the real
        half, the image half moving symmetrically (``Delta_cp`` equal) or antisymmetrically
        (opposite). Uses ``(A_RR +- A_RI) Delta_cp_R = -w_R`` with the real-real and image-on-real
        blocks, about half the kernel work and an eighth of the solve of the full mirrored grid.

    Returns
    -------
    (n_mach, n_k, n, n_cols) complex array
        ``Delta_cp`` (positive along the panel normal, +z), per unit motion amplitude
        ((n_mach, n_k, n_half, n_cols) with ``image``).

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> pf = SimpleNamespace(semi_span_m=4.0, chord=lambda y: 1.0 + 0 * y, x_le=lambda y: 0 * y)
    >>> g = wing_aerogrid(pf, 2, 8, mirror=True)
    >>> alpha = np.ones(g["n_half"])                  # unit incidence: dz/dx = -1
    >>> cp = dlm_pressures(g, 0 * alpha, -alpha, 0.0, 0.0, b_ref_m=0.5, image="symmetric")
    >>> cl_alpha = (cp[0, 0, :, 0] * g["A"][: g["n_half"]]).sum() / 4.0
    >>> round(float(cl_alpha.real), 2)                # AR 8 rectangular wing, per rad
    4.72
    """
    VLM, DLM = _import_panelaero()
    k, mach = _check_k_mach(k, mach)
    n = _check_grid(aerogrid)
    b = float(b_ref_m)
    if not np.isfinite(b) or b <= 0:
        raise ValueError(f"b_ref_m must be a positive length in metres, got {b_ref_m!r}")
    if method not in ("parabolic", "quartic"):
        raise ValueError(f"method must be 'parabolic' or 'quartic', got {method!r}")
    if image not in (None, "symmetric", "antisymmetric"):
        raise ValueError(f"image must be None, 'symmetric' or 'antisymmetric', got {image!r}")
    geo = {key: np.array(aerogrid[key], dtype=float) for key in _GEO_KEYS}
    geo["n"] = n
    if np.any(geo["N"][:, 2] < 0):
        raise ValueError("aerogrid has flipped panels (normal z < 0): define panels left to right")
    if image is not None:
        nh = int(aerogrid.get("n_half", -1))
        if not aerogrid.get("mirror", False) or 2 * nh != n:
            raise ValueError("image= needs a mirrored grid from wing_aerogrid(..., mirror=True)")
        if np.any(np.abs(geo["N"][:, :2]) > 1e-12):
            raise ValueError("image= is implemented for planar grids only (all normals +z)")
        real, img = np.arange(nh), np.arange(nh, n)
        grids = (_sub_grid(geo, real, real), _sub_grid(geo, real, img))
        sign = 1.0 if image == "symmetric" else -1.0
        n_out = nh
    else:
        grids, n_out = (geo,), n
    z_j = np.asarray(z_j, dtype=float)
    dzdx_j = np.asarray(dzdx_j, dtype=float)
    if z_j.ndim == 1:
        z_j, dzdx_j = z_j[:, None], dzdx_j[:, None]
    if z_j.shape != dzdx_j.shape or z_j.shape[0] != n_out:
        raise ValueError(f"z_j {z_j.shape} and dzdx_j {dzdx_j.shape} must both be ({n_out}, n_cols)")
    out = np.empty((mach.size, k.size, n_out, z_j.shape[1]), dtype=complex)
    with np.errstate(all="ignore"):  # panelaero's kernels divide by zero on purpose
        for im, ma in enumerate(mach):
            A_vlm = [_ajj(VLM, DLM, gr, float(ma), None, method) for gr in grids]
            for ik, kk in enumerate(k):
                kd = kk / b
                A = [a if kd == 0.0 else a + _ajj(VLM, DLM, gr, float(ma), kd, method)
                     for a, gr in zip(A_vlm, grids)]
                A = A[0] if image is None else A[0] + sign * A[1]
                w = -(dzdx_j + 1j * kd * z_j)
                out[im, ik] = -np.linalg.solve(A, w)  # Delta_cp = Q_jj w, Q_jj = -A_jj^-1
    if not np.all(np.isfinite(out)):
        raise ValueError("panelaero returned non-finite pressures (degenerate grid?)")
    return out


def dlm_generalised_forces(aerogrid: dict, z_l, dcp, *, panels=None):
    """Integrate pressures to generalised forces ``Q_ij = sum_l z_i(l) A_l Delta_cp_l(j)``.

    Parameters
    ----------
    aerogrid : dict
        The panel grid (for the areas ``'A'``).
    z_l : (n_modes, n_p) array
        Mode displacements at the 1/4-chord load points [m] of the integrated panels.
    dcp : (..., n_p, n_cols) array
        Pressure jumps from :func:`dlm_pressures` on the same panels.
    panels : bool mask or index array, optional
        Which grid panels the ``n_p`` rows are (default all; :func:`dlm_gaf_table` integrates the
        real y >= 0 half, ``~aerogrid["is_image"]``).

    Returns
    -------
    (..., n_modes, n_cols) complex array
    """
    A = np.asarray(aerogrid["A"], dtype=float)
    if panels is not None:
        A = A[panels]
    z_l = np.atleast_2d(np.asarray(z_l, dtype=float))
    dcp = np.asarray(dcp)
    if z_l.shape[1] != A.size or dcp.shape[-2] != A.size:
        raise ValueError(
            f"z_l {z_l.shape} and dcp {dcp.shape} must both have {A.size} panels (the selected ones)"
        )
    return np.einsum("il,...lj->...ij", z_l * A, dcp)


def _default_b_ref(planform) -> float:
    s = float(planform.semi_span_m)
    yy = np.linspace(0.0, s, 201)
    c = np.asarray(planform.chord(yy), dtype=float) * np.ones_like(yy)
    return float(0.5 * np.trapezoid(c, yy) / s)  # half the mean geometric chord


def dlm_gaf_table(
    modal_model,
    k,
    mach,
    *,
    n_chord: int = 6,
    n_span: int = 16,
    b_ref_m: float | None = None,
    symmetry: str = "symmetric",
    spacing="cosine",
    planform=None,
    method: str = "parabolic",
) -> GAFTable:
    """Doublet-lattice GAF table of a beam wing's modes (panelaero).

    Parameters
    ----------
    modal_model : ModalModel
        Beam-wing modal model whose ``mode_shapes`` hold 'y_m', 'plunge_m', 'twist_rad', 'x_ea_m'
        and (unless ``planform`` is given) 'planform'.
    k : float or (n_k,) array
        Reduced frequencies ``omega b_ref / V``, strictly increasing, >= 0 (include 0 for an RFA).
    mach : float or (n_mach,) array
        Mach numbers, strictly increasing, 0 <= Mach < 1 (Prandtl-Glauert-type subsonic kernel).
    n_chord, n_span : int
        Panels along the chord and along the semi-span. Cost grows as (panels)^2 per (Mach, k),
        and doubles twice when the grid is mirrored.
    b_ref_m : float, optional
        Reference semi-chord of ``k`` [m]; default half the mean geometric chord (for a
        rectangular wing the semi-chord). Use the same value as the table you compare with.
    symmetry : {"symmetric", "antisymmetric", "none"}
        Image of the half wing in the root plane (see the module notes). A cantilever wing on a
        wall or wind-tunnel floor is ``"symmetric"``.
    spacing : {"cosine", "uniform"} or array
        Spanwise strip distribution (see :func:`wing_aerogrid`).
    planform : WingPlanform, optional
        Overrides ``mode_shapes['planform']``.
    method : {"parabolic", "quartic"}
        panelaero's DLM kernel integration.

    Returns
    -------
    GAFTable
        ``Q`` of shape (n_mach, n_k, n_modes, n_modes) for the half-wing structural model;
        ``source="panelaero DLM"``; ``meta`` holds the grid sizes, symmetry and timings.

    Raises
    ------
    ValueError, KeyError, TypeError
        Panel counts < 1, negative or unsorted k, Mach outside [0, 1), missing mode shapes or
        planform, mode shapes that do not cover the span.
    ImportError
        panelaero missing (install ``mulft[dlm]``).

    Examples
    --------
    >>> import numpy as np
    >>> from types import SimpleNamespace
    >>> from lft_builders.modal import ModalModel
    >>> pf = SimpleNamespace(semi_span_m=4.0, chord=lambda y: 1.0 + 0 * y, x_le=lambda y: 0 * y)
    >>> ys = np.linspace(0, 4, 5)
    >>> shapes = {"y_m": ys, "plunge_m": np.zeros((1, 5)), "twist_rad": np.ones((1, 5)),
    ...           "x_ea_m": np.zeros(5), "planform": pf}
    >>> mm = ModalModel(np.eye(1), np.eye(1), mode_shapes=shapes)
    >>> t = dlm_gaf_table(mm, [0.0], 0.0, n_chord=2, n_span=6)
    >>> round(float(t.Q[0, 0, 0, 0].real), 2)  # pitch about the leading edge: nose-down moment
    -4.67
    """
    shapes = getattr(modal_model, "mode_shapes", None)
    if symmetry not in SYMMETRIES:
        raise ValueError(f"symmetry must be one of {SYMMETRIES}, got {symmetry!r}")
    k, mach = _check_k_mach(k, mach)
    for name, v in (("k", k), ("mach", mach)):
        if v.size > 1 and np.any(np.diff(v) <= 0):
            raise ValueError(f"{name} must be strictly increasing, got {v.tolist()}")
    check_mode_shapes(shapes if isinstance(shapes, dict) else {})
    if planform is None:
        if "planform" not in shapes:
            raise KeyError("mode_shapes has no 'planform': pass planform= explicitly")
        planform = shapes["planform"]
    n_modes = np.atleast_2d(np.asarray(shapes["plunge_m"])).shape[0]
    if n_modes != modal_model.n_modes:
        raise ValueError(f"mode_shapes hold {n_modes} modes but the modal model has {modal_model.n_modes}")
    b = _default_b_ref(planform) if b_ref_m is None else float(b_ref_m)
    mirror = symmetry != "none"
    t0 = time.perf_counter()
    grid = wing_aerogrid(planform, n_chord, n_span, spacing=spacing, mirror=mirror)
    real = ~grid["is_image"]
    xj, yj = grid["offset_j"][real, 0], grid["offset_j"][real, 1]
    zj, dzj = beam_mode_fields(shapes, xj, yj, symmetry=symmetry)
    zl, _ = beam_mode_fields(shapes, grid["offset_l"][real, 0], grid["offset_l"][real, 1], symmetry=symmetry)
    t1 = time.perf_counter()
    dcp = dlm_pressures(grid, zj.T, dzj.T, k, mach, b_ref_m=b, method=method,
                        image=None if symmetry == "none" else symmetry)
    t2 = time.perf_counter()
    Q = dlm_generalised_forces(grid, zl, dcp, panels=real)
    meta = {
        "n_chord": n_chord, "n_span": n_span, "n_panels": int(grid["n"]), "symmetry": symmetry,
        "spacing": spacing if isinstance(spacing, str) else np.asarray(spacing, dtype=float).tolist(),
        "method": method, "panelaero_k_per_m": (k / b).tolist(),
        "time_grid_s": t1 - t0, "time_aero_s": t2 - t1,
        "time_per_mach_k_s": (t2 - t1) / (k.size * mach.size),
    }
    return GAFTable(k, Q, b, mach, names=list(modal_model.names), source="panelaero DLM", meta=meta)
