"""Campbell diagrams as an NVH engineer reads them: rpm and Hz, excitation orders, critical speeds,
operating speed with API 684 separation margins, stability as logarithmic decrement.

The diagram shows what a computed set of ``count`` modes can vouch for: above the lowest "top mode" over
the speeds the set may miss modes, so branches are cut there and the frequency axis never goes beyond it.
Critical speeds are listed in a table beside the diagram (never over the curves); the legend sits below.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.collections import LineCollection

from .labels import place_labels
from .style import COLORS, figure, save

if TYPE_CHECKING:
    from ..study.campbell import CampbellResult

__all__ = [
    "api684_margins",
    "critical_speed_rows",
    "draw_campbell",
    "draw_growth_rates",
    "frequency_limit",
    "log_decrements",
    "plot_campbell",
]

_ORDER_COLOR = "0.30"
_MESH_COLOR = "#7d3c98"
_OPERATING = "#1e8449"
_MARGIN = "#f5cba7"


def api684_margins(amplification_factor: float = math.inf) -> tuple[float, float] | None:
    """Required separation margins (below, above) as fractions of the operating speed, API 684 SP6.8.2.10.

    Below the minimum operating speed ``min(16, 17·(1 − 1/(AF − 1.5)))`` %, above the maximum continuous
    speed ``min(26, 10 + 17·(1 − 1/(AF − 1.5)))`` %; no margin when AF < 2.5. An undamped analysis knows
    no AF: the limit AF → ∞ (16 %, 26 %) is the conservative reading.
    """
    if amplification_factor < 2.5:
        return None
    base = 17.0 if math.isinf(amplification_factor) else 17.0 * (1 - 1 / (amplification_factor - 1.5))
    return min(16.0, base) / 100, min(26.0, 10.0 + base) / 100


def log_decrements(result) -> np.ndarray:
    """Logarithmic decrement δ = −2π·Re λ/|Im λ| of every mode (sorted order, like the frequencies)."""
    lam = np.asarray(result.eigenvalues)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(lam.imag) > 0, -2 * np.pi * lam.real / np.abs(lam.imag), np.nan)


@dataclass
class _Axes:
    """The result's speeds and frequencies in the units drawn, and their names."""

    x: np.ndarray  # (n_speeds,)
    f: np.ndarray  # (n_speeds, count), branch order
    per_speed_unit: float  # plotted frequency per (plotted speed × order): 1/60 for rpm→Hz, 1 dimensionless
    xlabel: str
    ylabel: str
    xunit: str
    yunit: str


def _units(result, dimensionless: bool) -> _Axes:
    if dimensionless:
        return _Axes(result.speeds_dimensionless, result.tracked(result.frequencies_dimensionless), 1.0,
                     "dimensionless speed Ω of shaft 1", "dimensionless natural frequency ω", "", "")  # fmt: skip
    # ω in Hz per (Ω in rpm): both scale with the same time unit, so an order line n·Ω is n·rpm/60 Hz
    return _Axes(result.speeds_rpm, result.tracked(result.frequencies_hz), 1 / 60,
                 "shaft-1 speed (rpm)", "natural frequency (Hz)", " rpm", " Hz")  # fmt: skip


def _branches(result, modes: Iterable[int] | None) -> list[int]:
    nr = int(result.rigid.sum())
    if modes is None:
        return list(range(nr + 1, result.count + 1))
    return [int(m) for m in modes if nr < int(m) <= result.count]


def _orders(result, orders: Sequence[float] | None) -> Sequence[float]:
    """The n× lines drawn: those asked, else those whose crossings the result solved."""
    return tuple(getattr(result, "orders", (1,))) if orders is None else orders


