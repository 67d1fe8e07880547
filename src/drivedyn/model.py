"""Parts of a drive and the system they compose, in SI units.

A drive is a set of parallel shafts (continuous Euler–Bernoulli beams in two bending planes plus
St-Venant torsion), rigid disks (gears, pulleys) fixed on them, bearings (rigid or flexible) at the shaft ends
and coupling springs between disks (gear meshes, belt spans).  Every part validates its own
inputs and names the field that is wrong.

Plane convention (the dissertation's): ``v`` is the *coupled* plane, the one containing the mesh
line of action or the belt strand (z direction); ``u`` is the *uncoupled* plane (y direction).
"""

from __future__ import annotations

import bisect
import itertools
import math
from dataclasses import dataclass, field, replace
from typing import Literal

from .errors import InputError, require_finite, require_nonnegative, require_positive, require_range

__all__ = ["AnnularPlate", "Bearing", "BearingCoefficients", "BeltSpan", "Coupling", "Disk", "DriveDamping", "DriveSystem", "GearMesh", "Shaft"]


COEFFICIENT_NAMES = ("kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy")


@dataclass(frozen=True)
class BearingCoefficients:
    """Eight linearised bearing coefficients, tabulated against the journal speed (as fluid-film
    bearing vendors give them), linearly interpolated between the speeds and held constant beyond.

    Bearing axes: ``x`` is the drive's y direction (the "uncoupled" plane, u) and ``y`` its z
    direction (the "coupled" plane, v); the shaft spins from x towards y at positive speed.  The
    force on the journal is −[[kxx, kxy], [kyx, kyy]]·[u; v] − [[cxx, cxy], [cyx, cyy]]·[u̇; v̇]
    (N/m, N s/m).  Cross-coupled stiffness kxy ≠ kyx is circulatory: it feeds forward whirl and
    drives instability (a forward mode at ω loses stability near kxy − kyx ≈ 2·c·ω).
    ``speeds_rpm`` may be empty when every coefficient is a single value.
    """

    speeds_rpm: tuple[float, ...]
    kxx: tuple[float, ...]
    kxy: tuple[float, ...]
    kyx: tuple[float, ...]
    kyy: tuple[float, ...]
    cxx: tuple[float, ...]
    cxy: tuple[float, ...]
    cyx: tuple[float, ...]
    cyy: tuple[float, ...]

    def __post_init__(self) -> None:
        n = max(len(self.speeds_rpm), 1)
        sp = [require_nonnegative("bearing.speeds_rpm", v) for v in self.speeds_rpm]
        if any(b <= a for a, b in itertools.pairwise(sp)):
            raise InputError("bearing.speeds_rpm", list(self.speeds_rpm), "strictly increasing speeds")
        for name in COEFFICIENT_NAMES:
            vals = getattr(self, name)
            if len(vals) not in (1, n):
                raise InputError(f"bearing.{name}", list(vals), f"one value or one per speed ({n})")
            for v in vals:
                if name in ("kxx", "kyy"):
                    require_positive(f"bearing.{name}", v)
                elif name in ("cxx", "cyy"):
                    require_nonnegative(f"bearing.{name}", v)
                else:
                    require_finite(f"bearing.{name}", v)

    @classmethod
    def constant(cls, kxx, kyy, kxy=0.0, kyx=0.0, cxx=0.0, cyy=0.0, cxy=0.0, cyx=0.0) -> BearingCoefficients:
        """Speed-independent coefficients."""
        return cls((), (kxx,), (kxy,), (kyx,), (kyy,), (cxx,), (cxy,), (cyx,), (cyy,))

    def at(self, rpm: float) -> tuple[list[list[float]], list[list[float]]]:
        """(K, C) 2×2 in bearing axes at journal speed ``rpm`` (absolute value; interpolated)."""
        sp, x = self.speeds_rpm, abs(rpm)
        j = min(max(bisect.bisect_right(sp, x), 1), max(len(sp) - 1, 1))  # segment sp[j-1]..sp[j]
        t = min(max((x - sp[j - 1]) / (sp[j] - sp[j - 1]), 0.0), 1.0) if len(sp) > 1 else 0.0

        def value(name: str) -> float:
            vals = getattr(self, name)
            return float(vals[0]) if len(vals) == 1 else float(vals[j - 1] + t * (vals[j] - vals[j - 1]))

        k = [[value("kxx"), value("kxy")], [value("kyx"), value("kyy")]]
        c = [[value("cxx"), value("cxy")], [value("cyx"), value("cyy")]]
        return k, c


