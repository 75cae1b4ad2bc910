"""Theodorsen strip aerodynamics on a fixed modal basis, with the analytic derivative dQ/dk.

The generalised aerodynamic matrix of a beam wing's modes by strip theory (Theodorsen 1935, "General
theory of aerodynamic instability and the mechanism of flutter", NACA Report 496) is::

    Q(k) = sum_j dy_j Phi_j^T Q_section(k b_j / b_ref; a_j, b_j) Phi_j

(the same sum as :func:`lft_builders.aero.theodorsen.strip_theory_gaf`, here sampled exactly at the
strip mid-points). Its derivative in k is exact: ``dC/dk`` from the Hankel-function identities
``H0' = -H1``, ``H1' = H0 - H1/k`` (or the closed form of R.T. Jones' two-lag approximation), the
rest is polynomial in ``ik``. Flutter-speed sensitivities need ``dQ/dk`` (the flutter frequency and
speed move together with the design).

Examples
--------
>>> from lft_builders.structure.beam import goland_wing
>>> mm = goland_wing(n_elements=8).modal_model(n_modes=2)
>>> aero = StripAero(mm.mode_shapes, n_strips=20)
>>> aero.Q(0.3).shape
(2, 2)
"""

from __future__ import annotations

import numpy as np

from lft_builders.aero.table import GAFTable
from lft_builders.aero.theodorsen import prandtl_glauert_factor, section_gaf, theodorsen_c

__all__ = ["StripAero", "theodorsen_c_derivative"]


def theodorsen_c_derivative(k, method: str = "exact"):
    """dC/dk of Theodorsen's function (``method`` "exact" or "jones"), k > 0 for "exact".

    Parameters
    ----------
    k : float or array
        Reduced frequency (> 0 for the exact function).
    method : {"exact", "jones"}

    Returns
    -------
    complex or complex ndarray

    Examples
    --------
    >>> d = theodorsen_c_derivative(0.5)
    >>> fd = (theodorsen_c(0.5 + 1e-6) - theodorsen_c(0.5 - 1e-6)) / 2e-6
    >>> bool(abs(d - fd) < 1e-6)
    True
    """
    kk = np.asarray(k, dtype=float)
    if method == "jones":
        s = 1j * kk
        return -0.165 * 0.0455j / (s + 0.0455) ** 2 - 0.335 * 0.3j / (s + 0.3) ** 2
    if method != "exact":
        raise ValueError(f"analytic dC/dk is available for 'exact' and 'jones', got {method!r}")
    if np.any(kk <= 0):
        raise ValueError("dC/dk of the exact Theodorsen function needs k > 0")
    from scipy.special import hankel2

    h0, h1 = hankel2(0, kk), hankel2(1, kk)
    dh1 = h0 - h1 / kk
    den = h1 + 1j * h0
    dden = dh1 - 1j * h1
    return (dh1 * den - h1 * dden) / den**2


