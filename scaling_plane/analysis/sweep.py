"""Parameter sweeps: run policies over a grid of one or two scenario parameters.

A sweep answers "what if" in one picture: every point of the grid is the scenario
with the swept parameters replaced, and each selected policy is simulated there
(summaries only, no per-step tables, which keeps a 50 x 50 grid of the paper's
three policies to a few seconds). `pareto_mask` finds the settings no other
setting beats on both of two metrics (cost and SLA violations, say).
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from pydantic import Field, ValidationError, field_validator, model_validator

from ..model._base import _Model
from ..model.scenario import POLICY_KEYS, SLA, Coefficients, Control, Scenario, Weights, describe_validation_error
from ..model.surfaces import Plane
from ..policies.base import load_kernels_for
from ..policies.catalog import POLICIES
from ..policies.optimum import OPTIMUM
from .metrics import REGRET_KEYS, SUMMARY_KEYS
from .simulate import plan_summary, regret

MAX_POINTS = 50
DEFAULT_POINTS = 20
"""Points per axis: a 50 x 50 grid is 2,500 scenarios."""
MAX_WORK = 20_000_000
"""Most policy-steps one sweep may simulate (points x policies x trace steps, the
optimum counted as one more policy when regret is asked for): about a minute."""


class SweepError(ValueError):
    """A sweep that cannot run, with a one-line message for people."""


@dataclass(frozen=True)
class Parameter:
    """One number of a scenario that a sweep can vary."""

    key: str
    label: str
    help: str
    read: Callable[[Scenario], float]
    replace: Callable[[Scenario, float], Scenario]
    """The scenario with the value replaced, not validated again: for the points of a range whose
    ends `check` has validated (every field rule is a bound, so the ends decide)."""

    def apply(self, scenario: Scenario, value: float) -> Scenario:
        """The scenario with the value replaced, validated (raises ValidationError)."""
        return Scenario.model_validate(self.replace(scenario, value).model_dump())

    def default_range(self, scenario: Scenario) -> tuple[float, float]:
        """Half to twice the scenario's value (0 to 1 when it is 0)."""
        value = self.read(scenario)
        return (value / 2, value * 2) if value > 0 else (0.0, 1.0)


def _field(section: str, model, name: str) -> Parameter:
    def replace(scenario: Scenario, value: float) -> Scenario:
        return scenario.model_copy(update={section: getattr(scenario, section).model_copy(update={name: float(value)})})

    doc = model.model_fields[name].description or ""
    return Parameter(f"{section}.{name}", f"{section}.{name}", doc.replace("\n", " "),
                     lambda s: float(getattr(getattr(s, section), name)), replace)


def _scale_prices(scenario: Scenario, factor: float) -> Scenario:
    return scenario.model_copy(update={"tiers": tuple(t.model_copy(update={"cost": t.cost * factor})
                                                      for t in scenario.tiers)})


def _scale_trace(scenario: Scenario, factor: float) -> Scenario:
    x = tuple(v * factor for v in scenario.workload.intensities)
    return scenario.model_copy(update={"workload": scenario.workload.model_copy(update={"intensities": x})})


PARAMETERS: dict[str, Parameter] = {
    p.key: p
    for p in (
        *(_field("sla", SLA, n) for n in SLA.model_fields),
        *(_field("weights", Weights, n) for n in Weights.model_fields),
        *(_field("coefficients", Coefficients, n) for n in Coefficients.model_fields),
        _field("control", Control, "node_move_penalty"),
        _field("control", Control, "tier_move_penalty"),
        _field("control", Control, "hysteresis"),
        Parameter("tiers.price_multiplier", "tier price multiplier",
                  "Every tier's price times this factor (1 = the scenario's prices; 2 = nodes cost twice as much).",
                  lambda s: 1.0, _scale_prices),
        Parameter("workload.trace_scale", "trace scale",
                  "Every intensity of the trace times this factor (1 = the scenario's trace).",
                  lambda s: 1.0, _scale_trace),
    )
}



