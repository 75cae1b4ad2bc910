"""NASTRAN bulk-data deck reader for the aeroelastic cards of a SOL 145 run.

:func:`read_deck` reads a deck (``INCLUDE`` files followed, with a cycle check on their real paths)
into :class:`BulkDeck`. Cards read (all others are counted in :attr:`BulkDeck.skipped` and ignored):

=========  =======================================================================================
MKAERO1    Mach numbers (fields 2-9) x reduced frequencies (continuation), in deck order
MKAERO2    explicit (Mach, k) pairs, in deck order
AERO       ACSID, VELOCITY, REFC (reference chord, ``k = omega REFC / (2 V)``), RHOREF
AEROS      ACSID, RCSID, REFC, REFB, REFS (REFC used only when no AERO card is present)
FLFACT     SID and its values, either listed or ``F1 THRU FNF NF FMID``
FLUTTER    SID, METHOD (PK, PKNL, K, KE), DENS / MACH / RFREQ-or-VEL FLFACT ids, IMETH, NVALUE, EPS
PARAM      name and value, kept as text (e.g. ``LMODES``, ``VREF``, ``KDAMP``)
=========  =======================================================================================

Formats: free field (commas; ``*`` after the name for large-field free format), small field
(8-character fields) and large field (``NAME*``, 16-character fields, ``*`` continuations);
continuation lines (``+``/``*`` marker or blank first field); comments after ``$``; ``BEGIN BULK`` /
``ENDDATA`` (cards before ``BEGIN BULK`` are executive and case control: only ``FMETHOD`` is
taken from there). Values are in the deck's own units (see :mod:`lft_builders.units`).

Errors raise :class:`DeckError` naming the file, the line and the card.

Examples
--------
>>> import os, tempfile
>>> path = os.path.join(tempfile.mkdtemp(), "wing.bdf")
>>> _ = open(path, "w").write("BEGIN BULK\\nAERO,0,,2.0,1.225\\nMKAERO1,0.5,,,,,,,,+M\\n+M,0.1,0.5\\nENDDATA\\n")
>>> deck = read_deck(path)
>>> deck.pairs(), deck.refc
([(0.5, 0.1), (0.5, 0.5)], 2.0)
"""

from __future__ import annotations

import os
import re
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

__all__ = ["DeckError", "Card", "FlutterCard", "BulkDeck", "read_deck", "nastran_float", "CARDS_READ"]

CARDS_READ = ("MKAERO1", "MKAERO2", "AERO", "AEROS", "FLFACT", "FLUTTER", "PARAM")


class DeckError(ValueError):
    """A bulk-data deck cannot be read; the message names the file, the line and the card."""


@dataclass
class Card:
    """One bulk-data card: name, data fields (field 2 onwards, continuations appended) and origin.

    Attributes
    ----------
    name : str
        Card name (upper case, ``*`` of the large-field form removed).
    fields : list of str
        Data fields 2 onwards, continuations appended, stripped.
    path : str
        File the card was read from.
    line : int
        1-based line of the card's first field in ``path``.
    """

    name: str
    fields: list
    path: str
    line: int

    def where(self) -> str:
        return f"{self.path} line {self.line}: {self.name}"

    def field(self, i: int) -> str:
        """Data field ``i`` (1 = the first after the name), ``""`` when blank or absent."""
        return self.fields[i - 1] if 0 < i <= len(self.fields) else ""

    def real(self, i: int, default=None, what: str = "") -> float | None:
        s = self.field(i)
        if s == "":
            if default is None:
                raise DeckError(f"{self.where()}: field {i + 1}{' (' + what + ')' if what else ''} is blank")
            return default
        try:
            return nastran_float(s)
        except ValueError:
            raise DeckError(f"{self.where()}: field {i + 1}{' (' + what + ')' if what else ''}: "
                            f"cannot read {s!r} as a number") from None

    def integer(self, i: int, default=None, what: str = "") -> int | None:
        s = self.field(i)
        if s == "":
            if default is None:
                raise DeckError(f"{self.where()}: field {i + 1}{' (' + what + ')' if what else ''} is blank")
            return default
        try:
            return int(s)
        except ValueError:
            raise DeckError(f"{self.where()}: field {i + 1}{' (' + what + ')' if what else ''}: "
                            f"expected an integer, got {s!r}") from None


