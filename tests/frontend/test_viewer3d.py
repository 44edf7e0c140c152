"""Browser tests of the 3D viewer's inspection tools, in Debian chromium (software WebGL2).

Lit spheres and the points fallback, the level of detail while the camera moves (frame times from
requestAnimationFrame at 1.3e5 particles), colour maps, picking, threshold, fragments, clip planes
at any orientation, framing, the URL state, PNG and movie export, keyboard use.
"""

from __future__ import annotations

import json
import math
import os
import re
import struct
import time

import numpy as np
import pytest

from .helpers import changed_fraction, encode_snapshot, non_background_fraction, pixels, renders, scene, wait_renders

pytestmark = pytest.mark.browser

SNAP_URL = re.compile(r".*/api/v1/jobs/[^/]+/snapshots/\d+\?.*")


def _open(page, job_id: str, query: str = ""):
    page.goto(f"#/job/{job_id}" + (f"?{query}" if query else ""))
    page.page.wait_for_selector("#viewer[data-ready='1']", timeout=60_000)
    page.page.wait_for_timeout(300)


def _set(page, selector: str, value):
    """Set a range or text input and fire its input and change events."""
    page.page.eval_on_selector(selector, "(el, v) => { el.value = String(v); el.dispatchEvent(new Event('input')); el.dispatchEvent(new Event('change')); }", value)


def _chroma(img) -> np.ndarray:
    return img.max(axis=-1) - img.min(axis=-1)


def _scene(img):
    """The particles' part of a viewer screenshot: without the info bar (top), the colour bar (right)
    and the axes and scale bar (bottom left)."""
    return img[40:-110, : img.shape[1] - 230]


def _particles(img):
    """Pixels of the scene that are not background (dark grey) nor the grey bounding box."""
    s = _scene(img)
    return s[(_chroma(s) > 20) | (s.sum(axis=-1) > 3 * 140)]


def _decode(page, job_id: str, k: int, fields: str, extra: str = "") -> dict:
    from sphapi.snapshots import decode

    r = page.page.context.request.get(f"{page.base}/api/v1/jobs/{job_id}/snapshots/{k}?fields={fields}{extra}")
    assert r.ok, r.text()
    _, arrays = decode(r.body())
    return arrays


def test_particles_are_lit_spheres_with_a_radius_in_metres_and_points_as_fallback(page, live_service, mini_3d_job):
    jid = mini_3d_job["id"]
    page.login(live_service.admin_token)
    # a range above every value: one flat colour for every particle; no bounding box (grey lines)
    _open(page, jid, "field=damage&range=5,6&box=0")
    # auto: spheres here (a radius of several pixels)
    assert page.page.input_value("#glyph") == "auto" and page.page.get_attribute("#viewer", "data-glyph") == "spheres"
    # 1.5 mm spacing: the radius is half of it at the slider's 1
    assert "750 µm" in page.page.inner_text("#radius-label"), page.page.inner_text("#radius-label")
    spheres = pixels(page.shot("viewer_spheres_flat_colour", "#viewer"))
    lit = _particles(spheres)

    n = renders(page)
    page.page.select_option("#glyph", "points")
    n = wait_renders(page, n)
    points = pixels(page.shot("viewer_points_flat_colour", "#viewer"))
    flat = _particles(points)
    assert len(flat) < 0.5 * len(lit), (len(flat), len(lit))
    # flat points: the mapped colour, or darker where an edge blends into the background
    vals, counts = np.unique(flat, axis=0, return_counts=True)
    base = vals[counts.argmax()]
    assert counts.max() > 0.4 * len(flat) and (flat.sum(axis=1) <= base.sum() + 6).all(), vals[counts.argsort()[-3:]]
    # spheres of that one colour: many shades, and brighter than the flat colour where they face the light
    lum = lit.sum(axis=1)
    assert len(lit) > 2000 and lum.std() > 40 and len(np.unique(lit, axis=0)) > 200, (len(lit), lum.std())
    assert (lum > base.sum() + 30).mean() > 0.05, (base, np.percentile(lum, [50, 90, 99]))

    # the radius slider: half the radius, much less covered
    page.page.select_option("#glyph", "spheres")
    n = wait_renders(page, n)
    _set(page, "#radius", 0.5)
    n = wait_renders(page, n)
    assert "375 µm" in page.page.inner_text("#radius-label")
    small = _particles(pixels(page.shot("viewer_spheres_half_radius", "#viewer")))
    assert len(small) < 0.6 * len(lit), (len(small), len(lit))