class Axis(_Model):
    """One swept parameter: its key and an evenly spaced range."""

    parameter: str
    """Key of the parameter (see sweep.PARAMETERS), such as 'sla.max_latency'."""
    low: float
    """First value of the range."""
    high: float
    """Last value of the range (at least `low`)."""
    points: int = Field(DEFAULT_POINTS, ge=1, le=MAX_POINTS)
    """How many evenly spaced values, both ends included."""

    @field_validator("parameter")
    @classmethod
    def _known(cls, key: str) -> str:
        if key not in PARAMETERS:
            raise ValueError(f"unknown parameter {key[:60]!r}; choose from {', '.join(PARAMETERS)}")
        return key

    @model_validator(mode="after")
    def _ordered(self) -> Axis:
        if self.high < self.low:
            raise ValueError(f"the range of {self.parameter} runs from {self.low:g} down to {self.high:g}: "
                             "give the smaller value first")
        return self

    @property
    def values(self) -> np.ndarray:
        return np.linspace(self.low, self.high, self.points)

    @classmethod
    def parse(cls, text: str) -> dict:
        """The fields of an axis written KEY=LOW:HIGH[:POINTS], as on the command line."""
        key, sep, rest = text.partition("=")
        parts = rest.split(":")
        try:
            if not sep or len(parts) not in (2, 3):
                raise ValueError
            low, high = float(parts[0]), float(parts[1])
            points = int(parts[2]) if len(parts) == 3 else DEFAULT_POINTS
        except ValueError:
            raise SweepError(
                f"expected KEY=LOW:HIGH[:POINTS] such as sla.max_latency=8:20:25 (got {text!r})") from None
        return {"parameter": key.strip(), "low": low, "high": high, "points": points}


class SweepSpec(_Model):
    """What to sweep: one or two axes, the policies, and whether to measure regret."""

    x: Axis
    """The first swept parameter."""
    y: Axis | None = None
    """An optional second parameter: the sweep then covers the grid x by y."""
    policies: tuple[str, ...] = ()
    """Policies to run at every point (empty: the scenario's policies.compare)."""
    regret: bool = False
    """Also run the offline optimum at every point and report the REGRET_KEYS (slower)."""

    @field_validator("policies")
    @classmethod
    def _known_policies(cls, keys: tuple[str, ...]) -> tuple[str, ...]:
        for key in keys:
            if key not in POLICY_KEYS:
                raise ValueError(f"unknown policy {key[:60]!r}; choose from {', '.join(POLICY_KEYS)}")
        return tuple(dict.fromkeys(keys))

    @model_validator(mode="after")
    def _two_parameters(self) -> SweepSpec:
        if self.y is not None and self.y.parameter == self.x.parameter:
            raise ValueError(f"x and y must be two different parameters (both are {self.x.parameter})")
        return self

    @property
    def axes(self) -> tuple[Axis, ...]:
        return (self.x,) if self.y is None else (self.x, self.y)

    @property
    def points(self) -> int:
        return int(np.prod([a.points for a in self.axes]))


@dataclass(frozen=True)
class SweepResult:
    """One row per (grid point, policy): the swept values, the policy and its summary."""

    spec: SweepSpec
    frame: pd.DataFrame
    base: dict[str, float]  # each swept parameter's value in the scenario swept around
    scenario_name: str

    @property
    def metrics(self) -> list[str]:
        return [k for k in (*SUMMARY_KEYS, *REGRET_KEYS) if k in self.frame]

    def grid(self, policy: str, metric: str) -> np.ndarray:
        """A 2-D sweep's metric for one policy, shaped (y points, x points)."""
        if self.spec.y is None:
            raise ValueError("a one-parameter sweep has no grid")
        rows = self.frame[self.frame.policy == policy]
        return rows[metric].to_numpy(dtype=float).reshape(self.spec.x.points, self.spec.y.points).T


def policies_of(scenario: Scenario, spec: SweepSpec) -> tuple[str, ...]:
    return spec.policies or scenario.policies.compare


def check(scenario: Scenario, spec: SweepSpec) -> None:
    """Raise SweepError if the sweep is too large or a range leaves what the scenario allows."""
    keys = policies_of(scenario, spec)
    steps = len(scenario.workload.intensities)
    work = spec.points * (len(keys) + spec.regret) * steps
    if work > MAX_WORK:
        raise SweepError(
            f"this sweep would simulate {spec.points:,} points x {len(keys) + spec.regret} policies x {steps:,} steps "
            f"= {work:,} policy-steps, over the limit of {MAX_WORK:,}: use fewer points, fewer policies or a shorter trace")
    for axis in spec.axes:
        parameter = PARAMETERS[axis.parameter]
        for value in (axis.low, axis.high):  # every field rule is a bound, so the two ends decide
            try:
                parameter.apply(scenario, value)
            except ValidationError as exc:
                raise SweepError(f"{axis.parameter} = {value:g} is not a valid scenario: "
                                 f"{describe_validation_error(exc)}") from None
    if spec.y is not None:  # and the corners together, since the points are not validated one by one
        for corner in itertools.product(*((a.low, a.high) for a in spec.axes)):
            try:
                Scenario.model_validate(point_scenario(scenario, spec, corner).model_dump())
            except ValidationError as exc:
                where = " and ".join(f"{a.parameter} = {v:g}" for a, v in zip(spec.axes, corner))
                raise SweepError(f"{where} is not a valid scenario: {describe_validation_error(exc)}") from None


