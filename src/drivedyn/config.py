"""System files: a drive described in TOML, with units, validated before any numerics run.

Two forms are accepted.

*Preset with overrides*::

    preset = "spur-ch2"
    [set]
    km = "60 N/m"        # any symbol of the preset's table, or K1…K8
    a = "300 mm"

*Parts*::

    name = "my drive"
    formulation = "inertial"        # or "dissertation"
    speed = "3000 rpm"              # shaft-1 speed (or omega = 0.2, dimensionless)
    [basis]
    bending = 24
    torsion = 14
    [[shafts]]                      # shafts[1] is the first table: shaft 1, the reference
    name = "input"
    length = "0.8 m"
    diameter = "45 mm"              # solid round section, or the section properties directly
    youngs_modulus = "200 GPa"
    shear_modulus = "80 GPa"
    density = "7800 kg/m^3"
    [[disks]]
    name = "pinion"
    shaft = "input"
    position = "380 mm"             # left face; "tip" for a disk at a free shaft end
    ...
    [[meshes]]                      # or [[belts]]
    disk_1 = "pinion"
    disk_2 = "wheel"
    stiffness = "47 MN/m"

Values are SI numbers or strings with units converted by :mod:`pint`.  Every error is an
:class:`~drivedyn.errors.InputError` whose one-line message names the file, the key path (tables
of an array counted from 1, like shaft 1 and shaft 2 of the dissertation), the value and the rule:
``drive.toml: shafts[1].length: must be > 0, got -0.2 m``.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from .assemble import BasisSizes
from .errors import InputError
from .model import (
    COEFFICIENT_NAMES,
    AnnularPlate,
    Bearing,
    BearingCoefficients,
    BeltSpan,
    Disk,
    DriveDamping,
    DriveSystem,
    GearMesh,
    Shaft,
)
from .presets import GROUPS, PRESETS, Preset
from .units import BareNumberError, refuse_bare, warn_implausible

__all__ = [
    "FORMULATION_CHOICES",
    "ConfigError",
    "SystemFile",
    "build_preset",
    "check_conditioning",
    "load_system_file",
    "parse_system_file",
    "preset_overrides",
    "preset_symbol",
    "preset_template",
    "quantity",
    "system_toml",
]

FORMULATION_CHOICES = ("inertial", "dissertation")


class ConfigError(InputError):
    """An :class:`InputError` with a fully formatted one-line message (file, key path, value, rule)."""

    def __init__(self, field: str, value: Any, rule: str, message: str):
        super().__init__(field, value, rule)
        self.args = (message,)

    def __str__(self) -> str:
        return self.args[0]


# --------------------------------------------------------------------------------------------
# units
# --------------------------------------------------------------------------------------------
def _ureg():
    """The unit registry of :mod:`drivedyn.units` (one for the files, the options and the API)."""
    from .units import registry

    return registry()


def quantity(value: Any, unit: str) -> float:
    """``value`` (an SI number or a string such as ``"45 mm"``) as a float in ``unit``.

    Raises ``ValueError`` with a short reason when the string cannot be parsed or has the wrong
    dimension; callers turn it into an :class:`InputError` with the key path.
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"a number or a quantity string in {unit}")  # noqa: TRY004 -- reported as an input error
    if isinstance(value, (int, float)):
        return float(value)
    text = value.strip()
    try:
        return float(text)  # "0.8" without a unit: an SI number
    except ValueError:
        pass
    if any(ch in text for ch in ":,;"):  # pint would read "1:2:3" as 6: a range or list is not a value
        raise ValueError(f"a single number{' in ' + unit if unit else ''} or quantity (a range or list is not one value)")
    ureg = _ureg()
    try:
        q = ureg.Quantity(text)
    except Exception:  # noqa: BLE001 -- pint raises several unrelated types for unparsable text
        raise ValueError(f"a number in {unit} or a quantity like '45 mm'") from None
    if not hasattr(q, "units"):
        return float(q)
    if unit == "rad/s" and "hertz" in str(q.units):
        # pint reads Hz as 1/s, i.e. 1 rad/s, not 2π rad/s: refuse the ambiguity
        raise ValueError("a speed in rpm or rad/s (Hz is ambiguous for a spin speed)")
    try:
        return float(q.to(unit).magnitude)
    except Exception:  # noqa: BLE001 -- DimensionalityError and friends
        raise ValueError(f"a quantity in {unit}") from None


# --------------------------------------------------------------------------------------------
# schema
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Key:
    """One key of a table: its kind, SI unit and rule."""

    kind: str  # "quantity", "str", "int", "choice"
    unit: str = ""
    rule: str = "any"  # "> 0", ">= 0", "range", "any"
    lo: float = -math.inf
    hi: float = math.inf
    choices: tuple[str, ...] = ()


def _q(unit: str, rule: str = "> 0", lo: float = -math.inf, hi: float = math.inf) -> Key:
    return Key("quantity", unit, rule, lo, hi)


_STR = Key("str")
_BEARING = Key("bearing")  # "rigid", "pinned", "free" or a table of springs (a flexible bearing)
BEARING_KEYS: dict[str, Key] = {
    "stiffness": _q("N/m"),
    "stiffness_coupled": _q("N/m"),
    "stiffness_uncoupled": _q("N/m"),
    "tilt_stiffness": _q("N*m/rad", ">= 0"),
    "tilt_stiffness_coupled": _q("N*m/rad", ">= 0"),
    "tilt_stiffness_uncoupled": _q("N*m/rad", ">= 0"),
    "angle_deg": _q("deg", "range", -180.0, 180.0),
    "damping": _q("N*s/m", ">= 0"),
    "damping_coupled": _q("N*s/m", ">= 0"),
    "damping_uncoupled": _q("N*s/m", ">= 0"),
    "mass_coupled": _q("kg", ">= 0"),
    # a tensioner arm carrying the journal (Bearing.tensioner): with arm_length, stiffness is along the arm
    "arm_length": _q("m"),
    "arm_inertia": _q("kg*m^2", ">= 0"),
    "arm_stiffness": _q("N*m/rad"),
    "arm_damping": _q("N*m*s/rad", ">= 0"),
}
#: axial support of a bearing (any kind; on shafts with an axial field): { kind = "rigid", axial_stiffness = "500 MN/m" }
AXIAL_BEARING_KEYS: dict[str, Key] = {
    "axial": Key("choice", choices=("free", "rigid", "flexible")),
    "axial_stiffness": _q("N/m"),
    "axial_damping": _q("N*s/m", ">= 0"),
}
BEARING_KEYS |= AXIAL_BEARING_KEYS | {"kind": Key("choice", choices=("rigid", "pinned", "flexible"))}

