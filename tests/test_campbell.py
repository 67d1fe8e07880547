"""Campbell diagrams: the batched sweep against per-speed solves, critical speeds against
independent bisections and closed conditions, the dissertation's Chapter 3/4 speed results, and
the command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from drivedyn import Drive, InputError, belt_span_ch4, helical_pair_ch3
from drivedyn.cli import main
from drivedyn.study.campbell import BACKWARD_EXCITED_MIN, campbell, speeds_from_rpm, speeds_to_rpm


@pytest.fixture(scope="module")
def drives():
    return {
        (name, form): Drive(build(), formulation=form)
        for name, build in (("ch3", helical_pair_ch3), ("ch4", belt_span_ch4))
        for form in ("inertial", "dissertation")
    }


def _sorted_eigenvalues(lam: np.ndarray) -> np.ndarray:
    # flutter pairs share a frequency: compare as sets
    return np.sort_complex(np.round(lam, 9))


@pytest.mark.parametrize("form", ["inertial", "dissertation"])
@pytest.mark.parametrize("name", ["ch3", "ch4"])
def test_batched_campbell_equals_per_speed_modes(drives, name, form):
    """Ritz-projected batches reproduce Drive.modes: eigenvalues, energy split, whirl labels."""
    d = drives[(name, form)]
    speeds = np.linspace(0.0, 2.0, 41)
    res = campbell(d, speeds, 20)
    assert res.backward_error < 1e-8
    for j in (0, 3, 17, 29, 40):
        md = d.modes(20, speeds[j])
        ref, got = md.eigenvalues, res.eigenvalues[j]
        scale = np.maximum(np.abs(ref), 1e-2)
        assert np.max(np.abs(_sorted_eigenvalues(ref) - _sorted_eigenvalues(got)) / np.sort(scale)) < 1e-8
        stable = np.all(np.abs(ref.real) < 1e-9)
        if stable:  # modes in the same order: compare per mode
            fr, fr2 = md.energy_fractions(), res.energy_fractions()
            for c in fr:
                # near-degenerate pairs (gap ~1e-4) mix by ~ backward error / gap
                np.testing.assert_allclose(fr2[c][j], fr[c], atol=1e-6)
            assert list(res.whirl[j]) == list(md.whirl)


def test_exact_fallback_gives_the_same_result(drives):
    """With an impossible backward-error tolerance every speed is re-solved in full."""
    d = drives[("ch3", "inertial")]
    speeds = np.linspace(0.1, 1.0, 6)
    ritz = campbell(d, speeds, 12)
    full = campbell(d, speeds, 12, tol=0.0)
    assert ritz.exact_speeds == 0 and full.exact_speeds == speeds.size
    np.testing.assert_allclose(full.frequencies_dimensionless, ritz.frequencies_dimensionless, rtol=1e-10)
    exact = campbell(d, speeds, 12, exact=True)
    assert exact.ritz_size == d.dof
    np.testing.assert_allclose(exact.frequencies_dimensionless, ritz.frequencies_dimensionless, rtol=1e-10)


@pytest.mark.parametrize("name", ["ch3", "ch4"])
def test_inertial_never_flutters(drives, name):
    """M > 0, K ≥ 0, G skew: undamped growth rates are zero (round-off) at every speed."""
    res = campbell(drives[(name, "inertial")], np.linspace(0, 3, 61), 20)
    lam = res.eigenvalues
    assert np.max(np.abs(lam.real)) <= 1e-10 * np.max(np.abs(lam))
    assert res.unstable_ranges == []


@pytest.mark.parametrize("name", ["ch3", "ch4"])
def test_forward_whirl_rises_backward_falls(drives, name):
    """Disk gyroscopics stiffen forward whirl and soften backward whirl (first modes, away from veerings)."""
    # modes 2–9: the bending families (mode 10 of Ch. 3 is a shaft-torsion mode with a vanishing orbit)
    res = campbell(drives[(name, "inertial")], np.linspace(0, 2, 81), 9)
    f = res.tracked(res.frequencies_dimensionless)
    w = res.tracked(res.whirl)
    df = np.diff(f, axis=0)
    fw = (w[1:] == "forward") & (w[:-1] == "forward")
    bw = (w[1:] == "backward") & (w[:-1] == "backward")
    assert fw.sum() > 100 and bw.sum() > 100
    assert np.all(df[fw] > 0) and np.all(df[bw] < 0)


def test_inertial_1x_critical_speeds_are_forward_synchronous_modes(drives):
    """At each reported 1× critical speed a mode of Drive.modes has ω = |σ_j|·Ω, a forward whirl, or a backward
    one whose orbit has a forward part (the mesh makes the gear shafts' supports anisotropic)."""
    d = drives[("ch3", "inertial")]
    res = campbell(d, np.linspace(0, 2, 51), 20)
    ratios = d.system.speed_ratios()
    crit = [c for c in res.critical_speeds if c.kind == "1x"]
    assert {c.shaft for c in crit} == {1, 2}
    for c in crit:
        md = d.modes(20, c.speed_dimensionless)
        line = abs(ratios[c.shaft - 1]) * c.speed_dimensionless
        k = int(np.argmin(np.abs(md.frequencies_dimensionless - line)))
        assert abs(md.frequencies_dimensionless[k] - line) < 1e-9 * line
        assert md.whirl[k] == c.whirl and k + 1 == c.mode
        assert c.whirl == "forward" or (c.whirl == "backward" and c.forward_fraction >= BACKWARD_EXCITED_MIN)
    assert any(c.whirl == "forward" for c in crit)
    # every crossing of a 1× line is listed, the critical ones among them
    assert len(res.crossings) > len(crit)
    # the mesh-order line appears with the number of teeth
    res_t = campbell(d, np.linspace(0, 0.2, 21), 12, teeth=25)
    mesh = [c for c in res_t.critical_speeds if c.kind == "mesh_order"]
    assert mesh
    for c in mesh:
        md = d.modes(12, c.speed_dimensionless)
        assert np.min(np.abs(md.frequencies_dimensionless - 25 * c.speed_dimensionless)) < 1e-9 * 25 * c.speed_dimensionless


def _bisect(pred, a: float, b: float, tol: float = 1e-10) -> float:
    """Boundary between pred False at a and True at b."""
    assert not pred(a) and pred(b)
    while b - a > tol:
        m = 0.5 * (a + b)
        a, b = (a, m) if pred(m) else (m, b)
    return 0.5 * (a + b)


def test_dissertation_critical_speed_fig_3_5(drives):
    """Fig. 3.5: critical speed 0.3578; our reading gives it within 1 %, confirmed by bisection on Drive.modes."""
    d = drives[("ch3", "dissertation")]
    res = campbell(d, np.linspace(0.3, 0.42, 25), 8)
    crit = res.critical_speeds_dimensionless
    assert len(crit) == 4  # two narrow divergence zones (shaft 1, then shaft 2 at Ω·R1/R2)
    assert abs(crit[0] / 0.3578 - 1) < 0.01 and abs(crit[1] / 0.3578 - 1) < 0.01

    def diverges(w: float) -> bool:  # the lowest elastic mode has become a real pair
        lam = d.modes(3, w).eigenvalues[1]
        return lam.real > 1e-9

    # λ = 0 is a double root there: eigenvalues near it carry ~sqrt(ε) errors, which limits the
    # bisection (not the singular-K condition the module solves) to about 1e-7
    onset = _bisect(diverges, 0.35, 0.3555)
    assert abs(onset - crit[0]) < 1e-6
    end = _bisect(lambda w: not diverges(w), 0.3555, 0.36)
    assert abs(end - crit[1]) < 1e-6
    # the zone between them is reported unstable (divergence), though no sweep point falls inside
    zone = [u for u in res.unstable_ranges if u["kind"] == "divergence" and u["start"] < 0.356 < u["end"]]
    assert zone and abs(zone[0]["start"] - crit[0]) < 1e-12


def test_dissertation_flutter_fig_3_6(drives):
    """Fig. 3.6: flutter at high speed, growth rates up to about 0.25 by Ω = 2."""
    res = campbell(drives[("ch3", "dissertation")], np.linspace(0.5, 2.0, 31), 13)
    g = res.growth_rates_dimensionless
    assert 0.2 < g[-1].max() < 0.3
    flutter = [u for u in res.unstable_ranges if "flutter" in u["kind"]]
    assert flutter and flutter[-1]["end"] == 2.0
    # the refined onset is a stability boundary of Drive.modes
    onset = flutter[-1]["start"]
    assert np.max(drives[("ch3", "dissertation")].modes(13, onset - 1e-3).growth_rates_dimensionless) < 1e-8
    assert np.max(drives[("ch3", "dissertation")].modes(13, onset + 1e-3).growth_rates_dimensionless) > 1e-6


def test_dissertation_veerings_fig_3_5(drives):
    """Fig. 3.5 boxes V1 (modes 8, 9 at Ω ≈ 0.13–0.14, ω ≈ 3.9) and V2 (modes 11, 12 at Ω ≈ 0.018–0.021)."""
    res = campbell(drives[("ch3", "dissertation")], np.linspace(0, 0.2, 81), 13)
    found = {v.branches: v for v in res.veerings}
    v1, v2 = found[(8, 9)], found[(11, 12)]
    assert 0.13 <= v1.value <= 0.14 and v1.gap > 0
    assert 3.85 < res.frequencies_dimensionless[np.searchsorted(res.speeds_dimensionless, v1.value), 7] < 3.95
    assert 0.015 <= v2.value <= 0.025 and v2.gap > 0


def test_belt_fig_4_3(drives):
    """Fig. 4.3: the belt mode at 0.035 at every speed; modes 3, 4, 6 = 0.103, 0.114, 0.277 at Ω = 0.2."""
    res = campbell(drives[("ch4", "dissertation")], np.linspace(0, 2, 101), 7)
    belt = res.energy_fractions()["belt_longitudinal"]
    k = np.argmax(belt, axis=1)
    f = res.frequencies_dimensionless[np.arange(k.size), k]
    assert np.all(np.abs(f - 0.035) < 0.002)
    j = int(np.argmin(np.abs(res.speeds_dimensionless - 0.2)))
    w = res.frequencies_dimensionless[j]
    assert abs(w[1] - 0.035) < 0.002
    for mode, value in ((3, 0.103), (4, 0.114), (6, 0.277)):
        assert abs(w[mode - 1] - value) < 0.002


def test_rpm_round_trip(drives):
    d = drives[("ch3", "inertial")]
    w = np.array([0.0, 0.36, 2.0])
    np.testing.assert_allclose(speeds_from_rpm(d, speeds_to_rpm(d, w)), w, rtol=1e-14)
    # Ω = 0.36 of the Chapter 3 drive is about 96 000 rpm (MODELS.md)
    assert 9.0e4 < float(speeds_to_rpm(d, 0.36)) < 1.0e5


@pytest.mark.parametrize(
    "speeds, count",
    [
        ([-0.1, 0.2], 10),
        ([0.0, np.nan], 10),
        ([0.0, np.inf], 10),
        ([0.2, 0.1], 10),
        ([], 10),
        ([0.1, 0.2], 0),
        ([0.1, 0.2], 1000),
    ],
)
def test_bad_input(drives, speeds, count):
    with pytest.raises(InputError):
        campbell(drives[("ch3", "inertial")], speeds, count)


def test_interrupt_returns_finished_speeds(drives):
    calls = []

    def progress(done, total):
        calls.append(done)
        if len(calls) == 2:
            raise KeyboardInterrupt

    res = campbell(drives[("ch3", "inertial")], np.linspace(0, 1, 30), 8, progress, chunk=10)
    assert res.interrupted and res.speeds_dimensionless.size == 20  # both finished batches kept
    assert calls == [10, 20]


def test_cli_json_schema():
    r = CliRunner().invoke(
        main, ["campbell", "helical-ch3", "--speeds", "0:0.5:6", "--count", "6", "--json", "--formulation", "dissertation"]
    )
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["speeds_dimensionless"] == pytest.approx(np.linspace(0, 0.5, 6))
    assert len(d["modes"]) == 6 and all(len(row) == 6 for row in d["modes"])
    m = d["modes"][2][3]
    assert set(m) >= {
        "index",
        "frequency_dimensionless",
        "frequency_hz",
        "growth_rate_dimensionless",
        "energy_fractions",
        "whirl",
        "tracked_index",
        "damping_ratio",
        "log_decrement",
    }
    assert len(d["speeds_rpm"]) == 6 and d["speeds_rpm"][0] == 0.0
    assert m["index"] == 4 and set(m["energy_fractions"]) >= {"mesh", "mesh_tilt", "torsion_1", "bending_2_coupled"}
    assert d["modes"][0][0].get("rigid_body") is True
    crit = d["critical_speeds_dimensionless"]
    assert len(crit) == 4 and abs(crit[0] / 0.3578 - 1) < 0.01
    assert all(isinstance(u["start"], float) for u in d["unstable_ranges"])
    assert isinstance(d["veerings"], list)


def test_n_times_crossings_are_critical_speeds_solved_exactly(drives):
    """Every n× (n = 2, 3) crossing returned: at that speed the mode's own frequency is n·rpm/60 (Drive.modes)."""
    d = drives["ch3", "inertial"]
    res = campbell(d, np.linspace(0, 0.4, 9), count=8, orders=(2, 3))
    assert res.orders == (1.0, 2.0, 3.0)
    nx = [c for c in res.critical_speeds if c.kind == "order"]
    assert {c.order for c in nx} == {2.0, 3.0} and all(c.shaft in (1, 2) for c in nx)
    ratio = [abs(r) for r in d.system.speed_ratios()]
    for c in nx:
        m = d.modes(8, speed=c.speed_dimensionless)
        line_hz = c.order * ratio[c.shaft - 1] * c.speed_rpm / 60
        assert c.frequency_hz == pytest.approx(line_hz, rel=1e-9)
        assert np.min(np.abs(m.frequencies_hz - line_hz)) < 1e-6 * line_hz  # a mode sits on the line there
        assert m.frequencies_hz[c.mode - 1] == pytest.approx(line_hz, rel=1e-6)
        assert c.log_decrement == pytest.approx(0.0, abs=1e-9) and math.isinf(c.amplification_factor)  # undamped
    with pytest.raises(InputError, match="orders"):
        campbell(d, [0.0, 0.1], count=4, orders=(0,))


def test_cli_orders_operating_speed_margins_in_rpm():
    r = CliRunner().invoke(main, ["campbell", "helical-ch3", "--speeds", "0:40000:9 rpm", "--count", "8", "--orders", "1,2",
                                  "--operating-speed", "10000 rpm", "--json"])  # fmt: skip
    assert r.exit_code == 0, r.output
    d = json.loads(r.output)
    assert d["orders"] == [1.0, 2.0] and d["operating_speed_rpm"] == [10000.0, 10000.0]
    crit = {round(c["speed_rpm"], 6): c for c in d["critical_speeds"]}
    assert any(c["kind"] == "order" and c["order"] == 2.0 for c in crit.values())
    for m in d["separation_margins"]:  # one row per critical speed, margins as fractions of 10000 rpm
        assert round(m["critical_speed_rpm"], 6) in crit
        assert m["separation_margin"] == pytest.approx(abs(m["critical_speed_rpm"] - 10000) / 10000)
        want = 0.16 if m["critical_speed_rpm"] < 10000 else 0.26  # undamped: AF = inf
        assert m["required_margin"] == pytest.approx(want) and m["clear"] == (m["separation_margin"] >= want)
        assert m["amplification_factor"] is None
    text = CliRunner().invoke(main, ["campbell", "helical-ch3", "--speeds", "0:40000:9 rpm", "--count", "8", "--orders", "1,2",
                                     "--operating-speed", "9000,11000 rpm"]).output  # fmt: skip
    assert "API 684 separation margins to the operating speed 9000 … 11000 rpm" in text
    bad = CliRunner().invoke(main, ["campbell", "helical-ch3", "--speeds", "0:1:3", "--operating-speed", "3000 Hz"])
    assert bad.exit_code == 2 and "--operating-speed" in bad.output


def test_cli_rpm_table_and_plot(tmp_path):
    out = tmp_path / "c.png"
    r = CliRunner().invoke(
        main, ["campbell", "belt-ch4", "--rpm", "0:150000:5", "--count", "7", "--plot", str(out), "--teeth", "30"]
    )
    assert r.exit_code == 0, r.output
    assert "critical speeds" in r.output and out.stat().st_size > 10_000
    # the same speeds with the unit in the value; the table is then in Hz: its row at rest is the modes' Hz
    same = CliRunner().invoke(main, ["campbell", "belt-ch4", "--speeds", "0:150000:5 rpm", "--count", "7", "--teeth", "30"])
    assert same.exit_code == 0 and same.output.splitlines()[:7] == r.output.splitlines()[:7]
    lines = same.output.splitlines()
    assert "f in Hz" in lines[0] and lines[1].split()[2] == "f2"
    hz = Drive(belt_span_ch4()).modes(7).frequencies_hz
    np.testing.assert_allclose([float(v) for v in lines[2].split()[2:]], hz[1:], rtol=1e-4)  # 5 significant digits


@pytest.mark.parametrize(
    "args",
    [
        ["--speeds", "-1:1:5"],
        ["--speeds", "0:inf:5"],
        ["--speeds", "0:nan:5"],
        ["--speeds", "0:1:1"],
        ["--speeds", "0.5:0.5:1"],
        ["--speeds", "1:0:5"],
        ["--speeds", "0:1:5", "--count", "1"],
        ["--speeds", "0:1:5", "--teeth", "0"],
        ["--speeds", "0:1:5", "--plot", "x.txt"],
    ],
)
def test_cli_bad_input_exits_2_with_one_line(args):
    r = CliRunner().invoke(main, ["campbell", "helical-ch3", *args])
    assert r.exit_code == 2
    err = r.stderr if r.stderr_bytes is not None else r.output
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def damped_rotor(c: float = 400.0, m: float = 8.0):
    """One steel shaft with a disk (mass m, kg) on two flexible bearings with dampers c (N·s/m)."""
    import drivedyn as dd

    brg = dd.Bearing.flexible(5e6, damping=c)
    shaft = dd.Shaft.circular("s", 1.0, 0.05, 211e9, 81.2e9, 7810.0, left_bearing=brg, right_bearing=brg)
    disk = dd.Disk("rotor", "s", 0.4, 0.05, 0.025, m, 0.05, 0.03, 0.03, 0.12)
    return dd.DriveSystem("damped rotor", (shaft,), (disk,))


def _pencil_eigenvalues(M, D, K, count):
    """Lowest ``count`` roots (Im λ > 0) of det(λ²M + λD + K) = 0 from the generalized first-order
    pencil, without inverting M (an independent reference to the solvers under test)."""
    import scipy.linalg as sla

    m = M.shape[0]
    eye, zero = np.eye(m), np.zeros((m, m))
    lam = sla.eigvals(np.block([[zero, eye], [-K, -D]]), np.block([[eye, zero], [zero, M]]))
    lam = lam[lam.imag > 1e-9 * np.abs(lam).max()]
    return lam[np.argsort(lam.imag)][:count]


def test_damped_campbell_equals_per_speed_modes():
    """Bearing dampers: the Campbell diagram equals the first-order solve of Drive.modes at every
    speed (damped frequencies and decay rates), and ζ, δ are those of the eigenvalues."""
    d = Drive(damped_rotor(400.0))
    assert d.damped and d.spinning
    speeds = np.linspace(0.0, 3.0, 13)
    res = campbell(d, speeds, 10)
    assert res.backward_error < 1e-8
    for j in range(speeds.size):
        ref = _pencil_eigenvalues(d.M, speeds[j] * d.G + d.C, d.K - speeds[j] ** 2 * d.Kc, 9)
        got = res.eigenvalues[j, 1:]
        np.testing.assert_allclose(_sorted_eigenvalues(got), _sorted_eigenvalues(ref), rtol=1e-8)
    el = ~res.rigid
    lam = res.eigenvalues[:, el]
    assert np.all(lam.real < 0)  # dampers only dissipate
    zeta, dec = res.damping_ratios[:, el], res.log_decrements[:, el]
    # independent forms: ζ from |λ|, δ = 2πζ/√(1 − ζ²) (the ratio of successive peaks)
    np.testing.assert_allclose(zeta, -lam.real / np.abs(lam), rtol=1e-12)
    np.testing.assert_allclose(dec, 2 * np.pi * zeta / np.sqrt(1 - zeta**2), rtol=1e-10)
    doc = json.loads(json.dumps({"system": "x", **res.to_dict()}, allow_nan=False))
    m = doc["modes"][4][3]
    assert m["damping_ratio"] == pytest.approx(zeta[4, 2]) and m["log_decrement"] == pytest.approx(dec[4, 2])
    assert doc["modes"][0][0]["log_decrement"] == 0.0  # the rigid-body mode (λ = 0)
    assert len(doc["speeds_rpm"]) == speeds.size


def test_damped_batch_equals_per_point_modes():
    """The batch engine accepts damped drives: points equal Drive.modes (first order, at rest too)."""
    from drivedyn.study.batch import SystemSpec, is_linear, solve_points

    spec = SystemSpec(preset=None, builder=damped_rotor, nominal_values=(("c", 400.0), ("m", 8.0)))
    assert is_linear(spec, "m") and not is_linear(spec, "c")  # c is rebuilt per value, m is split
    pts = np.array([[100.0, 8.0], [400.0, 5.0], [400.0, 12.0], [900.0, 8.0]])
    for speed in (0.0, 0.5):
        res = solve_points(spec, ("c", "m"), pts, count=8, speed=speed)
        for i, (c, m) in enumerate(pts):
            d = Drive(damped_rotor(c, m))
            ref = _pencil_eigenvalues(d.M, speed * d.G + d.C, d.K - speed**2 * d.Kc, 7)
            np.testing.assert_allclose(_sorted_eigenvalues(res.eigenvalues[i, 1:]), _sorted_eigenvalues(ref), rtol=1e-8)


@pytest.mark.parametrize("speed", [0.0, 0.5])
def test_damped_sensitivities_match_differences_of_the_roots(speed):
    """∂λ/∂p of a damped drive (first-order form, left and right eigenvectors) against central
    differences of the pencil's roots, for a linear (disk mass) and a rebuilt (damper) parameter."""
    from drivedyn.study.batch import SystemSpec
    from drivedyn.study.sensitivity import frequency_sensitivities

    spec = SystemSpec(preset=None, builder=damped_rotor, nominal_values=(("c", 400.0), ("m", 8.0)))
    sens = frequency_sensitivities(spec, ["m", "c"], count=7, speed=speed)

    def roots(**kw):
        d = Drive(damped_rotor(**kw))
        return _pencil_eigenvalues(d.M, speed * d.G + d.C, d.K - speed**2 * d.Kc, 6)

    for p, p0 in (("m", 8.0), ("c", 400.0)):
        h = 1e-4 * p0
        fd = (roots(**{p: p0 + h}) - roots(**{p: p0 - h})) / (2 * h)
        got = sens.d_eigenvalue[p][1:]
        # u/v pairs are degenerate at rest: compare the sorted derivatives of each part
        np.testing.assert_allclose(np.sort(got.imag), np.sort(fd.imag), rtol=1e-5, atol=1e-9 * np.abs(fd).max())
        np.testing.assert_allclose(np.sort(got.real), np.sort(fd.real), rtol=1e-5, atol=1e-9 * np.abs(fd).max())


def test_campbell_on_processes_and_the_cli_workers_equal_serial(drives):
    """Chunks of speeds on worker processes: the same diagram bit for bit (same chunks, same
    Ritz subspace); `campbell --workers 2 --json` prints the serial JSON."""
    d = drives[("ch3", "inertial")]
    s = np.linspace(0.0, 1.0, 30)
    a = campbell(d, s, 8, chunk=10)
    b = campbell(d, s, 8, chunk=10, backend="processes", workers=2)
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())
    args = ["campbell", "helical-ch3", "--speeds", "0:1:70", "--count", "6", "--json", "--bending", "8", "--torsion", "6"]
    serial, parallel = CliRunner().invoke(main, args), CliRunner().invoke(main, [*args, "--workers", "2"])
    assert serial.exit_code == 0 and parallel.exit_code == 0, serial.output + parallel.output
    assert json.loads(serial.stdout) == json.loads(parallel.stdout)


