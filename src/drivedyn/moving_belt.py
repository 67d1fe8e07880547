"""Belt spans as axially moving strings (dissertation §5.2.4; Wickert & Mote, J. Appl. Mech. 57, 1990).

A free span of length ℓ, mass per length m and steady tension P whose material runs at the transport
speed v along it vibrates transversely — in the plane of the drive, normal to the strand — by
w(x, t), 0 ≤ x ≤ ℓ.  Its kinetic energy ½m∫(w_t + v·w_x)² dx (the material velocity) and potential
½P∫w_x² dx give

    m·(w_tt + 2v·w_xt + v²·w_xx) − P·w_xx = 0,

gyroscopic through the Coriolis term 2mv·w_xt.  Between fixed pulleys (w = 0 at both ends) the
frequencies are exactly

    ω_n = nπc·(1 − v²/c²)/ℓ,   c = √(P/m),

falling to zero at v = c, where the stiffness (P − m v²)∫w_x² vanishes: divergence.  ``tension`` is
the span's tension at the operating point (in a running belt it includes the centrifugal part m v²);
it is held constant over speed, as between fixed pulley axes (Mote 1965).

On a drive the span's ends move with its pulleys: w(0) and w(ℓ) are the displacements of the two
pulley centres normal to the strand, and

    w(x, t) = (1 − x/ℓ)·w(0, t) + (x/ℓ)·w(ℓ, t) + Σ_k φ_k(x)·a_k(t),

with φ_k vanishing at both ends (an energy-orthonormal polynomial basis, :class:`SegmentBasis` of
order 1) and a_k the span's own coordinates.  The same energies then carry the span's inertia and
tension into the pulleys: a tensioned strand whose ends move apart sideways pulls them back with
P·(w(ℓ) − w(0))/ℓ.  The transport speed follows the drive, v = R1·ω1 of the span's first pulley,
so the span's gyroscopic and v² terms enter the drive's G and Kc and its string modes fall on a
Campbell diagram.  The span's longitudinal stretch is the spring EA/ℓ of the spring-span model
(:class:`~drivedyn.model.BeltSpan`), unchanged: for a straight span the transverse and
longitudinal motions are uncoupled to first order except through the pulleys.  Out-of-plane span
motion and the span's bending stiffness (a moving beam) are not modelled.
"""

from __future__ import annotations

import math

import numpy as np

from .basis import SegmentBasis
from .errors import InputError, require_nonnegative, require_positive

__all__ = ["MovingString", "check_subcritical", "critical_shaft_speed", "critical_speed", "span_row", "span_rows", "string_frequencies", "wave_speed"]


def wave_speed(tension: float, mass_per_length: float) -> float:
    """c = √(P/m) (m/s): the transverse wave speed of a string at rest, and its critical transport speed."""
    return math.sqrt(require_positive("tension", tension) / require_positive("mass_per_length", mass_per_length))


critical_speed = wave_speed


def string_frequencies(tension: float, mass_per_length: float, length: float, speed: float, count: int = 5) -> np.ndarray:
    """The exact frequencies ω_n = nπc(1 − v²/c²)/ℓ (rad/s), n = 1..count, of a moving string between fixed ends.

    ``speed`` is the transport speed v (m/s), 0 ≤ |v| ≤ c; at |v| = c every frequency is zero.
    """
    c = wave_speed(tension, mass_per_length)
    ell = require_positive("length", length)
    v = abs(float(speed))
    if not math.isfinite(v) or v > c:
        raise InputError(
            "speed", speed, f"a transport speed with |v| <= c = sqrt(P/m) = {c:.6g} m/s (the string diverges at v = c)"
        )
    n = np.arange(1, int(count) + 1)
    return n * math.pi * c * (1.0 - (v / c) ** 2) / ell


