"""Beyond the dissertation: flexible bearings and Timoshenko shafts against exact solutions.

The references here are closed forms and an exact characteristic determinant, written
independently of drivedyn's discretisation.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import drivedyn as dd

E, G, RHO, D = 2.0e11, 8.0e10, 7800.0, 0.05


def single_shaft(length, left, right, theory="euler-bernoulli"):
    shaft = dd.Shaft.circular("s", length, D, E, G, RHO, left_bearing=left, right_bearing=right, theory=theory)
    return dd.DriveSystem("one", (shaft,), ())


def bending_frequencies(modes, count):
    """Distinct bending frequencies (each comes as a u/v pair for an isotropic shaft)."""
    fr = modes.energy_fractions()
    f = [w for k, w in enumerate(modes.frequencies_dimensionless) if w > 0 and fr["torsion_1"][k] < 0.5]
    return np.array(f[::2][:count])


def beam_on_springs_exact(shaft, k, count):
    """Euler–Bernoulli beam on two equal translational springs: roots of the 4×4 determinant.

    W = a cos βx + b sin βx + c cosh βx + d sinh βx; W'' = 0 at both ends,
    EI W'''(0) = −k W(0), EI W'''(L) = k W(L).
    """
    EI, rA, L = shaft.bending_rigidity_coupled, shaft.mass_per_length, shaft.length

    def det(beta):
        def derivs(x):
            c, s, ch, sh = math.cos(beta * x), math.sin(beta * x), math.cosh(beta * x), math.sinh(beta * x)
            W = [c, s, ch, sh]
            W2 = [-(beta**2) * c, -(beta**2) * s, beta**2 * ch, beta**2 * sh]
            W3 = [beta**3 * s, -(beta**3) * c, beta**3 * sh, beta**3 * ch]
            return np.array(W), np.array(W2), np.array(W3)

        W0, W20, W30 = derivs(0.0)
        WL, W2L, W3L = derivs(L)
        rows = [W20, W2L, EI * W30 + k * W0, EI * W3L - k * WL]
        return np.linalg.det(np.array(rows) / np.array([beta**2, beta**2, EI * beta**3, EI * beta**3])[:, None] / np.cosh(beta * L))

    grid = np.linspace(0.05, 40.0, 8000) / L
    vals = [det(b) for b in grid]
    roots = []
    for b0, b1, v0, v1 in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if np.sign(v0) != np.sign(v1):
            roots.append(brentq(det, b0, b1, xtol=1e-14))
        if len(roots) == count:
            break
    return np.array(roots) ** 2 * math.sqrt(EI / rA)


@pytest.mark.parametrize("k_dimensionless", [50.0, 2000.0])
def test_flexible_bearings_match_exact_beam_on_springs(k_dimensionless):
    probe = single_shaft(1.0, dd.Bearing.flexible(1.0), dd.Bearing.flexible(1.0))
    sc = dd.Scales.of(probe)
    k = k_dimensionless * sc.translational_stiffness
    system = single_shaft(1.0, dd.Bearing.flexible(k), dd.Bearing.flexible(k))
    ours = bending_frequencies(dd.Drive(system).modes(14), 4)
    exact = beam_on_springs_exact(system.shafts[0], k, 4) * sc.time
    np.testing.assert_allclose(ours, exact, rtol=1e-8)


def test_flexible_bearing_basis_converges_spectrally():
    """Unclamped bases contain the support motion: errors fall geometrically with basis size."""
    probe = single_shaft(1.0, dd.Bearing.flexible(1.0), dd.Bearing.flexible(1.0))
    k = 300.0 * dd.Scales.of(probe).translational_stiffness
    system = single_shaft(1.0, dd.Bearing.flexible(k), dd.Bearing.flexible(k))
    ref = bending_frequencies(dd.Drive(system, dd.BasisSizes(30, 6)).modes(20), 5)
    errs = []
    for n in (8, 12, 16):
        f = bending_frequencies(dd.Drive(system, dd.BasisSizes(n, 6)).modes(20), 5)
        errs.append(np.max(np.abs(f - ref) / ref))
        assert np.all(f >= ref * (1 - 1e-12))  # Rayleigh–Ritz: upper bounds
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-8


def test_stiff_flexible_bearings_tend_to_clamped():
    clamped = bending_frequencies(dd.Drive(single_shaft(1.0, dd.Bearing(), dd.Bearing())).modes(10), 3)
    k = 1e9 * dd.Scales.of(single_shaft(1.0, dd.Bearing(), dd.Bearing())).translational_stiffness
    springs = dd.Bearing.flexible(k, tilt_stiffness=k)
    stiff = bending_frequencies(dd.Drive(single_shaft(1.0, springs, springs)).modes(10), 3)
    np.testing.assert_allclose(stiff, clamped, rtol=1e-6)


def timoshenko_simply_supported(shaft, n):
    """Closed form: det[[ρAω² − κGAα², κGAα], [κGAα, ρIω² − EIα² − κGA]] = 0, α = nπ/L (lower root)."""
    a = n * math.pi / shaft.length
    EI, kGA = shaft.bending_rigidity_coupled, shaft.shear_rigidity
    rA, rI = shaft.mass_per_length, shaft.rotary_inertia_per_length
    A = rA * rI
    B = -(rA * (EI * a * a + kGA) + rI * kGA * a * a)
    C = kGA * a * a * (EI * a * a + kGA) - (kGA * a) ** 2
    return math.sqrt((-B - math.sqrt(B * B - 4 * A * C)) / (2 * A))


@pytest.mark.parametrize("length", [1.0, 0.2])
def test_timoshenko_simply_supported_closed_form(length):
    k = 1e20  # pinned: a translational spring far stiffer than the beam, no tilt spring
    system = single_shaft(length, dd.Bearing.flexible(k), dd.Bearing.flexible(k), theory="timoshenko")
    sc = dd.Scales.of(system)
    ours = bending_frequencies(dd.Drive(system, dd.BasisSizes(20, 6)).modes(12), 3)
    exact = np.array([timoshenko_simply_supported(system.shafts[0], n) for n in (1, 2, 3)]) * sc.time
    np.testing.assert_allclose(ours, exact, rtol=1e-8)


def test_timoshenko_tends_to_euler_bernoulli_for_slender_shafts():
    """Shear and rotary inertia lower the frequencies by O((d/L)²): the gap shrinks 4× per doubling."""

    def gap(length):
        eb = bending_frequencies(dd.Drive(single_shaft(length, dd.Bearing(), dd.Bearing())).modes(8), 2)
        ti = bending_frequencies(dd.Drive(single_shaft(length, dd.Bearing(), dd.Bearing(), "timoshenko")).modes(8), 2)
        assert np.all(ti < eb)
        return 1 - ti / eb

    g5, g10 = gap(5.0), gap(10.0)
    np.testing.assert_allclose(g5 / g10, 4.0, rtol=0.02)
    assert np.all(g10 < 5e-4)
    assert gap(0.25)[0] > 0.03  # a stubby shaft (L/d = 5) is visibly softer


def test_timoshenko_spinning_shaft_splits_whirl():
    """The shaft's own polar inertia is gyroscopic in the inertial frame: forward whirl stiffens."""
    system = single_shaft(0.5, dd.Bearing(), dd.Bearing(), "timoshenko")
    drive = dd.Drive(system, formulation="inertial")
    assert np.allclose(drive.G, -drive.G.T)
    m = drive.modes(6, speed=20.0)
    bend = [k for k in range(1, m.count) if m.energy_fractions(k + 1)["torsion_1"] < 0.5][:2]
    w = m.frequencies_dimensionless[bend]
    labels = [m.whirl[k] for k in bend]
    assert set(labels) == {"forward", "backward"}
    assert w[labels.index("forward")] > w[labels.index("backward")]
    assert np.all(np.abs(m.growth_rates_dimensionless) < 1e-9)


