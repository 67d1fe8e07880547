"""Fault injection for studies, with real processes: concurrency, interrupts, kills, damaged files.

Each test drives the installed CLI (``python -m drivedyn``-equivalent through a harness script)
in subprocesses and synchronises on files the processes write, never on sleeps.  The harness
pauses a study after a chosen chunk until the test releases it, so "a second study starts while
the first one writes" happens every time, not by chance of timing.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from drivedyn import BasisSizes
from drivedyn.study import store
from drivedyn.study.batch import SystemSpec, solve_points

SPEC = SystemSpec.of("spur-ch2", basis=BasisSizes(7, 5))
COMMON = ["--bending", "7", "--torsion", "5", "--count", "8", "--chunk", "2", "--quiet"]

# A study run through the CLI in this process, paused after chunk PAUSE_AFTER is written: it
# creates <out>.paused and waits for <out>.go (the test's signal to go on).
HARNESS = textwrap.dedent(
    """
    import os, sys, time
    from pathlib import Path
    from drivedyn.study import store
    from drivedyn import cli

    pause_after = int(os.environ.get("PAUSE_AFTER", "1"))
    out = Path(os.environ["STUDY_OUT"])
    written = [0]
    _write = store.write

    def write(*args, **kw):
        _write(*args, **kw)
        written[0] += 1
        if written[0] == pause_after:
            import multiprocessing  # the paused file lists the worker processes
            # written whole, then renamed: the test waits for the name and must never read it half-written
            Path(str(out) + ".paused.tmp").write_text(" ".join(str(p.pid) for p in multiprocessing.active_children()))
            os.replace(str(out) + ".paused.tmp", str(out) + ".paused")
            go = Path(str(out) + ".go")
            t0 = time.monotonic()
            while not go.exists() and time.monotonic() - t0 < 60:
                time.sleep(0.01)

    if __name__ == "__main__":  # not in the spawned workers, which import this module
        store.write = write
        cli.main(sys.argv[1:])
    """
)


def _env(locking: bool | None = True, **extra) -> dict[str, str]:
    """``locking`` None: HDF5_USE_FILE_LOCKING unset (HDF5's default, locking on)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(Path(__file__).parents[1] / "src"), env.get("PYTHONPATH", "")])
    env.pop("HDF5_USE_FILE_LOCKING", None)
    if locking is not None:
        env["HDF5_USE_FILE_LOCKING"] = "TRUE" if locking else "FALSE"
    env.update(extra)
    return env


def _wait_for(path: Path, proc: subprocess.Popen | None = None, timeout: float = 60.0) -> None:
    t0 = time.monotonic()
    while not path.exists():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"process ended (rc {proc.returncode}) before {path.name} appeared: {proc.stderr.read() if proc.stderr else ''}")
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"{path} did not appear in {timeout} s")
        time.sleep(0.01)


