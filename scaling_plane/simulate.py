"""Run policies over a scenario's trace and measure what each step costs."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .policies import PAPER_POLICIES, Policy, move_kind
from .scenario import Scenario
from .surfaces import Plane

SUMMARY_KEYS = (
    "avg_latency",
    "max_latency",
    "avg_throughput",
    "avg_required_throughput",
    "avg_cost",
    "total_cost",
    "avg_objective",
    "sla_violations",
    "latency_violations",
    "throughput_violations",
    "horizontal_moves",
    "vertical_moves",
    "diagonal_moves",
)


@dataclass(frozen=True)
class PolicyRun:
    """One policy's path through the trace."""

    key: str
    label: str
    states: np.ndarray  # flat configuration index per step
    steps: pd.DataFrame
    summary: dict
    candidates: pd.DataFrame | None = None  # every candidate weighed, with its step, when asked for

    def decision(self, step: int) -> pd.DataFrame:
        """The candidates weighed for one step (requires keep_candidates)."""
        if self.candidates is None:
            raise ValueError(f"{self.label} kept no candidates; simulate with keep_candidates=True")
        return self.candidates[self.candidates["step"] == step].reset_index(drop=True)


def previous_states(states: np.ndarray, start: int) -> np.ndarray:
    """The configuration each step's decision was taken from: the start, then the path."""
    return np.concatenate([[start], states[:-1]]).astype(np.int64)


def step_records(plane: Plane, states: np.ndarray, start: int) -> pd.DataFrame:
    """The per-step metrics of a planned path (vectorized over the steps)."""
    sc = plane.scenario
    x = np.asarray(sc.workload.intensities, dtype=float)
    n_tiers = plane.shape[1]
    i, j = np.divmod(states, n_tiers)
    prev = previous_states(states, start)
    pi, pj = np.divmod(prev, n_tiers)
    flat = lambda a: a.ravel()[states]  # noqa: E731
    throughput = flat(plane.throughput)
    latency = flat(plane.latency)
    return pd.DataFrame(
        {
            "step": np.arange(len(states)),
            "intensity": x,
            "required_throughput": plane.required_throughput(x),
            "nodes": plane.node_counts[i].astype(int),
            "tier": np.array(plane.tier_names, dtype=object)[j],
            "tier_index": j,
            "latency": latency,
            "throughput": throughput,
            "cost": flat(plane.cost),
            "coordination": x * flat(plane.coordination_per_intensity),
            "objective": flat(plane.objective_static) + x * flat(plane.objective_per_intensity),
            "latency_violation": latency > sc.sla.max_latency,
            "throughput_violation": throughput < plane.capacity_needed(x),
            "move": move_kind(i - pi, j - pj),
        }
    )


def summarize(steps: pd.DataFrame) -> dict:
    col = lambda name: steps[name].to_numpy()  # noqa: E731  (numpy is much faster than pandas here)
    lat_v, thr_v, move = col("latency_violation"), col("throughput_violation"), col("move")
    latency, cost = col("latency"), col("cost")
    return {
        "avg_latency": float(latency.mean()),
        "max_latency": float(latency.max()),
        "avg_throughput": float(col("throughput").mean()),
        "avg_required_throughput": float(col("required_throughput").mean()),
        "avg_cost": float(cost.mean()),
        "total_cost": float(cost.sum()),
        "avg_objective": float(col("objective").mean()),
        "sla_violations": int(np.count_nonzero(lat_v | thr_v)),
        "latency_violations": int(np.count_nonzero(lat_v)),
        "throughput_violations": int(np.count_nonzero(thr_v)),
        "horizontal_moves": int(np.count_nonzero(move == "horizontal")),
        "vertical_moves": int(np.count_nonzero(move == "vertical")),
        "diagonal_moves": int(np.count_nonzero(move == "diagonal")),
    }


def run_policy(plane: Plane, policy: Policy, keep_candidates: bool = False) -> PolicyRun:
    sc = plane.scenario
    start = plane.index(sc.control.start_nodes, sc.control.start_tier)
    x = np.asarray(sc.workload.intensities, dtype=float)
    states = policy.plan(plane, x, start)
    steps = step_records(plane, states, start)
    candidates = None
    if keep_candidates:
        candidates = policy.explain(plane, previous_states(states, start), x)
    return PolicyRun(policy.key, policy.label, states, steps, summarize(steps), candidates)


def simulate(
    scenario: Scenario,
    policies: Iterable[Policy] = PAPER_POLICIES,
    keep_candidates: bool = False,
    plane: Plane | None = None,
) -> dict[str, PolicyRun]:
    """Run each policy over the scenario's trace; results keyed by policy key."""
    plane = plane or Plane(scenario)
    return {p.key: run_policy(plane, p, keep_candidates) for p in policies}


def summary_frame(runs: dict[str, PolicyRun]) -> pd.DataFrame:
    """One row per policy with the summary keys."""
    return pd.DataFrame([{"policy": r.key, "label": r.label, **r.summary} for r in runs.values()])
