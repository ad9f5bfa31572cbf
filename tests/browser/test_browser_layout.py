"""Every page at 1280x800 in real Chromium, with 3 and with all 12 policies (set through the
link): no element wider than its container or cut off (tables, buttons and labels included),
no table scrolling sideways or hiding rows, every row of the summaries visible, and inside
every chart no text on other text and no chart text outside its chart (tests/support/layout_check.py).
Each page is opened once for both checks."""

from __future__ import annotations

import json
from urllib.parse import urlencode

import pytest
from playwright.sync_api import expect

from scaling_plane import POLICIES, load_preset
from scaling_plane.model.scenario import POLICY_KEYS
from tests.support.browser import SHOTS, no_exception, wait_idle
from tests.support.layout_check import MEASURE
from tests.support.layout_check import problems as chart_problems

PAGES = ["", "surfaces", "policies", "compare", "whatif", "calibrate", "export"]
TITLES = {"": "The Scaling Plane", "surfaces": "Surfaces over the plane", "policies": "Policies over the trace",
          "compare": "A/B", "whatif": "What if: sweep a parameter", "calibrate": "Calibrate the surfaces",
          "export": "Export"}
CHART_PAGES = ["", "surfaces", "policies", "compare", "whatif", "calibrate"]
"""Every page that draws charts (A/B after pinning, What if after a sweep, Calibrate after a fit;
Export draws none)."""
COUNTS = {3: load_preset().policies.compare, 12: POLICY_KEYS}

# What a reader would trip on, measured in the page: for every visible element of the main
# column (charts' and formulas' insides excepted), its box inside its container's and its text not
# cut off; for every table, no sideways or vertical scrolling. Hidden check boxes and radio inputs,
# a slider's value label above its thumb and the dataframes' own canvases are not layout.
PROBLEMS = r"""() => {
  const main = document.querySelector('[data-testid=stMainBlockContainer]');
  const problems = [];
  const name = el => (el.dataset.testid || el.tagName + (el.type ? ':' + el.type : '')) + ' "' + (el.innerText || '').trim().slice(0, 40).replace(/\n/g, ' ') + '"';
  const skip = el => el.closest('.js-plotly-plot, .katex, [data-testid=stDataFrame], [data-testid=stElementToolbar], [role=tooltip], [data-testid=stSlider], .katex-display, input[type=checkbox], input[type=radio]');
  const box = el => {  // the nearest ancestor that lays out a box (display: contents has none)
    for (let p = el.parentElement; p; p = p.parentElement) {
      const r = p.getBoundingClientRect();
      if (getComputedStyle(p).display !== 'contents' && r.width > 0) return p;
    }
    return null;
  };
  const visible = el => { const r = el.getBoundingClientRect(); return r.width > 2 && r.height > 2 && el.checkVisibility(); };
  for (const el of [...main.querySelectorAll('*'), ...main.querySelectorAll('[data-testid=stDataFrame], [data-testid=stSlider]')]) {
    if ((skip(el) && !el.matches('[data-testid=stDataFrame], [data-testid=stSlider]')) || !visible(el)) continue;
    const r = el.getBoundingClientRect(), parent = box(el), pr = parent.getBoundingClientRect();
    if (r.right > pr.right + 1 || r.left < pr.left - 1)
      problems.push(`wider than its container: ${name(el)} ${Math.round(r.left)}..${Math.round(r.right)} in ${name(parent)} ${Math.round(pr.left)}..${Math.round(pr.right)}`);
    if (el.scrollWidth > el.clientWidth + 1 && getComputedStyle(el).overflowX !== 'visible')
      problems.push(`cut off or scrolls sideways: ${name(el)} ${el.scrollWidth} > ${el.clientWidth}`);
  }
  for (const sc of main.querySelectorAll('[data-testid=stDataFrame] .dvn-scroller')) {
    if (!visible(sc)) continue;
    const df = sc.closest('[data-testid=stDataFrame]');
    const table = df.querySelector('table');
    const head = table && table.rows.length ? [...table.rows[0].cells].map(c => c.textContent).join('|') : '';
    if (sc.scrollWidth > sc.clientWidth + 1) problems.push(`table scrolls sideways: ${head} ${sc.scrollWidth} > ${sc.clientWidth}`);
    if (sc.scrollHeight > sc.clientHeight + 1) problems.push(`table hides rows: ${head} ${sc.scrollHeight} > ${sc.clientHeight}`);
  }
  return problems;
}
"""

