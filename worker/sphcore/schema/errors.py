"""Errors that name the field: pydantic locations, plus the path a model validator names in its message.

Shared by the API (``sphapi.main``, ``sphapi.services``) and the command line, so both name a field the same way.
"""

from __future__ import annotations

import re
from typing import Any

_PREFIX = re.compile(r"^(?:Value error, )?((?:[A-Za-z_][A-Za-z0-9_]*)(?:\[\d+\]|\.[A-Za-z_][A-Za-z0-9_]*)*): ")
_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def _split(path: str) -> list[str | int]:
    out: list[str | int] = []
    for name, idx in _PART.findall(path):
        out.append(int(idx) if idx else name)
    return out


def refine(err: dict[str, Any], *, strip: int = 0) -> dict[str, Any]:
    """One pydantic error -> {loc, path, msg, type}; ``strip`` leading loc entries are dropped from path."""
    loc = list(err.get("loc", ()))
    msg = str(err.get("msg", ""))
    m = _PREFIX.match(msg)
    if m and err.get("type") == "value_error":
        extra = _split(m.group(1))
        if loc[len(loc) - len(extra):] != extra:  # the scenario's cross-field rules give the path as loc already
            loc = loc + extra  # the validator's path is relative to the model that raised
        msg = msg[len("Value error, "):] if msg.startswith("Value error, ") else msg
    elif msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    path_parts = loc[strip:]
    return {"loc": loc, "path": ".".join(str(p) for p in path_parts), "msg": msg, "type": err.get("type")}


def field_path(data: Any, parts: list[str | int]) -> str:
    """The dotted path of a location as the submitted JSON spells it: segments it does not have are dropped.

    pydantic puts a tagged union's tag into ``loc`` (``materials.gas.eos.ideal_gas.gamma``); the field a
    user edits is ``materials.gas.eos.gamma``.  A string segment that is not a key of the object at that
    point, and is its ``kind`` or is followed by one of its keys, is such a tag and is skipped.
    """
    out: list[str | int] = []
    node = data
    for i, seg in enumerate(parts):
        if isinstance(node, dict) and isinstance(seg, str) and seg not in node:
            nxt = parts[i + 1] if i + 1 < len(parts) else None
            if node.get("kind") == seg or (nxt is not None and nxt in node):
                continue  # a union tag / validator name, not a field of the scenario
        out.append(seg)
        if isinstance(node, dict) and isinstance(seg, str):
            node = node.get(seg)
        elif isinstance(node, list) and isinstance(seg, int) and 0 <= seg < len(node):
            node = node[seg]
        else:
            node = None
    return ".".join(str(p) for p in out)


def cross_field_errors(data: Any, known: list[dict[str, Any]], prefix: list[str | int] = ()) -> list[dict[str, Any]]:
    """The scenario rules between fields that ``data`` breaks among its valid fields, as {loc, path, msg, type},
    less those already in ``known``.

    pydantic checks them (``Scenario._cross_field``) only once every field is valid; this reports them beside
    the field errors.  ``prefix`` is the scenario's place in the request (``["body", "scenario"]``); ``path`` is
    relative to the scenario.
    """
    from .scenario import partial_problems

    seen = {(tuple(e["loc"]), e["msg"]) for e in known}
    out = []
    for loc, msg in partial_problems(data):
        full = [*prefix, *loc]
        if (tuple(full), msg) not in seen:
            seen.add((tuple(full), msg))
            out.append({"loc": full, "path": field_path(data, list(loc)), "msg": msg, "type": "value_error"})
    return out


def scenario_errors(exc, data: Any) -> list[dict[str, Any]]:
    """A scenario's ``ValidationError`` -> [{loc, path, msg, type}], paths as the user wrote them: the field
    errors and every cross-field error among the fields that are valid."""
    errs = [refine(e) for e in exc.errors(include_url=False, include_context=False, include_input=False)]
    for e in errs:
        e["path"] = field_path(data, list(e["loc"]))
    return errs + cross_field_errors(data, errs)


def bare_message(msg: str) -> str:
    """The message without the field path a validator put in front of it (``bodies[1].shape: overlaps`` -> ``overlaps``)."""
    m = _PREFIX.match(msg)
    return msg[m.end():] if m else msg
