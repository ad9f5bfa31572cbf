"""A short soak: waves of sessions, one on a long trace in each (run in a worker after its Run),
against the real server; its memory levels off under the stated bound and closed sessions go.
scripts/soak.py runs the full form (500 sessions); nothing here is timed."""

from __future__ import annotations

import asyncio
from concurrent.futures import ThreadPoolExecutor

import pytest

from scripts import soak

pytestmark = [pytest.mark.server, pytest.mark.slow]  # waves of sessions against its own server

WAVES = 7


@pytest.fixture(scope="module")
def result():
    # a 1 s session TTL (a 1.6 s settle) and a 20,000-step trace keep this short; the full soak uses the packaged 15 s
    run = soak.soak(waves=WAVES, sessions=3, large=1, settle=1.6, large_steps=20_000,
                    server_args=("--server.disconnectedSessionTTL", "1"))
    with ThreadPoolExecutor(1) as thread:  # its own event loop: a sync Playwright fixture may hold this thread's
        return thread.submit(asyncio.run, run).result()


def test_every_session_of_every_wave_ran(result):
    waves, _, _ = result
    assert len(waves) == WAVES and [w.failed for w in waves] == [[]] * WAVES


def test_closed_sessions_are_gone_after_each_wave(result):
    waves, _, _ = result
    assert [w.active for w in waves] == [0] * WAVES


def test_memory_levels_off_under_the_bound(result):
    waves, _, peak = result
    assert peak <= soak.BOUND
    assert soak.levels_off(waves), [w.rss // soak.MiB for w in waves]


def test_levelling_off_is_a_real_check():
    grows = [soak.Wave(4, 1, [], 1.0, (300 + 30 * i) * soak.MiB, 0) for i in range(8)]
    flat = [soak.Wave(4, 1, [], 1.0, (300 + (5 if i % 2 else 0)) * soak.MiB, 0) for i in range(8)]
    assert not soak.levels_off(grows) and soak.levels_off(flat)