def _order_lines(result, orders: Sequence[float] | None) -> list[tuple[float, str, str]]:
    """(frequency per unit of shaft-1 speed, label, kind) of every excitation line: n× per spinning shaft, mesh order."""
    out = []
    orders = _orders(result, orders)
    ratios = [abs(r) for r in result.drive.system.speed_ratios()]
    spinning = [(i, r) for i, r in enumerate(ratios) if r > 0]
    for n in orders:
        for i, r in spinning:
            name = f"{n:g}×" if len(spinning) == 1 or i == 0 else f"{n:g}× shaft {i + 1}"
            out.append((n * r, name, "order"))
    if result.teeth:
        out.append((float(result.teeth), f"mesh {result.teeth}×", "mesh"))
    merged: dict[float, tuple[float, str, str]] = {}  # coincident lines (2× of a half-speed shaft is 1×) drawn once
    for k, name, kind in out:
        key = round(k, 9)
        if key in merged:
            k0, name0, kind0 = merged[key]
            merged[key] = (k0, f"{name0} = {name}", "mesh" if "mesh" in (kind, kind0) else kind0)
        else:
            merged[key] = (k, name, kind)
    return list(merged.values())


def _ceiling(result, u: _Axes) -> float:
    """Highest frequency below which the computed set holds every mode at every speed."""
    sorted_f = u.f.max(axis=1)
    return float(np.nanmin(sorted_f)) if sorted_f.size else float("nan")


#: the default frequency axis shows at least this many elastic branches (where the set has them)
MIN_BRANCHES = 6


def frequency_limit(result, modes=None, *, dimensionless: bool = False, orders: Sequence[float] | None = None) -> float:
    """The default top of the frequency axis: the requested modes' highest frequency (+5 %), otherwise 1.25× the
    top excitation line at the top speed, at least the first :data:`MIN_BRANCHES` elastic branches, never above
    what the set covers."""
    u = _units(result, dimensionless)
    ceiling = _ceiling(result, u)
    branches = _branches(result, modes)
    if modes is not None and branches:
        top = 1.05 * float(np.nanmax(u.f[:, [b - 1 for b in branches]]))
    else:
        lines = [k for k, _, _ in _order_lines(result, orders)] or [1.0]
        top = 1.25 * max(lines) * float(np.max(u.x)) * u.per_speed_unit
        if branches:  # a diagram of excitation lines alone reads nothing: show the lowest branches too
            shown = branches[: MIN_BRANCHES]
            top = max(top, 1.05 * float(np.nanmax(u.f[:, [b - 1 for b in shown]])))
    return min(top, 1.02 * ceiling) if np.isfinite(ceiling) else top


