"""Figures of parameter sweeps: frequencies of tracked branches coloured by their dominant strain-energy
category, veerings marked at their closest approach, optional modal-energy bars (Figs. 2.5, 2.7, 2.9);
modal energies and eigen-sensitivities along the sweep (Figs. 2.6, 2.8, 2.10).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.lines import Line2D

from ..study.sweep import TABLE_2_4
from .labels import place_labels
from .style import COLORS, STYLE, figure, save

if TYPE_CHECKING:
    from ..study.sweep import SweepResult

__all__ = ["CATEGORY_COLORS", "CATEGORY_LABELS", "dominant_categories", "energy_bars", "plot_branch_panels", "plot_energies",
           "plot_frequencies"]  # fmt: skip


CATEGORY_LABELS = {
    "bending_1_uncoupled": "bending 1, uncoupled",
    "bending_1_coupled": "bending 1, coupled",
    "bending_2_uncoupled": "bending 2, uncoupled",
    "bending_2_coupled": "bending 2, coupled",
    "torsion_1": "torsion 1",
    "torsion_2": "torsion 2",
    "mesh": "mesh",
}

#: one colour per energy category: shaft 1 blues, shaft 2 reds (uncoupled plane light), torsion purples, couplings greens
CATEGORY_COLORS = {
    "bending_1_uncoupled": "#85c1e9",
    "bending_1_coupled": "#1f618d",
    "bending_2_uncoupled": "#f1948a",
    "bending_2_coupled": "#b03a2e",
    "torsion_1": "#6c3483",
    "torsion_2": "#bb8fce",
    "mesh": "#117a65",
    "mesh_tilt": "#73c6b6",
    "belt_longitudinal": "#117a65",
    "belt_twist": "#73c6b6",
}
_OTHER = ("#7f8c8d", "#d4ac0d", "#935116", "#2e4053")



def param_label(name: str) -> str:
    """The swept parameter with its SI unit: ``shafts[1].diameter (m)``, ``km (N/m)``; groups (K1) as they are."""
    from ..config import parameter_unit

    unit = parameter_unit(name).replace(" ", "·").replace("^2", "²").replace("^3", "³")
    return f"{name} ({unit})" if unit else name

def dominant_categories(result: SweepResult, label: int) -> np.ndarray:
    """The category holding the largest share of branch ``label``'s strain energy at each point ("" outside the window)."""
    fr = result.branch_fractions(label)
    cats = list(fr)
    if not cats:
        return np.full(result.values.size, "", dtype=object)
    stack = np.vstack([np.nan_to_num(fr[c], nan=-1.0) for c in cats])
    out = np.array([cats[i] for i in np.argmax(stack, axis=0)], dtype=object)
    out[np.all(stack < 0, axis=0)] = ""
    return out


def _color(cat: str, extra: dict) -> str:
    if cat in CATEGORY_COLORS:
        return CATEGORY_COLORS[cat]
    return extra.setdefault(cat, _OTHER[len(extra) % len(_OTHER)])


def _branch_values(result: SweepResult, label: int, dimensionless: bool) -> np.ndarray:
    """Branch ``label``'s frequencies (Hz, or dimensionless) at each point, NaN outside the window.

    Hz per point from the sorted table: a swept length or stiffness may change the time scale along the sweep.
    """
    if dimensionless:
        return result.branch(label)
    out = np.full(result.values.size, np.nan)
    j, k = result._where(label)
    out[j] = result.frequencies_hz[j, k]
    return out


def _finish(fig, path):
    if path is None:
        return fig
    save(fig, path)
    return None


