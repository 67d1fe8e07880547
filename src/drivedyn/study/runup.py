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

__all__ = ["Runup", "response_stream", "runup"]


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
        """Largest amplitude of output ``name`` (either spelling: ``mesh_force`` or ``mesh_force_N``), its order and speed."""
        a = self.amplitude[_output_name(name, self.amplitude)]
        i, j = np.unravel_index(np.argmax(a), a.shape)
        return {"order": float(self.orders[j]), "rpm": float(self.rpm[i]), "speed_dimensionless": float(self.speeds_dimensionless[i]), "amplitude": float(a[i, j])}

    def to_dict(self) -> dict:
        """What ``drivedyn runup --json`` prints: outputs named with their unit (``mesh_force_N``) unless
        the run-up was asked in dimensionless units; ``rpm`` is the older spelling of ``speeds_rpm``."""
        return {
            "speeds_dimensionless": self.speeds_dimensionless.tolist(),
            "speeds_rpm": self.rpm.tolist(),
            "rpm": self.rpm.tolist(),
            "orders": self.orders.tolist(),
            "excitation_hz": self.excitation_hz().tolist(),
            "damping_ratio": self.damping,
            "dimensionless": bool(self.meta.get("dimensionless", False)),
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
        """Order tracks: amplitude vs rpm per order, and the tracks on a (rpm, Hz) order map.

        SI amplitudes are drawn in µm, mrad or N (dB re 1 µm, 1 mrad, 1 N unless ``db=False``).
        """
        from ..plot.response import display_unit
        from ..plot.style import figure, save

        if name not in self.amplitude:
            raise InputError("output", name, f"one of {sorted(self.amplitude)}")
        shown, factor = display_unit(self.units[name])
        fig, (ax1, ax2) = figure(1, 2, width=10.0, height=4.0)
        a = self.amplitude[name] * factor
        val = 20 * np.log10(np.maximum(a, 1e-300)) if db else a
        for j, k in enumerate(self.orders):
            ax1.plot(self.rpm, val[:, j], label=f"order {k:g}")
        ax1.set_xlabel("speed of shaft 1 (rpm)")
        what = f"dB re 1 {shown}" if db else shown
        stem = name.removesuffix(f"_{self.units[name]}")  # the unit is on the axis, in the unit shown
        ax1.set_ylabel(f"{stem.replace('_', ' ')} ({what})")
        ax1.set_title("order tracks", loc="left")
        ax1.legend(fontsize=7)
        hz = self.excitation_hz()
        rpm = np.broadcast_to(self.rpm[:, None], hz.shape)
        sc = ax2.scatter(rpm.ravel(), hz.ravel(), c=val.ravel(), s=8, cmap="viridis")
        fig.colorbar(sc, ax=ax2, label=what)
        ax2.set_xlabel("speed of shaft 1 (rpm)")
        ax2.set_ylabel("excitation frequency (Hz)")
        ax2.set_title("order map", loc="left")
        save(fig, path)


def response_stream(drive: Drive, excitation, start: float, stop: float, count: int, *, block: int = 65536, **kw):
    """The steady response at ``count`` evenly spaced dimensionless frequencies start … stop,
    yielded as one :class:`~drivedyn.analysis.Response` per block of ``block`` frequencies.

    Nothing of size ``count`` is ever held: each block's frequencies are generated, solved by
    :meth:`Drive.response` (``kw``: damping, speed, modes, …) and handed over, so memory is
    bounded by one block whatever the count (benchmarks/response_stream.py streams 10⁶).
    The blocks concatenated are :meth:`Drive.response` over ``np.linspace(start, stop, count)``."""
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError("count", count, "an integer >= 1")
    if isinstance(block, bool) or not isinstance(block, (int, np.integer)) or block < 1:
        raise InputError("block", block, "an integer >= 1")
    step = (stop - start) / (count - 1) if count > 1 else 0.0
    for a in range(0, count, block):
        k = np.arange(a, min(a + block, count))
        # the same values as np.linspace(start, stop, count) gives (its formula, and its last point exactly)
        p = start + k * step
        if k[-1] == count - 1:
            p[-1] = stop
        yield drive.response(excitation, p, **kw)


def _responses(drive: Drive, sp: np.ndarray, od: np.ndarray, excitation, outputs, damping: float, dimensionless: bool = False):
    """Amplitudes {output: (speeds, orders)} and units of one run of speeds (one modal solve each); SI outputs
    named with their unit unless ``dimensionless``."""
    amp: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    for i, w in enumerate(sp):
        r = drive.response(excitation, od * w, damping=damping, speed=float(w))
        vals, unit_of = (r.outputs, r.units) if dimensionless else r.si()
        for name in [_output_name(n, vals) for n in outputs] if outputs else list(vals):
            amp.setdefault(name, np.zeros((sp.size, od.size)))[i] = np.abs(vals[name])
            units[name] = unit_of[name]
    return amp, units


def _output_name(name: str, vals: dict) -> str:
    """The key of ``vals`` an output selection means: itself, or its other spelling (SI outputs are
    ``<dimensionless name>_<unit>``: ``mesh_force`` <-> ``mesh_force_N``, ``belt_tension_newton`` -> ``belt_tension_N``)."""
    if name in vals:
        return name
    stem = name.replace("_newton", "")
    for k in vals:
        if k.rsplit("_", 1)[0] == stem or name.rsplit("_", 1)[0] == k:
            return k
    raise InputError("output", name, f"one of {sorted(vals)}")


_DRIVES: dict = {}


def _runup_chunk(task):
    """One chunk of speeds in a worker: the drive built once per process (BLAS single-threaded)."""
    index, what, sp, od, excitation, outputs, damping, dimensionless = task
    if _DRIVES.get("key") != what:  # compared by value: tasks arrive unpickled
        from .batch import blas_threads

        blas_threads(1).__enter__()  # kept for the worker's life
        _DRIVES.update(key=what, drive=Drive(*what))
    return index, _responses(_DRIVES["drive"], sp, od, excitation, outputs, damping, dimensionless)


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
    dimensionless: bool = False,
) -> Runup:
    """Response of ``outputs`` to ``excitation`` at p = k·Ω for every order k and speed Ω.

    ``speeds`` are dimensionless speeds of shaft 1 (> 0); ``excitation`` is any drivedyn
    excitation (STE, ShaftForce, ShaftTorque) or a list of them, with its amplitude per order the
    same at every speed.  The amplitudes are in SI, each output named with its unit as
    :meth:`Response.si` names it (``mesh_deflection_m``, ``mesh_force_N``, ``disk1_torsion_rad``,
    ``belt_tension_N``); ``dimensionless=True`` keeps the dissertation's outputs (``mesh_deflection``
    in L1).  ``outputs`` may name either spelling (``mesh_force`` or ``mesh_force_N``).
    ``backend``/``workers``/``scheduler``: the chunks of ``chunk`` speeds run serially, on local
    processes or on Dask; every speed is solved alone with BLAS on one thread, so every back-end
    returns the same numbers bit for bit.
    """
    import os

    from .batch import BACKENDS, blas_threads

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
        _responses(drive, sp[:1], od, excitation, outputs, damping, dimensionless)  # unknown outputs fail here, in one line
    what = (drive.system, drive.basis, drive.formulation, drive.disk_lever)
    tasks = [(k, what, sp[a : a + chunk], od, excitation, outputs, damping, dimensionless) for k, a in enumerate(range(0, sp.size, chunk))]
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
    meta = {"system": drive.system.name, "formulation": drive.formulation, "dimensionless": bool(dimensionless)}
    return Runup(sp, od, amp, units, rpm_per_unit, 1.0 / sc.time / (2 * np.pi), float(damping), meta)


