"""Campbell diagrams: modes of a spinning drive over its speed, with critical speeds and stability.

The drive is discretised once: M, G, K and Kc do not depend on the speed, and the equations at
the dimensionless speed Ω of shaft 1 are M q̈ + Ω·G q̇ + (K − Ω²·Kc) q = 0.  The sweep therefore
never rebuilds the drive; it solves all speeds in batches (stacks of matrices, one ``eigh`` or
``eig`` call per batch).

Ritz subspace.  A full first-order eigen-solution of the default discretisation (2 × 99 states
for the Chapter 3 drive) costs about 12 ms per speed, so 200 speeds could not take well under a
second.  The solve is instead a Rayleigh–Ritz projection of the *same* matrices onto a subspace
built to contain the wanted modes at every speed: the lowest undamped modes X of (K, M) plus the
Krylov blocks K⁻¹G·X and K⁻¹Kc·X (the static response of the structure to the gyroscopic and
centripetal forces of those modes, which is what the spin adds to a mode's shape) and, at the
next levels, K⁻¹[G, Kc, M] of those (the next terms of (K − ω²M)⁻¹).  For the Chapter 3 and 4
drives this reproduces the full solution to a relative 1e-11…1e-9 in both formulations (see
tests/test_campbell.py).  Every eigenpair is then checked on the full matrices: its backward error
‖(λ²M + λΩG + K − Ω²Kc) q‖ / ((|λ|²‖M‖ + |λ|Ω‖G‖ + ‖K‖ + Ω²‖Kc‖)‖q‖) must be below ``tol``, or that
speed is solved again without the projection.  ``exact=True`` skips the projection altogether.
Where K − Ω²Kc > 0 the problem is Hermitian and solved as such (the form of
:func:`drivedyn.solve.gyroscopic_eig`, built block by block); elsewhere ``gyroscopic_eig`` solves
the general problem.

Critical speeds (§3.6.1 and MODELS.md):

* ``dissertation`` formulation (rotating frame): a critical speed is where a rotating-frame
  natural frequency reaches zero, i.e. where K − Ω²Kc is singular.  These speeds are the roots of
  the symmetric-definite problem Kc x = Ω⁻² K x, solved directly (no sweep resolution limit).
* ``inertial`` formulation (fixed frame): where a branch crosses an excitation line ω = s·Ω, i.e.
  λ = i·s·Ω, which gives the Hermitian-definite problem (s²M − i·s·G) x = Ω⁻² K x.  The lines are
  each shaft's 1× line (s = |σ_j|, shaft 2 spins at Ω·R1/R2) and, with the number of teeth N1 of
  gear 1, the mesh order p = N1·Ω.  A 1× crossing is a critical speed when the crossing mode is a
  forward whirl of the shaft whose line it crosses (unbalance of a shaft drives a forward orbit of
  that shaft), or a backward whirl whose elliptical orbit (anisotropic bearings) has a forward part
  of at least ``BACKWARD_EXCITED_MIN`` of it (``CriticalSpeed.forward_fraction``).

Branches are followed by the MAC of M-weighted eigenvectors (:mod:`drivedyn.study.tracking`).
Veerings are found on the *sorted* curves (adjacent modes whose gap has a finite minimum and whose
shapes exchange across it, :func:`~drivedyn.study.tracking.find_veerings`), refined to reject
sampled crossings; ``Veering.branches`` are therefore the two sorted mode numbers ("modes 8 and 9
veer", the dissertation's usage).  Unstable ranges are where a growth rate exceeds ``growth_tol``:
divergence zones end exactly at zero-frequency critical speeds, flutter onsets are refined by
multisection; a flutter zone narrower than the sweep step may be missed.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ..analysis import Drive, EigenvalueView
from ..errors import InputError
from ..guards import check_speeds
from ..whirl import orbit_momenta, whirl_labels
from .batch import SpinChunk as _Chunk
from .batch import SpinSolver as _Solver
from .tracking import Veering, _branch_arrays, find_veerings, mac_matrix, track

__all__ = [
    "CampbellResult",
    "CriticalSpeed",
    "campbell",
    "orbit_momenta",
    "speeds_from_rpm",
    "speeds_to_rpm",
    "whirl_labels",
]

Progress = Callable[[int, int], None]


# ------------------------------------------------------------------------------------------------
# units
# ------------------------------------------------------------------------------------------------
def speeds_from_rpm(drive: Drive, rpm) -> np.ndarray:
    """Shaft-1 speeds in rpm → the dimensionless Ω (time scale of :mod:`drivedyn.scales`)."""
    return np.asarray(drive.scales.speed_dimensionless(np.asarray(rpm, dtype=float) * 2 * math.pi / 60))


def speeds_to_rpm(drive: Drive, speeds) -> np.ndarray:
    """Dimensionless Ω of shaft 1 → rpm."""
    return np.asarray(drive.scales.speed_rad_s(np.asarray(speeds, dtype=float)) * 60 / (2 * math.pi))


# ------------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class CriticalSpeed:
    """A speed where a branch meets an excitation (or, rotating frame, zero frequency).

    ``kind``: ``"zero_frequency"`` (rotating-frame critical speed), ``"1x"`` (a shaft's 1× line,
    ``shaft`` 1-based), ``"order"`` (a shaft's n× line, n = ``order``) or ``"mesh_order"`` (p = N1·Ω).
    ``log_decrement``: δ = −2π·Re λ/|Im λ| of the crossing mode at that speed (0 for an undamped drive);
    :attr:`amplification_factor` is its API 684 estimate AF = π/δ.
    """

    speed_dimensionless: float
    speed_rpm: float
    frequency_dimensionless: float
    frequency_hz: float
    kind: str
    shaft: int | None
    mode: int | None  # sorted mode number at that speed (1-based, rigid mode = 1)
    branch: int | None  # tracked label of the branch
    whirl: str | None
    order: float | None = None  # the excitation order of the line crossed (1 for "1x", N1 for "mesh_order")
    log_decrement: float | None = None
    forward_fraction: float | None = None  # of the orbit on the shaft crossed: see _forward_fraction

    @property
    def amplification_factor(self) -> float:
        """AF ≈ π/δ (API 684 for light damping); infinite for an undamped drive."""
        d = self.log_decrement
        return math.inf if d is None or d <= 0 else math.pi / d

    def to_dict(self) -> dict:
        af = self.amplification_factor
        return {
            "speed_dimensionless": self.speed_dimensionless,
            "speed_rpm": self.speed_rpm,
            "frequency_dimensionless": self.frequency_dimensionless,
            "frequency_hz": self.frequency_hz,
            "kind": self.kind,
            "shaft": self.shaft,
            "mode": self.mode,
            "tracked_index": self.branch,
            "whirl": self.whirl,
            "order": self.order,
            "log_decrement": self.log_decrement,
            "amplification_factor": af if math.isfinite(af) else None,  # JSON has no inf: undamped
            "forward_fraction": self.forward_fraction,
        }


@dataclass
class CampbellResult(EigenvalueView):
    """Modes of a drive at a sequence of speeds (modes sorted by frequency at each speed).

    Arrays are (n_speeds, count); mode k at speed j is ``eigenvalues[j, k]`` (λ = σ + iω), its
    tracked branch ``labels[j, k]`` (1-based: the mode number at the first speed).
    """

    drive: Drive
    speeds_dimensionless: np.ndarray
    eigenvalues: np.ndarray
    rigid: np.ndarray  # (count,) bool
    energies: dict[str, np.ndarray]
    whirl: np.ndarray  # object (n_speeds, count): 'forward', 'backward' or None
    orbits: np.ndarray  # (n_speeds, n_shafts, count)
    labels: np.ndarray
    signatures: np.ndarray  # (n_speeds, dof, count) M-weighted unit eigenvectors (for MAC)
    veerings: list[Veering]
    critical_speeds: list[CriticalSpeed]
    crossings: list[CriticalSpeed]  # every crossing of an excitation line, critical or not
    unstable_ranges: list[dict]
    teeth: int | None = None
    orders: tuple[float, ...] = (1.0,)  # the n× lines whose crossings were solved (1× always)
    backward_error: float = 0.0  # largest over all speeds and modes
    exact_speeds: int = 0  # speeds solved without the Ritz projection
    ritz_size: int = 0  # dimension of the Ritz subspace (= dof when exact)
    interrupted: bool = False
    coordinates: np.ndarray | None = field(default=None, repr=False)  # (n_speeds, dof, elastic count)

    # -- derived arrays --------------------------------------------------------------------------
    @property
    def count(self) -> int:
        return self.eigenvalues.shape[1]

    def table(self, dimensionless: bool = False) -> str:
        """The table ``drivedyn campbell`` prints: frequencies in Hz at every speed (rpm), critical speeds, unstable
        ranges, veerings; ``dimensionless=True``: the dimensionless ω, as for speeds given as bare Ω."""
        return _table(self.drive.system.name, self, not dimensionless)

    def __repr__(self) -> str:  # print(result) is the CLI table, not a dump of the arrays
        return self.table()

    __str__ = __repr__


    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.drive.scales.frequency_hz(self.frequencies_dimensionless)

    @property
    def speeds_rpm(self) -> np.ndarray:
        return speeds_to_rpm(self.drive, self.speeds_dimensionless)

    @property
    def critical_speeds_dimensionless(self) -> list[float]:
        return sorted(c.speed_dimensionless for c in self.critical_speeds)


    def tracked(self, values: np.ndarray) -> np.ndarray:
        """Reorder (n_speeds, count) sorted-mode data into branch order: column b−1 is branch b."""
        return _branch_arrays(self.labels, np.asarray(values))

    def branch(self, label: int, values: np.ndarray | None = None) -> np.ndarray:
        """One tracked branch (default: its frequencies) over the speeds."""
        v = self.frequencies_dimensionless if values is None else np.asarray(values)
        return self.tracked(v)[:, label - 1]

    def shapes(self, j: int) -> np.ndarray:
        """Full-coordinate mode shapes (n, count) at speed index j (rigid-body modes first)."""
        red = self.drive.red
        return np.hstack([red.rigid.astype(complex), red.T @ self.coordinates[j]])[:, : self.count]

    def to_xarray(self):
        """Dataset with dims (``speed``, ``mode``) and ``category`` (``campbell --out``): frequencies
        (Hz and dimensionless), growth rates, damping ratios, log decrements, tracked branches,
        whirl and energy fractions; critical speeds, veerings and unstable ranges as JSON attributes."""
        import json

        import xarray as xr

        fr = self.energy_fractions()
        cats = list(fr)
        sm = ("speed", "mode")
        whirl = np.array([[w or "" for w in row] for row in self.whirl], dtype=str).reshape(self.eigenvalues.shape)
        ds = xr.Dataset(
            {
                "frequency_hz": (sm, self.frequencies_hz, {"units": "Hz", "description": "damped natural frequency |Im λ|"}),
                "frequency_dimensionless": (sm, self.frequencies_dimensionless),
                "growth_rate_dimensionless": (sm, self.growth_rates_dimensionless),
                "damping_ratio": (sm, self.damping_ratios),
                "log_decrement": (sm, self.log_decrements),
                "branch": (sm, self.labels, {"description": "tracked branch (1-based: the sorted mode number at the first speed)"}),
                "whirl": (sm, whirl, {"description": "forward, backward or empty (no whirl)"}),
                "energy_fraction": (sm + ("category",), np.stack([fr[c] for c in cats], axis=-1) if cats else np.zeros(self.eigenvalues.shape + (0,))),
            },
            coords={
                "speed": ("speed", self.speeds_dimensionless, {"description": "dimensionless speed Ω of shaft 1"}),
                "rpm": ("speed", self.speeds_rpm, {"units": "rpm"}),
                "mode": np.arange(1, self.count + 1),
                "category": cats,
            },
            attrs={
                "system": self.drive.system.name,
                "formulation": self.drive.formulation,
                "critical_speeds": json.dumps([c.to_dict() for c in sorted(self.critical_speeds, key=lambda c: c.speed_dimensionless)]),
                "unstable_ranges": json.dumps([dict(u) for u in self.unstable_ranges]),
                "veerings": json.dumps([v.to_dict() for v in self.veerings]),
                "interrupted": int(self.interrupted),
            },
        )
        return ds

    def to_dict(self) -> dict:
        fr = self.energy_fractions()
        hz = self.frequencies_hz
        zeta, logdec = self.damping_ratios, self.log_decrements
        modes = []

        def num(x: float) -> float | None:  # JSON has no inf: a non-oscillating root's δ is null
            return float(x) if math.isfinite(x) else None

        for j in range(self.speeds_dimensionless.size):
            row = []
            for k in range(self.count):
                d = {
                    "index": k + 1,
                    "frequency_dimensionless": float(self.frequencies_dimensionless[j, k]),
                    "frequency_hz": float(hz[j, k]),  # damped natural frequency |Im λ|
                    "growth_rate_dimensionless": float(self.growth_rates_dimensionless[j, k]),
                    "damping_ratio": num(zeta[j, k]),
                    "log_decrement": num(logdec[j, k]),
                    "energy_fractions": {c: float(v[j, k]) for c, v in fr.items()},
                    "whirl": self.whirl[j, k],
                    "tracked_index": int(self.labels[j, k]),
                }
                if self.rigid[k]:
                    d["rigid_body"] = True
                row.append(d)
            modes.append(row)
        return {**self._head(), "modes": modes}

    def to_json(self, **extra) -> bytes:
        """``{**to_dict(), **extra}`` encoded (the same bytes as :func:`drivedyn.cli.dumps_json`),
        the modes straight from the arrays (no Python number or dict per mode)."""
        from ..cli import dumps_json_grid

        n, m = self.speeds_dimensionless.size, self.count
        return dumps_json_grid({**self._head(), **extra}, "modes", n, m, [
            ("index", np.arange(1, m + 1)),
            ("frequency_dimensionless", self.frequencies_dimensionless[:, :m]),
            ("frequency_hz", self.frequencies_hz[:, :m]),
            ("growth_rate_dimensionless", self.growth_rates_dimensionless[:, :m]),
            ("damping_ratio", ("null", self.damping_ratios[:, :m])),  # null where not finite, as to_dict
            ("log_decrement", ("null", self.log_decrements[:, :m])),
            ("energy_fractions", {c: v[:, :m] for c, v in self.energy_fractions().items()}),
            ("whirl", self.whirl[:, :m]),
            ("tracked_index", self.labels[:, :m]),
        ], flag=("rigid_body", self.rigid[:m]))  # fmt: skip

    def _head(self) -> dict:
        """The JSON object of :meth:`to_dict`, its modes None."""
        return {
            "system": self.drive.system.name,
            "formulation": self.drive.formulation,
            "speeds_dimensionless": self.speeds_dimensionless.tolist(),
            "speeds_rpm": self.speeds_rpm.tolist(),
            "modes": None,
            "critical_speeds_dimensionless": self.critical_speeds_dimensionless,
            "critical_speeds": [c.to_dict() for c in sorted(self.critical_speeds, key=lambda c: c.speed_dimensionless)],
            "unstable_ranges": [dict(u) for u in self.unstable_ranges],
            "veerings": [v.to_dict() for v in self.veerings],
            "teeth": self.teeth,
            "orders": list(self.orders),
            "interrupted": self.interrupted,
        }


# ------------------------------------------------------------------------------------------------
# the solver
# ------------------------------------------------------------------------------------------------
def write_netcdf(ds, path) -> None:
    """Write a Dataset atomically (a private temporary file in the same directory, then a rename):
    an interrupted command leaves no partial file, and two at once leave one whole file."""
    import os
    import tempfile
    from pathlib import Path

    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.resolve().parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _check_speeds(speeds) -> np.ndarray:
    try:
        s = np.atleast_1d(np.asarray(speeds, dtype=float))
    except (TypeError, ValueError):
        raise InputError("speeds", speeds, "a list of finite numbers >= 0") from None
    if s.ndim != 1 or s.size == 0:
        raise InputError("speeds", speeds, "a non-empty 1-D list of speeds")
    if not np.all(np.isfinite(s)):
        raise InputError("speeds", [float(x) for x in s[~np.isfinite(s)][:3]], "finite numbers")
    if np.any(s < 0):
        raise InputError("speeds", float(s.min()), ">= 0 (Ω is the speed of shaft 1)")
    check_speeds(s, "speeds")
    if s.size > 1 and np.any(np.diff(s) <= 0):
        j = int(np.argmax(np.diff(s) <= 0))
        raise InputError("speeds", f"{s[j]:g} then {s[j + 1]:g}", "strictly increasing (branches are followed speed to speed)")
    return s


def _int(name: str, value, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lo:
        raise InputError(name, value, f"an integer >= {lo}")
    return int(value)


_SOLVERS: dict = {}


def _solve_chunk(task) -> tuple[int, _Chunk]:
    """One chunk of speeds in a worker: the drive and its Ritz subspace built once per process."""
    index, (system, basis, formulation, disk_lever), n_el, tol, exact, speeds = task
    import os

    key = (system, basis, formulation, disk_lever, n_el, tol, exact)  # compared by value: tasks arrive unpickled
    if _SOLVERS.get("pid") != os.getpid():  # once per worker (a forked one inherits the parent's solver)
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=1, user_api="blas")
        _SOLVERS["pid"] = os.getpid()
    if _SOLVERS.get("key") != key:
        _SOLVERS.update(key=key, solver=_Solver(Drive(system, basis, formulation, disk_lever), n_el, tol, exact))
    return index, _solve_with(_SOLVERS["solver"], speeds)


def _solve_with(solver: _Solver, speeds: np.ndarray) -> _Chunk:
    before = solver.exact_speeds
    ch = solver(speeds)
    ch.exact = solver.exact_speeds - before
    return ch


def _distributed(drive, n_el, tol, exact, s, starts, chunk, backend, workers, scheduler, progress, solver=None):
    """Chunks of speeds on local processes or Dask; (chunks in order, speeds done)."""
    import os

    from . import backends

    what = (drive.system, drive.basis, drive.formulation, drive.disk_lever)
    tasks = [(k, what, n_el, tol, exact, s[a : a + chunk]) for k, a in enumerate(starts)]
    parts: dict[int, _Chunk] = {}

    def record(result) -> None:
        k, ch = result
        parts[k] = ch
        if progress is not None:
            progress(sum(c.lam.shape[0] for c in parts.values()), s.size)

    workers = (os.cpu_count() or 1) if workers is None else workers
    try:
        if backend == "processes":
            if solver is not None and backends.forks():  # the workers start as copies of this process:
                _SOLVERS.update(key=(*what, n_el, tol, exact), solver=solver)  # with this solver, warm
                try:
                    rest = backends.solve_here_first(tasks, lambda t: (t[0], _solve_with(solver, t[-1])), record)
                    backends._run_processes(rest, workers, record, fn=_solve_chunk)
                finally:
                    _SOLVERS.clear()
            else:
                backends._run_processes(tasks, workers, record, fn=_solve_chunk)
        else:
            backends._run_dask(tasks, workers, scheduler, record, fn=_solve_chunk)
    except KeyboardInterrupt:
        pass  # keep the leading run of finished chunks
    n = 0
    while n in parts:
        n += 1
    if n == 0:
        raise KeyboardInterrupt
    chunks = [parts[k] for k in range(n)]
    return chunks, sum(c.lam.shape[0] for c in chunks)


def check_size(drive: Drive, n_speeds: int, count: int, field: str = "speeds") -> None:
    """Refuse, before solving, a diagram whose results would not fit in memory: per speed and mode
    the coordinates of the mode, its signature and their temporary copies (16·dof bytes each),
    energies per category and orbits per shaft."""
    from ..guards import check_memory

    per = count * (3 * 16 * drive.dof + 8 * (2 * len(drive.mats.K_parts) + len(drive.system.shafts)) + 96)
    check_memory(field, n_speeds, float(n_speeds) * per, f"a Campbell diagram of {n_speeds} speeds × {count} modes")


def campbell(
    drive: Drive,
    speeds: Sequence[float] | np.ndarray,
    count: int = 20,
    progress: Progress | None = None,
    *,
    teeth: int | None = None,
    orders: Sequence[float] = (1,),
    tol: float = 1e-8,
    growth_tol: float = 1e-8,
    chunk: int = 64,
    exact: bool = False,
    backend: str = "serial",
    workers: int | None = None,
    scheduler: str | None = None,
) -> CampbellResult:
    """Campbell diagram of ``drive`` over the dimensionless speeds Ω of shaft 1.

    Parameters
    ----------
    drive:
        A :class:`~drivedyn.Drive` (``inertial`` or ``dissertation`` formulation).
    speeds:
        Strictly increasing dimensionless speeds Ω ≥ 0 (see :func:`speeds_from_rpm`).
    count:
        Modes per speed, rigid-body modes included (mode numbering as :meth:`Drive.modes`).
    progress:
        Called as ``progress(done, total)`` after each batch of speeds.  A KeyboardInterrupt
        between batches returns the speeds finished so far (``interrupted=True``).
    teeth:
        Number of teeth N1 of gear 1: adds the mesh-order line p = N1·Ω and its crossings.
    orders:
        Excitation orders n whose n× lines of every spinning shaft are crossed (1× is always solved):
        every crossing of an n× (n ≠ 1) or mesh-order line is a critical speed, solved exactly.
    tol:
        Largest backward error accepted from the Ritz projection before a speed is solved again
        on the full matrices.
    growth_tol:
        A mode whose growth rate exceeds this is unstable.
    chunk:
        Speeds per batched eigen-solve.
    exact:
        Solve the full first-order problem at every speed (no Ritz projection).
    backend, workers, scheduler:
        Where the chunks of speeds are solved: ``"serial"`` (default), ``"processes"``
        (``workers`` local processes) or ``"dask"`` (a ``scheduler`` address, or a local cluster).
        Every back-end solves the same chunks with the same Ritz subspace: the results are
        identical bit for bit.
    """
    if not isinstance(drive, Drive):
        raise InputError("drive", type(drive).__name__, "a drivedyn.Drive")
    s = _check_speeds(speeds)
    count = _int("count", count, 1)
    chunk = _int("chunk", chunk, 1)
    if teeth is not None:
        teeth = _int("teeth", teeth, 1)
    try:
        orders = tuple(sorted({1.0, *(float(n) for n in orders)}))
    except (TypeError, ValueError):
        raise InputError("orders", orders, "a list of numbers > 0") from None
    if not all(math.isfinite(n) and n > 0 for n in orders):
        raise InputError("orders", list(orders), "finite numbers > 0")
    nr = drive.red.rigid_count
    n_el = count - nr
    if n_el < 1:
        raise InputError("count", count, f"> {nr} (the rigid-body modes)")
    if n_el > drive.dof:
        raise InputError("count", count, f"<= {drive.dof + nr} for this basis (increase the basis sizes)")

    check_size(drive, s.size, count)

    from .batch import BACKENDS

    if backend not in BACKENDS:
        raise InputError("--backend", backend, f"one of {list(BACKENDS)}")
    if scheduler is not None:
        from .backends import _check_scheduler

        _check_scheduler(scheduler)
        backend = "dask"
    solver = _Solver(drive, n_el, tol, exact)
    chunks: list[_Chunk] = []
    done, interrupted = 0, False
    starts = list(range(0, s.size, chunk))
    try:
        if backend == "serial" or len(starts) <= 1:
            for start in starts:
                sl = slice(start, min(start + chunk, s.size))
                chunks.append(solver(s[sl]))
                done = sl.stop
                if progress is not None:
                    progress(done, s.size)
        else:
            chunks, done = _distributed(drive, n_el, tol, exact, s, starts, chunk, backend, workers, scheduler, progress, solver)
            interrupted = done < s.size  # _distributed keeps the leading finished chunks of an interrupt
            solver.exact_speeds = sum(c.exact for c in chunks)
    except KeyboardInterrupt:
        if done == 0:
            raise
        interrupted = True
    s = s[:done]
    # the slowest modes beside the fastest: worst at the top speed (the modes asked for, solved above)
    drive.check_accuracy(float(s[-1]), lowest=chunks[-1].lam[-1])
    fields = [f for f in _Chunk.__dataclass_fields__ if f != "exact"]
    ch = _Chunk(*(np.concatenate([getattr(c, f) for c in chunks], axis=1 if f == "energies" else 0) for f in fields))
    return _result(drive, solver, s, ch, teeth, growth_tol, interrupted, orders)


# ------------------------------------------------------------------------------------------------
# assembling the result: rigid modes, labels, tracking, critical speeds, stability
# ------------------------------------------------------------------------------------------------
def _signatures(drive: Drive, coords: np.ndarray) -> np.ndarray:
    """M-weighted unit eigenvectors Lᵀq (M = L·Lᵀ): their MAC is the mass-weighted MAC of q."""
    L = _chol_M(drive)
    sig = np.swapaxes(L.T @ coords, 0, 0)
    return sig / np.maximum(np.linalg.norm(sig, axis=-2, keepdims=True), 1e-300)


def _chol_M(drive: Drive) -> np.ndarray:
    L = getattr(drive, "_campbell_chol_M", None)
    if L is None:
        L = np.linalg.cholesky(drive.M)
        drive._campbell_chol_M = L  # cached on the drive: M never changes
    return L


def _result(drive: Drive, solver: _Solver, s: np.ndarray, ch: _Chunk, teeth, growth_tol, interrupted, orders=(1.0,)) -> CampbellResult:
    nr = drive.red.rigid_count
    S, n_el = ch.lam.shape
    count = nr + n_el
    lam = np.hstack([np.zeros((S, nr), dtype=complex), ch.lam])
    cats = list(drive.mats.K_parts)
    energies = {c: np.hstack([np.zeros((S, nr)), ch.energies[i]]) for i, c in enumerate(cats)}
    orbits = np.concatenate([np.zeros((S, ch.orbits.shape[1], nr)), ch.orbits], axis=2)
    ratios = drive.system.speed_ratios()
    whirl = np.full((S, count), None, dtype=object)
    if drive.spinning and drive.formulation == "inertial":
        moving = s > 0
        whirl[moving, nr:] = whirl_labels(ch.orbits[moving], ratios, ch.scale[moving])
    sig = _signatures(drive, ch.coords)
    freqs = np.abs(ch.lam.imag)
    labels_el = track([sig[j] for j in range(S)], freqs) if S > 1 else np.arange(1, n_el + 1)[None]
    labels = np.hstack([np.tile(np.arange(1, nr + 1), (S, 1)), labels_el + nr])
    veer = _veerings(solver, s, freqs, sig, nr) if S > 2 else []
    res = CampbellResult(
        drive=drive,
        speeds_dimensionless=s,
        eigenvalues=lam,
        rigid=np.arange(count) < nr,
        energies=energies,
        whirl=whirl,
        orbits=orbits,
        labels=labels,
        signatures=sig,
        veerings=veer,
        critical_speeds=[],
        crossings=[],
        unstable_ranges=[],
        teeth=teeth,
        orders=tuple(orders),
        backward_error=float(ch.berr.max()) if ch.berr.size else 0.0,
        exact_speeds=solver.exact_speeds,
        ritz_size=solver.sub.size,
        interrupted=interrupted,
        coordinates=ch.coords,
    )
    if S and drive.spinning:
        _critical(res, solver, teeth)
        res.unstable_ranges = _unstable(res, solver, growth_tol)
    return res


def _veerings(solver: _Solver, s: np.ndarray, freqs: np.ndarray, sig: np.ndarray, nr: int) -> list[Veering]:
    """Veerings of adjacent *sorted* modes (curves that approach, do not cross, exchange shapes).

    :func:`~drivedyn.study.tracking.find_veerings` on the sorted curves finds each interior
    minimum of the gap between adjacent modes across which their shapes exchange.  A sampled
    crossing looks the same, so every candidate is refined: the gap is resolved on a grid eight
    times finer around its minimum (then four times finer again) and g² fitted by a parabola, g² = g0² + c²(Ω − Ω0)² (exact for two
    coupled branches near their closest approach).  A crossing has g0 ≈ 0; a veering keeps a
    finite gap g0, reported with its refined location Ω0.
    """
    S, n_el = freqs.shape
    cands = []
    for a in range(n_el - 1):
        pair = [a, a + 1]
        for v in find_veerings(s, freqs[:, pair], np.tile([1, 2], (S, 1)), np.asarray(sig)[:, :, pair]):
            j = int(np.searchsorted(s, v.value))
            cands.append((a, v, s[max(j - 1, 0)], s[min(j + 1, S - 1)]))
    if not cands:
        return []
    lo = np.array([c[2] for c in cands])
    hi = np.array([c[3] for c in cands])
    rows = np.arange(len(cands))
    a_idx = np.array([c[0] for c in cands])
    t = np.linspace(0.0, 1.0, 9)
    for rnd in range(2):
        x = lo[:, None] + (hi - lo)[:, None] * t[None, :]
        lam = solver.eigenvalues(x.ravel())
        f = np.abs(lam.imag).reshape(x.shape + (n_el,))
        gap = f[rows, :, a_idx + 1] - f[rows, :, a_idx]
        k = np.argmin(gap, axis=1)
        if rnd == 1:
            break
        lo = x[rows, np.maximum(k - 1, 0)]
        hi = x[rows, np.minimum(k + 1, t.size - 1)]
    out = []
    for i, (a, v, _, _) in enumerate(cands):
        xi, g2 = x[i] - x[i, k[i]], gap[i] ** 2
        c2, c1, c0 = np.polyfit(xi, g2, 2)
        g0sq = c0 - c1 * c1 / (4 * c2) if c2 > 0 else g2.min()
        if g0sq <= 0.01 * g2.max():  # no finite gap left: a crossing, not a veering
            continue
        w0 = float(x[i, k[i]] - c1 / (2 * c2)) if c2 > 0 else float(x[i, k[i]])
        g0 = math.sqrt(g0sq)
        mean = float(0.5 * (f[i, k[i], a] + f[i, k[i], a + 1]))
        out.append(Veering((a + 1 + nr, a + 2 + nr), w0, g0, g0 / max(mean, 1e-300), v.interval, v.exchange))
    return sorted(out, key=lambda v: v.value)


def _locate(res: CampbellResult, solver: _Solver, found: list[tuple[float, np.ndarray, float]]) -> list[tuple[int, int, float] | None]:
    """Sorted mode number, tracked branch and log decrement of each (speed, eigenvector x (dof,), frequency).

    None where no computed mode has that frequency (the crossing belongs to a mode above
    ``count``: the conditions are solved on the whole discretisation).
    """
    if not found:
        return []
    nr = res.drive.red.rigid_count
    w = np.array([f[0] for f in found])
    lam = solver.eigenvalues(w)  # one batch for all of them
    out: list[tuple[int, int, float] | None] = []
    for i, (speed, x, freq) in enumerate(found):
        # a damped drive's crossings are those of its undamped rotor (the undamped critical speed
        # map of API 684): matched to the damped branch nearest in frequency, within 5 %
        dev = np.abs(lam[i].imag - freq) if res.drive.damped else np.abs(lam[i] - 1j * freq)
        k = int(np.argmin(dev))
        # a zero frequency is a double root (errors ~ sqrt(ε)) and always the lowest mode
        if freq > 0 and dev[k] > (0.05 if res.drive.damped else 1e-6) * freq:
            out.append(None)
            continue
        j = int(np.argmin(np.abs(res.speeds_dimensionless - speed)))
        mac = mac_matrix(_signatures(res.drive, x[:, None]), res.signatures[j])[0]
        z = lam[i, k]
        delta = float(-2 * math.pi * z.real / abs(z.imag)) + 0.0 if abs(z.imag) > 0 else math.inf  # + 0.0: no −0
        out.append((nr + k + 1, int(res.labels[j, nr + int(np.argmax(mac))]), delta))
    return out


#: a backward whirl crossing a shaft's 1× line is a critical speed when the part of its orbit that turns
#: with the shaft (what an unbalance drives) is at least this fraction of the orbit: anisotropic
#: bearings make backward orbits elliptical, on isotropic ones that part is round-off (1e-15)
BACKWARD_EXCITED_MIN = 1e-3
#: a crossing mode without whirl (a planar orbit, e.g. on strongly anisotropic bearings without
#: gyroscopic coupling) is a critical speed of a shaft holding at least this part of its strain energy in bending
PLANAR_BENDING_MIN = 0.5
#: a whirling mode whose largest orbit is on another shaft (a coupled mode of a gear pair) is a critical
#: speed of the shaft whose 1× line it crosses when the circle turning with that shaft is at least this
#: fraction of the mode's largest orbit (major semi-axis) on any spinning shaft: an unbalance there drives it
COUPLED_EXCITED_MIN = 0.2


def _forward_circle(drive: Drive, q: np.ndarray, shaft: int) -> tuple[float, float]:
    """(radius of the circle turning with shaft ``shaft``, major semi-axis) of the orbit at the station of
    its largest orbit (see :func:`_forward_fraction`), in the mode's own scale."""
    sh = drive.system.shafts[shaft]
    L = sh.length / drive.scales.length
    rows = [(r["uc"], r["vc"]) for r in (drive.disc.disk_rows(d) for d in drive.system.disks_on(sh.name))]
    rows += [(drive.disc.row(shaft, "u", f * L), drive.disc.row(shaft, "v", f * L)) for f in (0.25, 0.5, 0.75)]
    Y, Z = np.array([ru @ q for ru, _ in rows]), np.array([rv @ q for _, rv in rows])
    s = math.copysign(1.0, float(drive.system.speed_ratios()[shaft]))
    co, counter = np.abs(Y + 1j * s * Z) / 2, np.abs(Y - 1j * s * Z) / 2
    k = int(np.argmax(co + counter))  # at the station of the largest orbit (not a node's round-off)
    return float(co[k]), float(co[k] + counter[k])


def _forward_fraction(drive: Drive, q: np.ndarray, shaft: int) -> float:
    """Radius of the orbit circle turning with shaft ``shaft`` (0-based) over the orbit's major semi-axis, at the
    station of the largest orbit among the shaft's disks and quarter points, for the mode q·e^{iωt}, ω > 0.

    y = Re Y e^{iωt}, z = Re Z e^{iωt} is the sum of a circle |Y + iZ|/2 turning from y to z and one
    |Y − iZ|/2 turning back; the one with the shaft's sense s is |Y + i·s·Z|/2.  An unbalance (a force
    turning with the shaft) does work on a mode through that circle only.
    """
    co, major = _forward_circle(drive, q, shaft)
    return co / max(major, 1e-300)


def _circular_pairs(drive: Drive, nu: np.ndarray, X: np.ndarray, ratios) -> np.ndarray:
    """``X`` with each repeated root's eigenvectors rotated to the combinations that whirl purely forward or backward.

    Where the forward and backward whirls meet a line at one speed (an isotropic rotor whose mode has no
    gyroscopic coupling, e.g. a disk at mid-span), the crossing problem has a double root and returns
    any two combinations of them, planar modes that do not whirl; the eigenvectors of the orbit
    momentum form i·Σ s_j (J_j − J_jᵀ) within that root's space are the two circular whirls.
    """
    S = sum(math.copysign(1.0, r) * (J - J.T) for r, J in zip(ratios, drive.mats.whirl) if r)
    if not isinstance(S, np.ndarray):
        return X
    T = drive.red.T
    H = 1j * (T.T @ S @ T)
    X = X.astype(complex)
    start = 0
    while start < nu.size:
        end = start + 1
        while end < nu.size and abs(nu[end] - nu[start]) <= 1e-8 * abs(nu[start]):
            end += 1
        if end - start > 1:
            Xg = X[:, start:end]
            X[:, start:end] = Xg @ np.linalg.eigh(Xg.conj().T @ H @ Xg)[1]
        start = end
    return X


def _critical(res: CampbellResult, solver: _Solver, teeth: int | None) -> None:
    drive = res.drive
    lo, hi = float(res.speeds_dimensionless[0]), float(res.speeds_dimensionless[-1])
    ratios = drive.system.speed_ratios()
    found: list[tuple] = []  # (speed, x, frequency, kind, shaft, slope)
    if drive.formulation == "dissertation" and np.any(drive.Kc) and not drive.speed_dependent:
        # rotating frame: ω = 0 where K − Ω²Kc is singular, i.e. Kc x = Ω⁻² K x
        mu, X = _above(drive.Kc, drive.K, hi)
        for i in np.flatnonzero(mu > 0):
            w = 1.0 / math.sqrt(mu[i])
            if lo <= w <= hi:
                found.append((w, X[:, i], 0.0, "zero_frequency", None))
    lines = [("mesh_order", None, float(teeth), float(teeth))] if teeth is not None else []
    lines += [("1x" if n == 1 else "order", i + 1, n * abs(r), n) for n in res.orders for i, r in enumerate(ratios) if r != 0]
    # a line drawn twice (2× of a half-speed shaft is 1× of shaft 1, N1× is the mesh order) is solved once, by its first name
    lines = [ln for j, ln in enumerate(lines) if all(abs(ln[2] - o[2]) > 1e-12 * ln[2] for o in lines[:j])]
    order_of = {}
    for kind, shaft, slope, n in lines:
        if drive.speed_dependent:  # K(Ω), C(Ω) tabulated: no linear eigenproblem gives the crossings
            for w, x, f in _branch_crossings(res, solver, slope):
                found.append((w, x, f, kind, shaft))
                order_of[len(found) - 1] = n
            continue
        # λ = i·s·Ω on a branch:  (s²M − i·s·G + Kc) x = Ω⁻² K x  (Kc = 0 in the inertial frame)
        nu, X = _above(slope**2 * drive.M - 1j * slope * drive.G + drive.Kc, drive.K, hi)
        if drive.formulation == "inertial":
            X = _circular_pairs(drive, nu, X, ratios)
        for i in np.flatnonzero(nu > 0):
            w = 1.0 / math.sqrt(nu[i])
            if lo <= w <= hi and w > 0:
                found.append((w, X[:, i], slope * w, kind, shaft))
                order_of[len(found) - 1] = n
    crit, cross = [], []
    for i, ((w, x, f, kind, shaft), where) in enumerate(zip(found, _locate(res, solver, [(w, x, f) for w, x, f, *_ in found]))):
        if where is None:
            continue
        mode, branch, delta = where
        wl, is_critical, ff = None, kind != "1x", None
        if drive.formulation == "inertial" and kind != "zero_frequency":
            q = (drive.red.T @ x)[:, None]
            orb = orbit_momenta(drive.mats.whirl, q, np.array([1j * f]))
            wl = whirl_labels(orb, ratios, np.real(q.conj().T @ drive.mats.M @ q)[0])[0]
            if shaft is not None:
                ff = _forward_fraction(drive, q[:, 0], shaft - 1)
            if kind == "1x":
                # unbalance of shaft j drives the orbit of shaft j that turns with it: the crossing mode's
                # largest orbit must be on the shaft whose line it crosses, and be a forward whirl, or a
                # backward one with a forward part (anisotropic bearings: an elliptical orbit)
                size = np.where(np.asarray(ratios) != 0, np.abs(orb[:, 0]), -1.0)
                excited = wl == "forward" or (wl == "backward" and ff >= BACKWARD_EXCITED_MIN)
                is_critical = excited and int(np.argmax(size)) == shaft - 1
                if wl is not None and not is_critical and int(np.argmax(size)) != shaft - 1:
                    # the mode lives mostly on another shaft: critical if this shaft's forward circle is a
                    # sizeable part of the mode's largest orbit (a wheel mode seen at the pinion)
                    largest = max(_forward_circle(drive, q[:, 0], k)[1] for k in range(len(ratios)) if ratios[k])
                    is_critical = _forward_circle(drive, q[:, 0], shaft - 1)[0] >= COUPLED_EXCITED_MIN * largest
                if wl is None and ff >= BACKWARD_EXCITED_MIN:  # a planar orbit (half forward): the mode must be
                    # a bending mode of this shaft, by its strain energy (bending and bearings) at that speed
                    j = int(np.argmin(np.abs(res.speeds_dimensionless - w)))
                    share = [sum(float(v[j, mode - 1]) for cat, v in res.energies.items() if cat.startswith((f"bending_{k + 1}_", f"bearing_{k + 1}_")))
                             if ratios[k] else -1.0 for k in range(len(ratios))]  # fmt: skip
                    total = sum(float(v[j, mode - 1]) for v in res.energies.values())  # the categories' sum
                    is_critical = int(np.argmax(share)) == shaft - 1 and share[shaft - 1] >= PLANAR_BENDING_MIN * total
        c = CriticalSpeed(
            w, float(speeds_to_rpm(drive, w)), f, float(drive.scales.frequency_hz(f)), kind, shaft, mode, branch, wl,
            order_of.get(i), delta if math.isfinite(delta) and kind != "zero_frequency" else None, ff,
        )
        (cross if kind != "zero_frequency" else crit).append(c)
        if kind != "zero_frequency" and is_critical and (kind == "mesh_order" or drive.formulation == "inertial"):
            crit.append(c)
    res.crossings = sorted(cross, key=lambda c: c.speed_dimensionless)
    res.critical_speeds = sorted(crit, key=lambda c: c.speed_dimensionless)


def _above(A: np.ndarray, K: np.ndarray, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Eigenpairs of A x = ν K x with ν ≥ Ω⁻² for the speeds Ω ≤ hi only (LAPACK's subset solve:
    the crossings beyond the diagram are not computed), with a margin the caller's range test trims."""
    if not hi > 0:
        return np.zeros(0), np.zeros((K.shape[0], 0))
    return sla.eigh(A, K, subset_by_value=(0.5 / hi**2, np.inf))


def _branch_crossings(res: CampbellResult, solver: _Solver, slope: float) -> list[tuple[float, np.ndarray, float]]:
    """(speed, eigenvector, frequency) where a damped frequency crosses the line ω = slope·Ω.

    For drives whose matrices change with speed (bearings by coefficients): the sign changes of
    ω_k(Ω) − slope·Ω between sweep points (k-th frequency in ascending order, continuous in Ω),
    refined by the Illinois variant of regula falsi to round-off.
    """
    drive, s = res.drive, res.speeds_dimensionless
    g = np.abs(res.eigenvalues[:, drive.red.rigid_count :].imag) - slope * s[:, None]

    def at(w: float, k: int) -> float:
        return float(np.abs(solver.eigenvalues(np.array([w]))[0, k].imag) - slope * w)

    out = []
    for k in range(g.shape[1]):
        for j in np.flatnonzero(g[:-1, k] * g[1:, k] < 0):
            a, b, ga, gb = s[j], s[j + 1], g[j, k], g[j + 1, k]
            for _ in range(60):
                c = b - gb * (b - a) / (gb - ga)
                gc = at(c, k)
                if gc * gb < 0:
                    a, ga = b, gb
                else:
                    ga *= 0.5
                b, gb = c, gc
                if abs(b - a) <= 1e-13 * abs(b) or gc == 0.0:
                    break
            # the shape from the Campbell solver (its eigenpairs checked on the full matrices), not a
            # full first-order solve with left eigenvectors per crossing
            out.append((float(b), solver(np.array([b])).coords[0][:, k], slope * float(b)))
    return out


def _unstable(res: CampbellResult, solver: _Solver, tol: float) -> list[dict]:
    """Speed ranges with a growth rate above ``tol``.

    Narrow instability zones can fall between sweep points; in the rotating frame they lie next
    to the zero-frequency critical speeds, which are known exactly, so those speeds and the
    midpoints between them are tested too.  A divergence zone begins and ends exactly at such
    critical speeds; other ends (flutter onsets) are refined by batched multisection.
    """
    s = res.speeds_dimensionless
    zc = sorted(c.speed_dimensionless for c in res.critical_speeds if c.kind == "zero_frequency")
    extra = np.array(zc + [0.5 * (a + b) for a, b in itertools.pairwise(zc)])
    pts, lam, exact_pt = s, res.eigenvalues, np.zeros(s.size, dtype=bool)
    if extra.size:
        lam_x = np.hstack([np.zeros((extra.size, res.drive.red.rigid_count), dtype=complex), solver.eigenvalues(extra)])
        pts = np.concatenate([s, extra])
        lam = np.vstack([lam, lam_x])
        exact_pt = np.concatenate([exact_pt, np.arange(extra.size) < len(zc)])
        order = np.argsort(pts, kind="stable")
        pts, lam, exact_pt = pts[order], lam[order], exact_pt[order]
    un = lam.real > tol
    bad = un.any(axis=1)
    gs = lam.real.max(axis=1)
    divergent = np.array(
        [bool(un[j].any()) and bool(np.all(np.abs(lam[j, un[j]].imag) <= 1e-9 * np.abs(lam[j]).max())) for j in range(pts.size)]
    )
    runs, j = [], 0
    while j < pts.size:
        if bad[j]:
            k = j
            while k + 1 < pts.size and bad[k + 1]:
                k += 1
            runs.append((j, k))
            j = k + 1
        else:
            j += 1
    # ends: (stable neighbour, unstable end point); a divergence next to a critical speed ends there
    edges = []
    for j, k in runs:
        for stable, inner in ((j - 1, j), (k + 1, k)):
            if 0 <= stable < pts.size and not (exact_pt[stable] and divergent[inner]):
                edges.append((pts[stable], pts[inner]))
    refined = dict(zip(edges, _edges(solver, edges, tol))) if edges else {}
    out = []
    for j, k in runs:
        start = pts[j] if j == 0 else refined.get((pts[j - 1], pts[j]), pts[j - 1])
        end = pts[k] if k == pts.size - 1 else refined.get((pts[k + 1], pts[k]), pts[k + 1])
        inside = (s >= pts[j]) & (s <= pts[k])
        zs = lam[j : k + 1][un[j : k + 1]]
        kinds = {"divergence" if abs(z.imag) <= 1e-9 * max(abs(z), 1e-300) else "flutter" for z in zs}
        out.append(
            {
                "start": float(start),
                "end": float(end),
                "max_growth_rate": float(gs[j : k + 1].max()),
                "branches": sorted({int(b) for b in res.labels[inside][res.eigenvalues[inside].real > tol]}),
                "kind": "+".join(sorted(kinds)),
            }
        )
    return out


def _edges(solver: _Solver, edges: list[tuple[float, float]], tol: float, rounds: int = 3, points: int = 7) -> list[float]:
    """Stability boundaries between (stable, unstable) speed pairs: multisection, all edges at once."""
    a = np.array([e[0] for e in edges], dtype=float)
    b = np.array([e[1] for e in edges], dtype=float)
    t = np.linspace(0, 1, points + 2)[1:-1]
    for _ in range(rounds):
        x = a[:, None] + (b - a)[:, None] * t[None, :]  # from the stable side towards the unstable
        un = (solver.growth(x.ravel()) > tol).reshape(x.shape)
        first = np.where(un.any(axis=1), np.argmax(un, axis=1), points)
        rows = np.arange(a.size)
        new_a = np.where(first > 0, x[rows, np.maximum(first - 1, 0)], a)
        new_b = np.where(first < points, x[rows, np.minimum(first, points - 1)], b)
        a, b = new_a, new_b
    return list(0.5 * (a + b))


# ------------------------------------------------------------------------------------------------
# command line: drivedyn campbell
# ------------------------------------------------------------------------------------------------
def _table(label: str, res: CampbellResult, in_rpm: bool) -> str:
    nr = int(res.rigid.sum())
    cols = range(nr, res.count)
    hz = float(res.drive.scales.frequency_hz(1.0))
    # speeds given in rpm: frequencies in Hz (f2 = mode 2); given as Ω: the dimensionless ω
    name, factor, what = ("f", hz, "f in Hz") if in_rpm else ("ω", 1.0, f"ω dimensionless (× {hz:.6g} Hz)")
    head = f"{'Ω':>9} {'rpm':>10} " + " ".join(f"{name + str(k + 1):>9}" for k in cols)
    title = f"{label}: Campbell diagram, formulation {res.drive.formulation}, {res.count} modes (mode 1 = rigid-body rotation), {what}"
    lines = [title, head]
    for j, w in enumerate(res.speeds_dimensionless):
        row = f"{w:>9.5g} {res.speeds_rpm[j]:>10.5g} " + " ".join(f"{res.frequencies_dimensionless[j, k] * factor:>9.5g}" for k in cols)
        lines.append(row)
    if res.critical_speeds:
        lines.append("critical speeds:")
        for c in res.critical_speeds:
            what = {"zero_frequency": "rotating-frame frequency reaches zero", "1x": f"planar (no whirl) mode crosses the 1× line of shaft {c.shaft}" if c.whirl is None else f"{c.whirl} whirl crosses the 1× line of shaft {c.shaft}",
                    "order": f"mode{f' ({c.whirl} whirl)' if c.whirl else ''} crosses the {c.order or 1:g}× line of shaft {c.shaft}",
                    "mesh_order": f"mode crosses the mesh order {res.teeth}×Ω"}[c.kind]  # fmt: skip
            if c.whirl == "backward" and c.forward_fraction is not None:  # what an unbalance of the shaft excites
                excited = c.forward_fraction >= BACKWARD_EXCITED_MIN
                what += (f" (forward part {100 * c.forward_fraction:.3g} % of the orbit {'>=' if excited else '<'} "
                         f"{100 * BACKWARD_EXCITED_MIN:g} %: {'excited' if excited else 'not excited'} by unbalance)")  # fmt: skip
            at = f"{c.frequency_dimensionless * hz:.5g} Hz" if in_rpm else f"ω = {c.frequency_dimensionless:.5g}"
            lines.append(f"  Ω = {c.speed_dimensionless:.6g} ({c.speed_rpm:.6g} rpm): mode {c.mode} (branch {c.branch}) at {at}: {what}")
    else:
        lines.append("critical speeds: none in the range")
    for u in res.unstable_ranges:
        lines.append(f"unstable ({u['kind']}): Ω {u['start']:.6g} … {u['end']:.6g}, growth rate up to {u['max_growth_rate']:.4g}")
    for v in res.veerings:
        lines.append(
            f"veering: modes {v.branches[0]} and {v.branches[1]} at Ω = {v.value:.5g}, gap {v.gap:.4g} ({100 * v.relative_gap:.3g} %)"
        )
    if res.interrupted:
        lines.append(f"interrupted: {res.speeds_dimensionless.size} speeds done")
    return "\n".join(lines)


def _progress_line(tty: bool, every: float = 10.0):
    """``progress(done, total)`` for the CLI: on a terminal a line rewritten in place; elsewhere
    (a log, a pipe, a batch job) one line every ``every`` seconds once the work has run that long,
    with the time left, so that a long diagram is never silent and a short one adds nothing."""
    import sys
    import time

    import click

    t0 = time.monotonic()
    last = [t0]

    def progress(done: int, total: int) -> None:
        now = time.monotonic()
        if tty:
            click.echo(f"\r{done}/{total} speeds", err=True, nl=done == total)
        elif now - last[0] >= every and done < total:
            last[0] = now
            left = (now - t0) * (total - done) / max(done, 1)
            print(f"campbell: {done}/{total} speeds ({100 * done / total:.3g} %), {now - t0:.0f} s, about {_duration(left)} left",
                  file=sys.stderr, flush=True)  # fmt: skip

    return progress


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _operating_speed(text: str | None, drive: Drive, file_speed: float) -> tuple[float, float] | None:
    """``--operating-speed`` as a (min, max) range in rpm; default the file's speed (None: no speed)."""
    if text is None:
        return (float(speeds_to_rpm(drive, file_speed)),) * 2 if file_speed > 0 else None
    from ..units import parse_values

    head, _, tail = text.strip().partition(" ")
    if head.count(":") == 1:  # 'MIN:MAX rpm' is the range 'MIN,MAX rpm' (not START:STOP:N)
        text = f"{head.replace(':', ',')} {tail}"
    values, with_unit = parse_values(text, "speed", "--operating-speed")
    if len(values) not in (1, 2) or (len(values) == 2 and values[1] < values[0]) or max(values) <= 0:
        raise InputError("--operating-speed", text, "one speed > 0 or a range 'MIN,MAX' with a unit, '3000 rpm' or '2800,3200 rpm'")
    omega = drive.scales.speed_dimensionless(np.asarray(values)) if with_unit else np.asarray(values)  # (rad/s from a unit)
    rpm = speeds_to_rpm(drive, omega)
    return float(rpm[0]), float(rpm[-1])


def _margin_json(row: dict) -> dict:
    af = row["af"]
    return {"critical_speed_rpm": row["speed"], "frequency_hz": row["frequency"], "mode": row["mode"], "excitation": row["kind"],
            "log_decrement": row["log_decrement"], "amplification_factor": af if math.isfinite(af) else None,
            "separation_margin": row["margin"], "required_margin": row["required"], "clear": bool(row["clear"])}  # fmt: skip


def _margin_table(rows: list[dict], operating: tuple[float, float]) -> str:
    lo, hi = operating
    what = f"{lo:.6g} rpm" if lo == hi else f"{lo:.6g} … {hi:.6g} rpm"
    lines = [f"API 684 separation margins to the operating speed {what} (AF ≈ π/δ; an undamped mode has AF = ∞: 16 % below, 26 % above)"]
    if not rows:
        return lines[0] + ": no critical speed in the range"
    wk = max(14, *(len(r["kind"]) for r in rows))  # "1× shaft 1 backward"
    lines.append(f"{'rpm':>10} {'f [Hz]':>9} {'mode':>5} {'excitation':<{wk}} {'AF':>7} {'SM %':>7} {'req. %':>7}  verdict")
    for r in rows:
        af = "inf" if math.isinf(r["af"]) else f"{r['af']:.3g}"
        verdict = "clear" if r["clear"] else "INSIDE the margin"
        lines.append(f"{r['speed']:>10.6g} {r['frequency']:>9.5g} {r['mode']:>5} {r['kind']:<{wk}} {af:>7} {100 * r['margin']:>7.1f} {100 * r['required']:>7.1f}  {verdict}")
    return "\n".join(lines)


def make_command():
    import sys

    import click

    from ..cli import check_output_path, echo_json, system_options

    @click.command("campbell")
    @system_options(speed=False)
    @click.option("--speeds", "speed_text", default=None, metavar="START:STOP:N [UNIT]",
                  help="Shaft-1 speeds: N evenly spaced values (N >= 2) with a unit, '0:6000:121 rpm'; bare numbers are the dimensionless Ω.")  # fmt: skip
    @click.option(
        "--count",
        type=click.IntRange(min=2),
        default=20,
        show_default=True,
        help="Modes per speed (mode 1 = rigid-body rotation).",
    )
    @click.option("--rpm", "rpm_text", default=None, metavar="START:STOP:N", help="Shaft-1 speeds in rpm (same as --speeds 'START:STOP:N rpm').")
    @click.option(
        "--teeth", type=click.IntRange(min=1), default=None,
        help="Teeth N1 of gear 1: adds the mesh-order line p = N1·Ω (default: from a file's gear teeth)."
    )
    @click.option("--orders", "orders_text", default="1", show_default=True, metavar="LIST",
                  help="Excitation orders n of every spinning shaft, e.g. 1,2: n× lines drawn, their crossings solved as critical speeds.")  # fmt: skip
    @click.option("--operating-speed", "operating_text", default=None, metavar="SPEED[,MAX] [UNIT]",
                  help="Operating speed (or 'MIN,MAX' range) of shaft 1 with a unit, '3000 rpm': API 684 separation margins "
                       "of every critical speed (default: the file's speed).")  # fmt: skip
    @click.option("--color-by", "color_by", type=click.Choice(["whirl", "log-dec"]), default="whirl", show_default=True,
                  help="Colour the branches by whirl direction or by logarithmic decrement (plot).")  # fmt: skip
    @click.option("--dimensionless", is_flag=True, help="Table and plot in the dissertation's Ω and ω instead of rpm and Hz.")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
    @click.option("--plot", default=None, metavar="FILE", help="Write the Campbell diagram (.png/.pdf/.svg).")
    @click.option("--backend", type=click.Choice(["serial", "processes", "dask"]), default=None,
                  help="Where the speeds are solved (default: serial, or processes with --workers).")  # fmt: skip
    @click.option("--workers", type=click.IntRange(min=1), default=None, help="Local processes or Dask workers.")
    @click.option("--scheduler", default=None, metavar="ADDR", help="Dask scheduler address (implies --backend dask).")
    @click.option("--chunk", type=click.IntRange(min=1), default=None, help="Speeds per task (the results do not depend on it).")
    @click.option("--out", default=None, metavar="FILE.nc", help="Also write the diagram to a netCDF file (dims speed, mode, category).")
    @click.option("--quiet", is_flag=True, help="No progress on stderr.")
    def campbell_command(
        setup, speed_text: str | None, count: int, rpm_text: str | None, teeth: int | None, orders_text: str, operating_text: str | None,
        color_by: str, dimensionless: bool, as_json: bool, plot: str | None, backend, workers, scheduler, chunk, out, quiet
    ) -> None:
        """Campbell diagram of SYSTEM: modes over speed, critical speeds, stability, veering."""
        from ..units import parse_values

        if (speed_text is None) == (rpm_text is None):
            raise InputError("--speeds", speed_text, "given, or --rpm, but not both ('0:6000:121 rpm' or --rpm 0:6000:121)")
        name, text = ("--speeds", speed_text) if rpm_text is None else ("--rpm", f"{rpm_text} rpm")
        values, in_rpm = parse_values(text, "speed", name)
        if len(values) < 2:
            raise InputError(name, speed_text or rpm_text, "START:STOP:N with N >= 2 (or a list of two or more speeds)")
        check_output_path("--plot", plot, ("png", "pdf", "svg"))  # before the work
        check_output_path("--out", out, ("nc",))
        from ..cli import parse_range

        orders = parse_range(orders_text, "--orders", minimum=None)
        if any(not n > 0 for n in orders):
            raise InputError("--orders", orders_text, "orders > 0, e.g. 1,2")
        drive = setup.drive()
        speeds = drive.scales.speed_dimensionless(np.asarray(values)) if in_rpm else np.asarray(values)  # (rad/s from a unit)
        check_speeds(speeds, name, drive.scales.speed_rad_s(1.0) * 60 / (2 * math.pi))
        check_size(drive, speeds.size, count, name)
        operating = _operating_speed(operating_text, drive, setup.speed_dimensionless)
        progress = _progress_line(sys.stderr.isatty() and not as_json) if not quiet else None
        backend = backend or ("processes" if workers is not None and workers > 1 else "serial")
        teeth = teeth if teeth is not None else setup.teeth  # a file's gears give their teeth: the mesh order is known
        res = campbell(drive, speeds, count, progress, teeth=teeth, orders=orders, backend=backend, workers=workers, scheduler=scheduler,
                       chunk=chunk or 64)  # fmt: skip
        if out:
            write_netcdf(res.to_xarray().assign_attrs(system=setup.label), out)
        margins = []
        if operating is not None:  # (plot.campbell imports matplotlib: only when needed)
            from ..plot.campbell import critical_speed_rows

            # the separation margin of every critical speed to the operating speed, in rpm, with its AF ≈ π/δ
            margins = critical_speed_rows(res, operating_speed=operating)
        if plot:
            from ..plot.campbell import plot_campbell

            op = operating if operating is None or not dimensionless else tuple(float(v) for v in speeds_from_rpm(drive, operating))
            plot_campbell(res, plot, operating_speed=op, color_by="log_decrement" if color_by == "log-dec" else "whirl",
                          dimensionless=dimensionless, title=f"{setup.label}: Campbell diagram ({setup.formulation})")  # fmt: skip
        if as_json:  # ("system" is the drive's name, as to_dict has it)
            extra = {"operating_speed_rpm": list(operating), "separation_margins": [_margin_json(m) for m in margins]} if operating is not None else {}
            echo_json(res.to_json(**extra))
        else:
            click.echo(_table(setup.label, res, in_rpm and not dimensionless))
            if operating is not None:
                click.echo(_margin_table(margins, operating))
            if plot:
                click.echo(f"figure written to {plot}")
            if out:
                click.echo(f"diagram written to {out}")

    return campbell_command
