"""One parser for every value a user types with a unit: CLI options, API arguments and system files.

``"1500 rpm"``, ``"0:6000:121 rpm"``, ``"100:2000:400 Hz"``, ``"1 um"``, ``"100 N"``, ``"20 N m"``
are read by :mod:`pint` (imported on first use).  A bare number is the dissertation's
dimensionless value (Ω, p, E0) wherever an option takes one; :func:`dimensionless` converts either
form with a drive's :class:`~drivedyn.scales.Scales`.

Frequencies and speeds need care with pint: it reads ``Hz`` as 1/s, the same as 1 rad/s, so a
frequency is converted to Hz from hertz-like units and to rad/s (then /2π) from angular ones
(rpm, rad/s); a *spin speed* in Hz is refused as ambiguous (rev/s or rad/s?), as in system files.
"""

from __future__ import annotations

import contextlib
import contextvars
import math
import re
import sys
from typing import Any

from .errors import InputError

__all__ = ["KINDS", "PLAUSIBLE", "dimensionless", "from_si", "parse_values", "refuse_bare", "registry", "strict_units", "to_si", "warn", "warn_implausible"]

#: kind -> (SI unit of the result, example shown in messages)
KINDS: dict[str, tuple[str, str]] = {
    "speed": ("rad/s", "'1500 rpm'"),
    "frequency": ("Hz", "'120 Hz'"),
    "length": ("m", "'1 um'"),
    "force": ("N", "'100 N'"),
    "torque": ("N*m", "'20 N m'"),
}

_UREG = None


def registry():
    """The unit registry, created on first use (importing pint costs ~0.3 s; plain numbers skip it)."""
    global _UREG
    if _UREG is None:
        import pint

        _UREG = pint.UnitRegistry()
    return _UREG


def _is_hertz(q) -> bool:
    return "hertz" in str(q.units)


def to_si(value: Any, kind: str, name: str) -> tuple[float, bool]:
    """``(value in SI, whether a unit was given)``; a bare number is returned as it is.

    ``kind`` is one of :data:`KINDS`; errors are :class:`InputError` naming ``name``.
    """
    _, example = KINDS[kind]
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise InputError(name, value, f"a number or a quantity string such as {example}")
    if isinstance(value, str):
        text = value.strip()
        try:
            value = float(text)
        except ValueError:
            return _quantity(text, kind, name), True
    x = float(value)
    if not math.isfinite(x):
        raise InputError(name, value, "a finite number")
    return x, False


def _quantity(text: str, kind: str, name: str) -> float:
    unit, example = KINDS[kind]
    ureg = registry()
    try:
        q = ureg.Quantity(text.replace("·", " "))
    except Exception:  # noqa: BLE001 -- pint raises several unrelated types for unparsable text
        raise InputError(name, text, f"a number or a quantity such as {example}") from None
    try:
        if kind == "speed":
            if _is_hertz(q):
                raise InputError(name, text, "a speed in rpm or rad/s (Hz is ambiguous for a spin speed)")
            x = float(q.to("rad/s").magnitude)
        elif kind == "frequency":
            x = float(q.to("Hz").magnitude) if _is_hertz(q) else float(q.to("rad/s").magnitude) / (2 * math.pi)
        else:
            x = float(q.to(unit).magnitude)
    except InputError:
        raise
    except Exception:  # noqa: BLE001 -- DimensionalityError and friends
        raise InputError(name, text, f"a {kind} with a unit such as {example}") from None
    if not math.isfinite(x):
        raise InputError(name, text, "a finite value")
    return x


def _split_unit(text: str) -> tuple[str, str]:
    """``"0:6000:121 rpm"`` -> ``("0:6000:121", "rpm")``; ``"1,2,3"`` -> ``("1,2,3", "")``.

    Blanks beside the separators are dropped first (``"50 ,700 Hz"`` is ``"50,700 Hz"``).
    """
    text = re.sub(r"\s*([,:])\s*", r"\1", text)
    head, _, tail = text.strip().partition(" ")
    if tail and any(c.isalpha() for c in tail) and not any(c.isalpha() and c not in "eE" for c in head):
        return head, tail.strip()
    return text.strip(), ""


def parse_values(text: str, kind: str, name: str, minimum: float | None = 0.0) -> tuple[list[float], bool]:
    """``START:STOP:N [unit]`` or a comma list ``a,b,c [unit]`` -> ``(values in SI, whether a unit was given)``.

    One unit after the numbers applies to all of them (``"0:6000:121 rpm"``); without one the
    values are returned as typed (dimensionless).  ``minimum`` applies to the values as typed.
    """
    from .cli import parse_range  # the START:STOP:N grammar and its checks live there

    if not isinstance(text, str):
        raise InputError(name, text, "START:STOP:N or a comma-separated list, optionally followed by a unit")
    numbers, unit = _split_unit(text)
    values = parse_range(numbers, name, minimum)
    if not unit:
        if is_strict():
            raise InputError(name, text, f"given with a unit (--strict-units), e.g. {KINDS[kind][1]}")
        return values, False
    try:  # the units here are linear (no offsets): one factor for all
        scale, _ = to_si(f"1 {unit}", kind, name)
    except InputError as error:  # name the user's text, not the probe "1 <unit>"
        raise InputError(name, text, error.rule) from None
    return [v * scale for v in values], True


