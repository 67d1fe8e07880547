"""Regenerate the Chapter 4 figures (4.3–4.8) in both formulations and compare with the text.

``run(out_dir)`` writes PNG figures and ``report.md`` into ``out_dir`` and returns the report's
lines (and claims.json, from which report.md is rendered).  As for Chapter 3, every figure has the dissertation's rotating-frame formulation beside
the fixed-frame (inertial) one.  The response figures 4.5–4.7 are at Ω = 0.2, the speed the text
names ("half the critical speed"); the dynamic belt tension is given in newtons for a stated
force amplitude.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from ..analysis import Drive, ShaftForce
from ..plot.style import save
from ..presets import PRESETS
from ..scales import dimensionless_groups
from ..study.campbell import CampbellResult, campbell
from .ch3 import FORMS, SIDES, TITLE, _bending, _fig_response, _figure, figure_scale, response_axis_claims, unique_legend
from .claims import Claim, axis_claim, clipped_section, printed, read_off, render, write

__all__ = ["FIGURES", "FORCE_N", "run"]

FIGURES = (
    "fig4_03_campbell.png",
    "fig4_04_energies_modes_3_6.png",
    "fig4_05_disk_response.png",
    "fig4_06_torsion_response.png",
    "fig4_07_belt_response.png",
    "fig4_07_belt_tension_newton.png",
    "fig4_08_mode2_energies.png",
)

AXIS_4_3 = (0.0, 0.9)  # the seed's frequency axis of Fig. 4.3
AXES = {  # the seed's y axes of the response figures, panel by panel
    "4.5": [(-50.0, 10.0), (-50.0, 10.0), (-100.0, -30.0), (-140.0, -20.0)],
    "4.6": [(-100.0, 20.0), (-100.0, 20.0)],
    "4.7": [(0.0, 2.0), (0.0, 0.9)],
}
SPEED = 0.2  # the text's "half the critical speed", where Fig. 4.3 gives 0.103, 0.114, 0.277
DAMPING = 0.04
FORCE_N = 100.0  # force amplitude (N) for the dimensional belt-tension figure


def _say(progress: bool, msg: str) -> None:
    if progress:
        print(f"reproduce ch4: {msg}", file=sys.stderr, flush=True)


def _fig_campbell(camp: dict[str, CampbellResult], path: Path) -> None:
    from ..plot.campbell import draw_campbell

    fig, axes = _figure(1, 2, width=12.0, height=4.8)
    for ax, f in zip(axes, FORMS):
        draw_campbell(ax, camp[f], range(2, 7), dimensionless=True, frequency_limit_value=AXIS_4_3[1])  # the seed's axis
        ax.axvline(SPEED, color="0.6", lw=0.6, ls="--")
        ax.set_title(f"Fig. 4.3: modes 2–6\n{TITLE[f]}", fontsize=8)
        unique_legend(ax)
    save(fig, path)


def _fig_energies_3_6(res: dict[str, CampbellResult], path: Path) -> None:
    from ..plot.energy import draw_energies

    fig, axes = _figure(4, 2, width=9.0, height=11.0, squeeze=False)
    for row, f in zip(axes.T, FORMS):  # left column: dissertation, right: inertial
        r = res[f]
        s = r.speeds_dimensionless
        fr = r.energy_fractions()
        for ax, m in zip(row, (3, 4, 5, 6)):
            e = {c: v[:, m - 1] for c, v in fr.items()}
            draw_energies(ax, s, {"bending_1": _bending(e, 1), "bending_2": _bending(e, 2),
                                  "belt_longitudinal": e["belt_longitudinal"], "belt_twist": e["belt_twist"]})  # fmt: skip
            ax.set_title(f"Fig. 4.4: mode {m}, {f}", fontsize=8)
            ax.set_xlabel("dimensionless speed Ω")
            ax.legend(fontsize=6)
    fig.suptitle(SIDES, fontsize=7)
    save(fig, path)


def _fig_mode2(res: dict[str, CampbellResult], path: Path) -> None:
    from ..plot.energy import draw_energies

    fig, axes = _figure(1, 2, width=10.0, height=3.6, squeeze=False)
    for ax, f in zip(axes[0], FORMS):
        r = res[f]
        fr = r.energy_fractions()
        e = {c: v[:, 1] for c, v in fr.items()}
        e = {"bending_1": _bending(e, 1), "bending_2": _bending(e, 2), "torsion_1": e["torsion_1"], "torsion_2": e["torsion_2"],
             "belt_longitudinal": e["belt_longitudinal"], "belt_twist": e["belt_twist"]}  # fmt: skip
        draw_energies(ax, r.speeds_dimensionless, e, threshold=0.0)
        ax.set_yscale("symlog", linthresh=1e-6)
        ax.set_ylim(0, 1.5)
        ax.set_title(f"Fig. 4.8: mode 2, {f}", fontsize=8)
        ax.set_xlabel("dimensionless speed Ω")
        ax.legend(fontsize=6)
    fig.suptitle(SIDES, fontsize=7)
    save(fig, path)


def _fig_tension(resp: dict, drives: dict, path: Path) -> None:

    fig, axes = _figure(1, 2, width=10.0, height=3.6, squeeze=False)
    for ax, f in zip(axes[0], FORMS):
        sc = drives[f].scales
        r = resp[f]["newton"]
        p = r.frequencies_dimensionless
        ax.plot(sc.frequency_hz(p), r.amplitude("belt_tension_newton"), color="0.1")
        ax.set_yscale("log")
        ax.set_xlabel("excitation frequency (Hz)")
        ax.set_ylabel("dynamic belt tension kb·stretch (N)")
        ax.set_title(f"belt tension for a {FORCE_N:g} N force at x0 = L1/2, Ω = {SPEED:g}: {f}", fontsize=8)
    fig.suptitle(SIDES, fontsize=7)
    save(fig, path)


def run(out_dir, quick: bool = False, progress: bool = False) -> list[str]:
    """Write Figs. 4.3–4.8 (PNG, both formulations side by side) and report.md into ``out_dir``.

    ``quick``: coarse grids and half-size figures, for smoke tests (a few seconds).
    """
    with figure_scale(quick):
        return _run(out_dir, quick, progress)


def _run(out_dir, quick: bool, progress: bool) -> list[str]:
    t0 = time.perf_counter()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    preset = PRESETS["belt-ch4"]
    nominal = preset.build()
    drives = {f: Drive(nominal, formulation=f) for f in FORMS}
    groups = dimensionless_groups(nominal)
    sc = drives["dissertation"].scales
    claims: list[Claim] = []
    notes: list[str] = []

    stated = {"K1": "0.84", "K2": "0.84", "K6": "1", "K7": "1", "K8": "1", "K3": "31.25e-3", "K4": "31.25e-3", "K5": "1"}
    for k, v in stated.items():
        claims.append(Claim(f"table4.2-{k}", "Table 4.2", f"dimensionless group {k}", float(v), groups[k], printed(v),
                            "tolerance: half a unit of the printed last digit"))  # fmt: skip

    # ---- Fig. 4.3: Campbell 0…2 -------------------------------------------------------------------
    n = 81 if quick else 401
    camp = {f: campbell(drives[f], np.linspace(0.0, 2.0, n), 7) for f in FORMS}
    _fig_campbell(camp, out / FIGURES[0])
    for f in FORMS:
        r = camp[f]
        claims.append(axis_claim(f"fig4.3-axis-{f}", "Fig. 4.3", f"ω of modes 2–6 over Ω 0…2 ({f} formulation) against the axis",
                                 r.speeds_dimensionless, [r.frequencies_dimensionless[:, m - 1] for m in range(2, 7)], AXIS_4_3))  # fmt: skip
    cd, ci = camp["dissertation"], camp["inertial"]
    # the belt mode: the mode with the largest belt-longitudinal energy at each speed
    belt = {}
    for f in FORMS:
        r = camp[f]
        k = np.argmax(r.energy_fractions()["belt_longitudinal"], axis=1)
        belt[f] = r.frequencies_dimensionless[np.arange(k.size), k]
    claims.append(Claim("fig4.3-belt-mode", "Fig. 4.3", "range of the belt-longitudinal mode (mode 2) over Ω 0…2", 0.035,
                        [belt["dissertation"].min(), belt["dissertation"].max()], read_off(0, 0.9) / 2,
                        "'constant at ~0.035'; tolerance: 1 % of the ω axis 0…0.9", extra={"inertial": [belt["inertial"].min(), belt["inertial"].max()]}))  # fmt: skip
    w_d = drives["dissertation"].modes(7, SPEED).frequencies_dimensionless
    w_i = drives["inertial"].modes(7, SPEED).frequencies_dimensionless
    for m, v in ((3, "0.103"), (4, "0.114"), (6, "0.277")):
        claims.append(Claim(f"fig4.3-mode{m}-at-0.2", "Fig. 4.3", f"ω{m} at Ω = 0.2", float(v), w_d[m - 1], printed(v),
                            "tolerance: half a unit of the printed digit", extra={"inertial": w_i[m - 1]}))  # fmt: skip
    notes.append(
        f"Mode 5 at Ω = 0.2 (not labelled in Fig. 4.3): {w_d[4]:.4f} (dissertation formulation), {w_i[4]:.4f} (inertial)."
    )
    zc = [c.speed_dimensionless for c in cd.critical_speeds if c.kind == "zero_frequency"]
    fx = [c for c in ci.critical_speeds if c.kind == "1x"]
    claims.append(Claim("s4.4.2-critical-speed", "§4.4.2", "critical speed (Ω = 0.2 is 'half the critical speed')", 0.4, zc[0], printed("0.4"),
                        f"divergence zones {zc[0]:.4f}…{zc[1]:.4f} (shaft 1), {zc[2]:.4f}…{zc[3]:.4f} (shaft 2); inertial: forward 1× "
                        "crossings " + ", ".join(f"{c.speed_dimensionless:.4f} (shaft {c.shaft})" for c in fx),
                        extra={"inertial": fx[0].speed_dimensionless if fx else None}))  # fmt: skip
    w0 = cd.frequencies_dimensionless[0]
    split = cd.frequencies_dimensionless[int(np.argmin(np.abs(cd.speeds_dimensionless - SPEED)))]
    for i, j in ((3, 4), (5, 6)):
        claims.append(Claim(f"fig4.3-pair-{i}-{j}-at-0", "Fig. 4.3", f"ω{j} − ω{i} at Ω = 0 (degenerate pair)", 0.0, w0[j - 1] - w0[i - 1],
                            read_off(0, 0.9), f"at Ω = 0.2 split to {split[i - 1]:.4f}/{split[j - 1]:.4f} (gyroscopic forward/backward)"))  # fmt: skip
    unst = [u for u in cd.unstable_ranges]
    notes.append("Dissertation formulation, unstable ranges over Ω 0…2 (modes 1–7): "
                 + "; ".join(f"{u['kind']} {u['start']:.4f}…{u['end']:.4f} (growth ≤ {u['max_growth_rate']:.2g})" for u in unst)
                 + f". Inertial formulation: largest growth-rate magnitude {np.abs(ci.growth_rates_dimensionless).max():.1e}.")  # fmt: skip
    _say(progress, "Fig. 4.3 done")

    # ---- Figs. 4.4, 4.8: energies --------------------------------------------------------------------
    sub = {f: campbell(drives[f], np.linspace(0.05, 0.35, 31 if quick else 151), 7) for f in FORMS}
    _fig_energies_3_6(sub, out / FIGURES[1])
    low = {f: campbell(drives[f], np.linspace(0.0, 0.1, 21 if quick else 101), 7) for f in FORMS}
    _fig_mode2(low, out / FIGURES[6])
    j = int(np.argmin(np.abs(sub["dissertation"].speeds_dimensionless - SPEED)))
    fr = sub["dissertation"].energy_fractions()
    shaft = {}
    for m in (3, 4, 5, 6):
        e = {c: v[j, m - 1] for c, v in fr.items()}
        shaft[m] = (float(_bending(e, 1)), float(_bending(e, 2)))
    fri = sub["inertial"].energy_fractions()
    shaft_i = {m: (float(_bending({c: v[j, m - 1] for c, v in fri.items()}, 1)), float(_bending({c: v[j, m - 1] for c, v in fri.items()}, 2)))
               for m in (3, 4, 5, 6)}  # fmt: skip

    def wrong(sh):  # modes 3, 6 should bend shaft 1 more, 4, 5 shaft 2
        return sum(int((sh[m][0] > sh[m][1]) != (m in (3, 6))) for m in sh)

    claims.append(Claim("fig4.4-shaft-roles", "Fig. 4.4", "of modes 3–6 at Ω = 0.2, how many bend the other shaft more than the text says "
                        "(3, 6: shaft 1; 4, 5: shaft 2)", 0, wrong(shaft), 0,
                        "bending fractions shaft 1/2: " + ", ".join(f"mode {m} {a:.2f}/{b:.2f}" for m, (a, b) in shaft.items()),
                        extra={"inertial": wrong(shaft_i)}))  # fmt: skip
    fl = low["dissertation"].energy_fractions()
    belt2 = fl["belt_longitudinal"][:, 1]
    claims.append(Claim("fig4.8-mode2-belt", "Fig. 4.8", "range of the belt-longitudinal fraction of mode 2 over Ω 0…0.1", [0.5, 1.0],
                        [belt2.min(), belt2.max()], 0.0, "'mainly' read as more than half",
                        extra={"inertial": [low["inertial"].energy_fractions()["belt_longitudinal"][:, 1].min(),
                                            low["inertial"].energy_fractions()["belt_longitudinal"][:, 1].max()]}))  # fmt: skip
    notes.append(
        "Fig. 4.4 shows modes 3, 4 'becoming rigid-body-like' (energies → 0) near the critical speed. With mass-normalised modes the "
        "net strain energy ½qᴴ(K − Ω²Kc)q equals ω²/2, which vanishes with the rotating-frame frequency at the critical speed; "
        "the energy fractions plotted here stay finite."
    )
    _say(progress, "Figs. 4.4, 4.8 done")

    # ---- Figs. 4.5–4.7: force on shaft 1 --------------------------------------------------------------
    L1 = nominal.shafts[0].length
    force = ShaftForce(1, "coupled", 0.5 * L1, 1.0)
    force_n = ShaftForce(1, "coupled", 0.5 * L1, amplitude_newton=FORCE_N)
    p = np.linspace(0.001, 0.5, 250 if quick else 1000)
    resp = {}
    for f in FORMS:
        d = drives[f]
        r = {"full": d.response(force, p, DAMPING, SPEED)}
        for m in (2, 3, 4, 6):
            r[m] = d.response(force, p, DAMPING, SPEED, modes=[m])
        r["5,6"] = d.response(force, p, DAMPING, SPEED, modes=[5, 6])
        r["newton"] = d.response(force_n, p, DAMPING, SPEED)
        resp[f] = r
    n45 = [
        ("disk1_deflection_uncoupled", "(a) pulley 1, uncoupled plane", [3, 6]),
        ("disk1_deflection_coupled", "(b) pulley 1, coupled plane", [3, 6]),
        ("disk2_deflection_uncoupled", "(c) pulley 2, uncoupled plane", [2, 3, 4, "5,6"]),
        ("disk2_deflection_coupled", "(d) pulley 2, coupled plane", [2, 3, 4, "5,6"]),
    ]
    n46 = [("disk1_torsion", "(a) torsion, pulley 1", [2, 3, 6]), ("disk2_torsion", "(b) torsion, pulley 2", [2, 3, 6])]
    n47 = [("belt_stretch", "(a) longitudinal belt spring", [2, 3, 6]), ("belt_twist", "(b) torsional belt spring", [3, 6])]
    _fig_response(
        resp, out / FIGURES[2], n45, True, f"Fig. 4.5: unit force on shaft 1 at x0 = L1/2 (ζ = 4 %, Ω = {SPEED:g})", AXES["4.5"]
    )
    _fig_response(resp, out / FIGURES[3], n46, True, f"Fig. 4.6: pulley torsion (ζ = 4 %, Ω = {SPEED:g})", AXES["4.6"])
    _fig_response(resp, out / FIGURES[4], n47, False, f"Fig. 4.7: belt responses (ζ = 4 %, Ω = {SPEED:g})", AXES["4.7"])
    for fig, names, db in (("4.5", n45, True), ("4.6", n46, True), ("4.7", n47, False)):
        claims += response_axis_claims(resp, fig, names, AXES[fig], db)
    _fig_tension(resp, drives, out / FIGURES[5])
    claims += _response_claims(resp, drives, w_d, sc)
    _say(progress, "Figs. 4.5–4.7 done")

    elapsed = time.perf_counter() - t0
    notes.append(
        f"The unit force of Figs. 4.5–4.7 is E0 = 1 in units of E1·Isy1/L1² = {sc.force:.4g} N for Table 4.2 (d = 45 mm steel, "
        f"L1 = 90 mm): a {sc.force / 1e6:.3g} MN load. The dimensional tension figure uses {FORCE_N:g} N; the response is linear, so tension "
        f"scales with the force: {resp['dissertation']['full'].amplitude('belt_tension_newton').max() / sc.force:.4g} N of peak "
        "dynamic tension per newton of force (dissertation formulation)."
    )
    notes.append(
        "Energies are fractions of each mode's strain energy (the dissertation's normalisation of Figs. 4.4/4.8 is not stated)."
    )
    lines = [
        "# Chapter 4 reproduction (belt span between pulleys at the tips of spinning cantilevers, Table 4.2)",
        "",
        f"Generated by `drivedyn reproduce ch4`{' (quick)' if quick else ''} in {elapsed:.1f} s; response at Ω = {SPEED:g}, "
        f"ζ = {100 * DAMPING:g} %; basis {drives['dissertation'].basis.bending}/{drives['dissertation'].basis.torsion}. "
        "Figures: " + ", ".join(FIGURES) + ".",
        "",
        "The rows are claims.json; `holds` is computed for both formulations (see the Chapter 2 report for the rule).",
        "",
        *render(claims, inertial=True),
    ]
    lines += ["", *clipped_section(claims), "", "## Notes", ""] + [f"- {n}" for n in notes]
    write(out, claims, lines)
    return lines


def _peak(p: np.ndarray, a: np.ndarray, near: float, width: float) -> tuple[float, float]:
    sel = np.abs(p - near) <= width
    j = int(np.argmax(np.where(sel, a, -np.inf)))
    return float(p[j]), float(a[j])


def _response_claims(resp: dict, drives: dict, w_d: np.ndarray, sc) -> list[Claim]:
    out = []
    rd, ri = resp["dissertation"], resp["inertial"]
    p = rd["full"].frequencies_dimensionless

    def at_peak(r, name, near=None, width=None):
        a = r["full"].amplitude(name)
        if near is None:
            j = int(np.argmax(a))
            return float(p[j]), float(a[j])
        return _peak(p, a, near, width)

    for name, fig, cid, targets in (("belt_stretch", "Fig. 4.7(a)", "fig4.7a", (("0.035", None),)),
                                    ("belt_twist", "Fig. 4.7(b)", "fig4.7b", (("0.103", 2), ("0.277", 5))),
                                    ("disk1_deflection_coupled", "Fig. 4.5(b)", "fig4.5b", (("0.103", 2), ("0.277", 5))),
                                    ("disk1_torsion", "Fig. 4.6(a)", "fig4.6a", (("0.035", None),))):  # fmt: skip
        for t, k in targets:
            if k is None:
                pd, pi = at_peak(rd, name)[0], at_peak(ri, name)[0]
            else:
                pd = at_peak(rd, name, w_d[k], 0.01 if k == 2 else 0.02)[0]
                pi = at_peak(ri, name, float(t), 0.02)[0]
            out.append(Claim(f"{cid}-peak-{t}", fig, f"excitation frequency of the {name.replace('_', ' ')} peak near {t}", float(t), pd,
                             printed(t) + float(p[1] - p[0]) / 2, "tolerance: half a unit of the printed digit plus half the p step",
                             extra={"inertial": pi}))  # fmt: skip
    for name, axis, tick, fig in (
        ("belt_stretch", (0.0, 2.0), None, "Fig. 4.7(a)"),
        ("belt_twist", (0.0, 0.9), None, "Fig. 4.7(b)"),
    ):
        out.append(Claim(f"fig{fig.split()[1].replace('(', '').replace(')', '')}-{name}-peak-value", fig, f"peak {name.replace('_', ' ')} "
                         "against the axis top (~)", axis[1], at_peak(rd, name)[1], read_off(*axis) * 5,
                         "tolerance 10 % of the axis (a '~' value); the ~2× (6 dB) normalisation factor of MODELS.md is not removed",
                         extra={"inertial": at_peak(ri, name)[1]}))  # fmt: skip
    d2 = rd["full"].amplitude("disk2_deflection_coupled")
    k2 = int(np.argmax(np.where(p > 0.06, d2, -np.inf)))
    out.append(Claim("fig4.5d-shaft2-mode4", "Fig. 4.5(d)", "p of the largest pulley-2 coupled-plane peak above the belt mode", 0.114, p[k2],
                     printed("0.114") + float(p[1] - p[0]) / 2, f"mode 4 = {w_d[3]:.4f}"))  # fmt: skip
    tn = rd["newton"].amplitude("belt_tension_newton")
    tni = ri["newton"].amplitude("belt_tension_newton")
    kb = drives["dissertation"].system.couplings[0].stiffness
    out.append(Claim("belt-tension-newton", "—", f"peak dynamic belt tension kb·stretch (N) for {FORCE_N:g} N at x0 = L1/2", None, tn.max(),
                     None, f"at {float(sc.frequency_hz(p[int(np.argmax(tn))])):.4g} Hz (p = {p[int(np.argmax(tn))]:.4f}); kb = {kb:.3g} N/m",
                     reason="the dissertation gives dimensionless responses only", extra={"inertial": tni.max()}))  # fmt: skip
    st = rd["full"].amplitude("belt_stretch")
    j = int(np.argmax(st))
    out.append(Claim("fig4.7a-one-mode", "Figs. 4.5–4.7", "mode-2 approximation / total belt stretch at its peak", 1.0, rd[2].amplitude("belt_stretch")[j] / st[j],
                     0.1, "'matched by one- or two-mode approximations'; tolerance 10 %"))  # fmt: skip
    return out