CIRCULAR = ("diameter", "youngs_modulus", "shear_modulus", "density")
SHAFT_KEYS: dict[str, Key] = {
    "name": _STR,
    "length": _q("m"),
    "diameter": _q("m"),
    "youngs_modulus": _q("Pa"),
    "shear_modulus": _q("Pa"),
    "density": _q("kg/m^3"),
    "mass_per_length": _q("kg/m"),
    "bending_rigidity": _q("N*m^2"),
    "bending_rigidity_coupled": _q("N*m^2"),
    "bending_rigidity_uncoupled": _q("N*m^2"),
    "torsional_rigidity": _q("N*m^2"),
    "polar_inertia_per_length": _q("kg*m"),
    "internal_damping": _q("s", ">= 0"),
    "rayleigh_alpha": _q("1/s", ">= 0"),
    "rayleigh_beta": _q("s", ">= 0"),
    "left_bearing": _BEARING,
    "right_bearing": _BEARING,
    "theory": Key("choice", choices=("euler-bernoulli", "timoshenko")),
    "shear_rigidity": _q("N"),  # κGA (Timoshenko)
    "rotary_inertia_per_length": _q("kg*m"),  # ρI of one bending plane (Timoshenko)
    "axial": Key("bool"),  # a round shaft with an axial (bar) field, E·A from its section
    "axial_rigidity": _q("N"),  # E·A: an axial field (section properties, or overriding the round section's)
}
DISK_KEYS: dict[str, Key] = {
    "name": _STR,
    "shaft": _STR,
    "position": _q("m", ">= 0"),  # or "tip"
    "thickness": _q("m", ">= 0"),  # 0: a point disk
    "com_offset": _q("m", ">= 0"),
    "mass": _q("kg"),
    "polar_inertia": _q("kg*m^2"),
    "diametral_inertia": _q("kg*m^2"),
    "diametral_inertia_coupled": _q("kg*m^2"),
    "diametral_inertia_uncoupled": _q("kg*m^2"),
    "radius": _q("m"),
    # by geometry (src/drivedyn/geometry.py): kind = "gear", "pulley" or "disk" instead of mass and inertias
    "kind": Key("choice", choices=("gear", "pulley", "disk")),
    "module": _q("m"),
    "teeth": Key("int", rule="range", lo=5, hi=100000),
    "face_width": _q("m"),
    "pressure_angle": _q("deg", "range", 10.0, 35.0),
    "helix_angle": _q("deg", "range", 0.0, 45.0),
    "profile_shift": _q("", "range", -1.0, 2.0),
    "addendum_coefficient": _q("", "range", 0.5, 1.5),
    "dedendum_coefficient": _q("", "range", 1.0, 1.6),
    "bore": _q("m", ">= 0"),
    "diameter": _q("m"),
    "outer_diameter": _q("m"),
    "inner_diameter": _q("m", ">= 0"),
    "width": _q("m"),
    "material": Key("choice", choices=("steel", "cast-iron", "aluminium")),
    "density": _q("kg/m^3"),
    "youngs_modulus": _q("Pa"),
}
#: the keys each geometric kind takes (besides name, shaft, position, thickness, com_offset)
GEOMETRY_KEYS = {
    "gear": ("module", "teeth", "face_width", "pressure_angle", "helix_angle", "profile_shift", "addendum_coefficient",
             "dedendum_coefficient", "bore", "material", "density", "youngs_modulus"),
    "pulley": ("diameter", "width", "bore", "material", "density"),
    "disk": ("outer_diameter", "inner_diameter", "width", "material", "density"),
}  # fmt: skip
MESH_KEYS: dict[str, Key] = {
    "name": _STR,
    "disk_1": _STR,
    "disk_2": _STR,
    "stiffness": _q("N/m"),
    "helix_angle_deg": _q("deg", "range", 0.0, 45.0),
    "tilt_stiffness": _q("N*m/rad", ">= 0"),
    "line_angle_deg": _q("deg", "range", -180.0, 180.0),
    "line_load": _q("N/m"),  # Ft·KA/b for the ISO 6336-1 load correction (gears by geometry)
    "center_distance": _q("m"),  # gears by geometry; default: zero backlash from the profile shifts
}
BELT_KEYS: dict[str, Key] = {
    "name": _STR,
    "disk_1": _STR,
    "disk_2": _STR,
    "stiffness": _q("N/m", ">= 0"),
    "twist_stiffness": _q("N*m/rad", ">= 0"),
    "center_distance": _q("m"),
    "counter_rotating": Key("bool"),
    "line_angle_deg": _q("deg", "range", -180.0, 180.0),
    "axial_rigidity": _q("N"),  # belt EA: stiffness = EA / free_length
    "free_length": _q("m"),  # default: the tangent length from center_distance and the pulley radii
    "mass_per_length": _q("kg/m", ">= 0"),  # > 0: the span vibrates transversely as a moving string
    "tension": _q("N", ">= 0"),  # steady span tension of a moving-string span
}
PLATE_KEYS: dict[str, Key] = {  # a flexible gear body (drivedyn.model.AnnularPlate): the fields' names
    "disk": _STR,
    "inner_radius": _q("m"),
    "outer_radius": _q("m"),
    "thickness": _q("m"),
    "youngs_modulus": _q("Pa"),
    "poisson_ratio": _q("", "range", 0.0, 0.5),
    "density": _q("kg/m^3"),
    "nodal_diameters": Key("int", rule="range", lo=0, hi=12),
    "radial_size": Key("int", rule="range", lo=2, hi=40),
}
PLATE_DEFAULTS = {"poisson_ratio": 0.3, "nodal_diameters": None, "radial_size": None}  # None: the model's default
BASIS_KEYS: dict[str, Key] = {
    "bending": Key("int", rule="range", lo=1, hi=60),
    "torsion": Key("int", rule="range", lo=1, hi=60),
    "axial": Key("int", rule="range", lo=1, hi=60),
    "span": Key("int", rule="range", lo=1, hi=60),
    "family": Key("choice", choices=("energy", "l2")),
}
COMMON_TOP = {
    "name": _STR,
    "description": _STR,
    "formulation": Key("choice", choices=FORMULATION_CHOICES),
    "speed": _q("rad/s", ">= 0"),
    "omega": _q("", ">= 0"),
    "basis": Key("table"),
    "damping": Key("table"),  # of the whole drive (model.DriveDamping), not a shaft's own (DAMPING_KEYS)
}
# [damping]: modal and Rayleigh damping of the whole drive
DRIVE_DAMPING_KEYS: dict[str, Key] = {
    "modal_ratio": Key("quantity", ""),  # within [0, 1), checked by _drive_damping
    "modal_ratios": Key("array"),
    "mass_proportional": _q("1/s", ">= 0"),
    "stiffness_proportional": _q("s", ">= 0"),
}
PARTS_TOP = {**COMMON_TOP, "shafts": Key("array"), "disks": Key("array"), "meshes": Key("array"), "belts": Key("array"),
              "plates": Key("array")}  # fmt: skip
PRESET_TOP = {**COMMON_TOP, "preset": Key("choice", choices=tuple(PRESETS)), "set": Key("table")}

# SI unit shown after a bare number in messages
_SHOW_UNIT = {"m": "m", "Pa": "Pa", "kg/m^3": "kg/m^3", "kg/m": "kg/m", "N*m^2": "N m^2", "kg*m": "kg m", "kg": "kg",
              "kg*m^2": "kg m^2", "N/m": "N/m", "N*m/rad": "N m/rad", "deg": "deg", "rad/s": "rad/s", "N*s/m": "N s/m"}  # fmt: skip


def _shown(value: Any, unit: str = "") -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, (int, float)) and not isinstance(value, bool) and _SHOW_UNIT.get(unit):
        return f"{value:g} {_SHOW_UNIT[unit]}"
    return repr(value)


_MAX_MAGNITUDE = 1e30


def _is_bare(raw: Any) -> bool:
    """A number without a unit (TOML number, or a string holding only a number)."""
    if isinstance(raw, (int, float)) and not isinstance(raw, bool):
        return True
    try:
        float(raw)
    except (TypeError, ValueError):
        return False
    return True


#: tables per array of a system file: far above any drive, far below what the matrices could hold
MAX_TABLES = 1000


