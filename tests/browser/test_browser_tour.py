"""The Tour in a real browser: a link opens step 4, clicking a cell of the plane answers it."""

from __future__ import annotations

from playwright.sync_api import expect

from scaling_plane.analysis import tour
from tests.support.browser import SHOTS, no_exception, wait_idle


def open_step(page, url, n):  # noqa: F811  (page: the fixture)
    page.goto(f"{url}/tour?tour={n}")
    page.wait_for_selector("[data-testid=stSidebar]", timeout=30000)
    expect(page.locator("h3").first).to_contain_text(f"{n}. {tour.STEPS[n - 1].title}", timeout=60000)
    page.wait_for_selector(".js-plotly-plot", timeout=30000)
    wait_idle(page)


def click_cell(page, flat: int):
    targets = page.locator(".st-key-tour_chart_3 .js-plotly-plot .scatterlayer .trace").first.locator("path.point")
    expect(targets).to_have_count(tour.STEPS[3].context().plane.nodes.size)
    targets.nth(flat).click(force=True)
    wait_idle(page)


def test_clicking_the_right_cell_answers_step_four(server, page):  # noqa: F811
    context = tour.STEPS[3].context()
    open_step(page, server, 4)
    expect(page.get_by_text("Make your prediction")).to_be_visible()
    click_cell(page, tour.STEPS[3].answer(context))
    expect(page.get_by_text("Right:").first).to_be_visible(timeout=30000)
    expect(page.get_by_text("a diagonal move").first).to_be_visible()
    no_exception(page)
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(SHOTS / "tour_step4.png"), full_page=True)


def test_clicking_a_wrong_cell_says_so_and_next_goes_on(server, page):  # noqa: F811
    context = tour.STEPS[3].context()
    open_step(page, server, 4)
    wrong = (tour.STEPS[3].answer(context) + 1) % context.plane.nodes.size
    click_cell(page, wrong)
    expect(page.get_by_text("Not quite").first).to_be_visible(timeout=30000)
    page.get_by_role("button", name="Next").click()
    expect(page.locator("h3").first).to_contain_text("5. What the optimum knows", timeout=60000)
    assert "?tour=5&" in page.url or page.url.endswith("?tour=5")
    no_exception(page)
