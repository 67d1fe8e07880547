"""Mode shapes along the shafts on one physical scale (Fig. 2.4 redrawn for engineers).

Bending deflections u, v and torsion drawn as the pitch-line displacement R·θ (R: the largest disk radius
on that shaft, the gear's base circle or the pulley's pitch radius) share one axis in mm, so a bending
mode shows a small twist and a torsional mode a small deflection, as their energies say. Each mode is
scaled so that its largest displacement is 1 mm (a mode shape has no amplitude of its own). A shaft
without a disk has no pitch line: its twist goes on its own axis, in mrad, labelled.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from .labels import place_labels
from .style import COLORS, figure, save

if TYPE_CHECKING:
    from ..analysis import Modes

__all__ = ["mode_shape_lines", "plot_mode_shapes"]

_STYLE = {
    "v": ("v, coupled plane", COLORS["forward"], "-"),
    "u": ("u, uncoupled plane", COLORS["backward"], "--"),
    "theta": ("R·θ, pitch line (torsion)", COLORS["highlight"], "-."),
    "axial": ("a, axial", "#935116", (0, (5, 1, 1, 1))),
}
_TOP_MM = 1.0  # the largest displacement of every mode, as drawn


def _radius(system, shaft) -> float | None:
    radii = [d.radius for d in system.disks_on(shaft.name) if d.radius > 0]
    return max(radii) if radii else None


def mode_shape_lines(modes: Modes, number: int, stations: int = 241) -> list[dict]:
    """Per shaft: stations (mm) and u, v, R·θ in mm (θ in mrad where the shaft has no disk), one mode scaled
    so its largest displacement is 1 mm. Real part of the (phase-aligned) shape."""
    system = modes.drive.system
    rows = []
    for i, shaft in enumerate(system.shafts, start=1):
        x = np.linspace(0, shaft.length, stations)
        r = _radius(system, shaft)
        u, v, th = (np.real(modes.field(number, i, f, x)) for f in ("u", "v", "theta"))
        rows.append({"shaft": shaft, "x_mm": 1e3 * x, "u": u, "v": v, "theta": th, "radius": r})  # m, m, rad
        if modes.drive.disc.has_axial(i - 1):
            rows[-1]["axial"] = np.real(modes.field(number, i, "axial", x))  # m
    top = max(max(np.abs(s["u"]).max(), np.abs(s["v"]).max(), np.abs(s.get("axial", 0.0)).max(),
                  np.abs(s["theta"]).max() * (s["radius"] or 0.0)) for s in rows)  # fmt: skip
    if top == 0:  # nothing but free twist of disk-less shafts: scale the twist instead
        top = max(np.abs(s["theta"]).max() for s in rows) or 1.0
    scale = 1e-3 * _TOP_MM / top  # m of shape → m drawn
    for s in rows:
        s["u_mm"], s["v_mm"] = 1e3 * scale * s.pop("u"), 1e3 * scale * s.pop("v")
        a = s.pop("axial", None)
        if a is not None:  # shafts with an axial field: the axial displacement on the same scale
            s["axial_mm"] = 1e3 * scale * a
        th = scale * s.pop("theta")
        s["torsion"] = 1e3 * th * s["radius"] if s["radius"] else 1e3 * th  # mm of pitch line, or mrad
    return rows


def _dominant(modes: Modes, number: int, top: int = 2) -> str:
    fr = modes.energy_fractions()
    items = sorted(((float(v[number - 1]), c) for c, v in fr.items() if v[number - 1] >= 0.05), reverse=True)[:top]
    return ", ".join(f"{c.replace('_', ' ')} {100 * v:.0f} %" for v, c in items)


def plot_mode_shapes(modes: Modes, numbers: Sequence[int], path=None, stations: int = 241):
    """One row per mode (1-based numbers as reported), one column per shaft, displacements in mm on one scale.

    Disks are shaded and named; their centres of mass marked. Gyroscopic (complex) modes should be
    phase-aligned first (:func:`drivedyn.results.phase_aligned`): the real part is drawn.
    """
    numbers = [int(n) for n in numbers]
    for n in numbers:
        if not 1 <= n <= modes.count:
            raise InputError("modes", n, f"a mode number within 1..{modes.count}")
    system = modes.drive.system
    nshaft = len(system.shafts)
    fig, axes = figure(len(numbers), nshaft, width=3.9 * nshaft, height=1.75 * len(numbers) + 1.0, squeeze=False, sharey="row")
    disk_labels = []
    twins = []
    for row, n in enumerate(numbers):
        lines = mode_shape_lines(modes, n, stations)
        for i, s in enumerate(lines):
            ax = axes[row, i]
            shaft = s["shaft"]
            for d in system.disks_on(shaft.name):
                a, b = 1e3 * d.position, 1e3 * (d.position + d.thickness)
                if b > a:
                    ax.axvspan(a, b, color="#d5d8dc", alpha=0.8, lw=0)
                else:  # a point disk (zero thickness)
                    ax.axvline(a, color="#b3b6b7", lw=2.5)
                if row == 0:
                    disk_labels.append((ax, 0.5 * (a + b), d.name))
            for f in ("v", "u", "axial"):
                lab, c, ls = _STYLE[f]
                if f + "_mm" in s:
                    ax.plot(s["x_mm"], s[f + "_mm"], color=c, ls=ls, label=lab)
            lab, c, ls = _STYLE["theta"]
            if s["radius"]:
                ax.plot(s["x_mm"], s["torsion"], color=c, ls=ls, label=lab)
            else:
                tx = ax.twinx()
                tx.plot(s["x_mm"], s["torsion"], color=c, ls=ls, label="θ (torsion, right axis)")
                tx.set_ylabel("θ (mrad)", color=c)
                twins.append(tx)
            ax.axhline(0, color="k", lw=0.5)
            ax.set_ylim(-1.2 * _TOP_MM, 1.2 * _TOP_MM)
            ax.set_xlim(0, 1e3 * shaft.length)
            if i == 0:
                ax.set_ylabel("displacement (mm)")
                ax.set_title(f"mode {n} · {modes.frequencies_hz[n - 1]:.4g} Hz", loc="left", fontsize=8)
            if i == nshaft - 1:
                dom = _dominant(modes, n)
                if dom and nshaft > 1:
                    ax.set_title(dom, loc="right", fontsize=7, color="0.3")
            if row == len(numbers) - 1:
                ax.set_xlabel(f"position on shaft {i + 1} ({shaft.name}) (mm)")
    handles, labels = [], []
    for ax in list(axes.flat) + twins:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=7)
    fig.suptitle(f"{system.name}: mode shapes, each scaled to a largest displacement of {_TOP_MM:g} mm; disks shaded", fontsize=8)
    for ax, xc, name in disk_labels:  # names over the disks, placed on the settled layout
        place_labels(ax, [(xc, 1.1 * _TOP_MM)], [name], fontsize=6.5, color="0.35", avoid_data=True)
    if path is None:
        return fig
    save(fig, path)
    return None
