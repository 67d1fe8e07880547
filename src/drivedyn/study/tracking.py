"""Mode tracking by shape similarity (MAC) and detection of veering.

Modes at successive points of a sweep are matched by the modal assurance criterion of their
*kinetic-energy signatures*: each field sampled at fixed relative stations along every shaft and
weighted by the square root of its inertia, plus the disk motions weighted the same way.  A
signature is a physical quantity, so it can be compared across changes of geometry (shaft
lengths, disk positions) that change the discretisation itself.

Veering: two tracked branches approach to a non-zero minimum gap and exchange character — the
shape of branch a before the closest approach resembles branch b after it, and vice versa.
A crossing (zero gap, characters kept) is not a veering.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Veering", "compress_rows", "find_veerings", "mac_matrix", "signature", "signature_matrix", "track", "unit_columns"]


def signature_matrix(drive, stations: int = 48) -> np.ndarray:
    """The linear map from full coordinates q to kinetic-energy-weighted samples (n_samples, n).

    Each field sampled at fixed relative stations along every shaft and weighted by the square
    root of its inertia, plus the disk motions weighted the same way (see :func:`signature`).
    """
    system, sc = drive.system, drive.scales
    q = np.eye(drive.disc.n)
    xi = (np.arange(stations) + 0.5) / stations
    parts = []
    for i, shaft in enumerate(system.shafts):
        x = xi * shaft.length / sc.length
        dx = shaft.length / sc.length / stations
        wa = np.sqrt(shaft.mass_per_length / sc.mass_per_length * dx)
        wj = np.sqrt(shaft.polar_inertia_per_length / (sc.mass_per_length * sc.length**2) * dx)
        for fld, w in (("u", wa), ("v", wa), ("theta", wj)) + ((("axial", wa),) if drive.disc.has_axial(i) else ()):
            parts.append(w * drive.disc.field_values(q, i, fld, x))
        for d in system.disks_on(shaft.name):
            r = drive.disc.disk_rows(d)
            parts.append(np.sqrt(d.mass / sc.mass) * np.vstack([r["uc"], r["vc"]]))
            parts.append(np.sqrt(d.diametral_inertia_uncoupled / sc.inertia) * r["psi"][None, :])
            parts.append(np.sqrt(d.diametral_inertia_coupled / sc.inertia) * r["gamma"][None, :])
            parts.append(np.sqrt(d.polar_inertia / sc.inertia) * r["theta"][None, :])
            if drive.disc.has_axial(i):
                parts.append(np.sqrt(d.mass / sc.mass) * r["axial"][None, :])
    return np.vstack(parts)


def compress_rows(S: np.ndarray, groups: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """S = Q·W with orthonormal columns Q (samples, r) and W (r, n), r <= n: a thin QR of each
    connected block of S's non-zeros (the samples of a field see only that field's coordinates),
    so W keeps S's block structure and a mode's signature W·q has non-zeros only in the blocks of
    the coordinates it moves.  Because QᵀQ = I, (W·a)ᴴ(W·b) = (S·a)ᴴ(S·b) for every a, b: MAC and
    norms of the r-row signatures W·q are those of the physical ones S·q = Q·(W·q).

    ``groups`` (a label per column, e.g. the invariant block of each coordinate) orders the blocks
    of W's rows by the smallest label among their columns, so that a group's rows are contiguous."""
    m, n = S.shape
    nz = S != 0
    root = np.arange(n)  # union-find of the columns: two columns sampled by one row are joined

    def find(c: int) -> int:
        while root[c] != c:
            root[c] = root[root[c]]
            c = int(root[c])
        return c

    for row in nz:
        cols = np.flatnonzero(row)
        if cols.size:
            r0 = find(int(cols[0]))
            for c in cols[1:]:
                root[find(int(c))] = r0
    comp = np.array([find(c) for c in range(n)])
    roots = sorted(set(comp.tolist()))  # (an order fixed by S and the groups alone; not np.unique, which imports numpy.ma)
    if groups is not None:  # a group's blocks side by side
        roots.sort(key=lambda c: (int(np.min(groups[comp == c])), int(np.flatnonzero(comp == c)[0])))
    Qs, Ws = [], []
    for c in roots:
        cols = np.flatnonzero(comp == c)
        rows = np.flatnonzero(nz[:, cols].any(axis=1))
        if rows.size == 0:  # coordinates no sample sees
            continue
        q, w = np.linalg.qr(S[np.ix_(rows, cols)])
        Q = np.zeros((m, q.shape[1]))
        Q[rows] = q
        W = np.zeros((q.shape[1], n))
        W[:, cols] = w
        Qs.append(Q)
        Ws.append(W)
    if not Qs:
        return np.zeros((m, 0)), np.zeros((0, n))
    return np.hstack(Qs), np.vstack(Ws)


def unit_columns(s: np.ndarray) -> np.ndarray:
    """Columns scaled to unit norm along axis −2 (zero columns left as they are)."""
    s = np.asarray(s)
    # (einsum: no |s|² temporary the size of s; stacks of signatures are ~100 MB in a long sweep)
    sq = np.einsum("...ij,...ij->...j", s.conj(), s).real if np.iscomplexobj(s) else np.einsum("...ij,...ij->...j", s, s)
    norms = np.sqrt(sq)[..., None, :]
    return s / np.where(norms > 0, norms, 1.0)


def signature(modes, stations: int = 48) -> np.ndarray:
    """Kinetic-energy-weighted samples of every mode: array (n_samples, n_modes), unit norm."""
    return unit_columns(signature_matrix(modes.drive, stations) @ modes.shapes)


def mac_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """MAC_ij = |a_iᴴ b_j|² / (|a_i|²|b_j|²) between the columns of a and b."""
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    return num / np.where(den > 0, den, 1.0)


def _step_gains(signatures, freqs: np.ndarray, frequency_weight: float, slab: int = 256) -> np.ndarray:
    """Matching gains of every step j−1 → j at once, (n_points − 1, n_modes, n_modes), both in
    sorted order: MAC of the signatures minus ``frequency_weight`` × the relative frequency jump
    (capped at 1).  One batched product per slab of points instead of one small product per step."""
    npts, nm = freqs.shape
    out = np.empty((npts - 1, nm, nm))
    for s in range(0, npts - 1, slab):
        e = min(s + slab, npts - 1)
        ab = np.asarray(signatures[s : e + 1])  # points s … e
        if np.iscomplexobj(ab):
            sq = np.einsum("psi,psi->pi", ab.conj(), ab).real
            num = np.abs(np.matmul(np.swapaxes(ab[:-1].conj(), 1, 2), ab[1:])) ** 2
        else:  # real signatures (non-spinning drives): no conjugate copies
            sq = np.einsum("psi,psi->pi", ab, ab)
            num = np.square(np.matmul(np.swapaxes(ab[:-1], 1, 2), ab[1:]))
        # MAC − weight × min(jump, 1), the same operations in place (one temporary, not seven)
        tmp = np.multiply(sq[:-1, :, None], sq[1:, None, :])
        tmp[~(tmp > 0)] = 1.0
        mac = np.divide(num, tmp, out=num)
        fa, fb = freqs[s:e], freqs[s + 1 : e + 1]
        jump = np.abs(np.subtract(fb[:, None, :], fa[:, :, None], out=tmp), out=tmp)
        np.divide(jump, np.maximum(np.abs(fa), 1e-12)[:, :, None], out=jump)
        np.minimum(jump, 1.0, out=jump)
        np.subtract(mac, np.multiply(frequency_weight, jump, out=jump), out=out[s:e])
    return out


def track(signatures: list[np.ndarray] | np.ndarray, frequencies: np.ndarray, frequency_weight: float = 0.1) -> np.ndarray:
    """Follow modes through a sweep by shape similarity.

    Parameters
    ----------
    signatures:
        One (n_samples, n_modes) array per sweep point (modes in sorted order), or one array
        (n_points, n_samples, n_modes).
    frequencies:
        (n_points, n_modes) sorted frequencies.
    frequency_weight:
        Weight of the relative frequency jump in the matching cost; it only breaks near-ties (e.g.
        exactly degenerate pairs, whose shapes are arbitrary within the pair).

    Returns
    -------
    labels : (n_points, n_modes) int
        ``labels[j, k]`` is the branch (1-based: the sorted rank at the first point) that sorted
        mode k at point j belongs to.

    Each step is the assignment of the modes at point j−1 to those at j that maximises the summed
    gain (MAC minus the weighted frequency jump).  Where every mode's best match is strictly
    better than its second best and no two modes share a best match, that row-wise choice *is*
    the unique optimal assignment (each term is at its maximum), so only the other steps call
    the Hungarian solver (``scipy.optimize.linear_sum_assignment``, imported only then).
    """
    freqs = np.asarray(frequencies, dtype=float)
    npts, nm = freqs.shape
    labels = np.zeros((npts, nm), dtype=int)
    labels[0] = np.arange(1, nm + 1)
    if npts < 2:
        return labels
    gain = _step_gains(signatures, freqs, frequency_weight)
    best = np.argmax(gain, axis=2)  # (steps, nm): best match at j of sorted mode i at j − 1
    top2 = np.partition(gain, nm - 2, axis=2)[:, :, -2:] if nm > 1 else None  # second largest, largest
    strict = np.ones(npts - 1, dtype=bool) if top2 is None else np.all(top2[:, :, 1] > top2[:, :, 0], axis=1)
    perm = np.all(np.sort(best, axis=1) == np.arange(nm), axis=1)
    easy = strict & perm
    for j in range(1, npts):
        if easy[j - 1]:
            labels[j, best[j - 1]] = labels[j - 1]
            continue
        from scipy.optimize import linear_sum_assignment

        order = np.argsort(labels[j - 1])  # rows in branch order, as the solver has always seen them
        rows, cols = linear_sum_assignment(-gain[j - 1][order])
        labels[j, cols] = labels[j - 1, order[rows]]
    return labels


@dataclass(frozen=True)
class Veering:
    """Two tracked branches that approach and exchange character."""

    branches: tuple[int, int]  # tracked labels
    value: float  # parameter value of the closest approach
    gap: float  # minimum frequency gap there
    relative_gap: float  # gap / mean frequency
    interval: tuple[float, float]  # parameter range over which the exchange happens
    exchange: float  # 0 (characters kept) … 1 (characters fully exchanged)

    def to_dict(self) -> dict:
        return {
            "branches": list(self.branches),
            "value": self.value,
            "gap": self.gap,
            "relative_gap": self.relative_gap,
            "interval": list(self.interval),
            "exchange": self.exchange,
        }


def _branch_arrays(labels: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Reorder (n_points, n_modes, ...) sorted-mode data into tracked-branch order."""
    order = np.argsort(labels, axis=1)
    idx = order.reshape(order.shape + (1,) * (values.ndim - 2))
    return np.take_along_axis(values, idx, axis=1)


