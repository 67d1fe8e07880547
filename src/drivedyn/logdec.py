"""Log-decrement map (``drivedyn logdec``): damped modes against speed, first unstable speed.

The rotordynamic stability of a spinning drive (cross-coupled bearings, internal shaft damping):
the damped roots of :meth:`drivedyn.Drive.modes` at each speed, solved by the Campbell solver (one
Ritz subspace for all speeds, each eigenpair checked by its backward error on the full matrices,
a speed that fails solved in full), the lowest ``count`` elastic modes listed by frequency.  The first unstable speed is where the smallest log
decrement first crosses zero, interpolated linearly between the two speeds that bracket it.
(Not to be confused with ``drivedyn stability``, the parametric — Floquet — stability under a
time-varying mesh stiffness, :mod:`drivedyn.parametric`.)  API 617 asks for a log decrement of
at least 0.1 of every mode within the operating range (the level-I screening); the verdict the
table prints is computed from that number.  With an operating speed (or range) the check is made
there: the least log decrement of the modes at both ends of the range and at every speed of the
map inside it (the ends solved on their own when they are not speeds of the map).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InputError

__all__ = ["API617_MIN_LOG_DEC", "LogDecMap", "logdec_map"]

#: API 617 (level I screening): required log decrement of every mode in the operating range
API617_MIN_LOG_DEC = 0.1


@dataclass
class LogDecMap:
    system: str
    speeds_rpm: np.ndarray
    frequencies_hz: np.ndarray  # (speeds, modes), damped
    log_decrements: np.ndarray  # (speeds, modes)
    whirl: np.ndarray  # (speeds, modes) "forward" / "backward" / "" (not spinning)
    first_mode: int = 1  # number of the first mode listed, as Drive.modes numbers it (after rigid-body modes)
    operating_rpm: tuple[float, float] | None = None
    api617: dict | None = None  # the API 617 check at the operating speed (see logdec_map)

    @property
    def first_unstable_rpm(self) -> float | None:
        """Speed (rpm) where the least stable mode's log decrement first reaches zero (None: stable throughout)."""
        least = self.log_decrements.min(axis=1)
        bad = np.flatnonzero(least < 0)
        if not bad.size:
            return None
        k = int(bad[0])
        if k == 0:
            return float(self.speeds_rpm[0])
        a, b = least[k - 1], least[k]
        return float(self.speeds_rpm[k - 1] + (self.speeds_rpm[k] - self.speeds_rpm[k - 1]) * a / (a - b))

    def to_dict(self) -> dict:
        """The JSON of ``drivedyn logdec --json`` (speeds in rpm, frequencies in Hz; modes 1-based)."""

        def finite(a):  # a root without frequency (overdamped) has an infinite log decrement: null
            return [float(x) if math.isfinite(x) else None for x in a]

        modes = [{"mode": self.first_mode + k, "frequency_hz": self.frequencies_hz[:, k].tolist(), "log_decrement": finite(self.log_decrements[:, k]),
                  "whirl": self.whirl[:, k].tolist()} for k in range(self.log_decrements.shape[1])]  # fmt: skip
        out = {"system": self.system, "speeds_rpm": self.speeds_rpm.tolist(), "modes": modes,
               "first_unstable_rpm": self.first_unstable_rpm, "min_log_decrement": float(self.log_decrements.min())}  # fmt: skip
        if self.operating_rpm is not None:
            out["operating_speed_rpm"] = list(self.operating_rpm)
            out["api617"] = self.api617
        return out

    def table(self) -> str:
        """Least log decrement per speed, its mode, and the first unstable speed."""
        n = self.log_decrements.shape[1]
        lines = [f"Log decrements of {self.system!r}: elastic modes {self.first_mode}-{self.first_mode + n - 1} (numbered as by `drivedyn modes`)",
                 f"{'rpm':>10} {'min log dec':>12} {'mode':>5} {'f_d (Hz)':>10} {'whirl':>9}  API 617 (>= {API617_MIN_LOG_DEC:g})"]  # fmt: skip
        for j, rpm in enumerate(self.speeds_rpm):
            k = int(np.argmin(self.log_decrements[j]))
            d = self.log_decrements[j, k]
            lines.append(f"{rpm:>10.6g} {d:>12.4g} {self.first_mode + k:>5} {self.frequencies_hz[j, k]:>10.5g} {self.whirl[j, k] or '-':>9}  "
                         + ("pass" if d >= API617_MIN_LOG_DEC else "FAIL"))  # fmt: skip
        first = self.first_unstable_rpm
        lines.append(
            "stable at every speed" if first is None else f"first unstable speed: {first:.6g} rpm (log decrement crosses 0)"
        )
        if self.api617 is not None:
            a, (lo, hi) = self.api617, self.operating_rpm
            where = f"{lo:.6g} rpm" if lo == hi else f"{lo:.6g} … {hi:.6g} rpm"
            lines.append(f"API 617 level I at the operating speed {where}: least log decrement {a['min_log_decrement']:.4g} "
                         f"(mode {a['mode']}, {a['whirl'] or 'no'} whirl, at {a['speed_rpm']:.6g} rpm) >= {a['required']:g}: "
                         + ("pass" if a["pass"] else "FAIL"))  # fmt: skip
        return "\n".join(lines)

    def plot(self, target) -> None:
        """Log decrement of every mode against speed, the zero line and the API 617 level."""
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        fig, (ax_f, ax_d) = plt.subplots(2, 1, figsize=(9, 6.4), sharex=True, layout="constrained")
        for k in range(self.log_decrements.shape[1]):
            (line,) = ax_f.plot(self.speeds_rpm, self.frequencies_hz[:, k], lw=1.2, label=f"mode {self.first_mode + k}")
            ax_d.plot(self.speeds_rpm, self.log_decrements[:, k], lw=1.2, color=line.get_color())
        ax_d.axhline(0.0, color="k", lw=0.8)
        ax_d.axhline(API617_MIN_LOG_DEC, color="tab:red", lw=0.8, ls="--", label=f"API 617 minimum {API617_MIN_LOG_DEC:g}")
        if self.operating_rpm is not None:
            lo, hi = self.operating_rpm
            for ax in (ax_f, ax_d):  # the operating range, where API 617 is checked
                ax.axvspan(lo, hi, color="0.85", zorder=0, lw=0.8, ec="0.6", label="operating speed" if ax is ax_d else None)
        first = self.first_unstable_rpm
        if first is not None:
            ax_d.axvline(first, color="tab:red", lw=0.8, ls=":", label=f"first unstable {first:.0f} rpm")
        ax_f.set_ylabel("damped frequency (Hz)")
        ax_d.set_ylabel("logarithmic decrement (-)")
        ax_d.set_xlabel("speed of shaft 1 (rpm)")
        ax_f.set_title(f"{self.system}: damped modes and log decrements")
        ax_f.legend(fontsize=8, ncol=4, loc="upper left")
        ax_d.legend(fontsize=8, loc="best")
        fig.savefig(target, dpi=120)
        plt.close(fig)


