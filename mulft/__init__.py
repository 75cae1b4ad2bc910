"""mulft: structured singular value (mu) analysis on linear fractional transformation models.

A generic robust-analysis engine: Delta block structures, LFT algebra built from uncertain
parameters, uncertain state-space models, certified mu bounds, frequency sweeps and robust
stability margins. It knows nothing about aircraft (see ``lft_builders`` for that).
"""

from mulft._version import __version__  # noqa: F401
from mulft.blocks import *  # noqa: F403
from mulft.loop import IllPosedLFTError  # noqa: F401
from mulft.lft import *  # noqa: F403
from mulft.interconnect import *  # noqa: F403
from mulft.parameters import *  # noqa: F403
from mulft.reduction import *  # noqa: F403
from mulft.statespace import *  # noqa: F403
from mulft.mu import *  # noqa: F403
from mulft.sweep import *  # noqa: F403
from mulft.stability import *  # noqa: F403
from mulft.real.crossing import *  # noqa: F403
from mulft.real.intervals import *  # noqa: F403
from mulft.real.skewed import *  # noqa: F403
from mulft.real.dg_feasibility import *  # noqa: F403
