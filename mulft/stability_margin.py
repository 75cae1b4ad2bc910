"""The result of a robust stability analysis (:class:`StabilityMargin`) and the pieces shared by
:func:`mulft.robust_stability` and :func:`mulft.worst_case_margin`: the verification of a
destabilising perturbation by an eigenvalue solve, the nominally unstable case and the certified
skewed lower bound (Sideris & Sanchez Pena (1989); Young, Newlin & Doyle (1995) D-G scalings).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from mulft.plant import Plant, closed_loop_a, plant_blocks
from mulft.real.enclosures import stability_verdict
from mulft.real.skewed import certified_skewed_margin, scaled_names
from mulft.serialize import json_float

__all__ = ["StabilityMargin", "verify_destabilizing", "is_stable", "balanced_states", "physical_values",
           "delta_values", "unstable_margin", "skewed_lower"]


@dataclass
class StabilityMargin:
    """Bounds on a (possibly skewed) robust stability margin, normalised units.

    Attributes
    ----------
    lower, upper : float
        ``lower <= margin <= upper``. For :func:`worst_case_margin` the margin is the scale of
        the ``scaled`` blocks.
    critical_frequency : float
        rad/s of the destabilising pole (``0`` divergence, ``inf`` ill-posed at infinite
        frequency, ``nan`` when none was found).
    destabilizing : dict
        Normalised value per block (float for real blocks, complex / matrix otherwise) of the
        perturbation behind ``upper``; empty when none was found.
    destabilizing_physical : dict
        The same for blocks that are :class:`mulft.Parameter` s of the model, in physical units.
    verified : bool
        The model evaluated at ``destabilizing`` has a pole on (or across) the imaginary axis.
    certified : bool
        ``lower`` holds on the whole frequency axis (intervals covered, or exact crossing).
    nominally_stable : bool
    method : str
    poles : ndarray
        Closed-loop poles at ``destabilizing``.
    sweep : MuSweep or None
    certificate : AxisCertificate, SkewedCertificate or None
        Interval cover of the mu sweep, or the skewed D-G certificate (real structures).
    search : CrossingResult / RaySearchResult or None
    scaled : list of str or None
        Scaled blocks (skewed margin).
    message : str
    timings : dict
    """

    lower: float
    upper: float
    critical_frequency: float = np.nan
    destabilizing: dict = field(default_factory=dict)
    destabilizing_physical: dict = field(default_factory=dict)
    verified: bool = False
    certified: bool = False
    nominally_stable: bool = True
    method: str = ""
    poles: np.ndarray = field(default_factory=lambda: np.zeros(0, complex))
    sweep: object = None
    certificate: object = None
    search: object = None
    scaled: list | None = None
    message: str = ""
    timings: dict = field(default_factory=dict)

    @property
    def gap(self) -> float:
        """``upper / lower - 1`` (inf when lower is 0)."""
        return self.upper / self.lower - 1 if self.lower > 0 else np.inf

    @property
    def peak_mu(self) -> tuple[float, float]:
        """``(upper, lower)`` bounds on ``sup_w mu`` (= ``1/lower, 1/upper``)."""
        inv = lambda x: 1 / x if x > 0 else np.inf  # noqa: E731
        return inv(self.lower), inv(self.upper)

    def to_dict(self) -> dict:
        def val(v):
            v = np.asarray(v)
            if v.ndim == 0:
                return float(v.real) if not np.iscomplexobj(v) or v.imag == 0 else \
                    {"real": float(v.real), "imag": float(v.imag)}
            return {"real": v.real.tolist(), "imag": v.imag.tolist()}

        return {
            "lower": json_float(self.lower),
            "upper": json_float(self.upper),
            "gap": json_float(self.gap),
            "critical_frequency_rad_s": json_float(self.critical_frequency),
            "destabilizing": {k: val(v) for k, v in self.destabilizing.items()},
            "destabilizing_physical": {k: float(v) for k, v in self.destabilizing_physical.items()},
            "verified": bool(self.verified),
            "certified": bool(self.certified),
            "nominally_stable": bool(self.nominally_stable),
            "method": self.method,
            "poles": [[float(p.real), float(p.imag)] for p in np.asarray(self.poles)],
            "scaled": self.scaled,
            "message": self.message,
            "timings_s": {k: float(v) for k, v in self.timings.items()},
            "sweep": None if self.sweep is None else self.sweep.to_dict(),
            "certificate": None if self.certificate is None else self.certificate.to_dict(),
            "search": None if self.search is None else self.search.to_dict(),
        }

    def plot(self, ax=None):
        """mu bounds vs frequency with the margin levels ``1/lower`` and ``1/upper``."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots()
        if self.sweep is not None:
            self.sweep.plot(ax=ax)
        for v, ls, lab in ((self.lower, ":", "1 / margin lower bound"),
                           (self.upper, "-.", "1 / margin upper bound")):
            if 0 < v < np.inf:
                ax.axhline(1 / v, ls=ls, color="k", lw=0.8, label=lab)
        if np.isfinite(self.critical_frequency) and self.critical_frequency > 0:
            ax.axvline(self.critical_frequency, color="r", lw=0.8, label="critical frequency")
        ax.set_xlabel("frequency (rad/s)")
        ax.set_ylabel("mu")
        ax.set_title(f"margin in [{self.lower:.4g}, {self.upper:.4g}]")
        ax.legend()
        return ax


