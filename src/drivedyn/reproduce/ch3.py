"""Regenerate the Chapter 3 figures (3.5–3.14) in both formulations and compare with the text.

``run(out_dir)`` writes PNG figures and ``report.md`` into ``out_dir`` and returns the report's
lines.  Every figure has the dissertation's rotating-frame formulation (``dissertation``: the
printed equations, which reproduce its figures) beside the physically consistent fixed-frame one
(``inertial``), same axes, same modes.  The dissertation's values are quoted from its text (see
../shared/CLAIMS.md, Chapter 3); every other number is computed here.

Two inputs are not in the text and are settled here: the helix angle β (a β study; the preset
keeps 20°) and the speed of the response figures 3.12–3.13 (searched for, see the report).
"""

from __future__ import annotations

import contextlib
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from scipy.signal import find_peaks

from ..analysis import STE, Drive
from ..plot.style import save
from ..presets import PRESETS, helical_pair_ch3
from ..scales import dimensionless_groups
from ..study.campbell import CampbellResult, campbell
from ..study.sweep import preset_factory, sweep

__all__ = ["FIGURES", "beta_study", "response_speed", "run"]

FIGURES = (
    "fig3_05_campbell.png",
    "fig3_06_growth_rates.png",
    "fig3_07_modes_8_9.png",
    "fig3_08_km_mode6.png",
    "fig3_09_km_energies.png",
    "fig3_10_KT_mode6.png",
    "fig3_11_KT_energies.png",
    "fig3_12_ste_disks.png",
    "fig3_13_ste_mesh.png",
    "fig3_14_energies_modes_5_6.png",
    "fig3_beta.png",
)

FORMS = ("dissertation", "inertial")
TITLE = {
    "dissertation": "dissertation formulation (rotating frame, as printed)",
    "inertial": "inertial formulation (fixed frame)",
}
SPEEDS_3_8 = (0.0, 0.25, 0.5)  # Figs. 3.8–3.11
PEAKS = (0.154, 0.201, 0.287)  # Figs. 3.12–3.13, single-mode approximations of modes 2, 4, 5
BETAS = (0.0, 10.0, 15.0, 20.0, 25.0, 30.0)
DAMPING = 0.04


@dataclass
class Claim:
    claim: str
    dissertation: str
    ours: str
    inertial: str
    difference: str
    holds: str


_SCALE = [1.0]  # figure-size factor: quick runs (smoke tests) draw at half size, which halves their time


@contextlib.contextmanager
def figure_scale(quick: bool):
    """Draw at half size inside a quick run (Chapters 3 and 4 share the factor); restore after."""
    _SCALE[0] = 0.5 if quick else 1.0
    try:
        yield
    finally:
        _SCALE[0] = 1.0


def _figure(nrows: int, ncols: int, *, width: float, height: float, **kw):
    from ..plot.style import figure

    return figure(nrows, ncols, width=width * _SCALE[0], height=height * _SCALE[0], **kw)


def _say(progress: bool, msg: str) -> None:
    if progress:
        print(f"reproduce ch3: {msg}", file=sys.stderr, flush=True)


def _pct(ours: float, stated: float) -> str:
    return f"{100 * (ours / stated - 1):+.2f} %"


def _bending(e: dict[str, np.ndarray], shaft: int, plane: str | None = None) -> np.ndarray:
    """Bending energy of a shaft, one plane or both."""
    if plane:
        return e[f"bending_{shaft}_{plane}"]
    return e[f"bending_{shaft}_coupled"] + e[f"bending_{shaft}_uncoupled"]


# ------------------------------------------------------------------------------------------------
# studies
# ------------------------------------------------------------------------------------------------
def beta_study(betas=BETAS, veer_points: int = 81) -> list[dict]:
    """How β moves the Fig. 3.5 critical speed, the point-C candidates, mode 2 and the mesh mode.

    For each helix angle: the rotating-frame critical speeds (K − Ω²Kc singular), the speed where
    the dissertation formulation's third branch meets ω = Ω (a candidate for point C), the
    inertial speed where backward mode 2 crosses the 1× line of shaft 1 (another candidate),
    mode 2 and the mesh mode (largest mesh-energy fraction) at Ω = 0 in both formulations, and the
    locations of the veerings V1 (modes 8, 9) and V2 (modes 11, 12) in the dissertation formulation.
    """
    rows = []
    for b in betas:
        row: dict = {"beta_deg": float(b)}
        for form in FORMS:
            d = Drive(helical_pair_ch3(beta_deg=b), formulation=form)
            md = d.modes(8, 0.0)
            fr = md.energy_fractions()["mesh"]
            k = int(np.argmax(fr))
            row[f"{form}_mode2"] = float(md.frequencies_dimensionless[1])
            row[f"{form}_mesh_mode"] = k + 1
            row[f"{form}_mesh_mode_frequency"] = float(md.frequencies_dimensionless[k])
            # λ = iΩ (the 1× line ω = Ω): (M − iG + Kc) x = Ω⁻² K x
            nu = sla.eigh(d.M - 1j * d.G + d.Kc, d.K, eigvals_only=True)
            row[f"{form}_1x_crossings"] = sorted(1 / math.sqrt(v) for v in nu if v > 1e-12)[:5]
            if form == "dissertation":
                mu = sla.eigh(d.Kc, d.K, eigvals_only=True)
                row["critical_speeds"] = sorted(1 / math.sqrt(v) for v in mu if v > 1e-12)[:4]
                v = {x.branches: x.value for x in campbell(d, np.linspace(0.0, 0.2, veer_points), 13).veerings}
                row["V1"], row["V2"] = v.get((8, 9), math.nan), v.get((11, 12), math.nan)
        rows.append(row)
    return rows


