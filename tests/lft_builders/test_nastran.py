"""OP4 reader/writer, NASTRAN GAF loader, deck and F06 parsers."""

import struct
from pathlib import Path

import numpy as np
import pytest

from lft_builders.aero.nastran import (
    OP4Error,
    read_bulk_aero,
    read_f06_eigenvalues,
    read_f06_flutter_summary,
    read_nastran_gaf,
    read_nastran_modal,
    read_op4,
    write_op4,
)

DATA = Path(__file__).resolve().parents[1] / "data" / "bah_plane"
OP4 = DATA / "bah_plane_qhh.op4"
BDF = DATA / "bah_plane_qhh.bdf"
F06 = DATA / "bah_plane_qhh.f06"


def test_licence_travels_with_data():
    assert (DATA / "LICENSE-pyNastran.md").is_file()


def test_bah_op4_contents_match_file_text():
    m = read_op4(OP4)
    assert list(m) == ["QHH"] and len(m["QHH"]) == 30
    q0 = m["QHH"][0]
    assert q0.shape == (10, 10) and q0.matrix_type == 4 and q0.storage == "dense"
    # first column, first two entries as printed in the file (5E16.9 fields)
    assert q0.data[0, 0] == complex(-7.207785778e-04, -2.555991306e-05)
    assert q0.data[1, 0] == complex(3.935060068e-03, 8.960430340e-06)
    # row 1 of column 2 is the 11th number pair of the second column record
    assert q0.data[0, 1] == complex(2.129124512e-05, 2.016509030e-06)


def _random(rng, shape, cplx, density=0.4):
    A = rng.standard_normal(shape) * (rng.random(shape) < density)
    if cplx:
        A = A + 1j * rng.standard_normal(shape) * (A != 0)
    A[:, 1] = 0.0  # a null column
    return A


@pytest.mark.parametrize("binary", [False, True])
@pytest.mark.parametrize("storage", ["dense", "sparse", "bigmat"])
@pytest.mark.parametrize("cplx", [False, True])
@pytest.mark.parametrize("precision", ["double", "single"])
def test_roundtrip(tmp_path, binary, storage, cplx, precision):
    rng = np.random.default_rng(1)
    A = _random(rng, (7, 5), cplx)
    B = _random(rng, (4, 4), cplx)
    p = tmp_path / "m.op4"
    write_op4(p, {"A": A, "B": [B, 2 * B]}, binary=binary, storage=storage, precision=precision)
    m = read_op4(p)
    tol = 1e-6 if precision == "single" else 1e-14
    np.testing.assert_allclose(m["A"][0].data, A, atol=tol * 10, rtol=tol)
    np.testing.assert_allclose(m["B"][1].data, 2 * B, atol=tol * 10, rtol=tol)
    assert m["A"][0].storage == storage
    assert read_op4(p, "b")["B"][0].shape == (4, 4)


def test_binary_built_by_hand_from_the_format_spec(tmp_path):
    """Fortran records: header (NCOL, NROW, FORM, TYPE, NAME*8), columns (ICOL, IROW, NW, data)."""
    def rec(b):
        return struct.pack("<i", len(b)) + b + struct.pack("<i", len(b))

    raw = rec(struct.pack("<4i", 3, 2, 2, 2) + b"X       ")
    raw += rec(struct.pack("<3i", 1, 2, 2) + struct.pack("<d", 5.0))          # X[1,0] = 5 (dense)
    # column 3, sparse: packed string header IS = IROW + 65536 (L + 1), L = 4 words (2 doubles)
    raw += rec(struct.pack("<3i", 3, 0, 5) + struct.pack("<i", 1 + 65536 * 5) + struct.pack("<2d", 1.0, 2.0))
    raw += rec(struct.pack("<3i", 4, 1, 2) + struct.pack("<d", 1.0))
    p = tmp_path / "x.op4"
    p.write_bytes(raw)
    X = read_op4(p)["X"][0].data
    assert X.tolist() == [[0.0, 0.0, 1.0], [5.0, 0.0, 2.0]]
    # big-endian version of the same file
    def brec(b):
        return struct.pack(">i", len(b)) + b + struct.pack(">i", len(b))
    raw = brec(struct.pack(">4i", 1, 1, 1, 1) + b"Y       ") + brec(struct.pack(">3i", 1, 1, 1) +
                                                                    struct.pack(">f", 3.5))
    raw += brec(struct.pack(">3i", 2, 1, 1) + struct.pack(">f", 1.0))
    p.write_bytes(raw)
    assert read_op4(p)["Y"][0].data.tolist() == [[3.5]]


