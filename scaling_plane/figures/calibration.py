"""The calibration figures: measured against modelled (latency and throughput), and a
throughput-only fit against the node count."""

from __future__ import annotations

import html

import numpy as np

from ..data.calibrate import r2_text
from .base import _layout, figure_function
from .labels import LATENCY_UNIT, NODES_AXIS
from .theme import StyleLike, get_style

TIER_COLORS = ["#0072B2", "#E69F00", "#009E73", "#CC79A7", "#56B4E9", "#D55E00", "#F0E442", "#999999"]
"""Okabe-Ito, for figures coloured by tier rather than by policy."""
TIER_SYMBOLS = ["circle", "square", "diamond", "triangle-up", "cross", "x", "pentagon", "star"]


@figure_function
def calibration_fit(fit, style: StyleLike = "web") -> dict:
    """Measured against modelled: latency on the left, throughput on the right, one colour
    per tier, the identity line in each panel, every point labelled "H x tier" on hover."""
    s = get_style(style)
    p = fit.points
    tiers = list(dict.fromkeys(p["tier"]))
    traces = []
    for axis, what, name in (("", "latency", "Latency"), ("2", "throughput", "Throughput")):
        measured, modelled = p[f"{what}_measured"].to_numpy(), p[f"{what}_modelled"].to_numpy()
        lo, hi = float(min(measured.min(), modelled.min())), float(max(measured.max(), modelled.max()))
        pad = 0.05 * (hi - lo or hi or 1.0)
        traces.append(dict(
            type="scatter", x=[lo - pad, hi + pad], y=[lo - pad, hi + pad], mode="lines", xaxis=f"x{axis}",
            yaxis=f"y{axis}", name="measured = modelled", legendgroup="identity", showlegend=axis == "",
            line=dict(color="#888888", dash="dash", width=1.5), hoverinfo="skip",
        ))
        fmt = ".4g" if what == "latency" else ",.0f"
        for order, tier in enumerate(tiers):
            rows = p[p["tier"] == tier]
            color = TIER_COLORS[order % len(TIER_COLORS)]
            traces.append(dict(
                type="scatter", x=rows[f"{what}_measured"].to_numpy(), y=rows[f"{what}_modelled"].to_numpy(),
                mode="markers", xaxis=f"x{axis}", yaxis=f"y{axis}", name=html.escape(tier), legendgroup=tier,
                showlegend=axis == "", marker=dict(size=s.marker_size * 1.25, color=color,
                                                   symbol=TIER_SYMBOLS[order % len(TIER_SYMBOLS)],
                                                   line=dict(width=1, color="#FFFFFF")),
                customdata=np.stack([rows["label"].map(html.escape), rows[f"{what}_residual"],
                                     rows[f"{what}_relative"], rows["source"].map(html.escape)], axis=-1),
                hovertemplate=(f"<b>%{{customdata[0]}}</b><br>{name} measured %{{x:{fmt}}}, modelled %{{y:{fmt}}}"
                               f"<br>residual %{{customdata[1]:+{fmt}}} (%{{customdata[2]:+.1%}})"
                               "<br>%{customdata[3]}<extra></extra>"),
            ))
    title = (f"Measured against modelled: latency R² {r2_text(fit.r2_latency)}, "
             f"throughput R² {r2_text(fit.r2_throughput)}")
    legend = [t["name"] for t in traces if t["showlegend"]]
    layout = _layout(s, title, "each point one measured configuration; on the dashed line the model reproduces it "
                               "exactly", legend)
    layout.update(
        xaxis=dict(domain=[0, 0.42], title=dict(text=f"Measured latency ({LATENCY_UNIT})"), zeroline=False),
        yaxis=dict(title=dict(text="Modelled latency"), zeroline=False),
        xaxis2=dict(domain=[0.58, 1], anchor="y2", title=dict(text="Measured throughput"), zeroline=False),
        yaxis2=dict(anchor="x2", title=dict(text="Modelled throughput"), zeroline=False),
    )
    return dict(data=traces, layout=layout)


@figure_function
def throughput_fit(points, title: str, style: StyleLike = "web") -> dict:
    """A throughput-only fit: measured and modelled throughput against the node count, one colour per tier.

    `points` has nodes, tier, measured and modelled columns (data.cassandra.ThroughputFit.points)."""
    s = get_style(style)
    traces = []
    for order, (tier, rows) in enumerate(points.groupby("tier", sort=False)):
        color, tier = TIER_COLORS[order % len(TIER_COLORS)], html.escape(str(tier))
        traces.append(dict(type="scatter", x=rows["nodes"].to_numpy(), y=rows["measured"].to_numpy(), mode="markers", name=f"{tier}: measured",
                           marker=dict(size=s.marker_size * 1.4, color=color),
                           hovertemplate=f"{tier}, %{{x}} nodes: measured %{{y:,.0f}}<extra></extra>"))
        traces.append(dict(type="scatter", x=rows["nodes"].to_numpy(), y=rows["modelled"].to_numpy(), mode="lines+markers",
                           name=f"{tier}: model", line=dict(color=color, dash="dash"),
                           marker=dict(size=s.marker_size * 0.8, color=color, symbol="x"),
                           hovertemplate=f"{tier}, %{{x}} nodes: modelled %{{y:,.0f}}<extra></extra>"))
    layout = _layout(s, title, legend=[t["name"] for t in traces])
    layout.update(xaxis=dict(title=dict(text=NODES_AXIS)),
                  yaxis=dict(title=dict(text="Throughput (per second)"), rangemode="tozero"))
    return dict(data=traces, layout=layout)
