"""The HTML report in a real browser: headless Chromium opens ``index.html``, every figure
loads (at least 1000 px wide), every in-page link finds its target, every file link names a
file of the report, and the scorecard is on the first screen (in the DOM and on a
screenshot).

Skipped (with the reason) when no Chromium or Chrome is installed; on Debian/Ubuntu
``apt-get install chromium`` provides one.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from html import unescape
from pathlib import Path

import pytest

from dualarc.report import figures as F
from dualarc.report.render import write_report
from dualarc.studies.feasibility import StudyConfig
from dualarc.studies.study import run_nominal

BROWSER = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome",
                                          "google-chrome-stable") if shutil.which(n)), None)
pytestmark = [
    pytest.mark.skipif(BROWSER is None, reason="no Chromium or Chrome installed (e.g. "
                                               "apt-get install chromium)"),
    pytest.mark.skipif(not F.matplotlib_available(), reason="matplotlib is not installed: "
                                                           "the report has no figures"),
]

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--disable-extensions", "--virtual-time-budget=20000", "--hide-scrollbars")
#: The first screen: a laptop window.
WINDOW = (1280, 900)
#: The scorecard's verdict cells (render.py's CSS): "not reproduced" and "reproduced".
VERDICT_RGB = {"not": (0xFD, 0xEC, 0xEA), "reproduced": (0xEA, 0xF6, 0xEC)}

#: Appended to a copy of index.html: after the page (and its images) loaded, record what the
#: browser sees in a <pre> that --dump-dom prints.
CHECK = """
<script>
window.addEventListener("load", () => {
  const imgs = Array.from(document.images);
  const ids = new Set(Array.from(document.querySelectorAll("[id]"), (e) => e.id));
  const links = Array.from(document.querySelectorAll("a[href]"), (a) => a.getAttribute("href"));
  const out = {
    title: document.title,
    images: imgs.length,
    broken: imgs.filter((i) => !(i.complete && i.naturalWidth > 0)).map((i) => i.alt),
    narrow: imgs.filter((i) => i.naturalWidth < 1000).map((i) => i.alt),
    anchors_missing: links.filter((h) => h.startsWith("#") && !ids.has(h.slice(1))),
    files: links.filter((h) => !h.startsWith("#")),
    tables: document.querySelectorAll("table").length,
    statement: !!document.querySelector("section.statement"),
    scorecard_top: (() => {
      const e = document.getElementById("tbl-scorecard");
      return e ? e.getBoundingClientRect().top + window.scrollY : null;
    })(),
    scorecard_rows: document.querySelectorAll("#tbl-scorecard tbody tr").length,
    scorecard_links: Array.from(document.querySelectorAll("#tbl-scorecard a[href]"),
                                (a) => a.getAttribute("href")),
    first_section: (() => {
      const s = document.querySelector("main section, main h2");
      return s ? (s.id || s.querySelector("h2")?.id || "") : "";
    })(),
    page_width: document.documentElement.scrollWidth,
    viewport: window.innerWidth,
  };
  const pre = document.createElement("pre");
  pre.id = "dualarc-check";
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>
"""


@pytest.fixture(scope="module")
def report(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("browser") / "report"
    run = run_nominal(StudyConfig(runs=1, scenarios=("phase1",), duration=2.0))
    return write_report(run, out)


def _browser_view(index: Path, tmp_path: Path) -> dict:
    page = index.with_name("check-in-browser.html")
    page.write_text(index.read_text().replace("</body>", CHECK + "</body>"))
    try:
        proc = subprocess.run([BROWSER, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
                               f"--window-size={WINDOW[0]},{WINDOW[1]}", "--dump-dom",
                               page.as_uri()], capture_output=True, text=True, timeout=120)
    finally:
        page.unlink()
    assert proc.returncode == 0, proc.stderr[-2000:]
    m = re.search(r'<pre id="dualarc-check">(.*?)</pre>', proc.stdout, re.S)
    assert m, "the page did not finish loading in the browser: " + proc.stderr[-2000:]
    return json.loads(unescape(m.group(1)))


def test_report_renders_in_a_real_browser(report, tmp_path):
    view = _browser_view(report, tmp_path)
    assert view["title"].startswith("Feasibility study")
    assert view["statement"] and view["tables"] > 10
    assert view["images"] >= 5
    assert view["broken"] == [], view["broken"]  # every figure decoded and loaded
    assert view["narrow"] == [], view["narrow"]  # every figure at least 1000 px wide
    assert view["anchors_missing"] == [], view["anchors_missing"]
    root = report.parent
    missing = [h for h in view["files"] if not (root / h).is_file()]
    assert view["files"] and missing == []  # every file link resolves
    # the page itself fits the window: wide tables scroll inside their own box
    assert view["page_width"] <= view["viewport"] + 1
    # the scorecard: the first framed section, its table on the first screen, every table
    # name a link to a table of the page
    assert view["first_section"] == "scorecard-box", view["first_section"]
    assert view["scorecard_top"] is not None and view["scorecard_top"] < WINDOW[1]
    assert view["scorecard_rows"] >= 6
    assert len(view["scorecard_links"]) == view["scorecard_rows"]
    assert not set(view["scorecard_links"]) & set(view["anchors_missing"])


def test_scorecard_on_the_first_screen(report, tmp_path):
    """A screenshot of the first screen (1280 x 900) shows the scorecard: its verdict cells'
    colours, red for "not reproduced" and green for "reproduced" (Tables 4.3/4.4)."""
    shot = tmp_path / "top.png"
    proc = subprocess.run([BROWSER, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
                           f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--screenshot={shot}",
                           report.as_uri()], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and shot.exists(), proc.stderr[-2000:]
    from PIL import Image

    with Image.open(shot) as im:
        rgb = im.convert("RGB")
        assert rgb.size == WINDOW
        counts = {c: n for n, c in rgb.getcolors(maxcolors=1 << 22)}
    for name, colour in VERDICT_RGB.items():
        assert counts.get(colour, 0) > 500, (name, colour, counts.get(colour, 0))


def test_report_screenshot_is_not_blank(report, tmp_path):
    shot = tmp_path / "shot.png"
    proc = subprocess.run([BROWSER, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
                           "--window-size=1280,2000", f"--screenshot={shot}", report.as_uri()],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and shot.exists(), proc.stderr[-2000:]
    from PIL import Image

    with Image.open(shot) as im:
        colours = im.convert("RGB").getcolors(maxcolors=1 << 20)
    assert colours is None or len(colours) > 50  # text, tables, the red finding box
