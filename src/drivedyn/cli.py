"""The ``drivedyn`` command.

Commands here: ``modes``, ``response``, ``init``, ``check``.  Other modules add theirs (``sweep``,
``campbell``, ``reproduce``, ...) by one line in :data:`LAZY_COMMANDS`; they are imported only when
invoked, which keeps ``drivedyn modes`` fast.  Shared pieces for those commands:
:func:`system_options` (SYSTEM argument, ``--set``, ``--formulation``, basis sizes and optionally
``--omega/--rpm``), :class:`Setup`, :func:`parse_range` and :func:`echo_json`.

Every input error leaves with exit code 2 and one line on stderr naming the field; set
``DRIVEDYN_DEBUG=1`` to see the traceback instead.
"""

from __future__ import annotations

import errno
import functools
import importlib
import json
import math
import os
import signal
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import click

from .errors import InputError

__all__ = ["LAZY_COMMANDS", "Setup", "dumps_json", "echo_json", "main", "parse_range", "parse_sets", "resolve_setup", "system_options"]

#: command name -> "module:attribute" of a click command, imported on first use
LAZY_COMMANDS: dict[str, str] = {
    "sweep": "drivedyn.study.sweep:sweep_command",
    "campbell": "drivedyn.study.campbell:make_command",
    "reproduce": "drivedyn.reproduce:reproduce_command",
    "report": "drivedyn.report:report_command",
    "study": "drivedyn.study.backends:study_command",
    "runup": "drivedyn.study.runup:make_command",
    "unbalance": "drivedyn.unbalance:make_command",
    "stability": "drivedyn.parametric_cli:make_command",
    "mesh-response": "drivedyn.parametric_cli:make_mesh_response_command",
    "logdec": "drivedyn.logdec:make_command",
}

#: one-line help of each lazy command, so that `drivedyn --help` imports none of them (no numerics);
#: a command missing here is imported to read its help
LAZY_HELP: dict[str, str] = {
    "sweep": "Modes over a parameter range, tracked by shape; veerings.",
    "campbell": "Campbell diagram: modes over speed, critical speeds, stability.",
    "reproduce": "Regenerate a dissertation chapter's figures and claims.",
    "report": "A self-contained HTML design-review report.",
    "study": "Modes over a parameter grid or tolerance samples (netCDF).",
    "runup": "Run-up: response at engine or mesh orders over speed.",
    "unbalance": "Unbalance response: orbits, bearing loads, AF and API 684 margins.",
    "stability": "Parametric stability under a time-varying mesh stiffness (Floquet).",
    "mesh-response": "Steady mesh response under a time-varying mesh stiffness (harmonic balance).",
    "logdec": "Rotordynamic stability: log decrements over speed, first unstable speed.",
}

ALIASES = {"spur": "spur-ch2", "helical": "helical-ch3", "belt": "belt-ch4"}


# options of `drivedyn study` that `drivedyn sweep` hands over to it (--workers, --scheduler,
# --backend and --chunk the sweep takes itself: it evaluates its points on the same back-ends)
STUDY_OPTIONS = ("--samples", "--dist", "--out", "--seed", "--overwrite", "--hist", "--sensitivities")


def _is_study(args: list[str]) -> bool:
    names = [a.split("=", 1)[0] for a in args]
    return names.count("--param") > 1 or any(n in STUDY_OPTIONS for n in names)


def _fail(message: str, code: int = 2) -> None:
    click.echo(f"drivedyn: error: {' '.join(str(message).split())}", err=True)
    sys.exit(code)