@dataclass(frozen=True)
class Bearing:
    """A support at a shaft end; torsion is always free.

    ``rigid``: bending clamped (w = w' = 0), the dissertation's bearings.
    ``pinned``: deflection held, slope free (w = 0): a simple support, imposed exactly by the
    basis functions (no penalty spring).
    ``coefficients``: eight speed-dependent stiffness and damping coefficients
    (:class:`BearingCoefficients`, e.g. a fluid-film bearing), cross-coupling included.
    ``flexible``: linear springs on the end deflection in each plane (N/m) and, optionally, on
    the end slope (N m/rad) and viscous dampers beside the translational springs (N s/m) — the
    bearing flexibility of the dissertation's §5.2.1.  With
    ``angle_deg`` the "coupled" springs act along n = (sin a, cos a) in the y–z plane and the
    "uncoupled" ones along (cos a, −sin a), e.g. a tensioner arm stiff along the arm only.
    ``mass_coupled`` is a mass that moves with the journal along the "coupled" direction only: the
    inertia I/l² of a pivoted arm of length l carrying the journal (:meth:`Bearing.tensioner`).

    ``axial`` (any kind; used only on a shaft with an axial field, ``Shaft.axial_rigidity``):
    ``"free"`` (a floating bearing, the default), ``"rigid"`` (the shaft end held axially: a = 0)
    or ``"flexible"``: a thrust spring ``axial_stiffness`` (N/m) on the end's axial displacement,
    with an optional viscous damper ``axial_damping`` (N s/m) — the locating bearing of §5.2.3.
    """

    kind: Literal["rigid", "pinned", "flexible", "coefficients"] = "rigid"
    stiffness_uncoupled: float = 0.0  # N/m, on u (y direction)
    stiffness_coupled: float = 0.0  # N/m, on v (z direction)
    tilt_stiffness_uncoupled: float = 0.0  # N m/rad, on u'
    tilt_stiffness_coupled: float = 0.0  # N m/rad, on v'
    angle_deg: float = 0.0  # principal axes turned from (y, z) by this angle (from z towards y)
    damping_uncoupled: float = 0.0  # N s/m, viscous damper beside the "uncoupled" spring
    damping_coupled: float = 0.0  # N s/m, viscous damper beside the "coupled" spring
    coefficients: BearingCoefficients | None = None  # kind "coefficients" only
    mass_coupled: float = 0.0  # kg, moving with the journal along the "coupled" direction (a tensioner arm)
    axial: Literal["free", "rigid", "flexible"] = "free"  # axial support of the shaft end
    axial_stiffness: float = 0.0  # N/m, thrust spring (axial = "flexible")
    axial_damping: float = 0.0  # N s/m, beside the thrust spring (axial = "flexible")

    def __post_init__(self) -> None:
        if self.axial not in ("free", "rigid", "flexible"):
            raise InputError("bearing.axial", self.axial, "'free', 'rigid' or 'flexible'")
        if self.axial == "flexible":
            require_positive("bearing.axial_stiffness", self.axial_stiffness)
        for attr in ("axial_stiffness", "axial_damping"):
            if require_nonnegative(f"bearing.{attr}", getattr(self, attr)) and self.axial != "flexible":
                raise InputError(f"bearing.{attr}", getattr(self, attr), "0 unless axial = 'flexible' (a thrust spring and damper sit on axially flexible bearings)")
        if self.kind not in ("rigid", "pinned", "flexible", "coefficients"):
            raise InputError("bearing.kind", self.kind, "'rigid', 'pinned', 'flexible' or 'coefficients'")
        if (self.kind == "coefficients") != isinstance(self.coefficients, BearingCoefficients):
            raise InputError("bearing.coefficients", self.coefficients, "a BearingCoefficients table exactly when kind = 'coefficients'")
        if self.kind != "flexible":
            for attr in ("stiffness_uncoupled", "stiffness_coupled", "tilt_stiffness_uncoupled", "tilt_stiffness_coupled"):
                if getattr(self, attr):
                    raise InputError(f"bearing.{attr}", getattr(self, attr), f"0 for a {self.kind} bearing (springs sit on flexible ones)")
        if self.kind == "flexible":
            require_positive("bearing.stiffness_uncoupled", self.stiffness_uncoupled)
            require_positive("bearing.stiffness_coupled", self.stiffness_coupled)
            require_nonnegative("bearing.tilt_stiffness_uncoupled", self.tilt_stiffness_uncoupled)
            require_nonnegative("bearing.tilt_stiffness_coupled", self.tilt_stiffness_coupled)
        require_range("bearing.angle_deg", self.angle_deg, -180.0, 180.0)
        for attr in ("damping_uncoupled", "damping_coupled"):
            if require_nonnegative(f"bearing.{attr}", getattr(self, attr)) and self.kind != "flexible":
                raise InputError(f"bearing.{attr}", getattr(self, attr), "0 for a rigid bearing (dampers sit on flexible ones)")
        if require_nonnegative("bearing.mass_coupled", self.mass_coupled) and self.kind != "flexible":
            raise InputError("bearing.mass_coupled", self.mass_coupled, f"0 for a {self.kind} bearing (an arm's mass sits on flexible ones)")

    @property
    def clamps(self) -> bool:
        return self.kind == "rigid"

    @property
    def pins(self) -> bool:
        """Deflection held, slope free."""
        return self.kind == "pinned"

    @classmethod
    def flexible(cls, stiffness: float, tilt_stiffness: float = 0.0, damping: float = 0.0) -> Bearing:
        """Isotropic flexible bearing (the same springs, and dampers, in both planes)."""
        return cls("flexible", stiffness, stiffness, tilt_stiffness, tilt_stiffness, 0.0, damping, damping)

    @classmethod
    def tensioner(cls, arm_length: float, arm_inertia: float, arm_stiffness: float, arm_damping: float = 0.0, *,
                  angle_deg: float, along_stiffness: float, tilt_stiffness: float = 0.0) -> Bearing:  # fmt: skip
        """A pivoted tensioner arm of length l carrying the journal (the base of a tensioner pulley's hub).

        The arm turns by φ about its pivot and moves the journal by l·φ across the arm, along
        n = (sin a, cos a) with a = ``angle_deg``: its spring k (N m/rad), damper c (N m s/rad) and
        inertia I about the pivot (kg m², the arm's own, without the pulley) act there as k/l², c/l²
        and a mass I/l².  Along the arm a stiff spring ``along_stiffness`` (N/m) holds it.  Small
        arm rotations about the linearised operating point; a one-way clutch or the friction of a
        real tensioner's damper are not modelled (viscous damping only).
        """
        p = "bearing.tensioner"
        ell = require_positive(f"{p}.arm_length", arm_length)
        require_nonnegative(f"{p}.arm_inertia", arm_inertia)
        require_positive(f"{p}.arm_stiffness", arm_stiffness)
        require_nonnegative(f"{p}.arm_damping", arm_damping)
        return cls("flexible", along_stiffness, arm_stiffness / ell**2, tilt_stiffness, tilt_stiffness, angle_deg,
                   0.0, arm_damping / ell**2, mass_coupled=arm_inertia / ell**2)  # fmt: skip

    @classmethod
    def by_coefficients(cls, coefficients: BearingCoefficients) -> Bearing:
        """A bearing given by its eight (speed-dependent) coefficients."""
        return cls("coefficients", coefficients=coefficients)

    @property
    def damped(self) -> bool:
        return bool(self.damping_uncoupled or self.damping_coupled or self.axial_damping)

    def with_axial(self, axial: str = "rigid", stiffness: float = 0.0, damping: float = 0.0) -> Bearing:
        """The same bearing holding the shaft end axially: ``"rigid"`` or ``"flexible"`` (thrust spring N/m, damper N s/m)."""
        return replace(self, axial=axial, axial_stiffness=stiffness, axial_damping=damping)

    def matrices_at(self, rpm: float = 0.0) -> tuple[list[list[float]], list[list[float]]]:
        """(K, C) 2×2 on the journal's (u, v) = (y, z) displacement at journal speed ``rpm``."""
        if self.kind == "coefficients":
            return self.coefficients.at(rpm)
        a = math.radians(self.angle_deg)
        dirs = (((math.sin(a), math.cos(a)), self.stiffness_coupled, self.damping_coupled),
                ((math.cos(a), -math.sin(a)), self.stiffness_uncoupled, self.damping_uncoupled))  # fmt: skip
        k = [[sum(kk * d[i] * d[j] for d, kk, _ in dirs) for j in range(2)] for i in range(2)]
        c = [[sum(cc * d[i] * d[j] for d, _, cc in dirs) for j in range(2)] for i in range(2)]
        return k, c


