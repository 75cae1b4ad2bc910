"""NASTRAN OUTPUT4 (OP4) matrix files: a small, dependency-free reader and writer.

ASCII and binary (Fortran unformatted, either byte order, 32-bit integers); dense, sparse and
"bigmat" sparse column storage; real/complex, single/double precision.

* :func:`read_op4`: matrices by name (repeated names, e.g. one ``QHH`` per (Mach, k) pair, are kept
  in file order) as :class:`OP4Matrix` records.
* :func:`write_op4`: the same formats, for tests and for handing matrices back to NASTRAN.

The NASTRAN-specific loaders built on it (``QHH`` -> GAF table, ``MHH``/``KHH`` -> modal model) are
in :mod:`lft_builders.aero.nastran`, which re-exports everything public here. pyNastran is not
needed at run time (its OP4 reader is used only to cross-check ours in the tests).

Examples
--------
>>> import numpy as np, tempfile, os
>>> A = np.array([[1.0, 0.0], [2.0, 3.0]])
>>> path = os.path.join(tempfile.mkdtemp(), "a.op4")
>>> write_op4(path, {"A": A})
>>> read_op4(path)["A"][0].data.tolist()
[[1.0, 0.0], [2.0, 3.0]]
"""

from __future__ import annotations

import os
import re
import struct
from dataclasses import dataclass

import numpy as np

__all__ = ["OP4Matrix", "OP4Error", "read_op4", "write_op4"]

_TYPES = {1: (False, np.float32), 2: (False, np.float64), 3: (True, np.float32), 4: (True, np.float64)}


class OP4Error(ValueError):
    """Malformed, truncated or inconsistent OP4 file (the message names the file and matrix)."""


@dataclass
class OP4Matrix:
    """One matrix of an OP4 file.

    Attributes
    ----------
    name : str
        Matrix name (up to 8 characters).
    data : ndarray
        Dense values, shape (nrows, ncols), float or complex.
    form : int
        NASTRAN matrix form (1 square, 2 rectangular, 6 symmetric, ...), as stored.
    matrix_type : int
        1 real single, 2 real double, 3 complex single, 4 complex double.
    storage : str
        ``"dense"``, ``"sparse"`` or ``"bigmat"`` (column storage found in the file).
    """

    name: str
    data: np.ndarray
    form: int
    matrix_type: int
    storage: str

    @property
    def shape(self) -> tuple[int, int]:
        return self.data.shape


# --------------------------------------------------------------------------------------------------
# reading
# --------------------------------------------------------------------------------------------------

def read_op4(path, matrix_names=None) -> dict[str, list[OP4Matrix]]:
    """Read a NASTRAN OUTPUT4 file (ASCII or binary, detected automatically).

    Parameters
    ----------
    path : str or path-like
        The ``.op4`` file.
    matrix_names : str or list of str, optional
        Keep only these matrices (all by default). Names are compared case-insensitively.

    Returns
    -------
    dict
        ``name -> list of OP4Matrix`` in file order (a name repeated in the file, e.g. ``QHH`` once
        per Mach/k pair, gives several entries).

    Raises
    ------
    FileNotFoundError
        Missing file.
    OP4Error
        Truncated or garbled contents (the message names the file, the matrix and the column).
    KeyError
        A requested matrix is not in the file.
    """
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"OP4 file not found: {path}")
    with open(path, "rb") as f:
        raw = f.read()
    if not raw.strip():
        raise OP4Error(f"{path}: empty OP4 file")
    mats = _read_binary(raw, path) if _is_binary(raw) else _read_ascii(raw, path)
    out: dict[str, list[OP4Matrix]] = {}
    for m in mats:
        out.setdefault(m.name, []).append(m)
    if matrix_names is not None:
        wanted = [matrix_names] if isinstance(matrix_names, str) else list(matrix_names)
        upper = {k.upper(): k for k in out}
        missing = [w for w in wanted if w.upper() not in upper]
        if missing:
            raise KeyError(f"{path}: matrices {missing} not found (file has {sorted(out)})")
        out = {upper[w.upper()]: out[upper[w.upper()]] for w in wanted}
    return out


def _is_binary(raw: bytes) -> bool:
    if len(raw) < 4:
        return False
    for fmt in ("<i", ">i"):
        (n,) = struct.unpack(fmt, raw[:4])
        if n in (24, 48):
            return True
    return False