def _ball(n: int, seed: int = 2, radius: float = 0.05):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(n, 3)).astype(np.float32)
    pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    pts *= (radius * rng.random(n) ** (1 / 3)).astype(np.float32)[:, None]
    return pts


def _fake_large_job(page, jid: str, n_total: int, pos: np.ndarray, extra: dict | None = None):
    """Serve synthetic snapshots (every field the page asks for) and a job that says n_total particles."""
    cache: dict[tuple, bytes] = {}

    def handle(route):
        url = route.request.url
        m = re.search(r"max_particles=(\d+)", url)
        n = min(n_total, int(m.group(1))) if m else n_total
        stride = max(1, math.ceil(n_total / n))
        names = re.search(r"fields=([^&]+)", url).group(1).replace("%2C", ",").split(",")
        key = (stride, tuple(names))
        if key not in cache:
            sel = pos[::stride]
            r = np.linalg.norm(sel, axis=1)
            fields = {"position": sel}
            for name in names:
                if name == "position":
                    continue
                if extra and name in extra:
                    fields[name] = extra[name][::stride]
                elif name == "damage":
                    fields[name] = np.clip(r / r.max(), 0, 1)
                else:
                    fields[name] = (1e9 * (sel[:, 0] / 0.05)).astype(np.float32)
            cache[key] = encode_snapshot(len(sel), 3, fields, n_total=n_total, stride=stride)
        route.fulfill(status=200, body=cache[key], headers={"Content-Type": "application/octet-stream"})

    def fake_job(route):
        resp = route.fetch()
        j = resp.json()
        j["n_particles"] = n_total
        route.fulfill(response=resp, json=j)

    page.page.route(SNAP_URL, handle)
    page.page.route(re.compile(rf".*/api/v1/jobs/{jid}$"), fake_job)


_REC_START = """() => {
  // frame times from requestAnimationFrame, until __rec.stop is set
  const rec = { times: [], stop: false };
  window.__rec = rec;
  const tick = (t) => { rec.times.push(t); if (!rec.stop) requestAnimationFrame(tick); };
  requestAnimationFrame(tick);
}"""


def _drag_fps(page, seconds: float = 2.5) -> tuple[float, float, list[float]]:
    """Rotate with the left button held (real mouse events) while the page records its frame times."""
    box = page.page.locator("#viewer").bounding_box()
    x0, y0 = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    m = page.page.mouse
    m.move(x0, y0)
    m.down()
    m.move(x0 + 4, y0 + 1)
    page.page.evaluate(_REC_START)
    t0 = time.monotonic()
    k = 0
    while time.monotonic() - t0 < seconds:
        k += 1
        m.move(x0 + 4 + 2 * (k % 150), y0 + 25 * math.sin(k / 9))
        page.page.wait_for_timeout(8)
    dt = page.page.evaluate("(() => { window.__rec.stop = true; const t = window.__rec.times; return t.slice(2).map((v, i) => v - t[i + 1]); })()")
    m.up()
    med = float(np.median(dt))
    return 1000 / med, 1000 / float(np.mean(dt)), dt


