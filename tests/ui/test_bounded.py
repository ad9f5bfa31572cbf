"""Bounded work per request: a scenario too large to compute within about a second waits for a click,
and then runs in a worker process with progress and Cancel, while other sessions go on."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from scaling_plane import POLICIES, load_preset, simulate
from scaling_plane.analysis import cost, jobs
from scaling_plane.model.scenario import Source
from scaling_plane.model.share import from_query, to_query
from scaling_plane.ui import work
from tests.support.app import app
from tests.support.scenarios import WORST, WORST_LINK

ROOT = Path(__file__).resolve().parents[2]
PAPER = load_preset("paper")


def test_the_worst_link_is_a_link_and_is_estimated_far_over_the_budget():
    assert from_query(WORST_LINK) == WORST  # longer than the links the app writes (link_fits), but a link
    estimate = cost.estimate(WORST)
    assert (estimate.configurations, estimate.steps, len(estimate.policies)) == (4096, 100_000, 12)
    assert estimate.seconds > 60 * work.BUDGET_SECONDS
    assert "4,096 configurations x 100,000 steps x 12 policies: about" in estimate.describe()


def test_the_presets_are_within_the_budget():
    for name in ("paper",):
        assert cost.estimate(load_preset(name)).seconds < work.BUDGET_SECONDS


def test_the_estimate_grows_with_every_dimension():
    small = cost.estimate(PAPER).seconds
    longer = PAPER.with_trace(list(PAPER.workload.intensities) * 10, Source(kind="edited"))
    assert cost.estimate(longer).seconds > 5 * small
    assert cost.estimate(PAPER.updated(latency_model="mmc")).seconds > small
    everything = PAPER.updated(policies={**PAPER.policies.model_dump(), "compare": list(POLICIES)})
    assert cost.estimate(everything).seconds > cost.estimate(PAPER).seconds


@pytest.mark.slow
@pytest.mark.parametrize("page", ["overview", "policies", "export", "compare"])
def test_the_worst_link_answers_at_once_with_the_estimate_and_a_run_button(page):
    at = app(None if page == "overview" else str(ROOT / "pages" / f"{page}.py"), query=WORST_LINK)
    if page == "compare":
        next(b for b in at.button if b.label == "Pin the current scenario as A").click().run()
    assert not at.exception, [e.value for e in at.exception]
    assert at.session_state["scenario"] == WORST
    assert any("is a large scenario: 4,096 configurations x 100,000 steps x 12 policies" in i.value for i in at.info)
    assert [b.label for b in at.button if b.label in ("Run", "Cancel")] == ["Run"]
    assert "large_runs" not in at.session_state or not at.session_state["large_runs"]  # nothing started


def long_paper(steps: int):
    trace = np.random.default_rng(0).uniform(20, 200, steps).round(2).tolist()
    return PAPER.with_trace(trace, Source(kind="edited")).updated(latency_model="mmc")


@pytest.mark.slow
def test_a_worker_computes_what_simulate_computes():
    scenario = long_paper(300)
    job = jobs.pool().submit(simulate, scenario)
    assert job.wait(120) and job.state == jobs.DONE
    here = simulate(scenario)
    assert {k: r.summary for k, r in job.result().items()} == {k: r.summary for k, r in here.items()}


def test_a_cancelled_job_stops_its_worker_and_a_waiting_one_never_starts():
    pool = jobs.Pool(workers=1)
    first, second = pool.submit(sleeper, 600), pool.submit(sleeper, 0)
    deadline = time.monotonic() + 60
    while first.state != jobs.RUNNING and time.monotonic() < deadline:
        time.sleep(0.05)
    assert first.state == jobs.RUNNING and second.state == jobs.WAITING  # one worker: the second waits
    pid = first.pid
    second.cancel()
    first.cancel()
    assert first.wait(60) and second.wait(60)
    assert (first.state, second.state) == (jobs.CANCELLED, jobs.CANCELLED) and second.pid is None
    assert not Path(f"/proc/{pid}").exists() or "zombie" in Path(f"/proc/{pid}/status").read_text().lower()


@pytest.mark.slow
def test_a_failing_job_says_why():
    job = jobs.Pool(workers=1).submit(sleeper, -1)
    assert job.wait(60) and job.state == jobs.FAILED
    assert "ValueError" in job.error
    with pytest.raises(jobs.JobError, match="sleep length must be non-negative"):
        job.result()


def sleeper(seconds: float, progress) -> float:
    progress(0, 1)
    time.sleep(seconds)
    return seconds


@pytest.mark.slow
def test_run_computes_a_large_scenario_in_a_worker_and_the_page_shows_it(monkeypatch):
    monkeypatch.setattr(work, "BUDGET_SECONDS", 0.0)  # every scenario is large: a small one keeps this quick
    scenario = long_paper(500)
    at = app(query=to_query(scenario, "paper"), timeout=120)
    assert [b.label for b in at.button if b.label == "Run"] == ["Run"] and not at.get("arrow_data_frame")
    next(b for b in at.button if b.label == "Run").click().run()  # starts the job; the rerun waits for it
    at.run()
    assert not at.exception, [e.value for e in at.exception]
    assert not [b for b in at.button if b.label in ("Run", "Cancel")]
    kept = at.session_state["large_runs"]
    assert list(kept.values())[0].keys() == simulate(scenario).keys()
    assert "Headline: scenario" in " ".join(m.value for m in at.subheader)
