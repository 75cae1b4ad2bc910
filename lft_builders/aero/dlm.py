"""Doublet-lattice (DLM) generalised aerodynamic forces through DLR's ``panelaero``.

``panelaero`` (the ``mulft[dlm]`` extra, BSD-3) supplies the aerodynamic influence matrices; this
module supplies the rest: a flat panel grid for a :class:`~lft_builders.structure.WingPlanform`,
the normalwash of beam-wing mode shapes at the control points, the half-span symmetry, and the
integration of the pressures to generalised forces.

Conventions
-----------
Axes (the WingPlanform contract): x positive aft, y spanwise from the root (y = 0) to the tip, z up.
A mode's displacement field is ``z(x, y) = plunge(y) - (x - x_ea(y)) * twist(y)`` (plunge up,
twist nose up), so ``dz/dx = -twist``.

Reduced frequency. Our tables use ``k = omega * b_ref / V`` (DESIGN.md section 4, NASTRAN's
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
>>> pf = SimpleNamespace(semi_span_m=3.0, chord=lambda y: 1.0 + 0 * y, x_le=lambda y: 0 * y)
>>> g = wing_aerogrid(pf, 2, 3, mirror=True)
>>> g["n"], g["n_half"]
(12, 6)
"""

from __future__ import annotations

import time
from numbers import Integral

import numpy as np

from lft_builders.aero.table import GAFTable

__all__ = [
    "wing_aerogrid",
    "beam_mode_fields",
    "dlm_pressures",
    "dlm_generalised_forces",
    "dlm_gaf_table",
]

_SYMMETRIES = ("symmetric", "antisymmetric", "none")


def _import_panelaero():
    """Import panelaero's VLM and DLM lazily, without keeping its global ``np.seterr`` change."""
    old = np.geterr()
    try:
        from panelaero import DLM, VLM
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "the doublet-lattice GAF source needs the optional package 'panelaero' "
            "(install it with: pip install 'mulft[dlm]')"
        ) from exc
    finally:
        np.seterr(**old)  # panelaero.DLM calls np.seterr(all='ignore') at import
    return VLM, DLM


# --------------------------------------------------------------------------------------------- grid
def _check_int(name: str, v, lo: int = 1) -> int:
    if isinstance(v, bool) or not isinstance(v, Integral):
        raise TypeError(f"{name} must be an integer, got {v!r}")
    if v < lo:
        raise ValueError(f"{name} must be >= {lo}, got {v}")
    return int(v)


def _planform_functions(planform):
    for attr in ("semi_span_m", "chord", "x_le"):
        if not hasattr(planform, attr):
            raise TypeError(
                f"planform must provide semi_span_m, chord(y) and x_le(y) (a WingPlanform); "
                f"{type(planform).__name__} has no {attr!r}"
            )
    s = float(planform.semi_span_m)
    if not np.isfinite(s) or s <= 0:
        raise ValueError(f"planform semi_span_m must be a positive length in metres, got {s}")
    return s, planform.chord, planform.x_le


def _span_stations(s: float, n: int, spacing, free_root: bool) -> np.ndarray:
    if not isinstance(spacing, str):
        eta = np.asarray(spacing, dtype=float).ravel()
        if (eta.size != n + 1 or not np.all(np.isfinite(eta)) or np.any(np.diff(eta) <= 0)
                or abs(eta[0]) > 1e-12 or abs(eta[-1] - 1) > 1e-12):
            raise ValueError(
                f"spacing given as stations must be {n + 1} strictly increasing fractions of the "
                f"semi-span from 0 to 1 (n_span + 1), got {eta.size} values"
            )
        y = s * eta
        y[0], y[-1] = 0.0, s
        return y
    t = np.arange(n + 1) / n
    if spacing == "uniform":
        y = s * t
    elif spacing == "cosine":
        # cluster towards the free edges: the tip only when the root is a reflection plane
        y = s * 0.5 * (1.0 - np.cos(np.pi * t)) if free_root else s * np.sin(0.5 * np.pi * t)
    else:
        raise ValueError(f"spacing must be 'cosine' or 'uniform', got {spacing!r}")
    y[0], y[-1] = 0.0, s
    return y


