"""The API's error records; the field-naming rules themselves live in ``sphcore.schema.errors``."""

from __future__ import annotations

from typing import Any

from sphcore.schema.errors import model_path, refine, scenario_errors

__all__ = ["field_error", "model_path", "refine", "scenario_errors"]


def field_error(loc: list[str | int], msg: str, type_: str = "limit", *, strip: int = 0) -> dict[str, Any]:
    return {"loc": loc, "path": ".".join(str(p) for p in loc[strip:]), "msg": msg, "type": type_}
