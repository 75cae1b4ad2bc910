"""Uniform rectangular cantilever wing with two assumed modes and its tabulated transonic coefficients.

The case of Eastep & Olsen, "Transonic flutter analysis of a rectangular wing with conventional
airfoil sections", AIAA Journal 18(10), 1980: a heavy Goland-type wing (chord 6 ft, semi-span
20 ft, elastic axis 2 ft aft of the leading edge; m = 11.19 slug/ft, I = 29.145 slug ft^2/ft,
S = 6.705 slug ft/ft, EI = 23.65e6 lb ft^2, GJ = 2.39e6 lb ft^2; mass ratio 166.28) whose flutter
is computed by the k-method with two assumed modes (their Eqs. 3-4)::

    w(y, t) = W(t) (y/l)^2            (bending, up)
    theta(y, t) = Theta(t) sin(pi y / 2 l)   (twist, nose up)

satisfied in the Galerkin sense (their Eqs. 5-6). Modal coordinates are the tip deflection ``W``
[m] and the tip twist ``Theta`` [rad]; the generalised mass and stiffness are::

    M = l [[m I_ww, -S I_wt], [-S I_wt, I I_tt]],   K = l diag(m I_ww w_w^2, I I_tt w_t^2)
    I_ww = int f_w^2 = 1/5,  I_tt = int f_t^2 = 1/2,  I_wt = int f_w f_t = 8/pi^2 - 16/pi^3

(``S`` = first mass moment about the elastic axis, CG aft positive.) The uncoupled frequencies are
inputs: the paper prints 11.9025 and 23.6677 (labelled Hz, rad/s in magnitude: the Rayleigh
values of these modes are 16.3 and 22.5 rad/s); ``frequencies="paper" | "galerkin" | "exact"``
chooses them (the exact uncoupled cantilever values are 1.875^2 sqrt(EI/m l^4) and
(pi/2) sqrt(GJ/I l^2)).

The paper's Table 1 ships in ``lft_builders/cases/data/transonic_wing_table1.csv`` with its
normalisation and the interpretation used here documented in the file header (moments read
nose-down positive, all coefficients rescaled to the doublet-lattice lift level at Mach 0.85,
section coefficients proportional to the mode shape). :func:`table1_gaf` turns it into a
:class:`~lft_builders.aero.table.GAFTable` (Mach 0.85 and 0.875, k = 0..0.2) through the
Galerkin integrals::

    Q_WW = -l G_LW,  Q_WT = c l G_LT,  Q_TW = -c l G_MW,  Q_TT = c^2 l G_MT

where ``G_LW = int C_LW(y*) f_w dy*`` etc. (nose-up moments), and the generalised aerodynamic force
is ``q Q(ik) [W, Theta]``. :func:`linear_gaf` gives the same wing's strip-theory (Theodorsen with
Prandtl-Glauert) and doublet-lattice tables on the same modal coordinates.

Examples
--------
>>> wing = RectangularWing.eastep_olsen()
>>> round(wing.chord_m, 4), round(wing.semi_span_m, 3), round(wing.mass_ratio(wing.rho_kgm3()), 2)
(1.8288, 6.096, 166.28)
>>> t = table1_gaf(wing)
>>> t.mach.tolist(), t.k.tolist()
([0.85, 0.875], [0.0, 0.05, 0.1, 0.15, 0.2])
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lft_builders.aero.table import GAFTable
from lft_builders.modal import ModalModel

__all__ = ["FT_M", "SLUG_KG", "LBF_N", "RectangularWing", "TABLE1_PATH", "LIFT_FACTORS",
           "read_table1", "mode_integrals", "table1_gaf", "linear_gaf", "lift_slope_ratio"]

FT_M = 0.3048
SLUG_KG = 14.593902937
LBF_N = 4.4482216152605
TABLE1_PATH = Path(__file__).resolve().parent / "data" / "transonic_wing_table1.csv"
LIFT_FACTORS = {"C_Ltheta": 0.2092, "C_LW": 0.4207}
"""Rescaling of the pinned interpretation: twisting (C_Ltheta, C_Mtheta) and bending (C_LW, C_MW)
coefficients, least squares of the lifts to the doublet-lattice totals at Mach 0.85 (see the data
file header)."""

_COEFS = ("C_LW", "C_Ltheta", "C_MW", "C_Mtheta")
_INTERPRETATIONS = ("pinned", "moments-unscaled", "as-printed")
_PAPER_OMEGA = (11.9025, 23.6677)


def mode_integrals(n: int = 2001) -> dict:
    """Galerkin integrals of the assumed modes on ``y* in [0, 1]`` (closed form, checked by quadrature).

    Parameters
    ----------
    n : int
        Quadrature points of the tests' cross-check (ignored by the closed form).

    Returns
    -------
    dict
        ``ww = 1/5``, ``tt = 1/2``, ``wt = 8/pi^2 - 16/pi^3``, ``w = 1/3``, ``t = 2/pi``
        (``int f``), and ``n`` is ignored (kept for a quadrature cross-check in the tests).

    Examples
    --------
    >>> round(mode_integrals()["wt"], 4)
    0.2945
    """
    return {"ww": 0.2, "tt": 0.5, "wt": 8 / np.pi**2 - 16 / np.pi**3, "w": 1 / 3, "t": 2 / np.pi}


@dataclass
class RectangularWing:
    """Uniform cantilever wing (SI) with the two assumed modes of the module docstring.

    Parameters
    ----------
    semi_span_m, chord_m : float
        Semi-span l [m] and chord c [m].
    x_ea_m : float
        Elastic axis aft of the leading edge [m].
    mass_kgpm : float
        Mass per unit span m [kg/m].
    inertia_kgm : float
        Mass moment of inertia about the elastic axis per unit span I [kg m^2/m].
    static_moment_kg : float
        First mass moment about the elastic axis per unit span S = m (x_cg - x_ea) [kg m/m].
    ei_nm2, gj_nm2 : float
        Bending and torsion stiffness [N m^2].
    omega_bending_rad, omega_torsion_rad : float, optional
        Uncoupled frequencies [rad/s]; default the Galerkin (Rayleigh) values of the assumed modes.
    name : str
    """

    semi_span_m: float
    chord_m: float
    x_ea_m: float
    mass_kgpm: float
    inertia_kgm: float
    static_moment_kg: float
    ei_nm2: float
    gj_nm2: float
    omega_bending_rad: float | None = None
    omega_torsion_rad: float | None = None
    name: str = "rectangular wing"

    def __post_init__(self):
        for key in ("semi_span_m", "chord_m", "mass_kgpm", "inertia_kgm", "ei_nm2", "gj_nm2"):
            v = float(getattr(self, key))
            if not np.isfinite(v) or v <= 0:
                raise ValueError(f"RectangularWing.{key} must be a positive finite number, got {v!r}")
            setattr(self, key, v)
        self.x_ea_m, self.static_moment_kg = float(self.x_ea_m), float(self.static_moment_kg)
        if not 0 <= self.x_ea_m <= self.chord_m:
            raise ValueError(f"RectangularWing.x_ea_m must lie on the chord [0, {self.chord_m}] m")
        if self.static_moment_kg**2 >= self.mass_kgpm * self.inertia_kgm:
            raise ValueError("RectangularWing: S^2 >= m I, the section mass matrix is not positive definite")
        g = self.galerkin_frequencies_rad()
        self.omega_bending_rad = g[0] if self.omega_bending_rad is None else float(self.omega_bending_rad)
        self.omega_torsion_rad = g[1] if self.omega_torsion_rad is None else float(self.omega_torsion_rad)
        if not (self.omega_bending_rad > 0 and self.omega_torsion_rad > 0):
            raise ValueError("uncoupled frequencies must be > 0 rad/s")

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_imperial(cls, *, semi_span_ft, chord_ft, x_ea_ft, mass_slug_per_ft, inertia_slugft2_per_ft,
                      static_moment_slugft_per_ft, ei_lbft2, gj_lbft2, **kw) -> RectangularWing:
        """The same wing from ft / slug / lb(f) inputs (converted exactly to SI)."""
        return cls(semi_span_ft * FT_M, chord_ft * FT_M, x_ea_ft * FT_M, mass_slug_per_ft * SLUG_KG / FT_M,
                   inertia_slugft2_per_ft * SLUG_KG * FT_M, static_moment_slugft_per_ft * SLUG_KG,
                   ei_lbft2 * LBF_N * FT_M**2, gj_lbft2 * LBF_N * FT_M**2, **kw)

    @classmethod
    def eastep_olsen(cls, frequencies: str = "paper") -> RectangularWing:
        """Eastep & Olsen (1980) heavy rectangular wing (their Fig. 2), ``frequencies`` as in the module doc."""
        w = cls.from_imperial(semi_span_ft=20.0, chord_ft=6.0, x_ea_ft=2.0, mass_slug_per_ft=11.19,
                              inertia_slugft2_per_ft=29.145, static_moment_slugft_per_ft=6.705,
                              ei_lbft2=23.65e6, gj_lbft2=2.39e6, name="Eastep-Olsen rectangular wing")
        return w.with_frequencies(frequencies)

    @classmethod
    def goland(cls, frequencies: str = "exact") -> RectangularWing:
        """Goland's wing (6.096 m x 1.8288 m, EA 33 % c, CG 43 % c, 35.71 kg/m, 8.64 kg m^2/m, EI 9.77e6, GJ 0.987e6)."""
        c, m = 1.8288, 35.71
        w = cls(6.096, c, 0.33 * c, m, 8.64, m * 0.10 * c, 9.77e6, 0.987e6, name="Goland wing")
        return w.with_frequencies(frequencies)

    def with_frequencies(self, frequencies) -> RectangularWing:
        """Copy with uncoupled frequencies ``"paper"``, ``"galerkin"``, ``"exact"`` or a pair [rad/s]."""
        if isinstance(frequencies, str):
            table = {"galerkin": self.galerkin_frequencies_rad, "exact": self.exact_frequencies_rad,
                     "paper": lambda: _PAPER_OMEGA}
            if frequencies not in table:
                raise ValueError(f"frequencies must be one of {sorted(table)} or a pair, got {frequencies!r}")
            om = table[frequencies]()
        else:
            om = tuple(float(v) for v in frequencies)
            if len(om) != 2:
                raise ValueError(f"frequencies must be (bending, torsion) in rad/s, got {frequencies!r}")
        d = dict(self.__dict__)
        d.update(omega_bending_rad=om[0], omega_torsion_rad=om[1])
        return RectangularWing(**d)

    # ------------------------------------------------------------------ properties
    @property
    def semi_chord_m(self) -> float:
        return 0.5 * self.chord_m

    def galerkin_frequencies_rad(self) -> tuple[float, float]:
        """Rayleigh quotients of the assumed modes: ``sqrt(20 EI/(m l^4))``, ``(pi/2) sqrt(GJ/(I l^2))``."""
        l = self.semi_span_m
        return (float(np.sqrt(20 * self.ei_nm2 / (self.mass_kgpm * l**4))),
                float(0.5 * np.pi * np.sqrt(self.gj_nm2 / (self.inertia_kgm * l**2))))

    def exact_frequencies_rad(self) -> tuple[float, float]:
        """Exact uncoupled first bending and torsion frequencies of the uniform cantilever."""
        l = self.semi_span_m
        return (float(1.875104069**2 * np.sqrt(self.ei_nm2 / (self.mass_kgpm * l**4))),
                float(0.5 * np.pi * np.sqrt(self.gj_nm2 / (self.inertia_kgm * l**2))))

    def mass_ratio(self, rho_kgm3: float) -> float:
        """``mu = m / (pi rho b^2)``."""
        return float(self.mass_kgpm / (np.pi * rho_kgm3 * self.semi_chord_m**2))

    def rho_kgm3(self, mass_ratio: float = 166.28) -> float:
        """Air density giving the mass ratio (default the paper's 166.28) [kg/m^3]."""
        return float(self.mass_kgpm / (np.pi * mass_ratio * self.semi_chord_m**2))

    def planform(self):
        from lft_builders.structure.planform import WingPlanform

        return WingPlanform(self.semi_span_m, self.chord_m)

    def modal_model(self, n_stations: int = 201) -> ModalModel:
        """2-DOF Galerkin model on (W [m], Theta [rad]) with beam-wing mode shapes for strip / DLM."""
        l, I = self.semi_span_m, mode_integrals()
        m, s, ia = self.mass_kgpm, self.static_moment_kg, self.inertia_kgm
        M = l * np.array([[m * I["ww"], -s * I["wt"]], [-s * I["wt"], ia * I["tt"]]])
        K = l * np.diag([m * I["ww"] * self.omega_bending_rad**2, ia * I["tt"] * self.omega_torsion_rad**2])
        y = np.linspace(0.0, l, int(n_stations))
        ys = y / l
        shapes = {"y_m": y, "plunge_m": np.vstack([ys**2, 0 * ys]),
                  "twist_rad": np.vstack([0 * ys, np.sin(0.5 * np.pi * ys)]),
                  "x_ea_m": np.full(y.size, self.x_ea_m), "planform": self.planform()}
        return ModalModel(M, K, names=["bending W", "torsion Theta"], mode_shapes=shapes)

    def to_dict(self) -> dict:
        return {k: (float(v) if isinstance(v, (int, float)) else v) for k, v in self.__dict__.items()}


