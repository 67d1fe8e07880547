"""Eigen-solutions: constraint elimination, rigid-body deflation, symmetric and gyroscopic solvers.

The matching conditions C q = 0 are eliminated with an orthonormal null-space basis D of C
(q = D y, eq. 2.56).  The drive's rigid-body rotation (torsion is free at every bearing) is found
explicitly as the null space of K restricted to rigid shaft rotations, reported at zero frequency
and projected out (M-orthogonal complement Z), so it never shows up as a tiny negative eigenvalue.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from ._lazy import LazyModule
from .assemble import Matrices

sla = LazyModule("scipy.linalg")  # imported where a solver below needs it, never by the sweep fast path

__all__ = [
    "Reduction",
    "canonical_degenerate",
    "eigh_pencil",
    "first_order_eig",
    "first_order_eigenvalues",
    "gyroscopic_eig",
    "null_space",
    "reduce",
    "reduced_parts",
    "reduced_stiffness",
    "split_pairs",
    "stiff_springs",
    "strain_energies",
    "symmetric_modes",
]


@dataclass
class Reduction:
    """Maps between full coordinates q and the independent ones: q = T z (T = D·Z)."""

    D: np.ndarray  # null space of the constraints (full → constrained)
    rigid: np.ndarray  # rigid-body modes in full coordinates, mass-normalised (n × r)
    T: np.ndarray  # full coordinates of the deflated elastic subspace (n × m)
    # factors F (K_c = Fᵀ F) of the springs far stiffer than the shafts, by energy category; the
    # last columns of T span their directions (see stiff_springs)
    stiff: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def rigid_count(self) -> int:
        return self.rigid.shape[1]


def eigh_pencil(A: np.ndarray, B: np.ndarray, vectors: bool = True):
    """All eigenpairs of A x = λ B x, B positive definite: λ ascending and X with XᵀBX = I
    (only λ without ``vectors``); LinAlgError where B is not positive definite.

    The algorithm of LAPACK's dsygvd (scipy.linalg.eigh(A, B)): B = L Lᵀ, the symmetric eigh
    (divide and conquer, as dsyevd) of L⁻¹ A L⁻ᵀ, x = L⁻ᵀ y; in numpy, so that the study fast
    paths import no scipy.  L⁻¹ is one LU solve (numpy has no triangular solve), backward stable
    alike; agreement with dsygvd is tested (tests/test_lean_imports.py).
    """
    L = np.linalg.cholesky(B)
    Li = np.linalg.solve(L, np.eye(L.shape[0]))
    C = Li @ A @ Li.T
    if not vectors:
        return np.linalg.eigvalsh(C)
    w, Y = np.linalg.eigh(C)
    return w, Li.T @ Y


def null_space(A: np.ndarray, rcond: float = 1e-12) -> np.ndarray:
    """Orthonormal basis of the null space of A by the SVD, as scipy.linalg.null_space (same
    LAPACK driver, gesdd, and rank rule s > rcond·max s), in numpy."""
    _, s, vh = np.linalg.svd(A, full_matrices=True)
    rank = int(np.sum(s > rcond * s.max())) if s.size else 0
    return vh[rank:].T.conj()


def _null_space(A: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of a wide matrix A (r × n, full row rank, r ≪ n).

    A complete QR of Aᵀ costs O(n²r), where an SVD-based null space would compute all n right
    singular vectors.  The rows (matching conditions of distinct disks, rigid modes) are
    independent by construction; the rank is still checked.
    """
    r = A.shape[0]
    Q, R = np.linalg.qr(A.T, mode="complete")
    d = np.abs(np.diag(R))
    if d.size and d.min() <= 1e-12 * d.max():
        return null_space(A, rcond=1e-12)  # dependent rows: fall back to the SVD
    return Q[:, r:]


def _rigid_candidates(mats: Matrices) -> np.ndarray:
    """Rigid rotation of each shaft about its axis (θ ≡ 1 on all its segments)."""
    disc = mats.disc
    cols = []
    for segs in disc.segments:
        h = np.zeros(disc.n)
        for seg in segs:
            h[seg.slices["theta"]] = seg.bases["theta"].constant_coefficients()
        cols.append(h)
    return np.array(cols).T