class _Reader:
    """Validates one parsed TOML document; every error names ``source: key.path``."""

    def __init__(self, source: str):
        self.source = source
        self.geometry: dict[str, Any] = {}  # disk name -> Gear / Pulley of a disk given by geometry
        self.radii: dict[str, float | None] = {}  # disk name -> pulley radius (belt spans)
        self.derived: list[str] = []  # what followed from geometry, for `drivedyn check`

    def fail(self, path: str, value: Any, rule: str, unit: str = "") -> ConfigError:
        # a quantity string is shown as written ("got -0.2 m"); other strings quoted; a string
        # with line breaks or other control characters is quoted so the message stays one line
        plain = isinstance(value, str) and (value.startswith("<") or unit in _SHOW_UNIT) and value.isprintable()
        shown = value if plain else _shown(value, unit)
        return ConfigError(path, value, rule, f"{self.source}: {path}: must be {rule}, got {shown}")

    def missing(self, path: str, why: str = "required") -> ConfigError:
        return ConfigError(path, None, why, f"{self.source}: {path}: missing ({why})")

    def check_keys(self, table: Any, path: str, schema: dict[str, Key]) -> dict:
        if not isinstance(table, dict):
            raise self.fail(path or "<document>", table, "a table")
        for k in table:
            if k not in schema:
                hint = difflib.get_close_matches(k, list(schema), n=1, cutoff=0.6)
                where = f"{path}.{k}" if path else k
                tail = f", did you mean {hint[0]!r}?" if hint else f" (allowed: {', '.join(schema)})"
                raise ConfigError(where, k, "a known key", f"{self.source}: {where}: unknown key{tail}")
        return table

    def value(self, table: dict, key: str, path: str, schema: dict[str, Key], default: Any = ...) -> Any:
        where = f"{path}.{key}" if path else key
        if key not in table:
            if default is ...:
                raise self.missing(where)
            return default
        spec, raw = schema[key], table[key]
        if spec.kind == "str":
            if not isinstance(raw, str) or not raw.strip():
                raise self.fail(where, raw, "a non-empty string")
            return raw
        if spec.kind == "bearing":
            return raw
        if spec.kind == "choice":
            if raw not in spec.choices:
                hint = difflib.get_close_matches(str(raw), spec.choices, n=1)
                rule = f"one of {list(spec.choices)}" + (f" (did you mean {hint[0]!r}?)" if hint else "")
                raise self.fail(where, raw, rule)
            return raw
        if spec.kind == "bool":
            if not isinstance(raw, bool):
                raise self.fail(where, raw, "true or false")
            return raw
        if spec.kind == "int":
            if isinstance(raw, bool) or not isinstance(raw, int):
                raise self.fail(where, raw, "an integer")
            if not spec.lo <= raw <= spec.hi:
                raise self.fail(where, raw, f"within [{spec.lo:g}, {spec.hi:g}]")
            return raw
        return self.number(raw, where, spec)

    def number(self, raw: Any, where: str, spec: Key) -> float:
        bare = spec.unit not in ("", "deg") and _is_bare(raw)
        try:
            x = quantity(raw, spec.unit)
            if bare:
                refuse_bare(x, spec.unit)  # --strict-units
        except BareNumberError as e:
            raise self.fail(where, raw, str(e)) from None  # shown as written: without a unit
        except ValueError as e:
            raise self.fail(where, raw, str(e), spec.unit) from None
        if not math.isfinite(x):
            raise self.fail(where, raw, "a finite number", spec.unit)
        if abs(x) > _MAX_MAGNITUDE:  # beyond any drive; powers of it would overflow (d**4)
            raise self.fail(where, raw, f"of a physical magnitude (|value| <= {_MAX_MAGNITUDE:g} in SI units)", spec.unit)
        if spec.rule == "> 0" and not x > 0:
            raise self.fail(where, raw, "> 0", spec.unit)
        if spec.rule == ">= 0" and not x >= 0:
            raise self.fail(where, raw, ">= 0", spec.unit)
        if spec.rule == "range" and not spec.lo <= x <= spec.hi:
            raise self.fail(where, raw, f"within [{spec.lo:g}, {spec.hi:g}] {_SHOW_UNIT.get(spec.unit, '')}".rstrip(), spec.unit)
        if bare:
            warn_implausible(x, spec.unit, f"{self.source}: {where}")
        return x

    def array(self, doc: dict, key: str) -> list[dict]:
        items = doc.get(key, [])
        if not isinstance(items, list) or not all(isinstance(t, dict) for t in items):
            raise self.fail(key, items if not isinstance(items, dict) else "<a single table>", f"an array of tables ([[{key}]])")
        if len(items) > MAX_TABLES:  # refused before each value is read (a drive of 20 000 shafts would not fit in memory)
            raise self.fail(key, f"{len(items)} tables", f"at most {MAX_TABLES} [[{key}]] tables")
        return items


# --------------------------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SystemFile:
    """A loaded system file: the drive and the analysis options the file states (None: not stated)."""

    system: DriveSystem
    source: str
    preset: str | None = None
    formulation: str | None = None
    basis: BasisSizes | None = None
    speed_rad_s: float | None = None
    speed_dimensionless: float | None = None
    derived: tuple[str, ...] = ()  # one line per part given by geometry: what followed from it
    teeth: dict[str, int] = field(default_factory=dict)  # disk name -> number of teeth, for gears given by geometry

    def speed(self) -> float | None:
        """The file's shaft-1 speed as the dimensionless Ω (None when the file gives none)."""
        if self.speed_dimensionless is not None:
            return self.speed_dimensionless
        if self.speed_rad_s is not None:
            from .scales import Scales

            return Scales.of(self.system).speed_dimensionless(self.speed_rad_s)
        return None


def load_system_file(path: str | Path, overrides: dict[str, Any] | None = None) -> SystemFile:
    """Read, validate and build the drive of a TOML system file.

    ``overrides`` (``--set`` on the command line) are applied before validation: preset symbols
    for a preset file, key paths such as ``shafts[1].length`` or ``speed`` for a parts file.
    """
    import os

    from .guards import read_text

    if not isinstance(path, (str, os.PathLike)):
        raise InputError("SYSTEM", type(path).__name__, "a file path (str or os.PathLike)")
    path = Path(path)
    source = path.name
    if not path.exists() and not path.is_symlink():
        raise InputError("SYSTEM", str(path), f"an existing .toml file or one of {sorted(PRESETS)}")
    text = read_text(path, "SYSTEM")  # a regular file of bounded size: never a device or a pipe
    return parse_system_file(text, source, overrides)


def parse_system_file(text: str, source: str = "<string>", overrides: dict[str, Any] | None = None) -> SystemFile:
    """Like :func:`load_system_file`, for TOML text already read (``source`` names it in messages)."""
    import tomllib  # only for files: a preset on the command line reads none

    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError("<document>", None, "valid TOML", f"{source}: invalid TOML: {e}") from None
    except RecursionError:  # arrays or inline tables nested thousands deep: no drive needs that
        raise ConfigError("<document>", None, "TOML nested to a sane depth", f"{source}: invalid TOML: nested too deeply") from None
    rd = _Reader(source)
    if "preset" in doc:
        return _load_preset(rd, doc, overrides or {})
    if overrides:
        for k, v in overrides.items():
            _set_path(rd, doc, k, v)
    return _load_parts(rd, doc)


def _options(rd: _Reader, doc: dict, schema: dict[str, Key]) -> dict[str, Any]:
    out: dict[str, Any] = {"formulation": rd.value(doc, "formulation", "", schema, None)}
    if "speed" in doc and "omega" in doc:
        raise rd.fail("omega", doc["omega"], "given alone (the file also gives speed)")
    out["speed_rad_s"] = rd.value(doc, "speed", "", schema, None)
    out["speed_dimensionless"] = rd.value(doc, "omega", "", schema, None)
    out["basis"] = None
    if "basis" in doc:
        b = rd.check_keys(doc["basis"], "basis", BASIS_KEYS)
        defaults = BasisSizes()
        out["basis"] = BasisSizes(
            bending=rd.value(b, "bending", "basis", BASIS_KEYS, defaults.bending),
            torsion=rd.value(b, "torsion", "basis", BASIS_KEYS, defaults.torsion),
            family=rd.value(b, "family", "basis", BASIS_KEYS, defaults.family),
            axial=rd.value(b, "axial", "basis", BASIS_KEYS, defaults.axial),
            span=rd.value(b, "span", "basis", BASIS_KEYS, defaults.span),
        )
    return out


def _drive_damping(rd: _Reader, doc: dict, system: DriveSystem) -> DriveSystem:
    """The system with the file's ``[damping]`` table (damping of the whole drive), if any."""
    if "damping" not in doc:
        return system
    t = rd.check_keys(doc["damping"], "damping", DRIVE_DAMPING_KEYS)
    kw: dict[str, Any] = {k: rd.value(t, k, "damping", DRIVE_DAMPING_KEYS) for k in ("modal_ratio", "mass_proportional", "stiffness_proportional") if k in t}
    rule = "within [0, 1) (an underdamped mode)"
    if not 0.0 <= kw.get("modal_ratio", 0.0) < 1.0:
        raise rd.fail("damping.modal_ratio", t["modal_ratio"], rule)
    if "modal_ratios" in t:
        raw = t["modal_ratios"]
        if not isinstance(raw, list) or not raw:
            raise rd.fail("damping.modal_ratios", raw, "a non-empty list of damping ratios within [0, 1)")
        kw["modal_ratios"] = tuple(rd.number(z, f"damping.modal_ratios[{k}]", Key("quantity", "")) for k, z in enumerate(raw, start=1))
        for k, z in enumerate(kw["modal_ratios"], start=1):
            if not 0.0 <= z < 1.0:
                raise rd.fail(f"damping.modal_ratios[{k}]", raw[k - 1], rule)
    return _build(rd, lambda: system.with_(damping=DriveDamping(**kw)), {})


