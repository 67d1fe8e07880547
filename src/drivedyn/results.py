"""Results as tables and labelled arrays (pandas, xarray), in SI where the scales are known, and small plots.

The result classes (:class:`~drivedyn.Modes`, :class:`~drivedyn.Response`,
:class:`~drivedyn.study.sweep.SweepResult`, :class:`~drivedyn.study.runup.Runup`) call these
through their ``to_dataframe()``, ``to_xarray()`` and ``plot()`` methods; pandas, xarray and
matplotlib are imported only when one of them is used.

Conventions: modes are numbered from 1 as everywhere in drivedyn (mode 1 is the rigid-body
rotation); energy fractions are columns ``energy_fraction_<category>``; complex response
amplitudes keep their phase (``_amplitude`` and ``_phase_deg`` columns in a DataFrame, complex
variables in a Dataset); units are in ``attrs``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd
    import xarray as xr

    from .analysis import Modes, Response
    from .scales import Scales

__all__ = [
    "SI_UNITS",
    "check_target",
    "modes_dataframe",
    "modes_dataset",
    "phase_aligned",
    "plot_target",
    "response_dataframe",
    "response_dataset",
    "response_si",
    "runup_dataframe",
    "runup_dataset",
    "sweep_dataframe",
    "sweep_dataset",
]

# dimensionless unit of an output -> (SI unit, scale attribute of Scales that converts it)
SI_UNITS: dict[str, tuple[str, str | None]] = {
    "L1": ("m", "length"),
    "E1·Isy1/L1²": ("N", "force"),
    "E1·Isy1/L1": ("N·m", "rotational_stiffness"),  # a moment (the reaction of a clamping bearing)
    "rad": ("rad", None),
    "N": ("N", None),
}


# ------------------------------------------------------------------------------------------------
# modes
# ------------------------------------------------------------------------------------------------
def modes_dataframe(modes: Modes) -> pd.DataFrame:
    """One row per mode (index ``mode``, 1-based): frequencies, growth rate, whirl, energy fractions."""
    import pandas as pd

    fr = modes.energy_fractions()
    data: dict[str, Any] = {
        "frequency_dimensionless": modes.frequencies_dimensionless,
        "frequency_hz": modes.frequencies_hz,
        "growth_rate_dimensionless": modes.growth_rates_dimensionless,
        "rigid_body": np.asarray(modes.rigid, dtype=bool),
        "whirl": pd.Series(modes.whirl, dtype=object),  # None where a mode has no whirl label (not a str column)
    }
    for c, v in fr.items():
        data[f"energy_fraction_{c}"] = v
    df = pd.DataFrame(data)
    df.index = pd.RangeIndex(1, modes.count + 1, name="mode")
    df.attrs.update(_modes_attrs(modes))
    return df


def phase_aligned(modes: Modes) -> Modes:
    """A copy of ``modes`` whose complex shapes are turned so that each one's largest coordinate is real.

    The real part of a gyroscopic mode is then its shape at the instant of largest displacement,
    which is what a plot of ``Re(shape)`` should show (real shapes are returned unchanged).
    """
    import dataclasses

    q = modes.shapes
    if not np.iscomplexobj(q):
        return modes
    k = np.argmax(np.abs(q), axis=0)
    ref = q[k, np.arange(q.shape[1])]
    turn = np.where(np.abs(ref) > 0, np.conj(ref) / np.maximum(np.abs(ref), 1e-300), 1.0)
    return dataclasses.replace(modes, shapes=q * turn[None, :])


def _modes_attrs(modes: Modes) -> dict[str, Any]:
    d = modes.drive
    return {
        "system": d.system.name,
        "formulation": d.formulation,
        "speed_dimensionless": modes.speed_dimensionless,
        "speed_rpm": float(d.scales.speed_rad_s(modes.speed_dimensionless) * 60 / (2 * math.pi)),
        "basis_bending": d.basis.bending,
        "basis_torsion": d.basis.torsion,
        "basis_family": d.basis.family,
    }


def modes_dataset(modes: Modes) -> xr.Dataset:
    """Dataset with dims ``mode`` (1-based) and ``category``: frequencies, growth rates, energies and fractions."""
    import xarray as xr

    cats = modes.categories
    fr = modes.energy_fractions()
    whirl = np.array(["" if w is None else w for w in modes.whirl], dtype=str)
    ds = xr.Dataset(
        {
            "frequency_dimensionless": ("mode", modes.frequencies_dimensionless),
            "frequency_hz": ("mode", modes.frequencies_hz, {"units": "Hz"}),
            "growth_rate_dimensionless": ("mode", modes.growth_rates_dimensionless),
            "rigid_body": ("mode", np.asarray(modes.rigid, dtype=bool)),
            "whirl": ("mode", whirl, {"description": "forward, backward or empty (no whirl label)"}),
            "energy": (
                ("mode", "category"),
                np.array([np.abs(modes.energies[c]) for c in cats]).T,
                {"description": "time-averaged modal strain energy (dimensionless, normalised eigenvector)"},
            ),
            "energy_fraction": (("mode", "category"), np.array([fr[c] for c in cats]).T),
        },
        coords={"mode": np.arange(1, modes.count + 1), "category": cats},
        attrs=_modes_attrs(modes),
    )
    return ds


# ------------------------------------------------------------------------------------------------
# response
# ------------------------------------------------------------------------------------------------
def response_si(response: Response, scales: Scales) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The response's outputs converted to SI: deflections in m, forces in N, twists in rad.

    Outputs already in SI (``belt_tension_newton``) are left out when their dimensionless twin is
    present, so that each quantity appears once.
    """
    out: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for name, val in response.outputs.items():
        unit = response.units[name]
        if unit not in SI_UNITS:
            raise InputError("unit", unit, f"one of {list(SI_UNITS)}")
        if unit == "N" and name.replace("_newton", "") in response.outputs:
            continue
        si, attr = SI_UNITS[unit]
        out[name] = val * (getattr(scales, attr) if attr else 1.0)
        units[name] = si
    return out, units


