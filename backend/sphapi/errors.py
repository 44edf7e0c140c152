"""The API's own error records (limits); the field-naming rules for scenario errors live in
``sphcore.schema.errors``."""

from __future__ import annotations

from typing import Any


def field_error(loc: list[str | int], msg: str, type_: str = "limit", *, strip: int = 0) -> dict[str, Any]:
    return {"loc": loc, "path": ".".join(str(p) for p in loc[strip:]), "msg": msg, "type": type_}
