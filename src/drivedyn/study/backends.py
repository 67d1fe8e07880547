"""Run a list of parameter points serially, on local processes or on a Dask cluster.

Points are cut into fixed chunks (the same chunks on every run of the same study); every chunk is
one task: :func:`drivedyn.study.batch.solve_points` on its rows.  Finished chunks are written to
the netCDF study file as they arrive (:mod:`drivedyn.study.store`), so an interrupted study keeps
them and a rerun with the same arguments resumes where it stopped, producing the same dataset as
an uninterrupted run.  Progress goes to stderr.

Back-ends: ``serial``; ``processes`` (default; ``concurrent.futures`` with ``workers`` processes,
default all cores); ``dask`` (``scheduler="tcp://host:port"`` of a running Dask scheduler, or a
local cluster of ``workers`` processes).  Each worker runs BLAS single-threaded: the matrices are
small, and parallelism over points beats threads inside one solve.
"""

from __future__ import annotations

import contextlib
import hashlib
import math
import os
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

import click
import numpy as np

from .. import __version__
from ..assemble import BasisSizes
from ..errors import InputError
from ..guards import check_memory, check_speed, check_speeds
from . import store
from .batch import BACKENDS, SPEED, SystemSpec, solve_points

__all__ = ["BACKENDS", "StudyInterrupted", "StudyStopped", "grid_points", "run_study", "study_command"]



def grid_points(names: Sequence[str], values: Sequence[Sequence[float]]) -> np.ndarray:
    """All combinations of the value lists (the last parameter varies fastest): (N, P)."""
    if len(names) != len(values):
        raise InputError("--values", len(values), f"one list per --param ({len(names)})")
    n = math.prod(len(v) for v in values)  # exact (a Python int): 10⁶ × 10⁶ does not overflow
    check_memory("--values", " × ".join(str(len(v)) for v in values), 16.0 * n * max(len(names), 1), f"a grid of {n:.3g} points")
    mesh = np.meshgrid(*[np.asarray(v, dtype=float) for v in values], indexing="ij")
    return np.column_stack([m.ravel() for m in mesh]) if mesh else np.zeros((1, 0))


def _evaluate(task) -> tuple[int, int, dict[str, np.ndarray]]:
    """One chunk: modes at points start..stop-1 (module level, so workers can unpickle it)."""
    spec, names, values, start, stop, count, speed, categories, sens = task
    _single_thread_blas()
    res = solve_points(spec, names, values, count=count, speed=speed, threads=None, sensitivities=sens)
    fr = res.energy_fractions()
    data = {
        "frequency_dimensionless": res.frequencies_dimensionless,
        "frequency_hz": res.frequencies_hz,
        "growth_rate_dimensionless": res.growth_rates_dimensionless,
        "energy_fraction": np.stack([fr.get(c, np.zeros_like(res.frequencies_hz)) for c in categories], axis=-1),
    }
    if sens:
        hz = 1.0 / (2 * math.pi * res.time_scale[:, None])
        nan = np.full_like(res.frequencies_hz, np.nan)
        data["frequency_hz_sensitivity"] = np.stack([res.d_omega.get(n, nan) * hz for n in names], axis=-1)
    return start, stop, data


_LIMITED = []


def _single_thread_blas() -> None:
    if not _LIMITED:
        from threadpoolctl import threadpool_limits

        _LIMITED.append(threadpool_limits(limits=1, user_api="blas"))  # kept for the process' life
        # and a BLAS loaded later (scipy's, imported on first use: drivedyn._lazy) as it loads
        os.environ["OPENBLAS_NUM_THREADS"] = os.environ["MKL_NUM_THREADS"] = "1"


def _fingerprint(spec: SystemSpec, names, values: np.ndarray, count: int, speed: float, chunk: int) -> str:
    h = hashlib.sha256()
    h.update(repr((spec.label, spec.fixed, spec.basis, spec.formulation, spec.disk_lever, tuple(names), count, float(speed), chunk)).encode())
    h.update(str(getattr(spec.builder, "fingerprint", "")).encode())  # a system file's content
    h.update(np.ascontiguousarray(values, dtype=float).tobytes())
    return h.hexdigest()


def _default_chunk(n: int) -> int:
    # enough chunks to balance the workers and to lose little on an interruption, each big
    # enough for the batched solve to pay off; independent of the back-end and worker count, so
    # that a study resumes with other workers to the same file.  16 chunks, as a sweep: at 64
    # (chunks of 16 for 1000 spur km points) the per-chunk cost was 1.8× the whole study's solve
    return int(min(256, max(8, math.ceil(n / 16))))


