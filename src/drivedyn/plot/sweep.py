"""Figures of parameter sweeps: frequencies of tracked branches with modal-energy bars
(Figs. 2.5, 2.7, 2.9), modal energies and eigen-sensitivities along the sweep (Figs. 2.6, 2.8,
2.10), veering regions shaded.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import matplotlib.pyplot as plt
import numpy as np

from ..study.sweep import TABLE_2_4, SweepResult
from .style import COLORS, STYLE, figure, save

__all__ = ["CATEGORY_LABELS", "energy_bars", "plot_branch_panels", "plot_energies", "plot_frequencies"]

CATEGORY_LABELS = {
    "bending_1_uncoupled": "bending 1, uncoupled",
    "bending_1_coupled": "bending 1, coupled",
    "bending_2_uncoupled": "bending 2, uncoupled",
    "bending_2_coupled": "bending 2, coupled",
    "torsion_1": "torsion 1",
    "torsion_2": "torsion 2",
    "mesh": "mesh",
}

_VEER = "#f9e79f"  # veering shading


def _finish(fig, path):
    if path is None:
        return fig
    save(fig, path)
    return None


def _shade_veerings(ax, result: SweepResult, branches: Iterable[int], x_scale: float) -> list:
    """Shade the exchange interval of every veering between two plotted branches."""
    shown = set(branches)
    done = []
    for v in result.veerings:
        if set(v.branches) <= shown:
            lo, hi = result.exchange_interval(v)
            if hi <= lo:
                lo, hi = v.interval
            ax.axvspan(lo * x_scale, hi * x_scale, color=_VEER, alpha=0.5, lw=0, zorder=0)
            done.append(v)
    return done


def _label_ends(ax, ends: list) -> None:
    """Write branch numbers at the curves' ends, merging labels that would overlap (e.g. "24/25")."""
    if not ends:
        return
    ys = [e[1] for e in ends]
    tol = 0.015 * (max(ys) - min(ys) or 1.0)
    groups: list[list] = []
    for e in sorted(ends, key=lambda e: e[1]):
        if groups and abs(e[1] - groups[-1][-1][1]) < tol and abs(e[0] - groups[-1][-1][0]) < 1e-12 + 1e-9 * abs(e[0]):
            groups[-1].append(e)
        else:
            groups.append([e])
    for g in groups:
        text = "/".join(str(e[2]) for e in sorted(g, key=lambda e: e[2]))
        bold = any(e[3] for e in g)
        ax.annotate(text, (g[0][0], np.mean([e[1] for e in g])), xytext=(3, 0), textcoords="offset points", fontsize=7,
                    va="center", fontweight="bold" if bold else "normal")  # fmt: skip


def energy_bars(ax, fractions: dict[str, float], title: str = "", categories: Sequence[str] = TABLE_2_4) -> None:
    """Bar chart of the normalised strain energies in the Table 2.4 order (1…7)."""
    vals = [fractions.get(c, 0.0) for c in categories]
    ax.bar(np.arange(1, len(categories) + 1), vals, color=COLORS["highlight"], width=0.7)
    ax.set_ylim(0, 1)
    ax.set_xticks(np.arange(1, len(categories) + 1))
    ax.tick_params(labelsize=7)
    if title:
        ax.set_title(title, fontsize=8)


