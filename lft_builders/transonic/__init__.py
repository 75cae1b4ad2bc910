"""Transonic flutter on tabulated aerodynamic coefficients (no rational approximation).

* :mod:`.brute_force`: exact zero-damping points of concrete coefficient sets, sampled and
  polished (the reached side of mu-k);
* :mod:`.mu_k`: mu-k, the certified robust flutter speed on tabulated ``Q(ik)`` (k-interval LFT of
  the piecewise-linear interpolant, uncertainty on the coefficients after Lind & Brenner, Robust
  Aeroservoelastic Stability Analysis, Springer 1999);
* :mod:`.study`: the transonic-dip study of the Eastep & Olsen (1980) rectangular wing (k-method
  over Mach with strip, doublet-lattice and tabulated transonic aerodynamics, mu-k at the
  transonic Mach numbers), run by ``mulft study`` for the ``transonic-wing`` case.
"""

from lft_builders.transonic.brute_force import brute_force_flutter, perturbed_table, zero_damping_points
from lft_builders.transonic.mu_k import MuKResult, interval_lft, mu_k_flutter

__all__ = ["MuKResult", "interval_lft", "mu_k_flutter", "perturbed_table", "brute_force_flutter",
           "zero_damping_points"]
