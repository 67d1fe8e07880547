"""Global basis functions on one shaft segment.

Every field (bending u or v, torsion θ) on every shaft segment is expanded in polynomials that
satisfy the geometric boundary conditions there: bending functions vanish with their slope at an
end held by a rigid bearing; torsion functions are free everywhere.  Two orthonormal families
span the same space (so they converge identically in exact arithmetic):

``energy`` (default)
    Integrated Legendre polynomials: the r-th derivative (r = 2 for bending, 1 for torsion) of
    each function is an orthonormal Legendre polynomial, plus the rigid functions (1, x) the
    boundary conditions allow, which are L2-normalised.  The stiffness Gram matrix is the
    identity, so the eigenproblem stays well conditioned at any size.
``l2``
    Orthonormal in L2 on the segment (the dissertation's choice): clamped Legendre polynomials
    ξ²P_k orthonormalised by a QR factorisation of their Gauss–Legendre samples.  Its stiffness
    Gram grows like N⁸, which limits the attainable accuracy to about 1e-9 for N ≈ 25.

Functions are stored as Legendre coefficients in the local variable t = 2(x − x0)/l − 1, so
values and derivatives at any points are one Vandermonde product.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.polynomial import legendre as npleg

__all__ = ["SegmentBasis", "Family"]

Family = Literal["energy", "l2"]


def _integrated(k: int, order: int, lbnd: float) -> np.ndarray:
    """Legendre coefficients of P_k integrated ``order`` times from t = lbnd (zero values there)."""
    c = np.zeros(k + 1)
    c[k] = 1.0
    return npleg.legint(c, m=order, lbnd=lbnd)


@dataclass(frozen=True)
class SegmentBasis:
    """Orthonormal polynomial basis on a segment ``[x0, x0 + length]``.

    Parameters
    ----------
    x0, length:
        Segment start and length (dimensionless, in units of the reference length).
    size:
        Number of basis functions.
    clamp_left, clamp_right:
        Impose ``w = w' = 0`` at that end (rigid bearing; bending fields only).
    order:
        Order of the derivative in the strain energy: 2 for bending, 1 for torsion.
    family:
        ``"energy"`` or ``"l2"`` (see the module docstring).
    """

    x0: float
    length: float
    size: int
    clamp_left: bool = False
    clamp_right: bool = False
    order: int = 2
    family: Family = "energy"

    @cached_property
    def coefficients(self) -> np.ndarray:
        """Legendre-in-t coefficients of the basis functions, shape (degree + 1, size)."""
        return self._energy_coefficients() if self.family == "energy" else self._l2_coefficients()

    def _energy_coefficients(self) -> np.ndarray:
        n, r, ell = self.size, self.order, self.length
        clamps = int(self.clamp_left) + int(self.clamp_right)
        cols: list[np.ndarray] = []
        if r == 2 and clamps == 0:
            cols += [np.array([1.0 / np.sqrt(ell)]), np.array([0.0, np.sqrt(3.0 / ell)])]
        elif r == 1:
            cols.append(np.array([1.0 / np.sqrt(ell)]))
        k = 2 if clamps == 2 else 0  # clamped–clamped: P_k with k ≥ 2 integrate to zero at both ends
        lbnd = 1.0 if (self.clamp_right and not self.clamp_left) else -1.0
        while len(cols) < n:
            c = _integrated(k, r, lbnd)
            # normalise ∫ (d^r f/dx^r)² dx = 1 with d/dx = (2/l) d/dt and ∫P_k² dx = l/(2k+1)
            c *= 1.0 / np.sqrt((2.0 / ell) ** (2 * r) * ell / (2 * k + 1))
            cols.append(c)
            k += 1
        deg = max(len(c) for c in cols) - 1
        out = np.zeros((deg + 1, n))
        for j, c in enumerate(cols[:n]):
            out[: len(c), j] = c
        return out

    def _l2_coefficients(self) -> np.ndarray:
        n = self.size
        clamp = np.polynomial.Legendre([1.0])
        half = np.polynomial.Legendre([1.0, 1.0])  # (1 + t) ∝ ξ
        halfr = np.polynomial.Legendre([1.0, -1.0])  # (1 - t) ∝ l - ξ
        if self.order == 2 and self.clamp_left:
            clamp = clamp * half * half
        if self.order == 2 and self.clamp_right:
            clamp = clamp * halfr * halfr
        raw = [(clamp * np.polynomial.Legendre(np.eye(k + 1)[k])).coef for k in range(n)]
        deg = max(len(c) for c in raw) - 1
        coef = np.zeros((deg + 1, n))
        for j, c in enumerate(raw):
            coef[: len(c), j] = c
        t, w = npleg.leggauss(deg + 2)
        w = w * 0.5 * self.length
        f = np.sqrt(w)[:, None] * (npleg.legvander(t, deg) @ coef)
        _, rr = np.linalg.qr(f)
        rr = np.sign(np.diag(rr))[:, None] * rr  # positive diagonal: a deterministic basis
        tr = np.linalg.solve(rr, np.eye(n))
        g = f @ tr  # one refinement pass removes the O(cond·eps) loss of orthonormality
        chol = np.linalg.cholesky(g.T @ g)
        return coef @ tr @ np.linalg.inv(chol).T

    @cached_property
    def _derivative_coefficients(self) -> list[np.ndarray]:
        c = self.coefficients
        out = [c]
        for d in range(1, 4):
            cd = npleg.legder(c, d) if c.shape[0] > d else np.zeros((1, self.size))
            out.append(cd * (2.0 / self.length) ** d)
        return out

    @cached_property
    def quadrature(self) -> tuple[np.ndarray, np.ndarray]:
        """Gauss–Legendre nodes and weights exact for products of two basis functions."""
        ng = self.coefficients.shape[0] + 1
        t, w = npleg.leggauss(ng)
        x = self.x0 + 0.5 * self.length * (t + 1.0)
        return x, 0.5 * self.length * w

    def values(self, x, deriv: int = 0) -> np.ndarray:
        """Basis functions (or their ``deriv``-th x-derivative) at points x: shape (len(x), size)."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        t = 2.0 * (x - self.x0) / self.length - 1.0
        c = self._derivative_coefficients[deriv]
        return npleg.legvander(t, c.shape[0] - 1) @ c

    def at(self, x: float, deriv: int = 0) -> np.ndarray:
        """Row of basis values at a single point."""
        return self.values(np.array([x]), deriv)[0]

    def gram(self, deriv: int = 0) -> np.ndarray:
        """∫ φ_i^(d) φ_j^(d) dx over the segment."""
        x, w = self.quadrature
        v = self.values(x, deriv)
        return (v * w[:, None]).T @ v

    def constant_coefficients(self) -> np.ndarray:
        """Coefficients c with Σ c_k φ_k ≡ 1 (exact for bases that contain the constants)."""
        x, w = self.quadrature
        v = self.values(x, 0)
        c, *_ = np.linalg.lstsq(v * np.sqrt(w)[:, None], np.sqrt(w), rcond=None)
        return c

    @property
    def x1(self) -> float:
        return self.x0 + self.length
