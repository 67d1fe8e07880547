"""Guards every command and API entry shares, so that one rule holds everywhere.

* the speed a solve can resolve (:func:`check_speed`, :func:`check_speeds`);
* the memory a request needs, estimated before anything is allocated (:func:`check_memory`);
* files read (:func:`read_text`: regular files of bounded size, never a device or a pipe) and
  written (:func:`check_output_file`, :func:`check_output_dir`: checked before the work).

Every refusal is an :class:`~drivedyn.errors.InputError` naming the option or field.
Importing this module costs nothing (no numerics).
"""

from __future__ import annotations

import math
import os
import stat
from pathlib import Path

from .errors import InputError, require_finite

__all__ = [
    "MAX_FILE_BYTES",
    "MAX_SPEED_DIMENSIONLESS",
    "check_memory",
    "check_output_dir",
    "check_output_file",
    "check_speed",
    "check_speeds",
    "keep_freed_memory",
    "memory_limit",
    "read_text",
    "save_figure",
    "write_atomically",
]

# Beyond this the first-order problem has no correct digits left (Ω²·Kc and Ω·G swamp K: the
# slow precession modes, ω ~ 1/Ω, sit below the round-off ε·Ω of the fast ones) and Ω² overflows
# long before 1e308; no drive comes near it (Ω = 1e6 is 4e5 rpm even for the softest preset).
MAX_SPEED_DIMENSIONLESS = 1e6


def check_speed(value, field: str = "speed", rpm_per_unit: float | None = None, shown=None) -> float:
    """A dimensionless shaft-1 speed Ω: finite, >= 0 and one a solve can resolve.

    ``rpm_per_unit`` (rpm of shaft 1 per unit Ω, from the drive's scales) adds the limit in rpm;
    ``shown`` is the value as the user gave it (in rpm, say) for the message.
    """
    try:
        x = require_finite(field, value)
    except InputError as e:
        raise InputError(field, value if shown is None else shown, e.rule) from None
    value = value if shown is None else shown
    if x < 0:
        raise InputError(field, value, ">= 0")
    if x > MAX_SPEED_DIMENSIONLESS:
        limit = f"{MAX_SPEED_DIMENSIONLESS:g} (dimensionless Ω of shaft 1"
        if rpm_per_unit:
            limit += f"; {MAX_SPEED_DIMENSIONLESS * rpm_per_unit:.4g} rpm for this drive"
        raise InputError(field, value, f"<= {limit}; beyond it the speed terms swamp the stiffness and no digit is left)")
    return x


def check_speeds(values, field: str = "speeds", rpm_per_unit: float | None = None, in_rpm: bool = False):
    """Every speed of a list through :func:`check_speed` (the worst one named); ``in_rpm``: the
    values are rpm of shaft 1 (``rpm_per_unit`` converts them) and are shown as given."""
    import numpy as np

    try:
        s = np.atleast_1d(np.asarray(values, dtype=float))
    except (TypeError, ValueError):
        raise InputError(field, values, "a list of finite numbers >= 0") from None
    if s.size:
        bad = ~np.isfinite(s)
        for x in (float(s[bad][0]) if bad.any() else float(s.min()), float(s.max())):
            check_speed(x / rpm_per_unit if in_rpm and rpm_per_unit else x, field, rpm_per_unit, x if in_rpm else None)
    return s


# -- memory ------------------------------------------------------------------------------------
_UNITS = {"": 1, "b": 1, "k": 1024, "kb": 1000, "kib": 1024, "m": 1024**2, "mb": 1000**2, "mib": 1024**2,
          "g": 1024**3, "gb": 1000**3, "gib": 1024**3, "t": 1024**4, "tb": 1000**4, "tib": 1024**4}  # fmt: skip


def keep_freed_memory() -> bool:
    """Let this process reuse the memory it frees (glibc only; a command-line process, short-lived).

    glibc hands every freed block above 128 kB…32 MB back to the system and faults it in again,
    page by page, on the next allocation: a sweep's per-chunk stacks of signatures and energies
    cost ~2.5 ms of system time per MB on a loaded machine (spur km, 1000 points: 70 700 minor
    page faults, 29 000 with this).  Blocks up to 32 MB stay in the heap, and up to 256 MB of
    freed heap is kept.  True where it took effect."""
    import ctypes  # (already loaded by numpy)

    try:
        libc = ctypes.CDLL(None)
        mallopt = libc.mallopt
    except (OSError, AttributeError):  # not glibc (macOS, Windows, musl without mallopt)
        return False
    M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
    return bool(mallopt(M_TRIM_THRESHOLD, 256 << 20)) and bool(mallopt(M_MMAP_THRESHOLD, 32 << 20))