def preset_overrides(preset: Preset, values: dict[str, Any], where: Callable[[str], str] = lambda k: f"--set {k}",
                     fail: Callable[..., Exception] | None = None) -> dict[str, float]:  # fmt: skip
    """Convert override values (numbers or unit strings) to SI floats in the units of the preset's table.

    Unknown names are errors with a "did you mean" hint.
    """
    out: dict[str, float] = {}
    for k, raw in values.items():
        if k not in preset.symbols:
            hint = difflib.get_close_matches(k, preset.symbols, n=1)
            rule = f"one of the {preset.source} symbols or K1..K8" + (f" (did you mean {hint[0]!r}?)" if hint else "")
            raise InputError(where(k), k, rule) if fail is None else fail(where(k), k, rule)
        unit = preset.table[k][1].replace(" ", "*") if k in preset.table else ""
        try:
            x = quantity(raw, unit)
        except ValueError as e:
            raise (InputError(where(k), raw, str(e)) if fail is None else fail(where(k), raw, str(e))) from None
        rule = (
            "a finite number" if not math.isfinite(x)
            else f"of a physical magnitude (|value| <= {_MAX_MAGNITUDE:g} in SI units)" if abs(x) > _MAX_MAGNITUDE
            else "> 0" if k in GROUPS and x <= 0
            else None
        )  # fmt: skip
        if rule:
            raise InputError(where(k), raw, rule) if fail is None else fail(where(k), raw, rule)
        if unit == "m" and _is_bare(raw):  # the presets' moduli and springs are the dissertation's toy values: lengths only
            warn_implausible(x, unit, where(k))
        out[k] = x
    return out


_PRESET_ATTRS = {
    "length": "L", "diameter": "d", "youngs_modulus": "E", "shear_modulus": "G", "thickness": "h", "com_offset": "hc",
    "mass": "m", "polar_inertia": "Im", "diametral_inertia_coupled": "Icy", "diametral_inertia_uncoupled": "Icz", "radius": "R",
}  # fmt: skip
_PRESET_COUPLING = {"stiffness": ("km", "kb"), "helix_angle_deg": ("beta_deg", None), "tilt_stiffness": ("KT", None),
                    "twist_stiffness": (None, "KTz"), "center_distance": (None, "C")}  # fmt: skip


def parameter_unit(name: str) -> str:
    """SI unit of a swept parameter: a file key path (``shafts[1].diameter`` -> ``m``) or a preset symbol
    (``km`` -> ``N/m``); ``""`` for a dimensionless group (K1) or a name not known here."""
    m = re.fullmatch(r"(shafts|disks|meshes|belts)\[\d+\]\.(\w+)", name)
    if m:
        key = {"shafts": SHAFT_KEYS, "disks": DISK_KEYS, "meshes": MESH_KEYS, "belts": BELT_KEYS}[m.group(1)].get(m.group(2))
        return key.unit if key is not None and key.kind == "quantity" else ""
    return next((p.table[name][1] for p in PRESETS.values() if name in p.table), "")


def preset_symbol(preset: str, field: str) -> str | None:
    """The preset symbol behind a model field name (``disks.gear1.position`` -> ``a`` for spur-ch2)."""
    parts = field.split(".")
    if len(parts) != 3:
        return None
    group, part, attr = parts
    if group in ("meshes", "belts", "couplings"):
        pair = _PRESET_COUPLING.get(attr)
        return None if pair is None else pair[preset == "belt-ch4"]
    i = part[-1]
    if i not in "12":
        return None
    if attr == "density":
        return "rho"
    if attr == "position":
        return ("a" if i == "1" else "b") if preset == "spur-ch2" else f"L{i}"
    stem = _PRESET_ATTRS.get(attr)
    return f"{stem}{i}" if stem else None


def build_preset(preset: Preset, overrides: dict[str, float], where: Callable[[str], str] = lambda k: f"--set {k}",
                 source: str | None = None):  # fmt: skip
    """``preset.build(**overrides)`` with model errors named by the preset symbol the user set."""
    try:
        return preset.build(**overrides)
    except ArithmeticError as e:  # overflow in derived properties of extreme (but finite) inputs
        names = ", ".join(where(k) for k in overrides) or preset.name
        raise ConfigError(names, None, "finite derived properties", f"{source or preset.name}: {names}: inputs too extreme ({e})") from None
    except InputError as e:
        sym = preset_symbol(preset.name, e.field)
        unit = preset.table[sym][1] if sym in preset.table else _UNIT_OF_ATTR.get(e.field.rsplit(".", 1)[-1], "")
        field = f"{where(sym)} ({e.field})" if sym in overrides else e.field
        value = f"{e.value:g} {unit}".rstrip() if isinstance(e.value, float) else repr(e.value)
        prefix = f"{source}: " if source else f"{preset.name}: "
        raise ConfigError(field, e.value, e.rule, f"{prefix}{field}: must be {e.rule}, got {value}") from None


def check_conditioning(system: DriveSystem) -> None:
    """Refuse drives whose parts are too extreme to solve: one check for files, presets and the API
    (:func:`drivedyn.analysis.check_scales`, which :class:`~drivedyn.Drive` runs on every drive)."""
    from .analysis import check_scales

    check_scales(system)


def _load_preset(rd: _Reader, doc: dict, cli_overrides: dict[str, Any]) -> SystemFile:
    for k in doc:
        if k in PARTS_TOP and k not in PRESET_TOP:
            raise ConfigError(k, k, "absent", f"{rd.source}: {k}: not allowed next to preset = ... (change the preset with [set])")
    rd.check_keys(doc, "", PRESET_TOP)
    name = rd.value(doc, "preset", "", PRESET_TOP)
    preset = PRESETS[name]
    sets = doc.get("set", {})
    if not isinstance(sets, dict):
        raise rd.fail("set", sets, "a table of preset symbols ([set])")
    over = preset_overrides(preset, sets, lambda k: f"set.{k}", rd.fail)
    from_cli = preset_overrides(preset, cli_overrides)
    system = build_preset(preset, over | from_cli, lambda k: f"--set {k}" if k in from_cli else f"set.{k}", rd.source)
    if "name" in doc:
        system = system.with_(name=rd.value(doc, "name", "", PRESET_TOP))
    opts = _options(rd, doc, PRESET_TOP)
    return SystemFile(_drive_damping(rd, doc, system), rd.source, preset=name, **opts)


