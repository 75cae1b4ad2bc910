"""Heavy-store wing surrogate: beam model, pylon-tank fuel states, aerodynamics, fuel sweep.

Examples
--------
>>> m = heavy_store_wing("FEF", n_modes=4)
>>> m.fuel.label
'FEF'
"""

from lft_builders.cases.heavy_store.fuel import *  # noqa: F403
from lft_builders.cases.heavy_store.params import *  # noqa: F403
from lft_builders.cases.heavy_store.model import *  # noqa: F403
from lft_builders.cases.heavy_store.aero import *  # noqa: F403
from lft_builders.cases.heavy_store.sweep import *  # noqa: F403
