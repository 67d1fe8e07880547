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

A study holds :class:`StudyLock` (a lock file ``<study>.lock`` beside it) for as long as it runs,
so that a second study on the same file, with or without ``--overwrite``, is refused instead of
writing into it.  The lock is drivedyn's own, independent of HDF5's file locking (which network
file systems often lack and which ``HDF5_USE_FILE_LOCKING=FALSE`` turns off): the lock file is
created atomically by a hard link (NFS-safe) or ``O_EXCL`` and records the holder's PID, host
and start time; a lock whose process is gone (same host, PID not running or reused) is stale and
taken over.  Each chunk write also checks the file's fingerprint, so a file replaced behind the
study's back is never written into.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
import uuid
import zlib
from collections.abc import Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Self

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:  # pragma: no cover
    import xarray as xr

__all__ = ["ENGINE", "MemoryStudy", "StudyLock", "as_grid", "completed", "create", "fingerprint_of", "load", "write"]

ENGINE = "h5netcdf"
FLOAT_VARIABLES = ("frequency_dimensionless", "frequency_hz", "growth_rate_dimensionless")
#: the variables a chunk checksum covers (with the completed flags and, if present, sensitivities)
_CHECKED = (*FLOAT_VARIABLES, "energy_fraction")
_SENSITIVITY = "frequency_hz_sensitivity"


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
    ds = _empty_dataset(names, values, count, categories, attrs, sensitivities)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".part")
    ds.to_netcdf(tmp, engine=ENGINE)
    os.replace(tmp, path)


