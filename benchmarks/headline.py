"""Headline timings, side by side in one run, as ratios: per study kind the time per point
against (a) the bare LAPACK eigen-solve of the same reduced matrices (the floor of the method),
(b) a well-written sparse FE solve at equal accuracy and (c) ROSS 3.x at equal accuracy.

    OPENBLAS_NUM_THREADS=1 python benchmarks/headline.py            # add --no-ross to skip ROSS

Study kinds:

* the commands a user runs, timed as processes (start-up, imports, model build and the --json
  output included; wall time and CPU time of every process, workers included):
  `drivedyn sweep spur-ch2 --param km --values 0.5e8:2e8:1000 --json`, the same with
  `--workers 2` (its output compared byte for byte with the serial one), `drivedyn study` over
  the same points (serial and 2 workers) and `drivedyn campbell` of spur-ch2 and helical-ch3
  over 1000 speeds (serial and 2 workers);
* in process: the same km sweep (1000 values, 30 modes, tracking, veering, energies and
  signatures included) at the default basis and at the FE's accuracy; `run_study` of spur-ch2
  over a km × K8 grid (serial back-end, netCDF writes); `campbell` of helical-ch3 (inertial, 200
  speeds, 20 modes, critical speeds, whirl, tracking and veering included) and of the single
  spinning shaft of the ROSS comparison at the smallest basis meeting 1e-4.
* damped Campbell point: `campbell` of the serpentine preset (tensioner arm damper) and of the
  fluid-film gear pair (bearing tables against speed), 50 speeds, 20 modes; floor: one dggev
  (eigenvalues and right vectors) of the full reduced first-order pencil, and beside it the dggev
  of the Ritz subspace the engine solves.

Floors: for a sweep or study point, one LAPACK dsygvd per invariant block (the matrices the
engine solves, built before the clock starts); for a Campbell point, one zheevr for the wanted
modes of the Hermitian first-order form of the drive's reduced matrices (full size, no Ritz
projection: the Ritz subspace is part of the engine, so a Campbell point may beat this floor).
FE: tests/fe_reference.py at the accuracy of drivedyn's default basis on the first 30 modes of
spur-ch2 (sparse shift-invert Lanczos, matrices reused: one solve per point), timed in this run.
In-process times are CPU seconds of this process (the machine is shared; wall time includes
waits); command rows show both.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla

sys.path.insert(0, str(Path(__file__).parent))
from _timing import best_of, cpu, load_fe, machine

import drivedyn as dd
from drivedyn.study.backends import run_study
from drivedyn.study.batch import ParametricModel, SystemSpec, blas_threads
from drivedyn.study.campbell import campbell
from drivedyn.study.sweep import preset_factory, sweep

HERE = Path(__file__).resolve().parent
SPUR = dd.PRESETS["spur-ch2"]


def sweep_floor(spec: SystemSpec, values: np.ndarray, count: int) -> float:
    """Per point: one dsygvd per invariant block on the engine's own matrices at those points."""
    pm = ParametricModel(spec, ("km",))
    coef = pm.coefficients(values[:, None])
    mats = [(pm.mass(b, coef), pm.stiffness(b, coef)) for b in pm.blocks(False)]
    sygvd = sla.get_lapack_funcs("sygvd", (mats[0][0][0],))

    def run():
        for M, K in mats:
            for i in range(values.size):
                sygvd(M[i], K[i], jobz="V")

    with blas_threads(1):
        return cpu(run) / values.size


def hermitian_floor(drive: dd.Drive, speeds: np.ndarray, n_el: int) -> float:
    """Per speed: zheevr for the wanted modes of the Hermitian first-order form (K − Ω²Kc > 0)."""
    m = drive.dof
    LM = np.linalg.cholesky(drive.M)
    LMi = sla.solve_triangular(LM, np.eye(m), lower=True)
    Hs = []
    for w in speeds:
        LK = np.linalg.cholesky(drive.K - w**2 * drive.Kc)
        N = LMi @ LK
        H = np.zeros((2 * m, 2 * m), dtype=complex)
        H[:m, m:], H[m:, :m], H[m:, m:] = -1j * N.T, 1j * N, 1j * w * (LMi @ drive.G @ LMi.T)
        Hs.append(H)

    def run():
        for H in Hs:
            sla.eigh(H, subset_by_index=(m, m + n_el - 1), driver="evr", check_finite=False)

    with blas_threads(1):
        return cpu(run) / speeds.size


