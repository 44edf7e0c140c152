"""Faults of the real stack (``live_stack``: Redis, Celery worker, uvicorn) from issue #18: open event
streams against the database pool, broker restarts during a job, a hung or stopped broker at submission,
downloads of a running job, the files a killed attempt leaves."""

from __future__ import annotations

import concurrent.futures as cf
import os
import signal
import time

import h5py
import numpy as np
import pytest

from .scenarios import sod
from .sse import OpenStreams

API = "/api/v1"


def submit(c, sc, **kw):
    r = c.post(f"{API}/jobs", json=dict(kw, scenario=sc))
    assert r.status_code == 201, r.text
    return r.json()


def test_open_event_streams_do_not_hold_database_connections(live_stack):
    """More open streams than the pool has connections (5 + 10 overflow): other requests still answer at once
    (the streams used to keep their login's connection: the 16th request waited 30 s, then failed 500)."""
    tok = live_stack.user_token("streamer")
    with live_stack.client(tok) as c:
        jid = submit(c, sod(t_end=0.02), name="stream-target")["id"]
    live_stack.wait_status(jid, {"succeeded", "failed"}, timeout=60)
    # /events streams stay open; a finished job's stream ends at once, so only the job list streams are held
    paths = [f"{API}/events"] * 20
    with OpenStreams(live_stack.base_url, paths, len(paths), {"Authorization": f"Bearer {tok}"}) as streams:
        streams.ready(60)
        times = []
        with live_stack.client(tok, timeout=10) as c:
            for _ in range(10):
                t0 = time.monotonic()
                r = c.get(f"{API}/jobs", params={"limit": 5})
                times.append(time.monotonic() - t0)
                assert r.status_code == 200, r.text
            r = c.post(f"{API}/jobs", json={"scenario": sod(t_end=0.02), "name": "while-streaming"})
            assert r.status_code == 201, r.text
        assert not streams.errors, streams.errors[:3]
    print(f"\n20 open streams: GET /jobs max {max(times) * 1000:.0f} ms")
    assert max(times) < 2.0, times
    live_stack.wait_status(r.json()["id"], {"succeeded", "failed"}, timeout=60)


def test_three_broker_restarts_during_a_job_leave_it_on_attempt_1(live_stack):
    """SIGKILL redis-server three times while a job runs (its append-only file keeps the queue): the attempt
    keeps running on its worker, loses no snapshot and redoes no work."""
    sc = sod(dx=0.00035, t_end=1.0, interval=0.05)  # about 13 s of stepping on one core
    with live_stack.client(live_stack.admin_token) as c:
        job = submit(c, sc, name="across-broker-restarts")
        t0 = time.monotonic()
        while True:
            j = c.get(f"{API}/jobs/{job['id']}").json()
            if j["status"] == "running" and (j["n_snapshots"] or 0) >= 2:
                break
            assert j["status"] in ("queued", "running") and time.monotonic() - t0 < 120, j
            time.sleep(0.05)
    worker = j["worker"]
    restarts = []
    for _ in range(3):
        live_stack.stack.stop_redis(kill=True)
        time.sleep(0.5)
        live_stack.stack.start_redis()
        with live_stack.client(live_stack.admin_token) as c:
            j = c.get(f"{API}/jobs/{job['id']}").json()
        restarts.append((j["status"], j["attempt"], j["n_snapshots"]))
        time.sleep(1.0)
    assert all(st == "running" for st, _, _ in restarts), f"the job did not run through the restarts: {restarts}"
    j = live_stack.wait_status(job["id"], {"succeeded", "failed"}, timeout=180)
    print(f"\nbroker restarts at (status, attempt, snapshots) {restarts}; wall {j['wall_seconds']:.1f} s")
    assert j["status"] == "succeeded", j
    assert j["attempt"] == 1 and not j["attempts"], j["attempts"]
    assert j["worker"] == worker and j["resumed_from"] is None
    assert j["result_path"] == f"{job['id']}/attempt-1.h5"
    assert not (live_stack.results_dir / job["id"] / "attempt-2.h5").exists()
    n_expected = round(1.0 / 0.05) + 1
    with h5py.File(live_stack.results_dir / j["result_path"], "r") as h:
        t = h["snapshots/time"][:]
        steps = h["snapshots/step"][:]
    assert len(t) == n_expected == j["n_snapshots"], (len(t), j["n_snapshots"])
    assert np.all(np.diff(steps) > 0) and steps[0] == 0  # one pass, never restarted from a snapshot
    # the worker still consumes after the restarts
    with live_stack.client(live_stack.admin_token) as c:
        after = submit(c, sod(t_end=0.02), name="after-broker-restarts")
    assert live_stack.wait_status(after["id"], {"succeeded", "failed"}, timeout=60)["status"] == "succeeded"


