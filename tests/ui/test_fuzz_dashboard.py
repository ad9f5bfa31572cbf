"""Bad files in the dashboard: each uploader answers with a message beside it, never a
traceback, and the scenario stays as it was (AppTest, one session per uploader)."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import HealthCheck, given, settings

from scaling_plane import load_preset
from scaling_plane.model.scenario import ScenarioError, parse_scenario
from scaling_plane.ui.frame import escape_markdown
from tests.support.app import app
from tests.support.paths import ROOT
from tests.support.strategies import PAPER_DATA, mutated_scenarios

CALIBRATE = str(ROOT / "pages" / "calibrate.py")
SCENARIO_CASES = 25  # generated scenario files uploaded in one session (docs/safety.md)


def scenario_json(change) -> bytes:
    data = json.loads(json.dumps(PAPER_DATA))
    change(data)
    return json.dumps(data, allow_nan=True).encode()


HOSTILE_SCENARIOS = {
    "binary.json": b"\x89PNG\r\n\x1a\n\x00\x00",
    "empty.json": b"",
    "deep.json": b"[" * 100_000 + b"]" * 100_000,
    "list.json": b"[1, 2, 3]",
    "million.json": scenario_json(lambda d: d["workload"].__setitem__("intensities", [1.0] * 1_000_000)),
    "tiers.json": scenario_json(lambda d: d.__setitem__("tiers", [dict(d["tiers"][0], name=f"t{i}") for i in range(10_000)])),
    "huge.json": scenario_json(lambda d: d["tiers"][0].__setitem__("cost", 1e308)),
    "nan.json": scenario_json(lambda d: d["weights"].__setitem__("alpha", math.nan)),
    "key.json": scenario_json(lambda d: d.__setitem__("<b>\nbold</b>", 1)),
}


def sidebar_errors(at) -> list[str]:
    return [e.value for e in at.sidebar.error]


def upload_scenario(at, name: str, data: bytes):
    at.file_uploader(key=f"upload@{at.session_state['gen']}").set_value((name, data, "application/json")).run()
    assert not at.exception, [e.value for e in at.exception]
    return at


@pytest.mark.slow
def test_every_hostile_scenario_file_is_explained_and_the_scenario_kept():
    at = app()
    before = at.session_state["scenario"]
    for name, data in HOSTILE_SCENARIOS.items():
        upload_scenario(at, name, data)
        errors = sidebar_errors(at)
        assert len(errors) == 1 and name in errors[0], (name, errors)
        assert "\n" not in errors[0].strip()
        assert at.session_state["scenario"] == before, name


@pytest.mark.slow
@settings(max_examples=SCENARIO_CASES, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated_scenarios())
def test_a_generated_scenario_file_is_adopted_or_explained(text):
    at = upload_scenario(app(), "fuzz.json", text.encode())
    try:
        expected = parse_scenario(text, source="fuzz.json")
    except ScenarioError as exc:
        assert sidebar_errors(at) == [escape_markdown(str(exc))]  # shown as text, not Markdown
        assert at.session_state["scenario"] == load_preset("paper")
    else:
        assert not sidebar_errors(at) and at.session_state["scenario"] == expected


HOSTILE_TRACES = {
    "binary.csv": b"\x00\x01\x02",
    "empty.csv": b"",
    "negative.csv": b"rate\n10\n-5\n",
    "nan.csv": b"rate\n10\nnan\n",
    "huge.csv": b"rate\n10\n1e13\n",
    "cr.csv": b"rate\r10\r-3\r",  # old Mac line ends, a negative rate on line 3
    "text.csv": b"rate\nabc\n",
    "big.csv": b"rate\n" + b"1\n" * (3 * 2**20),
}


@pytest.mark.slow
def test_every_hostile_trace_file_is_explained_beside_the_control_and_the_trace_kept():
    at = app()
    before = at.session_state["scenario"]
    at.radio(key="trace_mode@0").set_value("CSV file").run()
    for name, data in HOSTILE_TRACES.items():
        at.file_uploader(key="trace_file@0").set_value((name, data, "text/csv")).run()
        assert not at.exception, (name, [e.value for e in at.exception])
        workload = next(e for e in at.sidebar.expander if e.label == "Workload")
        errors = [e.value for e in workload.error]
        assert errors and name in errors[0], (name, errors)
        assert at.session_state["scenario"] == before, name


HOSTILE_MEASUREMENTS = {
    "binary.csv": b"\x00garbage",
    "empty.csv": b"",
    "header.csv": b",,,\n1,2,3,4\n",
    "huge.csv": b"nodes,tier,throughput,latency\n2,small,1e300,4\n",
    "nodes.csv": b"nodes,tier,throughput,latency\n1e20,small,1000,4\n",
    "cr.csv": b"nodes,tier,throughput,latency\r2,small,-1000,4\r\n",  # old Mac line ends
}


@pytest.mark.slow
def test_every_hostile_measurement_file_is_explained_on_the_calibrate_page():
    at = app(CALIBRATE)
    before = at.session_state["scenario"]
    for name, data in HOSTILE_MEASUREMENTS.items():
        at.file_uploader(key="calibration_csv").set_value((name, data, "text/csv")).run()
        assert not at.exception, (name, [e.value for e in at.exception])
        errors = [e.value for e in at.main.error]
        assert len(errors) == 1 and name in errors[0], (name, errors)
        assert at.session_state["scenario"] == before, name

    at.radio(key="calibration_source").set_value("YCSB output files").run()
    for name, data in {"ycsb_2_small.txt": b"\x00\x01", "ycsb_4_large.txt": b"[OVERALL], Throughput(ops/sec), 1e400\n",
                       "ycsb_2_medium.txt": b"[OVERALL], Throughput(ops/sec), 1e13\n[READ], Operations, 10\n"
                                            b"[READ], AverageLatency(us), 5\n"}.items():
        at.file_uploader(key="calibration_ycsb").set_value([(name, data, "text/plain")]).run()
        assert not at.exception, (name, [e.value for e in at.exception])
        errors = [e.value for e in at.main.error]
        assert len(errors) == 1 and name in errors[0], (name, errors)
        assert at.session_state["scenario"] == before, name