ASCII_SPARSE = """\
       3       3       6       2EYE3    1P,3E23.16
       1       0       3
  196609
 1.0000000000000000E+00
       3       0       5
  327682
 2.0000000000000000E+00 3.0000000000000000E+00
       4       1       1
 1.0000000000000000E+00
"""


def test_ascii_sparse_written_by_hand(tmp_path):
    p = tmp_path / "s.op4"
    p.write_text(ASCII_SPARSE)
    A = read_op4(p)["EYE3"][0]
    assert A.storage == "sparse" and A.form == 6
    assert A.data.tolist() == [[1.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.0, 0.0, 3.0]]


def test_bad_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.op4"):
        read_op4(tmp_path / "nope.op4")
    lines = OP4.read_text().splitlines()
    p = tmp_path / "trunc.op4"
    p.write_text("\n".join(lines[:40]) + "\n")
    with pytest.raises(OP4Error, match=r"trunc\.op4.*'QHH'.*truncated"):
        read_op4(p)
    garbled = list(lines)
    garbled[3] = garbled[3][:20] + "xx" + garbled[3][22:]
    p.write_text("\n".join(garbled) + "\n")
    with pytest.raises(OP4Error, match=r"'QHH' column 1.*cannot read number"):
        read_op4(p)
    with pytest.raises(KeyError, match=r"\['KHH'\] not found"):
        read_op4(OP4, ["QHH", "KHH"])
    pb = tmp_path / "b.op4"
    write_op4(pb, {"A": np.eye(3)}, binary=True)
    raw = pb.read_bytes()
    pb.write_bytes(raw[:-10])
    with pytest.raises(OP4Error, match="truncated or garbled"):
        read_op4(pb)
    with pytest.raises(ValueError, match="NaN"):
        write_op4(pb, {"A": np.array([[np.nan]])})


def test_pynastran_cross_check(tmp_path):
    op4mod = pytest.importorskip("pyNastran.op4.op4")
    theirs = op4mod.read_op4(str(OP4))["QHH"].data
    ours = read_op4(OP4)["QHH"]
    assert len(theirs) == len(ours) == 30
    for a, b in zip(theirs, ours):
        np.testing.assert_array_equal(np.asarray(a), b.data)
    rng = np.random.default_rng(2)
    A = _random(rng, (6, 4), True)
    R = _random(rng, (5, 5), False)
    for binary in (True, False):
        p = tmp_path / f"ours{binary}.op4"
        write_op4(p, {"A": A, "R": R}, binary=binary)
        t = op4mod.read_op4(str(p))
        np.testing.assert_allclose(np.asarray(t["A"].data), A, rtol=1e-14)
        np.testing.assert_allclose(np.asarray(t["R"].data), R, rtol=1e-14)
    # pyNastran 1.4.1's binary writer emits malformed records (column markers packed as doubles,
    # no trailing record lengths), so only its ASCII writer is used as a reference here
    q = tmp_path / "theirs.op4"
    A, R = A + 0.5, R + 0.5  # (its dense writer also trips on null columns)
    op4mod.write_op4(str(q), {"A": (2, A), "R": (2, R)}, is_binary=False)
    m = read_op4(q)
    np.testing.assert_allclose(m["A"][0].data, A, rtol=1e-14)
    np.testing.assert_allclose(m["R"][0].data, R, rtol=1e-14)