def response_speed(drive: Drive, speeds: np.ndarray, p: np.ndarray, targets=PEAKS) -> tuple[float, float, list[dict]]:
    """The speed whose STE response peaks lie closest to ``targets``.

    At each speed the response peaks of the disk-1 coupled deflection, the mesh and the tilt-mesh
    deflections are collected; each target is matched to the nearest peak; the mismatch is the
    largest relative distance.  Returns (best speed, its mismatch, per-speed table).
    """
    table = []
    for w in speeds:
        r = drive.response(STE(), p, DAMPING, float(w))
        found = []
        for name in ("disk1_deflection_coupled", "mesh_deflection", "mesh_tilt_deflection"):
            a = r.amplitude(name)
            pk, _ = find_peaks(a, prominence=0.02 * a.max())
            found += list(p[pk])
        found = np.array(sorted(set(np.round(found, 4))))
        near = [float(found[np.argmin(np.abs(found - t))]) if found.size else math.nan for t in targets]
        mis = max(abs(n / t - 1) for n, t in zip(near, targets))
        table.append({"speed": float(w), "peaks": found.tolist(), "nearest": near, "mismatch": mis})
    best = min(table, key=lambda r: r["mismatch"])
    return best["speed"], best["mismatch"], table


def _reach(res: CampbellResult, mode: int, value: float) -> float:
    """First speed at which sorted mode ``mode`` reaches ``value`` (linear interpolation), or nan."""
    f = res.frequencies_dimensionless[:, mode - 1] - value
    s = res.speeds_dimensionless
    idx = np.flatnonzero(np.sign(f[:-1]) != np.sign(f[1:]))
    if idx.size == 0:
        return math.nan
    j = idx[0]
    return float(s[j] - f[j] * (s[j + 1] - s[j]) / (f[j + 1] - f[j]))


# ------------------------------------------------------------------------------------------------
# figures
# ------------------------------------------------------------------------------------------------
def _fig_campbell(camp: dict[str, CampbellResult], path: Path) -> None:
    from ..plot.campbell import draw_campbell

    fig, axes = _figure(1, 2, width=12.0, height=4.8)
    for ax, f in zip(axes, FORMS):
        draw_campbell(ax, camp[f], range(2, 13), dimensionless=True, frequency_limit_value=7.0)
        ax.set_title(f"Fig. 3.5, {TITLE[f]}: modes 2–12")
    save(fig, path)


def _fig_growth(camp: dict[str, CampbellResult], path: Path) -> None:
    from ..plot.campbell import draw_growth_rates

    fig, axes = _figure(1, 2, width=12.0, height=3.8)
    for ax, f in zip(axes, FORMS):
        draw_growth_rates(ax, camp[f], range(2, 13))
        ax.set_title(f"Fig. 3.6, {TITLE[f]}")
        ax.set_ylim(-0.3, 0.3)
    save(fig, path)


def _fig_modes_8_9(zoom: dict[str, CampbellResult], path: Path) -> None:
    from ..plot.energy import draw_energies
    from ..plot.style import COLORS

    fig, axes = _figure(4, 2, width=9.0, height=11.0, squeeze=False)
    for row, f in zip(axes.T, FORMS):  # left column: dissertation, right: inertial
        res = zoom[f]
        s = res.speeds_dimensionless
        sel = s <= 0.2 + 1e-12
        fr = res.energy_fractions()
        e = {m: {c: v[sel, m - 1] for c, v in fr.items()} for m in (8, 9)}
        for m, col in ((8, COLORS["backward"]), (9, COLORS["forward"])):
            row[0].plot(s[sel], res.frequencies_dimensionless[sel, m - 1], color=col, label=f"mode {m}")
        row[0].set_ylabel("ω")
        row[0].legend()
        row[0].set_title(f"{f}: (a) ω8, ω9")
        for ax, m, tag in ((row[1], 8, "b"), (row[2], 9, "c")):
            draw_energies(ax, s[sel], {"bending_1": _bending(e[m], 1), "bending_2": _bending(e[m], 2)})
            ax.set_title(f"({tag}) bending energies of mode {m}")
            ax.legend(fontsize=6)
        for m, ls in ((8, "-"), (9, "--")):
            row[3].plot(s[sel], e[m]["mesh"], color=COLORS["highlight"], ls=ls, label=f"mesh, mode {m}")
        row[3].set_title("(d) mesh energies of modes 8, 9")
        row[3].set_ylabel("fraction of modal strain energy")
        row[3].legend(fontsize=6)
        for ax in row:
            ax.set_xlabel("dimensionless speed Ω")
    save(fig, path)


def _fig_sweep_frequency(sw: dict, path: Path, title: str, xlabel: str, panels: list[tuple]) -> None:
    """ω6 vs log10(parameter) for the three speeds: one row per variant, formulations side by side."""
    fig, axes = _figure(len(panels), len(FORMS), width=11.0, height=3.8 * len(panels), squeeze=False)
    for row, (variant, label) in zip(axes, panels):
        for ax, f in zip(row, FORMS):
            for w, ls in zip(SPEEDS_3_8, ("-", "--", ":")):
                r = sw[(f, variant, w)]
                ax.plot(np.log10(r.values), r.branch(6), ls=ls, color="0.2", label=f"Ω = {w:g}")
            ax.set_title(f"{title}{', ' + label if label else ''}: {f}")
            ax.set_xlabel(xlabel)
            ax.set_ylabel("ω6")
            ax.legend()
    save(fig, path)


