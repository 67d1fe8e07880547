"""``drivedyn stability``: the command of :mod:`drivedyn.parametric`, kept apart so that ``drivedyn --help``
imports no numerics."""

from __future__ import annotations

import math

from .errors import InputError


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
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
    @click.option("--plot", default=None, metavar="FILE", help="Write the Ince–Strutt-type chart (.png/.pdf/.svg).")
    def stability(setup, teeth, speed_text, variation_text, damping, mesh_name, count, as_json, plot):
        """Parametric stability of SYSTEM under a time-varying mesh stiffness (Floquet multipliers)."""
        import numpy as np

        from .parametric import mesh_stability
        from .units import parse_values

        values, si = parse_values(speed_text, "speed", "--speeds")
        speeds = setup.scales.speed_dimensionless(np.asarray(values)) if si else np.asarray(values)
        if not np.all(speeds > 0):
            raise InputError("--speeds", speed_text, "speeds > 0 (the mesh period is 1/(teeth·speed))")
        eps = np.asarray(parse_range(variation_text, "--variation", 0.0), float)
        if not np.all(eps < 1):
            raise InputError("--variation", variation_text, "values within [0, 1) (km·(1 ± ε) stays positive)")
        if not (math.isfinite(damping) and 0 <= damping < 1):
            raise InputError("--damping", damping, "a damping ratio within [0, 1)")
        _check_plot_path(plot)
        chart = mesh_stability(setup.drive(), teeth, speeds, eps, damping, mesh=mesh_name, modes=count)
        if plot:
            chart.plot(plot, f"{setup.label}: parametric stability, {teeth} teeth, damping ratio {damping:g}")
        if as_json:
            echo_json({"system": setup.label, **chart.to_dict()})
            return
        head = "eps \\ rpm " + " ".join(f"{r:>9.5g}" for r in chart.speeds_rpm)
        click.echo(f"{setup.label}: largest Floquet multiplier |μ| (> 1: unstable), {teeth} teeth, damping ratio {damping:g}, "
                   f"{chart.frequencies_hz.size} modes")  # fmt: skip
        click.echo(head)
        for e, row in zip(chart.variation, chart.max_multiplier):
            click.echo(f"{e:<9.4g} " + " ".join(f"{m:>9.6f}" for m in row))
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
    @click.option("--contact-ratio", "contact_ratio", type=float, default=None, metavar="EPS_ALPHA",
                  help="Single/double tooth contact wave of a spur pair (1 < εα < 2), mean = the mesh stiffness (ISO 6336-1 cγ).")
    @click.option("--smoothing", type=float, default=0.0, show_default=True, metavar="FRACTION",
                  help="With --contact-ratio: each step a linear ramp over this fraction of the mesh cycle (0: rectangular).")
    @click.option("--stiffness-table", "table_path", default=None, metavar="FILE",
                  help="Mesh stiffness at equally spaced phases over one mesh period, one number per line (any unit; normalised by the mean).")
    @click.option("--ste", "ste_text", default=None, metavar="LIST [UNIT]",
                  help="Static transmission error amplitudes at mesh orders 1, 2, …: '1 um' or '1,0.3 um'; bare numbers in units of L1.")
    @click.option("--ste-phases", "ste_phase_text", default=None, metavar="LIST",
                  help="Phases (deg) of the --ste harmonics, one per amplitude (default 0).")
    @click.option("--load", "load_text", default="0 N", show_default=True, metavar="FORCE",
                  help="Static mesh force along the tooth normal, e.g. '2 kN' (gives K_v and contact loss).")
    @click.option("--damping", type=float, default=0.02, show_default=True, metavar="ZETA", help="Modal damping ratio of every mode.")
    @click.option("--mesh", "mesh_name", default=None, metavar="NAME", help="The gear mesh whose stiffness varies (default: the only one).")
    @click.option("--modes", "count", type=click.IntRange(min=1), default=None, help="Undamped modes at rest kept (default: all of the basis).")
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of a table.")
    @click.option("--plot", default=None, metavar="FILE", help="Write the order map with DTE and K_v over rpm (.png/.pdf/.svg).")
    def mesh_response_command(setup, teeth, speed_text, harmonics, variation, contact_ratio, smoothing, table_path, ste_text,
                              ste_phase_text, load_text, damping, mesh_name, count, as_json, plot):
        """Steady-state mesh response of SYSTEM under a time-varying mesh stiffness (harmonic balance)."""
        import numpy as np

        from .mesh_response import MeshWave, mesh_response
        from .units import parse_values, to_si

        sc = setup.scales
        values, si = parse_values(speed_text, "speed", "--speeds")
        speeds = sc.speed_dimensionless(np.asarray(values)) if si else np.asarray(values)
        if not np.all(speeds > 0):
            raise InputError("--speeds", speed_text, "speeds > 0 (the mesh period is 1/(teeth·speed))")
        given = [n for n, v in (("--variation", variation), ("--contact-ratio", contact_ratio), ("--stiffness-table", table_path)) if v is not None]
        if len(given) > 1:
            raise InputError(given[1], {"--contact-ratio": contact_ratio, "--stiffness-table": table_path}[given[1]], f"given without {given[0]} (one stiffness wave)")
        if smoothing and contact_ratio is None:
            raise InputError("--smoothing", smoothing, "given with --contact-ratio")
        if not (math.isfinite(damping) and 0 <= damping < 1):
            raise InputError("--damping", damping, "a damping ratio within [0, 1)")
        if variation is not None:
            if not (math.isfinite(variation) and 0 <= variation < 1):
                raise InputError("--variation", variation, "a value within [0, 1) (km·(1 ± ε) stays positive)")
            wave = MeshWave.cosine(variation)
        elif contact_ratio is not None:
            if not (math.isfinite(contact_ratio) and 1 < contact_ratio < 2):
                raise InputError("--contact-ratio", contact_ratio, "within (1, 2) (single and double tooth contact)")
            if not (math.isfinite(smoothing) and 0 <= smoothing <= min(contact_ratio - 1, 2 - contact_ratio)):
                raise InputError("--smoothing", smoothing, f"within [0, {min(contact_ratio - 1, 2 - contact_ratio):.4g}] (shorter than either contact zone)")
            wave = MeshWave.contact_ratio(contact_ratio, smoothing=smoothing, orders=max(40, 2 * harmonics))
        elif table_path is not None:
            try:
                samples = np.loadtxt(table_path, ndmin=1, dtype=float)
            except (OSError, ValueError) as exc:
                raise InputError("--stiffness-table", table_path, f"a readable file of numbers, one per line ({type(exc).__name__})") from None
            if samples.ndim != 1 or samples.size < 3 or not np.all(np.isfinite(samples)) or not np.all(samples > 0):
                raise InputError("--stiffness-table", table_path, "at least 3 finite stiffness values > 0, one per line")
            wave = MeshWave.table(samples)
        else:
            wave = MeshWave()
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
        _check_plot_path(plot)
        res = mesh_response(setup.drive(), teeth, speeds, wave=wave, ste_m=ste, load_N=load, damping=damping, harmonics=harmonics,
                            mesh=mesh_name, modes=count)  # fmt: skip
        if plot:
            res.plot(plot, f"{setup.label}: dynamic mesh response, {teeth} teeth\nstiffness: {wave.label}; load {load:g} N; damping ratio {damping:g}")
        if as_json:
            echo_json({"system": setup.label, **res.to_dict()})
            return
        click.echo(f"{setup.label}: harmonic balance, {harmonics} harmonics, stiffness {wave.label}, load {load:g} N, "
                   f"damping ratio {damping:g}, {res.modes_kept} modes")  # fmt: skip
        click.echo("F1..F3: dynamic mesh force at mesh orders 1-3; K_v = max force / load; contact LOST: the linear answer "
                   "predicts a negative mesh force (the teeth separate); conv: change of the force harmonics from H/2 to H")  # fmt: skip
        click.echo(res.table())
        if plot:
            click.echo(f"figure written to {plot}")

    return mesh_response_command
