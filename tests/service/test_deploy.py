"""No Docker engine here: check that the compose file parses, its commands exist, and the image
builds from files that exist."""

from __future__ import annotations

import importlib
import re
import shlex
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _yaml():
    return pytest.importorskip("yaml")


def test_compose_parses_and_names_real_commands():
    yaml = _yaml()
    doc = yaml.safe_load((REPO / "docker-compose.yml").read_text())
    svc = doc["services"]
    assert {"redis", "postgres", "api", "worker"} <= set(svc)
    for name in ("api", "worker"):
        s = svc[name]
        assert s["build"] == "." and "results:/data/results" in s["volumes"]
        env = s["environment"]
        assert env["SPHLAB_BROKER_URL"].startswith("redis://redis:")
        assert env["SPHLAB_DATABASE_URL"].startswith("postgresql+psycopg://") and "@postgres:" in env["SPHLAB_DATABASE_URL"]
        assert "ports" not in s or name == "api"  # workers scale: no fixed host port
    api_cmd = svc["api"]["command"]
    assert api_cmd[:3] == ["python", "-m", "uvicorn"]
    mod, attr = api_cmd[3].split(":")
    assert importlib.util.find_spec(mod) and attr == "app"
    wcmd = " ".join(svc["worker"]["command"])
    m = re.search(r"celery -A (\S+) worker", wcmd)
    assert m and importlib.util.find_spec(m.group(1))
    from sphworker.celery_app import TASK_NAME, app

    assert TASK_NAME in app.tasks or "sphworker.tasks" in app.conf.include
    assert "-Q sphlab" in wcmd and "-c " in wcmd


def test_dockerfile_copies_existing_files():
    text = (REPO / "Dockerfile").read_text()
    assert text.startswith("# ") and "FROM python:3.11" in text
    for line in text.splitlines():
        if line.startswith("COPY "):
            parts = shlex.split(line)[1:-1]
            for src in parts:
                assert (REPO / src).exists(), f"Dockerfile copies missing {src}"
    cmd = re.search(r'CMD \[(.*)\]', text).group(1)
    assert "sphapi.main:app" in cmd