def find_veerings(
    parameter: np.ndarray,
    frequencies: np.ndarray,
    labels: np.ndarray,
    signatures: list[np.ndarray] | np.ndarray,
    max_relative_gap: float = 0.05,
    min_exchange: float = 0.6,
) -> list[Veering]:
    """Veerings between tracked branches of a sweep.

    A pair of branches veers when their gap has an interior local minimum that is small
    (≤ ``max_relative_gap`` of their mean frequency) but not a crossing, and the shapes exchange
    across it: with window ends − and + (where the gap has grown to three times its minimum, or
    the sweep ends), exchange = [MAC(a−, b+) + MAC(b−, a+)] / [that + MAC(a−, a+) + MAC(b−, b+)].
    """
    x = np.asarray(parameter, dtype=float)
    f = _branch_arrays(labels, np.asarray(frequencies, dtype=float))
    order = np.argsort(labels, axis=1)  # order[j, b]: the sorted column of branch b at point j
    sig = np.asarray(signatures)  # (pts, samples, modes), sorted; only the windows' ends are read
    npts, nm = f.shape
    out: list[Veering] = []
    if npts < 3:
        return out
    # candidate closest approaches of every pair at once: small interior local minima of the gap
    a_idx, b_idx = np.triu_indices(nm, 1)
    gaps = np.abs(f[:, a_idx] - f[:, b_idx])  # (pts, pairs)
    means = 0.5 * (f[:, a_idx] + f[:, b_idx])
    inner = gaps[1:-1]
    is_min = (inner <= gaps[:-2]) & (inner < gaps[2:])
    small = (inner <= max_relative_gap * means[1:-1]) & (inner > 1e-9 * means[1:-1])
    jj, pp = np.nonzero(is_min & small)
    if jj.size == 0:
        return out
    jj = jj + 1
    # the window around each closest approach: out to where the gap has grown to three times its
    # minimum on either side (or the sweep ends).  Round-off makes many shallow "minima" in pairs
    # whose gap hardly moves; their gap never triples, so their window is the whole sweep, known
    # without a search
    lo = np.zeros(jj.size, dtype=int)
    hi = np.full(jj.size, npts - 1)
    t = np.arange(npts)
    grows = np.flatnonzero(3 * gaps[jj, pp] <= gaps.max(axis=0)[pp])
    for s in range(0, grows.size, 1024):  # candidates in slabs: (slab, points) booleans at a time
        c = grows[s : s + 1024]
        j = jj[c][:, None]
        wide = gaps[:, pp[c]].T >= 3 * gaps[jj[c], pp[c]][:, None]  # never at j itself (the gap there is > 0)
        lo[c] = np.maximum(np.where(wide & (t < j), t, -1).max(axis=1), 0)
        hi[c] = np.minimum(np.where(wide & (t > j), t, npts).min(axis=1), npts - 1)
    a, b = a_idx[pp], b_idx[pp]
    # the exchange depends only on the pair and the window's ends: once per distinct window
    keys, inverse = np.unique(np.column_stack([lo, hi, pp]), axis=0, return_inverse=True)
    ulo, uhi, ua, ub = keys[:, 0], keys[:, 1], a_idx[keys[:, 2]], b_idx[keys[:, 2]]
    # (windows, samples): branch a's and b's signatures at the window's ends
    sa0, sb0 = sig[ulo, :, order[ulo, ua]], sig[ulo, :, order[ulo, ub]]
    sa1, sb1 = sig[uhi, :, order[uhi, ua]], sig[uhi, :, order[uhi, ub]]

    def mac(u, v):
        den = np.sum(np.abs(u) ** 2, axis=1) * np.sum(np.abs(v) ** 2, axis=1)
        return np.abs(np.sum(u.conj() * v, axis=1)) ** 2 / np.where(den > 0, den, 1.0)

    cross = mac(sa0, sb1) + mac(sb0, sa1)
    keep = mac(sa0, sa1) + mac(sb0, sb1)
    exch = (cross / np.maximum(cross + keep, 1e-300))[inverse.ravel()]
    for c in np.flatnonzero(exch >= min_exchange):
        j, pair = int(jj[c]), int(pp[c])
        gap, mean = gaps[:, pair], means[:, pair]
        rel = gap[j] / max(mean[j], 1e-300)
        out.append(Veering((int(a[c]) + 1, int(b[c]) + 1), float(x[j]), float(gap[j]), float(rel), (float(x[lo[c]]), float(x[hi[c]])),
                           float(exch[c])))  # fmt: skip
    return sorted(out, key=lambda v: v.value)
