"""Independent reference solutions for drivedyn's models (test-suite only).

Nothing here uses drivedyn's basis, assembly or solver modules.  drivedyn is used only to *read*
input data (:func:`from_drive_system` reads the SI parts and converts them with
:class:`drivedyn.scales.Scales`).  Everything is in the dissertation's dimensionless units.

Two independent kinds of reference:

* A finite-element discretisation of the same energies (MODELS.md, eqs. 2.2-2.3, 3.2-3.3):
  Hermite-cubic Euler-Bernoulli elements in both bending planes, quadratic Lagrange elements in
  torsion, rigid mid-span disks as a rigid link between the nodes at s and s+h (the slave node's
  degrees of freedom are eliminated by the matching conditions 2.12-2.21 through a transformation
  matrix T), disk inertia on (w + hc*w', w', theta) of the node at s, coupling springs as rank-one
  stiffnesses.  Both element families converge like h**4 in the eigenvalues, so two meshes (h and
  h/2) are combined by Richardson extrapolation, which also yields an error estimate.
* Exact (characteristic-equation) solutions of single shafts: clamped-clamped beam with a rigid
  disk, free-free torsion with a disk, and a spinning cantilever with a gyroscopic tip disk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import brentq, linear_sum_assignment

from drivedyn.model import BeltSpan, DriveSystem, GearMesh
from drivedyn.scales import Scales

# ---------------------------------------------------------------------------------------------
# dimensionless input data
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RefShaft:
    """A uniform shaft on [0, length] (dimensionless)."""

    length: float
    mass: float  # rho*A
    ei_v: float  # coupled plane (v)
    ei_u: float  # uncoupled plane (u)
    gj: float
    rho_j: float
    clamp_left: bool = True
    clamp_right: bool = True
    ea: float = 0.0  # axial rigidity; 0: no axial field
    axial_left: str | float = "free"  # "free", "rigid" or a thrust-spring stiffness
    axial_right: str | float = "free"


@dataclass(frozen=True)
class RefDisk:
    """A rigid disk with its left face at station s (a tip disk has s == shaft length)."""

    shaft: int
    s: float
    h: float
    hc: float
    m: float
    im: float  # polar
    icy: float  # tilt of the v plane (gamma = v')
    icz: float  # tilt of the u plane (psi = u')
    radius: float


@dataclass(frozen=True)
class RefCoupling:
    """'mesh' (helix beta, tilt spring kt on gamma1-gamma2) or 'belt' (twist spring kt on psi1-psi2)."""

    kind: str
    d1: int
    d2: int
    k: float
    kt: float = 0.0
    beta: float = 0.0  # rad


@dataclass(frozen=True)
class RefSystem:
    shafts: tuple[RefShaft, ...]
    disks: tuple[RefDisk, ...] = ()
    couplings: tuple[RefCoupling, ...] = ()

    def sigma(self) -> tuple[float, ...]:
        """Signed spin ratio of each shaft: each coupling makes its shafts counter-rotate, R1/R2."""
        ratio: dict[int, float] = {0: 1.0}
        for _ in range(len(self.shafts)):
            for c in self.couplings:
                a, b = self.disks[c.d1], self.disks[c.d2]
                for p, q in ((a, b), (b, a)):
                    if p.shaft in ratio and q.shaft not in ratio:
                        ratio[q.shaft] = -ratio[p.shaft] * p.radius / q.radius
        return tuple(ratio.get(i, 0.0) for i in range(len(self.shafts)))


def from_drive_system(system: DriveSystem) -> RefSystem:
    """Read a drivedyn system's SI data into dimensionless reference data (scales of eq. 2.1)."""
    sc = Scales.of(system)
    L, rho, ei = sc.length, sc.mass_per_length, sc.bending_rigidity
    # the reference models the dissertation's parts only: refuse anything else rather than mis-model it
    for s in system.shafts:
        if getattr(s, "theory", "euler-bernoulli") != "euler-bernoulli":
            raise NotImplementedError(f"shaft {s.name}: only Euler-Bernoulli shafts")
        for b in (s.left_bearing, s.right_bearing):
            if b is not None and getattr(b, "kind", "rigid") != "rigid":
                raise NotImplementedError(f"shaft {s.name}: only rigid bearings")
    for c in system.couplings:
        if getattr(c, "line_angle_deg", 0.0) != 0.0 or not getattr(c, "counter_rotating", True):
            raise NotImplementedError(
                f"coupling {c.name}: only the dissertation's layout (line of action in the v plane, counter-rotating)"
            )
    shafts = tuple(
        RefShaft(
            s.length / L,
            s.mass_per_length / rho,
            s.bending_rigidity_coupled / ei,
            s.bending_rigidity_uncoupled / ei,
            s.torsional_rigidity / ei,
            s.polar_inertia_per_length / (rho * L**2),
            s.left_bearing is not None,
            s.right_bearing is not None,
            getattr(s, "axial_rigidity", None) * L**2 / ei if getattr(s, "axial_rigidity", None) else 0.0,
            *(_axial_end(b, L**3 / ei) for b in (s.left_bearing, s.right_bearing)),
        )
        for s in system.shafts
    )
    names = [s.name for s in system.shafts]
    disks = tuple(
        RefDisk(
            names.index(d.shaft),
            d.position / L,
            d.thickness / L,
            d.com_offset / L,
            d.mass / (rho * L),
            d.polar_inertia / (rho * L**3),
            d.diametral_inertia_coupled / (rho * L**3),
            d.diametral_inertia_uncoupled / (rho * L**3),
            d.radius / L,
        )
        for d in system.disks
    )
    dnames = [d.name for d in system.disks]
    couplings = []
    for c in system.couplings:
        i, j = dnames.index(c.disk_1), dnames.index(c.disk_2)
        if isinstance(c, GearMesh):
            couplings.append(
                RefCoupling("mesh", i, j, c.stiffness * L**3 / ei, c.tilt_stiffness * L / ei, math.radians(c.helix_angle_deg))
            )
        elif isinstance(c, BeltSpan):
            couplings.append(RefCoupling("belt", i, j, c.stiffness * L**3 / ei, c.twist_stiffness * L / ei))
        else:  # pragma: no cover
            raise TypeError(c)
    return RefSystem(shafts, disks, tuple(couplings))


