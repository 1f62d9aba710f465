"""Headless Chromium for the page's tests, measurements and screenshots (selenium).

:func:`chromium` starts Debian's ``chromium`` through ``chromium-driver`` with flags that
keep it offline and quiet (no first-run, sync, component updates or background
networking; a new empty profile), with the browser console and the DevTools network
events logged. :func:`network_requests` lists every URL the page requested (DevTools
``Network.requestWillBeSent``), :func:`console_errors` the console's errors.
Needs the ``web`` extra (selenium) and ``apt-get install chromium chromium-driver``;
:func:`missing` says what is not there.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import tempfile
from collections.abc import Iterator
from typing import Any

CHROMIUM_FLAGS: tuple[str, ...] = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
)
"""Flags that work on this kind of machine (no display, no GPU, no network)."""
BROWSERS: tuple[str, ...] = ("chromium", "chromium-browser", "google-chrome")
DRIVERS: tuple[str, ...] = ("chromedriver", "chromium-driver")


def _which(names: tuple[str, ...]) -> str | None:
    return next((path for path in map(shutil.which, names) if path), None)


def missing() -> str | None:
    """What is missing to drive the browser (a sentence), or None if nothing is."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install -e '.[web]')"
    if _which(BROWSERS) is None:
        return "no chromium on PATH (apt-get install chromium chromium-driver)"
    if _which(DRIVERS) is None:
        return "no chromedriver on PATH (apt-get install chromium-driver)"
    return None


@contextlib.contextmanager
def chromium(width: int = 1200, height: int = 900) -> Iterator[Any]:
    """A headless Chromium WebDriver with a fresh profile, closed (and its profile
    deleted) on exit; ValueError saying what is missing if it cannot start."""
    reason = missing()
    if reason is not None:
        raise ValueError(f"cannot start headless Chromium: {reason}")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    profile = tempfile.mkdtemp(prefix="diffdrive-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = _which(BROWSERS)
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={profile}")
    options.add_argument(f"--window-size={width},{height}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(_which(DRIVERS)), options=options)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def console_errors(driver: Any) -> list[str]:
    """The console's messages at level SEVERE (errors) since the last call."""
    return [entry["message"] for entry in driver.get_log("browser")
            if entry.get("level") == "SEVERE"]


def network_requests(driver: Any) -> list[str]:
    """Every URL requested since the last call (DevTools Network.requestWillBeSent)."""
    urls = []
    for entry in driver.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message.get("method") == "Network.requestWillBeSent":
            urls.append(message["params"]["request"]["url"])
    return urls