def run_study(
    spec: SystemSpec,
    names: Sequence[str],
    values: np.ndarray,
    out: str | Path | None = None,
    count: int = 30,
    speed: float = 0.0,
    backend: str = "processes",
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    progress: bool = True,
    attrs: Mapping[str, object] | None = None,
    resume: bool = True,
    on_chunk: Callable[[int, int], None] | None = None,
    sensitivities: bool = False,
    *,
    as_dataset: bool = True,
):
    """Compute the modes at every point and return them as an xarray Dataset.

    With ``out`` the results are written to that netCDF file chunk by chunk; if it already holds
    the same study (same spec, points, count, speed, chunking) only the missing chunks are
    computed.  ``on_chunk(done_points, total_points)`` is called after each chunk is written.
    ``sensitivities`` adds ∂f/∂p (Hz per unit) of the linear parameters at non-spinning points.
    Without ``out`` the results are held in memory; ``as_dataset=False`` then returns them as a
    :class:`~drivedyn.study.store.MemoryStudy` (numpy arrays, xarray never imported).
    """

    names = tuple(names)
    values = np.atleast_2d(np.asarray(values, dtype=float))
    if values.ndim != 2 or values.shape[1] != len(names):
        raise InputError("values", values.shape, f"(points, {len(names)})")
    if backend not in BACKENDS:
        raise InputError("--backend", backend, f"one of {list(BACKENDS)}")
    if scheduler is not None:
        backend = "dask"
    workers = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("--workers", workers, "an integer >= 1")
    if scheduler is not None:
        _check_scheduler(scheduler)
    lock = None
    if out is not None:
        from ..cli import check_output_path

        with contextlib.suppress(OSError):  # the API makes missing directories; the check names what fails
            Path(out).absolute().parent.mkdir(parents=True, exist_ok=True)
        check_output_path("--out", out)
        lock = store.StudyLock(out)
        lock.acquire()  # held to the end: no second study writes this file meanwhile
    try:
        with _interrupts() as signum:
            try:
                res = _run_locked(spec, names, values, out, count, speed, backend, workers, scheduler, chunk, progress, attrs,
                                  resume, on_chunk, sensitivities)  # fmt: skip
                return res.to_dataset() if as_dataset and isinstance(res, store.MemoryStudy) else res
            except KeyboardInterrupt:
                signame = signal.Signals(signum[0] or signal.SIGINT).name
                raise StudyInterrupted(f"interrupted by {signame}", out, _kept(out), values.shape[0], 128 + (signum[0] or signal.SIGINT)) from None
            except BrokenProcessPool:
                raise StudyStopped("a worker process died (killed, or out of memory?)", out, _kept(out), values.shape[0], 1) from None
    finally:
        if lock is not None:
            lock.release()


class StudyStopped(RuntimeError):
    """A study that stopped before its end; every finished chunk is kept in its file."""

    def __init__(self, why: str, out, kept: int, total: int, exit_code: int):
        self.out, self.kept, self.total, self.exit_code = out, kept, total, exit_code
        where = f"{kept} of {total} points kept in {out}; rerun the same command to resume" if out else "nothing kept (no --out)"
        super().__init__(f"{why}: {where}")


class StudyInterrupted(StudyStopped, KeyboardInterrupt):
    """A study stopped by Ctrl-C or SIGTERM: its workers are stopped, every finished chunk is kept."""


def _kept(out) -> int:
    try:
        return int(store.completed(out).sum()) if out is not None and Path(out).is_file() else 0
    except InputError:
        return 0


#: the main thread's state while a study runs: whether a chunk is being written, and a signal
#: that arrived meanwhile (raised as KeyboardInterrupt once the chunk is on disk)
_SIGNALS = {"writing": False, "pending": 0}


@contextlib.contextmanager
def _interrupts():
    """Ctrl-C and SIGTERM raise KeyboardInterrupt in the main thread, but never in the middle of
    a chunk write (see :func:`_writing`).  Yields a one-element list: the signal that stopped it."""
    got = [0]

    def handler(signum, frame):
        got[0] = signum
        if _SIGNALS["writing"]:
            _SIGNALS["pending"] = signum
        else:
            raise KeyboardInterrupt

    old = {}
    if threading.current_thread() is threading.main_thread():
        for s in (signal.SIGINT, signal.SIGTERM):
            if signal.getsignal(s) is not signal.SIG_IGN:  # a caller that ignores it keeps ignoring it
                old[s] = signal.signal(s, handler)
    try:
        yield got
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def _writing():
    _SIGNALS["writing"] = True
    try:
        yield
    finally:
        _SIGNALS["writing"] = False
        if _SIGNALS["pending"]:
            _SIGNALS["pending"] = 0
            raise KeyboardInterrupt


