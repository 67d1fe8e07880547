"""The dissertation's systems, built from parts with the nominal data of Tables 2.3, 3.2 and 4.2.

Each preset is a table of named symbols in SI units (the dissertation's own names) and a builder.
``K1``…``K8`` may also be given: they override the section property that the group defines
(e.g. ``K8`` sets shaft 2's coupled-plane rigidity to K8·E1·Isy1), keeping the reference scales.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Callable
from dataclasses import dataclass

from .errors import InputError, require_finite
from .model import BeltSpan, Disk, DriveSystem, GearMesh, Shaft

__all__ = ["PRESETS", "Preset", "belt_span_ch4", "gear_train_two_stage", "get_preset", "helical_pair_ch3", "spur_pair_ch2"]

GROUPS = ("K1", "K2", "K3", "K4", "K5", "K6", "K7", "K8")

# symbol -> (value, unit, description)
TABLE_2_3: dict[str, tuple[float, str, str]] = {
    "m1": (3.00, "kg", "mass of disk 1"),
    "m2": (3.75, "kg", "mass of disk 2"),
    "Im1": (0.03375, "kg m^2", "polar moment of inertia of disk 1"),
    "Im2": (0.06592, "kg m^2", "polar moment of inertia of disk 2"),
    "Icy1": (0.01687, "kg m^2", "diametral inertia of disk 1, coupled plane"),
    "Icy2": (0.03296, "kg m^2", "diametral inertia of disk 2, coupled plane"),
    "Icz1": (0.01687, "kg m^2", "diametral inertia of disk 1, uncoupled plane"),
    "Icz2": (0.03296, "kg m^2", "diametral inertia of disk 2, uncoupled plane"),
    "L1": (0.8, "m", "length of shaft 1"),
    "L2": (1.0, "m", "length of shaft 2"),
    "a": (0.38, "m", "station of the left face of disk 1"),
    "b": (0.48, "m", "station of the left face of disk 2"),
    "R1": (0.1500, "m", "base radius of gear 1"),
    "R2": (0.1875, "m", "base radius of gear 2"),
    "h1": (0.04, "m", "thickness of disk 1"),
    "h2": (0.04, "m", "thickness of disk 2"),
    "hc1": (0.02, "m", "left face to centre of mass, disk 1"),
    "hc2": (0.02, "m", "left face to centre of mass, disk 2"),
    "d1": (0.045, "m", "diameter of shaft 1"),
    "d2": (0.045, "m", "diameter of shaft 2"),
    "E1": (50e3, "Pa", "Young's modulus of shaft 1"),
    "E2": (70e3, "Pa", "Young's modulus of shaft 2"),
    "G1": (34e3, "Pa", "shear modulus of shaft 1"),
    "G2": (14e3, "Pa", "shear modulus of shaft 2"),
    "km": (47.0, "N/m", "mesh stiffness"),
    "rho": (7800.0, "kg/m^3", "density of both shafts"),
}

_TIP_COMMON: dict[str, tuple[float, str, str]] = {
    "m1": (3.00, "kg", "mass of disk 1"),
    "m2": (3.00, "kg", "mass of disk 2"),
    "Im1": (6.34e-3, "kg m^2", "polar moment of inertia of disk 1"),
    "Im2": (8.44e-3, "kg m^2", "polar moment of inertia of disk 2"),
    "Icy1": (3.17e-3, "kg m^2", "diametral inertia of disk 1, coupled plane"),
    "Icy2": (4.22e-3, "kg m^2", "diametral inertia of disk 2, coupled plane"),
    "Icz1": (3.17e-3, "kg m^2", "diametral inertia of disk 1, uncoupled plane"),
    "Icz2": (4.22e-3, "kg m^2", "diametral inertia of disk 2, uncoupled plane"),
    "R1": (0.065, "m", "radius of disk 1"),
    "R2": (0.075, "m", "radius of disk 2"),
    "d1": (0.045, "m", "diameter of shaft 1"),
    "d2": (0.045, "m", "diameter of shaft 2"),
    "E1": (200e9, "Pa", "Young's modulus of shaft 1"),
    "E2": (200e9, "Pa", "Young's modulus of shaft 2"),
    "G1": (84e9, "Pa", "shear modulus of shaft 1"),
    "G2": (84e9, "Pa", "shear modulus of shaft 2"),
    "rho": (7800.0, "kg/m^3", "density of both shafts"),
}

TABLE_3_2: dict[str, tuple[float, str, str]] = {
    **_TIP_COMMON,
    "L1": (0.045, "m", "length of shaft 1"),
    "L2": (0.045, "m", "length of shaft 2"),
    "h1": (0.04, "m", "thickness of disk 1"),
    "h2": (0.04, "m", "thickness of disk 2"),
    "hc1": (0.02, "m", "tip to centre of mass, disk 1"),
    "hc2": (0.02, "m", "tip to centre of mass, disk 2"),
    "km": (47e6, "N/m", "mesh stiffness"),
    "KT": (10e3, "N m/rad", "mesh tilt stiffness"),
    # The helix angle is never stated in the dissertation; see docs/theory.md for the choice.
    "beta_deg": (20.0, "deg", "helix angle"),
}

TABLE_4_2: dict[str, tuple[float, str, str]] = {
    **_TIP_COMMON,
    "L1": (0.090, "m", "length of shaft 1"),
    "L2": (0.090, "m", "length of shaft 2"),
    "h1": (0.15, "m", "thickness of pulley 1"),
    "h2": (0.15, "m", "thickness of pulley 2"),
    "hc1": (0.075, "m", "tip to centre of mass, pulley 1"),
    "hc2": (0.075, "m", "tip to centre of mass, pulley 2"),
    "C": (0.500, "m", "centre distance between the pulleys"),
    "kb": (47e3, "N/m", "longitudinal belt-span stiffness"),
    "KTz": (10e2, "N m/rad", "belt twist stiffness"),
}


def _gear(mass_density: float, radius: float, width: float) -> dict[str, float]:
    """Solid steel gear blank: m = ρπR²h, Im = mR²/2, Id = mR²/4 + mh²/12."""
    m = mass_density * math.pi * radius**2 * width
    return {"m": m, "Im": m * radius**2 / 2, "Id": m * radius**2 / 4 + m * width**2 / 12}


# A two-stage reduction (not from the dissertation): input shaft 1, intermediate shaft 2 carrying
# two gears, output shaft 3; steel shafts on rigid bearings, gear blanks solid steel.
GEAR_TRAIN: dict[str, tuple[float, str, str]] = {
    "L1": (0.30, "m", "length of the input shaft"),
    "L2": (0.40, "m", "length of the intermediate shaft"),
    "L3": (0.35, "m", "length of the output shaft"),
    "d1": (0.030, "m", "diameter of the input shaft"),
    "d2": (0.040, "m", "diameter of the intermediate shaft"),
    "d3": (0.050, "m", "diameter of the output shaft"),
    "E": (210e9, "Pa", "Young's modulus of the shafts"),
    "G": (81e9, "Pa", "shear modulus of the shafts"),
    "rho": (7850.0, "kg/m^3", "density of shafts and gears"),
    "R1": (0.040, "m", "base radius, stage-1 pinion"),
    "R2": (0.080, "m", "base radius, stage-1 wheel"),
    "R3": (0.045, "m", "base radius, stage-2 pinion"),
    "R4": (0.090, "m", "base radius, stage-2 wheel"),
    "h": (0.030, "m", "face width of every gear"),
    "a1": (0.135, "m", "stage-1 pinion station on the input shaft"),
    "a2": (0.100, "m", "stage-1 wheel station on the intermediate shaft"),
    "a3": (0.260, "m", "stage-2 pinion station on the intermediate shaft"),
    "a4": (0.145, "m", "stage-2 wheel station on the output shaft"),
    "km1": (3.0e8, "N/m", "stage-1 mesh stiffness"),
    "km2": (4.0e8, "N/m", "stage-2 mesh stiffness"),
    "alpha2_deg": (60.0, "deg", "direction of the stage-2 line of action (from z towards y)"),
}


def gear_train_two_stage(**overrides: float) -> DriveSystem:
    """A two-stage spur reduction on three shafts (ratio 4): two meshes, four gears mid-span."""
    p = PRESETS["gear-train-2stage"].parameters(overrides)
    shafts = tuple(Shaft.circular(f"shaft{i}", p[f"L{i}"], p[f"d{i}"], p["E"], p["G"], p["rho"]) for i in (1, 2, 3))
    places = [(1, "a1", "R1"), (2, "a2", "R2"), (2, "a3", "R3"), (3, "a4", "R4")]
    disks = []
    for k, (shaft, station, radius) in enumerate(places, start=1):
        g = _gear(p["rho"], p[radius], p["h"])
        disks.append(Disk(f"gear{k}", f"shaft{shaft}", p[station], p["h"], p["h"] / 2, g["m"], g["Im"], g["Id"], g["Id"], p[radius]))
    meshes = (
        GearMesh("stage1", "gear1", "gear2", p["km1"]),
        GearMesh("stage2", "gear3", "gear4", p["km2"], line_angle_deg=p["alpha2_deg"]),
    )
    return DriveSystem("gear-train-2stage", shafts, tuple(disks), meshes)


def _apply_groups(p: dict[str, float], shafts: list[Shaft]) -> list[Shaft]:
    """Override section properties from K1…K8 where given (reference scales of shaft 1)."""
    s1 = shafts[0]
    ei, rho_a, L = s1.bending_rigidity_coupled, s1.mass_per_length, s1.length
    targets = {
        "K1": (0, "torsional_rigidity", ei),
        "K2": (1, "torsional_rigidity", ei),
        "K3": (0, "polar_inertia_per_length", rho_a * L**2),
        "K4": (1, "polar_inertia_per_length", rho_a * L**2),
        "K5": (1, "mass_per_length", rho_a),
        "K6": (0, "bending_rigidity_uncoupled", ei),
        "K7": (1, "bending_rigidity_uncoupled", ei),
        "K8": (1, "bending_rigidity_coupled", ei),
    }
    for k, (i, attr, unit) in targets.items():
        if k in p:
            shafts[i] = shafts[i].with_(**{attr: p[k] * unit})
    return shafts


def _shafts(p: dict[str, float], *, tip: bool) -> list[Shaft]:
    shafts = [
        Shaft.circular(
            f"shaft{i}", p[f"L{i}"], p[f"d{i}"], p[f"E{i}"], p[f"G{i}"], p["rho"], clamped_right=not tip
        )
        for i in (1, 2)
    ]
    return _apply_groups(p, shafts)


def _disk(p: dict[str, float], i: int, position: float, name: str) -> Disk:
    return Disk(
        name=name,
        shaft=f"shaft{i}",
        position=position,
        thickness=p[f"h{i}"],
        com_offset=p[f"hc{i}"],
        mass=p[f"m{i}"],
        polar_inertia=p[f"Im{i}"],
        diametral_inertia_coupled=p[f"Icy{i}"],
        diametral_inertia_uncoupled=p[f"Icz{i}"],
        radius=p[f"R{i}"],
    )


def spur_pair_ch2(**overrides: float) -> DriveSystem:
    """Chapter 2: spur pair with disks mid-span on two clamped–clamped shafts (Table 2.3)."""
    p = PRESETS["spur-ch2"].parameters(overrides)
    return DriveSystem(
        "spur-ch2",
        tuple(_shafts(p, tip=False)),
        (_disk(p, 1, p["a"], "gear1"), _disk(p, 2, p["b"], "gear2")),
        (GearMesh("mesh", "gear1", "gear2", p["km"]),),
    )


def helical_pair_ch3(**overrides: float) -> DriveSystem:
    """Chapter 3: helical pair at the tips of two spinning cantilever shafts (Table 3.2)."""
    p = PRESETS["helical-ch3"].parameters(overrides)
    return DriveSystem(
        "helical-ch3",
        tuple(_shafts(p, tip=True)),
        (_disk(p, 1, p["L1"], "gear1"), _disk(p, 2, p["L2"], "gear2")),
        (GearMesh("mesh", "gear1", "gear2", p["km"], helix_angle_deg=p["beta_deg"], tilt_stiffness=p["KT"]),),
    )


def belt_span_ch4(**overrides: float) -> DriveSystem:
    """Chapter 4: one belt span between pulleys at the tips of two spinning shafts (Table 4.2)."""
    p = PRESETS["belt-ch4"].parameters(overrides)
    return DriveSystem(
        "belt-ch4",
        tuple(_shafts(p, tip=True)),
        (_disk(p, 1, p["L1"], "pulley1"), _disk(p, 2, p["L2"], "pulley2")),
        (BeltSpan("belt", "pulley1", "pulley2", p["kb"], p["KTz"], p["C"]),),
    )


@dataclass(frozen=True)
class Preset:
    name: str
    table: dict[str, tuple[float, str, str]]
    builder: Callable[..., DriveSystem]
    source: str
    accepts_groups: bool = True  # K1…K8 overrides (two-shaft dissertation drives)

    @property
    def symbols(self) -> tuple[str, ...]:
        return tuple(self.table) + (GROUPS if self.accepts_groups else ())

    def parameters(self, overrides: dict[str, float] | None = None) -> dict[str, float]:
        """Nominal values with ``overrides`` applied; unknown names and non-finite values are errors."""
        p = {k: v[0] for k, v in self.table.items()}
        for k, v in (overrides or {}).items():
            if k not in self.symbols:
                hint = difflib.get_close_matches(k, self.symbols, n=1)
                groups = " or K1..K8" if self.accepts_groups else ""
                rule = f"one of the {self.source} symbols{groups}" + (f" (did you mean {hint[0]!r}?)" if hint else "")
                raise InputError(f"--set {k}", k, rule)
            p[k] = require_finite(k, v)
        for k, v in p.items():
            if k != "beta_deg" and not math.isfinite(v):
                raise InputError(k, v, "a finite number")
        return p

    def build(self, **overrides: float) -> DriveSystem:
        return self.builder(**overrides)


PRESETS: dict[str, Preset] = {
    "spur-ch2": Preset("spur-ch2", TABLE_2_3, spur_pair_ch2, "Table 2.3"),
    "helical-ch3": Preset("helical-ch3", TABLE_3_2, helical_pair_ch3, "Table 3.2"),
    "belt-ch4": Preset("belt-ch4", TABLE_4_2, belt_span_ch4, "Table 4.2"),
    "gear-train-2stage": Preset("gear-train-2stage", GEAR_TRAIN, gear_train_two_stage, "two-stage gear train", accepts_groups=False),
}


def _serpentine(**overrides: float) -> DriveSystem:
    from .serpentine import serpentine_drive

    return serpentine_drive(**overrides)


def _serpentine_table() -> dict[str, tuple[float, str, str]]:
    from .serpentine import SERPENTINE_TABLE

    return SERPENTINE_TABLE


PRESETS["serpentine"] = Preset("serpentine", _serpentine_table(), _serpentine, "serpentine drive", accepts_groups=False)


def get_preset(name: str) -> Preset:
    if not isinstance(name, str):
        raise InputError("SYSTEM", name, f"one of {sorted(PRESETS)} (a name)")
    try:
        return PRESETS[name]
    except KeyError:
        hint = difflib.get_close_matches(name, PRESETS, n=1)
        raise InputError("SYSTEM", name, f"one of {sorted(PRESETS)} or a .toml file" + (f" (did you mean {hint[0]!r}?)" if hint else "")) from None
