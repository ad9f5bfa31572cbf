"""Utilization-sensitive latency: M/M/1 (the paper's proposal) and M/M/c, and saturation."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from scaling_plane import (
    Plane,
    Policy,
    Scenario,
    simulate,
)
from scaling_plane.model.surfaces import SATURATION_UTILIZATION, erlang_c, queueing_factor, scored_factor

PHI2 = 1 / (1 + 0.1 * math.log(2))


def queueing(tiny_data, model="queueing", **workload):
    tiny_data["latency_model"] = model
    tiny_data["workload"].update(workload)
    return Scenario.model_validate(tiny_data)


def test_mm1_latency_is_base_over_one_minus_u(tiny_data):
    plane = Plane(queueing(tiny_data))
    step = plane.at(5.0)  # lambda_req = 500
    # (1,t1): L = 4.5, T = 1000, u = 0.5 -> 9;  (1,t2): L = 2.5, T = 2000, u = 0.25 -> 10/3
    assert step.utilization[0].tolist() == pytest.approx([0.5, 0.25])
    assert step.latency[0].tolist() == pytest.approx([9.0, 2.5 / 0.75])
    assert not step.saturated.any()


def test_mmc_with_two_servers_has_the_closed_form_one_over_one_minus_u_squared(tiny_data):
    plane = Plane(queueing(tiny_data, "mmc"))
    step = plane.at(5.0)
    u = 500 / (4000 * PHI2)  # (2, t2)
    base = 2 + math.log(2) + 1  # node latency 2, coordination ln 2 + 0.5 * 2
    assert step.latency[1, 1] == pytest.approx(base / (1 - u**2))
    assert step.latency[0, 0] == pytest.approx(9.0)  # one node: M/M/c is M/M/1


def test_erlang_c_matches_the_textbook_values():
    assert erlang_c(1, 0.7) == pytest.approx(0.7)
    assert erlang_c(2, 0.5) == pytest.approx(2 * 0.25 / 1.5)
    # c = 3, a = 2 (u = 2/3): C = (a^3/3!)/(1-u) / (1 + a + a^2/2 + (a^3/3!)/(1-u)) = 4/9
    assert erlang_c(3, 2 / 3) == pytest.approx(4 / 9)


@given(st.floats(0, 0.999), st.floats(0, 0.999), st.integers(1, 64))
def test_mmc_factor_lies_between_no_queue_and_mm1_and_grows_with_load(u1, u2, c):
    lo, hi = sorted((u1, u2))
    mmc = queueing_factor("mmc", np.array([lo, hi]), c)
    mm1 = queueing_factor("queueing", np.array([lo, hi]), c)
    assert np.all(mmc >= 1 - 1e-12) and np.all(mmc <= mm1 * (1 + 1e-9))
    assert mmc[0] <= mmc[1] * (1 + 1e-12)


@given(st.floats(0, 50), st.floats(0, 50), st.sampled_from(["queueing", "mmc"]), st.integers(1, 16))
def test_the_scored_factor_is_finite_and_increasing_at_any_load(u1, u2, model, c):
    lo, hi = sorted((u1, u2))
    f = scored_factor(model, np.array([lo, hi]), c)
    assert np.all(np.isfinite(f)) and f[0] <= f[1] * (1 + 1e-12)
    if hi < SATURATION_UTILIZATION:
        assert f[1] == pytest.approx(queueing_factor(model, hi, c))


def test_saturated_configuration_is_infeasible_with_unbounded_latency(tiny_data):
    plane = Plane(queueing(tiny_data))
    step = plane.at(10.0)  # lambda_req = 1000 = T(1, t1)
    assert step.saturated[0, 0] and step.utilization[0, 0] == 1.0
    assert step.latency[0, 0] == math.inf and not step.latency_ok[0, 0]
    assert np.isfinite(step.objective).all()  # scored at 99% utilization, times u / 0.99
    assert step.objective[0, 0] == pytest.approx(10 * 4.5 * 100 / 0.99 + 5 + 0.5 * 300 / 1000 - 1)
    reason = plane.to_frame(10.0).set_index(["nodes", "tier"]).loc[(1, "t1"), "why_infeasible"]
    assert reason.startswith("saturated")


class Hold(Policy):
    key, label = "hold", "Hold"

    def plan(self, plane, intensities, start):
        return np.full(len(intensities), start)


def test_saturated_steps_are_counted_not_averaged(tiny_data):
    s = queueing(tiny_data, intensities=[5, 10, 10])
    summary = simulate(s, [Hold()], regret_against_optimum=False)["hold"].summary
    assert summary["saturated_steps"] == 2
    assert summary["avg_latency"] == pytest.approx(9.0) and summary["max_latency"] == pytest.approx(9.0)
    assert summary["latency_violations"] == 2 and summary["sla_violations"] == 2
    assert math.isfinite(summary["avg_objective"])
    everything_saturated = simulate(queueing(tiny_data, intensities=[10]), [Hold()], regret_against_optimum=False)
    assert everything_saturated["hold"].summary["avg_latency"] == math.inf


def test_policies_under_queueing_avoid_saturation_when_they_can(tiny_data):
    runs = simulate(queueing(tiny_data, intensities=[5, 9, 9, 5]))
    for run in runs.values():
        assert run.summary["saturated_steps"] == 0
        assert np.isfinite(run.steps.latency).all()


def test_static_model_keeps_the_linear_objective(tiny):
    plane = Plane(tiny)
    for x in (0.0, 3.0, 17.5):
        ev = plane.evaluate(np.arange(4), x)
        expected = (plane.objective_static + x * plane.objective_per_intensity).ravel()
        assert ev.objective == pytest.approx(expected)
        assert not ev.saturated.any() and (ev.latency == plane.latency.ravel()).all()
