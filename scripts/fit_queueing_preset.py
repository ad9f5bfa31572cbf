"""Search for the "queueing" preset: an M/M/c scenario whose trade-offs are real.

Usage::

    python scripts/fit_queueing_preset.py [--seed N] [--evals N] [--write]

The paper preset came out flat for what-if questions (a front of one or two points when
sweeping the objective weights or the latency limit). This seeded search looks for
coefficients, weights and an SLA under which, with M/M/c latency (one server per node),
the AWS m6i tiers and a noisy diurnal trace,

* DiagonalScale's front of average cost against SLA violations over a 10 x 10 sweep of
  weights.beta (BETA_RANGE x the preset's beta) and sla.max_latency (LATENCY_RANGE x the
  preset's limit) has as many distinct non-dominated points as possible (at least
  MIN_FRONT),
* the weights change the configurations DiagonalScale picks: at the preset's latency limit,
  the ten values of beta give at least MIN_PICKS different most-used configurations,
* every policy compared starts feasible (the start configuration, and each policy's first
  step, meet the SLA at step 0),
* DiagonalScale itself violates on some steps but not most (a trade-off, not a failure).

What is fixed: tiers (the price sheet aws-m6i, docs/price-sheets.md), node counts, the
trace generator (TRACE: a daily swing with noise of 30, so load can rise by more than half
in one step), read ratio and ops per intensity, the policies compared, and a provisioning
delay of one step for a node-count or tier change. Without the delay a local search always
finds a feasible neighbour in time and no setting ever violates, so the front is one point:
the delay is what makes running lean risky, and cost worth trading against violations.
What is searched: the ten surface coefficients, alpha, beta, gamma, delta, max_latency,
throughput_buffer and the start configuration (one of those feasible at the first step),
each from a range in SPACE (log-uniform
where the range spans a factor of ten or more). Random search, then a hill climb from the
best few, all from one seed: the same seed and evaluations give the same preset.
docs/presets/queueing.md gives the result and how it was found.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from scaling_plane.analysis import sweep as sw  # noqa: E402
from scaling_plane.data import price_sheets  # noqa: E402
from scaling_plane.model.scenario import Scenario, Source  # noqa: E402
from scaling_plane.model.surfaces import Plane  # noqa: E402
from scaling_plane.model.traces import Diurnal  # noqa: E402

PRESET_PATH = ROOT / "scaling_plane" / "data" / "presets" / "queueing.json"
NODE_COUNTS = [1, 2, 3, 4, 6, 8, 12]
TRACE = {"kind": "diurnal", "steps": 96, "mean": 100.0, "amplitude": 60.0, "period": 48.0, "noise": 30.0, "seed": 7}
COMPARE = ["diagonal", "horizontal", "vertical", "lookahead_oracle", "optimum"]
BETA_RANGE = (0.25, 4.0)
LATENCY_RANGE = (0.6, 2.0)
POINTS = 10
MIN_FRONT = 5
MIN_PICKS = 3
# name: (low, high, log scale)
SPACE = {
    "a": (0.5, 20.0, True), "b": (0.0, 8.0, False), "c": (0.0, 4.0, False), "d": (0.0, 4.0, False),
    "eta": (0.0, 3.0, False), "mu": (0.0, 2.0, False), "theta": (0.3, 1.5, False),
    "kappa": (300.0, 3000.0, True), "omega": (0.02, 0.5, True), "rho": (0.0, 4.0, False),
    "alpha": (1.0, 20.0, True), "beta": (2.0, 40.0, True), "gamma": (0.0, 4.0, False), "delta": (0.0, 0.002, False),
    "max_latency": (3.0, 40.0, True), "throughput_buffer": (1.0, 1.3, False),
}
SIGNIFICANT = 3  # digits kept in the preset file


def rounded(v: float) -> float:
    return float(f"{v:.{SIGNIFICANT}g}") if v else 0.0


def sample(rng: np.random.Generator) -> dict:
    cand = {}
    for name, (lo, hi, log) in SPACE.items():
        cand[name] = rounded(math.exp(rng.uniform(math.log(lo), math.log(hi))) if log else rng.uniform(lo, hi))
    cand["start"] = int(rng.integers(len(NODE_COUNTS) * 5))
    return cand


def perturb(cand: dict, rng: np.random.Generator, scale: float = 0.15) -> dict:
    new = dict(cand)
    for name in rng.choice(list(SPACE), size=3, replace=False):
        lo, hi, log = SPACE[name]
        if log:
            v = math.exp(math.log(cand[name]) + rng.normal(0, scale * math.log(hi / lo)))
        else:
            v = cand[name] + rng.normal(0, scale * (hi - lo))
        new[name] = rounded(min(max(v, lo), hi))
    if rng.random() < 0.2:
        new["start"] = int(rng.integers(len(NODE_COUNTS) * 5))
    return new


def scenario_of(cand: dict) -> Scenario:
    tiers = price_sheets.tiers("aws-m6i")
    i, j = divmod(start_of(cand), len(tiers))
    coefficients = {k: cand[k] for k in ("a", "b", "c", "d", "eta", "mu", "theta", "kappa", "omega", "rho")}
    data = {
        "name": "queueing",
        "node_counts": NODE_COUNTS,
        "tiers": [t.model_dump() for t in tiers],
        "coefficients": coefficients,
        "weights": {k: cand[k] for k in ("alpha", "beta", "gamma", "delta")},
        "sla": {"max_latency": cand["max_latency"], "throughput_buffer": cand["throughput_buffer"]},
        "latency_model": "mmc",
        "workload": {"read_ratio": 0.8, "throughput_per_intensity": 100},
        "control": {"start_nodes": NODE_COUNTS[i], "start_tier": tiers[j].name, "node_move_penalty": 1,
                    "tier_move_penalty": 1, "horizontal_delay": 1, "vertical_delay": 1},
        "policies": {"compare": COMPARE, "lookahead_depth": 3, "step_minutes": 15},
        "provenance": {"trace": Source.generated(Diurnal(**TRACE)).model_dump(),
                       "tiers": Source(**price_sheets.source("aws-m6i")).model_dump(),
                       "coefficients": {"kind": "preset", "name": "queueing",
                                        "detail": "seeded search, scripts/fit_queueing_preset.py (docs/presets/queueing.md)"}},
    }
    return Scenario.model_validate(data)


def start_of(cand: dict) -> int:
    """The start configuration: of those feasible at the trace's first step (in cost order), the
    one cand["start"] points at (modulo their number); the cheapest overall if none is."""
    if "start_config" in cand:
        return cand["start_config"]
    probe = dict(cand, start_config=0)
    plane = Plane(scenario_of(probe))
    order = plane.flat_order
    ok = order[plane.at(plane.scenario.workload.intensities[0]).feasible.ravel()[order]]
    return int(ok[cand["start"] % len(ok)]) if len(ok) else int(order[0])


def axes(scenario: Scenario) -> tuple[str, str]:
    """The two sweep axes of the story, as on the command line."""
    b, lat = scenario.weights.beta, scenario.sla.max_latency
    return (f"weights.beta={b * BETA_RANGE[0]:g}:{b * BETA_RANGE[1]:g}:{POINTS}",
            f"sla.max_latency={lat * LATENCY_RANGE[0]:g}:{lat * LATENCY_RANGE[1]:g}:{POINTS}")


def front(frame) -> list[tuple[float, int]]:
    """DiagonalScale's distinct non-dominated (average cost, SLA violations) points."""
    rows = frame[frame.policy == "diagonal"]
    keep = sw.pareto_mask(rows["avg_cost"], rows["sla_violations"])
    return sorted({(round(float(c), 6), int(v)) for c, v in zip(rows["avg_cost"][keep], rows["sla_violations"][keep])})


