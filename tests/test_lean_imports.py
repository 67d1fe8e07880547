"""Study commands import only what they use (issue 13: process start is part of every command's
cost), and a study held in memory equals the same study written to a file."""

from __future__ import annotations

import json
import os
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


@pytest.mark.parametrize(
    "args",
    [
        ["sweep", "spur-ch2", "--param", "km", "--values", "0.5e8:2e8:4", *SMALL],
        ["study", "spur-ch2", "--param", "km", "--values", "0.5e8:2e8:4", "--backend", "serial", *SMALL],
        ["sweep", "helical-ch3", "--param", "km", "--values", "0.5e8:2e8:4", *SMALL],
    ],
    ids=["sweep", "study", "helical"],
)
def test_linear_sweep_fast_path_imports_no_scipy(args):
    """A sweep of a rank-one parameter (the secular path, fixed blocks solved once) runs on numpy
    alone: scipy.linalg (~0.2 s to import) is loaded only by the solvers that need it; neither
    numpy.ma (~10 ms, what np.unique imports) nor the TOML reader of system files is loaded."""
    code = (
        "import sys\n"
        "from drivedyn.cli import main\n"
        "try:\n    main(sys.argv[1:])\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
        "print('UNUSED', sorted(m for m in sys.modules if m.partition('.')[0] in ('scipy', 'tomllib') or m.split('.')[:2] == ['numpy', 'ma']),"
        " file=sys.stderr)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=300, check=True)
    assert json.loads(proc.stdout)
    line = next(x for x in proc.stderr.splitlines() if x.startswith("UNUSED"))
    assert line == "UNUSED []", line


def test_a_blas_imported_late_runs_single_threaded_too():
    """scipy (and its own OpenBLAS) is imported on first use, after the CLI limited the BLAS already
    loaded (numpy's): it must run single-threaded as well (a K8 sweep solves its dense block by
    LAPACK dsygvd from scipy)."""
    code = (
        "import sys\n"
        "from drivedyn.cli import main\n"
        "try:\n    main(sys.argv[1:])\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
        "from threadpoolctl import threadpool_info\n"
        "print('BLAS', sorted((i['filepath'], i['num_threads']) for i in threadpool_info() if i['user_api'] == 'blas'), file=sys.stderr)\n"
    )
    args = ["sweep", "spur-ch2", "--param", "K8", "--values", "1:2:4", *SMALL]
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")}
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, timeout=300, check=True, env=env)
    blas = eval(next(x for x in proc.stderr.splitlines() if x.startswith("BLAS"))[len("BLAS ") :])  # our own repr
    assert any("scipy.libs" in path for path, _ in blas) and len(blas) >= 2, blas  # numpy's and scipy's
    assert all(n == 1 for _, n in blas), blas


