"""Regenerate the Chapter 3 figures (3.5–3.14) in both formulations and compare with the text.

``run(out_dir)`` writes PNG figures, ``claims.json`` and ``report.md`` (rendered from the claims)
into ``out_dir`` and returns the report's lines; every verdict is computed by
:func:`drivedyn.reproduce.claims.verdict`, for both formulations.  Every figure has the dissertation's rotating-frame formulation (``dissertation``: the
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
from .claims import Claim, axis_claim, clipped_section, printed, read_off, render, write

__all__ = [
    "FIGURES",
    "READINGS",
    "beta_study",
    "landmarks",
    "point_c_candidates",
    "response_axis_claims",
    "response_search",
    "run",
]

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
TITLE = {  # the panels differ in two things: the frame and the printed disk lever (≈2× the tilt inertia at Ω = 0)
    "dissertation": "dissertation formulation (rotating frame, printed lever ℓ = L + hc)",
    "inertial": "inertial formulation (fixed frame, rigid disks: ℓ = 0)",
}
AXIS_3_5 = (0.0, 4.5)  # the seed's frequency axes of Figs. 3.5 and 3.7(a)
AXIS_3_7 = (3.80, 4.00)
AXES_3_12 = [(-60.0, -10.0), (-60.0, -5.0), (-60.0, -5.0), (-60.0, -5.0)]  # the seed's dB axes, panels a-d
AXES_3_13 = [(0.0, 6.0), (0.0, 0.7)]
SIDES = "left: " + TITLE["dissertation"] + "; right: " + TITLE["inertial"]  # what differs between the columns
SPEEDS_3_8 = (0.0, 0.25, 0.5)  # Figs. 3.8–3.11
PEAKS = (0.154, 0.201, 0.287)  # Figs. 3.12–3.13, single-mode approximations of modes 2, 4, 5
BETAS = (0.0, 10.0, 15.0, 20.0, 25.0, 30.0)
DAMPING = 0.04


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


READINGS = {  # candidate readings of the model behind Figs. 3.12/3.13: formulation and disk lever
    "dissertation formulation, printed lever ℓ = L + hc": {"formulation": "dissertation", "disk_lever": "printed"},
    "dissertation formulation, rigid lever ℓ = 0": {"formulation": "dissertation", "disk_lever": "rigid"},
    "inertial formulation": {"formulation": "inertial"},
}


def response_search(system, speeds: np.ndarray, p: np.ndarray, targets=PEAKS) -> dict:
    """Search speed × reading for the STE response whose peaks lie closest to ``targets``.

    For every reading of ``READINGS`` (the mass model through the disk lever, and the frame) and every
    speed, the response peaks of the disk-1 coupled deflection, the mesh and the tilt-mesh deflections
    are collected, each target is matched to the nearest peak and the residual is the largest absolute
    distance.  The normalisation of the eigenvectors scales amplitudes only and cannot move a peak, so
    it is not searched.  Returns the best row overall, the best row per reading and every row.
    """
    rows = []
    for reading, kw in READINGS.items():
        drive = Drive(system, **kw)
        for w in speeds:
            r = drive.response(STE(), p, DAMPING, float(w))
            found = []
            for name in ("disk1_deflection_coupled", "mesh_deflection", "mesh_tilt_deflection"):
                a = r.amplitude(name)
                pk, _ = find_peaks(a, prominence=0.02 * a.max())
                found += list(p[pk])
            found = np.array(sorted(set(np.round(found, 4))))
            near = [float(found[np.argmin(np.abs(found - t))]) if found.size else math.nan for t in targets]
            res = max(abs(n - t) for n, t in zip(near, targets))
            rows.append({"reading": reading, "speed": float(w), "peaks": found.tolist(), "nearest": near, "residual": res})
    best = {k: min((r for r in rows if r["reading"] == k), key=lambda r: r["residual"]) for k in READINGS}
    return {
        "best": min(rows, key=lambda r: r["residual"]),
        "per_reading": best,
        "best_inertial": best["inertial formulation"],
        "rows": rows,
        "description": f"{len(READINGS)} readings × Ω = {speeds[0]:g}…{speeds[-1]:g} step {speeds[1] - speeds[0]:g}",
    }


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
def point_c_candidates(drives: dict[str, Drive], camp: dict[str, CampbellResult]) -> list[dict]:
    """Events on the Campbell diagram that could be the unexplained point C (Ω = 0.2167) of Fig. 3.5.

    The text does not say what C is.  Searched: (i) speeds where a dissertation-formulation branch meets
    ω = Ω (a space-fixed load, e.g. the static mesh force, is resonant in the rotating frame there),
    (ii) speeds where an inertial-formulation branch crosses shaft 1's 1× line ω = Ω, (iii) the closest
    approaches (veerings) between branches of either formulation.  Each candidate: name, speed, frequency.
    """
    out = []
    for form, what in (("dissertation", "a branch meets ω = Ω (rotating frame)"), ("inertial", "a branch crosses 1× of shaft 1")):
        d = drives[form]
        # λ = iΩ on the line ω = Ω: (M − iG + Kc) x = Ω⁻² K x
        nu = sla.eigh(d.M - 1j * d.G + d.Kc, d.K, eigvals_only=True)
        for v in nu:
            if v > 1e-12 and 1 / math.sqrt(v) <= 2.0:
                out.append({"name": f"{form}: {what}", "speed": 1 / math.sqrt(v), "frequency": 1 / math.sqrt(v)})
        for x in camp[form].veerings:
            out.append({"name": f"{form}: veering of modes {x.branches[0]}, {x.branches[1]}", "speed": x.value,
                        "frequency": _freq_at(camp[form], x.branches[0], x.value)})  # fmt: skip
    return sorted(out, key=lambda c: abs(c["speed"] - 0.2167))


def landmarks(full: CampbellResult, zoom: CampbellResult, c_candidates: list[dict]) -> dict[str, dict]:
    """Where drivedyn finds the landmarks of Fig. 3.5 (dissertation formulation).

    A, B, G: the degenerate pairs at Ω = 0 (modes 7/8, 9/10, 3/4); V1, V2: the closest approaches of
    modes 8/9 and 11/12; the critical speed: the onset of divergence of mode 2; C: the candidate event
    of :func:`point_c_candidates` nearest the text's Ω = 0.2167.
    """
    w0 = full.frequencies_dimensionless[0]
    out = {}
    for key, (i, j) in (("G", (3, 4)), ("A", (7, 8)), ("B", (9, 10))):
        out[key] = {"what": f"degenerate pair of modes {i}, {j} at Ω = 0 (Ω of the split)", "speed": 0.0,
                    "frequency": float(0.5 * (w0[i - 1] + w0[j - 1])), "seed": 0.0, "tolerance": 0.0}  # fmt: skip
    for key, pair in (("V1", (8, 9)), ("V2", (11, 12))):
        v = [x for x in zoom.veerings if x.branches == pair]
        if v:
            out[key] = {"what": f"veering of modes {pair[0]}, {pair[1]}", "speed": v[0].value,
                        "frequency": _freq_at(zoom, pair[0], v[0].value)}  # fmt: skip
    zc = [c.speed_dimensionless for c in full.critical_speeds if c.kind == "zero_frequency"]
    if zc:
        out["critical speed"] = {"what": "onset of divergence of mode 2", "speed": zc[0], "frequency": 0.0}
    best = c_candidates[0]
    out["C"] = {"what": f"nearest candidate event ({best['name']})", "speed": best["speed"], "frequency": best["frequency"],
                "seed": 0.2167, "tolerance": printed("0.2167"), "form": best["name"].split(":")[0]}  # fmt: skip
    return out


def unique_legend(ax) -> None:
    """Redraw the legend with one entry per label (several unstable ranges share one)."""
    seen = {}
    for h, lab in zip(*ax.get_legend_handles_labels()):
        seen.setdefault(lab, h)
    if seen:
        ax.legend(list(seen.values()), list(seen), fontsize=6, loc="best")


def _fig_campbell(camp: dict[str, CampbellResult], path: Path | None, marks: dict[str, dict]):
    from ..plot.campbell import draw_campbell
    from ..plot.labels import place_labels

    fig, axes = _figure(1, 2, width=12.0, height=5.2)
    for ax, f in zip(axes, FORMS):
        draw_campbell(ax, camp[f], range(2, 13), dimensionless=True, frequency_limit_value=AXIS_3_5[1])
        ax.set_title(f"Fig. 3.5: modes 2–12\n{TITLE[f]}", fontsize=8)
        unique_legend(ax)
    for ax, f in zip(axes, FORMS):  # the landmarks the text argues from, where drivedyn finds them
        pts, txt = [], []
        for key, m in marks.items():
            if m.get("form", "dissertation") != f:
                continue
            pts.append((m["speed"], m["frequency"]))
            txt.append(f"{key} (Ω = {m['speed']:.4g})" if key != "critical speed" else f"critical speed Ω = {m['speed']:.4f}")
            ax.plot(m["speed"], m["frequency"], "o", ms=3, color="k", zorder=5)
        if pts:
            place_labels(ax, pts, txt, fontsize=6)
    if path is None:
        return fig
    save(fig, path)
    return None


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
        row[0].set_ylim(*AXIS_3_7)  # the seed's axis; data outside is listed in claims.json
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
    fig.suptitle(SIDES, fontsize=7)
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
    fig.suptitle(SIDES, fontsize=7)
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
    fig.suptitle(SIDES, fontsize=7)
    save(fig, path)


def _fig_response(resp: dict, path: Path, names: list[tuple[str, str, list[int]]], db: bool, title: str, ranges=None) -> None:
    """Response panels, one row per output, the formulations side by side; ``ranges``: the seed's y axis per row."""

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
            ax.set_title(f"{label} ({f})", fontsize=7)  # the suptitle says what differs between the columns
            ax.set_xlabel("excitation frequency p")
            ax.set_ylabel("response (dB)" if db else "response amplitude")
            if ranges:  # the seed's axis; data beyond it is clipped and listed in claims.json
                ax.set_ylim(*ranges[names.index((name, label, approx))])
            elif db:
                ax.set_ylim(max(np.nanmin(y) - 5, -90), np.nanmax(y) + 5)
            ax.legend(fontsize=6)
    fig.suptitle(f"{title}\n{SIDES}", fontsize=9)
    save(fig, path)