def test_interaction_stays_above_20_fps_at_130k_particles_and_full_detail_returns(page, live_service, mini_3d_job):
    """1.3e5 particles (synthetic snapshots of a real job): while the left button rotates, the viewer draws a
    subsample; frame times from requestAnimationFrame, reported in timings.txt and the test output."""
    jid = mini_3d_job["id"]
    n_total = 130_000
    _fake_large_job(page, jid, n_total, _ball(n_total))
    page.login(live_service.admin_token)
    _open(page, jid, "field=damage")
    page.page.wait_for_selector(f"#viewer[data-n='{n_total}']", timeout=60_000)
    page.page.wait_for_timeout(500)
    at_rest = pixels(page.shot("viewer_130k_rest", "#viewer"))
    rest = page.page.evaluate("(() => { const v = window.__sphlab.viewer; return v.renderSync().totalMs; })()")

    page.page.evaluate("window.__sphlab.viewer.lodBudget = 30000")
    fps_warm, _, _ = _drag_fps(page, 1.5)  # the first drag also sizes the subsample to the measured frame times
    page.page.wait_for_timeout(600)
    fps, fps_mean, dt = _drag_fps(page, 2.5)
    page.page.wait_for_timeout(600)
    stats = page.page.evaluate("window.__sphlab.viewer.lastInteraction")
    # at rest again: every particle drawn (the full level visible, the subsample hidden)
    vis = page.page.evaluate("(() => { const v = window.__sphlab.viewer; return [v.full.actor.getVisibility(), v.lod.actor.getVisibility(), v.full.n]; })()")
    after = pixels(page.shot("viewer_130k_after_drag", "#viewer"))

    # without the level of detail (the box unticked), for the record
    page.page.uncheck("#lod")
    fps_off, _, _ = _drag_fps(page, 2.5)
    page.page.wait_for_timeout(600)
    line = (f"  1.3e5 particles, rotating (requestAnimationFrame): median {fps:.1f} fps, mean {fps_mean:.1f} fps over {len(dt)} frames, "
            f"{stats['lodPoints']} particles drawn while moving (first drag {fps_warm:.1f} fps); full detail without LOD {fps_off:.1f} fps; "
            f"one synced full frame at rest {rest:.0f} ms; load average {os.getloadavg()[0]:.1f}")
    print("\n" + line)
    with (page.artifacts / "timings.txt").open("a") as f:
        f.write(f"{time.strftime('%F %T')}\n{line}\n")
    assert fps >= 20, line
    assert stats["lodPoints"] < n_total and stats["fullPoints"] == n_total, stats
    assert vis == [True, False, n_total], vis
    assert non_background_fraction(scene(after)) > 0.05
    assert changed_fraction(scene(at_rest), scene(after)) > 0.01, "the drag did not rotate the view"


def test_every_colour_preset_renders_in_colour_and_signed_fields_diverge(page, live_service, mini_3d_job):
    jid = mini_3d_job["id"]
    page.login(live_service.admin_token)
    _open(page, jid, "field=pressure")
    # a signed field: a diverging map by default, with zero in its middle
    assert page.page.input_value("#preset") == "Cool to Warm"
    lo, hi = float(page.page.input_value("#range-min")), float(page.page.input_value("#range-max"))
    assert lo == pytest.approx(-hi), (lo, hi)
    n = renders(page)
    page.page.select_option("#field", "damage")
    n = wait_renders(page, n)
    assert page.page.input_value("#preset") == "Viridis"
    # back to pressure (values at both ends and the middle of every map) for the pixel checks
    page.page.select_option("#field", "pressure")
    n = wait_renders(page, n)

    presets = page.page.eval_on_selector_all("#preset option", "os => os.map(o => o.value)")
    assert {"Turbo", "Jet", "Grayscale", "Viridis", "Cool to Warm"} <= set(presets), presets
    bars, views = {}, {}
    for p in presets:
        page.page.select_option("#preset", p)
        n = wait_renders(page, n)
        bars[p] = pixels(page.page.locator("#colourbar").screenshot())
        views[p] = pixels(page.shot(f"viewer_preset_{p.replace(' ', '_')}", "#viewer"))
    grey = {"Grayscale", "X Ray"}
    for p in presets:
        bar = bars[p][2:-2, 2:-2]
        if p in grey:
            assert _chroma(bar).max() < 8, p
        else:
            assert _chroma(bar).max() > 80, f"{p}: the colour bar is grey"
            # the particles are coloured too
            c = _chroma(_particles(views[p]))
            assert (c > 40).mean() > 0.02, f"{p}: the particles are grey"
        if p in grey:
            assert (_chroma(_particles(views[p])) > 40).mean() < 0.001, p
    for a in presets:
        for b in presets:
            if a < b:
                assert np.abs(bars[a] - bars[b]).sum(axis=-1).mean() > 10, f"{a} and {b} draw the same bar"


