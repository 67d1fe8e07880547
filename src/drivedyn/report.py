"""``drivedyn report SYSTEM --out DIR``: one self-contained HTML page for a design review.

The page (``DIR/report.html``, images embedded as base64 PNG, no scripts, no external files)
holds, in order: a summary; the analysis settings (formulation, basis sizes, speed); every input
part with its units (and the TOML file or preset table it came from); the dimensionless groups
and reference scales; a convergence check (frequencies at the basis used against a larger basis);
the table of modes with their strain-energy split; mode shapes of the first elastic modes; the
Campbell diagram (rpm and Hz, 1× lines, critical speeds, unstable ranges); and the frequency
response in dB — to 1 µm of loaded static transmission error for gear drives, to a 1 N force on
shaft 1 for belt drives.  ``DIR/modes.csv`` has the full modes table (every energy category).

:func:`write_report` does the work for any :class:`~drivedyn.cli.Setup`; :data:`report_command`
is the click command registered in :data:`drivedyn.cli.LAZY_COMMANDS`.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

import click
import numpy as np

from .cli import ALIASES, Setup, parse_range, parse_sets, system_options
from .errors import InputError

__all__ = ["FIELD_UNITS", "GROUP_MEANING", "REPORT_FILE", "ReportSummary", "report_command", "write_report"]

REPORT_FILE = "report.html"
STE_AMPLITUDE_M = 1e-6  # the gear drives' excitation: 1 µm of loaded static transmission error
FORCE_AMPLITUDE_N = 1.0  # the belt drives' excitation: 1 N on shaft 1

#: SI unit of every field of the parts (``None``: a name, flag or choice, shown as is)
FIELD_UNITS: dict[str, str | None] = {
    # Shaft
    "name": None,
    "length": "m",
    "mass_per_length": "kg/m",
    "bending_rigidity_coupled": "N·m²",
    "bending_rigidity_uncoupled": "N·m²",
    "torsional_rigidity": "N·m²",
    "polar_inertia_per_length": "kg·m",
    "left_bearing": None,
    "right_bearing": None,
    "theory": None,
    "shear_rigidity": "N",
    "rotary_inertia_per_length": "kg·m",
    # Disk
    "shaft": None,
    "position": "m",
    "thickness": "m",
    "com_offset": "m",
    "mass": "kg",
    "polar_inertia": "kg·m²",
    "diametral_inertia_coupled": "kg·m²",
    "diametral_inertia_uncoupled": "kg·m²",
    "radius": "m",
    # GearMesh, BeltSpan
    "disk_1": None,
    "disk_2": None,
    "stiffness": "N/m",
    "helix_angle_deg": "deg",
    "tilt_stiffness": "N·m/rad",
    "line_angle_deg": "deg",
    "twist_stiffness": "N·m/rad",
    "center_distance": "m",
    "counter_rotating": None,
    "free_length": "m",
    "tension": "N",
    # Bearing
    "kind": None,
    "stiffness_uncoupled": "N/m",
    "stiffness_coupled": "N/m",
    "tilt_stiffness_uncoupled": "N·m/rad",
    "tilt_stiffness_coupled": "N·m/rad",
    "angle_deg": "deg",
    "damping_uncoupled": "N·s/m",
    "damping_coupled": "N·s/m",
    "mass_coupled": "kg",
    "coefficients": None,  # a BearingCoefficients table (N/m, N·s/m), see _bearing_text
    "axial": None,
    "axial_stiffness": "N/m",
    "axial_damping": "N·s/m",
    "axial_rigidity": "N",  # Shaft: E·A of its axial field
    "internal_damping": "s",  # Shaft: material retardation time (rotating damping)
    "rayleigh_alpha": "1/s",  # Shaft: stationary Rayleigh α
    "rayleigh_beta": "s",  # Shaft: stationary Rayleigh β
}

#: the dimensionless groups of eq. 2.1 (and their extensions) in words
GROUP_MEANING = {
    "K1": "G1·J1 / (E1·Isy1): torsional rigidity of shaft 1",
    "K2": "G2·J2 / (E1·Isy1): torsional rigidity of shaft 2",
    "K3": "ρJ1 / (ρs1·L1²): polar inertia per length of shaft 1",
    "K4": "ρJ2 / (ρs1·L1²): polar inertia per length of shaft 2",
    "K5": "ρs2 / ρs1: mass per length of shaft 2",
    "K6": "Isz1 / Isy1: bending rigidity of shaft 1, uncoupled plane",
    "K7": "E2·Isz2 / (E1·Isy1): bending rigidity of shaft 2, uncoupled plane",
    "K8": "E2·Isy2 / (E1·Isy1): bending rigidity of shaft 2, coupled plane",
    "L2": "L2 / L1: length of shaft 2",
    "a": "station of the first disk on shaft 1 / L1",
    "b": "station of the first disk on shaft 2 / L1",
    "km": "km·L1³ / (E1·Isy1): mesh stiffness (first mesh)",
    "KT": "KT·L1 / (E1·Isy1): mesh tilt stiffness",
    "kb": "kb·L1³ / (E1·Isy1): belt-span stiffness (first span)",
    "KTz": "KTz·L1 / (E1·Isy1): belt twist stiffness",
    "C": "C / L1: centre distance",
}
_DISK_GROUPS = {"m": "mass / (ρs1·L1)", "Im": "polar inertia / (ρs1·L1³)", "Icy": "diametral inertia, coupled plane / (ρs1·L1³)",
                "Icz": "diametral inertia, uncoupled plane / (ρs1·L1³)", "R": "radius / L1", "h": "thickness / L1",
                "hc": "left face to centre of mass / L1", "s": "station / L1"}  # fmt: skip

_FORMULATION_TEXT = {
    "inertial": "fixed-frame model (default): displacements in space, disk gyroscopic coupling Ip·σ·Ω between the tilts, "
    "springs time-invariant; physically consistent for shafts spinning at different speeds",
    "dissertation": "the rotating-frame equations as printed in Chapters 3–4 (Coriolis and centripetal terms, printed disk "
    "lever ℓ = L + hc); regenerates the dissertation's figures, but a mesh or belt between two shafts spinning at different "
    "speeds is not time-invariant in any rotating frame, so results at speed are not physical (docs/theory.md)",
}

# SI prefixes for display: unit -> [(scale, shown unit)] largest first; values are shown in the first with mantissa >= 1
_PREFIXES = {
    "m": [(1.0, "m"), (1e-3, "mm"), (1e-6, "µm")],
    "Pa": [(1e9, "GPa"), (1e6, "MPa"), (1e3, "kPa"), (1.0, "Pa")],
    "N/m": [(1e9, "GN/m"), (1e6, "MN/m"), (1e3, "kN/m"), (1.0, "N/m")],
    "N·m/rad": [(1e6, "MN·m/rad"), (1e3, "kN·m/rad"), (1.0, "N·m/rad")],
    "N": [(1e6, "MN"), (1e3, "kN"), (1.0, "N")],
}


def format_quantity(value: Any, unit: str | None) -> str:
    """A value with its unit for people: ``0.045 m`` -> ``45 mm``; names and flags as they are."""
    if value is None:
        return "—"
    if isinstance(value, bool) or unit is None or not isinstance(value, (int, float)):
        return str(value)
    x = float(value)
    for scale, shown in _PREFIXES.get(unit, [(1.0, unit)]):
        if abs(x) >= scale or scale == _PREFIXES.get(unit, [(1.0, unit)])[-1][0]:
            return f"{x / scale:.6g} {shown}"
    raise AssertionError(unit)  # pragma: no cover


# ------------------------------------------------------------------------------------------------
# HTML pieces
# ------------------------------------------------------------------------------------------------
_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; margin: 2em auto; max-width: 72em;
       padding: 0 1.5em; color: #222; line-height: 1.4; overflow-wrap: break-word; }
code { overflow-wrap: anywhere; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { font-size: 1.25em; margin-top: 1.8em; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.05em; margin-bottom: 0.3em; }
.tw { max-width: 100%; overflow-x: auto; margin: 0.5em 0 1em; }
table { border-collapse: collapse; font-size: 0.88em; }
th, td { border: 1px solid #d5d8dc; padding: 0.2em 0.55em; text-align: right; vertical-align: top; }
td { white-space: nowrap; } td.l { white-space: normal; overflow-wrap: anywhere; min-width: 8em; }
td.w { white-space: normal; min-width: 14em; text-align: left; }
th { background: #f4f6f7; } td.l, th.l { text-align: left; }
tr.rigid td { color: #888; } .note { color: #555; font-size: 0.9em; } .ok { color: #117a65; } .warn { color: #b9770e; }
img { max-width: 100%; height: auto; display: block; margin: 0.5em 0; }
pre { background: #f8f9f9; border: 1px solid #e5e7e9; padding: 0.6em; overflow-x: auto; font-size: 0.82em; }
.meta { color: #666; font-size: 0.9em; } ul.summary li { margin: 0.15em 0; }
"""


