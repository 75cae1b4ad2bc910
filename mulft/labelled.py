"""Labelled results: :mod:`xarray` Datasets (and netCDF files) of sweeps and studies.

xarray is optional (``pip install 'mulft[distributed]'`` installs it with dask); it is imported
only when a Dataset is asked for. :func:`dataset_from_columns` builds a Dataset from named columns
on named dimensions, turning ``None`` into NaN; :func:`write_netcdf` writes one with the first
netCDF engine that is installed (h5netcdf, netCDF4, then scipy's netCDF-3 writer).

Examples
--------
>>> ds = dataset_from_columns({"frequency": [1.0, 2.0]}, {"mu_upper": (("frequency",), [0.5, None])},
...                           attrs={"units": "rad/s"})
>>> [round(float(x), 2) for x in ds["mu_upper"].fillna(-1).values]
[0.5, -1.0]
"""

from __future__ import annotations

import importlib.util

import numpy as np

__all__ = ["require_xarray", "dataset_from_columns", "write_netcdf", "mu_sweep_dataset", "has_xarray"]

_ENGINES = ("h5netcdf", "netCDF4", "scipy")
_NEEDS = {"h5netcdf": ("h5netcdf", "h5py"), "netCDF4": ("netCDF4",), "scipy": ("scipy",)}  # engine: its modules


def has_xarray() -> bool:
    """True when xarray is installed (without importing it)."""
    return importlib.util.find_spec("xarray") is not None


def require_xarray():
    """The :mod:`xarray` module, or an ImportError saying how to install it."""
    try:
        import xarray
    except ImportError as exc:
        raise ImportError("labelled results need xarray: pip install 'mulft[distributed]' "
                          "(or xarray)") from exc
    return xarray


def _values(v):
    if isinstance(v, np.ndarray) and v.dtype.kind in "fcbiu":
        return v
    arr = np.asarray(v, dtype=object)
    flat = [x for x in arr.ravel() if x is not None]
    if all(isinstance(x, (bool, np.bool_)) for x in flat) and len(flat) == arr.size:
        return arr.astype(bool)
    if all(isinstance(x, (int, float, np.integer, np.floating, bool, np.bool_)) for x in flat):
        return np.array([np.nan if x is None else float(x) for x in arr.ravel()]).reshape(arr.shape)
    return np.array(["" if x is None else str(x) for x in arr.ravel()], dtype=str).reshape(arr.shape)


def dataset_from_columns(coords: dict, data: dict, attrs: dict | None = None, units: dict | None = None):
    """An ``xarray.Dataset`` from coordinates and ``name -> (dims, values)`` columns.

    Parameters
    ----------
    coords : dict
        Coordinate name -> values, or ``(dims, values)`` for a coordinate along another dimension.
    data : dict
        Variable name -> ``(dims, values)``; ``None`` in numbers becomes NaN, in text ``""``.
    attrs : dict, optional
        Global attributes.
    units : dict, optional
        Variable or coordinate name -> unit (the ``units`` attribute).

    Returns
    -------
    xarray.Dataset
    """
    xr = require_xarray()
    cs = {k: (v[0], _values(v[1])) if isinstance(v, tuple) else (k, _values(v)) for k, v in coords.items()}
    ds = xr.Dataset({k: (dims, _values(v)) for k, (dims, v) in data.items()}, coords=cs,
                    attrs=dict(attrs or {}))
    for k, u in (units or {}).items():
        if k in ds.variables:
            ds[k].attrs["units"] = u
    return ds


def write_netcdf(ds, path, engine=None):
    """Write a Dataset to a netCDF file with the first installed engine (or ``engine``).

    Parameters
    ----------
    ds : xarray.Dataset
        The data.
    path : str or Path
        Output file (``.nc``).
    engine : str, optional
        ``"h5netcdf"``, ``"netCDF4"`` or ``"scipy"`` (default: the first installed of these).

    Returns
    -------
    str
        The engine used.
    """
    if engine is None:
        engine = next((e for e in _ENGINES if all(importlib.util.find_spec(m) is not None for m in _NEEDS[e])),
                      None)
        if engine is None:
            raise ImportError("writing netCDF needs h5netcdf, netCDF4 or scipy")
    out = ds
    if engine == "scipy":  # netCDF-3 has no booleans or variable-length strings
        out = ds.copy()
        for k in list(out.variables):
            if out[k].dtype == bool:
                out[k] = out[k].astype("i1")
    out.to_netcdf(path, engine=engine)
    return engine


def mu_sweep_dataset(sw):
    """The Dataset of a :class:`mulft.MuSweep`: bounds and solver status on the ``frequency`` dimension.

    Parameters
    ----------
    sw : MuSweep
        The sweep.

    Returns
    -------
    xarray.Dataset
        ``mu_upper``, ``mu_lower``, ``status`` (per frequency), coordinate ``frequency`` [rad/s];
        attributes ``peak_upper``, ``peak_lower``, ``peak_omega_rad_s``, ``n_failed``.
    """
    status = [str(getattr(r, "status", "ok")) for r in sw.results]
    ds = dataset_from_columns(
        {"frequency": np.asarray(sw.omega, float)},
        {"mu_upper": (("frequency",), np.asarray(sw.upper, float)),
         "mu_lower": (("frequency",), np.asarray(sw.lower, float)),
         "status": (("frequency",), status)},
        attrs={"peak_upper": float(sw.peak_upper), "peak_lower": float(sw.peak_lower),
               "peak_omega_rad_s": float(sw.peak_omega), "n_failed": int(sw.n_failed)},
        units={"frequency": "rad/s", "mu_upper": "1", "mu_lower": "1"},
    )
    return ds
