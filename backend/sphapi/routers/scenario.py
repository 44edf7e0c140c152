"""Scenario helpers for the submit form: schema, materials, examples, validation."""

from __future__ import annotations

import json
import logging
from typing import Any

from fastapi import APIRouter, Body

from sphcore.schema import LIBRARY, Scenario

from ..deps import CurrentUser, SettingsDep
from ..schemas import Example, ValidationOut
from ..services import validate_raw

log = logging.getLogger(__name__)
router = APIRouter(prefix="/scenario", tags=["scenario"])


@router.get("/schema", summary="JSON schema of a scenario")
def scenario_schema(user: CurrentUser) -> dict[str, Any]:
    return Scenario.model_json_schema()


@router.get("/materials", summary="The material library (presets)")
def materials(user: CurrentUser) -> dict[str, Any]:
    return LIBRARY


@router.get("/examples", response_model=list[Example], summary="Every examples/*.json scenario")
def examples(user: CurrentUser, settings: SettingsDep):
    out = []
    for p in sorted(settings.examples_dir.glob("*.json")):
        try:
            sc = json.loads(p.read_text())
        except (OSError, ValueError) as exc:
            log.warning("example %s unreadable: %s", p.name, exc)
            continue
        if not isinstance(sc, dict):
            continue
        title = sc.get("title") or sc.get("name") or p.stem
        desc = sc.get("description", "")
        out.append({"name": p.stem, "title": str(title), "description": str(desc), "scenario": sc})
    return out


@router.post("/validate", response_model=ValidationOut,
             summary="Validate a scenario: errors naming fields, plan, estimate and limit checks (always 200)")
def validate(user: CurrentUser, settings: SettingsDep, scenario: Any = Body(..., description="a scenario (JSON object)")):
    return validate_raw(scenario, settings)