class DrivedynGroup(click.Group):
    """A click group that reports every input error as one line (exit 2) and loads commands lazily."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(LAZY_COMMANDS))

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        # the lazy commands' help from LAZY_HELP: listing them imports nothing
        names = self.list_commands(ctx)
        limit = formatter.width - 6 - max(map(len, names), default=0)
        rows = []
        for name in names:
            if name in self.commands:
                rows.append((name, self.commands[name].get_short_help_str(limit)))
            elif name in LAZY_HELP:
                rows.append((name, LAZY_HELP[name]))
            elif (cmd := self._lazy(name)) is not None:
                rows.append((name, cmd.get_short_help_str(limit)))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        return super().get_command(ctx, name) or self._lazy(name)

    def resolve_command(self, ctx: click.Context, args: list[str]):
        # `drivedyn sweep` with a grid (--param twice), a tolerance study or a netCDF/back-end
        # option is a study at scale: it runs as `drivedyn study`, whose options these are
        if args and args[0] == "sweep" and _is_study(args[1:]):
            args = ["study", *args[1:]]
        return super().resolve_command(ctx, args)

    @staticmethod
    @functools.cache
    def _lazy(name: str) -> click.Command | None:
        target = LAZY_COMMANDS.get(name)
        if target is None:
            return None
        module, _, attr = target.partition(":")
        try:
            obj = getattr(importlib.import_module(module), attr)
        except (ImportError, AttributeError):
            return None  # that module is not written yet
        # a module may name a factory instead, so that importing the library builds no CLI
        return obj if isinstance(obj, click.Command) else obj()

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):  # type: ignore[override]
        debug = os.environ.get("DRIVEDYN_DEBUG") == "1"
        import warnings

        from .units import HeldWarnings, warn

        # warnings are one line each, held back until the inputs are accepted: a command that ends in
        # an input error prints that error alone; a command that succeeds prints them all
        held = HeldWarnings()
        held.install()
        warnings.showwarning = lambda message, *_args, **_kw: warn(str(message))
        try:
            rv = super().main(args, prog_name or "drivedyn", complete_var, standalone_mode=False, **extra)
            held.release()
            sys.stdout.flush()  # a full disk or a closed pipe shows here, in this try, not at exit
        except SystemExit as e:
            if e.code in (None, 0):
                held.release()
            raise
        except click.exceptions.Abort as e:  # click's form of Ctrl-C (KeyboardInterrupt) or EOF
            if isinstance(e.__cause__, KeyboardInterrupt):
                _fail("interrupted (Ctrl-C): nothing written after this point", 128 + signal.SIGINT)
            _fail("aborted", 1)
        except BrokenPipeError:  # the reader of stdout left (`| head`): nothing more to say
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 -- so that the flush at exit stays quiet
            sys.exit(1)
        except OSError as e:  # writing stdout or a file failed after the checks (disk full, …)
            if debug:
                raise
            where = e.filename or ("stdout" if e.errno in (errno.ENOSPC, errno.EIO, errno.EDQUOT) else "output")
            _fail(f"{where}: could not be written ({e.strerror or e})")
        except MemoryError:
            if debug:
                raise
            _fail("out of memory: reduce the sizes asked for (basis, count, points, frequencies) or raise DRIVEDYN_MAX_MEMORY", 2)
        except click.ClickException as e:
            where = e.ctx.command_path if isinstance(e, click.UsageError) and e.ctx else "drivedyn"
            msg = e.format_message()
            if isinstance(e, click.UsageError) and e.ctx:
                msg += f" (see {where} --help)"
            click.echo(f"{where}: error: {' '.join(msg.split())}", err=True)
            sys.exit(e.exit_code)
        except InputError as e:
            if debug:
                raise
            _fail(str(e))
        except ValueError as e:  # input handling that slipped past a typed check: still one line
            if debug:
                raise
            _fail(f"{type(e).__name__}: {e}")
        if not standalone_mode:
            return rv
        sys.exit(rv if isinstance(rv, int) else 0)


# --------------------------------------------------------------------------------------------
# shared option handling
# --------------------------------------------------------------------------------------------
@dataclass
class Setup:
    """A resolved SYSTEM argument with its analysis options."""

    label: str
    system: Any  # DriveSystem
    formulation: str
    basis: Any  # BasisSizes
    speed_dimensionless: float = 0.0
    teeth: int | None = None  # mesh order per shaft-1 revolution of the first mesh, when the file gives its gears' teeth

    def drive(self):
        from .analysis import Drive
        from .units import release_warnings

        drive = Drive(self.system, self.basis, self.formulation)
        release_warnings()  # the inputs are accepted: long work to come shows its warnings first
        return drive

    @property
    def scales(self):
        from .scales import Scales

        return Scales.of(self.system)


def parse_sets(items: tuple[str, ...] | list[str]) -> dict[str, Any]:
    """``("km=60", "a=300 mm")`` -> ``{"km": 60.0, "a": "300 mm"}`` (numbers parsed, units kept as text)."""
    out: dict[str, Any] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise InputError("--set", item, "NAME=VALUE")
        try:
            out[name] = float(value)
        except ValueError:
            out[name] = value
    return out


def _speed(name: str, value: float | None) -> float | None:
    if value is None:
        return None
    if not math.isfinite(value):
        raise InputError(name, value, "a finite number")
    if value < 0:
        raise InputError(name, value, ">= 0")
    return float(value)


def resolve_setup(
    system: str,
    sets: tuple[str, ...] | list[str] = (),
    formulation: str | None = None,
    bending: int | None = None,
    torsion: int | None = None,
    omega: float | None = None,
    rpm: float | None = None,
    speed: str | None = None,
) -> Setup:
    """Turn the SYSTEM argument and the common options into a :class:`Setup` (validated, not solved).

    The speed is one of ``speed`` (``"1500 rpm"``, ``"157 rad/s"`` or a bare dimensionless Ω),
    ``omega`` (Ω) or ``rpm``; none: the file's speed, else 0.
    """
    from .assemble import BasisSizes
    from .config import build_preset, check_conditioning, load_system_file, preset_overrides
    from .presets import PRESETS, get_preset

    overrides = parse_sets(sets)
    omega, rpm = _speed("--omega", omega), _speed("--rpm", rpm)
    given = [n for n, v in (("--speed", speed), ("--omega", omega), ("--rpm", rpm)) if v is not None]
    if len(given) > 1:
        raise InputError(given[1], {"--omega": omega, "--rpm": rpm}.get(given[1]), f"given without {given[0]} (they set the same speed)")
    name = ALIASES.get(system, system)
    file_speed = file_teeth = None
    if name in PRESETS:
        preset = PRESETS[name]
        drive_system = build_preset(preset, preset_overrides(preset, overrides))
        label, file_form, file_basis = name, None, None
    elif system.endswith(".toml") or Path(system).is_file():
        sf = load_system_file(system, overrides)
        drive_system, label, file_form, file_basis = sf.system, sf.system.name, sf.formulation, sf.basis
        file_speed = sf.speed()
        file_teeth = _mesh_order(sf)
    else:
        get_preset(system)  # raises with a did-you-mean hint
        raise AssertionError
    check_conditioning(drive_system)
    base = file_basis or BasisSizes()
    basis = BasisSizes(bending if bending is not None else base.bending, torsion if torsion is not None else base.torsion, base.family, axial=base.axial, span=base.span)
    setup = Setup(label, drive_system, formulation or file_form or "inertial", basis, teeth=file_teeth)
    if speed is not None:
        from .units import to_si

        x, si = to_si(speed, "speed", "--speed")
        setup.speed_dimensionless = setup.scales.speed_dimensionless(x) if si else x
        _speed("--speed", setup.speed_dimensionless)
    elif rpm is not None:
        setup.speed_dimensionless = setup.scales.speed_dimensionless(rpm * 2 * math.pi / 60)
    elif omega is not None:
        setup.speed_dimensionless = omega
    elif file_speed is not None:
        setup.speed_dimensionless = file_speed
    from .guards import check_speed

    rpm_per_unit = setup.scales.speed_rad_s(1.0) * 60 / (2 * math.pi)
    field = "--speed" if speed is not None else "--rpm" if rpm is not None else "--omega" if omega is not None else "speed"
    shown = speed if speed is not None else rpm
    if field == "speed" and file_speed is not None:  # the file's speed: named in the file, in rpm
        field, shown = f"{system}: speed", f"{setup.speed_dimensionless * rpm_per_unit:.6g} rpm"
    check_speed(setup.speed_dimensionless, field, rpm_per_unit, shown)
    return setup


def _mesh_order(sf) -> int | None:
    """Teeth passing the first gear mesh per revolution of shaft 1 (z·|speed ratio| of its first gear), when the
    file gives that gear's teeth and the order is a whole number; None otherwise."""
    from .model import GearMesh

    mesh = next((c for c in sf.system.couplings if isinstance(c, GearMesh)), None)
    if mesh is None or mesh.disk_1 not in sf.teeth:
        return None
    disk = next(d for d in sf.system.disks if d.name == mesh.disk_1)
    shaft = [s.name for s in sf.system.shafts].index(disk.shaft)
    order = sf.teeth[mesh.disk_1] * abs(sf.system.speed_ratios()[shaft])
    return round(order) if abs(order - round(order)) < 1e-9 * order else None