def draw_campbell(
    ax,
    result: CampbellResult,
    modes: Iterable[int] | None = None,
    *,
    dimensionless: bool = False,
    hz: bool | None = None,
    orders: Sequence[float] | None = None,
    lines: bool | None = None,
    frequency_limit_value: float | None = None,
    operating_speed: float | tuple[float, float] | None = None,
    color_by: str = "whirl",
    log_decrement: np.ndarray | None = None,
    label_modes: bool = True,
    show_critical: bool = True,
    show_unstable: bool = True,
    legend: bool | str = True,
    table_ax=None,
    growth_ax=None,
) -> list[dict]:
    """Draw the branches, excitation lines, critical speeds and operating speed on ``ax``.

    ``dimensionless``: Ω and ω instead of rpm and Hz (``hz`` is the older spelling: ``hz=False`` means
    dimensionless). ``modes``: tracked branch labels (mode numbers at the first speed; mode 1, the rigid
    rotation, is never drawn). ``orders``: the n× lines drawn per spinning shaft (fixed frame; default: the
    result's ``orders``, 1× unless asked; ``lines=False`` draws none); the mesh-order line is drawn when the
    result has ``teeth``.
    ``frequency_limit_value``: top of the frequency axis (default :func:`frequency_limit`).
    ``operating_speed``: a speed or a (min, max) range in the plotted speed unit; drawn with the API 684
    separation-margin bands (AF unknown: 16 % below, 26 % above). ``color_by``: ``"whirl"`` (forward,
    backward, not whirling) or ``"log_decrement"`` (``log_decrement`` values in sorted-mode order, shape
    of the frequencies; default from the eigenvalues, δ = −2π·Re λ/|Im λ|).

    ``legend``: True (on the axes, where it covers least), ``"figure"`` (below the figure) or False.
    ``table_ax``, ``growth_ax``: Axes for the critical-speed table and the growth-rate panel, drawn before the
    labels are placed (labels are placed last, on the final layout).

    Returns the critical speeds drawn, numbered as marked, with their separation margin when an operating
    speed is given: dicts of ``n, speed, frequency, mode, branch, kind, whirl, margin, required, clear``.
    """
    if hz is not None:
        dimensionless = not hz
    u = _units(result, dimensionless)
    x = u.x
    inertial = result.drive.formulation == "inertial"
    branches = _branches(result, modes)
    top = frequency_limit_value if frequency_limit_value is not None else frequency_limit(
        result, modes, dimensionless=dimensionless, orders=orders)  # fmt: skip
    ceiling = _ceiling(result, u)
    if show_unstable:
        for r in result.unstable_ranges:
            a, b = _to_x(result, [r["start"], r["end"]], dimensionless)
            ax.axvspan(a, b, color=COLORS["unstable"], alpha=0.6, lw=0, zorder=0)
            ax.plot([], [], color=COLORS["unstable"], lw=6, label="unstable (growth rate > 0)")
    _operating(ax, operating_speed, u)
    whirl = result.tracked(result.whirl)
    if color_by == "log_decrement":
        delta = result.tracked(log_decrements(result) if log_decrement is None else np.asarray(log_decrement, float))
        norm, cmap = _delta_norm(delta[:, [b - 1 for b in branches]] if branches else delta)
    elif color_by != "whirl":
        from ..errors import InputError

        raise InputError("color_by", color_by, "'whirl' or 'log_decrement'")
    ends = []
    for b in branches:
        y = np.where(u.f[:, b - 1] <= ceiling * (1 + 1e-9), u.f[:, b - 1], np.nan)  # cut where the set is incomplete
        pts = np.column_stack([x, y])
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        ok = np.isfinite(segs).all(axis=(1, 2))
        if color_by == "log_decrement":
            d = 0.5 * (delta[1:, b - 1] + delta[:-1, b - 1])
            lc = LineCollection(segs[ok], cmap=cmap, norm=norm, linewidths=1.6)
            lc.set_array(d[ok])
        else:
            w = whirl[1:, b - 1]  # the label at the segment's right end (Ω = 0 has none)
            cols = [COLORS.get(str(v), COLORS["neutral"]) if (v and inertial) else COLORS["neutral"] for v in w[ok]]
            lc = LineCollection(segs[ok], colors=cols, linewidths=1.3)
        # segments drawn one by one are pixel-snapped one by one: a nearly level branch showed one-pixel
        # steps at the joins; round caps close the joins of segments of different colours
        lc.set_snap(False)
        lc.set_capstyle("round")
        ax.add_collection(lc)
        inside = np.flatnonzero(np.isfinite(y) & (y <= top))
        if label_modes and inside.size:
            j = int(inside[-1])
            ends.append(((x[j], y[j]), str(b)))
    ax.set_xlim(x[0], x[-1])
    ax.set_ylim(0, top)
    # excitation lines: drawn to the edge of the view, labelled where they leave it
    xs = np.array([x[0], x[-1]])
    line_labels = []
    if lines is None or lines:
        for k, name, kind in _order_lines(result, _orders(result, orders) if (lines or (lines is None and inertial)) else ()):
            slope = k * u.per_speed_unit
            color = _MESH_COLOR if kind == "mesh" else _ORDER_COLOR
            ax.plot(xs, slope * xs, ls="-." if kind == "mesh" else "--", lw=1.0, color=color, zorder=1.5)
            xe = min(x[-1], top / slope) if slope > 0 else x[-1]
            line_labels.append(((xe, slope * xe), name, color))
    if inertial and color_by == "whirl":
        ax.plot([], [], color=COLORS["forward"], label="forward whirl")
        ax.plot([], [], color=COLORS["backward"], label="backward whirl")
        ax.plot([], [], color=COLORS["neutral"], label="not whirling")
    crit = (
        critical_speed_rows(result, dimensionless=dimensionless, top=top, operating_speed=operating_speed)
        if show_critical
        else []
    )
    if crit:
        bw = [c for c in crit if c["whirl"] == "backward"]  # excited through anisotropic bearings: marked apart
        fw = [c for c in crit if c["whirl"] != "backward"]
        label = "critical speed" + (" (numbered in the table)" if table_ax is not None else "")
        if fw:
            ax.plot([c["speed"] for c in fw], [c["frequency"] for c in fw], "o", ms=5, mfc="white", mec="k", mew=1.0, zorder=4, label=label)
        if bw:
            ax.plot([c["speed"] for c in bw], [c["frequency"] for c in bw], "s", ms=5, mfc="white", mec=COLORS["backward"], mew=1.2,
                    zorder=4, label=label.replace("critical speed", "critical speed, backward whirl"))  # fmt: skip
    ax.set_xlabel(u.xlabel)
    ax.set_ylabel(u.ylabel)
    if color_by == "log_decrement":
        cb = ax.figure.colorbar(LineCollection([], cmap=cmap, norm=norm), ax=ax, pad=0.01, shrink=0.85, aspect=35)
        cb.set_label("logarithmic decrement δ")
    if table_ax is not None:
        draw_table(table_ax, crit, u.xunit, u.yunit)
    if growth_ax is not None:
        draw_growth_rates(growth_ax, result, modes, dimensionless=dimensionless)
        growth_ax.set_xlim(ax.get_xlim())
        ax.set_xlabel("")
    handles, names = ax.get_legend_handles_labels()
    if legend == "figure" and handles:  # below the diagram, where it covers nothing
        ax.figure.legend(handles, names, loc="outside lower center", ncol=min(4, len(handles)), fontsize=7)
    elif legend and handles:
        ax.legend(loc="best", fontsize=7)
    # every text placed last, on the settled layout: line names first (they sit at the edges), then modes, criticals
    for p, name, color in line_labels:
        place_labels(ax, [p], [name], color=color, fontsize=7, fontweight="bold")
    if ends:
        place_labels(ax, [p for p, _ in ends], [t for _, t in ends], fontsize=6.5, color="0.25")
    if crit:
        place_labels(ax, [(c["speed"], c["frequency"]) for c in crit], [str(c["n"]) for c in crit], fontsize=6.5,
                     fontweight="bold")  # fmt: skip
    return crit