_FMT_RE = re.compile(r"(\d*)\s*[EDG](\d+)\.(\d+)", re.IGNORECASE)


def _ints(line: str) -> list[int] | None:
    """Parse a line of integers; None if it is not one."""
    parts = line.split()
    try:
        return [int(p) for p in parts]
    except ValueError:
        return None


def _read_ascii(raw: bytes, path: str) -> list[OP4Matrix]:
    try:
        text = raw.decode("ascii")
    except UnicodeDecodeError as exc:
        raise OP4Error(f"{path}: not an ASCII OP4 file and not a recognised binary one ({exc})") from None
    lines = text.splitlines()
    n_lines = len(lines)
    mats = []
    i = 0
    while i < n_lines:
        if not lines[i].strip():
            i += 1
            continue
        mat, i = _read_ascii_matrix(lines, i, path, len(mats) + 1, len(raw))
        mats.append(mat)
    return mats


def _parse_values(line: str, width: int, where: str) -> list[float]:
    s = line.rstrip()
    vals = []
    for j in range(0, len(s), width):
        field = s[j:j + width].strip()
        if not field:
            continue
        try:
            vals.append(float(field.replace("D", "E").replace("d", "e")))
        except ValueError:
            raise OP4Error(f"{where}: cannot read number {field!r}") from None
    return vals


def _check_header(where, name, ncol, nrow, mtype):
    """Validate a matrix header; ``(nrow, bigmat, is_complex, float dtype)`` (NROW < 0: bigmat)."""
    if mtype not in _TYPES:
        raise OP4Error(f"{where}: matrix {name!r} has unknown type {mtype} (expected 1-4)")
    bigmat = nrow < 0
    nrow = abs(nrow)
    if ncol <= 0 or nrow == 0:
        raise OP4Error(f"{where}: matrix {name!r} has invalid size {nrow}x{ncol}")
    is_complex, fdt = _TYPES[mtype]
    return nrow, bigmat, is_complex, fdt


_ALLOC_FLOOR_BYTES = 64 * 2**20  # headers asking for less than this are always allocated
_ALLOC_PER_FILE_BYTE = 64  # else at most this many array bytes per byte of the file


def _check_alloc(where, name, nrow, ncol, is_complex, file_bytes):
    """Reject a header whose dense array is out of all proportion to the file (before allocating).

    A dense matrix needs at least one number per entry in the file; sparse storage of a mostly-zero
    matrix needs less, so the test allows ``_ALLOC_PER_FILE_BYTE`` array bytes per file byte (and
    anything below ``_ALLOC_FLOOR_BYTES``): a corrupt or hostile header cannot make the reader
    allocate gigabytes for a file of a few kilobytes.
    """
    need = int(nrow) * int(ncol) * (16 if is_complex else 8)
    if need > max(_ALLOC_FLOOR_BYTES, _ALLOC_PER_FILE_BYTE * file_bytes):
        raise OP4Error(f"{where}: matrix {name!r} header claims {nrow}x{ncol} "
                       f"({'complex' if is_complex else 'real'}, {need / 2**20:.0f} MiB dense) but the file "
                       f"holds only {file_bytes} bytes: corrupt header (not allocated)")


