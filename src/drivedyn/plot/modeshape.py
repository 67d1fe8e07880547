"""Mode shapes along both shafts: u, v and θ against x with the disks marked (Fig. 2.4)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..analysis import Modes
from ..errors import InputError
from .style import COLORS, figure, save

__all__ = ["plot_mode_shapes"]

_FIELD_STYLE = {
    "v": ("v (coupled plane)", COLORS["forward"], "-"),
    "u": ("u (uncoupled plane)", COLORS["backward"], "--"),
    "theta": ("θ (torsion)", COLORS["highlight"], "-"),
}


def plot_mode_shapes(modes: Modes, numbers: Sequence[int], path=None, stations: int = 241):
    """One row per mode (1-based numbers as reported), one column per shaft.

    Transverse fields u, v (in units of L1) on the left axis, torsion θ (rad) on a twin right
    axis; each mode is scaled so its largest field value is 1, keeping the ratio between the
    two shafts.  Disks are shaded and their centres of mass marked.  Non-spinning drives only
    (real shapes).
    """
    numbers = [int(n) for n in numbers]
    for n in numbers:
        if not 1 <= n <= modes.count:
            raise InputError("modes", n, f"a mode number within 1..{modes.count}")
    drive = modes.drive
    system, L = drive.system, drive.scales.length
    nshaft = len(system.shafts)
    fig, axes = figure(len(numbers), nshaft, width=3.4 * nshaft, height=2.0 * len(numbers) + 0.4, squeeze=False)
    for row, n in enumerate(numbers):
        k = n - 1
        xs = [np.linspace(0, s.length, stations) for s in system.shafts]
        vals = {(i, f): np.real(modes.field(n, i + 1, f, xs[i])) for i in range(nshaft) for f in ("u", "v", "theta")}
        trans = max(np.abs(vals[(i, f)]).max() for i in range(nshaft) for f in ("u", "v")) or 1.0
        tors = max(np.abs(vals[(i, "theta")]).max() for i in range(nshaft)) or 1.0
        for i, shaft in enumerate(system.shafts):
            ax = axes[row, i]
            tx = ax.twinx()
            xi = xs[i] / L
            for f in ("v", "u"):
                lab, c, ls = _FIELD_STYLE[f]
                ax.plot(xi, vals[(i, f)] / trans, color=c, ls=ls, label=lab)
            lab, c, ls = _FIELD_STYLE["theta"]
            tx.plot(xi, vals[(i, "theta")] / tors, color=c, ls=ls, lw=1.0, label=lab)
            for d in system.disks_on(shaft.name):
                a, h, hc = d.position / L, d.thickness / L, d.com_offset / L
                ax.axvspan(a, a + h, color="#d5d8dc", alpha=0.7, lw=0)
                r = drive.disc.disk_rows(d)
                q = np.real(modes.shapes[:, k])
                ax.plot([a + hc], [r["vc"] @ q / trans], "o", color=COLORS["forward"], ms=4)
                tx.plot([a + hc], [r["theta"] @ q / tors], "s", color=COLORS["highlight"], ms=4)
            ax.axhline(0, color="k", lw=0.5)
            ax.set_ylim(-1.15, 1.15)
            tx.set_ylim(-1.15, 1.15)
            ax.set_xlim(0, shaft.length / L)
            if i == 0:
                ax.set_ylabel(f"mode {n}\nω = {modes.frequencies_dimensionless[k]:.2f}")
            if i == nshaft - 1:
                tx.set_ylabel("θ (scaled)", fontsize=7)
            else:
                tx.set_yticklabels([])
            if row == 0:
                ax.set_title(f"shaft {i + 1}")
            if row == len(numbers) - 1:
                ax.set_xlabel("x / L1")
            if row == 0 and i == 0:
                h1, l1 = ax.get_legend_handles_labels()
                h2, l2 = tx.get_legend_handles_labels()
                ax.legend(h1 + h2, l1 + l2, loc="lower left", fontsize=6)
    fig.suptitle("mode shapes: transverse (left axis, scaled) and torsion (right axis, scaled); disks shaded", fontsize=8)
    if path is None:
        return fig
    save(fig, path)
    return None
