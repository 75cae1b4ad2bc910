"""Your own model in: NASTRAN OP4 (QHH / QHHL) + deck + F06, unit systems, modal files; checked
against NASTRAN's own flutter point of the BAH wing (F06 FLUTTER SUMMARY: 394.0 m/s, 3.178 Hz)."""

import struct
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from lft_builders.aero.nastran import OP4Error, read_nastran_gaf, read_op4, write_op4
from lft_builders.cases.user_model import ModelInputError, build_user_model, parse_model_table
from lft_builders.cases.user_sources import f06_flutter_crossings
from lft_builders.flutter import pk_method
from lft_builders.units import unit_system

DATA = Path(__file__).resolve().parents[1] / "data" / "bah_plane"
OP4, BDF, F06 = (str(DATA / f"bah_plane_qhh.{e}") for e in ("op4", "bdf", "f06"))
# exact unit definitions (not the package's table): 1 in = 0.0254 m, 1 lbf = 4.4482216152605 N
IN, LBF = 0.0254, 4.4482216152605
SLINCH = LBF / IN  # kg (lbf s^2 / in)


def _nastran_point():
    cr = [c for c in f06_flutter_crossings(F06, mach=0.2) if c["point"] == 4]
    return cr[0]["speed_mps"], cr[0]["frequency_hz"]


def _pk(case, speeds=None):
    V = case.speeds_mps if speeds is None else speeds
    return pk_method(case.modal, case.table, V, rho_kgm3=case.rho_kgm3, mach=case.mach)


@pytest.fixture(scope="module")
def bah_case():
    spec = parse_model_table({"source": "nastran", "op4": OP4, "bdf": BDF, "f06": F06, "flutter_card": 502,
                              "drop_aero_free": True}, ".")
    return build_user_model(spec)


@pytest.fixture(scope="module")
def bah_pk(bah_case):
    return _pk(bah_case, np.linspace(360.0, 420.0, 7))  # around the crossing (Brent-refined)


def test_f06_flutter_summary_crossing_is_nastrans_point():
    v, f = _nastran_point()
    assert v == pytest.approx(394.0, abs=0.1) and f == pytest.approx(3.178, abs=1e-3)
    # the aero-free points (g ~ 1e-13) are not reported as crossings
    assert {c["point"] for c in f06_flutter_crossings(F06, mach=0.2)} == {4}


def test_bah_from_op4_deck_f06_matches_nastran(bah_case, bah_pk):
    c = bah_case
    assert c.options["modes"] == [1, 2, 3, 4, 6, 7, 8, 9]
    assert [d["mode"] for d in c.options["dropped_modes"]] == [5, 10]
    assert c.rho_kgm3 == 1.225 and c.mach == 0.2 and c.table.b_ref == 2.0 and c.speeds_mps.size == 30
    v, f = _nastran_point()
    assert c.reference["flutter_speed_mps"] == pytest.approx(v)
    fp = bah_pk.flutter
    assert fp.speed_mps == pytest.approx(v, rel=5e-3) and fp.frequency_hz == pytest.approx(f, rel=5e-3)
    assert not fp.k_outside_table and fp.mode_name == "mode 4"
    # F06 modal frequencies are the ones the model was built from
    np.testing.assert_allclose(c.modal.natural_frequencies_hz()[2:],
                               np.array(c.reference["f06_modal_frequencies_hz"])[[2, 3, 5, 6, 7, 8]], rtol=1e-6)


def test_qhhl_single_matrix_layout_reads_like_the_qhh_sequence(tmp_path):
    Qs = [m.data for m in read_op4(OP4)["QHH"]]
    p = tmp_path / "qhhl.op4"
    write_op4(p, {"QHHL": np.hstack(Qs)})  # 10 x 300, NASTRAN's QHHL layout
    a = read_nastran_gaf(OP4, bdf_path=BDF)
    b = read_nastran_gaf(p, bdf_path=BDF, matrix="QHHL")
    np.testing.assert_array_equal(a.Q, b.Q)
    write_op4(p, {"QHHL": np.hstack(Qs[:7])})
    with pytest.raises(ValueError, match=r"1 QHHL matrices of shape\(s\) \[\(10, 70\)\] but the MKAERO cards give 30"):
        read_nastran_gaf(p, bdf_path=BDF, matrix="QHHL")


