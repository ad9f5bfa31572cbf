"""Trace generators and the CSV importer: values by hand, determinism, and every refusal."""

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from scaling_plane.model.traces import (
    MAX_BYTES,
    Diurnal,
    Phases,
    Ramp,
    RandomWalk,
    Spike,
    StepChange,
    TraceError,
    generate,
    read_trace_csv,
    resample,
    trace_columns,
)
from tests.support.paths import nasa_trace

ROOT = Path(__file__).resolve().parents[2]


# ------------------------------------------------------------------ generators
def test_phases_repeat_each_level_for_its_length():
    assert generate(Phases(levels=(60, 100), lengths=(2, 3))) == (60, 60, 100, 100, 100)
    assert generate(Phases()) == tuple(float(v) for v in (60, 100, 160, 100, 60) for _ in range(10))  # the paper's
    with pytest.raises(ValueError, match="one length per level"):
        Phases(levels=(1, 2), lengths=(3,))
    with pytest.raises(TraceError, match="no steps"):
        generate(Phases(levels=(5,), lengths=(0,)))


def test_diurnal_is_a_sinusoid_and_its_noise_is_seeded():
    x = np.array(generate(Diurnal(steps=8, mean=100, amplitude=50, period=8)))
    assert x.tolist() == pytest.approx([100 + 50 * math.sin(2 * math.pi * t / 8) for t in range(8)])
    noisy = [generate(Diurnal(steps=50, noise=5, seed=s)) for s in (1, 1, 2)]
    assert noisy[0] == noisy[1] and noisy[0] != noisy[2]


def test_spike_rises_holds_and_falls():
    x = generate(Spike(steps=12, base=10, peak=40, start=3, duration=2, ramp=2))
    #   t: 0  1  2  3   4   5   6   7   8   9 ...
    assert x == pytest.approx((10, 10, 10, 20, 30, 40, 40, 30, 20, 10, 10, 10))
    assert generate(Spike(steps=6, base=0, peak=5, start=2, duration=1, ramp=0)) == (0, 0, 5, 0, 0, 0)


def test_ramp_step_change_and_random_walk():
    assert generate(Ramp(steps=5, start=0, end=100)) == (0, 25, 50, 75, 100)
    assert generate(StepChange(steps=4, before=1, after=9, at=1)) == (1, 9, 9, 9)
    walk = generate(RandomWalk(steps=500, start=50, step_sd=20, floor=10, ceiling=90, seed=4))
    assert walk[0] == 50 and min(walk) >= 10 and max(walk) <= 90
    assert walk == generate(RandomWalk(steps=500, start=50, step_sd=20, floor=10, ceiling=90, seed=4))
    with pytest.raises(ValueError, match="ceiling"):
        RandomWalk(floor=5, ceiling=1)


@given(st.integers(1, 300), st.floats(0, 500), st.floats(0, 500), st.floats(0.5, 400), st.floats(0, 50), st.integers(0, 99))
def test_generated_traces_are_non_negative_and_as_long_as_asked(steps, mean, amplitude, period, noise, seed):
    x = generate(Diurnal(steps=steps, mean=mean, amplitude=amplitude, period=period, noise=noise, seed=seed))
    assert len(x) == steps and min(x) >= 0 and all(math.isfinite(v) for v in x)


# ------------------------------------------------------------------ CSV import
def test_one_column_without_a_header():
    t = read_trace_csv("5\n7\n9\n", source="plain.csv")
    assert t.intensities == (5, 7, 9) and t.column == "value" and t.rows == 3 and t.filled == 0


def test_timestamp_and_counts_pick_the_first_numeric_column_or_the_named_one():
    text = "time,requests,bytes\n2026-01-01 00:00,10,900\n2026-01-01 00:15,20,800\n"
    assert trace_columns(text) == ["requests", "bytes"]
    assert read_trace_csv(text).intensities == (10, 20)
    assert read_trace_csv(text, column="bytes").intensities == (900, 800)
    with pytest.raises(TraceError, match=r"no column 'rate' \(columns: 'time', 'requests', 'bytes'\)"):
        read_trace_csv(text, column="rate")


def test_gaps_are_filled_by_interpolation():
    t = read_trace_csv("t,n\na,10\nb,\nc,30\n", source="gap.csv")  # a blank line would be skipped instead
    assert t.intensities == (10, 20, 30) and t.filled == 1
    assert "1 empty values filled" in t.describe()


