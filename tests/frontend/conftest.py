"""Browser-test fixtures: Debian chromium driven by Playwright, against the real ``live_service``.

The front end is served by the API from ``frontend/dist`` (built here if it is missing).
Screenshots go to ``test-artifacts/`` at the repository root (gitignored).
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from .helpers import ARGS, ARTIFACTS, CHROMIUM, FRONTEND, MINI_IMPACT_3D, Page, submit_via_api


@pytest.fixture(scope="session")
def frontend_dist() -> Path:
    dist = FRONTEND / "dist"
    if not (dist / "index.html").is_file():
        if shutil.which("npm") is None:
            pytest.skip("frontend/dist is not built and npm is not available (run `make frontend`)")
        if not (FRONTEND / "node_modules").is_dir():
            subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=FRONTEND, check=True)
        subprocess.run(["npm", "run", "build"], cwd=FRONTEND, check=True)
    return dist


@pytest.fixture(scope="session")
def chromium():
    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} is missing (run `make browser`)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield browser
        browser.close()


@pytest.fixture(scope="session")
def artifacts() -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS


@pytest.fixture
def page(chromium, live_service, frontend_dist, artifacts):
    ctx = chromium.new_context(viewport={"width": 1400, "height": 900}, accept_downloads=True)
    pg = ctx.new_page()
    pg.set_default_timeout(30_000)
    p = Page(pg, live_service.base_url, artifacts)
    yield p
    ctx.close()
    assert not [e for e in p.errors if "pageerror" in e], p.errors


@pytest.fixture(scope="session")
def mini_3d_job(live_service):
    """A finished small 3D fracture run (submitted once per session)."""
    j = submit_via_api(live_service, MINI_IMPACT_3D, tags=["browser-test", "3d"])
    j = live_service.wait_status(j["id"], {"succeeded", "failed"}, timeout=600)
    assert j["status"] == "succeeded", j.get("error")
    return j


