"""The What if page through AppTest: choose a sweep, run it, read its figures and its CSV."""

import base64
import io
import json

import numpy as np
import pandas as pd
import pytest

from scaling_plane import load_preset
from scaling_plane.analysis.sweep import Axis, SweepSpec, run_sweep
from tests.support.app import app
from tests.support.paths import ROOT

WHATIF = str(ROOT / "pages" / "whatif.py")


def values(data) -> np.ndarray:
    """A figure array as sent to the browser: a list, or plotly's typed-array form {dtype, bdata, shape}."""
    if isinstance(data, dict):
        shape = [int(n) for n in str(data.get("shape", "-1")).split(",")]
        return np.frombuffer(base64.b64decode(data["bdata"]), dtype=data["dtype"]).reshape(shape)
    return np.asarray(data)


def chart_ids(at):
    return [c.proto.id.split("chart-")[1] for c in at.get("plotly_chart")]


def run_button(at):
    return next(b for b in at.button if b.label == "Run sweep")


def test_before_a_sweep_the_page_offers_one_and_draws_nothing():
    at = app(WHATIF)
    assert at.title[0].value == "What if: sweep a parameter"
    assert not at.error and not chart_ids(at)
    assert at.selectbox(key="sweep_x").value == "sla.max_latency"
    # the default range is half to twice the scenario's own value
    assert at.number_input(key="sweep_x_low@sla.max_latency").value == load_preset().sla.max_latency / 2
    assert at.number_input(key="sweep_x_high@sla.max_latency").value == load_preset().sla.max_latency * 2
    assert not run_button(at).disabled


@pytest.mark.slow
def test_a_one_parameter_sweep_draws_lines_and_the_pareto_front_of_the_sweep_it_ran():
    at = app(WHATIF)
    at.number_input(key="sweep_x_points").set_value(5).run()
    run_button(at).click().run()
    assert not at.exception and not at.error
    assert chart_ids(at) == ["sweep_sla_violations", "pareto_sla_violations"]
    spec = SweepSpec(x=Axis(parameter="sla.max_latency", low=6.6, high=26.4, points=5),
                     policies=("diagonal", "horizontal", "vertical"))
    expected = run_sweep(load_preset(), spec).frame
    lines = json.loads(at.get("plotly_chart")[0].proto.spec)["data"]
    assert [t["name"] for t in lines] == ["DiagonalScale", "Horizontal-only", "Vertical-only"]
    assert values(lines[0]["y"]).tolist() == expected[expected.policy == "diagonal"].sla_violations.tolist()
    labels = [d.proto.label for d in at.get("download_button")]
    assert {"sweep_sla_violations.png", "pareto_sla_violations.png", "Sweep CSV"} <= set(labels)
    # the CSV offered is the sweep's frame
    shown = at.session_state["sweep_result"][2].frame
    pd.testing.assert_frame_equal(pd.read_csv(io.StringIO(shown.to_csv(index=False))),
                                  pd.read_csv(io.StringIO(expected.to_csv(index=False))))

    at.selectbox(key="sweep_metric").set_value("avg_cost").run()
    at.radio(key="pareto_metric").set_value("avg_latency").run()
    assert chart_ids(at) == ["sweep_avg_cost", "pareto_avg_latency"]


@pytest.mark.slow
def test_a_grid_draws_a_heatmap_per_policy():
    at = app(WHATIF)
    at.toggle(key="sweep_two").set_value(True).run()
    at.number_input(key="sweep_x_points").set_value(3).run()
    at.number_input(key="sweep_y_points").set_value(4).run()
    at.multiselect(key="sweep_policies").set_value(["diagonal", "hpa"]).run()
    run_button(at).click().run()
    assert not at.exception and not at.error
    heat = json.loads(at.get("plotly_chart")[0].proto.spec)["data"]
    maps = [t for t in heat if t["type"] == "heatmap"]
    assert len(maps) == 2 and values(maps[0]["z"]).shape == (4, 3)  # y points by x points


@pytest.mark.slow
def test_a_changed_scenario_marks_the_old_sweep_as_stale_until_run_again():
    at = app(WHATIF)
    at.number_input(key="sweep_x_points").set_value(2).run()
    run_button(at).click().run()
    assert not at.warning
    at.slider(key="w_alpha@0").set_value(5.0).run()
    assert any("earlier scenario" in w.value for w in at.warning)
    assert chart_ids(at)  # the old results stay on screen
    run_button(at).click().run()
    assert not at.warning
    assert at.session_state["sweep_result"][0].weights.alpha == 5.0


def test_bad_sweep_settings_are_explained_and_nothing_runs():
    at = app(WHATIF)
    at.number_input(key="sweep_x_low@sla.max_latency").set_value(30.0).run()
    assert any("give the smaller value first" in e.value for e in at.error)
    assert run_button(at).disabled
    at.number_input(key="sweep_x_low@sla.max_latency").set_value(0.0).run()
    assert any("sla.max_latency = 0 is not a valid scenario" in e.value for e in at.error)
    at.number_input(key="sweep_x_low@sla.max_latency").set_value(5.0).run()
    at.multiselect(key="sweep_policies").set_value([]).run()
    assert any("choose at least one policy" in e.value for e in at.error)
    assert run_button(at).disabled and "sweep_result" not in at.session_state
