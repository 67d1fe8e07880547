"""Natural modes of a two-stage spur reduction on three compliant shafts.

    python examples/gear_train_modes.py

The ``gear-train-2stage`` preset (not from the dissertation): input shaft, intermediate shaft with
two gears, output shaft, ratio 4; steel shafts on rigid bearings, solid steel gear blanks, the
stage-2 line of action turned 60° from the stage-1 one.  Prints the modes with the share of each
mode's strain energy in each shaft and mesh, and writes

* ``gear_train_modes.csv`` — frequencies and every energy fraction (``Modes.to_dataframe``);
* ``gear_train_energies.png`` — the energy split of each elastic mode as stacked bars;
* ``gear_train_shapes.png`` — the shapes of the first three elastic modes on all three shafts.

With rigid shafts the train would have only two elastic modes (two mesh springs between three
rotating inertias); every other mode here exists because the shafts bend or twist.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

import drivedyn as dd


def rigid_shaft_frequencies(system: dd.DriveSystem) -> np.ndarray:
    """Elastic frequencies (Hz) of the same train with rigid shafts: three inertias, two mesh springs.

    Each shaft turns as one body (its gears plus its own polar inertia ρJ·L); mesh k stretches by
    δ = R_a·θ_a + R_b·θ_b (the gears counter-rotate), energy ½·km·δ².
    """
    shafts = [s.name for s in system.shafts]
    inertia = np.array([s.polar_inertia_per_length * s.length for s in system.shafts])
    for d in system.disks:
        inertia[shafts.index(d.shaft)] += d.polar_inertia
    K = np.zeros((3, 3))
    for mesh in system.couplings:
        row = np.zeros(3)
        for name in (mesh.disk_1, mesh.disk_2):
            d = system.disk(name)
            row[shafts.index(d.shaft)] += d.radius
        K += mesh.stiffness * np.outer(row, row)
    w2 = sla.eigh(K, np.diag(inertia), eigvals_only=True)
    return np.sqrt(np.clip(w2[1:], 0, None)) / (2 * np.pi)  # the first is the rigid-body rotation


def main() -> None:
    system = dd.PRESETS["gear-train-2stage"].build()
    drive = dd.Drive(system, dd.BasisSizes(12, 8))
    modes = drive.modes(12)
    print(f"speed ratios (shaft speed per unit input speed): {', '.join(f'{r:+g}' for r in system.speed_ratios())}")

    df = modes.to_dataframe()
    df.to_csv("gear_train_modes.csv")
    energy = df.filter(like="energy_fraction_").rename(columns=lambda c: c.removeprefix("energy_fraction_"))
    groups = {
        "shaft 1": energy.filter(regex="_1(_|$)").sum(axis=1),
        "shaft 2": energy.filter(regex="_2(_|$)").sum(axis=1),
        "shaft 3": energy.filter(regex="_3(_|$)").sum(axis=1),
        "meshes": energy.filter(like="mesh").sum(axis=1),
    }
    print(f"{'mode':>4} {'f (Hz)':>9} " + " ".join(f"{g:>8}" for g in groups) + "  (strain-energy shares)")
    for n in df.index:
        if df.loc[n, "rigid_body"]:
            print(f"{n:>4} {0.0:>9.1f}  rigid-body rotation of the train")
            continue
        print(f"{n:>4} {df.loc[n, 'frequency_hz']:>9.1f} " + " ".join(f"{100 * g[n]:>7.1f}%" for g in groups.values()))

    rigid = rigid_shaft_frequencies(system)
    print(f"the same train with rigid shafts has two elastic modes only: {rigid[0]:.0f} Hz and {rigid[1]:.0f} Hz")
    modes.plot("gear_train_energies.png")
    modes.plot("gear_train_shapes.png", kind="shapes", modes=[2, 3, 4])
    print("wrote gear_train_modes.csv, gear_train_energies.png, gear_train_shapes.png")


if __name__ == "__main__":
    main()