def test_click_a_particle_shows_every_field_with_units_and_its_fragment(page, live_service, mini_3d_job):
    jid = mini_3d_job["id"]
    page.login(live_service.admin_token)
    _open(page, jid, "field=damage")
    k = int(page.page.get_attribute("#viewer", "data-frame"))
    arr = _decode(page, jid, k, "position,damage,pressure,density,velocity")
    pos = arr["position"]
    # the particle nearest the camera among those drawn at the view's centre: ask the viewer where a few are
    order = np.argsort(-pos[:, 2])[:40]
    hit = None
    for i in order:
        sx, sy = page.page.evaluate(f"window.__sphlab.viewer.toScreen({pos[i, 0]}, {pos[i, 1]}, {pos[i, 2]})")
        if 20 < sx < 700 and 60 < sy < 500:
            j = page.page.evaluate(f"window.__sphlab.viewer.pick({sx}, {sy})")
            if j >= 0:
                hit = (j, sx, sy)
                break
    assert hit, "no particle under any probed pixel"
    j, sx, sy = hit
    box = page.page.locator("#viewer").bounding_box()
    img_before = pixels(page.page.locator("#viewer").screenshot())
    page.page.mouse.click(box["x"] + sx, box["y"] + sy)
    page.page.wait_for_selector("#pick-info:not([hidden]) #pick-table tr[data-field='fragment']", timeout=20_000)
    assert page.page.get_attribute("#viewer", "data-picked") == str(j)
    text = page.page.inner_text("#pick-info")
    page.shot("viewer_pick", "#viewer")
    assert f"Particle {j}" in text

    def row(key):
        return page.page.inner_text(f"#pick-table tr[data-field='{key}']")

    assert "Pa" in row("pressure") and "kg/m³" in row("density") and "m/s" in row("velocity") and "kg" in row("mass")
    # the values are those of particle j in the API's snapshot
    def num(text: str) -> float:
        return float(text.split("\t")[1])

    assert num(row("pressure")) == pytest.approx(float(arr["pressure"][j]), rel=2e-3, abs=1e-30)
    assert num(row("density")) == pytest.approx(float(arr["density"][j]), rel=2e-3)
    assert num(row("damage")) == pytest.approx(float(arr["damage"][j]), rel=2e-3, abs=1e-4)
    frag = row("fragment")
    assert "#" in frag or "debris" in frag, frag
    # a white ring where the particle is: the pixels that changed (outside the info panel) sit around it
    img = pixels(page.page.locator("#viewer").screenshot())
    changed = np.abs(img - img_before).sum(axis=2) > 60
    ib = page.page.locator("#pick-info").bounding_box()
    x0, y0 = int(ib["x"] - box["x"]), int(ib["y"] - box["y"])
    changed[max(0, y0 - 2): y0 + int(ib["height"]) + 2, max(0, x0 - 2): x0 + int(ib["width"]) + 2] = False
    changed[:40] = False  # the info bar's load time
    ys, xs = np.nonzero(changed)
    assert len(xs) > 10 and abs(xs.mean() - sx) < 6 and abs(ys.mean() - sy) < 6, (len(xs), xs.mean(), ys.mean(), sx, sy)
    assert (img[changed].min(axis=1) > 200).mean() > 0.3, "the mark is not white"
    assert np.hypot(xs - sx, ys - sy).max() < 20, "pixels changed away from the particle"
    # a click on the background clears it
    page.page.mouse.click(box["x"] + 15, box["y"] + box["height"] - 15)
    page.page.wait_for_selector("#pick-info", state="hidden")
    assert page.page.get_attribute("#viewer", "data-picked") == ""