def _load_parts(rd: _Reader, doc: dict) -> SystemFile:
    rd.check_keys(doc, "", PARTS_TOP)
    shafts_t, disks_t = rd.array(doc, "shafts"), rd.array(doc, "disks")
    meshes_t, belts_t = rd.array(doc, "meshes"), rd.array(doc, "belts")
    if not shafts_t:
        raise rd.missing("shafts", "at least one [[shafts]] table, or preset = \"...\"")
    paths: dict[tuple[str, str], str] = {}  # (model group, part name) -> key path, to map model errors

    shafts = []
    for i, t in enumerate(shafts_t, start=1):
        p = f"shafts[{i}]"
        rd.check_keys(t, p, SHAFT_KEYS)
        name = rd.value(t, "name", p, SHAFT_KEYS, f"shaft{i}")
        _unique(rd, paths, "shafts", name, p)
        paths[("shafts", name)] = p
        shafts.append(_shaft(rd, t, p, name))
    disks = []
    for i, t in enumerate(disks_t, start=1):
        p = f"disks[{i}]"
        rd.check_keys(t, p, DISK_KEYS)
        name = rd.value(t, "name", p, DISK_KEYS, f"disk{i}")
        _unique(rd, paths, "disks", name, p)
        paths[("disks", name)] = p
        disks.append(_disk(rd, t, p, name, shafts))
        rd.radii[name] = disks[-1].radius if "kind" not in t or t["kind"] != "gear" else None
    couplings: list[GearMesh | BeltSpan] = []
    for group, tables, schema in (("meshes", meshes_t, MESH_KEYS), ("belts", belts_t, BELT_KEYS)):
        stem = "mesh" if group == "meshes" else "belt"
        for i, t in enumerate(tables, start=1):
            p = f"{group}[{i}]"
            rd.check_keys(t, p, schema)
            name = rd.value(t, "name", p, schema, stem if i == 1 else f"{stem}{i}")
            _unique(rd, paths, "couplings", name, p)
            paths[(group, name)] = paths[("couplings", name)] = p
            couplings.append(_coupling(rd, group, t, p, name, paths))
    plates = []
    for i, t in enumerate(rd.array(doc, "plates"), start=1):
        p = f"plates[{i}]"
        rd.check_keys(t, p, PLATE_KEYS)
        kw = {k: rd.value(t, k, p, PLATE_KEYS, PLATE_DEFAULTS.get(k, ...)) for k in PLATE_KEYS}
        paths[("plates", kw["disk"])] = p
        plates.append(_build(rd, lambda kw=kw: AnnularPlate(**{k: v for k, v in kw.items() if v is not None}), paths))
    system_name = rd.value(doc, "name", "", PARTS_TOP, Path(rd.source).stem)
    system = _build(rd, lambda: DriveSystem(system_name, tuple(shafts), tuple(disks), tuple(couplings), tuple(plates)), paths)
    system = _drive_damping(rd, doc, system)
    teeth = {n: int(g.teeth) for n, g in rd.geometry.items() if hasattr(g, "teeth")}
    return SystemFile(system, rd.source, **_options(rd, doc, PARTS_TOP), derived=tuple(rd.derived), teeth=teeth)


def _unique(rd: _Reader, paths: dict, group: str, name, p: str) -> None:
    """Names are references (a disk's shaft, a mesh's disks): a second part of one name is refused
    at its own table, before a reference to it is misread (as "not one of the shaft names")."""
    if (group, name) in paths:
        what = {"shafts": "shaft", "disks": "disk", "couplings": "mesh or belt"}[group]
        raise rd.fail(f"{p}.name", name, f"a name no other {what} has ({paths[(group, name)]} is also {name!r})")


def _coupling(rd: _Reader, group: str, t: dict, p: str, name: str, paths: dict) -> GearMesh | BeltSpan:
    schema = MESH_KEYS if group == "meshes" else BELT_KEYS

    def v(k: str, d: Any = ...) -> Any:
        return rd.value(t, k, p, schema, d)

    d1, d2, angle = v("disk_1"), v("disk_2"), v("line_angle_deg", 0.0)
    if group == "meshes":
        gears = [rd.geometry.get(d) for d in (d1, d2)]
        if all(type(g).__name__ == "Gear" for g in gears) and "stiffness" not in t:
            # ISO 6336-1 method B from the two gears' geometry (drivedyn.geometry.gear_mesh)
            from .geometry import gear_mesh, mesh_stiffness

            if "helix_angle_deg" in t:
                raise rd.fail(f"{p}.helix_angle_deg", t["helix_angle_deg"], "absent: the gears' helix_angle sets it")
            opts = {"line_load": v("line_load", None), "center_distance": v("center_distance", None)}
            mesh = _build(rd, lambda: gear_mesh(name, d1, d2, *gears, **opts, tilt_stiffness=v("tilt_stiffness", None), line_angle_deg=angle),
                          paths)  # fmt: skip
            s = mesh_stiffness(*gears, **opts)
            rd.derived.append(f"{p} {name}: ISO 6336-1 method B: c'th = {s.single_theoretical:.4g}, c' = {s.single:.4g}, "
                              f"c_gamma_alpha = {s.mesh_alpha:.4g} N/(mm um), eps_alpha = {s.contact_ratio:.4g}, "
                              f"a_w = {s.center_distance * 1e3:.5g} mm -> stiffness {mesh.stiffness:.4g} N/m (normal), "
                              f"helix {mesh.helix_angle_deg:.4g} deg (base), tilt_stiffness {mesh.tilt_stiffness:.4g} N m/rad")  # fmt: skip
            return mesh
        for k in ("line_load", "center_distance"):
            if k in t:
                raise rd.fail(f"{p}.{k}", t[k], "absent unless both disks are gears by geometry (kind = \"gear\") and stiffness is not given")
        return _build(rd, lambda: GearMesh(name, d1, d2, v("stiffness"), v("helix_angle_deg", 0.0), v("tilt_stiffness", 0.0), angle), paths)
    length = v("free_length", None)
    if "axial_rigidity" in t or (length is None and v("mass_per_length", 0.0) > 0 and "center_distance" in t):
        from .geometry import belt_free_length, belt_span_stiffness

        if "stiffness" in t and "axial_rigidity" in t:
            raise rd.fail(f"{p}.stiffness", t["stiffness"], "absent when axial_rigidity is given (stiffness = EA / free_length)")
        if length is None:
            radii = [rd.radii.get(d) for d in (d1, d2)]
            if None in radii:
                raise rd.missing(f"{p}.free_length", "give it, or center_distance between two disks of this file")
            if "center_distance" not in t:
                raise rd.missing(f"{p}.center_distance", "the free span length follows from it and the pulley radii (or give free_length)")
            length = _build(rd, lambda: belt_free_length(v("center_distance"), *radii, crossed=v("counter_rotating", True)), paths)
    if "axial_rigidity" in t:
        k = _build(rd, lambda: belt_span_stiffness(v("axial_rigidity"), length), paths)
        rd.derived.append(f"{p} {name}: stiffness = EA / free length = {v('axial_rigidity'):.4g} N / {length * 1e3:.5g} mm = {k:.4g} N/m")
    else:
        k = v("stiffness")
    moving = v("mass_per_length", 0.0) > 0
    string = {"free_length": length if moving or "free_length" in t else None, "mass_per_length": v("mass_per_length", 0.0), "tension": v("tension", 0.0)}
    return _build(
        rd, lambda: BeltSpan(name, d1, d2, k, v("twist_stiffness", 0.0), v("center_distance", None), v("counter_rotating", True), angle, **string),
        paths,
    )


DAMPING_KEYS = ("internal_damping", "rayleigh_alpha", "rayleigh_beta")  # a shaft's own damping (model.Shaft)


def _shaft(rd: _Reader, t: dict, p: str, name: str) -> Shaft:
    given = [k for k in CIRCULAR if k in t]
    if given and len(given) < len(CIRCULAR):
        miss = next(k for k in CIRCULAR if k not in t)
        raise rd.missing(f"{p}.{miss}", f"a round shaft needs all of {', '.join(CIRCULAR)}")
    v = lambda k, d=...: rd.value(t, k, p, SHAFT_KEYS, d)
    bearings = {side: _bearing(rd, t.get(side, "rigid"), f"{p}.{side}") for side in ("left_bearing", "right_bearing")}
    if bearings["left_bearing"] is None and bearings["right_bearing"] is None:
        raise rd.fail(f"{p}.right_bearing", "free", "a bearing when left_bearing is 'free' (a free-free shaft floats)")
    length = v("length")
    theory = v("theory", "euler-bernoulli")
    timoshenko = {k: v(k) for k in ("shear_rigidity", "rotary_inertia_per_length") if k in t}
    if given:
        clamped = {"clamped_left": bearings["left_bearing"] is not None, "clamped_right": bearings["right_bearing"] is not None}
        base = _build(rd, lambda: Shaft.circular(name, length, v("diameter"), v("youngs_modulus"), v("shear_modulus"), v("density"),
                                                 **bearings, **clamped, theory=theory, axial=v("axial", False) or "axial_rigidity" in t),
                      {("shafts", name): p})  # fmt: skip
    else:
        if "bending_rigidity" not in t and "bending_rigidity_coupled" not in t:
            raise rd.missing(f"{p}.bending_rigidity", f"give {', '.join(CIRCULAR)} or the section properties")
        ei = v("bending_rigidity", None)
        eic = v("bending_rigidity_coupled", ei)
        if theory == "timoshenko":
            for k in ("shear_rigidity", "rotary_inertia_per_length"):
                if k not in timoshenko:
                    raise rd.missing(f"{p}.{k}", "a Timoshenko shaft given by section properties needs it")
        if v("axial", False) and "axial_rigidity" not in t:
            raise rd.missing(f"{p}.axial_rigidity", "a shaft given by section properties needs E·A for its axial field")
        return _build(rd, lambda: Shaft(name, length, v("mass_per_length"), eic, v("bending_rigidity_uncoupled", ei if ei is not None else eic),
                                        v("torsional_rigidity"), v("polar_inertia_per_length"), **bearings, theory=theory,
                                        **timoshenko, axial_rigidity=v("axial_rigidity", None),
                                        **{k: v(k) for k in DAMPING_KEYS if k in t}), {("shafts", name): p})  # fmt: skip
    # section properties given next to a round section override it (e.g. a stiffer plane)
    changes = {k: v(k) for k in ("mass_per_length", "bending_rigidity_coupled", "bending_rigidity_uncoupled",
                                 "torsional_rigidity", "polar_inertia_per_length", "axial_rigidity") if k in t} | timoshenko  # fmt: skip
    changes |= {k: v(k) for k in DAMPING_KEYS if k in t}
    if "bending_rigidity" in t:
        changes.setdefault("bending_rigidity_coupled", v("bending_rigidity"))
        changes.setdefault("bending_rigidity_uncoupled", v("bending_rigidity"))
    return _build(rd, lambda: base.with_(**changes), {("shafts", name): p}) if changes else base


