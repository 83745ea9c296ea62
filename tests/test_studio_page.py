"""The studio's page in headless Chromium (Debian's chromium through Playwright; skipped, saying
why, where there is none): one server and one browser for the module, one tab for most tests."""
from __future__ import annotations

import time
from pathlib import Path

import pytest

import footsim
from footsim.studio import browser

pytestmark = pytest.mark.skipif(browser.missing() is not None, reason=f"studio browser tests: {browser.missing()}")
if browser.missing() is None:
    from playwright.sync_api import expect

PEAK = "#design-peak_contact_force_N"
ERROR = "#studio-error"


@pytest.fixture(scope="module")
def context():
    with browser.studio() as server, browser.chromium() as ctx:
        ctx.studio_url = server.url
        yield ctx


@pytest.fixture(scope="module")
def tab(context):
    page = context.new_page()
    page.refused = browser.offline(page)
    page.goto(context.studio_url)
    browser.wait_ready(page)
    return page


def field(page, name: str):
    return page.locator(f".field-{name} input").first


def type_into(page, name: str, text: str) -> None:
    field(page, name).fill(text)
    field(page, name).press("Enter")


def shown_peak(page) -> float:
    return float(browser.text(page, PEAK))


def test_the_page_loads_offline_with_the_presets_walk(tab):
    assert shown_peak(tab) == round(footsim.simulate("walk").summary["peak_contact_force_N"], 1)
    assert tab.refused == []
    assert "walk impact factor" in browser.text(tab, "table.paper")


def test_the_k_t_slider_gives_footsim_simulates_peak(tab):
    before = browser.text(tab, PEAK)
    drawn = tab.evaluate("() => Array.from(Bokeh.documents[0].get_model_by_name('design').data.contact_force_N)")
    tab.locator(".slider-K_T .noUi-handle").first.focus()
    for _ in range(3):
        tab.keyboard.press("PageUp")
    browser.wait_changed(tab, PEAK, before)
    deadline = time.monotonic() + 60
    while True:   # each key press is simulated as it arrives: the field and the peak shown settle on the last
        k_t = float(field(tab, "K_T").input_value())
        expected = round(footsim.simulate("walk", K_T=k_t).summary["peak_contact_force_N"], 1)
        if browser.text(tab, PEAK) == f"{expected:.1f}":
            break
        assert time.monotonic() < deadline, (k_t, expected, browser.text(tab, PEAK))
        tab.wait_for_timeout(20)
    assert k_t != 314000.0
    after = tab.evaluate("() => Array.from(Bokeh.documents[0].get_model_by_name('design').data.contact_force_N)")
    assert after != drawn


def test_an_impossible_value_shows_the_command_lines_message(tab):
    before = browser.text(tab, PEAK)
    type_into(tab, "K_T", "-5")
    message = browser.wait_changed(tab, ERROR, None)
    assert message.startswith("error: --set K_T: parameter K_T = -5 N/m must be positive")
    assert browser.text(tab, PEAK) == before            # the last good result stays
    type_into(tab, "K_T", "314000.0")
    browser.wait_changed(tab, "#studio-ok", None)


RENDERERS = "() => Bokeh.documents[0].get_model_by_name('design').data.baselines.filter(b => b !== null).length"
"""The baselines drawn (dashed) on the plots."""


def test_pin_a_baseline(tab):
    lines = tab.evaluate(RENDERERS)
    tab.locator(".pin button").first.click()
    tab.wait_for_function(f"() => ({browser._DEEP})('table.summary').includes('baseline 1')", polling="raf")
    assert tab.evaluate(RENDERERS) == lines + 1              # dashed on the plot
    before = browser.text(tab, PEAK)
    type_into(tab, "K_theta", "500.0")
    browser.wait_changed(tab, PEAK, before)
    assert before in browser.text(tab, "table.summary")      # the baseline's column keeps its peak


