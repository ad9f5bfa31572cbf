"""Importing a trace works by default: the Steps field starts at the file's row count, capped
at the most a trace may hold, and the sidebar says when it resampled; the CLI's refusal of a
long file names --trace-steps."""

from __future__ import annotations

import pytest

from scaling_plane.cli import main
from scaling_plane.model.traces import MAX_STEPS
from tests.support.app import app


def upload(at, name: str, data: bytes):
    at.radio(key="trace_mode@0").set_value("CSV file").run()
    at.file_uploader(key="trace_file@0").set_value((name, data, "text/csv")).run()
    assert not at.exception, [e.value for e in at.exception]
    return at


def workload_text(at) -> tuple[list[str], list[str]]:
    workload = next(e for e in at.sidebar.expander if e.label == "Workload")
    return [e.value for e in workload.error], [c.value for c in workload.caption]


def test_a_short_file_gives_one_step_per_row_and_says_nothing_of_resampling():
    at = upload(app(), "short.csv", b"rate\n" + b"".join(f"{v}\n".encode() for v in range(10, 40)))
    errors, captions = workload_text(at)
    assert not errors
    trace = at.session_state["scenario"].workload.intensities
    assert len(trace) == 30 and trace[0] == 20.0 and trace[-1] == 200.0  # scaled onto 20..200 by default
    assert "column 'rate', 30 rows, scaled to 20..200" in captions
    assert not any("resampled" in c for c in captions)
    number = next(n for n in at.number_input if n.label == "Steps")
    assert number.value == 30


@pytest.mark.slow
def test_a_file_over_the_limit_is_resampled_to_the_limit_by_default_and_says_so():
    rows = MAX_STEPS + 1
    at = upload(app(), "long.csv", b"rate\n" + b"5\n7\n" * (rows // 2) + b"5\n")
    errors, captions = workload_text(at)
    assert not errors, errors
    assert len(at.session_state["scenario"].workload.intensities) == MAX_STEPS
    assert (f"The file has {rows:,} rows, more than the {MAX_STEPS:,} steps a trace may hold, so it was resampled to "
            f"{MAX_STEPS:,} steps (the mean of each run of rows). Set Steps to choose another length.") in captions


@pytest.mark.slow
def test_the_cli_names_trace_steps_for_a_file_over_the_limit(tmp_path, capsys):
    path = tmp_path / "long.csv"
    path.write_text("rate\n" + "3\n" * (MAX_STEPS + 1))
    assert main(["simulate", "--trace", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: long.csv has {MAX_STEPS + 1:,} rows, more than the {MAX_STEPS:,} steps a trace may hold; "
                   f"resample it with --trace-steps N (N at most {MAX_STEPS:,}, such as --trace-steps {MAX_STEPS})"]
