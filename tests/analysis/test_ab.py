"""A/B: the current scenario against a pinned one, in the model, the figures and the page."""

import math

import numpy as np
import pandas as pd
import pytest

from scaling_plane import figures as F
from scaling_plane import load_preset, simulate, summary_frame
from scaling_plane.analysis import ab
from scaling_plane.model.scenario import Source
from tests.support.app import app, chart
from tests.support.paths import ROOT

COMPARE = str(ROOT / "pages" / "compare.py")


@pytest.fixture(scope="module")
def paper():
    return load_preset()


def tighter(s, max_latency=8.0):
    return s.updated(sla={**s.sla.model_dump(), "max_latency": max_latency})


def longer(s, intensities):
    return s.updated(workload={**s.workload.model_dump(), "intensities": intensities})


def violations(run, sla) -> int:
    """SLA violations counted from the steps, by the rule in the README."""
    s = run.steps
    return int(((s.latency > sla.max_latency) | (s.throughput < s.required_throughput * sla.throughput_buffer)).sum())


# ---- summary_deltas


@pytest.mark.slow
def test_deltas_are_b_minus_a_of_two_independent_runs(paper):
    b_scenario = tighter(paper)
    a, b = simulate(paper), simulate(b_scenario)
    d = ab.summary_deltas(summary_frame(a), summary_frame(b)).set_index("policy")
    assert list(d.index) == ["diagonal", "horizontal", "vertical"]
    for key in a:
        for k in ("avg_latency", "avg_cost", "total_cost", "avg_objective", "sla_violations", "regret_objective"):
            assert d.loc[key, f"{k}_a"] == pytest.approx(a[key].summary[k])
            assert d.loc[key, f"{k}_delta"] == pytest.approx(b[key].summary[k] - a[key].summary[k]), (key, k)
        moves = lambda run: int((run.steps.move != "hold").sum())  # noqa: E731
        assert d.loc[key, "moves_delta"] == moves(b[key]) - moves(a[key])
    # the tighter limit is broken more often, and the delta says by how much
    diagonal = violations(b["diagonal"], b_scenario.sla) - violations(a["diagonal"], paper.sla)
    assert diagonal > 0 and d.loc["diagonal", "sla_violations_delta"] == diagonal


@pytest.mark.slow
def test_a_policy_compared_on_one_side_only(paper):
    b_scenario = paper.updated(policies={**paper.policies.model_dump(), "compare": ["hpa", "diagonal"]})
    a, b = simulate(paper), simulate(b_scenario)
    d = ab.summary_deltas(summary_frame(a), summary_frame(b))
    assert list(d.policy) == ["hpa", "diagonal", "horizontal", "vertical"]  # B's order, then A's others
    assert list(d.label) == ["Kubernetes HPA", "DiagonalScale", "Horizontal-only", "Vertical-only"]
    row = d.set_index("policy")
    assert math.isnan(row.loc["hpa", "avg_cost_a"]) and math.isnan(row.loc["hpa", "avg_cost_delta"])
    assert row.loc["hpa", "avg_cost_b"] == pytest.approx(b["hpa"].summary["avg_cost"])
    assert math.isnan(row.loc["vertical", "sla_violations_b"]) and math.isnan(row.loc["vertical", "sla_violations_delta"])
    assert row.loc["diagonal", "avg_cost_delta"] == 0  # the same scenario for DiagonalScale


def test_identical_scenarios_differ_by_zero_everywhere(paper):
    s = paper.updated(policies={**paper.policies.model_dump(), "compare": ["diagonal", "hpa", "optimum"]})
    d = ab.summary_deltas(summary_frame(simulate(s)), summary_frame(simulate(s)))
    deltas = d[[c for c in d if c.endswith("_delta")]]
    assert deltas.shape[1] == len(ab.DELTA_KEYS)
    assert (deltas.to_numpy() == 0).all()


def test_unbounded_latencies():
    def frame(latency):
        return pd.DataFrame({"policy": ["p"], "label": ["P"], "avg_latency": [latency]})

    delta = lambda a, b: ab.summary_deltas(frame(a), frame(b)).avg_latency_delta.iloc[0]  # noqa: E731
    assert delta(math.inf, math.inf) == 0  # both unbounded: no change, not NaN
    assert delta(4.0, math.inf) == math.inf
    assert delta(math.inf, 4.0) == -math.inf
    assert delta(4.0, 2.5) == -1.5


# ---- describe_changes


