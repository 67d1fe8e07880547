"""(d) drivedyn against ROSS (ross-rotordynamics) on one shaft with a disk.

    python benchmarks/ross_single_shaft.py

ROSS 3.x needs Python >= 3.13: this script creates a separate virtual environment
(~/.cache/drivedyn/ross-venv, from a python3.13 it finds) and installs ross-rotordynamics there
on first use; ROSS is never a dependency of drivedyn.  The system: a steel shaft on two very
stiff bearings (ROSS bearings carry translational stiffness only, so both models are pinned at
the ends: drivedyn uses flexible bearings with translational springs and no tilt spring), a disk
at 0.4 L, Euler–Bernoulli in both (ROSS with shear effects and rotary inertia switched off),
not spinning and spinning at 3000 rpm.  Lateral frequencies are compared mode by mode.
The two-shaft spur system: ROSS 3.1 has GearElement/MultiRotor, but that comparison is not
written yet (see docs/performance.md).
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

from drivedyn import BasisSizes, Bearing, Disk, Drive, DriveSystem, Shaft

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


def python313() -> str | None:
    for cand in ("python3.13", "python3.14"):
        p = shutil.which(cand)
        if p and subprocess.run([p, "--version"], capture_output=True).returncode == 0:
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
    bend = sum(v for c, v in fr.items() if c.startswith("bending") or c.startswith("bearing"))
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
        t = best_of(lambda: Drive(system, basis).modes(40, om), 5)[0]
        out_dd[rpm] = (lateral_hz(md)[:MODES], t)
    py = ross_python()
    print("ROSS elements   rpm   max rel diff of the first 8 lateral frequencies   ROSS s   drivedyn s   ratio")
    for n in (20, 50):
        args = json.dumps([L, D, E, G, RHO, M_DISK, ID, IP, X_DISK, K_BEARING, n, list(RPMS), MODES])
        res = subprocess.run([str(py), "-c", ROSS_SCRIPT, args], capture_output=True, text=True)
        if res.returncode != 0:
            print(res.stderr[-2000:])
            raise SystemExit("ROSS run failed")
        data = json.loads(res.stdout.strip().splitlines()[-1])
        for rpm in RPMS:
            f_dd, t_dd = out_dd[rpm]
            f_ross = np.sort(np.asarray(data[str(rpm)]["wd_hz"]))
            # nearest ROSS frequency to each drivedyn lateral one (ROSS also reports torsion/axial)
            near = np.array([f_ross[np.argmin(np.abs(f_ross - f))] for f in f_dd])
            diff = np.max(np.abs(near / f_dd - 1))
            t_r = data[str(rpm)]["seconds"]
            print(f"{n:>13} {rpm:>6.0f}   {diff:>45.1e}   {t_r:>6.3f}   {t_dd:>10.4f}   {t_r / t_dd:>5.0f}")
    print("drivedyn lateral frequencies (Hz) at rest:", np.array2string(out_dd[0.0][0], precision=4))


if __name__ == "__main__":
    main()