def most_used(scenario: Scenario, beta: float) -> int:
    s = scenario.updated(weights={**scenario.weights.model_dump(), "beta": beta})
    from scaling_plane.analysis.simulate import simulate
    from scaling_plane.policies.local_search import DIAGONAL

    states = simulate(s, policies=[DIAGONAL], regret_against_optimum=False)["diagonal"].states
    return int(np.bincount(states).argmax())


def evaluate(cand: dict) -> tuple[float, dict]:
    """(score to minimise, what was measured); a failed constraint adds 1000 and more."""
    try:
        scenario = scenario_of(cand)
    except Exception:
        return math.inf, {}
    from scaling_plane.analysis.simulate import simulate
    from scaling_plane.policies.catalog import selected_policies

    runs = simulate(scenario, policies=selected_policies(scenario), regret_against_optimum=False)
    first = {k: bool(r.steps["latency_violation"].iloc[0] or r.steps["throughput_violation"].iloc[0])
             for k, r in runs.items()}
    d = runs["diagonal"].summary["sla_violations"]
    steps = len(scenario.workload.intensities)
    fails = sum(first.values()) + max(0, d - steps // 3) / 10
    if fails:
        return 1000 + 10 * fails, {"first_step_violations": first, "diagonal_violations": d}
    x, y = axes(scenario)
    result = sw.sweep(scenario, x, y, policies=("diagonal",))
    pts = front(result.frame)
    betas = result.spec.x.values
    picks = len({most_used(scenario, float(b)) for b in betas})
    score = -len(pts) - 0.5 * min(picks, 6) + 0.1 * d  # a long front, many picks, few violations at the preset
    if len(pts) < MIN_FRONT or picks < MIN_PICKS:
        score += 100
    return score, {"front": pts, "picks": picks, "diagonal_violations": d}


def search(seed: int, evals: int, log=print) -> tuple[float, dict, dict]:
    rng = np.random.default_rng(seed)
    n_random = evals // 2
    ranked = []
    t0 = time.perf_counter()
    for _ in range(n_random):
        cand = sample(rng)
        score, info = evaluate(cand)
        ranked.append((score, json.dumps(cand, sort_keys=True), cand, info))
    ranked.sort(key=lambda r: (r[0], r[1]))
    log(f"random phase: {n_random} scenarios in {time.perf_counter() - t0:.0f} s; best score {ranked[0][0]:.2f}")
    best = ranked[0]
    starts = ranked[:3]
    per = (evals - n_random) // len(starts)
    for score, _, cand, info in starts:
        for _ in range(per):
            new = perturb(cand, rng)
            s2, i2 = evaluate(new)
            if s2 <= score:
                cand, score, info = new, s2, i2
        if (score, json.dumps(cand, sort_keys=True)) < (best[0], best[1]):
            best = (score, json.dumps(cand, sort_keys=True), cand, info)
    log(f"local phase: {evals - n_random} scenarios; best score {best[0]:.2f} ({time.perf_counter() - t0:.0f} s in all)")
    return best[0], best[2], best[3]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=13, help="seed of the search (default %(default)s)")
    ap.add_argument("--evals", type=int, default=120, help="scenarios evaluated in total (default %(default)s, as for the preset)")
    ap.add_argument("--write", action="store_true", help=f"write the result to {PRESET_PATH.relative_to(ROOT)}")
    args = ap.parse_args(argv)
    score, cand, info = search(args.seed, args.evals)
    scenario = scenario_of(cand)
    print(f"score {score:.2f}; front {info.get('front')}; configurations picked across beta: {info.get('picks')}")
    print("sweep axes: " + " ".join(axes(scenario)))
    print("candidate: " + json.dumps(cand, sort_keys=True))
    if score >= 100:
        print("the best scenario misses the targets; not writing", file=sys.stderr)
        return 1
    if args.write:
        story = json.loads(PRESET_PATH.read_text(encoding="utf-8")) if PRESET_PATH.exists() else {}
        scenario = scenario.updated(description=story.get("description", ""), look_at=story.get("look_at", ""))
        from scripts.build_presets import compact  # the same layout as the other built presets

        PRESET_PATH.write_text(compact(scenario, trace=False), encoding="utf-8")
        print(f"wrote {PRESET_PATH.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