@dataclass(frozen=True)
class Shaft:
    """A uniform shaft from x = 0 to x = ``length``.

    Section properties are given directly so that each plane can be stiffened on its own (the
    dissertation sweeps K8, the coupled-plane rigidity of shaft 2, alone).  Use
    :meth:`Shaft.circular` for a solid round shaft.
    """

    name: str
    length: float  # m
    mass_per_length: float  # kg/m, ρA
    bending_rigidity_coupled: float  # N m², E·I about y (v plane)
    bending_rigidity_uncoupled: float  # N m², E·I about z (u plane)
    torsional_rigidity: float  # N m², G·J
    polar_inertia_per_length: float  # kg m, ρJ
    left_bearing: Bearing | None = field(default_factory=Bearing)
    right_bearing: Bearing | None = field(default_factory=Bearing)
    theory: Literal["euler-bernoulli", "timoshenko"] = "euler-bernoulli"
    shear_rigidity: float | None = None  # N, κGA (Timoshenko only)
    rotary_inertia_per_length: float | None = None  # kg m, ρI of one bending plane (Timoshenko only)
    # N, E·A: with it the shaft carries an axial (bar) field a(x), mass ρA, held by the bearings'
    # ``axial`` supports and coupled to the rest by helical meshes; None: no axial motion (Chs. 2–4)
    axial_rigidity: float | None = None
    # damping of the shaft itself (see docs/rotordynamics.md): ``internal_damping`` is the material's
    # retardation time β (s; Kelvin–Voigt, stress E·(ε + β·ε̇)): it turns with the shaft and adds,
    # in the fixed frame, the damping β·K_b and the circulatory stiffness ±Ω·β·K_b that destabilises
    # forward whirl above a critical speed.  ``rayleigh_alpha`` (1/s) and ``rayleigh_beta`` (s) are
    # stationary (external) Rayleigh damping α·M + β·K of the shaft's own mass and stiffness (as
    # ROSS's shaft elements' alpha, beta): they always remove energy
    internal_damping: float = 0.0
    rayleigh_alpha: float = 0.0
    rayleigh_beta: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError("shafts.name", self.name, "a non-empty string")
        p = f"shafts.{self.name}"
        for attr in ("internal_damping", "rayleigh_alpha", "rayleigh_beta"):
            require_nonnegative(f"{p}.{attr}", getattr(self, attr))
        ends = [b for b in (self.left_bearing, self.right_bearing) if b is not None]
        if self.axial_rigidity is not None:
            require_positive(f"{p}.axial_rigidity", self.axial_rigidity)
            if all(b.axial == "free" for b in ends):
                raise InputError(f"{p}.bearings", "axially free",
                                 "at least one bearing with axial = 'rigid' or 'flexible' on a shaft with an axial field (else it slides)")  # fmt: skip
        elif any(b.axial != "free" for b in ends):
            raise InputError(f"{p}.axial_rigidity", None, "given (E·A > 0) when a bearing holds the shaft axially")
        if self.theory not in ("euler-bernoulli", "timoshenko"):
            raise InputError(f"{p}.theory", self.theory, "'euler-bernoulli' or 'timoshenko'")
        if self.theory == "timoshenko":
            require_positive(f"{p}.shear_rigidity", self.shear_rigidity)
            require_positive(f"{p}.rotary_inertia_per_length", self.rotary_inertia_per_length)
        for attr in (
            "length",
            "mass_per_length",
            "bending_rigidity_coupled",
            "bending_rigidity_uncoupled",
            "torsional_rigidity",
            "polar_inertia_per_length",
        ):
            require_positive(f"{p}.{attr}", getattr(self, attr))
        if self.left_bearing is None and self.right_bearing is None:
            raise InputError(f"{p}.bearings", None, "at least one bearing (a free-free shaft has rigid bending modes)")
        for side, other in (("left_bearing", self.right_bearing), ("right_bearing", self.left_bearing)):
            b = getattr(self, side)
            if b is not None and b.pins and other is None:
                raise InputError(f"{p}.{side}", "pinned", "'rigid' or 'flexible' when the other end is free (a pinned-free shaft swings about the pin)")

    @classmethod
    def circular(
        cls,
        name: str,
        length: float,
        diameter: float,
        youngs_modulus: float,
        shear_modulus: float,
        density: float,
        *,
        left_bearing: Bearing | None = None,
        right_bearing: Bearing | None = None,
        clamped_left: bool = True,
        clamped_right: bool = True,
        theory: Literal["euler-bernoulli", "timoshenko"] = "euler-bernoulli",
        axial: bool = False,
    ) -> Shaft:
        """Solid circular shaft: I = πd⁴/64, J = πd⁴/32, A = πd²/4; ``axial``: with an axial field, E·A.

        For Timoshenko theory the shear coefficient is Cowper's κ = 6(1 + ν)/(7 + 6ν) for a solid
        circle, with ν = E/(2G) − 1, and the rotary inertia ρI per bending plane.
        """
        p = f"shafts.{name}"
        d = require_positive(f"{p}.diameter", diameter)
        e = require_positive(f"{p}.youngs_modulus", youngs_modulus)
        g = require_positive(f"{p}.shear_modulus", shear_modulus)
        rho = require_positive(f"{p}.density", density)
        area = math.pi * d**2 / 4
        inertia = math.pi * d**4 / 64
        return cls(
            name=name,
            length=length,
            mass_per_length=rho * area,
            bending_rigidity_coupled=e * inertia,
            bending_rigidity_uncoupled=e * inertia,
            torsional_rigidity=g * 2 * inertia,
            polar_inertia_per_length=rho * 2 * inertia,
            left_bearing=left_bearing if left_bearing is not None else (Bearing() if clamped_left else None),
            right_bearing=right_bearing if right_bearing is not None else (Bearing() if clamped_right else None),
            theory=theory,
            shear_rigidity=_cowper(youngs_modulus, shear_modulus) * shear_modulus * area,
            rotary_inertia_per_length=rho * inertia,
            axial_rigidity=e * area if axial else None,
        )

    def with_(self, **changes) -> Shaft:
        return replace(self, **changes)


