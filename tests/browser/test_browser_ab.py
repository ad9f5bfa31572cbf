"""End to end: the A/B page in the real `streamlit run app.py` and a real headless Chromium."""

from __future__ import annotations

import pandas as pd
from playwright.sync_api import expect

from scaling_plane import (
    load_preset,
    simulate,
)
from tests.support.browser import SHOTS, chart, no_exception, open_page, trace_names, wait_idle

TABLE_ROWS = """() => [...document.querySelectorAll('[data-testid=stMain] [data-testid=stDataFrame] table tr')]
    .map(tr => [...tr.querySelectorAll('th,td')].map(c => c.innerText))"""


def violations(scenario, key: str) -> int:
    return simulate(scenario)[key].summary["sla_violations"]


def violations_row(page) -> list[str]:
    """The delta table's 'SLA violations' row as the grid holds it: the metric, then A, B, Δ per policy."""
    rows = page.evaluate(TABLE_ROWS)
    found = [r for r in rows if r and r[0] == "SLA violations"]
    return found[0] if found else []


def test_pin_change_a_sidebar_control_and_see_b_against_a(server, page):
    open_page(page, server, "compare")
    expect(page.locator("h1").first).to_contain_text("A/B")
    page.get_by_role("button", name="Pin the current scenario as A").click()
    wait_idle(page)
    expect(chart(page, "ab_latency_over_time")).to_be_visible(timeout=30000)
    a = load_preset()
    before = violations(a, "diagonal")
    page.wait_for_function(f"() => ({TABLE_ROWS})().some(r => r[0] === 'SLA violations')", timeout=20000)
    assert violations_row(page)[1:4] == [str(before), str(before), "0"]  # DiagonalScale: B is still A

    thumb = page.locator("[data-testid=stSidebar] [data-testid=stSlider]").filter(has_text="Max latency").get_by_role("slider")
    thumb.focus()
    page.keyboard.press("Home")  # the slider's minimum, 0.1: nothing meets that latency
    wait_idle(page)
    expect(page.get_by_text("sla.max_latency 13.2")).to_be_visible(timeout=20000)
    after = violations(a.updated(sla={**a.sla.model_dump(), "max_latency": 0.1}), "diagonal")
    assert after > before
    expected = [str(before), str(after)]
    page.wait_for_function(  # the table follows once its rerun lands
        f"(e) => ({TABLE_ROWS})().some(r => r[0] === 'SLA violations' && r[1] === e[0] && r[2] === e[1])",
        arg=expected, timeout=20000)
    assert violations_row(page)[1:4] == [str(before), str(after), str(after - before)]  # the grid holds B - A

    with page.expect_download() as info:
        page.get_by_role("button", name="Summary deltas CSV").click()
    csv = pd.read_csv(info.value.path()).set_index("policy")
    assert csv.loc["diagonal", "sla_violations_delta"] == after - before
    assert list(csv.index) == ["diagonal", "horizontal", "vertical"]

    wait_idle(page)
    names = trace_names(page, "ab_latency_over_time")
    assert {"A: DiagonalScale", "B: DiagonalScale", "A: Vertical-only", "B: Vertical-only"} <= set(names)
    legend = chart(page, "ab_latency_over_time").locator(".legendtext").all_text_contents()
    assert "A: DiagonalScale" in legend and "B: DiagonalScale" in legend
    expect(chart(page, "ab_latency_over_time")).to_contain_text("A: max latency 13.2")
    no_exception(page)
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.set_viewport_size({"width": 1280, "height": 2000})
    page.wait_for_timeout(800)
    page.screenshot(path=str(SHOTS / "ab.png"))
