"""Fixtures of the browser tests: headless Chromium (``diffdrive_gym.render.browser``) and
the live site written once per session.

Without chromium, chromedriver or selenium the browser tests are skipped with the reason,
unless ``DIFFDRIVE_GYM_BROWSER_TESTS=required`` (``.ci/run`` sets it) or ``CI`` is set:
then they fail, so CI cannot pass without running them.
"""

from __future__ import annotations

import os

import pytest

from diffdrive_gym.render import browser as browser_module

REQUIRED = os.environ.get("DIFFDRIVE_GYM_BROWSER_TESTS") == "required" or bool(
    os.environ.get("CI"))


def need_browser() -> None:
    """Fail (CI) or skip loudly (elsewhere) when the browser cannot be driven."""
    reason = browser_module.missing()
    if reason is None:
        return
    message = f"browser tests need headless Chromium: {reason}"
    if REQUIRED:
        pytest.fail(message + " (required here: DIFFDRIVE_GYM_BROWSER_TESTS / CI)")
    pytest.skip(message + "; .ci/run installs it (apt-get install chromium chromium-driver)")


@pytest.fixture(scope="session")
def browser():
    """One headless Chromium for the session."""
    need_browser()
    with browser_module.chromium() as driver:
        yield driver


@pytest.fixture(scope="session")
def site(tmp_path_factory):
    """The live page, written once: its directory."""
    from diffdrive_zoo.web import write_site

    out = tmp_path_factory.mktemp("site")
    write_site(out)
    return out


def open_page(driver, path) -> None:
    """Navigate to ``path`` (a file) after draining the logs, so they hold this page's."""
    driver.get("about:blank")
    browser_module.console_errors(driver)
    browser_module.network_requests(driver)
    driver.get(path.resolve().as_uri())
    driver.execute_script("return document.readyState")