def _to_x(result, speeds_dimensionless, dimensionless: bool) -> list[float]:
    if dimensionless:
        return [float(s) for s in speeds_dimensionless]
    return [float(v) for v in result.drive.scales.speed_rad_s(np.asarray(speeds_dimensionless, float)) * 60 / (2 * math.pi)]


def _operating(ax, operating_speed, u: _Axes):
    """Draw the operating speed (or range) and its API 684 margin bands; return (lo, hi) or None."""
    if operating_speed is None:
        return None
    lo, hi = (operating_speed, operating_speed) if np.isscalar(operating_speed) else tuple(operating_speed)
    lo, hi = float(lo), float(hi)
    below, above = api684_margins()
    ax.axvspan(lo * (1 - below), lo, color=_MARGIN, alpha=0.55, lw=0, zorder=0)
    ax.axvspan(hi, hi * (1 + above), color=_MARGIN, alpha=0.55, lw=0, zorder=0)
    if hi > lo:
        ax.axvspan(lo, hi, color=_OPERATING, alpha=0.12, lw=0, zorder=0)
    for v in {lo, hi}:
        ax.axvline(v, color=_OPERATING, lw=1.4, zorder=1)
    what = f"{lo:.5g}{u.xunit}" if hi == lo else f"{lo:.5g}–{hi:.5g}{u.xunit}"
    ax.plot([], [], color=_OPERATING, lw=1.4, label=f"operating speed {what}")
    ax.plot([], [], color=_MARGIN, lw=6, label=f"API 684 separation margin (−{100 * below:.0f} %, +{100 * above:.0f} %)")
    return lo, hi


