"""(d) drivedyn against ROSS (ross-rotordynamics) on one shaft with a disk.

    python benchmarks/ross_single_shaft.py

ROSS 3.x needs Python >= 3.13: this script creates a separate virtual environment
(~/.cache/drivedyn/ross-venv, from a python3.13 it finds) and installs ross-rotordynamics there
on first use; ROSS is never a dependency of drivedyn.  The system: a steel shaft on two very
stiff bearings (ROSS bearings carry translational stiffness only, so both models are pinned at
the ends: drivedyn uses flexible bearings with translational springs and no tilt spring), a disk
at 0.4 L, Euler–Bernoulli in both (ROSS with shear effects and rotary inertia switched off),
not spinning and spinning at 3000 rpm.  Lateral frequencies are compared mode by mode.
Second part: the two-shaft spur system of Chapter 2 (Table 2.3 layout, masses and inertias) with
steel shafts, km = 2e8 N/m, thin gears and stiff pinned bearings, in ROSS as two Rotors joined by
a MultiRotor gear mesh (GearElement with the base diameters 2·R1, 2·R2).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import textwrap
from pathlib import Path

import numpy as np
from _timing import best_of, machine

from drivedyn import BasisSizes, Bearing, Disk, Drive, DriveSystem, GearMesh, Shaft

VENV = Path(os.environ.get("DRIVEDYN_ROSS_VENV", Path.home() / ".cache" / "drivedyn" / "ross-venv"))
L, D, E, G, RHO = 1.0, 0.05, 211e9, 81.2e9, 7810.0
M_DISK, ID, IP, X_DISK = 10.0, 0.05, 0.1, 0.4
K_BEARING = 1e12
RPMS = (0.0, 3000.0)
MODES = 8  # lateral modes compared (4 frequencies, each in two planes at rest)

ROSS_SCRIPT = textwrap.dedent(
    """
    import json, sys, time, warnings
    warnings.filterwarnings("ignore")
    import ross as rs
    L, D, E, G, RHO, M, ID, IP, X, KB, N, rpms, modes = json.loads(sys.argv[1])
    steel = rs.Material(name="bench_steel", rho=RHO, E=E, G_s=G)
    def build():
        shaft = [rs.ShaftElement(L / N, idl=0.0, odl=D, material=steel, shear_effects=False, rotary_inertia=False, gyroscopic=False) for _ in range(N)]
        disk = [rs.DiskElement(n=round(X / L * N), m=M, Id=ID, Ip=IP)]
        brg = [rs.BearingElement(n=0, kxx=KB, cxx=0.0), rs.BearingElement(n=N, kxx=KB, cxx=0.0)]
        return rs.Rotor(shaft, disk, brg)
    out = {}
    for rpm in rpms:
        w = rpm * 3.141592653589793 / 30
        best = 1e9
        for _ in range(3):
            t = time.perf_counter(); rotor = build(); modal = rotor.run_modal(speed=w, num_modes=4 * modes); best = min(best, time.perf_counter() - t)
        out[str(rpm)] = {"wd_hz": [float(x) / (2 * 3.141592653589793) for x in modal.wd], "seconds": best}
    print(json.dumps(out))
    """
)


ROSS_GEAR_SCRIPT = textwrap.dedent(
    """
    import json, sys, time, warnings
    warnings.filterwarnings("ignore")
    import ross as rs
    E, G, RHO, d, L1, L2, a, b, g1, g2, km, KB, le = json.loads(sys.argv[1])
    steel = rs.Material(name="bench_steel_gear", rho=RHO, E=E, G_s=G)
    def shaft(length):
        n = round(length / le)
        return [rs.ShaftElement(length / n, idl=0.0, odl=d, material=steel, shear_effects=False, rotary_inertia=False, gyroscopic=False) for _ in range(n)], n
    def build():
        (s1, n1), (s2, n2) = shaft(L1), shaft(L2)
        gear1 = rs.GearElement(n=round(a / le), m=g1[0], Id=g1[1], Ip=g1[2], n_teeth=30, base_diameter=2 * g1[3], pr_angle=0.0)
        gear2 = rs.GearElement(n=round(b / le), m=g2[0], Id=g2[1], Ip=g2[2], n_teeth=37, base_diameter=2 * g2[3], pr_angle=0.0)
        r1 = rs.Rotor(s1, [gear1], [rs.BearingElement(n=0, kxx=KB, cxx=0.0), rs.BearingElement(n=n1, kxx=KB, cxx=0.0)])
        r2 = rs.Rotor(s2, [gear2], [rs.BearingElement(n=0, kxx=KB, cxx=0.0), rs.BearingElement(n=n2, kxx=KB, cxx=0.0)])
        return rs.MultiRotor(r1, r2, coupled_nodes=(round(a / le), round(b / le)), gear_mesh_stiffness=km, orientation_angle=0.0, position="above")
    best = 1e9
    for _ in range(2):
        t = time.perf_counter(); modal = build().run_modal(speed=0.0, num_modes=60); best = min(best, time.perf_counter() - t)
    print(json.dumps({"wn_hz": [float(x) / (2 * 3.141592653589793) for x in modal.wn], "seconds": best}))
    """
)
SPUR = {"E": 211e9, "G": 81.2e9, "rho": 7810.0, "d": 0.045, "L1": 0.8, "L2": 1.0, "a": 0.38, "b": 0.48, "km": 2e8}
GEAR1, GEAR2 = (3.0, 0.01687, 0.03375, 0.15), (3.75, 0.03296, 0.06592, 0.1875)  # m, Id, Ip, base radius (Table 2.3)


def spur_system() -> DriveSystem:
    s = SPUR
    brg = Bearing.flexible(K_BEARING)
    shafts = tuple(Shaft.circular(f"shaft{i}", length, s["d"], s["E"], s["G"], s["rho"], left_bearing=brg, right_bearing=brg) for i, length in ((1, s["L1"]), (2, s["L2"])))
    h = 1e-6
    disks = tuple(
        Disk(f"gear{i}", f"shaft{i}", x, h, h / 2, g[0], g[2], g[1], g[1], g[3]) for i, x, g in ((1, s["a"], GEAR1), (2, s["b"], GEAR2))
    )
    return DriveSystem("spur-pinned", shafts, disks, (GearMesh("mesh", "gear1", "gear2", s["km"]),))


def nearest_diff(f_dd: np.ndarray, f_ross: np.ndarray) -> float:
    # nearest ROSS frequency to each drivedyn one (ROSS also has axial modes, drivedyn none)
    near = np.array([f_ross[np.argmin(np.abs(f_ross - f))] for f in f_dd])
    return float(np.max(np.abs(near / f_dd - 1)))


def python313() -> str | None:
    for cand in ("python3.13", "python3.14"):
        p = shutil.which(cand)
        if p and subprocess.run([p, "--version"], check=False, capture_output=True).returncode == 0:
            return p
    for root in (Path.home() / ".pyenv" / "versions").glob("3.1[3-9]*"):
        p = root / "bin" / "python3"
        if p.exists():
            return str(p)
    return None


def ross_python() -> Path:
    py = VENV / "bin" / "python"
    if not py.exists():
        base = python313()
        if base is None:
            raise SystemExit("ROSS needs Python >= 3.13 and none was found")
        subprocess.run([base, "-m", "venv", str(VENV)], check=True)
        subprocess.run([str(py), "-m", "pip", "install", "-q", "ross-rotordynamics"], check=True)
    return py


def drivedyn_system() -> DriveSystem:
    brg = Bearing.flexible(K_BEARING)
    shaft = Shaft.circular("shaft", L, D, E, G, RHO, left_bearing=brg, right_bearing=brg)
    h = 1e-6 * L  # ROSS disks are points: a very thin rigid disk
    disk = Disk("disk", "shaft", X_DISK, h, h / 2, M_DISK, IP, ID, ID, D)
    return DriveSystem("single", (shaft,), (disk,), ())


def lateral_hz(md) -> np.ndarray:
    fr = md.energy_fractions()
    bend = sum(v for c, v in fr.items() if c.startswith(("bending", "bearing")))
    keep = (~md.rigid) & (bend > 0.99)
    return md.frequencies_hz[keep]


def main() -> None:
    print(f"machine: {machine()}")
    basis = BasisSizes(14, 8)
    system = drivedyn_system()
    sc = Drive(system, basis).scales
    out_dd = {}
    for rpm in RPMS:
        om = sc.speed_dimensionless(rpm * math.pi / 30)
        md = Drive(system, basis).modes(40, om)
        t = best_of(lambda om=om: Drive(system, basis).modes(40, om), 5)[0]
        out_dd[rpm] = (lateral_hz(md)[:MODES], t)
    py = ross_python()
    print("ROSS elements   rpm   max rel diff of the first 8 lateral frequencies   ROSS s   drivedyn s   ratio")
    for n in (20, 50):
        args = json.dumps([L, D, E, G, RHO, M_DISK, ID, IP, X_DISK, K_BEARING, n, list(RPMS), MODES])
        res = subprocess.run([str(py), "-c", ROSS_SCRIPT, args], check=False, capture_output=True, text=True)
        if res.returncode != 0:
            print(res.stderr[-2000:])
            raise SystemExit("ROSS run failed")
        data = json.loads(res.stdout.strip().splitlines()[-1])
        for rpm in RPMS:
            f_dd, t_dd = out_dd[rpm]
            diff = nearest_diff(f_dd, np.sort(np.asarray(data[str(rpm)]["wd_hz"])))
            t_r = data[str(rpm)]["seconds"]
            print(f"{n:>13} {rpm:>6.0f}   {diff:>45.1e}   {t_r:>6.3f}   {t_dd:>10.4f}   {t_r / t_dd:>5.0f}")
    print("drivedyn lateral frequencies (Hz) at rest:", np.array2string(out_dd[0.0][0], precision=4))
    print()
    spur = spur_system()
    sb = BasisSizes(14, 10)
    f_dd = Drive(spur, sb).modes(25).frequencies_hz[1:]  # the rigid-body rotation is mode 1
    t_dd = best_of(lambda: Drive(spur, sb).modes(25), 5)[0]
    print("two-shaft spur (pinned, steel): ROSS element   max rel diff of the first 24 frequencies   ROSS s   drivedyn s   ratio")
    for le in (0.02, 0.01):
        args = json.dumps([SPUR[k] for k in ("E", "G", "rho", "d", "L1", "L2", "a", "b")] + [GEAR1, GEAR2, SPUR["km"], K_BEARING, le])
        res = subprocess.run([str(py), "-c", ROSS_GEAR_SCRIPT, args], check=False, capture_output=True, text=True)
        if res.returncode != 0:
            print(res.stderr[-2000:])
            raise SystemExit("ROSS run failed")
        data = json.loads(res.stdout.strip().splitlines()[-1])
        diff = nearest_diff(f_dd, np.sort(np.asarray(data["wn_hz"])))
        print(f"{'':>31}{le:>6.2f} m   {diff:>40.1e}   {data['seconds']:>6.2f}   {t_dd:>10.4f}   {data['seconds'] / t_dd:>5.0f}")
    print("drivedyn spur frequencies (Hz):", np.array2string(f_dd[:12], precision=3))


if __name__ == "__main__":
    main()
