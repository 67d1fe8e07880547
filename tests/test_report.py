"""`drivedyn report`: a self-contained HTML page that renders in a real headless browser.

Expected values are the dissertation's (Table 3.2 inputs, the Fig. 3.5 critical speed) or closed
forms written out here; the page's own numbers are only compared with the library called
directly (checked elsewhere) where the test is about plumbing.
"""

from __future__ import annotations

import base64
import math
import re
import shutil
import subprocess
from dataclasses import fields
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import drivedyn as dd
from drivedyn.cli import main, resolve_setup
from drivedyn.report import FIELD_UNITS, REPORT_FILE, format_quantity, write_report

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SMALL = ["--bending", "8", "--torsion", "6", "--count", "8", "--shapes", "2"]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


class _Page(HTMLParser):
    """Collects <img> sources, anything that would load an external resource, and the text."""

    def __init__(self):
        super().__init__()
        self.images: list[str] = []
        self.external: list[str] = []
        self.scripts = 0
        self.text: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.images.append(a.get("src", ""))
        if tag == "script":
            self.scripts += 1
        if tag == "link" or (tag != "img" and any(k in a for k in ("src", "href"))):
            self.external.append(f"{tag} {a}")

    def handle_data(self, data):
        self.text.append(data)


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def _report(tmp_path: Path, *args: str) -> Path:
    out = tmp_path / "rep"
    result = CliRunner().invoke(main, ["report", *args, "--out", str(out)])
    assert result.exit_code == 0, (result.stderr, result.exception)
    assert "report written to" in result.stdout
    return out / REPORT_FILE


@pytest.fixture(scope="module")
def helical(tmp_path_factory) -> Path:
    return _report(tmp_path_factory.mktemp("helical"), "helical-ch3", "--omega", "0.2", *SMALL)


def test_page_is_self_contained_and_its_images_are_pngs(helical):
    page = _parse(helical)
    assert page.external == [] and page.scripts == 0, "no external resources, no scripts"
    assert len(page.images) >= 4  # energy bars, mode shapes, Campbell diagram, frequency response
    for src in page.images:
        head, _, data = src.partition(",")
        assert head == "data:image/png;base64"
        png = base64.b64decode(data, validate=True)
        assert png[:8] == b"\x89PNG\r\n\x1a\n"
        width, height = int.from_bytes(png[16:20], "big"), int.from_bytes(png[20:24], "big")  # IHDR
        assert width > 200 and height > 100
    assert (helical.parent / "modes.csv").is_file()


def test_inputs_are_echoed_with_units(helical):
    """Table 3.2's values appear as an engineer writes them; every field of every part is listed."""
    text = " ".join(_parse(helical).text)
    for shown in ("45 mm", "200 GPa", "84 GPa", "47 MN/m", "10 kN·m/rad", "65 mm", "75 mm", "3 kg", "7800 kg/m³", "20 deg"):
        assert shown in text, shown
    s = dd.helical_pair_ch3()
    for part in (*s.shafts, *s.disks, *s.couplings):
        for f in fields(part):
            if f.name != "name":
                assert f.name in text, f.name
    for name in ("shaft1", "shaft2", "gear1", "gear2", "mesh"):
        assert name in text


def test_every_part_field_has_a_unit():
    for cls in (dd.Shaft, dd.Disk, dd.GearMesh, dd.BeltSpan, dd.Bearing):
        missing = [f.name for f in fields(cls) if f.name not in FIELD_UNITS]
        assert not missing, (cls.__name__, missing)


def test_quantities_are_shown_with_prefixes():
    assert format_quantity(0.045, "m") == "45 mm"
    assert format_quantity(200e9, "Pa") == "200 GPa"
    assert format_quantity(47e6, "N/m") == "47 MN/m"
    assert format_quantity(0.8, "m") == "800 mm"
    assert format_quantity(1.0, "m") == "1 m"
    assert format_quantity(2e-6, "m") == "2 µm"
    assert format_quantity(0.0, "N/m") == "0 N/m"
    assert format_quantity(True, None) == "True" and format_quantity(None, "m") == "—"


