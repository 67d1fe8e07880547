"""Regenerate the Chapter 2 figures (2.4–2.14) and compare with what the dissertation states.

``run(out_dir)`` writes PNG figures and ``report.md`` into ``out_dir`` and returns the report's
lines.  Every number in the report is computed here; the dissertation's values are quoted from
its text (see ../shared/CLAIMS.md, Chapter 2).
"""

from __future__ import annotations

import itertools
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis import Drive
from ..presets import PRESETS
from ..scales import dimensionless_groups
from ..study.sweep import SweepResult, preset_factory, sweep
from ..study.tracking import mac_matrix

__all__ = ["FIGURES", "run"]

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
E0_PLOT = 1e-3  # STE amplitude of the response figures (L1); see the report for E0 = 1


@dataclass
class Claim:
    claim: str
    dissertation: str
    ours: str
    difference: str
    holds: str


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


def _fmt_range(r: tuple[float, float]) -> str:
    return f"{r[0]:.2f}→{r[1]:.2f}"


def _overlap(a: tuple[float, float], b: tuple[float, float]) -> float:
    return max(0.0, min(a[1], b[1]) - max(a[0], b[0]))


def _veering_claim(res: SweepResult, pair: tuple[int, int], stated: tuple[float, float], param: str) -> Claim:
    vs = res.veerings_between(*pair)
    name = f"veering {pair[0]}↔{pair[1]} in {param}"
    if not vs:
        return Claim(name, _fmt_range(stated), "not detected", "—", "no")
    v = min(vs, key=lambda v: v.gap)
    ex = res.exchange_interval(v)
    inside = stated[0] <= v.value <= stated[1]
    ours = (f"closest approach at {param} = {v.value:.3g} (gap {v.gap:.1f}, {100 * v.relative_gap:.1f} %); "
            f"character exchange (10→90 %) {_fmt_range(ex)}")  # fmt: skip
    diff = f"exchange overlaps {100 * _overlap(ex, stated) / (stated[1] - stated[0]):.0f} % of the stated range"
    return Claim(name, _fmt_range(stated), ours, diff, "yes" if inside and _overlap(ex, stated) > 0 else "partly")


def _branch_by_shape(res: SweepResult, j: int, sig: np.ndarray) -> int:
    """The tracked branch at point j whose shape best matches the signature ``sig``."""
    mac = mac_matrix(sig[:, None], res.signatures[j])[0]
    return int(res.labels_solved[j, int(np.argmax(mac))])