def _bending_candidates(mats: Matrices) -> tuple[np.ndarray, list[tuple[int, str, str]]]:
    """Rigid bending motions w = 1 and w = x of each shaft and plane that its bases can represent
    exactly (none where a rigid bearing clamps an end, only w = x beside a pin): (n × c, labels)."""
    disc = mats.disc
    cols, labels = [], []
    for i, segs in enumerate(disc.segments):
        if any(b.clamps for b in (disc.system.shafts[i].left_bearing, disc.system.shafts[i].right_bearing) if b is not None):
            continue  # a clamped end holds every rigid bending motion
        for f in ("u", "v"):
            h = np.zeros((disc.n, 2))  # w = 1 (φ = 0) and w = x (φ = 1)
            exact = np.ones(2, dtype=bool)
            for seg in segs:
                for fld in (f, "phi_" + f):
                    if fld not in seg.bases:
                        continue
                    b = seg.bases[fld]
                    x, w = b.quadrature
                    t = np.column_stack([np.ones_like(x), x] if fld == f else [np.zeros_like(x), np.ones_like(x)]) * np.sqrt(w)[:, None]
                    A = b.values(x) * np.sqrt(w)[:, None]
                    c, *_ = np.linalg.lstsq(A, t, rcond=None)
                    exact &= np.linalg.norm(A @ c - t, axis=0) <= 1e-8 * np.maximum(np.linalg.norm(t, axis=0), 1e-300)
                    h[seg.slices[fld]] = c
            for j, kind in enumerate(("translation", "tilt")):
                if exact[j]:
                    cols.append(h[:, j])
                    labels.append((i, f, kind))
    return (np.array(cols).T if cols else np.zeros((disc.n, 0))), labels


def check_supported(mats: Matrices) -> None:
    """Refuse a drive with a rigid bending motion that no spring resists (a mechanism).

    Such a motion (a shaft on one bearing without tilt stiffness swinging about it, say) makes K
    singular: the solvers would fail with a bare "not positive definite", or return a zero
    frequency made of round-off.  Each candidate's stiffness is taken from the springs' factors
    and the matrix is scaled by its diagonal, so very stiff and very soft supports are told
    apart from a missing one.
    """
    H, labels = _bending_candidates(mats)
    if not labels:
        return
    kb = sum(H.T @ (A @ H) for c, A in mats.K_parts.items() if c not in mats.factors)
    for F in mats.factors.values():
        FH = F @ H
        kb += FH.T @ FH
    for _, _, b, rows in mats.supports:  # bearings by coefficients: their softest direct stiffness
        if b.kind == "coefficients":
            k = np.array([min(b.coefficients.kxx), min(b.coefficients.kyy)]) / mats.disc.scales.translational_stiffness
            FH = (np.sqrt(k)[:, None] * rows) @ H
            kb += FH.T @ FH
    d = np.diag(kb).copy()
    # round-off is relative to the shafts' own stiffness (springs are >= 1e-12 of it, check_scales)
    shaft = max((float(np.abs(A).max()) for c, A in mats.K_parts.items() if c.startswith(("bending", "torsion"))), default=1.0)
    free = d <= 1e-13 * shaft * np.sum(H**2, axis=0)
    if not free.any():
        s = 1.0 / np.sqrt(d)
        w, v = np.linalg.eigh(kb * s[:, None] * s[None, :])
        if w[0] > 1e-14:
            return
        free = np.abs(v[:, 0]) ** 2 > 0.1
    i, f, kind = labels[int(np.flatnonzero(free)[0])]
    shaft = mats.disc.system.shafts[i]
    from .errors import InputError

    plane = "coupled" if f == "v" else "uncoupled"
    raise InputError(f"shafts.{shaft.name}", "bearings",
                     f"supported against rigid motion: its bearings and couplings leave a rigid {kind} in the {plane} plane "
                     "with no stiffness (add a bearing, a tilt_stiffness or a rigid bearing)")  # fmt: skip


