"""NASTRAN bulk-data deck reader on generated decks (every format the cards come in) and the BAH deck."""

import os
from pathlib import Path

import numpy as np
import pytest

from lft_builders.aero.bulk_data import DeckError, nastran_float, read_deck
from lft_builders.aero.nastran import read_f06_flutter_summary

DATA = Path(__file__).resolve().parents[1] / "data" / "bah_plane"
KS = [0.001, 0.05, 0.1, 0.2, 0.5, 1.0, 1.2, 1.5]


def _write(d, name, text):
    p = Path(d) / name
    p.write_text(text)
    return str(p)


def _small(*fields):
    """One small-field line: 8-character fields."""
    return "".join(f"{str(f):<8}" for f in fields).rstrip() + "\n"


def _large(*fields, cont=False):
    """One large-field line: an 8-character name field and 16-character fields."""
    return f"{'*' if cont else fields[0]:<8}" + "".join(f"{str(f):<16}" for f in fields[1:]).rstrip() + "\n"


def test_small_field_with_continuation_markers(tmp_path):
    text = ("BEGIN BULK\n" + _small("MKAERO1", "0.0", "0.2", "", "", "", "", "", "", "+MK1")
            + _small("+MK1", *KS) + _small("AERO", "0", "", "4.0", "1.225", "1") + "ENDDATA\n")
    deck = read_deck(_write(tmp_path, "a.bdf", text))
    assert deck.pairs() == [(m, k) for m in (0.0, 0.2) for k in KS]
    assert deck.refc == 4.0 and deck.rhoref == 1.225


def test_large_field_cards_and_star_continuations(tmp_path):
    text = (_large("MKAERO1*", "0.3", "0.5") + _large("", "", "", "", "", cont=True)
            + _large("", "0.05", "0.1", "0.2", "0.4", cont=True) + _large("", "1.0", cont=True)
            + _large("AERO*", "0", "", "2.5", "1.1-3"))
    deck = read_deck(_write(tmp_path, "b.bdf", text))
    assert deck.pairs() == [(m, k) for m in (0.3, 0.5) for k in (0.05, 0.1, 0.2, 0.4, 1.0)]
    assert deck.refc == 2.5 and deck.rhoref == pytest.approx(1.1e-3)


def test_free_field_blank_and_plus_continuations_mkaero2_and_flfact(tmp_path):
    text = ("MKAERO2,0.5,0.1,0.5,0.2,0.7,0.1,0.7,0.2,+\n+,0.7,0.4\n"
            "MKAERO1,0.8,,,,,,,,\n,0.3,0.6\n"
            "FLFACT,1,1.0\nFLFACT,2,0.5\nFLFACT,3,100.,150.,200.,250.,300.,350.,400.,+F\n+F,450.,500.\n"
            "FLFACT,4,10.0,THRU,20.0,5\nFLFACT,5,1.0,THRU,2.0,3,1.2\n"
            "FLUTTER,7,PK,1,2,3,L,3\nAERO,,,1.0,1.225\n")
    deck = read_deck(_write(tmp_path, "c.bdf", text))
    assert deck.mkaero[0] == [(0.5, 0.1), (0.5, 0.2), (0.7, 0.1), (0.7, 0.2), (0.7, 0.4)]
    assert deck.mkaero[1] == [(0.8, 0.3), (0.8, 0.6)]
    assert deck.flfact[3] == [100.0 + 50 * i for i in range(9)]
    # THRU with FMID in the middle: equally spaced
    np.testing.assert_allclose(deck.flfact[4], [10.0, 12.5, 15.0, 17.5, 20.0])
    # NASTRAN's THRU formula (QRG, FLFACT): f_i = [F1 (FNF - FMID)(NF - i) + FNF (FMID - F1)(i - 1)]
    #                                            / [(FNF - FMID)(NF - i) + (FMID - F1)(i - 1)]
    f1, fnf, fmid, nf = 1.0, 2.0, 1.2, 3
    ref = [(f1 * (fnf - fmid) * (nf - i) + fnf * (fmid - f1) * (i - 1))
           / ((fnf - fmid) * (nf - i) + (fmid - f1) * (i - 1)) for i in range(1, nf + 1)]
    np.testing.assert_allclose(deck.flfact[5], ref)
    fc = deck.flutter_card()
    assert fc.method == "PK" and fc.machs == [0.5] and fc.density_ratios == [1.0] and fc.nvalue == 3
    assert fc.velocities[-1] == 500.0


