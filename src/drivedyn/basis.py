"""Global basis functions on one shaft segment.

Every field (bending u or v, torsion θ) on every shaft segment is expanded in polynomials that
satisfy the geometric boundary conditions there: bending functions vanish with their slope at an
end held by a rigid bearing, and vanish (slope free) at a pinned one; torsion functions are free
everywhere.  Two orthonormal families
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
from functools import cached_property, lru_cache
from typing import Literal

import numpy as np
from numpy.polynomial import legendre as npleg

__all__ = ["Family", "SegmentBasis"]

Family = Literal["energy", "l2"]


def _vander(t: np.ndarray, deg: int) -> np.ndarray:
    """Legendre Vandermonde matrix P_0..P_deg at t by the three-term recurrence.

    Same values as numpy's legvander, without its per-call overhead (this is on the hot path of
    every functional row and every mode-shape evaluation).
    """
    v = np.empty((t.size, deg + 1))
    v[:, 0] = 1.0
    if deg > 0:
        v[:, 1] = t
    for k in range(2, deg + 1):
        v[:, k] = ((2 * k - 1) * t * v[:, k - 1] - (k - 1) * v[:, k - 2]) / k
    return v


def _integrated(k: int, order: int, lbnd: float) -> np.ndarray:
    """Legendre coefficients of P_k integrated ``order`` times from t = lbnd (zero values there)."""
    c = np.zeros(k + 1)
    c[k] = 1.0
    return npleg.legint(c, m=order, lbnd=lbnd)


def _pinned_template(size: int, left: str, right: str) -> tuple[list[np.ndarray], int]:
    """Columns for second-order fields with a pinned end (w = 0, w' free): (columns, number rigid).

    Every elastic column has an L2-orthonormal second derivative, as in the clamped/free cases:
    pin–free keeps the rigid rotation about the pin, (1 ± t)·√(3/8), and the second integrals of
    P_k from the pin; pin–pin subtracts the chord (1 + t)/2·w(1) (second derivative unchanged);
    pin–clamp integrates from the clamp the second derivatives orthogonal to the distance from
    the pin, ∫(1 ± s) q ds = 0: (P0 ∓ 3P1)/√8 and P_k, k ≥ 2.
    """
    norm = [np.sqrt((2 * k + 1) / 2.0) for k in range(size + 2)]
    cols: list[np.ndarray] = []
    if "free" in (left, right):
        sign = 1.0 if left == "pin" else -1.0
        cols.append(np.array([1.0, sign]) * np.sqrt(3.0 / 8.0))  # (1 ± t), L2-normalised: ∫(1 + t)² dt = 8/3
        lbnd = -1.0 if left == "pin" else 1.0
        k = 0
        while len(cols) < size:
            cols.append(_integrated(k, 2, lbnd) * norm[k])
            k += 1
        return cols, 1
    if left == right == "pin":
        for k in range(size):
            c = _integrated(k, 2, -1.0) * norm[k]
            end = npleg.legval(1.0, c)
            c[:2] -= 0.5 * end  # (1 + t)/2 in Legendre: [½, ½]
            cols.append(c)
        return cols, 0
    # one end pinned, the other clamped: integrate from the clamp
    lbnd = 1.0 if right == "clamp" else -1.0
    sign = -3.0 if right == "clamp" else 3.0
    cols.append(npleg.legint(np.array([1.0, sign]) / np.sqrt(8.0), m=2, lbnd=lbnd))
    k = 2
    while len(cols) < size:
        cols.append(_integrated(k, 2, lbnd) * norm[k])
        k += 1
    return cols, 0


@lru_cache(maxsize=256)
def _energy_template(size: int, clamp_left: bool, clamp_right: bool, order: int, pin_left: bool = False,
                     pin_right: bool = False) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Energy-orthonormal functions on t ∈ [−1, 1] and a flag per column: elastic (True) or rigid."""
    if pin_left or pin_right:
        end = lambda clamp, pin: "clamp" if clamp else "pin" if pin else "free"
        cols, rigid = _pinned_template(size, end(clamp_left, pin_left), end(clamp_right, pin_right))
        return _pack(cols, size, rigid)
    clamps = int(clamp_left) + int(clamp_right)
    cols: list[np.ndarray] = []
    if clamps == 0:
        # the rigid functions the energy does not see: P_0 … P_{order−1}, L2-normalised
        cols += [np.eye(j + 1)[j] * np.sqrt((2 * j + 1) / 2.0) for j in range(order)]
    rigid = len(cols)
    # clamped at both ends: P_k with k ≥ order, integrated order times, vanish with their first
    # order − 1 derivatives at both ends (they are orthogonal to all polynomials of degree < order)
    k = order if clamps == 2 else 0
    lbnd = 1.0 if (clamp_right and not clamp_left) else -1.0
    while len(cols) < size:
        # the order-th derivative is P_k normalised: ∫ P_k² dt = 2/(2k + 1)
        cols.append(_integrated(k, order, lbnd) * np.sqrt((2 * k + 1) / 2.0))
        k += 1
    return _pack(cols, size, rigid)


def _pack(cols: list[np.ndarray], size: int, rigid: int) -> tuple[np.ndarray, np.ndarray]:
    deg = max(len(c) for c in cols) - 1
    out = np.zeros((deg + 1, size))
    for j, c in enumerate(cols[:size]):
        out[: len(c), j] = c
    elastic = np.arange(size) >= rigid
    out.setflags(write=False)
    return out, elastic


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
        Impose the geometric conditions of a clamp at that end: the function and its first
        ``order − 1`` derivatives vanish (w = w' = 0 for Euler–Bernoulli bending; w = 0 or φ = 0
        for the first-order fields of a Timoshenko shaft).
    pin_left, pin_right:
        Impose a pin at that end: the function vanishes, its slope is free (for ``order`` 1 the
        same as a clamp).
    order:
        Order of the derivative in the strain energy: 2 for Euler–Bernoulli bending, 1 for
        torsion and for the deflection and rotation fields of a Timoshenko shaft.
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
    pin_left: bool = False
    pin_right: bool = False

    def __post_init__(self) -> None:
        # a pin on a first-order field is a clamp (the value vanishes); a clamp overrides a pin
        if self.order == 1 or self.clamp_left:
            object.__setattr__(self, "clamp_left", self.clamp_left or self.pin_left)
            object.__setattr__(self, "pin_left", False)
        if self.order == 1 or self.clamp_right:
            object.__setattr__(self, "clamp_right", self.clamp_right or self.pin_right)
            object.__setattr__(self, "pin_right", False)

    @cached_property
    def coefficients(self) -> np.ndarray:
        """Legendre-in-t coefficients of the basis functions, shape (degree + 1, size)."""
        return self._energy_coefficients() if self.family == "energy" else self._l2_coefficients()

    def _energy_coefficients(self) -> np.ndarray:
        coef, elastic = _energy_template(self.size, self.clamp_left, self.clamp_right, self.order, self.pin_left, self.pin_right)
        # template normalised for l = 2 (x = t); for length l the r-th x-derivative scales by (2/l)^r
        # and dx = (l/2)·dt, so elastic columns scale by (l/2)^(r − ½), rigid (L2) ones by (l/2)^(−½)
        half = 0.5 * self.length
        return coef * np.where(elastic, half ** (self.order - 0.5), half**-0.5)

    def _l2_coefficients(self) -> np.ndarray:
        n = self.size
        clamp = np.polynomial.Legendre([1.0])
        half = np.polynomial.Legendre([1.0, 1.0])  # (1 + t) ∝ ξ
        halfr = np.polynomial.Legendre([1.0, -1.0])  # (1 - t) ∝ l - ξ
        if self.clamp_left or self.pin_left:
            clamp = clamp * half ** (self.order if self.clamp_left else 1)
        if self.clamp_right or self.pin_right:
            clamp = clamp * halfr ** (self.order if self.clamp_right else 1)
        raw = [(clamp * np.polynomial.Legendre(np.eye(k + 1)[k])).coef for k in range(n)]
        deg = max(len(c) for c in raw) - 1
        coef = np.zeros((deg + 1, n))
        for j, c in enumerate(raw):
            coef[: len(c), j] = c
        t, w = npleg.leggauss(deg + 2)
        w = w * 0.5 * self.length
        f = np.sqrt(w)[:, None] * (_vander(t, deg) @ coef)
        _, rr = np.linalg.qr(f)
        rr = np.sign(np.diag(rr))[:, None] * rr  # positive diagonal: a deterministic basis
        tr = np.linalg.solve(rr, np.eye(n))
        g = f @ tr  # one refinement pass removes the O(cond·eps) loss of orthonormality
        chol = np.linalg.cholesky(g.T @ g)
        return coef @ tr @ np.linalg.inv(chol).T

    @property
    def _derivative_coefficients(self) -> list[np.ndarray]:
        return _derivatives(self)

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
        return _vander(t, c.shape[0] - 1) @ c

    def at(self, x: float, deriv: int = 0) -> np.ndarray:
        """Row of basis values at a single point."""
        return self.values(np.array([x]), deriv)[0]

    def gram(self, deriv: int = 0) -> np.ndarray:
        """∫ φ_i^(d) φ_j^(d) dx over the segment (cached: bases are immutable)."""
        return _gram(self, deriv)

    def constant_coefficients(self) -> np.ndarray:
        """Coefficients c with Σ c_k φ_k ≡ 1 (exact for bases that contain the constants)."""
        x, w = self.quadrature
        v = self.values(x, 0)
        c, *_ = np.linalg.lstsq(v * np.sqrt(w)[:, None], np.sqrt(w), rcond=None)
        return c

    @property
    def x1(self) -> float:
        return self.x0 + self.length


@lru_cache(maxsize=1024)
def _derivatives(basis: SegmentBasis) -> list[np.ndarray]:
    """Coefficients of the functions and their first three x-derivatives (read-only), shared by
    equal bases: a study assembles the same segments several times (nominal point, derivative)."""
    c = basis.coefficients
    out = [c]
    for d in range(1, 4):
        cd = npleg.legder(c, d) if c.shape[0] > d else np.zeros((1, basis.size))
        out.append(cd * (2.0 / basis.length) ** d)
    for a in out:
        a.setflags(write=False)
    return out


@lru_cache(maxsize=1024)
def _gram(basis: SegmentBasis, deriv: int) -> np.ndarray:
    x, w = basis.quadrature
    v = basis.values(x, deriv)
    g = (v * w[:, None]).T @ v
    g.setflags(write=False)
    return g
