"""Dynamic bearing loads in every forced response (Drive.response: force, torque, STE).

Checks: the static limit is the lever rule (a force at x on a shaft of length L loads the bearings
with F·(L − x)/L and F·x/L); at resonance and beyond, the loads equal (K + i·p·C)·w with w the
journal deflections of an independent direct solve (no modal expansion); on a spinning rotor on
cross-coupled coefficient bearings, the same.  Rigid and pinned bearings (held by the basis): their
reactions against the lever rule and the fixed-end beam formulas, a Hermite-beam finite-element
model written here, and flexible bearings of growing stiffness (the limit k → ∞).
"""

import numpy as np
import pytest

from drivedyn import Bearing, Disk, Drive, DriveSystem, Shaft
from drivedyn.analysis import ShaftForce
from drivedyn.model import BearingCoefficients

E, G, RHO = 211e9, 81.2e9, 7810.0


def rotor(left: Bearing, right: Bearing) -> Drive:
    sh = Shaft.circular("s", 1.0, 0.05, E, G, RHO, left_bearing=left, right_bearing=right)
    return Drive(DriveSystem("rotor", (sh,), (Disk("disk", "s", 0.3, 0.0, 0.0, 10.0, 0.2, 0.1, 0.1, 0.1),), ()))


def direct_loads(drive: Drive, excitation, hz: np.ndarray, rpm: float = 0.0) -> dict[str, np.ndarray]:
    """(K + i·p·C)·w at each journal from a direct solve (N)."""
    sc = drive.scales
    speed = drive.speed_of(rpm=rpm)
    p = np.asarray(drive.frequencies_of(",".join(f"{h:.17g}" for h in hz) + " Hz"))
    f = drive.red.T.T @ drive.load_vector(excitation)
    K, D = drive.stiffness_at(speed), drive.damping_at(speed)
    out = {}
    for name, i, b, rows in drive.mats.supports:
        k, c = (np.asarray(a) for a in b.matrices_at(drive.journal_rpm(i, speed)))
        F = []
        for pk, h in zip(p, hz, strict=True):
            w = rows @ drive.red.T @ np.linalg.solve(K - pk**2 * drive.M + 1j * pk * D, f) * sc.length
            F.append((k + 2j * np.pi * h * c) @ w)
        F = np.array(F).T
        stem = "bearing_" + name.replace(".", "_")
        out[f"{stem}_force_uncoupled_N"], out[f"{stem}_force_coupled_N"] = F
    return out


def test_static_limit_is_the_lever_rule():
    drive = rotor(Bearing.flexible(2e7, damping=300.0), Bearing.flexible(1e7, damping=100.0))
    si, units = drive.response(ShaftForce(1, "coupled", 0.3, amplitude_newton=100.0), "0.001 Hz", damping=0.0).si()
    assert units["bearing_s_left_force_coupled_N"] == "N"
    assert abs(si["bearing_s_left_force_coupled_N"][0]) == pytest.approx(70.0, rel=1e-6)
    assert abs(si["bearing_s_right_force_coupled_N"][0]) == pytest.approx(30.0, rel=1e-6)
    assert abs(si["bearing_s_left_force_uncoupled_N"][0]) < 1e-8  # the other plane carries nothing


@pytest.mark.parametrize(
    "bearings, rpm",
    [
        ((Bearing.flexible(2e7, damping=300.0), Bearing.flexible(1e7, damping=100.0)), 0.0),
        ((Bearing.by_coefficients(BearingCoefficients((0.0, 6000.0), (2e7, 3e7), (3e6, 5e6), (-4e6, -6e6), (1e7, 1.5e7), (2e3,), (1e2,), (-1e2,), (1.5e3,))),
          Bearing.by_coefficients(BearingCoefficients.constant(1.5e7, 0.8e7, 1e6, -2e6, 2e3, 1.5e3))), 3000.0),
    ],
)  # fmt: skip
def test_loads_equal_the_direct_solve(bearings, rpm):
    drive = rotor(*bearings)
    hz = np.array([5.0, 40.0, 47.0, 120.0, 300.0])
    for exc in (
        ShaftForce(1, "uncoupled", 0.7, amplitude_newton=50.0, phase_deg=30.0),
        ShaftForce(1, "coupled", 0.3, amplitude_newton=100.0),
    ):
        si, _ = drive.response(exc, ",".join(f"{h:g}" for h in hz) + " Hz", damping=0.0, rpm=rpm).si()
        ref = direct_loads(drive, exc, hz, rpm)
        scale = max(np.abs(v).max() for v in ref.values())
        for name, v in ref.items():
            np.testing.assert_allclose(si[name], v, rtol=0, atol=1e-8 * scale)


