"""Fast parametric studies: matrices split by parameter, batched eigen-solves over many points.

Most design parameters enter the energies linearly without moving anything: mesh and belt
stiffnesses, shaft rigidities (K1, K2, K6, K7, K8), disk masses and inertias, ρA and ρJ.  For
such a parameter the assembled matrices are affine in it,

    M(p) = M0 + Σ (p_i − p0_i)·M_i,   K(p) = K0 + Σ (p_i − p0_i)·K_i   (and G, Kc alike),

so the basis integrals and the constraint elimination are done once per geometry and a point
costs one linear combination plus one eigen-solve.  The split is *derived from*
:func:`drivedyn.assemble.assemble` (by assembling at p0 ± Δ), never re-implemented, and a
parameter is classified as linear only when the parts it changes are proven affine in it
(:func:`is_linear`).  Parameters that change the geometry or the reference scales (lengths,
disk positions, diameters, E1, ρ) fall back to a full rebuild per distinct value.

The rigid-body rotation stays rigid at every point (it only depends on the gear radii), but the
nominal elastic basis T0 is M-orthogonal to it only at p0; at other points the rigid coordinate
is condensed out exactly (a Schur complement of the mass matrix), which gives the same
eigenvalues as a fresh :class:`~drivedyn.analysis.Drive` at that point.

The pseudo-parameter ``speed`` (the dimensionless speed Ω of shaft 1) may be swept like any
other: Ω·G and Ω²·Kc are added per point.

Non-spinning blocks that the parameters move are solved on a Ritz subspace of the nominal point
(its lowest modes, the static responses to the parameters' matrix terms and a few Krylov levels
of those; :meth:`ParametricModel._ritz_basis`): one small dense eigen-solve per point instead of
one of the block's size.  Nothing is assumed of the subspace: every Ritz pair's relative residual
on the block's full matrices and Sylvester's inertia of K − σM (that no eigenvalue below the
highest Ritz value was missed) are checked per point, and a point that fails either is solved in
full.  Blocks that no parameter moves are solved once.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from .._lazy import LazyModule
from ..analysis import Drive, EigenvalueView
from ..assemble import BasisSizes, Discretization, Matrices, assemble
from ..errors import InputError
from ..guards import check_speeds
from ..model import DriveSystem
from ..presets import GROUPS, PRESETS, get_preset
from ..scales import Scales, dimensionless_groups
from ..solve import (
    canonical_degenerate,
    eigh_pencil,
    first_order_eig,
    first_order_eigenvalues,
    normalise_modes,
    null_space,
    reduced_parts,
    split_pairs,
    symmetric_modes,
)
from ..whirl import orbit_momenta
from . import secular
from .tracking import compress_rows, signature_matrix, unit_columns

sla = LazyModule("scipy.linalg")  # the fast path (rank-one blocks, fixed blocks) runs without it

__all__ = [
    "SPEED",
    "BatchResult",
    "ParametricModel",
    "SystemSpec",
    "blas_threads",
    "is_linear",
    "parametric_model",
    "solve_points",
]

#: name of the pseudo-parameter "dimensionless speed Ω of shaft 1"
SPEED = "speed"

# Fields of the parts that only scale an energy or inertia term (the matrices are linear in each);
# every other field (lengths, stations, radii, angles, flags) is geometry.
COEFFICIENT_FIELDS = frozenset(
    {
        "mass_per_length",
        "bending_rigidity_coupled",
        "bending_rigidity_uncoupled",
        "torsional_rigidity",
        "polar_inertia_per_length",
        "shear_rigidity",
        "rotary_inertia_per_length",
        "mass",
        "polar_inertia",
        "diametral_inertia_coupled",
        "diametral_inertia_uncoupled",
        "stiffness",
        "tilt_stiffness",
        "twist_stiffness",
        "stiffness_uncoupled",
        "stiffness_coupled",
        "tilt_stiffness_uncoupled",
        "tilt_stiffness_coupled",
    }
)


#: largest backward error accepted from the Ritz projection of a spinning solve (else solved in full)
SPIN_TOL = 1e-8
#: where the chunks of a study run (drivedyn.study.backends); here so that a serial run imports no back-end
BACKENDS = ("serial", "processes", "dask")


def blas_threads(n: int | None):
    """Context manager limiting BLAS/LAPACK threads (``None``: leave as configured).

    The matrices of a drive are small (about 100 × 100): a multi-threaded BLAS spends more time
    synchronising than computing on them (measured 20–50× slower on 2 cores, docs/performance.md),
    so batch solves run single-threaded and parallelism comes from processes instead.
    """
    import contextlib
    import sys

    if n is None:
        return contextlib.nullcontext()
    from threadpoolctl import ThreadpoolController

    # finding the loaded libraries costs ~1.4 ms (a sweep chunk's solve is ~5 ms): the controller
    # is kept while no module has been imported since (a new BLAS comes with an extension module)
    key = len(sys.modules)
    if _BLAS.get("key") != key:
        _BLAS.update(key=key, controller=ThreadpoolController().select(user_api="blas"))
    ctl = _BLAS["controller"]
    if all(lib.num_threads == n for lib in ctl.lib_controllers):  # (the command line limits BLAS once)
        return contextlib.nullcontext()
    return ctl.limit(limits=n)


_BLAS: dict = {}


# ------------------------------------------------------------------------------------------------
# what to build
# ------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SystemSpec:
    """A drive built from named parameters: a preset (or any picklable builder) plus fixed values.

    Parameters
    ----------
    preset:
        Name of a preset in :data:`drivedyn.presets.PRESETS`; parameters are its table symbols (SI)
        and the groups K1…K8.
    builder:
        Instead of a preset: ``builder(**values) -> DriveSystem`` (module-level, so that worker
        processes can unpickle it), with ``nominal`` giving every parameter's nominal value.
    fixed:
        Values applied to every point (the ``--set`` overrides), as ``((name, value), …)``.
    """

    preset: str | None = "spur-ch2"
    fixed: tuple[tuple[str, float], ...] = ()
    basis: BasisSizes = field(default_factory=BasisSizes)
    formulation: str = "inertial"
    disk_lever: str = "printed"
    builder: Callable[..., DriveSystem] | None = None
    nominal_values: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        if (self.preset is None) == (self.builder is None):
            raise InputError("system", (self.preset, self.builder), "exactly one of a preset name or a builder")
        if self.preset is not None:
            get_preset(self.preset)
        object.__setattr__(self, "fixed", tuple((str(k), float(v)) for k, v in dict(self.fixed).items()))
        object.__setattr__(self, "nominal_values", tuple((str(k), float(v)) for k, v in dict(self.nominal_values).items()))

    @classmethod
    def of(cls, preset: str, fixed: Mapping[str, float] | None = None, **kw) -> SystemSpec:
        return cls(preset=preset, fixed=tuple((fixed or {}).items()), **kw)

    @property
    def label(self) -> str:
        return self.preset if self.preset is not None else getattr(self.builder, "__name__", "custom")

    def with_fixed(self, values: Mapping[str, float]) -> SystemSpec:
        return dataclasses.replace(self, fixed=tuple({**dict(self.fixed), **dict(values)}.items()))

    def build(self, values: Mapping[str, float] | None = None) -> DriveSystem:
        """The system with the fixed values and then ``values`` applied (``speed`` is ignored)."""
        p = {**dict(self.fixed), **{k: v for k, v in (values or {}).items() if k != SPEED}}
        if self.preset is not None:
            return PRESETS[self.preset].build(**p)
        return self.builder(**p)  # type: ignore[misc]

    def drive(self, values: Mapping[str, float] | None = None) -> Drive:
        return Drive(self.build(values), self.basis, self.formulation, self.disk_lever)

    def nominal(self, name: str) -> float:
        """The value of parameter ``name`` at this spec (its fixed value, else the nominal one)."""
        if name == SPEED:
            return 0.0
        fixed = dict(self.fixed)
        if name in fixed:
            return fixed[name]
        if self.preset is not None:
            preset = PRESETS[self.preset]
            table = preset.parameters(fixed)
            if name in table:
                return table[name]
            if name in GROUPS:
                return dimensionless_groups(self.build())[name]
            try:
                preset.parameters({name: 0.0})  # raises with a did-you-mean hint
            except InputError as e:
                raise InputError("--param", name, e.rule) from None
        nominal = dict(self.nominal_values)
        if name not in nominal:
            raise InputError("--param", name, f"one of {sorted(nominal)}")
        return nominal[name]


# ------------------------------------------------------------------------------------------------
# linearity of a parameter
# ------------------------------------------------------------------------------------------------
def _parts(system: DriveSystem):
    yield "system", system
    for s in system.shafts:
        yield f"shaft {s.name}", s
        for b in (s.left_bearing, s.right_bearing):
            if b is not None:
                yield f"bearing of {s.name}", b
    for d in system.disks:
        yield f"disk {d.name}", d
    for c in system.couplings:
        yield f"coupling {c.name}", c


def _split_fields(system: DriveSystem) -> tuple[tuple, np.ndarray]:
    """(geometry: everything but the energy coefficients, coefficients as an array)."""
    geometry: list = []
    coef: list[float] = []
    for label, part in _parts(system):
        geometry.append((label, type(part).__name__))
        for f in dataclasses.fields(part):
            v = getattr(part, f.name)
            if f.name in COEFFICIENT_FIELDS and isinstance(v, (int, float)) and not isinstance(v, bool):
                coef.append(float(v))
                geometry.append((f.name, "coefficient"))
            elif dataclasses.is_dataclass(v) or isinstance(v, tuple):
                geometry.append((f.name, "part"))  # walked by _parts
            else:
                geometry.append((f.name, v if v is None or isinstance(v, (bool, str, int, float)) else repr(v)))
        # "coefficient present or None" is structure (e.g. Timoshenko or not): part of geometry
        geometry.append(tuple(f.name for f in dataclasses.fields(part) if getattr(part, f.name) is None))
    return tuple(geometry), np.array(coef)


def _probe_steps(p0: float) -> list[tuple[float, float, float]]:
    if p0 != 0.0:
        return [(p0 - d, p0, p0 + d) for d in (0.25 * abs(p0), 0.01 * abs(p0))]
    return [(0.0, d, 2 * d) for d in (1.0, 0.01)]


@lru_cache(maxsize=512)
def _probe(spec: SystemSpec, name: str) -> tuple[bool, tuple[float, float, float] | None]:
    """Whether ``name`` enters linearly at this spec, and three probe values proving it."""
    if name == SPEED:
        return True, None
    p0 = spec.nominal(name)
    for triple in _probe_steps(p0):
        try:
            systems = [spec.build({name: v}) for v in triple]
        except InputError:
            continue
        if any(s.damping is not None and s.damping.modal for s in systems):
            return False, triple  # modal damping follows the modes: not affine in any parameter
        splits = [_split_fields(s) for s in systems]
        scales = [Scales.of(s) for s in systems]
        if any(g != splits[0][0] for g, _ in splits) or any(s != scales[0] for s in scales):
            return False, triple
        c = [c for _, c in splits]
        size = max(np.abs(np.concatenate(c)).max(), 1e-300)
        affine = np.abs(c[0] + c[2] - 2 * c[1]).max() <= 1e-12 * size
        return bool(affine), triple
    return False, None


def is_linear(spec: SystemSpec, name: str) -> bool:
    """True when the drive's matrices are affine in parameter ``name`` with the geometry fixed.

    Proven, not assumed: the system is built at three values; the geometry (every non-coefficient
    field) and the reference scales must not change, and every energy coefficient must be affine
    in the parameter.  (E.g. ``km``, ``K8``, ``m1`` are linear; ``L2``, ``a``, ``d2``, ``E1`` not.)
    """
    return _probe(spec, name)[0]


# ------------------------------------------------------------------------------------------------
# results
# ------------------------------------------------------------------------------------------------
@dataclass
class BatchResult(EigenvalueView):
    """Modes at many parameter points; arrays are (points, modes), mode 1 the rigid-body mode.

    ``shapes`` (only when requested) are full-coordinate mode shapes, one (n, modes) array per
    point, normalised like :meth:`drivedyn.analysis.Drive.modes`.
    """

    names: tuple[str, ...]
    values: np.ndarray  # (points, parameters)
    eigenvalues: np.ndarray  # λ = σ + iω
    energies: dict[str, np.ndarray]
    time_scale: np.ndarray  # s, per point (for Hz)
    rigid_count: np.ndarray  # per point
    shapes: list[np.ndarray] | None = None
    #: ∂ω/∂p (dimensionless ω per unit of p) for the linear parameters, non-spinning points only
    #: (NaN elsewhere); for a frequency repeated within one block the split is basis-dependent
    d_omega: dict[str, np.ndarray] | None = None
    #: kinetic-energy signatures (points, rows, modes) of :mod:`drivedyn.study.tracking`, unit
    #: columns (only when requested): what MAC tracking of a sweep compares.  In the coordinates
    #: of ``signature_basis`` Q (samples, rows) where that is set (one geometry: the physical
    #: signatures are Q @ signatures[j], with the same MAC and norms), else physical
    signatures: np.ndarray | None = None
    signature_basis: np.ndarray | None = None

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.frequencies_dimensionless / self.time_scale[:, None] / (2 * math.pi)



def _combine(stack: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """Σ_j coef[:, j]·stack[j]: (J, a, b), (N, J) -> (N, a, b) as one matrix product."""
    J = stack.shape[0]
    return (coef @ stack.reshape(J, -1)).reshape((coef.shape[0],) + stack.shape[1:])


def _cholesky(K: np.ndarray) -> np.ndarray:
    """Batched Cholesky factor; LinAlgError where K is (numerically) singular, e.g. when a
    parameter value uncouples the shafts and a second rigid-body mode appears."""
    L = np.linalg.cholesky(K)
    d = np.diagonal(L, axis1=-2, axis2=-1) ** 2
    if np.any(d.min(axis=-1) <= 1e-10 * d.max(axis=-1)):
        raise np.linalg.LinAlgError("stiffness matrix is singular at some point")
    return L


def _symmetric_batch(M: np.ndarray, K: np.ndarray, count: int, method: str, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Lowest ``count`` eigenpairs of K x = ω² M x for stacks, K > 0: (ω² (N, k), X (N, m, k)).

    Without ``vectors`` only the eigenvalues are computed (X is None), several times cheaper.

    K is factored (well conditioned with the energy-orthonormal bases, see
    :func:`drivedyn.solve.symmetric_modes`); the lowest frequencies are the largest eigenvalues of
    L⁻¹ M L⁻ᵀ.  ``stack`` solves every point with one batched numpy eigh (all eigenpairs);
    ``subset`` calls LAPACK's syevr per point for the wanted pairs only.
    """
    N, m, _ = M.shape
    if method == "lapack":
        return _sygvd(M, K, count, vectors)
    L = _cholesky(K)
    eye = np.broadcast_to(np.eye(m), M.shape)
    if method == "stack":
        Li = np.linalg.solve(L, eye)
        Mt = Li @ M @ np.swapaxes(Li, -1, -2)
        if not vectors:
            return 1.0 / np.linalg.eigvalsh(Mt)[:, ::-1][:, :count], None
        mu, Y = np.linalg.eigh(Mt)
        mu, Y = mu[:, ::-1][:, :count], Y[:, :, ::-1][:, :, :count]
    else:
        Li = np.empty_like(L)
        mu = np.empty((N, count))
        Y = np.empty((N, m, count))
        for i in range(N):
            Li[i] = sla.solve_triangular(L[i], eye[i], lower=True, check_finite=False)
            Mt = Li[i] @ M[i] @ Li[i].T
            if not vectors:
                mu[i] = sla.eigh(Mt, subset_by_index=(m - count, m - 1), check_finite=False, driver="evr", eigvals_only=True)[::-1]
                continue
            w, y = sla.eigh(Mt, subset_by_index=(m - count, m - 1), check_finite=False, driver="evr")
            mu[i], Y[i] = w[::-1], y[:, ::-1]
    if not vectors:
        return 1.0 / mu, None
    X = np.swapaxes(Li, -1, -2) @ Y / np.sqrt(mu)[:, None, :]
    return 1.0 / mu, X


