"""File readers behind :func:`lft_builders.cases.user_model.build_user_model` (SI out).

* :func:`load_nastran_source`: OP4 (+ deck, + F06) -> modal model, GAF table, deck, reference;
* :func:`load_matrices_source`: .npz / .mat / .h5 / .csv modal matrices and aero tables;
* :func:`f06_flutter_crossings`: NASTRAN's own flutter points from an F06 FLUTTER SUMMARY (the
  damping sign change of each point interpolated linearly in velocity, as NASTRAN's printed table
  is read by an analyst).

The layouts are documented in ``docs/user_models.md``.
"""

from __future__ import annotations

import os

import numpy as np

__all__ = ["ModelInputError", "load_nastran_source", "load_matrices_source", "f06_flutter_crossings"]


class ModelInputError(ValueError):
    """A user model cannot be built: the message names the key, the file and the value."""


def _err(key, msg):
    return ModelInputError(f"[model] {key}: {msg}")


def f06_flutter_crossings(f06_path, *, mach=None, units=None, g_noise: float = 1e-6) -> list[dict]:
    """Flutter crossings (damping g from <= 0 to > 0) of every point of an F06 FLUTTER SUMMARY.

    Parameters
    ----------
    f06_path : str
    mach : float, optional
        Keep only the tables at this Mach number.
    units : UnitSystem, optional
        Units of the F06 velocities (converted to m/s; default SI).
    g_noise : float
        Sign changes with both dampings below this are round-off (aero-free modes print g ~ 1e-13).

    Returns
    -------
    list of dict
        ``point``, ``mach``, ``density_ratio``, ``speed_mps``, ``frequency_hz``, ``kfreq``, sorted by
        speed. Points whose frequency is zero at the crossing (divergence) are left out.
    """
    from lft_builders.aero.nastran import read_f06_flutter_summary

    out = []
    for tbl in read_f06_flutter_summary(f06_path):
        if mach is not None and abs(tbl["mach"] - mach) > 1e-9:
            continue
        g, V, fr, kf = tbl["damping"], tbl["velocity"], tbl["frequency"], tbl["kfreq"]
        big = np.maximum(np.abs(g[:-1]), np.abs(g[1:])) > g_noise
        for i in np.flatnonzero((g[:-1] <= 0) & (g[1:] > 0) & big):
            t = g[i] / (g[i] - g[i + 1])
            f = fr[i] + t * (fr[i + 1] - fr[i])
            if f <= 1e-9:
                continue
            v = V[i] + t * (V[i + 1] - V[i])
            out.append({"point": tbl["point"], "mach": tbl["mach"], "density_ratio": tbl["density_ratio"],
                        "speed_mps": float(v if units is None else units.to_si("speed", v)),
                        "frequency_hz": float(f), "kfreq": float(kf[i] + t * (kf[i + 1] - kf[i]))})
    return sorted(out, key=lambda d: d["speed_mps"])


def _first(mats, names):
    for n in names:
        if n in mats:
            return mats[n]
    return None


