"""Compressed tracking signatures: the batch engine forms every kinetic-energy signature in the
r <= n coordinates W·q of S = Q·W (``tracking.compress_rows``, Q orthonormal), so MAC, norms and
tracking are those of the physical signatures S·q.  Checked against S·q of the engine's own full
shapes (an independent product: the signatures are formed on block coordinates, never from full
shapes), across models of one drive and across geometries."""

from __future__ import annotations

import resource
import subprocess
import sys

import numpy as np
import pytest

from drivedyn import PRESETS, BasisSizes
from drivedyn.study.batch import SystemSpec, parametric_model, solve_points
from drivedyn.study.sweep import preset_factory, sweep
from drivedyn.study.tracking import compress_rows, find_veerings, mac_matrix, signature_matrix, track, unit_columns

SPUR = PRESETS["spur-ch2"]


def _step_macs(stack) -> np.ndarray:
    """MAC of every mode at point j against every mode at j + 1."""
    return np.stack([mac_matrix(stack[j], stack[j + 1]) for j in range(len(stack) - 1)])


@pytest.mark.parametrize("name", ["spur-ch2", "helical-ch3", "belt-ch4"])
def test_compress_rows_is_an_orthonormal_factorisation(name):
    S = signature_matrix(SystemSpec.of(name).drive())
    Q, W = compress_rows(S)
    assert W.shape[0] <= S.shape[1] and Q.shape == (S.shape[0], W.shape[0])
    np.testing.assert_allclose(Q.T @ Q, np.eye(Q.shape[1]), atol=1e-14)
    np.testing.assert_allclose(Q @ W, S, atol=1e-14 * np.abs(S).max())
    q = np.random.default_rng(0).standard_normal((S.shape[1], 5))
    np.testing.assert_allclose(np.linalg.norm(W @ q, axis=0), np.linalg.norm(S @ q, axis=0), rtol=1e-13)


def test_compress_rows_keeps_blocks_apart():
    # two independent groups of samples: W is block diagonal, the modes of one group are zero
    # in the other's rows (the engine writes only a block's own rows)
    rng = np.random.default_rng(1)
    S = np.zeros((7, 5))
    S[:4, :2] = rng.standard_normal((4, 2))
    S[4:, 2:] = rng.standard_normal((3, 3))
    Q, W = compress_rows(S)
    assert W.shape == (5, 5)
    assert not W[2:, :2].any() and not W[:2, 2:].any()
    np.testing.assert_allclose(Q @ W, S, atol=1e-15)
    # groups put a group's blocks side by side: columns 2… first, then 0…1
    Q, W = compress_rows(S, np.array([1, 1, 0, 0, 0]))
    assert not W[3:, 2:].any() and not W[:3, :2].any()
    np.testing.assert_allclose(Q @ W, S, atol=1e-15)


def test_spur_blocks_gather_their_rows_as_slices():
    pm = parametric_model(SystemSpec.of("spur-ch2"), ("km",))
    pm.solve(np.array([[1e8]]), 40, signatures=True)
    rows = [b.sig_rows for b in pm.blocks(False)]
    assert all(isinstance(r, slice) for r in rows)
    assert sorted((r.start, r.stop) for r in rows) == [(0, 36), (36, 164), (164, 200)]