def test_describe_changes_in_words(paper):
    assert ab.describe_changes(paper, paper) == "no changes"
    edited = tighter(paper).updated(weights={**paper.weights.model_dump(), "alpha": 5})
    assert ab.describe_changes(paper, edited) == "weights.alpha 10.8 -> 5; sla.max_latency 13.2 -> 8"
    assert ab.describe_changes(paper, longer(paper, [60.0] * 120)) == "workload.intensities: 50 steps -> 120 steps"
    shifted = list(paper.workload.intensities)
    shifted[20:30] = [150.0] * 10
    assert ab.describe_changes(paper, longer(paper, shifted)) == "workload.intensities changed (10 of 50 steps)"
    tiers = [t.model_dump() for t in paper.tiers]
    tiers[2]["cost"] = 0.4
    assert ab.describe_changes(paper, paper.updated(tiers=tiers)) == "tiers[large].cost 0.372 -> 0.4"
    assert ab.describe_changes(paper, paper.updated(tiers=tiers[:3])) == "tiers: 4 tiers -> 3 tiers"
    compare = paper.updated(policies={**paper.policies.model_dump(), "compare": ["diagonal", "hpa"]}, latency_model="mmc")
    assert ab.describe_changes(paper, compare) == (
        "latency_model static -> mmc; policies.compare [diagonal, horizontal, vertical] -> [diagonal, hpa]")


def test_describe_changes_leaves_provenance_out_and_counts_the_rest(paper):
    relabelled = paper.with_trace(paper.workload.intensities, Source(kind="generator", name="phases"))
    assert ab.describe_changes(paper, relabelled) == "only where the values came from (provenance)"
    traced = paper.with_trace([60.0] * 70, Source(kind="generator", name="phases"))
    assert ab.describe_changes(paper, traced) == "workload.intensities: 50 steps -> 70 steps"
    many = tighter(paper).updated(name="other", latency_model="mmc")
    assert ab.describe_changes(paper, many, limit=2) == "name paper -> other; sla.max_latency 13.2 -> 8; and 1 more"


# ---- overlaid figures


@pytest.fixture(scope="module")
def pair(paper):
    b = tighter(paper)
    return paper, b, simulate(paper), simulate(b)


def lines(fig):
    """The legend's entries (policy lines and demand lines) by name."""
    return {t.name: t for t in fig.data if t.showlegend is not False}


def test_overlay_draws_a_faded_a_beside_b_in_the_same_colours(pair):
    a, b, runs_a, runs_b = pair
    fig = F.latency_over_time(runs_b, b.sla.max_latency, runs_a, a.sla.max_latency)
    named = lines(fig)
    labels = [r.label for r in runs_a.values()]
    assert set(named) == {f"{side}: {label}" for side in "AB" for label in labels}
    for key, run in runs_a.items():
        first, second = named[f"A: {run.label}"], named[f"B: {run.label}"]
        assert first.line.color == second.line.color == F.POLICY_COLORS[key]
        assert first.opacity == F.FADED < 1 and second.opacity is None
        assert first.line.dash == "dot" and first.line.width < second.line.width
        assert first.legendgroup != second.legendgroup  # each side of a policy shows and hides on its own
        np.testing.assert_allclose(np.asarray(first.y, dtype=float), run.steps.latency)
        np.testing.assert_allclose(np.asarray(second.y, dtype=float), runs_b[key].steps.latency)
        marks = [t for t in fig.data if t.name.startswith(f"A: {run.label}: ") and t.name.endswith(" violated")]
        assert marks or not (run.steps.latency_violation | run.steps.throughput_violation).any()
        assert all(m.legendgroup == first.legendgroup and m.opacity == F.FADED for m in marks)
    # A is drawn first, behind B
    order = [t.name for t in fig.data]
    assert max(order.index(f"A: {label}") for label in labels) < min(order.index(f"B: {label}") for label in labels)


def test_both_limits_are_drawn_when_they_differ(pair):
    a, b, runs_a, runs_b = pair
    fig = F.latency_over_time(runs_b, b.sla.max_latency, runs_a, a.sla.max_latency)
    assert sorted(s.y0 for s in fig.layout.shapes) == [8.0, 13.2]
    assert {n.text for n in fig.layout.annotations} == {"B: max latency 8", "A: max latency 13.2"}
    same = F.latency_over_time(runs_a, a.sla.max_latency, runs_a, a.sla.max_latency)
    assert [s.y0 for s in same.layout.shapes] == [13.2]
    assert [n.text for n in same.layout.annotations] == ["max latency 13.2"]


