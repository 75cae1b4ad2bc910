"""Study files and studies, on the typical section (fast; the heavy-store study is slow-marked).

Independent references: the Hodges & Pierce textbook flutter point (U_f = 2.170 b w_theta with
R.T. Jones' C(k)) and brute-force p-method scans on the corners of the parameter box.
"""

from pathlib import Path

import numpy as np
import pytest

from lft_builders.study.spec import StudyFileError, load_study, parse_study

ROOT = Path(__file__).resolve().parents[2]
TS_TOML = ROOT / "tests" / "data" / "studies" / "typical_section.toml"
A0 = 340.294  # ISA sea-level speed of sound [m/s]
VF_TEXTBOOK = 2.170 * 50.0  # Hodges & Pierce, b = 1 m, w_theta = 50 rad/s


def base(**extra):
    d = {"study": {"case": "typical-section"}}
    for k, v in extra.items():
        d.setdefault(k, {}).update(v)
    return d


# ------------------------------------------------------------------------------ validation


@pytest.mark.parametrize(
    "data, key",
    [
        ({"study": {"case": "typical-section", "colour": 1}}, "[study]: unknown key(s) ['colour']"),
        ({"study": {"case": "typical-section"}, "extra": {}}, "unknown table(s) ['extra']"),
        ({"study": {"case": "nope"}}, "[study] case"),
        ({"study": {}}, "[study] case: missing"),
        ({"model": {}}, "missing table [study]"),
        ({"study": {"case": "goland", "altitude": "3 parsec"}}, "[study] altitude: unknown unit 'parsec'"),
        ({"study": {"case": "goland", "altitude": "3 lb"}}, "[study] altitude: unknown unit 'lb'"),
        ({"study": {"case": "goland", "altitude_m": "300 m"}}, "[study] altitude_m: expected a plain number"),
        ({"study": {"case": "goland", "altitude": "-5 km"}}, "[study] altitude"),
        ({"study": {"case": "goland", "altitude": 1, "altitude_ft": 2}}, "give only one"),
        ({"study": {"case": "heavy-store"}, "robust": {"fuel": "3000 lb", "stiffness": 10}}, "[robust] fuel"),
        (
            {"study": {"case": "heavy-store"}, "robust": {"fuel": "2000 ft", "stiffness": 10}},
            "unknown unit 'ft'",
        ),
        (
            {"study": {"case": "heavy-store"}, "robust": {"fuel": [2500], "fuel_uncertainty": "200 lb"}},
            "[robust] fuel_uncertainty: 2500 +- 200 lb",
        ),
        ({"study": {"case": "typical-section"}, "robust": {"stiffness": "80 %"}}, "[robust] stiffness: 80 %"),
        (
            {"study": {"case": "typical-section"}, "robust": {"damping": [0.03, 0.0]}},
            "[robust] damping: need low",
        ),
        (
            {"study": {"case": "typical-section"}, "robust": {"fuel": 100}},
            "[robust] fuel: only the heavy-store",
        ),
        ({"study": {"case": "typical-section"}, "robust": {}}, "[robust]: no uncertainty"),
        ({"study": {"case": "typical-section"}, "model": {"mach_range": [0.5, 0.2]}}, "[model] mach_range"),
        (
            {"study": {"case": "typical-section"}, "model": {"mach_range": [0.2, 1.5]}},
            "[model] mach_range: 1.5",
        ),
        (
            {"study": {"case": "typical-section"}, "model": {"n_lags": 2.5}},
            "[model] n_lags: expected an integer",
        ),
        (
            {"study": {"case": "typical-section"}, "model": {"mach_range": [0.2, 0.4], "mach_nominal": 0.6}},
            "[model] mach_nominal",
        ),
        (
            {"study": {"case": "typical-section"}, "robust": {"stiffness": 10, "certify": "yes"}},
            "[robust] certify",
        ),
        ({"study": {"case": "typical-section"}, "fuel_sweep": {"fuel": [1]}}, "[fuel_sweep]"),
        (
            {"study": {"case": "typical-section"}, "nominal": {"selected_machs": ["0.3 kg"]}},
            "[nominal] selected_machs: unknown unit 'kg'",
        ),
    ],
)
def test_bad_study_names_the_key(data, key):
    with pytest.raises(StudyFileError) as e:
        parse_study(data)
    assert key in str(e.value)


