"""Campbell critical speeds of backward whirl: named where anisotropic bearings let an unbalance excite them.

An unbalance is a force turning with its shaft: it does work on a mode only through the part of the
mode's orbit that turns with the shaft.  On isotropic bearings a backward whirl is a circle turning
against the spin (that part is round-off), on anisotropic ones an ellipse with a forward part.  The
independent check is the unbalance response (a direct solve at every speed): it peaks at a backward
critical speed named by the Campbell diagram, and not at the backward crossing of the isotropic rotor.
"""

import json

import numpy as np
import pytest
from click.testing import CliRunner

import drivedyn as dd
from drivedyn.cli import main
from drivedyn.config import system_toml
from drivedyn.study.campbell import BACKWARD_EXCITED_MIN, campbell, speeds_from_rpm
from drivedyn.unbalance import Unbalance, unbalance_response

E, G, RHO = 2.0e11, 8.0e10, 7800.0


def rotor(k_coupled: float, disk_at: float = 0.2) -> dd.Drive:
    b = dd.Bearing("flexible", 2e6, k_coupled, 0.0, 0.0, 0.0, 30.0, 30.0)  # damped, k_uncoupled = 2 MN/m
    sh = dd.Shaft.circular("s", 0.8, 0.04, E, G, RHO, left_bearing=b, right_bearing=b)
    disk = dd.Disk("rotor", "s", disk_at, 0.0, 0.0, 10.0, 0.16, 0.08, 0.08, 0.1)  # off centre: gyroscopic
    return dd.Drive(dd.DriveSystem("rotor", (sh,), (disk,)), dd.BasisSizes(8, 4))


def first_backward(res):
    return next(c for c in res.crossings if c.whirl == "backward" and c.kind == "1x")


@pytest.mark.parametrize("k_coupled", [2e6, 3e6])
def test_backward_critical_named_where_the_unbalance_response_peaks(k_coupled):
    drive = rotor(k_coupled)
    res = campbell(drive, speeds_from_rpm(drive, np.linspace(100.0, 6000.0, 30)), 6)
    bw = first_backward(res)
    peaks = [p.speed_rpm for p in unbalance_response(drive, Unbalance(1e-4, disk="rotor"), np.linspace(2500.0, 4500.0, 2001), stations=["rotor"]).peaks()]
    near = [p for p in peaks if abs(p - bw.speed_rpm) < 5.0]  # a peak within 5 rpm (the response's step is 1 rpm)
    if k_coupled == 2e6:  # isotropic: a circular backward orbit, not excited, not a critical speed, no peak
        assert bw.forward_fraction < 1e-12 and bw not in res.critical_speeds and not near
        assert len(peaks) == 1
    else:  # anisotropic: an elliptical backward orbit with a forward part, critical, and the response peaks there
        assert bw.forward_fraction > 0.1 and bw in res.critical_speeds and near
    fw = next(c for c in res.crossings if c.whirl == "forward" and c.kind == "1x")
    assert fw in res.critical_speeds and fw.forward_fraction > 0.5


def test_isotropic_rotor_without_gyroscopic_coupling_names_its_critical_speed():
    """A disk at mid-span: forward and backward whirl meet 1× at one speed (a double root of the crossing
    problem); the two are told apart by their orbit momentum, and the forward one is the critical speed."""
    drive = rotor(2e6, disk_at=0.4)
    res = campbell(drive, speeds_from_rpm(drive, np.linspace(100.0, 6000.0, 30)), 6)
    first = [c for c in res.crossings if c.kind == "1x" and c.speed_rpm < 4000]
    assert sorted(c.whirl for c in first) == ["backward", "forward"]
    (crit,) = [c for c in res.critical_speeds if c.speed_rpm < 4000]
    (peak,) = unbalance_response(drive, Unbalance(1e-4, disk="rotor"), np.linspace(2500.0, 4000.0, 1501), stations=["rotor"]).peaks()
    assert crit.whirl == "forward" and abs(crit.speed_rpm - peak.speed_rpm) < 5.0


