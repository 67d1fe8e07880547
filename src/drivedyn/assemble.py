"""From parts to matrices: coordinates, energies as quadratic forms, matching constraints.

Every contribution is a sum of squares of *linear functionals* of the generalised coordinates
(a field or its slope at a point, sampled at Gauss points for the shaft integrals).  A kinetic
term ½·w·(a·q̇ + Ω·σ·b·q)² adds w·aᵀa to M, w·σ·(aᵀb − bᵀa) to G and w·σ²·bᵀb to the centripetal
(softening) matrix; a strain term ½·k·(c·q)² adds k·cᵀc to the stiffness of its energy category.
Everything is dimensionless in the reference scales of :mod:`drivedyn.scales`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from .basis import SegmentBasis
from .model import Disk, DriveSystem, GearMesh
from .moving_belt import span_rows
from .plate import PlateCoordinates, contact_angles
from .scales import Scales

__all__ = ["FIELDS", "PLANES", "BasisSizes", "Discretization", "Matrices", "assemble"]

FIELDS = ("u", "v", "theta")
# extra bending functions of a released discretisation: a clamped basis of N functions has degree
# N + 3, a free one N − 1
RELEASE = 4
PLANES = {"u": "uncoupled", "v": "coupled"}
Formulation = Literal["inertial", "dissertation", "static"]


@dataclass(frozen=True)
class BasisSizes:
    """Number of basis functions per field on every shaft segment.

    The defaults converge the first 40 frequencies of the Chapter 2 drive to a relative 7e-10 and
    the first 20 of the Chapter 3/4 drives to 2e-9 (see tests/test_properties.py).
    """

    bending: int = 18
    torsion: int = 14
    family: str = "energy"
    axial: int = 18  # shafts with an axial (bar) field only: the first 6 bar modes to 1e-10
    span: int = 24  # transverse functions of a moving-string belt span (the first 5 string modes to 1e-9 up to 0.9 c)

    def __post_init__(self) -> None:
        from .errors import InputError

        if self.family not in ("energy", "l2"):
            raise InputError("basis.family", self.family, "'energy' or 'l2'")
        for name in ("bending", "torsion", "axial", "span"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise InputError(f"basis.{name}", v, "an integer >= 1")
            if v > 60:
                raise InputError(f"basis.{name}", v, "<= 60")


@dataclass(frozen=True)
class Segment:
    shaft: int
    index: int
    x0: float
    x1: float
    bases: dict  # field -> SegmentBasis
    slices: dict  # field -> slice into the coordinate vector


class Discretization:
    """Coordinates of a drive: one orthonormal polynomial expansion per field per shaft segment."""

    def __init__(self, system: DriveSystem, sizes: BasisSizes | None = None, released: bool = False):
        # ``released``: bending free at rigid and pinned bearings, with RELEASE more functions per
        # field, so that it spans the held fields exactly (the virtual displacements of the
        # constraint reactions, see drivedyn.reactions)
        self.system = system
        self.released = released
        self.sizes = sizes or BasisSizes()
        self.scales = Scales.of(system)
        L = self.scales.length
        self.segments: list[list[Segment]] = []
        self.timoshenko = [shaft.theory == "timoshenko" for shaft in system.shafts]
        n = 0
        for i, shaft in enumerate(system.shafts):
            length = shaft.length / L
            # Timoshenko shafts carry a section rotation per plane; all their fields are first order
            fields = FIELDS + (("phi_u", "phi_v") if self.timoshenko[i] else ()) + (("axial",) if shaft.axial_rigidity is not None else ())
            bending_order = 1 if self.timoshenko[i] else 2
            cuts = [0.0]
            for d in sorted(system.disks_on(shaft.name), key=lambda d: d.position):
                s = d.position / L
                if math.isclose(s, length):
                    break  # tip disk: no segment beyond the end
                cuts += [s, s + d.thickness / L]
            cuts.append(length)
            segs = []
            for k in range(0, len(cuts), 2):
                x0, x1 = cuts[k], cuts[k + 1]
                left = shaft.left_bearing if k == 0 else None
                right = shaft.right_bearing if k + 2 == len(cuts) else None
                clamp_l, clamp_r = (b is not None and b.clamps and not released for b in (left, right))
                pins = {"pin_left": left is not None and left.pins and not released, "pin_right": right is not None and right.pins and not released}
                extra = RELEASE if released else 0
                bases, slices = {}, {}
                for f in fields:
                    if f == "theta":
                        b = SegmentBasis(x0, x1 - x0, self.sizes.torsion, order=1, family=self.sizes.family)
                    elif f == "axial":  # a bar: first order, the value held at an axially rigid bearing
                        hold_l, hold_r = (b is not None and b.axial == "rigid" for b in (left, right))
                        b = SegmentBasis(x0, x1 - x0, self.sizes.axial, hold_l, hold_r, order=1, family=self.sizes.family)
                    else:
                        # a Timoshenko section rotation is free at a pin (only the deflection is held)
                        pin = {} if f.startswith("phi_") else pins
                        b = SegmentBasis(x0, x1 - x0, self.sizes.bending + extra, clamp_l, clamp_r, bending_order, self.sizes.family, **pin)
                    bases[f] = b
                    slices[f] = slice(n, n + b.size)
                    n += b.size
                segs.append(Segment(i, len(segs), x0, x1, bases, slices))
            self.segments.append(segs)
        # moving-string belt spans: their own transverse coordinates after the shafts' (see moving_belt)
        self.spans: dict[str, tuple[SegmentBasis, slice]] = {}
        for c in system.couplings:
            if getattr(c, "moving", False):
                b = SegmentBasis(0.0, c.free_length / L, self.sizes.span, True, True, order=1, family=self.sizes.family)
                self.spans[c.name] = (b, slice(n, n + b.size))
                n += b.size
        # flexible gear bodies: their plate coordinates follow the shafts'
        self.plates: list[PlateCoordinates] = []
        for p in system.plates:
            self.plates.append(PlateCoordinates(p, system.shaft_index(system.disk(p.disk).shaft), L, n))
            n = self.plates[-1].stop
        self.n = n

    # -- rows of linear functionals ----------------------------------------------------------------
    def segment_at(self, shaft: int, x: float, side: Literal["left", "right"] = "left") -> Segment:
        """The segment containing station x; at a shared end, the one on ``side`` of it."""
        segs = self.segments[shaft]
        tol = 1e-12
        if side == "left":
            for s in segs:
                if s.x0 - tol <= x <= s.x1 + tol and (x > s.x0 + tol or s is segs[0]):
                    return s
        # right side: the segment that starts at a shared end (the far side of a point disk)
        for s in reversed(segs) if side == "right" else segs:
            if s.x0 - tol <= x <= s.x1 + tol:
                return s
        raise ValueError(f"station {x} is not on shaft {shaft}")

    def row(self, shaft: int, fld: str, x: float, deriv: int = 0, side: Literal["left", "right"] = "left") -> np.ndarray:
        seg = self.segment_at(shaft, x, side)
        r = np.zeros(self.n)
        r[seg.slices[fld]] = seg.bases[fld].at(x, deriv)
        return r

    def rotation_row(self, shaft: int, fld: str, x: float, side: Literal["left", "right"] = "left") -> np.ndarray:
        """Section rotation of plane ``fld`` ('u' or 'v'): w' (Euler–Bernoulli) or φ (Timoshenko)."""
        if self.timoshenko[shaft]:
            return self.row(shaft, "phi_" + fld, x, 0, side)
        return self.row(shaft, fld, x, 1, side)

    def sample(self, seg: Segment, fld: str, deriv: int = 0, quadrature=None) -> tuple[np.ndarray, np.ndarray]:
        """(weights, rows) of the field's ``deriv``-th derivative at the segment's Gauss points
        (the field basis's own, or ``quadrature`` = (x, w) shared with another field)."""
        b = seg.bases[fld]
        x, w = b.quadrature if quadrature is None else quadrature
        rows = np.zeros((x.size, self.n))
        rows[:, seg.slices[fld]] = b.values(x, deriv)
        return w, rows

    def field_values(self, q: np.ndarray, shaft: int, fld: str, x: np.ndarray, deriv: int = 0) -> np.ndarray:
        """Evaluate a field of coordinate vectors q (n,) or (n, k) at stations x of one shaft.

        Stations under a disk or past a tip disk (no shaft there) get the rigid-body motion of the
        segment end on their left.  Returns shape x.shape (+ (k,) for a 2-D q).
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        q2 = q.reshape(q.shape[0], -1)
        out = np.zeros((x.size, q2.shape[1]), dtype=np.result_type(q2, float))
        segs = self.segments[shaft]
        done = np.zeros(x.size, dtype=bool)
        for seg in segs:
            inside = (~done) & (x >= seg.x0 - 1e-12) & (x <= seg.x1 + 1e-12)
            if inside.any():
                out[inside] = seg.bases[fld].values(x[inside], deriv) @ q2[seg.slices[fld]]
                done |= inside
        for j in np.flatnonzero(~done):
            seg = max((s for s in segs if s.x1 <= x[j]), key=lambda s: s.x1)
            b, c = seg.bases[fld], q2[seg.slices[fld]]
            if fld in ("theta", "axial") or fld.startswith("phi_"):
                out[j] = b.at(seg.x1) @ c if deriv == 0 else 0.0
                continue
            if self.timoshenko[shaft]:
                rot = seg.bases["phi_" + fld].at(seg.x1) @ q2[seg.slices["phi_" + fld]]
            else:
                rot = b.at(seg.x1, 1) @ c
            if deriv == 0:
                out[j] = b.at(seg.x1) @ c + (x[j] - seg.x1) * rot
            elif deriv == 1:
                out[j] = rot
        return out.reshape(x.shape + q.shape[1:])

    # -- disk kinematics ---------------------------------------------------------------------------
    def disk_rows(self, disk: Disk) -> dict[str, np.ndarray]:
        """Rows for the disk's motion: shaft values at its left face, tilts, centre of mass, twist."""
        i = self.system.shaft_index(disk.shaft)
        s = disk.position / self.scales.length
        hc = disk.com_offset / self.scales.length
        r = {
            "u": self.row(i, "u", s),
            "v": self.row(i, "v", s),
            "psi": self.rotation_row(i, "u", s),  # tilt in the uncoupled plane, u'
            "gamma": self.rotation_row(i, "v", s),  # tilt in the coupled plane, v'
            "theta": self.row(i, "theta", s),
            # axial displacement (the disk is rigid axially); zero on a shaft without an axial field
            "axial": self.row(i, "axial", s) if self.has_axial(i) else np.zeros(self.n),
        }
        r["uc"] = r["u"] + hc * r["psi"]
        r["vc"] = r["v"] + hc * r["gamma"]
        return r

    def has_axial(self, shaft: int) -> bool:
        """Whether shaft index ``shaft`` carries an axial (bar) field."""
        return "axial" in self.segments[shaft][0].bases

    def plates_of(self, *disks: str) -> list[PlateCoordinates | None]:
        """The plate coordinates of each named disk (None for a rigid one)."""
        by = {pc.plate.disk: pc for pc in self.plates}
        return [by.get(d) for d in disks]

    def is_tip(self, disk: Disk) -> bool:
        return math.isclose(disk.position, self.system.shaft(disk.shaft).length)


