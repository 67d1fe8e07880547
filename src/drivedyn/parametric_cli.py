"""``drivedyn stability``: the command of :mod:`drivedyn.parametric`, kept apart so that ``drivedyn --help``
imports no numerics."""

from __future__ import annotations

import math

from .errors import InputError


def wave_options(f):
    """--contact-ratio, --smoothing, --stiffness-table: a mesh-stiffness waveform (one spelling for every command)."""
    import click

    for opt in reversed([
        click.option("--contact-ratio", "contact_ratio", type=float, default=None, metavar="EPS_ALPHA",
                     help="Single/double tooth contact wave of a spur pair (1 < εα < 2), mean = the mesh stiffness (ISO 6336-1 cγ)."),
        click.option("--smoothing", type=float, default=0.0, show_default=True, metavar="FRACTION",
                     help="With --contact-ratio: each step a linear ramp over this fraction of the mesh cycle (0: rectangular)."),
        click.option("--stiffness-table", "table_path", default=None, metavar="FILE",
                     help="Mesh stiffness at equally spaced phases over one mesh period, one number per line (any unit; normalised by the mean)."),
    ]):  # fmt: skip
        f = opt(f)
    return f


def make_wave(contact_ratio, smoothing, table_path, orders: int = 40):
    """The MeshWave of the --contact-ratio/--smoothing/--stiffness-table options (None: none given)."""
    import numpy as np

    from .mesh_response import MeshWave

    if contact_ratio is not None and table_path is not None:
        raise InputError("--stiffness-table", table_path, "given without --contact-ratio (one stiffness wave)")
    if smoothing and contact_ratio is None:
        raise InputError("--smoothing", smoothing, "given with --contact-ratio")
    if contact_ratio is not None:
        if not (math.isfinite(contact_ratio) and 1 < contact_ratio < 2):
            raise InputError("--contact-ratio", contact_ratio, "within (1, 2) (single and double tooth contact)")
        top = min(contact_ratio - 1, 2 - contact_ratio)
        if not (math.isfinite(smoothing) and 0 <= smoothing <= top):
            raise InputError("--smoothing", smoothing, f"within [0, {top:.4g}] (shorter than either contact zone)")
        return MeshWave.contact_ratio(contact_ratio, smoothing=smoothing, orders=orders)
    if table_path is not None:
        try:
            samples = np.loadtxt(table_path, ndmin=1, dtype=float)
        except (OSError, ValueError) as exc:
            raise InputError("--stiffness-table", table_path, f"a readable file of numbers, one per line ({type(exc).__name__})") from None
        if samples.ndim != 1 or samples.size < 3 or not np.all(np.isfinite(samples)) or not np.all(samples > 0):
            raise InputError("--stiffness-table", table_path, "at least 3 finite stiffness values > 0, one per line")
        return MeshWave.table(samples)
    return None