def test_units_are_converted():
    s = parse_study(
        {
            "study": {"case": "heavy-store", "altitude": "1000 ft"},
            "robust": {
                "fuel": ["907.18474 kg", 1000],
                "fuel_uncertainty": "200 lb",
                "damping": 0.03,
                "stiffness": "10 percent",
            },
            "fuel_sweep": {"fuel": [0, "2600 lb", 1300]},
        }
    )
    assert s.altitude_m == pytest.approx(304.8)
    assert s.robust.fuel_lb == pytest.approx([2000.0, 1000.0])
    assert s.robust.damping == (0.0, 0.03) and s.robust.stiffness_percent == 10.0
    assert s.fuel_sweep_lb == [2600.0, 1300.0, 0.0]  # sorted from full to empty


def test_load_study_errors(tmp_path):
    with pytest.raises(StudyFileError, match="not found"):
        load_study(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[study\ncase = 1")
    with pytest.raises(StudyFileError, match="not valid TOML"):
        load_study(bad)
    f = tmp_path / "s.toml"
    f.write_text('[study]\ncase = "goland"\n[robust]\nstifness = "10 %"\n')
    with pytest.raises(StudyFileError, match=r"s.toml: \[robust\]: unknown key\(s\) \['stifness'\]"):
        load_study(f)


def test_example_heavy_store_toml_is_valid():
    s = load_study(ROOT / "examples" / "heavy_store.toml")
    assert s.case == "heavy-store" and s.robust.fuel_lb == [2000.0, 1000.0]
    assert s.robust.fuel_uncertainty_lb == 200.0 and s.robust.damping == (0.0, 0.03)
    assert s.robust.stiffness_percent == 10.0 and s.altitude_m == 0.0
    assert s.fuel_sweep_lb[0] == 2600.0 and s.fuel_sweep_lb[-1] == 0.0
    assert s.robust.certify and s.robust.certify_pieces >= 1  # the product's headline: mu-certified ends


# ------------------------------------------------------------------------------ the study


@pytest.fixture(scope="module")
def ts_result():
    from lft_builders.study.runner import run_study

    return run_study(TS_TOML)


def test_nominal_comparison_matches_textbook(ts_result):
    nm = ts_result.nominal
    row = nm.speed_rows[0]
    # the typical-section table is incompressible: every method must give the textbook point
    for key in ("pk_tas_mps", "p_tas_mps"):
        assert row[key] == pytest.approx(VF_TEXTBOOK, rel=3e-3)
    mach_ref = VF_TEXTBOOK / A0
    assert len(nm.mach_rows) == 4
    for r in nm.mach_rows:
        assert r["mach"] == pytest.approx(mach_ref, rel=3e-3), r["method"]
    # q-LFT (exact) equals the p-method q on the same RFA; frozen apparent mass differs (seed Table 2)
    q_p, q_exact, q_frozen = (r["q_pa"] for r in nm.q_rows)
    assert q_exact == pytest.approx(q_p, rel=1e-6)
    assert q_p == pytest.approx(0.5 * 1.225 * VF_TEXTBOOK**2, rel=6e-3)
    assert abs(q_frozen / q_p - 1) > 1e-4


def test_robust_row_against_brute_force(ts_result):
    """Table-3 row: extremes on the box corners, confirmed by p-method scans of every corner."""
    import itertools

    from lft_builders.robust.nominal import p_method_scan
    from lft_builders.study.context import StudyContext, structural_parameters

    (row,) = ts_result.robust
    assert row.confirmed and row.contains_nominal
    lo, hi = row.lowest.point.value, row.highest.point.value
    assert lo < row.nominal_mach < hi
    ctx = StudyContext(ts_result.spec)
    case = ctx.case(None)
    structural, _ = structural_parameters(ctx.spec.robust, case, None)
    flt = ctx.mach_lft(case, structural)
    vals = []
    for combo in itertools.product(*[(sp.lower, sp.upper) for sp in structural]):
        st = dict(zip([sp.name for sp in structural], combo))
        vals.append((p_method_scan(flt, 0.12, 0.7, structural=st, n=60).value, st))
    vmin, stmin = min(vals, key=lambda t: t[0])
    vmax, stmax = max(vals, key=lambda t: t[0])
    assert lo == pytest.approx(vmin, rel=1e-6) and hi == pytest.approx(vmax, rel=1e-6)
    assert row.lowest.worst_case == pytest.approx(stmin)
    assert row.highest.worst_case == pytest.approx(stmax)
    # physics: softer, heavier, undamped flutters first
    assert stmin == {"mass": 5.0, "damping": 0.0, "stiffness": -10.0}
    # the classical p-method (RFA interpolated in Mach, perturbed M, C, K) agrees
    for side in ("lowest", "highest"):
        assert abs(row.p_method[side]["difference_percent"]) < 0.1


def test_table3_columns_and_json(ts_result):
    import json

    cols = ts_result.table3
    assert [c["side"] for c in cols] == ["lowest", "highest"]
    for c in cols:
        for k in (
            "mach_flutter",
            "damping_perturbation_g",
            "stiffness_perturbation_percent",
            "mass_perturbation_percent",
            "p_method_agrees",
            "contains_nominal",
        ):
            assert k in c
    d = json.loads(json.dumps(ts_result.to_dict()))
    assert d["checks"] == [
        {"state": "nominal", "worst_cases_confirmed_by_p_method": True, "range_contains_nominal": True}
    ]
    assert "Table 3" in ts_result.summary()


@pytest.mark.slow
def test_heavy_store_example_study(tmp_path):
    """The README's main job (slow): Table 3, Fig. 9, the checks."""
    from lft_builders.study.report import write_report
    from lft_builders.study.runner import run_study

    res = run_study(ROOT / "examples" / "heavy_store.toml")
    files = write_report(res, tmp_path)
    assert Path(files["report"]).is_file()
    assert len(res.table3) == 4
    for r in res.robust:
        assert r.confirmed, r.state
        assert r.contains_nominal, r.state
    fs = res.fuel_sweep
    # seed Fig. 9 trend: dip from FFF to FEF, rise towards EEE (p-k with each state's own modes)
    i_fff, i_fef = list(fs.fuel_lb).index(2600.0), list(fs.fuel_lb).index(1300.0)
    assert fs.pk_mach[i_fef] < fs.pk_mach[i_fff]
    assert np.isnan(fs.pk_mach[-1]) or fs.pk_mach[-1] > fs.pk_mach[i_fef]


def test_blas_thread_limit_restores_and_validates():
    import numpy as np

    from lft_builders.study.blas import blas_thread_limit, openblas_handles
    from lft_builders.study.runner import run_study

    before = [int(g()) for g, _ in openblas_handles()]
    with blas_thread_limit(1):
        assert all(int(g()) == 1 for g, _ in openblas_handles())
        a = np.random.default_rng(0).standard_normal((50, 50))
        w1 = np.sort_complex(np.linalg.eigvals(a))
    assert [int(g()) for g, _ in openblas_handles()] == before
    assert np.allclose(w1, np.sort_complex(np.linalg.eigvals(a)), rtol=1e-10, atol=1e-10)
    with blas_thread_limit(None):
        assert [int(g()) for g, _ in openblas_handles()] == before
    with pytest.raises(ValueError, match="blas_threads"):
        run_study(TS_TOML, blas_threads=0)