def damped_floor(M: np.ndarray, D: np.ndarray, K: np.ndarray) -> float:
    """One LAPACK dggev (eigenvalues and right eigenvectors) of the first-order pencil of these
    matrices, λ·diag(K, M) + [[0, −K], [K, D]]: the pencil a damped solve needs (M never inverted)."""
    m = M.shape[0]
    z = np.zeros((m, m))
    a, b = np.block([[K, z], [z, M]]), np.block([[z, -K], [K, D]])
    with blas_threads(1):
        return cpu(lambda: sla.eig(-b, a, check_finite=False), 1)


def damped_campbell_rows() -> list[tuple[str, float, float, float]]:
    """Damped Campbell points (serpentine preset: tensioner arm damper; the fluid-film gear pair:
    bearing tables against speed) against dggev on the drive's full reduced matrices at one speed
    (the floor of the issue) and on the Ritz subspace the engine solves (its own inner solve)."""
    from drivedyn.study.batch import SpinSolver, _spin_matrices
    from drivedyn.study.campbell import speeds_from_rpm

    rows = []
    for label, system, top in (("serpentine (arm damper)", "serpentine", 3000.0),
                               ("fluid-film gear pair (bearing tables)", HERE.parent / "examples" / "gear-pair-fluid-film.toml", 6000.0)):  # fmt: skip
        drive = dd.Drive(system)
        speeds = speeds_from_rpm(drive, np.linspace(0.0, top, 50))
        campbell(drive, speeds[:3], 20)  # warm
        with blas_threads(1):
            t = cpu(lambda d=drive, s=speeds: campbell(d, s, 20), 1) / speeds.size
        w = float(speeds[-1])
        floor = damped_floor(drive.M, drive.damping_at(w), drive.stiffness_at(w))
        sub = SpinSolver(drive, 20 - drive.red.rigid_count, 1e-8, False).sub
        Kw, Dw = _spin_matrices(sub, speeds[-1:])
        inner = damped_floor(sub.M, Dw[0], Kw[0])
        rows.append((f"damped Campbell, {label}, {drive.dof} dof", t, floor, inner, sub.size))
    return rows


def fe_equal_accuracy(count: int, tol: float):
    """(FE per-point solve: CPU s, wall s; FE dof, FE error, drivedyn basis meeting tol, its error) for spur-ch2."""
    fe = load_fe()
    system = dd.spur_pair_ch2()
    ref = dd.Drive(system, dd.BasisSizes(30, 26)).modes(count).frequencies_dimensionless

    def rel(w):
        return float(np.max(np.abs(w[1:] / ref[1:] - 1)))

    for b, t in [(8, 6), (9, 7), (10, 8), (10, 9), (11, 9), (12, 10), (14, 12)]:
        e_dd = rel(dd.Drive(system, dd.BasisSizes(b, t)).modes(count).frequencies_dimensionless)
        if e_dd <= tol:
            break
    rs = fe.from_drive_system(system)
    for density in (20, 30, 45, 60, 90, 120, 180, 240, 360):
        model = fe.FEModel(rs, float(density), 1)
        w, _ = fe.static_modes(model, count, vectors=False)
        if rel(w) <= tol:
            break
    t_fe = cpu(lambda: fe.static_modes(model, count, vectors=True))
    t_fe_wall = best_of(lambda: fe.static_modes(model, count, vectors=True), 3)[0]
    return t_fe, t_fe_wall, model.n, rel(w), dd.BasisSizes(b, t), e_dd