def test_groups_settings_and_sections(helical):
    text = " ".join(_parse(helical).text)
    # Table 3.2's groups: K1 = K2 = G·J/(E·I) = 84/200 · 2 = 0.84, K3 = K4 = ρJ/(ρA·L1²) = (d²/8)/L1² = 0.125
    assert re.search(r"K1\s+0\.84\s", text) and re.search(r"K3\s+0\.125\s", text)
    for heading in ("Summary", "Analysis settings", "Inputs", "Dimensionless groups", "Convergence check", "Natural modes",
                    "Mode shapes", "Campbell diagram", "Frequency response"):  # fmt: skip
        assert heading in text, heading
    assert "inertial" in text and "8 bending / 6 torsion" in text
    assert "µm of loaded static transmission error" in text  # a gear drive is excited by its STE


def test_modes_and_convergence_match_the_library(tmp_path):
    setup = resolve_setup("belt-ch4", omega=0.2, bending=8, torsion=6)
    summary = write_report(setup, tmp_path, system_arg="belt-ch4", count=6, shapes=1, campbell_speeds=np.linspace(0, 0.3, 7))
    ref = dd.Drive(dd.belt_span_ch4(), dd.BasisSizes(8, 6)).modes(6, 0.2).frequencies_hz
    np.testing.assert_allclose(summary.frequencies_hz, ref, rtol=1e-12)
    big = dd.Drive(dd.belt_span_ch4(), dd.BasisSizes(14, 10)).modes(6, 0.2).frequencies_hz
    expected = np.max(np.abs(big[1:] - ref[1:]) / ref[1:])
    assert summary.convergence == pytest.approx(expected, rel=1e-6, abs=1e-15)
    assert summary.convergence < 1e-6
    assert "1 N force on shaft 1" in summary.excitation  # a belt drive is excited by a force on shaft 1


def test_dissertation_critical_speed_of_fig_3_5(tmp_path):
    """Ch. 3, dissertation formulation: the rotating-frame frequency reaches zero at Ω ≈ 0.3578 (Fig. 3.5)."""
    setup = resolve_setup("helical-ch3", formulation="dissertation", bending=8, torsion=6)
    summary = write_report(setup, tmp_path, count=6, shapes=0, campbell_speeds=np.linspace(0.0, 0.5, 11))
    rpm_per_unit = 60 / (2 * math.pi) / setup.scales.time
    crit = np.array(summary.critical_speeds_rpm) / rpm_per_unit
    assert crit.size and np.min(np.abs(crit - 0.3578)) < 0.01 * 0.3578
    assert "reaches zero" in summary.path.read_text(encoding="utf-8")


def test_system_file_is_echoed(tmp_path):
    path = _report(tmp_path, str(EXAMPLES / "spur_custom.toml"), *SMALL, "--teeth", "25")
    text = path.read_text(encoding="utf-8")
    assert "spur_custom.toml" in text and "560 MN/m" in text and "pinion" in text
    assert "mesh order" in text  # --teeth adds the mesh-order line


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["report", "spur-ch2"], "--out"),
        (["report", "spur-ch2", "--out", "{file}"], "--out"),
        (["report", "spur-ch2", "--out", "{dir}", "--campbell-rpm", "5:1:3"], "--campbell-rpm"),
        (["report", "spur-ch2", "--out", "{dir}", "--damping", "0"], "--damping"),
        (["report", "spur-ch2", "--out", "{dir}", "--count", "1"], "--count"),
        (["report", "spur-ch2", "--out", "{dir}", "--set", "kmm=3"], "did you mean 'km'"),
        (["report", "spur-ch2", "--out", "{dir}", "--count", "9999", "--bending", "4", "--torsion", "3"], "--count"),
    ],
)
def test_report_input_errors(tmp_path, args, fragment):
    afile = tmp_path / "a-file"
    afile.write_text("x")
    args = [a.format(file=afile, dir=tmp_path / "out") for a in args]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2, (result.stdout, result.exception)
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert fragment in result.stderr


