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
from dataclasses import dataclass

import numpy as np
from scipy import optimize, special

from .basis import SegmentBasis
from .errors import InputError, require_positive, require_range

__all__ = ["AnnularPlate", "exact_frequency_parameters", "radial_matrices", "ritz_frequency_parameters"]


@dataclass(frozen=True)
class AnnularPlate:
    """Geometry and material of an annular plate (a gear body): SI units.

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
    radial_size: int = 10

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

    def frequency_hz(self, parameter) -> np.ndarray:
        """λ² = ω b² √(ρh/D) → Hz."""
        b = self.outer_radius
        return np.asarray(parameter) / b**2 * math.sqrt(self.flexural_rigidity / self.mass_per_area) / (2 * math.pi)

    def exact_frequencies_hz(self, nodal_diameters: int, count: int) -> np.ndarray:
        """The first ``count`` clamped-free frequencies with ``nodal_diameters``, Hz (Bessel solution)."""
        return self.frequency_hz(exact_frequency_parameters(self.ratio, nodal_diameters, count, self.poisson_ratio))

    def spin_stiffening(self, rad_per_s: float) -> float:
        """ρΩ²b⁴/(E h²): the order of the neglected centrifugal (membrane) stiffening relative to bending."""
        return self.density * rad_per_s**2 * self.outer_radius**4 / (self.youngs_modulus * self.thickness**2)


# --------------------------------------------------------------------------------------------
# exact: the Bessel determinant
# --------------------------------------------------------------------------------------------
def _edge_matrix(k: float, a: float, n: int, nu: float) -> np.ndarray:
    """Rows w(a), w'(a), M_r(b)/D, V_r(b)/D (b = 1) of the four Bessel solutions at wave number k.

    Columns J, Y, I, K; the I column is scaled by e^(−k) and the K column by e^(ka) (a positive
    factor per column keeps the roots and their signs and avoids overflow).
    """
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
