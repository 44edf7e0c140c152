"""Helpers of the browser tests (pixels, synthetic snapshots, the signed-in page)."""

from __future__ import annotations

import json
import struct
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
FRONTEND = REPO / "frontend"
ARTIFACTS = REPO / "test-artifacts"
EXAMPLES = REPO / "examples"
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]

#: a small 3D fracture scene (basalt bar on a rigid wall): ~340 particles, 4 snapshots, damage, stress
MINI_IMPACT_3D = {
    "name": "mini_impact_3d", "dim": 3,
    "materials": {"rock": {"preset": "basalt"}},
    "bodies": [{"name": "bar", "material": "rock",
                "shape": {"kind": "cylinder", "center": [0.0, 0.0, 0.0128], "radius": 0.00381, "length": 0.0254, "axis": "z"},
                "velocity": [0.0, 0.0, -150.0]}],
    "boundaries": {"walls": [{"point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0]}]},
    "resolution": {"dx": 0.0015},
    "time": {"t_end": 3.0e-5},
    "output": {"snapshot_interval": 1.0e-5},
}

_GAS = {"preset": "ideal_gas", "density": 1.0, "eos": {"kind": "ideal_gas", "gamma": 1.4}}


def _gas_block(name: str, lo, hi, vx: float) -> dict:
    return {"name": name, "material": "gas", "shape": {"kind": "box", "min": list(lo), "max": list(hi)},
            "pressure": 1.0, "velocity": [vx, 0.0]}


def gas_collision_2d(speed: float, **over) -> dict:
    """Two 2D ideal-gas blocks 0.04 m apart closing at 2 * speed (the plan of tests/stability/test_guards.py)."""
    sc = {"name": "gas_collision_2d", "dim": 2, "materials": {"gas": _GAS},
          "bodies": [_gas_block("left", (-0.22, -0.05), (-0.02, 0.05), speed),
                     _gas_block("right", (0.02, -0.05), (0.22, 0.05), -speed)],
          "resolution": {"dx": 0.01, "h_over_dx": 1.3}, "time": {"t_end": 0.05}, "output": {"snapshot_interval": 0.01}}
    sc.update(over)
    return sc


#: ~1600 particles, 31 snapshots, ~30 000 steps (dt capped): 10-40 s of stepping on 2 shared cores (OpenMP worker)
LIVE_2D = gas_collision_2d(1.0, name="live_collision_2d", resolution={"dx": 0.005, "h_over_dx": 1.3},
                           integrator={"dt_max": 1e-5}, time={"t_end": 0.3}, output={"snapshot_interval": 0.01})

#: trips the time-step-collapse guard at step ~5 (Mach 170 collision, dt_min_fraction 0.5): the run fails with a
#: diagnostic naming the limiting particle, after two snapshots (t = 0 and 1e-4 s)
GUARD_TRIP_2D = gas_collision_2d(100.0, name="dt_collapse_2d", guards={"dt_min_fraction": 0.5}, integrator={"dt_max": 3e-5},
                                 time={"t_end": 0.002}, output={"snapshot_interval": 1e-4})


def example(name: str) -> dict:
    return json.loads((EXAMPLES / f"{name}.json").read_text())


class Page:
    """A signed-in page plus helpers (console errors are collected and checked at the end)."""

    def __init__(self, page, base_url: str, artifacts: Path):
        self.page = page
        self.base = base_url
        self.artifacts = artifacts
        self.errors: list[str] = []
        page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))
        page.on("console", lambda m: self.errors.append(f"console: {m.text}") if m.type == "error" and not _benign(m.text) else None)

    def goto(self, hash_: str):
        self.page.goto(f"{self.base}/{hash_}")

    def login(self, token: str):
        self.goto("#/login")
        self.page.fill("#token", token)
        self.page.click("#login-submit")
        self.page.wait_for_selector("#whoami")

    def shot(self, name: str, selector: str | None = None, full_page: bool = False) -> bytes:
        path = self.artifacts / f"{name}.png"
        if selector:
            return self.page.locator(selector).screenshot(path=str(path))
        return self.page.screenshot(path=str(path), full_page=full_page)


def _benign(text: str) -> bool:
    # 401 before sign-in, a 404 for a run without fragment analysis, and GPU stall notes from readPixels
    return ("status of 401" in text or "status of 404" in text or "GPU stall" in text)


def submit_via_api(live_service, scenario: dict, token: str | None = None, name: str | None = None, tags=None) -> dict:
    with live_service.client(token or live_service.admin_token) as c:
        r = c.post("/api/v1/jobs", json={"scenario": scenario, "name": name, "tags": tags})
        assert r.status_code == 201, r.text
        return r.json()


# ----------------------------------------------------------------------------- pixels
def pixels(png: bytes):
    import io

    import numpy as np
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def non_background_fraction(img, bg=None) -> float:
    import numpy as np

    if bg is None:  # the most common colour is the background
        flat = img.reshape(-1, 3)
        vals, counts = np.unique(flat, axis=0, return_counts=True)
        bg = vals[counts.argmax()]
    return float((np.abs(img - np.asarray(bg)).sum(axis=2) > 12).mean())


def magenta_mask(img):
    """Pixels of the highlight colour (1, 0, 1): no colour-map preset the viewer offers comes near it."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 200) & (b > 200) & (g < 90)


def changed_fraction(a, b) -> float:
    return float((abs(a - b).sum(axis=2) > 30).mean())


def wait_renders(page, before: int, timeout: float = 20.0) -> int:
    """Wait until the viewer has rendered again after an action."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        n = int(page.page.get_attribute("#viewer", "data-renders") or 0)
        if n > before:
            page.page.wait_for_timeout(150)
            return n
        page.page.wait_for_timeout(50)
    raise AssertionError("the viewer did not render again")


def renders(page) -> int:
    return int(page.page.get_attribute("#viewer", "data-renders") or 0)


# ----------------------------------------------------------------------------- synthetic snapshots
def encode_snapshot(n: int, dim: int, fields: dict, n_total: int | None = None, stride: int = 1, time_: float = 0.0, step: int = 0) -> bytes:
    """The wire format of GET /jobs/{id}/snapshots/{k} (float32 LE arrays after a JSON header)."""
    import numpy as np

    offset, heads, blobs = 0, [], []
    for name, arr in fields.items():
        a = np.ascontiguousarray(arr, dtype="<f4")
        heads.append({"name": name, "shape": list(a.shape), "dtype": "float32", "offset": offset, "nbytes": a.nbytes,
                      "min": float(a.min()), "max": float(a.max())})
        blobs.append(a.tobytes())
        offset += a.nbytes
    header = json.dumps({"n": n, "n_total": n_total or n, "dim": dim, "time": time_, "step": step, "stride": stride, "fields": heads}).encode()
    pad = (-(4 + len(header))) % 4
    return struct.pack("<I", len(header)) + header + b"\0" * pad + b"".join(blobs)


def scene(img):
    """The particles' part of a viewer screenshot: without the info bar (top) and the colour bar (right)."""
    return img[40:, : img.shape[1] - 230]