def grid_points(spec: SweepSpec) -> list[tuple[float, ...]]:
    """Every point of the grid, x varying slowest."""
    if spec.y is None:
        return [(float(v),) for v in spec.x.values]
    return [(float(a), float(b)) for a in spec.x.values for b in spec.y.values]


def point_scenario(scenario: Scenario, spec: SweepSpec, values: tuple[float, ...]) -> Scenario:
    """The scenario at one grid point (within the ranges `check` validated, so not validated again:
    pydantic took half of a point's time)."""
    for axis, value in zip(spec.axes, values):
        scenario = PARAMETERS[axis.parameter].replace(scenario, value)
    return scenario


def summaries(scenario: Scenario, keys: tuple[str, ...], with_regret: bool) -> dict[str, dict]:
    """Each policy's summary on one scenario, computed from step columns (no tables)."""
    plane = Plane(scenario)
    start = plane.index(scenario.control.start_nodes, scenario.control.start_tier)
    x = np.asarray(scenario.workload.intensities, dtype=float)
    run = lambda key: plan_summary(plane, POLICIES[key].run(plane, x, start), start)  # noqa: E731
    out = {key: run(key) for key in keys}
    if with_regret:
        best = out.get(OPTIMUM.key) or run(OPTIMUM.key)
        for summary in out.values():
            summary.update(regret(summary, best, len(x)))
    return out


Progress = Callable[[int, int], None]
"""progress(done, total), called after each grid point; raise from it to stop the sweep."""


def run_sweep(scenario: Scenario, spec: SweepSpec, progress: Progress | None = None) -> SweepResult:
    """Simulate the chosen policies at every grid point."""
    check(scenario, spec)
    keys = policies_of(scenario, spec)
    names = [a.parameter for a in spec.axes]
    points = grid_points(spec)
    runs = [POLICIES[k] for k in keys] + ([OPTIMUM] if spec.regret and OPTIMUM.key not in keys else [])
    load_kernels_for(runs, Plane(scenario), len(scenario.workload.intensities), len(points))
    rows = []
    for done, values in enumerate(points, start=1):
        results = summaries(point_scenario(scenario, spec, values), keys, spec.regret)
        for key in keys:
            rows.append({**dict(zip(names, values)), "policy": key, "label": POLICIES[key].label, **results[key]})
        if progress is not None:
            progress(done, len(points))
    base = {name: PARAMETERS[name].read(scenario) for name in names}
    return SweepResult(spec, pd.DataFrame(rows), base, scenario.name)


def sweep(scenario: Scenario, x: Axis | str, y: Axis | str | None = None, policies: tuple[str, ...] = (),
          regret: bool = False, progress: Progress | None = None) -> SweepResult:
    """Sweep one or two parameters of `scenario`, for notebooks and scripts.

    Each axis is an `Axis` or its text, as on the command line:
    `sweep(scenario, "sla.max_latency=8:20:25", "weights.beta=5:40:10")`. Raises
    `SweepError` for a sweep that cannot run, with the reason.
    """
    axes = [a if isinstance(a, Axis) or a is None else Axis.parse(a) for a in (x, y)]
    try:
        spec = SweepSpec.model_validate({"x": axes[0], "y": axes[1], "policies": tuple(policies), "regret": regret})
    except ValidationError as exc:
        raise SweepError(describe_validation_error(exc)) from None
    return run_sweep(scenario, spec, progress)


def pareto_mask(x, y) -> np.ndarray:
    """True for each point that no other point beats: nothing has x and y both <= it with one <.

    Both metrics are minimised. Equal points are all kept.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = np.zeros(len(x), dtype=bool)
    order = np.lexsort((y, x))  # by x, then y
    best = None  # lowest y among points with a smaller x
    k = 0
    while k < len(order):
        m = k
        while m < len(order) and x[order[m]] == x[order[k]]:
            m += 1
        lowest = y[order[k]]
        if best is None or lowest < best:
            group = order[k:m]
            keep[group[y[group] == lowest]] = True
            best = lowest
        k = m
    return keep


def pareto_frame(result: SweepResult, metric: str, cost: str = "avg_cost") -> pd.DataFrame:
    """The sweep's rows with an `on_front` column: on its policy's front of cost against metric."""
    frame = result.frame.copy()
    frame["on_front"] = False
    for _, rows in frame.groupby("policy", sort=False):
        frame.loc[rows.index, "on_front"] = pareto_mask(rows[cost], rows[metric])
    return frame
