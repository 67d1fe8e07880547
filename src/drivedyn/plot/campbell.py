"""Campbell diagrams: natural frequencies (and growth rates) of tracked branches over speed."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
from matplotlib.collections import LineCollection

from .style import COLORS, figure, save

__all__ = ["draw_campbell", "draw_growth_rates", "plot_campbell"]


def _axes_values(result, hz: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x speeds, y frequencies (n_speeds, count) in branch order, growth rates in branch order)."""
    x = result.speeds_rpm if hz else result.speeds_dimensionless
    f = result.frequencies_hz if hz else result.frequencies_dimensionless
    return x, result.tracked(f), result.tracked(result.growth_rates_dimensionless)


def _branches(result, modes: Iterable[int] | None) -> list[int]:
    nr = int(result.rigid.sum())
    if modes is None:
        return list(range(nr + 1, result.count + 1))
    return [int(m) for m in modes if nr < int(m) <= result.count]


def draw_campbell(
    ax,
    result,
    modes: Iterable[int] | None = None,
    *,
    hz: bool = False,
    lines: bool | None = None,
    label_modes: bool = True,
    show_critical: bool = True,
    show_unstable: bool = True,
) -> None:
    """Draw frequency branches on ``ax``.

    ``modes`` are tracked branch labels (the mode numbers at the first speed; the rigid-body mode
    is mode 1 and never drawn).  In the inertial formulation each segment is coloured by its whirl
    (forward, backward); excitation lines are each spinning shaft's 1× line and, when the result
    has ``teeth``, the mesh-order line; critical speeds are marked and listed in the legend.
    """
    x, f, _ = _axes_values(result, hz)
    whirl = result.tracked(result.whirl)
    inertial = result.drive.formulation == "inertial"
    if show_unstable:
        for u in result.unstable_ranges:
            a, b = u["start"], u["end"]
            if hz:
                a, b = (float(v) for v in _rpm(result, [a, b]))
            ax.axvspan(a, b, color=COLORS["unstable"], alpha=0.6, lw=0, zorder=0)
    for b in _branches(result, modes):
        y = f[:, b - 1]
        if inertial:
            pts = np.column_stack([x, y])
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            w = whirl[1:, b - 1]  # the label at the segment's right end (Ω = 0 has none)
            cols = [COLORS.get(str(v), COLORS["neutral"]) if v else COLORS["neutral"] for v in w]
            ax.add_collection(LineCollection(segs, colors=cols, linewidths=1.3))
        else:
            ax.plot(x, y, color=COLORS["neutral"], lw=1.2)
        if label_modes:
            ax.annotate(
                str(b),
                (x[0], y[0]),
                xytext=(-3, 0),
                textcoords="offset points",
                ha="right",
                va="center",
                fontsize=6,
                color="0.35",
            )
    ax.set_xlim(x[0], x[-1])
    if lines is None:  # 1× lines belong to the fixed frame; the mesh order to both
        lines = inertial
    top = np.nanmax(f[:, [b - 1 for b in _branches(result, modes)]]) if _branches(result, modes) else 1.0
    xs = np.array([x[0], x[-1]])
    ws = np.array([result.speeds_dimensionless[0], result.speeds_dimensionless[-1]])
    if lines:
        spin = [abs(r) for r in result.drive.system.speed_ratios()]
        for i, r in enumerate(spin):
            if r == 0:
                continue
            y = _freq(result, r * ws, hz)
            ax.plot(
                xs,
                y,
                ls="--",
                lw=0.9,
                color=COLORS["excitation"],
                label=f"1× shaft {i + 1}" if i == 0 else f"1× shaft {i + 1} (Ω·{r:.3g})",
            )
    if result.teeth:
        ax.plot(
            xs,
            _freq(result, result.teeth * ws, hz),
            ls="-.",
            lw=0.9,
            color=COLORS["excitation"],
            label=f"mesh order {result.teeth}×",
        )
    if inertial:
        ax.plot([], [], color=COLORS["forward"], label="forward whirl")
        ax.plot([], [], color=COLORS["backward"], label="backward whirl")
    if show_critical and result.critical_speeds:
        cs = result.critical_speeds
        xs = [c.speed_rpm if hz else c.speed_dimensionless for c in cs]
        ys = [c.frequency_hz if hz else c.frequency_dimensionless for c in cs]
        ax.plot(xs, ys, "o", ms=4, mfc="none", color=COLORS["highlight"], label=f"critical speeds ({len(cs)})")
        for v in xs:
            ax.axvline(v, color=COLORS["highlight"], lw=0.6, ls=":")
        kind = {"zero_frequency": "ω = 0", "1x": "1× fwd, shaft {}", "mesh_order": "mesh order"}
        rows = [f"{x:.5g}{' rpm' if hz else ''}: mode {c.mode}, " + kind[c.kind].format(c.shaft) for x, c in zip(xs, cs)]
        if len(rows) > 8:
            rows = rows[:7] + [f"… {len(rows) - 7} more"]
        ax.text(0.99, 0.02, "critical speeds\n" + "\n".join(rows), transform=ax.transAxes, ha="right", va="bottom", fontsize=6,
                bbox={"boxstyle": "round", "fc": "white", "ec": "0.8", "alpha": 0.9})  # fmt: skip
    ax.set_ylim(0, top * 1.05)
    ax.set_xlabel("shaft-1 speed (rpm)" if hz else "dimensionless speed Ω")
    ax.set_ylabel("natural frequency (Hz)" if hz else "dimensionless natural frequency ω")
    ax.legend(loc="upper left", fontsize=7)