def test_threshold_fragments_and_a_clip_plane_at_any_orientation(page, live_service, mini_3d_job):
    jid = mini_3d_job["id"]
    page.login(live_service.admin_token)
    _open(page, jid, "field=damage")
    last = int(page.page.get_attribute("#viewer", "data-frame"))
    # the snapshot where damage > 0.5 splits the particles most evenly
    counts = []
    for k in range(last + 1):
        d = _decode(page, jid, k, "damage")["damage"]
        counts.append(abs(float((d > 0.5).mean()) - 0.5))
    k = int(np.argmin(counts))
    page.goto("#/")
    page.page.wait_for_selector("#jobs")
    _open(page, jid, f"field=damage&frame={k}")
    page.page.wait_for_selector(f"#viewer[data-ready='1'][data-frame='{k}']")
    arr = _decode(page, jid, k, "damage")
    n_all = int(page.page.get_attribute("#viewer", "data-n"))
    base = pixels(page.shot("viewer_threshold_off", "#viewer"))

    # damage > 0.5: exactly the particles with D > 0.5 remain
    n = renders(page)
    page.page.select_option("#thr-field", "damage")
    _set(page, "#thr-value", "0.5")
    n = wait_renders(page, n)
    want = int((arr["damage"] > 0.5).sum())
    assert 0 < want < n_all, want
    assert int(page.page.get_attribute("#viewer", "data-visible")) == want
    thr = pixels(page.shot("viewer_threshold_damage_05", "#viewer"))
    assert non_background_fraction(scene(thr)) < non_background_fraction(scene(base))
    page.page.select_option("#thr-op", "<")
    n = wait_renders(page, n)
    assert int(page.page.get_attribute("#viewer", "data-visible")) == int((arr["damage"] < 0.5).sum())
    page.page.select_option("#thr-field", "")
    n = wait_renders(page, n)
    assert int(page.page.get_attribute("#viewer", "data-visible")) == n_all

    # colour by fragment: a table of fragments; the largest 1 isolates the first row's particles
    page.page.select_option("#field", "fragment")
    n = wait_renders(page, n)
    rows = page.page.locator("#fragment-table tbody tr")
    assert rows.count() >= 1
    first = [c.strip() for c in rows.nth(0).inner_text().split("\t")]
    assert first[0].startswith("#1"), first
    biggest = int(first[1])
    page.shot("viewer_fragments", "#viewer")
    _set(page, "#frag-largest", 1)
    n = wait_renders(page, n)
    assert int(page.page.get_attribute("#viewer", "data-visible")) == biggest
    page.shot("job_3d_fragments", full_page=True)
    _set(page, "#frag-largest", 0)
    n = wait_renders(page, n)
    assert int(page.page.get_attribute("#viewer", "data-visible")) == n_all
    # a row click isolates that fragment (and again shows all)
    last = rows.count() - 1
    parts = int(rows.nth(last).inner_text().split("\t")[1])
    rows.nth(last).click()
    page.page.wait_for_function(f"document.querySelector('#viewer').dataset.visible === '{parts}'")
    page.page.locator("#fragment-table tbody tr.selected").click()
    page.page.wait_for_function(f"document.querySelector('#viewer').dataset.visible === '{n_all}'")

    # a clip plane at 45° azimuth and 30° elevation, then a slab (a slice): less and less is left
    page.page.select_option("#field", "damage")
    n = wait_renders(page, n)
    page.page.click("#cam-reset")
    page.page.wait_for_timeout(300)
    full = pixels(page.page.locator("#viewer").screenshot())
    page.page.select_option("#clip-axis", "custom")
    n = wait_renders(page, n)
    _set(page, "#clip-az", 45)
    n = wait_renders(page, n)
    _set(page, "#clip-el", 30)
    n = wait_renders(page, n)
    oblique = pixels(page.shot("viewer_clip_oblique", "#viewer"))
    assert non_background_fraction(scene(oblique)) < 0.85 * non_background_fraction(scene(full))
    plane = page.page.evaluate("window.__sphlab.viewer.clipPlane()")
    nx, ny, nz = plane["normal"]
    assert nx == pytest.approx(math.cos(math.radians(30)) * math.cos(math.radians(45)), abs=1e-6)
    assert nz == pytest.approx(0.5, abs=1e-6)
    page.page.check("#clip-slab")
    n = wait_renders(page, n)
    slab = pixels(page.shot("viewer_clip_slab", "#viewer"))
    assert non_background_fraction(scene(slab)) < 0.85 * non_background_fraction(scene(oblique))
    assert changed_fraction(oblique, slab) > 0.005