def _read_ascii_matrix(lines, i, path, index, file_bytes=0):
    head = lines[i]
    where0 = f"{path} line {i + 1}"
    try:
        ncol, nrow, form, mtype = (int(head[j:j + 8]) for j in range(0, 32, 8))
    except ValueError:
        raise OP4Error(f"{where0}: expected an OP4 matrix header, got {head[:60]!r}") from None
    name = head[32:40].strip() or f"#{index}"
    fmt = _FMT_RE.search(head[40:])
    if fmt is None:
        raise OP4Error(f"{where0}: matrix {name!r} header has no Fortran format (e.g. 1P,3E23.16)")
    width = int(fmt.group(2))
    nrow, bigmat, is_complex, _ = _check_header(where0, name, ncol, nrow, mtype)
    _check_alloc(where0, name, nrow, ncol, is_complex, file_bytes)
    A = np.zeros((nrow, ncol), dtype=complex if is_complex else float)
    storage = "dense"
    i += 1
    n = len(lines)
    last_col = 0
    while True:
        if i >= n:
            raise OP4Error(
                f"{path}: matrix {name!r} (#{index}) is truncated: file ended after column {last_col} "
                f"of {ncol} (no end-of-matrix record)"
            )
        rec = _ints(lines[i])
        if rec is None or len(rec) != 3:
            raise OP4Error(f"{path} line {i + 1}: matrix {name!r}: expected a column record "
                           f"'ICOL IROW NW', got {lines[i][:60]!r}")
        icol, irow, _nw = rec
        i += 1
        if icol == ncol + 1:  # end-of-matrix record followed by one dummy value line
            if i < n and _ints(lines[i]) is None:
                i += 1
            break
        where = f"{path} line {i}: matrix {name!r} column {icol}"
        if not 1 <= icol <= ncol or icol <= last_col:
            raise OP4Error(f"{where}: column number out of order or out of range (1..{ncol})")
        last_col = icol
        if irow > 0:  # dense column: values from row irow on
            vals, i = _collect_values(lines, i, width, where)
            if i >= n:
                raise OP4Error(f"{path}: matrix {name!r} (#{index}) is truncated in column {icol} of {ncol}")
            _store(A, vals, irow, icol, is_complex, where)
            continue
        storage = "bigmat" if bigmat else "sparse"
        while i < n:  # strings: header line(s) then values
            hdr = _ints(lines[i])
            if hdr is None or len(hdr) == 3:
                break
            if bigmat:
                if len(hdr) != 2:
                    raise OP4Error(f"{where}: expected a 'L IROW' string header, got {lines[i]!r}")
                row = hdr[1]
            else:
                if len(hdr) != 1:
                    raise OP4Error(f"{where}: expected a packed string header IS, got {lines[i]!r}")
                IS = hdr[0]
                L = IS // 65536 - 1
                row = IS - 65536 * (L + 1)
            i += 1
            vals, i = _collect_values(lines, i, width, where)
            if i >= n:
                raise OP4Error(f"{path}: matrix {name!r} (#{index}) is truncated in column {icol} of {ncol}")
            _store(A, vals, row, icol, is_complex, where)
    return OP4Matrix(name, A, form, mtype, storage), i


def _collect_values(lines, i, width, where):
    vals: list[float] = []
    n = len(lines)
    while i < n and lines[i].strip() and _ints(lines[i]) is None:
        vals.extend(_parse_values(lines[i], width, where))
        i += 1
    return vals, i


def _store(A, vals, row, icol, is_complex, where):
    nrow = A.shape[0]
    if is_complex:
        if len(vals) % 2:
            raise OP4Error(f"{where}: odd number of values ({len(vals)}) for a complex matrix")
        v = np.asarray(vals[0::2]) + 1j * np.asarray(vals[1::2])
    else:
        v = np.asarray(vals)
    if row < 1 or row - 1 + v.size > nrow:
        raise OP4Error(f"{where}: {v.size} values from row {row} do not fit in {nrow} rows")
    A[row - 1:row - 1 + v.size, icol - 1] = v


def _binary_records(raw: bytes, path: str):
    """Split Fortran unformatted sequential records; yields (offset, payload)."""
    endian = "<" if struct.unpack("<i", raw[:4])[0] in (24, 48) else ">"
    pos, n = 0, len(raw)
    recs = []
    while pos < n:
        if pos + 4 > n:
            raise OP4Error(f"{path}: truncated record marker at byte {pos}")
        (ln,) = struct.unpack(endian + "i", raw[pos:pos + 4])
        end = pos + 4 + ln
        if ln < 0 or end + 4 > n:
            raise OP4Error(f"{path}: truncated or garbled record at byte {pos} (length {ln}, file {n} bytes)")
        (ln2,) = struct.unpack(endian + "i", raw[end:end + 4])
        if ln2 != ln:
            raise OP4Error(f"{path}: garbled record at byte {pos}: leading length {ln} != trailing {ln2}")
        recs.append((pos, raw[pos + 4:end]))
        pos = end + 4
    return endian, recs


