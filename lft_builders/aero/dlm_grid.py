"""Doublet-lattice panel grid of a wing planform and the beam mode shapes on it.

:func:`wing_aerogrid` builds the flat panelaero grid (optionally mirrored to y < 0);
:func:`beam_mode_fields` evaluates beam-wing mode shapes (plunge and twist about the elastic axis)
at panel points, ``z(x, y) = plunge(y) - (x - x_ea(y)) twist(y)``. The lattice solve is
:mod:`lft_builders.aero.dlm`.

Examples
--------
>>> from types import SimpleNamespace
>>> pf = SimpleNamespace(semi_span_m=3.0, chord=lambda y: 1.0 + 0 * y, x_le=lambda y: 0 * y)
>>> g = wing_aerogrid(pf, 2, 3, mirror=True)
>>> g["n"], g["n_half"]
(12, 6)
"""

from __future__ import annotations

from numbers import Integral

import numpy as np

__all__ = ["wing_aerogrid", "beam_mode_fields", "check_mode_shapes", "SYMMETRIES"]

SYMMETRIES = ("symmetric", "antisymmetric", "none")
"""Half-span symmetry options of the lattice: mirrored image symmetric, antisymmetric, or none."""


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
def check_mode_shapes(mode_shapes: dict):
    """Validated beam mode-shape arrays ``(y, plunge, twist, x_ea)`` of a modal model.

    Parameters
    ----------
    mode_shapes : dict
        ``y_m`` (stations), ``plunge_m`` and ``twist_rad`` (n_modes, n_stations), ``x_ea_m``.

    Raises
    ------
    ValueError, KeyError
        Missing key, wrong shape, NaN.
    """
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
    if symmetry not in SYMMETRIES:
        raise ValueError(f"symmetry must be one of {SYMMETRIES}, got {symmetry!r}")
    ys, h, t, xe = check_mode_shapes(mode_shapes)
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