def test_gear_train_rigid_shaft_limit_matches_discrete_torsional_model():
    """Two-stage train with shafts made rigid: the classical 3-inertia, 2-mesh torsional model."""
    from drivedyn.presets import gear_train_two_stage

    system = gear_train_two_stage()
    stiff = tuple(
        s.with_(bending_rigidity_coupled=s.bending_rigidity_coupled * 1e7, bending_rigidity_uncoupled=s.bending_rigidity_uncoupled * 1e7, torsional_rigidity=s.torsional_rigidity * 1e7)
        for s in system.shafts
    )
    rigid = system.with_(shafts=stiff)
    sc = dd.Scales.of(rigid)
    g = {d.name: d for d in rigid.disks}

    def shaft_inertia(i):  # the shaft under a disk carries no energy
        s = stiff[i]
        return s.polar_inertia_per_length * (s.length - sum(d.thickness for d in rigid.disks_on(s.name)))

    J = np.diag([
        g["gear1"].polar_inertia + shaft_inertia(0),
        g["gear2"].polar_inertia + g["gear3"].polar_inertia + shaft_inertia(1),
        g["gear4"].polar_inertia + shaft_inertia(2),
    ])
    m1, m2 = rigid.couplings
    c1 = np.array([g["gear1"].radius, g["gear2"].radius, 0.0])
    c2 = np.array([0.0, g["gear3"].radius, g["gear4"].radius])
    K = m1.stiffness * np.outer(c1, c1) + m2.stiffness * np.outer(c2, c2)
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(J, K)).real)
    discrete = np.sqrt(np.clip(w2, 0, None))[1:] * sc.time  # drop the rigid-body rotation
    modes = dd.Drive(rigid, dd.BasisSizes(10, 6)).modes(20)
    fr = modes.energy_fractions()
    mesh = fr["mesh_stage1"] + fr["mesh_stage2"]
    ours = np.sort(modes.frequencies_dimensionless[mesh > 0.5])[:2]
    np.testing.assert_allclose(ours, discrete, rtol=1e-5)
    assert rigid.speed_ratios() == pytest.approx((1.0, -0.5, 0.25))


