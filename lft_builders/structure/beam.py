"""Cantilever bending-torsion beam wing (finite elements) with point masses and stores.

Geometry (flat wing in the x-y plane): x positive aft, y spanwise from the root (y = 0, clamped) to
the tip, z positive up. The elastic axis is a straight line along y at chord fraction ``f_ea(y)``
from the leading edge, ``x_ea(y) = x_le(y) + f_ea c(y)``; sections are streamwise.

Degrees of freedom per node: plunge ``w`` [m] (elastic axis, up), bending slope ``w' = dw/dy``
[rad] (a roll rotation about +x), twist ``phi`` [rad] (nose up, a rotation about +y). A point at
chordwise ``x`` moves ``z = w - (x - x_ea) phi``.

Elements: Euler-Bernoulli bending with Hermite cubics, St-Venant torsion with linear elements,
consistent mass matrices with the inertial coupling ``-S w phi`` (``S = m (x_cg - x_ea)``, CG aft
of the EA positive), all integrated by 5-point Gauss quadrature so that every property may vary
along the span. The root node is clamped.

Kinetic energy per unit span::

    T = 1/2 [m w'^2 - 2 S w' phi' + I_ea phi'^2]        (dots are time derivatives)

Examples
--------
>>> wing = goland_wing(n_elements=10)
>>> np.round(wing.frequencies_rad(4), 1).tolist()
[48.2, 95.8, 245.4, 349.3]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from lft_builders.modal import ModalModel
from lft_builders.structure.planform import PointMass, WingPlanform

Prop = float | Callable[[np.ndarray], np.ndarray]

__all__ = ["BeamWing", "goland_wing"]

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(5)
_GAUSS_X = 0.5 * (_GAUSS_X + 1.0)  # on [0, 1]
_GAUSS_W = 0.5 * _GAUSS_W


def _prop(name, p, y, allow_zero=False):
    v = p(y) if callable(p) else np.full_like(y, float(p))
    v = np.broadcast_to(np.asarray(v, dtype=float), y.shape)
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name} is NaN or inf somewhere along the span")
    if np.any(v < 0) or (not allow_zero and np.any(v <= 0)):
        op = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be {op} along the span (min {v.min():.4g})")
    return v


def _hermite(xi, L):
    """Hermite cubic values, first and second y-derivatives at xi in [0,1], element length L."""
    N = np.stack([1 - 3 * xi**2 + 2 * xi**3, L * (xi - 2 * xi**2 + xi**3), 3 * xi**2 - 2 * xi**3,
                  L * (-(xi**2) + xi**3)], axis=-1)
    dN = np.stack([(-6 * xi + 6 * xi**2) / L, 1 - 4 * xi + 3 * xi**2, (6 * xi - 6 * xi**2) / L,
                   -2 * xi + 3 * xi**2], axis=-1)
    d2N = np.stack([(-6 + 12 * xi) / L**2, (-4 + 6 * xi) / L, (6 - 12 * xi) / L**2, (-2 + 6 * xi) / L],
                   axis=-1)
    return N, dN, d2N


_BEND = np.array([0, 1, 3, 4])  # local indices of w1, w1', w2, w2'
_TORS = np.array([2, 5])  # phi1, phi2


@dataclass(kw_only=True)
class BeamWing:
    """Cantilever bending-torsion beam wing (clamped at y = 0).

    Parameters
    ----------
    planform : WingPlanform
    mass_per_length_kgpm : float or callable(y_m) -> array
        Mass per unit span m(y) [kg/m].
    pitch_inertia_kgm : float or callable
        Pitch (torsional) mass moment of inertia per unit span ABOUT THE ELASTIC AXIS [kg m^2/m].
    ei_nm2 : float or callable
        Bending stiffness EI(y) [N m^2].
    gj_nm2 : float or callable
        Torsional stiffness GJ(y) [N m^2].
    elastic_axis_chord_fraction : float or callable
        Elastic axis position, fraction of the local chord from the leading edge (default 0.5).
    cg_chord_fraction : float or callable, optional
        Section centre of gravity, fraction of chord from the leading edge (default: on the EA, no
        inertial coupling). ``S(y) = m(y) (f_cg - f_ea) c(y)``.
    point_masses : sequence of PointMass
        Point masses / stores (rigidly attached).
    n_elements : int
        Number of equal finite elements (default 20; 10 already gives the first four Goland
        frequencies within 1 %).
    damping_g : float or array, optional
        Structural damping g passed on to the ModalModel.
    """

    planform: WingPlanform
    mass_per_length_kgpm: Prop
    pitch_inertia_kgm: Prop
    ei_nm2: Prop
    gj_nm2: Prop
    elastic_axis_chord_fraction: Prop = 0.5
    cg_chord_fraction: Prop | None = None
    point_masses: Sequence[PointMass] = field(default_factory=tuple)
    n_elements: int = 20
    damping_g: float | None = None

    def __post_init__(self):
        if not isinstance(self.planform, WingPlanform):
            raise TypeError(f"planform must be a WingPlanform, got {type(self.planform).__name__}")
        if int(self.n_elements) != self.n_elements or int(self.n_elements) < 1:
            raise ValueError(f"n_elements must be a positive integer, got {self.n_elements!r}")
        self.n_elements = int(self.n_elements)
        self.point_masses = tuple(self.point_masses)
        for pm in self.point_masses:
            if not isinstance(pm, PointMass):
                raise TypeError(f"point_masses must hold PointMass objects, got {type(pm).__name__}")
            if pm.y_m > self.planform.semi_span_m * (1 + 1e-12):
                raise ValueError(f"point mass {pm.name!r} at y = {pm.y_m} m is beyond the tip "
                                 f"({self.planform.semi_span_m} m)")
        # validate properties once on a grid
        yy = np.linspace(0.0, self.planform.semi_span_m, 41)
        self._section(yy)

    # ------------------------------------------------------------------ properties along the span
    def _section(self, y):
        m = _prop("mass_per_length_kgpm", self.mass_per_length_kgpm, y)
        Iea = _prop("pitch_inertia_kgm", self.pitch_inertia_kgm, y)
        EI = _prop("ei_nm2", self.ei_nm2, y)
        GJ = _prop("gj_nm2", self.gj_nm2, y)
        fea = _prop("elastic_axis_chord_fraction", self.elastic_axis_chord_fraction, y, allow_zero=True)
        fcg = fea if self.cg_chord_fraction is None else _prop(
            "cg_chord_fraction", self.cg_chord_fraction, y, allow_zero=True)
        S = m * (fcg - fea) * self.planform.chord(y)
        if np.any(Iea - S**2 / m <= 0):
            raise ValueError("pitch_inertia_kgm about the EA must exceed S^2/m = m (x_cg - x_ea)^2 "
                             "(section inertia about its own CG would be negative)")
        return m, Iea, EI, GJ, S

    def x_ea_m(self, y):
        """Elastic-axis x position [m] at stations y."""
        y = np.asarray(y, dtype=float)
        fea = _prop("elastic_axis_chord_fraction", self.elastic_axis_chord_fraction, y, allow_zero=True)
        return self.planform.x_le(y) + fea * self.planform.chord(y)

    @property
    def nodes_m(self) -> np.ndarray:
        return np.linspace(0.0, self.planform.semi_span_m, self.n_elements + 1)

    # ------------------------------------------------------------------ FE assembly
    def fe_matrices(self, *, clamped: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Assembled mass and stiffness on the free DOFs (root clamped).

        DOF order: node 1..n_el, each ``[w (m), w' (rad), phi (rad)]``.

        Parameters
        ----------
        clamped : bool
            ``True`` (default): the root node is clamped (its three DOFs removed). ``False``: the
            unconstrained matrices on all ``3 (n_el + 1)`` DOFs, node 0 first (free-free models).

        Returns
        -------
        M, K : (3 n_el, 3 n_el) arrays (``3 (n_el + 1)`` square when ``clamped=False``)
        """
        ne = self.n_elements
        nd = 3 * (ne + 1)
        M = np.zeros((nd, nd))
        K = np.zeros((nd, nd))
        y = self.nodes_m
        for e in range(ne):
            L = y[e + 1] - y[e]
            yq = y[e] + L * _GAUSS_X
            wq = _GAUSS_W * L
            m, Iea, EI, GJ, S = self._section(yq)
            N, _, d2N = _hermite(_GAUSS_X, L)
            Nt = np.stack([1 - _GAUSS_X, _GAUSS_X], axis=-1)
            dNt = np.array([-1.0, 1.0]) / L
            Me = np.zeros((6, 6))
            Ke = np.zeros((6, 6))
            bb = np.ix_(_BEND, _BEND)
            tt = np.ix_(_TORS, _TORS)
            bt = np.ix_(_BEND, _TORS)
            tb = np.ix_(_TORS, _BEND)
            Me[bb] = np.einsum("q,qi,qj->ij", wq * m, N, N)
            Me[tt] = np.einsum("q,qi,qj->ij", wq * Iea, Nt, Nt)
            Me[bt] = -np.einsum("q,qi,qj->ij", wq * S, N, Nt)
            Me[tb] = Me[bt].T
            Ke[bb] = np.einsum("q,qi,qj->ij", wq * EI, d2N, d2N)
            Ke[tt] = np.sum(wq * GJ) * np.outer(dNt, dNt)
            idx = np.arange(3 * e, 3 * e + 6)
            M[np.ix_(idx, idx)] += Me
            K[np.ix_(idx, idx)] += Ke
        for pm in self.point_masses:
            G, idx = self._point_operator(pm.y_m)
            M[np.ix_(idx, idx)] += G.T @ pm.mass_matrix() @ G
        return (M[3:, 3:], K[3:, 3:]) if clamped else (M, K)

    def _element_of(self, y):
        ne = self.n_elements
        L = self.planform.semi_span_m / ne
        e = np.clip(np.floor(np.asarray(y) / L).astype(int), 0, ne - 1)
        xi = np.asarray(y) / L - e
        return e, xi, L

    def point_operator(self, y_m):
        """Interpolation at one span station: ``[w, w', phi](y) = G @ u[idx]``.

        Parameters
        ----------
        y_m : float
            Span station [m], 0 <= y_m <= semi-span.

        Returns
        -------
        G : (3, 6) ndarray
            Map from the six DOFs of the element containing ``y_m`` to plunge [m], bending slope
            [rad] and twist [rad] there.
        idx : (6,) ndarray of int
            Indices of those DOFs in the FULL DOF vector (node 0, the clamped root, included: subtract
            3 for the free-DOF numbering of :meth:`fe_matrices`).

        Examples
        --------
        >>> wing = goland_wing(n_elements=4)
        >>> G, idx = wing.point_operator(wing.planform.semi_span_m)
        >>> G.shape, idx.tolist()
        ((3, 6), [9, 10, 11, 12, 13, 14])
        """
        y = float(y_m)
        if not np.isfinite(y) or y < -1e-9 * self.planform.semi_span_m or \
                y > self.planform.semi_span_m * (1 + 1e-9):
            raise ValueError(f"y_m must lie in [0, {self.planform.semi_span_m}] m, got {y_m!r}")
        return self._point_operator(y)

    def sample(self, Phi_free, y_m, *, clamped: bool = True):
        """Plunge [m], bending slope [rad] and twist [rad] of free-DOF vectors at span stations.

        Parameters
        ----------
        Phi_free : (3 n_elements, n) array
            Columns in the free-DOF numbering of :meth:`fe_matrices` (``3 (n_elements + 1)`` rows,
            root node included, when ``clamped=False``).
        y_m : (m,) array
            Span stations [m].
        clamped : bool
            Whether ``Phi_free`` is in the clamped numbering (default) or the full one.

        Returns
        -------
        w, dw, phi : (n, m) ndarrays

        Examples
        --------
        >>> wing = goland_wing(n_elements=4)
        >>> w, dw, ph = wing.sample(np.eye(12), [0.0, 6.096])
        >>> w.shape, float(w[9, 1]), float(ph[11, 1])
        ((12, 2), 1.0, 1.0)
        """
        Phi = np.asarray(Phi_free, dtype=float)
        rows = 3 * self.n_elements + (0 if clamped else 3)
        if Phi.ndim != 2 or Phi.shape[0] != rows:
            raise ValueError(f"Phi_free must have {rows} rows (3 DOFs per node), got shape {Phi.shape}")
        return self._sample(Phi, self.planform._y(np.atleast_1d(y_m)), clamped=clamped)

    def _point_operator(self, y):
        """(3, 6) map from element DOFs to ``[w, w', phi]`` at station y, and the DOF indices."""
        e, xi, L = self._element_of(float(y))
        N, dN, _ = _hermite(np.array([xi]), L)
        G = np.zeros((3, 6))
        G[0, _BEND] = N[0]
        G[1, _BEND] = dN[0]
        G[2, _TORS] = [1 - xi, xi]
        return G, np.arange(3 * int(e), 3 * int(e) + 6)

    def _sample(self, Phi_free, y, clamped=True):
        """Plunge, slope and twist of free-DOF vectors (columns) at stations y."""
        full = np.vstack([np.zeros((3, Phi_free.shape[1])), Phi_free]) if clamped else Phi_free
        e, xi, L = self._element_of(y)
        N, dN, _ = _hermite(xi, L)
        base = 3 * e
        w = sum(N[:, i, None] * full[base + j] for i, j in enumerate([0, 1, 3, 4]))
        dw = sum(dN[:, i, None] * full[base + j] for i, j in enumerate([0, 1, 3, 4]))
        ph = (1 - xi)[:, None] * full[base + 2] + xi[:, None] * full[base + 5]
        return w.T, dw.T, ph.T

    # ------------------------------------------------------------------ modes
    def _eig(self):
        M, K = self.fe_matrices()
        lam, V = sla.eigh(K, M)
        return np.clip(lam, 0.0, None), V

    def frequencies_rad(self, n_modes: int | None = None) -> np.ndarray:
        """Coupled natural frequencies [rad/s], ascending (first ``n_modes``, default all)."""
        lam, _ = self._eig()
        w = np.sqrt(lam)
        return w if n_modes is None else w[: int(n_modes)]

    def modal_model(self, n_modes: int = 6, *, normalisation: str = "mass", n_sample_per_element: int = 8):
        """ModalModel of the first ``n_modes`` coupled modes with beam-wing ``mode_shapes``.

        Parameters
        ----------
        n_modes : int
            Number of modes kept (ascending frequency).
        normalisation : {"mass", "unit"}
            ``"mass"`` (default): mass-normalised modes, generalised mass = identity [kg m^2 per
            unit coordinate^2 becomes 1], ``K = diag(omega^2)``. ``"unit"``: each mode scaled so
            that its largest displacement of the leading/trailing edge or elastic axis
            (``max |plunge| + b |twist|``) is 1 m; then ``M`` and ``K`` are diagonal but not unit.
        n_sample_per_element : int
            Mode-shape sampling density (the shapes are the FE interpolation functions, so linear
            interpolation between samples is accurate).

        Returns
        -------
        ModalModel
            ``mode_shapes`` holds ``y_m``, ``plunge_m``, ``twist_rad``, ``slope_rad`` (bending slope
            dw/dy), ``x_ea_m``, ``planform``, ``frequencies_rad``, ``normalisation``. Mode sign:
            the largest-magnitude of (tip plunge, tip twist * semi-chord) is positive.

        Examples
        --------
        >>> mm = goland_wing(n_elements=10).modal_model(n_modes=3)
        >>> np.allclose(mm.M, np.eye(3)), mm.mode_shapes["plunge_m"].shape
        (True, (3, 81))
        """
        lam, V = self._eig()
        n = int(n_modes)
        if not 1 <= n <= lam.size:
            raise ValueError(f"n_modes must be between 1 and {lam.size} (3 x n_elements), got {n_modes}")
        lam, V = lam[:n], V[:, :n]
        ns = int(n_sample_per_element)
        y = np.linspace(0.0, self.planform.semi_span_m, self.n_elements * ns + 1)
        w, dw, ph = self._sample(V, y)
        b = self.planform.semi_chord(y)
        tip = np.where(np.abs(w[:, -1]) >= np.abs(ph[:, -1] * b[-1]), w[:, -1], ph[:, -1] * b[-1])
        sgn = np.where(tip < 0, -1.0, 1.0)
        if normalisation == "mass":
            scale = sgn
        elif normalisation == "unit":
            scale = sgn / np.max(np.abs(w) + b * np.abs(ph), axis=1)
        else:
            raise ValueError(f"normalisation must be 'mass' or 'unit', got {normalisation!r}")
        V = V * scale
        w, dw, ph = w * scale[:, None], dw * scale[:, None], ph * scale[:, None]
        M, K = self.fe_matrices()
        Mg = V.T @ M @ V
        Kg = V.T @ K @ V
        Mg = np.diag(np.diag(Mg)) if normalisation == "unit" else np.eye(n)
        Kg = np.diag(np.diag(Kg)) if normalisation == "unit" else np.diag(lam)
        shapes = {
            "y_m": y, "plunge_m": w, "twist_rad": ph, "slope_rad": dw, "x_ea_m": self.x_ea_m(y),
            "planform": self.planform, "frequencies_rad": np.sqrt(lam), "normalisation": normalisation,
            "fe_vectors": V,
        }
        return ModalModel(Mg, Kg, damping_g=self.damping_g, names=[f"mode {i + 1}" for i in range(n)],
                          mode_shapes=shapes)

    def plot_modes(self, n_modes: int = 4, ax=None):
        """Plot plunge [m] and twist x semi-chord [m] of the first mass-normalised modes vs span.

        Returns the matplotlib Axes (two curves per mode: plunge solid, twist dashed).
        """
        import matplotlib.pyplot as plt

        mm = self.modal_model(n_modes)
        sh = mm.mode_shapes
        if ax is None:
            _, ax = plt.subplots()
        b = self.planform.semi_chord(sh["y_m"])
        for i, w in enumerate(sh["frequencies_rad"]):
            (line,) = ax.plot(sh["y_m"], sh["plunge_m"][i], label=f"mode {i + 1}: {w:.1f} rad/s")
            ax.plot(sh["y_m"], b * sh["twist_rad"][i], "--", color=line.get_color())
        ax.set_xlabel("span y [m]")
        ax.set_ylabel("plunge (solid), b x twist (dashed) [m]")
        ax.legend()
        return ax

    def to_dict(self) -> dict:
        def ser(p):
            return "callable" if callable(p) else float(p)
        return {
            "planform": self.planform.to_dict(),
            "mass_per_length_kgpm": ser(self.mass_per_length_kgpm),
            "pitch_inertia_kgm": ser(self.pitch_inertia_kgm), "ei_nm2": ser(self.ei_nm2),
            "gj_nm2": ser(self.gj_nm2),
            "elastic_axis_chord_fraction": ser(self.elastic_axis_chord_fraction),
            "cg_chord_fraction": None if self.cg_chord_fraction is None else ser(self.cg_chord_fraction),
            "point_masses": [p.to_dict() for p in self.point_masses], "n_elements": self.n_elements,
        }


