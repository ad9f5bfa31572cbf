"""Bad input, systematically: every file a user can hand us is either used or refused in one line.

Hypothesis mutates a valid scenario file (wrong types, missing and extra fields,
negative, zero, NaN, infinity, 1e308, empty and huge lists, unicode and very long
text) and makes up trace CSVs, benchmark CSVs and YCSB output from hostile cells
and random bytes. Each reader must return a usable result or raise its own error
with a one-line message, never anything else; the command line must answer with
exit status 0 or 2 and, for 2, one line on stderr. The numbers of cases are the
CASES below (docs/safety.md quotes their total).
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from scaling_plane import (
    simulate,
)
from scaling_plane.cli import main
from scaling_plane.data.calibrate import (
    CalibrationError,
    fit,
    measurements_frame,
    read_measurements_csv,
    read_ycsb,
    ycsb_name_hint,
)
from scaling_plane.model.scenario import ScenarioError, parse_scenario
from scaling_plane.model.traces import MAX_STEPS, TraceError, read_trace_csv
from tests.support.strategies import LEAVES, PAPER, PAPER_DATA, mutated_scenarios

CASES = {
    "scenario JSON, mutated": 500,
    "scenario JSON, any bytes": 150,
    "scenario JSON through the CLI": 60,
    "trace CSV": 400,
    "trace CSV through the CLI": 40,
    "benchmark CSV (read and fitted)": 250,
    "benchmark CSV through the CLI": 30,
    "YCSB output (read and fitted)": 250,
    "YCSB output through the CLI": 30,
    "YCSB file names": 200,
}
FUZZ = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def one_line(message: str) -> None:
    assert message and "\n" not in message and "Traceback" not in message, message
    assert len(message) < 1500, f"{len(message)} characters: {message[:200]}..."


def check_scenario_text(text: str | bytes) -> None:
    try:
        scenario = parse_scenario(text, source="fuzz.json")
    except ScenarioError as exc:
        one_line(str(exc))
    else:  # accepted: it must also run
        for run in simulate(scenario, regret_against_optimum=False).values():
            assert len(run.states) == len(scenario.workload.intensities)


@pytest.mark.slow
@settings(max_examples=CASES["scenario JSON, mutated"], **FUZZ)
@given(mutated_scenarios())
def test_a_mutated_scenario_file_loads_and_runs_or_is_refused_in_one_line(text):
    check_scenario_text(text)


@pytest.mark.slow
@settings(max_examples=CASES["scenario JSON, any bytes"], **FUZZ)
@given(st.one_of(st.binary(max_size=300), st.text(max_size=300).map(str.encode),
                 st.recursive(LEAVES, lambda kids: st.lists(kids, max_size=3) | st.dictionaries(st.text(max_size=5), kids, max_size=3),
                              max_leaves=12).map(lambda v: json.dumps(v, allow_nan=True).encode())))
def test_any_bytes_as_a_scenario_file_are_refused_in_one_line(data):
    check_scenario_text(data)


@pytest.mark.parametrize("text, expected", [
    ("[" * 100_000 + "]" * 100_000, "nests its JSON too deeply"),
    ('{"a": ' * 50_000 + "1" + "}" * 50_000, "nests its JSON too deeply"),
    (" " * (5 * 2**20 + 1), "larger than 5 MiB"),
    ("\ufeff" + PAPER.to_json(), "not valid JSON"),
    ("null", "must hold a JSON object"),
    ("", "not valid JSON"),
])
def test_pathological_files_are_refused_with_their_reason(text, expected):
    with pytest.raises(ScenarioError, match=expected) as caught:
        parse_scenario(text, source="fuzz.json")
    one_line(str(caught.value))


@pytest.mark.slow
@pytest.mark.parametrize("change, expected", [
    (lambda d: d["workload"].__setitem__("intensities", [1.0] * 1_000_000), "at most 100,000 entries (got 1,000,000)"),
    (lambda d: d.__setitem__("tiers", [dict(d["tiers"][0], name=f"t{i}") for i in range(10_000)]),
     "tiers: must have at most 64 entries (got 10,000)"),
    (lambda d: d.__setitem__("node_counts", list(range(1, 129))) or d.__setitem__(
        "tiers", [dict(d["tiers"][0], name=f"t{i}") for i in range(33)]), "make 4,224 configurations; at most 4,096"),
    (lambda d: d.__setitem__("node_counts", [2, 10**9]), "must be at most 1,000 (got 1,000,000,000)"),
    (lambda d: d["tiers"][0].__setitem__("cost", 1e308), "tiers[0].cost: must be at most 1e+12 in size (got 1e+308)"),
    (lambda d: d["coefficients"].__setitem__("theta", 1e6), "coefficients.theta: must be <= 10"),
    (lambda d: d["weights"].__setitem__("beta", math.nan), "weights.beta: must be a finite number"),
    (lambda d: d.__setitem__("name", "é" * 10_000), "name: must have at most 100 characters"),
    (lambda d: d.__setitem__("node_counts", []), "node_counts: must not be empty"),
])
def test_each_limit_is_named_when_hit(change, expected):
    data = json.loads(json.dumps(PAPER_DATA))
    change(data)
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(json.dumps(data, allow_nan=True), source="big.json")
    assert expected in str(caught.value)
    one_line(str(caught.value))


def run_cli(*args: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(list(args))
    return code, out.getvalue(), err.getvalue()


def check_cli(code: int, err: str) -> None:
    assert code in (0, 2), (code, err)
    if code == 2:
        assert err.startswith("error: ") and err.count("\n") == 1, err
        one_line(err.strip())
    else:
        assert err == ""


def write(data: str | bytes, name: str) -> Path:
    path = Path(tempfile.mkdtemp()) / name
    path.write_bytes(data.encode("utf-8", "surrogatepass") if isinstance(data, str) else data)
    return path


@settings(max_examples=CASES["scenario JSON through the CLI"], **FUZZ)
@given(st.one_of(mutated_scenarios(), st.binary(max_size=100).map(lambda b: b.decode("latin-1"))))
def test_the_cli_answers_any_scenario_file_with_0_or_2_and_one_line(text):
    code, out, err = run_cli("simulate", "--scenario", str(write(text, "fuzz.json")), "--format", "json")
    check_cli(code, err)
    if code == 0:
        assert json.loads(out)["policies"]


# ----------------------------------------------------------------- trace CSV
CELLS = st.one_of(
    st.floats().map(repr), st.integers(-10**20, 10**20).map(str), st.text(max_size=8), st.just(""),
    st.sampled_from(["nan", "inf", "-1", "1e400", "0x10", "1_000", "  5 ", "5,5", "12", "3.5", "0", "1e5"]),
)


@st.composite
def csv_files(draw, header_pool=None) -> bytes:
    width = draw(st.integers(1, 4))
    names = st.sampled_from(header_pool) | st.text(max_size=8) if header_pool else st.text(max_size=8)
    header = draw(st.lists(names, min_size=width, max_size=width))
    rows = draw(st.lists(st.lists(CELLS, min_size=0, max_size=width + 1), max_size=30))
    if draw(st.booleans()):
        buffer = io.StringIO()
        csv.writer(buffer).writerows([header, *rows])
        text = buffer.getvalue()
    else:
        text = "\n".join(",".join(r) for r in [header, *rows])
    encoding = draw(st.sampled_from(["utf-8", "utf-8", "utf-8", "utf-16", "latin-1"]))
    return text.encode(encoding, errors="replace")


TRACE_FILES = st.one_of(csv_files(), st.binary(max_size=200))
STEPS = st.one_of(st.none(), st.integers(-5, 200_000), st.sampled_from([0, 1, MAX_STEPS, MAX_STEPS + 1]))
SCALES = st.one_of(st.none(), st.tuples(st.floats(), st.floats()), st.sampled_from([(0.0, 0.0), (200.0, 20.0)]))


@pytest.mark.slow
@settings(max_examples=CASES["trace CSV"], **FUZZ)
@given(TRACE_FILES, st.one_of(st.none(), st.text(max_size=8)), STEPS, SCALES)
def test_a_trace_csv_gives_a_usable_trace_or_a_one_line_reason(data, column, steps, scale):
    try:
        trace = read_trace_csv(data, "fuzz.csv", column=column, steps=steps, scale=scale)
    except TraceError as exc:
        one_line(str(exc))
    else:
        values = np.asarray(trace.intensities)
        assert 1 <= values.size <= MAX_STEPS and np.isfinite(values).all() and (values >= 0).all()
        assert PAPER.with_trace(trace.intensities, PAPER.provenance.trace)  # the scenario takes it


@settings(max_examples=CASES["trace CSV through the CLI"], **FUZZ)
@given(TRACE_FILES)
def test_the_cli_answers_any_trace_file_with_0_or_2_and_one_line(data):
    code, _, err = run_cli("simulate", "--trace", str(write(data, "fuzz.csv")), "--format", "csv")
    check_cli(code, err)


# ----------------------------------------------------------------- benchmark CSV
MEASUREMENT_HEADERS = ["nodes", "tier", "throughput", "latency", "p99", "read_ratio", "latency_us", "Latency (s)",
                       "H", "ops_per_sec", "node_count", "mean_latency", "junk"]


@st.composite
def measurement_files(draw) -> bytes:
    """A plausible benchmark table with a few hostile cells, or a table made of hostile cells."""
    if draw(st.integers(0, 4)) == 0:
        return draw(csv_files(MEASUREMENT_HEADERS))
    header = ["nodes", "tier", "throughput", draw(st.sampled_from(["latency", "latency_us", "Latency (s)"]))]
    header += draw(st.lists(st.sampled_from(MEASUREMENT_HEADERS), max_size=2, unique=True))
    positive = st.floats(1e-3, 1e6).map(lambda v: f"{v:.6g}")
    plausible = {"nodes": st.sampled_from(PAPER.node_counts).map(str), "tier": st.sampled_from(PAPER.tier_names),
                 "read_ratio": st.floats(0, 1).map(lambda v: f"{v:.3f}")}
    rows = [[draw(plausible.get(h, positive)) for h in header] for _ in range(draw(st.integers(0, 12)))]
    for _ in range(draw(st.integers(0, 2)) if rows else 0):  # a few hostile cells
        rows[draw(st.integers(0, len(rows) - 1))][draw(st.integers(0, len(header) - 1))] = draw(CELLS)
    return "\n".join(",".join(r) for r in [header, *rows]).encode()


def check_fit(measurements) -> None:
    result = fit(PAPER, measurements)
    assert all(math.isfinite(v) for v in result.coefficients.model_dump().values())


@pytest.mark.slow
@settings(max_examples=CASES["benchmark CSV (read and fitted)"], **FUZZ)
@given(st.one_of(measurement_files(), st.binary(max_size=200)), st.sampled_from(["ms", "us", "s", "parsecs"]))
def test_a_benchmark_csv_is_read_and_fitted_or_refused_in_one_line(data, unit):
    try:
        check_fit(read_measurements_csv(data, source="bench.csv", latency_unit=unit))
    except CalibrationError as exc:
        one_line(str(exc))


@settings(max_examples=CASES["benchmark CSV through the CLI"], **FUZZ)
@given(measurement_files())
def test_the_cli_answers_any_benchmark_csv_with_0_or_2_and_one_line(data):
    code, _, err = run_cli("calibrate", "--csv", str(write(data, "bench.csv")))
    check_cli(code, err)


# ----------------------------------------------------------------- YCSB output
YCSB_LINE = st.one_of(
    st.builds(lambda s, m, v: f"[{s}], {m}, {v}",
              st.sampled_from(["OVERALL", "READ", "UPDATE", "INSERT", "SCAN", "READ-MODIFY-WRITE", "CLEANUP",
                               "READ-FAILED", "junk", ""]),
              st.sampled_from(["Throughput(ops/sec)", "Operations", "AverageLatency(us)", "AverageLatency(ms)",
                               "99thPercentileLatency(us)", "RunTime(ms)", "Return=OK", ""]),
              CELLS),
    st.text(max_size=30),
)


@st.composite
def ycsb_files(draw) -> str:
    """A plausible YCSB report with hostile lines mixed in, or hostile lines only."""
    lines = draw(st.lists(YCSB_LINE, max_size=6))
    if draw(st.booleans()):
        value = lambda: f"{draw(st.floats(1e-2, 1e6)):.6g}"  # noqa: E731
        lines += [f"[OVERALL], Throughput(ops/sec), {value()}",
                  f"[READ], Operations, {draw(st.integers(1, 10**6))}", f"[READ], AverageLatency(us), {value()}",
                  f"[UPDATE], Operations, {draw(st.integers(0, 10**6))}", f"[UPDATE], AverageLatency(us), {value()}"]
        lines = draw(st.permutations(lines))
    return "\n".join(lines)


@pytest.mark.slow
@settings(max_examples=CASES["YCSB output (read and fitted)"], **FUZZ)
@given(st.one_of(ycsb_files().map(str.encode), st.binary(max_size=200)),
       st.one_of(st.integers(-2, 2000), st.sampled_from([math.nan, 2.5, True])),
       st.one_of(st.sampled_from(PAPER.tier_names), st.text(max_size=6)), st.sampled_from(["ms", "us", "s", "?"]))
def test_ycsb_output_is_read_and_fitted_or_refused_in_one_line(data, nodes, tier, unit):
    try:
        row = read_ycsb(data, nodes, tier, source="ycsb.txt", latency_unit=unit)
        check_fit(measurements_frame([row]))
    except CalibrationError as exc:
        one_line(str(exc))


@settings(max_examples=CASES["YCSB output through the CLI"], **FUZZ)
@given(ycsb_files())
def test_the_cli_answers_any_ycsb_file_with_0_or_2_and_one_line(text):
    code, _, err = run_cli("calibrate", "--ycsb", str(write(text, "ycsb_2_medium.txt")))
    check_cli(code, err)


@pytest.mark.slow
@settings(max_examples=CASES["YCSB file names"], **FUZZ)
@given(st.text(max_size=40))
def test_a_ycsb_file_name_gives_a_configuration_or_none(name):
    hint = ycsb_name_hint(name, PAPER.tier_names)
    assert hint is None or (hint[0] > 0 and hint[1] in PAPER.tier_names)
