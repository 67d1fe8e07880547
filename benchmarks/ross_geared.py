"""drivedyn against ROSS 3.x on the two-shaft geared drive: modal solve and Campbell point at equal accuracy.

    OPENBLAS_NUM_THREADS=1 python benchmarks/ross_geared.py [--tol 1e-4]

The drive: the Chapter 2 spur layout (Table 2.3 gear masses, inertias and base radii; steel
shafts d = 45 mm, L1 = 0.8 m, L2 = 1.0 m, gears at 0.4 m and 0.5 m, km = 2e8 N/m) on stiff pinned
bearings (1e12 N/m, no tilt spring), Euler–Bernoulli shafts without shaft gyroscopics in both
codes, gears thin (drivedyn: 1e-9 m wide; ROSS gears are points).  ROSS 3.1 has a gear mesh of its
own: ``ross.GearElement`` (a DiskElement with teeth and a base diameter) on each Rotor, joined by
``ross.MultiRotor(driving, driven, coupled_nodes, gear_mesh_stiffness, orientation_angle)``, which
couples the two gear nodes by the mesh spring along the line of action (lateral and torsional
dofs) and spins the driven rotor at −N1/N2 times the driving speed (gyroscopics of the driven
rotor scaled by that ratio).  So the coupling is ROSS's own, nothing is built by hand here.
Teeth 40 : 50 = R1 : R2, so both codes spin shaft 2 at 0.8 Ω (drivedyn: R1/R2).  ROSS's bearings
also hold the shafts axially (kzz; drivedyn has no axial dof, and the axial dofs of ROSS's
Euler–Bernoulli elements are uncoupled).  ROSS is solved densely (``run_modal(sparse=False)``:
scipy's eig of the first-order matrix): its default ARPACK solve (shift σ = 1 rad/s, nearest the
zero eigenvalues of the rigid-body modes) stalls on this model — with free axial modes 24.4 s for
one modal solve at 228 dof (0.26 s with them held) and 18908 iterations at 444 dof; with them held
still iterating after 12 CPU minutes of a convergence study — and ``run_campbell``
always takes that path, so ROSS's Campbell point is timed as one dense modal solve per speed.

Steps, all in this run:

1. converged references: drivedyn at basis 24/20 and 30/26 (their difference printed), ROSS on
   element lengths 0.1/n m (n = 2, 3, 4, 6, 8, 12) with per-mode Aitken extrapolation of
   n = 3, 6, 12 (ROSS's shaft element converges like h⁴ in bending, h² in torsion: the observed
   orders are printed, and the extrapolation's error estimated against that of n = 2, 4, 8), at
   rest and at the top speed (``--save`` stores ROSS's results for tests/test_ross.py);
2. the two references compared mode by mode (first ``MODES`` elastic frequencies; nearest ROSS
   frequency to each drivedyn one: ROSS also has axial modes, which drivedyn does not model);
3. each code at its coarsest discretisation meeting ``--tol`` on those frequencies (against its
   own converged reference, at rest and at the top speed), timed in CPU seconds (best of 3; ROSS
   warmed up first, in its own interpreter; dense solve): build + modal solve, and a Campbell
   point (drivedyn ``campbell`` over ``SPEEDS`` speeds: tracking, whirl and critical speeds
   included; ROSS one dense modal solve at each of ``ROSS_SPEEDS`` speeds).

ROSS needs Python >= 3.13: its own venv at ~/.cache/drivedyn/ross-venv (ross_single_shaft.py).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _timing import cpu, machine
from ross_single_shaft import K_BEARING, ross_python

from drivedyn import BasisSizes, Bearing, Disk, Drive, DriveSystem, GearMesh, Shaft
from drivedyn.study.campbell import campbell

SPUR = {"E": 211e9, "G": 81.2e9, "rho": 7810.0, "d": 0.045, "L1": 0.8, "L2": 1.0, "a": 0.4, "b": 0.5, "km": 2e8}
GEAR1, GEAR2 = (3.0, 0.01687, 0.03375, 0.15), (3.75, 0.03296, 0.06592, 0.1875)  # m, Id, Ip, base radius (Table 2.3)
TEETH = (40, 50)  # N1 : N2 = R1 : R2
MODES = 18  # elastic frequencies compared (to 1625 Hz: ROSS's first axial mode, 2015 Hz, sits beside drivedyn's 20th)
RPM_MAX = 6000.0  # of shaft 1
SPEEDS = 25  # drivedyn's Campbell speeds
ROSS_SPEEDS = 5  # ROSS Campbell speeds 0 … RPM_MAX (each one modal solve: the same cost per speed)
LE = [0.1 / n for n in (2, 3, 4, 6, 8, 12)]  # ROSS element lengths (m): every station a node
AITKEN_N = (3, 6, 12)  # the meshes 0.1/n extrapolated
REF_BASIS = BasisSizes(30, 26)
REFERENCE = Path(__file__).resolve().parent.parent / "tests" / "data" / "ross_geared.json"

ROSS_SCRIPT = textwrap.dedent(
    """
    import json, sys, time, warnings
    warnings.filterwarnings("ignore")
    import numpy as np
    import ross as rs
    spec = json.loads(sys.argv[1])
    s, g1, g2, (t1, t2) = spec["spur"], spec["gear1"], spec["gear2"], spec["teeth"]
    steel = rs.Material(name="bench_steel_geared", rho=s["rho"], E=s["E"], G_s=s["G"])
    KB, nm = spec["kb"], spec["modes"]

    def brg(n):  # axially held too (kzz): free axial rigid-body modes stall ROSS's ARPACK at its shift (24 s instead of 0.26 s at 228 dof)
        return rs.BearingElement(n=n, kxx=KB, cxx=0.0, kzz=KB)

    def build(le):
        def shaft(length):
            n = round(length / le)
            return [rs.ShaftElement(length / n, idl=0.0, odl=s["d"], material=steel, shear_effects=False, rotary_inertia=False,
                                    gyroscopic=False) for _ in range(n)], n
        (e1, n1), (e2, n2) = shaft(s["L1"]), shaft(s["L2"])
        k1, k2 = round(s["a"] / le), round(s["b"] / le)
        gear1 = rs.GearElement(n=k1, m=g1[0], Id=g1[1], Ip=g1[2], n_teeth=t1, base_diameter=2 * g1[3], pr_angle=0.0)
        gear2 = rs.GearElement(n=k2, m=g2[0], Id=g2[1], Ip=g2[2], n_teeth=t2, base_diameter=2 * g2[3], pr_angle=0.0)
        r1 = rs.Rotor(e1, [gear1], [brg(0), brg(n1)])
        r2 = rs.Rotor(e2, [gear2], [brg(0), brg(n2)])
        return rs.MultiRotor(r1, r2, coupled_nodes=(k1, k2), gear_mesh_stiffness=s["km"], orientation_angle=0.0, position="above")

    wmax = spec["rpm_max"] * np.pi / 30
    # num_modes: ARPACK pairs around sigma; enough to hold the lowest nm elastic frequencies and the extra axial/rigid ones
    k = 2 * nm + 8
    hz = lambda m: sorted(float(x) / (2 * np.pi) for x in np.asarray(m.wd))
    out = {}
    if spec["task"] == "converge":
        for le in spec["le"]:
            mr = build(le)
            out[str(le)] = {"dof": int(mr.ndof), "rest": hz(mr.run_modal(speed=0.0, num_modes=k, sparse=False)),
                             "top": hz(mr.run_modal(speed=wmax, num_modes=k, sparse=False))}
    else:
        le = spec["le"][0]
        build(0.1).run_modal(speed=0.0, num_modes=12)  # warm-up: first-call costs are not the solve's
        best_m, best_c = 1e9, 1e9
        for _ in range(spec["repeat"]):
            t = time.process_time(); mr = build(le); modal = mr.run_modal(speed=0.0, num_modes=k, sparse=False); best_m = min(best_m, time.process_time() - t)
        speeds = np.linspace(0.0, wmax, spec["speeds"])
        # a Campbell point: one dense modal solve per speed (run_campbell always takes ARPACK, which
        # stalled on this model: see the module's docstring)
        t = time.process_time()
        camp = [mr.run_modal(speed=w, num_modes=k, sparse=False) for w in speeds]
        best_c = time.process_time() - t
        top = hz(camp[-1])
        out = {"dof": int(mr.ndof), "modal_s": best_m, "campbell_s": best_c, "rest": hz(modal), "campbell_top": top}
    print(json.dumps(out))
    """
)


def system() -> DriveSystem:
    s = SPUR
    brg = Bearing.flexible(K_BEARING)
    shafts = tuple(Shaft.circular(f"shaft{i}", length, s["d"], s["E"], s["G"], s["rho"], left_bearing=brg, right_bearing=brg)
                   for i, length in ((1, s["L1"]), (2, s["L2"])))  # fmt: skip
    # ROSS gears are points; a drivedyn disk of width h is a rigid segment of the shaft, which raised
    # the mesh- and torsion-coupled frequencies by 2.5 h/m relative (2.5e-6 at h = 1e-6 m, 2.5e-7 at
    # 1e-7: linear in h, measured), so h is taken small enough not to show: 1e-9 m
    h = 1e-9
    disks = tuple(Disk(f"gear{i}", f"shaft{i}", x, h, h / 2, g[0], g[2], g[1], g[1], g[3]) for i, x, g in ((1, s["a"], GEAR1), (2, s["b"], GEAR2)))
    return DriveSystem("spur-pinned", shafts, disks, (GearMesh("mesh", "gear1", "gear2", s["km"]),))


def dd_hz(drive: Drive, rpm: float, n: int = MODES) -> np.ndarray:
    md = drive.modes(n + drive.red.rigid_count, rpm=rpm)
    return md.frequencies_hz[~md.rigid][:n]


def ross(spec: dict) -> dict:
    res = subprocess.run([str(ross_python()), "-c", ROSS_SCRIPT, json.dumps(spec)], check=False, capture_output=True, text=True)
    if res.returncode != 0:
        raise SystemExit("ROSS run failed:\n" + res.stderr[-3000:])
    return json.loads(res.stdout.strip().splitlines()[-1])


def nearest(f_dd: np.ndarray, f_ross) -> tuple[np.ndarray, np.ndarray]:
    """The ROSS frequency nearest each drivedyn one and the relative differences (ROSS has axial modes too)."""
    r = np.asarray(f_ross)
    near = np.array([r[np.argmin(np.abs(r - f))] for f in f_dd])
    return near, near / f_dd - 1


def aitken(f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-mode extrapolation of three meshes h, h/2, h/4 (rows) and the observed order."""
    d1, d2 = f[1] - f[0], f[2] - f[1]
    order = np.log2(np.abs(d1 / d2))
    return f[2] - d2**2 / (d2 - d1), order