def test_hung_broker_submission_is_503_within_5_s(live_stack):
    """redis-server stopped (SIGSTOP: connections accepted, nothing answered): each submission is recorded as
    failed and answered 503 within 5 s, and it holds no database connection meanwhile (16 at once, more than
    the pool, while GET /jobs keeps answering)."""
    tok = live_stack.user_token("hung")
    pid = live_stack.stack.redis.pid
    os.kill(pid, signal.SIGSTOP)
    try:
        def one(i):
            with live_stack.client(tok, timeout=60) as c:
                t0 = time.monotonic()
                r = c.post(f"{API}/jobs", json={"scenario": sod(t_end=0.02), "name": f"hung-{i}"})
                return r, time.monotonic() - t0

        with cf.ThreadPoolExecutor(17) as ex:
            futs = [ex.submit(one, i) for i in range(16)]
            time.sleep(0.5)
            with live_stack.client(tok, timeout=10) as c:
                t0 = time.monotonic()
                lst = c.get(f"{API}/jobs", params={"owner": "hung"})
                t_list = time.monotonic() - t0
            res = [f.result() for f in futs]
    finally:
        os.kill(pid, signal.SIGCONT)
    took = [t for _, t in res]
    print(f"\nhung broker: 16 submissions answered in {min(took):.2f}-{max(took):.2f} s; GET /jobs {t_list:.2f} s")
    assert [r.status_code for r, _ in res] == [503] * 16, [r.text[:100] for r, _ in res]
    assert max(took) < 5.0, took
    assert lst.status_code == 200 and t_list < 2.0, t_list
    with live_stack.client(tok) as c:
        items = c.get(f"{API}/jobs", params={"owner": "hung", "limit": 50}).json()["items"]
    assert len(items) == 16 and all(j["status"] == "failed" and "broker" in j["error"] for j in items)
    # a message that reached the stopped server's socket buffer is dropped by the claim (the job is failed)
    time.sleep(2.0)
    with live_stack.client(tok) as c:
        items = c.get(f"{API}/jobs", params={"owner": "hung", "limit": 50}).json()["items"]
        assert all(j["status"] == "failed" and j["started_at"] is None for j in items)
        ok = submit(c, sod(t_end=0.02), name="after-hung")
    assert live_stack.wait_status(ok["id"], {"succeeded", "failed"}, timeout=60)["status"] == "succeeded"


def test_broker_down_submission_is_503_and_recorded_failed(live_stack):
    """The real Redis of the stack SIGKILLed (not a mocked sender): 503 at once, the row failed, not queued."""
    tok = live_stack.user_token("nobroker")
    live_stack.stack.stop_redis(kill=True)
    try:
        with live_stack.client(tok) as c:
            t0 = time.monotonic()
            r = c.post(f"{API}/jobs", json={"scenario": sod(t_end=0.02), "name": "no-broker"})
            took = time.monotonic() - t0
            assert r.status_code == 503 and "broker unavailable" in r.text, r.text
            assert took < 5.0, took
            items = c.get(f"{API}/jobs", params={"owner": "nobroker"}).json()["items"]
            assert [j["status"] for j in items] == ["failed"] and "could not queue" in items[0]["error"]
    finally:
        live_stack.stack.start_redis()
    with live_stack.client(tok) as c:
        ok = submit(c, sod(t_end=0.02), name="broker-back")
    assert live_stack.wait_status(ok["id"], {"succeeded", "failed"}, timeout=60)["status"] == "succeeded"


def test_download_of_a_running_job_is_a_complete_file(live_stack, tmp_path):
    """While the job runs, every download of result.h5 is a complete file of the snapshots committed so far:
    it opens with a plain h5py.File, every dataset agrees with snapshots/time, and it grows between downloads.

    The run (1,125 particles, 4,361 steps, 51 snapshots) steps for 8.1 s on one loaded core of this machine
    (`sphlab run`, 2026-12-16), so that a machine several times faster still gives three downloads while
    it runs."""
    sc = sod(dx=0.001, t_end=1.0, interval=0.02)
    with live_stack.client(live_stack.admin_token) as c:
        job = submit(c, sc, name="download-while-running")
        live_stack.wait_status(job["id"], "running", timeout=120)
        counts = []
        t0 = time.monotonic()
        while len(counts) < 6 and time.monotonic() - t0 < 120:
            j = c.get(f"{API}/jobs/{job['id']}").json()
            if j["status"] != "running":
                break
            r = c.get(f"{API}/jobs/{job['id']}/result.h5")
            if r.status_code == 404:  # not created yet
                time.sleep(0.1)
                continue
            assert r.status_code == 200, r.text
            assert r.headers["cache-control"] == "no-store"
            f = tmp_path / f"d{len(counts)}.h5"
            f.write_bytes(r.content)
            assert int(r.headers["content-length"]) == len(r.content)
            with h5py.File(f, "r") as h:
                n = h["snapshots/time"].shape[0]
                for k, d in h["snapshots"].items():
                    assert d.shape[0] == n, k
                assert len({d.shape[0] for d in h["series"].values()}) == 1  # every series cut to series/time
                times = h["snapshots/time"][:]
            assert int(r.headers["x-sphlab-snapshots"]) == n
            counts.append((n, times))
            time.sleep(0.2)
    assert len(counts) >= 3, f"the job ended before 3 downloads: {[n for n, _ in counts]}"
    ns = [n for n, _ in counts]
    assert ns == sorted(ns) and ns[-1] > ns[0], ns
    final = live_stack.wait_status(job["id"], {"succeeded", "failed"}, timeout=180)
    assert final["status"] == "succeeded"
    with live_stack.client(live_stack.admin_token) as c:
        r = c.get(f"{API}/jobs/{job['id']}/result.h5")
    (tmp_path / "final.h5").write_bytes(r.content)
    with h5py.File(tmp_path / "final.h5", "r") as h:
        t_final = h["snapshots/time"][:]
        assert len(t_final) == final["n_snapshots"]
    for n, times in counts:  # each partial file is a prefix of the finished run
        np.testing.assert_array_equal(times, t_final[:n])
