"""JSON straight from arrays (drivedyn.cli.json_records, SweepResult.to_json): the same bytes as
encoding the nested lists of dicts (``dumps_json(to_dict())``, the reference built element by
element with Python numbers), NaN refused, and byte-identical sweeps serial vs ``--workers 2``."""

from __future__ import annotations

import json

import numpy as np
import orjson
import pytest
from click.testing import CliRunner

import drivedyn as dd
from drivedyn import PRESETS
from drivedyn.cli import dumps_json, json_records, main
from drivedyn.study.sweep import preset_factory, sweep


def test_orjson_writes_numpy_floats_as_python_floats():
    """The premise: one float formatter for numpy arrays and Python floats (random bit patterns:
    every exponent, subnormals, negative zero)."""
    bits = np.random.default_rng(1).integers(0, 2**64 - 1, 200_000, dtype=np.uint64, endpoint=True)
    x = bits.view(np.float64)
    x = np.r_[x[np.isfinite(x)], 0.0, -0.0, 5e-324, 1e-5, 1e16, 0.1, 1 / 3]
    assert orjson.dumps(x, option=orjson.OPT_SERIALIZE_NUMPY) == orjson.dumps(x.tolist())
    i = np.r_[np.arange(-5, 40), 2**62]
    assert orjson.dumps(i, option=orjson.OPT_SERIALIZE_NUMPY) == orjson.dumps(i.tolist())


def _reference(n, m, fields, flag=None):
    """The nested lists of dicts, element by element with Python numbers (None for non-finite
    values of a ("null", a) column), encoded by dumps_json."""

    def value(a, j, k):
        if isinstance(a, tuple):
            v = np.broadcast_to(np.asarray(a[1]), (n, m))[j, k].item()
            return v if np.isfinite(v) else None
        v = np.broadcast_to(np.asarray(a), (n, m))[j, k]
        return v if v is None or isinstance(v, str) else v.item()

    rows = []
    for j in range(n):
        row = []
        for k in range(m):
            d = {}
            for key, a in fields:
                d[key] = {c: value(b, j, k) for c, b in a.items()} if isinstance(a, dict) else value(a, j, k)
            if flag is not None and np.broadcast_to(flag[1], (n, m))[j, k]:
                d[flag[0]] = True
            row.append(d)
        rows.append(row)
    return dumps_json(rows)


def test_json_records_equals_the_encoded_dicts():
    rng = np.random.default_rng(2)
    n, m = 7, 5
    f = rng.standard_normal((n, m)) * 10.0 ** rng.integers(-12, 12, (n, m))
    damp = rng.random((n, m))
    damp[1, 2], damp[3, 0] = np.inf, np.nan
    whirl = np.array([["forward", 'backward, "b"', "ü", None, "-"]] * n, dtype=object)
    fields = [
        ("index", np.arange(1, m + 1)),
        ("f %d", f),  # a % in a key is literal text
        ("empty", {}),
        ("fractions", {"a": rng.random((n, m)), "b,c": np.zeros((n, m)), "d": -f}),
        ("damping", ("null", damp)),
        ("whirl", whirl),
        ("label", rng.integers(0, 99, (n, m))),
        ("nested_last", {"x": f.T.copy().T}),  # a non-contiguous view
    ]
    mask = rng.random((n, m)) < 0.3
    assert json_records(n, m, fields, flag=("rigid_body", mask)) == _reference(n, m, fields, ("rigid_body", mask))
    assert json_records(n, m, fields) == _reference(n, m, fields)
    assert json_records(n, m, fields[:2], around=(b'{"%s":', b"}")) == b'{"%s":' + _reference(n, m, fields[:2]) + b"}"
    assert json_records(3, 0, fields) == b"[[],[],[]]" and json_records(0, 4, fields) == b"[]"
    bad = f.copy()
    bad[2, 3] = np.nan
    with pytest.raises(ValueError, match="not JSON compliant"):
        json_records(n, m, [("f", bad)])
    with pytest.raises(ValueError, match="not JSON compliant"):
        json_records(n, m, [("f", {"g": np.full((n, m), np.inf)})])


@pytest.fixture(scope="module")
def km_sweep():
    return sweep(preset_factory(PRESETS["spur-ch2"]), "km", np.linspace(0.5e8, 2e8, 40), count=12, progress=False)


