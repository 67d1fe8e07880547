"""Disks, gears, pulleys and belt spans from their geometry (SI units throughout).

A :class:`Gear` (normal module, teeth, face width, pressure and helix angles, profile shift, bore,
material) gives its reference, base, tip and root diameters, the mass and inertias of its blank
and, paired with a second gear, the mesh stiffness of ISO 6336-1 method B (:func:`mesh_stiffness`,
clause 9.3: single stiffness c′ and mesh stiffness cγα, cγβ).  A :class:`Pulley` (or any plain
disk) gives mass and inertias from its diameters, width and density; :func:`belt_span_stiffness`
turns a belt's EA and the free span length (from the tangent geometry of two pulleys) into the
longitudinal spring of a :class:`~drivedyn.model.BeltSpan`.

Every object builds the model's parts (:class:`~drivedyn.model.Disk`,
:class:`~drivedyn.model.GearMesh`), so a drive given by geometry is solved exactly like one given
by masses and stiffnesses.  See docs/theory.md ("Gears by geometry") for the method and clauses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .errors import InputError, require_nonnegative, require_positive, require_range
from .model import Disk, GearMesh

__all__ = [
    "MATERIALS",
    "Gear",
    "Material",
    "MeshStiffness",
    "Pulley",
    "belt_free_length",
    "belt_span_stiffness",
    "gear_mesh",
    "mesh_stiffness",
]


@dataclass(frozen=True)
class Material:
    """Density (kg/m³) and Young's modulus (Pa) of a gear or pulley material."""

    name: str
    density: float
    youngs_modulus: float


#: ISO 6336-1 takes E_st = 206 GPa as the steel reference of the single stiffness
STEEL_MODULUS = 206e9
MATERIALS = {
    "steel": Material("steel", 7850.0, STEEL_MODULUS),
    "cast-iron": Material("cast-iron", 7200.0, 118e9),  # grey cast iron, typical values
    "aluminium": Material("aluminium", 2700.0, 70e9),
}


def _si(field_name: str, value, unit: str):
    """A quantity string ("3 mm", "20 deg", "210 GPa") as an SI float; other values unchanged."""
    if not isinstance(value, str):
        return value
    from .config import quantity

    try:
        return quantity(value, unit)
    except ValueError as e:
        raise InputError(field_name, value, str(e)) from None


def _convert(part, units: dict[str, str]) -> None:
    """Replace quantity strings in a frozen dataclass's fields by SI floats (before validation)."""
    for attr, unit in units.items():
        object.__setattr__(part, attr, _si(f"disks.{part.name}.{attr}", getattr(part, attr), unit))


_GEAR_UNITS = {"module": "m", "face_width": "m", "pressure_angle_deg": "deg", "helix_angle_deg": "deg", "bore_diameter": "m",
               "density": "kg/m^3", "youngs_modulus": "Pa"}  # fmt: skip
_PULLEY_UNITS = {"diameter": "m", "width": "m", "bore_diameter": "m", "density": "kg/m^3"}


def _blank(outer: float, inner: float, width: float, density: float) -> tuple[float, float, float]:
    """Mass, polar and diametral (about the centre of mass) inertia of a hollow cylinder."""
    mass = density * math.pi / 4 * (outer**2 - inner**2) * width
    polar = mass * (outer**2 + inner**2) / 8
    diametral = mass * ((outer**2 + inner**2) / 16 + width**2 / 12)
    return mass, polar, diametral


def _involute(a: float) -> float:
    return math.tan(a) - a


def _inverse_involute(value: float) -> float:
    """The angle a in (0, π/2) with tan a − a = value (Newton from a cube-root start)."""
    a = (3 * value) ** (1 / 3) if value > 0 else 0.0
    for _ in range(60):
        step = (_involute(a) - value) / math.tan(a) ** 2
        a -= step
        if abs(step) < 1e-15:
            break
    return a


