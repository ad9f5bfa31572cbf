"""The paper preset reproduces the paper's claims about its three policies (golden test)."""

import pytest

from scaling_plane import load_preset, simulate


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
