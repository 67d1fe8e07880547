"""Run-ups: response at engine or mesh orders over a speed sweep (order tracks, waterfall).

At every speed Ω of shaft 1 the excitation acts at p = k·Ω for each order k (crank orders for a
torque or force on the crankshaft; p = N1·Ω for the mesh order of a gear with N1 teeth).  The
response at each speed is a modal superposition at that speed's own modes (gyroscopic drives
change with speed), so a run-up is one modal solve per speed.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..analysis import Drive
from ..errors import InputError

__all__ = ["Runup", "runup"]


@dataclass
class Runup:
    """Amplitudes ``amplitude[name][i, j]`` of output ``name`` at speed i and order j."""

    speeds_dimensionless: np.ndarray
    orders: np.ndarray
    amplitude: dict[str, np.ndarray]
    units: dict[str, str]
    rpm_per_unit_speed: float
    hz_per_unit_frequency: float
    damping: float
    meta: dict = field(default_factory=dict)

    @property
    def rpm(self) -> np.ndarray:
        return self.speeds_dimensionless * self.rpm_per_unit_speed

    def excitation_hz(self) -> np.ndarray:
        """(speeds × orders) excitation frequency in Hz."""
        return np.outer(self.speeds_dimensionless, self.orders) * self.hz_per_unit_frequency

    def peak(self, name: str) -> dict:
        a = self.amplitude[name]
        i, j = np.unravel_index(np.argmax(a), a.shape)
        return {"order": float(self.orders[j]), "rpm": float(self.rpm[i]), "speed_dimensionless": float(self.speeds_dimensionless[i]), "amplitude": float(a[i, j])}

    def to_dict(self) -> dict:
        return {
            "speeds_dimensionless": self.speeds_dimensionless.tolist(),
            "rpm": self.rpm.tolist(),
            "orders": self.orders.tolist(),
            "damping_ratio": self.damping,
            "outputs": {k: {"amplitude": v.tolist(), "unit": self.units[k], "peak": self.peak(k)} for k, v in self.amplitude.items()},
        }

    def __repr__(self) -> str:  # a readable summary: the peak of every output
        lines = [
            (f"Run-up of {self.meta.get('system', 'drive')!r}: {self.rpm.size} speeds {self.rpm[0]:.5g} … {self.rpm[-1]:.5g} rpm,"
            f" orders {', '.join(f'{k:g}' for k in self.orders)}, damping ratio {self.damping:g}"),
            f"{'output':<44} {'unit':>12} {'peak':>12} {'order':>6} {'at rpm':>9}",
        ]
        for name in self.amplitude:
            pk = self.peak(name)
            lines.append(f"{name:<44} {self.units[name]:>12} {pk['amplitude']:>12.5g} {pk['order']:>6g} {pk['rpm']:>9.5g}")
        return "\n".join(lines)

    def to_dataframe(self):
        """A long pandas DataFrame indexed by (speed, order): rpm, excitation Hz and each output's amplitude."""
        from ..results import runup_dataframe

        return runup_dataframe(self)

    def to_xarray(self):
        """An xarray Dataset over (``speed``, ``order``), with rpm and excitation Hz as coordinates."""
        from ..results import runup_dataset

        return runup_dataset(self)

    def plot(self, name: str, path, db: bool = True) -> None:
        """Order tracks: amplitude vs rpm per order, and the tracks on a (rpm, Hz) order map."""
        from ..plot.style import figure, save

        fig, (ax1, ax2) = figure(1, 2, width=10.0, height=4.0)
        a = self.amplitude[name]
        val = 20 * np.log10(np.maximum(a, 1e-300)) if db else a
        for j, k in enumerate(self.orders):
            ax1.plot(self.rpm, val[:, j], label=f"order {k:g}")
        ax1.set_xlabel("speed of shaft 1 (rpm)")
        ax1.set_ylabel(f"{name} ({'dB re 1 ' + self.units[name] if db else self.units[name]})")
        ax1.legend()
        hz = self.excitation_hz()
        rpm = np.broadcast_to(self.rpm[:, None], hz.shape)
        sc = ax2.scatter(rpm.ravel(), hz.ravel(), c=val.ravel(), s=8, cmap="viridis")
        fig.colorbar(sc, ax=ax2, label="dB" if db else self.units[name])
        ax2.set_xlabel("speed of shaft 1 (rpm)")
        ax2.set_ylabel("excitation frequency (Hz)")
        ax2.set_title("order map")
        save(fig, path)


def _responses(drive: Drive, sp: np.ndarray, od: np.ndarray, excitation, outputs, damping: float):
    """Amplitudes {output: (speeds, orders)} and units of one run of speeds (one modal solve each)."""
    amp: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for i, w in enumerate(sp):
        r = drive.response(excitation, od * w, damping=damping, speed=float(w))
        for name in outputs or list(r.outputs):
            if name not in r.outputs:
                raise InputError("output", name, f"one of {sorted(r.outputs)}")
            amp.setdefault(name, np.zeros((sp.size, od.size)))[i] = np.abs(r.outputs[name])
            units[name] = r.units[name]
    return amp, units


