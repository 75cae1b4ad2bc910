"""Unsteady aerodynamics of the heavy-store wing surrogate: DLM (panelaero) or strip theory.

The planform and the beam's finite-element basis do not depend on the fuel, so the generalised
aerodynamic forces are computed once on the beam's free degrees of freedom (each DOF's
Hermite/linear shape function is a "mode": ``Q_dof``, 3 per node) and projected on the modes of any
fuel state, ``Q = Phi_b^T Q_dof Phi_b`` with ``Phi_b`` the beam part of the FE eigenvectors. The
projection is exact (the GAFs are bilinear in the mode shapes). The tank carries no aerodynamic
panels (its own lift and side force are neglected); its pylon DOFs get aerodynamic forces only
through the wing motion they induce.

The incidence each DOF shape presents to the lattice is the swept beam's streamwise angle,
``twist - washout_factor * tan(L_ea) * bending slope`` (:func:`~lft_builders.cases.heavy_store.params.
elastic_axis_sweep_tan`; upward bending of a swept-back wing washes the tip out), the same as in
the modes' ``mode_shapes["twist_rad"]``, so a direct DLM run on a model's modes equals the projection.

Default table: Mach 0.4-0.9 (step 0.1, the paper's fitting range), 14 reduced frequencies
``k = omega b_ref / V`` from 0 to 1 with ``b_ref`` = half the mean geometric chord (1.125 m), 6 x 14
doublet-lattice boxes on the half wing with the antisymmetric image (the heavy-store paper uses antisymmetric
modes), Theodorsen strip theory with a Prandtl-Glauert correction as the fallback.
"""

from __future__ import annotations

import functools
import time
import warnings

import numpy as np

from lft_builders.aero.table import GAFTable
from lft_builders.cases.heavy_store.model import HeavyStoreWing
from lft_builders.cases.heavy_store.params import HeavyStoreParameters, build_wing, check_params, elastic_axis_sweep_tan
from lft_builders.modal import ModalModel

__all__ = ["DEFAULT_MACHS", "DEFAULT_K", "AERO_SOURCES", "heavy_store_dof_gaf", "heavy_store_gaf",
           "project_gaf", "resolve_aero_source"]