def _run_locked(spec, names, values, out, count, speed, backend, workers, scheduler, chunk, progress, attrs, resume, on_chunk, sensitivities):
    N = values.shape[0]
    # the file and the returned dataset hold frequencies, growth rates and energies per mode
    check_memory("--values" if (attrs or {}).get("kind") != "samples" else "--samples", N, 8.0 * N * count * 24,
                 f"the results of {N:.3g} points × {count} modes")  # fmt: skip
    if chunk is None and out is not None and Path(out).is_file() and resume:
        chunk = store.chunk_of(out)  # resume with the chunking the file was made with
    chunk = chunk or _default_chunk(N)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise InputError("--chunk", chunk, "an integer >= 1")
    # validate before any numerics: every parameter's extreme values must build (the models'
    # rules are ranges), and one drive at the first point gives the categories and mode count
    for j, n in enumerate(names):
        spec.nominal(n)
        if n != SPEED:
            for v in {values[:, j].min(), values[:, j].max()}:
                spec.build({n: float(v)})
    probe = solve_points(spec, names, values[:1], count=count, speed=speed, energies=False)
    sp = values[:, names.index(SPEED)] if SPEED in names else np.full(N, float(speed))
    top = int(np.argmax(sp))
    if sp[top] > 0:  # slow modes beside fast ones lose digits, most at the highest speed: one solve tells
        spec.drive({n: float(values[top, j]) for j, n in enumerate(names) if n != SPEED}).check_accuracy(float(sp[top]))
    categories = list(probe.energies)
    fp = _fingerprint(spec, names, values, count, speed, chunk) + ("+sensitivities" if sensitivities else "")
    meta = {
        "title": f"drivedyn study of {spec.label}",
        "system": spec.label,
        "formulation": spec.formulation,
        "disk_lever": spec.disk_lever,
        "basis_bending": spec.basis.bending,
        "basis_torsion": spec.basis.torsion,
        "basis_family": spec.basis.family,
        "speed_dimensionless": float(speed),
        "modes": count,
        "parameters": list(names),
        "fixed": dict(spec.fixed),
        "chunk": chunk,
        "drivedyn_version": __version__,
        "fingerprint": fp,
        **dict(attrs or {}),
    }
    memory = path = None
    if out is None:  # held in memory: no file, and no netCDF or xarray to import
        memory = store.MemoryStudy(names, values, count, categories, meta, sensitivities)
        done = np.zeros(N, dtype=bool)
    else:
        path = Path(out)
        if path.exists() and resume and store.fingerprint_of(path) == fp:
            done = store.completed(path)
        else:
            if path.exists() and resume:
                raise InputError("--out", str(path), "a file of this same study to resume (remove it or pass --overwrite)")
            store.create(path, names, values, count, categories, meta, sensitivities)
            done = np.zeros(N, dtype=bool)
    tasks = [
        (spec, names, values[s : min(s + chunk, N)], s, min(s + chunk, N), count, speed, categories, sensitivities)
        for s in range(0, N, chunk)
        if not done[s : min(s + chunk, N)].all()
    ]
    bar = _progress_bar(N, int(done.sum()), progress, spec.label)
    finished = int(done.sum())

    def record(result) -> None:
        nonlocal finished
        start, stop, data = result
        if memory is not None:
            memory.write(start, stop, data)
        else:
            with _writing():
                store.write(path, start, stop, data, fingerprint=fp)
        finished += stop - start - int(done[start:stop].sum())
        bar.update(stop - start - int(done[start:stop].sum()))
        if on_chunk is not None:
            on_chunk(finished, N)

    try:
        if backend == "serial" or len(tasks) <= 1:  # one task: not worth starting workers
            for t in tasks:
                record(_evaluate(t))
        elif backend == "processes":
            if forks() and _min_parallel_seconds() > 0:  # (the probe above built the model the forks inherit)
                tasks = solve_here_first(tasks, _evaluate, record)
            _run_processes(tasks, workers, record)
        else:
            _run_dask(tasks, workers, scheduler, record)
    finally:
        bar.close()
    return memory if memory is not None else store.load(path)


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(total: int, initial: int, enabled: bool, label: str):
    """A tqdm bar on stderr (tqdm imported only when it is shown)."""
    if not enabled:
        return _NoBar()
    from tqdm import tqdm

    class Bar(tqdm):
        monitor_interval = 0  # no monitor thread: local workers fork only from a single-threaded process

    return Bar(total=total, initial=initial, file=sys.stderr, unit="pt", desc=label, dynamic_ncols=True)


def forks() -> bool:
    """Whether local workers start as forks of this process (Linux, and no other thread running
    here: a lock another thread held at the fork would stay locked in the child)."""
    import multiprocessing as mp

    return sys.platform.startswith("linux") and "fork" in mp.get_all_start_methods() and threading.active_count() == 1


def solve_here_first(tasks: list, fn, record) -> list:
    """Before forking workers: solve the first chunk here (cold: it pays the first-call costs and
    leaves the model warm for the forks) and the second (warm: its CPU time prices the rest); the
    tasks left for the workers, or none when the rest is cheaper here than starting them.

    Starting a forked worker costs ≈ 0.2 s of CPU (the fork, and copy-on-write faults on the heap
    it inherits: measured on the 1000- and 4000-point spur sweeps), so two workers pay only once
    the rest takes ≳ 0.5 s of solving (``DRIVEDYN_MIN_PARALLEL_SECONDS``; 0: always start them).
    Either way every chunk is solved the same: the results do not depend on it."""
    record(fn(tasks[0]))
    rest = tasks[1:]
    if not rest:
        return []
    t = time.process_time()
    record(fn(rest[0]))
    left = (time.process_time() - t) * (len(rest) - 1)
    rest = rest[1:]
    if left >= _min_parallel_seconds():
        return rest
    # the user asked for workers: say why none started (one line on stderr; stdout is the result)
    print(f"workers not started: the {len(rest)} chunks left take ≈ {left:.2f} s of CPU here, less than starting "
          f"them (≈ 0.2 s each; DRIVEDYN_MIN_PARALLEL_SECONDS = {_min_parallel_seconds():g} s); solved in this process", file=sys.stderr)  # fmt: skip
    for task in rest:
        record(fn(task))
    return []