def _e(x: Any) -> str:
    return html.escape(str(x), quote=True)


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]], left: int | set[int] = 1, row_class: Sequence[str] | None = None) -> str:
    """An HTML table; the first ``left`` columns (or the columns in the set ``left``) are left-aligned; cells are escaped."""
    lefts = set(range(left)) if isinstance(left, int) else left

    def cell(tag: str, j: int, v: Any) -> str:
        # a long text (a bearing's springs) wraps: unwrapped it set a column wider than the page, and the
        # right-aligned numbers of that column sat out of sight at 1280 px
        cls = ' class="l"' if j in lefts else ' class="w"' if isinstance(v, str) and len(v) > 40 else ""
        return f"<{tag}{cls}>{_e(v)}</{tag}>"

    def th(j: int, h: Any) -> str:  # long snake_case headers may break after an underscore
        cls = ' class="l"' if j in lefts else ""
        return f"<th{cls}>{_e(h).replace('_', '_<wbr>')}</th>"

    # wrapped so that a table wider than the page scrolls by itself instead of widening the page
    out = ['<div class="tw"><table>', "<tr>" + "".join(th(j, h) for j, h in enumerate(head)) + "</tr>"]
    for i, r in enumerate(rows):
        cls = f' class="{row_class[i]}"' if row_class and row_class[i] else ""
        out.append(f"<tr{cls}>" + "".join(cell("td", j, v) for j, v in enumerate(r)) + "</tr>")
    out.append("</table></div>")
    return "\n".join(out)


