"""Studies through the real stack (``live_service``): fan-out as jobs, collection, table as JSON and CSV."""

from __future__ import annotations

import csv
import io
import math
import time

from sphcore.study import pareto_front

from .scenarios import sod

API = "/api/v1"


def _wait_study(c, sid, timeout=180.0):
    t0 = time.monotonic()
    while True:
        st = c.get(f"{API}/studies/{sid}").json()
        if st["status"] != "running":
            return st
        assert time.monotonic() - t0 < timeout, f"study still running: {[r['status'] for r in st['runs']]}"
        time.sleep(0.3)


def _spec(name, dxs):
    base = sod(dx=0.01, t_end=0.1, interval=0.05, reference="sod_shock_tube")
    return {"name": name, "base": base, "axes": {"dx": dxs}}


def test_sod_study_three_resolutions(live_service):
    tok = live_service.user_token("stella")
    with live_service.client(tok) as c:
        r = c.post(f"{API}/studies", json={"study": _spec("sod-3", [0.02, 0.01, 0.005]), "tags": ["conv"]})
        assert r.status_code == 201, r.text
        st = r.json()
        assert st["status"] == "running" and st["n_runs"] == 3 and len(st["runs"]) == 3
        # every run is an ordinary job of the study
        jobs = c.get(f"{API}/jobs", params={"study_id": st["id"]}).json()
        assert jobs["total"] == 3 and all("study" in j["tags"] and "conv" in j["tags"] for j in jobs["items"])
        st = _wait_study(c, st["id"])
        assert st["status"] == "succeeded", st
        assert st["finished_at"] is not None
        t = st["table"]
        rows = t["rows"]
        assert [r["dx"] for r in rows] == [0.02, 0.01, 0.005]
        assert all(r["status"] == "succeeded" for r in rows)
        err = [r["error"] for r in rows]
        assert err[0] > err[1] > err[2] > 0, err
        assert t["metric"] == "l1_density" and t["reference"] == "analytic (sod_shock_tube)"
        assert t["order"] is not None and t["order"] > 0.3, t["order"]
        # the Pareto front is non-empty and is the front of the table's (wall, error) points
        pts = [(r["wall_seconds"], r["error"]) for r in rows]
        assert t["pareto"] and t["pareto"] == pareto_front(pts)
        assert [r["pareto"] for r in rows] == [i in t["pareto"] for i in range(3)]
        for r in rows:
            assert r["particle_steps"] == r["n_particles"] * r["steps"] > 0
            assert r["wall_seconds"] > 0 and r["particle_steps_per_second"] > 0
        # the run's job carries its cost and the analytic error too
        j = c.get(f"{API}/jobs/{rows[2]['job_id']}").json()
        assert j["accuracy"]["reference_error"]["value"] == err[2]
        assert set(j["cost"]) >= {"compile_seconds", "setup_seconds", "stepping_seconds", "output_seconds"}
        # the estimate from the probe of the coarsest run: predicted wall times in the table
        assert st["estimate"] and st["estimate"].get("probe"), st["estimate"]
        assert all(r["predicted_wall_seconds"] > 0 for r in rows)
        # CSV matches JSON
        r = c.get(f"{API}/studies/{st['id']}/table.csv")
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
        got = list(csv.DictReader(io.StringIO(r.text)))
        assert list(got[0]) == t["columns"]
        for g, row in zip(got, rows):
            for col in t["columns"]:
                v = row[col]
                if v is None:
                    assert g[col] == ""
                elif isinstance(v, bool):
                    assert g[col] == str(v)
                elif isinstance(v, float):
                    assert math.isclose(float(g[col]), v, rel_tol=1e-15), col
                else:
                    assert g[col] == str(v), col
        # the list
        lst = c.get(f"{API}/studies", params={"owner": "stella"}).json()
        assert st["id"] in [s["id"] for s in lst["items"]]


def test_study_survives_a_worker_restart(live_service):
    """The worker dies during a run of the study: the reaper re-queues that run (attempt 2, reason
    "heartbeat"), and the last run to end collects the table."""
    tok = live_service.user_token("stella")
    spec = {"name": "sod-restart", "axes": {"dx": [0.002, 0.001]}, "estimate": False,
            # a few seconds per run, so that the kill lands in the middle of one
            "base": sod(dx=0.002, t_end=0.2, interval=0.02, reference="sod_shock_tube")}
    with live_service.client(tok) as c:
        r = c.post(f"{API}/studies", json={"study": spec})
        assert r.status_code == 201, r.text
        sid = r.json()["id"]
        t0 = time.monotonic()
        victim = None
        while victim is None and time.monotonic() - t0 < 90:
            st = c.get(f"{API}/studies/{sid}").json()
            for run in st["runs"]:
                if run["status"] == "running":
                    j = c.get(f"{API}/jobs/{run['job_id']}").json()
                    if j["status"] == "running" and (j["n_snapshots"] or 0) >= 1:  # mid-run, not starting
                        victim = j
                        break
            time.sleep(0.05)
        assert victim is not None, "no run of the study was seen running: the kill would land between runs"
        live_service.kill_worker("w1")
        live_service.start_worker("w1")
        st = _wait_study(c, sid)
        assert st["status"] == "succeeded", st
        assert [r["status"] for r in st["table"]["rows"]] == ["succeeded", "succeeded"]
        assert all(r["error"] is not None for r in st["table"]["rows"])
        killed = c.get(f"{API}/jobs/{victim['id']}").json()
    assert killed["status"] == "succeeded" and killed["attempt"] == 2, killed
    assert [a["attempt"] for a in killed["attempts"]] == [1]
    assert "heartbeat" in killed["attempts"][0]["reason"], killed["attempts"]
    assert killed["resumed_from"] == f"{victim['id']}/attempt-1.h5"


def test_study_validation_and_limits(live_service):
    tok = live_service.user_token("stella")
    with live_service.client(tok) as c:
        bad = _spec("bad", [0.01])
        bad["base"]["reference"] = "none"
        r = c.post(f"{API}/studies", json={"study": bad})
        assert r.status_code == 422 and "no analytic reference" in r.text
        r = c.post(f"{API}/studies", json={"study": _spec("big", [0.00005])})
        assert r.status_code == 422 and "max_particles" in r.text
        assert c.get(f"{API}/studies/00000000-0000-0000-0000-000000000000").status_code == 404