def cli(args: list[str]) -> tuple[float, float, str]:
    """(wall s, CPU s of the process and its children: workers too, stdout) of one `drivedyn ... --json --quiet`."""
    args = [sys.executable, "-c", "from drivedyn.cli import main; main()", *args, "--json", "--quiet"]
    # as a user's shell runs it: bytecode cached (PYTHONDONTWRITEBYTECODE would recompile every
    # module of drivedyn in every process, ~0.2 s), BLAS single-threaded as the CLI sets it anyway
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"} | {"OPENBLAS_NUM_THREADS": "1"}
    r0, t0 = os.times(), time.perf_counter()
    out = subprocess.run(args, check=True, capture_output=True, text=True, env=env).stdout
    wall, r1 = time.perf_counter() - t0, os.times()
    return wall, (r1.children_user + r1.children_system) - (r0.children_user + r0.children_system), out


def secular_rows(t_fe: float, t_fe_wall: float, n: int = 1000) -> list[str]:
    """The rank-one (secular-equation) path of the batch engine against the dense path it replaces,
    side by side: spur-ch2 km over the command line's range, 40 modes (30 + the sweep's margin)
    with energies and signatures, per point; and the sweep command itself with the path off."""
    values = np.linspace(0.5e8, 2e8, n)[:, None]
    spec = SystemSpec.of("spur-ch2")
    models = {}
    for label, on in (("secular", True), ("dense", False)):
        pm = ParametricModel(spec, ("km",))
        pm.use_secular = on
        models[label] = pm
    t = {}
    with blas_threads(1):
        for label, pm in models.items():
            pm.solve(values[:64], 40, signatures=True)  # nominal decomposition / Ritz subspace built
            t[label] = cpu(lambda pm=pm: pm.solve(values, 40, signatures=True, batch=63), 3) / n
        t["eigenvalues only"] = cpu(lambda: models["secular"].solve(values, 40, energies=False, batch=63), 3) / n
    fb = next(b.secular for b in models["secular"].blocks(False) if b.secular.get("form") is not None)
    floor = sweep_floor(spec, values[:, 0], 40)
    off = "import drivedyn.study.batch as b; b.ParametricModel.use_secular = False; "
    args = ["sweep", "spur-ch2", "--param", "km", "--values", f"0.5e8:2e8:{n}"]
    on_w, on_c, on_out = cli(args)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"} | {"OPENBLAS_NUM_THREADS": "1"}
    r0, t0 = os.times(), time.perf_counter()
    off_out = subprocess.run([sys.executable, "-c", off + "from drivedyn.cli import main; main()", *args, "--json", "--quiet"],
                             check=True, capture_output=True, text=True, env=env).stdout  # fmt: skip
    off_w, r1 = time.perf_counter() - t0, os.times()
    off_c = (r1.children_user + r1.children_system) - (r0.children_user + r0.children_system)
    rows = [f"{'rank-one blocks (spur-ch2 km 0.5e8…2e8, 40 modes, CPU)':<58} {'ms/point':>10} {'floor ms':>10} {'/ floor':>9} {'FE / this':>10}"]
    for label in ("secular", "eigenvalues only", "dense"):
        name = {"secular": "secular path (energies, signatures)", "eigenvalues only": "secular path, eigenvalues only",
                "dense": "dense path it replaces (Ritz dsygvd + checks)"}[label]  # fmt: skip
        rows.append(f"{name:<58} {1e3 * t[label]:>10.3f} {1e3 * floor:>10.3f} {t[label] / floor:>9.2f} {t_fe / t[label]:>10.0f}")
    rows.append(f"  secular points solved densely after their check: {fb['fallback']} of {fb['points']}")
    rows.append(f"`drivedyn sweep spur-ch2 --param km --values 0.5e8:2e8:{n} --json`: secular {1e3 * on_w / n:.3f} ms wall, "
                f"{1e3 * on_c / n:.3f} ms CPU per point; with the path off {1e3 * off_w / n:.3f} ms wall, {1e3 * off_c / n:.3f} ms CPU "
                f"(FE / this: {t_fe_wall / on_w * n:.1f} wall, {t_fe / on_c * n:.1f} CPU)")  # fmt: skip
    fa, fb = ([[m["frequency_hz"] for m in pt] for pt in json.loads(o)["modes"]] for o in (on_out, off_out))
    fa, fb = np.array(fa), np.array(fb)
    diff = np.max(np.abs(fa[:, 1:] - fb[:, 1:]) / fb[:, 1:])
    rows.append(f"  its frequencies against the dense path's: max relative difference {diff:.1e}")
    return rows