def is_stable(ev, a):
    """True when ``a`` is *proven* stable (scale-free: balanced realisation, verified eigenvalue
    discs, Lyapunov fallback; :func:`mulft.real.enclosures.stability_verdict`). Undecided counts
    as not stable; :func:`unstable_margin` then reports "not certified" instead of margin 0.

    Parameters
    ----------
    ev : ndarray
        Eigenvalues of ``a`` (kept for the call signature; the test recomputes them balanced).
    a : ndarray
        The state matrix.
    """
    return stability_verdict(a)[0] is True


def balanced_states(plant):
    """The plant after an exact power-of-two state similarity balancing ``[[A, Bw], [Cz, Dzw]]``.

    States only: the loop channels, hence Delta, stay as given; margins, frequencies and
    destabilising perturbations are unchanged, frequency responses and eigenvalues become
    independent of the state scaling.

    Parameters
    ----------
    plant : Plant

    Returns
    -------
    Plant
    """
    a, b_w, c_z, d_zw, st = plant
    if a.shape[0] == 0 or np.iscomplexobj(a):
        return plant
    nx = a.shape[0]
    _, (s, _) = sla.matrix_balance(np.block([[a, b_w], [c_z, d_zw]]), permute=False, separate=True)
    sx = s[:nx]
    return Plant(a * sx[None, :] / sx[:, None], b_w / sx[:, None], c_z * sx[None, :], d_zw, st)


def verify_destabilizing(sys, values, *, rtol=1e-6):
    """Check that the model at normalised ``values`` has a pole on or across the imaginary axis.

    Parameters
    ----------
    sys : UncertainStateSpace, Plant or (A, Bw, Cz, Dzw, structure)
        The model.
    values : dict
        Block names to normalised values (scalars for scalar blocks, matrices for full blocks);
        missing blocks are 0.
    rtol : float
        Relative distance to the axis (``|Re lambda| / |lambda|``) that counts as on it.

    Returns ``(verified, poles)``.
    """
    a, b_w, c_z, d_zw, st = plant_blocks(sys)
    try:
        acl = closed_loop_a(a, b_w, c_z, d_zw, st.delta(values, default=0))
    except ValueError:
        return True, np.full(a.shape[0], np.inf + 0j)  # ill-posed: poles through infinity
    ev = np.linalg.eigvals(acl)
    # the size of the data, not of acl alone: a pole pair through the origin makes acl ~ 0
    scale = max(np.linalg.norm(acl, 1), np.linalg.norm(a, 1), 1e-300)
    rel = np.abs(ev.real) / np.maximum(np.abs(ev), 1e-6 * scale)
    ok = bool(np.min(rel) <= rtol or np.any(ev.real > 0)) if ev.size else False
    return ok, ev


