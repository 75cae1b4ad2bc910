"""NASTRAN data: generalised aerodynamic tables, modal matrices, deck cards and F06 tables.

Loaders built on the OP4 reader of :mod:`lft_builders.aero.op4` (whose public names,
:func:`read_op4`, :func:`write_op4`, :class:`OP4Matrix` and :class:`OP4Error`, are re-exported
here):

* :func:`read_nastran_gaf`: a ``QHH`` sequence -> :class:`~lft_builders.aero.table.GAFTable` using the
  MKAERO1 order (card by card; within a card Mach is the outer loop and k the inner one) and
  ``b_ref = REFC / 2`` (NASTRAN's ``k = omega REFC / (2 V)``).
* :func:`read_nastran_modal`: ``MHH``/``KHH``/``BHH`` -> :class:`~lft_builders.modal.ModalModel`.
* :func:`read_bulk_aero`: MKAERO1 and AERO cards (REFC, RHOREF) from a bulk-data deck (INCLUDEs
  followed); :func:`read_f06_eigenvalues`, :func:`read_f06_flutter_summary`: F06 tables.

pyNastran is not needed at run time (its OP4 reader is used only to cross-check ours in the tests).

Examples
--------
One MKAERO1 card (Mach 0.5; k = 0.1, 0.5) and REFC = 2 m, so ``b_ref = 1 m``:

>>> import numpy as np, tempfile, os
>>> path = os.path.join(tempfile.mkdtemp(), "qhh.op4")
>>> write_op4(path, {"QHH": [k * (1 + 1j) * np.eye(2) for k in (0.1, 0.5)]})
>>> gaf = read_nastran_gaf(path, k=[0.1, 0.5], mach=[0.5], refc_m=2.0)
>>> gaf.Q.shape, gaf.b_ref
((1, 2, 2, 2), 1.0)
"""

from __future__ import annotations

import os
import re

import numpy as np

from lft_builders.aero.op4 import OP4Error, OP4Matrix, read_op4, write_op4
from lft_builders.aero.table import GAFTable

__all__ = [
    "OP4Matrix",
    "OP4Error",
    "read_op4",
    "write_op4",
    "read_nastran_gaf",
    "read_nastran_modal",
    "read_bulk_aero",
    "read_f06_eigenvalues",
    "read_f06_flutter_summary",
]


# --------------------------------------------------------------------------------------------------
# NASTRAN aero tables and modal matrices
# --------------------------------------------------------------------------------------------------

