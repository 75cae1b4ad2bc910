"""Flutter speed of a design and its analytic sensitivity to the design variables.

At a flutter point the root is ``p = i omega`` and the p-k equation reduces to the complex
eigenvalue condition (Hassig 1971, "An approximate true damping solution of the flutter equation by
determinant iteration"; Rodden & Johnson, MSC Nastran Aeroelastic Analysis User's Guide, 1994)::

    D(omega, V, x) u = 0,   D = -omega^2 M(x) + (1 + i g) K(x) - (rho V^2 / 2) Q(i omega b / V)

two real equations (real and imaginary parts of the eigenvalue ``mu`` of ``D u = mu M u`` nearest
zero) in the two real unknowns (omega, V). With the right / left eigenvectors ``u``, ``w``
(``w^H D = mu w^H M``) the first-order perturbation of ``mu`` is ``w^H dD u / (w^H M u)``
(Lancaster 1964, "On eigenvalues of matrices dependent on a parameter"), so::

    mu_omega d omega + mu_V dV + mu_x dx = 0

gives ``dV/dx`` and ``d omega/dx`` from a 2 x 2 real system. ``D_x = -omega^2 dM/dx + (1 + ig) dK/dx``
comes from the design's exact matrix derivatives, ``D_omega`` and ``D_V`` from the analytic
``dQ/dk`` of the strip aerodynamics.

The flutter speed is the LOWEST neutral point: a k-method scan (``K (1+ig) u = omega^2 [M +
(rho/2)(b/k)^2 Q] u`` on a fixed reduced-frequency grid, branches tracked by MAC) brackets every
crossing of the required damping through the structural damping below ``speed_max_mps``, each is
refined by Newton's method on the equations above, and the lowest is kept (the system is stable at
low speed, so the first neutral point is the flutter onset). No crossing below ``speed_max_mps``:
the speed is reported as ``speed_max_mps`` with a zero gradient (the constraint is inactive).

Examples
--------
>>> from lft_builders.structure.beam import goland_wing
>>> from lft_builders.design.variables import BeamDesign, DesignVariable
>>> d = BeamDesign(goland_wing(n_elements=8), [DesignVariable("ei_scale", 0, 1.0, 2.0, 1.0)],
...                segments=1, n_basis=4)
>>> fc = FlutterConstraint(d, rho_kgm3=1.225, speed_max_mps=250.0)
>>> sol = fc.solve(d.baseline)
>>> 130 < sol.speed_mps < 145, sol.found
(True, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from lft_builders.design.aero import StripAero
from lft_builders.flutter.tracking import match_roots

__all__ = ["FlutterConstraint", "FlutterSolution"]


@dataclass
class FlutterSolution:
    """Flutter point of one design.

    Attributes
    ----------
    speed_mps, frequency_rad : float
        Lowest flutter speed [m/s] and its circular frequency [rad/s] (``speed_max_mps`` and NaN if
        none was found).
    found : bool
        A flutter point below ``speed_max_mps`` was found and converged.
    gradient : (n,) ndarray
        dV_f/dx (zeros when not found).
    frequency_gradient : (n,) ndarray
        d omega_f/dx.
    """

    speed_mps: float
    frequency_rad: float
    found: bool
    gradient: np.ndarray
    frequency_gradient: np.ndarray

    def to_dict(self) -> dict:
        f = self.frequency_rad
        return {"speed_mps": float(self.speed_mps), "frequency_rad": None if not np.isfinite(f) else float(f),
                "found": bool(self.found), "gradient": [float(v) for v in self.gradient]}


class FlutterConstraint:
    """Flutter speed and gradient of a :class:`~lft_builders.design.variables.BeamDesign`.

    Parameters
    ----------
    design : BeamDesign
    rho_kgm3 : float
        Air density [kg/m^3].
    speed_max_mps : float
        Upper end of the search [m/s].
    speed_min_mps : float, optional
        Lower end of the scan (default ``0.1 speed_max_mps``).
    n_k : int
        Reduced-frequency points of the scan.
    n_strips : int
        Strips of the aerodynamic model.
    theodorsen : {"exact", "jones"}
    damping_g : float
        Uniform structural damping g (flutter where the required damping crosses it).
    """

    def __init__(self, design, *, rho_kgm3: float, speed_max_mps: float, speed_min_mps: float | None = None,
                 n_k: int = 50, n_strips: int = 30, theodorsen: str = "exact", damping_g: float = 0.0):
        self.design = design
        self.rho = float(rho_kgm3)
        self.v_max = float(speed_max_mps)
        self.v_min = 0.1 * self.v_max if speed_min_mps is None else float(speed_min_mps)
        if not (self.rho > 0 and 0 < self.v_min < self.v_max):
            raise ValueError(f"need rho_kgm3 > 0 and 0 < speed_min_mps < speed_max_mps, got {rho_kgm3}, "
                             f"{self.v_min}, {speed_max_mps}")
        self.g = float(damping_g)
        self.aero = StripAero(design.basis_shapes(), n_strips=n_strips, theodorsen=theodorsen)
        b = self.aero.b_ref
        om = design.basis_frequencies_rad
        k_lo = 0.5 * om[0] * b / self.v_max
        k_hi = 2.0 * om[-1] * b / self.v_min
        self.k_grid = np.geomspace(k_hi, k_lo, int(n_k))  # descending k = ascending speed
        self.Q_grid = np.stack([self.aero.Q(k) for k in self.k_grid])

    # ------------------------------------------------------------------ scan
    def _scan(self, M, K):
        b, rho = self.aero.b_ref, self.rho
        Kc = (1.0 + 1j * self.g) * K
        prev = None
        V_hist, g_hist, w_hist = [], [], []
        for k, Q in zip(self.k_grid, self.Q_grid):
            A = M + 0.5 * rho * (b / k) ** 2 * Q
            Z, U = sla.eig(A, Kc)  # Z = 1 / omega^2 (1 + i g_req) scaled: K u (1+ig) = omega^2 A u
            if prev is not None:
                order = match_roots(prev[0], prev[1], Z, U, scale=float(np.mean(np.abs(Z))))
                Z, U = Z[order], U[:, order]
            else:
                order = np.argsort(-Z.real)
                Z, U = Z[order], U[:, order]
            prev = (Z, U)
            zr = np.where(Z.real > 0, Z.real, np.nan)
            w = 1.0 / np.sqrt(zr)
            # omega^2 (1 + i g_req) = 1/Z  ->  g_req = Im(1/Z) / Re(1/Z) relative to the structural g
            inv = 1.0 / Z
            g_req = inv.imag / inv.real
            V_hist.append(w * b / k)
            g_hist.append(-g_req)  # sign: positive = unstable (damping needed beyond the structure's)
            w_hist.append(w)
        return np.array(V_hist), np.array(g_hist), np.array(w_hist)

    # ------------------------------------------------------------------ Newton on (omega, V)
    def _eig_near_zero(self, M, K, w, V):
        b, rho = self.aero.b_ref, self.rho
        k = w * b / V
        q = 0.5 * rho * V * V
        Qk = self.aero.Q(k)
        D = -w * w * M + (1.0 + 1j * self.g) * K - q * Qk
        mu, WL, UR = sla.eig(D, M, left=True, right=True)
        j = int(np.argmin(np.abs(mu)))
        u, wl = UR[:, j], WL[:, j]
        den = wl.conj() @ M @ u
        dQ = self.aero.dQ_dk(k)
        Dw = -2 * w * M - q * dQ * (b / V)
        DV = -rho * V * Qk + q * dQ * (w * b / V**2)
        return mu[j], u, wl, den, Dw, DV

    def _newton(self, M, K, w, V, tol=1e-13, max_iter=30):
        for _ in range(max_iter):
            mu, u, wl, den, Dw, DV = self._eig_near_zero(M, K, w, V)
            a = wl.conj() @ Dw @ u / den
            c = wl.conj() @ DV @ u / den
            J = np.array([[a.real, c.real], [a.imag, c.imag]])
            step = np.linalg.solve(J, -np.array([mu.real, mu.imag]))
            w, V = w + step[0], V + step[1]
            if not (np.isfinite(w) and np.isfinite(V) and w > 0 and V > 0):
                return None
            if abs(step[1]) <= tol * V and abs(step[0]) <= tol * w:
                return w, V
        return None

    # ------------------------------------------------------------------ public
    def solve(self, x, *, gradient: bool = True) -> FlutterSolution:
        """Lowest flutter point of design ``x`` below ``speed_max_mps`` (and dV/dx, d omega/dx).

        Parameters
        ----------
        x : (n,) array
            Design vector.
        gradient : bool
            Compute the sensitivities.

        Returns
        -------
        FlutterSolution
        """
        mm = self.design.modal_model(x)
        M, K = mm.M, mm.K
        Vh, gh, wh = self._scan(M, K)
        best = None
        for m in range(Vh.shape[1]):
            for i in range(len(self.k_grid) - 1):
                g0, g1 = gh[i, m], gh[i + 1, m]
                if not (np.isfinite(g0) and np.isfinite(g1)) or not (g0 < 0 <= g1 or g1 < 0 <= g0):
                    continue
                t = g0 / (g0 - g1)
                V0 = Vh[i, m] + t * (Vh[i + 1, m] - Vh[i, m])
                w0 = wh[i, m] + t * (wh[i + 1, m] - wh[i, m])
                if not (self.v_min <= V0 <= 1.05 * self.v_max):
                    continue
                sol = self._newton(M, K, w0, V0)
                if sol is not None and sol[1] <= self.v_max and (best is None or sol[1] < best[1]):
                    best = sol
        n = self.design.n
        if best is None:
            return FlutterSolution(self.v_max, np.nan, False, np.zeros(n), np.zeros(n))
        w, V = float(best[0]), float(best[1])
        if not gradient:
            return FlutterSolution(V, w, True, np.full(n, np.nan), np.full(n, np.nan))
        mu, u, wl, den, Dw, DV = self._eig_near_zero(M, K, w, V)
        a = wl.conj() @ Dw @ u / den
        c = wl.conj() @ DV @ u / den
        J = np.array([[a.real, c.real], [a.imag, c.imag]])
        rhs = []
        for dM, dK in self.design.modal_derivatives(x):
            e = wl.conj() @ (-w * w * dM + (1.0 + 1j * self.g) * dK - mu * dM) @ u / den
            rhs.append([-e.real, -e.imag])
        sens = np.linalg.solve(J, np.array(rhs).T)
        return FlutterSolution(V, w, True, sens[1], sens[0])
