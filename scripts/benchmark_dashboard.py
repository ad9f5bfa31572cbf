"""Measure the dashboard: server-side rerun after a slider change, first render in a
browser, and server traffic while the animation plays.

    python scripts/benchmark_dashboard.py [--repeats 7] [--reruns-only]

Reruns go through Streamlit's AppTest (the page script, the sidebar and the model,
as the server runs them, plus AppTest's own bookkeeping, so an upper bound); each
rerun moves the max-latency slider to a new value, so the scenario cache misses
every time; its wall time and its CPU time (time.process_time: every thread of this
process, so the page script and AppTest together) are reported. First render starts `streamlit run app.py` and times from navigation
until every chart of the page is drawn and the app is idle: "cold" in a new
browser context each time (empty cache, a first visit), "warm" in one context
(the static files cached, a return visit). A bare one-chart Streamlit app is
timed the same way, as the floor this machine and browser set. Times are
medians; the machine is shared, so compare ratios within one run.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from streamlit.testing.v1 import AppTest  # noqa: E402

from scaling_plane.figures.export import find_chromium  # noqa: E402
from scripts import serve  # noqa: E402  (scripts/serve.py)

PAGES = ["overview", "surfaces", "policies", "whatif", "compare", "calibrate", "export"]
BROWSER_PAGES = ["overview", "surfaces", "policies", "export"]
ENTRY = str(ROOT / "scaling_plane" / "ui" / "app.py")  # AppTest: as tests/ui/test_app.py says
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run"]


def reruns(repeats: int) -> dict[str, tuple[float, float]]:
    """Per page: median wall time and median CPU time (this process, every thread) of a rerun."""
    out = {}
    for name in PAGES:
        at = AppTest.from_file(ENTRY, default_timeout=60)
        at.run()
        at.switch_page(str(ROOT / "pages" / f"{name}.py")).run()
        wall, cpu = [], []
        for n in range(repeats + 1):
            slider = at.slider(key="sla_lat@0")
            t0, c0 = time.perf_counter(), time.process_time()
            slider.set_value(8.0 + 0.1 * n).run()
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            assert not at.exception, at.exception
        out[name] = (statistics.median(wall[1:]), statistics.median(cpu[1:]))  # the first includes warm-up
    return out


BASELINE_APP = """
import plotly.graph_objects as go
import streamlit as st
st.title("baseline")
st.download_button("x", "x")
st.plotly_chart(go.Figure(go.Scatter(y=[1, 3, 2])))
"""


def load_time(context, url: str, charts: int) -> float:
    pg = context.new_page()
    t0 = time.perf_counter()
    pg.goto(url)
    pg.wait_for_selector("[data-testid=stSidebar], h1")
    pg.wait_for_function(
        "(n) => [...document.querySelectorAll('.js-plotly-plot')].filter(e => e.querySelector('.main-svg')).length >= n"
        " && document.querySelectorAll('[data-testid=stDownloadButton]').length > 0"
        " && !document.querySelector('[data-testid=stStatusWidget]')", arg=charts, timeout=60000)
    elapsed = time.perf_counter() - t0
    pg.close()
    return elapsed


def browser(repeats: int) -> tuple[dict[str, tuple[float, float]], int, int]:
    from playwright.sync_api import sync_playwright

    expected = {"overview": 1, "surfaces": 2, "policies": 2, "export": 0, "baseline": 1}  # charts on the page
    pages = BROWSER_PAGES
    baseline_dir = Path(tempfile.mkdtemp())
    (baseline_dir / "baseline.py").write_text(BASELINE_APP)
    app, base = serve.start(ROOT / "app.py", ROOT), serve.start(baseline_dir / "baseline.py", baseline_dir)
    url, base_url = app.url, base.url
    renders: dict[str, tuple[float, float]] = {}
    try:
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path=find_chromium(), args=ARGS)
            targets = {name: f"{url}/{name if name != 'overview' else ''}" for name in pages}
            targets["baseline"] = base_url
            for name, target in targets.items():
                cold = []
                for _ in range(repeats + 1):  # a new context each time: an empty browser cache
                    ctx = b.new_context(viewport={"width": 1280, "height": 800})
                    cold.append(load_time(ctx, target, expected[name]))
                    ctx.close()
                ctx = b.new_context(viewport={"width": 1280, "height": 800})  # one context: a warm cache
                warm = [load_time(ctx, target, expected[name]) for _ in range(repeats + 1)]
                ctx.close()
                renders[name] = (statistics.median(cold[1:]), statistics.median(warm[1:]))
            # the animation: count what the browser sends the server while it plays
            ctx = b.new_context(viewport={"width": 1280, "height": 800})
            pg = ctx.new_page()
            sent: list = []
            pg.on("websocket", lambda ws: ws.on("framesent", lambda payload: sent.append(payload)))
            pg.goto(f"{url}/policies")
            pg.wait_for_selector(".st-key-chart-policy_animation .updatemenu-button")
            pg.wait_for_timeout(1500)
            before = len(sent)
            pg.locator(".st-key-chart-policy_animation .updatemenu-button").filter(has_text="Play").first.click()
            pg.wait_for_timeout(5000)
            title = pg.locator(".st-key-chart-policy_animation .gtitle").first.text_content()
            frames_seen = int(title.split(":")[0].removeprefix("Step "))
            ws_during_play = len(sent) - before
            b.close()
    finally:
        for server in (app, base):
            server.stop()
    return renders, frames_seen, ws_during_play


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--reruns-only", action="store_true", help="skip the browser measurements")
    args = ap.parse_args()
    rerun = reruns(args.repeats)
    if args.reruns_only:
        print("| page | rerun after a slider change, wall (ms) | CPU (ms) |")
        print("|---|---:|---:|")
        for name in PAGES:
            print(f"| {name} | {rerun[name][0] * 1000:,.0f} | {rerun[name][1] * 1000:,.0f} |")
        return
    renders, frames, sent = browser(max(3, args.repeats // 2))
    print("| page | rerun after a slider change, wall (ms) | CPU (ms) | first render, cold cache (s) | "
          "first render, warm cache (s) |")
    print("|---|---:|---:|---:|---:|")
    for name in PAGES:
        cold, warm = renders.get(name, (float("nan"), float("nan")))
        print(f"| {name} | {rerun[name][0] * 1000:,.0f} | {rerun[name][1] * 1000:,.0f} | {cold:.2f} | {warm:.2f} |")
    cold, warm = renders["baseline"]
    print(f"| bare one-chart Streamlit app, for scale | - | - | {cold:.2f} | {warm:.2f} |")
    print(f"\nanimation: reached step {frames} after 5 s of play; websocket messages sent meanwhile: {sent}")


if __name__ == "__main__":
    main()