def _axial_end(b, scale: float) -> str | float:
    kind = getattr(b, "axial", "free") if b is not None else "free"
    return b.axial_stiffness * scale if kind == "flexible" else kind


# ---------------------------------------------------------------------------------------------
# finite elements
# ---------------------------------------------------------------------------------------------


def hermite_element(le: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness (per unit EI) and consistent mass (per unit rho*A) of a Hermite-cubic beam element.

    Degrees of freedom (w1, w1', w2, w2').
    """
    k = (
        np.array(
            [
                [12, 6 * le, -12, 6 * le],
                [6 * le, 4 * le**2, -6 * le, 2 * le**2],
                [-12, -6 * le, 12, -6 * le],
                [6 * le, 2 * le**2, -6 * le, 4 * le**2],
            ]
        )
        / le**3
    )
    m = np.array(
        [
            [156, 22 * le, 54, -13 * le],
            [22 * le, 4 * le**2, 13 * le, -3 * le**2],
            [54, 13 * le, 156, -22 * le],
            [-13 * le, -3 * le**2, -22 * le, 4 * le**2],
        ]
    ) * (le / 420)
    return k, m


def quadratic_element(le: float) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness (per unit GJ) and mass (per unit rho*J) of a 3-node Lagrange element (left, mid, right)."""
    k = np.array([[7, -8, 1], [-8, 16, -8], [1, -8, 7]]) / (3 * le)
    m = np.array([[4, 2, -1], [2, 16, 2], [-1, 2, 4]]) * (le / 30)
    return k, m


TORSION_FACTOR = 2  # torsion elements per bending element


class _DofMap:
    """Full (per-segment, unconnected) dofs as linear combinations of the independent ones."""

    def __init__(self) -> None:
        self.n_full = 0
        self.n_red = 0
        self.entries: list[tuple[int, int, float]] = []

    def new(self) -> dict[int, float]:
        self.n_red += 1
        return {self.n_red - 1: 1.0}

    def place(self, expr: dict[int, float]) -> int:
        f = self.n_full
        self.n_full += 1
        self.entries += [(f, c, v) for c, v in expr.items()]
        return f

    def T(self) -> sp.csr_matrix:
        r, c, v = zip(*self.entries) if self.entries else ((), (), ())
        return sp.csr_matrix((v, (r, c)), shape=(self.n_full, self.n_red))


def _lin(*terms: tuple[float, dict[int, float]]) -> dict[int, float]:
    out: dict[int, float] = {}
    for a, e in terms:
        for k, v in e.items():
            out[k] = out.get(k, 0.0) + a * v
    return out


class FEModel:
    """Finite-element matrices of a :class:`RefSystem` in independent coordinates.

    Equations of motion M q'' + Ω·G q' + (K − Ω²·Kc) q = 0, K = sum of ``K_parts`` (keyed by
    drivedyn's energy-category names).  ``point[j]`` holds sparse rows of disk j's functionals
    (u, v, psi = u', gamma = v', theta, uc, vc at its left face or tip), ``coupling_rows[c]`` the
    rows of coupling c's deflections ('delta', 'tilt').

    Parameters
    ----------
    ref:
        The system.
    density:
        Elements per unit length (each shaft segment gets at least 4).
    refine:
        Multiplies every segment's element count (the Romberg levels use 1, 2 and 4).
    formulation:
        'static', 'inertial' or 'dissertation'.
    disk_lever:
        Dissertation only: 'printed' (lever L + hc on tip disks) or 'rigid' (lever 0).
    """

    def __init__(self, ref: RefSystem, density: float, refine: int = 1, formulation: str = "static", disk_lever: str = "printed"):
        self.ref = ref
        dm = _DofMap()
        self._elems: list[tuple[int, str, list[np.ndarray], float]] = []  # (shaft, field, element dof lists, le)
        ends: dict[tuple[int, float], dict[str, dict[int, float]]] = {}  # (shaft, x) -> exprs at segment end
        theta_dofs: list[np.ndarray] = []  # independent torsion dofs of each shaft
        self.axial_ends: dict[tuple[int, str], dict[int, float]] = {}  # (shaft, side) -> axial expr at the end
        for i, sh in enumerate(ref.shafts):
            cuts = [0.0]
            for d in sorted((d for d in ref.disks if d.shaft == i), key=lambda d: d.s):
                if math.isclose(d.s, sh.length):
                    continue  # tip disk
                cuts += [d.s, d.s + d.h]
            cuts.append(sh.length)
            segs = [(cuts[k], cuts[k + 1]) for k in range(0, len(cuts), 2)]
            counts = [refine * max(4, math.ceil((x1 - x0) * density - 1e-9)) for x0, x1 in segs]
            for fld in ("u", "v"):
                prev = None
                for k, ((x0, x1), ne) in enumerate(zip(segs, counts)):
                    nodes = []
                    for j in range(ne + 1):
                        if j == 0 and k > 0:
                            h = x0 - segs[k - 1][1]
                            w, s = _lin((1.0, prev[0]), (h, prev[1])), prev[1]  # rigid link (2.12-2.21)
                        elif (j == 0 and sh.clamp_left) or (j == ne and k == len(segs) - 1 and sh.clamp_right):
                            w, s = {}, {}
                        else:
                            w, s = dm.new(), dm.new()
                        nodes.append((w, s, dm.place(w), dm.place(s)))
                    prev = nodes[-1][:2]
                    ends.setdefault((i, x1), {})[fld] = prev[0]
                    ends[(i, x1)][fld + "'"] = prev[1]
                    dofs = [np.array([nodes[e][2], nodes[e][3], nodes[e + 1][2], nodes[e + 1][3]]) for e in range(ne)]
                    self._elems.append((i, fld, dofs, (x1 - x0) / ne))
            prev = None
            theta_start = dm.n_red
            # torsion (a second-order operator, round-off ~ h⁻² only) gets twice the elements
            for k, ((x0, x1), ne) in enumerate(zip(segs, [TORSION_FACTOR * c for c in counts])):
                ids = []
                for j in range(2 * ne + 1):
                    t = prev if (j == 0 and k > 0) else dm.new()  # theta(s + h) = theta(s)
                    ids.append(dm.place(t))
                    if j == 2 * ne:
                        prev = t
                ends.setdefault((i, x1), {})["theta"] = prev
                dofs = [np.array(ids[2 * e : 2 * e + 3]) for e in range(ne)]
                self._elems.append((i, "theta", dofs, (x1 - x0) / ne))
            theta_dofs.append(np.arange(theta_start, dm.n_red))
            if sh.ea:
                # axial bar: quadratic elements like torsion, a(s + h) = a(s) across a disk, a = 0 at a held end
                prev = None
                for k, ((x0, x1), ne) in enumerate(zip(segs, [TORSION_FACTOR * c for c in counts])):
                    ids = []
                    for j in range(2 * ne + 1):
                        held = (j == 0 and k == 0 and sh.axial_left == "rigid") or (
                            j == 2 * ne and k == len(segs) - 1 and sh.axial_right == "rigid"
                        )
                        a = prev if (j == 0 and k > 0) else ({} if held else dm.new())
                        if j == 0 and k == 0:
                            self.axial_ends[(i, "left")] = a
                        ids.append(dm.place(a))
                        if j == 2 * ne:
                            prev = a
                    ends.setdefault((i, x1), {})["axial"] = prev
                    dofs = [np.array(ids[2 * e : 2 * e + 3]) for e in range(ne)]
                    self._elems.append((i, "axial", dofs, (x1 - x0) / ne))
                self.axial_ends[(i, "right")] = prev
        self.n_full, self.n = dm.n_full, dm.n_red
        self.theta_dofs = theta_dofs
        T = dm.T()
        self.T = T

        def rowvec(expr: dict[int, float]) -> sp.csr_matrix:
            c = list(expr)
            return sp.csr_matrix((list(expr.values()), ([0] * len(c), c)), shape=(1, self.n))

        # disk functionals at the node of the disk's left face (tip: the shaft end)
        self.point: list[dict[str, sp.csr_matrix]] = []
        for d in ref.disks:
            e = next(v for (i, x), v in ends.items() if i == d.shaft and math.isclose(x, d.s, rel_tol=1e-12, abs_tol=1e-14))
            r = {
                "u": rowvec(e["u"]),
                "v": rowvec(e["v"]),
                "psi": rowvec(e["u'"]),
                "gamma": rowvec(e["v'"]),
                "theta": rowvec(e["theta"]),
                "axial": rowvec(e.get("axial", {})),
            }
            r["uc"] = r["u"] + d.hc * r["psi"]
            r["vc"] = r["v"] + d.hc * r["gamma"]
            self.point.append(r)

        sigma = ref.sigma() if formulation != "static" else tuple(0.0 for _ in ref.shafts)
        nf = self.n_full

        def full(rows, cols, vals) -> sp.csr_matrix:
            return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(nf, nf))

        K_full: dict[str, tuple[list, list, list]] = {}
        M_acc: tuple[list, list, list] = ([], [], [])
        UV: tuple[list, list, list] = ([], [], [])  # shaft mass coupling u-dof (row) with v-dof (col), times sigma
        Kc_acc: tuple[list, list, list] = ([], [], [])
        cat = {"u": "bending_{}_uncoupled", "v": "bending_{}_coupled", "theta": "torsion_{}", "axial": "axial_{}"}
        per_field: dict[tuple[int, str], list[np.ndarray]] = {}
        for i, fld, dofs, le in self._elems:
            sh = ref.shafts[i]
            if fld == "theta":
                ke, me = quadratic_element(le)
                stiff, mass = sh.gj, sh.rho_j
            elif fld == "axial":
                ke, me = quadratic_element(le)
                stiff, mass = sh.ea, sh.mass
            else:
                ke, me = hermite_element(le)
                stiff, mass = (sh.ei_u if fld == "u" else sh.ei_v), sh.mass
            acc = K_full.setdefault(cat[fld].format(i + 1), ([], [], []))
            for dd in dofs:
                rr, cc = np.meshgrid(dd, dd, indexing="ij")
                acc[0].append(rr.ravel())
                acc[1].append(cc.ravel())
                acc[2].append((stiff * ke).ravel())
                M_acc[0].append(rr.ravel())
                M_acc[1].append(cc.ravel())
                M_acc[2].append((mass * me).ravel())
            per_field.setdefault((i, fld), []).extend(dofs)
        if formulation == "dissertation":
            # shaft in the rotating frame: 1/2 rho A [(u' - s W v)^2 + (v' + s W u)^2]
            for i, sh in enumerate(ref.shafts):
                s = sigma[i]
                le_u = [le for (j, f, dofs, le) in self._elems if j == i and f == "u" for _ in dofs]
                for du, dv, le in zip(per_field[(i, "u")], per_field[(i, "v")], le_u):
                    _, me = hermite_element(le)
                    rr, cc = np.meshgrid(du, dv, indexing="ij")
                    UV[0].append(rr.ravel())
                    UV[1].append(cc.ravel())
                    UV[2].append((s * sh.mass * me).ravel())
                    for d in (du, dv):
                        r2, c2 = np.meshgrid(d, d, indexing="ij")
                        Kc_acc[0].append(r2.ravel())
                        Kc_acc[1].append(c2.ravel())
                        Kc_acc[2].append((s**2 * sh.mass * me).ravel())

        def red(A: sp.csr_matrix) -> sp.csr_matrix:
            return (T.T @ A @ T).tocsr()

        self.K_parts = {c: red(full(*v)) for c, v in K_full.items()}
        M = red(full(*M_acc))
        if UV[0]:
            C = red(full(*UV))
            G = 2.0 * (C.T - C)  # d/dt dL/dq' - dL/dq of s W rho A (u v' - v u')
            Kc = red(full(*Kc_acc))
        else:
            G = sp.csr_matrix((self.n, self.n))
            Kc = sp.csr_matrix((self.n, self.n))

        def outer(a, b):
            return (a.T @ b).tocsr()

        def kinetic(w: float, a, b=None, s: float = 0.0) -> None:
            """1/2 w (a q' + s W b q)^2: M += w a'a, G += w s (a'b - b'a), Kc += w s^2 b'b."""
            nonlocal M, G, Kc
            M = M + w * outer(a, a)
            if b is not None and s != 0.0:
                G = G + w * s * (outer(a, b) - outer(b, a))
                Kc = Kc + w * s**2 * outer(b, b)

        for d, r in zip(ref.disks, self.point):
            s = sigma[d.shaft]
            kinetic(d.im, r["theta"])
            if ref.shafts[d.shaft].ea:
                kinetic(d.m, r["axial"])
            if formulation == "dissertation":
                tip = math.isclose(d.s, ref.shafts[d.shaft].length)
                lever = d.s + d.hc if (tip and disk_lever == "printed") else 0.0
                kinetic(d.m, r["uc"] + lever * r["psi"], -r["vc"], s)
                kinetic(d.m, r["vc"] + lever * r["gamma"], r["uc"], s)
                kinetic(d.icy, r["gamma"], r["psi"], s)
                kinetic(d.icz, r["psi"], -r["gamma"], s)
            else:
                kinetic(d.m, r["uc"])
                kinetic(d.m, r["vc"])
                kinetic(d.icz, r["psi"])
                kinetic(d.icy, r["gamma"])
                if formulation == "inertial" and s != 0.0:
                    # axis n = (1, psi, gamma), H = Ip s W n + ...: psi-row + Ip s W gamma', gamma-row - Ip s W psi'
                    G = G + d.im * s * (outer(r["psi"], r["gamma"]) - outer(r["gamma"], r["psi"]))

        self.coupling_rows: list[dict[str, sp.csr_matrix]] = []
        for c in ref.couplings:
            a, b = ref.disks[c.d1], ref.disks[c.d2]
            ra, rb = self.point[c.d1], self.point[c.d2]
            tangential = a.radius * ra["theta"] + b.radius * rb["theta"] - ra["vc"] + rb["vc"]
            if c.kind == "mesh":
                axial = a.radius * ra["psi"] + b.radius * rb["psi"] + ra["axial"] - rb["axial"]  # contact points' relative axial motion
                delta = math.sin(c.beta) * axial + math.cos(c.beta) * tangential
                self._add_k("mesh", c.k, delta)
                if c.kt:
                    self._add_k("mesh_tilt", c.kt, ra["gamma"] - rb["gamma"])
                self.coupling_rows.append({"delta": delta, "tilt": ra["gamma"] - rb["gamma"]})
            else:
                self._add_k("belt_longitudinal", c.k, tangential)
                self._add_k("belt_twist", c.kt, ra["psi"] - rb["psi"])
                self.coupling_rows.append({"delta": tangential, "tilt": ra["psi"] - rb["psi"]})
        for i, sh in enumerate(ref.shafts):
            for side, k in (("left", sh.axial_left), ("right", sh.axial_right)):
                if sh.ea and not isinstance(k, str):
                    self._add_k(f"bearing_{i + 1}_{side}_axial", k, rowvec(self.axial_ends[(i, side)]))
        self.M = M.tocsc()
        self.G = G.tocsc()
        self.Kc = Kc.tocsc()

    def _add_k(self, cat: str, k: float, row: sp.csr_matrix) -> None:
        self.K_parts[cat] = self.K_parts.get(cat, sp.csr_matrix((self.n, self.n))) + k * (row.T @ row).tocsr()

    @property
    def K(self) -> sp.csc_matrix:
        return sum(self.K_parts.values()).tocsc()