def response_axis_claims(resp: dict, fig: str, names: list[tuple], ranges: list[tuple], db: bool) -> list[Claim]:
    """Does each total response fit the seed's axis of its panel?  One claim per panel and formulation."""
    out = []
    for (name, label, _), rng in zip(names, ranges):
        tag = label[1]
        for f in FORMS:
            r = resp[f]["full"]
            y = r.db(name) if db else r.amplitude(name)
            out.append(axis_claim(f"fig{fig}{tag}-axis-{f}", f"Fig. {fig}({tag})", f"total {name.replace('_', ' ')}{' (dB)' if db else ''} "
                                  f"({f} formulation) against the axis", r.frequencies_dimensionless, [y], rng))  # fmt: skip
    return out


def _fig_modes_5_6(zoom: dict[str, CampbellResult], path: Path, roles: dict[str, int]) -> None:
    from ..plot.energy import draw_energies

    fig, axes = _figure(2, 2, width=9.0, height=6.4, squeeze=False)
    for row, f in zip(axes.T, FORMS):  # left column: dissertation, right: inertial
        res = zoom[f]
        s = res.speeds_dimensionless
        fr = res.energy_fractions()
        for ax, m in zip(row, (5, 6)):
            e = {c: v[:, m - 1] for c, v in fr.items()}
            draw_energies(ax, s, {"bending_1": _bending(e, 1), "bending_2": _bending(e, 2), "mesh": e["mesh"]})
            role = "\nthe coupled flexural–mesh mode at Ω = 0.28 (the text's mode 5)" if roles[f] == m else ""
            ax.set_title(f"Fig. 3.14: mode {m}, {f}{role}", fontsize=7)
            ax.set_xlim(0, 0.25)
            ax.set_xlabel("dimensionless speed Ω")
            ax.legend(fontsize=6)
    fig.suptitle(SIDES, fontsize=7)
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
    stated = {"K1": "0.84", "K2": "0.84", "K6": "1", "K7": "1", "K8": "1", "K3": "0.125", "K4": "0.125", "K5": "1"}
    for k, v in stated.items():
        claims.append(Claim(f"table3.2-{k}", "Table 3.2", f"dimensionless group {k}", float(v), groups[k], printed(v),
                            "tolerance: half a unit of the printed last digit"))  # fmt: skip

    # ---- Figs. 3.5, 3.6: Campbell 0…2 -----------------------------------------------------------
    n_full = 81 if quick else 401
    camp = {f: campbell(drives[f], np.linspace(0.0, 2.0, n_full), 13) for f in FORMS}
    cd, ci = camp["dissertation"], camp["inertial"]
    zoom_n = 51 if quick else 251
    zoom = {f: campbell(drives[f], np.linspace(0.0, 0.25, zoom_n), 13) for f in FORMS}
    c_cands = point_c_candidates(drives, camp)
    marks = landmarks(cd, zoom["dissertation"], c_cands)
    _fig_campbell(camp, out / FIGURES[0], marks)
    _fig_growth(camp, out / FIGURES[1])
    zc = [c.speed_dimensionless for c in cd.critical_speeds if c.kind == "zero_frequency"]
    fx = [c for c in ci.critical_speeds if c.kind == "1x"]
    claims.append(Claim("fig3.5-point-C", "Fig. 3.5", "Ω of the candidate event nearest point C", 0.2167, c_cands[0]["speed"],
                        printed("0.2167"), f"best reading: {c_cands[0]['name']}; next: "
                        + "; ".join(f"{c['name']} at Ω = {c['speed']:.4f}" for c in c_cands[1:4]),
                        extra={"candidates": [{k: (round(v, 6) if isinstance(v, float) else v) for k, v in c.items()} for c in c_cands[:8]]}))  # fmt: skip
    claims.append(Claim("fig3.5-critical-speed", "Fig. 3.5", "critical speed Ω (rotating-frame frequency of mode 2 reaches zero)",
                        0.3578, zc[0], printed("0.3578"),
                        f"mode 2 diverges on Ω = {zc[0]:.4f}…{zc[1]:.4f} (second zone {zc[2]:.4f}…{zc[3]:.4f}, shaft 2); inertial: "
                        "forward whirl meets its 1× line at " + (", ".join(f"{c.speed_dimensionless:.4f} (mode {c.mode}, shaft {c.shaft})"
                                                                            for c in fx) or "none"),
                        extra={"inertial": fx[0].speed_dimensionless if fx else None}))  # fmt: skip
    gmax = {f: float(camp[f].growth_rates_dimensionless[-1].max()) for f in FORMS}
    flut = [u for u in cd.unstable_ranges if "flutter" in u["kind"]]
    claims.append(Claim("fig3.6-growth-at-2", "Fig. 3.6", "largest real part of the eigenvalues at Ω = 2 against the axis top", 0.25,
                        gmax["dissertation"], 0.05, "tolerance: one tick step; flutter from Ω = "
                        + (f"{flut[-1]['start']:.4f}" if flut else "—") + "; inertial: no flutter (M > 0, K ≥ 0, G skew)",
                        extra={"inertial": gmax["inertial"]}))  # fmt: skip
    w0 = {f: camp[f].frequencies_dimensionless[0] for f in FORMS}
    for label, (i, j) in (("G", (3, 4)), ("A", (7, 8)), ("B", (9, 10))):
        claims.append(Claim(f"fig3.5-{label}-degenerate", "Fig. 3.5", f"ω{j} − ω{i} at Ω = 0 (pair {label}, coincident in the figure)",
                            0.0, w0["dissertation"][j - 1] - w0["dissertation"][i - 1], read_off(0, 4.5),
                            f"ω{i}, ω{j} = {w0['dissertation'][i - 1]:.4f}, {w0['dissertation'][j - 1]:.4f}; tolerance 2 % of the ω axis",
                            extra={"inertial": w0["inertial"][j - 1] - w0["inertial"][i - 1], "landmark": marks[label]}))  # fmt: skip
    _say(progress, "Figs. 3.5, 3.6 done")

    # ---- Figs. 3.7, 3.14: zoom 0…0.25 -------------------------------------------------------
    _fig_modes_8_9(zoom, out / FIGURES[2])
    for f in FORMS:
        r = camp[f]
        ys = [r.frequencies_dimensionless[:, m - 1] for m in range(2, 13)]
        claims.append(axis_claim(f"fig3.5-axis-{f}", "Fig. 3.5", f"ω of modes 2–12 over Ω 0…2 ({f} formulation) against the axis",
                                 r.speeds_dimensionless, ys, AXIS_3_5))  # fmt: skip
        z = zoom[f]
        sel = z.speeds_dimensionless <= 0.2 + 1e-12
        claims.append(axis_claim(f"fig3.7a-axis-{f}", "Fig. 3.7(a)", f"ω8, ω9 over Ω 0…0.2 ({f} formulation) against the axis",
                                 z.speeds_dimensionless[sel], [z.frequencies_dimensionless[sel, m - 1] for m in (8, 9)], AXIS_3_7))  # fmt: skip
    step = float(np.diff(zoom["dissertation"].speeds_dimensionless)[0])
    for pair, rng, label in (((8, 9), ("0.13", "0.14"), "V1"), ((11, 12), ("0.018", "0.021"), "V2")):
        vd = [v for v in zoom["dissertation"].veerings if v.branches == pair]
        vi = [v for v in zoom["inertial"].veerings if v.branches == pair]
        claims.append(Claim(f"fig3.5-{label}", "Fig. 3.5", f"veering {label}: Ω of the closest approach of modes {pair[0]}, {pair[1]}",
                            [float(r) for r in rng], vd[0].value if vd else None, printed(rng[1]),
                            (f"gap {vd[0].gap:.4f} at ω ≈ {_freq_at(zoom['dissertation'], pair[0], vd[0].value):.3f}; " if vd else "")
                            + "tolerance: half a unit of the printed digit (the closest approach is refined between speeds)",
                            extra={"inertial": vi[0].value if vi else None}))  # fmt: skip
    zd = zoom["dissertation"]
    s = zd.speeds_dimensionless
    sel = s <= 0.2 + 1e-12
    fr = zd.energy_fractions()
    mesh89 = np.maximum(fr["mesh"][sel, 7], fr["mesh"][sel, 8])
    j = int(np.argmax(mesh89))
    e8 = {c: v[sel, 7][j] for c, v in fr.items()}
    e9 = {c: v[sel, 8][j] for c, v in fr.items()}
    claims.append(Claim("fig3.7-coupling-speed", "Fig. 3.7", "Ω of the peak mesh fraction of modes 8, 9 (strong flexural–mesh coupling)",
                        0.136, s[sel][j], printed("0.136") + step / 2,
                        f"mesh fraction {mesh89[j]:.3f}; mode 8 bends shaft 1/2 {_bending(e8, 1):.2f}/{_bending(e8, 2):.2f}, mode 9 "
                        f"{_bending(e9, 1):.2f}/{_bending(e9, 2):.2f}"))  # fmt: skip
    # Fig. 3.14 and the §3.6.2 statements about the speeds of the peak frequencies
    for m, v, at in zip((2, 4, 5), PEAKS, ("0.104", "0.230", "0.280")):
        r_d, r_i = _reach(cd, m, v), _reach(ci, m, v)
        claims.append(Claim(f"s3.6.2-mode{m}-reaches-{v}", "§3.6.2", f"Ω where mode {m} reaches ω = {v}", float(at), r_d,
                            printed(at), "tolerance: half a unit of the printed digit (speed interpolated between grid points)",
                            extra={"inertial": r_i}))  # fmt: skip
    k28 = int(np.argmin(np.abs(cd.speeds_dimensionless - 0.28)))
    fr_full = cd.energy_fractions()
    roles = {}
    for f in FORMS:
        frf = camp[f].energy_fractions()
        roles[f] = 5 + int(np.argmax([frf["mesh"][k28, 4], frf["mesh"][k28, 5]]))
    e5 = {c: v[k28, 4] for c, v in fr_full.items()}
    e6 = {c: v[k28, 5] for c, v in fr_full.items()}
    _fig_modes_5_6(zoom, out / FIGURES[9], roles)
    claims.append(Claim("fig3.14-mode-roles", "Fig. 3.14", "sorted mode (5 or 6) that is the coupled flexural–mesh mode at Ω = 0.28",
                        5, roles["dissertation"], 0,
                        f"Ω = {cd.speeds_dimensionless[k28]:.3f}: mode 5 mesh {e5['mesh']:.2f}, bending {_bending(e5, 1) + _bending(e5, 2):.2f};"
                        f" mode 6 mesh {e6['mesh']:.2f}, bending {_bending(e6, 1) + _bending(e6, 2):.2f}: drivedyn's mode 6 plays the "
                        "text's mode 5 (the figure labels the roles)", extra={"inertial": roles["inertial"]}))  # fmt: skip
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
    grid = np.arange(0.0, 0.345, 0.08 if quick else 0.01)
    search = response_search(nominal, grid, p_search)
    w_best = search["best"]["speed"]
    p = np.linspace(0.001, 0.5, 250 if quick else 1000)
    resp = {}
    for f in FORMS:
        d = drives[f]
        r = {"full": d.response(STE(), p, DAMPING, w_best)}
        for m in (2, 3, 4, 5, 6):
            r[m] = d.response(STE(), p, DAMPING, w_best, modes=[m])
        r["2,3,4"] = d.response(STE(), p, DAMPING, w_best, modes=[2, 3, 4])
        resp[f] = r
    n312 = [
        ("disk1_deflection_uncoupled", "(a) disk 1, uncoupled plane", [2, 4, 5, 6]),
        ("disk1_deflection_coupled", "(b) disk 1, coupled plane", [2, 4, 5, 6]),
        ("disk2_deflection_uncoupled", "(c) disk 2, uncoupled plane", [3, 5, 6]),
        ("disk2_deflection_coupled", "(d) disk 2, coupled plane", [5, 6]),
    ]
    n313 = [
        ("mesh_deflection", "(a) mesh deflection", [5, 2, 4, 6]),
        ("mesh_tilt_deflection", "(b) tilt-mesh deflection", [5, "2,3,4", 6]),
    ]
    _fig_response(resp, out / FIGURES[7], n312, True, f"Fig. 3.12: STE response (E0 = 1, ζ = 4 %) at Ω = {w_best:g}", AXES_3_12)
    _fig_response(resp, out / FIGURES[8], n313, False, f"Fig. 3.13: mesh response (E0 = 1, ζ = 4 %) at Ω = {w_best:g}", AXES_3_13)
    claims += response_axis_claims(resp, "3.12", n312, AXES_3_12, True) + response_axis_claims(
        resp, "3.13", n313, AXES_3_13, False
    )
    claims += _response_claims(resp, w_best, search, drives)
    notes.append("Figs. 3.12/3.13 reading search (best per reading: speed, peaks nearest 0.154/0.201/0.287, residual): "
                 + "; ".join(f"{k}: Ω = {r['speed']:g}, {', '.join(f'{v:.3f}' for v in r['nearest'])}, {r['residual']:.3f}"
                             for k, r in search["per_reading"].items()))  # fmt: skip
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
        (
            "The rows are claims.json; `holds` is computed for both formulations: every end of the value lies in "
            "[min(dissertation) − tolerance, max(dissertation) + tolerance]."
        ),
        "",
        *render(claims, inertial=True),
    ]
    lines += ["", "## Helix angle β (not given in the text)", "", *beta_table, ""] + [f"- {n}" for n in beta_notes]
    lines += ["", *clipped_section(claims), "", "## Notes", ""] + [f"- {n}" for n in notes]
    write(out, claims, lines)
    return lines


