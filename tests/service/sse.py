"""A small SSE client for tests."""

from __future__ import annotations

import json
import time

import httpx


def read_events(client: httpx.Client, url: str, *, stop=lambda ev: ev["event"] == "done", timeout: float = 60.0,
                headers: dict | None = None) -> list[dict]:
    """Collect events until ``stop(event)`` or the server closes; raises on timeout."""
    out: list[dict] = []
    t0 = time.monotonic()
    with client.stream("GET", url, headers=headers or {}, timeout=httpx.Timeout(timeout, read=timeout)) as r:
        assert r.status_code == 200, r.read()
        assert r.headers["content-type"].startswith("text/event-stream")
        cur: dict = {}
        for line in r.iter_lines():
            if time.monotonic() - t0 > timeout:
                raise TimeoutError(f"SSE {url}: no stop event after {timeout} s; got {[e['event'] for e in out]}")
            if line == "":
                if "event" in cur or "data" in cur:
                    ev = {"event": cur.get("event", "message"), "id": cur.get("id"),
                          "data": json.loads(cur["data"]) if "data" in cur else None}
                    out.append(ev)
                    if stop(ev):
                        return out
                cur = {}
                continue
            if line.startswith(":"):
                continue
            k, _, v = line.partition(":")
            v = v[1:] if v.startswith(" ") else v
            cur[k] = cur[k] + "\n" + v if k == "data" and k in cur else v
    return out
