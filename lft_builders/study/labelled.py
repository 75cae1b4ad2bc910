"""A study's results as one labelled ``xarray.Dataset`` (netCDF ``study.nc``) and pandas tables.

Dimensions: ``state`` x ``side`` (the Table-3 robust rows: lowest and highest robust flutter Mach
per fuel state, with the certificate status as a variable), ``fuel`` (the Fig. 9 fuel sweep),
``selected_mach`` (the nominal Tables 1-2 speed rows), ``vg_mach`` x ``mode`` (the p-k V-g sweep)
and ``frequency`` (mu at the critical Mach). Units are in each variable's ``units`` attribute;
missing numbers are NaN. xarray is optional: :func:`write_study_netcdf` does nothing without it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["study_dataset", "table3_frame", "write_study_netcdf"]

_SIDE_KEYS = {  # Table-3 column -> unit
    "mach_flutter": "1", "mach_lower_bound": "1", "mach_upper_bound": "1",
    "mach_certified_bound": "1", "mach_reached": "1", "certified_gap_percent": "%",
    "p_method_scan_mach": "1", "p_method_mach": "1", "p_method_agrees": None, "certified": None,
    "within_mach_range": None, "worst_fuel_lb_per_tank": "lb", "mass_perturbation_from_fff_lb": "lb",
    "mass_perturbation_percent": "%", "damping_perturbation_g": "1",
    "stiffness_perturbation_percent": "%",
}


def _robust(res):
    from mulft.labelled import dataset_from_columns

    rows = res.robust or []
    sides = ("lowest", "highest")
    cols = [r.table3_columns() for r in rows]
    data = {}
    for key, _ in _SIDE_KEYS.items():
        if any(key in c for cs in cols for c in cs):
            data[key] = (("state", "side"), [[c.get(key) for c in cs] for cs in cols])
    data["certificate_status"] = (("state", "side"), [
        ["certified" if c["certified"] else "not certified" for c in cs] for cs in cols])
    data["nominal_mach"] = (("state",), [r.nominal_mach for r in rows])
    data["contains_nominal"] = (("state",), [bool(r.contains_nominal) for r in rows])
    data["confirmed"] = (("state",), [bool(r.confirmed) for r in rows])
    coords = {"state": [r.state for r in rows], "side": list(sides),
              "fuel_lb_per_tank": (("state",), [r.fuel_lb for r in rows])}
    units = {k: u for k, u in _SIDE_KEYS.items() if u is not None}
    units.update(nominal_mach="1", fuel_lb_per_tank="lb")
    return dataset_from_columns(coords, data, units=units)


def _nominal(nm):
    from mulft.labelled import dataset_from_columns

    rows = nm.speed_rows
    keys = [k for k in (rows[0] if rows else {}) if k != "selected_mach"]
    data = {f"nominal_{k}": (("selected_mach",), [r.get(k) for r in rows]) for k in keys}
    coords = {"selected_mach": [r["selected_mach"] for r in rows]}
    sfx = (("_mps", "m/s"), ("_keas", "kt"), ("_hz", "Hz"), ("_percent", "%"))
    units = {f"nominal_{k}": u for k in keys for end, u in sfx if k.endswith(end)}
    ds = dataset_from_columns(coords, data, units=units)
    pk = nm.pk_sweep
    if pk is not None:
        g, f = np.asarray(pk.damping_g, float), np.asarray(pk.frequency_hz, float)
        dims = ("mode", "vg_mach") if g.shape[0] == len(pk.mode_names) else ("vg_mach", "mode")
        vg = dataset_from_columns(
            {"vg_mach": np.asarray(pk.mach, float), "mode": list(pk.mode_names)},
            {"vg_damping_g": (dims, g), "vg_frequency_hz": (dims, f)},
            units={"vg_damping_g": "1", "vg_frequency_hz": "Hz"})
        ds = ds.merge(vg)
    return ds


def _mu(mu):
    from mulft.labelled import dataset_from_columns

    return dataset_from_columns(
        {"frequency": mu["omega_rad_s"], "frequency_hz": (("frequency",), mu["frequency_hz"])},
        {"mu_upper": (("frequency",), mu["mu_upper"]), "mu_lower": (("frequency",), mu["mu_lower"])},
        attrs={"mu_critical_mach": float(mu["mach"]), "mu_critical_state": str(mu["state"]),
               "flutter_omega_rad_s": float(mu["flutter_omega_rad_s"])},
        units={"frequency": "rad/s", "frequency_hz": "Hz", "mu_upper": "1", "mu_lower": "1"})


def study_dataset(res):
    """All numbers of a :class:`lft_builders.study.runner.StudyResult` as one ``xarray.Dataset``.

    Parameters
    ----------
    res : StudyResult
        The study result.

    Returns
    -------
    xarray.Dataset
        See the module docstring for the dimensions; fuel-sweep variables are prefixed
        ``sweep_``; global attributes name the study, case, altitude and program version.
    """
    import mulft
    from mulft.labelled import require_xarray

    xr = require_xarray()
    parts = []
    if res.robust:
        parts.append(_robust(res))
    if res.nominal is not None and res.nominal.speed_rows:
        parts.append(_nominal(res.nominal))
    if res.fuel_sweep is not None:
        fs = res.fuel_sweep.to_dataset()
        attrs = dict(fs.attrs)
        fs = fs.rename({k: f"sweep_{k}" for k in fs.data_vars})
        fs.attrs = {f"sweep_{k}": v for k, v in attrs.items()}
        parts.append(fs)
    mu = res.mu_at_critical
    if mu and "mu_upper" in mu:
        parts.append(_mu(mu))
    ds = xr.merge(parts, combine_attrs="drop_conflicts") if parts else xr.Dataset()
    ds.attrs.update({"title": res.spec.title, "case": res.spec.case, "altitude_m": float(res.spec.altitude_m),
                     "mulft_version": mulft.__version__, "ok": int(res.ok)})
    return ds


def table3_frame(res):
    """The Table-3 columns of a study as a pandas DataFrame indexed by (state, side).

    Parameters
    ----------
    res : StudyResult
        The study result.

    Returns
    -------
    pandas.DataFrame
    """
    import pandas as pd

    df = pd.DataFrame(res.table3)
    return df.set_index(["state", "side"]) if len(df) else df


def write_study_netcdf(res, out_dir):
    """Write ``study.nc`` (:func:`study_dataset`) into ``out_dir`` when xarray is installed.

    Parameters
    ----------
    res : StudyResult
        The study result.
    out_dir : str or Path
        The report folder.

    Returns
    -------
    str or None
        The file written (None: xarray is not installed).
    """
    from pathlib import Path

    from mulft.labelled import has_xarray, write_netcdf

    if not has_xarray():
        return None
    p = Path(out_dir) / "study.nc"
    write_netcdf(study_dataset(res), p)
    return str(p)