def goland_wing(n_elements: int = 20, *, point_masses: Sequence[PointMass] = (), **overrides) -> BeamWing:
    """The Goland wing (clean cantilever) as a :class:`BeamWing`.

    Data (Goland 1945): semi-span 6.096 m, chord 1.8288 m, elastic axis 33 %
    chord, CG 43 % chord, 35.71 kg/m, pitch inertia 8.64 kg m^2/m about the EA, EI 9.77e6 N m^2,
    GJ 0.987581e6 N m^2. Keywords override any BeamWing field.

    Goland, M., "The Flutter of a Uniform Cantilever Wing", Journal of Applied Mechanics 12 (1945).

    Parameters
    ----------
    n_elements : int
        Number of equal beam finite elements along the span (default 20).
    point_masses : sequence of PointMass
        Stores or tip masses added to the clean wing (default none).
    **overrides
        Any other :class:`BeamWing` field (e.g. ``ei_nm2``, ``damping_g``, ``planform``), replacing
        the Goland value.

    Returns
    -------
    BeamWing

    Examples
    --------
    >>> w = goland_wing()
    >>> w.planform.semi_span_m, w.n_elements
    (6.096, 20)
    """
    p = dict(
        planform=WingPlanform(6.096, 1.8288), mass_per_length_kgpm=35.71, pitch_inertia_kgm=8.64,
        ei_nm2=9.77e6, gj_nm2=0.987581e6, elastic_axis_chord_fraction=0.33, cg_chord_fraction=0.43,
        point_masses=point_masses, n_elements=n_elements,
    )
    p.update(overrides)
    return BeamWing(**p)