def read_nastran_gaf(op4_path, *, mkaero=None, k=None, mach=None, refc_m=None, bdf_path=None,
                     names=None, matrix: str = "QHH") -> GAFTable:
    """Generalised aerodynamic table from a NASTRAN ``QHH`` sequence in an OP4 file.

    NASTRAN writes one ``QHH`` (n x n, complex) per (Mach, k) pair in MKAERO order: card by card,
    and within an MKAERO1 card Mach is the outer loop and k the inner one; or a single ``QHHL`` of
    n x (n * n_pairs) columns holding the same n x n blocks side by side in the same order. ``Q`` is the GAF per unit dynamic
    pressure (force ``q Q u``); NASTRAN's ``k = omega REFC / (2 V)``, hence ``b_ref = REFC / 2``.

    Parameters
    ----------
    op4_path : str or path-like
    mkaero : list of (machs, ks), optional
        The MKAERO1 cards in deck order (MKAERO2 pairs: read them from ``bdf_path``). Alternatively give ``k`` and ``mach`` (one card), or
        ``bdf_path`` (cards and REFC read from the deck).
    k, mach : sequences, optional
        Reduced frequencies and Mach numbers of a single MKAERO1 card.
    refc_m : float, optional
        AERO card REFC [m] (required unless read from ``bdf_path``).
    bdf_path : str, optional
        Bulk-data deck with the MKAERO1 and AERO cards.
    names : list of str, optional
        Mode names.
    matrix : str
        Matrix name in the OP4 (default ``"QHH"``).

    Returns
    -------
    GAFTable
        ``Q`` of shape (n_mach, n_k, n, n) over the sorted union of the cards' Mach and k values.

    Raises
    ------
    KeyError
        The matrix is not in the file.
    ValueError
        Count mismatch between the cards and the matrices, a (Mach, k) pair missing from the grid,
        duplicate pairs with different values, no REFC.
    """
    pairs = None
    if bdf_path is not None:
        from lft_builders.aero.bulk_data import read_deck

        deck = read_deck(bdf_path)
        if mkaero is None and k is None:
            pairs = deck.pairs()
            mkaero = [([p[0] for p in card], [p[1] for p in card]) for card in deck.mkaero]
        if refc_m is None:
            refc_m = deck.refc
    if mkaero is None:
        if k is None or mach is None:
            raise ValueError("give mkaero=[(machs, ks), ...], or k= and mach=, or bdf_path=")
        mkaero = [(np.atleast_1d(mach), np.atleast_1d(k))]
    if refc_m is None:
        raise ValueError("the reference chord REFC is needed (refc_m= or an AERO card in bdf_path)")
    refc = float(refc_m)
    if not np.isfinite(refc) or refc <= 0:
        raise ValueError(f"refc_m must be a positive length [m], got {refc_m!r}")
    mats = read_op4(op4_path, [matrix])
    Qs = [m.data for m in next(iter(mats.values()))]
    if pairs is None:
        pairs = [(float(M), float(kk)) for machs, ks in mkaero for M in machs for kk in ks]
    if len(Qs) == 1 and len(pairs) > 1 and Qs[0].shape[1] == Qs[0].shape[0] * len(pairs):
        # NASTRAN's QHHL: one n x (n * n_pairs) matrix, the pairs' n x n blocks side by side
        n0 = Qs[0].shape[0]
        Qs = [Qs[0][:, j * n0:(j + 1) * n0] for j in range(len(pairs))]
    if len(pairs) != len(Qs):
        shapes = sorted({Q.shape for Q in Qs})
        raise ValueError(f"{op4_path}: {len(Qs)} {matrix} matrices of shape(s) {shapes} but the MKAERO "
                         f"cards give {len(pairs)} (Mach, k) pairs (expected that many n x n matrices or "
                         f"one n x (n * {len(pairs)}) QHHL matrix)")
    n = Qs[0].shape[0]
    if any(Q.shape != (n, n) for Q in Qs):
        raise ValueError(f"{op4_path}: {matrix} matrices are not all {n}x{n}")
    machs = np.unique([p[0] for p in pairs])
    ks = np.unique([p[1] for p in pairs])
    Q = np.full((machs.size, ks.size, n, n), np.nan, dtype=complex)
    for (M, kk), Qi in zip(pairs, Qs):
        im, ik = np.searchsorted(machs, M), np.searchsorted(ks, kk)
        if np.isfinite(Q[im, ik, 0, 0]):
            if not np.allclose(Q[im, ik], Qi, rtol=1e-6, atol=1e-12 * np.abs(Qi).max()):
                raise ValueError(f"{op4_path}: (Mach {M}, k {kk}) appears twice with different {matrix}")
            continue
        Q[im, ik] = Qi
    missing = [(float(machs[a]), float(ks[b])) for a, b in np.argwhere(np.isnan(Q[:, :, 0, 0].real))]
    if missing:
        raise ValueError(f"{op4_path}: the (Mach, k) grid is incomplete, missing {missing[:5]}"
                         f"{' ...' if len(missing) > 5 else ''}")
    return GAFTable(ks, Q, refc / 2.0, machs, names=names, source=f"NASTRAN OP4 {os.path.basename(op4_path)}",
                    meta={"refc_m": refc, "mkaero_pairs": [[float(a), float(b)] for a, b in pairs]})


def read_nastran_modal(op4_path, *, names=None, damping_g=None):
    """ModalModel from ``MHH``, ``KHH`` (and ``BHH`` when present) in an OP4 file.

    Parameters
    ----------
    op4_path : str or path-like
        The OP4 file (ASCII or binary).
    names : list of str, optional
        Mode names (default ``mode 1``, ``mode 2``, ...).
    damping_g : float or array, optional
        Structural damping g per mode (see :class:`lft_builders.modal.ModalModel`).

    Returns
    -------
    ModalModel
        Real parts of the matrices (NASTRAN writes them real; ``BHH`` is the viscous damping).

    Raises
    ------
    KeyError
        ``MHH`` or ``KHH`` missing (the message names the file and what it holds).
    """
    from lft_builders.modal import ModalModel

    mats = read_op4(op4_path)
    for need in ("MHH", "KHH"):
        if need not in mats:
            raise KeyError(f"{op4_path}: matrix {need} not found (file has {sorted(mats)})")
    C = mats["BHH"][0].data.real if "BHH" in mats else None
    return ModalModel(mats["MHH"][0].data.real, mats["KHH"][0].data.real, C, damping_g=damping_g, names=names)


# --------------------------------------------------------------------------------------------------
# bulk data deck (MKAERO1, AERO) and F06 tables
# --------------------------------------------------------------------------------------------------