def make_command():
    import click

    from ..analysis import STE, ShaftForce, ShaftTorque
    from ..cli import echo_json, parse_range, system_options

    @click.command("runup")
    @system_options(speed=False)
    @click.option("--speeds", "speed_text", default=None, metavar="START:STOP:N [UNIT]",
                  help="Shaft-1 speeds with a unit, '600:6000:31 rpm' (> 0); bare numbers are the dimensionless Ω.")  # fmt: skip
    @click.option("--rpm", "rpm_text", default=None, metavar="START:STOP:N", help="Shaft-1 speeds in rpm (same as --speeds 'START:STOP:N rpm').")
    @click.option("--orders", "orders_text", default=None, metavar="LIST",
                  help="Orders of shaft-1 speed, e.g. 2,4 (crank) or 23 (teeth); default 1, or the mesh order of STE when the file gives the teeth.")  # fmt: skip
    @click.option("--excitation", type=click.Choice(["torque", "force", "ste"]), default=None,
                  help="torque or force on a shaft, or the mesh's STE (default: ste for gear drives, torque otherwise).")  # fmt: skip
    @click.option("--shaft", type=click.IntRange(min=1), default=1, show_default=True, help="Shaft carrying the torque or force.")
    @click.option("--x", "x_frac", type=click.FloatRange(0.0, 1.0), default=1.0, show_default=True, help="Station as a fraction of that shaft's length.")
    @click.option("--plane", type=click.Choice(["coupled", "uncoupled"]), default="coupled", show_default=True, help="Plane of a force.")
    @click.option("--amplitude", default=None, metavar="VALUE",
                  help="Amplitude with a unit: '20 N m' (torque), '100 N' (force), '1 um' (STE); default 1 of that unit; "
                       "a bare number is the dimensionless E0, as in response.")  # fmt: skip
    @click.option("--damping", type=click.FloatRange(0.0, 1.0, max_open=True), default=None,
                  help="Modal damping ratio (default 0.02; 0 for an unbalance run-up with --acceleration on a drive with dampers of its own, as `unbalance`).")  # fmt: skip
    @click.option("--output", "outputs", multiple=True, help="Output(s) to track (default: all).")
    @click.option("--dimensionless", is_flag=True, help="Outputs in the dissertation's dimensionless units instead of SI.")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
    @click.option("--plot", default=None, metavar="FILE", help="Order tracks and order map of the first output (.png/.pdf/.svg).")
    @click.option("--out", default=None, metavar="FILE.nc", help="Also write the order tracks to a netCDF file (dims speed, order).")
    @click.option("--backend", type=click.Choice(["serial", "processes", "dask"]), default=None,
                  help="Where the speeds are solved (default: serial, or processes with --workers).")  # fmt: skip
    @click.option("--workers", type=click.IntRange(min=1), default=None, help="Local processes or Dask workers.")
    @click.option("--scheduler", default=None, metavar="ADDR", help="Dask scheduler address (implies --backend dask).")
    @click.option("--chunk", type=click.IntRange(min=1), default=16, show_default=True, help="Speeds per task (the results do not depend on it).")
    @click.option("--quiet", is_flag=True, help="No progress on stderr.")
    @click.option("--acceleration", "acceleration_text", default=None, metavar="RATE",
                  help="Run-up rate of shaft 1, e.g. '500 rpm/s': integrate the run-up in time (the modal model, from START to "
                       "STOP of --speeds) instead of the steady order tracks; envelope per revolution beside the steady state.")  # fmt: skip
    @click.option("--disk", "disks", multiple=True, metavar="NAME",
                  help="With --acceleration: unbalance at a disk or SHAFT@X, as `drivedyn unbalance` takes it; repeat for several.")  # fmt: skip
    @click.option("--amount", "amounts", multiple=True, metavar="U", help="Unbalance mass × eccentricity, e.g. '50 g*mm' (one, or one per --disk).")
    @click.option("--phase", "phases", multiple=True, type=float, metavar="DEG", help="Angle of each unbalance from the y axis (deg, default 0).")
    @click.option("--station", "stations", multiple=True, metavar="NAME",
                  help="With --acceleration: output station, a disk, a bearing (SHAFT.left/right) or SHAFT@X (default: every disk).")  # fmt: skip
    @click.option("--modes", "modes", type=click.IntRange(min=1), default=None,
                  help="With --acceleration: undamped modes in the modal model (default 20, or all when fewer).")  # fmt: skip
    def runup_command(setup, speed_text, rpm_text, orders_text, excitation, shaft, x_frac, plane, amplitude, damping, outputs, dimensionless,
                      as_json, plot, out, backend, workers, scheduler, chunk, quiet, acceleration_text, disks, amounts, phases, stations,
                      modes):  # fmt: skip
        """Run-up of SYSTEM: response at engine or mesh orders over a speed sweep (order tracks), or with
        --acceleration the run-up integrated in time (unbalance, STE, torque), its envelope against the steady state."""
        from ..guards import check_output_file
        from ..units import parse_values

        check_output_file("--plot", plot)
        check_output_file("--out", out, (".nc",))
        transient = acceleration_text is not None
        if not transient:
            for opt, given in (("--disk", disks), ("--amount", amounts), ("--phase", phases), ("--station", stations), ("--modes", modes)):
                if given:
                    raise InputError(opt, list(given) if isinstance(given, tuple) else given,
                                     "used with --acceleration (the run-up in time; the steady unbalance response is `drivedyn unbalance`)")  # fmt: skip
        else:
            for opt, given in (("--out", out), ("--backend", backend), ("--workers", workers), ("--scheduler", scheduler),
                               ("--output", outputs), ("--dimensionless", dimensionless)):  # fmt: skip
                if given:
                    raise InputError(opt, list(given) if isinstance(given, tuple) else given, "not with --acceleration (the run-up in time)")
        if (speed_text is None) == (rpm_text is None):
            raise InputError("--speeds", speed_text, "given, or --rpm, but not both ('600:6000:31 rpm' or --rpm 600:6000:31)")
        name, text = ("--speeds", speed_text) if rpm_text is None else ("--rpm", rpm_text)
        values, with_unit = parse_values(text if rpm_text is None else f"{rpm_text} rpm", "speed", name)
        if len(values) < 2 or min(values) < 0 or (min(values) == 0 and not transient):
            raise InputError(name, text, "START:STOP:N with N >= 2 and speeds > 0" if not transient else "START,STOP (or START:STOP:N) with 0 <= START < STOP")
        gears = [c.name for c in setup.system.couplings if type(c).__name__ == "GearMesh"]
        kind = excitation or (None if disks else "ste" if gears else "torque")
        if orders_text is None:  # STE acts at the mesh frequency: its order is the teeth count, when the file gives it
            orders_text = str(setup.teeth) if kind == "ste" and setup.teeth else "1"
        elif kind is None:
            raise InputError("--orders", orders_text, "with --excitation (an unbalance turns with its shaft: order 1 of that shaft)")
        orders = parse_range(orders_text, "--orders")
        if any(k <= 0 for k in orders):
            raise InputError("--orders", orders_text, "orders > 0")
        drive = setup.drive()
        sc = drive.scales
        from ..guards import check_speeds

        speeds = sc.speed_dimensionless(np.asarray(values)) if with_unit else np.asarray(values)  # rad/s from a unit
        rpm = speeds * sc.speed_rad_s(1.0) * 60 / (2 * np.pi)
        check_speeds(rpm, name, sc.speed_rad_s(1.0) * 60 / (2 * np.pi), in_rpm=True)
        if damping is None:  # an unbalance in time on a drive with dampers: its own damping (the slow limit is `drivedyn unbalance`)
            damping = 0.0 if transient and kind is None and drive.damped else 0.02
        exc = None  # an unbalance alone (in time) has no steady excitation
        if kind is not None:
            from ..units import dimensionless as to_e0  # one parser for every amplitude option

            unit_kind = {"ste": "length", "torque": "torque", "force": "force"}[kind]
            default = {"ste": "1 um", "torque": "1 N m", "force": "1 N"}[kind]
            e0 = to_e0(amplitude if amplitude is not None else default, unit_kind, sc, "--amplitude")
            if kind == "ste":
                if not gears:
                    raise InputError("--excitation", "ste", "torque or force: this drive has no gear mesh")
                exc = STE(gears[0], e0)
            else:
                if shaft > len(drive.system.shafts):
                    raise InputError("--shaft", shaft, f"in 1..{len(drive.system.shafts)}")
                x = x_frac * drive.system.shafts[shaft - 1].length
                exc = ShaftTorque(shaft, x, e0) if kind == "torque" else ShaftForce(shaft, plane, x, e0)
        if transient:
            from ..transient import transient_command

            return transient_command(setup, drive, rpm, acceleration_text, [] if exc is None else [exc], orders, disks, amounts, phases, stations,
                                     modes, damping, as_json, plot)  # fmt: skip
        backend = backend or ("processes" if workers is not None and workers > 1 else "serial")
        try:
            res = runup(drive, speeds, orders, exc, list(outputs) or None, damping, progress=sys.stderr.isatty() and not as_json and not quiet,
                        backend=backend, workers=workers, scheduler=scheduler, chunk=chunk, dimensionless=dimensionless)  # fmt: skip
        except InputError as e:
            if e.field != "output":
                raise
            raise InputError("--output", e.value, e.rule) from None
        if out:
            from .campbell import write_netcdf

            write_netcdf(res.to_xarray().assign_attrs(system=setup.label, excitation=kind), out)
        if plot:  # the first output the excitation reaches (not the round-off of an uncoupled plane)
            from ..plot.response import reached_outputs

            res.plot(reached_outputs(res.amplitude)[0], plot)
        amp_si = e0 * {"length": sc.length, "force": sc.force, "torque": sc.rotational_stiffness}[unit_kind]
        amp_unit = {"length": "m", "force": "N", "torque": "N m"}[unit_kind]
        if as_json:
            echo_json({"system": setup.label, "excitation": kind,
                       f"amplitude_{amp_unit.replace(' ', '_')}": amp_si, "amplitude_dimensionless": e0, **res.to_dict()})  # fmt: skip
        else:
            click.echo(f"{setup.label}: run-up {rpm[0]:.6g} … {rpm[-1]:.6g} rpm, {kind} excitation of {amp_si:.4g} {amp_unit}, "
                       f"damping ratio {damping:g}; peak amplitude per output")  # fmt: skip
            for name in res.amplitude:
                pk = res.peak(name)
                click.echo(f"{name}: peak {pk['amplitude']:.6g} {res.units[name]} at order {pk['order']:g}, {pk['rpm']:.1f} rpm")
            if plot:
                click.echo(f"figure written to {plot}")
            if out:
                click.echo(f"order tracks written to {out}")

    return runup_command