def make_command():
    """The ``drivedyn stability`` click command (built on first use, see cli.LAZY_COMMANDS)."""
    import click

    from .cli import _check_plot_path, echo_json, parse_range, system_options

    @click.command("stability")
    @system_options(speed=False)
    @click.option(
        "--teeth",
        type=click.IntRange(min=1),
        required=True,
        help="Teeth of the shaft-1 gear: mesh frequency = teeth × shaft-1 speed.",
    )
    @click.option("--speeds", "speed_text", required=True, metavar="START:STOP:N [UNIT]",
                  help="Shaft-1 speeds (> 0): '1000:12000:111 rpm' (or rad/s); bare numbers are the dimensionless Ω.")  # fmt: skip
    @click.option("--variation", "variation_text", required=True, metavar="LIST|START:STOP:N",
                  help="Mesh-stiffness variation ε, km(t) = km·(1 + ε·cos(2π·f_mesh·t)): '0,0.1,0.3' or '0:0.4:21'.")  # fmt: skip
    @click.option(
        "--damping", type=float, required=True, metavar="ZETA", help="Modal damping ratio of every kept mode, e.g. 0.02."
    )
    @click.option(
        "--mesh", "mesh_name", default=None, metavar="NAME", help="The gear mesh whose stiffness varies (default: the only one)."
    )
    @click.option("--modes", "count", type=click.IntRange(min=1), default=12, show_default=True,
                  help="Undamped modes at rest kept in the reduced time-periodic system.")  # fmt: skip
    @wave_options
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
    @click.option("--plot", default=None, metavar="FILE", help="Write the Ince–Strutt-type chart (.png/.pdf/.svg).")
    def stability(setup, teeth, speed_text, variation_text, damping, mesh_name, count, contact_ratio, smoothing, table_path, as_json, plot):
        """Parametric stability of SYSTEM under a time-varying mesh stiffness (Floquet multipliers)."""
        import numpy as np

        from .parametric import mesh_stability
        from .units import parse_values

        values, si = parse_values(speed_text, "speed", "--speeds")
        speeds = setup.scales.speed_dimensionless(np.asarray(values)) if si else np.asarray(values)
        if not np.all(speeds > 0):
            raise InputError("--speeds", speed_text, "speeds > 0 (the mesh period is 1/(teeth·speed))")
        from .guards import check_speeds

        per = setup.scales.speed_rad_s(1.0) * 60 / (2 * math.pi)  # rpm per unit Ω: the speeds shown in rpm
        check_speeds(speeds * per, "--speeds", per, in_rpm=True)
        eps = np.asarray(parse_range(variation_text, "--variation", 0.0), float)
        wave = make_wave(contact_ratio, smoothing, table_path)
        if wave is None and not np.all(eps < 1):
            raise InputError("--variation", variation_text, "values within [0, 1) (km·(1 ± ε) stays positive)")
        if not (math.isfinite(damping) and 0 <= damping < 1):
            raise InputError("--damping", damping, "a damping ratio within [0, 1)")
        _check_plot_path(plot)
        chart = mesh_stability(setup.drive(), teeth, speeds, eps, damping, mesh=mesh_name, modes=count, wave=wave)
        if plot:
            wave_line = f"\nkm = k̄·(1 + ε·(w(θ) − 1)), w: {wave.label}" if wave is not None else ""
            chart.plot(plot, f"{setup.label}: parametric stability, {teeth} teeth, damping ratio {damping:g}{wave_line}")
        if as_json:
            echo_json({"system": setup.label, **chart.to_dict()})
            return
        head = "eps \\ rpm " + " ".join(f"{r:>9.5g}" for r in chart.speeds_rpm)
        click.echo(f"{setup.label}: largest Floquet multiplier |μ| (> 1: unstable), {teeth} teeth, damping ratio {damping:g}, "
                   f"{chart.frequencies_hz.size} modes")  # fmt: skip
        click.echo(head)
        for e, row in zip(chart.variation, chart.max_multiplier):
            click.echo(f"{e:<9.4g} " + " ".join(f"{m:>9.6f}" for m in row))
        if wave is not None:
            click.echo(f"km = k̄·(1 + ε·(w(θ) − 1)), w: {wave.label}")
        for u in chart.unstable_solutions:  # which modes take part in the most unstable solution of each ε
            modes = ", ".join(f"mode {n} {f:.0%}" for n, f in sorted(u["mode_energy_fraction"].items(), key=lambda kv: -kv[1])[:3])
            parts = ", ".join(f"{c} {f:.0%}" for c, f in list(u["strain_energy_fraction"].items())[:3])
            click.echo(f"eps {u['variation']:g}: most unstable at {u['speed_rpm']:.5g} rpm (|μ| {u['max_multiplier']:.6f}): {modes}; strain energy {parts}")
        if plot:
            click.echo(f"figure written to {plot}")

    return stability


