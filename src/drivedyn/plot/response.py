"""Frequency-response figures.

:func:`plot_frf` is the engineer's FRF: one magnitude axis per unit (dB re 1 µm, 1 mrad, 1 N, or linear on
request) and a phase axis, against Hz, with markers (e.g. mesh frequencies) where asked. Outputs in the
dissertation's units (L1, E1·Isy1/L1²) are converted to SI when the drive's scales are given.

:func:`plot_ste_response` and :func:`plot_mode_approximations` redraw the dissertation's Figs. 2.12–2.14 in its
own dimensionless units: panels (a) disk 1 and (b) disk 2 — torsion θ (rad) and centre-of-mass deflection vc
(L1) in dB; (c) mesh deflection δ (L1); (d) mesh force km·δ (E1·Isy1/L1²). The STE amplitude E0 (in L1) is
stated in every figure: the dissertation's Figs. 2.12–2.13 mesh panels fit E0 ≈ 1e-3 (see docs/verification.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .labels import place_labels
from .style import figure, save

if TYPE_CHECKING:
    from ..analysis import Drive, Response
    from ..scales import Scales

__all__ = [
    "approximation_responses",
    "display_unit",
    "draw_magnitude",
    "plot_frf",
    "plot_mode_approximations",
    "plot_ste_response",
    "reached_outputs",
    "ste_responses",
]

# SI unit -> (unit shown, factor): amplitudes of drives are µm and mrad, not m and rad
_DISPLAY = {"m": ("µm", 1e6), "rad": ("mrad", 1e3), "N": ("N", 1.0)}
_DB_FLOOR = 100.0  # dB below the peak shown: a zero of the response (at 0 Hz, an antiresonance) must not squash the scale


def display_unit(unit: str) -> tuple[str, float]:
    """The unit an amplitude in ``unit`` is shown in, and the factor to it (m → µm, rad → mrad)."""
    return _DISPLAY.get(unit, (unit, 1.0))


def _si(response: Response, scales: Scales | None) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """The outputs in SI when ``scales`` are given (or already SI), else as they are."""
    if scales is None or all(u in _DISPLAY for u in response.units.values()):
        return dict(response.outputs), dict(response.units)
    from ..results import response_si

    return response_si(response, scales)


def reached_outputs(outputs: dict[str, np.ndarray]) -> list[str]:
    """Outputs the excitation reaches (the others, e.g. the uncoupled plane under STE, are round-off)."""
    peaks = {n: float(np.abs(v).max()) for n, v in outputs.items()}
    top = max(peaks.values(), default=0.0)
    return [n for n, v in peaks.items() if v > 1e-9 * top] or list(peaks)


def draw_magnitude(ax, x: np.ndarray, outputs: dict[str, np.ndarray], unit: str, *, db: bool = True, styles=None) -> None:
    """Magnitudes of outputs that share one unit on one Axes (dB re 1 shown unit, or linear)."""
    shown, factor = display_unit(unit)
    tops = []
    for name, val in outputs.items():
        a = np.abs(val) * factor
        y = 20 * np.log10(np.maximum(a, 1e-300)) if db else a
        ax.plot(x, y, label=name, **(styles or {}).get(name, {}))
        tops.append(float(np.nanmax(y)))
    if db and tops:
        ax.set_ylim(bottom=max(ax.get_ylim()[0], max(tops) - _DB_FLOOR))
    ax.set_ylabel(f"dB re 1 {shown}" if db else f"amplitude ({shown})")


def plot_frf(
    response: Response,
    path=None,
    *,
    outputs: Sequence[str] | None = None,
    scales: Scales | None = None,
    db: bool = True,
    phase: bool = True,
    dimensionless: bool = False,
    markers: Sequence[tuple[str, float]] = (),
    overlays: dict[str, Response] | None = None,
    title: str | None = None,
):
    """The FRF of ``outputs`` (default: every output the excitation reaches): one magnitude axis per unit and a phase axis.

    Frequencies in Hz when the response knows its time scale (``dimensionless`` for p); outputs in SI when
    ``scales`` are given (m shown as µm, rad as mrad). ``db=False`` draws linear magnitudes. ``markers``:
    (label, frequency) pairs in the plotted unit, drawn as vertical lines on every axis (mesh frequencies,
    natural frequencies). ``overlays``: label → another response over the same frequencies (drawn dashed).
    Returns the figure (saved and closed when ``path`` is given).
    """
    import matplotlib.pyplot as plt

    from ..errors import InputError

    values, units = _si(response, scales)
    names = reached_outputs(values) if outputs is None else list(outputs)
    for n in names:
        if n not in values:
            raise InputError("outputs", n, f"one of {sorted(values)}")
    hz = None if dimensionless else response.frequencies_hz
    x = response.frequencies_dimensionless if hz is None else hz
    xlabel = "excitation frequency p (dimensionless)" if hz is None else "excitation frequency (Hz)"
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(units[n], []).append(n)
    rows = len(groups) + (1 if phase else 0)
    fig, axes = figure(rows, 1, width=7.8, height=1.9 * len(groups) + (1.5 if phase else 0) + 0.9, sharex=True, squeeze=False,
                       gridspec_kw={"height_ratios": [1.0] * len(groups) + ([0.7] if phase else [])})  # fmt: skip
    axes = axes[:, 0]
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    color = {n: cycle[i % len(cycle)] for i, n in enumerate(names)}
    others = {label: _si(r, scales)[0] for label, r in (overlays or {}).items()}
    for ax, (unit, members) in zip(axes, groups.items()):
        draw_magnitude(
            ax, x, {n: values[n] for n in members}, unit, db=db, styles={n: {"color": color[n], "lw": 1.3} for n in members}
        )
        for k, (label, other) in enumerate(others.items()):
            ls = ("--", ":", "-.")[k % 3]
            draw_magnitude(ax, x, {f"{n}, {label}": other[n] for n in members if n in other}, unit, db=db,
                           styles={f"{n}, {label}": {"color": color[n], "lw": 0.9, "ls": ls} for n in members})  # fmt: skip
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    if phase:
        pax = axes[-1]
        for n in names:
            pax.plot(x, np.degrees(np.angle(values[n])), color=color[n], lw=1.0)
        pax.set_ylim(-185, 185)
        pax.set_yticks([-180, -90, 0, 90, 180])
        pax.set_ylabel("phase (°)")
    axes[-1].set_xlabel(xlabel)
    axes[-1].set_xlim(float(x.min()), float(x.max()))
    if title:
        axes[0].set_title(title, loc="left")
    shown = [(label, float(f)) for label, f in markers if x.min() <= f <= x.max()]
    for ax in axes:
        for _, f in shown:
            ax.axvline(f, color="#7d3c98", lw=0.9, ls=":", zorder=1)
    if shown:  # names at the top of the first axis, placed last on the settled layout
        top = axes[0].get_ylim()[1]
        place_labels(axes[0], [(f, top) for _, f in shown], [label for label, _ in shown], color="#7d3c98", fontsize=6.5,
                     rotation=90, avoid_data=True)  # fmt: skip
    if path is not None:
        save(fig, Path(path))
    return fig


def plot_response(response: Response, path, *, title: str | None = None, overlays: dict | None = None, **kw):
    """The FRF written to ``path`` (format from the suffix); returns the path. See :func:`plot_frf`."""
    plot_frf(response, path, title=title, overlays=overlays, **kw)
    return Path(path)


_PANELS = (
    ("(a) disk 1", ("disk1_torsion", "disk1_deflection_coupled"), True),
    ("(b) disk 2", ("disk2_torsion", "disk2_deflection_coupled"), True),
    ("(c) mesh deflection", ("mesh_deflection",), False),
    ("(d) mesh force", ("mesh_force",), False),
)
_SHORT = {"disk1_torsion": "θ1", "disk2_torsion": "θ2", "disk1_deflection_coupled": "vc1", "disk2_deflection_coupled": "vc2"}
_UNIT = {"mesh_deflection": "δ (L1)", "mesh_force": "km·(δ − e) (E1·Isy1/L1²)"}


def ste_responses(
    drive: Drive, frequencies, dampings: Sequence[float] = (0.01, 0.02, 0.04), amplitude: float = 1e-3
) -> dict[float, Response]:
    """Full modal-superposition responses to STE of amplitude E0 for each damping ratio."""
    from ..analysis import STE

    return {z: drive.response(STE(amplitude_dimensionless=amplitude), frequencies, z) for z in dampings}


def approximation_responses(
    drive: Drive, frequencies, damping: float, modes: Sequence[int] = (20, 22, 26), amplitude: float = 1e-3
) -> dict[str, Response]:
    """Full response and the 1-, 2-, 3-… mode approximations with modes[:1], modes[:2], …"""
    from ..analysis import STE

    exc = STE(amplitude_dimensionless=amplitude)
    out = {"full": drive.response(exc, frequencies, damping)}
    for n in range(1, len(modes) + 1):
        out[f"{n} mode" + ("s" if n > 1 else "") + f" ({', '.join(map(str, modes[:n]))})"] = drive.response(
            exc, frequencies, damping, modes=list(modes[:n])
        )
    return out


def _draw(curves: dict[str, Response], title: str, path, styles: dict[str, dict] | None = None):
    import matplotlib.pyplot as plt

    fig, axes = figure(2, 2, width=8.6, height=6.4)
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    styles = {lab: {"color": cycle[n % len(cycle)], **(styles or {}).get(lab, {})} for n, lab in enumerate(curves)}
    for ax, (name, outputs, db) in zip(axes.ravel(), _PANELS):
        for label, r in curves.items():
            st = styles[label]
            for out, ls in zip(outputs, ("-", "--")):
                y = r.db(out) if db else r.amplitude(out)
                lab = f"{label}, {_SHORT[out]}" if db else label
                ax.plot(r.frequencies_dimensionless, y, ls=ls, color=st.get("color"), lw=st.get("lw", 1.2), label=lab)
        ax.set_title(name)
        ax.set_xlabel("dimensionless excitation frequency")
        ax.set_ylabel("amplitude (dB)" if db else _UNIT[outputs[0]])
        if db:
            ax.text(0.01, 0.01, "solid: torsion θ, dashed: deflection vc", transform=ax.transAxes, fontsize=6, va="bottom")
        ax.legend(fontsize=6, ncol=1)
    fig.suptitle(title, fontsize=9)
    if path is None:
        return fig
    save(fig, path)
    return None


def plot_ste_response(
    drive: Drive, frequencies, dampings: Sequence[float] = (0.01, 0.02, 0.04), amplitude: float = 1e-3, path=None
):
    """Fig. 2.12: response to loaded STE for several modal damping ratios."""
    res = ste_responses(drive, frequencies, dampings, amplitude)
    curves = {f"ζ = {100 * z:g} %": r for z, r in res.items()}
    return _draw(curves, f"response to loaded STE, E0 = {amplitude:g} L1 (modal superposition, all modes)", path)


def plot_mode_approximations(
    drive: Drive, frequencies, damping: float, modes: Sequence[int] = (20, 22, 26), amplitude: float = 1e-3, path=None
):
    """Figs. 2.13/2.14: full response against the one-, two-, three-mode approximations."""
    res = approximation_responses(drive, frequencies, damping, modes, amplitude)
    colors = ["k", "#c0392b", "#2471a3", "#117a65", "#7d3c98"]
    styles = {lab: {"color": colors[n % len(colors)], "lw": 1.8 if n == 0 else 1.0} for n, lab in enumerate(res)}
    return _draw(res, f"full response and mode approximations, ζ = {100 * damping:g} %, E0 = {amplitude:g} L1", path, styles)
