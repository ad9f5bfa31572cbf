"""Provisioning delays, the transition capacity and hysteresis."""

import numpy as np
import pytest

from scaling_plane import (
    DIAGONAL,
    OnlinePolicy,
    Plane,
    Scenario,
    simulate,
)
from scaling_plane.policies.base import drive


class Want(OnlinePolicy):
    """Asks for one target every step and counts how often it is consulted."""

    key, label = "want", "Want"

    def __init__(self, nodes, tier):
        self.target, self.calls = (nodes, tier), []

    def controller(self, plane, intensities):
        target = plane.index(*self.target)

        def decide(t, serving):
            self.calls.append(t)
            return target

        return decide


def scenario(tiny_data, **control):
    tiny_data["control"].update(control)
    tiny_data["workload"]["intensities"] = [5, 5, 5, 5]
    return Scenario.model_validate(tiny_data)


def test_the_old_configuration_serves_until_the_delay_has_passed(tiny_data):
    s = scenario(tiny_data, horizontal_delay=2, vertical_delay=5)
    want = Want(2, "t1")  # a horizontal move from (1, t1)
    run = simulate(s, [want], regret_against_optimum=False)["want"]
    assert run.steps.nodes.tolist() == [1, 1, 2, 2]
    assert run.steps.changing.tolist() == [True, True, False, False]
    assert run.steps.move.tolist() == ["hold", "hold", "horizontal", "hold"]
    assert want.calls == [0, 2, 3]  # not consulted while the change is in flight
    assert run.steps.decided.tolist() == [True, False, True, True]


def test_a_diagonal_move_takes_the_slower_axis(tiny_data):
    s = scenario(tiny_data, horizontal_delay=1, vertical_delay=3)
    run = simulate(s, [Want(2, "t2")], regret_against_optimum=False)["want"]
    assert run.steps.tier.tolist() == ["t1", "t1", "t1", "t2"]


def test_zero_delays_change_at_once(tiny_data):
    plane = Plane(scenario(tiny_data))
    plan = drive(plane, lambda t, s: plane.index(2, "t2"), 3, plane.index(1, "t1"))
    assert plan.states.tolist() == [3, 3, 3] and not plan.changing.any()


def test_transition_capacity_degrades_the_old_configuration_while_changing(tiny_data):
    s = scenario(tiny_data, horizontal_delay=2, transition_capacity=0.5)
    steps = simulate(s, [Want(2, "t1")], regret_against_optimum=False)["want"].steps
    phi2 = 1 / (1 + 0.1 * np.log(2))
    assert steps.throughput.tolist() == pytest.approx([500, 500, 2000 * phi2, 2000 * phi2])
    # 500 < 5 x 100 x 1.1 = 550: the degraded steps violate the throughput limit
    assert steps.throughput_violation.tolist() == [True, True, False, False]


def test_queueing_latency_sees_the_degraded_capacity(tiny_data):
    tiny_data["latency_model"] = "queueing"
    s = scenario(tiny_data, horizontal_delay=1, transition_capacity=0.8)
    steps = simulate(s, [Want(2, "t1")], regret_against_optimum=False)["want"].steps
    assert steps.utilization[0] == pytest.approx(500 / 800)
    assert steps.latency[0] == pytest.approx(4.5 / (1 - 500 / 800))


def test_delays_hold_diagonal_scale_back(tiny_data):
    tiny_data["workload"]["intensities"] = [10, 10, 10]
    s = Scenario.model_validate(tiny_data)
    prompt = simulate(s, [DIAGONAL], regret_against_optimum=False)["diagonal"].steps
    late = simulate(s.updated(control={**s.control.model_dump(), "vertical_delay": 2}), [DIAGONAL],
                    regret_against_optimum=False)["diagonal"].steps
    assert prompt.tier.tolist() == ["t2", "t2", "t2"]
    assert late.tier.tolist() == ["t1", "t1", "t2"] and late.throughput_violation.tolist() == [True, True, False]


# ------------------------------------------------------------------ hysteresis
@pytest.mark.parametrize("epsilon, moves", [(0.0, True), (15.0, True), (15.1, False), (100.0, False)])
def test_hysteresis_moves_only_when_the_gain_beats_epsilon(tiny_data, epsilon, moves):
    # At intensity 5 (needs 550) staying at (1,t1) scores 45 + 5 + 0.075 - 1 = 49.075 and is
    # feasible; the best move, (1,t2), scores 25 + 10 + 0.0375 - 2 + 1 = 34.0375: a gain of 15.04.
    tiny_data["control"]["hysteresis"] = epsilon
    tiny_data["workload"]["intensities"] = [5]
    s = Scenario.model_validate(tiny_data)
    run = simulate(s, [DIAGONAL], keep_candidates=True, regret_against_optimum=False)["diagonal"]
    assert run.steps.tier.tolist() == (["t2"] if moves else ["t1"])
    chosen = run.decision(0)
    assert chosen[chosen.chosen].tier.tolist() == run.steps.tier.tolist()  # the explainer agrees


@pytest.mark.parametrize("model", ["queueing", "mmc"])
def test_hysteresis_applies_under_queueing_latency_too(tiny_data, model):
    tiny_data["latency_model"] = model
    tiny_data["workload"]["intensities"] = [5]
    base = Scenario.model_validate(tiny_data)
    sticky = base.updated(control={**base.control.model_dump(), "hysteresis": 1000})
    assert simulate(base, [DIAGONAL], regret_against_optimum=False)["diagonal"].steps.tier.tolist() == ["t2"]
    run = simulate(sticky, [DIAGONAL], keep_candidates=True, regret_against_optimum=False)["diagonal"]
    assert run.steps.tier.tolist() == ["t1"]
    assert run.decision(0).query("chosen").tier.tolist() == ["t1"]


def test_hysteresis_never_holds_an_infeasible_configuration(tiny_data):
    tiny_data["control"]["hysteresis"] = 1000
    tiny_data["workload"]["intensities"] = [10]  # (1, t1) cannot serve 1,100
    s = Scenario.model_validate(tiny_data)
    assert simulate(s, [DIAGONAL], regret_against_optimum=False)["diagonal"].steps.tier.tolist() == ["t2"]
