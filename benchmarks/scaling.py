"""Cost per point against the size of the drive: gear trains of 2…20 shafts and serpentine belt
drives of 3…12 pulleys, for a stiffness sweep point (batch engine) and a Campbell point, with the
growth exponent of a log-log fit; then throughput on 1 and 2 worker processes, measured in one run.

    OPENBLAS_NUM_THREADS=1 python benchmarks/scaling.py
    OPENBLAS_NUM_THREADS=1 python benchmarks/scaling.py --workers-only [N]    # throughput alone, N points
    OPENBLAS_NUM_THREADS=1 python benchmarks/scaling.py --trains-only         # the gear-train families alone
    OPENBLAS_NUM_THREADS=1 python benchmarks/scaling.py --serpentine-only

The drives are generic (steel shafts 0.5 m × 40 mm; gears of 3 kg at 0.3 L and 0.6 L; pulleys
of 1 kg on 80 mm overhangs around a circle); basis 8/6 per segment.  Times are CPU seconds of
this process per point (the machine may be shared; its load is printed).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import cpu, machine

import drivedyn as dd
from drivedyn.model import BeltSpan, Disk, DriveSystem, GearMesh, Shaft
from drivedyn.serpentine import Pulley, span_geometry
from drivedyn.study.batch import SystemSpec, parametric_model
from drivedyn.study.campbell import campbell

BASIS = dd.BasisSizes(8, 6)


@dataclass(frozen=True)
class GearTrain:
    """n shafts in a chain; shaft i carries the pinion meshing with shaft i+1 (picklable builder).

    ``mesh``: None — ``km`` is the stiffness of every mesh (one parameter moving n − 1 springs: a
    rank n − 1 term); an index — only that mesh takes ``km``, the others stay at 2e8 N/m (a
    rank-one term: the secular path).  ``stagger``: shaft i is (1 + stagger·i) × 0.5 m long, so
    that no two shafts share their frequencies (identical shafts give the coupled block
    eigenvalues repeated to round-off, which the secular path hands to the dense solve)."""

    n: int
    mesh: int | None = None
    stagger: float = 0.0

    def __call__(self, km: float = 2e8) -> DriveSystem:
        shafts, disks, meshes = [], [], []
        for i in range(self.n):
            shafts.append(Shaft.circular(f"s{i}", 0.5 * (1 + self.stagger * i), 0.04, 211e9, 81e9, 7850.0))
            for tag, x in (("a", 0.15), ("b", 0.30)):
                if (tag == "a" and i < self.n - 1) or (tag == "b" and i > 0):
                    disks.append(Disk(f"g{i}{tag}", f"s{i}", x, 0.02, 0.01, 3.0, 0.012, 0.006, 0.006, 0.08))
        for i in range(self.n - 1):
            k = km if self.mesh is None or i == self.mesh else 2e8
            meshes.append(GearMesh(f"m{i}", f"g{i}a", f"g{i + 1}b", k, line_angle_deg=20.0 * (i % 3)))
        return DriveSystem(f"train{self.n}", tuple(shafts), tuple(disks), tuple(meshes))


def middle_mesh(stagger: float = 0.0):
    """Builder of an n-shaft train whose middle mesh alone is swept."""
    return lambda n: GearTrain(n, (n - 1) // 2, stagger)


@dataclass(frozen=True)
class Serpentine:
    """n pulleys on overhung shafts around a circle, one belt loop (picklable builder)."""

    n: int

    def __call__(self, EA: float = 1.2e5) -> DriveSystem:
        angles = 2 * math.pi * np.arange(self.n) / self.n
        layout = [Pulley(f"p{k}", (0.25 * math.cos(a), 0.25 * math.sin(a)), 0.05, +1, 1.0, 1.2e-3, 0.08, 0.02) for k, a in enumerate(angles)]
        shafts = [Shaft.circular(p.name, p.shaft_length, p.shaft_diameter, 210e9, 81e9, 7850.0, clamped_right=False) for p in layout]
        disks = [Disk(p.name + "_pulley", p.name, p.shaft_length, 0.02, 0.01, p.mass, p.polar_inertia, p.polar_inertia / 2,
                      p.polar_inertia / 2, p.radius) for p in layout]  # fmt: skip
        spans = []
        for k, a in enumerate(layout):
            b = layout[(k + 1) % self.n]
            g = span_geometry(a, b)
            spans.append(BeltSpan(f"{a.name}-{b.name}", a.name + "_pulley", b.name + "_pulley", EA / g["length"], 20.0,
                                  counter_rotating=g["counter_rotating"], line_angle_deg=g["angle_deg"]))  # fmt: skip
        return DriveSystem(f"serpentine{self.n}", tuple(shafts), tuple(disks), tuple(spans))


def _path(pm) -> str:
    """How the moving blocks' points were solved: the secular equation (points sent on to the
    dense solve after its check in brackets), a Ritz subspace of r coordinates, or the full dense solve."""
    out = []
    for b in pm.blocks(False):
        if not b.varies:
            continue
        if b.secular.get("form") is not None:
            out.append(f"secular ({b.secular['fallback']}/{b.secular['points']} dense)")
        elif any(R is not None for R in b.ritz.values()):
            out.append(f"Ritz {max(R.V.shape[1] for R in b.ritz.values() if R is not None)}")
        else:
            out.append("dense")
    return ", ".join(out)


def family(label: str, builder, sizes, param: str, nominal: float, count: int = 20, campbell_dof: int = 450) -> None:
    """Sweep and Campbell cost per point against dof (Campbell only up to ``campbell_dof``: past it
    most speeds fail the Ritz check and are solved in full, minutes per size on this machine).
    The one-time cost (the parametric model, its decompositions and the first points) is timed
    apart and not in the cost per point."""
    print(f"\n{label}: {count} modes per point, basis {BASIS.bending}/{BASIS.torsion}")
    print(f"{'size':>5} {'dof':>6} {'blocks':>14} {'one-time s':>10} {'sweep ms/pt':>12} {'Campbell ms/pt':>15}   path of the moving block(s)")
    dofs, ts, tc = [], [], []
    for n in sizes:
        spec = SystemSpec(preset=None, builder=builder(n), nominal_values=((param, nominal),), basis=BASIS)
        pts = np.linspace(0.5 * nominal, 2 * nominal, 16)[:, None]
        c0 = time.process_time()
        pm = parametric_model(spec, (param,))
        pm.solve(pts[:2], count)
        t_once = time.process_time() - c0
        t_sweep = cpu(lambda pm=pm, p=pts: pm.solve(p, count), 2) / pts.shape[0]
        drive = pm.drive
        t_camp = float("nan")
        if drive.dof <= campbell_dof:
            speeds = np.linspace(0.0, 0.5, 32)
            t_camp = cpu(lambda d=drive, s=speeds: campbell(d, s, count), 2) / speeds.size
        sizes_b = "+".join(str(b.dof) for b in pm.blocks(False))
        print(f"{n:>5} {drive.dof:>6} {sizes_b[:14]:>14} {t_once:>10.2f} {1e3 * t_sweep:>12.3f} {1e3 * t_camp:>15.2f}   {_path(pm)}")
        dofs.append(drive.dof)
        ts.append(t_sweep)
        tc.append(t_camp)
    for what, t in (("sweep point", ts), ("Campbell point", tc)):
        ok = np.isfinite(t)
        if ok.sum() < 2:
            continue
        slope = np.polyfit(np.log(np.array(dofs)[ok]), np.log(np.array(t)[ok]), 1)[0]
        print(f"growth exponent of the {what}: cost ∝ dof^{slope:.2f} (log-log fit over {np.array(dofs)[ok][0]}…{np.array(dofs)[ok][-1]} dof)")


class _PeakChildMemory:
    """Largest resident set of any live child process (the workers), sampled every 0.1 s with psutil
    (a dependency of Dask's distributed): getrusage's children maximum would count the parent's
    pages that a freshly forked worker shares before it execs Python."""

    def __enter__(self):
        import threading

        import psutil

        self.peak, self._stop, me = 0, threading.Event(), psutil.Process()

        def sample():
            while not self._stop.wait(0.1):
                for c in me.children(recursive=True):
                    try:
                        self.peak = max(self.peak, c.memory_info().rss)
                    except psutil.Error:
                        pass

        self._thread = threading.Thread(target=sample, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()


def workers(n_points: int = 2000) -> None:
    """Throughput of one sweep on 1 and 2 worker processes and a local Dask cluster of 1 and 2
    workers, in this one run (same chunks, so the results must be identical), with the cores the
    run got (CPU of all processes over wall) and the peak resident memory of a worker."""
    import resource

    from drivedyn.study.sweep import preset_factory, sweep

    values = np.linspace(0.5e8, 2e8, n_points)
    f = preset_factory(dd.PRESETS["spur-ch2"])
    print(f"\nthroughput: spur-ch2 km sweep, {n_points} points, 30 modes (wall time: process start-up included)")
    ref = None
    for backend, w in (("serial", 1), ("processes", 1), ("processes", 2), ("dask", 1), ("dask", 2)):
        t0, c0 = time.perf_counter(), time.process_time()
        k0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        with _PeakChildMemory() as mem:
            r = sweep(f, "km", values, 30, progress=False, backend=backend, workers=w)
        wall, main_cpu = time.perf_counter() - t0, time.process_time() - c0
        k1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        kids = (k1.ru_utime + k1.ru_stime) - (k0.ru_utime + k0.ru_stime)
        same = ref is None or (np.array_equal(r.frequencies, ref.frequencies) and np.array_equal(r.labels, ref.labels))
        ref = r if ref is None else ref
        rss = f"{mem.peak / 2**20:.0f} MB" if backend != "serial" else "-"
        print(f"  {backend:>9} × {w}: {wall:6.2f} s wall, {values.size / wall:7.0f} points/s, cores used {(main_cpu + kids) / wall:4.2f}, "
              f"peak worker RSS {rss}, identical to serial: {same}")  # fmt: skip


def main() -> None:
    print(machine())
    if "--workers-only" in sys.argv:
        workers(int(sys.argv[-1]) if sys.argv[-1].isdigit() else 2000)
        return
    if "--serpentine-only" in sys.argv:
        family("serpentine belt drives (one loop around n pulleys)", Serpentine, (3, 5, 7, 9, 12), "EA", 1.2e5)
        return
    trains = (2, 3, 5, 8, 12, 16, 20)
    family("gear trains (chain of shafts, one mesh between neighbours), one km for every mesh", GearTrain, trains, "km", 2e8)
    family("gear trains, the middle mesh's km alone, identical shafts", middle_mesh(), trains, "km", 2e8, campbell_dof=0)
    family("gear trains, the middle mesh's km alone, shaft i (1 + 0.037 i) × 0.5 m", middle_mesh(0.037), trains, "km", 2e8, campbell_dof=0)
    if "--trains-only" in sys.argv:
        return
    family("serpentine belt drives (one loop around n pulleys)", Serpentine, (3, 5, 7, 9, 12), "EA", 1.2e5)
    workers()


if __name__ == "__main__":
    main()