@dataclass
class Matrices:
    """Dimensionless matrices on the full (unconstrained) coordinates.

    Equations of motion: M q̈ + Ω·G q̇ + (K − Ω²·Kc) q = f, with K = Σ K_parts and Ω the
    dimensionless speed of shaft 1.  ``constraints`` C q = 0 are the disks' matching conditions.
    """

    disc: Discretization
    formulation: str
    M: np.ndarray
    K_parts: dict[str, np.ndarray]
    G: np.ndarray
    Kc: np.ndarray
    constraints: np.ndarray
    whirl: list[np.ndarray] = field(default_factory=list)  # per shaft, orbit coupling u→v
    C: np.ndarray | None = None  # viscous damping (bearing dampers); None when undamped
    # springs (bearings, couplings) as factors F with K_parts[c] = Fᵀ F: rows √k·c of ½·k·(c·q)²
    factors: dict[str, np.ndarray] = field(default_factory=dict)
    # every non-rigid bearing: (name "shaft.left"/"shaft.right", shaft index, Bearing, 2 × n rows of
    # the journal's (u, v) deflection); bearings by coefficients add their speed-dependent
    # stiffness and damping through these rows (Drive.bearing_matrices), not through K_parts
    supports: list[tuple[str, int, Any, np.ndarray]] = field(default_factory=list)
    # circulatory stiffness of the shafts' internal damping per unit speed Ω of shaft 1 (K − Ω²Kc +
    # Ω·Kq); None without internal damping
    Kq: np.ndarray | None = None

    @property
    def K(self) -> np.ndarray:
        return sum(self.K_parts.values())


