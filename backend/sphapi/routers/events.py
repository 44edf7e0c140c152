"""Live events over SSE: one job (`/jobs/{id}/events`) and the job list (`/events`).

Source: the Redis streams the worker writes (``sphlab.events``); ids are stream ids, monotonic,
and ``Last-Event-ID`` replays what a reconnecting client missed.  If Redis is unreachable the
endpoints fall back to polling the job store once a second.  FastAPI sends a keep-alive comment
every 15 s.  A stream holds no database connection: the login check and every poll use their own short
session (``deps.stream_user``), so open streams never take the pool from other requests.
"""

from __future__ import annotations

import asyncio
import json
import logging
import time
from typing import Annotated, AsyncIterator

from fastapi import APIRouter, Depends, Header, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.sse import EventSourceResponse, ServerSentEvent

from ..deps import StreamUser, stream_job_id
from ..events import GLOBAL_STREAM, STREAM_ID, job_stream, stream_id_key
from ..models import TERMINAL, Job

log = logging.getLogger(__name__)
router = APIRouter(tags=["events"])

BLOCK_MS = 2000


class _Ids:
    """Monotonic SSE ids, also across a switch from Redis to DB polling."""

    def __init__(self, last: str | None):
        self.last = stream_id_key(last) if last else (0, 0)

    def take(self, sid: str | None = None) -> str:
        if sid is not None and stream_id_key(sid) > self.last:
            self.last = stream_id_key(sid)
        else:
            ms = int(time.time() * 1000)
            self.last = (ms, 0) if ms > self.last[0] else (self.last[0], self.last[1] + 1)
        return f"{self.last[0]}-{self.last[1]}"


def _state(request: Request, job_id: str) -> dict | None:
    with request.app.state.Session() as s:
        j = s.get(Job, job_id)
        if j is None:
            return None
        return {"status": j.status, "progress": j.progress, "attempt": j.attempt, "n_snapshots": j.n_snapshots,
                "error": j.error, "cancel_requested": j.cancel_requested}


def _valid_last(last: str | None) -> str | None:
    return last if last and STREAM_ID.match(last) else None


@router.get("/jobs/{job_id}/events", response_class=EventSourceResponse,
            summary="SSE: status, progress, snapshot, done for one job")
async def job_events(request: Request, job_id: Annotated[str, Depends(stream_job_id)],
                     last_event_id: Annotated[str | None, Header(alias="Last-Event-ID", max_length=50)] = None
                     ) -> AsyncIterator[ServerSentEvent]:
    r = request.app.state.aioredis
    last = _valid_last(last_event_id)
    ids = _Ids(last)
    stream = job_stream(job_id)
    cursor = last
    redis_ok = True
    try:
        if cursor is None:
            tail = await r.xrevrange(stream, count=1)
            cursor = tail[0][0].decode() if tail else "0-0"
    except Exception as exc:  # noqa: BLE001
        log.info("SSE for %s: redis unavailable (%s); polling the job store", job_id, exc)
        redis_ok = False
    st = await run_in_threadpool(_state, request, job_id)
    if st is None:
        return
    if last is None:  # a fresh client gets the current state first
        ev_id = ids.take(cursor if redis_ok and cursor != "0-0" else None)
        yield ServerSentEvent(event="status", id=ev_id, data=dict(st, job_id=job_id))
        if st["progress"]:
            yield ServerSentEvent(event="progress", id=ids.take(), data=dict(st["progress"], job_id=job_id))
    if st["status"] in TERMINAL and last is None:
        yield ServerSentEvent(event="done", id=ids.take(), data={"job_id": job_id, "status": st["status"], "error": st["error"]})
        return
    seen = st
    last_poll = time.monotonic()
    while True:
        if await request.is_disconnected():
            return
        if redis_ok:
            try:
                res = await r.xread({stream: cursor}, block=BLOCK_MS, count=200)
            except Exception as exc:  # noqa: BLE001
                log.info("SSE for %s: redis lost (%s); polling", job_id, exc)
                redis_ok = False
                res = []
            for _key, entries in res or []:
                for sid, fields in entries:
                    sid = sid.decode()
                    cursor = sid
                    ev = fields[b"event"].decode()
                    data = json.loads(fields[b"data"])
                    yield ServerSentEvent(event=ev, id=ids.take(sid), data=data)
                    if ev in ("done", "deleted"):
                        return
        else:
            await asyncio.sleep(1.0)
        # DB check: catches terminal states whose events were lost, and drives the fallback
        if not redis_ok or time.monotonic() - last_poll > 5.0:
            last_poll = time.monotonic()
            st = await run_in_threadpool(_state, request, job_id)
            if st is None:
                yield ServerSentEvent(event="done", id=ids.take(), data={"job_id": job_id, "status": "deleted"})
                return
            if not redis_ok:
                if st["status"] != seen["status"]:
                    yield ServerSentEvent(event="status", id=ids.take(), data=dict(st, job_id=job_id))
                if st["progress"] and st["progress"] != seen.get("progress"):
                    yield ServerSentEvent(event="progress", id=ids.take(), data=dict(st["progress"], job_id=job_id))
                if (st["n_snapshots"] or 0) > (seen["n_snapshots"] or 0):
                    yield ServerSentEvent(event="snapshot", id=ids.take(),
                                          data={"job_id": job_id, "index": st["n_snapshots"] - 1, "time": None})
            if st["status"] in TERMINAL:
                if redis_ok:  # drain what the worker wrote just before finishing
                    try:
                        res = await r.xread({stream: cursor}, count=500)
                        for _key, entries in res or []:
                            for sid, fields in entries:
                                ev = fields[b"event"].decode()
                                yield ServerSentEvent(event=ev, id=ids.take(sid.decode()), data=json.loads(fields[b"data"]))
                                if ev in ("done", "deleted"):
                                    return
                    except Exception:  # noqa: BLE001
                        pass
                yield ServerSentEvent(event="done", id=ids.take(), data={"job_id": job_id, "status": st["status"], "error": st["error"]})
                return
            seen = st