def test_serpentine_rigid_shaft_limit_matches_discrete_pulley_model():
    """Seven pulleys with rigid shafts: the classical model of pulley rotations coupled by span
    springs, plus the tensioner's translation across (soft, carrying the arm inertia I/l²) and along
    (stiff) its arm; the arm damper left out (undamped frequencies)."""
    from drivedyn.serpentine import LAYOUT, SERPENTINE_TABLE, TENSIONER_PIVOT, span_geometry

    system = dd.get_preset("serpentine").build()
    rigid_shafts = []
    for s in system.shafts:
        s = s.with_(
            bending_rigidity_coupled=s.bending_rigidity_coupled * 1e7,
            bending_rigidity_uncoupled=s.bending_rigidity_uncoupled * 1e7,
            torsional_rigidity=s.torsional_rigidity * 1e7,
        )
        if s.left_bearing.kind == "flexible":
            b = s.left_bearing
            s = s.with_(left_bearing=dd.Bearing("flexible", b.stiffness_uncoupled, b.stiffness_coupled, 1e14, 1e14, b.angle_deg,
                                                mass_coupled=b.mass_coupled))  # fmt: skip
        rigid_shafts.append(s)
    rigid = system.with_(shafts=tuple(rigid_shafts))

    n = len(LAYOUT)
    t = next(k for k, p in enumerate(LAYOUT) if p.name == "tensioner")
    ndof = n + 2  # rotations, then the tensioner centre (y, z)
    Mass = np.zeros((ndof, ndof))
    K = np.zeros((ndof, ndof))
    for k, (pul, shaft) in enumerate(zip(LAYOUT, rigid_shafts)):
        Mass[k, k] = pul.polar_inertia + shaft.polar_inertia_per_length * shaft.length
    m_t = LAYOUT[t].mass + rigid_shafts[t].mass_per_length * rigid_shafts[t].length
    Mass[n, n] = Mass[n + 1, n + 1] = m_t
    arm = np.asarray(LAYOUT[t].centre) - np.asarray(TENSIONER_PIVOT)
    l_arm = float(np.hypot(*arm))
    e_arm = arm / l_arm
    across = np.array([-e_arm[1], e_arm[0]])
    k_arm, k_along = SERPENTINE_TABLE["k_arm"][0], SERPENTINE_TABLE["k_along"][0]
    Mass[n:, n:] += SERPENTINE_TABLE["I_arm"][0] / l_arm**2 * np.outer(across, across)
    assert SERPENTINE_TABLE["I_arm"][0] > 0
    K[n:, n:] += k_arm / l_arm**2 * np.outer(across, across) + k_along * np.outer(e_arm, e_arm)
    EA = SERPENTINE_TABLE["EA"][0]
    for k, a in enumerate(LAYOUT):
        j = (k + 1) % n
        b = LAYOUT[j]
        g = span_geometry(a, b)
        # stretch = t·(c_b − c_a) + ρ_b θ_b − ρ_a θ_a with signed radii ρ = side·R
        ca, cb = np.asarray(a.centre), np.asarray(b.centre)
        d = cb - ca
        D = np.hypot(*d)
        sphi = (b.side * b.radius - a.side * a.radius) / D
        e = d / D
        tdir = np.sqrt(1 - sphi**2) * e - sphi * np.array([-e[1], e[0]])
        c = np.zeros(ndof)
        c[k] -= a.side * a.radius
        c[j] += b.side * b.radius
        if j == t:
            c[n:] += tdir
        if k == t:
            c[n:] -= tdir
        K += EA / g["length"] * np.outer(c, c)
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(Mass, K)).real)
    discrete = np.sqrt(np.clip(w2[1:], 0, None)) / (2 * np.pi)  # Hz, without the rigid rotation

    modes = dd.Drive(rigid, dd.BasisSizes(8, 6)).modes(30)
    ours = modes.frequencies_hz[1 : 1 + len(discrete)]
    np.testing.assert_allclose(ours, discrete, rtol=1e-6)


