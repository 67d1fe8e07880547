"""Parameter sweeps: modes at many parameter values, followed by shape (MAC), with veering.

A sweep rebuilds the drive at each value through a *system factory* — any callable
``factory(**{param: value}) -> DriveSystem`` — so that it works for presets (``Preset.build``,
or :func:`preset_factory`, which adds ``lengths_scale``) and for TOML system files alike.

Branches are followed by the MAC of kinetic-energy signatures (:mod:`drivedyn.study.tracking`)
and *named by their sorted rank at a reference value* (by default the nominal value of the
parameter when it lies inside the swept range), so that "mode 22" of a K1 sweep is the branch
that is the nominal drive's mode 22 — the dissertation's usage in §2.5.1.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..analysis import energy_fractions
from ..assemble import BasisSizes
from ..errors import InputError
from ..model import DriveSystem
from ..presets import GROUPS, Preset
from ..scales import dimensionless_groups
from .batch import SystemSpec, is_linear, parametric_model, solve_points
from .tracking import Veering, find_veerings, track

__all__ = [
    "TABLE_2_4",
    "PresetFactory",
    "SetupFactory",
    "SweepResult",
    "command_factory",
    "nominal_value",
    "parse_values",
    "preset_factory",
    "sweep",
    "sweep_command",
]

# The seven normalised modal strain energies of Table 2.4, in the table's order.
TABLE_2_4 = (
    "bending_1_uncoupled",
    "bending_1_coupled",
    "bending_2_uncoupled",
    "bending_2_coupled",
    "torsion_1",
    "torsion_2",
    "mesh",
)

# Veering thresholds.  A veering is an interior minimum of the gap between two tracked branches
# that is small but not zero, with the branches' shapes exchanged across it.  Exactly degenerate
# u/v pairs (gap ~1e-12) are excluded by tracking.find_veerings' zero-gap test, pairs that stay
# close throughout by _clean_veerings, and branches that merely cross (decoupled shafts or planes)
# keep their shapes and fail the exchange test.  The dissertation's veerings have minimum gaps of
# 4.5 % (22↔26 in K1), 6.5 % (22↔26 in K8) and 13.6 % (20↔22 in K1) of the mean frequency.
VEERING_MAX_RELATIVE_GAP = 0.15
VEERING_MIN_EXCHANGE = 0.6


@dataclass
class SweepResult:
    """Modes of a drive over the values of one parameter.

    ``frequencies[j, k]`` is the k-th *sorted* dimensionless frequency at ``values[j]``;
    ``labels[j, k]`` the tracked branch it belongs to (branch n = sorted mode n at
    ``reference``); ``fractions[c][j, k]`` its normalised strain energy in category c;
    ``energies[c][j, k]`` the absolute strain energy of the mass-normalised mode (½φᵀK_cφ, so
    that the energies of a mode sum to ω²/2).
    """

    param: str
    values: np.ndarray
    frequencies: np.ndarray
    frequencies_hz: np.ndarray
    labels: np.ndarray
    fractions: dict[str, np.ndarray]
    energies: dict[str, np.ndarray]
    veerings: list[Veering]
    reference: float
    system: str = ""
    rigid: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=bool))
    # everything that was solved and tracked (count + margin modes): labels and signatures, the
    # latter (points, rows, modes) in the coordinates of signature_basis Q where it is set (a
    # parameter that keeps the geometry: Q has orthonormal columns, so MAC and norms are the
    # physical ones), else physical; physical_signatures(j) gives them as tracking.signature does
    labels_solved: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=int), repr=False)
    signatures: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)), repr=False)
    signature_basis: np.ndarray | None = field(default=None, repr=False)
    interrupted: bool = False  # stopped by Ctrl-C: ``values`` holds the points finished

    @property
    def count(self) -> int:
        return self.frequencies.shape[1]

    def _where(self, label: int) -> tuple[np.ndarray, np.ndarray]:
        """(point index, sorted column) of a branch at the points where it is in the window."""
        j, k = np.nonzero(self.labels == label)
        return j, k

    def branch(self, label: int) -> np.ndarray:
        """Dimensionless frequencies of tracked branch ``label`` (NaN where outside the window)."""
        out = np.full(self.values.size, np.nan)
        j, k = self._where(label)
        out[j] = self.frequencies[j, k]
        return out

    def branch_fractions(self, label: int) -> dict[str, np.ndarray]:
        """Normalised strain energies of a branch, per category (NaN outside the window)."""
        j, k = self._where(label)
        out = {}
        for c, v in self.fractions.items():
            a = np.full(self.values.size, np.nan)
            a[j] = v[j, k]
            out[c] = a
        return out

    def branch_energies(self, label: int) -> dict[str, np.ndarray]:
        """Absolute strain energies (mass-normalised mode) of a branch, per category."""
        j, k = self._where(label)
        out = {}
        for c, v in self.energies.items():
            a = np.full(self.values.size, np.nan)
            a[j] = v[j, k]
            out[c] = a
        return out

    def sorted_rank(self, label: int) -> np.ndarray:
        """1-based sorted mode number of a branch at each point (0 outside the window)."""
        out = np.zeros(self.values.size, dtype=int)
        j, k = self._where(label)
        out[j] = k + 1
        return out

    def veerings_between(self, a: int, b: int) -> list[Veering]:
        return [v for v in self.veerings if set(v.branches) == {a, b}]

    def physical_signatures(self, j: int) -> np.ndarray:
        """Kinetic-energy signatures (samples, modes) of every solved mode at point j, sorted, as
        :func:`drivedyn.study.tracking.signature` gives them: comparable across sweeps and geometries."""
        s = self.signatures[j]
        return s if self.signature_basis is None else self.signature_basis @ s

    def branch_signature(self, label: int, j: int) -> np.ndarray | None:
        """Physical kinetic-energy signature of branch ``label`` at point j (None if it was not solved)."""
        k = np.flatnonzero(self.labels_solved[j] == label)
        if not k.size:
            return None
        s = self.signatures[j][:, k[0]]
        return s if self.signature_basis is None else self.signature_basis @ s

    def exchange_interval(self, veering: Veering, level: float = 0.1) -> tuple[float, float]:
        """The parameter range over which two veering branches exchange their character.

        With a, b the branches' shapes at the low end of the veering window, branch a at point j
        has exchanged the fraction e = MAC(a_j, b) / (MAC(a_j, a) + MAC(a_j, b)) of its character
        (likewise branch b).  The interval runs from the last point below ``level`` before the
        closest approach to the first point above 1 − ``level`` after it (10 %…90 % by default),
        the sense in which the dissertation states veering ranges ("as K1 is increased from 1.40
        to 2.02 the mode 26 becomes a combined torsional-spring mode").
        """
        from .tracking import mac_matrix

        a, b = veering.branches
        x = self.values
        j0 = int(np.flatnonzero(np.isclose(x, veering.interval[0]))[0])
        j1 = int(np.flatnonzero(np.isclose(x, veering.interval[1]))[-1])
        jm = int(np.argmin(np.abs(x - veering.value)))
        sa, sb = self.branch_signature(a, j0), self.branch_signature(b, j0)
        e = np.full(x.size, np.nan)
        for j in range(j0, j1 + 1):
            parts = []
            for own, other, lab in ((sa, sb, a), (sb, sa, b)):
                s = self.branch_signature(lab, j)
                if s is None:
                    continue
                m_own = mac_matrix(s[:, None], own[:, None])[0, 0]
                m_other = mac_matrix(s[:, None], other[:, None])[0, 0]
                parts.append(m_other / max(m_own + m_other, 1e-300))
            if parts:
                e[j] = np.mean(parts)
        lo = jm
        while lo > j0 and not e[lo] < level:
            lo -= 1
        hi = jm
        while hi < j1 and not e[hi] > 1 - level:
            hi += 1
        return float(x[lo]), float(x[hi])

    def to_dict(self) -> dict:
        """The ``sweep --json`` object: per value, the modes in sorted order with their tracked label."""
        cats = list(self.fractions)
        # whole arrays to Python numbers at once (the same floats as float() per element, faster),
        # the categories of a mode side by side so that each dict is one zip
        F, H, L = self.frequencies.tolist(), self.frequencies_hz.tolist(), self.labels.tolist()
        shape = self.frequencies.shape + (len(cats),)
        fr = np.stack([self.fractions[c] for c in cats], axis=-1).tolist() if cats else np.zeros(shape).tolist()
        en = np.stack([self.energies[c] for c in cats], axis=-1).tolist() if cats else np.zeros(shape).tolist()
        rigid = self.rigid.tolist() if self.rigid.size else None
        modes = []
        for j in range(self.values.size):
            row = []
            for k, (f, h, lab, frk, enk) in enumerate(zip(F[j], H[j], L[j], fr[j], en[j])):
                d = {
                    "index": k + 1,
                    "frequency_dimensionless": f,
                    "frequency_hz": h,
                    "energy_fractions": dict(zip(cats, frk)),
                    # absolute strain energy of the mass-normalised mode, ½φᵀK_cφ (dimensionless;
                    # a mode's energies sum to ω²/2 with its dimensionless ω)
                    "energies": dict(zip(cats, enk)),
                    "tracked_index": lab,
                }
                if rigid is not None and rigid[j][k]:
                    d["rigid_body"] = True
                row.append(d)
            modes.append(row)
        return {**self._head(), "modes": modes}

    def to_json(self) -> bytes:
        """``to_dict()`` encoded (the same bytes as :func:`drivedyn.cli.dumps_json`), from the
        arrays: no Python number or dict per mode (30 000 modes: 0.15 s → 0.05 s)."""
        from ..cli import dumps_json_grid

        cats = list(self.fractions)
        n, m = self.frequencies.shape
        return dumps_json_grid(self._head(), "modes", n, m, [
            ("index", np.arange(1, m + 1)),
            ("frequency_dimensionless", self.frequencies),
            ("frequency_hz", self.frequencies_hz),
            ("energy_fractions", {c: self.fractions[c] for c in cats}),
            ("energies", {c: self.energies[c] for c in cats}),
            ("tracked_index", self.labels),
        ], flag=("rigid_body", self.rigid) if self.rigid.size else None)  # fmt: skip

    def _head(self) -> dict:
        """The ``sweep --json`` object, its modes None."""
        return {
            "system": self.system,
            "param": self.param,
            "values": np.asarray(self.values, dtype=float).tolist(),
            "reference": float(self.reference),
            "modes": None,
            "veerings": [v.to_dict() for v in self.veerings],
        }

    def __repr__(self) -> str:  # a readable summary: range, reference, veerings, frequencies at the ends
        x = self.values
        lines = [
            (f"Sweep of {self.system!r} over {self.param} = {x[0]:g} … {x[-1]:g} ({x.size} values), {self.count} modes;"
            f" branches named by sorted rank at {self.param} = {self.reference:g}"),
        ]
        if self.veerings:
            for v in self.veerings:
                lo, hi = self.exchange_interval(v)
                lines.append(f"  veering {v.branches[0]}↔{v.branches[1]} closest at {self.param} = {v.value:g}"
                             f" (gap {100 * v.relative_gap:.2f} %), exchange over {lo:g} … {hi:g}")  # fmt: skip
        else:
            lines.append("  no veerings")
        lines.append(f"{'mode':>6} {'ω at ' + format(x[0], 'g'):>14} {'ω at ' + format(x[-1], 'g'):>14}")
        for k in range(self.count):
            lines.append(f"{k + 1:>6} {self.frequencies[0, k]:>14.6g} {self.frequencies[-1, k]:>14.6g}")
        return "\n".join(lines)

    # -- tables and plots (drivedyn.results) --------------------------------------------------------
    def to_dataframe(self):
        """A long pandas DataFrame indexed by (parameter value, sorted mode): branch, frequencies, energy fractions."""
        from ..results import sweep_dataframe

        return sweep_dataframe(self)

    def to_xarray(self):
        """An xarray Dataset over (``value``, ``mode``, ``category``)."""
        from ..results import sweep_dataset

        return sweep_dataset(self)

    def plot(self, target=None, *, highlight: Sequence[int] = ()):
        """Frequencies (Hz) of the tracked branches against the parameter, coloured by dominant energy, veerings marked.

        ``target``: a matplotlib Axes (branches drawn there), a file path or None (returns the
        figure, as :func:`drivedyn.plot.sweep.plot_frequencies`).
        """
        from matplotlib.axes import Axes

        from ..plot.sweep import plot_frequencies

        if isinstance(target, Axes):
            return plot_frequencies(self, highlight=highlight, ax=target)
        return plot_frequencies(self, highlight=highlight, path=target, title=f"{self.system}: modes vs {self.param}")


# ------------------------------------------------------------------------------------------------
# factories and nominal values
# ------------------------------------------------------------------------------------------------
LENGTHS_SCALE = "lengths_scale"


@dataclass(frozen=True, eq=False)
class PresetFactory:
    """A picklable system factory for a preset (see :func:`preset_factory`)."""

    preset: Preset
    fixed_items: tuple[tuple[str, float], ...] = ()

    @property
    def fixed(self) -> dict[str, float]:
        return dict(self.fixed_items)

    def _key(self) -> tuple:
        return (self.preset.name, self.preset.builder, self.fixed_items)

    def __eq__(self, other) -> bool:  # equal factories share the engine's cached models
        return isinstance(other, PresetFactory) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    def __call__(self, **over: float) -> DriveSystem:
        preset = self.preset
        p = {**self.fixed, **over}
        if LENGTHS_SCALE in p:
            s = p.pop(LENGTHS_SCALE)
            if not (isinstance(s, (int, float)) and math.isfinite(s) and s > 0):
                raise InputError(LENGTHS_SCALE, s, "a finite number > 0")
            base = preset.parameters(p)
            for key in ("L1", "L2"):
                p[key] = s * base[key]
            for pos, h in (("a", "h1"), ("b", "h2")):
                if pos in base:  # mid-span disks (tip disks follow the shaft end by themselves)
                    p[pos] = s * (base[pos] + base[h] / 2) - base[h] / 2
        return preset.build(**p)


def preset_factory(preset: Preset, **fixed: float) -> PresetFactory:
    """A system factory for a preset, with ``fixed`` overrides applied at every point.

    Besides the preset's symbols (SI) and K1…K8 it accepts ``lengths_scale`` s: both shaft
    lengths become s·L and each mid-span disk keeps its centre at the same *relative* station
    (centre s·(a + h/2), thickness unchanged) — the gears stay mid-span as in Fig. 2.11.
    """
    return PresetFactory(preset, tuple(fixed.items()))


def nominal_value(system_factory: Callable[..., DriveSystem], param: str) -> float | None:
    """The parameter's value in the factory's nominal system, when it can be known.

    Works for :func:`preset_factory` factories and bound ``Preset.build`` methods (table
    symbols), and for any factory for K1…K8 (computed from the nominal system) and
    ``lengths_scale`` (1).
    """
    if param == LENGTHS_SCALE:
        return 1.0
    preset = getattr(system_factory, "preset", None) or getattr(system_factory, "__self__", None)
    fixed = getattr(system_factory, "fixed", {})
    if param in fixed:
        return float(fixed[param])
    if param in GROUPS:
        try:
            return float(dimensionless_groups(system_factory())[param])
        except (KeyError, InputError, TypeError):
            return None
    if isinstance(preset, Preset) and param in preset.table:
        return float(preset.table[param][0])
    return None


# ------------------------------------------------------------------------------------------------
# the sweep
# ------------------------------------------------------------------------------------------------
def _progress(n: int, label: str, enabled: bool):
    """A click progress bar on stderr (a no-op context when disabled)."""
    import contextlib

    import click

    if not enabled:
        return contextlib.nullcontext(None)
    return click.progressbar(length=n, label=label, file=sys.stderr, show_pos=True)


def _engine_spec(system_factory: Callable[..., DriveSystem], param: str, x: np.ndarray, basis, formulation: str) -> SystemSpec:
    """The factory as a :class:`~drivedyn.study.batch.SystemSpec` of the batch engine.

    The nominal value only serves to prove whether ``param`` enters the matrices linearly (the
    probes are taken around it); when the factory cannot name it, the middle of the range does.
    """
    nom = nominal_value(system_factory, param)
    if nom is None:
        nom = float(x[x.size // 2])
    return SystemSpec(
        preset=None, builder=system_factory, nominal_values=((param, float(nom)),), basis=basis or BasisSizes(), formulation=formulation
    )


def _chunk_size(n: int) -> int:
    # fixed by the number of points alone (never by the workers), so that every back-end solves
    # the same stacks and returns bit-identical results; big enough for the batched solve to pay
    return int(min(256, max(32, math.ceil(n / 16))))


def _evaluate_chunk(task) -> tuple[int, tuple]:
    """Modes, energies and signatures of one chunk of sweep points (module level: picklable)."""
    index, spec, param, values, count, speed = task
    res = solve_points(spec, (param,), values[:, None], count=count, speed=speed, signatures=True, threads=1)
    return index, (res.eigenvalues, res.frequencies_hz, res.energies, res.rigid_count, res.signatures)


_SHARED: dict = {}  # a forked sweep's shared result rows (backends.SharedRows) and each chunk's first row


def _evaluate_shared(task) -> tuple[int, int | tuple]:
    """A chunk in a forked worker: its result written into the shared rows, (index, points) sent
    back (the result itself if it does not fit them)."""
    index, data = _evaluate_chunk(task)
    return (index, data[0].shape[0]) if _SHARED["rows"].put(_SHARED["starts"][index], data) else (index, data)


def _map_chunks(tasks: list, backend: str, workers: int, scheduler: str | None, on_result) -> None:
    """Evaluate the chunks serially, on local processes or on Dask (results in any order)."""
    if backend == "serial" or len(tasks) <= 1:
        for t in tasks:
            on_result(_evaluate_chunk(t))
        return
    from . import backends

    if backend == "processes" and backends.forks():
        # the workers start as copies of this process, with the model warm from the first chunks,
        # and write their results into memory shared with it
        like: list = []  # the first chunk's result: the shapes of the shared rows
        rest = backends.solve_here_first(tasks, _evaluate_chunk, lambda r: (like or like.append(r), on_result(r)))
        if not rest:
            return
        starts = dict(zip([t[0] for t in rest], np.cumsum([0] + [len(t[3]) for t in rest]).tolist()))
        shared = backends.SharedRows(like[0][1], sum(len(t[3]) for t in rest))
        _SHARED.update(rows=shared, starts=starts)
        try:
            backends._run_processes(rest, workers, lambda r: on_result((r[0], shared.get(starts[r[0]], r[1])) if isinstance(r[1], int) else r),
                                    fn=_evaluate_shared)  # fmt: skip
        finally:
            _SHARED.clear()
    elif backend == "processes":
        backends._run_processes(tasks, workers, on_result, fn=_evaluate_chunk)
    else:
        backends._run_dask(tasks, workers, scheduler, on_result, fn=_evaluate_chunk)


def sweep(
    system_factory: Callable[..., DriveSystem],
    param: str,
    values: Sequence[float] | np.ndarray,
    count: int = 30,
    basis: BasisSizes | None = None,
    formulation: str = "inertial",
    speed: float = 0.0,
    progress: bool = True,
    reference: float | None = None,
    margin: int | None = None,
    max_relative_gap: float = VEERING_MAX_RELATIVE_GAP,
    min_exchange: float = VEERING_MIN_EXCHANGE,
    *,
    backend: str = "serial",
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
) -> SweepResult:
    """Modes of ``system_factory(**{param: v})`` for each v in ``values``, tracked by MAC.

    The points are evaluated by the batch engine (:func:`drivedyn.study.batch.solve_points`):
    a parameter that enters the matrices linearly (km, K1…K8, masses, …) costs one linear
    combination and one eigen-solve per point; any other (lengths, ``lengths_scale``, diameters)
    is rebuilt per value through the same interface.  Chunks of points may run on local processes
    or a Dask cluster; the chunks do not depend on the back-end, so every back-end returns the
    same numbers bit for bit.

    Parameters
    ----------
    system_factory:
        Builds the drive for one value, e.g. ``preset_factory(PRESETS["spur-ch2"])``; it must be
        picklable (module level) for ``backend="processes"`` or ``"dask"``.
    param:
        Keyword passed to the factory (a preset symbol in SI, K1…K8, ``lengths_scale``, …).
    values:
        At least two finite parameter values, in the order the sweep walks them.
    count:
        Number of modes reported per value (rigid-body mode included, as mode 1).
    margin:
        Extra modes solved and tracked above ``count`` so that branches near the top of the
        window are not lost or confused (default max(8, count // 3)).
    reference:
        Parameter value at which branches are named by their sorted rank; default the nominal
        value (:func:`nominal_value`) if inside the range, else the first value.
    max_relative_gap, min_exchange:
        Veering thresholds (see :func:`drivedyn.study.tracking.find_veerings`).
    backend, workers, scheduler, chunk:
        ``"serial"`` (default), ``"processes"`` (``workers`` local processes) or ``"dask"``
        (a ``scheduler`` address, or a local cluster of ``workers``); points per task.
    """
    from .batch import BACKENDS

    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError("count", count, "an integer >= 1")
    if not isinstance(param, str) or not param:
        raise InputError("param", param, "a parameter name (a preset symbol, K1…K8, lengths_scale, …)")
    if not callable(system_factory):
        raise InputError("system_factory", type(system_factory).__name__, "a callable building the drive for one value, e.g. a preset")
    try:
        x = np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InputError("values", values, "a list of numbers") from None
    if x.size < 2:
        raise InputError("values", list(x), "at least two values")
    if not np.all(np.isfinite(x)):
        raise InputError("values", list(x), "finite numbers")
    if backend not in BACKENDS:
        raise InputError("--backend", backend, f"one of {list(BACKENDS)}")
    if scheduler is not None:
        from .backends import _check_scheduler

        _check_scheduler(scheduler)  # one line, in seconds, before any work
        backend = "dask"
    workers = (os.cpu_count() or 1) if workers is None else workers
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("--workers", workers, "an integer >= 1")
    chunk = _chunk_size(x.size) if chunk is None else chunk
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise InputError("--chunk", chunk, "an integer >= 1")
    margin = max(8, int(count) // 3) if margin is None else int(margin)
    from ..guards import check_memory

    # kept per point and mode: frequencies, energies and fractions, and a tracking signature of
    # 3 fields × 48 stations per shaft (complex): ~6 kB for a two-shaft drive
    check_memory("values", x.size, 6e3 * x.size * (int(count) + margin), f"a sweep of {x.size} values × {int(count) + margin} modes")

    spec = _engine_spec(system_factory, param, x, basis, formulation)
    sig_basis = None  # the signatures' basis: one model's (one geometry), else physical signatures
    if is_linear(spec, param):
        pm = parametric_model(spec, (param,))
        available = pm.dof + pm.rigid_count
        sig_basis = pm.signature_basis
    else:
        d = spec.drive({param: float(x[0])})
        available = d.dof + d.red.rigid_count
    if available < count:
        raise InputError("count", count, f"<= {available} for this basis (increase the basis sizes)")
    solve = min(int(count) + margin, available)
    name = spec.build({param: float(x[0])}).name

    tasks = [(k, spec, param, x[s : s + chunk], solve, float(speed)) for k, s in enumerate(range(0, x.size, chunk))]
    parts: dict[int, tuple] = {}
    stack: list = [None]  # every point's signatures, filled as chunks arrive (not a second copy of them all)
    interrupted = False
    with _progress(x.size, f"sweep {param}", progress) as bar:

        def record(result) -> None:
            k, data = result
            s, at = data[4], k * chunk
            if stack[0] is None or (np.iscomplexobj(s) and not np.iscomplexobj(stack[0])):
                stack[0] = np.zeros((x.size,) + s.shape[1:], s.dtype) if stack[0] is None else stack[0].astype(s.dtype)
            stack[0][at : at + s.shape[0]] = s
            parts[k] = data[:4]
            if bar is not None:
                bar.update(data[0].shape[0])

        try:
            _map_chunks(tasks, backend, workers, scheduler, record)
        except KeyboardInterrupt:
            # keep the leading run of finished chunks; fewer than two points cannot be tracked
            done = 0
            while done in parts:
                done += 1
            if sum(parts[k][0].shape[0] for k in range(done)) < 2:
                raise
            interrupted = True
            parts = {k: parts[k] for k in range(done)}
    keys = sorted(parts)
    if speed > 0:  # slow modes beside fast ones at this speed: one solve of the full drive tells
        spec.drive({param: float(x[0])}).check_accuracy(float(speed))
    lam = np.concatenate([parts[k][0] for k in keys])
    hz = np.concatenate([parts[k][1] for k in keys])
    cats = list(parts[keys[0]][2])
    en = {c: np.abs(np.concatenate([parts[k][2][c] for k in keys])) for c in cats}
    rigid_count = np.concatenate([parts[k][3] for k in keys])
    sigs = stack[0][: sum(parts[k][0].shape[0] for k in keys)]
    x = x[: lam.shape[0]]
    F = np.abs(lam.imag)
    n = F.shape[1]
    raw = track(sigs, F)

    # name the branches by their sorted rank at the reference point
    if reference is None:
        nom = nominal_value(system_factory, param)
        inside = nom is not None and x.min() <= nom <= x.max()
        reference = nom if inside else float(x[0])
    jr = int(np.argmin(np.abs(x - reference)))
    rename = np.zeros(raw.max() + 1, dtype=int)
    rename[raw[jr]] = np.arange(1, n + 1)
    labels = rename[raw]

    veerings = _clean_veerings(find_veerings(x, F, labels, sigs, max_relative_gap, min_exchange), x, F, labels, count)
    fr = energy_fractions(en)
    rigid = np.arange(n)[None, :] < rigid_count[:, None]
    return SweepResult(
        param=param,
        values=x,
        frequencies=F[:, :count],
        frequencies_hz=hz[:, :count],
        labels=labels[:, :count],
        fractions={c: fr[c][:, :count] for c in cats},
        energies={c: en[c][:, :count] for c in cats},
        veerings=veerings,
        reference=float(x[jr]),
        system=name,
        rigid=rigid[:, :count],
        labels_solved=labels,
        signatures=sigs,
        signature_basis=sig_basis,
        interrupted=interrupted,
    )


def _clean_veerings(found: list[Veering], x: np.ndarray, F: np.ndarray, labels: np.ndarray, count: int) -> list[Veering]:
    """Drop spurious veerings and duplicates.

    Kept: pairs of branches inside the reported window somewhere, whose gap at least doubles
    from its minimum within the sweep (a nearly degenerate pair whose shapes rotate within the
    pair stays close throughout and shows no approach), one veering per pair and region (the
    smallest gap; shallow gap minima from round-off inside its window are the same veering).
    """
    seen = set(labels[:, :count].ravel().tolist())  # (np.unique would import numpy.ma: ~10 ms)
    order = np.argsort(labels, axis=1)
    branch_f = np.take_along_axis(F, order, axis=1)  # column m = branch m + 1
    kept: list[Veering] = []
    for v in sorted(found, key=lambda v: v.gap):
        a, b = v.branches
        if not {a, b} <= seen:
            continue
        gap = np.abs(branch_f[:, a - 1] - branch_f[:, b - 1])
        if gap.max() < 2 * v.gap:
            continue
        if any(set(k.branches) == {a, b} and k.interval[0] <= v.value <= k.interval[1] for k in kept):
            continue
        kept.append(v)
    return sorted(kept, key=lambda v: (v.value, v.branches))


# ------------------------------------------------------------------------------------------------
# command line (registered in drivedyn.cli.LAZY_COMMANDS; options and SYSTEM handling from there)
# ------------------------------------------------------------------------------------------------
def parse_values(text: str, param: str | None = None) -> np.ndarray:
    """``START:STOP:N`` (N ≥ 2 evenly spaced values, finite START < STOP) or a comma list of ≥ 2 numbers,
    optionally followed by one unit for all (``"40:60:11 mm"``), converted to the SI unit of ``param``."""
    from ..cli import parse_range
    from ..units import _split_unit

    numbers, unit = _split_unit(text)
    vals = np.asarray(parse_range(numbers, "--values", minimum=None), dtype=float)
    if unit:
        vals = vals * _unit_factor(text, unit, param)
    if vals.size < 2:
        raise InputError("--values", text, "START:STOP:N with N >= 2, or at least two comma-separated values")
    if ":" in text and not vals[0] < vals[-1]:
        raise InputError("--values", text, "START:STOP:N with START < STOP")
    return vals


def _unit_factor(text: str, unit: str, param: str | None) -> float:
    """SI value of one ``unit`` of ``param`` (its unit from the file's keys or the preset's table)."""
    from ..config import parameter_unit
    from ..units import registry

    si = parameter_unit(param or "")
    if not si:
        raise InputError("--values", text, f"numbers without a unit ({param} is dimensionless or has no known unit)")
    try:
        return float(registry().Quantity(1.0, unit.replace("·", " ")).to(si.replace("·", " ")).magnitude)
    except Exception:  # noqa: BLE001 -- pint: undefined unit or wrong dimension
        raise InputError("--values", text, f"values in a unit of {param} ({si}), e.g. '40:60:11 mm' for a length") from None


@dataclass(frozen=True)
class SetupFactory:
    """A picklable system factory for the command line: SYSTEM and options as every command reads
    them, with the swept value added as one more ``--set`` (a parts file is re-read per rebuild)."""

    system: str
    sets: tuple[str, ...] = ()
    formulation: str | None = None
    bending: int | None = None
    torsion: int | None = None
    omega: float | None = None
    rpm: float | None = None

    def setup(self, extra: tuple[str, ...] = ()):
        from ..cli import resolve_setup

        return resolve_setup(self.system, self.sets + extra, self.formulation, self.bending, self.torsion, self.omega, self.rpm)

    def __call__(self, **kw: float) -> DriveSystem:
        return self.setup(tuple(f"{k}={float(v)!r}" for k, v in kw.items())).system


def command_factory(
    system: str, sets: Sequence[str], param: str, formulation=None, bending=None, torsion=None, omega=None, rpm=None
):
    """(factory, first Setup) for the sweep command: SYSTEM and options as every drivedyn command reads them."""
    from ..cli import ALIASES, parse_sets
    from ..config import preset_overrides
    from ..presets import PRESETS

    sets = tuple(sets)
    name = ALIASES.get(system, system)
    if name in PRESETS and param != LENGTHS_SCALE and param not in PRESETS[name].symbols:
        import difflib

        hint = difflib.get_close_matches(param, PRESETS[name].symbols, n=1)
        rule = f"one of the {PRESETS[name].source} symbols, K1..K8 or lengths_scale" + (
            f" (did you mean {hint[0]!r}?)" if hint else ""
        )
        raise InputError("--param", param, rule)
    first = SetupFactory(system, sets, formulation, bending, torsion, omega, rpm)
    if name in PRESETS:
        # presets: the preset's own factory with the --set values in SI (picklable, and it names
        # the branches at the preset's nominal value)
        preset = PRESETS[name]
        return preset_factory(preset, **preset_overrides(preset, parse_sets(sets))), first.setup()
    if param == LENGTHS_SCALE:
        raise InputError("--param", param, "a key of the system file (lengths_scale works with presets only)")
    return first, first.setup()


def _make_command():
    import click

    from ..cli import STRICT_UNITS_OPTION, strict

    @click.command("sweep")
    @click.argument("system", metavar="SYSTEM")
    @click.option("--param", required=True, help="Parameter to sweep: a preset symbol (SI), K1..K8 or lengths_scale; "
                  "for a parts file a key path such as shafts[1].length.")  # fmt: skip
    @click.option(
        "--values", "values_text", required=True, metavar="START:STOP:N [UNIT]",
        help="N evenly spaced values (or a comma list), in SI or with one unit: '40:60:11 mm'."
    )
    @click.option("--count", type=click.IntRange(min=1), default=30, show_default=True, help="Modes reported per value.")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
    @click.option(
        "--plot", "plot_file", default=None, metavar="FILE", help="Write a frequency-vs-parameter figure (.png/.pdf/.svg)."
    )
    @click.option(
        "--set", "sets", multiple=True, metavar="NAME=VALUE", help="Override a symbol (SI, or with units) at every point."
    )
    @click.option("--formulation", type=click.Choice(["inertial", "dissertation"]), default=None, help="Model formulation.")
    @click.option("--bending", type=click.IntRange(1, 60), default=None, help="Bending basis functions per segment.")
    @click.option("--torsion", type=click.IntRange(1, 60), default=None, help="Torsion basis functions per segment.")
    @click.option("--omega", type=float, default=None, help="Dimensionless speed Ω of shaft 1.")
    @click.option("--rpm", type=float, default=None, help="Speed of shaft 1 in rpm (converted at the first value).")
    @click.option("--backend", type=click.Choice(["serial", "processes", "dask"]), default=None,
                  help="Where the points are solved (default: serial, or processes with --workers).")  # fmt: skip
    @click.option("--workers", type=click.IntRange(min=1), default=None, help="Local processes or Dask workers.")
    @click.option("--scheduler", default=None, metavar="ADDR", help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (implies --backend dask).")
    @click.option("--chunk", type=click.IntRange(min=1), default=None, help="Points per task (the results do not depend on it).")
    @click.option("--quiet", is_flag=True, help="No progress bar on stderr.")
    @STRICT_UNITS_OPTION
    def sweep_command(
        system, param, values_text, count, as_json, plot_file, sets, formulation, bending, torsion, omega, rpm, backend, workers,
        scheduler, chunk, quiet, strict_units
    ):  # fmt: skip
        """Follow the modes of SYSTEM (preset or TOML file) over a parameter range, by shape (MAC).

        Branches are named by their sorted rank at the nominal value of the parameter (or the
        first value when the nominal lies outside the range); veerings are listed.

        Points are solved in chunks, serially or on local processes (--workers) or Dask
        (--scheduler): the results are the same bit for bit on every back-end.  With --param
        given twice or more (a grid), --samples/--dist (a tolerance study) or --out (a resumable
        netCDF file) the sweep runs as `drivedyn study`: see `drivedyn study --help`.
        """
        from ..cli import _check_plot_path, echo_json

        values = parse_values(values_text, param)
        _check_plot_path(plot_file)
        with strict(strict_units):  # the file is read again at every value
            factory, setup = command_factory(system, sets, param, formulation, bending, torsion, omega, rpm)
            factory(**{param: float(values[0])})  # an unknown --param fails here, before the sweep
            backend = backend or ("processes" if workers is not None and workers > 1 else "serial")
            res = sweep(factory, param, values, count, setup.basis, setup.formulation, setup.speed_dimensionless, progress=not quiet,
                        backend=backend, workers=workers, scheduler=scheduler, chunk=chunk)  # fmt: skip
        res.system = setup.label
        if res.interrupted:
            click.echo(f"interrupted: keeping the {res.values.size} values finished", err=True)
        if plot_file:
            from ..plot.sweep import plot_frequencies

            plot_frequencies(res, path=plot_file, title=f"{setup.label}: modes vs {param}")
        if as_json:
            echo_json(res.to_json())
            return
        from ..config import parameter_unit

        unit = parameter_unit(param)
        unit = f" {unit}" if unit else ""
        click.echo(f"{res.system}: {count} modes over {param} = {values[0]:g} … {values[-1]:g}{unit} ({values.size} values); "
                   f"branches named by sorted rank at {param} = {res.reference:g}{unit}; natural frequencies in Hz")  # fmt: skip
        click.echo(f"{param:>12} " + " ".join(f"{'f' + str(k):>9}" for k in range(1, count + 1)))
        for j, v in enumerate(res.values):
            click.echo(f"{v:>12.6g} " + " ".join(f"{f:>9.5g}" for f in res.frequencies_hz[j]))
        click.echo("tracked branch of each sorted mode:")
        for j, v in enumerate(res.values):
            click.echo(f"{v:>12.6g} " + " ".join(f"{lab:>9d}" for lab in res.labels[j]))
        if res.veerings:
            click.echo("veerings (tracked branches):")
            for vr in res.veerings:
                lo, hi = res.exchange_interval(vr)
                click.echo(f"  {vr.branches[0]}↔{vr.branches[1]}: closest at {param} = {vr.value:g} (gap {vr.gap:.4g}, "
                           f"{100 * vr.relative_gap:.2f} %), character exchange over {lo:g} … {hi:g}")  # fmt: skip
        else:
            click.echo("no veerings found")
        if plot_file:
            click.echo(f"figure written to {plot_file}")

    return sweep_command


sweep_command = _make_command()


# ------------------------------------------------------------------------------------------------
# `drivedyn study --json / --plot`: the study's Dataset as JSON and as a figure
# ------------------------------------------------------------------------------------------------
def _study_parameters(ds) -> list[str]:
    """The study's parameter names (stored as a JSON list attribute by :mod:`drivedyn.study.store`)."""
    import json

    p = ds.attrs.get("parameters", [])
    return [str(n) for n in (json.loads(p) if isinstance(p, str) else np.atleast_1d(p))]


def study_dict(ds) -> dict:
    """The ``study --json`` object: per point its parameter values and, mode by mode (mode 1 the
    rigid-body mode), frequencies, growth rates and energy fractions; points not computed are null.

    ``ds``: the study's Dataset or a :class:`~drivedyn.study.store.MemoryStudy` (the same arrays)."""
    from .store import MemoryStudy

    if isinstance(ds, MemoryStudy):
        names, system, count = list(ds.names), ds.attrs.get("system", ""), ds.count
        done, values, var, categories = ds.completed.astype(bool), ds.values, ds.data, ds.categories
    else:
        names, system, count = _study_parameters(ds), ds.attrs.get("system", ""), int(ds.sizes["mode"])
        done = ds["completed"].values.astype(bool)
        values = np.column_stack([ds[n].values for n in names])
        var = {k: ds[k].values for k in ("frequency_hz", "frequency_dimensionless", "growth_rate_dimensionless", "energy_fraction")}
        categories = ds["category"].values

    def rows(a: np.ndarray):  # arrays as they are (orjson writes numpy; float64 prints as Python floats)
        a = np.ascontiguousarray(a, dtype=float)
        return a if done.all() else [r if ok else None for r, ok in zip(a, done)]

    fr = var["energy_fraction"]
    return {
        "system": str(system),
        "params": names,
        "values": np.ascontiguousarray(values, dtype=float),
        "modes": int(count),
        "completed": int(done.sum()),
        "frequency_hz": rows(var["frequency_hz"]),
        "frequency_dimensionless": rows(var["frequency_dimensionless"]),
        "growth_rate_dimensionless": rows(var["growth_rate_dimensionless"]),
        "energy_fractions": {str(c): rows(fr[:, :, k]) for k, c in enumerate(categories)},
    }


def plot_study(ds, path, title: str | None = None) -> None:
    """Frequencies (Hz) of every computed point against the study's first parameter: lines of the
    sorted modes for a one-parameter study, points otherwise (the other parameters vary too)."""
    from ..plot.style import figure, save

    names = _study_parameters(ds)
    x = ds[names[0]].values
    done = ds["completed"].values.astype(bool)
    f = ds["frequency_hz"].values[done]
    x = x[done]
    fig, ax = figure()
    elastic = f[:, np.nanmax(f, axis=0) > 0] if f.size else f
    if len(names) == 1:
        order = np.argsort(x, kind="stable")
        ax.plot(x[order], elastic[order], lw=1.0, color="#1f618d")
    else:
        ax.plot(np.repeat(x, elastic.shape[1]), elastic.ravel(), ".", ms=2, color="#1f618d", alpha=0.5)
        ax.text(0.01, 0.99, f"also varying: {', '.join(map(str, names[1:]))}", transform=ax.transAxes, va="top", fontsize=8)
    ax.set_xlabel(str(names[0]))
    ax.set_ylabel("natural frequency (Hz)")
    ax.set_title(title or f"{ds.attrs.get('system', '')}: modes over {names[0]}")
    save(fig, path)
