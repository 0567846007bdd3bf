"""Headless Chromium for the report test (Debian's chromium + chromium-driver)."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

FLAGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-quic",
    "--window-size=1280,900",
    "--enable-unsafe-swiftshader",
]


def find_chromium() -> tuple[str, str] | None:
    """Paths of chromium and chromedriver, or None."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    driver = shutil.which("chromedriver")
    if browser and driver:
        return browser, driver
    return None


def open_offline(url: str, screenshot: Path, scroll_to: str | None = None):
    """Open url with the network disabled; return (console log entries, number of canvases in #view3d, webgl ok, resource URLs).

    The screenshot is taken after scrolling the element with id ``scroll_to`` (if any) to the top of the window.
    """
    import time

    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    paths = find_chromium()
    assert paths is not None
    opts = webdriver.ChromeOptions()
    opts.binary_location = paths[0]
    for flag in FLAGS + [f"--user-data-dir={tempfile.mkdtemp(prefix='vacfix-chrome-')}"]:
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(paths[1]), options=opts)
    try:
        driver.execute_cdp_cmd("Network.enable", {})
        driver.execute_cdp_cmd(
            "Network.emulateNetworkConditions", {"offline": True, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1}
        )
        driver.get(url)
        deadline = time.time() + 60
        canvases = 0
        while time.time() < deadline:
            canvases = driver.execute_script("return document.querySelectorAll('#view3d canvas').length")
            if canvases:
                break
            time.sleep(0.5)
        time.sleep(2.0)
        webgl = driver.execute_script(
            "var c = document.querySelector('#view3d canvas'); if (!c) return false;"
            "var gd = document.getElementById('view3d'); return !!(gd && gd._fullLayout && gd._fullLayout.scene);"
        )
        requests = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
        if scroll_to:
            driver.execute_script(f"var e = document.getElementById({scroll_to!r}); if (e) e.scrollIntoView();")
            time.sleep(1.0)
        driver.save_screenshot(str(screenshot))
        logs = driver.get_log("browser")
    finally:
        driver.quit()
    return logs, canvases, webgl, requests