def _read_binary(raw: bytes, path: str) -> list[OP4Matrix]:
    endian, recs = _binary_records(raw, path)
    mats = []
    r = 0
    while r < len(recs):
        off, payload = recs[r]
        if len(payload) == 48:
            raise OP4Error(f"{path}: 64-bit-integer binary OP4 (header at byte {off}) is not supported")
        if len(payload) != 24:
            raise OP4Error(f"{path}: expected a 24-byte matrix header at byte {off}, "
                           f"got {len(payload)} bytes")
        ncol, nrow, form, mtype = struct.unpack(endian + "4i", payload[:16])
        name = payload[16:24].decode("ascii", errors="replace").strip() or f"#{len(mats) + 1}"
        nrow, bigmat, is_complex, fdt = _check_header(path, name, ncol, nrow, mtype)
        _check_alloc(f"{path} byte {off}", name, nrow, ncol, is_complex, len(raw))
        dt = np.dtype(fdt).newbyteorder(endian)
        wpv = 1 if fdt == np.float32 else 2  # 4-byte words per real number
        A = np.zeros((nrow, ncol), dtype=complex if is_complex else float)
        storage = "dense"
        r += 1
        last_col = 0
        while True:
            if r >= len(recs):
                raise OP4Error(f"{path}: matrix {name!r} (#{len(mats) + 1}) is truncated: file ended after "
                               f"column {last_col} of {ncol}")
            off, p = recs[r]
            r += 1
            if len(p) < 12:
                raise OP4Error(f"{path}: matrix {name!r}: short column record at byte {off}")
            icol, irow, nw = struct.unpack(endian + "3i", p[:12])
            where = f"{path}: matrix {name!r} column {icol} (byte {off})"
            if len(p) != 12 + 4 * nw:
                raise OP4Error(f"{where}: record has {len(p) - 12} data bytes, header says {nw} words")
            if icol == ncol + 1:
                break
            if not 1 <= icol <= ncol or icol <= last_col:
                raise OP4Error(f"{where}: column number out of order or out of range (1..{ncol})")
            last_col = icol
            body = p[12:]
            if irow > 0:
                _store(A, np.frombuffer(body, dtype=dt).astype(float).tolist(), irow, icol, is_complex, where)
                continue
            storage = "bigmat" if bigmat else "sparse"
            q = 0
            while q < len(body):
                if bigmat:
                    Lp, row = struct.unpack(endian + "2i", body[q:q + 8])
                    L, q = Lp - 1, q + 8
                else:
                    (IS,) = struct.unpack(endian + "i", body[q:q + 4])
                    L = IS // 65536 - 1
                    row, q = IS - 65536 * (L + 1), q + 4
                if L <= 0 or L % wpv or q + 4 * L > len(body):
                    raise OP4Error(f"{where}: garbled sparse string header (L = {L} words)")
                vals = np.frombuffer(body[q:q + 4 * L], dtype=dt).astype(float).tolist()
                q += 4 * L
                _store(A, vals, row, icol, is_complex, where)
        mats.append(OP4Matrix(name, A, form, mtype, storage))
    return mats


# --------------------------------------------------------------------------------------------------
# writing
# --------------------------------------------------------------------------------------------------

def write_op4(path, matrices: dict, *, binary: bool = False, storage: str = "dense",
              precision: str = "double", form: int | None = None, endian: str = "<") -> None:
    """Write matrices to an OP4 file (the formats :func:`read_op4` reads).

    Parameters
    ----------
    path : str or path-like
        The file to write (overwritten).
    matrices : dict
        ``name -> array`` or ``name -> list of arrays`` (written consecutively under the same name,
        as NASTRAN writes one ``QHH`` per Mach/k pair). Names up to 8 characters.
    binary : bool
        Fortran unformatted (``endian`` byte order) instead of ASCII ``1P,3E23.16``.
    storage : {"dense", "sparse", "bigmat"}
        Column storage: dense columns (first to last non-zero), or sparse strings with packed
        (``IS = IROW + 65536 (L + 1)``) or two-word ("bigmat", negative NROW) string headers.
    precision : {"double", "single"}
        Real/complex double (types 2/4) or single (types 1/3) precision.
    form : int, optional
        NASTRAN form written in the header (default 1 for square, 2 for rectangular).
    endian : {"<", ">"}
        Byte order of a binary file (little- or big-endian); ignored for ASCII.
    """
    if endian not in ("<", ">"):
        raise ValueError(f"endian must be '<' (little) or '>' (big), got {endian!r}")
    if storage not in ("dense", "sparse", "bigmat"):
        raise ValueError(f"storage must be 'dense', 'sparse' or 'bigmat', got {storage!r}")
    if precision not in ("double", "single"):
        raise ValueError(f"precision must be 'double' or 'single', got {precision!r}")
    chunks: list = []
    for name, mats in matrices.items():
        if len(str(name)) > 8:
            raise ValueError(f"OP4 matrix names have at most 8 characters, got {name!r}")
        mats = mats if isinstance(mats, (list, tuple)) else [mats]
        for A in mats:
            A = np.asarray(A)
            if A.ndim != 2 or 0 in A.shape:
                raise ValueError(f"matrix {name!r} must be a non-empty 2-D array, got shape {A.shape}")
            if not np.all(np.isfinite(A)):
                raise ValueError(f"matrix {name!r} contains NaN or inf")
            chunks.append(_encode(str(name), A, binary, storage, precision, form, endian))
    mode = "wb" if binary else "w"
    with open(path, mode) as f:
        for c in chunks:
            f.write(c)