def _cowper(youngs_modulus: float, shear_modulus: float) -> float:
    """Cowper's shear coefficient of a solid circular section."""
    nu = youngs_modulus / (2 * shear_modulus) - 1
    return 6 * (1 + nu) / (7 + 6 * nu)


@dataclass(frozen=True)
class Disk:
    """A rigid disk (gear or pulley) on a shaft.

    ``position`` is the station of the disk's left face.  A disk with ``position + thickness``
    inside the shaft sits mid-span: the shaft under it carries no energy and the two sides are tied
    by rigid-body matching conditions.  A disk with ``position == shaft.length`` hangs at the tip
    of a shaft whose right end is free.  ``com_offset`` (hc) is the distance from the left face to
    the centre of mass, so the centre moves by ``w(s) + hc·w'(s)``.
    """

    name: str
    shaft: str
    position: float  # m, left face
    thickness: float  # m
    com_offset: float  # m, hc
    mass: float  # kg
    polar_inertia: float  # kg m², Im (about the shaft axis)
    diametral_inertia_coupled: float  # kg m², Icy: tilt in the coupled plane (slope of v)
    diametral_inertia_uncoupled: float  # kg m², Icz: tilt in the uncoupled plane (slope of u)
    radius: float  # m, base-circle (gear) or pitch (pulley) radius

    def __post_init__(self) -> None:
        for attr in ("name", "shaft"):
            if not isinstance(getattr(self, attr), str) or not getattr(self, attr):
                raise InputError(f"disks.{attr}", getattr(self, attr), "a non-empty string")
        p = f"disks.{self.name}"
        require_nonnegative(f"{p}.thickness", self.thickness)  # 0: a point disk (the shaft continuous under it)
        for attr in ("mass", "polar_inertia", "diametral_inertia_coupled", "diametral_inertia_uncoupled", "radius"):
            require_positive(f"{p}.{attr}", getattr(self, attr))
        require_nonnegative(f"{p}.position", self.position)
        hc = require_nonnegative(f"{p}.com_offset", self.com_offset)
        if hc > self.thickness:
            raise InputError(f"{p}.com_offset", self.com_offset, f"<= thickness ({self.thickness:g} m)")