def spec(task: str, le: list[float], repeat: int = 3) -> dict:
    return {"task": task, "spur": SPUR, "gear1": GEAR1, "gear2": GEAR2, "teeth": TEETH, "kb": K_BEARING, "modes": MODES,
            "rpm_max": RPM_MAX, "speeds": ROSS_SPEEDS, "le": le, "repeat": repeat}  # fmt: skip


def ross_references(conv: dict, ref: dict) -> dict:
    """ROSS's converged frequencies per speed (Aitken over element lengths 0.1/3, 0.1/6, 0.1/12 m),
    the observed orders, the frequencies on every mesh (the root nearest drivedyn's reference)
    and an error estimate of the extrapolation (against the Aitken value of 0.05, 0.025, 0.0125 m)."""
    out = {}
    for key, rpm in (("rest", 0.0), ("top", RPM_MAX)):
        f = np.array([nearest(ref[rpm], conv[str(le)][key])[0] for le in LE])
        fine = [LE.index(0.1 / n) for n in AITKEN_N]
        x, order = aitken(f[fine])
        x_coarse, _ = aitken(f[[LE.index(0.1 / n) for n in (2, 4, 8)]])
        out[rpm] = {"hz": x, "order": order, "meshes": f, "estimate": np.abs(x_coarse / x - 1)}
    return out


