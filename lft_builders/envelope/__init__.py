"""Flight-envelope flutter clearance, free-free aircraft and body-freedom flutter included.

* :mod:`.envelope`: :class:`FlightEnvelope` (V_D / M_D or a polygon; 15 % EAS enlargement read at
  constant altitude and at constant Mach, MIL-A-8870C);
* :mod:`.solution`: matched-point flutter lines (constant altitude, constant Mach, PKNL-style
  triplets) with every crossing, hump modes and a mechanism label (BFF when rigid-body modes
  carry a large share of the flutter eigenvector);
* :mod:`.clearance`: margins, verdict and table per mass case, the clearance picture;
* :mod:`.robust`: lowest flutter EAS per altitude line over an uncertain structure (robust band:
  worst case found, mu-certified lower bound within a time budget);
* :mod:`.command`: ``mulft envelope FILE.toml --out DIR``.
"""

from lft_builders.envelope.clearance import (ClearanceReport, MassCaseClearance, clear_mass_case, margins_table,
                                            robust_verdict)
from lft_builders.envelope.envelope import ENLARGEMENT, FlightEnvelope
from lft_builders.envelope.robust import (RobustBand, RobustLine, deflate_neutral_states, robust_band, robust_line,
                                         structural_parameters)
from lft_builders.envelope.solution import EnvelopeLine, FlutterCrossing, altitude_line, mach_line, mechanism, path_line, triplet_path

__all__ = ["FlightEnvelope", "ENLARGEMENT", "FlutterCrossing", "EnvelopeLine", "altitude_line", "mach_line",
           "path_line", "triplet_path", "mechanism", "MassCaseClearance", "ClearanceReport", "clear_mass_case",
           "margins_table", "robust_verdict", "RobustBand", "RobustLine", "robust_band", "robust_line",
           "deflate_neutral_states", "structural_parameters"]