def _img(fig, alt: str, dpi: int = 110) -> str:
    """The figure as an embedded PNG (base64 data URI); the figure is closed."""
    import matplotlib.pyplot as plt

    from .plot.style import STYLE

    buf = io.BytesIO()
    with plt.rc_context(STYLE):
        fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    return f'<img alt="{_e(alt)}" src="data:image/png;base64,{data}">'


# ------------------------------------------------------------------------------------------------
# the sections
# ------------------------------------------------------------------------------------------------
def _part_table(parts: Sequence[Any], title: str) -> str:
    """One column per part, one row per field, values with units; bearings expanded."""
    if not parts:
        return ""
    names = [f.name for f in fields(parts[0]) if f.name != "name"]
    rows = []
    for n in names:
        unit = FIELD_UNITS.get(n, "?")
        vals = []
        for p in parts:
            v = getattr(p, n)
            if n.endswith("_bearing"):
                vals.append(_bearing_text(v))
            elif n in _TIMOSHENKO_ONLY and getattr(p, "theory", None) == "euler-bernoulli":
                vals.append("— (Timoshenko only)")
            elif n == "axial_rigidity" and v is None:
                vals.append("— (no axial field)")
            else:
                vals.append(format_quantity(v, unit))
        rows.append([n, *vals])
    head = [title, *[p.name for p in parts]]
    return _table(head, rows, left=1)


_TIMOSHENKO_ONLY = ("shear_rigidity", "rotary_inertia_per_length")


def _bearing_text(b) -> str:
    if b is None:
        return "free (no bearing)"
    if b.axial == "free":
        return _radial_text(b)
    thrust = "held rigidly" if b.axial == "rigid" else f"thrust spring {format_quantity(b.axial_stiffness, 'N/m')}"
    if b.axial_damping:
        thrust += f", damper {format_quantity(b.axial_damping, 'N·s/m')}"
    return f"{_radial_text(b)}; axially {thrust}"