DEFAULT_MACHS = (0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
"""Mach numbers of the default table (the heavy-store paper fits its LFT over Mach 0.4-0.9)."""

DEFAULT_K = (0.0, 0.02, 0.05, 0.08, 0.11, 0.14, 0.17, 0.2, 0.25, 0.3, 0.4, 0.5, 0.7, 1.0)
"""Reduced frequencies ``omega b_ref / V`` of the default table (flutter near k = 0.1-0.25)."""

AERO_SOURCES = ("dlm", "strip", "auto")


def resolve_aero_source(aero: str) -> tuple[str, str | None]:
    """The aerodynamic method ``aero`` stands for here, and why it differs from the request.

    ``"auto"`` is the doublet lattice when panelaero imports, else Theodorsen strip theory: that
    fallback issues an :class:`~lft_builders.aero.dlm.AeroFallbackWarning` naming the real reason
    (not installed, or the import error of a broken install) every time it is taken.

    Parameters
    ----------
    aero : {"dlm", "strip", "auto"}
        The method asked for.

    Returns
    -------
    (str, str or None)
        ``"dlm"`` or ``"strip"``, and the fallback reason (None: the method asked for).

    Examples
    --------
    >>> resolve_aero_source("strip")
    ('strip', None)
    """
    if not isinstance(aero, str) or aero.lower() not in AERO_SOURCES:
        raise ValueError(f"unknown aero source {aero!r}; choose one of {AERO_SOURCES}")
    aero = aero.lower()
    if aero != "auto":
        return aero, None
    from lft_builders.aero.dlm import AeroFallbackWarning, dlm_unavailable

    why = dlm_unavailable()
    if why is None:
        return "dlm", None
    note = (f"aero = 'auto': the doublet lattice is unavailable ({why}); Theodorsen strip theory is used "
            "instead and its flutter numbers differ from the DLM's")
    warnings.warn(note, AeroFallbackWarning, stacklevel=2)
    return "strip", note


def _dof_modal(params: HeavyStoreParameters, n_elements: int, n_sample_per_element: int = 8) -> ModalModel:
    """Pseudo modal model whose 'modes' are the beam's free FE DOFs (unit vectors)."""
    wing = build_wing(params, n_elements, 0.0)
    nb = 3 * n_elements
    y = np.linspace(0.0, params.semi_span_m, n_elements * n_sample_per_element + 1)
    w, dw, ph = wing.sample(np.eye(nb), y)
    # streamwise angle of the swept beam: twist minus the bending-slope washout, phi - tan(L_ea) w'
    ph_aero = ph - params.washout_factor * elastic_axis_sweep_tan(params) * dw
    shapes = {"y_m": y, "plunge_m": w, "twist_rad": ph_aero, "slope_rad": dw, "x_ea_m": wing.x_ea_m(y),
              "planform": params.planform(), "structural_twist_rad": ph}
    return ModalModel(np.eye(nb), np.eye(nb), names=[f"dof {i}" for i in range(nb)], mode_shapes=shapes)


def _b_ref(params: HeavyStoreParameters) -> float:
    return 0.5 * params.planform().area_m2() / params.semi_span_m


def _geometry_key(params: HeavyStoreParameters) -> tuple:
    """The parameters the DOF-basis GAFs depend on (planform and elastic axis only)."""
    return (params.semi_span_m, params.root_chord_m, params.tip_chord_m, params.sweep_le_deg,
            params.elastic_axis_fraction, params.washout_factor)


@functools.lru_cache(maxsize=8)
def _dof_gaf_cached(geometry, n_elements, mach, k, aero, n_chord, n_span, symmetry, n_strips):
    s, cr, ct, sw, fea, wo = geometry
    params = HeavyStoreParameters(semi_span_m=s, root_chord_m=cr, tip_chord_m=ct, sweep_le_deg=sw,
                                  elastic_axis_fraction=fea, washout_factor=wo)
    mm = _dof_modal(params, n_elements)
    b = _b_ref(params)
    t0 = time.perf_counter()
    if aero == "dlm":
        from lft_builders.aero.dlm import dlm_gaf_table

        tab = dlm_gaf_table(mm, np.array(k), np.array(mach), n_chord=n_chord, n_span=n_span, b_ref_m=b,
                            symmetry=symmetry)
    else:
        from lft_builders.aero.theodorsen import strip_theory_gaf

        Q = np.stack([strip_theory_gaf(mm, np.array(k), mach=m, n_strips=n_strips, b_ref_m=b).Q[0]
                      for m in mach])
        tab = GAFTable(np.array(k), Q, b, np.array(mach), names=mm.names,
                       source=f"theodorsen strip (exact C(k), Prandtl-Glauert, {n_strips} strips)")
    tab.meta["time_total_s"] = time.perf_counter() - t0
    return tab


def heavy_store_dof_gaf(params: HeavyStoreParameters | None = None, *, n_elements: int = 12,
                        mach=DEFAULT_MACHS, k=DEFAULT_K, aero: str = "auto", n_chord: int = 6,
                        n_span: int = 14, symmetry: str = "antisymmetric", n_strips: int = 40) -> GAFTable:
    """GAF table of the wing on the beam's free FE DOFs (3 per node, ``[w, w', phi]``), fuel-independent.

    Parameters
    ----------
    params : HeavyStoreParameters, optional
        Only the planform and the elastic axis matter here.
    n_elements : int
        Must equal the structural model's ``n_elements``.
    mach, k : sequences
        Mach numbers (strictly increasing, < 1) and reduced frequencies ``omega b_ref / V``
        (strictly increasing, >= 0), ``b_ref`` = half the mean geometric chord.
    aero : {"dlm", "strip", "auto"}
        Doublet lattice through panelaero, Theodorsen strip theory (exact C(k), Prandtl-Glauert on
        the circulatory part, no sweep or tip correction), or DLM when panelaero is installed.
    n_chord, n_span : int
        DLM boxes on the half wing.
    symmetry : {"antisymmetric", "symmetric", "none"}
        Image of the half wing (DLM only; the heavy-store paper's modes are antisymmetric).
    n_strips : int
        Strip-theory strips.

    Returns
    -------
    GAFTable
        ``(n_mach, n_k, 3 n_elements, 3 n_elements)``. Results are cached in memory per argument set
        (a copy is returned).

    Raises
    ------
    ValueError
        Unknown ``aero`` source or bad grid / Mach / k arguments.
    ImportError
        ``aero="dlm"`` without panelaero.
    """
    params = check_params(params)
    src, _ = resolve_aero_source(aero)
    key_mach = tuple(float(m) for m in np.atleast_1d(mach))
    key_k = tuple(float(x) for x in np.atleast_1d(k))
    t = _dof_gaf_cached(_geometry_key(params), int(n_elements), key_mach, key_k, src, int(n_chord),
                        int(n_span),
                        str(symmetry), int(n_strips))
    return GAFTable(t.k.copy(), t.Q.copy(), t.b_ref, t.mach.copy(), names=list(t.names), source=t.source,
                    meta=dict(t.meta))


def project_gaf(dof_table: GAFTable, model: HeavyStoreWing) -> GAFTable:
    """Project a DOF-basis GAF table on a heavy-store model's modes: ``Phi_b^T Q_dof Phi_b``.

    Parameters
    ----------
    dof_table : GAFTable
        ``(n_mach, n_k, n_b, n_b)`` table in the beam's finite-element DOFs (from
        :func:`heavy_store_dof_gaf`); ``n_b`` must equal ``model.n_beam_dofs``.
    model : HeavyStoreWing
        Model whose mode vectors (beam rows ``Phi_b``, ``(n_b, n_modes)``) are used; the store
        DOFs carry no aerodynamic force.

    Returns
    -------
    GAFTable
        ``(n_mach, n_k, n_modes, n_modes)`` with the model's mode names.
    """
    if not isinstance(model, HeavyStoreWing):
        raise TypeError(f"model must be a HeavyStoreWing, got {type(model).__name__}")
    nb = model.n_beam_dofs
    if dof_table.n_modes != nb:
        raise ValueError(f"DOF table has {dof_table.n_modes} DOFs but the model's beam has {nb} "
                         "(use the same n_elements)")
    Phi = model.mode_vectors[:nb]
    Q = np.einsum("ia,mkij,jb->mkab", Phi, dof_table.Q, Phi)
    return GAFTable(dof_table.k.copy(), Q, dof_table.b_ref, dof_table.mach.copy(),
                    names=list(model.modal.names), source=dof_table.source + " (projected on modes)",
                    meta=dict(dof_table.meta))


def heavy_store_gaf(model: HeavyStoreWing | None = None, *, mach=DEFAULT_MACHS, k=DEFAULT_K,
                    aero: str = "auto", n_chord: int = 6, n_span: int = 14,
                    symmetry: str = "antisymmetric", n_strips: int = 40) -> GAFTable:
    """Generalised aerodynamic forces of the heavy-store wing's modes over Mach 0.4-0.9.

    Parameters
    ----------
    model : HeavyStoreWing, optional
        Default: the nominal state ``heavy_store_wing()``.
    mach, k, aero, n_chord, n_span, symmetry, n_strips
        See :func:`heavy_store_dof_gaf`.

    Returns
    -------
    GAFTable
        ``(n_mach, n_k, n_modes, n_modes)`` for ``model.modal`` (force per unit dynamic pressure,
        ``q Q(ik) eta``), ``b_ref`` = 1.125 m for the default planform.

    Examples
    --------
    >>> from lft_builders.cases.heavy_store.model import heavy_store_wing
    >>> t = heavy_store_gaf(heavy_store_wing(n_modes=2), aero="strip", k=[0.0, 0.1], mach=[0.5, 0.7])
    >>> t.Q.shape, round(t.b_ref, 4)
    ((2, 2, 2, 2), 1.125)
    """
    from lft_builders.cases.heavy_store.model import heavy_store_wing

    if model is None:
        model = heavy_store_wing()
    if not isinstance(model, HeavyStoreWing):
        raise TypeError(f"model must be a HeavyStoreWing (from heavy_store_wing), got {type(model).__name__}")
    dof = heavy_store_dof_gaf(model.params, n_elements=model.wing.n_elements, mach=mach, k=k, aero=aero,
                              n_chord=n_chord, n_span=n_span, symmetry=symmetry, n_strips=n_strips)
    return project_gaf(dof, model)