def ross_rows(skip: bool) -> list[str]:
    """ROSS 3.x against drivedyn on the single spinning shaft of benchmarks/ross_single_shaft.py:
    modal solve and a 200-speed Campbell diagram, each at the coarsest model meeting 1e-4 on the
    first 10 lateral frequencies (references: drivedyn at basis 30 and ROSS at 100 elements)."""
    if skip:
        return ["ROSS: skipped (--no-ross)"]
    import ross_single_shaft as rss

    try:
        py = rss.ross_python()
    except SystemExit as e:
        return [f"ROSS: not available ({e})"]
    system = rss.drivedyn_system()
    rpm_max, n_speeds, modes = 6000.0, 200, 10
    ref_drive = dd.Drive(system, dd.BasisSizes(30, 10))
    wmax = float(ref_drive.scales.speed_dimensionless(rpm_max * math.pi / 30))
    speeds = np.linspace(0.0, wmax, n_speeds)

    def lateral(md, k=modes):
        return rss.lateral_hz(md)[:k]

    ref_rest = lateral(ref_drive.modes(40))
    script = r"""
import json, sys, time, warnings
warnings.filterwarnings("ignore")
import numpy as np
import ross as rs
L, D, E, G, RHO, M, ID, IP, X, KB, N, rpm_max, n_speeds, modes = json.loads(sys.argv[1])
steel = rs.Material(name="bench_steel_h", rho=RHO, E=E, G_s=G)
def build():
    shaft = [rs.ShaftElement(L / N, idl=0.0, odl=D, material=steel, shear_effects=False, rotary_inertia=False, gyroscopic=False) for _ in range(N)]
    disk = [rs.DiskElement(n=round(X / L * N), m=M, Id=ID, Ip=IP)]
    brg = [rs.BearingElement(n=0, kxx=KB, cxx=0.0), rs.BearingElement(n=N, kxx=KB, cxx=0.0)]
    return rs.Rotor(shaft, disk, brg)
t = time.process_time(); rotor = build(); modal = rotor.run_modal(speed=0.0, num_modes=4 * modes); t_modal = time.process_time() - t
speeds = np.linspace(0.0, rpm_max * np.pi / 30, n_speeds)
t = time.process_time(); camp = rotor.run_campbell(speeds, frequencies=2 * modes); t_camp = time.process_time() - t
print(json.dumps({"wd_hz": [float(x) / (2 * np.pi) for x in modal.wd], "modal_s": t_modal, "campbell_s": t_camp,
                  "campbell_top_hz": [float(x) / (2 * np.pi) for x in np.asarray(camp.wd)[-1]]}))
"""
    rows, found = [], None
    for n in (10, 14, 21, 30, 50):
        args = json.dumps([rss.L, rss.D, rss.E, rss.G, rss.RHO, rss.M_DISK, rss.ID, rss.IP, rss.X_DISK, rss.K_BEARING, n, rpm_max, n_speeds, modes])
        res = subprocess.run([str(py), "-c", script, args], check=False, capture_output=True, text=True)
        if res.returncode != 0:
            return [f"ROSS run failed: {res.stderr.strip().splitlines()[-1] if res.stderr.strip() else res.returncode}"]
        data = json.loads(res.stdout.strip().splitlines()[-1])
        diff = rss.nearest_diff(ref_rest, np.sort(np.asarray(data["wd_hz"])))
        if diff <= 1e-4:
            found = (n, diff, data)
            break
    if found is None:
        return ["ROSS: 50 elements do not meet 1e-4"]
    n, diff_r, data = found
    for b in (8, 9, 10, 12, 14, 18):
        basis = dd.BasisSizes(b, 6)
        d = dd.Drive(system, basis)
        n_modes = min(40, d.dof + d.red.rigid_count)
        got = lateral(d.modes(n_modes))
        if got.size < modes:
            continue
        diff_d = float(np.max(np.abs(got / ref_rest - 1)))
        if diff_d <= 1e-4:
            break
    t_modal = cpu(lambda: dd.Drive(system, basis).modes(n_modes), 5)
    drive = dd.Drive(system, basis)
    t_camp = cpu(lambda: campbell(drive, speeds, 2 * modes + 1), 3)
    rows.append(f"single spinning shaft + disk, first {modes} lateral frequencies within 1e-4 (ROSS {n} elements: {diff_r:.1e}; drivedyn basis {basis.bending}: {diff_d:.1e})")
    rows.append(f"  build + modal solve: ROSS {1e3 * data['modal_s']:.1f} ms, drivedyn {1e3 * t_modal:.2f} ms: {data['modal_s'] / t_modal:.0f}x")
    rows.append(f"  {n_speeds}-speed Campbell (0…{rpm_max:.0f} rpm): ROSS {data['campbell_s']:.2f} s, drivedyn {t_camp:.3f} s: "
                f"{data['campbell_s'] / t_camp:.0f}x per Campbell point")  # fmt: skip
    return rows


