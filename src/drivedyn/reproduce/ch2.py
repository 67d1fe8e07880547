"""Regenerate the Chapter 2 figures (2.4–2.14) and compare with what the dissertation states.

``run(out_dir)`` writes PNG figures, ``claims.json`` and ``report.md`` (rendered from the claims)
into ``out_dir`` and returns the report's lines.  Every number is computed here; the
dissertation's values are quoted from its text and figures (see ../shared/CLAIMS.md, Chapter 2);
every verdict is computed by :func:`drivedyn.reproduce.claims.verdict`.

Each figure is drawn in the reading that fits the dissertation's axes, named on the panel:
Figs. 2.6/2.8/2.10 plot the absolute modal energy of the mass-normalised mode (½·km·δ², …; the
energies of a mode sum to ω²/2), Figs. 2.12–2.14 use the STE amplitude E0 of each panel
(``PANEL_E0``) and the pitch-line reading R·θ of the disk torsion, on the seed's axis ranges;
data outside them is clipped and listed in claims.json.
"""

from __future__ import annotations

import itertools
import math
import sys
import time
from pathlib import Path

import numpy as np

from ..analysis import Drive
from ..presets import PRESETS
from ..scales import dimensionless_groups
from ..study.sweep import SweepResult, preset_factory, sweep
from ..study.tracking import mac_matrix
from .claims import Claim, axis_claim, clipped_section, printed, read_off, render, write

__all__ = ["FIGURES", "PANEL_E0", "SEED_AXES", "run"]

FIGURES = (
    "fig2_04_mode_shapes.png",
    "fig2_05_km_frequencies.png",
    "fig2_06_km_mesh_energy.png",
    "fig2_07_K1_frequencies.png",
    "fig2_08_K1_torsion_energy.png",
    "fig2_09_K8_frequencies.png",
    "fig2_10_K8_bending_energy.png",
    "fig2_11_lengths.png",
    "fig2_12_ste_response.png",
    "fig2_13_approximations_zeta4.png",
    "fig2_14_approximations_zeta05.png",
)

KEY = (20, 22, 26)  # the dissertation's example modes
KM_END = 7122.0  # the km axis of Figs. 2.5/2.6 ends at 7122 (ticks every 7122/7)
KM_STATED = {20: 1933, 22: 2544, 26: 4070}  # steepest slope / peak mesh energy, §2.5.1
# the seed's axis ranges (read from the figures' tick labels)
SEED_AXES = {
    "2.6": (0.0, 25e3), "2.8": (0.0, 3e4), "2.10": (0.0, 3e4),
    "2.12a": (-10.0, 20.0), "2.12b": (-20.0, 20.0), "2.12c": (0.0, 30e-3), "2.12d": (0.0, 70.0),
    "2.13a": (-15.0, 15.0), "2.13b": (-15.0, 15.0), "2.13c": (0.0, 8e-3), "2.13d": (0.0, 20.0),
    "2.14a": (-15.0, 25.0), "2.14b": (-25.0, 25.0), "2.14c": (0.0, 60.0), "2.14d": (0.0, 0.14e6),
}  # fmt: skip
SEED_TICK = {"2.12c": 5e-3, "2.12d": 10.0, "2.13c": 1e-3, "2.13d": 2.0, "2.14c": 10.0, "2.14d": 0.02e6}
# the STE amplitude E0 (L1) whose response fits each panel: the dB panels and Fig. 2.14 fit E0 = 1,
# the mesh panels of Figs. 2.12/2.13 E0 = 1e-3 (checked by the axis claims of the report)
PANEL_E0 = {f"{f}{p}": (1e-3 if f in ("2.12", "2.13") and p in "cd" else 1.0) for f in ("2.12", "2.13", "2.14") for p in "abcd"}
P_RANGE = (160.0, 250.0)