def _min_parallel_seconds() -> float:
    return float(os.environ.get("DRIVEDYN_MIN_PARALLEL_SECONDS", "0.5"))


def _run_processes(tasks, workers: int, record, fn=None) -> None:
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed

    if not tasks:
        return
    # fork where it is safe (see forks()): a worker is a copy of this process, its imports done and
    # the model built (and warmed by a chunk the caller solved here first); a spawned one imports
    # everything and rebuilds the model (0.6-1 s each).  Studies open their file only while they
    # write a chunk, so no HDF5 handle is ever inherited.  spawn elsewhere: clean workers.  Workers
    # start with SIGINT ignored (a disposition set before the fork and surviving exec, so a Ctrl-C
    # at the terminal, which reaches the whole process group, never prints a worker traceback): the
    # main process stops them.  Each watches its parent and exits when the parent is gone (SIGKILL).
    pool = ProcessPoolExecutor(max_workers=min(workers, len(tasks)), mp_context=mp.get_context("fork" if forks() else "spawn"),
                               initializer=_worker_init, initargs=(os.getpid(),))  # fmt: skip
    futures = []
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN) if threading.current_thread() is threading.main_thread() else None
        # SIGTERM held back while the workers start (a fork would run this process' handler until
        # _worker_init resets it); delivered here, to this process' own handler, right after
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM}) if hasattr(signal, "pthread_sigmask") else None
        try:  # workers are started by submit
            futures = [pool.submit(fn or _evaluate, t) for t in tasks]
        finally:
            if mask is not None:
                signal.pthread_sigmask(signal.SIG_SETMASK, mask)
            if old is not None:
                signal.signal(signal.SIGINT, old)
        for f in as_completed(futures):
            record(f.result())
    except BaseException:
        # no future is cancelled: the pool's thread marks the pending ones broken once it sees the
        # workers gone (Python 3.11's raises, and prints a traceback, on a cancelled one)
        procs = list((getattr(pool, "_processes", None) or {}).values())
        results = getattr(pool, "_result_queue", None)
        for p in procs:
            p.terminate()
        pool.shutdown(wait=False)
        for p in procs:
            p.join(timeout=5)
        # a worker stopped in the middle of sending a result leaves the pool's thread waiting for
        # the rest of it (and this process, at exit, for that thread): with the workers gone,
        # closing this process' copy of the pipe's write end ends that wait
        with contextlib.suppress(AttributeError, OSError):
            results._writer.close()
        raise
    pool.shutdown()


class SharedRows:
    """Row blocks of chunk results in memory shared with forked workers: a worker writes the
    arrays of the chunk it solved into its rows, and sends back only their number (a sweep chunk's
    signatures are megabytes: no pickling through a pipe, no copy in the main process).

    ``like``: one chunk's result, a tree of tuples and dicts (keys in order) of arrays whose first
    axis is the point; ``rows``: points in all.  Memory: an anonymous shared mapping per array."""

    def __init__(self, like, rows: int):
        import mmap

        self.like = like
        self.arrays = []
        for a in _leaves(like):
            shape = (rows, *a.shape[1:])
            size = max(1, math.prod(shape) * a.dtype.itemsize)
            self.arrays.append(np.frombuffer(mmap.mmap(-1, size), dtype=a.dtype, count=math.prod(shape)).reshape(shape))

    def put(self, start: int, result) -> bool:
        """Copy ``result`` into rows start…; False (nothing written) when its arrays do not fit."""
        leaves = _leaves(result, self.like)
        if leaves is None or any(a.dtype != b.dtype or a.shape[1:] != b.shape[1:] or start + a.shape[0] > b.shape[0]
                                 for a, b in zip(leaves, self.arrays)):  # fmt: skip
            return False
        for a, b in zip(leaves, self.arrays):
            b[start : start + a.shape[0]] = a
        return True

    def get(self, start: int, n: int):
        """The result written at rows start…start+n−1 (views)."""
        it = iter(self.arrays)
        return _rebuild(self.like, lambda: next(it)[start : start + n])


def _leaves(tree, like=None) -> list | None:
    """The arrays of a tree of tuples and dicts, in order (None if it is not shaped as ``like``)."""
    like = tree if like is None else like
    if isinstance(like, tuple):
        if not isinstance(tree, tuple) or len(tree) != len(like):
            return None
        parts = [_leaves(t, k) for t, k in zip(tree, like)]
    elif isinstance(like, dict):
        if not isinstance(tree, dict) or list(tree) != list(like):
            return None
        parts = [_leaves(t, k) for t, k in zip(tree.values(), like.values())]
    else:
        return [tree] if isinstance(tree, np.ndarray) and tree.ndim >= 1 else None
    return None if any(p is None for p in parts) else [a for p in parts for a in p]