def plot_frequencies(
    result: SweepResult,
    branches: Sequence[int] | None = None,
    highlight: Sequence[int] = (),
    bars: Sequence[tuple[int, float]] = (),
    x_scale: float = 1.0,
    xlabel: str | None = None,
    title: str | None = None,
    path=None,
    shade_veerings: bool = True,
):
    """Frequency of tracked branches against the parameter.

    Parameters
    ----------
    branches:
        Tracked labels to draw (default: every branch in the reported window at the reference).
    highlight:
        Branches drawn bold and labelled (e.g. the dissertation's modes 20, 22, 26).
    bars:
        (branch, parameter value) pairs: a bar chart of that branch's Table 2.4 energies at the
        nearest sweep point is drawn under the main axes, and the point marked with a letter.
    x_scale:
        Factor from the swept values to the plotted abscissa (e.g. SI km → dimensionless km).
    """
    if branches is None:
        branches = list(range(1, result.count + 1))
    rigid = set(result.labels[result.rigid].tolist()) if result.rigid.size else set()
    branches = [b for b in branches if b not in rigid]
    x = result.values * x_scale
    nb = len(bars)
    with plt.rc_context(STYLE):
        if nb:
            fig, axes = figure(2, nb, width=max(6.4, 1.3 * nb), height=5.2, gridspec_kw={"height_ratios": [3.2, 1]})
            axes = np.atleast_2d(axes)
            gs = axes[0, 0].get_gridspec()
            for a in axes[0]:
                a.remove()
            ax = fig.add_subplot(gs[0, :])
            bar_axes = list(axes[1])
        else:
            fig, ax = figure()
            bar_axes = []
        ends = []  # (x, y, label, bold) at the right end of each branch
        for b in branches:
            f = result.branch(b)
            bold = b in highlight
            ax.plot(
                x, f, color=COLORS["highlight"] if bold else COLORS["neutral"], lw=2.2 if bold else 0.8, alpha=1 if bold else 0.7
            )
            if (bold or len(branches) <= 12) and np.any(np.isfinite(f)):
                j = int(np.flatnonzero(np.isfinite(f))[-1])
                ends.append((x[j], f[j], b, bold))
        _label_ends(ax, ends)
        if shade_veerings:
            for v in _shade_veerings(ax, result, highlight or branches, x_scale):
                ax.annotate(f"{v.branches[0]}↔{v.branches[1]}", (v.value * x_scale, ax.get_ylim()[0]), xytext=(0, 3),
                            textcoords="offset points", fontsize=7, ha="center", color="#7d6608")  # fmt: skip
        for n, ((b, value), bax) in enumerate(zip(bars, bar_axes)):
            j = int(np.argmin(np.abs(result.values - value)))
            fr = result.branch_fractions(b)
            letter = chr(ord("A") + n)
            if np.isfinite(result.branch(b)[j]):
                ax.plot(x[j], result.branch(b)[j], "o", ms=4, color="k")
                ax.annotate(letter, (x[j], result.branch(b)[j]), xytext=(-8, 4), textcoords="offset points", fontsize=8)
            energy_bars(bax, {c: float(fr[c][j]) for c in fr}, f"{letter}: mode {b}, {x[j]:.4g}")
        ax.set_xlabel(xlabel or result.param)
        ax.set_ylabel("dimensionless natural frequency")
        ax.set_xlim(x.min(), x.max())
        if title:
            ax.set_title(title)
        if bar_axes:
            bar_axes[0].set_ylabel("energy fraction", fontsize=7)
    return _finish(fig, path)


def plot_energies(
    result: SweepResult,
    branches: Sequence[int],
    category: str | Sequence[str],
    x_scale: float = 1.0,
    xlabel: str | None = None,
    title: str | None = None,
    sensitivity: bool = True,
    path=None,
):
    """Modal energy of ``category`` (one or a sum of several) for each branch along the sweep.

    Top: the normalised fraction of the mode's strain energy.  Bottom (``sensitivity``):
    dω/dp = E_c/(p·ω), exact for a parameter p that multiplies the stiffness of category c
    (km for "mesh", K1 for "torsion_1", K8 for "bending_2_coupled") and mass-normalised modes,
    whose energies E_c = ½φᵀK_cφ sum to ω²/2.  The maxima of both are marked.
    """
    cats = [category] if isinstance(category, str) else list(category)
    name = " + ".join(CATEGORY_LABELS.get(c, c) for c in cats)
    x = result.values * x_scale
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = figure(2 if sensitivity else 1, 1, height=5.4 if sensitivity else 3.6, sharex=True)
    axes = np.atleast_1d(axes)
    for n, b in enumerate(branches):
        c = colors[n % len(colors)]
        fr = sum(result.branch_fractions(b)[k] for k in cats)
        axes[0].plot(x, fr, color=c, label=f"mode {b}")
        if np.any(np.isfinite(fr)):
            j = int(np.nanargmax(fr))
            axes[0].plot(x[j], fr[j], "v", color=c, ms=5)
        if sensitivity:
            en = sum(result.branch_energies(b)[k] for k in cats)
            s = en / (x * result.branch(b))
            axes[1].plot(x, s, color=c, label=f"mode {b}")
            if np.any(np.isfinite(s)):
                j = int(np.nanargmax(s))
                axes[1].plot(x[j], s[j], "^", color=c, ms=5)
    axes[0].set_ylabel(f"{name} energy fraction")
    axes[0].legend()
    if sensitivity:
        axes[1].set_ylabel("dω/d(parameter) = E/(p·ω)")
        axes[1].set_title("slope of the branch (▲ steepest), from its energy", fontsize=8)
    axes[0].set_title(title or f"modal {name} energy (▼ maximum)")
    axes[-1].set_xlabel(xlabel or result.param)
    for ax in axes:
        _shade_veerings(ax, result, branches, x_scale)
        ax.set_xlim(x.min(), x.max())
    return _finish(fig, path)


def plot_branch_panels(
    panels: Sequence[tuple[str, dict[str, tuple[np.ndarray, np.ndarray]]]],
    xlabel: str,
    ylabel: str = "dimensionless natural frequency",
    title: str | None = None,
    path=None,
):
    """Side-by-side panels of labelled curves, e.g. one branch for several shaft lengths (Fig. 2.11)."""
    fig, axes = figure(1, len(panels), width=4.2 * len(panels), height=3.8, squeeze=False)
    markers = "osd^v<>"
    for ax, (name, curves) in zip(axes[0], panels):
        for n, (label, (x, y)) in enumerate(curves.items()):
            ax.plot(x, y, marker=markers[n % len(markers)], ms=3, label=label)
        ax.set_title(name)
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.legend()
    if title:
        fig.suptitle(title, fontsize=9)
    return _finish(fig, path)