def wing_aerogrid(planform, n_chord: int, n_span: int, *, spacing="cosine", mirror: bool = False) -> dict:
    """Flat doublet-lattice panel grid of a wing planform, in panelaero's ``aerogrid`` layout.

    Parameters
    ----------
    planform : WingPlanform
        Flat wing in the x-y plane (x aft, y from root 0 to tip ``semi_span_m``), with ``chord(y)``
        and ``x_le(y)`` [m]. Any object with these three members works.
    n_chord, n_span : int
        Panels along the chord (uniform; the 1/4-3/4 rule is exact for uniform chordwise boxes)
        and along the semi-span.
    spacing : {"cosine", "uniform"} or (n_span + 1,) array
        Spanwise distribution of the strip edges. ``"cosine"`` clusters strips at the free edges:
        at the tip only when ``mirror=True`` (the root is then a reflection plane), at root and tip
        when ``mirror=False``. An array gives the edges as fractions of the semi-span, 0 to 1
        (e.g. to align strips with a structural grid).
    mirror : bool
        Add the mirror image (y < 0) of every panel. Panel ``i + n_half`` is the image of panel
        ``i``; every panel, image or not, runs left to right (increasing y) so its normal is +z
        (panelaero's "flipped panels" rule).

    Returns
    -------
    dict
        panelaero keys ``'n'``, ``'l'`` (panel chord at mid-span [m]), ``'A'`` (area [m^2]),
        ``'N'`` (unit normals, (n, 3)), ``'offset_l'`` (1/4-chord load point), ``'offset_k'``
        (1/2 chord), ``'offset_j'`` (3/4-chord control point), ``'offset_P1'``/``'offset_P3'``
        (left/right ends of the 1/4-chord bound vortex), all (n, 3) [m]; and the extras ``'ID'``
        (1..n), ``'corners'`` ((n, 4, 3), front-left, rear-left, rear-right, front-right),
        ``'strip'``, ``'row'`` (spanwise / chordwise index), ``'is_image'`` (bool), ``'n_half'``
        (panels on y >= 0) and ``'mirror'``.

    Raises
    ------
    TypeError, ValueError
        Non-integer or < 1 panel counts, unknown spacing, a planform without positive chords.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> pf = SimpleNamespace(semi_span_m=2.0, chord=lambda y: 1.0 - 0.25 * y, x_le=lambda y: 0.1 * y)
    >>> g = wing_aerogrid(pf, 1, 2, spacing="uniform")
    >>> g["A"].round(4).tolist()
    [0.875, 0.625]
    >>> g["offset_j"][0].round(3).tolist()
    [0.706, 0.5, 0.0]
    """
    n_chord = _check_int("n_chord", n_chord)
    n_span = _check_int("n_span", n_span)
    s, chord, x_le = _planform_functions(planform)
    y = _span_stations(s, n_span, spacing, free_root=not mirror)
    c = np.asarray(chord(y), dtype=float) * np.ones_like(y)
    xl = np.asarray(x_le(y), dtype=float) * np.ones_like(y)
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(xl))):
        raise ValueError("planform chord(y) or x_le(y) is not finite on [0, semi_span_m]")
    if np.any(c <= 0):
        raise ValueError(f"planform chord must be positive on [0, semi_span_m], min {c.min():.4g} m")
    xi = np.arange(n_chord + 1) / n_chord
    X = xl[:, None] + xi[None, :] * c[:, None]  # (n_span+1, n_chord+1) chordwise stations
    ia, ra = np.meshgrid(np.arange(n_span), np.arange(n_chord), indexing="ij")
    ia, ra = ia.ravel(), ra.ravel()  # strip-major: chordwise boxes of strip 0 first

    def pt(x, yy):
        return np.column_stack([x, yy, np.zeros_like(x)])

    c1 = pt(X[ia, ra], y[ia])
    c2 = pt(X[ia, ra + 1], y[ia])
    c3 = pt(X[ia + 1, ra + 1], y[ia + 1])
    c4 = pt(X[ia + 1, ra], y[ia + 1])
    corners = np.stack([c1, c2, c3, c4], axis=1)
    if mirror:
        m = np.array([1.0, -1.0, 1.0])
        img = np.stack([c4 * m, c3 * m, c2 * m, c1 * m], axis=1)  # still left to right
        corners = np.concatenate([corners, img], axis=0)
        ia, ra = np.concatenate([ia, ia]), np.concatenate([ra, ra])
    c1, c2, c3, c4 = (corners[:, i] for i in range(4))
    left, right = c2 - c1, c3 - c4  # chord vectors at the two strip edges
    n = corners.shape[0]
    lchord = 0.5 * (left[:, 0] + right[:, 0])
    width = c4[:, 1] - c1[:, 1]
    P1 = c1 + 0.25 * left
    P3 = c4 + 0.25 * right
    grid = {
        "n": n,
        "l": lchord,
        "A": lchord * width,
        "N": np.tile([0.0, 0.0, 1.0], (n, 1)),
        "offset_l": 0.5 * (P1 + P3),
        "offset_k": 0.5 * ((c1 + 0.5 * left) + (c4 + 0.5 * right)),
        "offset_j": 0.5 * ((c1 + 0.75 * left) + (c4 + 0.75 * right)),
        "offset_P1": P1,
        "offset_P3": P3,
        "ID": np.arange(1, n + 1),
        "corners": corners,
        "strip": ia,
        "row": ra,
        "is_image": np.arange(n) >= n_span * n_chord,
        "n_half": n_span * n_chord,
        "mirror": bool(mirror),
    }
    return grid


