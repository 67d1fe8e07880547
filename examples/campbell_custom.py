"""The first Campbell diagram of your own drive, from a TOML system file.

    python examples/campbell_custom.py [DRIVE.toml]

Reads the system file (``examples/spur_custom.toml`` by default: a 2:1 steel spur gearbox), with
its units converted and every value checked, sweeps the input shaft from 0 to 3000 rpm and writes

* ``campbell_custom.png`` — natural frequencies in Hz against the input speed in rpm: forward
  (red) and backward (blue) whirl, each shaft's 1× line, the mesh-order line of a 25-tooth pinion
  (dash-dot) and the critical speeds where a mode meets a line;
* ``campbell_custom.csv`` — the frequencies of every tracked mode at every speed.

The same diagram from the command line::

    drivedyn campbell examples/spur_custom.toml --speeds "0:3000:121 rpm" --teeth 25 --plot campbell.png
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import drivedyn as dd
from drivedyn.config import load_system_file
from drivedyn.plot.campbell import plot_campbell
from drivedyn.study.campbell import campbell, speeds_from_rpm

TEETH = 25  # pinion: module 4 mm, pitch radius 50 mm


def main(path: Path) -> None:
    sf = load_system_file(path)  # an input error names the file, the key, the value and the rule
    drive = dd.Drive(sf.system, sf.basis, sf.formulation or "inertial")
    rpm = np.linspace(0.0, 3000.0, 121)
    res = campbell(drive, speeds_from_rpm(drive, rpm), count=10, teeth=TEETH)

    plot_campbell(res, "campbell_custom.png", hz=True, title=f"{sf.system.name}: Campbell diagram")
    hz = res.tracked(res.frequencies_hz)  # column b-1 is tracked mode b (mode numbers at 0 rpm)
    header = "rpm," + ",".join(f"mode{b}_hz" for b in range(1, res.count + 1))
    np.savetxt("campbell_custom.csv", np.column_stack([res.speeds_rpm, hz]), delimiter=",", header=header, comments="")

    print(f"{sf.system.name}: {res.count} modes over 0 … {rpm[-1]:g} rpm of the input shaft")
    print("natural frequencies at rest (Hz):", ", ".join(f"{f:.1f}" for f in res.frequencies_hz[0, 1:]))
    for c in res.critical_speeds:
        line = {"1x": f"1× line of shaft {c.shaft}", "mesh_order": f"mesh order {TEETH}×"}.get(c.kind, c.kind)
        print(f"critical speed {c.speed_rpm:7.1f} rpm: mode {c.mode} ({c.whirl or 'no'} whirl) at {c.frequency_hz:.1f} Hz meets the {line}")
    print("wrote campbell_custom.png, campbell_custom.csv")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent / "spur_custom.toml")
