"""The reports as a reader sees them: rendered by headless Chromium, every image loads and nothing reaches past
the page's width (a 1280 px wide window, a laptop's)."""

from __future__ import annotations

import html
import json
import re
import subprocess
from pathlib import Path

import pytest

from parr_codegen.inputs.calibration import DEFAULT_CALIBRATION
from tests.conftest import cli

PROBE = Path(__file__).with_name("probe.js")
WINDOW = "1280,900"


def render(report: Path, chromium: str) -> dict:
    """Load report/index.html with the probe appended; return what the probe saw."""
    page = report / "probe.html"
    page.write_text((report / "index.html").read_text(encoding="utf-8").replace(
        "</body>", f"<script>{PROBE.read_text(encoding='utf-8')}</script></body>"), encoding="utf-8")
    r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", f"--window-size={WINDOW}",
                        "--virtual-time-budget=15000", "--dump-dom", page.as_uri()],
                       capture_output=True, text=True, timeout=120, check=False)
    found = re.search(r'<pre id="probe">(\{.*?\})</pre>', r.stdout, re.S)
    assert found, f"the probe did not run: exit {r.returncode}, {r.stderr[-2000:]}"
    return json.loads(html.unescape(found.group(1)))


@pytest.fixture(scope="module")
def reports(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("reports")
    runs = {}
    for name, protocol, extra in (("paper", "paper", ()), ("actuator", "bidirectional", ("--repeats", "2"))):
        csv = folder / f"{name}.csv"
        assert cli("simulate", "--protocol", protocol, "--seed", "3", *extra, "-o", csv).exit_code == 0
        runs[name] = csv
    out = {}
    shipped = folder / "shipped.toml"
    assert cli("calibrate", runs["paper"], "-o", shipped).exit_code == 0
    for name, model, against in (("paper", "paper", str(DEFAULT_CALIBRATION)),
                                 ("actuator", "actuator", str(shipped))):
        rep = folder / f"report-{name}"
        r = cli("calibrate", runs[name], "--model", model, "-o", folder / f"{name}.toml", "--report", rep,
                "--against", against)
        assert r.exit_code == 0, r.output
        out[name] = rep
    rep = folder / "report-validate"
    assert cli("validate", runs["actuator"], "--calibration", folder / "actuator.toml", "--report", rep).exit_code == 0
    out["validate"] = rep
    return out


@pytest.mark.parametrize("which", ["paper", "actuator", "validate"])
def test_every_image_loads_and_nothing_overflows_the_page(reports: dict[str, Path], which: str, require) -> None:
    seen = render(reports[which], require("chromium")["chromium"])
    assert seen["images"] >= 3 and seen["broken"] == [], seen
    assert seen["wide"] == [] and seen["scroll"] <= seen["width"], seen


def test_the_probe_sees_a_broken_image_and_a_wide_table(tmp_path: Path, require) -> None:
    """The check can fail: a missing PNG and a table wider than the window are both reported."""
    (tmp_path / "index.html").write_text('<!DOCTYPE html><html><body><img src="missing.png">'
                                         '<table style="width: 3000px"><tr><td>x</td></tr></table></body></html>')
    seen = render(tmp_path, require("chromium")["chromium"])
    assert seen["broken"] == ["missing.png"] and any(w.startswith("TABLE") for w in seen["wide"])


def test_the_report_opens_with_the_summary_and_labels_the_paper_tables(reports: dict[str, Path]) -> None:
    text = (reports["actuator"] / "index.html").read_text(encoding="utf-8")
    order = [text.index(marker) for marker in ('id="summary"', 'id="summary-cv"', 'id="summary-bands"',
                                               'id="summary-repeatability"', 'id="summary-verdict"',
                                               "Paper model: error polynomials", 'id="actuators"')]
    assert order == sorted(order)
    assert "actuator l1, extending" in text and "actuator l2, retracting" in text
    assert 'data-significant="True"' in text        # a paper calibration as the shipped one: the model changed
    paper = (reports["paper"] / "index.html").read_text(encoding="utf-8")
    assert 'id="summary-verdict-bands"' not in paper and "no verdict" in paper   # the bundled file has no bands
