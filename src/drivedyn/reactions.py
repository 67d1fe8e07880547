"""Loads at rigid and pinned bearings: the reactions of the constraints, by virtual work.

A rigid (clamped) or pinned bearing is imposed by the basis functions themselves, so no spring
carries its load.  The load is the work the constrained solution does on a virtual displacement
δ that violates just that one condition: for a harmonic solution q at frequency p,

    R(δ) = δᵀ [K(Ω) − p²·M + i·p·(Ω·G + C)] q − f(δ)

is the force (or moment) the bearing exerts on the shaft along δ (every term of the equations of
motion: strain, inertia, gyroscopic, damping, applied load); the force ON the bearing, reported
like a spring bearing's k·w, is −R.  δ is a Hermite cubic on the shaft's end segment, zero with
its slope at the segment's far end (a disk face or the other bearing), so that it satisfies every
other constraint: δ(end) = 1, δ'(end) = 0 for the force in one plane; δ(end) = 0, δ'(end) = 1
(Euler–Bernoulli) or δφ(end) = 1 (Timoshenko) for a clamp's moment.  δ does not fit the drive's
own basis (which holds the end), so the matrices are those of a *released* discretisation
(bending free at these bearings, with a few more functions, which spans the held fields exactly):
q is mapped onto it exactly, and K, M, G, C come from the same assembly.  Exact for the exact
solution whatever δ; for the Ritz solution it converges with the basis (tests/test_bearing_loads.py:
the lever rule and fixed-end beam formulas, a beam finite-element model, a stiff spring bearing).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .assemble import Discretization, assemble, modal_damping_modes
from .solve import symmetric_modes

__all__ = ["ConstraintReactions"]


def _map(a: Discretization, b: Discretization) -> np.ndarray:
    """P with q_b = P q_a: the same fields on ``b``'s coordinates (``b`` spans ``a``'s bases)."""
    P = np.zeros((b.n, a.n))
    for segs_a, segs_b in zip(a.segments, b.segments, strict=True):
        for sa, sb in zip(segs_a, segs_b, strict=True):
            for f, ba in sa.bases.items():
                bb = sb.bases[f]
                if ba == bb:
                    P[sb.slices[f], sa.slices[f]] = np.eye(ba.size)
                    continue
                x, w = bb.quadrature
                sw = np.sqrt(w)[:, None]
                P[sb.slices[f], sa.slices[f]] = np.linalg.lstsq(sw * bb.values(x), sw * ba.values(x), rcond=None)[0]
    for name, (basis, sl) in a.spans.items():
        P[b.spans[name][1], sl] = np.eye(basis.size)
    for pa, pb in zip(a.plates, b.plates, strict=True):
        for key, sl in pa.slices.items():
            P[pb.slices[key], sl] = np.eye(sl.stop - sl.start)
    return P


def _hermite(x: np.ndarray, x0: float, x1: float, end: float, slope: bool) -> np.ndarray:
    """Cubic on [x0, x1] with value 1 (or slope 1) at ``end`` and value and slope 0 at the other end."""
    h = x1 - x0
    t = (x - x0) / h if end == x0 else (x1 - x) / h  # 0 at the bearing end
    if slope:  # value 0, slope 1 at the end: t(1 − t)²·h, its sign along +x
        return (1.0 if end == x0 else -1.0) * h * t * (1 - t) ** 2
    return 1 - 3 * t**2 + 2 * t**3


@dataclass
class ConstraintReactions:
    """Virtual-work rows of every rigid or pinned bearing's reaction components.

    ``names`` are the outputs (``bearing_<shaft>_<side>_force_uncoupled``, ``..._force_coupled``, and
    for a clamp ``..._moment_uncoupled``, ``..._moment_coupled``); ``rows[key]`` the rows δᵀ A P on
    the drive's full coordinates for each matrix A of the released assembly.
    """

    names: list[str]
    units: list[str]
    bearings: list[str]  # "shaft.side" per component
    disc: Discretization  # the released discretisation
    virtual: np.ndarray  # (components, n_released) δ
    rows: dict[str, np.ndarray]  # "M", "K", "Kc", "Kq", "G", "C" -> (components, n)
    W: np.ndarray  # (components, dof): δᵀ M' P X, the mass products of δ with the drive's modes X
    X: np.ndarray  # (n, dof): M-orthonormal basis of the drive's coordinates (its undamped modes)

    @classmethod
    def of(cls, drive) -> ConstraintReactions | None:
        """The reactions of ``drive``'s rigid and pinned bearings (None: it has none)."""
        system = drive.system
        ends = []
        for i, shaft in enumerate(system.shafts):
            for side, b in (("left", shaft.left_bearing), ("right", shaft.right_bearing)):
                if b is not None and (b.clamps or b.pins):
                    ends.append((i, shaft, side, b))
        if not ends:
            return None
        # the released drive: its own damping (modal damping needs the held drive's modes) is added below
        disc = Discretization(dataclasses.replace(system, damping=None), drive.disc.sizes, released=True)
        mats = assemble(disc, drive.formulation, drive.disk_lever)
        P = _map(drive.disc, disc)
        sc = drive.scales
        names, units, where, virtual = [], [], [], []
        for i, shaft, side, b in ends:
            segs = disc.segments[i]
            seg = segs[0] if side == "left" else segs[-1]
            end = seg.x0 if side == "left" else seg.x1
            stem = f"bearing_{shaft.name}_{side}"
            comps = [("force", f, False) for f in ("u", "v")]
            if b.clamps:
                comps += [("moment", f, True) for f in ("u", "v")]
            for kind, f, slope in comps:
                d = np.zeros(disc.n)
                fld = "phi_" + f if slope and disc.timoshenko[i] else f
                basis = seg.bases[fld]
                x, w = basis.quadrature
                sw = np.sqrt(w)
                target = _hermite(x, seg.x0, seg.x1, end, slope and not disc.timoshenko[i])
                d[seg.slices[fld]] = np.linalg.lstsq(sw[:, None] * basis.values(x), sw * target, rcond=None)[0]
                virtual.append(d)
                names.append(f"{stem}_{kind}_{'coupled' if f == 'v' else 'uncoupled'}")
                units.append("E1·Isy1/L1²" if kind == "force" else "E1·Isy1/L1")
                where.append(f"{shaft.name}.{side}")
        V = np.array(virtual)
        zero = np.zeros_like(mats.M)
        C = mats.C if mats.C is not None else zero
        dd = system.damping
        if dd:  # the drive's Rayleigh damping on the released matrices (its modal damping: see below)
            C = C + dd.mass_proportional * sc.time * mats.M + dd.stiffness_proportional / sc.time * mats.K
        rows = {
            "M": V @ mats.M @ P,
            "K": V @ mats.K @ P,
            "Kc": V @ mats.Kc @ P,
            "Kq": V @ (mats.Kq if mats.Kq is not None else zero) @ P,
            "G": V @ mats.G @ P,
            "C": V @ C @ P,
        }
        # δ made M-orthogonal to the drive's coordinates: δ⊥ = δ − T M_r⁻¹ Tᵀ Pᵀ M' δ, with M_r⁻¹ = ΦΦᵀ
        # from the undamped modes (K factored: M_r itself is ill-conditioned).  The two give the same
        # reaction for a solution of the equations as assembled (they differ by a trial function, on
        # which the residual vanishes); δ⊥ also gives it for a modal response, whose modal damping
        # forces, C = MΦ diag(2ζω) ΦᵀM like the inertia, do no work on δ⊥.
        # The correction uses the drive's matrices less its modal damping, which, like a response's
        # modal damping ratios, is thereby extended to δ through mass products (C = MΦ diag ΦᵀM).
        X = drive.red.T @ symmetric_modes(drive.M, drive.K)[1]
        W = rows["M"] @ X
        Cd = drive.mats.C
        if dd and dd.modal:
            Xm, g = modal_damping_modes(drive.mats)
            F = drive.mats.M @ Xm
            Cd = Cd - (F * g) @ F.T
        full = {"M": drive.mats.M, "K": drive.mats.K, "Kc": drive.mats.Kc, "Kq": drive.mats.Kq, "G": drive.mats.G, "C": Cd}
        for key, A in full.items():
            if A is not None:
                rows[key] = rows[key] - W @ (X.T @ A)
        return cls(names, units, where, disc, V, rows, W, X)

    def matrices_at(self, speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(δᵀK(Ω)P, δᵀMP, δᵀ(ΩG + C)P) at dimensionless speed Ω."""
        r = self.rows
        return r["K"] - speed**2 * r["Kc"] + speed * r["Kq"], r["M"], speed * r["G"] + r["C"]

    def loads(self, q: np.ndarray, p, speed: float, work: np.ndarray) -> np.ndarray:
        """Force (moment) on each bearing, (components, S), for full-coordinate solutions q (n, S) at
        frequencies p (S,), with ``work`` = f(δ) of the applied load per component ((components,) or (components, S))."""
        K, M, D = self.matrices_at(speed)
        p = np.asarray(p, dtype=float)
        return -(K @ q - p**2 * (M @ q) + 1j * p * (D @ q) - np.reshape(work, (len(self.names), -1)))

    def load_work(self, f_released: np.ndarray, f: np.ndarray) -> np.ndarray:
        """f(δ⊥) per component of a load given on the released coordinates and on the drive's (full)."""
        return self.virtual @ f_released - self.W @ (self.X.T @ f)