def _strings(col: np.ndarray):
    """Runs of consecutive non-zeros: list of (first_row_1based, values)."""
    nz = np.flatnonzero(col != 0)
    if nz.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(nz) > 1)
    starts = np.r_[0, breaks + 1]
    ends = np.r_[breaks, nz.size - 1]
    return [(int(nz[s]) + 1, col[nz[s]:nz[e] + 1]) for s, e in zip(starts, ends)]


def _encode(name, A, binary, storage, precision, form, endian):
    nrow, ncol = A.shape
    is_complex = np.iscomplexobj(A)
    mtype = (3 if is_complex else 1) + (1 if precision == "double" else 0)
    wpv = 2 if precision == "double" else 1  # words per real number
    if form is None:
        form = 1 if nrow == ncol else 2
    nrow_h = -nrow if storage == "bigmat" else nrow
    fdt = np.dtype(np.float64 if precision == "double" else np.float32).newbyteorder(endian)

    def flat(v):
        v = np.asarray(v)
        return np.column_stack([v.real, v.imag]).ravel() if is_complex else v.real.astype(float)

    cols = []  # (icol, irow, nw, [(hdr ints, values)])
    for j in range(ncol):
        strs = _strings(A[:, j])
        if not strs:
            continue
        if storage == "dense":
            r0, r1 = strs[0][0], strs[-1][0] + strs[-1][1].size - 1
            v = flat(A[r0 - 1:r1, j])
            cols.append((j + 1, r0, v.size, [((), v)]))
        else:
            parts, nw = [], 0
            for r0, vals in strs:
                v = flat(vals)
                L = v.size * wpv
                hdr = (L + 1, r0) if storage == "bigmat" else (r0 + 65536 * (L + 1),)
                parts.append((hdr, v))
                nw += len(hdr) + L
            cols.append((j + 1, 0, nw, parts))
    if binary:
        def rec(payload: bytes) -> bytes:
            ln = struct.pack(endian + "i", len(payload))
            return ln + payload + ln
        out = [rec(struct.pack(endian + "4i", ncol, nrow_h, form, mtype) + name.ljust(8).encode("ascii"))]
        for icol, irow, _nw, parts in cols:
            body = b""
            for hdr, v in parts:
                body += struct.pack(endian + f"{len(hdr)}i", *hdr) + np.asarray(v, dtype=fdt).tobytes()
            out.append(rec(struct.pack(endian + "3i", icol, irow, len(body) // 4) + body))
        out.append(rec(struct.pack(endian + "3i", ncol + 1, 1, wpv) + np.ones(1, dtype=fdt).tobytes()))
        return b"".join(out)
    lines = [f"{ncol:8d}{nrow_h:8d}{form:8d}{mtype:8d}{name:<8s}1P,3E23.16"]

    def vlines(v):
        return ["".join(f"{x:23.16E}" for x in v[i:i + 3]) for i in range(0, len(v), 3)]

    for icol, irow, nw, parts in cols:
        lines.append(f"{icol:8d}{irow:8d}{nw:8d}")
        for hdr, v in parts:
            if hdr:
                lines.append("".join(f"{h:8d}" for h in hdr))
            lines.extend(vlines(v))
    lines.append(f"{ncol + 1:8d}{1:8d}{1:8d}")
    lines.append(f"{1.0:23.16E}")
    return "\n".join(lines) + "\n"