def _sygvd(M: np.ndarray, K: np.ndarray, count: int, vectors: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """:func:`_symmetric_batch` by one LAPACK call per point: M x = μ K x (dsygvd, K factored).

    The fastest form measured (benchmarks/headline.py): the whole solve is the bare LAPACK
    routine, so a point costs what the eigen-solve of its matrices costs.  All pairs are computed
    (the divide-and-conquer driver beats a subset solve at these sizes); the lowest frequencies
    are the largest μ = 1/ω², and x/√μ is mass-normalised (xᵀKx = 1).
    """
    N, m, _ = M.shape
    sygvd = sla.get_lapack_funcs("sygvd", (M[0], K[0]))
    w2 = np.empty((N, count))
    X = np.empty((N, m, count)) if vectors else None
    for i in range(N):
        mu, x, info = sygvd(M[i], K[i], jobz="V" if vectors else "N", uplo="L")
        # info > m: K not positive definite; a lowest ω² (= 1/μ) at round-off of the drive's
        # frequency scale tr K / tr M is a new rigid-body mode (a coupling at zero): both are
        # rebuilt by the caller
        if info != 0 or mu[0] <= 0 or mu[-1] * np.trace(K[i]) >= 1e12 * np.trace(M[i]):
            raise np.linalg.LinAlgError("stiffness matrix is singular at some point")
        top = mu[::-1][:count]
        w2[i] = 1.0 / top
        if vectors:
            X[i] = x[:, ::-1][:, :count] / np.sqrt(top)
    return w2, X


@dataclass
class RitzBasis:
    """A block's Ritz subspace V (n, r) with the projected parameter terms: Vᵀ K_j V, K_j V and,
    when no parameter moves the mass, Vᵀ M V and M V (None otherwise)."""

    V: np.ndarray
    VKV: np.ndarray
    KV: np.ndarray
    VMV: np.ndarray | None
    MV: np.ndarray | None
    SV: np.ndarray | None = None  # signature rows on V (set when signatures are asked)


#: largest relative residual of the secular equation accepted for a pair of a rank-one block
#: (drivedyn.study.secular.secular_roots; round-off gives ~1e-16), else the point is solved densely
SECULAR_TOL = 1e-12

#: largest relative residual ‖K x − ω²M x‖ / (ω²‖M x‖) accepted from a Ritz pair of a non-spinning
#: block (else that point is solved in full): eigenvalues then carry errors of order its square
RITZ_TOL = 1e-10


def _ritz_symmetric(R: RitzBasis, M: np.ndarray, K: np.ndarray, coef: np.ndarray, count: int, vectors: bool):
    """:func:`_sygvd` on the Ritz subspace of the block (one r × r dsygvd per point instead of
    n × n), every wanted pair checked by its relative residual on the block's full matrices and
    by an inertia count; the points where either fails are solved in full.  Same outputs as
    :func:`_sygvd`.  The projections are combinations of the parameters' projected terms."""
    N = M.shape[0]
    if R.VMV is None:  # a parameter moves the (condensed) mass: project it per point
        MV = M @ R.V
        Mr = R.V.T @ MV
    else:
        MV = np.broadcast_to(R.MV, (N,) + R.MV.shape)
        Mr = np.broadcast_to(R.VMV, (N,) + R.VMV.shape)
    w2, Y = _sygvd(Mr, _combine(R.VKV, coef), count, True)
    X = R.V @ Y
    MX = MV @ Y
    rel = np.linalg.norm(_combine(R.KV, coef) @ Y - MX * w2[:, None, :], axis=1) / (w2 * np.linalg.norm(MX, axis=1))
    ok = rel.max(axis=1) <= RITZ_TOL
    # small residuals prove the pairs are eigenpairs, not that they are the lowest: Sylvester's
    # inertia of K − σM (one LDLᵀ, a tenth of the eigen-solve) counts the eigenvalues below σ
    for i in np.flatnonzero(ok):
        ok[i] = _count_below(K[i] - (w2[i, -1] * (1 + 1e-9)) * M[i]) == count
    bad = np.flatnonzero(~ok)
    if bad.size:
        w2[bad], X[bad] = _sygvd(M[bad], K[bad], count, True)
    return w2, X if vectors else None, bad


def _count_below(A: np.ndarray) -> int:
    """Number of negative eigenvalues of the symmetric A: the inertia of D in A = L D Lᵀ (dsytrf)."""
    lu, ipiv, info = sla.lapack.dsytrf(A, lower=1)
    if info < 0:
        raise np.linalg.LinAlgError("dsytrf failed")
    d = np.diagonal(lu)
    neg = ipiv < 0  # rows of 2 × 2 pivots: consecutive pairs (IPIV(k) = IPIV(k+1) < 0)
    if not neg.any():
        return int(np.sum(d < 0))
    i = np.arange(d.size)
    run = np.maximum.accumulate(np.where(neg & ~np.r_[False, neg[:-1]], i, 0))  # start of each run of 2 × 2 rows
    first = neg & ((i - run) % 2 == 0)
    one = ~(first | np.r_[False, first[:-1]])
    a, c, e = d[first], d[np.flatnonzero(first) + 1], np.diagonal(lu, -1)[first[:-1]]
    det = a * c - e**2  # a 2 × 2 block has one negative eigenvalue if det < 0, else two or none (the sign of a)
    return int(np.sum(d[one] < 0) + np.sum(det < 0) + 2 * np.sum((det >= 0) & (a < 0)))


def _hermitian_gyroscopic(M: np.ndarray, G: np.ndarray, K: np.ndarray, count: int, method: str) -> tuple[np.ndarray, np.ndarray]:
    """Lowest ``count`` modes of M q̈ + G q̇ + K q = 0 for stacks with M, K > 0 (G skew).

    The Hermitian form of :func:`drivedyn.solve.gyroscopic_eig` (i·C⁻¹BC⁻ᵀ with A = C Cᵀ,
    eigenvalues ±ω), restricted to what a sweep needs: the ``count`` smallest positive ω and the
    displacement part of their eigenvectors, without the left eigenvectors.  ``subset`` asks
    LAPACK (zheevr) for those pairs only; ``stack`` runs one batched numpy eigh.  Returns
    (λ = iω (N, count), q (N, m, count)); LinAlgError if K is not positive definite.
    """
    N, m, _ = M.shape
    LK = np.linalg.cholesky(K)
    eye = np.broadcast_to(np.eye(m), M.shape)
    LKi = np.linalg.solve(LK, eye)
    LMi = np.linalg.solve(np.linalg.cholesky(M), eye)
    H = _hermitian_matrix(LMi, LK, LMi @ G @ np.swapaxes(LMi, -1, -2))
    if method == "stack":
        mu, Z = np.linalg.eigh(H)
        mu, Z = mu[:, m : m + count], Z[:, :, m : m + count]
    else:
        mu = np.empty((N, count))
        Z = np.empty((N, 2 * m, count), dtype=complex)
        for k in range(N):
            mu[k], Z[k] = sla.eigh(H[k], subset_by_index=(m, m + count - 1), driver="evr", check_finite=False)
    if np.any(mu <= 0):
        raise np.linalg.LinAlgError("not a stable gyroscopic system")
    return 1j * mu, np.swapaxes(LKi, -1, -2) @ Z[:, :m]


# ------------------------------------------------------------------------------------------------
# spinning drives: the one solver of Campbell diagrams and of speed-swept studies
# ------------------------------------------------------------------------------------------------
# The equations at the dimensionless speed Ω are M q̈ + (Ω·G + C) q̇ + (K − Ω²·Kc) q = 0 with
# matrices that do not depend on Ω.  A SpinSolver solves them for many speeds on a Ritz subspace
# built once (the lowest undamped modes plus the static responses to the spin forces of those
# modes), checks every eigenpair's backward error on the full matrices and solves a speed again
# in full where the projection misses (see drivedyn.study.campbell for the derivation).  Where
# K − Ω²Kc > 0 and there are no dampers the problem is Hermitian (_hermitian_matrix, shared with
# the per-block solve of ParametricModel); elsewhere solve.gyroscopic_eig solves it in general.


class SpinSubspace:
    """A Ritz subspace of the drive's independent coordinates, with the projected matrices."""

    def __init__(self, drive: Drive, n_el: int, exact: bool = False):
        m = drive.dof
        P = None
        # bearings by coefficients change K and C with speed by Rᵀk(Ω)R and Rᵀc(Ω)R on their journal
        # rows R (rank two each); internal damping adds Ω·Kq: both are kept as such, projected once
        # (JournalTerms), never re-assembled per speed
        journals = JournalTerms(drive) if drive.speed_dependent else None
        if not exact:
            # the wanted number of undamped modes is enough: the spin corrections below carry what
            # the speed adds, and every eigenpair's backward error is checked on the full matrices
            # (a speed that fails is solved in full), so a larger start only costs (27 vs 37
            # coordinates for helical-ch3: 1000 speeds in 0.8 s instead of 1.3 s, same 4e-12).
            # Small models too: a 42-dof shaft asked for 20 modes is solved on 25 coordinates
            # instead of in full (2.4x faster; it was slower than the same shaft at basis 18)
            # A drive of several couplings (a train, a serpentine loop) needs a larger start: with
            # 10 modes more, every speed of 3- and 5-shaft trains passed the check (53 and 24 of
            # 64 speeds failed and were re-solved in full with the bare start: 7x and 6.6x faster);
            # a single mesh does not (helical-ch3: 0 failures either way, 1.5x slower with 10 more)
            # Damped drives need 20 more (their complex shapes mix more undamped modes): on the
            # fluid-film gear pair 10 more brought the largest backward error from 3e-9 to 5e-11 and
            # the eigenvalues' from 8e-9 to 6e-12 (relative to the full solve); helical-ch3 with
            # drive-level modal or Rayleigh damping still failed the check at 20 of 26 speeds with
            # 10 more, at none or one with 20 (9 ms a speed instead of 28)
            r = min(m, n_el + (20 if drive.damped else 10 if len(drive.system.couplings) > 1 else 0))
            # on bearings by coefficients the undamped modes are those with the bearings' softest
            # direct stiffness (what makes K definite, see solve.check_supported)
            K0 = drive.K if journals is None else drive.K + journals.reference
            _, X = symmetric_modes(drive.M, K0, r)
            blocks, Y, size = [X], X[:, :n_el], r
            # spin (G, Kc), dampers (C) and internal damping (Kq) change the shapes: their static responses
            spin = [A for A in (drive.G, drive.Kc, drive.C, drive.Kq) if A is not None and np.any(A)]
            cho = sla.cho_factor(K0) if spin or journals is not None else None
            if journals is not None and journals.R.size:
                # the static responses to forces on the journals span what any change of the bearing
                # coefficients (stiffness or damping, at any speed) does to first order; K⁻¹M of
                # them twice, the next terms of the dynamic response (K − ω²M)⁻¹Rᵀ (fluid-film gear
                # pair: every speed failed the check without them, largest backward error 7e-8)
                Yb = journals.R.T
                for _ in range(3):
                    Yb = _orth_scaled(sla.cho_solve(cho, Yb if len(blocks) == 1 else drive.M @ Yb))
                    blocks.append(Yb)
                    size += Yb.shape[1]
            if spin:
                for level in range(3):
                    # K⁻¹G·Y, K⁻¹Kc·Y: the static response to the spin forces of Y; from the second
                    # level also K⁻¹M·Y, the next term of (K − ω²M)⁻¹ = K⁻¹ + ω²K⁻¹MK⁻¹ + …
                    ops = spin + ([drive.M] if level else [])
                    Y = _orth_scaled(np.hstack([sla.cho_solve(cho, A @ Y) for A in ops]))
                    # the first spin block is always tried by the rank it adds (a small model's
                    # raw block sizes overstate it); later ones by their raw size
                    if size + Y.shape[1] > 0.75 * m and (len(blocks) > 1 or _orth_scaled(np.hstack([*blocks, Y])).shape[1] > 0.75 * m):
                        break
                    blocks.append(Y)
                    size += Y.shape[1]
            P = _orth_scaled(np.hstack(blocks))
            if P.shape[1] >= 0.8 * m:
                P = None  # little to gain: solve in full
        self.exact = P is None
        self.P = np.eye(m) if P is None else P
        P = self.P
        self.M, self.G, self.K, self.Kc, self.C = (P.T @ A @ P for A in (drive.M, drive.G, drive.K, drive.Kc, drive.C))
        self.damped = drive.damped
        self.terms = None if journals is None else journals.on(P)
        T = drive.red.T @ P  # full coordinates of the subspace
        self.K_parts = reduced_parts(drive.mats, drive.red, T)  # stiff springs from their factors
        self.whirl = [T.T @ J @ T for J in drive.mats.whirl]
        self.T = T
        self.LMi = sla.solve_triangular(np.linalg.cholesky(self.M), np.eye(self.M.shape[0]), lower=True)
        self.Ghat = self.LMi @ self.G @ self.LMi.T
        # full-matrix products for the backward-error check
        self.AP = [A @ P for A in (drive.M, drive.G, drive.K, drive.Kc, drive.C)]
        self.norms = [np.linalg.norm(A, 2) for A in (drive.M, drive.G, drive.K, drive.Kc, drive.C)]

    @property
    def size(self) -> int:
        return self.M.shape[0]


class JournalTerms:
    """What a drive's matrices add with speed beyond Ω·G and Ω²·Kc (:meth:`Drive.speed_terms`),
    kept low-rank: ΔK(Ω) = Σ Rᵀk(Ω)R + Ω·Kq and ΔC(Ω) = Σ Rᵀc(Ω)R over the bearings by
    coefficients (journal rows R, 2 × dof; k, c their interpolated 2 × 2 tables) and the
    internal-damping circulation Kq.  :meth:`on` projects them on a subspace P once; per speed
    only the 2 × 2 tables are interpolated."""

    def __init__(self, drive: Drive):
        sc = drive.scales
        self.drive = drive
        self.bearings = [(i, b) for _, i, b, _ in drive.coefficient_bearings]
        rows = [r @ drive.red.T for *_, r in drive.coefficient_bearings]
        self.R = np.vstack(rows) if rows else np.zeros((0, drive.dof))  # (2B, dof)
        self.k_unit, self.c_unit = sc.translational_stiffness, sc.translational_stiffness * sc.time
        # the softest direct stiffness of each bearing (as solve.check_supported): K + this is definite
        kmin = [np.diag([min(b.coefficients.kxx), min(b.coefficients.kyy)]) / self.k_unit for _, b in self.bearings]
        self.reference = self.R.T @ sla.block_diag(*kmin) @ self.R if kmin else np.zeros((drive.dof,) * 2)
        self.Kq = drive.Kq
        # ‖Rᵀ k̃ R‖₂ = ‖Rr k̃ Rrᵀ‖₂ with Rᵀ = Q Rr (the backward error's scale, without a dof-size SVD)
        self.Rr = np.linalg.qr(self.R.T, mode="r") if self.R.size else np.zeros((0, 0))
        self.Kq_norm = 0.0 if self.Kq is None else float(np.linalg.norm(self.Kq, 2))
        self.P = None

    def on(self, P: np.ndarray) -> JournalTerms:
        out = JournalTerms.__new__(JournalTerms)
        out.__dict__.update(self.__dict__)
        out.P = P
        out.RP = self.R @ P  # journal displacements of the subspace coordinates
        out.Kq_P = None if self.Kq is None else P.T @ self.Kq @ P
        out.KqP = None if self.Kq is None else self.Kq @ P  # full rows, for the residual
        return out

    def tables(self, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Block-diagonal k̃(Ω), c̃(Ω) (S, 2B, 2B) of all bearings by coefficients, dimensionless."""
        S, B = speeds.size, len(self.bearings)
        k = np.zeros((S, 2 * B, 2 * B))
        c = np.zeros_like(k)
        for j, w in enumerate(speeds):
            for a, (i, b) in enumerate(self.bearings):
                kk, cc = b.matrices_at(self.drive.journal_rpm(i, float(w)))
                k[j, 2 * a : 2 * a + 2, 2 * a : 2 * a + 2] = kk
                c[j, 2 * a : 2 * a + 2, 2 * a : 2 * a + 2] = cc
        return k / self.k_unit, c / self.c_unit

    def projected(self, speeds: np.ndarray, k: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ΔK, ΔC) on the subspace at each speed (S, n, n)."""
        RP = self.RP
        dK = np.swapaxes(RP, 0, 1)[None] @ k @ RP[None]
        dC = np.swapaxes(RP, 0, 1)[None] @ c @ RP[None]
        if self.Kq_P is not None:
            dK = dK + speeds[:, None, None] * self.Kq_P[None]
        return dK, dC

    def norms(self, speeds: np.ndarray, k: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Upper bounds of ‖ΔK‖₂, ‖ΔC‖₂ on the full matrices (exact for the bearings alone)."""
        if self.Rr.size:
            nk = np.linalg.norm(self.Rr[None] @ k @ self.Rr.T[None], 2, axis=(1, 2))
            nc = np.linalg.norm(self.Rr[None] @ c @ self.Rr.T[None], 2, axis=(1, 2))
        else:
            nk = nc = np.zeros(speeds.size)
        return nk + speeds * self.Kq_norm, nc


def _orth_scaled(Y: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal basis of the span of Y's columns (rank-revealing SVD of the column-scaled Y)."""
    return _orth(Y / np.maximum(np.linalg.norm(Y, axis=0), 1e-300), rtol)

def _spin_matrices(sub: SpinSubspace, speeds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K − Ω²Kc, ΩG + C) at each speed (S, n, n), with the drive's speed-dependent terms."""
    Kw = sub.K[None] - speeds[:, None, None] ** 2 * sub.Kc[None]
    Dw = speeds[:, None, None] * sub.G[None] + sub.C[None]
    if sub.terms is not None:
        dK, dC = sub.terms.projected(speeds, *sub.terms.tables(speeds))
        Kw, Dw = Kw + dK, Dw + dC
    return Kw, Dw


def _spin_solve(sub: SpinSubspace, speeds: np.ndarray, n_el: int) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (S, n_el) and normalised subspace eigenvectors (S, n, n_el) at these speeds.

    Where K − Ω²Kc > 0 the problem is Hermitian (:func:`_hermitian`), solved in one batched
    ``eigh``; the displacement part of the state eigenvector is recovered by one triangular solve
    per speed for the wanted modes only.  Elsewhere (the rotating frame beyond a critical speed)
    :func:`drivedyn.solve.gyroscopic_eig` solves the general problem.
    """
    S, n = speeds.size, sub.size
    lam_out = np.zeros((S, n_el), dtype=complex)
    y_out = np.zeros((S, n, n_el), dtype=complex)
    Kw, Dw = _spin_matrices(sub, speeds)
    pd = _spin_definite(sub, Kw)
    idx = np.flatnonzero(pd)
    if idx.size:
        H, LK = _spin_hermitian(sub, speeds[idx], Kw[idx])
        mu, Z = np.linalg.eigh(H)
        lam_out[idx] = 1j * mu[:, n : n + n_el]
        # state x = C⁻ᵀz with C = diag(L_K, L_M): displacements q = L_K⁻ᵀ z[:n]
        y_out[idx] = np.linalg.solve(np.swapaxes(LK, 1, 2).astype(complex), Z[:, :n, n : n + n_el])
    idx = np.flatnonzero(~pd)
    if idx.size:  # QZ, right eigenvectors only (M never inverted)
        lam, Q = first_order_eig(sub.M, Dw[idx], Kw[idx])
        for jj, j in enumerate(idx):
            keep = split_pairs(lam[jj])[:n_el]
            lam_out[j] = lam[jj, keep]
            y_out[j] = Q[jj][:, keep]
    return lam_out, normalise_modes(sub.M, Kw, y_out, lam_out)  # as Drive.modes


def _spin_hermitian(sub: SpinSubspace, speeds: np.ndarray, Kw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The Hermitian form of the first-order problem where K − Ω²Kc = L_K L_Kᵀ > 0.

    With M = L_M L_Mᵀ and C = diag(L_K, L_M), C⁻¹BC⁻ᵀ is the real skew matrix
    S = [[0, −Nᵀ], [N, Ω·L_M⁻¹ G L_M⁻ᵀ]], N = L_M⁻¹ L_K (the form
    :func:`drivedyn.solve.gyroscopic_eig` solves, built block by block); λ = iμ with μ the
    eigenvalues of the Hermitian iS, in ± pairs: the system is stable.  Returns (iS, L_K).
    """
    LK = np.linalg.cholesky(Kw)
    return _hermitian_matrix(sub.LMi[None], LK, speeds[:, None, None] * sub.Ghat[None]), LK


def _hermitian_matrix(LMi: np.ndarray, LK: np.ndarray, Ghat: np.ndarray) -> np.ndarray:
    """iS for stacks: S = [[0, −Nᵀ], [N, Ĝ]] with N = L_M⁻¹ L_K and Ĝ = L_M⁻¹ (Ω·G) L_M⁻ᵀ (real skew).

    The Hermitian form of M q̈ + Ω·G q̇ + K q = 0 with M = L_M L_Mᵀ, K = L_K L_Kᵀ > 0
    (:func:`drivedyn.solve.gyroscopic_eig`): its eigenvalues are the ±ω of λ = iω, and the
    displacements of an eigenvector z are q = L_K⁻ᵀ z[:n]."""
    n = LK.shape[-1]
    N = LMi @ LK
    H = np.zeros(np.broadcast_shapes(N.shape[:-2], Ghat.shape[:-2]) + (2 * n, 2 * n), dtype=complex)
    H[..., :n, n:] = -1j * np.swapaxes(N, -1, -2)
    H[..., n:, :n] = 1j * N
    H[..., n:, n:] = 1j * Ghat
    return H


def _spin_definite(sub: SpinSubspace, Kw: np.ndarray) -> np.ndarray:
    """Which speeds have the Hermitian form: K − Ω²Kc positive definite (all of them when Kc = 0)
    and no dampers (a damped drive is solved in general first-order form at every speed)."""
    if sub.damped or sub.terms is not None:  # (internal damping's Ω·Kq is not symmetric either)
        return np.zeros(Kw.shape[0], dtype=bool)
    if not np.any(sub.Kc):
        return np.ones(Kw.shape[0], dtype=bool)
    return np.linalg.eigvalsh(Kw)[:, 0] > 0


def _spin_backward_error(sub: SpinSubspace, speeds: np.ndarray, lam: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Backward error of each eigenpair on the drive's full matrices: (S, n_el)."""
    MP, GP, KP, KcP, CP = sub.AP
    nM, nG, nK, nKc, nC = sub.norms
    W = speeds[:, None]
    res = MP @ (y * (lam**2)[:, None, :]) + GP @ (y * (lam * W)[:, None, :]) + KP @ y - (KcP @ y) * (W**2)[:, None, :]
    if sub.damped:
        res = res + CP @ (y * lam[:, None, :])
    qn = np.linalg.norm(y, axis=1)  # P has orthonormal columns
    scale = (np.abs(lam) ** 2 * nM + np.abs(lam) * (W * nG + nC) + nK + W**2 * nKc) * np.maximum(qn, 1e-300)
    if sub.terms is not None:  # journals (Rᵀ(k + λc)R y) and internal damping on the full rows
        t = sub.terms
        k, c = t.tables(speeds)
        ry = t.RP[None] @ y
        res = res + t.R.T[None] @ (k @ ry + c @ (ry * lam[:, None, :]))
        if t.KqP is not None:
            res = res + speeds[:, None, None] * (t.KqP @ y)
        nk, nc = t.norms(speeds, k, c)
        scale = scale + (nk[:, None] + np.abs(lam) * nc[:, None]) * qn
    return np.linalg.norm(res, axis=1) / scale


@dataclass
class SpinChunk:
    lam: np.ndarray
    coords: np.ndarray  # drive independent coordinates (S, dof, n_el)
    energies: np.ndarray  # (C, S, n_el)
    orbits: np.ndarray  # (S, n_shafts, n_el)
    scale: np.ndarray  # (S, n_el) modal mass qᴴMq
    berr: np.ndarray
    exact: int = 0  # speeds of this chunk solved without the projection (set by workers)


def _spin_derive(sub: SpinSubspace, speeds: np.ndarray, lam: np.ndarray, y: np.ndarray) -> SpinChunk:
    """Energies, orbits and coordinates of solved modes, in the subspace that solved them."""
    a, b = y.real, y.imag
    energies = np.array([0.5 * (np.sum(a * (K @ a), axis=1) + np.sum(b * (K @ b), axis=1)) for K in sub.K_parts.values()])
    orbits = orbit_momenta(sub.whirl, y, lam)
    scale = np.real(np.sum(y.conj() * (sub.M @ y), axis=1))
    return SpinChunk(lam, sub.P @ y, energies, orbits, scale, _spin_backward_error(sub, speeds, lam, y))


class SpinSolver:
    """Solves batches of speeds: Ritz projection, backward-error check, exact fallback."""

    def __init__(self, drive: Drive, n_el: int, tol: float, exact: bool):
        self.drive, self.n_el, self.tol = drive, n_el, tol
        self.sub = SpinSubspace(drive, n_el, exact)
        self._full = self.sub if self.sub.exact else None
        self.exact_speeds = 0

    @property
    def full(self) -> SpinSubspace:
        if self._full is None:
            self._full = SpinSubspace(self.drive, self.n_el, exact=True)
        return self._full

    def __call__(self, speeds: np.ndarray) -> SpinChunk:
        ch = _spin_derive(self.sub, speeds, *_spin_solve(self.sub, speeds, self.n_el))
        bad = np.flatnonzero(ch.berr.max(axis=1) > self.tol)
        if bad.size and not self.sub.exact:  # the projection missed something: solve those in full
            fx = _spin_derive(self.full, speeds[bad], *_spin_solve(self.full, speeds[bad], self.n_el))
            for name in ("lam", "coords", "orbits", "scale", "berr"):
                getattr(ch, name)[bad] = getattr(fx, name)
            ch.energies[:, bad] = fx.energies
            self.exact_speeds += bad.size
        return ch

    def eigenvalues(self, speeds: np.ndarray) -> np.ndarray:
        """Eigenvalues only (S, n_el), ordered as :func:`split_pairs` orders them."""
        return _spin_eigenvalues(self.sub, speeds, self.n_el)

    def growth(self, speeds: np.ndarray) -> np.ndarray:
        """Largest growth rate at each speed (for the ends of unstable ranges)."""
        return self.eigenvalues(speeds).real.max(axis=1)


def _spin_eigenvalues(sub: SpinSubspace, speeds: np.ndarray, n_el: int) -> np.ndarray:
    """Eigenvalues without eigenvectors (refinements need many speeds and only frequencies).

    Hermitian speeds (:func:`_hermitian`) keep μ > 0; the others take the general eigenvalues of
    the companion matrix, ordered by :func:`split_pairs`.
    """
    n = sub.size
    Kw, Dw = _spin_matrices(sub, speeds)
    out = np.zeros((speeds.size, n_el), dtype=complex)
    pd = _spin_definite(sub, Kw)
    idx = np.flatnonzero(pd)
    if idx.size:
        H, _ = _spin_hermitian(sub, speeds[idx], Kw[idx])
        out[idx] = 1j * np.linalg.eigvalsh(H)[:, n : n + n_el]  # ascending positive half
    idx = np.flatnonzero(~pd)
    if idx.size and (sub.damped or sub.terms is not None):  # QZ: M⁻¹ explicit would cost a lightly damped mode's decay rate digits
        lam = first_order_eigenvalues(sub.M, Dw[idx], Kw[idx])
        for jj, j in enumerate(idx):
            out[j] = lam[jj, split_pairs(lam[jj])[:n_el]]
    elif idx.size:
        Minv = sub.LMi.T @ sub.LMi
        H = np.zeros((idx.size, 2 * n, 2 * n))
        H[:, :n, n:] = np.eye(n)
        H[:, n:, :n] = -Minv @ Kw[idx]
        H[:, n:, n:] = -Minv @ (speeds[idx, None, None] * sub.G + sub.C)
        lam = np.linalg.eigvals(H)
        for jj, j in enumerate(idx):
            out[j] = lam[jj, split_pairs(lam[jj])[:n_el]]
    return out


def _first_order_points(M: np.ndarray, D: np.ndarray, K: np.ndarray, n_el: int, V: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Lowest ``n_el`` roots λ (N, n_el) and displacements (N, m, n_el) of M q̈ + D q̇ + K q = 0 at
    N points (QZ, right eigenvectors only, M never inverted).

    With a subspace V (m, r) the pencil is solved on VᵀMV, VᵀDV, VᵀKV and every pair is checked by
    its backward error on the full M, D, K of its point, ‖(λ²M + λD + K)q‖ / ((|λ|²‖M‖ + |λ|‖D‖ +
    ‖K‖)‖q‖) ≤ SPIN_TOL (norms by power iteration: lower bounds, so the check is if anything
    stricter); a point that fails is solved in full.
    """

    def pick(lam_all, Q):
        keeps = [split_pairs(lam_all[k])[:n_el] for k in range(lam_all.shape[0])]
        if any(k.size < n_el for k in keeps):
            raise np.linalg.LinAlgError("fewer modes than asked")
        return np.array([lam_all[k, keep] for k, keep in enumerate(keeps)]), np.array([Q[k][:, keep] for k, keep in enumerate(keeps)])

    if V is None:
        lam, q = pick(*first_order_eig(M, D, K))
        return lam, normalise_modes(M, K, q, lam)
    MV, DV, KV = M @ V, D @ V, K @ V
    Vt = V.T[None]
    Ms, Ks = Vt @ MV, Vt @ KV
    lam, Y = pick(*first_order_eig(Ms, Vt @ DV, Ks))
    Y = normalise_modes(Ms, Ks, Y, lam)  # (the same ⟨Aφ̄, φ⟩ as on the full matrices: Vᵀ·V = I)
    q = V @ Y
    res = MV @ (Y * (lam**2)[:, None, :]) + DV @ (Y * lam[:, None, :]) + KV @ Y
    norms = [_norm_estimate(A) for A in (M, D, K)]
    a = np.abs(lam)
    scale = (a**2 * norms[0][:, None] + a * norms[1][:, None] + norms[2][:, None]) * np.linalg.norm(q, axis=1)
    bad = np.flatnonzero((np.linalg.norm(res, axis=1) > SPIN_TOL * scale).any(axis=1))
    if bad.size:
        lam[bad], q[bad] = pick(*first_order_eig(M[bad], D[bad], K[bad]))
        q[bad] = normalise_modes(M[bad], K[bad], q[bad], lam[bad])
    return lam, q


def _norm_estimate(A: np.ndarray, steps: int = 4) -> np.ndarray:
    """Lower bounds of ‖A_i‖₂ for a stack (N, m, m): power iteration on AᵀA from a fixed start."""
    x = np.ones(A.shape[:-1] + (1,)) / math.sqrt(A.shape[-1])
    est = np.zeros(A.shape[0])
    for _ in range(steps):
        y = A @ x
        est = np.maximum(est, np.linalg.norm(y, axis=(1, 2)))
        x = np.swapaxes(A, -1, -2) @ y
        x /= np.maximum(np.linalg.norm(x, axis=(1, 2), keepdims=True), 1e-300)
    return est


def _repeat(a, n: int):
    """A one-point result (array, or dict of arrays) repeated for n points (None stays None)."""
    if a is None:
        return None
    if isinstance(a, dict):
        return {k: np.repeat(v, n, axis=0) for k, v in a.items()}
    return np.repeat(a, n, axis=0)


def _columns(a, k: int):
    """The first k modes (last axis) of an array or of a dict of arrays (None stays None)."""
    if a is None:
        return None
    if isinstance(a, dict):
        return {n: v[..., :k] for n, v in a.items()}
    return a[..., :k]


@dataclass
class _Block:
    """One invariant subspace: coordinates ``index`` (full), elastic basis T, rigid modes R."""

    index: np.ndarray
    T: np.ndarray  # (len(index), m) local
    R: np.ndarray  # (len(index), r) local, mass-normalised at p0
    Mzz: np.ndarray  # (J, m, m): term 0 at p0, then ∂/∂p_i
    Mzr: np.ndarray
    Mrr: np.ndarray
    Kparts: dict[str, np.ndarray]
    K: np.ndarray
    G: np.ndarray | None
    Kc: np.ndarray | None
    active: dict[str, list[int]]
    C: np.ndarray | None = None  # viscous damping (bearing dampers), (J, m, m)
    # strain energies by low-rank factors: K_c,j = F diag(s) Fᵀ (a mesh spring is rank one)
    factors: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # (m, R)
    weights: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # (pairs, R)
    pairs: list[tuple[str, int]] = field(default_factory=list)  # (category, term) per weights row
    # signature rows on the block's elastic and rigid coordinates (set when signatures are asked):
    # only the rows sig_rows of the model's compressed rows that the block's coordinates reach
    ST: np.ndarray | None = None
    SR: np.ndarray | None = None
    sig_rows: np.ndarray | slice | None = None
    # which parts the parameters move (set by ParametricModel._block); a block they do not move
    # is solved once and shared by every point, an unmoved mass is condensed once
    mass_varies: bool = True
    varies: bool = True
    M_nominal: np.ndarray | None = None
    once: dict = field(default_factory=dict)
    ritz: dict = field(default_factory=dict)  # k -> RitzBasis of the lowest k modes (or None)
    # the rank-one (secular) form of the block and its projections (ParametricModel._rank_one)
    secular: dict = field(default_factory=dict)

    @property
    def dof(self) -> int:
        return self.T.shape[1]

    def energies(self, coef: np.ndarray, X: np.ndarray, categories: list[str]) -> dict[str, np.ndarray]:
        """½ Re(x̄ᵀ K_c(p) x) per category for shapes X (N, m, k)."""
        return self.energies_of(coef, self.factors.T @ X, categories)

    def energies_of(self, coef: np.ndarray, Y: np.ndarray, categories: list[str]) -> dict[str, np.ndarray]:
        """:meth:`energies` from the shapes' projections on the factors, Y = Fᵀ X (N, R, k)."""
        W = (Y.conj() * Y).real if np.iscomplexobj(Y) else Y * Y  # (N, R, k)
        E = self.weights @ W  # (N, pairs, k)
        out = {c: np.zeros((Y.shape[0], Y.shape[2])) for c in categories}
        for row, (c, j) in enumerate(self.pairs):
            out[c] += 0.5 * coef[:, j, None] * E[:, row]
        return out

    def factorize(self) -> None:
        cols, rows, pairs = [], [], []
        for c, js in self.active.items():
            for j in js:
                w, u = np.linalg.eigh(self.Kparts[c][j])
                keep = np.abs(w) > 1e-13 * max(np.abs(w).max(), 1e-300)
                cols.append(u[:, keep])
                rows.append(w[keep])
                pairs.append((c, j))
        R = sum(c.shape[1] for c in cols)
        self.factors = np.hstack(cols) if cols else np.zeros((self.dof, 0))
        self.weights = np.zeros((len(pairs), R))
        at = 0
        for k, w in enumerate(rows):
            self.weights[k, at : at + w.size] = w
            at += w.size
        self.pairs = pairs

    @property
    def rigid_count(self) -> int:
        return self.R.shape[1]


def _components(terms: list[Matrices], C: np.ndarray, R: np.ndarray, gyro: bool) -> list[np.ndarray]:
    """Coordinate groups that no matrix, constraint or rigid mode couples (e.g. the uncoupled
    bending plane of a non-spinning spur drive): each is solved on its own, which cuts the O(n³)
    cost.  ``gyro``: include the speed terms (disk gyroscopics couple the two tilt planes)."""
    pattern = np.abs(C.T) @ np.abs(C) + np.abs(R) @ np.abs(R.T)
    for t in terms:
        pattern = pattern + np.abs(t.M) + sum(np.abs(k) for k in t.K_parts.values())
        if gyro:
            pattern = pattern + np.abs(t.G) + np.abs(t.Kc)
        if t.C is not None:
            pattern = pattern + np.abs(t.C)
    # the connected components of the coupling graph, ordered by their lowest coordinate (as
    # scipy.sparse.csgraph.connected_components, whose import, scipy.sparse and scipy.linalg,
    # costs more than the whole fast path): breadth-first on the dense pattern, a few hundred nodes
    A = (pattern > 0) | (pattern > 0).T
    free = np.ones(A.shape[0], dtype=bool)
    groups = []
    while free.any():
        comp = np.zeros_like(free)
        comp[np.argmax(free)] = True
        front = comp.copy()
        while front.any():
            front = A[front].any(axis=0) & ~comp
            comp |= front
        free &= ~comp
        groups.append(np.flatnonzero(comp))
    return groups


def _orth(A: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    if A.size == 0:
        return A.reshape(A.shape[0], 0)
    u, s, _ = np.linalg.svd(A, full_matrices=False)
    return u[:, s > rtol * max(s.max(), 1e-300)] if s.size else u[:, :0]


class ParametricModel:
    """The affine split of one geometry's reduced matrices in a set of linear parameters.

    Parameters
    ----------
    spec:
        What to build; its geometry is the one every point shares.
    names:
        Linear parameters (see :func:`is_linear`) and optionally ``speed``.

    Examples
    --------
    >>> pm = ParametricModel(SystemSpec.of("spur-ch2"), ["km", "K8"])      # doctest: +SKIP
    >>> res = pm.solve(np.array([[47.0, 1.4], [60.0, 1.2]]), count=30)  # doctest: +SKIP
    """

    #: solve rank-one blocks by the secular equation (off: the dense path, for comparisons)
    use_secular = True

    def __init__(self, spec: SystemSpec, names: Sequence[str]):
        self.spec = spec
        self.names = tuple(names)
        if len(set(self.names)) != len(self.names):
            raise InputError("--param", list(self.names), "distinct names")
        for n in self.names:
            if not is_linear(spec, n):
                raise InputError("--param", n, "a parameter that enters the matrices linearly (rebuild it with solve_points)")
        self.nominal = np.array([spec.nominal(n) for n in self.names])
        self.drive = spec.drive()
        d = self.drive
        # bearing dampers: every point is a first-order (damped) problem, at rest too
        self.damped = d.damped
        self.scales = d.scales
        self.categories = list(d.mats.K_parts)
        self.rigid_count = d.red.rigid_count
        self.spinning = d.spinning
        self.n = d.mats.M.shape[0]
        linear = [n for n in self.names if n != SPEED]
        self.linear = tuple(linear)
        self._cols = [self.names.index(n) for n in linear]
        self._terms = [d.mats] + [self._derivative(n) for n in linear]
        self.dof = d.dof
        self._blocks: dict[bool, list[_Block]] = {}
        self._signature_rows: np.ndarray | None = None
        self._signature_basis: np.ndarray | None = None
        self._spin_solvers: dict[int, SpinSolver] = {}

    def blocks(self, gyro: bool = False) -> list[_Block]:
        """The invariant blocks for non-spinning (``gyro=False``) or spinning points (built once)."""
        if gyro not in self._blocks:
            C, R = self.drive.mats.constraints, self.drive.red.rigid
            blocks = [self._block(I, self._terms, C, R) for I in _components(self._terms, C, R, gyro and self.spinning)]
            blocks = [b for b in blocks if b is not None]
            if sum(b.dof for b in blocks) != self.dof or sum(b.rigid_count for b in blocks) != self.rigid_count:
                raise AssertionError("block reduction does not match the drive's reduction")
            self._blocks[gyro] = blocks
        return self._blocks[gyro]

    def _block(self, I: np.ndarray, terms: list[Matrices], C: np.ndarray, R: np.ndarray) -> _Block | None:
        M0 = terms[0].M[np.ix_(I, I)]
        rows = np.flatnonzero(np.abs(C[:, I]).sum(axis=1) > 0)
        D = null_space(C[np.ix_(rows, I)], rcond=1e-12) if rows.size else np.eye(I.size)
        Rg = _orth(R[I])  # the rigid modes living in this group
        if Rg.shape[1]:
            Rg = Rg @ np.linalg.cholesky(np.linalg.inv(Rg.T @ M0 @ Rg))  # mass-normalised
            T = D @ null_space(Rg.T @ M0 @ D, rcond=1e-12)
        else:
            T = D
        if T.shape[1] == 0:
            return None

        def red(a: np.ndarray, b: np.ndarray, X: np.ndarray) -> np.ndarray:
            # a term lives on a few coordinates (one shaft's field, one mesh): the product over its
            # support only (building a 10-shaft train's model: these products 1.1 s -> 0.25 s CPU)
            X = X[np.ix_(I, I)]
            r, c = np.flatnonzero(X.any(axis=1)), np.flatnonzero(X.any(axis=0))
            return a[r].T @ X[np.ix_(r, c)] @ b[c]

        Kparts = {c: np.array([red(T, T, t.K_parts[c]) for t in terms]) for c in self.categories}
        # only the (category, term) pairs that a parameter actually changes are combined per point
        scale = {c: max(np.abs(v).max(), 1e-300) for c, v in Kparts.items()}
        active = {c: [j for j in range(len(terms)) if j == 0 or np.abs(v[j]).max() > 1e-13 * scale[c]] for c, v in Kparts.items()}
        blk = _Block(
            I,
            T,
            Rg,
            np.array([red(T, T, t.M) for t in terms]),
            np.array([red(T, Rg, t.M) for t in terms]),
            np.array([red(Rg, Rg, t.M) for t in terms]),
            Kparts,
            sum(Kparts.values()),
            np.array([red(T, T, t.G) for t in terms]) if self.spinning else None,
            np.array([red(T, T, t.Kc) for t in terms]) if self.spinning else None,
            active,
            np.array([red(T, T, t.C) for t in terms]) if self.damped else None,
        )
        blk.factorize()

        def moves(stack: np.ndarray | None) -> bool:
            if stack is None or stack.shape[0] < 2 or stack[0].size == 0:
                return False
            return bool(np.abs(stack[1:]).max() > 1e-13 * max(np.abs(stack[0]).max(), 1e-300))

        blk.mass_varies = any(moves(s) for s in (blk.Mzz, blk.Mzr, blk.Mrr))
        blk.varies = blk.mass_varies or any(len(js) > 1 for js in active.values()) or any(moves(s) for s in (blk.G, blk.Kc, blk.C))
        if not blk.mass_varies:
            blk.M_nominal = self.mass(blk, np.eye(1, len(terms)))[0]
        return blk

    def _derivative(self, name: str) -> Matrices:
        """∂(matrices)/∂p by a difference of two assemblies (exact for an affine dependence)."""
        _, (lo, mid, hi) = _probe(self.spec, name)
        a, b = (lo, hi) if self.spec.nominal(name) != 0.0 else (mid, hi)
        # where the probe's middle value builds the drive's own system, the drive's assembly is one
        # end of the difference: one assembly fewer per parameter
        reuse = self.spec.build({name: mid}) == self.drive.system
        a = mid if reuse else a
        ma, mb = (
            self.drive.mats if reuse and v == mid
            else assemble(Discretization(self.spec.build({name: v}), self.spec.basis), self.spec.formulation, self.spec.disk_lever)
            for v in (a, b)
        )  # fmt: skip
        h = b - a
        return Matrices(
            ma.disc,
            ma.formulation,
            (mb.M - ma.M) / h,
            {c: (mb.K_parts[c] - ma.K_parts[c]) / h for c in ma.K_parts},
            (mb.G - ma.G) / h,
            (mb.Kc - ma.Kc) / h,
            ma.constraints,
            ma.whirl,
            None if ma.C is None else (mb.C - ma.C) / h,
        )

    # -- per-point matrices ------------------------------------------------------------------
    def coefficients(self, values: np.ndarray) -> np.ndarray:
        """[1, p − p0] per point for the linear (non-speed) parameters: (N, 1 + P)."""
        v = np.atleast_2d(np.asarray(values, dtype=float))
        dp = v[:, self._cols] - self.nominal[self._cols]
        return np.hstack([np.ones((v.shape[0], 1)), dp])

    def speeds(self, values: np.ndarray, speed: float | np.ndarray = 0.0) -> np.ndarray:
        v = np.atleast_2d(np.asarray(values, dtype=float))
        if SPEED in self.names:
            return v[:, self.names.index(SPEED)].copy()
        return np.broadcast_to(np.asarray(speed, dtype=float), (v.shape[0],)).copy()

    @staticmethod
    def mass(b: _Block, coef: np.ndarray) -> np.ndarray:
        """Mass matrices of a block's elastic coordinates with its rigid coordinates condensed out."""
        if b.M_nominal is not None:  # no parameter moves this block's mass
            return np.broadcast_to(b.M_nominal, (coef.shape[0],) + b.M_nominal.shape)
        Mzz = _combine(b.Mzz, coef)
        if not b.rigid_count:
            return Mzz
        Mzr = _combine(b.Mzr, coef)
        # rigid rows of the equations: Mrr α̈ + Mrz z̈ = 0 (K, G and Kc annihilate rigid rotations)
        return Mzz - Mzr @ np.linalg.solve(_combine(b.Mrr, coef), np.swapaxes(Mzr, -1, -2))

    @staticmethod
    def stiffness(b: _Block, coef: np.ndarray, category: str | None = None) -> np.ndarray:
        if category is None:
            return _combine(b.K, coef)
        j = b.active[category]
        return _combine(b.Kparts[category][j], coef[:, j])

    # -- solving -----------------------------------------------------------------------------
    def solve(
        self,
        values: np.ndarray,
        count: int = 30,
        speed: float = 0.0,
        energies: bool = True,
        shapes: bool = False,
        method: str = "auto",
        batch: int = 128,
        threads: int | None = 1,
        sensitivities: bool = False,
        signatures: bool = False,
    ) -> BatchResult:
        """Modes at every row of ``values`` (columns in the order of ``names``).

        Returns the lowest ``count`` modes per point, the rigid-body mode(s) first, exactly as
        :meth:`drivedyn.analysis.Drive.modes` would at that point.  ``method`` is ``"lapack"``
        (non-spinning points only: one dsygvd call per point), ``"stack"`` (batched numpy eigh,
        all pairs) or ``"subset"`` (LAPACK per point, wanted pairs only); ``threads`` limits BLAS
        threads during the solve (``None`` leaves them as configured).  ``"auto"`` (default) takes
        the fastest measured per problem: lapack for non-spinning points, subset for spinning
        ones.  ``sensitivities``: also ∂ω/∂p of every linear parameter at every non-spinning point,
        φᵀ(∂K − ω²∂M)φ/(2ω) with the exact matrix derivatives of the split (no extra solve).
        ``signatures``: also the kinetic-energy signatures of the modes (for MAC tracking), formed
        on the block coordinates without building full shapes (weights of the nominal drive).
        """
        v = np.atleast_2d(np.asarray(values, dtype=float))
        if v.shape[1] != len(self.names):
            raise InputError("values", v.shape, f"(points, {len(self.names)}) for parameters {list(self.names)}")
        if not np.all(np.isfinite(v)):
            raise InputError("values", "non-finite", "finite numbers")
        if method not in ("auto", "lapack", "stack", "subset"):
            raise InputError("method", method, "'auto', 'lapack', 'stack' or 'subset'")
        r = self.rigid_count
        n_el = count - r
        if n_el < 0 or n_el > self.dof:
            raise InputError("count", count, f"within {r}..{self.dof + r} for this basis")
        N = v.shape[0]
        lam = np.zeros((N, count), dtype=complex)
        en = {c: np.zeros((N, count)) for c in self.categories}
        rigid_count = np.full(N, r)
        shp: list = [None] * N
        dw = {n: np.full((N, count), np.nan) for n in self.linear} if sensitivities else None
        if dw is not None:
            for n in self.linear:
                dw[n][:, :r] = 0.0  # rigid-body modes stay at zero frequency
        om = self.speeds(v, speed)
        if np.any(om < 0):
            raise InputError(SPEED, float(om.min()), ">= 0")
        # real signatures where every point is at rest and undamped (a complex stack of a 1000-point
        # sweep is 190 MB, and normalising it cost more than solving the points)
        real = not self.damped and (not self.spinning or not np.any(om))
        sig = np.zeros((N, self.signature_rows.shape[0], count), dtype=float if real else complex) if signatures else None
        with blas_threads(threads):
            for start in range(0, N, batch):
                idx = np.arange(start, min(start + batch, N))
                coef = self.coefficients(v[idx])
                still = (om[idx] == 0.0 if self.spinning else np.ones(idx.size, dtype=bool)) & (not self.damped)
                for mask, gyro in ((still, False), (~still, True)):
                    if mask.any():
                        sub = idx[mask]
                        if gyro and self.drive.speed_dependent and (self.linear or method != "auto"):
                            # bearings by coefficients (tables against speed) and internal damping are
                            # not in the affine split: each point is rebuilt and solved as Drive.modes
                            for i in sub:
                                self._fallback(i, v[i], om[i], count, lam, en, shp, rigid_count, sig)
                            continue
                        try:
                            if gyro and method == "auto" and not self.linear:
                                # only the speed varies: the Campbell solver (a Ritz subspace built once)
                                res = self._spin_points(om[sub], n_el, shapes, signatures)
                            else:
                                res = self._solve_points(coef[mask], om[sub], n_el, gyro, energies, shapes, method, sensitivities, signatures)
                        except np.linalg.LinAlgError:
                            # a point lost positive definiteness (e.g. a coupling stiffness at zero
                            # adds a rigid mode): rebuild those points one by one
                            for i in sub:
                                self._fallback(i, v[i], om[i], count, lam, en, shp, rigid_count, sig)
                            continue
                        ev, ee, qq, dd, sg = res
                        lam[sub, r:] = ev
                        if sig is not None:
                            if sub.size == N and sg.dtype == sig.dtype:
                                sig = sg  # the whole stack as solved (unit columns already): no copy
                            else:
                                sig[sub] = sg
                        if dw is not None and dd is not None:
                            for n in self.linear:
                                dw[n][sub, r:] = dd[n]
                        for c in self.categories:
                            en[c][sub, r:] = ee[c]
                        if shapes:
                            for k, i in enumerate(sub):
                                shp[i] = qq[k]
        return BatchResult(self.names, v, lam, en, np.full(N, self.scales.time), rigid_count, shp if shapes else None, dw, sig,
                           self.signature_basis if signatures else None)  # fmt: skip

    def _spin_points(self, om: np.ndarray, n_el: int, shapes: bool, signatures: bool):
        """Spinning points that share the nominal coefficients (a speed sweep) by the
        :class:`SpinSolver` of Campbell diagrams: a Ritz subspace of the nominal drive built once,
        every eigenpair checked by its backward error on the full matrices (a speed that fails is
        solved in full).  Returns what :meth:`_solve_points` returns."""
        solver = self._spin_solvers.get(n_el)
        if solver is None:
            solver = self._spin_solvers[n_el] = SpinSolver(self.drive, n_el, SPIN_TOL, exact=False)
        ch = solver(om)
        energies = dict(zip(solver.sub.K_parts, ch.energies))
        q = sig = None
        if shapes or signatures:
            rigid = self.drive.red.rigid.astype(complex)
            q = np.concatenate([np.broadcast_to(rigid, (om.size,) + rigid.shape), self.drive.red.T @ ch.coords], axis=2)
            sig = unit_columns(self.signature_rows @ q) if signatures else None
        return ch.lam, energies, q if shapes else None, None, sig

    @property
    def signature_rows(self) -> np.ndarray:
        """The signature rows W (r, n) of every signature this model returns: the
        :func:`drivedyn.study.tracking.signature_matrix` S of the nominal drive compressed,
        S = Q·W (:func:`drivedyn.study.tracking.compress_rows`; Q is :attr:`signature_basis`), so
        that MAC and norms are those of the physical signatures with r <= n rows (built once)."""
        if self._signature_rows is None:
            groups = np.zeros(self.n, dtype=int)  # each block's rows side by side (gathered as slices)
            for g, b in enumerate(self.blocks(False)):
                groups[b.index] = g
            self._signature_basis, self._signature_rows = compress_rows(signature_matrix(self.drive), groups)
        return self._signature_rows

    @property
    def signature_basis(self) -> np.ndarray:
        """Q (samples, r) with orthonormal columns: physical signatures are Q @ (W q)."""
        if self._signature_basis is None:
            _ = self.signature_rows  # (built with the rows)
        return self._signature_basis

    def _signature_blocks(self, b: _Block) -> None:
        if b.ST is None:
            W = self.signature_rows[:, b.index]
            rows = np.flatnonzero(np.any(W != 0, axis=1))  # the rest are zero for its modes
            W = W[rows]
            b.ST, b.SR = W @ b.T, W @ b.R
            b.sig_rows = slice(rows[0], rows[-1] + 1) if rows.size and rows[-1] - rows[0] + 1 == rows.size else rows

    def _block_points(self, b: _Block, coef, om, k, gyro, energies, shapes, method, sens, signatures, k_all=None):
        """One block at a set of points: eigenvalues, vectors, energies, ∂ω/∂p, signatures, rigid signatures."""
        ro = self._rank_one(b) if not gyro and method == "auto" and b.varies and self.use_secular else None
        if ro is not None:
            return self._secular_points(b, ro, coef, k, energies, shapes, sens, signatures, k_all)
        return self._dense_points(b, coef, om, k, gyro, energies, shapes, method, sens, signatures)

    def _needed(self, b: _Block, blocks: list[_Block], n_el: int, k: int) -> int:
        """How many modes of a rank-one block can be among the drive's lowest ``n_el``, where every
        other block is fixed: its q-th (0-based) is at least its nominal eigenvalue q − 1 at any
        value of the parameter (interlacing), so once ``n_el − q`` modes of the fixed blocks lie
        clearly below that, it is not (spur-ch2 km: 26 of 39).  One more is kept, so that a pair
        degenerate across the cut is seen (:meth:`_secular_points`).  From the model alone."""
        ro = self._rank_one(b) if self.use_secular else None
        if ro is None or any(o.varies for o in blocks if o is not b):
            return k
        key = ("needed", n_el, k)
        if key not in b.secular:
            others = np.sort(np.concatenate([self._nominal_w2(o) for o in blocks if o is not b] + [np.zeros(0)]))
            need = next((q for q in range(1, k) if np.sum(others < ro.lam[q - 1] * (1 - 1e-6)) >= n_el - q), k)
            b.secular[key] = min(k, need + 1)
        return b.secular[key]

    def _nominal_w2(self, b: _Block) -> np.ndarray:
        """All eigenvalues ω² of a block at the nominal point (once)."""
        if "w2" not in b.secular:
            e0 = np.eye(1, b.K.shape[0])
            b.secular["w2"] = eigh_pencil(self.stiffness(b, e0)[0], self.mass(b, e0)[0], vectors=False)
        return b.secular["w2"]

    def _rank_one(self, b: _Block) -> secular.RankOne | None:
        """The block's secular form where its mass is fixed and exactly one parameter moves its
        stiffness, by a rank-one term (a mesh, a span spring, a bearing spring in one direction);
        else None.  Decided and built once from the nominal model alone, so every process and
        every chunking of the points takes the same path."""
        if "form" not in b.secular:
            ro = None
            moving = [j for j in range(1, b.K.shape[0]) if np.abs(b.K[j]).max() > 1e-13 * np.abs(b.K[0]).max()]
            if not b.mass_varies and len(moving) == 1:
                e0 = np.eye(1, b.K.shape[0])
                ro = secular.rank_one(self.mass(b, e0)[0], self.stiffness(b, e0)[0], b.K[moving[0]], moving[0])
            b.secular["form"] = ro
            b.secular["points"] = b.secular["fallback"] = 0
        return b.secular["form"]

    def _secular_points(self, b: _Block, ro: secular.RankOne, coef, k, energies, shapes, sens, signatures, k_all=None):
        """:meth:`_dense_points` for a rank-one block (:mod:`drivedyn.study.secular`): the roots of the
        secular equation per point, vectors y = (Λ − μ)⁻¹z in the nominal modes Φ; energies and
        signatures as matrix products with Φ's projections (formed once), ∂ω/∂p = s·(zᵀy)²/(2ω).

        Every point is checked: the secular residual of each pair (interlacing makes the roots
        the lowest ones by construction), and a point with a (near-)repeated frequency (where
        the dense path rotates the pair to its canonical basis) or that fails the check is
        solved by :meth:`_dense_points`."""
        N = coef.shape[0]
        p = coef[:, ro.term]
        w2, Y, res = secular.solve(ro, p * ro.s, k, vectors=energies or shapes or sens or signatures)  # (no vectors: frequencies only)
        # a lowest root at round-off of the frequency scale: a new rigid-body mode (e.g. km → 0);
        # the caller rebuilds these points, exactly as for the dense solve (_sygvd)
        if np.any(w2[:, 0] <= 1e-12 * (ro.trace_K0 + p * ro.trace_Kj) / ro.trace_M):
            raise np.linalg.LinAlgError("stiffness matrix is singular at some point")
        close = np.diff(w2, axis=1) <= 1e-8 * np.abs(w2[:, 1:])
        bad = np.flatnonzero(~np.all(res <= SECULAR_TOL, axis=1) | close.any(axis=1))
        b.secular["points"] += N
        b.secular["fallback"] += bad.size
        cache = b.secular
        ev = 1j * np.sqrt(np.maximum(w2, 0.0))
        e = {c: np.zeros(ev.shape) for c in self.categories}
        scale = None
        if energies or shapes or sens:
            # M-normalised: ‖Φy‖²_M = yᵀΦᵀK(p)Φy/ω², the energies' sum (exact for an eigenpair; Y is
            # in the right-eigenvector frame, where ΦᵀM0Φ = I only to ε·λ/λ_1 in the high modes)
            if "F" not in cache:
                cache["F"] = b.factors.T @ ro.Phi
            e = b.energies_of(coef, cache["F"] @ Y, self.categories)
            scale = w2 / (2 * sum(e.values()))
            e = {c: v * scale for c, v in e.items()}
            if not energies:
                e = {c: np.zeros(ev.shape) for c in self.categories}
        X = ro.Phi @ (Y * np.sqrt(scale)[:, None, :]) if shapes else None
        d = {}
        if sens:
            uy = np.einsum("i,nik->nk", ro.u, Y)
            d = {n: np.zeros(w2.shape) for n in self.linear}
            d[self.linear[ro.term - 1]] = ro.s * uy**2 * scale / (2 * np.sqrt(np.where(w2 > 0, w2, np.nan)))
        sg = rg = None
        if signatures:
            # (scale-free: the signatures are unit columns)
            self._signature_blocks(b)
            if "S" not in cache:
                S = b.ST
                if b.rigid_count:  # q = T x + R α with the rigid coordinate condensed out (_full_shapes)
                    S = S - b.SR @ np.linalg.solve(b.Mrr[0], b.Mzr[0].T)
                    w, u = np.linalg.eigh(b.Mrr[0])
                    cache["SR"] = b.SR @ (u / np.sqrt(w))
                cache["S"] = S @ ro.Phi
            sg = cache["S"] @ Y
            if b.rigid_count:
                rg = np.broadcast_to(cache["SR"], (N,) + cache["SR"].shape).copy()
        if bad.size:
            # the whole block as today (a degenerate group rotated in full), then this block's share
            out = self._dense_points(b, coef[bad], None, k_all or k, False, energies, shapes, "auto", sens, signatures)
            evb, Xb, eb, db, sgb = (_columns(a, k) for a in out[:5])
            rgb = out[5]
            ev[bad] = evb
            if shapes:
                X[bad] = Xb
            for c in e:
                e[c][bad] = eb[c]
            for n in d:
                d[n][bad] = db[n]
            if signatures:
                sg[bad] = sgb
                if rg is not None:
                    rg[bad] = rgb
        return ev, X, e, d, sg, rg

    def _dense_points(self, b: _Block, coef, om, k, gyro, energies, shapes, method, sens, signatures):
        """:meth:`_block_points` by an eigen-solve per point (batched, or on the block's Ritz subspace)."""
        M = self.mass(b, coef)
        K = self.stiffness(b, coef)
        d = {}
        R = None
        if gyro:
            X, ev = self._gyroscopic(b, M, K, coef, om, k, "subset" if method in ("auto", "lapack") else method)
        else:
            vectors = energies or shapes or sens or signatures
            R = self._ritz_basis(b, k) if method == "auto" and b.varies else None
            if R is not None:
                w2, X, bad = _ritz_symmetric(R, M, K, coef, k, vectors)
            else:
                # a fixed block is solved once (numpy, no scipy import: the same algorithm as dsygvd)
                auto = "lapack" if b.varies else "stack"
                w2, X = _symmetric_batch(M, K, k, auto if method == "auto" else method, vectors=vectors)
            if X is not None:
                X = self._canonical_pairs(b, coef, w2, X)
            ev = 1j * np.sqrt(np.maximum(w2, 0.0))
            if sens:
                d = {n: self._d_omega(b, coef, j, X, w2) for j, n in enumerate(self.linear, start=1)}
        sg = rg = None
        if signatures:
            self._signature_blocks(b)
            if R is None:
                sg = b.ST @ X
            else:  # X = V·(VᵀX) where the Ritz pairs were kept: 298 × r instead of 298 × n per mode
                if R.SV is None:
                    R.SV = b.ST @ R.V
                sg = R.SV @ (R.V.T @ X)
                if bad.size:
                    sg[bad] = b.ST @ X[bad]
            if b.rigid_count:
                # q = T x + R α with the rigid coordinate condensed out (see _full_shapes)
                Mzr, Mrr = _combine(b.Mzr, coef), _combine(b.Mrr, coef)
                sg = sg - b.SR @ np.linalg.solve(Mrr, np.swapaxes(Mzr, -1, -2) @ X)
                w, u = np.linalg.eigh(Mrr)
                rg = b.SR @ (u / np.sqrt(w)[:, None, :])
        e = b.energies(coef, X, self.categories) if energies else {c: np.zeros(ev.shape) for c in self.categories}
        return ev, X, e, d, sg, rg

    def _ritz_basis(self, b: _Block, k: int) -> RitzBasis | None:
        """An orthonormal subspace (n, r) holding the block's lowest ``k`` modes at every point
        of the parameters, or None where it would not be much smaller than the block (built once
        per block and k, from the nominal point alone: the same subspace in every process).

        The lowest k + 10 modes X0 at the nominal point, then the static responses
        K0⁻¹·∂K_j·X0 and K0⁻¹·∂M_j·X0·Λ0 to the parameters' changes and up to seven Krylov levels
        K0⁻¹M0 of those (the next terms of (K − ω²M)⁻¹), each orthogonalised twice against the
        rest.  A mesh stiffness is a rank-one change, so the whole correction is a few vectors.
        Nothing is assumed: every Ritz pair is checked by its residual (:func:`_ritz_symmetric`)."""
        if k in b.ritz:
            return b.ritz[k]
        n = b.dof
        V = None
        if n >= 48:
            e0 = np.eye(1, len(self._terms))
            M0, K0 = self.mass(b, e0)[0], self.stiffness(b, e0)[0]
            w, X0 = sla.eigh(K0, M0, subset_by_index=(0, min(n, k + 10) - 1))
            cho = sla.cho_factor(K0)
            dK = [self.stiffness(b, e0 + np.eye(1, len(self._terms), j))[0] - K0 for j in range(1, len(self._terms))]
            dM = [self.mass(b, e0 + np.eye(1, len(self._terms), j))[0] - M0 for j in range(1, len(self._terms))]
            V = _orth(X0)
            Y = sla.cho_solve(cho, np.hstack([A @ X0 for A in dK] + [(A @ X0) * w for A in dM]))
            for _ in range(8):
                for _ in range(2):
                    Y = Y - V @ (V.T @ Y)
                Y = _orth(Y, 1e-8)
                if Y.shape[1] == 0 or V.shape[1] + Y.shape[1] > 0.75 * n:
                    break
                V = np.hstack([V, Y])
                Y = sla.cho_solve(cho, M0 @ Y)
            if V.shape[1] > 0.75 * n:
                V = None
        R = None
        if V is not None:
            KV = b.K @ V
            MV = None if b.M_nominal is None else b.M_nominal @ V
            R = RitzBasis(V, V.T @ KV, KV, None if MV is None else V.T @ MV, MV)
            # worth it only if it holds away from the nominal point: probed at p0 ± 50 % of each
            # parameter (a 5-shaft train's km: 9 of 16 points failed and were solved twice), a
            # decision taken from the model alone, so every process and chunking takes the same
            steps = [0.5 * abs(p) or 1.0 for p in self.nominal[self._cols]]
            probes = np.vstack([e0 + sign * h * np.eye(1, len(self._terms), j + 1) for j, h in enumerate(steps) for sign in (-1, 1)])
            try:
                if _ritz_symmetric(R, self.mass(b, probes), self.stiffness(b, probes), probes, k, False)[2].size:
                    R = None
            except np.linalg.LinAlgError:  # a probe outside the model's range (a second rigid mode, …)
                R = None
        b.ritz[k] = R
        return R

    def _solve_points(self, coef, om, n_el, gyro, energies, shapes, method, sensitivities=False, signatures=False):
        """Eigenvalues (N, n_el), energies {cat: (N, n_el)}, full shapes, ∂ω/∂p, signatures of a set of points.

        Signatures (N, samples, rigid + n_el) carry the rigid-body modes first, like full shapes.
        """
        evs, ens, xs, sgs, rig = [], {c: [] for c in self.categories}, [], [], []
        sens = sensitivities and not gyro
        ds: dict[str, list[np.ndarray]] = {n: [] for n in self.linear}
        blocks = self.blocks(gyro)
        N = coef.shape[0]
        for b in blocks:
            k = min(n_el, b.dof)
            if not gyro and b.varies and method == "auto":
                k = self._needed(b, blocks, n_el, k)
            if not gyro and not b.varies and N > 1:
                # no parameter moves this block (e.g. the uncoupled bending plane in a km sweep):
                # solved once at the nominal point, the same for every point and every chunk
                key = (k, energies, shapes, sens, signatures, method)
                if key not in b.once:
                    b.once[key] = self._block_points(b, np.eye(1, coef.shape[1]), om[:1], k, gyro, energies, shapes, method, sens, signatures)
                ev, X, e, d, sg, rg = b.once[key]
                # repeated per point, but the shapes only when asked and the signatures never (a
                # stack per point of a fixed block: 80 MB in a 1000-point sweep; gathered below)
                ev, e, d, rg = (_repeat(a, N) for a in (ev, e, d, rg))
                X = _repeat(X, N) if shapes else None
            else:
                ev, X, e, d, sg, rg = self._block_points(b, coef, om, k, gyro, energies, shapes, method, sens, signatures, min(n_el, b.dof))
            evs.append(ev)
            xs.append(X)
            if sens:
                for n in self.linear:
                    ds[n].append(d[n])
            if signatures:
                # unit columns on the block's rows, before the gather (a fixed block's once)
                sgs.append((unit_columns(sg), b.sig_rows))
                if rg is not None:
                    rig.append((unit_columns(rg), b.sig_rows))
            for c in self.categories:
                ens[c].append(e[c])
        # merge the blocks: the lowest n_el by frequency; a degenerate group (to 1e-9, e.g. a u/v
        # pair from two plane blocks) in ascending order of uncoupled-plane energy, as Drive.modes
        # orders it (drivedyn.solve.canonical_degenerate)
        ev = np.concatenate(evs, axis=1)
        w = np.abs(ev.imag)
        order = np.argsort(w, axis=1, kind="stable")
        if energies and not gyro:
            ws = np.take_along_axis(w, order, axis=1)
            group = np.cumsum(np.hstack([np.ones((w.shape[0], 1), bool), np.diff(ws, axis=1) > 1e-9 * np.maximum(ws[:, 1:], 1e-300)]), axis=1)
            pe = sum((np.concatenate(v, axis=1) for c, v in ens.items() if c.endswith("_uncoupled")), np.zeros_like(w))
            pe = np.take_along_axis(pe, order, axis=1)
            order = np.take_along_axis(order, np.lexsort((pe, group), axis=-1), axis=1)
        order = order[:, :n_el]
        take = np.take_along_axis
        energies_out = {c: take(np.concatenate(v, axis=1), order, axis=1) for c, v in ens.items()}
        full = self._full_shapes(blocks, coef, xs, order) if shapes else None
        d_out = {n: take(np.concatenate(v, axis=1), order, axis=1) for n, v in ds.items()} if sens else None
        sig = None
        if signatures:
            # gather each block's selected columns straight into place (no concatenated copy), on
            # the block's rows only (its modes are zero on the others)
            nr = sum(r.shape[2] for r, _ in rig)
            dtype = np.result_type(*(a for a, _ in sgs + rig))
            sig = np.zeros((order.shape[0], self.signature_rows.shape[0], nr + n_el), dtype=dtype)
            at = 0
            for r, rows in rig:
                sig[:, rows, at : at + r.shape[2]] = r
                at += r.shape[2]
            start = 0
            for sg, rows in sgs:
                nn, pp = np.nonzero((order >= start) & (order < start + sg.shape[2]))
                # (a fixed block's one stack serves every point)
                ix = (nn, rows, nr + pp) if isinstance(rows, slice) else (nn[:, None], rows[None, :], (nr + pp)[:, None])
                sig[ix] = sg[nn if sg.shape[0] == order.shape[0] else 0, :, order[nn, pp] - start]
                start += sg.shape[2]
        return take(ev, order, axis=1), energies_out, full, d_out, sig

    def _canonical_pairs(self, b: _Block, coef: np.ndarray, w2: np.ndarray, X: np.ndarray) -> np.ndarray:
        """Degenerate groups inside a block rotated to the basis of :func:`drivedyn.solve.canonical_degenerate`
        (the uncoupled-plane stiffness as the projection), at the points that have one."""
        close = np.diff(w2, axis=1) <= 1e-9 * np.maximum(np.abs(w2[:, 1:]), 1e-300)
        rows = np.flatnonzero(close.any(axis=1))
        cats = [c for c in self.categories if c.endswith("_uncoupled")]
        if rows.size == 0 or not cats:
            return X
        P = sum(self.stiffness(b, coef[rows], c) for c in cats)
        X = X.copy()
        for k, i in enumerate(rows):
            X[i] = canonical_degenerate(w2[i], X[i], P[k])
        return X

    @staticmethod
    def _d_omega(b: _Block, coef: np.ndarray, j: int, X: np.ndarray, w2: np.ndarray) -> np.ndarray:
        """∂ω/∂p_j = xᵀ(K_j − ω² ∂M_eff/∂p_j)x / (2ω) for mass-normalised x (N, m, k).

        M_eff = Mzz − Mzr Mrr⁻¹ Mrz is the condensed mass (see :meth:`mass`); its derivative
        carries the Schur-complement terms, which vanish at the nominal point (Mzr = 0 there).
        """
        KX = b.K[j] @ X
        MX = b.Mzz[j] @ X
        if b.rigid_count:
            Mzr = _combine(b.Mzr, coef)
            S = _combine(b.Mrr, coef)
            a = np.linalg.solve(S, np.swapaxes(Mzr, -1, -2) @ X)  # S⁻¹ Mrz x
            c = np.linalg.solve(S, b.Mzr[j].T @ X)  # S⁻¹ Mrz_j x
            MX = MX - b.Mzr[j] @ a - Mzr @ c + Mzr @ np.linalg.solve(S, b.Mrr[j] @ a)
        d2 = np.einsum("nik,nik->nk", X, KX) - w2 * np.einsum("nik,nik->nk", X, MX)
        w = np.sqrt(np.maximum(w2, 0.0))
        return d2 / (2 * np.where(w > 0, w, np.nan))

    def _gyroscopic(self, b: _Block, M, K, coef, om, n_el, method: str = "subset") -> tuple[np.ndarray, np.ndarray]:
        _cholesky(K)  # a new rigid-body mode is a fallback case here too
        G = _combine(b.G, coef) * om[:, None, None] if b.G is not None else np.zeros_like(M)
        Kw = K - _combine(b.Kc, coef) * (om**2)[:, None, None] if b.Kc is not None else K
        try:
            if b.C is not None:
                G = G + _combine(b.C, coef)
                raise np.linalg.LinAlgError("damped: not Hermitian")  # the general solve below
            lam, Q = _hermitian_gyroscopic(M, G, Kw, n_el, method)
        except np.linalg.LinAlgError:
            # dampers, or K − Ω²Kc indefinite (rotating frame past a critical speed): general
            # first-order solve, on the block's damped Ritz subspace where it has one
            V = self._damped_ritz(b, n_el) if method == "subset" else None
            lam, Q = _first_order_points(M, G, Kw, n_el, V)  # (normalised there)
            return Q, lam
        return normalise_modes(M, Kw, Q, lam), lam

    def _damped_ritz(self, b: _Block, k: int) -> np.ndarray | None:
        """An orthonormal subspace (n, r) for the lowest ``k`` first-order modes of a block at every
        point (damped or spinning), or None where it would not be much smaller than the block.

        Built once per block from the nominal point, as SpinSubspace is for the speed: the lowest
        k + 10 undamped modes X0, the static responses K0⁻¹·[∂K_j, ∂M_j·Λ0, C, ∂C_j, G, Kc]·X0
        to the parameters' changes, the dampers and the spin, and two Krylov levels K0⁻¹[M0, C0, G0]
        of those.  Nothing is assumed: every pair is checked on the block's own matrices at its
        point (:func:`_first_order_points`) and a point that fails is solved in full."""
        key = ("first_order", k)
        if key in b.ritz:
            return b.ritz[key]
        n, J = b.dof, len(self._terms)
        V = None
        if n >= 48:
            e0 = np.eye(1, J)
            M0, K0 = self.mass(b, e0)[0], self.stiffness(b, e0)[0]
            w, X0 = symmetric_modes(M0, K0, min(n, k + 10))
            cho = sla.cho_factor(K0)
            steps = [e0 + np.eye(1, J, j) for j in range(1, J)]
            C0, G0, Kc0 = (None if A is None else _combine(A, e0)[0] for A in (b.C, b.G, b.Kc))
            rates = [A for A in (C0, G0, Kc0) if A is not None and np.any(A)]
            moved = [A @ X0 for A in [*(self.stiffness(b, e)[0] - K0 for e in steps), *rates]]
            moved += [((self.mass(b, e)[0] - M0) @ X0) * w for e in steps]
            moved += [(_combine(b.C, e)[0] - C0) @ X0 for e in steps] if b.C is not None else []
            Y = _orth_scaled(sla.cho_solve(cho, np.hstack(moved))) if moved else np.zeros((n, 0))
            blocks = [X0, Y]
            for _ in range(2):
                Y = _orth_scaled(sla.cho_solve(cho, np.hstack([A @ Y for A in [M0, *rates]])))
                if sum(x.shape[1] for x in blocks) + Y.shape[1] > 0.75 * n:
                    break
                blocks.append(Y)
            V = _orth_scaled(np.hstack(blocks))
            if V.shape[1] > 0.75 * n:
                V = None
        b.ritz[key] = V
        return V

    def _full_shapes(self, blocks: list[_Block], coef: np.ndarray, xs: list[np.ndarray], order: np.ndarray) -> np.ndarray:
        """Full coordinates: rigid modes first, then q = T x + R α with α condensed out."""
        N = coef.shape[0]
        cols, rig = [], []
        for b, X in zip(blocks, xs):
            q = np.zeros((N, self.n, X.shape[2]), dtype=X.dtype)
            q[:, b.index] = b.T @ X
            if b.rigid_count:
                Mzr = _combine(b.Mzr, coef)
                Mrr = _combine(b.Mrr, coef)
                q[:, b.index] += b.R @ (-np.linalg.solve(Mrr, np.swapaxes(Mzr, -1, -2) @ X))
                r = np.zeros((N, self.n, b.rigid_count))
                # rigid modes mass-normalised at this point
                w, u = np.linalg.eigh(Mrr)
                r[:, b.index] = b.R @ (u / np.sqrt(w)[:, None, :])
                rig.append(r)
            cols.append(q)
        q = np.take_along_axis(np.concatenate(cols, axis=2), order[:, None, :], axis=2)
        parts = rig + [q]
        dtype = np.result_type(*parts)
        return np.concatenate([p.astype(dtype) for p in parts], axis=2)

    def _fallback(self, i, values, om, count, lam, en, shp, rigid_count, sig=None) -> None:
        md = self.spec.drive(dict(zip(self.names, values))).modes(count, float(om))
        if sig is not None:  # the model's rows: every point in one basis
            s = self.signature_rows @ md.shapes
            sig[i] = unit_columns(s if np.iscomplexobj(sig) else s.real)  # (real where the stack is: at rest, undamped)
        lam[i] = md.eigenvalues
        for c in self.categories:
            en[c][i] = md.energies.get(c, 0.0)
        shp[i] = md.shapes
        rigid_count[i] = int(md.rigid.sum())


# ------------------------------------------------------------------------------------------------
# any parameters: group by the values of the non-linear ones
# ------------------------------------------------------------------------------------------------
@lru_cache(maxsize=16)
def parametric_model(spec: SystemSpec, names: tuple[str, ...]) -> ParametricModel:
    """A cached :class:`ParametricModel` (one per process and geometry)."""
    return ParametricModel(spec, names)


def solve_points(
    spec: SystemSpec,
    names: Sequence[str],
    values: np.ndarray,
    count: int = 30,
    speed: float = 0.0,
    energies: bool = True,
    shapes: bool = False,
    method: str = "auto",
    threads: int | None = 1,
    sensitivities: bool = False,
    signatures: bool = False,
) -> BatchResult:
    """Modes at parameter points of any parameters (linear ones batched, the others rebuilt).

    Points are grouped by the values of the non-linear parameters; each group shares one
    geometry and is solved with one :class:`ParametricModel`.  With ``sensitivities``,
    ``d_omega`` holds ∂ω/∂p for every parameter (NaN for non-linear ones: use
    :func:`drivedyn.study.sensitivity.frequency_sensitivities` at a point for those).
    """
    names = tuple(names)
    v = np.atleast_2d(np.asarray(values, dtype=float))
    if v.shape[1] != len(names):
        raise InputError("values", v.shape, f"(points, {len(names)}) for parameters {list(names)}")
    check_speeds(speed, "speed")
    if SPEED in names:
        check_speeds(v[:, names.index(SPEED)], "speed")
    lin = [j for j, n in enumerate(names) if is_linear(spec, n)]
    non = [j for j in range(len(names)) if j not in lin]
    if not non:  # one geometry: its model's result as it is (no regathering, real signatures kept real)
        return parametric_model(spec, names).solve(v, count, speed, energies, shapes, method, threads=threads,
                                                   sensitivities=sensitivities, signatures=signatures)  # fmt: skip
    N = v.shape[0]
    out: BatchResult | None = None
    keys = [tuple(row) for row in v[:, non]] if non else [()] * N
    groups: dict[tuple, list[int]] = {}
    for i, k in enumerate(keys):
        groups.setdefault(k, []).append(i)
    lin_names = tuple(names[j] for j in lin)
    for key, rows in groups.items():
        sub = spec.with_fixed({names[j]: x for j, x in zip(non, key)}) if non else spec
        res = parametric_model(sub, lin_names).solve(
            v[rows][:, lin], count, speed, energies, shapes, method, threads=threads, sensitivities=sensitivities, signatures=signatures
        )
        if out is None:
            out = BatchResult(
                names,
                v,
                np.zeros((N, count), dtype=complex),
                {c: np.zeros((N, count)) for c in res.energies},
                np.zeros(N),
                np.zeros(N, dtype=int),
                [None] * N if shapes else None,  # type: ignore[list-item]
                {n: np.full((N, count), np.nan) for n in names if n != SPEED} if sensitivities else None,
            )
        out.eigenvalues[rows] = res.eigenvalues
        if signatures:
            # physical: each geometry has its own compressed basis, but samples the same stations and disks
            s = np.matmul(res.signature_basis, res.signatures)
            if out.signatures is None:
                out.signatures = np.zeros((N,) + s.shape[1:], dtype=complex)
            out.signatures[rows] = s
        if sensitivities and res.d_omega is not None:
            for n, d in res.d_omega.items():
                out.d_omega[n][rows] = d  # type: ignore[index]
        for c, e in res.energies.items():
            if c not in out.energies:
                out.energies[c] = np.zeros((N, count))
            out.energies[c][rows] = e
        out.time_scale[rows] = res.time_scale
        out.rigid_count[rows] = res.rigid_count
        if shapes:
            for k, i in enumerate(rows):
                out.shapes[i] = res.shapes[k]  # type: ignore[index]
    assert out is not None
    if out.signatures is not None and np.all(out.signatures.imag == 0):
        out.signatures = out.signatures.real
    return out
