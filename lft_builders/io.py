"""Import/export of GAF tables, modal models and RFAs as NumPy ``.npz`` or MATLAB ``.mat`` files.

The file holds plain arrays and a ``kind`` tag (``"GAFTable"``, ``"ModalModel"`` or ``"RFA"``), so
it can be read without this package (in MATLAB: ``load('table.mat')`` gives ``k``, ``Q`` (complex,
n_mach x n_k x n x n), ``b_ref``, ``mach``, ``names``). The format is chosen by the extension.

Examples
--------
>>> import numpy as np, tempfile, os
>>> from lft_builders.aero.table import GAFTable
>>> t = GAFTable([0.0, 1.0], np.ones((2, 1, 1)) * (1 + 1j), b_ref=0.5)
>>> path = os.path.join(tempfile.mkdtemp(), "t.mat")
>>> save(path, t)
>>> u = load(path)
>>> type(u).__name__, u.b_ref, complex(u.Q[0, 1, 0, 0])
('GAFTable', 0.5, (1+1j))
"""

from __future__ import annotations

import os

import numpy as np

from lft_builders.aero.table import GAFTable
from lft_builders.modal import ModalModel
from lft_builders.aero.rfa import RFA

__all__ = ["save", "load"]


def _pack(obj) -> dict:
    if isinstance(obj, GAFTable):
        return {"kind": "GAFTable", "k": obj.k, "Q": obj.Q, "b_ref": obj.b_ref, "mach": obj.mach,
                "names": np.array(obj.names or [], dtype=object), "source": obj.source}
    if isinstance(obj, ModalModel):
        return {"kind": "ModalModel", "M": obj.M, "K": obj.K, "C": obj.C, "damping_g": obj.damping_g,
                "names": np.array(obj.names, dtype=object)}
    if isinstance(obj, RFA):
        return {"kind": "RFA", "coefficients": obj.coefficients, "betas": obj.betas, "b_ref": obj.b_ref,
                "mach": obj.mach, "k": obj.k, "element_error": obj.element_error,
                "overall_error": obj.overall_error, "max_error": obj.max_error,
                "names": np.array(obj.names or [], dtype=object)}
    raise TypeError(f"can save a GAFTable, ModalModel or RFA, got {type(obj).__name__}")


def _fmt(path) -> str:
    ext = os.path.splitext(os.fspath(path))[1].lower()
    if ext not in (".npz", ".mat"):
        raise ValueError(f"file extension must be .npz or .mat, got {ext!r} ({path})")
    return ext


def save(path, obj) -> None:
    """Save a GAFTable, ModalModel or RFA to ``path`` (``.npz`` or ``.mat``).

    Parameters
    ----------
    path : str
        Output file; the extension (``.npz`` or ``.mat``) chooses the format.
    obj : GAFTable, ModalModel or RFA
        The object to save (its type is stored as the file's ``kind``).
    """
    ext = _fmt(path)
    d = _pack(obj)
    if ext == ".npz":
        d = {k: (np.array(v) if not isinstance(v, np.ndarray) else v) for k, v in d.items()}
        d["names"] = np.array([str(s) for s in d["names"]], dtype=str)
        np.savez(path, **d)
    else:
        import scipy.io

        scipy.io.savemat(path, d, do_compression=True)


def _names(v):
    a = np.asarray(v, dtype=object).ravel()
    out = []
    for x in a:
        x = np.asarray(x).ravel()
        out.append("".join(str(c) for c in x) if x.dtype.kind == "U" and x.size > 1 else str(x[0]) if x.size
                   else "")
    return out or None


def load(path):
    """Load what :func:`save` wrote (the object type comes from the file's ``kind``).

    Parameters
    ----------
    path : str
        A ``.npz`` or ``.mat`` file written by :func:`save`.

    Returns
    -------
    GAFTable, ModalModel or RFA

    Raises
    ------
    FileNotFoundError, ValueError, KeyError
        Missing file, unknown extension or kind, missing fields (named).
    """
    ext = _fmt(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"file not found: {path}")
    if ext == ".npz":
        with np.load(path, allow_pickle=False) as f:
            d = {k: f[k] for k in f.files}
    else:
        import scipy.io

        d = scipy.io.loadmat(path, squeeze_me=False, chars_as_strings=True)
    if "kind" not in d:
        raise KeyError(f"{path}: no 'kind' field (not written by lft_builders.io.save)")
    kind = str(np.asarray(d["kind"]).ravel()[0]).strip()

    def get(name):
        if name not in d:
            raise KeyError(f"{path}: field {name!r} missing for a {kind}")
        return np.asarray(d[name])

    def scalar(name):
        return float(get(name).ravel()[0])

    if kind == "GAFTable":
        mach = get("mach").ravel()
        Q = get("Q")
        k = get("k").ravel()
        Q = Q.reshape(mach.size, k.size, *Q.shape[-2:]) if Q.ndim != 4 else Q
        src_a = np.asarray(d.get("source", [""])).ravel()
        src = str(src_a[0]) if src_a.size else ""
        return GAFTable(k, Q, scalar("b_ref"), None if np.all(np.isnan(mach)) else mach,
                        names=_names(get("names")) if get("names").size else None, source=src)
    if kind == "ModalModel":
        return ModalModel(get("M"), get("K"), get("C"), damping_g=get("damping_g").ravel(),
                          names=_names(get("names")))
    if kind == "RFA":
        c = get("coefficients")
        mach = get("mach").ravel()
        betas = get("betas").ravel()
        n = c.shape[-1]
        c = c.reshape(mach.size, 3 + betas.size, n, n)
        return RFA(c, betas, scalar("b_ref"), mach, get("k").ravel(),
                   get("element_error").reshape(mach.size, n, n), scalar("overall_error"),
                   scalar("max_error"), _names(get("names")) if get("names").size else None)
    raise ValueError(f"{path}: unknown kind {kind!r}")
