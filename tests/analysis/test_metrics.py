"""The metric registry (analysis/metrics.py): every number a run is summarised by has one entry,
and the tables, the A/B verdicts and the sweep's labels read that entry."""

from scaling_plane import figures as F
from scaling_plane import load_preset, simulate, summary_frame
from scaling_plane.analysis import ab
from scaling_plane.analysis.metrics import METRICS, REGRET_KEYS, SUMMARY_KEYS, TABLE_ORDER, label
from scaling_plane.analysis.sweep import Axis, SweepSpec, run_sweep
from scaling_plane.figures.sweeps import sweep_lines


def test_every_measured_number_has_an_entry():
    frame = summary_frame(simulate(load_preset("paper")))
    measured = set(frame.columns) - {"policy", "label"}
    assert measured == set(SUMMARY_KEYS) | set(REGRET_KEYS)
    assert measured <= set(METRICS) and set(TABLE_ORDER) <= set(METRICS)


def test_formats_by_hand():
    assert f"{0.5:{METRICS['regret_objective'].spec}}" == "+0.50"
    assert f"{1234:{METRICS['sla_violations'].spec}}" == "1,234"
    assert METRICS["sla_violations"].printf == "%.0f"
    assert METRICS["regret_violations"].printf == "%+.0f" and METRICS["regret_violations"].unsigned == ",.0f"


def test_verdicts_and_labels_come_from_the_registry():
    # throughput follows demand and moves are means: no verdict; violations, cost and regrets: lower is better
    assert {"avg_throughput", "avg_required_throughput", "moves", "horizontal_moves"}.isdisjoint(ab.LOWER_IS_BETTER)
    assert {"sla_violations", "avg_cost", "avg_latency", "regret_objective"} <= ab.LOWER_IS_BETTER
    assert ab.LOWER_IS_BETTER == {k for k in ab.DELTA_KEYS if METRICS[k].lower_is_better}
    assert label("avg_cost") == "Average cost per hour" == METRICS["avg_cost"].label
    spec = SweepSpec(x=Axis(parameter="weights.beta", low=5, high=10, points=2), policies=("diagonal",))
    fig = sweep_lines(run_sweep(load_preset("paper"), spec), "avg_cost")
    assert F.spec_of(fig)["layout"]["yaxis"]["title"]["text"] == "Average cost per hour"
