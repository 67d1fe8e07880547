"""Stability map: logarithmic decrements of the lowest modes against speed, first unstable speed.

One damped eigen-solve per speed (:meth:`drivedyn.Drive.modes`); modes are listed by frequency at
each speed.  The first unstable speed is where the smallest log decrement first crosses zero,
interpolated linearly between the two speeds that bracket the crossing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InputError

__all__ = ["StabilityMap", "stability_map"]


@dataclass
class StabilityMap:
    speeds_rpm: np.ndarray
    frequencies_hz: np.ndarray  # (speeds, modes), damped
    log_decrements: np.ndarray  # (speeds, modes)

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


def stability_map(drive, speeds_rpm: Sequence[float] | np.ndarray, count: int = 8) -> StabilityMap:
    """Log decrements of the lowest ``count`` elastic modes at each speed of shaft 1 (rpm)."""
    sp = np.asarray(speeds_rpm, dtype=float)
    if sp.ndim != 1 or sp.size == 0 or not np.all(np.isfinite(sp)) or np.any(sp < 0):
        raise InputError("speeds", speeds_rpm, "a non-empty list of finite speeds >= 0 rpm")
    r = drive.red.rigid_count
    f, d = [], []
    for rpm in sp:
        md = drive.modes(count + r, speed=rpm * math.pi / 30 * drive.scales.time)
        f.append(md.frequencies_hz[r:])
        d.append(md.log_decrements[r:])
    return StabilityMap(sp, np.array(f), np.array(d))