def test_deck_and_f06():
    deck = read_bulk_aero(BDF)
    assert deck["refc"] == 4.0 and deck["rhoref"] == 1.225
    assert deck["mkaero1"] == [([0.0, 0.2], [0.001, 0.05, 0.1, 0.2, 0.5, 1.0, 1.2, 1.5]),
                               ([0.0, 0.2], [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 10.0])]
    e = read_f06_eigenvalues(F06)
    # robust_flutter.md section 11.3 list of modal frequencies
    ref = [0, 0, 15.419, 23.587, 54.680, 56.562, 91.148, 139.23, 259.05, 355.36]
    np.testing.assert_allclose(e["radians"], ref, atol=2e-3)
    np.testing.assert_allclose(e["generalized_mass"], 1.0)
    fs = read_f06_flutter_summary(F06)
    sub2 = [f for f in fs if f["mach"] == 0.2]
    assert len(sub2) == 10 and sub2[3]["velocity"].size == 30
    assert sub2[3]["damping"][25] == pytest.approx(-1.4868e-3, rel=1e-3)  # README: 392.07 m/s


def test_gaf_mkaero_order_on_bah():
    t = read_nastran_gaf(OP4, bdf_path=BDF)
    assert t.Q.shape == (2, 15, 10, 10) and t.b_ref == 2.0
    np.testing.assert_array_equal(t.mach, [0.0, 0.2])
    # Mach 0 and Mach 0.2 differ by a few % at most (Prandtl-Glauert 1/sqrt(1-0.04) = 1.02):
    low = t.k <= 1.5  # (compressibility grows with k; at k <= 1.5 the change is below 5 %)
    rel = np.linalg.norm(t.Q[1] - t.Q[0], axis=(1, 2)) / np.linalg.norm(t.Q[1], axis=(1, 2))
    assert rel[low].max() < 0.05
    # the "k outer, Mach inner" reading of the same file gives nonsense (neighbours mixed up)
    raw = np.stack([m.data for m in read_op4(OP4)["QHH"]])
    wrong = np.concatenate([raw[:16].reshape(8, 2, 10, 10).transpose(1, 0, 2, 3),
                            raw[16:].reshape(7, 2, 10, 10).transpose(1, 0, 2, 3)], axis=1)
    rel_w = np.linalg.norm(wrong[1] - wrong[0], axis=(1, 2)) / np.linalg.norm(wrong[1], axis=(1, 2))
    assert rel_w[low].max() > 0.2
    # explicit cards give the same table
    t2 = read_nastran_gaf(OP4, mkaero=read_bulk_aero(BDF)["mkaero1"], refc_m=4.0)
    np.testing.assert_array_equal(t2.Q, t.Q)


def test_gaf_bad_input(tmp_path):
    with pytest.raises(ValueError, match="30 QHH matrices .* but the MKAERO cards give 16"):
        read_nastran_gaf(OP4, k=[0.001, 0.05, 0.1, 0.2, 0.5, 1.0, 1.2, 1.5], mach=[0.0, 0.2], refc_m=4.0)
    with pytest.raises(ValueError, match="REFC"):
        read_nastran_gaf(OP4, mkaero=read_bulk_aero(BDF)["mkaero1"])
    with pytest.raises(KeyError, match="QHHL"):
        read_nastran_gaf(OP4, bdf_path=BDF, matrix="QHHL")
    p = tmp_path / "q.op4"
    write_op4(p, {"QHH": [np.eye(2) + 0j] * 3})
    with pytest.raises(ValueError, match="incomplete"):
        read_nastran_gaf(p, mkaero=[([0.0], [0.1, 0.2]), ([0.5], [0.1])], refc_m=1.0)


def test_modal_from_op4(tmp_path):
    p = tmp_path / "mk.op4"
    write_op4(p, {"MHH": np.eye(2), "KHH": np.diag([4.0, 9.0]), "BHH": np.diag([0.1, 0.2])})
    mm = read_nastran_modal(p)
    np.testing.assert_allclose(mm.natural_frequencies_rad(), [2.0, 3.0])
    np.testing.assert_allclose(mm.C, np.diag([0.1, 0.2]))
    write_op4(p, {"MHH": np.eye(2)})
    with pytest.raises(KeyError, match="KHH not found"):
        read_nastran_modal(p)