@dataclass(frozen=True)
class GearMesh:
    """A gear mesh between two disks: spring ``stiffness`` along the line of action.

    Mesh deflection δ = sinβ·(R1ψ1 + R2ψ2 + a1 − a2) + cosβ·(R1θ1 + R2θ2 − vc1 + vc2) with ψ the
    tilt in the uncoupled plane and a the gears' axial displacements (on shafts with an axial
    field; zero otherwise, the dissertation's Ch. 3); a tilt spring ``tilt_stiffness`` (KT) resists γ1 − γ2, the relative
    tilt in the coupled plane.  β = 0 is a spur pair.  The two shafts counter-rotate.

    ``line_angle_deg`` turns the line of action in the y–z plane (from z towards y); 0 is the
    dissertation's layout, where the line of action lies in the coupled (v) plane.  In general the
    translation term is n·(c2 − c1) with n = (sin α, cos α) and the tilts are taken about n (axial
    mesh force) and about the normal to the plane of action (tilt spring).
    """

    name: str
    disk_1: str
    disk_2: str
    stiffness: float  # N/m, km
    helix_angle_deg: float = 0.0  # β
    tilt_stiffness: float = 0.0  # N m/rad, KT
    line_angle_deg: float = 0.0  # α

    def __post_init__(self) -> None:
        for attr in ("name", "disk_1", "disk_2"):
            if not isinstance(getattr(self, attr), str) or not getattr(self, attr):
                raise InputError(f"meshes.{attr}", getattr(self, attr), "a non-empty string")
        p = f"meshes.{self.name}"
        require_positive(f"{p}.stiffness", self.stiffness)
        require_range(f"{p}.helix_angle_deg", self.helix_angle_deg, 0.0, 45.0)
        require_nonnegative(f"{p}.tilt_stiffness", self.tilt_stiffness)
        require_range(f"{p}.line_angle_deg", self.line_angle_deg, -180.0, 180.0)

    counter_rotating = True

    @property
    def helix_angle(self) -> float:
        return math.radians(self.helix_angle_deg)