def logdec_map(
    drive, speeds_rpm: Sequence[float] | np.ndarray, count: int = 8, operating_rpm: float | tuple[float, float] | None = None
) -> LogDecMap:
    """Damped frequencies and log decrements of the lowest ``count`` elastic modes at each speed of shaft 1 (rpm).

    ``operating_rpm``: the operating speed or range (MIN, MAX) of shaft 1, where the API 617 level-I
    check (least log decrement >= 0.1) is made: :attr:`LogDecMap.api617` holds the least log decrement
    there, its mode, whirl and speed, the required value and the verdict.
    """
    sp = np.asarray(speeds_rpm, dtype=float)
    if sp.ndim != 1 or sp.size == 0 or not np.all(np.isfinite(sp)) or np.any(sp < 0):
        raise InputError("speeds", speeds_rpm, "a non-empty list of finite speeds >= 0 rpm")
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or not 1 <= count <= drive.dof:
        raise InputError("modes", count, f"an integer within 1..{drive.dof}")
    if operating_rpm is not None:
        lo, hi = (float(operating_rpm),) * 2 if np.isscalar(operating_rpm) else (float(v) for v in operating_rpm)
        if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
            raise InputError("operating speed", operating_rpm, "one speed > 0 rpm or a range (MIN, MAX) with 0 < MIN <= MAX")
        operating_rpm = (lo, hi)
    r = drive.red.rigid_count

    from .study.batch import SpinSolver
    from .whirl import whirl_labels

    # the Campbell solver: one Ritz subspace for every speed, each eigenpair checked by its backward
    # error on the full matrices (a speed that fails is solved in full): the roots of Drive.modes
    solver = SpinSolver(drive, int(count), 1e-8, exact=False)

    def solve(rpms):
        speeds = np.array([drive.speed_of(rpm=float(x)) for x in rpms])  # (as Drive.modes converts rpm)
        n = (len(rpms), int(count))
        if not speeds.size:
            return np.zeros(n), np.zeros(n), np.zeros(n, dtype=object)
        if drive.disc.spans:  # a moving-string span diverges where its belt speed reaches its wave speed
            from .moving_belt import check_subcritical

            for x in speeds:
                check_subcritical(drive, float(x))
        chunks = [solver(speeds[a : a + 64]) for a in range(0, speeds.size, 64)]
        lam = np.concatenate([c.lam for c in chunks])
        drive.check_accuracy(float(speeds.max()), lowest=lam[int(np.argmax(speeds))])
        whirl = np.full(lam.shape, "", dtype=object)
        if (drive.spinning or drive.Kq is not None) and drive.formulation == "inertial":  # (a fixed-frame notion, as Drive.modes)
            orbits, scale = np.concatenate([c.orbits for c in chunks]), np.concatenate([c.scale for c in chunks])
            moving = speeds > 0
            if moving.any():
                whirl[moving] = np.array(whirl_labels(orbits[moving], drive.system.speed_ratios(), scale[moving]), dtype=object)
            whirl[np.equal(whirl, None)] = ""
        w = np.abs(lam.imag)
        with np.errstate(divide="ignore", invalid="ignore"):  # as EigenvalueView.log_decrements: ±inf without frequency
            d = np.where(w > 0, -2 * np.pi * lam.real / np.where(w > 0, w, 1.0), np.where(lam.real == 0, 0.0, -np.sign(lam.real) * np.inf))
        return np.asarray(drive.scales.frequency_hz(w)), d, whirl

    f, d, w = solve(sp)
    api = None
    if operating_rpm is not None:
        lo, hi = operating_rpm
        inside = (sp >= lo) & (sp <= hi)
        ends = [v for v in dict.fromkeys((lo, hi)) if not np.any(sp == v)]  # the ends, unless the map has them
        _, de, we = solve(ends)
        at = np.concatenate([sp[inside], ends])
        dd, ww = np.concatenate([d[inside], de]), np.concatenate([w[inside], we])
        j, k = np.unravel_index(int(np.argmin(dd)), dd.shape)
        least = float(dd[j, k])
        api = {"min_log_decrement": least, "speed_rpm": float(at[j]), "mode": int(r + 1 + k), "whirl": ww[j, k] or None,
               "required": API617_MIN_LOG_DEC, "pass": bool(least >= API617_MIN_LOG_DEC)}  # fmt: skip
    return LogDecMap(drive.system.name, sp, f, d, w, r + 1, operating_rpm, api)