def main() -> None:
    skip_ross = "--no-ross" in sys.argv
    print(machine())
    print("per point; ratios side by side from this one run\n")
    count, n = 30, 1000
    km = f"0.5e8:2e8:{n}"
    values = np.linspace(0.5e8, 2e8, n)
    t_fe, t_fe_wall, fe_n, fe_err, eq_basis, eq_err = fe_equal_accuracy(count, 1e-6)
    default_floor = sweep_floor(SystemSpec.of("spur-ch2"), values, count + max(8, count // 3))

    # -- the commands, as a user runs them (process start, imports, model build, JSON) -------------
    commands = [
        ("sweep", ["sweep", "spur-ch2", "--param", "km", "--values", km], n, default_floor),
        ("study", ["study", "spur-ch2", "--param", "km", "--values", km, "--backend", "serial"], n, default_floor),
        ("campbell spur-ch2", ["campbell", "spur-ch2", "--speeds", f"0:2:{n}"], n, None),
        ("campbell helical-ch3", ["campbell", "helical-ch3", "--speeds", f"0:2:{n}", "--count", "20"], n, None),
    ]
    cmd_rows, same = [], {}
    cli(["campbell", "helical-ch3", "--speeds", "0:2:3", "--count", "20"])  # writes the bytecode caches
    for label, args, m, floor in commands:
        serial = cli(args)
        two = cli([*args, "--workers", "2", *(["--backend", "processes"] if args[0] == "study" else [])])
        same[label] = serial[2] == two[2]
        cmd_rows.append((f"`drivedyn {label} …:{m} --json`", serial[0] / m, serial[1] / m, floor))
        cmd_rows.append((f"`drivedyn {label} … --workers 2 --json`", two[0] / m, two[1] / m, floor))

    # -- in process --------------------------------------------------------------------------------
    rows = []
    for label, basis in (("default basis 18/14", dd.BasisSizes()), (f"basis {eq_basis.bending}/{eq_basis.torsion} (1e-6, = FE)", eq_basis)):
        spec = SystemSpec.of("spur-ch2", basis=basis)
        sweep(preset_factory(SPUR), "km", values[:40], count, basis=basis, progress=False)  # warm the caches
        t = cpu(lambda b=basis: sweep(preset_factory(SPUR), "km", values, count, basis=b, progress=False), 2) / n
        floor = default_floor if label.startswith("default") else sweep_floor(spec, values, count + max(8, count // 3))
        rows.append((f"sweep km, {label}", t, floor, t_fe))
    spec = SystemSpec.of("spur-ch2")
    grid = np.array([[k, k8] for k in np.linspace(0.5e8, 2e8, 32) for k8 in np.linspace(0.8, 1.8, 32)])
    with tempfile.TemporaryDirectory() as tmp:
        run_study(spec, ("km", "K8"), grid[:64], Path(tmp) / "w.nc", count, backend="serial", progress=False)
        t_study = cpu(lambda: run_study(spec, ("km", "K8"), grid, Path(tmp) / "s.nc", count, backend="serial", progress=False,
                                        resume=False), 1) / grid.shape[0]  # fmt: skip
    pm2 = ParametricModel(spec, ("km", "K8"))
    coef = pm2.coefficients(grid)
    mats = [(pm2.mass(b, coef), pm2.stiffness(b, coef)) for b in pm2.blocks(False)]
    sygvd = sla.get_lapack_funcs("sygvd", (mats[0][0][0],))
    with blas_threads(1):
        floor2 = cpu(lambda: [sygvd(M[i], K[i], jobz="V") for M, K in mats for i in range(grid.shape[0])]) / grid.shape[0]
    rows.append(("study km × K8 (1024 points, serial, netCDF)", t_study, floor2, t_fe))
    helical = dd.Drive(dd.helical_pair_ch3())
    speeds = np.linspace(0.0, 2.0, 200)
    campbell(helical, speeds[:20], 20)
    t_camp = cpu(lambda: campbell(helical, speeds, 20), 3) / speeds.size
    floor3 = hermitian_floor(helical, speeds, 20 - helical.red.rigid_count)
    rows.append(("Campbell point, helical-ch3 inertial, 20 modes", t_camp, floor3, t_fe))
    spur = dd.Drive(dd.spur_pair_ch2())
    spur_floor = hermitian_floor(spur, np.linspace(0.0, 2.0, 1000)[::5], 20 - spur.red.rigid_count)  # campbell default: 20 modes
    heli_floor = hermitian_floor(helical, np.linspace(0.0, 2.0, 1000)[::5], 20 - helical.red.rigid_count)
    cmd_rows = [(lab, w, c, floor if floor is not None else (spur_floor if "spur" in lab else heli_floor)) for lab, w, c, floor in cmd_rows]

    print(f"FE reference (tests/fe_reference.py, sparse shift-invert Lanczos, matrices reused): {fe_n} dof, "
          f"{1e3 * t_fe:.2f} ms CPU ({1e3 * t_fe_wall:.2f} ms wall) per point at max rel error {fe_err:.1e} (30 modes); drivedyn basis "
          f"{eq_basis.bending}/{eq_basis.torsion}: {eq_err:.1e}\n")  # fmt: skip
    print(f"{'command (1000 points; whole process)':<58} {'wall ms/pt':>10} {'cpu ms/pt':>10} {'cpu/floor':>9} {'FE/wall':>8} {'FE/cpu':>7}")
    for label, w, c, floor in cmd_rows:
        print(f"{label:<58} {1e3 * w:>10.3f} {1e3 * c:>10.3f} {c / floor:>9.2f} {t_fe_wall / w:>8.1f} {t_fe / c:>7.1f}")
    for label, ok in same.items():
        print(f"`{label} --workers 2 --json` output identical to serial: {ok}")
    print(f"\n{'in process (CPU)':<58} {'ms/point':>10} {'floor ms':>10} {'/ floor':>9} {'FE / this':>10}")
    for label, t, floor, fe in rows:
        print(f"{label:<58} {1e3 * t:>10.3f} {1e3 * floor:>10.3f} {t / floor:>9.2f} {fe / t:>10.0f}")
    # -- damped Campbell point (50 speeds, 20 modes; floor: dggev of the full reduced pencil) ----------
    damped = damped_campbell_rows()
    for label, t, floor, inner, size in damped:
        print(f"{label:<58} {1e3 * t:>10.3f} {1e3 * floor:>10.3f} {t / floor:>9.2f} {'':>10}")
    for label, t, floor, inner, size in damped:
        print(f"  {label}: dggev on its {size}-coordinate Ritz subspace {1e3 * inner:.2f} ms, a Campbell point {t / inner:.2f}x that")
    print()
    for line in secular_rows(t_fe, t_fe_wall):
        print(line)
    print()
    for line in ross_rows(skip_ross):
        print(line)


if __name__ == "__main__":
    main()
