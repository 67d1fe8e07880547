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
        from .guards import check_speeds

        per = setup.scales.speed_rad_s(1.0) * 60 / (2 * math.pi)  # rpm per unit Ω: the speeds shown in rpm
        check_speeds(speeds * per, "--speeds", per, in_rpm=True)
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