# -- rigid and pinned bearings: their reactions by virtual work (drivedyn.reactions) -----------------
def held(left: str, right: str, **kw) -> Drive:
    sh = Shaft.circular("s", 1.0, 0.05, E, G, RHO, left_bearing=Bearing(left), right_bearing=Bearing(right))
    return Drive(DriveSystem("rotor", (sh,), (Disk("disk", "s", 0.3, 0.0, 0.0, 10.0, 0.2, 0.1, 0.1, 0.1),), (), **kw))


def test_static_reactions_of_pinned_and_clamped_ends():
    F, a = 100.0, 0.7  # N at 0.7 m of a 1 m shaft
    b = 1.0 - a
    si, units = held("pinned", "pinned").response(ShaftForce(1, "coupled", a, amplitude_newton=F), "0 Hz", damping=0.0).si()
    assert units["bearing_s_left_force_coupled_N"] == "N"
    assert si["bearing_s_left_force_coupled_N"][0] == pytest.approx(F * b, rel=1e-10)  # the lever rule
    assert si["bearing_s_right_force_coupled_N"][0] == pytest.approx(F * a, rel=1e-10)
    assert abs(si["bearing_s_left_force_uncoupled_N"][0]) < 1e-10 * F
    assert "bearing_s_left_moment_coupled_Nm" not in si  # a pin carries no moment
    # clamped–clamped beam, point load: R_A = F b²(3a + b)/L³, M_A = F a b²/L² (and mirrored)
    si, units = held("rigid", "rigid").response(ShaftForce(1, "coupled", a, amplitude_newton=F), "0 Hz", damping=0.0).si()
    assert units["bearing_s_left_moment_coupled_Nm"] == "N·m"
    assert si["bearing_s_left_force_coupled_N"][0] == pytest.approx(F * b**2 * (3 * a + b), rel=1e-9)
    assert si["bearing_s_right_force_coupled_N"][0] == pytest.approx(F * a**2 * (a + 3 * b), rel=1e-9)
    # the moment conjugate to the slope (as a tilt spring's k_t·w' would carry): opposite signs at the two ends
    assert si["bearing_s_left_moment_coupled_Nm"][0] == pytest.approx(F * a * b**2, rel=1e-9)
    assert si["bearing_s_right_moment_coupled_Nm"][0] == pytest.approx(-F * a**2 * b, rel=1e-9)
    # clamped–pinned (propped cantilever), load at a from the clamp: R_B = F a²(3L − a)/(2L³)
    si, _ = held("rigid", "pinned").response(ShaftForce(1, "uncoupled", a, amplitude_newton=F), "0 Hz", damping=0.0).si()
    assert si["bearing_s_right_force_uncoupled_N"][0] == pytest.approx(F * a**2 * (3 - a) / 2, rel=1e-9)
    assert si["bearing_s_left_force_uncoupled_N"][0] == pytest.approx(F - F * a**2 * (3 - a) / 2, rel=1e-9)


def beam_fe_reactions(left: str, right: str, force: float, x_force: float, hz: np.ndarray, elements: int = 240):
    """Hermite-cubic Euler–Bernoulli beam FE (one plane, SI) of the shaft with its disk: reactions of
    the held degrees of freedom, R = (K − ω²M) u − f on those rows (force on the bearing = −R)."""
    L, d = 1.0, 0.05
    EI, rhoA = E * np.pi * d**4 / 64, RHO * np.pi * d**2 / 4
    le = L / elements
    n = 2 * (elements + 1)
    K, M = np.zeros((n, n)), np.zeros((n, n))
    k = EI / le**3 * np.array([[12, 6 * le, -12, 6 * le], [6 * le, 4 * le**2, -6 * le, 2 * le**2],
                               [-12, -6 * le, 12, -6 * le], [6 * le, 2 * le**2, -6 * le, 4 * le**2]])  # fmt: skip
    m = rhoA * le / 420 * np.array([[156, 22 * le, 54, -13 * le], [22 * le, 4 * le**2, 13 * le, -3 * le**2],
                                    [54, 13 * le, 156, -22 * le], [-13 * le, -3 * le**2, -22 * le, 4 * le**2]])  # fmt: skip
    for e in range(elements):
        s = slice(2 * e, 2 * e + 4)
        K[s, s] += k
        M[s, s] += m
    node = round(0.3 / le)  # the disk: 10 kg, diametral inertia 0.1 kg m²
    M[2 * node, 2 * node] += 10.0
    M[2 * node + 1, 2 * node + 1] += 0.1
    f = np.zeros(n)
    f[2 * round(x_force / le)] = force
    held_dofs = [0] + ([1] if left == "rigid" else []) + [n - 2] + ([n - 1] if right == "rigid" else [])
    free = np.setdiff1d(np.arange(n), held_dofs)
    out = []
    for h in hz:
        Z = K - (2 * np.pi * h) ** 2 * M
        u = np.zeros(n)
        u[free] = np.linalg.solve(Z[np.ix_(free, free)], f[free])
        out.append(-(Z[held_dofs] @ u - f[held_dofs]))
    return np.array(out).T, held_dofs, n


