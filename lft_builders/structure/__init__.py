"""Structural builders: the typical section and the cantilever bending-torsion beam wing."""

from lft_builders.structure.planform import *  # noqa: F403
from lft_builders.structure.beam import *  # noqa: F403
from lft_builders.structure.typical_section import *  # noqa: F403
