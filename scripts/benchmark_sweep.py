"""Time a 50 x 50 sweep of the paper's three policies on the paper preset (target: under 10 s).

    python scripts/benchmark_sweep.py [--repeats 5]

Rows: the sweep engine (sla.max_latency x weights.beta, 2,500 points), the same with
regret against the offline optimum at every point, and the whole CLI command
(`python -m scaling_plane sweep ...`, process start and CSV writing included) and the
dashboard's What if page (AppTest: press Run sweep and wait for the figures, progress
bar updates included). For
scale, one full `simulate()` of the preset (per-step tables, no regret) times 2,500,
which is what a sweep built on it would cost. Each figure is the median of the
repeats; the machine is shared, so compare ratios within one run.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from scaling_plane import load_preset, simulate  # noqa: E402
from scaling_plane.analysis.sweep import Axis, SweepSpec, run_sweep  # noqa: E402
from scripts.benchmark import median_time  # noqa: E402  (one timing rule for every benchmark)

X = ("sla.max_latency", 6.6, 26.4)
Y = ("weights.beta", 9.3, 37.2)


def dashboard_sweep(repeats: int) -> float:
    """Median time of the What if page's 50 x 50 sweep, from pressing Run sweep to the figures."""
    from streamlit.testing.v1 import AppTest

    times = []
    for _ in range(repeats):
        at = AppTest.from_file(str(ROOT / "scaling_plane" / "ui" / "app.py"), default_timeout=120)
        at.run()
        at.switch_page(str(ROOT / "pages" / "whatif.py")).run()
        at.toggle(key="sweep_two").set_value(True).run()
        at.number_input(key="sweep_x_points").set_value(50).run()
        at.number_input(key="sweep_y_points").set_value(50).run()
        button = next(b for b in at.button if b.label == "Run sweep")
        t0 = time.perf_counter()
        button.click().run()
        times.append(time.perf_counter() - t0)
        assert not at.exception and len(at.get("plotly_chart")) == 2, "the sweep did not draw its figures"
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    paper = load_preset("paper")
    axes = dict(x=Axis(parameter=X[0], low=X[1], high=X[2], points=50),
                y=Axis(parameter=Y[0], low=Y[1], high=Y[2], points=50))
    plain, with_regret = SweepSpec(**axes), SweepSpec(**axes, regret=True)
    run_sweep(paper, SweepSpec(x=axes["x"], regret=True))  # warm up (imports, the optimum's kernels)
    rows = {
        "sweep engine, 3 policies": median_time(lambda: run_sweep(paper, plain), args.repeats),
        "sweep engine, 3 policies + regret": median_time(lambda: run_sweep(paper, with_regret), args.repeats),
    }
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "scaling_plane", "sweep", "--x", f"{X[0]}={X[1]}:{X[2]}:50",
                   "--y", f"{Y[0]}={Y[1]}:{Y[2]}:50", "--out", str(Path(tmp) / "sweep.csv")]
        rows["CLI command, 3 policies"] = median_time(
            lambda: subprocess.run(command, cwd=ROOT, check=True), max(3, args.repeats // 2))
    rows["dashboard What if page, 3 policies"] = dashboard_sweep(max(3, args.repeats // 2))
    one = median_time(lambda: simulate(paper, regret_against_optimum=False), args.repeats * 40)
    rows["2,500 x simulate() (for scale)"] = one * 2500
    print(f"50 x 50 sweep ({X[0]} x {Y[0]}) on the paper preset, median of {args.repeats} runs, seconds\n")
    print("| what | seconds |")
    print("|---|---:|")
    for name, seconds in rows.items():
        print(f"| {name} | {seconds:.2f} |")


if __name__ == "__main__":
    main()