def reduce(mats: Matrices, K: np.ndarray | None = None) -> Reduction:
    """Eliminate the constraints and deflate the rigid-body modes (a drive with a bending mechanism is refused)."""
    check_supported(mats)
    n = mats.disc.n
    C = mats.constraints
    D = _null_space(C) if C.size else np.eye(n)
    K = mats.K if K is None else K
    cand = _rigid_candidates(mats)
    kc = cand.T @ K @ cand
    w, v = np.linalg.eigh(kc)
    # A rigid rotation stores no strain energy.  Only the coupling springs see rigid rotations
    # (torsion strain of a constant twist is exactly zero), so a combination is rigid when its
    # energy is round-off relative to the couplings' own scale; when nothing couples the
    # rotations at all (kc is round-off relative to K), every shaft rotation is rigid.
    # (the scale is that of the coordinates the rotations move: a stiff bearing spring, which
    # acts on bending coordinates only, must not make the couplings look like round-off)
    on = np.flatnonzero(np.any(cand != 0, axis=1))
    k_scale = np.abs(K[np.ix_(on, on)]).max(initial=0.0) * max(float(np.max(np.sum(cand**2, axis=0))), 1.0)
    w_max = max(float(w.max()), 0.0)
    null = v if w_max <= 1e-13 * k_scale else v[:, w <= 1e-9 * w_max]
    rigid = cand @ null
    if rigid.shape[1]:
        mr = rigid.T @ mats.M @ rigid
        lw, lv = np.linalg.eigh(mr)
        rigid = rigid @ lv / np.sqrt(lw)
        ry = D.T @ rigid  # rigid modes satisfy the constraints exactly, so D Dᵀ rigid = rigid
        Md = D.T @ mats.M @ D
        Z = _null_space(ry.T @ Md)
        T = D @ Z
    else:
        T = D
    stiff = stiff_springs(mats)
    if stiff:
        T = _separate(T, np.vstack(list(stiff.values())))
    return Reduction(D, rigid, T, stiff)


#: a spring category whose stiffness exceeds this multiple of the shafts' is kept apart (see stiff_springs)
STIFF_RATIO = 1e4


def stiff_springs(mats: Matrices) -> dict[str, np.ndarray]:
    """Factors F (K_c = Fᵀ F) of the spring categories far stiffer than the shafts.

    A spring of stiffness k ≫ the shafts' (a bearing of 1e13 N/m on a steel shaft) added to K as
    it stands spreads k over every coordinate it touches; the round-off ε·k of that sum then
    swamps the shafts' own stiffness, and the lowest frequencies come out wrong (even falling as
    k rises).  Kept as factors, the springs can be added in coordinates where they act on a few
    directions of their own (:func:`_separate`): there the stiff block and the rest are graded,
    the Cholesky factorisation resolves both, and the result stays exact for any k, the clamped
    limit included.  A category is taken only when its assembled factor reproduces it (a part
    added otherwise, e.g. a cross-coupled bearing, is left as it is).
    """
    shaft = max((float(np.abs(A).max()) for c, A in mats.K_parts.items() if c.startswith(("bending", "torsion"))), default=0.0)
    out = {}
    for c, F in mats.factors.items():
        A = mats.K_parts.get(c)
        if A is None or not np.abs(A).max(initial=0.0) > STIFF_RATIO * shaft:
            continue
        if np.abs(F.T @ F - A).max() <= 1e-12 * np.abs(A).max():
            out[c] = F
    return out


def _separate(T: np.ndarray, F: np.ndarray) -> np.ndarray:
    """T turned so that its last columns are the singular directions of the spring factors F T.

    In those coordinates the springs' stiffness is diagonal (the squared singular values), each
    direction graded on its own, so that a soft spring among stiff ones (a mesh beside stiff
    bearings) is not swamped by them either.
    """
    _, s, vt = np.linalg.svd(F @ T, full_matrices=True)
    rank = int(np.sum(s > 1e-13 * s[0])) if s.size else 0
    if rank == 0:
        return T
    return T @ np.hstack([vt[rank:].T, vt[:rank].T])


