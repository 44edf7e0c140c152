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


def _stages(text: str) -> dict[str, list[str]]:
    """Dockerfile stages by name (``FROM image AS name``), each its instruction lines."""
    stages: dict[str, list[str]] = {}
    cur = None
    for line in text.replace("\\\n", " ").splitlines():
        m = re.match(r"FROM\s+(\S+)(?:\s+AS\s+(\S+))?", line, re.I)
        if m:
            cur = m.group(2) or m.group(1)
            stages[cur] = [line]
        elif cur and line.strip() and not line.startswith("#"):
            stages[cur].append(line)
    return stages


def test_dockerfile_copies_existing_files():
    text = (REPO / "Dockerfile").read_text()
    assert text.startswith("# ") and "FROM python:3.11" in text
    stages = _stages(text)
    for lines in stages.values():
        for line in lines:
            if line.startswith("COPY "):
                parts = shlex.split(line)[1:-1]
                if parts and parts[0].startswith("--from="):
                    assert parts[0].split("=", 1)[1] in stages, line  # copied from an earlier stage
                    continue
                for src in parts:
                    assert (REPO / src).exists(), f"Dockerfile copies missing {src}"
    cmd = re.search(r'CMD \[(.*)\]', text).group(1)
    assert "sphapi.main:app" in cmd


def test_image_builds_the_front_end_and_installs_only_the_runtime():
    stages = _stages((REPO / "Dockerfile").read_text())
    node = [n for n, lines in stages.items() if lines[0].split()[1].startswith("node:")]
    assert len(node) == 1, stages.keys()
    build = "\n".join(stages[node[0]])
    assert "npm ci" in build and "npm run build" in build
    runtime = list(stages)[-1]
    rt = "\n".join(stages[runtime])
    assert stages[runtime][0].split()[1].startswith("python:3.11")
    assert f"COPY --from={node[0]} /src/frontend/dist ./frontend/dist" in rt
    assert "pip install -r requirements.lock" in rt and "requirements-dev" not in rt
    assert "COPY frontend " not in rt and "COPY tests" not in rt  # no sources of the front end, no tests
    runtime_pins = {l.split("==")[0].split("[")[0].lower() for l in (REPO / "requirements.lock").read_text().splitlines()
                    if l and not l.startswith("#")}
    for tool in ("pytest", "pytest-timeout", "pytest-xdist", "schemathesis", "playwright", "matplotlib"):
        assert tool not in runtime_pins, f"{tool} is a test tool, not a runtime dependency"
    dev = (REPO / "requirements-dev.lock").read_text().splitlines()
    assert "-r requirements.lock" in dev
    assert {"pytest", "schemathesis", "playwright"} <= {l.split("==")[0] for l in dev}
    assert all(re.fullmatch(r"[A-Za-z0-9_.\-\[\]]+==[0-9][^ ]*", l) for l in dev if l and not l.startswith(("#", "-r")))
    # make venv (and so make test, from a clean clone) installs the test tools
    mk = (REPO / "Makefile").read_text()
    assert "pip install -q -r requirements-dev.lock" in mk
    assert re.search(r"^\$\(BIN\)/activate: .*requirements-dev\.lock", mk, re.M)
    assert re.search(r"^test: venv", mk, re.M)
    # the runtime needs nothing from the dev file: the API and the worker import without the test tools
    import importlib.util

    for mod in ("sphapi.main", "sphworker.celery_app", "sphcore.runner"):
        assert importlib.util.find_spec(mod)