def _shaft_categories(i: int) -> dict[str, str]:
    return {"u": f"bending_{i + 1}_uncoupled", "v": f"bending_{i + 1}_coupled", "theta": f"torsion_{i + 1}", "axial": f"axial_{i + 1}"}


def assemble(disc: Discretization, formulation: Formulation = "inertial", disk_lever: str = "printed") -> Matrices:
    """Assemble M, K (by energy category), G and Kc for a formulation.

    ``static`` ignores spin; ``inertial`` is the fixed-frame model (disk gyroscopics Ip·σΩ between
    the tilts); ``dissertation`` is the rotating-frame model printed in Chs. 3–4 (Coriolis and
    centripetal terms on shafts and disks; ``disk_lever='printed'`` uses the printed velocity
    lever ℓ = L + hc of tip disks, ``'rigid'`` uses ℓ = 0).
    """
    system, sc, n = disc.system, disc.scales, disc.n
    L = sc.length
    M = np.zeros((n, n))
    G = np.zeros((n, n))
    Kc = np.zeros((n, n))
    K: dict[str, np.ndarray] = {}
    factors: dict[str, list[np.ndarray]] = {}
    ratios = system.speed_ratios()
    spinning = formulation != "static"

    def add_k(cat: str, weight, rows) -> None:
        rows = np.atleast_2d(rows)
        wts = np.broadcast_to(np.asarray(weight, dtype=float), rows.shape[:1])
        K.setdefault(cat, np.zeros((n, n)))
        K[cat] += (rows * wts[:, None]).T @ rows
        factors.setdefault(cat, []).append(np.sqrt(np.maximum(wts, 0.0))[:, None] * rows)

    def add_kinetic(weight, a, b=None, sigma: float = 0.0) -> None:
        """½·w·(a·q̇ + Ω·σ·b·q)² summed over rows."""
        a = np.atleast_2d(a)
        wts = np.broadcast_to(np.asarray(weight, dtype=float), a.shape[:1])
        wa = (a * wts[:, None]).T
        M[...] += wa @ a
        if b is not None and sigma != 0.0:
            b = np.atleast_2d(b)
            cross = wa @ b
            G[...] += sigma * (cross - cross.T)
            Kc[...] += sigma**2 * (b * wts[:, None]).T @ b

    whirl = []
    damping = None
    Kq = None
    supports = []
    for i, shaft in enumerate(system.shafts):
        mA = shaft.mass_per_length / sc.mass_per_length
        rig = {
            "u": shaft.bending_rigidity_uncoupled / sc.bending_rigidity,
            "v": shaft.bending_rigidity_coupled / sc.bending_rigidity,
            "theta": shaft.torsional_rigidity / sc.bending_rigidity,
        }
        mJ = shaft.polar_inertia_per_length / (sc.mass_per_length * L**2)
        cats = _shaft_categories(i)
        if disc.timoshenko[i] and formulation == "dissertation":
            from .errors import InputError

            raise InputError(f"shafts.{shaft.name}.theory", shaft.theory, "'euler-bernoulli' in the dissertation formulation")
        sigma = ratios[i] if formulation == "dissertation" else 0.0
        J = np.zeros((n, n))
        M_before = M.copy() if shaft.rayleigh_alpha else None
        for seg in disc.segments[i]:
            su, sv, st = seg.slices["u"], seg.slices["v"], seg.slices["theta"]
            # u and v share one basis on a segment, so ∫φuφv is the same Gram matrix as ∫φuφu
            gram = seg.bases["u"].gram(0)
            M[su, su] += mA * gram
            M[sv, sv] += mA * gram
            M[st, st] += mJ * seg.bases["theta"].gram(0)
            if disc.timoshenko[i]:
                _timoshenko_segment(disc, seg, shaft, sc, cats, rig, M, G, K, add_k, ratios[i] if formulation == "inertial" else 0.0)
                K.setdefault(cats["theta"], np.zeros((n, n)))[st, st] += rig["theta"] * seg.bases["theta"].gram(1)
            else:
                for f, sl, deriv in (("u", su, 2), ("v", sv, 2), ("theta", st, 1)):
                    K.setdefault(cats[f], np.zeros((n, n)))[sl, sl] += rig[f] * seg.bases[f].gram(deriv)
            if "axial" in seg.bases:
                # bar: ½∫ρA ȧ² and ½∫EA a'² (EA in units of E1·Isy1/L1²); no spin term along the axis
                sa = seg.slices["axial"]
                M[sa, sa] += mA * seg.bases["axial"].gram(0)
                ea = shaft.axial_rigidity * L**2 / sc.bending_rigidity
                K.setdefault(cats["axial"], np.zeros((n, n)))[sa, sa] += ea * seg.bases["axial"].gram(1)
            if sigma:
                # rotating frame: ½ρA[(u̇ − σΩv)² + (v̇ + σΩu)²] → G_vu = −G_uv = 2σρA∫φφ, Kc = σ²ρA∫φφ
                G[sv, su] += 2 * sigma * mA * gram
                G[su, sv] -= 2 * sigma * mA * gram
                Kc[su, su] += sigma**2 * mA * gram
                Kc[sv, sv] += sigma**2 * mA * gram
            J[su, sv] += mA * gram
        if shaft.internal_damping or shaft.rayleigh_alpha or shaft.rayleigh_beta:
            damping = np.zeros((n, n)) if damping is None else damping
            Kq = _shaft_damping(disc, i, shaft, formulation, cats, K, M - M_before if M_before is not None else None, damping, Kq, ratios[i])
        for d in system.disks_on(shaft.name):
            r = disc.disk_rows(d)
            m = d.mass / sc.mass
            icy = d.diametral_inertia_coupled / sc.inertia
            icz = d.diametral_inertia_uncoupled / sc.inertia
            ip = d.polar_inertia / sc.inertia
            add_kinetic(ip, r["theta"])
            if disc.has_axial(i):
                add_kinetic(m, r["axial"])
            if formulation == "dissertation":
                lever = (d.position + d.com_offset) / L if (disc.is_tip(d) and disk_lever == "printed") else 0.0
                s = ratios[i]
                add_kinetic(m, r["uc"] + lever * r["psi"], -r["vc"], s)
                add_kinetic(m, r["vc"] + lever * r["gamma"], r["uc"], s)
                add_kinetic(icy, r["gamma"], r["psi"], s)
                add_kinetic(icz, r["psi"], -r["gamma"], s)
            else:
                add_kinetic(m, r["uc"])
                add_kinetic(m, r["vc"])
                add_kinetic(icy, r["gamma"])
                add_kinetic(icz, r["psi"])
                if formulation == "inertial":
                    # spinning disk: ½·Ip·σΩ·(ψ̇γ − γ̇ψ) couples the two tilts
                    G[...] += ip * ratios[i] * (np.outer(r["psi"], r["gamma"]) - np.outer(r["gamma"], r["psi"]))
            J += m * np.outer(r["uc"], r["vc"]) + 0.5 * (icy + icz) * np.outer(r["psi"], r["gamma"])
        whirl.append(J)
        for side, bearing, x_end in (("left", shaft.left_bearing, 0.0), ("right", shaft.right_bearing, shaft.length / L)):
            if bearing is not None and bearing.axial == "flexible" and disc.has_axial(i):
                # thrust spring (and damper) on the end's axial displacement
                row = disc.row(i, "axial", x_end)
                add_k(f"bearing_{i + 1}_{side}_axial", bearing.axial_stiffness / sc.translational_stiffness, row)
                if bearing.axial_damping:
                    damping = np.zeros((n, n)) if damping is None else damping
                    damping += bearing.axial_damping / (sc.translational_stiffness * sc.time) * np.outer(row, row)
            if bearing is None or bearing.kind not in ("flexible", "coefficients"):
                continue
            u, v = disc.row(i, "u", x_end), disc.row(i, "v", x_end)
            supports.append((f"{shaft.name}.{side}", i, bearing, np.array([u, v])))
            if bearing.kind == "coefficients":
                continue
            # flexible support: springs on the end deflection and slope in each plane
            cat = f"bearing_{i + 1}_{side}"
            a = math.radians(bearing.angle_deg)
            du, dv = disc.rotation_row(i, "u", x_end), disc.rotation_row(i, "v", x_end)
            if bearing.mass_coupled:  # a tensioner arm's I/l², moving along n = (sin a, cos a)
                add_kinetic(bearing.mass_coupled / sc.mass, math.sin(a) * u + math.cos(a) * v)
            # principal directions n = (sin a, cos a) ("coupled") and m = (cos a, −sin a) ("uncoupled")
            for k, kt, c, cy, cz in (
                (bearing.stiffness_coupled, bearing.tilt_stiffness_coupled, bearing.damping_coupled, math.sin(a), math.cos(a)),
                (bearing.stiffness_uncoupled, bearing.tilt_stiffness_uncoupled, bearing.damping_uncoupled, math.cos(a), -math.sin(a)),
            ):
                add_k(cat, k / sc.translational_stiffness, cy * u + cz * v)
                if kt:
                    add_k(cat, kt / sc.rotational_stiffness, cy * du + cz * dv)
                if c:
                    # a damper force c·ẇ: dimensionless c / (E1·Isy1/L1³ · T0)
                    row = cy * u + cz * v
                    damping = np.zeros((n, n)) if damping is None else damping
                    damping += c / (sc.translational_stiffness * sc.time) * np.outer(row, row)

    for pc in disc.plates:
        # a flexible body: ½ρh∫(D(X + w)/Dt)² less the hub's rigid part ½ρh∫(DX/Dt)², which the disk
        # carries exactly (in-plane motion included); D/Dt = ∂/∂t + σΩ ∂/∂φ in the fixed frame
        d = system.disk(pc.plate.disk)
        if formulation == "dissertation":
            from .errors import InputError

            raise InputError(f"plates.{d.name}", "dissertation", "used in the 'inertial' formulation (the rotating-frame model has rigid disks)")
        r = disc.disk_rows(d)
        w, total, total_phi, rigid, rigid_phi = pc.kinetic_rows(n, r["psi"], r["gamma"], r["axial"])
        rho_h = pc.plate.mass_per_area * L**2 / sc.mass
        s = ratios[pc.shaft] if formulation == "inertial" else 0.0
        add_kinetic(rho_h * w, total, total_phi, s)
        add_kinetic(-rho_h * w, rigid, rigid_phi, s)
        K[f"plate_{d.name}"] = pc.stiffness(n, pc.plate.flexural_rigidity * L / sc.bending_rigidity)

    for c in system.couplings:
        rows = coupling_rows(disc, c.name)
        cat = coupling_categories(system, c)
        if isinstance(c, GearMesh):
            add_k(cat["delta"], c.stiffness / sc.translational_stiffness, rows["delta"])
            if c.tilt_stiffness:
                add_k(cat["tilt"], c.tilt_stiffness / sc.rotational_stiffness, rows["tilt"])
        else:
            add_k(cat["delta"], c.stiffness / sc.translational_stiffness, rows["delta"])
            add_k(cat["tilt"], c.twist_stiffness / sc.rotational_stiffness, rows["tilt"])
            if c.name in disc.spans:
                if formulation == "dissertation":
                    from .errors import InputError

                    raise InputError(f"belts.{c.name}.mass_per_length", c.mass_per_length,
                                     "0 in the dissertation formulation (a moving-string span sits in the fixed frame: use 'inertial')")  # fmt: skip
                # ½m∫(w_t + v·w_x)² and ½P∫w_x², v = −R1·σ1·Ω along the span (disk_1 → disk_2)
                basis, sl = disc.spans[c.name]
                w, a, b = span_rows(basis, rows["transverse_1"], rows["transverse_2"], sl)
                d1 = system.disk(c.disk_1)
                speed = -d1.radius / L * ratios[system.shaft_index(d1.shaft)]
                add_kinetic(c.mass_per_length / sc.mass_per_length * w, a, b, speed)
                add_k(cat["transverse"], c.tension / sc.force * w, b)

    rows = []
    for i, shaft in enumerate(system.shafts):
        for d in system.disks_on(shaft.name):
            if disc.is_tip(d):
                continue
            s, h = d.position / L, d.thickness / L
            for f in ("u", "v"):
                left, slope = disc.row(i, f, s), disc.rotation_row(i, f, s)
                right, rslope = disc.row(i, f, s + h, side="right"), disc.rotation_row(i, f, s + h, side="right")
                rows.append(right - left - h * slope)
                rows.append(rslope - slope)
            rows.append(disc.row(i, "theta", s + h, side="right") - disc.row(i, "theta", s))
            if disc.has_axial(i):
                rows.append(disc.row(i, "axial", s + h, side="right") - disc.row(i, "axial", s))
    C = np.array(rows) if rows else np.zeros((0, n))
    if not spinning:
        G[...] = 0.0
        Kc[...] = 0.0
        Kq = None
    springs = {c: np.vstack(f) for c, f in factors.items() if not c.startswith(("bending", "torsion"))}
    mats = Matrices(disc, formulation, M, K, G, Kc, C, whirl, damping, springs, supports, Kq)
    if system.damping:
        mats.C = (np.zeros((n, n)) if mats.C is None else mats.C) + drive_damping(mats)
    return mats


