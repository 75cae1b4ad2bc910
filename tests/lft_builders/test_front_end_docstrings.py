"""Every public function and class (each name in a module's ``__all__``) documents its parameters.

Like python-control's docstring test: the numpy-style ``Parameters`` section (``Attributes`` for a
dataclass documented by its fields) must name every argument of the signature (``*args``,
``**kwargs`` and private ``_fields`` excepted). Modules still being brought up to the rule are
listed in ``NOT_YET``; a module leaves the list when it passes (the test fails if a listed module
already conforms, so the list only shrinks).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import lft_builders

NOT_YET = {
    "lft_builders.aero.gust", "lft_builders.aero.nastran", "lft_builders.aero.op4", "lft_builders.aero.rfa",
    "lft_builders.aero.table", "lft_builders.aero.theodorsen", "lft_builders.cases.heavy_store.aero",
    "lft_builders.cases.heavy_store.fuel", "lft_builders.cases.heavy_store.model",
    "lft_builders.cases.heavy_store.params", "lft_builders.cases.heavy_store.sweep", "lft_builders.cli",
    "lft_builders.flutter.aeroelastic", "lft_builders.flutter.pk", "lft_builders.flutter.result",
    "lft_builders.flutter.solvers", "lft_builders.gust.loads", "lft_builders.gust.matched",
    "lft_builders.gust.response", "lft_builders.gust.study", "lft_builders.io", "lft_builders.modal",
    "lft_builders.robust.lfts", "lft_builders.robust.mach_fit",
    "lft_builders.robust.margin", "lft_builders.robust.nominal", "lft_builders.robust.parameters",
    "lft_builders.structure.beam", "lft_builders.study.blas", "lft_builders.study.parts",
    "lft_builders.study.report", "lft_builders.study.runner", "lft_builders.study.spec",
}


def _modules():
    for m in pkgutil.walk_packages(lft_builders.__path__, "lft_builders."):
        yield m.name


def _undocumented(mod):
    out = []
    for name in getattr(mod, "__all__", []):
        obj = getattr(mod, name, None)
        if not (inspect.isfunction(obj) or inspect.isclass(obj)) or obj.__module__ != mod.__name__:
            continue
        try:
            sig = inspect.signature(obj)
        except (TypeError, ValueError):
            continue
        params = [p for p, v in sig.parameters.items()
                  if p not in ("self", "cls") and not p.startswith("_")
                  and v.kind not in (v.VAR_POSITIONAL, v.VAR_KEYWORD)]
        doc = inspect.getdoc(obj) or ""
        head = "Parameters\n" if "Parameters\n" in doc else ("Attributes\n" if inspect.isclass(obj) else None)
        section = doc.split(head, 1)[1] if head and head in doc else ""
        missing = [p for p in params if not re.search(r"(^|[\s,])" + re.escape(p) + r"\s*(:|,|$)", section, re.M)]
        if missing:
            out.append((name, missing))
    return out


@pytest.mark.parametrize("name", sorted(_modules()))
def test_public_docstrings_document_every_parameter(name):
    try:
        mod = importlib.import_module(name)
    except ImportError as exc:  # an optional dependency is missing
        pytest.skip(str(exc))
    bad = _undocumented(mod)
    if name in NOT_YET:
        assert bad, f"{name} now documents every parameter: remove it from NOT_YET"
    else:
        assert not bad, f"{name}: parameters missing from the docstrings: {bad}"