def critical_speed_rows(
    result, *, dimensionless: bool = False, top: float = math.inf, operating_speed: float | tuple[float, float] | None = None
) -> list[dict]:
    """The critical speeds within the result's speeds and below ``top`` (plotted units), numbered in speed order,
    with the separation margin to the operating speed (or range) and the API 684 requirement.

    The requirement follows each critical speed's amplification factor AF ≈ π/δ (δ the crossing mode's log
    decrement, :attr:`CriticalSpeed.amplification_factor`): an undamped drive has AF → ∞ (16 % below, 26 %
    above); AF < 2.5 (critically damped) needs no margin.

    Keys: ``n, speed, frequency, mode, branch, kind`` (short text), ``code`` (the result's kind), ``shaft, whirl``,
    ``log_decrement``, ``af`` (inf when undamped) and, with an operating speed, ``margin`` and ``required``
    (fractions of the operating speed the critical must clear; 0 when AF < 2.5) and ``clear`` (margin >= required).
    """
    u = _units(result, dimensionless)
    bands = None
    if operating_speed is not None:
        bands = (float(operating_speed),) * 2 if np.isscalar(operating_speed) else tuple(float(v) for v in operating_speed)
    rows = []
    kinds = {"zero_frequency": "ω = 0 (rot. frame)", "1x": "1× shaft {shaft}", "order": "{order:g}× shaft {shaft}", "mesh_order": "mesh order"}
    for c in sorted(result.critical_speeds, key=lambda c: c.speed_dimensionless):
        s = c.speed_dimensionless if dimensionless else c.speed_rpm
        f = c.frequency_dimensionless if dimensionless else c.frequency_hz
        if not (u.x[0] <= s <= u.x[-1] and f <= top):
            continue
        order = getattr(c, "order", None) or 1.0
        af = float(getattr(c, "amplification_factor", math.inf))
        row = {"n": len(rows) + 1, "speed": float(s), "frequency": float(f), "mode": c.mode, "branch": c.branch,
               "kind": kinds.get(c.kind, c.kind).format(shaft=c.shaft, order=order) + (" backward" if c.whirl == "backward" else ""),
               "code": c.kind, "shaft": c.shaft,
               "whirl": c.whirl or "-", "log_decrement": getattr(c, "log_decrement", None), "af": af}  # fmt: skip
        below, above = api684_margins(af) or (0.0, 0.0)
        if bands is not None:
            lo, hi = bands
            if s < lo:  # margin as a fraction of the operating speed it must clear (API 617 convention)
                row.update(margin=(lo - s) / lo, required=below)
            elif s > hi:
                row.update(margin=(s - hi) / hi, required=above)
            else:
                row.update(margin=0.0, required=below)
            row["clear"] = row["margin"] >= row["required"]
        rows.append(row)
    return rows


#: |δ| below this is the round-off of an undamped mode (δ ~ 1e-11), not an instability to paint red
_DELTA_ROUNDOFF = 1e-6


def _delta_norm(delta: np.ndarray):
    import matplotlib.colors as mcolors
    import matplotlib.pyplot as plt

    finite = delta[np.isfinite(delta)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 0.0)
    if lo < -_DELTA_ROUNDOFF:  # unstable below zero: a diverging map centred on the stability boundary
        return mcolors.TwoSlopeNorm(vmin=lo, vcenter=0.0, vmax=max(hi, _DELTA_ROUNDOFF)), plt.get_cmap("RdYlGn")
    # stable (or undamped: δ = 0 to round-off): from 0 to the largest δ, at least to 0.1 (API 617's level-I
    # stability threshold), so that an undamped drive reads "δ = 0", not a colour bar of round-off
    return mcolors.Normalize(0.0, max(hi, 0.1)), plt.get_cmap("viridis")