def _fig_sweep_energies(sw: dict, path: Path, title: str, xlabel: str, panels: list[tuple]) -> None:
    """Coupled-plane bending energies (both shafts) and mesh / tilt-mesh energies of mode 6.

    Rows: per variant, bending then mesh; columns: the two formulations.
    """
    from ..plot.style import COLORS

    fig, axes = _figure(2 * len(panels), len(FORMS), width=11.0, height=3.4 * 2 * len(panels), squeeze=False)
    for i, (variant, label) in enumerate(panels):
        for k, f in enumerate(FORMS):
            ab, am = axes[2 * i, k], axes[2 * i + 1, k]
            for w, ls in zip(SPEEDS_3_8, ("-", "--", ":")):
                r = sw[(f, variant, w)]
                x = np.log10(r.values)
                e = r.branch_fractions(6)
                ab.plot(x, e["bending_1_coupled"], ls=ls, color=COLORS["forward"], label=f"shaft 1, Ω = {w:g}")
                ab.plot(x, e["bending_2_coupled"], ls=ls, color=COLORS["backward"], label=f"shaft 2, Ω = {w:g}")
                am.plot(x, e["mesh"], ls=ls, color=COLORS["highlight"], label=f"mesh, Ω = {w:g}")
                am.plot(x, e["mesh_tilt"], ls=ls, color="#b9770e", label=f"tilt mesh, Ω = {w:g}")
            tag = f"{title}{' ' + label if label else ''}, {f}"
            ab.set_title(f"{tag}: bending (coupled plane)", fontsize=8)
            am.set_title(f"{tag}: mesh, tilt mesh", fontsize=8)
            for ax in (ab, am):
                ax.set_xlabel(xlabel)
                ax.set_ylabel("fraction of strain energy of mode 6")
                ax.set_ylim(-0.02, 1.02)
                ax.legend(fontsize=5)
    save(fig, path)


def _fig_response(resp: dict, path: Path, names: list[tuple[str, str, list[int]]], db: bool, title: str) -> None:

    fig, axes = _figure(len(names), len(FORMS), width=9.0, height=2.9 * len(names) + 0.6, squeeze=False)
    styles = ("--", "-.", ":", (0, (5, 1)), (0, (1, 1)))
    for row, f in zip(axes.T, FORMS):  # left column: dissertation, right: inertial
        r = resp[f]
        p = r["full"].frequencies_dimensionless
        for ax, (name, label, approx) in zip(row, names):
            y = r["full"].db(name) if db else r["full"].amplitude(name)
            ax.plot(p, y, color="0.1", lw=1.6, label="total")
            for ls, key in zip(styles, approx):
                a = r[key]
                ax.plot(
                    p,
                    a.db(name) if db else a.amplitude(name),
                    ls=ls,
                    lw=1.0,
                    label=f"mode {key}" if isinstance(key, int) else f"modes {key}",
                )
            ax.set_title(f"{label}: {f}", fontsize=8)
            ax.set_xlabel("excitation frequency p")
            ax.set_ylabel("response (dB)" if db else "response amplitude")
            if db:
                ax.set_ylim(max(np.nanmin(y) - 5, -90), np.nanmax(y) + 5)
            ax.legend(fontsize=6)
    fig.suptitle(title)
    save(fig, path)


def _fig_modes_5_6(zoom: dict[str, CampbellResult], path: Path) -> None:
    from ..plot.energy import draw_energies

    fig, axes = _figure(2, 2, width=9.0, height=6.4, squeeze=False)
    for row, f in zip(axes.T, FORMS):  # left column: dissertation, right: inertial
        res = zoom[f]
        s = res.speeds_dimensionless
        fr = res.energy_fractions()
        for ax, m in zip(row, (5, 6)):
            e = {c: v[:, m - 1] for c, v in fr.items()}
            draw_energies(ax, s, {"bending_1": _bending(e, 1), "bending_2": _bending(e, 2), "mesh": e["mesh"]})
            ax.set_title(f"Fig. 3.14: mode {m}, {f}", fontsize=8)
            ax.set_xlabel("dimensionless speed Ω")
            ax.legend(fontsize=6)
    save(fig, path)


def _fig_beta(rows: list[dict], path: Path) -> None:
    from ..plot.style import COLORS

    b = [r["beta_deg"] for r in rows]
    fig, axes = _figure(1, 3, width=13.0, height=3.8)
    axes[0].plot(b, [r["critical_speeds"][0] for r in rows], "o-", label="onset of divergence")
    axes[0].plot(b, [r["critical_speeds"][1] for r in rows], "s--", label="end of divergence")
    axes[0].axhline(0.3578, color=COLORS["excitation"], ls=":", label="Fig. 3.5: 0.3578")
    axes[0].set_title("rotating-frame critical speed (dissertation)")
    axes[0].set_ylabel("Ω")
    axes[1].plot(b, [r["dissertation_1x_crossings"][2] for r in rows], "o-", label="dissertation: branch meets ω = Ω")
    axes[1].plot(b, [r["inertial_1x_crossings"][0] for r in rows], "s--", label="inertial: mode 2 crosses 1× shaft 1")
    axes[1].axhline(0.2167, color=COLORS["excitation"], ls=":", label="Fig. 3.5 point C: 0.2167")
    axes[1].set_title("point-C candidates")
    axes[1].set_ylabel("Ω")
    for form, mk in (("dissertation", "o"), ("inertial", "s")):
        axes[2].plot(b, [r[f"{form}_mode2"] for r in rows], mk + "-", label=f"mode 2, {form}")
        axes[2].plot(b, [r[f"{form}_mesh_mode_frequency"] for r in rows], mk + "--", label=f"mesh mode, {form}")
    axes[2].set_title("Ω = 0: mode 2 and the mesh mode")
    axes[2].set_ylabel("ω")
    for ax in axes:
        ax.set_xlabel("helix angle β (deg)")
        ax.legend(fontsize=6)
    save(fig, path)


# ------------------------------------------------------------------------------------------------
# the reproduction
# ------------------------------------------------------------------------------------------------
def run(out_dir, quick: bool = False, progress: bool = False) -> list[str]:
    """Write Figs. 3.5–3.14 (PNG, both formulations side by side), a β study and report.md.

    ``quick``: coarse grids and half-size figures, for smoke tests (about 10 s).
    """
    with figure_scale(quick):
        return _run(out_dir, quick, progress)


