"""Axial vibration of a helical stage (dissertation §5.2.3): `drivedyn init helical-axial`.

Writes helical_axial.toml (the template), helical_axial.png (natural frequencies against the
helix angle, coloured by their axial share; dynamic axial bearing loads under 1 µm of STE) and
helical_axial.csv (the loads), and prints two checks: at β = 0 no mode mixes axial and other
motion, and at low frequency each thrust bearing carries sinβ of the mesh force.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import drivedyn as dd
from drivedyn.config import load_system_file
from drivedyn.templates import TEMPLATES

path = Path("helical_axial.toml")
path.write_text(TEMPLATES["helical-axial"], encoding="utf-8")
file = load_system_file(path)
system = file.system
mesh = system.couplings[0]
print(f"wrote {path}: mesh stiffness {mesh.stiffness:.4g} N/m, base helix angle {mesh.helix_angle_deg:.4g} deg")


def with_helix(beta_deg: float) -> dd.DriveSystem:
    return system.with_(couplings=(replace(mesh, helix_angle_deg=beta_deg),))


def axial_share(modes) -> np.ndarray:
    return sum(v for c, v in modes.energy_fractions().items() if "axial" in c)


# (a) natural frequencies at rest against the helix angle (mesh stiffness held), coloured by axial share
betas = np.linspace(0.0, 30.0, 16)
count = 10
freqs, shares = np.zeros((betas.size, count)), np.zeros((betas.size, count))
for j, b in enumerate(betas):
    m = dd.Drive(with_helix(float(b))).modes(count + 1, speed=0.0)
    freqs[j], shares[j] = m.frequencies_hz[1:], axial_share(m)[1:]
print(f"beta = 0: largest axial share of a non-axial mode {max(np.min(np.c_[shares[0], 1 - shares[0]], axis=1)):.1e} (decoupled)")

# (b) dynamic axial bearing loads under 1 um of loaded STE, at the template's speed
hz = np.linspace(20.0, 3000.0, 300)
drive = dd.Drive(file)
resp = drive.response(dd.STE(amplitude_m=1e-6), f"20:3000:{hz.size} Hz", damping=0.02)
si, _ = resp.si()
sb = math.sin(math.radians(mesh.helix_angle_deg))
low = drive.response(dd.STE(amplitude_m=1e-6), "1 Hz", damping=0.0).si()[0]
print(f"1 Hz: thrust loads / (sin beta x mesh force) = {abs(low['bearing_input_left_force_axial_N'][0]) / (sb * abs(low['mesh_force_N'][0])):.6f} (input), "
      f"{abs(low['bearing_output_left_force_axial_N'][0]) / (sb * abs(low['mesh_force_N'][0])):.6f} (output); quasi-static: 1")

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11.0, 4.2), constrained_layout=True)
sc = ax1.scatter(np.repeat(betas, count), freqs.ravel(), c=shares.ravel(), cmap="viridis", vmin=0, vmax=1, s=12)
ax1.axvline(mesh.helix_angle_deg, color="0.5", lw=0.8, ls=":")
ax1.set_ylim(0, 1200)
ax1.annotate(" template", (mesh.helix_angle_deg, 40), fontsize=7, color="0.35", ha="left")
ax1.set_xlabel("helix angle β (deg), mesh stiffness held")
ax1.set_ylabel("natural frequency at rest (Hz)")
ax1.set_title("modes below 1200 Hz: axial share of strain energy", fontsize=9)
fig.colorbar(sc, ax=ax1, label="axial fraction (bars + thrust bearings)")
for name, label in (("bearing_input_left_force_axial_N", "pinion shaft thrust bearing"), ("bearing_output_left_force_axial_N", "wheel shaft thrust bearing")):
    ax2.semilogy(hz, np.abs(si[name]), label=label)
ax2.semilogy(hz, sb * np.abs(si["mesh_force_N"]), color="0.4", ls="--", lw=0.9, label="sin β × dynamic mesh force")
ax2.set_xlabel("mesh (excitation) frequency (Hz)")
ax2.set_ylabel("dynamic axial bearing load (N per µm STE)")
ax2.set_title(f"β = {mesh.helix_angle_deg:.3g}°, 360 rpm, ζ = 0.02 (β = 0: none)", fontsize=9)
ax2.legend(fontsize=7)
ax2.grid(True, which="both", lw=0.3)
fig.suptitle(system.name + ": axial shaft vibration", fontsize=10)
fig.savefig("helical_axial.png", dpi=130)
print("wrote helical_axial.png")
rows = np.c_[hz, np.abs(si["bearing_input_left_force_axial_N"]), np.abs(si["bearing_output_left_force_axial_N"]), np.abs(si["mesh_force_N"])]
np.savetxt("helical_axial.csv", rows, delimiter=",", header="frequency_hz,bearing_input_left_force_axial_N,bearing_output_left_force_axial_N,mesh_force_N", comments="")
print("wrote helical_axial.csv")
