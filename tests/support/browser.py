"""Helpers of the browser tests: open a page, wait for its rerun, read its charts, find the server's workers."""

import time
from pathlib import Path

from tests.support.paths import ROOT

SHOTS = ROOT / "test-artifacts" / "screenshots"


def open_page(page, url: str, path: str = ""):
    page.goto(f"{url}/{path}")
    page.wait_for_selector("[data-testid=stSidebar]", timeout=30000)
    page.wait_for_selector(".js-plotly-plot, [data-testid=stDownloadButton]", timeout=30000)
    wait_idle(page)


def wait_idle(page):
    """Until Streamlit has finished its rerun (the running indicator is gone)."""
    page.wait_for_timeout(300)
    page.wait_for_function("() => !document.querySelector('[data-testid=stStatusWidget]')", timeout=30000)


def no_exception(page):
    assert page.locator("[data-testid=stException]").count() == 0


def chart(page, stem):
    # .first: while a rerun swaps a chart, the old and the new one briefly coexist
    return page.locator(f".st-key-chart-{stem} .js-plotly-plot").first


def trace_names(page, stem):
    """The trace names of a drawn chart, once plotly has given it its data (a chart swapped in by
    a rerun has none for a moment)."""
    return page.wait_for_function(
        "(s) => { const el = document.querySelector(`.st-key-chart-${s} .js-plotly-plot`);"
        " return el && el.data ? [...el.data].map(d => d.name) : null; }", arg=stem, timeout=30000).json_value()


def _children(pid: int) -> list[int]:
    kids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid and fields[0] != "Z":
            kids.append(int(stat.parent.name))
    return kids


def workers(server_pid: int) -> list[int]:
    """The server's worker processes: the children of its fork server (analysis.jobs)."""
    found = []
    for child in _children(server_pid):
        try:
            command = Path(f"/proc/{child}/cmdline").read_bytes()
        except OSError:
            continue
        if b"forkserver" in command:
            found += _children(child)
    return found


def until(condition, timeout: float = 60.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.2)
    return condition()
