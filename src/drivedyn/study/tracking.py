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
from scipy.optimize import linear_sum_assignment

__all__ = ["Veering", "find_veerings", "mac_matrix", "signature", "signature_matrix", "track", "unit_columns"]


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
        for fld, w in (("u", wa), ("v", wa), ("theta", wj)):
            parts.append(w * drive.disc.field_values(q, i, fld, x))
        for d in system.disks_on(shaft.name):
            r = drive.disc.disk_rows(d)
            parts.append(np.sqrt(d.mass / sc.mass) * np.vstack([r["uc"], r["vc"]]))
            parts.append(np.sqrt(d.diametral_inertia_uncoupled / sc.inertia) * r["psi"][None, :])
            parts.append(np.sqrt(d.diametral_inertia_coupled / sc.inertia) * r["gamma"][None, :])
            parts.append(np.sqrt(d.polar_inertia / sc.inertia) * r["theta"][None, :])
    return np.vstack(parts)


def unit_columns(s: np.ndarray) -> np.ndarray:
    """Columns scaled to unit norm along axis −2 (zero columns left as they are)."""
    norms = np.linalg.norm(s, axis=-2, keepdims=True)
    return s / np.where(norms > 0, norms, 1.0)


def signature(modes, stations: int = 48) -> np.ndarray:
    """Kinetic-energy-weighted samples of every mode: array (n_samples, n_modes), unit norm."""
    return unit_columns(signature_matrix(modes.drive, stations) @ modes.shapes)


def mac_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """MAC_ij = |a_iᴴ b_j|² / (|a_i|²|b_j|²) between the columns of a and b."""
    num = np.abs(a.conj().T @ b) ** 2
    den = np.outer(np.sum(np.abs(a) ** 2, axis=0), np.sum(np.abs(b) ** 2, axis=0))
    return num / np.where(den > 0, den, 1.0)


def track(signatures: list[np.ndarray], frequencies: np.ndarray, frequency_weight: float = 0.1) -> np.ndarray:
    """Follow modes through a sweep by shape similarity.

    Parameters
    ----------
    signatures:
        One (n_samples, n_modes) array per sweep point (modes in sorted order).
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
    """
    freqs = np.asarray(frequencies, dtype=float)
    npts, nm = freqs.shape
    labels = np.zeros((npts, nm), dtype=int)
    labels[0] = np.arange(1, nm + 1)
    prev_sig, prev_f, prev_lab = signatures[0], freqs[0], labels[0]
    for j in range(1, npts):
        mac = mac_matrix(prev_sig, signatures[j])
        scale = np.maximum(np.abs(prev_f)[:, None], 1e-12)
        jump = np.abs(freqs[j][None, :] - prev_f[:, None]) / scale
        rows, cols = linear_sum_assignment(-(mac - frequency_weight * np.minimum(jump, 1.0)))
        lab = np.zeros(nm, dtype=int)
        lab[cols] = prev_lab[rows]
        labels[j] = lab
        # the branch's latest shape is the reference for the next step
        order = np.argsort(lab)
        prev_sig, prev_f, prev_lab = signatures[j][:, order], freqs[j][order], lab[order]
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
    # minimum on either side (or the sweep ends)
    lo = np.zeros(jj.size, dtype=int)
    hi = np.full(jj.size, npts - 1)
    t = np.arange(npts)
    for s in range(0, jj.size, 1024):  # candidates in slabs: (slab, points) booleans at a time
        c = slice(s, s + 1024)
        j = jj[c][:, None]
        wide = gaps[:, pp[c]].T >= 3 * gaps[jj[c], pp[c]][:, None]  # never at j itself (the gap there is > 0)
        lo[c] = np.maximum(np.where(wide & (t < j), t, -1).max(axis=1), 0)
        hi[c] = np.minimum(np.where(wide & (t > j), t, npts).min(axis=1), npts - 1)
    a, b = a_idx[pp], b_idx[pp]
    # (candidates, samples): branch a's and b's signatures at the window's ends
    sa0, sb0, sa1, sb1 = sig[lo, :, order[lo, a]], sig[lo, :, order[lo, b]], sig[hi, :, order[hi, a]], sig[hi, :, order[hi, b]]

    def mac(u, v):
        den = np.sum(np.abs(u) ** 2, axis=1) * np.sum(np.abs(v) ** 2, axis=1)
        return np.abs(np.sum(u.conj() * v, axis=1)) ** 2 / np.where(den > 0, den, 1.0)

    cross = mac(sa0, sb1) + mac(sb0, sa1)
    keep = mac(sa0, sa1) + mac(sb0, sb1)
    exch = cross / np.maximum(cross + keep, 1e-300)
    for c in np.flatnonzero(exch >= min_exchange):
        j, pair = int(jj[c]), int(pp[c])
        gap, mean = gaps[:, pair], means[:, pair]
        rel = gap[j] / max(mean[j], 1e-300)
        out.append(Veering((int(a[c]) + 1, int(b[c]) + 1), float(x[j]), float(gap[j]), float(rel), (float(x[lo[c]]), float(x[hi[c]])),
                           float(exch[c])))  # fmt: skip
    return sorted(out, key=lambda v: v.value)