def response_dataframe(response: Response) -> pd.DataFrame:
    """One row per excitation frequency: ``<output>_amplitude`` and ``<output>_phase_deg`` columns."""
    import pandas as pd

    data: dict[str, np.ndarray] = {}
    if response.hz_per_unit is not None:
        data["frequency_hz"] = response.frequencies_dimensionless * response.hz_per_unit
    for name, val in response.outputs.items():
        data[f"{name}_amplitude"] = np.abs(val)
        data[f"{name}_phase_deg"] = np.degrees(np.angle(val))
    df = pd.DataFrame(data, index=pd.Index(response.frequencies_dimensionless, name="frequency_dimensionless"))
    df.attrs.update({"damping_ratio": response.damping, "modes_used": response.modes_used, "units": dict(response.units)})
    return df


def response_dataset(response: Response) -> xr.Dataset:
    """Dataset over ``frequency`` (dimensionless) with one complex variable per output (``units`` attribute)."""
    import xarray as xr

    coords: dict[str, Any] = {
        "frequency": ("frequency", response.frequencies_dimensionless, {"description": "dimensionless excitation frequency p"})
    }
    if response.hz_per_unit is not None:
        coords["frequency_hz"] = ("frequency", response.frequencies_dimensionless * response.hz_per_unit, {"units": "Hz"})
    data = {name: ("frequency", np.asarray(val), {"units": response.units[name]}) for name, val in response.outputs.items()}
    attrs = {
        "damping_ratio": response.damping,
        "modes_used": "all" if response.modes_used is None else ",".join(map(str, response.modes_used)),
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


# ------------------------------------------------------------------------------------------------
# sweeps and run-ups
# ------------------------------------------------------------------------------------------------
def sweep_dataframe(result) -> pd.DataFrame:
    """Long table: one row per (parameter value, sorted mode) with its tracked branch and energy fractions."""
    import pandas as pd

    nv, nm = result.frequencies.shape
    data: dict[str, Any] = {
        result.param: np.repeat(result.values, nm),
        "mode": np.tile(np.arange(1, nm + 1), nv),
        "branch": result.labels.ravel(),
        "frequency_dimensionless": result.frequencies.ravel(),
        "frequency_hz": result.frequencies_hz.ravel(),
    }
    if result.rigid.size:
        data["rigid_body"] = result.rigid.ravel()
    for c, v in result.fractions.items():
        data[f"energy_fraction_{c}"] = v.ravel()
    df = pd.DataFrame(data).set_index([result.param, "mode"])
    df.attrs.update({"system": result.system, "param": result.param, "reference": result.reference,
                     "veerings": [v.to_dict() for v in result.veerings]})  # fmt: skip
    return df


def sweep_dataset(result) -> xr.Dataset:
    """Dataset with dims (``value``, ``mode``) and ``category``; the parameter's values are the ``value`` coordinate."""
    import xarray as xr

    cats = list(result.fractions)
    nm = result.frequencies.shape[1]
    ds = xr.Dataset(
        {
            "frequency_dimensionless": (("value", "mode"), result.frequencies),
            "frequency_hz": (("value", "mode"), result.frequencies_hz, {"units": "Hz"}),
            "branch": (
                ("value", "mode"),
                result.labels,
                {"description": "tracked branch (sorted mode number at the reference value)"},
            ),
            "energy_fraction": (("value", "mode", "category"), np.stack([result.fractions[c] for c in cats], axis=-1)),
        },
        coords={"value": ("value", result.values, {"long_name": result.param}), "mode": np.arange(1, nm + 1), "category": cats},
        attrs={
            "system": result.system,
            "param": result.param,
            "reference": result.reference,
            "veerings": "; ".join(f"{v.branches[0]}-{v.branches[1]} at {v.value:g}" for v in result.veerings),
        },
    )
    return ds


def runup_dataframe(runup) -> pd.DataFrame:
    """Long table: one row per (speed, order) with rpm, excitation frequency and every output's amplitude."""
    import pandas as pd

    ns, no = runup.speeds_dimensionless.size, runup.orders.size
    data: dict[str, Any] = {
        "speed_dimensionless": np.repeat(runup.speeds_dimensionless, no),
        "order": np.tile(runup.orders, ns),
        "rpm": np.repeat(runup.rpm, no),
        "excitation_hz": runup.excitation_hz().ravel(),
    }
    for name, a in runup.amplitude.items():
        data[name] = a.ravel()
    df = pd.DataFrame(data).set_index(["speed_dimensionless", "order"])
    df.attrs.update({"units": dict(runup.units), "damping_ratio": runup.damping, **runup.meta})
    return df


def runup_dataset(runup) -> xr.Dataset:
    """Dataset with dims (``speed``, ``order``): one amplitude variable per output; rpm and Hz as coordinates."""
    import xarray as xr

    data = {name: (("speed", "order"), a, {"units": runup.units[name]}) for name, a in runup.amplitude.items()}
    coords = {
        "speed": ("speed", runup.speeds_dimensionless, {"description": "dimensionless speed Ω of shaft 1"}),
        "rpm": ("speed", runup.rpm, {"units": "rpm"}),
        "order": runup.orders,
        "excitation_hz": (("speed", "order"), runup.excitation_hz(), {"units": "Hz"}),
    }
    return xr.Dataset(data, coords=coords, attrs={"damping_ratio": runup.damping, **{k: str(v) for k, v in runup.meta.items()}})


# ------------------------------------------------------------------------------------------------
# plots
# ------------------------------------------------------------------------------------------------
def plot_target(target, **figure_kw):
    """``(fig, ax, path)`` for a ``plot()`` method: draw on a given Axes, or on a new house-style figure.

    ``target`` is a matplotlib Axes (drawn on, nothing saved), a path (a new figure saved there
    by the caller with :func:`drivedyn.plot.style.save`) or None (a new figure, returned).
    """
    from matplotlib.axes import Axes

    if isinstance(target, Axes):
        return target.figure, target, None
    check_target(target)
    from .plot.style import figure

    fig, ax = figure(**figure_kw)
    return fig, ax, target


def check_target(target) -> None:
    """Refuse a plot target that is neither None nor a path to a .png/.pdf/.svg file (before any work)."""
    if target is not None and not isinstance(target, (str, Path)):
        raise InputError("target", type(target).__name__, "a matplotlib Axes, a file path or None")
    if target is not None:
        from .guards import check_output_file

        check_output_file("path", target)  # suffix, not a directory, a writable existing directory


def finish(fig, path):
    """Save and close the figure when a path was given; otherwise return it."""
    if path is None:
        return fig
    from .plot.style import save

    save(fig, path)
    return None