# ---------------------------------------------------------------------------------- Table 1

def read_table1(path=None) -> dict:
    """Table 1 as printed: ``{"mach": (2,), "k": (5,), "C_LW" | ...: complex (2, 5)}``.

    Parameters
    ----------
    path : str or Path, optional
        CSV file in the format of the shipped one (default: ``TABLE1_PATH``).

    Raises
    ------
    ValueError
        Missing or duplicated entries, a non-rectangular (Mach, k) grid (naming the file and row).
    """
    p = Path(TABLE1_PATH if path is None else path)
    rows = [r for r in csv.reader(line for line in p.read_text().splitlines()
                                  if line.strip() and not line.startswith("#"))]
    if not rows or rows[0] != ["mach", "k", "coefficient", "real", "imag"]:
        raise ValueError(f"{p}: header must be 'mach,k,coefficient,real,imag'")
    vals = {}
    for i, r in enumerate(rows[1:], start=2):
        if len(r) != 5 or r[2] not in _COEFS:
            raise ValueError(f"{p}: data row {i} malformed or unknown coefficient: {r}")
        key = (float(r[0]), float(r[1]), r[2])
        if key in vals:
            raise ValueError(f"{p}: duplicated entry {key}")
        vals[key] = complex(float(r[3]), float(r[4]))
    machs = sorted({k[0] for k in vals})
    ks = sorted({k[1] for k in vals})
    out = {"mach": np.array(machs), "k": np.array(ks)}
    for c in _COEFS:
        try:
            out[c] = np.array([[vals[(m, k, c)] for k in ks] for m in machs])
        except KeyError as exc:
            raise ValueError(f"{p}: missing entry {exc.args[0]}") from None
    return out


