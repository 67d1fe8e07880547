"""Run-up of the serpentine accessory drive: how much the shafts' flexibility changes the belt tension.

    python examples/serpentine_runup.py

Seven pulleys on their own overhung shafts (crankshaft, air conditioner, idler, alternator, power
steering, tensioner, water pump), one belt of seven spans.  The crankshaft pulley carries a torque
fluctuation of 20 N·m at engine orders 1 and 2 (order 2: firing of a four-cylinder engine); the
engine runs up from 600 to 6000 rpm; modal damping 3 %.  The same run-up is repeated with every
shaft 10⁶ times stiffer (E and G × 10⁶; the tensioner arm keeps its spring), the discrete model of
rigid shafts that serpentine-drive analyses usually make.  Writes

* ``serpentine_runup.png`` — the order-2 tension track of every span, flexible (solid) against
  stiff (dashed), in dB re 1 N;
* ``serpentine_runup.csv`` — every span's tension at every speed and order, both drives.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

import drivedyn as dd
from drivedyn.plot.style import figure, save
from drivedyn.serpentine import serpentine_drive
from drivedyn.study.runup import runup

ORDERS = (1.0, 2.0)
TORQUE_NM = 20.0
BASIS = dd.BasisSizes(8, 6)


def build(stiffening: float) -> dd.Drive:
    p = dd.PRESETS["serpentine"].table
    return dd.Drive(serpentine_drive(E=p["E"][0] * stiffening, G=p["G"][0] * stiffening), BASIS)


def run(drive: dd.Drive, rpm: np.ndarray):
    speeds = drive.scales.speed_dimensionless(rpm * 2 * np.pi / 60)  # the dimensionless Ω of the crankshaft
    system = drive.system
    spans = [f"belt_tension_{c.name}_N" for c in system.couplings]  # SI outputs are named with their unit
    load = dd.ShaftTorque(1, system.shafts[0].length, amplitude_newton_metre=TORQUE_NM)
    return runup(drive, speeds, ORDERS, load, outputs=spans, damping=0.03)


def _span(output: str) -> str:
    return output.removeprefix("belt_tension_").removesuffix("_N")


def main() -> None:
    drives = {"flexible shafts": build(1.0), "shafts 1e6 × stiffer": build(1e6)}
    modes = {label: d.modes(5) for label, d in drives.items()}
    # the speeds where an order meets a belt mode (mode 2, 3, 4) are added to the grid: at 3 %
    # damping a resonance is narrower than the grid's 180 rpm step
    crossings = {label: {(o, k): 60 * m.frequencies_hz[k - 1] / o for o in ORDERS for k in (2, 3, 4)} for label, m in modes.items()}
    rpm = np.linspace(600.0, 6000.0, 31)
    rpm = np.unique(np.concatenate([rpm, [r for c in crossings.values() for r in c.values() if rpm[0] < r < rpm[-1]]]))
    results = {label: run(d, rpm) for label, d in drives.items()}
    for label, r in results.items():
        print(f"{label}: belt modes {', '.join(f'{f:.1f}' for f in modes[label].frequencies_hz[1:])} Hz")
        print(r)

    print("\nresonances: an engine order meets a belt mode; largest span tension there, flexible vs stiff shafts")
    flex, stiff = results["flexible shafts"], results["shafts 1e6 × stiffer"]
    for (order, k), r_flex in crossings["flexible shafts"].items():
        r_stiff = crossings["shafts 1e6 × stiffer"][(order, k)]
        if not (rpm[0] < r_flex < rpm[-1] and rpm[0] < r_stiff < rpm[-1]):
            continue
        j = ORDERS.index(order)
        peak = []
        for r, at in ((flex, r_flex), (stiff, r_stiff)):
            i = int(np.argmin(np.abs(r.rpm - at)))
            span = max(r.amplitude, key=lambda n: r.amplitude[n][i, j])
            peak.append((r.amplitude[span][i, j], _span(span)))
        print(f"  order {order:g} × mode {k}: flexible {r_flex:6.0f} rpm, {peak[0][0]:7.1f} N ({peak[0][1]});"
              f"  stiff {r_stiff:6.0f} rpm, {peak[1][0]:7.1f} N ({peak[1][1]});"
              f"  tension ratio {peak[0][0] / peak[1][0]:.3f}, resonance speed {100 * (r_flex / r_stiff - 1):+.1f} %")  # fmt: skip

    fig, ax = figure(width=8.0, height=4.6)
    colors = [f"C{n}" for n in range(10)]
    j = ORDERS.index(2.0)
    for n, name in enumerate(flex.amplitude):
        ax.plot(flex.rpm, 20 * np.log10(flex.amplitude[name][:, j]), color=colors[n % 10], label=_span(name))
        ax.plot(stiff.rpm, 20 * np.log10(stiff.amplitude[name][:, j]), color=colors[n % 10], ls="--", lw=0.9)
    ax.set_xlabel("crankshaft speed (rpm)")
    ax.set_ylabel("span tension, order 2 (dB re 1 N)")
    ax.set_title(f"serpentine run-up, {TORQUE_NM:g} N·m crank torque per order: flexible shafts (solid), 1e6 × stiffer (dashed)", fontsize=8)
    ax.legend(fontsize=6, ncol=2)
    save(fig, "serpentine_runup.png")
    table = pd.concat({label: r.to_dataframe() for label, r in results.items()}, names=["shafts"])
    table.to_csv("serpentine_runup.csv")
    print("wrote serpentine_runup.png, serpentine_runup.csv")


if __name__ == "__main__":
    main()
