"""A response over any number of frequencies, streamed block by block (memory bounded by a block)."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import drivedyn as dd
from drivedyn.study.runup import response_stream


@pytest.fixture(scope="module")
def drive():
    return dd.Drive(dd.spur_pair_ch2(), dd.BasisSizes(8, 6))


def test_the_blocks_are_the_response_over_all_frequencies(drive):
    e = dd.STE("mesh", 1.0)
    ref = drive.response(e, np.linspace(0.01, 3.0, 1001), damping=0.03)
    parts = list(response_stream(drive, e, 0.01, 3.0, 1001, block=128, damping=0.03))
    assert len(parts) == 8
    np.testing.assert_array_equal(np.concatenate([r.frequencies_dimensionless for r in parts]), ref.frequencies_dimensionless)
    for k, v in ref.outputs.items():
        np.testing.assert_array_equal(np.concatenate([r.outputs[k] for r in parts]), v, err_msg=k)


def _peak_bytes(drive, count: int) -> int:
    e = dd.STE("mesh", 1.0)
    tracemalloc.start()
    top = 0.0
    for r in response_stream(drive, e, 0.01, 3.0, count, block=2000):
        top = max(top, float(np.abs(r.outputs["mesh_force"]).max()))  # a reduction: nothing kept
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert top > 0
    return peak


def test_memory_does_not_grow_with_the_number_of_frequencies(drive):
    small, large = _peak_bytes(drive, 4_000), _peak_bytes(drive, 40_000)
    assert large < 1.5 * small  # ten times the frequencies, the same peak (one block)


@pytest.mark.parametrize("bad", [{"count": 0}, {"count": 2.5}, {"block": 0}])
def test_bad_counts_are_one_line(drive, bad):
    kw = {"count": 10, "block": 4, **bad}
    with pytest.raises(dd.InputError):
        next(response_stream(drive, dd.STE("mesh", 1.0), 0.1, 1.0, kw.pop("count"), **kw))
