"""The real server under heavy runs: two sessions computing the largest scenario in worker
processes, and a third session's rerun still comes back while they run; Cancel ends the workers."""

from __future__ import annotations

from urllib.parse import urlencode

from playwright.sync_api import expect

from tests.support.browser import chart, no_exception, open_page, until, wait_idle, workers
from tests.support.scenarios import WORST_LINK

VIEWPORT = {"width": 1280, "height": 800}


def test_two_heavy_sessions_leave_a_third_sessions_rerun_responsive(server, real_server, browser):
    contexts = [browser.new_context(viewport=VIEWPORT) for _ in range(3)]
    heavy, third = [c.new_page() for c in contexts[:2]], contexts[2].new_page()
    try:
        for pg in heavy:
            pg.goto(f"{server}/?{urlencode(WORST_LINK)}")
            expect(pg.get_by_text("is a large scenario")).to_be_visible(timeout=60000)  # the estimate, at once
            assert pg.locator("[data-testid=stProgress]").count() == 0  # nothing runs before the click
            pg.get_by_role("button", name="Run").click()
            expect(pg.locator("[data-testid=stProgress]")).to_be_visible(timeout=60000)
        assert until(lambda: len(workers(real_server.pid)) == 2), workers(real_server.pid)  # both cores busy

        open_page(third, server, "policies")
        thumb = third.locator("[data-testid=stSidebar] [data-testid=stSlider]").filter(
            has_text="Max latency").get_by_role("slider")
        thumb.focus()
        third.keyboard.press("Home")
        wait_idle(third)
        expect(chart(third, "latency_over_time")).to_contain_text("max latency 0.1", timeout=120000)
        no_exception(third)

        # the heavy runs were still going while the third session's rerun came back
        assert len(workers(real_server.pid)) == 2
        for pg in heavy:
            expect(pg.locator("[data-testid=stProgress]")).to_be_visible()
            pg.get_by_role("button", name="Cancel").click()
        assert until(lambda: workers(real_server.pid) == []), workers(real_server.pid)  # Cancel ended them
        for pg in heavy:
            expect(pg.get_by_role("button", name="Run")).to_be_visible(timeout=30000)
            no_exception(pg)
    finally:
        for c in contexts:
            c.close()
