"""mulft: structured singular value (mu) analysis on linear fractional transformation models.

A generic robust-analysis engine: Delta block structures, LFT algebra built from uncertain
parameters, uncertain state-space models, certified mu bounds, frequency sweeps and robust
stability margins. It knows nothing about aircraft (see ``lft_builders`` for that).
"""

from ._version import __version__  # noqa: F401
from .blocks import *  # noqa: F403
from .lft import *  # noqa: F403
from .parameters import *  # noqa: F403
from .reduction import *  # noqa: F403
from .statespace import *  # noqa: F403
from .mu import *  # noqa: F403
from .sweep import *  # noqa: F403
from .stability import *  # noqa: F403
from .crossing import *  # noqa: F403
from .intervals import *  # noqa: F403
from .skewed import *  # noqa: F403
from .dg_feasibility import *  # noqa: F403