def _bearing(rd: _Reader, raw: Any, where: str) -> Bearing | None:
    """``"rigid"`` (clamped in bending), ``"pinned"`` (deflection held, slope free), ``"free"`` (no
    bearing) or a table of springs (flexible)."""
    if raw in ("rigid", "pinned"):
        return Bearing(raw)
    if raw == "free":
        return None
    if not isinstance(raw, dict):
        raise rd.fail(where, raw, "'rigid', 'pinned', 'free' or a table of springs such as { stiffness = \"100 MN/m\" }")
    if any(k in raw for k in COEFFICIENT_KEYS):
        ax = {k: raw[k] for k in AXIAL_BEARING_KEYS if k in raw}
        bearing = _coefficient_bearing(rd, {k: x for k, x in raw.items() if k not in ax}, where)
        return _axial_support(rd, ax, where, bearing)
    rd.check_keys(raw, where, BEARING_KEYS)

    def v(k: str, d: Any = ...) -> Any:
        return rd.value(raw, k, where, BEARING_KEYS, d)

    kind = v("kind", "flexible")
    if kind != "flexible":
        extra = [k for k in raw if k not in AXIAL_BEARING_KEYS and k != "kind"]
        if extra:
            raise rd.fail(f"{where}.{extra[0]}", raw[extra[0]], f"absent from a {kind} bearing (springs sit on flexible ones)")
        return _axial_support(rd, {k: x for k, x in raw.items() if k != "kind"}, where, Bearing(kind))

    k = v("stiffness", None)
    kt = v("tilt_stiffness", 0.0)
    if "arm_length" in raw:
        if k is None:
            raise rd.missing(f"{where}.stiffness", "a tensioner arm needs stiffness, its stiffness along the arm")
        for key in ("stiffness_coupled", "stiffness_uncoupled", "damping", "damping_coupled", "damping_uncoupled", "mass_coupled"):
            if key in raw:
                raise rd.fail(f"{where}.{key}", raw[key], "absent for a tensioner arm (arm_stiffness, arm_damping and arm_inertia set it)")
        if "arm_stiffness" not in raw:
            raise rd.missing(f"{where}.arm_stiffness", "a tensioner arm needs its spring about the pivot")
        arm = (v("arm_length"), v("arm_inertia", 0.0), v("arm_stiffness"), v("arm_damping", 0.0))
        bearing = _build(rd, lambda: Bearing.tensioner(*arm, angle_deg=v("angle_deg", 0.0), along_stiffness=k, tilt_stiffness=kt), {})
        return _axial_support(rd, {k: x for k, x in raw.items() if k in AXIAL_BEARING_KEYS}, where, bearing)
    for key in ("arm_inertia", "arm_stiffness", "arm_damping"):
        if key in raw:
            raise rd.missing(f"{where}.arm_length", f"{key} is a tensioner arm's: give arm_length too")
    kc, ku = v("stiffness_coupled", k), v("stiffness_uncoupled", k)
    if kc is None or ku is None:
        raise rd.missing(f"{where}.stiffness", "a flexible bearing needs stiffness (both planes) or stiffness_coupled and _uncoupled")
    c = v("damping", 0.0)
    tilt = (v("tilt_stiffness_uncoupled", kt), v("tilt_stiffness_coupled", kt))
    damping = (v("damping_uncoupled", c), v("damping_coupled", c))
    bearing = _build(rd, lambda: Bearing("flexible", ku, kc, *tilt, v("angle_deg", 0.0), *damping, mass_coupled=v("mass_coupled", 0.0)), {})
    return _axial_support(rd, {k: x for k, x in raw.items() if k in AXIAL_BEARING_KEYS}, where, bearing)


def _axial_support(rd: _Reader, raw: dict, where: str, bearing: Bearing) -> Bearing:
    """The bearing with its axial support from ``axial`` / ``axial_stiffness`` / ``axial_damping``
    (a thrust spring given alone makes it axially flexible)."""
    if not raw:
        return bearing
    rd.check_keys(raw, where, AXIAL_BEARING_KEYS)

    def v(k: str, d: Any = ...) -> Any:
        return rd.value(raw, k, where, AXIAL_BEARING_KEYS, d)

    axial = v("axial", "flexible" if "axial_stiffness" in raw else "free")
    if axial == "flexible" and "axial_stiffness" not in raw:
        raise rd.missing(f"{where}.axial_stiffness", "an axially flexible bearing needs its thrust stiffness")
    paths = {("bearing", k): f"{where}.{k}" for k in AXIAL_BEARING_KEYS}
    return _build(rd, lambda: bearing.with_axial(axial, v("axial_stiffness", 0.0), v("axial_damping", 0.0)), paths)


#: a bearing by its eight coefficients: each a quantity or a list of them, one per speed in ``speeds``
COEFFICIENT_KEYS: dict[str, Key] = {"speeds": _q("rad/s", ">= 0")} | {
    k: _q("N/m" if k[0] == "k" else "N*s/m", "> 0" if k in ("kxx", "kyy") else ">= 0" if k in ("cxx", "cyy") else "any")
    for k in COEFFICIENT_NAMES
}


def _rpm(rd: _Reader, x: Any, where: str) -> float:
    """A speed in rpm: "3000 rpm" read exactly, other units (or an SI number, rad/s) converted."""
    if isinstance(x, str) and x.strip().endswith("rpm"):
        try:
            return float(x.strip()[:-3])
        except ValueError:
            pass
    return rd.number(x, where, COEFFICIENT_KEYS["speeds"]) * 30.0 / math.pi


def _coefficient_bearing(rd: _Reader, raw: dict, where: str) -> Bearing:
    """``{ speeds = ["1000 rpm", "3000 rpm"], kxx = ["120 MN/m", "150 MN/m"], kxy = …, cyy = … }``
    (x: the drive's y direction, the uncoupled plane; y: its z direction, the coupled plane)."""
    rd.check_keys(raw, where, COEFFICIENT_KEYS)

    def values(k: str) -> tuple[float, ...]:
        v = raw.get(k, [] if k == "speeds" else 0.0)
        items = v if isinstance(v, list) else [v]
        return tuple(rd.number(x, f"{where}.{k}" + (f"[{j}]" if isinstance(v, list) else ""), COEFFICIENT_KEYS[k]) for j, x in enumerate(items))

    for k in ("kxx", "kyy"):
        if k not in raw:
            raise rd.missing(f"{where}.{k}", "a bearing by coefficients needs at least kxx and kyy")
    table = {k: values(k) for k in COEFFICIENT_KEYS}
    table.pop("speeds")
    speeds = tuple(_rpm(rd, x, f"{where}.speeds[{j}]") for j, x in enumerate(raw.get("speeds", [])))
    paths = {("bearing", k): f"{where}.{k}" for k in COEFFICIENT_NAMES} | {("bearing", "speeds_rpm"): f"{where}.speeds"}
    return _build(rd, lambda: Bearing.by_coefficients(BearingCoefficients(speeds, **table)), paths)