def read_bulk_aero(bdf_path) -> dict:
    """MKAERO1 / MKAERO2 and AERO data from a NASTRAN bulk-data deck (INCLUDE files followed).

    A thin view of :func:`lft_builders.aero.bulk_data.read_deck` (which follows INCLUDEs by their
    real paths and reports a cycle with the chain of files).

    Parameters
    ----------
    bdf_path : str or path-like
        The top-level deck (``.bdf`` / ``.dat``).

    Returns
    -------
    dict
        ``{"mkaero1": [(machs, ks), ...] (deck order), "refc": REFC [deck length units],
        "rhoref": RHOREF}``: one ``(machs, ks)`` per MKAERO1 card (an MKAERO2 card gives one
        ``([mach], [k])`` per pair, in its order); ``refc`` (AERO, else AEROS) and ``rhoref``
        (AERO) only when the deck has them.

    Raises
    ------
    DeckError
        Missing file, INCLUDE cycle, unreadable card, no MKAERO card (file and line named).
    """
    from lft_builders.aero.bulk_data import read_deck

    deck = read_deck(bdf_path)
    out: dict = {"mkaero1": []}
    for card in deck.mkaero:
        machs = list(dict.fromkeys(m for m, _ in card))
        n_k = len(card) // len(machs)
        ks = [k for _, k in card[:n_k]]
        if [(m, k) for m in machs for k in ks] == list(card):
            out["mkaero1"].append((machs, ks))
        else:  # MKAERO2 pairs (no Mach x k grid)
            out["mkaero1"].extend(([m], [k]) for m, k in card)
    if deck.refc is not None:
        out["refc"] = deck.refc
    if deck.rhoref is not None:
        out["rhoref"] = deck.rhoref
    return out


def read_f06_eigenvalues(f06_path) -> dict:
    """The last REAL EIGENVALUES table of an F06 file.

    Parameters
    ----------
    f06_path : str or path-like
        The NASTRAN ``.f06`` output file.

    Returns
    -------
    dict
        Arrays ``mode``, ``eigenvalue``, ``radians`` [rad/s], ``cycles`` [Hz], ``generalized_mass``,
        ``generalized_stiffness``.
    """
    with open(f06_path, errors="replace") as f:
        lines = f.read().splitlines()
    starts = [i for i, s in enumerate(lines) if "R E A L   E I G E N V A L U E S" in s]
    if not starts:
        raise ValueError(f"{f06_path}: no REAL EIGENVALUES table")
    rows = []
    for s in lines[starts[-1] + 1:]:
        p = s.split()
        if len(p) == 7 and p[0].isdigit():
            rows.append([float(x) for x in p])
        elif rows and (not p or not p[0].isdigit()):
            break
    a = np.array(rows)
    keys = ["mode", "order", "eigenvalue", "radians", "cycles", "generalized_mass", "generalized_stiffness"]
    return {k: a[:, j] for j, k in enumerate(keys) if k != "order"}


def read_f06_flutter_summary(f06_path) -> list[dict]:
    """FLUTTER SUMMARY tables of an F06 file, one dict per (subcase table, point).

    Each dict: ``point``, ``mach``, ``density_ratio``, ``method`` and arrays ``kfreq``, ``velocity``,
    ``damping`` (g), ``frequency`` [Hz], ``eig_real``, ``eig_imag`` (in the F06's units).

    Parameters
    ----------
    f06_path : str or path-like
        The NASTRAN ``.f06`` output file of a SOL 145 run.

    Returns
    -------
    list of dict
        One dict per FLUTTER SUMMARY table (empty when the file has none).
    """
    with open(f06_path, errors="replace") as f:
        lines = f.read().splitlines()
    out = []
    pat = re.compile(r"POINT =\s*(\d+)\s+MACH NUMBER =\s*([\d.Ee+-]+)\s+DENSITY RATIO =\s*([\d.Ee+-]+)"
                     r"\s+METHOD =\s*(\S+)")
    for i, s in enumerate(lines):
        m = pat.search(s)
        if not m:
            continue
        rows = []
        for t in lines[i + 1:]:
            p = t.split()
            if len(p) == 7:
                try:
                    rows.append([float(x) for x in p])
                    continue
                except ValueError:
                    pass
            if rows:
                break
        a = np.array(rows).reshape(-1, 7)
        out.append({"point": int(m.group(1)), "mach": float(m.group(2)), "density_ratio": float(m.group(3)),
                    "method": m.group(4), "kfreq": a[:, 0], "velocity": a[:, 2], "damping": a[:, 3],
                    "frequency": a[:, 4], "eig_real": a[:, 5], "eig_imag": a[:, 6]})
    return out