def reduced_parts(mats: Matrices, red: Reduction, T: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """Tᵀ K_c T per energy category (T: red.T by default), stiff springs from their factors.

    Formed from the assembled matrix, a stiff part carries the round-off ε·k into every entry,
    which would swamp the energy of the other directions; from its factor F it is (FT)ᵀ(FT).
    """
    T = red.T if T is None else T
    out = {}
    for c, A in mats.K_parts.items():
        F = red.stiff.get(c)
        if F is None:
            out[c] = T.T @ A @ T
        else:
            FT = F @ T
            out[c] = FT.T @ FT
    return out


def reduced_stiffness(mats: Matrices, red: Reduction) -> np.ndarray:
    """Tᵀ K T with the stiff springs added from their factors, so that no round-off of theirs reaches the rest."""
    T = red.T
    if not red.stiff:
        return T.T @ mats.K @ T
    soft = [A for c, A in mats.K_parts.items() if c not in red.stiff]
    K = T.T @ sum(soft) @ T if soft else np.zeros((T.shape[1],) * 2)
    for F in red.stiff.values():
        FT = F @ T
        K += FT.T @ FT
    return K


def strain_energies(mats: Matrices, red: Reduction, shapes: np.ndarray) -> dict[str, np.ndarray]:
    """Time-averaged strain energy ½·Re(q̄ᵀ K_c q) per category of full-coordinate shapes (columns)."""
    out = {}
    for c, A in mats.K_parts.items():
        F = red.stiff.get(c)
        if F is None:
            out[c] = 0.5 * np.sum((shapes.conj() * (A @ shapes)).real, axis=0)
        else:
            out[c] = 0.5 * np.sum(np.abs(F @ shapes) ** 2, axis=0)
    return out


def symmetric_modes(M: np.ndarray, K: np.ndarray, count: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Lowest eigenpairs of K x = ω² M x with K positive definite, mass-normalised: (ω², X).

    The energy-orthonormal bases make K well conditioned (cond ≈ 1e3) while M's condition number
    grows with the basis size, so K is the matrix to factor: the problem is solved as
    L⁻¹ M L⁻ᵀ y = (ω² + s)⁻¹ y with K + sM = L Lᵀ, whose largest eigenvalues are the lowest
    frequencies.  The absolute error of that eigenvalue is ε·max (ω² + s)⁻¹, so a near-singular K
    (a very soft mesh, say) would cost every other mode a relative ε·ω_k²/ω_soft²; when the
    lowest modes span more than six decades, the solve is repeated with the shift s at their
    geometric mean, which bounds that loss by ε·sqrt(ω_k²/ω_soft²).
    """
    m = M.shape[0]
    count = m if count is None else min(count, m)

    def solve(shift: float) -> tuple[np.ndarray, np.ndarray]:
        try:
            L = np.linalg.cholesky(K + shift * M if shift else K)
        except np.linalg.LinAlgError:
            from .errors import InputError

            raise InputError("system", "stiffness matrix", "positive definite: some motion of the drive is held by no spring "
                             "(a mechanism), or its supports are too soft beside the shafts to resolve") from None  # fmt: skip
        Li = sla.solve_triangular(L, np.eye(m), lower=True)
        mu, Y = sla.eigh(Li @ M @ Li.T, subset_by_index=(m - count, m - 1))
        mu, Y = mu[::-1], Y[:, ::-1]
        return 1.0 / mu - shift, Li.T @ Y / np.sqrt(mu)

    w2, X = solve(0.0)
    k = min(count, 40) - 1
    if k > 0 and w2[0] > 0 and w2[k] > 1e6 * w2[0]:
        w2, X = solve(float(np.sqrt(w2[0] * w2[k])))
    return w2, X


def canonical_degenerate(w2: np.ndarray, X: np.ndarray, P: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """Mass-normalised modes X with every degenerate group rotated to one deterministic basis.

    Where eigenvalues agree to ``rtol`` (relative; degenerate to round-off, e.g. the u/v bending pair
    of a shaft with a mid-span disk) any orthonormal rotation of the group's vectors is an equally
    valid solution, and LAPACK returns one that depends on round-off: a u/v pair prints splits such
    as 0.71/0.29.  Each group is rotated to the basis that diagonalises the projection Xᵍᵀ P Xᵍ
    (P symmetric, e.g. the stiffness of the uncoupled plane), so a u/v pair reads 0.0/1.0 exactly;
    members in ascending order of their P-energy, each with its largest entry positive.  Rotations
    inside a group keep Xᵀ M X = I and K X = M X diag(ω²), so frequencies, energies sums and
    responses are unchanged.
    """
    X = X.copy()
    n = w2.size
    j = 0
    while j < n:
        k = j + 1
        while k < n and abs(w2[k] - w2[j]) <= rtol * max(abs(w2[j]), abs(w2[k]), 1e-300):
            k += 1
        if k - j > 1:
            g = X[:, j:k]
            _, Q = np.linalg.eigh(g.T @ P @ g)  # ascending P-energy
            g = g @ Q
            big = np.argmax(np.abs(g), axis=0)
            X[:, j:k] = g * np.sign(g[big, np.arange(g.shape[1])])
        j = k
    return X


def gyroscopic_eig(M: np.ndarray, G: np.ndarray, K: np.ndarray, *, participation: bool = False) -> tuple[np.ndarray, ...]:
    """Eigen-solution of M q̈ + G q̇ + K q = 0 in first-order form.

    State x = [q; q̇], A ẋ + B x = 0 with A = diag(K, M) symmetric and B = [[0, −K], [K, G]].
    Works on stacks (leading batch dimensions).  Returns eigenvalues λ (…, 2m), right
    eigenvectors V (…, 2m, 2m) and left eigenvectors W with W V = I, so that the modal expansion
    x = Σ v_k (w_k·x) needs no further normalisation.  With ``participation`` a fourth array P
    (…, 2m, m) maps a generalised force f (M q̈ + G q̇ + K q = f) to the modal participations
    c = P f = W [0; M⁻¹f] of the state equation ẋ = −A⁻¹B x + [0; M⁻¹f], without forming M⁻¹.

    With G skew and K positive definite (every undamped non-spinning or inertial-frame drive after
    rigid-body deflation) the system is stable and the problem is Hermitian: with A = C Cᵀ,
    i·C⁻¹BC⁻ᵀ has real eigenvalues ω (λ = iω) and orthonormal eigenvectors, i.e. ⟨Aφ̄, φ⟩ = 1.
    Otherwise (the rotating-frame model beyond a critical speed, or G with a damping part) the
    pencil (−B, A) is solved as a generalized eigenproblem (QZ, scipy.linalg.eig(a, b) on
    LAPACK's ggev).  M is never inverted: its
    condition number grows with the basis (5e9 … 9e12 at 12 … 30 functions), and ẋ = −A⁻¹B x
    with M⁻¹ explicit loses that many digits in the damped roots (relative errors 1e-7 in the
    decay rate of a lightly damped mode, where QZ keeps 1e-11; tests/test_damped.py).  The
    left eigenvectors u (uᴴ(λA + B) = 0) are A-bi-orthogonal to V; W = (UᴴAV)⁻¹UᴴA = V⁻¹,
    which also covers exactly repeated roots (the u/v planes of an isotropic rotor), where
    UᴴAV is block diagonal rather than diagonal.
    """
    m = M.shape[-1]
    shape = np.broadcast_shapes(M.shape, G.shape, K.shape)
    M, G, K = (np.broadcast_to(a, shape) for a in (M, G, K))
    B = np.zeros(shape[:-2] + (2 * m, 2 * m))
    B[..., :m, m:] = -K
    B[..., m:, :m] = K
    B[..., m:, m:] = G
    A = np.zeros_like(B)
    A[..., :m, :m] = K
    A[..., m:, m:] = M
    LK = None
    # the Hermitian form needs G skew (gyroscopic); a damping part (dampers) makes it general
    if np.allclose(G, -np.swapaxes(G, -1, -2), rtol=0.0, atol=1e-13 * max(float(np.abs(G).max(initial=0.0)), 1e-300)):
        try:
            LK = np.linalg.cholesky(K)
        except np.linalg.LinAlgError:
            LK = None
    if LK is not None:
        LM = np.linalg.cholesky(M)
        Ci = np.zeros_like(B)
        eye = np.eye(m)
        Ci[..., :m, :m] = np.linalg.solve(LK, eye)
        Ci[..., m:, m:] = np.linalg.solve(LM, eye)
        S = Ci @ B @ np.swapaxes(Ci, -1, -2)
        mu, Zv = np.linalg.eigh(1j * S)  # iS Hermitian; S z = −λ z gives λ = iμ
        lam = 1j * mu
        V = np.swapaxes(Ci, -1, -2) @ Zv
        Vh = np.swapaxes(V.conj(), -1, -2)
        W = Vh @ A
        return (lam, V, W, Vh[..., m:]) if participation else (lam, V, W)
    lam = np.empty(shape[:-2] + (2 * m,), dtype=complex)
    V = np.empty(B.shape, dtype=complex)
    W = np.empty(B.shape, dtype=complex)
    P = np.empty(shape[:-2] + (2 * m, m), dtype=complex)
    for idx in np.ndindex(*shape[:-2]):
        a, b, force_rows = _first_order_pencil(M[idx], G[idx], K[idx])
        lam[idx], U, V[idx] = sla.eig(-b, a, left=True, right=True)
        Uh = U.conj().T
        N = Uh @ a @ V[idx]  # block diagonal (diagonal for simple roots)
        W[idx] = np.linalg.solve(N, Uh @ a)
        P[idx] = np.linalg.solve(N, Uh[:, force_rows])
    return (lam, V, W, P) if participation else (lam, V, W)


def _first_order_pencil(M: np.ndarray, D: np.ndarray, K: np.ndarray) -> tuple[np.ndarray, np.ndarray, slice]:
    """(A, B, force rows) of one first-order pencil λA + B (state [q; q̇]) that never inverts M:
    A = diag(K, M), B = [[0, −K], [K, D]] (:func:`gyroscopic_eig`), a force f entering as [0; f];
    where K is singular (a rotating-frame critical speed) the companion pencil [[D, M], [M, 0]],
    [[K, 0], [0, −M]] of the same state, which stays regular, f entering as [f; 0].  K's
    conditioning is LAPACK's estimate (gecon on its LU factors, 1-norm) rather than an SVD."""
    m = M.shape[-1]
    z = np.zeros((m, m))
    try:
        with warnings.catch_warnings():  # an exactly singular K is what the estimate is for
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            lu = sla.lu_factor(K, check_finite=False)
        rcond = sla.get_lapack_funcs("gecon", (lu[0],))(lu[0], np.linalg.norm(K, 1), norm="1")[0]
    except (sla.LinAlgError, ValueError):
        rcond = 0.0
    if rcond > 1e-10:
        return np.block([[K, z], [z, M]]), np.block([[z, -K], [K, D]]), slice(m, None)
    return np.block([[D, M], [M, z]]), np.block([[K, z], [z, -M]]), slice(None, m)


def first_order_eig(M: np.ndarray, D: np.ndarray, K: np.ndarray, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Eigenvalues λ (…, 2m) and, with ``vectors``, the displacement part q (…, m, 2m) of the right
    eigenvectors of M q̈ + D q̇ + K q = 0 (stacks allowed), by QZ on a pencil that never inverts M
    (:func:`_first_order_pencil`).  No left eigenvectors: what a modal solve (frequencies, damping,
    shapes) needs, about half the cost of :func:`gyroscopic_eig`'s general branch."""
    m = M.shape[-1]
    shape = np.broadcast_shapes(M.shape, D.shape, K.shape)
    M, D, K = (np.broadcast_to(a, shape) for a in (M, D, K))
    lam = np.empty(shape[:-2] + (2 * m,), dtype=complex)
    Q = np.empty(shape[:-2] + (m, 2 * m), dtype=complex) if vectors else None
    for idx in np.ndindex(*shape[:-2]):
        a, b, _ = _first_order_pencil(M[idx], D[idx], K[idx])
        if not vectors:
            lam[idx] = sla.eigvals(-b, a, check_finite=False)
            continue
        lam[idx], V = sla.eig(-b, a, check_finite=False)
        Q[idx] = V[:m]  # both pencils' states are [q; q̇]
    return lam, Q


def normalise_modes(M: np.ndarray, K: np.ndarray, Q: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Displacements Q (…, m, k) of first-order modes λ (…, k) scaled to ⟨A φ̄, φ⟩ = 1 with
    A = diag(K, M), i.e. |λ|²·q̄ᵀMq + q̄ᵀKq = 1, where that is positive; else to unit M-norm
    (a mode at λ ≈ 0 of a K that is not positive definite)."""
    b = np.einsum("...ik,...ik->...k", Q.conj(), M @ Q).real
    a = np.abs(lam) ** 2 * b + np.einsum("...ik,...ik->...k", Q.conj(), K @ Q).real  # Re: K's skew part drops out
    ok = a > 1e-12 * np.abs(b).max(axis=-1, keepdims=True)
    return Q / np.sqrt(np.where(ok, a, b))[..., None, :]


def first_order_eigenvalues(M: np.ndarray, D: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Eigenvalues only of M q̈ + D q̇ + K q = 0 (stacks allowed), by QZ on the pencil of
    :func:`gyroscopic_eig` (M never inverted; no eigenvectors: several times cheaper)."""
    return first_order_eig(M, D, K, vectors=False)[0]


def split_pairs(lam: np.ndarray, rtol: float | None = None) -> np.ndarray:
    """Indices of one representative per ± pair, ordered by frequency |Im λ|.

    The eigenvalues of a real first-order problem of size 2m describe m modes: for λ = σ ± iω
    the representative has Im λ > 0; a real pair ±σ (divergence, frequency zero) is represented
    by +σ; a flutter quadruple ±σ ± iω gives two entries (growth +σ and −σ); two real decay
    rates (an overdamped mode) give the slower one; roots damped beyond ζ = 1/√2 are listed after every
    oscillating mode.  The rule is a count, not a cut: the m
    eigenvalues of largest Im λ are kept (Im λ within round-off of zero counted as zero, ties by
    the larger real part), so a mode of low frequency beside very high ones (the slow
    precession of a fast spinning disk) is never dropped, whatever the spread of the spectrum.
    Round-off is ``rtol`` × max |λ| (default 64·ε, the backward error of the eigen-solvers).
    """
    lam = np.asarray(lam)
    m = lam.size // 2
    scale = max(float(np.abs(lam).max(initial=0.0)), 1e-300)
    tol = (64 * np.finfo(float).eps if rtol is None else rtol) * scale
    im = np.where(np.abs(lam.imag) <= tol, 0.0, lam.imag)
    keep = np.lexsort((-lam.real, -im))[:m]
    # order by frequency; the two members of a flutter pair (equal frequency up to round-off)
    # growing first
    freq = im[keep]
    # a decaying root damped beyond ζ = 1/√2 (|σ| > ω: an overdamped mode, e.g. a high mode under
    # internal damping, which spin gives a small frequency) comes after every oscillating one; a
    # growing one (divergence) stays where its frequency puts it
    over = (lam.real[keep] < 0) & (-lam.real[keep] > freq)
    order = np.lexsort((-lam.real[keep], freq, over))
    out = keep[order]
    f = freq[order]
    for i in range(out.size - 1):
        if abs(f[i + 1] - f[i]) <= 1e-9 * max(abs(f[i]), tol) and lam.real[out[i + 1]] > lam.real[out[i]]:
            out[i], out[i + 1] = out[i + 1], out[i]
    return out
