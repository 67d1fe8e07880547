"""A flexible gear body: an annular Kirchhoff plate clamped to the shaft at its bore, free at its rim.

The dissertation's §5.2.2 names the model: a thin gear (or pulley) deforms as an annular plate in
bending, its inner edge clamped on the shaft and its outer edge free except for the mesh or belt.
Transverse deflection w(r, φ) of the plate's mid-surface; for n nodal diameters

    w = f(r)·cos nφ   or   f(r)·sin nφ,

strain energy  U = D/2 ∫∫ {(∇²w)² − 2(1 − ν)[w_rr (w_r/r + w_φφ/r²) − (∂(w_φ/r)/∂r)²]} r dr dφ,
kinetic energy T = ρh/2 ∫∫ ẇ² r dr dφ,  D = E h³ / (12 (1 − ν²)).

Two independent solutions of the clamped-inner / free-outer problem live here:

* :func:`exact_frequency_parameters`: roots of the 4 × 4 Bessel determinant of
  f = A Jn(kr) + B Yn(kr) + C In(kr) + D Kn(kr), with w = w' = 0 at r = a and zero radial moment
  M_r and Kirchhoff shear V_r at r = b;
* :func:`radial_matrices` / :func:`ritz_frequency_parameters`: Rayleigh–Ritz on the radial
  polynomials of :mod:`drivedyn.basis` that are clamped at r = a (the drive couples these
  coordinates to the shaft, :mod:`drivedyn.assemble`).

Frequencies are given as the parameter λ² = ω b² √(ρh/D) (Leissa's), depending only on the radius
ratio a/b, ν and n.  Kirchhoff theory: no shear deformation or rotary inertia of the plate (thin
plates, h ≪ b − a); no in-plane (membrane) stress from spin, whose relative stiffening is of order
ρΩ²b⁴/(E h²) (see :meth:`AnnularPlate.spin_stiffening`).
"""

from __future__ import annotations

import math

import numpy as np

from .basis import SegmentBasis
from .errors import InputError
from .model import AnnularPlate

__all__ = ["AnnularPlate", "exact_frequency_parameters", "radial_matrices", "ritz_frequency_parameters"]


# --------------------------------------------------------------------------------------------
# exact: the Bessel determinant
# --------------------------------------------------------------------------------------------
def _edge_matrix(k: float, a: float, n: int, nu: float) -> np.ndarray:
    """Rows w(a), w'(a), M_r(b)/D, V_r(b)/D (b = 1) of the four Bessel solutions at wave number k.

    Columns J, Y, I, K; the I column is scaled by e^(−k) and the K column by e^(ka) (a positive
    factor per column keeps the roots and their signs and avoids overflow).
    """
    from scipy import special  # here, not at module level: scipy.special costs every command ~0.1 s to import

    b = 1.0
    funcs = (special.jvp, special.yvp, special.ivp, special.kvp)
    lap_sign = (-1.0, -1.0, 1.0, 1.0)  # ∇² Zn(kr) cos nφ = ∓k² Zn(kr) cos nφ
    scale = (1.0, 1.0, math.exp(-k * b), math.exp(k * a))
    rows = np.empty((4, 4))
    for j, (f, s, c) in enumerate(zip(funcs, lap_sign, scale, strict=True)):
        wa, dwa = f(n, k * a, 0), k * f(n, k * a, 1)
        w, dw, d2w = f(n, k * b, 0), k * f(n, k * b, 1), k**2 * f(n, k * b, 2)
        dlap = s * k**3 * f(n, k * b, 1)  # d/dr ∇²
        moment = d2w + nu * (dw / b - n**2 * w / b**2)
        shear = dlap - (1 - nu) * n**2 / b**2 * (dw - w / b)
        rows[:, j] = c * np.array([wa, dwa, moment, shear])
    return rows