@dataclass(frozen=True)
class Gear:
    """An external involute gear with a solid blank (lengths in m, angles in degrees).

    ``profile_shift`` is the coefficient x (shift / module); ``addendum_coefficient`` and
    ``dedendum_coefficient`` are haP/mn and hfP/mn of the basic rack (1 and 1.25: ISO 53 profile A).
    The blank is taken as a cylinder of the mean tooth diameter dm = (da + df)/2 (the diameter
    ISO 6336-1 uses for the gear mass in its dynamic factor, 6.5.9) less the bore.  Lengths,
    angles, density and modulus may be quantity strings: ``Gear("3 mm", 31, "30 mm")``.
    """

    module: float
    teeth: int
    face_width: float
    pressure_angle_deg: float = 20.0
    helix_angle_deg: float = 0.0
    profile_shift: float = 0.0
    bore_diameter: float = 0.0
    density: float = 7850.0
    youngs_modulus: float = STEEL_MODULUS
    addendum_coefficient: float = 1.0
    dedendum_coefficient: float = 1.25
    name: str = field(default="gear", compare=False)

    def __post_init__(self) -> None:
        _convert(self, _GEAR_UNITS)
        p = f"disks.{self.name}"
        require_positive(f"{p}.module", self.module)
        if isinstance(self.teeth, bool) or not isinstance(self.teeth, int) or self.teeth < 5:
            raise InputError(f"{p}.teeth", self.teeth, "an integer >= 5")
        require_positive(f"{p}.face_width", self.face_width)
        require_range(f"{p}.pressure_angle_deg", self.pressure_angle_deg, 10.0, 35.0)
        require_range(f"{p}.helix_angle_deg", self.helix_angle_deg, 0.0, 45.0)
        require_range(f"{p}.profile_shift", self.profile_shift, -1.0, 2.0)
        require_nonnegative(f"{p}.bore_diameter", self.bore_diameter)
        require_positive(f"{p}.density", self.density)
        require_positive(f"{p}.youngs_modulus", self.youngs_modulus)
        require_range(f"{p}.addendum_coefficient", self.addendum_coefficient, 0.5, 1.5)
        require_range(f"{p}.dedendum_coefficient", self.dedendum_coefficient, 1.0, 1.6)
        if self.root_diameter <= 0:
            raise InputError(f"{p}.profile_shift", self.profile_shift, f"large enough for a positive root diameter (z = {self.teeth})")
        if self.bore_diameter >= self.root_diameter:
            raise InputError(f"{p}.bore_diameter", self.bore_diameter, f"< the root diameter ({self.root_diameter * 1e3:.4g} mm)")
        if self.tip_diameter <= self.base_diameter:
            raise InputError(f"{p}.profile_shift", self.profile_shift, "large enough for a tip outside the base circle")

    # -- geometry (ISO 21771 / ISO 53 relations) -----------------------------------------------
    @property
    def helix_angle(self) -> float:
        return math.radians(self.helix_angle_deg)

    @property
    def transverse_pressure_angle(self) -> float:
        """αt, rad: tan αt = tan αn / cos β."""
        return math.atan(math.tan(math.radians(self.pressure_angle_deg)) / math.cos(self.helix_angle))

    @property
    def base_helix_angle(self) -> float:
        """βb, rad: tan βb = tan β · cos αt."""
        return math.atan(math.tan(self.helix_angle) * math.cos(self.transverse_pressure_angle))

    @property
    def reference_diameter(self) -> float:
        """d = z·mn / cos β (the pitch diameter of an unshifted pair)."""
        return self.teeth * self.module / math.cos(self.helix_angle)

    @property
    def base_diameter(self) -> float:
        return self.reference_diameter * math.cos(self.transverse_pressure_angle)

    @property
    def tip_diameter(self) -> float:
        """da = d + 2·mn·(haP* + x) (no tip shortening)."""
        return self.reference_diameter + 2 * self.module * (self.addendum_coefficient + self.profile_shift)

    @property
    def root_diameter(self) -> float:
        """df = d − 2·mn·(hfP* − x)."""
        return self.reference_diameter - 2 * self.module * (self.dedendum_coefficient - self.profile_shift)

    @property
    def mean_diameter(self) -> float:
        return 0.5 * (self.tip_diameter + self.root_diameter)

    @property
    def virtual_teeth(self) -> float:
        """zn = z / (cos²βb · cos β), ISO 6336-1 9.3.2."""
        return self.teeth / (math.cos(self.base_helix_angle) ** 2 * math.cos(self.helix_angle))

    @property
    def base_radius(self) -> float:
        return 0.5 * self.base_diameter

    # -- inertia ---------------------------------------------------------------------------------
    @property
    def inertia(self) -> tuple[float, float, float]:
        """(mass kg, polar kg m², diametral kg m² about the centre of mass)."""
        return _blank(self.mean_diameter, self.bore_diameter, self.face_width, self.density)

    def disk(self, name: str, shaft: str, position: float, thickness: float | None = None) -> Disk:
        """The gear as a rigid :class:`~drivedyn.model.Disk` (radius: the base radius).

        ``thickness`` defaults to the face width; 0 makes it a point disk (mass and inertias kept).
        """
        m, ip, idia = self.inertia
        h = self.face_width if thickness is None else thickness
        return Disk(name, shaft, position, h, h / 2, m, ip, idia, idia, self.base_radius)