def make_command():
    """The ``drivedyn logdec`` click command (built on first use, see cli.LAZY_COMMANDS)."""
    import click

    from .cli import _check_plot_path, echo_result, system_options

    @click.command("logdec")
    @system_options(speed=False)
    @click.option(
        "--speeds", "speeds_text", required=True, metavar="START:STOP:N UNIT", help="Speeds of shaft 1, e.g. '0:12000:61 rpm'."
    )
    @click.option(
        "--modes", "count", type=click.IntRange(min=1), default=8, show_default=True, help="Lowest elastic modes followed."
    )
    @click.option("--json", "as_json", is_flag=True, help="Print one JSON object (speeds in rpm, frequencies in Hz).")
    @click.option("--operating-speed", "operating_text", default=None, metavar="SPEED[,MAX] UNIT",
                  help="Operating speed (or range) of shaft 1 where the API 617 level-I log decrement is checked, e.g. '3000,3600 rpm'.")  # fmt: skip
    @click.option(
        "--plot", default=None, metavar="FILE", help="Damped frequencies and log decrements over speed (.png/.pdf/.svg)."
    )
    def logdec_command(setup, speeds_text, count, as_json, operating_text, plot):
        """Log decrements of SYSTEM's damped modes over speed and the first unstable speed
        (rotordynamic stability: cross-coupled bearings, internal damping)."""
        from .unbalance import parse_operating_rpm, parse_speeds_rpm

        _check_plot_path(plot)
        sp, operating = parse_speeds_rpm(speeds_text), parse_operating_rpm(operating_text)
        echo_result(logdec_map(setup.drive(), sp, count, operating), as_json, plot)

    return logdec_command
