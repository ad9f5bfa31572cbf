"""Scaling Plane: a model of distributed-database scaling over (node count, tier).

A cluster configuration is a point (H, V) on a plane: H nodes of a vertical tier V.
Closed-form surfaces give each point a cost, a latency, a throughput, a coordination cost
and an objective, and policies (DiagonalScale, the one-axis baselines, the autoscalers
people run, the offline optimum) walk the plane over a workload trace.

    from scaling_plane import load_preset, simulate, summary_frame, sweep

    scenario = load_preset("paper")                      # a validated, immutable Scenario
    runs = simulate(scenario)                            # {policy key: PolicyRun}
    summary_frame(runs)                                  # one row per policy
    result = sweep(scenario, "sla.max_latency=8:20:7")   # a SweepResult
    cheaper = scenario.updated(weights={**scenario.weights.model_dump(), "beta": 20})

The layers, each a subpackage, import one way: `figures` (plotly figures and export) ->
`analysis` (simulate, sweep, A/B) -> `policies` and `data` (price sheets, calibration,
presets) -> `model` (the scenario, traces and surfaces). `ui` is the Streamlit dashboard
and `cli` the command line; docs/notebooks/quickstart.ipynb walks through the API.
"""

from .analysis.metrics import SUMMARY_KEYS
from .analysis.simulate import PolicyRun, simulate, summary_frame
from .model.scenario import (
    SLA,
    Coefficients,
    Control,
    Scenario,
    ScenarioError,
    Tier,
    Weights,
    Workload,
    load_preset,
    load_scenario,
    parse_scenario,
    preset_names,
)
from .model.surfaces import Plane
from .policies.base import OnlinePolicy, Plan, Policy
from .policies.catalog import POLICIES, selected_policies
from .policies.local_search import DIAGONAL, HORIZONTAL, PAPER_POLICIES, VERTICAL, LocalSearch

__all__ = [
    "DIAGONAL", "HORIZONTAL", "VERTICAL", "PAPER_POLICIES", "POLICIES", "LocalSearch", "OnlinePolicy", "Plan", "Policy",
    "selected_policies",
    "SLA", "Coefficients", "Control", "Scenario", "ScenarioError", "Tier", "Weights", "Workload",
    "load_preset", "load_scenario", "parse_scenario", "preset_names",
    "SUMMARY_KEYS", "PolicyRun", "simulate", "summary_frame", "Plane", "Axis", "SweepError", "SweepResult", "sweep",
]

_SWEEP_NAMES = ("Axis", "SweepError", "SweepResult", "sweep")


def __getattr__(name: str):
    """The sweep engine's names, imported when first asked for (`from scaling_plane import sweep`
    works as ever): the command line's simulate never needs the engine, and starts faster without it."""
    if name in _SWEEP_NAMES:
        from .analysis import sweep as engine

        globals().update({n: getattr(engine, n) for n in _SWEEP_NAMES})
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