@dataclass(frozen=True)
class BeltSpan:
    """One belt span between two pulleys.

    Longitudinal spring ``stiffness`` (kb) on the strand stretch R1θ1 + R2θ2 − vc1 + vc2 and a
    twist spring ``twist_stiffness`` (KTz) on ψ1 − ψ2, the relative pulley tilt about the strand.
    ``counter_rotating`` (the dissertation's reversed wrap) makes the pulleys turn in opposite
    senses; an open span (False) has them turn alike and stretch R1θ1 − R2θ2 − vc1 + vc2.
    ``line_angle_deg`` turns the strand in the y–z plane as for :class:`GearMesh`.
    ``center_distance`` (C) is recorded for drawings; the spring model does not use it.

    With ``mass_per_length`` > 0 the span also vibrates transversely, in the plane of the drive and
    normal to the strand, as an axially moving string of that mass, steady ``tension`` and
    ``free_length``, its ends carried by the two pulley centres and its material running at the
    pulleys' surface speed (:mod:`drivedyn.moving_belt`); 0 (the default) is the spring span.
    """

    name: str
    disk_1: str
    disk_2: str
    stiffness: float  # N/m, kb
    twist_stiffness: float = 0.0  # N m/rad, KTz
    center_distance: float | None = None  # m
    counter_rotating: bool = True
    line_angle_deg: float = 0.0  # α
    free_length: float | None = None  # m, the span's length between its tangent points
    mass_per_length: float = 0.0  # kg/m; > 0: a moving-string span
    tension: float = 0.0  # N, steady span tension (moving-string spans)

    def __post_init__(self) -> None:
        for attr in ("name", "disk_1", "disk_2"):
            if not isinstance(getattr(self, attr), str) or not getattr(self, attr):
                raise InputError(f"belts.{attr}", getattr(self, attr), "a non-empty string")
        p = f"belts.{self.name}"
        require_nonnegative(f"{p}.stiffness", self.stiffness)
        require_nonnegative(f"{p}.twist_stiffness", self.twist_stiffness)
        require_range(f"{p}.line_angle_deg", self.line_angle_deg, -180.0, 180.0)
        if self.center_distance is not None:
            require_positive(f"{p}.center_distance", self.center_distance)
        if self.free_length is not None:
            require_positive(f"{p}.free_length", self.free_length)
        require_nonnegative(f"{p}.tension", self.tension)
        if require_nonnegative(f"{p}.mass_per_length", self.mass_per_length):
            require_positive(f"{p}.tension", self.tension)
            if self.free_length is None:
                raise InputError(f"{p}.free_length", None, "a length > 0 m for a span with mass_per_length (a moving string)")
        elif self.tension:
            raise InputError(f"{p}.tension", self.tension, "0 unless mass_per_length > 0 (only a moving-string span uses it)")

    @property
    def moving(self) -> bool:
        """Whether the span vibrates transversely as a moving string."""
        return self.mass_per_length > 0


Coupling = GearMesh | BeltSpan


@dataclass(frozen=True)
class AnnularPlate:
    """A flexible gear body: an annular Kirchhoff plate, clamped to the shaft at ``inner_radius``
    and free at ``outer_radius`` (solutions in :mod:`drivedyn.plate`); SI units.

    ``inner_radius`` is where the plate is clamped to the shaft (the hub), ``outer_radius`` its
    free rim.  ``disk`` names the drive's disk whose body this plate is (:class:`drivedyn.model.Disk`
    keeps the rigid-body mass and inertias); ``nodal_diameters`` (0 … n) and ``radial_size`` (radial
    basis functions per nodal-diameter family) set the plate's discretisation in a drive.
    """

    disk: str
    inner_radius: float  # m, a: clamped to the shaft
    outer_radius: float  # m, b: free rim
    thickness: float  # m, h
    youngs_modulus: float  # Pa
    poisson_ratio: float
    density: float  # kg/m³
    nodal_diameters: int = 3
    radial_size: int = 12

    def __post_init__(self) -> None:
        if not isinstance(self.disk, str) or not self.disk:
            raise InputError("plates.disk", self.disk, "a non-empty string")
        p = f"plates.{self.disk}"
        for attr in ("inner_radius", "outer_radius", "thickness", "youngs_modulus", "density"):
            require_positive(f"{p}.{attr}", getattr(self, attr))
        if self.inner_radius >= self.outer_radius:
            raise InputError(f"{p}.inner_radius", self.inner_radius, f"< outer_radius ({self.outer_radius:g} m)")
        require_range(f"{p}.poisson_ratio", self.poisson_ratio, 0.0, 0.5)
        for attr, lo, hi in (("nodal_diameters", 0, 12), ("radial_size", 2, 40)):
            v = getattr(self, attr)
            if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
                raise InputError(f"{p}.{attr}", v, f"an integer in [{lo}, {hi}]")

    @property
    def flexural_rigidity(self) -> float:
        """D = E h³ / (12 (1 − ν²)), N m."""
        return self.youngs_modulus * self.thickness**3 / (12 * (1 - self.poisson_ratio**2))

    @property
    def mass_per_area(self) -> float:
        """ρh, kg/m²."""
        return self.density * self.thickness

    @property
    def ratio(self) -> float:
        return self.inner_radius / self.outer_radius

    def frequency_hz(self, parameter):
        """λ² = ω b² √(ρh/D) → Hz."""
        b = self.outer_radius
        import numpy as np

        return np.asarray(parameter) / b**2 * math.sqrt(self.flexural_rigidity / self.mass_per_area) / (2 * math.pi)

    def exact_frequencies_hz(self, nodal_diameters: int, count: int):
        """The first ``count`` clamped-free frequencies with ``nodal_diameters``, Hz (Bessel solution)."""
        from .plate import exact_frequency_parameters

        return self.frequency_hz(exact_frequency_parameters(self.ratio, nodal_diameters, count, self.poisson_ratio))

    def spin_stiffening(self, rad_per_s: float) -> float:
        """ρΩ²b⁴/(E h²): the order of the neglected centrifugal (membrane) stiffening relative to bending."""
        return self.density * rad_per_s**2 * self.outer_radius**4 / (self.youngs_modulus * self.thickness**2)