@pytest.mark.parametrize("left, right", [("pinned", "pinned"), ("rigid", "pinned"), ("rigid", "rigid")])
def test_dynamic_reactions_equal_a_beam_finite_element_model(left, right):
    drive = held(left, right)
    w = drive.modes(4).frequencies_hz[1:]
    hz = np.array([0.2 * w[0], 0.97 * w[0], 0.5 * (w[0] + w[2]), 1.3 * w[2]])
    si, _ = drive.response(ShaftForce(1, "coupled", 0.7, amplitude_newton=100.0), ",".join(f"{h:.17g}" for h in hz) + " Hz", damping=0.0).si()
    ref, dofs, n = beam_fe_reactions(left, right, 100.0, 0.7, hz)
    names = {0: "bearing_s_left_force_coupled_N", 1: "bearing_s_left_moment_coupled_Nm",
             n - 2: "bearing_s_right_force_coupled_N", n - 1: "bearing_s_right_moment_coupled_Nm"}  # fmt: skip
    for row, dof in enumerate(dofs):
        ours = si[names[dof]]
        np.testing.assert_allclose(ours.real, ref[row], rtol=2e-6, atol=2e-6 * np.abs(ref).max())  # FE error O(h⁴)
        assert np.all(np.abs(ours.imag) <= 1e-9 * np.abs(ours.real).max())  # undamped: in phase


def test_stiff_spring_bearings_tend_to_the_rigid_reactions():
    """A flexible bearing of stiffness k (and tilt stiffness k_t = k·1 m² for a clamp) loads its springs
    with k·w and k_t·w'; as k grows these tend to the rigid bearing's reaction, the difference
    falling like 1/k: extrapolated (Richardson, k and 10k) they equal it.  Spinning (gyroscopic
    disk), a damper on the other bearing and drive damping; under unbalance and a shaft force."""
    from drivedyn.model import DriveDamping
    from drivedyn.unbalance import Unbalance, unbalance_response

    dd = DriveDamping(modal_ratio=0.02, mass_proportional=1.0)

    def drive(k: float | None) -> Drive:
        left = Bearing("rigid") if k is None else Bearing.flexible(k, tilt_stiffness=k)
        sh = Shaft.circular("s", 1.0, 0.05, E, G, RHO, left_bearing=left, right_bearing=Bearing.flexible(2e7, damping=500.0))
        return Drive(DriveSystem("rotor", (sh,), (Disk("disk", "s", 0.3, 0.0, 0.0, 10.0, 0.2, 0.1, 0.1, 0.1),), (), damping=dd))

    rpm = np.array([500.0, 2900.0, 6000.0])
    ub = Unbalance(1e-4, disk="disk", phase_deg=30.0)
    rigid = unbalance_response(drive(None), ub, rpm)
    ref = rigid.bearing_forces_N["s.left"]
    F1, F2 = (unbalance_response(drive(k), ub, rpm).bearing_forces_N["s.left"] for k in (1e11, 1e12))
    assert np.abs(F1 - ref).max() == pytest.approx(10 * np.abs(F2 - ref).max(), rel=0.01)  # O(1/k)
    np.testing.assert_allclose((10 * F2 - F1) / 9, ref, rtol=0, atol=1e-8 * np.abs(ref).max())
    assert set(rigid.bearing_moments_Nm) == {"s.left"} and np.abs(rigid.bearing_moments_Nm["s.left"]).max() > 0

    # the moments, from Drive.response (a shaft force, spinning at 3000 rpm) against k_t·w' of a direct solve
    exc = ShaftForce(1, "uncoupled", 0.6, amplitude_newton=100.0, phase_deg=20.0)
    hz = np.array([10.0, 48.0, 200.0])
    si, _ = drive(None).response(exc, ",".join(f"{h:g}" for h in hz) + " Hz", damping=0.0, rpm=3000.0).si()
    for plane, f in (("uncoupled", "u"), ("coupled", "v")):
        ours = si[f"bearing_s_left_moment_{plane}_Nm"]
        spring = []
        for k in (1e11, 1e12):
            d = drive(k)
            speed = d.speed_of(rpm=3000.0)
            p = d.frequencies_of(",".join(f"{h:g}" for h in hz) + " Hz")
            fr = d.red.T.T @ d.load_vector(exc)
            K, D = d.stiffness_at(speed), d.damping_at(speed)
            slope = d.disc.rotation_row(0, f, 0.0) @ d.red.T
            # k_t (N m/rad) times the journal's slope (rad; the slope of a dimensionless field is the real one)
            spring.append(np.array([k * slope @ np.linalg.solve(K - pk**2 * d.M + 1j * pk * D, fr) for pk in p]))
        np.testing.assert_allclose((10 * spring[1] - spring[0]) / 9, ours, rtol=0, atol=1e-7 * np.abs(ours).max())