def test_overlay_of_traces_of_different_lengths(paper):
    b = longer(paper, [60.0] * 30 + [180.0] * 40)
    runs_a, runs_b = simulate(paper), simulate(b)
    figs = [F.latency_over_time(runs_b, b.sla.max_latency, runs_a, paper.sla.max_latency),
            F.throughput_over_time(runs_b, b.sla.throughput_buffer, runs_a, paper.sla.throughput_buffer),
            F.cost_over_time(runs_b, runs_a), F.objective_over_time(runs_b, runs_a)]
    for fig in figs:
        named = lines(fig)
        assert len(named["A: DiagonalScale"].x) == 50 and len(named["B: DiagonalScale"].x) == 70
        assert list(named["B: DiagonalScale"].x) == list(range(70))
    demand = lines(figs[1])
    required = lambda s: np.asarray(s.workload.intensities) * s.workload.throughput_per_intensity  # noqa: E731
    np.testing.assert_allclose(np.asarray(demand["A: required"].y, dtype=float), required(paper))
    np.testing.assert_allclose(np.asarray(demand["B: required"].y, dtype=float), required(b))
    assert f"A: required x buffer {paper.sla.throughput_buffer:g}" in demand
    cost = lines(figs[2])
    np.testing.assert_allclose(np.asarray(cost["B: DiagonalScale"].y, dtype=float), runs_b["diagonal"].steps.cost)


def test_a_demand_equal_to_bs_is_drawn_once(pair):
    a, b, runs_a, runs_b = pair  # only the latency limit differs
    fig = F.throughput_over_time(runs_b, b.sla.throughput_buffer, runs_a, a.sla.throughput_buffer)
    assert {"required", f"required x buffer {b.sla.throughput_buffer:g}"} <= set(lines(fig))
    assert not [n for n in lines(fig) if "required" in n and n.startswith(("A: ", "B: "))]


# ---- the page


def delta_table(at):
    """The A/B summary: metrics as rows, (policy, side) columns."""
    return at.main.dataframe[0].value


def test_the_page_explains_the_flow_before_anything_is_pinned():
    at = app(COMPARE)
    assert not at.error and at.title[0].value.startswith("A/B")
    text = " ".join(m.value for m in at.main.markdown)
    assert "Pin the current scenario as **A**" in text and "sidebar" in text
    assert [b.label for b in at.main.button] == ["Pin the current scenario as A"]
    assert not at.get("plotly_chart") and not at.main.dataframe


@pytest.mark.slow
def test_pin_change_and_compare():
    at = app(COMPARE)
    at.main.button[0].click().run()
    assert at.session_state["pinned"] == load_preset()
    assert "From A to B: no changes." in " ".join(m.value for m in at.main.markdown)
    at.slider(key="sla_lat@0").set_value(8.0).run()
    assert not at.exception and not at.error
    assert "From A to B: sla.max_latency 13.2 -> 8." in " ".join(m.value for m in at.main.markdown)

    a, b = load_preset(), tighter(load_preset())
    assert at.session_state["scenario"] == b
    runs_a, runs_b = simulate(a), simulate(b)
    table = delta_table(at)
    expected = violations(runs_b["diagonal"], b.sla) - violations(runs_a["diagonal"], a.sla)
    assert expected > 0
    assert table.loc["SLA violations", ("DiagonalScale", "Δ")] == expected
    assert table.loc["SLA violations", ("DiagonalScale", "A")] == violations(runs_a["diagonal"], a.sla)
    assert table.loc["Avg. cost /h", ("Vertical-only", "B")] == pytest.approx(runs_b["vertical"].summary["avg_cost"])
    spec = chart(at, "ab_latency_over_time")
    names = {t["name"] for t in spec["data"]}
    assert {"A: DiagonalScale", "B: DiagonalScale"} <= names
    assert {s["y0"] for s in spec["layout"]["shapes"]} == {8.0, 13.2}


@pytest.mark.slow
def test_each_tab_draws_its_overlay():
    at = app(COMPARE)
    at.main.button[0].click().run()
    for label, stem in (("Throughput against demand", "throughput"), ("Cost", "cost"), ("Objective", "objective")):
        at.session_state["ab_over_time_tab"] = label
        at.run()
        drawn = [c.proto.id.split("chart-")[1] for c in at.get("plotly_chart")]
        assert not at.exception and drawn == [f"ab_{stem}_over_time"]
        assert "A: Horizontal-only" in {t["name"] for t in chart(at, f"ab_{stem}_over_time")["data"]}
    # every overlaid figure can be downloaded, whichever tab is open
    labels = {d.proto.label for d in at.get("download_button")}
    assert {f"ab_{m}_over_time.png" for m in ("latency", "throughput", "cost", "objective")} <= labels


@pytest.mark.slow
def test_pin_again_and_unpin():
    at = app(COMPARE)
    at.main.button[0].click().run()
    at.slider(key="sla_lat@0").set_value(8.0).run()
    pin_again = next(b for b in at.main.button if b.label == "Pin again")
    pin_again.click().run()
    assert at.session_state["pinned"].sla.max_latency == 8.0
    assert "From A to B: no changes." in " ".join(m.value for m in at.main.markdown)
    next(b for b in at.main.button if b.label == "Unpin").click().run()
    assert "pinned" not in at.session_state
    assert [b.label for b in at.main.button] == ["Pin the current scenario as A"]
    assert not at.get("plotly_chart")