def _peak(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Location and value of the maximum of sampled y(x), refined by a parabola through 3 points."""
    ok = np.isfinite(y)
    j = int(np.nanargmax(np.where(ok, y, -np.inf)))
    if 0 < j < x.size - 1 and ok[j - 1] and ok[j + 1]:
        y0, y1, y2 = y[j - 1], y[j], y[j + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            t = 0.5 * (y0 - y2) / den  # offset in steps, within (-1, 1)
            h = x[j + 1] - x[j]
            return float(x[j] + t * h), float(y1 - 0.25 * (y0 - y2) * t)
    return float(x[j]), float(y[j])


def _say(progress: bool, msg: str) -> None:
    if progress:
        print(f"reproduce ch2: {msg}", file=sys.stderr, flush=True)


def _veering_claim(res: SweepResult, pair: tuple[int, int], stated: tuple[float, float], param: str, axis) -> Claim:
    """The closest approach of a tracked pair against the range the text gives for the veering."""
    vs = res.veerings_between(*pair)
    cid = f"{param}-veering-{pair[0]}-{pair[1]}"
    q = f"{param} of the closest approach of modes {pair[0]} and {pair[1]}"
    if not vs:
        return Claim(cid, "", q, list(stated), None, read_off(*axis), "not detected between these branches")
    v = min(vs, key=lambda v: v.gap)
    ex = res.exchange_interval(v)
    note = (f"gap {v.gap:.1f} ({100 * v.relative_gap:.1f} %); character exchange (10→90 %) over {param} "
            f"{ex[0]:.3g}…{ex[1]:.3g}")  # fmt: skip
    return Claim(cid, "", q, list(stated), v.value, read_off(*axis), note, extra={"exchange_interval": list(ex)})


def _branch_by_shape(res: SweepResult, j: int, sig: np.ndarray) -> int:
    """The tracked branch at point j whose shape best matches the signature ``sig``."""
    mac = mac_matrix(sig[:, None], res.physical_signatures(j))[0]
    return int(res.labels_solved[j, int(np.argmax(mac))])


def _fig_energy(res: SweepResult, category: str, x_scale: float, xlabel: str, fig_id: str, title: str, path) -> None:
    """Absolute modal energy ½φᵀK_cφ of the mass-normalised modes 20, 22, 26 on the seed's axis
    (top; ▼ maxima), and the same as a fraction of the mode's strain energy (bottom)."""
    from ..plot.style import figure, save

    x = res.values * x_scale
    fig, axes = figure(2, 1, height=5.6, sharex=True, gridspec_kw={"height_ratios": [2.2, 1]})
    lo, hi = SEED_AXES[fig_id]
    for b in KEY:
        e = res.branch_energies(b)[category]
        (line,) = axes[0].plot(x, e, label=f"mode {b}")
        xm, ym = _peak(x, e)
        axes[0].plot(xm, min(ym, hi), "v", color=line.get_color(), ms=5)
        axes[1].plot(x, res.branch_fractions(b)[category], color=line.get_color())
    axes[0].set_ylim(lo, hi)
    axes[0].set_ylabel(f"½·φᵀK_cφ ({category.replace('_', ' ')})")
    axes[0].set_title(f"{title}\nabsolute energy of the mass-normalised mode (energies sum to ω²/2); ▼ maximum", fontsize=8)
    axes[0].legend()
    axes[1].set_ylabel("fraction of ω²/2")
    axes[1].set_ylim(0, 1)
    axes[1].set_xlabel(xlabel)
    axes[1].set_xlim(x.min(), x.max())
    if fig_id == "2.6":
        for ax in axes:
            ax.set_xticks(np.linspace(0, KM_END, 8))
            ax.set_xticklabels([f"{v:.0f}" for v in np.linspace(0, KM_END, 8)], fontsize=7)
    save(fig, path)


_SERIES = (("(a) disk 1", "disk1_torsion", "disk1_deflection_coupled"), ("(b) disk 2", "disk2_torsion", "disk2_deflection_coupled"),
           ("(c) mesh deflection", "mesh_deflection", None), ("(d) mesh force", "mesh_force", None))  # fmt: skip


def _panel_curves(r, panel: str, key: str, lever: float) -> np.ndarray:
    """The quantity a panel plots, in that panel's reading: E0 = PANEL_E0, disk torsion as R·θ (L1)."""
    a = r.amplitude(key) * PANEL_E0[panel] * (lever if key.endswith("torsion") else 1.0)
    return 20 * np.log10(a) if panel[-1] in "ab" else a


def _fig_response(curves: dict, fig_id: str, levers: dict, title: str, path, styles: dict) -> None:
    from ..plot.style import figure, save

    fig, axes = figure(2, 2, width=9.0, height=6.8)
    for ax, (name, key, key2), tag in zip(axes.ravel(), _SERIES, "abcd"):
        panel = f"{fig_id}{tag}"
        lever = levers.get(key, 1.0)
        for label, r in curves.items():
            p = r.frequencies_dimensionless
            ax.plot(p, _panel_curves(r, panel, key, lever), color=styles[label]["color"], lw=styles[label]["lw"],
                    label=label)  # fmt: skip
            if key2:
                ax.plot(p, _panel_curves(r, panel, key2, 1.0), color=styles[label]["color"], lw=0.9, ls="--")
        ax.set_ylim(*SEED_AXES[panel])
        ax.set_xlim(*P_RANGE)
        ax.set_xlabel("dimensionless excitation frequency p")
        e0 = f"E0 = {PANEL_E0[panel]:g} L1"
        if key2:
            ax.set_ylabel("amplitude (dB)")
            ax.set_title(f"{name}: R·θ (solid), vc (dashed); {e0}", fontsize=8)
        else:
            ax.set_ylabel("δ (L1)" if key == "mesh_deflection" else "mesh force (E1·Isy1/L1²)")
            ax.set_title(f"{name}; {e0}", fontsize=8)
        ax.legend(fontsize=6)
    fig.suptitle(title + " — seed axis ranges, data beyond them clipped (listed in claims.json)", fontsize=9)
    save(fig, path)


def run(out_dir, points: int = 50, quick: bool = False, progress: bool = False) -> list[str]:
    """Write Figs. 2.4–2.14 (PNG), claims.json and report.md into ``out_dir``; return the report's lines.

    ``points`` sets the sweep resolution (the parameter sweeps use about ``points`` values, Fig. 2.11
    about half as many per curve); ``quick`` uses a coarse grid for smoke tests.
    """
    from ..plot.modeshape import plot_mode_shapes
    from ..plot.response import approximation_responses, ste_responses
    from ..plot.sweep import plot_branch_panels, plot_frequencies

    t_start = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if quick:
        points = min(points, 10)
    points = max(int(points), 6)
    npt_fam = max(6, points // 2)
    preset = PRESETS["spur-ch2"]
    factory = preset_factory(preset)
    nominal = preset.build()
    groups = dimensionless_groups(nominal)
    drive = Drive(nominal)
    modes = drive.modes(40)
    w = modes.frequencies_dimensionless
    fr = modes.energy_fractions()
    claims: list[Claim] = []
    notes: list[str] = []

    # ---- Table 2.3 -------------------------------------------------------------------------
    stated = {"K1": "1.36", "K2": "0.56", "K6": "1.00", "K7": "1.40", "K8": "1.40", "K3": "396e-6", "K4": "396e-6", "K5": "1.0"}
    for k, v in stated.items():
        claims.append(Claim(f"table2.3-{k}", "Table 2.3", f"dimensionless group {k}", float(v), groups[k], printed(v),
                            "tolerance: half a unit of the printed last digit"))  # fmt: skip
    km_conv = groups["km"] / nominal.couplings[0].stiffness  # dimensionless km per N/m
    notes.append(f"km axis of Figs. 2.5/2.6: nominal dimensionless km = {groups['km']:.1f}; the axis end 7122 is "
                 f"{KM_END / km_conv:.4g} N/m for Table 2.3's shafts.")  # fmt: skip

    # ---- nominal modes: 21 pure torsion, mesh-coupled modes --------------------------------
    closed21 = (math.pi / 2) * math.sqrt(groups["K1"] / groups["K3"]) / groups["a"]
    claims.append(Claim("mode21-closed-form", "§2.5.1", "ω21 / ((π/2)·sqrt(K1/K3)/a), pure shaft-1 torsion", 1.0,
                        w[20] / closed21, 1e-6, f"ω21 = {w[20]:.6f}; round-off tolerance"))  # fmt: skip
    claims.append(Claim("mode21-torsion-fraction", "§2.5.1", "torsion_1 fraction of mode 21", 1.0, fr["torsion_1"][20], 1e-6))
    window = range(20, 27)
    wrong = [m for m in window if (fr["mesh"][m - 1] > 0.01) != (m in KEY)]
    claims.append(Claim("mesh-coupled-modes", "Fig. 2.5", "modes 20–26 whose mesh fraction > 1 % disagrees with the text's 20, 22, 26",
                        0, len(wrong), 0, "mesh fractions " + ", ".join(f"{m}: {fr['mesh'][m - 1]:.3g}" for m in window)))  # fmt: skip
    claims.append(Claim("modes-21-23-24-25-no-mesh", "Fig. 2.5", "max mesh fraction of modes 21, 23, 24, 25", 0.0,
                        max(fr["mesh"][k - 1] for k in (21, 23, 24, 25)), 1e-6, "'negligible': round-off tolerance"))  # fmt: skip
    plot_mode_shapes(modes, KEY, out / FIGURES[0])
    _say(progress, "nominal modes and Fig. 2.4 done")

    # ---- km sweep (Figs. 2.5, 2.6) ---------------------------------------------------------
    # the grid passes through the text's 1933, 2544, 4070 (km = 0 would disconnect the shafts)
    kd = np.unique(np.concatenate([np.linspace(KM_END / points, KM_END, points), list(KM_STATED.values())]))
    r_km = sweep(factory, "km", kd / km_conv, count=30, progress=progress)
    x = r_km.values * km_conv
    bars = [(20, 1933), (21, 2391), (22, 2544), (23, 2391), (24, 2391), (25, 2391), (26, 4070)]
    plot_frequencies(r_km, range(18, 29), KEY, [(b, v / km_conv) for b, v in bars], km_conv, "dimensionless mesh stiffness km",
                     "Fig. 2.5: natural frequencies vs km (modes 20, 22, 26 bold)", out / FIGURES[1], dimensionless=True)  # fmt: skip
    _fig_energy(r_km, "mesh", km_conv, "dimensionless mesh stiffness km", "2.6", "Fig. 2.6: modal mesh energy ½·km·δ² vs km",
                out / FIGURES[2])  # fmt: skip
    tol_km = read_off(0, KM_END)
    rows = []
    for b in KEY:
        wb = r_km.branch(b)
        e = r_km.branch_energies(b)["mesh"]  # ½·km·δ² of the mass-normalised mode
        slope = e / (x * wb)  # dω/dkm = δ²/(2ω), δ² = 2 E_mesh / km for mass-normalised modes
        k_slope, s_max = _peak(x, slope)
        k_fd, _ = _peak(x, np.gradient(wb, x))
        k_frac, f_max = _peak(x, r_km.branch_fractions(b)["mesh"])
        k_abs, e_max = _peak(x, e)
        rows.append((b, k_slope, k_fd, k_frac, k_abs, s_max, f_max, e_max))
        st = KM_STATED[b]
        claims.append(Claim(f"km-steepest-slope-{b}", "Fig. 2.5", f"km of the steepest slope of ω{b}(km)", st, k_slope, tol_km,
                            f"finite differences: {k_fd:.0f}; tolerance: 2 % of the km axis"))  # fmt: skip
        claims.append(Claim(f"km-peak-mesh-energy-{b}", "Fig. 2.6", f"km of the peak of ½·km·δ² of mode {b}", st, k_abs, tol_km,
                            f"peak {e_max:.4g}; the mesh-energy fraction peaks at km = {k_frac:.0f}"))  # fmt: skip
        claims.append(Claim(f"km-slope-vs-energy-{b}", "Figs. 2.5/2.6", f"mode {b}: km of steepest slope − km of peak mesh energy",
                            0.0, k_slope - k_abs, tol_km, "the text: the two coincide; exactly dω/dkm = E_mesh/(km·ω)"))  # fmt: skip
    claims.append(axis_claim("fig2.6-axis", "Fig. 2.6", "½·km·δ² of modes 20, 22, 26 (dimensionless) against the axis",
                             x, [r_km.branch_energies(b)["mesh"] for b in KEY], SEED_AXES["2.6"],
                             "the axis reads 0…25 ×10³ (the extraction lost the exponent's sign: fractions would be ≤ 1)"))  # fmt: skip
    notes.append("Mass-normalised modes: ∂(ω²)/∂km = δ² exactly, so dω/dkm = δ²/(2ω) = E_mesh/(km·ω): the slope "
                 "is the mesh energy per unit km divided by ω, not the mesh energy, and their maxima differ. km of: steepest "
                 "slope of ω (from δ²), the same by finite differences, peak mesh-energy fraction, peak ½·km·δ²; max dω/dkm; "
                 "max fraction; max ½·km·δ²: " + "; ".join(f"mode {b}: {a:.0f}, {c:.0f}, {d:.0f}, {e:.0f}; {sm:.4f}; {fm:.3f}; {em:.4g}"
                                                         for b, a, c, d, e, sm, fm, em in rows))  # fmt: skip
    notes.append("Veerings found in the km sweep (not discussed in the text): "
                 + ("; ".join(f"{v.branches[0]}↔{v.branches[1]} at km = {v.value * km_conv:.0f} ({100 * v.relative_gap:.1f} %)"
                              for v in r_km.veerings) or "none"))  # fmt: skip
    _say(progress, "km sweep, Figs. 2.5–2.6 done")

    # ---- K1 sweep (Figs. 2.7, 2.8) ---------------------------------------------------------
    k1_axis = (0.2, 2.0)
    r_k1 = sweep(factory, "K1", np.unique(np.append(np.linspace(*k1_axis, points), 1.0)), count=30, progress=progress)
    # modes 23, 24, 25 do not depend on K1: their bars at separate K1 so the point letters stay apart
    k1_bars = [(20, 0.9), (20, 1.5), (22, 1.4), (22, 2.0), (26, 1.4), (26, 2.0), (21, 1.0), (23, 0.4), (24, 0.6), (25, 0.8)]
    plot_frequencies(r_k1, range(18, 29), KEY, k1_bars, 1.0, "K1 (torsional rigidity of shaft 1)",
                     "Fig. 2.7: natural frequencies vs K1 (modes 20, 22, 26 bold; bars of 21, 23, 24, 25: no torsion in 23–25)", out / FIGURES[3], dimensionless=True)  # fmt: skip
    _fig_energy(r_k1, "torsion_1", 1.0, "K1", "2.8", "Fig. 2.8: modal torsional energy of shaft 1 vs K1", out / FIGURES[4])
    claims.append(axis_claim("fig2.8-axis", "Fig. 2.8", "½·φᵀK_t1φ of modes 20, 22, 26 against the axis", r_k1.values,
                             [r_k1.branch_energies(b)["torsion_1"] for b in KEY], SEED_AXES["2.8"], "axis 0…3 ×10⁴"))  # fmt: skip
    b21 = r_k1.branch(21)
    closed = (math.pi / 2) * np.sqrt(r_k1.values / groups["K3"]) / groups["a"]
    claims.append(Claim("K1-mode21-sqrt", "Fig. 2.7", "max |ω21/((π/2)sqrt(K1/K3)/a) − 1| over K1 0.2…2", 0.0,
                        np.nanmax(np.abs(b21 - closed) / closed), 1e-6, "ω21 ∝ sqrt(K1); round-off tolerance"))  # fmt: skip
    t_max = max(np.nanmax(r_k1.branch_fractions(b)["torsion_1"] + r_k1.branch_fractions(b)["torsion_2"]) for b in (23, 24, 25))
    claims.append(Claim("K1-modes-23-24-25-no-torsion", "Fig. 2.7", "max torsion fraction of modes 23, 24, 25 over K1", 0.0,
                        t_max, 1e-6, "'zero torsional energy' (the bars at K1 = 1)"))  # fmt: skip
    for pair, rng in (((22, 26), (1.40, 2.02)), ((20, 22), (0.9, 1.5))):
        c = _veering_claim(r_k1, pair, rng, "K1", k1_axis)
        c.figure = "Fig. 2.7"
        claims.append(c)
    f26, f22 = r_k1.branch_fractions(26), r_k1.branch_fractions(22)
    j14, j20 = int(np.argmin(abs(r_k1.values - 1.4))), int(np.argmin(abs(r_k1.values - 2.0)))
    notes.append(f"K1 {r_k1.values[j14]:.2f}→{r_k1.values[j20]:.2f}: mode 26 torsion_1 {f26['torsion_1'][j14]:.2f}→{f26['torsion_1'][j20]:.2f}, "
                 f"bending_2_coupled {f26['bending_2_coupled'][j14]:.2f}→{f26['bending_2_coupled'][j20]:.2f}; mode 22 torsion_1 "
                 f"{f22['torsion_1'][j14]:.2f}→{f22['torsion_1'][j20]:.2f}, bending_2_coupled {f22['bending_2_coupled'][j14]:.2f}→"
                 f"{f22['bending_2_coupled'][j20]:.2f} (the text: 26 becomes torsional-spring, 22 flexural).")  # fmt: skip
    notes.append("Veerings found in the K1 sweep: "
                 + "; ".join(f"{v.branches[0]}↔{v.branches[1]} at {v.value:.3g} ({100 * v.relative_gap:.1f} %)" for v in r_k1.veerings))  # fmt: skip
    _say(progress, "K1 sweep, Figs. 2.7–2.8 done")

    # ---- K8 sweep (Figs. 2.9, 2.10) --------------------------------------------------------
    k8_axis = (0.4, 1.8)
    r_k8 = sweep(factory, "K8", np.unique(np.append(np.linspace(*k8_axis, points), 1.0)), count=30, progress=progress)
    k8_bars = [(24, 0.6), (20, 0.6), (22, 1.1), (22, 1.8), (26, 1.1), (26, 1.8), (25, 1.0), (21, 1.4), (23, 1.6)]
    plot_frequencies(r_k8, range(18, 29), KEY, k8_bars, 1.0, "K8 (coupled-plane rigidity of shaft 2)",
                     "Fig. 2.9: natural frequencies vs K8 (modes 20, 22, 26 bold; bars of 21, 23, 24, 25)", out / FIGURES[5], dimensionless=True)  # fmt: skip
    _fig_energy(r_k8, "bending_2_coupled", 1.0, "K8", "2.10", "Fig. 2.10: modal bending energy of shaft 2 (coupled plane) vs K8",
                out / FIGURES[6])  # fmt: skip
    claims.append(axis_claim("fig2.10-axis", "Fig. 2.10", "½·φᵀK_b2cφ of modes 20, 22, 26 against the axis", r_k8.values,
                             [r_k8.branch_energies(b)["bending_2_coupled"] for b in KEY], SEED_AXES["2.10"], "axis 0…3 ×10⁴"))  # fmt: skip
    f25 = r_k8.branch_fractions(25)
    flex25 = np.nanmin(
        sum(f25[c] for c in ("bending_1_uncoupled", "bending_1_coupled", "bending_2_uncoupled", "bending_2_coupled"))
    )
    w25 = r_k8.branch(25)
    claims.append(Claim("K8-mode25-flexural", "Fig. 2.9", "min flexural fraction of mode 25 over K8", 1.0, flex25, 1e-6,
                        f"pure flexure; ω25 varies {np.nanmax(w25) - np.nanmin(w25):.2e} over K8 (the u-plane partner of an "
                        "antisymmetric pair: it does not depend on K8)"))  # fmt: skip
    c = _veering_claim(r_k8, (22, 26), (1.1, 1.8), "K8", k8_axis)
    c.figure = "Fig. 2.9"
    claims.append(c)
    notes.append("Veerings found in the K8 sweep: "
                 + "; ".join(f"{v.branches[0]}↔{v.branches[1]} at {v.value:.3g} ({100 * v.relative_gap:.1f} %)" for v in r_k8.veerings))  # fmt: skip
    _say(progress, "K8 sweep, Figs. 2.9–2.10 done")

    # ---- Fig. 2.11: lengths ----------------------------------------------------------------
    scales_a, scales_b = (1.0, 0.95, 0.90, 0.85), (1.0, 0.50, 0.35)
    # identify modes 22 and 26 at every length by following them from the nominal lengths
    s_path = np.unique(np.round(np.concatenate([np.linspace(1.0, 0.35, max(points // 2, 14)), scales_a, scales_b]), 12))[::-1]
    r_len = sweep(factory, "lengths_scale", s_path, count=45, progress=progress)
    panels, trend = [], {}
    for mode, scales, k8 in ((22, scales_a, (0.9, 1.9)), (26, scales_b, (1.4, 1.9))):
        curves = {}
        for s in scales:
            js = int(np.argmin(abs(r_len.values - s)))
            sig = r_len.branch_signature(mode, js)
            vals = np.linspace(*k8, npt_fam)
            if not np.any(np.isclose(vals, groups["K8"])):  # the nominal K8 names the branches
                vals = np.sort(np.append(vals, groups["K8"]))
            r = sweep(preset_factory(preset, lengths_scale=s), "K8", vals, count=45, progress=False, reference=groups["K8"])
            jn = int(np.argmin(abs(r.values - groups["K8"])))
            lab = _branch_by_shape(r, jn, sig)
            y = r.branch(lab)
            frs = r.branch_fractions(lab)
            curves[f"{s:g} × lengths"] = (r.values, y)
            trend[(mode, s)] = (r.values, y, frs["torsion_1"][jn], frs["bending_2_coupled"][jn], r_len.sorted_rank(mode)[js])
        panels.append((f"mode {mode}", curves))
    plot_branch_panels(
        panels, "K8", title="Fig. 2.11: modes 22 and 26 vs K8 for scaled shaft lengths (gears mid-span)", path=out / FIGURES[7]
    )

    def rise_after(mode, s, k0=1.3):
        xv, y, *_ = trend[(mode, s)]
        sel = xv >= k0
        return float((y[sel][-1] - y[sel][0]) / y[sel][0])

    claims.append(Claim("fig2.11a-mode22-levels-off", "Fig. 2.11(a)", "relative rise of ω22 from K8 = 1.3 to 1.9 at 0.85 × lengths",
                        0.0, rise_after(22, 0.85), 0.01, "'does not change past K8 = 1.3'; tolerance 1 %; other lengths: "
                        + ", ".join(f"{s:g}×: {100 * rise_after(22, s):.2f} %" for s in scales_a)))  # fmt: skip
    drops = sum(int(np.sum(np.diff(trend[(26, s)][1]) <= 0)) for s in scales_b)
    claims.append(Claim("fig2.11b-mode26-monotonic", "Fig. 2.11(b)", "steps along K8 where ω26 does not rise (all lengths)", 0, drops, 0,
                        ", ".join(f"{s:g}×: {trend[(26, s)][1][0]:.1f}→{trend[(26, s)][1][-1]:.1f}" for s in scales_b)))  # fmt: skip
    bad = sum(trend[(22, a)][2] >= trend[(22, b)][2] for a, b in itertools.pairwise(scales_a))
    bad += sum(trend[(26, a)][3] >= trend[(26, b)][3] for a, b in itertools.pairwise(scales_b))
    claims.append(Claim("fig2.11-character", "Fig. 2.11", "length steps where mode 22 does not get more torsional or mode 26 more "
                        "lateral (shaft 2) as the shafts shorten", 0, int(bad), 0,
                        "torsion_1 of 22 at nominal K8: " + ", ".join(f"{s:g}×: {trend[(22, s)][2]:.2f}" for s in scales_a)
                        + "; bending_2_coupled of 26: " + ", ".join(f"{s:g}×: {trend[(26, s)][3]:.2f}" for s in scales_b)))  # fmt: skip
    for tag, mode, scales, axis in (("a", 22, scales_a, (170.0, 210.0)), ("b", 26, scales_b, (220.0, 290.0))):
        claims.append(axis_claim(f"fig2.11{tag}-axis", f"Fig. 2.11({tag})", f"ω{mode} for the scaled lengths against the axis",
                                 trend[(mode, scales[0])][0], [trend[(mode, s)][1] for s in scales], axis))  # fmt: skip
    notes.append("Fig. 2.11: lengths scale L1, L2 and the disk centres together (thickness kept), frequencies made "
                 "dimensionless with the scaled L1. Modes 22 and 26 are identified at each length by MAC tracking "
                 "along the length scale at nominal K8 (sorted ranks: "
                 + ", ".join(f"mode {m} at {s:g}× is sorted mode {trend[(m, s)][4]}" for m, sc in ((22, scales_a), (26, scales_b)) for s in sc)
                 + ").")  # fmt: skip
    _say(progress, "Fig. 2.11 done")

    # ---- response (Figs. 2.12–2.14) --------------------------------------------------------
    p = np.linspace(*P_RANGE, 721 if not quick else 181)
    L1 = nominal.shafts[0].length
    levers = {f"disk{k + 1}_torsion": d.radius / L1 for k, d in enumerate(nominal.disks)}  # pitch line R·θ in L1
    res1 = ste_responses(drive, p, (0.01, 0.02, 0.04), 1.0)  # E0 = 1; linear: each panel scales by its E0
    cyc = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")
    _fig_response({f"ζ = {100 * z:g} %": r for z, r in res1.items()}, "2.12", levers,
                  "Fig. 2.12: response to loaded STE", out / FIGURES[8],
                  {f"ζ = {100 * z:g} %": {"color": c, "lw": 1.2} for z, c in zip(res1, cyc)})  # fmt: skip
    approx = {}
    for fig_id, z, path in (("2.13", 0.04, out / FIGURES[9]), ("2.14", 0.005, out / FIGURES[10])):
        ap = approximation_responses(drive, p, z, KEY, 1.0)
        approx[fig_id] = ap
        styles = {lab: {"color": c, "lw": 1.8 if n == 0 else 1.0} for n, (lab, c) in enumerate(zip(ap, ("k", *cyc)))}
        _fig_response(
            ap, fig_id, levers, f"Fig. {fig_id}: full response and mode approximations, ζ = {100 * z:g} %", path, styles
        )
    panels_data = {"2.12": list(res1.values()), "2.13": [approx["2.13"]["full"]], "2.14": [approx["2.14"]["full"]]}
    for fig_id, rs in panels_data.items():
        for (name, key, key2), tag in zip(_SERIES, "abcd"):
            panel = f"{fig_id}{tag}"
            for k in (key, key2) if key2 else (key,):
                lever = levers.get(k, 1.0)
                ys = [_panel_curves(r, panel, k, lever) for r in rs]
                what = {"disk1_torsion": "R1·θ1", "disk2_torsion": "R2·θ2", "disk1_deflection_coupled": "vc1",
                        "disk2_deflection_coupled": "vc2", "mesh_deflection": "mesh deflection δ", "mesh_force": "mesh force"}[k]  # fmt: skip
                unit = " (dB)" if key2 else ""
                alt = ""
                if k.endswith("torsion"):
                    th = [20 * np.log10(r.amplitude(k) * PANEL_E0[panel]) for r in rs]
                    alt = f"; θ without the lever: {min(map(np.min, th)):.1f}…{max(map(np.max, th)):.1f} dB"
                elif not key2:
                    other = 1.0 if PANEL_E0[panel] != 1.0 else 1e-3
                    alt = f"; at E0 = {other:g}: peak {max(map(np.max, ys)) * other / PANEL_E0[panel]:.4g}"
                claims.append(axis_claim(f"fig{panel}-{k}", f"Fig. {fig_id}({tag})", f"{what}{unit} at E0 = {PANEL_E0[panel]:g} "
                                         f"({'ζ = 1, 2, 4 %' if fig_id == '2.12' else 'full response'}) against the axis",
                                         p, ys, SEED_AXES[panel], f"reading E0 = {PANEL_E0[panel]:g}{alt}"))  # fmt: skip
            if not key2:  # an autoscaled axis tops at the first tick above the peak
                peak = max(float(np.max(_panel_curves(r, panel, key, 1.0))) for r in rs)
                claims.append(Claim(f"fig{panel}-peak", f"Fig. {fig_id}({tag})", f"peak {key.replace('_', ' ')} at E0 = {PANEL_E0[panel]:g} "
                                    "against the axis top", SEED_AXES[panel][1], peak, SEED_TICK[panel],
                                    "tolerance: one tick step (an autoscaled axis tops at the first tick above the peak)"))  # fmt: skip

    def peaks(r, name):
        a = r.amplitude(name)
        return {m: float(np.max(np.where(np.abs(p - w[m - 1]) < 4.0, a, 0.0))) for m in KEY}

    pk = peaks(res1[0.01], "mesh_deflection")
    order = sorted(KEY, key=lambda m: -pk[m])
    claims.append(Claim("fig2.12-peak-order", "Fig. 2.12", "positions where the order of the mesh-deflection peaks (ζ = 1 %) differs "
                        "from 20 > 26 > 22", 0, sum(a != b for a, b in zip(order, (20, 26, 22))), 0,
                        "peaks (E0 = 1): " + ", ".join(f"{m}: {pk[m]:.2f}" for m in KEY) + f" → {' > '.join(map(str, order))}"))  # fmt: skip
    other_orders = {}
    for name in ("disk1_torsion", "disk1_deflection_coupled", "disk2_torsion", "disk2_deflection_coupled", "mesh_force"):
        q = peaks(res1[0.01], name)
        other_orders[name] = " > ".join(map(str, sorted(KEY, key=lambda m: -q[m])))
    notes.append("Peak order at ζ = 1 % in the other outputs: " + "; ".join(f"{k}: {v}" for k, v in other_orders.items()))
    # mode approximations: the three-mode one is the closest near the resonances
    for fig_id, z in (("2.13", 0.04), ("2.14", 0.005)):
        ap = approx[fig_id]
        full = ap["full"].amplitude("mesh_deflection")
        near = np.zeros(p.size, dtype=bool)
        for m in KEY:
            near |= np.abs(p - w[m - 1]) < 2.5 * z * w[m - 1] + 0.5
        errs = {lab.split(" (")[0]: float(np.max(np.abs(r.amplitude("mesh_deflection") - full)[near] / full[near]))
                for lab, r in ap.items() if lab != "full"}  # fmt: skip
        claims.append(Claim(f"fig{fig_id}-three-modes-closest", f"Fig. {fig_id}", "approximations (1, 2 modes) at least as close as "
                            "3 modes near the resonances", 0, sum(errs[k] <= errs["3 modes"] for k in ("1 mode", "2 modes")), 0,
                            "max relative error of |δ| within the resonance bands: " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in errs.items())))  # fmt: skip
        one = ap[next(k for k in ap if k.startswith("1 mode"))].amplitude("mesh_deflection")
        j20 = int(np.argmax(np.where(np.abs(p - w[19]) < 4, full, 0)))
        claims.append(Claim(f"fig{fig_id}-one-mode-at-peak", f"Fig. {fig_id}", "1-mode (mode 20) / full |δ| at the mode-20 peak",
                            1.0, one[j20] / full[j20], 0.05 if z < 0.01 else None,
                            "'when the damping is small one mode approximation can accurately measure the response'; 5 %",
                            reason=None if z < 0.01 else "the text claims this only for small damping (Fig. 2.14)"))  # fmt: skip
    _say(progress, "response, Figs. 2.12–2.14 done")

    # ---- claims.json and report.md -----------------------------------------------------------
    elapsed = time.perf_counter() - t_start
    lines = [
        "# Chapter 2 reproduction (spur pair on two clamped-clamped shafts, Table 2.3)",
        "",
        f"Generated by `drivedyn reproduce ch2` with {points} points per sweep ({npt_fam} per Fig. 2.11 curve) "
        f"in {elapsed:.1f} s. Figures: " + ", ".join(FIGURES) + ". The rows are claims.json; `holds` is computed: every end "
        "of the value lies in [min(dissertation) − tolerance, max(dissertation) + tolerance].",
        (
            "Figs. 2.12–2.14 per panel: (a, b) E0 = 1 with the disk torsion as the pitch-line displacement R·θ (L1); (c, d) of "
            "Figs. 2.12/2.13 E0 = 1e-3, of Fig. 2.14 E0 = 1. Branches are MAC-tracked and named by their sorted rank at the "
            "nominal parameter value."
        ),
        "",
        *render(claims),
        "",
        *clipped_section(claims),
        "",
        "## Notes",
        "",
        *[f"- {n}" for n in notes],
    ]
    write(out, claims, lines)
    return lines
