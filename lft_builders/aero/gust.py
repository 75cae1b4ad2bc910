"""Gust columns of the generalised aerodynamic forces: ``Q_g(ik)`` next to ``Q(ik)``.

Convention: a frozen vertical gust ``w_g`` [m/s, upward] whose value at the reference station
``x_ref_m`` (streamwise, aft positive) is ``w_g(t)`` reaches a point at ``x`` at ``t + (x - x_ref)/V``.
The generalised gust force is ``q * Q_g(ik) * w_g / V`` (per unit gust angle ``w_g / V``, as
NASTRAN's ``GUST`` card ``WG``), so ``Q_g`` has the units of a column of ``Q``. In the frequency
domain a box at ``x`` sees the normalwash ``(w_g / V) exp(-i k (x - x_ref) / b_ref)``.

Sources:

* **Sears function** (W.R. Sears, "Some aspects of non-stationary airfoil theory and its practical
  application", J. Aeronaut. Sci. 8(3), 1941), gust phase referenced at mid-chord::

      S(k) = [J0(k) - i J1(k)] C(k) + i J1(k),     closed form  2 / (pi k [H0(k) - i H1(k)])

  (Hankel functions of the second kind; e^{i w t}). Referenced to the leading edge,
  ``S_LE = S exp(-i k)``; Kuessner-function approximations ``S_LE ~ 1 - sum a_i ik/(ik + b_i)``
  (Sears & Sparks; R.T. Jones) are available for time-domain work.
* **Strip theory** on a beam wing: each strip a 2-D section with Sears' lift at its quarter chord.
* **Doublet lattice** (panelaero): the gust normalwash with the streamwise phase lag of each box's
  control point is solved through the same AIC as the motion columns
  (:func:`lft_builders.aero.dlm.dlm_pressures`).

Examples
--------
>>> s = sears_function([0.0, 0.5])
>>> np.round(s, 4).tolist()
[(1+0j), (0.5246-0.044j)]
>>> np.round(sears_function(0.5, reference="leading_edge"), 3)
np.complex128(0.439-0.29j)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lft_builders.aero.theodorsen import theodorsen_c

__all__ = ["KUESSNER_APPROXIMATIONS", "sears_function", "sears_closed_form", "GustColumn",
           "section_gust_forces", "strip_gust_column", "dlm_gust_column"]

#: Kuessner-function approximations ``psi(s) = 1 - sum a_i exp(-b_i s)`` as ((a_i, b_i), ...)
KUESSNER_APPROXIMATIONS = {
    "sears-sparks": ((0.5, 0.13), (0.5, 1.0)),
    "jones": ((0.236, 0.058), (0.513, 0.364), (0.171, 2.42)),
}


def _k(k):
    kk = np.asarray(k, dtype=float)
    if not np.all(np.isfinite(kk)) or np.any(kk < 0):
        raise ValueError(f"reduced frequencies must be finite and >= 0, got {k!r}")
    return kk


def sears_closed_form(k):
    """Sears function from its closed form ``2 / (pi k [H0(k) - i H1(k)])`` (mid-chord reference).

    Parameters
    ----------
    k : float or array
        Reduced frequency ``omega b / V`` >= 0 (``S(0) = 1``).

    Returns
    -------
    complex ndarray (same shape as ``k``)

    Examples
    --------
    >>> np.round(sears_closed_form(1.0), 4)
    np.complex128(0.3686+0.1259j)
    """
    from scipy.special import hankel2

    kk = np.atleast_1d(_k(k))
    out = np.ones(kk.shape, complex)
    p = kk > 0
    out[p] = 2.0 / (np.pi * kk[p] * (hankel2(0, kk[p]) - 1j * hankel2(1, kk[p])))
    return out.reshape(np.shape(k))


def sears_function(k, *, method: str = "exact", reference: str = "midchord"):
    """Sears' gust lift function ``S(k)`` (lift ``= 2 pi q c S(k) w_g/V`` per unit span).

    Parameters
    ----------
    k : float or array
        Reduced frequency ``omega b / V`` >= 0.
    method : {"exact", "sears-sparks", "jones"}
        ``"exact"``: ``[J0 - i J1] C(k) + i J1`` with the exact Theodorsen function; the others:
        Kuessner-function approximations (:data:`KUESSNER_APPROXIMATIONS`, exact at ``k = 0``).
    reference : {"midchord", "leading_edge"}
        Where the gust phase is referenced (``S_LE = S exp(-ik)``).

    Returns
    -------
    complex ndarray (same shape as ``k``)

    Raises
    ------
    ValueError
        Unknown method / reference, negative k.
    """
    from scipy.special import j0, j1

    if reference not in ("midchord", "leading_edge"):
        raise ValueError(f"reference must be 'midchord' or 'leading_edge', got {reference!r}")
    kk = np.atleast_1d(_k(k))
    if method == "exact":
        s = (j0(kk) - 1j * j1(kk)) * np.asarray(theodorsen_c(kk, "exact")) + 1j * j1(kk)
        s_le = s * np.exp(-1j * kk)
    elif method in KUESSNER_APPROXIMATIONS:
        ik = 1j * kk
        s_le = 1.0 - sum(a * ik / (ik + b) for a, b in KUESSNER_APPROXIMATIONS[method])
    else:
        raise ValueError(f"method must be 'exact' or one of {sorted(KUESSNER_APPROXIMATIONS)}, "
                         f"got {method!r}")
    out = s_le if reference == "leading_edge" else s_le * np.exp(1j * kk)
    return out.reshape(np.shape(k))


@dataclass
class GustColumn:
    """Gust column ``Q_g(ik)`` of a GAF table (force ``q Q_g w_g / V``).

    Parameters
    ----------
    k : (n_k,) array
        Reduced frequencies ``omega b_ref / V`` (strictly increasing, >= 0).
    Qg : (n_k, n) complex array
        Generalised gust force per unit gust angle and dynamic pressure.
    b_ref : float
        Reference length of ``k`` [m].
    x_ref_m : float
        Streamwise station where the gust time history is given [m].
    names : list of str, optional
        Mode names, one per column of ``Qg`` (``None``: unnamed).
    source : str
        Where the column came from (e.g. ``"theodorsen strip"``, ``"panelaero DLM"``).
    meta : dict
        Free-form provenance (e.g. generation time, solver settings); copied, never interpreted.
    """

    k: np.ndarray
    Qg: np.ndarray
    b_ref: float
    x_ref_m: float = 0.0
    names: list | None = None
    source: str = ""
    meta: dict = field(default_factory=dict, repr=False)

    def __post_init__(self):
        self.k = np.atleast_1d(_k(self.k)).ravel()
        self.Qg = np.asarray(self.Qg, complex)
        if self.Qg.ndim == 1:
            self.Qg = self.Qg[:, None] if self.k.size > 1 or self.Qg.size == 1 else self.Qg[None]
        if self.Qg.ndim != 2 or self.Qg.shape[0] != self.k.size:
            raise ValueError(f"Qg must be (n_k, n_modes) = ({self.k.size}, n), got {self.Qg.shape}")
        if self.k.size > 1 and np.any(np.diff(self.k) <= 0):
            raise ValueError("k must be strictly increasing")
        if not np.all(np.isfinite(self.Qg)):
            raise ValueError("Qg contains NaN or inf")
        if not (np.isfinite(self.b_ref) and self.b_ref > 0):
            raise ValueError(f"b_ref must be > 0 m, got {self.b_ref!r}")

    @property
    def n_modes(self) -> int:
        return self.Qg.shape[1]

    def interpolate(self, k) -> np.ndarray:
        """``Q_g`` at reduced frequencies ``k`` (linear in k; no extrapolation), (n_k, n)."""
        kk = np.atleast_1d(_k(k))
        if kk.min() < self.k[0] - 1e-12 or kk.max() > self.k[-1] + 1e-12:
            raise ValueError(f"k in [{kk.min():.4g}, {kk.max():.4g}] outside the tabulated "
                             f"[{self.k[0]:.4g}, {self.k[-1]:.4g}]")
        return np.stack([np.interp(kk, self.k, q.real) + 1j * np.interp(kk, self.k, q.imag)
                         for q in self.Qg.T], axis=1)

    def to_dict(self) -> dict:
        return {"k": self.k.tolist(), "Qg_real": self.Qg.real.tolist(),
                "Qg_imag": self.Qg.imag.tolist(), "b_ref_m": float(self.b_ref),
                "x_ref_m": float(self.x_ref_m), "names": self.names, "source": self.source}


def section_gust_forces(k, a: float, b_m: float, *, method: str = "exact",
                        x_ref_m: float | None = None) -> np.ndarray:
    """Gust forces on a 2-D section conjugate to ``[h (down), alpha (nose up)]``, per ``q w_g/V``.

    ``[-L, M_ea] = q [-4 pi b S, 4 pi b^2 (a + 1/2) S] w_g / V`` (lift at the quarter chord), with
    ``S`` referenced at ``x_ref_m`` (measured from mid-chord, aft positive; default the leading edge
    ``-b``).

    Parameters
    ----------
    k : float or array
        ``omega b / V``.
    a : float
        Elastic axis, semi-chords aft of mid-chord.
    b_m : float
        Semi-chord [m].
    method : str
        Sears function method (:func:`sears_function`).
    x_ref_m : float, optional
        Gust reference station relative to mid-chord [m].

    Returns
    -------
    complex ndarray (n_k, 2)

    Examples
    --------
    >>> np.round(section_gust_forces(0.0, a=-0.2, b_m=1.0).real, 4).tolist()
    [[-12.5664, 3.7699]]
    """
    kk = np.atleast_1d(_k(k))
    b = float(b_m)
    x0 = -b if x_ref_m is None else float(x_ref_m)
    s = sears_function(kk, method=method, reference="leading_edge") * np.exp(-1j * kk * (-b - x0) / b)
    return np.stack([-4 * np.pi * b * s, 4 * np.pi * b * b * (a + 0.5) * s], axis=1)


def strip_gust_column(model, k, *, method: str = "exact", n_strips: int = 50,
                      b_ref_m: float | None = None, x_ref_m: float = 0.0) -> GustColumn:
    """Sears strip-theory gust column of a beam wing's modes (same strips as the Theodorsen table).

    Parameters
    ----------
    model : ModalModel
        Beam-wing mode shapes (``y_m``, ``plunge_m`` up, ``twist_rad`` nose up, ``x_ea_m``,
        ``planform``).
    k : array
        ``omega b_ref / V``.
    method : str
        Sears function method.
    n_strips : int
    b_ref_m : float, optional
        Default: area-mean semi-chord.
    x_ref_m : float
        Gust reference station [m] (wing axes, x aft).

    Returns
    -------
    GustColumn
    """
    shapes = getattr(model, "mode_shapes", None) or {}
    missing = [key for key in ("y_m", "plunge_m", "twist_rad", "x_ea_m", "planform") if key not in shapes]
    if missing:
        raise KeyError(f"strip gust column needs beam-wing mode shapes; mode_shapes lacks {missing}")
    y = np.asarray(shapes["y_m"], float)
    P = np.atleast_2d(np.asarray(shapes["plunge_m"], float))
    T = np.atleast_2d(np.asarray(shapes["twist_rad"], float))
    xea = np.asarray(shapes["x_ea_m"], float)
    pf = shapes["planform"]
    s = float(pf.semi_span_m)
    b_ref = pf.area_m2() / (2 * s) if b_ref_m is None else float(b_ref_m)
    kk = np.atleast_1d(_k(k))
    edges = np.linspace(y[0], y[-1], int(n_strips) + 1)
    ym, dy = 0.5 * (edges[1:] + edges[:-1]), np.diff(edges)
    bs = pf.semi_chord(ym)
    xle = pf.x_le(ym)
    a_s = (np.interp(ym, y, xea) - (xle + bs)) / bs
    Qg = np.zeros((kk.size, P.shape[0]), complex)
    for j in range(ym.size):
        f = section_gust_forces(kk * bs[j] / b_ref, a_s[j], bs[j], method=method,
                                x_ref_m=-bs[j])  # referenced at this strip's leading edge
        f = f * np.exp(-1j * kk * (xle[j] - x_ref_m) / b_ref)[:, None]
        phi = np.stack([-np.interp(ym[j], y, p) for p in P]), np.stack([np.interp(ym[j], y, t) for t in T])
        Qg += dy[j] * (f[:, :1] * phi[0][None] + f[:, 1:] * phi[1][None])
    return GustColumn(kk, Qg, b_ref, x_ref_m, list(model.names),
                      f"sears strip ({method}, {int(n_strips)} strips)")


def dlm_gust_column(modal_model, k, mach: float, *, n_chord: int = 6, n_span: int = 16,
                    b_ref_m: float | None = None, x_ref_m: float = 0.0,
                    symmetry: str = "symmetric", planform=None) -> GustColumn:
    """Doublet-lattice gust column (panelaero AIC) with the streamwise phase lag at each box.

    The control point ``j`` (3/4 chord of box j, streamwise ``x_j``) sees the normalwash
    ``(w_g/V) exp(-i k (x_j - x_ref) / b_ref)`` (planar wing, normals +z); the pressures from the
    AIC are integrated with the mode displacements at the load points as for the motion columns.

    Parameters
    ----------
    modal_model : ModalModel
        Beam-wing mode shapes (as :func:`lft_builders.aero.dlm.dlm_gaf_table`).
    k : array
        ``omega b_ref / V``.
    mach : float
        Mach number (subsonic).
    n_chord, n_span : int
        Panels.
    b_ref_m : float, optional
        Default: half the mean geometric chord.
    x_ref_m : float
        Gust reference station [m].
    symmetry : {"symmetric", "antisymmetric", "none"}
        A symmetric gust on a wall-mounted or symmetric half wing is ``"symmetric"``.
    planform : WingPlanform, optional

    Returns
    -------
    GustColumn
    """
    from lft_builders.aero.dlm import dlm_generalised_forces, dlm_pressures
    from lft_builders.aero.dlm_grid import beam_mode_fields, wing_aerogrid

    shapes = getattr(modal_model, "mode_shapes", None) or {}
    pf = planform if planform is not None else shapes.get("planform")
    if pf is None:
        raise KeyError("mode_shapes has no 'planform': pass planform= explicitly")
    if symmetry not in ("symmetric", "antisymmetric", "none"):
        raise ValueError(f"symmetry must be 'symmetric', 'antisymmetric' or 'none', got {symmetry!r}")
    kk = np.atleast_1d(_k(k))
    if b_ref_m is None:
        yy = np.linspace(0.0, float(pf.semi_span_m), 201)
        b_ref = float(0.5 * np.trapezoid(np.asarray(pf.chord(yy)) * np.ones_like(yy), yy)
                      / float(pf.semi_span_m))
    else:
        b_ref = float(b_ref_m)
    grid = wing_aerogrid(pf, n_chord, n_span, mirror=symmetry != "none")
    real = ~grid["is_image"]
    xj = grid["offset_j"][real, 0]
    zl, _ = beam_mode_fields(shapes, grid["offset_l"][real, 0], grid["offset_l"][real, 1],
                             symmetry=symmetry)
    Qg = np.zeros((kk.size, zl.shape[0]), complex)
    for i, kv in enumerate(kk):
        kd = kv / b_ref
        ph = kd * (xj - x_ref_m)
        # w = -(dzdx + i kd z) = exp(-i ph): dzdx = -cos(ph), kd z = sin(ph)
        z = np.sin(ph) / kd if kd > 0 else np.zeros_like(ph)
        dcp = dlm_pressures(grid, z[:, None], -np.cos(ph)[:, None], kv, mach, b_ref_m=b_ref,
                            image=None if symmetry == "none" else symmetry)
        Qg[i] = dlm_generalised_forces(grid, zl, dcp, panels=real)[0, 0, :, 0]
    return GustColumn(kk, Qg, b_ref, x_ref_m, list(modal_model.names), "panelaero DLM gust",
                      {"n_chord": n_chord, "n_span": n_span, "mach": float(mach)})
