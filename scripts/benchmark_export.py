"""How long drawing holds the dashboard server's interpreter: exports and long runs.

    python scripts/benchmark_export.py [--repeats 3]

Rows, each the median of the repeats:

- every dashboard figure of the paper preset rendered to PNG by kaleido (its browser session
  started before timing): wall time, and the CPU time of this whole process (every thread, so
  kaleido's own thread too). The difference is Chromium's work, in its own processes: while
  it renders, the interpreter is free for other sessions.
- every dashboard figure's spec of three policies over a 20,000- and a 100,000-step
  generated trace, encoded to JSON as `st.plotly_chart` does (plotly's encoder): what a page
  of a long run costs the server to draw (its time series are drawn span by span,
  figures.spans.LINE_SPANS), with the JSON's size.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from plotly.io.json import to_json_plotly  # noqa: E402

from scaling_plane import Plane, load_preset, simulate  # noqa: E402
from scaling_plane import figures as F  # noqa: E402
from scaling_plane.figures import export  # noqa: E402
from scaling_plane.model.scenario import Source  # noqa: E402
from scaling_plane.model.traces import Diurnal, generate  # noqa: E402


def timed(fn) -> tuple[float, float]:
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    s = load_preset("paper")
    plane = Plane(s)
    runs = simulate(s, plane=plane)
    export.figure_bytes(F.build_figure("cost_heatmap", plane, runs, still=True), "png")  # start kaleido's browser

    def pngs() -> None:
        for stem in F.DASHBOARD_FIGURES:
            export.figure_bytes(F.build_figure(stem, plane, runs, style="web", still=True), "png", style="web")

    png = [timed(pngs) for _ in range(args.repeats)]
    print(f"median of {args.repeats} runs\n")
    print("| what | wall | CPU of this process (every thread) |")
    print("|---|---:|---:|")
    print(f"| all {len(F.DASHBOARD_FIGURES)} dashboard figures of the paper preset as PNG (kaleido) "
          f"| {statistics.median(w for w, _ in png):.2f} s | {statistics.median(c for _, c in png):.2f} s |")
    for steps in (20_000, 100_000):
        spec = Diurnal(steps=steps, mean=100, amplitude=60, noise=5, seed=0)
        long = load_preset("paper").with_trace(generate(spec), Source.generated(spec))
        long_plane = Plane(long)
        long_runs = simulate(long, plane=long_plane)

        def draw(plane=long_plane, runs=long_runs) -> int:
            return sum(len(to_json_plotly(F.figure_spec(stem, plane, runs))) for stem in F.DASHBOARD_FIGURES)

        drawn = [timed(draw) for _ in range(args.repeats)]
        size = draw()
        print(f"| every dashboard figure's spec, 3 policies x {steps:,} steps, to JSON ({size / 1e6:.1f} MB) "
              f"| {statistics.median(w for w, _ in drawn):.2f} s | {statistics.median(c for _, c in drawn):.2f} s |")


if __name__ == "__main__":
    main()