def _active(request: Request) -> dict[str, tuple]:
    from sqlalchemy import select

    from ..models import ACTIVE

    with request.app.state.Session() as s:
        rows = s.execute(select(Job.id, Job.status, Job.progress).where(Job.status.in_(ACTIVE))).all()
    return {jid: (st, pr) for jid, st, pr in rows}


@router.get("/events", response_class=EventSourceResponse, summary="SSE: events of every job (for the job list)")
async def all_events(request: Request, user: StreamUser,
                     last_event_id: Annotated[str | None, Header(alias="Last-Event-ID", max_length=50)] = None
                     ) -> AsyncIterator[ServerSentEvent]:
    r = request.app.state.aioredis
    last = _valid_last(last_event_id)
    ids = _Ids(last)
    cursor = last or "$"
    redis_ok = True
    try:
        if cursor == "$":
            tail = await r.xrevrange(GLOBAL_STREAM, count=1)
            cursor = tail[0][0].decode() if tail else "0-0"
    except Exception:  # noqa: BLE001
        redis_ok = False
    yield ServerSentEvent(event="hello", id=ids.take(cursor if redis_ok and cursor != "0-0" else None),
                          data={"source": "redis" if redis_ok else "db"})
    seen = {} if redis_ok else await run_in_threadpool(_active, request)
    while True:
        if await request.is_disconnected():
            return
        if redis_ok:
            try:
                res = await r.xread({GLOBAL_STREAM: cursor}, block=BLOCK_MS, count=200)
            except Exception:  # noqa: BLE001
                redis_ok = False
                seen = await run_in_threadpool(_active, request)
                continue
            for _key, entries in res or []:
                for sid, fields in entries:
                    cursor = sid.decode()
                    yield ServerSentEvent(event=fields[b"event"].decode(), id=ids.take(cursor),
                                          data=json.loads(fields[b"data"]))
        else:
            await asyncio.sleep(1.0)
            now = await run_in_threadpool(_active, request)
            for jid, (st, pr) in now.items():
                if seen.get(jid, (None, None))[0] != st:
                    yield ServerSentEvent(event="status", id=ids.take(), data={"job_id": jid, "status": st})
                if pr and seen.get(jid, (None, None))[1] != pr:
                    yield ServerSentEvent(event="progress", id=ids.take(), data=dict(pr, job_id=jid))
            for jid in set(seen) - set(now):
                yield ServerSentEvent(event="done", id=ids.take(), data={"job_id": jid})
            seen = now
