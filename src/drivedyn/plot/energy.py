"""Modal strain energies of chosen modes against a parameter (speed, a stiffness, ...).

Energies are shown as fractions of each mode's strain energy, so that modes and formulations
compare whatever the eigenvector normalisation (the dissertation's own normalisation of its
"normalised modal energies" is not stated).  Categories are the assembly's: bending per shaft and
plane, torsion per shaft, mesh and mesh tilt (KT) or belt longitudinal and belt twist (KTz).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from .style import figure, save

__all__ = [
    "CATEGORY_COLORS",
    "LABELS",
    "combine_planes",
    "draw_energies",
    "draw_energy_fractions",
    "mode_energies",
    "plot_energies",
]

LABELS = {
    "bending_1_coupled": "bending shaft 1, coupled plane",
    "bending_1_uncoupled": "bending shaft 1, uncoupled plane",
    "bending_2_coupled": "bending shaft 2, coupled plane",
    "bending_2_uncoupled": "bending shaft 2, uncoupled plane",
    "bending_1": "bending shaft 1",
    "bending_2": "bending shaft 2",
    "torsion_1": "torsion shaft 1",
    "torsion_2": "torsion shaft 2",
    "mesh": "mesh",
    "mesh_tilt": "mesh tilt (KT)",
    "belt_longitudinal": "belt longitudinal",
    "belt_twist": "belt twist (KTz)",
    "axial_1": "axial shaft 1",
    "axial_2": "axial shaft 2",
}

_STYLES = {
    "bending_1": ("#c0392b", "-"),
    "bending_1_coupled": ("#c0392b", "-"),
    "bending_1_uncoupled": ("#e59866", "--"),
    "bending_2": ("#2471a3", "-"),
    "bending_2_coupled": ("#2471a3", "-"),
    "bending_2_uncoupled": ("#7fb3d5", "--"),
    "torsion_1": ("#7d3c98", "-."),
    "torsion_2": ("#af7ac5", "-."),
    "mesh": ("#117a65", "-"),
    "mesh_tilt": ("#73c6b6", ":"),
    "belt_longitudinal": ("#117a65", "-"),
    "belt_twist": ("#73c6b6", ":"),
    "axial_1": ("#935116", (0, (5, 1, 1, 1))),
    "axial_2": ("#d4ac0d", (0, (5, 1, 1, 1))),
}


def combine_planes(energies: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Sum the two bending planes of each shaft (``bending_i``); other categories unchanged."""
    out: dict[str, np.ndarray] = {}
    for c, v in energies.items():
        key = c.rsplit("_", 1)[0] if c.startswith("bending_") else c
        out[key] = out.get(key, 0) + np.asarray(v)
    return out


def mode_energies(
    result, modes: Iterable[int], *, tracked: bool = False, planes: bool = True
) -> dict[int, dict[str, np.ndarray]]:
    """Energy fractions per category of chosen modes over a Campbell result's speeds.

    ``modes`` are sorted mode numbers at each speed (the dissertation's "mode 8"), or tracked
    branch labels with ``tracked=True``; ``planes=False`` sums the bending planes per shaft.
    """
    fr = result.energy_fractions()
    if tracked:
        fr = {c: result.tracked(v) for c, v in fr.items()}
    out = {}
    for m in modes:
        e = {c: v[:, m - 1] for c, v in fr.items()}
        out[int(m)] = e if planes else combine_planes(e)
    return out


def draw_energies(
    ax,
    x: np.ndarray,
    energies: dict[str, np.ndarray],
    *,
    categories: Sequence[str] | None = None,
    threshold: float = 0.02,
    suffix: str = "",
    linestyle: str | None = None,
    log_x: bool = False,
) -> None:
    """Lines of energy fractions over ``x``; categories below ``threshold`` everywhere are omitted."""
    cats = list(categories) if categories is not None else [c for c, v in energies.items() if np.nanmax(v) >= threshold]
    for c in cats:
        color, ls = _STYLES.get(c, ("0.4", "-"))
        ax.plot(x, energies[c], color=color, ls=linestyle or ls, lw=1.2, label=LABELS.get(c, c) + suffix)
    if log_x:
        ax.set_xscale("log")
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("fraction of modal strain energy")


def plot_energies(
    x: np.ndarray,
    per_mode: dict[int, dict[str, np.ndarray]],
    path=None,
    *,
    xlabel: str = "dimensionless speed Ω",
    title: str | None = None,
    categories: Sequence[str] | None = None,
    threshold: float = 0.02,
    log_x: bool = False,
):
    """One panel per mode: its energy fractions over ``x``."""
    n = len(per_mode)
    fig, axes = figure(1, n, width=3.4 * n, height=3.2, squeeze=False)
    for ax, (m, e) in zip(axes[0], per_mode.items()):
        draw_energies(ax, x, e, categories=categories, threshold=threshold, log_x=log_x)
        ax.set_title(f"mode {m}")
        ax.set_xlabel(xlabel)
        ax.legend(loc="best", fontsize=6)
    if title:
        fig.suptitle(title)
    if path is not None:
        save(fig, path)
    return fig


CATEGORY_COLORS = ("#2471a3", "#5dade2", "#c0392b", "#f1948a", "#117a65", "#76d7c4", "#7d3c98", "#d4ac0d", "#935116", "#808b96")


def draw_energy_fractions(ax, modes, numbers: Sequence[int] | None = None) -> None:
    """Stacked bars: each elastic mode's strain energy split by category (Table 2.4's idea)."""
    numbers = [n for n in range(1, modes.count + 1) if not modes.rigid[n - 1]] if numbers is None else [modes._number(n, "modes") for n in numbers]
    fr = modes.energy_fractions()
    x = np.arange(len(numbers))
    bottom = np.zeros(len(numbers))
    for j, (c, v) in enumerate(fr.items()):
        vals = np.array([v[n - 1] for n in numbers])
        if not np.any(vals > 1e-3):
            continue  # a category no shown mode uses would only crowd the legend
        ax.bar(x, vals, bottom=bottom, color=CATEGORY_COLORS[j % len(CATEGORY_COLORS)], width=0.75, label=c)
        bottom += vals
    ax.set_xticks(x)
    ax.set_xticklabels([f"{n}\n{modes.frequencies_hz[n - 1]:.4g}" for n in numbers], fontsize=7)
    ax.set_xlabel("mode (number / frequency in Hz)")
    ax.set_ylabel("fraction of modal strain energy")
    ax.set_ylim(0, 1)
    ax.set_axisbelow(True)
    ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0))
