"""The paper preset reproduces the paper's claims about its three policies (golden test).

Counts pinned here are of two kinds. Those of the paper's setting (static latency, no delays)
are derived again by tests/support/reference_model.py, a second implementation of the model and the
three policies from their definitions. The others (queueing models, delays, the baselines) are
REGRESSION PINS: the code's own output when the tables in docs/beyond-the-paper.md were written,
held so that a change which moves them is seen and the docs are updated with it; they are
marked `regression_pin`.
"""

import pytest

from scaling_plane import (
    load_preset,
    simulate,
)
from tests.support.reference_model import reference_violations, some_configuration_is_feasible


@pytest.fixture(scope="module")
def runs():
    return simulate(load_preset("paper"))


def s(runs, key, metric):
    return runs[key].summary[metric]


def test_diagonal_scale_has_the_fewest_violations_at_most_five(runs):
    d = s(runs, "diagonal", "sla_violations")
    assert d <= 5
    assert d < s(runs, "horizontal", "sla_violations") and d < s(runs, "vertical", "sla_violations")


def test_diagonal_scale_has_the_lowest_latency_and_objective(runs):
    for metric in ("avg_latency", "avg_objective"):
        assert s(runs, "diagonal", metric) < min(s(runs, "horizontal", metric), s(runs, "vertical", metric)), metric


def test_diagonal_scale_costs_at_most_a_fifth_more_than_the_cheaper_baseline(runs):
    cheaper = min(s(runs, "horizontal", "avg_cost"), s(runs, "vertical", "avg_cost"))
    assert s(runs, "diagonal", "avg_cost") <= 1.2 * cheaper


def test_horizontal_only_is_slowest_and_violates_most(runs):
    h = s(runs, "horizontal", "sla_violations")
    assert 25 <= h <= 40
    assert h > s(runs, "vertical", "sla_violations")
    assert s(runs, "horizontal", "avg_latency") > max(s(runs, "diagonal", "avg_latency"), s(runs, "vertical", "avg_latency"))


def test_vertical_only_is_cheaper_than_horizontal_only(runs):
    assert s(runs, "vertical", "avg_cost") < s(runs, "horizontal", "avg_cost")


def test_each_policy_moves_the_way_the_paper_describes(runs):
    h, v, d = (runs[k].steps for k in ("horizontal", "vertical", "diagonal"))
    assert h.tier.nunique() == 1 and h.tier.iloc[0] == "medium"
    assert v.nodes.nunique() == 1
    assert d.nodes.nunique() > 1 and d.tier.nunique() > 1


def test_diagonal_scale_returns_to_a_cheaper_configuration_after_the_peak(runs):
    d = runs["diagonal"].steps
    peak = d[(d.step >= 20) & (d.step < 30)].cost.max()
    assert d[d.step >= 30].cost.min() < peak


# The tables in docs/beyond-the-paper.md, kept honest.
DOC_POLICIES = ("diagonal", "horizontal", "vertical", "lookahead_oracle", "optimum")


def test_the_static_counts_are_what_a_second_implementation_counts(runs):
    from scaling_plane import POLICIES

    sc = load_preset("paper")
    for key, count in (("diagonal", 3), ("horizontal", 31), ("vertical", 11)):
        assert reference_violations(sc, POLICIES[key]) == count == s(runs, key, "sla_violations"), key
    # the optimum enforces the SLA wherever it can, and every step has a feasible configuration
    assert all(some_configuration_is_feasible(sc, x) for x in sc.workload.intensities)
    assert simulate(sc, [POLICIES["optimum"]])["optimum"].summary["sla_violations"] == 0


@pytest.mark.regression_pin
@pytest.mark.parametrize("model, limit, violations", [
    ("static", 13.2, (3, 31, 11, 1, 0)),
    ("mmc", 13.2, (1, 50, 11, 1, 0)),
    ("queueing", 13.2, (31, 50, 31, 31, 30)),
    ("queueing", 30.0, (3, 50, 11, 1, 0)),
])
def test_latency_models_on_the_paper_preset(model, limit, violations):
    from scaling_plane import POLICIES

    s = load_preset("paper")
    s = s.updated(latency_model=model, sla={**s.sla.model_dump(), "max_latency": limit})
    runs = simulate(s, [POLICIES[k] for k in DOC_POLICIES], regret_against_optimum=False)
    assert tuple(runs[k].summary["sla_violations"] for k in DOC_POLICIES) == violations


@pytest.mark.regression_pin
@pytest.mark.parametrize("delays, violations", [
    ((0, 0, 1.0), (3, 1, 11, 31)), ((1, 0, 1.0), (5, 3, 11, 32)), ((0, 1, 1.0), (4, 2, 12, 31)),
    ((1, 1, 1.0), (5, 3, 12, 32)), ((2, 2, 1.0), (10, 8, 14, 34)), ((1, 1, 0.8), (6, 6, 12, 32)),
])
def test_provisioning_delays_on_the_paper_preset(delays, violations):
    from scaling_plane import POLICIES

    keys = ("diagonal", "lookahead_oracle", "vertical", "hpa")
    s = load_preset("paper")
    hd, vd, cap = delays
    s = s.updated(control={**s.control.model_dump(), "horizontal_delay": hd, "vertical_delay": vd,
                           "transition_capacity": cap})
    runs = simulate(s, [POLICIES[k] for k in keys], regret_against_optimum=False)
    assert tuple(runs[k].summary["sla_violations"] for k in keys) == violations


@pytest.mark.regression_pin
def test_every_policy_against_the_optimum_on_the_paper_preset():
    # diagonal, horizontal, vertical and optimum are derived again above; the rest are pins
    from scaling_plane import POLICIES

    runs = simulate(load_preset("paper"), POLICIES.values())
    regret = {k: r.summary["regret_violations"] for k, r in runs.items()}
    assert regret == {"diagonal": 3, "horizontal": 31, "vertical": 11, "lookahead": 3, "lookahead_oracle": 1,
                      "optimum": 0, "optimum_local": 1, "hpa": 31, "vpa": 10, "spanner_stepwise": 30,
                      "spanner_linear": 30, "peak": 0}
    assert runs["diagonal"].summary["regret_objective"] == pytest.approx(1.84, abs=0.01)
    assert min(r.summary["regret_objective"] for r in runs.values()) == 0