TABLE_ROWS = """(head) => [...document.querySelectorAll('[data-testid=stMain] [data-testid=stDataFrame]')]
  .map(df => df.querySelector('table')).filter(t => t && t.rows.length && t.rows[0].cells[0].textContent === head)
  .map(t => [...t.rows].slice(1).map(r => r.cells[0].textContent))"""


DRAWN = """() => {
  const main = document.querySelector('[data-testid=stMain]');
  if (!main || document.querySelector('[data-testid=stStatusWidget]')) return false;
  const shown = sel => [...main.querySelectorAll(sel)].filter(el => el.checkVisibility());
  return shown('[data-testid=stPlotlyChart]').every(c => c.querySelector('.main-svg .xtick, .main-svg .gtitle, .main-svg text'))
    && shown('[data-testid=stDataFrame]').every(df => { const t = df.querySelector('table'); return t && t.rows.length > 1; });
}"""


def link(path: str, policies) -> str:
    return f"{path}?{urlencode({'preset': 'paper', 'policies.compare': json.dumps(list(policies))})}"


def opened(page, server: str, path: str, policies):
    page.goto(f"{server}/{link(path, policies)}")
    page.wait_for_selector("[data-testid=stMain] h1", timeout=60000)
    page.wait_for_timeout(500)
    wait_idle(page)
    if path == "compare":
        page.get_by_role("button", name="Pin the current scenario as A").click()
    elif path == "whatif":
        page.get_by_role("button", name="Run sweep").click()
    elif path == "calibrate":
        page.get_by_text("Synthetic example", exact=True).click()
    if path in ("compare", "whatif", "calibrate"):
        page.wait_for_timeout(500)
        wait_idle(page)
        # a chart in a closed expander (the cassandra-aws fit on Calibrate) is there but hidden: wait for a shown one
        page.wait_for_selector("[data-testid=stMain] .js-plotly-plot:visible", timeout=120000)
    # the tables and charts draw after the script has finished: wait until every shown chart has
    # its svg and every shown table its accessible copy, then for two frames to be painted
    page.wait_for_function(DRAWN, timeout=60000)
    page.evaluate("() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
    no_exception(page)


@pytest.mark.parametrize("count", COUNTS)
@pytest.mark.parametrize("path", PAGES, ids=[p or "overview" for p in PAGES])
def test_nothing_is_cut_off_or_wider_than_its_container(server, page, path, count):
    opened(page, server, path, COUNTS[count])
    expect(page.locator("h1").first).to_contain_text(TITLES[path])
    try:
        assert page.evaluate(PROBLEMS) == []
        if path in ("", "policies"):
            summary_rows_visible(page, COUNTS[count])
        if path in CHART_PAGES:
            charts_readable(page, path)
    finally:
        # last, pass or fail: a full-page screenshot resizes the viewport, and the charts redraw
        # (for a moment without their text) on the way there and back
        SHOTS.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(SHOTS / f"layout-{path or 'overview'}-{count}.png"), full_page=True)


def charts_readable(page, path: str) -> None:
    """Inside every drawn chart no text sits on other text and no chart text leaves its chart."""
    page.wait_for_selector(".js-plotly-plot .main-svg:visible", timeout=60000)
    results = page.evaluate(MEASURE, ".js-plotly-plot")
    shown = [r for r in results if r["texts"]]
    # every chart draws its text; only Calibrate keeps one in a closed expander (the cassandra-aws fit)
    assert shown and (path == "calibrate" or len(shown) == len(results)), path
    found = chart_problems(results)
    assert not found, "\n".join(f"/{path}: {p}" for p in found)


def summary_rows_visible(page, policies) -> None:
    """The summary lists every policy, in order, with the headline columns first and nothing scrolled away."""
    page.wait_for_function(f"() => ({TABLE_ROWS})('Policy').length > 0", timeout=30000)  # its accessible copy
    labels = page.evaluate(TABLE_ROWS, "Policy")
    assert labels == [[POLICIES[k].label for k in policies]], "one summary table, every row drawn"
    header = page.evaluate("""() => [...document.querySelector('[data-testid=stMain] [data-testid=stDataFrame] table')
        .rows[0].cells].map(c => c.textContent)""")
    assert header[:4] == ["Policy", "SLA violations", "Latency viol.", "Throughput viol."]
    assert "Regret F/step" in header
    scroller = page.locator("[data-testid=stMain] [data-testid=stDataFrame] .dvn-scroller").first
    assert scroller.evaluate("s => [s.scrollHeight <= s.clientHeight + 1, s.scrollWidth <= s.clientWidth + 1]") == [
        True, True]
