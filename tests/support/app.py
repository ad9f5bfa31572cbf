"""The AppTest harness: the dashboard started the way a user starts it, and its charts read back."""

import json

from streamlit.testing.v1 import AppTest

from tests.support.paths import ROOT

# The entry `scaling-plane dashboard` runs (the root app.py calls the same run()). AppTest re-reads the
# pages/ folder beside its script at every run and so would start each run in Streamlit's older multipage
# mode (scaling_plane/ui/routing.py), which a real server leaves for good at its first st.navigation.
APP = str(ROOT / "scaling_plane" / "ui" / "app.py")
OVERVIEW, SURFACES, POLICIES, EXPORT = PAGES = [str(ROOT / "pages" / f"{n}.py") for n in ("overview", "surfaces", "policies", "export")]


def app(page=None, *, query=None, state=None, timeout=60):
    """The dashboard after its first run (with a link's `query` parameters and the `state` set before it)
    and then on `page`, with no exception; `timeout` is each run's limit in seconds."""
    at = AppTest.from_file(APP, default_timeout=timeout)
    for key, value in (query or {}).items():
        at.query_params[key] = value
    for key, value in (state or {}).items():
        at.session_state[key] = value
    at.run()
    if page:
        at.switch_page(page).run()
    assert not at.exception, [e.value for e in at.exception]
    return at


def charts(at):
    return {c.proto.id: json.loads(c.proto.spec) for c in at.get("plotly_chart")}


def chart(at, stem):
    found = [json.loads(c.proto.spec) for c in at.get("plotly_chart") if stem in c.proto.id]
    assert found, f"no chart {stem}"
    return found[0]