def draw_growth_rates(ax, result, modes: Iterable[int] | None = None, *, hz: bool = False) -> None:
    """Growth rates Re λ of the branches over speed (Fig. 3.6), unstable ranges shaded."""
    x, _, g = _axes_values(result, hz)
    for u in result.unstable_ranges:
        a, b = (u["start"], u["end"]) if not hz else tuple(float(v) for v in _rpm(result, [u["start"], u["end"]]))
        ax.axvspan(a, b, color=COLORS["unstable"], alpha=0.6, lw=0, zorder=0)
    for b in _branches(result, modes):
        ax.plot(x, g[:, b - 1], color=COLORS["neutral"], lw=1.0)
    ax.axhline(0, color="0.2", lw=0.6)
    ax.set_xlim(x[0], x[-1])
    ax.set_xlabel("shaft-1 speed (rpm)" if hz else "dimensionless speed Ω")
    ax.set_ylabel("growth rate Re λ (dimensionless)")


def plot_campbell(
    result,
    path=None,
    *,
    modes: Iterable[int] | None = None,
    hz: bool = False,
    growth: bool | None = None,
    title: str | None = None,
):
    """A Campbell diagram, saved if ``path``.

    ``growth``: add the growth-rate panel (Fig. 3.6); by default when any mode is unstable or the
    formulation is the dissertation's.
    """
    if growth is None:
        growth = bool(result.unstable_ranges) or result.drive.formulation == "dissertation"
    if growth:
        fig, (ax, axg) = figure(2, 1, width=6.4, height=6.4, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    else:
        fig, ax = figure()
        axg = None
    draw_campbell(ax, result, modes, hz=hz)
    if axg is not None:
        draw_growth_rates(axg, result, modes, hz=hz)
        ax.set_xlabel("")
    ax.set_title(title or f"{result.drive.system.name}: Campbell diagram ({result.drive.formulation} formulation)")
    if path is not None:
        save(fig, path)
    return fig


def _freq(result, omega_dimensionless, hz: bool):
    return result.drive.scales.frequency_hz(np.asarray(omega_dimensionless)) if hz else np.asarray(omega_dimensionless)


def _rpm(result, speeds):
    from ..study.campbell import speeds_to_rpm

    return speeds_to_rpm(result.drive, speeds)