# ------------------------------------------------------------------------------------ mode shapes
def _mode_shape_arrays(mode_shapes: dict):
    if not isinstance(mode_shapes, dict) or not mode_shapes:
        raise ValueError(
            "the modal model has no beam mode shapes: mode_shapes must hold 'y_m', 'plunge_m', "
            "'twist_rad', 'x_ea_m' (see lft_builders.structure)"
        )
    for key in ("y_m", "plunge_m", "twist_rad", "x_ea_m"):
        if key not in mode_shapes:
            raise KeyError(f"mode_shapes is missing {key!r} (has {sorted(mode_shapes)})")
    y = np.asarray(mode_shapes["y_m"], dtype=float).ravel()
    h = np.atleast_2d(np.asarray(mode_shapes["plunge_m"], dtype=float))
    t = np.atleast_2d(np.asarray(mode_shapes["twist_rad"], dtype=float))
    xe = np.broadcast_to(np.asarray(mode_shapes["x_ea_m"], dtype=float), y.shape)
    if y.size < 2 or np.any(np.diff(y) <= 0):
        raise ValueError("mode_shapes['y_m'] must hold >= 2 strictly increasing stations")
    if h.shape != t.shape or h.shape[1] != y.size:
        raise ValueError(
            f"mode_shapes plunge_m {h.shape} and twist_rad {t.shape} must both be (n_modes, {y.size})"
        )
    for name, a in (("y_m", y), ("plunge_m", h), ("twist_rad", t), ("x_ea_m", xe)):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"mode_shapes[{name!r}] contains NaN or inf")
    return y, h, t, xe


def beam_mode_fields(mode_shapes: dict, x, y, *, symmetry: str = "symmetric"):
    """Displacement ``z`` and slope ``dz/dx`` of beam-wing modes at points (x, y).

    ``z(x, y) = plunge(y) - (x - x_ea(y)) twist(y)`` with plunge, twist and the elastic axis
    interpolated linearly in y. Points with y < 0 take the mirror image of the mode: symmetric
    (``z(x, -y) = z(x, y)``) or antisymmetric (``z(x, -y) = -z(x, y)``).

    Parameters
    ----------
    mode_shapes : dict
        ``ModalModel.mode_shapes`` of a beam wing ('y_m', 'plunge_m', 'twist_rad', 'x_ea_m').
    x, y : (n_pts,) arrays
        Point coordinates [m].
    symmetry : {"symmetric", "antisymmetric", "none"}
        How y < 0 is treated; with ``"none"`` every point must lie on the tabulated span.

    Returns
    -------
    z, dzdx : (n_modes, n_pts) arrays
        Displacement [m per unit modal coordinate] and chordwise slope [rad per unit modal coordinate].

    Raises
    ------
    ValueError
        Points outside the tabulated stations (no silent extrapolation), malformed mode shapes.

    Examples
    --------
    >>> ms = {"y_m": [0.0, 1.0], "plunge_m": [[0.0, 1.0]], "twist_rad": [[0.0, 0.1]], "x_ea_m": [0.5, 0.5]}
    >>> z, dzdx = beam_mode_fields(ms, [1.5], [-0.5])
    >>> round(float(z[0, 0]), 6), round(float(dzdx[0, 0]), 6)
    (0.45, -0.05)
    """
    if symmetry not in _SYMMETRIES:
        raise ValueError(f"symmetry must be one of {_SYMMETRIES}, got {symmetry!r}")
    ys, h, t, xe = _mode_shape_arrays(mode_shapes)
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same length, got {x.size} and {y.size}")
    yy = y if symmetry == "none" else np.abs(y)
    tol = 1e-9 * max(abs(ys[-1]), 1.0)
    if yy.size and (yy.min() < ys[0] - tol or yy.max() > ys[-1] + tol):
        raise ValueError(
            f"points span y in [{yy.min():.6g}, {yy.max():.6g}] m but the mode shapes are tabulated on "
            f"[{ys[0]:.6g}, {ys[-1]:.6g}] m (symmetry={symmetry!r}); no extrapolation is done"
        )
    hp = np.array([np.interp(yy, ys, hi) for hi in h])
    tp = np.array([np.interp(yy, ys, ti) for ti in t])
    xep = np.interp(yy, ys, xe)
    sign = np.where(y < 0, -1.0, 1.0) if symmetry == "antisymmetric" else np.ones_like(y)
    z = sign * (hp - (x - xep) * tp)
    dzdx = sign * (-tp)
    return z, dzdx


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
    if symmetry not in _SYMMETRIES:
        raise ValueError(f"symmetry must be one of {_SYMMETRIES}, got {symmetry!r}")
    k, mach = _check_k_mach(k, mach)
    for name, v in (("k", k), ("mach", mach)):
        if v.size > 1 and np.any(np.diff(v) <= 0):
            raise ValueError(f"{name} must be strictly increasing, got {v.tolist()}")
    _mode_shape_arrays(shapes if isinstance(shapes, dict) else {})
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
