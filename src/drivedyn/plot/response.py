"""Forced response to loaded static transmission error (Figs. 2.12–2.14).

Panels: (a) disk 1 and (b) disk 2 — torsion θ (rad) and centre-of-mass deflection in the
coupled plane vc (L1), both in dB (20·log10 of the dimensionless amplitude); (c) mesh
deflection δ (L1); (d) mesh force km·δ (E1·Isy1/L1²).  The STE amplitude E0 (in L1) is stated
in every figure: the dissertation's Figs. 2.12–2.13 mesh panels fit E0 ≈ 1e-3 (see
docs/verification.md).
"""

from __future__ import annotations

from collections.abc import Sequence

from ..analysis import STE, Drive, Response
from .style import figure, save

__all__ = ["approximation_responses", "plot_mode_approximations", "plot_ste_response", "ste_responses"]

_PANELS = (
    ("(a) disk 1", ("disk1_torsion", "disk1_deflection_coupled"), True),
    ("(b) disk 2", ("disk2_torsion", "disk2_deflection_coupled"), True),
    ("(c) mesh deflection", ("mesh_deflection",), False),
    ("(d) mesh force", ("mesh_force",), False),
)
_SHORT = {"disk1_torsion": "θ1", "disk2_torsion": "θ2", "disk1_deflection_coupled": "vc1", "disk2_deflection_coupled": "vc2"}
_UNIT = {"mesh_deflection": "δ (L1)", "mesh_force": "km·δ (E1·Isy1/L1²)"}


def ste_responses(
    drive: Drive, frequencies, dampings: Sequence[float] = (0.01, 0.02, 0.04), amplitude: float = 1e-3
) -> dict[float, Response]:
    """Full modal-superposition responses to STE of amplitude E0 for each damping ratio."""
    return {z: drive.response(STE(amplitude_dimensionless=amplitude), frequencies, z) for z in dampings}


def approximation_responses(
    drive: Drive, frequencies, damping: float, modes: Sequence[int] = (20, 22, 26), amplitude: float = 1e-3
) -> dict[str, Response]:
    """Full response and the 1-, 2-, 3-… mode approximations with modes[:1], modes[:2], …"""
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
