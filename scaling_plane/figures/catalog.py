"""Every figure of the paper and the dashboard by its file stem."""

from __future__ import annotations

from collections.abc import Mapping

import plotly.graph_objects as go

from ..analysis.simulate import PolicyRun
from ..model.surfaces import Plane
from .plane import _mean_intensity, heatmap, surface_3d
from .theme import StyleLike
from .time_series import cost_over_time, latency_over_time, objective_over_time, throughput_over_time
from .trajectories import animated_trajectories, policy_trajectories

PAPER_FIGURES = (
    "cost_heatmap",
    "latency_heatmap",
    "latency_surface_3d",
    "objective_heatmap",
    "policy_trajectories",
    "latency_over_time",
    "cost_over_time",
    "objective_over_time",
)

DASHBOARD_FIGURES = (
    *PAPER_FIGURES, "throughput_over_time", "throughput_heatmap", "coordination_heatmap", "feasibility_heatmap",
    "policy_animation",
)


def figure_spec(stem: str, plane: Plane, runs: Mapping[str, PolicyRun], intensity: float | None = None,
                style: StyleLike = "web") -> dict:
    """One of DASHBOARD_FIGURES by its file stem, as plain data (workload-dependent surfaces at
    `intensity`). The animation exported as one figure is its first step without the controls."""
    x = _mean_intensity(plane) if intensity is None else intensity
    sla = plane.scenario.sla
    builders = {
        "cost_heatmap": lambda: heatmap.spec(plane, "cost", style=style),
        "latency_heatmap": lambda: heatmap.spec(plane, "latency", style=style),
        "latency_surface_3d": lambda: surface_3d.spec(plane, "latency", style=style),
        "objective_heatmap": lambda: heatmap.spec(plane, "objective", x, mark_optima=True, style=style),
        "policy_trajectories": lambda: policy_trajectories.spec(plane, runs, style=style),
        "latency_over_time": lambda: latency_over_time.spec(runs, sla.max_latency, style=style),
        "cost_over_time": lambda: cost_over_time.spec(runs, style=style),
        "objective_over_time": lambda: objective_over_time.spec(runs, style=style),
        "throughput_over_time": lambda: throughput_over_time.spec(runs, sla.throughput_buffer, style=style),
        "throughput_heatmap": lambda: heatmap.spec(plane, "throughput", x, style=style),
        "coordination_heatmap": lambda: heatmap.spec(plane, "coordination", x, style=style),
        "feasibility_heatmap": lambda: heatmap.spec(plane, "feasibility", x, mark_optima=True, style=style),
        "policy_animation": lambda: animated_trajectories.spec(plane, runs, style=style, controls=style == "web"),
    }
    if stem not in builders:
        raise ValueError(f"unknown figure {stem!r}; choose one of {', '.join(DASHBOARD_FIGURES)}")
    return builders[stem]()


def build_figure(stem: str, plane: Plane, runs: Mapping[str, PolicyRun], intensity: float | None = None,
                 style: StyleLike = "web", still: bool = False) -> go.Figure:
    """`figure_spec` as a go.Figure; `still=True` draws the animation without its controls."""
    if still and stem == "policy_animation":
        return animated_trajectories(plane, runs, style=style, controls=False)
    return go.Figure(figure_spec(stem, plane, runs, intensity, style))


def paper_figures(plane: Plane, runs: Mapping[str, PolicyRun], style: StyleLike = "web") -> dict[str, go.Figure]:
    """The paper's eight figures, keyed by their file stems."""
    return {stem: build_figure(stem, plane, runs, style=style) for stem in PAPER_FIGURES}


def dashboard_figures(plane: Plane, runs: Mapping[str, PolicyRun], intensity: float | None = None,
                      style: StyleLike = "web") -> dict[str, go.Figure]:
    """Every figure the dashboard shows, keyed by file stem: the paper's eight and the rest."""
    return {stem: build_figure(stem, plane, runs, intensity, style) for stem in DASHBOARD_FIGURES}
