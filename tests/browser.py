"""A report page in headless Chromium (selenium), and what a reader would see wrong:
console errors, figures that do not render, tables wider than the window, a summary
below the fold. Used by tests/test_report_browser.py and tests/test_report.py."""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

CHROMEDRIVER = Path("/usr/bin/chromedriver")
"""Debian's chromium-driver (installed by .ci/system-deps.sh)."""
WINDOW = (1366, 768)
"""The window of the checks (a common laptop screen), CSS pixels."""


def chromium_driver():
    """A headless Chromium WebDriver with the browser log on; skips the test when
    selenium, chromium or chromium-driver is missing."""
    webdriver = pytest.importorskip("selenium.webdriver")
    from selenium.webdriver.chrome.service import Service

    if not CHROMEDRIVER.exists() or shutil.which("chromium") is None:
        pytest.skip("chromium and chromium-driver are not installed (.ci/system-deps.sh)")
    opts = webdriver.ChromeOptions()
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                "--disable-gpu", f"--window-size={WINDOW[0]},{WINDOW[1]}"):
        opts.add_argument(arg)
    opts.binary_location = shutil.which("chromium")
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=str(CHROMEDRIVER)),
                              options=opts)
    driver.set_page_load_timeout(60)
    driver.set_script_timeout(30)
    return driver


_LAYOUT = """
const vw = document.documentElement.clientWidth;
const scrolls = el => { for (let p = el.parentElement; p; p = p.parentElement) {
    const s = getComputedStyle(p);
    if ((s.overflowX === 'auto' || s.overflowX === 'scroll')
        && p.getBoundingClientRect().right <= vw + 1) return true; }
  return false; };
const summary = document.getElementById('summary');
return {
  viewport: [vw, window.innerHeight],
  pageWidth: document.documentElement.scrollWidth,
  images: Array.from(document.images).map(i => [i.alt.slice(0, 60), i.complete,
                                                  i.naturalWidth]),
  tables: Array.from(document.querySelectorAll('table')).map(t => [t.id,
      t.getBoundingClientRect().right, scrolls(t)]),
  summaryBottom: summary ? summary.getBoundingClientRect().bottom + window.scrollY : null,
};
"""


@dataclass(frozen=True)
class PageCheck:
    """What the page looked like in the browser."""

    severe: list[str]
    viewport: tuple[int, int]
    page_width: int
    images: list[tuple[str, bool, int]]
    tables: list[tuple[str, float, bool]]
    summary_bottom: float | None

    def problems(self) -> list[str]:
        """Everything a reader would see wrong, one line each ([] for a good page)."""
        vw, vh = self.viewport
        out = [f"console: {m}" for m in self.severe]
        out += [f"figure does not render: {alt!r}" for alt, done, w in self.images
                if not done or w <= 0]
        out += [f"table {tid or '?'} overflows the window ({right:.0f} > {vw} px) "
                "outside a scrolling container" for tid, right, scrolls in self.tables
                if right > vw + 1 and not scrolls]
        if self.page_width > vw + 1:
            out.append(f"the page scrolls sideways ({self.page_width} > {vw} px)")
        if self.summary_bottom is None:
            out.append("no element with id 'summary'")
        elif self.summary_bottom > vh:
            out.append(f"the summary ends below the fold ({self.summary_bottom:.0f} > "
                       f"{vh} px)")
        return out


def check_page(driver, page: Path, screenshot: Path | None = None) -> PageCheck:
    """Open ``page`` (a local file) and measure it; save the top of it to ``screenshot``."""
    driver.get(page.resolve().as_uri())
    driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "Promise.all(Array.from(document.images).map(i => i.decode().catch(() => null)))"
        ".then(() => done(true));")
    m = driver.execute_script(_LAYOUT)
    if screenshot is not None:
        driver.save_screenshot(str(screenshot))
    severe = [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    return PageCheck(severe, tuple(m["viewport"]), m["pageWidth"],
                     [tuple(i) for i in m["images"]], [tuple(t) for t in m["tables"]],
                     m["summaryBottom"])