def _freq_at(res: CampbellResult, mode: int, speed: float) -> float:
    j = int(np.argmin(np.abs(res.speeds_dimensionless - speed)))
    return float(res.frequencies_dimensionless[j, mode - 1])


def _sweep_claims(sw: dict) -> list[Claim]:
    out = []
    for k8, fig, cid, axis in (("km", "Fig. 3.8", "fig3.8-range", (0.2, 0.5)), ("K8=1", "Fig. 3.10(a)", "fig3.10a-range", (0.2, 1.6)),
                               ("K8=10", "Fig. 3.10(b)", "fig3.10b-range", (0.2, 1.6))):  # fmt: skip
        rng = {}
        for f in FORMS:
            lo = min(np.nanmin(sw[(f, k8, w)].branch(6)) for w in SPEEDS_3_8)
            hi = max(np.nanmax(sw[(f, k8, w)].branch(6)) for w in SPEEDS_3_8)
            rng[f] = [lo, hi]
        what = "km" if k8 == "km" else f"KT ({k8.replace('=', ' = ')})"
        out.append(Claim(cid, fig, f"range of ω6 over log10 {what} 2…8, Ω = 0, 0.25, 0.5", list(axis), rng["dissertation"],
                         read_off(*axis), "the axis range of the figure (read off)", extra={"inertial": rng["inertial"]}))  # fmt: skip
    steep, order = {}, {}
    for f in FORMS:
        r = sw[(f, "km", 0.0)]
        x = np.log10(r.values)
        steep[f] = float(x[int(np.nanargmax(np.gradient(r.branch(6), x)))])
        order[f] = sum(int(not np.all(np.diff([sw[(f, "km", w)].branch(6)[j] for w in SPEEDS_3_8]) > 0)) for j in range(x.size))
    out.append(Claim("fig3.8-steepest", "Fig. 3.8", "log10 km (N/m) of the steepest rise of ω6 (Ω = 0)", [7.0, 8.0], steep["dissertation"],
                     0.0, "'sharp change between 10⁷ and 10⁸ N/m'", extra={"inertial": steep["inertial"]}))  # fmt: skip
    out.append(Claim("fig3.8-ordered-by-speed", "Fig. 3.8", "km values where ω6 is not higher for higher Ω", 0, order["dissertation"], 0,
                     extra={"inertial": order["inertial"]}))  # fmt: skip
    bad = {}
    for f in FORMS:
        e = sw[(f, "km", 0.0)].branch_fractions(6)
        bend = e["bending_1_coupled"] + e["bending_2_coupled"]
        bad[f] = int(not bend[-1] < bend[0]) + int(not e["mesh"][-1] > e["mesh"][0])
    e = sw[("dissertation", "km", 0.0)].branch_fractions(6)
    bend = e["bending_1_coupled"] + e["bending_2_coupled"]
    out.append(Claim("fig3.9-energy-shift", "Fig. 3.9", "of (bending of mode 6 drops, mesh rises) from km = 10² to 10⁸: how many fail",
                     0, bad["dissertation"], 0, f"Ω = 0: coupled-plane bending {bend[0]:.2f} → {bend[-1]:.2f}, mesh {e['mesh'][0]:.2f} → "
                     f"{e['mesh'][-1]:.2f}", extra={"inertial": bad["inertial"]}))  # fmt: skip
    sh = {}
    for f in FORMS:
        e = sw[(f, "K8=10", 0.0)].branch_fractions(6)
        sh[f] = float(e["bending_2_coupled"][0] - e["bending_1_coupled"][0])
    e = sw[("dissertation", "K8=10", 0.0)].branch_fractions(6)
    out.append(Claim("fig3.11c-shaft2-dominates", "Fig. 3.11(c)", "shaft-2 minus shaft-1 bending fraction of mode 6, K8 = 10, KT = 10², Ω = 0",
                     [0.0, 1.0], sh["dissertation"], 0.0, f"'shaft 2 ≫ shaft 1 at small KT'; at KT = 10⁸: {e['bending_2_coupled'][-1]:.2f} "
                     f"vs {e['bending_1_coupled'][-1]:.2f}", extra={"inertial": sh["inertial"]}))  # fmt: skip
    return out