def system_options(speed: bool = True) -> Callable:
    """Decorator: SYSTEM argument plus ``--set``, ``--formulation``, ``--bending``, ``--torsion``
    (and ``--omega``/``--rpm`` when ``speed``); the command receives ``setup: Setup`` instead."""

    def deco(f: Callable) -> Callable:
        @functools.wraps(f)
        def wrapper(system, sets, formulation, bending, torsion, strict_units=False, omega=None, rpm=None, speed_value=None, **kw):
            with strict(strict_units):  # the options' own values too (--speeds, --frequencies, ...)
                setup = resolve_setup(system, sets, formulation, bending, torsion, omega, rpm, speed_value)
                return f(setup=setup, **kw)

        opts = [
            click.argument("system", metavar="SYSTEM"),
            click.option("--set", "sets", multiple=True, metavar="NAME=VALUE",
                         help="Override a preset symbol (SI, or with units: 'a=300 mm'); for a file, a key path such as shafts[1].length."),
            click.option("--formulation", type=click.Choice(["inertial", "dissertation"]), default=None,
                         help="inertial (default): fixed-frame model; dissertation: the printed rotating-frame equations."),
            click.option("--bending", type=click.IntRange(1, 60), default=None, help="Bending basis functions per segment."),
            click.option("--torsion", type=click.IntRange(1, 60), default=None, help="Torsion basis functions per segment."),
            STRICT_UNITS_OPTION,
        ]  # fmt: skip
        if speed:
            opts += [
                click.option("--speed", "speed_value", default=None, metavar="SPEED",
                             help="Speed of shaft 1 with a unit: '1500 rpm', '157 rad/s' (a bare number is the dimensionless Ω)."),
                click.option("--omega", type=float, default=None, help="Dimensionless speed Ω of shaft 1 (same as a bare --speed)."),
                click.option("--rpm", type=float, default=None, help="Speed of shaft 1 in rpm (same as --speed 'N rpm')."),
            ]  # fmt: skip
        for opt in reversed(opts):
            wrapper = opt(wrapper)
        return wrapper

    return deco


