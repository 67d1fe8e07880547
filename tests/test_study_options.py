"""Every study command takes every study option (--json, --out, --workers, --scheduler, --plot)
and gives the same numbers serially and on workers; each output is checked against an independent
computation (a fresh Drive at the point, or the command's other output form)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

import drivedyn as dd
from drivedyn.cli import main

COMMANDS = {
    "sweep": ["sweep", "spur-ch2", "--param", "km", "--values", "30:60:6", "--count", "8", "--quiet"],
    "campbell": ["campbell", "helical-ch3", "--rpm", "0:3000:12", "--count", "8", "--quiet"],
    "study": ["study", "spur-ch2", "--param", "km", "--values", "30:60:6", "--count", "8", "--quiet", "--backend", "serial"],
    "runup": ["runup", "spur-ch2", "--rpm", "200:3000:6", "--quiet", "--output", "mesh_force"],
}


def invoke(args):
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    return r.output


@pytest.mark.parametrize("command", list(COMMANDS))
def test_every_study_command_takes_every_study_option(command):
    help_text = invoke([command, "--help"])
    for option in ("--json", "--out", "--workers", "--scheduler", "--plot", "--backend", "--chunk", "--quiet"):
        assert option in help_text, (command, option)


@pytest.mark.parametrize("command", list(COMMANDS))
def test_workers_print_the_serial_json(command):
    args = [*COMMANDS[command], "--json"]
    serial = invoke(args)
    parallel = invoke([*args, "--workers", "2", "--backend", "processes"])
    assert serial == parallel
    json.loads(serial)


def test_study_json_holds_the_modes_of_a_fresh_drive_at_each_point():
    out = json.loads(invoke([*COMMANDS["study"], "--json"]))
    assert out["params"] == ["km"] and out["modes"] == 8 and out["completed"] == 6
    for v, hz in zip(out["values"], out["frequency_hz"]):
        ref = dd.Drive(dd.spur_pair_ch2(km=v[0])).modes(8).frequencies_hz
        np.testing.assert_allclose(hz, ref, rtol=1e-9, atol=1e-12)
    fr = np.array([out["energy_fractions"][c] for c in out["energy_fractions"]])  # (category, point, mode)
    np.testing.assert_allclose(fr[:, :, 1:].sum(axis=0), 1.0, atol=1e-9)  # elastic modes: fractions sum to one


def test_study_without_out_and_with_out_agree(tmp_path):
    nc = tmp_path / "s.nc"
    a = json.loads(invoke([*COMMANDS["study"], "--json"]))
    b = json.loads(invoke([*COMMANDS["study"], "--json", "--out", str(nc)]))
    assert a == b
    ds = xr.load_dataset(nc)
    np.testing.assert_array_equal(ds["frequency_hz"].values, np.array(a["frequency_hz"]))


def test_campbell_out_matches_its_json(tmp_path):
    nc = tmp_path / "c.nc"
    js = json.loads(invoke([*COMMANDS["campbell"], "--json", "--out", str(nc)]))
    ds = xr.load_dataset(nc)
    hz = np.array([[m["frequency_hz"] for m in row] for row in js["modes"]])
    np.testing.assert_array_equal(ds["frequency_hz"].values, hz)
    np.testing.assert_array_equal(ds["rpm"].values, js["speeds_rpm"])
    np.testing.assert_array_equal(ds["branch"].values, [[m["tracked_index"] for m in row] for row in js["modes"]])
    assert ds["mode"].values[0] == 1  # 1-based
    assert json.loads(ds.attrs["critical_speeds"]) == js["critical_speeds"]


def test_runup_out_matches_its_json(tmp_path):
    nc = tmp_path / "r.nc"
    js = json.loads(invoke([*COMMANDS["runup"], "--json", "--out", str(nc)]))
    ds = xr.load_dataset(nc)
    np.testing.assert_array_equal(ds["mesh_force_N"].values, js["outputs"]["mesh_force_N"]["amplitude"])  # SI, named with its unit
    np.testing.assert_array_equal(ds["rpm"].values, js["rpm"])


@pytest.mark.parametrize("command", list(COMMANDS))
def test_plot_is_written(command, tmp_path):
    png = tmp_path / f"{command}.png"
    invoke([*COMMANDS[command], "--plot", str(png)])
    assert png.stat().st_size > 5000


@pytest.mark.parametrize("command", ["campbell", "runup"])
def test_out_with_a_wrong_suffix_is_one_line(command):
    r = CliRunner().invoke(main, [*COMMANDS[command], "--out", "x.txt"])
    assert r.exit_code == 2
    assert "--out" in r.output and "Traceback" not in r.output


@pytest.mark.parametrize("command", list(COMMANDS))
def test_an_unreachable_scheduler_is_one_line(command):
    r = CliRunner().invoke(main, [*COMMANDS[command], "--scheduler", "tcp://127.0.0.1:9"])
    assert r.exit_code == 2, r.output
    assert "--scheduler" in r.output and "Traceback" not in r.output


@pytest.fixture(scope="module")
def scheduler():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40) as cluster:
        yield cluster.scheduler_address


@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_dask_scheduler_prints_the_serial_json(command, scheduler):
    """`--scheduler ADDR` of a running cluster (two worker processes) runs every study command
    there; the JSON is the serial one byte for byte."""
    args = [*COMMANDS[command], "--json"]
    assert invoke([*args, "--scheduler", scheduler, "--chunk", "2"]) == invoke([*args, "--chunk", "2"])