def load_nastran_source(spec, u) -> dict:
    """Modal model, GAF table, deck and F06 reference of a ``source = "nastran"`` spec (SI).

    Parameters
    ----------
    spec : UserModelSpec
        The validated description (:mod:`lft_builders.cases.user_model`).
    u : UnitSystem
        Unit system of the files (:func:`lft_builders.units.unit_system`).
    """
    from lft_builders.aero.bulk_data import read_deck
    from lft_builders.aero.nastran import read_f06_eigenvalues, read_nastran_gaf, read_op4
    from lft_builders.modal import ModalModel

    mats = {}
    for f in spec.op4:
        for name, lst in read_op4(f).items():
            mats.setdefault(name.upper(), (f, lst))
    deck = read_deck(spec.bdf) if spec.bdf else None
    qname = next((n for n in ("QHH", "QHHL") if n in mats), None)
    if qname is None:
        raise _err("op4", f"no QHH or QHHL matrix in {spec.op4} (found {sorted(mats)})")
    qfile = mats[qname][0]
    refc = spec.refc if spec.refc is not None else (deck.refc if deck is not None else None)
    if refc is None:
        raise _err("refc", "missing (no AERO/AEROS card in a deck): give refc = <reference chord>")
    if deck is None:
        raise _err("bdf", "missing: the (Mach, k) list comes from the deck's MKAERO1/MKAERO2 cards")
    table = read_nastran_gaf(qfile, bdf_path=spec.bdf, refc_m=float(u.to_si("length", refc)), matrix=qname)
    from lft_builders.aero.table import GAFTable

    table = GAFTable(table.k, table.Q * u.factor("gaf"), table.b_ref,
                     None if np.all(np.isnan(table.mach)) else table.mach, source=table.source,
                     meta=table.meta)
    n = table.n_modes
    kh, mh, bh = (_first({k: v[1] for k, v in mats.items()}, [nm]) for nm in ("KHH", "MHH", "BHH"))
    f06 = None
    if kh is not None:
        K = kh[0].data.real
        M = mh[0].data.real if mh is not None else np.eye(n)
        C = bh[0].data.real if bh is not None else None
    elif spec.f06:
        f06 = read_f06_eigenvalues(spec.f06)
        if f06["mode"].size < n:
            raise _err("f06", f"{spec.f06}: the eigenvalue table has {f06['mode'].size} modes, QHH has {n}")
        M = np.diag(f06["generalized_mass"][:n])
        K = np.diag(f06["generalized_stiffness"][:n])
        C = None
    else:
        raise _err("op4", "no KHH in the OP4 and no f06 with the real eigenvalue table: the modal "
                   "stiffness is unknown")
    if K.shape != (n, n) or M.shape != (n, n):
        raise _err("op4", f"MHH {M.shape} / KHH {K.shape} do not match QHH's {n} modes")
    M = u.to_si("generalized_mass", M)
    K = u.to_si("generalized_stiffness", K)
    C = None if C is None else u.to_si("generalized_damping", C)
    modal = ModalModel(M, K, C, damping_g=spec.damping_g, names=[f"mode {j + 1}" for j in range(n)])
    ref = {}
    if spec.f06:
        fc = deck.flutter_card(spec.flutter_card) if deck.flutter else None
        mach = spec.mach if spec.mach is not None else (fc.machs[0] if fc is not None else None)
        cr = f06_flutter_crossings(spec.f06, mach=mach, units=u)
        ref = {"source": f"NASTRAN F06 FLUTTER SUMMARY ({os.path.basename(spec.f06)}), damping sign change "
                         "interpolated linearly in velocity", "crossings": cr}
        if cr:
            ref.update({"flutter_speed_mps": cr[0]["speed_mps"], "flutter_frequency_hz": cr[0]["frequency_hz"],
                        "flutter_point": cr[0]["point"]})
        e = f06 if f06 is not None else read_f06_eigenvalues(spec.f06)
        ref["f06_modal_frequencies_hz"] = [float(x) for x in e["cycles"][:n]]
    return {"modal": modal, "table": table, "deck": deck, "reference": ref}


# ------------------------------------------------------------------------------ matrices


def _read_arrays(path) -> dict:
    ext = os.path.splitext(path)[1].lower()
    if ext == ".npz":
        with np.load(path, allow_pickle=False) as f:
            return {k: f[k] for k in f.files}
    if ext == ".mat":
        import scipy.io

        return {k: v for k, v in scipy.io.loadmat(path).items() if not k.startswith("__")}
    if ext in (".h5", ".hdf5"):
        try:
            import h5py
        except ImportError as exc:  # not installed, or a broken install: say which
            raise ImportError(f"{path}: reading HDF5 needs the 'h5py' package (pip install h5py); "
                              f"import failed: {exc}") from exc
        out = {}
        with h5py.File(path, "r") as f:
            for k, v in f.items():
                if hasattr(v, "shape"):
                    out[k] = v[()]
            for k, v in f.attrs.items():
                out.setdefault(k, np.asarray(v))
        return out
    raise ValueError(f"{path}: unsupported extension {ext!r} (.npz, .mat, .h5, .csv)")


def _get(d, path, *names, required=True):
    for n in names:
        for k in d:
            if k.lower() == n.lower():
                return np.asarray(d[k])
    if required:
        raise KeyError(f"{path}: no array named {' or '.join(names)} (file has {sorted(d)})")
    return None