@dataclass(frozen=True)
class Pulley:
    """A pulley or plain disk: a hollow cylinder of ``diameter`` (m; the pitch diameter of a
    pulley), ``width`` and ``bore_diameter``, of ``density`` (kg/m³)."""

    diameter: float
    width: float
    bore_diameter: float = 0.0
    density: float = 7850.0
    name: str = field(default="pulley", compare=False)

    def __post_init__(self) -> None:
        _convert(self, _PULLEY_UNITS)
        p = f"disks.{self.name}"
        require_positive(f"{p}.diameter", self.diameter)
        require_positive(f"{p}.width", self.width)
        require_nonnegative(f"{p}.bore_diameter", self.bore_diameter)
        require_positive(f"{p}.density", self.density)
        if self.bore_diameter >= self.diameter:
            raise InputError(f"{p}.bore_diameter", self.bore_diameter, f"< the outer diameter ({self.diameter * 1e3:.4g} mm)")

    @property
    def inertia(self) -> tuple[float, float, float]:
        return _blank(self.diameter, self.bore_diameter, self.width, self.density)

    def disk(self, name: str, shaft: str, position: float, thickness: float | None = None) -> Disk:
        m, ip, idia = self.inertia
        h = self.width if thickness is None else thickness
        return Disk(name, shaft, position, h, h / 2, m, ip, idia, idia, 0.5 * self.diameter)


# --------------------------------------------------------------------------------------------
# ISO 6336-1 method B: single stiffness c′ and mesh stiffness cγ (clause 9.3)
# --------------------------------------------------------------------------------------------
#: coefficients C1…C9 of the minimum flexibility q′ of a tooth pair (ISO 6336-1, 9.3.2.1 table)
Q_COEFFICIENTS = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)
THEORETICAL_CORRECTION = 0.8  # CM (9.3.2.2)