@dataclass
class FlutterCard:
    """A FLUTTER card: method and the FLFACT sets it points to (values resolved when present).

    Attributes
    ----------
    sid : int
        FLUTTER set id.
    method : str
        Flutter method (``PK``, ``PKNL``, ``K``, ``KE``).
    density_ratios, machs, velocities : list of float
        Values of the FLFACT sets DENS, MACH and RFREQ/VEL (velocities in the deck's units).
    imeth : str
        Interpolation method field.
    nvalue : int or None
        Number of eigenvalues to output.
    eps : float or None
        Convergence tolerance.
    where : str
        File and line of the card (for messages).
    """

    sid: int
    method: str
    density_ratios: list
    machs: list
    velocities: list
    imeth: str
    nvalue: int | None
    eps: float | None
    where: str

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class BulkDeck:
    """The aeroelastic data of a deck (values in the deck's units).

    Attributes
    ----------
    path : str
        Top-level deck file.
    mkaero : list of list of (mach, k)
        One entry per MKAERO1 / MKAERO2 card in deck order, each the card's (Mach, k) pairs in
        NASTRAN's order (MKAERO1: Mach outer, k inner).
    refc, rhoref : float or None
        AERO REFC and RHOREF (REFC from AEROS when no AERO card is present).
    aero_velocity : float or None
        AERO VELOCITY field.
    aeros : dict or None
        AEROS fields ``refc``, ``refb``, ``refs``.
    flfact : dict
        FLFACT id -> list of values.
    flutter : dict
        FLUTTER id -> :class:`FlutterCard`.
    params : dict
        PARAM name -> value (text).
    fmethods : list of int
        ``FMETHOD`` ids of the case control in order (one per subcase using a FLUTTER card).
    files : list of str
        Every file read (real paths).
    skipped : Counter
        Names of the cards not read, with their counts.
    """

    path: str
    mkaero: list = field(default_factory=list)
    refc: float | None = None
    rhoref: float | None = None
    aero_velocity: float | None = None
    aeros: dict | None = None
    flfact: dict = field(default_factory=dict)
    flutter: dict = field(default_factory=dict)
    params: dict = field(default_factory=dict)
    fmethods: list = field(default_factory=list)
    files: list = field(default_factory=list)
    skipped: Counter = field(default_factory=Counter)

    def pairs(self) -> list:
        """All (Mach, k) pairs in the order NASTRAN writes the QHH matrices."""
        return [p for card in self.mkaero for p in card]

    def flutter_card(self, sid: int | None = None) -> FlutterCard | None:
        """The FLUTTER card ``sid`` (default: the only one, or the case control's only FMETHOD).

        Returns None when the deck has no FLUTTER card; raises :class:`DeckError` when ``sid`` is
        absent or the choice is ambiguous.
        """
        if sid is None:
            if not self.flutter:
                return None
            if len(self.flutter) == 1:
                return next(iter(self.flutter.values()))
            used = [s for s in dict.fromkeys(self.fmethods) if s in self.flutter]
            if len(used) != 1:
                raise DeckError(f"{self.path}: {len(self.flutter)} FLUTTER cards {sorted(self.flutter)} "
                                f"(case control FMETHOD {self.fmethods}); choose one by its id")
            sid = used[0]
        if sid not in self.flutter:
            raise DeckError(f"{self.path}: no FLUTTER card {sid} (cards: {sorted(self.flutter)})")
        return self.flutter[sid]

    def to_dict(self) -> dict:
        return {"path": self.path, "mkaero": [[list(p) for p in c] for c in self.mkaero], "refc": self.refc,
                "rhoref": self.rhoref, "aero_velocity": self.aero_velocity, "aeros": self.aeros,
                "flfact": {str(k): v for k, v in self.flfact.items()},
                "flutter": {str(k): v.to_dict() for k, v in self.flutter.items()}, "params": dict(self.params),
                "fmethods": list(self.fmethods),
                "files": list(self.files), "cards_read": list(CARDS_READ), "cards_skipped": dict(self.skipped)}


# ------------------------------------------------------------------------------ numbers


_MARKER = re.compile(r"^[+*]([A-Za-z][A-Za-z0-9]*)?$")  # "+", "*", "+M1" (never a number)
_SHORT_EXP = re.compile(r"^([+-]?(?:\d+\.?\d*|\.\d+))([+-]\d+)$")


def nastran_float(s: str) -> float:
    """A NASTRAN real: ``1.5``, ``1.5E-3``, ``1.5D-3`` and the short forms ``1.5-3``, ``.7+2``.

    Parameters
    ----------
    s : str
        The field text.

    Raises
    ------
    ValueError
        Not a number.

    >>> nastran_float("1.5-3"), nastran_float(".25D+1"), nastran_float("7")
    (0.0015, 2.5, 7.0)
    """
    t = s.strip().upper().replace("D", "E")
    m = _SHORT_EXP.match(t)
    return float(m.group(1) + "E" + m.group(2)) if m else float(t)


# ------------------------------------------------------------------------------ physical lines


