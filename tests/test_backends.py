"""Study execution: back-ends agree, interrupted studies resume to the same dataset, CLI, tolerance."""

import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from drivedyn import BasisSizes, InputError
from drivedyn.study import store, tolerance
from drivedyn.study.backends import grid_points, run_study, study_command
from drivedyn.study.batch import SystemSpec, solve_points

SPEC = SystemSpec.of("spur-ch2", basis=BasisSizes(7, 5))
NAMES = ("km", "K8")
POINTS = grid_points(NAMES, [np.linspace(10.0, 120.0, 6), np.linspace(0.5, 1.8, 5)])


def test_grid_points_order():
    g = grid_points(("a", "b"), [[1, 2], [10, 20, 30]])
    assert g.tolist() == [[1, 10], [1, 20], [1, 30], [2, 10], [2, 20], [2, 30]]


def test_serial_study_is_the_batch_solution(tmp_path):
    ds = run_study(SPEC, NAMES, POINTS, tmp_path / "s.nc", count=12, backend="serial", chunk=7, progress=False)
    ref = solve_points(SPEC, NAMES, POINTS, count=12)
    np.testing.assert_array_equal(ds["frequency_hz"].values, ref.frequencies_hz)
    assert ds["completed"].values.all()
    assert ds.attrs["system"] == "spur-ch2" and ds.attrs["basis_bending"] == 7 and ds.attrs["drivedyn_version"]
    fr = ref.energy_fractions()
    np.testing.assert_array_equal(ds["energy_fraction"].sel(category="mesh").values, fr["mesh"])
    g = store.as_grid(ds)
    assert g["frequency_hz"].dims == ("mode", "km", "K8") or set(g["frequency_hz"].dims) == {"mode", "km", "K8"}
    assert g.sizes["km"] == 6 and g.sizes["K8"] == 5


def test_study_stores_sensitivities_beside_energies(tmp_path):
    ds = run_study(SPEC, NAMES, POINTS[:6], tmp_path / "s.nc", count=12, backend="serial", progress=False, sensitivities=True)
    ref = solve_points(SPEC, NAMES, POINTS[:6], count=12, sensitivities=True)
    hz = 1 / (2 * np.pi * ref.time_scale[:, None])
    for n in NAMES:
        np.testing.assert_array_equal(ds["frequency_hz_sensitivity"].sel(parameter=n).values, ref.d_omega[n] * hz)


def test_processes_and_dask_give_the_serial_dataset(tmp_path):
    serial = run_study(SPEC, NAMES, POINTS, tmp_path / "a.nc", count=12, backend="serial", chunk=5, progress=False)
    procs = run_study(SPEC, NAMES, POINTS, tmp_path / "b.nc", count=12, backend="processes", workers=2, chunk=5, progress=False)
    pytest.importorskip("distributed")
    dask = run_study(SPEC, NAMES, POINTS, tmp_path / "c.nc", count=12, backend="dask", workers=2, chunk=5, progress=False)
    for ds in (procs, dask):
        xr.testing.assert_identical(ds, serial)


def test_dask_scheduler_address(tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None, silence_logs=40) as cluster:
        ds = run_study(SPEC, NAMES, POINTS[:12], tmp_path / "d.nc", count=8, scheduler=cluster.scheduler_address, chunk=3, progress=False)
    ref = run_study(SPEC, NAMES, POINTS[:12], tmp_path / "s.nc", count=8, backend="serial", chunk=3, progress=False)
    xr.testing.assert_identical(ds, ref)


KILLED = textwrap.dedent(
    """
    import sys, time
    import numpy as np
    from drivedyn import BasisSizes
    from drivedyn.study.backends import grid_points, run_study
    from drivedyn.study.batch import SystemSpec

    def slow(done, total):  # the harness: report each written chunk, leave time to be killed
        print("written", done, flush=True)
        time.sleep(0.4)

    if __name__ == "__main__":
        spec = SystemSpec.of("spur-ch2", basis=BasisSizes(7, 5))
        pts = grid_points(("km", "K8"), [np.linspace(10.0, 120.0, 6), np.linspace(0.5, 1.8, 5)])
        run_study(spec, ("km", "K8"), pts, sys.argv[1], count=12, backend="serial", chunk=3, progress=False, on_chunk=slow)
    """
)


def test_killed_study_resumes_to_the_same_dataset(tmp_path):
    script = tmp_path / "run.py"
    script.write_text(KILLED)
    out = tmp_path / "killed.nc"
    proc = subprocess.Popen([sys.executable, str(script), str(out)], stdout=subprocess.PIPE, text=True)
    seen = 0
    for line in proc.stdout:  # wait for two chunks on disk, then kill without warning
        seen += line.startswith("written")
        if seen == 2:
            os.kill(proc.pid, signal.SIGKILL)
            break
    proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    done = store.completed(out)
    assert 0 < done.sum() < len(POINTS)
    calls = []
    resumed = run_study(SPEC, NAMES, POINTS, out, count=12, backend="serial", chunk=3, progress=False, on_chunk=lambda d, n: calls.append(d))
    assert calls[0] > 3  # started from what the killed run had finished
    fresh = run_study(SPEC, NAMES, POINTS, tmp_path / "fresh.nc", count=12, backend="serial", chunk=3, progress=False)
    xr.testing.assert_identical(resumed, fresh)
    xr.testing.assert_identical(store.load(out), fresh)


