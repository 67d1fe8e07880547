"""Frequency-response figure: output amplitudes in dB against the dimensionless excitation frequency."""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["plot_response"]


def plot_response(response, path: str | Path, *, title: str | None = None, overlays: dict | None = None) -> Path:
    """Write one panel per output (20·log10|amplitude|) to ``path`` (format from the suffix).

    ``overlays`` maps a label to another :class:`~drivedyn.analysis.Response` over the same
    frequencies (e.g. one-, two-, three-mode approximations), drawn dashed on the same panels.
    """
    from .plot.style import figure, save  # house style; imports matplotlib (Agg) only when plotting

    # outputs the excitation does not reach (e.g. the uncoupled plane under STE) are round-off: leave them out
    peaks = {n: float(response.amplitude(n).max()) for n in response.outputs}
    names = [n for n, v in peaks.items() if v > 1e-9 * max(peaks.values())] or list(peaks)
    ncol = 2 if len(names) > 3 else 1
    nrow = math.ceil(len(names) / ncol)
    fig, axes = figure(nrow, ncol, width=6.4 * ncol, height=2.2 * nrow + 0.6, sharex=True, squeeze=False)
    p = response.frequencies_dimensionless
    for ax, name in zip(axes.flat, names):
        ax.plot(p, response.db(name), lw=1.4, label="all modes" if overlays else None)
        for label, other in (overlays or {}).items():
            ax.plot(other.frequencies_dimensionless, other.db(name), "--", lw=1.0, label=label)
        top = float(response.db(name).max())
        ax.set_ylim(bottom=max(ax.get_ylim()[0], top - 100.0))  # a zero of the response (e.g. at p = 0) would squash the scale
        ax.set_ylabel(f"{name}\n[dB re 1 {response.units[name]}]", fontsize=8)
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("excitation frequency p (dimensionless)")
    if overlays:
        axes.flat[0].legend(fontsize=7)
    if title:
        fig.suptitle(title)
    path = Path(path)
    save(fig, path)
    return path