# ---------------------------------------------------------------------------------------------
# eigen-solutions of the FE model
# ---------------------------------------------------------------------------------------------


def static_modes(
    fe: FEModel, count: int, shift: float = -1.0, deflate: float = 1e8, vectors: bool = True
) -> tuple[np.ndarray, np.ndarray | None]:
    """Lowest ``count`` (ω, mass-normalised shapes) of K x = ω² M x, rigid-body modes first at ω = 0.

    The rigid rotations Φ are deflated (K + deflate·MΦΦᵀM moves them to ω² = deflate, Woodbury
    keeps the shift-invert solve sparse) and reported explicitly, so round-off never turns them
    into a small positive frequency.
    """
    phi = rigid_modes(fe)
    r = phi.shape[1]
    lu = spla.splu((fe.K - shift * fe.M).tocsc())
    U = fe.M @ phi
    Z = lu.solve(U) if r else U
    ZC = Z @ np.linalg.inv(np.eye(r) / deflate + U.T @ Z)

    def solve(x: np.ndarray) -> np.ndarray:
        z = lu.solve(x)
        return z - ZC @ (U.T @ z)

    opinv = spla.LinearOperator((fe.n, fe.n), matvec=solve, dtype=float)
    k = min(count - r + 6, fe.n - 2)
    out = spla.eigsh(fe.K, k=k, M=fe.M, sigma=shift, which="LM", OPinv=opinv, tol=0.0, return_eigenvectors=vectors)
    lam, X = out if vectors else (out, None)
    if np.any(lam > 0.25 * deflate):
        raise RuntimeError("the deflated rigid-body modes entered the requested range: raise `deflate`")
    order = np.argsort(lam)[: count - r]
    if not vectors:
        return np.concatenate([np.zeros(r), np.sqrt(lam[order])]), None
    lam, X = lam[order], X[:, order]
    X = X / np.sqrt(np.einsum("ik,ik->k", X, fe.M @ X))
    return np.concatenate([np.zeros(r), np.sqrt(lam)]), np.hstack([phi, X])