def damped_shaft(c):
    k = 5e6
    return single_shaft(1.0, dd.Bearing.flexible(k, damping=c), dd.Bearing.flexible(k, damping=c))


def test_light_bearing_damping_matches_first_order_perturbation():
    """σ_k = −½ φ_kᵀ C φ_k (mass-normalised undamped φ_k) to first order in the damping."""
    undamped = dd.Drive(damped_shaft(0.0))
    und = undamped.modes(8)
    for c in (2.0, 20.0):
        drive = dd.Drive(damped_shaft(c))
        assert drive.damped and np.allclose(drive.C, drive.C.T)
        md = drive.modes(8)
        phi = und.shapes[:, 1:].real
        predicted = -0.5 * np.einsum("ik,ij,jk->k", phi, drive.mats.C, phi)
        sigma = md.growth_rates_dimensionless[1:]
        # pairs of equal frequency (u, v) make the comparison order-independent: compare sorted values
        np.testing.assert_allclose(np.sort(sigma), np.sort(predicted), rtol=2e-3 * c / 2.0, atol=1e-14)
        np.testing.assert_allclose(md.frequencies_dimensionless, und.frequencies_dimensionless, rtol=1e-5 * c)
        assert np.all(sigma < 0)


def test_damped_response_superposition_equals_direct_solve():
    shaft = damped_shaft(200.0).shafts[0]
    disk = dd.Disk("rotor", "s", 0.4, 0.05, 0.025, 8.0, 0.05, 0.03, 0.03, 0.12)
    drive = dd.Drive(dd.DriveSystem("damped rotor", (shaft,), (disk,)))
    force = dd.ShaftForce(1, "coupled", 0.37)
    p = np.linspace(1.0, 40.0, 23)
    modal = drive.response(force, p, damping=0.0)
    direct = drive.direct_response(force, p)
    assert direct
    # the damped u/v pairs are exactly degenerate, so the general eigen-solver's V is only as well
    # conditioned as that allows (W V = I to ~1e-9, amplified near a lightly damped resonance):
    # compare against the largest response (measured leakage 3.5e-6 into the unexcited plane)
    scale = max(np.abs(v).max() for v in direct.values())
    for k in direct:
        np.testing.assert_allclose(modal.outputs[k], direct[k], rtol=0, atol=1e-5 * scale)


def test_studies_accept_damped_drives_and_files_carry_dampers(tmp_path):
    from drivedyn.config import load_system_file, system_toml

    drive = dd.Drive(damped_shaft(50.0))
    res = dd.campbell(drive, [0.0, 0.1], 4)  # damped Campbell diagrams: tests/test_campbell.py
    assert np.all(res.growth_rates_dimensionless[:, 1:] < 0)
    path = tmp_path / "damped.toml"
    path.write_text(system_toml(damped_shaft(50.0)))
    assert load_system_file(path).system == damped_shaft(50.0)
