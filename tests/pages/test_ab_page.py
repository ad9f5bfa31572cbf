"""The A/B page says truly what A is, and a long trace can be read as rolling means
(analysis.ab.rolling, checked by hand; the page through AppTest)."""

from __future__ import annotations

import base64
import json

import numpy as np
import pytest

from scaling_plane import load_preset, simulate
from scaling_plane.analysis import ab
from tests.support.app import app
from tests.support.paths import ROOT

COMPARE = str(ROOT / "pages" / "compare.py")


def values(data) -> np.ndarray:
    """A plotly array, plain or base64-typed ({"dtype": "f8", "bdata": ...})."""
    if isinstance(data, dict):
        return np.frombuffer(base64.b64decode(data["bdata"]), dtype=data["dtype"]).astype(float)
    return np.asarray(data, dtype=float)


def pin(at):
    next(b for b in at.button if b.label == "Pin the current scenario as A").click().run()
    assert not at.exception, [e.value for e in at.exception]


@pytest.mark.slow
def test_a_is_named_as_it_was_when_pinned():
    at = app(COMPARE)
    at.slider(key="sla_lat@0").set_value(9.0).run()  # an edit of the preset, then pinned
    pin(at)
    said = " ".join(m.value for m in at.markdown)
    assert "**A** is the scenario pinned from *paper (edited)*" in said
    at.session_state["ab_view"] = "Every step"
    at.run()
    next(b for b in at.button if b.label == "Reset to preset").click().run()  # B is the preset itself now
    said = " ".join(m.value for m in at.markdown)
    assert "pinned from *paper (edited)*" in said and "the sidebar's *paper*" in said


def test_rolling_means_by_hand():
    runs = simulate(load_preset())
    smooth = ab.rolling(runs, 3)
    raw, mean = runs["diagonal"].steps, smooth["diagonal"].steps
    for column in ("latency", "cost", "throughput", "objective"):
        x = raw[column].to_numpy(dtype=float)
        assert mean[column].iloc[0] == pytest.approx((x[0] + x[1]) / 2)  # the window is cut at the ends
        assert mean[column].iloc[10] == pytest.approx((x[9] + x[10] + x[11]) / 3)
        assert mean[column].iloc[-1] == pytest.approx((x[-2] + x[-1]) / 2)
    assert (mean.latency_violation == raw.latency_violation).all()  # the steps that break the SLA stay marked
    assert runs["diagonal"].steps is raw and raw.latency.iloc[10] == runs["diagonal"].steps.latency.iloc[10]
    assert ab.rolling(runs, 1)["diagonal"].steps.latency.tolist() == raw.latency.tolist()
    with pytest.raises(ValueError):
        ab.rolling(runs, 0)


def test_a_saturated_step_makes_its_windows_unbounded():
    paper = load_preset().updated(latency_model="queueing")
    run = simulate(paper)["horizontal"]
    saturated = run.steps.saturated.to_numpy()
    assert saturated.any() and not saturated.all()
    smooth = ab.rolling({"horizontal": run}, 5)["horizontal"].steps
    near = np.convolve(saturated, np.ones(5), mode="same") > 0
    assert (smooth.saturated.to_numpy() == near).all()
    assert np.isinf(smooth.latency[near]).all() and np.isfinite(smooth.latency[~near]).all()


@pytest.mark.slow
def test_a_long_trace_opens_as_rolling_means():
    at = app(COMPARE)
    at.radio(key="trace_mode@0").set_value("Generator").run()
    at.number_input(key="gen_diurnal_steps@0").set_value(1200).run()  # a diurnal trace of 1,200 steps
    assert len(at.session_state["scenario"].workload.intensities) == 1200
    pin(at)
    at.slider(key="sla_lat@0").set_value(9.0).run()
    assert at.session_state["ab_view"] == "Rolling mean"
    window = at.number_input(key="ab_window").value
    assert window == ab.default_window(len(at.session_state["scenario"].workload.intensities)) > 1
    spec = next(json.loads(c.proto.spec) for c in at.get("plotly_chart") if "ab_latency_over_time" in c.proto.id)
    b_line = next(t for t in spec["data"] if t["name"] == "B: DiagonalScale")
    expected = ab.rolling(simulate(at.session_state["scenario"]), window)["diagonal"].steps.latency
    assert np.allclose(values(b_line["y"]), expected.to_numpy())
    assert any(f"mean of {window} steps" in c.value for c in at.caption)
    assert {b.proto.label for b in at.get("download_button")} >= {f"ab_latency_over_time_rolling_{window}.png"}