def rigid_modes(fe: FEModel) -> np.ndarray:
    """Mass-normalised rigid-body rotations (n × r): combinations of uniform shaft twists with zero strain energy."""
    cols = []
    for i in range(len(fe.ref.shafts)):
        e = np.zeros(fe.n)
        # uniform twist of shaft i: every torsion dof of the shaft equals 1
        e[fe.theta_dofs[i]] = 1.0
        cols.append(e)
    P = np.array(cols).T
    # a uniform twist strains no shaft (exactly, not just to round-off): only the couplings can resist it
    coupling = [k for c, k in fe.K_parts.items() if not c.startswith(("bending_", "torsion_"))]
    kp = P.T @ (sum(coupling) @ P) if coupling else np.zeros((P.shape[1], P.shape[1]))
    w, v = np.linalg.eigh(kp)
    null = P @ v[:, w <= 1e-10 * max(np.abs(w).max(), 1e-300)]
    mr = null.T @ (fe.M @ null)
    lw, lv = np.linalg.eigh(mr)
    return null @ lv / np.sqrt(lw)


def gyroscopic_eigenvalues(fe: FEModel, speed: float, count: int, shift: float = 1e-2, deflate: float = 1e6) -> np.ndarray:
    """Eigenvalues λ of M q'' + Ω G q' + (K − Ω² Kc) q = 0, one per ± pair, ordered as drivedyn does.

    First-order form x = [q'; q]: A x' + B x = 0 with A = diag(M, I), B = [[ΩG, K − Ω²Kc], [−I, 0]];
    shift-invert about a small real shift s, so that purely imaginary eigenvalues come out in
    exact order of |ω|.  The rigid-body rotations φ (Kφ = Gφ = Kcφ = 0, a defective double zero in
    first-order form) are moved to ω = sqrt(deflate) by adding deflate·MφφᵀM to the stiffness,
    which leaves every other eigenpair unchanged (those satisfy φᵀMq = 0); the rank-r update is
    applied with the Woodbury identity so that the sparse LU stays sparse.  Of each pair the
    eigenvalue with Im λ > 0 is kept (a real pair ±σ by +σ); ordered by Im λ, then by −Re λ.
    """
    n = fe.n
    eye = sp.identity(n, format="csc")
    Keff = (fe.K - speed**2 * fe.Kc).tocsc()
    A = sp.block_diag([fe.M, eye], format="csc")
    B = sp.bmat([[speed * fe.G, Keff], [-eye, None]], format="csc")
    lu = spla.splu((-B - shift * A).tocsc())
    Mphi = fe.M @ rigid_modes(fe)
    U = np.vstack([-deflate * Mphi, np.zeros_like(Mphi)])
    V = np.vstack([np.zeros_like(Mphi), Mphi])
    Z = lu.solve(U) if U.shape[1] else U
    ZC = Z @ np.linalg.inv(np.eye(U.shape[1]) + V.T @ Z)  # r × r capacitance, r = rigid-mode count

    def matvec(x: np.ndarray) -> np.ndarray:
        z = lu.solve(A @ x)
        return z - ZC @ (V.T @ z)

    op = spla.LinearOperator((2 * n, 2 * n), matvec=matvec, dtype=float)
    nev = min(2 * count + 8, 2 * n - 2)
    nu = spla.eigs(op, k=nev, which="LM", tol=0.0, return_eigenvectors=False, ncv=min(2 * n, 2 * nev + 20))
    lam = shift + 1.0 / nu
    if np.any(np.abs(lam) > 0.5 * math.sqrt(deflate)):
        raise RuntimeError("the deflated rigid-body modes entered the requested range: raise `deflate`")
    tol = 1e-9 * np.abs(lam).max()
    keep = order_eigenvalues(lam[(lam.imag > tol) | ((np.abs(lam.imag) <= tol) & (lam.real > 0))])
    if keep.size < count + 2:
        raise RuntimeError("not enough eigenvalues converged")
    return keep[:count]