class StripAero:
    """Strip-theory Q(k) and dQ/dk on fixed mode shapes.

    Parameters
    ----------
    shapes : dict
        Beam-wing mode shapes (``y_m``, ``plunge_m``, ``twist_rad``, ``x_ea_m``, ``planform``), e.g.
        :meth:`lft_builders.design.variables.BeamDesign.basis_shapes`.
    n_strips : int
        Number of equal streamwise strips.
    theodorsen : {"exact", "jones"}
    mach : float, optional
        Prandtl-Glauert factor on the circulatory part.
    b_ref_m : float, optional
        Reference semi-chord (default the area-mean semi-chord).
    """

    def __init__(self, shapes: dict, *, n_strips: int = 30, theodorsen: str = "exact",
                 mach: float | None = None, b_ref_m: float | None = None):
        missing = [k for k in ("y_m", "plunge_m", "twist_rad", "x_ea_m", "planform") if k not in shapes]
        if missing:
            raise KeyError(f"StripAero needs beam-wing mode shapes; missing {missing}")
        if theodorsen not in ("exact", "jones"):
            raise ValueError(f"theodorsen must be 'exact' or 'jones', got {theodorsen!r}")
        if int(n_strips) < 1:
            raise ValueError(f"n_strips must be >= 1, got {n_strips}")
        pf = shapes["planform"]
        y = np.asarray(shapes["y_m"], float)
        P = np.atleast_2d(shapes["plunge_m"])
        T = np.atleast_2d(shapes["twist_rad"])
        edges = np.linspace(y[0], y[-1], int(n_strips) + 1)
        ym = 0.5 * (edges[1:] + edges[:-1])
        self.dy = np.diff(edges)
        self.b = pf.semi_chord(ym)
        self.a = (np.interp(ym, y, shapes["x_ea_m"]) - (pf.x_le(ym) + self.b)) / self.b
        self.Phi = np.stack([np.stack([-np.interp(ym, y, p) for p in P]),
                             np.stack([np.interp(ym, y, t) for t in T])], axis=1)  # (n, 2, ns)
        self.b_ref = float(pf.area_m2() / (2 * pf.semi_span_m)) if b_ref_m is None else float(b_ref_m)
        self.theodorsen, self.mach = theodorsen, mach
        self.n_modes = P.shape[0]

    def _sum(self, blocks):
        return np.einsum("j,iaj,jab,kbj->ik", self.dy, self.Phi, blocks, self.Phi)

    def Q(self, k: float) -> np.ndarray:
        """Q(ik) (n, n), per unit dynamic pressure (the sum of :func:`section_gaf` blocks, vectorised)."""
        r = self.b / self.b_ref
        kl = float(k) * r
        C = np.asarray(theodorsen_c(kl, self.theodorsen)) * prandtl_glauert_factor(self.mach)
        a, b = self.a, self.b
        ik, wa = 1j * kl, 1.0 + (0.5 - a) * 1j * kl
        blk = np.zeros((b.size, 2, 2), dtype=complex)
        blk[:, 0, 0] = -4 * np.pi * C * ik + 2 * np.pi * kl**2
        blk[:, 0, 1] = -4 * np.pi * b * C * wa - 2 * np.pi * b * (ik + a * kl**2)
        blk[:, 1, 0] = 4 * np.pi * b * (a + 0.5) * C * ik - 2 * np.pi * b * a * kl**2
        blk[:, 1, 1] = 4 * np.pi * b**2 * (a + 0.5) * C * wa + 2 * np.pi * b**2 * (
            (0.125 + a * a) * kl**2 - (0.5 - a) * ik)
        return self._sum(blk)

    def Q_reference(self, k: float) -> np.ndarray:
        """Q(ik) summed from :func:`section_gaf` strip by strip (slow; a check of :meth:`Q`)."""
        r = self.b / self.b_ref
        blocks = np.stack([section_gaf(float(k) * r[j], self.a[j], self.b[j], theodorsen=self.theodorsen,
                                       mach=self.mach) for j in range(self.b.size)])
        return self._sum(blocks)

    def dQ_dk(self, k: float) -> np.ndarray:
        """Analytic dQ/dk (n, n)."""
        r = self.b / self.b_ref
        kl = float(k) * r
        C = np.asarray(theodorsen_c(kl, self.theodorsen)) * prandtl_glauert_factor(self.mach)
        dC = np.asarray(theodorsen_c_derivative(kl, self.theodorsen)) * prandtl_glauert_factor(self.mach)
        a, b = self.a, self.b
        ik, wa = 1j * kl, 1.0 + (0.5 - a) * 1j * kl
        dwh, dwa = 1j, (0.5 - a) * 1j
        blk = np.zeros((b.size, 2, 2), dtype=complex)
        blk[:, 0, 0] = -4 * np.pi * (dC * ik + C * dwh) + 4 * np.pi * kl
        blk[:, 0, 1] = -4 * np.pi * b * (dC * wa + C * dwa) - 2 * np.pi * b * (1j + 2 * a * kl)
        blk[:, 1, 0] = 4 * np.pi * b * (a + 0.5) * (dC * ik + C * dwh) - 4 * np.pi * b * a * kl
        blk[:, 1, 1] = (4 * np.pi * b**2 * (a + 0.5) * (dC * wa + C * dwa)
                        + 2 * np.pi * b**2 * (2 * (0.125 + a * a) * kl - (0.5 - a) * 1j))
        return self._sum(blk * r[:, None, None])

    def table(self, k) -> GAFTable:
        """GAFTable on the reduced frequencies ``k``."""
        k = np.asarray(k, dtype=float)
        return GAFTable(k, np.stack([self.Q(kk) for kk in k]), self.b_ref, self.mach,
                        source=f"theodorsen strip ({self.theodorsen}, {self.b.size} strips, fixed basis)")