def test_include_relative_paths_quoted_and_split_names(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    _write(sub, "aero.inc", "AERO,0,,3.0,1.0\nINCLUDE 'more.inc'\n")
    _write(sub, "more.inc", "MKAERO1,0.1\n+,0.2\n")
    top = _write(tmp_path, "top.bdf", "SOL 145\nCEND\nSUBCASE 1\n  FMETHOD = 9\nBEGIN BULK\n"
                                      "INCLUDE 'sub/\n aero.inc'\nPARAM,LMODES,6\nENDDATA\nAERO,0,,99.,1.\n")
    deck = read_deck(top)
    assert deck.refc == 3.0 and deck.pairs() == [(0.1, 0.2)] and deck.fmethods == [9]
    assert deck.params == {"LMODES": "6"} and len(deck.files) == 3


def test_include_cycle_is_found_through_a_symlink(tmp_path):
    _write(tmp_path, "a.inc", "INCLUDE 'b.inc'\n")
    _write(tmp_path, "b.inc", "MKAERO1,0.1\n+,0.2\nINCLUDE 'link.inc'\n")
    os.symlink(tmp_path / "a.inc", tmp_path / "link.inc")
    top = _write(tmp_path, "top.bdf", "INCLUDE 'a.inc'\n")
    with pytest.raises(DeckError, match="INCLUDE cycle: .*a.inc -> .*b.inc -> .*a.inc"):
        read_deck(top)
    # the same file included twice (no cycle) is fine
    _write(tmp_path, "m.inc", "MKAERO1,0.1\n+,0.2\n")
    deck = read_deck(_write(tmp_path, "twice.bdf", "INCLUDE 'm.inc'\nINCLUDE 'm.inc'\n"))
    assert len(deck.mkaero) == 2


@pytest.mark.parametrize("text, match", [
    ("MKAERO1,0.1,zz\n+,0.2\n", r"bad.bdf line 1: MKAERO1: field 3 \(Mach\): cannot read 'zz'"),
    ("MKAERO1,0.1\n", "line 1: MKAERO1: needs at least one Mach number and one reduced frequency"),
    ("+C,0.1\n", "line 1: continuation line '\\+C' without a parent card"),
    ("MKAERO1,0.1\n+,0.2\nFLUTTER,1,PK,1,2,3\nFLFACT,1,1.\n", r"line 3: FLUTTER: field 5 \(MACH\) refers to FLFACT 2"),
    ("MKAERO2,0.1,0.2,0.3\n", "line 1: MKAERO2: pair 2 has a Mach number without k"),
    ("AERO,0,,-1.0,1.2\nMKAERO1,0.1\n+,0.2\n", "line 1: AERO: REFC and RHOREF must be positive"),
    ("FLFACT,1,1.,THRU,2.,1\n", "line 1: FLFACT: THRU form needs NF >= 2"),
    ("PARAM,LMODES,6\n", "no MKAERO1 or MKAERO2 card"),
    ("INCLUDE 'nowhere.inc'\n", "deck file not found: .*nowhere.inc \\(included from .*bad.bdf\\)"),
])
def test_bad_decks_name_file_line_and_card(tmp_path, text, match):
    with pytest.raises(DeckError, match=match):
        read_deck(_write(tmp_path, "bad.bdf", text))


def test_missing_deck_and_ambiguous_flutter_card(tmp_path):
    with pytest.raises(DeckError, match="deck file not found"):
        read_deck(tmp_path / "none.bdf")
    deck = read_deck(DATA / "bah_plane_qhh.bdf")
    with pytest.raises(DeckError, match="2 FLUTTER cards"):
        deck.flutter_card()
    with pytest.raises(DeckError, match="no FLUTTER card 7"):
        deck.flutter_card(7)


def test_nastran_number_forms():
    assert nastran_float("1.5-3") == 1.5e-3 and nastran_float("-.5+2") == -50.0
    assert nastran_float("2.D1") == 20.0 and nastran_float("3") == 3.0
    with pytest.raises(ValueError):
        nastran_float("1.2.3")


def test_bah_deck_against_its_f06():
    """The deck's FLUTTER 502 sweep is the one NASTRAN printed in the F06's FLUTTER SUMMARY."""
    deck = read_deck(DATA / "bah_plane_qhh.bdf")
    assert len(deck.pairs()) == 30 and deck.refc == 4.0 and deck.rhoref == 1.225
    assert deck.fmethods == [501, 502] and len(deck.files) == 4
    fc = deck.flutter_card(502)
    f06 = [t for t in read_f06_flutter_summary(DATA / "bah_plane_qhh.f06") if t["mach"] == 0.2][0]
    np.testing.assert_allclose(fc.velocities, f06["velocity"], rtol=1e-5)
    assert fc.machs == [0.2] and fc.density_ratios == [1.0] and fc.method == "PK"
    assert {"GRID", "CAERO1", "SPLINE2", "TABDMP1"} <= set(deck.skipped)
