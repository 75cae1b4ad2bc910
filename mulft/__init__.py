"""mulft: structured singular value (mu) analysis on linear fractional transformation models.

A generic robust-analysis engine: Delta block structures, LFT algebra built from uncertain
parameters, uncertain state-space models, certified mu bounds, frequency sweeps and robust
stability margins. It knows nothing about aircraft (see ``lft_builders`` for that).

The user's path: build a :class:`BlockStructure` or :class:`Parameter` objects, combine them into
an :class:`LFT` (``+ - @ * / **``, :func:`hstack`, :func:`feedback`, :func:`star`, ...), make an
:class:`UncertainStateSpace`, then ask for :func:`mu` at one matrix, :func:`mu_sweep` over
frequency, :func:`robust_stability` / :func:`worst_case_margin`, the exact
:func:`real_crossings` of a real parameter, or the :func:`certified_skewed_margin`.
"""

from mulft._version import __version__
from mulft.blocks import Block, BlockStructure, ComplexFull, ComplexScalar, RealScalar
from mulft.interconnect import block_diag, feedback, hstack, inv, star, vstack
from mulft.lft import LFT, as_lft
from mulft.loop import IllPosedLFTError
from mulft.mu import MuResult, mu, mu_lower_bound, mu_upper_bound, verify_lower, verify_upper
from mulft.parameters import Parameter, polynomial_lft
from mulft.plant import Plant, closed_loop_a, default_frequency_grid, plant_freqresp
from mulft.real.crossing import Crossing, CrossingResult, parameter_crossings, real_crossings
from mulft.real.dg_feasibility import DGFeasibility
from mulft.real.intervals import (
    AxisCertificate,
    CertifiedInterval,
    certify_axis,
    certify_interval,
    hamiltonian_crossings,
)
from mulft.real.ray_search import RaySearchResult, real_ray_search
from mulft.real.recenter import recenter_plant, skewed_interval
from mulft.real.skewed import SkewedCertificate, certified_skewed_margin, scaled_names
from mulft.reduction import ReductionReport, reduce, reduction_report
from mulft.stability import robust_stability
from mulft.stability_margin import StabilityMargin, verify_destabilizing
from mulft.statespace import UncertainStateSpace
from mulft.sweep import MuSweep, mu_sweep
from mulft.worst_case import worst_case_margin

__all__ = [
    "__version__",
    # structures, parameters and the LFT algebra
    "Block", "BlockStructure", "RealScalar", "ComplexScalar", "ComplexFull",
    "Parameter", "polynomial_lft",
    "LFT", "IllPosedLFTError", "as_lft", "hstack", "vstack", "block_diag", "inv", "feedback", "star",
    "reduce", "reduction_report", "ReductionReport",
    # models
    "UncertainStateSpace", "Plant", "closed_loop_a", "plant_freqresp", "default_frequency_grid",
    # mu
    "mu", "MuResult", "mu_upper_bound", "mu_lower_bound", "verify_upper", "verify_lower",
    "mu_sweep", "MuSweep",
    # stability margins
    "robust_stability", "worst_case_margin", "StabilityMargin", "verify_destabilizing",
    "real_crossings", "parameter_crossings", "Crossing", "CrossingResult",
    "real_ray_search", "RaySearchResult",
    "certified_skewed_margin", "SkewedCertificate", "skewed_interval", "recenter_plant",
    "scaled_names", "DGFeasibility",
    "certify_axis", "certify_interval", "hamiltonian_crossings", "AxisCertificate",
    "CertifiedInterval",
]
