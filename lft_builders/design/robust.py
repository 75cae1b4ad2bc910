"""mu-certified lowest flutter speed of a design over a stiffness (and mass) uncertainty box.

The design optimisers work with a nominal flutter speed. Before a design is chosen, its flutter
speed is certified robustly: for the design's own modes (``n_modes`` of its
:class:`~lft_builders.structure.beam.BeamWing`), the strip-theory table of
:func:`lft_builders.aero.theodorsen.strip_theory_gaf`, a Roger rational fit
(:func:`lft_builders.aero.rfa.fit_roger`) and the speed LFT of
:func:`lft_builders.robust.lfts.speed_lft` at the flight density, with the modal stiffness
scaled by ``1 + p/100``, ``|p| <= stiffness_percent`` (and optionally the mass by
``1 + m/100``, ``|m| <= mass_percent``), :func:`lft_builders.robust.margin.robust_flutter_margin`
returns

* ``certified_speed_mps``: skewed D-G mu proves that no admissible parameter set flutters between
  ``certified_from_mps`` (``start_fraction`` of the nominal p-k speed) and this speed (re-verified
  certificates; ``None`` when nothing could be certified);
* ``reached_speed_mps``: the exact flutter speed of the worst parameter set found (verified on the
  directly built model).

This is the robust flutter requirement of Lind and Brenner, "Robust Aeroservoelastic Stability
Analysis" (Springer, 1999), applied as the final filter of the optimisation: the chosen design is
the least-power front design whose *certified* speed exceeds the required speed.

The independent check (``pk_corners``) runs the p-k method of
:func:`lft_builders.flutter.pk.pk_method` on the same modes and the tabulated (not fitted)
aerodynamics at the corners and centre of the box: each must flutter at or above the certified
speed, to the fit tolerance ``pk_rtol`` (the certificate holds for the rational fit).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from mulft.serialize import json_float

__all__ = ["RobustSpeedSettings", "RobustFlutterSpeed", "certified_flutter_speed"]


@dataclass
class RobustSpeedSettings:
    """Settings of :func:`certified_flutter_speed` (the ``[robust]`` table of an optimisation file).

    Attributes
    ----------
    enabled : bool
        Certify at all (``False``: the table says "not computed").
    stiffness_percent : float
        Half-width of the modal stiffness box [%] (> 0).
    mass_percent : float
        Half-width of the modal mass box [%] (0: no mass block).
    n_modes : int
        Modes of the design's own model in the LFT.
    n_lags : int
        Roger lag terms of the rational fit.
    start_fraction, top_fraction : float
        The speed range of the LFT is ``[start_fraction, top_fraction] * V_pk`` (V_pk: nominal p-k
        flutter speed of the same model); the certificate starts at the bottom, which must be
        stable for every admissible set.
    max_pieces : int
        Chained speed pieces of the certificate (deterministic budget).
    dg_scalings : {"diagonal", "full"}
        D-G scalings on the repeated speed block: diagonal (valid and conservative; measured on the
        HALE example: 28 s CPU and a 0.09 % gap against 116 s and 0.02 % for full) or full.
    pk_rtol : float
        Tolerance of the p-k corner check against the certified bound (rational-fit error).
    n_strips : int
        Strips of the aerodynamic table.
    """

    enabled: bool = True
    stiffness_percent: float = 5.0
    mass_percent: float = 0.0
    n_modes: int = 4
    n_lags: int = 2
    start_fraction: float = 0.85
    top_fraction: float = 1.4
    max_pieces: int = 10
    dg_scalings: str = "diagonal"
    pk_rtol: float = 0.01
    n_strips: int = 30

    def __post_init__(self):
        checks = {"stiffness_percent": 0 < self.stiffness_percent < 100, "mass_percent": 0 <= self.mass_percent < 100,
                  "n_modes": int(self.n_modes) == self.n_modes and 2 <= self.n_modes <= 12,
                  "n_lags": int(self.n_lags) == self.n_lags and 1 <= self.n_lags <= 8,
                  "start_fraction": 0 < self.start_fraction < 1, "top_fraction": 1 < self.top_fraction < 5,
                  "max_pieces": int(self.max_pieces) == self.max_pieces and 1 <= self.max_pieces <= 50,
                  "pk_rtol": 0 <= self.pk_rtol < 0.2,
                  "n_strips": int(self.n_strips) == self.n_strips and 4 <= self.n_strips <= 400}
        if not isinstance(self.enabled, bool):
            raise ValueError(f"[robust] enabled = {self.enabled!r}: use true or false")
        if self.dg_scalings not in ("diagonal", "full"):
            raise ValueError(f"[robust] dg_scalings = {self.dg_scalings!r}: use 'diagonal' or 'full'")
        for key, ok in checks.items():
            v = getattr(self, key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or not ok:
                raise ValueError(f"[robust] {key} = {v!r} is out of range")

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class RobustFlutterSpeed:
    """Certified lowest flutter speed of one design over the uncertainty box.

    Attributes
    ----------
    certified : bool
        A mu certificate (re-verified) proves ``certified_speed_mps``.
    certified_speed_mps : float or None
        No admissible set flutters between ``certified_from_mps`` and this speed (``None``: not
        certified).
    certified_from_mps : float
        Start of the certificate (``start_fraction`` times the nominal p-k speed; below it the
        nominal model's p-k sweep found no flutter, which is not a certificate for the box).
    reached_speed_mps : float
        Exact flutter speed of the worst set found (an admissible set flutters there).
    nominal_pk_mps : float
        p-k flutter speed of the nominal model (tabulated aerodynamics).
    worst_case : dict
        Parameter values [%] of the reached set.
    pk_corners : list of dict
        The independent p-k check: ``values`` [%] and ``speed_mps`` at the corners and centre.
    pk_check_ok : bool
        Every corner flutters at or above ``certified_speed_mps (1 - pk_rtol)``.
    gap : float
        ``reached / certified - 1`` (inf when not certified).
    time_s : float
    message : str
    settings : dict
    """

    certified: bool
    certified_speed_mps: float | None
    certified_from_mps: float
    reached_speed_mps: float
    nominal_pk_mps: float
    worst_case: dict
    pk_corners: list
    pk_check_ok: bool
    gap: float
    time_s: float
    message: str
    settings: dict = field(default_factory=dict)

    def meets(self, speed_required_mps: float) -> bool:
        """The certified speed is at least ``speed_required_mps``.

        Parameters
        ----------
        speed_required_mps : float

        Returns
        -------
        bool
        """
        return bool(self.certified and self.certified_speed_mps >= speed_required_mps)

    def to_dict(self) -> dict:
        return {"certified": bool(self.certified), "certified_speed_mps": json_float(self.certified_speed_mps),
                "certified_from_mps": json_float(self.certified_from_mps),
                "reached_speed_mps": json_float(self.reached_speed_mps),
                "nominal_pk_mps": json_float(self.nominal_pk_mps),
                "worst_case_percent": {k: float(v) for k, v in self.worst_case.items()},
                "pk_corners": self.pk_corners, "pk_check_ok": bool(self.pk_check_ok),
                "gap": json_float(self.gap), "time_s": float(self.time_s), "message": self.message,
                "settings": self.settings}


def _scaled(mm, stiff_pc, mass_pc):
    from lft_builders.modal import ModalModel

    return ModalModel(mm.M * (1 + mass_pc / 100.0), mm.K * (1 + stiff_pc / 100.0), C=mm.C,
                      damping_g=mm.damping_g, names=mm.names, mode_shapes=mm.mode_shapes)


def _pk_speed(mm, table, rho, speeds):
    from lft_builders.flutter.pk import pk_method

    v = float(pk_method(mm, table, speeds, rho_kgm3=rho).flutter_speed_mps)
    return v if np.isfinite(v) else None


def certified_flutter_speed(design, x, *, rho_kgm3: float, speed_max_mps: float,
                            settings: RobustSpeedSettings | None = None) -> RobustFlutterSpeed:
    """mu-certified lowest flutter speed of design ``x`` over the box of ``settings``.

    Parameters
    ----------
    design : BeamDesign
        The design space (its :meth:`~lft_builders.design.variables.BeamDesign.wing_at` gives the
        design's wing).
    x : (n,) array
        Design vector.
    rho_kgm3 : float
        Air density [kg/m^3].
    speed_max_mps : float
        Top of the nominal p-k sweep [m/s].
    settings : RobustSpeedSettings, optional

    Returns
    -------
    RobustFlutterSpeed
        ``certified=False`` with the reason in ``message`` when the nominal model does not flutter
        below ``speed_max_mps`` or the certificate does not reach beyond its start.
    """
    from lft_builders.aero.rfa import fit_roger
    from lft_builders.aero.theodorsen import strip_theory_gaf
    from lft_builders.robust.lfts import speed_lft
    from lft_builders.robust.margin import robust_flutter_margin
    from lft_builders.robust.parameters import mass_parameter, stiffness_parameter

    s = settings or RobustSpeedSettings()
    t0 = time.perf_counter()
    wing = design.wing_at(design.check(x))
    mm = wing.modal_model(int(s.n_modes))
    b = wing.planform.mean_semi_chord_m()
    speeds = np.linspace(0.1 * speed_max_mps, speed_max_mps, 30)
    k_max = 2.0 * mm.natural_frequencies_rad()[-1] * b / speeds[0]
    k = np.concatenate([[0.0], np.geomspace(1e-3, k_max, 50)])
    table = strip_theory_gaf(mm, k, n_strips=int(s.n_strips))
    v_nom = _pk_speed(mm, table, rho_kgm3, speeds)

    def fail(msg):
        return RobustFlutterSpeed(False, None, np.nan, np.nan if v_nom is None else v_nom,
                                  np.nan if v_nom is None else v_nom, {}, [], False, np.inf,
                                  time.perf_counter() - t0, msg, s.to_dict())

    if v_nom is None:
        return fail(f"no nominal p-k flutter below {speed_max_mps} m/s: nothing to certify")
    params = [stiffness_parameter(mm, "stiffness", percent=float(s.stiffness_percent))]
    if s.mass_percent > 0:
        params.append(mass_parameter("mass", mm.M / 100.0, -float(s.mass_percent), float(s.mass_percent), unit="%"))
    lo, hi = s.start_fraction * v_nom, s.top_fraction * v_nom
    # the rational fit only needs the reduced frequencies the LFT's speed range can reach
    k_fit = np.concatenate([[0.0], np.geomspace(1e-3, 1.5 * mm.natural_frequencies_rad()[-1] * b / lo, 40)])
    rfa = fit_roger(strip_theory_gaf(mm, k_fit, n_strips=int(s.n_strips)), n_lags=int(s.n_lags))
    flt = speed_lft(mm, rfa, density_kgm3=rho_kgm3,
                    speed_mps=0.5 * (lo + hi), speed_range_mps=(lo, hi), structural=params)
    opts = {"segments": 1, "max_pieces": int(s.max_pieces)}
    if s.dg_scalings == "diagonal":
        opts["restrict"] = {flt.flight: "diagonal"}
    try:
        r = robust_flutter_margin(flt, side="lowest", certify=True, start=lo, mu_options=opts)
    except ValueError as exc:  # e.g. unstable at the start for some admissible set
        return fail(f"certificate not attempted: {exc}")
    corners = []
    grid_m = [-s.mass_percent, 0.0, s.mass_percent] if s.mass_percent > 0 else [0.0]
    for pk_s in (-s.stiffness_percent, 0.0, s.stiffness_percent):
        for pk_m in grid_m:
            v = _pk_speed(_scaled(mm, pk_s, pk_m), table, rho_kgm3, speeds)
            corners.append({"values": {"stiffness": float(pk_s), "mass": float(pk_m)}, "speed_mps": v})
    cert = bool(r.certified and r.lower_bound > lo)
    lb = float(r.lower_bound) if cert else None
    ok = cert and all(c["speed_mps"] is None or c["speed_mps"] >= lb * (1 - s.pk_rtol) for c in corners)
    msg = r.message if cert else (r.message or f"the certificate did not reach beyond its start {lo:.4g} m/s")
    return RobustFlutterSpeed(cert, lb, lo, float(r.upper_bound), v_nom, dict(r.worst_case), corners, ok,
                              float(r.upper_bound) / lb - 1 if cert else np.inf, time.perf_counter() - t0,
                              msg, s.to_dict())