@dataclass(frozen=True)
class DriveDamping:
    """Damping of the whole drive (external, stationary), beside the parts' own dampers.

    Added to the drive's damping matrix C on its reduced coordinates (the elastic modes; the
    rigid-body rotation is left undamped):

    * modal: C_modal = M·Φ·diag(2·ζ_k·ω_k)·Φᵀ·M, with Φ the mass-normalised undamped modes of the
      drive at rest (all of them, the whole basis) and ω_k their frequencies (rad per unit time),
      so that on its own it gives each non-spinning mode exactly λ = −ζω ± iω√(1 − ζ²).
      ``modal_ratio`` ζ of every elastic mode; ``modal_ratios`` ζ of the first elastic modes in
      ascending frequency (mode numbers as ``drivedyn modes`` prints them at rest, less the
      rigid-body rotation), ``modal_ratio`` beyond the list.
    * Rayleigh: ``mass_proportional`` α (1/s) and ``stiffness_proportional`` β (s),
      C = α·M + β·K of the whole drive at rest (shafts, disks, meshes, belts, bearing springs),
      a mode's ζ = α/(2ω) + β·ω/2 (ω in rad/s).  Not to be confused with a shaft's own
      ``rayleigh_alpha``/``rayleigh_beta`` (:class:`Shaft`), which act on that shaft's mass and
      strain only; given together, the two add.
    """

    modal_ratio: float = 0.0
    modal_ratios: tuple[float, ...] = ()
    mass_proportional: float = 0.0  # α, 1/s
    stiffness_proportional: float = 0.0  # β, s

    def __post_init__(self) -> None:
        if not 0.0 <= require_finite("damping.modal_ratio", self.modal_ratio) < 1.0:
            raise InputError("damping.modal_ratio", self.modal_ratio, "within [0, 1) (an underdamped mode)")
        try:
            ratios = tuple(float(z) for z in self.modal_ratios)
        except (TypeError, ValueError):
            raise InputError("damping.modal_ratios", self.modal_ratios, "a list of damping ratios within [0, 1)") from None
        for k, z in enumerate(ratios, start=1):
            if not (math.isfinite(z) and 0.0 <= z < 1.0):
                raise InputError(f"damping.modal_ratios[{k}]", z, "within [0, 1) (an underdamped mode)")
        object.__setattr__(self, "modal_ratios", ratios)
        require_nonnegative("damping.mass_proportional", self.mass_proportional)
        require_nonnegative("damping.stiffness_proportional", self.stiffness_proportional)

    @property
    def modal(self) -> bool:
        return self.modal_ratio > 0 or any(z > 0 for z in self.modal_ratios)

    def __bool__(self) -> bool:
        return self.modal or self.mass_proportional > 0 or self.stiffness_proportional > 0

    def ratios(self, count: int) -> list[float]:
        """ζ of the first ``count`` elastic modes."""
        return [self.modal_ratios[k] if k < len(self.modal_ratios) else self.modal_ratio for k in range(count)]


