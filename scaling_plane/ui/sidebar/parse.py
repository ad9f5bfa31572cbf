"""What the sidebar's tables and text fields hold, turned into scenario parts; a rule's message put under its section."""

from __future__ import annotations

import math
from collections import defaultdict

import pandas as pd
from pydantic import ValidationError

from ...model.scenario import error_messages, location

TIER_COLUMNS = ["name", "cpu", "ram_gb", "bandwidth_gbps", "iops", "cost"]


SECTIONS = {
    "tiers": "Tier specs",
    "node_counts": "Node counts",
    "coefficients": "Surface coefficients",
    "weights": "Objective weights",
    "sla": "SLA limits",
    "latency_model": "Latency model",
    "workload": "Workload",
    "control": "Control",
    "policies": "Policies",
}


def phases(intensities) -> pd.DataFrame:
    """Run-length form of a trace: one row per constant stretch."""
    rows: list[dict] = []
    for v in intensities:
        if rows and rows[-1]["intensity"] == v:
            rows[-1]["steps"] += 1
        else:
            rows.append({"intensity": float(v), "steps": 1})
    return pd.DataFrame(rows, columns=["intensity", "steps"])


def trace_from_phases(table: pd.DataFrame) -> tuple[list[float] | None, str | None]:
    """The trace a phase table describes, or an error naming the row."""
    trace: list[float] = []
    for n, row in enumerate(table.itertuples(index=False), start=1):
        level, steps = row.intensity, row.steps
        if level is None or steps is None or pd.isna(level) or pd.isna(steps):
            return None, f"phase row {n}: fill in both the intensity and the number of steps"
        if not math.isfinite(level) or level < 0:
            return None, f"phase row {n}: intensity must be a finite number >= 0 (got {level:g})"
        if steps < 0 or steps != int(steps):
            return None, f"phase row {n}: steps must be a whole number >= 0 (got {steps:g})"
        trace += [float(level)] * int(steps)
    if not trace:
        return None, "the trace is empty: add a phase with at least one step"
    return trace, None


def parse_node_counts(text: str) -> tuple[list[int] | None, str | None]:
    parts = [p.strip() for p in text.replace(";", ",").split(",") if p.strip()]
    try:
        values = [int(p) for p in parts]
    except ValueError:
        return None, f"node counts must be whole numbers separated by commas (got {text!r})"
    return values, None


def _tiers_from_table(table: pd.DataFrame) -> list[dict]:
    rows = []
    for rec in table.to_dict("records"):
        row = {}
        for col in TIER_COLUMNS:
            v = rec.get(col)
            row[col] = None if v is None or (isinstance(v, float) and math.isnan(v)) else v
        if isinstance(row["name"], str):
            row["name"] = row["name"].strip()
        rows.append(row)
    return rows


def _section_errors(error: ValidationError) -> dict[str, list[str]]:
    """Group the problems by the sidebar section that holds the field."""
    grouped: dict[str, list[str]] = defaultdict(list)
    for loc, text in error_messages(error):
        section = str(loc[0]) if loc and str(loc[0]) in SECTIONS else "control"  # cross-field rules: start config
        if section == "tiers" and len(loc) >= 2 and isinstance(loc[1], int):
            text = text.replace(location(loc[:2]), f"tier row {loc[1] + 1}", 1)
        grouped[section].append(text)
    return dict(grouped)


class Invalid(Exception):
    """A section's controls hold something that cannot be a scenario: the message goes beside them."""