def test_op4_header_claiming_more_than_the_file_is_rejected_before_allocating(tmp_path):
    p = tmp_path / "huge.op4"
    p.write_text(f"{200000:8d}{200000:8d}{2:8d}{4:8d}QHH     1P,3E23.16\n       1       1       2\n"
                 " 1.0E+00 0.0E+00\n")
    with pytest.raises(OP4Error, match=r"huge\.op4 line 1: matrix 'QHH' header claims 200000x200000 .*not allocated"):
        read_op4(p)

    def rec(b):
        return struct.pack("<i", len(b)) + b + struct.pack("<i", len(b))

    pb = tmp_path / "huge_bin.op4"
    pb.write_bytes(rec(struct.pack("<4i", 100000, 100000, 2, 2) + b"KHH     ")
                   + rec(struct.pack("<3i", 1, 1, 2) + struct.pack("<d", 1.0)))
    with pytest.raises(OP4Error, match=r"huge_bin\.op4 byte 0: matrix 'KHH' header claims 100000x100000"):
        read_op4(pb)


def _bah_in_inches(tmp_path):
    """The BAH wing rewritten in in-lbf-s by hand: OP4 with MHH/KHH/QHH and a large-field deck."""
    a = read_nastran_gaf(OP4, bdf_path=BDF)
    w = np.array([0.0, 0.0, 15.419, 23.587, 54.680, 56.562, 91.148, 139.23, 259.05, 355.36])
    # modal mass 1 kg m^2-type -> slinch; stiffness N/m-type -> lbf/in; Q (per unit q) m -> in
    M, K = np.eye(10) / SLINCH, np.diag(w ** 2) / (LBF / IN)
    Qs = [m.data / IN for m in read_op4(OP4)["QHH"]]
    write_op4(tmp_path / "bah_in.op4", {"MHH": M, "KHH": K, "QHH": Qs}, binary=True)
    rho = 1.225 / (SLINCH / IN ** 3)
    vel = [v / IN for v in np.linspace(360.0, 420.0, 7)]

    def large(name, vals):
        rows = [vals[i:i + 4] for i in range(0, len(vals), 4)] or [[]]
        out = f"{name + '*':<8}" + "".join(f"{v:<16}" for v in rows[0]) + "\n"
        return out + "".join(f"{'*':<8}" + "".join(f"{v:<16}" for v in r) + "\n" for r in rows[1:])

    deck = "BEGIN BULK\n"
    ks = [0.001, 0.05, 0.1, 0.2, 0.5, 1.0, 1.2, 1.5]
    deck += large("MKAERO1", ["0.0", "0.2", "", "", "", "", "", ""] + [repr(k) for k in ks])
    deck += "MKAERO1,0.,0.2,,,,,,,+M2\n+M2,2.0,3.0,4.0,5.0,6.0,7.0,10.\n"
    deck += large("AERO", ["0", "", f"{4.0 / IN:.10g}", f"{rho:.8e}"])
    vv = [f"{v:.8g}" for v in vel]  # free field: 8 data fields per line, then ",+" continuations
    deck += "FLUTTER,9,PK,1,2,3\nFLFACT,1,1.0\nFLFACT,2,0.2\nFLFACT,3," + ",".join(vv[:7]) + ",+\n"
    deck += "".join("+," + ",".join(vv[i:i + 8]) + ",+\n" for i in range(7, len(vv), 8))
    (tmp_path / "bah_in.bdf").write_text(deck + "ENDDATA\n")
    return tmp_path / "bah_in.op4", tmp_path / "bah_in.bdf"


def test_inch_pound_deck_gives_the_same_flutter_point_as_si(tmp_path):
    op4, bdf = _bah_in_inches(tmp_path)
    spec = parse_model_table({"source": "nastran", "op4": str(op4), "bdf": str(bdf), "units": "in-lbf-s"}, ".")
    c = build_user_model(spec)
    assert c.table.b_ref == pytest.approx(2.0) and c.rho_kgm3 == pytest.approx(1.225, rel=1e-9)
    np.testing.assert_allclose(c.speeds_mps, np.linspace(360.0, 420.0, 7), rtol=1e-7)
    fp = _pk(c).flutter
    v, f = _nastran_point()
    assert fp.speed_mps == pytest.approx(v, rel=5e-3) and fp.frequency_hz == pytest.approx(f, rel=5e-3)
    u = unit_system("in-lbf-s")
    assert u.from_si("speed", fp.speed_mps) == pytest.approx(fp.speed_mps / IN)
    assert u.mass_kg == pytest.approx(SLINCH) and unit_system("ft-lbf-s").mass_kg == pytest.approx(14.5939029, rel=1e-8)