def span_rows(
    basis: SegmentBasis, start: np.ndarray, end: np.ndarray, coordinates: slice
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(weights, w rows, w_x rows) of a span's transverse displacement at its quadrature points.

    ``basis`` spans [0, ℓ] and vanishes at both ends; ``start`` and ``end`` are the rows of the end
    displacements w(0), w(ℓ) on the full coordinates, ``coordinates`` the slice of the span's own.
    The rules are exact for every product the energies form (the linear end terms are polynomials
    of degree 1, lower than the basis).
    """
    x, w = basis.quadrature
    ell = basis.length
    s = ((x - basis.x0) / ell)[:, None]
    rows = (1.0 - s) * start[None, :] + s * end[None, :]
    rows_x = np.broadcast_to((end - start) / ell, rows.shape).copy()
    rows[:, coordinates] += basis.values(x, 0)
    rows_x[:, coordinates] += basis.values(x, 1)
    return w, rows, rows_x


def span_row(disc, name: str, fraction: float) -> np.ndarray:
    """Row of span ``name``'s transverse displacement at ``fraction`` of its length (0: at disk_1)
    on a drive's full coordinates (:class:`~drivedyn.assemble.Discretization`)."""
    from .assemble import coupling_rows

    basis, sl = disc.spans[name]
    rows = coupling_rows(disc, name)
    s = float(fraction)
    out = (1.0 - s) * rows["transverse_1"] + s * rows["transverse_2"]
    out[sl] += basis.at(basis.x0 + s * basis.length)
    return out


def critical_shaft_speed(drive) -> tuple[float, str]:
    """The lowest dimensionless shaft-1 speed Ω at which a moving-string span of ``drive`` runs at
    its wave speed c = √(T/m) (divergence), and that span's name; (inf, "") without such spans."""
    system, sc = drive.system, drive.scales
    ratios = system.speed_ratios()
    best = (math.inf, "")
    for c in system.couplings:
        if c.name not in drive.disc.spans:
            continue
        d1 = system.disk(c.disk_1)
        surface = d1.radius * abs(ratios[system.shaft_index(d1.shaft)])  # m/s per rad/s of shaft 1
        if surface > 0:
            best = min(best, (sc.speed_dimensionless(wave_speed(c.tension, c.mass_per_length) / surface), c.name))
    return best


def check_subcritical(drive, speed: float) -> None:
    """Refuse a speed at or beyond a span's divergence: there its stiffness T − m v² is gone."""
    limit, name = critical_shaft_speed(drive)
    if speed >= limit:
        rpm = drive.scales.speed_rad_s(limit) * 30 / math.pi
        raise InputError("speed", f"{drive.scales.speed_rad_s(speed) * 30 / math.pi:.6g} rpm",
                         f"below {rpm:.6g} rpm of shaft 1, where belt span {name!r} runs at its wave speed sqrt(T/m) and diverges")  # fmt: skip


class MovingString:
    """One span between fixed pulleys, on its own: M ä + v·G ȧ + (K − v²·Kc)·a = 0 in SI units.

    The same rows as a span on a drive (:func:`span_rows` with fixed ends), so the drive's span is
    tested through this against the closed form :func:`string_frequencies`.
    """

    def __init__(self, tension: float, mass_per_length: float, length: float, size: int = 16):
        self.tension = require_positive("tension", tension)
        self.mass_per_length = require_positive("mass_per_length", mass_per_length)
        self.length = require_positive("length", length)
        require_nonnegative("size", size)
        self.basis = SegmentBasis(0.0, self.length, int(size), True, True, order=1)
        n = self.basis.size
        w, a, b = span_rows(self.basis, np.zeros(n), np.zeros(n), slice(0, n))
        wa = (a * w[:, None]).T
        self.M = self.mass_per_length * wa @ a
        cross = wa @ b
        self.G = self.mass_per_length * (cross - cross.T)  # per unit transport speed
        bb = (b * w[:, None]).T @ b
        self.Kc = self.mass_per_length * bb  # per unit speed squared
        self.K = self.tension * bb

    def frequencies(self, speed: float, count: int = 5) -> np.ndarray:
        """The lowest ``count`` frequencies (rad/s) at transport speed ``speed`` (m/s)."""
        from .solve import gyroscopic_eig, split_pairs

        v = float(speed)
        lam = gyroscopic_eig(self.M, v * self.G, self.K - v**2 * self.Kc)[0]
        keep = split_pairs(lam)
        return np.sort(np.abs(lam[keep].imag))[:count]
