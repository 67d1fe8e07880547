"""A serpentine accessory belt drive (dissertation Fig. 1.5, §5.2.4) built from the same parts.

Seven pulleys on their own compliant shafts — crankshaft, air conditioner, idler, alternator,
power steering, tensioner, water pump — one belt loop of seven spans.  The layout (centres,
radii, which side of the belt each pulley runs on) fixes every span's direction, length and wrap
sense; each span is a :class:`~drivedyn.model.BeltSpan` with stiffness EA/ℓ.

The tensioner is a pulley on a short hub whose base sits on a pivoted arm
(:meth:`~drivedyn.model.Bearing.tensioner`): across the arm its spring k_arm, damper c_arm and
inertia I_arm about the pivot act on the hub as k_arm/l², c_arm/l² and a mass I_arm/l²; along the
arm it is stiff.  The tensioner's one-way clutch and the dry friction of real tensioner dampers are
out of scope (linear, viscous).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .model import Bearing, BeltSpan, Disk, DriveSystem, Shaft

__all__ = ["LAYOUT", "SERPENTINE_TABLE", "Pulley", "serpentine_drive", "span_geometry"]


@dataclass(frozen=True)
class Pulley:
    name: str
    centre: tuple[float, float]  # (y, z) in m
    radius: float  # m
    side: int  # +1: the pulley runs inside the loop (belt's rib side); −1: on the belt's back
    mass: float  # kg
    polar_inertia: float  # kg m²
    shaft_length: float  # m, overhang from the bearing to the pulley
    shaft_diameter: float  # m


# loop order, belt running anticlockwise in the (y, z) plane
LAYOUT: tuple[Pulley, ...] = (
    Pulley("crankshaft", (0.000, 0.000), 0.080, +1, 2.50, 9.0e-3, 0.12, 0.040),
    Pulley("air_conditioner", (0.230, 0.040), 0.060, +1, 1.60, 3.2e-3, 0.07, 0.022),
    Pulley("idler", (0.190, 0.185), 0.035, -1, 0.35, 2.4e-4, 0.04, 0.017),
    Pulley("alternator", (0.270, 0.330), 0.030, +1, 0.40, 2.0e-4, 0.06, 0.017),
    Pulley("power_steering", (0.030, 0.380), 0.065, +1, 1.10, 2.6e-3, 0.06, 0.020),
    Pulley("tensioner", (0.020, 0.215), 0.035, -1, 0.45, 3.0e-4, 0.03, 0.030),
    Pulley("water_pump", (-0.110, 0.200), 0.055, +1, 0.90, 1.5e-3, 0.05, 0.018),
)
TENSIONER_PIVOT = (0.075, 0.250)  # (y, z) in m

SERPENTINE_TABLE: dict[str, tuple[float, str, str]] = {
    "EA": (1.2e5, "N", "belt longitudinal rigidity (span stiffness EA/l)"),
    "KTz": (20.0, "N m/rad", "belt twist stiffness of every span"),
    "k_arm": (30.0, "N m/rad", "tensioner arm spring about its pivot"),
    "I_arm": (1.5e-3, "kg m^2", "tensioner arm inertia about its pivot (without the pulley)"),
    "c_arm": (0.1, "N m s/rad", "tensioner arm damper about its pivot (viscous)"),
    "k_along": (1.0e8, "N/m", "tensioner stiffness along the arm"),
    "E": (210e9, "Pa", "Young's modulus of the shafts"),
    "G": (81e9, "Pa", "shear modulus of the shafts"),
    "rho": (7850.0, "kg/m^3", "density of the shafts"),
}


def span_geometry(a: Pulley, b: Pulley) -> dict[str, float]:
    """Direction, length and wrap sense of the free span from pulley a to pulley b.

    With signed radii ρ = side·R and t the belt direction, the tangent points are T = c − ρ·t⊥
    (t⊥ = t turned +90°), so c_b − c_a = ℓ t + (ρ_b − ρ_a) t⊥.  A positive rotation moves a pulley's
    surface at its tangent point by ρ·θ along t, and the span stretches by
    t·(c_b − c_a) + ρ_b θ_b − ρ_a θ_a.  In BeltSpan's form R_a θ_a ± R_b θ_b + n·(c_b − c_a) this is
    n = −side_a·t, counter-rotating pulleys when the sides differ.
    """
    ca, cb = np.asarray(a.centre), np.asarray(b.centre)
    d = cb - ca
    D = float(np.hypot(*d))
    rho_a, rho_b = a.side * a.radius, b.side * b.radius
    sphi = (rho_b - rho_a) / D
    if abs(sphi) >= 1:
        raise ValueError(f"pulleys {a.name} and {b.name} overlap: no free span between them")
    cphi = math.sqrt(1 - sphi**2)
    e = d / D
    e_perp = np.array([-e[1], e[0]])
    t = cphi * e - sphi * e_perp
    n = -a.side * t
    return {
        "length": D * cphi,
        "angle_deg": math.degrees(math.atan2(n[0], n[1])),  # n = (sin α, cos α)
        "counter_rotating": a.side != b.side,
    }


def serpentine_drive(**overrides: float) -> DriveSystem:
    """The seven-pulley serpentine drive with compliant overhung accessory shafts."""
    from .presets import PRESETS

    p = PRESETS["serpentine"].parameters(overrides)
    shafts, disks = [], []
    arm = np.asarray(LAYOUT[5].centre) - np.asarray(TENSIONER_PIVOT)
    arm_length = float(np.hypot(*arm))
    across = np.array([-arm[1], arm[0]]) / arm_length  # direction the arm lets the pulley move
    for pul in LAYOUT:
        left = Bearing()
        if pul.name == "tensioner":
            # springs: "coupled" along n = (sin a, cos a) = across the arm, "uncoupled" along it
            angle = math.degrees(math.atan2(across[0], across[1]))
            left = Bearing.tensioner(arm_length, p["I_arm"], p["k_arm"], p["c_arm"], angle_deg=angle, along_stiffness=p["k_along"],
                                     tilt_stiffness=1e5)  # fmt: skip
        shafts.append(
            Shaft.circular(pul.name, pul.shaft_length, pul.shaft_diameter, p["E"], p["G"], p["rho"], left_bearing=left, clamped_right=False)
        )
        h = 0.025
        disks.append(Disk(pul.name + "_pulley", pul.name, pul.shaft_length, h, h / 2, pul.mass, pul.polar_inertia, pul.polar_inertia / 2, pul.polar_inertia / 2, pul.radius))
    spans = []
    for k, a in enumerate(LAYOUT):
        b = LAYOUT[(k + 1) % len(LAYOUT)]
        g = span_geometry(a, b)
        spans.append(
            BeltSpan(
                f"{a.name}-{b.name}", a.name + "_pulley", b.name + "_pulley", p["EA"] / g["length"], p["KTz"],
                counter_rotating=g["counter_rotating"], line_angle_deg=g["angle_deg"],
            )
        )
    return DriveSystem("serpentine", tuple(shafts), tuple(disks), tuple(spans))
