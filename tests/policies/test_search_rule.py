"""The local search's rule (policies/search_rule.py), by hand: its Python form, which the reference
policies and the explanation call, and its compiled form, which every kernel calls."""

import math

import pytest

from scaling_plane.policies import search_rule

INF = math.inf


@pytest.fixture(scope="module", params=["python", "compiled"])
def rule(request):
    if request.param == "python":
        return search_rule
    from scaling_plane.policies import _kernels

    return _kernels


def arrays(rule, cands, scores):
    if rule is search_rule:
        return cands, scores
    import numpy as np

    return np.array(cands, dtype=np.int64), np.array(scores, dtype=float)


def test_the_lowest_score_wins_and_a_tie_goes_to_the_earliest(rule):
    assert rule.choose(5, *arrays(rule, [5, 3, 7], [4.0, 2.0, 2.0]), 0.0) == 3
    assert rule.choose(5, *arrays(rule, [7, 3, 5], [2.0, 2.0, 4.0]), 0.0) == 7


def test_no_feasible_candidate_gives_minus_one(rule):
    assert rule.choose(5, *arrays(rule, [5, 3], [INF, INF]), 0.0) == -1
    assert rule.choose(5, *arrays(rule, [5, 3], [INF, INF]), 2.0) == -1


def test_hysteresis_moves_only_for_a_gain_above_it(rule):
    # staying scores 10; the best neighbour 7: a gain of exactly 3
    cands, scores = arrays(rule, [4, 5], [7.0, 10.0])
    assert rule.choose(5, cands, scores, 3.0) == 5  # a gain equal to eps is not above it
    assert rule.choose(5, cands, scores, 2.999) == 4
    assert rule.choose(5, cands, scores, 0.0) == 4


def test_hysteresis_never_holds_an_infeasible_configuration(rule):
    assert rule.choose(5, *arrays(rule, [4, 5], [7.0, INF]), 1e9) == 4


def test_the_first_entry_equal_to_the_serving_one_is_staying(rule):
    # an off-plane entry clipped onto the serving configuration comes after the valid one, scored INF
    assert rule.choose(5, *arrays(rule, [5, 4, 5], [10.0, 9.0, INF]), 2.0) == 5
    assert rule.choose(5, *arrays(rule, [5, 4, 5], [10.0, 9.0, INF]), 0.5) == 4


def test_the_static_score_is_the_adjusted_objective_plus_the_load_term(rule):
    assert rule.static_score(2.5, 0.25, 8.0) == 4.5
    assert rule.static_score(-1.0, 0.5, 0.0) == -1.0