def test_print_campbell_result_is_the_cli_table():
    from pathlib import Path

    import drivedyn as dd

    path = str(Path(__file__).resolve().parents[1] / "examples" / "spur_custom.toml")
    out = CliRunner().invoke(main, ["campbell", path, "--speeds", "0:3000:4 rpm", "--count", "5", "--teeth", "25"]).output
    d = dd.load(path)
    res = campbell(d, speeds_from_rpm(d, np.linspace(0, 3000, 4)), count=5, teeth=25)
    assert out.startswith(str(res) + "\n")  # then the separation margins to the file's 1500 rpm
    assert "f in Hz" in repr(res).splitlines()[0] and len(repr(res)) < 5000  # a table, not a dump of the arrays


def test_cli_dimensionless_on_request(tmp_path):
    png = tmp_path / "c.png"
    args = ["campbell", "helical-ch3", "--speeds", "0:40000:5 rpm", "--count", "6"]
    hz = CliRunner().invoke(main, args).output.splitlines()
    dim = CliRunner().invoke(main, [*args, "--dimensionless", "--plot", str(png)]).output.splitlines()
    assert "f in Hz" in hz[0] and "ω dimensionless" in dim[0] and dim[1].split()[2] == "ω2"
    d = Drive(helical_pair_ch3())
    ratio = float(hz[2].split()[2]) / float(dim[2].split()[2])  # Hz per unit of ω: 1/(2π·T0)
    assert ratio == pytest.approx(float(d.scales.frequency_hz(1.0)), rel=1e-4)
    assert png.stat().st_size > 10_000