def test_campbell_command_labels_backward_critical_speeds(tmp_path):
    path = tmp_path / "rotor.toml"
    path.write_text(system_toml(rotor(3e6).system))
    args = ["campbell", str(path), "--speeds", "100:6000:30 rpm", "--count", "6"]
    r = CliRunner().invoke(main, [*args, "--json"])
    assert r.exit_code == 0, r.output
    crit = json.loads(r.output)["critical_speeds"]
    bw = [c for c in crit if c["whirl"] == "backward"]
    assert bw and all(c["forward_fraction"] >= BACKWARD_EXCITED_MIN for c in bw)
    r = CliRunner().invoke(main, [*args, "--plot", str(tmp_path / "c.png")])
    assert r.exit_code == 0 and (tmp_path / "c.png").stat().st_size > 0
    line = next(ln for ln in r.output.splitlines() if "backward whirl crosses the 1× line" in ln)
    assert "forward part" in line and f">= {100 * BACKWARD_EXCITED_MIN:g} %: excited by unbalance" in line


def test_planar_modes_of_strongly_anisotropic_bearings_are_critical_where_the_response_peaks():
    """A disk at mid-span on bearings three times stiffer in one plane: the modes cross 1× as straight-line
    orbits (no whirl, half forward); both are critical speeds, where the unbalance response peaks."""
    drive = rotor(6e6, disk_at=0.4)
    res = campbell(drive, speeds_from_rpm(drive, np.linspace(100.0, 6000.0, 30)), 6)
    planar = [c for c in res.crossings if c.kind == "1x" and c.whirl is None]
    assert len(planar) == 2 and all(c in res.critical_speeds and abs(c.forward_fraction - 0.5) < 1e-6 for c in planar)
    peaks = unbalance_response(drive, Unbalance(1e-4, disk="rotor"), np.linspace(2500.0, 4500.0, 2001), stations=["rotor"]).peaks()
    assert len(peaks) == 2
    for c, p in zip(planar, peaks):
        assert abs(c.speed_rpm - p.speed_rpm) < 5.0


def test_a_coupled_mode_seen_at_the_pinion_is_named_where_the_pinion_unbalance_response_peaks():
    """The fluid-film gear pair: a wheel-dominated mode (largest orbit on the wheel shaft) crosses the pinion's
    1× line at ≈5860 rpm with a forward circle on the pinion of about a third of its orbit: an unbalance of the
    pinion drives it (the response peaks there), so it is a critical speed of shaft 1.  Every named 1× critical
    has a response peak within 1 % and every response peak a named critical; a coupled mode whose pinion circle
    is below COUPLED_EXCITED_MIN of its orbit (≈6670 rpm, 12 %) has no peak and is not named."""
    from pathlib import Path

    drive = dd.Drive(dd.load_system(Path(__file__).resolve().parents[1] / "examples" / "gear-pair-fluid-film.toml"))
    res = campbell(drive, speeds_from_rpm(drive, np.linspace(0.0, 9000.0, 61)), 8)
    named = np.array([c.speed_rpm for c in res.critical_speeds if c.kind == "1x" and c.shaft == 1])
    peaks = np.array([p.speed_rpm for p in unbalance_response(drive, Unbalance(1e-4, disk="pinion"), np.linspace(4000.0, 9000.0, 1001)).peaks()])
    assert named.size and peaks.size
    assert np.all(np.min(np.abs(named[:, None] - peaks[None, :]) / named[:, None], axis=1) < 0.01), (named, peaks)
    assert np.all(np.min(np.abs(peaks[:, None] - named[None, :]) / peaks[:, None], axis=1) < 0.01), (named, peaks)
    assert np.any(np.abs(named - 5860.0) < 60.0)  # the wheel-dominated mode, inside the 5000–6000 rpm range