def modal_damping_modes(mats: Matrices) -> tuple[np.ndarray, np.ndarray]:
    """(X, g): the drive's mass-normalised undamped modes at rest on the full coordinates (T·Φ) and
    2ζ_k·ω_k per mode, of its modal damping C_modal = (M X) diag(g) (M X)ᵀ."""
    from .solve import reduce, reduced_stiffness, symmetric_modes

    dd, sc = mats.disc.system.damping, mats.disc.scales
    red = reduce(mats)
    T = red.T
    K = reduced_stiffness(mats, red)
    for _, _, b, rows in mats.supports:
        if b.kind == "coefficients":
            k = np.asarray(b.matrices_at(0.0)[0], dtype=float)
            R = rows @ T
            K = K + R.T @ (0.5 * (k + k.T)) @ R / sc.translational_stiffness
    w2, Y = symmetric_modes(T.T @ mats.M @ T, K)
    w = np.sqrt(np.maximum(w2, 0.0))
    return T @ Y, 2.0 * np.asarray(dd.ratios(w.size)) * w


def drive_damping(mats: Matrices) -> np.ndarray:
    """The damping of the whole drive (:class:`~drivedyn.model.DriveDamping`) on the full coordinates.

    Rayleigh: α·T0·M + β/T0·K (dimensionless; K every part's stiffness at rest).  Modal:
    (M T Φ)·diag(2ζω)·(M T Φ)ᵀ with T the drive's reduced coordinates and Φ the mass-normalised
    undamped modes on them at rest (bearings by coefficients at 0 rpm, symmetric part), so that
    its reduced form is M_r Φ diag(2ζω) Φᵀ M_r and the rigid-body modes (M-orthogonal to T) get none.
    """
    from .errors import InputError

    dd, sc = mats.disc.system.damping, mats.disc.scales
    if mats.formulation == "dissertation":
        attr = next(a for a in ("modal_ratio", "modal_ratios", "mass_proportional", "stiffness_proportional") if getattr(dd, a))
        raise InputError(f"damping.{attr}", getattr(dd, attr), "0 in the dissertation formulation (drive damping is modelled in the inertial one)")
    C = dd.mass_proportional * sc.time * mats.M + dd.stiffness_proportional / sc.time * mats.K
    if dd.modal:
        X, g = modal_damping_modes(mats)
        F = mats.M @ X
        C = C + (F * g) @ F.T
    return C


