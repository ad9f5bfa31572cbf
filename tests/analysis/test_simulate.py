import numpy as np
import pandas as pd
import pytest

from scaling_plane import (
    DIAGONAL,
    SUMMARY_KEYS,
    Plane,
    simulate,
    summary_frame,
)
from scaling_plane.analysis.metrics import REGRET_KEYS
from scaling_plane.analysis.simulate import step_records

STEP_COLUMNS = {
    "step", "intensity", "required_throughput", "nodes", "tier", "latency", "throughput", "cost",
    "coordination", "objective", "latency_violation", "throughput_violation", "move",
}


def test_records_and_summary_of_a_two_step_run(tiny_data):
    from scaling_plane import Scenario

    tiny_data["workload"]["intensities"] = [10, 0]
    s = Scenario.model_validate(tiny_data)
    run = simulate(s)["diagonal"]
    steps = run.steps
    assert STEP_COLUMNS <= set(steps.columns)
    # step 0: (1,t1) -> (1,t2) (vertical, score 34.075). Step 1 at intensity 0: holding
    # scores F(1,t2) = 25 + 10 - 2 = 33, going back scores F(1,t1) + 1 = 45 + 5 - 1 + 1 = 50.
    assert steps.tier.tolist() == ["t2", "t2"] and steps.nodes.tolist() == [1, 1]
    assert steps.move.tolist() == ["vertical", "hold"]
    assert steps.required_throughput.tolist() == [1000, 0]
    assert steps.latency.tolist() == [2.5, 2.5]
    assert steps.coordination.tolist() == pytest.approx([0.5 * 300 / 2000, 0.0])
    assert steps.objective.tolist() == pytest.approx([33.075, 33.0])
    summary = run.summary
    assert set(summary) == set(SUMMARY_KEYS) | set(REGRET_KEYS)
    assert summary["avg_latency"] == pytest.approx(2.5)
    assert summary["total_penalty"] == 1.0 and summary["saturated_steps"] == 0
    assert summary["max_latency"] == 2.5
    assert summary["total_cost"] == pytest.approx(2.0) and summary["avg_cost"] == pytest.approx(1.0)
    assert summary["avg_required_throughput"] == 500
    assert summary["avg_objective"] == pytest.approx((33.075 + 33) / 2)
    assert summary["sla_violations"] == 0
    assert (summary["horizontal_moves"], summary["vertical_moves"], summary["diagonal_moves"]) == (0, 1, 0)


def test_violations_are_counted_by_kind(tiny_data):
    from scaling_plane import Scenario

    tiny_data["workload"]["intensities"] = [1000, 1000, 5]
    tiny_data["sla"]["max_latency"] = 3.0
    s = Scenario.model_validate(tiny_data)
    steps = simulate(s)["horizontal"].steps
    # horizontal from (1,t1): no feasible neighbour -> (2,t1), stays at the top, then at 5
    # (needs 550) nothing on tier t1 meets latency 3 -> the fallback keeps (2,t1)
    assert steps.nodes.tolist() == [2, 2, 2]
    assert steps.latency_violation.tolist() == [True, True, True]
    assert steps.throughput_violation.tolist() == [True, True, False]
    summary = simulate(s)["horizontal"].summary
    assert (summary["sla_violations"], summary["latency_violations"], summary["throughput_violations"]) == (3, 3, 2)


def test_move_kinds():
    plane = Plane(__import__("scaling_plane").load_preset())
    start = plane.index(2, "medium")
    states = np.array([start, plane.index(4, "medium"), plane.index(4, "large"), plane.index(8, "xlarge"), plane.index(8, "xlarge")])
    frame = step_records(plane.__class__(plane.scenario.updated(workload={"intensities": [60] * 5})), states, start)
    assert frame.move.tolist() == ["hold", "horizontal", "vertical", "diagonal", "hold"]


@pytest.mark.slow
def test_candidates_kept_only_on_request():
    from scaling_plane import load_preset

    s = load_preset()
    assert simulate(s)["diagonal"].candidates is None
    runs = simulate(s, keep_candidates=True)
    for run in runs.values():
        per_step = run.candidates.groupby("step")
        assert per_step.ngroups == 50
        assert per_step["chosen"].sum().eq(1).all()  # one decision per step
        chosen = run.candidates[run.candidates.chosen]
        assert chosen.nodes.tolist() == run.steps.nodes.tolist()
        assert chosen.tier.tolist() == run.steps.tier.tolist()
    assert runs["diagonal"].candidates.groupby("step").size().between(1, 9).all()
    assert runs["horizontal"].candidates.groupby("step").size().max() <= 3
    assert runs["diagonal"].decision(20).step.eq(20).all()


def test_summary_frame_has_a_row_per_policy():
    from scaling_plane import load_preset

    frame = summary_frame(simulate(load_preset()))
    assert frame.policy.tolist() == ["diagonal", "horizontal", "vertical"]
    assert frame.label.tolist() == ["DiagonalScale", "Horizontal-only", "Vertical-only"]


def test_policy_interface_is_open_for_new_policies(tiny):
    """A new policy needs only `plan`; the simulator measures it like the others."""
    from scaling_plane import Policy

    class Static(Policy):
        key, label = "static", "Static"

        def plan(self, plane, intensities, start):
            return np.full(len(intensities), plane.index(2, "t2"))

    run = simulate(tiny, [Static(), DIAGONAL])["static"]
    assert run.steps.nodes.tolist() == [2] and run.summary["diagonal_moves"] == 1


def test_a_local_search_explains_any_step_on_demand_exactly_as_the_kept_table_says():
    from scaling_plane import POLICIES, load_preset

    s = load_preset()
    s = s.updated(policies={**s.policies.model_dump(), "compare": ["diagonal", "horizontal", "vertical", "hpa", "optimum"]})
    lean, kept = simulate(s), simulate(s, keep_candidates=True)
    for key in ("diagonal", "horizontal", "vertical"):
        assert lean[key].explains and lean[key].candidates is None
        for step in (0, 1, 20, 49):
            pd.testing.assert_frame_equal(lean[key].decision(step), kept[key].decision(step))
    for key in ("hpa", "optimum"):  # a rule or a plan: nothing weighed to list
        assert not lean[key].explains and not POLICIES[key].explains
        with pytest.raises(ValueError, match="weighs no candidates"):
            lean[key].decision(0)