def test_matrices_source_npz_mat_csv(tmp_path, bah_pk):
    a = read_nastran_gaf(OP4, bdf_path=BDF).at_mach(0.2)
    w = np.array([0.0, 0.0, 15.419, 23.587, 54.680, 56.562, 91.148, 139.23, 259.05, 355.36])
    np.savez(tmp_path / "modal.npz", M=np.eye(10), K=np.diag(w ** 2))
    scipy.io.savemat(tmp_path / "aero.mat", {"k": a.k, "Q": a.Q, "refc": 4.0, "mach": [0.2]})
    with open(tmp_path / "modal.csv", "w") as fh:
        fh.write("frequency_hz,generalized_mass\n" + "".join(f"{x / (2 * np.pi):.17g},1.0\n" for x in w))
    with open(tmp_path / "aero.csv", "w") as fh:
        fh.write("mach,k,row,col,real,imag\n")
        for ik, k in enumerate(a.k):
            for i in range(10):
                for j in range(10):
                    q = a.Q[0, ik, i, j]
                    fh.write(f"0.2,{k:.17g},{i + 1},{j + 1},{q.real:.17g},{q.imag:.17g}\n")
    common = {"source": "matrices", "density": 1.225, "speeds": np.linspace(360.0, 420.0, 7).tolist(),
              "modes": [1, 2, 3, 4, 6, 7, 8, 9]}
    for modal, aero in (("modal.npz", "aero.mat"), ("modal.csv", "aero.csv")):
        c = build_user_model(parse_model_table(dict(common, modal=modal, aero=aero,
                                                    **({"refc": 4.0} if aero.endswith("csv") else {})), tmp_path))
        fp = _pk(c).flutter
        # same model up to the 5 digits of the hand-typed frequencies (the fixture reads the F06's)
        assert fp.speed_mps == pytest.approx(bah_pk.flutter.speed_mps, rel=1e-4), (modal, aero)


@pytest.mark.parametrize("md, match", [
    ({"source": "abaqus"}, r"\[model\] source: 'abaqus' is not"),
    ({"source": "nastran"}, r"\[model\] op4: missing"),
    ({"source": "nastran", "op4": "nope.op4"}, r"\[model\] op4: file not found: .*nope.op4"),
    ({"source": "nastran", "op4": OP4, "units": "furlong"}, r"\[model\] units: unknown unit system 'furlong'"),
    ({"source": "nastran", "op4": OP4, "modes": [0, 1]}, r"\[model\] modes: expected a list of 1-based"),
    ({"source": "nastran", "op4": OP4, "density": -1.0}, r"\[model\] density: must be positive"),
    ({"source": "nastran", "op4": OP4, "speeds": [300.0, 200.0]}, r"\[model\] speeds: .*strictly increasing"),
    ({"source": "nastran", "op4": OP4, "colour": 1}, r"unknown key\(s\) \['colour'\]"),
])
def test_bad_model_tables(md, match):
    with pytest.raises(ModelInputError, match=match):
        parse_model_table(md, ".")


def test_bad_model_contents():
    with pytest.raises(ModelInputError, match=r"\[model\] modes: mode\(s\) \[11\] do not exist"):
        build_user_model(parse_model_table({"source": "nastran", "op4": OP4, "bdf": BDF, "f06": F06,
                                            "modes": [3, 11], "flutter_card": 502}, "."))
    with pytest.raises(ModelInputError, match=r"\[model\] flutter_card: .*2 FLUTTER cards \[501, 502\]"):
        build_user_model(parse_model_table({"source": "nastran", "op4": OP4, "bdf": BDF, "f06": F06}, "."))
    with pytest.raises(ModelInputError, match=r"\[model\] op4: no KHH in the OP4 and no f06"):
        build_user_model(parse_model_table({"source": "nastran", "op4": OP4, "bdf": BDF, "flutter_card": 502}, "."))
    with pytest.raises(ModelInputError, match=r"\[model\] flutter_card: .*no FLUTTER card 7"):
        build_user_model(parse_model_table({"source": "nastran", "op4": OP4, "bdf": BDF, "f06": F06,
                                            "flutter_card": 7}, "."))


def test_matrices_source_hdf5(tmp_path, bah_pk):
    h5py = pytest.importorskip("h5py")
    a = read_nastran_gaf(OP4, bdf_path=BDF).at_mach(0.2)
    w = np.array([0.0, 0.0, 15.419, 23.587, 54.680, 56.562, 91.148, 139.23, 259.05, 355.36])
    with h5py.File(tmp_path / "modal.h5", "w") as f:
        f["M"], f["K"] = np.eye(10), np.diag(w ** 2)
    with h5py.File(tmp_path / "aero.h5", "w") as f:
        f["k"], f["Q"] = a.k, a.Q[0]
        f.attrs["b_ref"] = 2.0
    c = build_user_model(parse_model_table({"source": "matrices", "modal": "modal.h5", "aero": "aero.h5",
                                            "density": 1.225, "speeds": np.linspace(360.0, 420.0, 7).tolist(),
                                            "modes": [1, 2, 3, 4, 6, 7, 8, 9]}, tmp_path))
    assert c.table.b_ref == 2.0
    assert _pk(c).flutter.speed_mps == pytest.approx(bah_pk.flutter.speed_mps, rel=1e-4)