# -- a real browser --------------------------------------------------------------------------------
_PROBE = """<script>
window.addEventListener('load', () => {
  const imgs = [...document.images];
  document.body.setAttribute('data-probe', imgs.map(i => i.complete && i.naturalWidth > 0 ? i.naturalWidth : 0).join(','));
});
</script></body>"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (Debian: apt-get install -y chromium); .ci/run installs it")
def test_renders_in_headless_chromium_and_every_image_loads(helical, tmp_path):
    """Load the page in headless Chromium; a probe script reports each image's decoded width."""
    probed = tmp_path / "probed.html"
    html = helical.read_text(encoding="utf-8")
    probed.write_text(html.replace("</body>", _PROBE, 1), encoding="utf-8")
    base = [CHROMIUM, "--headless", "--disable-gpu", "--no-sandbox", "--disable-dev-shm-usage", f"--user-data-dir={tmp_path / 'profile'}"]
    dom = subprocess.run([*base, "--virtual-time-budget=10000", "--dump-dom", probed.as_uri()],
                         capture_output=True, text=True, timeout=120, check=True).stdout  # fmt: skip
    m = re.search(r'data-probe="([0-9,]*)"', dom)
    assert m, "the page did not finish loading in the browser"
    widths = [int(w) for w in m.group(1).split(",") if w]
    assert len(widths) == len(_parse(helical).images) >= 4
    assert all(w > 0 for w in widths), widths
    shot = tmp_path / "page.png"
    subprocess.run([*base, "--hide-scrollbars", "--window-size=1200,2400", f"--screenshot={shot}", helical.as_uri()],
                   capture_output=True, timeout=120, check=True)  # fmt: skip
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)
    assert img.shape[0] == 2400 and img.shape[1] == 1200
    assert float(np.std(img[..., :3])) > 0.05, "the rendered page is blank"


@pytest.fixture(scope="module")
def spur_si(tmp_path_factory) -> Path:
    """An SI gearbox with an operating speed (1500 rpm in the file) and teeth: margins and mesh markers appear."""
    return _report(tmp_path_factory.mktemp("spur"), str(EXAMPLES / "spur_custom.toml"), "--teeth", "25", *SMALL)


def test_campbell_shows_the_operating_speed_and_separation_margins(spur_si):
    text = " ".join(_parse(spur_si).text)
    assert "operating speed 1500 rpm with the API 684 separation-margin bands" in text
    assert "separation margin (%)" in text and "required (%)" in text
    # mesh-order critical speeds: 25 teeth x rpm/60 = f, so each critical rpm is 60 f / 25; their margins are
    # |rpm - 1500| / 1500 and must read "inside the margin" exactly when below 16 % (under) or 26 % (over)
    # (this undamped drive: AF = ∞, the strictest requirement)
    rows = re.findall(r"<tr><td>(\d+)</td><td>([\d.]+)</td><td>([\d.]+)</td><td>\d+</td><td>mode crosses the mesh order 25×</td><td>-</td>"
                      r"<td>∞ \(undamped\)</td><td>([\d.]+)</td><td>(\d+)</td><td>([a-z ]+)</td></tr>", spur_si.read_text(encoding="utf-8"))  # fmt: skip
    assert rows
    for _, rpm, f, margin, req, verdict in rows:
        assert float(rpm) == pytest.approx(60 * float(f) / 25, rel=1e-4)
        expect = abs(float(rpm) - 1500) / 1500
        assert float(margin) == pytest.approx(100 * expect, abs=0.06)
        assert float(req) == (16 if float(rpm) < 1500 else 26)
        assert verdict == ("clear" if 100 * expect >= float(req) else "inside the margin")


def test_response_is_in_si_with_mesh_frequency_markers(spur_si):
    text = " ".join(_parse(spur_si).text)
    assert "dB re 1 µm, 1 mrad and 1 N" in text
    assert "the mesh frequency (25 teeth) and its harmonics at the operating speed" in text
    assert "one scale in mm" in text  # mode shapes in SI


def _dom_at_1280(page: Path, probe: str, tmp_path: Path) -> str:
    """The DOM of the report ``page`` with the script ``probe`` before </body>, after loading it in headless
    Chromium in a 1280 × 900 px window."""
    probed = tmp_path / "probed.html"
    probed.write_text(page.read_text(encoding="utf-8").replace("</body>", probe, 1), encoding="utf-8")
    base = [CHROMIUM, "--headless", "--disable-gpu", "--no-sandbox", "--disable-dev-shm-usage", f"--user-data-dir={tmp_path / 'profile'}"]
    return subprocess.run([*base, "--window-size=1280,900", "--virtual-time-budget=10000", "--dump-dom", probed.as_uri()],
                          capture_output=True, text=True, timeout=120, check=True).stdout  # fmt: skip