def _radial_text(b) -> str:
    if b.kind == "rigid":
        return "rigid (clamped in bending, free in torsion)"
    if b.kind == "pinned":
        return "pinned (deflection held, slope free, free in torsion)"
    if b.kind == "coefficients":
        c = b.coefficients
        sp = f" at {', '.join(f'{x:g}' for x in c.speeds_rpm)} rpm" if c.speeds_rpm else ""
        return "by coefficients" + sp + ": " + ", ".join(f"{k} = {', '.join(f'{x:.4g}' for x in getattr(c, k))} " + ("N/m" if k[0] == "k" else "N·s/m")
                                                         for k in ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy"))  # fmt: skip
    parts = [f"{f.name} = {format_quantity(getattr(b, f.name), FIELD_UNITS[f.name])}" for f in fields(b)
             if f.name not in ("kind", "coefficients") and not f.name.startswith("axial") and getattr(b, f.name)]  # fmt: skip
    return f"{b.kind}: " + (", ".join(parts) or "no springs")  # zero springs and dampers left out


def _inputs_section(setup: Setup, system_arg: str, sets: Sequence[str]) -> str:
    from .config import preset_overrides
    from .model import BeltSpan, GearMesh
    from .presets import PRESETS

    s = setup.system
    out = ["<h2>Inputs</h2>"]
    name = ALIASES.get(system_arg, system_arg)
    if name in PRESETS:
        preset = PRESETS[name]
        over = preset_overrides(preset, parse_sets(sets))
        values = preset.parameters(over)
        out.append(f"<p>Preset <b>{_e(name)}</b> ({_e(preset.source)})" + (", with overrides marked ★." if over else ".") + "</p>")
        rows = [[k + (" ★" if k in over else ""), format_quantity(values[k], _unit_text(unit)), desc]
                for k, (_, unit, desc) in preset.table.items()]  # fmt: skip
        rows += [[k + " ★", f"{v:.6g}", "dimensionless group (overrides the section property it defines)"] for k, v in over.items() if k not in preset.table]
        out.append(_table(["symbol", "value", "meaning"], rows, left={0, 2}))
    else:
        path = Path(system_arg)
        out.append(f"<p>System file <code>{_e(path.name)}</code>" + (f", with <code>--set {_e(' '.join(sets))}</code>" if sets else "") + ":</p>")
        try:
            text = path.read_text(encoding="utf-8")
            out.append(f"<details><summary>file text</summary><pre>{_e(text)}</pre></details>")
        except OSError:  # pragma: no cover - it was just loaded
            pass
    out.append("<p class='note'>The parts as analysed (SI units; the plane of the mesh line of action or belt strand is the "
               "<i>coupled</i> plane v, the other bending plane the <i>uncoupled</i> plane u):</p>")  # fmt: skip
    out.append("<h3>Shafts</h3>" + _part_table(s.shafts, "shaft"))
    out.append("<h3>Disks (gears, pulleys)</h3>" + _part_table(s.disks, "disk"))
    meshes = [c for c in s.couplings if isinstance(c, GearMesh)]
    belts = [c for c in s.couplings if isinstance(c, BeltSpan)]
    if meshes:
        out.append("<h3>Gear meshes</h3>" + _part_table(meshes, "mesh"))
    if belts:
        out.append("<h3>Belt spans</h3>" + _part_table(belts, "belt span"))
    return "\n".join(out)


def _unit_text(unit: str) -> str | None:
    """A preset table's unit ("kg m^2") as shown ("kg·m²")."""
    return unit.replace(" ", "·").replace("^2", "²").replace("^3", "³") if unit else None


def _groups_section(setup: Setup) -> str:
    from .scales import dimensionless_groups

    sc = setup.scales
    groups = dimensionless_groups(setup.system)
    rows = []
    for k, v in groups.items():
        meaning = GROUP_MEANING.get(k)
        if meaning is None:
            stem, idx = k.rstrip("0123456789"), k[len(k.rstrip("0123456789")):]
            meaning = f"{_DISK_GROUPS.get(stem, k)}, disk on shaft {idx}" if stem in _DISK_GROUPS else k
        rows.append([k, f"{v:.6g}", meaning])
    rpm_per_unit = sc.speed_rad_s(1.0) * 60 / (2 * math.pi)
    scales = [
        ["L1", format_quantity(sc.length, "m"), "reference length: shaft 1"],
        ["ρs1", f"{sc.mass_per_length:.6g} kg/m", "mass per length of shaft 1"],
        ["E1·Isy1", f"{sc.bending_rigidity:.6g} N·m²", "bending rigidity of shaft 1, coupled plane"],
        ["T0", f"{sc.time:.6g} s", "time scale sqrt(ρs1·L1⁴ / (E1·Isy1))"],
        ["ω = 1", f"{sc.frequency_hz(1.0):.6g} Hz", "one unit of dimensionless frequency"],
        ["Ω = 1", f"{rpm_per_unit:.6g} rpm", "one unit of dimensionless speed of shaft 1"],
    ]
    return ("<h2>Dimensionless groups</h2><p class='note'>As eq. 2.1 of the dissertation defines them, in the scales of shaft 1.</p>"
            + _table(["group", "value", "meaning"], rows, left={0, 2})
            + "<h3>Reference scales</h3>" + _table(["scale", "value", "meaning"], scales, left={0, 2}))  # fmt: skip


def _larger_basis(basis):
    from .assemble import BasisSizes

    return BasisSizes(min(basis.bending + 6, 60), min(basis.torsion + 4, 60), basis.family, axial=min(basis.axial + 4, 60), span=min(basis.span + 6, 60))


@dataclass
class ReportSummary:
    """What the report found, for the command's stdout and for tests."""

    path: Path
    frequencies_hz: np.ndarray
    convergence: float  # max relative change of the elastic frequencies with the larger basis (NaN: not checked)
    critical_speeds_rpm: list[float]
    unstable: bool
    excitation: str
    campbell_range_rpm: tuple[float, float] = (0.0, 0.0)


def _convergence(setup: Setup, modes, count: int) -> tuple[str, float]:
    from .analysis import Drive

    big = _larger_basis(setup.basis)
    if (big.bending, big.torsion) == (setup.basis.bending, setup.basis.torsion):
        return "<h2>Convergence check</h2><p class='warn'>Basis already at the largest size (60): not checked.</p>", math.nan
    # flexible gear bodies: their radial plate basis grows too (it is part of the system)
    plates = tuple(replace(p, radial_size=min(p.radial_size + 4, 40)) for p in setup.system.plates)
    other = Drive(setup.system.with_(plates=plates), big, setup.formulation).modes(count, modes.speed_dimensionless)
    f0, f1 = modes.frequencies_hz, other.frequencies_hz
    el = ~np.asarray(modes.rigid)
    rel = np.where(el, np.abs(f1 - f0) / np.where(f0 > 0, f0, 1.0), 0.0)
    worst = float(rel[el].max()) if el.any() else 0.0
    verdict = ("ok", "converged") if worst < 1e-6 else ("warn", "not converged to 1e-6: increase --bending/--torsion")
    rows = [[k + 1, f"{f0[k]:.8g}", f"{f1[k]:.8g}", "rigid" if not el[k] else f"{rel[k]:.2e}"] for k in range(count)]
    head = ["mode", f"f (Hz), basis {setup.basis.bending}/{setup.basis.torsion}", f"f (Hz), basis {big.bending}/{big.torsion}", "relative change"]
    text = (
        "<h2>Convergence check</h2>"
        f"<p>Frequencies with the basis used (bending/torsion functions per segment {setup.basis.bending}/{setup.basis.torsion}) "
        f"against a larger basis ({big.bending}/{big.torsion}"
        + "".join(f"; plate {p.disk} radial functions {p.radial_size} → {q.radial_size}" for p, q in zip(setup.system.plates, plates, strict=True))
        + f"): largest relative change of the {int(el.sum())} elastic modes "
        f"<b class='{verdict[0]}'>{worst:.2e}</b> — {verdict[1]}.</p>"
        + _table(head, rows, left=0)
    )
    return text, worst


def _dominant(fr: dict[str, float], top: int = 3) -> str:
    items = sorted(((v, c) for c, v in fr.items() if v >= 0.05), reverse=True)[:top]
    return ", ".join(f"{c} {100 * v:.0f} %" for v, c in items) or "—"


def _modes_section(setup: Setup, modes, shapes: int) -> str:
    from .plot.energy import draw_energy_fractions
    from .results import phase_aligned

    fr = modes.energy_fractions()
    cats = list(fr)
    spin = modes.drive.first_order and (modes.speed_dimensionless > 0 or modes.drive.damped)
    wide = len(cats) <= 8
    head = ["mode", "f (Hz)", "ω (dimensionless)"] + (["growth rate (1/s)", "whirl"] if spin else [])
    head += [f"{c} (%)" for c in cats] if wide else ["dominant strain energy"]
    rows, classes = [], []
    for k in range(modes.count):
        r: list[Any] = [k + 1, f"{modes.frequencies_hz[k]:.6g}", f"{modes.frequencies_dimensionless[k]:.6g}"]
        if spin:  # Re λ in 1/s: the dimensionless rate over the time scale
            r += [f"{float(modes.drive.scales.speed_rad_s(modes.growth_rates_dimensionless[k])):.3g}", modes.whirl[k] or "—"]
        if modes.rigid[k]:
            r += ["rigid-body rotation"] + [""] * (len(cats) - 1 if wide else 0)
        elif wide:
            r += [f"{100 * fr[c][k]:.1f}" for c in cats]
        else:
            r += [_dominant({c: fr[c][k] for c in cats})]
        rows.append(r)
        classes.append("rigid" if modes.rigid[k] else "")
    out = [
        "<h2>Natural modes</h2>",
        (f"<p>{modes.count} modes at {modes.speed_rpm:.6g} rpm of shaft 1 (Ω = {modes.speed_dimensionless:g}); mode 1 is the rigid-body rotation of the drive at 0 Hz "
        "(torsion is free at the bearings). Energy columns: fractions of the modal strain energy per category "
        "(bending i = shaft i in the coupled/uncoupled plane, torsion i, the coupling springs). "
        "The full table is in <code>modes.csv</code>.</p>"),
        _table(head, rows, left=set() if wide else {len(head) - 1}, row_class=classes),
    ]
    from .plot.style import figure

    fig, ax = figure(width=8.0, height=3.6)
    draw_energy_fractions(ax, modes)
    ax.set_title("strain-energy split of the elastic modes")
    out.append(_img(fig, "modal strain-energy split"))
    elastic = [n for n in range(1, modes.count + 1) if not modes.rigid[n - 1]][:shapes]
    if elastic:
        from .plot.modeshape import plot_mode_shapes

        fig = plot_mode_shapes(phase_aligned(modes), elastic, path=None, stations=121)
        out.append(f"<h3>Mode shapes of modes {', '.join(map(str, elastic))}</h3>")
        out.append("<p class='note'>Deflections u, v and the twist as pitch-line displacement R·θ (R: the largest disk "
                   "radius on the shaft) on one scale in mm, each mode scaled to a largest displacement of 1 mm; gyroscopic "
                   "modes are complex and shown at the instant of their largest displacement.</p>")  # fmt: skip
        out.append(_img(fig, "mode shapes"))
    return "\n".join(out)


def _table_top(setup: Setup) -> float:
    """The highest shaft-1 speed (Ω) at which every bearing table still holds data (∞ without tables):
    beyond it the coefficients are only held constant, so the report does not draw there by default."""
    top = math.inf
    for s, r in zip(setup.system.shafts, setup.system.speed_ratios()):
        for b in (s.left_bearing, s.right_bearing):
            if b is not None and b.coefficients is not None and b.coefficients.speeds_rpm and r != 0:
                rad_s = max(b.coefficients.speeds_rpm) * 2 * math.pi / 60 / abs(r)
                top = min(top, rad_s * setup.scales.time)
    return top


def _default_campbell_speeds(setup: Setup, modes, count: int) -> np.ndarray:
    """0 … 2Ω when the drive runs at Ω > 0; else up to where shaft 1's 1× line passes the shown modes;
    never past the speeds the bearing tables hold."""
    top = 2.0 * setup.speed_dimensionless
    if top <= 0:
        top = 1.1 * float(modes.frequencies_dimensionless[: count].max())
    return np.linspace(0.0, min(top, _table_top(setup)), 81)


def _campbell_section(setup: Setup, drive, modes, count: int, speeds: np.ndarray | None, teeth: int | None):
    from .plot.campbell import critical_speed_rows, plot_campbell
    from .study.campbell import campbell

    s = _default_campbell_speeds(setup, modes, count) if speeds is None else speeds
    res = campbell(drive, s, count, teeth=teeth)
    rpm = res.speeds_rpm
    op = setup.scales.speed_rad_s(setup.speed_dimensionless) * 60 / (2 * math.pi) if setup.speed_dimensionless > 0 else None
    fig = plot_campbell(res, None, operating_speed=op, title=f"{setup.label}: Campbell diagram ({drive.formulation} formulation)")
    out = [
        "<h2>Campbell diagram</h2>",
        f"<p>{count} modes over shaft-1 speeds {rpm[0]:.6g} … {rpm[-1]:.6g} rpm (Ω = {s[0]:g} … {s[-1]:g}, {s.size} speeds); "
        "shaft speeds follow the gear or pulley ratios. "
        + ("Forward whirl red, backward blue, not whirling grey; " if drive.formulation == "inertial" else "")
        + "dashed: each shaft's 1× line" + (f", dash-dot: the mesh order {teeth}×" if teeth else "")
        + (f"; green: the operating speed {op:.6g} rpm with the API 684 separation-margin bands (drawn for an unknown "
           "amplification factor: 16 % below, 26 % above; the table below holds each critical speed to the margin its "
           "own AF ≈ π/δ requires)" if op else "") + ".</p>",
        _img(fig, "Campbell diagram"),
    ]  # fmt: skip
    rows = critical_speed_rows(res, operating_speed=op)
    if rows:
        head = ["#", "critical speed (rpm)", "f (Hz)", "mode", "excitation", "whirl"]
        what = {"zero_frequency": "rotating-frame frequency reaches zero", "1x": "forward whirl crosses the 1× line of shaft {}",
                "mesh_order": f"mode crosses the mesh order {teeth}×"}  # fmt: skip
        body = [[r["n"], f"{r['speed']:.6g}", f"{r['frequency']:.6g}", r["mode"] or "—", what.get(r["code"], r["kind"]).format(r["shaft"]),
                 r["whirl"]] for r in rows]  # fmt: skip
        if op:
            head += ["AF ≈ π/δ", "separation margin (%)", "required (%)", "API 684"]
            for b, r in zip(body, rows):
                af = "∞ (undamped)" if math.isinf(r["af"]) else f"{r['af']:.3g}"
                b += [af, f"{100 * r['margin']:.1f}", f"{100 * r['required']:.0f}", "clear" if r["clear"] else "inside the margin"]
        out.append(_table(head, body, left=0))
    else:
        out.append("<p>No critical speed in this range.</p>")
    for u in res.unstable_ranges:
        lo, hi = (float(v) for v in np.asarray(drive.scales.speed_rad_s(np.array([u["start"], u["end"]]))) * 60 / (2 * math.pi))
        out.append(f"<p class='warn'>Unstable ({_e(u['kind'])}) from {lo:.6g} to {hi:.6g} rpm (Ω {u['start']:.5g} … {u['end']:.5g}), "
                   f"growth rate up to {u['max_growth_rate']:.3g}.</p>")  # fmt: skip
    return "\n".join(out), [c.speed_rpm for c in res.critical_speeds], bool(res.unstable_ranges), (float(rpm[0]), float(rpm[-1]))


def _force_station(system) -> float:
    """Mid-span of shaft 1 (x0 = L1/2, as in §4.5), moved clear of any disk that covers it."""
    s = system.shafts[0]
    x = 0.5 * s.length
    for d in system.disks_on(s.name):
        if d.position <= x <= d.position + d.thickness:
            x = d.position if d.position > 0 else min(d.position + d.thickness, s.length)
    return x


def _response_section(setup: Setup, drive, modes, damping: float, teeth: int | None = None):
    from .analysis import STE, ShaftForce
    from .model import GearMesh
    from .plot.response import plot_frf
    from .results import response_si

    system = setup.system
    meshes = [c for c in system.couplings if isinstance(c, GearMesh)]
    if meshes:
        exc = STE(meshes[0].name, amplitude_m=STE_AMPLITUDE_M)
        what = f"{STE_AMPLITUDE_M * 1e6:g} µm of loaded static transmission error in mesh {meshes[0].name!r}"
    elif system.couplings:
        x = _force_station(system)
        exc = ShaftForce(1, "coupled", x, amplitude_newton=FORCE_AMPLITUDE_N)
        what = f"a {FORCE_AMPLITUDE_N:g} N force on shaft 1 ({system.shafts[0].name}) in the coupled plane at x = {format_quantity(x, 'm')}"
    else:
        return "<h2>Frequency response</h2><p>No mesh or belt span: no standard excitation.</p>", "none"
    el = modes.frequencies_dimensionless[~np.asarray(modes.rigid)]
    top = 1.15 * float(el.max()) if el.size else 1.0
    p = np.unique(np.concatenate([np.linspace(0.0, top, 600), el[el <= top]]))
    resp = drive.response(exc, p, damping, setup.speed_dimensionless)
    si, units = response_si(resp, setup.scales)
    hz = resp.frequencies_hz
    forces = {n: v for n, v in si.items() if n.startswith(("mesh_force", "belt_tension"))}
    motions = {}
    for i, shaft in enumerate(system.shafts[:2], start=1):
        disks = system.disks_on(shaft.name)
        if disks:
            stem = f"disk{i}" if len(disks) == 1 else disks[0].name
            for key in ("deflection_coupled", "torsion"):
                if f"{stem}_{key}" in si:
                    motions[f"{stem}_{key}"] = si[f"{stem}_{key}"]
    rpm = setup.scales.speed_rad_s(setup.speed_dimensionless) * 60 / (2 * math.pi)
    markers = []
    if meshes and teeth and rpm > 0:  # the mesh frequency and its harmonics at the operating speed
        fm = teeth * rpm / 60
        markers = [(f"mesh {k}× ({k * fm:.4g} Hz)" if k == 1 else f"{k}× mesh", k * fm) for k in (1, 2, 3)]
    fig = plot_frf(resp, None, outputs=[*forces, *motions], scales=setup.scales, markers=markers,
                   title="coupling " + ("mesh force" if meshes else "belt-span tension") + " and disk motions")  # fmt: skip
    rows = []
    for n, v in forces.items():
        j = int(np.argmax(np.abs(v)))
        near = int(np.argmin(np.abs(modes.frequencies_hz - hz[j])))
        rows.append([n, f"{abs(v[j]):.4g} {units[n]}", f"{hz[j]:.5g}", near + 1])
    text = (
        "<h2>Frequency response</h2>"
        f"<p>Steady response to {_e(what)}, modal damping ratio {damping:g} in every mode, at Ω = {setup.speed_dimensionless:g} "
        f"({setup.scales.speed_rad_s(setup.speed_dimensionless) * 60 / (2 * math.pi):.6g} rpm); "
        "modal superposition over all modes of the basis. Magnitudes in dB re 1 µm, 1 mrad and 1 N, one axis per unit, "
        "and the phase" + (f"; dotted: the mesh frequency ({teeth} teeth) and its harmonics at the operating speed" if markers else "")
        + ".</p>"
        + _img(fig, "frequency response")
        + _table(["output", "peak amplitude", "at f (Hz)", "nearest mode"], rows, left=1)
    )
    return text, what


def write_report(
    setup: Setup,
    out_dir: str | Path,
    *,
    system_arg: str | None = None,
    sets: Sequence[str] = (),
    count: int = 12,
    shapes: int = 4,
    damping: float = 0.02,
    campbell_speeds: np.ndarray | None = None,
    campbell_count: int | None = None,
    teeth: int | None = None,
) -> ReportSummary:
    """Analyse ``setup`` and write ``out_dir/report.html`` (and ``modes.csv``).

    Parameters
    ----------
    setup:
        The resolved drive and options (:func:`drivedyn.cli.resolve_setup`).
    system_arg, sets:
        The SYSTEM argument and ``--set`` items as given, echoed in the inputs section.
    count:
        Modes in the table and the convergence check (rigid-body mode included).
    shapes:
        Elastic modes whose shapes are drawn.
    damping:
        Modal damping ratio of the frequency response.
    campbell_speeds:
        Dimensionless shaft-1 speeds of the Campbell diagram (default: see the module docstring).
    campbell_count:
        Modes drawn in the Campbell diagram (default min(count, 10)).
    teeth:
        Teeth N1 of gear 1: adds the mesh-order line to the Campbell diagram.
    """
    from . import __version__

    if isinstance(count, bool) or not isinstance(count, int) or count < 2:
        raise InputError("--count", count, "an integer >= 2")
    if not (isinstance(damping, (int, float)) and math.isfinite(damping) and 0 < damping < 1):
        raise InputError("--damping", damping, "a damping ratio within (0, 1)")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("--out", str(out_dir), "a directory (a file of that name exists)")
    out.mkdir(parents=True, exist_ok=True)

    drive = setup.drive()
    total = drive.dof + drive.red.rigid_count
    if count > total:
        raise InputError("--count", count, f"<= {total} for this basis (increase --bending/--torsion)")
    modes = drive.modes(count, setup.speed_dimensionless)
    from .guards import write_atomically

    write_atomically(out / "modes.csv", modes.to_dataframe().to_csv)
    sc = setup.scales
    rpm = sc.speed_rad_s(setup.speed_dimensionless) * 60 / (2 * math.pi)
    ratios = setup.system.speed_ratios()

    conv_html, worst = _convergence(setup, modes, count)
    modes_html = _modes_section(setup, modes, shapes)
    ncamp = campbell_count or min(count, 10)
    camp_html, crit, unstable, camp_rpm = _campbell_section(setup, drive, modes, ncamp, campbell_speeds, teeth)
    resp_html, what = _response_section(setup, drive, modes, damping, teeth)

    el = ~np.asarray(modes.rigid)
    first = f"{modes.frequencies_hz[el][0]:.5g} Hz (mode {int(np.flatnonzero(el)[0]) + 1})" if el.any() else "—"
    summary = [
        f"lowest elastic natural frequency {first}, at {rpm:.6g} rpm of shaft 1",
        f"critical speeds in the Campbell range {camp_rpm[0]:.5g} … {camp_rpm[-1]:.5g} rpm: "
        + (", ".join(f"{c:.5g} rpm" for c in sorted(crit)) or "none"),
        "<span class='warn'>unstable speed ranges: see the Campbell diagram</span>" if unstable else "stable over the Campbell range",
        ("convergence: not checked" if math.isnan(worst) else
         f"convergence: largest relative change {worst:.1e} with a larger basis"),
    ]  # fmt: skip
    settings = [
        ["formulation", setup.formulation, _FORMULATION_TEXT[setup.formulation]],
        ["basis", f"{setup.basis.bending} bending / {setup.basis.torsion} torsion functions per segment"
         + (f" / {setup.basis.axial} axial" if any(s.axial_rigidity is not None for s in setup.system.shafts) else ""),
         (f"family {setup.basis.family}; {drive.dof} independent coordinates after the matching constraints, "
         f"{drive.red.rigid_count} rigid-body mode(s)")],
        ["speed", f"{rpm:.6g} rpm (Ω = {setup.speed_dimensionless:g})", "speed of shaft 1; shafts: "
         + ", ".join(f"{s.name} {r * rpm + 0.0:+.5g} rpm" for s, r in zip(setup.system.shafts, ratios))],
    ]  # fmt: skip
    label = setup.label
    page = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>drivedyn report: {_e(label)}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>drivedyn report: {_e(label)}</h1>",
        f"<p class='meta'>drivedyn {__version__}, {_dt.datetime.now().strftime('%Y-%m-%d %H:%M')}; "
        f"command: <code>drivedyn report {_e(system_arg or label)}"
        + "".join(f" --set {_e(s)}" for s in sets) + "</code></p>",
        "<h2>Summary</h2><ul class='summary'>" + "".join(f"<li>{s}</li>" for s in summary) + "</ul>",
        "<h2>Analysis settings</h2>" + _table(["", "value", "notes"], settings, left=3),
        _inputs_section(setup, system_arg or label, sets),
        _groups_section(setup),
        conv_html,
        modes_html,
        camp_html,
        resp_html,
        ("<p class='note'>Models: S. Chowdhury, <i>Effect of Shaft Vibration on the Dynamics of Gear and Belt Drives</i>, "
        "Ohio State University, 2010; method and formulations in docs/theory.md of drivedyn.</p>"),
        "</body></html>",
    ]
    path = out / REPORT_FILE
    from .guards import write_atomically

    write_atomically(path, lambda tmp: Path(tmp).write_text("\n".join(page), encoding="utf-8"))  # never a torn page
    return ReportSummary(path, modes.frequencies_hz, worst, crit, unstable, what, camp_rpm)