def _empty_dataset(names, values, count, categories, attrs, sensitivities) -> xr.Dataset:
    """The layout of a study (all NaN, nothing completed), as the file holds it."""
    import xarray as xr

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
    chunk = int(attrs.get("chunk", N) or N)  # type: ignore[call-overload]
    ds["checksum"] = (("chunk",), np.zeros(-(-N // chunk), dtype=np.int64))
    ds["checksum"].attrs = {"long_name": f"CRC-32 of each chunk's {', '.join(_CHECKED)} (0: not written)"}
    if sensitivities:
        ds["frequency_hz_sensitivity"] = (("point", "mode", "parameter"), np.full((N, count, len(names)), np.nan))
        ds = ds.assign_coords(parameter=np.array(names, dtype=object))
        ds["frequency_hz_sensitivity"].attrs = {"long_name": "∂f/∂p: Hz per unit of the parameter (linear parameters, non-spinning points)"}
    return ds


def _attr(v):
    if isinstance(v, (str, int, float, np.integer, np.floating)):
        return v
    return json.dumps(v)


def write(path: str | Path, start: int, stop: int, data: Mapping[str, np.ndarray], fingerprint: str | None = None) -> None:
    """Write points start..stop-1 (arrays keyed like the variables) and then flag them done.

    With ``fingerprint``, refuse to write into a file that no longer holds that study."""
    with _open_for_write(path) as f:
        if fingerprint is not None and f.attrs.get("fingerprint") != fingerprint:
            raise InputError("--out", str(path), "the file this study is writing (another process replaced it while the study ran)")
        for name, arr in data.items():
            f.variables[name][start:stop, ...] = arr
        if "checksum" in f.variables:
            chunk = int(f.attrs["chunk"])
            f.variables["checksum"][start // chunk] = _crc({k: f.variables[k].dtype for k in data}, data, stop - start)
        f.flush()
        f.variables["completed"][start:stop] = 1


def _open_for_write(path: str | Path, wait: float = 5.0):
    """The study file opened for writing, also while a reader holds it open.

    A reader (xarray, h5py, ncdump) holds HDF5's shared file lock for as long as it keeps the file
    open, and HDF5 then refuses a writer (BlockingIOError).  No other study can be writing (the
    study holds its :class:`StudyLock`), and a chunk write changes only data in place, never the
    file's structure, so the write goes ahead without HDF5's lock.  Where that cannot be (a
    process holds the file open *for writing*, or ``HDF5_USE_FILE_LOCKING=TRUE`` makes HDF5 insist
    on its lock), a short holder is waited for and a long one named in one line: the chunks
    written so far are kept."""
    import fcntl

    import h5netcdf

    t0 = time.monotonic()
    delay = 0.05
    while True:
        try:
            return h5netcdf.File(path, "r+")
        except BlockingIOError:
            pass
        with open(path, "rb") as fh:  # flock locks belong to the open file: this one is ours alone
            try:
                fcntl.flock(fh, fcntl.LOCK_SH | fcntl.LOCK_NB)
                fcntl.flock(fh, fcntl.LOCK_UN)
                readers_only = True
            except BlockingIOError:
                readers_only = False
        if readers_only and os.environ.get("HDF5_USE_FILE_LOCKING", "").upper() != "TRUE":
            try:
                return h5netcdf.File(path, "r+", locking=False)
            except BlockingIOError:
                pass
        if time.monotonic() - t0 > wait:
            how = "no other process holds open for writing" if not readers_only else \
                  "no other process holds open (HDF5_USE_FILE_LOCKING=TRUE keeps readers' locks binding)"  # fmt: skip
            raise InputError("--out", str(path), f"a study file {how}; close it and rerun the same command to resume "
                                                 "(every finished chunk is kept)")  # fmt: skip
        time.sleep(delay)
        delay = min(2 * delay, 0.5)


def _crc(dtypes: Mapping[str, np.dtype], data: Mapping[str, np.ndarray], n: int) -> int:
    """CRC-32 of a chunk's values as the file stores them; never 0 (0 marks "not written")."""
    crc = zlib.crc32(np.int64(n).tobytes())
    for k in (*_CHECKED, _SENSITIVITY):
        if k in data:
            crc = zlib.crc32(np.ascontiguousarray(data[k], dtype=dtypes[k]).tobytes(), crc)
    return crc or 1


def _verified(f) -> np.ndarray:
    """Completed flags of an open study file, cleared for every chunk whose checksum fails (its
    data were zeroed or damaged after it was written): such chunks are not taken as complete."""
    done = np.asarray(f.variables["completed"][...]).astype(bool)
    if "checksum" not in f.variables:  # a file from before checksums: trust the flags
        return done
    chunk, sums = int(f.attrs["chunk"]), np.asarray(f.variables["checksum"][...])
    keys = [k for k in (*_CHECKED, _SENSITIVITY) if k in f.variables]
    for c, s in enumerate(sums):
        sl = slice(c * chunk, min((c + 1) * chunk, done.size))
        if done[sl].any():
            data = {k: np.asarray(f.variables[k][sl, ...]) for k in keys}
            if s != _crc({k: v.dtype for k, v in data.items()}, data, sl.stop - sl.start) or not done[sl].all():
                done[sl] = False
    return done


def _damaged(path: str | Path, why: object) -> InputError:
    return InputError("--out", str(path), f"a readable study file (it is damaged: {' '.join(str(why).split())}; "
                                          "move it away or start afresh with --overwrite)")  # fmt: skip


def completed(path: str | Path) -> np.ndarray:
    """Which points the file holds, verified by the chunk checksums."""
    import h5netcdf

    try:
        with h5netcdf.File(path, "r") as f:
            return _verified(f)
    except (OSError, KeyError, ValueError) as e:
        raise _damaged(path, e) from None


def fingerprint_of(path: str | Path) -> str | None:
    """The fingerprint of the study in ``path`` (None for a netCDF file that holds no study);
    a file that cannot be read as netCDF/HDF5 (truncated, overwritten, not a study) is named damaged."""
    import h5netcdf

    try:
        with h5netcdf.File(path, "r") as f:
            fp = f.attrs.get("fingerprint")
            if fp is not None and "completed" not in f.variables:
                raise _damaged(path, "no 'completed' variable")
            return fp
    except (OSError, KeyError, ValueError) as e:
        raise _damaged(path, e) from None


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
    import h5netcdf
    import xarray as xr

    try:
        with h5netcdf.File(path, "r") as f:
            done = _verified(f)
        with xr.open_dataset(path, engine=ENGINE) as ds:
            ds = ds.load()
    except (OSError, KeyError, ValueError) as e:
        raise _damaged(path, e) from None
    ds["completed"].values[:] = done  # a chunk that fails its checksum is not complete
    return ds


def as_grid(ds: xr.Dataset) -> xr.Dataset:
    """A grid study with one dimension per parameter instead of ``point`` (NaN where a
    combination was not part of the study)."""
    names = json.loads(ds.attrs["parameters"])
    return ds.drop_vars("point").set_index(point=names).unstack("point")


class MemoryStudy:
    """A study without a file (no ``--out``): the arrays a study file would hold, filled chunk by
    chunk in memory.  Neither xarray nor netCDF is imported until :meth:`to_dataset` is asked for
    (``study --json`` needs neither)."""

    def __init__(self, names, values, count: int, categories, attrs: Mapping[str, object], sensitivities: bool = False):
        N = values.shape[0]
        self.names, self.values, self.count, self.categories = tuple(names), values, int(count), list(categories)
        self.attrs, self.sensitivities = dict(attrs), sensitivities
        self.data = {v: np.full((N, count), np.nan) for v in FLOAT_VARIABLES}
        self.data["energy_fraction"] = np.full((N, count, len(self.categories)), np.nan)
        if sensitivities:
            self.data[_SENSITIVITY] = np.full((N, count, len(self.names)), np.nan)
        self.completed = np.zeros(N, dtype=np.int8)

    def write(self, start: int, stop: int, data: Mapping[str, np.ndarray]) -> None:
        for name, arr in data.items():
            self.data[name][start:stop, ...] = arr
        self.completed[start:stop] = 1

    def to_dataset(self) -> xr.Dataset:
        """The study as :func:`load` returns a study file's (same variables, coordinates, attributes)."""
        ds = _empty_dataset(self.names, self.values, self.count, self.categories, self.attrs, self.sensitivities)
        for name, arr in self.data.items():
            ds[name].values[...] = arr
        ds["completed"].values[:] = self.completed
        return ds


# ------------------------------------------------------------------------------------------------
# the study lock
# ------------------------------------------------------------------------------------------------
def lock_path(path: str | Path) -> Path:
    """The lock file beside the study file the path leads to: a symlink to S.nc (or S.nc through
    a linked directory) shares S.nc's lock, so two spellings of one file cannot both write it."""
    return Path(os.path.realpath(path) + ".lock")


def _process_start(pid: int) -> str | None:
    """The kernel's start time of process ``pid`` (clock ticks since boot; None where unknown):
    tells a running holder from a new process that got the same PID."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rpartition(")")[2].split()[19]  # field 22; the name before ")" may hold spaces


def _alive(holder: Mapping) -> bool | None:
    """Whether the lock's holder still runs: None when it cannot be told (another host)."""
    if holder.get("host") != socket.gethostname():
        return None
    pid = int(holder.get("pid", -1))
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # it exists, owned by someone else
    started, now = holder.get("process_start"), _process_start(pid)
    return not (started and now and started != now)


def _read_holder(lock: Path) -> dict | None:
    try:
        h = json.loads(lock.read_text())
        return h if isinstance(h, dict) else {}
    except FileNotFoundError:
        return None
    except (OSError, ValueError):
        return {}  # unreadable: its holder is unknown


def _describe(holder: Mapping) -> str:
    if not holder:
        return "an unknown process"
    return f"PID {holder.get('pid')} on host {holder.get('host')} since {holder.get('started')}"


class StudyLock:
    """Exclusive right to write one study file, held from start to end of a study.

    ``with StudyLock(path): ...``; a held lock raises :class:`~drivedyn.errors.InputError`
    naming its holder."""

    def __init__(self, path: str | Path, field: str = "--out"):
        self.path = Path(path)
        self.lock = lock_path(path)
        self.field = field
        self.token = uuid.uuid4().hex
        self.held = False

    def _create(self) -> bool:
        """Create the lock file atomically with its full content; False if it exists."""
        me = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": datetime.now(UTC).strftime("%Y-%m-%d %H:%M:%S UTC"),
            "process_start": _process_start(os.getpid()),
            "token": self.token,
            "command": " ".join(sys.argv),
        }
        text = json.dumps(me)
        tmp = self.lock.with_name(f"{self.lock.name}.{self.token}")
        tmp.write_text(text)
        try:
            os.link(tmp, self.lock)  # atomic, fails if the lock exists; safe on NFS
            return True
        except FileExistsError:
            return False
        except OSError:  # a file system without hard links
            try:
                fd = os.open(self.lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                return False
            with os.fdopen(fd, "w") as f:
                f.write(text)
            return True
        finally:
            tmp.unlink(missing_ok=True)

    def _break(self, stale: Mapping) -> None:
        """Remove a stale lock, unless someone else replaced it meanwhile (under a breaker lock,
        so that two processes that both found it stale cannot remove each other's fresh lock)."""
        breaker = self.lock.with_name(self.lock.name + ".break")
        try:
            fd = os.open(breaker, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:  # a breaker left by a process killed within these few lines
                if time.time() - breaker.stat().st_mtime > 10:
                    breaker.unlink(missing_ok=True)
            except FileNotFoundError:
                pass
            time.sleep(0.05)
            return
        os.close(fd)
        try:
            now = _read_holder(self.lock)
            if now is not None and now.get("token") == stale.get("token"):
                self.lock.unlink(missing_ok=True)
                print(f"drivedyn: note: took over the stale lock {self.lock} of {_describe(stale)} (no longer running)", file=sys.stderr)
        finally:
            breaker.unlink(missing_ok=True)

    def acquire(self) -> Self:
        self.lock.parent.mkdir(parents=True, exist_ok=True)
        for _ in range(100):
            if self._create():
                self.held = True
                return self
            holder = _read_holder(self.lock)
            if holder is None:
                continue  # released meanwhile
            if holder and _alive(holder) is False:
                self._break(holder)
                continue
            how = "wait for it to finish or stop it" if holder else f"remove {self.lock.name} if no study runs"
            if holder and _alive(holder) is None:
                how = f"remove {self.lock.name} only if that process is gone"
            raise InputError(self.field, str(self.path), f"a study file no other study is writing (held by {_describe(holder)}; {how})")
        raise InputError(self.field, str(self.path), f"a study file whose lock {self.lock} can be taken")

    def release(self) -> None:
        if self.held:
            h = _read_holder(self.lock)
            if h is not None and h.get("token") == self.token:
                self.lock.unlink(missing_ok=True)
            self.held = False

    def __enter__(self) -> Self:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