def draw_table(tax, crit: list[dict], u_speed: str, u_freq: str, *, max_rows: int = 16) -> None:
    """The critical-speed table on its own (axis-less) Axes beside the diagram."""
    tax.axis("off")
    if not crit:
        tax.text(0.0, 1.0, "no critical speed\nin the range shown", va="top", fontsize=7, transform=tax.transAxes)
        return
    margin = "margin" in crit[0]
    head = [
        "#",
        f"speed{u_speed and ' (' + u_speed.strip() + ')'}",
        f"f{u_freq and ' (' + u_freq.strip() + ')'}",
        "mode",
        "excitation",
    ]
    if margin:
        head += ["AF", "SM (%)", "req. (%)", "API 684"]
    cells = []
    for c in crit[:max_rows]:
        row = [str(c["n"]), f"{c['speed']:.5g}", f"{c['frequency']:.4g}", str(c["mode"]), c["kind"]]
        if margin:
            af = c.get("af", math.inf)
            row.append("∞" if math.isinf(af) else f"{af:.3g}")
            row += [f"{100 * c['margin']:.0f}", f"{100 * c['required']:.0f}", "clear" if c["clear"] else "INSIDE"]
        cells.append(row)
    if len(crit) > max_rows:
        cells.append(["…", f"{len(crit) - max_rows} more", "", "", ""] + ([""] * 4 if margin else []))
    table = tax.table(cellText=cells, colLabels=head, loc="upper center", cellLoc="left", edges="horizontal")
    table.auto_set_font_size(False)
    table.set_fontsize(6.5)
    table.auto_set_column_width(list(range(len(head))))
    for (r, _), cell in table.get_celld().items():
        cell.set_height(0.045)
        if r == 0 or cell.get_text().get_text() == "INSIDE":
            cell.set_text_props(fontweight="bold")
    tax.set_title("critical speeds" + (" and separation margins SM" if margin else ""), fontsize=8)


def draw_growth_rates(
    ax, result, modes: Iterable[int] | None = None, *, dimensionless: bool = False, hz: bool | None = None
) -> None:
    """Growth rates Re λ of the branches over speed (Fig. 3.6), unstable ranges shaded."""
    if hz is not None:
        dimensionless = not hz
    u = _units(result, dimensionless)
    g = result.tracked(result.growth_rates_dimensionless)
    if not dimensionless:
        g = g / result.drive.scales.time  # Re λ in 1/s
    for r in result.unstable_ranges:
        a, b = _to_x(result, [r["start"], r["end"]], dimensionless)
        ax.axvspan(a, b, color=COLORS["unstable"], alpha=0.6, lw=0, zorder=0)
    for b in _branches(result, modes):
        ax.plot(u.x, g[:, b - 1], color=COLORS["neutral"], lw=1.0)
    ax.axhline(0, color="0.2", lw=0.6)
    ax.set_xlim(u.x[0], u.x[-1])
    ax.set_xlabel(u.xlabel)
    ax.set_ylabel("growth rate Re λ" + (" (dimensionless)" if dimensionless else " (1/s)"))


def plot_campbell(
    result: CampbellResult,
    path=None,
    *,
    modes: Iterable[int] | None = None,
    dimensionless: bool = False,
    hz: bool | None = None,
    orders: Sequence[float] | None = None,
    frequency_limit_value: float | None = None,
    operating_speed: float | tuple[float, float] | None = None,
    color_by: str = "whirl",
    log_decrement: np.ndarray | None = None,
    growth: bool | None = None,
    title: str | None = None,
):
    """A Campbell diagram with its critical-speed table beside it, saved if ``path``; returns the figure.

    Options as :func:`draw_campbell`; ``growth``: add the growth-rate panel (Fig. 3.6), by default when any
    mode is unstable.
    """
    if hz is not None:
        dimensionless = not hz
    if growth is None:
        growth = bool(result.unstable_ranges)
    fig, axes = figure(2 if growth else 1, 2, width=10.0, height=6.6 if growth else 5.0, squeeze=False,
                       gridspec_kw={"width_ratios": [3.0, 1.25], **({"height_ratios": [3, 1]} if growth else {})})  # fmt: skip
    ax, tax = axes[0]
    if growth:
        axes[1, 1].axis("off")
    ax.set_title(title or f"{result.drive.system.name}: Campbell diagram ({result.drive.formulation} formulation)", loc="left")
    draw_campbell(ax, result, modes, dimensionless=dimensionless, orders=orders, frequency_limit_value=frequency_limit_value,
                  operating_speed=operating_speed, color_by=color_by, log_decrement=log_decrement, table_ax=tax,
                  growth_ax=axes[1, 0] if growth else None, legend="figure")  # fmt: skip
    if path is not None:
        save(fig, path)
    return fig
