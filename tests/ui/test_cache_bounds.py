"""The dashboard's scenario cache: entries stay small, the whole cache has a byte bound,
and a decision explained on demand is the one the policy weighed."""

from __future__ import annotations

import pickle

import numpy as np
import pandas as pd
import pytest
from streamlit.runtime.caching import cache_data_api

from scaling_plane import (
    POLICIES,
    load_preset,
    simulate,
)
from scaling_plane.ui import cache

LOCAL_SEARCHES = ("diagonal", "horizontal", "vertical")
MAX_SIZE = 512 * 2**20  # cache.policy_runs' max_size


def entry_bytes(runs) -> int:
    return len(pickle.dumps(runs, protocol=pickle.HIGHEST_PROTOCOL))  # what st.cache_data keeps per entry


def long_trace(steps: int = 100_000, seed: int = 0):
    paper = load_preset("paper")
    trace = np.random.default_rng(seed).uniform(20, 200, steps).round(2).tolist()
    return paper.updated(workload={**paper.workload.model_dump(), "intensities": trace})


def variants():
    paper = load_preset("paper")
    yield paper
    yield paper.updated(control={**paper.control.model_dump(), "hysteresis": 5.0, "horizontal_delay": 2,
                                 "vertical_delay": 1, "transition_capacity": 0.6})
    yield paper.updated(latency_model="mmc", sla={"max_latency": 6.0, "throughput_buffer": 1.3})


@pytest.mark.slow
@pytest.mark.parametrize("scenario", list(variants()), ids=["paper", "hysteresis and delays", "mmc"])
def test_a_decision_explained_on_demand_is_the_one_the_policy_weighed(scenario):
    scenario = scenario.updated(policies={**scenario.policies.model_dump(), "compare": list(LOCAL_SEARCHES)})
    kept = simulate(scenario, keep_candidates=True)
    cached = cache.policy_runs(scenario)
    for key in LOCAL_SEARCHES:
        assert cached[key].candidates is None and cached[key].explains  # nothing kept, explained on demand
        for step in range(len(scenario.workload.intensities)):
            pd.testing.assert_frame_equal(cached[key].decision(step), kept[key].decision(step))
        pd.testing.assert_frame_equal(cached[key].steps, kept[key].steps)
        assert cached[key].summary == kept[key].summary


def test_policies_that_weigh_no_candidates_keep_none():
    paper = load_preset("paper")
    scenario = paper.updated(policies={**paper.policies.model_dump(), "compare": ["diagonal", "lookahead", "hpa", "optimum"]})
    runs = cache.policy_runs(scenario)
    assert runs["diagonal"].explains and runs["diagonal"].candidates is None  # explained on demand, not kept
    assert not any(runs[key].explains for key in ("lookahead", "hpa", "optimum"))  # the page says why not
    assert set(runs) == {"diagonal", "lookahead", "hpa", "optimum"} and POLICIES["hpa"].explain(
        cache.plane(scenario), np.zeros(0, dtype=np.int64), np.zeros(0)) is None


@pytest.mark.slow
def test_a_long_trace_entry_holds_no_candidate_table():
    scenario = long_trace(20_000)
    cached = entry_bytes(cache.policy_runs(scenario))
    with_candidates = entry_bytes(simulate(scenario, keep_candidates=True))
    policy_steps = len(scenario.policies.compare) * len(scenario.workload.intensities)
    assert cached < 150 * policy_steps  # about 140 bytes per policy and step: 8 MB here
    assert cached < with_candidates / 3  # with the candidates, 33 MB
    # so the largest entry there is (every policy over the longest trace) fits twice: an A/B of it
    assert 2 * 150 * len(POLICIES) * 100_000 < MAX_SIZE


def held_bytes() -> int:
    """Pickled bytes policy_runs' cache holds now (Streamlit's own cache statistics)."""
    stats = cache_data_api.get_data_cache_stats_provider().get_stats()
    return sum(stat.byte_length for family in stats.values() for stat in family
               if stat.cache_name.endswith("policy_runs"))


@pytest.mark.slow
def test_the_cache_keeps_under_its_byte_bound_and_drops_the_least_recently_used(monkeypatch):
    cache.policy_runs.clear()
    runs = []
    monkeypatch.setattr(cache, "simulate", lambda scenario: runs.append(scenario) or simulate(scenario))
    scenarios = [long_trace(seed=n) for n in range(14)]  # 14 x 41 MB: more than 512 MiB
    for scenario in scenarios:
        cache.policy_runs(scenario)
    one = entry_bytes(cache.policy_runs(scenarios[-1]))  # the newest is still held: no new run
    assert len(runs) == len(scenarios)
    assert MAX_SIZE - one < held_bytes() <= MAX_SIZE  # as many as fit, and no more
    cache.policy_runs(scenarios[0])  # the oldest was dropped: it runs again
    assert len(runs) == len(scenarios) + 1
    cache.policy_runs.clear()
    assert held_bytes() == 0