def test_resampling_averages_bins_and_stretches_linearly():
    assert resample(np.array([1.0, 3, 5, 7]), 2).tolist() == [2, 6]
    assert resample(np.array([0.0, 3, 6]), 2).tolist() == pytest.approx([1.0, 5.0])  # bins of 1.5 rows
    assert resample(np.array([0.0, 10]), 3).tolist() == [0, 5, 10]
    t = read_trace_csv("1\n3\n5\n7\n", steps=2, scale=(0, 100))
    assert t.intensities == (0, 100) and t.steps == 2


@given(st.lists(st.floats(0, 1e6), min_size=1, max_size=200), st.integers(1, 400))
def test_resampling_keeps_the_range_and_shrinking_keeps_the_mean(values, steps):
    x = np.asarray(values)
    y = resample(x, steps)
    assert len(y) == steps and y.min() >= x.min() - 1e-6 * (1 + x.max()) and y.max() <= x.max() * (1 + 1e-9) + 1e-9
    if steps <= len(x):
        assert y.mean() == pytest.approx(x.mean(), rel=1e-9, abs=1e-6)


@pytest.mark.parametrize("text, message", [
    ("", "is empty"),
    ("\n\n", "is empty"),
    ("time,note\nmonday,high\n", "no column of numbers"),
    ("n\n5\n-1\n", "line 3, column 'n': -1 is negative"),
    ("n\n5\nnan\n", "line 3, column 'n': 'nan' is not a finite number"),
    ("n\n5\ninf\n", "line 3, column 'n': 'inf' is not a finite number"),
    ("t,n\na,5\nb,x\n", "no column of numbers"),
    ("n,m\n1,2\n3\n", "line 3: 1 fields where the header has 2"),
    ("n\n\n", "has a header but no data rows"),
    ("n,m\n,\n", "has a header but no data rows"),
])
def test_bad_files_are_refused_with_the_problem_and_the_line(text, message):
    with pytest.raises(TraceError, match=message.replace("(", r"\(").replace(")", r"\)")):
        read_trace_csv(text, source="bad.csv")


def test_a_chosen_column_with_text_names_the_line():
    with pytest.raises(TraceError, match=r"bad.csv line 3, column 'n': 'lots' is not a number"):
        read_trace_csv("t,n\na,5\nb,lots\n", source="bad.csv", column="n")


def test_binary_and_oversized_files_are_refused():
    with pytest.raises(TraceError, match="not a text file"):
        read_trace_csv(b"\x89PNG\r\n\x1a\n\x00\x00", source="img.csv")
    with pytest.raises(TraceError, match="not UTF-8"):
        read_trace_csv(b"n\n\xff\xfe5\n", source="latin.csv")
    with pytest.raises(TraceError, match="at most 5 MiB"):
        read_trace_csv(b"1\n" * (MAX_BYTES // 2 + 1), source="big.csv")


def test_the_nasa_trace_imports_with_its_outage_filled():
    path = nasa_trace()
    data = path.read_bytes()
    assert trace_columns(data)[0] == "request_count"
    t = read_trace_csv(data, source=path.name, steps=200, scale=(20, 200))
    assert len(t.intensities) == 200 and min(t.intensities) == 20 and max(t.intensities) == 200
    assert t.rows == 5952 and t.filled == 151  # the Hurricane Erin outage
    assert len(t.sha256) == 64
    full = read_trace_csv(data, source=path.name)
    assert len(full.intensities) == 5952 and full.intensities[0] == 810.0


def test_a_scenario_file_may_give_its_trace_as_a_generator():
    import json

    from scaling_plane import ScenarioError, load_preset, parse_scenario

    data = json.loads(load_preset().to_json())
    del data["workload"]["intensities"]
    data["provenance"]["trace"] = {"kind": "generator", "name": "ramp", "generator": {"kind": "ramp", "steps": 5, "end": 100}}
    s = parse_scenario(json.dumps(data))
    assert s.workload.intensities == generate(Ramp(steps=5, end=100)) == (20, 40, 60, 80, 100)
    data["provenance"]["trace"]["generator"]["steps"] = 0
    with pytest.raises(ScenarioError, match=r"provenance.trace.generator.ramp.steps: must be >= 1"):
        parse_scenario(json.dumps(data))