@dataclass(frozen=True)
class MeshStiffness:
    """ISO 6336-1 method-B stiffness of a gear pair; per unit face width in N/(mm·µm).

    ``transverse_stiffness`` (N/m) is cγα·b along the transverse line of action (the stiffness
    ISO uses with the transverse base radii for the mesh resonance, 6.5.9);
    ``normal_stiffness`` = transverse_stiffness / cos²βb is the spring along the tooth normal
    that :class:`~drivedyn.model.GearMesh` takes (its δ carries cos βb of the transverse
    motion).
    """

    single_theoretical: float  # c′th = 1/q′
    single: float  # c′
    mesh_alpha: float  # cγα
    mesh_beta: float  # cγβ
    contact_ratio: float  # εα
    overlap_ratio: float  # εβ
    face_width: float  # m, b (the common face width)
    center_distance: float  # m, a_w
    working_pressure_angle_deg: float  # αwt
    base_helix_angle_deg: float  # βb
    factors: dict  # CM, CR, CB, cos β, material (E/E_st), load

    @property
    def transverse_stiffness(self) -> float:
        return self.mesh_alpha * self.face_width * 1e9  # N/(mm·µm)·m = 1e9 N/m per (N/(mm·µm)·m)

    @property
    def normal_stiffness(self) -> float:
        return self.transverse_stiffness / math.cos(math.radians(self.base_helix_angle_deg)) ** 2


def mesh_stiffness(gear_1: Gear, gear_2: Gear, *, line_load: float | None = None, center_distance: float | None = None,
                   where: str = "meshes.mesh") -> MeshStiffness:  # fmt: skip
    """Single and mesh stiffness of an external pair by ISO 6336-1 method B (clause 9.3).

    ``line_load`` is Ft·KA/b in N/m (None: at or above 100 N/mm, where the standard applies no
    load correction); ``center_distance`` defaults to the zero-backlash distance of the profile
    shifts.  The pinion (index 1 of the standard's q′) is the gear with fewer teeth.  Both may be
    quantity strings ("60 N/mm", "500 mm").
    """
    line_load = _si(f"{where}.line_load", line_load, "N/m")
    center_distance = _si(f"{where}.center_distance", center_distance, "m")
    for attr, rule in (("module", "m"), ("pressure_angle_deg", "deg"), ("helix_angle_deg", "deg")):
        a, b = getattr(gear_1, attr), getattr(gear_2, attr)
        if not math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-12):
            raise InputError(f"{where}.{attr}", (a, b), f"equal on both gears (got {a:g} and {b:g} {rule})")
    p, w = (gear_1, gear_2) if gear_1.teeth <= gear_2.teeth else (gear_2, gear_1)
    x1, x2 = p.profile_shift, w.profile_shift
    if not -0.5 <= x1 + x2 <= 2.0:
        raise InputError(f"{where}.profile_shift", x1 + x2, "a sum x1 + x2 within [-0.5, 2] (the range of ISO 6336-1's q′)")
    an = math.radians(p.pressure_angle_deg)
    beta = p.helix_angle
    at = p.transverse_pressure_angle
    # working pressure angle and centre distance (ISO 21771): inv αwt = inv αt + 2 tan αn (x1 + x2)/(z1 + z2)
    a0 = 0.5 * (p.reference_diameter + w.reference_diameter)
    if center_distance is None:
        awt = _inverse_involute(_involute(at) + 2 * math.tan(an) * (x1 + x2) / (p.teeth + w.teeth))
        aw = a0 * math.cos(at) / math.cos(awt)
    else:
        aw = require_positive(f"{where}.center_distance", center_distance)
        ratio = a0 * math.cos(at) / aw
        if not 0 < ratio < 1:
            raise InputError(f"{where}.center_distance", aw, f"> the base-circle sum {a0 * math.cos(at) * 1e3:.4g} mm")
        awt = math.acos(ratio)
    pbt = math.pi * p.module * math.cos(at) / math.cos(beta)
    ga = 0.5 * (math.sqrt(p.tip_diameter**2 - p.base_diameter**2) + math.sqrt(w.tip_diameter**2 - w.base_diameter**2)) - aw * math.sin(awt)
    eps_a = ga / pbt
    if not eps_a >= 1.0:
        raise InputError(f"{where}.contact_ratio", round(eps_a, 4), ">= 1 (the teeth must stay in contact; check profile shifts and centre distance)")
    b = min(p.face_width, w.face_width)
    eps_b = b * math.sin(beta) / (math.pi * p.module)

    c = Q_COEFFICIENTS
    zn1, zn2 = p.virtual_teeth, w.virtual_teeth
    q = c[0] + c[1] / zn1 + c[2] / zn2 + c[3] * x1 + c[4] * x1 / zn1 + c[5] * x2 + c[6] * x2 / zn2 + c[7] * x1**2 + c[8] * x2**2
    c_th = 1.0 / q
    c_b = sum((1 + 0.5 * (1.2 - g.dedendum_coefficient)) * (1 - 0.02 * (20.0 - g.pressure_angle_deg)) for g in (p, w)) / 2
    e1, e2 = p.youngs_modulus, w.youngs_modulus
    factors = {
        "CM": THEORETICAL_CORRECTION,
        "CR": 1.0,  # solid blanks
        "CB": c_b,
        "cos_beta": math.cos(beta),
        "material": 2 * e1 * e2 / (e1 + e2) / STEEL_MODULUS,
        "load": 1.0,
    }
    if line_load is not None:
        per_mm = require_positive(f"{where}.line_load", line_load) * 1e-3  # N/mm
        factors["load"] = min(per_mm / 100.0, 1.0) ** 0.25
    c1 = c_th * math.prod(factors.values())
    c_ga = c1 * (0.75 * eps_a + 0.25)
    return MeshStiffness(c_th, c1, c_ga, 0.85 * c_ga, eps_a, eps_b, b, aw, math.degrees(awt), math.degrees(p.base_helix_angle), factors)