def make_mesh_response_command():
    """The ``drivedyn mesh-response`` click command (built on first use, see cli.LAZY_COMMANDS)."""
    import click

    from .cli import _check_plot_path, echo_json, parse_range, system_options

    @click.command("mesh-response")
    @system_options(speed=False)
    @click.option("--teeth", type=click.IntRange(min=1), required=True, help="Teeth of the shaft-1 gear: mesh frequency = teeth × shaft-1 speed.")
    @click.option("--speeds", "speed_text", required=True, metavar="START:STOP:N [UNIT]",
                  help="Shaft-1 speeds (> 0): '1000:12000:111 rpm' (or rad/s); bare numbers are the dimensionless Ω.")
    @click.option("--harmonics", type=click.IntRange(min=1, max=2000), default=16, show_default=True,
                  help="Harmonics H of the mesh frequency kept in the harmonic balance (convergence: H/2 vs H is reported).")
    @click.option("--variation", type=float, default=None, metavar="EPS",
                  help="Mesh-stiffness variation ε: km(t) = km·(1 + ε·cos(2π·f_mesh·t)).")
    @wave_options
    @click.option("--ste", "ste_text", default=None, metavar="LIST [UNIT]",
                  help="Static transmission error amplitudes at mesh orders 1, 2, …: '1 um' or '1,0.3 um'; bare numbers in units of L1.")
    @click.option("--ste-phases", "ste_phase_text", default=None, metavar="LIST",
                  help="Phases (deg) of the --ste harmonics, one per amplitude (default 0).")
    @click.option("--load", "load_text", default="0 N", show_default=True, metavar="FORCE",
                  help="Static mesh force along the tooth normal, e.g. '2 kN' (gives K_v and contact loss).")
    @click.option("--damping", type=float, default=0.02, show_default=True, metavar="ZETA", help="Modal damping ratio of every mode.")
    @click.option("--mesh", "mesh_name", default=None, metavar="NAME", help="The gear mesh whose stiffness varies (default: the only one).")
    @click.option("--modes", "count", type=click.IntRange(min=1), default=None, help="Undamped modes at rest kept (default: all of the basis).")
    @click.option("--backlash", "backlash_text", default=None, metavar="LENGTH",
                  help="Also integrate the mesh with this backlash in time, sweeping up and down (contact loss, jumps), e.g. '50 um'.")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
    @click.option("--plot", default=None, metavar="FILE", help="Write the order map with DTE and K_v over rpm (.png/.pdf/.svg).")
    def mesh_response_command(setup, teeth, speed_text, harmonics, variation, contact_ratio, smoothing, table_path, ste_text,
                              ste_phase_text, load_text, damping, mesh_name, count, backlash_text, as_json, plot):
        """Steady-state mesh response of SYSTEM under a time-varying mesh stiffness (harmonic balance)."""
        import numpy as np

        from .mesh_response import MeshWave, mesh_response
        from .units import parse_values, to_si

        sc = setup.scales
        values, si = parse_values(speed_text, "speed", "--speeds")
        speeds = sc.speed_dimensionless(np.asarray(values)) if si else np.asarray(values)
        if not np.all(speeds > 0):
            raise InputError("--speeds", speed_text, "speeds > 0 (the mesh period is 1/(teeth·speed))")
        if variation is not None and (contact_ratio is not None or table_path is not None):
            other = "--contact-ratio" if contact_ratio is not None else "--stiffness-table"
            raise InputError(other, contact_ratio if contact_ratio is not None else table_path, "given without --variation (one stiffness wave)")
        if not (math.isfinite(damping) and 0 <= damping < 1):
            raise InputError("--damping", damping, "a damping ratio within [0, 1)")
        if variation is not None:
            if not (math.isfinite(variation) and 0 <= variation < 1):
                raise InputError("--variation", variation, "a value within [0, 1) (km·(1 ± ε) stays positive)")
            wave = MeshWave.cosine(variation)
        else:
            wave = make_wave(contact_ratio, smoothing, table_path, orders=min(max(40, 2 * harmonics), 1000)) or MeshWave()
        ste = np.zeros(0, complex)
        if ste_text is not None:
            amps, si = parse_values(ste_text, "length", "--ste", minimum=0.0)
            amps = np.asarray(amps) if si else np.asarray(amps) * sc.length
            phases = np.zeros_like(amps)
            if ste_phase_text is not None:
                phases = np.asarray(parse_range(ste_phase_text, "--ste-phases", None), float)
                if phases.size != amps.size:
                    raise InputError("--ste-phases", ste_phase_text, f"one phase per --ste amplitude ({amps.size})")
            ste = amps * np.exp(1j * np.radians(phases))
        elif ste_phase_text is not None:
            raise InputError("--ste-phases", ste_phase_text, "given with --ste")
        load, si = to_si(load_text, "force", "--load")
        load = load if si else load * sc.force
        if not load >= 0:
            raise InputError("--load", load_text, "a static mesh force >= 0")
        backlash = None
        if backlash_text is not None:
            backlash, si = to_si(backlash_text, "length", "--backlash")
            backlash = backlash if si else backlash * sc.length
            if not backlash > 0:
                raise InputError("--backlash", backlash_text, "a backlash > 0")
            if not load > 0:
                raise InputError("--load", load_text, "a static mesh force > 0 with --backlash (the load holds the teeth in contact)")
        _check_plot_path(plot)
        res_drive = setup.drive()
        res = mesh_response(res_drive, teeth, speeds, wave=wave, ste_m=ste, load_N=load, damping=damping, harmonics=harmonics,
                            mesh=mesh_name, modes=count)  # fmt: skip
        if plot:
            res.plot(plot, f"{setup.label}: dynamic mesh response, {teeth} teeth\nstiffness: {wave.label}; load {load:g} N; damping ratio {damping:g}")
        sweep = None
        if backlash is not None:
            from .contact import contact_sweep

            sweep = contact_sweep(res_drive, teeth, speeds, wave=wave, ste_m=ste, load_N=load, backlash_m=backlash, damping=damping,
                                  modes=count or 8, mesh=mesh_name, linear_check=False)  # fmt: skip
            sweep.linear_contact_loss = res.contact_loss
        if as_json:
            echo_json({"system": setup.label, **res.to_dict(), **({"contact": sweep.to_dict()} if sweep else {})})
            return
        click.echo(f"{setup.label}: harmonic balance, {harmonics} harmonics, stiffness {wave.label}, load {load:g} N, "
                   f"damping ratio {damping:g}, {res.modes_kept} modes")  # fmt: skip
        click.echo("F1..F3: dynamic mesh force at mesh orders 1-3; K_v = max force / load; contact LOST: the linear answer "
                   "predicts a negative mesh force (the teeth separate); conv: change of the force harmonics from H/2 to H")  # fmt: skip
        click.echo(res.table())
        if sweep is not None:
            click.echo(f"time integration with backlash {backlash * 1e6:g} um ({count or 8} modes), sweeping up then down; "
                       "sep: share of the cycle with the teeth apart; imp: back-flank impacts over 10 periods")  # fmt: skip
            click.echo(f"{'rpm':>9} {'DTE p-p up um':>14} {'sep up':>7} {'imp up':>7} {'DTE p-p down um':>16} {'sep down':>9} {'imp down':>9}")
            up, dn = sweep.dte_pp_m("up"), sweep.dte_pp_m("down")
            for j, rpm in enumerate(sweep.speeds_rpm):
                a, b = sweep.up[j], sweep.down[j]
                click.echo(f"{rpm:>9.5g} {up[j] * 1e6:>14.4g} {a.separated_fraction + a.back_fraction:>7.0%} {a.impacts:>7d} "
                           f"{dn[j] * 1e6:>16.4g} {b.separated_fraction + b.back_fraction:>9.0%} {b.impacts:>9d}")  # fmt: skip
            jumps = sweep.jumps()
            click.echo("up and down differ (jump, two answers) at: " + (", ".join(f"{r:.5g}" for r in jumps) + " rpm" if jumps.size else "no speed"))
        if plot:
            click.echo(f"figure written to {plot}")

    return mesh_response_command