def test_ste_reactions_of_the_clamped_gear_pair_equal_the_stiff_spring_limit():
    """spur-ch2 (both shafts clamped at both ends) under STE: the reactions, mesh coupling and all,
    against flexible bearings of growing stiffness extrapolated to k → ∞."""
    import dataclasses

    from drivedyn import STE
    from drivedyn.presets import PRESETS

    system = PRESETS["spur-ch2"].build()
    base = Drive(system)
    w = base.modes(8).frequencies_hz
    hz = ",".join(f"{h:.12g}" for h in (0.5 * w[2], 1.1 * w[3], 2 * w[5])) + " Hz"
    ours, _ = base.response(STE("mesh", "1 um"), hz, damping=0.02).si()

    def stiff(k: float) -> dict:
        scale = base.scales.translational_stiffness
        b = Bearing.flexible(k * scale, tilt_stiffness=k * base.scales.rotational_stiffness)
        sys_k = system.with_(shafts=tuple(dataclasses.replace(s, left_bearing=b, right_bearing=b) for s in system.shafts))
        return Drive(sys_k).response(STE("mesh", "1 um"), hz, damping=0.02).si()[0]

    s1, s2 = stiff(1e7), stiff(1e8)  # (dimensionless k: 1e7 × the shafts' scale)
    names = [n for n in ours if n.startswith("bearing_") and "_force_" in n]
    assert len(names) == 8
    top = max(np.abs(ours[n]).max() for n in names)
    for n in names:
        np.testing.assert_allclose((10 * s2[n] - s1[n]) / 9, ours[n], rtol=0, atol=2e-7 * top)  # (measured 3e-8)
    assert np.abs(ours["bearing_shaft1_left_force_coupled_N"]).max() > 0.1 * top  # the mesh plane carries the load


def test_static_reactions_of_timoshenko_shafts_and_cantilevers_with_plates_and_moving_spans():
    F = 100.0
    # Timoshenko: pinned–pinned is the lever rule; clamped–clamped under a central load has end
    # moments F·L/8 as without shear (φ' = M/EI with φ = 0 at the ends and, by symmetry, mid-span)
    for left, right, x, expect in (("pinned", "pinned", 0.7, {"bearing_s_left_force_coupled_N": 0.3 * F, "bearing_s_right_force_coupled_N": 0.7 * F}),
                                   ("rigid", "rigid", 0.5, {"bearing_s_left_force_coupled_N": F / 2, "bearing_s_left_moment_coupled_Nm": F / 8,
                                                            "bearing_s_right_moment_coupled_Nm": -F / 8})):  # fmt: skip
        sh = Shaft.circular("s", 1.0, 0.1, E, G, RHO, left_bearing=Bearing(left), right_bearing=Bearing(right), theory="timoshenko")
        si, _ = Drive(DriveSystem("t", (sh,), (), ())).response(ShaftForce(1, "coupled", x, amplitude_newton=F), "0 Hz", damping=0.0).si()
        for name, v in expect.items():
            assert si[name][0] == pytest.approx(v, rel=1e-9)
    # cantilevers with tip pulleys, a moving belt span and flexible gear bodies: a clamp carries the
    # load and its moment about the clamp (statically determinate)
    from test_moving_belt import _two_pulleys
    from test_plate_drive import with_plates

    si, _ = Drive(_two_pulleys()).response(ShaftForce(1, "coupled", 0.05, amplitude_newton=F), "0 Hz", damping=0.0).si()
    assert si["bearing_a_left_force_coupled_N"][0].real == pytest.approx(F, rel=1e-9)
    assert si["bearing_a_left_moment_coupled_Nm"][0].real == pytest.approx(0.05 * F, rel=1e-9)
    drive = Drive(with_plates("spur", size=6))
    shaft = drive.system.shafts[0]
    si, _ = drive.response(ShaftForce(1, "uncoupled", 0.3 * shaft.length, amplitude_newton=F), "0 Hz", damping=0.0).si()
    loads = [si[f"bearing_{shaft.name}_{side}_force_uncoupled_N"][0].real for side in ("left", "right")]
    assert sum(loads) == pytest.approx(F, rel=1e-9)  # (the other shaft takes nothing in this plane at rest)