@dataclass(frozen=True)
class DriveSystem:
    """Shafts, disks and couplings.  Shaft 1 (the first) is the reference for speed and scales."""

    name: str
    shafts: tuple[Shaft, ...]
    disks: tuple[Disk, ...]
    couplings: tuple[Coupling, ...] = ()
    plates: tuple[AnnularPlate, ...] = ()  # flexible bodies of some of the disks
    damping: DriveDamping | None = None  # damping of the whole drive (modal, Rayleigh)

    def __post_init__(self) -> None:
        for attr, kinds, rule in (("shafts", Shaft, "Shaft"), ("disks", Disk, "Disk"), ("couplings", (GearMesh, BeltSpan), "GearMesh or BeltSpan"),
                                  ("plates", AnnularPlate, "AnnularPlate")):  # fmt: skip
            items = getattr(self, attr)
            try:
                items = tuple(items)
            except TypeError:
                raise InputError(attr, type(items).__name__, f"a list of {rule} parts") from None
            bad = [type(x).__name__ for x in items if not isinstance(x, kinds)]
            if bad:
                raise InputError(attr, bad, f"a list of {rule} parts")
            object.__setattr__(self, attr, items)
        if not self.shafts:
            raise InputError("shafts", [], "a non-empty list")
        if self.damping is not None and not isinstance(self.damping, DriveDamping):
            raise InputError("damping", type(self.damping).__name__, "a drivedyn.DriveDamping or None")
        names = [s.name for s in self.shafts]
        if len(set(names)) != len(names):
            raise InputError("shafts", names, "uniquely named")
        dnames = [d.name for d in self.disks]
        if len(set(dnames)) != len(dnames):
            raise InputError("disks", dnames, "uniquely named")
        for d in self.disks:
            if d.shaft not in names:
                raise InputError(f"disks.{d.name}.shaft", d.shaft, f"one of {names}")
        for s in self.shafts:
            self._check_layout(s)
        cnames = [c.name for c in self.couplings]
        if len(set(cnames)) != len(cnames):  # their energies and outputs are keyed by name
            raise InputError("couplings", cnames, "uniquely named (meshes and belts share one set of names)")
        for c in self.couplings:
            for attr in ("disk_1", "disk_2"):
                if getattr(c, attr) not in dnames:
                    raise InputError(f"couplings.{c.name}.{attr}", getattr(c, attr), f"one of {dnames}")
            if self.disk(c.disk_1).shaft == self.disk(c.disk_2).shaft:
                raise InputError(f"couplings.{c.name}", (c.disk_1, c.disk_2), "between disks on different shafts")
        pdisks = [p.disk for p in self.plates]
        if len(set(pdisks)) != len(pdisks):
            raise InputError("plates", pdisks, "one plate per disk")
        for p in self.plates:
            if p.disk not in dnames:
                raise InputError(f"plates.{p.disk}.disk", p.disk, f"one of {dnames}")
            d = self.disk(p.disk)
            # the disk carries the body's rigid motion; the plate adds only its deflection, so the
            # disk's inertia must hold the plate's own (its transverse part: ρh·π(b⁴ − a⁴)/4)
            body = p.mass_per_area * math.pi * (p.outer_radius**4 - p.inner_radius**4) / 4
            if d.mass < p.mass_per_area * math.pi * (p.outer_radius**2 - p.inner_radius**2) * (1 - 1e-9):
                raise InputError(f"plates.{p.disk}.thickness", p.thickness, f"such that the plate's mass <= disk {d.name!r}'s mass {d.mass:.4g} kg")
            least = min(d.diametral_inertia_coupled, d.diametral_inertia_uncoupled)
            if least < body * (1 - 1e-9):
                raise InputError(f"plates.{p.disk}.thickness", p.thickness, f"such that the plate's ρh·π(b⁴ − a⁴)/4 = {body:.4g} kg m^2 "
                                 f"<= disk {d.name!r}'s diametral inertia {least:.4g} kg m^2 (the disk carries the body's rigid motion)")
            if self.disk(p.disk).radius <= p.inner_radius:
                raise InputError(f"plates.{p.disk}.inner_radius", p.inner_radius, f"< the disk's radius ({self.disk(p.disk).radius:g} m), where the mesh or belt acts")

    def _check_layout(self, shaft: Shaft) -> None:
        disks = sorted(self.disks_on(shaft.name), key=lambda d: d.position)
        edge = 0.0
        for d in disks:
            p = f"disks.{d.name}.position"
            at_tip = math.isclose(d.position, shaft.length, rel_tol=1e-12, abs_tol=0.0)
            if at_tip:
                if shaft.right_bearing is not None:
                    raise InputError(p, d.position, f"inside shaft {shaft.name!r} (a tip disk needs a free right end)")
                if d is not disks[-1]:
                    raise InputError(p, d.position, "the last disk on its shaft when at the tip")
                continue
            if d.position <= edge:
                rule = "> 0 (clear of the bearing)" if edge == 0.0 else f"> {edge:g} m (clear of the previous disk)"
                raise InputError(p, d.position, rule)
            if d.position + d.thickness >= shaft.length:
                raise InputError(
                    p, d.position, f"such that the disk fits on shaft {shaft.name!r}: position + thickness < {shaft.length:g} m"
                )
            edge = d.position + d.thickness
        # a free end without a tip disk is allowed (a plain cantilever)

    # -- look-ups -----------------------------------------------------------------------------
    def shaft(self, name: str) -> Shaft:
        for s in self.shafts:
            if s.name == name:
                return s
        raise KeyError(name)

    def shaft_index(self, name: str) -> int:
        return [s.name for s in self.shafts].index(name)

    def disk(self, name: str) -> Disk:
        for d in self.disks:
            if d.name == name:
                return d
        raise KeyError(name)

    def disks_on(self, shaft: str) -> list[Disk]:
        return [d for d in self.disks if d.shaft == shaft]

    def speed_ratios(self) -> tuple[float, ...]:
        """Signed spin speed of each shaft per unit speed of shaft 1, from the kinematic ratios.

        A gear pair or a reversed belt wrap makes its two shafts counter-rotate with ratio
        R1/R2; an open belt span makes them turn alike.  Shafts not reached from shaft 1 through
        couplings do not spin.
        """
        ratios: dict[str, float] = {self.shafts[0].name: 1.0}
        changed = True
        while changed:
            changed = False
            for c in self.couplings:
                d1, d2 = self.disk(c.disk_1), self.disk(c.disk_2)
                for a, b in ((d1, d2), (d2, d1)):
                    if a.shaft in ratios and b.shaft not in ratios:
                        sense = -1.0 if c.counter_rotating else 1.0
                        ratios[b.shaft] = sense * ratios[a.shaft] * a.radius / b.radius
                        changed = True
        return tuple(ratios.get(s.name, 0.0) for s in self.shafts)

    def plate_of(self, disk: str) -> AnnularPlate | None:
        return next((p for p in self.plates if p.disk == disk), None)

    def with_(self, **changes) -> DriveSystem:
        return replace(self, **changes)


def check_speed(field_name: str, value) -> float:
    """A shaft speed: finite and non-negative."""
    x = require_finite(field_name, value)
    if x < 0:
        raise InputError(field_name, value, ">= 0")
    return x