def test_the_url_restores_field_map_range_clip_threshold_frame_and_camera(page, live_service, mini_3d_job):
    jid = mini_3d_job["id"]
    page.login(live_service.admin_token)
    _open(page, jid, "field=damage")
    n = renders(page)
    page.page.select_option("#field", "pressure")
    n = wait_renders(page, n)
    page.page.select_option("#preset", "Turbo")
    n = wait_renders(page, n)
    page.page.fill("#range-min", "-1e9")
    page.page.fill("#range-max", "2e9")
    page.page.press("#range-max", "Enter")
    n = wait_renders(page, n)
    page.page.select_option("#clip-axis", "y")
    n = wait_renders(page, n)
    _set(page, "#clip-pos", 0.6)
    n = wait_renders(page, n)
    page.page.select_option("#thr-field", "damage")
    _set(page, "#thr-value", "0.2")
    n = wait_renders(page, n)
    page.page.eval_on_selector("#time-slider", "(el) => { el.value = '2'; el.dispatchEvent(new Event('input')); }")
    n = wait_renders(page, n)
    # the keyboard rotates the focused viewer (arrows) and zooms (+)
    cam0 = page.page.evaluate("window.__sphlab.viewer.getCamera()")
    page.page.focus("#viewer")
    page.page.keyboard.press("ArrowLeft")
    page.page.keyboard.press("ArrowUp")
    page.page.keyboard.press("+")
    cam = page.page.evaluate("window.__sphlab.viewer.getCamera()")
    assert np.linalg.norm(np.subtract(cam["position"], cam0["position"])) > 1e-4, "the arrow keys did not rotate the camera"
    assert page.page.get_attribute("#viewer", "data-frame") == "2", "the arrow keys stepped in time instead"
    page.page.wait_for_timeout(400)
    page.page.evaluate("document.activeElement.blur()")  # no focus outline in the picture
    url = page.page.url
    for key in ("field=pressure", "cmap=Turbo", "range=-1000000000%2C2000000000", "clip=y", "thr=damage%2C%3E%2C0.2", "frame=2", "cam="):
        assert key in url, (key, url)
    before = pixels(page.shot("viewer_url_before", "#viewer"))
    vis = page.page.get_attribute("#viewer", "data-visible")

    # a fresh page from the link
    page.page.goto("about:blank")
    page.page.goto(url)
    page.page.wait_for_selector("#viewer[data-ready='1'][data-frame='2']", timeout=60_000)
    page.page.wait_for_timeout(500)
    assert page.page.input_value("#field") == "pressure"
    assert page.page.input_value("#preset") == "Turbo"
    assert float(page.page.input_value("#range-min")) == -1e9 and float(page.page.input_value("#range-max")) == 2e9
    assert page.page.input_value("#clip-axis") == "y" and float(page.page.input_value("#clip-pos")) == 0.6
    assert page.page.input_value("#thr-field") == "damage" and page.page.input_value("#thr-value") == "0.2"
    assert page.page.get_attribute("#viewer", "data-visible") == vis
    cam2 = page.page.evaluate("window.__sphlab.viewer.getCamera()")
    for a in ("position", "focalPoint", "viewUp"):
        assert np.allclose(cam2[a], cam[a], rtol=1e-4, atol=1e-7), (a, cam2[a], cam[a])
    after = pixels(page.shot("viewer_url_after", "#viewer"))
    assert changed_fraction(scene(before), scene(after)) < 0.01
    # page titles name the view
    assert mini_3d_job["name"] in page.page.title()