def test_a_study_worker_keeps_a_late_blas_single_threaded():
    """A study worker limits its BLAS before the first chunk; scipy, loaded later by a dense block, too."""
    code = (
        "import numpy\n"
        "from drivedyn.study.backends import _single_thread_blas\n"
        "_single_thread_blas()\n"
        "import scipy.linalg\n"
        "from threadpoolctl import threadpool_info\n"
        "print(sorted((i['filepath'], i['num_threads']) for i in threadpool_info() if i['user_api'] == 'blas'))\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "OMP_NUM_THREADS")}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True, env=env)
    blas = eval(proc.stdout)  # our own repr
    assert len(blas) >= 2 and all(n == 1 for _, n in blas), blas


def test_help_loads_no_numerics():
    code = "import sys\nfrom drivedyn.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass\n" \
           "print('LOADED', sorted({m.split('.')[0] for m in sys.modules} & {'numpy', 'scipy', 'pint', 'xarray', 'matplotlib'}), file=sys.stderr)\n"  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert "Usage" in proc.stdout and "sweep" in proc.stdout
    assert "LOADED []" in proc.stderr, proc.stderr


def _pencils():
    """Reduced block pencils of the presets (the matrices the fast path decomposes) and random
    SPD pencils with K's conditioning of the energy-orthonormal bases (1e3) and a wide M."""
    from drivedyn.study.batch import ParametricModel

    out = []
    for preset, name in (("spur-ch2", "km"), ("helical-ch3", "km"), ("belt-ch4", "K8")):
        pm = ParametricModel(SystemSpec.of(preset, basis=BasisSizes(8, 6)), [name])
        for b in pm.blocks():
            e0 = np.eye(1, b.K.shape[0])
            out.append((f"{preset}-{b.dof}", pm.mass(b, e0)[0], pm.stiffness(b, e0)[0]))
    rng = np.random.default_rng(3)
    for n, spread in ((12, 3), (60, 5)):
        Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
        K = Q @ np.diag(np.logspace(0, 3, n)) @ Q.T
        Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
        M = Q @ np.diag(np.logspace(-spread, 0, n)) @ Q.T
        out.append((f"random-{n}", M, K))
    return out


def _backward_error(A, B, w, X):
    return np.linalg.norm(A @ X - B @ X * w, axis=0) / ((np.linalg.norm(A, 2) + np.abs(w) * np.linalg.norm(B, 2)) * np.linalg.norm(X, axis=0))


def test_numpy_generalised_eigh_equals_dsygvd():
    """drivedyn.solve.eigh_pencil (numpy Cholesky + eigh) against scipy.linalg.eigh(A, B) (LAPACK
    dsygvd), both orders the fast path uses (M x = μ K x in rank_one, K x = ω² M x for the
    nominal ω², eigenvalues only): eigenvalues to 1e-12 of the largest, XᵀBX = I, the backward
    error as small as dsygvd's and rank_one's simple vectors equal up to sign (B-product 1 to 1e-10)."""
    import scipy.linalg as sla

    from drivedyn.solve import eigh_pencil

    pencils = _pencils()
    assert len(pencils) >= 6
    for label, M, K in pencils:
        for A, B in ((M, K), (K, M)):
            w_ref, X_ref = sla.eigh(A, B, driver="gvd")
            w, X = eigh_pencil(A, B)
            scale = np.abs(w_ref).max()
            np.testing.assert_allclose(w, w_ref, rtol=0, atol=1e-12 * scale, err_msg=label)
            np.testing.assert_allclose(eigh_pencil(A, B, vectors=False), w_ref, rtol=0, atol=1e-12 * scale, err_msg=label)
            assert np.abs(X.T @ B @ X - np.eye(w.size)).max() < 1e-12, label
            # backward error no worse than dsygvd's (which is not at ε where B, M, is ill conditioned)
            assert _backward_error(A, B, w, X).max() <= max(4 * _backward_error(A, B, w_ref, X_ref).max(), 1e-14), label
            if A is M:  # rank_one's vectors (the nominal ω² use none)
                gap = np.minimum(np.diff(w, prepend=-np.inf), np.diff(w, append=np.inf))
                simple = gap > 1e-4 * scale  # a vector's error is ε·max μ/gap: ≤ 1e-12 here
                assert simple.sum() >= 3, label
                overlap = np.abs(np.einsum("ik,ik->k", X, B @ X_ref))
                np.testing.assert_allclose(overlap[simple], 1.0, atol=1e-10, err_msg=label)
    with pytest.raises(np.linalg.LinAlgError):
        eigh_pencil(np.eye(3), np.diag([1.0, -1.0, 2.0]))


def test_numpy_null_space_and_components_equal_scipys():
    """drivedyn.solve.null_space spans scipy.linalg.null_space's subspace (orthonormal, same rank
    rule); batch._components groups the coordinates as scipy.sparse.csgraph.connected_components."""
    import scipy.linalg as sla
    from scipy.sparse.csgraph import connected_components

    from drivedyn.solve import null_space
    from drivedyn.study.batch import ParametricModel, _components

    rng = np.random.default_rng(5)
    wide = rng.standard_normal((4, 11))
    cases = [wide, np.vstack([wide, wide[:2].sum(axis=0)]), np.zeros((2, 5)), rng.standard_normal((6, 6))]
    for A in cases:
        N, ref = null_space(A), sla.null_space(A, rcond=1e-12)
        assert N.shape == ref.shape
        np.testing.assert_allclose(N.T @ N, np.eye(N.shape[1]), atol=1e-13)
        np.testing.assert_allclose(N @ N.T, ref @ ref.T, atol=1e-13)
        assert np.abs(A @ N).max(initial=0.0) < 1e-13 * max(np.abs(A).max(), 1)
    sizes = set()
    for preset, name in (("spur-ch2", "km"), ("helical-ch3", "km"), ("belt-ch4", "K8")):
        pm = ParametricModel(SystemSpec.of(preset, basis=BasisSizes(8, 6)), [name])
        C, R = pm.drive.mats.constraints, pm.drive.red.rigid
        for gyro in (False, True):
            groups = _components(pm._terms, C, R, gyro)
            pattern = np.abs(C.T) @ np.abs(C) + np.abs(R) @ np.abs(R.T)
            for t in pm._terms:
                pattern = pattern + np.abs(t.M) + sum(np.abs(k) for k in t.K_parts.values()) + (np.abs(t.G) + np.abs(t.Kc) if gyro else 0)
                if t.C is not None:
                    pattern = pattern + np.abs(t.C)
            ncomp, labels = connected_components(pattern > 0, directed=False)
            assert [g.tolist() for g in groups] == [np.flatnonzero(labels == g).tolist() for g in range(ncomp)], (preset, gyro)
            sizes.add(len(groups))
    assert max(sizes) > 1  # some drive does split (the spur pair's uncoupled bending plane)


def test_model_build_assembles_twice_and_its_derivative_is_the_central_difference(monkeypatch):
    """ParametricModel reuses the drive's assembly at the nominal point for ∂/∂p (two assemblies
    for one parameter, not three) and equal segment bases share their derivative coefficients;
    the derivative equals the central difference of two independent assemblies to round-off."""
    from drivedyn import assemble as asm
    from drivedyn import basis
    from drivedyn.study import batch
    from drivedyn.study.batch import ParametricModel, _probe

    calls = []
    real = asm.assemble
    monkeypatch.setattr(batch, "assemble", lambda *a, **k: calls.append(1) or real(*a, **k))
    monkeypatch.setattr("drivedyn.analysis.assemble", lambda *a, **k: calls.append(1) or real(*a, **k))
    spec = SystemSpec.of("spur-ch2", basis=BasisSizes(8, 6))
    pm = ParametricModel(spec, ["km"])
    assert len(calls) == 2
    lo, _, hi = _probe(spec, "km")[1]
    ma, mb = (real(asm.Discretization(spec.build({"km": v}), spec.basis), spec.formulation, spec.disk_lever) for v in (lo, hi))
    d = pm._terms[1]
    for c in ma.K_parts:
        ref = (mb.K_parts[c] - ma.K_parts[c]) / (hi - lo)
        scale = max(np.abs(ma.K_parts[c]).max() / (hi - lo), 1e-300)
        assert np.abs(d.K_parts[c] - ref).max() <= 1e-13 * scale, c
    assert np.abs(d.M).max() == 0.0 and np.abs(d.K_parts["mesh"]).max() > 0
    b1 = basis.SegmentBasis(0.1, 0.7, 6, True, False)
    b2 = basis.SegmentBasis(0.1, 0.7, 6, True, False)
    assert b1 is not b2 and b1._derivative_coefficients is b2._derivative_coefficients
    assert not b1._derivative_coefficients[2].flags.writeable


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