STRICT_UNITS_OPTION = click.option("--strict-units", "strict_units", is_flag=True,
                                   help="Refuse a bare number for a dimensional value in a system file or an option (ask for a unit).")  # fmt: skip


def strict(on: bool):
    """Context in which system files must give every dimensional value with a unit (``--strict-units``)."""
    from .units import strict_units

    return strict_units(on)


def parse_range(text: str, name: str = "--values", minimum: float | None = 0.0) -> list[float]:
    """``START:STOP:N`` (N evenly spaced values, ends included) or a comma list ``0.1,0.2``."""
    import numpy as np

    def num(s: str) -> float:
        try:
            x = float(s)
        except ValueError:
            raise InputError(name, text, "START:STOP:N or a comma-separated list of numbers") from None
        if not math.isfinite(x):
            raise InputError(name, text, "finite numbers")
        if minimum is not None and x < minimum:
            raise InputError(name, text, f"values >= {minimum:g}")
        return x

    if "," in text or ":" not in text:
        return [num(s) for s in text.split(",")]
    parts = text.split(":")
    if len(parts) != 3:
        raise InputError(name, text, "START:STOP:N")
    start, stop = num(parts[0]), num(parts[1])
    try:
        n = int(parts[2])
    except ValueError:
        raise InputError(name, text, "START:STOP:N with an integer N") from None
    if n < 1 or (n == 1 and start != stop):
        raise InputError(name, text, "START:STOP:N with N >= 2 (N = 1 only when START == STOP)")
    if n > 100_000:
        raise InputError(name, text, "START:STOP:N with N <= 100000")
    if stop < start:
        raise InputError(name, text, "START:STOP:N with STOP >= START")
    return np.linspace(start, stop, n).tolist()


def dumps_json(obj: Any) -> bytes:
    """``obj`` as compact UTF-8 JSON; a NaN or infinity is a bug and raises ValueError.

    orjson encodes a 17 MB sweep 20× faster than the standard library, but writes NaN and
    infinities as null: an output that holds a null at all is therefore searched for non-finite
    numbers (4× cheaper than encoding it again), and refused if it has one."""
    import orjson

    try:
        data = orjson.dumps(obj, option=orjson.OPT_SERIALIZE_NUMPY)
    except TypeError:  # a type orjson does not know (e.g. int keys): the standard library's rules
        return json.dumps(obj, allow_nan=False, separators=(",", ":"), ensure_ascii=False, default=_json_default).encode()
    if b"null" in data and not _all_finite(obj):
        raise ValueError("Out of range float values are not JSON compliant (NaN or infinity in the output)")
    return data