def table1_gaf(wing: RectangularWing, interpretation: str = "pinned", *, path=None) -> GAFTable:
    """GAFTable (Mach 0.85, 0.875; k = 0..0.2) of Table 1 on the wing's (W, Theta) coordinates.

    Parameters
    ----------
    wing : RectangularWing
        Supplies c, l and b (the table's k is based on the semi-chord).
    interpretation : {"pinned", "moments-unscaled", "as-printed"}
        See the data file header: ``"pinned"`` (moments read nose-down, every coefficient
        rescaled by the lift factors, so the printed aerodynamic-centre positions are kept),
        ``"moments-unscaled"`` (moments reversed but not rescaled), ``"as-printed"``.
    path : str or Path, optional
        Another table in the same format.

    Returns
    -------
    GAFTable
        ``Q`` (2, 5, 2, 2); ``meta["coefficients"]`` holds the (interpreted) total coefficients.
    """
    if interpretation not in _INTERPRETATIONS:
        raise ValueError(f"interpretation must be one of {_INTERPRETATIONS}, got {interpretation!r}")
    t = read_table1(path)
    C = {c: t[c].copy() for c in _COEFS}
    if interpretation in ("pinned", "moments-unscaled"):
        C["C_MW"], C["C_Mtheta"] = -C["C_MW"], -C["C_Mtheta"]
        for c, f in LIFT_FACTORS.items():
            C[c] = f * C[c]
    if interpretation == "pinned":  # moments scaled like the lifts: aerodynamic centre as printed
        C["C_MW"], C["C_Mtheta"] = LIFT_FACTORS["C_LW"] * C["C_MW"], LIFT_FACTORS["C_Ltheta"] * C["C_Mtheta"]
    I = mode_integrals()
    G_LW = C["C_LW"] * I["ww"] / I["w"]
    G_LT = C["C_Ltheta"] * I["wt"] / I["t"]
    G_MW = C["C_MW"] * I["wt"] / I["w"]
    G_MT = C["C_Mtheta"] * I["tt"] / I["t"]
    c, l = wing.chord_m, wing.semi_span_m
    Q = np.empty(G_LW.shape + (2, 2), dtype=complex)
    Q[..., 0, 0], Q[..., 0, 1] = -l * G_LW, c * l * G_LT
    Q[..., 1, 0], Q[..., 1, 1] = -c * l * G_MW, c * c * l * G_MT
    return GAFTable(t["k"], Q, wing.semi_chord_m, t["mach"], names=["bending W", "torsion Theta"],
                    source=f"Eastep & Olsen (1980) Table 1, TSD ({interpretation})",
                    meta={"interpretation": interpretation,
                          "coefficients": {k: {"real": v.real.tolist(), "imag": v.imag.tolist()}
                                           for k, v in C.items()}})


