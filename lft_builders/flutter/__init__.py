"""Aeroelastic state space and the classical flutter solvers (p, p-k, k, matched-point p-k)."""

from lft_builders.flutter.result import *  # noqa: F403
from lft_builders.flutter.aeroelastic import *  # noqa: F403
from lft_builders.flutter.pk import *  # noqa: F403
from lft_builders.flutter.solvers import *  # noqa: F403
from lft_builders.flutter.tracking import *  # noqa: F403