def _shaft_damping(disc, i: int, shaft, formulation: str, cats, K, M_shaft, damping, Kq, ratio: float):
    """Add shaft ``i``'s own damping to ``damping``; return Kq with its circulatory part added.

    Stationary Rayleigh damping α·M_s + β·K_s (M_s, K_s the shaft's own mass and strain: bending
    and torsion).  Internal (material) damping with retardation time β_i acts on the strain rate
    seen in the shaft's own, rotating frame: with r = u + i·v and the shaft turning at σΩ, the
    rotating-frame force −β_i·K_b·(ṙ − iσΩ·r) is, in the fixed frame, the damping β_i·K_b plus
    the circulatory stiffness σΩ·β_i·(K_u·P − K_v·Pᵀ), P moving a v-field onto the u-field's
    coordinates (u and v share one basis on a segment).  Torsion strain rate is the same in both
    frames (and axial strain): they get β_i·K only.  Exact for equal bending rigidities in the two planes.
    """
    from .errors import InputError

    if formulation == "dissertation":
        attr = next(a for a in ("internal_damping", "rayleigh_alpha", "rayleigh_beta") if getattr(shaft, a))
        raise InputError(f"shafts.{shaft.name}.{attr}", getattr(shaft, attr), "0 in the dissertation formulation (shaft damping is modelled in the inertial one)")
    n, T0 = disc.n, disc.scales.time
    strain = sum(K.get(cats[f], 0.0) for f in ("u", "v", "theta", "axial"))
    if M_shaft is not None:
        damping += shaft.rayleigh_alpha * T0 * M_shaft
    damping += (shaft.rayleigh_beta + shaft.internal_damping) / T0 * strain
    if shaft.internal_damping and formulation == "inertial" and ratio:
        P = np.zeros((n, n))
        for seg in disc.segments[i]:
            for fu, fv in (("u", "v"), ("phi_u", "phi_v")):
                if fu in seg.slices:
                    su, sv = seg.slices[fu], seg.slices[fv]
                    P[su, sv] = np.eye(su.stop - su.start)
        Ku, Kv = K.get(cats["u"], np.zeros((n, n))), K.get(cats["v"], np.zeros((n, n)))
        Kq = (np.zeros((n, n)) if Kq is None else Kq) + ratio * shaft.internal_damping / T0 * (Ku @ P - Kv @ P.T)
    return Kq


