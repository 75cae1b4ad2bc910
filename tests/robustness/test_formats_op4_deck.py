"""Hostile or broken NASTRAN files: an OP4 header claiming a huge matrix, decks that INCLUDE themselves."""

import struct

import numpy as np
import pytest

from lft_builders.aero.bulk_data import DeckError, read_deck
from lft_builders.aero.nastran import read_bulk_aero, read_nastran_gaf
from lft_builders.aero.op4 import OP4Error, read_op4, write_op4


def _ascii_header(path, ncol, nrow, mtype=2, name="BIG"):
    path.write_text(f"{ncol:8d}{nrow:8d}{2:8d}{mtype:8d}{name:<8s}1P,3E23.16\n"
                    f"{1:8d}{1:8d}{2:8d}\n{1.0:23.16E}\n{ncol + 1:8d}{1:8d}{1:8d}\n{1.0:23.16E}\n")
    return path


@pytest.mark.parametrize("mtype, kind", [(2, "real"), (4, "complex")])
def test_op4_ascii_header_larger_than_the_file(tmp_path, mtype, kind):
    p = _ascii_header(tmp_path / "big.op4", 100000, 100000, mtype)
    with pytest.raises(OP4Error, match=rf"big.op4 line 1: matrix 'BIG' header claims 100000x100000 \({kind}, "
                                       r"\d+ MiB dense\) but the file holds only \d+ bytes: corrupt header"):
        read_op4(p)


def test_op4_binary_header_larger_than_the_file(tmp_path):
    def rec(payload):
        n = struct.pack("<i", len(payload))
        return n + payload + n

    p = tmp_path / "big.op4"
    p.write_bytes(rec(struct.pack("<4i", 100000, 100000, 2, 2) + b"BIG     ")
                  + rec(struct.pack("<3i", 100001, 1, 2) + np.ones(1).tobytes()))
    with pytest.raises(OP4Error, match=r"big.op4 byte 0: matrix 'BIG' header claims 100000x100000"):
        read_op4(p)


def test_op4_small_matrices_still_read(tmp_path):
    p = tmp_path / "ok.op4"
    A = np.arange(6.0).reshape(2, 3)
    write_op4(p, {"A": A}, binary=True, endian=">")
    np.testing.assert_array_equal(read_op4(p)["A"][0].data, A)
    with pytest.raises(ValueError, match=r"endian must be '<' \(little\) or '>' \(big\), got 'big'"):
        write_op4(p, {"A": A}, binary=True, endian="big")


DECK = "BEGIN BULK\nAERO,0,,2.0,1.225\nMKAERO1,0.5,,,,,,,,+M\n+M,0.1,0.5\n{include}\nENDDATA\n"


@pytest.mark.parametrize("spelling", ["self.bdf", "./self.bdf", "'./sub/../self.bdf'"])
def test_deck_including_itself(tmp_path, spelling):
    (tmp_path / "sub").mkdir()
    p = tmp_path / "self.bdf"
    p.write_text(DECK.format(include=f"INCLUDE {spelling}"))
    pat = r"INCLUDE cycle: .*self.bdf -> .*self.bdf"
    with pytest.raises(DeckError, match=pat):
        read_deck(p)
    with pytest.raises(DeckError, match=pat):  # the OP4 loader's deck view goes the same way
        read_bulk_aero(p)
    with pytest.raises(DeckError, match=pat):
        read_nastran_gaf(tmp_path / "unused.op4", bdf_path=p)


def test_deck_cycle_names_the_file_chain(tmp_path):
    (tmp_path / "a.inc").write_text("INCLUDE 'b.inc'\n")
    (tmp_path / "b.inc").write_text("INCLUDE 'a.inc'\n")
    top = tmp_path / "top.bdf"
    top.write_text(DECK.format(include="INCLUDE 'a.inc'"))
    with pytest.raises(DeckError, match=r"INCLUDE cycle: \S*a.inc -> \S*b.inc -> \S*a.inc"):
        read_bulk_aero(top)


def test_read_bulk_aero_view_of_the_deck(tmp_path):
    (tmp_path / "m.inc").write_text("MKAERO2,0.8,0.2,0.9,0.3\n")
    top = tmp_path / "top.bdf"
    top.write_text(DECK.format(include="INCLUDE 'm.inc'\nINCLUDE 'm.inc'"))  # twice is no cycle
    out = read_bulk_aero(top)
    assert out["refc"] == 2.0 and out["rhoref"] == 1.225
    assert out["mkaero1"] == [([0.5], [0.1, 0.5])] + [([0.8], [0.2]), ([0.9], [0.3])] * 2
