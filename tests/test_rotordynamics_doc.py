"""The worked example of docs/rotordynamics.md: every command shown runs, and prints what is shown."""

import re
import shlex
from pathlib import Path

import numpy as np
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


def test_sign_off_verdicts_are_what_the_numbers_give(monkeypatch):
    """The sign-off table's verdict column, recomputed: API 684 margins from the unbalance peaks, API 617
    log decrements over the operating range, stability from the log-dec map up to 9000 rpm."""
    import drivedyn as dd
    from drivedyn.logdec import API617_MIN_LOG_DEC, logdec_map
    from drivedyn.unbalance import Unbalance, iso_unbalance, unbalance_response

    monkeypatch.chdir(ROOT)
    table = DOC[DOC.index("**Sign-off**") :].split("\n\n")[1]
    verdict = {row.split("|")[1].strip(): row.split("|")[4].strip() for row in table.splitlines()[2:]}
    drive = dd.load("examples/gear-pair-fluid-film.toml")
    pinion = drive.system.disk("pinion")
    operating = (3000.0, 3600.0)
    ub = Unbalance(iso_unbalance("G 2.5", pinion.mass, operating[1]), disk="pinion")
    peaks = unbalance_response(drive, [ub], np.linspace(500, 9000, 171), None, operating).peaks()
    margins = [p.meets_api684 for p in peaks if p.meets_api684 is not None]
    in_range = logdec_map(drive, np.linspace(*operating, 5), 6).log_decrements
    up_to_9000 = logdec_map(drive, np.linspace(0, 9000, 10), 6)

    def word(ok: bool) -> str:
        return "pass" if ok else "FAIL"

    assert margins and verdict["separation margin of each resonance, API 684 (AF by half-power)"] == word(all(margins))
    assert verdict["log decrement in the operating range, API 617 level I"] == word(in_range.min() >= API617_MIN_LOG_DEC)
    assert verdict["stability up to 9000 rpm"] == word(up_to_9000.first_unstable_rpm is None)