def exact_frequency_parameters(ratio: float, nodal_diameters: int, count: int, poisson_ratio: float = 0.3) -> np.ndarray:
    """First ``count`` frequency parameters λ² = ω b² √(ρh/D) of the annular plate clamped at
    r = a = ratio·b and free at r = b, with ``nodal_diameters`` n: roots k of det = 0, λ² = (kb)².

    The roots are bracketed by a scan in k (step 0.01, then refined by Brent's method to 1e-14).
    """
    from scipy import optimize  # only the exact plate reference needs it (~0.3 s to import)

    a, n, nu = float(ratio), int(nodal_diameters), float(poisson_ratio)
    if not 0.0 < a < 1.0:
        raise InputError("ratio", ratio, "within (0, 1)")

    def det(k: float) -> float:
        m = _edge_matrix(k, a, n, nu)
        return float(np.linalg.det(m / np.abs(m).max(axis=0)))

    roots: list[float] = []
    k, step = 0.05, 0.01
    f0 = det(k)
    while len(roots) < count:
        if k > 700:  # e^(k) overflows beyond
            raise InputError("count", count, "small enough that the roots stay below k·b = 700")
        k1 = k + step
        f1 = det(k1)
        if f0 == 0.0:
            roots.append(k)
        elif f0 * f1 < 0:
            roots.append(optimize.brentq(det, k, k1, xtol=1e-15, rtol=4 * np.finfo(float).eps))
        k, f0 = k1, f1
    return np.array(roots) ** 2


# --------------------------------------------------------------------------------------------
# Rayleigh–Ritz on clamped radial polynomials
# --------------------------------------------------------------------------------------------
def radial_basis(inner: float, outer: float, size: int) -> SegmentBasis:
    """Radial functions f(r) on [inner, outer] with f = f' = 0 at the clamped bore."""
    return SegmentBasis(inner, outer - inner, size, clamp_left=True, order=2)


def radial_quadrature(basis: SegmentBasis) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre points and weights on the plate's radial span.

    The integrands hold 1/r and 1/r² (analytic on [a, b], a > 0, but not polynomials), so the rule
    has 24 points more than the polynomial products alone would need.
    """
    deg = basis.coefficients.shape[0]
    t, w = np.polynomial.legendre.leggauss(2 * deg + 24)
    r = basis.x0 + 0.5 * basis.length * (t + 1.0)
    return r, 0.5 * basis.length * w


def radial_matrices(inner: float, outer: float, nodal_diameters: int, size: int, poisson_ratio: float,
                    flexural_rigidity: float = 1.0, mass_per_area: float = 1.0) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(M, K) of one nodal-diameter family f(r)·cos nφ (or sin nφ) in the radial basis, the angular
    integral included (∫cos² nφ dφ = π, 2π for n = 0)."""
    n, nu = nodal_diameters, poisson_ratio
    basis = radial_basis(inner, outer, size)
    r, w = radial_quadrature(basis)
    f, df, d2f = (basis.values(r, d) for d in range(3))
    ri = (1.0 / r)[:, None]
    lap = d2f + df * ri - n**2 * f * ri**2
    p = df * ri - n**2 * f * ri**2
    q = df * ri - f * ri**2
    wr = (w * r)[:, None]
    k = lap.T @ (wr * lap) - (1 - nu) * (d2f.T @ (wr * p) + p.T @ (wr * d2f)) + 2 * (1 - nu) * n**2 * (q.T @ (wr * q))
    m = f.T @ (wr * f)
    c = 2 * math.pi if n == 0 else math.pi
    return c * mass_per_area * m, c * flexural_rigidity * 0.5 * (k + k.T)


def ritz_frequency_parameters(ratio: float, nodal_diameters: int, size: int, poisson_ratio: float = 0.3) -> np.ndarray:
    """Rayleigh–Ritz frequency parameters λ² (b = 1, D = ρh = 1, so λ² = ω), ascending."""
    from scipy.linalg import eigh

    m, k = radial_matrices(ratio, 1.0, nodal_diameters, size, poisson_ratio)
    return np.sqrt(eigh(k, m, eigvals_only=True))


# --------------------------------------------------------------------------------------------
# the plate in a drive: coordinates, kinetic and strain energy, the displacement at the mesh
# --------------------------------------------------------------------------------------------
#: trigonometric factor of a nodal-diameter family and its φ-derivative
_TRIG = {"cos": (np.cos, lambda n, p: -n * np.sin(n * p)), "sin": (np.sin, lambda n, p: n * np.cos(n * p))}


