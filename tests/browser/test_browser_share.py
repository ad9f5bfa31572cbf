"""Shareable links end to end: the real `streamlit run app.py` in Debian's headless Chromium."""
# ruff: noqa: F401, F811 (test_browser's fixtures, imported so pytest finds them, are the tests' arguments)

from playwright.sync_api import expect

from tests.support.browser import SHOTS, no_exception, open_page, wait_idle


def max_latency(page):
    """The value the sidebar's Max latency slider shows."""
    return page.locator("[data-testid=stSidebar] [data-testid=stSlider]").filter(has_text="Max latency")


def test_a_link_survives_a_page_change_and_a_reload(server, page):
    open_page(page, server, "?preset=paper&sla.max_latency=8")
    expect(max_latency(page).get_by_test_id("stSliderThumbValue")).to_have_text("8.00")
    assert page.url == f"{server}/?preset=paper&sla.max_latency=8.0"  # written back in the app's own form

    page.locator("[data-testid=stSidebarNav] a").filter(has_text="Policies").click()
    wait_idle(page)
    expect(page.locator(".st-key-chart-latency_over_time")).to_contain_text("max latency 8", timeout=20000)
    expect(page).to_have_url(f"{server}/policies?preset=paper&sla.max_latency=8.0")

    page.reload()
    page.wait_for_selector(".js-plotly-plot", timeout=30000)
    wait_idle(page)
    expect(max_latency(page).get_by_test_id("stSliderThumbValue")).to_have_text("8.00")
    expect(page).to_have_url(f"{server}/policies?preset=paper&sla.max_latency=8.0")
    no_exception(page)


def test_an_edit_in_the_browser_opens_the_same_view_elsewhere(server, page, browser):
    open_page(page, server)
    expect(page).to_have_url(f"{server}/?preset=paper")
    max_latency(page).get_by_role("slider").focus()
    page.keyboard.press("Home")  # the slider's minimum
    wait_idle(page)
    expect(page).to_have_url(f"{server}/?preset=paper&sla.max_latency=0.1")

    colleague = browser.new_context(viewport={"width": 1280, "height": 800})
    try:
        theirs = colleague.new_page()
        open_page(theirs, server, page.url.removeprefix(f"{server}/"))
        expect(max_latency(theirs).get_by_test_id("stSliderThumbValue")).to_have_text("0.10")
        expect(theirs).to_have_url(page.url)
        no_exception(theirs)
    finally:
        colleague.close()


def test_a_bad_link_says_why(server, page):
    open_page(page, server, "?preset=paper&sla.max_latency=-1")
    alert = page.locator("[data-testid=stSidebar] [data-testid=stAlert]").first
    expect(alert).to_contain_text(
        "This link's scenario could not be opened: sla.max_latency: must be > 0 (got -1). Showing the paper preset instead.")
    expect(page).to_have_url(f"{server}/?preset=paper")
    SHOTS.mkdir(parents=True, exist_ok=True)
    page.locator("[data-testid=stSidebar]").screenshot(path=str(SHOTS / "share-bad-link.png"))