def json_records(n: int, m: int, fields: list, flag: tuple | None = None, around: tuple[bytes, bytes] = (b"", b"")) -> bytes:
    """JSON of an n × m grid of records (a list of n lists of m objects), straight from arrays:
    the bytes ``dumps_json`` writes for the same nested lists of dicts, without building them.

    ``fields``: (key, value) in the objects' key order; a value is an (n, m) or (m,) array or a
    dict of them (a nested object, its keys in order).  ``flag = (key, mask)`` adds ``key: true``
    last where the (n, m) or (m,) ``mask`` holds.  orjson writes each array's numbers exactly as it
    writes the Python numbers (one formatter); floats must be finite (NaN is refused, as in
    ``dumps_json``) unless the array is passed as ``("null", a)``: then non-finite values are null.
    ``around``: text written before and after the grid (saves copying a large output once more).
    """
    import numpy as np
    import orjson

    if n == 0 or m == 0:
        return around[0] + b"[" + b",".join([b"[]"] * n) + b"]" + around[1]
    frags: list[bytes] = []
    tokens: list[list[bytes]] = []

    def column(prefix: bytes, a) -> None:
        if isinstance(a, tuple):  # ("null", a): non-finite values written as null
            a = np.asarray(a[1])
        else:
            a = np.asarray(a)
            if a.dtype.kind in "fc" and not np.isfinite(a).all():
                raise ValueError("Out of range float values are not JSON compliant (NaN or infinity in the output)")
        a = np.ascontiguousarray(np.broadcast_to(a, (n, m))).ravel()
        if a.dtype.kind in "OUS":  # strings (or None): each distinct one encoded once
            values = a.tolist()
            words = {v: orjson.dumps(v) for v in set(values)}
            tokens.append([words[v] for v in values])
        else:
            tokens.append(orjson.dumps(a, option=orjson.OPT_SERIALIZE_NUMPY)[1:-1].split(b","))
        frags.append(prefix)

    pending = b""  # text between the last number and the next key: "," or "}," after a nested object
    for key, value in fields:
        if isinstance(value, dict):
            if not value:
                pending += orjson.dumps(key) + b":{},"
                continue
            for i, (k, a) in enumerate(value.items()):
                column(pending + (orjson.dumps(key) + b":{" if i == 0 else b"") + orjson.dumps(k) + b":", a)
                pending = b","
            pending = b"},"
        else:
            column(pending + orjson.dumps(key) + b":", value)
            pending = b","
    if not tokens:
        raise ValueError("json_records needs at least one number per record")
    close = pending[:-1] + b"}"
    closes = [close] * (n * m)
    if flag is not None:
        with_flag = close[:-1] + b"," + orjson.dumps(flag[0]) + b":true}"
        mask = np.broadcast_to(np.asarray(flag[1], dtype=bool), (n, m)).ravel().tolist()
        closes = [with_flag if f else close for f in mask]
    # one bytes template for the whole grid, its literal text (keys, braces) around a %b slot per
    # number and one per record's end: a single C-level format, no Python object per record
    record = b"{" + b"".join(f.replace(b"%", b"%%") + b"%b" for f in frags) + b"%b"
    row = b"[" + b",".join([record] * m) + b"]"
    w = len(tokens) + 1
    slots: list = [None] * (n * m * w)
    for i, tok in enumerate(tokens):
        slots[i::w] = tok
    slots[w - 1 :: w] = closes
    before, after = (t.replace(b"%", b"%%") for t in around)
    return (before + b"[" + b",".join([row] * n) + b"]" + after) % tuple(slots)


def dumps_json_grid(doc: dict, key: str, n: int, m: int, fields: list, flag: tuple | None = None) -> bytes:
    """``dumps_json(doc)`` with ``doc[key]`` (in its place) the grid of records of :func:`json_records`."""
    import orjson

    keys = list(doc)
    i = keys.index(key)
    head = dumps_json({k: doc[k] for k in keys[:i]})
    tail = dumps_json({k: doc[k] for k in keys[i + 1 :]})
    before = (head[:-1] + b"," if len(head) > 2 else b"{") + orjson.dumps(key) + b":"
    return json_records(n, m, fields, flag, around=(before, b"," + tail[1:] if len(tail) > 2 else b"}"))


def _json_default(o: Any):
    if hasattr(o, "tolist"):  # numpy arrays and scalars, as orjson writes them
        return o.tolist()
    raise TypeError(f"Object of type {type(o).__name__} is not JSON serializable")


def _all_finite(obj: Any) -> bool:
    """Whether every number in a JSON-like tree of dicts, lists and tuples is finite."""
    stack = [obj]
    pop, extend = stack.pop, stack.extend
    while stack:
        o = pop()
        t = type(o)
        if t is dict:
            extend(o.values())
        elif t is list or t is tuple:
            extend(o)
        elif t is float:
            if o - o != 0.0:  # NaN or ±inf (inf − inf is NaN)
                return False
        elif t is str or t is int or t is bool or o is None:
            continue
        elif hasattr(o, "dtype"):  # numpy arrays and scalars
            import numpy as np

            if np.asarray(o).dtype.kind in "fc" and not np.isfinite(o).all():
                return False
        elif isinstance(o, float) and not math.isfinite(o):
            return False
    return True


def echo_json(obj: Any) -> None:
    """One JSON object on stdout (or its bytes, already encoded); a NaN or infinity is a bug, never silently written."""
    data = obj if isinstance(obj, bytes) else dumps_json(obj)
    if getattr(sys.stdout, "buffer", None) is not None:
        click.echo(data)  # bytes straight to the binary stream (UTF-8 whatever the locale)
    else:  # a text-only stdout (e.g. contextlib.redirect_stdout to a StringIO)
        click.echo(data.decode("utf-8"))


def echo_result(result, as_json: bool, plot: str | None) -> None:
    """A command's result object out: its figure (``result.plot``), then its JSON (``to_dict``) or table."""
    if plot:
        result.plot(plot)
    if as_json:
        echo_json(result.to_dict())
    else:
        click.echo(result.table())
        if plot:
            click.echo(f"figure written to {plot}")


FIGURE_SUFFIXES = ("png", "pdf", "svg", "jpg", "jpeg", "eps", "ps", "tif", "tiff", "webp")


