"""Many users at once: 20 concurrent sessions against one `streamlit run app.py`
(scripts/load_test.py, which also reports the times; nothing here is timed). One wave: its
80 scenarios already overflow the scenario cache's 64 entries; sessions coming and going in
waves, and the memory they leave, are tests/project/test_soak.py's."""

from __future__ import annotations

import asyncio
from concurrent.futures import ThreadPoolExecutor

import pytest

from scripts import load_test

pytestmark = [pytest.mark.browser, pytest.mark.server, pytest.mark.slow]  # 20 sessions against its own server, one of them in Chromium

SESSIONS, BROWSERS, ROUNDS, WAVES = 20, 1, 3, 1  # one Chromium: the browser path checked, the CPU left to the server
GiB, MiB = 2**30, 2**20


@pytest.fixture(scope="module")
def result():
    # On a thread of its own: the browser tests' sync Playwright may hold this thread's event loop.
    with ThreadPoolExecutor(1) as pool:
        return pool.submit(asyncio.run, load_test.load_test(SESSIONS, BROWSERS, ROUNDS, WAVES)).result()


def test_every_session_ran_to_the_end_in_a_browser_or_over_its_websocket(result):
    assert [len(wave) for wave in result.waves] == [SESSIONS] * WAVES
    for wave in result.waves:
        assert [r.client for r in wave].count("browser") == BROWSERS
        for r in wave:
            assert r.open_s is not None and len(r.rerun_s) == ROUNDS, (r.g, r.problems)
            assert r.last_snapshot is not None, (r.g, r.problems)


def test_no_session_sees_an_error_or_hangs(result):
    errors = [p for p in result.problems()
              if any(word in p for word in ("error on the page", "timed out", "failed", "still running"))]
    assert errors == []


def test_every_session_sees_its_own_scenario_and_results(result):
    assert result.problems() == []  # the URL, the latency chart, the summary table, the decision explained


def test_a_session_shown_another_ones_results_would_be_caught(result):
    for mine in (result.waves[0][0], result.waves[0][2]):  # a browser and a websocket session, both moving Max latency
        snap, theirs = mine.last_snapshot, load_test.Visit(mine.g + 4)
        assert load_test.check(load_test.Visit(mine.g), ROUNDS, snap, decision_step=1) == []
        assert any("URL has sla.max_latency" in p for p in load_test.check(theirs, ROUNDS, snap, decision_step=1))
        wrong_table = load_test.check_summary(snap["summary"], load_test.expected_summary(theirs.scenario(ROUNDS)))
        assert any("regret_objective" in p for p in wrong_table), wrong_table  # the visible column beta moves


def test_the_sessions_scenarios_give_different_results():
    """So a session shown another session's page could not pass: no two expect the same summary."""
    for moves in range(ROUNDS + 1):
        visits = [load_test.Visit(g) for g in range(SESSIONS * WAVES)]
        objectives = {tuple(s["avg_objective"] for s in load_test.expected_summary(v.scenario(moves)).values())
                      for v in visits}
        assert len(objectives) == len(visits)


def test_the_scenario_cache_stays_within_its_bounds(result):
    for metrics in result.metrics_after:
        assert metrics["cache_entries"] <= 64 and metrics["cache_bytes"] <= 512 * MiB
    assert metrics["evictions"].get("max_entries", 0) > 0  # 20 x 4 scenarios went through it: the bound held
    assert metrics["cache_entries"] == 64


def test_closed_sessions_are_no_longer_active(result):
    assert [m["active_sessions"] for m in result.metrics_after] == [0] * WAVES


def test_the_server_memory_stays_bounded(result):
    assert result.peak_rss < 2 * GiB