def test_framing_ignores_far_ejecta_and_reframes_on_request_and_on_steps(page, live_service, mini_3d_job):
    jid = mini_3d_job["id"]
    n_total = 20_000
    pos = _ball(n_total, radius=0.01)
    pos[:40] = np.array([2.0, 0.0, 0.0], dtype=np.float32) + 0.01 * np.arange(40, dtype=np.float32)[:, None]  # 0.2 % far ejecta
    _fake_large_job(page, jid, n_total, pos)
    page.login(live_service.admin_token)
    _open(page, jid, "field=damage")

    def body_width() -> float:
        xs = [page.page.evaluate(f"window.__sphlab.viewer.toScreen({x}, {y}, {z})")[0] for x, y, z in
              [(-0.01, 0, 0), (0.01, 0, 0), (0, -0.01, 0), (0, 0.01, 0)]]
        return (max(xs) - min(xs)) / page.page.locator("#viewer").bounding_box()["width"]

    framed = body_width()
    assert framed > 0.2, f"the body fills only {framed:.1%} of the view's width"
    page.page.click("#cam-all")
    page.page.wait_for_timeout(200)
    assert body_width() < 0.2 * framed, "'all' should frame the ejecta too"
    page.page.click("#cam-reset")
    page.page.wait_for_timeout(200)
    assert body_width() == pytest.approx(framed, rel=0.02)
    # re-frame on each step: zoomed away, then a step frames the bodies again
    page.page.check("#reframe")
    page.page.evaluate("window.__sphlab.viewer.zoom(0.2)")
    n = renders(page)
    page.page.eval_on_selector("#time-slider", "(el) => { el.value = '0'; el.dispatchEvent(new Event('input')); }")
    wait_renders(page, n)
    assert body_width() == pytest.approx(framed, rel=0.05)


def _png_size(data: bytes) -> tuple[int, int]:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_export_png_at_a_chosen_size_and_a_webm_movie(page, live_service, mini_3d_job):
    jid = mini_3d_job["id"]
    page.login(live_service.admin_token)
    _open(page, jid, "field=damage")
    page.page.select_option("#shot-size", "1920x1080")
    with page.page.expect_download() as dl:
        page.page.click("#screenshot")
    data = open(dl.value.path(), "rb").read()
    assert _png_size(data) == (1920, 1080)
    (page.artifacts / "export_1920x1080.png").write_bytes(data)
    img = pixels(data)
    # the colour bar (right) is drawn in, and the particles fill part of the image
    bar = img[300:780, 1600:1800]
    assert _chroma(bar).max() > 80
    assert non_background_fraction(img[100:1000, 200:1500]) > 0.03
    # the view itself is back at its own size
    w = page.page.evaluate("document.querySelector('#viewer canvas').width")
    assert w != 1920

    with page.page.expect_download(timeout=60_000) as dl:
        page.page.click("#movie")
    movie = open(dl.value.path(), "rb").read()
    (page.artifacts / "movie.webm").write_bytes(movie)
    assert movie[:4] == b"\x1a\x45\xdf\xa3" and len(movie) > 2000, len(movie)
    assert dl.value.suggested_filename.endswith(".webm")