def _rebuild(like, leaf):
    if isinstance(like, tuple):
        return tuple(_rebuild(k, leaf) for k in like)
    if isinstance(like, dict):
        return {key: _rebuild(k, leaf) for key, k in like.items()}
    return leaf()


def _worker_init(parent: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a fork inherits the study's handler (which raises KeyboardInterrupt)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})  # blocked by _run_processes while it started us
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="drivedyn-parent-watch").start()


def _watch_parent(parent: int) -> None:
    while os.getppid() == parent:
        time.sleep(0.2)
    os._exit(3)  # the study that started this worker is gone: nobody would read its results


def _check_scheduler(address: str, timeout: float = 3.0) -> None:
    """Fail in seconds, in one line, when the Dask scheduler cannot be reached (Dask would try
    for 30 s and then raise OSError)."""
    import socket
    from urllib.parse import urlsplit

    if not isinstance(address, str) or "://" not in address and ":" not in address:
        raise InputError("--scheduler", address, "a Dask scheduler address such as tcp://10.0.0.5:8786")
    url = urlsplit(address if "://" in address else "tcp://" + address)
    if url.scheme != "tcp":
        return  # tls://, ucx://, …: Dask's own connection timeout applies
    try:
        host, port = url.hostname, url.port
    except ValueError:
        host = port = None
    if not host or not port:
        raise InputError("--scheduler", address, "a Dask scheduler address such as tcp://10.0.0.5:8786 (host and port)")
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as e:
        why = "timed out" if isinstance(e, TimeoutError) else (e.strerror or str(e)).lower()
        raise InputError("--scheduler", address, f"the address of a running Dask scheduler (cannot connect: {why})") from None
    try:  # something listens there: does it answer Dask's handshake?  (another service sends bytes
        from distributed.comm import connect  # Dask reads as a frame length of exabytes, or nothing)
    except ImportError:  # pragma: no cover - _run_dask names the missing package
        return
    import asyncio

    async def handshake():
        comm = await connect(address, timeout=timeout)
        await comm.close()

    try:
        asyncio.run(asyncio.wait_for(handshake(), timeout + 1))
    except Exception as e:  # noqa: BLE001 -- OSError, MemoryError, TimeoutError, … from a non-Dask peer
        why = "no answer" if isinstance(e, TimeoutError) else "it answered something else" if isinstance(e, MemoryError) else _short(e)
        raise InputError("--scheduler", address, f"the address of a running Dask scheduler (it does not answer as one: {why})") from None


def _short(e: BaseException) -> str:
    text = " ".join(str(e).split()) or type(e).__name__
    return text if len(text) <= 120 else text[:117] + "..."


