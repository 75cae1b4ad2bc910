"""Unsteady aerodynamic tables Q(ik, Mach) and their sources (strip theory, DLM, NASTRAN OP4)."""

from lft_builders.aero.table import *  # noqa: F403
from lft_builders.aero.theodorsen import *  # noqa: F403
from lft_builders.aero.dlm_grid import *  # noqa: F403
from lft_builders.aero.dlm import *  # noqa: F403
from lft_builders.aero.nastran import *  # noqa: F403
