"""Dynamic belt tension, in newtons, of the Chapter 4 belt drive.

    python examples/belt_tension.py

The belt span of Table 4.2 between two pulleys at the tips of spinning cantilever shafts, running
at 3000 rpm (inertial formulation), modal damping 4 %.  Two harmonic loads, each on its own:

* the dissertation's load (§4.5), here 10 N on shaft 1 at mid-length in the plane of the strand;
* a torque fluctuation of 1 N·m on pulley 1 (e.g. from the driving machine).

Writes ``belt_tension.png`` (the tension amplitude in dB re 1 N against the excitation frequency
in Hz, natural frequencies dotted) and ``belt_tension.csv`` (every output for the torque load).

Two checks by hand, printed at the end:

* the belt mode (mode 2) of rigid shafts turns the pulleys against each other through the strand:
  ω² = kb·(R1²/I1 + R2²/I2), with I the pulley and shaft polar inertia;
* below that mode a torque τ on pulley 1 turns the whole drive, and the strand carries what
  pulley 2 needs: T = (τ/R1)·J2/(J1 + J2) with Ji = Ii/Ri²; the force on the shaft cannot
  tension the strand at all at low frequency (a free pulley carries no static torque).
"""

from __future__ import annotations

import math

import numpy as np

import drivedyn as dd
from drivedyn.plot.style import figure, save

RPM = 3000.0
FORCE_N = 10.0
TORQUE_NM = 1.0
DAMPING = 0.04


def main() -> None:
    system = dd.belt_span_ch4()
    drive = dd.Drive(system, dd.BasisSizes(12, 10))
    sc = drive.scales
    speed = sc.speed_dimensionless(RPM * 2 * np.pi / 60)  # the dimensionless Ω of shaft 1
    modes = drive.modes(8, speed)
    print(modes)

    f_hz = np.unique(np.concatenate([np.linspace(0.5, 600.0, 1200), modes.frequencies_hz[1:]]))
    p = f_hz / sc.frequency_hz(1.0)  # the response takes dimensionless frequencies
    s1 = system.shafts[0]
    loads = {
        f"{FORCE_N:g} N on shaft 1 at mid-length": dd.ShaftForce(1, "coupled", s1.length / 2, amplitude_newton=FORCE_N),
        f"{TORQUE_NM:g} N·m on pulley 1": dd.ShaftTorque(1, s1.length, amplitude_newton_metre=TORQUE_NM),
    }
    fig, axes = figure(2, 1, width=7.0, height=6.0, sharex=True)
    for ax, (label, load) in zip(axes, loads.items()):
        resp = drive.response(load, p, damping=DAMPING, speed=speed)
        tension = np.abs(resp.outputs["belt_tension_newton"])  # N
        j = int(np.argmax(tension))
        k = int(np.argmin(np.abs(modes.frequencies_hz - f_hz[j])))
        print(f"{label}: peak dynamic belt tension {tension[j]:.4g} N at {f_hz[j]:.1f} Hz (mode {k + 1}); "
              f"{tension[0]:.4g} N at {f_hz[0]:g} Hz")  # fmt: skip
        ax.plot(f_hz, 20 * np.log10(np.maximum(tension, 1e-300)))
        ax.set_ylim(bottom=20 * np.log10(tension.max()) - 80)
        ax.set_ylabel("belt tension (dB re 1 N)")
        ax.set_title(label, fontsize=9)
        for f in modes.frequencies_hz[1:]:
            ax.axvline(f, color="0.6", lw=0.6, ls=":")
    axes[-1].set_xlabel("excitation frequency (Hz)")
    fig.suptitle(f"belt-ch4 at {RPM:g} rpm: dynamic belt tension kb·stretch, ζ = {DAMPING:g}")
    save(fig, "belt_tension.png")
    resp.to_dataframe().to_csv("belt_tension.csv")

    # checks by hand (rigid shafts): inertia of pulley + shaft about the axis, and radii
    belt = system.couplings[0]
    inertia = [d.polar_inertia + s.polar_inertia_per_length * s.length for d, s in zip(system.disks, system.shafts)]
    radius = [d.radius for d in system.disks]
    w = math.sqrt(belt.stiffness * sum(r**2 / i for r, i in zip(radius, inertia)))
    j1, j2 = (i / r**2 for i, r in zip(inertia, radius))
    print(f"check: belt mode of rigid shafts sqrt(kb·ΣR²/I)/2π = {w / 2 / math.pi:.2f} Hz; computed {modes.frequencies_hz[1]:.2f} Hz")
    print(f"check: low-frequency tension (τ/R1)·J2/(J1+J2) = {TORQUE_NM / radius[0] * j2 / (j1 + j2):.4f} N; computed {tension[0]:.4f} N")
    print("wrote belt_tension.png, belt_tension.csv")


if __name__ == "__main__":
    main()