def _split_line(line: str, path: str, lineno: int):
    """(first field, data fields, is_large) of one physical line."""
    if "," in line:
        parts = [p.strip() for p in line.split(",")]
        first = parts[0]
        large = first.endswith("*") or first.startswith("*")
        width = 4 if large else 8
        data = parts[1:]
        if len(data) <= width and data and _MARKER.match(data[-1]):
            data = data[:-1]  # a short line ending in its continuation marker
        chunks = [data[:width]]
        rest = data[width + 1:] if len(data) > width else []
        while rest:  # a long free-field line: field 10 is a continuation marker
            chunks.append(rest[:width])
            rest = rest[width + 1:]
        return first, chunks, large
    line = line.expandtabs(8)
    first = line[:8].strip()
    large = first.endswith("*") or first.startswith("*")
    if large:
        data = [line[8 + 16 * j:8 + 16 * (j + 1)].strip() for j in range(4)]
    else:
        data = [line[8 + 8 * j:16 + 8 * j].strip() for j in range(8)]
    return first, [data], large


def _include_target(text: str, lines, idx, path, lineno):
    """File name of an INCLUDE statement (quoted names may continue on the following lines)."""
    rest = text.strip()[len("INCLUDE"):].strip()
    consumed = 0
    if rest.startswith(("'", '"')):
        q = rest[0]
        name = rest[1:]
        while q not in name:
            consumed += 1
            if idx + consumed >= len(lines):
                raise DeckError(f"{path} line {lineno}: INCLUDE: unterminated file name {rest!r}")
            name += lines[idx + consumed].split("$", 1)[0].strip()
        name = name[:name.index(q)]
    else:
        name = rest.split()[0] if rest else ""
    if not name:
        raise DeckError(f"{path} line {lineno}: INCLUDE without a file name")
    return name, consumed


def _deck_cards(path: str, chain: tuple, files: list, bulk_only: bool, fmethods: list):
    """Cards of one file and its INCLUDEs (recursively); ``chain``: real paths being read."""
    real = os.path.realpath(path)
    if real in chain:
        cyc = " -> ".join(list(chain[chain.index(real):]) + [real])
        raise DeckError(f"{path}: INCLUDE cycle: {cyc}")
    if not os.path.isfile(path):
        where = f" (included from {chain[-1]})" if chain else ""
        raise DeckError(f"deck file not found: {path}{where}")
    files.append(real)
    try:
        with open(path, errors="replace") as fh:
            lines = fh.read().splitlines()
    except OSError as exc:
        raise DeckError(f"{path}: cannot read ({exc})") from None
    chain = chain + (real,)
    in_bulk = not (bulk_only and any(ln.strip().upper().startswith("BEGIN BULK") for ln in lines))
    cards: list[Card] = []
    large_open = False
    i = 0
    while i < len(lines):
        raw = lines[i]
        lineno = i + 1
        i += 1
        text = raw.split("$", 1)[0].rstrip()
        if not text.strip():
            continue
        up = text.strip().upper()
        if up.startswith("INCLUDE"):
            name, consumed = _include_target(text, lines, i - 1, path, lineno)
            i += consumed
            target = name if os.path.isabs(name) else os.path.join(os.path.dirname(path), name)
            cards.extend(_deck_cards(target, chain, files, False, fmethods))
            continue
        if not in_bulk:
            if up.startswith("BEGIN BULK"):
                in_bulk = True
            else:
                m = re.match(r"^FMETHOD\s*=\s*(\d+)", up)
                if m:
                    fmethods.append(int(m.group(1)))
            continue
        if up.startswith("ENDDATA"):
            break
        if up.startswith("BEGIN BULK"):
            continue
        first, chunks, large = _split_line(text, path, lineno)
        if first == "" or first[0] in "+*":  # a continuation line (card names start with a letter)
            if not cards:
                raise DeckError(f"{path} line {lineno}: continuation line {first!r} without a parent card")
            width = 4 if (large or (first == "" and large_open)) else 8
            for ch in chunks:
                cards[-1].fields.extend(ch + [""] * (width - len(ch)))
            continue
        name = first.rstrip("*").strip().upper()
        if not re.match(r"^[A-Z][A-Z0-9]*$", name):
            raise DeckError(f"{path} line {lineno}: cannot read a card name from {first!r}")
        width = 4 if large else 8
        flds = []
        for ch in chunks:
            flds.extend(ch + [""] * (width - len(ch)))
        cards.append(Card(name, flds, path, lineno))
        large_open = large
    return cards


# ------------------------------------------------------------------------------ interpretation


def _values(card: Card, start: int):
    """Non-blank real fields from ``start`` on."""
    return [card.real(j) for j in range(start, len(card.fields) + 1) if card.field(j) != ""]