def memory_limit() -> int:
    """Bytes one request may allocate: ``DRIVEDYN_MAX_MEMORY`` (e.g. ``"4 GiB"``), else half the
    RAM or, under an address-space limit (``ulimit -v``), half of what it leaves."""
    text = os.environ.get("DRIVEDYN_MAX_MEMORY", "").strip().lower().replace(" ", "")
    if text:
        num = text.rstrip("abcdefghijklmnopqrstuvwxyz")
        unit = text[len(num) :]
        try:
            size = float(num) * _UNITS[unit]
        except (ValueError, KeyError):
            size = math.nan
        if not (math.isfinite(size) and size > 0):  # (0 or -5 refused every request, naming a limit of "-5 B")
            raise InputError("DRIVEDYN_MAX_MEMORY", os.environ["DRIVEDYN_MAX_MEMORY"], "a size > 0 such as '4 GiB' or 4e9")
        return int(size)
    try:
        page = os.sysconf("SC_PAGE_SIZE")
        ram = page * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        page, ram = 4096, 8 * 1024**3
    limit = ram
    try:
        import resource

        for which in (resource.RLIMIT_AS, resource.RLIMIT_DATA):
            soft = resource.getrlimit(which)[0]
            if soft != resource.RLIM_INFINITY:
                with open("/proc/self/statm") as fh:
                    used = int(fh.read().split()[0]) * page
                limit = min(limit, max(soft - used, 0))
    except (ImportError, OSError, ValueError):
        pass
    return int(limit // 2)


def _size(nbytes: float) -> str:
    for unit, f in (("TiB", 1024**4), ("GiB", 1024**3), ("MiB", 1024**2), ("KiB", 1024)):
        if nbytes >= f:
            return f"{nbytes / f:.3g} {unit}"
    return f"{nbytes:.0f} B"


def check_memory(field: str, value, nbytes: float, what: str) -> None:
    """Refuse a request whose arrays would need more than :func:`memory_limit`, before allocating."""
    limit = memory_limit()
    if not nbytes <= limit:  # (NaN or inf: refused too)
        raise InputError(field, value, f"small enough for memory: {what} would need {_size(nbytes)} (limit {_size(limit)}, "
                         "DRIVEDYN_MAX_MEMORY raises it)")  # fmt: skip


# -- files -------------------------------------------------------------------------------------
#: a system file is a few kB; anything this large is not one (and is not read into memory)
MAX_FILE_BYTES = 4 * 1024**2


def read_text(path: str | Path, field: str = "SYSTEM", limit: int = MAX_FILE_BYTES) -> str:
    """The UTF-8 text of a regular file of at most ``limit`` bytes.

    Devices, pipes and directories are refused before reading (``/dev/zero`` would never end, a
    FIFO would block); a file that grows past the limit while read is refused too.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise InputError(field, str(path), "an existing file") from None
    except OSError as e:
        raise InputError(field, str(path), f"a readable file ({e.strerror or e})") from None
    if stat.S_ISDIR(st.st_mode):
        raise InputError(field, str(path), "a file, not a directory")
    if not stat.S_ISREG(st.st_mode):
        raise InputError(field, str(path), "a regular file (not a device, pipe or socket)")
    if st.st_size > limit:
        raise InputError(field, str(path), f"a file of at most {_size(limit)} (it has {_size(st.st_size)})")
    try:
        with open(p, "rb") as fh:
            data = fh.read(limit + 1)
    except OSError as e:
        raise InputError(field, str(path), f"a readable file ({e.strerror or e})") from None
    if len(data) > limit:
        raise InputError(field, str(path), f"a file of at most {_size(limit)}")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputError(field, str(path), f"UTF-8 text (byte {e.start} is not)") from None


PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def check_output_file(field: str, path: str | Path | None, suffixes: tuple[str, ...] | None = PLOT_SUFFIXES) -> None:
    """A file about to be written: a known suffix, not a directory, in an existing writable directory."""
    if path is None:
        return
    p = Path(path)
    if p.is_dir():
        raise InputError(field, str(path), "a file path, not a directory")
    if suffixes and p.suffix.lower() not in suffixes:
        names = ", ".join(suffixes[:-1]) + f" or {suffixes[-1]}" if len(suffixes) > 1 else suffixes[0]
        raise InputError(field, str(path), f"a file ending in {names}")
    parent = p.resolve().parent
    if not parent.is_dir():
        raise InputError(field, str(path), f"a path in an existing directory ({parent} is not one)")
    if p.exists():
        if not p.is_file():
            raise InputError(field, str(path), "a regular file (not a device or pipe)")
        try:  # opened for appending and closed: the file is not changed
            os.close(os.open(p, os.O_WRONLY | os.O_APPEND))
        except OSError as e:
            raise InputError(field, str(path), f"a path that can be written ({e.strerror})") from None
    else:
        _probe_dir(field, path, parent)


def _probe_dir(field: str, path, directory: Path) -> None:
    """Create and remove a file in ``directory`` (permission bits do not tell a read-only mount, or root)."""
    import tempfile

    try:
        fd, name = tempfile.mkstemp(prefix=".drivedyn-probe-", dir=directory)
    except OSError as e:
        raise InputError(field, str(path), f"a path that can be written ({directory}: {e.strerror})") from None
    os.close(fd)
    os.unlink(name)


def check_output_dir(field: str, path: str | Path) -> None:
    """A directory about to be written into (created if missing): writable, or creatable in a writable parent."""
    p = Path(path)
    if p.exists():
        if not p.is_dir():
            raise InputError(field, str(path), "a directory (it is a file)")
        _probe_dir(field, path, p)
        return
    parent = p.resolve().parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(field, str(path), f"a directory that can be created ({parent} is not a directory)")
    _probe_dir(field, path, parent)


def write_atomically(path: str | Path, write) -> None:
    """Write ``path`` by ``write(tmp)`` into a private temporary file beside it, then rename it into
    place: an interrupted command leaves no torn file, two at once leave one whole file."""
    import tempfile

    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=p.suffix, dir=p.resolve().parent)
    os.close(fd)
    try:
        write(tmp)
        mask = os.umask(0)  # mkstemp makes the file private; give it the mode a plain open would
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, p)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def save_figure(fig, path, **kw) -> None:
    """``fig.savefig(path, **kw)`` written atomically (the format from the file's suffix); a file
    object or buffer is written directly."""
    if not isinstance(path, (str, os.PathLike)):
        fig.savefig(path, **kw)
        return
    fmt = kw.pop("format", None) or Path(path).suffix[1:].lower() or None
    write_atomically(path, lambda tmp: fig.savefig(tmp, format=fmt, **kw))
