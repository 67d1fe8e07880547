"""Local workers forked from the command (Linux): they are forks, they stop on Ctrl-C without a
traceback, they exit when the command is killed, and the results are the serial ones.

As in test_faults_studies, real processes synchronise on files: a harness pauses the command
after the first chunk a worker returned, listing the workers, until the test releases it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="workers fork on Linux only")

HARNESS = textwrap.dedent(
    """
    import os, sys, time
    from pathlib import Path
    from drivedyn.study import backends
    from drivedyn import cli

    mark = Path(os.environ["MARK"])
    _run = backends._run_processes

    def run(tasks, workers, record, fn=None):
        seen = []

        def paused(result):
            record(result)
            seen.append(1)
            if len(seen) == 1:
                import multiprocessing
                kids = multiprocessing.active_children()
                text = " ".join(f"{p.pid}:{p._start_method}" for p in kids)
                Path(str(mark) + ".tmp").write_text(text)
                os.replace(str(mark) + ".tmp", mark)
                t0 = time.monotonic()
                while not Path(str(mark) + ".go").exists() and time.monotonic() - t0 < 60:
                    time.sleep(0.01)

        return _run(tasks, workers, paused, fn)

    if __name__ == "__main__":
        backends._run_processes = run
        cli.main(sys.argv[1:])
    """
)

COMMON = ["--count", "6", "--bending", "7", "--torsion", "5", "--quiet", "--json", "--workers", "2"]
COMMANDS = {
    "sweep": ["sweep", "spur-ch2", "--param", "km", "--values", "0.5e8:2e8:40", "--chunk", "4", *COMMON],
    "campbell": ["campbell", "helical-ch3", "--rpm", "0:3000:40", "--chunk", "4", *COMMON],
    "study": ["study", "spur-ch2", "--param", "km", "--values", "0.5e8:2e8:40", "--chunk", "4", *COMMON],
}


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(Path(__file__).parents[1] / "src"), env.get("PYTHONPATH", "")])
    return env


def _paused(tmp_path: Path, args: list[str]) -> tuple[subprocess.Popen, Path]:
    from test_faults_studies import _wait_for

    script, mark = tmp_path / "harness.py", tmp_path / "workers"
    script.write_text(HARNESS)
    proc = subprocess.Popen([sys.executable, str(script), *args], env={**_env(), "MARK": str(mark)}, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True)  # fmt: skip
    _wait_for(mark, proc)
    workers = [w.split(":") for w in mark.read_text().split()]
    assert workers and all(m == "fork" for _, m in workers), workers
    return proc, mark


@pytest.mark.parametrize("command", list(COMMANDS))
def test_ctrl_c_stops_forked_workers_without_a_traceback(tmp_path, command):
    from test_faults_studies import _wait_gone

    proc, mark = _paused(tmp_path, COMMANDS[command])
    pids = [int(w.split(":")[0]) for w in mark.read_text().split()]
    try:
        os.killpg(proc.pid, signal.SIGINT)  # as from a terminal: every process of the group gets it
    finally:
        Path(str(mark) + ".go").write_text("")
        out, err = proc.communicate(timeout=60)
    err = err.decode()
    assert "Traceback" not in err, err
    assert _wait_gone(pids) == []
    if command == "study":  # nothing kept without --out: one line, the exit status of SIGINT
        assert proc.returncode == 128 + signal.SIGINT and len(err.strip().splitlines()) == 1, err
    else:  # the leading finished chunks are kept and printed
        assert proc.returncode == 0, err
        doc = json.loads(out)
        assert 2 <= len(doc["modes"]) < 40
        assert err.startswith("interrupted") if command == "sweep" else doc["interrupted"] is True, err


@pytest.mark.parametrize("command", ["sweep", "campbell"])
def test_forked_workers_exit_when_the_command_is_killed(tmp_path, command):
    from test_faults_studies import _running, _wait_gone

    proc, mark = _paused(tmp_path, COMMANDS[command])
    pids = [int(w.split(":")[0]) for w in mark.read_text().split()]
    try:
        assert all(_running(p) for p in pids)
        proc.kill()  # SIGKILL: no handler runs in the main process
        proc.communicate(timeout=30)
        assert _wait_gone(pids) == [], "workers outlived their command"
    finally:
        Path(str(mark) + ".go").write_text("")


def test_no_fork_beside_another_thread():
    """A thread running beside the command (it may hold a lock the child would need) makes the
    workers spawn (a fresh interpreter: this one may run threads of earlier tests)."""
    code = ("import threading; from drivedyn.study import backends; a = backends.forks(); e = threading.Event(); "
            "t = threading.Thread(target=e.wait); t.start(); b = backends.forks(); e.set(); t.join(); print(a, b, backends.forks())")  # fmt: skip
    r = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True, check=True, timeout=60)
    assert r.stdout.split() == ["True", "False", "True"]


def test_shared_rows_hold_what_was_put_and_refuse_what_does_not_fit():
    """The forked sweep's result rows: a worker's chunk read back exactly (views of one shared
    mapping, also across a fork); a chunk of another shape, dtype or structure is refused (sent
    back pickled instead)."""
    import numpy as np

    from drivedyn.study.backends import SharedRows

    rng = np.random.default_rng(4)

    def chunk(n, modes=5):
        return (rng.random((n, modes)) + 1j * rng.random((n, modes)), {"a": rng.random((n, modes)), "b": rng.random((n, modes))},
                rng.integers(0, 3, n), rng.random((n, 7, modes)))  # fmt: skip

    first = chunk(4)
    rows = SharedRows(first, 10)
    parts = {0: chunk(4), 4: chunk(4), 8: chunk(2)}
    pid = os.fork()
    if pid == 0:  # a forked worker writes chunk 4 (and nothing else survives it)
        os._exit(0 if rows.put(4, parts[4]) else 1)
    assert os.waitpid(pid, 0)[1] == 0
    assert rows.put(0, parts[0]) and rows.put(8, parts[8])
    for start, want in parts.items():
        got = rows.get(start, want[0].shape[0])
        for a, b in zip(backends_leaves(got), backends_leaves(want)):
            assert a.dtype == b.dtype and np.array_equal(a, b)
    assert not rows.put(0, chunk(4, modes=6))  # other trailing shape
    assert not rows.put(8, chunk(4))  # past the last row
    assert not rows.put(0, (*chunk(4)[:3], rng.random((4, 7, 5)).astype(np.float32)))  # other dtype
    c = chunk(4)
    assert not rows.put(0, (c[0], {"b": c[1]["b"], "a": c[1]["a"]}, *c[2:]))  # other keys order


def backends_leaves(tree):
    from drivedyn.study.backends import _leaves

    return _leaves(tree)


@pytest.mark.parametrize("command", ["sweep", "campbell", "study"])
def test_workers_start_only_when_the_rest_pays_for_them(command):
    """The first two chunks are solved here; workers start only if the second one's CPU time ×
    the chunks left reaches DRIVEDYN_MIN_PARALLEL_SECONDS.  The results are the same either way.
    (In a fresh interpreter: threads left by earlier tests would make the workers spawn.)"""
    code = f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import test_fork_workers as t; t._pays({command!r})"
    r = subprocess.run([sys.executable, "-c", code], check=False, env=_env(), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and r.stdout.strip() == "ok", r.stdout + r.stderr
    assert "workers not started: the 4 chunks left take" in r.stderr  # the user is told why (once: the 1e9 run)


def _pays(command: str) -> None:
    import numpy as np

    import drivedyn as dd
    from drivedyn.analysis import Drive
    from drivedyn.study import backends
    from drivedyn.study.campbell import campbell
    from drivedyn.study.sweep import preset_factory, sweep

    def run(**kw):
        if command == "study":
            from drivedyn.cli import dumps_json
            from drivedyn.study.batch import SystemSpec
            from drivedyn.study.sweep import study_dict

            spec = SystemSpec.of("spur-ch2", basis=dd.BasisSizes(7, 5))
            values = np.linspace(0.5e8, 2e8, 24)[:, None]
            return dumps_json(study_dict(backends.run_study(spec, ("km",), values, count=6, chunk=4, progress=False, as_dataset=False, **kw)))
        if command == "sweep":
            r = sweep(preset_factory(dd.PRESETS["spur-ch2"]), "km", np.linspace(0.5e8, 2e8, 24), count=6, basis=dd.BasisSizes(7, 5),
                      progress=False, chunk=4, **kw)  # fmt: skip
        else:
            r = campbell(Drive(dd.PRESETS["helical-ch3"].build(), basis=dd.BasisSizes(7, 5)), np.linspace(0, 1.5, 24), 6, None, chunk=4, **kw)
        return r.to_json()

    assert backends.forks()
    serial = run(backend="serial")
    started = []
    run_processes = backends._run_processes
    backends._run_processes = lambda tasks, *a, **k: (started.append(len(tasks)), run_processes(tasks, *a, **k))
    os.environ["DRIVEDYN_MIN_PARALLEL_SECONDS"] = "1e9"  # never worth it
    assert run(backend="processes", workers=2) == serial
    assert started in ([], [0]), started  # nothing left for workers
    os.environ["DRIVEDYN_MIN_PARALLEL_SECONDS"] = "0"  # always
    assert run(backend="processes", workers=2) == serial
    # 6 chunks: sweep and campbell solve 2 here (warming the model), a study's probe warmed it
    assert started[-1] == (6 if command == "study" else 4), started
    print("ok")