CASES = {
    # (preset, parameters, points, speed, count, method): every path of the engine
    "spur km secular + fixed blocks": ("spur-ch2", ("km",), np.linspace(0.5e8, 2e8, 9)[:, None], 0.0, 40, "auto"),
    "spur km dense": ("spur-ch2", ("km",), np.linspace(0.5e8, 2e8, 5)[:, None], 0.0, 30, "lapack"),
    "spur K1 Ritz": ("spur-ch2", ("K1",), np.linspace(0.9, 2.1, 5)[:, None], 0.0, 30, "auto"),
    "helical km": ("helical-ch3", ("km",), np.linspace(30e6, 60e6, 5)[:, None], 0.0, 20, "auto"),
    "helical km spinning": ("helical-ch3", ("km", "speed"), np.array([[47e6, 0.2], [30e6, 0.5], [60e6, 1.0]]), 0.0, 16, "auto"),
    "helical speed (Ritz spin)": ("helical-ch3", ("speed",), np.linspace(0.1, 1.0, 4)[:, None], 0.0, 16, "auto"),
    "belt kb with a rebuilt point": ("belt-ch4", ("kb",), np.array([[47e3], [20e3], [0.0]]), 0.0, 8, "auto"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_compressed_signatures_have_the_physical_mac(case):
    name, names, pts, speed, count, method = CASES[case]
    spec = SystemSpec.of(name, basis=BasisSizes(8, 6))
    pm = parametric_model(spec, names)
    res = pm.solve(pts, count, speed, shapes=True, signatures=True, method=method)
    Q = res.signature_basis
    assert Q is pm.signature_basis and res.signatures.shape[1] == Q.shape[1] <= pm.n
    S = signature_matrix(pm.drive)  # the nominal drive's samples and weights, as the engine's
    ref = np.stack([unit_columns(S @ q) for q in res.shapes])
    phys = np.matmul(Q, res.signatures)
    # every mode's physical signature is S·q of its full shape (MAC 1 and the same unit vector up to sign)
    for j in range(len(pts)):
        np.testing.assert_allclose(np.diag(mac_matrix(phys[j], ref[j])), 1.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(res.signatures, axis=1), 1.0, atol=1e-12)
    # and the compressed MAC between points is the physical one
    np.testing.assert_allclose(_step_macs(res.signatures), _step_macs(ref), atol=1e-12)


def test_tracking_on_compressed_signatures_equals_physical():
    """Labels and veerings through the dissertation's K1 veerings (Fig. 2.6), tracked on the
    compressed stack and on its physical expansion: identical."""
    pm = parametric_model(SystemSpec.of("spur-ch2"), ("K1",))
    x = np.linspace(0.9, 2.1, 31)
    res = pm.solve(x[:, None], 40, signatures=True, energies=False)
    F = np.abs(res.eigenvalues.imag)
    phys = np.matmul(res.signature_basis, res.signatures)
    assert res.signatures.shape[1] < phys.shape[1]
    labels = track(res.signatures, F)
    np.testing.assert_array_equal(labels, track(phys, F))
    vc, vp = find_veerings(x, F, labels, res.signatures), find_veerings(x, F, labels, phys)
    assert vc and [(v.branches, v.value, v.gap, v.interval) for v in vc] == [(v.branches, v.value, v.gap, v.interval) for v in vp]
    np.testing.assert_allclose([v.exchange for v in vc], [v.exchange for v in vp], atol=1e-12)


def test_signatures_across_geometries_and_models():
    """A length sweep rebuilds the drive per value, so its signatures come back physical (each
    geometry's own basis expanded); a signature taken from it matches the same mode of a K8 sweep
    at that geometry (another model with another compressed basis), as reproduce/ch2.py uses them."""
    from drivedyn.study.sweep import nominal_value

    basis = BasisSizes(8, 6)
    spec = SystemSpec.of("spur-ch2", basis=basis)
    lengths = spec.nominal("L2") * np.array([1.0, 0.95, 0.9])
    res = solve_points(spec, ("L2",), lengths[:, None], 16, shapes=True, signatures=True)
    assert res.signature_basis is None
    for j, s in enumerate(lengths):
        S = signature_matrix(spec.drive({"L2": float(s)}))
        np.testing.assert_allclose(np.diag(mac_matrix(res.signatures[j], unit_columns(S @ res.shapes[j]))), 1.0, atol=1e-12)
    r_len = sweep(preset_factory(SPUR), "lengths_scale", [1.0, 0.95, 0.9], count=16, basis=basis, progress=False)
    factory = preset_factory(SPUR, lengths_scale=0.9)
    k8 = nominal_value(factory, "K8")
    r_k8 = sweep(factory, "K8", np.sort(np.append(np.linspace(0.8, 1.2, 4) * k8, k8)), count=16, basis=basis, progress=False)
    assert r_len.signature_basis is None and r_k8.signature_basis is not None
    jn = int(np.flatnonzero(r_k8.values == k8)[0])
    f = r_len.frequencies[2]
    np.testing.assert_allclose(r_k8.frequencies[jn], f, rtol=1e-9)
    isolated = np.r_[True, np.diff(f) > 1e-6 * f[-1]] & np.r_[np.diff(f) > 1e-6 * f[-1], True]
    assert isolated.sum() >= 8
    a, b = r_len.physical_signatures(2)[:, :16], r_k8.physical_signatures(jn)[:, :16]
    # (two eigen-solves of one drive: the shapes agree to the eigenvectors' round-off)
    np.testing.assert_allclose(np.diag(mac_matrix(a, b))[isolated], 1.0, atol=1e-9)
    for label in range(2, 17):
        s = r_len.branch_signature(label, 2)
        k = int(np.flatnonzero(r_len.labels_solved[2] == label)[0])
        np.testing.assert_array_equal(s, a[:, k])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc's mallopt")
def test_keep_freed_memory_reuses_freed_stacks():
    """Three 4 MB stacks allocated, filled and freed, five times: by default glibc returns them to the
    system and faults it in again page by page (the cost of a sweep's per-chunk signature stacks);
    after keep_freed_memory() (the command line calls it) the heap's pages are reused."""
    code = """
import resource, sys, numpy as np
from drivedyn.guards import keep_freed_memory
if sys.argv[1] == "keep":
    assert keep_freed_memory()
def stacks():
    f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(5):  # a chunk's stacks: three of 4 MB, filled, then freed together
        a = [np.zeros(2**19) for _ in range(3)]
        for x in a:
            x[:] = 1.0
        del a, x
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0
stacks()
print(stacks())
"""
    faults = {m: int(subprocess.run([sys.executable, "-c", code, m], capture_output=True, text=True, check=True).stdout) for m in ("keep", "default")}
    fresh = 5 * 12 * 2**20 // resource.getpagesize()
    assert faults["keep"] < 0.05 * fresh
    assert faults["default"] > 0.1 * fresh  # (what the call removes: without it the pages come back)
