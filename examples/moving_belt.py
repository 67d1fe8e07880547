"""Belt spans as axially moving strings: the exact string, and a drive whose spans are strings.

    python examples/moving_belt.py

Left: the transverse frequencies of one span between fixed pulleys against its transport speed,
the exact ω_n = nπc(1 − v²/c²)/ℓ (lines) and drivedyn's span discretisation (markers), all falling to
zero at v = c = √(T/m), where the span diverges.  Right: the Campbell diagram of the
``drivedyn init moving-belt`` drive (crankshaft, alternator and tensioner pulleys on compliant
shafts, three string spans, a pivoted tensioner arm): every mode's frequency against the crankshaft
speed, coloured by the share of its strain energy in the spans' transverse motion (the tension's
energy ½T∫w_x²).  The string modes fall with speed and reach zero where the belt speed reaches c;
the pulley and shaft modes barely move.  Writes

* ``moving_belt.png`` — the two panels;
* ``moving_belt.csv`` — the right panel's frequencies and transverse fractions at every speed.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

import drivedyn as dd
from drivedyn.moving_belt import MovingString, string_frequencies, wave_speed
from drivedyn.plot.style import figure, save
from drivedyn.templates import template

T, M_BELT, SPAN = 400.0, 0.1, 0.371  # N, kg/m, m: the template's tension and belt; its longest span


def main() -> None:
    c = wave_speed(T, M_BELT)
    ratios = np.linspace(0.0, 1.0, 41)
    exact = np.array([string_frequencies(T, M_BELT, SPAN, r * c, 3) for r in ratios]) / (2 * math.pi)
    string = MovingString(T, M_BELT, SPAN, 24)
    marks = ratios[::4]
    ours = np.array([string.frequencies(r * c, 3) for r in marks]) / (2 * math.pi)
    err = np.abs(ours[:-1] / exact[::4][:-1] - 1).max()  # (at v = c both are zero)
    print(f"fixed-end span, l = {SPAN * 1e3:.0f} mm, c = {c:.2f} m/s: discretised vs exact, largest relative difference {err:.1e}")

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "moving-belt.toml"
        path.write_text(template("moving-belt"))
        drive = dd.Drive(path, dd.BasisSizes(10, 8))  # (the shafts' higher modes lie far above the range drawn)
    crank = drive.system.disk("crank_pulley").radius
    rpm_c = c / crank * 30 / math.pi
    rpm = np.linspace(0.0, 7500.0, 13)
    rows = []
    for r in rpm:
        modes = drive.modes(24, rpm=float(r))
        fr = sum(v for k, v in modes.energy_fractions().items() if k.startswith("belt_transverse"))
        for k in range(1, modes.count):  # mode 1: the rigid rotation
            rows.append({"crank_rpm": r, "mode": k + 1, "frequency_hz": modes.frequencies_hz[k], "transverse_fraction": fr[k]})
    table = pd.DataFrame(rows)
    table.to_csv("moving_belt.csv", index=False)
    low = table[table.crank_rpm == 0.0]
    first = low[low.transverse_fraction > 0.5].frequency_hz.min()
    print(f"moving-belt drive: critical crankshaft speed (belt speed = c) {rpm_c:.0f} rpm; "
          f"lowest span mode at rest {first:.1f} Hz (fixed-end string of the longest span: {c / (2 * SPAN):.1f} Hz)")  # fmt: skip

    fig, (a, b) = figure(ncols=2, width=11.5, height=4.6)
    for n in range(3):
        a.plot(ratios, exact[:, n], color=f"C{n}", label=f"exact, n = {n + 1}")
        a.plot(marks, ours[:, n], "o", color=f"C{n}", mfc="none", label=f"drivedyn, n = {n + 1}")
    a.set_xlabel("transport speed v / c")
    a.set_ylabel("frequency [Hz]")
    a.set_title(f"span between fixed pulleys: ω_n = nπc(1 − v²/c²)/ℓ\nℓ = {SPAN * 1e3:.0f} mm, T = {T:.0f} N, m = {M_BELT} kg/m")
    a.set_xlim(0, 1.02)
    a.set_ylim(bottom=0)
    a.legend(fontsize=8, ncols=2)
    sc = b.scatter(table.crank_rpm, table.frequency_hz, c=table.transverse_fraction, cmap="viridis", vmin=0, vmax=1, s=12)
    b.axvline(rpm_c, color="0.4", ls="--", lw=1)
    b.text(rpm_c - 80, 385, f"belt speed = c\n(divergence)\n{rpm_c:.0f} rpm", fontsize=8, va="top", ha="right", color="0.3",
           bbox={"facecolor": "white", "edgecolor": "none", "alpha": 0.8})  # fmt: skip
    b.set_xlim(0, rpm_c * 1.03)
    b.set_ylim(0, 400)
    b.set_xlabel("crankshaft speed [rpm]")
    b.set_ylabel("frequency [Hz]")
    b.set_title("drivedyn init moving-belt: Campbell diagram\n(colour: strain energy in the spans' transverse motion)")
    fig.colorbar(sc, ax=b, label="transverse energy fraction")
    save(fig, "moving_belt.png")
    print("wrote moving_belt.png and moving_belt.csv")


if __name__ == "__main__":
    main()