def _run_dask(tasks, workers: int, scheduler: str | None, record, fn=None) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover - depends on the installation
        raise InputError("--backend", "dask", "installed: pip install 'drivedyn[dask]'") from None
    import logging

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout=10)
        except Exception as e:  # noqa: BLE001 -- reachable by TCP, but no scheduler answers (see _check_scheduler)
            raise InputError("--scheduler", scheduler, f"the address of a running Dask scheduler ({_short(e)})") from None
        cluster = None
    else:
        # workers start with SIGINT ignored (as in _run_processes: a Ctrl-C reaches the whole
        # process group, and Dask's workers would each print a KeyboardInterrupt traceback); the
        # main process stops them by closing the cluster.  Their logs stay silent below CRITICAL: a
        # worker whose scheduler closes under it logs a heartbeat traceback at ERROR, and a task's
        # own error reaches this process as the exception of its future anyway
        old = signal.signal(signal.SIGINT, signal.SIG_IGN) if threading.current_thread() is threading.main_thread() else None
        try:
            with warnings.catch_warnings():  # its HTTP server moves to a free port: nothing to tell
                warnings.filterwarnings("ignore", message="Port .* is already in use")
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=logging.CRITICAL)
        finally:
            if old is not None:
                signal.signal(signal.SIGINT, old)
        client = Client(cluster)
    try:
        futures = client.map(fn or _evaluate, tasks, pure=False)
        for f in as_completed(futures):
            record(f.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ------------------------------------------------------------------------------------------------
# system files as studies
# ------------------------------------------------------------------------------------------------
class SystemFileBuilder:
    """A parts TOML file as a study's drive: each point's values are applied like ``--set`` key
    paths (``shafts[1].length``), after the command's own ``--set``.  Holds the file's text, so
    that workers need not read it and the study's fingerprint covers its content; picklable."""

    def __init__(self, text: str, source: str, sets: Sequence[str], label: str):
        self.text, self.source, self.sets = text, source, tuple(sets)
        self.__name__ = label  # SystemSpec.label
        self.fingerprint = hashlib.sha256(repr((text, self.sets)).encode()).hexdigest()

    def __call__(self, **values: float):
        from ..cli import parse_sets
        from ..config import parse_system_file
        from ..units import _WARNING_SINK

        # the point's values are SI numbers by definition (--values): no "has no unit" warning per
        # point (the file and --set were read, and warned about, once before the study)
        token = _WARNING_SINK.set(lambda line: None)
        try:
            return parse_system_file(self.text, self.source, {**parse_sets(self.sets), **values}).system
        finally:
            _WARNING_SINK.reset(token)

    def nominal(self, key: str) -> float:
        """The file's value at key path ``key`` (after ``--set``), in SI."""
        import tomllib

        from ..cli import parse_sets

        doc = tomllib.loads(self.text)
        value = parse_sets(self.sets).get(key, _at_path(doc, key))
        if isinstance(value, bool) or value is None:
            raise InputError("--param", key, f"a key path with a number in {self.source}, like shafts[1].length")
        if isinstance(value, (int, float)):
            return float(value)
        from ..units import registry

        try:
            q = registry().Quantity(str(value))
            return float(q.to("degree").magnitude if q.dimensionless and "deg" in str(q.units) else q.to_base_units().magnitude)
        except Exception:  # noqa: BLE001 -- pint raises several unrelated types for unparsable text
            raise InputError("--param", key, f"a key path with a number or quantity in {self.source} (it holds {value!r})") from None


def _at_path(doc: dict, dotted: str):
    """The value at a key path such as ``shafts[1].length`` (1-based), or None."""
    import re

    node = doc
    for part in dotted.split("."):
        m = re.fullmatch(r"([A-Za-z_]\w*)(?:\[(\d+)\])?", part)
        if m is None or not isinstance(node, dict) or m.group(1) not in node:
            return None
        node = node[m.group(1)]
        if m.group(2) is not None:
            i = int(m.group(2))
            if not isinstance(node, list) or not 1 <= i <= len(node):
                return None
            node = node[i - 1]
    return node


def file_spec(path: str, sets: Sequence[str], params: Sequence[str], bending, torsion, formulation):
    """(spec, the file's speed as Ω or None, the file's speed in rad/s or None) of a TOML system
    file, as ``study`` reads SYSTEM.

    A preset file (``preset = ...``) becomes the preset with the file's ``[set]`` and ``--set`` as
    fixed values (its parameters, groups K1…K8 and sensitivities work as for the preset); a parts
    file becomes a :class:`SystemFileBuilder` whose parameters are key paths."""
    import tomllib

    from ..cli import parse_sets
    from ..config import load_system_file, preset_overrides
    from ..presets import PRESETS

    sf = load_system_file(path, parse_sets(sets))  # validates the file and --set
    text = Path(path).read_text(encoding="utf-8")
    base = sf.basis or BasisSizes()
    basis = BasisSizes(bending or base.bending, torsion or base.torsion, base.family, axial=base.axial, span=base.span)
    form = formulation or sf.formulation or "inertial"
    if sf.preset is not None:
        preset = PRESETS[sf.preset]
        fixed = preset_overrides(preset, tomllib.loads(text).get("set", {})) | preset_overrides(preset, parse_sets(sets))
        return SystemSpec.of(sf.preset, fixed, basis=basis, formulation=form), sf.speed_dimensionless, sf.speed_rad_s
    builder = SystemFileBuilder(text, sf.source, sets, sf.system.name or Path(path).stem)
    nominal = {p: builder.nominal(p) for p in params if p != SPEED}
    spec = SystemSpec(preset=None, builder=builder, nominal_values=tuple(nominal.items()), basis=basis, formulation=form)
    return spec, sf.speed_dimensionless, sf.speed_rad_s


def at_physical_speed(spec: SystemSpec, names: tuple[str, ...], values: np.ndarray, speed_rad_s: float):
    """The points with a ``speed`` column: Ω of each point's own drive at ``speed_rad_s``, so that a
    file's "1500 rpm" stays 1500 rpm where a parameter changes the drive's time scale."""
    from ..scales import Scales

    om = [Scales.of(spec.build(dict(zip(names, row)))).speed_dimensionless(speed_rad_s) for row in values]
    return (*names, SPEED), np.column_stack([values, om])


# ------------------------------------------------------------------------------------------------
# command line: drivedyn study …
# ------------------------------------------------------------------------------------------------
ALIASES = {"spur": "spur-ch2", "helical": "helical-ch3", "belt": "belt-ch4"}


def _values(text: str, name: str) -> list[float]:
    """``START:STOP:N`` (ends included) or a comma list, optionally followed by one unit for all
    (``"40:60:11 mm"``: converted to the SI unit of parameter ``name``, as ``sweep --values``)."""
    from ..units import _split_unit

    numbers, unit = _split_unit(text)
    if unit and name != SPEED:
        from .sweep import _unit_factor

        factor = _unit_factor(text, unit, name)
        return [v * factor for v in _values(numbers, name)]

    def num(s: str) -> float:
        try:
            x = float(s)
        except ValueError:
            raise InputError(f"--values ({name})", text, "START:STOP:N or a comma-separated list of numbers") from None
        if not math.isfinite(x):
            raise InputError(f"--values ({name})", text, "finite numbers")
        return x

    parts = text.split(":")
    if len(parts) == 3 and "," not in text:
        try:
            n = int(parts[2])
        except ValueError:
            raise InputError(f"--values ({name})", text, "START:STOP:N with an integer N") from None
        if not 1 <= n <= 1_000_000:
            raise InputError(f"--values ({name})", text, "START:STOP:N with 1 <= N <= 1000000")
        return np.linspace(num(parts[0]), num(parts[1]), n).tolist()
    return [num(s) for s in text.split(",")]


def _numbers(text: str, option: str, rule: str, integer: bool = False) -> list:
    """A comma list of finite numbers > 0 (integers >= 1 with ``integer``), or one line naming the option."""
    out = []
    for s in text.split(","):
        try:
            x = int(s) if integer else float(s)
        except ValueError:
            raise InputError(option, text, rule) from None
        if not (math.isfinite(x) and x > 0):
            raise InputError(option, text, rule)
        out.append(x)
    return out


def _pairs(items: Sequence[str], option: str) -> dict[str, str]:
    out = {}
    for item in items:
        k, sep, v = item.partition("=")
        if not sep or not k.strip() or not v.strip():
            raise InputError(option, item, "NAME=VALUE")
        out[k.strip()] = v.strip()
    return out


@click.command("study", context_settings={"help_option_names": ["-h", "--help"]})
@click.argument("system", metavar="SYSTEM")
@click.option("--param", "params", multiple=True, metavar="NAME", help="A grid parameter (repeat; pair each with --values).")
@click.option("--values", "value_lists", multiple=True, metavar="START:STOP:N|LIST", help="Values of the matching --param.")
@click.option("--samples", type=int, default=None, metavar="N", help="Tolerance study: N random points drawn from --dist.")
@click.option("--dist", "dists", multiple=True, metavar="NAME=DIST", help="uniform:5%, uniform:0.002, normal:2% or normal:0.5 (repeat).")
@click.option("--seed", type=int, default=0, show_default=True, help="Random seed of a tolerance study.")
@click.option("--set", "sets", multiple=True, metavar="NAME=VALUE", help="Fixed preset symbol for every point (SI).")
@click.option("--count", type=click.IntRange(min=1), default=30, show_default=True, help="Modes per point (mode 1 is the rigid-body mode).")
@click.option("--omega", type=float, default=None, help="Dimensionless speed Ω of shaft 1 (unless swept as --param speed; default: a system file's speed, else 0).")
@click.option("--formulation", type=click.Choice(["inertial", "dissertation"]), default=None, help="inertial (default) or dissertation.")
@click.option("--bending", type=click.IntRange(1, 60), default=None, help="Bending basis functions per segment.")
@click.option("--torsion", type=click.IntRange(1, 60), default=None, help="Torsion basis functions per segment.")
@click.option("--out", type=click.Path(dir_okay=False), default=None, metavar="FILE.nc",
              help="netCDF study file (resumed if it holds this study); without it the results live only in memory.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout (per point: values, frequencies, energy fractions).")
@click.option("--plot", "plot_file", default=None, metavar="FILE", help="Frequencies against the first parameter (.png/.pdf/.svg).")
@click.option("--overwrite", is_flag=True, help="Start afresh even if FILE.nc holds a study.")
@click.option("--backend", type=click.Choice(list(BACKENDS)), default=None,
              help="Where the points are solved (default: serial, or processes with --workers).")
@click.option("--workers", type=click.IntRange(min=1), default=None, help="Local processes or Dask workers (with --backend and no --workers: all cores).")
@click.option("--scheduler", default=None, metavar="ADDR", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (implies --backend dask).")
@click.option("--chunk", type=click.IntRange(min=1), default=None, help="Points per task and per write.")
@click.option("--modes", "mode_list", default=None, metavar="LIST", help="Summarise these modes (e.g. 20,22,26).")
@click.option("--rpm", type=float, default=None, help="Running speed of shaft 1 for --orders.")
@click.option("--orders", default=None, metavar="LIST", help="Excitation orders of --rpm (e.g. 1,2,24).")
@click.option("--excitation-hz", "excitation_hz", default=None, metavar="LIST", help="Excitation frequencies in Hz.")
@click.option("--hist", type=click.Path(dir_okay=False), default=None, metavar="FILE", help="Histogram figure of --modes (.png/.pdf/.svg).")
@click.option("--sensitivities", is_flag=True, help="Also store ∂f/∂p (Hz per unit) of the linear parameters.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
@click.option("--strict-units", "strict_units", is_flag=True,
              help="Refuse a bare number for a dimensional value in a system file (ask for a unit).")  # fmt: skip
def study_command(system, params, value_lists, samples, dists, seed, sets, count, omega, formulation, bending, torsion, out, as_json,
                  plot_file, overwrite, backend, workers, scheduler, chunk, mode_list, rpm, orders, excitation_hz, hist, sensitivities,
                  quiet, strict_units=False) -> None:  # fmt: skip
    """Modes over a grid of parameters (--param/--values) or random samples (--samples/--dist),
    written to a netCDF file as they finish; rerun the same command to resume."""
    from ..cli import FIGURE_SUFFIXES, check_output_path, strict
    from ..presets import PRESETS
    from . import tolerance

    name = ALIASES.get(system, system)
    if name not in PRESETS and (system.endswith(".toml") or Path(system).is_file()):  # a system file, as every command reads it
        wanted = list(params) + [k for k, _ in (d.partition("=")[::2] for d in dists)]
        with strict(strict_units):  # the file is validated here, once, before any point is solved
            spec, file_omega, file_rad_s = file_spec(system, sets, wanted, bending, torsion, formulation)
        if omega is not None or SPEED in params:
            file_rad_s = None
        omega = (file_omega or 0.0) if omega is None else omega
    else:
        file_rad_s = None
        fixed = {}
        for k, v in _pairs(sets, "--set").items():
            vals = _values(v, k)
            if len(vals) != 1:  # a range here would silently keep its first value
                raise InputError(f"--set {k}", v, "a single value (sweep a range with --param and --values)")
            fixed[k] = float(vals[0])
        base = BasisSizes()
        spec = SystemSpec.of(name, fixed, basis=BasisSizes(bending or base.bending, torsion or base.torsion), formulation=formulation or "inertial")
        omega = 0.0 if omega is None else omega
    check_speed(omega, "--omega")
    extra: dict[str, object] = {}
    if samples is not None:
        if params:
            raise InputError("--param", list(params), "not combined with --samples (give --dist NAME=DIST)")
        d = {k: tolerance.Distribution.parse(v, f"--dist {k}") for k, v in _pairs(dists, "--dist").items()}
        names, values = tolerance.sample_points(spec, d, samples, seed)
        extra = {"kind": "samples", "seed": seed, "distributions": {k: str(v) for k, v in d.items()}}
    else:
        if not params:
            raise InputError("--param", [], "at least one --param NAME --values LIST (or --samples N with --dist)")
        if len(params) != len(value_lists):
            raise InputError("--values", list(value_lists), f"one --values per --param ({len(params)})")
        names = tuple(params)
        lists = [_values(v, n) for n, v in zip(params, value_lists)]
        for n, lst in zip(params, lists):
            if n == "speed":
                check_speeds(lst, "--values (speed)")
        values = grid_points(names, lists)
        extra = {"kind": "grid", "grid_shape": [len(v) for v in lists]}
    if file_rad_s:
        names, values = at_physical_speed(spec, names, values, file_rad_s)
    modes = _numbers(mode_list, "--modes", "comma-separated mode numbers like 20,22,26", integer=True) if mode_list else []
    exc = _numbers(excitation_hz, "--excitation-hz", "comma-separated frequencies in Hz, each finite and > 0") if excitation_hz else []
    if orders:
        if rpm is None:
            raise InputError("--orders", orders, "given with --rpm")
        rpm = check_speed(rpm, "--rpm")
        if rpm <= 0:
            raise InputError("--rpm", rpm, "> 0 (the running speed of the --orders)")
        exc += tolerance.order_frequencies_hz(rpm, _numbers(orders, "--orders", "comma-separated orders, each finite and > 0"))
    if any(m < 1 or m > count for m in modes):
        raise InputError("--modes", mode_list, f"mode numbers within 1..{count}")
    if hist and not modes:
        raise InputError("--hist", hist, "given with --modes")
    check_output_path("--out", out, ("nc",))  # before the work, not after it (a netCDF file, as campbell/runup --out)
    check_output_path("--hist", hist, FIGURE_SUFFIXES)
    check_output_path("--plot", plot_file, FIGURE_SUFFIXES)
    try:
        # as sweep and campbell: serial unless workers are asked for (starting them costs ~1 s each)
        backend = backend or ("processes" if workers is not None and workers > 1 else "serial")
        res = run_study(spec, names, values, out, count, omega, backend, workers, scheduler, chunk, not quiet, extra,
                        resume=not overwrite, sensitivities=sensitivities, as_dataset=False)  # fmt: skip
    except StudyStopped as e:
        click.echo(f"drivedyn study: {e}", err=True)
        raise click.exceptions.Exit(e.exit_code) from None
    from .sweep import plot_study, study_dict

    # the figure, statistics and histogram read a Dataset; the JSON alone needs none (no xarray)
    ds = res.to_dataset() if isinstance(res, store.MemoryStudy) and (plot_file or modes or not as_json) else res
    if plot_file:
        plot_study(ds, plot_file)
    if as_json:
        from ..cli import echo_json

        obj = study_dict(res)
        if modes:
            obj["statistics"] = tolerance.statistics(ds, modes, exc)
        echo_json(obj)
        return
    done = int(ds["completed"].sum())
    click.echo(f"{out or 'study'}: {done} of {ds.sizes['point']} points × {count} modes ({', '.join(names)})")
    if plot_file:
        click.echo(f"figure written to {plot_file}")
    if modes:
        st = tolerance.statistics(ds, modes, exc)
        for m, row in st["modes"].items():
            line = f"mode {m:>3}: mean {row['mean_hz']:.6g} Hz, std {row['std_hz']:.3g}, 5–95 % [{row['q05_hz']:.6g}, {row['q95_hz']:.6g}]"
            if exc:
                line += f", nearest excitation {row['nearest_excitation_hz']:.6g} Hz, P(separation < 5 %) = {row['probability_within_margin']:.3f}"
            click.echo(line)
    if hist:
        tolerance.histogram(ds, modes, hist, exc)
