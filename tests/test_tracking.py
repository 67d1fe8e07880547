"""Mode tracking and veering detection (drivedyn.study.tracking) against plain reference
implementations written here: one Hungarian assignment per step, one window search per candidate."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from drivedyn.study import tracking


def reference_track(sigs, freqs, w=0.1):
    """One linear_sum_assignment per step on the branch-ordered previous modes (no shortcut)."""
    npts, nm = freqs.shape
    labels = np.zeros((npts, nm), dtype=int)
    labels[0] = np.arange(1, nm + 1)
    prev_s, prev_f = sigs[0], freqs[0]
    for j in range(1, npts):
        mac = tracking.mac_matrix(prev_s, sigs[j])
        jump = np.abs(freqs[j][None, :] - prev_f[:, None]) / np.maximum(np.abs(prev_f)[:, None], 1e-12)
        rows, cols = linear_sum_assignment(-(mac - w * np.minimum(jump, 1.0)))
        labels[j, cols] = rows + 1
        order = np.argsort(labels[j])
        prev_s, prev_f = sigs[j][:, order], freqs[j][order]
    return labels


def crossing_sweep(npts=60, nm=6, samples=40, seed=3, degenerate=False):
    """Branches with fixed random shapes (slowly rotating) whose frequencies cross; sorted per point."""
    rng = np.random.default_rng(seed)
    base = np.linalg.qr(rng.standard_normal((samples, nm)))[0]
    p = np.linspace(0, 1, npts)
    f = np.array([1 + k + (1.5 - 3 * (k % 2)) * p * (k in (1, 2)) for k in range(nm)]).T  # branches 2 and 3 cross
    if degenerate:
        f[:, 5] = f[:, 4]  # an exactly repeated pair: ties in the frequency term
    sigs, freqs = [], []
    for j in range(npts):
        rot = np.eye(nm)
        c, s = np.cos(0.3 * p[j]), np.sin(0.3 * p[j])
        rot[:2, :2] = [[c, -s], [s, c]]  # branches 1, 2 rotate into each other slowly
        shapes = base @ rot
        order = np.argsort(f[j], kind="stable")
        sigs.append(shapes[:, order])
        freqs.append(f[j, order])
    return np.array(sigs), np.array(freqs), f


def test_track_equals_one_assignment_per_step():
    sigs, freqs, _ = crossing_sweep()
    got = tracking.track(sigs, freqs)
    assert np.array_equal(got, reference_track(list(sigs), freqs))
    assert np.array_equal(tracking.track(list(sigs), freqs), got)  # a list of arrays as well
    # branch 2 falls below branch 1 and branch 3 climbs above branch 4: both keep their identity
    assert got[-1].tolist() == [2, 1, 4, 3, 5, 6]


def test_track_ties_go_to_the_assignment_solver():
    """Identical shapes and frequencies (no strict best match): still an optimal assignment, the
    same as the reference's."""
    sigs, freqs, _ = crossing_sweep(degenerate=True)
    sigs[:, :, 5] = sigs[:, :, 4]
    got = tracking.track(sigs, freqs)
    assert np.array_equal(got, reference_track(list(sigs), freqs))
    assert all(sorted(row) == list(range(1, 7)) for row in got)


def test_track_complex_signatures():
    sigs, freqs, _ = crossing_sweep()
    z = sigs * np.exp(1j * np.linspace(0, 2, sigs.shape[2]))[None, None, :]  # a phase per mode: MAC unchanged
    assert np.array_equal(tracking.track(z, freqs), reference_track(list(z), freqs))


def veering_sweep(npts=201, jitter=1e-13, seed=0):
    """A 2-dof veering (K = [[p, c], [c, 1]], M = I) beside a pair whose gap is constant up to
    round-off noise (many shallow local minima, none a veering)."""
    rng = np.random.default_rng(seed)
    p = np.linspace(0.5, 1.5, npts)
    c = 0.02
    freqs, sigs = [], []
    for x in p:
        lam, vec = np.linalg.eigh(np.array([[x, c], [c, 1.0]]))
        f = list(np.sqrt(lam)) + list(3.0 + np.array([0.0, 0.1]) + jitter * rng.standard_normal(2))
        s = np.zeros((4, 4))
        s[:2, :2] = vec
        s[2, 2] = s[3, 3] = 1.0
        freqs.append(f)
        sigs.append(s)
    freqs, sigs = np.array(freqs), np.array(sigs)
    return p, freqs, tracking.track(sigs, freqs), sigs


def reference_veerings(x, F, labels, sigs, rel, min_exchange):
    """Every interior gap minimum, its window searched point by point, its exchange from MACs."""
    order = np.argsort(labels, axis=1)
    f = np.take_along_axis(F, order, axis=1)
    npts, nm = f.shape
    out = []
    for a in range(nm):
        for b in range(a + 1, nm):
            g, m = np.abs(f[:, a] - f[:, b]), 0.5 * (f[:, a] + f[:, b])
            for j in range(1, npts - 1):
                if not (g[j] <= g[j - 1] and g[j] < g[j + 1] and 1e-9 * m[j] < g[j] <= rel * m[j]):
                    continue
                lo = max([t for t in range(j) if g[t] >= 3 * g[j]], default=0)
                hi = min([t for t in range(j + 1, npts) if g[t] >= 3 * g[j]], default=npts - 1)

                def s(t, k):
                    return sigs[t][:, order[t, k]]

                def mac(u, v):
                    return float(tracking.mac_matrix(u[:, None], v[:, None])[0, 0])

                cross = mac(s(lo, a), s(hi, b)) + mac(s(lo, b), s(hi, a))
                keep = mac(s(lo, a), s(hi, a)) + mac(s(lo, b), s(hi, b))
                e = cross / max(cross + keep, 1e-300)
                if e >= min_exchange:
                    out.append(((a + 1, b + 1), float(x[j]), (float(x[lo]), float(x[hi])), e))
    return sorted(out, key=lambda v: v[1])


@pytest.mark.parametrize("min_exchange", [0.6, 0.0])
def test_find_veerings_equals_a_search_per_candidate(min_exchange):
    x, F, labels, sigs = veering_sweep()
    got = tracking.find_veerings(x, F, labels, sigs, 0.15, min_exchange)
    ref = reference_veerings(x, F, labels, sigs, 0.15, min_exchange)
    assert len(got) == len(ref)
    for v, (br, val, interval, e) in zip(sorted(got, key=lambda v: (v.value, v.branches)), sorted(ref, key=lambda r: (r[1], r[0]))):
        assert (v.branches, v.value, v.interval) == (br, val, interval)
        assert v.exchange == pytest.approx(e, abs=1e-12)
    if min_exchange > 0:  # the one true veering: closest near p = 1, characters exchanged
        (v,) = got
        assert v.branches == (1, 2) and abs(v.value - 1.0) < 0.01 and v.exchange > 0.85
    else:  # the noisy pair's shallow minima are all there, with the whole sweep as window
        noisy = [v for v in got if v.branches == (3, 4)]
        assert len(noisy) > 10 and all(v.interval == (x[0], x[-1]) and v.exchange < 1e-6 for v in noisy)
