"""The house style: call :func:`figure` for every figure so all plots look alike."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

__all__ = ["COLORS", "STYLE", "figure", "save"]

STYLE = {
    "figure.dpi": 110,
    "savefig.dpi": 150,
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.fontsize": 8,
    "legend.frameon": False,
    "lines.linewidth": 1.4,
}

# forward whirl, backward whirl, neutral, highlight, excitation lines, unstable shading
COLORS = {
    "forward": "#c0392b",
    "backward": "#2471a3",
    "neutral": "#555555",
    "highlight": "#117a65",
    "excitation": "#999999",
    "unstable": "#f5b7b1",
}


def figure(nrows: int = 1, ncols: int = 1, *, width: float = 6.4, height: float = 4.0, **kw):
    """A new (fig, axes) in the house style."""
    with plt.rc_context(STYLE):
        fig, ax = plt.subplots(nrows, ncols, figsize=(width, height), constrained_layout=True, **kw)
    return fig, ax


def save(fig, path) -> None:
    """Write PNG/PDF/SVG (by the file's suffix) and release the figure."""
    from ..guards import save_figure

    with plt.rc_context(STYLE):
        save_figure(fig, path)  # atomically: an interrupted or doubled command leaves one whole file
    plt.close(fig)