def order_eigenvalues(lam: np.ndarray, rtol: float = 1e-7) -> np.ndarray:
    """Sort by Im λ; eigenvalues whose Im λ agree to ``rtol`` (a flutter pair ±σ + iω) by −Re λ."""
    lam = lam[np.argsort(lam.imag, kind="stable")]
    out: list[complex] = []
    group: list[complex] = []
    for x in lam:
        if group and abs(x.imag - group[0].imag) > rtol * max(abs(x), 1e-3):
            out += sorted(group, key=lambda z: -z.real)
            group = []
        group.append(x)
    out += sorted(group, key=lambda z: -z.real)
    return np.array(out, dtype=complex)


def match_eigenvalues(ref: np.ndarray, other: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pair every ``ref`` eigenvalue with a distinct ``other`` one, minimising relative distances.

    Returns (indices into ``other`` for each ref entry, relative distances).
    """
    cost = np.abs(ref[:, None] - other[None, :]) / np.maximum(np.abs(ref), 1e-3)[:, None]
    rows, cols = linear_sum_assignment(cost)
    idx = np.empty(ref.size, dtype=int)
    idx[rows] = cols
    return idx, cost[np.arange(ref.size), idx]


# ---------------------------------------------------------------------------------------------
# cached results with Romberg extrapolation in h
# ---------------------------------------------------------------------------------------------
# Both element families have eigenvalue errors c4·h⁴ + c6·h⁶ + … on meshes refined uniformly, so
# three meshes (h, h/2, h/4) are combined: R1 = f + (f − f_coarse)/15 removes h⁴, then
# R2 = R1 + (R1 − R1_coarse)/63 removes h⁶.  Meshes stay coarse because round-off grows like h⁻⁴
# (the pencil's condition number).  Densities are elements per unit length on the coarsest mesh.

DENSITY = 30.0  # static (Ch. 2): 30, 60, 120 elements per unit length
DENSITY_SPIN = 10.0  # first-order gyroscopic form (Chs. 3-4): 10, 20, 40
LEVELS = (1, 2, 4)


@lru_cache(maxsize=96)
def fe_model(
    ref: RefSystem, density: float = DENSITY, refine: int = 1, formulation: str = "static", disk_lever: str = "printed"
) -> FEModel:
    return FEModel(ref, density, refine, formulation, disk_lever)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _romberg(f: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Extrapolated values and the size of the last correction (a conservative error estimate)."""
    a = f[1] + (f[1] - f[0]) / 15.0
    b = f[2] + (f[2] - f[1]) / 15.0
    r = b + (b - a) / 63.0
    return r, np.abs(r - b)


@lru_cache(maxsize=64)
def fe_static(ref: RefSystem, count: int, density: float = DENSITY) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """(extrapolated ω, relative error estimate, energy fractions per category on the finest mesh)."""
    f = []
    for r in LEVELS:
        w, X = static_modes(fe_model(ref, density, r), count, vectors=r == LEVELS[-1])
        f.append(w)
    fine = fe_model(ref, density, LEVELS[-1])
    w, err = _romberg(f)
    energies = {c: 0.5 * np.einsum("ik,ik->k", X, K @ X) for c, K in fine.K_parts.items()}
    total = sum(energies.values())
    safe = np.where(f[-1] > 0, total, np.inf)  # rigid-body modes carry no strain energy
    fractions = {c: _frozen(e / safe) for c, e in energies.items()}
    return _frozen(w), _frozen(err / np.maximum(w, 1.0)), fractions


@lru_cache(maxsize=128)
def fe_gyroscopic(
    ref: RefSystem,
    speed: float,
    count: int,
    formulation: str = "inertial",
    disk_lever: str = "printed",
    density: float = DENSITY_SPIN,
) -> tuple[np.ndarray, np.ndarray]:
    """(extrapolated eigenvalues λ = σ + iω in drivedyn's order, relative error estimate)."""
    f = [gyroscopic_eigenvalues(fe_model(ref, density, r, formulation, disk_lever), speed, count + 4) for r in LEVELS]
    # pair the meshes' eigenvalues by distance, not by position: members of a flutter pair share Im λ
    for k in (1, 2):
        idx, _ = match_eigenvalues(f[k], f[k - 1])
        f[k - 1] = f[k - 1][idx]
    lam, err = _romberg(f)
    order = [int(np.flatnonzero(lam == x)[0]) for x in order_eigenvalues(lam)][:count]
    lam, err = lam[order], err[order]
    return _frozen(lam), _frozen(err / np.maximum(np.abs(lam), 1e-3))


# ---------------------------------------------------------------------------------------------
# exact single-shaft solutions (characteristic equations, roots by bracketing + Brent)
# ---------------------------------------------------------------------------------------------


def _roots(f, lo: float, hi: float, count: int, step: float, rel: float = 2e-3) -> np.ndarray:
    """The first ``count`` sign changes of f on (lo, hi], refined with brentq.

    The scan step is ``max(step, rel*x)``: roots of these problems grow like n² so their relative
    spacing ~ 2/n stays far above ``rel`` for the mode counts used here.
    """
    out: list[float] = []
    x0, f0 = lo, f(lo)
    while len(out) < count:
        x1 = x0 + max(step, rel * x0)
        if x1 > hi:
            raise RuntimeError("not enough roots in range")
        f1 = f(x1)
        if f0 == 0.0:
            out.append(x0)
        elif f0 * f1 < 0:
            out.append(brentq(f, x0, x1, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))
        x0, f0 = x1, f1
    return np.array(out)


def clamped_beam_roots(count: int, kind: str = "clamped-clamped") -> np.ndarray:
    """Roots βL of cos βL cosh βL = 1 (clamped-clamped) or = −1 (cantilever)."""
    c = 1.0 if kind == "clamped-clamped" else -1.0
    # divide by cosh to keep the function O(1)
    return _roots(lambda b: np.cos(b) - c / np.cosh(b), 0.5, 200.0, count, 0.05)


def _phi(k: float, x: float) -> np.ndarray:
    """Clamped-at-0 beam functions (cos - cosh, sin - sinh) and their x-derivatives 0..3: shape (4, 2)."""
    c, s, ch, sh = math.cos(k * x), math.sin(k * x), math.cosh(k * x), math.sinh(k * x)
    return np.array(
        [
            [c - ch, s - sh],
            [k * (-s - sh), k * (c - ch)],
            [k**2 * (-c - ch), k**2 * (-s - sh)],
            [k**3 * (s - sh), k**3 * (-c - ch)],
        ]
    )


def beam_disk_frequencies(
    length: float, ei: float, mass: float, s: float, h: float, hc: float, m: float, inertia: float, count: int
) -> np.ndarray:
    """Exact frequencies of a clamped-clamped Euler-Bernoulli beam with a rigid disk on [s, s+h].

    Left span Z = A φ1(x) + B φ2(x), right span Z = C φ1(L−x) + D φ2(L−x); matching (2.12-2.16) and
    the disk's force and moment balance (natural conditions of V − ω²T with the disk energy
    ½m(Z(s) + hc Z'(s))² + ½I Z'(s)²).
    """

    def det(w: float) -> float:
        k = (mass * w**2 / ei) ** 0.25
        pl = _phi(k, s)  # left span at s
        pr = _phi(k, length - s - h) * np.array([1, -1, 1, -1])[:, None]  # right span at s + h, x-derivatives
        wl = pl[0] + hc * pl[1]
        rows = np.array(
            [
                np.r_[-(pl[0] + h * pl[1]), pr[0]],
                np.r_[-pl[1], pr[1]],
                np.r_[-ei * pl[3] - w**2 * m * wl, ei * pr[3]],
                np.r_[ei * pl[2] - w**2 * (m * hc * wl + inertia * pl[1]), -ei * pr[2] + h * ei * pr[3]],
            ]
        )
        scale = math.cosh(k * s) * math.cosh(k * (length - s - h)) * (1 + k**3) ** 2
        return float(np.linalg.det(rows)) / scale

    wmax = 2.0 * (ei / mass) ** 0.5 * (math.pi * (count + 3) / min(s, length - s - h)) ** 2
    return _roots(det, 1e-6, wmax, count, step=_step(det, ei, mass, length))


def _step(det, ei: float, mass: float, length: float) -> float:
    # roots of a beam are at least ~ (π/L)² sqrt(EI/ρA) apart near the start; 1/40 of that is safe
    return 0.025 * (math.pi / length) ** 2 * (ei / mass) ** 0.5


def torsion_disk_frequencies(length: float, gj: float, rho_j: float, s: float, h: float, im: float, count: int) -> np.ndarray:
    """Exact elastic torsion frequencies of a free-free shaft with a rigid disk on [s, s+h]."""
    c = math.sqrt(gj / rho_j)

    def det(w: float) -> float:
        k = w / c
        a, b = s, length - s - h
        # θ_L = A cos kx ; θ_R = C cos k(L − x): continuity and torque balance at the disk
        rows = np.array(
            [
                [-math.cos(k * a), math.cos(k * b)],
                [-gj * k * math.sin(k * a) - w**2 * im * math.cos(k * a), -gj * k * math.sin(k * b)],
            ]
        )
        return float(np.linalg.det(rows)) / (1 + k)

    # a heavy disk nearly decouples the two spans, whose roots then come in close pairs (gap ~ 1/ω):
    # scan finely (the function is cheap) and ask only for the first few roots
    return _roots(det, 1e-6, 1e6, count, step=0.002 * math.pi * c / length, rel=2e-4)


def tip_torsion_frequencies(length: float, gj: float, rho_j: float, im: float, count: int) -> np.ndarray:
    """Exact elastic torsion frequencies of a shaft free at 0 with a rigid disk (polar Im) at its free tip."""
    c = math.sqrt(gj / rho_j)

    def f(w: float) -> float:
        k = w / c
        return (gj * k * math.sin(k * length) + w**2 * im * math.cos(k * length)) / (1 + k + w**2)

    return _roots(f, 1e-6, 1e6, count, step=0.002 * math.pi * c / length)


def spinning_cantilever_frequencies(
    length: float, ei: float, mass: float, m: float, hc: float, id_: float, ip: float, spin: float, count: int
) -> np.ndarray:
    """Exact bending frequencies of an isotropic cantilever with a spinning rigid tip disk (inertial frame).

    With z = u + i v and the tilt φ = ψ + iγ, the disk's gyroscopic coupling becomes
    Id φ'' − i Ip·spin·φ', so a whirl z = Z(x) e^{iωt} (ω > 0 forward, ω < 0 backward) sees the tip
    rotary inertia Id − Ip·spin/ω.  Returns the lowest ``count`` values of |ω| over both branches.
    """

    def det(w: float) -> float:
        # scalar arithmetic: this runs ~10⁴ times per call
        k = (mass * w**2 / ei) ** 0.25
        x = k * length
        c, s, ch, sh = math.cos(x), math.sin(x), math.cosh(x), math.sinh(x)
        z0 = (c - ch, s - sh)  # the two clamped functions and their x-derivatives at the tip
        z1 = (k * (-s - sh), k * (c - ch))
        z2 = (k**2 * (-c - ch), k**2 * (-s - sh))
        z3 = (k**3 * (s - sh), k**3 * (-c - ch))
        zc = (z0[0] + hc * z1[0], z0[1] + hc * z1[1])
        shear = [-ei * z3[j] - w**2 * m * zc[j] for j in (0, 1)]
        # moment condition multiplied by ω to clear the pole of the gyroscopic inertia
        moment = [ei * w * z2[j] - w**3 * m * hc * zc[j] - w**2 * (id_ * w - ip * spin) * z1[j] for j in (0, 1)]
        return (shear[0] * moment[1] - shear[1] * moment[0]) / (ch**2 * (1 + k**3) * (1 + abs(w) ** 3))

    wmax = 4.0 * (ei / mass) ** 0.5 * (math.pi * (count + 2) / length) ** 2
    st = 0.002 * (ei / mass) ** 0.5 / length**2
    out = []
    for sign in (1.0, -1.0):
        out.append(_roots(lambda x, sign=sign: det(sign * x), 1e-7, wmax, count, st, rel=5e-3))
    return np.sort(np.concatenate(out))[:count]