def check_output_path(option: str, path: str | os.PathLike | None, suffixes: tuple[str, ...] | None = None) -> None:
    """Before any work: ``path`` is a file that can be written (one rule for every command:
    :func:`drivedyn.guards.check_output_file`; writability is tried, not read off permission bits)."""
    from .guards import check_output_file

    check_output_file(option, path, None if suffixes is None else tuple(f".{x}" for x in suffixes))


def _check_plot_path(path: str | None, option: str = "--plot") -> None:
    check_output_path(option, path, FIGURE_SUFFIXES)


# --------------------------------------------------------------------------------------------
# commands
# --------------------------------------------------------------------------------------------
@click.group(cls=DrivedynGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="drivedyn")
def main() -> None:
    """Vibration of gear and belt drives on compliant shafts (S. Chowdhury's models, OSU 2010).

    SYSTEM is a preset (spur-ch2, helical-ch3, belt-ch4, gear-train-2stage, serpentine) or a TOML system file
    (start one with `drivedyn init spur > drive.toml`).
    """
    # The matrices are small: a multi-threaded BLAS only synchronises (10–50× slower on a loaded
    # 2-core machine).  DRIVEDYN_BLAS_THREADS overrides; parallel studies use processes instead.
    threads = os.environ.get("DRIVEDYN_BLAS_THREADS", "1")
    if threads.isdigit() and int(threads) > 0:
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=int(threads), user_api="blas")
        # a BLAS loaded later (scipy's, which the fast paths import only on first use, see
        # drivedyn._lazy) takes its thread count from the environment as it loads
        os.environ["OPENBLAS_NUM_THREADS"] = os.environ["MKL_NUM_THREADS"] = str(int(threads))
    from .guards import keep_freed_memory

    keep_freed_memory()  # (freed stacks reused instead of faulted in again page by page)


