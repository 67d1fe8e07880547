"""Regenerate docs/figures/flexible-bodies.png (docs/flexible-bodies.md): python docs/figures/flexible_bodies.py

(a) the plate's Rayleigh–Ritz frequencies against the exact Bessel solution over the radial basis size;
(b) the Campbell diagram of `drivedyn init plate-gear`, coloured by the wheel plate's share of the
strain energy; (c) the stiff-plate limit: the drive's frequencies against the rigid-disk drive's.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import drivedyn as dd
from drivedyn.config import parse_system_file
from drivedyn.plate import exact_frequency_parameters, ritz_frequency_parameters
from drivedyn.templates import template

OUT = Path(__file__).with_name("flexible-bodies.png")


def main() -> None:
    sf = parse_system_file(template("plate-gear"))
    system = sf.system
    (plate,) = system.plates
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)

    # (a) Ritz vs Bessel, the template's radius ratio
    sizes = np.arange(4, 21)
    for n in range(4):
        exact = exact_frequency_parameters(plate.ratio, n, 3)
        err = [np.max(np.abs(ritz_frequency_parameters(plate.ratio, n, s)[:3] / exact - 1)) for s in sizes]
        ax[0].semilogy(sizes, np.maximum(err, 1e-16), "o-", ms=3, label=f"{n} nodal diameter{'s' if n != 1 else ''}")
    ax[0].axhline(1e-6, color="0.4", ls="--", lw=1)
    ax[0].text(sizes[-1], 1.4e-6, "1e-6", ha="right", va="bottom", color="0.3")
    ax[0].set(xlabel="radial basis functions per family", ylabel="max relative error, first 3 modes",
              title=f"(a) plate alone, a/b = {plate.ratio:.3f}: Ritz vs Bessel")  # fmt: skip
    ax[0].legend(frameon=False, fontsize=8)

    # (b) Campbell of the drive, coloured by the plate's strain-energy share
    drive = dd.Drive(sf)
    rpm = np.linspace(0, 6000, 31)
    count = 16
    f = np.empty((rpm.size, count))
    share = np.empty_like(f)
    for i, s in enumerate(rpm):
        m = drive.modes(count, rpm=s)
        f[i] = m.frequencies_hz
        share[i] = m.energy_fractions()["plate_wheel"]
    sc = None
    for k in range(1, count):
        sc = ax[1].scatter(rpm, f[:, k], c=share[:, k], cmap="viridis", vmin=0, vmax=1, s=9)
    wheel = abs(drive.speed_ratios[1])
    for n, style in ((2, ":"), (3, "--")):
        f0 = plate.exact_frequencies_hz(n, 1)[0]
        for sign in (-1, 1):
            ax[1].plot(rpm, f0 + sign * n * wheel * rpm / 60, style, color="0.35", lw=0.9)
        ax[1].annotate(f"{n} nodal diameters: f0 ± {n}·(wheel speed)", (rpm[-1], f0 + n * wheel * rpm[-1] / 60), xytext=(-4, 4),
                       textcoords="offset points", ha="right", fontsize=8)  # fmt: skip
    ax[1].set(xlabel="pinion speed (rpm)", ylabel="natural frequency (Hz)", ylim=(0, 3400),
              title="(b) drivedyn init plate-gear: Campbell diagram")  # fmt: skip
    fig.colorbar(sc, ax=ax[1], label="strain energy in plate_wheel (fraction)")

    # (c) stiff-plate limit
    rigid = dd.Drive(system.with_(plates=())).modes(12).frequencies_hz[1:]
    scales = np.logspace(0, 8, 9)
    errs = []
    for s in scales:
        p = type(plate)(**{**plate.__dict__, "youngs_modulus": plate.youngs_modulus * s})
        errs.append(np.max(np.abs(dd.Drive(system.with_(plates=(p,))).modes(12).frequencies_hz[1:] / rigid - 1)))
    ax[2].loglog(scales, errs, "o-", ms=4, label="plate drive vs rigid-disk drive")
    ax[2].loglog(scales, errs[-1] * scales[-1] / scales, ":", color="0.4", label="slope −1")
    ax[2].set(xlabel="plate Young's modulus / 206 GPa", ylabel="max relative difference, modes 2–12",
              title="(c) stiff-plate limit = rigid-disk drive")  # fmt: skip
    ax[2].legend(frameon=False, fontsize=8)
    fig.savefig(OUT, dpi=110)
    print(f"figure written to {OUT}")
    for s, e in zip(scales, errs, strict=True):
        print(f"E x {s:8.0e}: {e:.3e}")


if __name__ == "__main__":
    main()