def _paused_study(tmp_path: Path, out: Path, args: list[str], locking: bool = True, pause_after: int = 1, **kw) -> subprocess.Popen:
    script = tmp_path / "harness.py"
    script.write_text(HARNESS)
    env = _env(locking, STUDY_OUT=str(out), PAUSE_AFTER=str(pause_after))
    return subprocess.Popen([sys.executable, str(script), *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def _cli(args: list[str], locking: bool = True, timeout: float = 60) -> subprocess.CompletedProcess:
    code = "import sys; from drivedyn import cli; cli.main(sys.argv[1:])"
    return subprocess.run([sys.executable, "-c", code, *args], env=_env(locking), capture_output=True, check=False, text=True, timeout=timeout)


def _assert_consistent(path: Path) -> int:
    """Every completed point of the file holds the modes of the km stored at that point."""
    ds = store.load(path)
    done = ds["completed"].values.astype(bool)
    km = ds["km"].values[done]
    ref = solve_points(SPEC, ("km",), km[:, None], count=ds.sizes["mode"])
    np.testing.assert_allclose(ds["frequency_hz"].values[done], ref.frequencies_hz, rtol=1e-9)
    return int(done.sum())


@pytest.mark.parametrize(("overwrite", "locking"), [(True, False), (True, True), (False, False)],
                         ids=["overwrite-no-hdf5-locking", "overwrite-hdf5-locking", "resume-no-hdf5-locking"])  # fmt: skip
def test_second_study_on_a_running_one_is_refused(tmp_path, locking, overwrite):
    """The issue's mixed-data case: a second study (--overwrite) on a file a first one writes."""
    out = tmp_path / "S.nc"
    first = _paused_study(tmp_path, out, ["study", "spur", "--param", "km", "--values", "20:80:8", *COMMON,
                                          "--backend", "serial", "--out", str(out)], locking)  # fmt: skip
    try:
        _wait_for(Path(str(out) + ".paused"), first)
        second = _cli(["study", "spur", "--param", "km", "--values", "30:90:8", *COMMON, "--backend", "serial",
                       "--out", str(out), *(["--overwrite"] if overwrite else [])], locking)  # fmt: skip
    finally:
        Path(str(out) + ".go").write_text("")
        _, err1 = first.communicate(timeout=60)
    assert first.returncode == 0, err1
    assert _assert_consistent(out) == 8  # before the study lock: B's km under A's frequencies
    assert second.returncode == 2, second.stderr
    lines = second.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in second.stderr, second.stderr
    assert f"PID {first.pid}" in lines[0] and os.uname().nodename in lines[0]
    assert "--overwrite" not in lines[0]  # never advise destroying a running study
    ds = store.load(out)
    np.testing.assert_allclose(ds["km"].values, np.linspace(20, 80, 8))
    assert not Path(str(out) + ".lock").exists()


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _write_lock(out: Path, **holder) -> None:
    import json

    Path(str(out) + ".lock").write_text(json.dumps({"host": os.uname().nodename, "started": "2026-01-01 00:00:00 UTC", **holder}))


def _small_study(out: Path):
    from drivedyn.study.backends import run_study

    return run_study(SPEC, ("km",), np.array([[30.0], [60.0]]), out, count=6, backend="serial", progress=False)


@pytest.mark.parametrize("holder", ["dead-pid", "reused-pid"])
def test_stale_lock_is_taken_over(tmp_path, holder, capfd):
    out = tmp_path / "S.nc"
    if holder == "dead-pid":
        _write_lock(out, pid=_dead_pid(), token="x")
    else:  # a running process (this one) that is not the one that took the lock: other start time
        _write_lock(out, pid=os.getpid(), process_start="1", token="x")
    ds = _small_study(out)
    assert ds["completed"].values.all()
    assert "stale lock" in capfd.readouterr().err
    assert not Path(str(out) + ".lock").exists()


def test_lock_of_another_host_or_a_live_process_is_refused(tmp_path):
    from drivedyn import InputError

    out = tmp_path / "S.nc"
    _write_lock(out, pid=12345, host="elsewhere", token="x")
    with pytest.raises(InputError, match=r"PID 12345 on host elsewhere .*remove S\.nc\.lock only if that process is gone"):
        _small_study(out)
    _write_lock(out, pid=os.getppid(), token="x")  # alive, on this host
    with pytest.raises(InputError, match=f"PID {os.getppid()} on host {os.uname().nodename}"):
        _small_study(out)
    assert not out.exists() and Path(str(out) + ".lock").exists()  # refused before touching anything


RACE = textwrap.dedent(
    """
    import sys, time
    from pathlib import Path
    from drivedyn import InputError
    from drivedyn.study.store import StudyLock

    out = Path(sys.argv[1])
    while not Path(str(out) + ".start").exists():  # all contenders released at once
        time.sleep(0.001)
    try:
        lock = StudyLock(out).acquire()
    except InputError:
        sys.exit(2)
    Path(str(out) + f".winner{sys.argv[2]}").write_text("")
    t0 = time.monotonic()
    while not Path(str(out) + ".go").exists() and time.monotonic() - t0 < 60:
        time.sleep(0.01)
    lock.release()
    """
)


def test_contenders_for_a_stale_lock_get_it_once(tmp_path):
    out = tmp_path / "S.nc"
    _write_lock(out, pid=_dead_pid(), token="x")
    script = tmp_path / "race.py"
    script.write_text(RACE)
    procs = [subprocess.Popen([sys.executable, str(script), str(out), str(i)], env=_env(), stderr=subprocess.DEVNULL) for i in range(4)]
    try:
        Path(str(out) + ".start").write_text("")
        t0 = time.monotonic()
        while sum(p.poll() is not None for p in procs) + len(list(tmp_path.glob("S.nc.winner*"))) < 4:
            assert time.monotonic() - t0 < 60
            time.sleep(0.01)
        assert len(list(tmp_path.glob("S.nc.winner*"))) == 1
        assert sorted(p.poll() if p.poll() is not None else -1 for p in procs) == [-1, 2, 2, 2]
    finally:
        Path(str(out) + ".go").write_text("")
        for p in procs:
            p.wait(timeout=60)
    assert not Path(str(out) + ".lock").exists()


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rpartition(")")[2].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")  # a zombie has exited (its reaper may be slow or absent)


def _wait_gone(pids: list[int], timeout: float = 20.0) -> list[int]:
    t0 = time.monotonic()
    while (alive := [p for p in pids if _running(p)]) and time.monotonic() - t0 < timeout:
        time.sleep(0.02)
    return alive


PROCESS_STUDY = ["study", "spur", "--param", "km", "--values", "20:80:16", *COMMON, "--backend", "processes", "--workers", "2"]


def test_ctrl_c_stops_workers_and_keeps_finished_chunks(tmp_path):

    out = tmp_path / "S.nc"
    # its own session, so that Ctrl-C reaches the whole process group as from a terminal
    proc = _paused_study(tmp_path, out, [*PROCESS_STUDY, "--out", str(out)], start_new_session=True)
    try:
        _wait_for(Path(str(out) + ".paused"), proc)
        workers = [int(p) for p in Path(str(out) + ".paused").read_text().split()]
        assert workers
        os.killpg(proc.pid, signal.SIGINT)  # arrives while chunk 1 is being written: it is kept
    finally:
        Path(str(out) + ".go").write_text("")
        _, err = proc.communicate(timeout=30)
    assert proc.returncode == 128 + signal.SIGINT, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "interrupted by SIGINT: 2 of 16 points kept" in err and "rerun the same command" in err
    assert _wait_gone(workers) == []
    assert _assert_consistent(out) == 2 and not Path(str(out) + ".lock").exists()
    r = _cli([*PROCESS_STUDY, "--out", str(out)])  # resumes to the whole study
    assert r.returncode == 0, r.stderr
    assert _assert_consistent(out) == 16


def test_workers_exit_when_the_study_is_killed(tmp_path):

    out = tmp_path / "S.nc"
    proc = _paused_study(tmp_path, out, [*PROCESS_STUDY, "--out", str(out)])
    try:
        _wait_for(Path(str(out) + ".paused"), proc)
        workers = [int(p) for p in Path(str(out) + ".paused").read_text().split()]
        assert workers and all(_running(p) for p in workers)
        proc.kill()  # SIGKILL: no handler runs in the main process
        proc.communicate(timeout=30)
        assert _wait_gone(workers) == [], "workers outlived their study"
    finally:
        Path(str(out) + ".go").write_text("")
    # the killed study's lock is stale: the rerun takes it over and completes the study
    r = _cli([*PROCESS_STUDY, "--out", str(out)])
    assert r.returncode == 0, r.stderr
    assert "stale lock" in r.stderr and _assert_consistent(out) == 16


def _grid_args(out: Path) -> list[str]:
    return ["study", "spur", "--param", "km", "--values", "20:80:8", *COMMON, "--backend", "serial", "--out", str(out)]


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty"])
def test_damaged_study_file_is_named_damaged(tmp_path, damage):
    out = tmp_path / "S.nc"
    assert _cli(_grid_args(out)).returncode == 0
    raw = out.read_bytes()
    out.write_bytes({"truncated": raw[: len(raw) // 2], "garbage": b"x" * 4096, "empty": b""}[damage])
    r = _cli(_grid_args(out))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "damaged" in r.stderr and "S.nc" in r.stderr
    r = _cli([*_grid_args(out), "--overwrite"])  # what the message advises: start afresh
    assert r.returncode == 0, r.stderr
    assert _assert_consistent(out) == 8


def test_zeroed_chunks_are_recomputed_not_taken_as_complete(tmp_path):
    import h5py

    out = tmp_path / "S.nc"
    assert _cli(_grid_args(out)).returncode == 0
    fresh = store.load(out)
    with h5py.File(out, "r") as f:  # where the frequencies of points 2..5 (chunks 2, 3) lie in the file
        d = f["frequency_hz"]
        offset, row = d.id.get_offset(), d.dtype.itemsize * d.shape[1]
    assert offset is not None  # contiguous storage
    with open(out, "r+b") as fh:  # zeroes on disk, flags untouched (a lost block, a bad copy)
        fh.seek(offset + 2 * row)
        fh.write(bytes(4 * row))
    assert store.completed(out).tolist() == [True] * 2 + [False] * 4 + [True] * 2
    assert int(store.load(out)["completed"].sum()) == 4
    r = _cli(_grid_args(out))
    assert r.returncode == 0 and "8 of 8 points" in r.stdout, r.stderr
    again = store.load(out)
    np.testing.assert_array_equal(again["frequency_hz"].values, fresh["frequency_hz"].values)
    assert _assert_consistent(out) == 8


# ------------------------------------------------------------------------------------------------
# output paths checked before the work; an unreachable scheduler
# ------------------------------------------------------------------------------------------------
@pytest.fixture
def readonly_dir(tmp_path):
    """A directory nobody may write into — for root too (chmod does not stop root: the directory
    is made immutable with chattr); skipped where neither works."""
    d = tmp_path / "ro"
    d.mkdir()
    if os.geteuid() != 0:
        d.chmod(0o555)
        undo = ["chmod", "755", str(d)]
    else:
        undo = ["chattr", "-i", str(d)]
        try:
            subprocess.run(["chattr", "+i", str(d)], capture_output=True, check=True)
        except (OSError, subprocess.CalledProcessError):
            pytest.skip("root without chattr: no read-only directory to test with")
    try:
        (d / "probe").touch()
        (d / "probe").unlink()
        subprocess.run(undo, check=False)
        pytest.skip("could not make a read-only directory here")
    except OSError:
        pass
    yield d
    subprocess.run(undo, check=False)


def _invoke(args: list[str]):
    from click.testing import CliRunner

    from drivedyn.cli import main

    return CliRunner().invoke(main, args, prog_name="drivedyn")


def _one_line_error(r, *words: str) -> None:
    lines = r.output.strip().splitlines()
    assert r.exit_code == 2, r.output
    assert len(lines) == 1 and "Traceback" not in r.output and lines[0].startswith("drivedyn"), r.output
    for w in words:
        assert w in lines[0], lines[0]


@pytest.mark.parametrize("where", ["under-a-file", "missing-dir", "is-a-dir", "read-only"])
def test_study_output_paths_are_checked_before_the_work(tmp_path, where, request):
    (tmp_path / "file.txt").write_text("")
    for d in ("x.nc", "x.png"):
        (tmp_path / "adir" / d).mkdir(parents=True)
    bad = {
        "under-a-file": tmp_path / "file.txt" / "x",
        "missing-dir": tmp_path / "nowhere" / "x",
        "is-a-dir": tmp_path / "adir" / "x",
        "read-only": None,
    }[where]
    if where == "read-only":
        bad = request.getfixturevalue("readonly_dir") / "x"
    rule = {"under-a-file": "existing directory", "missing-dir": "existing directory", "is-a-dir": "directory",
            "read-only": "can be written"}[where]  # fmt: skip
    study = ["study", "spur", "--param", "km", "--values", "20:80:8", *COMMON, "--backend", "serial"]
    _one_line_error(_invoke([*study, "--out", str(bad) + ".nc"]), "--out", rule)
    good = tmp_path / "S.nc"
    hist = str(bad) + ".png"
    _one_line_error(_invoke([*study, "--out", str(good), "--modes", "5", "--hist", hist]), "--hist", rule)
    assert not good.exists()  # refused before any point was computed
    plot = str(bad) + ".png"
    sweep = ["sweep", "spur", "--param", "km", "--values", "20:80:3", "--bending", "7", "--torsion", "5", "--count", "8", "--quiet"]
    _one_line_error(_invoke([*sweep, "--plot", plot]), "--plot", rule)


def test_hist_with_a_bad_suffix_is_refused_before_the_work(tmp_path):
    out = tmp_path / "S.nc"
    r = _invoke(["study", "spur", "--param", "km", "--values", "20:80:8", *COMMON, "--backend", "serial", "--out", str(out),
                 "--modes", "5", "--hist", str(tmp_path / "h.txt")])  # fmt: skip
    _one_line_error(r, "--hist", ".png")
    assert not out.exists()


def test_unreachable_scheduler_is_one_line_in_seconds(tmp_path):
    import socket

    with socket.socket() as s:  # a port on this host where nothing listens
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    study = ["study", "spur", "--param", "km", "--values", "20:80:8", *COMMON, "--out", str(tmp_path / "S.nc")]
    for address, words in [(f"tcp://127.0.0.1:{port}", ("--scheduler", "cannot connect")), ("tcp://nohost.invalid:8786", ("--scheduler",)),
                           ("not an address", ("--scheduler", "tcp://"))]:  # fmt: skip
        r = _cli([*study, "--scheduler", address], timeout=30)  # a hang fails here
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
        for w in words:
            assert w in r.stderr
    assert not (tmp_path / "S.nc").exists()


# ------------------------------------------------------------------------------------------------
# study accepts system files like every other command
# ------------------------------------------------------------------------------------------------
EXAMPLE = Path(__file__).parents[1] / "examples" / "spur_custom.toml"


def test_study_of_a_parts_file_is_the_modes_of_each_point(tmp_path):
    from drivedyn import Drive
    from drivedyn.config import load_system_file

    out = tmp_path / "f.nc"
    args = ["study", str(EXAMPLE), "--param", "shafts[1].length", "--values", "0.3:0.5:3", "--set", "disks[1].mass=2.5 kg",
            "--count", "8", "--backend", "serial", "--out", str(out), "--quiet"]  # fmt: skip
    r = _invoke(args)
    assert r.exit_code == 0, r.output
    ds = store.load(out)
    for i, length in enumerate([0.3, 0.4, 0.5]):  # each point as `drivedyn modes FILE --set ...` computes it
        sf = load_system_file(EXAMPLE, {"shafts[1].length": length, "disks[1].mass": "2.5 kg"})
        ref = Drive(sf).modes(8).frequencies_hz
        np.testing.assert_allclose(ds["frequency_hz"].values[i], ref, rtol=1e-9)
    assert _invoke(args).exit_code == 0  # the same study again: resumed, nothing to do
    edited = tmp_path / "edited.toml"
    edited.write_text(EXAMPLE.read_text().replace('length = "500 mm"', 'length = "520 mm"'))
    r = _invoke([*args[:1], str(edited), *args[2:]])  # another file content: another study
    _one_line_error(r, "--out", "same study")


def test_study_of_a_preset_file_is_the_preset_study(tmp_path):
    sys_file = tmp_path / "p.toml"
    sys_file.write_text('preset = "spur-ch2"\n\n[set]\nkm = 60\n')
    common = ["--param", "K8", "--values", "0.8,1.2", *COMMON, "--backend", "serial", "--quiet"]
    assert _invoke(["study", str(sys_file), *common, "--out", str(tmp_path / "a.nc")]).exit_code == 0
    assert _invoke(["study", "spur", "--set", "km=60", *common, "--out", str(tmp_path / "b.nc")]).exit_code == 0
    a, b = store.load(tmp_path / "a.nc"), store.load(tmp_path / "b.nc")
    np.testing.assert_array_equal(a["frequency_hz"].values, b["frequency_hz"].values)
    r = _invoke(["study", str(tmp_path / "missing.toml"), *common, "--out", str(tmp_path / "c.nc")])
    _one_line_error(r, "SYSTEM")
    r = _invoke(["study", str(EXAMPLE), "--param", "shafts[9].length", "--values", "1,2", "--out", str(tmp_path / "d.nc")])
    _one_line_error(r, "shafts[9].length")


def test_a_file_replaced_behind_a_running_study_is_not_written_into(tmp_path):
    from drivedyn.study.backends import run_study

    out = tmp_path / "S.nc"
    first = _paused_study(tmp_path, out, _grid_args(out))
    try:
        _wait_for(Path(str(out) + ".paused"), first)
        other = tmp_path / "other.nc"  # a lock removed by hand, a copy from elsewhere: another study lands on S.nc
        run_study(SPEC, ("km",), np.array([[33.0], [44.0]]), other, count=8, backend="serial", progress=False)
        os.replace(other, out)
    finally:
        Path(str(out) + ".go").write_text("")
        _, err = first.communicate(timeout=60)
    assert first.returncode == 2 and len(err.strip().splitlines()) == 1 and "replaced" in err, err
    ds = store.load(out)  # the other study, untouched
    np.testing.assert_array_equal(ds["km"].values, [33.0, 44.0])
    assert _assert_consistent(out) == 2


# ------------------------------------------------------------------------------------------------
# readers and writers of the study file outside drivedyn (HDF5 file locking on)
# ------------------------------------------------------------------------------------------------
def _study_with_file_open(tmp_path: Path, out: Path, mode: str, locking: bool | None):
    """The paused grid study of ``out``, resumed while an h5py handle (``mode``, HDF5 locking on) holds the
    file open across its remaining chunk writes; returns (the finished process, its stderr)."""
    import h5py

    study = _paused_study(tmp_path, out, _grid_args(out), locking=locking)
    try:
        _wait_for(Path(str(out) + ".paused"), study)
        handle = h5py.File(out, mode, locking=True)
    finally:
        Path(str(out) + ".go").write_text("")
    try:
        _, err = study.communicate(timeout=60)
    finally:
        handle.close()
    return study, err


@pytest.mark.parametrize("locking", [None, True], ids=["hdf5-default", "HDF5_USE_FILE_LOCKING=TRUE"])
def test_a_reader_holding_the_file_open_does_not_stop_the_study(tmp_path, locking):
    """xarray/h5py/ncdump holding S.nc open takes HDF5's shared lock (a BlockingIOError traceback
    on the next chunk write): the study goes on writing, or where the user made HDF5's locks
    binding, stops in one line keeping its chunks."""
    out = tmp_path / "S.nc"
    study, err = _study_with_file_open(tmp_path, out, "r", locking)
    assert "Traceback" not in err, err
    if locking is None:
        assert study.returncode == 0, err
        assert _assert_consistent(out) == 8
    else:
        assert study.returncode == 2 and len(err.strip().splitlines()) == 1, err
        assert "--out" in err and "HDF5_USE_FILE_LOCKING" in err and "rerun" in err
        assert _assert_consistent(out) == 2
        assert _cli(_grid_args(out)).returncode == 0 and _assert_consistent(out) == 8


def test_a_process_holding_the_file_open_for_writing_is_named(tmp_path):
    out = tmp_path / "S.nc"
    # "r+": an exclusive HDF5 lock, writing beside it could corrupt the file
    study, err = _study_with_file_open(tmp_path, out, "r+", True)
    assert study.returncode == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "--out" in err and "open for writing" in err and "rerun" in err
    assert _assert_consistent(out) == 2  # the chunk written before is kept
    r = _cli(_grid_args(out))  # and the rerun resumes to the whole study
    assert r.returncode == 0, r.stderr
    assert _assert_consistent(out) == 8


# ------------------------------------------------------------------------------------------------
# the Dask back-end under Ctrl-C and SIGKILL; a peer that is not a Dask scheduler
# ------------------------------------------------------------------------------------------------
DASK_STUDY = ["study", "spur", "--param", "km", "--values", "20:80:16", *COMMON, "--backend", "dask", "--workers", "2"]


def test_ctrl_c_stops_dask_workers_and_keeps_finished_chunks(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "S.nc"
    proc = _paused_study(tmp_path, out, [*DASK_STUDY, "--out", str(out)], start_new_session=True)
    try:
        _wait_for(Path(str(out) + ".paused"), proc, timeout=120)
        workers = [int(p) for p in Path(str(out) + ".paused").read_text().split()]
        assert workers
        os.killpg(proc.pid, signal.SIGINT)  # as from a terminal: every process of the group gets it
    finally:
        Path(str(out) + ".go").write_text("")
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGINT, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err  # no worker's KeyboardInterrupt
    assert "interrupted by SIGINT: 2 of 16 points kept" in err
    assert _wait_gone(workers) == []
    assert _assert_consistent(out) == 2 and not Path(str(out) + ".lock").exists()


def test_dask_workers_exit_when_the_study_is_killed(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "S.nc"
    proc = _paused_study(tmp_path, out, [*DASK_STUDY, "--out", str(out)])
    try:
        _wait_for(Path(str(out) + ".paused"), proc, timeout=120)
        workers = [int(p) for p in Path(str(out) + ".paused").read_text().split()]
        assert workers and all(_running(p) for p in workers)
        proc.kill()
        proc.communicate(timeout=30)
        assert _wait_gone(workers) == [], "Dask workers outlived their study"
    finally:
        Path(str(out) + ".go").write_text("")
    assert _assert_consistent(out) == 2


PEER = textwrap.dedent(
    """
    import socket, sys, threading, time
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    print(s.getsockname()[1], flush=True)
    while True:
        c, _ = s.accept()
        if sys.argv[1] == "http":
            c.sendall(b"HTTP/1.1 400 Bad Request\\r\\n\\r\\n")
        threading.Thread(target=lambda c=c: (time.sleep(60), c.close()), daemon=True).start()
    """
)


@pytest.mark.parametrize("peer", ["http", "silent"])
def test_a_peer_that_is_not_a_dask_scheduler_is_one_line(tmp_path, peer):
    """Something listens at --scheduler but does not speak Dask: an HTTP server (whose bytes Dask
    took for a frame of 3 EiB: MemoryError traceback) or a service that never answers."""
    pytest.importorskip("distributed")
    script = tmp_path / "peer.py"
    script.write_text(PEER)
    server = subprocess.Popen([sys.executable, str(script), peer], stdout=subprocess.PIPE, text=True)
    try:
        port = int(server.stdout.readline())
        out = tmp_path / "S.nc"
        r = _cli(["study", "spur", "--param", "km", "--values", "20:80:8", *COMMON, "--out", str(out),
                  "--scheduler", f"tcp://127.0.0.1:{port}"], timeout=40)  # fmt: skip
    finally:
        server.kill()
        server.wait()
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "--scheduler" in r.stderr and "does not answer as one" in r.stderr
    assert not out.exists()


def test_a_parts_file_study_warns_once_not_per_point(tmp_path):
    """--values of a key path are SI numbers: a 1e13 N/m bearing sweep printed a "has no unit"
    plausibility warning for every point (twice for some); now nothing per point."""
    r = _cli(["init", "spur"])
    assert r.returncode == 0, r.stderr
    src = tmp_path / "d.toml"
    src.write_text(r.stdout.replace('left_bearing = "pinned"', 'left_bearing = { stiffness = "2e8 N/m" }', 1))
    r = _cli(["study", str(src), "--param", "shafts[1].left_bearing.stiffness", "--values", "1e12:1e14:4", *COMMON,
              "--backend", "serial", "--out", str(tmp_path / "S.nc")])  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "4 of 4 points" in r.stdout and "has no unit" not in r.stderr, r.stderr


def test_a_symlink_to_a_running_study_shares_its_lock(tmp_path):
    out = tmp_path / "S.nc"
    first = _paused_study(tmp_path, out, _grid_args(out))
    try:
        _wait_for(Path(str(out) + ".paused"), first)
        link = tmp_path / "link.nc"
        link.symlink_to(out)
        second = _cli(_grid_args(link))
    finally:
        Path(str(out) + ".go").write_text("")
        _, err = first.communicate(timeout=60)
    assert first.returncode == 0, err
    assert second.returncode == 2 and f"PID {first.pid}" in second.stderr and len(second.stderr.strip().splitlines()) == 1, second.stderr
    assert _assert_consistent(out) == 8
