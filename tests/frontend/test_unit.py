"""The front end's unit tests (vitest: snapshot decoding, colour ranges) run through pytest, so
`make test` runs everything."""

from __future__ import annotations

import shutil
import subprocess

import pytest

from .helpers import FRONTEND


def test_vitest_unit_tests_pass():
    if shutil.which("npm") is None:
        pytest.skip("npm is not available")
    if not (FRONTEND / "node_modules").is_dir():
        subprocess.run(["npm", "ci", "--no-audit", "--no-fund"], cwd=FRONTEND, check=True, capture_output=True)
    r = subprocess.run(["npm", "test", "--silent"], cwd=FRONTEND, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]
    assert "passed" in r.stdout


def test_typescript_compiles():
    if shutil.which("npm") is None or not (FRONTEND / "node_modules").is_dir():
        pytest.skip("npm or node_modules missing")
    r = subprocess.run(["npx", "tsc", "--noEmit"], cwd=FRONTEND, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-4000:]