def _timoshenko_segment(disc, seg, shaft, sc, cats, rig, M, G, K, add_k, sigma: float) -> None:
    """Timoshenko bending of one segment, both planes: deflection w and section rotation φ.

    Strain ½∫EI φ'² + ½∫κGA (w' − φ)² (both in the plane's bending category); kinetic
    ½∫ρA ẇ² + ½∫ρI φ̇² (rotary inertia); in the inertial frame the spinning section adds the
    gyroscopic coupling ½·ρJ·σΩ·(φ̇u φv − φ̇v φu) per unit length, like a disk's Ip.
    """
    L = sc.length
    ei = {"u": rig["u"], "v": rig["v"]}
    kga = shaft.shear_rigidity * L**2 / sc.bending_rigidity
    rho_i = shaft.rotary_inertia_per_length / (sc.mass_per_length * L**2)
    rho_j = shaft.polar_inertia_per_length / (sc.mass_per_length * L**2)
    for f in ("u", "v"):
        sp = seg.slices["phi_" + f]
        K.setdefault(cats[f], np.zeros_like(M))[sp, sp] += ei[f] * seg.bases["phi_" + f].gram(1)
        # w and φ differ in degree at a pin (w held, φ free): sample both on the finer rule
        quad = max((seg.bases[f].quadrature, seg.bases["phi_" + f].quadrature), key=lambda q: q[0].size)
        w, dw = disc.sample(seg, f, 1, quad)
        _, ph = disc.sample(seg, "phi_" + f, 0, quad)
        add_k(cats[f], kga * w, dw - ph)
        M[sp, sp] += rho_i * seg.bases["phi_" + f].gram(0)
    if sigma:
        pu, pv = seg.slices["phi_u"], seg.slices["phi_v"]
        g = seg.bases["phi_u"].gram(0)  # φu and φv share one basis
        G[pu, pv] += rho_j * sigma * g
        G[pv, pu] -= rho_j * sigma * g