class PlateCoordinates:
    """The coordinates of one plate in a drive (dimensionless radii, in units of the reference length).

    Fixed-frame angle φ in the y–z plane, from y towards z (the sense of positive spin); the elastic
    deflection w(r, φ) = Σ f_k(r)·(a_nk cos nφ + b_nk sin nφ), n = 0 … nodal_diameters, is relative
    to the hub's rigid motion X = −r(cos φ·ψ + sin φ·γ) (the disk plane normal to the tilted shaft;
    ψ = u', γ = v' at the disk) plus the hub's axial displacement a where the shaft has an axial
    field.  Families n = 1 couple to the tilts by inertia, n = 0 to the axial motion, all families
    to a helical mesh through the axial displacement at the contact point.
    """

    def __init__(self, plate: AnnularPlate, shaft: int, length: float, start: int):
        self.plate, self.shaft = plate, shaft
        self.inner, self.outer = plate.inner_radius / length, plate.outer_radius / length
        self.basis = radial_basis(self.inner, self.outer, plate.radial_size)
        self.slices: dict[tuple[int, str], slice] = {}
        n = start
        for nd in range(plate.nodal_diameters + 1):
            for trig in ("cos",) if nd == 0 else ("cos", "sin"):
                self.slices[nd, trig] = slice(n, n + plate.radial_size)
                n += plate.radial_size
        self.stop = n

    def rows(self, size: int, r, phi, deriv_r: int = 0, deriv_phi: int = 0) -> np.ndarray:
        """Rows (points × size) of ∂^deriv_r/∂r ∂^deriv_phi/∂φ w at points (r, φ) (deriv_phi 0 or 1)."""
        r, phi = np.broadcast_arrays(np.atleast_1d(np.asarray(r, float)), np.atleast_1d(np.asarray(phi, float)))
        f = self.basis.values(r, deriv_r)
        out = np.zeros((r.size, size))
        for (nd, trig), sl in self.slices.items():
            value, dphi = _TRIG[trig]
            ang = value(nd * phi) if deriv_phi == 0 else dphi(nd, phi)
            out[:, sl] = f * ang[:, None]
        return out

    def rim_rows(self, size: int, radius: float, phi: float) -> np.ndarray:
        """Row of the axial displacement of a point at ``radius`` (the mesh's), angle φ: on the plate,
        or beyond its rim on a tooth carried rigidly by the rim's normal (w(b) + (R − b)·∂w/∂r(b))."""
        if radius <= self.outer:
            return self.rows(size, radius, phi)[0]
        return self.rows(size, self.outer, phi)[0] + (radius - self.outer) * self.rows(size, self.outer, phi, 1)[0]

    def quadrature(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points (r, φ) and area weights r·dr·dφ, exact for the kinetic energy's products."""
        r, wr = radial_quadrature(self.basis)
        nphi = 2 * self.plate.nodal_diameters + 4  # uniform rule: exact for trigonometric degree < nphi
        phi = 2 * np.pi * np.arange(nphi) / nphi
        rr, pp = np.meshgrid(r, phi, indexing="ij")
        w = (wr * r)[:, None] * np.full(nphi, 2 * np.pi / nphi)[None, :]
        return rr.ravel(), pp.ravel(), w.ravel()

    def stiffness(self, size: int, rigidity: float) -> np.ndarray:
        """Strain energy matrix of the plate (dimensionless flexural rigidity), zero elsewhere."""
        k = np.zeros((size, size))
        for (nd, _), sl in self.slices.items():
            k[sl, sl] = radial_matrices(self.inner, self.outer, nd, self.plate.radial_size, self.plate.poisson_ratio, rigidity)[1]
        return k

    def kinetic_rows(self, size: int, psi: np.ndarray, gamma: np.ndarray, axial: np.ndarray | None = None) -> tuple[np.ndarray, ...]:
        """(weights, total, total_φ, rigid, rigid_φ) rows at the quadrature points: the transverse
        displacement X + w and the hub's rigid part X = a − r(cos φ·ψ + sin φ·γ) alone (a: the hub's
        axial displacement, where the shaft has an axial field), and their φ-derivatives."""
        r, phi, w = self.quadrature()
        rigid = -(r * np.cos(phi))[:, None] * psi[None, :] - (r * np.sin(phi))[:, None] * gamma[None, :]
        if axial is not None:
            rigid = rigid + axial[None, :]
        rigid_phi = (r * np.sin(phi))[:, None] * psi[None, :] - (r * np.cos(phi))[:, None] * gamma[None, :]
        return w, rigid + self.rows(size, r, phi), rigid_phi + self.rows(size, r, phi, 0, 1), rigid, rigid_phi


def contact_angles(line_angle_deg: float) -> tuple[float, float]:
    """Fixed-frame angles φ of the contact points on the two disks of a coupling whose line of action
    is n = (sin α, cos α): disk 1 touches at −m, disk 2 at +m, m = (cos α, −sin α) (the places where
    the rigid tilts move them axially by R1·tilt_n1 and −R2·tilt_n2, as the mesh's deflection has it)."""
    a = math.radians(line_angle_deg)
    return math.atan2(math.sin(a), -math.cos(a)), math.atan2(-math.sin(a), math.cos(a))
