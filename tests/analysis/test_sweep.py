"""Sweeps: every grid point is the scenario with its parameters replaced, simulated as usual."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from scaling_plane import (
    POLICIES,
    Scenario,
    load_preset,
    simulate,
)
from scaling_plane.analysis.metrics import SUMMARY_KEYS
from scaling_plane.analysis.sweep import (
    MAX_WORK,
    PARAMETERS,
    Axis,
    SweepError,
    SweepSpec,
    grid_points,
    pareto_frame,
    pareto_mask,
    point_scenario,
    run_sweep,
    summaries,
)
from scaling_plane.model.scenario import describe_validation_error

PAPER = load_preset("paper")


def spec(x, y=None, **kw):
    return SweepSpec(x=Axis(**x), y=Axis(**y) if y else None, **kw)


def test_every_point_is_the_scenario_with_the_parameter_replaced_and_simulated():
    s = spec({"parameter": "sla.max_latency", "low": 8, "high": 20, "points": 4},
             {"parameter": "weights.beta", "low": 5, "high": 30, "points": 3})
    result = run_sweep(PAPER, s)
    assert len(result.frame) == 4 * 3 * 3  # points x the scenario's three policies
    for latency in (8.0, 12.0, 20.0):
        for beta in (5.0, 17.5, 30.0):
            edited = PAPER.updated(sla={**PAPER.sla.model_dump(), "max_latency": latency},
                                   weights={**PAPER.weights.model_dump(), "beta": beta})
            expected = simulate(edited, regret_against_optimum=False)
            rows = result.frame[np.isclose(result.frame["sla.max_latency"], latency)
                                & np.isclose(result.frame["weights.beta"], beta)]
            assert list(rows.policy) == ["diagonal", "horizontal", "vertical"]
            for _, row in rows.iterrows():
                for key in SUMMARY_KEYS:
                    assert row[key] == pytest.approx(expected[row.policy].summary[key]), (latency, beta, key)


def test_the_scenarios_own_point_reproduces_the_paper_preset():
    result = run_sweep(PAPER, spec({"parameter": "sla.max_latency", "low": 6.6, "high": 19.8, "points": 3}))
    at_base = result.frame[result.frame["sla.max_latency"] == 13.2].set_index("policy")
    assert at_base.sla_violations.to_dict() == {"diagonal": 3, "horizontal": 31, "vertical": 11}
    assert result.base == {"sla.max_latency": 13.2}


def test_multipliers_scale_prices_and_the_trace():
    doubled = PARAMETERS["tiers.price_multiplier"].apply(PAPER, 2.0)
    assert [t.cost for t in doubled.tiers] == pytest.approx([2 * t.cost for t in PAPER.tiers])
    assert [t.cpu for t in doubled.tiers] == [t.cpu for t in PAPER.tiers]
    halved = PARAMETERS["workload.trace_scale"].apply(PAPER, 0.5)
    assert halved.workload.intensities == pytest.approx([v / 2 for v in PAPER.workload.intensities])
    assert PARAMETERS["tiers.price_multiplier"].read(PAPER) == 1.0
    # a policy held to one configuration pays exactly twice as much when prices double
    s = spec({"parameter": "tiers.price_multiplier", "low": 1, "high": 2, "points": 2}, policies=("peak",))
    cost = run_sweep(PAPER, s).frame.avg_cost.to_numpy()
    assert cost[1] == pytest.approx(2 * cost[0])


def test_every_field_parameter_changes_exactly_its_field():
    for key, parameter in PARAMETERS.items():
        if "." not in key or key.split(".")[0] not in ("sla", "weights", "coefficients", "control"):
            continue
        section, name = key.split(".")
        value = parameter.read(PAPER) + 0.5
        edited = parameter.apply(PAPER, value)
        assert getattr(getattr(edited, section), name) == value
        assert parameter.read(edited) == value


def test_grid_runs_x_slowest_and_the_grid_is_y_by_x():
    s = spec({"parameter": "sla.max_latency", "low": 10, "high": 20, "points": 3},
             {"parameter": "weights.alpha", "low": 1, "high": 2, "points": 2})
    assert grid_points(s) == [(10, 1), (10, 2), (15, 1), (15, 2), (20, 1), (20, 2)]
    result = run_sweep(PAPER, s, )
    grid = result.grid("diagonal", "avg_objective")
    assert grid.shape == (2, 3)
    row = result.frame[(result.frame.policy == "diagonal") & (result.frame["sla.max_latency"] == 15)
                       & (result.frame["weights.alpha"] == 2)]
    assert grid[1, 1] == row.avg_objective.iloc[0]
    edited = point_scenario(PAPER, s, (15.0, 2.0))
    assert (edited.sla.max_latency, edited.weights.alpha) == (15.0, 2.0)


def test_regret_is_measured_against_the_optimum_at_each_point():
    s = spec({"parameter": "weights.beta", "low": 5, "high": 30, "points": 3}, policies=("diagonal", "optimum"),
             regret=True)
    frame = run_sweep(PAPER, s).frame
    assert (frame[frame.policy == "optimum"].regret_objective == 0).all()
    for beta in (5.0, 17.5, 30.0):
        edited = PAPER.updated(weights={**PAPER.weights.model_dump(), "beta": beta})
        expected = simulate(edited)["diagonal"].summary["regret_objective"]
        got = frame[(frame.policy == "diagonal") & np.isclose(frame["weights.beta"], beta)].regret_objective.iloc[0]
        assert got == pytest.approx(expected)


def test_policies_default_to_the_scenarios_and_can_be_chosen():
    s = spec({"parameter": "sla.max_latency", "low": 10, "high": 12, "points": 2})
    assert list(run_sweep(PAPER.updated(policies={"compare": ["hpa", "diagonal"]}), s).frame.policy) == \
        ["hpa", "diagonal"] * 2
    s = spec({"parameter": "sla.max_latency", "low": 10, "high": 12, "points": 2}, policies=("vertical",))
    assert list(run_sweep(PAPER, s).frame.label) == ["Vertical-only"] * 2


def test_progress_is_reported_after_each_point_and_raising_stops_the_sweep():
    seen = []
    s = spec({"parameter": "sla.max_latency", "low": 10, "high": 12, "points": 5})
    run_sweep(PAPER, s, lambda done, total: seen.append((done, total)))
    assert seen == [(n, 5) for n in range(1, 6)]

    class Stop(Exception):
        pass

    def stop_at_two(done, total):
        if done == 2:
            raise Stop

    with pytest.raises(Stop):
        run_sweep(PAPER, s, stop_at_two)


@pytest.mark.parametrize("kwargs, message", [
    ({"x": {"parameter": "sla.max_latenc", "low": 1, "high": 2}}, "unknown parameter 'sla.max_latenc'"),
    ({"x": {"parameter": "sla.max_latency", "low": 2, "high": 1}}, "give the smaller value first"),
    ({"x": {"parameter": "sla.max_latency", "low": 1, "high": 2, "points": 51}}, "must be <= 50"),
    ({"x": {"parameter": "sla.max_latency", "low": 1, "high": 2},
      "y": {"parameter": "sla.max_latency", "low": 1, "high": 2}}, "two different parameters"),
    ({"x": {"parameter": "sla.max_latency", "low": 1, "high": 2}, "policies": ["fastest"]}, "unknown policy"),
    ({"x": {"parameter": "sla.max_latency", "low": 1, "high": math.inf}}, "x.high: must be a finite number"),
])
def test_a_malformed_sweep_is_refused_by_its_rule(kwargs, message):
    with pytest.raises(ValidationError) as caught:
        SweepSpec.model_validate(kwargs)
    assert message in describe_validation_error(caught.value, whole="sweep")


def test_a_range_leaving_the_scenarios_rules_is_refused_before_running():
    with pytest.raises(SweepError, match=r"sla.max_latency = 0 is not a valid scenario: sla.max_latency: must be > 0"):
        run_sweep(PAPER, spec({"parameter": "sla.max_latency", "low": 0, "high": 10}))
    with pytest.raises(SweepError, match=r"weights.alpha = -1"):
        run_sweep(PAPER, spec({"parameter": "weights.alpha", "low": -1, "high": 10}))


def test_a_sweep_too_large_to_finish_is_refused_with_its_size():
    long = PAPER.with_trace([50.0] * 5000, PAPER.provenance.trace)
    s = spec({"parameter": "sla.max_latency", "low": 10, "high": 20, "points": 50},
             {"parameter": "weights.beta", "low": 1, "high": 2, "points": 50})
    with pytest.raises(SweepError, match=f"2,500 points x 3 policies x 5,000 steps = 37,500,000 policy-steps, "
                                         f"over the limit of {MAX_WORK:,}"):
        run_sweep(long, s)


def brute_force_front(x, y):
    n = len(x)
    return np.array([not any(x[j] <= x[i] and y[j] <= y[i] and (x[j] < x[i] or y[j] < y[i]) for j in range(n))
                     for i in range(n)], dtype=bool)


@pytest.mark.slow
@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)), min_size=1, max_size=30))
def test_the_pareto_mask_keeps_exactly_the_undominated_points(points):
    x = np.array([p[0] for p in points], dtype=float)
    y = np.array([p[1] for p in points], dtype=float)
    assert (pareto_mask(x, y) == brute_force_front(x, y)).all()


def test_pareto_mask_by_hand():
    # (1, 5) and (3, 1) trade off; (2, 5) is beaten by (1, 5); (3, 1) twice: both kept; (4, 1) beaten
    x = [1, 2, 3, 3, 4]
    y = [5, 5, 1, 1, 1]
    assert pareto_mask(x, y).tolist() == [True, False, True, True, False]
    assert pareto_mask([1.0, 2.0], [math.inf, 3.0]).tolist() == [True, True]  # an unbounded latency still ranks


def test_each_policy_has_its_own_front():
    s = spec({"parameter": "weights.beta", "low": 1, "high": 60, "points": 12})
    frame = pareto_frame(run_sweep(PAPER, s), "sla_violations")
    for _, rows in frame.groupby("policy"):
        expected = brute_force_front(rows.avg_cost.to_numpy(), rows.sla_violations.to_numpy())
        assert (rows.on_front.to_numpy() == expected).all()
        assert rows.on_front.any()


def test_a_points_unvalidated_copy_is_the_validated_scenario():
    # the sweep builds its points without pydantic (check validated the ends): the same scenarios
    for key, parameter in PARAMETERS.items():
        value = parameter.read(PAPER) * 1.5 + 0.25
        assert parameter.replace(PAPER, value) == parameter.apply(PAPER, value), key


@pytest.mark.slow
def test_a_sweeps_summaries_are_the_simulations(tiny_data):
    # plan_summary (no per-step columns) gives what simulate's step records give, delays and queueing included
    tiny_data["workload"]["intensities"] = [5, 10, 30, 12, 2, 40, 8]
    tiny_data["control"].update(horizontal_delay=1, transition_capacity=0.6)
    scenario = Scenario.model_validate({**tiny_data, "latency_model": "mmc",
                                        "policies": {"compare": list(POLICIES)}})
    runs = simulate(scenario, regret_against_optimum=False)
    assert summaries(scenario, tuple(POLICIES), False) == {key: run.summary for key, run in runs.items()}