_WIDTH_PROBE = """<script>
window.addEventListener('load', () => {
  document.body.setAttribute('data-width', document.documentElement.scrollWidth + ',' + window.innerWidth);
});
</script></body>"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (Debian: apt-get install -y chromium); .ci/run installs it")
def test_no_horizontal_overflow_at_1280_px(spur_si, tmp_path):
    """The widest page (every energy category as a column) fits a 1280 px window: tables wrap or scroll inside."""
    dom = _dom_at_1280(spur_si, _WIDTH_PROBE, tmp_path)
    m = re.search(r'data-width="(\d+),(\d+)"', dom)
    assert m, "the page did not finish loading in the browser"
    scroll, inner = int(m.group(1)), int(m.group(2))
    assert inner == 1280
    assert scroll <= 1280, f"the page is {scroll} px wide at a 1280 px window"


_TABLE_PROBE = """<script>
window.addEventListener('load', () => {
  const wide = [...document.querySelectorAll('.tw')].filter(w => w.scrollWidth > w.clientWidth + 1)
    .map(w => w.querySelector('th').textContent.trim());
  document.body.setAttribute('data-scrolling', wide.join('|') || 'none');
});
</script></body>"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed (Debian: apt-get install -y chromium); .ci/run installs it")
def test_geometry_drive_with_a_spring_bearing_reads_at_1280_px(tmp_path):
    """A long bearing text once set a column wider than the page: the shafts' values sat out of sight inside a
    scrolling table.  Every table now fits a 1280 px window; the gears' teeth give the mesh order by default."""
    from drivedyn.templates import TEMPLATES

    text = TEMPLATES["spur"].replace('right_bearing = "pinned"', 'right_bearing = { stiffness = "300 MN/m" }', 1)
    path = tmp_path / "drive.toml"
    path.write_text(text, encoding="utf-8")
    page = _report(tmp_path, str(path), *SMALL)
    words = " ".join(_parse(page).text)
    assert "flexible: stiffness_uncoupled = 300 MN/m, stiffness_coupled = 300 MN/m" in words
    assert "tilt_stiffness_uncoupled = 0" not in words  # zero springs are left out
    assert "mesh order 16×" in words and "the mesh frequency (16 teeth)" in words  # teeth from the file's pinion
    dom = _dom_at_1280(page, _TABLE_PROBE, tmp_path)
    m = re.search(r'data-scrolling="([^"]*)"', dom)
    assert m, "the page did not finish loading in the browser"
    assert m.group(1) == "none", f"tables scrolling sideways at 1280 px: {m.group(1)}"


def test_damped_drive_gets_a_campbell_diagram_within_its_bearing_tables(tmp_path):
    """A drive on fluid-film bearings (speed tables to 9000 rpm of shaft 1): the report draws its damped
    Campbell diagram, by default only over the tabulated speeds, and each reported critical speed is
    where a whirling mode's damped frequency meets the 1× line, checked by solving the drive at it."""
    setup = resolve_setup(str(EXAMPLES / "gear-pair-fluid-film.toml"), bending=6, torsion=4)
    summary = write_report(setup, tmp_path, count=6, shapes=0)
    assert summary.campbell_range_rpm == pytest.approx((0.0, 9000.0), rel=1e-12)
    page = summary.path.read_text(encoding="utf-8")
    assert "Campbell diagram" in page and "Not drawn" not in page
    assert summary.critical_speeds_rpm
    rpm_per_unit = 60 / (2 * math.pi) / setup.scales.time
    for rpm in summary.critical_speeds_rpm:
        m = setup.drive().modes(6, rpm / rpm_per_unit)
        gap = np.abs(np.asarray(m.frequencies_hz) - rpm / 60)
        k = int(np.argmin(gap))
        assert gap[k] < 1e-9 * rpm / 60  # solved, not interpolated
        assert m.whirl[k] in ("forward", "backward")  # a whirling mode (backward ones with a forward part count)