def test_sweep_to_json_is_dumps_of_to_dict(km_sweep):
    r = km_sweep
    assert r.rigid.any()  # the rigid-body flag is written
    assert r.to_json() == dumps_json(r.to_dict())
    assert json.loads(r.to_json()) == json.loads(json.dumps(r.to_dict(), allow_nan=False))
    r.frequencies_hz = r.frequencies_hz.copy()
    r.frequencies_hz[3, 4] = np.nan
    with pytest.raises(ValueError, match="not JSON compliant"):
        r.to_json()


def test_sweep_json_serial_and_workers_byte_identical():
    """The command's stdout, byte for byte: serial, two local processes, two Dask workers."""
    base = ["sweep", "spur-ch2", "--param", "km", "--values", "0.5e8:2e8:70", "--count", "10", "--bending", "8",
            "--torsion", "6", "--json", "--quiet"]  # fmt: skip
    serial = CliRunner().invoke(main, base)
    assert serial.exit_code == 0, serial.output
    two = CliRunner().invoke(main, [*base, "--workers", "2"])
    assert two.exit_code == 0, two.output
    assert two.stdout_bytes == serial.stdout_bytes
    assert json.loads(serial.stdout_bytes)["values"][-1] == 2e8
    pytest.importorskip("distributed")
    dask = CliRunner().invoke(main, [*base, "--workers", "2", "--backend", "dask"])
    assert dask.exit_code == 0, dask.output
    assert dask.stdout_bytes == serial.stdout_bytes


def test_campbell_to_json_is_dumps_of_to_dict():
    from drivedyn.analysis import Drive
    from drivedyn.study.campbell import campbell

    res = campbell(Drive(PRESETS["helical-ch3"].build(), basis=dd.BasisSizes(7, 5)), np.linspace(0, 1.5, 12), 8, None)
    extra = {"operating_speed_rpm": [1500.0], "separation_margins": []}
    assert res.to_json(**extra) == dumps_json({**res.to_dict(), **extra})
    assert res.to_json() == dumps_json(res.to_dict())
    assert b'"rigid_body":true' in res.to_json() and b'"whirl":"forward"' in res.to_json()


def test_study_json_with_points_not_computed():
    """study --json: arrays written as they are, a point not computed null (the reference: each row
    a Python list, as before)."""
    from drivedyn.study.store import MemoryStudy
    from drivedyn.study.sweep import study_dict

    rng = np.random.default_rng(3)
    ms = MemoryStudy(("km", "K1"), rng.random((6, 2)), 4, ["torsion_1", "mesh"], {"system": "spur-ch2"})
    data = {k: rng.random((2, 4)) for k in ("frequency_hz", "frequency_dimensionless", "growth_rate_dimensionless")}
    ms.write(0, 2, {**data, "energy_fraction": rng.random((2, 4, 2))})
    ms.write(4, 6, {**data, "energy_fraction": rng.random((2, 4, 2))})
    done = ms.completed.astype(bool)

    def rows(a):
        return [r.tolist() if ok else None for r, ok in zip(a, done)]

    ref = {"system": "spur-ch2", "params": ["km", "K1"], "values": ms.values.tolist(), "modes": 4, "completed": 4,
           **{k: rows(ms.data[k]) for k in ("frequency_hz", "frequency_dimensionless", "growth_rate_dimensionless")},
           "energy_fractions": {c: rows(ms.data["energy_fraction"][:, :, i]) for i, c in enumerate(ms.categories)}}  # fmt: skip
    assert dumps_json(study_dict(ms)) == dumps_json(ref)
    ms.write(2, 4, {**data, "energy_fraction": rng.random((2, 4, 2))})
    done[:] = True
    ref = {**ref, "completed": 6, **{k: rows(ms.data[k]) for k in ("frequency_hz", "frequency_dimensionless", "growth_rate_dimensionless")},
           "energy_fractions": {c: rows(ms.data["energy_fraction"][:, :, i]) for i, c in enumerate(ms.categories)}}  # fmt: skip
    assert dumps_json(study_dict(ms)) == dumps_json(ref)
    ms.data["frequency_hz"][1, 2] = np.nan
    with pytest.raises(ValueError, match="not JSON compliant"):
        dumps_json(study_dict(ms))
