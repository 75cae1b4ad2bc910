"""aero = "auto" without a working panelaero: strip theory is used, said loudly and recorded.

panelaero is made unavailable by monkeypatching the import: absent (``sys.modules`` entry None) or
installed but broken (a package whose import fails with a shared-library error, as a bad wheel does).
"""

import sys
import warnings

import pytest

from lft_builders.aero.dlm import AeroFallbackWarning, dlm_unavailable
from lft_builders.cases.heavy_store.aero import resolve_aero_source
from lft_builders.cases.registry import load_case
from lft_builders.study.runner import run_study
from lft_builders.study.spec import parse_study

BROKEN = "libgfortran.so.5: cannot open shared object file: No such file or directory"


def _forget_panelaero(monkeypatch):
    for name in [m for m in sys.modules if m == "panelaero" or m.startswith("panelaero.")]:
        monkeypatch.delitem(sys.modules, name)


@pytest.fixture()
def no_panelaero(monkeypatch):
    _forget_panelaero(monkeypatch)
    monkeypatch.setitem(sys.modules, "panelaero", None)  # import panelaero -> ModuleNotFoundError


@pytest.fixture()
def broken_panelaero(monkeypatch, tmp_path):
    _forget_panelaero(monkeypatch)
    pkg = tmp_path / "panelaero"
    pkg.mkdir()
    (pkg / "__init__.py").write_text(f"raise ImportError({BROKEN!r})\n")
    monkeypatch.syspath_prepend(str(tmp_path))


def test_absent_panelaero_falls_back_with_a_warning(no_panelaero):
    assert "pip install 'mulft[dlm]'" in dlm_unavailable()
    with pytest.warns(AeroFallbackWarning, match=r"aero = 'auto': the doublet lattice is unavailable.*strip theory"):
        used, why = resolve_aero_source("auto")
    assert used == "strip" and "panelaero" in why


def test_broken_panelaero_reports_its_real_import_error(broken_panelaero):
    why = dlm_unavailable()
    assert "panelaero is installed but does not import" in why and BROKEN in why
    with pytest.warns(AeroFallbackWarning, match="libgfortran"):
        assert resolve_aero_source("auto")[0] == "strip"


def test_every_fallback_warns(no_panelaero):
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        for _ in range(2):
            resolve_aero_source("auto")
    assert sum(issubclass(w.category, AeroFallbackWarning) for w in got) == 2


def test_explicit_methods_never_warn(no_panelaero):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert resolve_aero_source("strip") == ("strip", None)
        assert resolve_aero_source("dlm") == ("dlm", None)  # fails later, loudly, if it cannot run


def test_case_records_the_method_used(no_panelaero):
    with pytest.warns(AeroFallbackWarning):
        case = load_case("heavy-store", aero="auto")
    assert case.options["aero"] == "strip" and case.options["aero_requested"] == "auto"
    assert "panelaero" in case.options["aero_fallback"] and "strip" in case.table.source
    other = case.with_fuel(1000.0)  # keeps the method used, no second fallback
    assert other.options["aero"] == "strip" and other.options["aero_fallback"] is None


def test_study_report_and_summary_record_the_method_used(no_panelaero):
    spec = parse_study({"study": {"case": "heavy-store", "aero": "auto"}})
    with pytest.warns(AeroFallbackWarning):
        res = run_study(spec, parts=())
    d = res.to_dict()
    assert d["study"]["aero"] == "auto"  # the request
    assert d["aero"]["requested"] == "auto" and d["aero"]["used"] == "strip"  # what ran
    assert "doublet lattice is unavailable" in d["aero"]["fallback"]
    assert any("strip theory is used" in n for n in d["notes"])
    text = res.summary()
    assert "aerodynamics strip" in text and "NOT the requested 'auto'" in text

