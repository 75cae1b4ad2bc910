"""Study-file validation holes: every bad number is refused before computing, naming file, table and key.

Each case used to end in a traceback (OverflowError, bare UnicodeDecodeError) or fail mid-run
without naming the key.
"""

from pathlib import Path

import pytest

from lft_builders.cli import main
from lft_builders.study.runner import run_study
from lft_builders.study.spec import StudyFileError, load_study, parse_study

HEAD = '[study]\ncase = "typical-section"\n'


@pytest.mark.parametrize("body, words", [
    ("[model]\nn_lags = inf\n", "[model] n_lags: must be finite, got inf"),
    ("[model]\nn_lags = -inf\n", "[model] n_lags: must be finite"),
    ("[model]\nn_lags = nan\n", "[model] n_lags: must be finite, got nan"),
    ("[model]\nmach_order = inf\n", "[model] mach_order: must be finite"),
    ("[model]\nn_lags = 2.5\n", "[model] n_lags: expected an integer"),
    ('[robust]\nmass = "5 %"\nmax_evals = inf\n', "[robust] max_evals: must be finite, got inf"),
    ('[robust]\nmass = "5 %"\nmax_evals = nan\n', "[robust] max_evals: must be finite, got nan"),
    ('[robust]\nmass = "5 %"\ncertify_pieces = inf\n', "[robust] certify_pieces: must be finite"),
    ('[robust]\nmass = "5 %"\nmu_points = nan\n', "[robust] mu_points: must be finite"),
    ('[robust]\nmass = "5 %"\nmu_points = 1e9\n', "[robust] mu_points: 1e+09 is out of range"),
    ('[robust]\nmass = nan\n', "[robust] mass: must be finite"),
    ("[robust]\ndamping = [nan, 0.03]\n", "[robust] damping[0]: must be finite, got nan"),
    ('[study]\ncase = "typical-section"\naltitude = "1e999 m"\n', "[study] altitude: must be finite"),
    ('[study]\ncase = "typical-section"\naltitude_m = nan\n', "[study] altitude_m: must be finite"),
    ("[model]\nmach_range = [0.01, 0.98]\n", "[model] mach_range: Mach 0.01 is outside the Mach range [0.1, 0.6]"),
    ("[model]\nmach_range = [0.2, 0.98]\n", "[model] mach_range: Mach 0.98 is outside"),
    ("[model]\nmach_nominal = 0.05\n", "[model] mach_nominal: Mach 0.05 is outside"),
    ("[nominal]\nselected_machs = [0.3, 0.8]\n", "[nominal] selected_machs: Mach 0.8 is outside"),
])
def test_bad_numbers_name_file_table_key(tmp_path, body, words):
    f = tmp_path / "bad.toml"
    f.write_text(body if body.startswith("[study]") else HEAD + body)
    with pytest.raises(StudyFileError) as e:
        load_study(f)
    msg = str(e.value)
    assert msg.startswith("bad.toml: ") and words in msg


def test_single_mach_table_refuses_other_machs(tmp_path):
    f = tmp_path / "bah.toml"
    f.write_text('[study]\ncase = "bah"\n[nominal]\nselected_machs = [0.5]\n')
    with pytest.raises(StudyFileError, match=r"bah.toml: \[nominal\] selected_machs: Mach 0.5 is outside "
                                             r"the Mach range \[0.2, 0.2\] of the bah case"):
        load_study(f)


def test_binary_file_named(tmp_path):
    f = tmp_path / "image.toml"
    f.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe")
    with pytest.raises(StudyFileError, match=r"image.toml: not a TOML text file \(not UTF-8 at byte 0\)"):
        load_study(f)


def test_mach_keys_checked_against_the_built_table_before_computing(monkeypatch):
    """A user model's Mach range is known only once built: checked then, before any flutter run."""
    spec = parse_study({"study": {"case": "typical-section"}})
    spec.mach_range, spec.source = (0.2, 0.95), "mine.toml"  # as if the range were unknown at parse time
    import lft_builders.study.runner as runner

    monkeypatch.setattr(runner, "nominal_comparison", lambda *a, **k: pytest.fail("computed before checking"))
    with pytest.raises(StudyFileError, match=r"mine.toml: \[model\] mach_range: Mach 0.95 is outside the Mach "
                                             r"range \[0.1, 0.6\] of the typical-section model's"):
        run_study(spec)


def test_robust_modes_checked_against_the_model_before_computing(tmp_path, capsys, monkeypatch):
    import lft_builders.study.runner as runner

    monkeypatch.setattr(runner, "nominal_comparison", lambda *a, **k: pytest.fail("computed before checking"))
    f = tmp_path / "modes.toml"
    f.write_text(HEAD + '[robust]\nmass = "5 %"\nmodes = [7]\n')
    assert main(["study", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "modes.toml: [robust] modes: mode 7 is not in the model (modes kept: [1, 2])" in err


def test_folder_given_as_study_file(tmp_path):
    with pytest.raises(StudyFileError, match="is a folder, not a study file"):
        load_study(tmp_path)


def test_cli_binary_file_is_bad_input(tmp_path, capsys):
    f = tmp_path / "x.toml"
    f.write_bytes(bytes(range(128, 256)))
    assert main(["study", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "x.toml: not a TOML text file" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("example, old, new, words", [
    ("hale_flutter.toml", "n_elements = 16", "n_elements = inf", "[wing] n_elements: must be finite, got inf"),
    ("hale_flutter.toml", "n_basis = 8", "n_basis = 2.5", "[design] n_basis: expected an integer, got 2.5"),
    ("hale_flutter.toml", "lower = 1.0", "lower = nan", "[design] variable[0].lower: must be finite, got nan"),
    ("launcher_gust.toml", "n_samples = 4096", "n_samples = 4096.5", "[gust] n_samples: expected an integer"),
    ("launcher_gust.toml", "n_samples = 4096", "n_samples = inf", "[gust] n_samples: must be finite, got inf"),
    ("transonic_wing.toml", "n_phase = 8", "n_phase = 1e400", "[mu_k] n_phase: must be finite, got inf"),
    ("transonic_wing.toml", "max_depth = 2", "max_depth = 2.5", "[mu_k] max_depth: expected an integer"),
    ("transonic_wing.toml", "mass_ratio = 166.28", 'mass_ratio = "heavy"', "[study] mass_ratio: expected a plain"),
    ("transonic_wing.toml", "machs = [0.85, 0.875]", "machs = [0.85, 0.95]",
     "[mu_k] machs: 0.95 is out of range [0.85, 0.875]"),
    ("flying_wing_envelope.toml", "factor = 1.15", "factor = nan", "[envelope] factor: must be finite, got nan"),
])
def test_other_study_files_refuse_bad_numbers_before_computing(capsys, tmp_path, example, old, new, words):
    text = (ROOT / "examples" / example).read_text()
    assert old in text
    f = tmp_path / "edited.toml"
    f.write_text(text.replace(old, new, 1))
    cmd = {"hale_flutter.toml": "optimise", "flying_wing_envelope.toml": "envelope"}.get(example, "study")
    assert main([cmd, str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "edited.toml" in err and words in err and "Traceback" not in err, err
    assert not (tmp_path / "out").exists()
