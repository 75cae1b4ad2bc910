"""Design evaluations and certificates as tasks of the execution seam (:mod:`mulft.execution`).

A genetic algorithm's generation is a batch of independent design evaluations, and the robust
filter certifies several front designs: both run on any executor (a process pool, a dask
``LocalCluster`` or scheduler) through :func:`mulft.execution.run_tasks`. The task functions
carry the optimisation file's *content* (the parsed TOML dictionary), never the built model, and
each worker process parses it once (cached by its content hash). Tasks and the serial run both
compute with one BLAS thread (:class:`lft_builders.study.blas.blas_thread_limit`), so a task's
result is the same on every backend: the same deterministic computation on the same numbers.

Examples
--------
>>> raw = {"wing": {"semi_span_m": 6.0, "root_chord_m": 1.8, "mass_per_length_kgpm": 35.0,
...     "pitch_inertia_kgm": 8.6, "ei_nm2": 9.8e6, "gj_nm2": 9.9e5, "n_elements": 8},
...     "design": {"segments": 1, "n_basis": 4,
...                "variable": [{"kind": "ei_scale", "index": 0, "lower": 1, "upper": 2}]},
...     "flutter": {"rho_kgm3": 1.225, "speed_required_mps": 120.0, "speed_max_mps": 250.0},
...     "cruise": {"mass0_kg": 2000.0, "speed0_mps": 100.0, "rho_kgm3": 1.225, "area_m2": 20.0,
...                "aspect_ratio": 8.0}}
>>> ev = EvaluateDesign(raw)([1.0])
>>> float(ev.added_mass_kg), bool(ev.feasible)
(0.0, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lft_builders.study.blas import blas_thread_limit
from mulft.execution import content_hash

__all__ = ["DesignTask", "EvaluateDesign", "CertifyDesign", "spec_of"]

_SPECS: dict = {}


def spec_of(raw: dict, source: str = "<dict>"):
    """The :class:`~lft_builders.design.spec.OptimisationSpec` of a file's content, parsed once per process.

    Parameters
    ----------
    raw : dict
        The optimisation file's parsed TOML content.
    source : str
        File name for error messages.

    Returns
    -------
    OptimisationSpec
    """
    from lft_builders.design.spec import parse_optimisation

    key = content_hash([raw, source])
    if key not in _SPECS:
        _SPECS.clear()  # one study at a time per worker
        _SPECS[key] = parse_optimisation(raw, source)
    return _SPECS[key]


@dataclass(frozen=True)
class DesignTask:
    """A task function on the designs of one optimisation file (see the subclasses).

    Attributes
    ----------
    raw : dict
        The optimisation file's content.
    source : str
        Its name.
    """

    raw: dict
    source: str = "<dict>"

    def spec(self):
        """This process's parsed :class:`~lft_builders.design.spec.OptimisationSpec` of the file."""
        return spec_of(self.raw, self.source)


class EvaluateDesign(DesignTask):
    """Task function: the :class:`~lft_builders.design.problem.DesignEvaluation` of a design vector.

    Attributes
    ----------
    raw, source : dict, str
        The optimisation file's content and name (as :class:`DesignTask`).
    """

    def __call__(self, x):
        with blas_thread_limit(1):  # as the serial run (same numbers on every backend)
            return self.spec().problem.evaluate(np.asarray(x, dtype=float), keep=False)


class CertifyDesign(DesignTask):
    """Task function: the :class:`~lft_builders.design.robust.RobustFlutterSpeed` of a design vector.

    Attributes
    ----------
    raw, source : dict, str
        The optimisation file's content and name (as :class:`DesignTask`).
    """

    def __call__(self, x):
        from lft_builders.design.robust import certified_flutter_speed

        spec = self.spec()
        fl = spec.problem.flutter
        with blas_thread_limit(1):  # as the serial run (same numbers on every backend)
            return certified_flutter_speed(spec.design, np.asarray(x, dtype=float), rho_kgm3=fl.rho,
                                           speed_max_mps=fl.v_max, settings=spec.robust)
