"""Parameter sweeps: MAC tracking through crossings, veering detection, JSON schema, command line.

Independent checks: the pure shaft-1 torsion mode has the closed form ω = (π/2)·sqrt(K1/K3)/a
(both shaft-1 segments have length a, so the quarter-wave twists of the two segments meet at the
disk), computed here from Table 2.3 by hand; a pure bending mode of shaft 2 does not depend on K1
at all.  A sweep that followed sorted ranks would put the torsion frequency on the wrong label
after the crossing.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from drivedyn import PRESETS, InputError
from drivedyn.cli import main
from drivedyn.study.sweep import TABLE_2_4, nominal_value, preset_factory, sweep

SPUR = PRESETS["spur-ch2"]

# Table 2.3 by hand: K3 = ρJ1/(ρA1·L1²) = d1²/(8·L1²); a = 0.38/0.8 (dimensionless)
K3_HAND = 0.045**2 / (8 * 0.8**2)
A_HAND = 0.38 / 0.8


def torsion_closed_form(k1):
    return (math.pi / 2) * np.sqrt(np.asarray(k1) / K3_HAND) / A_HAND


@pytest.fixture(scope="module")
def k1_sweep():
    # K1 from 0.9 to 2.1: mode 21 (pure shaft-1 torsion) crosses the pure shaft-2 bending
    # modes 23, 24, 25, and modes 22 and 26 veer (dissertation: K1 1.40 → 2.02)
    return sweep(preset_factory(SPUR), "K1", np.linspace(0.9, 2.1, 31), count=30, progress=False)


def test_branches_are_named_at_the_nominal_value(k1_sweep):
    assert nominal_value(preset_factory(SPUR), "K1") == pytest.approx(1.36)
    j = int(np.argmin(abs(k1_sweep.values - 1.36)))
    assert k1_sweep.reference == k1_sweep.values[j]
    np.testing.assert_array_equal(k1_sweep.labels[j], np.arange(1, 31))


def test_tracking_follows_a_torsion_mode_through_bending_modes(k1_sweep):
    r = k1_sweep
    w21 = r.branch(21)
    # the tracked branch is the closed-form torsion mode everywhere, on both sides of the crossings
    np.testing.assert_allclose(w21, torsion_closed_form(r.values), rtol=1e-8)
    assert np.nanmin(r.branch_fractions(21)["torsion_1"]) > 1 - 1e-9
    # branch 23 is pure uncoupled-plane bending of shaft 2: constant and unaffected by K1
    w23 = r.branch(23)
    assert np.nanmax(w23) - np.nanmin(w23) < 1e-8 * w23[0]
    assert np.nanmin(r.branch_fractions(23)["bending_2_uncoupled"]) > 1 - 1e-9
    # ...and the two swap sorted ranks: torsion below the bending mode at the start, above at the end
    rank21, rank23 = r.sorted_rank(21), r.sorted_rank(23)
    assert rank21[0] < rank23[0] and rank21[-1] > rank23[-1]
    # following sorted rank 21 instead would leave the torsion curve after the crossing
    assert abs(r.frequencies[-1, 20] - torsion_closed_form(r.values[-1])) > 5.0
    # no veering is reported at a true crossing of uncoupled modes
    assert not r.veerings_between(21, 23)


def test_veering_22_26_in_k1(k1_sweep):
    found = k1_sweep.veerings_between(22, 26)
    assert len(found) == 1
    v = found[0]
    assert 1.40 <= v.value <= 2.02  # closest approach inside the dissertation's range
    assert 0 < v.relative_gap < 0.1
    lo, hi = k1_sweep.exchange_interval(v)
    assert lo < 2.0 and hi > 1.4  # the exchange overlaps 1.4–2.0
    # character exchange as described: 26 flexural → torsional, 22 torsional → flexural
    f26, f22 = k1_sweep.branch_fractions(26), k1_sweep.branch_fractions(22)
    j0, j1 = int(np.argmin(abs(k1_sweep.values - 1.4))), int(np.argmin(abs(k1_sweep.values - 2.0)))
    assert f26["torsion_1"][j0] < 0.2 and f26["torsion_1"][j1] > 0.8
    assert f22["bending_2_coupled"][j0] < 0.3 and f22["bending_2_coupled"][j1] > 0.8


def test_no_veering_between_degenerate_pairs(k1_sweep):
    # antisymmetric bending modes come in exactly degenerate u/v pairs (mid-span disks)
    r = k1_sweep
    pairs = [(k, k + 1) for k in range(2, 30) if abs(r.branch(k)[0] - r.branch(k + 1)[0]) < 1e-7 * r.branch(k)[0]]
    assert pairs, "the nominal drive has degenerate pairs"
    for a, b in pairs:
        assert not r.veerings_between(a, b)
    for v in r.veerings:
        assert v.gap > 1e-6 * v.value


def test_sweep_through_an_exact_degeneracy_keeps_planes_apart():
    # K8 stiffens the coupled plane of shaft 2 only: the v-plane antisymmetric mode crosses its
    # u-plane partner exactly at the nominal K8 = K7 = 1.4 (a point of the grid)
    r = sweep(preset_factory(SPUR), "K8", np.linspace(1.2, 1.6, 11), count=30, progress=False)
    for b in range(2, 31):
        fr = r.branch_fractions(b)
        ends = [0, -1]
        for c in ("bending_2_uncoupled", "bending_2_coupled"):
            # a branch that is pure one plane before the crossing is pure the same plane after it
            if fr[c][0] > 0.999:
                assert fr[c][-1] > 0.999, (b, c, [fr[c][e] for e in ends])
    assert not any(set(v.branches) in ({24, 25}, {23, 24}) and v.relative_gap < 1e-3 for v in r.veerings)


def test_lengths_scale_keeps_gears_mid_span():
    f = preset_factory(SPUR)
    s = f(lengths_scale=0.5)
    sh1, sh2 = s.shafts
    g1, g2 = s.disk("gear1"), s.disk("gear2")
    assert sh1.length == pytest.approx(0.4) and sh2.length == pytest.approx(0.5)
    assert g1.position + g1.thickness / 2 == pytest.approx(sh1.length / 2)
    assert g2.position + g2.thickness / 2 == pytest.approx(sh2.length / 2)
    assert g1.thickness == pytest.approx(0.04)


def test_sweep_json_schema():
    r = sweep(preset_factory(SPUR), "km", [40.0, 47.0, 55.0], count=6, progress=False)
    d = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert d["param"] == "km"
    assert d["values"] == [40.0, 47.0, 55.0]
    assert len(d["modes"]) == 3
    for row in d["modes"]:
        assert [m["index"] for m in row] == list(range(1, 7))
        freqs = [m["frequency_dimensionless"] for m in row]
        assert freqs == sorted(freqs)
        for m in row:
            assert set(m) >= {"index", "frequency_dimensionless", "frequency_hz", "energy_fractions", "tracked_index"}
            assert isinstance(m["tracked_index"], int)
            assert set(m["energy_fractions"]) == set(TABLE_2_4) == set(m["energies"])
            # absolute energies of the mass-normalised mode sum to ω²/2 (Rayleigh); fractions are theirs
            total = sum(m["energies"].values())
            assert total == pytest.approx(m["frequency_dimensionless"] ** 2 / 2, rel=1e-9, abs=1e-12)
            if total > 0:
                for c, e in m["energies"].items():
                    assert m["energy_fractions"][c] == pytest.approx(e / total, rel=1e-9, abs=1e-12)
        assert sorted(m["tracked_index"] for m in row) == sorted({m["tracked_index"] for m in row})
    # at the nominal km the tracked labels are the sorted ranks
    assert [m["tracked_index"] for m in d["modes"][1]] == list(range(1, 7))
    assert isinstance(d["veerings"], list)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"values": [1.0]}, "values"),
        ({"values": [40.0, float("nan")]}, "values"),
        ({"values": [40.0, 50.0], "count": 0}, "count"),
    ],
)
def test_sweep_rejects_bad_input(kwargs, field):
    with pytest.raises(InputError) as e:
        sweep(preset_factory(SPUR), "km", progress=False, **kwargs)
    assert e.value.field == field


def test_sweep_command_json_and_plot(tmp_path):
    png = tmp_path / "sweep.png"
    res = CliRunner().invoke(
        main,
        ["sweep", "spur-ch2", "--param", "km", "--values", "40:55:3", "--count", "5", "--json", "--plot", str(png), "--quiet"],
    )
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["param"] == "km" and len(d["values"]) == 3 and len(d["modes"][0]) == 5
    assert png.stat().st_size > 1000


def test_sweep_command_workers_json_equals_serial():
    """`sweep --workers 2 --json` is the sweep itself on two processes: the same JSON as serial."""
    args = ["sweep", "spur-ch2", "--param", "km", "--values", "40:55:9", "--count", "5", "--bending", "8", "--torsion", "6",
            "--json", "--quiet", "--chunk", "3"]  # fmt: skip
    serial = CliRunner().invoke(main, args)
    parallel = CliRunner().invoke(main, [*args, "--workers", "2"])
    assert serial.exit_code == 0 and parallel.exit_code == 0, serial.output + parallel.output
    assert json.loads(serial.stdout) == json.loads(parallel.stdout)


@pytest.mark.parametrize(
    "values, word",
    [
        ("40:50:1", "N >= 2"),
        ("nan:50:3", "finite"),
        ("50:40:3", "START:STOP:N"),
        ("40:50", "START:STOP:N"),
        ("40:50:x", "integer"),
    ],
)
def test_sweep_command_bad_values(values, word):
    res = CliRunner().invoke(main, ["sweep", "spur-ch2", "--param", "km", "--values", values, "--count", "3", "--quiet"])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "--values" in lines[0] and word in lines[0]
    assert "Traceback" not in res.output


def test_sweep_command_unknown_param():
    res = CliRunner().invoke(main, ["sweep", "spur-ch2", "--param", "kmm", "--values", "40:50:3", "--quiet"])
    assert res.exit_code == 2
    line = res.stderr.strip()
    assert "\n" not in line and "--param" in line and "'km'" in line


def test_branch_slope_equals_mesh_energy_relation():
    # Hellmann–Feynman for mass-normalised modes: dω/dkm = δ²/(2ω) = E_mesh/(km·ω); checked
    # against a central difference of the tracked branches (the relation the ch2 report uses)
    h = 1e-3
    r = sweep(preset_factory(SPUR), "km", [47.0 - h, 47.0, 47.0 + h], count=30, progress=False)
    for b in (20, 22, 26):
        w = r.branch(b)
        fd = (w[2] - w[0]) / (2 * h)
        exact = r.branch_energies(b)["mesh"][1] / (47.0 * w[1])  # per N/m: E_mesh ∝ km in any units
        assert fd == pytest.approx(exact, rel=1e-5)


def test_interrupted_sweep_keeps_the_finished_points(monkeypatch):
    """Ctrl-C during a sweep returns the chunks already solved, tracked, flagged interrupted."""
    import drivedyn as dd
    from drivedyn.study import sweep as sweep_module

    real, calls = sweep_module._evaluate_chunk, []

    def evaluate(task):
        calls.append(task[0])
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(sweep_module, "_evaluate_chunk", evaluate)
    res = sweep(preset_factory(SPUR), "km", [20.0, 30.0, 40.0, 50.0, 60.0], count=6, basis=dd.BasisSizes(8, 6), progress=False,
                reference=20.0, chunk=2)  # fmt: skip
    assert res.interrupted
    assert list(res.values) == [20.0, 30.0, 40.0, 50.0]
    assert res.frequencies.shape == (4, 6)


def test_engine_sweep_equals_a_fresh_drive_per_point():
    """The batch engine against the path it replaced: a Drive built and solved at every value."""
    import drivedyn as dd
    from drivedyn.study.tracking import signature

    basis = dd.BasisSizes(8, 6)
    values = np.linspace(20.0, 80.0, 7)
    for param, vals, speed, factory in (
        ("km", values, 0.0, preset_factory(SPUR)),
        ("L2", np.linspace(0.9, 1.1, 4), 0.0, preset_factory(SPUR)),  # geometry: rebuilt per value
        ("kb", np.linspace(2e4, 6e4, 4), 0.3, preset_factory(PRESETS["belt-ch4"])),  # spinning
    ):
        r = sweep(factory, param, vals, count=12, basis=basis, speed=speed, progress=False)
        for j, v in enumerate(vals):
            md = dd.Drive(factory(**{param: float(v)}), basis).modes(r.signatures.shape[2], speed)
            np.testing.assert_allclose(r.frequencies[j], md.frequencies_dimensionless[:12], rtol=1e-9, atol=1e-9)
            np.testing.assert_allclose(r.frequencies_hz[j], md.frequencies_hz[:12], rtol=1e-9, atol=1e-9)
            # energies and kinetic-energy signatures (MAC = 1 up to the sign/phase of a mode) agree
            # except within degenerate pairs, where only the pair's span is defined
            f = md.frequencies_dimensionless
            isolated = np.r_[True, np.diff(f) > 1e-6 * f[-1]] & np.r_[np.diff(f) > 1e-6 * f[-1], True]
            for c in r.energies:
                np.testing.assert_allclose(r.energies[c][j][isolated[:12]], np.abs(md.energies[c][:12])[isolated[:12]], rtol=1e-7,
                                           atol=1e-9 * f.max() ** 2)  # fmt: skip
            mac = np.abs(np.sum(signature(md).conj() * r.physical_signatures(j), axis=0)) ** 2
            np.testing.assert_allclose(mac[isolated], 1.0, atol=1e-7)


def test_sweep_on_processes_equals_serial_bit_for_bit():
    import drivedyn as dd

    kw = {"count": 8, "basis": dd.BasisSizes(8, 6), "progress": False, "chunk": 4}
    a = sweep(preset_factory(SPUR), "km", np.linspace(20, 80, 12), **kw)
    b = sweep(preset_factory(SPUR), "km", np.linspace(20, 80, 12), backend="processes", workers=2, **kw)
    assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())


def test_sweep_on_a_dask_scheduler_equals_serial():
    """A running Dask cluster (its address, as `--scheduler` gives it) returns the serial sweep."""
    import drivedyn as dd

    distributed = pytest.importorskip("distributed")
    kw = {"count": 6, "basis": dd.BasisSizes(8, 6), "progress": False, "chunk": 3}
    ref = sweep(preset_factory(SPUR), "km", np.linspace(30, 60, 7), **kw)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None, silence_logs=40) as cluster:
        got = sweep(preset_factory(SPUR), "km", np.linspace(30, 60, 7), scheduler=cluster.scheduler_address, **kw)
    assert json.dumps(got.to_dict()) == json.dumps(ref.to_dict())


def test_sweep_values_take_a_unit_and_the_table_is_in_hz():
    """'--values "40:50:3 kN/m"' is 40000…50000 N/m of km: the same sweep as the SI numbers; the table in Hz."""
    base = ["sweep", "spur-ch2", "--param", "km", "--count", "4", "--bending", "8", "--torsion", "6", "--quiet"]
    si = CliRunner().invoke(main, [*base, "--values", "40000:50000:3", "--json"])
    unit = CliRunner().invoke(main, [*base, "--values", "40:50:3 kN/m", "--json"])
    assert si.exit_code == 0 and unit.exit_code == 0, unit.output
    assert json.loads(unit.output) == json.loads(si.output)
    text = CliRunner().invoke(main, [*base, "--values", "40:50:3 kN/m"]).output
    assert "km = 40000 … 50000 N/m" in text and "natural frequencies in Hz" in text
    first = json.loads(si.output)["modes"][0]  # the modes at the first value, each with its frequency in Hz
    row = [float(v) for v in text.splitlines()[2].split()[1:]]
    np.testing.assert_allclose(row, [m["frequency_hz"] for m in first], rtol=1e-4, atol=1e-9)
    bad = CliRunner().invoke(main, [*base, "--values", "40:50:3 kg"])
    assert bad.exit_code == 2 and "--values" in bad.stderr and "(N/m)" in bad.stderr
    bad = CliRunner().invoke(main, ["sweep", "spur-ch2", "--param", "K1", "--values", "1:2:3 mm", "--quiet"])
    assert bad.exit_code == 2 and "dimensionless" in bad.stderr


def test_study_values_take_a_unit(tmp_path):
    import xarray as xr

    base = ["study", "spur-ch2", "--param", "km", "--count", "4", "--bending", "8", "--torsion", "6", "--quiet", "--backend", "serial"]
    a, b = tmp_path / "a.nc", tmp_path / "b.nc"
    assert CliRunner().invoke(main, [*base, "--values", "40:50:3 kN/m", "--out", str(a)]).exit_code == 0
    assert CliRunner().invoke(main, [*base, "--values", "40000:50000:3", "--out", str(b)]).exit_code == 0
    with xr.open_dataset(a) as da, xr.open_dataset(b) as db:
        np.testing.assert_array_equal(da["frequency_hz"].values, db["frequency_hz"].values)
    bad = CliRunner().invoke(main, [*base, "--values", "40:50:3 mm", "--out", str(tmp_path / "c.nc")])
    assert bad.exit_code == 2 and "--values" in bad.stderr and not (tmp_path / "c.nc").exists()