@main.command()
@system_options(speed=True)
@click.option("--count", type=click.IntRange(min=1), default=30, show_default=True, help="Number of modes (the rigid-body mode counts as mode 1).")
@click.option("--dimensionless", is_flag=True, help="Add the dissertation's dimensionless frequency ω to the table (growth rates in its time unit).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
def modes(setup: Setup, count: int, dimensionless: bool, as_json: bool) -> None:
    """Natural frequencies and modal strain-energy split of SYSTEM."""
    from .scales import dimensionless_groups

    md = setup.drive().modes(count, setup.speed_dimensionless)
    if as_json:
        out = md.to_dict()
        out["system"] = setup.label
        out["dimensionless"] = dimensionless_groups(setup.system)
        out["formulation"] = setup.formulation
        out["speed_dimensionless"] = setup.speed_dimensionless
        echo_json(out)
    else:
        click.echo(md.table(dimensionless))


_FORCE_KEYS = ("shaft", "plane", "x", "phase", "amplitude")


def parse_force(spec: str, setup: Setup, amplitude: float):
    """``shaft=1,plane=coupled,x=0.5,amplitude=100 N`` -> ShaftForce.

    ``x`` is a fraction of the shaft's length, or a position with a unit (``x=200 mm``); ``phase``
    in degrees; ``amplitude`` as ``--amplitude`` (a force with a unit, or the dimensionless E0).
    """
    import difflib

    from .analysis import ShaftForce
    from .units import to_si

    vals: dict[str, str] = {}
    for item in spec.split(","):
        k, sep, v = item.partition("=")
        k, v = k.strip(), v.strip()
        if not sep or not v:
            raise InputError("--force", spec, "KEY=VALUE pairs from shaft, plane, x, phase, amplitude")
        if k not in _FORCE_KEYS:
            hint = difflib.get_close_matches(k, _FORCE_KEYS, n=1)
            raise InputError(f"--force {k}", k, f"one of {list(_FORCE_KEYS)}" + (f" (did you mean {hint[0]!r}?)" if hint else ""))
        vals[k] = v

    def number(key: str, default: float) -> float:
        try:
            x = float(vals.get(key, default))
        except ValueError:
            raise InputError(f"--force {key}", vals[key], "a number") from None
        if not math.isfinite(x):
            raise InputError(f"--force {key}", vals[key], "a finite number")
        return x

    n = len(setup.system.shafts)
    shaft = number("shaft", 1)
    if shaft != int(shaft) or not 1 <= shaft <= n:
        raise InputError("--force shaft", vals.get("shaft"), f"a shaft number in 1..{n}")
    plane = vals.get("plane", "coupled")
    if plane not in ("coupled", "uncoupled", "axial"):
        raise InputError("--force plane", plane, "'coupled', 'uncoupled' or 'axial' (along the shaft)")
    length = setup.system.shafts[int(shaft) - 1].length
    x, si = to_si(vals.get("x", 0.5), "length", "--force x")
    if not si and not 0 <= x <= 1:
        raise InputError("--force x", vals["x"], "a fraction of the shaft length within [0, 1], or a position with a unit ('200 mm')")
    if si and not 0 <= x <= length:
        raise InputError("--force x", vals["x"], f"a position within [0, {length:g}] m on shaft {int(shaft)}")
    amp = _amplitude(vals["amplitude"], setup, "force", "--force amplitude") if "amplitude" in vals else amplitude
    return ShaftForce(int(shaft), plane, x if si else x * length, amp, number("phase", 0.0))


def _amplitude(text: str, setup: Setup, kind: str, name: str = "--amplitude") -> float:
    """An excitation amplitude as the dimensionless E0: a bare number is E0 itself; a quantity
    (``"1 um"``, ``"100 N"``, ``"20 N m"``) is converted by the drive's scales."""
    from .units import dimensionless

    return dimensionless(text, kind, setup.scales, name)


def _parse_modes(text: str | None) -> list[int] | None:
    if text is None:
        return None
    try:
        out = [int(s) for s in text.split(",")]
    except ValueError:
        raise InputError("--modes", text, "comma-separated mode numbers like 20,22,26") from None
    if any(m < 1 for m in out):
        raise InputError("--modes", text, "mode numbers >= 1")
    return out


@main.command()
@system_options(speed=True)
@click.option("--frequencies", required=True, metavar="START:STOP:N [UNIT]",
              help="Excitation frequencies: '100:2000:400 Hz' (or rpm, rad/s); bare numbers are the dimensionless p.")  # fmt: skip
@click.option("--damping", type=float, required=True, metavar="ZETA", help="Modal damping ratio, e.g. 0.04.")
@click.option("--force", "forces", multiple=True, metavar="SPEC",
              help="Harmonic shaft force, e.g. 'shaft=1,plane=coupled,x=0.5,amplitude=100 N' (x a fraction of the shaft length or '200 mm'); repeatable.")  # fmt: skip
@click.option("--amplitude", default=None, metavar="VALUE",
              help="STE amplitude (default '1 um') or force amplitude (default '1 N'); a bare number is the dissertation's "
                   "dimensionless E0 (units of L1 for STE, of E1·Isy1/L1² for a force).")  # fmt: skip
@click.option("--mesh", "mesh_name", default=None, metavar="NAME", help="The gear mesh whose STE excites the drive (default: the first).")
@click.option("--modes", "mode_list", default=None, metavar="LIST", help="Modal superposition over these modes only, e.g. 20,22,26.")
@click.option("--dimensionless", is_flag=True, help="Outputs in the dissertation's dimensionless units instead of SI.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
@click.option("--plot", type=str, default=None, metavar="FILE",
              help="Write the FRF: magnitude (dB re 1 µm, 1 mrad, 1 N) per unit and phase (.png/.pdf/.svg).")  # fmt: skip
@click.option("--linear", is_flag=True, help="Magnitudes of --plot on linear axes (µm, mrad, N) instead of dB.")
@click.option("--teeth", type=click.IntRange(min=1), default=None,
              help="Teeth N1 of gear 1: marks the mesh frequency and its harmonics on --plot (default: from a file's gear teeth).")  # fmt: skip
def response(setup: Setup, frequencies: str, damping: float, forces: tuple[str, ...], amplitude: str | None, mesh_name: str | None,
             mode_list: str | None, dimensionless: bool, as_json: bool, plot: str | None, linear: bool = False,
             teeth: int | None = None) -> None:  # fmt: skip
    """Forced response: loaded STE for gear meshes, a harmonic shaft force for belts (or with --force)."""
    from .analysis import STE
    from .model import GearMesh
    from .units import from_si, parse_values

    values, si = parse_values(frequencies, "frequency", "--frequencies")
    p = from_si(values, "frequency", setup.scales) if si else values
    if not (math.isfinite(damping) and 0 < damping < 1):
        raise InputError("--damping", damping, "a damping ratio within (0, 1)")
    modes_used = _parse_modes(mode_list)
    _check_plot_path(plot)
    meshes = [c for c in setup.system.couplings if isinstance(c, GearMesh)]
    mesh = meshes[0] if meshes else None
    if mesh_name is not None:
        import difflib

        names = [m.name for m in meshes]
        if forces or mesh_name not in names:
            hint = difflib.get_close_matches(mesh_name, names, n=1)
            rule = "given without --force" if forces else f"one of the gear meshes {names}" + (f" (did you mean {hint[0]!r}?)" if hint else "")
            raise InputError("--mesh", mesh_name, rule)
        mesh = meshes[names.index(mesh_name)]
    use_ste = not forces and mesh is not None
    e0 = _amplitude(amplitude or ("1 um" if use_ste else "1 N"), setup, "length" if use_ste else "force")
    if use_ste:
        exc = [STE(mesh.name, e0)]
    else:
        exc = [parse_force(s, setup, e0) for s in forces or ("shaft=1,plane=coupled,x=0.5",)]
    resp = setup.drive().response(exc, p, damping, setup.speed_dimensionless, modes=modes_used)
    if plot:
        from .plot.response import plot_frf

        rpm = setup.scales.speed_rad_s(setup.speed_dimensionless) * 60 / (2 * math.pi)
        teeth = teeth if teeth is not None else setup.teeth
        markers = []  # the mesh frequency and its harmonics at this speed, where a gear drive's teeth are known
        if meshes and teeth and rpm > 0 and not dimensionless:
            fm = teeth * rpm / 60
            markers = [(f"mesh {k}× ({k * fm:.4g} Hz)" if k == 1 else f"{k}× mesh", k * fm) for k in (1, 2, 3)]
        plot_frf(resp, plot, scales=setup.scales, db=not linear, dimensionless=dimensionless, markers=markers,
                 title=f"{setup.label}, damping ratio {damping:g}, {rpm:.5g} rpm")  # fmt: skip
    if as_json:
        out = {"system": setup.label, "formulation": setup.formulation, "speed_dimensionless": setup.speed_dimensionless,
               "speed_rpm": float(setup.scales.speed_rad_s(setup.speed_dimensionless) * 60 / (2 * math.pi)),
               "excitation": [_describe(e, setup.scales) for e in exc], **resp.to_dict(dimensionless)}  # fmt: skip
        echo_json(out)
    else:
        click.echo(resp.table(dimensionless))
        if plot:
            click.echo(f"figure written to {plot}")


def _describe(e, scales) -> dict:
    """An excitation for JSON: its amplitude in SI with the unit in the key, and the dimensionless E0."""
    from .analysis import STE, ShaftForce

    amp = e.amplitude(scales)
    if isinstance(e, STE):
        return {"kind": "STE", "mesh": e.mesh, "amplitude_m": amp * scales.length, "amplitude_dimensionless": amp}
    d = {"kind": type(e).__name__, "shaft": e.shaft, "x_m": e.x, "phase_deg": e.phase_deg}
    if isinstance(e, ShaftForce):
        return d | {"plane": e.plane, "amplitude_N": amp * scales.force, "amplitude_dimensionless": amp}
    return d | {"amplitude_N_m": amp * scales.rotational_stiffness, "amplitude_dimensionless": amp}


@main.command()
@click.argument("kind", metavar="KIND")
@click.option("--dissertation", is_flag=True, help="The dissertation's nominal data (Tables 2.3, 3.2, 4.2) instead of a realistic steel drive.")
def init(kind: str, dissertation: bool) -> None:
    """Print a commented TOML system file to start from.

    KIND spur, helical, belt, moving-belt, plate-gear or helical-axial (axial shaft vibration): a realistic steel drive built from gear/pulley
    geometry (its source named in the file; moving-belt: belt spans as moving strings and a tensioner
    arm; plate-gear: a spur stage whose thin wheel is an annular plate); with --dissertation, or for
    any preset name, the dissertation's data.
    """
    import difflib

    from .config import preset_template
    from .presets import PRESETS
    from .templates import TEMPLATES

    if kind in TEMPLATES and not dissertation:
        click.echo(TEMPLATES[kind], nl=False)
        return
    name = ALIASES.get(kind, kind)
    if kind in TEMPLATES and name not in PRESETS:
        raise InputError("--dissertation", kind, f"used with one of {[*ALIASES, *PRESETS]} (the dissertation has no {kind} drive)")
    if name not in PRESETS:
        names = list(dict.fromkeys([*ALIASES, *TEMPLATES, *PRESETS]))
        hint = difflib.get_close_matches(kind, names, n=1)
        raise InputError("KIND", kind, f"one of {names}" + (f" (did you mean {hint[0]!r}?)" if hint else ""))
    click.echo(preset_template(name), nl=False)


@main.command()
@click.argument("file", metavar="FILE")
@STRICT_UNITS_OPTION
def check(file: str, strict_units: bool) -> None:
    """Validate a TOML system file without solving."""
    from .config import load_system_file

    with strict(strict_units):
        sf = load_system_file(file)
    s = sf.system
    parts = f"{len(s.shafts)} shaft(s), {len(s.disks)} disk(s), {len(s.couplings)} coupling(s)"
    extra = f"; preset {sf.preset}" if sf.preset else ""
    form = sf.formulation or "inertial (default)"
    click.echo(f"{Path(file).name}: OK: system {s.name!r}: {parts}{extra}; formulation {form}")
    for line in sf.derived:  # what the geometry inputs gave (gears, pulleys, belt spans)
        click.echo(f"  {line}")


if __name__ == "__main__":  # pragma: no cover
    main()