def _disk(rd: _Reader, t: dict, p: str, name: str, shafts: list[Shaft]) -> Disk:
    v = lambda k, d=...: rd.value(t, k, p, DISK_KEYS, d)
    shaft_names = [s.name for s in shafts]
    shaft = v("shaft", shaft_names[0] if len(shaft_names) == 1 else ...)
    if shaft not in shaft_names:
        hint = difflib.get_close_matches(shaft, shaft_names, n=1)
        raise rd.fail(f"{p}.shaft", shaft, f"one of the shaft names {shaft_names}" + (f" (did you mean {hint[0]!r}?)" if hint else ""))
    if t.get("position") == "tip":
        position = next(s.length for s in shafts if s.name == shaft)
    else:
        position = v("position")
    if "kind" in t:
        return _geometric_disk(rd, t, p, name, shaft, position)
    thickness = v("thickness")
    both = v("diametral_inertia", None)
    icy = v("diametral_inertia_coupled", both)
    icz = v("diametral_inertia_uncoupled", both)
    if icy is None or icz is None:
        side = "diametral_inertia_coupled" if icy is None else "diametral_inertia_uncoupled"
        raise rd.missing(f"{p}.{side}", "give diametral_inertia (both planes) or this key")
    return _build(rd, lambda: Disk(name, shaft, position, thickness, v("com_offset", thickness / 2), v("mass"),
                                   v("polar_inertia"), icy, icz, v("radius")), {("disks", name): p})  # fmt: skip


def _geometric_disk(rd: _Reader, t: dict, p: str, name: str, shaft: str, position: float) -> Disk:
    """A ``kind = "gear" | "pulley" | "disk"`` table: mass and inertias from the geometry."""
    from .geometry import MATERIALS, Gear, Pulley

    v = lambda k, d=...: rd.value(t, k, p, DISK_KEYS, d)
    kind = v("kind")
    allowed = {"name", "shaft", "position", "thickness", "com_offset", "kind", *GEOMETRY_KEYS[kind]}
    for k, raw in t.items():
        if k not in allowed:
            raise rd.fail(f"{p}.{k}", raw, f"absent with kind = {kind!r} (it follows from the geometry; allowed: {', '.join(GEOMETRY_KEYS[kind])})")
    if "material" in t and "density" in t:
        raise rd.fail(f"{p}.density", t["density"], "absent when material is given (or drop material)")
    mat = MATERIALS[v("material", "steel")]
    rho = v("density", mat.density)
    paths = {("disks", name): p}
    # the geometry classes name their fields in SI-suffixed Python; messages name the file's keys
    keys = {"bore_diameter": "inner_diameter" if kind == "disk" else "bore", "pressure_angle_deg": "pressure_angle",
            "helix_angle_deg": "helix_angle", "diameter": "outer_diameter" if kind == "disk" else "diameter"}  # fmt: skip

    def make(build: Callable[[], Any]) -> Any:
        try:
            return build()
        except ConfigError:
            raise
        except InputError as e:
            attr = e.field.rsplit(".", 1)[-1]
            raise rd.fail(f"{p}.{keys.get(attr, attr)}", e.value, e.rule, DISK_KEYS.get(keys.get(attr, attr), _STR).unit) from None

    if kind == "gear":
        geo = make(lambda: Gear(v("module"), v("teeth"), v("face_width"), v("pressure_angle", 20.0), v("helix_angle", 0.0),
                                v("profile_shift", 0.0), v("bore", 0.0), rho, v("youngs_modulus", mat.youngs_modulus),
                                v("addendum_coefficient", 1.0), v("dedendum_coefficient", 1.25), name))  # fmt: skip
    elif kind == "pulley":
        geo = make(lambda: Pulley(v("diameter"), v("width"), v("bore", 0.0), rho, name))
    else:
        geo = make(lambda: Pulley(v("outer_diameter"), v("width"), v("inner_diameter", 0.0), rho, name))
    disk = _build(rd, lambda: geo.disk(name, shaft, position, v("thickness", None)), paths)
    if "com_offset" in t:
        disk = _build(rd, lambda: replace(disk, com_offset=v("com_offset")), paths)
    rd.geometry[name] = geo
    shape = (f"gear z = {geo.teeth}, d = {geo.reference_diameter * 1e3:.5g} mm, da = {geo.tip_diameter * 1e3:.5g} mm, "
             f"df = {geo.root_diameter * 1e3:.5g} mm" if kind == "gear" else f"{kind} D = {geo.diameter * 1e3:.5g} mm")  # fmt: skip
    rd.derived.append(f"{p} {name}: {shape}: mass {disk.mass:.4g} kg, polar_inertia {disk.polar_inertia:.4g} kg m^2, "
                      f"diametral_inertia {disk.diametral_inertia_coupled:.4g} kg m^2, radius {disk.radius * 1e3:.5g} mm")  # fmt: skip
    return disk


_UNIT_OF_ATTR = {
    "length": "m", "position": "m", "thickness": "m", "com_offset": "m", "radius": "m", "diameter": "m",
    "center_distance": "m", "mass": "kg", "stiffness": "N/m", "helix_angle_deg": "deg",
    "axial_stiffness": "N/m", "axial_damping": "N*s/m", "axial_rigidity": "N", "inner_radius": "m", "outer_radius": "m",
}  # fmt: skip


def _build(rd: _Reader, make: Callable[[], Any], paths: dict[tuple[str, str], str]) -> Any:
    """Run a part constructor, turning the model's field names into this file's key paths."""
    try:
        return make()
    except ConfigError:
        raise
    except ArithmeticError as e:  # overflow in derived section properties of extreme inputs
        where = next(iter(paths.values()), "<document>")
        raise rd.fail(where, f"<{type(e).__name__}>", "inputs whose derived properties are finite") from None
    except InputError as e:
        parts = e.field.split(".")
        field = e.field
        if len(parts) >= 2 and (parts[0], parts[1]) in paths:
            field = ".".join([paths[(parts[0], parts[1])], *parts[2:]])
        unit = _UNIT_OF_ATTR.get(parts[-1], "")
        raise rd.fail(field, e.value, e.rule, unit) from None


_PATH_RE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?$")


def _set_path(rd: _Reader, doc: dict, dotted: str, value: Any) -> None:
    """Apply ``--set shafts[1].length=0.5`` to a parsed parts file (1-based array indices)."""
    where = f"--set {dotted}"
    node: Any = doc
    parts = dotted.split(".")
    for n, part in enumerate(parts):
        m = _PATH_RE.match(part)
        if not m:
            raise InputError(where, dotted, "a key path like shafts[1].length or meshes[1].stiffness")
        key, idx = m.group(1), m.group(2)
        last = n == len(parts) - 1
        if idx is not None:
            arr = node.get(key) if isinstance(node, dict) else None
            if not isinstance(arr, list) or not 1 <= int(idx) <= len(arr):
                count = len(arr) if isinstance(arr, list) else 0
                raise InputError(where, dotted, f"an existing table ({key} has {count}, counted from 1)")
            if last:
                raise InputError(where, dotted, "a key path ending in a key, like shafts[1].length")
            node = arr[int(idx) - 1]
        elif last:
            if not isinstance(node, dict):
                raise InputError(where, dotted, "a key path into a table")
            node[key] = value  # unknown keys are caught by validation, with the hint
        else:
            node = node.setdefault(key, {}) if isinstance(node, dict) else None
            if not isinstance(node, dict):
                raise InputError(where, dotted, "a key path into a table")