_DRIVES: dict = {}


def _runup_chunk(task):
    """One chunk of speeds in a worker: the drive built once per process (BLAS single-threaded)."""
    index, what, sp, od, excitation, outputs, damping = task
    if _DRIVES.get("key") != what:  # compared by value: tasks arrive unpickled
        from .batch import blas_threads

        blas_threads(1).__enter__()  # kept for the worker's life
        _DRIVES.update(key=what, drive=Drive(*what))
    return index, _responses(_DRIVES["drive"], sp, od, excitation, outputs, damping)


def runup(
    drive: Drive,
    speeds: Sequence[float],
    orders: Sequence[float],
    excitation,
    outputs: Sequence[str] | None = None,
    damping: float = 0.02,
    progress: bool = False,
    *,
    backend: str = "serial",
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int = 16,
) -> Runup:
    """Response of ``outputs`` to ``excitation`` at p = k·Ω for every order k and speed Ω.

    ``speeds`` are dimensionless speeds of shaft 1 (> 0); ``excitation`` is any drivedyn
    excitation (STE, ShaftForce, ShaftTorque) or a list of them, with its amplitude per order the
    same at every speed.  ``backend``/``workers``/``scheduler``: the chunks of ``chunk`` speeds
    run serially, on local processes or on Dask; every speed is solved alone with BLAS on one
    thread, so every back-end returns the same numbers bit for bit.
    """
    import os

    from .backends import BACKENDS
    from .batch import blas_threads

    if not isinstance(drive, Drive):
        raise InputError("drive", type(drive).__name__, "a drivedyn.Drive")
    try:
        sp, od = np.asarray(speeds, dtype=float), np.asarray(orders, dtype=float)
    except (TypeError, ValueError):
        raise InputError("speeds, orders", (speeds, orders), "lists of numbers") from None
    if sp.ndim != 1 or sp.size < 2 or not np.all(np.isfinite(sp)) or np.any(sp <= 0):
        raise InputError("speeds", [float(v) for v in np.atleast_1d(speeds)], "at least two finite speeds > 0")
    if od.ndim != 1 or od.size < 1 or not np.all(np.isfinite(od)) or np.any(od <= 0):
        raise InputError("orders", [float(v) for v in np.atleast_1d(orders)], "one or more finite orders > 0")
    if backend not in BACKENDS:
        raise InputError("--backend", backend, f"one of {list(BACKENDS)}")
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise InputError("--chunk", chunk, "an integer >= 1")
    if scheduler is not None:
        from .backends import _check_scheduler

        _check_scheduler(scheduler)
        backend = "dask"
    outputs = list(outputs) if outputs else None
    with blas_threads(1):
        _responses(drive, sp[:1], od, excitation, outputs, damping)  # unknown outputs fail here, in one line
    what = (drive.system, drive.basis, drive.formulation, drive.disk_lever)
    tasks = [(k, what, sp[a : a + chunk], od, excitation, outputs, damping) for k, a in enumerate(range(0, sp.size, chunk))]
    parts: dict[int, tuple] = {}

    def record(result) -> None:
        parts[result[0]] = result[1]
        if progress:
            done = sum(next(iter(a.values())).shape[0] for a, _ in parts.values())
            print(f"\rrun-up {done}/{sp.size}", end="", file=sys.stderr)

    if backend == "serial" or len(tasks) <= 1:
        with blas_threads(1):
            for t in tasks:
                record((t[0], _responses(drive, *t[2:])))
    else:
        from . import backends

        workers = (os.cpu_count() or 1) if workers is None else workers
        run = backends._run_processes if backend == "processes" else (lambda ts, w, rec, fn: backends._run_dask(ts, w, scheduler, rec, fn=fn))
        run(tasks, workers, record, fn=_runup_chunk)
    if progress:
        print(file=sys.stderr)
    units = parts[0][1]
    amp = {name: np.concatenate([parts[k][0][name] for k in range(len(tasks))]) for name in parts[0][0]}
    sc = drive.scales
    rpm_per_unit = 60.0 / (2 * np.pi) / sc.time
    return Runup(sp, od, amp, units, rpm_per_unit, 1.0 / sc.time / (2 * np.pi), float(damping), {"system": drive.system.name, "formulation": drive.formulation})


