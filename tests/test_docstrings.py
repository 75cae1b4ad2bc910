"""Every public function and class of mulft and lft_builders documents its parameters (numpy style).

Like python-control's docstring test: for every name in every module's ``__all__`` the docstring
has a ``Parameters`` section naming each parameter of the signature (``*args``/``**kwargs`` by
their starred name; ``a, b : ndarray`` lines document several at once). Classes are checked on
their constructor (a dataclass may document its fields under ``Attributes``). No docstring cites
files that users do not have. Front-end modules still being brought up to the rule are listed in
``NOT_YET``; the list only shrinks (a listed module that conforms fails the test).
"""

import dataclasses
import importlib
import inspect
import pkgutil
import re

import pytest

import lft_builders
import mulft

PACKAGES = (mulft, lft_builders)

NOT_YET = {
    "lft_builders.flutter.result", "lft_builders.flutter.solvers", "lft_builders.study.runner",
    "lft_builders.study.spec",
}


def _modules():
    out = []
    for pkg in PACKAGES:
        for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
            try:
                out.append(importlib.import_module(info.name))
            except ImportError:  # an optional dependency is missing
                continue
    return out


MODULES = _modules()


def _public():
    seen = {}
    for mod in MODULES:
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


def _missing(obj):
    doc = inspect.getdoc(obj) or ""
    documented = _documented("\n" + doc)
    if dataclasses.is_dataclass(obj):  # fields may be documented as Attributes
        documented |= _documented("\n" + doc, "Attributes")
    return [p for p in _params(obj) if p not in documented and p.lstrip("*") not in documented]


def test_both_packages_checked():
    names = {q.split(".")[0] for q, _ in PUBLIC}
    assert names == {"mulft", "lft_builders"}


@pytest.mark.parametrize("qualname, obj", PUBLIC, ids=[q for q, _ in PUBLIC])
def test_parameters_documented(qualname, obj):
    if obj.__module__ in NOT_YET:
        pytest.skip("module listed in NOT_YET")
    assert inspect.getdoc(obj), f"{qualname} has no docstring"
    missing = _missing(obj)
    assert not missing, f"{qualname}: parameters {missing} are not in its Parameters section"


@pytest.mark.parametrize("name", sorted(NOT_YET))
def test_not_yet_list_only_shrinks(name):
    objs = [o for _, o in PUBLIC if o.__module__ == name]
    assert any(_missing(o) or not inspect.getdoc(o) for o in objs), \
        f"{name} now documents every parameter: remove it from NOT_YET"


def test_no_internal_references_in_docstrings():
    bad = [mod.__name__ for mod in MODULES
           if re.search(r"DESIGN\.md|seed 0\d\d|the seed\b", inspect.getsource(mod))]
    assert not bad, f"docstrings cite files users do not have: {bad}"
