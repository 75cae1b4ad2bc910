"""`mulft study examples/bah_wing.toml` and `mulft flutter --op4 ...` against NASTRAN's BAH flutter
point (F06 FLUTTER SUMMARY, subcase 2: 394.0 m/s, 3.178 Hz)."""

import json
from pathlib import Path

import pytest

from lft_builders.cli import main
from lft_builders.study.runner import run_study
from lft_builders.study.spec import StudyFileError, load_toml, parse_study

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "bah_wing.toml"
DATA = ROOT / "tests" / "data" / "bah_plane"
V_NASTRAN, F_NASTRAN = 394.0, 3.178


def _run(capsys, *argv):
    rc = main(list(argv) + ["--json"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


def test_cli_flutter_on_op4_deck_f06_matches_nastran(capsys):
    d = _run(capsys, "flutter", "--op4", str(DATA / "bah_plane_qhh.op4"), "--bdf", str(DATA / "bah_plane_qhh.bdf"),
             "--f06", str(DATA / "bah_plane_qhh.f06"), "--flutter-card", "502", "--method", "pk",
             "--speeds", "360:420:7", "--units", "m-N-s")
    fp = d["flutter_points"][0]
    assert fp["speed_mps"] == pytest.approx(V_NASTRAN, rel=5e-3)
    assert fp["frequency_hz"] == pytest.approx(F_NASTRAN, rel=5e-3)
    assert fp["mechanism"]["branch"] == "mode 4" and d["warnings"] == []
    assert d["model"]["reference"]["flutter_speed_mps"] == pytest.approx(V_NASTRAN, abs=0.1)


def test_cli_errors_name_the_flag(capsys):
    rc = main(["flutter", "--op4", str(DATA / "bah_plane_qhh.op4"), "--method", "pk"])
    assert rc == 2 and "--refc: missing" in capsys.readouterr().err
    rc = main(["flutter", "--op4", str(DATA / "nope.op4")])
    assert rc == 2 and "--op4: file not found" in capsys.readouterr().err
    rc = main(["flutter", "--op4", str(DATA / "bah_plane_qhh.op4"), "--bdf", str(DATA / "bah_plane_qhh.bdf"),
               "--speeds", "1:x:3"])
    assert rc == 2 and "--speeds: cannot read" in capsys.readouterr().err


def test_study_file_user_model_validation(tmp_path):
    data = load_toml(EXAMPLE)
    spec = parse_study(data, base_dir=EXAMPLE.parent)
    assert spec.case == "user" and spec.user_model.modes == [1, 2, 3, 4, 6, 7, 8] and spec.robust.modes == [3, 4]
    bad = dict(data, study=dict(data["study"], case="goland"))
    with pytest.raises(StudyFileError, match="give either case or"):
        parse_study(bad, base_dir=EXAMPLE.parent)
    bad = dict(data, model=dict(data["model"], op4="missing.op4"))
    with pytest.raises(StudyFileError, match=r"\[model\] op4: file not found"):
        parse_study(bad, base_dir=EXAMPLE.parent)


def test_study_user_part_matches_nastran():
    data = load_toml(EXAMPLE)
    data.pop("robust")
    data["model"]["speeds"] = {"from": 360.0, "to": 420.0, "n": 7}
    res = run_study(parse_study(data, base_dir=EXAMPLE.parent), parts=("robust",))
    um = res.user_model
    fp = um.pk.flutter
    assert fp.speed_mps == pytest.approx(V_NASTRAN, rel=5e-3) and fp.frequency_hz == pytest.approx(F_NASTRAN, rel=5e-3)
    c = um.comparison
    assert abs(c["speed_difference_percent"]) < 0.5 and abs(c["frequency_difference_percent"]) < 0.5
    assert "flutter mode: branch mode 4" in um.summary()
    json.dumps(res.to_dict())


@pytest.mark.slow
def test_example_study_end_to_end(tmp_path, capsys):
    d = _run(capsys, "study", str(EXAMPLE), "--out", str(tmp_path))
    rep = json.loads((tmp_path / "report.json").read_text())
    um = rep["user_model"]
    assert abs(um["comparison"]["speed_difference_percent"]) < 0.5
    assert abs(um["comparison"]["frequency_difference_percent"]) < 0.5
    r = um["robust"]
    assert r["lowest"]["speed_mps"] <= um["flutter_point"]["speed_mps"] <= r["highest"]["speed_mps"]
    assert r["lowest"]["certified"] is False and "no stable start" in r["certification"]
    assert (tmp_path / "vg_vf_root_locus.png").is_file() and (tmp_path / "flutter_mode.csv").is_file()
    assert d["report"]["report"].endswith("report.json")


@pytest.mark.slow
def test_cli_margin_on_op4(capsys):
    d = _run(capsys, "margin", "--op4", str(DATA / "bah_plane_qhh.op4"), "--bdf", str(DATA / "bah_plane_qhh.bdf"),
             "--f06", str(DATA / "bah_plane_qhh.f06"), "--flutter-card", "502", "--speeds", "300:450:16",
             "--uncertain", "stiffness=5,damping=0:0.02", "--robust-modes", "3,4")
    r = d["robust"]
    assert r["lowest"]["speed_mps"] <= r["nominal_speed_mps"] <= r["highest"]["speed_mps"]


@pytest.mark.slow
def test_certified_path_on_a_stable_user_model(tmp_path):
    """The Hodges-Pierce section from lft_builders.io files (source = "matrices"): stable at low q,
    so the dynamic-pressure LFT certificate applies; checked against the p-method (direct state
    space) at the worst corner: no flutter below the certified q at that speed."""
    import numpy as np

    from lft_builders import io
    from lft_builders.cases.user_model import build_user_model, parse_model_table
    from lft_builders.flutter.solvers import p_method
    from lft_builders.robust.lfts import stiffness_parameter
    from lft_builders.structure.typical_section import TypicalSection
    from lft_builders.study.spec import RobustSpec, StudySpec
    from lft_builders.study.user_parts import robust_speed_search
    from types import SimpleNamespace

    ts = TypicalSection.hodges_pierce(b_m=1.0, omega_theta_rad=50.0, rho_kgm3=1.225)
    io.save(tmp_path / "m.npz", ts.modal_model())
    io.save(tmp_path / "a.npz", ts.gaf_table(np.linspace(0, 2, 41), theodorsen="jones"))
    case = build_user_model(parse_model_table({"source": "matrices", "modal": "m.npz", "aero": "a.npz",
                                               "density": 1.225, "speeds": {"from": 60.0, "to": 160.0, "n": 26}},
                                              tmp_path, n_lags=2))
    case.rfa_options["betas"] = [0.0455, 0.3]
    spec = StudySpec(case="user")
    spec.robust = RobustSpec(stiffness_percent=5.0, certify=True, modes=[2])
    r = robust_speed_search(SimpleNamespace(spec=spec), case, 1.225)
    lo = r["lowest"]
    assert lo["certified"] and r["highest"]["speed_mps"] > lo["speed_mps"]
    c = lo["certificate"]
    assert c["q_lower_bound_pa"] <= c["q_upper_bound_pa"] <= c["q_at_rho_pa"] * 1.01
    for pct in (-5.0, 5.0):
        sp = stiffness_parameter(case.modal, percent=5.0, modes=["mode 2"])
        M, C, K = sp.apply(case.modal.M, case.modal.C, case.modal.K, pct)
        from lft_builders.modal import ModalModel

        mm = ModalModel(M, K, C)
        q = np.linspace(0.05, 2.0, 80) * c["q_at_rho_pa"]
        fp = p_method(mm, case.rfa(), q_pa=q, speed_mps=c["speed_mps"]).flutter
        assert fp is None or fp.q_pa >= c["q_lower_bound_pa"] * (1 - 1e-9)


def test_match_point_user_model_runs_the_mach_lft_rows_like_the_embedded_case(tmp_path):
    """The typical section's own modal model and Mach table written with lft_builders.io and read
    back as a user model (match_point = true): the Table-3 robust rows (Mach LFT, stiffness on the
    pitch coordinate) equal those of the embedded case, each confirmed by the p-method."""
    from lft_builders import io
    from lft_builders.cases.registry import load_case

    c = load_case("typical-section")
    io.save(tmp_path / "m.npz", c.modal)
    io.save(tmp_path / "a.npz", c.table)
    robust = {"stiffness": "10 %", "modes": [2]}
    emb = run_study(parse_study({"study": {"case": "typical-section"}, "robust": robust}), parts=("robust",))
    spec = parse_study({"study": {"altitude": "0 m"}, "robust": robust,
                        "model": {"source": "matrices", "modal": "m.npz", "aero": "a.npz", "match_point": True,
                                  "n_lags": 2}}, base_dir=tmp_path)
    usr = run_study(spec, parts=("robust",))
    for a, b in zip(emb.table3, usr.table3):
        assert b["mach_flutter"] == pytest.approx(a["mach_flutter"], rel=1e-5)
        assert b["p_method_agrees"]
    assert usr.user_model.pk.flutter.mechanism["rigid_body"] == []
    with pytest.raises(StudyFileError, match="differs from the"):
        parse_study({"study": {"altitude": "1000 m"}, "model": {"source": "matrices", "modal": "m.npz",
                     "aero": "a.npz", "match_point": True, "altitude_m": 0.0}}, base_dir=tmp_path)