def test_resume_with_other_workers_and_default_chunks(tmp_path):
    out = tmp_path / "s.nc"
    first = run_study(SPEC, NAMES, POINTS, out, count=8, backend="serial", chunk=4, progress=False)
    again = run_study(SPEC, NAMES, POINTS, out, count=8, backend="processes", workers=2, progress=False)  # nothing left to do
    xr.testing.assert_identical(first, again)


def test_resume_refuses_another_study(tmp_path):
    out = tmp_path / "s.nc"
    run_study(SPEC, NAMES, POINTS[:4], out, count=8, backend="serial", progress=False)
    with pytest.raises(InputError, match="same study"):
        run_study(SPEC, NAMES, POINTS[:5], out, count=8, backend="serial", progress=False)
    ds = run_study(SPEC, NAMES, POINTS[:5], out, count=8, backend="serial", progress=False, resume=False)
    assert ds.sizes["point"] == 5


def test_bad_values_fail_before_numerics(tmp_path):
    with pytest.raises(InputError, match="stiffness"):
        run_study(SPEC, ("km",), np.array([[47.0], [-1.0]]), tmp_path / "x.nc", backend="serial", progress=False)
    assert not (tmp_path / "x.nc").exists()


def test_tolerance_samples_are_reproducible_and_bounded():
    d = {"km": "uniform:5%", "K8": "normal:2%"}
    n1, v1 = tolerance.sample_points(SPEC, d, 200, seed=3)
    n2, v2 = tolerance.sample_points(SPEC, d, 200, seed=3)
    _, v3 = tolerance.sample_points(SPEC, d, 200, seed=4)
    assert n1 == n2 == ("km", "K8")
    np.testing.assert_array_equal(v1, v2)
    assert not np.array_equal(v1, v3)
    km0, k80 = SPEC.nominal("km"), SPEC.nominal("K8")
    assert np.all(np.abs(v1[:, 0] / km0 - 1) <= 0.05)
    assert abs(np.std(v1[:, 1]) / k80 - 0.02) < 0.004  # σ = 2 %, 200 draws
    with pytest.raises(InputError, match="uniform"):
        tolerance.Distribution.parse("gauss:3")


def test_tolerance_study_statistics(tmp_path):
    # km uniform ±5 %: mode 20 (mesh-coupled, rising with km) stays between its values at 0.95 km
    # and 1.05 km; a fixed-parameter mode (21, shaft-1 torsion) does not move at all
    names, values = tolerance.sample_points(SPEC, {"km": "uniform:5%"}, 64, seed=1)
    ds = run_study(SPEC, names, values, tmp_path / "t.nc", count=22, backend="serial", progress=False)
    km0 = SPEC.nominal("km")
    lo, hi = (SPEC.drive({"km": km0 * s}).modes(22).frequencies_hz for s in (0.95, 1.05))
    exc = [float(lo[19]), 2 * float(hi[19])]
    st = tolerance.statistics(ds, [20, 21], exc)
    m20, m21 = st["modes"][20], st["modes"][21]
    assert lo[19] <= m20["min_hz"] < m20["mean_hz"] < m20["max_hz"] <= hi[19]
    assert m21["std_hz"] < 1e-9 * m21["mean_hz"]
    f20 = ds["frequency_hz"].sel(mode=20).values
    assert m20["probability_within_margin"] == pytest.approx(np.mean(np.abs(f20 - exc[0]) / exc[0] < 0.05))
    tolerance.histogram(ds, [20, 21], tmp_path / "h.png", exc)
    assert (tmp_path / "h.png").stat().st_size > 1000


def test_study_command(tmp_path):
    runner = CliRunner()
    out = tmp_path / "grid.nc"
    args = ["spur", "--param", "km", "--values", "20:80:3", "--param", "K8", "--values", "1.0,1.4",
            "--bending", "7", "--torsion", "5", "--count", "12", "--out", str(out), "--backend", "serial", "--quiet"]  # fmt: skip
    r = runner.invoke(study_command, args)
    assert r.exit_code == 0, r.output
    assert "6 of 6 points" in r.output
    ds = store.load(out)
    assert ds.attrs["kind"] == "grid" and ds.sizes["mode"] == 12
    r = runner.invoke(study_command, args)  # complete already: resumes with nothing to do
    assert r.exit_code == 0 and "6 of 6 points" in r.output
    hist = tmp_path / "h.png"
    r = runner.invoke(study_command, ["spur", "--samples", "16", "--dist", "km=uniform:5%", "--seed", "2", "--bending", "7",
                                      "--torsion", "5", "--count", "22", "--out", str(tmp_path / "tol.nc"), "--backend", "serial",
                                      "--modes", "20", "--rpm", "60", "--orders", "1,2", "--hist", str(hist), "--quiet"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "mode  20: mean" in r.output and hist.exists()
    r = runner.invoke(study_command, ["spur", "--param", "km", "--out", str(tmp_path / "x.nc")])
    assert isinstance(r.exception, InputError) and "--values" in str(r.exception)