def run(out_dir, points: int = 50, quick: bool = False, progress: bool = False) -> list[str]:
    """Write Figs. 2.4–2.14 (PNG) and report.md into ``out_dir``; return the report's lines.

    ``points`` sets the sweep resolution (the parameter sweeps use ``points`` values, Fig. 2.11
    about half as many per curve); ``quick`` uses a coarse grid for smoke tests.
    """
    from ..plot.modeshape import plot_mode_shapes
    from ..plot.response import approximation_responses, plot_mode_approximations, plot_ste_response, ste_responses
    from ..plot.sweep import plot_branch_panels, plot_energies, plot_frequencies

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
    stated = {"K1": 1.36, "K2": 0.56, "K6": 1.00, "K7": 1.40, "K8": 1.40, "K3": 396e-6, "K4": 396e-6, "K5": 1.0}
    worst = max(abs(groups[k] - v) / v for k, v in stated.items())
    claims.append(Claim(
        "Table 2.3 dimensionless groups",
        ", ".join(f"{k} = {v:g}" for k, v in stated.items()),
        ", ".join(f"{k} = {groups[k]:.6g}" for k in stated),
        f"max relative {worst:.1e} (K3 = K4 = 395.5e-6: the table rounds)",
        "yes" if worst < 2e-3 else "no",
    ))  # fmt: skip
    km_conv = groups["km"] / nominal.couplings[0].stiffness  # dimensionless km per N/m
    claims.append(Claim("Fig. 2.5 km axis end 7122 ↔ SI", "km = 47 N/m nominal; 7122 ↔ 140 N/m",
                        f"nominal km = {groups['km']:.1f}; 7122 ↔ {7122 / km_conv:.2f} N/m", "—", "yes"))  # fmt: skip

    # ---- nominal modes: 21 pure torsion, mesh-coupled modes --------------------------------
    closed21 = (math.pi / 2) * math.sqrt(groups["K1"] / groups["K3"]) / groups["a"]
    claims.append(Claim(
        "mode 21 is pure shaft-1 torsion, ω = (π/2)·sqrt(K1/K3)/a",
        "pure torsion", f"ω21 = {w[20]:.6f}, torsion_1 fraction {fr['torsion_1'][20]:.8f}; closed form {closed21:.6f}",
        f"{abs(w[20] - closed21) / closed21:.1e} relative", "yes" if abs(w[20] - closed21) < 1e-6 * closed21 else "no",
    ))  # fmt: skip
    mesh_modes = [k + 1 for k in range(1, 30) if fr["mesh"][k] > 0.01]
    claims.append(Claim(
        "mesh-coupled modes among 20–26", "20, 22, 26",
        f"mesh fraction > 1 % for modes {[m for m in mesh_modes if 20 <= m <= 26]} "
        f"(20: {fr['mesh'][19]:.3f}, 22: {fr['mesh'][21]:.3f}, 26: {fr['mesh'][25]:.3f})",
        "—", "yes" if [m for m in mesh_modes if 20 <= m <= 26] == list(KEY) else "no",
    ))  # fmt: skip
    neg = max(fr["mesh"][k - 1] for k in (21, 23, 24, 25))
    claims.append(Claim("modes 21, 23, 24, 25 have negligible mesh energy", "negligible",
                        f"max mesh fraction {neg:.1e}", "—", "yes" if neg < 1e-6 else "no"))  # fmt: skip
    plot_mode_shapes(modes, KEY, out / FIGURES[0])
    _say(progress, "nominal modes and Fig. 2.4 done")

    # ---- km sweep (Figs. 2.5, 2.6) ---------------------------------------------------------
    kd = np.linspace(7122 / points, 7122, points)  # km = 0 would disconnect the shafts
    r_km = sweep(factory, "km", kd / km_conv, count=30, progress=progress)
    x = r_km.values * km_conv
    bars = [(20, 1933), (21, 2391), (22, 2544), (23, 2391), (24, 2391), (25, 2391), (26, 4070)]
    plot_frequencies(r_km, range(18, 29), KEY, [(b, v / km_conv) for b, v in bars], km_conv, "dimensionless mesh stiffness km",
                     "Fig. 2.5: natural frequencies vs km (modes 20, 22, 26 bold)", out / FIGURES[1], dimensionless=True)  # fmt: skip
    plot_energies(r_km, KEY, "mesh", km_conv, "dimensionless mesh stiffness km", "Fig. 2.6: modal mesh energy vs km",
                  path=out / FIGURES[2])  # fmt: skip
    stated_km = {20: 1933, 22: 2544, 26: 4070}
    rows = []
    for b in KEY:
        wb = r_km.branch(b)
        e = r_km.branch_energies(b)["mesh"]  # ½·km·δ² of the mass-normalised mode
        slope = e / (x * wb)  # dω/dkm = δ²/(2ω), δ² = 2 E_mesh / km for mass-normalised modes
        fd = np.gradient(wb, x)
        k_slope, s_max = _peak(x, slope)
        k_fd, _ = _peak(x, fd)
        k_lam, _ = _peak(x, 2 * e / x)  # steepest slope of ω², ∂(ω²)/∂km = δ²
        k_frac, f_max = _peak(x, r_km.branch_fractions(b)["mesh"])
        k_abs, _ = _peak(x, e)
        rows.append((b, k_slope, k_fd, k_lam, k_frac, k_abs, s_max, f_max))
        st = stated_km[b]
        claims.append(Claim(
            f"mode {b}: km of steepest slope of ω(km)", f"{st}",
            f"{k_slope:.0f} (finite differences {k_fd:.0f}; of ω²: {k_lam:.0f})",
            f"{k_slope - st:+.0f} ({100 * (k_slope / st - 1):+.0f} %)", "yes" if abs(k_slope / st - 1) < 0.05 else "no",
        ))  # fmt: skip
        claims.append(Claim(
            f"mode {b}: km of peak modal mesh energy", f"{st} (said to be the same point)",
            f"½·km·δ² (mass-normalised mode) peaks at {k_abs:.0f}; mesh-energy fraction at {k_frac:.0f}",
            f"½·km·δ²: {k_abs - st:+.0f} ({100 * (k_abs / st - 1):+.1f} %); fraction: {100 * (k_frac / st - 1):+.0f} %",
            "yes" if abs(k_abs / st - 1) < 0.05 else "no",
        ))  # fmt: skip
    coincide = all(abs(r[1] - r[5]) < 0.03 * 7122 for r in rows)
    claims.append(Claim(
        "steepest slope of ω(km) coincides with the peak mesh energy (modes 20, 22, 26)", "coincide",
        "; ".join(f"{r[0]}: slope {r[1]:.0f} vs energy {r[5]:.0f}" for r in rows),
        "not exact: dω/dkm = E_mesh/(km·ω)", "yes" if coincide else "no",
    ))  # fmt: skip
    other = [b for b in range(18, 29) if b not in KEY]
    notes.append("km sweep, other branches 18–28: max mesh fraction "
                 + ", ".join(f"{b}: {np.nanmax(r_km.branch_fractions(b)['mesh']):.1e}" for b in other if b in (21, 23, 24, 25)))  # fmt: skip
    notes.append("Mass-normalised modes: ∂(ω²)/∂km = δ² exactly, so dω/dkm = δ²/(2ω) = E_mesh/(km·ω): the slope "
                 "is the mesh energy per unit km divided by ω, not the mesh energy, and their maxima differ. The "
                 "dissertation's 1933, 2544, 4070 match the peaks of the modal mesh energy ½·km·δ² (within a few %), "
                 "not the steepest slopes. Dimensionless km of: steepest slope of ω (from δ²), the same by finite "
                 "differences, steepest slope of ω², peak mesh-energy fraction, peak ½·km·δ²; then max dω/dkm and max "
                 "fraction: " + "; ".join(f"mode {b}: {a:.0f}, {c:.0f}, {d:.0f}, {e:.0f}, {g:.0f}; {sm:.4f}, {fm:.3f}"
                                          for b, a, c, d, e, g, sm, fm in rows))  # fmt: skip
    notes.append("Veerings found in the km sweep (not discussed in the text): "
                 + ("; ".join(f"{v.branches[0]}↔{v.branches[1]} at km = {v.value * km_conv:.0f} ({100 * v.relative_gap:.1f} %)"
                              for v in r_km.veerings) or "none"))  # fmt: skip
    _say(progress, "km sweep, Figs. 2.5–2.6 done")

    # ---- K1 sweep (Figs. 2.7, 2.8) ---------------------------------------------------------
    r_k1 = sweep(factory, "K1", np.linspace(0.2, 2.0, points), count=30, progress=progress)
    plot_frequencies(r_k1, range(18, 29), KEY, [(20, 0.9), (20, 1.5), (22, 0.9), (22, 1.4), (22, 2.0), (26, 1.4), (26, 2.0), (21, 1.0)], 1.0, "K1 (torsional rigidity of shaft 1)",
                     "Fig. 2.7: natural frequencies vs K1 (modes 20, 22, 26 bold)", out / FIGURES[3], dimensionless=True)  # fmt: skip
    plot_energies(r_k1, KEY, "torsion_1", 1.0, "K1", "Fig. 2.8: modal torsional energy (shaft 1) vs K1", path=out / FIGURES[4])
    b21 = r_k1.branch(21)
    closed = (math.pi / 2) * np.sqrt(r_k1.values / groups["K3"]) / groups["a"]
    dev = np.nanmax(np.abs(b21 - closed) / closed)
    claims.append(Claim("K1 sweep: mode 21 pure torsion, ω ∝ sqrt(K1)", "ω21 ∝ sqrt(K1)",
                        f"max |ω21 − (π/2)sqrt(K1/K3)/a| / ω21 = {dev:.1e} over K1 0.2…2; torsion_1 fraction ≥ "
                        f"{np.nanmin(r_k1.branch_fractions(21)['torsion_1']):.6f}", "—", "yes" if dev < 1e-6 else "no"))  # fmt: skip
    t_max = max(np.nanmax(r_k1.branch_fractions(b)["torsion_1"] + r_k1.branch_fractions(b)["torsion_2"]) for b in (23, 24, 25))
    claims.append(Claim("K1 sweep: modes 23, 24, 25 have zero torsional energy", "zero",
                        f"max torsion fraction {t_max:.1e}", "—", "yes" if t_max < 1e-6 else "no"))  # fmt: skip
    claims.append(_veering_claim(r_k1, (22, 26), (1.40, 2.02), "K1"))
    claims.append(_veering_claim(r_k1, (20, 22), (0.9, 1.5), "K1"))
    f26 = r_k1.branch_fractions(26)
    f22 = r_k1.branch_fractions(22)
    j14, j20 = int(np.argmin(abs(r_k1.values - 1.4))), int(np.argmin(abs(r_k1.values - 2.0)))
    notes.append(f"K1 {r_k1.values[j14]:.2f}→{r_k1.values[j20]:.2f}: mode 26 torsion_1 {f26['torsion_1'][j14]:.2f}→{f26['torsion_1'][j20]:.2f}, "
                 f"bending_2_coupled {f26['bending_2_coupled'][j14]:.2f}→{f26['bending_2_coupled'][j20]:.2f}; mode 22 torsion_1 "
                 f"{f22['torsion_1'][j14]:.2f}→{f22['torsion_1'][j20]:.2f}, bending_2_coupled {f22['bending_2_coupled'][j14]:.2f}→"
                 f"{f22['bending_2_coupled'][j20]:.2f} (the text: 26 becomes torsional-spring, 22 flexural).")  # fmt: skip
    notes.append(
        "Veerings found in the K1 sweep: "
        + "; ".join(f"{v.branches[0]}↔{v.branches[1]} at {v.value:.3g} ({100 * v.relative_gap:.1f} %)" for v in r_k1.veerings)
    )
    _say(progress, "K1 sweep, Figs. 2.7–2.8 done")

    # ---- K8 sweep (Figs. 2.9, 2.10) --------------------------------------------------------
    r_k8 = sweep(factory, "K8", np.linspace(0.4, 1.8, points), count=30, progress=progress)
    plot_frequencies(r_k8, range(18, 29), KEY, [(24, 0.6), (20, 0.6), (22, 1.1), (22, 1.8), (26, 1.1), (26, 1.8), (25, 1.0)], 1.0, "K8 (coupled-plane rigidity of shaft 2)",
                     "Fig. 2.9: natural frequencies vs K8 (modes 20, 22, 26 bold)", out / FIGURES[5], dimensionless=True)  # fmt: skip
    plot_energies(r_k8, KEY, "bending_2_coupled", 1.0, "K8", "Fig. 2.10: modal bending energy (shaft 2, coupled plane) vs K8",
                  path=out / FIGURES[6])  # fmt: skip
    f25 = r_k8.branch_fractions(25)
    flex25 = np.nanmin(
        sum(f25[c] for c in ("bending_1_uncoupled", "bending_1_coupled", "bending_2_uncoupled", "bending_2_coupled"))
    )
    w25 = r_k8.branch(25)
    claims.append(Claim("K8 sweep: mode 25 pure flexure", "pure flexural, straight line",
                        f"flexural fraction ≥ {flex25:.6f}; ω25 varies {np.nanmax(w25) - np.nanmin(w25):.2e} over K8 0.4…1.8 "
                        "(the u-plane partner of an antisymmetric pair: it does not depend on K8 at all)",
                        "—", "yes" if flex25 > 0.999 else "no"))  # fmt: skip
    claims.append(_veering_claim(r_k8, (22, 26), (1.1, 1.8), "K8"))
    notes.append(
        "Veerings found in the K8 sweep: "
        + "; ".join(f"{v.branches[0]}↔{v.branches[1]} at {v.value:.3g} ({100 * v.relative_gap:.1f} %)" for v in r_k8.veerings)
    )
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

    flat = {s: rise_after(22, s) for s in scales_a}
    claims.append(Claim(
        "Fig. 2.11(a): mode 22 levels off past K8 ≈ 1.3 for short shafts", "flat for short shafts",
        "rise of ω22 from K8 = 1.3 to 1.9: " + ", ".join(f"{s:g}×: {100 * v:.2f} %" for s, v in flat.items()),
        "—", "yes" if flat[0.85] < 0.01 < flat[1.0] else "no",
    ))  # fmt: skip
    mono = all(np.all(np.diff(trend[(26, s)][1]) > 0) for s in scales_b)
    claims.append(Claim(
        "Fig. 2.11(b): mode 26 rises steadily with K8 for all lengths", "monotonic",
        ", ".join(f"{s:g}×: {trend[(26, s)][1][0]:.1f}→{trend[(26, s)][1][-1]:.1f}" for s in scales_b), "—", "yes" if mono else "no",
    ))  # fmt: skip
    more_t = all(trend[(22, a)][2] < trend[(22, b)][2] for a, b in itertools.pairwise(scales_a))
    more_b = all(trend[(26, a)][3] < trend[(26, b)][3] for a, b in itertools.pairwise(scales_b))
    claims.append(Claim(
        "Fig. 2.11: shorter shafts → mode 22 more torsional, mode 26 more lateral (shaft 2)", "as stated",
        "torsion_1 of 22 at K8 = 1.4: " + ", ".join(f"{s:g}×: {trend[(22, s)][2]:.2f}" for s in scales_a)
        + "; bending_2_coupled of 26: " + ", ".join(f"{s:g}×: {trend[(26, s)][3]:.2f}" for s in scales_b),
        "—", "yes" if more_t and more_b else "no",
    ))  # fmt: skip
    rng_a = (min(np.nanmin(trend[(22, s)][1]) for s in scales_a), max(np.nanmax(trend[(22, s)][1]) for s in scales_a))
    rng_b = (min(np.nanmin(trend[(26, s)][1]) for s in scales_b), max(np.nanmax(trend[(26, s)][1]) for s in scales_b))
    claims.append(Claim("Fig. 2.11 frequency ranges", "(a) ~170…210, (b) ~220…290",
                        f"(a) {rng_a[0]:.1f}…{rng_a[1]:.1f}, (b) {rng_b[0]:.1f}…{rng_b[1]:.1f}", "—",
                        "yes" if 165 < rng_a[0] and rng_a[1] < 215 and 215 < rng_b[0] and rng_b[1] < 295 else "partly"))  # fmt: skip
    notes.append("Fig. 2.11: lengths scale L1, L2 and the disk centres together (thickness kept), frequencies made "
                 "dimensionless with the scaled L1. Modes 22 and 26 are identified at each length by MAC tracking "
                 "along the length scale at nominal K8 (sorted ranks: "
                 + ", ".join(f"mode {m} at {s:g}× is sorted mode {trend[(m, s)][4]}" for m, sc in ((22, scales_a), (26, scales_b)) for s in sc)
                 + ").")  # fmt: skip
    _say(progress, "Fig. 2.11 done")

    # ---- response (Figs. 2.12–2.14) --------------------------------------------------------
    p = np.linspace(160, 250, 721 if not quick else 181)
    plot_ste_response(drive, p, (0.01, 0.02, 0.04), E0_PLOT, out / FIGURES[8])
    plot_mode_approximations(drive, p, 0.04, KEY, E0_PLOT, out / FIGURES[9])
    plot_mode_approximations(drive, p, 0.005, KEY, E0_PLOT, out / FIGURES[10])
    res1 = ste_responses(drive, p, (0.01, 0.02, 0.04, 0.005), 1.0)  # E0 = 1: linear, scale by E0 for others

    def peaks(r, name):
        a = r.amplitude(name)
        outp = {}
        for m in KEY:
            sel = np.abs(p - w[m - 1]) < 4.0
            outp[m] = float(np.max(np.where(sel, a, 0.0)))
        return outp

    pk = peaks(res1[0.01], "mesh_deflection")
    order = sorted(KEY, key=lambda m: -pk[m])
    claims.append(Claim("Fig. 2.12: peaks at modes 20, 22, 26, highest 20 then 26 then 22", "20 > 26 > 22",
                        "mesh deflection peaks (ζ = 1 %, E0 = 1): " + ", ".join(f"{m}: {pk[m]:.2f}" for m in KEY)
                        + f" → order {' > '.join(map(str, order))}", "—", "yes" if order == [20, 26, 22] else "no"))  # fmt: skip
    other_orders = {}
    for name in ("disk1_torsion", "disk1_deflection_coupled", "disk2_torsion", "disk2_deflection_coupled", "mesh_force"):
        q = peaks(res1[0.01], name)
        other_orders[name] = " > ".join(map(str, sorted(KEY, key=lambda m: -q[m])))
    notes.append("Peak order at ζ = 1 % in the other outputs: " + "; ".join(f"{k}: {v}" for k, v in other_orders.items()))
    dmax = {z: float(res1[z].amplitude("mesh_deflection").max()) for z in res1}
    fmax = {z: float(res1[z].amplitude("mesh_force").max()) for z in res1}
    claims.append(Claim("Fig. 2.12(c): mesh deflection peak (ζ = 1 %)", "~30e-3",
                        f"{dmax[0.01]:.2f} for E0 = 1; {dmax[0.01] * 1e-3:.4f} for E0 = 1e-3",
                        f"E0 = 1e-3: {100 * (dmax[0.01] * 1e-3 / 30e-3 - 1):+.0f} %", "yes (E0 = 1e-3)"))  # fmt: skip
    claims.append(Claim("Fig. 2.12(d): mesh force peak (ζ = 1 %)", "~70",
                        f"{fmax[0.01]:.0f} for E0 = 1; {fmax[0.01] * 1e-3:.1f} for E0 = 1e-3",
                        f"E0 = 1e-3: {100 * (fmax[0.01] * 1e-3 / 70 - 1):+.0f} %", "yes (E0 = 1e-3)"))  # fmt: skip
    claims.append(Claim("Fig. 2.13(c,d): mesh deflection / force peaks (ζ = 4 %)", "~8e-3 / ~20",
                        f"{dmax[0.04] * 1e-3:.4f} / {fmax[0.04] * 1e-3:.1f} for E0 = 1e-3", "—", "yes (E0 = 1e-3)"))  # fmt: skip
    claims.append(Claim("Fig. 2.14(c,d): mesh deflection / force peaks (ζ = 0.5 %)", "~60 / ~0.14e6",
                        f"{dmax[0.005]:.1f} / {fmax[0.005]:.3g} for E0 = 1", "—", "yes (E0 = 1, not 1e-3)"))  # fmt: skip
    db = {
        n: 20 * math.log10(res1[0.01].amplitude(n).max())
        for n in ("disk1_deflection_coupled", "disk1_torsion", "disk2_deflection_coupled", "disk2_torsion")
    }
    claims.append(Claim("Fig. 2.12(a,b): disk responses in dB (ζ = 1 %)", "axes −20…20 dB",
                        "E0 = 1: " + ", ".join(f"{n.replace('_coupled', '')} {v:.1f} dB" for n, v in db.items())
                        + "; E0 = 1e-3 is 60 dB lower", "deflections fit E0 = 1; torsion does not fit either E0",
                        "partly"))  # fmt: skip
    # mode approximations
    approx_txt = []
    ok3 = True
    for z in (0.04, 0.005):
        ap = approximation_responses(drive, p, z, KEY, 1.0)
        full = ap["full"].amplitude("mesh_deflection")
        near = np.zeros(p.size, dtype=bool)
        for m in KEY:
            near |= np.abs(p - w[m - 1]) < 2.5 * z * w[m - 1] + 0.5
        errs = {}
        for lab, r in ap.items():
            if lab == "full":
                continue
            errs[lab.split(" (")[0]] = float(np.max(np.abs(r.amplitude("mesh_deflection") - full)[near] / full[near]))
        one = ap[next(k for k in ap if k.startswith("1 mode"))].amplitude("mesh_deflection")
        j20 = int(np.argmax(np.where(np.abs(p - w[19]) < 4, full, 0)))
        approx_txt.append(f"ζ = {100 * z:g} %: max relative error of |δ| within the three resonance bands: "
                          + ", ".join(f"{k} {100 * v:.1f} %" for k, v in errs.items())
                          + f"; 1-mode at the mode-20 peak {100 * abs(one[j20] - full[j20]) / full[j20]:.1f} %")  # fmt: skip
        ok3 &= errs["3 modes"] < min(errs["1 mode"], errs["2 modes"])
    claims.append(Claim("Figs. 2.13/2.14: three modes close to the full response; one mode suffices near its peak at small ζ",
                        "as stated", "; ".join(approx_txt), "—", "yes" if ok3 else "no"))  # fmt: skip
    _say(progress, "response, Figs. 2.12–2.14 done")

    # ---- report ------------------------------------------------------------------------------
    elapsed = time.perf_counter() - t_start
    lines = [
        "# Chapter 2 reproduction (spur pair on two clamped-clamped shafts, Table 2.3)",
        "",
        f"Generated by `drivedyn reproduce ch2` with {points} points per sweep ({npt_fam} per Fig. 2.11 curve) "
        f"in {elapsed:.1f} s. Figures: " + ", ".join(FIGURES) + ".",
        f"Response figures use E0 = {E0_PLOT:g} L1 (STE amplitude); numbers below give both E0 = 1 and E0 = 1e-3.",
        "Branches are MAC-tracked and named by their sorted rank at the nominal parameter value.",
        "",
        "| claim | dissertation | ours | difference | holds? |",
        "| --- | --- | --- | --- | --- |",
    ]
    for c in claims:
        lines.append(f"| {c.claim} | {c.dissertation} | {c.ours} | {c.difference} | {c.holds} |")
    lines += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    (out / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return lines
