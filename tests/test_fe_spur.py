"""Chapter 2 (spur pair, disks mid-span, clamped-clamped shafts) against an independent FE model.

The FE reference (tests/fe_reference.py) is first checked against exact characteristic-equation
solutions; then drivedyn's global-basis model is compared with it at nominal data and at several
other parameter sets: the first 30 frequencies to a relative 1e-6 and the modal energy fractions
of the seven Table 2.4 categories to 1e-4 absolute (summed over degenerate clusters).
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from fe_reference import (
    RefDisk,
    RefShaft,
    RefSystem,
    beam_disk_frequencies,
    clamped_beam_roots,
    fe_static,
    from_drive_system,
    torsion_disk_frequencies,
)

import drivedyn as dd

COUNT = 30


def rel(a, b) -> np.ndarray:
    return np.abs(np.asarray(a) - np.asarray(b)) / np.maximum(np.abs(b), 1.0)


# --- the reference itself -------------------------------------------------------------------


def test_exact_roots_match_tabulated_values():
    # cos βL cosh βL = ±1: the classical values to 12 digits
    np.testing.assert_allclose(clamped_beam_roots(3), [4.730040744862704, 7.853204624095838, 10.995607838001671], rtol=1e-12)
    np.testing.assert_allclose(
        clamped_beam_roots(3, "cantilever"), [1.875104068711961, 4.694091132974175, 7.854757438237613], rtol=1e-12
    )


def test_exact_disk_solutions_reduce_to_plain_shaft():
    # a massless disk of zero thickness is no disk at all
    beam = beam_disk_frequencies(1.0, 1.0, 1.0, 0.37, 0.0, 0.0, 0.0, 0.0, 6)
    np.testing.assert_allclose(beam, clamped_beam_roots(6) ** 2, rtol=1e-10)
    tors = torsion_disk_frequencies(1.0, 2.0, 0.5, 0.37, 0.0, 0.0, 6)
    np.testing.assert_allclose(tors, np.arange(1, 7) * math.pi * 2.0, rtol=1e-10)


@pytest.mark.parametrize("clamp_right", [True, False], ids=["clamped-clamped", "cantilever"])
def test_fe_uniform_shaft_against_closed_forms(clamp_right):
    ei_v, ei_u, gj, rho_j, length = 1.0, 2.0, 1.5, 2e-3, 1.3
    ref = RefSystem((RefShaft(length, 1.0, ei_v, ei_u, gj, rho_j, True, clamp_right),))
    # a bare cantilever's fundamental is so low that round-off (growing like h⁻⁴) limits a fine mesh
    w, err, _ = fe_static(ref, COUNT, density=20.0)
    beta = clamped_beam_roots(COUNT, "clamped-clamped" if clamp_right else "cantilever") / length
    c = math.sqrt(gj / rho_j)
    exact = np.sort(
        np.concatenate([beta**2 * math.sqrt(ei_v), beta**2 * math.sqrt(ei_u), np.arange(COUNT) * math.pi * c / length])
    )
    assert np.max(rel(w, exact[:COUNT])) < 3e-8
    assert np.max(err) < 1e-5  # size of the Richardson correction: the mesh is in the asymptotic range


def test_fe_shaft_with_off_centre_disk_against_exact():
    """Rigid-link elimination and disk inertia (w + hc·w', w', θ at s) against the exact solution."""
    L, s, h, hc = 1.0, 0.31, 0.08, 0.03  # disk off-centre, hc ≠ h/2
    m, icy, icz, im = 0.4, 0.01, 0.004, 0.02
    ei_v, ei_u, gj, rho_j = 1.0, 0.7, 1.2, 4e-4
    ref = RefSystem((RefShaft(L, 1.0, ei_v, ei_u, gj, rho_j),), (RefDisk(0, s, h, hc, m, im, icy, icz, 0.1),))
    w, err, _ = fe_static(ref, COUNT)
    exact = np.sort(
        np.concatenate(
            [
                [0.0],
                beam_disk_frequencies(L, ei_v, 1.0, s, h, hc, m, icy, COUNT),
                beam_disk_frequencies(L, ei_u, 1.0, s, h, hc, m, icz, COUNT),
                torsion_disk_frequencies(L, gj, rho_j, s, h, im, COUNT),
            ]
        )
    )[:COUNT]
    assert np.max(rel(w, exact)) < 1e-8
    assert np.max(err) < 1e-5


# --- drivedyn against the reference ------------------------------------------------------------

PARAMETER_SETS = {
    "nominal": {},
    "km=20": {"km": 20.0},
    "K1=0.9": {"K1": 0.9},
    "K8=1.1,K6=0.8": {"K8": 1.1, "K6": 0.8},
    "G1,km=140": {"G1": 60e3, "km": 140.0},
    "short shafts, disks moved": {"L1": 0.7, "L2": 0.95, "a": 0.25, "b": 0.5, "hc1": 0.01},
}


@cache
def drive_modes(key: str) -> dd.Modes:
    return dd.Drive(dd.spur_pair_ch2(**PARAMETER_SETS[key])).modes(COUNT + 2)


def clusters(w: np.ndarray, rtol: float = 1e-7) -> np.ndarray:
    """Cluster label per mode: modes closer than rtol in frequency (degenerate u/v pairs) share one."""
    return np.concatenate([[0], np.cumsum(np.diff(w) > rtol * np.maximum(w[1:], 1.0))])


@pytest.mark.parametrize("key", list(PARAMETER_SETS))
def test_frequencies_match_fe(key):
    system = dd.spur_pair_ch2(**PARAMETER_SETS[key])
    w_fe, err, _ = fe_static(from_drive_system(system), COUNT + 2)
    assert np.max(err[:COUNT]) < 1e-6
    md = drive_modes(key)
    assert md.rigid.sum() == 1 and md.frequencies_dimensionless[0] == 0.0
    assert np.max(rel(md.frequencies_dimensionless[:COUNT], w_fe[:COUNT])) < 1e-6


@pytest.mark.parametrize("key", list(PARAMETER_SETS))
def test_energy_fractions_match_fe(key):
    system = dd.spur_pair_ch2(**PARAMETER_SETS[key])
    w_fe, _, fr_fe = fe_static(from_drive_system(system), COUNT + 2)
    fr = drive_modes(key).energy_fractions()
    categories = {
        "bending_1_uncoupled",
        "bending_1_coupled",
        "torsion_1",
        "bending_2_uncoupled",
        "bending_2_coupled",
        "torsion_2",
        "mesh",
    }
    assert set(fr) == categories == set(fr_fe)
    # exactly degenerate pairs may mix arbitrarily: sum fractions over each cluster (invariant, because
    # every member carries the same total energy ω²/2) and compare clusters that end within COUNT
    g = clusters(w_fe)
    complete = np.unique(g[:COUNT])
    complete = complete[complete != g[-1]]
    for c in categories:
        a = np.bincount(g, fr[c][: g.size])[complete]
        b = np.bincount(g, fr_fe[c])[complete]
        np.testing.assert_allclose(a, b, atol=1e-4, err_msg=c)
    # and per mode where the mode is alone in its cluster
    single = np.flatnonzero(np.bincount(g)[g] == 1)
    single = single[single < COUNT]
    for c in categories:
        np.testing.assert_allclose(fr[c][single], fr_fe[c][single], atol=1e-4, err_msg=c)


def test_nominal_has_exactly_degenerate_antisymmetric_pairs():
    """Both disks sit at mid-span, so the FE reference shows exactly degenerate u/v pairs; so must drivedyn."""
    w_fe, _, _ = fe_static(from_drive_system(dd.spur_pair_ch2()), COUNT + 2)
    g = clusters(w_fe)
    pairs = np.flatnonzero(np.bincount(g) == 2)
    assert pairs.size >= 4
    w = drive_modes("nominal").frequencies_dimensionless
    for p in pairs:
        i, j = np.flatnonzero(g == p)
        assert abs(w[i] - w[j]) <= 1e-9 * w[i]