def _flfact(card: Card) -> list:
    if card.field(3).upper() == "THRU":
        f1, fnf = card.real(2, what="F1"), card.real(4, what="FNF")
        nf = card.integer(5, what="NF")
        if nf < 2:
            raise DeckError(f"{card.where()}: THRU form needs NF >= 2, got {nf}")
        fmid = card.real(6, default=0.5 * (f1 + fnf), what="FMID")
        if not (min(f1, fnf) < fmid < max(f1, fnf)):
            raise DeckError(f"{card.where()}: FMID {fmid:g} must lie strictly between F1 and FNF")
        i = np.arange(nf)
        # NASTRAN: f_i = F1 (FNF - FMID)(NF - i) + FNF (FMID - F1)(i - 1), over the same with F's = 1
        num = f1 * (fnf - fmid) * (nf - 1 - i) + fnf * (fmid - f1) * i
        den = (fnf - fmid) * (nf - 1 - i) + (fmid - f1) * i
        return [float(x) for x in num / den]
    vals = _values(card, 2)
    if not vals:
        raise DeckError(f"{card.where()}: no values")
    return vals


def read_deck(path) -> BulkDeck:
    """Read the aeroelastic cards of a NASTRAN deck (see the module docstring for what is read).

    Parameters
    ----------
    path : str or path-like
        Top-level deck (``.bdf`` / ``.dat``); INCLUDE paths are relative to the including file.

    Returns
    -------
    BulkDeck

    Raises
    ------
    DeckError
        Missing file, INCLUDE cycle, unreadable field, bad card (file, line and card named), or no
        MKAERO1 / MKAERO2 card at all.
    """
    path = os.fspath(path)
    files: list = []
    fm: list = []
    cards = _deck_cards(path, (), files, True, fm)
    deck = BulkDeck(path, files=files, fmethods=fm)
    flutter_raw = []
    for c in cards:
        if c.name == "MKAERO1":
            machs = [c.real(j, what="Mach") for j in range(1, 9) if c.field(j) != ""]
            ks = [c.real(j, what="k") for j in range(9, 17) if c.field(j) != ""]
            if not machs or not ks:
                raise DeckError(f"{c.where()}: needs at least one Mach number and one reduced frequency "
                                "(on the continuation line)")
            deck.mkaero.append([(m, k) for m in machs for k in ks])
        elif c.name == "MKAERO2":
            vals = [(c.field(j), c.field(j + 1)) for j in range(1, len(c.fields), 2)]
            pairs = []
            for j, (a, b) in enumerate(vals):
                if a == "" and b == "":
                    continue
                if a == "" or b == "":
                    raise DeckError(f"{c.where()}: pair {j + 1} has a Mach number without k or k without Mach")
                pairs.append((c.real(2 * j + 1, what="Mach"), c.real(2 * j + 2, what="k")))
            if not pairs:
                raise DeckError(f"{c.where()}: no (Mach, k) pair")
            deck.mkaero.append(pairs)
        elif c.name == "AERO":
            deck.aero_velocity = c.real(2, default=float("nan"), what="VELOCITY")
            deck.refc = c.real(3, what="REFC")
            deck.rhoref = c.real(4, what="RHOREF")
            if not deck.refc > 0 or not deck.rhoref > 0:
                raise DeckError(f"{c.where()}: REFC and RHOREF must be positive")
        elif c.name == "AEROS":
            deck.aeros = {"refc": c.real(3, what="REFC"), "refb": c.real(4, default=float("nan")),
                          "refs": c.real(5, default=float("nan"))}
        elif c.name == "FLFACT":
            deck.flfact[c.integer(1, what="SID")] = _flfact(c)
        elif c.name == "FLUTTER":
            flutter_raw.append(c)
        elif c.name == "PARAM":
            deck.params[c.field(1).upper()] = c.field(2)
        else:
            deck.skipped[c.name] += 1
    for c in flutter_raw:
        sid = c.integer(1, what="SID")
        ids = [c.integer(j, what=w) for j, w in ((3, "DENS"), (4, "MACH"), (5, "RFREQ/VEL"))]
        for j, w, i in zip((3, 4, 5), ("DENS", "MACH", "RFREQ/VEL"), ids):
            if i not in deck.flfact:
                raise DeckError(f"{c.where()}: field {j + 1} ({w}) refers to FLFACT {i}, which is not in the deck")
        nv = c.field(7)
        deck.flutter[sid] = FlutterCard(
            sid, c.field(2).upper(), deck.flfact[ids[0]], deck.flfact[ids[1]], deck.flfact[ids[2]],
            c.field(6).upper() or "L", int(nv) if nv.lstrip("-").isdigit() else None,
            c.real(8, default=float("nan")), c.where())
    if deck.refc is None and deck.aeros is not None:
        deck.refc = deck.aeros["refc"]
    if not deck.mkaero:
        raise DeckError(f"{path}: no MKAERO1 or MKAERO2 card (files read: {len(files)})")
    return deck
