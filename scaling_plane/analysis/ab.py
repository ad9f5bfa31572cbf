"""A/B: the current scenario (B) against a pinned one (A), in numbers and in words.

Pure: the A/B page draws what this computes, and a notebook can use it the same way.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd

from ..model.scenario import Scenario, differences
from .metrics import METRICS, MOVE_KEYS, REGRET_KEYS, SUMMARY_KEYS
from .simulate import PolicyRun

DELTA_KEYS = (*SUMMARY_KEYS, "moves", *REGRET_KEYS)
"""The numeric summary keys compared, in this order; `moves` is the three kinds together."""
MAIN_KEYS = ("avg_latency", "avg_cost", "total_cost", "avg_objective", "sla_violations", "saturated_steps",
             "moves", "regret_objective")
"""The ones the A/B page shows."""
LOWER_IS_BETTER = frozenset(k for k in DELTA_KEYS if METRICS[k].lower_is_better)
"""Where a negative delta is an improvement (metrics.Metric.lower_is_better); the others get no verdict."""


def _with_moves(summary: pd.DataFrame) -> pd.DataFrame:
    if all(k in summary for k in MOVE_KEYS):
        summary = summary.assign(moves=summary[list(MOVE_KEYS)].sum(axis=1))
    return summary.set_index("policy")


def summary_deltas(a: pd.DataFrame, b: pd.DataFrame) -> pd.DataFrame:
    """Two `simulate.summary_frame`s side by side: one row per policy (B's, then those only
    in A) with `policy`, `label` and, for each of DELTA_KEYS either side has, `k_a`, `k_b`
    and `k_delta` = B - A.

    Wide, one row per policy, like the Policies page's summary, so one table holds every
    metric and the CSV reads the same. A policy missing on one side has NaN there and in
    its delta. Equal values differ by 0, two unbounded latencies included (inf - inf would
    be NaN); one unbounded side gives an infinite delta.
    """
    a, b = _with_moves(a), _with_moves(b)
    order = [*b.index, *[p for p in a.index if p not in b.index]]
    a, b = a.reindex(order), b.reindex(order)
    out = {"policy": order, "label": b["label"].fillna(a["label"]).to_list()}
    for k in DELTA_KEYS:
        if k not in a and k not in b:
            continue
        va = a[k].to_numpy(dtype=float) if k in a else np.full(len(order), np.nan)
        vb = b[k].to_numpy(dtype=float) if k in b else np.full(len(order), np.nan)
        with np.errstate(invalid="ignore"):
            delta = np.where(va == vb, 0.0, vb - va)
        out |= {f"{k}_a": va, f"{k}_b": vb, f"{k}_delta": delta}
    return pd.DataFrame(out)


LIST_UNITS = {"workload.intensities": "steps", "tiers": "tiers", "node_counts": "node counts"}
SHORT_LIST = 8


def _value(v: Any) -> str:
    if v is None or isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return str(v)


def _change(path: str, old: Any, new: Any) -> str:
    """One change in words; a long list (the trace) by its length, or how many items moved."""
    lists = isinstance(old, list) and isinstance(new, list)
    if lists and (max(len(old), len(new)) > SHORT_LIST or any(isinstance(x, dict) for x in old + new)):
        unit = LIST_UNITS.get(path, "items")
        if len(old) != len(new):
            return f"{path}: {len(old)} {unit} -> {len(new)} {unit}"
        moved = sum(x != y for x, y in zip(old, new))
        return f"{path} changed ({moved} of {len(old)} {unit})"
    return f"{path} {_value(old)} -> {_value(new)}"


def _expand(path: str, old: Any, new: Any):
    """Lists of named objects of the same length (the tiers) compare item by item."""
    named = lambda v: isinstance(v, list) and all(isinstance(x, dict) and "name" in x for x in v)  # noqa: E731
    if not (named(old) and named(new) and len(old) == len(new)):
        yield path, old, new
        return
    for x, y in zip(old, new):
        for key in dict.fromkeys([*x, *y]):
            if x.get(key) != y.get(key):
                yield f"{path}[{x['name']}].{key}", x.get(key), y.get(key)


def describe_changes(a: Scenario, b: Scenario, limit: int = 6) -> str:
    """What changed from A to B in one line, e.g. 'sla.max_latency 13.2 -> 8; weights.alpha 10 -> 5'.

    Provenance is left out: it records where values came from, and a changed value already
    shows. Past `limit` changes the rest are counted.
    """
    diffs = {p: v for p, v in differences(a, b).items() if not p.startswith("provenance")}
    if not diffs:
        return "only where the values came from (provenance)" if a != b else "no changes"
    parts = [_change(*item) for path, (old, new) in diffs.items() for item in _expand(path, old, new)]
    more = len(parts) - limit
    return "; ".join(parts[:limit]) + (f"; and {more} more" if more > 0 else "")


SMOOTHED = ("latency", "throughput", "required_throughput", "cost", "objective", "coordination", "utilization")
"""The per-step series a rolling view averages (the ones the time-series figures draw)."""


def rolling(runs: dict[str, PolicyRun], window: int) -> dict[str, PolicyRun]:
    """Each run with its per-step series replaced by their mean over `window` steps centred on
    each step, for reading the trend of a long trace where every step's line is a tangle.

    The violation flags stay those of each step (a figure marks the steps that break the SLA,
    on the mean's line), and a step counts as saturated when its window holds a saturated
    step, whose latency is unbounded, so that the mean is too.
    """
    if window < 1:
        raise ValueError(f"a rolling window is at least one step (got {window})")
    out = {}
    for key, run in runs.items():
        steps = run.steps.copy()
        roll = lambda s: s.rolling(window, center=True, min_periods=1)  # noqa: E731
        for column in SMOOTHED:
            steps[column] = roll(steps[column].astype(float)).mean()
        steps["saturated"] = roll(steps["saturated"].astype(float)).max().astype(bool)
        steps.loc[steps["saturated"], "latency"] = np.inf
        out[key] = replace(run, steps=steps)
    return out


def default_window(steps: int) -> int:
    """A window that leaves about a hundred points of trend on the chart (1 = every step)."""
    return max(1, steps // 100)
