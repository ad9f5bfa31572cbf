"""A deep link as the very first request of a fresh server still runs app.py's router.

Streamlit guesses its older multipage mode from the pages/ folder beside app.py until the first
`st.navigation` of the process, and in that mode a page's URL runs the page alone
(scaling_plane/ui/routing.py). The session-wide server of the other browser tests has long
left that guess behind, so this test starts its own.
"""

from __future__ import annotations

import pytest

from scripts import serve
from tests.support.browser import no_exception, wait_idle

pytestmark = pytest.mark.server  # it starts a fresh server of its own


@pytest.fixture
def fresh_server():
    server = serve.start()
    yield server.url
    server.stop()


def test_a_page_url_as_the_first_request_shows_the_page_with_the_sidebar(fresh_server, page):
    page.goto(f"{fresh_server}/surfaces")
    page.wait_for_selector("[data-testid=stSidebar]", timeout=30000)
    page.wait_for_selector("h1", timeout=30000)
    wait_idle(page)
    assert "Surfaces over the plane" in page.locator("h1").first.text_content()
    assert page.locator("[data-testid=stSidebar]").get_by_text("Scenario", exact=True).count() == 1
    assert page.url.split("?")[0].endswith("/surfaces")
    no_exception(page)