def test_job_page_inputs_are_labelled(page, live_service, mini_3d_job):
    page.login(live_service.admin_token)
    _open(page, mini_3d_job["id"], "field=damage")
    unlabelled = page.page.evaluate("""() => [...document.querySelectorAll('#app input, #app select, #app textarea')]
        .filter(el => !(el.labels && el.labels.length) && !el.getAttribute('aria-label') && !el.getAttribute('aria-labelledby'))
        .map(el => el.id || el.outerHTML.slice(0, 80))""")
    assert unlabelled == [], unlabelled
    assert page.page.get_attribute("#viewer", "tabindex") == "0" and page.page.get_attribute("#viewer", "aria-label")


def test_compare_runs_side_by_side_with_one_camera_a_table_and_the_scenario_diff(page, live_service, mini_3d_job):
    from .helpers import MINI_IMPACT_3D, submit_via_api

    slow = json.loads(json.dumps(MINI_IMPACT_3D))
    slow["name"] = "mini_impact_3d_slow"
    slow["bodies"][0]["velocity"] = [0.0, 0.0, -100.0]
    slow["time"]["t_end"] = 2.0e-5
    b = submit_via_api(live_service, slow, tags=["browser-test", "cmp3d"])
    assert live_service.wait_status(b["id"], {"succeeded", "failed"}, timeout=600)["status"] == "succeeded"
    a = mini_3d_job
    page.login(live_service.admin_token)
    page.goto("#/")
    for j in (a, b):
        page.page.check(f"tr[data-id='{j['id']}'] input.select")
    page.page.click("#compare")
    page.page.wait_for_selector("#compare-views[data-ready]", timeout=60_000)
    page.page.wait_for_timeout(300)
    # a table of parameters, metrics and cost, and the scenario differences
    table = page.page.inner_text("#compare-table")
    for row in ("particles", "wall time", "cost per particle-step", "energy error", "t_end"):
        assert row in table, row
    diff = page.page.eval_on_selector_all("#compare-diff tr[data-path]", "rs => rs.map(r => r.dataset.path)")
    assert "bodies.0.velocity" in diff and "time.t_end" in diff, diff
    assert "resolution.dx" not in diff
    # t / t_end on the time-series axis
    page.page.check("#compare-tnorm")
    page.page.wait_for_selector("#compare-plot[data-xaxis='scaled']")
    assert "t / t_end" in page.page.inner_text("#compare-plot")
    # matched times: the same fraction of t_end in each run
    page.page.eval_on_selector("#compare-time", "(el) => { el.value = '500'; el.dispatchEvent(new Event('input')); }")
    page.page.wait_for_function("document.querySelector('#compare-time-label').textContent.includes('0.500')")
    page.page.wait_for_timeout(500)
    times = page.page.eval_on_selector_all(".compare-viewer", "vs => vs.map(v => Number(v.dataset.time))")
    assert times[0] == pytest.approx(1.5e-5, rel=0.4) and times[1] == pytest.approx(1.0e-5, rel=0.4), times
    # one camera: dragging the first view turns the second
    views = page.page.locator(".compare-viewer")
    before = pixels(views.nth(1).screenshot())
    box = views.nth(0).bounding_box()
    m = page.page.mouse
    m.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    m.down()
    for k in range(12):
        m.move(box["x"] + box["width"] / 2 + 10 * k, box["y"] + box["height"] / 2 + 3 * k)
        page.page.wait_for_timeout(30)
    m.up()
    page.page.wait_for_timeout(800)
    after = pixels(views.nth(1).screenshot())
    assert changed_fraction(before, after) > 0.01, "the second view did not follow the first one's camera"
    same = page.page.evaluate("(() => { const v = window.__sphlab.compareViewers; return v[0].renderer.getActiveCamera() === v[1].renderer.getActiveCamera(); })()")
    assert same
    page.shot("compare_3d", full_page=True)
