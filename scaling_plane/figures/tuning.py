"""The tuning study in one picture: every trial's mean cost against its violations, the front,
the budget and the best trial."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .base import _layout, figure_function, policy_color
from .theme import VIOLATION_COLOR, StyleLike, get_style


@figure_function
def tuning_front(trials: pd.DataFrame, front: pd.DataFrame, best: dict | None, policy: str, label: str,
                 max_violations: float | None, quantile: float, style: StyleLike = "web") -> dict:
    """Mean cost (x) against violations at the quantile (y) of each finished trial, with the front."""
    s = get_style(style)
    done = trials[trials.state == "COMPLETE"]
    color = policy_color(policy)
    settings = [c for c in trials.columns if "." in c]
    custom = lambda rows: np.column_stack([rows["number"], *(rows[c] for c in settings)]) if len(rows) else None  # noqa: E731
    hover = "trial %{customdata[0]}<br>" + "".join(f"{c} = %{{customdata[{i + 1}]:.4g}}<br>" for i, c in enumerate(settings))
    hover += "mean cost %{x:.4g}, violations %{y:g}<extra></extra>"
    traces = [
        dict(type="scatter", x=done["avg_cost_mean"].to_numpy(), y=done["sla_violations_q"].to_numpy(), mode="markers", name="every trial",
             opacity=0.35, marker=dict(size=s.marker_size, color=color), customdata=custom(done), hovertemplate=hover),
        dict(type="scatter", x=front["avg_cost_mean"].to_numpy(), y=front["sla_violations_q"].to_numpy(), mode="lines+markers",
             name="front", line_shape="hv", line=dict(color=color, width=s.line_width),
             marker=dict(size=s.marker_size * 1.25, color=color, line=dict(width=1, color="#FFFFFF")),
             customdata=custom(front), hovertemplate=hover),
    ]
    if best is not None:
        traces.append(dict(type="scatter", x=[best["avg_cost_mean"]], y=[best["sla_violations_q"]], mode="markers",
                           name=f"best within the budget (trial {int(best['number'])})",
                           marker=dict(symbol="star", size=s.marker_size * 2.25, color=color, line=dict(width=1.5, color="#000000")),
                           hoverinfo="skip"))
    shapes = []
    if max_violations is not None:
        shapes.append(dict(type="line", xref="paper", x0=0, x1=1, y0=max_violations, y1=max_violations,
                           line=dict(color=VIOLATION_COLOR, dash="dash", width=1.5)))
    layout = _layout(s, f"Tuning {label}: cost against SLA violations",
                     f"each point a trial over its traces; violations at the {quantile:.0%} quantile"
                     + ("; dashed: the budget" if max_violations is not None else ""), [t["name"] for t in traces])
    layout.update(
        shapes=shapes,
        xaxis=dict(title=dict(text="Mean average cost per hour")),
        yaxis=dict(title=dict(text=f"SLA violations (steps), {quantile:.0%} quantile"), rangemode="tozero"),
    )
    return dict(data=traces, layout=layout)
