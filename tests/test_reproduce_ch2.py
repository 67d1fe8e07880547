"""`drivedyn reproduce`: the chapter dispatch (the reproductions themselves: test_reproduce_claims.py)."""

from __future__ import annotations

import sys

import pytest
from click.testing import CliRunner

from drivedyn import InputError
from drivedyn.cli import main
from drivedyn.reproduce import run_chapter


def test_unknown_and_unavailable_chapters(monkeypatch, tmp_path):
    with pytest.raises(InputError):
        run_chapter("ch9", tmp_path)
    # a chapter whose module is not there yet
    monkeypatch.setitem(sys.modules, "drivedyn.reproduce.ch3", None)
    with pytest.raises(InputError) as e:
        run_chapter("ch3", tmp_path)
    assert "not available yet" in str(e.value)
    res = CliRunner().invoke(main, ["reproduce", "ch3", "--out", str(tmp_path)])
    assert res.exit_code == 2
    assert "not available yet" in res.stderr and len(res.stderr.strip().splitlines()) == 1


def test_reproduce_command_rejects_a_tiny_grid(tmp_path):
    res = CliRunner().invoke(main, ["reproduce", "ch2", "--out", str(tmp_path), "--points", "2"])
    assert res.exit_code == 2
    assert "--points" in res.stderr