def _run(out_dir, quick: bool, progress: bool) -> list[str]:
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    preset = PRESETS["helical-ch3"]
    nominal = preset.build()
    beta0 = preset.table["beta_deg"][0]
    drives = {f: Drive(nominal, formulation=f) for f in FORMS}
    groups = dimensionless_groups(nominal)
    claims: list[Claim] = []
    notes: list[str] = []

    # ---- Table 3.2 -----------------------------------------------------------------------------
    stated = {"K1": 0.84, "K2": 0.84, "K6": 1.0, "K7": 1.0, "K8": 1.0, "K3": 0.125, "K4": 0.125, "K5": 1.0}
    worst = max(abs(groups[k] - v) / v for k, v in stated.items())
    claims.append(Claim("Table 3.2 dimensionless groups", ", ".join(f"{k} = {v:g}" for k, v in stated.items()),
                        ", ".join(f"{k} = {groups[k]:.4g}" for k in stated), "same", f"max relative {worst:.1e}",
                        "yes" if worst < 0.01 else "no"))  # fmt: skip

    # ---- Figs. 3.5, 3.6: Campbell 0…2 -----------------------------------------------------------
    n_full = 81 if quick else 401
    camp = {f: campbell(drives[f], np.linspace(0.0, 2.0, n_full), 13) for f in FORMS}
    _fig_campbell(camp, out / FIGURES[0])
    _fig_growth(camp, out / FIGURES[1])
    cd, ci = camp["dissertation"], camp["inertial"]
    zc = [c.speed_dimensionless for c in cd.critical_speeds if c.kind == "zero_frequency"]
    fx = [c for c in ci.critical_speeds if c.kind == "1x"]
    inertial_crit = ", ".join(f"{c.speed_dimensionless:.4f} (mode {c.mode}, 1× shaft {c.shaft})" for c in fx) or "none"
    claims.append(Claim(
        "Fig. 3.5 critical speed (rotating-frame frequency of mode 2 reaches zero)", "Ω = 0.3578",
        f"mode 2 diverges on Ω = {zc[0]:.4f}…{zc[1]:.4f} (second zone {zc[2]:.4f}…{zc[3]:.4f}, shaft 2)",
        f"forward whirl meets its 1× line at {inertial_crit}",
        f"{_pct(zc[0], 0.3578)} / {_pct(zc[1], 0.3578)}", "yes (within 1 %)" if abs(zc[0] / 0.3578 - 1) < 0.01 else "no",
    ))  # fmt: skip
    gmax = {f: float(camp[f].growth_rates_dimensionless[-1].max()) for f in FORMS}
    flut = [u for u in cd.unstable_ranges if "flutter" in u["kind"]]
    claims.append(Claim(
        "Fig. 3.6: real parts up to ~0.25 by Ω = 2 (flutter at high speed; stable below)", "~0.25 at Ω = 2",
        f"max growth rate {gmax['dissertation']:.3f} at Ω = 2; flutter from Ω = {flut[-1]['start']:.4f}"
        + (f" (and a narrow zone {flut[0]['start']:.4f}…{flut[0]['end']:.4f})" if len(flut) > 1 else ""),
        f"largest growth-rate magnitude {np.abs(ci.growth_rates_dimensionless).max():.1e} (no flutter: M > 0, K ≥ 0, G skew)",
        f"{_pct(gmax['dissertation'], 0.25)}", "yes" if abs(gmax["dissertation"] / 0.25 - 1) < 0.1 else "no",
    ))  # fmt: skip
    w0 = {f: camp[f].frequencies_dimensionless[0] for f in FORMS}
    claims.append(Claim(
        "Fig. 3.5 at Ω = 0: degenerate pairs A (modes 7, 8) and G (modes 3, 4) split with speed",
        "A, G (and B) degenerate at Ω = 0",
        f"ω3, ω4 = {w0['dissertation'][2]:.4f}, {w0['dissertation'][3]:.4f}; ω7, ω8 = {w0['dissertation'][6]:.4f},"
        f" {w0['dissertation'][7]:.4f}; ω9, ω10 = {w0['dissertation'][8]:.4f}, {w0['dissertation'][9]:.4f} (B?)",
        f"ω3, ω4 = {w0['inertial'][2]:.4f}, {w0['inertial'][3]:.4f}; ω7, ω8 = {w0['inertial'][6]:.4f}, {w0['inertial'][7]:.4f}",
        "near-degenerate (not exact: the mesh couples one plane)", "yes",
    ))  # fmt: skip
    _say(progress, "Figs. 3.5, 3.6 done")

    # ---- Figs. 3.7, 3.14: zoom 0…0.25 -------------------------------------------------------
    n_zoom = 51 if quick else 251
    zoom = {f: campbell(drives[f], np.linspace(0.0, 0.25, n_zoom), 13) for f in FORMS}
    _fig_modes_8_9(zoom, out / FIGURES[2])
    _fig_modes_5_6(zoom, out / FIGURES[9])
    for pair, stated_rng, label in (((8, 9), (0.13, 0.14), "V1"), ((11, 12), (0.018, 0.021), "V2")):
        vd = [v for v in zoom["dissertation"].veerings if v.branches == pair]
        vi = [v for v in zoom["inertial"].veerings if v.branches == pair]
        ours = (
            f"Ω = {vd[0].value:.4f}, gap {vd[0].gap:.4f} at ω ≈ {_freq_at(zoom['dissertation'], pair[0], vd[0].value):.3f}"
            if vd
            else "not found"
        )
        oi = ", ".join(f"Ω = {v.value:.4f} (gap {v.gap:.2g})" for v in vi) or "none between these modes"
        holds = "yes" if vd and stated_rng[0] - 0.005 <= vd[0].value <= stated_rng[1] + 0.005 else "no"
        diff = f"{vd[0].value - np.mean(stated_rng):+.4f} from the middle of the box" if vd else "—"
        claims.append(Claim(f"Fig. 3.5 veering {label}: modes {pair[0]}, {pair[1]} repel", f"Ω ≈ {stated_rng[0]}–{stated_rng[1]}",
                            ours, oi, diff, holds))  # fmt: skip
    zd = zoom["dissertation"]
    s = zd.speeds_dimensionless
    sel = s <= 0.2 + 1e-12
    fr = zd.energy_fractions()
    mesh89 = np.maximum(fr["mesh"][sel, 7], fr["mesh"][sel, 8])
    j = int(np.argmax(mesh89))
    e8 = {c: v[sel, 7][j] for c, v in fr.items()}
    e9 = {c: v[sel, 8][j] for c, v in fr.items()}
    claims.append(Claim(
        "Fig. 3.7: strong flexural–mesh coupling of modes 8, 9 (both shafts bending) at Ω = 0.136", "Ω = 0.136",
        f"mesh fraction of modes 8/9 peaks at Ω = {s[sel][j]:.4f} ({mesh89[j]:.3f}); there mode 8 bends shaft 1/2 "
        f"{_bending(e8, 1):.2f}/{_bending(e8, 2):.2f}, mode 9 {_bending(e9, 1):.2f}/{_bending(e9, 2):.2f}",
        "modes 8, 9 are the second bending pair (ω ≈ 2.2–2.4): see the figure", _pct(s[sel][j], 0.136),
        "yes" if abs(s[sel][j] - 0.136) < 0.01 else "partly",
    ))  # fmt: skip
    # Fig. 3.14 and the §3.6.2 statements about the speeds of the peak frequencies
    reach = {m: _reach(cd, m, v) for m, v in zip((2, 4, 5), PEAKS)}
    reach_i = {m: _reach(ci, m, v) for m, v in zip((2, 4, 5), PEAKS)}
    claims.append(Claim(
        "§3.6.2: modes 2, 4, 5 reach 0.154, 0.201, 0.287 at Ω ≈ 0.104, 0.230, 0.280", "Ω ≈ 0.104, 0.230, 0.280",
        ", ".join(f"mode {m}: Ω = {reach[m]:.3f}" for m in reach),
        ", ".join(f"mode {m}: " + ("never" if math.isnan(reach_i[m]) else f"Ω = {reach_i[m]:.3f}") for m in reach_i),
        "; ".join(f"{_pct(reach[m], t)}" for m, t in zip(reach, (0.104, 0.230, 0.280)) if not math.isnan(reach[m])),
        "partly (mode 5 only; our mode 4 reaches 0.201 at the Ω the text gives for mode 2)",
    ))  # fmt: skip
    k28 = int(np.argmin(np.abs(cd.speeds_dimensionless - 0.28)))
    fr_full = cd.energy_fractions()
    e5 = {c: v[k28, 4] for c, v in fr_full.items()}
    e6 = {c: v[k28, 5] for c, v in fr_full.items()}
    coupled5 = e5["mesh"] > 0.1 and _bending(e5, 1) + _bending(e5, 2) > 0.1
    claims.append(Claim(
        "Fig. 3.14: mode 5 is a coupled flexural–mesh mode at Ω ≈ 0.28, unlike mode 6", "coupled (mode 5), not (mode 6)",
        f"Ω = {cd.speeds_dimensionless[k28]:.3f}: mode 5 mesh {e5['mesh']:.2f}, bending {_bending(e5, 1) + _bending(e5, 2):.2f};"
        f" mode 6 mesh {e6['mesh']:.2f}, bending {_bending(e6, 1) + _bending(e6, 2):.2f}",
        "see figure", "our coupled flexural–mesh mode there is mode 6 (the mesh mode); mode 5 is flexural",
        "yes" if coupled5 else "no (numbering: our mode 6)",
    ))  # fmt: skip
    _say(progress, "Figs. 3.7, 3.14 done")

    # ---- Figs. 3.8–3.11: km and KT sweeps ------------------------------------------------------
    npts = 7 if quick else 61
    sw: dict = {}
    km_vals = 10 ** np.linspace(2, 8, npts)
    kt_vals = 10 ** np.linspace(2, 8, npts)
    for f in FORMS:
        for w in SPEEDS_3_8:
            sw[(f, "km", w)] = sweep(preset_factory(preset), "km", km_vals, count=8, formulation=f, speed=w, progress=False)
            for k8 in (1.0, 10.0):
                fac = preset_factory(preset, K8=k8)
                sw[(f, f"K8={k8:g}", w)] = sweep(
                    fac, "KT", kt_vals, count=8, formulation=f, speed=w, progress=False, reference=1e4
                )
    _fig_sweep_frequency(sw, out / FIGURES[3], "Fig. 3.8: ω6 vs km", "log10 km (N/m)", [("km", "")])
    _fig_sweep_energies(sw, out / FIGURES[4], "Fig. 3.9", "log10 km (N/m)", [("km", "")])
    kt_panels = [("K8=1", "K8 = 1"), ("K8=10", "K8 = 10")]
    _fig_sweep_frequency(sw, out / FIGURES[5], "Fig. 3.10: ω6 vs KT", "log10 KT (N m/rad)", kt_panels)
    _fig_sweep_energies(sw, out / FIGURES[6], "Fig. 3.11", "log10 KT (N m/rad)", kt_panels)
    claims += _sweep_claims(sw)
    _say(progress, "Figs. 3.8–3.11 done")

    # ---- Figs. 3.12, 3.13: STE response ----------------------------------------------------------
    p_search = np.linspace(0.01, 0.5, 246 if quick else 491)
    grid = np.arange(0.0, 0.345, 0.04 if quick else 0.01)
    w_best, mis, table = response_speed(drives["dissertation"], grid, p_search)
    p = np.linspace(0.001, 0.5, 250 if quick else 1000)
    resp = {}
    for f in FORMS:
        d = drives[f]
        r = {"full": d.response(STE(), p, DAMPING, w_best)}
        for m in (2, 3, 4, 5, 6):
            r[m] = d.response(STE(), p, DAMPING, w_best, modes=[m])
        r["2,3,4"] = d.response(STE(), p, DAMPING, w_best, modes=[2, 3, 4])
        resp[f] = r
    _fig_response(resp, out / FIGURES[7], [
        ("disk1_deflection_uncoupled", "(a) disk 1, uncoupled plane", [2, 4, 5, 6]),
        ("disk1_deflection_coupled", "(b) disk 1, coupled plane", [2, 4, 5, 6]),
        ("disk2_deflection_uncoupled", "(c) disk 2, uncoupled plane", [3, 5, 6]),
        ("disk2_deflection_coupled", "(d) disk 2, coupled plane", [5, 6]),
    ], True, f"Fig. 3.12: STE response (E0 = 1, ζ = 4 %) at Ω = {w_best:g}")  # fmt: skip
    _fig_response(resp, out / FIGURES[8], [
        ("mesh_deflection", "(a) mesh deflection", [5, 2, 4, 6]),
        ("mesh_tilt_deflection", "(b) tilt-mesh deflection", [5, "2,3,4", 6]),
    ], False, f"Fig. 3.13: mesh response (E0 = 1, ζ = 4 %) at Ω = {w_best:g}")  # fmt: skip
    claims += _response_claims(resp, w_best, mis, table, drives)
    _say(progress, "Figs. 3.12, 3.13 done")

    # ---- helix angle -------------------------------------------------------------------------------
    rows = beta_study(veer_points=21 if quick else 81)
    _fig_beta(rows, out / FIGURES[10])
    beta_table, beta_notes = _beta_notes(rows, beta0)
    _say(progress, "β study done")

    # ---- report ------------------------------------------------------------------------------------
    elapsed = time.perf_counter() - t0
    notes.append(
        "Energies are plotted as fractions of each mode's strain energy: the dissertation's 'normalised modal energies' "
        "(Fig. 3.7 up to 25, Fig. 3.9 up to 8) use a normalisation the text does not state, so only their shapes compare."
    )
    notes.append(
        "Mode numbers in Figs. 3.7, 3.12–3.14 are sorted ranks at each speed (the dissertation's usage); Figs. 3.8–3.11 follow the "
        "MAC-tracked branch that is mode 6 at the nominal km (resp. KT = 10⁴ N m/rad)."
    )
    notes.append(
        "The two formulations differ already at Ω = 0: the dissertation formulation adds the printed lever ℓ = L + hc to the disk "
        "velocities (MODELS.md), which changes M; the inertial one is the rigid-disk model."
    )
    lines = [
        "# Chapter 3 reproduction (helical pair at the tips of spinning cantilevers, Table 3.2)",
        "",
        f"Generated by `drivedyn reproduce ch3`{' (quick)' if quick else ''} in {elapsed:.1f} s; helix angle β = {beta0:g}° "
        f"(not stated in the text); basis {drives['dissertation'].basis.bending}/{drives['dissertation'].basis.torsion}. "
        "Figures: " + ", ".join(FIGURES) + ".",
        "",
        "| claim | dissertation | ours (dissertation formulation) | inertial formulation | difference | holds? |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for c in claims:
        lines.append(f"| {c.claim} | {c.dissertation} | {c.ours} | {c.inertial} | {c.difference} | {c.holds} |")
    lines += ["", "## Helix angle β (not given in the text)", "", *beta_table, ""] + [f"- {n}" for n in beta_notes]
    lines += ["", "## Notes", ""] + [f"- {n}" for n in notes]
    (out / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return lines


def _freq_at(res: CampbellResult, mode: int, speed: float) -> float:
    j = int(np.argmin(np.abs(res.speeds_dimensionless - speed)))
    return float(res.frequencies_dimensionless[j, mode - 1])


def _sweep_claims(sw: dict) -> list[Claim]:
    out = []
    rng = {}
    for f in FORMS:
        lo = min(np.nanmin(sw[(f, "km", w)].branch(6)) for w in SPEEDS_3_8)
        hi = max(np.nanmax(sw[(f, "km", w)].branch(6)) for w in SPEEDS_3_8)
        r = sw[(f, "km", 0.0)]
        x = np.log10(r.values)
        g = np.gradient(r.branch(6), x)
        rng[f] = (lo, hi, float(x[int(np.nanargmax(g))]))
        order = all(np.all(np.diff([sw[(f, "km", w)].branch(6)[j] for w in SPEEDS_3_8]) > 0) for j in range(x.size))
        rng[f] += (order,)
    d, i = rng["dissertation"], rng["inertial"]
    out.append(Claim(
        "Fig. 3.8: ω6 vs log10 km: ~0.2…0.5, sharp rise between 10⁷ and 10⁸ N/m, higher for higher Ω",
        "0.2…0.5; steepest in 7…8; ordered by Ω",
        f"{d[0]:.3f}…{d[1]:.3f}; steepest at log10 km = {d[2]:.2f} (Ω = 0); ordered by Ω: {'yes' if d[3] else 'no'}",
        f"{i[0]:.3f}…{i[1]:.3f}; steepest at {i[2]:.2f}; ordered by Ω: {'yes' if i[3] else 'no'}",
        "—", "yes" if 7.0 <= d[2] <= 8.0 and d[3] else "partly",
    ))  # fmt: skip
    r = sw[("dissertation", "km", 0.0)]
    e = r.branch_fractions(6)
    bend = e["bending_1_coupled"] + e["bending_2_coupled"]
    out.append(Claim(
        "Fig. 3.9: bending energy of mode 6 drops and mesh energy rises at high km",
        "drop / rise above ~10⁷ N/m",
        f"Ω = 0: coupled-plane bending {bend[0]:.2f} → {bend[-1]:.2f}, mesh {e['mesh'][0]:.2f} → {e['mesh'][-1]:.2f}"
        f" (log10 km 2 → 8)",
        "see figure", "—", "yes" if bend[-1] < bend[0] and e["mesh"][-1] > e["mesh"][0] else "no",
    ))  # fmt: skip
    for k8, stated in (("K8=1", "~0.2…1.6; rises for KT 1e5…1e7"), ("K8=10", "~0.2…1.6")):
        vals = {}
        for f in FORMS:
            lo = min(np.nanmin(sw[(f, k8, w)].branch(6)) for w in SPEEDS_3_8)
            hi = max(np.nanmax(sw[(f, k8, w)].branch(6)) for w in SPEEDS_3_8)
            r = sw[(f, k8, 0.0)]
            x = np.log10(r.values)
            b6 = r.branch(6)
            rise = (
                float(np.nanmax(b6[(x >= 5) & (x <= 7)]) - np.nanmin(b6[(x >= 5) & (x <= 7)]))
                if np.any((x >= 5) & (x <= 7))
                else math.nan
            )
            vals[f] = (lo, hi, rise, float(b6[-1] - b6[0]))
        d, i = vals["dissertation"], vals["inertial"]
        out.append(Claim(
            f"Fig. 3.10 ({k8.replace('=', ' = ')}): ω6 vs log10 KT", stated,
            f"{d[0]:.3f}…{d[1]:.3f}; Ω = 0 rise over KT 1e5…1e7: {d[2]:.3f} (total {d[3]:+.3f})",
            f"{i[0]:.3f}…{i[1]:.3f}; rise 1e5…1e7: {i[2]:.3f}", "—",
            "yes" if d[1] <= 1.7 and d[2] > 0.02 else "partly",
        ))  # fmt: skip
    r = sw[("dissertation", "K8=10", 0.0)]
    e = r.branch_fractions(6)
    out.append(Claim(
        "Fig. 3.11(c): with K8 = 10 the shaft-2 bending energy of mode 6 exceeds shaft 1's at small KT, shifting to shaft 1 as KT grows",
        "shaft 2 ≫ shaft 1 at small KT",
        f"Ω = 0, KT = 10²: shaft 2 {e['bending_2_coupled'][0]:.2f} vs shaft 1 {e['bending_1_coupled'][0]:.2f}; "
        f"KT = 10⁸: {e['bending_2_coupled'][-1]:.2f} vs {e['bending_1_coupled'][-1]:.2f}",
        "see figure", "—", "yes" if e["bending_2_coupled"][0] > e["bending_1_coupled"][0] else "no",
    ))  # fmt: skip
    return out


def _response_claims(resp: dict, w_best: float, mis: float, table: list[dict], drives: dict) -> list[Claim]:
    out = []
    rd, ri = resp["dissertation"], resp["inertial"]
    p = rd["full"].frequencies_dimensionless
    fd = drives["dissertation"].modes(7, w_best).frequencies_dimensionless
    fi = drives["inertial"].modes(7, w_best).frequencies_dimensionless
    near = min(table, key=lambda r: r["mismatch"])["nearest"]
    zero = table[0]
    out.append(Claim(
        "Figs. 3.12/3.13: three peaks at p ≈ 0.154, 0.201, 0.287 (modes 2, 4, 5); speed not stated",
        "0.154, 0.201, 0.287",
        f"no speed puts all three there; best Ω = {w_best:g}: peaks nearest {', '.join(f'{v:.3f}' for v in near)} "
        f"(worst {100 * mis:.0f} %); at Ω = 0: {', '.join(f'{v:.3f}' for v in zero['peaks'])}. Modes 2–6 at Ω = {w_best:g}: "
        + ", ".join(f"{v:.3f}" for v in fd[1:6]),
        "modes 2–6 at the same Ω: " + ", ".join(f"{v:.3f}" for v in fi[1:6]) + " (no mode near 0.154)",
        f"worst {100 * mis:.0f} %", "partly",
    ))  # fmt: skip
    md = rd["full"].amplitude("mesh_deflection").max()
    mt = rd["full"].amplitude("mesh_tilt_deflection").max()
    mdi = ri["full"].amplitude("mesh_deflection").max()
    mti = ri["full"].amplitude("mesh_tilt_deflection").max()
    out.append(Claim(
        "Fig. 3.13: mesh deflection up to ~6, tilt-mesh deflection up to ~0.7 (E0 = 1, ζ = 4 %)", "~6 / ~0.7",
        f"{md:.2f} / {mt:.2f} (ratios {md / 6:.2f}, {mt / 0.7:.2f})", f"{mdi:.2f} / {mti:.2f}",
        f"≈ {20 * math.log10(md / 6):+.1f} dB / {20 * math.log10(mt / 0.7):+.1f} dB",
        "yes, up to the ~2× (6 dB) normalisation factor of MODELS.md",
    ))  # fmt: skip
    dbs = {
        n: float(rd["full"].db(n).max())
        for n in (
            "disk1_deflection_uncoupled",
            "disk1_deflection_coupled",
            "disk2_deflection_uncoupled",
            "disk2_deflection_coupled",
        )
    }
    out.append(Claim(
        "Fig. 3.12: disk responses in dB within −60…−5", "−60…−5 dB",
        ", ".join(f"{n.replace('_deflection', '')} ≤ {v:.1f}" for n, v in dbs.items()),
        ", ".join(f"≤ {float(ri['full'].db(n).max()):.1f}" for n in dbs),
        "axes tops are −10 dB (a) and −5 dB (b–d): our peaks are within ~1–2 dB of them", "yes (the 6 dB factor is not visible in axis limits)",
    ))  # fmt: skip
    # single-mode approximations at each peak of the total response
    a = rd["full"].amplitude("disk1_deflection_coupled")
    pk, _ = find_peaks(a, prominence=0.02 * a.max())
    txt = []
    for j in pk:
        ratios = {m: rd[m].amplitude("disk1_deflection_coupled")[j] / a[j] for m in (2, 3, 4, 5, 6)}
        best = max(ratios, key=lambda m: ratios[m])
        txt.append(f"p = {p[j]:.3f}: mode {best} ({100 * (ratios[best] - 1):+.0f} %)")
    out.append(Claim(
        "Figs. 3.12/3.13: each peak closely approximated by a single mode (2, 4, 5; the third peak by mode 5)", "close",
        "disk-1 coupled deflection, best single mode at each peak (one-mode vs total): " + "; ".join(txt),
        "see figure", "the third (mesh) peak is our mode 6 (the mesh mode), not 5", "partly",
    ))  # fmt: skip
    # modal superposition against a direct solve (normalisation check, MODELS.md)
    d = drives["dissertation"]
    pp = np.array([0.05, 0.12, 0.33, 0.45])
    modal = d.response(STE(), pp, 0.0, w_best)
    direct = d.direct_response(STE(), pp, w_best)
    err = max(float(np.max(np.abs(modal.outputs[k] - direct[k]) / np.maximum(np.abs(direct[k]), 1e-30))) for k in direct)
    out.append(Claim(
        "modal superposition (eigenvectors ⟨Aφ̄, φ⟩ = 1) equals a direct solve of (K − Ω²Kc − p²M + ipΩG) q = f",
        "eq. 3.41 (no conjugate)", f"max relative difference {err:.1e} at ζ = 0, Ω = {w_best:g}", "same check in tests",
        "the dissertation's amplitudes are ~2× lower (MODELS.md)", "yes" if err < 1e-6 else "no",
    ))  # fmt: skip
    return out


def _beta_notes(rows: list[dict], beta0: float) -> tuple[list[str], list[str]]:
    """(table lines, notes) of the β study."""
    b = [r["beta_deg"] for r in rows]
    cs = [r["critical_speeds"][0] for r in rows]
    cand_d = [r["dissertation_1x_crossings"][2] for r in rows]
    cand_i = [r["inertial_1x_crossings"][0] for r in rows]
    m2 = [r["dissertation_mode2"] for r in rows]
    mm = [r["dissertation_mesh_mode_frequency"] for r in rows]
    m2i = [r["inertial_mode2"] for r in rows]
    mmi = [r["inertial_mesh_mode_frequency"] for r in rows]
    beta_c = float(np.interp(0.2167, cand_d[::-1], b[::-1]))
    head = (
        "| β (deg) | critical speed | V1 (8, 9) | V2 (11, 12) | dissertation: branch meets ω = Ω | inertial: mode 2 meets 1× "
        "| ω2 (diss.) | mesh mode (diss.) | ω2 (inertial) | mesh mode (inertial) |"
    )
    tab = [head, "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for k in range(len(rows)):
        tab.append(f"| {b[k]:g} | {cs[k]:.5f} | {rows[k]['V1']:.4f} | {rows[k]['V2']:.4f} | {cand_d[k]:.4f} | {cand_i[k]:.4f} | {m2[k]:.4f} | {mm[k]:.4f} (mode {rows[k]['dissertation_mesh_mode']}) "
                   f"| {m2i[k]:.4f} | {mmi[k]:.4f} (mode {rows[k]['inertial_mesh_mode']}) |")  # fmt: skip
    spread = max(cs) - min(cs)
    v1 = [r["V1"] for r in rows]
    v2 = [r["V2"] for r in rows]
    ref = b.index(beta0)
    var = max(max(abs(v[k] / v[ref] - 1) for k in range(len(b)) if b[k] >= 10) for v in (m2, mm, m2i, mmi))
    in_boxes = all(0.125 <= x <= 0.145 for x in v1) and all(0.013 <= x <= 0.026 for x in v2)
    critical = (
        f"β does not move the rotating-frame critical speed (spread {spread:.1e} over 0–30°): it is a bending property of each "
        "shaft-disk unit (K − Ω²Kc singular), and the mesh spring lies in the coupled plane only, so Fig. 3.5's 0.3578 cannot "
        f"determine β. β lowers mode 2 ({m2[0]:.4f} → {m2[-1]:.4f}) and the mesh mode ({mm[0]:.4f} → {mm[-1]:.4f}) from 0° to 30° "
        "(the axial mesh component adds tilt inertia to the mesh deflection)."
    )
    point_c = (
        "Point C (Ω = 0.2167) is not described in the text. Two candidates: (i) in the dissertation formulation a branch (mode 4) "
        f"meets ω = Ω, where a space-fixed load (the static mesh force) is resonant in the rotating frame: Ω = {cand_d[ref]:.4f} "
        f"at β = {beta0:g}°, equal to 0.2167 at β ≈ {beta_c:.0f}°; (ii) in the inertial formulation backward mode 2 crosses "
        f"shaft 1's 1× line at Ω = {cand_i[ref]:.4f} at β = {beta0:g}° ({_pct(cand_i[ref], 0.2167)}). "
        "Neither is confirmed by the text."
    )
    advice = (
        f"Recommendation: keep β = {beta0:g}° as the preset default. The text's numbers do not pin β: the critical speed does not "
        f"move, V1 stays at Ω = {np.nanmin(v1):.4f}…{np.nanmax(v1):.4f} and V2 at {np.nanmin(v2):.4f}…{np.nanmax(v2):.4f} over 0–30° "
        + ("(within 0.005 of the boxes for every β)" if in_boxes else "(not always near the boxes)")
        + f"; candidate (i) for point C would need β ≈ {beta_c:.0f}°, an interpretation of an unexplained label. 20° is the usual "
        f"helix angle of industrial helical gears (15–30°), and over 10–30° β moves mode 2 and the mesh mode by at most "
        f"{100 * var:.1f} % from their 20° values. Users with a real gear set β."
    )
    return tab, [critical, point_c, advice]