def coupling_categories(system: DriveSystem, c) -> dict[str, str]:
    """Energy-category names of a coupling's two springs.

    A drive with one gear mesh (or one belt span) uses the dissertation's keys ``mesh`` and
    ``mesh_tilt`` (``belt_longitudinal``, ``belt_twist``); with several, each key is suffixed with
    the coupling's name.
    """
    kind = type(c)
    names = ("mesh", "mesh_tilt") if isinstance(c, GearMesh) else ("belt_longitudinal", "belt_twist")
    several = sum(isinstance(o, kind) for o in system.couplings) > 1
    suffix = f"_{c.name}" if several else ""
    out = {"delta": names[0] + suffix, "tilt": names[1] + suffix}
    if getattr(c, "moving", False):
        out["transverse"] = "belt_transverse" + suffix  # the tension's strain energy ½P∫w_x²
    return out


def coupling_rows(disc: Discretization, name: str) -> dict[str, np.ndarray]:
    """Deflection rows of a coupling: 'delta' (mesh or belt stretch) and 'tilt' (KT or KTz spring).

    With the line (of action, or the strand) along n = (sin α, cos α) in the y–z plane, the
    translation enters as n·(c2 − c1); tilts about n are φn = cos α·ψ − sin α·γ and about the
    normal m = (cos α, −sin α) are φm = −(sin α·ψ + cos α·γ).  For α = 0 these are the
    dissertation's −vc1 + vc2, ψ and −γ.

    A helical mesh's axial deflection is the relative axial motion of the contact points,
    R1·φn1 + R2·φn2 + a1 − a2 (tilt of each gear about n moves its contact point axially by R·φn;
    both shafts' axial displacements a are positive along +x); it enters δ with sinβ, so β = 0
    leaves the axial fields uncoupled exactly.  The sign of a relative to the tilt terms follows
    the contact points' sides of the plane of action; flipping it (a → −a on every shaft) changes
    no frequency and no load magnitude.
    """
    system, L = disc.system, disc.scales.length
    c = next(c for c in system.couplings if c.name == name)
    d1, d2 = system.disk(c.disk_1), system.disk(c.disk_2)
    r1, r2 = disc.disk_rows(d1), disc.disk_rows(d2)
    R1, R2 = d1.radius / L, d2.radius / L
    a = math.radians(c.line_angle_deg)
    sa, ca = math.sin(a), math.cos(a)
    translation = sa * (r2["uc"] - r1["uc"]) + ca * (r2["vc"] - r1["vc"])
    sense = 1.0 if c.counter_rotating else -1.0
    tangential = R1 * r1["theta"] + sense * R2 * r2["theta"] + translation
    tilt_n = [ca * r["psi"] - sa * r["gamma"] for r in (r1, r2)]
    if isinstance(c, GearMesh):
        b = c.helix_angle
        tilt_m = [-(sa * r["psi"] + ca * r["gamma"]) for r in (r1, r2)]
        axial = R1 * tilt_n[0] + R2 * tilt_n[1] + r1["axial"] - r2["axial"]  # contact 1 less contact 2, rigid bodies
        for pc, phi in zip(disc.plates_of(d1.name, d2.name), contact_angles(c.line_angle_deg), strict=True):
            if pc is not None:  # a flexible body adds its deflection at the contact point
                axial = axial + (1 if pc.plate.disk == d1.name else -1) * pc.rim_rows(disc.n, (R1 if pc.plate.disk == d1.name else R2), phi)
        return {
            "delta": math.sin(b) * axial + math.cos(b) * tangential,
            "tilt": tilt_m[1] - tilt_m[0],
        }
    # a belt span's ends move across the strand, along m, with the pulley centres
    across = [ca * r["uc"] - sa * r["vc"] for r in (r1, r2)]
    return {"delta": tangential, "tilt": tilt_n[0] - tilt_n[1], "transverse_1": across[0], "transverse_2": across[1]}