def drivedyn_references(basis: BasisSizes = REF_BASIS) -> dict:
    d = Drive(system(), basis)
    return {rpm: dd_hz(d, rpm) for rpm in (0.0, RPM_MAX)}


def main() -> None:
    tol = float(sys.argv[sys.argv.index("--tol") + 1]) if "--tol" in sys.argv else 1e-4
    print(machine())
    sysm = system()
    # 1. converged references
    ref = drivedyn_references()
    ref24 = drivedyn_references(BasisSizes(24, 20))
    d24 = max(np.max(np.abs(ref24[rpm] / ref[rpm] - 1)) for rpm in ref)
    print(f"drivedyn reference: basis {REF_BASIS.bending}/{REF_BASIS.torsion} ({Drive(sysm, REF_BASIS).dof} dof); basis 24/20 differs by {d24:.1e} "
          f"(first {MODES} elastic, 0 and {RPM_MAX:g} rpm)")  # fmt: skip
    conv = ross(spec("converge", LE))
    if "--save" in sys.argv:  # the ROSS side of tests/test_ross.py::test_geared_converged_against_stored_ross
        version = subprocess.run([str(ross_python()), "-c", "import ross; print(ross.__version__)"], check=True, capture_output=True,
                                 text=True).stdout.strip().splitlines()[-1]  # fmt: skip
        tmp = REFERENCE.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps({"ross_version": version, "spec": spec("converge", LE), "ross": conv}))
        tmp.replace(REFERENCE)
        print(f"ROSS {version} results written to {REFERENCE}")
    rr = ross_references(conv, ref)
    worst = 0.0
    for rpm, r in rr.items():
        x = r["hz"]
        print(f"ROSS at {rpm:g} rpm, element length (m) / dof / max rel. difference to the extrapolation:")
        for le, row in zip(LE, r["meshes"], strict=True):
            print(f"  {le:>8.5f} {conv[str(le)]['dof']:>6} {np.max(np.abs(row / x - 1)):>10.1e}")
        print(f"  observed orders (0.1/3, 0.1/6, 0.1/12 m): {np.array2string(r['order'], precision=2, max_line_width=120)}")
        print(f"  extrapolation error estimate (against the coarser three meshes): max {r['estimate'].max():.1e}")
        diff = x / ref[rpm] - 1
        worst = max(worst, float(np.max(np.abs(diff))))
        print(f"  drivedyn (basis {REF_BASIS.bending}/{REF_BASIS.torsion}) against ROSS extrapolated, first {MODES} elastic frequencies:")
        for fd, fr, e in zip(ref[rpm], x, diff, strict=True):
            print(f"    {fd:>14.6f} Hz {fr:>14.6f} Hz {e:>10.1e}")
    print(f"largest difference of the two converged models: {worst:.1e}")
    # 2. each code at its coarsest discretisation meeting tol against its own reference
    basis = None
    for b in range(6, 31):
        cand = BasisSizes(b, max(4, b - 4))
        d = Drive(sysm, cand)
        err = max(np.max(np.abs(dd_hz(d, rpm) / ref[rpm] - 1)) for rpm in ref)
        if err <= tol:
            basis, err_dd = cand, err
            break
    le_ok = None
    for i, le in enumerate(LE):
        err = max(np.max(np.abs(r["meshes"][i] / r["hz"] - 1)) for r in rr.values())
        if err <= tol:
            le_ok, err_r = le, err
            break
    if basis is None or le_ok is None:
        raise SystemExit(f"tolerance {tol:g} not met (drivedyn basis ≤ 30: {basis}, ROSS element ≥ {LE[-1]} m: {le_ok})")
    timing = ross(spec("time", [le_ok]))
    nd = MODES + 1
    drive = Drive(sysm, basis)
    wmax = float(drive.scales.speed_dimensionless(RPM_MAX * math.pi / 30))
    speeds = np.linspace(0.0, wmax, SPEEDS)
    t_modal = cpu(lambda: Drive(sysm, basis).modes(nd), 5)
    camp = campbell(drive, speeds, nd)
    t_camp = cpu(lambda: campbell(drive, speeds, nd), 3)
    top = camp.frequencies_hz[-1][~camp.rigid]
    chk_dd = np.max(np.abs(top[:MODES] / ref[RPM_MAX] - 1))
    chk_r = np.max(np.abs(nearest(ref[RPM_MAX], timing["campbell_top"])[0] / rr[RPM_MAX]["hz"] - 1))
    print(f"\nequal accuracy {tol:g} on the first {MODES} elastic frequencies at 0 and {RPM_MAX:g} rpm:")
    print(f"  drivedyn basis {basis.bending}/{basis.torsion} ({drive.dof} dof): {err_dd:.1e}; ROSS element {le_ok:g} m ({timing['dof']} dof): {err_r:.1e}")
    print(f"  Campbell top speed against the references: drivedyn {chk_dd:.1e}, ROSS {chk_r:.1e}")
    print(f"  build + modal solve: ROSS {1e3 * timing['modal_s']:.1f} ms, drivedyn {1e3 * t_modal:.2f} ms: {timing['modal_s'] / t_modal:.0f}x")
    tr, td = timing["campbell_s"] / ROSS_SPEEDS, t_camp / SPEEDS
    print(f"  Campbell point (0…{RPM_MAX:g} rpm; ROSS {ROSS_SPEEDS} speeds, drivedyn {SPEEDS}): ROSS {1e3 * tr:.0f} ms, drivedyn {1e3 * td:.2f} ms: "
          f"{tr / td:.0f}x per Campbell point")  # fmt: skip


if __name__ == "__main__":
    main()