def _response_claims(resp: dict, w_best: float, search: dict, drives: dict) -> list[Claim]:
    out = []
    rd, ri = resp["dissertation"], resp["inertial"]
    p = rd["full"].frequencies_dimensionless
    best = search["best"]
    out.append(Claim("fig3.12-best-reading-residual", "Figs. 3.12/3.13", "largest |peak − stated| of the best reading (speed × reading "
                     "searched) for p = 0.154, 0.201, 0.287", 0.0, best["residual"], printed("0.154"),
                     f"best: {best['reading']} at Ω = {best['speed']:g}; searched {search['description']}; the normalisation "
                     "scales amplitudes only", extra={"per_reading": {k: {"speed": r["speed"], "nearest": r["nearest"],
                                                                         "residual": float(f"{r['residual']:.6g}")}
                                                                     for k, r in search["per_reading"].items()}}))  # fmt: skip
    for t, m, near in zip(PEAKS, (2, 4, 5), best["nearest"]):
        out.append(Claim(f"fig3.12-peak-{t}", "Figs. 3.12/3.13", f"response peak nearest p = {t} (mode {m}) in the best reading",
                         t, near, printed(str(t)), f"best reading: {best['reading']}, Ω = {best['speed']:g} (searched: "
                         f"{search['description']})", extra={"inertial": search["best_inertial"]["nearest"][PEAKS.index(t)]}))  # fmt: skip
    for name, axis, tick, fig in (
        ("mesh_deflection", (0.0, 6.0), 1.0, "Fig. 3.13(a)"),
        ("mesh_tilt_deflection", (0.0, 0.7), 0.1, "Fig. 3.13(b)"),
    ):
        out.append(Claim(f"fig3.13-peak-{name}", fig, f"peak {name.replace('_', ' ')} (E0 = 1, ζ = 4 %) against the axis top", axis[1],
                         float(rd["full"].amplitude(name).max()), tick, f"tolerance: one tick step; Ω = {w_best:g}",
                         extra={"inertial": float(ri["full"].amplitude(name).max())}))  # fmt: skip
    for name, top, tag in (("disk1_deflection_uncoupled", -10.0, "a"), ("disk1_deflection_coupled", -5.0, "b"),
                           ("disk2_deflection_uncoupled", -5.0, "c"), ("disk2_deflection_coupled", -5.0, "d")):  # fmt: skip
        out.append(Claim(f"fig3.12{tag}-peak", f"Fig. 3.12({tag})", f"peak {name.replace('_', ' ')} (dB) against the axis top", top,
                         float(rd["full"].db(name).max()), 5.0, "tolerance: one tick step (5 dB)",
                         extra={"inertial": float(ri["full"].db(name).max())}))  # fmt: skip
    # single-mode approximations at each peak of the total response
    a = rd["full"].amplitude("disk1_deflection_coupled")
    pk, _ = find_peaks(a, prominence=0.02 * a.max())
    for t, m in zip(PEAKS, (2, 4, 5)):
        if not pk.size:
            break
        j = int(pk[np.argmin(np.abs(p[pk] - t))])
        ratios = {k: rd[k].amplitude("disk1_deflection_coupled")[j] / a[j] for k in (2, 3, 4, 5, 6)}
        top = max(ratios, key=lambda k: ratios[k])
        out.append(Claim(f"fig3.12-single-mode-{t}", "Figs. 3.12/3.13", f"mode whose one-mode approximation best matches the peak near p = {t}",
                         m, top, 0, f"peak at p = {p[j]:.3f}; one-mode / total there: "
                         + ", ".join(f"{k}: {v:.2f}" for k, v in ratios.items())))  # fmt: skip
    # modal superposition against a direct solve (normalisation check, MODELS.md)
    d = drives["dissertation"]
    pp = np.array([0.05, 0.12, 0.33, 0.45])
    modal = d.response(STE(), pp, 0.0, w_best)
    direct = d.direct_response(STE(), pp, w_best)
    err = max(float(np.max(np.abs(modal.outputs[k] - direct[k]) / np.maximum(np.abs(direct[k]), 1e-30))) for k in direct)
    out.append(Claim("eq3.41-modal-vs-direct", "eq. 3.41", "max relative difference, modal superposition ⟨Aφ̄, φ⟩ = 1 vs direct solve "
                     "of (K − Ω²Kc − p²M + ipΩG) q = f", 0.0, err, 1e-6, f"ζ = 0, Ω = {w_best:g}; round-off tolerance"))  # fmt: skip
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
