"""The worked example of docs/rotordynamics.md: every command shown runs, and prints what is shown."""

import re
import shlex
from pathlib import Path

import pytest
from click.testing import CliRunner

from drivedyn.cli import main

ROOT = Path(__file__).resolve().parent.parent
DOC = (ROOT / "docs" / "rotordynamics.md").read_text()
SECTION = DOC[DOC.index("## Worked example") : DOC.index("## Against ROSS")]
BLOCKS = [(m.group(1), m.group(2)) for m in re.finditer(r"```\n\$ (drivedyn [^\n]+)\n(.*?)```", SECTION, re.DOTALL)]


def test_the_example_shows_commands():
    assert len(BLOCKS) == 2 and (ROOT / "examples" / "gear-pair-fluid-film.toml").exists()


@pytest.mark.parametrize("command, shown", BLOCKS, ids=[c.split()[1] for c, _ in BLOCKS])
def test_worked_example_output(command, shown, monkeypatch):
    monkeypatch.chdir(ROOT)
    r = CliRunner().invoke(main, shlex.split(command)[1:])
    assert r.exit_code == 0, r.output
    printed = [" ".join(line.split()) for line in r.output.splitlines()]
    for line in shown.strip().splitlines():
        assert " ".join(line.split()) in printed, f"docs/rotordynamics.md shows {line!r}; the command prints\n{r.output}"