def gear_mesh(name: str, disk_1: str, disk_2: str, gear_1: Gear, gear_2: Gear, *, line_load: float | None = None,
              center_distance: float | None = None, tilt_stiffness: float | None = None,
              line_angle_deg: float = 0.0) -> GearMesh:  # fmt: skip
    """A :class:`~drivedyn.model.GearMesh` with the ISO 6336-1 stiffness of the pair.

    The mesh spring is the normal stiffness cγα·b / cos²βb along the tooth normal, its helix
    angle the base helix angle βb (the angle of the contact normal in the plane of action).  The
    tilt spring defaults to cγα·b·b²/12 / cos²βb: the same stiffness spread uniformly over the face
    width resists a relative tilt of the two gears in the plane of action.
    """
    s = mesh_stiffness(gear_1, gear_2, line_load=line_load, center_distance=center_distance, where=f"meshes.{name}")
    k = s.normal_stiffness
    kt = k * s.face_width**2 / 12 if tilt_stiffness is None else tilt_stiffness
    return GearMesh(name, disk_1, disk_2, k, s.base_helix_angle_deg, kt, line_angle_deg)


# --------------------------------------------------------------------------------------------
# belts
# --------------------------------------------------------------------------------------------
def belt_free_length(center_distance: float, radius_1: float, radius_2: float, crossed: bool = False) -> float:
    """Length of one straight span between two pulleys on their common tangent.

    Open belt: √(C² − (r1 − r2)²); crossed belt (the pulleys counter-rotate): √(C² − (r1 + r2)²).
    """
    c = require_positive("belts.center_distance", _si("belts.center_distance", center_distance, "m"))
    radius_1, radius_2 = _si("belts.radius_1", radius_1, "m"), _si("belts.radius_2", radius_2, "m")
    d = radius_1 + radius_2 if crossed else radius_1 - radius_2
    if not c > abs(d):
        rule = "> r1 + r2 (a crossed span)" if crossed else "> |r1 − r2|"
        raise InputError("belts.center_distance", c, f"{rule} = {abs(d):g} m")
    return math.sqrt(c**2 - d**2)


def belt_span_stiffness(axial_rigidity: float, free_length: float) -> float:
    """Longitudinal stiffness EA / L (N/m) of a free belt span of length L (m)."""
    ea = require_positive("belts.axial_rigidity", _si("belts.axial_rigidity", axial_rigidity, "N"))
    return ea / require_positive("belts.free_length", _si("belts.free_length", free_length, "m"))

