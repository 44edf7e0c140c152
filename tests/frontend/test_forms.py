"""Browser tests of the New-job form and of keyboard and screen-reader basics (Debian chromium)."""

from __future__ import annotations

import json

import pytest

pytestmark = pytest.mark.browser

UNLABELLED = """() => [...document.querySelectorAll('#app input, #app select, #app textarea')]
    .filter(el => el.type !== 'hidden' && !(el.labels && el.labels.length) && !el.getAttribute('aria-label') && !el.getAttribute('aria-labelledby'))
    .map(el => el.id || el.outerHTML.slice(0, 80))"""


def test_form_errors_outlines_json_and_sticky_panel(page, live_service):
    page.login(live_service.admin_token)
    page.goto("#/new?example=sod_shock_tube")
    page.page.wait_for_selector("#plan-effects")
    assert page.page.title() == "New job · sphlab"
    # every control of the form has an accessible name
    page.page.click("details[data-group='resolution'] summary")
    assert page.page.evaluate(UNLABELLED) == []
    # two field errors at once: both listed and both outlined
    page.page.click("#tab-json")
    sc = json.loads(page.page.input_value("#scenario-json"))
    sc["resolution"]["dx"] = -0.01
    sc["time"]["t_end"] = -1
    page.page.fill("#scenario-json", json.dumps(sc, indent=2))
    page.page.wait_for_selector(".error-summary:has-text('2 problems')", timeout=15_000)
    page.page.click("#tab-form")
    # back on the form the outlines are there at once (no new validation needed)
    assert page.page.is_visible(".field.has-error[data-path='resolution.dx']")
    assert page.page.is_visible(".field.has-error[data-path='time.t_end']")
    # a JSON syntax error replaces the stale summary and blocks the submit
    page.page.click("#tab-json")
    page.page.fill("#scenario-json", page.page.input_value("#scenario-json")[:-5])
    page.page.wait_for_selector("#json-syntax-summary", timeout=10_000)
    assert not page.page.query_selector(".error-summary:has-text('2 problems')")
    assert page.page.is_disabled("#submit-job")
    # a body naming a material that is not defined: the drop-down shows the name, not a blank
    sc = json.loads(json.dumps(sc))
    sc["resolution"]["dx"], sc["time"]["t_end"] = 0.0025, 0.2
    sc["bodies"][0]["material"] = "nope"
    page.page.fill("#scenario-json", json.dumps(sc, indent=2))
    page.page.wait_for_selector(".error-summary:has-text('nope')", timeout=15_000)
    page.page.click("#tab-form")
    sel = "#f-bodies_0_material"
    assert "nope" in page.page.eval_on_selector(sel, "el => el.options[el.selectedIndex].text")
    assert page.page.is_visible(".field.has-error[data-path='bodies.0.material']")
    # the side panel (plan, errors, submit) stays in view while the form scrolls
    page.page.evaluate("window.scrollTo(0, document.body.scrollHeight)")
    page.page.wait_for_timeout(200)
    box = page.page.locator("#submit-job").bounding_box()
    assert 0 <= box["y"] and box["y"] + box["height"] <= 900, box
    page.shot("new_job_errors_sticky")