# --------------------------------------------------------------------------------------------
# templates (drivedyn init)
# --------------------------------------------------------------------------------------------
_DISPLAY = {  # unit of the table -> [(threshold, scale, unit)] largest first
    "m": [(0.1, 1.0, "m"), (0.0, 1e-3, "mm")],
    "Pa": [(1e9, 1e9, "GPa"), (1e6, 1e6, "MPa"), (1e3, 1e3, "kPa"), (0.0, 1.0, "Pa")],
    "N/m": [(1e6, 1e6, "MN/m"), (1e3, 1e3, "kN/m"), (0.0, 1.0, "N/m")],
}


def _fmt(value: float, unit: str) -> str:
    if unit == "deg":
        return f"{value:.12g}"
    for threshold, scale, shown in _DISPLAY.get(unit, [(0.0, 1.0, unit)]):
        if abs(value) >= threshold:
            return f'"{value / scale:.12g} {shown}"'
    raise AssertionError(unit)


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(float(value))  # repr round-trips a float exactly


def _fields_toml(part: Any, skip: tuple[str, ...] = ()) -> list[str]:
    """``key = value`` for every dataclass field of a part (None left out): the loader's keys are the field names."""
    return [f"{f.name} = {_toml(getattr(part, f.name))}" for f in fields(part) if f.name not in skip and getattr(part, f.name) is not None]


def _bearing_toml(b: Bearing | None) -> str:
    if b is None:
        return '"free"'
    axial = [f"axial = {_toml(b.axial)}"] + [f"{k} = {_toml(getattr(b, k))}" for k in ("axial_stiffness", "axial_damping") if getattr(b, k)]
    axial = axial if b.axial != "free" else []
    if b.kind in ("rigid", "pinned"):
        return "{ " + ", ".join([f"kind = {_toml(b.kind)}", *axial]) + " }" if axial else f'"{b.kind}"'
    if b.kind == "coefficients":
        c = b.coefficients
        speeds = "[" + ", ".join(f'"{_toml(x)} rpm"' for x in c.speeds_rpm) + "]"
        return "{ " + ", ".join([f"speeds = {speeds}"] + [f"{k} = [{', '.join(_toml(x) for x in getattr(c, k))}]" for k in COEFFICIENT_NAMES] + axial) + " }"
    return "{ " + ", ".join(_fields_toml(b, skip=("kind", "coefficients", *AXIAL_BEARING_KEYS)) + axial) + " }"


def system_toml(system: DriveSystem, header: str = "") -> str:
    """A TOML parts file (SI numbers, exact to the last bit) that loads back to ``system``.

    Works for any :class:`DriveSystem`; :func:`preset_template` writes the more readable commented
    form for the dissertation's presets.
    """
    out = [f"# {ln}" if ln else "#" for ln in header.splitlines()]
    out += ["# All values in SI units (m, kg, N, Pa, rad/s); units may be written as strings, e.g. \"45 mm\".",
            f"name = {_toml(system.name)}"]  # fmt: skip
    for s in system.shafts:
        out += ["", "[[shafts]]", *_fields_toml(s, skip=("left_bearing", "right_bearing"))]
        out += [f"left_bearing = {_bearing_toml(s.left_bearing)}", f"right_bearing = {_bearing_toml(s.right_bearing)}"]
    for d in system.disks:
        out += ["", "[[disks]]", *_fields_toml(d)]
    for c in system.couplings:
        out += ["", "[[meshes]]" if isinstance(c, GearMesh) else "[[belts]]", *_fields_toml(c)]
    for p in system.plates:
        out += ["", "[[plates]]", *[f"{f.name} = {getattr(p, f.name)}" if f.name in ("nodal_diameters", "radial_size") else ln
                                    for f, ln in zip(fields(p), _fields_toml(p), strict=True)]]  # fmt: skip
    dd = system.damping
    if dd:
        out += ["", "[damping]"] + [f"{k} = {_toml(getattr(dd, k))}" for k in ("modal_ratio", "mass_proportional", "stiffness_proportional") if getattr(dd, k)]
        out += [f"modal_ratios = [{', '.join(_toml(z) for z in dd.modal_ratios)}]"] if dd.modal_ratios else []
    return "\n".join(out) + "\n"


def preset_template(name: str) -> str:
    """A commented TOML parts file that builds the same drive as preset ``name``."""
    preset = PRESETS[name]
    if name not in ("spur-ch2", "helical-ch3", "belt-ch4"):
        head = f"drivedyn system file: preset {name} ({preset.source}).\nEdit freely; check with `drivedyn check FILE`."
        return system_toml(preset.build(), head)
    tab = preset.table
    p = {k: v[0] for k, v in tab.items()}
    tip = name != "spur-ch2"

    def line(key: str, symbol: str) -> str:
        value, unit, what = tab[symbol]
        return f"{key + ' = ' + _fmt(value, unit):<42}  # {symbol}: {what}"

    titles = {
        "spur-ch2": "spur gear pair mid-span on two clamped-clamped shafts (Chapter 2, Table 2.3)",
        "helical-ch3": "helical gear pair at the tips of two spinning cantilever shafts (Chapter 3, Table 3.2)",
        "belt-ch4": "belt span between pulleys at the tips of two spinning cantilever shafts (Chapter 4, Table 4.2)",
    }
    out = [
        f"# drivedyn system file: {titles[name]}",
        "# Nominal data of S. Chowdhury (OSU 2010).  Edit freely; check with `drivedyn check FILE`.",
        '# Values are SI numbers or quantities with units: "45 mm", "200 GPa", "47 MN/m", "3000 rpm".',
        "# Plane convention: 'coupled' is the plane of the mesh line of action / belt strand (v, z),",
        "# 'uncoupled' the other bending plane (u, y).  Tables of an array count from 1 in messages.",
        "",
        f'name = "{name}"',
        f'{"formulation = " + chr(34) + "inertial" + chr(34):<42}  # or "dissertation": rotating-frame equations as printed',
        '# speed = "3000 rpm"                        # shaft-1 speed; or omega = 0.2 (dimensionless)',
        "",
        "# [basis]                                   # basis functions per field and shaft segment",
        "# bending = 24",
        "# torsion = 14",
    ]
    disk_word = "pulley" if name == "belt-ch4" else "gear"
    for i in (1, 2):
        out += [
            "",
            "[[shafts]]",
            f'name = "shaft{i}"',
            line("length", f"L{i}"),
            line("diameter", f"d{i}"),
            line("youngs_modulus", f"E{i}"),
            line("shear_modulus", f"G{i}"),
            line("density", "rho"),
            f'{"left_bearing = " + chr(34) + "rigid" + chr(34):<42}  # rigid: clamped in bending, free in torsion',
            f'{"right_bearing = " + chr(34) + ("free" if tip else "rigid") + chr(34):<42}  # "free" for a cantilever',
        ]
    for i in (1, 2):
        pos = '"tip"' if tip else _fmt(p["a" if i == 1 else "b"], "m")
        where = "at the free end" if tip else f"{'a' if i == 1 else 'b'}: station of the left face"
        out += [
            "",
            "[[disks]]",
            f'name = "{disk_word}{i}"',
            f'shaft = "shaft{i}"',
            f"{'position = ' + pos:<42}  # {where}",
            line("thickness", f"h{i}"),
            line("com_offset", f"hc{i}"),
            line("mass", f"m{i}"),
            line("polar_inertia", f"Im{i}"),
            line("diametral_inertia_coupled", f"Icy{i}"),
            line("diametral_inertia_uncoupled", f"Icz{i}"),
            line("radius", f"R{i}"),
        ]
    if name == "belt-ch4":
        out += ["", "[[belts]]", 'name = "belt"', 'disk_1 = "pulley1"', 'disk_2 = "pulley2"',
                line("stiffness", "kb"), line("twist_stiffness", "KTz"), line("center_distance", "C")]  # fmt: skip
    else:
        out += ["", "[[meshes]]", 'name = "mesh"', 'disk_1 = "gear1"', 'disk_2 = "gear2"', line("stiffness", "km")]
        if name == "helical-ch3":
            out += [line("helix_angle_deg", "beta_deg") + " (not stated in the text)", line("tilt_stiffness", "KT")]
        else:
            out += [f"{'helix_angle_deg = 0':<42}  # spur", f"{'tilt_stiffness = 0':<42}  # N m/rad"]
    return "\n".join(out) + "\n"
