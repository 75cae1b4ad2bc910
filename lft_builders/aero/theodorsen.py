"""Theodorsen's unsteady thin-airfoil theory: C(k), 2-D section forces, strip theory on beam modes.

Conventions
-----------
* Reduced frequency ``k = omega * b / V`` with ``b`` the semi-chord [m] (of the section, or the
  table's ``b_ref`` for strip-theory tables; a strip with local semi-chord ``b(y)`` sees
  ``k_local = k * b(y) / b_ref``).
* Section coordinates (textbook, Theodorsen / Bisplinghoff / Hodges & Pierce): plunge ``h`` [m]
  positive DOWN, pitch ``alpha`` [rad] positive NOSE UP about the elastic axis, which lies ``a``
  semi-chords aft of mid-chord. Lift positive up, moment about the elastic axis positive nose up.
* Generalised forces per unit span: ``[-L, M_ea] = q * Q_section(ik) @ [h, alpha]`` with
  ``q = rho V^2 / 2`` (the generalised force conjugate to a downward ``h`` is ``-L``).

Theodorsen's lift and moment (harmonic motion, per unit span)::

    L = pi rho b^2 (h'' + V alpha' - b a alpha'')
        + 2 pi rho V b C(k) [h' + V alpha + b (1/2 - a) alpha']
    M = pi rho b^2 [b a h'' - V b (1/2 - a) alpha' - b^2 (1/8 + a^2) alpha'']
        + 2 pi rho V b^2 (a + 1/2) C(k) [h' + V alpha + b (1/2 - a) alpha']

Three versions of Theodorsen's function are offered (always say which one a result uses):

``"exact"``
    ``C(k) = H1(k) / (H1(k) + i H0(k))`` with Hankel functions of the second kind, ``C(0) = 1``.
``"jones"``
    R.T. Jones' two-lag approximation ``1 - 0.165 ik/(ik + 0.0455) - 0.335 ik/(ik + 0.3)``.
``"hp"``
    The rational approximation used in Hodges & Pierce's textbook,
    ``(0.01365 + 0.2808 ik - k^2/2) / (0.01365 + 0.3455 ik - k^2)``.

Examples
--------
>>> abs(theodorsen_function(0.0))
1.0
>>> c = theodorsen_function(1.0)
>>> round(c.real, 4), round(c.imag, 4)
(0.5394, -0.1003)
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "THEODORSEN_METHODS",
    "theodorsen_function",
    "theodorsen_jones",
    "theodorsen_hodges_pierce",
    "theodorsen_c",
    "prandtl_glauert_factor",
    "section_gaf",
    "strip_theory_gaf",
]

THEODORSEN_METHODS = ("exact", "jones", "hp")


def _as_k(k, name="k") -> np.ndarray:
    try:
        kk = np.asarray(k, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be real reduced frequencies, got {k!r}") from None
    if not np.all(np.isfinite(kk)):
        raise ValueError(f"{name} contains NaN or inf")
    if np.any(kk < 0):
        raise ValueError(f"{name} must be >= 0 (reduced frequency omega b / V), got min {kk.min()}")
    return kk


def _ret(out: np.ndarray, scalar: bool):
    return complex(out.reshape(-1)[0]) if scalar else out


def theodorsen_function(k):
    """Exact Theodorsen function ``C(k) = H1(k) / (H1(k) + i H0(k))`` (Hankel functions, 2nd kind).

    Parameters
    ----------
    k : float or array
        Reduced frequency ``omega b / V`` >= 0 (b = semi-chord). ``C(0) = 1`` (quasi-steady limit).

    Returns
    -------
    complex or complex ndarray
        ``C(k) = F(k) + i G(k)``; ``F`` decreases from 1 to 1/2, ``G <= 0``.

    Examples
    --------
    >>> c = theodorsen_function([0.0, 0.1, 10.0])
    >>> np.round(c, 4).tolist()
    [(1+0j), (0.8319-0.1723j), (0.5006-0.0124j)]
    """
    from scipy.special import hankel2

    kk = _as_k(k)
    scalar = kk.ndim == 0
    kk = np.atleast_1d(kk)
    out = np.ones(kk.shape, dtype=complex)
    pos = kk > 0
    if np.any(pos):
        kp = kk[pos]
        h1 = hankel2(1, kp)
        h0 = hankel2(0, kp)
        out[pos] = h1 / (h1 + 1j * h0)
    return _ret(out, scalar)


def theodorsen_jones(k):
    """R.T. Jones' approximation ``C(k) ~ 1 - 0.165 ik/(ik + 0.0455) - 0.335 ik/(ik + 0.3)``.

    Exact at ``k = 0`` (``C = 1``) and as ``k -> inf`` (``C = 1/2``); error below ~2 % in between.

    Parameters
    ----------
    k : float or array_like
        Reduced frequency ``k = omega b / V`` (b: semichord) [-].

    Examples
    --------
    >>> theodorsen_jones(0.0)
    (1+0j)
    """
    kk = _as_k(k)
    s = 1j * np.atleast_1d(kk)
    out = 1.0 - 0.165 * s / (s + 0.0455) - 0.335 * s / (s + 0.3)
    return _ret(out, kk.ndim == 0)


def theodorsen_hodges_pierce(k):
    """Hodges & Pierce's textbook approximation ``(0.01365 + 0.2808ik - k^2/2)/(0.01365 + 0.3455ik - k^2)``.

    This is the C(k) behind the book's typical-section flutter answer (U_F = 2.170 b omega_theta).

    Parameters
    ----------
    k : float or array_like
        Reduced frequency ``k = omega b / V`` (b: semichord) [-].

    Examples
    --------
    >>> theodorsen_hodges_pierce(0.0)
    (1+0j)
    """
    kk = _as_k(k)
    k1 = np.atleast_1d(kk)
    s = 1j * k1
    out = (0.01365 + 0.2808 * s - k1**2 / 2) / (0.01365 + 0.3455 * s - k1**2)
    return _ret(out, kk.ndim == 0)


_C_FUNCS = {"exact": theodorsen_function, "jones": theodorsen_jones, "hp": theodorsen_hodges_pierce}


def theodorsen_c(k, method: str = "exact"):
    """Theodorsen's function by name: ``method`` in ``("exact", "jones", "hp")``.

    Parameters
    ----------
    k : float or array_like
        Reduced frequency ``k = omega b / V`` (b: semichord) [-].
    method : {"exact", "jones", "hp"}
        Bessel-function formula, R.T. Jones' approximation or Hodges & Pierce's.

    Examples
    --------
    >>> abs(theodorsen_c(5.0, "jones") - theodorsen_c(5.0, "exact")) < 0.01
    True
    """
    try:
        f = _C_FUNCS[str(method).lower()]
    except KeyError:
        raise KeyError(
            f"unknown Theodorsen function {method!r}; choose one of {THEODORSEN_METHODS}"
        ) from None
    return f(k)


def prandtl_glauert_factor(mach: float | None) -> float:
    """Compressibility factor ``1 / sqrt(1 - M^2)`` (1 for ``mach=None``); subsonic only.

    Parameters
    ----------
    mach : float or None
        Free-stream Mach number, ``0 <= mach < 1`` (None: incompressible).

    Examples
    --------
    >>> round(prandtl_glauert_factor(0.6), 6)
    1.25
    """
    if mach is None:
        return 1.0
    m = float(mach)
    if not np.isfinite(m) or m < 0:
        raise ValueError(f"Mach number must be finite and >= 0, got {mach!r}")
    if m >= 0.95:
        raise ValueError(
            f"Prandtl-Glauert correction is only meaningful for subsonic Mach < 0.95, got {m}"
        )
    return float(1.0 / np.sqrt(1.0 - m * m))


def section_gaf(k, a: float, b_m: float, *, theodorsen: str = "exact", mach: float | None = None,
                parts: str = "total") -> np.ndarray:
    """Generalised aerodynamic coefficients of a 2-D airfoil in plunge and pitch (Theodorsen).

    Returns ``Q`` such that the forces per unit span conjugate to ``[h, alpha]`` are
    ``[-L, M_ea] = q * Q(ik) @ [h, alpha]`` (h [m] positive down, alpha [rad] nose up about the
    elastic axis at ``a`` semi-chords aft of mid-chord; ``q = rho V^2 / 2``). Units:
    ``Q_hh`` [-], ``Q_h,alpha`` and ``Q_alpha,h`` [m], ``Q_alpha,alpha`` [m^2].

    Parameters
    ----------
    k : float or (n_k,) array
        Reduced frequencies ``omega b / V`` based on this section's semi-chord ``b_m``.
    a : float
        Elastic-axis position, semi-chords aft of mid-chord (-1 = leading edge, 1 = trailing edge).
    b_m : float
        Semi-chord [m].
    theodorsen : {"exact", "jones", "hp"}
        Which C(k) (see module docstring).
    mach : float, optional
        Prandtl-Glauert correction: the circulatory part (the one proportional to C(k), i.e. the
        lift-curve slope 2 pi) is multiplied by ``1/sqrt(1 - M^2)``; the apparent-mass part is left
        incompressible. A simple engineering correction, not compressible unsteady theory.
    parts : {"total", "circulatory", "noncirculatory"}
        Return the whole matrix or only one of its two parts (apparent-mass terms are the
        non-circulatory part).

    Returns
    -------
    complex ndarray, (2, 2) for scalar k, else (n_k, 2, 2)

    Examples
    --------
    Quasi-steady limit, EA at mid-chord: lift ``q c 2 pi alpha`` (``-L`` conjugate to a downward h)
    acting at the quarter chord, i.e. a nose-up moment ``L b / 2`` about mid-chord:

    >>> Q = section_gaf(0.0, a=0.0, b_m=1.0)
    >>> np.round(Q.real, 4).tolist()
    [[0.0, -12.5664], [0.0, 6.2832]]
    """
    kk = _as_k(k)
    scalar = kk.ndim == 0
    k1 = np.atleast_1d(kk)
    a = float(a)
    b = float(b_m)
    if not np.isfinite(a) or not np.isfinite(b):
        raise ValueError("a and b_m must be finite")
    if b <= 0:
        raise ValueError(f"semi-chord b_m must be > 0 m, got {b_m!r}")
    if parts not in ("total", "circulatory", "noncirculatory"):
        raise ValueError(f"parts must be 'total', 'circulatory' or 'noncirculatory', got {parts!r}")
    beta_inv = prandtl_glauert_factor(mach)
    ik = 1j * k1
    C = np.asarray(theodorsen_c(k1, theodorsen), dtype=complex) * beta_inv
    # circulatory: lift/q = 4 pi C [ik h / b + alpha + (1/2 - a) ik alpha] * b
    w_h = ik  # downwash-like factor at 3/4 chord per unit h/b
    w_a = 1.0 + (0.5 - a) * ik
    circ = np.zeros((k1.size, 2, 2), dtype=complex)
    circ[:, 0, 0] = -4 * np.pi * C * w_h
    circ[:, 0, 1] = -4 * np.pi * b * C * w_a
    circ[:, 1, 0] = 4 * np.pi * b * (a + 0.5) * C * w_h
    circ[:, 1, 1] = 4 * np.pi * b**2 * (a + 0.5) * C * w_a
    nc = np.zeros_like(circ)
    k2 = k1**2
    nc[:, 0, 0] = 2 * np.pi * k2
    nc[:, 0, 1] = -2 * np.pi * b * (ik + a * k2)
    nc[:, 1, 0] = -2 * np.pi * b * a * k2
    nc[:, 1, 1] = 2 * np.pi * b**2 * ((0.125 + a * a) * k2 - (0.5 - a) * ik)
    out = {"total": circ + nc, "circulatory": circ, "noncirculatory": nc}[parts]
    return out[0] if scalar else out


def _interp_rows(y_new, y, F):
    """Linear interpolation of each row of F (n_modes, n_y) from stations y to y_new."""
    return np.stack([np.interp(y_new, y, f) for f in F])


def strip_theory_gaf(model, k, *, theodorsen: str = "exact", mach: float | None = None,
                     n_strips: int = 50, b_ref_m: float | None = None):
    """Theodorsen strip-theory generalised aerodynamic forces on a beam wing's modes.

    Each of ``n_strips`` equal-width streamwise strips (mid-point rule between root and tip) is a 2-D
    Theodorsen section with its local semi-chord ``b(y)``, its own elastic-axis parameter
    ``a(y) = (x_ea - x_mid) / b`` and local reduced frequency ``k b(y) / b_ref``. With the mode
    shapes ``plunge_j(y)`` (up) and ``twist_j(y)`` (nose up) of the contract::

        Q_ij = sum_strips dy * [-plunge_i, twist_i] @ Q_section(k_local) @ [-plunge_j, twist_j]

    No tip loss, no sweep correction (strips are streamwise; the flow is taken normal to them).

    Parameters
    ----------
    model : ModalModel
        With ``mode_shapes`` per the beam-wing contract (``y_m``, ``plunge_m``, ``twist_rad``,
        ``x_ea_m``, ``planform``), e.g. from :meth:`lft_builders.BeamWing.modal_model`.
    k : array
        Reduced frequencies ``omega b_ref / V`` (>= 0, strictly increasing).
    theodorsen : {"exact", "jones", "hp"}
    mach : float, optional
        Prandtl-Glauert correction of the circulatory part (see :func:`section_gaf`); the table is
        then labelled with this Mach number.
    n_strips : int
        Number of strips (default 50).
    b_ref_m : float, optional
        Reference semi-chord of the table [m]. Default: the area-mean semi-chord
        ``S / (2 * semi_span)`` of the planform (the root semi-chord for a rectangular wing).

    Returns
    -------
    GAFTable
        ``Q`` of shape (n_k, n_modes, n_modes) [m^2-type units per modal coordinate], ``b_ref``,
        ``source="theodorsen strip (<method>)"``.

    Examples
    --------
    >>> from lft_builders.structure import goland_wing
    >>> mm = goland_wing(n_elements=8).modal_model(n_modes=2)
    >>> t = strip_theory_gaf(mm, [0.0, 0.5], theodorsen="jones", n_strips=20)
    >>> t.Q.shape, round(t.b_ref, 4)
    ((1, 2, 2, 2), 0.9144)
    """
    from lft_builders.aero.table import GAFTable

    shapes = getattr(model, "mode_shapes", None) or {}
    missing = [key for key in ("y_m", "plunge_m", "twist_rad", "x_ea_m", "planform") if key not in shapes]
    if missing:
        raise KeyError(
            f"strip theory needs beam-wing mode shapes; model.mode_shapes lacks {missing}"
        )
    y = np.asarray(shapes["y_m"], dtype=float)
    P = np.atleast_2d(np.asarray(shapes["plunge_m"], dtype=float))
    T = np.atleast_2d(np.asarray(shapes["twist_rad"], dtype=float))
    xea = np.asarray(shapes["x_ea_m"], dtype=float)
    pf = shapes["planform"]
    n = P.shape[0]
    if P.shape != (n, y.size) or T.shape != (n, y.size) or xea.shape != y.shape:
        raise ValueError(
            f"mode shape arrays inconsistent: y {y.shape}, plunge {P.shape}, twist {T.shape}, "
            f"x_ea {xea.shape}"
        )
    if n != model.n_modes:
        raise ValueError(f"mode_shapes hold {n} modes but the model has {model.n_modes}")
    if int(n_strips) < 1:
        raise ValueError(f"n_strips must be >= 1, got {n_strips}")
    kk = _as_k(k)
    k1 = np.atleast_1d(kk)
    s = float(pf.semi_span_m)
    if b_ref_m is None:
        b_ref = pf.area_m2() / (2.0 * s)
    else:
        b_ref = float(b_ref_m)
        if not np.isfinite(b_ref) or b_ref <= 0:
            raise ValueError(f"b_ref_m must be > 0 m, got {b_ref_m!r}")
    ns = int(n_strips)
    edges = np.linspace(y[0], y[-1], ns + 1)
    ym = 0.5 * (edges[1:] + edges[:-1])
    dy = np.diff(edges)
    bs = pf.semi_chord(ym)
    xmid = pf.x_le(ym) + bs
    a_s = (np.interp(ym, y, xea) - xmid) / bs
    Ph = -_interp_rows(ym, y, P)  # plunge positive down, (n, ns)
    Ta = _interp_rows(ym, y, T)
    Q = np.zeros((k1.size, n, n), dtype=complex)
    for j in range(ns):
        Qs = section_gaf(k1 * bs[j] / b_ref, a_s[j], bs[j], theodorsen=theodorsen, mach=mach)
        Phi = np.stack([Ph[:, j], Ta[:, j]])  # (2, n)
        Q += dy[j] * np.einsum("ai,kab,bj->kij", Phi, Qs, Phi)
    return GAFTable(
        k1, Q, b_ref, mach, names=list(model.names),
        source=f"theodorsen strip ({theodorsen}, {ns} strips)",
        meta={"theodorsen": theodorsen, "n_strips": ns, "prandtl_glauert": mach is not None},
    )