def test_every_cross_field_error_listed_at_once(page, live_service):
    page.login(live_service.admin_token)
    page.goto("#/new?example=sod_shock_tube")
    page.page.wait_for_selector("#plan-effects")
    page.page.click("#tab-json")
    sc = json.loads(page.page.input_value("#scenario-json"))
    # three independent cross-field errors (the schema's model validator checks them after the fields)
    sc["bodies"][0]["material"] = "nope"
    sc["output"]["snapshot_interval"] = 10.0
    sc["guards"] = {"min_neighbours": 10, "max_neighbours": 10}
    page.page.fill("#scenario-json", json.dumps(sc, indent=2))
    summary = page.page.wait_for_selector(".error-summary:has-text('3 problems')", timeout=15_000)
    items = [li.inner_text() for li in summary.query_selector_all("li")]
    assert items == [
        "bodies.0.material bodies[0].material: 'nope' is not one of ['gas', 'gas_right']",
        "output.snapshot_interval output.snapshot_interval: larger than time.t_end, no snapshot would be written",
        "guards.min_neighbours guards.min_neighbours: must be below guards.max_neighbours",
    ], items
    assert page.page.is_disabled("#submit-job")
    # with a field error as well: all four at once
    sc["resolution"]["dx"] = -0.01
    page.page.fill("#scenario-json", json.dumps(sc, indent=2))
    summary = page.page.wait_for_selector(".error-summary:has-text('4 problems')", timeout=15_000)
    paths = [c.inner_text() for c in summary.query_selector_all("li code")]
    assert paths == ["resolution.dx", "bodies.0.material", "output.snapshot_interval", "guards.min_neighbours"], paths
    page.page.click("#tab-form")
    for path in paths:
        assert page.page.is_visible(f".has-error[data-path='{path}']"), path


def test_keyboard_gallery_sort_headers_and_titles(page, live_service):
    page.login(live_service.admin_token)
    page.goto("#/new")
    page.page.wait_for_selector(".example[data-name='sod_shock_tube']")
    card = page.page.locator(".example[data-name='sod_shock_tube']")
    assert card.get_attribute("tabindex") == "0" and card.get_attribute("role") == "button"
    card.focus()
    page.page.keyboard.press("Enter")
    page.page.wait_for_selector(".example.active[data-name='sod_shock_tube']")
    page.page.wait_for_selector("#plan-effects .chip:has-text('EOS: ideal_gas')")
    page.goto("#/")
    page.page.wait_for_selector("#jobs th[data-key='n_particles']")
    assert page.page.title() == "Dashboard · sphlab"
    th = page.page.locator("#jobs th[data-key='n_particles']")
    assert th.get_attribute("tabindex") == "0"
    th.focus()
    page.page.keyboard.press("Enter")
    page.page.wait_for_selector("#jobs th.sorted[data-key='n_particles']")
    assert page.page.get_attribute("#jobs th[data-key='n_particles']", "aria-sort") == "descending"
    # the focus stays on the header: Enter again reverses
    page.page.keyboard.press("Enter")
    page.page.wait_for_selector("#jobs th[data-key='n_particles'][aria-sort='ascending']")
    assert page.page.evaluate(UNLABELLED) == []


def test_study_form_writes_a_valid_study(page, live_service):
    from sphcore.study import Study, n_runs

    page.login(live_service.admin_token)
    page.goto("#/studies")
    page.page.wait_for_selector("#sf-base option[value='sod_shock_tube']", state="attached")
    assert page.page.title() == "Studies · sphlab"
    page.page.select_option("#sf-base", "sod_shock_tube")
    page.page.fill("#sf-name", "sod dx and kernel")
    page.page.fill("#sf-dx", "0.005, 0.0025")
    page.page.check("input[data-axis='kernel'][value='wendland_c2']")
    page.page.check("input[data-axis='kernel'][value='cubic_spline']")
    page.page.wait_for_selector("#sf-runs:has-text('4 runs')")
    assert page.page.is_enabled("#study-from-form")
    # a bad list is named, and blocks the hand-over
    page.page.fill("#sf-courant", "0.3, x")
    page.page.wait_for_selector("#sf-runs .error:has-text('not a list of numbers')")
    assert page.page.is_disabled("#study-from-form")
    page.page.fill("#sf-courant", "")
    page.page.wait_for_selector("#sf-runs:not(:has(.error))")
    page.page.click("#study-from-form")
    spec = json.loads(page.page.input_value("#study-editor"))
    assert spec["axes"] == {"dx": [0.005, 0.0025], "kernel": ["cubic_spline", "wendland_c2"]}
    assert spec["name"] == "sod dx and kernel" and spec["base"]["reference"] == "sod_shock_tube"
    # the backend's own model accepts it, with the run count the form showed
    assert n_runs(Study.model_validate(spec)) == 4
    assert page.page.evaluate(UNLABELLED) == []
    page.shot("study_form", full_page=True)
