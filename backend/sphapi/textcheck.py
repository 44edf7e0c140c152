"""Text the job store cannot hold: PostgreSQL text and JSON values refuse NUL (``\\x00``) characters.

Request fields are checked here and refused with 422 naming the field, instead of failing in the
database driver (a 500 on PostgreSQL, silently stored on SQLite).
"""

from __future__ import annotations

from typing import Any

from fastapi import HTTPException

NUL = "\x00"
MSG = "must not contain a NUL character (\\x00)"


def no_nul(v: str | None) -> str | None:
    """pydantic ``AfterValidator`` for string fields."""
    if v is not None and NUL in v:
        raise ValueError(MSG)
    return v


def nul_locs(obj: Any, loc: list) -> list[list]:
    """Locations of every string (value or key) under ``obj`` that contains NUL."""
    out: list[list] = []
    if isinstance(obj, str):
        if NUL in obj:
            out.append(loc)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            if isinstance(k, str) and NUL in k:
                out.append(loc + [k])
            out.extend(nul_locs(v, loc + [k]))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            out.extend(nul_locs(v, loc + [i]))
    return out


def reject_nul_body(obj: Any, prefix: list, *, strip: int) -> None:
    """422 naming every body field whose text contains NUL (``path`` relative to ``prefix[:strip]``)."""
    locs = nul_locs(obj, list(prefix))
    if locs:
        raise HTTPException(422, [{"loc": l, "path": ".".join(str(p) for p in l[strip:]), "msg": f"{l[-1]}: {MSG}",
                                   "type": "string_nul"} for l in locs[:20]])


def reject_nul_query(**params: Any) -> None:
    """422 naming every query parameter whose value (or one of its values) contains NUL."""
    errs = []
    for name, v in params.items():
        vals = v if isinstance(v, (list, tuple)) else [v]
        if any(isinstance(x, str) and NUL in x for x in vals):
            errs.append({"loc": ["query", name], "path": name, "msg": f"{name}: {MSG}", "type": "string_nul"})
    if errs:
        raise HTTPException(422, errs)