def make_command():
    import click

    from ..analysis import STE, ShaftForce, ShaftTorque
    from ..cli import echo_json, parse_range, system_options

    @click.command("runup")
    @system_options(speed=False)
    @click.option("--rpm", "rpm_text", required=True, metavar="START:STOP:N", help="Speeds of shaft 1 in rpm (> 0).")
    @click.option("--orders", "orders_text", default="1", show_default=True, help="Orders of shaft-1 speed, e.g. 2,4 (crank) or 23 (teeth).")
    @click.option("--excitation", type=click.Choice(["torque", "force", "ste"]), default=None,
                  help="torque or force on a shaft, or the mesh's STE (default: ste for gear drives, torque otherwise).")  # fmt: skip
    @click.option("--shaft", type=click.IntRange(min=1), default=1, show_default=True, help="Shaft carrying the torque or force.")
    @click.option("--x", "x_frac", type=click.FloatRange(0.0, 1.0), default=1.0, show_default=True, help="Station as a fraction of that shaft's length.")
    @click.option("--plane", type=click.Choice(["coupled", "uncoupled"]), default="coupled", show_default=True, help="Plane of a force.")
    @click.option("--amplitude", default="1", show_default=True, metavar="VALUE",
                  help="Amplitude with a unit: '20 N m' (torque), '100 N' (force), '1 um' (STE); a bare number is the dimensionless E0, as in response.")  # fmt: skip
    @click.option("--damping", type=click.FloatRange(0.0, 1.0, max_open=True), default=0.02, show_default=True, help="Modal damping ratio.")
    @click.option("--output", "outputs", multiple=True, help="Output(s) to track (default: all).")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
    @click.option("--plot", default=None, metavar="FILE", help="Order tracks and order map of the first output (.png/.pdf/.svg).")
    @click.option("--out", default=None, metavar="FILE.nc", help="Also write the order tracks to a netCDF file (dims speed, order).")
    @click.option("--backend", type=click.Choice(["serial", "processes", "dask"]), default=None,
                  help="Where the speeds are solved (default: serial, or processes with --workers).")  # fmt: skip
    @click.option("--workers", type=click.IntRange(min=1), default=None, help="Local processes or Dask workers.")
    @click.option("--scheduler", default=None, metavar="ADDR", help="Dask scheduler address (implies --backend dask).")
    @click.option("--chunk", type=click.IntRange(min=1), default=16, show_default=True, help="Speeds per task (the results do not depend on it).")
    @click.option("--quiet", is_flag=True, help="No progress on stderr.")
    def runup_command(setup, rpm_text, orders_text, excitation, shaft, x_frac, plane, amplitude, damping, outputs, as_json, plot, out, backend,
                      workers, scheduler, chunk, quiet):  # fmt: skip
        """Run-up of SYSTEM: response at engine or mesh orders over a speed sweep (order tracks)."""
        from ..guards import check_output_file

        check_output_file("--plot", plot)
        check_output_file("--out", out, (".nc",))
        rpm = np.asarray(parse_range(rpm_text, "--rpm"))
        if rpm.size < 2 or np.any(rpm <= 0):
            raise InputError("--rpm", rpm_text, "START:STOP:N with N >= 2 and speeds > 0")
        orders = parse_range(orders_text, "--orders")
        if any(k <= 0 for k in orders):
            raise InputError("--orders", orders_text, "orders > 0")
        drive = setup.drive()
        sc = drive.scales
        from ..guards import check_speeds

        check_speeds(rpm, "--rpm", sc.speed_rad_s(1.0) * 60 / (2 * np.pi), in_rpm=True)
        gears = [c.name for c in drive.system.couplings if type(c).__name__ == "GearMesh"]
        kind = excitation or ("ste" if gears else "torque")
        from ..units import dimensionless  # one parser for every amplitude option

        e0 = dimensionless(amplitude, {"ste": "length", "torque": "torque", "force": "force"}[kind], sc, "--amplitude")
        if kind == "ste":
            if not gears:
                raise InputError("--excitation", "ste", "torque or force: this drive has no gear mesh")
            exc = STE(gears[0], e0)
        else:
            if shaft > len(drive.system.shafts):
                raise InputError("--shaft", shaft, f"in 1..{len(drive.system.shafts)}")
            x = x_frac * drive.system.shafts[shaft - 1].length
            exc = ShaftTorque(shaft, x, e0) if kind == "torque" else ShaftForce(shaft, plane, x, e0)
        speeds = sc.speed_dimensionless(rpm * 2 * np.pi / 60)
        backend = backend or ("processes" if workers is not None and workers > 1 else "serial")
        res = runup(drive, speeds, orders, exc, list(outputs) or None, damping, progress=sys.stderr.isatty() and not as_json and not quiet,
                    backend=backend, workers=workers, scheduler=scheduler, chunk=chunk)  # fmt: skip
        if out:
            from .campbell import write_netcdf

            write_netcdf(res.to_xarray().assign_attrs(system=setup.label, excitation=kind), out)
        if plot:
            res.plot(next(iter(res.amplitude)), plot)
        if as_json:
            echo_json({"system": setup.label, "excitation": kind, **res.to_dict()})
        else:
            for name in res.amplitude:
                pk = res.peak(name)
                click.echo(f"{name}: peak {pk['amplitude']:.6g} {res.units[name]} at order {pk['order']:g}, {pk['rpm']:.1f} rpm")
            if plot:
                click.echo(f"figure written to {plot}")
            if out:
                click.echo(f"order tracks written to {out}")

    return runup_command
