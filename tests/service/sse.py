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


class OpenStreams:
    """``n`` concurrent SSE clients (asyncio, one background thread) that stay connected until ``close()``.

    ``ready(timeout)`` waits until every stream got its first event (so each is past the login check);
    ``events[i]`` lists the events stream ``i`` received; ``errors`` any failure (status, disconnect)."""

    def __init__(self, base_url: str, path: str | list[str], n: int, headers: dict | None = None):
        import asyncio
        import threading

        self.paths = path if isinstance(path, list) else [path] * n
        self.n = len(self.paths)
        self.events: list[list[dict]] = [[] for _ in range(self.n)]
        self.errors: list[str] = []
        self._first = threading.Semaphore(0)
        self._loop = asyncio.new_event_loop()
        self._stop = None
        self._base, self._headers = base_url, headers or {}
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        import asyncio

        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self._main())

    async def _main(self):
        import asyncio

        self._stop = asyncio.Event()
        limits = httpx.Limits(max_connections=self.n + 10, max_keepalive_connections=0)
        async with httpx.AsyncClient(base_url=self._base, headers=self._headers, limits=limits,
                                     timeout=httpx.Timeout(30, read=None)) as c:
            tasks = [asyncio.create_task(self._one(c, i)) for i in range(self.n)]
            await self._stop.wait()
            for t in tasks:
                t.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)

    async def _one(self, c, i):
        import asyncio

        first = True
        try:
            async with c.stream("GET", self.paths[i]) as r:
                if r.status_code != 200:
                    self.errors.append(f"stream {i}: HTTP {r.status_code}")
                    self._first.release()
                    return
                cur: dict = {}
                async for line in r.aiter_lines():
                    if line == "":
                        if "event" in cur:
                            self.events[i].append({"event": cur["event"], "data": json.loads(cur.get("data", "null"))})
                            if first:
                                first = False
                                self._first.release()
                        cur = {}
                    elif not line.startswith(":"):
                        k, _, v = line.partition(":")
                        cur[k] = v[1:] if v.startswith(" ") else v
            ended = bool(self.events[i]) and self.events[i][-1]["event"] == "done"
            if not self._stop.is_set() and not ended:
                self.errors.append(f"stream {i}: closed by the server before a done event")
        except asyncio.CancelledError:
            raise
        except Exception as exc:  # noqa: BLE001
            self.errors.append(f"stream {i}: {exc!r}")
        finally:
            if first:
                self._first.release()

    def ready(self, timeout: float = 60.0) -> None:
        t0 = time.monotonic()
        for _ in range(self.n):
            left = timeout - (time.monotonic() - t0)
            if not self._first.acquire(timeout=max(left, 0.01)):
                raise TimeoutError(f"not every SSE stream got its first event in {timeout} s")
        assert not self.errors, self.errors[:5]

    def close(self) -> None:
        if self._stop is not None:
            self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(30)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
