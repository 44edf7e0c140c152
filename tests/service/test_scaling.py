"""A batch of jobs spreads over two worker processes on one machine (docs/scaling.md, issue #8).

The service scales out by adding Celery workers: every worker consumes the same queue and holds at most
one job at a time (``task_acks_late`` + ``worker_prefetch_multiplier=1``), so a batch submitted at once
is shared by every worker that is idle.  Here a second worker ``w2`` joins the fixture's ``w1``; four tiny
Sod jobs must all succeed and both workers must have run some of them.  The job record's ``worker`` is
``hostname:pid`` of the pool process that ran it; while a job runs, that pid's parent is looked up to
tell which Celery worker it belongs to (pool processes are recycled after 20 tasks, so the mapping is
taken while the job is alive).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import psutil

from .scenarios import sod

API = "/api/v1"


REPO = Path(__file__).resolve().parents[2]


def _warm_plan_cache(live_stack, sc: dict) -> None:
    """Compile the Sod plan into the workers' NUMBA_CACHE_DIR first (a cold compile after a core edit takes
    20-30 s, and both workers would pay it at once); a subprocess with the workers' environment, so the cache dir is theirs."""
    code = ("import json, sys; from sphcore.schema import Scenario; from sphcore.runner import setup; "
            "sim = setup(Scenario.model_validate(json.loads(sys.argv[1]))); sim.evaluate(); sim.advance(0, 1e9)")
    env = dict(live_stack.stack.env())
    env["PYTHONPATH"] = str(REPO / "worker") + os.pathsep + env.get("PYTHONPATH", "")
    subprocess.run([sys.executable, "-c", code, json.dumps(sc)], env=env, check=True, timeout=180)


def test_batch_spreads_over_two_workers(live_stack):
    scenario = sod(dx=0.004, t_end=0.08, interval=0.02)
    _warm_plan_cache(live_stack, scenario)
    live_stack.ensure_worker("w1")
    live_stack.start_worker("w2")
    try:
        mains = {name: live_stack.stack.workers[name].pid for name in ("w1", "w2")}
        by_main = {pid: name for name, pid in mains.items()}
        tok = live_stack.user_token("scaler")
        with live_stack.client(tok) as c:
            ids = []
            for k in range(4):
                # ~1 s each: long enough that a free worker takes the next job before the busy one finishes
                r = c.post(f"{API}/jobs", json={"name": f"spread-{k}", "tags": ["scaling"],
                                                "scenario": scenario})
                assert r.status_code == 201, r.text
                ids.append(r.json()["id"])
            ran_on: dict[str, str] = {}  # job id -> celery worker name
            t0 = time.monotonic()
            final: dict[str, dict] = {}
            while len(final) < len(ids):
                assert time.monotonic() - t0 < 50, f"jobs not done: {set(ids) - set(final)}"
                for jid in ids:
                    if jid in final:
                        continue
                    j = c.get(f"{API}/jobs/{jid}").json()
                    w = j.get("worker")
                    if w and jid not in ran_on and j["status"] == "running":
                        pid = int(w.rsplit(":", 1)[1])
                        try:
                            ran_on[jid] = by_main.get(psutil.Process(pid).ppid(), f"other:{pid}")
                        except psutil.NoSuchProcess:
                            pass
                    if j["status"] in ("succeeded", "failed", "cancelled"):
                        final[jid] = j
                time.sleep(0.05)
        assert all(j["status"] == "succeeded" for j in final.values()), [(j["id"], j["status"], j.get("error")) for j in final.values()]
        hosts = {j["worker"].rsplit(":", 1)[0] for j in final.values()}
        assert hosts == {socket.gethostname()}
        assert len({j["worker"] for j in final.values()}) >= 2, [j["worker"] for j in final.values()]
        names = set(ran_on.values())
        assert {"w1", "w2"} <= names, ran_on
    finally:
        live_stack.stop_worker("w2")
