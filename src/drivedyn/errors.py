"""Input errors that name the field, its value and the rule it broke."""

from __future__ import annotations

import math

__all__ = ["AccuracyWarning", "InputError", "require_finite", "require_nonnegative", "require_positive", "require_range"]


class AccuracyWarning(UserWarning):
    """A result computed, but with fewer correct digits than usual; the message gives the estimate."""


class InputError(ValueError):
    """Raised for bad user input, before any numerics run.

    The message is one line: ``<field>: must be <rule>, got <value>``.
    """

    def __init__(self, field: str, value, rule: str):
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(f"{field}: must be {rule}, got {value!r}")


#: no input of any drive comes near it; powers of larger values (d⁴, R²·h) would overflow
MAX_MAGNITUDE = 1e30


def require_finite(field: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InputError(field, value, "a finite number") from None
    if not math.isfinite(x):
        raise InputError(field, value, "a finite number")
    if abs(x) > MAX_MAGNITUDE:
        raise InputError(field, value, f"of a physical magnitude (|value| <= {MAX_MAGNITUDE:g})")
    return x


def require_positive(field: str, value) -> float:
    x = require_finite(field, value)
    if x <= 0:
        raise InputError(field, value, "> 0")
    return x


def require_nonnegative(field: str, value) -> float:
    x = require_finite(field, value)
    if x < 0:
        raise InputError(field, value, ">= 0")
    return x


def require_range(field: str, value, lo: float, hi: float) -> float:
    x = require_finite(field, value)
    if not lo <= x <= hi:
        raise InputError(field, value, f"within [{lo:g}, {hi:g}]")
    return x