def dimensionless(value: Any, kind: str, scales, name: str) -> float:
    """A value for the model: a bare number as it is (dimensionless), a quantity converted by ``scales``."""
    x, si = to_si(value, kind, name)
    return from_si(x, kind, scales) if si else x


def from_si(x, kind: str, scales):
    """SI value(s) of ``kind`` -> the dissertation's dimensionless value(s) for ``scales``."""
    factor = {"speed": 1 / scales.time, "frequency": 1 / (2 * math.pi * scales.time), "length": scales.length,
              "force": scales.force, "torque": scales.rotational_stiffness}[kind]  # fmt: skip
    return x / factor if isinstance(x, float) else [v / factor for v in x]


# ------------------------------------------------------------------------------------------------
# system files: --strict-units and plausibility of bare numbers
# ------------------------------------------------------------------------------------------------
_STRICT = contextvars.ContextVar("drivedyn_strict_units", default=False)

#: SI unit -> (low, high) of the engineering range; a bare number outside it is probably in
#: another unit (a shaft "length = 400" meant in mm is a 400 m shaft)
PLAUSIBLE: dict[str, tuple[float, float]] = {
    "m": (1e-6, 20.0),
    "Pa": (1e6, 1e13),
    "kg/m^3": (100.0, 3e4),
    "kg": (1e-5, 1e5),
    "N/m": (1e2, 1e12),
    "rad/s": (0.0, 1e4),
}


class BareNumberError(ValueError):
    """A bare number where ``--strict-units`` asks for a unit."""


@contextlib.contextmanager
def strict_units(on: bool = True):
    """Within this context a system file must give every dimensional value with a unit."""
    token = _STRICT.set(bool(on))
    try:
        yield
    finally:
        _STRICT.reset(token)


def is_strict() -> bool:
    return _STRICT.get()


#: where ``warn`` sends its line; the CLI holds warnings back until the inputs are known to be good
#: (a command that ends in an input error prints that error as its only line)
_WARNING_SINK: contextvars.ContextVar = contextvars.ContextVar("drivedyn_warning_sink", default=None)


def warn(message: str) -> None:
    """One line on stderr starting ``warning:`` (what the CLI and scripts show; never an exception)."""
    line = f"warning: {' '.join(str(message).split())}"
    sink = _WARNING_SINK.get()
    if sink is None:
        print(line, file=sys.stderr)
    else:
        sink(line)


class HeldWarnings:
    """Collects ``warning:`` lines while a command reads its inputs; ``release`` prints them once."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.released = False

    def __call__(self, line: str) -> None:
        if line in self.lines:  # once: a study that builds a drive per point repeats its warnings
            return
        self.lines.append(line)
        if self.released:
            print(line, file=sys.stderr)

    def release(self) -> None:
        if not self.released:
            self.released = True
            for line in self.lines:
                print(line, file=sys.stderr)

    def install(self):
        return _WARNING_SINK.set(self)


def release_warnings() -> None:
    """Print the warnings the CLI held back (called once the inputs have been accepted)."""
    sink = _WARNING_SINK.get()
    if isinstance(sink, HeldWarnings):
        sink.release()


def refuse_bare(x: float, unit: str) -> None:
    """A bare SI number of a system file is refused under ``--strict-units``."""
    if unit and is_strict():
        raise BareNumberError(f"given with a unit (--strict-units), e.g. '{x:g} {unit}'")


def warn_implausible(x: float, unit: str, where: str) -> None:
    """A ``warning:`` line when a bare SI number lies far outside the engineering range of its unit."""
    lo, hi = PLAUSIBLE.get(unit, (-math.inf, math.inf))
    if x != 0 and math.isfinite(x) and not lo <= abs(x) <= hi:
        # suggest the first usual unit in which this number would be plausible (none: no suggestion)
        meant = [u for u, factor in _OTHER_UNITS.get(unit, ()) if lo <= abs(x) * factor <= hi]
        hint = f" (e.g. '{x:g} {meant[0]}')" if meant else ""
        warn(f"{where} = {x:g} has no unit and is read as {x:g} {unit}, far outside [{lo:g}, {hi:g}] {unit}; "
             f"give the unit it is meant in{hint}")  # fmt: skip


#: usual units of each SI unit, with their size in it
_OTHER_UNITS: dict[str, tuple[tuple[str, float], ...]] = {
    "m": (("mm", 1e-3), ("um", 1e-6), ("km", 1e3)),
    "Pa": (("GPa", 1e9), ("MPa", 1e6), ("kPa", 1e3)),  # moduli: GPa first
    "kg/m^3": (("g/cm^3", 1e3),),
    "kg": (("g", 1e-3), ("t", 1e3)),
    "N/m": (("N/mm", 1e3), ("N/um", 1e6)),
    "rad/s": (("rpm", 2 * math.pi / 60),),
}
