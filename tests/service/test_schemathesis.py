"""Schemathesis over the OpenAPI schema, in process (ASGI), with the task send monkeypatched
(nothing is queued).  Default checks: no 500s, status codes / content types / response schemas
conform, and ``ignored_auth`` (the bearer token must matter)."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
import schemathesis
from hypothesis import HealthCheck, settings

from .inproc import make_app
from .scenarios import sod

_tmp = Path(tempfile.mkdtemp(prefix="sphlab-st-"))
APP, SENDER, PUB, TOKENS = make_app(_tmp)
# a job to hit with real ids
with APP.state.Session() as _s:
    from sphapi.models import Job
    from sphcore.schema import Scenario

    _sc = Scenario.model_validate(sod())
    _job = Job(owner="alice", name="seed", scenario=_sc.model_dump(mode="json"), plan={"key": "k", "effects": [], "fields": []},
               estimate={"particles": 112, "steps": 14, "wall_seconds": 0.1, "output_bytes": 1000}, max_attempts=3)
    _job.set_tags(["seed"])
    _s.add(_job)
    _s.commit()

schema = schemathesis.openapi.from_asgi("/api/v1/openapi.json", APP)
# SSE streams stay open for live jobs; they are exercised over HTTP in test_live.py
schema = schema.exclude(path_regex=r".*/events$")


@pytest.fixture(scope="module", autouse=True)
def _lifespan():
    from fastapi.testclient import TestClient

    with TestClient(APP):
        yield


@schema.parametrize()
@settings(max_examples=8, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
def test_api_conforms(case):
    # positive_data_acceptance is off: a scenario has cross-field rules (body material must exist,
    # preset names, dims of vectors...) that its JSON schema cannot express, so schema-valid
    # scenarios are legitimately rejected with 422 naming the field.  Every other default check runs.
    # negative_data_rejection is off too: a query string carries only strings, so a "type-violating"
    # query value (a boolean or null for the optional ``tag``) arrives as the valid string "false"/"" and is
    # rightly accepted (seen in CI: GET /jobs?tag=false -> 200).  Bad bodies are covered by test_api.py.
    from schemathesis.checks import negative_data_rejection, positive_data_acceptance

    before = len(SENDER.sent)
    resp = case.call_and_validate(headers={"Authorization": f"Bearer {TOKENS['alice']}"},
                                  excluded_checks=[positive_data_acceptance, negative_data_rejection])
    if case.method == "POST" and case.path == "/api/v1/jobs":
        # a created job is sent exactly once, as attempt 1; a refused one is not sent
        if resp.status_code == 201:
            assert SENDER.sent[before:] == [(resp.json()["id"], 1)]
        else:
            assert SENDER.sent[before:] == []
