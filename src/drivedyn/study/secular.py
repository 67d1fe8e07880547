"""Exact eigenpairs of a block whose stiffness moves by a rank-one term: the secular equation.

A mesh stiffness acts along one line of action, a belt span spring along one span, a bearing
spring in one direction: in a block whose mass no parameter moves, such a parameter changes
the stiffness by ρ·v vᵀ (``rank_one`` detects it numerically from the block's derivative).
With the nominal block decomposed once, K0 Φ = M0 Φ Λ, ΦᵀM0Φ = I, every point is

    Φᵀ K(p) Φ = Λ + ρ z zᵀ,   z = Φᵀ v,   ρ = Δp·s,

and its eigenvalues are the roots of the secular equation f(μ) = 1/ρ + Σ z_i²/(λ_i − μ) = 0,
one in each interval between consecutive poles λ_i (interlacing: for ρ > 0 root j lies in
(λ_j, λ_j+1), the last in (λ_n, λ_n + ρ‖z‖²); ρ < 0 is the mirror image).  The eigenvector is
y = (Λ − μ)⁻¹ z, x = Φ y.  This is not an approximation: it is the algorithm of LAPACK's
divide-and-conquer (dlaed4), here vectorised over points × modes with numpy.

Poles with z_i = 0 (modes the term does not touch) and repeated poles (rotated so that all but
one member has z_i = 0) are deflated once, from the model alone: their eigenpairs do not move.
Each root is found relative to its nearer pole (τ = μ − λ_origin, differences λ_i − λ_origin
formed exactly), which keeps λ_i − μ and hence the eigenvector accurate to round-off even for
roots a hair from a pole; the iteration is Li's "middle way" (a two-pole rational model of
each side of the root, matched in value and slope), quadratically convergent, safeguarded by
bisection of the interlacing bracket, stopped by dlaed4's test (|f| within its rounding bound).
Where the term is stiff against the poles (a mesh spring: ρ‖z‖² ≫ λ), it starts from the
roots' limits as ρ → ∞ (the roots of Σ z_i²/(λ_i − μ), found once per call) and the series
in 1/ρ from there: 1–2 evaluations of f per root instead of 3–7.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..solve import eigh_pencil

#: a derivative is rank one when its other eigenvalues are below this fraction of the largest
RANK_TOL = 1e-12
#: z_i below this fraction of max |z| is a mode the term does not touch (deflated)
ZERO_TOL = 1e-13
#: poles closer than this (relative) are one repeated eigenvalue (rotated, all but one deflated)
REPEAT_TOL = 1e-13
#: iterations of the root finder (quadratic convergence: 1–3 evaluations are typical from the starts used)
MAXIT = 40

_EPS = np.finfo(float).eps


@dataclass
class RankOne:
    """A block's nominal decomposition with the rank-one derivative K_j = s·v vᵀ in its modes.

    ``Phi`` (n, n) are the nominal modes, M0-orthonormal, columns rotated inside repeated
    eigenvalues; the derivative in these coordinates is s·u uᵀ with ``u`` = Φᵀv; ``moving`` the
    indices with u_i ≠ 0 (the secular poles, ascending), ``still`` the deflated ones (eigenpairs
    that do not move: u_i at round-off, and the members of a repeated eigenvalue after the first)."""

    term: int
    s: float
    lam: np.ndarray
    Phi: np.ndarray
    u: np.ndarray
    moving: np.ndarray
    still: np.ndarray
    trace_K0: float
    trace_Kj: float
    trace_M: float


def rank_one(M0: np.ndarray, K0: np.ndarray, Kj: np.ndarray, term: int) -> RankOne | None:
    """The secular form of a block, or None where K_j is not rank one or K0 not positive definite."""
    w, u = np.linalg.eigh(0.5 * (Kj + Kj.T))
    big = int(np.argmax(np.abs(w)))
    if w[big] == 0.0 or np.sort(np.abs(w))[-2] > RANK_TOL * abs(w[big]):
        return None
    v = u[:, big]
    # M x = μ K0 x with K0 factored (dsygvd's algorithm, as the dense path, batch._sygvd): the
    # lowest eigenvalues, the ones asked for, carry relative accuracy
    try:
        mu, X = eigh_pencil(M0, K0)
    except np.linalg.LinAlgError:
        return None
    if mu[0] <= 0:
        return None
    mu, X = mu[::-1], X[:, ::-1]
    # unit M-norm and the Rayleigh quotients as the eigenvalues: the K-factored solve leaves a
    # high mode's eigenvalue ε·λ/λ_1 off (5e10 across the belt drive's block), its quotient only
    # the square of the vector's error (the off-diagonal remainders of ΦᵀKΦ, ΦᵀMΦ act at second order)
    Phi = X / np.sqrt(np.einsum("ik,ik->k", X, M0 @ X))
    lam = np.einsum("ik,ik->k", Phi, K0 @ Phi)
    order = np.argsort(lam, kind="stable")  # (quotients of a near-repeated pair may swap)
    lam, Phi = lam[order], Phi[:, order]
    # verify the decomposition once (LAPACK's, but nothing is assumed): backward errors of the
    # pairs and M-orthonormality (the high modes carry ε·λ/λ_1 of the K-factored solve, as dense)
    MP = M0 @ Phi
    nK, nM = np.linalg.norm(K0, 2), np.linalg.norm(M0, 2)
    berr = np.linalg.norm(K0 @ Phi - MP * lam, axis=0) / ((nK + lam * nM) * np.linalg.norm(Phi, axis=0))
    if berr.max() > 1e-12 or np.abs(Phi.T @ MP - np.eye(lam.size)).max() > 1e-6:
        return None
    # the term in these coordinates: s·u uᵀ, u = Φᵀv.  (A two-sided form s·w uᵀ with M0Φw = v, exact
    # for a Φ that is not quite M-orthonormal, was tried: w inherits cond(M0Φ) and a flexible
    # bearing's lowest frequency moved by 5e-10 against a fresh Drive; the symmetric form: 2e-14)
    u = Phi.T @ v
    umax = np.abs(u).max()
    # repeated poles: a reflection inside each group leaves u on its first member only; the
    # others' eigenpairs do not move
    i = 0
    n = lam.size
    head = np.arange(n)
    while i < n:
        k = i + 1
        while k < n and lam[k] - lam[i] <= REPEAT_TOL * lam[k]:
            k += 1
        if k - i > 1:
            g = u[i:k]
            nz = np.linalg.norm(g)
            if nz > ZERO_TOL * umax:
                h = g.copy()
                h[0] += np.copysign(nz, g[0])
                Q = np.eye(k - i) - 2.0 * np.outer(h, h) / (h @ h)  # symmetric, orthogonal
                Phi[:, i:k] = Phi[:, i:k] @ Q
                u[i:k] = Q @ g
                u[i + 1 : k] = 0.0
                lam[i:k] = lam[i:k].mean()
                head[i + 1 : k] = i
        i = k
    first = head == np.arange(n)
    untouched = np.abs(u) <= ZERO_TOL * umax  # u_i at round-off: the pair does not move
    moving = np.flatnonzero(~untouched & first)
    still = np.flatnonzero(untouched | ~first)
    return RankOne(term, float(w[big]), lam, Phi, u, moving, still, float(np.trace(K0)), float(np.trace(Kj)), float(np.trace(M0)))


def secular_roots(
    d: np.ndarray, z2: np.ndarray, rho: np.ndarray, count: int, vectors: bool = True
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """The ``count`` lowest eigenvalues of diag(d) + ρ z zᵀ for many ρ ≠ 0 (d ascending, z² > 0).

    Returns (μ (P, count) ascending, 1/δ (P, count, m) with δ_i = d_i − μ formed accurately (None
    unless ``vectors``), relative residual (P, count): |f(μ)| over the sum of the magnitudes of
    its terms, i.e. the relative change of the secular equation's terms that makes μ an exact
    root; NaN where the iteration did not converge (the caller solves such points otherwise)).
    """
    P, m = rho.size, d.size
    c = min(count, m)
    neg = rho < 0

    def side(at, flip: bool):
        if not flip:
            return _roots(d, z2, rho[at], np.arange(c), vectors)
        # ρ < 0: the roots of −diag(d) + |ρ| z zᵀ, negated (the mirror image); wanted are its highest
        x, y, s = _roots(-d[::-1], z2[::-1], -rho[at], m - 1 - np.arange(c), vectors)
        return -x, None if y is None else -y[:, :, ::-1], s

    if not neg.any() or neg.all():  # one orientation: its arrays as they are
        return side(slice(None), bool(P and neg.all()))
    mu, rd, res = np.empty((P, c)), np.empty((P, c, m)) if vectors else None, np.empty((P, c))
    for flip in (False, True):
        at = np.flatnonzero(neg == flip)
        mu[at], y, res[at] = side(at, flip)
        if rd is not None:
            rd[at] = y
    return mu, rd, res


def _roots(D: np.ndarray, Z: np.ndarray, r: np.ndarray, J: np.ndarray, vectors: bool) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """The roots of 1/r + Σ Z_i/(D_i − μ) (r > 0) in the intervals (D_J, D_J+1) of the lower poles
    ``J`` (the last, J = m − 1, in (D_m−1, D_m−1 + r ΣZ)), at every r: (μ, 1/δ, residual) as
    :func:`secular_roots`.  Every root is one row of the (P·c, ·) arrays, point-major."""
    P, m, c = r.size, D.size, J.size
    q = np.tile(np.arange(c), P)  # the root of each row
    inv_r = np.repeat(1.0 / r, c)
    Jr = J[q]
    last = Jr == m - 1
    Jn = np.minimum(J + 1, m - 1)
    Dj, Dn = D[J][q], D[Jn][q]
    zj, zn = Z[J][q], np.where(last, 0.0, Z[Jn][q])
    gap = np.where(last, np.repeat(r * Z.sum(), c), Dn - Dj)
    # origin: the pole nearer the root, by the sign of f at the middle of the interval; the first
    # guess solves the equation with the two poles of the interval exact and the others' sum
    # frozen at the middle (LAPACK dlaed4).  The sum at the middle of an inner interval does not
    # depend on r: formed once per root, not per point
    mid = Dj + 0.5 * gap
    with np.errstate(divide="ignore", invalid="ignore"):
        inner = J < m - 1
        t_mid = np.zeros(c)
        t_mid[inner] = (Z / (D - (D[J] + 0.5 * (D[Jn] - D[J]))[inner, None])).sum(axis=1)
        t_mid = t_mid[q]
        if last.any():
            t_mid[last] = (Z / (D - mid[last, None])).sum(axis=1)
        near = zj / (Dj - mid) + np.where(last, 0.0, zn / (Dn - mid))
    f_mid = inv_r + t_mid
    upper = (f_mid < 0) & ~last
    O = np.where(upper, Jr + 1, Jr)
    DO = D[O]
    lo = np.where(upper, -0.5 * gap, 0.0)
    hi = np.where(upper, 0.0, np.where(last, gap, 0.5 * gap))
    # the two-pole guess: w + zj/(aj − τ) + zn/(an − τ) = 0 with aj, an the poles from the origin
    aj, an = np.where(upper, -gap, 0.0), np.where(upper, 0.0, gap)
    with np.errstate(divide="ignore", invalid="ignore"):
        w = f_mid - near
        # w (aj − τ)(an − τ) + zj (an − τ) + zn (aj − τ) = 0: w τ² − A τ + B = 0
        A = w * (aj + an) + zj + zn
        B = w * aj * an + zj * an + zn * aj
        disc = np.sqrt(np.abs(A * A - 4.0 * w * B))
        den = A + np.copysign(disc, A)
        g1, g2 = den / (2.0 * w), 2.0 * B / den
        guess = np.where((g2 > lo) & (g2 < hi), g2, g1)
    if inner.any() and np.all(np.isfinite(r)):  # (r = ∞ is the limits' own call)
        # a stiff term (r large against the poles: a mesh spring): each inner root lies just
        # below its limit μ∞ as r → ∞ (a root of g(μ) = Σ Z_i/(D_i − μ), from the poles alone,
        # formed once per call); to second order in 1/r from there, g'Δ + ½g''Δ² = −1/r, where
        # that series converges fast (its second term under 1 % of the first)
        lim, g1, h = np.full(c, np.nan), np.full(c, np.nan), np.full(c, np.nan)
        lim[inner], g1[inner], h[inner] = _limits(D.tobytes(), Z.tobytes(), J[inner].tobytes())
        d1 = -inv_r / g1[q]
        corr = h[q] * d1 / g1[q]
        series = (lim[q] - DO) + d1 * (1.0 - corr)
        use = (np.abs(corr) < 0.01) & (series > lo) & (series < hi)
        guess = np.where(use, series, guess)
    tau = np.where(np.isfinite(guess) & (guess > lo) & (guess < hi), guess, 0.5 * (lo + hi))
    # ψ (the poles at or below the lower one, ≤ 0) and φ (above) split at J: the columns where the
    # split varies between roots are the narrow band ``nb`` of c poles (the lowest c for the lowest
    # roots, the highest c for the highest); the rest lie wholly on one side (``wide``)
    nb = slice(0, c) if J[0] == 0 else slice(m - c, m)
    wide = slice(c, m) if J[0] == 0 else slice(0, m - c)
    band = np.arange(m)[nb]
    Lz = np.where(band[None, :] <= J[:, None], Z[nb], 0.0)  # (c, c): the band's ψ weights per root
    Rz = Z[nb] - Lz
    Zw = Z[wide]
    R = q.size
    rows = np.arange(R)
    rd_out = np.empty((R, m)) if vectors else None  # 1/δ at each converged root (NaN: not converged)
    res = np.full(R, np.nan)
    act = rows
    buf = np.empty((R, m))
    for _ in range(MAXIT if R else 0):
        n = act.size
        ta = tau[act]
        # δ_i = (D_i − D_origin) − τ: the difference to the origin first (the same rounding at
        # every iteration), then the reciprocals, in place.  Only row-wise numpy sums below (no
        # BLAS: its kernels round a row by its place in the stack), so that a point gets the same
        # bits in any chunk of points
        rd = np.subtract(D, DO[act, None], out=buf[:n])
        rd -= ta[:, None]
        np.reciprocal(rd, out=rd)
        qa = q[act]
        ein = np.einsum
        pb, qb = ein("rk,rk->r", rd[:, nb], Lz[qa]), ein("rk,rk->r", rd[:, nb], Rz[qa])
        pw = ein("rk,k->r", rd[:, wide], Zw)
        rd2 = rd * rd
        dpb, dqb = ein("rk,rk->r", rd2[:, nb], Lz[qa]), ein("rk,rk->r", rd2[:, nb], Rz[qa])
        dpw = ein("rk,k->r", rd2[:, wide], Zw)
        psi, phi, dpsi, dphi = (pb, qb + pw, dpb, dqb + dpw) if J[0] == 0 else (pb + pw, qb, dpb + dpw, dqb)
        ir = inv_r[act]
        f = ir + psi + phi
        # LAPACK dlaed4's bound on the rounding error of f, and its test
        err = 8.0 * (phi - psi) + ir + np.abs(ta) * (dpsi + dphi)
        ok = np.abs(f) <= _EPS * err
        if ok.any():
            idx = act[ok]
            if vectors:
                rd_out[idx] = rd[ok]
            # the residual: |f| relative to the sum of its terms' magnitudes
            res[idx] = np.abs(f[ok]) / (ir[ok] + phi[ok] - psi[ok])
            keep = ~ok
            act, f, ta, dpsi, dphi = act[keep], f[keep], ta[keep], dpsi[keep], dphi[keep]
            if not act.size:
                break
        lo[act] = np.where(f < 0, ta, lo[act])
        hi[act] = np.where(f > 0, ta, hi[act])
        la = last[act]
        a = aj[act] - ta  # δ_j and δ_j+1 at τ
        b = an[act] - ta
        # middle way: ψ ≈ cψ + s/δ_j, φ ≈ cφ + S/δ_j+1, matched in value and slope at τ
        s, S = a * a * dpsi, np.where(la, 0.0, b * b * dphi)
        cc = f - a * dpsi - np.where(la, 0.0, b * dphi)
        with np.errstate(divide="ignore", invalid="ignore"):
            # c η² − A η + B = 0 for the step η (B = δ_j δ_j+1 f); one root lies in (δ_j, δ_j+1)
            A = cc * (a + b) + s + S
            B = a * b * f
            disc = np.sqrt(np.abs(A * A - 4.0 * cc * B))
            den = A + np.copysign(disc, A)
            e1, e2 = den / (2.0 * cc), 2.0 * B / den
            eta = np.where((e2 > a) & (e2 < b), e2, e1)
            eta = np.where(la, a + s / cc, eta)  # one pole: c + s/(δ_j − η) = 0
        new = ta + eta
        inside = np.isfinite(new) & (new > lo[act]) & (new < hi[act])
        tau[act] = np.where(inside, new, 0.5 * (lo[act] + hi[act]))
    if vectors:
        rd_out[act] = np.nan  # (the rows left: not converged)
    return (DO + tau).reshape(P, c), None if rd_out is None else rd_out.reshape(P, c, m), res.reshape(P, c)


@lru_cache(maxsize=64)
def _limits(D: bytes, Z: bytes, J: bytes) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """μ∞ of the roots of :func:`_roots` with lower poles J as r → ∞, and g' and ½g'' of
    g(μ) = Σ Z_i/(D_i − μ) there (NaN where not converged).  From the poles alone: kept for the
    next chunk of points (by value; the same bits as solving again)."""
    D_, Z_, J_ = np.frombuffer(D), np.frombuffer(Z), np.frombuffer(J, dtype=np.intp)
    x, y, _ = _roots(D_, Z_, np.array([np.inf]), J_, True)
    return x[0], np.einsum("rm,m->r", y[0] ** 2, Z_), np.einsum("rm,m->r", y[0] ** 3, Z_)


def _moving_needed(ro: RankOne, count: int) -> int:
    """How many of the moving roots can be among the lowest ``count`` eigenvalues at any ρ: the
    q-th (0-based) is at least the moving pole q − 1 (interlacing, both signs of ρ), so it is not
    needed once ``count − q`` deflated eigenvalues lie strictly below that pole."""
    d, still = ro.lam[ro.moving], ro.lam[ro.still]
    for q in range(1, min(count, d.size)):
        if np.sum(still < d[q - 1]) >= count - q:
            return q
    return min(count, d.size)


def solve(ro: RankOne, rho: np.ndarray, count: int, vectors: bool = True) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """The ``count`` lowest eigenpairs of Λ + ρ w uᵀ at each ρ: (ω² (P, count), Y (P, n, count)
    in the coordinates of ``ro.Phi`` (unit Euclidean norm, not yet M-normalised: see
    ParametricModel._secular_points; None unless ``vectors``), relative residual (P, count), NaN
    where not converged).

    ρ = 0 returns the nominal pairs."""
    P, n = rho.size, ro.lam.size
    mv, st = ro.moving, ro.still
    c = _moving_needed(ro, count)
    k_st = min(count, st.size)
    w_s = np.broadcast_to(ro.lam[mv[:c]], (P, c)).copy()
    y = None  # the moving pairs' vectors on the moving poles (the others have u_i = 0)
    res_s = np.zeros((P, c))
    zero = rho == 0
    idx = np.flatnonzero(~zero)
    if c and idx.size:
        mu, rd, res = secular_roots(ro.lam[mv], ro.u[mv] ** 2, rho[idx], c, vectors)
        w_s[idx], res_s[idx] = mu, res
        if vectors:
            # eigenvectors y_i = u_i/(λ_i − μ)
            rd *= ro.u[mv]
            rd /= np.sqrt(np.einsum("pcm,pcm->pc", rd, rd))[:, :, None]
            if idx.size == P:
                y = rd
            else:
                y = np.zeros((P, c, mv.size))
                y[idx] = rd
    if vectors and y is None:
        y = np.zeros((P, c, mv.size))
    if vectors and zero.any():
        y[np.flatnonzero(zero)[:, None], np.arange(c), np.arange(c)] = 1.0
    # the deflated pairs do not move; the lowest ``count`` of both sets, in the order of a stable
    # sort of [moving, deflated] (ties: the moving pair first), placed straight into position
    lam_st = ro.lam[st[:k_st]]
    pos_m = np.arange(c) + np.searchsorted(lam_st, w_s, side="left")
    pos_s = np.arange(k_st) + np.sum(w_s[:, :, None] <= lam_st, axis=1)
    # the pairs past ``count`` at every point are dropped (both sets ascend: the kept are prefixes);
    # those that only some points keep go to spare columns at the others, cut off below
    count = min(count, c + k_st)
    qm, qs = np.sum(pos_m < count, axis=1), np.sum(pos_s < count, axis=1)  # qm + qs = count
    cm, ks = int(qm.max(initial=0)), int(qs.max(initial=0))
    pos_m, pos_s = pos_m[:, :cm], pos_s[:, :ks]
    q = np.arange(cm)
    pos_m = np.where(q < qm[:, None], pos_m, count + q - qm[:, None])
    i = np.arange(ks)
    pos_s = np.where(i < qs[:, None], pos_s, count + (cm - qm)[:, None] + i - qs[:, None])
    width = cm + ks
    w, res = np.empty((P, width)), np.zeros((P, width))
    np.put_along_axis(w, pos_m, w_s[:, :cm], axis=1)
    np.put_along_axis(w, pos_s, np.broadcast_to(lam_st[:ks], (P, ks)), axis=1)
    np.put_along_axis(res, pos_m, res_s[:, :cm], axis=1)
    if not vectors:
        return w[:, :count], None, res[:, :count]
    Y = np.zeros((P, n, width))
    p = np.arange(P)[:, None]
    Y[p[:, :, None], mv[None, :, None], pos_m[:, None, :]] = np.swapaxes(y[:, :cm], 1, 2)
    Y[p, st[None, :ks], pos_s] = 1.0
    if width > count:
        Y = np.ascontiguousarray(Y[:, :, :count])
    return w[:, :count], Y, res[:, :count]
