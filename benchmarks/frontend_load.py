"""Time a large snapshot in the job viewer: fetch, decode, build, first render, in headless chromium.

    .venv/bin/python benchmarks/frontend_load.py [--n 100000] [--loads 5] [--dist frontend/dist]

A stdlib HTTP server serves the built front end and a mocked ``/api/v1`` (one finished 3D job whose
snapshot is a synthetic cloud of N particles: position, damage; a strided subsample when the page asks
for ``max_particles``), so the numbers are the page's own, without a simulation stack.  Above 1e5
particles the page shows a subsample first and then refines: the record is then that of the refining
(full-set) load, and ``sinceOpenMs`` is the time from opening the view to the full picture.  Each load is a fresh page load of ``#/job/<id>`` (viewer chunk, WebGL
context and shaders included), as a user opening a run gets it.  Prints the per-phase breakdown that
the page records in ``window.__sphlab.lastShow`` and the median over the loads.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import threading
from functools import partial
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlparse

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.frontend.helpers import ARGS, CHROMIUM, encode_snapshot  # noqa: E402

JOB_ID = "bench-job"


def job_record(n: int) -> dict:
    return {
        "id": JOB_ID, "name": "viewer bench", "owner": "bench", "tags": [], "status": "succeeded", "dim": 3,
        "n_particles": n, "progress": {"fraction": 1.0, "time": 1.0, "t_end": 1.0, "step": 1},
        "plan": {"fracture": True, "strength": True, "fields": ["position", "damage", "pressure"], "effects": []},
        "scenario": {"dim": 3, "time": {"t_end": 1.0}, "materials": {"rock": {}}}, "estimate": {"particles": n},
    }


def make_handler(dist: Path, n: int):
    rng = np.random.default_rng(1)
    pos = rng.random((n, 3), dtype=np.float32)
    r = np.linalg.norm(pos - 0.5, axis=1).astype(np.float32)
    damage = np.clip(2 * r, 0, 1).astype(np.float32)
    snaps: dict[int, bytes] = {}

    def snapshot(max_particles: int | None) -> bytes:
        """The full set, or every stride-th particle when the viewer asks for at most max_particles."""
        stride = max(1, -(-n // max_particles)) if max_particles else 1
        if stride not in snaps:
            m = len(range(0, n, stride))
            snaps[stride] = encode_snapshot(m, 3, {"position": pos[::stride], "damage": damage[::stride]}, n_total=n, stride=stride)
        return snaps[stride]
    routes = {
        "/api/v1/auth/me": json.dumps({"name": "bench", "is_admin": False}).encode(),
        f"/api/v1/jobs/{JOB_ID}": json.dumps(job_record(n)).encode(),
        f"/api/v1/jobs/{JOB_ID}/snapshots": json.dumps([{"index": 0, "time": 1.0, "step": 1}]).encode(),
        f"/api/v1/jobs/{JOB_ID}/series": json.dumps({"time": [0.0, 1.0], "total_energy": [1.0, 1.0]}).encode(),
    }

    class Handler(SimpleHTTPRequestHandler):
        def log_message(self, *a):
            pass

        def do_GET(self):  # noqa: N802
            path = self.path.split("?")[0]
            if path.startswith(f"/api/v1/jobs/{JOB_ID}/snapshots/"):
                q = parse_qs(urlparse(self.path).query)
                return self._send(snapshot(int(q["max_particles"][0]) if "max_particles" in q else None), "application/octet-stream")
            if path in routes:
                return self._send(routes[path], "application/json")
            if path.startswith("/api/"):
                return self._send(b'{"detail": "not here"}', "application/json", 404)
            return super().do_GET()

        def _send(self, body: bytes, ctype: str, status: int = 200):
            self.send_response(status)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

    return partial(Handler, directory=str(dist))


def load_times(page, base: str, n: int, loads: int) -> list[dict]:
    """`loads` fresh loads of the job view; the page's own timing record of each."""
    rows = []
    for i in range(loads):
        if i == 0:
            page.goto(f"{base}/#/job/{JOB_ID}?field=damage")
        else:
            page.reload()
        # page navigation → the full picture (polled every animation frame; comparable across builds)
        nav = page.wait_for_function(f"document.querySelector('#viewer')?.dataset.n === '{n}' && performance.now()",
                                     polling="raf", timeout=120_000).json_value()
        page.wait_for_timeout(100)
        rows.append(dict(page.evaluate("window.__sphlab.lastShow"), navToPictureMs=nav))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--loads", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=1, help="alternate the builds this many times (A/B under the same load)")
    ap.add_argument("--dist", type=Path, action="append", help="built front end(s) to compare (default frontend/dist)")
    args = ap.parse_args()
    dists = args.dist or [REPO / "frontend" / "dist"]
    servers = []
    for d in dists:
        server = ThreadingHTTPServer(("127.0.0.1", 0), make_handler(d, args.n))
        threading.Thread(target=server.serve_forever, daemon=True).start()
        servers.append(server)

    from playwright.sync_api import sync_playwright

    rows: dict[Path, list[dict]] = {d: [] for d in dists}
    errors: list[str] = []
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        for _ in range(args.rounds):
            for d, server in zip(dists, servers):
                page = browser.new_page(viewport={"width": 1400, "height": 900})
                page.on("pageerror", lambda e: errors.append(str(e)))
                rows[d] += load_times(page, f"http://127.0.0.1:{server.server_address[1]}", args.n, args.loads)
                page.close()
        browser.close()
    for server in servers:
        server.shutdown()
    if errors:
        print("page errors:", errors)
    for d in dists:
        print(f"{d}: {args.n} particles, {len(rows[d])} fresh page loads, load average now {os.getloadavg()[0]:.1f}")
        for k in [k for k in rows[d][0] if k.endswith("Ms")]:
            vals = [r[k] for r in rows[d]]
            print(f"  {k:>14}: median {statistics.median(vals):7.1f}  [{', '.join(f'{v:.0f}' for v in vals)}]")


if __name__ == "__main__":
    main()