def physical_values(sys, values):
    """Physical values of the real blocks in ``values`` that have a :class:`mulft.Parameter`.

    Parameters
    ----------
    sys : object
        The model (its ``parameters`` attribute, when present, maps names to Parameters).
    values : dict
        Normalised block values.
    """
    params = getattr(sys, "parameters", None)
    out = {}
    if not params:
        return out
    for name, v in values.items():
        p = params.get(name) if hasattr(params, "get") else None
        if p is not None and np.ndim(v) == 0 and np.isreal(v):
            try:
                out[name] = float(p.physical(float(np.real(v))))
            except Exception:  # noqa: BLE001 - physical values are a convenience
                pass
    return out


def delta_values(st, delta, scale=1.0):
    """``{block name: value * scale}`` from a full Delta matrix (real blocks as floats).

    Parameters
    ----------
    st : BlockStructure
        The structure of ``delta``.
    delta : ndarray
        A block-diagonal Delta.
    scale : float
        Factor applied to every value.
    """
    out = {}
    for b, blk in zip(st.blocks, st.split(delta)):
        v = blk[0, 0] if b.is_scalar else blk
        if b.is_real:
            v = float(np.real(v))
        out[b.name] = v * scale
    return out


def unstable_margin(a, st, t0):
    """The margin-0 :class:`StabilityMargin` of a nominally unstable ``a``.

    Parameters
    ----------
    a : ndarray
        The nominal state matrix.
    st : BlockStructure
        The structure.
    t0 : float
        ``time.perf_counter()`` at the start of the analysis.
    """
    ev = np.linalg.eigvals(a)
    i = int(np.argmax(ev.real))
    if stability_verdict(a)[0] is None:
        return StabilityMargin(
            0.0, np.inf, np.nan, {}, {}, False, False, False, "nominal", ev,
            message="not certified: nominal stability can be neither proven nor refuted (an "
            f"eigenvalue enclosure meets the imaginary axis; pole {ev[i]:.6g})",
            timings={"total": time.perf_counter() - t0})
    return StabilityMargin(
        0.0, 0.0, float(abs(ev[i].imag)), {b.name: 0.0 for b in st.blocks}, {}, True, True, False,
        "nominal", ev, message="nominally unstable: margin 0 (nominal pole "
        f"{ev[i]:.6g} in the closed right half plane)", timings={"total": time.perf_counter() - t0})


def skewed_lower(plant, scaled, s_max, crit, *, omega, rtol, max_solves):
    """Certified skewed lower bound (:func:`mulft.real.skewed.certified_skewed_margin`) or ``None``
    when the structure does not allow it (non-square, scaled block not a real scalar).

    Parameters
    ----------
    plant : Plant or (A, Bw, Cz, Dzw, structure)
        The model.
    scaled : list of str
        Scaled blocks.
    s_max : float
        Largest size searched.
    crit : float
        Critical frequency (rad/s) of the destabilising point, NaN when unknown.
    omega : array_like or None
        First frequencies of the certificate.
    rtol : float
        Relative tolerance of the size search.
    max_solves : int
        Budget of D-G solves.
    """
    st = plant[4]
    if not st.is_square or np.iscomplexobj(plant[0]):
        return None
    try:
        scaled_names(st, scaled, real_scalar=True)
    except ValueError:
        return None
    try:
        return certified_skewed_margin(
            plant, scaled, mode="symmetric", s_max=s_max, rtol=rtol, omega=omega,
            critical_omega=crit if np.isfinite(crit) else None, max_solves=max_solves)
    except ValueError:
        return None