# ------------------------------------------------------------------------------------------------
# command line
# ------------------------------------------------------------------------------------------------
@click.command("report")
@system_options(speed=True)
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="Folder for report.html and modes.csv.")
@click.option("--count", type=click.IntRange(min=2), default=12, show_default=True, help="Modes in the tables (mode 1 = rigid-body rotation).")
@click.option("--shapes", type=click.IntRange(0, 8), default=4, show_default=True, help="Elastic modes whose shapes are drawn.")
@click.option("--damping", type=float, default=0.02, show_default=True, help="Modal damping ratio of the frequency response.")
@click.option("--campbell-rpm", "campbell_rpm", default=None, metavar="START:STOP:N",
              help="Shaft-1 speeds of the Campbell diagram in rpm (default: 0 to twice the speed, or past the shown modes).")
@click.option("--teeth", type=click.IntRange(min=1), default=None, help="Teeth N1 of gear 1: mesh-order line in the Campbell diagram.")  # fmt: skip
def report_command(setup: Setup, out_dir: str, count: int, shapes: int, damping: float, campbell_rpm: str | None, teeth: int | None) -> None:
    """Write DIR/report.html: a self-contained design-review page for SYSTEM.

    Inputs with units, dimensionless groups, convergence check, modes with energies, mode shapes,
    Campbell diagram and frequency response (STE for gears, a 1 N force on shaft 1 for belts).
    """
    from .guards import check_output_dir

    check_output_dir("--out", out_dir)
    params = click.get_current_context().params
    speeds = None
    if campbell_rpm is not None:
        rpm = np.asarray(parse_range(campbell_rpm, "--campbell-rpm"))
        if rpm.size < 2 or np.any(np.diff(rpm) <= 0):
            raise InputError("--campbell-rpm", campbell_rpm, "START:STOP:N with N >= 2 and STOP > START (increasing speeds)")
        speeds = setup.scales.speed_dimensionless(rpm * 2 * math.pi / 60)
        from .guards import check_speeds

        check_speeds(rpm, "--campbell-rpm", setup.scales.speed_rad_s(1.0) * 60 / (2 * math.pi), in_rpm=True)
    if not (math.isfinite(damping) and 0 < damping < 1):
        raise InputError("--damping", damping, "a damping ratio within (0, 1)")
    res = write_report(setup, out_dir, system_arg=params["system"], sets=params["sets"], count=count, shapes=shapes,
                       damping=damping, campbell_speeds=speeds, teeth=teeth if teeth is not None else setup.teeth)  # fmt: skip
    el = res.frequencies_hz[res.frequencies_hz > 0]
    click.echo(f"{setup.label}: report written to {res.path}")
    click.echo(f"  lowest elastic frequencies (Hz): {', '.join(f'{f:.5g}' for f in el[:5])}")
    lo, hi = res.campbell_range_rpm
    click.echo(f"  critical speeds (rpm, Campbell range {lo:.5g} … {hi:.5g}): " + (", ".join(f"{c:.5g}" for c in sorted(res.critical_speeds_rpm)) or "none"))
    if not math.isnan(res.convergence):
        click.echo(f"  convergence: largest relative change {res.convergence:.1e} with a larger basis")
