"""Time the command line's start-up: `simulate --preset paper` against importing its libraries.

    python scripts/benchmark_startup.py [--repeats 9]

Rows, each a fresh process, median of the repeats, the commands taken in turn within each
repeat (the machine is shared: compare ratios within one run), in wall seconds and in CPU
seconds (user and system time of the process: less moved by other work on the machine than
the wall clock, which waits for the core too): `python -c "import numpy, pandas, pydantic"`
(the floor: the libraries the model is written in), `python -m scaling_plane simulate --preset paper` with and
without `--no-regret`, and in a fresh process what the compiled policy kernels cost the
first time they are used (importing numba and loading their cached machine code), which
sets policies.base.KERNELS_LOAD_SECONDS.

Every process runs with compiled bytecode, as an installed package has it (pip compiles it
on install; an editable install writes it on first use): this machine sets
PYTHONDONTWRITEBYTECODE, which would otherwise recompile the package's modules on every start,
so the commands run with it unset and a temporary PYTHONPYCACHEPREFIX (the bytecode goes there,
not into the package), warmed once before timing.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

FLOOR = [sys.executable, "-c", "import numpy, pandas, pydantic"]
SIMULATE = [sys.executable, "-m", "scaling_plane", "simulate", "--preset", "paper"]
KERNELS = """
import time
import numpy as np
from scaling_plane import POLICIES, Plane, load_preset
plane = Plane(load_preset("paper"))
x = np.asarray(plane.scenario.workload.intensities)
t0 = time.perf_counter()
from scaling_plane.policies import _kernels
t1 = time.perf_counter()
for key in ("diagonal", "lookahead", "hpa", "vpa", "spanner_linear", "peak"):
    POLICIES[key].run_compiled(plane, x, 0)
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


_PYCACHE = tempfile.mkdtemp(prefix="scaling-plane-pycache-")
ENV = {**{k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}, "PYTHONPYCACHEPREFIX": _PYCACHE}


def run(command: list[str]) -> tuple[float, float]:
    """Wall seconds and CPU seconds (user and system, every thread) of one fresh process."""
    before, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, env=ENV)
    wall, after = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    run(FLOOR)  # warm the file cache and write the bytecode
    run(SIMULATE)
    commands = {"python -c 'import numpy, pandas, pydantic'": FLOOR, "simulate --preset paper": SIMULATE,
                "simulate --preset paper --no-regret": [*SIMULATE, "--no-regret"]}
    times = {name: [] for name in commands}
    for _ in range(args.repeats):  # interleaved, so that a change in the machine's load hits every row alike
        for name, command in commands.items():
            times[name].append(run(command))
    rows = {name: (statistics.median(w for w, _ in ts), statistics.median(c for _, c in ts)) for name, ts in times.items()}
    kernels = []
    for _ in range(args.repeats):
        out = subprocess.run([sys.executable, "-c", KERNELS], cwd=ROOT, check=True, capture_output=True, text=True,
                             env=ENV)
        kernels.append(tuple(float(v) for v in out.stdout.split()))
    kernels.sort(key=sum)
    floor = rows["python -c 'import numpy, pandas, pydantic'"]  # (wall, CPU)
    print(f"median of {args.repeats} fresh processes, seconds\n")
    print("| what | seconds | against the floor | CPU seconds | against the floor |")
    print("|---|---:|---:|---:|---:|")
    for name, (wall, cpu) in rows.items():
        print(f"| {name} | {wall:.3f} | {wall / floor[0]:.2f}x | {cpu:.3f} | {cpu / floor[1]:.2f}x |")
    numba_import, first_calls = kernels[len(kernels) // 2]
    print(f"\nthe kernels in a fresh process: importing numba and the kernels {numba_import:.2f} s, "
          f"first call of six kernels (loading their cache) {first_calls:.2f} s")


if __name__ == "__main__":
    main()
