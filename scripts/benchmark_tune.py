"""Time a tuning study: DiagonalScale on the paper preset, 200 trials x 50 bootstrap traces.

    python scripts/benchmark_tune.py [--trials 200] [--traces 50] [--repeats 3] [--workers 2]

Rows: one trial's evaluation (50 traces: settings applied, 50 simulations and summaries),
median of many; the whole study in-process with the study kept in memory and in a SQLite
file (the CLI's default); the same study on a LocalCluster of `--workers` processes (the
cluster's start-up timed apart). Each study is the median of --repeats runs. From the
per-evaluation time it prints what a study would take on a cluster of W workers:
trials x traces x (time per trace) / W, plus the per-trial overhead of asking and telling
measured here (with --batch at least W: a batch's trials are the work handed out at once). The machine is shared: compare ratios within one run.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import optuna  # noqa: E402

from scaling_plane import load_preset  # noqa: E402
from scaling_plane.analysis import tuning  # noqa: E402
from scaling_plane.analysis.tuning import bootstrap_set  # noqa: E402

SPACE = ["control.hysteresis=0:100", "weights.delta=0.0001:0.1:log", "control.node_move_penalty=0:20"]


def study_time(scenario, spec, traces, storage: str, mapper) -> float:
    study = tuning.load_study(spec, tuning.open_storage(storage), f"bench-{time.time_ns()}")
    began = time.perf_counter()
    tuning.optimize(scenario, spec, traces, study, mapper)
    elapsed = time.perf_counter() - began
    assert len(study.get_trials(states=(optuna.trial.TrialState.COMPLETE,))) == spec.trials
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=200)
    parser.add_argument("--traces", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    optuna.logging.set_verbosity(optuna.logging.WARNING)

    scenario = load_preset("paper")
    traces = bootstrap_set(scenario, args.traces)
    spec = tuning.TuneSpec("diagonal", tuning.parse_space(SPACE), max_violations=3, trials=args.trials, seed=0)
    data = traces.arrays()
    values = {"control.hysteresis": 30.0, "weights.delta": 0.003, "control.node_move_penalty": 5.0}
    tuning.evaluate(scenario, "diagonal", values, data)  # warm up
    runs = []
    for _ in range(max(20, args.repeats)):
        began = time.perf_counter()
        tuning.evaluate(scenario, "diagonal", values, data)
        runs.append(time.perf_counter() - began)
    per_trial = statistics.median(runs)
    print(f"one trial ({args.traces} traces): {per_trial * 1e3:.1f} ms, {per_trial / args.traces * 1e3:.3f} ms per trace")

    memory = statistics.median(study_time(scenario, spec, traces, "memory", tuning.serial_map)
                               for _ in range(args.repeats))
    with tempfile.TemporaryDirectory() as folder:
        sqlite = statistics.median(study_time(scenario, spec, traces, f"sqlite:///{folder}/s{i}.db", tuning.serial_map)
                                   for i in range(args.repeats))
    print(f"study in-process, {args.trials} x {args.traces}: {memory:.2f} s (memory storage), {sqlite:.2f} s (SQLite)")

    began = time.perf_counter()
    client = tuning.connect_dask(None, workers=args.workers)
    started = time.perf_counter() - began
    try:
        client.run(lambda: os.getpid())
        cluster = statistics.median(study_time(scenario, spec, traces, "memory", tuning.dask_map(client))
                                    for _ in range(args.repeats))
    finally:
        tuning.close_dask(client)
    print(f"study on a {args.workers}-worker LocalCluster: {cluster:.2f} s (memory storage; cluster start-up {started:.2f} s)")

    overhead = max(0.0, memory / args.trials - per_trial)  # asking, sampling and telling, per trial
    print(f"per-trial overhead in-process (sampling, telling): {overhead * 1e3:.1f} ms, averaged over {args.trials} "
          "trials (TPE's work per trial grows with the study, so for larger studies the figures below are lower bounds)")
    for workers in (8, 32, 128):
        for trials, n in ((200, 50), (2000, 200)):
            compute = trials * n * per_trial / args.traces / workers
            print(f"cluster of {workers} workers, {trials} trials x {n} traces: about "
                  f"{compute + trials * overhead:.1f} s ({compute:.1f} s of simulation spread over the workers "
                  f"+ {trials * overhead:.1f} s of sampling in the one process that asks)")


if __name__ == "__main__":
    main()
