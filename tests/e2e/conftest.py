"""Fixtures of the end-to-end tests: a real ``sketch2cloth serve`` (the shipped model, a
temporary store, the built web app) and headless Debian Chromium driven by Python Playwright.

Outside ``make test`` a missing piece (the built app, Chromium) skips these tests
with the reason; with ``SKETCH2CLOTH_REQUIRE_BROWSER=1`` (the Makefile's ``test`` sets it) it
fails them instead, so CI cannot pass without running them.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from app_driver import REPO
from playwright.sync_api import sync_playwright

WEB_ROOT = REPO / "frontend" / "dist" / "browser"
CHROMIUM = os.environ.get("SKETCH2CLOTH_CHROMIUM", "/usr/bin/chromium")
REQUIRED = os.environ.get("SKETCH2CLOTH_REQUIRE_BROWSER") == "1"
SERVER_START_S = 120

# Debian Chromium as root, headless, WebGL through SwiftShader, and no traffic to outside hosts
# (docs/measured-facts.md); Playwright adds --headless and --no-sandbox itself.
CHROMIUM_ARGS = [
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE localhost , EXCLUDE 127.0.0.1",
]
VIEWPORT = {"width": 1280, "height": 800}


def missing(reason: str) -> None:
    """Skip for `reason`, or fail when the web app's tests are required to run."""
    if REQUIRED:
        pytest.fail(f"{reason} (SKETCH2CLOTH_REQUIRE_BROWSER=1: the web app's tests must run)")
    pytest.skip(reason)


def _first_line(stream, timeout: float) -> str | None:
    """The first line of `stream`, or None if none arrives within `timeout` seconds."""
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.append(stream.readline()), daemon=True)
    reader.start()
    reader.join(timeout)
    return lines[0] if lines else None


@pytest.fixture(scope="session")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """The base URL of a real server with the shipped model and the built web app."""
    if not (WEB_ROOT / "index.html").is_file():
        missing(f"the web app is not built ({WEB_ROOT} has no index.html): run `make frontend`")
    command = shutil.which("sketch2cloth", path=str(Path(sys.executable).parent))
    if command is None:
        missing("the sketch2cloth command is not installed beside this Python: run `make venv`")
    store = tmp_path_factory.mktemp("store")
    log_path = store.parent / "server.log"
    with open(log_path, "w") as log:
        process = subprocess.Popen(
            [command, "serve", "--host", "127.0.0.1", "--port", "0", "--store", str(store)],
            stdout=subprocess.PIPE, stderr=log, text=True,
            env={**os.environ, "SKETCH2CLOTH_WEB_ROOT": str(WEB_ROOT)},
        )
    try:
        line = _first_line(process.stdout, SERVER_START_S) or ""
        match = re.match(r"serving on (http://\S+)", line)
        if match is None:
            pytest.fail(f"the server did not start (first line {line!r}); its log:\n"
                        f"{log_path.read_text()}")
        yield match.group(1)
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
        process.stdout.close()


@pytest.fixture(scope="session")
def browser():
    """Headless Debian Chromium (never a browser that Playwright would download)."""
    if not Path(CHROMIUM).is_file():
        missing(f"no Chromium at {CHROMIUM}: apt-get install -y chromium")
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo):
    """Keeps each phase's report on the test item, for `page` to see whether the test failed."""
    report = yield
    setattr(item, f"report_{report.when}", report)
    return report


@pytest.fixture
def console_errors() -> list[str]:
    """Errors the page logs; a test that provokes some checks and clears them."""
    return []


@pytest.fixture
def page(browser, server: str, console_errors: list[str], request: pytest.FixtureRequest,
         tmp_path: Path):
    """A fresh page of the app, loaded; any error left in its console fails the test, and a
    failed test leaves a screenshot of the page (failure.png) in its tmp_path."""
    context = browser.new_context(viewport=VIEWPORT, accept_downloads=True)
    page = context.new_page()
    page.on("pageerror", lambda error: console_errors.append(str(error)))
    page.on("console", lambda m: console_errors.append(m.text) if m.type == "error" else None)
    page.goto(server)
    page.get_by_role("button", name="Brush").wait_for()
    yield page
    report = getattr(request.node, "report_call", None)
    if report is not None and report.failed:
        page.screenshot(path=tmp_path / "failure.png")
        print(f"screenshot of the failed page: {tmp_path / 'failure.png'}")
    context.close()
    assert not console_errors, f"errors in the browser console: {console_errors}"
