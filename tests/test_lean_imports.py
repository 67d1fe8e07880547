"""Study commands import only what they use (issue 13: process start is part of every command's
cost), and a study held in memory equals the same study written to a file."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from drivedyn import BasisSizes
from drivedyn.study.backends import run_study
from drivedyn.study.batch import SystemSpec
from drivedyn.study.store import MemoryStudy

HEAVY = ("scipy.optimize", "scipy.special", "scipy.integrate", "scipy.signal", "matplotlib", "pint", "pandas", "xarray", "h5py",
         "h5netcdf", "dask", "distributed", "tqdm")  # fmt: skip
SMALL = ["--bending", "8", "--torsion", "6", "--count", "6", "--json", "--quiet"]


def loaded_after(args: list[str]) -> tuple[list[str], str]:
    code = (
        "import sys\n"
        "from drivedyn.cli import main\n"
        "try:\n    main(sys.argv[1:])\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
        f"print('LOADED', sorted({{h for h in {HEAVY!r} for m in sys.modules if m == h or m.startswith(h + '.')}}), file=sys.stderr)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=300, check=True)
    line = next(x for x in proc.stderr.splitlines() if x.startswith("LOADED"))
    return eval(line[len("LOADED ") :]), proc.stdout  # our own repr of a list of names


@pytest.mark.parametrize(
    "args",
    [
        ["sweep", "spur-ch2", "--param", "km", "--values", "0.5e8:2e8:4", *SMALL],
        ["study", "spur-ch2", "--param", "km", "--values", "0.5e8:2e8:4", "--backend", "serial", *SMALL],
        ["campbell", "helical-ch3", "--speeds", "0:2:40", "--bending", "6", "--torsion", "6", "--count", "10", "--json", "--quiet"],
    ],
    ids=["sweep", "study", "campbell"],
)
def test_study_commands_import_no_unused_heavy_module(args):
    loaded, out = loaded_after(args)
    assert json.loads(out)  # the command ran and printed its JSON
    assert loaded == [], f"{args[0]} imported {loaded}"


def test_study_in_memory_equals_the_study_file(tmp_path):
    """`study --json` without --out (arrays in memory) prints what the file-backed study prints,
    and run_study's in-memory Dataset equals the file's (but for the file's chunk checksums)."""
    from click.testing import CliRunner

    from drivedyn.cli import main

    base = ["study", "spur-ch2", "--param", "km", "--values", "30:60:5", "--param", "K8", "--values", "1:1.4:2", "--backend", "serial",
            *SMALL]  # fmt: skip
    mem = CliRunner().invoke(main, base)
    assert mem.exit_code == 0, mem.output
    disk = CliRunner().invoke(main, [*base, "--out", str(tmp_path / "s.nc")])
    assert disk.exit_code == 0, disk.output
    assert mem.output == disk.output

    spec = SystemSpec.of("spur-ch2", basis=BasisSizes(8, 6))
    pts = np.array([[30.0, 1.0], [45.0, 1.2], [60.0, 1.4]])
    kw = {"count": 6, "backend": "serial", "chunk": 2, "progress": False, "sensitivities": True}
    raw = run_study(spec, ("km", "K8"), pts, None, as_dataset=False, **kw)
    assert isinstance(raw, MemoryStudy) and raw.completed.all()
    in_memory = run_study(spec, ("km", "K8"), pts, None, **kw)
    on_disk = run_study(spec, ("km", "K8"), pts, tmp_path / "t.nc", **kw)
    xr.testing.assert_identical(in_memory.drop_vars("checksum"), on_disk.drop_vars("checksum"))


def test_json_output_refuses_nan_and_writes_to_any_stdout():
    """orjson writes NaN as null: the output still refuses it (ValueError), keeps legitimate nulls,
    equals the standard library's document, and reaches a text-only stdout too."""
    import contextlib
    import io

    from drivedyn.cli import dumps_json, echo_json

    doc = {"a": [1.0, 1e-5, 2.5e16, -0.0], "b": None, "c": "Ω ↔", "d": {"e": [True, 3]}}
    assert json.loads(dumps_json(doc)) == doc
    assert json.loads(dumps_json({"x": np.arange(3.0), "y": np.float64(0.1)})) == {"x": [0.0, 1.0, 2.0], "y": 0.1}
    assert json.loads(dumps_json({1: "int key"})) == {"1": "int key"}  # the standard library's rule
    for bad in (float("nan"), float("inf"), np.array([1.0, np.nan])):
        with pytest.raises(ValueError):
            dumps_json({"v": bad})
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        echo_json(doc)
    assert json.loads(out.getvalue()) == doc


def test_json_with_legitimate_nulls_is_searched_for_nan():
    from drivedyn.cli import dumps_json

    ok = {"a": None, "b": [1.0, None, {"c": np.float32(2.0)}], "d": (3.0,)}
    assert json.loads(dumps_json(ok)) == {"a": None, "b": [1.0, None, {"c": 2.0}], "d": [3.0]}
    for bad in ([None, float("nan")], [None, {"x": -float("inf")}], [None, np.float32("nan")], [None, np.array([[1.0], [np.inf]])]):
        with pytest.raises(ValueError):
            dumps_json({"v": bad})