def _modal_csv(path):
    a = np.genfromtxt(path, delimiter=",", names=True)
    cols = a.dtype.names or ()
    if "frequency_hz" not in cols:
        raise KeyError(f"{path}: the CSV needs a header with a frequency_hz column (has {list(cols)})")
    f = np.atleast_1d(a["frequency_hz"]).astype(float)
    m = np.atleast_1d(a["generalized_mass"]).astype(float) if "generalized_mass" in cols else np.ones_like(f)
    g = np.atleast_1d(a["damping_g"]).astype(float) if "damping_g" in cols else None
    return np.diag(m), np.diag(m * (2 * np.pi * f) ** 2), None, g


def _aero_csv(path):
    a = np.genfromtxt(path, delimiter=",", names=True)
    need = {"mach", "k", "row", "col", "real", "imag"}
    cols = set(a.dtype.names or ())
    if not need <= cols:
        raise KeyError(f"{path}: the CSV needs columns {sorted(need)} (has {sorted(cols)})")
    machs, ks = np.unique(a["mach"]), np.unique(a["k"])
    n = int(max(a["row"].max(), a["col"].max()))
    Q = np.full((machs.size, ks.size, n, n), np.nan + 0j)
    for r in np.atleast_1d(a):
        Q[np.searchsorted(machs, r["mach"]), np.searchsorted(ks, r["k"]), int(r["row"]) - 1,
          int(r["col"]) - 1] = r["real"] + 1j * r["imag"]
    if np.isnan(Q.real).any():
        raise ValueError(f"{path}: the (Mach, k, row, col) grid is incomplete")
    return ks, Q, machs


def load_matrices_source(spec, u) -> dict:
    """Modal model and GAF table of a ``source = "matrices"`` spec (SI).

    Parameters
    ----------
    spec : UserModelSpec
        The validated description (:mod:`lft_builders.cases.user_model`).
    u : UnitSystem
        Unit system of the files (:func:`lft_builders.units.unit_system`).
    """
    from lft_builders import io
    from lft_builders.aero.table import GAFTable
    from lft_builders.modal import ModalModel

    p = spec.modal
    if p.lower().endswith(".csv"):
        M, K, C, g = _modal_csv(p)
    else:
        d = _read_arrays(p)
        if "kind" in d:
            mm = io.load(p)
            M, K, C, g = mm.M, mm.K, mm.C, mm.damping_g
        else:
            M, K = _get(d, p, "M", "MHH").real, _get(d, p, "K", "KHH").real
            C = _get(d, p, "C", "BHH", required=False)
            C = None if C is None else C.real
            g = _get(d, p, "damping_g", required=False)
    g = spec.damping_g if spec.damping_g is not None else g
    modal = ModalModel(u.to_si("generalized_mass", M), u.to_si("generalized_stiffness", K),
                       None if C is None else u.to_si("generalized_damping", C), damping_g=g,
                       names=[f"mode {j + 1}" for j in range(np.shape(M)[0])])
    a = spec.aero
    if a.lower().endswith(".csv"):
        ks, Q, machs = _aero_csv(a)
        b = None
    else:
        d = _read_arrays(a)
        if "kind" in d:
            t = io.load(a)
            ks, Q, machs, b = t.k, t.Q, t.mach, t.b_ref
        else:
            ks, Q = _get(d, a, "k").ravel().astype(float), _get(d, a, "Q")
            machs = _get(d, a, "mach", required=False)
            bb, rc = _get(d, a, "b_ref", required=False), _get(d, a, "refc", required=False)
            b = float(bb.ravel()[0]) if bb is not None else (0.5 * float(rc.ravel()[0]) if rc is not None else None)
    if spec.refc is not None:
        b = 0.5 * spec.refc
    if b is None:
        raise _err("refc", f"missing: {a} has no b_ref or refc; give refc = <reference chord>")
    b_si = float(u.to_si("length", b))
    Q = np.asarray(Q, complex) * u.factor("gaf")
    machs = None if machs is None or np.all(np.isnan(np.asarray(machs, float))) else np.asarray(machs, float).ravel()
    table = GAFTable(ks, Q, b_si, machs, source=f"user table {os.path.basename(a)}")
    if table.n_modes != modal.n_modes:
        raise ValueError(f"{a}: the table has {table.n_modes} modes, {p} has {modal.n_modes}")
    return {"modal": modal, "table": table, "deck": None, "reference": {}}