def _mark_veerings(ax, result: SweepResult, branches: Iterable[int], x_scale: float, dimensionless: bool) -> list:
    """A bar between the two branches at each veering's closest approach (the gap), returned as (anchor, text)."""
    shown = set(branches)
    marks = []
    for v in result.veerings:
        if not set(v.branches) <= shown:
            continue
        x = v.value * x_scale
        ya, yb = (float(np.interp(x, result.values * x_scale, _branch_values(result, b, dimensionless))) for b in v.branches)
        if not (np.isfinite(ya) and np.isfinite(yb)):
            continue
        ax.plot([x, x], [ya, yb], color="k", lw=1.0, marker="_", ms=7, mew=1.2, zorder=5)
        marks.append(((x, 0.5 * (ya + yb)), f"{v.branches[0]}↔{v.branches[1]}"))
    if marks:
        ax.plot([], [], color="k", lw=1.0, marker="_", ms=7, label="veering: closest approach")
    return marks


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
    *,
    dimensionless: bool = False,
    mark_veerings: bool | None = None,
    ax=None,
):
    """Frequency of tracked branches against the parameter, each segment coloured by the branch's dominant
    strain-energy category there (a veering shows as the colours trading places), legend of the categories.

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
    dimensionless:
        ω instead of Hz on the frequency axis.
    mark_veerings:
        Mark each veering between drawn branches at its closest approach (``shade_veerings`` is the older
        spelling of the same switch).
    ax:
        Draw on this Axes (no bars; the legend on the Axes) instead of a new figure; returns None.
    """
    if mark_veerings is None:
        mark_veerings = shade_veerings
    if branches is None:
        branches = list(range(1, result.count + 1))
    rigid = set(result.labels[result.rigid].tolist()) if result.rigid.size else set()
    branches = [b for b in branches if b not in rigid]
    x = result.values * x_scale
    nb = len(bars)
    given = ax is not None
    with plt.rc_context(STYLE):
        if given:
            fig, bar_axes, nb, bars, path = ax.figure, [], 0, (), None
        elif nb:
            fig, axes = figure(2, nb, width=max(7.4, 1.3 * nb), height=5.4, gridspec_kw={"height_ratios": [3.2, 1]})
            axes = np.atleast_2d(axes)
            gs = axes[0, 0].get_gridspec()
            for a in axes[0]:
                a.remove()
            ax = fig.add_subplot(gs[0, :])
            bar_axes = list(axes[1])
        else:
            fig, ax = figure(width=7.4, height=4.4)
            bar_axes = []
        extra: dict[str, str] = {}
        used: list[str] = []
        ends = []  # label anchors at the right end of each branch
        for b in branches:
            f = _branch_values(result, b, dimensionless)
            dom = dominant_categories(result, b)
            bold = b in highlight
            pts = np.column_stack([x, f])
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            ok = np.isfinite(segs).all(axis=(1, 2))
            cat = [dom[j] or dom[j + 1] for j in range(len(segs))]  # the category at the segment's left end
            ax.add_collection(LineCollection(segs[ok], colors=[_color(c, extra) for c, o in zip(cat, ok) if o],
                                             linewidths=2.6 if bold else 1.3, zorder=3 if bold else 2))  # fmt: skip
            for c, o in zip(cat, ok):
                if o and c not in used:
                    used.append(c)
            if (bold or len(branches) <= 30) and np.any(np.isfinite(f)):
                j = int(np.flatnonzero(np.isfinite(f))[-1])
                ends.append(((x[j], f[j]), str(b), bold))
        finite = (
            np.concatenate([_branch_values(result, b, dimensionless) for b in branches]) if branches else np.array([0.0, 1.0])
        )
        finite = finite[np.isfinite(finite)]
        lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
        pad = 0.05 * (hi - lo or abs(hi) or 1.0)
        ax.set_ylim(lo - pad, hi + pad)
        ax.set_xlim(x.min(), x.max())
        marks = _mark_veerings(ax, result, branches, x_scale, dimensionless) if mark_veerings else []
        letters = []
        for n, ((b, value), bax) in enumerate(zip(bars, bar_axes)):
            j = int(np.argmin(np.abs(result.values - value)))
            fr = result.branch_fractions(b)
            letter = chr(ord("A") + n)
            fb = _branch_values(result, b, dimensionless)
            if np.isfinite(fb[j]):
                ax.plot(x[j], fb[j], "o", ms=4, color="k", zorder=6)
                letters.append(((x[j], fb[j]), letter))
            energy_bars(bax, {c: float(fr[c][j]) for c in fr}, f"{letter}: mode {b}\nat {x[j]:.4g}")  # two lines: side-by-side titles never run together
        ax.set_xlabel(xlabel or param_label(result.param))
        ax.set_ylabel("dimensionless natural frequency ω" if dimensionless else "natural frequency (Hz)")
        if title:
            ax.set_title(title, loc="left")
        if bar_axes:
            bar_axes[0].set_ylabel("energy fraction", fontsize=7)
        handles = [
            Line2D([], [], color=_color(c, extra), lw=2.0, label=CATEGORY_LABELS.get(c, c.replace("_", " "))) for c in used
        ]
        handles += ax.get_legend_handles_labels()[0]
        if not given:  # a figure of its own: the legend beside the axes, covering nothing
            fig.legend(handles=handles, loc="outside right upper", fontsize=7, title="dominant strain energy", title_fontsize=7)
        else:
            ax.legend(handles=handles, loc="best", fontsize=6, title="dominant strain energy", title_fontsize=6)
        # labels last, on the settled layout: letters, veerings, then branch numbers
        if letters:
            place_labels(ax, [p for p, _ in letters], [t for _, t in letters], fontsize=8, fontweight="bold")
        if marks:
            place_labels(ax, [p for p, _ in marks], [t for _, t in marks], fontsize=7, color="k")
        for bold in (True, False):
            sel = [e for e in ends if e[2] == bold]
            if sel:
                place_labels(ax, [p for p, _, _ in sel], [t for _, t, _ in sel], fontsize=7 if bold else 6.5,
                             fontweight="bold" if bold else "normal", color="0.15" if bold else "0.35")  # fmt: skip
    return None if given else _finish(fig, path)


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
    axes[-1].set_xlabel(xlabel or param_label(result.param))
    for ax in axes:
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
