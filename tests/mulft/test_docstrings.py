"""Every public function and class of mulft documents its parameters (numpy style).

Like python-control's docstring test: for every name in every module's ``__all__`` the docstring
has a ``Parameters`` section naming each parameter of the signature (``*args``/``**kwargs`` by
their starred name; ``a, b : ndarray`` lines document several at once). Classes are checked on
their constructor (a dataclass may document its fields under ``Attributes``).
"""

import dataclasses
import importlib
import inspect
import pkgutil
import re

import pytest

import mulft


def _modules():
    out = []
    for info in pkgutil.walk_packages(mulft.__path__, "mulft."):
        out.append(importlib.import_module(info.name))
    return out


def _public():
    seen = {}
    for mod in _modules():
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name, None)
            if inspect.isclass(obj) and issubclass(obj, BaseException):
                continue  # exceptions take the message only
            if (inspect.isfunction(obj) or inspect.isclass(obj)) and obj.__module__ == mod.__name__:
                seen[f"{mod.__name__}.{name}"] = obj
    return sorted(seen.items())


def _documented(doc: str, section: str = "Parameters") -> set:
    """Names on the parameter lines of the ``section`` section."""
    m = re.search(r"\n\s*" + section + r"\n\s*-{3,}\n(.*?)(\n\s*\n\s*[A-Z][a-z]+( [a-z]+)?\n\s*-{3,}\n|\Z)",
                  doc, re.S)
    if not m:
        return set()
    names = set()
    for line in m.group(1).splitlines():
        if line.strip() and not line.startswith(" " * 8) and not line.lstrip().startswith(("-", ">>>")):
            head = line.split(":")[0]
            for part in head.split(","):
                names.add(part.strip())
    return names


def _params(obj):
    target = obj.__init__ if inspect.isclass(obj) else obj
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return []
    out = []
    for p in sig.parameters.values():
        if p.name in ("self", "cls") or p.name.startswith("_"):
            continue
        out.append({p.VAR_POSITIONAL: "*" + p.name, p.VAR_KEYWORD: "**" + p.name}.get(p.kind, p.name))
    return out


PUBLIC = _public()


@pytest.mark.parametrize("qualname, obj", PUBLIC, ids=[q for q, _ in PUBLIC])
def test_parameters_documented(qualname, obj):
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{qualname} has no docstring"
    params = _params(obj)
    if not params:
        return
    documented = _documented("\n" + doc)
    if dataclasses.is_dataclass(obj):  # fields may be documented as Attributes
        documented |= _documented("\n" + doc, "Attributes")
    missing = [p for p in params if p not in documented and p.lstrip("*") not in documented]
    assert not missing, f"{qualname}: parameters {missing} are not in its Parameters section"


def test_no_internal_references_in_docstrings():
    bad = []
    for mod in _modules():
        src = inspect.getsource(mod)
        if re.search(r"DESIGN\.md|seed 0\d\d|the seed\b", src):
            bad.append(mod.__name__)
    assert not bad, f"docstrings cite files users do not have: {bad}"
