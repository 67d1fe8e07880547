"""Study results as a labelled xarray Dataset in a netCDF-4 file, written incrementally.

The file is created once with every variable at its full size (points × modes, NaN) and a
``completed`` flag per point; each finished chunk of points is then written in place and its
flags set last, so a study that is killed keeps every chunk it finished, and a resumed study
computes only the points whose flag is still 0.  Writes into pre-allocated storage change no
HDF5 metadata, so an interrupted writer cannot corrupt what was written before.

Layout: dims ``point``, ``mode`` (1-based; mode 1 the rigid-body mode) and ``category``; every
study parameter is a coordinate on ``point``; attributes record the system, formulation, basis
sizes, speed, the drivedyn version and a fingerprint of the study (to refuse resuming a
different one).  :func:`as_grid` turns a grid study into one dimension per parameter.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import xarray as xr

from ..errors import InputError

__all__ = ["ENGINE", "as_grid", "completed", "create", "fingerprint_of", "load", "write"]

ENGINE = "h5netcdf"
FLOAT_VARIABLES = ("frequency_dimensionless", "frequency_hz", "growth_rate_dimensionless")


def create(
    path: str | Path,
    names: tuple[str, ...],
    values: np.ndarray,
    count: int,
    categories: list[str],
    attrs: Mapping[str, object],
    sensitivities: bool = False,
) -> None:
    """Write an empty study file (all NaN, nothing completed); atomic (temporary file + rename).

    With ``sensitivities`` the file also holds ``frequency_hz_sensitivity`` (point, mode,
    parameter): ∂f/∂p in Hz per unit of each parameter (NaN for non-linear parameters)."""
    path = Path(path)
    N = values.shape[0]
    nan = np.full((N, count), np.nan)
    ds = xr.Dataset(
        {
            **{v: (("point", "mode"), nan.copy()) for v in FLOAT_VARIABLES},
            "energy_fraction": (("point", "mode", "category"), np.full((N, count, len(categories)), np.nan)),
            "completed": (("point",), np.zeros(N, dtype=np.int8)),
        },
        coords={
            "point": np.arange(N),
            "mode": np.arange(1, count + 1),
            "category": np.array(categories, dtype=object),
            **{n: (("point",), values[:, j]) for j, n in enumerate(names)},
        },
        attrs={k: _attr(v) for k, v in attrs.items()},
    )
    ds["frequency_dimensionless"].attrs = {"long_name": "natural frequency ω (dimensionless, time scale of shaft 1)"}
    ds["frequency_hz"].attrs = {"long_name": "natural frequency", "units": "Hz"}
    ds["growth_rate_dimensionless"].attrs = {"long_name": "growth rate σ = Re λ (dimensionless)"}
    ds["energy_fraction"].attrs = {"long_name": "fraction of the modal strain energy per category"}
    ds["completed"].attrs = {"long_name": "1 where the point has been computed"}
    if sensitivities:
        ds["frequency_hz_sensitivity"] = (("point", "mode", "parameter"), np.full((N, count, len(names)), np.nan))
        ds = ds.assign_coords(parameter=np.array(names, dtype=object))
        ds["frequency_hz_sensitivity"].attrs = {"long_name": "∂f/∂p: Hz per unit of the parameter (linear parameters, non-spinning points)"}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    ds.to_netcdf(tmp, engine=ENGINE)
    os.replace(tmp, path)


def _attr(v):
    if isinstance(v, (str, int, float, np.integer, np.floating)):
        return v
    return json.dumps(v)


def write(path: str | Path, start: int, stop: int, data: Mapping[str, np.ndarray]) -> None:
    """Write points start..stop-1 (arrays keyed like the variables) and then flag them done."""
    import h5netcdf

    with h5netcdf.File(path, "r+") as f:
        for name, arr in data.items():
            f.variables[name][start:stop, ...] = arr
        f.flush()
        f.variables["completed"][start:stop] = 1


def completed(path: str | Path) -> np.ndarray:
    import h5netcdf

    with h5netcdf.File(path, "r") as f:
        return np.asarray(f.variables["completed"][...]).astype(bool)


def fingerprint_of(path: str | Path) -> str | None:
    import h5netcdf

    try:
        with h5netcdf.File(path, "r") as f:
            return f.attrs.get("fingerprint")
    except OSError:
        return None


def chunk_of(path: str | Path) -> int | None:
    """The chunk size a study file was written with (None if unreadable)."""
    import h5netcdf

    try:
        with h5netcdf.File(path, "r") as f:
            c = f.attrs.get("chunk")
            return int(c) if c is not None else None
    except (OSError, ValueError, TypeError):
        return None


def load(path: str | Path) -> xr.Dataset:
    """The study as an in-memory Dataset (the file is closed again)."""
    if not Path(path).is_file():
        raise InputError("--out", str(path), "an existing study file")
    with xr.open_dataset(path, engine=ENGINE) as ds:
        return ds.load()


def as_grid(ds: xr.Dataset) -> xr.Dataset:
    """A grid study with one dimension per parameter instead of ``point`` (NaN where a
    combination was not part of the study)."""
    names = json.loads(ds.attrs["parameters"])
    return ds.drop_vars("point").set_index(point=names).unstack("point")