def linear_gaf(wing: RectangularWing, machs, k, aero: str = "strip", *, n_strips: int = 40,
               n_chord: int = 8, n_span: int = 16) -> GAFTable:
    """Strip-theory (exact Theodorsen + Prandtl-Glauert) or doublet-lattice table over Mach.

    Parameters
    ----------
    wing : RectangularWing
    machs : (n_mach,) array
        Mach numbers (strictly increasing; < 0.95 for strip theory).
    k : (n_k,) array
        Reduced frequencies based on the semi-chord.
    aero : {"strip", "strip-ar", "dlm"}
        ``"strip-ar"``: strip theory with its circulatory part scaled to the finite-span lift
        slope (:func:`lift_slope_ratio`) instead of Prandtl-Glauert's ``1 / beta``, the usual
        aspect-ratio correction of strip theory (tip loss spread uniformly over the span).
    n_strips : int
        Strips of the strip theory.
    n_chord, n_span : int
        Doublet-lattice panels (symmetric image at the root: a wall-mounted cantilever).

    Returns
    -------
    GAFTable on (W, Theta), ``b_ref`` the semi-chord.
    """
    mm = wing.modal_model()
    machs = np.atleast_1d(np.asarray(machs, float))
    b = wing.semi_chord_m
    if aero == "strip":
        from lft_builders.aero.theodorsen import strip_theory_gaf

        Q = np.stack([strip_theory_gaf(mm, k, mach=m, n_strips=n_strips, b_ref_m=b).Q[0] for m in machs])
        return GAFTable(np.asarray(k, float), Q, b, machs, names=list(mm.names),
                        source="theodorsen strip (exact) + Prandtl-Glauert")
    if aero == "strip-ar":
        from lft_builders.aero.theodorsen import strip_theory_gaf

        kw = dict(n_strips=n_strips, b_ref_m=b)
        Q0 = strip_theory_gaf(mm, k, **kw).Q[0]  # Q_nc + Q_c (incompressible)
        Qh = strip_theory_gaf(mm, k, mach=0.5, **kw).Q[0]  # Q_nc + Q_c / beta(0.5)
        Qc = (Qh - Q0) / (1 / np.sqrt(0.75) - 1)  # the circulatory part, exactly (affine in 1/beta)
        Q = np.stack([Q0 + (lift_slope_ratio(wing, m) - 1) * Qc for m in machs])
        return GAFTable(np.asarray(k, float), Q, b, machs, names=list(mm.names),
                        source="theodorsen strip (exact), circulatory part x Helmbold finite-span lift slope")
    if aero == "dlm":
        from lft_builders.aero.dlm import dlm_gaf_table

        return dlm_gaf_table(mm, k, machs, n_chord=n_chord, n_span=n_span, b_ref_m=b)
    raise ValueError(f"aero must be 'strip', 'strip-ar' or 'dlm', got {aero!r}")


def lift_slope_ratio(wing: RectangularWing, mach: float) -> float:
    """Finite-span over 2-D incompressible lift slope, ``A / (2 + sqrt(A^2 beta^2 + 4))`` (Helmbold).

    Helmbold's lifting-line formula for an unswept wing, compressible through Prandtl-Glauert
    (as in the USAF DATCOM, Sect. 4.1.3.2, with section lift slope 2 pi); ``A`` is the aspect
    ratio of the whole wing, ``2 l / c`` for a cantilever (its image in the wall). It tends to
    ``1 / beta`` (2-D Prandtl-Glauert) as ``A -> inf``.

    Parameters
    ----------
    wing : RectangularWing
        Supplies ``A = 2 l / c``.
    mach : float
        Mach number, ``0 <= mach < 1``.

    Returns
    -------
    float

    Examples
    --------
    >>> round(lift_slope_ratio(RectangularWing.eastep_olsen(), 0.5), 3)
    0.822
    """
    if not 0 <= mach < 1:
        raise ValueError(f"lift_slope_ratio: Mach must be in [0, 1), got {mach!r}")
    A = 2 * wing.semi_span_m / wing.chord_m
    return float(A / (2 + np.sqrt(A * A * (1 - mach * mach) + 4)))
