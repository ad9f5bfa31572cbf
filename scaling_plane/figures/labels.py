"""The words and numbers figures print: the surfaces' names and formats, the axes' titles,
the latency unit and a number formatter for people."""

from __future__ import annotations

import html

from ..model.surfaces import Plane

LATENCY_UNIT = "model units"


def num(value: float, digits: int = 3) -> str:
    """A number for a person: `digits` significant figures, thousands separated, no exponent
    below a million ("20.4", "1,234", "0.0512")."""
    v = float(value)
    if v != v:
        return "-"
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    return f"{float(f'{v:.{digits}g}'):g}"


# What each surface is called, how to format it, and its colour scale.
METRICS = {
    "cost": ("Cost C (per hour)", ".3g", "Cividis"),
    "latency": (f"Latency L ({LATENCY_UNIT})", ".3g", "Viridis"),
    "throughput": ("Throughput T (ops per interval)", ",.0f", "Viridis"),
    "coordination": ("Coordination cost K", ".3g", "Cividis"),
    "objective": ("Objective F", ".4g", "RdBu_r"),
    "feasibility": ("Feasible under the SLA", "", None),
}
NODES_AXIS = "Node count H"
TIER_AXIS = "Vertical tier V"
STEP_AXIS = "Step"


def _short(title: str) -> str:
    """A metric's name for a colour bar: "Latency L", "Cost C"."""
    return title.split(" (")[0]


def tier_labels(plane: Plane) -> list[str]:
    """Tier names as figure text. Plotly reads a little HTML in labels and hovers (<b>, <a href>),
    and a tier's name is the user's: escaped, it shows as typed."""
    return [html.escape(name) for name in plane.tier_names]