def test_drag_the_mid_foot_arc(tab):
    before_peak = browser.text(tab, PEAK)
    tab.locator(".bk-tab", has_text="sole").first.click()
    tab.wait_for_function("() => (Bokeh.documents[0].get_model_by_name('sole_handles')?.data.x.length ?? 0) === 4")
    handles = tab.evaluate(browser.SOLE_HANDLES)
    x, y = handles["arc2_cx"]
    offset = tab.locator(".arc-arc2_cx input").first
    cx_before = offset.input_value()
    tab.mouse.move(x, y)
    tab.mouse.down()
    tab.mouse.move(x - 10, y, steps=4)
    tab.mouse.move(x - 25, y, steps=4)
    tab.mouse.up()
    expect(offset).not_to_have_value(cx_before, timeout=60_000)
    assert float(offset.input_value()) < float(cx_before)          # moved back: the sole changed
    assert tab.evaluate(browser.SOLE_HANDLES)["arc2_cx"][0] < x
    tab.locator(".bk-tab", has_text="results").first.click()
    browser.wait_ready(tab)
    assert browser.text(tab, PEAK) != before_peak                   # and the result


def test_upload_a_malformed_file_and_an_inputs_table(tab, tmp_path):
    upload = tab.locator(".upload input[type=file]").first
    upload.set_input_files(files=[{"name": "bad.csv", "mimeType": "text/csv",
                                   "buffer": b"time_s,weight_share\n0,0\n0.1,half\n0.2,1\n"}])
    message = browser.wait_changed(tab, ERROR, None)
    assert "bad.csv, line 3, column 'weight_share'" in message
    before = browser.text(tab, PEAK)
    rows = "".join(f"{0.75 * k / 50!r},{min(1.0, 4 * k / 50) * min(1.0, 4 * (1 - k / 50)):.4f}\n" for k in range(51))
    upload.set_input_files(files=[{"name": "share.csv", "mimeType": "text/csv",
                                   "buffer": ("time_s,weight_share\n" + rows).encode()}])
    browser.wait_changed(tab, PEAK, before)
    assert browser.text(tab, ERROR) is None
    tab.locator(".case button", has_text="walk").first.click()
    browser.wait_changed(tab, "#studio-ok", None)


def test_the_downloaded_preset_resimulates_to_the_shown_peak(tab, tmp_path):
    with tab.expect_download() as info:
        tab.locator(".download-toml").first.click()
    path = tmp_path / "design.toml"
    info.value.save_as(path)
    peak = footsim.simulate("walk", params=path).summary["peak_contact_force_N"]
    assert f"{peak:.1f}" == browser.text(tab, PEAK)


def test_two_tabs_are_independent(context, tab):
    other = context.new_page()
    other.goto(context.studio_url)
    browser.wait_ready(other)
    assert field(other, "K_theta").input_value() == "738.0" and field(tab, "K_theta").input_value() == "500.0"
    assert "baseline 1" not in browser.text(other, "table.summary")
    assert "baseline 1" in browser.text(tab, "table.summary")
    other.close()


def test_a_small_survey_and_a_short_design_run_to_the_end(tab):
    tab.locator(".bk-tab", has_text="survey").first.click()
    samples = tab.locator(".survey-samples input").first
    samples.fill("4")
    samples.press("Enter")
    tab.locator(".start-survey button").first.click()
    tab.locator(".bk-tab", has_text="design").first.click()
    tab.locator(".design-vary input").first.fill("K_T, E")
    for name, value in (("maxiter", "2"), ("popsize", "2")):
        tab.locator(f".design-{name} input").first.fill(value)
        tab.locator(f".design-{name} input").first.press("Enter")
    tab.locator(".start-design button").first.click()
    tab.wait_for_function(f"() => ({browser._DEEP})('#design-result') !== null", polling=200, timeout=300_000)
    assert "pinned as design" in browser.text(tab, "#design-result")
    tab.locator(".bk-tab", has_text="survey").first.click()
    tab.wait_for_function(f"() => ({browser._DEEP})('#status-survey')?.startsWith('done')", polling=200,
                          timeout=300_000)
    assert tab.evaluate("() => Bokeh.documents[0].get_model_by_name('sobol') !== null")
    tab.locator(".bk-tab", has_text="results").first.click()
    browser.wait_ready(tab)
    assert "design 2 (dashed)" in browser.text(tab, "table.summary")
