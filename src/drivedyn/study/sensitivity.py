"""Eigenvalue sensitivities ∂ω/∂p for any named parameter, analytic from the eigenvectors.

Symmetric (non-spinning) drive, mass-normalised modes φ of the reduced problem:

    ∂(ω²)/∂p = φᵀ (∂K/∂p − ω² ∂M/∂p) φ.

Spinning drive in first-order form A ẋ + B x = 0 (A = diag(K − Ω²Kc, M), B = [[0, −K + Ω²Kc],
[K − Ω²Kc, ΩG]], as :func:`drivedyn.solve.gyroscopic_eig`), right eigenvectors v and left
eigenvectors u = w A⁻¹ from its W V = I (so u A v = 1):

    ∂λ/∂p = −u (∂B/∂p + λ ∂A/∂p) v,   ∂ω/∂p = Im ∂λ/∂p,  ∂σ/∂p = Re ∂λ/∂p.

Matrix derivatives: for a parameter that enters linearly (:func:`drivedyn.study.batch.is_linear`)
they are exact (a difference of two assemblies of an affine dependence); the nominal elastic
basis is M-orthogonal to the rigid-body mode, so ∂T/∂p contributes nothing.  Any other parameter
(a length, a station, a diameter) moves the basis functions and the matching conditions: the
reduced matrices are then differentiated on a smooth family of reduced bases T(p) = Π(p)·T0 (Π
the projector onto the constraint null space, M(p)-orthogonal to the rigid modes) by a
fourth-order central difference of the *matrices*, never of eigenvalues.

Chapter 2's conjecture made exact: the mesh stiffness enters only through ½ km δ², so for
mass-normalised modes ∂(ω²)/∂km = δ² = 2·(modal mesh energy)/km (dimensionless km); the slope of
ω(km) is E_mesh/(km·ω), which peaks where the mesh energy *divided by ω* peaks, not exactly at the
peak of the mesh energy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..assemble import Discretization, assemble
from ..errors import InputError
from ..scales import Scales
from ..solve import gyroscopic_eig, reduce, split_pairs
from .batch import SystemSpec, _probe, is_linear

__all__ = ["Sensitivities", "frequency_sensitivities"]


@dataclass
class Sensitivities:
    """Derivatives of the chosen modes' eigenvalues with respect to named parameters.

    ``modes`` are 1-based mode numbers (the rigid-body mode is mode 1).  Derivatives are per unit
    of the parameter as named (SI for preset symbols, dimensionless for K1…K8).
    """

    parameters: tuple[str, ...]
    values: dict[str, float]
    modes: np.ndarray
    eigenvalues: np.ndarray  # λ = σ + iω, dimensionless
    frequencies_hz: np.ndarray
    d_eigenvalue: dict[str, np.ndarray]  # ∂λ/∂p
    d_frequency_hz: dict[str, np.ndarray]
    energies: dict[str, np.ndarray]  # modal strain energy per category (normalisation of Drive.modes)
    degenerate: np.ndarray  # bool per mode: a repeated eigenvalue (branch derivatives, sorted)
    method: dict[str, str] = field(default_factory=dict)  # "linear" or "central-difference" per parameter

    @property
    def frequencies_dimensionless(self) -> np.ndarray:
        return np.abs(self.eigenvalues.imag)

    def d_frequency_dimensionless(self, name: str) -> np.ndarray:
        """∂ω/∂p (dimensionless ω)."""
        return self.d_eigenvalue[name].imag  # modes are reported with Im λ ≥ 0

    def d_growth_rate_dimensionless(self, name: str) -> np.ndarray:
        return self.d_eigenvalue[name].real

    def d_omega_squared(self, name: str) -> np.ndarray:
        """∂(ω²)/∂p = 2ω ∂ω/∂p."""
        return 2 * self.frequencies_dimensionless * self.d_frequency_dimensionless(name)

    def elasticity(self, name: str) -> np.ndarray:
        """(p/ω)·∂ω/∂p: the relative change of frequency per relative change of parameter."""
        w = self.frequencies_dimensionless
        return self.values[name] * self.d_frequency_dimensionless(name) / np.where(w > 0, w, np.nan)

    def to_dict(self) -> dict:
        return {
            "parameters": {p: self.values[p] for p in self.parameters},
            "modes": [
                {
                    "mode": int(m),
                    "frequency_dimensionless": float(self.frequencies_dimensionless[k]),
                    "frequency_hz": float(self.frequencies_hz[k]),
                    "degenerate": bool(self.degenerate[k]),
                    "d_frequency_dimensionless": {p: float(self.d_frequency_dimensionless(p)[k]) for p in self.parameters},
                    "d_frequency_hz": {p: float(self.d_frequency_hz[p][k]) for p in self.parameters},
                    "elasticity": {p: float(self.elasticity(p)[k]) for p in self.parameters},
                }
                for k, m in enumerate(self.modes)
            ],
        }


def _matrices(spec: SystemSpec, values: dict[str, float]):
    system = spec.build(values)
    mats = assemble(Discretization(system, spec.basis), spec.formulation, spec.disk_lever)
    return system, mats


def _projected(spec: SystemSpec, values: dict[str, float], T0: np.ndarray) -> tuple[np.ndarray, ...]:
    """Reduced (M, K, G, Kc, C) at a perturbed point on the smooth basis T(p) = Π(p) T0."""
    _, mats = _matrices(spec, values)
    red = reduce(mats)
    A = np.vstack([mats.constraints, red.rigid.T @ mats.M]) if red.rigid.size else mats.constraints
    if A.size:
        # projector onto {q : C q = 0, Rᵀ M q = 0}: smooth in p, equal to T0 T0ᵀ at p0
        T = T0 - A.T @ np.linalg.solve(A @ A.T, A @ T0)
    else:
        T = T0
    return tuple(T.T @ X @ T for X in (mats.M, mats.K, mats.G, mats.Kc, _damping(mats)))


def _damping(mats) -> np.ndarray:
    return np.zeros_like(mats.M) if mats.C is None else mats.C


def _derivatives(spec: SystemSpec, name: str, T0: np.ndarray, step: float) -> tuple[tuple[np.ndarray, ...], str]:
    """∂(M, K, G, Kc, C)/∂p on the reduced coordinates of the nominal drive."""
    p0 = spec.nominal(name)
    if is_linear(spec, name):
        _, (lo, mid, hi) = _probe(spec, name)
        a, b = (lo, hi) if p0 != 0.0 else (mid, hi)
        ma, mb = (_matrices(spec, {name: v})[1] for v in (a, b))
        pairs = ((ma.M, mb.M), (ma.K, mb.K), (ma.G, mb.G), (ma.Kc, mb.Kc), (_damping(ma), _damping(mb)))
        return tuple(T0.T @ ((xb - xa) / (b - a)) @ T0 for xa, xb in pairs), "linear"
    h = step * (abs(p0) if p0 != 0.0 else 1.0)
    at = {k: _projected(spec, {name: p0 + k * h}, T0) for k in (-2, -1, 1, 2)}
    d = tuple((8 * (at[1][i] - at[-1][i]) - (at[2][i] - at[-2][i])) / (12 * h) for i in range(5))
    return d, "central-difference"


def _time_scale_derivative(spec: SystemSpec, name: str, step: float) -> float:
    p0 = spec.nominal(name)
    h = step * (abs(p0) if p0 != 0.0 else 1.0)
    t = {k: Scales.of(spec.build({name: p0 + k * h})).time for k in (-2, -1, 1, 2)}
    return (8 * (t[1] - t[-1]) - (t[2] - t[-2])) / (12 * h)


def _groups(w: np.ndarray, rtol: float) -> list[np.ndarray]:
    """Runs of (numerically) equal frequencies."""
    out, start = [], 0
    for k in range(1, w.size + 1):
        if k == w.size or abs(w[k] - w[k - 1]) > rtol * max(abs(w[k - 1]), 1e-300):
            out.append(np.arange(start, k))
            start = k
    return out


def frequency_sensitivities(
    spec: SystemSpec,
    parameters: Sequence[str],
    modes: Sequence[int] | None = None,
    count: int = 30,
    speed: float = 0.0,
    step: float = 1e-3,
    degenerate_rtol: float = 1e-8,
) -> Sensitivities:
    """∂λ/∂p of the lowest ``count`` modes (or of the 1-based ``modes``) at speed Ω.

    For a repeated frequency of a non-spinning drive the derivatives of the split branches are
    the eigenvalues of φ_gᵀ(∂K − ω²∂M)φ_g over the group, reported in ascending order and flagged
    in ``degenerate``.  Rigid-body modes have zero derivatives.
    """
    params = tuple(parameters)
    if not params:
        raise InputError("parameters", [], "at least one parameter name")
    drive = spec.drive()
    r = drive.red.rigid_count
    wanted = np.arange(1, count + 1) if modes is None else np.asarray(list(modes), dtype=int)
    if wanted.size == 0 or wanted.min() < 1:
        raise InputError("modes", list(wanted), "1-based mode numbers")
    total = int(wanted.max())
    # one mode beyond those asked, so that a repeated frequency at the end is seen as such
    md = drive.modes(min(max(total, count) + 1, drive.dof + r), speed)
    T0 = drive.red.T
    derivs = {}
    methods = {}
    for p in params:
        derivs[p], methods[p] = _derivatives(spec, p, T0, step)
    lam_all = md.eigenvalues
    n_el = md.count - r
    dlam = {p: np.zeros(md.count, dtype=complex) for p in params}
    degenerate = np.zeros(md.count, dtype=bool)
    # spin or bearing dampers: first-order form (∂λ from the left and right eigenvectors)
    first_order = (drive.spinning and speed > 0) or drive.damped
    if not first_order:
        X = T0.T @ md.shapes[:, r:].real  # reduced, mass-normalised (T0 has orthonormal columns)
        w2 = np.abs(lam_all[r:].imag) ** 2
        for g in _groups(np.sqrt(w2), degenerate_rtol):
            Xg = X[:, g]
            for p in params:
                dM, dK = derivs[p][0], derivs[p][1]
                S = Xg.T @ (dK - w2[g[0]] * dM) @ Xg
                d2 = np.array([S[0, 0]]) if g.size == 1 else np.linalg.eigvalsh(0.5 * (S + S.T))
                w = np.sqrt(w2[g])
                dlam[p][r + g] = 1j * d2 / (2 * np.where(w > 0, w, np.nan))
            degenerate[r + g] = g.size > 1
    else:
        m = drive.dof
        # with the bearings by coefficients and the internal-damping circulation at this speed (their
        # tables are fixed: a parameter of the drive moves the rest, not them)
        Kw = drive.stiffness_at(speed)
        lam, V, W = gyroscopic_eig(drive.M, drive.damping_at(speed), Kw)
        keep = split_pairs(lam)[:n_el]
        A = np.zeros((2 * m, 2 * m))
        A[:m, :m], A[m:, m:] = Kw, drive.M
        U = np.linalg.solve(A.T, W[keep].T).T  # rows u_k = w_k A⁻¹
        Vk = V[:, keep]
        for p in params:
            dM, dK, dG, dKc, dC = derivs[p]
            dKw = dK - speed**2 * dKc
            dA = np.zeros_like(A)
            dA[:m, :m], dA[m:, m:] = dKw, dM
            dB = np.zeros_like(A)
            dB[:m, m:], dB[m:, :m], dB[m:, m:] = -dKw, dKw, speed * dG + dC
            dlam[p][r:] = -np.einsum("ki,ij,jk->k", U, dB, Vk) - lam[keep] * np.einsum("ki,ij,jk->k", U, dA, Vk)
        wv = np.abs(lam[keep].imag)
        for g in _groups(wv, degenerate_rtol):
            degenerate[r + g] = g.size > 1
    # physical frequency: f = ω / (2π t_s(p)), and the time scale may depend on p (L1, E1, ρ, …)
    ts = drive.scales.time
    w = md.frequencies_dimensionless
    dfhz = {}
    for p in params:
        dt = _time_scale_derivative(spec, p, step) if not is_linear(spec, p) else 0.0
        dw = dlam[p].imag
        dfhz[p] = (dw / ts - w * dt / ts**2) / (2 * math.pi)
    sel = wanted - 1
    return Sensitivities(
        params,
        {p: spec.nominal(p) for p in params},
        wanted,
        lam_all[sel],
        md.frequencies_hz[sel],
        {p: v[sel] for p, v in dlam.items()},
        {p: v[sel] for p, v in dfhz.items()},
        {c: v[sel] for c, v in md.energies.items()},
        degenerate[sel],
        methods,
    )
