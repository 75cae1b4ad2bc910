"""lft_builders: the aeroelastic front end of mulft.

Atmosphere and speed conversions, modal structural models, unsteady aerodynamic tables and their
sources, rational function approximation, state-space aeroelastic models, classical flutter
solvers (p, p-k, k), and the builders that turn all of it into LFTs for ``mulft``.
"""

from lft_builders import aero, atmosphere  # noqa: F401
from lft_builders.modal import *  # noqa: F403
from lft_builders.structure import *  # noqa: F403
from lft_builders.aero.rfa import *  # noqa: F403
from lft_builders.flutter.aeroelastic import *  # noqa: F403
from lft_builders.flutter.solvers import *  # noqa: F403
